"""What the actuator catalog can drive: per template and grip force, the spool force, the choice
(or the one-line refusal), and the largest grip each row holds at 1.5x its rated torque.

Usage: python bench/actuator.py [--template templates/default.toml] [--grips 2,3,5,10]
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from cadgen.kinetics.actuator import actuator_requirements, holdable_grip_n
from cadgen.catalog.actuator_select import ROTATION_MARGIN
from cadgen.catalog.actuators import actuators
from cadgen.design import load_design
from cadgen.errors import CadgenError
from cadgen.geometry.actuator_parts import actuator_parts
from cadgen.geometry.validate import check_solid

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default=str(ROOT / "templates" / "default.toml"))
    ap.add_argument("--grips", default="2,3,5,10", help="grip forces per finger, N, comma separated")
    args = ap.parse_args()
    design = load_design(args.template)
    a = design.actuator
    out = {"template": Path(args.template).name, "safety_factor": a.safety_factor,
           "spool_radius_min_mm": a.spool_radius_min_mm, "grips": []}
    base = actuator_requirements(design, 1.0)
    travel = base["travel_max_mm"]
    envelop = base["spool_force_enveloping_n"]  # at the drums: the run-out idlers' factor in
    out["spool_force_enveloping_n"] = round(envelop, 3)
    out["runout_factor"] = round(base["runout_factor"], 6)
    out["max_grip_n_at_rated"] = {}
    for row in actuators():
        # the radius selection would use on torque and rotation alone (spool room and missing
        # geometry ignored here, so the figure shows what the motor itself could hold)
        r = a.spool_radius_min_mm
        if not row.multi_turn:
            r = max(r, travel * (1 + ROTATION_MARGIN) / math.radians(row.rotation_range_deg))
        force = row.rated_torque_used_nmm / (a.safety_factor * r)
        # below the enveloping requirement the motor cannot close round an object at all
        out["max_grip_n_at_rated"][row.part_id] = round(holdable_grip_n(design, force), 2) if force >= envelop else 0.0
    for grip in (float(g) for g in args.grips.split(",")):
        req = actuator_requirements(design, grip)
        entry = {"grip_n": grip, "travel_mm": round(req["travel_max_mm"], 3),
                 "spool_force_n": round(req["spool_force_n"], 2)}
        t0 = time.perf_counter()
        try:
            parts = actuator_parts(design, spool_force_n=req["spool_force_n"], travel_mm=req["travel_max_mm"])
        except CadgenError as exc:
            entry["refused"] = str(exc)
            print(f"grip {grip:g} N: spool {req['spool_force_n']:.1f} N: {exc}")
        else:
            check_solid("spool", parts.spool)
            check_solid("motor mount", parts.mount)
            choice = parts.choice
            entry.update(part_id=choice.actuator.part_id, spool_radius_mm=choice.spool_radius_mm,
                         torque_needed_nmm=round(choice.torque_needed_nmm, 1), rated_nmm=choice.rated_torque_nmm,
                         close_time_s=round(choice.close_time_s, 3), bom=parts.bom_lines(),
                         geometry_s=round(time.perf_counter() - t0, 3))
            print(f"grip {grip:g} N: spool {req['spool_force_n']:.1f} N: {choice.actuator.part_id} at r ="
                  f" {choice.spool_radius_mm:g} mm, needs {choice.torque_needed_nmm:.0f} of {choice.rated_torque_nmm:.0f}"
                  f" N·mm, closes in {choice.close_time_s:.2f} s; chosen, built and gated in"
                  f" {entry['geometry_s']:.2f} s")
        out["grips"].append(entry)
    print("largest grip per finger at 1.5x rated torque (torque and rotation only):",
          ", ".join(f"{k} {v:g} N" if v > 0 else f"{k} none (below the enveloping force or the springs' pull)"
                    for k, v in out["max_grip_n_at_rated"].items()))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
