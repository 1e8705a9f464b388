"""The printed parts as pure functions of the design and the chosen hardware (manifold3d, mm).

Each link is built in its own frame (x distal along the link from its proximal joint, y to the
inner side, z along the joint axes; see :mod:`cadgen.geometry.layout` for the lap joints). The
palm is built in the palm frame (origin at the palm centre, x to the right finger, y to the
object). Routing points follow the kinetics frames: t0 at J1 of the palm, t1/t2 at J2 of the
proximal link, t3 at the fingertip of the distal link.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from manifold3d import CrossSection, Manifold, OpType

from ..design import Design
from ..kinetics.travel import open_pose
from . import features as f
from .constraint_cams import (anchor_hole, cam_plate, cam_plate_layout, constraint_layout, foot, palm_cut,
                              plate_screw_holes, puck_layer_cut)
from .constraint_path import Groove
from .exits import FLANGE_MM, bore_between, bore_from, exit_cuts, exits, line_of, post_shift, post_solids
from .fits import hole_radius
from .joint import JointLayout, Leg, joint_layout, pocket_top, spring_legs
from .layout import PALM_BASE_DEPTH_MM, bar_trim, extensor_pocket, joint_ranges
from .mandrel import mandrel_layout, mandrel_solid, mandrel_sweep, pocket_cut

#: Straight bore kept beyond a routing point before its exit flare (mm).
ROUTE_LEAD_MM = 1.0
#: Extra radius of a boss beyond channel + minimum wall (mm).
BOSS_MARGIN_MM = 0.35
#: Radius of the extensor's bend from the mandrel into the vertical spring pocket (mm).
EXTENSOR_BEND_MM = 3.0
#: Depth of the pad recesses on the inner faces (mm).
PAD_RECESS_MM = 1.0
#: Length of the extensor and constraint tie-off bores in the distal link (mm).
TIE_BORE_MM = 6.0
#: Depth of the palm's tapped M3 mounting holes (mm).
MOUNT_HOLE_DEPTH_MM = 12.0
#: M3 clearance and tap bores, nut across flats and thickness (mm; ISO 273 fine clearance, ISO 4032).
M3_CLEAR_MM, M3_TAP_MM, M3_NUT_AF_MM, M3_NUT_T_MM = 3.2, 2.5, 5.5, 2.4
#: M3 socket head (ISO 4762 maxima): diameter and height (mm), for the counterbores.
M3_HEAD_D_MM, M3_HEAD_H_MM = 5.5, 3.0
#: Overlap of solids that must fuse or cut cleanly in a boolean (mm), e.g. a bore run past a face.
CSG_OVERLAP_MM = 0.01
#: Gap kept between a bar and the neighbour's knuckle swept over the joint range, on top of the
#: running clearance (mm), and the angle the sweep extends past each end of the range (deg).
SWEEP_GAP_MM = 0.5
SWEEP_MARGIN_DEG = 3.0
#: Outer radius of the mandrel slots beyond the knuckle radius (mm).
MANDREL_SLOT_MARGIN_MM = 0.5
#: Extra radius of a bore's flared exit beyond the boss radius (mm).
FLARE_MARGIN_MM = 0.2
#: How far inside the boss radius a bore's exit window starts (mm).
EXIT_WINDOW_INSET_MM = 0.3
#: Where the extensor bends down: inboard of the point it leaves the mandrel slot (mm).
EXTENSOR_BEND_INSET_MM = 0.5
#: Smallest pad recess worth cutting, along the link and across it (mm).
PAD_MIN_LENGTH_MM, PAD_MIN_WIDTH_MM = 5.0, 3.0
#: Wall kept between a pad recess and the auxiliary tendon plane's boss (mm).
PAD_AUX_GAP_MM = 0.3
#: Mounting holes: inboard of the extensor bend at each end of the palm (mm).
MOUNT_HOLE_INSET_MM = 4.0
#: Depth of the constraint anchor screw's tapped hole from the palm's -z face (mm).
CONSTRAINT_ANCHOR_DEPTH_MM = 7.0
#: Extra room between the constraint anchor's tap bore and the extensor's drop (mm), on top of
#: the minimum wall (keeps the measured wall above the minimum after tessellation).
ANCHOR_MARGIN_MM = 0.3


@dataclass(frozen=True)
class Spring:
    """What the parts need of a torsion spring (mm, rad)."""

    wire_mm: float
    od_mm: float
    body_length_mm: float
    free_leg_angle_rad: float
    leg_length_mm: float
    wound_length_mm: float  # body length wound up to the largest deflection the joint needs


@dataclass(frozen=True)
class Hardware:
    """Bought parts the printed parts are sized for (from the catalog stage)."""

    bearing: object  # bore_mm, od_mm, width_mm
    pin_length_mm: float
    proximal_spring: Spring
    distal_spring: Spring
    extensor_od_mm: float


@dataclass(frozen=True)
class Geometry:
    """Derived sizes shared by the parts, the gate and the tests (mm)."""

    lay: JointLayout
    channel_r: float
    boss_r: float
    cut_r: float  # outer radius of the mandrel slots
    e_palm: float  # palm bar trim at J1 in the proximal link's zone
    e_prox1: float  # proximal bar trim at J1 in the palm's zone
    e_prox2: float  # proximal bar trim at J2 in the distal link's zone
    e_dist: float  # distal bar trim at J2 in the proximal link's zone
    base_top: float  # palm base top (y) under the proximal knuckles
    palm_half_z: float  # half-width of the palm along z (it houses the extensor springs)


@functools.lru_cache(maxsize=32)
def geometry(design: Design, hw: Hardware) -> Geometry:
    """Compute the derived sizes (trims from the swept neighbours over the joint ranges).

    Cached per (design, hardware): both are frozen and hashable, and every part, check and the
    assembly asks for the same sizes many times per build."""
    d, fab = design.dimensions, design.fabrication
    lay = joint_layout(design, hw.bearing)
    ch_r = (fab.tendon_diameter_mm + fab.channel_clearance_mm) / 2
    boss_r = ch_r + fab.min_wall_mm + BOSS_MARGIN_MM
    (a1, b1), (a2, b2) = joint_ranges(design)
    margin = math.radians(SWEEP_MARGIN_DEG)
    th1 = np.linspace(a1 - margin, b1 + margin, 60)
    th2 = np.linspace(a2 - margin, b2 + margin, 60)
    g = fab.running_clearance_mm + SWEEP_GAP_MM
    h0, h1, h2 = d.palm_thickness_mm / 2, d.proximal_thickness_mm / 2, d.distal_thickness_mm / 2
    k = lay.knuckle_r_mm
    pocket_r = extensor_pocket(design)[0]
    return Geometry(
        lay=lay, channel_r=ch_r, boss_r=boss_r, cut_r=k + MANDREL_SLOT_MARGIN_MM,
        e_palm=bar_trim(h0, th1, h1 + boss_r, d.proximal_length_mm, k, -1.0, g),
        e_prox1=bar_trim(h1 + boss_r, math.pi - th1, h0, d.palm_length_mm / 2, k, 1.0, g),
        e_prox2=bar_trim(h1 + boss_r, th2, h2 + boss_r, d.distal_length_mm, k, -1.0, g),
        e_dist=bar_trim(h2 + boss_r, math.pi - th2, h1 + boss_r, d.proximal_length_mm, k, 1.0, g),
        base_top=-max(h0, k + g),
        palm_half_z=max(lay.width_mm / 2, abs(lay.z_aux) + pocket_r + fab.min_wall_mm),
    )


# --------------------------------------------------------------------------------------------
# Joint features (in the frame of the body, joint at (jx, jy), body's x axis at angle 0)


def _mandrel_cuts(design: Design, geo: Geometry, joint: str, jx: float) -> Manifold:
    """The proximal body's side of a joint's mandrel (:mod:`cadgen.geometry.mandrel`): both tendon
    planes slotted out to the cut radius (the printed mandrel carries the grooves), and the
    keyed pocket the mandrel slides into from the outer face."""
    lay = geo.lay
    s = lay.slot_mm / 2
    disc = f.circle(jx, 0.0, geo.cut_r)
    ml = mandrel_layout(design, geo, joint)
    return (f.prism(disc, lay.z_flexor - s, lay.z_flexor + s) + f.prism(disc, lay.z_aux - s, lay.z_aux + s)
            + pocket_cut(ml, jx, 1.0, CSG_OVERLAP_MM))


def mandrel_sweep_solid(design: Design, hw: Hardware, joint: str, r_mm: float, reach_mm: float,
                        inset_mm: float) -> Manifold:
    """The solid ``joint``'s mandrel of radius ``r_mm`` sweeps going into its pocket, in its
    body's frame (see :func:`cadgen.geometry.mandrel.mandrel_sweep`)."""
    geo = geometry(design, hw)
    (_, t1max), (_, t2max) = joint_ranges(design)
    jx = design.dimensions.palm_length_mm / 2 if joint == "proximal" else design.dimensions.proximal_length_mm
    sweep = mandrel_sweep(mandrel_layout(design, geo, joint), r_mm,
                          _inner_sector(t1max if joint == "proximal" else t2max), reach_mm, inset_mm)
    return sweep.translate((jx, 0.0, 0.0))


def mandrel_part(design: Design, hw: Hardware, joint: str, r_mm: float | None = None) -> Manifold:
    """The printed mandrel of ``joint`` ("proximal" = J1 in the palm, "distal" = J2 in the
    proximal link) in its joint frame, with the grooves at ``r_mm`` (default: the design's r1 or
    r2) and at the constraint radius."""
    geo = geometry(design, hw)
    (_, t1max), (_, t2max) = joint_ranges(design)
    m = design.mandrels
    r = (m.r1_mm if joint == "proximal" else m.r2_mm) if r_mm is None else r_mm
    solid = mandrel_solid(mandrel_layout(design, geo, joint), r, _inner_sector(t1max if joint == "proximal" else t2max))
    if joint == "proximal":
        # The palm-fixed constraint cam: a groove in the bottom flange (cadgen.geometry.constraint_cams).
        solid = solid - puck_layer_cut(constraint_layout(design, geo))
    return solid


def _inner_sector(theta_max: float) -> tuple[float, float]:
    """Polar angles (rad, 0..2pi) of the constraint tendon's side of the cam: between the gaps that
    separate the extensor's outer contact arc from the constraint's inner arc."""
    return theta_max / 2, math.pi + theta_max / 2


def _pin_hole(design: Design, geo: Geometry, jx: float) -> Manifold:
    """Proximal body of a joint: the pin's blind press-fit hole and the spring seat above it (a
    counterbore holding the spring's first coil, open at the top face)."""
    lay = geo.lay
    return (f.zcyl(jx, 0.0, lay.hole_r_mm, lay.z_hole_bottom, lay.z_seat_floor + CSG_OVERLAP_MM)
            + f.zcyl(jx, 0.0, lay.pocket_r_mm, lay.z_seat_floor, lay.z_split + CSG_OVERLAP_MM))


def _leg_box(r0: float, r1: float, width: float, z0: float, z1: float, angle: float, jx: float) -> Manifold:
    """A radial slot from r0 to r1 (width ``width``) at ``angle`` about (jx, 0), z0..z1."""
    slot = f.prism(f.rect(r0, r1, -width / 2, width / 2), z0, z1)
    return slot.rotate((0.0, 0.0, math.degrees(angle))).translate((jx, 0.0, 0.0))


def _knuckle_bores(design: Design, geo: Geometry, hw: Hardware, jx: float, spring: Spring,
                   leg_angle: float) -> Manifold:
    """Distal body of a joint: spring pocket up to the plug, the second leg's slot through the
    knuckle wall (open at the bottom face, so the leg slides in along the axis), the plug's hole
    (the pin passes; the bearing's inner ring runs clear) and the bearing seat at the outer face
    (the plug's top is its shoulder)."""
    lay, fab = geo.lay, design.fabrication
    top = pocket_top(lay, spring.wound_length_mm, fab.running_clearance_mm)
    pocket = f.zcyl(jx, 0.0, lay.pocket_r_mm, lay.z_distal - CSG_OVERLAP_MM, top)
    plug_hole = f.zcyl(jx, 0.0, lay.shoulder_hole_r_mm, top - CSG_OVERLAP_MM, lay.z_bearing + CSG_OVERLAP_MM)
    seat = f.zcyl(jx, 0.0, lay.seat_r_mm, lay.z_bearing, lay.z_top + CSG_OVERLAP_MM)
    slot = _leg_box(0.0, lay.knuckle_r_mm + 1.0, spring.wire_mm + fab.slip_clearance_mm,
                    lay.z_distal - CSG_OVERLAP_MM, top, leg_angle, jx)
    return pocket + plug_hole + seat + slot


def _leg_slot(design: Design, geo: Geometry, jx: float, first: Leg) -> Manifold:
    """Proximal body of a joint: radial slot from the spring seat for the first leg, as deep as
    the seat and open at the top face (the leg drops in with the spring)."""
    lay, fab = geo.lay, design.fabrication
    return _leg_box(0.0, first.r1_mm + fab.slip_clearance_mm, first.wire_mm + fab.slip_clearance_mm,
                    lay.z_seat_floor, lay.z_split + CSG_OVERLAP_MM, first.angle_rad, jx)


def joint_legs(design: Design, hw: Hardware, joint: str) -> tuple[Leg, Leg]:
    """(first leg, in the proximal body's frame; second leg, in the distal body's frame) of a
    joint's spring at the open pose. The first leg ends short of where the proximal body's bar
    resumes above the seat (the trim e_palm or e_prox2, less the slip fit)."""
    geo = geometry(design, hw)
    t_open = open_pose(design.model)[0 if joint == "proximal" else 1]
    spring = hw.proximal_spring if joint == "proximal" else hw.distal_spring
    pre = design.springs.pretension1_rad if joint == "proximal" else design.springs.pretension2_rad
    roof = (geo.e_palm if joint == "proximal" else geo.e_prox2) - design.fabrication.slip_clearance_mm
    return spring_legs(geo.lay, spring, pre, t_open, roof)


def leg_angles(design: Design, hw: Hardware, joint: str) -> tuple[float, float]:
    """(first leg in the proximal body's frame, second leg in the distal body's frame) of a
    joint's spring at the open pose (rad)."""
    first, second = joint_legs(design, hw, joint)
    return first.angle_rad, second.angle_rad


# --------------------------------------------------------------------------------------------
# Links


def _zones(geo: Geometry):
    lay = geo.lay
    w2 = lay.width_mm / 2
    return (-w2, lay.z_split), (lay.z_split, lay.z_distal), (lay.z_distal, w2)


def _bar(x0: float, x1: float, h: float) -> CrossSection:
    return f.rect(x0, x1, -h, h)


def _pad_interval(design: Design, geo: Geometry, h: float, x0: float, x1: float, avoid, posts=()):
    """(x0, x1, z0, z1) of the shallow grip-pad recess on the inner face (y = +h), or None when
    less than 5 mm remains (mm, link frame). Two candidates, the larger in area wins: *wide*,
    above the auxiliary tendon plane, over the longest x interval of [x0, x1] that keeps the
    minimum wall to every flexor-plane channel segment in ``avoid`` and to every exit post in
    ``posts`` ((centre x, centre y, outer radius) about the flexor plane: a post near the face
    stands up through the wide recess, and its pad could not be pressed in past it); *narrow*,
    above the flexor plane's bosses, posts and exit windows (no channel below it), over all of
    [x0, x1]."""
    fab, lay = design.fabrication, geo.lay
    z1 = lay.width_mm / 2 - fab.min_wall_mm
    xs = np.linspace(x0, x1, 400)
    ok = np.ones_like(xs, dtype=bool)
    limit = h - PAD_RECESS_MM - fab.min_wall_mm - geo.channel_r
    for (p, q) in avoid:
        lo, hi = sorted((p[0], q[0]))
        inside = (xs >= lo - geo.boss_r) & (xs <= hi + geo.boss_r)
        y = np.interp(xs, [p[0], q[0]] if p[0] < q[0] else [q[0], p[0]],
                      [p[1], q[1]] if p[0] < q[0] else [q[1], p[1]])
        ok &= ~(inside & (y > limit - geo.boss_r + geo.channel_r))
    floor = h - PAD_RECESS_MM
    for cx, cy, rr in posts:
        reach = np.sqrt(np.maximum(rr * rr - (xs - cx) ** 2, 0.0))
        ok &= ~((np.abs(xs - cx) < rr + fab.min_wall_mm) & (cy + reach > floor - fab.min_wall_mm))
    # Longest run of good samples; a run ends at its last good sample, not at the first bad one
    # (which already lies in a boss's reach).
    best, start, last = (0.0, 0.0), None, None
    for x, good in zip(list(xs) + [xs[-1]], list(ok) + [False]):
        if good and start is None:
            start = x
        if not good and start is not None:
            if last - start > best[1] - best[0]:
                best = (start, last)
            start = None
        last = x
    wide = (float(best[0]), float(best[1]), lay.z_aux + geo.boss_r + PAD_AUX_GAP_MM, z1)
    narrow = (float(x0), float(x1), lay.z_flexor + geo.boss_r + fab.min_wall_mm, z1)
    cands = [c for c in (wide, narrow) if c[1] - c[0] >= PAD_MIN_LENGTH_MM and c[3] - c[2] >= PAD_MIN_WIDTH_MM]
    if not cands:
        return None
    return max(cands, key=lambda c: (c[1] - c[0]) * (c[3] - c[2]))


def _pad_recess(h: float, interval) -> Manifold:
    """The recess solid (to subtract) for an interval of :func:`_pad_interval`."""
    if interval is None:
        return Manifold()
    x0, x1, z0, z1 = interval
    return f.prism(f.rect(x0, x1, h - PAD_RECESS_MM, h + 1.0), z0, z1)


def _proximal_flexor(design: Design, geo: Geometry):
    """Flexor bore ends a, b (3D: where the bore meets the posts of t1 and t2) and its direction u
    (see :mod:`cadgen.geometry.exits`)."""
    ex = flexor_exits(design, geo)
    zf = geo.lay.z_flexor
    a, u = line_of(ex["t2"])
    b = ex["t1"].channel_point
    return np.array([*b, zf]), np.array([*a, zf]), np.array([*u, 0.0])


def _distal_flexor(design: Design, geo: Geometry):
    """Flexor anchor bore ends a, b (3D: from where the bore leaves t3's post, out to the knot's
    seat ROUTE_LEAD_MM further) and its direction u (away from the post)."""
    zf = geo.lay.z_flexor
    p, g = line_of(flexor_exits(design, geo)["t3"])
    u = np.array([-g[0], -g[1], 0.0])
    a = np.array([*p, zf])
    return a, a + u * ROUTE_LEAD_MM, u


def flexor_exits(design: Design, geo: Geometry):
    """The flexor exits (:func:`cadgen.geometry.exits.exits`) with t0's bore kept where the palm
    can carry it (:func:`palm_flexor_limits`)."""
    return exits(design, palm_x_limits=palm_flexor_limits(design, geo))


def _reach(design: Design, name: str) -> float:
    """Distance from the joint its free span crosses of the span's other end (mm): t0 <-> t1 about
    J1, t2 <-> t3 about J2 (the other end's orbit as the joint turns)."""
    r, d = design.routing, design.dimensions
    other = {"t0": (d.proximal_length_mm + r.t1_mm[0], r.t1_mm[1]), "t1": r.t0_mm,
             "t2": (d.distal_length_mm + r.t3_mm[0], r.t3_mm[1]), "t3": r.t2_mm}[name]
    return math.hypot(*other)


def _post_half_height(design: Design, geo: Geometry) -> float:
    """Half-height of an exit post about the flexor plane: the slot plus a wall above and below."""
    return geo.lay.slot_mm / 2 + design.fabrication.min_wall_mm


def distal_ties(design: Design, geo: Geometry):
    """Extensor (outer, y = -r2) and constraint (inner) tie-off bores of the distal link, aux
    plane: (start, end) 3D points in the distal frame. The constraint's bore lies at y = rc, or
    lower where its boss would stand proud of the inner face (the fingers meet there: a boss
    beyond the face would touch the other finger before the model says they meet); the tendon
    then enters the flared bore with a small kink, which its tie-off does not mind."""
    z = geo.lay.z_aux
    h2 = design.dimensions.distal_thickness_mm / 2
    y_con = min(design.mandrels.constraint_r_mm, h2 - geo.boss_r)
    return [(np.array([geo.e_dist, y, z]), np.array([geo.e_dist + TIE_BORE_MM, y, z]))
            for y in (-design.mandrels.r2_mm,)]


def pad_intervals(design: Design, hw: Hardware) -> dict[str, tuple | None]:
    """Pad recess (x0, x1, z0, z1) of each link in its frame (mm), None where there is none."""
    d, geo = design.dimensions, geometry(design, hw)
    ex = flexor_exits(design, geo)
    grow = design.fabrication.tendon_diameter_mm / 2 + FLANGE_MM  # as post_solids makes them

    def posts(*names):
        return [(e.centre[0], e.centre[1], e.radius_mm + grow) for e in (ex[n] for n in names)]

    a, b, _ = _proximal_flexor(design, geo)
    prox = _pad_interval(design, geo, d.proximal_thickness_mm / 2, geo.e_prox1 + 1.0,
                         d.proximal_length_mm - geo.e_prox2 - 1.0, [(a[:2], b[:2])], posts("t1", "t2"))
    a, b, _ = _distal_flexor(design, geo)
    h2 = d.distal_thickness_mm / 2
    dist = _pad_interval(design, geo, h2, geo.e_dist + 1.0, d.distal_length_mm - h2 - 1.0, [(a[:2], b[:2])],
                         posts("t3"))
    return {"proximal_link": prox, "distal_link": dist}


def proximal_link(design: Design, hw: Hardware) -> Manifold:
    """The proximal link in its frame (J1 at the origin, J2 at (L1, 0))."""
    d, geo = design.dimensions, geometry(design, hw)
    L1, h = d.proximal_length_mm, d.proximal_thickness_mm / 2
    (za0, za1), (zg0, zg1), (zb0, zb1) = _zones(geo)
    k = geo.lay.knuckle_r_mm
    body = (f.prism(_bar(geo.e_prox1, L1, h) + f.circle(L1, 0.0, k), za0, za1)
            + f.prism(_bar(geo.e_prox1, L1 - geo.e_prox2, h), zg0, zg1)
            + f.prism(_bar(0.0, L1 - geo.e_prox2, h) + f.circle(0.0, 0.0, k), zb0, zb1))
    # Flexor: straight bore through t1 and t2 (frame at J2), bossed where the bar is too thin.
    # Flexor: a straight bore between the exit posts of t1 and t2 (frame at J2), bossed where the
    # bar is too thin; each post is wrapped by the line and opens into its exit fan.
    a, b, u = _proximal_flexor(design, geo)
    ex = flexor_exits(design, geo)
    zf = geo.lay.z_flexor
    body = (body + f.capsule(a, b, geo.boss_r)
            + post_solids([ex["t1"], ex["t2"]], design=design, z_mm=zf, half_height_mm=_post_half_height(design, geo)))
    aux_ext, _con = _aux_lines_proximal(design, geo)
    for (q0, q1) in (aux_ext,):
        body = body + _flat_ended_boss(q0, q1, geo.boss_r)
    body = _clip_z(body, geo.lay.width_mm / 2)
    outline = body.slice(zf) - f.circle(L1, 0.0, geo.cut_r)
    cuts = [exit_cuts([ex["t1"], ex["t2"]], [bore_between(ex["t1"], ex["t2"], design=design)], design=design,
                      z_mm=zf, slot_mm=geo.lay.slot_mm, outline=outline, joints=[(0.0, 0.0, design.mandrels.r1_mm, _reach(design, "t1")),
                              (L1, 0.0, design.mandrels.r2_mm, _reach(design, "t2"))])]
    for (q0, q1) in (aux_ext,):
        cuts.append(f.channel(q0 - (q1 - q0) / np.linalg.norm(q1 - q0) * 0.6, q1 + (q1 - q0) / np.linalg.norm(q1 - q0) * 2.0,
                              geo.channel_r, 1.0, flare_end=False))
    cuts.append(_mandrel_cuts(design, geo, "distal", L1))
    cuts.append(_pin_hole(design, geo, L1))
    cuts.append(_leg_slot(design, geo, L1, joint_legs(design, hw, "distal")[0]))
    _, a_d1 = leg_angles(design, hw, "proximal")
    cuts.append(_knuckle_bores(design, geo, hw, 0.0, hw.proximal_spring, a_d1))
    cuts.append(_pad_recess(h, pad_intervals(design, hw)["proximal_link"]))
    body = _clip_z(body, geo.lay.width_mm / 2) + _knuckle(geo, 0.0)
    return body - Manifold.batch_boolean(cuts, OpType.Add)


def _knuckle(geo: Geometry, jx: float) -> Manifold:
    """The distal body's knuckle: a cylinder from its bottom face to the outer face z_top, which
    stands proud of the bar (W/2) where the spring and bearing need the length."""
    lay = geo.lay
    return f.zcyl(jx, 0.0, lay.knuckle_r_mm, lay.z_distal, lay.z_top)


def _flat_ended_boss(q0, q1, r: float) -> Manifold:
    """Boss of radius r around an auxiliary channel q0 -> q1 that starts flush with the bar's
    trimmed end at q0 (a flat end: full wall where the channel leaves the end face, nothing
    beyond the trim that the neighbour's swept zone needs) and ends rounded at q1."""
    along = (q1 - q0) / np.linalg.norm(q1 - q0)
    return f.rod(q0, q0 + along * r, r) + f.capsule(q0 + along * r, q1, r)


def _in_flexor_plane(geo: Geometry, cut: Manifold, z: float | None = None) -> Manifold:
    """Flatten a bore's flares and exit windows to the slot height of its tendon plane (the
    flexor plane unless ``z`` is given): the tendon bends in the x-y plane, so its exits need
    rounding only there, and the layout budgets exactly half a slot plus the minimum wall on
    either side of each tendon plane (pin holes, the other plane, the faces)."""
    half = geo.lay.slot_mm / 2
    z = geo.lay.z_flexor if z is None else z
    return cut.trim_by_plane((0.0, 0.0, 1.0), z - half).trim_by_plane((0.0, 0.0, -1.0), -(z + half))


def _clip_z(body: Manifold, half: float) -> Manifold:
    """Keep a link within its width: bosses must not grow past the faces along the axis."""
    return body.trim_by_plane((0.0, 0.0, 1.0), -half).trim_by_plane((0.0, 0.0, -1.0), -half)


def _near_segment(x: float, y: float, a, b, r: float) -> bool:
    """Whether (x, y) lies within r of the 2D segment a-b (the boss around a bore)."""
    ax, ay, bx, by = a[0], a[1], b[0], b[1]
    dx, dy = bx - ax, by - ay
    lam = min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(x - ax - lam * dx, y - ay - lam * dy) <= r


def _aux_lines_proximal(design: Design, geo: Geometry):
    """Extensor (outer common tangent of the r1 and r2 mandrels) and constraint tendon (inner,
    radius constraint_r) channel segments on the proximal link, aux plane (3D points)."""
    L1 = design.dimensions.proximal_length_mm
    r1, r2, rc = design.mandrels.r1_mm, design.mandrels.r2_mm, design.mandrels.constraint_r_mm
    z = geo.lay.z_aux
    s = (r1 - r2) / L1
    n = np.array([s, -math.sqrt(1 - s * s)])  # outer normal of the extensor's tangent line
    t1, t2 = r1 * n, np.array([L1, 0.0]) + r2 * n
    x0, x1 = geo.e_prox1, L1 - geo.cut_r + 0.3

    def at(x):
        lam = (x - t1[0]) / (t2[0] - t1[0])
        return np.array([*(t1 + lam * (t2 - t1)), z])

    ext = (at(x0), at(x1))
    con = (np.array([x0, rc, z]), np.array([x1, rc, z]))
    return ext, con


def _exit_window(p, u, r: float, inside, lead: float, max_mm: float = 25.0) -> Manifold:
    """Open the bore from its flare to the part's surface: the tendon must leave the part right
    after the routing point, so the solid along the bore's axis beyond it is cut away with a
    counterbore of radius ``r`` up to where the axis leaves the outline ``inside(x, y)``."""
    start = np.asarray(p, float) + u * lead
    for step in np.arange(0.0, max_mm, 0.1):
        q = start + u * step
        if not inside(q[0], q[1]):
            if step < 0.2:
                return Manifold()
            return f.rod(start, q + u * 0.3, r)
    return f.rod(start, start + u * max_mm, r)


def distal_link(design: Design, hw: Hardware) -> Manifold:
    """The distal link in its frame (J2 at the origin, fingertip at (L2, 0))."""
    d, geo = design.dimensions, geometry(design, hw)
    L2, h = d.distal_length_mm, d.distal_thickness_mm / 2
    (za0, za1), (zg0, zg1), (zb0, zb1) = _zones(geo)
    k = geo.lay.knuckle_r_mm
    tip = f.circle(L2 - h, 0.0, h) + _bar(0.0, L2 - h, h)  # rounded fingertip
    body = (f.prism(tip - _bar(-k - 1, geo.e_dist, h + 1), za0, za1)
            + f.prism(tip - _bar(-k - 1, geo.e_dist, h + 1), zg0, zg1)
            + f.prism(tip + f.circle(0.0, 0.0, k), zb0, zb1))
    # Flexor anchor t3 (frame at the fingertip): the line wraps t3's exit post and runs in a
    # straight bore away from J2 to the knot's seat at the far exit.
    a, b, u = _distal_flexor(design, geo)
    ex3 = flexor_exits(design, geo)["t3"]
    zf = geo.lay.z_flexor
    body = (body + f.capsule(a, b, geo.boss_r)
            + post_solids([ex3], design=design, z_mm=zf, half_height_mm=_post_half_height(design, geo)))

    def inside(x, y):
        on_bar = (geo.e_dist <= x <= L2 - h and abs(y) <= h) or math.hypot(x - L2 + h, y) <= h
        return on_bar or _near_segment(x, y, a, b, geo.boss_r)

    knot = [f.channel(b - u * 0.5, b, geo.channel_r, geo.boss_r + FLARE_MARGIN_MM, flare_start=False),
            _exit_window(b, u, geo.boss_r - EXIT_WINDOW_INSET_MM, inside, 0.0)]
    cuts = [_in_flexor_plane(geo, Manifold.batch_boolean(knot, OpType.Add)),
            exit_cuts([ex3], [bore_from(ex3, ROUTE_LEAD_MM + 0.5, design=design)], design=design, z_mm=zf,
                      slot_mm=geo.lay.slot_mm, outline=_clip_z(body, geo.lay.width_mm / 2).slice(zf),
                      joints=[(0.0, 0.0, design.mandrels.r2_mm, _reach(design, "t3"))])]
    # Extensor tie-off (outer, y = -r2) in the aux plane: a walled bore, then its flare as the
    # knot seat, flat in the aux plane and open to the side.
    for q0, q1 in distal_ties(design, geo):
        body = body + _flat_ended_boss(q0, q1, geo.boss_r)
        cuts.append(_in_flexor_plane(geo, f.channel(q0 - [0.6, 0, 0], q1, geo.channel_r, geo.boss_r + FLARE_MARGIN_MM),
                                     geo.lay.z_aux))
    _, a_d2 = leg_angles(design, hw, "distal")
    cuts.append(_knuckle_bores(design, geo, hw, 0.0, hw.distal_spring, a_d2))
    cuts.append(_pad_recess(h, pad_intervals(design, hw)["distal_link"]))
    body = _clip_z(body, geo.lay.width_mm / 2) + _knuckle(geo, 0.0)
    # The foot the constraint's J2 cam plate is screwed to from below, with its tapped holes
    # (cadgen.geometry.constraint_cams).
    cp = cam_plate_layout(design, geo, geo.e_dist)
    cuts.append(plate_screw_holes(cp))
    return body + foot(cp) - Manifold.batch_boolean(cuts, OpType.Add)


def constraint_cam_plate(design: Design, hw: Hardware) -> Manifold:
    """The constraint tendon's distal-fixed cam at J2, a printed plate screwed under the distal
    link (distal frame; :mod:`cadgen.geometry.constraint_cams`)."""
    geo = geometry(design, hw)
    return cam_plate(constraint_layout(design, geo), cam_plate_layout(design, geo, geo.e_dist))


def palm(design: Design, hw: Hardware) -> Manifold:
    """The palm in the palm frame: both proximal joints, flexor exits to the motor, extensor
    spring pockets with tensioning screws, constraint tendon anchors and M3 mounting holes."""
    d, fab, geo = design.dimensions, design.fabrication, geometry(design, hw)
    j1 = d.palm_length_mm / 2
    h0, k = d.palm_thickness_mm / 2, geo.lay.knuckle_r_mm
    (za0, za1), (zg0, zg1), (zb0, zb1) = _zones(geo)
    bottom = -h0 - PALM_BASE_DEPTH_MM
    zp = geo.palm_half_z
    xb = j1 + k
    # Symmetric blocks: the base (full palm width along z) and the bar between the trimmed ends.
    base = f.prism(f.rect(-xb, xb, bottom, geo.base_top), -zp, zp)
    bar = f.prism(f.rect(-(j1 - geo.e_palm), j1 - geo.e_palm, bottom, h0), -zp, zp)
    right_solid, right_cuts = _palm_right_joint(design, hw, geo, j1, h0, bottom)
    flip = (lambda m: m.rotate((0.0, 180.0, 0.0)))  # the left finger: 180 deg about y
    body = base + bar + right_solid + flip(right_solid)
    cuts = right_cuts + flip(right_cuts)
    # M3 mounting holes: tapped blind bores up into the base from its bottom face, in the
    # mid-plane near both ends (screws come from the mounting plate below).
    for x in (-(xb - MOUNT_HOLE_INSET_MM), xb - MOUNT_HOLE_INSET_MM):
        cuts += f.rod((x, bottom - 0.1, 0.0), (x, bottom + MOUNT_HOLE_DEPTH_MM, 0.0), M3_TAP_MM / 2)
    return body - cuts


def _palm_right_joint(design: Design, hw: Hardware, geo: Geometry, j1: float, h0: float,
                      bottom: float):
    """Solid additions and cuts of the palm around the right finger's joint J1."""
    fab, m = design.fabrication, design.mandrels
    lay, k = geo.lay, geo.lay.knuckle_r_mm
    za0, za1 = -lay.width_mm / 2, lay.z_split
    zp = geo.palm_half_z
    # The palm's half of the lap joint: full bar up to the knuckle, down to the base.
    solid = f.prism(f.rect(0.0, j1, bottom, h0) + f.circle(j1, 0.0, k)
                    + f.rect(j1, j1 + k, bottom, 0.0), -zp, za1)
    # Flexor: from the motor below, travelling along model.flexor_entry, to t0. The line arrives along the entry direction in a straight bore tangent to t0's exit post,
    # wraps the post and leaves into its exit fan.
    ex0 = flexor_exits(design, geo)["t0"]
    p0, g0 = line_of(ex0)
    zf = lay.z_flexor
    top = np.array([*p0, zf])
    e = np.array([*g0, 0.0])
    solid = (solid + f.capsule(top, top - e * 3.0, geo.boss_r)
             + post_solids([ex0], design=design, z_mm=zf, half_height_mm=_post_half_height(design, geo)))
    run = (p0[1] - bottom + 1.0) / max(g0[1], 1e-6)
    bar = f.prism(f.rect(-(j1 - geo.e_palm), j1 - geo.e_palm, bottom, h0), -zp, zp)
    cuts = [exit_cuts([ex0], [bore_from(ex0, run, design=design)], design=design, z_mm=zf,
                      slot_mm=lay.slot_mm, outline=(solid + bar).slice(zf), joints=[(j1, 0.0, m.r1_mm, _reach(design, "t0"))])]
    # Mandrel slots and the pin's blind hole.
    cuts.append(_mandrel_cuts(design, geo, "proximal", j1))
    cuts.append(_pin_hole(design, geo, j1))
    cuts.append(_leg_slot(design, geo, j1, joint_legs(design, hw, "proximal")[0]))
    # Extensor: leaves the r1 mandrel at its bottom tangent heading to the palm centre, bends
    # down (radius EXTENSOR_BEND_MM) into the spring pocket; an M3 screw below tensions it.
    z = lay.z_aux
    r1 = m.r1_mm
    pa = palm_aux_layout(design, geo)
    x_leave, xb, xs = pa.x_leave, pa.x_bend, pa.x_drop
    rb = EXTENSOR_BEND_MM
    cuts.append(f.rod((x_leave + 0.5, -r1, z), (xb, -r1, z), geo.channel_r))
    cuts.append(f.bend((xb, -r1 - rb), rb, geo.channel_r, 90.0, 90.0, z))
    pocket_r, pocket_top, pocket_bottom = extensor_pocket(design)
    cuts.append(f.rod((xs, -r1 - rb + CSG_OVERLAP_MM, z), (xs, pocket_top, z), geo.channel_r))
    cuts.append(f.rod((xs, pocket_top + CSG_OVERLAP_MM, z), (xs, pocket_bottom, z), pocket_r))
    cuts.append(f.rod((xs, bottom - 0.1, z), (xs, pocket_bottom + 0.01, z), M3_CLEAR_MM / 2))
    # Counterbore: the screw's head sits flush with the mounting face when screwed fully in.
    cuts.append(f.rod((xs, bottom - 0.1, z), (xs, bottom + M3_HEAD_H_MM, z),
                      hole_radius(M3_HEAD_D_MM, fab.running_clearance_mm)))
    cuts.append(nut_trap(design, geo, xs, pa.nut_y, z, zp))
    # Constraint tendon: wraps the puck's cam in its own plane below the bars, leaves it into a
    # channel down through the palm, where an M3 screw driven in from the -z face across the
    # channel anchors it (the line winds on it) (cadgen.geometry.constraint_cams).
    cl = constraint_layout(design, geo)
    cuts.append(palm_cut(cl, j1))
    cuts.append(anchor_hole(cl, j1, -zp, CONSTRAINT_ANCHOR_DEPTH_MM))
    return solid, Manifold.batch_boolean(cuts, OpType.Add)


def nut_trap(design: Design, geo: Geometry, xs: float, nut_y: float, z: float, zp: float) -> Manifold:
    """The tensioning screw's nut trap: a slot as wide as the nut across its flats (slip fit)
    from the palm's -z face along +z, ending in the nut's own hexagon centred on the screw axis
    (corners along z), so a nut pushed in to the end sits on the axis; the flats hold it
    against turning."""
    slip = design.fabrication.slip_clearance_mm
    af = M3_NUT_AF_MM + slip
    y0, y1 = nut_y - (M3_NUT_T_MM + slip) / 2, nut_y + (M3_NUT_T_MM + slip) / 2
    # hexagon in (x_cs, y_cs) with its corners on x_cs, extruded along z_cs; then
    # (x_cs, y_cs, z_cs) -> (z, x, y): corners along the palm's z, flats facing +-x, thickness y.
    hexagon = Manifold.extrude(f.hexagon(0.0, 0.0, af), y1 - y0)
    m = np.array([[0.0, 1.0, 0.0, xs], [0.0, 0.0, 1.0, y0], [1.0, 0.0, 0.0, z]])
    slot = f.prism(f.rect(xs - af / 2, xs + af / 2, y0, y1), -zp - 1.0, z)
    return hexagon.transform(m) + slot


@dataclass(frozen=True)
class PalmAuxLayout:
    """x positions (palm frame, mm) of the right finger's extensor and constraint paths in the
    palm (aux plane), shared by the palm, the gate and the tendon lengths."""

    x_leave: float  # the extensor leaves the r1 mandrel's slot (bottom tangent at y = -r1)
    x_bend: float  # start of the extensor's 90 deg bend down
    x_drop: float  # axis of the extensor's drop, its spring pocket and the tensioning screw
    x_anchor: float  # inboard limit of the palm's flexor channel: a screw's tap bore and a wall inboard of the extensor's drop
    nut_y: float  # mid-height of the tensioning screw's nut trap


def palm_aux_layout(design: Design, geo: Geometry) -> PalmAuxLayout:
    """Where the palm's extensor and constraint paths run for the right finger (mm)."""
    d, m = design.dimensions, design.mandrels
    j1 = d.palm_length_mm / 2
    x_leave = j1 - math.sqrt(geo.cut_r ** 2 - m.r1_mm ** 2)
    xb = x_leave - EXTENSOR_BEND_INSET_MM
    return PalmAuxLayout(
        x_leave=x_leave, x_bend=xb, x_drop=xb - EXTENSOR_BEND_MM,
        # inboard of the extensor's drop by a tap bore, a wall and the extensor channel (the flexor
        # channel's inboard limit, palm_flexor_limits)
        x_anchor=xb - EXTENSOR_BEND_MM - geo.channel_r - design.fabrication.min_wall_mm - M3_TAP_MM / 2
        - ANCHOR_MARGIN_MM,
        # above the counterbored head by a wall (the head sits flush with the bottom face)
        nut_y=-d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM + M3_HEAD_H_MM + design.fabrication.min_wall_mm
        + M3_NUT_T_MM / 2 + 0.5)


def constraint_channel_ends(design: Design, geo: Geometry) -> dict[str, tuple[float, float]]:
    """Where the constraint line's free spans past the joints end, in joint frames (``palm`` and
    ``proximal_j1`` with J1 at the origin, ``proximal_j2`` and ``distal`` with J2 at the origin):
    its departure from the palm's cam towards the anchor, the middle of the span along the
    proximal link, and its tie on the distal link's cam (:mod:`cadgen.geometry.constraint_cams`,
    :mod:`cadgen.geometry.constraint_path`)."""
    return constraint_layout(design, geo).line_ends(design.dimensions.proximal_length_mm)


def constraint_grooves(design: Design, geo: Geometry) -> dict[str, Groove]:
    """Where each joint's constraint cam has its groove (:class:`constraint_path.Groove`): on the
    palm (the J1 puck) at J1 and on the distal link (its cam plate) at J2."""
    return constraint_layout(design, geo).grooves()


def palm_flexor_limits(design: Design, geo: Geometry) -> tuple[float, float]:
    """(lowest, highest) x (palm frame, mm) the palm's flexor channel may take anywhere along its
    run from the bottom face to t0, for the right finger.

    * lowest: beyond -(L0/2 - e_palm) the palm keeps no bar in the right finger's flexor plane
      (the left finger's proximal link swings through there), so the channel and its wall must
      lie inboard of that;
    * highest: a screw's tap bore, a wall and its own radius inboard of the extensor's drop
      (``x_anchor``: where the constraint's anchor screw stood before the constraint had its own
      plane; kept, so the flexor exits and the search bounds did not move); the extensor's drop,
      spring pocket and screw lie further out.
    """
    j1 = design.dimensions.palm_length_mm / 2
    pa = palm_aux_layout(design, geo)
    lo = -(j1 - geo.e_palm) + geo.channel_r + design.fabrication.min_wall_mm
    hi = pa.x_anchor - M3_TAP_MM / 2 - design.fabrication.min_wall_mm - geo.channel_r
    return lo, hi


def palm_flexor_foot(design: Design, geo: Geometry) -> tuple[float, float, float]:
    """Where the right finger's flexor line leaves the palm's bottom face (palm frame, mm): its
    channel's axis (tangent to t0's exit post, along model.flexor_entry) at the bottom face."""
    d = design.dimensions
    ex0 = flexor_exits(design, geo)["t0"]
    p0, g0 = line_of(ex0)
    p0 = p0 + post_shift(ex0, ex0.channel_dir, design.fabrication.channel_clearance_mm)
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    x_bottom = float(p0[0] - (p0[1] - bottom) * g0[0] / max(g0[1], 1e-6))
    return x_bottom, bottom, geo.lay.z_flexor


def palm_flexor_run(design: Design, geo: Geometry) -> tuple[float, float]:
    """(lowest, highest) x (palm frame, mm) of the palm's flexor channel axis between the bottom
    face and where it meets t0's exit post (it travels along model.flexor_entry, tangent to the
    post: see :mod:`cadgen.geometry.exits`)."""
    d = design.dimensions
    ex0 = flexor_exits(design, geo)["t0"]
    p0, g0 = line_of(ex0)
    p0 = p0 + post_shift(ex0, ex0.channel_dir, design.fabrication.channel_clearance_mm)
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    x_top = float(p0[0])
    x_bottom = float(p0[0] - (p0[1] - bottom) * g0[0] / max(g0[1], 1e-6))
    return min(x_top, x_bottom), max(x_top, x_bottom)
