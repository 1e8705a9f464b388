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

The margin is the worst of min(tau1, tau2) / |tau| over the paths, the same unit margin as the
other conditions. The poses are ``behaviour.envelop_poses_deg``, a reduced set the dims stage
writes (:mod:`cadgen.dimensions.envelop_poses`); every path is sampled on one shared theta2 grid,
nodes at most ``FLEX_STEP_DEG`` apart plus each path's two ends.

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

import numpy as np

from .tendon import capstan
from .torques import ArmCorrection, flexor_sides, passive_torques

FLEX_STEP_DEG = 6.0


@dataclass(frozen=True)
class FlexGrid:
    """The flex paths of the contact poses: ``inside[i, j]`` when theta2 node j lies on pose i's
    path from the parallel pose to its distal contact (rad)."""

    theta1: np.ndarray  # (n1,) the poses' proximal contact angles
    theta2: np.ndarray  # (n2,) the shared theta2 nodes, ascending
    inside: np.ndarray  # (n1, n2)

    @property
    def n_poses(self) -> int:
        return int(self.theta1.size)

    @property
    def n_points(self) -> int:
        return int(np.count_nonzero(self.inside))


def flex_grid(poses_deg, *, step_deg: float = FLEX_STEP_DEG) -> FlexGrid | None:
    """The grid of the contact poses ``[(theta1_c, theta2_c), ...]`` (deg); None when there are none."""
    if not len(poses_deg):
        return None
    p = np.radians(np.asarray(poses_deg, dtype=float).reshape(-1, 2))
    t1, t2c = p[:, 0], p[:, 1]
    start = np.pi / 2 - t1
    lo, hi = float(start.min()), float(t2c.max())
    count = max(int(math.ceil((hi - lo) / math.radians(step_deg))), 1) + 1
    nodes = np.unique(np.concatenate([np.linspace(lo, hi, count), start, t2c]))
    tol = 1e-12
    inside = (nodes[None, :] >= start[:, None] - tol) & (nodes[None, :] <= t2c[:, None] + tol)
    return FlexGrid(t1, nodes, inside)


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


def set_margin(tq: GridTorques, force_n: float) -> np.ndarray:
    """(N,) worst min(tau1, tau2) / |tau| over the flex paths at the tendon force ``force_n``."""
    t1, t2 = tq.moving(force_n)
    return np.min(np.minimum(t1, t2) / np.maximum(np.hypot(t1, t2), 1e-12), axis=1)


def set_onset_n(tq: GridTorques) -> np.ndarray:
    """(N,) the largest tendon force at which tau2 reaches 0 on a flex path (above it the distal
    joint flexes all the way to every contact; 0 if it flexes with no force, inf if it never does)."""
    a, p = tq.fric2, tq.passive2
    f = np.where(a > 1e-12, np.maximum(-p, 0.0) / np.where(a > 1e-12, a, 1.0), np.where(p > 0, 0.0, np.inf))
    return np.max(f, axis=1)
