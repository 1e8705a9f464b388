"""Report blocks of the built parts against the model: as-built flexor arms, S and behaviour margins
with the built arms, print orientation per part and the slicer's estimates (from build.json)."""

from __future__ import annotations

from .blocks import Block


def asbuilt_section(ctx) -> list[Block]:
    """The report section of the as-built flexor arms (and S, behaviour margins) against the model."""
    return tendon_blocks(ctx.results["build"], Block)


def printing_section(ctx) -> list[Block]:
    """The report section of each part's print orientation and the slicer's estimates."""
    return printing_blocks(ctx.results["build"], Block)


def tendon_blocks(build, block) -> list:
    """Blocks (made with ``block(kind, content)``) of the as-built flexor for the build stage's
    record ``build`` (:class:`cadgen.results.BuildResult`)."""
    out = []
    t = build.tendon
    if t:
        out.append(block("h2", "The flexor as built"))
        out.append(block("p", "The taut line through the built parts' channels (cut at the flexor plane, grown by half"
                              " the line's diameter) at every pose of both pose sets, against the model's string:"
                              f" worst arm error {t['max_error_mm']['J1']:.3f} mm at J1 and"
                              f" {t['max_error_mm']['J2']:.3f} mm at J2 (the gate allows"
                              f" {t['limit_mm']:g} mm, fabrication.max_arm_error_mm)."))
        rows = [[p["pose_set"], round(p["theta1_deg"], 1), round(p["theta2_deg"], 1),
                 round(p["model_arm1_mm"], 3), round(p["arm1_mm"], 3), round(p["error1_mm"], 3),
                 round(p["model_arm2_mm"], 3), round(p["arm2_mm"], 3), round(p["error2_mm"], 3),
                 round(max(p["passes_point_mm"].values()), 2)]
                for p in t["poses"]]
        out.append(block("table", (["pose set", "θ1 (deg)", "θ2 (deg)", "J1 model (mm)", "J1 built (mm)",
                                    "J1 error (mm)", "J2 model (mm)", "J2 built (mm)", "J2 error (mm)",
                                    "line's largest miss of t0–t3 (mm)"], rows)))
        rows = [["S (Alg. 1)", t["S"]["model"], t["S"]["as_built"]]]
        rows += [[f"behaviour margin: {k}", v["model"], v["as_built"]] for k, v in t["behaviour_margins"].items()]
        out.append(block("table", (["", "model arms", "as-built arms"], rows)))
    out += constraint_blocks(getattr(build, "constraint", None), block)
    return out


#: Poses of the constraint's taut set shown in the report (every n-th sample).
CONSTRAINT_ROW_STEP = 3


def constraint_blocks(c: dict | None, block) -> list:
    """Blocks of the constraint tendon as routed (:mod:`cadgen.geometry.constraint_path`)."""
    if not c:
        return []
    out = [block("h2", "The constraint tendon as built")]
    if c["max_parallel_error_deg"] is None:
        out.append(block("p", "The routed constraint line is never taut again after the open pose."))
        return out
    lo, hi = c["held_sum_deg"]
    a1, a2 = c["arm_range_mm"]["J1"], c["arm_range_mm"]["J2"]
    cams = c.get("cams", {})
    where = (f" The parts carry the cams on the {cams['J1']['body']} at J1 and on the {cams['J2']['body']} at J2."
             if {"J1", "J2"} <= set(cams) else "")
    out.append(block("p", f"The model's passive tendon is the limit θ1 + θ2 ≥ 90°, which a line holds only if it"
                          f" wraps cams of equal radius (rc = {c['rc_mm']:g} mm) at both joints at every pose.{where}"
                          f" As routed, the line's arm is {a1[0]:.2f}–{a1[1]:.2f} mm at J1 and {a2[0]:.2f}–"
                          f"{a2[1]:.2f} mm at J2 and it "
                          f"{'wraps both cams on their grooves' if c['wraps_everywhere'] else 'leaves its cams'}"
                          f" over the fingertip range, so, cut taut at the open pose, it holds θ1 + θ2 between"
                          f" {lo:.1f}° and {hi:.1f}° (worst {c['max_parallel_error_deg']:.2f}° from parallel; the"
                          f" gate's limit, fabrication.max_constraint_error_deg, is {c.get('limit_deg', 2.0):g}°)."
                          " Where the sum is below 90° the distal links may hyperextend; where above, they are"
                          " pulled in."))
    rows = [[round(p["theta1_deg"], 1), None if p["taut_theta2_deg"] is None else round(p["taut_theta2_deg"], 2),
             None if p["sum_deg"] is None else round(p["sum_deg"], 2), round(p["arm1_mm"], 3),
             round(p["arm2_mm"], 3), "yes" if p["wraps_j1"] and p["wraps_j2"] else "no"]
            for p in c["poses"][::CONSTRAINT_ROW_STEP]]
    out.append(block("table", (["θ1 (deg)", "θ2 where taut (deg)", "θ1 + θ2 (deg)", "arm at J1 (mm)",
                                "arm at J2 at θ2 = 90° − θ1 (mm)", "wraps both cams"], rows)))
    return out


def printing_blocks(build, block) -> list:
    """Blocks of the print orientation per part and the slicer's estimates for ``build``."""
    out = []
    pr = build.orientation
    if pr:
        out.append(block("h3", "Print orientation"))
        rows = [[n, round(i["bed_contact_mm2"], 1), round(i["overhang_mm2"], 1), bool(i["supports_needed"])]
                for n, i in sorted(pr.items())]
        out.append(block("table", (["part", "on the bed (mm²)", "overhang steeper than 45° (mm²)",
                                    "supports needed"], rows)))
    sl = build.slicing
    if sl is None:
        out.append(block("p", "Not sliced here; `cadgen build TEMPLATE --out DIR --slice` (or `make slice`) slices"
                              " every part with PrusaSlicer and reports print time and filament."))
    elif not sl.get("available"):
        out.append(block("p", f"Slicer: {sl['reason']}."))
    else:
        rows = [[n, e.get("print_time", "?"), e.get("filament_mm"), bool(e["supports"])]
                for n, e in [*sorted(sl["parts"].items()), ("plate (all parts)", sl["plate"])]]
        out.append(block("h3", "Slicer estimates (PrusaSlicer, default profile)"))
        out.append(block("table", (["part", "print time", "filament (mm)", "with supports"], rows)))
    return out
