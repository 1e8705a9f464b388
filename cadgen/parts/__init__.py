"""The parts of a design, chosen once and handed on: the one place above catalog and geometry.

Use these names (stage code, CLI, tests):

* :func:`chosen_parts` ``(design, *, strict=False) -> ChosenParts`` - every bought part of a design
  (bearing, pin, torsion springs, extensor spring, tendon line) with the selection details;
* :func:`joint_pin` ``(design, bearing) -> Pin`` - the pin the joint layout takes;
* :func:`hardware_for` ``(design, chosen=None) -> Hardware`` - what the printed parts need;
* :func:`assemble` ``(design) -> Assembly`` - choose once, then
  :func:`cadgen.geometry.assembly.build_assembly` ``(design, chosen)``; ``Assembly.chosen``
  carries the choice to the BOM;
* :func:`with_buildable_bounds` ``(design) -> Design`` - routing bounds the layout can build;
* :mod:`cadgen.parts.snap` - snap an optimized design's springs to catalog parts.

Below this package: :mod:`cadgen.catalog` (data and pure selection for a given room),
:mod:`cadgen.geometry` (the room a design leaves, and the parts built for given hardware) and
:mod:`cadgen.kinetics` (joint travel, actuator requirements).
"""

from .build import assemble, hardware_for, layout_room, with_buildable_bounds, with_buildable_palm
from .choose import chosen_parts, joint_pin

__all__ = ["assemble", "chosen_parts", "hardware_for", "joint_pin", "layout_room",
           "with_buildable_bounds", "with_buildable_palm"]
