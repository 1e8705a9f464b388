"""The optimization engine, the results database and the kinetics optimize CLI."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.errors import CadgenError
from cadgen.kinetics.cost import evaluate_design
from cadgen.optimize.engine import Problem, minimize
from cadgen.optimize.problems import kinetic_problem, kinetic_violation

from .conftest import TEMPLATES

PAPER = TEMPLATES / "velo-paper.toml"


def sphere_problem(dim=5, centre=0.3):
    return Problem(names=tuple(f"x{i}" for i in range(dim)), lower=-np.ones(dim), upper=np.ones(dim),
                   objective=lambda X: np.sum((X - centre) ** 2, axis=1))


def rosenbrock_problem():
    def f(X):
        return np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)

    return Problem(names=("a", "b", "c"), lower=-2 * np.ones(3), upper=2 * np.ones(3), objective=f)


@pytest.mark.parametrize("method", ["cmaes", "lbfgs", "paper"])
def test_each_method_finds_the_sphere_optimum(method):
    # 10,000 evaluations: L-BFGS spends whatever it is given on new starts (40,000 cost it 3.6 s
    # of CPU for the same point); every method is within 1e-11 of the optimum (paper: 0.006).
    res = minimize(sphere_problem(), method=method, max_evals=10_000, seed=1)
    # The paper's descent moves on a 1 % grid of the range (0.02 here), so it stops within a step.
    tol = 0.02 if method == "paper" else 1e-3
    np.testing.assert_allclose(res.x, 0.3, atol=tol)
    assert res.nfev <= 10_000 and res.method == method


@pytest.mark.parametrize("method", ["cmaes", "lbfgs"])
def test_rosenbrock_valley(method):
    # 20,000 evaluations (both methods spend all they are given): |x - 1| is 1e-10 (cmaes) and
    # 1.3e-6 (lbfgs) there; 150,000 cost L-BFGS 20 s of CPU for no change the test can see.
    res = minimize(rosenbrock_problem(), method=method, max_evals=20_000, seed=2)
    np.testing.assert_allclose(res.x, 1.0, atol=2e-2)
    assert res.fun < 1e-3


def test_constrained_optimum_on_the_boundary_and_never_infeasible():
    # Minimise the sphere around 0.3 subject to x0 <= 0: the optimum is x0 = 0, others 0.3.
    base = sphere_problem(3)
    prob = Problem(names=base.names, lower=base.lower, upper=base.upper, objective=base.objective,
                   violation=lambda X: np.maximum(X[:, 0], 0.0))
    seen = []
    res = minimize(prob, method="cmaes", max_evals=30_000, seed=0,
                   on_improve=lambda x, f, nfev, wall_s: seen.append(x.copy()))
    assert res.x[0] <= 0.0
    assert all(x[0] <= 0.0 for x in seen)
    np.testing.assert_allclose(res.x, [0.0, 0.3, 0.3], atol=2e-3)


def test_no_feasible_point_is_an_error():
    prob = Problem(names=("x",), lower=np.zeros(1), upper=np.ones(1),
                   objective=lambda X: X[:, 0], violation=lambda X: np.ones(len(X)))
    with pytest.raises(CadgenError, match="no feasible design"):
        minimize(prob, method="cmaes", max_evals=500, seed=0)


def test_same_seed_and_evaluation_budget_give_the_same_result():
    a = minimize(rosenbrock_problem(), method="cmaes", max_evals=5000, seed=3)
    b = minimize(rosenbrock_problem(), method="cmaes", max_evals=5000, seed=3)
    assert a.fun == b.fun and np.array_equal(a.x, b.x) and a.nfev == b.nfev


def test_kinetic_rules_reject_infeasible_designs():
    d = load_design(PAPER)
    p = np.array(d.kinetic_vector())
    assert kinetic_violation(p, d)[0] == 0.0  # Table II itself satisfies every rule
    inside_mandrel = p.copy()
    inside_mandrel[4:6] = [-1.0, 0.5]  # t2 right at the distal joint, inside the 3.2 mm mandrel
    close_points = p.copy()
    close_points[2:4] = [-8.6, 0.9]  # t1 1 mm from t2
    thin_wall = p.copy()
    thin_wall[7] = -7.5  # t3 beyond the boss of the 7 mm distal link
    over_wound = p.copy()
    over_wound[9] = 6.0  # 6 rad pretension + 80 deg travel > one full turn
    v = kinetic_violation(np.array([inside_mandrel, close_points, thin_wall, over_wound]), d)
    assert np.all(v > 0)


def test_kinetic_search_returns_feasible_design_better_than_table_ii():
    d = load_design(PAPER)
    search = kinetic_problem(d)
    res = minimize(search.problem, method="cmaes", max_evals=20_000, seed=0)
    best = search.design_for(res.x)
    assert kinetic_violation(np.array(best.kinetic_vector()), best)[0] == 0.0
    assert evaluate_design(best).S == pytest.approx(res.fun, rel=1e-12)
    assert res.fun < evaluate_design(d).S


def test_optimized_template_loads_and_evaluates_to_the_stored_s(tmp_path):
    out = tmp_path / "best.toml"
    db = tmp_path / "r.sqlite"
    result = CliRunner().invoke(cli, ["kinetics", "optimize", str(PAPER), "--max-evals", "8000",
                                      "--seed", "4", "--db", str(db), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert set(data) >= {"best_S", "params", "evaluations", "wall_s", "method", "seed"}
    # The written template is at manufacturing precision; its S is reported as out_S and moves
    # by the rounding only (1.1e-4 relative here).
    again = evaluate_design(load_design(out))
    assert again.S == data["out_S"]
    assert data["out_S"] == pytest.approx(data["best_S"], rel=1e-3)
    listed = CliRunner().invoke(cli, ["kinetics", "best", "--db", str(db), "--json"])
    assert json.loads(listed.stdout)[0]["S"] == pytest.approx(data["best_S"])


def _cmd(db, seed, max_evals):
    return [sys.executable, "-m", "cadgen", "kinetics", "optimize", str(PAPER), "--db", str(db),
            "--seed", str(seed), "--max-evals", str(max_evals), "--json"]


def _stored(db):
    with sqlite3.connect(db) as c:
        return c.execute("SELECT id, value FROM designs ORDER BY id").fetchall()


def test_database_survives_sigkill_and_the_same_command_resumes(tmp_path):
    db = tmp_path / "r.sqlite"
    cmd = _cmd(db, 5, 50_000)  # ~10 s of work on an idle core; killed after its first designs
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline:
        time.sleep(0.3)
        if db.exists():
            try:
                if len(_stored(db)) >= 3:
                    break
            except sqlite3.OperationalError:
                pass
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    before = _stored(db)
    assert len(before) >= 3
    with sqlite3.connect(db) as c:
        status, nfev_before = c.execute("SELECT status, nfev FROM runs").fetchone()
    assert status == "running"  # killed mid-run

    # Exactly the same command again: it resumes run 1 and spends what is left of its budget.
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["resumed"] is True and data["run_id"] == 1
    after = _stored(db)
    assert after[: len(before)] == before  # nothing stored was lost or changed
    assert data["best_S"] <= min(v for _i, v in before) + 1e-12
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT status FROM runs WHERE id=1").fetchone()[0] == "done"
    assert data["evaluations"] < 50_000  # only the rest of the budget was spent
    assert nfev_before > 0


def test_two_runs_can_write_one_database_at_once(tmp_path):
    db = tmp_path / "shared.sqlite"
    procs = [subprocess.Popen(_cmd(db, seed, 20_000), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for seed in (1, 2)]  # 20,000 each: seconds of work side by side
    outs = [p.communicate(timeout=180) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    results = [json.loads(o[0]) for o in outs]
    with sqlite3.connect(db) as c:
        runs = c.execute("SELECT id, status FROM runs ORDER BY id").fetchall()
        per_run = dict(c.execute("SELECT run_id, COUNT(*) FROM designs GROUP BY run_id").fetchall())
        best = dict(c.execute("SELECT run_id, MIN(value) FROM designs GROUP BY run_id").fetchall())
    assert [s for _i, s in runs] == ["done", "done"]
    assert all(per_run[r["run_id"]] == r["stored_designs"] > 0 for r in results)
    for r in results:
        assert best[r["run_id"]] == pytest.approx(r["best_S"])


def test_parallel_workers_share_the_budget_and_the_database(tmp_path):
    db = tmp_path / "w.sqlite"
    out = tmp_path / "best.toml"
    result = CliRunner().invoke(cli, ["kinetics", "optimize", str(PAPER), "--max-evals", "16000",
                                      "--workers", "2", "--seed", "7", "--db", str(db),
                                      "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["evaluations"] <= 16000
    assert data["stored_designs"] > 0
    best = load_design(out)
    assert evaluate_design(best).S == data["out_S"]
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT COUNT(*), MIN(value) FROM designs").fetchone()[1] == pytest.approx(data["best_S"])
