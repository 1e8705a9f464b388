"""The printed spool on the actuator's horn: two drums (one per flexor) between flanges.

Spool frame: z along the output axis, z = 0 on the horn's outer face, the spool above it.

* Hub: a disc screwed to the horn by ISO 4762 screws on the horn's bolt circle (clearance holes,
  heads on the hub's top face), with a recess underneath for the horn's centre boss. The drums
  and flanges above it are smaller than the circle the screw heads stand on, so the screws are
  driven from above with the spool in place.
* Drums: the line winds in one layer at ``line_radius_mm`` (the line's centre: the moment arm),
  on a core of radius line radius - line diameter / 2. Each drum is wide enough for the turns the
  travel needs plus :data:`~cadgen.catalog.actuator_select.ROTATION_MARGIN` plus one turn kept on
  the drum, at a pitch of 1.2 line diameters. The flange between the drums is thickened where
  the drive asks for a larger height between the drums' middles (``drum_pitch_min_mm``: the two
  run-out idlers, one per drum height, must pass each other). Flanges rise
  :data:`~cadgen.catalog.actuator_select.FLANGE_LIP_MM` above the wound line: the hub's top face
  is the lower flange of the lower drum.
* Tie-off: each flexor enters its drum through a radial bore at mid-drum, turns up a central
  bore and leaves through the top face next to a post. The maker pulls both lines taut with the
  fingers open, takes turns round the post and ties off: the tension is set by hand and the
  wraps on the drum carry the load (capstan), not the knot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from manifold3d import Manifold, OpType

from ..catalog import load
from ..catalog.actuator_select import FLANGE_LIP_MM, ROTATION_MARGIN
from ..catalog.actuators import Actuator, thread_diameter_mm
from ..errors import StageError
from .features import rod, zcyl
from .fasteners import clearance_mm, head_diameter_mm

#: Line pitch on the drum, in line diameters (one layer, turns side by side with a little play).
WIND_PITCH = 1.2
#: Flange thickness (mm): a printed disc the line pulls on sideways.
FLANGE_MM = 1.6
#: Least hub thickness under the screw heads (mm).
HUB_MIN_MM = 2.5
#: The tie-off post on the top face: diameter (largest, least) and height (mm).
POST_D_MM, POST_MIN_D_MM, POST_H_MM = 3.0, 2.0, 4.0


@dataclass(frozen=True)
class SpoolLayout:
    """Every dimension of the spool (mm) and the screws that hold it, derived from its inputs."""

    actuator_id: str
    line_radius_mm: float
    line_diameter_mm: float
    core_radius_mm: float
    flange_radius_mm: float
    hub_radius_mm: float
    hub_thickness_mm: float
    drum_width_mm: float
    turns_per_drum: float
    horn_pcd_mm: float
    horn_holes: int
    hole_d_mm: float
    boss_recess_d_mm: float
    boss_recess_h_mm: float
    bore_d_mm: float
    post_d_mm: float
    post_x_mm: float
    screw: load.Screw
    travel_mm: float
    middle_flange_mm: float = FLANGE_MM

    @property
    def drum_z_mm(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(z0, z1) of the lower and the upper drum."""
        z0 = self.hub_thickness_mm
        z1 = z0 + self.drum_width_mm
        z2 = z1 + self.middle_flange_mm
        return (z0, z1), (z2, z2 + self.drum_width_mm)

    @property
    def height_mm(self) -> float:
        """Top face height (without the post)."""
        return self.drum_z_mm[1][1] + FLANGE_MM

    def bom_lines(self) -> list[dict]:
        """What the spool needs besides itself: the horn screws."""
        return [{"part_id": self.screw.part_id, "qty": self.horn_holes, "what": "spool to horn"}]


def spool_layout(*, actuator: Actuator, line_radius_mm: float, travel_mm: float, line_diameter_mm: float,
                 channel_clearance_mm: float, running_clearance_mm: float, min_wall_mm: float,
                 drum_pitch_min_mm: float = 0.0) -> SpoolLayout:
    """The spool's dimensions for this actuator and line radius; StageError if they do not fit."""
    act = actuator
    if not act.buildable:
        raise StageError("build", f"spool: actuator {act.part_id} has no horn pattern in the catalog"
                                  f" ({', '.join(act.missing_geometry())} blank)")
    d = line_diameter_mm
    core = line_radius_mm - d / 2
    flange = line_radius_mm + d / 2 + FLANGE_LIP_MM
    head_d = head_diameter_mm(act.horn_thread)
    head_inner = act.horn_pcd_mm / 2 - head_d / 2
    if flange + running_clearance_mm > head_inner + 1e-9:
        raise StageError("build", f"spool: line radius {line_radius_mm:.2f} mm gives flanges of radius {flange:.2f} mm"
                                  f" that reach the {act.horn_thread} screw heads on PCD {act.horn_pcd_mm:g}"
                                  f" (at most {head_inner - running_clearance_mm - FLANGE_LIP_MM - d / 2:.2f} mm)")
    bore = d + channel_clearance_mm
    # The central bore carries both lines: its radius is one bore diameter.
    if core < bore + min_wall_mm:
        raise StageError("build", f"spool: core radius {core:.2f} mm leaves less than {min_wall_mm:g} mm wall"
                                  f" round the {2 * bore:.2f} mm tie-off bore")
    # The post stands on the top flange between the central bore (radius = bore) and the rim,
    # 0.5 mm from the bore and 0.2 mm inside the rim.
    post_d = min(POST_D_MM, flange - bore - 0.7)
    if post_d < POST_MIN_D_MM:
        raise StageError("build", f"spool: top flange radius {flange:.2f} mm leaves no room for a"
                                  f" {POST_MIN_D_MM:g} mm tie-off post beside the central bore")
    post_x = flange - post_d / 2 - 0.2
    turns = travel_mm * (1 + ROTATION_MARGIN) / (2 * math.pi * line_radius_mm) + 1.0
    width = max(3.0, turns * WIND_PITCH * d + d)
    hole_d = clearance_mm(act.horn_thread)
    hub_r = max(act.horn_od_mm / 2, act.horn_pcd_mm / 2 + head_d / 2 + 0.5)
    boss_d = act.horn_boss_d_mm or 0.0
    boss_h = act.horn_boss_h_mm or 0.0
    recess_d = boss_d + 2 * running_clearance_mm if boss_d > 0 else 0.0
    recess_h = boss_h + running_clearance_mm if boss_h > 0 else 0.0
    hub_min = max(HUB_MIN_MM, recess_h + min_wall_mm)
    hub_t, screw = _hub_and_screw(act, hub_min)
    return SpoolLayout(actuator_id=act.part_id, line_radius_mm=line_radius_mm, line_diameter_mm=d,
                       core_radius_mm=core, flange_radius_mm=flange, hub_radius_mm=hub_r, hub_thickness_mm=hub_t,
                       drum_width_mm=width, turns_per_drum=turns, horn_pcd_mm=act.horn_pcd_mm,
                       horn_holes=act.horn_holes, hole_d_mm=hole_d, boss_recess_d_mm=recess_d,
                       boss_recess_h_mm=recess_h, bore_d_mm=bore, post_d_mm=post_d, post_x_mm=post_x,
                       screw=screw, travel_mm=travel_mm,
                       middle_flange_mm=max(FLANGE_MM, drum_pitch_min_mm - width))


def _hub_and_screw(act: Actuator, hub_min_mm: float) -> tuple[float, load.Screw]:
    """The thinnest hub >= ``hub_min_mm`` and the shortest catalog screw through it into the horn:
    at most the tapped depth - 0.2 mm engaged (never bottoming out), at least 1.5 thread diameters
    (or the whole usable depth where the horn's thread is shorter)."""
    usable = act.horn_depth_mm - 0.2
    engage_min = min(1.5 * thread_diameter_mm(act.horn_thread), usable)
    for s in sorted((s for s in load.screws() if s.thread == act.horn_thread), key=lambda s: s.length_mm):
        hub_t = max(hub_min_mm, s.length_mm - usable)
        if s.length_mm - hub_t >= engage_min - 1e-9:
            return hub_t, s
    raise StageError("build", f"spool on {act.part_id} horn: no catalog {act.horn_thread} screw engages"
                              f" {engage_min:.2f}-{usable:.2f} mm through a hub of at least {hub_min_mm:.2f} mm")


def horn_hole_centres(layout: SpoolLayout) -> list[tuple[float, float]]:
    """(x, y) of the hub's screw holes: the horn's bolt circle, the first hole on +x."""
    r = layout.horn_pcd_mm / 2
    n = layout.horn_holes
    return [(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)) for k in range(n)]


def spool(layout: SpoolLayout) -> Manifold:
    """The spool solid in its frame (see the module)."""
    L = layout
    (a0, a1), (b0, b1) = L.drum_z_mm
    top = L.height_mm
    body = [zcyl(0, 0, L.hub_radius_mm, 0.0, L.hub_thickness_mm),
            zcyl(0, 0, L.core_radius_mm, L.hub_thickness_mm - 0.01, top),
            zcyl(0, 0, L.flange_radius_mm, a1, b0),
            zcyl(0, 0, L.flange_radius_mm, b1, top)]
    body.append(zcyl(L.post_x_mm, 0, L.post_d_mm / 2, top - 0.01, top + POST_H_MM))
    solid = Manifold.batch_boolean(body, OpType.Add)
    cuts = [zcyl(x, y, L.hole_d_mm / 2, -0.1, L.hub_thickness_mm + 0.1) for x, y in horn_hole_centres(L)]
    if L.boss_recess_d_mm > 0:
        cuts.append(zcyl(0, 0, L.boss_recess_d_mm / 2, -0.1, L.boss_recess_h_mm))
    bore_r = L.bore_d_mm / 2
    z_low = (a0 + a1) / 2
    z_high = (b0 + b1) / 2
    # Central bore (both lines) from below the lower radial bore to the top face, then one radial
    # bore per drum: the lower along +x, the upper along +y, each from the axis out of the core.
    cuts.append(zcyl(0, 0, 2 * bore_r, z_low - 2 * bore_r, top + 0.1))
    out = L.core_radius_mm + 0.5
    cuts.append(rod((0, 0, z_low), (out, 0, z_low), bore_r))
    cuts.append(rod((0, 0, z_high), (0, out, z_high), bore_r))
    return solid - Manifold.batch_boolean(cuts, OpType.Add)
