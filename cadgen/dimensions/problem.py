"""Dimensional optimization (paper Sec. IV) as a problem for the shared engine.

Parameters: :data:`cadgen.design.DIMENSION_PARAMS` (L0, w0, L1, w1, L2, w2), mm. Bounds come
from the template's ``[bounds]`` when given, else :data:`DEFAULT_BOUNDS`. Objective: the
weighted count of objects not enveloped plus the margin term (< 1, see
:class:`.coverage.Coverage`). Feasible: the kinetic design's mandrels still fit the links
(radius at most half the thinner neighbouring link), the open fingers do not touch, and the
closed fingers (the last fingertip pose: distal links upright) do not pass through each other:
their distal joints stay at least the meeting radius (the printed knuckle's, passed in by the
caller) and half the thicker link from the symmetry plane; and the routing points, moved with
their links (:func:`moved_routing`), stay outside the mandrels of their joints. Given the layout's room
(:func:`cadgen.geometry.link_room.link_room`), the rules the printed parts add are feasibility
too: the palm's extensor pocket clear of the J1 mandrel slot, the proximal link clear of the
palm's base at every J1 angle (:mod:`cadgen.geometry.link_room`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..design import DIMENSION_PARAMS, Design, Routing
from ..geometry.link_room import LinkRoom, dimension_room_violation
from ..limits import channel_radius_mm
from ..optimize.engine import Problem
from .coverage import DEPTH_TOL_MM, band_score, open_theta1, prepare, score
from .limits import limits_violation
from .objects import paper_object_space

#: Depth spacing of the band search in the optimizer (the report measures at DEPTH_TOL_MM): a
#: band measured on it is never wider than the true band, and the search stays affordable.
BAND_SEARCH_TOL_MM = 1.0

DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "L0": (20.0, 100.0), "w0": (5.0, 14.0),
    "L1": (20.0, 100.0), "w1": (5.0, 14.0),
    "L2": (20.0, 100.0), "w2": (5.0, 14.0),
}


def dimension_bounds(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) in DIMENSION_PARAMS order: the template's bounds, else the defaults."""
    pairs = [design.bound(n, DEFAULT_BOUNDS[n]) for n in DIMENSION_PARAMS]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def dimension_violation(design: Design, X: np.ndarray, *, room: LinkRoom | None = None) -> np.ndarray:
    """(N,) mm by which each row breaks the fit rules (0 = feasible); ``room``: the printed
    parts' layout (its knuckles meet at the symmetry plane; its rules for the mandrel radius r1
    the kinetic search starts from), None for the bar model alone."""
    X = np.atleast_2d(X)
    meet_radius_mm = 0.0 if room is None else room.knuckle_r_mm
    m = design.mandrels
    w0, w1, w2 = X[:, 1], X[:, 3], X[:, 5]
    v = np.maximum(2 * m.r1_mm - np.minimum(w0, w1), 0.0)
    v += np.maximum(2 * m.r2_mm - np.minimum(w1, w2), 0.0)
    v += np.maximum(2 * m.constraint_r_mm - np.minimum(w1, w2), 0.0)
    # The open fingers must not touch each other: half the palm beyond the thicker link's half.
    v += np.maximum(np.maximum(w1, w2) / 2 - X[:, 0] / 2, 0.0)
    # The closed fingers must not pass through each other (the fingertip pose set ends there).
    closed = math.radians(design.model.fingertip_theta1_deg[1])
    x_j2 = X[:, 0] / 2 + X[:, 2] * math.cos(closed)
    v += np.maximum(np.maximum(np.maximum(w1, w2) / 2, meet_radius_mm) - x_j2, 0.0)
    if room is not None:
        v += dimension_room_violation(room, X, r1_mm=design.mandrels.r1_mm)
    return v + routing_violation(design, X) + limits_violation(design, X)


def dimension_problem(design: Design, profiles=None, *, both_approaches: bool = False,
                      tol_mm: float = DEPTH_TOL_MM, depth="free", min_band_mm: float = 0.0,
                      room: LinkRoom | None = None) -> Problem:
    """The engine problem over the six link dimensions, objects default to the paper's space.

    With a band requirement (``min_band_mm`` > 0 or a stated depth) the objective counts the
    objects whose depth band under ``depth`` is narrower than ``min_band_mm`` (measured every
    :data:`BAND_SEARCH_TOL_MM`); otherwise any enveloping depth counts (the paper's count).
    The robot's size limits (``[robot]``) are constraints; ``room``: see
    :func:`dimension_violation`.
    """
    prepared = prepare(paper_object_space() if profiles is None else profiles,
                       both_approaches=both_approaches)
    theta_open = open_theta1(design)
    banded = min_band_mm > 0 or depth != "free"

    def one(x) -> float:
        if banded:
            return sum(band_score(x, theta_open, prepared, depth=depth, min_band_mm=min_band_mm,
                                  tol_mm=max(tol_mm, BAND_SEARCH_TOL_MM)))
        return sum(score(x, theta_open, prepared, tol_mm=tol_mm))

    def objective(X: np.ndarray) -> np.ndarray:
        return np.array([one(x) for x in np.atleast_2d(X)])

    lower, upper = dimension_bounds(design)
    x0 = np.clip(np.array(design.dimension_vector()), lower, upper)
    return Problem(DIMENSION_PARAMS, lower, upper, objective,
                   violation=lambda X: dimension_violation(design, X, room=room), x0=x0)


#: Routing point, the link index its x scales with (0 palm, 2 proximal, 4 distal) and the joints
#: of its link as (mandrel radius name, joint x in the point's frame as a multiple of the link's
#: length): the frames of :func:`cadgen.limits.check_routing_clearance`.
_ROUTING = (("t0_mm", 0, (("r1_mm", 0.0),)),
            ("t1_mm", 2, (("r1_mm", -1.0), ("r2_mm", 0.0))),
            ("t2_mm", 2, (("r1_mm", -1.0), ("r2_mm", 0.0))),
            ("t3_mm", 4, (("r2_mm", -1.0),)))


def moved_routing(design: Design, X) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Routing points (x (N,), y (N,)) after the dimension rows X: x scaled with its link's
    length (t0 with the palm, t1 and t2 with the proximal link, t3 with the distal link) so they
    stay on the links; y clamped to what the new thicknesses allow (half the thickness plus
    fabrication.max_boss_mm)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    old = design.dimension_vector()
    boss = design.fabrication.max_boss_mm
    out = {}
    for key, i, _joints in _ROUTING:
        px, py = getattr(design.routing, key)
        limit = X[:, i + 1] / 2 + boss
        out[key] = (px * X[:, i] / old[i], np.clip(py, -limit, limit))
    return out


def routing_violation(design: Design, X) -> np.ndarray:
    """(N,) mm by which the moved routing points come closer to a joint of their link than its
    mandrel radius plus the channel radius (the rule every design keeps:
    :func:`cadgen.limits.check_routing_clearance`)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    ch = channel_radius_mm(design.fabrication)
    v = np.zeros(len(X))
    for key, i, joints in _ROUTING:
        x, y = moved_routing(design, X)[key]
        for radius_name, at in joints:
            need = getattr(design.mandrels, radius_name) + ch
            v += np.maximum(need - np.hypot(x - at * X[:, i], y), 0.0)
    return v


def apply_dimensions(design: Design, x) -> Design:
    """The design with new link dimensions, its routing points moved with them
    (:func:`moved_routing`) and its other kinetic parameters kept."""
    new = [float(v) for v in x]
    moved = moved_routing(design, [new])
    routing = Routing(*((float(mx[0]), float(my[0])) for mx, my in (moved[k] for k, _i, _j in _ROUTING)))
    return dataclasses.replace(design, routing=routing).with_dimension_vector(new)
