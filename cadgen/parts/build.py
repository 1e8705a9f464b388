"""A design's parts chosen once and handed to the geometry: hardware, assembly, buildable bounds."""

from __future__ import annotations

import dataclasses

from ..catalog import load
from ..catalog.select import ChosenParts
from ..design import Design
from ..dimensions.problem import DEFAULT_BOUNDS
from ..errors import CadgenError
from ..geometry.assembly import Assembly, build_assembly, hardware, narrowed_to_layout, routing_bounds
from ..geometry.layout import joint_layout
from ..geometry.link_room import LinkRoom, link_room
from ..geometry.parts import Hardware
from .choose import chosen_parts


def hardware_for(design: Design, chosen: ChosenParts | None = None) -> Hardware:
    """What the printed parts of ``design`` are sized for, from ``chosen`` (chosen here if None)."""
    return hardware(design, chosen if chosen is not None else chosen_parts(design))


def layout_room(design: Design) -> LinkRoom:
    """The room the printed parts' layout leaves the link dimensions, for the design's bearing
    (:mod:`cadgen.geometry.link_room`): what the dims search must keep to be buildable."""
    return link_room(design, joint_layout(design, load.bearing(design.fabrication.bearing)))


def assemble(design: Design, *, with_drive: bool = True) -> Assembly:
    """Choose the parts of ``design`` once and build its assembly from them (``assembly.chosen``
    carries the choice on to the BOM); without ``with_drive`` only the fingers and the palm (what
    a simulator needs: no motor, spool or bracket, and no refusal when no motor is strong enough)."""
    return build_assembly(design, chosen_parts(design), with_drive=with_drive)


def with_buildable_bounds(design: Design) -> Design:
    """The design with its routing search bounds narrowed to what the part layout can build
    with the parts chosen for it (see :func:`cadgen.geometry.assembly.routing_bounds`)."""
    return narrowed_to_layout(design, hardware_for(design))


#: The palm routing point t0 needs at least this much room along the palm (mm).
MIN_T0_RANGE_MM = 1.0


def with_buildable_palm(design: Design) -> Design:
    """The design with the lower bound of the palm length L0 raised to what the palm's layout
    needs for the flexor's routing point t0 (its buildable x range must be at least
    MIN_T0_RANGE_MM long).

    The range's outer end moves with the palm's end (one mm of palm, one mm of range) and its
    inner end is fixed by the joint's knuckle and the channel's wall, so the shortest palm is
    the current one minus the range's length plus the minimum. The dims search otherwise drives
    the palm to its 20 mm bound, where no t0 can be built.
    """
    lo, hi = routing_bounds(design, hardware_for(design))["t0x"]
    need = design.dimensions.palm_length_mm - (hi - lo) + MIN_T0_RANGE_MM
    bounds = dict(design.bounds)
    low, high = design.bound("L0", DEFAULT_BOUNDS["L0"])
    if need > low:
        if need >= high:
            raise CadgenError(f"{design.source}: bounds.L0 = [{low:g}, {high:g}]: the palm's layout needs "
                              f"L0 >= {need:.1f} mm for the flexor's routing point; raise the upper bound")
        bounds["L0"] = (need, high)
    return dataclasses.replace(design, bounds=bounds)
