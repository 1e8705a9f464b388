"""Pure selection of catalog parts for the room they must fit: torsion springs, extensor spring,
tendon line, pin. Each function takes the room (an envelope or limits in mm) as an argument; what
is chosen for a whole design is :func:`cadgen.parts.chosen_parts`.

A spring fits when every rule below holds; among those that fit the one whose rate is closest to
the target (in ratio, |ln(k / k_target)|) wins, ties going to stock parts, then the smaller OD,
then the id. For the extensor spring a stock part within its vendor rate tolerance of the target
counts as exact (:func:`stock_rate_error`), so it beats a made-to-order part that is nominally closer. Every candidate that does not fit keeps the rules that rule it out, so a user can see
why nothing fits.

Torsion-spring rules, at the largest deflection the joint needs (pretension at the open pose plus
the joint's travel over the pose set):
  od        outer diameter <= the pocket the link leaves (envelope.max_od_mm);
  bore      inner diameter after winding up >= the boss it turns on (envelope.min_id_mm);
  length    body length after winding up <= the room across the joint (envelope.max_body_length_mm);
  short     free body length >= what reaches from the seat into the other body (min_body_length_mm);
  wire      wire diameter <= what the leg seat takes (max_wire_mm);
  deflection  rated maximum deflection >= the deflection needed;
  stress    inner-fibre bending stress at the needed moment <= 0.80 S_ut (springcalc);
  hand      both hands available (the two fingers are mirror images).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Sequence

from ..errors import CadgenError
from . import load, springcalc
from .actuator_select import ActuatorChoice
from .load import ExtensionSpring, TendonLine, TorsionSpring

# Tendon line: rated (unknotted) load >= this factor x the largest tendon force of the model.
# Knots keep about half of a braid's strength; the other factor 2 is margin for shock loads.
TENDON_SAFETY_FACTOR = 4.0


@dataclass(frozen=True)
class SpringEnvelope:
    """The room a joint offers a torsion spring (mm)."""

    max_od_mm: float
    min_id_mm: float
    max_body_length_mm: float
    min_body_length_mm: float = 0.0  # the body must reach from one body's seat into the other's pocket
    max_wire_mm: float = math.inf  # the first coil and its leg sit in a seat this deep


@dataclass(frozen=True)
class Selection:
    """The chosen part and, per rejected candidate id, the rules that rule it out."""

    part: object
    rejections: dict[str, str]
    target: float
    needed: dict[str, float]
    warning: str = ""  # set when the part was chosen under relaxed rules (see cadgen.parts.chosen_parts)

    def to_json(self) -> dict:
        return {"part_id": self.part.part_id, "target": self.target, "needed": dict(self.needed),
                "rejected": len(self.rejections), "warning": self.warning}


@dataclass(frozen=True)
class ChosenParts:
    """The bought parts of one design (one of each kind; quantities come from the build)."""

    bearing: load.Bearing
    pin: load.Pin
    proximal_spring: TorsionSpring
    distal_spring: TorsionSpring
    extensor_spring: ExtensionSpring
    tendon: TendonLine
    selections: dict[str, Selection | None]
    #: The one actuator requirement of the design (:func:`cadgen.kinetics.actuator.actuator_requirements`
    #: at its grip force), the motor chosen for it, or the one-line reason none is.
    actuator_requirement: dict | None = None
    actuator: "ActuatorChoice | None" = None
    actuator_refusal: str | None = None

    def ids(self) -> dict[str, str]:
        return {"bearing": self.bearing.part_id, "pin": self.pin.part_id,
                "proximal_spring": self.proximal_spring.part_id,
                "distal_spring": self.distal_spring.part_id,
                "extensor_spring": self.extensor_spring.part_id, "tendon": self.tendon.part_id,
                **({"actuator": self.actuator.actuator.part_id} if self.actuator is not None else {})}


# --------------------------------------------------------------------------------------------
# Torsion springs


def torsion_rule_failures(s: TorsionSpring, deflection_rad: float, envelope: SpringEnvelope) -> list[str]:
    """The rules (module docstring) that ``s`` breaks at ``deflection_rad``; empty if it fits."""
    out = []
    if s.od_mm > envelope.max_od_mm:
        out.append(f"od: {s.od_mm:g} mm > pocket {envelope.max_od_mm:g} mm")
    wound_id = springcalc.wound_inner_diameter_mm(s.wire_mm, s.od_mm, s.body_coils, deflection_rad)
    if wound_id < envelope.min_id_mm:
        out.append(f"bore: wound ID {wound_id:.3g} mm < boss {envelope.min_id_mm:g} mm")
    wound_len = springcalc.wound_body_length_mm(s.body_length_mm, s.wire_mm, deflection_rad)
    if wound_len > envelope.max_body_length_mm:
        out.append(f"length: wound body {wound_len:.3g} mm > room {envelope.max_body_length_mm:g} mm")
    if s.body_length_mm < envelope.min_body_length_mm:
        out.append(f"short: body {s.body_length_mm:g} mm < {envelope.min_body_length_mm:g} mm across the joint's gap")
    if s.wire_mm > envelope.max_wire_mm:
        out.append(f"wire: {s.wire_mm:g} mm > leg seat {envelope.max_wire_mm:g} mm")
    if s.max_deflection_rad < deflection_rad:
        out.append(f"deflection: max {math.degrees(s.max_deflection_rad):.4g} deg"
                   f" < needed {math.degrees(deflection_rad):.4g} deg")
    stress = springcalc.torsion_stress_mpa(s.wire_mm, s.od_mm, s.rate_nmm_per_rad * deflection_rad)
    allow = springcalc.TORSION_ALLOWABLE_FRACTION * springcalc.tensile_strength_mpa(s.wire_mm)
    if stress > allow:
        out.append(f"stress: {stress:.4g} MPa > allowable {allow:.4g} MPa")
    if s.hand != "LR":
        out.append(f"hand: only {s.hand}-hand listed, mirrored fingers need both")
    return out


def admissible_deflection_rad(s: TorsionSpring, envelope: SpringEnvelope) -> float:
    """Largest deflection at which ``s`` still satisfies every rule in ``envelope`` (rad, >= 0).

    Every rule is monotone in the deflection, so bisection on [0, rated maximum] finds it.
    """
    if torsion_rule_failures(s, 0.0, envelope):
        return 0.0
    lo, hi = 0.0, s.max_deflection_rad
    if not torsion_rule_failures(s, hi, envelope):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if torsion_rule_failures(s, mid, envelope):
            hi = mid
        else:
            lo = mid
    return lo


def stock_rate_error(part, target: float, rate: Callable) -> float:
    """Rate error |ln(k / target)| of ``part``, counting a stock part's vendor tolerance as exact.

    A stock row's rate is only guaranteed within its ``rate_tolerance_pct`` (Lee Spring: +-10 %), so
    a stock part whose nominal rate lies within that band of the target is as close as any
    made-to-order part can be shown to be (error 0); outside the band only the excess counts.
    Made-to-order rows (and rows without a tolerance) keep their plain error.
    """
    error = abs(math.log(rate(part) / target))
    tolerance_pct = getattr(part, "rate_tolerance_pct", 0.0)
    if getattr(part, "custom", True) or tolerance_pct <= 0:
        return error
    return max(error - math.log(1 + tolerance_pct / 100), 0.0)


def _choose(candidates: Sequence, target: float, rate: Callable, failures: Callable,
            what: str, needed: dict[str, float], prefer_stock: bool = False) -> Selection:
    if not target > 0:
        raise CadgenError(f"{what}: target rate = {target:g}: must be > 0")
    fitting, rejections = [], {}
    for c in candidates:
        why = failures(c)
        if why:
            rejections[c.part_id] = "; ".join(why)
        else:
            fitting.append(c)
    if not fitting:
        counts: dict[str, int] = {}
        for reasons in rejections.values():
            for reason in reasons.split("; "):
                rule = reason.split(":")[0]
                counts[rule] = counts.get(rule, 0) + 1
        ranked = sorted(candidates, key=lambda c: abs(math.log(rate(c) / target)))[:3]
        nearest = "; ".join(f"{c.part_id} ({rejections[c.part_id]})" for c in ranked)
        raise CadgenError(
            f"{what}: no catalog part fits rate {target:.4g} with "
            + ", ".join(f"{k} {v:.4g}" for k, v in needed.items())
            + "; ruled out by " + ", ".join(f"{rule} ({n} part{'s' if n > 1 else ''})"
                                   for rule, n in sorted(counts.items()))
            + f"; nearest by rate: {nearest}")
    error = ((lambda c: stock_rate_error(c, target, rate)) if prefer_stock
             else (lambda c: abs(math.log(rate(c) / target))))
    best = min(fitting, key=lambda c: (error(c), getattr(c, "custom", False), abs(math.log(rate(c) / target)),
                                       c.od_mm, c.part_id))
    return Selection(part=best, rejections=rejections, target=target, needed=needed)


def select_torsion_spring(rate_nmm_per_rad: float, max_deflection_needed_rad: float,
                          envelope: SpringEnvelope,
                          candidates: Sequence[TorsionSpring] | None = None) -> Selection:
    """The torsion spring closest in rate among those that fit (module docstring for the rules)."""
    pool = load.torsion_springs() if candidates is None else candidates
    return _choose(pool, rate_nmm_per_rad, lambda s: s.rate_nmm_per_rad,
                   lambda s: torsion_rule_failures(s, max_deflection_needed_rad, envelope),
                   "torsion spring",
                   {"deflection_rad": max_deflection_needed_rad, "max_od_mm": envelope.max_od_mm,
                    "min_id_mm": envelope.min_id_mm, "max_body_length_mm": envelope.max_body_length_mm})


# --------------------------------------------------------------------------------------------
# Extension spring


def extension_rule_failures(e: ExtensionSpring, pretension_mm: float, travel_mm: float,
                            max_od_mm: float, max_length_mm: float) -> list[str]:
    """Rules for the extensor spring of the model force k (pretension + stretch).

    A real spring pulls F_i + k x; it reproduces the model when installed at
    x_open = pretension - F_i / k, which must be >= 0; it then stretches to x_open + travel, which
    must be within its maximum extension, and its length there within the room.
    """
    out = []
    if e.od_mm > max_od_mm:
        out.append(f"od: {e.od_mm:g} mm > room {max_od_mm:g} mm")
    x_open = pretension_mm - e.initial_tension_n / e.rate_n_per_mm
    if x_open < 0:
        out.append(f"initial tension: {e.initial_tension_n:.3g} N > force at the open pose"
                   f" {e.rate_n_per_mm * pretension_mm:.3g} N")
    x_max = max(x_open, 0.0) + travel_mm
    if x_max > e.max_extension_mm:
        out.append(f"extension: needs {x_max:.3g} mm > max {e.max_extension_mm:.3g} mm")
    if e.free_length_mm + x_max > max_length_mm:
        out.append(f"length: {e.free_length_mm + x_max:.3g} mm stretched > room {max_length_mm:g} mm")
    return out


def select_extension_spring(rate_n_per_mm: float, pretension_mm: float, travel_mm: float,
                            max_od_mm: float, max_length_mm: float,
                            candidates: Sequence[ExtensionSpring] | None = None) -> Selection:
    """The extension spring closest in rate among those that fit (see extension_rule_failures).

    Stock and made-to-order rows compete; a stock part is preferred when it is as close in rate,
    meaning its nominal rate is within its vendor tolerance of the target (:func:`stock_rate_error`
    counts that as exact). Ties then go to stock, to the smaller plain rate error, the smaller OD,
    the id.
    """
    pool = load.extension_springs() if candidates is None else candidates
    return _choose(pool, rate_n_per_mm, lambda e: e.rate_n_per_mm,
                   lambda e: extension_rule_failures(e, pretension_mm, travel_mm, max_od_mm, max_length_mm),
                   "extension spring",
                   {"pretension_mm": pretension_mm, "travel_mm": travel_mm, "max_od_mm": max_od_mm,
                    "max_length_mm": max_length_mm}, prefer_stock=True)


# --------------------------------------------------------------------------------------------
# Tendon line and pin


def select_tendon_line(max_diameter_mm: float, max_force_n: float,
                       candidates: Sequence[TendonLine] | None = None) -> TendonLine:
    """The thinnest line no thicker than the channels allow and rated >= 4 x the largest force."""
    pool = load.tendon_lines() if candidates is None else candidates
    need = TENDON_SAFETY_FACTOR * max_force_n
    fits = [t for t in pool if t.diameter_mm <= max_diameter_mm and t.rated_load_n >= need]
    if not fits:
        raise CadgenError(f"tendon line: none has diameter <= {max_diameter_mm:g} mm"
                          f" (fabrication.tendon_diameter_mm) and rated load >= {need:.4g} N"
                          f" ({TENDON_SAFETY_FACTOR:g} x {max_force_n:g} N)")
    return min(fits, key=lambda t: (t.diameter_mm, t.part_id))


def select_shortest_pin(*, diameter_mm: float, min_length_mm: float) -> load.Pin | None:
    """The shortest catalog pin of ``diameter_mm`` at least ``min_length_mm`` long (ties to the
    smaller id), or None when none is that long."""
    fits = [p for p in load.pins() if p.diameter_mm == diameter_mm and p.length_mm >= min_length_mm - 1e-9]
    return min(fits, key=lambda p: (p.length_mm, p.part_id)) if fits else None


def select_pin(*, diameter_mm: float, min_length_mm: float, max_length_mm: float) -> load.Pin | None:
    """The longest catalog pin of ``diameter_mm`` with min_length_mm <= length <= max_length_mm
    (ties to the larger id), or None when no pin fits that room."""
    fits = [p for p in load.pins() if p.diameter_mm == diameter_mm
            and min_length_mm - 1e-9 <= p.length_mm <= max_length_mm + 1e-9]
    return max(fits, key=lambda p: (p.length_mm, p.part_id)) if fits else None
