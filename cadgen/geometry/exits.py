"""Flexor exits that make the printed tendon bend where the model bends it (mm, rad, part frames).

The kinetic model bends the flexor at the routing points t0..t3: its free spans (t0 to t1 past
mandrel 1, t2 to t3 past mandrel 2) are straight lines *through* the points. A line cannot bend
at a point, so every routing point gets a **post**: a solid disc in the flexor plane that the line
wraps, with a surface radius of ``fabrication.min_bend_radius_mm`` (the line's centre line then
runs at R = that radius + d/2 about the post's centre). Inside its part the line arrives along
a straight bore tangent to the post (the channel curves into the exit over the post), wraps it,
and leaves it tangentially into the free span; a fan-shaped exit opens the part for every
direction the free span takes over the joint range.

Where the post sits. A free span leaving in direction phi touches the post's centre-line circle at
T(phi); the line through T(phi) misses the routing point by h(phi) = a cos(phi - phi_c) - R, with
the post's centre at distance a from the point on the inner side of the mid direction phi_c. Over
the range of directions [phi_c - D/2, phi_c + D/2] the worst miss is smallest (equal ripple) for
a = 2R / (1 + cos(D/2)), and it is then R tan^2(D/4): 0.03 mm for a 30 deg range at R = 2.25 mm.
The moment arm of a free span about its joint is the distance from the joint to the line, so its
error is at most the larger of its two ends' misses (the joint lies between them).

Direction ranges come from the kinetic model (string past the mandrel disc) over the template's
joint ranges with a small margin, so every pose of both pose sets is covered.

Travel convention of this module: for each exit, ``channel_dir`` g is the direction the line
travels *inside the part towards the post*, and the free directions point *away from the post*
into the free span (for t1 and t3, whose free span arrives at the part, the travel is reversed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import CrossSection, Manifold, OpType
from matplotlib.path import Path as MplPath
from scipy.optimize import minimize

from ..design import Design
from ..errors import StageError
from ..kinetics.spans import POST_FLANGE_MM
from ..kinetics.tendon import string_past_disc
from .layout import joint_ranges

#: Sampling of the joint ranges for the free-span directions (rad) and the margin beyond them.
DIRECTION_STEP_RAD = math.radians(0.5)
RANGE_MARGIN_RAD = math.radians(2.0)
#: Extra turn covered by the post's arc band and the exit fan beyond the extreme directions (rad).
FAN_MARGIN_RAD = math.radians(2.0)
#: Angular step of the arc band and of the fan's wedges (rad).
FAN_STEP_RAD = math.radians(2.0)
#: Segments of a post's circle (fine: the line wraps the polygon).
POST_SEGMENTS = 96
#: Segments of the small circles whose hulls make the bands and wedges.
CAP_SEGMENTS = 24
#: How far an exit fan is cut beyond where its ray leaves the part's outline (mm).
FAN_OVERRUN_MM = 0.6
#: How far a post's flanges reach beyond the line on it (mm; the kinetic search's post rule uses it).
FLANGE_MM = POST_FLANGE_MM
#: Extra room kept between an exit fan and the joint's mandrel (mm).
FAN_KEEP_OUT_MM = 0.05
#: Longest exit fan ray (mm).
FAN_MAX_MM = 30.0

EXIT_PARTS = {"t0": "palm", "t1": "proximal_link", "t2": "proximal_link", "t3": "distal_link"}


def _unit(phi):
    return np.array([math.cos(phi), math.sin(phi)])


def _left(phi):
    return np.array([-math.sin(phi), math.cos(phi)])


def _ang(v) -> float:
    return math.atan2(float(v[1]), float(v[0]))


def _wrap(a):
    """Angle(s) wrapped into [-pi, pi) (a float, or an array element-wise with the same values)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Exit:
    """One routing point's post and exit in its part's frame (flexor plane, mm / rad)."""

    name: str  # t0 .. t3
    part: str
    point: tuple[float, float]  # the routing point
    centre: tuple[float, float]  # post centre
    radius_mm: float  # centre-line radius R about the post (surface radius + d/2)
    side: int  # +1: the line turns left (post on its left), -1: right
    channel_dir: float  # angle of g (travel inside the part towards the post)
    free_lo: float  # free-span directions (angles, away from the post) covered by the fan
    free_hi: float
    model_miss_mm: float  # designed worst arm error of this point's free span (mm)

    def contact(self, phi: float) -> np.ndarray:
        """Where the line travelling in direction ``phi`` touches the post's centre-line circle."""
        return np.asarray(self.centre) - self.side * self.radius_mm * _left(phi)

    @property
    def channel_point(self) -> np.ndarray:
        """Where the straight bore meets the post (the line's contact point at direction g)."""
        return self.contact(self.channel_dir)

    def miss(self, phi) -> np.ndarray:
        """Signed distance of the free span's line in direction ``phi`` from the routing point."""
        phi = np.asarray(phi, dtype=float)
        c = np.asarray(self.centre) - np.asarray(self.point)
        left = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
        return self.side * (left @ c) - self.radius_mm


# --------------------------------------------------------------------------------------------
# Directions of the free spans in the part frames


def joint_samples(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """theta1 and theta2 samples (rad) over the joint ranges plus a margin."""
    (a1, b1), (a2, b2) = joint_ranges(design)
    th1 = np.arange(a1 - RANGE_MARGIN_RAD, b1 + RANGE_MARGIN_RAD + 1e-12, DIRECTION_STEP_RAD)
    th2 = np.arange(a2 - RANGE_MARGIN_RAD, b2 + RANGE_MARGIN_RAD + 1e-12, DIRECTION_STEP_RAD)
    return th1, th2


def free_directions(design: Design) -> dict[str, np.ndarray]:
    """Angles (rad, part frame) of the free span leaving each routing point, away from the point,
    over the joint ranges: t0 in the palm frame, t1 and t2 in the proximal frame, t3 in the distal
    frame. From the model's taut string past each mandrel."""
    r, d = design.routing, design.dimensions
    L1, L2 = d.proximal_length_mm, d.distal_length_mm
    th1, th2 = joint_samples(design)
    # J1 at the origin of the palm-at-J1 frame: t0 fixed, t1 on the rotating proximal link.
    q1 = np.array([L1 + r.t1_mm[0], r.t1_mm[1]])
    c, s = np.cos(th1), np.sin(th1)
    seg1 = string_past_disc(r.t0_mm[0], r.t0_mm[1], q1[0] * c - q1[1] * s, q1[0] * s + q1[1] * c,
                            0.0, 0.0, design.mandrels.r1_mm)
    t0 = np.arctan2(seg1.ua_y, seg1.ua_x)
    t1 = np.arctan2(seg1.ub_y, seg1.ub_x) - th1 + math.pi  # reversed, in the proximal frame
    # J2 at the origin of the proximal-at-J2 frame: t2 fixed, t3 on the rotating distal link.
    q3 = np.array([L2 + r.t3_mm[0], r.t3_mm[1]])
    c, s = np.cos(th2), np.sin(th2)
    seg2 = string_past_disc(r.t2_mm[0], r.t2_mm[1], q3[0] * c - q3[1] * s, q3[0] * s + q3[1] * c,
                            0.0, 0.0, design.mandrels.r2_mm)
    t2 = np.arctan2(seg2.ua_y, seg2.ua_x)
    t3 = np.arctan2(seg2.ub_y, seg2.ub_x) - th2 + math.pi
    return {"t0": t0, "t1": t1, "t2": t2, "t3": t3}


# --------------------------------------------------------------------------------------------
# Posts


def _place(name: str, part: str, point, g: float, free: np.ndarray, radius: float, strict: bool = True) -> Exit:
    """Post of one routing point for a channel direction g and the free directions ``free``. Where
    the free span would run straight along the channel at some pose, ``strict`` raises; otherwise
    the post goes on the side of the larger turns (a first guess, for t1 and t2 whose shared bore
    is then turned by the fit until the line bends one way)."""
    turns = _wrap(np.asarray(free, dtype=float) - g)
    turn_lo, turn_hi = float(turns.min()), float(turns.max())
    lo, hi = g + turn_lo, g + turn_hi
    if turn_lo > 0.0 and turn_hi > 0.0:
        side = 1
    elif turn_lo < 0.0 and turn_hi < 0.0:
        side = -1
    elif not strict:
        side = 1 if turn_hi >= -turn_lo else -1
    else:
        raise StageError("build", f"flexor exit at routing point {name}: the free span runs straight along"
                                  f" the channel at some pose (turn {math.degrees(turn_lo):.1f} .. "
                                  f"{math.degrees(turn_hi):.1f} deg about the channel direction), so no single"
                                  f" exit post can carry it; move {name} off the line of its channel")
    half = (hi - lo) / 2
    mid = (lo + hi) / 2
    a = 2.0 * radius / (1.0 + math.cos(half))
    centre = np.asarray(point, float) + side * a * _left(mid)
    miss = radius * math.tan(half / 2) ** 2
    return Exit(name=name, part=part, point=(float(point[0]), float(point[1])),
                centre=(float(centre[0]), float(centre[1])), radius_mm=radius, side=side, channel_dir=g,
                free_lo=lo, free_hi=hi, model_miss_mm=miss)


def _tangent_dir(c1, side1: int, c2, side2: int, radius: float, strict: bool = True) -> float | None:
    """Direction of the straight line that leaves circle 1 (line turning ``side1`` about it) and
    arrives on circle 2 (turning ``side2``), both of ``radius``: the common tangent."""
    d = np.asarray(c2, float) - np.asarray(c1, float)
    dist, delta = float(np.hypot(*d)), _ang(d)
    k = side2 - side1  # contact points differ by -R (side2 - side1) left(u)
    if k == 0:
        return delta
    ratio = k * radius / dist
    if abs(ratio) >= 1.0:
        if not strict:
            return None
        raise StageError("build", "flexor channel t1 -> t2: the exit posts overlap (the routing points are"
                                  f" {dist:.2f} mm apart, need more than {2 * radius:.2f} mm)")
    # contact(u) = C - side R left(u); (C2 - C1 - k R left(u)) parallel to u <=> d.left(u) = k R,
    # and d.left(u) = |d| sin(delta - u)
    return delta - math.asin(ratio)


def span_arms(ca, side_a: int, cb_local, side_b: int, theta, *, radius: float, mandrel_r: float) -> np.ndarray:
    """Moment arm (mm) about a joint at the origin of the straight line that leaves post a (centre
    ``ca``, fixed; the line turning ``side_a`` about it) and arrives on post b (centre
    ``cb_local`` on the body turned by ``theta``), or the mandrel's radius where that line would
    cut the mandrel disc (the line then wraps the mandrel). Sides are for travel from a to b."""
    th = np.asarray(theta, dtype=float)
    c, s = np.cos(th), np.sin(th)
    cbx, cby = cb_local[0] * c - cb_local[1] * s, cb_local[0] * s + cb_local[1] * c
    dx, dy = cbx - ca[0], cby - ca[1]
    dist = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx) - np.arcsin(np.clip((side_b - side_a) * radius / dist, -1.0, 1.0))
    lx, ly = -np.sin(phi), np.cos(phi)
    ax, ay = ca[0] - side_a * radius * lx, ca[1] - side_a * radius * ly
    bx, by = cbx - side_b * radius * lx, cby - side_b * radius * ly
    length = np.hypot(bx - ax, by - ay)
    arm = (bx * (ay - by) - by * (ax - bx)) / length
    foot = -(ax * np.cos(phi) + ay * np.sin(phi))
    wrapped = (arm < mandrel_r) & (foot > 0.0) & (foot < length)
    return np.where(wrapped, mandrel_r, arm)


def _model_arms(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """The model's flexor arms at J1 and J2 over :func:`joint_samples` (mm)."""
    r, d = design.routing, design.dimensions
    th1, th2 = joint_samples(design)
    q1 = np.array([d.proximal_length_mm + r.t1_mm[0], r.t1_mm[1]])
    q3 = np.array([d.distal_length_mm + r.t3_mm[0], r.t3_mm[1]])
    out = []
    for (px, py), q, th, rr in ((r.t0_mm, q1, th1, design.mandrels.r1_mm), (r.t2_mm, q3, th2, design.mandrels.r2_mm)):
        c, s = np.cos(th), np.sin(th)
        out.append(string_past_disc(px, py, q[0] * c - q[1] * s, q[0] * s + q[1] * c, 0.0, 0.0, rr).arm)
    return out[0], out[1]


def _fit_pair(ca0, side_a, cb0, side_b, theta, model_arm, *, radius: float, mandrel_r: float,
              penalty, misses) -> tuple[np.ndarray, np.ndarray, float]:
    """Post centres (joint-local) of one free span that minimise the worst difference between its
    as-built arm and the model's over ``theta`` (plus MISS_WEIGHT times the worst distance of the
    line from the routing points, ``misses(ca, cb)``: the span should also *start* at them);
    ``penalty(ca, cb)`` >= 0 keeps them buildable. Starts from the equal-ripple places;
    Nelder-Mead with fixed settings (deterministic)."""

    def worst(x):
        ca, cb = x[:2], x[2:]
        arms = span_arms(ca, side_a, cb, side_b, theta, radius=radius, mandrel_r=mandrel_r)
        return float(np.max(np.abs(arms - model_arm)))

    def objective(x):
        return worst(x) + MISS_WEIGHT * misses(x[:2], x[2:]) + 100.0 * penalty(x[:2], x[2:])

    def errors(x):
        return span_arms(x[:2], side_a, x[2:], side_b, theta, radius=radius, mandrel_r=mandrel_r) - model_arm

    x0 = np.concatenate([ca0, cb0])
    res = minimize(objective, x0, method="Nelder-Mead",
                   options={"xatol": 1e-5, "fatol": 1e-7, "maxiter": 1500, "maxfev": 1500,
                            "initial_simplex": x0 + np.vstack([np.zeros(4), 0.3 * np.eye(4)])})
    x = res.x if res.fun <= objective(x0) else x0
    # Polish the minimax as a smooth problem: min s + w miss subject to |error_k| <= s and no
    # penalty (Nelder-Mead stalls on the kinks of a max).
    y0 = np.concatenate([x, [worst(x)]])
    pol = minimize(lambda y: y[4] + MISS_WEIGHT * misses(y[:2], y[2:4]), y0, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda y: y[4] - errors(y[:4])},
                                {"type": "ineq", "fun": lambda y: y[4] + errors(y[:4])},
                                {"type": "ineq", "fun": lambda y: -penalty(y[:2], y[2:4])}],
                   options={"maxiter": 200, "ftol": 1e-9})
    if np.all(np.isfinite(pol.x)) and objective(pol.x[:4]) < objective(x):
        x = pol.x[:4]
    return x[:2].copy(), x[2:].copy(), worst(x)


def _with_centre(ex: Exit, centre, err: float) -> Exit:
    return Exit(name=ex.name, part=ex.part, point=ex.point, centre=(float(centre[0]), float(centre[1])),
                radius_mm=ex.radius_mm, side=ex.side, channel_dir=ex.channel_dir, free_lo=ex.free_lo,
                free_hi=ex.free_hi, model_miss_mm=err)


_CACHE: dict = {}
#: Weight of the routing points' miss against the arm error in the posts' fit.
MISS_WEIGHT = 0.25
#: Smallest turn kept at t1 and t2 about their shared bore (rad): the line must bend one way.
MIN_TURN_RAD = math.radians(1.0)


def _miss_fn(ex_a: Exit, ex_b: Exit, offset_a, offset_b):
    """misses(ca, cb): worst distance of the free span's line (over the exits' free directions)
    from each routing point, with the centres given joint-local (``offset`` = joint position)."""
    def misses(ca, cb):
        worst = 0.0
        for ex, c, off in ((ex_a, ca, offset_a), (ex_b, cb, offset_b)):
            phi = np.linspace(ex.free_lo, ex.free_hi, 9)
            left = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
            h = ex.side * (left @ (np.asarray(c) + off - np.asarray(ex.point))) - ex.radius_mm
            worst = max(worst, float(np.max(np.abs(h))))
        return worst
    return misses


def _turn_margin(free: np.ndarray, g: float, side: int) -> float:
    """How far (rad) the free directions keep from turning the wrong way about g (negative: they
    straddle it)."""
    turns = _wrap(np.asarray(free, dtype=float) - g)
    return float(np.min(side * turns))


def exits(design: Design, *, palm_x_limits: tuple[float, float] | None = None) -> dict[str, Exit]:
    """The four flexor exits of ``design`` (see the module docstring). ``palm_x_limits`` (palm
    frame, mm) bounds where t0's bore may run; the posts of each free span are then fitted so
    that its as-built moment arm follows the model's as closely as the limits allow."""
    key = (repr(design.dimensions), repr(design.routing), repr(design.mandrels), repr(design.fabrication),
           repr(design.model), palm_x_limits)
    if key not in _CACHE:
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[key] = _exits(design, palm_x_limits)
    return dict(_CACHE[key])


def _exits(design: Design, palm_x_limits) -> dict[str, Exit]:
    fab, r, d = design.fabrication, design.routing, design.dimensions
    radius = fab.min_bend_radius_mm + fab.tendon_diameter_mm / 2
    free = free_directions(design)
    L1, L2 = d.proximal_length_mm, d.distal_length_mm
    j1 = d.palm_length_mm / 2
    p0 = np.array([j1 + r.t0_mm[0], r.t0_mm[1]])
    p1 = np.array([L1 + r.t1_mm[0], r.t1_mm[1]])
    p2 = np.array([L1 + r.t2_mm[0], r.t2_mm[1]])
    p3 = np.array([L2 + r.t3_mm[0], r.t3_mm[1]])
    e = np.asarray(design.model.flexor_entry, float)
    e0 = _place("t0", "palm", p0, _ang(e), free["t0"], radius)
    e3 = _place("t3", "distal_link", p3, _ang(-p3), free["t3"], radius)  # bore from J2 out through t3
    g = _ang(p2 - p1)
    e1 = _place("t1", "proximal_link", p1, g + math.pi, free["t1"], radius, strict=False)
    e2 = _place("t2", "proximal_link", p2, g, free["t2"], radius, strict=False)

    th1, th2 = joint_samples(design)
    arm1, arm2 = _model_arms(design)
    shift = fab.channel_clearance_mm / 2
    jp1, jp2 = np.array([j1, 0.0]), np.array([L1, 0.0])

    # Two posts of one free span lie in the same plane on neighbouring bodies: their solids
    # (post_solids' outer radius) keep the running clearance apart at every pose.
    apart = 2 * (radius + fab.tendon_diameter_mm / 2 + FLANGE_MM) + fab.running_clearance_mm

    def near(ca, cb, pa, pb):
        """Posts stay within two radii of their routing points."""
        return (max(0.0, math.hypot(*(ca - pa)) - 2 * radius) + max(0.0, math.hypot(*(cb - pb)) - 2 * radius))

    def clear(ca, cb, theta):
        """How far the posts (a fixed, b on the body turned by theta) come closer than ``apart``."""
        c, s = np.cos(theta), np.sin(theta)
        dist = np.hypot(cb[0] * c - cb[1] * s - ca[0], cb[0] * s + cb[1] * c - ca[1])
        return max(0.0, apart - float(np.min(dist)))

    def palm_penalty(ca):
        if palm_x_limits is None:
            return 0.0
        x = ca[0] + j1 - e0.side * (radius + shift) * _left(e0.channel_dir)[0]
        lo, hi = palm_x_limits
        return max(0.0, lo - x) + max(0.0, x - hi)

    c2, c3, err2 = _fit_pair(np.asarray(e2.centre) - jp2, e2.side, np.asarray(e3.centre), -e3.side,
                             th2, arm2, radius=radius, mandrel_r=design.mandrels.r2_mm,
                             penalty=lambda ca, cb: near(ca, cb, p2 - jp2, p3) + clear(ca, cb, th2),
                             misses=_miss_fn(e2, e3, jp2, np.zeros(2)))
    c2w = c2 + jp2

    def j1_penalty(ca, cb):
        g1 = _tangent_dir(cb, -e1.side, c2w, e2.side, radius, strict=False)
        if g1 is None:
            return 10.0
        turn = (max(0.0, MIN_TURN_RAD - _turn_margin(free["t1"], g1 + math.pi, e1.side))
                + max(0.0, MIN_TURN_RAD - _turn_margin(free["t2"], g1, e2.side)))
        return palm_penalty(ca) + near(ca, cb, p0 - jp1, p1) + clear(ca, cb, th1) + turn

    c0, c1, err1 = _fit_pair(np.asarray(e0.centre) - jp1, e0.side, np.asarray(e1.centre), -e1.side,
                             th1, arm1, radius=radius, mandrel_r=design.mandrels.r1_mm, penalty=j1_penalty,
                             misses=_miss_fn(e0, e1, jp1, np.zeros(2)))
    e0, e3 = _with_centre(e0, c0 + jp1, err1), _with_centre(e3, c3, err2)
    # t1 and t2 share one straight bore: the common tangent of their posts (travel t1 -> t2).
    g = _tangent_dir(c1, -e1.side, c2w, e2.side, radius)
    e1 = _with_centre(_place("t1", "proximal_link", p1, g + math.pi, free["t1"], radius), c1, err1)
    e2 = _with_centre(_place("t2", "proximal_link", p2, g, free["t2"], radius), c2w, err2)
    return {"t0": e0, "t1": e1, "t2": e2, "t3": e3}


# --------------------------------------------------------------------------------------------
# 2D regions (flexor plane): bores, arc bands, fans


def _disc(p, r: float, n: int = CAP_SEGMENTS) -> CrossSection:
    return CrossSection.circle(r, n).translate((float(p[0]), float(p[1])))


def _hull(points, r: float) -> CrossSection:
    return CrossSection.batch_hull([_disc(p, r) for p in points])


def strip(p, q, half_width: float, *, normal_shift=(0.0, 0.0), end_shift=None) -> CrossSection:
    """A straight 2D bore of ``half_width`` from p to q (rounded ends), its centre line shifted by
    ``normal_shift`` at p and ``end_shift`` at q (default: the same)."""
    s0 = np.asarray(normal_shift, float)
    s1 = s0 if end_shift is None else np.asarray(end_shift, float)
    return _hull([np.asarray(p, float) + s0, np.asarray(q, float) + s1], half_width)


def post_shift(ex: Exit, phi: float, clearance_mm: float) -> np.ndarray:
    """Offset from the contact point T(phi) to the bore's centre line: half the clearance away
    from the post (the bore's post-side wall is then tangent to the post)."""
    return -ex.side * (clearance_mm / 2) * _left(phi)


def exit_region(ex: Exit, *, channel_r: float, clearance_mm: float, ray_length) -> CrossSection:
    """The empty 2D region of an exit: the bore wrapping the post from the channel direction to
    beyond the last free direction, and the fan of the free span's tangent rays; ``ray_length(p,
    u)`` gives how far a ray from p along u must be cut (to leave the part)."""
    pieces = []
    g = ex.channel_dir
    if ex.side > 0:  # angles grow from g: g < free_lo <= free_hi
        far, near = ex.free_hi + FAN_MARGIN_RAD, max(ex.free_lo - FAN_MARGIN_RAD, g + FAN_MARGIN_RAD / 4)
    else:
        far, near = ex.free_lo - FAN_MARGIN_RAD, min(ex.free_hi + FAN_MARGIN_RAD, g - FAN_MARGIN_RAD / 4)
    # Arc band: from g round the post to the far end of the fan.
    n = max(2, int(math.ceil(abs(far - g) / FAN_STEP_RAD)) + 1)
    arc = np.linspace(g, far, n)
    centres = [ex.contact(a) + post_shift(ex, a, clearance_mm) for a in arc]
    for a, b in zip(centres[:-1], centres[1:]):
        pieces.append(_hull([a, b], channel_r))
    # Fan: wedges between neighbouring tangent rays over the free directions.
    lo_f, hi_f = sorted((near, far))
    n = max(2, int(math.ceil((hi_f - lo_f) / FAN_STEP_RAD)) + 1)
    rays = []
    for a in np.linspace(lo_f, hi_f, n):
        start = ex.contact(a) + post_shift(ex, a, clearance_mm)
        u = _unit(a)
        rays.append((start, start + u * ray_length(start, u)))
    for (a0, a1), (b0, b1) in zip(rays[:-1], rays[1:]):
        pieces.append(_hull([a0, a1, b0, b1], channel_r))
    return CrossSection.batch_boolean(pieces, OpType.Add)


def post_section(ex: Exit, tendon_d_mm: float) -> CrossSection:
    """The post's disc (surface radius = centre-line radius - d/2)."""
    return _disc(ex.centre, ex.radius_mm - tendon_d_mm / 2, POST_SEGMENTS)


def outline_ray_length(outline: CrossSection, joint=None, keep_out_mm: float = 0.0, *,
                       reach_mm: float | None = None):
    """``ray_length`` for :func:`exit_region`: distance from p along u to where the ray first
    leaves ``outline`` (the part's section before cuts), plus FAN_OVERRUN_MM; and at least to the
    foot of the ``joint`` on the ray and, with ``reach_mm``, on to where the ray meets the circle
    of that radius about the joint (the orbit of the span's other end: the free span runs past the
    mandrel to the neighbouring part, so any of this part's material along the way, such as a
    bar's face beyond the mandrel's slot, would be in its way), but never into the disc of
    ``keep_out_mm`` about the joint (the mandrel, with the fan's half-width)."""

    paths = [MplPath(np.asarray(poly)) for poly in outline.to_polygons() if len(poly) >= 3]
    steps = np.arange(0.0, FAN_MAX_MM, 0.05)

    def length(p, u) -> float:
        pts = np.asarray(p)[None, :] + steps[:, None] * np.asarray(u)[None, :]
        inside = np.zeros(len(pts), dtype=int)
        for path in paths:
            inside += path.contains_points(pts)
        out = inside % 2 == 0
        first = FAN_MAX_MM if not out.any() else float(steps[int(np.argmax(out))]) + FAN_OVERRUN_MM
        if joint is None:
            return first
        rel = np.asarray(joint, float) - np.asarray(p, float)
        foot = float(rel @ np.asarray(u, float))
        length = max(first, foot)
        miss2 = float(rel @ rel) - foot * foot
        if reach_mm is not None and reach_mm ** 2 > miss2:
            half = math.sqrt(reach_mm ** 2 - miss2)
            hits = [s for s in (foot - half, foot + half) if s > 0.0]
            if hits:
                length = max(length, min(min(hits) + FAN_OVERRUN_MM, FAN_MAX_MM))
        if miss2 < keep_out_mm ** 2:  # the ray heads into the keep-out disc: stop at its edge
            length = min(length, max(foot - math.sqrt(keep_out_mm ** 2 - miss2), 0.0))
        return length

    return length


# --------------------------------------------------------------------------------------------
# Solids


def _prism(section: CrossSection, z0: float, z1: float) -> Manifold:
    return Manifold.extrude(section, z1 - z0).translate((0.0, 0.0, z0))


def exit_cuts(exits_: list[Exit], bores: list[CrossSection], *, design: Design, z_mm: float, slot_mm: float,
              outline: CrossSection, joints: list):
    """The flexor's empty space in one part (Manifold): the 2D ``bores`` and every exit's band and
    fan, extruded over the slot height about the flexor plane ``z_mm``. ``joints``: per exit the
    (x, y, mandrel radius, reach) of its joint, ``reach`` the distance from the joint of the span's
    other end (the routing point on the neighbouring part); the fan's rays are cut through this
    part's material up to that distance but stop short of the mandrel."""
    fab = design.fabrication
    channel_r = (fab.tendon_diameter_mm + fab.channel_clearance_mm) / 2
    half_d = fab.tendon_diameter_mm / 2
    regions = list(bores) + [exit_region(ex, channel_r=channel_r, clearance_mm=fab.channel_clearance_mm,
                                         ray_length=outline_ray_length(outline, (jx, jy),
                                                                       r - half_d + channel_r + FAN_KEEP_OUT_MM,
                                                                       reach_mm=reach))
                             for ex, (jx, jy, r, reach) in zip(exits_, joints)]
    return _prism(CrossSection.batch_boolean(regions, OpType.Add), z_mm - slot_mm / 2, z_mm + slot_mm / 2)


def post_solids(exits_: list[Exit], *, design: Design, z_mm: float, half_height_mm: float):
    """Every exit's post with its flanges as a z cylinder about the flexor plane, added to the
    part's body (where the point lies beyond the bar it is the boss that carries the exit). The
    exit's cuts (slot height only) leave the post's core of the bend radius and, above and below
    the slot, flanges FLANGE_MM beyond the line that keep it on the post."""

    d = design.fabrication.tendon_diameter_mm
    r = [ex.radius_mm + d / 2 + FLANGE_MM for ex in exits_]
    return Manifold.batch_boolean(
        [Manifold.cylinder(2 * half_height_mm, rr, rr, POST_SEGMENTS)
         .translate((ex.centre[0], ex.centre[1], z_mm - half_height_mm)) for ex, rr in zip(exits_, r)], OpType.Add)


def bore_between(ex_a: Exit, ex_b: Exit, *, design: Design) -> CrossSection:
    """The straight bore from exit a's post to exit b's post (their common tangent), with the
    post-side walls tangent to both posts."""
    fab = design.fabrication
    channel_r = (fab.tendon_diameter_mm + fab.channel_clearance_mm) / 2
    pa, pb = ex_a.channel_point, ex_b.channel_point
    sa = post_shift(ex_a, ex_a.channel_dir, fab.channel_clearance_mm)
    sb = post_shift(ex_b, ex_b.channel_dir, fab.channel_clearance_mm)
    return strip(pa, pb, channel_r, normal_shift=sa, end_shift=sb)


def bore_from(ex: Exit, length_mm: float, *, design: Design, beyond_mm: float = 0.0) -> CrossSection:
    """The straight bore that brings the line to exit ``ex`` along its channel direction, from
    ``length_mm`` back inside the part up to the post (and ``beyond_mm`` past it along g)."""
    fab = design.fabrication
    channel_r = (fab.tendon_diameter_mm + fab.channel_clearance_mm) / 2
    g = ex.channel_dir
    p = ex.channel_point
    shift = post_shift(ex, g, fab.channel_clearance_mm)
    return strip(p - _unit(g) * length_mm, p + _unit(g) * beyond_mm, channel_r, normal_shift=shift)


def line_of(ex: Exit) -> tuple[np.ndarray, np.ndarray]:
    """(contact point, unit direction g) of the line in the exit's straight bore."""
    return ex.channel_point, _unit(ex.channel_dir)
