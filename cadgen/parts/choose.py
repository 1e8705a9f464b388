"""What is bought for one design: every part chosen once, from the room the layout leaves.

The catalog (:mod:`cadgen.catalog.select`) chooses a part for a given room; the geometry
(:mod:`cadgen.geometry.envelope`, :mod:`cadgen.geometry.layout`) says how much room a design
leaves; the kinetics (:mod:`cadgen.kinetics.travel`, :mod:`cadgen.kinetics.actuator`) say how far
the springs must wind and how hard the tendon pulls. This module puts the three together.
"""

from __future__ import annotations

import dataclasses

from ..catalog import load
from ..catalog.actuator_select import ActuatorChoice, select_actuator
from ..catalog.actuators import actuators, unknown_id_message
from ..catalog.select import (ChosenParts, Selection, admissible_deflection_rad, select_extension_spring,
                              select_tendon_line, select_torsion_spring)
from ..design import Design
from ..errors import CadgenError
from ..geometry.envelope import extensor_spring_envelope, joint_spring_envelope
from ..geometry.layout import joint_layout
from ..kinetics.actuator import actuator_requirements
from ..kinetics.travel import extensor_travel_mm, joint_travel_rad

def joint_pin(design: Design, bearing: load.Bearing) -> load.Pin:
    """The pin the joint layout is built around (:func:`cadgen.geometry.joint.stack_pin`): the
    shortest catalog pin that runs flush through the whole bearing with >= 2 diameters engaged."""
    return load.pin(joint_layout(design, bearing).pin_id)


def _by_id(design: Design, field: str, lookup, part_id: str):
    """A catalog row by id; an unknown id names the template field that holds it."""
    try:
        return lookup(part_id)
    except load.CatalogError as exc:
        raise load.CatalogError(f"{design.source}: {field} = {part_id!r}: {exc}") from None


def chosen_parts(design: Design, *, strict: bool = False) -> ChosenParts:
    """The parts of ``design``: ids from ``design.parts`` where set, otherwise selected here.

    If no torsion spring can hold the design's pretension plus the joint travel, ``strict``
    raises the selection's error; otherwise the spring closest in rate that fits at zero
    pretension (deflection = travel) is chosen and the Selection carries a warning saying so
    (the pretension must then come down: :func:`cadgen.parts.snap.snap_design` does that).
    """
    fab, springs, parts = design.fabrication, design.springs, design.parts
    bearing = _by_id(design, "fabrication.bearing", load.bearing, fab.bearing)
    # The pin the joint layout takes (blind hole to the knuckle's outer face), as the build uses.
    pin = joint_pin(design, bearing)
    travel1, travel2 = joint_travel_rad(design)
    selections: dict[str, Selection | None] = {}

    def torsion(field: str, joint: str, rate: float, deflection: float) -> load.TorsionSpring:
        chosen_id = getattr(parts, field)
        if chosen_id:
            selections[field] = None
            return _by_id(design, f"parts.{field}", load.torsion_spring, chosen_id)
        envelope = joint_spring_envelope(design, joint, bearing)
        try:
            sel = select_torsion_spring(rate, deflection, envelope)
        except CadgenError as exc:
            if strict:
                raise
            travel = travel1 if joint == "proximal" else travel2
            relaxed = select_torsion_spring(rate, travel, envelope)
            room = admissible_deflection_rad(relaxed.part, envelope) - travel
            sel = dataclasses.replace(relaxed, warning=(
                f"no spring holds the design's {joint} pretension ({exc}); chose the closest rate that"
                f" fits at zero pretension, which admits a pretension of at most {room:.3g} rad"))
        selections[field] = sel
        return sel.part

    proximal = torsion("proximal_spring", "proximal", springs.k1_nmm_per_rad,
                       springs.pretension1_rad + travel1)
    distal = torsion("distal_spring", "distal", springs.k2_nmm_per_rad,
                     springs.pretension2_rad + travel2)
    if parts.extensor_spring:
        extensor = _by_id(design, "parts.extensor_spring", load.extension_spring, parts.extensor_spring)
        selections["extensor_spring"] = None
    else:
        max_od, max_len = extensor_spring_envelope(design)
        sel = select_extension_spring(springs.extensor_rate_n_per_mm, springs.extensor_pretension_mm,
                                      extensor_travel_mm(design), max_od, max_len)
        selections["extensor_spring"] = sel
        extensor = sel.part
    requirement = actuator_requirements(design, fab.grip_force_n)
    if parts.tendon_line:
        tendon = _by_id(design, "parts.tendon_line", load.tendon_line, parts.tendon_line)
    else:
        # The line carries the largest of the enveloping force and the squeezing tension the
        # actuator needs for the design's grip force.
        squeeze = requirement["tendon_force_squeezing_n"] or 0.0
        need = max(design.model.f_envel_n, design.model.f_close_n, squeeze)
        try:
            tendon = select_tendon_line(fab.tendon_diameter_mm, need)
        except CadgenError:
            if strict:
                raise
            # Nothing is strong enough at this diameter: the strongest that fits, and the BOM's
            # tendon check warns that the grip force must come down.
            fits = [t for t in load.tendon_lines() if t.diameter_mm <= fab.tendon_diameter_mm]
            if not fits:
                raise
            tendon = max(fits, key=lambda t: (t.rated_load_n, t.part_id))
    choice, refusal = choose_actuator(design, requirement)
    return ChosenParts(bearing=bearing, pin=pin, proximal_spring=proximal, distal_spring=distal,
                       extensor_spring=extensor, tendon=tendon, selections=selections,
                       actuator_requirement=requirement, actuator=choice, actuator_refusal=refusal)


def spool_radius_floor_mm(design: Design) -> float:
    """Smallest spool radius (line centre) allowed: the template's lower bound, and no less than
    the line's minimum bend radius on the drum core (core = radius - line diameter / 2)."""
    fab = design.fabrication
    return max(design.actuator.spool_radius_min_mm, fab.min_bend_radius_mm + fab.tendon_diameter_mm / 2)


def choose_actuator(design: Design, requirement: dict) -> tuple[ActuatorChoice | None, str | None]:
    """The actuator for the design's one requirement (spool force and travel), or (None, the
    one-line reason nothing fits). An unknown ``actuator.part`` id is a template error: raised,
    naming the nearest ids and listing the valid ones."""
    a, fab = design.actuator, design.fabrication
    if a.part != "auto" and a.part not in {row.part_id for row in actuators()}:
        raise CadgenError(f"{design.source}: actuator.part = {a.part!r}: {unknown_id_message(a.part, actuators())}")
    try:
        choice = select_actuator(spool_force_n=requirement["spool_force_n"], travel_mm=requirement["travel_max_mm"],
                                 spool_radius_min_mm=spool_radius_floor_mm(design),
                                 spool_radius_max_mm=a.spool_radius_max_mm, safety_factor=a.safety_factor,
                                 part=a.part, line_diameter_mm=fab.tendon_diameter_mm,
                                 clearance_mm=fab.running_clearance_mm)
    except CadgenError as exc:
        return None, (f"{exc} (spool force {requirement['spool_force_n']:.1f} N = {requirement['governs']}"
                      f" requirement at fabrication.grip_force_n = {fab.grip_force_n:g} N,"
                      f" model.f_envel_n = {design.model.f_envel_n:g} N, x {requirement['runout_factor']:.4f}"
                      f" for the run-out idlers)")
    return choice, None
