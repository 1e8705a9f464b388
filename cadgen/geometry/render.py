"""PNG renders of the parts and of the assembled gripper (matplotlib Agg, Lambert shading)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from manifold3d import Manifold

from .. import figures

#: Colours (RGB 0..1) by part kind; hardware is grey metal.
COLOURS = {"palm": (0.35, 0.55, 0.85), "proximal_link": (0.95, 0.6, 0.25), "distal_link": (0.45, 0.75, 0.4),
           "mandrel_j1": (0.85, 0.8, 0.3), "mandrel_j2": (0.85, 0.8, 0.3),
           "constraint_cam_j2": (0.3, 0.65, 0.6), "motor_bracket": (0.55, 0.45, 0.75), "spool": (0.9, 0.8, 0.3), "actuator": (0.2, 0.2, 0.22)}
METAL = (0.6, 0.6, 0.62)
#: Direction towards the light in view coordinates (right, up, towards the viewer) and the
#: ambient share of the shading.
LIGHT = (0.35, 0.5, 0.8)
AMBIENT = 0.35


#: Pictures draw each solid simplified to this deviation (mm): invisible at picture scale, and
#: matplotlib's painter spends its time per triangle (the palm drops from ~19k to ~6k).
RENDER_TOLERANCE_MM = 0.05

#: Margins (inches: left, right, bottom, top) of a render, as tight_layout finds them for the one
#: 3D axes with its title (fixed: tight_layout measures the 3D axes by projecting it, which costs
#: as much as drawing it); the wide part pictures keep more room below for the tilted x labels.
MARGINS_IN = (0.15, 0.15, 0.15, 0.36)
PART_MARGINS_IN = (0.15, 0.15, 0.37, 0.36)


def _triangles(solid: Manifold) -> np.ndarray:
    m = solid.simplify(RENDER_TOLERANCE_MM).to_mesh()
    v = np.asarray(m.vert_properties, dtype=float)[:, :3]
    return v[np.asarray(m.tri_verts)]


def _shade(tris: np.ndarray, rgb, light) -> np.ndarray:
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    lam = AMBIENT + (1 - AMBIENT) * np.clip(n @ light, 0.0, 1.0)
    return np.clip(np.outer(lam, rgb), 0.0, 1.0)


def _draw(items, title: str, path: Path, elev: float, azim: float, labels, size=(8.0, 6.0), notes=(),
          margins_in=MARGINS_IN) -> None:
    """items: (triangles (F, 3, 3) in plot coordinates, rgb), drawn as one collection so the
    painter's sort works across parts; notes: (point in plot coordinates, text) labels. Writes a
    PNG without timestamps (deterministic)."""
    plt = figures.pyplot()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=size, dpi=110)
    ax = fig.add_subplot(projection="3d")
    # The light sits with the viewer (up, right and in front of the view direction).
    a, e = np.radians(azim), np.radians(elev)
    view = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    up = np.cross(right, view)
    light = LIGHT[0] * right + LIGHT[1] * up + LIGHT[2] * view
    light /= np.linalg.norm(light)
    tris = np.concatenate([t for t, _ in items])
    colours = np.concatenate([_shade(t, rgb, light) for t, rgb in items])
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors="none", linewidths=0.0,
                                         antialiased=False))
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 * 0.8
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    for axis, (lo_mm, hi_mm) in zip((ax.xaxis, ax.yaxis, ax.zaxis), (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())):
        # matplotlib's own ticks, less those beyond the limits (made on every drawing, never drawn)
        axis.set_ticks([t for t in axis.get_major_locator()() if lo_mm <= t <= hi_mm])
    for (x, y, z), text in notes:
        ax.text(x, y, z, text, fontsize=8, zorder=10)
    for setter, text in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), labels):
        setter(text)
    ax.set_title(title)
    left, right, bottom, top = margins_in
    figures.margins(fig, left_in=left, right_in=right, bottom_in=bottom, top_in=top)
    figures.save_png(fig, path)


def draw(items, title: str, path: Path, *, elev: float, azim: float, labels, size=(8.0, 6.0), notes=()) -> None:
    """Public face of the renderer: (solid, rgb) items in plot coordinates, labelled points."""
    _draw([(_triangles(s), rgb) for s, rgb in items], title, path, elev, azim, labels, size, notes)


def render_part(solid: Manifold, name: str, path: Path) -> None:
    """One printed part as laid on the bed (mm)."""
    box = solid.bounding_box()
    title = f"{name}  ({box[3] - box[0]:.1f} x {box[4] - box[1]:.1f} x {box[5] - box[2]:.1f} mm, as printed)"
    _draw([(_triangles(solid), COLOURS.get(name, (0.7, 0.7, 0.7)))], title, path, elev=35.0, azim=-60.0,
          labels=("x (mm)", "y (mm)", "z (mm)"), margins_in=PART_MARGINS_IN)


def render_assembly(solids: list[tuple[str, Manifold]], title: str, path: Path) -> None:
    """The gripper seen along the joint axes (palm frame z, slightly from above), the approach
    direction y pointing up in the picture."""
    items = []
    for name, solid in solids:
        kind = name.removeprefix("right_").removeprefix("left_")
        t = _triangles(solid)
        items.append((t[:, :, [0, 2, 1]] * np.array([1.0, -1.0, 1.0]), COLOURS.get(kind, METAL)))
    _draw(items, title, path, elev=12.0, azim=-72.0, labels=("x (mm)", "-z (mm)", "y, approach (mm)"),
          size=(8.0, 8.0))
