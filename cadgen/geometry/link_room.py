"""What the part layout asks of the link dimensions, as rules the dimensional search evaluates.

The dims search moves the six bar dimensions (L0, w0, L1, w1, L2, w2) thousands of times; the
printed parts (:mod:`cadgen.geometry.parts`) are far too slow to build per candidate. The rules
here are the layout's own conditions, in closed form and vectorised over dimension rows, for the
places where the layout does not grow with the bars and a dimension alone can break the gate:

* **extensor pocket below a thin palm**: the palm's extensor spring pocket starts a wall below
  the palm bar (:func:`cadgen.geometry.layout.extensor_pocket`) and lies on the extensor's drop,
  EXTENSOR_BEND_INSET_MM + EXTENSOR_BEND_MM inboard of where the extensor leaves the J1 mandrel
  slot (:func:`cadgen.geometry.parts.palm_aux_layout`). The slot is a cylinder of the knuckle's
  cut radius about J1 in each tendon plane; the pocket's wall (the minimum wall all round it)
  must stay out of it, or the gate finds the pocket's wall open ("wall around the extensor spring
  pocket"). A thinner palm lifts the pocket towards J1's axis, a larger mandrel radius r1 moves
  it outboard towards J1: :func:`pocket_clearance_mm` and :func:`max_r1_for_pocket_mm`.
* **proximal link over the palm's base**: where the proximal link is the distal body of J1 (the
  z zone above the running gap) its bar is full down to the joint, and the palm's base below the
  knuckles is cut only to the knuckle's radius plus the sweep gap
  (:attr:`cadgen.geometry.parts.Geometry.base_top`). A proximal link thicker than its knuckle
  swings its outer corner below that at the open stop and cuts into the base ("palm and
  proximal_link: the parts intersect"): :func:`base_clearance_mm`, checked over the joint range
  widened by the sweep margin, as the bar trims are.

All lengths in mm; a clearance < 0 is how far the rule is broken.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import Design
from .joint import JointLayout
from .layout import EXTENSOR_SPRING_MAX_OD_MM, joint_ranges
from .parts import (EXTENSOR_BEND_INSET_MM, EXTENSOR_BEND_MM, MANDREL_SLOT_MARGIN_MM, SWEEP_GAP_MM,
                    SWEEP_MARGIN_DEG)

#: Angles sampled over the widened J1 range by the base rule (as many as the bar trims use).
SWEEP_SAMPLES = 60


@dataclass(frozen=True)
class LinkRoom:
    """The layout's fixed sizes the dimension rules need (mm, rad): they depend on the bearing,
    the fits and the model's pose ranges, not on the six bar dimensions."""

    knuckle_r_mm: float  # radius of every joint knuckle (where the closed fingers meet)
    cut_r_mm: float  # outer radius of the mandrel slots about each joint
    gap_mm: float  # running clearance + sweep gap kept between a bar and a swept neighbour
    min_wall_mm: float
    pocket_wall_r_mm: float  # the extensor pocket's radius plus the minimum wall
    drop_inset_mm: float  # the extensor's drop, inboard of where it leaves the J1 slot
    plane_offsets_mm: tuple[float, ...]  # |z| from the pocket's axis plane to each slotted plane's band
    r1_layout_max_mm: float  # largest r1 whose tendon stays in the slot (routing_bounds)
    theta1_sweep_rad: tuple[float, ...]  # J1 angles the neighbours are swept over


def link_room(design: Design, lay: JointLayout) -> LinkRoom:
    """The room of ``design``'s layout for the joint stack ``lay`` (:func:`joint_layout`)."""
    fab = design.fabrication
    (a1, b1), _ = joint_ranges(design)
    margin = math.radians(SWEEP_MARGIN_DEG)
    pocket_r = (EXTENSOR_SPRING_MAX_OD_MM + fab.running_clearance_mm) / 2
    half_slot = lay.slot_mm / 2
    # The pocket's axis lies in the auxiliary plane; the mandrel slots are cut in the auxiliary
    # and the flexor planes, each a slot wide.
    offsets = tuple(max(abs(z - lay.z_aux) - half_slot, 0.0) for z in (lay.z_aux, lay.z_flexor))
    cut_r = lay.knuckle_r_mm + MANDREL_SLOT_MARGIN_MM
    return LinkRoom(
        knuckle_r_mm=lay.knuckle_r_mm, cut_r_mm=cut_r, gap_mm=fab.running_clearance_mm + SWEEP_GAP_MM,
        min_wall_mm=fab.min_wall_mm, pocket_wall_r_mm=pocket_r + fab.min_wall_mm,
        drop_inset_mm=EXTENSOR_BEND_INSET_MM + EXTENSOR_BEND_MM, plane_offsets_mm=offsets,
        r1_layout_max_mm=cut_r - fab.tendon_diameter_mm,
        theta1_sweep_rad=tuple(np.linspace(a1 - margin, b1 + margin, SWEEP_SAMPLES).tolist()))


def _pocket_reach(room: LinkRoom, offset: float) -> float:
    """How far the pocket's walled zone reaches along x (from its axis) within a slotted plane's
    band ``offset`` away from its axis plane (-inf: it does not reach the band)."""
    r = room.pocket_wall_r_mm
    return math.sqrt(r * r - offset * offset) if offset < r else -math.inf


def pocket_clearance_mm(room: LinkRoom, palm_thickness_mm, r1_mm) -> np.ndarray:
    """(N,) distance (mm) from the extensor pocket's walled zone (its radius plus the minimum
    wall, from its top down) to the J1 mandrel slot in the nearer slotted plane: >= 0 when the
    wall stays solid. The pocket's top lies a wall below the palm bar's underside
    (y = -w0/2 - wall); its axis lies sqrt(cut_r^2 - r1^2) + drop_inset inboard of J1. The gate
    samples the same wall on rings from 0.1 mm below the top, so it can pass a design this
    refuses by less than that."""
    h0 = np.asarray(palm_thickness_mm, dtype=float) / 2
    r1 = np.broadcast_to(np.asarray(r1_mm, dtype=float), h0.shape)
    depth = h0 + room.min_wall_mm  # the pocket's top below J1's axis
    axis = np.sqrt(np.maximum(room.cut_r_mm ** 2 - r1 ** 2, 0.0)) + room.drop_inset_mm
    worst = np.full(h0.shape, np.inf)
    for offset in room.plane_offsets_mm:
        gap_x = np.maximum(axis - _pocket_reach(room, offset), 0.0)  # x from J1 to the walled zone
        worst = np.minimum(worst, np.hypot(gap_x, depth) - room.cut_r_mm)
    return worst


def max_r1_for_pocket_mm(room: LinkRoom, palm_thickness_mm: float) -> float:
    """The largest mandrel radius r1 for which :func:`pocket_clearance_mm` holds with this palm
    (mm; negative when none does, not even r1 = 0)."""
    depth = palm_thickness_mm / 2 + room.min_wall_mm
    if depth >= room.cut_r_mm:
        return room.cut_r_mm
    need_x = math.sqrt(room.cut_r_mm ** 2 - depth ** 2)
    reach = max(_pocket_reach(room, o) for o in room.plane_offsets_mm)
    # sqrt(cut_r^2 - r1^2) + drop_inset - reach >= need_x
    q = need_x - room.drop_inset_mm + reach
    if q <= 0:
        return room.cut_r_mm
    if q > room.cut_r_mm:
        return -1.0
    return math.sqrt(room.cut_r_mm ** 2 - q * q)


def base_clearance_mm(room: LinkRoom, palm_thickness_mm, proximal_thickness_mm, proximal_length_mm) -> np.ndarray:
    """(N,) smallest height of the proximal link's full bar (the J1 knuckle's z zone) above the
    palm's base top, less the sweep gap, over the widened J1 range: >= 0 when the link clears
    the base at every angle. Only the part of the bar over the base counts (palm x <= J1 + the
    knuckle radius; beyond it the base ends)."""
    h0 = np.asarray(palm_thickness_mm, dtype=float)[:, None] / 2
    h1 = np.asarray(proximal_thickness_mm, dtype=float)[:, None] / 2
    L1 = np.asarray(proximal_length_mm, dtype=float)[:, None]
    k = room.knuckle_r_mm
    th = np.asarray(room.theta1_sweep_rad)[None, :]
    c, s = np.cos(th), np.sin(th)
    # The bar is [0, L1] x [-h1, h1] turned by theta about J1; x_rel, y are from J1 (palm frame).
    # Lowest point with x_rel <= k: on the end face (x = -t s, y = t c) when the link points up
    # (s > 0), else on the outer face from its corner (0, -h1) until x_rel = k or the bar ends.
    s_safe = np.where(s > 1e-9, s, 1.0)
    t_end = np.where(c >= 0, -np.minimum(h1, k / s_safe), h1)
    y_up = t_end * c
    c_safe = np.where(np.abs(c) > 1e-9, c, 1.0)
    run = np.clip((k - h1 * s) / c_safe, 0.0, L1)
    y_down = -h1 * c + run * s
    y_low = np.where(s > 1e-9, y_up, np.minimum(-h1 * c, y_down))
    base_top = -np.maximum(h0, k + room.gap_mm)
    return np.min(y_low - base_top, axis=1) - room.gap_mm


def dimension_room_violation(room: LinkRoom, X, *, r1_mm: float) -> np.ndarray:
    """(N,) mm by which dimension rows X (DIMENSION_PARAMS order) break the layout's rules, for
    the mandrel radius ``r1_mm`` the kinetic search starts from (0 = buildable)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    v = np.maximum(-pocket_clearance_mm(room, X[:, 1], r1_mm), 0.0)
    return v + np.maximum(-base_clearance_mm(room, X[:, 1], X[:, 3], X[:, 2]), 0.0)
