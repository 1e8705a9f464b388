"""Validity gate of the printed parts, run before anything is written.

Checks, per part: manifold status OK, trimesh ``is_volume``, one body; and, measured on the
mesh, that every flexor routing point lies in an empty bore surrounded by the minimum wall
(points on rings of radius bore + 0.1 ... bore + wall in the plane normal to the bore are inside
the solid), and likewise around the joints' pin holes, bearing seats and spring pockets. The
walls of the other channels and bores are measured in :mod:`cadgen.geometry.channels`. A
failure raises :class:`~cadgen.errors.StageError` naming the part and the feature.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh
from manifold3d import Error, Manifold

from ..design import Design
from ..errors import StageError
from ..kinetics.travel import open_pose
from .assembly import joint_hardware, mandrel_frames
from .inside import contains
from .layout import joint_ranges
from .joint import pocket_top
from .mandrel import key_extent, mandrel_layout
from .parts import Hardware, _aux_lines_proximal, geometry, leg_angles


def to_trimesh(solid: Manifold) -> trimesh.Trimesh:
    """The solid's mesh as a trimesh (vertices in mm), without merging or reordering."""
    mesh = solid.to_mesh()
    return trimesh.Trimesh(vertices=np.asarray(mesh.vert_properties)[:, :3],
                           faces=np.asarray(mesh.tri_verts), process=False)


def check_solid(name: str, solid: Manifold) -> trimesh.Trimesh:
    """Manifold status, is_volume and a single body; returns the mesh."""
    if solid.status() != Error.NoError:
        raise StageError("build", f"{name}: manifold status {solid.status().name}")
    if solid.is_empty():
        raise StageError("build", f"{name}: the solid is empty")
    bodies = len(solid.decompose())
    if bodies != 1:
        raise StageError("build", f"{name}: {bodies} separate bodies (expected one printable body)")
    mesh = to_trimesh(solid)
    if not mesh.is_volume:
        raise StageError("build", f"{name}: mesh is not a closed, consistently wound volume")
    return mesh


def routing_points(design: Design) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """Per routing point: (part, point in the part's frame, bore direction), flexor plane."""
    r, d = design.routing, design.dimensions
    L1, L2, j1 = d.proximal_length_mm, d.distal_length_mm, d.palm_length_mm / 2
    p1 = np.array([L1 + r.t1_mm[0], r.t1_mm[1]])
    p2 = np.array([L1 + r.t2_mm[0], r.t2_mm[1]])
    p3 = np.array([L2 + r.t3_mm[0], r.t3_mm[1]])
    e = np.array(design.model.flexor_entry, dtype=float)
    return {
        "t0": ("palm", np.array([j1 + r.t0_mm[0], r.t0_mm[1]]), e / np.linalg.norm(e)),
        "t1": ("proximal_link", p1, (p2 - p1) / np.linalg.norm(p2 - p1)),
        "t2": ("proximal_link", p2, (p2 - p1) / np.linalg.norm(p2 - p1)),
        "t3": ("distal_link", p3, p3 / np.linalg.norm(p3)),
    }


def ring_points(center, axis, radius: float, n: int = 16) -> np.ndarray:
    """n points on a circle of ``radius`` about ``center`` (3D) in the plane normal to ``axis``."""
    return rings(np.asarray(center, float)[None, :], np.asarray(axis, float)[None, :], radius, n)


def rings(centers, axes, radius, n: int = 16) -> np.ndarray:
    """:func:`ring_points` about each of ``centers`` ((m, 3)) normal to its row of ``axes``, of
    ``radius`` (one, or one per ring), ring after ring ((m n, 3)), in one go: the gate samples
    thousands of rings. Every value is the one
    a single ring gets: the same element-wise operations, and each vector's length from
    ``np.linalg.norm`` of that vector alone (a batched sum of squares may round differently)."""
    centers, axes = np.asarray(centers, float), np.asarray(axes, float)
    axes = axes / np.array([np.linalg.norm(a) for a in axes]).reshape(-1, 1)
    helper = np.where((np.abs(axes[:, 2]) < 0.9)[:, None], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    u = np.cross(axes, helper)
    u = u / np.array([np.linalg.norm(w) for w in u]).reshape(-1, 1)
    v = np.cross(axes, u)
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    ca, sa = np.cos(a)[None, :, None], np.sin(a)[None, :, None]
    r = np.broadcast_to(np.asarray(radius, float), (len(centers),))[:, None, None]
    return (centers[:, None, :] + r * (ca * u[:, None, :] + sa * v[:, None, :])).reshape(-1, 3)


def check_routing_walls(design: Design, hw: Hardware, meshes: dict[str, trimesh.Trimesh]) -> None:
    """Each routing point is empty and has the minimum wall of solid around its bore."""
    geo = geometry(design, hw)
    wall = design.fabrication.min_wall_mm
    for key, (part, p, u) in routing_points(design).items():
        mesh = meshes[part]
        centre = np.array([p[0], p[1], geo.lay.z_flexor])
        axis = np.array([u[0], u[1], 0.0])
        if contains(mesh, centre[None, :])[0]:
            tx, ty = getattr(design.routing, f"{key}_mm")
            raise StageError("build", f"{part}: routing.{key}_mm = [{tx:g}, {ty:g}]: the flexor bore there is not"
                                      " empty (solid material of the part fills it); move the point")
        for radius in (geo.channel_r + 0.1, geo.channel_r + wall / 2, geo.channel_r + wall - 0.02):
            pts = ring_points(centre, axis, radius)
            inside = contains(mesh, pts)
            if not inside.all():
                raise StageError("build", f"{part}: routing.{key}_mm: wall around the flexor bore"
                                          f" is thinner than {wall:g} mm (hole at radius {radius:.2f} mm)")


# --------------------------------------------------------------------------------------------
# Walls around the joint features (measured on the mesh)


def joint_features(design: Design, hw: Hardware):
    """(part, feature, centre xy, radius, z0, z1, blind bottom?, excluded (angle, half-width rad,
    z0, z1) or None) of every pin hole, spring seat, spring pocket and bearing seat, in the
    part's frame (mm). The leg slots are radial openings by design: their sectors are excluded."""
    geo, fab = geometry(design, hw), design.fabrication
    lay, d = geo.lay, design.dimensions
    j1, L1 = d.palm_length_mm / 2, d.proximal_length_mm
    out = []
    for part, jx, joint, spring in (("palm", j1, "proximal", hw.proximal_spring),
                                    ("proximal_link", L1, "distal", hw.distal_spring)):
        a_p, _ = leg_angles(design, hw, joint)
        half = math.asin(min(1.0, ((spring.wire_mm + fab.slip_clearance_mm) / 2 + fab.min_wall_mm)
                             / lay.pocket_r_mm)) + 0.05
        out.append((part, f"pin hole of the {joint} joint", (jx, 0.0), lay.hole_r_mm, lay.z_hole_bottom,
                    lay.z_seat_floor, True, None))
        out.append((part, f"spring seat of the {joint} joint", (jx, 0.0), lay.pocket_r_mm, lay.z_seat_floor,
                    lay.z_split, False, (a_p, half, lay.z_seat_floor, lay.z_split)))
    for part, joint, spring in (("proximal_link", "proximal", hw.proximal_spring),
                                ("distal_link", "distal", hw.distal_spring)):
        _, a_d = leg_angles(design, hw, joint)
        half = math.asin(min(1.0, ((spring.wire_mm + fab.slip_clearance_mm) / 2 + fab.min_wall_mm)
                             / lay.pocket_r_mm)) + 0.05
        top = pocket_top(lay, spring.wound_length_mm, fab.running_clearance_mm)
        out.append((part, f"torsion spring pocket of the {joint} joint", (0.0, 0.0), lay.pocket_r_mm, lay.z_distal,
                    top, False, (a_d, half, lay.z_distal - 1.0, top + 1.0)))
        out.append((part, f"bearing seat of the {joint} joint", (0.0, 0.0), lay.seat_r_mm, lay.z_bearing,
                    lay.z_top, False, None))
    return out


def check_joint_walls(design: Design, hw: Hardware, meshes: dict[str, trimesh.Trimesh]) -> None:
    """Solid of at least the minimum wall around every pin hole, spring pocket and bearing seat:
    points on rings at radius + wall/2 and radius + wall (less 0.02 mm) over the feature's depth,
    and below a blind hole's bottom, must lie inside the part's mesh."""
    wall = design.fabrication.min_wall_mm
    a = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    for part, feature, (cx, cy), r, z0, z1, blind, excluded in joint_features(design, hw):
        pts = []
        for radius in (r + wall / 2, r + wall - 0.02):
            for z in np.linspace(z0 + 0.05, z1 - 0.05, 4):
                for ang in a:
                    if excluded is not None:
                        gap = abs((ang - excluded[0] + math.pi) % (2 * math.pi) - math.pi)
                        if gap <= excluded[1] and excluded[2] - 0.05 <= z <= excluded[3] + 0.05:
                            continue
                    pts.append((cx + radius * math.cos(ang), cy + radius * math.sin(ang), z))
        if blind:
            for radius in (0.0, r / 2, r):
                for ang in a[::3]:
                    pts.append((cx + radius * math.cos(ang), cy + radius * math.sin(ang), z0 - wall + 0.02))
        pts = np.array(pts)
        inside = contains(meshes[part], pts)
        if not inside.all():
            p = pts[~inside][0]
            raise StageError("build", f"{part}: wall around the {feature} is thinner than {wall:g} mm"
                                      f" (no solid at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm)")


# --------------------------------------------------------------------------------------------
# Neighbouring parts over the joint ranges

#: Largest intersection volume two neighbouring parts may have at any pose (mm^3).
MAX_OVERLAP_MM3 = 1.0
#: Largest intersection volume of a seated mandrel and its body (mm^3): tessellation noise only.
MAX_SEATED_OVERLAP_MM3 = 1e-3
#: Poses sampled over the joint ranges by the interference check.
INTERFERENCE_POSES = 24


def interference_poses(design: Design, n: int = INTERFERENCE_POSES) -> list[tuple[float, float]]:
    """n poses (theta1, theta2) in rad: theta1 rising and theta2 falling over the template's joint
    ranges (see :func:`cadgen.geometry.layout.joint_ranges`), both ends included."""
    (a1, b1), (a2, b2) = joint_ranges(design)
    return list(zip(np.linspace(a1, b1, n).tolist(), np.linspace(b2, a2, n).tolist()))


def check_mandrels_seated(design: Design, solids: dict[str, Manifold]) -> dict[str, float]:
    """Each printed mandrel at its seat shares less than MAX_SEATED_OVERLAP_MM3 with the body
    carrying it (the pocket's fit leaves a gap all round); returns the overlaps (mm^3)."""
    out = {}
    for name, (body, jx) in mandrel_frames(design).items():
        if name not in solids:
            continue
        v = (solids[body] ^ solids[name].translate((jx, 0.0, 0.0))).volume()
        out[name] = round(v, 6)
        if v >= MAX_SEATED_OVERLAP_MM3:
            raise StageError("build", f"{body}: the {name} at its seat intersects the body by {v:.3g} mm^3"
                                      f" (allowed < {MAX_SEATED_OVERLAP_MM3:g} mm^3): the pocket does not fit it")
    return out


def check_mandrel_keys(design: Design, hw: Hardware) -> dict[str, float]:
    """The J2 mandrel's key runs back along the proximal link beside the extensor's channel (aux
    plane) in the layer below it: its outline plus the fit must keep a minimum wall (measured from
    the channel's round edge) to it. Returns the smallest wall (mm) per channel (the constraint
    tendon runs below the link, :mod:`cadgen.geometry.constraint_cams`)."""
    geo = geometry(design, hw)
    fab = design.fabrication
    ml = mandrel_layout(design, geo, "distal")
    pts = key_extent(ml, ml.slip_mm / 2) + np.array([design.dimensions.proximal_length_mm, 0.0])
    ext, _con = _aux_lines_proximal(design, geo)
    (x0, y0), (x1, y1) = ext[0][:2], ext[1][:2]
    y_ext = y0 + (y1 - y0) * (pts[:, 0] - x0) / (x1 - x0)
    ch, wall = geo.channel_r, fab.min_wall_mm
    dz = ch  # the key's top face lies at the channels' lowest point (half a slot below the plane)
    out = {}
    for name, dy in (("extensor", np.min(pts[:, 1] - y_ext)),):
        gap = math.hypot(max(float(dy), 0.0), dz) - ch
        out[name] = round(gap, 4)
        if gap < wall - 1e-9:
            raise StageError("build", f"proximal_link: the J2 mandrel's key leaves {gap:.2f} mm of wall to the {name}"
                                      f" channel (< {wall:g} mm): r2 = {design.mandrels.r2_mm:g} mm puts the"
                                      f" extensor's channel too close to the key")
    return out


def check_interference(design: Design, hw: Hardware, solids: dict[str, Manifold],
                       poses: list[tuple[float, float]] | None = None) -> float:
    """Neighbouring parts of the right finger (palm-proximal about J1, proximal-distal about J2,
    and each joint's pin, bearing and spring against both bodies of its joint) intersect by less
    than MAX_OVERLAP_MM3 at every pose. The left finger is the same parts turned 180 deg about
    the palm's y axis, so the same volumes hold for it. Returns the largest overlap (mm^3)."""
    d = design.dimensions
    j1 = d.palm_length_mm / 2
    hw1 = joint_hardware(design, hw, "proximal")
    hw2 = joint_hardware(design, hw, "distal")
    worst = 0.0

    def overlap(a: Manifold, b: Manifold, what: str, pose: str) -> None:
        nonlocal worst
        v = (a ^ b).volume()
        worst = max(worst, v)
        if v >= MAX_OVERLAP_MM3:
            raise StageError("build", f"{what}: the parts intersect by {v:.3g} mm^3 {pose}"
                                      f" (allowed < {MAX_OVERLAP_MM3:g} mm^3)")

    prox, dist = solids["proximal_link"], solids["distal_link"]
    for name, s in hw1.items():
        overlap(prox, s, f"proximal_link and the {name.replace('_', ' ')}", "(in the link's frame)")
    for name, s in hw2.items():
        overlap(dist, s, f"distal_link and the {name.replace('_', ' ')}", "(in the link's frame)")
    for th1, th2 in (interference_poses(design) if poses is None else poses):
        pose = f"at theta1 = {math.degrees(th1):.1f} deg, theta2 = {math.degrees(th2):.1f} deg"
        at1 = lambda s: s.rotate((0.0, 0.0, math.degrees(th1))).translate((j1, 0.0, 0.0))  # noqa: E731
        at2 = lambda s: s.rotate((0.0, 0.0, math.degrees(th2))).translate((d.proximal_length_mm, 0.0, 0.0))  # noqa: E731
        overlap(solids["palm"], at1(prox), "palm and proximal_link", pose)
        for name, s in hw1.items():
            overlap(solids["palm"], at1(s), f"palm and the {name.replace('_', ' ')}", pose)
        overlap(prox, at2(dist), "proximal_link and distal_link", pose)
        for name, s in hw2.items():
            overlap(prox, at2(s),
                    f"proximal_link and the {name.replace('_', ' ')}", pose)
    return worst
