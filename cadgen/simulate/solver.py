"""Equilibrium of a two-joint finger under unilateral constraints, found by following the flow.

The finger is a 2-DOF system with a generalized torque field tau(theta) (N·mm, flexion positive)
and unilateral constraints g_i(theta) >= 0 (joint stops, the passive tendon, contacts), each
pushing back with a generalized force lambda_i * grad g_i, lambda_i >= 0. An equilibrium solves
the complementarity problem

    tau(theta) + sum_i lambda_i grad g_i = 0,   g_i >= 0,   lambda_i >= 0,   lambda_i g_i = 0.

With tendon friction the field is not the gradient of a potential, so there is no energy to
minimise. Instead the solver follows the overdamped flow theta' = tau + constraint forces (what a
slowly moving, heavily damped finger does) with pseudo-transient continuation: each iteration
is an implicit step (s I - J) delta = tau + G^T lambda, solved exactly as a small linear
complementarity problem over the linearised constraints (active-set enumeration: with two
joints at most two independent constraints can be active). The curvature term lambda_i H_i
(constraint Hessians weighted by the last multipliers, the Hessian of the Lagrangian) is what
makes a rolling contact converge like Newton's method; without it the constraint force's
change of direction is invisible to the step and the iteration crawls or cycles. A large s is a short, safe flow step;
s shrinks towards Newton's method as the step converges, so the iteration lands on the stable
equilibrium the flow reaches from the starting pose. A snap (the branch of equilibria ending) is
simply a long flow to a distant equilibrium; the caller sees it as a jump of the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Callable

import numpy as np

from ..errors import CadgenError

MAX_STEP_RAD = np.radians(3.0)  # trust region of one flow step
RESIDUAL_TOL_NMM = 1e-7  # torque balance at convergence, N·mm
STEP_TOL_RAD = 1e-10
GAP_TOL = 1e-9  # linearised constraint slack accepted as satisfied (rad or mm)
S0_FRACTION = 0.1  # first pseudo-time stiffness, per unit of the largest torque gradient


@dataclass(frozen=True)
class Constraint:
    """One unilateral constraint g(theta) >= 0 evaluated at a pose: value, gradient and (for
    curved constraints such as a link rolling on an object) the Hessian."""

    name: str
    gap: float  # rad for joint constraints, mm for contacts
    grad: np.ndarray  # (2,) d gap / d theta (per rad)
    hess: np.ndarray | None = None  # (2, 2) d2 gap / d theta2, None = linear in theta


@dataclass(frozen=True)
class Equilibrium:
    """Result of :func:`settle`."""

    theta: np.ndarray  # (2,) rad
    multipliers: dict[str, float]  # active constraint name -> lambda (N·mm per unit of gap)
    residual_nmm: float  # |tau + G^T lambda| at theta
    iterations: int
    converged: bool
    stable: bool  # reduced Jacobian on the free directions has only decaying modes
    escaped: bool = False  # the flow left the ``max_travel_rad`` box before converging


TorqueFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
ConstraintFn = Callable[[np.ndarray], list[Constraint]]


def solve_lcp(W: np.ndarray, q: np.ndarray, max_active: int) -> np.ndarray | None:
    """Solve w = W lam + q >= 0, lam >= 0, w.lam = 0 by enumerating active sets of size <=
    ``max_active`` (smallest sets first, in combination order). Returns lam or None if no active
    set works.

    The sets of one size are screened together (their determinants and solutions in one batch;
    the first that passes in order is the answer), with the very operations of one set at a time:
    numpy's det of one element goes through exp(log |w|), which math reproduces, and its solve
    of one equation is a division."""
    m = q.size
    if np.all(q >= -GAP_TOL):
        return np.zeros(m)
    for size in range(1, min(max_active, m) + 1):
        subsets = np.array(list(combinations(range(m), size)))
        Wss = W[subsets[:, :, None], subsets[:, None, :]]
        if size == 1:
            det = np.array([math.exp(math.log(abs(w))) if w != 0.0 else 0.0 for w in Wss[:, 0, 0].tolist()])
        else:
            det = np.abs(np.linalg.det(Wss))
        ok = ~(det < 1e-14 * np.maximum(1.0, np.abs(Wss).max(axis=(1, 2))) ** size)
        if not ok.any():
            continue
        rhs = -q[subsets[ok]]
        if size == 1:
            lam_sets = (rhs[:, 0] / Wss[ok, 0, 0])[:, None]
        else:
            lam_sets = np.linalg.solve(Wss[ok], rhs[..., None])[..., 0]
        for idx, lam_s in zip(subsets[ok], lam_sets):
            if np.any(lam_s < 0.0):
                continue
            lam = np.zeros(m)
            lam[idx] = lam_s
            w = W @ lam + q
            if np.all(w >= -GAP_TOL * (1.0 + np.abs(q))):
                return lam
    return None


def _curvature(cons: list[Constraint], lam: dict[str, float]) -> np.ndarray:
    """sum_i lambda_i H_i: how the constraint forces lambda_i grad g_i turn with theta (N·mm/rad)."""
    out = np.zeros((2, 2))
    for c in cons:
        if c.hess is not None and lam.get(c.name, 0.0) > 0.0:
            out += lam[c.name] * c.hess
    return out


def _free_basis(active_grads: list[np.ndarray]) -> np.ndarray:
    """Orthonormal basis (2, k) of the directions the active constraints leave free."""
    if not active_grads:
        return np.eye(2)
    G = np.array(active_grads)
    if np.linalg.matrix_rank(G) >= 2:
        return np.zeros((2, 0))
    g = G[0] / np.linalg.norm(G[0])
    return np.array([[-g[1]], [g[0]]])


def _max_growth(J: np.ndarray, basis: np.ndarray) -> float:
    """Largest eigenvalue of the symmetric part of J on the free directions (N·mm/rad); > 0 means
    the flow is repelled there, so an implicit step must keep s above it to follow the flow."""
    if basis.shape[1] == 0:
        return 0.0
    Jr = basis.T @ (0.5 * (J + J.T)) @ basis
    return float(np.linalg.eigvalsh(Jr).max())


def _reduced_stable(J: np.ndarray, active_grads: list[np.ndarray]) -> bool:
    """Is the equilibrium stable along the directions the active constraints leave free?"""
    basis = _free_basis(active_grads)
    if basis.shape[1] == 0:
        return True
    Jr = basis.T @ J @ basis
    return bool(np.all(np.linalg.eigvals(Jr).real < 0.0))


def settle(torque: TorqueFn, constraints: ConstraintFn, theta0, *, max_iter: int = 600,
           max_travel_rad: float | None = None) -> Equilibrium:
    """Follow the damped flow from ``theta0`` to an equilibrium (see the module docstring).

    ``torque(theta)`` returns (tau (2,), J (2, 2) = d tau / d theta); ``constraints(theta)``
    returns the constraints near ``theta``. ``theta0`` must satisfy them (within GAP_TOL). With
    ``max_travel_rad`` the flow stops (``escaped``) once a joint has moved farther than that.
    """
    theta = np.array(theta0, dtype=float)
    start = theta.copy()
    tau, J = torque(theta)
    scale = max(float(np.abs(J).max()), 1.0)
    s = S0_FRACTION * scale  # pseudo-time stiffness: large = cautious flow, small = Newton
    eye = np.eye(2)
    lam_named: dict[str, float] = {}
    residual = np.inf
    for it in range(1, max_iter + 1):
        cons = constraints(theta)
        G = np.array([c.grad for c in cons]).reshape(len(cons), 2)
        gaps = np.array([c.gap for c in cons])
        Jc = J + _curvature(cons, lam_named)
        while True:
            Q = s * eye - Jc
            try:
                Qinv = np.linalg.inv(Q)
            except np.linalg.LinAlgError:
                s *= 4.0
                continue
            u = Qinv @ tau
            lam = solve_lcp(G @ Qinv @ G.T, gaps + G @ u, max_active=2) if cons else np.zeros(0)
            if lam is None:
                s *= 4.0
                if s > 1e12 * scale:
                    raise CadgenError("simulation: no consistent set of active constraints "
                                      f"at theta = {np.degrees(theta).round(3).tolist()} deg")
                continue
            delta = u + Qinv @ (G.T @ lam)
            if np.linalg.norm(delta) > MAX_STEP_RAD:
                s *= 4.0
                continue
            break
        theta = theta + delta
        lam_named = {c.name: float(v) for c, v in zip(cons, lam) if v > 0.0}
        if max_travel_rad is not None and np.max(np.abs(theta - start)) > max_travel_rad:
            return Equilibrium(theta, lam_named, np.inf, it, False, False, escaped=True)
        tau_new, J_new = torque(theta)
        # Torque balance with the multipliers of this step (the generalized constraint forces).
        force = tau_new + (G.T @ lam if cons else 0.0)
        residual_new = float(np.linalg.norm(force))
        step = float(np.linalg.norm(delta))
        tau, J = tau_new, J_new
        Jc = J + _curvature(cons, lam_named)
        if residual_new < RESIDUAL_TOL_NMM * scale or (step < STEP_TOL_RAD and s <= scale):
            active = [c.grad for c in cons if lam_named.get(c.name, 0.0) > 0.0]
            return Equilibrium(theta, lam_named, residual_new, it, True, _reduced_stable(Jc, active))
        # Trust the local model more (towards Newton) while steps stay inside the trust region
        # (the loop above raises s when they do not), but never below the growth rate of a
        # repelling free direction, so that the step keeps following the flow rather than
        # heading for an unstable equilibrium.
        active = [c.grad for c in cons if lam_named.get(c.name, 0.0) > 0.0]
        floor = max(2.0 * _max_growth(Jc, _free_basis(active)), 1e-6 * scale)
        s = max(s * 0.3, floor) if step < 0.5 * MAX_STEP_RAD else max(s, floor)
        residual = residual_new
    cons = constraints(theta)
    active = [c.grad for c in cons if lam_named.get(c.name, 0.0) > 0.0]
    return Equilibrium(theta, lam_named, residual, max_iter, False,
                       _reduced_stable(J + _curvature(cons, lam_named), active))
