"""Object profiles for the dimensional model (paper Sec. IV) and the object sets they come in.

A profile is the 2D cross-section of an object in the grasp plane: a circle, rectangle or
ellipse given by its width (along the closing direction, palm x) and height (along the
approach direction, palm y), in mm, or (from a mesh, :mod:`.meshes`) a convex polygon symmetric
about the approach axis. Each profile has a weight in the objective (the paper counts 50-60 mm
circles double) and a source note.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from ..errors import CadgenError

SHAPES = ("circle", "rectangle", "ellipse")  # what a CSV row may name
POLYGON = "polygon"  # a mesh's outline (vertices given)
MAX_SIZE_MM = 1000.0


@dataclass(frozen=True)
class Profile:
    """One object's 2D profile: width along palm x, height along the approach direction (mm)."""

    name: str
    shape: str
    width_mm: float
    height_mm: float
    weight: float = 1.0
    source: str = ""
    #: Polygon profiles only: vertices (x, y) about the centre, counter-clockwise, symmetric
    #: about x = 0, mm.
    vertices: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        _check_profile(self.shape, self.width_mm, self.height_mm, self.weight, self.name)
        if (self.shape == POLYGON) != (len(self.vertices) >= 3):
            raise CadgenError(f"{self.name}: a polygon profile needs 3 or more vertices, other shapes none")

    def turned(self) -> "Profile":
        """The same object approached along its width instead (width and height swapped; a
        polygon is turned by 90 deg and made symmetric about the new approach axis)."""
        if self.shape == POLYGON:
            verts = symmetric_hull([(y, x) for x, y in self.vertices])
            return Profile(self.name, POLYGON, self.height_mm, self.width_mm, self.weight, self.source, verts)
        return Profile(self.name, self.shape, self.height_mm, self.width_mm, self.weight, self.source)


def symmetric_hull(points) -> tuple[tuple[float, float], ...]:
    """Convex hull (counter-clockwise, centred on its bounding box) of points and their mirror
    images about x = 0: the smallest convex outline symmetric about the approach axis."""
    pts = np.asarray(points, dtype=float)
    pts = pts - (pts.max(axis=0) + pts.min(axis=0)) / 2
    pts = np.concatenate([pts, pts * np.array([-1.0, 1.0])])
    hull = ConvexHull(pts)
    return tuple((float(x), float(y)) for x, y in pts[hull.vertices])  # scipy: CCW in 2D


def _check_profile(shape, width, height, weight, where) -> None:
    if shape not in SHAPES and shape != POLYGON:
        raise CadgenError(f"{where}: shape = {shape!r}: must be one of {', '.join(SHAPES)}")
    for field, value in (("width_mm", width), ("height_mm", height)):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or not 0 < value <= MAX_SIZE_MM:
            raise CadgenError(f"{where}: {field} = {value!r}: must be a number in (0, {MAX_SIZE_MM:g}] mm")
    if shape == "circle" and width != height:
        raise CadgenError(f"{where}: circle width_mm = {width:g} and height_mm = {height:g}: "
                          "a circle needs equal width and height (use 'ellipse' otherwise)")
    if not isinstance(weight, (int, float)) or not math.isfinite(weight) or weight < 0:
        raise CadgenError(f"{where}: weight = {weight!r}: must be a finite number >= 0")


def parse_object(spec: str) -> Profile:
    """A profile from "circle:60", "rectangle:50x80" or "ellipse:40x60" (width x height, mm)."""
    allowed = "expected 'circle:D', 'rectangle:WxH' or 'ellipse:WxH' with sizes in mm"
    text = spec.strip()
    shape, sep, size = text.partition(":")
    shape = shape.strip().lower()
    if not sep or shape not in SHAPES:
        raise CadgenError(f"object = {spec!r}: {allowed}")
    parts = size.lower().split("x")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        raise CadgenError(f"object = {spec!r}: {allowed}") from None
    if shape == "circle":
        if len(numbers) != 1:
            raise CadgenError(f"object = {spec!r}: a circle takes one diameter ('circle:60')")
        numbers = numbers * 2
    elif len(numbers) != 2:
        raise CadgenError(f"object = {spec!r}: a {shape} takes width x height ('{shape}:50x80')")
    return Profile(text, shape, numbers[0], numbers[1], 1.0, "command line")


def paper_object_space() -> tuple[Profile, ...]:
    """The paper's region of interest (Sec. IV-A), approached along the profile height.

    Circles 40-90 mm sampled every 1 mm (51 samples; 50-60 mm weighted 2, total weight 62) and
    rectangles 40-100 mm in 10 mm steps in width and height (49 samples, weight 1).
    """
    out = []
    for d in range(40, 91):
        out.append(Profile(f"circle {d}", "circle", float(d), float(d), 2.0 if 50 <= d <= 60 else 1.0,
                           "paper Sec. IV-A object space"))
    for w in range(40, 101, 10):
        for h in range(40, 101, 10):
            out.append(Profile(f"rectangle {w}x{h}", "rectangle", float(w), float(h), 1.0,
                               "paper Sec. IV-A object space"))
    return tuple(out)
