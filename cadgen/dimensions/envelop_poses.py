"""The object set's contact poses the kinetic search holds the enveloping force margin at.

Every enveloping sample in the depth band of every object the coverage calls enveloped gives a
pose: the proximal link's first contact theta1 and the distal contact theta2 of the closing model
(:mod:`.closing`), with the distal contact's lever ratio m1 / m2 (:mod:`.hold`). The default set
gives thousands (about 5300 for the paper's object space), too many to check at every evaluation
of the kinetic search, so they are reduced per ``BIN_DEG`` band of theta1 to:

* one flex-path pose ``(theta1, theta2)``: the band's largest theta1 with its largest theta2. The
  kinetic condition (:mod:`cadgen.kinetics.envelop_set`) checks the distal's whole flex path up to
  that theta2, which covers every pose of the band with that theta1 and more; for the other
  theta1 of the band it relies on the margin varying slowly (and falling) with theta1 at a fixed
  theta2, as it does on the designs measured (about 0.0014 per degree, at most 0.004).
* holding poses ``(theta1, theta2, ratio)``: per ``HOLD_BIN_DEG`` band of theta2 within it, the
  sample with the largest ratio, as it is (its path is checked too). The hold rule
  tau1 >= ratio x tau2 binds where the ratio is large against the torques' tau1 / tau2; the torques
  vary slowly over a cell while the ratio climbs fast towards the fingertip's end (from 4 to 20
  over the band of one theta1 on the paper set), so the cell's largest ratio is the one that binds
  (on the designs measured: every band sample's holding margin is at least the reduced set's,
  ``tests/test_envelop_set.py``). A cell's largest ratio is rounded up (to 0.001), the stricter way.
  Samples whose distal contact cannot resist the distal joint (ratio inf) are left out: no torques
  hold them, and the final coverage (the snap stage's, with the hold rule) refuses them.

The simulation's closings on the set (and ``bench/envelop_force_check.py`` on every band sample)
are the check.
"""

from __future__ import annotations

import math

import numpy as np

from .coverage import Coverage

BIN_DEG = 5.0
HOLD_BIN_DEG = 20.0


def envelop_poses(coverage: Coverage, *, bin_deg: float = BIN_DEG,
                  hold_bin_deg: float = HOLD_BIN_DEG) -> tuple[tuple[float, ...], ...]:
    """The reduced contact poses of the objects ``coverage`` calls enveloped (see the module
    docstring): per theta1 bin its flex-path pose (theta1, theta2) deg, rounded to 0.01 deg, theta2
    rounded up, then its holding poses (theta1, theta2, ratio) by ascending theta2; () when none."""
    poses = all_band_poses_deg(coverage)
    if not len(poses):
        return ()
    t1, t2, ratio = poses.T
    bins = np.floor(t1 / bin_deg)
    cells = np.floor(t2 / hold_bin_deg)
    out = []
    for b in np.unique(bins):
        k = bins == b
        out.append((round(float(t1[k].max()), 2), math.ceil(float(t2[k].max()) * 100.0) / 100.0))
        for c in np.unique(cells[k]):
            m = np.flatnonzero(k & (cells == c) & np.isfinite(ratio))
            if len(m):
                i = m[np.argmax(ratio[m])]
                out.append((round(float(t1[i]), 2), round(float(t2[i]), 2), math.ceil(ratio[i] * 1000.0) / 1000.0))
    return tuple(out)


def all_band_poses_deg(coverage: Coverage) -> np.ndarray:
    """(P, 3) every band sample's contact pose (deg) of the enveloped objects, unreduced, with its
    distal contact's lever ratio."""
    poses = [p for o in coverage.objects if o.enveloped for p in o.band_poses_rad]
    out = np.array(poses, dtype=float).reshape(-1, 3)
    return np.column_stack([np.degrees(out[:, :2]), out[:, 2]])
