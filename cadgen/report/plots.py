"""Torque-ratio plots per pose with the cones of Alg. 1 (like the paper's Fig. 5 and 6)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import figures
from ..design import Design
from ..kinetics.cost import CostConfig, cost_terms, design_lengths
from ..kinetics.finger import FINGERTIP
from ..kinetics.torques import contact_torque_direction, joint_torques

#: The panels' ticks, the ones matplotlib picks for limits of +-1.15 (given, so that it does not
#: also make the two beyond the limits that it would never draw).
TICKS = (-1.0, -0.5, 0.0, 0.5, 1.0)
CLOSING, HOLDING, OPENING = "#2e6fba", "#c0392b", "#27ae60"


def _angle(v) -> float:
    return math.degrees(math.atan2(v[1], v[0]))


def _wedge(ax, a, b, color):
    """Shade the cone between directions a and b (the smaller angle between them)."""
    from matplotlib.patches import Wedge

    t1, t2 = _angle(a), _angle(b)
    if (t2 - t1) % 360 > 180:
        t1, t2 = t2, t1
    figures.add_patch(ax, Wedge((0, 0), 1.0, t1, t2, facecolor=color, alpha=0.18, edgecolor=color, lw=0.8))


def _arrow(ax, v, color, ls="-", label=None):
    n = math.hypot(*v)
    if n == 0:
        return
    ax.annotate("", xy=(v[0] / n, v[1] / n), xytext=(0, 0),
                arrowprops=dict(arrowstyle="-|>", color=color, lw=1.6, ls=ls))
    if label:
        ax.plot([], [], color=color, ls=ls, label=label)


def plot_torque_ratios(design: Design, path_fingertip: str | Path | None, path_enveloping: str | Path | None) -> None:
    """Two PNGs, one panel per pose: the regimes' cones and the design's torque directions (a
    path of None: that figure is not drawn, so the two can be drawn by different workers)."""
    plt = figures.pyplot()

    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    p = np.array(design.kinetic_vector())[None, :]
    L = design_lengths(design)
    tq = joint_torques(p, L, ps.theta1, ps.theta2, mu=cfg.mu, entry=cfg.entry,
                       open_theta=(ps.open_theta1, ps.open_theta2))
    terms = cost_terms(p, L, cfg)[0]
    en = ps.kind != FINGERTIP
    e1, e2 = contact_torque_direction(ps.theta2, L[1], L[2], proximal_contact=en)
    f_nom = design.model.f_close_n
    close = np.stack(tq.moving(f_nom), axis=-1)[0]
    # The closing terms are scored over a window of forces: show its two ends as well.
    window = (min(cfg.f_close), max(cfg.f_close)) if len(cfg.f_close) > 1 else None
    close_ends = [] if window is None else [np.stack(tq.moving(f), axis=-1)[0] for f in window]
    env = np.stack(tq.moving(cfg.f_envel), axis=-1)[0]
    hold = np.stack(tq.holding(), axis=-1)[0]
    opening = np.stack(tq.opening(), axis=-1)[0]
    labels = cfg.term_labels()

    for kind, path in ((FINGERTIP, path_fingertip), (1, path_enveloping)):
        if path is None:
            continue
        idx = np.flatnonzero(ps.kind == kind)
        cols = 4 if len(idx) > 6 else 3
        rows = math.ceil(len(idx) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(3.1 * cols, 3.4 * rows + 0.6), squeeze=False)
        for ax in axes.flat:
            ax.set_axis_off()
        t_index = 0 if kind == FINGERTIP else 4 * ps.n_fingertip
        per = 4 if kind == FINGERTIP else 3
        for k, i in enumerate(idx):
            ax = axes.flat[k]
            ax.set_axis_on()
            figures.add_patch(ax, plt.Circle((0, 0), 1.0, fill=False, color="#bbbbbb", lw=0.8))
            ax.axhline(0, color="#dddddd", lw=0.8)
            ax.axvline(0, color="#dddddd", lw=0.8)
            eq = (float(e1[i]), float(e2[i]))
            if kind == FINGERTIP:
                _wedge(ax, (0, -1), (1, -0.5), CLOSING)
                _wedge(ax, (1, 0), eq, HOLDING)
                _wedge(ax, (-1, 0), (-0.4, -1), OPENING)
            else:
                _wedge(ax, (-1, -1), (0.8, -1), CLOSING)
                ax.plot([0, eq[0]], [0, eq[1]], color=HOLDING, lw=3, alpha=0.35)
                _wedge(ax, (-1, 0), (0, -1), OPENING)
            first = k == 0
            _arrow(ax, close[i], CLOSING, label=f"closing, {f_nom:g} N" if first else None)
            for j, end in enumerate(close_ends):
                _arrow(ax, end[i], CLOSING, ls=":", label=(f"closing at the window's ends, {window[0]:.3g} and "
                                                           f"{window[1]:.3g} N") if first and j == 0 else None)
            if kind == FINGERTIP:
                _arrow(ax, env[i], HOLDING, ls="--", label=f"enveloping, {cfg.f_envel:g} N" if first else None)
            _arrow(ax, hold[i], HOLDING, label="holding, f_inf" if first else None)
            _arrow(ax, opening[i], OPENING, label="opening, 0 N" if first else None)
            start = t_index + per * (k)
            worst = max(range(per), key=lambda j: terms[start + j])
            bad = [labels[start + j][3] for j in range(per) if terms[start + j] >= 1.0]
            ax.set_title(f"θ1 {math.degrees(ps.theta1[i]):.0f}°, θ2 {math.degrees(ps.theta2[i]):.0f}°\n"
                         f"worst {labels[start + worst][3]} {terms[start + worst]:.2g}"
                         + (" ✗" if bad else ""), fontsize=8.5, color="#b03a2e" if bad else "black",
                         y=figures.TITLE_Y)
            ax.set_xlim(-1.15, 1.15)
            ax.set_ylim(-1.15, 1.15)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            ax.set_xticks(TICKS)
            ax.set_yticks(TICKS)
            ax.set_xlabel("τ1", fontsize=7, labelpad=1)
            ax.set_ylabel("τ2", fontsize=7, labelpad=1)
        name = "fingertip" if kind == FINGERTIP else "enveloping"
        fig.suptitle(f"{design.name}: torque directions at the {name} poses "
                     "(shaded: the cones of Alg. 1; blue closing, red enveloping/holding, green opening)",
                     fontsize=9.5)
        fig.legend(loc="lower center", ncol=5, fontsize=8, frameon=False)
        # Fixed margins (tight_layout measures every tick label of every panel, which costs
        # more than drawing them); the rows' gap leaves room for a panel's two-line title
        # above the tau1 label of the panel over it (tight_layout's own gap let them overlap).
        height = fig.get_size_inches()[1]
        figures.margins(fig, left_in=0.56, right_in=0.15, bottom_in=0.05 * height + 0.23,
                        top_in=0.05 * height + 0.57, wspace=0.22, hspace=0.36)
        figures.save_png(fig, path, dpi=90)
