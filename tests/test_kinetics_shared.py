"""The kinetic search's shared flexor geometry (cadgen/kinetics/shared.py) gives what the
separate functions give, bit for bit and in the same memory layout where a sum reads it: the
flexor path at Alg. 1's and the behaviour conditions' poses, the object set's grid torques and
the routing points at Alg. 1's poses, on random and near-optimal rows of the kinetic problem."""

from __future__ import annotations

import dataclasses

import numpy as np

from cadgen.design import load_design
from cadgen.kinetics.behaviour import behaviour_pose_angles, behaviour_poses, design_set_grid
from cadgen.kinetics.cost import CostConfig, design_lengths
from cadgen.kinetics.envelop_set import grid_torques
from cadgen.kinetics.shared import SharedPoses, _distinct, shared_flexor
from cadgen.kinetics.torques import flexor_path, routing_points
from cadgen.optimize.problems import kinetic_problem

from .conftest import ROOT

DATA = ROOT / "tests" / "data"


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_distinct_rows_in_first_seen_order():
    x = np.array([0.5, 0.1, 0.5, -0.0, 0.0, 0.1])
    y = np.array([1.0, 2.0, 1.0, 3.0, 3.0, 2.5])
    (dx, dy), back = _distinct(x, y)
    assert dx.tolist() == [0.5, 0.1, -0.0, 0.0, 0.1] and dy.tolist() == [1.0, 2.0, 3.0, 3.0, 2.5]
    assert np.signbit(dx[2]) and not np.signbit(dx[3])  # compared bit for bit: -0.0 is not 0.0
    assert back.tolist() == [0, 1, 0, 2, 3, 4]
    assert _same(dx[back], x) and _same(dy[back], y)


def test_shared_flexor_equals_the_separate_functions_bit_for_bit():
    design = load_design(DATA / "kinetics-result.toml")
    search = kinetic_problem(design)
    problem = search.problem
    rng = np.random.default_rng(5)
    near = problem.x0 + 0.01 * (problem.upper - problem.lower) * rng.standard_normal((30, problem.dim))
    X = np.clip(np.concatenate([problem.lower + rng.random((34, problem.dim)) * (problem.upper - problem.lower),
                                near]), problem.lower, problem.upper)
    P = search.full(X)
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    lengths = design_lengths(design)
    grid = design_set_grid(design)
    th1, th2 = behaviour_pose_angles(behaviour_poses(cfg))
    th1, th2 = np.concatenate([ps.theta1, th1]), np.concatenate([ps.theta2, th2])
    poses = SharedPoses.make(th1, th2, ps.theta1.size, grid)
    assert poses.j2_theta1.size < th1.size + grid.theta2.size  # some pairs repeat: computed once
    kw = dict(entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    got = shared_flexor(P, lengths, poses, mu=cfg.mu, **kw)

    want = flexor_path(P, lengths, th1, th2, length=False, **kw)
    for f in dataclasses.fields(want):
        a, b = getattr(got.path, f.name), getattr(want, f.name)
        assert (a is None and b is None) or _same(a, b), f.name
    want_grid = grid_torques(P, lengths, grid, mu=cfg.mu, **kw)
    for f in dataclasses.fields(want_grid):
        assert _same(getattr(got.grid, f.name), getattr(want_grid, f.name)), f.name
    j1x, (j2x, j2y), pts = routing_points(P, lengths, ps.theta1, ps.theta2)
    g1, (g2x, g2y), gpts = got.cost_points
    for got_j, want_j in ((g1, j1x), (g2x, j2x), (g2y, j2y)):  # one row, broadcasting
        assert got_j.shape == (1, ps.theta1.size) and _same(np.broadcast_to(got_j, want_j.shape), want_j)
    for (ax, ay), (bx, by) in zip(gpts, pts):
        assert _same(ax, bx) and _same(ay, by)
        assert ax.flags.c_contiguous and ay.flags.c_contiguous  # the rules sum over these rows


def test_shared_flexor_without_an_object_set():
    design = load_design(DATA / "kinetics-result.toml")
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    P = np.array(design.kinetic_vector())[None, :] * np.array([[1.0], [1.01]])
    poses = SharedPoses.make(ps.theta1, ps.theta2, ps.theta1.size, None)
    kw = dict(entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    got = shared_flexor(P, design_lengths(design), poses, mu=cfg.mu, **kw)
    want = flexor_path(P, design_lengths(design), ps.theta1, ps.theta2, length=False, **kw)
    assert got.grid is None
    for f in dataclasses.fields(want):
        a, b = getattr(got.path, f.name), getattr(want, f.name)
        assert (a is None and b is None) or _same(a, b), f.name
