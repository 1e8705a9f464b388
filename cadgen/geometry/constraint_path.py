"""The passive constraint tendon as routed in the built parts: which joint-angle coupling it holds.

The model (paper Sec. II, MODEL.md) takes the constraint tendon as the one-sided limit
theta1 + theta2 >= 90 deg, which a tendon realises only if it wraps mandrels of equal radius rc at
both joints over the whole range (its length is then c - rc (theta1 + theta2)). The parts route
it in the auxiliary plane from the palm's channel exit, along the proximal link's channel on the
inner side (y = +rc), to the distal link's tie bore. Between those channel ends the line is a
free span past each joint's cam (radius rc on the inner side): it wraps the cam only while the
straight span would pass closer than rc to the joint; otherwise it runs straight at a larger
distance, so its moment arm is not rc and the limit it holds is not theta1 + theta2 = 90 deg.

This module computes, from the channel ends the geometry uses, the line's length L(theta1,
theta2) = span at J1 + span at J2 (the channel runs between them are constant), its arms at
both joints, and the *taut set*: for the line cut taut at the open pose, the theta2 at which it
is taut again for each theta1 of the fingertip range. theta1 + theta2 on that set is the sum the
constraint actually holds (90 deg everywhere for an exact constraint); its difference from 90 deg
is the angle by which the distal link leaves parallel when the constraint carries the fingertip
grasp. Units: mm, rad (degrees in the JSON).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import Design
from ..errors import StageError
from ..kinetics.tendon import string_past_disc
from ..kinetics.travel import open_pose

#: Fingertip theta1 samples per degree of the fingertip range (at least 2 samples).
SAMPLES_PER_DEG = 0.25
#: Bisection steps of the taut set's theta2 within a 1 deg bracket.
BISECT_STEPS = 40
#: theta2 scanned for the taut set (rad): from full hyperextension to well past any closed pose,
#: short of where the distal end swings behind the joint and the span would wrap the other way.
SCAN_THETA2_RAD = np.radians(np.arange(-90.0, 135.0 + 1e-9, 1.0))
#: Angle (rad) by which a wrap arc may overrun its groove's sector and still count as on it.
SECTOR_TOL_RAD = 1e-9
#: Joints, the body on either side of each (the joint's proximal body first).
BODIES = {"J1": ("palm", "proximal link"), "J2": ("proximal link", "distal link")}


@dataclass(frozen=True)
class Groove:
    """Where a joint's constraint cam has its groove: the body carrying it (``"proximal"``: the
    joint's proximal body, the palm at J1 and the proximal link at J2; ``"distal"``: the proximal
    link at J1 and the distal link at J2) and the polar sector of the groove in that body's joint
    frame, counter-clockwise from ``lo_rad`` to ``hi_rad`` (rad). A line wrapped on the cam keeps
    the arm rc only where its contact arc lies on the groove."""

    body: str
    lo_rad: float
    hi_rad: float

    def __post_init__(self) -> None:
        if self.body not in ("proximal", "distal"):
            raise ValueError(f"Groove.body must be 'proximal' or 'distal', not {self.body!r}")

    def covers(self, start_rad: float, arc_rad: float) -> bool:
        """Whether the counter-clockwise arc from ``start_rad`` over ``arc_rad`` lies on the groove."""
        width = (self.hi_rad - self.lo_rad) % (2 * math.pi) or 2 * math.pi
        return (start_rad - self.lo_rad) % (2 * math.pi) <= width - arc_rad + SECTOR_TOL_RAD


def contact_arc(a, b_local, theta: float, r_mm: float) -> tuple[float, float] | None:
    """The arc (start polar angle, angle, rad) the span of :func:`span` touches its cam over, in
    the fixed body's frame (counter-clockwise from the start), or None when it runs straight."""
    c, s = math.cos(theta), math.sin(theta)
    bx, by = b_local[0] * c - b_local[1] * s, b_local[0] * s + b_local[1] * c
    seg = string_past_disc(a[0], a[1], bx, by, 0.0, 0.0, r_mm)
    if not bool(seg.wrapped):
        return None
    d_b = max(math.hypot(bx, by), r_mm * (1.0 + 1e-12))
    phi_b = math.atan2(by, bx) + math.acos(r_mm / d_b)  # where the line leaves the cam towards B
    return phi_b % (2 * math.pi), float(seg.wrap)


def _off_groove(groove: Groove | None, arc, theta: float) -> bool:
    """Whether a span's contact ``arc`` (fixed frame; None: it touches no cam) runs off ``groove``
    (in the frame of the body carrying it, turned by ``theta`` from the fixed one when that is the
    distal body): there the line would ride on whatever the cam has beyond its groove."""
    if arc is None or groove is None:
        return False
    start = arc[0] - (theta if groove.body == "distal" else 0.0)
    return not groove.covers(start, arc[1])


def _lengths(a, b_local, theta, r_mm: float) -> np.ndarray:
    """Lengths (mm) of the free span of :func:`span` at each angle of the array ``theta``."""
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    bx, by = b_local[0] * c - b_local[1] * s, b_local[0] * s + b_local[1] * c
    return string_past_disc(a[0], a[1], bx, by, 0.0, 0.0, r_mm).length


def span(a, b_local, theta: float, r_mm: float):
    """The free span from ``a`` (fixed body, joint at the origin) to ``b_local`` (moving body's
    frame, turned by ``theta``) past the joint's cam of radius ``r_mm`` on the line's right:
    (length mm, arm mm, wrapped)."""
    c, s = math.cos(theta), math.sin(theta)
    bx, by = b_local[0] * c - b_local[1] * s, b_local[0] * s + b_local[1] * c
    seg = string_past_disc(a[0], a[1], bx, by, 0.0, 0.0, r_mm)
    return float(seg.length), float(seg.arm), bool(seg.wrapped)


def taut_set(ends: dict, rc_mm: float, theta1: np.ndarray, open_theta: tuple[float, float],
             grooves: dict | None = None) -> dict:
    """The constraint line's coupling (see the module docstring). ``ends``: the channel ends in
    joint frames, ``palm`` (J1 at the origin, palm frame), ``proximal_j1`` (J1 at the origin,
    proximal frame), ``proximal_j2`` (J2 at the origin, proximal frame), ``distal`` (J2 at the
    origin, distal frame); an end on a cam's rim is a tie on (or a departure from) that cam.
    ``grooves``: the :class:`Groove` of each joint ("J1", "J2") the cams have their groove on (a
    joint left out has a groove all round); a pose counts as wrapped at a joint only where the
    line's contact arc lies on it."""
    grooves = grooves or {}
    j1 = (ends["palm"], ends["proximal_j1"])
    j2 = (ends["proximal_j2"], ends["distal"])
    cut = span(*j1, open_theta[0], rc_mm)[0] + span(*j2, open_theta[1], rc_mm)[0]
    rows = []
    for t1 in theta1:
        l1, arm1, wrap1 = span(*j1, t1, rc_mm)
        # Slack (< 0) or stretched (> 0) against the cut along the theta2 scan; the taut theta2 is
        # the first crossing from stretched to slack, refined by bisection.
        f = l1 + _lengths(*j2, SCAN_THETA2_RAD, rc_mm) - cut
        t2 = None
        k = np.flatnonzero((f[:-1] > 0.0) & (f[1:] <= 0.0))
        if len(k):
            k = int(k[0])
            lo, hi = float(SCAN_THETA2_RAD[k]), float(SCAN_THETA2_RAD[k + 1])
            for _ in range(BISECT_STEPS):
                mid = (lo + hi) / 2
                if l1 + span(*j2, mid, rc_mm)[0] - cut > 0.0:
                    lo = mid
                else:
                    hi = mid
            t2 = (lo + hi) / 2
        t2_model = math.pi / 2 - t1
        _l2, arm2, wrap2 = span(*j2, t2_model, rc_mm)
        off1 = _off_groove(grooves.get("J1"), contact_arc(*j1, t1, rc_mm), t1)
        off2 = _off_groove(grooves.get("J2"), contact_arc(*j2, t2_model, rc_mm), t2_model)
        rows.append({"theta1_deg": round(math.degrees(t1), 6),
                     "taut_theta2_deg": None if t2 is None else round(math.degrees(t2), 6),
                     "sum_deg": None if t2 is None else round(math.degrees(t1 + t2), 6),
                     "arm1_mm": round(arm1, 6), "arm2_mm": round(arm2, 6),
                     "wraps_j1": wrap1 and not off1, "wraps_j2": wrap2 and not off2,
                     "off_groove_j1": off1, "off_groove_j2": off2})
    sums = [r["sum_deg"] for r in rows if r["sum_deg"] is not None]
    arms1 = [r["arm1_mm"] for r in rows]
    arms2 = [r["arm2_mm"] for r in rows]
    worst = max((abs(s - 90.0) for s in sums), default=None)
    return {
        "model": "theta1 + theta2 >= 90 deg (equal mandrels of radius rc wrapped at both joints)",
        "cams": {j: {"body": BODIES[j][0 if g.body == "proximal" else 1],
                     "groove_deg": [round(math.degrees(g.lo_rad), 3), round(math.degrees(g.hi_rad), 3)]}
                 for j, g in sorted(grooves.items())},
        "rc_mm": rc_mm, "cut_length_span_mm": round(cut, 6),
        "poses": rows,
        "held_sum_deg": None if not sums else [round(min(sums), 3), round(max(sums), 3)],
        "max_parallel_error_deg": None if worst is None else round(worst, 3),
        "arm_range_mm": {"J1": [round(min(arms1), 3), round(max(arms1), 3)],
                         "J2": [round(min(arms2), 3), round(max(arms2), 3)]},
        "wraps_everywhere": all(r["wraps_j1"] and r["wraps_j2"] for r in rows),
        "unresolved_poses": sum(1 for r in rows if r["sum_deg"] is None),
    }


def constraint_coupling(design: Design, ends: dict, grooves: dict | None = None) -> dict:
    """:func:`taut_set` over the design's fingertip theta1 range, cut taut at its open pose."""
    a, b = design.model.fingertip_theta1_deg
    n = max(2, int(round((b - a) * SAMPLES_PER_DEG)) + 1)
    theta1 = np.radians(np.linspace(a, b, n))
    return taut_set(ends, design.mandrels.constraint_r_mm, theta1, open_pose(design.model), grooves)


def check_constraint(design: Design, doc: dict) -> None:
    """The gate: the held sum theta1 + theta2 within fabrication.max_constraint_error_deg of 90 deg
    at every pose of the fingertip range (and the line taut again at every one); otherwise one
    line naming the joint where the line leaves its cam (the one whose arm is farther from rc at
    the worst pose), its arm and the sum it holds there."""
    limit = design.fabrication.max_constraint_error_deg
    rc = doc["rc_mm"]
    worst = None
    for row in doc["poses"]:
        err = math.inf if row["sum_deg"] is None else abs(row["sum_deg"] - 90.0)
        bad = err > limit or row["off_groove_j1"] or row["off_groove_j2"]
        if bad and (worst is None or err > worst[0]):
            worst = (err, row)
    if worst is None:
        return
    err, row = worst
    off = {j: (0.0 if row[f"wraps_j{k}"] else math.inf, abs(row[f"arm{k}_mm"] - rc)) for j, k in (("J1", 1), ("J2", 2))}
    joint = max(off, key=lambda j: off[j])
    k = joint[1]
    how = ("runs off its cam's groove" if row[f"off_groove_j{k}"] else "wraps its cam" if row[f"wraps_j{k}"]
           else "does not wrap its cam")
    held = ("is never taut again" if row["sum_deg"] is None
            else f"holds theta1 + theta2 = {row['sum_deg']:.1f} deg (error {err:.1f} deg, limit"
                 f" fabrication.max_constraint_error_deg = {limit:g})")
    raise StageError("build", f"constraint tendon at {joint}: the routed line {how} (arm {row[f'arm{k}_mm']:.2f} mm"
                              f" against rc = {rc:g} mm) at theta1 = {row['theta1_deg']:.1f} deg, so it {held}")
