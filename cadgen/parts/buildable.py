"""Whether every part the build places can do its job: the reasons a design is not buildable.

A design is *unbuildable* when a bought part cannot hold what the design asks of it:

* a joint's torsion spring must wind from its pretension at the open pose through the joint's
  travel within the deflection it admits in its joint (rated deflection, stress, wound bore and
  body length: :func:`cadgen.catalog.select.admissible_deflection_rad`); when no catalog spring
  does, the catalog falls back to one that holds less and says so in the BOM;
* the tendon line must be rated at least TENDON_SAFETY_FACTOR times the squeezing tendon force
  at the design's grip force (the BOM's tendon warning).

``cadgen build`` and ``cadgen gripper`` refuse such a design (exit 2, one line naming the part and
the reason) unless ``--allow-unbuildable`` is given; then the BOM carries the reasons as warnings.
"""

from __future__ import annotations

import math

from ..catalog import load
from ..catalog.select import TENDON_SAFETY_FACTOR, ChosenParts, admissible_deflection_rad
from ..design import Design
from ..errors import StageError
from ..geometry.envelope import joint_spring_envelope
from ..kinetics.actuator import actuator_requirements
from ..kinetics.travel import joint_travel_rad

#: What ``--allow-unbuildable`` is called in the messages.
ALLOW_FLAG = "--allow-unbuildable"


def spring_reasons(design: Design, chosen: ChosenParts) -> list[tuple[str, str]]:
    """(part, reason) for each joint spring that cannot wind from its pretension through the
    joint's travel within what it admits in its joint."""
    travel = joint_travel_rad(design)
    out = []
    for i, (field, joint, row, pre) in enumerate((
            ("proximal_spring", "proximal", chosen.proximal_spring, design.springs.pretension1_rad),
            ("distal_spring", "distal", chosen.distal_spring, design.springs.pretension2_rad))):
        admits = admissible_deflection_rad(row, joint_spring_envelope(design, joint, chosen.bearing))
        need = pre + travel[i]
        if need > admits + 1e-9:
            out.append((f"{field} {row.part_id}",
                        f"NOT BUILDABLE: pretension {math.degrees(pre):.1f} deg + joint travel"
                        f" {math.degrees(travel[i]):.1f} deg = {math.degrees(need):.1f} deg exceeds the"
                        f" {math.degrees(admits):.1f} deg it admits in the {joint} joint (rated"
                        f" {math.degrees(row.max_deflection_rad):.1f} deg; the pretension it holds is at most"
                        f" {max(math.degrees(admits - travel[i]), 0.0):.1f} deg)"))
    return out


def tendon_warnings(tendon, act: dict) -> list[str]:
    """A warning when the line's rated load is below the selection's safety factor times the
    tendon force the actuator needs to squeeze at the stated grip force."""
    need = act["tendon_force_squeezing_n"]
    if need is None or tendon.rated_load_n >= TENDON_SAFETY_FACTOR * need:
        return []
    stronger = sorted((t for t in load.tendon_lines() if t.rated_load_n >= TENDON_SAFETY_FACTOR * need),
                      key=lambda t: (t.diameter_mm, t.part_id))
    advice = (f"set parts.tendon_line = \"{stronger[0].part_id}\" ({stronger[0].diameter_mm:g} mm,"
              f" {stronger[0].rated_load_n:.4g} N) and a tendon_diameter_mm to match" if stronger
              else "no catalog line is strong enough: lower the grip force")
    return [f"tendon: {tendon.part_id} is rated {tendon.rated_load_n:.4g} N, below {TENDON_SAFETY_FACTOR:g} x the"
            f" {need:.4g} N squeezing tendon force at a {act['grip_force_n']:g} N grip (knots keep about half"
            f" the rating); {advice}"]


def unbuildable_reasons(design: Design, chosen: ChosenParts) -> list[tuple[str, str]]:
    """(part, reason) for every placed part that cannot do its job (module docstring)."""
    out = spring_reasons(design, chosen)
    act = chosen.actuator_requirement or actuator_requirements(design, design.fabrication.grip_force_n)
    for warning in tendon_warnings(chosen.tendon, act):
        out.append((f"tendon {chosen.tendon.part_id}", "NOT BUILDABLE: " + warning.split(": ", 1)[1]))
    return out


def require_buildable(design: Design, chosen: ChosenParts, *, allow_unbuildable: bool = False) -> list[str]:
    """Raise a one-line StageError naming the first unbuildable part, unless allowed; returns the
    reasons as warning lines (empty for a buildable design)."""
    reasons = unbuildable_reasons(design, chosen)
    if reasons and not allow_unbuildable:
        part, why = reasons[0]
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        raise StageError("build", f"{part}: {why}{more}; {ALLOW_FLAG} builds it anyway, with the warning in the BOM")
    return [f"{part}: {why}" for part, why in reasons]
