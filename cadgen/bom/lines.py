"""The bill of materials, collected from the parts the build places (NopSCADlib style).

Every line comes from one :class:`PrintedPart` or one :class:`Vitamin` of
``cadgen.parts.assemble(design)`` (its ``chosen`` parts are the BOM's bought parts); identical vitamins (same kind, id, length
and note) are merged by adding quantities. Printed parts carry their volume (from the solid) and
mass at ``fabrication.density_g_per_cm3``; bought parts carry their catalog row (file and id),
their unit cost where the catalog has a price (blank where not) and, for springs, how they are
set at assembly. Numbers are rounded for a stable, reviewable file.
"""

from __future__ import annotations

import math

from ..catalog import load
from ..catalog.actuators import actuator, as_dict
from ..kinetics.actuator import holdable_grip_n
from ..catalog.prices import PriceList
from ..design import Design
from ..errors import CadgenError
from ..geometry.assembly import Assembly
from ..kinetics.travel import joint_travel_rad
from ..parts.buildable import spring_reasons, tendon_warnings

# Vitamin kind -> (catalog lookup, catalog file shown as the line's source)
_CATALOG = {
    "bearing": (load.bearing, "bearings.csv"),
    "pin": (load.pin, "pins.csv"),
    "torsion_spring": (load.torsion_spring, None),
    "extension_spring": (load.extension_spring, None),
    "screw": (load.screw, "screws.csv"),
    "nut": (load.nut, "nuts.csv"),
    "tendon": (load.tendon_line, "tendon_lines.csv"),
    "pad": (load.pad, "pads.csv"),
    "actuator": (actuator, "actuators.csv"),
}
KIND_ORDER = tuple(_CATALOG)


def _r(value: float | None, digits: int) -> float | None:
    return None if value is None else round(float(value), digits)


def _describe(kind: str, row) -> str:
    if kind == "bearing":
        flange = f" flange {row.flange_od_mm:g}x{row.flange_width_mm:g}" if row.flange_od_mm else ""
        return f"ball bearing {row.bore_mm:g}x{row.od_mm:g}x{row.width_mm:g} mm{flange}"
    if kind == "pin":
        return f"dowel pin {row.diameter_mm:g} x {row.length_mm:g} mm"
    if kind == "torsion_spring":
        kind_text = "made-to-order" if row.custom else "stock"
        return (f"{kind_text} torsion spring wire {row.wire_mm:g} OD {row.od_mm:g} {row.body_coils:g} coils,"
                f" {row.rate_nmm_per_rad:.4g} N·mm/rad, max {math.degrees(row.max_deflection_rad):.4g} deg")
    if kind == "extension_spring":
        kind_text = "made-to-order" if row.custom else "stock"
        return (f"{kind_text} extension spring wire {row.wire_mm:g} OD {row.od_mm:g} free {row.free_length_mm:.4g} mm,"
                f" {row.rate_n_per_mm:.4g} N/mm, initial {row.initial_tension_n:.3g} N")
    if kind == "screw":
        return f"cap screw {row.thread} x {row.length_mm:g} mm"
    if kind == "nut":
        return f"hex nut {row.thread}"
    if kind == "tendon":
        return f"braided line {row.diameter_mm:g} mm, rated {row.rated_load_n:.4g} N"
    if kind == "actuator":
        turns = ", multi-turn mode" if row.multi_turn else ""
        return (f"{row.kind.replace('_', ' ')} {row.part_id}: stall {row.stall_torque_nmm:g} N·mm, rated"
                f" {row.rated_torque_used_nmm:g} N·mm{'' if row.rated_is_published else ' (0.2 x stall)'} at"
                f" {row.voltage_v:g} V, {row.no_load_speed_rpm:g} rev/min, {row.rotation_range_deg:g} deg{turns}")
    return f"pad {row.thickness_mm:g} x {row.width_mm:g} x {row.length_mm:g} mm"


def _spring_setting(design: Design, kind: str, row, note: str, roles: dict[str, str]) -> str:
    """How a spring is set at assembly, from the design's pretensions at the open pose."""
    s = design.springs
    if kind == "extension_spring":
        stretch = s.extensor_pretension_mm - row.initial_tension_n / row.rate_n_per_mm
        return (f"installed stretched {stretch:.3g} mm beyond free length at the open pose"
                f" (model pretension {s.extensor_pretension_mm:.4g} mm includes F_i/k)")
    role = "proximal" if "proximal" in note else "distal" if "distal" in note else roles.get(row.part_id, "")
    if not role:
        return ""
    pre = s.pretension1_rad if role == "proximal" else s.pretension2_rad
    wound = math.degrees(pre)
    # Wound right-handed up the joint axis: the second leg turns further in the winding direction.
    text = (f"{role} joint: legs wound {wound:.1f} deg from free at the open pose (free leg angle"
            f" {row.free_leg_angle_deg:g} deg; at assembly the second leg lies"
            f" {(row.free_leg_angle_deg + wound) % 360:.1f} deg past the first in the winding direction)")
    travel = joint_travel_rad(design)[0 if role == "proximal" else 1]
    if pre + travel > row.max_deflection_rad:
        # Say so on the line itself: winding past the rated deflection overstresses the spring.
        text += (f"; NOT BUILDABLE: pretension + joint travel {math.degrees(pre + travel):.1f} deg exceeds"
                 f" the rated {math.degrees(row.max_deflection_rad):.1f} deg (see warnings)")
    return text


def _unit_price(vitamin, row, filename: str, prices: PriceList | None) -> tuple[float | None, str]:
    """(unit cost in USD, where it comes from): the user's price file first, then the catalog; a
    tendon costs its length at the per-metre price; (None, "") where no price is known."""
    user = prices.get(vitamin.part_id) if prices is not None else None
    if user is not None:
        if (user.per == "m") != (vitamin.kind == "tendon"):
            need = "per = m (a tendon line is priced per metre)" if vitamin.kind == "tendon" else "per = each"
            raise CadgenError(f"{prices.name}: part_id = {vitamin.part_id!r} has per = {user.per!r}: "
                              f"a {vitamin.kind.replace('_', ' ')} needs {need}")
        source = f"{prices.name}" + (f": {user.source}" if user.source else "")
        if vitamin.kind != "tendon":
            return user.price_usd, source
        return (None, "") if vitamin.length_mm is None else (user.price_usd * vitamin.length_mm / 1000.0, source)
    if vitamin.kind != "tendon":
        return row.price_usd, (f"catalog {filename}" if row.price_usd is not None else "")
    if row.price_usd_per_m is None or vitamin.length_mm is None:
        return None, ""
    return row.price_usd_per_m * vitamin.length_mm / 1000.0, f"catalog {filename}"


def bom_lines(design: Design, assembly: Assembly, prices: PriceList | None = None) -> list[dict]:
    """One dict per BOM line, printed parts first (build order), then bought parts by kind and id;
    ``prices`` (a user's price file) overrides the catalogs' prices."""
    chosen = assembly.chosen
    roles = {chosen.proximal_spring.part_id: "proximal", chosen.distal_spring.part_id: "distal"}
    if chosen.proximal_spring.part_id == chosen.distal_spring.part_id:
        roles = {}
    density = design.fabrication.density_g_per_cm3
    lines = []
    for part in assembly.printed:
        volume_cm3 = part.solid.volume() / 1000.0
        lines.append({
            "category": "printed", "kind": "printed", "part_id": part.name,
            "description": f"printed part, {design.fabrication.material}", "quantity": int(part.quantity),
            "length_mm": None, "volume_cm3": _r(volume_cm3, 3),
            "mass_g": _r(volume_cm3 * density * part.quantity, 2),
            "unit_cost_usd": None, "total_cost_usd": None, "price_source": "", "setting": "",
            "source": f"computed: volume of the built solid, {density:g} g/cm3",
            "note": part.note,
        })
    merged: dict[tuple, dict] = {}
    for v in assembly.vitamins:
        if v.kind not in _CATALOG:
            raise ValueError(f"unknown vitamin kind {v.kind!r}; known: {', '.join(KIND_ORDER)}")
        length = _r(v.length_mm, 1)
        key = (KIND_ORDER.index(v.kind), v.part_id, length if length is not None else -1.0, v.note)
        if key in merged:
            merged[key]["quantity"] += int(v.quantity)
            continue
        lookup, filename = _CATALOG[v.kind]
        row = lookup(v.part_id)
        if v.kind == "torsion_spring":
            filename = "torsion_springs_custom.csv" if row.custom else "torsion_springs_stock.csv"
        if v.kind == "extension_spring":
            filename = "extension_springs.csv" if row.custom else "extension_springs_stock.csv"
        merged[key] = {
            "category": "bought", "kind": v.kind, "part_id": v.part_id,
            "description": _describe(v.kind, row), "quantity": int(v.quantity), "length_mm": length,
            "volume_cm3": None, "mass_g": None, "unit_cost_usd": None, "total_cost_usd": None,
            "price_source": "",
            "setting": (_spring_setting(design, v.kind, row, v.note, roles)
                        if v.kind in ("torsion_spring", "extension_spring") else ""),
            "source": f"catalog {filename} row {v.part_id}: {row.source}",
            "note": v.note,
            **({"catalog_row": as_dict(row)} if v.kind == "actuator" else {}),
            "_price": _unit_price(v, row, filename, prices),
        }
    for key in sorted(merged):
        line = merged[key]
        price, line["price_source"] = line.pop("_price")
        if price is not None:
            line["unit_cost_usd"] = _r(price, 2)
            line["total_cost_usd"] = _r(price * line["quantity"], 2)
        lines.append(line)
    for i, line in enumerate(lines, start=1):
        line["item"] = i
    return lines


def bom_document(design: Design, assembly: Assembly, *, prices: PriceList | None = None) -> dict:
    """The whole BOM: lines, totals, chosen-part warnings and the actuator requirements.

    ``totals.known_cost_usd`` sums the lines with a price and is None when no line has one (an
    unknown cost is not $0); ``priced_lines`` and ``lines_without_price`` count the bought lines."""
    lines = bom_lines(design, assembly, prices)
    known = [ln["total_cost_usd"] for ln in lines if ln["total_cost_usd"] is not None]
    chosen = assembly.chosen
    # The one requirement, computed when the parts were chosen (cadgen.parts.chosen_parts).
    act = {k: v for k, v in chosen.actuator_requirement.items() if k != "fingertip_poses"}
    return {
        "design": design.name,
        "material": design.fabrication.material,
        "density_g_per_cm3": design.fabrication.density_g_per_cm3,
        "lines": lines,
        "totals": {
            "printed_mass_g": _r(sum(ln["mass_g"] for ln in lines if ln["mass_g"] is not None), 2),
            "known_cost_usd": _r(sum(known), 2) if known else None,
            "priced_lines": len(known),
            "lines_without_price": sum(1 for ln in lines if ln["category"] == "bought"
                                       and ln["total_cost_usd"] is None),
            "prices_file": None if prices is None else {"name": prices.name, "sha256": prices.sha256},
        },
        "warnings": [f"{field}: {sel.warning}" for field, sel in chosen.selections.items()
                     if sel is not None and sel.warning] + tendon_warnings(chosen.tendon, act)
                    + [f"{part}: {why}" for part, why in spring_reasons(design, chosen)]
                    + _stall_warning(chosen),
        "tendon_check": {
            "line": chosen.tendon.part_id, "rated_load_n": chosen.tendon.rated_load_n,
            "squeezing_tendon_force_n": _r(act["tendon_force_squeezing_n"], 2),
        },
        "actuator": {k: (_r(v, 2) if isinstance(v, float) and k != "runout_factor" else
                         [_r(x, 2) for x in v] if isinstance(v, list) else
                         _json_floats(v) if isinstance(v, (dict, float)) else v) for k, v in act.items()},
        "actuator_choice": _json_floats(chosen.actuator.to_dict()) if chosen.actuator is not None else None,
        "actuator_operating_point": _operating_point(design, chosen, assembly),
    }


def _stall_warning(chosen) -> list[str]:
    """A warning when the chosen motor at stall pulls each flexor harder than the line's rating:
    the line is sized for the working forces, a stalled motor can break it."""
    c = chosen.actuator
    if c is None:
        return []
    per_line = c.stall_torque_nmm / c.spool_radius_mm / 2
    if per_line <= chosen.tendon.rated_load_n:
        return []
    return [f"actuator: {c.actuator.part_id} at stall pulls {per_line:.4g} N on each flexor (stall"
            f" {c.stall_torque_nmm:g} N·mm on a {c.spool_radius_mm:g} mm spool), above the {chosen.tendon.part_id}"
            f" line's {chosen.tendon.rated_load_n:.4g} N rating: limit the motor's torque (e.g. its PWM or"
            f" current limit) to the working point or choose a stronger parts.tendon_line"]


def _runout(design: Design, chosen, assembly) -> dict:
    """The run-out as built and as the one requirement took it: the largest wrap of a flexor on
    its idler (deg), the capstan factor of a fixed bend left in the run-out (none: 1.0; the idler
    replaces the printed bend) and the requirement's run-out factor (drum / palm tension)."""
    req = chosen.actuator_requirement
    drive = getattr(assembly, "drive", None)
    wrap = max((run.bend_angle_deg for run in drive.layout.runouts), default=0.0) if drive is not None else 0.0
    return {"wrap_deg": wrap, "fixed_bend_capstan_factor": 1.0, "factor": req["runout_factor"],
            "loss": req["runout"]}


def _operating_point(design: Design, chosen, assembly=None) -> dict | None:
    """The chosen motor against the one requirement over the stroke: per fingertip pose the
    spool travel and the torque the grip needs at the drum (the run-out's factor in, with and
    without the safety factor), the
    enveloping torque, the grip per finger the motor holds at rated torque / safety factor and at
    stall, and the least time to close at the no-load speed."""
    c = chosen.actuator
    if c is None:
        return None
    req = chosen.actuator_requirement
    r, sf = c.spool_radius_mm, c.safety_factor
    run = _runout(design, chosen, assembly)
    k = req["runout_factor"]
    stroke = [{"travel_mm": _r(p["travel_mm"], 3), "theta1_deg": _r(p["theta1_deg"], 3),
               "load_torque_nmm": None if p["squeezing_tendon_n"] is None else _r(2 * p["squeezing_tendon_n"] * k * r, 2)}
              for p in req["fingertip_poses"]]
    return {
        "part_id": c.actuator.part_id, "spool_radius_mm": r, "safety_factor": sf,
        "rated_torque_nmm": c.rated_torque_nmm, "stall_torque_nmm": c.stall_torque_nmm,
        "torque_needed_nmm": _r(c.torque_needed_nmm, 2), "load_torque_max_nmm": _r(c.load_torque_max_nmm, 2),
        "enveloping_load_torque_nmm": _r(req["spool_force_enveloping_n"] * r, 2),
        "governs": req["governs"],
        "rotation_needed_deg": _r(c.rotation_needed_deg, 2),
        "rotation_with_margin_deg": _r(c.rotation_with_margin_deg, 2),
        "rotation_range_deg": c.actuator.rotation_range_deg, "multi_turn": c.actuator.multi_turn,
        "close_time_s": _r(c.close_time_s, 3), "no_load_speed_rpm": c.actuator.no_load_speed_rpm,
        "runout_bend_deg": _r(run["wrap_deg"], 3),
        "runout_capstan_factor": _r(run["fixed_bend_capstan_factor"], 4),
        "torque_needed_with_runout_nmm": _r(c.torque_needed_nmm * run["fixed_bend_capstan_factor"], 2),
        "runout_factor": _r(run["factor"], 6),
        "runout_idler": _json_floats({k: v for k, v in run["loss"].items() if k != "factor"}),
        "spool_force_at_palm_n": _r(req["spool_force_at_palm_n"], 3),
        "grip_at_rated_n": _r(holdable_grip_n(design, c.rated_torque_nmm / (sf * r)), 2),
        "grip_at_stall_n": _r(holdable_grip_n(design, c.stall_torque_nmm / r), 2),
        "stroke": stroke,
    }


def _json_floats(value, digits: int = 4):
    """Floats rounded for the BOM document (nested dicts and lists)."""
    if isinstance(value, float):
        return _r(value, digits)
    if isinstance(value, dict):
        return {k: _json_floats(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_floats(v, digits) for v in value]
    return value
