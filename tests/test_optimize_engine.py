"""The CMA-ES engine pinned on problems with known optima, its stop rules and its status."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest

from cadgen.optimize import engine
from cadgen.optimize.engine import (BUDGET, CONVERGED, POLISH_MAX_ITER, STALLED, Problem, _improves,
                                    _restart_stop, minimize)


def rosenbrock(dim: int) -> Problem:
    def f(X):
        return np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)

    return Problem(tuple(f"x{i}" for i in range(dim)), -2 * np.ones(dim), 2 * np.ones(dim), f)


def sphere(dim: int = 5, centre: float = 0.3) -> Problem:
    return Problem(tuple(f"x{i}" for i in range(dim)), -np.ones(dim), np.ones(dim),
                   lambda X: np.sum((X - centre) ** 2, axis=1))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rosenbrock_10d_below_1e8_in_40k_evaluations(seed):
    # With the stall test broken (NaN comparison) every restart ran a fixed number of generations
    # and the engine ended at 0.02-0.07 here.
    res = minimize(rosenbrock(10), max_evals=40_000, seed=seed)
    assert res.nfev <= 40_000
    assert res.fun < 1e-8
    np.testing.assert_allclose(res.x, 1.0, atol=1e-4)


@pytest.mark.parametrize("seed", [0, 1])
def test_sphere_found_exactly(seed):
    res = minimize(sphere(), max_evals=40_000, seed=seed)
    assert np.max(np.abs(res.x - 0.3)) < 1e-11
    assert res.fun < 1e-22


def test_improves_is_safe_at_infinity():
    # The first generation of a restart must count as progress.
    assert _improves(5.0, math.inf, 1e-12)
    assert not _improves(1.0, 1.0, 1e-12)
    assert _improves(0.5, 1.0, 1e-12)
    assert not _improves(1.0 - 1e-14, 1.0, 1e-12)


def test_restart_stop_reasons():
    window = deque([1.0, 1.0], maxlen=2)
    f = np.array([1.0, 1.0])
    kw = dict(stall=0, stall_limit=10, tol_fun=1e-12)
    assert _restart_stop(sigma=1e-13, D=np.ones(2), window=window, f_gen=f, **kw) == "tolx"
    assert _restart_stop(sigma=0.1, D=np.array([1.0, 1e-8]), window=window, f_gen=f, **kw) == "condition"
    assert _restart_stop(sigma=0.1, D=np.ones(2), window=window, f_gen=f, **kw) == "tolfun"
    moving = deque([1.0, 2.0], maxlen=2)
    assert _restart_stop(sigma=0.1, D=np.ones(2), window=moving, f_gen=f, **kw) is None
    assert _restart_stop(sigma=0.1, D=np.ones(2), window=moving, f_gen=f, stall=11, stall_limit=10,
                         tol_fun=1e-12) == "stall"
    short = deque([1.0], maxlen=2)  # the window must be full before tolfun applies
    assert _restart_stop(sigma=0.1, D=np.ones(2), window=short, f_gen=f, **kw) is None


def test_polish_is_capped(monkeypatch):
    # 16-D Rosenbrock: the polish batches (2d = 32 rows) stay within POLISH_MAX_ITER per restart.
    # Batches are counted where the search hands them out (the objective sees chunks of them).
    sizes = []
    evaluate = engine._Tracker.evaluate

    def counted(self, U):
        sizes.append(len(np.atleast_2d(U)))
        return evaluate(self, U)

    monkeypatch.setattr(engine._Tracker, "evaluate", counted)
    res = minimize(rosenbrock(16), max_evals=60_000, seed=0)
    polish = sum(1 for n in sizes if n == 32)
    assert polish <= POLISH_MAX_ITER * (len(res.restarts) + 1)
    assert res.fun < 1e-8


def test_status_budget_when_the_budget_ends_the_search():
    res = minimize(rosenbrock(10), max_evals=3_000, seed=0)
    assert res.status == BUDGET and not res.success and res.status_name == "budget"
    assert res.nfev == 3_000


def test_status_converged_when_restarts_stop_improving():
    res = minimize(sphere(2), max_evals=2_000_000, seed=0)
    assert res.status == CONVERGED and res.success, res.message
    assert res.nfev < 2_000_000
    assert len(res.restarts) >= 4 and res.restarts[-1] in ("tolx", "tolfun")
    assert np.max(np.abs(res.x - 0.3)) < 1e-11


def test_status_stalled_when_restarts_stall():
    # A rugged objective of ten levels (0.0 .. 0.9, hashed from x): the best level is found at
    # once, the generations never agree (no tolfun) and nothing improves (every restart stalls).
    def levels(X):
        h = np.sin(X @ np.array([12.9898, 78.233, 37.719]) * 43758.5453) * 1e4
        return np.floor((h - np.floor(h)) * 10) / 10

    prob = Problem(("a", "b", "c"), -np.ones(3), np.ones(3), levels)
    res = minimize(prob, max_evals=3_000_000, seed=0)
    assert res.status == STALLED and not res.success, res.message
    assert res.fun == 0.0 and res.restarts[-1] == "stall" and res.nfev < 3_000_000
