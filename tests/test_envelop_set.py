"""The enveloping force margin on the object set's contact poses: grid, condition, search, poses."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.envelop_poses import (BIN_DEG, HOLD_BIN_DEG, all_band_poses_deg, envelop_poses,
                                             held_band_poses_deg, held_window)
from cadgen.dimensions.hold import hold_margin
from cadgen.dimensions.objects import parse_object
from cadgen.dimensions.objectset import design_object_set
from cadgen.dimensions.shapes import profile_below_mm
from cadgen.errors import DesignError
from cadgen.kinetics.behaviour import behaviour_margins, behaviour_report, design_set_grid
from cadgen.kinetics.cost import CostConfig, design_lengths
from cadgen.kinetics.envelop_set import FLEX_STEP_DEG, flex_grid, grid_torques
from cadgen.kinetics.torques import joint_torques
from cadgen.optimize.problems import kinetic_problem
from cadgen.simulate.quasistatic import simulate

#: main's default design before the search held the margin on the set (see the file's header).
FAILS = load_design(Path(__file__).parent / "data" / "set-margin-fails.toml")
#: make gripper's design before the kinetic search held the grasp-holds rule (see the file's header).
SLIPS = load_design(Path(__file__).parent / "data" / "band-bottom-slip.toml")
#: Its dims stage's band bottom of the 90x60 rectangle (28.46 mm deep): the fingertip's end on the
#: side face, first proximal contact, distal contact (deg) and the distal contact's m1 / m2.
RECT90_POSE = (47.46, 116.53, 10.463)
#: Where the dims closing model puts the 40 mm circle for that design (its band's middle sample,
#: design.json of that run): first proximal contact and the distal contact, deg.
CIRCLE40_POSE_DEG = (84.9221, 84.3042)
CIRCLE40_DEPTH_MM = 29.0582


def with_poses(design, poses, **behaviour):
    b = dataclasses.replace(design.behaviour, envelop_poses_deg=tuple(poses), **behaviour)
    return dataclasses.replace(design, behaviour=b)


def test_grid_torques_equal_the_direct_torques():
    """The separable evaluation is the torque model itself, at every grid node, for any design."""
    d = FAILS
    cfg = CostConfig.from_model(d.model)
    ps = cfg.poses
    search = kinetic_problem(d)
    rng = np.random.default_rng(0)
    p = search.problem
    X = p.lower + rng.random((16, len(search.free))) * (p.upper - p.lower)
    P = np.vstack([np.array(d.kinetic_vector())[None], search.full(X)])
    grid = flex_grid([CIRCLE40_POSE_DEG, (52.8, 134.5), (66.2, 140.5), (46.7, 100.0)])
    kw = dict(mu=cfg.mu, entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    g = grid_torques(P, design_lengths(d), grid, **kw)
    i, j = np.nonzero(grid.inside)
    direct = joint_torques(P, design_lengths(d), grid.theta1[i], grid.theta2[j], **kw)
    for name in ("fric1", "fric2", "passive1", "passive2"):
        np.testing.assert_allclose(getattr(g, name), getattr(direct, name), rtol=0, atol=1e-9)


def test_flex_paths_run_from_parallel_to_the_contact():
    grid = flex_grid([(80.0, 90.0), (50.0, 130.0)])
    for i, (t1, t2c) in enumerate([(80.0, 90.0), (50.0, 130.0)]):
        nodes = np.degrees(grid.theta2[grid.inside[i]])
        assert nodes[0] == pytest.approx(90.0 - t1) and nodes[-1] == pytest.approx(t2c)
        assert np.max(np.diff(nodes)) <= FLEX_STEP_DEG + 1e-9
    assert flex_grid([]) is None


def test_design_failing_the_margin_on_an_object_contact_is_reported_by_the_search():
    """A design that envelops on the model's blocked poses but, at 0.85 x f_envel, not along the
    40 mm circle's flex path: the condition fails, the search's constraint reports it, and the
    quasi-static simulation agrees (none at 17 N, enveloping at 20 N)."""
    base = with_poses(FAILS, (), min_margin=0.0)
    held = with_poses(FAILS, [CIRCLE40_POSE_DEG], min_margin=0.0)
    x = np.array(FAILS.kinetic_vector())[None]
    lengths, cfg = design_lengths(FAILS), CostConfig.from_model(FAILS.model)

    m = behaviour_margins(x, lengths, cfg, 1.0, 0.15, set_grid=design_set_grid(held))
    assert m.envelops[0] > 0 and m.envelops_set[0] < 0
    assert np.isnan(behaviour_margins(x, lengths, cfg, 1.0, 0.15).envelops_set[0])
    # Only the set's condition separates the two (the rounded design misses a fabrication rule
    # by a few micrometres, the same with and without the poses).
    v0 = kinetic_problem(base).problem.violation(x)[0]
    assert v0 < 1e-5
    v = kinetic_problem(held).problem.violation(x)[0]
    assert v - v0 == pytest.approx(-m.envelops_set[0], rel=1e-6)

    report = behaviour_report(held).envelops_set
    assert report["passed"] is False and report["force_n"] == pytest.approx(17.0)
    assert 17.0 < report["onset_n"] < 20.0
    # Without the margin (the full f_envel) the same pose passes.
    assert behaviour_report(with_poses(held, [CIRCLE40_POSE_DEG], envelop_force_margin=0.0)).envelops_set["passed"]

    circle = parse_object("circle:40")
    center = FAILS.dimensions.palm_thickness_mm / 2 + profile_below_mm(circle) + CIRCLE40_DEPTH_MM
    assert simulate(FAILS, circle, center_y_mm=center, f_max_n=17.0).outcome != "enveloping"
    assert simulate(FAILS, circle, center_y_mm=center, f_max_n=20.0).outcome == "enveloping"


def test_reduced_poses_cover_every_band_sample():
    """Per theta1 bin, the kept flex-path pose has the bin's largest theta1 and theta2, so its flex
    path reaches past every band sample of the bin; per theta2 cell of the bin, the holding pose
    is a held-window sample of that cell with the cell's largest lever ratio (rounded up)."""
    profiles = [parse_object(s) for s in ("circle:40", "circle:70", "rectangle:60x80")]
    cov = evaluate(FAILS, profiles, depth="free", min_band_mm=10.0)
    assert any(o.enveloped for o in cov.objects)
    reduced = envelop_poses(cov)
    kept = np.array([p for p in reduced if len(p) == 2])
    held = np.array([p for p in reduced if len(p) == 3])
    everything = all_band_poses_deg(cov)
    assert len(kept) + len(held) < len(everything)
    for t1, t2, _ratio in everything:
        b = kept[np.floor(kept[:, 0] / BIN_DEG) == math.floor(t1 / BIN_DEG)]
        assert len(b) == 1 and b[0, 0] >= t1 - 0.005 and b[0, 1] >= t2
    for t1, t2, ratio in held_band_poses_deg(cov):
        cell = held[(np.floor(held[:, 0] / BIN_DEG) == math.floor(t1 / BIN_DEG))
                    & (np.floor(held[:, 1] / HOLD_BIN_DEG) == math.floor(t2 / HOLD_BIN_DEG))]
        assert len(cell) == 1 and cell[0, 2] >= ratio


def test_held_window_spans_the_minimum_band_where_the_ratios_are_smallest():
    """The 90x60 rectangle on make gripper's design: its band (28.46-44.94 mm) starts with the
    fingertip's end on the side face (ratio 10.46 at the bottom); the held window is the 10 mm
    run of samples whose largest ratio is the smallest, so it leaves the bottom out. "palm" keeps
    the window at the band's bottom, a stated depth keeps it over that depth."""
    obj = evaluate(SLIPS, [parse_object("rectangle:90x60")], depth="free", min_band_mm=10.0).objects[0]
    d = np.array(obj.band_depths_mm)
    r = np.array([p[2] for p in obj.band_poses_rad])
    assert d[0] == pytest.approx(28.46, abs=0.01) and r[0] == pytest.approx(10.463, abs=1e-3)
    w = held_window(obj, min_band_mm=10.0, depth="free")
    assert d[w[-1]] - d[w[0]] >= 10.0 - 1e-9 and np.all(np.diff(w) == 1)
    # No other run of samples spanning 10 mm has a smaller largest ratio.
    for i in range(len(d)):
        j = np.flatnonzero(d - d[i] >= 10.0 - 1e-9)
        if len(j):
            assert r[i:j[0] + 1].max() >= r[w].max()
    assert r[w].max() < 0.6 * r[0]
    bottom = held_window(obj, min_band_mm=10.0, depth="palm")
    assert bottom[0] == 0 and d[bottom[-1]] - d[0] >= 10.0 - 1e-9
    at = held_window(obj, min_band_mm=10.0, depth=43.0)
    assert d[at[0]] <= 43.0 <= d[at[-1]]
    assert len(held_window(obj, min_band_mm=20.0, depth="free")) == 0  # the band is 16.5 mm


def test_reduced_poses_bind_the_hold_rule_of_every_held_sample():
    """On the paper set's bands of make gripper's design, under its own torques and under 12
    designs around it (every kinetic parameter moved by up to +-10 % of its search range), the
    search's ``envelops_set`` margin on the reduced poses is at most the worst holding margin
    (cadgen/dimensions/hold.py) over every sample of the held windows (to 1e-4: the poses' angles
    are rounded to 0.01 deg): where the search holds the reduced poses, every held sample holds.
    The lift part (tau1 - r tau2) binds at the reduced holding poses themselves; the press part
    (tau2 >= 0) at the flex-path poses. The design holds its windows, not its whole bands (their
    bottoms have ratios up to 20)."""
    profiles, both, _ = design_object_set(SLIPS)
    o = SLIPS.objects
    cov = evaluate(SLIPS, profiles, both_approaches=both, depth=o.depth, min_band_mm=o.min_depth_band_mm)
    windows = held_band_poses_deg(cov)
    reduced = envelop_poses(cov)
    everything = all_band_poses_deg(cov)
    assert len(everything) > 5000 and len(windows) > 2000 and 20 < sum(len(p) == 3 for p in reduced) < 60
    grid = flex_grid(reduced)
    lengths, cfg = design_lengths(SLIPS), CostConfig.from_model(SLIPS.model)
    search = kinetic_problem(SLIPS)
    p = search.problem
    rng = np.random.default_rng(0)
    x0 = np.array(SLIPS.kinetic_vector())[list(search.free)]
    designs = [SLIPS] + [search.design_for(np.clip(x0 + 0.2 * (rng.random(x0.size) - 0.5) * (p.upper - p.lower),
                                                   p.lower, p.upper)) for _ in range(12)]

    def worst(d, poses):
        return hold_margin(d, np.radians(poses[:, 0]), np.radians(poses[:, 1]), poses[:, 2]).min()

    signs = set()
    for d in designs:
        x = np.array(d.kinetic_vector())[None]
        m = behaviour_margins(x, lengths, cfg, 1.0, 0.15, set_grid=grid).envelops_set[0]
        assert m <= worst(d, windows) + 1e-4
        signs.add(m > 0)
    assert signs == {True, False}  # the designs tried fall on both sides
    assert worst(SLIPS, windows) > 0 > worst(SLIPS, everything)


def test_a_holding_pose_with_a_large_lever_ratio_fails_where_the_old_condition_passes():
    """make gripper's design (tests/data/band-bottom-slip.toml) at its 90x60 rectangle's band
    bottom, theta1 = 47.46 deg, theta2 = 116.53 deg, where the fingertip's end meets the side face:
    m1 / m2 = 10.463. Its torques there (N·mm): tau1 = 161.47, tau2 = 21.10 at 17 N (0.85 f_envel),
    tau1 = 201.79, tau2 = 31.74 at 20 N. The old condition (tau1, tau2 > 0) passes; the hold rule
    does not: 161.47 - 10.463 x 21.10 = -59.3 at 17 N and 201.79 - 10.463 x 31.74 = -130.3 at
    20 N, margin -130.3 / (201.79 + 332.1) = -0.244. With a ratio of 7 it holds at 17 N
    (tau1 / tau2 = 7.65) but not at 20 N (6.36); with 6 at both. The simulator ejects the
    rectangle there at 17 N (tests/test_dims_hold.py)."""
    x = np.array(SLIPS.kinetic_vector())[None]
    lengths, cfg = design_lengths(SLIPS), CostConfig.from_model(SLIPS.model)
    t1, t2, ratio = RECT90_POSE

    def margin(poses):
        return behaviour_margins(x, lengths, cfg, 1.0, 0.15, set_grid=flex_grid(poses)).envelops_set[0]

    ps = cfg.poses
    tq = joint_torques(x, lengths, np.radians([t1]), np.radians([t2]), mu=cfg.mu, entry=cfg.entry,
                       open_theta=(ps.open_theta1, ps.open_theta2))
    (a17, b17), (a20, b20) = ([float(v[0, 0]) for v in tq.moving(f)] for f in (17.0, 20.0))
    assert (a17, b17, a20, b20) == pytest.approx((161.47, 21.10, 201.79, 31.74), abs=0.01)
    assert a17 - ratio * b17 == pytest.approx(-59.3, abs=0.1) and a20 - ratio * b20 == pytest.approx(-130.3, abs=0.1)

    assert margin(SLIPS.behaviour.envelop_poses_deg) > 0  # the dims stage's poses before the rule
    assert margin([(t1, t2)]) > 0  # the old condition on that pose's path
    expected = (a20 - ratio * b20) / (abs(a20) + abs(ratio * b20))
    assert expected == pytest.approx(-0.244, abs=1e-3)
    assert margin([(t1, t2, ratio)]) == pytest.approx(expected, rel=1e-9)
    assert margin([*SLIPS.behaviour.envelop_poses_deg, (t1, t2, ratio)]) == pytest.approx(expected, rel=1e-9)
    seven = (a20 - 7 * b20) / (abs(a20) + abs(7 * b20))
    assert seven < 0 and margin([(t1, t2, 7.0)]) == pytest.approx(seven, rel=1e-9)
    assert a17 - 7.0 * b17 > 0
    assert margin([(t1, t2, 6.0)]) > 0

    # The search's constraint sees it: the violation rises by exactly the margin's shortfall.
    held = with_poses(SLIPS, [*SLIPS.behaviour.envelop_poses_deg, (t1, t2, ratio)])
    v0 = kinetic_problem(SLIPS).problem.violation(x)[0]
    v = kinetic_problem(held).problem.violation(x)[0]
    m0 = behaviour_margins(x, lengths, cfg, 1.0, 0.15, set_grid=design_set_grid(SLIPS)).envelops_set[0]
    b = SLIPS.behaviour.min_margin
    assert v - v0 == pytest.approx(max(b - expected, 0) - max(b - m0, 0), rel=1e-6)
    report = behaviour_report(held).envelops_set
    assert report["passed"] is False and report["held_poses"] == 1
    assert report["margin"] == pytest.approx(expected, rel=1e-9)


def test_holding_torques_are_the_direct_torques_at_the_contacts():
    d = SLIPS
    cfg = CostConfig.from_model(d.model)
    ps = cfg.poses
    poses = [(49.98, 118.4), (47.46, 116.53, 10.463), (60.2, 45.1, 3.5), (84.99, 119.97), (70.1, 93.2, 12.6)]
    grid = flex_grid(poses)
    assert grid.n_held == 3 and grid.n_poses == 5
    kw = dict(mu=cfg.mu, entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    P = np.array(d.kinetic_vector())[None]
    g = grid_torques(P, design_lengths(d), grid, **kw)
    k, ratio = grid.held_points()
    np.testing.assert_array_equal(ratio, [10.463, 3.5, 12.6])
    direct = joint_torques(P, design_lengths(d), np.radians([47.46, 60.2, 70.1]), np.radians([116.53, 45.1, 93.2]),
                           **kw)
    for name in ("fric1", "fric2", "passive1", "passive2"):
        np.testing.assert_allclose(getattr(g, name)[:, k], getattr(direct, name), rtol=0, atol=1e-9)
    # A holding pose is one point: its path is the flex-path poses' business.
    assert grid.inside[[1, 2, 4]].sum(axis=1).tolist() == [1, 1, 1]


def test_contact_poses_read_back_and_bad_ones_are_refused(tmp_path):
    d = with_poses(FAILS, [CIRCLE40_POSE_DEG, (50.0, 120.5)])
    path = tmp_path / "d.toml"
    path.write_text(d.to_toml())
    assert load_design(path).behaviour.envelop_poses_deg == d.behaviour.envelop_poses_deg
    bad = d.to_toml().replace("[[84.9221, 84.3042], [50.0, 120.5]]", "[[84.9, 2.0]]")
    path.write_text(bad)
    with pytest.raises(DesignError, match="behaviour.envelop_poses_deg"):
        load_design(path)


def test_old_pairs_still_read_and_bad_lever_ratios_are_refused(tmp_path):
    """Two-element poses (the format before the lever ratio) are read as flex-path poses, mixed
    with holding poses; a third value that is not a finite number, or a fourth, is one line."""
    d = with_poses(SLIPS, [(49.98, 118.4), (47.46, 116.53, 10.463)])
    path = tmp_path / "d.toml"
    path.write_text(d.to_toml())
    assert load_design(path).behaviour.envelop_poses_deg == ((49.98, 118.4), (47.46, 116.53, 10.463))
    assert flex_grid(load_design(path).behaviour.envelop_poses_deg).n_held == 1
    for bad, says in (("nan", "lever ratio"), ("inf", "lever ratio"), ('"x"', "lever ratio"), ("true", "lever ratio"),
                      ("10.463, 1.0", "[theta1, theta2] or [theta1, theta2, lever_ratio]")):
        path.write_text(d.to_toml().replace("[47.46, 116.53, 10.463]", f"[47.46, 116.53, {bad}]"))
        with pytest.raises(DesignError, match="behaviour.envelop_poses_deg") as err:
            load_design(path)
        assert says in str(err.value) and "\n" not in str(err.value)
