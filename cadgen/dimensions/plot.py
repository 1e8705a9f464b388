"""The coverage map of Fig. 9: which object widths x heights a design envelops.

Two panels: ellipses (circles on the diagonal) and rectangles, each over a width x height grid
approached along the height; the enveloped region is shaded and the household objects are
drawn as points at (width, height) and, turned, at (height, width).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .. import figures
from ..design import Design
from .coverage import PreparedObjects, best_scores, open_theta1, prepare
from .objects import Profile


MAP_DEPTH_TOL_MM = 2.0  # the map's depth spacing: coarser than the evaluation's, thousands of objects


def coverage_grid(design: Design, shape: str, sizes_mm: np.ndarray,
                  tol_mm: float = MAP_DEPTH_TOL_MM) -> np.ndarray:
    """(len(sizes), len(sizes)) bool: enveloped[i, j] for height sizes[i] and width sizes[j]
    (success windows narrower than tol_mm in depth may be missed)."""
    dims, theta_open = design.dimension_vector(), open_theta1(design)
    ok = np.concatenate([best_scores(dims, theta_open, prepared, tol_mm=tol_mm) >= 0
                         for prepared in _map_objects(shape, tuple(float(s) for s in sizes_mm))])
    return ok.reshape(len(sizes_mm), len(sizes_mm))


@functools.lru_cache(maxsize=4)
def _map_objects(shape: str, sizes_mm: tuple[float, ...]) -> tuple[PreparedObjects, ...]:
    """The map's objects (height-major), prepared in batches: they do not depend on the design,
    so the two maps a pipeline run draws (in one process) prepare them once."""
    profiles = [Profile(f"{shape} {w:g}x{h:g}", shape, float(w), float(h))
                for h in sizes_mm for w in sizes_mm]
    chunk = 40 if shape == "ellipse" else 400  # keeps a batch's (vertices x cases) arrays in cache
    return tuple(prepare(profiles[start:start + chunk]) for start in range(0, len(profiles), chunk))


def plot_coverage(design: Design, out_png: str | Path, household: tuple[Profile, ...] = (),
                  *, lo_mm: float = 20.0, hi_mm: float = 140.0, step_mm: float = 2.5) -> None:
    """Write the two-panel coverage map to out_png (atomically)."""
    plt = figures.pyplot()

    sizes = np.arange(lo_mm, hi_mm + step_mm / 2, step_mm)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    panels = (("ellipse", ("circle", "ellipse"), "circles and ellipses"),
              ("rectangle", ("rectangle",), "rectangles"))
    for ax, (shape, members, title) in zip(axes, panels):
        grid = coverage_grid(design, shape, sizes)
        ax.contourf(sizes, sizes, grid.astype(float), levels=[0.5, 1.5], colors=["#7fa7d9"])
        ax.contour(sizes, sizes, grid.astype(float), levels=[0.5], colors=["#2b5d9b"], linewidths=1)
        pts = [p for p in household if p.shape in members]
        if pts:
            w = np.array([p.width_mm for p in pts])
            h = np.array([p.height_mm for p in pts])
            ax.scatter(w, h, s=14, c="#c0392b", label="household objects", zorder=3)
            ax.scatter(h, w, s=14, facecolors="none", edgecolors="#c0392b", label="turned", zorder=3)
            ax.legend(loc="upper right", fontsize=8)
        ax.set_xlim(lo_mm, hi_mm)
        ax.set_ylim(lo_mm, hi_mm)
        ax.set_aspect("equal")
        ax.set_xlabel("object width (mm, closing direction)")
        ax.set_ylabel("object height (mm, approach direction)")
        ax.set_title(f"{title}: enveloped (shaded)", y=figures.TITLE_Y)
    d = design.dimensions
    fig.suptitle(f"{design.name}: palm {d.palm_length_mm:g}/{d.palm_thickness_mm:g}, proximal "
                 f"{d.proximal_length_mm:g}/{d.proximal_thickness_mm:g}, distal "
                 f"{d.distal_length_mm:g}/{d.distal_thickness_mm:g} mm (length/thickness)")
    # tight_layout's margins for these fixed ticks and labels (it measures them on every call).
    figures.margins(fig, left_in=0.72, right_in=0.29, bottom_in=0.52, top_in=0.62, wspace=0.19)
    out = figures.save_png(fig, out_png, dpi=110)
