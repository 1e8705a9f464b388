"""Independent check of the as-built flexor arms on the *written* STLs of a build folder.

Usage: python bench/asbuilt_check.py BUILD_DIR TEMPLATE
Reads stl/<part>.stl with trimesh (not the in-memory solids), and the fitted mandrels'
stl/mandrel_j1.stl, stl/mandrel_j2.stl placed at their joints, undoes each part's print
orientation from build.json (rotation, translation), cuts the meshes at the flexor plane with
trimesh's own plane section, grows the loops by half the line's diameter and runs the taut-line
search at every pose of both pose sets; compares the arms with build.json's and the model's, and
each arm (the crossing segment's distance from the joint) with -dL/dtheta of the line's length.
The search itself is cadgen's (tendon_path.solve); what is independent is the data: the files a
user gets, read back and cut by trimesh.
The last line printed is one JSON object.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import trimesh
from manifold3d import CrossSection, FillRule

from cadgen.design import load_design
from cadgen.geometry.tendon_path import PARTS, Sections, grow, solve
from cadgen.kinetics.cost import design_lengths
from cadgen.kinetics.finger import pose_set
from cadgen.kinetics.torques import joint_torques


def part_section(stl: Path, rotation, translation, z: float) -> CrossSection:
    mesh = trimesh.load_mesh(stl, process=True)
    v = (np.asarray(mesh.vertices) - np.asarray(translation)) @ np.asarray(rotation)  # R^T (p - t)
    part = trimesh.Trimesh(vertices=v, faces=mesh.faces, process=False)
    lines = trimesh.intersections.mesh_plane(part, [0.0, 0.0, 1.0], [0.0, 0.0, z])
    # Chain the section's segments into closed loops.
    segs = np.round(lines[:, :, :2], 7)
    key = lambda p: (float(p[0]), float(p[1]))  # noqa: E731
    nxt = {}
    for a, b in segs:
        nxt.setdefault(key(a), []).append(key(b))
        nxt.setdefault(key(b), []).append(key(a))
    loops, seen = [], set()
    for start in list(nxt):
        if start in seen:
            continue
        loop, prev, cur = [start], None, start
        seen.add(start)
        while True:
            cand = [p for p in nxt[cur] if p != prev and (p not in seen or p == start)]
            if not cand:
                break
            prev, cur = cur, cand[0]
            if cur == start:
                break
            loop.append(cur)
            seen.add(cur)
        if len(loop) >= 3:
            loops.append(loop)
    return CrossSection(loops, FillRule.EvenOdd)


def main() -> None:
    out, template = Path(sys.argv[1]), sys.argv[2]
    build = json.loads((out / "build.json").read_text())
    design = load_design(template)
    t = build["tendon"]
    z = t["flexor_plane_z_mm"]
    r = design.fabrication.tendon_diameter_mm / 2
    # The fitted mandrels (their own STLs) sit in their bodies' pockets at the joints: at J1 in the
    # palm, at J2 in the proximal link; the line wraps them, so they join those bodies' sections.
    d = design.dimensions
    mandrels = {"palm": ("mandrel_j1", d.palm_length_mm / 2), "proximal_link": ("mandrel_j2", d.proximal_length_mm)}
    polys = {}
    for name in PARTS:
        info = build["orientation"][name]
        section = part_section(out / info["stl"], info["rotation"], info["translation_mm"], z)
        if name in mandrels and mandrels[name][0] in build["orientation"]:
            m_name, jx = mandrels[name]
            m = build["orientation"][m_name]
            section = section + part_section(out / m["stl"], m["rotation"], m["translation_mm"], z).translate((jx, 0.0))
        polys[name] = grow(section, r)
    start, end, v0, v1 = (np.array(p) for p in t["line_ends"])
    sections = Sections(polygons=polys, start=start, end=end, via_palm=v0, via_proximal=v1)
    ps = pose_set(design.model)
    model = joint_torques(np.array(design.kinetic_vector()), design_lengths(design), ps.theta1, ps.theta2,
                          mu=0.0, entry=design.model.flexor_entry)
    worst_model, worst_build, worst_work = 0.0, 0.0, 0.0
    h = 1e-3  # rad
    for i, (t1, t2) in enumerate(zip(ps.theta1, ps.theta2)):
        t1, t2 = float(t1), float(t2)
        line = solve(design, sections, t1, t2)
        row = t["poses"][i]
        dm = max(abs(line.arm1_mm - model.free1[0, i]), abs(line.arm2_mm - model.free2[0, i]))
        db = max(abs(line.arm1_mm - row["arm1_mm"]), abs(line.arm2_mm - row["arm2_mm"]))
        # Virtual work: the arm is -dL/dtheta of the taut line's length (central differences),
        # a second reading of the arm that does not pick a crossing segment.
        w1 = -(solve(design, sections, t1 + h, t2).length_mm - solve(design, sections, t1 - h, t2).length_mm) / (2 * h)
        w2 = -(solve(design, sections, t1, t2 + h).length_mm - solve(design, sections, t1, t2 - h).length_mm) / (2 * h)
        dw = max(abs(w1 - line.arm1_mm), abs(w2 - line.arm2_mm))
        worst_model, worst_build, worst_work = max(worst_model, dm), max(worst_build, db), max(worst_work, dw)
        print(f"theta1 {math.degrees(t1):6.1f} theta2 {math.degrees(t2):6.1f}: arm1 {line.arm1_mm:7.3f}"
              f" (model {model.free1[0, i]:7.3f}, build.json {row['arm1_mm']:7.3f})  arm2 {line.arm2_mm:6.3f}"
              f" (model {model.free2[0, i]:6.3f}, build.json {row['arm2_mm']:6.3f})")
    print(json.dumps({"template": Path(template).name, "poses": len(ps.theta1),
                      "max_error_vs_model_mm": round(worst_model, 4), "max_diff_vs_build_json_mm": round(worst_build, 4),
                      "max_diff_segment_vs_virtual_work_mm": round(worst_work, 4),
                      "within_0_2_mm": bool(worst_model <= 0.2)}))


if __name__ == "__main__":
    main()
