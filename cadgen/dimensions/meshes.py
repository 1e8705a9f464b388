"""An object's profile from a triangle mesh (STL, OBJ, PLY, read with trimesh).

The fingers wrap around the object's *height axis*: it lies along the finger joint axes, as a
can's or bottle's axis does when it is grasped around its body. The profile is the outline the
fingers meet, seen looking along that axis: the convex hull of the mesh projected onto the
plane of the other two axes (a bar of the finger only ever touches that hull). Its width lies
along the first of the other two mesh axes (cyclic order: height z gives width x, height y gives
width z, height x gives width y) and its height along the second; the coverage tries both
approaches of a user's set, so which is which changes no result.

Default height axis: the mesh's longest axis (of its axis-aligned bounding box). A sidecar
``<mesh>.toml`` (keys ``name``, ``height_axis`` = "x" | "y" | "z", ``weight``, ``units``) or a CSV
row's ``height_axis`` column says otherwise.

The outline becomes the exact profile where it is one: a circle when every hull vertex lies on
one circle about the outline's centre and the vertices are dense on it (a tessellated cylinder's
are; the corners of a box turned about its height axis lie on one circle too, but far apart),
a rectangle when
the hull fills its bounding box (a box); otherwise a convex polygon made symmetric about the
approach axis (the closing model's objects are symmetric) and, above ``MAX_POLYGON_VERTICES``,
replaced by the circumscribed polygon of that many support lines (it contains the outline).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

from ..errors import CadgenError
from .objects import POLYGON, Profile, symmetric_hull

MESH_SUFFIXES = (".stl", ".obj", ".ply")
UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}
AXES = ("x", "y", "z")
#: A mesh whose largest size falls outside this range is most likely in other units.
PLAUSIBLE_SIZE_MM = (5.0, 1000.0)
CIRCLE_TOL = 1e-3  # hull vertex radii may differ by this fraction of the radius
CIRCLE_SAGITTA = 0.01  # deepest side of a circle's polygon, as a fraction of the radius
RECTANGLE_FILL = 0.999  # hull area / bounding-box area above which the outline is a rectangle
MAX_POLYGON_VERTICES = 64


def _load_mesh(path: Path) -> trimesh.Trimesh:
    """The mesh at path, or one clear error line (unreadable, empty, not watertight)."""
    try:
        mesh = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types for one cause: unreadable
        raise CadgenError(f"{path}: unreadable mesh ({type(exc).__name__}: {str(exc)[:80]}): "
                          f"must be a valid {'/'.join(s[1:].upper() for s in MESH_SUFFIXES)} file") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise CadgenError(f"{path}: empty mesh (no triangles): the object mesh must hold a closed surface")
    if not mesh.is_watertight:
        raise CadgenError(f"{path}: mesh is not watertight ({len(mesh.faces)} triangles, open edges): "
                          "the object mesh must be a closed surface")
    return mesh


def mesh_profile(path: str | Path, *, units: str = "mm", height_axis: str | None = None,
                 name: str | None = None, weight: float = 1.0) -> Profile:
    """The profile of the mesh at ``path`` (see the module docstring). ``units`` is the mesh's
    length unit; ``height_axis`` None means the longest axis."""
    path = Path(path)
    if units not in UNITS_MM:
        raise CadgenError(f"--units = {units!r}: must be one of {', '.join(UNITS_MM)}")
    mesh = _load_mesh(path)
    vertices = np.asarray(mesh.vertices, dtype=float) * UNITS_MM[units]
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    size = float(extent.max())
    lo, hi = PLAUSIBLE_SIZE_MM
    if not lo <= size <= hi:
        raise CadgenError(f"{path}: object is {size:.4g} mm at its largest in {units}: outside "
                          f"{lo:g} mm .. {hi / 1000:g} m, so the mesh is most likely in other units; "
                          f"give --units (one of {', '.join(UNITS_MM)})")
    if height_axis is None:
        axis = int(np.argmax(extent))
    elif height_axis in AXES:
        axis = AXES.index(height_axis)
    else:
        raise CadgenError(f"{path}: height_axis = {height_axis!r}: must be one of {', '.join(AXES)}")
    across = ((axis + 1) % 3, (axis + 2) % 3)
    outline = symmetric_hull(vertices[:, across])
    label = name or path.stem
    source = (f"mesh {path.name} ({units}), height axis {AXES[axis]} "
              f"{extent[axis]:.4g} mm, outline in {AXES[across[0]]}{AXES[across[1]]}")
    return outline_profile(outline, name=label, weight=weight, source=source)


def outline_profile(outline, *, name: str, weight: float, source: str) -> Profile:
    """A circle, rectangle or polygon profile from a convex outline symmetric about x = 0
    (vertices counter-clockwise about its bounding-box centre, mm)."""
    pts = np.asarray(outline, dtype=float)
    width, height = (float(v) for v in pts.max(axis=0) - pts.min(axis=0))
    radii = np.hypot(pts[:, 0], pts[:, 1])
    angles = np.sort(np.arctan2(pts[:, 1], pts[:, 0]))
    gap = float(np.max(np.diff(np.concatenate([angles, angles[:1] + 2 * math.pi]))))
    # A circle: every vertex on one circle, and no side cutting deeper into it than CIRCLE_SAGITTA
    # of its radius (a cylinder of >= 23 sections; a turned box's corners also lie on one circle).
    if (radii.max() - radii.min() <= CIRCLE_TOL * radii.max()
            and 1.0 - math.cos(gap / 2) <= CIRCLE_SAGITTA):
        d = float(2 * radii.max())
        return Profile(name, "circle", d, d, weight, source + ", a circle")
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    if area >= RECTANGLE_FILL * width * height:
        return Profile(name, "rectangle", width, height, weight, source + ", a rectangle")
    if len(pts) > MAX_POLYGON_VERTICES:
        pts = np.asarray(_circumscribed(pts, MAX_POLYGON_VERTICES))
        width, height = (float(v) for v in pts.max(axis=0) - pts.min(axis=0))
    return Profile(name, POLYGON, width, height, weight, source + f", a {len(pts)}-gon",
                   tuple((float(a), float(b)) for a, b in pts))


def _circumscribed(points: np.ndarray, n: int) -> tuple[tuple[float, float], ...]:
    """The polygon of n support lines of a point set at directions (k + 1/2) 2 pi / n: it
    contains the set, and is symmetric about x = 0 when the set is (the directions are)."""
    phi = (np.arange(n) + 0.5) * 2 * math.pi / n
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    h = (points @ u.T).max(axis=0)
    # Vertex k is where support lines k and k + 1 meet (solve u_k . p = h_k, u_k1 . p = h_k1).
    u1, h1 = np.roll(u, -1, axis=0), np.roll(h, -1)
    det = u[:, 0] * u1[:, 1] - u[:, 1] * u1[:, 0]
    px = (h * u1[:, 1] - h1 * u[:, 1]) / det
    py = (u[:, 0] * h1 - u1[:, 0] * h) / det
    return tuple((float(a), float(b)) for a, b in zip(px, py))
