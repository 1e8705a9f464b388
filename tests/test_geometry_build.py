"""The assembled gripper: catalog hardware, gate (walls, interference), export and determinism."""

import io
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from cadgen.catalog.load import extension_spring
from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.errors import CadgenError, StageError
from cadgen.geometry import features as f
from cadgen.geometry import parts as P
from cadgen.geometry.assembly import joint_hardware, tendon_paths
from cadgen.geometry.export import BED_MM, gate, lay_flat, mesh_arrays, stl_bytes, threemf_bytes, write_build
from cadgen.kinetics.travel import open_pose
from cadgen.parts import assemble
from cadgen.geometry.validate import (check_interference, check_joint_walls, check_solid, contains,
                                      ring_points, routing_points)

#: Shares conftest.py's velo_written build with tests/test_mandrels.py (one worker computes it).
pytestmark = pytest.mark.xdist_group("velo_written")

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = sorted(ROOT.glob("templates/*.toml"))
VELO = ROOT / "templates" / "velo-paper.toml"


@pytest.fixture(scope="module")
def velo():
    design = load_design(VELO)
    return design, assemble(design)


def polygon_area(n, r):
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


@pytest.mark.parametrize("template", TEMPLATES, ids=[t.stem for t in TEMPLATES])
def test_every_template_builds_with_catalog_parts_and_passes_the_gate(template, request):
    if template == VELO:  # already loaded, assembled and gated by the session's build (conftest.py)
        _design, asm, _out, summary = request.getfixturevalue("velo_written")
    else:
        design = load_design(template)
        asm = assemble(design)
        summary = gate(design, asm)
    assert summary["max_neighbour_overlap_mm3"] < 1.0
    assert {p.name: p.quantity for p in asm.printed} == {"palm": 1, "proximal_link": 2, "distal_link": 2,
                                                         "mandrel_j1": 2, "mandrel_j2": 2, "constraint_cam_j2": 2,
                                                         "spool": 1, "motor_bracket": 1}


def test_bearing_model_volume_is_the_annulus_prism(velo):
    design, asm = velo
    b = asm.hardware.bearing
    solid = joint_hardware(design, asm.hardware, "proximal")["proximal_bearing"]
    ring = polygon_area(f.SEGMENTS, b.od_mm / 2) - polygon_area(f.SEGMENTS, b.bore_mm / 2)
    assert solid.volume() == pytest.approx(ring * b.width_mm, rel=1e-9)


def test_vitamins_per_joint_and_finger(velo):
    design, asm = velo
    count = {}
    for v in asm.vitamins:
        count[v.kind] = count.get(v.kind, 0) + v.quantity
    # 2 fingers x 2 joints; one extensor spring, tensioning screw + nut, constraint anchor screw
    # and two cam plate screws per finger; 2 bracket-to-palm screws; 3 tendons and 2 pads per
    # finger; the motor with 4 horn, 4 case and 4 robot-flange screws; each flexor's run-out
    # idler: 2 bearings and a pin
    assert count == {"bearing": 4 + 4, "pin": 4 + 2, "torsion_spring": 4, "extension_spring": 2, "screw": 10 + 12,
                     "nut": 2, "pad": 4, "tendon": 6, "actuator": 1}
    pin = next(v for v in asm.vitamins if v.kind == "pin" and "joint" in v.note)
    # press depth >= max(d, 2 d - bearing width) = 3.5, then spring room 11.5, running gap 0.3,
    # the plug's 1.2 mm wall and the 2.5 mm bearing: 19.0 mm, so the 20 mm pin (press depth 4.5)
    assert pin.part_id == "PIN-ISO8734-3x20"


def test_constraint_and_flexor_lengths_by_hand(velo):
    design, asm = velo
    geo = P.geometry(design, asm.hardware)
    ext = next(v for v in asm.vitamins if v.kind == "extension_spring")

    paths = tendon_paths(design, asm.hardware, extension_spring(ext.part_id))
    th1, th2 = open_pose(design.model)  # 20 deg, 70 deg
    rc, L1 = design.mandrels.constraint_r_mm, design.dimensions.proximal_length_mm
    # The palm's run from the anchor screw's axis to the J1 cam: the screw stands the slots'
    # radius, a 1.2 mm wall, the M3 tap bore's radius (1.25) and a 0.3 mm margin from J1, on the
    # tangent leaving the cam at 205 deg (theta1 up to 100 deg, 5 deg margin, 10 deg beyond); the
    # wrap on the J1 cam from there to the tangent point at 90 + 20 deg; the free span along the
    # proximal link (L1: tangent to both cams); the wrap on the J2 cam from 90 - 70 deg down to the
    # tie at 90 - 90 - 5 - 10 = -15 deg; the tie bore out to the cam plate's flange (the knuckle's
    # radius), tangent to the cam.
    reach = geo.cut_r + 1.2 + 1.25 + 0.3
    run = math.sqrt(reach ** 2 - rc ** 2)
    k = geo.lay.knuckle_r_mm
    hand = (run + rc * math.radians(205.0 - 110.0) + L1 + rc * math.radians(20.0 + 15.0)
            + math.sqrt(k ** 2 - rc ** 2))
    assert paths["constraint"] == pytest.approx(hand, abs=1e-9)
    # flexor: 60 mm spool lead + palm channel from the bottom (y = -4.5 - 44) to t0 (y = 6) + the
    # kinetic path; straight segments alone bound the kinetic path from below
    r = design.routing
    j1 = np.array([17.5, 0.0])
    p0 = j1 + np.array(r.t0_mm)
    rot = lambda a, v: np.array([math.cos(a) * v[0] - math.sin(a) * v[1], math.sin(a) * v[0] + math.cos(a) * v[1]])
    j2 = j1 + rot(th1, (65.0, 0.0))
    p1, p2 = j2 + rot(th1, r.t1_mm), j2 + rot(th1, r.t2_mm)
    p3 = j2 + rot(th1 + th2, (53.0 + r.t3_mm[0], r.t3_mm[1]))
    chord = sum(np.linalg.norm(b - a) for a, b in ((p0, p1), (p1, p2), (p2, p3)))
    kinetic = paths["flexor"] - 60.0 - 54.5
    assert chord - 1e-9 <= kinetic <= chord + 2.0
    # the cut flexor replaces the 60 mm stand-in lead by each finger's built run-out to its drum
    # and the turns kept on the drum; the other tendons are cut to their path + 2 x 30 mm
    tendons = [v for v in asm.vitamins if v.kind == "tendon"]
    sp = asm.drive.parts.spool_layout
    on_drum = sp.turns_per_drum * 2 * math.pi * sp.line_radius_mm
    flexors = sorted(v.length_mm for v in tendons if v.note.startswith("flexor"))
    built = sorted(round(paths["flexor"] - 60.0 + run.length_mm() + on_drum + 60.0, 1)
                   for run in asm.drive.layout.runouts)
    assert flexors == built
    others = {round(v.length_mm - 60.0, 1) for v in tendons if not v.note.startswith("flexor")}
    assert others == {round(paths["extensor"], 1), round(paths["constraint"], 1)}
    for run in asm.drive.layout.runouts:  # straight run + quarter bend + straight run, at least the chord
        pts = run.path_points()
        assert run.length_mm() >= np.linalg.norm(pts[-1] - pts[0]) - 1e-9


def test_exits_open_round_their_posts_and_posts_solid_in_real_parts(velo):
    # The line leaves each part at its routing point, so there is no full ring of wall at t_i any
    # more: the exit is open towards the free span and the post it wraps is solid.
    from cadgen.geometry.channels import check_exit_posts

    design, asm = velo
    geo = P.geometry(design, asm.hardware)
    meshes = {p.name: check_solid(p.name, p.solid) for p in asm.printed}
    check_exit_posts(design, asm.hardware, meshes)
    for key, ex in P.flexor_exits(design, geo).items():
        centre = np.array([ex.centre[0], ex.centre[1], geo.lay.z_flexor])
        assert contains(meshes[ex.part], centre[None])[0], key
        assert ex.part == routing_points(design)[key][0]


def test_joint_wall_check_finds_a_thin_wall(velo):
    design, asm = velo
    hw = asm.hardware
    solids = {p.name: p.solid for p in asm.printed}
    meshes = {n: check_solid(n, s) for n, s in solids.items()}
    check_joint_walls(design, hw, meshes)
    # a 0.5 mm groove 2.3 mm from the palm's pin hole axis (hole radius 1.6): wall 0.7 < 1.2 mm
    j1 = design.dimensions.palm_length_mm / 2
    lay = P.geometry(design, hw).lay
    groove = f.prism(f.rect(j1 + 2.3, j1 + 2.8, -0.25, 0.25), lay.z_hole_bottom, lay.z_split)
    meshes["palm"] = check_solid("palm", solids["palm"] - groove)
    with pytest.raises(StageError, match="palm: wall around the pin hole of the proximal joint"):
        check_joint_walls(design, hw, meshes)


def test_interference_check_catches_poses_beyond_the_joint_ranges(velo):
    design, asm = velo
    solids = {p.name: p.solid for p in asm.printed}
    assert check_interference(design, asm.hardware, solids) < 1.0  # 24 poses over the ranges
    with pytest.raises(StageError, match="palm and proximal_link: the parts intersect"):
        check_interference(design, asm.hardware, solids, [(math.radians(-40.0), 0.5)])
    with pytest.raises(StageError, match="proximal_link and distal_link: the parts intersect"):
        check_interference(design, asm.hardware, solids, [(0.6, math.radians(170.0))])


def test_canonical_stl_ignores_triangle_order_and_start_vertex():
    v, fc = mesh_arrays(f.prism(f.rect(0, 10, 0, 20), 0.0, 5.0))
    shuffled = np.roll(fc[::-1], 1, axis=1)  # other triangle order, other start vertex, same winding
    a, b = stl_bytes([(v, fc)]), stl_bytes([(v, shuffled)])
    assert a == b and len(a) == 84 + 50 * len(fc)


def test_lay_flat_puts_the_largest_face_on_the_bed():
    # an L-shaped prism 20 mm deep: its largest planar face is the 30 x 20 mm long side (600 mm2);
    # the L outline faces are 30*4 + 4*6 = 144 mm2
    solid = f.prism(f.rect(0, 30, 0, 4) + f.rect(0, 4, 0, 10), 0.0, 20.0)
    flat = lay_flat(solid)
    box = flat.bounding_box()
    assert box[2] == pytest.approx(0.0, abs=1e-6)
    v, fc = mesh_arrays(flat)
    tri = v[fc]
    on_bed = np.all(np.abs(tri[:, :, 2]) < 1e-6, axis=1)
    area = 0.5 * np.linalg.norm(np.cross(tri[on_bed, 1] - tri[on_bed, 0], tri[on_bed, 2] - tri[on_bed, 0]), axis=1).sum()
    assert area == pytest.approx(600.0)


def test_build_writes_every_file_and_rebuilds_byte_identical(velo_written, tmp_path):
    # "a": the session's velo-paper build (conftest.py: load_design, assemble, write_build without
    # renders); "b": the same design loaded, assembled and written again here.
    _design, _asm, a, summary = velo_written
    design = load_design(VELO)
    write_build(design, assemble(design), tmp_path / "b", renders=False)
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    kit = [e["stl"] for e in summary["mandrel_kit"] if e["stl"]]
    assert len(kit) == 8  # velo-paper: r2 + 0.5 and + 1.0 lie beyond the search bounds
    assert [str(p) for p in files] == sorted(["assembly.stl", "assembly_closed.glb", "assembly_open.glb", "build.json",
                                              "cadgen-manifest.json", "plate.3mf", "stl/constraint_cam_j2.stl",
                                              "stl/distal_link.stl",
                                              "stl/mandrel_j1.stl", "stl/mandrel_j2.stl", "stl/motor_bracket.stl",
                                              "stl/palm.stl", "stl/proximal_link.stl", "stl/spool.stl", *kit])
    assert sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*") if p.is_file()) == files
    for rel in files:
        assert (a / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    with zipfile.ZipFile(io.BytesIO((a / "plate.3mf").read_bytes())) as z:
        model = z.read("3D/3dmodel.model").decode()
    # palm, 2 proximal and 2 distal links, 2 + 2 mandrels, 2 constraint cam plates, the spool and
    # the motor bracket
    assert model.count("<object ") == 13 and model.count("<item ") == 13
    xs = [float(t.split('"')[1]) for t in model.split('<vertex x=')[1:]]
    assert 0.0 <= min(xs) and max(xs) <= BED_MM
    assert not list(tmp_path.glob(".*")) and not list(a.parent.glob(".*"))  # no temporary folders left behind


def test_threemf_is_deterministic():
    cube = f.prism(f.rect(0, 1, 0, 1), 0.0, 1.0)
    assert threemf_bytes([("c", cube)]) == threemf_bytes([("c", cube)])


def test_cli_build_and_bad_template(tmp_path):
    runner = CliRunner()
    ok = runner.invoke(cli, ["build", str(VELO), "--out", str(tmp_path / "out"), "--no-render"])
    assert ok.exit_code == 0, ok.output
    assert (tmp_path / "out" / "stl" / "palm.stl").is_file()
    bad = runner.invoke(cli, ["build", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "no such template file" in bad.output


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=[Phase.explicit, Phase.reuse, Phase.generate])  # no shrinking: each example is ~1 s
@given(L1=st.floats(40.0, 90.0), L2=st.floats(30.0, 70.0), w1=st.floats(6.5, 12.0), w2=st.floats(6.5, 12.0),
       L0=st.floats(25.0, 60.0), width=st.sampled_from([10.0, 14.0, 16.0, 19.0]), fx=st.floats(0.2, 0.8),
       fy=st.floats(-0.9, 0.9))
def test_random_designs_build_valid_parts_or_stop_with_a_clear_error(L1, L2, w1, w2, L0, width, fx, fy):
    # widths: 14, 16 and 19 mm take the 20 mm pin (the knuckle stands proud of the bar); 10 mm
    # leaves no room for two tendon planes, the press fit and the spring seat below the split face
    # and must stop with a one-line error naming the feature;
    # any design may also stop at the gate (a thin wall, an overlap, t0 where the palm has no
    # room), but never as an unexplained part in several bodies (a short palm used to give one)
    base = load_design(VELO)
    r = base.routing
    design = base.with_dimension_vector([L0, base.dimensions.palm_thickness_mm, L1, w1, L2, w2], validate=False)
    design = design.replace(
        routing=type(r)(r.t0_mm, (-fx * L1, fy * w1 / 2), (-min(0.12 * L1, 9.0), 0.9), (-0.8 * L2, -fy * w2 / 2)),
        fabrication=type(base.fabrication)(link_width_mm=width))
    try:
        asm = assemble(design)
        gate(design, asm)
    except CadgenError as exc:
        text = str(exc)
        assert "\n" not in text and len(text) < 600
        assert text.startswith("[build] ") and ":" in text[8:]  # names the part or feature
        assert "separate bodies" not in text, text
    else:
        assert width != 10.0  # the 10 mm width must not build
