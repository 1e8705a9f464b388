"""The report's joint-assembly section: the exploded finger, one picture per joint, the fits and
spring legs as measured by the build gate, and the steps in order, each naming its BOM line.

A separate block list (the report's layout may change around it): ``joint_assembly_blocks(ctx,
Block)`` returns blocks of the report's own Block type.
"""

from __future__ import annotations

import math

JOINT_BODIES = {"proximal": ("palm", "proximal link"), "distal": ("proximal link", "distal link")}


def _line(lines: list[dict], kind: str, joint: str | None = None, note: str | None = None) -> str:
    """'BOM #n part_id' of the first line of ``kind`` whose note starts with ``joint`` (or contains
    ``note``)."""
    for ln in lines:
        if ln["kind"] != kind:
            continue
        if joint is not None and not str(ln["note"]).startswith(joint):
            continue
        if note is not None and note not in str(ln["note"]):
            continue
        return f"BOM #{ln['item']} {ln['part_id']}"
    return f"the {kind}"


def _printed(lines: list[dict], part_id: str) -> str:
    """'BOM #n part_id' of a printed part's line."""
    for ln in lines:
        if ln["kind"] == "printed" and ln["part_id"] == part_id:
            return f"BOM #{ln['item']} {part_id}"
    return part_id


def joint_steps(design, lines: list[dict], legs: list[dict]) -> list[str]:
    """The ordered assembly steps of one finger's joints and the palm's screws (both fingers are
    built the same way; the left finger is the same parts turned over)."""
    pre = {"proximal": design.springs.pretension1_rad, "distal": design.springs.pretension2_rad}
    cut = {(leg["joint"], i % 2): leg for i, leg in enumerate(legs)}
    steps = []
    for joint in ("proximal", "distal"):
        prox, dist = JOINT_BODIES[joint]
        spring, bearing, pin = (_line(lines, "torsion_spring", joint), _line(lines, "bearing", joint),
                                _line(lines, "pin", joint))
        first, second = cut[(joint, 0)], cut[(joint, 1)]
        steps += [
            (f"{joint.capitalize()} joint ({prox} + {dist}): cut the legs of the spring ({spring}) to"
             f" {first['cut_length_mm']:.1f} mm (first) and {second['cut_length_mm']:.1f} mm (second), measured"
             f" from the coil."),
            (f"Drop the spring into the {prox}'s seat around the joint axis (along -z), its first coil on the"
             f" seat's floor and its first leg in the slot pointing back along the {prox}."),
            (f"Hold the {dist} at the open pose and wind the spring's second leg by the pretension"
             f" ({math.degrees(pre[joint]):.0f}° beyond its free angle, in the winding direction); lower the {dist}"
             f" over the spring along -z so the second leg slides into the slot of its knuckle wall"
             f" ({second['angle_deg']:.0f}° in the {dist}'s frame)."),
            (f"Press the bearing ({bearing}) into the {dist}'s outer seat until it stops on the shoulder."),
            (f"Push the pin ({pin}) through the bearing, the plug and the spring into the {prox}'s blind hole and"
             f" press it home (press fit) until its end is flush with the knuckle's face; the joint must turn"
             f" freely and spring back."),
            (f"Slide the mandrel ({_printed(lines, 'mandrel_j1' if joint == 'proximal' else 'mandrel_j2')}) into"
             f" the {prox}'s pocket from its outer face (along +z), its key into the key slot, until it stops"
             f" on the pocket's ceiling; its grooves then lie in the tendon slots."),
        ]
    nut, tension = (_line(lines, "nut"), _line(lines, "screw", note="tensioning"))
    anchor, mount = _line(lines, "screw", note="anchor"), _line(lines, "screw", note="mounting")
    pads = _line(lines, "pad")
    steps += [
        (f"Slide the nut ({nut}) into its trap from the palm's side face until it stops: it is then centred on"
         f" the tensioning screw's axis. Screw the tensioning screw ({tension}) in from below through the nut"
         f" (its head ends flush in the counterbore when fully in)."),
        f"Screw the constraint anchor screw ({anchor}) into its tapped hole from the palm's -z face, a few turns.",
        (f"Once each distal joint is assembled, push the constraint cam plate ({_printed(lines, 'constraint_cam_j2')})"
         f" up along +z under the distal link, its tab under the link's foot and its cam round J2, and screw it"
         f" to the foot with its two screws ({_line(lines, 'screw', note='cam plate')}); the J2 mandrel then comes"
         f" out only with the distal link."),
        f"Trim the pads ({pads}) to their recesses and stick them in.",
        f"Mount the palm with the mounting screws ({mount}) from below the mounting plate.",
    ]
    return steps


def joint_assembly_blocks(ctx, block) -> list:
    """Blocks of the joint-assembly section (module docstring)."""
    design = ctx.designs["snap"]
    build = ctx.results["build"]
    lines = ctx.results["bom"].document["lines"]
    check = build.assembly_check
    renders = build.renders
    out = [block("h2", "How the joints go together")]
    out.append(block("p", (
        "Every bought part goes in along the joint axis or its screw axis, and the build gate sweeps each one from "
        "outside to its seat through the printed parts: nothing blocks it. Both spring legs sit in slots at the "
        "assembled angle, each bearing stops on a shoulder, the nut ends on the screw axis and the tensioning "
        "screw's head is counterbored flush.")))
    for key, alt in (("exploded_finger", "One finger, exploded along the joint axes"),
                     ("joint_proximal", "Proximal joint: where each part goes, in order"),
                     ("joint_distal", "Distal joint: where each part goes, in order")):
        if key in renders:
            out.append(block("img", (renders[key], alt)))
    fits = check.get("fits", [])
    if fits:
        out.append(block("table", (["part", "where", "fit", "part size (mm)", "hole measured (mm)", "clearance (mm)"],
                                   [[x["part"], x["feature"], x["kind"], x["nominal_mm"], x["hole_mm"],
                                     x["clearance_mm"]] for x in fits])))
    legs = check.get("legs", [])
    if legs:
        out.append(block("table", (["joint", "leg held by", "angle in its frame (°)", "height z (mm)", "cut length (mm)"],
                                   [[x["joint"], x["body"], x["angle_deg"], x["z_mm"], x["cut_length_mm"]]
                                    for x in legs])))
    out.append(block("h3", "Steps (each finger)"))
    out.append(block("ol", joint_steps(design, lines, legs)))
    return out
