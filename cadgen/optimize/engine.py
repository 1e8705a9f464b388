"""One optimization engine for every stage: a problem object, methods, a result record.

A :class:`Problem` is a box-bounded, batched minimisation: ``objective(X)`` takes an (N, d) array
and returns N values (lower is better); ``violation(X)`` (optional) returns how far each row is
from feasible (0 = feasible). Infeasible rows are never returned as a result.

Methods (``minimize(..., method=...)``):

* ``paper``: the paper's baseline (Sec. III-D, and the authors' 2011 code): uniform random seeds
  (not the template's values); a seed scoring below a gate starts a descent that tries +-1 % of each parameter's range and
  keeps the best move, until no move improves.
* ``cmaes``: batched CMA-ES in the unit box with restarts (population doubled at each restart),
  each restart ending on the standard stop rules and followed by a short, capped coordinate
  polish; the search ends by itself once restarts stop improving the best. The default, chosen by measurement (docs/optimize.md,
  ``bench/kinetics_opt.py``).
* ``lbfgs``: multi-start L-BFGS-B on the objective (log-scaled when positive) with batched
  central-difference gradients.

Budgets: ``budget_s`` (wall clock) and/or ``max_evals`` (objective rows); the result's
``status`` says whether the budget, convergence or a stall ended the search. A wall budget makes
the result depend on the machine's speed; use ``max_evals`` where reproducibility matters.
"""

from __future__ import annotations

import math
import time
from collections import deque
from functools import partial
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import CadgenError
from ..parallel import RowPool
from ..progress import search_progress

Objective = Callable[[np.ndarray], np.ndarray]
METHODS = ("default", "cmaes", "lbfgs", "paper")
DEFAULT_METHOD = "cmaes"
INFEASIBLE = 1e9  # penalty base for infeasible points; every objective here stays far below it
TOL_X = 1e-12  # CMA-ES restart ends when its steps are below this (unit box)
TOL_FUN = 1e-12  # ... or its best values over the window vary less than this (relative)
STALL_RTOL = 1e-12  # a restart's best must improve by this (relative) to reset its stall count
GAIN_RTOL, GAIN_ATOL = 1e-9, 1e-15  # what a restart must improve the overall best by to count
POLISH_MAX_ITER = 40  # pattern-polish batches after each restart


@dataclass(frozen=True)
class Problem:
    """A box-bounded batched minimisation problem."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    objective: Objective
    violation: Objective | None = None
    x0: np.ndarray | None = None  # optional starting points, shape (d,) or (k, d)
    #: optional X -> (objective, violation) in one call, for a problem whose two share work; it
    #: must give exactly what objective and violation give
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None

    def __post_init__(self):
        lo = np.asarray(self.lower, dtype=float)
        hi = np.asarray(self.upper, dtype=float)
        if lo.shape != (len(self.names),) or hi.shape != lo.shape:
            raise ValueError("lower/upper must have one entry per parameter name")
        if np.any(~(hi > lo)):
            bad = [n for n, a, b in zip(self.names, lo, hi) if not b > a]
            raise CadgenError(f"optimizer bounds: upper must exceed lower for {', '.join(bad)}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @property
    def dim(self) -> int:
        return len(self.names)

    def feasible(self, X: np.ndarray) -> np.ndarray:
        """(N,) bool: rows that satisfy every feasibility rule."""
        if self.violation is None:
            return np.ones(len(X), dtype=bool)
        return np.asarray(self.violation(X)) <= 0.0


#: Result status codes (scipy-like): why the search ended.
CONVERGED, BUDGET, STALLED = 0, 1, 2
STATUS_NAMES = {CONVERGED: "converged", BUDGET: "budget", STALLED: "stalled"}


@dataclass(frozen=True)
class OptimizeResult:
    """The best feasible point found and how it was found.

    ``status`` says why the search ended: CONVERGED (0, the method's own convergence test held:
    for cmaes, ``patience`` restarts in a row converged without improving the best), BUDGET (1,
    the evaluation or wall budget ran out first) or STALLED (2, restarts in a row stopped making
    progress without meeting the tolerances). ``success`` is True only for CONVERGED.
    ``restarts`` lists each finished restart's stop reason (cmaes only).
    """

    x: np.ndarray
    fun: float
    names: tuple[str, ...]
    nfev: int
    wall_s: float
    method: str
    seed: int
    message: str
    history: tuple[tuple[int, float, float], ...] = ()  # (nfev, wall_s, best) at each improvement
    status: int = BUDGET
    restarts: tuple[str, ...] = ()

    @property
    def success(self) -> bool:
        return self.status == CONVERGED

    @property
    def status_name(self) -> str:
        return STATUS_NAMES[self.status]

    @property
    def params(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.x)}

    def time_to_reach(self, target: float) -> float | None:
        """Wall seconds until the best value first reached ``target`` (None if never)."""
        for _nfev, wall, best in self.history:
            if best <= target:
                return wall
        return None


def _objective_and_violation(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(objective, violation) of the rows X; what each worker of a RowPool computes."""
    if problem.evaluate is not None:
        f, v = problem.evaluate(X)
        return np.asarray(f, dtype=float), np.asarray(v, dtype=float)
    f = np.asarray(problem.objective(X), dtype=float)
    v = np.zeros(len(X)) if problem.violation is None else np.asarray(problem.violation(X), dtype=float)
    return f, v


class _Stop(Exception):
    """Raised inside a method when the budget is used up."""


class _Finished(Exception):
    """Raised inside a method that ends by itself (status CONVERGED or STALLED)."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass
class _Tracker:
    """Counts evaluations, keeps the best feasible point, enforces the budget."""

    problem: Problem
    budget_s: float | None
    max_evals: int | None
    progress: Callable[[float, int, float], None] | None
    on_improve: Callable[[np.ndarray, float, int, float], None] | None
    rows: Callable[[np.ndarray], tuple] | None = None  # X -> (objective, violation), chunked
    start: float = field(default_factory=time.perf_counter)
    nfev: int = 0
    best_x: np.ndarray | None = None
    best_f: float = math.inf
    history: list = field(default_factory=list)
    restarts: list = field(default_factory=list)  # stop reason of each finished restart
    last_violation: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _last_progress: float = 0.0

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def exhausted(self) -> bool:
        if self.max_evals is not None and self.nfev >= self.max_evals:
            return True
        return self.budget_s is not None and self.elapsed() >= self.budget_s

    def evaluate(self, U: np.ndarray) -> np.ndarray:
        """Objective of unit-box points U (N, d); infeasible rows get inf. Raises _Stop at budget."""
        if self.exhausted():
            raise _Stop
        U = np.atleast_2d(U)
        truncated = False
        if self.max_evals is not None and len(U) > self.max_evals - self.nfev:
            # Spend what is left of the budget on the first rows, then stop.
            U = U[: self.max_evals - self.nfev]
            truncated = True
        X = self.problem.lower + U * (self.problem.upper - self.problem.lower)
        # The violation is computed once per batch; penalised() reuses it for the infeasible rows.
        f, self.last_violation = (self.rows or partial(_objective_and_violation, self.problem))(X)
        f = np.array(f, dtype=float)
        ok = (self.last_violation <= 0.0) & np.isfinite(f)
        f[~ok] = np.inf
        self.nfev += len(U)
        i = int(np.argmin(f))
        if f[i] < self.best_f:
            self.best_f = float(f[i])
            self.best_x = X[i].copy()
            now = self.elapsed()
            self.history.append((self.nfev, now, self.best_f))
            if self.on_improve is not None:
                self.on_improve(self.best_x, self.best_f, self.nfev, now)
        now = self.elapsed()
        if self.progress is not None and now - self._last_progress >= 0.2:
            self._last_progress = now
            self.progress(self.best_f, self.nfev, now)
        if truncated:
            raise _Stop
        return f

    def penalised(self, U: np.ndarray) -> np.ndarray:
        """Like evaluate, but infeasible rows get INFEASIBLE * (1 + violation): always worse than
        any feasible value, and ordered by how far they are from feasibility."""
        f = self.evaluate(U)
        bad = ~np.isfinite(f)
        if np.any(bad):
            v = self.last_violation[bad]
            f = f.copy()
            f[bad] = INFEASIBLE * (1.0 + np.nan_to_num(v, nan=1e3, posinf=1e3))
        return f


# --------------------------------------------------------------------------------------------
# Methods (all work in the unit box [0, 1]^d)


def _start_points(problem: Problem) -> np.ndarray:
    if problem.x0 is None:
        return np.empty((0, problem.dim))
    x0 = np.atleast_2d(np.asarray(problem.x0, dtype=float))
    return np.clip((x0 - problem.lower) / (problem.upper - problem.lower), 0.0, 1.0)


def _reflect(U: np.ndarray) -> np.ndarray:
    """Fold points back into the unit box by mirroring at its faces."""
    U = np.mod(U, 2.0)
    return np.where(U > 1.0, 2.0 - U, U)


def _coordinate_polish(tr: _Tracker, u: np.ndarray, fu: float, step: float, min_step: float,
                       max_iter: int = POLISH_MAX_ITER) -> tuple[np.ndarray, float]:
    """Batched pattern search: try +-step on every coordinate at once, keep the best, halve on
    failure; at most ``max_iter`` batches (2d points each), so that a long valley cannot eat the
    budget (on 16-D Rosenbrock an uncapped polish used 80 % of it)."""
    d = u.size
    eye = np.eye(d)
    for _ in range(max_iter):
        if step < min_step:
            break
        cand = _reflect(np.concatenate([u + step * eye, u - step * eye]))
        f = tr.evaluate(cand)
        j = int(np.argmin(f))
        if f[j] < fu:
            u, fu = cand[j], float(f[j])
        else:
            step *= 0.5
    return u, fu


def _improves(f: float, best: float, rtol: float, atol: float = 0.0) -> bool:
    """Is ``f`` better than ``best`` by more than ``rtol * |best| + atol``? Any finite value
    improves on inf (the naive ``best - rtol * inf`` is NaN, and a comparison with NaN is False)."""
    if not math.isfinite(best):
        return f < best
    return f < best - rtol * abs(best) - atol


def _restart_stop(*, sigma: float, D: np.ndarray, stall: int, stall_limit: int,
                  window: deque, f_gen: np.ndarray, tol_fun: float) -> str | None:
    """Why a CMA-ES restart should end now, or None (standard termination criteria)."""
    if sigma * D.max() < TOL_X:
        return "tolx"
    if D.max() / D.min() > 1e7:  # condition number of C above 1e14
        return "condition"
    spread = max(max(window), float(f_gen.max())) - min(min(window), float(f_gen.min()))
    if len(window) == window.maxlen and spread <= tol_fun * max(abs(min(window)), 1e-300):
        return "tolfun"
    if stall > stall_limit:
        return "stall"
    return None


def _cmaes(tr: _Tracker, rng: np.random.Generator, *, popsize: int = 64, sigma0: float = 0.3,
           patience: int = 3) -> None:
    """Batched CMA-ES with IPOP restarts (Hansen's standard update rules), in the unit box.

    A restart ends on the standard criteria (tolx, tolfun over a window of 10 + 30 d / lambda
    generations, covariance conditioning, or no improvement of its best by a relative 1e-12 for
    30 + 10 d generations); its best point is polished, and the next restart doubles the
    population. After ``patience`` restarts in a row that did not improve the overall best the
    search ends: CONVERGED if the last of them converged (tolx/tolfun), STALLED otherwise.
    """
    d = tr.problem.dim
    starts = list(_start_points(tr.problem))
    lam = max(popsize, 4 + int(3 * math.log(d)))
    without_gain = 0
    while True:
        best_before = tr.best_f
        mean = starts.pop(0) if starts else rng.random(d)
        sigma = sigma0
        mu = lam // 2
        w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        w /= w.sum()
        mueff = 1.0 / np.sum(w * w)
        cc = (4 + mueff / d) / (d + 4 + 2 * mueff / d)
        cs = (mueff + 2) / (d + mueff + 5)
        c1 = 2 / ((d + 1.3) ** 2 + mueff)
        cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((d + 2) ** 2 + mueff))
        damps = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (d + 1)) - 1) + cs
        chi_n = math.sqrt(d) * (1 - 1 / (4 * d) + 1 / (21 * d * d))
        pc = np.zeros(d)
        ps = np.zeros(d)
        B = np.eye(d)
        D = np.ones(d)
        C = np.eye(d)
        best_restart = math.inf
        stall = 0
        gen = 0
        window: deque = deque(maxlen=10 + math.ceil(30 * d / lam))
        while True:
            gen += 1
            Z = rng.standard_normal((lam, d))
            Y = Z @ (B * D).T
            U = _reflect(mean + sigma * Y)
            f = tr.penalised(U)
            order = np.argsort(f, kind="stable")[:mu]
            # Use the steps actually taken (after reflection) so the update sees the real points.
            Ysel = (U[order] - mean) / sigma
            old = mean
            mean = mean + sigma * (w @ Ysel)
            ymean = (mean - old) / sigma
            invsqrt = B @ np.diag(1 / D) @ B.T
            ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * (invsqrt @ ymean)
            hsig = np.linalg.norm(ps) / math.sqrt(1 - (1 - cs) ** (2 * gen)) / chi_n < 1.4 + 2 / (d + 1)
            pc = (1 - cc) * pc + hsig * math.sqrt(cc * (2 - cc) * mueff) * ymean
            C = ((1 - c1 - cmu) * C + c1 * (np.outer(pc, pc) + (1 - hsig) * cc * (2 - cc) * C)
                 + cmu * (Ysel.T * w) @ Ysel)
            sigma *= math.exp((cs / damps) * (np.linalg.norm(ps) / chi_n - 1))
            C = np.triu(C) + np.triu(C, 1).T
            evals, B = np.linalg.eigh(C)
            D = np.sqrt(np.maximum(evals, 1e-20))
            fbest = float(f[order[0]])
            window.append(fbest)
            if _improves(fbest, best_restart, STALL_RTOL):
                best_restart, stall = fbest, 0
            else:
                stall += 1
            reason = _restart_stop(sigma=sigma, D=D, stall=stall, stall_limit=30 + 10 * d,
                                   window=window, f_gen=f, tol_fun=TOL_FUN)
            if reason is not None:
                break
        # Polish the best point before moving on, then restart with a larger population.
        if tr.best_x is not None:
            u = (tr.best_x - tr.problem.lower) / (tr.problem.upper - tr.problem.lower)
            _coordinate_polish(tr, u, tr.best_f, step=0.01, min_step=1e-5)
        tr.restarts.append(reason)
        without_gain = 0 if _improves(tr.best_f, best_before, GAIN_RTOL, GAIN_ATOL) else without_gain + 1
        if patience and without_gain >= patience:
            if reason in ("tolx", "tolfun"):
                raise _Finished(CONVERGED, f"converged: {patience} restarts in a row found nothing "
                                           f"better (last ended on {reason})")
            raise _Finished(STALLED, f"stalled: {patience} restarts in a row found nothing better "
                                     f"(last ended on {reason})")
        lam = min(2 * lam, 4096)


def _paper(tr: _Tracker, rng: np.random.Generator, *, gate: float | None = None, start: str = "random") -> None:
    """Uniform random seeds; seeds below the gate get a +-1 %-of-range best-move descent.

    ``start = "template"`` makes the problem's starting point (``Problem.x0``, the template) the
    first seed, as the paper's descent can start from a given design; the uniform seeds follow.

    Feasibility rules enter as the same penalty the other methods use (the paper's search had
    none), so a descent can walk out of an infeasible region. Without a ``gate`` the first
    seed's score is the gate.
    """
    if start not in ("random", "template"):
        raise CadgenError(f"--start = {start!r}: must be 'random' or 'template'")
    first = list(_start_points(tr.problem)) if start == "template" else []
    if start == "template" and not first:
        raise CadgenError("--start = template: the template's point lies outside the search bounds")
    d = tr.problem.dim
    eye = np.eye(d)
    gate_value = gate
    while True:
        u = first.pop(0) if first else rng.random(d)
        fu = float(tr.penalised(u[None, :])[0])
        if gate_value is None:
            gate_value = fu
        if fu > gate_value:
            continue
        while True:
            cand = np.clip(np.concatenate([u + 0.01 * eye, u - 0.01 * eye]), 0.0, 1.0)
            f = tr.penalised(cand)
            j = int(np.argmin(f))
            if f[j] < fu:
                u, fu = cand[j], float(f[j])
            else:
                break


def _lbfgs(tr: _Tracker, rng: np.random.Generator, *, h: float = 1e-6, starts_per_batch: int = 512) -> None:
    """Multi-start L-BFGS-B on log(objective) with batched central-difference gradients."""
    from scipy.optimize import minimize as sp_minimize

    d = tr.problem.dim
    eye = np.eye(d)
    starts = list(_start_points(tr.problem))

    def transform(f):
        return np.where(f > 0, np.log(np.maximum(f, 1e-300)), f)

    def fun_grad(u):
        pts = np.concatenate([u[None, :], u + h * eye, u - h * eye])
        f = transform(tr.penalised(np.clip(pts, 0.0, 1.0)))
        g = (f[1:d + 1] - f[d + 1:]) / (2 * h)
        return float(f[0]), g

    while True:
        if starts:
            u0 = starts.pop(0)
        else:
            cand = rng.random((starts_per_batch, d))
            u0 = cand[int(np.argmin(tr.penalised(cand)))]
        sp_minimize(fun_grad, u0, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                    options={"maxiter": 300})


_IMPL = {"cmaes": _cmaes, "paper": _paper, "lbfgs": _lbfgs}


def check_budget(budget_s: float | None, max_evals: int | None) -> None:
    """A wall budget must be finite and > 0 (``nan`` never runs out), an evaluation budget >= 1."""
    if budget_s is not None and not (isinstance(budget_s, (int, float, np.floating)) and math.isfinite(budget_s)
                                     and budget_s > 0):
        raise CadgenError(f"--budget-s = {budget_s!r}: must be a finite number of seconds > 0")
    if max_evals is not None and not (isinstance(max_evals, (int, np.integer)) and max_evals >= 1):
        raise CadgenError(f"--max-evals = {max_evals!r}: must be an integer >= 1")


def minimize(problem: Problem, *, method: str = "default", budget_s: float | None = None,
             seed: int = 0, max_evals: int | None = None,
             progress: Callable[[float, int, float], None] | None = None,
             on_improve: Callable[[np.ndarray, float, int, float], None] | None = None,
             workers: int | None = None, **options) -> OptimizeResult:
    """Minimise ``problem`` with ``method`` until the budget is used; return the best feasible point.

    ``progress(best, nfev, elapsed_s)`` is called a few times a second; ``on_improve(x, f, nfev,
    elapsed_s)`` on every new best, with the evaluations and seconds spent when it was found
    (e.g. to store it). Each batch is evaluated in fixed chunks on ``workers`` processes (default
    :func:`cadgen.parallel.default_workers`); the result does not depend on the number of
    workers. Raises CadgenError if no feasible point was found.
    """
    if method == "default":
        method = DEFAULT_METHOD
    if method not in _IMPL:
        raise CadgenError(f"--method = {method!r}: must be one of {', '.join(METHODS)}")
    if budget_s is None and max_evals is None:
        raise ValueError("give budget_s or max_evals")
    check_budget(budget_s, max_evals)
    rng = np.random.default_rng(seed)
    progress = progress or search_progress()
    status, message = BUDGET, "budget used"
    with RowPool(partial(_objective_and_violation, problem), workers) as pool:
        tr = _Tracker(problem, budget_s, max_evals, progress, on_improve, rows=pool)
        try:
            _IMPL[method](tr, rng, **options)
            status, message = CONVERGED, "converged"
        except _Finished as done:
            status, message = done.status, done.message
        except _Stop:
            pass
    if tr.best_x is None:
        raise CadgenError(f"optimizer ({method}): no feasible design found in {tr.nfev} evaluations; "
                          "widen the bounds or relax the fabrication limits")
    if progress is not None:
        progress(tr.best_f, tr.nfev, tr.elapsed())
    return OptimizeResult(
        x=tr.best_x, fun=tr.best_f, names=problem.names, nfev=tr.nfev, wall_s=tr.elapsed(),
        method=method, seed=seed, message=message, history=tuple(tr.history),
        status=status, restarts=tuple(tr.restarts),
    )
