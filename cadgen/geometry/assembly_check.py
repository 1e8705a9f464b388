"""The assembly check of the build gate: can a maker put the gripper together, and does it move?

For every bought part the build places (bearing, pin, torsion spring, screw, nut, pad, tendon) an
:class:`Insertion` states the direction it goes in and a solid swept from outside the parts to
its seat, in the frame of the printed part(s) it goes into; the printed parts must not block it
(intersection below SWEEP_TOLERANCE_MM3). Then, measured on the meshes:

* both legs of every torsion spring lie in empty slots at the assembled angle (open pose) with
  printed walls on both sides (seated, so they carry the spring's torque);
* every bearing seat has a shoulder (solid under the bearing's outer ring);
* the nut pushed to the end of its trap sits on the screw axis; the tensioning screw's head sits
  in a counterbore, flush with the mounting face;
* every tendon can be threaded along its channels: a tendon-sized tube about each channel's
  centre line is free of printed material;
* the left finger against the right over the whole reachable range: theta1 over its stops,
  theta2 over its stops with theta1 + theta2 >= 90 deg (the passive tendon), the fingers not
  past each other at the symmetry plane (the simulator's constraints, cadgen.simulate.finger),
  and at the template's pose sets.

A failure raises :class:`~cadgen.errors.StageError` as one line ``[build] <part>: <feature> ...``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold, OpType

from ..catalog import load
from ..design import Design
from ..errors import StageError
from ..kinetics.finger import pose_set
from ..kinetics.travel import THETA1_MAX_DEG, THETA2_MAX_DEG, THETA2_MIN_DEG, open_pose
from . import features as f
from .assembly import CAM_PLATE, bodies_with_mandrels, joint_hardware, mandrel_frames
from .channels import bores
from .constraint_cams import FOOT_GAP_MM, cam_plate_layout, constraint_layout
from .fits import flat_radius
from .joint import Leg, joint_layout
from .layout import PALM_BASE_DEPTH_MM
from .parts import (CONSTRAINT_ANCHOR_DEPTH_MM, M3_HEAD_D_MM, M3_HEAD_H_MM, M3_NUT_AF_MM, M3_NUT_T_MM, M3_TAP_MM, MOUNT_HOLE_DEPTH_MM,
                    PAD_RECESS_MM, Hardware, _distal_flexor, _proximal_flexor, geometry, joint_legs,
                    mandrel_sweep_solid, pad_intervals, palm_aux_layout)
from .inside import contains
from .validate import rings

#: Largest volume a swept insertion path may share with the printed parts (mm^3): tessellation
#: noise only, a real obstruction of a bought part is orders of magnitude larger.
SWEEP_TOLERANCE_MM3 = 1e-3
#: Largest volume the left and right fingers may share at any reachable pose (mm^3).
FINGER_OVERLAP_MM3 = 1e-3
#: Sweeps are shrunk by this much radially so that a part sitting exactly on a hole's flats does
#: not count as blocked (mm).
SWEEP_INSET_MM = 0.01
#: Start of every sweep beyond the parts (mm).
SWEEP_REACH_MM = 30.0
#: Grid step of the left/right check over the reachable range (deg).
FINGER_STEP_DEG = 2.5


@dataclass(frozen=True)
class Insertion:
    """A bought part's straight path to its seat: ``swept`` (from outside to the seat, along
    ``direction``) in the frame of ``blockers`` (printed part name -> its solid in that frame)."""

    part: str  # the printed part it goes into (named in a failure)
    what: str  # the bought part and its place, e.g. "bearing of the proximal joint"
    kind: str  # vitamin kind
    direction: tuple[float, float, float]
    swept: Manifold
    blockers: tuple[tuple[str, Manifold], ...]

    def to_json(self) -> dict:
        return {"part": self.part, "what": self.what, "kind": self.kind,
                "direction": [round(v, 6) for v in self.direction]}


def _rot_z(solid: Manifold, angle_rad: float, jx: float = 0.0) -> Manifold:
    return solid.rotate((0.0, 0.0, math.degrees(angle_rad))).translate((jx, 0.0, 0.0))


def _leg_solid(leg: Leg, z0: float, z1: float, jx: float = 0.0) -> Manifold:
    """The leg (a square wire section along its radial line) swept over z0..z1."""
    w = leg.wire_mm / 2 - SWEEP_INSET_MM
    return _rot_z(f.prism(f.rect(leg.r0_mm, leg.r1_mm, -w, w), z0, z1), leg.angle_rad, jx)


def _joint_frames(design: Design, joint: str) -> tuple[float, float]:
    """(x of the joint in its proximal body's frame, open-pose joint angle) of a joint."""
    d = design.dimensions
    t1, t2 = open_pose(design.model)
    return (d.palm_length_mm / 2, t1) if joint == "proximal" else (d.proximal_length_mm, t2)


JOINT_BODIES = {"proximal": ("palm", "proximal_link"), "distal": ("proximal_link", "distal_link")}


def insertions(design: Design, hw: Hardware, solids: dict[str, Manifold], vitamins=()) -> list[Insertion]:
    """Every bought part's insertion path (module docstring), in the order of assembly."""
    geo = geometry(design, hw)
    lay, fab = geo.lay, design.fabrication
    out: list[Insertion] = []
    up = SWEEP_REACH_MM
    for joint in ("proximal", "distal"):
        prox_name, dist_name = JOINT_BODIES[joint]
        jx, theta = _joint_frames(design, joint)
        spring = hw.proximal_spring if joint == "proximal" else hw.distal_spring
        first, second = joint_legs(design, hw, joint)
        # Spring into the proximal body's seat, first leg into its slot: along -z.
        coil_r = spring.od_mm / 2 - SWEEP_INSET_MM
        swept = (f.zcyl(jx, 0.0, coil_r, lay.z_seat_floor + SWEEP_INSET_MM, lay.z_top + up)
                 + _leg_solid(first, first.z_mm - first.wire_mm / 2 + SWEEP_INSET_MM, lay.z_top + up, jx))
        out.append(Insertion(prox_name, f"torsion spring of the {joint} joint (first coil and leg into the seat)",
                             "torsion_spring", (0.0, 0.0, -1.0), swept, ((prox_name, solids[prox_name]),)))
        # The distal body over the spring (seen from the distal body: the spring comes in along
        # +z from below), second leg into its slot at the assembled angle.
        top = second.z_mm + second.wire_mm / 2 - SWEEP_INSET_MM
        swept = (f.zcyl(0.0, 0.0, coil_r, lay.z_distal - up, top)
                 + _leg_solid(second, lay.z_distal - up, top))
        out.append(Insertion(dist_name, f"torsion spring of the {joint} joint (second leg into the knuckle's slot)",
                             "torsion_spring", (0.0, 0.0, 1.0), swept, ((dist_name, solids[dist_name]),)))
        # Bearing into its seat from the outer face, against the shoulder: along -z.
        b = hw.bearing
        r = min(b.od_mm / 2, flat_radius(lay.seat_r_mm)) - SWEEP_INSET_MM
        swept = f.zcyl(0.0, 0.0, r, lay.z_bearing + SWEEP_INSET_MM, lay.z_top + up)
        out.append(Insertion(dist_name, f"bearing of the {joint} joint", "bearing", (0.0, 0.0, -1.0), swept,
                             ((dist_name, solids[dist_name]),)))
        # Pin through the bearing, the plug and the spring into the blind hole, assembled bodies
        # at the open pose (distal body's frame): along -z.
        r = min(lay.pin_d_mm / 2, flat_radius(lay.hole_r_mm)) - SWEEP_INSET_MM
        swept = f.zcyl(0.0, 0.0, r, lay.z_hole_bottom + SWEEP_INSET_MM, lay.z_top + up)
        prox_in_dist = solids[prox_name].translate((-jx, 0.0, 0.0)).rotate((0.0, 0.0, -math.degrees(theta)))
        out.append(Insertion(dist_name, f"pin of the {joint} joint", "pin", (0.0, 0.0, -1.0), swept,
                             ((dist_name, solids[dist_name]), (prox_name, prox_in_dist))))
    out += _palm_insertions(design, hw, solids)
    if CAM_PLATE in solids:
        out.append(_cam_plate_insertion(design, hw, solids, up))
    # The printed mandrels: along +z from the outer face into their bodies' pockets.
    for name, (body, _jx) in mandrel_frames(design).items():
        if name not in solids:
            continue
        joint = "proximal" if body == "palm" else "distal"
        r = design.mandrels.fitted_r1 if joint == "proximal" else design.mandrels.fitted_r2
        swept = mandrel_sweep_solid(design, hw, joint, r, up, SWEEP_INSET_MM)
        out.append(Insertion(body, f"mandrel of the {joint} joint ({name}) into its pocket", "printed",
                             (0.0, 0.0, 1.0), swept, ((body, solids[body]),)))
    for link, interval in pad_intervals(design, hw).items():
        if interval is None:
            continue
        x0, x1, z0, z1 = interval
        h = (design.dimensions.proximal_thickness_mm if link == "proximal_link"
             else design.dimensions.distal_thickness_mm) / 2
        e = SWEEP_INSET_MM
        swept = f.prism(f.rect(x0 + e, x1 - e, h - PAD_RECESS_MM + e, h + up), z0 + e, z1 - e)
        out.append(Insertion(link, "grip pad in its recess", "pad", (0.0, -1.0, 0.0), swept,
                             ((link, solids[link]),)))
    return out


def _palm_insertions(design: Design, hw: Hardware, solids: dict[str, Manifold]) -> list[Insertion]:
    """Nut, tensioning screw, anchor screw and mounting screws of the palm (right finger; the
    palm is symmetric under the half turn that makes the left finger)."""
    geo = geometry(design, hw)
    lay = geo.lay
    d = design.dimensions
    pa = palm_aux_layout(design, geo)
    z = lay.z_aux
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    palm = (("palm", solids["palm"]),)
    e, up = SWEEP_INSET_MM, SWEEP_REACH_MM
    out = []
    # Nut: slides in along +z from the palm's -z face until it is centred on the screw axis.
    nut = _nut_prism(pa.x_drop, pa.nut_y, z, M3_NUT_AF_MM - 2 * e, M3_NUT_T_MM - 2 * e)
    swept = Manifold.batch_hull([nut, nut.translate((0.0, 0.0, -(geo.palm_half_z + up)))])
    out.append(Insertion("palm", "nut of the extensor tensioning screw", "nut", (0.0, 0.0, 1.0), swept, palm))
    # Tensioning screw: up along +y from the mounting face, head into its counterbore.
    head = f.rod((pa.x_drop, bottom - up, z), (pa.x_drop, bottom + M3_HEAD_H_MM - e, z), M3_HEAD_D_MM / 2 - e)
    shank = f.rod((pa.x_drop, bottom - up, z), (pa.x_drop, pa.nut_y - M3_NUT_T_MM, z), 1.5 - e)
    out.append(Insertion("palm", "extensor tensioning screw", "screw", (0.0, 1.0, 0.0), head + shank, palm))
    # Constraint anchor screw: along +z from the palm's -z face into its tapped hole (the core must pass).
    ax, ay = constraint_layout(design, geo).anchor_xy + np.array([d.palm_length_mm / 2, 0.0])
    swept = f.zcyl(ax, ay, M3_TAP_MM / 2 - e, -geo.palm_half_z - up, -geo.palm_half_z + CONSTRAINT_ANCHOR_DEPTH_MM - e)
    out.append(Insertion("palm", "constraint anchor screw", "screw", (0.0, 0.0, 1.0), swept, palm))
    xb = d.palm_length_mm / 2 + lay.knuckle_r_mm
    for x in (-(xb - 4.0), xb - 4.0):
        swept = f.rod((x, bottom - up, 0.0), (x, bottom + MOUNT_HOLE_DEPTH_MM - e, 0.0), M3_TAP_MM / 2 - e)
        out.append(Insertion("palm", f"mounting screw at x = {x:.1f} mm", "screw", (0.0, 1.0, 0.0), swept, palm))
    return out


def _cam_plate_insertion(design: Design, hw: Hardware, solids: dict[str, Manifold], up: float) -> Insertion:
    """The constraint's J2 cam plate along +z from below onto the distal link's foot, with the
    proximal link beside it at the open pose (distal frame): its sweep is the shadow of each of
    its two layers (plate, tab) from below up to where it comes to rest."""
    geo = geometry(design, hw)
    cl = constraint_layout(design, geo)
    cp = cam_plate_layout(design, geo, geo.e_dist)
    e = SWEEP_INSET_MM
    h = cp.half_width - e
    plate = f.circle(0.0, 0.0, cl.plate_r_mm - e) + f.rect(0.0, cp.x_foot - FOOT_GAP_MM - e, -h, h)
    tab = f.rect(cp.x_foot - FOOT_GAP_MM - 0.5 + e, cp.x_end - e, -h, h)
    swept = (f.prism(plate, cl.plate_z[0] - up, cl.plate_z[1] - e) + f.prism(tab, cl.plate_z[0] - up, cp.z_lap - e))
    jx, theta = _joint_frames(design, "distal")
    prox = solids["proximal_link"].translate((-jx, 0.0, 0.0)).rotate((0.0, 0.0, -math.degrees(theta)))
    return Insertion("distal_link", "constraint cam plate onto the distal link's foot", "printed", (0.0, 0.0, 1.0),
                     swept, (("distal_link", solids["distal_link"]), ("proximal_link", prox)))


def _nut_prism(xs: float, nut_y: float, z: float, af: float, thickness: float) -> Manifold:
    """A hex nut on the screw axis (x = xs, z) at height nut_y: flats facing +-x, corners along z."""
    hexagon = Manifold.extrude(f.hexagon(0.0, 0.0, af), thickness)
    m = np.array([[0.0, 1.0, 0.0, xs], [0.0, 0.0, 1.0, nut_y - thickness / 2], [1.0, 0.0, 0.0, z]])
    return hexagon.transform(m)


def check_insertions(paths: list[Insertion]) -> float:
    """No printed part blocks any insertion path; returns the largest shared volume (mm^3)."""
    worst = 0.0
    for ins in paths:
        for name, solid in ins.blockers:
            v = (ins.swept ^ solid).volume()
            worst = max(worst, v)
            if v > SWEEP_TOLERANCE_MM3:
                where = "" if name == ins.part else f" (by the {name} at the open pose)"
                raise StageError("build", f"{ins.part}: the path of the {ins.what} along "
                                          f"{_dir(ins.direction)} is blocked{where}: {v:.3g} mm^3 of printed"
                                          f" material in its way")
    return worst


def _dir(v) -> str:
    names = {(0.0, 0.0, -1.0): "-z", (0.0, 0.0, 1.0): "+z", (0.0, 1.0, 0.0): "+y", (0.0, -1.0, 0.0): "-y"}
    return names.get(tuple(float(c) for c in v), str(tuple(v)))


# --------------------------------------------------------------------------------------------
# Tendons: threaded along their channels


def tendon_paths_in_parts(design: Design, hw: Hardware) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """(part, tendon and channel, centre-line samples (n, 3), unit axes (n, 3)) of every bore a
    tendon is threaded through: the flexor's bores through the routing points of the links and
    the palm's channels and tie-offs (:func:`cadgen.geometry.channels.bores`)."""
    geo = geometry(design, hw)
    out = []
    for part, (a, b, _u) in (("proximal_link", _proximal_flexor(design, geo)), ("distal_link", _distal_flexor(design, geo))):
        n = max(2, int(math.ceil(float(np.linalg.norm(b - a)) / 0.5)) + 1)
        c = a + np.outer(np.linspace(0.0, 1.0, n), b - a)
        out.append((part, "flexor through its routing points", c, np.tile((b - a) / np.linalg.norm(b - a), (n, 1))))
    for bore in bores(design, hw):
        name = bore.feature
        if "screw" in name or "mounting" in name or "pocket" in name:
            continue  # screw bores and the spring pocket carry no tendon
        out.append((bore.part, name, bore.centres, bore.axes))
    return out


def check_tendons(design: Design, hw: Hardware, meshes: dict) -> int:
    """A tendon threads every channel it runs in: a tendon-sized tube about each channel's centre
    line (rings of the tendon's radius, sampled) is free of printed material. Returns the number
    of channels checked."""
    r = design.fabrication.tendon_diameter_mm / 2 - SWEEP_INSET_MM
    paths = tendon_paths_in_parts(design, hw)
    for part, name, centres, axes in paths:
        pts = np.vstack([rings(centres, axes, r, 8), centres])
        inside = contains(meshes[part], pts)
        if inside.any():
            p = pts[int(np.argmax(inside))]
            raise StageError("build", f"{part}: the tendon cannot be threaded through the {name}: printed material"
                                      f" at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm within its"
                                      f" {design.fabrication.tendon_diameter_mm:g} mm")
    return len(paths)


# --------------------------------------------------------------------------------------------
# Measured on the meshes: legs seated, shoulders, nut on its axis, head flush


def _radial_points(leg: Leg, jx: float, offset_mm: float, r0: float, r1: float, n: int = 12) -> np.ndarray:
    """Points along a leg's radial line (r0..r1) at its z, shifted sideways by ``offset_mm``."""
    r = np.linspace(r0, r1, n)
    c, s = math.cos(leg.angle_rad), math.sin(leg.angle_rad)
    return np.column_stack([jx + r * c - offset_mm * s, r * s + offset_mm * c, np.full(n, leg.z_mm)])


def check_legs(design: Design, hw: Hardware, meshes: dict) -> list[dict]:
    """Both legs of every spring at the assembled angle: the leg's line is empty in both bodies
    of its joint (at the open pose) and walled on both sides by the body holding it, from where
    it leaves the spring pocket to its end. Returns the measured legs."""
    geo = geometry(design, hw)
    lay, fab = geo.lay, design.fabrication
    out = []
    for joint in ("proximal", "distal"):
        prox_name, dist_name = JOINT_BODIES[joint]
        jx, theta = _joint_frames(design, joint)
        for leg in joint_legs(design, hw, joint):
            if leg.body == "proximal":
                holder, other, hx = prox_name, dist_name, jx
                to_other = lambda p: _to_distal(p, jx, theta)  # noqa: E731
            else:
                holder, other, hx = dist_name, prox_name, 0.0
                to_other = lambda p: _to_proximal(p, jx, theta)  # noqa: E731
            line = _radial_points(leg, hx, 0.0, leg.r0_mm, leg.r1_mm)
            for name, pts in ((holder, line), (other, to_other(line))):
                inside = contains(meshes[name], pts)
                if inside.any():
                    p = line[int(np.argmax(inside))]
                    r = math.hypot(p[0] - hx, p[1])
                    raise StageError("build", f"{name}: spring leg of the {joint} joint ({leg.body} body's slot) is"
                                              f" walled off: solid at r = {r:.2f} mm from the axis, z = {leg.z_mm:.2f} mm"
                                              f" (the leg runs from r = {leg.r0_mm:.2f} to {leg.r1_mm:.2f} mm at"
                                              f" {math.degrees(leg.angle_rad):.1f} deg)")
            r0 = flat_radius(lay.pocket_r_mm) + 0.2
            side = leg.wire_mm / 2 + fab.slip_clearance_mm / 2 + 0.15
            seated = True
            if leg.r1_mm - 0.2 <= r0:
                seated = False
            else:
                walls = np.vstack([_radial_points(leg, hx, s * side, r0, leg.r1_mm - 0.2) for s in (-1.0, 1.0)])
                seated = bool(contains(meshes[holder], walls).all())
            if not seated:
                raise StageError("build", f"{holder}: spring leg of the {joint} joint is not seated in a slot:"
                                          f" no printed wall on both sides beyond the pocket (r {r0:.2f} .. "
                                          f"{leg.r1_mm:.2f} mm at {math.degrees(leg.angle_rad):.1f} deg)")
            out.append({"joint": joint, "body": holder, "angle_deg": round(math.degrees(leg.angle_rad), 3),
                        "z_mm": round(leg.z_mm, 3), "r_mm": [round(leg.r0_mm, 3), round(leg.r1_mm, 3)],
                        "cut_length_mm": round(leg.cut_length_mm, 2)})
    return out


def _to_distal(p: np.ndarray, jx: float, theta: float) -> np.ndarray:
    """Points of a proximal body's frame in the frame of the joint's distal body at angle theta."""
    c, s = math.cos(-theta), math.sin(-theta)
    x, y = p[:, 0] - jx, p[:, 1]
    return np.column_stack([c * x - s * y, s * x + c * y, p[:, 2]])


def _to_proximal(p: np.ndarray, jx: float, theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    x, y = p[:, 0], p[:, 1]
    return np.column_stack([c * x - s * y + jx, s * x + c * y, p[:, 2]])


def check_shoulders(design: Design, hw: Hardware, meshes: dict) -> None:
    """Every bearing seat has a shoulder: solid under the bearing's outer ring, across the ring
    between the plug's hole and the seat, at half the plug's minimum thickness."""
    lay = geometry(design, hw).lay
    r = np.linspace(lay.shoulder_hole_r_mm + 0.1, min(hw.bearing.od_mm / 2, flat_radius(lay.seat_r_mm)) - 0.1, 3)
    a = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    rr, aa = np.meshgrid(r, a)
    pts = np.column_stack([(rr * np.cos(aa)).ravel(), (rr * np.sin(aa)).ravel(),
                           np.full(rr.size, lay.z_bearing - 0.5 * design.fabrication.min_wall_mm)])
    for joint, body in (("proximal", "proximal_link"), ("distal", "distal_link")):
        if not contains(meshes[body], pts).all():
            raise StageError("build", f"{body}: bearing seat of the {joint} joint has no shoulder (no solid under"
                                      f" the outer ring at z = {pts[0, 2]:.2f} mm, r {r[0]:.2f} .. {r[-1]:.2f} mm)")


def _first_solid(mesh, start, direction, length_mm: float, step_mm: float = 0.02) -> float:
    """Distance from ``start`` along ``direction`` to the first point inside ``mesh`` (mm), or
    ``length_mm`` when there is none."""
    s = np.arange(0.0, length_mm, step_mm)
    pts = np.asarray(start, float) + np.outer(s, direction)
    inside = contains(mesh, pts)
    return float(s[int(np.argmax(inside))]) if inside.any() else length_mm


def check_nut_and_heads(design: Design, hw: Hardware, meshes: dict) -> dict:
    """The nut pushed to the end of its trap sits on the tensioning screw's axis (offset below
    the slip fit), and the screw's head sits in a counterbore at least as deep as the head is
    high (flush with the mounting face). Returns the measured offsets (mm)."""
    geo = geometry(design, hw)
    pa = palm_aux_layout(design, geo)
    z = geo.lay.z_aux
    slip = design.fabrication.slip_clearance_mm
    palm = meshes["palm"]
    # The trap's end along +z, measured on the nut's mid-plane through the axis.
    end = z + _first_solid(palm, (pa.x_drop, pa.nut_y, z), (0.0, 0.0, 1.0), 8.0)
    corners = M3_NUT_AF_MM / math.sqrt(3.0)  # half the nut's width across its corners
    offset = (end - corners) - z
    if abs(offset) > slip:
        raise StageError("build", f"palm: nut trap of the extensor tensioning screw ends {-offset:.2f} mm short of the"
                                  f" screw axis (a nut pushed to its end is centred at z = {end - corners:.2f} mm, the"
                                  f" axis at z = {z:.2f} mm; allowed {slip:g} mm)")
    bottom = -design.dimensions.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    depth = _first_solid(palm, (pa.x_drop + M3_HEAD_D_MM / 2 - 0.3, bottom - 0.5, z), (0.0, 1.0, 0.0), 8.0) - 0.5
    proud = M3_HEAD_H_MM - depth
    if proud > 0.05:
        raise StageError("build", f"palm: head of the extensor tensioning screw stands {proud:.2f} mm proud of the"
                                  f" mounting face (counterbore {depth:.2f} mm deep for a {M3_HEAD_H_MM:g} mm head)")
    return {"nut_offset_from_axis_mm": round(offset, 3), "screw_head_proud_mm": round(proud, 3)}


# --------------------------------------------------------------------------------------------
# Left against right finger


def reachable_poses(design: Design, step_deg: float = FINGER_STEP_DEG) -> list[tuple[float, float]]:
    """(theta1, theta2) in rad over the reachable range: theta1 from the open pose to its closed
    stop, theta2 from the passive tendon's limit theta1 + theta2 >= 90 deg (or the straight stop,
    whichever is lower: the fingertip poses hyperextend the distal joint) to its stop, both fingers on their own side
    of the symmetry plane by the simulator's measure (the distal joints' printed knuckles and
    the fingertips' round ends at x >= 0: there the fingers touch and stop each other); plus
    every pose of the template's pose sets."""
    d = design.dimensions
    j1, L1, L2 = d.palm_length_mm / 2, d.proximal_length_mm, d.distal_length_mm
    half_j2 = max(0.5 * max(d.proximal_thickness_mm, d.distal_thickness_mm),
                  joint_layout(design, load.bearing(design.fabrication.bearing)).knuckle_r_mm)
    half_tip = 0.5 * d.distal_thickness_mm
    t_open = open_pose(design.model)[0]
    lo2, hi2 = math.radians(THETA2_MIN_DEG), math.radians(THETA2_MAX_DEG)
    th1 = list(np.radians(np.arange(math.degrees(t_open), THETA1_MAX_DEG + 1e-9, step_deg)))
    c = (half_j2 - j1) / L1  # the distal joints meet at the symmetry plane: the last theta1
    if -1.0 < c < 1.0 and t_open < math.acos(c) < math.radians(THETA1_MAX_DEG):
        th1.append(math.acos(c) - 1e-6)
    out = []
    for a in th1:
        x2 = j1 + L1 * math.cos(a)
        if x2 < half_j2 - 1e-9:
            continue
        lo = min(lo2, math.pi / 2 - a)  # the fingertip pose set itself flexes the distal joint past straight
        th2 = list(np.radians(np.arange(math.degrees(lo), THETA2_MAX_DEG + 1e-9, step_deg)))
        th2.append(math.pi / 2 - a)  # on the passive tendon
        ct = (half_tip - x2) / L2  # the fingertips meet at the symmetry plane
        if -1.0 < ct < 1.0:
            th2 += [b for b in (math.acos(ct) - a - 1e-6, 2 * math.pi - math.acos(ct) - a + 1e-6) if lo <= b <= hi2]
        for b in th2:
            if a + b < math.pi / 2 - 1e-9 or x2 + L2 * math.cos(a + b) < half_tip - 1e-9:
                continue
            out.append((float(a), float(b)))
    ps = pose_set(design.model)
    out += [(float(a), float(b)) for a, b in zip(ps.theta1, ps.theta2)]
    return out


def check_fingers(design: Design, assembly, poses=None) -> dict:
    """Left against right finger (links, pins, bearings, springs) at every reachable pose. The
    left finger is the right one turned half a turn about y (x -> -x, z -> -z), so they can share
    material only where the right finger reaches x <= 0; only those poses are intersected."""
    hw = assembly.hardware
    d = design.dimensions
    j1, L1 = d.palm_length_mm / 2, d.proximal_length_mm
    parts = bodies_with_mandrels(design, assembly)
    prox_set = Manifold.batch_boolean([parts["proximal_link"], *joint_hardware(design, hw, "proximal").values()],
                                      OpType.Add)
    dist_set = Manifold.batch_boolean([parts["distal_link"], *joint_hardware(design, hw, "distal").values()],
                                      OpType.Add)
    v_prox = np.asarray(prox_set.to_mesh().vert_properties)[:, :2]
    v_dist = np.asarray(dist_set.to_mesh().vert_properties)[:, :2]
    poses = reachable_poses(design) if poses is None else poses
    checked, worst = 0, (0.0, None)
    for a, b in poses:
        c1, s1, c12, s12 = math.cos(a), math.sin(a), math.cos(a + b), math.sin(a + b)
        x2 = j1 + L1 * c1
        min_x = min(float(np.min(j1 + v_prox[:, 0] * c1 - v_prox[:, 1] * s1)),
                    float(np.min(x2 + v_dist[:, 0] * c12 - v_dist[:, 1] * s12)))
        if min_x > 0.0:
            continue
        checked += 1
        right = (prox_set.rotate((0.0, 0.0, math.degrees(a))).translate((j1, 0.0, 0.0))
                 + dist_set.rotate((0.0, 0.0, math.degrees(a + b))).translate((x2, L1 * s1, 0.0)))
        v = (right ^ right.rotate((0.0, 180.0, 0.0))).volume()
        if v > worst[0]:
            worst = (v, (a, b))
        if v > FINGER_OVERLAP_MM3:
            raise StageError("build", f"left and right finger: they overlap by {v:.3g} mm^3 at theta1 = "
                                      f"{math.degrees(a):.1f} deg, theta2 = {math.degrees(b):.1f} deg (a reachable pose:"
                                      f" within the stops, theta1 + theta2 >= 90 deg)")
    return {"poses": len(poses), "poses_intersected": checked, "max_overlap_mm3": round(worst[0], 6)}


# --------------------------------------------------------------------------------------------
# Fits, measured on the meshes


def _measured_diameter(solid: Manifold, centre_xy, z: float) -> float:
    """Smallest diameter of the round hole about ``centre_xy`` in the section of ``solid`` at
    height z: twice the distance from the axis to the nearest edge of the section (mm)."""
    c = np.asarray(centre_xy, float)
    best = math.inf
    for poly in solid.slice(z).to_polygons():
        p = np.asarray(poly, float)
        q = np.roll(p, -1, axis=0)
        e = q - p
        t = np.clip(np.einsum("ij,ij->i", c - p, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-18), 0.0, 1.0)
        best = min(best, float(np.min(np.linalg.norm(p + t[:, None] * e - c, axis=1))))
    return 2 * best


def measured_fits(design: Design, hw: Hardware, solids: dict) -> list[dict]:
    """Every fit of a bought part in a printed hole: the catalog size, the hole measured on the
    mesh (smallest diameter) and the clearance, with the fit it is meant to be."""
    geo = geometry(design, hw)
    lay, fab = geo.lay, design.fabrication
    d = design.dimensions
    b = hw.bearing
    j1 = d.palm_length_mm / 2
    out = []

    def fit(part, feature, kind, nominal, solid, centre, z, wanted):
        hole = _measured_diameter(solid, centre, z)
        out.append({"part": part, "feature": feature, "kind": kind, "nominal_mm": round(nominal, 4),
                    "hole_mm": round(hole, 4), "clearance_mm": round(hole - nominal, 4),
                    "intended_clearance_mm": round(wanted, 4)})

    z_press = (lay.z_hole_bottom + lay.z_seat_floor) / 2
    fit("pin", "blind hole of the proximal joint (palm)", "press", lay.pin_d_mm, solids["palm"], (j1, 0.0),
        z_press, fab.press_clearance_mm)
    fit("pin", "blind hole of the distal joint (proximal link)", "press", lay.pin_d_mm, solids["proximal_link"],
        (d.proximal_length_mm, 0.0), z_press, fab.press_clearance_mm)
    z_seat = (lay.z_bearing + lay.z_top) / 2
    for joint, body, spring in (("proximal", "proximal_link", hw.proximal_spring),
                                ("distal", "distal_link", hw.distal_spring)):
        fit("bearing", f"seat of the {joint} joint", "press", b.od_mm, solids[body], (0.0, 0.0), z_seat,
            fab.press_clearance_mm)
        fit("torsion_spring", f"pocket of the {joint} joint (coil OD)", "running", spring.od_mm, solids[body],
            (0.0, 0.0), lay.z_distal + 1.0,
            fab.spring_od_room_mm + fab.running_clearance_mm - spring.od_mm)
    # The printed mandrels' flanges in their pockets, both measured (across the flats) at the
    # middle flange: the slip fit.
    z_mid = (lay.z_aux + lay.z_flexor) / 2
    for name, (body, jx) in mandrel_frames(design).items():
        if name in solids:
            flange = _measured_diameter(solids[name], (0.0, 0.0), z_mid)
            fit("mandrel", f"{name}'s flange in the {body.replace('_', ' ')}'s pocket", "slip", flange,
                solids[body], (jx, 0.0), z_mid, fab.slip_clearance_mm)
    return out
