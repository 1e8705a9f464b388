"""Work spread over processes gives byte-identical results whatever the number of workers."""

from __future__ import annotations

import numpy as np

from cadgen.design import load_design
from cadgen.optimize.engine import minimize
from cadgen.optimize.problems import kinetic_problem
from cadgen.parallel import RowPool, chunk_bounds, map_ordered

from .conftest import TEMPLATES


def test_chunks_depend_on_the_batch_size_only():
    for n in (1, 15, 16, 17, 64, 100, 4096):
        bounds = chunk_bounds(n)
        assert bounds[0][0] == 0 and bounds[-1][1] == n
        assert all(a < b for a, b in bounds) and all(b == c for (_, b), (c, _) in zip(bounds, bounds[1:]))
    assert len(chunk_bounds(64)) == 2 and len(chunk_bounds(20)) == 1


def test_row_pool_matches_serial_evaluation():
    def fn(X):
        return np.sin(X).sum(axis=1), X[:, 0] * 2.0

    X = np.random.default_rng(0).random((100, 5))
    with RowPool(fn, workers=1) as one, RowPool(fn, workers=2) as two:
        a, b = one(X), two(X)
    for u, v in zip(a, b):
        assert np.array_equal(u, v)


def test_kinetic_search_is_byte_identical_on_one_and_two_workers():
    # The exits' feasibility rule leaves a small feasible region for default.toml (its own routing
    # points violate it): with seed 5 CMA-ES first reaches it after 3,000 evaluations, so the
    # search gets 6,000 (about 1 s) and the comparison is between two real results.
    problem = kinetic_problem(load_design(TEMPLATES / "default.toml")).problem
    one = minimize(problem, max_evals=6_000, seed=5, workers=1)
    two = minimize(problem, max_evals=6_000, seed=5, workers=2)
    assert one.x.tobytes() == two.x.tobytes() and one.fun == two.fun
    assert one.nfev == two.nfev and one.history[-1][::2] == two.history[-1][::2]


def test_map_ordered_keeps_job_order():
    assert map_ordered(lambda k: k * k, list(range(7)), workers=2) == [k * k for k in range(7)]
