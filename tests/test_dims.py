"""Dimensional model: objects, exact contacts, the closing sequence, coverage, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.dimensions.closing import COLLIDE, ENVELOPED, OUTCOMES, Polys, close, segment_touch
from cadgen.dimensions.contact import link_contacts
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.objects import Profile, paper_object_space, parse_object
from cadgen.dimensions.objectset import load_objects
from cadgen.dimensions.shapes import polygon_sdf, profile_polygon, right_half, swept_down
from cadgen.errors import CadgenError

ROOT = Path(__file__).resolve().parents[1]
TABLE_I = ROOT / "templates" / "default.toml"
UNOPTIMIZED = ROOT / "templates" / "unoptimized-50mm.toml"
HOUSEHOLD = ROOT / "templates" / "objects" / "household.csv"


def _close_one(design, profile, center_y, *, half=True):
    verts, rho = profile_polygon(profile)
    if half:
        verts, rho = right_half(verts, rho)
    poly = Polys.make(verts[None, :, 0], verts[None, :, 1], [rho])
    sw = swept_down(verts, design.dimensions.distal_length_mm)
    swept = Polys.make(sw[None, :, 0], sw[None, :, 1], [rho])
    return close(design.dimension_vector(), math.radians(design.model.fingertip_theta1_deg[0]),
                 poly, swept, np.array([[float(center_y)]]))


def _with_dims(design, dims):
    return design.with_dimension_vector(dims, validate=False)


# ---- objects ---------------------------------------------------------------------------------

def test_parse_object_and_errors():
    assert parse_object("circle:60") == Profile("circle:60", "circle", 60.0, 60.0, 1.0, "command line")
    r = parse_object("rectangle:50x80")
    assert (r.shape, r.width_mm, r.height_mm) == ("rectangle", 50.0, 80.0)
    for bad in ("circle", "square:5", "rectangle:50", "ellipse:40xa", "circle:-3", "circle:1x2"):
        with pytest.raises(CadgenError):
            parse_object(bad)


def test_paper_object_space_counts():
    space = paper_object_space()
    circles = [p for p in space if p.shape == "circle"]
    rects = [p for p in space if p.shape == "rectangle"]
    assert len(circles) == 51 and len(rects) == 49
    assert sum(p.weight for p in circles) == 51 + 11  # 50..60 mm counted double


def test_household_set_is_complete():
    objects = load_objects(HOUSEHOLD)
    assert len(objects) >= 50
    assert all(o.source.strip() for o in objects)
    assert {"circle", "rectangle", "ellipse"} <= {o.shape for o in objects}


def test_load_objects_reports_file_and_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("name,shape,width_mm,height_mm,weight,source\ncup,circle,80,80,1,x\n"
                   "box,cube,1,2,1,x\n")
    with pytest.raises(CadgenError, match=r"bad.csv:3: shape = 'cube'"):
        load_objects(bad)


# ---- exact geometry --------------------------------------------------------------------------

def test_proximal_touches_circle_at_hand_computed_angle():
    # Palm half-width 20 mm, proximal bar 8 mm thick, circle R = 36 mm: grown radius 40 mm.
    # A link at 60 deg through J1 = (20, 0) is tangent to a circle centred at x = 0 when
    # 20 + 0.5 t - 40 sin60 = 0 (t along the link), i.e. centre y = t sin60 + 40 cos60.
    t = 2 * (40 * math.sin(math.radians(60)) - 20)
    cy = t * math.sin(math.radians(60)) + 40 * math.cos(math.radians(60))
    design = _with_dims(load_design(TABLE_I), [40.0, 9.0, 60.0, 8.0, 40.0, 7.0])
    res = _close_one(design, Profile("c", "circle", 72.0, 72.0), cy)
    assert res.proximal_contact[0, 0]
    assert math.degrees(res.theta1[0, 0]) == pytest.approx(60.0, abs=1e-9)
    prox, _ = link_contacts(Profile("c", "circle", 72.0, 72.0), cy, math.radians(60), math.radians(30),
                            design.dimensions)
    assert prox.gap_mm == pytest.approx(0.0, abs=1e-7)


def test_too_wide_object_does_not_fit():
    design = load_design(TABLE_I)
    cov = evaluate(design, [Profile("plank", "rectangle", 200.0, 40.0)])
    assert cov.objects[0].outcome == "too large to fit" and not cov.objects[0].enveloped


def test_small_circle_is_too_small_within_the_joint_stops():
    # The pen would first touch the proximal link at theta1 = 97.5 deg with the distal link
    # still upright, theta2 = -1.6 deg: past the distal joint's straight stop. The parallel
    # closing ends at theta1 = 90 deg (theta2 = 0) without a proximal contact.
    design = load_design(TABLE_I)
    o = evaluate(design, [Profile("pen", "circle", 10.0, 10.0)]).objects[0]
    assert o.outcome == "too small" and not o.proximal_contact and not o.enveloped
    assert math.degrees(o.theta1_rad) == pytest.approx(90.0, abs=1e-9)
    assert math.degrees(o.theta2_rad) == pytest.approx(0.0, abs=1e-9)


def test_small_circle_fingertips_collide():
    # A 40 mm circle pressed against Table I's palm (centre 4.5 + 20 mm up): the proximal link
    # touches at 72.7 deg, then the distal tip reaches the symmetry plane before the circle.
    design = load_design(TABLE_I)
    res = _close_one(design, Profile("c", "circle", 40.0, 40.0), 24.5)
    assert OUTCOMES[int(res.outcome[0, 0])] == OUTCOMES[COLLIDE]
    assert res.proximal_contact[0, 0] and not res.distal_contact[0, 0]
    # At the end the distal tip has reached the symmetry plane: tip x = w2 / 2.
    d = design.dimensions
    t1, t2 = res.theta1[0, 0], res.theta2[0, 0]
    j2x = d.palm_length_mm / 2 + d.proximal_length_mm * math.cos(t1)
    tip_x = j2x + d.distal_length_mm * math.cos(t1 + t2)
    assert tip_x == pytest.approx(d.distal_thickness_mm / 2, abs=1e-9)


def test_segment_touch_matches_brute_force():
    # A segment rotating about (20, 0) against a rounded rectangle: the returned angle is where
    # the exact distance first reaches zero (checked on a fine scan just before and after).
    verts, _ = profile_polygon(Profile("r", "rectangle", 50.0, 30.0))
    rng = np.random.default_rng(3)
    for _ in range(20):
        cy, length, rho = rng.uniform(20, 70), rng.uniform(30, 90), rng.uniform(0.5, 6)
        poly = Polys.make(verts[None, :, 0], verts[None, :, 1], [rho])
        s = segment_touch(np.array([[20.0]]), np.array([[0.0]]), length, np.array([[0.2]]),
                          poly, np.array([[cy]]))[0, 0]

        def gap(theta):
            t = np.linspace(0, length, 4001)
            sdf, _, _ = polygon_sdf(verts + [0, cy], 20 + t * np.cos(theta), t * np.sin(theta))
            return sdf.min() - rho

        if np.isfinite(s):
            assert gap(0.2 + s) == pytest.approx(0.0, abs=1e-3)
            assert gap(0.2 + s - 1e-3) > 0
        scan = np.arange(0.2, 0.2 + (s if np.isfinite(s) else np.pi), 0.01)
        assert all(gap(th) > -1e-9 for th in scan)


def test_right_half_gives_same_closing_as_full_profile():
    # Symmetry: the right finger only meets the right half of a symmetric profile.
    design = load_design(TABLE_I)
    for prof, cy in ((Profile("r", "rectangle", 60.0, 50.0), 40.0),
                     (Profile("e", "ellipse", 50.0, 70.0), 45.0),
                     (Profile("r2", "rectangle", 40.0, 90.0), 60.0)):
        a = _close_one(design, prof, cy, half=True)
        b = _close_one(design, prof, cy, half=False)
        assert a.outcome[0, 0] == b.outcome[0, 0]
        assert a.theta1[0, 0] == pytest.approx(b.theta1[0, 0], abs=1e-9)
        assert a.theta2[0, 0] == pytest.approx(b.theta2[0, 0], abs=1e-9)


def test_link_contacts_hand_computed_gap():
    dims = load_design(TABLE_I).dimensions
    prox, dist = link_contacts(Profile("c", "circle", 50.0, 50.0), 60.0, math.radians(40),
                               math.radians(50), dims)
    # Hand value: proximal centre line from (17.5, 0) at 40 deg; perpendicular distance of the
    # centre (0, 60) from it, minus R and half the thickness (foot within the link).
    u = (math.cos(math.radians(40)), math.sin(math.radians(40)))
    perp = abs((0 - 17.5) * u[1] - (60 - 0) * u[0])
    assert prox.gap_mm == pytest.approx(perp - 25 - 4, abs=1e-7)
    assert math.hypot(*prox.normal_xy) == pytest.approx(1.0)
    assert dist.link == "distal"


# ---- coverage --------------------------------------------------------------------------------

def test_table_i_beats_unoptimized_on_paper_space():
    table_i = evaluate(load_design(TABLE_I), paper_object_space())
    plain = evaluate(load_design(UNOPTIMIZED), paper_object_space())
    assert table_i.weighted_failures < plain.weighted_failures
    assert table_i.enveloped > plain.enveloped
    assert 0 <= table_i.margin_term < 1


def test_enveloped_results_are_consistent():
    cov = evaluate(load_design(TABLE_I), paper_object_space())
    for o in cov.objects:
        assert o.enveloped == (o.outcome == OUTCOMES[ENVELOPED])
        if o.enveloped:
            assert o.proximal_contact and o.distal_contact
            assert o.theta1_rad >= math.radians(45) - 1e-12
            assert o.theta1_rad + o.theta2_rad >= math.radians(110) - 1e-12
            assert o.depth_range_mm[0] <= o.depth_range_mm[1]


def test_optimized_design_envelops_at_least_table_i(tmp_path):
    out = tmp_path / "opt.toml"
    res = CliRunner().invoke(cli, ["dims", "optimize", str(TABLE_I), "--max-evals", "150",
                                   "--seed", "2", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["after"]["weighted_failures"] <= summary["before"]["weighted_failures"]
    new = load_design(out)
    assert new.springs == load_design(TABLE_I).springs  # kinetic parameters kept
    for key, length in (("t1_mm", new.dimensions.proximal_length_mm),
                        ("t3_mm", new.dimensions.distal_length_mm)):
        assert -length <= getattr(new.routing, key)[0] <= 0


# ---- CLI -------------------------------------------------------------------------------------

def test_cli_eval_json_is_deterministic():
    args = ["dims", "eval", str(TABLE_I), "--objects", str(HOUSEHOLD), "--json"]
    a = CliRunner().invoke(cli, args)
    b = CliRunner().invoke(cli, args)
    assert a.exit_code == 0 and a.output == b.output
    data = json.loads(a.output)
    assert {"enveloped", "total", "weighted_failures", "objects"} <= set(data)
    assert data["total"] == len(load_objects(HOUSEHOLD))
    first = data["objects"][0]
    assert {"name", "outcome", "theta1_deg", "theta2_deg", "depth_range_mm"} <= set(first)


def test_cli_errors_exit_2(tmp_path):
    res = CliRunner().invoke(cli, ["dims", "eval", str(tmp_path / "none.toml")])
    assert res.exit_code == 2 and "no such template" in res.output
    res = CliRunner().invoke(cli, ["dims", "eval", str(TABLE_I), "--objects", str(tmp_path / "x.csv")])
    assert res.exit_code == 2


def test_cli_plot_writes_png(tmp_path):
    out = tmp_path / "map.png"
    res = CliRunner().invoke(cli, ["dims", "plot", str(TABLE_I), "--out", str(out), "--step-mm", "10"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---- depth search ----------------------------------------------------------------------------

def test_bar_overlap_intervals_hand_computed():
    from cadgen.dimensions.closing import bar_overlap_intervals

    def poly_of(profile):
        verts, rho = right_half(*profile_polygon(profile))
        return Polys.make(verts[None, :, 0], verts[None, :, 1], [rho])

    # Circle R = 5 against a vertical bar x = 3, y in [10, 40], half thickness 1: they meet
    # while the centre (0, c) is within 6 of the segment: |c - 10| <= sqrt(6^2 - 3^2) below it.
    (lo, hi), = bar_overlap_intervals([(3.0, 10.0, 3.0, 40.0, 1.0)], poly_of(Profile("c", "circle", 10.0, 10.0)))
    assert (lo[0], hi[0]) == (pytest.approx(10 - math.sqrt(27)), pytest.approx(40 + math.sqrt(27)))
    # A 60 x 20 rectangle's right face lies on the bar's centre line x = 30 (bar y 0..50, half
    # thickness 2): they meet while [c - 10, c + 10] meets [-2, 52].
    (lo, hi), = bar_overlap_intervals([(30.0, 0.0, 30.0, 50.0, 2.0)], poly_of(Profile("r", "rectangle", 60.0, 20.0)))
    assert (lo[0], hi[0]) == (pytest.approx(-12.0), pytest.approx(62.0))
    # 50 mm wide: 5 mm of air, more than the 2 mm half thickness: never.
    (lo, hi), = bar_overlap_intervals([(30.0, 0.0, 30.0, 50.0, 2.0)], poly_of(Profile("r", "rectangle", 50.0, 20.0)))
    assert lo[0] > hi[0]


def test_bar_overlap_intervals_match_sampled_distance():
    from cadgen.dimensions.closing import bar_overlap_intervals

    rng = np.random.default_rng(5)
    for prof in (Profile("r", "rectangle", 50.0, 30.0), Profile("e", "ellipse", 40.0, 70.0),
                 Profile("c", "circle", 36.0, 36.0)):
        verts, rho = profile_polygon(prof)
        half, _ = right_half(verts, rho)
        poly = Polys.make(half[None, :, 0], half[None, :, 1], [rho])
        for _ in range(10):
            ax, ay, bx, by = rng.uniform([5, -10, 5, 0], [40, 30, 60, 80])
            radius = rng.uniform(0.5, 6)
            (lo, hi), = bar_overlap_intervals([(ax, ay, bx, by, radius)], poly)
            t = np.linspace(0, 1, 2001)
            for c in rng.uniform(-60, 120, 40):
                sdf, _, _ = polygon_sdf(verts + [0, c], ax + t * (bx - ax), ay + t * (by - ay))
                gap = sdf.min() - rho - radius
                if abs(gap) > 0.05:  # clear of the sampling error at the interval's ends
                    assert (lo[0] <= c <= hi[0]) == (gap < 0)


def _windows(sim, entry):
    """Success runs (start, end depth mm) of one entry's cases, in depth order."""
    cases = np.flatnonzero(sim.entry == entry)
    cases = cases[np.argsort(sim.depth_mm[cases])]
    ok = sim.outcome[cases] == ENVELOPED
    edges = np.diff(np.concatenate([[0], ok.astype(int), [0]]))
    d = sim.depth_mm[cases]
    return [(d[a], d[b - 1]) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]


@pytest.mark.parametrize("dims", [None, (50.0, 8.0, 50.0, 8.0, 50.0, 8.0), (69.2, 8.5, 99.8, 13.8, 74.8, 10.9),
                                  (88.6, 5.3, 78.4, 6.6, 89.1, 9.9)])
def test_fast_depth_search_agrees_with_dense_reference(dims):
    # Reference: 2000 even depths for every object, nothing skipped (spacing < 0.06 mm). The fast
    # search must envelop every object whose reference window is at least DEPTH_TOL_MM wide,
    # and every success it reports must be one the reference sees too.
    from cadgen.dimensions.coverage import DEPTH_TOL_MM, best_approach, open_theta1, prepare, simulate_entries

    design = load_design(TABLE_I)
    x = design.dimension_vector() if dims is None else dims
    prepared = prepare(paper_object_space())
    theta = open_theta1(design)
    fast = best_approach(simulate_entries(x, theta, prepared), 100, False)[1]
    ref_sim = simulate_entries(x, theta, prepared, coarse=2000)
    ref = best_approach(ref_sim, 100, False)[1]
    L0, w0, L1, w1, L2, w2 = x
    spacing = (L1 * math.sin(theta) + L2 + w2 / 2 - w0 / 2) / 1999  # the same for every object
    for i in range(100):
        wide = any(b - a >= DEPTH_TOL_MM + 2 * spacing for a, b in _windows(ref_sim, i))
        assert fast[i] or not wide, prepared.profiles[i].name
        assert ref[i] or not fast[i], prepared.profiles[i].name


def test_depth_range_is_exact_to_tolerance():
    # The reported range of an enveloped object ends within DEPTH_TOL_MM of the dense reference's.
    from cadgen.dimensions.coverage import DEPTH_TOL_MM, open_theta1, prepare, simulate_entries

    design = load_design(TABLE_I)
    cov = evaluate(design, paper_object_space())
    ref_sim = simulate_entries(design.dimension_vector(), open_theta1(design), prepare(paper_object_space()),
                               coarse=2000)
    for i, o in enumerate(cov.objects):
        if o.enveloped:
            w = _windows(ref_sim, i)
            assert o.depth_range_mm[0] == pytest.approx(w[0][0], abs=DEPTH_TOL_MM)
            assert o.depth_range_mm[1] == pytest.approx(w[-1][1], abs=DEPTH_TOL_MM)
