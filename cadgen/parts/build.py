"""A design's parts chosen once and handed to the geometry: hardware, assembly, buildable bounds."""

from __future__ import annotations

from ..catalog import load
from ..catalog.select import ChosenParts
from ..design import Design
from ..geometry.assembly import Assembly, build_assembly, hardware, narrowed_to_layout
from ..geometry.layout import joint_layout
from ..geometry.parts import Hardware
from .choose import chosen_parts


def hardware_for(design: Design, chosen: ChosenParts | None = None) -> Hardware:
    """What the printed parts of ``design`` are sized for, from ``chosen`` (chosen here if None)."""
    return hardware(design, chosen if chosen is not None else chosen_parts(design))


def knuckle_radius_mm(design: Design) -> float:
    """Radius of the printed joint knuckles for the design's bearing and spring room: where the
    two fingers' distal joints meet at the symmetry plane."""
    return joint_layout(design, load.bearing(design.fabrication.bearing)).knuckle_r_mm


def assemble(design: Design, *, with_drive: bool = True) -> Assembly:
    """Choose the parts of ``design`` once and build its assembly from them (``assembly.chosen``
    carries the choice on to the BOM); without ``with_drive`` only the fingers and the palm (what
    a simulator needs: no motor, spool or bracket, and no refusal when no motor is strong enough)."""
    return build_assembly(design, chosen_parts(design), with_drive=with_drive)


def with_buildable_bounds(design: Design) -> Design:
    """The design with its routing search bounds narrowed to what the part layout can build
    with the parts chosen for it (see :func:`cadgen.geometry.assembly.routing_bounds`)."""
    return narrowed_to_layout(design, hardware_for(design))
