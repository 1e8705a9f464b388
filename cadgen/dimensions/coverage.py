"""Which objects a design envelops: the closing simulation with the free approach depth.

The approach depth is not in the paper, so it is searched over the whole range from touching
the palm's inner face (object's lowest point at y = w0 / 2) to just inside the open fingertips
(lowest point level with the top of the open distal bars, y = L1 sin(theta_open) + L2 + w2 / 2):
``DEPTH_COARSE`` even depths for every object, then, for the objects not yet enveloped, depths
at most ``DEPTH_TOL_MM`` apart (minus the depths that provably fail), so every success window
at least that wide is found. An object is enveloped if any depth gives an enveloping grasp; the
reported depth range is the object's clearance above the palm face (mm, 0 = touching the palm)
over the successful samples. Everything is batched over objects x depths.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..design import Design
from .closing import (ENVELOPED, LIFTS_OFF, MIN_THETA1_RAD, OUTCOMES, Polys, bar_overlap_intervals, close,
                      close_score, penetration, pose_bars)
from .objects import POLYGON, Profile
from .bands import band_widths, chosen_bands, depth_runs
from .hold import hold_check
from .shapes import profile_polygon, right_half, swept_pattern

DEPTH_COARSE = 24  # first pass: evenly spaced depths per object
DEPTH_TOL_MM = 0.5  # second pass: depth spacing; every success window this wide is found


@dataclass(frozen=True)
class _Group:
    """Profiles of one shape, stacked: which entries they are, polygons, sweep pattern."""

    entries: np.ndarray
    vx: np.ndarray  # (K, M) vertices about the centre, mm
    vy: np.ndarray
    polys: Polys
    below: np.ndarray  # how far each profile reaches below its centre (mm)
    sweep_index: np.ndarray  # (K, Ms) per-entry sweep pattern (:func:`.shapes.swept_pattern`)
    sweep_down: np.ndarray


@dataclass(frozen=True)
class PreparedObjects:
    """An object set ready for repeated evaluation (the optimizer reuses it for every design)."""

    profiles: tuple[Profile, ...]
    both_approaches: bool
    entries: tuple[Profile, ...]  # profiles, then (with both approaches) the turned ones
    groups: tuple[_Group, ...]
    weights: np.ndarray


def prepare(profiles, *, both_approaches: bool = False) -> PreparedObjects:
    """Stack an object set by shape. With both_approaches each object is also tried turned by
    90 deg (approached along its width) and counts as enveloped if either approach works."""
    profiles = tuple(profiles)
    entries = profiles + tuple(p.turned() for p in profiles) if both_approaches else profiles
    groups = []
    # One batch per shape: a circle is one vertex, a rectangle's right half four, so padding
    # circles to four would quadruple their work. Ellipses of different sizes share a vertex
    # count; padding repeats a vertex, and the zero-length edges it makes are ignored.
    for shape in ("circle", "rectangle", "ellipse", POLYGON):
        idx = [i for i, p in enumerate(entries) if p.shape == shape]
        if not idx:
            continue
        polys = [right_half(*profile_polygon(entries[i])) for i in idx]
        patterns = [swept_pattern(v) for v, _ in polys]
        m = max(len(v) for v, _ in polys)
        ms = max(len(i) for i, _ in patterns)
        pad = lambda a, n: np.concatenate([a, np.repeat(a[-1:], n - len(a), axis=0)])  # noqa: E731
        verts = np.stack([pad(v, m) for v, _ in polys])
        rho = np.array([r for _, r in polys])
        index = np.stack([pad(i, ms) for i, _ in patterns])
        down = np.stack([pad(d, ms) for _, d in patterns])
        vx, vy = verts[..., 0], verts[..., 1]
        groups.append(_Group(np.array(idx), vx, vy, Polys.make(vx, vy, rho), -vy.min(axis=1) + rho,
                             index, down))
    weights = np.array([p.weight for p in profiles], dtype=float)
    return PreparedObjects(profiles, both_approaches, entries, tuple(groups), weights)


@dataclass(frozen=True)
class Cases:
    """Every simulated (entry, depth) case, flat: arrays (n,). depth_mm is the object's
    clearance above the palm face; the rest as in :class:`.closing.Closing`."""

    entry: np.ndarray
    depth_mm: np.ndarray
    outcome: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    prox: np.ndarray
    dist: np.ndarray
    score: np.ndarray
    lever_ratio: np.ndarray

    def held(self, hold) -> "Cases":
        """These cases with the hold condition (:mod:`.hold`) applied to the enveloping ones:
        ``hold(theta1, theta2, lever_ratio)`` -> margin; a case with a negative margin becomes
        LIFTS_OFF and its score the margin."""
        k = np.flatnonzero(self.score >= 0)
        if not len(k):
            return self
        m = np.asarray(hold(self.theta1[k], self.theta2[k], self.lever_ratio[k]), dtype=float)
        outcome, score = self.outcome.copy(), self.score.copy()
        score[k] = np.minimum(score[k], m)
        outcome[k[m < 0]] = LIFTS_OFF
        return dataclasses.replace(self, outcome=outcome, score=score)


@dataclass(frozen=True)
class _Setup:
    """One shape group's per-design data: depth range of the object centres (mm), the objects
    swept down by L2, and the exact overlap intervals with the open fingers and with the fingers
    in the parallel pose at theta1 = 45 deg."""

    c_min: np.ndarray
    c_max: np.ndarray
    swept: Polys
    open_bars: list
    gate_bars: list


def _setup(dims, theta_open: float, g: _Group) -> _Setup:
    L0, w0, L1, w1, L2, w2 = (float(v) for v in dims)
    top = L1 * math.sin(theta_open) + L2 + w2 / 2
    gate = max(float(MIN_THETA1_RAD), float(theta_open))
    c_min = w0 / 2 + g.below
    c_max = np.maximum(top + g.below, c_min)
    p = g.polys
    swept = Polys.make(np.take_along_axis(g.vx, g.sweep_index, 1),
                       np.take_along_axis(g.vy, g.sweep_index, 1) - L2 * g.sweep_down, p.rho[:, 0])
    intervals = bar_overlap_intervals(pose_bars(dims, theta_open) + pose_bars(dims, gate), p)
    return _Setup(c_min, c_max, swept, intervals[:2], intervals[2:])


def _dense_cases(s: _Setup, todo, tol_mm: float):
    """Pass 2 cases of the entries todo (group rows): (rows (n,), depth index (n,), centres
    (n, 1)), depths at most tol_mm apart over the whole range minus those that provably fail
    (see simulate_entries)."""
    span = s.c_max[todo] - s.c_min[todo]
    count = int(math.ceil(float(span.max()) / tol_mm)) + 1
    centers = _depths(s.c_min[todo], s.c_max[todo], max(count, 2))
    # Blocked where the object's centre is strictly inside an overlap interval (exactly where
    # its penetration into that bar is positive).
    blocked = np.zeros(centers.shape, dtype=bool)
    for lo, hi in s.open_bars + s.gate_bars:
        blocked |= (centers > lo[todo, None]) & (centers < hi[todo, None])
    k, j = np.nonzero(~blocked)
    return todo[k], j, centers[k, j][:, None]


def simulate_entries(dims, theta_open: float, prepared: PreparedObjects, *,
                     coarse: int = DEPTH_COARSE, tol_mm: float = DEPTH_TOL_MM,
                     dense_all: bool = False, lever_ratio: bool = True) -> Cases:
    """Close on every entry over its depth range, from touching the palm (lowest point at
    y = w0 / 2) to the lowest point level with the top of the open fingertips.

    Pass 1: ``coarse`` even depths for every entry. Pass 2, for the entries pass 1 did not
    envelop (every entry with dense_all): depths at most tol_mm apart over the whole range, so
    every success window at least tol_mm wide holds a sample. Pass 2 skips, exactly, the depths
    that cannot succeed: those where the object overlaps the open fingers (too large to fit) or
    the fingers in the parallel pose at theta1 = 45 deg (the first contact then comes before
    45 deg: theta1 < 45 deg, or fingertip grasp, or too small). Without ``lever_ratio`` the
    cases' lever ratios are nan (not computed: see :func:`.closing.close`).
    """
    parts = []
    for g in prepared.groups:
        s = _setup(dims, theta_open, g)
        p = g.polys
        centers = _depths(s.c_min, s.c_max, coarse)
        res = close(dims, theta_open, p, s.swept, centers, penetration(s.open_bars, centers),
                    lever_ratio=lever_ratio)
        rows = np.repeat(np.arange(len(g.entries)), coarse)
        parts.append((g.entries[rows], (centers - s.c_min[:, None]).ravel(), res))
        todo = np.arange(len(g.entries)) if dense_all else np.flatnonzero(~np.any(res.score >= 0, axis=1))
        if not len(todo):
            continue
        rows, _, cy = _dense_cases(s, todo, tol_mm)
        if not len(rows):
            continue
        res = close(dims, theta_open, p.take(rows), s.swept.take(rows), cy, np.zeros(cy.shape),
                    lever_ratio=lever_ratio)
        parts.append((g.entries[rows], cy[:, 0] - s.c_min[rows], res))
    return Cases(np.concatenate([e for e, _, _ in parts]), np.concatenate([d for _, d, _ in parts]),
                 *(np.concatenate([getattr(r, f).ravel() for _, _, r in parts])
                   for f in ("outcome", "theta1", "theta2", "proximal_contact", "distal_contact", "score")),
                 np.concatenate([np.full(r.score.size, np.nan) if r.lever_ratio is None else r.lever_ratio.ravel()
                                 for _, _, r in parts]))


def best_scores(dims, theta_open: float, prepared: PreparedObjects, *,
                coarse: int = DEPTH_COARSE, tol_mm: float = DEPTH_TOL_MM) -> np.ndarray:
    """(entries,) each entry's best score over exactly the cases :func:`simulate_entries` runs
    (not dense_all), without recording them: the optimizer's fast path.

    Pass 2's cases are packed one entry a row (short rows padded with repeats of their first
    case, which cannot change a maximum), so the polygons broadcast along the row instead of
    being copied for every case.
    """
    best = np.full(len(prepared.entries), -np.inf)
    for g in prepared.groups:
        s = _setup(dims, theta_open, g)
        p = g.polys
        centers = _depths(s.c_min, s.c_max, coarse)
        sc = close_score(dims, theta_open, p, s.swept, centers, penetration(s.open_bars, centers))
        b = sc.max(axis=1)
        todo = np.flatnonzero(~np.any(sc >= 0, axis=1))
        if len(todo):
            rows, _, cy = _dense_cases(s, todo, tol_mm)
            if len(rows):
                todo, grid = _pack(rows, cy[:, 0])
                sc = close_score(dims, theta_open, p.take(todo), s.swept.take(todo), grid,
                                 np.zeros(grid.shape))
                b[todo] = np.maximum(b[todo], sc.max(axis=1))
        best[g.entries] = b
    return best


def _pack(rows, values):
    """(distinct rows (T,), values (T, n)): values grouped by their row (rows sorted), one row
    each, short rows padded with repeats of their first value."""
    starts = np.flatnonzero(np.concatenate([[True], rows[1:] != rows[:-1]]))
    counts = np.diff(np.append(starts, len(rows)))
    grid = np.repeat(values[starts][:, None], counts.max(), axis=1)
    grid[np.repeat(np.arange(len(starts)), counts), np.arange(len(rows)) - np.repeat(starts, counts)] = values
    return rows[starts], grid


def _depths(lo, hi, count):
    """(K, count) evenly spaced depths between per-entry bounds lo, hi (K,)."""
    return lo[:, None] + np.linspace(0.0, 1.0, count) * (hi - lo)[:, None]


@dataclass(frozen=True)
class ObjectResult:
    """One object's result at its best approach (angles in rad, depths in mm above the palm).

    ``enveloped`` means the object meets the requirement: a depth band (:mod:`.bands`) of at
    least the set's minimum width under the depth choice; ``envelops_somewhere`` that some
    sampled depth envelops at all. The angles and outcome are those of the band's middle sample
    (of the best case when the object does not envelop)."""

    profile: Profile
    enveloped: bool
    outcome: str
    approach: str  # "height" or "width"
    theta1_rad: float
    theta2_rad: float
    proximal_contact: bool
    distal_contact: bool
    depth_range_mm: tuple[float, float] | None
    margin: float
    envelops_somewhere: bool = False
    depth_band_mm: tuple[float, float] | None = None
    depth_bands_mm: tuple[tuple[float, float], ...] = ()
    #: (theta1, theta2, lever ratio) of every enveloping sample in the band: first proximal
    #: contact and distal contact (rad), the distal contact's m1 / m2 (:mod:`.hold`); what the
    #: kinetic search's force margin and hold rule are held at (not in the JSON).
    band_poses_rad: tuple[tuple[float, float, float], ...] = ()
    #: The depth (mm) of each of those samples, ascending.
    band_depths_mm: tuple[float, ...] = ()

    @property
    def band_width_mm(self) -> float:
        return 0.0 if self.depth_band_mm is None else self.depth_band_mm[1] - self.depth_band_mm[0]

    def to_json(self) -> dict:
        p = self.profile
        r4 = lambda pair: [round(v, 4) for v in pair]  # noqa: E731
        shape = {"vertices_mm": [r4(v) for v in p.vertices]} if p.vertices else {}
        return {**shape,
            "name": p.name, "shape": p.shape, "width_mm": round(p.width_mm, 4),
            "height_mm": round(p.height_mm, 4), "source": p.source,
            "weight": p.weight, "enveloped": self.enveloped, "outcome": self.outcome,
            "approach": self.approach,
            "theta1_deg": round(math.degrees(self.theta1_rad), 4),
            "theta2_deg": round(math.degrees(self.theta2_rad), 4),
            "proximal_contact": self.proximal_contact, "distal_contact": self.distal_contact,
            "depth_range_mm": None if self.depth_range_mm is None else r4(self.depth_range_mm),
            "envelops_somewhere": self.envelops_somewhere,
            "depth_band_mm": None if self.depth_band_mm is None else r4(self.depth_band_mm),
            "depth_band_width_mm": round(self.band_width_mm, 4),
            "depth_bands_mm": [r4(b) for b in self.depth_bands_mm],
            "margin": round(self.margin, 6),
        }


@dataclass(frozen=True)
class Coverage:
    """A design's coverage of an object set.

    ``weighted_failures`` is the paper's objective (weighted count of objects not enveloped);
    ``margin_term`` (always < 1) adds how far the failures are from success, so that
    ``objective = weighted_failures + margin_term`` has a slope but never reorders counts.
    ``depth`` and ``min_depth_band_mm`` are the requirement the objects were held to.
    """

    objects: tuple[ObjectResult, ...]
    enveloped: int
    total: int
    enveloped_weight: float
    total_weight: float
    weighted_failures: float
    margin_term: float
    depth: str | float = "free"
    min_depth_band_mm: float = 0.0

    @property
    def objective(self) -> float:
        return self.weighted_failures + self.margin_term

    def to_json(self) -> dict:
        return {
            "enveloped": self.enveloped, "total": self.total,
            "weighted_failures": self.weighted_failures,
            "enveloped_weight": self.enveloped_weight, "total_weight": self.total_weight,
            "margin_term": round(self.margin_term, 9), "objective": round(self.objective, 9),
            "depth": self.depth, "min_depth_band_mm": self.min_depth_band_mm,
            "band_too_short": [o.profile.name for o in self.objects
                               if o.envelops_somewhere and not o.enveloped],
            "not_enveloped": [o.profile.name for o in self.objects if not o.envelops_somewhere],
            "objects": [o.to_json() for o in self.objects],
        }


def open_theta1(design: Design) -> float:
    """The open pose's proximal angle (rad): the first fingertip pose of the kinetic model."""
    return math.radians(design.model.fingertip_theta1_deg[0])


def best_approach(sim: Cases, n_objects: int, both: bool):
    """Best approach per object: (entry index (n,), enveloped (n,), margin (n,) in [0, 2]),
    from each entry's best score over its cases."""
    best = np.full(2 * n_objects if both else n_objects, -np.inf)
    np.maximum.at(best, sim.entry, sim.score)
    return _approach(best, n_objects, both)


def _approach(best, n_objects: int, both: bool):
    """:func:`best_approach` from each entry's best score."""
    ok = best >= 0
    margin = np.clip(-best, 0.0, 2.0)
    entry = np.arange(n_objects)
    if both:
        turned = best[n_objects:] > best[:n_objects]
        entry = np.where(turned, entry + n_objects, entry)
    return entry, ok[entry], margin[entry]


def _margin_term(weights, margin) -> float:
    """sum(w * margin) / (2 (sum w + 1)): below 1, so it never reorders the weighted count."""
    return float(np.sum(weights * margin) / (2.0 * (weights.sum() + 1.0)))


def _band_approach(sim: Cases, n_objects: int, both: bool, depth, min_band_mm: float, step_mm: float):
    """Per object under a band requirement: (entry (n,), meets (n,), margin (n,) in [0, 2],
    runs, band lo, band hi (per entry)). An object meeting the requirement has margin 0; one
    whose band is too short (or not at the stated depth) margin in (0, 1], by the missing
    width; one that never envelops 1 plus its best score's distance, clipped to 2. The approach
    kept is the one that meets the requirement with the widest band, else the best score."""
    n_entries = 2 * n_objects if both else n_objects
    ok = sim.score >= 0
    runs = depth_runs(sim.entry, sim.depth_mm, ok, step_mm=step_mm)
    lo, hi = chosen_bands(runs, n_entries, depth)
    width = band_widths(lo, hi)
    best = np.full(n_entries, -np.inf)
    np.maximum.at(best, sim.entry, sim.score)
    if depth == "free" and min_band_mm <= 0:
        # The paper's count: enveloped at any sampled depth; margins as the fast path's.
        entry, meets, margin = _approach(best, n_objects, both)
        return entry, meets, margin, runs, lo, hi
    somewhere = best >= 0
    meets = width >= min_band_mm - 1e-9
    need = max(min_band_mm, step_mm)
    margin = np.where(meets, 0.0, np.where(somewhere, np.clip((need - np.maximum(width, 0.0)) / need, 1e-3, 1.0),
                                           1.0 + np.clip(-best, 0.0, 1.0)))
    entry = np.arange(n_objects)
    if both:
        # Lexicographic: meets, then band width, then score (smaller margin is better).
        key = np.stack([meets, np.maximum(width, -1.0), -margin, best], axis=1)
        a, b = key[:n_objects], key[n_objects:]
        turned = np.zeros(n_objects, dtype=bool)
        decided = np.zeros(n_objects, dtype=bool)
        for col in range(key.shape[1]):
            turned |= ~decided & (b[:, col] > a[:, col])
            decided |= a[:, col] != b[:, col]
        entry = np.where(turned, entry + n_objects, entry)
    return entry, meets[entry], margin[entry], runs, lo, hi


def band_score(dims, theta_open: float, prepared: PreparedObjects, *, depth, min_band_mm: float,
               tol_mm: float = DEPTH_TOL_MM):
    """(weighted_failures, margin_term) under a depth band requirement: every entry gets the
    dense depth pass (spacing tol_mm) so that its runs are measured."""
    sim = simulate_entries(dims, theta_open, prepared, tol_mm=tol_mm, dense_all=True, lever_ratio=False)
    _, ok, margin, *_ = _band_approach(sim, len(prepared.profiles), prepared.both_approaches,
                                       depth, min_band_mm, tol_mm)
    w = prepared.weights
    return float(np.sum(w[~ok])), _margin_term(w, margin)


def score(dims, theta_open: float, prepared: PreparedObjects, *, tol_mm: float = DEPTH_TOL_MM):
    """(weighted_failures, margin_term) of a dimension vector (L0, w0, L1, w1, L2, w2): the fast
    path the optimizer calls."""
    best = best_scores(dims, theta_open, prepared, tol_mm=tol_mm)
    _, ok, margin = _approach(best, len(prepared.profiles), prepared.both_approaches)
    w = prepared.weights
    return float(np.sum(w[~ok])), _margin_term(w, margin)


def evaluate(design: Design, profiles, *, both_approaches: bool = False,
             tol_mm: float = DEPTH_TOL_MM, prepared: PreparedObjects | None = None,
             depth="free", min_band_mm: float = 0.0, hold: bool = False) -> Coverage:
    """Coverage of an object set by a design, with per-object outcomes, angles, depth ranges and
    depth bands (every entry gets the dense pass, so they are exact to tol_mm). An object counts
    as enveloped when its band under ``depth`` is at least ``min_band_mm`` wide (0: when any
    sampled depth envelops, the paper's count, for depth "free"). Without ``hold``, the geometry
    alone (the dims search's model); with it a sample envelops only if the grasp also holds with
    the design's own joint torques (:mod:`.hold`: both contacts press, the proximal link stays
    on the object under the distal contact's load): the coverage of a finished design."""
    if prepared is None:
        prepared = prepare(profiles, both_approaches=both_approaches)
    sim = simulate_entries(design.dimension_vector(), open_theta1(design), prepared,
                           tol_mm=tol_mm, dense_all=True)
    if hold:
        sim = sim.held(hold_check(design))
    n = len(prepared.profiles)
    entry, ok, margin, runs, band_lo, band_hi = _band_approach(
        sim, n, prepared.both_approaches, depth, min_band_mm, tol_mm)
    order = np.lexsort((sim.depth_mm, sim.entry))  # cases by entry, then depth
    starts = np.searchsorted(sim.entry[order], np.arange(len(prepared.entries) + 1))
    results = []
    for i, (e, good, m) in enumerate(zip(entry, ok, margin)):
        cases = order[starts[e]:starts[e + 1]]
        success = cases[sim.outcome[cases] == ENVELOPED]
        band = None if np.isnan(band_lo[e]) else (float(band_lo[e]), float(band_hi[e]))
        inside = success[:0]
        if band is not None:
            inside = success[(sim.depth_mm[success] >= band[0]) & (sim.depth_mm[success] <= band[1])]
            k = inside[len(inside) // 2]  # the band's middle sample
        elif len(success):
            k = success[len(success) // 2]
        else:
            k = cases[int(np.argmax(sim.score[cases]))]
        rng = (float(sim.depth_mm[success[0]]), float(sim.depth_mm[success[-1]])) if len(success) else None
        outcome = OUTCOMES[int(sim.outcome[k])]
        if len(success) and not good:
            outcome = ("not at the stated depth" if band is None
                       else f"depth band {band[1] - band[0]:.1f} mm < {min_band_mm:g} mm")
        results.append(ObjectResult(
            prepared.profiles[i], bool(good), outcome,
            "width" if e >= n else "height", float(sim.theta1[k]), float(sim.theta2[k]),
            bool(sim.prox[k]), bool(sim.dist[k]), rng, float(m), bool(len(success)), band,
            tuple(runs.of(int(e))),
            tuple(zip(sim.theta1[inside].tolist(), sim.theta2[inside].tolist(), sim.lever_ratio[inside].tolist()))
            if good else (),
            tuple(sim.depth_mm[inside].tolist()) if good else ()))
    w = prepared.weights
    return Coverage(tuple(results), int(ok.sum()), n, float(w[ok].sum()), float(w.sum()),
                    float(w[~ok].sum()), _margin_term(w, margin), depth, float(min_band_mm))
