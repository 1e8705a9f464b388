"""Gap between each link bar of the right finger and an object profile, for the simulator.

Same geometry as :mod:`.closing`: a bar is its centre segment grown by half its thickness
(rounded ends), the object a rounded convex polygon centred at (0, center_y_mm).

* A circle is one vertex grown by its radius, so the nearest point of a bar's centre segment is
  the projection of the centre onto it, clipped to the segment: closed form.
* Any other profile, bar clear of the polygon (the usual case: gaps near zero or positive):
  the distance between a segment and a convex polygon is the smallest of the distances of the
  segment's ends to the polygon and of the polygon's vertices to the segment: closed form.
  Whether they are clear is decided by separating axes (the polygon's edge normals and the
  segment's normal).
* A bar's centre segment crossing the polygon (deep penetration): the signed distance of a
  point to a convex set is convex along a segment, so its minimum is bracketed by a grid: each round evaluates GRID points across the bracket
  in one batched call and keeps the two grid cells around the smallest value (a convex
  function's minimum lies there), shrinking the bracket by GRID / 2 per round; ROUNDS rounds
  reach 1e-10 of the link length (the ends are grid points, so an end minimum is exact).

The simulator calls this at every flow iteration near an object, so it must be cheap: the
circle case is a few floating-point operations per link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..design import Dimensions
from .objects import Profile
from .shapes import polygon_sdf, profile_polygon

GRID = 65  # points per bracket round (odd: the bracket's midpoint is a grid point)
ROUNDS = 7  # (2 / 64) ** 7 < 1e-10


@dataclass(frozen=True)
class LinkContact:
    """gap_mm: signed bar-object distance (negative = penetration); point_xy: the bar's point
    nearest the object (palm frame, mm); normal_xy: unit vector from the object towards the bar."""

    link: str
    gap_mm: float
    point_xy: tuple[float, float]
    normal_xy: tuple[float, float]


def _bars(center_y_mm: float, theta1: float, theta2: float, d: Dimensions):
    """(start, vector, bar radius) of the proximal and distal bars' centre segments."""
    j1x, j1y = d.palm_length_mm / 2, 0.0
    v1 = (d.proximal_length_mm * math.cos(theta1), d.proximal_length_mm * math.sin(theta1))
    j2x, j2y = j1x + v1[0], j1y + v1[1]
    phi = theta1 + theta2
    v2 = (d.distal_length_mm * math.cos(phi), d.distal_length_mm * math.sin(phi))
    return (((j1x, j1y), v1, d.proximal_thickness_mm / 2),
            ((j2x, j2y), v2, d.distal_thickness_mm / 2))


def _circle_contact(link: str, start, vec, bar_r: float, cy: float, radius: float) -> LinkContact:
    """Closed form: the centre's projection onto the bar segment, clipped to its ends."""
    (ax, ay), (vx, vy) = start, vec
    t = ((0.0 - ax) * vx + (cy - ay) * vy) / (vx * vx + vy * vy)
    t = min(max(t, 0.0), 1.0)
    px, py = ax + t * vx, ay + t * vy
    dx, dy = px, py - cy
    dist = math.hypot(dx, dy)
    nx, ny = (dx / dist, dy / dist) if dist > 0 else (0.0, 0.0)
    return LinkContact(link, dist - radius - bar_r, (px - bar_r * nx, py - bar_r * ny), (nx, ny))


@dataclass(frozen=True, eq=False)
class _Polygon:
    """A convex polygon placed in the palm frame, with what every distance query to it needs
    (edges, outward normals, edge-line normals), computed once rather than per query: the same
    expressions as :func:`polygon_sdf` and the separating-axis test form them, so every
    distance is the same to the bit."""

    verts: np.ndarray  # (M, 2) counter-clockwise
    normals: np.ndarray  # (M, 2) outward edge normals, not unit
    offset: np.ndarray  # (M,) normals . verts
    vx: np.ndarray
    vy: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    length2: np.ndarray
    length2_safe: np.ndarray  # zero-length edges divide by 1
    onx: np.ndarray  # unit edge-line normals
    ony: np.ndarray

    @classmethod
    def of(cls, verts: np.ndarray) -> "_Polygon":
        e = np.roll(verts, -1, axis=0) - verts
        normals = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward for counter-clockwise order
        offset = np.einsum("ij,ij->i", normals, verts)
        vx, vy = verts[:, 0], verts[:, 1]
        ex = np.roll(vx, -1) - vx
        ey = np.roll(vy, -1) - vy
        length2 = ex * ex + ey * ey
        safe = np.where(length2 > 0, length2, 1.0)
        inv = 1.0 / np.sqrt(safe)
        return cls(verts, normals, offset, vx, vy, ex, ey, length2, safe, ey * inv, -ex * inv)

    def sdf(self, px: np.ndarray, py: np.ndarray):
        """:func:`polygon_sdf` of points px, py (1-D, at least 3 vertices): (sdf, nx, ny)."""
        px = px[:, None]
        py = py[:, None]
        vx, vy, ex, ey = self.vx, self.vy, self.ex, self.ey
        t = np.clip(((px - vx) * ex + (py - vy) * ey) / self.length2_safe, 0.0, 1.0)
        dx = px - (vx + t * ex)
        dy = py - (vy + t * ey)
        d = np.hypot(dx, dy)
        rows = np.arange(len(d))
        k = np.argmin(d, axis=-1)
        dist = d[rows, k]
        safe = np.where(dist > 0, dist, 1.0)
        nx = dx[rows, k] / safe
        ny = dy[rows, k] / safe
        side = (px - vx) * self.onx + (py - vy) * self.ony
        side = np.where(self.length2 > 0, side, -np.inf)
        j = np.argmax(side, axis=-1)
        inside_val = side[rows, j]
        inside = inside_val < 0
        return (np.where(inside, inside_val, dist), np.where(inside, self.onx[j], nx),
                np.where(inside, self.ony[j], ny))


def _separated(poly: _Polygon, a, b) -> bool:
    """Is the segment a-b clear of the convex polygon?"""
    normals, offset = poly.normals, poly.offset
    if np.any((normals @ a > offset) & (normals @ b > offset)):
        return True
    n = np.array([-(b - a)[1], (b - a)[0]])
    side = poly.verts @ n - n @ a
    return bool(np.all(side > 0) or np.all(side < 0))


def _clear_contact(verts, a, v, d_end, nx, ny):
    """(distance, nearest point on the segment, unit normal from the polygon) of a segment
    a + t v (t in [0, 1]) clear of the polygon, given its ends' signed distances and normals."""
    ends = (a, a + v)
    t = np.clip((verts - a) @ v / (v @ v), 0.0, 1.0)
    proj = a + t[:, None] * v
    diff = proj - verts
    d_vert = np.hypot(diff[:, 0], diff[:, 1])
    k = int(np.argmin(d_vert))
    i = int(np.argmin(d_end))
    if d_end[i] <= d_vert[k]:
        return float(d_end[i]), ends[i], np.array([nx[i], ny[i]])
    return float(d_vert[k]), proj[k], diff[k] / d_vert[k]


def _polygon_contacts(poly: _Polygon, rho, bars) -> list[LinkContact]:
    """Closed form for bars clear of the polygon (the ends of all of them in one distance
    query), else a bracketing grid search of the convex signed distance along the bars."""
    verts = poly.verts
    out = []
    deep = []
    clear = []
    for link, (start, vec, radius) in zip(("proximal", "distal"), bars):
        a, v = np.array(start), np.array(vec)
        if len(verts) >= 3 and _separated(poly, a, a + v):
            clear.append((len(out), link, a, v, radius))
            out.append(None)
        else:
            out.append(None)
            deep.append((link, start, vec, radius))
    if clear:
        ends = np.array([p for _i, _l, a, v, _r in clear for p in (a, a + v)])
        d_end, nx, ny = poly.sdf(ends[:, 0], ends[:, 1])
        for m, (i, link, a, v, radius) in enumerate(clear):
            e = slice(2 * m, 2 * m + 2)
            dist, p, n = _clear_contact(verts, a, v, d_end[e], nx[e], ny[e])
            out[i] = LinkContact(link, dist - rho - radius, (float(p[0] - radius * n[0]),
                                                            float(p[1] - radius * n[1])),
                                 (float(n[0]), float(n[1])))
    if deep:
        found = iter(_grid_contacts(verts, rho, deep))
        out = [c if c is not None else next(found) for c in out]
    return out


@lru_cache(maxsize=64)
def _placed_polygon(profile: Profile, center_y_mm: float) -> tuple[_Polygon, float]:
    """The profile's polygon centred at (0, center_y_mm), prepared, and its rounding radius."""
    verts, rho = profile_polygon(profile)
    return _Polygon.of(verts + np.array([0.0, center_y_mm])), rho


def _grid_contacts(verts, rho, bars) -> list[LinkContact]:
    """Bracketing grid search of the convex signed distance along the given bars at once."""
    names = [b[0] for b in bars]
    starts = np.array([b[1] for b in bars])
    vectors = np.array([b[2] for b in bars])
    radii = np.array([b[3] for b in bars])
    n_bars = len(bars)
    lo, hi = np.zeros(n_bars), np.ones(n_bars)
    steps = np.linspace(0.0, 1.0, GRID)
    rows = np.arange(n_bars)
    for _ in range(ROUNDS):
        t = lo[:, None] + (hi - lo)[:, None] * steps  # (2, GRID)
        p = starts[:, None, :] + t[..., None] * vectors[:, None, :]
        sdf = polygon_sdf(verts, p[..., 0], p[..., 1])[0]
        k = np.argmin(sdf, axis=1)
        lo = t[rows, np.maximum(k - 1, 0)]
        hi = t[rows, np.minimum(k + 1, GRID - 1)]
    best = t[rows, k]
    p = starts + best[:, None] * vectors
    sdf, nx, ny = polygon_sdf(verts, p[:, 0], p[:, 1])
    out = []
    for i, link in enumerate(names):
        gap = float(sdf[i] - rho - radii[i])
        point = (float(p[i, 0] - radii[i] * nx[i]), float(p[i, 1] - radii[i] * ny[i]))
        out.append(LinkContact(link, gap, point, (float(nx[i]), float(ny[i]))))
    return out


def link_contacts(profile: Profile, center_y_mm: float, theta1: float, theta2: float,
                  dimensions: Dimensions) -> tuple[LinkContact, LinkContact]:
    """(proximal, distal) contacts of the right finger at joint angles theta1, theta2 (rad)."""
    cy = float(center_y_mm)
    bars = _bars(cy, float(theta1), float(theta2), dimensions)
    if profile.shape == "circle":
        radius = profile.width_mm / 2
        prox, dist = (_circle_contact(link, s, v, r, cy, radius)
                      for link, (s, v, r) in zip(("proximal", "distal"), bars))
        return prox, dist
    poly, rho = _placed_polygon(profile, cy)
    prox, dist = _polygon_contacts(poly, rho, bars)
    return prox, dist
