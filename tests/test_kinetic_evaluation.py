"""The kinetic search's shortcuts give value for value what the plain evaluation gives, and its
row pool's helpers hand back errors and end with the pool."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.kinetics.torques import flexor_path
from cadgen.optimize.problems import kinetic_problem
from cadgen.parallel import RowPool

from .conftest import ROOT, TEMPLATES

DATA = ROOT / "tests" / "data"


def _rows(problem, n, seed):
    u = np.random.default_rng(seed).random((n, problem.dim))
    return problem.lower + u * (problem.upper - problem.lower)


def test_one_call_gives_the_objective_and_the_violation_bit_for_bit():
    """The problem's shared evaluation (one flexor path for S and the behaviour conditions,
    with the object set's contact poses) against its objective and violation called apart, on
    random rows and around the template's own point."""
    # The kinetics stage's result for make gripper's design at seed 0 (with the dims stage's
    # nine contact poses): a feasible point.
    design = load_design(DATA / "kinetics-result.toml")
    assert design.behaviour.require and len(design.behaviour.envelop_poses_deg) == 9
    problem = kinetic_problem(design).problem
    assert problem.evaluate is not None
    near = problem.x0 + 1e-6 * (problem.upper - problem.lower) * np.random.default_rng(1).standard_normal((24, problem.dim))
    X = np.concatenate([_rows(problem, 40, 0), np.atleast_2d(problem.x0), near])
    X = np.clip(X, problem.lower, problem.upper)
    f, v = problem.evaluate(X)
    assert f.tobytes() == np.asarray(problem.objective(X), dtype=float).tobytes()
    assert v.tobytes() == np.asarray(problem.violation(X), dtype=float).tobytes()
    assert np.any(v == 0.0) and np.any(v > 0.0)  # both kinds of rows were compared


def test_no_shared_evaluation_without_the_behaviour_conditions():
    design = load_design(TEMPLATES / "default.toml")
    off = dataclasses.replace(design, behaviour=dataclasses.replace(design.behaviour, require=False))
    assert kinetic_problem(off).problem.evaluate is None


def test_flexor_path_on_repeated_theta1_equals_pose_by_pose():
    """flexor_path computes the J1 side once per distinct theta1; every field equals what each
    pose alone gives (where no theta1 repeats), bit for bit."""
    design = load_design(TEMPLATES / "velo-paper.toml")
    lengths = np.array([design.dimensions.palm_length_mm, design.dimensions.proximal_length_mm,
                        design.dimensions.distal_length_mm])
    base = np.array(design.kinetic_vector())
    P = base + 0.05 * np.abs(base) * np.random.default_rng(2).standard_normal((6, base.size))
    th1 = np.radians([30.0, 30.0, 45.0, 60.0, 45.0, 30.0, 75.0])
    th2 = np.radians([60.0, 80.0, 45.0, 30.0, 70.0, 100.0, 15.0])
    kw = dict(entry=design.model.flexor_entry, open_theta=(0.1, 0.2))
    together = flexor_path(P, lengths, th1, th2, **kw)
    alone = [flexor_path(P, lengths, th1[k:k + 1], th2[k:k + 1], **kw) for k in range(th1.size)]
    for f in dataclasses.fields(together):
        got = getattr(together, f.name)
        want = np.concatenate([getattr(a, f.name) for a in alone], axis=-1)
        assert np.asarray(got).tobytes() == np.broadcast_to(want, np.shape(got)).tobytes(), f.name
    assert flexor_path(P, lengths, th1, th2, length=False, **kw).flexor_length is None


def _fails_on_second_chunk(X):
    if X[0, 0] >= 32:
        raise ValueError(f"bad row {X[0, 0]:g}")
    return X[:, 0] * 2.0, X[:, 1]


def test_row_pool_helpers_pass_errors_and_end_with_the_pool():
    """An error in a helper's chunk reaches the caller, the pool goes on serving batches after
    it, and closing the pool ends its helper processes."""
    X = np.column_stack([np.arange(64.0), np.ones(64)])
    with RowPool(_fails_on_second_chunk, workers=2) as pool:
        helpers = [proc for proc, _conn in pool._helpers]
        assert len(helpers) == 1 and helpers[0].is_alive()
        with pytest.raises(ValueError, match="bad row 32"):
            pool(X)
        a, b = pool(X[:32])  # one chunk only: evaluated here
        assert np.array_equal(a, 2.0 * X[:32, 0]) and np.array_equal(b, X[:32, 1])
        ok = np.column_stack([np.arange(64.0) % 32, np.ones(64)])
        a, _b = pool(ok)  # both chunks again, the helper's answer in step with its batch
        assert np.array_equal(a, 2.0 * ok[:, 0])
    assert not helpers[0].is_alive()
