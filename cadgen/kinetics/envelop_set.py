"""The enveloping condition on the object set's contact poses, batched over designs.

The dims stage's closing model (:mod:`cadgen.dimensions.closing`) says where the set's objects
are touched: the proximal link stops at its first contact theta1_c, then the distal joint flexes
from the parallel pose (theta2 = 90 deg - theta1_c) until the distal link touches at theta2_c.
The model's own blocked poses (:mod:`.behaviour`) stop at Alg. 1's enveloping pose
theta2 = 180 deg - 2 theta1, far short of what a small object needs (at theta1 = 85 deg: 10 deg
against 84 deg for a 40 mm circle). For the finger to close on an object with only the force F =
(1 - ``behaviour.envelop_force_margin``) x f_envel, along the whole flex path

* tau2 > 0: the distal joint keeps flexing towards the object;
* tau1 > 0: the proximal link stays pressed on the object (a frictionless contact only pushes).

Once the distal link touches too, the grasp must *hold* (:mod:`cadgen.dimensions.hold`): with the
object fixed and both contacts frictionless, the distal contact's force lambda_d = tau2 / -m2
loads the proximal joint by lambda_d m1, and the proximal contact still pushes (lambda_p >= 0)
exactly when

    tau1 - r tau2 >= 0,    r = m1 / m2, the distal contact's lever ratio (geometry),

together with tau2 >= 0 (lambda_d >= 0). ``behaviour.envelop_poses_deg`` lists two kinds of pose:

* a *flex-path pose* ``[theta1, theta2]``: the path conditions above along its flex path;
* a *holding pose* ``[theta1, theta2, r]``: the hold rule at its contact point, at F and at
  f_envel (the torques are affine in the tendon force and lambda_p, lambda_d linear in them, so
  the two ends cover every force between them). Its flex path is the flex-path poses' business
  (the dims stage's reduction gives every theta1 band one that reaches past all its samples):
  checking every holding pose's path too cost 3 times the grid points on the paper set (604
  against 199 with 38 holding poses). The path condition min(tau1, tau2) > 0 at F is taken at
  every point of the grid, a holding pose's contact among them.

The margin is the worst over the paths of min(tau1, tau2) / |tau| at F and, at the contact points
of the holding poses, of (tau1 - r tau2) / (|tau1| + |r tau2|) and tau2 / |tau| at F and
f_envel (the holding margin of :mod:`cadgen.dimensions.hold`, the same sign as lambda_p and
lambda_d), all in [-1, 1] like the other conditions' margins. The poses are a reduced set the
dims stage writes (:mod:`cadgen.dimensions.envelop_poses`); every path is sampled on one shared
theta2 grid, at most ``FLEX_STEP_DEG`` apart, plus its own two ends (a pose's ends are nodes of
its own path only, so the points grow with the poses, not with their square); a holding pose is
one point of the grid.

Separable evaluation: the flexor's changes of direction before J1 (entry turn at t0, wrap on
mandrel 1) and its J1 arm depend on theta1 only; t1 and t2 both sit on the proximal link, so the
turn at t1 depends on theta1 only and the turn at t2, the wrap on mandrel 2 and the J2 arm on
theta2 only. The flexor is therefore computed at n1 + n2 - 1 poses (every theta1 at the first
theta2 node, every theta2 at the first theta1) and combined on the n1 x n2 grid with
angle2(i, j) = angle2(i, 0) + angle2(0, j) - angle2(0, 0); the springs and the extensor (not
separable: the extensor is slack below zero stretch) are evaluated on the grid itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .tendon import capstan
from .torques import ArmCorrection, flexor_sides, passive_torques

FLEX_STEP_DEG = 6.0


@dataclass(frozen=True)
class FlexGrid:
    """The contact poses on one theta2 grid (rad): ``inside[i, j]`` when theta2 node j lies on
    flex-path pose i's path from the parallel pose to its distal contact, or is holding pose i's
    contact; ``ratio[i]`` the pose's lever ratio m1 / m2 (nan: a flex-path pose)."""

    theta1: np.ndarray  # (n1,) the poses' proximal contact angles
    theta2: np.ndarray  # (n2,) the shared theta2 nodes, ascending
    inside: np.ndarray  # (n1, n2)
    ratio: np.ndarray | None = None  # (n1,)
    contact: np.ndarray | None = None  # (n1,) node index of each pose's distal contact

    @property
    def n_poses(self) -> int:
        return int(self.theta1.size)

    @property
    def n_points(self) -> int:
        return int(np.count_nonzero(self.inside))

    @property
    def n_held(self) -> int:
        """How many poses carry a lever ratio (the hold rule at their contact)."""
        return 0 if self.ratio is None else int(np.count_nonzero(np.isfinite(self.ratio)))

    def held_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, ratio): positions among the grid's points (``inside``, row-major) of the contacts
        of the poses with a lever ratio, and those ratios (computed once per grid: a search asks
        for them at every evaluation; do not modify them)."""
        return self._held_points

    @cached_property
    def _held_points(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.n_held:
            return np.zeros(0, dtype=int), np.zeros(0)
        rows = np.flatnonzero(np.isfinite(self.ratio))
        before = np.concatenate([[0], np.cumsum(np.count_nonzero(self.inside, axis=1))])
        within = np.cumsum(self.inside, axis=1)[rows, self.contact[rows]] - 1
        return before[rows] + within, self.ratio[rows]


def _pose_rows(poses_deg) -> np.ndarray:
    """(n, 3) theta1, theta2 deg and lever ratio (nan when a pose has none)."""
    return np.array([(p[0], p[1], p[2] if len(p) > 2 else np.nan) for p in poses_deg], dtype=float)


def flex_grid(poses_deg, *, step_deg: float = FLEX_STEP_DEG) -> FlexGrid | None:
    """The grid of the contact poses ``[(theta1_c, theta2_c[, lever_ratio]), ...]`` (deg); None when
    there are none."""
    if not len(poses_deg):
        return None
    rows = _pose_rows(poses_deg)
    t1, t2c = np.radians(rows[:, 0]), np.radians(rows[:, 1])
    held = np.isfinite(rows[:, 2])
    start = np.pi / 2 - t1
    lo, hi = float(np.min(np.where(held, t2c, start))), float(t2c.max())
    count = max(int(math.ceil((hi - lo) / math.radians(step_deg))), 1) + 1
    even = np.linspace(lo, hi, count)
    nodes = np.unique(np.concatenate([even, start[~held], t2c]))
    tol = 1e-12
    on_even = np.isin(nodes, even)
    within = (nodes[None, :] >= start[:, None] - tol) & (nodes[None, :] <= t2c[:, None] + tol)
    ends = (np.abs(nodes[None, :] - start[:, None]) <= tol) | (np.abs(nodes[None, :] - t2c[:, None]) <= tol)
    contact = np.searchsorted(nodes, t2c - tol)
    inside = np.where(held[:, None], np.arange(nodes.size)[None, :] == contact[:, None],
                      within & (on_even[None, :] | ends))
    return FlexGrid(t1, nodes, inside, rows[:, 2], contact)


@dataclass(frozen=True)
class GridTorques:
    """Torque components at the grid's points (``inside``, row-major) for N designs, arrays
    (N, points), as in :class:`cadgen.kinetics.torques.Torques` (moving regime)."""

    fric1: np.ndarray
    fric2: np.ndarray
    passive1: np.ndarray
    passive2: np.ndarray

    def moving(self, force):
        return force * self.fric1 + self.passive1, force * self.fric2 + self.passive2


def grid_torques(params, lengths, grid: FlexGrid, *, mu: float, entry, open_theta,
                 arm_correction: ArmCorrection | None = None) -> GridTorques:
    """The closing torques (friction ``mu``) at the grid's points, from the flexor's J1 side at
    the n1 theta1 and its J2 side at the n2 theta2 nodes (see the module docstring)."""
    P = np.atleast_2d(np.asarray(params, dtype=float))
    t1, t2 = grid.theta1, grid.theta2
    (seg1, turn0, turn1), _, _ = flexor_sides(P, lengths, t1, np.full(t1.size, t2[0]), entry=entry, j2=False)
    _, (seg2, turn2), _ = flexor_sides(P, lengths, np.full(t2.size, t1[0]), t2, entry=entry, j1=False)
    arm1, arm2 = seg1.arm, seg2.arm
    if arm_correction is not None:
        # The correction tabulates J1's arm over theta1 and J2's over theta2, each alone.
        arm1 = arm_correction.apply(t1, t1, arm1, arm1)[0]
        arm2 = arm_correction.apply(t2, t2, arm2, arm2)[1]
    i, j = np.nonzero(grid.inside)
    cut1 = capstan(turn0 + seg1.wrap, mu)
    cut2 = cut1[:, i] * capstan(turn1[:, i] + (turn2 + seg2.wrap)[:, j], mu)
    springs = [P[:, k, None] for k in range(8, 16)]
    passive1, passive2, _ = passive_torques(springs, t1[i], t2[j], open_theta)
    return GridTorques(fric1=(arm1 * cut1)[:, i], fric2=arm2[:, j] * cut2, passive1=passive1, passive2=passive2)


def set_margin(tq: GridTorques, force_n: float, grid: FlexGrid | None = None,
               full_force_n: float | None = None) -> np.ndarray:
    """(N,) worst min(tau1, tau2) / |tau| over the flex paths at the tendon force ``force_n`` and,
    given the ``grid`` and f_envel (``full_force_n``), the holding margin at the contacts of its
    poses with a lever ratio at both forces (see the module docstring)."""
    t1, t2 = tq.moving(force_n)
    margin = np.min(np.minimum(t1, t2) / np.maximum(np.hypot(t1, t2), 1e-12), axis=1)
    if grid is None or not grid.n_held:
        return margin
    k, r = grid.held_points()
    for force in (force_n, force_n if full_force_n is None else full_force_n):
        a, b = force * tq.fric1[:, k] + tq.passive1[:, k], force * tq.fric2[:, k] + tq.passive2[:, k]
        margin = np.minimum(margin, np.min(holding_margin(a, b, r), axis=1))
    return margin


def holding_margin(tau1, tau2, ratio) -> np.ndarray:
    """The grasp-holds margin at a contact with lever ratio ``ratio`` (module docstring): the
    worse of (tau1 - r tau2) / (|tau1| + |r tau2|), the sign of the proximal contact's force, and
    tau2 / |tau|, the sign of the distal's; in [-1, 1]. Shapes broadcast."""
    rb = ratio * tau2
    lift = (tau1 - rb) / np.maximum(np.abs(tau1) + np.abs(rb), 1e-12)
    press = tau2 / np.maximum(np.hypot(tau1, tau2), 1e-12)
    return np.minimum(lift, press)


def set_onset_n(tq: GridTorques) -> np.ndarray:
    """(N,) the largest tendon force at which tau2 reaches 0 on a flex path (above it the distal
    joint flexes all the way to every contact; 0 if it flexes with no force, inf if it never does)."""
    a, p = tq.fric2, tq.passive2
    f = np.where(a > 1e-12, np.maximum(-p, 0.0) / np.where(a > 1e-12, a, 1.0), np.where(p > 0, 0.0, np.inf))
    return np.max(f, axis=1)
