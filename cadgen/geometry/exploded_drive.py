"""The drive's assembly picture: the motor bracket under the palm with each flexor idler exploded
along its pin (bearings, then the pin, in the order they go in), the spool on the horn, the motor
drawn below its seat on its insertion path, and both flexors from the palm to their drums (PNG,
deterministic)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from manifold3d import Manifold, OpType

from ..design import Design
from . import features as f
from .assembly import Assembly
from .drive_check import case_solid
from .idler import bearings_solid, pin_solid
from .render import COLOURS, METAL, draw

#: How far along its pin each idler's bearings and its pin are drawn out (mm).
BEARING_OUT_MM, PIN_OUT_MM = 14.0, 30.0
#: How far below its seat the motor is drawn (mm).
MOTOR_DOWN_MM = 30.0
LINE_RGB = (0.2, 0.6, 0.3)


def _plot(solid: Manifold) -> Manifold:
    """Palm frame -> plot frame (x, -z, y): the approach direction y drawn upwards."""
    return solid.transform([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


def render_exploded_drive(design: Design, assembly: Assembly, path: Path) -> None:
    """The picture of the module (nothing is drawn without a drive)."""
    drive = assembly.drive
    if drive is None:
        return
    lay = drive.layout
    items = [(drive.bracket, COLOURS["motor_bracket"], "motor_bracket"),
             (drive.spool_placed(), COLOURS["spool"], "spool"),
             (case_solid(drive).translate((0.0, -MOTOR_DOWN_MM, 0.0)), COLOURS["actuator"],
              f"{drive.parts.choice.actuator.part_id} (slides up into the bracket)")]
    for idler in lay.idlers:
        axis = np.array(idler.z_dir)
        items.append((bearings_solid(idler).translate(tuple(axis * BEARING_OUT_MM)), METAL,
                      f"{idler.finger} idler: 2 x {idler.bearing.part_id}"))
        items.append((pin_solid(idler).translate(tuple(axis * PIN_OUT_MM)), METAL, f"{idler.pin.part_id}"))
    for run in lay.runouts:
        pts = run.path_points()
        rods = [f.capsule(a, b, 0.35) for a, b in zip(pts, pts[1:]) if np.linalg.norm(b - a) > 1e-6]
        items.append((Manifold.batch_boolean(rods, OpType.Add), LINE_RGB, f"{run.finger} flexor ({run.drum} drum)"))
    placed = [(_plot(s), rgb, label) for s, rgb, label in items]
    notes = []
    for solid, _rgb, label in placed[:len(placed) - len(lay.runouts)]:
        box = solid.bounding_box()
        notes.append(((box[3] + 1.0, (box[1] + box[4]) / 2, box[5] + 1.0), label))
    for run, (_s, _rgb, label) in zip(lay.runouts, placed[len(placed) - len(lay.runouts):]):
        x, y, z = (np.array(run.bend_end) + np.array(run.tangent)) / 2
        notes.append(((float(x), float(-z), float(y) + 1.0), label))  # the plot frame of _plot
    draw([(s, rgb) for s, rgb, _ in placed], f"{design.name}: the drive, idlers drawn out along their pins",
         path, elev=14.0, azim=25.0, labels=("x (mm)", "-z (mm)", "y, approach (mm)"), size=(10.0, 8.0),
         notes=notes)
