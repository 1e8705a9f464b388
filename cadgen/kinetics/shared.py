"""A kinetic search's flexor geometry for one batch, each side of the flexor computed once.

The shared evaluation of a kinetic search (:mod:`cadgen.optimize.problems`) needs the flexor at
Alg. 1's poses and the behaviour conditions' (:func:`~cadgen.kinetics.torques.flexor_path`), at
the object set's flex grid (:func:`~cadgen.kinetics.envelop_set.grid_torques`) and the routing
points at Alg. 1's poses (:func:`~cadgen.kinetics.torques.routing_points`, for the fabrication
rules). Each of those splits the flexor into its J1 side (a function of theta1 alone) and its J2
side (computed per pose, without the J1 side), and the springs into a function of the pose.
Here the J1 sides are one call at the distinct theta1 of all of them, the J2 sides one call at
the distinct (theta1, theta2) pairs (the behaviour poses repeat Alg. 1's enveloping poses, among
others) that takes what depends on theta1 alone (t1, t2, the t1-t2 span, the string's t2 end
about J2) from the J1 side's columns, the springs one call at the path's distinct pairs and the
grid's points, and every result is gathered back into what the separate calls return.

Every value is the one the separate functions give, bit for bit: each is computed by the same
elementwise operations in the same order on the same operands (numpy's elementwise loops give an
element the same value whatever array it sits in); tests/test_kinetics_shared.py pins it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .envelop_set import FlexGrid, GridTorques
from .tendon import capstan, string_end
from .torques import FlexorPath, flexor_sides_and_points, passive_torques


def _distinct(*columns) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """The distinct rows of the given float columns (compared bit for bit), in first-seen order,
    and the index of each input row among them."""
    keys = np.stack([np.asarray(c, dtype=float).view(np.int64) for c in columns], axis=1)
    _, first, back = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    picked = np.sort(first)
    return tuple(np.asarray(c, dtype=float)[picked] for c in columns), rank[back.reshape(-1)]


@dataclass(frozen=True)
class SharedPoses:
    """The poses of one search's evaluation and where each one's flexor sides are computed."""

    theta1: np.ndarray  # (P,) the flexor path's poses (rad), Alg. 1's first (n_cost of them)
    theta2: np.ndarray
    n_cost: int
    grid: FlexGrid | None
    j1_theta1: np.ndarray  # (A,) distinct theta1 of the J1 sides
    j2_theta1: np.ndarray  # (B,) distinct (theta1, theta2) of the J2 sides
    j2_theta2: np.ndarray
    path_j1: np.ndarray  # (P,) each path pose's column among the J1 side's
    path_j2: np.ndarray  # (P,) ... among the J2 side's
    grid_j1: np.ndarray | None  # (n1,) each grid theta1's column among the J1 side's
    grid_j2: np.ndarray | None  # (n2,) each grid theta2 node's column among the J2 side's
    grid_i: np.ndarray | None  # (points,) the grid's points (row, node), row-major
    grid_j: np.ndarray | None
    j2_at_j1: np.ndarray  # (B,) each J2 pose's theta1 among the J1 side's columns

    @property
    def n_path_pairs(self) -> int:
        """The path's distinct poses: the first J2 columns (first-seen order, path first)."""
        return int(self.path_j2.max()) + 1

    @classmethod
    def make(cls, theta1, theta2, n_cost: int, grid: FlexGrid | None) -> "SharedPoses":
        """``theta1``, ``theta2`` (P,): the flexor path's poses; ``grid``: the object set's (None:
        no set)."""
        th1 = np.asarray(theta1, dtype=float)
        th2 = np.asarray(theta2, dtype=float)
        j1_in, j2_in1, j2_in2 = [th1], [th1], [th2]
        if grid is not None:
            # grid_torques' J1 side at the grid's theta1, its J2 side at (its first theta1, each node).
            j1_in.append(grid.theta1)
            j2_in1.append(np.full(grid.theta2.size, grid.theta1[0]))
            j2_in2.append(grid.theta2)
        (a,), back1 = _distinct(np.concatenate(j1_in))
        (b1, b2), back2 = _distinct(np.concatenate(j2_in1), np.concatenate(j2_in2))
        p = th1.size
        gi = gj = g1 = g2 = None
        if grid is not None:
            g1, g2 = back1[p:], back2[p:]
            gi, gj = np.nonzero(grid.inside)
        at = {v: k for k, v in enumerate(a.view(np.int64).tolist())}
        j2_at_j1 = np.array([at[v] for v in b1.view(np.int64).tolist()], dtype=np.intp)
        return cls(th1, th2, int(n_cost), grid, a, b1, b2, back1[:p], back2[:p], g1, g2, gi, gj, j2_at_j1)


@dataclass(frozen=True)
class SharedFlexor:
    """One batch's flexor geometry: the path at the poses, the grid's torques, the routing
    points at Alg. 1's poses (``routing_points``' return value, the joints as one row that
    broadcasts against the points)."""

    path: FlexorPath
    grid: GridTorques | None
    cost_points: tuple


def shared_flexor(params, lengths, poses: SharedPoses, *, mu: float, entry, open_theta) -> SharedFlexor:
    """What ``flexor_path(params, lengths, poses.theta1, poses.theta2, length=False)``,
    ``grid_torques(params, lengths, poses.grid, mu=mu)`` and ``routing_points`` at the first
    ``n_cost`` poses give, from one call per flexor side (module docstring)."""
    P = np.atleast_2d(np.asarray(params, dtype=float))
    (seg1, turn0, turn1), _, _, (j1x, j2x, j2y, p0, p1, p2, _p3), u = flexor_sides_and_points(
        P, lengths, poses.j1_theta1, np.zeros_like(poses.j1_theta1), entry=entry, j2=False)

    def take(a, k):  # C-ordered, as computed arrays are (a[:, k] is not)
        return np.take(a, k, axis=1)

    # t1, t2, the t1-t2 span and the string's t2 end about J2 depend on theta1 only: the J2
    # side's are the J1 side's columns.
    at = poses.j2_at_j1
    start = string_end(p2[0], p2[1], j2x, j2y, P[:, 15:16])
    _, (seg2, turn2), _, (_j1x, _j2x, _j2y, _p0, _p1, _p2, p3), _u = flexor_sides_and_points(
        P, lengths, poses.j2_theta1, poses.j2_theta2, entry=entry, j1=False,
        span=((take(p1[0], at), take(p1[1], at)), (take(p2[0], at), take(p2[1], at)), (take(u[0], at), take(u[1], at))),
        j2_start=tuple(take(v, at) for v in start))
    springs = [P[:, k:k + 1] for k in range(8, 16)]
    g = poses.grid
    # The springs at the path's distinct poses (the first J2 columns: the path's poses come
    # first) and at the grid's points.
    n_pairs = poses.n_path_pairs
    th1 = poses.j2_theta1[:n_pairs]
    th2 = poses.j2_theta2[:n_pairs]
    if g is not None:
        th1 = np.concatenate([th1, g.theta1[poses.grid_i]])
        th2 = np.concatenate([th2, g.theta2[poses.grid_j]])
    pas1, pas2, f_ext = passive_torques(springs, th1[None, :], th2[None, :], open_theta)

    c1, c2 = poses.path_j1, poses.path_j2
    wrap1 = turn0 + seg1.wrap
    path = FlexorPath(
        theta1=poses.theta1[None, :], theta2=poses.theta2[None, :], arm1=seg1.arm[:, c1], arm2=seg2.arm[:, c2],
        angle1=wrap1[:, c1], angle2=turn1[:, c1] + turn2[:, c2] + seg2.wrap[:, c2],
        passive1=pas1[:, c2], passive2=pas2[:, c2], flexor_length=None, extensor_force=f_ext[:, c2],
        wrapped1=seg1.wrapped[:, c1], wrapped2=seg2.wrapped[:, c2])

    grid = None
    if g is not None:
        g1, g2, i, j = poses.grid_j1, poses.grid_j2, poses.grid_i, poses.grid_j
        cut1 = capstan(wrap1[:, g1], mu)
        cut2 = cut1[:, i] * capstan(turn1[:, g1][:, i] + (turn2[:, g2] + seg2.wrap[:, g2])[:, j], mu)
        grid = GridTorques(fric1=(seg1.arm[:, g1] * cut1)[:, i], fric2=seg2.arm[:, g2][:, j] * cut2,
                           passive1=pas1[:, n_pairs:], passive2=pas2[:, n_pairs:])

    # routing_points' arrays are C-ordered, as the fabrication rules' sums over the poses must
    # see them: a sum's order of additions follows the memory layout.
    # The joints stay one row (the same for every design; the rules only subtract them).
    k1, k2 = c1[:poses.n_cost], c2[:poses.n_cost]

    def palm(v):  # t0: one column when it is the same at every pose (torques._palm_point)
        return np.repeat(v, k1.size, axis=1) if v.shape[1] == 1 else take(v, k1)

    cost_points = (j1x + 0.0 * poses.theta1[None, :poses.n_cost], (take(j2x, k1), take(j2y, k1)),
                   [(palm(p0[0]), palm(p0[1]))]
                   + [(take(x, k1), take(y, k1)) for x, y in (p1, p2)] + [(take(p3[0], k2), take(p3[1], k2))])
    return SharedFlexor(path, grid, cost_points)
