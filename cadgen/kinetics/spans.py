"""Directions of the flexor's free spans at the routing points, batched over designs (rad).

The printed finger bends the flexor over a post at each routing point
(:mod:`cadgen.geometry.exits`): the line arrives along a fixed channel direction inside the part
and leaves into the free span, whose direction changes with the joint angle. A post can carry a
span only if the line turns the same way at every pose (it never runs straight along the
channel), and the line's miss of the routing point grows with the range of directions: for a
post of centre-line radius R placed for equal ripple it is R tan^2(range / 4). Both are cheap to
evaluate from the model alone, so the kinetic search can keep to designs whose exits can be built.

Channel directions (the line travelling inside the part towards the post): t0 the flexor's entry
direction; t1 from t2 towards t1 and t2 from t1 towards t2 (their shared bore); t3 from beyond t3
back towards J2 (the anchor bore runs radially out from J2 through t3). Free directions point
from the post into the free span: the model's string direction, reversed for t1 and t3.
"""

from __future__ import annotations

import numpy as np

from .tendon import string_past_disc


TWO_PI = 2.0 * np.pi


def _wrap(a):
    """(a + pi) % (2 pi) - pi, value for value, with cheaper operations where a + pi lies in
    [-2 pi, 4 pi) (every difference of two angles here does): there np.mod's value is x + 2 pi
    below 0 (its fmod is x itself), x - 2 pi from 2 pi on (exact: fmod's x - 2 pi is
    representable) and x in between (a zero's sign may differ, which subtracting pi erases);
    np.mod, the slowest operation of the exit rules, elsewhere (NaN included)."""
    x = a + np.pi
    if not (x.min() >= -TWO_PI and x.max() < 2.0 * TWO_PI):
        return x % TWO_PI - np.pi
    return np.where(x < 0.0, x + TWO_PI, np.where(x >= TWO_PI, x - TWO_PI, x)) - np.pi


#: How far a post's flanges reach beyond the line on it (mm): the post's solid has the radius
#: R + d/2 + POST_FLANGE_MM (R: the line's centre-line radius about it, d: the line's diameter).
POST_FLANGE_MM = 0.6


def span_turns(params, lengths, theta1, theta2, *, entry) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(lowest, highest) turn (rad) from each routing point's channel direction to its free span's
    direction over the samples ``theta1`` (for t0, t1) and ``theta2`` (for t2, t3); arrays (N,).
    ``params``: (N, 16) kinetic rows, ``lengths``: (3,) or (N, 3)."""
    return turns_of(free_spans(params, lengths, theta1, theta2, entry=entry))


def turns_of(spans: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """:func:`span_turns` from spans already computed by :func:`free_spans`."""
    return {name: lo_hi for name, (lo_hi, _g, _p) in spans.items()}


def free_spans(params, lengths, theta1, theta2, *, entry):
    """Per routing point: ((lowest, highest) turn (N,), channel direction g (N, 1), the point
    (x, y) (N, 1) each in its part's frame with the joint at the origin: t0 palm and t1 proximal
    link about J1, t2 proximal link and t3 distal link about J2). Computed once, it serves both
    :func:`span_turns` (:func:`turns_of`) and :func:`post_gap_violation` (``spans=``)."""
    P = np.atleast_2d(np.asarray(params, dtype=float))
    L = np.asarray(lengths, dtype=float)
    L = L.reshape(1, 3) if L.ndim == 1 else L
    L1, L2 = L[:, 1:2], L[:, 2:3]
    t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y = (P[:, i:i + 1] for i in range(8))
    r1, r2 = P[:, 14:15], P[:, 15:16]
    th1 = np.asarray(theta1, dtype=float)[None, :]
    th2 = np.asarray(theta2, dtype=float)[None, :]
    # J1 at the origin: t0 fixed in the palm, t1 on the proximal link (frame at J1).
    q1x, q1y = L1 + t1x, t1y
    c, s = np.cos(th1), np.sin(th1)
    seg1 = string_past_disc(t0x, t0y, q1x * c - q1y * s, q1x * s + q1y * c, 0.0, 0.0, r1)
    # J2 at the origin: t2 fixed in the proximal link (frame at J2), t3 on the distal link.
    q3x, q3y = L2 + t3x, t3y
    c, s = np.cos(th2), np.sin(th2)
    seg2 = string_past_disc(t2x, t2y, q3x * c - q3y * s, q3x * s + q3y * c, 0.0, 0.0, r2)
    g12 = np.arctan2(t2y - t1y, t2x - t1x)
    free = {
        "t0": (np.arctan2(seg1.ua_y, seg1.ua_x), np.arctan2(entry[1], entry[0]) + 0.0 * t0x),
        "t1": (np.arctan2(seg1.ub_y, seg1.ub_x) - th1 + np.pi, g12 + np.pi),
        "t2": (np.arctan2(seg2.ua_y, seg2.ua_x), g12),
        "t3": (np.arctan2(seg2.ub_y, seg2.ub_x) - th2 + np.pi, np.arctan2(-q3y, -q3x)),
    }
    points = {"t0": (t0x, t0y), "t1": (q1x, q1y), "t2": (t2x, t2y), "t3": (q3x, q3y)}
    out = {}
    for name, (phi, g) in free.items():
        turn = _wrap(phi - g)
        g = g if np.shape(g) == (len(P), 1) else np.broadcast_to(g, (len(P), 1))
        out[name] = ((turn.min(axis=1), turn.max(axis=1)), g, points[name])
    return out


def post_gap_violation(params, lengths, theta1, theta2, *, entry, radius_mm: float, tendon_d_mm: float,
                       clearance_mm: float, spans: dict | None = None) -> np.ndarray:
    """(N,) mm by which the exit posts of one free span (t0 on the palm and t1 on the proximal
    link over ``theta1``; t2 on the proximal link and t3 on the distal link over ``theta2``) come
    closer than their solids' radii plus ``clearance_mm``: both lie in the flexor plane on
    neighbouring bodies. The posts stand where the printed parts first put them, on the side the
    line turns, 2R / (1 + cos(range / 2)) from the point towards the middle of the turn (the
    equal-ripple place of :func:`cadgen.geometry.exits`). ``spans``: :func:`free_spans` of the
    same arguments, when the caller has it already."""
    if spans is None:
        spans = free_spans(params, lengths, theta1, theta2, entry=entry)
    centres = {}
    for name, ((lo, hi), g, (px, py)) in spans.items():
        side = np.where(lo + hi >= 0.0, 1.0, -1.0)[:, None]
        mid = g + ((lo + hi) / 2)[:, None]
        a = 2.0 * radius_mm / (1.0 + np.cos(((hi - lo) / 2)[:, None]))
        centres[name] = (px - side * a * np.sin(mid), py + side * a * np.cos(mid))
    apart = 2.0 * (radius_mm + tendon_d_mm / 2 + POST_FLANGE_MM) + clearance_mm
    v = 0.0
    for fixed, moving, theta in (("t0", "t1", theta1), ("t2", "t3", theta2)):
        (ax, ay), (bx, by) = centres[fixed], centres[moving]
        th = np.asarray(theta, dtype=float)[None, :]
        c, s = np.cos(th), np.sin(th)
        dist = np.hypot(bx * c - by * s - ax, bx * s + by * c - ay)
        v = v + np.maximum(apart - dist.min(axis=1), 0.0)
    return v


def exit_violation(turns: dict[str, tuple[np.ndarray, np.ndarray]], *, radius_mm: float,
                   max_miss_mm: float, min_turn_rad: float) -> np.ndarray:
    """Violation (N,) >= 0 of the exits' rules: the line turns one way by at least ``min_turn_rad``
    at every routing point (rad short of that), and the equal-ripple miss R tan^2(range/4) of each
    point stays within ``max_miss_mm`` (mm over it)."""
    v = 0.0
    for lo, hi in turns.values():
        side = np.where(lo + hi >= 0.0, 1.0, -1.0)
        smallest = np.where(side > 0, lo, -hi)  # negative when the turns straddle the channel
        v = v + np.maximum(min_turn_rad - smallest, 0.0)
        v = v + np.maximum(radius_mm * np.tan((hi - lo) / 4.0) ** 2 - max_miss_mm, 0.0)
    return v


def joint_samples(model, *, step_rad: float, margin_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """theta1 and theta2 samples (rad) over the ranges the template's pose families cover (the
    fingertip and enveloping theta1 ranges with theta2 = 90 deg - theta1 and 180 deg - 2 theta1),
    plus ``margin_rad`` each side."""
    ft = np.radians(model.fingertip_theta1_deg)
    en = np.radians(model.enveloping_theta1_deg)
    a1, b1 = min(ft[0], en[0]), max(ft[1], en[1])
    t2 = [np.pi / 2 - ft[0], np.pi / 2 - ft[1], np.pi - 2 * en[0], np.pi - 2 * en[1]]
    a2, b2 = min(t2), max(t2)
    return (np.arange(a1 - margin_rad, b1 + margin_rad + 1e-12, step_rad),
            np.arange(a2 - margin_rad, b2 + margin_rad + 1e-12, step_rad))
