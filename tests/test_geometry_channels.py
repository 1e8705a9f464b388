"""Walls around the auxiliary channels, tie-off and screw bores (measured on the mesh), and the
palm's flexor layout limit that used to show up as a part in several bodies."""

import math
from pathlib import Path

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.errors import StageError
from cadgen.geometry import features as f
from cadgen.geometry import parts as P
from cadgen.geometry.assembly import routing_bounds
from cadgen.geometry.channels import bores, check_channel_walls, check_palm_flexor_layout
from cadgen.geometry.export import gate
from cadgen.geometry.validate import check_solid, contains
from cadgen.parts import assemble, hardware_for

ROOT = Path(__file__).resolve().parents[1]
VELO = ROOT / "templates" / "velo-paper.toml"


@pytest.fixture(scope="module")
def velo():
    design = load_design(VELO)
    asm = assemble(design)
    solids = {p.name: p.solid for p in asm.printed}
    return design, asm.hardware, solids, {n: check_solid(n, s) for n, s in solids.items()}


def test_every_channel_and_bore_is_measured_and_walled(velo):
    design, hw, _solids, meshes = velo
    names = {(b.part, b.feature) for b in bores(design, hw)}
    for feature in ("extensor channel", "constraint channel"):
        assert ("proximal_link", feature) in names and ("palm", feature) in names
    for feature in ("extensor tie-off bore", "constraint tie-off bore"):
        assert ("distal_link", feature) in names
    for feature in ("flexor channel to the motor", "extensor spring pocket", "extensor tensioning screw bore",
                    "constraint anchor screw hole"):
        assert ("palm", feature) in names
    assert sum(1 for p, n in names if n.startswith("M3 mounting hole")) == 2
    check_channel_walls(design, hw, meshes)


def _groove_check(design, hw, solids, meshes, gap_mm):
    """A 0.6 mm wide groove over x in [30, 31] mm of the proximal link, gap_mm above the
    constraint channel's surface (channel at y = rc = 3.0, radius 0.45), in the aux plane."""
    geo = P.geometry(design, hw)
    y0 = design.mandrels.constraint_r_mm + geo.channel_r + gap_mm
    z = geo.lay.z_aux
    groove = f.prism(f.rect(30.0, 31.0, y0, y0 + 3.0), z - 0.3, z + 0.3)
    meshes = dict(meshes, proximal_link=check_solid("proximal_link", solids["proximal_link"] - groove))
    check_channel_walls(design, hw, meshes)


def test_thin_wall_beside_a_constraint_channel_is_caught(velo):
    design, hw, solids, meshes = velo
    # 0.8 mm of wall left (< 1.2): the ring at radius 0.45 + 1.18 reaches into the groove
    with pytest.raises(StageError, match=r"proximal_link: wall around the constraint channel is thinner than 1\.2 mm"):
        _groove_check(design, hw, solids, meshes, 0.8)
    # 1.3 mm of wall left: the same groove further out is not a thin wall
    _groove_check(design, hw, solids, meshes, 1.3)


def test_blocked_tie_off_bore_is_caught(velo):
    design, hw, solids, meshes = velo
    geo = P.geometry(design, hw)
    q0, q1 = P.distal_ties(design, geo)[0]
    plug = f.rod(q0 + (q1 - q0) * 0.4, q0 + (q1 - q0) * 0.6, geo.channel_r + 0.05)
    meshes = dict(meshes, distal_link=check_solid("distal_link", solids["distal_link"] + plug))
    with pytest.raises(StageError, match="distal_link: extensor tie-off bore is blocked"):
        check_channel_walls(design, hw, meshes)


def test_anchor_screw_clears_the_extensor_by_the_wall(velo):
    design, hw, _solids, meshes = velo
    geo = P.geometry(design, hw)
    pa = P.palm_aux_layout(design, geo)
    # the extensor leaves the r1 = 2.4 mm mandrel's slot at J1 - sqrt(cut_r^2 - r1^2), runs
    # 0.5 mm and bends down with a 3 mm radius; the anchor's M3 tap bore (radius 1.25) sits
    # inboard of that drop by the channel radius 0.45, the 1.2 mm wall and the 0.3 mm margin
    x_drop = 17.5 - math.sqrt(geo.cut_r ** 2 - 2.4 ** 2) - 0.5 - 3.0
    assert pa.x_drop == pytest.approx(x_drop)
    assert pa.x_anchor == pytest.approx(x_drop - 0.45 - 1.2 - 1.25 - 0.3)
    # on the mesh: between the tap bore's edge and the extensor drop's edge, at the drop's top
    z, y = geo.lay.z_aux, -design.mandrels.r1_mm - 3.0
    between = np.array([[x, y, z] for x in np.linspace(pa.x_anchor + 1.3, x_drop - 0.5, 5)])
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
