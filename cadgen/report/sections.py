"""The report's sections, each a function ``(ctx) -> list[Block]`` reading the stage records.

Reading order (see :data:`cadgen.report.write.SECTIONS`): whether the design works, the 3D
view, the files, the evidence (S, simulation, coverage), the design itself, then how to build
it. Every figure comes from a stage record (so design.json shows it too) or from the final
design; nothing is computed here that a test could not check against those.
"""

from __future__ import annotations

import math

from ..bom.write import cost_sentence
from ..catalog.load import extension_spring
from ..design import KINETIC_PARAMS, KINETIC_UNITS
from ..results import final_coverage_summary
from .blocks import Block, Link, Status, fmt
from .verdicts import headline, object_jumps, verdicts
from .viewer import POSES, SCRIPTS, glb_files

PRINT_SETTINGS = (
    ("Material", "PLA or PETG (density as in the BOM)"),
    ("Nozzle / layer height", "0.4 mm / 0.2 mm (0.12 mm for the distal links if the channels clog)"),
    ("Walls", "3 perimeters (1.2 mm, the minimum wall the parts are checked for)"),
    ("Infill", "40 % gyroid; 100 % around the joints is automatic through the perimeters"),
    ("Orientation", "as exported: every STL lies on a flat face chosen for contact and overhangs"
                    " (print orientation table)"),
    ("Supports", "only for the parts the print orientation table marks; otherwise off"),
    ("Fits", "pins and bearings press fits, spring legs and nuts slip fits, turning faces and coils running"
             " fits: fabrication.press/slip/running_clearance_mm, calibrate on a test joint"),
)

#: What each output file is, for the file list (a build or bom file not named here is listed
#: with its name only).
FILE_NOTES = {
    "design.toml": "the final design; loadable as a template",
    "design.json": "every figure measured, with provenance",
    "report.md": "this report as Markdown",
    "bom.csv": "bill of materials, one row per line (spreadsheet)",
    "bom.md": "bill of materials, readable",
    "bom.json": "bill of materials with totals, warnings and actuator requirements",
    "plate.3mf": "every printed part on one 200 × 200 mm bed, ready for a slicer",
    "assembly.stl": "the assembled gripper at the open pose (one mesh)",
    "assembly_open.glb": "the assembly at the open pose, glTF (the 3D view above; opens in any glTF viewer)",
    "assembly_closed.glb": "the assembly at the closed pose, glTF",
    "build.json": "build checks: walls, overlaps, the bought parts placed",
}


def _object_name(spec: str | None) -> str:
    if not spec:
        return "no object"
    shape, _, size = spec.partition(":")
    return f"{size} mm {shape}" if shape == "circle" else spec


# ---- verdicts ----------------------------------------------------------------------------------


def summary_blocks(ctx) -> list[Block]:
    design = ctx.designs["snap"]
    snap = ctx.results["snap"]
    cov = final_coverage_summary(ctx.results)
    ok, text = headline(verdicts(design, ctx.results))
    return [
        Block("h1", f"cadgen report: {design.name}"),
        Block("headline", (ok, text)),
        Block("p", (f"A single-motor, tendon-driven two-finger gripper designed from template "
                    f"{ctx.template_path.name} (seed {ctx.seed}). It envelops {cov['paper']['enveloped']}/"
                    f"{cov['paper']['total']} objects of the paper's object space and "
                    f"{cov['household']['enveloped']}/{cov['household']['total']} household objects; the paper's "
                    f"metric S = {snap.cost_after['S']:.4g} with catalog springs (see below for what S does and "
                    "does not say).")),
    ]


def verdict_blocks(ctx) -> list[Block]:
    rows = verdicts(ctx.designs["snap"], ctx.results)
    return [
        Block("h2", "Does it work?"),
        Block("table", (["check", "verdict", "kinetic model (worst margin; > 0 passes)", "closing simulation"],
                        [[r.check, Status(r.status), r.model, r.simulation] for r in rows])),
        Block("p", ("Each check is judged twice: by the kinetic model's behaviour condition along the whole "
                    "stroke (its margin is dimensionless, torques divided by their size: how far the condition is "
                    "from failing) and by the quasi-static closing simulation, which traces the equilibrium pose as "
                    "the motor force rises to f_envel and falls back. A check passes when both agree.")),
    ]


# ---- 3D view and files -------------------------------------------------------------------------


def _closed_pose_note(ctx) -> str:
    """Where the simulated free closing stops, if before the model's closed pose."""
    hi = ctx.designs["snap"].model.fingertip_theta1_deg[1]
    free = ctx.results["simulate"].runs.get("free")
    if not free or free["stroke"]["fingers_meet_n"] is None or free["theta_final_deg"][0] >= hi:
        return ""
    return (f"the simulated fingertips already meet at θ1 = {free['theta_final_deg'][0]:.1f}°, so the two "
            "fingers overlap in this pose")


def pose_labels(ctx) -> dict[str, str]:
    """The 3D view's line for each pose."""
    lo, hi = ctx.designs["snap"].model.fingertip_theta1_deg
    note = _closed_pose_note(ctx)
    return {"open": f"Open pose (θ1 = {lo:g}°, θ2 = {90 - lo:g}°)",
            "closed": f"Closed pose: the model's last fingertip pose (θ1 = {hi:g}°, θ2 = {90 - hi:g}°)"
                      + (f"; {note}" if note else "")}


def viewer_blocks(ctx) -> list[Block]:
    build = ctx.results["build"]
    renders = build.renders
    pictures = [(renders[f"assembly_{name}"], f"{label}: static render")
                for name, label in POSES if f"assembly_{name}" in renders]
    blocks = [Block("h2", "The gripper in 3D")]
    if glb_files(build.files):
        blocks.append(Block("viewer", {"label": "3D view of the assembled gripper", "poses": list(POSES),
                                       "scripts": list(SCRIPTS), "pictures": pictures}))
        note = _closed_pose_note(ctx)
        blocks.append(Block("p", ("The assembly at the open and the closed pose (report.html shows it in a 3D "
                                  "view: drag to turn it, wheel to zoom, buttons to switch poses)"
                                  + (f"; the closed pose is the model's last fingertip pose: {note}" if note else "")
                                  + ". The same models for any glTF viewer: ",
                                  Link("assembly_open.glb", "assembly_open.glb"), ", ",
                                  Link("assembly_closed.glb", "assembly_closed.glb"), ".")))
    elif pictures:
        blocks.append(Block("gallery", pictures))
    return blocks


def _file_list(ctx) -> list[str]:
    build = ctx.results["build"].files
    listed = ["design.toml", "design.json", "report.md", "bom.csv", "bom.md", "bom.json"]
    listed += [f for f in build if not f.startswith("render/") and f not in listed]
    return listed


def file_blocks(ctx) -> list[Block]:
    items = []
    for f in _file_list(ctx):
        note = FILE_NOTES.get(f) or ("printed part, laid flat for printing" if f.startswith("stl/") else "")
        items.append((Link(f, f), f": {note}" if note else ""))
    return [Block("h2", "Output files"),
            Block("p", "Everything this run wrote, beside this report (pictures are in img/ and render/):"),
            Block("ul", items)]


# ---- the paper's metric ------------------------------------------------------------------------


def cost_blocks(ctx) -> list[Block]:
    design = ctx.designs["snap"]
    kin, snap = ctx.results["kinetics"], ctx.results["snap"]
    after = snap.cost_after
    failing = after["failing"]
    lo, hi = design.model.close_window
    f = design.model.f_close_n
    blocks = [Block("h2", "The paper's metric: S of Alg. 1"),
              Block("p", (f"S = {after['S']:.4g} with catalog springs (template {kin.S_start:.4g}; "
                          f"{kin.cost['S']:.4g} after the kinetic search, {kin.evaluations} evaluations, {kin.method}). "
                          f"S is the paper's cost: it scores the direction of the two joint torques at "
                          f"{len({(t['pose_set'], t['theta1_deg']) for t in after['terms']})} poses in each regime "
                          f"(closing, enveloping, holding, opening); each of its {after['n_terms']} terms is below 1 when "
                          "the torques point inside the cone Alg. 1 accepts there, and S = √Σ term².")),
              ]
    if failing:
        regimes = sorted({f"{t['pose_set']} {t['regime']}" for t in failing})
        window = snap.closing_window_n
        if (lo, hi) != (1.0, 1.0):
            why = (f"{len(failing)} of {after['n_terms']} terms are ≥ 1 ({', '.join(regimes)}) because this template "
                   f"scores each closing term at the worst force of a closing-force window, {lo:g}–{hi:g} × f_close "
                   f"= {lo * f:.2f}–{hi * f:.2f} N (model.close_window: a motor does not hold one exact force); "
                   + (f"with catalog springs every closing term is below 1 only from {window[0]:.2f} to "
                      f"{window[1]:.2f} N." if window else "no single closing force keeps every closing term below 1."))
        else:
            why = f"{len(failing)} of {after['n_terms']} terms are ≥ 1 ({', '.join(regimes)})."
        blocks.append(Block("p", why))
        blocks.append(Block("p", (
            "Physically, a term ≥ 1 means that at that pose and force the two joint torques are not in the ratio "
            "Alg. 1 prefers (at the fingertip poses τ1 ≥ 0 and τ2 ≤ −τ1/2: the flexor turns the proximal joint and "
            "presses the distal link against the passive tendon at least half as hard). It does not by itself mean "
            "the finger misbehaves: the checks above test the mechanism directly (the four-bar closes, "
            "Q = τ1 − τ2 > 0, and the passive tendon stays taut, τ2 ≤ 0) over the same window.")))
        blocks.append(Block("table", (["pose set", "θ1 (°)", "θ2 (°)", "regime", "term"],
                                      [[t["pose_set"], round(t["theta1_deg"], 1), round(t["theta2_deg"], 1),
                                        t["regime"], t["value"]] for t in failing])))
    else:
        blocks.append(Block("p", "Every term is below 1."))
    blocks.append(Block("img", ("img/torque-fingertip.png", "Torque directions at the fingertip poses "
                                "(shaded: the cones of Alg. 1; arrows: this design)")))
    blocks.append(Block("img", ("img/torque-enveloping.png", "Torque directions at the enveloping poses")))
    return blocks


# ---- simulation --------------------------------------------------------------------------------


def _runs(sim) -> list[tuple[str, dict]]:
    """The simulation runs, free closing first."""
    return sorted(sim.runs.items(), key=lambda kv: (kv[1]["object"] is not None, kv[0]))


def simulation_blocks(ctx) -> list[Block]:
    sim = ctx.results["simulate"]
    jumps = {j["run"]: j for j in object_jumps(sim)}
    rows = []
    for label, run in _runs(sim):
        st = run["stroke"]
        stroke = "—" if st["parallel_n"] is None else f"{st['parallel_n'][0]:.2f}–{st['parallel_n'][1]:.2f}"
        j = jumps.get(label)
        jump = (f"θ2 {j['theta2_from_deg']:.0f}° → {j['theta2_to_deg']:.0f}° at {j['force_n']:.2f} N "
                f"({j['margin_pct']:.1f} % below f_envel)" if j else "none")
        rows.append([label, _object_name(run["object"]), f"{run['outcome']} ({run['outcome_note']})",
                     round(run["parallel_error_deg"], 2), stroke, jump, run["returns_open"]])
    top = next(iter(sim.runs.values()))["f_max_n"] if sim.runs else 0.0
    blocks = [Block("h2", "Closing simulation (quasi-static)"),
              Block("p", (f"The motor force ramps from 0 to f_envel = {top:g} N and back; at every step the finger "
                          "settles in equilibrium under its springs, tendon friction, joint stops, the passive tendon "
                          "and the object's contacts. The parallel error is measured over the free stretch of the "
                          "stroke (off the open stop, before the distal joint reaches its straight stop or an object).")),
              Block("table", (["run", "object", "outcome at f_envel", "parallel error (°)", "parallel stretch (N)",
                               "jump onto the object", "returns open"], rows))]
    for label, run in _runs(sim):
        blocks.append(Block("h3", f"Run {label}: {_object_name(run['object'])}"))
        blocks.append(Block("img", (f"img/closing-{label}-frames.png",
                                    f"Closing sequence, {_object_name(run['object'])}: both fingers, the flexor (red) "
                                    "and the object at steps of the loading ramp")))
        blocks.append(Block("img", (f"img/closing-{label}-angles.png",
                                    f"Joint angles against the motor force, {_object_name(run['object'])} "
                                    "(solid: loading, dashed: release, dotted: jumps)")))
    return blocks


# ---- objects, design ---------------------------------------------------------------------------


def coverage_blocks(ctx) -> list[Block]:
    dim = ctx.results["dimensions"]
    rows = []
    final = final_coverage_summary(ctx.results)
    columns = [("start (template)", dim.coverage_start), ("optimized", dim.coverage)]
    if final is not dim.coverage:
        columns.append(("final design (its own torques)", final))
    for label, c in columns:
        p, h = c["paper"], c["household"]
        rows.append([label, f"{p['circles_1mm'][0]}/{p['circles_1mm'][1]}",
                     f"{p['circle_sizes_10mm'][0]}/{p['circle_sizes_10mm'][1]}",
                     f"{p['rectangles'][0]}/{p['rectangles'][1]}", p["weighted_failures"],
                     f"{h['enveloped']}/{h['total']}"])
    r = dim.result
    return [
        Block("h3", "The paper's object space and household objects"),
        Block("p", "Counted as in the paper: enveloped at any single approach depth (no depth band required)."),
        Block("p", (f"Dimensional optimization ({dim.evaluations} evaluations, {dim.method}) chose "
                    f"palm {r['L0']:.1f} × {r['w0']:.1f} mm, proximal {r['L1']:.1f} × {r['w1']:.1f} mm, "
                    f"distal {r['L2']:.1f} × {r['w2']:.1f} mm (length × thickness).")),
        Block("table", (["design", "circles (1 mm steps)", "circle sizes 40–90", "rectangles",
                         "weighted failures", "household objects"], rows)),
        Block("gallery", [("img/coverage.png", "Optimized: the object space (shaded: enveloped), household "
                           "objects as points"),
                          ("img/coverage-start.png", "The same map for the template's starting dimensions")]),
    ]


def design_blocks(ctx) -> list[Block]:
    d = ctx.designs["snap"]
    dims, rt, snap = d.dimensions, d.routing, ctx.results["snap"]
    values = dict(zip(KINETIC_PARAMS, d.kinetic_vector()))
    blocks = [Block("h2", "The design"),
              Block("img", ("img/finger-sketch.png", "One finger: frames, routing points, mandrels and tendons")),
              Block("table", (["link", "length (mm)", "thickness (mm)"], [
                  ["palm (joint to joint)", dims.palm_length_mm, dims.palm_thickness_mm],
                  ["proximal", dims.proximal_length_mm, dims.proximal_thickness_mm],
                  ["distal", dims.distal_length_mm, dims.distal_thickness_mm]])),
              Block("table", (["routing point", "frame", "x (mm)", "y (mm)"], [
                  ["t0", "palm, at the proximal joint", *rt.t0_mm], ["t1", "proximal, at the distal joint", *rt.t1_mm],
                  ["t2", "proximal, at the distal joint", *rt.t2_mm],
                  ["t3 (anchor)", "distal, at the fingertip", *rt.t3_mm]])),
              Block("table", (["parameter", "value", "unit"],
                              [[n, round(values[n], 4), KINETIC_UNITS[n]] for n in KINETIC_PARAMS[8:]]))]
    p = snap.parts
    blocks.append(Block("p", f"Springs: proximal joint {p['proximal_spring']}, distal joint {p['distal_spring']}, "
                             f"extensor {p['extensor_spring']}; tendon line {p['tendon_line']}. Leg angles at "
                             "assembly are in the BOM."))
    springs = snap.springs()
    if springs:
        blocks.append(Block("table", (["spring", "catalog part", "rate: optimized → catalog",
                                       "pretension: before → after snapping", "pretension torque kept"],
                                      [[sp.role.replace("_", " "), sp.part_id,
                                        f"{fmt(sp.rate_target)} → {fmt(sp.rate_chosen)} {sp.rate_unit}",
                                        f"{fmt(sp.pretension_before)} → {fmt(sp.pretension_after)} {sp.pretension_unit}",
                                        "—" if sp.torque_kept_pct is None else
                                        f"{sp.torque_kept_pct:.0f} % (the part admits {sp.torque_admitted_pct:.0f} %)"]
                                       for sp in springs])))
    return blocks


# ---- building it -------------------------------------------------------------------------------


def parts_blocks(ctx) -> list[Block]:
    build = ctx.results["build"]
    parts = [(src, f"{name.replace('_', ' ')}, as printed") for name, src in sorted(build.renders.items())
             if not name.startswith(("assembly_", "exploded_", "joint_"))]  # those are in the assembly section
    stl = [f for f in build.files if f.startswith("stl/")]
    blocks = [Block("h2", "Printed parts")]
    if parts:
        blocks.append(Block("gallery", parts))
    if stl:
        text: list = ["Print files: "]
        for i, f in enumerate(stl):
            text += [", " if i else "", Link(f, f)]
        text += ["; all parts on one 200 × 200 mm bed: ", Link("plate.3mf", "plate.3mf"), "."]
        blocks.append(Block("p", tuple(text)))
    blocks.append(Block("h3", "Print settings"))
    blocks.append(Block("table", (["setting", "value"], [list(r) for r in PRINT_SETTINGS])))
    return blocks


def bom_blocks(ctx) -> list[Block]:
    doc = ctx.results["bom"].document
    rows = []
    for line in doc["lines"]:
        detail = line.get("setting") or line.get("note", "")
        size = (f"{line['length_mm']:g} mm" if line.get("length_mm") else
                f"{line['mass_g']:g} g" if line.get("mass_g") else "")
        price = ("printed" if line["category"] == "printed" else
                 fmt(line.get("unit_cost_usd")) if line.get("unit_cost_usd") is not None else "no price known")
        rows.append([line.get("item"), line["kind"], line["part_id"], line["quantity"], line["description"],
                     size, detail, price])
    totals = doc.get("totals", {})
    blocks = [Block("h2", "Bill of materials"),
              Block("p", ("Also as ", Link("bom.csv", "bom.csv"), ", ", Link("bom.md", "bom.md"), " and ",
                          Link("bom.json", "bom.json"), ".")),
              Block("table", (["#", "kind", "part", "qty", "description", "cut length / mass", "setting / note",
                               "unit cost (USD)"], rows)),
              Block("p", f"Printed mass {totals.get('printed_mass_g', 0):g} g. "
                         + cost_sentence(totals)[0].upper() + cost_sentence(totals)[1:]
                         + ". (The paper's prototype cost about $70 without the motor.)")]
    for w in doc.get("warnings", []):
        blocks.append(Block("p", "Warning: " + str(w)))
    return blocks


def assembly_blocks(ctx) -> list[Block]:
    d = ctx.designs["snap"]
    doc = ctx.results["bom"].document
    tendons = [line for line in doc["lines"] if line.get("kind") == "tendon"]
    cut = "; ".join(f"{t['note'].split(':')[0]}: {fmt(t.get('length_mm'))} mm" for t in tendons) or "see the BOM"
    pre = d.springs
    ext = extension_spring(d.parts.extensor_spring)
    # The model's pretension counts the initial tension as stretch (F_i / k); the spring is
    # stretched beyond its free length only by the rest.
    installed_mm = pre.extensor_pretension_mm - ext.initial_tension_n / ext.rate_n_per_mm
    return [
        Block("h2", "Assembly"),
        Block("ol", [
            "Clean every printed channel with a 1 mm drill or a needle.",
            ("Put the joints, nuts, screws and pads together as in 'How the joints go together' above (springs"
             f" pre-wound by {math.degrees(pre.pretension1_rad):.0f}° proximal and "
             f"{math.degrees(pre.pretension2_rad):.0f}° distal at the open pose)."),
            f"Cut the tendons ({cut}; the lengths include the tie-off allowance).",
            ("Flexor (one per finger): tie it at the distal anchor t3, lead it through the distal channel over the "
             "inner side of the distal mandrel, along the proximal link's channel (t2 to t1), over the inner side "
             "of the proximal mandrel, through t0 and down the palm's flexor exit to the motor spool."),
            ("Extensor: tie it at the distal tie-off, lay it over the outer side of both mandrels and into the palm; "
             f"hook the extension spring ({ext.part_id}, free length {ext.free_length_mm:g} mm) and turn the M3 "
             f"tensioning screw until it is stretched {installed_mm:.1f} mm beyond its free length "
             f"({ext.free_length_mm + installed_mm:.1f} mm long) with the finger open."),
            ("Passive constraint tendon (its own plane, below the links' -z faces): tie a stopper knot in one end, "
             "thread the other end out through the cam plate's tie bore from its flange edge so the knot bears there, "
             "lay it clockwise round the plate's cam (inner side of J2), along under the proximal link, round the "
             "inner side of the J1 mandrel's bottom groove and down the palm's channel past the anchor screw; "
             "wind it on the screw and, holding the distal link parallel (θ1 + θ2 = 90°), turn the screw until the "
             "line is just taut in that pose."),
            ("Check: with no tendon force both fingers rest open; pulling the flexors closes them with parallel "
             "distal links; holding an object against the proximal links and pulling harder flexes the distal links."),
        ]),
    ]


def provenance_blocks(ctx) -> list[Block]:
    d = ctx.designs["snap"]
    return [Block("h2", "Provenance"),
            Block("p", (f"Template sha256 {ctx.template_sha256[:16]}…, design sha256 {d.content_hash()[:16]}…, "
                        f"seed {ctx.seed}, evaluation budgets "
                        + ", ".join(f"{k} {v}" for k, v in ctx.evals.items())
                        + ". Full figures and package versions: ", Link("design.json", "design.json"), "."))]
