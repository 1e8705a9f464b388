"""The assembled gripper: the printed parts and the bought parts ("vitamins") the build places.

NopSCADlib style: every part that is placed declares its own BOM line here, and the BOM
(:mod:`cadgen.bom`) is built only from :func:`build_assembly`. The bought parts come from the
parts chosen for the design (:func:`cadgen.parts.chosen_parts`), handed in; the printed parts are
sized for them.
The right finger's links are placed in the palm frame at (theta1, theta2); the left finger is
the right one turned 180 deg about the palm's y axis, so both fingers use the same prints.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold

from ..catalog import load
from ..catalog.idler import BEARINGS_PER_IDLER
from ..catalog.select import ChosenParts
from ..catalog.springcalc import wound_body_length_mm
from ..design import Design
from ..errors import DesignError, StageError
from ..kinetics.cost import design_lengths
from ..kinetics.travel import joint_travel_rad, open_pose
from ..kinetics.torques import joint_torques
from ..optimize.problems import default_bounds
from . import features as f
from .actuator_parts import Drive, drive_for
from .constraint_path import span
from .drive import TOP_PLATE_MM
from .envelope import joint_spring_envelope
from .idler import bearings_solid, pin_solid
from .layout import PALM_BASE_DEPTH_MM, SCREW_ZONE_MM, extensor_pocket, joint_layout
from .link_room import link_room, max_r1_for_pocket_mm
from .mandrel import JOINTS as MANDREL_JOINTS, place as place_mandrel, radius_limits
from .mandrel_kit import tuning_kit
from .constraint_cams import PLATE_TAB_MM, PLATE_TAP_DEPTH_MM, constraint_layout
from .parts import (CONSTRAINT_ANCHOR_DEPTH_MM, CSG_OVERLAP_MM, EXTENSOR_BEND_MM, MOUNT_HOLE_DEPTH_MM,
                    PAD_RECESS_MM, Hardware, Spring,
                    constraint_cam_plate, constraint_channel_ends, distal_link, distal_ties, geometry, joint_legs, mandrel_part,
                    pad_intervals, palm, palm_aux_layout, palm_flexor_limits, palm_flexor_run, proximal_link)

#: Thread of the cam plate's M2 screws in the distal link's foot, at least (mm).
PLATE_THREAD_MM = 2.5
#: Name of the constraint tendon's J2 cam plate (:mod:`cadgen.geometry.constraint_cams`).
CAM_PLATE = "constraint_cam_j2"
#: Tendon left at each tied end for the knot (mm); every tendon has two ends.
TIE_OFF_MM = 30.0
#: Flexor length from the palm's bottom face to the motor's spool, below the palm (mm), for the
#: simulators' stand-in drum; the cut length uses the built run-out (:mod:`cadgen.geometry.drive`).
MOTOR_LEAD_MM = 60.0
#: How far the silicone pads stand proud of the inner faces (mm): pad thickness - recess depth.
PAD_PROUD_MM = 0.5
#: Mounting plate below the palm the mounting screws pass (mm): screw = plate + thread engagement;
#: the motor bracket's top plate.
MOUNT_PLATE_MM = TOP_PLATE_MM
#: Shortest thread a mounting screw must have in the palm's tapped hole (mm).
MOUNT_THREAD_ENGAGEMENT_MM = 6.0
#: Extensor tensioning screw: reach beyond the palm's screw zone, at least (nut and first
#: threads) and at most (the tensioning travel) (mm).
TENSION_SCREW_MIN_REACH_MM = 4.0
TENSION_SCREW_MAX_REACH_MM = 12.0
#: Thread of the constraint anchor screw past the tendon channel (mm).
ANCHOR_THREAD_PAST_CHANNEL_MM = 3.0
#: Gap kept between a screw's tip and the bottom of its tapped hole (mm).
SCREW_BOTTOM_GAP_MM = 0.5
#: How far a cutting solid reaches past the faces it cuts, so booleans leave no skin (mm).
CUT_OVERSHOOT_MM = 1.0


@dataclass(frozen=True)
class PrintedPart:
    """A printed part: its solid in its own frame and how many are printed."""

    name: str
    quantity: int
    solid: Manifold
    note: str


@dataclass(frozen=True)
class Vitamin:
    """A bought part placed by the build: catalog kind and id, quantity, cut length if any."""

    kind: str
    part_id: str
    quantity: int
    note: str
    length_mm: float | None = None


@dataclass(frozen=True)
class Assembly:
    """Everything the gripper is made of; ``hardware`` is what the printed parts were sized for."""

    printed: tuple[PrintedPart, ...]
    vitamins: tuple[Vitamin, ...]
    hardware: Hardware | None = None
    chosen: ChosenParts | None = None  # the bought parts the build was given
    kit: tuple = ()  # the mandrel tuning kit (cadgen.geometry.mandrel_kit.KitEntry)
    drive: Drive | None = None  # motor, spool and bracket placed under the palm


# --------------------------------------------------------------------------------------------
# Hardware: the catalog's choices turned into what the parts need


def _spring(row, deflection_rad: float) -> Spring:
    """What the parts need of a torsion spring row wound up to ``deflection_rad`` at most."""
    return Spring(wire_mm=row.wire_mm, od_mm=row.od_mm, body_length_mm=row.body_length_mm,
                  free_leg_angle_rad=math.radians(row.free_leg_angle_deg), leg_length_mm=row.leg_length_mm,
                  wound_length_mm=wound_body_length_mm(row.body_length_mm, row.wire_mm, deflection_rad))


def hardware(design: Design, chosen: ChosenParts) -> Hardware:
    """What the printed parts need of the chosen bought parts; raises StageError("build") when a
    chosen torsion spring does not fit its joint's spring pocket."""
    for joint, row in (("proximal", chosen.proximal_spring), ("distal", chosen.distal_spring)):
        env = joint_spring_envelope(design, joint, chosen.bearing)
        if row.od_mm > env.max_od_mm or row.body_length_mm > env.max_body_length_mm:
            raise StageError("build", f"{joint} joint: torsion spring {row.part_id} (OD {row.od_mm:g} mm,"
                                      f" body {row.body_length_mm:g} mm) does not fit the spring pocket"
                                      f" (OD <= {env.max_od_mm:g} mm, body <= {env.max_body_length_mm:g} mm)")
    travel1, travel2 = joint_travel_rad(design)
    return Hardware(bearing=chosen.bearing, pin_length_mm=chosen.pin.length_mm,
                    proximal_spring=_spring(chosen.proximal_spring, design.springs.pretension1_rad + travel1),
                    distal_spring=_spring(chosen.distal_spring, design.springs.pretension2_rad + travel2),
                    extensor_od_mm=chosen.extensor_spring.od_mm)


# --------------------------------------------------------------------------------------------
# Tendon paths at the open pose


def closed_pose(design: Design) -> tuple[float, float]:
    """(theta1, theta2) of the closed pose (rad): the last fingertip pose (parallel closed)."""
    t1 = math.radians(design.model.fingertip_theta1_deg[1])
    return t1, math.pi / 2 - t1


def tendon_paths(design: Design, hw: Hardware, extensor_spring, motor_lead_mm: float = MOTOR_LEAD_MM
                 ) -> dict[str, float]:
    """Length of each tendon of one finger between its two ends at the open pose (mm).

    flexor: spool lead (``motor_lead_mm``: the run-out to the drum and the turns on it) + palm channel from the bottom face to t0 + the kinetic path t0..t3
    (:func:`cadgen.kinetics.torques.joint_torques`, taut string over the mandrels).
    extensor: distal tie bore, outer wraps r2 (theta2 - asin s) and r1 (theta1 + asin s) with the
    outer common tangent sqrt(L1^2 - (r1 - r2)^2) between them (s = (r1 - r2) / L1), the palm's
    run to the bend, the 90 deg bend and the drop to the spring pocket, plus the pocket length the
    spring leaves at the open pose (screw fully out).
    constraint: the palm's run from the anchor screw's axis to the J1 cam, its wrap there, the
    free span along the proximal link, its wrap on the distal link's cam (each as the routed
    line runs at the open pose, :mod:`cadgen.geometry.constraint_path`) and the tie bore through
    the cam plate (:mod:`cadgen.geometry.constraint_cams`).
    """
    d, m = design.dimensions, design.mandrels
    geo = geometry(design, hw)
    th1, th2 = open_pose(design.model)
    t = joint_torques(np.array(design.kinetic_vector()), design_lengths(design), np.array([th1]),
                      np.array([th2]), mu=0.0, entry=design.model.flexor_entry, open_theta=(th1, th2))
    e = np.array(design.model.flexor_entry, dtype=float)
    e /= np.linalg.norm(e)
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    palm_channel = (design.routing.t0_mm[1] - bottom) / max(e[1], 1e-6)
    flexor = motor_lead_mm + palm_channel + float(t.flexor_length[0, 0])

    j1 = d.palm_length_mm / 2
    r1, r2, rc, L1 = m.r1_mm, m.r2_mm, m.constraint_r_mm, d.proximal_length_mm
    s = math.asin((r1 - r2) / L1)
    tie = geo.e_dist + _tie_length(design, geo)
    aux = palm_aux_layout(design, geo)
    _, pocket_top, pocket_bottom = extensor_pocket(design)
    palm_run = (j1 - aux.x_bend) + math.pi / 2 * EXTENSOR_BEND_MM + ((-r1 - EXTENSOR_BEND_MM) - pocket_top)
    e_row = extensor_spring
    stretch = max(design.springs.extensor_pretension_mm - e_row.initial_tension_n / e_row.rate_n_per_mm, 0.0)
    in_pocket = max((pocket_top - pocket_bottom) - (e_row.free_length_mm + stretch), 0.0)
    extensor = (tie + r2 * (th2 - s) + math.sqrt(L1 ** 2 - (r1 - r2) ** 2) + r1 * (th1 + s)
                + palm_run + in_pocket)
    ends = constraint_channel_ends(design, geo)
    cl = constraint_layout(design, geo)
    tie_bore = math.sqrt(max(cl.plate_r_mm ** 2 - rc ** 2, 0.0))
    constraint = (cl.anchor_s_mm + span(ends["palm"], ends["proximal_j1"], th1, rc)[0]
                  + (ends["proximal_j2"][0] + L1 - ends["proximal_j1"][0])
                  + span(ends["proximal_j2"], ends["distal"], th2, rc)[0] + tie_bore)
    return {"flexor": flexor, "extensor": extensor, "constraint": constraint}


def _tie_length(design: Design, geo) -> float:
    q0, q1 = distal_ties(design, geo)[0]
    return float(q1[0] - q0[0])


# --------------------------------------------------------------------------------------------
# The assembly


def _screw(thread: str, min_mm: float, max_mm: float, what: str) -> load.Screw:
    """The shortest catalog screw of ``thread`` with min_mm <= length <= max_mm."""
    fits = [s for s in load.screws() if s.thread == thread and min_mm - 1e-9 <= s.length_mm <= max_mm + 1e-9]
    if not fits:
        raise StageError("build", f"{what}: no catalog {thread} screw between {min_mm:g} and {max_mm:g} mm")
    return min(fits, key=lambda s: (s.length_mm, s.part_id))


def _pad(length_mm: float, width_mm: float, what: str) -> load.Pad:
    """The smallest catalog pad of thickness recess + PAD_PROUD_MM covering the recess (it is
    trimmed to the recess at assembly)."""
    thick = PAD_RECESS_MM + PAD_PROUD_MM
    fits = [p for p in load.pads() if abs(p.thickness_mm - thick) < 1e-9
            and p.width_mm >= width_mm - 1e-9 and p.length_mm >= length_mm - 1e-9]
    if not fits:
        longest = [p for p in load.pads() if abs(p.thickness_mm - thick) < 1e-9 and p.width_mm >= width_mm - 1e-9]
        if not longest:
            raise StageError("build", f"{what}: no catalog pad {thick:g} mm thick and >= {width_mm:.3g} mm wide")
        return max(longest, key=lambda p: (p.length_mm, -p.width_mm, p.part_id))
    return min(fits, key=lambda p: (p.width_mm * p.length_mm, p.part_id))


def build_assembly(design: Design, chosen: ChosenParts, *, with_drive: bool = True) -> Assembly:
    """Build every printed part and declare every bought part of the two-finger gripper from the
    parts chosen for it (:func:`cadgen.parts.chosen_parts`); with ``with_drive`` also the motor,
    its spool and bracket (StageError in one line when no motor was chosen)."""
    hw = hardware(design, chosen)
    pin = chosen.pin
    if not with_drive:
        return _fingers_only(design, chosen, hw)
    if chosen.actuator is None:
        raise StageError("build", f"actuator: {chosen.actuator_refusal}")
    drive = drive_for(design, geometry(design, hw), chosen.actuator, chosen.actuator_requirement["travel_max_mm"])
    sp = drive.parts.spool_layout
    printed = (
        PrintedPart("palm", 1, palm(design, hw), "both proximal joints, flexor exits, extensor"
                    " spring pockets with tensioning screws, constraint anchors, M3 mounting holes"),
        PrintedPart("proximal_link", 2, proximal_link(design, hw), "one per finger (identical prints)"),
        PrintedPart("distal_link", 2, distal_link(design, hw), "one per finger (identical prints)"),
        *fitted_mandrels(design, hw),
        cam_plate_part(design, hw),
        PrintedPart("spool", 1, drive.parts.spool, f"on the {chosen.actuator.actuator.part_id} horn: two drums"
                    f" of line radius {sp.line_radius_mm:g} mm, tie-off post"),
        PrintedPart("motor_bracket", 1, drive.bracket, f"holds the {chosen.actuator.actuator.part_id} by its case"
                    " holes under the palm, flexor idler clevises, robot face"
                    + (f" ({design.actuator.robot_flange})" if design.actuator.robot_flange != "none" else "")),
    )
    vit: list[Vitamin] = []
    for _finger in ("right", "left"):
        for joint, spring in (("proximal", chosen.proximal_spring), ("distal", chosen.distal_spring)):
            first, second = joint_legs(design, hw, joint)
            vit.append(Vitamin("bearing", chosen.bearing.part_id, 1,
                               f"{joint} joint: pressed into the knuckle's outer seat (along the axis) against"
                               f" its shoulder"))
            vit.append(Vitamin("pin", pin.part_id, 1, f"{joint} joint: through the bearing, the plug and the spring,"
                                                      f" pressed into the blind hole; its end flush with the knuckle"))
            vit.append(Vitamin("torsion_spring", spring.part_id, 1,
                               f"{joint} joint: first coil in the seat, first leg cut to {first.cut_length_mm:.1f} mm"
                               f" into its slot; second leg cut to {second.cut_length_mm:.1f} mm into the knuckle's"
                               f" slot"))
        vit.append(Vitamin("extension_spring", chosen.extensor_spring.part_id, 1,
                           "extensor: in the palm's spring pocket"))
    # Extensor tensioning screw: through the palm's bottom, a captive nut, into the spring pocket.
    tension = _screw("M3", SCREW_ZONE_MM + TENSION_SCREW_MIN_REACH_MM, SCREW_ZONE_MM + TENSION_SCREW_MAX_REACH_MM,
                     "extensor tensioning screw")
    nut = [n for n in load.nuts() if n.thread == "M3"]
    if not nut:
        raise StageError("build", "extensor tensioning screw: no M3 nut in the catalog")
    # Constraint anchor: screwed into its tapped hole from the palm's -z face across the run's
    # channel; the tendon winds on it (cadgen.geometry.constraint_cams).
    geo = geometry(design, hw)
    cl = constraint_layout(design, geo)
    # It must cross the channel (plane z_j1) by ANCHOR_THREAD_PAST_CHANNEL_MM of thread without
    # bottoming in the tapped hole.
    to_channel = cl.z_j1 + geo.channel_r + geo.palm_half_z
    anchor = _screw("M3", to_channel + ANCHOR_THREAD_PAST_CHANNEL_MM, CONSTRAINT_ANCHOR_DEPTH_MM - SCREW_BOTTOM_GAP_MM,
                    "constraint tendon anchor screw")
    # The J2 cam plate's screws: through the plate's tab, PLATE_THREAD_MM into the foot, short of
    # the tapped hole's bottom.
    through = PLATE_TAB_MM
    plate_screw = _screw("M2", through + PLATE_THREAD_MM, through + PLATE_TAP_DEPTH_MM - SCREW_BOTTOM_GAP_MM,
                         "constraint cam plate screw")
    mount = _screw("M3", MOUNT_PLATE_MM + MOUNT_THREAD_ENGAGEMENT_MM,
                   MOUNT_PLATE_MM + MOUNT_HOLE_DEPTH_MM - SCREW_BOTTOM_GAP_MM, "mounting screw")
    for _finger in ("right", "left"):
        vit.append(Vitamin("screw", tension.part_id, 1, "extensor tensioning screw (from below; head flush in its"
                                                        " counterbore when screwed fully in)"))
        vit.append(Vitamin("nut", min(nut, key=lambda n: n.part_id).part_id, 1,
                           "captive nut of the extensor tensioning screw (slid in from the palm's side face"
                           " to the end of its trap: centred on the screw axis)"))
        vit.append(Vitamin("screw", anchor.part_id, 1, "constraint tendon anchor (tendon wound on it), into"
                                                        " its tapped hole from the palm's -z face"))
        vit.append(Vitamin("screw", plate_screw.part_id, 2, "constraint cam plate to the distal link (M2, from below,"
                                                             " into the distal link's foot)"))
    for _side in ("right", "left"):
        vit.append(Vitamin("screw", mount.part_id, 1, f"bracket to palm: up through the bracket's pillar (head on"
                                                      f" its {MOUNT_PLATE_MM:g} mm top plate) into the palm's"
                                                      " tapped hole"))
    act = chosen.actuator.actuator
    vit.append(Vitamin("actuator", act.part_id, 1, f"in the bracket, horn up; spool radius"
                                                   f" {chosen.actuator.spool_radius_mm:g} mm; {act.voltage_v:g} V"))
    for line in drive.parts.spool_layout.bom_lines() + drive.parts.mount_layout.bom_lines():
        vit.append(Vitamin("screw", line["part_id"], line["qty"], line["what"]))
    for idler in drive.layout.idlers:
        vit.append(Vitamin("bearing", idler.bearing.part_id, BEARINGS_PER_IDLER,
                           f"{idler.finger} flexor idler: back to back on its pin, flanges outwards, between the"
                           " clevis's spacer bosses"))
        vit.append(Vitamin("pin", idler.pin.part_id, 1, f"{idler.finger} flexor idler: pressed through the clevis's"
                                                        " cheeks and the two bearings, flush both sides"))
    for link, interval in pad_intervals(design, hw).items():
        if interval is None:
            continue
        x0, x1, z0, z1 = interval
        pad = _pad(x1 - x0, z1 - z0, f"{link} pad")
        for _finger in ("right", "left"):
            vit.append(Vitamin("pad", pad.part_id, 1, f"{link}: trimmed to {x1 - x0:.1f} x {z1 - z0:.1f} mm"
                                                       f" for its recess"))
    on_drum = sp.turns_per_drum * 2 * math.pi * sp.line_radius_mm
    for finger, run in zip(("right", "left"), drive.layout.runouts):
        paths = tendon_paths(design, hw, chosen.extensor_spring, motor_lead_mm=run.length_mm() + on_drum)
        for name, path in paths.items():
            cut = round(path + 2 * TIE_OFF_MM, 1)
            vit.append(Vitamin("tendon", chosen.tendon.part_id, 1,
                               f"{name}: path {path:.1f} mm at the open pose + 2 x {TIE_OFF_MM:g} mm tie-off"
                               + (f" ({finger} finger: {run.drum} drum)" if name == "flexor" else ""),
                               float(cut)))
    return Assembly(printed=printed, vitamins=tuple(vit), hardware=hw, chosen=chosen, kit=tuning_kit(design, hw),
                    drive=drive)


def fitted_mandrels(design: Design, hw: Hardware) -> tuple[PrintedPart, ...]:
    """The fitted mandrels (one per joint and finger), each in its joint frame, at the radii the
    design says are fitted (``mandrels.fitted_r1_mm`` / ``fitted_r2_mm``, else r1 / r2)."""
    out = []
    for joint, r in (("proximal", design.mandrels.fitted_r1), ("distal", design.mandrels.fitted_r2)):
        name, body, _ = MANDREL_JOINTS[joint]
        label = "J1" if joint == "proximal" else "J2"
        out.append(PrintedPart(name, 2, mandrel_part(design, hw, joint, r),
                               f"{label} mandrel r = {r:.3f} mm (constraint {design.mandrels.constraint_r_mm:.3f} mm),"
                               f" one per finger: slid into the {body.replace('_', ' ')}'s pocket from its outer face"))
    return tuple(out)


def cam_plate_part(design: Design, hw: Hardware) -> PrintedPart:
    """The constraint tendon's J2 cam plate (distal frame), one per finger."""
    return PrintedPart(CAM_PLATE, 2, constraint_cam_plate(design, hw),
                       f"constraint tendon's cam at J2 (rc = {design.mandrels.constraint_r_mm:.3f} mm), one per"
                       " finger: screwed under the distal link with two M2 screws once the joint is assembled")


def mandrel_frames(design: Design) -> dict[str, tuple[str, float]]:
    """Mandrel part name -> (the body carrying it, x of its joint in that body's frame)."""
    d = design.dimensions
    return {MANDREL_JOINTS["proximal"][0]: ("palm", d.palm_length_mm / 2),
            MANDREL_JOINTS["distal"][0]: ("proximal_link", d.proximal_length_mm)}


def bodies_with_mandrels(design: Design, assembly: Assembly, both_fingers: bool = True) -> dict[str, Manifold]:
    """The palm and the links with their fitted mandrels in place (each body's frame): what the
    tendons wrap and what carries mass. The palm gets both fingers' J1 mandrels unless
    ``both_fingers`` is False (the right finger's only, for the right finger's flexor plane)."""
    parts = {p.name: p.solid for p in assembly.printed}
    out = {name: parts[name] for name in ("palm", "proximal_link", "distal_link")}
    if CAM_PLATE in parts:
        out["distal_link"] = out["distal_link"] + parts[CAM_PLATE]
    for name, (body, jx) in mandrel_frames(design).items():
        if name not in parts:
            continue
        m = place_mandrel(parts[name], jx)
        if body == "palm" and both_fingers:
            m = m + m.rotate((0.0, 180.0, 0.0))
        out[body] = out[body] + m
    return out


def _fingers_only(design: Design, chosen: ChosenParts, hw: Hardware) -> Assembly:
    """The palm and both fingers with their joint hardware, without the drive (no BOM lines)."""
    printed = (
        PrintedPart("palm", 1, palm(design, hw), "both proximal joints, flexor exits, extensor spring pockets"),
        PrintedPart("proximal_link", 2, proximal_link(design, hw), "one per finger (identical prints)"),
        PrintedPart("distal_link", 2, distal_link(design, hw), "one per finger (identical prints)"),
        *fitted_mandrels(design, hw),
        cam_plate_part(design, hw),
    )
    return Assembly(printed=printed, vitamins=(), hardware=hw, chosen=chosen, drive=None)


# --------------------------------------------------------------------------------------------
# Placing the parts at a pose (palm frame)


def joint_hardware(design: Design, hw: Hardware, joint: str) -> dict[str, Manifold]:
    """Pin, bearing and torsion spring of a joint as simple solids in the frame of the joint's
    distal body (joint axis at the origin along z), for the interference check and renders."""
    lay = joint_layout(design, hw.bearing)
    spring = hw.proximal_spring if joint == "proximal" else hw.distal_spring
    b = hw.bearing
    pin = f.zcyl(0.0, 0.0, lay.pin_d_mm / 2, lay.z_hole_bottom, lay.z_hole_bottom + hw.pin_length_mm)
    bearing = (f.zcyl(0.0, 0.0, b.od_mm / 2, lay.z_bearing, lay.z_top)
               - f.zcyl(0.0, 0.0, b.bore_mm / 2, lay.z_bearing - CUT_OVERSHOOT_MM, lay.z_top + CUT_OVERSHOOT_MM))
    z0 = lay.z_seat_floor + CSG_OVERLAP_MM
    z1 = lay.z_seat_floor + spring.wound_length_mm - CSG_OVERLAP_MM
    coil = (f.zcyl(0.0, 0.0, spring.od_mm / 2, z0, z1)
            - f.zcyl(0.0, 0.0, spring.od_mm / 2 - spring.wire_mm, z0 - CUT_OVERSHOOT_MM, z1 + CUT_OVERSHOOT_MM))
    return {f"{joint}_pin": pin, f"{joint}_bearing": bearing, f"{joint}_spring": coil}


def _place(solid: Manifold, x: float, y: float, angle_rad: float) -> Manifold:
    return solid.rotate((0.0, 0.0, math.degrees(angle_rad))).translate((x, y, 0.0))


def placed(design: Design, assembly: Assembly, theta1: float, theta2: float,
           with_hardware: bool = True, with_drive: bool = False) -> list[tuple[str, Manifold]]:
    """(name, solid) of every part of both fingers at (theta1, theta2) in the palm frame; with
    ``with_drive`` also the motor bracket, the spool and the actuator's case under the palm."""
    parts = {p.name: p.solid for p in assembly.printed}
    d = design.dimensions
    j1x = d.palm_length_mm / 2
    j2x, j2y = j1x + d.proximal_length_mm * math.cos(theta1), d.proximal_length_mm * math.sin(theta1)
    right = [("proximal_link", _place(parts["proximal_link"], j1x, 0.0, theta1)),
             ("distal_link", _place(parts["distal_link"], j2x, j2y, theta1 + theta2))]
    if CAM_PLATE in parts:
        right.append((CAM_PLATE, _place(parts[CAM_PLATE], j2x, j2y, theta1 + theta2)))
    if with_hardware:
        for name, s in joint_hardware(design, assembly.hardware, "proximal").items():
            right.append((name, _place(s, j1x, 0.0, theta1)))
        for name, s in joint_hardware(design, assembly.hardware, "distal").items():
            right.append((name, _place(s, j2x, j2y, theta1 + theta2)))
    for name, (body, jx) in mandrel_frames(design).items():
        if name in parts:
            m = place_mandrel(parts[name], jx)
            right.append((name, m if body == "palm" else _place(m, j1x, 0.0, theta1)))
    out = [("palm", parts["palm"])]
    out += [(f"right_{n}", s) for n, s in right]
    out += [(f"left_{n}", s.rotate((0.0, 180.0, 0.0))) for n, s in right]
    if with_drive and assembly.drive is not None:
        drv = assembly.drive
        act = drv.parts.choice.actuator
        (x0, x1), (y0, y1), (z0, z1) = act.body_box_mm()
        case = f.prism(f.rect(x0, x1, y0, y1), z0, z1) + f.zcyl(0.0, 0.0, act.horn_od_mm / 2, 0.0, act.horn_protrusion_mm)
        out += [("motor_bracket", drv.bracket), ("spool", drv.spool_placed()), ("actuator", drv.in_palm(case))]
        for idler in drv.layout.idlers:
            out += [(f"{idler.finger}_idler_bearings", bearings_solid(idler)),
                    (f"{idler.finger}_idler_pin", pin_solid(idler))]
    return out


# --------------------------------------------------------------------------------------------
# What the layout can carry: limits the kinetic search must respect


def routing_bounds(design: Design, hw: Hardware) -> dict[str, tuple[float, float]]:
    """x ranges (link frames, mm) in which the part layout can carry the routing points, and the
    mandrel radii r1, r2 it can carry (:func:`cadgen.geometry.mandrel.radius_limits`).

    * t1, t3 (on the body *distal* of a joint): a link's bar starts only where the neighbour's
      knuckle and bar can no longer reach it over the joint range (the trims of
      :func:`cadgen.geometry.parts.geometry`), and the flexor plane lies in that trimmed zone; so
      t1 must sit beyond the proximal link's trim at J1 and t3 beyond the distal link's trim at
      J2, each with a boss of wall around its channel. Closer in, the channel would cut the link
      apart.
    * t0, t2 (on the body *proximal* of a joint): the flexor plane is slotted around the mandrel
      out to the knuckle's cut radius, so the point needs that radius plus a walled channel
      between itself and the joint.
    * t0 also: the palm's flexor channel, from the bottom face up along model.flexor_entry to
      t0, must stay within :func:`cadgen.geometry.parts.palm_flexor_limits` (inboard of the
      constraint anchor, outboard of the left finger's joint zone); the shift of the channel's
      foot is taken at the template's t0 height.
    * r1, r2 (mandrel radii, the tendon's centre line): the mandrels sit in the knuckle's slot, so
      a tendon wrapped on them must stay inside the slot's cut radius (radius plus the line's
      diameter, to leave it room); thick links otherwise let the search pick mandrels the palm
      and links cannot carry. r1 also moves the palm's extensor pocket outboard towards J1's
      slot: with a thin palm it is bounded so that the pocket keeps its wall
      (:func:`cadgen.geometry.link_room.max_r1_for_pocket_mm`).
    """
    geo = geometry(design, hw)
    d = design.dimensions
    clear = geo.cut_r + geo.boss_r
    t0x = design.routing.t0_mm[0]
    radii = radius_limits(design, geo)
    lo, hi = palm_flexor_limits(design, geo)
    x0, x1 = palm_flexor_run(design, geo)
    return {
        "t0x": (max(-d.palm_length_mm, t0x + lo - x0), min(-clear, t0x + hi - x1)),
        "t1x": (-d.proximal_length_mm + geo.e_prox1 + geo.boss_r, 0.0),
        "t2x": (-d.proximal_length_mm, -clear),
        "t3x": (-d.distal_length_mm + geo.e_dist + geo.boss_r, 0.0),
        **radii,
        # r1 also moves the palm's extensor pocket outboard towards J1: a thin palm bounds it.
        "r1": (radii["r1"][0], min(radii["r1"][1],
                                   max_r1_for_pocket_mm(link_room(design, geo.lay), d.palm_thickness_mm))),
    }


def narrowed_to_layout(design: Design, hw: Hardware) -> Design:
    """The design with its search bounds narrowed to what the part layout can build with ``hw``."""
    base = default_bounds(design)
    bounds = dict(design.bounds)
    for name, (lo, hi) in routing_bounds(design, hw).items():
        cur = bounds.get(name, base[name])
        low, high = max(cur[0], lo), min(cur[1], hi)
        if low > high and name in ("r1", "r2"):
            raise DesignError(design.source, f"mandrels.{name}_mm", getattr(design.mandrels, f"{name}_mm"),
                              f"no {name} can be built: the printed mandrels and their bodies carry {lo:.2f} .. "
                              f"{hi:.2f} mm (cadgen.geometry.mandrel.radius_limits) and the search bounds allow"
                              f" {cur[0]:.2f} .. {cur[1]:.2f} mm"
                              + (" (a thicker palm, dimensions.palm_thickness_mm, leaves the extensor"
                                 " pocket room below the J1 mandrel)" if name == "r1" else ""))
        if low > high:
            point = f"routing.{name[:2]}_mm"
            raise DesignError(design.source, point, list(getattr(design.routing, f"{name[:2]}_mm")),
                              f"no x of {name[:2]} can be built: the parts carry it only in {lo:.2f} .. {hi:.2f} mm"
                              f" and the search bounds allow {cur[0]:.2f} .. {cur[1]:.2f} mm; these do not overlap"
                              " (a longer link, or other bounds or model.flexor_entry)" if lo <= hi else
                              f"no x of {name[:2]} can be built with these parts: the part layout leaves no room"
                              f" for it on the link (dimensions too short for the joints, or model.flexor_entry)")
        bounds[name] = (low, high)
    return dataclasses.replace(design, bounds=bounds)
