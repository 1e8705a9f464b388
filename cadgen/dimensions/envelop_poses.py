"""The object set's contact poses the kinetic search holds the enveloping force margin at.

Every enveloping sample in the depth band of every object the coverage calls enveloped gives a
pose: the proximal link's first contact theta1 and the distal contact theta2 of the closing model
(:mod:`.closing`), with the distal contact's lever ratio m1 / m2 (:mod:`.hold`). The default set
gives thousands (about 5300 for the paper's object space), too many to check at every evaluation
of the kinetic search, so they are reduced per ``BIN_DEG`` band of theta1 to:

* one flex-path pose ``(theta1, theta2)`` from all the band samples: the bin's largest theta1
  with its largest theta2. The kinetic condition (:mod:`cadgen.kinetics.envelop_set`) checks the
  distal's whole flex path up to that theta2, which covers every pose of the bin with that theta1
  and more; for the other theta1 of the bin it relies on the margin varying slowly (and falling)
  with theta1 at a fixed theta2, as it does on the designs measured (about 0.0014 per degree, at
  most 0.004).
* holding poses ``(theta1, theta2, ratio)`` from the *held window* of each object: per
  ``HOLD_BIN_DEG`` band of theta2 within the theta1 bin, the sample with the largest ratio, as it
  is. The hold rule tau1 >= ratio x tau2 binds where the ratio is large against the torques'
  tau1 / tau2; the torques vary slowly over a cell while the ratio climbs fast towards the
  fingertip's end (from 4 to 20 over the samples of one theta1 bin on the paper set), so the
  cell's largest ratio is the one that binds (on the designs measured every held sample's holding
  margin is at least the reduced set's, ``tests/test_envelop_set.py``). It is rounded up (to
  0.001), the stricter way.

The held window. Holding every band sample is more than the requirement and more than a
tendon-driven finger can do: on the paper set the band bottoms of the wide rectangles are the
fingertip's end on a side face just above J2, at ratios up to 20 and theta2 at the 120 deg stop,
while tau2 must stay > 0 there at 0.85 f_envel and grows by 3 N x the J2 arm up to f_envel (the
kinetic search found no feasible design holding them all, 72000 evaluations). What the set asks
is that each object the dims stage calls enveloped keeps a band of at least
``objects.min_depth_band_mm``: so the window is the run of consecutive band samples spanning at
least that much (and, for a stated depth, containing it; for "palm", starting at the band's
bottom) whose largest ratio is the smallest. If the kinetic search holds the rule on it, the
final coverage (the snap stage's, with the hold rule) finds that object enveloped over at least
the window. With no minimum band the window is the single sample of smallest ratio. Samples whose
distal contact cannot resist the distal joint (ratio inf) are never in a window: no torques hold
them.

The simulation's closings on the set (and ``bench/envelop_force_check.py`` on every band sample)
are the check.
"""

from __future__ import annotations

import math

import numpy as np

from .coverage import Coverage, ObjectResult

BIN_DEG = 5.0
HOLD_BIN_DEG = 20.0


def held_window(obj: ObjectResult, *, min_band_mm: float, depth) -> np.ndarray:
    """Indices into ``obj.band_poses_rad`` of its held window (see the module docstring); empty
    when no window of finite ratios spans ``min_band_mm``."""
    d = np.asarray(obj.band_depths_mm, dtype=float)
    r = np.array([p[2] for p in obj.band_poses_rad], dtype=float)
    best, pick = math.inf, np.zeros(0, dtype=int)
    for i in range(len(d)):
        if depth == "palm" and i > 0:
            break
        worst = -math.inf
        for j in range(i, len(d)):
            worst = max(worst, r[j])
            if not math.isfinite(worst) or worst >= best:
                break
            stated = depth in ("free", "palm") or d[i] - 1e-9 <= float(depth) <= d[j] + 1e-9
            if d[j] - d[i] >= min_band_mm - 1e-9 and stated:
                best, pick = worst, np.arange(i, j + 1)
                break
    return pick


def envelop_poses(coverage: Coverage, *, bin_deg: float = BIN_DEG,
                  hold_bin_deg: float = HOLD_BIN_DEG) -> tuple[tuple[float, ...], ...]:
    """The reduced contact poses of the objects ``coverage`` calls enveloped (see the module
    docstring): per theta1 bin its flex-path pose (theta1, theta2) deg, rounded to 0.01 deg, theta2
    rounded up, then its holding poses (theta1, theta2, ratio) by ascending theta2; () when none."""
    poses = all_band_poses_deg(coverage)
    if not len(poses):
        return ()
    held = held_band_poses_deg(coverage)
    t1, t2 = poses[:, 0], poses[:, 1]
    h1, h2, ratio = held.T
    bins, hbins = np.floor(t1 / bin_deg), np.floor(h1 / bin_deg)
    cells = np.floor(h2 / hold_bin_deg)
    out = []
    for b in np.unique(bins):
        k = bins == b
        out.append((round(float(t1[k].max()), 2), math.ceil(float(t2[k].max()) * 100.0) / 100.0))
        for c in np.unique(cells[hbins == b]):
            m = np.flatnonzero((hbins == b) & (cells == c))
            i = m[np.argmax(ratio[m])]
            out.append((round(float(h1[i]), 2), round(float(h2[i]), 2), math.ceil(ratio[i] * 1000.0) / 1000.0))
    return tuple(out)


def _deg(rows) -> np.ndarray:
    out = np.array(rows, dtype=float).reshape(-1, 3)
    return np.column_stack([np.degrees(out[:, :2]), out[:, 2]])


def all_band_poses_deg(coverage: Coverage) -> np.ndarray:
    """(P, 3) every band sample's contact pose (deg) of the enveloped objects, unreduced, with its
    distal contact's lever ratio."""
    return _deg([p for o in coverage.objects if o.enveloped for p in o.band_poses_rad])


def held_band_poses_deg(coverage: Coverage) -> np.ndarray:
    """(H, 3) the samples of the enveloped objects' held windows, as :func:`all_band_poses_deg`."""
    rows = []
    for o in coverage.objects:
        if o.enveloped:
            pick = held_window(o, min_band_mm=coverage.min_depth_band_mm, depth=coverage.depth)
            rows += [o.band_poses_rad[i] for i in pick]
    return _deg(rows)
