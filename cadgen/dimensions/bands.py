"""Depth bands: the approach depths over which an object envelops, and the stated depth choice.

A grasp that works at one exact depth only is not one a user can rely on, so coverage is
measured by the *band*: a run of sampled depths (the object's clearance above the palm face, mm)
that all envelop, with neighbouring samples at most the sampling step apart (a failing sample,
or a gap wider than the step, ends a run). Its width is last minus first sample, so it never
overstates the true band and understates it by less than two sampling steps.

The depth choice says where the user will grasp:

* ``"free"``: anywhere; the object's band is its widest run;
* ``"palm"``: pressed against the palm; the band is the run that starts at depth 0;
* a number (mm): at that clearance; the band is the run that contains it.

An object *meets* the requirement when its band is at least ``min_band_mm`` wide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EPS_MM = 1e-9


def describe_depth(depth) -> str:
    """The depth choice in words, for the report and the CLI."""
    if depth == "free":
        return "free (anywhere from the palm to the fingertips)"
    if depth == "palm":
        return "pressed against the palm"
    return f"{float(depth):g} mm above the palm"


@dataclass(frozen=True)
class Runs:
    """Every run of enveloping samples, flat: arrays (R,) of entry, first and last depth (mm)."""

    entry: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def of(self, entry: int) -> list[tuple[float, float]]:
        """The runs of one entry, lowest first."""
        k = np.flatnonzero(self.entry == entry)
        return [(float(self.lo[i]), float(self.hi[i])) for i in k]


def depth_runs(entry, depth_mm, success, *, step_mm: float) -> Runs:
    """The runs of successful samples (see the module docstring) of cases (entry, depth, ok)."""
    entry, depth_mm, success = (np.asarray(a) for a in (entry, depth_mm, success))
    order = np.lexsort((depth_mm, entry))
    e, d, ok = entry[order], depth_mm[order], success[order].astype(bool)
    cont = ok[1:] & ok[:-1] & (e[1:] == e[:-1]) & (np.diff(d) <= step_mm + _EPS_MM)
    start = ok & ~np.concatenate([[False], cont])
    end = ok & ~np.concatenate([cont, [False]])
    return Runs(e[start], d[start], d[end])


def chosen_bands(runs: Runs, n_entries: int, depth) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (n_entries,) of each entry's band under the depth choice (nan: none)."""
    lo, hi = np.full(n_entries, np.nan), np.full(n_entries, np.nan)
    width = runs.hi - runs.lo
    if depth == "free":
        eligible = np.ones(len(width), dtype=bool)
    elif depth == "palm":
        eligible = runs.lo <= _EPS_MM
    else:
        eligible = (runs.lo - _EPS_MM <= float(depth)) & (float(depth) <= runs.hi + _EPS_MM)
    # Widest eligible run per entry (runs are sorted by entry, then depth: the lowest wins ties).
    best = np.full(n_entries, -1.0)
    for i in np.flatnonzero(eligible):
        k = runs.entry[i]
        if width[i] > best[k]:
            best[k], lo[k], hi[k] = width[i], runs.lo[i], runs.hi[i]
    return lo, hi


def band_widths(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Band widths (mm), -1 where an entry has no band."""
    return np.where(np.isnan(lo), -1.0, hi - lo)
