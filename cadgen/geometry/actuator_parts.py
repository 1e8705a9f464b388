"""The actuator's printed parts for a design: the spool on its horn and the bracket, sized from
the one actuator choice (:func:`cadgen.parts.choose.choose_actuator`), with the bought parts they
need; and, placed under the palm (:mod:`cadgen.geometry.drive`), the bracket's palm side with the
flexors' run-out to the spool.
"""

from __future__ import annotations

from dataclasses import dataclass

from manifold3d import Manifold, OpType

from ..catalog.actuator_select import ActuatorChoice, select_actuator
from ..design import Design
from .drive import DriveLayout, drive_layout, idler_pitch_mm, palm_side
from .features import circle, prism
from .motor_mount import MountLayout, motor_mount, motor_plate_holes, mount_layout
from .parts import Geometry
from .spool import SpoolLayout, spool, spool_layout


@dataclass(frozen=True)
class ActuatorParts:
    """The choice, the two printed parts (in their own frames) and their bought-part lines."""

    choice: ActuatorChoice
    spool_layout: SpoolLayout
    spool: Manifold
    mount_layout: MountLayout
    mount: Manifold

    def bom_lines(self) -> list[dict]:
        """The actuator itself, then the screws of the spool and of the bracket."""
        act = self.choice.actuator
        return [{"part_id": act.part_id, "qty": 1, "what": "actuator"},
                *self.spool_layout.bom_lines(), *self.mount_layout.bom_lines()]


@dataclass(frozen=True)
class Drive:
    """The actuator's parts placed under the palm: the layout and the bracket in the palm frame
    (motor plate, ribs and robot face from :mod:`cadgen.geometry.motor_mount` joined to the top
    plate, pillars and flexor lugs of :func:`cadgen.geometry.drive.palm_side`)."""

    parts: ActuatorParts
    layout: DriveLayout
    bracket: Manifold

    def spool_placed(self) -> Manifold:
        """The spool on the horn, in the palm frame."""
        return self.parts.spool.transform(self.layout.spool_to_palm())

    def in_palm(self, solid_in_body_frame: Manifold) -> Manifold:
        """A solid drawn in the actuator's body frame, placed in the palm frame."""
        return solid_in_body_frame.transform(self.layout.body_to_palm())


def parts_for_choice(design: Design, choice: ActuatorChoice, travel_mm: float, *,
                     drum_pitch_min_mm: float = 0.0) -> ActuatorParts:
    """Spool and bracket (own frames) for an actuator already chosen; ``drum_pitch_min_mm`` the
    least height between the spool's drum middles (:func:`drive_for` sets it for the idlers)."""
    a, fab = design.actuator, design.fabrication
    sp = spool_layout(actuator=choice.actuator, line_radius_mm=choice.spool_radius_mm, travel_mm=travel_mm,
                      line_diameter_mm=fab.tendon_diameter_mm, channel_clearance_mm=fab.channel_clearance_mm,
                      running_clearance_mm=fab.running_clearance_mm, min_wall_mm=fab.min_wall_mm,
                      drum_pitch_min_mm=drum_pitch_min_mm)
    mt = mount_layout(actuator=choice.actuator, robot_flange=a.robot_flange, opening_radius_mm=sp.hub_radius_mm,
                      running_clearance_mm=fab.running_clearance_mm, min_wall_mm=fab.min_wall_mm)
    return ActuatorParts(choice=choice, spool_layout=sp, spool=spool(sp), mount_layout=mt, mount=motor_mount(mt))


def actuator_parts(design: Design, *, spool_force_n, travel_mm: float,
                   spool_radius_min_mm: float | None = None) -> ActuatorParts:
    """Choose the actuator for a given spool force and travel and build its spool and bracket
    (CadgenError/StageError in one line); the pipeline uses the choice made once in
    :func:`cadgen.parts.chosen_parts` and :func:`drive_for` instead.

    ``spool_radius_min_mm`` overrides the template's lower radius bound.
    """
    a, fab = design.actuator, design.fabrication
    r_min = a.spool_radius_min_mm if spool_radius_min_mm is None else spool_radius_min_mm
    choice = select_actuator(spool_force_n=spool_force_n, travel_mm=travel_mm, spool_radius_min_mm=r_min,
                             spool_radius_max_mm=a.spool_radius_max_mm, safety_factor=a.safety_factor, part=a.part,
                             line_diameter_mm=fab.tendon_diameter_mm, clearance_mm=fab.running_clearance_mm)
    return parts_for_choice(design, choice, travel_mm)


def drive_for(design: Design, geo: Geometry, choice: ActuatorChoice, travel_mm: float) -> Drive:
    """The chosen actuator's parts placed under the palm, the bracket whole in the palm frame.

    The drums' middles are at least :func:`cadgen.geometry.drive.idler_pitch_mm` apart in height:
    each idler sits at its drum's height, so the upper idler's clevis then clears the lower
    idler's flanges wherever the two stand across the palm."""
    parts = parts_for_choice(design, choice, travel_mm, drum_pitch_min_mm=idler_pitch_mm(design))
    layout = drive_layout(design, geo, parts.spool_layout, horn_protrusion_mm=choice.actuator.horn_protrusion_mm)
    mt = parts.mount_layout
    extra, cuts = palm_side(layout, plate_mm=mt.plate_mm)
    # the motor plate's holes go through whatever of the palm side lies in the plate too
    holes = Manifold.batch_boolean([prism(circle(x, y, dia / 2), -0.1, mt.plate_mm + 0.1)
                                    for x, y, dia in motor_plate_holes(mt)], OpType.Add)
    bracket = (parts.mount.transform(layout.body_to_palm()) + extra) - cuts - holes.transform(layout.body_to_palm())
    return Drive(parts=parts, layout=layout, bracket=bracket)
