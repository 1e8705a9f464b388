"""The passive constraint tendon's cams and run (mm, rad): a line that wraps equal cams at both joints.

The model's constraint theta1 + theta2 >= 90 deg holds only for a line whose length is
c - rc (theta1 + theta2): it must wrap a cam of radius rc fixed to the PALM at J1 and one fixed to
the DISTAL link at J2, both on the inner side, with the free span between them tangent to both
(equal radii, same side: parallel to the proximal link at y = +rc in its frame, whatever the
joint angles). The lap joint gives neither in the auxiliary plane (J2's mandrel puck sits in the
proximal link; at J1 the extensor's run leaves the palm's cam right across where the constraint
would have to go on), so the constraint has planes of its own on the joints' outer (-z) side,
below the bars (right finger; the left finger is the right one turned half a turn about y):

* **J1, palm-fixed cam**: a groove of radius rc in the J1 mandrel puck's bottom flange (the palm
  is wider than the links along z, so the flange reaches below the bars), plane ``z_j1``. Traced
  from J2, the line arrives at the tangent point at polar angle 90 deg + theta1 (palm frame, J1
  at the origin), wraps counter-clockwise to ``depart_rad`` (beyond every tangent point of the J1
  range) and leaves along the tangent there into a straight channel down through the palm, across
  which an M3 anchor screw is driven in from the palm's -z face: the line winds on the screw, which
  sets its length (the tension).
* **free span** along the proximal link, below its -z face: no channel, no wall.
* **J2, distal-fixed cam**: a *cam plate* (a printed part of its own) below the proximal link's
  -z face (a running gap away), screwed to the distal bar's -z face beyond its trim with two M2
  screws, whose edge around J2 carries a groove of radius rc in plane ``z_j2``. (One piece with
  the distal link it could not be assembled: the distal link goes onto the proximal one along
  -z, and the plate lies on the far side of it.) The line arrives at polar 90 deg - theta2
  (distal frame), wraps clockwise to ``tie_rad`` (beyond every tangent point of the J2 range)
  and goes on along the tangent into a short tie bore through the plate that opens at its
  flange's edge, where the knot bears.

The planes: z_j1 keeps a minimum wall below the groove to the puck's (palm's) outer face; z_j2
keeps a minimum wall above the groove to the running gap under the proximal link. The line's
planes differ by a fraction of a millimetre over the proximal link's length (a slope of well
under a degree); only its projection onto the joint plane sets the arms.

Everything the line sweeps over the joint ranges (plus SWEEP_MARGIN_DEG) is cut from the parts in
the constraint planes: a fan at each joint (the span leaving the tangent point at every angle),
the wrapped arc and the run to the anchor or the tie. The cams themselves are discs of radius
rc - d/2 left standing in those cuts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import CrossSection, Manifold, OpType

from ..design import Design
from . import features as f
from .constraint_path import Groove
from .layout import joint_ranges

#: Angle the fans, grooves and wraps extend past each end of the joint range (deg).
SWEEP_MARGIN_DEG = 5.0
#: Arc the line stays wrapped beyond the last tangent point, before it leaves the cam (deg).
WRAP_BEYOND_DEG = 10.0
#: Angular step of the fans (deg): consecutive strips are hulled, so the fan is continuous.
FAN_STEP_DEG = 2.0
#: Length of each fan strip from its tangent point (mm): past any part near the joint.
FAN_LENGTH_MM = 45.0
#: Segments of the cams' discs.
CAM_SEGMENTS = 192
#: The anchor screw: M3 tap bore radius (mm, as parts.M3_TAP_MM / 2), the wall kept to the puck's
#: pocket, and how far the channel runs past the screw's axis (mm).
ANCHOR_TAP_R_MM = 1.25
ANCHOR_MARGIN_MM = 0.3
CHANNEL_PAST_ANCHOR_MM = 2.0


@dataclass(frozen=True)
class ConstraintLayout:
    """Where the constraint tendon's cams, planes and run lie (mm, rad; joint frames: J1 at the
    origin of the palm frame, J2 at the origin of the distal frame)."""

    rc_mm: float
    half_d_mm: float  # half the line's diameter
    channel_r_mm: float
    slot_mm: float
    z_j1: float  # the J1 groove's plane (palm, in the J1 puck's bottom flange)
    z_j2: float  # the J2 groove's plane (the cam plate under the distal link)
    j1_range: tuple[float, float]  # theta1 range the fans cover (joint range + margin)
    j2_range: tuple[float, float]
    depart_rad: float  # J1: where the line leaves the palm's cam towards the anchor (palm frame)
    tie_rad: float  # J2: where the line leaves the distal cam into its tie bore (distal frame)
    anchor_s_mm: float  # the anchor screw's axis: along the run from the departure point
    plate_z: tuple[float, float]  # the J2 cam plate's bottom and top faces
    plate_r_mm: float  # the J2 cam plate's flange radius about J2: the knuckle's, so the fingers meet as before

    def rim(self, angle_rad: float) -> tuple[float, float]:
        """A point of the line lying on a cam (joint frame)."""
        return self.rc_mm * math.cos(angle_rad), self.rc_mm * math.sin(angle_rad)

    @property
    def depart_dir(self) -> np.ndarray:
        """Direction of the run from the J1 departure point to the anchor (palm frame)."""
        return np.array([-math.sin(self.depart_rad), math.cos(self.depart_rad)])

    @property
    def tie_dir(self) -> np.ndarray:
        """Direction of the tie bore from the J2 cam (distal frame): the clockwise tangent."""
        return np.array([math.sin(self.tie_rad), -math.cos(self.tie_rad)])

    @property
    def anchor_xy(self) -> np.ndarray:
        """The anchor screw's axis (palm frame relative to J1)."""
        return np.array(self.rim(self.depart_rad)) + self.depart_dir * self.anchor_s_mm

    def grooves(self) -> dict[str, Groove]:
        """The cams' grooves for :mod:`cadgen.geometry.constraint_path` (contact arcs over the ranges)."""
        (a1, _b1), (a2, _b2) = self.j1_range, self.j2_range
        return {"J1": Groove("proximal", math.pi / 2 + a1, self.depart_rad),
                "J2": Groove("distal", self.tie_rad, math.pi / 2 - a2)}

    def line_ends(self, proximal_length_mm: float) -> dict[str, tuple[float, float]]:
        """The line's ends past each joint in joint frames (:func:`constraint_path.taut_set`): the
        departure towards the anchor and the tie on the cams' rims (the run beyond each is fixed
        to the cam's body), and the middle of the free span on the proximal link (y = rc)."""
        half = proximal_length_mm / 2
        return {"palm": self.rim(self.depart_rad), "proximal_j1": (half, self.rc_mm),
                "proximal_j2": (-half, self.rc_mm), "distal": self.rim(self.tie_rad)}


def constraint_layout(design: Design, geo) -> ConstraintLayout:
    """The constraint's layout for the design's geometry ``geo`` (:class:`parts.Geometry`)."""
    fab, lay = design.fabrication, geo.lay
    rc, half_d = design.mandrels.constraint_r_mm, fab.tendon_diameter_mm / 2
    s, wall, gap = lay.slot_mm / 2, fab.min_wall_mm, fab.running_clearance_mm
    m = math.radians(SWEEP_MARGIN_DEG)
    (a1, b1), (a2, b2) = joint_ranges(design)
    beyond = math.radians(WRAP_BEYOND_DEG)
    depart = math.pi / 2 + b1 + m + beyond
    tie = math.pi / 2 - b2 - m - beyond
    z_j1 = -geo.palm_half_z + wall + s
    z_j2 = -lay.width_mm / 2 - gap - wall - s
    # The screw's hole runs up past the tendon planes, whose mandrel slots reach out to cut_r.
    reach = max(lay.knuckle_r_mm + fab.slip_clearance_mm / 2, geo.cut_r) + wall + ANCHOR_TAP_R_MM + ANCHOR_MARGIN_MM
    # Along the run from the departure point (at rc, leaving tangentially): |rim + s u| = reach.
    anchor_s = math.sqrt(max(reach ** 2 - rc ** 2, 0.0))
    return ConstraintLayout(
        rc_mm=rc, half_d_mm=half_d, channel_r_mm=geo.channel_r, slot_mm=lay.slot_mm, z_j1=z_j1, z_j2=z_j2,
        j1_range=(a1 - m, b1 + m), j2_range=(a2 - m, b2 + m), depart_rad=depart, tie_rad=tie,
        anchor_s_mm=anchor_s, plate_z=(z_j2 - s - wall, -lay.width_mm / 2 - gap),
        plate_r_mm=lay.knuckle_r_mm)


# --------------------------------------------------------------------------------------------
# Outlines in the constraint planes (2D, joint frames)


def _strip(p, u, length_mm: float, half_w: float) -> CrossSection:
    """A rectangle from ``p`` along the unit ``u`` over ``length_mm``, ``half_w`` either side."""
    n = np.array([-u[1], u[0]]) * half_w
    q = np.asarray(p, float) + np.asarray(u, float) * length_mm
    p = np.asarray(p, float)
    return CrossSection([[tuple(p - n), tuple(q - n), tuple(q + n), tuple(p + n)]])


def _fan(cl: ConstraintLayout, angles, tangent, direction) -> CrossSection:
    """The union of the free span's strips over ``angles`` (tangent point and direction of the
    span at each), consecutive strips hulled so the fan has no gaps."""
    strips = [_strip(tangent(a), direction(a), FAN_LENGTH_MM, cl.channel_r_mm) for a in angles]
    hulls = [CrossSection.batch_hull([p, q]) for p, q in zip(strips[:-1], strips[1:])]
    return CrossSection.batch_boolean(hulls or strips, OpType.Add)


def _pie(r_mm: float, lo: float, hi: float, n: int = 96) -> CrossSection:
    """The sector of the disc of radius ``r_mm`` counter-clockwise from ``lo`` to ``hi`` (rad)."""
    a = np.linspace(lo, hi, n)
    pts = [(0.0, 0.0)] + [(r_mm * math.cos(t), r_mm * math.sin(t)) for t in a]
    return CrossSection([pts])


def _angles(lo: float, hi: float) -> np.ndarray:
    n = max(2, int(math.ceil(math.degrees(hi - lo) / FAN_STEP_DEG)) + 1)
    return np.linspace(lo, hi, n)


def j1_cut(cl: ConstraintLayout) -> CrossSection:
    """J1 (palm frame, J1 at the origin): the fan of the span over the J1 range, the wrapped arc
    up to the departure and the run to past the anchor screw, as wide as a channel."""
    lo, hi = cl.j1_range
    rc, ch = cl.rc_mm, cl.channel_r_mm
    fan = _fan(cl, _angles(lo, hi), lambda t: np.array(cl.rim(math.pi / 2 + t)),
               lambda t: np.array([math.cos(t), math.sin(t)]))
    arc = _pie(rc + ch, math.pi / 2 + lo, cl.depart_rad + 0.05)
    run = _strip(cl.rim(cl.depart_rad), cl.depart_dir, cl.anchor_s_mm + CHANNEL_PAST_ANCHOR_MM, ch)
    return fan + arc + run


def j2_cut(cl: ConstraintLayout) -> CrossSection:
    """J2 (distal frame, J2 at the origin): the fan of the span arriving from the proximal link
    over the J2 range, the wrapped arc down to the tie and the tie bore out past the plate."""
    lo, hi = cl.j2_range
    rc, ch = cl.rc_mm, cl.channel_r_mm
    # In the distal frame the span lies along direction -theta2 through the tangent point at
    # polar 90 deg - theta2; it comes from the proximal link, i.e. from the -(direction) side.
    fan = _fan(cl, _angles(lo, hi), lambda t: np.array(cl.rim(math.pi / 2 - t)),
               lambda t: -np.array([math.cos(-t), math.sin(-t)]))
    arc = _pie(rc + ch, cl.tie_rad - 0.05, math.pi / 2 - lo)
    tie = _strip(cl.rim(cl.tie_rad), cl.tie_dir, FAN_LENGTH_MM, ch)
    return fan + arc + tie


def cam(cl: ConstraintLayout) -> CrossSection:
    """A cam's disc: the line's centre runs at rc on it."""
    return CrossSection.circle(cl.rc_mm - cl.half_d_mm, CAM_SEGMENTS)


# --------------------------------------------------------------------------------------------
# Solids


def _layer(cl: ConstraintLayout, section: CrossSection, z: float) -> Manifold:
    s = cl.slot_mm / 2
    return f.prism(section, z - s, z + s)


def palm_cut(cl: ConstraintLayout, j1_x: float) -> Manifold:
    """What the palm loses for the right finger's constraint (palm frame): the J1 cut in the J1
    plane (the cam itself is on the puck)."""
    return _layer(cl, j1_cut(cl), cl.z_j1).translate((j1_x, 0.0, 0.0))


def anchor_hole(cl: ConstraintLayout, j1_x: float, face_z: float, depth_mm: float) -> Manifold:
    """The anchor screw's tapped hole (palm frame): along +z from the palm's -z face at ``face_z``
    over ``depth_mm``, across the run's channel."""
    x, y = cl.anchor_xy
    return f.zcyl(j1_x + x, y, ANCHOR_TAP_R_MM, face_z - 0.1, face_z + depth_mm)


def puck_layer_cut(cl: ConstraintLayout) -> Manifold:
    """What the J1 puck loses (its joint frame): the J1 cut less the cam, in the J1 plane."""
    return _layer(cl, j1_cut(cl) - cam(cl), cl.z_j1)


#: The cam plate's screws (M2): clearance bore radius (ISO 273 fine) and tap bore radius (mm),
#: where along the distal bar beyond its trim the two sit (mm), the plate's tab under the
#: distal link's foot (mm) and how far the tapped holes reach up from the foot's bottom (mm).
PLATE_CLEAR_R_MM = 1.1
PLATE_TAP_R_MM = 0.8
PLATE_SCREW_X_MM = (2.6, 5.6)
PLATE_END_MM = 2.2
PLATE_TAB_MM = 1.5
PLATE_TAP_DEPTH_MM = 3.1
#: The foot starts this far beyond the distal bar's trim; the plate stops this short of it (mm).
FOOT_INSET_MM = 0.3
FOOT_GAP_MM = 0.1


@dataclass(frozen=True)
class CamPlate:
    """The J2 cam plate and the distal link's foot it is screwed to (distal frame, mm)."""

    x_foot: float  # the foot's front face (beyond the distal bar's trim)
    x_end: float  # the plate's tab's far end
    tip_x: float  # centre of the fingertip's round: the foot runs out to the tip like the bar
    half_width: float  # the distal bar's half-thickness: foot and plate are as wide as the bar
    screws: tuple[tuple[float, float], ...]  # (x, y) of the two screws
    z_lap: float  # the tab's top = the foot's bottom face
    face_z: float  # the distal bar's -z face: the foot's top


def cam_plate_layout(design: Design, geo, e_dist: float) -> CamPlate:
    """Where the J2 cam plate is screwed on: two M2 screws along +z through its tab into the
    distal link's foot, the distal bar continued below its -z face beyond the trim out to the
    fingertip (no tendon plane there; it goes down past the proximal link with the distal link;
    and its bottom is the link's flat face on the print bed)."""
    cl = constraint_layout(design, geo)
    h2 = design.dimensions.distal_thickness_mm / 2
    xs = tuple((e_dist + dx, 0.0) for dx in PLATE_SCREW_X_MM)
    return CamPlate(x_foot=e_dist + FOOT_INSET_MM, x_end=xs[-1][0] + PLATE_END_MM, half_width=h2, screws=xs,
                    tip_x=design.dimensions.distal_length_mm - h2,
                    z_lap=cl.plate_z[0] + PLATE_TAB_MM, face_z=-geo.lay.width_mm / 2)


def foot(cp: CamPlate) -> Manifold:
    """The distal link's foot (distal frame), to be added to the link: the bar's outline from the
    foot's front face to the rounded fingertip; its tapped holes are cut by :func:`plate_screw_holes`."""
    h = cp.half_width
    outline = f.rect(cp.x_foot, cp.tip_x, -h, h) + (f.circle(cp.tip_x, 0.0, h) - f.rect(cp.tip_x - h - 1.0, cp.x_foot, -h - 1.0, h + 1.0))
    return f.prism(outline, cp.z_lap, cp.face_z + 0.01)


def cam_plate(cl: ConstraintLayout, cp: CamPlate) -> Manifold:
    """The J2 cam plate in the distal frame: a plate from its bottom to its top face (plate_z) over
    the flange disc about J2 and the bar's outline up to the foot, a tab under the foot out to
    its end with the two screws' clearance bores, minus the J2 cut; the cam stands in it.
    Screwed on from below once the joint is assembled (the distal link goes onto the proximal
    one along -z, and the plate lies beyond it: one piece, it could not be assembled)."""
    z0, z1 = cl.plate_z
    h = cp.half_width
    outline = f.circle(0.0, 0.0, cl.plate_r_mm) + f.rect(0.0, cp.x_foot - FOOT_GAP_MM, -h, h)
    body = f.prism(outline, z0, z1) + f.prism(f.rect(cp.x_foot - FOOT_GAP_MM - 0.5, cp.x_end, -h, h), z0, cp.z_lap)
    holes = [f.zcyl(x, y, PLATE_CLEAR_R_MM, z0 - 0.1, cp.z_lap + 0.1) for x, y in cp.screws]
    groove = _layer(cl, j2_cut(cl) - cam(cl), cl.z_j2)
    return body - Manifold.batch_boolean([groove, *holes], OpType.Add)


def plate_screw_holes(cp: CamPlate) -> Manifold:
    """The foot's tapped holes for the plate's screws, up from its bottom face (distal frame)."""
    return Manifold.batch_boolean([f.zcyl(x, y, PLATE_TAP_R_MM, cp.z_lap - 0.1, cp.z_lap + PLATE_TAP_DEPTH_MM)
                                   for x, y in cp.screws], OpType.Add)
