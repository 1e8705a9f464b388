"""Joint torques of Eq. 1 and the contact torque direction of Eq. 2, batched.

tau_r(f, theta) = J_a f + J_p k_l dl + K_j dtheta, flexion positive (N·mm):

* Flexor (J_a f): the motor pulls with tension f; the tendon enters t0 travelling along
  ``model.flexor_entry``, passes the proximal joint J1 (between t0 and t1) and the distal joint J2
  (between t2 and t3) as a taut string on the inner side of the joint mandrels (radii r1, r2),
  and is anchored at t3. The generalized torque at a joint is the moment, about that joint, of
  the tension in the string where it leaves the body proximal to the joint. The mandrels are
  fixed to the proximal body of their joint (palm for J1, proximal link for J2), so the tension
  that counts is the one after the wrap.
* Friction (moving regimes only): every change of direction of the flexor on its way from the
  motor, at t0, around mandrel 1, at t1, at t2 and around mandrel 2, multiplies the tension by
  exp(-mu * angle) (capstan). Holding (f_inf) and opening (f = 0) are frictionless.
* Extensor (J_p k_l dl): always wrapped on the outer side of both mandrels, so its moment arms
  are -r1 and -r2; stretched by dl + r1 (theta1 - theta1_open) + r2 (theta2 - theta2_open), it
  pulls with k_l times that and never pushes.
* Joint springs (K_j dtheta): tau_i = -k_i (pretension_i + theta_i - theta_i_open).

Parameter arrays have shape (N, 16) in :data:`cadgen.design.KINETIC_PARAMS` order; link lengths
shape (N, 3) = (L0, L1, L2) or (3,). Poses broadcast against the design axis: theta arrays of
shape (P,) give results of shape (N, P).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .tendon import capstan, string_past_disc, turn_angle


@dataclass(frozen=True)
class Torques:
    """Torque components at each (design, pose); each array has shape (N, P)."""

    fric1: np.ndarray  # flexor torque per newton of motor tension, moving regimes (friction)
    fric2: np.ndarray
    free1: np.ndarray | None  # flexor torque per newton, frictionless (holding; None: not asked for)
    free2: np.ndarray | None
    passive1: np.ndarray  # joint springs + extensor (the whole torque at f = 0)
    passive2: np.ndarray
    flexor_length: np.ndarray | None  # mm, t0 to t3 along the path (None: not asked for)
    extensor_force: np.ndarray  # N
    wrapped1: np.ndarray  # bool: flexor on mandrel 1
    wrapped2: np.ndarray

    def moving(self, force):
        """(tau1, tau2) with the motor pulling ``force`` N while the tendon slides (friction)."""
        return force * self.fric1 + self.passive1, force * self.fric2 + self.passive2

    def holding(self):
        """(tau1, tau2) direction for a very large force: frictionless flexor only."""
        return self.free1, self.free2

    def opening(self):
        """(tau1, tau2) with no tendon force."""
        return self.passive1, self.passive2


def _columns(params):
    p = np.asarray(params, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    return [p[:, i:i + 1] for i in range(p.shape[1])]


def _lengths(lengths, n):
    """(L0, L1, L2) columns (N, 1), or (1, 1) when every design has the same lengths (then the
    joint positions, which depend on the lengths and the poses only, are computed once per pose
    instead of once per design and pose: the same values)."""
    arr = np.asarray(lengths, dtype=float)
    if arr.ndim == 1:
        arr = arr.reshape(1, 3)
    return arr[:, 0:1], arr[:, 1:2], arr[:, 2:3]


def _palm_point(j1x, t0x, t0y, th1):
    """t0 in the palm frame, (j1x + t0x + 0 theta1, t0y + 0 theta1): the palm frame at J1 has
    angle 0, so the point is the same at every pose. Where every theta1 is finite and of one sign
    the zero 0 * theta1 is the same at every pose too, and the point is computed for the first
    pose only (broadcasting against the others, the same values): the string past mandrel 1 then
    does its t0 end's arithmetic once per design."""
    first = th1[..., :1]
    if first.size and np.all(np.signbit(th1) == np.signbit(first)) and np.all(np.isfinite(th1)):
        th1 = first
    return j1x + t0x + 0.0 * th1, t0y + 0.0 * th1


def _routing_world(t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y, L0, L1, L2, th1, th2, *, t0: bool = True,
                   t3: bool = True, t12: bool = True):
    """Joint positions and routing points t0..t3 in the palm frame (broadcasting arrays); without
    ``t0`` / ``t3`` / ``t12`` that point (t1 and t2 for ``t12``) is None (not computed)."""
    j1x = 0.5 * L0
    c1, s1 = np.cos(th1), np.sin(th1)
    j2x, j2y = j1x + L1 * c1, L1 * s1
    p0 = _palm_point(j1x, t0x, t0y, th1) if t0 else None
    p1 = (j2x + t1x * c1 - t1y * s1, j2y + t1x * s1 + t1y * c1) if t12 else None
    p2 = (j2x + t2x * c1 - t2y * s1, j2y + t2x * s1 + t2y * c1) if t12 else None
    p3 = None
    if t3:
        phi2 = th1 + th2
        c2, s2 = np.cos(phi2), np.sin(phi2)
        tipx, tipy = j2x + L2 * c2, j2y + L2 * s2
        p3 = (tipx + t3x * c2 - t3y * s2, tipy + t3x * s2 + t3y * c2)
    return j1x, j2x, j2y, p0, p1, p2, p3


def routing_points(params, lengths, theta1, theta2):
    """Palm-frame joints and routing points for N designs at P poses.

    Returns ``(j1x, (j2x, j2y), [(x, y) of t0, t1, t2, t3])`` with arrays of shape (N, P).
    """
    (t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y, *_rest) = _columns(params)
    L0, L1, L2 = _lengths(lengths, t0x.shape[0])
    th1 = np.atleast_1d(np.asarray(theta1, dtype=float))
    th2 = np.atleast_1d(np.asarray(theta2, dtype=float))
    if th1.ndim == 1:
        th1, th2 = th1[None, :], th2[None, :]
    j1x, j2x, j2y, p0, p1, p2, p3 = _routing_world(t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y,
                                                   L0, L1, L2, th1, th2)
    shape = p1[0].shape
    return (np.broadcast_to(j1x + 0.0 * th1, shape), (np.broadcast_to(j2x, shape), np.broadcast_to(j2y, shape)),
            [(np.broadcast_to(p0[0], shape), np.broadcast_to(p0[1], shape)), p1, p2, p3])


@dataclass(frozen=True)
class ArmCorrection:
    """How much a built finger's flexor moment arms differ from the model's (as built - model,
    mm), tabulated over theta1 (J1) and theta2 (J2), rad, ascending; linear in between, constant
    beyond. From :mod:`cadgen.geometry.asbuilt`."""

    theta1: tuple[float, ...]
    d_arm1_mm: tuple[float, ...]
    theta2: tuple[float, ...]
    d_arm2_mm: tuple[float, ...]

    def apply(self, th1, th2, arm1, arm2):
        return (arm1 + np.interp(th1, self.theta1, self.d_arm1_mm),
                arm2 + np.interp(th2, self.theta2, self.d_arm2_mm))


@dataclass(frozen=True)
class FlexorPath:
    """What the torques at each (design, pose) need that does not depend on friction: the
    flexor's moment arms, its changes of direction, its length and the passive torques; arrays of
    shape (N, P). Computed once, it gives the torques for any mu (:func:`torques_at`), e.g. the
    closing (+mu) and the releasing (-mu) regimes of the same poses."""

    theta1: np.ndarray  # the poses as given (rad)
    theta2: np.ndarray
    arm1: np.ndarray  # model arms (mm), frictionless
    arm2: np.ndarray
    angle1: np.ndarray  # direction change before J1's tension counts: entry turn at t0 + wrap 1
    angle2: np.ndarray  # direction change between J1 and J2: turns at t1 and t2 + wrap 2
    passive1: np.ndarray
    passive2: np.ndarray
    flexor_length: np.ndarray | None  # None: not asked for
    extensor_force: np.ndarray
    wrapped1: np.ndarray
    wrapped2: np.ndarray

    def columns(self, sel: slice) -> "FlexorPath":
        """The same path at the poses ``sel`` only."""
        return FlexorPath(*(None if (v := getattr(self, f.name)) is None else v[..., sel] for f in fields(self)))


def flexor_path(params, lengths, theta1, theta2, *, entry=(0.0, 1.0), open_theta=(0.0, 0.0),
                length: bool = True) -> FlexorPath:
    """The friction-independent part of :func:`joint_torques` for N designs at P poses; without
    ``length`` the flexor's length is left out (None), which the torques do not need."""
    th1, th2 = _poses(theta1, theta2)
    k1, pre1, k2, pre2, kl, dl, r1, r2 = _columns(params)[8:]
    passive1, passive2, f_ext = passive_torques((k1, pre1, k2, pre2, kl, dl, r1, r2), th1, th2, open_theta)
    at = _distinct_theta1(th1, th2)
    if at is None:
        j1, j2, d12 = flexor_sides(params, lengths, th1, th2, entry=entry)
        seg1, turn0, turn1 = j1
        seg2, turn2 = j2
        return FlexorPath(
            theta1=th1, theta2=th2, arm1=seg1.arm, arm2=seg2.arm,
            angle1=turn0 + seg1.wrap, angle2=turn1 + turn2 + seg2.wrap,
            passive1=passive1, passive2=passive2,
            flexor_length=seg1.length + d12 + seg2.length if length else None, extensor_force=f_ext,
            wrapped1=seg1.wrapped, wrapped2=seg2.wrapped)
    # The J1 side (t0, mandrel 1, t1 and the t1-t2 span) depends on theta1 alone: computed once
    # per distinct theta1 and spread over the poses, value for value what every pose would give.
    distinct, back = at
    (seg1, turn0, turn1), _, d12 = flexor_sides(params, lengths, distinct, np.zeros_like(distinct),
                                                entry=entry, j2=False)
    _, (seg2, turn2), _ = flexor_sides(params, lengths, th1, th2, entry=entry, j1=False)
    return FlexorPath(
        theta1=th1, theta2=th2, arm1=seg1.arm[:, back], arm2=seg2.arm,
        angle1=(turn0 + seg1.wrap)[:, back], angle2=turn1[:, back] + turn2 + seg2.wrap,
        passive1=passive1, passive2=passive2,
        flexor_length=(seg1.length + d12)[:, back] + seg2.length if length else None, extensor_force=f_ext,
        wrapped1=seg1.wrapped[:, back], wrapped2=seg2.wrapped)


def _distinct_theta1(th1, th2):
    """(distinct theta1 (P',), index (P,) back to the poses) when one row of poses, shared by
    every design, repeats some theta1 (compared bit for bit); else None."""
    if th1.shape[0] != 1 or th1.shape != th2.shape:
        return None
    bits, first, back = np.unique(th1[0].view(np.int64), return_index=True, return_inverse=True)
    if bits.size == th1.shape[1]:
        return None
    return th1[0, first], back


def _poses(theta1, theta2):
    th1 = np.asarray(theta1, dtype=float)
    th2 = np.asarray(theta2, dtype=float)
    if th1.ndim == 1:
        th1, th2 = th1[None, :], th2[None, :]
    return th1, th2


def flexor_sides(params, lengths, theta1, theta2, *, entry=(0.0, 1.0), j1: bool = True, j2: bool = True):
    """The flexor's geometry on either side of the t1-t2 span, for N designs at P poses:
    ``(j1, j2, d12)`` with j1 = (segment past mandrel 1, entry turn at t0, turn at t1) and
    j2 = (segment past mandrel 2, turn at t2), None for a side not asked for, and d12 the t1-t2
    span. t1 and t2 both sit on the proximal link, so the J1 side depends on theta1 only and the
    J2 side on theta2 only (:mod:`cadgen.kinetics.envelop_set` computes them apart)."""
    return flexor_sides_and_points(params, lengths, theta1, theta2, entry=entry, j1=j1, j2=j2)[:3]


def flexor_sides_and_points(params, lengths, theta1, theta2, *, entry=(0.0, 1.0), j1: bool = True,
                            j2: bool = True, span=None, j2_start=None):
    """:func:`flexor_sides` plus the joints and routing points it placed and the t1-t2 span's
    direction: ``(j1, j2, d12, (j1x, j2x, j2y, p0, p1, p2, p3), (ux, uy))`` as
    :func:`_routing_world` returns the points (p0 None without the J1 side, p3 None without the
    J2 side). ``span``: ``(p1, p2, (ux, uy))`` at these poses, when the caller has them (e.g.
    gathered from a J1 side computed at the same theta1: they depend on theta1 only); d12 is then
    None. ``j2_start``: :func:`~cadgen.kinetics.tendon.string_end` of t2 about J2 with r2 (also a
    function of theta1 alone), when the caller has it."""
    (t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y, *_springs, r1, r2) = _columns(params)
    L0, L1, L2 = _lengths(lengths, t0x.shape[0])
    th1, th2 = _poses(theta1, theta2)
    points = _routing_world(t0x, t0y, t1x, t1y, t2x, t2y, t3x, t3y, L0, L1, L2, th1, th2, t0=j1, t3=j2,
                            t12=span is None)
    j1x, j2x, j2y, p0, _p1, _p2, p3 = points
    if span is None:
        (p1x, p1y), (p2x, p2y) = _p1, _p2
        dx, dy = p2x - p1x, p2y - p1y
        d12 = np.hypot(dx, dy)
        d12_safe = np.where(d12 > 0, d12, 1.0)
        ux, uy = dx / d12_safe, dy / d12_safe
    else:
        (p1x, p1y), (p2x, p2y), (ux, uy) = span
        points = (j1x, j2x, j2y, p0, (p1x, p1y), (p2x, p2y), p3)
        d12 = None
    side1 = side2 = None
    if j1:
        seg1 = string_past_disc(p0[0], p0[1], p1x, p1y, j1x, 0.0, r1)
        ex, ey = entry
        norm = np.hypot(ex, ey)
        ex, ey = ex / norm, ey / norm
        side1 = (seg1, turn_angle(ex, ey, seg1.ua_x, seg1.ua_y), turn_angle(seg1.ub_x, seg1.ub_y, ux, uy))
    if j2:
        seg2 = string_past_disc(p2x, p2y, p3[0], p3[1], j2x, j2y, r2, a_end=j2_start)
        side2 = (seg2, turn_angle(ux, uy, seg2.ua_x, seg2.ua_y))
    return side1, side2, d12, points, (ux, uy)


def passive_torques(springs, th1, th2, open_theta):
    """(tau1, tau2, extensor force) of the joint springs and the extensor at poses th1, th2 (rad;
    broadcasting against the spring columns ``springs`` = (k1, pre1, k2, pre2, kl, dl, r1, r2))."""
    k1, pre1, k2, pre2, kl, dl, r1, r2 = springs
    d1 = th1 - open_theta[0]
    d2 = th2 - open_theta[1]
    stretch = dl + r1 * d1 + r2 * d2
    f_ext = kl * np.maximum(stretch, 0.0)
    return -k1 * (pre1 + d1) - f_ext * r1, -k2 * (pre2 + d2) - f_ext * r2, f_ext


def torques_at(path: FlexorPath, *, mu: float, arm_correction: ArmCorrection | None = None,
               holding: bool = True) -> Torques:
    """The torque components on ``path`` with capstan friction ``mu`` (negative: the tendon is
    paid out); ``arm_correction`` replaces the model's flexor arms by a built finger's; without
    ``holding`` the frictionless torques (free1, free2) are left out (None)."""
    cut1 = capstan(path.angle1, mu)
    cut2 = cut1 * capstan(path.angle2, mu)
    arm1, arm2 = path.arm1, path.arm2
    if arm_correction is not None:
        arm1, arm2 = arm_correction.apply(path.theta1, path.theta2, arm1, arm2)
    return Torques(
        fric1=arm1 * cut1, fric2=arm2 * cut2,
        free1=arm1 + 0.0 * arm2 if holding else None, free2=arm2 + 0.0 * arm1 if holding else None,
        passive1=path.passive1, passive2=path.passive2,
        flexor_length=path.flexor_length,
        extensor_force=path.extensor_force,
        wrapped1=path.wrapped1, wrapped2=path.wrapped2,
    )


def joint_torques(params, lengths, theta1, theta2, *, mu: float, entry=(0.0, 1.0),
                  open_theta=(0.0, 0.0), arm_correction: ArmCorrection | None = None,
                  length: bool = True) -> Torques:
    """Evaluate the torque components for N designs at P poses (see the module docstring).
    ``arm_correction`` replaces the model's flexor arms by a built finger's; without ``length``
    ``flexor_length`` is None."""
    return torques_at(flexor_path(params, lengths, theta1, theta2, entry=entry, open_theta=open_theta,
                                  length=length),
                      mu=mu, arm_correction=arm_correction)


def contact_torque_direction(theta2, proximal_length, distal_length, *, proximal_contact):
    """tau_eq of Eq. 2 as a unit vector (tau1, tau2): the joint torque that unit contact forces at
    mid-link on the inner faces can balance.

    A unit force on the inner face of the distal link at mid-length, normal to the link, has
    moments L1 cos(theta2) + L2/2 about J1 and L2/2 about J2 (the face offset drops out because
    the force is normal to the face); a proximal contact adds L1/2 about J1. The finger must apply
    the opposite of the contacts' (extending) torque, so tau_eq points into flexion.
    """
    theta2 = np.asarray(theta2, dtype=float)
    L1 = np.asarray(proximal_length, dtype=float)
    L2 = np.asarray(distal_length, dtype=float)
    e1 = L1 * np.cos(theta2) + 0.5 * L2 + np.where(proximal_contact, 0.5 * L1, 0.0)
    e2 = 0.5 * L2 + 0.0 * e1
    norm = np.hypot(e1, e2)
    return e1 / norm, e2 / norm
