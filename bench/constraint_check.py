"""Independent check of the routed constraint tendon with MuJoCo's own tendon wrapping.

Usage: python bench/constraint_check.py [TEMPLATE ...]   (default: velo-paper and default)

For each template: a planar two-joint MuJoCo model of the routed line
(cadgen.geometry.constraint_cams): a site at the anchor screw's axis (palm), a cylinder of radius
rc at J1 (the palm-fixed cam), a site on the proximal link where the free span runs (y = rc), and
at J2 a cylinder of radius rc on the distal link with a site at the end of the tie bore (distal);
each half a spatial tendon wrapping its cylinder on the line's side (a side site between the
tangent points). Compares MuJoCo's lengths with cadgen.geometry.constraint_path.span (plus the
fixed run and tie bore) over theta1, theta2 in the ranges the cams' grooves cover, then finds the taut set (cut taut at
the open pose) from MuJoCo's lengths alone and prints the theta1 + theta2 it holds against
cadgen's build.json figure. Last line: one JSON object.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import mujoco
import numpy as np

from cadgen.design import load_design
from cadgen.geometry.assembly import build_assembly
from cadgen.geometry.constraint_path import constraint_coupling, span
from cadgen.geometry.constraint_cams import constraint_layout
from cadgen.geometry.parts import constraint_channel_ends, constraint_grooves, geometry
from cadgen.kinetics.travel import open_pose
from cadgen.parts.choose import chosen_parts

ROOT = Path(__file__).resolve().parents[1]
M = 1e-3  # mm -> m


def _model(ends: dict, rc: float, L1: float, sides: tuple[float, float]) -> mujoco.MjModel:
    def p(v):
        return f"{v[0] * M} {v[1] * M} 0"

    def side(angle):
        return f"{2 * rc * math.cos(angle) * M} {2 * rc * math.sin(angle) * M} 0"

    c2 = (ends["proximal_j2"][0] + L1, ends["proximal_j2"][1])
    xml = f"""<mujoco><worldbody>
 <site name="a" pos="{p(ends['palm'])}"/>
 <geom name="c1" type="cylinder" size="{rc * M} 0.001" contype="0" conaffinity="0"/>
 <site name="s1" pos="{side(sides[0])}"/>
 <body name="prox"><joint name="j1" type="hinge" axis="0 0 1"/>
  <geom type="sphere" size="0.001" pos="{L1 / 2 * M} 0 0" mass="0.01" contype="0" conaffinity="0"/>
  <site name="b" pos="{p(ends['proximal_j1'])}"/>
  <site name="c" pos="{p(c2)}"/>
  <body name="dist" pos="{L1 * M} 0 0"><joint name="j2" type="hinge" axis="0 0 1"/>
   <geom type="sphere" size="0.001" mass="0.01" pos="0.01 0 0" contype="0" conaffinity="0"/>
   <geom name="c2" type="cylinder" size="{rc * M} 0.001" contype="0" conaffinity="0"/>
   <site name="s2" pos="{side(sides[1])}"/>
   <site name="t" pos="{p(ends['distal'])}"/>
  </body></body></worldbody>
 <tendon><spatial><site site="a"/><geom geom="c1" sidesite="s1"/><site site="b"/></spatial>
  <spatial><site site="c"/><geom geom="c2" sidesite="s2"/><site site="t"/></spatial></tendon>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def check(template: Path) -> dict:
    design = load_design(template)
    asm = build_assembly(design, chosen_parts(design))
    geo = geometry(design, asm.hardware)
    ends = constraint_channel_ends(design, geo)
    cl = constraint_layout(design, geo)
    rc, L1 = design.mandrels.constraint_r_mm, design.dimensions.proximal_length_mm
    # The line's real ends: the anchor screw's axis and the tie bore's end at the plate's flange.
    tie = math.sqrt(cl.plate_r_mm ** 2 - rc ** 2)
    outer = dict(ends, palm=tuple(cl.anchor_xy), distal=tuple(np.array(cl.rim(cl.tie_rad)) + cl.tie_dir * tie))
    fixed = cl.anchor_s_mm + tie
    # Side sites between the tangent points (J1 in the palm frame, J2 in the distal frame).
    (a1, b1), (a2, b2) = cl.j1_range, cl.j2_range
    sides = ((cl.depart_rad + math.pi / 2 + (a1 + b1) / 2) / 2, (cl.tie_rad + math.pi / 2 - (a2 + b2) / 2) / 2)
    model = _model(outer, rc, L1, sides)
    data = mujoco.MjData(model)

    def mj_length(t1: float, t2: float) -> float:
        data.qpos[:] = [t1, t2]
        mujoco.mj_forward(model, data)
        return float(data.ten_length.sum()) / M

    worst = 0.0
    # Over the ranges the cams' grooves cover (the joint ranges and their margins).
    for t1 in np.linspace(a1, b1, 23):
        for t2 in np.linspace(a2, b2, 23):
            ours = (span(ends["palm"], ends["proximal_j1"], t1, rc)[0] + span(ends["proximal_j2"], ends["distal"], t2, rc)[0]
                    + fixed)
            worst = max(worst, abs(ours - mj_length(t1, t2)))
    cut = mj_length(*open_pose(design.model))
    sums = []
    a, b = design.model.fingertip_theta1_deg
    for t1 in np.radians(np.linspace(a, b, 21)):
        scan = np.radians(np.arange(-90.0, 135.0 + 1e-9, 0.25))
        f = np.array([mj_length(t1, t2) - cut for t2 in scan])
        k = int(np.argmax((f[:-1] > 0) & (f[1:] <= 0)))
        t2 = scan[k] + (scan[k + 1] - scan[k]) * f[k] / (f[k] - f[k + 1])
        sums.append(math.degrees(t1 + t2))
    ours = constraint_coupling(design, ends, constraint_grooves(design, geo))["held_sum_deg"]
    return {"template": template.name, "max_length_diff_mm": round(worst, 9),
            "held_sum_deg_mujoco": [round(min(sums), 2), round(max(sums), 2)], "held_sum_deg_cadgen": ours}


def main(argv: list[str]) -> None:
    templates = [Path(a) for a in argv] or [ROOT / "templates" / "velo-paper.toml", ROOT / "templates" / "default.toml"]
    results = [check(t) for t in templates]
    for r in results:
        print(f"{r['template']}: span lengths MuJoCo vs cadgen within {r['max_length_diff_mm']:.2g} mm; theta1 + theta2"
              f" held {r['held_sum_deg_mujoco'][0]}..{r['held_sum_deg_mujoco'][1]} deg (MuJoCo), "
              f"{r['held_sum_deg_cadgen'][0]}..{r['held_sum_deg_cadgen'][1]} deg (cadgen)")
    print(json.dumps({"results": results}))


if __name__ == "__main__":
    main(sys.argv[1:])
