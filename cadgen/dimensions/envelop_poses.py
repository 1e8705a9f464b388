"""The object set's contact poses the kinetic search holds the enveloping force margin at.

Every enveloping sample in the depth band of every object the coverage calls enveloped gives a
pose: the proximal link's first contact theta1 and the distal contact theta2 of the closing model
(:mod:`.closing`). The default set gives thousands (about 5600 for the paper's object space), too
many to check at every evaluation of the kinetic search, so they are reduced to one pose per
``BIN_DEG`` band of theta1: the band's largest theta1 with its largest theta2. The kinetic
condition (:mod:`cadgen.kinetics.envelop_set`) then checks the distal's whole flex path up to
that theta2, which covers every pose of the band with that theta1 and more; for the other theta1
of the band it relies on the margin varying slowly (and falling) with theta1 at a fixed theta2,
as it does on the designs measured (about 0.0014 per degree, at most 0.004). The simulation's
closings on the set (and ``bench/envelop_force_check.py`` on every band sample) are the check.
"""

from __future__ import annotations

import math

import numpy as np

from .coverage import Coverage

BIN_DEG = 5.0


def envelop_poses(coverage: Coverage, *, bin_deg: float = BIN_DEG) -> tuple[tuple[float, float], ...]:
    """The reduced contact poses ((theta1, theta2) deg, ascending theta1, rounded to 0.01 deg, theta2
    rounded up) of the objects ``coverage`` calls enveloped; () when none is."""
    poses = [p for o in coverage.objects if o.enveloped for p in o.band_poses_rad]
    if not poses:
        return ()
    t1, t2 = np.degrees(np.array(poses, dtype=float)).T
    bins = np.floor(t1 / bin_deg)
    out = []
    for b in np.unique(bins):
        k = bins == b
        out.append((round(float(t1[k].max()), 2), math.ceil(float(t2[k].max()) * 100.0) / 100.0))
    return tuple(out)


def all_band_poses_deg(coverage: Coverage) -> np.ndarray:
    """(P, 2) every band sample's contact pose (deg) of the enveloped objects, unreduced."""
    poses = [p for o in coverage.objects if o.enveloped for p in o.band_poses_rad]
    return np.degrees(np.array(poses, dtype=float).reshape(-1, 2))
