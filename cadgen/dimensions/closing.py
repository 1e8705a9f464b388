"""The closing simulation of Sec. IV, exact 2D geometry, batched over (object, depth) cases.

The right finger closes on an object centred at x = 0 with its centre at y = c (the left finger
is the mirror image, so contacts are symmetric). Links are their centre segments grown by half
their thickness (rounded ends); the object is a rounded convex polygon (:mod:`.shapes`), so a
link touches the object when its centre segment touches the object grown by the link's half
thickness. Contacts are found in closed form, never by stepping angles:

* a segment rotating about its joint first touches a convex set either where its ray becomes
  tangent to one of the vertex discs (if the tangent point lies within the link) or where its
  end point, moving on a circle, first enters the set (circle/disc and circle/edge
  intersections);
* during parallel closing the distal link is vertical, so it touches the object exactly when the
  distal joint enters the object swept down by the distal length (:func:`.shapes.swept_down`).

Sequence: from the open pose (theta1 = theta_open, distal links parallel) the fingers close in
parallel until the first contact. A proximal contact stops the proximal joint; the distal joint
then flexes until the distal link touches. The fingers collide when any link reaches the
symmetry plane x = 0. Success: proximal and distal contact, theta1 >= 45 deg,
theta1 + theta2 >= 110 deg, no collision first.

Every contact must be reached within the joints' range, the stops the simulator and the build
gate use (:mod:`cadgen.kinetics.travel`): parallel closing keeps theta2 = 90 deg - theta1, so it
ends at theta1 = min(THETA1_MAX_DEG, 90 deg - THETA2_MIN_DEG) (the distal joint straight, 90 deg
by default), and the distal joint flexes at most to theta2 = THETA2_MAX_DEG (120 deg). A
proximal contact beyond the first or a distal contact beyond the second is not reached: the
finger stops (or, past the straight stop, closes straight, which this model does not follow and
counts as no proximal contact in the parallel closing).

The closing also gives each case its distal contact's *lever ratio* (:func:`distal_lever_ratio`):
the geometry half of whether the grasp holds once both links touch. The other half, the joint
torques, comes from the kinetics (:mod:`.hold`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinetics.travel import THETA1_MAX_DEG, THETA2_MAX_DEG, THETA2_MIN_DEG

TWO_PI = 2.0 * np.pi
MIN_THETA1_RAD = np.radians(45.0)
MIN_CLOSURE_RAD = np.radians(110.0)
#: Last proximal angle of the parallel closing (rad): the proximal stop or the distal joint
#: reaching its straight stop (theta2 = 90 deg - theta1), whichever comes first.
PARALLEL_END_RAD = min(math.radians(THETA1_MAX_DEG), math.pi / 2 - math.radians(THETA2_MIN_DEG))
#: The distal joint's upper stop (rad): the distal link flexes no further.
THETA2_MAX_RAD = math.radians(THETA2_MAX_DEG)

ENVELOPED, TOO_LARGE, TOO_SMALL, FINGERTIP, COLLIDE, NO_DISTAL, LOW_THETA1, LOW_CLOSURE, LIFTS_OFF = range(9)
OUTCOMES = (
    "enveloped",
    "too large to fit",
    "too small",
    "fingertip grasp",
    "fingertips collide",
    "no distal contact within its stop",
    "theta1 < 45 deg",
    "theta1 + theta2 < 110 deg",
    "proximal lifts off under the distal contact",  # set by :mod:`.hold`, not by the geometry
)


def _wrap(a):
    """Angle difference folded into [-pi, pi]."""
    return a - TWO_PI * np.round(a / TWO_PI)


def _mod2pi(a):
    """Angle folded into [0, 2 pi] (np.mod's value, computed with cheaper operations)."""
    return a - TWO_PI * np.floor(a / TWO_PI)


@dataclass(frozen=True)
class Polys:
    """Rounded convex polygons about their centres, stacked vertex axis first: arrays (M, K, 1)
    (a trailing axis of 1 to broadcast against centres (K, D); reductions over vertices then
    run over whole contiguous rows), rho (K, 1); edges precomputed."""

    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    ux: np.ndarray
    uy: np.ndarray
    length: np.ndarray  # edge lengths, -1 for zero-length edges

    @staticmethod
    def make(vx, vy, rho) -> "Polys":
        """From vertices (K, M) counter-clockwise and radii (K,), mm."""
        vx = np.ascontiguousarray(np.asarray(vx, dtype=float).T)[:, :, None]
        vy = np.ascontiguousarray(np.asarray(vy, dtype=float).T)[:, :, None]
        ex = np.roll(vx, -1, axis=0) - vx
        ey = np.roll(vy, -1, axis=0) - vy
        length = np.sqrt(ex * ex + ey * ey)
        real = length > 1e-12
        inv = 1.0 / np.where(real, length, 1.0)
        # A zero-length edge (a repeated vertex) gets length -1: no point of it is ever within.
        return Polys(vx, vy, np.asarray(rho, dtype=float)[:, None], ex * inv, ey * inv,
                     np.where(real, length, -1.0))

    def grown(self, extra_mm: float) -> "Polys":
        """The same polygons with rho grown by extra_mm (a link's half thickness)."""
        return Polys(self.vx, self.vy, self.rho + extra_mm, self.ux, self.uy, self.length)

    def take(self, rows) -> "Polys":
        """The polygons of the given rows (K,) indices, one per case, same layout."""
        return Polys(self.vx[:, rows], self.vy[:, rows], self.rho[rows], self.ux[:, rows],
                     self.uy[:, rows], self.length[:, rows])


def _relative(px, py, poly: Polys, cy, *, directions: bool = True):
    """Vertex offsets from the pivots, their distances and directions (arrays (M, K, D); the
    directions None without ``directions``)."""
    dx = poly.vx - px
    dy = poly.vy + (cy - py)
    return dx, dy, np.hypot(dx, dy), np.arctan2(dy, dx) if directions else None


def _vertex_sum(a):
    """Sum over the vertex axis, added in vertex order whatever the array's layout (numpy's own
    reduction switches to pairwise order for some layouts and eight or more rows, which would
    make a case's result depend on the batch it is computed in)."""
    if len(a) < 8:
        return np.add.reduce(a, axis=0)  # below eight rows numpy adds in order
    out = a[0] + a[1]
    for row in a[2:]:
        out += row
    return out


def ray_touch(rel, theta0, poly: Polys):
    """First CCW rotation (rad, from theta0) at which a ray from the pivot touches the polygons.

    rel: :func:`_relative` of the pivot. Returns (rotation, tangent distance along the ray,
    already) where ``already`` marks rays that intersect the set at theta0. The set must not
    contain the pivot; seen from it the set spans less than pi around the direction to its
    vertex centroid, which fixes the angle branch.
    """
    dx, dy, dist, alpha = rel
    rho = poly.rho
    if len(dist) == 1:
        # One vertex (a circle): it is its own centroid, so its angle from it is 0.
        beta = np.arcsin(np.minimum(rho / dist[0], 1.0))
        start = _wrap(theta0 - alpha[0])
        already = (start >= -beta) & (start <= beta)
        tangent = np.sqrt(np.maximum(dist[0] * dist[0] - rho * rho, 0.0))
        return _mod2pi(-beta - start), tangent, already
    m = float(len(dist))
    cdir = np.arctan2(_vertex_sum(dy) / m, _vertex_sum(dx) / m)
    ang = _wrap(alpha - cdir)
    beta = np.arcsin(np.minimum(rho / dist, 1.0))
    lo_all = ang - beta
    if len(dist) <= 8:
        # The leading vertex (first of the smallest): a few where()s beat argmin along axis 0.
        lo, dk = lo_all[0], dist[0]
        for lo_i, d_i in zip(lo_all[1:], dist[1:]):
            ahead = lo_i < lo
            lo, dk = np.where(ahead, lo_i, lo), np.where(ahead, d_i, dk)
    else:
        k = np.argmin(lo_all, axis=0)[None]
        lo = np.take_along_axis(lo_all, k, 0)[0]
        dk = np.take_along_axis(dist, k, 0)[0]
    ang += beta
    hi = ang.max(axis=0)
    start = _wrap(theta0 - cdir)
    already = (start >= lo) & (start <= hi)
    rotation = _mod2pi(lo - start)
    tangent = np.sqrt(np.maximum(dk * dk - rho * rho, 0.0))
    return rotation, tangent, already


#: Polygons with at least this many vertices take :func:`_arc_entry_gathered`; fewer, where a
#: good share of the (vertex, case) elements cross, :func:`_arc_entry_masked`.
GATHER_MIN_VERTICES = 12


def arc_entry(rel, radius, theta0, poly: Polys):
    """First CCW rotation (rad, from theta0, inf if none) at which the point
    pivot + radius * (cos, sin)(theta) enters the polygons (rel: :func:`_relative`, its
    directions may be None: computed here where needed; theta0 in [-pi, pi], as every caller's
    start angle is).

    Candidates are the circle's crossings with every vertex disc and every offset edge; each is a
    point of the set, and the first boundary crossing is among them, so their minimum is exact.
    The arc cosines and arc tangents are computed only where a crossing exists: numpy's
    elementwise functions give an element the same value with or without a mask and whatever
    the array's layout, and a minimum is the same in any order, so both ways below give the
    full formula's numbers bit for bit.
    """
    if len(rel[2]) >= GATHER_MIN_VERTICES:
        return _arc_entry_gathered(rel, radius, theta0, poly)
    return _arc_entry_masked(rel, radius, theta0, poly)


def _arc_entry_masked(rel, radius, theta0, poly: Polys):
    """:func:`arc_entry` over whole (vertex, case) arrays, the functions masked."""
    dx, dy, dist, alpha = rel
    r = poly.rho
    # Vertex discs: the circles cross where |kappa| <= 1 (kappa is the cosine at the pivot).
    kappa = (radius * radius + dist * dist - r * r) / (2.0 * radius * dist)
    cos = np.clip(kappa, -1.0, 1.0)
    crosses = cos == kappa
    if alpha is None:
        alpha = _masked(np.arctan2, crosses, dy, dx)
    rot = np.where(crosses, _mod2pi(alpha - _masked(np.arccos, crosses, cos) - theta0), np.inf)
    best = rot.min(axis=0)
    if len(dist) < 2:
        return best
    ux, uy, length = poly.ux, poly.uy, poly.length
    # Offset edge: shifted by rho along the outward normal (uy, -ux) of a CCW polygon; the
    # circle meets its line at distances s along it.
    qx = dx + r * uy
    qy = dy - r * ux
    b = ux * qx + uy * qy
    disc = b * b - (qx * qx + qy * qy - radius * radius)
    root = np.sqrt(np.maximum(disc, 0.0))
    good = disc >= 0
    for s in (-b - root, -b + root):
        # theta - theta0 lies in [-2 pi, 2 pi) (theta0 in [-pi, pi]): folding is one conditional add.
        on = good & (s >= 0) & (s <= length)
        rot = _masked(np.arctan2, on, qy + s * uy, qx + s * ux) - theta0
        rot = np.where(on, np.where(rot < 0, rot + TWO_PI, rot), np.inf)
        np.minimum(best, rot.min(axis=0), out=best)
    return best


def _masked(fn, mask, *args) -> np.ndarray:
    """fn(*args) where ``mask``, 0 elsewhere (not computed there)."""
    out = np.zeros(np.broadcast_shapes(np.shape(mask), *(np.shape(a) for a in args)))
    return fn(*args, out=out, where=mask)


#: Margin (mm) of :func:`_arc_entry_gathered`'s reach test, far beyond rounding.
ARC_CLEAR_MM = 1e-4


def _arc_entry_gathered(rel, radius, theta0, poly: Polys):
    """:func:`arc_entry` for polygons of many vertices: a circle crosses a few of their discs and
    edges, so the formula runs only on the (vertex, case) elements whose edge the circle can
    reach, gathered into short arrays, and the minimum is taken with np.minimum.at.

    Every point of edge i's offset segment lies within its half length of an end vertex, so
    its distance from the pivot is between min(d_i, d_i+1) - length / 2 - rho and
    max(d_i, d_i+1) + rho; a crossing of vertex i's disc lies within those bounds as well. The
    other elements hold no candidate (kept out with a margin of ARC_CLEAR_MM)."""
    dx, dy, dist, alpha = rel
    r = poly.rho
    shape = np.broadcast_shapes(np.shape(dist), np.shape(r), np.shape(radius))
    best = np.full(shape[1:], np.inf)
    flat = best.reshape(-1)
    theta0 = np.broadcast_to(theta0, shape[1:]).reshape(-1)
    ux, uy, length = poly.ux, poly.uy, poly.length
    ahead = np.roll(dist, -1, axis=0)
    near = ((np.minimum(dist, ahead) - (0.5 * np.maximum(length, 0.0) + r) <= radius + ARC_CLEAR_MM)
            & (np.maximum(dist, ahead) + r >= radius - ARC_CLEAR_MM))
    at = _Gather(np.broadcast_to(near, shape))
    case, theta0 = at.case, theta0[at.case]
    dx, dy, dist, r = at(dx), at(dy), at(dist), at(r)
    radius = at(radius) if np.ndim(radius) else radius
    # Vertex discs: the circles cross where |kappa| <= 1 (kappa is the cosine at the pivot).
    kappa = (radius * radius + dist * dist - r * r) / (2.0 * radius * dist)
    on = np.flatnonzero(np.abs(kappa) <= 1.0)
    a = at(alpha)[on] if alpha is not None else np.arctan2(dy[on], dx[on])
    np.minimum.at(flat, case[on], _mod2pi(a - np.arccos(kappa[on]) - theta0[on]))
    ux, uy, length = at(ux), at(uy), at(length)
    # Offset edge: shifted by rho along the outward normal (uy, -ux) of a CCW polygon; the
    # circle meets its line at distances s along it.
    qx = dx + r * uy
    qy = dy - r * ux
    b = ux * qx + uy * qy
    disc = b * b - (qx * qx + qy * qy - (radius * radius))
    root = np.sqrt(np.maximum(disc, 0.0))
    good = disc >= 0
    for s in (-b - root, -b + root):
        # theta - theta0 lies in [-2 pi, 2 pi) (theta0 in [-pi, pi]): folding is one conditional add.
        on = np.flatnonzero(good & (s >= 0) & (s <= length))
        son = s[on]
        rot = np.arctan2(qy[on] + son * uy[on], qx[on] + son * ux[on]) - theta0[on]
        np.minimum.at(flat, case[on], np.where(rot < 0, rot + TWO_PI, rot))
    return best


class _Gather:
    """The elements where ``mask`` (vertices first, then the cases' axes) holds, gathered from
    arrays that broadcast to its shape; ``case``: each element's flat case index."""

    def __init__(self, mask):
        self.shape = mask.shape
        self.flat = np.flatnonzero(mask)
        n_cases = math.prod(mask.shape[1:])
        self.case = self.flat % max(n_cases, 1)
        self._index = None

    def __call__(self, a):
        if np.shape(a) == self.shape and a.flags.c_contiguous:
            return a.reshape(-1)[self.flat]
        if self._index is None:
            self._index = np.unravel_index(self.flat, self.shape)
        return np.broadcast_to(a, self.shape)[self._index]


def segment_touch(px, py, length, theta0, poly: Polys, cy):
    """First CCW rotation (rad, inf if none) at which a segment of the given length rotating
    about (px, py) (scalars or arrays (K, D)) from angle theta0 (in [-pi, pi]) touches polygons
    it does not touch yet."""
    rel = _relative(px, py, poly, cy)
    rotation, tangent, already = ray_touch(rel, theta0, poly)
    tip = arc_entry(rel, length, theta0, poly)
    return np.where(~already & (tangent <= length), rotation, tip)


def point_arc_entry(px, py, radius, theta0, poly: Polys, cy):
    """:func:`arc_entry` for a pivot (px, py) and polygons centred at (0, cy)."""
    return arc_entry(_relative(px, py, poly, cy, directions=False), radius, theta0, poly)


def _linear_range(f0, k, lo, hi):
    """The y interval on which lo <= f0 + k * y <= hi (empty: lower > upper)."""
    flat = np.abs(k) < 1e-12
    safe = np.where(flat, 1.0, k)
    a, b = (lo - f0) / safe, (hi - f0) / safe
    inside = (f0 >= lo) & (f0 <= hi)
    return (np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(a, b)),
            np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(a, b)))


def _capsule_on_axis(ux, uy, wx, wy, radius):
    """(lo, hi) of the y interval where the line x = 0 meets the capsule of the given radius
    around segment u-w (empty: lo = inf, hi = -inf). The capsule is convex, so its two end discs
    and the band along the segment give one interval together."""
    lo = np.full(np.broadcast(ux, radius).shape, np.inf)
    hi = -lo
    for px, py in ((ux, uy), (wx, wy)):
        h2 = radius * radius - px * px
        h = np.sqrt(np.maximum(h2, 0.0))
        lo = np.where(h2 >= 0, np.minimum(lo, py - h), lo)
        hi = np.where(h2 >= 0, np.maximum(hi, py + h), hi)
    dx, dy = wx - ux, wy - uy
    length = np.hypot(dx, dy)
    inv = 1.0 / np.where(length > 1e-12, length, 1.0)
    ex, ey = dx * inv, dy * inv
    # Point (0, y): along-segment coordinate s = (q - u).e in [0, L], offset |(q - u).n| <= radius.
    s_lo, s_hi = _linear_range(-ux * ex - uy * ey, ey, 0.0, length)
    h_lo, h_hi = _linear_range(ux * ey - uy * ex, ex, -radius, radius)
    b_lo, b_hi = np.maximum(s_lo, h_lo), np.minimum(s_hi, h_hi)
    band = (length > 1e-12) & (b_lo <= b_hi)
    return np.where(band, np.minimum(lo, b_lo), lo), np.where(band, np.maximum(hi, b_hi), hi)


#: A capsule whose segment keeps this much farther (mm) from the line x = 0 than its radius,
#: on one side, is left out of :func:`_capsules_on_axis`: far beyond rounding, its interval is
#: empty.
AXIS_CLEAR_MM = 1e-3


def _capsules_on_axis(ux, uy, wx, wy, radius):
    """:func:`_capsule_on_axis` of many capsules (arrays of one shape), computed only for those
    that may reach the line x = 0: a capsule's interval is empty unless a point of its segment
    comes within its radius of the line, and the others' values (elementwise functions) are
    the same computed in a shorter array."""
    lo = np.full(np.shape(ux), np.inf)
    hi = np.full(np.shape(ux), -np.inf)
    clear = radius + AXIS_CLEAR_MM
    near = np.flatnonzero(~((np.minimum(ux, wx) > clear) | (np.maximum(ux, wx) < -clear)))
    got = _capsule_on_axis(*(a.reshape(-1)[near] for a in (ux, uy, wx, wy, radius)))
    lo.reshape(-1)[near], hi.reshape(-1)[near] = got
    return lo, hi


def bar_overlap_intervals(bars, poly: Polys):
    """[(lo, hi) (K,) mm per bar]: the object centre heights c for which each object, centred at
    (0, c), meets the fixed bar (ax, ay, bx, by, half thickness) (empty: lo = inf, hi = -inf).

    The object meets the bar exactly when (0, c) lies in the bar's segment minus the polygon
    (Minkowski difference) grown by radius + rho. That set is convex, its boundary made of the
    capsules around the difference's hull edges (each a polygon edge shifted by A or B, or A-B
    shifted by a vertex), so the interval is the hull of those capsules' intervals. All bars
    are done in one batch.
    """
    vx, vy = poly.vx[:, :, 0].T[:, None, None, :], poly.vy[:, :, 0].T[:, None, None, :]
    nvx, nvy = np.roll(vx, -1, axis=3), np.roll(vy, -1, axis=3)
    b = np.array(bars, dtype=float)[None, :, :, None, None]  # (1, bars, 5, 1, 1)
    ax, ay, bx, by, radius = (b[:, :, i] for i in range(5))
    # Capsule families along the last but one axis: polygon edge shifted by A, by B, and the
    # segment A-B shifted by a vertex; arrays (K, bars, families, M). A one-vertex polygon has
    # no edges: its first two families are the end discs of the third.
    families = slice(0, 3) if len(poly.vx) > 1 else slice(2, 3)
    u_x = np.concatenate([ax - vx, bx - vx, ax - vx][families], axis=2)
    u_y = np.concatenate([ay - vy, by - vy, ay - vy][families], axis=2)
    w_x = np.concatenate([ax - nvx, bx - nvx, bx - vx][families], axis=2)
    w_y = np.concatenate([ay - nvy, by - nvy, by - vy][families], axis=2)
    k, n = len(poly.rho), len(bars)
    flat = lambda a: a.reshape(k, -1)  # noqa: E731  (K, bars * families * M): long inner loops
    radius = np.repeat(poly.rho + radius[0, :, 0, 0], u_x.shape[2] * len(poly.vx), axis=1)
    lo, hi = _capsules_on_axis(flat(u_x), flat(u_y), flat(w_x), flat(w_y), radius)
    lo, hi = lo.reshape(k, n, -1).min(axis=2), hi.reshape(k, n, -1).max(axis=2)
    return [(lo[:, i], hi[:, i]) for i in range(n)]


def pose_bars(dims, theta1: float):
    """The two bars of the right finger in the parallel pose at theta1 (rad): ((A, B, half
    thickness) of the proximal bar, same of the distal bar), mm."""
    L0, _w0, L1, w1, L2, w2 = (float(v) for v in dims)
    j1x = L0 / 2
    j2x, j2y = j1x + L1 * math.cos(theta1), L1 * math.sin(theta1)
    return ((j1x, 0.0, j2x, j2y, w1 / 2), (j2x, j2y, j2x, j2y + L2, w2 / 2))


def penetration(intervals, cy, rows=None):
    """Vertical penetration (mm, >= 0; 0 = clear) of objects centred at cy (K, D) into fixed bars,
    given each bar's :func:`bar_overlap_intervals` (of those objects, or of all objects when
    ``rows`` picks the K): how far the object would have to move along the approach direction
    to leave each bar, summed over the bars."""
    out = np.zeros(np.shape(cy))
    for lo, hi in intervals:
        if rows is not None:
            lo, hi = lo[rows], hi[rows]
        out += np.maximum(np.minimum(cy - lo[:, None], hi[:, None] - cy), 0.0)
    return out


@dataclass(frozen=True)
class Closing:
    """Per-case results (arrays (K, D)): outcome code, final angles (rad), contacts, and the
    success score (rad): positive exactly when enveloped, otherwise minus how far the case is
    from success (the worst violated condition, clipped to [-2, 1])."""

    outcome: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    proximal_contact: np.ndarray
    distal_contact: np.ndarray
    score: np.ndarray
    #: m1 / m2 of the distal contact (:func:`distal_lever_ratio`; inf where the contact cannot
    #: resist the distal joint's flexion, nan where there is no distal contact).
    lever_ratio: np.ndarray | None = None


@dataclass(frozen=True)
class _Events:
    """The closing sequence's events per case (rotations in rad, arrays (K, D)) and its
    conditions in the order the sequence meets them (each >= 0 when met): fits, the phase 1
    event (the fingers meet, the distal touches, the parallel closing's joint stop) comes after
    the proximal contact, the phase 2 event (the tip reaches x = 0, the distal stop) after the
    distal contact, theta1 >= 45 deg, theta1 + theta2 >= 110 deg."""

    overlap: np.ndarray
    s_prox: np.ndarray
    s_dist: np.ndarray
    s_meet: float
    s_end: float
    s_stop: np.ndarray
    theta1: np.ndarray
    s_dd: np.ndarray
    s_cc: np.ndarray
    s_fold: np.ndarray
    phi: np.ndarray
    conditions: tuple


def _events(dims, theta_open: float, poly: Polys, swept: Polys, center_y, overlap) -> _Events:
    L0, _w0, L1, w1, L2, w2 = (float(v) for v in dims)
    cy = np.asarray(center_y, dtype=float)
    r1, r2 = w1 / 2, w2 / 2
    p1, p2, s2 = poly.grown(r1), poly.grown(r2), swept.grown(r2)
    j1x, j1y, t_open = L0 / 2, 0.0, float(theta_open)
    # Open pose: the object must not overlap either link (checked exactly at each depth; the
    # gap between the open fingers widens with y, so a depth that fits is reachable).
    if overlap is None:
        overlap = penetration(bar_overlap_intervals(pose_bars(dims, theta_open), poly), cy)

    # Phase 1, parallel closing: proximal contact, distal contact, or the fingers meet at x = 0
    # (every link point keeps x > max(r1, r2) until the distal joint reaches x = max(r1, r2)).
    s_prox = segment_touch(j1x, j1y, L1, t_open, p1, cy)
    s_dist = point_arc_entry(j1x, j1y, L1, t_open, s2, cy)
    cos_meet = (max(r1, r2) - L0 / 2) / L1
    s_meet = (math.acos(cos_meet) if cos_meet >= -1 else math.pi) - theta_open
    # The parallel closing's joint stop (a contact exactly at the stop is reached).
    s_end = PARALLEL_END_RAD - theta_open
    s_phase1 = min(s_meet, s_end)

    # Phase 2, from the proximal contact (computed for every case so that the score is
    # continuous in depth): the distal link (absolute angle phi) rotates about the distal joint
    # from phi = 90 deg until it touches, its tip reaches x = 0, or the distal joint reaches its
    # stop (theta2 = THETA2_MAX_RAD, phi = theta1 + THETA2_MAX_RAD).
    s_stop = np.minimum(np.minimum(s_prox, s_phase1), s_dist)
    theta1 = theta_open + np.where(np.isfinite(s_prox), np.minimum(s_prox, s_phase1), s_stop)
    j2x, j2y = j1x + L1 * np.cos(theta1), L1 * np.sin(theta1)
    s_dd = segment_touch(j2x, j2y, L2, np.pi / 2, p2, cy)
    cos_tip = (r2 - j2x) / L2
    s_cc = np.where(cos_tip >= -1, np.arccos(np.clip(cos_tip, -1, 1)) - np.pi / 2, np.inf)
    s_fold = theta1 + (THETA2_MAX_RAD - np.pi / 2)
    phi = np.pi / 2 + np.minimum(np.minimum(s_dd, s_cc), s_fold)
    conditions = (
        np.where(overlap > 0, -overlap / 20.0, 1.0),
        np.minimum(s_phase1, s_dist) - s_prox,
        np.minimum(s_cc, s_fold) - s_dd,
        theta1 - MIN_THETA1_RAD,
        phi - MIN_CLOSURE_RAD,
    )
    return _Events(overlap, s_prox, s_dist, s_meet, s_end, s_stop, theta1, s_dd, s_cc, s_fold,
                   phi, conditions)


def _score(conditions, shape):
    """The success score: the worst condition (ones if all met), clipped to [-2, 1]."""
    score = np.ones(shape)
    with np.errstate(invalid="ignore"):
        for value in reversed(conditions):
            score = np.minimum(score, value)
    return np.clip(score, -2.0, 1.0)


def close(dims, theta_open: float, poly: Polys, swept: Polys, center_y, overlap=None, *,
          lever_ratio: bool = True) -> Closing:
    """Run the closing sequence on K objects at D depths each.

    dims: (L0, w0, L1, w1, L2, w2) mm; theta_open: open proximal angle (rad, distal parallel);
    poly: the objects; swept: the same swept down by L2 (:func:`.shapes.swept_down`);
    center_y: (K, D) object centre y (mm); overlap: (K, D) the objects' :func:`penetration`
    into the open fingers (mm, 0 = fits), computed here when not given. Without
    ``lever_ratio`` the distal contacts' lever ratios are left out (None): the geometric search
    does not read them, and they cost a fifth of a closing.
    """
    e = _events(dims, theta_open, poly, swept, center_y, overlap)
    shape = np.shape(center_y)
    # The reason reported when a condition fails (the first event of a phase names it).
    codes = (TOO_LARGE, np.where(e.s_dist < min(e.s_meet, e.s_end), FINGERTIP, TOO_SMALL),
             np.where(e.s_cc < e.s_fold, COLLIDE, NO_DISTAL), LOW_THETA1, LOW_CLOSURE)
    outcome = np.full(shape, ENVELOPED)
    with np.errstate(invalid="ignore"):
        for code, value in reversed(tuple(zip(codes, e.conditions))):
            outcome = np.where(value < 0, code, outcome)
    prox = ((e.overlap <= 0) & (e.s_prox < e.s_meet) & (e.s_prox <= e.s_end)
            & (e.s_prox <= e.s_dist))
    touched = prox & (e.s_dd <= e.s_cc) & (e.s_dd <= e.s_fold)
    theta1 = np.where(prox, e.theta1, theta_open + e.s_stop)
    phi = np.where(prox, e.phi, np.pi / 2)
    ratio = None
    if lever_ratio:
        ratio = np.where(touched, distal_lever_ratio(dims, theta1, phi, poly, np.asarray(center_y, dtype=float)),
                         np.nan)
    return Closing(outcome, theta1, phi - theta1, prox, touched, _score(e.conditions, shape), ratio)


def distal_lever_ratio(dims, theta1, phi, poly: Polys, center_y) -> np.ndarray:
    """(K, D) m1 / m2 of the distal link's contact at the pose (theta1, phi = theta1 + theta2).

    The distal link touches the object where its centre segment J2 -> tip comes within the
    object's radius plus the link's half thickness of the object's core polygon; the contact
    normal n (unit, from the object towards the link) is the direction between that nearest
    pair. A frictionless contact pushes the link along n, so its force lambda_d has moments
    lambda_d m_k about the joints, m_k = (q - J_k) x n (z component; q the link's point nearest
    the object: the moment of a force along n does not depend on where along n it acts). A
    contact on the link's inner face has n normal to the link and m2 = -(distance of q from J2);
    the rounded fingertip end pushing on a face with the link nearly square to it has n almost
    along the link and |m2| small.

    Equilibrium with both contacts (the object fixed, the contacts frictionless, the joint
    torques tau1, tau2 of the tendon and springs): at J2, tau2 + lambda_d m2 = 0, so
    lambda_d = tau2 / -m2, which needs m2 < 0 (the contact resists flexion); at J1,
    tau1 + lambda_d m1 + lambda_p m_p = 0 with the proximal contact's m_p < 0, so the proximal
    link stays on the object (lambda_p >= 0) exactly when tau1 >= (m1 / m2) tau2. The ratio is
    geometry alone; where it is large (the fingertip's end pushing on a face just above J2's
    height) the distal contact load opens the proximal joint, the proximal link lifts off and
    the tip slides along the face onto the distal stop. inf where m2 >= 0.
    """
    L0, _w0, L1, _w1, L2, _w2 = (float(v) for v in dims)
    t1 = np.asarray(theta1, dtype=float)
    j1x = L0 / 2
    j2x, j2y = j1x + L1 * np.cos(t1), L1 * np.sin(t1)
    ux, uy = np.cos(phi), np.sin(phi)
    tx, ty = j2x + L2 * ux, j2y + L2 * uy
    vx, vy = poly.vx, poly.vy + center_y  # (M, K, D)
    # Each core vertex against the link's centre segment.
    s = np.clip((vx - j2x) * ux + (vy - j2y) * uy, 0.0, L2)
    qx, qy = j2x + s * ux, j2y + s * uy
    nx, ny = qx - vx, qy - vy
    dist = np.hypot(nx, ny)
    k = np.argmin(dist, axis=0)[None]
    best = np.take_along_axis(dist, k, 0)[0]
    bqx, bqy = np.take_along_axis(qx, k, 0)[0], np.take_along_axis(qy, k, 0)[0]
    bnx, bny = np.take_along_axis(nx, k, 0)[0], np.take_along_axis(ny, k, 0)[0]
    if len(poly.vx) > 1:
        # The fingertip against each core edge (zero-length edges have length -1: skipped).
        ex, ey, length = poly.ux, poly.uy, poly.length
        a = np.clip((tx - vx) * ex + (ty - vy) * ey, 0.0, np.maximum(length, 0.0))
        fx, fy = tx - (vx + a * ex), ty - (vy + a * ey)
        d = np.where(length > 0, np.hypot(fx, fy), np.inf)
        k = np.argmin(d, axis=0)[None]
        de = np.take_along_axis(d, k, 0)[0]
        closer = de < best
        best = np.where(closer, de, best)
        bqx, bqy = np.where(closer, tx, bqx), np.where(closer, ty, bqy)
        bnx = np.where(closer, np.take_along_axis(fx, k, 0)[0], bnx)
        bny = np.where(closer, np.take_along_axis(fy, k, 0)[0], bny)
    inv = 1.0 / np.maximum(best, 1e-12)
    bnx, bny = bnx * inv, bny * inv
    m1 = (bqx - j1x) * bny - bqy * bnx
    m2 = (bqx - j2x) * bny - (bqy - j2y) * bnx
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(m2 < -1e-9, m1 / np.where(m2 < -1e-9, m2, -1.0), np.inf)


def close_score(dims, theta_open: float, poly: Polys, swept: Polys, center_y,
                overlap=None) -> np.ndarray:
    """Only the score (K, D) of :func:`close`, the same values, for the optimizer's fast path."""
    return _score(_events(dims, theta_open, poly, swept, center_y, overlap).conditions,
                  np.shape(center_y))
