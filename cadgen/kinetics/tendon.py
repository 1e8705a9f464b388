"""Tendon paths: the taut string past a joint mandrel, and capstan friction.

All functions are elementwise over numpy arrays of any broadcastable shape, so one call handles
N designs x P poses. Points are given as separate x / y arrays (mm).

The one geometric primitive is :func:`string_past_disc`: a string from A to B that must keep the
disc (O, r) on its *right* (looking along the direction of travel A -> B). In a link frame with x
distal and y towards the inner side, a flexor that passes on the inner side of its joint has the
joint on its right, so its moment arm about O is positive (flexion). The extensor is never routed
through this function: it stays wrapped on the outer side, so its moment arm is exactly -r.

The string is the shortest path that keeps O on its right outside the open disc:
- straight, while the segment AB clears the disc (its moment arm is then the signed
  perpendicular distance from O to the line AB);
- otherwise tangent - arc - tangent, wrapping the disc clockwise; its moment arm is then exactly
  r, and its length is sqrt(|OA|^2 - r^2) + sqrt(|OB|^2 - r^2) + r * wrap.

With alpha_A, alpha_B the polar angles of A and B about O and beta = arccos(r / |OP|) the angle
between OP and the tangent point, the clockwise sweep from A to B is
Delta = (alpha_A - alpha_B) mod 2 pi and the wrap angle is Delta - beta_A - beta_B. The string
wraps exactly when that is positive; it releases the disc when it reaches zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class StringSegment:
    """A string from A to B past one disc. Arrays share the broadcast shape of the inputs.

    The moment arm, wrap and contact are computed at once; the length and the travel directions
    on first use (a search needs only some of them: the torques never read the length)."""

    arm: np.ndarray  # mm; moment about O of a unit tension pulling B back towards A
    wrap: np.ndarray  # rad, >= 0; arc angle in contact with the disc
    wrapped: np.ndarray  # bool
    _tangent: tuple = field(repr=False, compare=False)  # d_a, d_b, r, wrap (unclipped), s_len
    _angles: tuple = field(repr=False, compare=False)  # alpha_a, beta_a, alpha_b, beta_b, ux, uy

    @cached_property
    def length(self) -> np.ndarray:
        """mm: tangent - arc - tangent where the string wraps, the straight span elsewhere."""
        d_a, d_b, r, wrap, s_len = self._tangent
        t_len = np.sqrt(d_a * d_a - r * r) + np.sqrt(d_b * d_b - r * r) + r * np.maximum(wrap, 0.0)
        return np.where(self.wrapped, t_len, s_len)

    @cached_property
    def _leaving_a(self) -> tuple[np.ndarray, np.ndarray]:
        alpha_a, beta_a, _alpha_b, _beta_b, ux, uy = self._angles
        return _direction(self.wrapped, alpha_a - beta_a, ux, uy)

    @cached_property
    def _arriving_b(self) -> tuple[np.ndarray, np.ndarray]:
        _alpha_a, _beta_a, alpha_b, beta_b, ux, uy = self._angles
        return _direction(self.wrapped, alpha_b + beta_b, ux, uy)

    @property
    def ua_x(self) -> np.ndarray:
        """Unit travel direction leaving A (x)."""
        return self._leaving_a[0]

    @property
    def ua_y(self) -> np.ndarray:
        return self._leaving_a[1]

    @property
    def ub_x(self) -> np.ndarray:
        """Unit travel direction arriving at B (x)."""
        return self._arriving_b[0]

    @property
    def ub_y(self) -> np.ndarray:
        return self._arriving_b[1]


def string_end(px, py, ox, oy, r):
    """What :func:`string_past_disc` computes of one end P alone: (|P - O| kept off the disc,
    the polar angle of P about O, the angle beta between OP and the tangent point)."""
    px, py, ox, oy, r = (np.asarray(v, dtype=float) for v in (px, py, ox, oy, r))
    return _end(px - ox, py - oy, r * (1.0 + 1e-12), r)


def _end(pax, pay, rim, r):
    d = np.maximum(np.hypot(pax, pay), rim)
    return d, np.arctan2(pay, pax), np.arccos(r / d)


def string_past_disc(ax, ay, bx, by, ox, oy, r, *, a_end=None) -> StringSegment:
    """Taut string A -> B keeping the disc (O, r) on its right. See the module docstring.

    A point inside the disc is treated as lying on its rim (such designs are infeasible and are
    rejected before they are optimized; the clamp only keeps the arithmetic finite). ``a_end``:
    :func:`string_end` of A (with the same O and r), when the caller has it (e.g. computed once
    for several B).
    """
    # Element-wise arithmetic broadcasts by itself; every output has the broadcast shape.
    ax, ay, bx, by, ox, oy, r = (np.asarray(v, dtype=float) for v in (ax, ay, bx, by, ox, oy, r))
    pbx, pby = bx - ox, by - oy
    rim = r * (1.0 + 1e-12)
    d_a, alpha_a, beta_a = _end(ax - ox, ay - oy, rim, r) if a_end is None else a_end
    d_b, alpha_b, beta_b = _end(pbx, pby, rim, r)
    sweep = _sweep(alpha_a - alpha_b)
    wrap = sweep - beta_a - beta_b
    wrapped = wrap > 0.0

    # Straight segment. Its length and direction count only where the string does not wrap
    # (the arm, the length and the travel directions take the wrapped values elsewhere), so
    # the length (hypot: the string's slowest operation) is computed there only, 1 elsewhere.
    sx, sy = bx - ax, by - ay
    s_len = np.ones(np.broadcast_shapes(sx.shape, wrapped.shape))
    np.hypot(sx, sy, out=s_len, where=~wrapped)
    s_safe = np.where(s_len > 0.0, s_len, 1.0)
    ux, uy = sx / s_safe, sy / s_safe
    # Moment about O of a unit force at B pointing back to A: (B - O) x (A - B) / |AB|, i.e.
    # pbx (-uy) - pby (-ux), written without the negations (the same value: rounding is
    # symmetric, and x - x is +0 either way).
    arm_straight = pby * ux - pbx * uy

    # Tangent - arc - tangent (StringSegment.length). Travel is clockwise about O, so the
    # tangent direction at the rim point of polar angle phi is (sin phi, -cos phi).
    return StringSegment(
        arm=np.where(wrapped, r, arm_straight),
        wrap=np.where(wrapped, wrap, 0.0),
        wrapped=wrapped,
        _tangent=(d_a, d_b, r, wrap, s_len),
        _angles=(alpha_a, beta_a, alpha_b, beta_b, ux, uy),
    )


def _direction(wrapped, phi, ux, uy) -> tuple[np.ndarray, np.ndarray]:
    """The travel direction at one end: (sin phi, -cos phi) where the string wraps, the straight
    direction (ux, uy) elsewhere. The same values as np.where over sin and cos of every element,
    but the sines and cosines (float64 sin and cos are the string's slowest operations,
    evaluated element by element) only where the string wraps."""
    shape = wrapped.shape
    x, y = _full(ux, shape), _full(uy, shape)
    if wrapped.any():
        if np.shape(phi) != shape:  # one end fixed (:func:`cadgen.kinetics.torques._palm_point`):
            phi = _full(phi, shape)  # sin and cos see a whole array, as they do for the other end
        np.sin(phi, out=x, where=wrapped)
        np.cos(phi, out=y, where=wrapped)
        np.negative(y, out=y, where=wrapped)
    return x, y


def _full(a, shape) -> np.ndarray:
    """A fresh C-ordered array of ``shape`` holding ``a`` (broadcast: an exact copy)."""
    out = np.empty(shape)
    out[...] = a
    return out


def _sweep(diff):
    """np.mod(diff, 2 pi) for a difference of two arctan2 angles (-2 pi <= diff <= 2 pi), value
    for value (what fmod and the sign fix of np.mod give there, +0.0 included), at a third of
    the cost: np.mod is the slowest operation of the string."""
    return np.where(diff < 0.0, diff + TWO_PI, np.where((diff == 0.0) | (diff == TWO_PI), 0.0, diff))


def turn_angle(ux, uy, vx, vy) -> np.ndarray:
    """Unsigned angle (rad, 0..pi) between two travel directions: the tendon's change of direction."""
    cross = ux * vy - uy * vx
    dot = ux * vx + uy * vy
    return np.arctan2(np.abs(cross), dot)


def capstan(angle, mu) -> np.ndarray:
    """Tension ratio T_out / T_in after a change of direction ``angle`` (rad): exp(-mu * angle)."""
    return np.exp(-np.asarray(mu) * np.asarray(angle))
