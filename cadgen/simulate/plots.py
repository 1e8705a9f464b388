"""PNG figures of a simulation: joint angles against force, and a frame sequence like Fig. 1.

Both write atomically (temporary file in the target folder, then rename) and without the
matplotlib version in the PNG metadata, so the same simulation gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.patches import Circle, Ellipse, Polygon, Rectangle

from .. import figures
from ..design import Design
from ..kinetics.torques import routing_points
from .quasistatic import Simulation

FRAMES = 6
FRAMES_PER_ROW = 4  # frames are laid in rows so that each stays large enough to read


def _save(fig, path: Path) -> Path:
    return figures.save_png(fig, path, dpi=110)


def plot_angles(sim: Simulation, path) -> Path:
    """theta1, theta2 and theta1 + theta2 (deg) against tendon force; loading solid, release
    dashed, snaps marked."""
    f = np.array([s.force_n for s in sim.steps])
    t1 = np.degrees([s.theta1_rad for s in sim.steps])
    t2 = np.degrees([s.theta2_rad for s in sim.steps])
    k = sim.peak_index
    fig, ax = figures.pyplot().subplots(figsize=(7.0, 4.4))
    for y, label, color in ((t1, "θ1", "tab:blue"), (t2, "θ2", "tab:orange"),
                            (t1 + t2, "θ1 + θ2", "tab:green")):
        ax.plot(f[: k + 1], y[: k + 1], color=color, label=f"{label} (loading)")
        ax.plot(f[k:], y[k:], color=color, ls="--", label=f"{label} (release)")
    for e in sim.snaps():
        ax.axvline(e.force_n, color="0.6", lw=0.8, ls=":")
    ax.axhline(90.0, color="0.3", lw=0.6)
    ax.set_xlabel("tendon force at the motor (N)")
    ax.set_ylabel("angle (deg)")
    title = f"{sim.design_name}: {sim.object_spec or 'free closing'} — outcome {sim.outcome}"
    ax.set_title(title, fontsize=10, y=figures.TITLE_Y)
    ax.legend(fontsize=7, ncol=3, loc="best")
    ax.grid(alpha=0.3)
    # tight_layout's margins for angle ticks up to three characters (fixed: it costs a drawing).
    figures.margins(fig, left_in=0.72, right_in=0.15, bottom_in=0.59, top_in=0.34)
    return _save(fig, path)


def _bar(ax, a, b, thickness, color, mirror):
    """A link bar: the segment a-b grown by half the thickness (rounded ends)."""
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    if mirror:
        a[0], b[0] = -a[0], -b[0]
    d = b - a
    n = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-12) * thickness / 2
    figures.add_patch(ax, Polygon([a + n, b + n, b - n, a - n], closed=True, color=color, lw=0))
    for p in (a, b):
        figures.add_patch(ax, Circle(p, thickness / 2, color=color, lw=0))


def _frame_indices(sim: Simulation) -> list[int]:
    """Loading steps spread evenly over the tendon travel (so that the motion shows)."""
    k = sim.peak_index
    travel = np.array([s.tendon_travel_mm for s in sim.steps[: k + 1]])
    targets = np.linspace(travel.min(), travel.max(), FRAMES)
    idx = sorted({int(np.argmin(np.abs(travel - t))) for t in targets} | {0, k})
    return idx


def plot_frames(sim: Simulation, design: Design, path, profile=None) -> Path:
    """Both fingers (the left one mirrored), the palm, the flexor path and the object at a few
    steps of the loading ramp, like the paper's Fig. 1."""
    d = design.dimensions
    L0, L1, L2 = d.palm_length_mm, d.proximal_length_mm, d.distal_length_mm
    idx = _frame_indices(sim)
    cols = min(len(idx), FRAMES_PER_ROW)
    rows = -(-len(idx) // cols)
    fig, axes = figures.pyplot().subplots(rows, cols, figsize=(2.9 * cols, 3.1 * rows + 0.4), squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(idx):]:
        ax.set_axis_off()
    reach = 0.5 * L0 + L1 + L2
    params = design.kinetic_vector()
    for ax, i in zip(axes, idx):
        s = sim.steps[i]
        th1, th2 = s.theta1_rad, s.theta2_rad
        j1 = (0.5 * L0, 0.0)
        j2 = (j1[0] + L1 * np.cos(th1), L1 * np.sin(th1))
        tip = (j2[0] + L2 * np.cos(th1 + th2), j2[1] + L2 * np.sin(th1 + th2))
        figures.add_patch(ax, Rectangle((-0.5 * L0, -0.5 * d.palm_thickness_mm), L0, d.palm_thickness_mm,
                               color="0.55", lw=0))
        if profile is not None and sim.center_y_mm is not None:
            c = (0.0, sim.center_y_mm)
            w, h = profile.width_mm, profile.height_mm
            if profile.shape == "circle":
                patch = Circle(c, w / 2)
            elif profile.shape == "rectangle":
                patch = Rectangle((-w / 2, c[1] - h / 2), w, h)
            else:
                patch = Ellipse(c, w, h)
            patch.set(facecolor="#f4c27a", edgecolor="#b07020", lw=0.8)
            figures.add_patch(ax, patch)
        _, _, pts = routing_points(params, (L0, L1, L2), th1, th2)
        for mirror in (False, True):
            _bar(ax, j1, j2, d.proximal_thickness_mm, "#4a6fa5", mirror)
            _bar(ax, j2, tip, d.distal_thickness_mm, "#6b8fc7", mirror)
            sign = -1.0 if mirror else 1.0
            ax.plot([sign * float(np.ravel(p[0])[0]) for p in pts],
                    [float(np.ravel(p[1])[0]) for p in pts],
                    color="crimson", lw=0.7)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-0.4 * reach, 1.2 * reach)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{s.force_n:.2f} N\nθ1 {np.degrees(th1):.0f}°  θ2 {np.degrees(th2):.0f}°",
                     fontsize=10, y=figures.TITLE_Y)
    fig.suptitle(f"{sim.design_name}: {sim.object_spec or 'free closing'} ({sim.outcome})",
                 fontsize=11)
    # tight_layout's margins and gaps (no ticks; two-line titles; the suptitle on top).
    figures.margins(fig, left_in=0.15, right_in=0.15, bottom_in=0.15, top_in=0.45, wspace=0.055, hspace=-0.07)
    return _save(fig, path)
