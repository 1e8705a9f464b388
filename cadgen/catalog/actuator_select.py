"""Choose the actuator and the spool radius for a required spool force and flexor travel.

The rule (docs/actuator.md): a candidate passes when, at a spool radius r inside the template's
bounds,

* torque   rated torque >= safety_factor x max spool force over the stroke x r;
* rotation the spool turns travel / r (rad) and that, times 1 + :data:`ROTATION_MARGIN`, fits in
           the rotation range (a multi-turn actuator has no limit);
* spool    r leaves room for the horn screws outside the spool's flanges
           (:func:`spool_radius_limit_mm`) and the row has the horn and case hole patterns
           cadgen needs to print the spool and the bracket (``require_geometry``).

Torque needed grows with r and rotation needed shrinks with it, so the radius chosen for a
candidate is the smallest admissible one: max(radius_min, the rotation's minimum radius). The
choice among passing candidates is the cheapest when every one has a price, else the lightest.
Every rejected candidate is listed with its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CadgenError
from .actuators import RATED_FRACTION_OF_STALL, Actuator, actuators, as_dict, unknown_id_message
from .load import screws

#: Spool rotation is sized for the travel plus this fraction: the line's tie-off turn and the
#: spread of the as-built travel around the model's figure.
ROTATION_MARGIN = 0.20
#: How far each spool flange rises above the wound line (mm): one layer cannot jump a 1 mm lip.
FLANGE_LIP_MM = 1.0


@dataclass(frozen=True)
class Rejection:
    """A candidate that did not pass, and why (one line)."""

    part_id: str
    reason: str


@dataclass(frozen=True)
class ActuatorChoice:
    """The chosen actuator, its spool radius and the figures the choice was made on (mm, N, N·mm)."""

    actuator: Actuator
    spool_radius_mm: float
    spool_force_max_n: float
    travel_mm: float
    safety_factor: float
    load_torque_max_nmm: float
    torque_needed_nmm: float
    rated_torque_nmm: float
    stall_torque_nmm: float
    rotation_needed_deg: float
    rotation_with_margin_deg: float
    rotation_available_deg: float | None
    criterion: str
    rejected: tuple[Rejection, ...]

    @property
    def close_time_s(self) -> float:
        """Least time to take up the travel: the spool's rotation at the no-load speed (s)."""
        return math.radians(self.rotation_needed_deg) / (self.actuator.no_load_speed_rpm * 2 * math.pi / 60)

    @property
    def spool_force_at_rated_n(self) -> float:
        """Spool force the rated torque holds at the chosen radius (N, no safety factor)."""
        return self.rated_torque_nmm / self.spool_radius_mm

    @property
    def spool_force_at_stall_n(self) -> float:
        """Spool force the stall torque holds at the chosen radius (N)."""
        return self.stall_torque_nmm / self.spool_radius_mm

    def to_dict(self) -> dict:
        """Plain JSON-able record (catalog row included)."""
        return {
            "part_id": self.actuator.part_id, "actuator": as_dict(self.actuator),
            "spool_radius_mm": self.spool_radius_mm, "spool_force_max_n": self.spool_force_max_n,
            "travel_mm": self.travel_mm, "safety_factor": self.safety_factor,
            "load_torque_max_nmm": self.load_torque_max_nmm, "torque_needed_nmm": self.torque_needed_nmm,
            "rated_torque_nmm": self.rated_torque_nmm, "stall_torque_nmm": self.stall_torque_nmm,
            "rotation_needed_deg": self.rotation_needed_deg,
            "rotation_with_margin_deg": self.rotation_with_margin_deg,
            "rotation_available_deg": self.rotation_available_deg,
            "rotation_margin": ROTATION_MARGIN, "close_time_s": self.close_time_s,
            "spool_force_at_rated_n": self.spool_force_at_rated_n,
            "spool_force_at_stall_n": self.spool_force_at_stall_n, "criterion": self.criterion,
            "rejected": [{"part_id": r.part_id, "reason": r.reason} for r in self.rejected],
        }


def spool_rotation_rad(*, travel_mm: float, spool_radius_mm: float) -> float:
    """Spool rotation that takes up ``travel_mm`` of line at ``spool_radius_mm`` (line centre)."""
    if not spool_radius_mm > 0:
        raise CadgenError(f"spool radius = {spool_radius_mm:g} mm: must be > 0")
    return travel_mm / spool_radius_mm


def spool_radius_limit_mm(act: Actuator, *, line_diameter_mm: float, clearance_mm: float) -> float | None:
    """Largest line radius whose spool flanges stay inside the horn screw heads (None: no horn data).

    The flanges (line radius + half the line + :data:`FLANGE_LIP_MM`) must end ``clearance_mm``
    short of the heads of the ISO 4762 horn screws, which stand on the spool's hub on the horn's
    bolt circle, so the screws can be driven from above with the spool in place.
    """
    if act.horn_pcd_mm is None or not act.horn_thread:
        return None
    head_d = min(s.head_diameter_mm for s in screws() if s.thread == act.horn_thread)
    return act.horn_pcd_mm / 2 - head_d / 2 - clearance_mm - FLANGE_LIP_MM - line_diameter_mm / 2


def select_actuator(*, spool_force_n, travel_mm: float, spool_radius_min_mm: float,
                    spool_radius_max_mm: float, safety_factor: float = 1.5, part: str = "auto",
                    line_diameter_mm: float = 0.5, clearance_mm: float = 0.3,
                    require_geometry: bool = True, catalog: tuple[Actuator, ...] | None = None) -> ActuatorChoice:
    """The actuator and spool radius for the spool force over the stroke (see the module).

    ``spool_force_n`` is one force or an array over the stroke (N, the force on the spool, both
    flexors together); ``travel_mm`` the line each flexor must take up. ``part`` is "auto" or a
    catalog id; a named part that fails raises CadgenError with its reason (for torque: needed
    against available), "auto" with nothing passing raises one naming every candidate's reason.
    """
    forces = np.atleast_1d(np.asarray(spool_force_n, dtype=float))
    if forces.size == 0 or not np.all(np.isfinite(forces)) or np.any(forces < 0):
        raise CadgenError(f"spool force = {forces.tolist()}: must be finite numbers >= 0 N")
    if not (math.isfinite(travel_mm) and travel_mm > 0):
        raise CadgenError(f"travel = {travel_mm:g} mm: must be > 0")
    if not 0 < spool_radius_min_mm <= spool_radius_max_mm:
        raise CadgenError(f"spool radius bounds = [{spool_radius_min_mm:g}, {spool_radius_max_mm:g}] mm:"
                          " must be 0 < min <= max")
    if not safety_factor >= 1.0:
        raise CadgenError(f"safety_factor = {safety_factor:g}: must be >= 1")
    rows = catalog if catalog is not None else actuators()
    if part != "auto":
        matches = [r for r in rows if r.part_id == part]
        if not matches:
            raise CadgenError(unknown_id_message(part, rows))
        rows = tuple(matches)
    f_max = float(forces.max())
    passed: list[dict] = []
    rejected: list[Rejection] = []
    for act in rows:
        result = _evaluate(act, f_max=f_max, travel_mm=travel_mm, r_lo=spool_radius_min_mm,
                           r_hi=spool_radius_max_mm, safety_factor=safety_factor,
                           line_diameter_mm=line_diameter_mm, clearance_mm=clearance_mm,
                           require_geometry=require_geometry)
        if isinstance(result, str):
            rejected.append(Rejection(act.part_id, result))
        else:
            passed.append(result)
    if not passed:
        if part != "auto":
            raise CadgenError(f"actuator {part}: {rejected[0].reason}")
        raise CadgenError("no actuator in the catalog fits: " + _reasons_line(rejected))
    by_price = all(p["actuator"].price_usd is not None for p in passed)
    if by_price:
        passed.sort(key=lambda p: (p["actuator"].price_usd, p["actuator"].mass_g, p["actuator"].part_id))
    else:
        passed.sort(key=lambda p: (p["actuator"].mass_g, p["actuator"].part_id))
    best = passed[0]
    for other in passed[1:]:
        rejected.append(Rejection(other["actuator"].part_id,
                                  f"passes, but {'dearer' if by_price else 'heavier'} than {best['actuator'].part_id}"))
    order = {a.part_id: k for k, a in enumerate(rows)}
    rejected.sort(key=lambda r: order[r.part_id])
    return ActuatorChoice(criterion="price" if by_price else "mass", rejected=tuple(rejected),
                          spool_force_max_n=f_max, travel_mm=travel_mm, safety_factor=safety_factor, **best)


#: The reason a row without the horn/case drawing fails starts with this.
NO_GEOMETRY = "no horn or case hole pattern in the catalog"


def _reasons_line(rejected: list[Rejection]) -> str:
    """Every candidate's reason, the rows without a drawing named together (one short line)."""
    parts = [f"{r.part_id}: {r.reason}" for r in rejected if not r.reason.startswith(NO_GEOMETRY)]
    blank = [r.part_id for r in rejected if r.reason.startswith(NO_GEOMETRY)]
    if blank:
        parts.append(f"{', '.join(blank)}: {NO_GEOMETRY}")
    return "; ".join(parts)


def _evaluate(act: Actuator, *, f_max, travel_mm, r_lo, r_hi, safety_factor, line_diameter_mm,
              clearance_mm, require_geometry) -> dict | str:
    """The passing record of one candidate, or the reason it fails (one line)."""
    if require_geometry and not act.buildable:
        return f"{NO_GEOMETRY} (" + ", ".join(act.missing_geometry()) + " blank)"
    upper = r_hi
    limit = spool_radius_limit_mm(act, line_diameter_mm=line_diameter_mm, clearance_mm=clearance_mm)
    if require_geometry and limit is not None and limit < upper:
        upper = limit
    if act.multi_turn:
        r_rot, available = 0.0, None
    else:
        available = act.rotation_range_deg
        r_rot = travel_mm * (1 + ROTATION_MARGIN) / math.radians(available)
    radius = max(r_lo, r_rot)
    if radius > upper + 1e-12:
        if r_rot > r_hi:
            return (f"rotation range {available:g} deg needs a spool radius >= {r_rot:.2f} mm for"
                    f" {travel_mm:.2f} mm travel (+{ROTATION_MARGIN:.0%}), above spool_radius_max_mm = {r_hi:g}")
        return (f"spool radius {radius:.2f} mm does not fit inside the horn screws"
                f" (at most {upper:.2f} mm for flanges clear of the {act.horn_thread} heads on PCD {act.horn_pcd_mm:g})")
    load = f_max * radius
    needed = safety_factor * load
    rated = act.rated_torque_used_nmm
    if needed > rated:
        basis = "rated" if act.rated_is_published else f"{RATED_FRACTION_OF_STALL:g} x stall {act.stall_torque_nmm:g} N·mm"
        return (f"too weak: needs {needed:.0f} N·mm ({safety_factor:g} x {f_max:.1f} N x {radius:.2f} mm),"
                f" has {rated:.0f} N·mm ({basis}) at {act.voltage_v:g} V")
    rotation = math.degrees(travel_mm / radius)
    return {"actuator": act, "spool_radius_mm": radius, "load_torque_max_nmm": load,
            "torque_needed_nmm": needed, "rated_torque_nmm": rated, "stall_torque_nmm": act.stall_torque_nmm,
            "rotation_needed_deg": rotation, "rotation_with_margin_deg": rotation * (1 + ROTATION_MARGIN),
            "rotation_available_deg": available}

