"""The report's actuator section: the one requirement, the motor chosen for it and its operating
point over the stroke (a plot of torque against spool travel), the time to close and the grip
the motor can hold. Everything is read from the BOM stage's document (``actuator``,
``actuator_choice``, ``actuator_operating_point``), which carries the requirement computed once
when the parts were chosen.
"""

from __future__ import annotations

from pathlib import Path

from .. import figures
from .blocks import Block, fmt

PLOT = "img/actuator-operating-point.png"


def plot_operating_point(op: dict, path: Path) -> None:
    """Torque at the spool over the stroke: the grip's load at each fingertip pose (and times the
    safety factor), the enveloping load, and the motor's rated and stall torque."""
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    pts = [(p["travel_mm"], p["load_torque_nmm"]) for p in op["stroke"] if p["load_torque_nmm"] is not None]
    travel_max = max([p["travel_mm"] for p in op["stroke"]] + [1.0])
    sf = op["safety_factor"]
    if pts:
        x, y = zip(*sorted(pts))
        ax.plot(x, y, "o-", color="#2e6fba", label="grip: load torque at the fingertip poses")
        ax.plot(x, [v * sf for v in y], "o--", color="#2e6fba", alpha=0.6, label=f"grip x safety factor {sf:g}")
    env = op["enveloping_load_torque_nmm"]
    ax.hlines([env, env * sf], 0.0, travel_max, colors="#8e44ad", linestyles=["-", "--"],
              label=None)
    ax.plot([], [], color="#8e44ad", label=f"enveloping (2 x f_envel), and x {sf:g}")
    ax.axhline(op["rated_torque_nmm"], color="#27ae60", lw=1.8, label=f"{op['part_id']} rated (continuous)")
    ax.axhline(op["stall_torque_nmm"], color="#c0392b", lw=1.8, label=f"{op['part_id']} stall")
    ax.set_xlabel("spool travel from the open pose (mm of flexor)")
    ax.set_ylabel("torque at the spool (N·mm)")
    ax.set_xlim(0.0, travel_max * 1.05)
    ax.set_ylim(0.0, op["stall_torque_nmm"] * 1.1)
    ax.set_title(f"{op['part_id']} on a {op['spool_radius_mm']:g} mm spool", y=figures.TITLE_Y)
    ax.legend(fontsize=7, loc="center left")
    fig.tight_layout()
    figures.save_png(fig, path)


def rotation_sentence(op: dict) -> str:
    """The spool's rotation against the motor's range (bom.json ``actuator_operating_point``), and,
    when one position-mode range does not hold the stroke with its margin but the motor has a
    multi-turn mode, the instruction to use that mode: a maker who keeps the servo's default mode
    would run into the range's end before the finger is shut."""
    rot = (f"{fmt(op['rotation_needed_deg'])}° of spool rotation ({fmt(op['rotation_with_margin_deg'])}° with the"
           f" margin) of its {fmt(op['rotation_range_deg'])}° range"
           + (", which a multi-turn mode extends" if op["multi_turn"] else ""))
    if op["multi_turn"] and op["rotation_with_margin_deg"] > op["rotation_range_deg"]:
        rot += (": **set the servo to its multi-turn (extended position) mode before fitting the spool**, since"
                " the stroke with its margin is more than one position-mode range")
    return rot


def actuator_section(ctx) -> list[Block]:
    """The section's blocks (and its plot, written into the output folder)."""
    doc = ctx.results["bom"].document
    act, choice, op = doc.get("actuator"), doc.get("actuator_choice"), doc.get("actuator_operating_point")
    if not act:
        return []
    blocks = [Block("h2", "Actuator"),
              Block("p", (f"The flexor travels {fmt(act.get('travel_max_mm'))} mm from open to closed; squeezing "
                          f"{fmt(act.get('grip_force_n'))} N per finger (fabrication.grip_force_n) needs "
                          f"{fmt(act.get('tendon_force_squeezing_n'))} N per tendon while pulling in "
                          f"({fmt(act.get('tendon_force_holding_n'))} N to hold); enveloping needs "
                          f"{fmt(act.get('enveloping_tendon_force_n'))} N per tendon (model.f_envel_n). One spool "
                          f"drives both flexors, so it must pull {fmt(act.get('spool_force_n'))} N at its drums "
                          f"({fmt(act.get('spool_force_at_palm_n'))} N at the palm, times the run-out idlers' "
                          f"factor {fmt(act.get('runout_factor'))}): the {act.get('governs')} requirement governs."))]
    if not (choice and op):
        return blocks
    (ctx.out / "img").mkdir(exist_ok=True)
    plot_operating_point(op, ctx.out / PLOT)
    rot = rotation_sentence(op)
    blocks += [
        Block("p", (f"Chosen: **{op['part_id']}** ({choice['criterion']}: the "
                    f"{'cheapest' if choice['criterion'] == 'price' else 'lightest'} row that passes) on a "
                    f"{fmt(op['spool_radius_mm'])} mm spool: it needs {fmt(op['torque_needed_nmm'])} N·mm "
                    f"({fmt(op['safety_factor'])} x {fmt(op['load_torque_max_nmm'])} N·mm) of its "
                    f"{fmt(op['rated_torque_nmm'])} N·mm rated torque (stall {fmt(op['stall_torque_nmm'])} N·mm), "
                    f"and {rot}.")),
        Block("table", (["figure", "value"], [
            ["time to close at the no-load speed", f"{fmt(op['close_time_s'])} s at {fmt(op['no_load_speed_rpm'])} rev/min (a lower bound)"],
            ["grip per finger held at rated torque / safety factor", f"{fmt(op['grip_at_rated_n'])} N"],
            ["grip per finger held at stall torque", f"{fmt(op['grip_at_stall_n'])} N"],
            ["grip per finger asked for", f"{fmt(act.get('grip_force_n'))} N"],
            ["run-out to the spool: tension factor drum / palm (in the requirement)",
             f"x {op['runout_factor']:.4f}: each line wraps {fmt(op['runout_bend_deg'])}° on an idler of"
             f" {op['runout_idler']['bearings_per_idler']} x {op['runout_idler']['bearing']} (line radius"
             f" {fmt(op['runout_idler']['line_radius_mm'])} mm, rolling friction"
             f" {op['runout_idler']['rolling_friction_mu']:g} at the bore); no fixed bend left"
             f" (capstan x {fmt(op['runout_capstan_factor'])})"],
        ])),
        Block("img", (PLOT, "Torque at the spool over the stroke against the chosen motor's rated and stall torque")),
    ]
    rejected = choice.get("rejected") or []
    if rejected:
        blocks.append(Block("p", "The other catalog rows and why they were not chosen:"))
        blocks.append(Block("ul", [f"{r['part_id']}: {r['reason']}" for r in rejected]))
    blocks.append(Block("h3", "Fitting the motor"))
    build = ctx.results.get("build")
    renders = getattr(build, "renders", None) or {}
    if "exploded_drive" in renders:
        blocks.append(Block("img", (renders["exploded_drive"], "The drive: each flexor idler drawn out along its pin,"
                                                               " the motor below its seat")))
    blocks.append(Block("ol", _steps(doc, op["part_id"])))
    return blocks


def _screw(doc: dict, note: str) -> str:
    for ln in doc["lines"]:
        if ln["kind"] == "screw" and ln["note"].startswith(note):
            return f"{ln['quantity']} x {ln['part_id']}"
    return "—"


def _part(doc: dict, kind: str, note: str) -> str:
    for ln in doc["lines"]:
        if ln["kind"] == kind and note in ln["note"]:
            return ln["part_id"]
    return "—"


def _steps(doc: dict, part_id: str) -> list[str]:
    """The order the drive goes together in, naming the BOM's screw lines."""
    palm = sum(ln["quantity"] for ln in doc["lines"] if ln["kind"] == "screw" and ln["note"].startswith("bracket to palm"))
    pid = next((ln["part_id"] for ln in doc["lines"] if ln["kind"] == "screw" and ln["note"].startswith("bracket to palm")), "—")
    return [
        "Tension both extensors first: the bracket's top plate covers their tensioning screws.",
        f"Slide the {part_id} into the motor_bracket from below, horn up, and screw it through the motor plate"
        f" ({_screw(doc, 'motor to bracket')}).",
        f"Screw the spool onto the horn from above ({_screw(doc, 'spool to horn')}).",
        f"Screw the bracket to the palm: up through both pillars into the palm's tapped holes ({palm} x {pid}).",
        f"Fit each idler: two {_part(doc, 'bearing', 'right flexor idler')} back to back (flanges outwards) into"
        f" its clevis between the spacer bosses, and press the {_part(doc, 'pin', 'right flexor idler')} through"
        " cheeks and bearings until flush on both sides; check that the bearings spin.",
        "Thread each flexor from the palm's bottom face down through the top plate's bore, under its idler between"
        " the flanges, and on to its drum (the BOM's flexor lines name it), into the drum's radial bore and up"
        " the central bore; with the fingers open pull both lines taut, take turns round the post and tie off.",
        f"Mount the bracket's robot face on the robot flange ({_screw(doc, 'bracket to robot')}).",
    ]
