"""User object sets: meshes as profiles, the one loader, depth bands, depth choices, robot limits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from click.testing import CliRunner

from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.dimensions.bands import chosen_bands, depth_runs
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.limits import check_limits_reachable, estimated_sizes, limits_violation
from cadgen.dimensions.meshes import mesh_profile
from cadgen.dimensions.objects import Profile
from cadgen.dimensions.objectset import load_object_set
from cadgen.dimensions.problem import dimension_bounds
from cadgen.errors import CadgenError

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = ROOT / "templates" / "default.toml"


def _same_result(a, b) -> None:
    """Two coverages agree object by object on everything but name, shape and source."""
    for x, y in zip(a.to_json()["objects"], b.to_json()["objects"]):
        for key in ("name", "shape", "source"):
            x.pop(key), y.pop(key)
        assert x == y


def test_cylinder_mesh_gives_the_circles_result(tmp_path):
    path = tmp_path / "can.stl"
    trimesh.creation.cylinder(radius=30.0, height=115.0, sections=64).export(path)
    prof = mesh_profile(path)
    assert (prof.shape, prof.width_mm, prof.height_mm) == ("circle", pytest.approx(60.0), pytest.approx(60.0))
    design = load_design(TEMPLATE)
    for band in (0.0, 10.0):
        _same_result(evaluate(design, [prof], both_approaches=True, min_band_mm=band),
                     evaluate(design, [Profile("c", "circle", 60.0, 60.0)], both_approaches=True, min_band_mm=band))


def test_box_mesh_gives_the_rectangles_result(tmp_path):
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(50.0, 70.0, 140.0)).export(path)
    prof = mesh_profile(path)  # longest axis z is the height axis: the outline is x by y
    assert (prof.shape, prof.width_mm, prof.height_mm) == ("rectangle", pytest.approx(50.0), pytest.approx(70.0))
    design = load_design(TEMPLATE)
    _same_result(evaluate(design, [prof], both_approaches=True),
                 evaluate(design, [Profile("r", "rectangle", 50.0, 70.0)], both_approaches=True))


def test_box_turned_about_its_height_axis_is_a_polygon_not_a_circle(tmp_path):
    """The corners of a turned box all lie on one circle; the profile must stay the box's
    (symmetrised) outline, not the circle through its corners."""
    path = tmp_path / "carton.stl"
    box = trimesh.creation.box(extents=(34.0, 52.0, 90.0))
    box.apply_transform(trimesh.transformations.rotation_matrix(0.3, [0.0, 0.0, 1.0]))
    box.export(path)
    prof = mesh_profile(path)
    assert prof.shape == "polygon" and len(prof.vertices) == 8
    assert max(prof.width_mm, prof.height_mm) < math.hypot(34.0, 52.0) - 1.0


def test_height_axis_from_sidecar_and_csv_column(tmp_path):
    trimesh.creation.box(extents=(50.0, 70.0, 140.0)).export(tmp_path / "box.stl")
    (tmp_path / "box.toml").write_text('name = "tea box"\nheight_axis = "x"\nweight = 3\n')
    (prof,) = load_object_set(tmp_path / "box.stl")
    # Height axis x: the outline lies in the y-z plane, width along y, height along z.
    assert (prof.name, prof.weight, prof.width_mm, prof.height_mm) == ("tea box", 3.0, 70.0, 140.0)
    csv = tmp_path / "set.csv"
    csv.write_text("name,shape,width_mm,height_mm,weight,source,height_axis,mesh\n"
                   "upright,,,,1,,z,box.stl\nlying,,,,2,,y,box.stl\njar,circle,72,72,1,typed,,\n")
    up, lying, jar = load_object_set(csv)
    assert (up.width_mm, up.height_mm) == (50.0, 70.0)
    assert (lying.width_mm, lying.height_mm, lying.weight) == (140.0, 50.0, 2.0)
    assert jar == Profile("jar", "circle", 72.0, 72.0, 1.0, "typed")
    # A folder: every CSV and mesh in name order (box.stl, then set.csv's three rows).
    assert [p.name for p in load_object_set(tmp_path)] == ["tea box", "upright", "lying", "jar"]


def test_irregular_mesh_is_a_symmetric_polygon_that_contains_the_outline(tmp_path):
    mesh = trimesh.creation.cone(radius=30.0, height=100.0, sections=40)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))  # axis along y
    path = tmp_path / "cone.ply"
    mesh.export(path)
    prof = mesh_profile(path, height_axis="z")  # look along z: a triangle-like outline in x-y
    assert prof.shape == "polygon"
    v = np.array(prof.vertices)
    assert np.allclose(sorted(map(tuple, v * [-1, 1])), sorted(map(tuple, v)))  # symmetric about x = 0
    cov = evaluate(load_design(TEMPLATE), [prof], both_approaches=True)
    assert cov.total == 1


def test_mesh_in_metres_asks_for_units(tmp_path):
    path = tmp_path / "can_m.stl"
    trimesh.creation.cylinder(radius=0.03, height=0.115, sections=32).export(path)
    with pytest.raises(CadgenError, match="--units"):
        mesh_profile(path)
    assert mesh_profile(path, units="m").width_mm == pytest.approx(60.0)


@pytest.mark.parametrize("kind", ["unreadable", "empty", "open", "metres", "missing", "folder"])
def test_bad_meshes_one_line_exit_2(tmp_path, kind):
    path = tmp_path / "obj.ply"
    if kind == "unreadable":
        path.write_bytes(b"ply\nformat nonsense\n\x00\x01\x02")
    elif kind == "empty":
        path = tmp_path / "obj.stl"
        path.write_text("solid empty\nendsolid empty\n")
    elif kind == "open":
        m = trimesh.creation.box(extents=(50.0, 60.0, 70.0))
        m.update_faces(np.arange(len(m.faces) - 2))
        m.export(path)
    elif kind == "metres":
        trimesh.creation.box(extents=(0.05, 0.06, 0.07)).export(path)
    elif kind == "folder":
        path = tmp_path / "nothing"
        path.mkdir()
    result = CliRunner().invoke(cli, ["dims", "eval", str(TEMPLATE), "--objects", str(path)])
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), result.output


OBJ_CSV = "name,shape,width_mm,height_mm,weight,source\ncaf\u00e9 cup,circle,60,60,2,me\nbox,rectangle,40,30,1,me\n"


@pytest.mark.parametrize("encoding", ["utf-8", "utf-8-sig", "utf-16", "utf-32", "cp1252"])
def test_object_csv_in_the_encodings_spreadsheets_write(tmp_path, encoding):
    path = tmp_path / "objects.csv"
    path.write_bytes(OBJ_CSV.replace("\n", "\r\n").encode(encoding))
    profiles = load_object_set(path)
    assert [(p.name, p.shape, p.width_mm, p.weight) for p in profiles] == [
        ("caf\u00e9 cup", "circle", 60.0, 2.0), ("box", "rectangle", 40.0, 1.0)]


@pytest.mark.parametrize("junk", [bytes(range(256)) * 4, b"\x89PNG\r\n\x1a\n" + bytes(64),
                                  b"name,shape\x01,width_mm\n", b"\xff\xfe\x00\xd8"],
                         ids=["all-bytes", "png", "control-char", "broken-utf16"])
def test_binary_object_file_is_refused_in_one_line(tmp_path, junk):
    path = tmp_path / "objects.csv"
    path.write_bytes(junk)
    with pytest.raises(CadgenError) as err:
        load_object_set(path)
    msg = str(err.value)
    assert "\n" not in msg and "--objects" in msg and "CSV text" in msg


def test_depth_band_of_a_hand_computed_case():
    """A 90 mm circle on the default dimensions: the band's lower edge is where the first
    proximal contact comes at theta1 = 45 deg exactly (the bar's line at 45 deg through the
    proximal joint tangent to the circle grown by w1 / 2: centre height sqrt(2) (R + w1/2) - L0/2),
    its upper edge where the distal link, rotating about the distal joint from upright, first
    touches the circle grown by w2 / 2 at theta1 + theta2 = 110 deg (solved by bisection below
    from the two tangent-angle formulas)."""
    design = load_design(TEMPLATE)
    L0, w0, L1, w1, L2, w2 = design.dimension_vector()
    R, a = 45.0, L0 / 2
    base = w0 / 2 + R  # centre height with the circle touching the palm face
    lower = math.sqrt(2) * (R + w1 / 2) - a - base

    def closure(c):
        theta1 = math.atan2(c, -a) - math.asin((R + w1 / 2) / math.hypot(a, c))
        jx, jy = a + L1 * math.cos(theta1), L1 * math.sin(theta1)
        dist = math.hypot(jx, c - jy)
        assert math.sqrt(dist ** 2 - (R + w2 / 2) ** 2) <= L2  # the tangent point is on the link
        return math.atan2(c - jy, -jx) - math.asin((R + w2 / 2) / dist)

    lo, hi = base + lower, base + 40.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if closure(mid) >= math.radians(110) else (lo, mid)
    upper = lo - base
    tol = 0.1
    o = evaluate(design, [Profile("c", "circle", 2 * R, 2 * R)], tol_mm=tol).objects[0]
    (band,) = o.depth_bands_mm
    assert lower <= band[0] <= lower + tol + 1e-6
    assert upper - tol - 1e-6 <= band[1] <= upper
    assert o.depth_band_mm == band
    # 10 mm required: this band (about 9 mm at 0.5 mm sampling) is too short; 8.5 mm is enough.
    assert not evaluate(design, [Profile("c", "circle", 90.0, 90.0)], min_band_mm=10.0).objects[0].enveloped
    assert evaluate(design, [Profile("c", "circle", 90.0, 90.0)], min_band_mm=8.5).objects[0].enveloped


def test_depth_choices_pick_the_run_they_name():
    runs = depth_runs([0, 0, 0, 0, 0, 0, 1, 1], [0.0, 0.5, 1.0, 3.0, 3.5, 4.0, 2.0, 2.5],
                      [True, True, False, True, True, True, True, True], step_mm=0.5)
    assert runs.of(0) == [(0.0, 0.5), (3.0, 4.0)] and runs.of(1) == [(2.0, 2.5)]
    lo, hi = chosen_bands(runs, 2, "free")
    assert (lo[0], hi[0]) == (3.0, 4.0)
    lo, hi = chosen_bands(runs, 2, "palm")
    assert (lo[0], hi[0]) == (0.0, 0.5) and np.isnan(lo[1])
    lo, hi = chosen_bands(runs, 2, 2.2)
    assert np.isnan(lo[0]) and (lo[1], hi[1]) == (2.0, 2.5)
    # A gap wider than the step ends a run even between two successes.
    assert depth_runs([0, 0], [0.0, 0.8], [True, True], step_mm=0.5).of(0) == [(0.0, 0.0), (0.8, 0.8)]


def test_palm_and_fixed_depth_on_the_coverage():
    design = load_design(TEMPLATE)
    circle = [Profile("c", "circle", 90.0, 90.0)]  # envelops from about 2.3 to 11.5 mm
    assert not evaluate(design, circle, depth="palm", min_band_mm=0.0).objects[0].enveloped
    assert evaluate(design, circle, depth=5.0, min_band_mm=5.0).objects[0].enveloped
    out = evaluate(design, circle, depth=20.0, min_band_mm=0.0).objects[0]
    assert not out.enveloped and out.outcome == "not at the stated depth"


def test_dims_eval_json_reports_every_object_with_its_band(tmp_path):
    trimesh.creation.cylinder(radius=36.0, height=120.0, sections=64).export(tmp_path / "jar.stl")
    trimesh.creation.box(extents=(45.0, 60.0, 150.0)).export(tmp_path / "box.obj")
    result = CliRunner().invoke(cli, ["dims", "eval", str(TEMPLATE), "--objects", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [o["name"] for o in data["objects"]] == ["box", "jar"]
    assert data["min_depth_band_mm"] == 10.0 and data["depth"] == "free"
    for o in data["objects"]:
        assert {"depth_band_mm", "depth_band_width_mm", "depth_bands_mm", "width_mm", "height_mm"} <= set(o)
        if o["enveloped"]:
            assert o["depth_band_width_mm"] >= 10.0


def test_robot_limits_in_the_search_and_unreachable_limits(tmp_path):
    text = TEMPLATE.read_text() + "\n[robot]\nmax_open_width_mm = 150.0\nmax_mass_g = 30.0\n"
    path = tmp_path / "t.toml"
    path.write_text(text)
    design = load_design(path)
    x = np.array([design.dimension_vector()])
    sizes = estimated_sizes(design, x)
    expected = (sizes["open_width_mm"][0] - 150.0 if sizes["open_width_mm"][0] > 150 else 0.0) \
        + max(sizes["mass_g"][0] - 30.0, 0.0)
    assert limits_violation(design, x)[0] == pytest.approx(expected)
    check_limits_reachable(design, dimension_bounds(design)[0])  # reachable at the lower bounds
    path.write_text(TEMPLATE.read_text() + "\n[robot]\nmax_length_mm = 20.0\n")
    bad = load_design(path)
    with pytest.raises(CadgenError, match="robot.max_length_mm = 20: no design"):
        check_limits_reachable(bad, dimension_bounds(bad)[0])
    result = CliRunner().invoke(cli, ["dims", "optimize", str(path), "--max-evals", "5"])
    assert result.exit_code == 2 and "robot.max_length_mm" in result.output


def test_independent_check_agrees_with_the_coverage():
    """bench/envelop_check.py's brute-force closing and its own statics confirm every enveloped
    object over its band (the coverage with the hold rule, as the snap stage records it), find
    the slip at the lowest depth of a geometry-only band, and reject depths just outside the
    hand-computed band of the 90 mm circle."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("envelop_check", ROOT / "bench" / "envelop_check.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    built = load_design(ROOT / "tests" / "data" / "band-bottom-slip.toml")
    objects = [Profile("jar", "circle", 72.0, 72.0), Profile("box", "rectangle", 50.0, 80.0)]
    cov = evaluate(built, objects, both_approaches=True, min_band_mm=10.0, hold=True).to_json()
    result = mod.check(built, cov)
    assert result["checked"] == 2 and result["failures"] == []
    geometric = evaluate(built, objects, both_approaches=True, min_band_mm=10.0).to_json()
    slips = mod.check(built, geometric)["failures"]
    assert [f["name"] for f in slips] == ["box"] and "lifts off" in slips[0]["reason"]
    assert slips[0]["depth_mm"] == pytest.approx(geometric["objects"][1]["depth_band_mm"][0], abs=1e-3)
    design = load_design(TEMPLATE)
    pts = mod.outline({"shape": "circle", "width_mm": 90.0, "height_mm": 90.0, "approach": "height"})
    dims, theta = design.dimension_vector(), math.radians(design.model.fingertip_theta1_deg[0])
    assert not mod.envelops(dims, theta, pts, 2.1)[0] and mod.envelops(dims, theta, pts, 2.5)[0]
    assert mod.envelops(dims, theta, pts, 11.3)[0] and not mod.envelops(dims, theta, pts, 11.7)[0]


def test_independent_checks_hold_normals_on_a_circle_are_radial():
    """The hold's contact normal on a circle comes from the finer outline: where a link's end (a
    fingertip) touches, the normal is the nearest edge's, within 0.02 deg of the true (radial)
    one, where the 720-point cloud's chords are up to 0.25 deg off (enough to flip a grasp at the
    rule's boundary)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("envelop_check", ROOT / "bench" / "envelop_check.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    obj = {"shape": "circle", "width_mm": 89.0, "height_mm": 89.0, "approach": "height"}
    coarse = mod.outline(obj)
    fine = mod.outline(obj, mod.HOLD_OUTLINE_FACTOR * mod.CIRCLE_POINTS)
    worst = {}
    for name, pts in (("coarse", coarse), ("fine", fine)):
        errors = []
        for phi in np.radians(np.arange(0.13, 90.0, 1.7)):  # a link ending 0.3 mm off at angle phi
            n = np.array([math.cos(phi), math.sin(phi)])
            end = (44.5 + 0.3) * n
            start = end + 20.0 * (0.5 * n + math.sqrt(0.75) * np.array([-n[1], n[0]]))  # leaving outward
            _point, normal = mod._nearest(pts, *start, *end)
            errors.append(math.degrees(math.acos(min(1.0, float(normal @ n)))))
        worst[name] = max(errors)
    assert worst["fine"] < 0.02 < 0.1 < worst["coarse"] <= 0.25 + 1e-9
