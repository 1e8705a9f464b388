"""The report's section on the object set the dimensions were chosen for: coverage under the
depth requirement, each object's size, outcome and depth band, the simulation's check of the
enveloping force margin, and the robot's size limits."""

from __future__ import annotations

from ..results import final_set_coverage
from .blocks import Block


def _band(o: dict) -> str:
    b = o["depth_band_mm"]
    return "–" if b is None else f"{b[0]:.1f}–{b[1]:.1f} ({b[1] - b[0]:.1f})"


def object_set_blocks(ctx) -> list[Block]:
    """The set the dimensions were chosen for: coverage under the depth requirement, each
    object's size, outcome and depth band, and the objects that cannot meet the band."""
    objs = ctx.results["dimensions"].objects
    c0, c1 = objs["start"], final_set_coverage(ctx.results)
    claimed = objs["result"]
    depth = objs["depth"]
    where = ("free (any depth from the palm to the fingertips)" if depth == "free" else
             "pressed against the palm" if depth == "palm" else f"{depth:g} mm above the palm")
    blocks = [
        Block("h2", "Which objects it envelops"),
        Block("p", (f"Objects from {objs['from']}. An object counts as enveloped when it envelops "
                    f"(first proximal contact at θ1 ≥ 45°, proximal and distal contacts, θ1 + θ2 ≥ 110°, "
                    f"no fingertip collision, and the grasp holds: the proximal link stays on the object under "
                    f"the distal contact's load at the final design's joint torques) over a band of approach "
                    f"depths at least {objs['min_depth_band_mm']:g} mm wide; approach depth: {where}. Enveloped: "
                    f"{c1['enveloped']}/{c1['total']} (weight {c1['enveloped_weight']:g}/{c1['total_weight']:g}); "
                    f"the dimensions search's result, by the closing geometry alone: "
                    f"{claimed['enveloped']}/{claimed['total']}; the template's dimensions: "
                    f"{c0['enveloped']}/{c0['total']}.")),
    ]
    if c1["band_too_short"]:
        blocks.append(Block("p", ("Envelop at some depth, but over less than the required band: "
                                  + ", ".join(c1["band_too_short"]) + ".")))
    if c1["not_enveloped"]:
        blocks.append(Block("p", "Not enveloped at any depth: " + ", ".join(c1["not_enveloped"]) + "."))
    rows = [[o["name"], o["shape"], f"{o['width_mm']:.1f} × {o['height_mm']:.1f}", o["weight"],
             "yes" if o["enveloped"] else "no", o["outcome"] + (" (turned)" if o["approach"] == "width" else ""),
             _band(o), f"{o['theta1_deg']:.1f}", f"{o['theta2_deg']:.1f}"] for o in c1["objects"]]
    blocks.append(Block("table", (["object", "profile", "width × height (mm)", "weight", "enveloped",
                                   "outcome", "depth band (mm above palm, width)", "θ1 (°)", "θ2 (°)"], rows)))
    sims = ctx.results["simulate"].set_checks
    if sims["runs"]:
        blocks.append(Block("p", (
            f"Checked by the closing simulation at {sims['f_max_n']:g} N, (1 − {sims['envelop_force_margin']:g}) × "
            "the enveloping force, each object at the middle of its depth band: "
            + "; ".join(f"{r['name']} ({r['depth_mm']:.1f} mm): {r['outcome']}" for r in sims["runs"]) + ".")))
    lim = ctx.results["dimensions"].limits
    set_limits = {k: v for k, v in lim["limits"].items() if v > 0}
    if set_limits:
        est = lim["estimated"]
        names = {"max_open_width_mm": ("open width", est["open_width_mm"], "mm"),
                 "max_length_mm": ("length from the mounting face", est["length_mm"], "mm"),
                 "max_mass_g": ("printed mass", est["mass_g"], "g")}
        measured = ctx.results["build"].limits["measured"]
        keys = {"max_open_width_mm": "open_width_mm", "max_length_mm": "length_mm", "max_mass_g": "mass_g"}
        rows = [[names[k][0], f"{v:g} {names[k][2]}", f"{names[k][1]:.1f}", f"{measured[keys[k]]:.1f}"]
                for k, v in set_limits.items()]
        blocks += [Block("h3", "Robot size limits"),
                   Block("table", (["limit", "at most", "bar model (dims search)", "built parts"], rows))]
    return blocks
