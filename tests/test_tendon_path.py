"""The as-built line through channels, exits that hold the arms, orientation, written-file checks, slicer."""

import dataclasses
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from manifold3d import CrossSection, Manifold

from cadgen.design import load_design
from cadgen.errors import StageError
from cadgen.geometry import exits as X
from cadgen.geometry.asbuilt import as_built, check_arms
from cadgen.geometry.export import mesh_arrays, stl_bytes
from cadgen.geometry.filecheck import check_written, clean, mesh_problems, read_stl
from cadgen.geometry.orient import choose, oriented
from cadgen.geometry.slicer import find_slicer, slice_file
from cadgen.parts import assemble
from cadgen.geometry.tendon_path import Sections, _shortest, grow

#: The files sharing the pipeline fixture run on one pytest-xdist worker (it is computed once).
pytestmark = pytest.mark.xdist_group("first_run")

ROOT = Path(__file__).resolve().parents[1]
VELO = ROOT / "templates" / "velo-paper.toml"


def _block_with_channel(points, half_width, outline):
    """Solid plate (its 2D outline) minus a 2D channel through ``points``: the line's sections."""
    body = CrossSection.batch_hull([CrossSection.circle(0.01, 4).translate(p) for p in outline])
    cut = CrossSection.batch_boolean(
        [CrossSection.batch_hull([CrossSection.circle(half_width, 48).translate(tuple(a)),
                                  CrossSection.circle(half_width, 48).translate(tuple(b))])
         for a, b in zip(points[:-1], points[1:])], __import__("manifold3d").OpType.Add)
    return body - cut


def test_line_through_a_straight_channel_has_the_hand_computed_arm():
    # A 20 mm block with a straight 1.0 mm channel along y = 3; line of diameter 0.5 (grown by
    # 0.25): the centre line has 0.25 mm of play each side; from a start on the axis to an end on
    # the axis it runs straight along y = 3, so its arm about the origin is -3 (travel +x,
    # origin on the right of travel is -y... here the origin lies below: arm = cross(B-O, A-B)/|AB|).
    section = _block_with_channel(np.array([[-5.0, 3.0], [25.0, 3.0]]), 0.5,
                                  [(0, -5), (20, -5), (20, 8), (0, 8)])
    world = {"palm": grow(section, 0.25), "proximal_link": [], "distal_link": []}
    pts, who, length = _shortest(np.array([-2.0, 3.0]), np.array([22.0, 3.0]), [np.array([-2.0, 3.0]),
                                 np.array([22.0, 3.0])], [], world, 0.0, 0.0)
    a, b = pts[0], pts[-1]
    arm = ((b[0]) * (a[1] - b[1]) - (b[1]) * (a[0] - b[0])) / np.linalg.norm(b - a)
    assert length == pytest.approx(24.0, abs=1e-9)
    assert arm == pytest.approx(3.0, abs=1e-9)  # the origin lies on the right of +x travel


def test_line_through_a_bent_channel_wraps_the_inner_corner():
    # Hand-built bend: channel from (0, 0) to (10, 0), then to (10 + 10 cos 40, 10 sin 40); the
    # line from one end to the other is pulled onto the bend's inner corner, whose grown corner
    # (centre-line clearance 0.25) is the hand-computed vertex: the taut line's length is the sum
    # of its two straight runs to that corner.
    bend = math.radians(40.0)
    p0, p1 = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    p2 = p1 + 10.0 * np.array([math.cos(bend), math.sin(bend)])
    hw = 0.5
    section = _block_with_channel(np.array([p0 - [3, 0], p1, p2 + 3 * (p2 - p1) / 10]), hw,
                                  [(-1, -4), (22, -4), (22, 12), (-1, 12)])
    world = {"palm": grow(section, 0.25), "proximal_link": [], "distal_link": []}
    start, end = p0, p2
    pts, who, length = _shortest(start, end, [start, p1, end], [], world, 0.0, 0.0)
    # The channel's inner wall has a sharp corner on the bisector at hw / cos(bend/2) from p1; grown
    # by the line's radius it is a disc of radius 0.25 there, and the taut line is the string
    # past that disc (tangent - arc - tangent), computed here with the model's closed form
    # (mirrored: the disc lies on the line's left).
    from cadgen.kinetics.tendon import string_past_disc

    n_in = np.array([-math.sin(bend / 2), math.cos(bend / 2)])
    corner = p1 + n_in * hw / math.cos(bend / 2)
    seg = string_past_disc(start[0], -start[1], end[0], -end[1], corner[0], -corner[1], 0.25)
    assert bool(seg.wrapped)
    assert length == pytest.approx(float(seg.length), abs=1e-3)  # the grown corner is a 24-gon arc
    # Its arm about a joint below the channel, (5, -5): the segment that leaves the corner, whose
    # direction is the closed form's arriving direction (mirrored back).
    j = np.array([5.0, -5.0])
    a, b = pts[-2], pts[-1]
    arm = ((b[0] - j[0]) * (a[1] - b[1]) - (b[1] - j[1]) * (a[0] - b[0])) / np.linalg.norm(b - a)
    u = np.array([float(seg.ub_x), -float(seg.ub_y)])
    hand = (end - j)[0] * u[1] - (end - j)[1] * u[0]
    hand = -hand
    assert arm == pytest.approx(hand, abs=5e-3)


@pytest.fixture(scope="module")
def velo():
    design = load_design(VELO)
    return design, assemble(design)


def test_velo_paper_as_built_arms_follow_the_model(velo):
    design, asm = velo
    doc = as_built(design, asm)
    assert len(doc["poses"]) == 18
    assert doc["max_error_mm"]["J1"] <= 0.2 and doc["max_error_mm"]["J2"] <= 0.2
    check_arms(design, doc)  # passes
    assert set(doc["behaviour_margins"]) == {"opens", "closes_parallel", "releases_parallel", "envelops", "no_snap"}


def test_an_exit_moved_by_1_mm_is_caught(velo, monkeypatch):
    design, _ = velo
    real = X._exits

    def shifted(d, limits):
        out = dict(real(d, limits))
        e = out["t3"]
        out["t3"] = dataclasses.replace(e, centre=(e.centre[0], e.centre[1] + 1.0))
        return out

    monkeypatch.setattr(X, "_exits", shifted)
    X._CACHE.clear()
    try:
        asm = assemble(design)
        doc = as_built(design, asm)
        with pytest.raises(StageError) as err:
            check_arms(design, doc)
    finally:
        X._CACHE.clear()
    msg = str(err.value)
    assert "routing point t" in msg and "J2" in msg and "max_arm_error_mm" in msg
    assert "\n" not in msg


def test_a_tilted_part_is_put_back_on_its_flat_face(velo):
    design, asm = velo
    distal = next(p.solid for p in asm.printed if p.name == "distal_link")
    flat = choose(distal)
    tilted = distal.rotate((23.0, -41.0, 17.0))
    again = choose(tilted)
    assert flat.bed_contact_mm2 >= 200.0
    assert again.bed_contact_mm2 == pytest.approx(flat.bed_contact_mm2, rel=1e-3)
    placed = oriented(tilted, again)
    lo = placed.bounding_box()[2]
    assert lo == pytest.approx(0.0, abs=1e-9)


def test_a_zero_area_triangle_in_a_written_file_is_caught(tmp_path):
    cube = Manifold.cube((10.0, 10.0, 10.0))
    v, f = mesh_arrays(cube)
    good = stl_bytes([(v, f)])
    (tmp_path / "good.stl").write_bytes(good)
    check_written(tmp_path, ["good.stl"], None, one_body={})
    # Split one face by a vertex on its edge: the added triangle has zero area.
    t = f[0]
    mid = (v[t[0]] + v[t[1]]) / 2
    v2 = np.vstack([v, mid])
    m = len(v2) - 1
    f2 = np.vstack([f[1:], [[t[0], m, t[2]], [m, t[1], t[2]], [t[0], t[1], m]]])
    (tmp_path / "bad.stl").write_bytes(stl_bytes([(v2, f2)]))
    with pytest.raises(StageError, match="bad.stl as written: .*zero area"):
        check_written(tmp_path, ["bad.stl"], None, one_body={})


def test_every_written_part_is_float32_clean(velo):
    _, asm = velo
    for p in asm.printed:
        flat = clean(oriented(p.solid, choose(p.solid)))
        v, f = read_stl(stl_bytes([mesh_arrays(flat)]))
        assert mesh_problems(v, f) == [], p.name


@pytest.mark.skipif(find_slicer() is None, reason="prusa-slicer is not installed (optional tool)")
def test_prusaslicer_slices_a_written_part(velo, tmp_path):
    _, asm = velo
    distal = next(p.solid for p in asm.printed if p.name == "distal_link")
    o = choose(distal)
    (tmp_path / "distal_link.stl").write_bytes(stl_bytes([mesh_arrays(clean(oriented(distal, o)))]))
    est = slice_file(find_slicer(), tmp_path / "distal_link.stl", supports=o.supports_needed)
    assert est["print_time_s"] > 0 and est["filament_mm"] > 0


@pytest.mark.skipif(find_slicer() is None, reason="prusa-slicer is not installed (optional tool)")
def test_prusaslicer_slices_every_written_part_and_the_plate(first_run):
    import json

    from cadgen.geometry.slicer import slice_build

    out, _records, _logs = first_run
    build = json.loads((out / "build.json").read_text())
    orientation = build["orientation"]
    assert set(orientation) == set(build["parts"]) >= {"palm", "proximal_link", "distal_link"}
    sliced = slice_build(out, orientation)
    assert sliced["available"] is True
    for name, est in [*sliced["parts"].items(), ("plate", sliced["plate"])]:
        assert est["print_time_s"] > 0 and est["filament_mm"] > 0, name
        if name != "plate":
            assert est["supports"] == orientation[name]["supports_needed"], name


def test_without_the_slicer_the_build_says_so_in_one_line(tmp_path, monkeypatch):
    from cadgen.geometry.slicer import slice_build

    monkeypatch.setenv("CADGEN_SLICER", str(tmp_path / "no-such-slicer"))
    out = slice_build(tmp_path, {"part": {"stl": "stl/part.stl", "supports_needed": False}})
    assert out["available"] is False and "\n" not in out["reason"] and "prusa-slicer" in out["reason"]


def test_gcode_estimates_are_read_from_the_slicers_comments():
    from cadgen.geometry.slicer import parse_gcode

    text = "; filament used [mm] = 1229.53\n; filament used [cm3] = 2.96\n" \
           "; estimated printing time (normal mode) = 1h 13m 51s\n"
    assert parse_gcode(text) == {"filament_mm": 1229.53, "filament_cm3": 2.96,
                                 "print_time_s": 3600 + 13 * 60 + 51, "print_time": "1h 13m 51s"}


def test_wrapped_turns_of_an_array_are_each_angles_bit_for_bit():
    """The posts' turn margins wrap all free directions at once: every value is the one the
    scalar wrap gives (the exit fit, and so the STLs, depend on them)."""
    rng = np.random.default_rng(5)
    free = np.concatenate([rng.uniform(-12.0, 12.0, 50_000), [math.pi, -math.pi, 0.0, 3 * math.pi, -1e-300]])
    for g in (0.0, 1.234, -2.9, math.pi, -math.pi, 7.5):
        each = np.array([X._wrap(a - g) for a in free])
        assert np.array_equal(X._wrap(free - g).view(np.int64), each.view(np.int64))
        assert X._turn_margin(free, g, -1) == float(np.min(-1 * each))
