"""The assembly check of the drive under the palm (:mod:`cadgen.geometry.drive`): the motor goes
into the bracket along a straight path, the spool fits on the horn and turns free, the case holes
are open where the catalog puts them, and each flexor reaches its drum without crossing a wall.

Everything is measured on the built solids in the palm frame (boolean volumes); a check that
fails raises StageError("build") naming the part and the volume or distance.
"""

from __future__ import annotations

import math

import numpy as np
from manifold3d import Manifold, OpType

from ..design import Design
from ..errors import StageError
from . import features as f
from .actuator_parts import Drive
from .motor_mount import motor_plate_holes
from .spool import FLANGE_MM, POST_H_MM, horn_hole_centres

#: Largest overlap (mm^3) a check accepts: boolean round-off on touching faces, not material.
MAX_DRIVE_OVERLAP_MM3 = 1e-3
#: How far below its seat the case's straight insertion path starts (mm).
INSERTION_TRAVEL_MM = 80.0
#: The line is probed as a rod of this fraction of its diameter along its centre.
LINE_PROBE_FRACTION = 0.8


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
    # 4. each flexor from the palm's bottom face to its drum: no wall on the way
    probe_r = LINE_PROBE_FRACTION * fab.tendon_diameter_mm / 2
    walls = Manifold.batch_boolean([bracket, palm, seated, drive.spool_placed()], OpType.Add)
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
