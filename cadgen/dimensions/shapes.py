"""Object profiles as rounded convex polygons, and their exact signed distance.

Every profile is stored as a convex polygon (vertices counter-clockwise, relative to the
object's centre, mm) grown by a radius rho: a circle is one vertex with rho = R, a rectangle four
corners with rho = 0, a mesh's outline its own vertices. These are exact. An ellipse is an inscribed polygon of
``ELLIPSE_VERTICES`` vertices (an approximation: its boundary lies at most
a * (1 - cos(pi / M)) inside the ellipse, 0.015 mm for a 50 mm semi-axis).

A link bar of thickness w is the segment between its joint axes grown by w / 2 (rounded ends),
so a bar touches an object exactly when its centre segment touches the object grown by w / 2.
"""

from __future__ import annotations

import numpy as np

from .objects import POLYGON, Profile

ELLIPSE_VERTICES = 128


def profile_polygon(profile: Profile) -> tuple[np.ndarray, float]:
    """(vertices (M, 2) counter-clockwise about the centre, rho) of a profile, mm."""
    a, b = profile.width_mm / 2, profile.height_mm / 2
    if profile.shape == "circle":
        return np.zeros((1, 2)), a
    if profile.shape == "rectangle":
        return np.array([[a, -b], [a, b], [-a, b], [-a, -b]]), 0.0
    if profile.shape == POLYGON:
        return np.array(profile.vertices, dtype=float), 0.0
    phi = 2 * np.pi * np.arange(ELLIPSE_VERTICES) / ELLIPSE_VERTICES
    return np.stack([a * np.cos(phi), b * np.sin(phi)], axis=1), 0.0


def profile_below_mm(profile: Profile) -> float:
    """How far a profile reaches below its centre (mm): its clearance above the palm face is
    its centre's height minus this minus half the palm thickness."""
    verts, rho = profile_polygon(profile)
    return float(-verts[:, 1].min() + rho)


def right_half(vertices: np.ndarray, rho: float) -> tuple[np.ndarray, float]:
    """The part x >= 0 of a profile symmetric about x = 0 (clipped polygon, same rho).

    The right finger stays at x > 0 and the nearest point of a profile that is symmetric and
    convex to any point with x > 0 has x >= 0, so the right half gives the same contacts with
    half the vertices.
    """
    if len(vertices) < 3:
        return vertices, rho
    p, q = vertices, np.roll(vertices, -1, axis=0)
    keep, cross = p[:, 0] >= 0, (p[:, 0] >= 0) != (q[:, 0] >= 0)
    # Each vertex kept if x >= 0, then where its edge crosses x = 0, the crossing point.
    with np.errstate(divide="ignore", invalid="ignore"):
        t = p[:, 0] / (p[:, 0] - q[:, 0])
    cut = np.stack([np.zeros(len(p)), p[:, 1] + t * (q[:, 1] - p[:, 1])], axis=1)
    return np.stack([p, cut], axis=1)[np.stack([keep, cross], axis=1)], rho


def swept_pattern(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How a polygon sweeps along -y: (vertex index, moves-down flag) of each swept vertex.

    Vertices above the centre stay, those below move down; a vertex on y = 0 (the extreme
    left/right ones of a symmetric profile, or a circle's centre) appears twice, in
    counter-clockwise order. Profiles of one shape share the pattern.
    """
    x, y = vertices[:, 0], vertices[:, 1]
    first = np.where(y > 0, False, np.where(y < 0, True, x > 0))
    both = np.stack([first, x <= 0], axis=1)  # a vertex on y = 0 moves down second if x <= 0
    take = np.stack([np.ones(len(y), dtype=bool), y == 0], axis=1)
    return np.repeat(np.arange(len(y)), take.sum(axis=1)), both[take]


def swept_down(vertices: np.ndarray, length_mm: float) -> np.ndarray:
    """The polygon swept by a translation of length_mm along -y (Minkowski sum with that segment)."""
    index, down = swept_pattern(vertices)
    out = vertices[index].copy()
    out[down, 1] -= length_mm
    return out


def polygon_sdf(vertices: np.ndarray, px, py):
    """Exact signed distance (mm) from points to a convex polygon, and the unit outward normal.

    Returns (sdf, nx, ny) with the shapes of px, py. One vertex is a point, two a segment.
    """
    px = np.asarray(px, dtype=float)[..., None]
    py = np.asarray(py, dtype=float)[..., None]
    vx, vy = vertices[:, 0], vertices[:, 1]
    ex = np.roll(vx, -1) - vx
    ey = np.roll(vy, -1) - vy
    length2 = ex * ex + ey * ey
    # Closest point on each edge (a zero-length edge is its vertex).
    t = np.clip(((px - vx) * ex + (py - vy) * ey) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    dx = px - (vx + t * ex)
    dy = py - (vy + t * ey)
    d = np.hypot(dx, dy)
    k = np.argmin(d, axis=-1)[..., None]
    dist = np.take_along_axis(d, k, -1)[..., 0]
    safe = np.where(dist > 0, dist, 1.0)
    nx = np.take_along_axis(dx, k, -1)[..., 0] / safe
    ny = np.take_along_axis(dy, k, -1)[..., 0] / safe
    if len(vertices) < 3:
        return dist, nx, ny
    # Inside a convex polygon the distance is that to the nearest edge line.
    inv = 1.0 / np.sqrt(np.where(length2 > 0, length2, 1.0))
    onx, ony = ey * inv, -ex * inv
    side = (px - vx) * onx + (py - vy) * ony
    side = np.where(length2 > 0, side, -np.inf)
    j = np.argmax(side, axis=-1)[..., None]
    inside_val = np.take_along_axis(side, j, -1)[..., 0]
    inside = inside_val < 0
    sdf = np.where(inside, inside_val, dist)
    nx = np.where(inside, onx[j[..., 0]], nx)
    ny = np.where(inside, ony[j[..., 0]], ny)
    return sdf, nx, ny
