"""The user's robot limits (``[robot]``) as functions of the six link dimensions.

The dims search knows only the bar model (each link its centre segment grown by half its
thickness, the palm the segment between the proximal joints), so it bounds:

* ``open_width_mm``: overall width of the open fingers along the palm (both fingers at the open
  pose, distal links parallel);
* ``length_mm``: from the mounting face (the bottom of the palm's base, ``PALM_BASE_DEPTH_MM``
  below the palm bar) to the highest fingertip point over the parallel stroke (the tip rises
  until the proximal link is upright or the fingers meet);
* ``mass_g``: the printed bars, palm + two proximal + two distal links, each its bar area times
  ``fabrication.link_width_mm``, plus the palm's base as a solid block (L0 + w0) x
  ``PALM_BASE_DEPTH_MM`` x link width, at ``fabrication.density_g_per_cm3``.

The built parts carry bosses, bearings and screws the bar model does not, so the build stage
measures the same three sizes on the assembly's meshes (:mod:`cadgen.geometry.sizes`) and
refuses a design that breaks a limit there. All three grow with every dimension, so the lower
bounds of the search give the smallest reachable value: a limit below it cannot be met.
"""

from __future__ import annotations

import numpy as np

from ..design import DIMENSION_PARAMS, Design
from ..errors import CadgenError
from ..geometry.layout import PALM_BASE_DEPTH_MM
from .coverage import open_theta1

LIMIT_FIELDS = {"open_width_mm": "max_open_width_mm", "length_mm": "max_length_mm", "mass_g": "max_mass_g"}


def estimated_sizes(design: Design, X) -> dict[str, np.ndarray]:
    """Bar-model open width (mm), length from the mounting face (mm) and printed mass (g) of
    dimension rows X (N, 6) in DIMENSION_PARAMS order."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    L0, w0, L1, w1, L2, w2 = (X[:, i] for i in range(6))
    theta = open_theta1(design)
    j2x = L0 / 2 + L1 * np.cos(theta)
    width = 2 * np.maximum(np.maximum(L0 / 2, j2x) + np.maximum(w0, w1) / 2, j2x + np.maximum(w1, w2) / 2)
    cos_meet = np.clip((np.maximum(w1, w2) / 2 - L0 / 2) / L1, -1.0, 1.0)
    top = np.maximum(np.sin(np.clip(np.arccos(cos_meet), theta, np.pi / 2)), np.sin(theta))
    length = PALM_BASE_DEPTH_MM + w0 / 2 + L1 * top + L2 + w2 / 2
    fab = design.fabrication
    area = L0 * w0 + 2 * (L1 * w1 + L2 * w2) + (L0 + w0) * PALM_BASE_DEPTH_MM
    mass = area * fab.link_width_mm * fab.density_g_per_cm3 / 1000.0
    return {"open_width_mm": width, "length_mm": length, "mass_g": mass}


def _limits(design: Design) -> dict[str, float]:
    r = design.robot
    return {k: getattr(r, f) for k, f in LIMIT_FIELDS.items() if getattr(r, f) > 0}


def limits_violation(design: Design, X) -> np.ndarray:
    """(N,) how far (mm or g, summed) each row's estimates exceed the robot limits (0 = within)."""
    X = np.atleast_2d(X)
    limits = _limits(design)
    v = np.zeros(len(X))
    if not limits:
        return v
    sizes = estimated_sizes(design, X)
    for key, limit in limits.items():
        v += np.maximum(sizes[key] - limit, 0.0)
    return v


def check_limits_reachable(design: Design, lower) -> None:
    """Raise one CadgenError line for a robot limit no design within the bounds can meet."""
    sizes = estimated_sizes(design, lower)
    for key, limit in _limits(design).items():
        smallest = float(sizes[key][0])
        if smallest > limit:
            unit = "g" if key == "mass_g" else "mm"
            raise CadgenError(
                f"{design.source}: robot.{LIMIT_FIELDS[key]} = {limit:g}: no design within the bounds can "
                f"meet it (the smallest {key.rsplit('_', 1)[0].replace('_', ' ')} is {smallest:.1f} {unit}, at "
                + ", ".join(f"{n} = {v:g}" for n, v in zip(DIMENSION_PARAMS, np.ravel(lower)))
                + "); raise the limit or lower the [bounds]")
