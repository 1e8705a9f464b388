"""The robot-limit sizes measured on the built assembly's meshes (palm frame, mm and g).

* ``open_width_mm``: x extent of every placed part (both fingers, joint hardware) at the open pose;
* ``length_mm``: from the palm's lowest point (its back face, the mounting face) to the highest
  point of any part over the parallel stroke, sampled at ``STROKE_SAMPLES`` proximal angles from
  the open pose to upright (poses past the fingers meeting are skipped);
* ``mass_g``: the printed parts' volume times their quantity at ``fabrication.density_g_per_cm3``.

These are what :mod:`cadgen.dimensions.limits` estimates with the bar model for the search.
"""

from __future__ import annotations

import math

import numpy as np

from ..design import Design
from ..kinetics.travel import open_pose
from .assembly import Assembly, placed

STROKE_SAMPLES = 7


def _bounds(solids) -> np.ndarray:
    """(xmin, ymin, zmin, xmax, ymax, zmax) over the solids."""
    boxes = np.array([s.bounding_box() for _name, s in solids])
    return np.concatenate([boxes[:, :3].min(axis=0), boxes[:, 3:].max(axis=0)])


def measured_sizes(design: Design, assembly: Assembly) -> dict[str, float]:
    """Open width, length from the mounting face and printed mass of the built gripper."""
    theta1, theta2 = open_pose(design.model)
    box = _bounds(placed(design, assembly, theta1, theta2))
    width = float(box[3] - box[0])
    palm = next(p.solid for p in assembly.printed if p.name == "palm")
    face = float(palm.bounding_box()[1])
    top = float(box[4])
    d = design.dimensions
    reach = max(d.proximal_thickness_mm, d.distal_thickness_mm) / 2
    for t1 in np.linspace(theta1, math.pi / 2, STROKE_SAMPLES)[1:]:
        if d.palm_length_mm / 2 + d.proximal_length_mm * math.cos(t1) < reach:
            break  # the fingers have met: the parallel stroke ends before this pose
        # Parallel pose: the distal link stays upright (absolute angle 90 deg).
        top = max(top, float(_bounds(placed(design, assembly, t1, math.pi / 2 - t1, with_hardware=False))[4]))
    mass = sum(p.solid.volume() * p.quantity for p in assembly.printed) / 1000.0 * design.fabrication.density_g_per_cm3
    return {"open_width_mm": round(width, 3), "length_mm": round(top - face, 3), "mass_g": round(mass, 3)}
