"""A labelled sketch of the finger: frames, angles, mandrels, routing points and tendons (PNG)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import figures
from ..design import Design
from ..kinetics.tendon import string_past_disc
from ..kinetics.torques import routing_points


def flexor_polyline(a, b, o, r, n_arc: int = 24) -> np.ndarray:
    """Points of the taut string from a to b past the disc (o, r): straight or tangent-arc-tangent."""
    seg = string_past_disc(a[0], a[1], b[0], b[1], o[0], o[1], r)
    if not bool(seg.wrapped):
        return np.array([a, b])
    la = math.sqrt(max(math.hypot(a[0] - o[0], a[1] - o[1]) ** 2 - r * r, 0.0))
    lb = math.sqrt(max(math.hypot(b[0] - o[0], b[1] - o[1]) ** 2 - r * r, 0.0))
    ta = (a[0] + float(seg.ua_x) * la, a[1] + float(seg.ua_y) * la)
    tb = (b[0] - float(seg.ub_x) * lb, b[1] - float(seg.ub_y) * lb)
    start = math.atan2(ta[1] - o[1], ta[0] - o[0])
    angles = start - np.linspace(0.0, float(seg.wrap), n_arc)  # clockwise about o
    arc = np.column_stack([o[0] + r * np.cos(angles), o[1] + r * np.sin(angles)])
    return np.vstack([a, ta, arc, tb, b])


def _bar(ax, p, q, thickness, **kw):
    """A link drawn as a bar of its thickness with rounded ends."""
    from matplotlib.patches import FancyBboxPatch
    from matplotlib.transforms import Affine2D

    length = math.hypot(q[0] - p[0], q[1] - p[1])
    angle = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0]))
    # The joint axes sit at the centres of the rounded ends.
    patch = FancyBboxPatch((-thickness / 2, -thickness / 2), length + thickness, thickness,
                           boxstyle=f"round,pad=0,rounding_size={thickness / 2}", **kw)
    patch.set_transform(Affine2D().rotate_deg(angle).translate(*p) + ax.transData)
    figures.add_patch(ax, patch)


def draw_finger_sketch(design: Design, path: str | Path, *, theta1_deg: float = 50.0,
                       theta2_deg: float = 40.0, title: str | None = None) -> Path:
    """Write a labelled sketch of ``design`` at one pose to ``path`` (PNG)."""
    import matplotlib.patches

    plt = figures.pyplot()

    d = design.dimensions
    th1, th2 = math.radians(theta1_deg), math.radians(theta2_deg)
    p = np.array(design.kinetic_vector())
    L = np.array([d.palm_length_mm, d.proximal_length_mm, d.distal_length_mm])
    j1x, (j2x, j2y), pts = routing_points(p, L, [th1], [th2])
    j1 = (float(j1x[0, 0]), 0.0)
    j2 = (float(j2x[0, 0]), float(j2y[0, 0]))
    phi2 = th1 + th2
    tip = (j2[0] + d.distal_length_mm * math.cos(phi2), j2[1] + d.distal_length_mm * math.sin(phi2))
    t = [(float(x[0, 0]), float(y[0, 0])) for x, y in pts]
    r1, r2 = design.mandrels.r1_mm, design.mandrels.r2_mm

    fig, ax = plt.subplots(figsize=(8.5, 7.5), dpi=110)
    grey = dict(facecolor="#e8e8e8", edgecolor="#b0b0b0", lw=1)
    body = dict(facecolor="#cfe0f3", edgecolor="#3a6ea5", lw=1.5)
    half = d.palm_length_mm / 2
    _bar(ax, (-half, 0), (half, 0), d.palm_thickness_mm,
         facecolor="#e3d7c3", edgecolor="#8a6d3b", lw=1.5)
    # Mirror (left) finger, for context.
    mj2 = (-j2[0], j2[1])
    mtip = (-tip[0], tip[1])
    _bar(ax, (-j1[0], 0), mj2, d.proximal_thickness_mm, **grey)
    _bar(ax, mj2, mtip, d.distal_thickness_mm, **grey)
    _bar(ax, j1, j2, d.proximal_thickness_mm, **body)
    _bar(ax, j2, tip, d.distal_thickness_mm, **body)

    for centre, r, name in ((j1, r1, "r1"), (j2, r2, "r2")):
        figures.add_patch(ax, plt.Circle(centre, r, fill=False, ls="--", color="#555555", lw=1))
        ax.plot(*centre, "ko", ms=4)
        ax.annotate(name, (centre[0] + r * 0.7, centre[1] - r * 0.7), xytext=(8, -14),
                    textcoords="offset points", fontsize=8, color="#555555")
    ax.annotate("J1", j1, xytext=(6, -14), textcoords="offset points", fontsize=9)
    ax.annotate("J2", j2, xytext=(-22, -4), textcoords="offset points", fontsize=9)

    # Flexor: from the motor (below the palm), through t0, past J1, t1 -> t2, past J2, to t3.
    entry = np.array(design.model.flexor_entry, dtype=float)
    entry /= np.linalg.norm(entry)
    motor = np.array(t[0]) - 18 * entry
    flexor = np.vstack([[motor, t[0]], flexor_polyline(t[0], t[1], j1, r1)[1:],
                        [t[2]], flexor_polyline(t[2], t[3], j2, r2)[1:]])
    ax.plot(flexor[:, 0], flexor[:, 1], color="#c0392b", lw=1.8, label="flexor (active tendon)")
    for i, pt in enumerate(t):
        ax.plot(*pt, "o", color="#c0392b", ms=5)
        ax.annotate(f"t{i}", pt, xytext=(-14, 6), textcoords="offset points", color="#c0392b", fontsize=10)
    ax.annotate("to motor", motor, xytext=(4, -4), textcoords="offset points", fontsize=8, color="#c0392b")

    # Extensor: wrapped on the outer side of both mandrels, to a linear spring in the palm.
    n1 = np.array([math.sin(th1), -math.cos(th1)])
    n2 = np.array([math.sin(phi2), -math.cos(phi2)])
    e_anchor = np.array(j2) + 0.45 * d.distal_length_mm * np.array([math.cos(phi2), math.sin(phi2)]) + n2 * d.distal_thickness_mm * 0.35
    ext = np.array([e_anchor, np.array(j2) + r2 * n2, np.array(j2) + r2 * n1, np.array(j1) + r1 * n1,
                    np.array(j1) + r1 * np.array([0, -1]), np.array(j1) + np.array([0, -r1 - 12])])
    ax.plot(ext[:, 0], ext[:, 1], color="#2471a3", lw=1.4, ls="-", label="extensor -> linear spring k_l")
    # Passive constraint tendon: inner side of equal mandrels R at both joints, so its length
    # falls by R per radian of theta1 + theta2 and it goes taut as theta1 + theta2 drops to 90 deg.
    R = design.mandrels.constraint_r_mm
    i0 = np.array([0.0, 1.0])
    i1 = np.array([-math.sin(th1), math.cos(th1)])
    i2 = np.array([-math.sin(phi2), math.cos(phi2)])
    d2 = np.array([math.cos(phi2), math.sin(phi2)])
    con = np.array([np.array(j1) + R * i0 + np.array([-10.0, 0.0]), np.array(j1) + R * i0, np.array(j1) + R * i1,
                    np.array(j2) + R * i1, np.array(j2) + R * i2, np.array(j2) + R * i2 + 10.0 * d2])
    ax.plot(con[:, 0], con[:, 1], color="#27ae60", lw=1.4, ls=":",
            label="passive constraint tendon (theta1+theta2 >= 90 deg)")

    # Frames: palm frame at the centre, link frames at J1 (palm, for t0), J2 (proximal), tip (distal).
    def axes(origin, angle, size, label):
        c, s = math.cos(angle), math.sin(angle)
        ax.annotate("", xy=(origin[0] + size * c, origin[1] + size * s), xytext=origin,
                    arrowprops=dict(arrowstyle="->", color="#222222", lw=1))
        ax.annotate("", xy=(origin[0] - size * s, origin[1] + size * c), xytext=origin,
                    arrowprops=dict(arrowstyle="->", color="#777777", lw=1))
        ax.annotate(label, origin, xytext=(-22, -18), textcoords="offset points", fontsize=8)

    axes((0.0, 0.0), 0.0, 12, "palm (x, y)")
    axes(j2, th1, 10, "")
    axes(tip, phi2, 10, "distal frame")
    # Angles.
    figures.add_patch(ax, matplotlib.patches.Arc(j1, 22, 22, theta1=0, theta2=theta1_deg, color="#8e44ad"))
    ax.annotate("theta1", (j1[0] + 12, j1[1] + 4), fontsize=9, color="#8e44ad")
    figures.add_patch(ax, matplotlib.patches.Arc(j2, 22, 22, theta1=theta1_deg, theta2=theta1_deg + theta2_deg,
                                                 color="#8e44ad"))
    ax.plot([j2[0], j2[0] + 14 * math.cos(th1)], [j2[1], j2[1] + 14 * math.sin(th1)], ":", color="#8e44ad", lw=1)
    ax.annotate("theta2", (j2[0] + 8, j2[1] + 10), fontsize=9, color="#8e44ad")
    ax.annotate("y (approach)", (0, 12), xytext=(2, 6), textcoords="offset points", fontsize=8, color="#777777")
    ax.annotate("inner side y", tip, xytext=(-70, 10), textcoords="offset points", fontsize=8, color="#777777")

    ax.set_aspect("equal")
    ax.set_xlim(-max(j2[0], tip[0]) - 12, max(j2[0], tip[0]) + 25)
    ax.set_ylim(-30, max(j2[1], tip[1]) + 15)
    ax.set_xlabel("x (mm), palm frame")
    ax.set_ylabel("y (mm)")
    ax.grid(alpha=0.25)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title or f"{design.name}: finger at theta1 = {theta1_deg:g} deg, theta2 = {theta2_deg:g} deg",
                 y=figures.TITLE_Y)
    fig.tight_layout()
    return figures.save_png(fig, path)
