"""Walls around the auxiliary channels, tie-off and screw bores (measured on the mesh), and the
palm's flexor layout limit that used to show up as a part in several bodies."""

import math

import numpy as np
import pytest

from cadgen.errors import StageError
from cadgen.geometry import features as f
from cadgen.geometry import parts as P
from cadgen.geometry.assembly import routing_bounds
from cadgen.geometry.channels import bores, check_channel_walls, check_palm_flexor_layout
from cadgen.geometry.constraint_cams import constraint_layout
from cadgen.geometry.export import gate
from cadgen.geometry.validate import check_solid, contains
from cadgen.parts import assemble, hardware_for


@pytest.fixture(scope="module")
def velo(velo_built):
    design, asm, solids, meshes = velo_built
    return design, asm.hardware, dict(solids), dict(meshes)


def test_every_channel_and_bore_is_measured_and_walled(velo):
    design, hw, _solids, meshes = velo
    names = {(b.part, b.feature) for b in bores(design, hw)}
    assert ("proximal_link", "extensor channel") in names and ("palm", "extensor channel") in names
    assert ("distal_link", "extensor tie-off bore") in names
    for feature in ("flexor channel to the motor", "extensor spring pocket", "extensor tensioning screw bore",
                    "constraint run to its anchor screw", "constraint anchor screw hole"):
        assert ("palm", feature) in names
    assert ("constraint_cam_j2", "constraint tie bore through the cam plate") in names
    assert {n for p, n in names if p == "distal_link" and n.startswith("cam plate screw hole")} == {
        "cam plate screw hole 1 in the foot", "cam plate screw hole 2 in the foot"}
    # the constraint no longer runs in the links' auxiliary plane
    assert not {n for _p, n in names if n in ("constraint channel", "constraint tie-off bore")}
    assert sum(1 for p, n in names if n.startswith("M3 mounting hole")) == 2
    check_channel_walls(design, hw, meshes)


def _hole_beside_the_run(design, hw, solids, meshes, gap_mm):
    """A 0.6 mm hole up from the palm's -z face, gap_mm beside the constraint's run to its anchor (channel
    radius 0.45, in the J1 constraint plane), halfway from the puck's pocket to the screw."""
    geo = P.geometry(design, hw)
    cl = constraint_layout(design, geo)
    u = cl.depart_dir
    n = np.array([-u[1], u[0]])
    # 1 mm past where the run leaves the puck's pocket (clear of the anchor screw's own wall)
    t = math.sqrt((geo.lay.knuckle_r_mm + 0.2) ** 2 - cl.rc_mm ** 2) + 1.0
    mid = np.array(cl.rim(cl.depart_rad)) + u * t + np.array([17.5, 0.0])
    c = mid + n * (geo.channel_r + gap_mm + 0.3)
    hole = f.zcyl(c[0], c[1], 0.3, -geo.palm_half_z - 1.0, cl.z_j1 + 0.3)  # open at the -z face
    meshes = dict(meshes, palm=check_solid("palm", solids["palm"] - hole))
    check_channel_walls(design, hw, meshes)


def test_thin_wall_beside_the_constraint_run_is_caught(velo):
    design, hw, solids, meshes = velo
    # 0.8 mm of wall left (< 1.2): the ring at radius 0.45 + 1.18 reaches into the hole
    with pytest.raises(StageError, match=r"palm: wall around the constraint run to its anchor screw is thinner than 1\.2"):
        _hole_beside_the_run(design, hw, solids, meshes, 0.8)
    # 1.3 mm of wall left: the same hole further out is not a thin wall
    _hole_beside_the_run(design, hw, solids, meshes, 1.3)


def test_blocked_tie_off_bore_is_caught(velo):
    design, hw, solids, meshes = velo
    geo = P.geometry(design, hw)
    q0, q1 = P.distal_ties(design, geo)[0]
    plug = f.rod(q0 + (q1 - q0) * 0.4, q0 + (q1 - q0) * 0.6, geo.channel_r + 0.05)
    meshes = dict(meshes, distal_link=check_solid("distal_link", solids["distal_link"] + plug))
    with pytest.raises(StageError, match="distal_link: extensor tie-off bore is blocked"):
        check_channel_walls(design, hw, meshes)


def test_anchor_screw_clears_the_mandrel_slots_by_the_wall(velo):
    design, hw, _solids, meshes = velo
    geo = P.geometry(design, hw)
    cl = constraint_layout(design, geo)
    ax, ay = cl.anchor_xy
    # the tap bore (radius 1.25) stands the slots' radius, the 1.2 mm wall and the 0.3 mm margin from J1
    assert math.hypot(ax, ay) == pytest.approx(geo.cut_r + 1.2 + 1.25 + 0.3)
    # on the mesh: between the slots' edge and the tap bore's edge, in both tendon planes
    d = np.array([ax, ay]) / math.hypot(ax, ay)
    for z in (geo.lay.z_aux, geo.lay.z_flexor):
        between = np.array([[17.5 + d[0] * r, d[1] * r, z] for r in np.linspace(geo.cut_r + 0.1, geo.cut_r + 1.4, 5)])
        assert contains(meshes["palm"], between).all()


def _short_palm(design):
    """The velo design with a 25.8 mm palm: t0 = (-25, 6) then lies 0.78 mm from the left J1."""
    return design.with_dimension_vector([25.781, 9.0, 80.091, 7.062, 53.646, 8.246], validate=False)


def test_t0_in_the_other_fingers_joint_zone_is_named_not_built_in_pieces(velo):
    design = _short_palm(velo[0])
    asm = assemble(design)
    # t0 (x = 12.89 - 25 = -12.11 mm) lies in the left proximal link's swept zone: the exit's fit
    # pulls the bore as far in as it can (to -10.06 mm), which is still outside the palm's bar
    with pytest.raises(StageError, match=r"palm: flexor channel through routing point t0 runs at x = -10\.06"
                                         r" .*left finger's proximal joint zone.*routing\.t0_mm\[0\] = -25"):
        gate(design, asm)


def test_t0_within_the_routing_bounds_builds_one_palm(velo):
    design = _short_palm(velo[0])
    lo, hi = routing_bounds(design, hardware_for(design))["t0x"]
    assert lo < hi
    r = design.routing
    moved = design.replace(routing=type(r)(((lo + hi) / 2, r.t0_mm[1]), r.t1_mm, r.t2_mm, r.t3_mm))
    asm = assemble(moved)
    check_palm_flexor_layout(moved, asm.hardware)
    palm = next(p for p in asm.printed if p.name == "palm")
    meshes = {"palm": check_solid("palm", palm.solid)}  # one body
    check_channel_walls(moved, asm.hardware, dict(meshes, **{p.name: check_solid(p.name, p.solid)
                                                             for p in asm.printed if p.name != "palm"}))
