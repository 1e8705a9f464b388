"""Work spread over processes gives byte-identical results whatever the number of workers."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.errors import StageError
from cadgen.optimize.engine import minimize
from cadgen.optimize.problems import kinetic_problem
from cadgen.parallel import Background, RowPool, chunk_bounds, map_ordered, run_jobs
from cadgen.simexport.verify import run_verify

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


_POOL_THEN_WAIT = """
import sys, time
import numpy as np
from cadgen.parallel import RowPool
with RowPool(lambda X: (X.sum(axis=1),), workers=3) as pool:
    pool(np.ones((64, 2)))
    print(*(proc.pid for proc, _conn in pool._helpers), flush=True)
    time.sleep(60)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


def test_row_pool_helpers_end_when_their_parent_is_killed():
    """A search killed with SIGKILL (the resume test does it) must not leave its row helpers
    behind: each one sees its pipe end once the parent is gone, which needs the helper to have
    closed the parent's ends it inherited by the fork (its own and the earlier helpers')."""
    proc = subprocess.Popen([sys.executable, "-c", _POOL_THEN_WAIT], stdout=subprocess.PIPE, text=True)
    try:
        helpers = [int(p) for p in proc.stdout.readline().split()]
        assert len(helpers) == 2 and all(_alive(p) for p in helpers)
    finally:
        proc.kill()
        proc.wait()
    deadline = time.monotonic() + 10.0
    while any(_alive(p) for p in helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in helpers)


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


def test_run_jobs_takes_jobs_that_cannot_be_pickled():
    """Only job indices cross to the workers: a job may close over anything (here a lambda and
    a generator, neither of which pickles)."""
    gen = (k for k in range(3))
    jobs = [lambda: 1, lambda: type(gen).__name__, lambda: sum(range(10))]
    assert run_jobs(jobs, workers=2) == run_jobs(jobs, workers=1) == [1, "generator", 45]


def test_background_jobs_run_beside_this_process_and_keep_their_order():
    """Background jobs run on a worker while this process works; results() returns them in job
    order with their wall and CPU time; with one worker they run here, with the same results."""
    jobs = [lambda: sum(i * i for i in range(200_000)), lambda: "second", lambda: [3]]
    with Background(jobs, workers=2) as bg:
        here = sum(range(100_000))
        two = bg.results()
    with Background(jobs, workers=1) as bg1:
        one = bg1.results()
    assert here == 4_999_950_000
    assert one == two == [sum(i * i for i in range(200_000)), "second", [3]]
    assert bg.wall_s > 0 and bg.cpu_s > 0


def test_a_nice_background_runs_at_lower_priority_and_this_process_keeps_its_own():
    """Background(nice=N) lowers only its worker's priority by N (pictures nothing waits for
    must not take a core from the searches); this process's niceness is unchanged."""
    before = os.nice(0)
    with Background([lambda: os.nice(0)], workers=2, nice=5) as bg:
        (worker,) = bg.results()
    assert worker == min(before + 5, 19)
    assert os.nice(0) == before


def test_a_users_error_in_a_worker_arrives_whole():
    """A CadgenError raised by a worker's job (a failing gate check, say) reaches this process
    with its message and type."""
    def fail():
        raise StageError("build", "palm: wall thinner than 1.2 mm")

    with pytest.raises(StageError, match=r"^\[build\] palm: wall thinner than 1.2 mm$"):
        run_jobs([fail, lambda: 1], workers=2)  # the first job goes to a helper process


def test_the_first_jobs_go_to_helpers_and_this_process_takes_the_rest():
    """map_ordered forks workers - 1 helpers: the first job runs in one (a job this process must
    not run, an OpenGL render, is put first), this process takes jobs too; order is kept."""
    here = os.getpid()
    pids = run_jobs([os.getpid] + [lambda: (time.sleep(0.05), os.getpid())[1]] * 5, workers=2)
    assert pids[0] != here and here in pids[1:]
    assert map_ordered(lambda k: k * k, list(range(9)), workers=3) == [k * k for k in range(9)]


def test_verify_runs_are_identical_on_one_and_two_workers():
    """The MuJoCo check's runs (free closing only, to keep it short) on one and two workers."""
    design = load_design(TEMPLATES / "default.toml")
    one = run_verify(design, objects=(), workers=1)
    two = run_verify(design, objects=(), workers=2)
    assert one == two and one.to_json() == two.to_json()
