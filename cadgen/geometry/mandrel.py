"""The joint mandrels as printed parts of their own: a keyed puck in a pocket of the joint's
proximal body, so a maker can swap it for another radius without reprinting a link (mm).

Each joint's proximal body (palm at J1, proximal link at J2) is slotted in both tendon planes out
to the knuckle's cut radius (:func:`cadgen.geometry.parts.geometry`), and below the pin's blind
hole it has a pocket open at its outer face (-z in the body's frame). The mandrel fills it:

* *bottom flange* from the outer face up to the auxiliary plane's slot, with the *key*: a
  round-headed tab (a neck and a head wider than the neck) reaching into the body's bar; the body
  around the neck holds the head, so the puck can neither turn nor leave the pocket sideways;
* *auxiliary groove*: a cam, radius r - d/2 on the outer side (the extensor's line runs at r) and
  constraint_r - d/2 over the inner sector (the constraint tendon's line at constraint_r);
* *middle flange* between the two tendon planes;
* *flexor groove*: a disc r - d/2 (the flexor's line at r); its top face stops against the
  pocket's ceiling, which is the floor of the pin's blind hole and the flexor groove's outer
  flange (the joint's stack has no room for a fourth wall without standing the knuckle prouder).

The flanges are as large as the knuckle (``knuckle_r_mm``): the joint's envelope, where the two
fingers' distal joints meet, is the same as the one-piece body's. The puck slides in along +z
from the outer face with the slip fit (``fabrication.slip_clearance_mm``); once the tendons are
tensioned they hold it axially in their slots. To swap it: slacken the tendons, pull the puck
out along -z (the lines ride over the flanges inside the slots), push the other one in.

The left finger's mandrels are the right finger's turned half a turn about y, like the links:
one print per joint and finger.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import CrossSection, Manifold, OpType

from ..design import Design
from . import features as f
from .fits import POLYGON_FACTOR

#: Flange beyond the outer edge of the line lying in a groove, at least (mm).
MANDREL_LIP_MM = 0.2
#: The key: width of its neck, radius of its head and the body's jaw between the pocket and the
#: head (mm). The head is wider than the neck by 0.3 mm a side: that is what holds the puck.
KEY_NECK_WIDTH_MM = 1.2
KEY_HEAD_R_MM = 0.9
KEY_JAW_MM = 1.2
#: How far the neck reaches into the flange's circle (mm): one body, no sliver.
KEY_OVERLAP_MM = 0.5
#: Allowance for the extensor channel's slope along the proximal link where the J2 key runs (mm).
KEY_SLOPE_MARGIN_MM = 0.05
#: Overlap of the puck's layers (mm), so they fuse into one body.
LAYER_OVERLAP_MM = 0.01
#: Joints: name in the BOM, the body carrying the mandrel, the key's direction in that body's
#: frame (J1: into the palm, inboard and a little down, between the constraint tendon's fan
#: above and its run to the anchor below (cadgen.geometry.constraint_cams); J2: back along the
#: proximal link, between the extensor's channel and the line of the old constraint channel).
JOINTS = {"proximal": ("mandrel_j1", "palm", math.radians(200.0)), "distal": ("mandrel_j2", "proximal_link", math.pi)}


@dataclass(frozen=True)
class MandrelLayout:
    """Where a joint's mandrel and its pocket lie, in the joint frame of its proximal body (the
    joint axis at the origin, x and y as in the body's frame) (mm, rad)."""

    joint: str  # "proximal" (J1) | "distal" (J2)
    z_face: float  # the body's outer face: the puck's bottom
    z_aux_bottom: float  # top of the bottom flange (bottom of the auxiliary slot)
    z_key_top: float  # top of the key (J1: a wall below the auxiliary slot, whose extensor runs above it)
    z_aux_top: float
    z_flexor_bottom: float  # top of the middle flange
    z_ceiling: float  # top of the flexor groove: the pocket's ceiling
    flange_r_mm: float  # vertex radius of the flanges (the knuckle's)
    pocket_r_mm: float  # vertex radius of the pocket (flanges + slip fit)
    key_angle_rad: float  # direction of the key from the axis
    key_offset_mm: float  # the key's sideways offset from that direction
    key_head_u_mm: float  # distance of the key's head centre from the axis, along the key
    slip_mm: float  # the fit's diametral clearance
    tendon_d_mm: float
    constraint_r_mm: float

    @property
    def flange_flat_r_mm(self) -> float:
        return self.flange_r_mm / POLYGON_FACTOR


def mandrel_layout(design: Design, geo, joint: str) -> MandrelLayout:
    """The mandrel layout of ``joint`` for the design's geometry ``geo`` (:class:`parts.Geometry`)."""
    lay, fab = geo.lay, design.fabrication
    s = lay.slot_mm / 2
    face = -geo.palm_half_z if joint == "proximal" else -lay.width_mm / 2
    _, _, angle = JOINTS[joint]
    r_f = lay.knuckle_r_mm
    slip = fab.slip_clearance_mm
    offset = 0.0
    if joint == "distal":
        # Midway between the extensor's line (outer side, y = -r2) and the constraint's (y = rc).
        offset = -(design.mandrels.constraint_r_mm - design.mandrels.r2_mm) / 2  # key frame v = -y at angle pi
    head_u = r_f + slip / 2 + KEY_JAW_MM + KEY_HEAD_R_MM
    key_top = lay.z_aux - s - (fab.min_wall_mm if joint == "proximal" else 0.0)
    return MandrelLayout(
        joint=joint, z_face=face, z_aux_bottom=lay.z_aux - s, z_key_top=key_top, z_aux_top=lay.z_aux + s,
        z_flexor_bottom=lay.z_flexor - s, z_ceiling=lay.z_flexor + s, flange_r_mm=r_f,
        pocket_r_mm=r_f + slip / 2 * POLYGON_FACTOR, key_angle_rad=angle, key_offset_mm=offset,
        key_head_u_mm=head_u, slip_mm=slip, tendon_d_mm=fab.tendon_diameter_mm,
        constraint_r_mm=design.mandrels.constraint_r_mm)


def _key_outline(ml: MandrelLayout, grow_mm: float) -> CrossSection:
    """The key's outline (neck and head) grown by ``grow_mm``, in the joint frame."""
    v0 = ml.key_offset_mm
    w = KEY_NECK_WIDTH_MM / 2 + grow_mm
    u_in = math.sqrt(max(ml.flange_flat_r_mm ** 2 - (abs(v0) + w) ** 2, 0.0)) - KEY_OVERLAP_MM
    neck = f.rect(u_in, ml.key_head_u_mm, v0 - w, v0 + w)
    head = f.circle(ml.key_head_u_mm, v0, KEY_HEAD_R_MM + grow_mm)
    return (neck + head).rotate(math.degrees(ml.key_angle_rad))


def key_extent(ml: MandrelLayout, grow_mm: float = 0.0) -> np.ndarray:
    """Vertices (n, 2) of the key's outline grown by ``grow_mm`` (joint frame): for the wall rules."""
    pts = [np.asarray(p, float) for p in _key_outline(ml, grow_mm).to_polygons()]
    return np.vstack(pts)


def flange_lip_mm(ml: MandrelLayout, r_mm: float) -> float:
    """How far the flanges stand beyond the outer edge of the larger groove's line (mm)."""
    return ml.flange_flat_r_mm - (max(r_mm, ml.constraint_r_mm) + ml.tendon_d_mm / 2)


def radius_limits(design: Design, geo) -> dict[str, tuple[float, float]]:
    """(lowest, highest) groove radius r1 / r2 the mandrels and their bodies can carry (mm):

    * highest: the flanges (the knuckle's size) stand MANDREL_LIP_MM beyond the line;
    * lowest r2: the J2 key, midway between the extensor's channel (y = -r2) and the constraint
      tendon's (y = constraint_r) in the layer below them, keeps a minimum wall to both (measured
      from the channels' round edge; KEY_SLOPE_MARGIN_MM for the extensor's slope along the link);
    * lowest r1: the flexor groove's disc at least a minimum wall across.
    """
    fab = design.fabrication
    ml = mandrel_layout(design, geo, "distal")
    half_d = fab.tendon_diameter_mm / 2
    hi = ml.flange_flat_r_mm - half_d - MANDREL_LIP_MM
    ch, wall = geo.channel_r, fab.min_wall_mm
    gap_y = math.sqrt((ch + wall) ** 2 - ch ** 2)
    key_half = KEY_HEAD_R_MM + ml.slip_mm / 2
    lo_disc = fab.min_wall_mm / 2 + half_d
    lo2 = max(lo_disc, 2 * (key_half + gap_y) - design.mandrels.constraint_r_mm + KEY_SLOPE_MARGIN_MM)
    return {"r1": (lo_disc, hi), "r2": (lo2, hi)}


def _cam(r_mm: float, rc_mm: float, half_d: float, inner_sector) -> CrossSection:
    lo, hi = inner_sector
    return f.polar_profile(0.0, 0.0, lambda a: (rc_mm if lo <= a <= hi else r_mm) - half_d)


def mandrel_solid(ml: MandrelLayout, r_mm: float, inner_sector) -> Manifold:
    """The printed mandrel of groove radius ``r_mm`` in its joint frame (at its seat)."""
    half_d = ml.tendon_d_mm / 2
    e = LAYER_OVERLAP_MM
    flange = f.circle(0.0, 0.0, ml.flange_r_mm)
    layers = [
        f.prism(_key_outline(ml, 0.0), ml.z_face, ml.z_key_top),
        f.prism(flange, ml.z_face, ml.z_aux_bottom),
        f.prism(_cam(r_mm, ml.constraint_r_mm, half_d, inner_sector), ml.z_aux_bottom - e, ml.z_aux_top + e),
        f.prism(flange, ml.z_aux_top, ml.z_flexor_bottom),
        f.prism(f.circle(0.0, 0.0, r_mm - half_d), ml.z_flexor_bottom - e, ml.z_ceiling),
    ]
    return Manifold.batch_boolean(layers, OpType.Add)


def mandrel_sweep(ml: MandrelLayout, r_mm: float, inner_sector, reach_mm: float, inset_mm: float) -> Manifold:
    """The solid the mandrel sweeps going in along +z from ``reach_mm`` below the outer face to
    its seat (each layer's outline from below the face up to where it comes to rest), shrunk by
    ``inset_mm`` so that a part sitting on its fit's flats does not count as blocked."""
    half_d = ml.tendon_d_mm / 2
    z0 = ml.z_face - reach_mm
    flange = f.circle(0.0, 0.0, ml.flange_r_mm - inset_mm)
    parts = [
        f.prism(_key_outline(ml, -inset_mm), z0, ml.z_key_top - inset_mm),
        f.prism(flange, z0, ml.z_aux_bottom - inset_mm),
        f.prism(flange, z0, ml.z_flexor_bottom - inset_mm),
        f.prism(_cam(r_mm, ml.constraint_r_mm, half_d + inset_mm, inner_sector), z0, ml.z_aux_top - inset_mm),
        f.prism(f.circle(0.0, 0.0, r_mm - half_d - inset_mm), z0, ml.z_ceiling - inset_mm),
    ]
    return Manifold.batch_boolean(parts, OpType.Add)


def pocket_cut(ml: MandrelLayout, jx: float, overshoot_mm: float, overlap_mm: float) -> Manifold:
    """The body's pocket for the mandrel at (jx, 0): the flanges' circle plus the slip fit from
    below the outer face up to the ceiling, and the key's outline plus the fit through the bottom
    flange's height."""
    pocket = f.zcyl(0.0, 0.0, ml.pocket_r_mm, ml.z_face - overshoot_mm, ml.z_ceiling)
    key = f.prism(_key_outline(ml, ml.slip_mm / 2), ml.z_face - overshoot_mm, ml.z_key_top + overlap_mm)
    return (pocket + key).translate((jx, 0.0, 0.0))


def place(solid: Manifold, jx: float) -> Manifold:
    """A mandrel solid moved from its joint frame into its body's frame (joint at (jx, 0))."""
    return solid.translate((jx, 0.0, 0.0))
