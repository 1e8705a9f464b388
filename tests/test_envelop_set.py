"""The enveloping force margin on the object set's contact poses: grid, condition, search, poses."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.envelop_poses import BIN_DEG, all_band_poses_deg, envelop_poses
from cadgen.dimensions.objects import parse_object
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
    """Per theta1 bin, the kept pose has the bin's largest theta1 and theta2, so its flex path
    reaches past every band sample of the bin."""
    profiles = [parse_object(s) for s in ("circle:40", "circle:70", "rectangle:60x80")]
    cov = evaluate(FAILS, profiles, depth="free", min_band_mm=10.0)
    assert any(o.enveloped for o in cov.objects)
    kept = np.array(envelop_poses(cov))
    everything = all_band_poses_deg(cov)
    assert len(kept) < len(everything)
    for t1, t2 in everything:
        b = kept[np.floor(kept[:, 0] / BIN_DEG) == math.floor(t1 / BIN_DEG)]
        assert len(b) == 1 and b[0, 0] >= t1 - 0.005 and b[0, 1] >= t2


def test_contact_poses_read_back_and_bad_ones_are_refused(tmp_path):
    d = with_poses(FAILS, [CIRCLE40_POSE_DEG, (50.0, 120.5)])
    path = tmp_path / "d.toml"
    path.write_text(d.to_toml())
    assert load_design(path).behaviour.envelop_poses_deg == d.behaviour.envelop_poses_deg
    bad = d.to_toml().replace("[[84.9221, 84.3042], [50.0, 120.5]]", "[[84.9, 2.0]]")
    path.write_text(bad)
    with pytest.raises(DesignError, match="behaviour.envelop_poses_deg"):
        load_design(path)
