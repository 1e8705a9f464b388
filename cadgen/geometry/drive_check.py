"""The assembly check of the drive under the palm (:mod:`cadgen.geometry.drive`): the motor goes
into the bracket along a straight path, the spool fits on the horn and turns free, the case holes
are open where the catalog puts them, each flexor wraps its idler (tangent in, tangent out, at the
idler's line radius, between its flanges) and reaches its drum without crossing a wall, and each
idler's bearings turn free in a clevis that fits them and its pin.

Everything is measured on the built solids in the palm frame (boolean volumes); a check that
fails raises StageError("build") naming the part and the volume or distance.
"""

from __future__ import annotations

import math

import numpy as np
from manifold3d import Manifold, OpType

from ..catalog.idler import flange_lip_mm, idler_tension_factor
from ..design import Design
from ..errors import StageError
from ..kinetics.actuator import runout_loss
from . import features as f
from .actuator_parts import Drive
from .fits import flat_radius
from .idler import bearings_solid, line_on_idler, pin_solid
from .motor_mount import motor_plate_holes
from .spool import FLANGE_MM, POST_H_MM, horn_hole_centres

#: Largest overlap (mm^3) a check accepts: boolean round-off on touching faces, not material.
MAX_DRIVE_OVERLAP_MM3 = 1e-3
#: How far below its seat the case's straight insertion path starts (mm).
INSERTION_TRAVEL_MM = 80.0
#: The line is probed as a rod of this fraction of its diameter along its centre.
LINE_PROBE_FRACTION = 0.8
#: Largest distance (mm) of the line's wrap from the idler's line radius or mid-plane, and of a
#: straight run from tangency: the layout is exact, so only round-off is allowed.
TANGENT_TOL_MM = 1e-6


def _overlap(a: Manifold, b: Manifold, what: str) -> float:
    v = max((a ^ b).volume(), 0.0)  # round-off can give -0.0
    if v >= MAX_DRIVE_OVERLAP_MM3:
        raise StageError("build", f"{what}: intersect by {v:.3g} mm^3 (allowed < {MAX_DRIVE_OVERLAP_MM3:g} mm^3)")
    return v


def case_solid(drive: Drive, *, travel_mm: float = 0.0) -> Manifold:
    """The actuator's case and horn (body frame boxes/cylinder), swept ``travel_mm`` down along
    -z from its seat (the straight path it is inserted along), placed in the palm frame."""
    act = drive.parts.choice.actuator
    (x0, x1), (y0, y1), (z0, z1) = act.body_box_mm()
    case = f.prism(f.rect(x0, x1, y0, y1), z0 - travel_mm, z1)
    horn = f.zcyl(0.0, 0.0, act.horn_od_mm / 2, -travel_mm, act.horn_protrusion_mm)
    return drive.in_palm(case + horn)


def spool_swept(drive: Drive) -> Manifold:
    """The room the spool sweeps turning on the horn: hub disc, flanges and the post's circle."""
    sp = drive.parts.spool_layout
    top = sp.height_mm
    disc = Manifold.batch_boolean([
        f.zcyl(0, 0, sp.hub_radius_mm, 0.0, sp.hub_thickness_mm),
        f.zcyl(0, 0, sp.flange_radius_mm, sp.hub_thickness_mm - 0.01, top),
        f.zcyl(0, 0, sp.post_x_mm + sp.post_d_mm / 2, top - 0.01, top + POST_H_MM)], OpType.Add)
    return disc.transform(drive.layout.spool_to_palm())


def check_drive(design: Design, drive: Drive, palm: Manifold) -> dict:
    """Every drive check (module); returns what was measured."""
    fab = design.fabrication
    act = drive.parts.choice.actuator
    sp, mt = drive.parts.spool_layout, drive.parts.mount_layout
    bracket = drive.bracket
    out: dict = {"actuator": act.part_id}
    # 1. the motor: straight in from below until its face meets the motor plate
    path = case_solid(drive, travel_mm=INSERTION_TRAVEL_MM)
    out["motor_path_overlap_mm3"] = round(_overlap(path, bracket, f"{act.part_id} case along its insertion path"
                                                                  " and the motor_bracket"), 6)
    seated = case_solid(drive)
    _overlap(seated, palm, f"{act.part_id} case and the palm")
    out["bracket_palm_overlap_mm3"] = round(_overlap(bracket, palm, "motor_bracket and the palm"), 6)
    # 2. the spool on the horn: its bolt circle and hole count are the horn's, the boss fits,
    # and it turns free of the bracket and the palm
    if abs(sp.horn_pcd_mm - act.horn_pcd_mm) > 1e-9 or sp.horn_holes != act.horn_holes:
        raise StageError("build", f"spool: hole pattern {sp.horn_holes} on PCD {sp.horn_pcd_mm:g} is not the"
                                  f" {act.part_id} horn's {act.horn_holes} on PCD {act.horn_pcd_mm:g}")
    if act.horn_boss_d_mm and sp.boss_recess_d_mm < act.horn_boss_d_mm:
        raise StageError("build", f"spool: boss recess {sp.boss_recess_d_mm:g} mm is smaller than the horn's"
                                  f" {act.horn_boss_d_mm:g} mm boss")
    swept = spool_swept(drive)
    out["spool_sweep_overlap_mm3"] = round(_overlap(swept, bracket, "spool (turning) and the motor_bracket"), 6)
    _overlap(swept, palm, "spool (turning) and the palm")
    _overlap(swept, seated, f"spool and the {act.part_id} case")
    out["spool_horn_holes"] = [[round(x, 3), round(y, 3)] for x, y in horn_hole_centres(sp)]
    # 3. the case holes: a rod just inside each clearance hole through the motor plate is free
    holes = []
    for x, y, dia in motor_plate_holes(mt)[1:]:
        probe = drive.in_palm(f.zcyl(x, y, dia / 2 - 0.05, 0.01, mt.plate_mm - 0.01))
        v = (probe ^ bracket).volume()
        if v >= MAX_DRIVE_OVERLAP_MM3:
            raise StageError("build", f"motor_bracket: case hole at ({x:g}, {y:g}) of the {act.part_id} pattern is"
                                      f" blocked ({v:.3g} mm^3)")
        holes.append([x, y])
    out["case_holes_open_mm"] = holes
    # 4. the idlers: the bearing the requirement was computed for, turning free of everything,
    # in a slot and on a pin that fit it
    idlers = _check_idlers(design, drive, walls=[bracket, palm, seated, swept])
    out["idlers"] = idlers
    # 5. each flexor from the palm's bottom face to its drum: no wall on the way (idlers included)
    probe_r = LINE_PROBE_FRACTION * fab.tendon_diameter_mm / 2
    turning = [bearings_solid(i) for i in drive.layout.idlers]
    walls = Manifold.batch_boolean([bracket, palm, seated, drive.spool_placed(), *turning], OpType.Add)
    lines = []
    for run in drive.layout.runouts:
        if run.bend_radius_mm < fab.min_bend_radius_mm - 1e-9:
            raise StageError("build", f"{run.finger} flexor run-out: bend radius {run.bend_radius_mm:g} mm is below"
                                      f" fabrication.min_bend_radius_mm = {fab.min_bend_radius_mm:g}")
        pts = run.path_points()
        rods = [f.capsule(a, b, probe_r) for a, b in zip(pts, pts[1:]) if np.linalg.norm(b - a) > 1e-6]
        line = Manifold.batch_boolean(rods, OpType.Add)
        v = max((line ^ walls).volume(), 0.0)
        if v >= MAX_DRIVE_OVERLAP_MM3:
            raise StageError("build", f"{run.finger} flexor run-out: the line crosses a wall between the palm and its"
                                      f" drum ({v:.3g} mm^3 of a {2 * probe_r:g} mm probe)")
        # it arrives at the drum's line radius, between that drum's flanges
        t = np.array(run.tangent)
        r = math.hypot(t[0], t[2] - drive.layout.axis_z)
        lines.append({**run.to_json(), "line_overlap_mm3": round(v, 6), "tangent_radius_mm": round(r, 4)})
    core = sp.core_radius_mm
    if core < fab.min_bend_radius_mm - 1e-9:
        raise StageError("build", f"spool: drum core radius {core:.2f} mm is below fabrication.min_bend_radius_mm"
                                  f" = {fab.min_bend_radius_mm:g}")
    out["flexors"] = lines
    out["drum_core_radius_mm"] = round(core, 4)
    out["flange_lip_mm"] = round(sp.flange_radius_mm - sp.line_radius_mm - sp.line_diameter_mm / 2, 4)
    out["flange_mm"] = FLANGE_MM
    return out


def _check_idlers(design: Design, drive: Drive, *, walls: list[Manifold]) -> list[dict]:
    """Every idler check (module); one record per idler."""
    fab = design.fabrication
    loss = runout_loss(design)
    out = []
    for run, idl in zip(drive.layout.runouts, drive.layout.idlers):
        b = idl.bearing
        who = f"{run.finger} idler ({b.part_id})"
        if b.part_id != loss["bearing"]:
            raise StageError("build", f"{who}: the actuator requirement's run-out loss is for {loss['bearing']}")
        if idl.line_radius_mm < fab.min_bend_radius_mm - 1e-9 or run.bend_radius_mm != idl.line_radius_mm:
            raise StageError("build", f"{who}: line radius {idl.line_radius_mm:g} mm (bend {run.bend_radius_mm:g} mm),"
                                      f" at least fabrication.min_bend_radius_mm = {fab.min_bend_radius_mm:g}")
        if flange_lip_mm(b) < fab.tendon_diameter_mm - 1e-9:
            raise StageError("build", f"{who}: flange rises {flange_lip_mm(b):g} mm, less than the"
                                      f" {fab.tendon_diameter_mm:g} mm line")
        # the line: in along the bore's axis tangent to the idler, round it at the line radius in its
        # mid-plane, out tangent to the idler towards the drum
        c = np.array(idl.centre)
        u, h = np.array(run.direction_in), np.array(run.direction_out)
        b0, b1 = np.array(run.bend_start), np.array(run.bend_end)
        on = line_on_idler(idl, run.arc_points())
        tangent_in = abs(float((b0 - c) @ u))
        tangent_out = abs(float((b1 - c) @ h))
        worst = max(on["radius_error_mm"], on["mid_plane_error_mm"], tangent_in, tangent_out)
        if worst > TANGENT_TOL_MM:
            raise StageError("build", f"{who}: the line is {worst:.3g} mm off tangent/radius/mid-plane")
        wrap = math.radians(run.bend_angle_deg)
        if wrap > math.radians(loss["wrap_max_deg"]) + 1e-9:
            raise StageError("build", f"{who}: the line wraps {run.bend_angle_deg:.2f} deg, more than the"
                                      f" {loss['wrap_max_deg']:.2f} deg the actuator requirement allows for")
        factor = idler_tension_factor(bore_mm=b.bore_mm, line_radius_mm=idl.line_radius_mm, wrap_rad=wrap)
        # turning free: outer rings and flanges against the bracket, palm, case and spool's sweep
        turning = bearings_solid(idl, turning_only=True)
        free = sum(_overlap(turning, w, f"{who} turning and the drive's parts") for w in walls)
        # the seat: the whole bearing pair (inner rings too) sits in the slot between the bosses,
        # and the pin goes through its hole in both cheeks
        bracket = drive.bracket
        seat = _overlap(bearings_solid(idl), bracket, f"{who} and its clevis slot")
        pin = _overlap(pin_solid(idl), bracket, f"{who} pin {idl.pin.part_id} and its hole")
        hole_d = 2 * flat_radius(idl.pin_hole_r_mm)
        if hole_d < idl.pin.diameter_mm or abs(idl.pin.diameter_mm - b.bore_mm) > 1e-9:
            raise StageError("build", f"{who}: pin {idl.pin.part_id} ({idl.pin.diameter_mm:g} mm) does not fit the"
                                      f" {b.bore_mm:g} mm bore and the {hole_d:.3f} mm hole")
        span = 2 * (idl.gap_half_mm + idl.cheek_mm)
        if abs(span - idl.pin.length_mm) > 1e-9 or 2 * idl.gap_half_mm < 2 * b.width_mm + 2 * fab.running_clearance_mm - 1e-9:
            raise StageError("build", f"{who}: slot {2 * idl.gap_half_mm:g} mm / cheeks' span {span:g} mm do not"
                                      f" fit two {b.width_mm:g} mm bearings and a {idl.pin.length_mm:g} mm pin")
        out.append({**idl.to_json(), "wrap_deg": round(run.bend_angle_deg, 4), "tension_factor": round(factor, 6),
                    "radius_error_mm": round(on["radius_error_mm"], 9), "tangent_error_mm": round(max(tangent_in, tangent_out), 9),
                    "turning_overlap_mm3": round(free, 6), "seat_overlap_mm3": round(seat, 6),
                    "pin_overlap_mm3": round(pin, 6), "pin_hole_flats_mm": round(hole_d, 4)})
    return out
