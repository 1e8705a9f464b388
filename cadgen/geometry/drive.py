"""The drive under the palm: where the motor, its spool and the flexors' run-out sit in the palm
frame, and the palm side of the printed bracket.

Palm frame (y towards the fingers, z along the joint axes). The motor's output axis is vertical
(palm +y), its horn facing the palm's bottom face; the spool on the horn lies between the motor
plate and the palm. The actuator's body frame (:mod:`cadgen.catalog.actuators`) maps onto the
palm frame by palm (x, y, z) = (body y, body z + case face height, body x + axis z): the case's
length runs along the palm's z, so both palm mounting screws (x = +-(palm end - inset), z = 0)
stand outside the case's width and are driven from below past it.

* **Stack** (from the palm's bottom face down): the bracket's top plate (:data:`TOP_PLATE_MM`,
  the plate the palm's existing M3 mounting screws pass), :data:`TIE_ROOM_MM` of free room for the
  tie-off above the spool's post, the spool, the horn and the case face with the motor plate.
* **Axis** at x = 0 and z = -(far enough that each flexor's bend and its lug stay clear of the
  spool's hub): the spool stands beside the palm's flexor exits, in open air, reachable for the
  tie-off and for the horn screws from above.
* **Flexor run-out**: each flexor leaves the palm's bottom face where the palm's channel ends,
  travelling along -``model.flexor_entry``, through a bore in the top plate; it runs on straight
  down to an **idler** (:mod:`cadgen.geometry.idler`: two flanged ball bearings on a pin in a
  clevis hanging from the top plate), wraps it at the idler's line radius (outer ring + half the
  line, at least ``fabrication.min_bend_radius_mm``) into the horizontal plane of its drum's
  middle, and runs straight to its tangent point on the drum. The line leaves the bore tangent to
  the idler and the idler tangent to the drum. Both lines have the drum on the same side (left of
  the line's travel, seen from +y), so one sense of rotation winds both. The flexor whose foot
  lies farther from the spool's axis winds on the lower drum: its horizontal run then passes
  under the nearer line's idler instead of through it. Each clevis's bar rises on the side its
  line comes down, away from where the line leaves, so no line's run crosses another's bar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold, OpType

from ..catalog import load
from ..catalog.idler import idler_line_radius_mm
from ..design import Design
from ..errors import StageError
from ..kinetics.actuator import runout_loss
from . import features as f
from .fasteners import head_diameter_mm
from .idler import IdlerLayout, clevis, clevis_reach_mm, clevis_sizes, idler_layout
from .layout import PALM_BASE_DEPTH_MM
from .parts import MOUNT_HOLE_INSET_MM, M3_CLEAR_MM, Geometry, palm_flexor_foot
from .spool import POST_H_MM, SpoolLayout

#: Bracket plate under the palm that the palm's M3 mounting screws pass (mm).
TOP_PLATE_MM = 4.0
#: Free height above the spool's post for tying off (mm).
TIE_ROOM_MM = 8.0
#: Least straight run from the idler to the drum's tangent point (mm).
LUG_RUN_MM = 1.5
#: Clearance kept in the horizontal plane between an idler's clevis and the spool's largest radius (mm).
LUG_SPOOL_GAP_MM = 1.0
#: Arc segments of a bend's bore.
BEND_SEGMENTS = 16


@dataclass(frozen=True)
class FlexorRunout:
    """One flexor from the palm's bottom face to its drum (palm frame, mm)."""

    finger: str
    drum: str
    foot: tuple[float, float, float]
    bend_start: tuple[float, float, float]
    bend_end: tuple[float, float, float]
    bend_centre: tuple[float, float, float]
    bend_radius_mm: float
    bend_angle_deg: float
    tangent: tuple[float, float, float]
    direction_in: tuple[float, float, float]
    direction_out: tuple[float, float, float]

    def guided_points(self) -> list[np.ndarray]:
        """Points along the line's centre from the foot down to the idler and round it."""
        p0, b0, c = (np.array(v) for v in (self.foot, self.bend_start, self.bend_centre))
        u, w = np.array(self.direction_in), _unit(c - b0)
        th = math.radians(self.bend_angle_deg)
        arc = [b0 + self.bend_radius_mm * (math.sin(a) * u + (1 - math.cos(a)) * w)
               for a in np.linspace(0.0, th, BEND_SEGMENTS + 1)]
        return [p0, *arc] if np.linalg.norm(b0 - p0) > 1e-6 else arc

    def path_points(self) -> list[np.ndarray]:
        """The line's centre from the foot to the tangent point on the drum."""
        return [*self.guided_points(), np.array(self.tangent)]

    def arc_points(self) -> list[np.ndarray]:
        """The points of the line's wrap round the idler (bend start to bend end)."""
        pts = self.guided_points()
        return pts[1:] if np.linalg.norm(np.array(self.bend_start) - np.array(self.foot)) > 1e-6 else pts

    @property
    def towards(self) -> np.ndarray:
        """Unit vector from the incoming line to the bend's centre (in the bend plane)."""
        return _unit(np.array(self.bend_centre) - np.array(self.bend_start))

    def length_mm(self) -> float:
        pts = self.path_points()
        return float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:])))

    def to_json(self) -> dict:
        return {"finger": self.finger, "drum": self.drum, "foot_mm": _r3(self.foot),
                "tangent_mm": _r3(self.tangent), "bend_radius_mm": self.bend_radius_mm,
                "bend_angle_deg": round(self.bend_angle_deg, 3), "length_mm": round(self.length_mm(), 3)}


@dataclass(frozen=True)
class DriveLayout:
    """Where the drive sits under the palm (palm frame, mm)."""

    palm_bottom_y: float
    case_face_y: float
    horn_face_y: float
    axis_z: float
    pillar_x: float
    pillar_half_mm: float
    top_plate_half_z: float
    channel_r_mm: float
    runouts: tuple[FlexorRunout, FlexorRunout]
    idlers: tuple[IdlerLayout, IdlerLayout]

    def body_to_palm(self) -> list[list[float]]:
        """3x4 affine map from the actuator's body frame to the palm frame."""
        return [[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, self.case_face_y], [1.0, 0.0, 0.0, self.axis_z]]

    def spool_to_palm(self) -> list[list[float]]:
        """3x4 affine map from the spool's frame (z = 0 on the horn face) to the palm frame."""
        return [[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, self.horn_face_y], [1.0, 0.0, 0.0, self.axis_z]]

    def to_json(self) -> dict:
        return {"palm_bottom_y_mm": round(self.palm_bottom_y, 3), "case_face_y_mm": round(self.case_face_y, 3),
                "horn_face_y_mm": round(self.horn_face_y, 3), "axis_xz_mm": [0.0, round(self.axis_z, 3)],
                "flexors": [r.to_json() for r in self.runouts], "idlers": [i.to_json() for i in self.idlers]}


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _r3(p) -> list[float]:
    return [round(float(x), 3) for x in p]


def _cross2(a, b) -> float:
    """z-x plane cross product seen from +y: a_z b_x - a_x b_z (positive: b left of a)."""
    return float(a[2] * b[0] - a[0] * b[2])


def runout(*, finger: str, drum: str, foot, down, axis_xz, line_radius_mm: float, drum_y: float,
           bend_radius_mm: float) -> FlexorRunout:
    """The flexor's path from ``foot`` travelling along ``down`` to a horizontal tangent on the
    drum (axis vertical through ``axis_xz``, line radius ``line_radius_mm``, at height ``drum_y``),
    with the drum on the line's left (module). StageError when no such path exists."""
    p, u = np.asarray(foot, float), _unit(down)
    c = np.array([axis_xz[0], 0.0, axis_xz[1]])
    if u[1] > -1e-6:
        raise StageError("build", f"{finger} flexor run-out: the line leaves the palm along {u.round(3).tolist()},"
                                  " not downwards (model.flexor_entry)")

    def state(phi: float):
        h = np.array([math.cos(phi), 0.0, math.sin(phi)])
        cos_t = float(np.clip(u @ h, -1.0, 1.0))
        th = math.acos(cos_t)
        w = _unit(h - cos_t * u) if th > 1e-9 else np.zeros(3)
        a = bend_radius_mm * (math.sin(th) * u + (1 - cos_t) * w)
        s = (drum_y - p[1] - a[1]) / u[1]
        b0 = p + s * u
        b1 = b0 + a
        d = c - b1
        return h, th, w, s, b0, b1, _cross2(h, d) - line_radius_mm, float(d[0] * h[0] + d[2] * h[2])

    grid = np.linspace(-math.pi, math.pi, 721)
    vals = [state(g) for g in grid]
    best = None
    for k in range(len(grid) - 1):
        fa, fb = vals[k][6], vals[k + 1][6]
        if fa == 0 or fa * fb < 0:
            lo, hi = grid[k], grid[k + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if state(lo)[6] * state(mid)[6] <= 0:
                    hi = mid
                else:
                    lo = mid
            st = state(0.5 * (lo + hi))
            if st[3] >= 0 and st[7] > LUG_RUN_MM:
                if best is None or st[7] < best[7]:
                    best = st
    if best is None:
        raise StageError("build", f"{finger} flexor run-out: no straight run and {bend_radius_mm:g} mm bend from the"
                                  f" palm's exit at {_r3(p)} reaches the drum at y = {drum_y:.2f} mm tangentially")
    h, th, w, s, b0, b1, _, along = best
    tangent = b1 + along * h
    return FlexorRunout(finger=finger, drum=drum, foot=tuple(p), bend_start=tuple(b0), bend_end=tuple(b1),
                        bend_centre=tuple(b0 + bend_radius_mm * w), bend_radius_mm=bend_radius_mm,
                        bend_angle_deg=math.degrees(th), tangent=tuple(float(x) for x in tangent),
                        direction_in=tuple(float(x) for x in u), direction_out=tuple(float(x) for x in h))


def drive_layout(design: Design, geo: Geometry, spool: SpoolLayout, *, horn_protrusion_mm: float) -> DriveLayout:
    """Place the motor, spool, both flexor run-outs and their idlers under the palm (module)."""
    d, fab = design.dimensions, design.fabrication
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    horn_y = bottom - TOP_PLATE_MM - TIE_ROOM_MM - POST_H_MM - spool.height_mm
    # the idler's bearing is the one the actuator requirement's run-out loss was computed for
    bearing = load.bearing(runout_loss(design)["bearing"])
    bend_r = idler_line_radius_mm(bearing, fab.tendon_diameter_mm)
    right = np.array(palm_flexor_foot(design, geo))
    left = np.array([-right[0], right[1], -right[2]])  # the left finger: 180 deg about y
    spool_r = max(spool.hub_radius_mm, spool.flange_radius_mm) + fab.running_clearance_mm

    def idler_at(finger: str, run: FlexorRunout) -> IdlerLayout:
        return idler_layout(finger=finger, bearing=bearing, centre=run.bend_centre, incoming=run.direction_in,
                            towards=run.towards, line_radius_mm=bend_r, top_y_mm=bottom - TOP_PLATE_MM,
                            running_clearance_mm=fab.running_clearance_mm,
                            press_clearance_mm=fab.press_clearance_mm, min_wall_mm=fab.min_wall_mm)

    clevis_reach = clevis_reach_mm(bearing, line_radius_mm=bend_r, running_clearance_mm=fab.running_clearance_mm,
                                   press_clearance_mm=fab.press_clearance_mm, min_wall_mm=fab.min_wall_mm)
    reach = spool_r + LUG_SPOOL_GAP_MM + clevis_reach + LUG_RUN_MM
    axis_z = -(reach + abs(right[2]))
    entry = _unit([*design.model.flexor_entry, 0.0])
    (l0, l1), (u0, u1) = spool.drum_z_mm
    runs, idlers = [], []
    far_right = math.hypot(right[0], right[2] - axis_z) >= math.hypot(left[0], left[2] - axis_z)
    drums = (("lower", (l0, l1)), ("upper", (u0, u1)))
    (right_drum, right_z), (left_drum, left_z) = drums if far_right else drums[::-1]
    for finger, foot, down, drum, (z0, z1) in (("right", right, -entry, right_drum, right_z),
                                                ("left", left, -entry * np.array([-1.0, 1.0, 1.0]), left_drum,
                                                 left_z)):
        run = runout(finger=finger, drum=drum, foot=foot, down=down, axis_xz=(0.0, axis_z),
                     line_radius_mm=spool.line_radius_mm, drum_y=horn_y + (z0 + z1) / 2, bend_radius_mm=bend_r)
        runs.append(run)
        idlers.append(idler_at(finger, run))
    j1 = d.palm_length_mm / 2
    pillar_x = j1 + geo.lay.knuckle_r_mm - MOUNT_HOLE_INSET_MM
    pillar_half = head_diameter_mm("M3") / 2 + fab.running_clearance_mm + fab.min_wall_mm + 0.5
    lug_r = geo.channel_r + 2 * fab.min_wall_mm
    half_z = max(pillar_half, abs(right[2]) + lug_r + 0.5, *(_clevis_half_z(i) + 0.5 for i in idlers))
    return DriveLayout(palm_bottom_y=bottom, case_face_y=horn_y - horn_protrusion_mm, horn_face_y=horn_y,
                       axis_z=axis_z, pillar_x=pillar_x, pillar_half_mm=pillar_half, top_plate_half_z=half_z,
                       channel_r_mm=geo.channel_r, runouts=tuple(runs), idlers=tuple(idlers))


def idler_pitch_mm(design: Design) -> float:
    """Least height between the two idlers' pin axes (= between the drums' middles) for the upper
    idler's clevis (disc round the pin) to pass above the lower idler's turning flanges with
    running clearance, whatever their places across the palm (mm)."""
    fab = design.fabrication
    bearing = load.bearing(runout_loss(design)["bearing"])
    _, _, _, _, cheek_r = clevis_sizes(bearing, running_clearance_mm=fab.running_clearance_mm,
                                       press_clearance_mm=fab.press_clearance_mm, min_wall_mm=fab.min_wall_mm)
    return cheek_r + bearing.flange_od_mm / 2 + 2 * fab.running_clearance_mm


def _clevis_half_z(lay: IdlerLayout) -> float:
    """Largest |z| of the clevis's top (where it meets the top plate), palm frame."""
    c, x, z = (np.array(v) for v in (lay.centre, lay.x_dir, lay.z_dir))
    half = lay.gap_half_mm + lay.cheek_mm
    return max(abs(float((c + a * lay.cheek_radius_mm * x + b * half * z)[2])) for a in (-2, 1) for b in (-1, 1))


def palm_side(layout: DriveLayout, *, plate_mm: float) -> tuple[Manifold, Manifold]:
    """(solid, cuts) the bracket gains in the palm frame: the top plate under the palm with the
    flexors' bores, the two pillars down to the motor plate with the mounting screws'
    counterbores, a slab joining the pillars to the motor plate, and the idlers' clevises with
    their pin holes."""
    L = layout
    yb, yf = L.palm_bottom_y, L.case_face_y
    ph, hz = L.pillar_half_mm, L.top_plate_half_z
    xo = L.pillar_x + ph
    solids = [f.prism(f.rect(-xo, xo, yb - TOP_PLATE_MM, yb), -hz, hz),
              f.prism(f.rect(-xo, xo, yf, yf + plate_mm), -ph, ph)]
    cuts = []
    for x in (-L.pillar_x, L.pillar_x):
        solids.append(f.prism(f.rect(x - ph, x + ph, yf, yb), -ph, ph))
        cuts.append(f.rod((x, yf - 0.1, 0.0), (x, yb + 0.1, 0.0), M3_CLEAR_MM / 2))
        # counterbore from below up to the top plate: the screw's head bears on TOP_PLATE_MM
        head_r = head_diameter_mm("M3") / 2 + 0.3
        cuts.append(f.rod((x, yf - 0.1, 0.0), (x, yb - TOP_PLATE_MM, 0.0), head_r))
    for run, idler in zip(L.runouts, L.idlers):
        u = np.array(run.direction_in)
        foot = np.array(run.foot)
        # the line's bore through the top plate, straight on from the palm's channel
        cuts.append(f.rod(foot - u * 1.0, foot + u * (TOP_PLATE_MM + 1.0), L.channel_r_mm))
        solid, hole = clevis(idler)
        solids.append(solid)
        cuts.append(hole)
    solid = Manifold.batch_boolean(solids, OpType.Add)
    # nothing of the bracket above the palm's bottom face
    big = 1000.0
    clip = f.prism(f.rect(-big, big, -big, yb), -big, big)
    return solid ^ clip, Manifold.batch_boolean(cuts, OpType.Add)
