"""The as-built flexor: the taut line through the built parts' channels at any pose (mm, rad).

The flexor runs in one plane (the flexor plane z_flexor of the joint layout) through all three
parts. At a pose (theta1, theta2) the printed parts are placed in the palm frame, each part's
solid is cut at the flexor plane and its section grown by half the line's diameter (the line's
centre line keeps that far from any material). The taut line is then the shortest path for the
centre line from the motor's side of the palm's bore to the knot's seat in the distal link,
avoiding the grown sections: a polyline whose corners are corners of the grown sections
(visibility graph over the locally convex corners, Dijkstra). The line's tension acts on a
joint's outer body along the segment that crosses the joint (from the last corner on the inner
body to the first on the outer body), so the joint's flexor moment arm is that segment's signed
distance from the joint (positive = flexion, the model's sign).

The path is found from the solids alone. The exits' design only places the line's two ends and
the two threading points on the bores' axes (:func:`line_ends`); the routing points serve to say
where the line leaves each part (distance from t_i) and to keep the search small (corners within
CORRIDOR_MM of the model's path and of the mandrels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as MplPath
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from manifold3d import CrossSection, JoinType, Manifold

from ..design import Design
from ..errors import StageError
from ..kinetics.torques import routing_points
from .exits import line_of, post_shift
from .layout import PALM_BASE_DEPTH_MM
from .parts import ROUTE_LEAD_MM, flexor_exits

#: Corners farther than this from the model's path (and the mandrels) are not considered (mm).
CORRIDOR_MM = 5.0
#: Length of the barrier behind each mandrel (mm).
BARRIER_MM = 200.0
#: Segments of a full circle when growing the sections by the line's radius.
GROW_SEGMENTS = 24
#: The line's start below the palm's bottom face, on the bore's axis (mm).
START_BELOW_MM = 3.0
#: Vertices closer than this to their neighbours' line (or to a neighbour) are dropped (mm).
SIMPLIFY_MM = 1e-5
#: Tolerance of the orientation tests (mm^2).
EPS = 1e-9

PARTS = ("palm", "proximal_link", "distal_link")


@dataclass(frozen=True)
class Sections:
    """Each part's flexor-plane section grown by the line's radius, as polygons in the part frame,
    and where the line starts (palm) and ends (distal link) in those frames."""

    polygons: dict[str, list[np.ndarray]]
    start: np.ndarray  # palm frame: below the palm's bore, on the motor's side
    end: np.ndarray  # distal frame: inside the anchor bore, at the knot's seat
    via_palm: np.ndarray  # palm frame: the middle of the palm's bore (the line is threaded there)
    via_proximal: np.ndarray  # proximal frame: the middle of the proximal link's bore


@dataclass(frozen=True)
class LinePath:
    """The taut line at one pose (palm frame)."""

    theta1: float
    theta2: float
    points: np.ndarray  # (n, 2) the polyline from start to end
    owners: tuple[str, ...]  # part of each point ("start"/"end" for the ends)
    arm1_mm: float
    arm2_mm: float
    length_mm: float
    leave_mm: dict[str, float]  # distance from t_i of where the line leaves / meets its part
    passes_mm: dict[str, float]  # distance of the line from t_i (0: it runs through the point)


def grow(section: CrossSection, radius_mm: float) -> list[np.ndarray]:
    """Polygons of ``section`` grown by ``radius_mm`` (round corners), without repeated or
    collinear vertices (the corner tests of the search need distinct neighbours)."""
    grown = section.offset(radius_mm, JoinType.Round, 2.0, GROW_SEGMENTS).simplify(SIMPLIFY_MM)
    out = []
    for p in grown.to_polygons():
        p = np.asarray(p, dtype=float)
        keep = np.hypot(*(p - np.roll(p, 1, axis=0)).T) > SIMPLIFY_MM
        p = p[keep]
        if len(p) >= 3:
            out.append(p)
    return out


def sections_from_solids(solids: dict[str, Manifold], *, z_mm: float, tendon_d_mm: float, ends) -> Sections:
    """:class:`Sections` of the built solids (part frames) cut at the flexor plane ``z_mm``;
    ``ends`` = (start, end, via_palm, via_proximal) of :func:`line_ends`."""
    polys = {name: grow(solids[name].slice(z_mm), tendon_d_mm / 2) for name in PARTS}
    start, end, v0, v1 = (np.asarray(p, float) for p in ends)
    return Sections(polygons=polys, start=start, end=end, via_palm=v0, via_proximal=v1)


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def placements(design: Design, theta1: float, theta2: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(rotation, translation) from each part's frame to the palm frame at the pose."""
    d = design.dimensions
    j1 = np.array([d.palm_length_mm / 2, 0.0])
    j2 = j1 + d.proximal_length_mm * np.array([math.cos(theta1), math.sin(theta1)])
    return {"palm": (np.eye(2), np.zeros(2)), "proximal_link": (_rot(theta1), j1),
            "distal_link": (_rot(theta1 + theta2), j2)}


def _model_route(design: Design, theta1: float, theta2: float, start, end) -> list[np.ndarray]:
    """The model's t0..t3 at the pose with the line's ends: the corridor's spine (palm frame)."""
    p = np.array(design.kinetic_vector(), dtype=float)
    lengths = np.array([design.dimensions.palm_length_mm, design.dimensions.proximal_length_mm,
                        design.dimensions.distal_length_mm])
    _j1, _j2, pts = routing_points(p, lengths, np.array([theta1]), np.array([theta2]))
    return [np.asarray(start)] + [np.array([float(x[0, 0]), float(y[0, 0])]) for x, y in pts] + [np.asarray(end)]


def _dist_to_polyline(pts: np.ndarray, line: list[np.ndarray]) -> np.ndarray:
    best = np.full(len(pts), np.inf)
    for a, b in zip(line[:-1], line[1:]):
        ab = b - a
        t = np.clip(((pts - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(pts - (a + t[:, None] * ab)).T))
    return best


def _inside_any(pts: np.ndarray, polys: list[np.ndarray]) -> np.ndarray:
    """Even-odd point in polygon over a set of polygons (a grown section with its holes)."""
    count = np.zeros(len(pts), dtype=int)
    for poly in polys:
        count += MplPath(poly).contains_points(pts, radius=0.0)
    return count % 2 == 1


def solve(design: Design, sections: Sections, theta1: float, theta2: float) -> LinePath:
    """The taut line at (theta1, theta2): see the module docstring."""
    place = placements(design, theta1, theta2)
    rot_p, tr_p = place["proximal_link"]
    rot_d, tr_d = place["distal_link"]
    start, end = sections.start, rot_d @ sections.end + tr_d
    via0 = sections.via_palm
    via1 = rot_p @ sections.via_proximal + tr_p
    route = _model_route(design, theta1, theta2, start, end)
    d = design.dimensions
    j1 = np.array([d.palm_length_mm / 2, 0.0])
    j2 = tr_d
    world = {name: [poly @ place[name][0].T + place[name][1] for poly in sections.polygons[name]] for name in PARTS}
    legs = [(start, via0, [start, via0], []),
            (via0, via1, [via0, route[1], route[2], via1], [(j1, design.mandrels.r1_mm, route[1], route[2])]),
            (via1, end, [via1, route[3], route[4], end], [(j2, design.mandrels.r2_mm, route[3], route[4])])]
    pts, who, total = [start], ["start"], 0.0
    ends = ("palm", "proximal_link", "end")
    for k, (a, b, spine, mandrels) in enumerate(legs):
        leg, leg_who, length = _shortest(a, b, spine, mandrels, world, theta1, theta2)
        pts += list(leg[1:])
        who += list(leg_who[1:-1]) + [ends[k]]
        total += length
    pts = np.array(pts)
    who = tuple(who)
    arm1 = _crossing_arm(pts, who, ("start", "palm"), ("proximal_link", "distal_link", "end"), j1)
    arm2 = _crossing_arm(pts, who, ("start", "palm", "proximal_link"), ("distal_link", "end"), j2)
    t = [np.asarray(p) for p in route[1:5]]
    leave = {"t0": _last_of(pts, who, ("palm",), t[0]), "t1": _first_of(pts, who, ("proximal_link",), t[1]),
             "t2": _last_of(pts, who, ("proximal_link",), t[2]), "t3": _first_of(pts, who, ("distal_link",), t[3])}
    passes = {f"t{i}": float(_dist_to_polyline(t[i][None, :], list(pts))[0]) for i in range(4)}
    return LinePath(theta1=theta1, theta2=theta2, points=pts, owners=who, arm1_mm=arm1, arm2_mm=arm2,
                    length_mm=total, leave_mm=leave, passes_mm=passes)


def _shortest(start, end, spine, mandrels, world, theta1, theta2):
    """Shortest path start -> end among the grown sections ``world`` (palm frame), over the
    corners within CORRIDOR_MM of ``spine`` and of the mandrels: (points, owners, length)."""
    verts, prev, nxt, owner, edges_a, edges_b = [], [], [], [], [], []
    for name in PARTS:
        for poly in world[name]:
            a = np.roll(poly, 1, axis=0)
            b = np.roll(poly, -1, axis=0)
            edges_a.append(poly)
            edges_b.append(b)
            turn = (poly[:, 0] - a[:, 0]) * (b[:, 1] - poly[:, 1]) - (poly[:, 1] - a[:, 1]) * (b[:, 0] - poly[:, 0])
            near = _dist_to_polyline(poly, spine) <= CORRIDOR_MM
            for c, r, _p, _q in mandrels:
                near |= np.hypot(*(poly - c).T) <= r + CORRIDOR_MM
            keep = (turn > EPS) & near
            verts.append(poly[keep])
            prev.append(a[keep])
            nxt.append(b[keep])
            owner += [name] * int(keep.sum())
    v = np.vstack(verts)
    va, vb = np.vstack(prev), np.vstack(nxt)
    ea, eb = np.vstack(edges_a), np.vstack(edges_b)
    # Corners inside another part's grown section are not free.
    free = np.ones(len(v), dtype=bool)
    own = np.array(owner)
    for name in PARTS:
        other = own != name
        if other.any():
            free[other] &= ~_inside_any(v[other], world[name])
    v, va, vb, own = v[free], va[free], vb[free], own[free]
    nodes = np.vstack([np.asarray(start)[None, :], v, np.asarray(end)[None, :]])
    n = len(nodes)
    owners = ("start",) + tuple(own) + ("end",)
    # Candidate edges: every pair, locally tangent at both corners (the ends are free points).
    w = nodes[None, :, :] - nodes[:, None, :]  # (n, n, 2) from i to j
    ok = np.ones((n, n), dtype=bool)
    np.fill_diagonal(ok, False)
    ca = w[1:-1, :, 0] * (va[:, None, 1] - nodes[1:-1, None, 1]) - w[1:-1, :, 1] * (va[:, None, 0] - nodes[1:-1, None, 0])
    cb = w[1:-1, :, 0] * (vb[:, None, 1] - nodes[1:-1, None, 1]) - w[1:-1, :, 1] * (vb[:, None, 0] - nodes[1:-1, None, 0])
    tangent = ca * cb >= -EPS
    ok[1:-1, :] &= tangent
    ok[:, 1:-1] &= tangent.T
    iu, ju = np.nonzero(np.triu(ok, 1))
    # Blocking: a proper crossing with any grown-section edge in reach of the candidates.
    lo, hi = nodes.min(axis=0) - 1.0, nodes.max(axis=0) + 1.0
    sel = ~(((ea < lo) & (eb < lo)).any(axis=1) | ((ea > hi) & (eb > hi)).any(axis=1))
    ea, eb = ea[sel], eb[sel]
    # The line is threaded past each mandrel on its inner side (the joint on the line's right) and
    # cannot pass through the disc to the other side: a barrier from the joint to the right of the
    # span's overall direction keeps the path in that class.
    for c, _r, p, q in mandrels:
        u = (q - p) / max(float(np.linalg.norm(q - p)), 1e-9)
        away = np.array([u[1], -u[0]])
        ea = np.vstack([ea, c[None, :]])
        eb = np.vstack([eb, (c + away * BARRIER_MM)[None, :]])
    visible = np.ones(len(iu), dtype=bool)
    for k in range(0, len(iu), 128):
        visible[k:k + 128] = ~_crosses(nodes[iu[k:k + 128]], nodes[ju[k:k + 128]], ea, eb)
    iu, ju = iu[visible], ju[visible]
    lengths = np.hypot(*(nodes[ju] - nodes[iu]).T)
    graph = csr_matrix((lengths, (iu, ju)), shape=(n, n))
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[n - 1]):
        raise StageError("build", f"flexor: no free path for the line through the parts at theta1 ="
                                  f" {math.degrees(theta1):.1f} deg, theta2 = {math.degrees(theta2):.1f} deg")
    order = [n - 1]
    while order[-1] != 0:
        order.append(int(pred[order[-1]]))
    order = order[::-1]
    return nodes[order], tuple(str(owners[i]) for i in order), float(dist[n - 1])


def _crosses(p, q, ea, eb) -> np.ndarray:
    """Whether each segment p[k] -> q[k] properly crosses any edge ea[m] -> eb[m]."""
    def orient(a, b, c):
        return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])

    P, Q = p[:, None, :], q[:, None, :]
    A, B = ea[None, :, :], eb[None, :, :]
    d1, d2 = orient(P, Q, A), orient(P, Q, B)
    d3, d4 = orient(A, B, P), orient(A, B, Q)
    hit = (((d1 > EPS) & (d2 < -EPS)) | ((d1 < -EPS) & (d2 > EPS))) & \
          (((d3 > EPS) & (d4 < -EPS)) | ((d3 < -EPS) & (d4 > EPS)))
    return hit.any(axis=1)


def _crossing_arm(pts, who, inner, outer, joint) -> float:
    """Moment arm about ``joint`` of the segment from the last point on the inner bodies to the
    first point on the outer bodies: the moment of a unit tension at its outer end pulling back
    along it, (B - O) x (A - B) / |AB| (the model's sign: flexion positive)."""
    k = next(i for i, o in enumerate(who) if o in outer)
    a, b = pts[k - 1], pts[k]
    return float(((b[0] - joint[0]) * (a[1] - b[1]) - (b[1] - joint[1]) * (a[0] - b[0])) / np.linalg.norm(b - a))


def _last_of(pts, who, parts, target) -> float:
    idx = [i for i, o in enumerate(who) if o in parts]
    return float(np.linalg.norm(pts[idx[-1]] - target)) if idx else float("nan")


def _first_of(pts, who, parts, target) -> float:
    idx = [i for i, o in enumerate(who) if o in parts]
    return float(np.linalg.norm(pts[idx[0]] - target)) if idx else float("nan")


def line_ends(design: Design, geo) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the line comes from, where it is tied and where it is threaded, on the bores' axes:
    (palm frame) START_BELOW_MM below the palm's bottom face on the motor's side; (distal frame)
    the knot's seat; (palm frame) the middle of the palm's bore; (proximal frame) the middle of
    the proximal link's bore. A taut line threaded through the bores passes within half the
    clearance of their axes, so the threading points fix which way it runs round the parts
    without changing the spans between the exits."""
    ex = flexor_exits(design, geo)
    clear = design.fabrication.channel_clearance_mm

    def axis(name, p):
        return np.asarray(p) + post_shift(ex[name], ex[name].channel_dir, clear)

    p0, g0 = line_of(ex["t0"])
    bottom = -design.dimensions.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    run = (p0[1] - bottom) / max(g0[1], 1e-6)
    start = axis("t0", p0 - g0 * (run + START_BELOW_MM / max(g0[1], 1e-6)))
    via0 = axis("t0", p0 - g0 * (run / 2))
    p3, g3 = line_of(ex["t3"])
    end = axis("t3", p3 - g3 * (ROUTE_LEAD_MM - 0.1))
    via1 = (axis("t1", ex["t1"].channel_point) + axis("t2", ex["t2"].channel_point)) / 2
    return start, end, via0, via1
