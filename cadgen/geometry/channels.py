"""Walls around the tendon channels, tie-off bores, the extensor spring pocket and the screw
bores, measured on the mesh (the gate's counterpart of the joint and routing-point walls).

Every bore is described by samples of its centre line (point, axis, bore radius) where the
part must enclose it, plus the intended openings next to it (the mandrel slot a tendon leaves,
the screw a tendon crosses, the nut trap a screw passes). At each sample the centre must be
empty and rings at radius + wall/2 and radius + wall (less 0.02 mm) in the plane normal to the
axis must lie inside the solid, except where a ring point falls in an intended opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import trimesh

from ..design import Design
from ..errors import StageError
from .layout import PALM_BASE_DEPTH_MM, extensor_pocket
from .parts import (EXTENSOR_BEND_MM, M3_CLEAR_MM, M3_HEAD_D_MM, M3_HEAD_H_MM, M3_NUT_AF_MM, M3_NUT_T_MM,
                    M3_TAP_MM, MOUNT_HOLE_DEPTH_MM, ROUTE_LEAD_MM, CONSTRAINT_ANCHOR_DEPTH_MM,
                    Geometry, Hardware,
                    _aux_lines_proximal, distal_ties, geometry, palm_aux_layout, palm_flexor_limits,
                    flexor_exits, palm_flexor_run)
from .exits import line_of, post_shift
from .constraint_cams import ANCHOR_TAP_R_MM, PLATE_TAP_DEPTH_MM, PLATE_TAP_R_MM, cam_plate_layout, constraint_layout
from .inside import contains
from .validate import rings

#: Spacing of the centre-line samples along a bore (mm).
SAMPLE_STEP_MM = 1.0
#: Points per measuring ring.
RING_POINTS = 16
#: Length of a straight flexor bore next to an exit post left to the post's own check (mm).
EXIT_LEAD_MM = 0.5

Opening = Callable[[np.ndarray], np.ndarray]  # (n, 3) points -> (n,) bool: may be empty there


@dataclass(frozen=True)
class Bore:
    """Centre-line samples of one bore of one part (part frame, mm)."""

    part: str
    feature: str
    centres: np.ndarray  # (n, 3)
    axes: np.ndarray  # (n, 3) unit
    radii: np.ndarray  # (n,)
    openings: tuple[Opening, ...] = ()


def _segment(p0, p1, r: float, start_mm: float = 0.0, end_mm: float = 0.0):
    """Samples (centres, axes, radii) along p0 -> p1, from start_mm after p0 to end_mm before p1."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / length
    n = max(2, int(math.ceil((length - start_mm - end_mm) / SAMPLE_STEP_MM)) + 1)
    s = np.linspace(start_mm, length - end_mm, n)
    return p0 + np.outer(s, u), np.tile(u, (n, 1)), np.full(n, r)


def _arc(center, radius: float, r: float, a0_deg: float, a1_deg: float, z: float):
    """Samples along a circular bend about ``center`` (x, y) in plane z, a0 -> a1 (deg)."""
    n = max(2, int(math.ceil(math.radians(abs(a1_deg - a0_deg)) * radius / SAMPLE_STEP_MM)) + 1)
    a = np.radians(np.linspace(a0_deg, a1_deg, n))
    c = np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a), np.full(n, z)])
    t = np.column_stack([-np.sin(a), np.cos(a), np.zeros(n)])
    return c, t, np.full(n, r)


def _bore(part: str, feature: str, *pieces, openings: tuple[Opening, ...] = ()) -> Bore:
    return Bore(part, feature, np.vstack([p[0] for p in pieces]), np.vstack([p[1] for p in pieces]),
                np.concatenate([p[2] for p in pieces]), openings)


def _zcyl_opening(cx: float, cy: float, r: float, z0: float, z1: float) -> Opening:
    return lambda p: (np.hypot(p[:, 0] - cx, p[:, 1] - cy) <= r) & (p[:, 2] >= z0) & (p[:, 2] <= z1)


def _ycyl_opening(cx: float, cz: float, r: float, y0: float, y1: float) -> Opening:
    return lambda p: (np.hypot(p[:, 0] - cx, p[:, 2] - cz) <= r) & (p[:, 1] >= y0) & (p[:, 1] <= y1)


def _box_opening(lo, hi) -> Opening:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return lambda p: np.all((p >= lo) & (p <= hi), axis=1)


def _mandrel_slot(geo: Geometry, jx: float) -> Opening:
    """The auxiliary plane's mandrel slot around a joint, and the pocket of the printed mandrel
    (whose flanges wall the channel's mouth there): a tendon channel opens into them."""
    s = geo.lay.slot_mm / 2 + 0.02
    slot = _zcyl_opening(jx, 0.0, geo.cut_r + 0.05, geo.lay.z_aux - s, geo.lay.z_aux + s)
    pocket = _zcyl_opening(jx, 0.0, geo.lay.knuckle_r_mm + 0.2, -1e9, geo.lay.z_flexor + s)
    return lambda p: slot(p) | pocket(p)


def bores(design: Design, hw: Hardware) -> list[Bore]:
    """Every tendon channel, tie-off bore, spring pocket and screw bore the gate measures (right
    finger; the palm is symmetric under the half turn about y that makes the left finger)."""
    d = design.dimensions
    geo = geometry(design, hw)
    lay, ch = geo.lay, geo.channel_r
    z, zf = lay.z_aux, lay.z_flexor
    j1, L1 = d.palm_length_mm / 2, d.proximal_length_mm
    m = design.mandrels
    out = []

    # Proximal link: the extensor's channel from the bar's end at J1 to J2's slot (the constraint
    # tendon runs free below the link: cadgen.geometry.constraint_cams).
    ext, _con = _aux_lines_proximal(design, geo)
    for name, (q0, q1) in (("extensor", ext),):
        x_end = L1 - geo.cut_r - 0.1  # rings beyond this may open into J2's mandrel slot
        span = float(np.linalg.norm(q1 - q0))
        end = span * (q1[0] - x_end) / (q1[0] - q0[0])
        out.append(_bore("proximal_link", f"{name} channel", _segment(q0, q1, ch, 0.3, end)))

    # Distal link: the extensor's tie-off bore up to its knot seat (the flare beyond q1, flat in
    # the aux plane, opens to the side by design: the knot sits in it); the constraint's tie bore
    # through the cam plate, from the cam's cut to where it leaves the plate (the knot sits there).
    for name, (q0, q1) in zip(("extensor",), distal_ties(design, geo)):
        out.append(_bore("distal_link", f"{name} tie-off bore", _segment(q0, q1, ch, 0.3, 0.0)))
    cl = constraint_layout(design, geo)
    out += _constraint_bores(cl, geo, j1, design.fabrication.min_wall_mm)
    cp = cam_plate_layout(design, geo, geo.e_dist)
    for k, (x, y) in enumerate(cp.screws):
        out.append(_bore("distal_link", f"cam plate screw hole {k + 1} in the foot",
                         _segment((x, y, cp.z_lap), (x, y, cp.z_lap + PLATE_TAP_DEPTH_MM), PLATE_TAP_R_MM, 0.3, 0.3)))

    # Flexor: the straight bores into the exit posts (palm: from the bottom face; proximal link:
    # between t1's and t2's posts; distal link: from t3's post out to the knot's seat).
    ex = flexor_exits(design, geo)
    clear = design.fabrication.channel_clearance_mm
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM

    def on_line(e, p):
        return np.array([*(np.asarray(p) + post_shift(e, e.channel_dir, clear)), zf])

    p0, g0 = line_of(ex["t0"])
    low = p0 - g0 * ((p0[1] - bottom) / max(g0[1], 1e-6))
    out.append(_bore("palm", "flexor channel to the motor", _segment(on_line(ex["t0"], low), on_line(ex["t0"], p0), ch,
                                                                     0.3, EXIT_LEAD_MM)))
    out.append(_bore("proximal_link", "flexor channel t1 -> t2",
                     _segment(on_line(ex["t1"], ex["t1"].channel_point), on_line(ex["t2"], ex["t2"].channel_point), ch,
                              EXIT_LEAD_MM, EXIT_LEAD_MM)))
    p3, g3 = line_of(ex["t3"])
    out.append(_bore("distal_link", "flexor anchor bore at t3",
                     _segment(on_line(ex["t3"], p3), on_line(ex["t3"], p3 - g3 * ROUTE_LEAD_MM), ch, EXIT_LEAD_MM,
                              ROUTE_LEAD_MM - EXIT_LEAD_MM - 0.2)))  # the knot's seat flares beyond

    # Palm, extensor: straight run from the r1 mandrel's slot, 90 deg bend, drop to the pocket.
    pa = palm_aux_layout(design, geo)
    rb = EXTENSOR_BEND_MM
    pocket_r, pocket_top, pocket_bottom = extensor_pocket(design)
    y_run = -m.r1_mm
    out.append(_bore("palm", "extensor channel",
                     _segment((pa.x_leave, y_run, z), (pa.x_bend, y_run, z), ch),
                     _arc((pa.x_bend, y_run - rb), rb, ch, 90.0, 180.0, z),
                     _segment((pa.x_drop, y_run - rb, z), (pa.x_drop, pocket_top, z), ch, 0.0, 0.1),
                     openings=(_mandrel_slot(geo, j1), _ycyl_opening(pa.x_drop, z, pocket_r + 0.02, -1e9, pocket_top + 0.02))))
    out.append(_bore("palm", "extensor spring pocket",
                     _segment((pa.x_drop, pocket_top, z), (pa.x_drop, pocket_bottom, z), pocket_r, 0.1, 0.1)))
    slip = design.fabrication.slip_clearance_mm
    nut_w, nut_h = (M3_NUT_AF_MM + slip) / 2 + 0.02, (M3_NUT_T_MM + slip) / 2 + 0.02
    nut = _box_opening((pa.x_drop - nut_w, pa.nut_y - nut_h, -geo.palm_half_z - 1.0),
                       (pa.x_drop + nut_w, pa.nut_y + nut_h, z + 2 * nut_w / math.sqrt(3.0) + 0.05))
    head = _ycyl_opening(pa.x_drop, z, M3_HEAD_D_MM, -1e9, bottom + M3_HEAD_H_MM + 0.02)
    out.append(_bore("palm", "extensor tensioning screw bore",
                     _segment((pa.x_drop, bottom, z), (pa.x_drop, pocket_bottom, z), M3_CLEAR_MM / 2, 0.3, 0.1),
                     openings=(nut, head)))

    h0 = d.palm_thickness_mm / 2
    tap = M3_TAP_MM / 2
    # Palm, M3 mounting holes (blind, up from the bottom face in the mid-plane).
    xb = j1 + lay.knuckle_r_mm
    for x in (-(xb - 4.0), xb - 4.0):
        out.append(_bore("palm", f"M3 mounting hole at x = {x:.1f} mm",
                         _segment((x, bottom, 0.0), (x, bottom + MOUNT_HOLE_DEPTH_MM, 0.0), tap, 0.3, 0.1)))
    return out


def _constraint_bores(cl, geo: Geometry, j1: float, wall_mm: float) -> list[Bore]:
    """The constraint tendon's bores (:mod:`cadgen.geometry.constraint_cams`): the palm's run from
    the J1 puck's pocket to its anchor screw and the screw's tapped hole across it; the distal
    link's tie bore through the cam plate, from the cam's cut out to the plate's edge."""
    ch, s = cl.channel_r_mm, cl.slot_mm / 2
    zp = geo.palm_half_z
    start = np.array(cl.rim(cl.depart_rad))
    u = cl.depart_dir
    pocket_r = geo.lay.knuckle_r_mm + 0.2
    # Along the run, where it leaves the puck's pocket: |start + t u| = pocket_r.
    t0 = math.sqrt(max(pocket_r ** 2 - cl.rc_mm ** 2, 0.0))
    ax, ay = cl.anchor_xy + np.array([j1, 0.0])
    run0 = np.array([j1 + start[0] + u[0] * t0, start[1] + u[1] * t0, cl.z_j1])
    run1 = np.array([ax, ay, cl.z_j1])
    screw = _zcyl_opening(ax, ay, ANCHOR_TAP_R_MM + 0.02, -1e9, 1e9)
    pocket = _zcyl_opening(j1, 0.0, pocket_r, -1e9, 1e9)

    def in_run(p):
        q = p[:, :2] - np.array([j1 + start[0], start[1]])
        along = q @ u
        side = np.abs(q @ np.array([-u[1], u[0]]))
        return (side <= ch + 0.02) & (np.abs(p[:, 2] - cl.z_j1) <= s + 0.02) & (along >= 0.0)

    out = [_bore("palm", "constraint run to its anchor screw",
                 _segment(run0, run1, ch, 0.3, ANCHOR_TAP_R_MM + 0.1), openings=(pocket, screw)),
           _bore("palm", "constraint anchor screw hole",
                 _segment((ax, ay, -zp), (ax, ay, -zp + CONSTRAINT_ANCHOR_DEPTH_MM), ANCHOR_TAP_R_MM, 0.3, 0.3),
                 openings=(in_run,))]
    tie0 = np.array([*cl.rim(cl.tie_rad), cl.z_j2])
    v = np.array([*cl.tie_dir, 0.0])
    # Walled as far as a full wall stays inside the cam plate's flange disc (the bore leaves tangent to
    # the cam, at distance sqrt(rc^2 + t^2) from J2); beyond, it opens at the flange's edge, where
    # the knot bears.
    reach = cl.plate_r_mm - ch - wall_mm - 0.05
    length = max(math.sqrt(max(reach ** 2 - cl.rc_mm ** 2, 0.0)), 1.0)
    arc = _zcyl_opening(0.0, 0.0, cl.rc_mm + ch + 0.05, cl.z_j2 - s - 0.02, cl.z_j2 + s + 0.02)
    out.append(_bore("constraint_cam_j2", "constraint tie bore through the cam plate",
                     _segment(tie0, tie0 + v * length, ch, 0.4, 0.0), openings=(arc,)))
    return out


def check_channel_walls(design: Design, hw: Hardware, meshes: dict[str, trimesh.Trimesh],
                        extra: list[Bore] | None = None, *, parts: tuple[str, ...] | None = None) -> None:
    """Every bore of :func:`bores` (and ``extra``) is empty along its centre line and enclosed by
    at least the minimum wall, measured on the mesh; ``parts`` limits it to those parts' bores
    (the gate checks all)."""
    wall = design.fabrication.min_wall_mm
    for b in bores(design, hw) + list(extra or []):
        if parts is not None and b.part not in parts:
            continue
        mesh = meshes[b.part]
        empty = ~contains(mesh, b.centres)
        if not empty.all():
            p = b.centres[~empty][0]
            raise StageError("build", f"{b.part}: {b.feature} is blocked at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm")
        steps = (wall / 2, wall - 0.02)
        pts = rings(np.repeat(b.centres, len(steps), axis=0), np.repeat(b.axes, len(steps), axis=0),
                    [r + dr for r in b.radii for dr in steps], RING_POINTS)
        keep = np.ones(len(pts), dtype=bool)
        for opening in b.openings:
            keep &= ~opening(pts)
        inside = contains(mesh, pts[keep])
        if not inside.all():
            p = pts[keep][~inside][0]
            raise StageError("build", f"{b.part}: wall around the {b.feature} is thinner than {wall:g} mm"
                                      f" (no solid at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm)")


def check_palm_flexor_layout(design: Design, hw: Hardware) -> None:
    """The palm's flexor channel (bottom face to t0) runs where the palm has material for it and
    its wall (:func:`cadgen.geometry.parts.palm_flexor_limits`). Checked before the solids: a t0
    beyond these limits otherwise shows up only as a detached boss or a cut-through wall."""
    lo, hi = palm_flexor_limits(design, geometry(design, hw))
    x0, x1 = palm_flexor_run(design, geometry(design, hw))
    if x0 < lo - 1e-9 or x1 > hi + 1e-9:
        t0x = design.routing.t0_mm[0]
        j1 = design.dimensions.palm_length_mm / 2
        why = ("it lies in the left finger's proximal joint zone, where the palm has no bar" if x0 < lo - 1e-9
               else "it comes within a wall of the extensor's drop and spring pocket")
        raise StageError("build", f"palm: flexor channel through routing point t0 runs at x = {x0:.2f} .. {x1:.2f} mm"
                                  f" (palm frame), outside {lo:.2f} .. {hi:.2f} mm where the palm can carry it"
                                  f" with a {design.fabrication.min_wall_mm:g} mm wall: {why}"
                                  f" (routing.t0_mm[0] = {t0x:g}; " + _t0_range(t0x + lo - x0, t0x + hi - x1) + ")")


def _t0_range(low: float, high: float) -> str:
    """Where t0's x must lie, or that no x works (an empty range is said as such)."""
    if low <= high:
        return f"with this entry direction it must lie in {low:.2f} .. {high:.2f}"
    return ("no x works with this entry direction: the palm's room for the channel is shorter than its run;"
            " a longer palm (dimensions.palm_length_mm) or another model.flexor_entry is needed")


def check_exit_posts(design: Design, hw: Hardware, meshes: dict[str, trimesh.Trimesh]) -> None:
    """Every flexor exit (:mod:`cadgen.geometry.exits`), measured on the mesh: the line's centre
    is free all round its post, from the bore's direction to the far end of its fan (the exit is
    open), and the post is solid at its surface and a wall deep beneath it, with a wall of solid
    above and below the slot where the line wraps it."""
    geo = geometry(design, hw)
    fab = design.fabrication
    wall, half_d, zf = fab.min_wall_mm, fab.tendon_diameter_mm / 2, geo.lay.z_flexor
    s = geo.lay.slot_mm / 2
    for name, ex in flexor_exits(design, geo).items():
        mesh = meshes[ex.part]
        far = ex.free_hi if ex.side > 0 else ex.free_lo
        phi = np.linspace(ex.channel_dir, far, 24)
        centre = np.asarray(ex.centre)
        left = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
        out_dir = -ex.side * left  # from the post's centre out to the line
        line = centre + out_dir * (ex.radius_mm + fab.channel_clearance_mm / 2)
        pts = np.column_stack([line, np.full(len(line), zf)])
        empty = ~contains(mesh, pts)
        if not empty.all():
            p = pts[~empty][0]
            raise StageError("build", f"{ex.part}: the flexor's exit at routing point {name} is blocked at"
                                      f" ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm")
        surface = ex.radius_mm - half_d
        solid = []
        for depth in (0.05, min(wall, surface) - 0.02):
            ring = centre + out_dir * (surface - depth)
            solid.append(np.column_stack([ring, np.full(len(ring), zf)]))
        ring = centre + out_dir * ex.radius_mm
        for dz in (s + wall / 2, s + wall - 0.02):
            solid += [np.column_stack([ring, np.full(len(ring), zf + dz)]),
                      np.column_stack([ring, np.full(len(ring), zf - dz)])]
        pts = np.vstack(solid)
        inside = contains(mesh, pts)
        if not inside.all():
            p = pts[~inside][0]
            raise StageError("build", f"{ex.part}: the post of the flexor's exit at routing point {name} is"
                                      f" thinner than {wall:g} mm (no solid at ({p[0]:.2f}, {p[1]:.2f},"
                                      f" {p[2]:.2f}) mm)")
