"""The built finger against the model: as-built flexor moment arms at every pose of both pose sets,
the kinetic cost S and the behaviour margins recomputed with them, and the gate on the arm error.

The as-built arms come from :mod:`cadgen.geometry.tendon_path` (the taut line through the built
solids). S and the behaviour margins use the model's torques with the flexor arms replaced by the
built ones: at the pose-set poses exactly, elsewhere (the behaviour conditions' poses) the model's
arm plus the built-minus-model difference interpolated over the pose sets' joint angles (the arm
at J1 depends on theta1 only, the arm at J2 on theta2 only).
"""

from __future__ import annotations

import math

import numpy as np

from ..design import Design
from ..errors import StageError
from ..kinetics.behaviour import behaviour_margins
from ..kinetics.cost import CostConfig, cost_terms, design_lengths
from ..kinetics.finger import FINGERTIP, pose_set
from ..kinetics.torques import ArmCorrection, joint_torques
from .assembly import Assembly, bodies_with_mandrels
from .parts import geometry
from .tendon_path import line_ends, sections_from_solids, solve

#: Which routing points bound the free span that carries each joint's arm.
SPANS = {"J1": ("t0", "t1"), "J2": ("t2", "t3")}


def _table(theta: np.ndarray, diff: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(theta, diff) sorted by theta, equal angles averaged (np.interp needs ascending x)."""
    keys = np.round(theta, 12)
    uniq = np.unique(keys)
    return tuple(float(u) for u in uniq), tuple(float(np.mean(diff[keys == u])) for u in uniq)


def as_built(design: Design, assembly: Assembly) -> dict:
    """As-built arms at every pose of both pose sets, compared with the model, and S and the
    behaviour margins with the built arms beside the model's (JSON-ready)."""
    geo = geometry(design, assembly.hardware)
    # The line wraps the fitted mandrels: they are part of their bodies' flexor-plane sections.
    solids = bodies_with_mandrels(design, assembly, both_fingers=False)
    sections = sections_from_solids(solids, z_mm=geo.lay.z_flexor,
                                    tendon_d_mm=design.fabrication.tendon_diameter_mm,
                                    ends=line_ends(design, geo))
    ps = pose_set(design.model)
    # The model of the finger the fitted mandrels make (a tuning-kit mandrel changes r1 or r2).
    params = np.array(design.as_fitted().kinetic_vector(), dtype=float)
    lengths = design_lengths(design)
    model = joint_torques(params, lengths, ps.theta1, ps.theta2, mu=0.0, entry=design.model.flexor_entry)
    poses, d1, d2 = [], [], []
    for i, (t1, t2) in enumerate(zip(ps.theta1, ps.theta2)):
        line = solve(design, sections, float(t1), float(t2))
        m1, m2 = float(model.free1[0, i]), float(model.free2[0, i])
        d1.append(line.arm1_mm - m1)
        d2.append(line.arm2_mm - m2)
        poses.append({
            "pose_set": "fingertip" if ps.kind[i] == FINGERTIP else "enveloping",
            "theta1_deg": round(math.degrees(t1), 6), "theta2_deg": round(math.degrees(t2), 6),
            "arm1_mm": round(line.arm1_mm, 6), "model_arm1_mm": round(m1, 6), "error1_mm": round(d1[-1], 6),
            "arm2_mm": round(line.arm2_mm, 6), "model_arm2_mm": round(m2, 6), "error2_mm": round(d2[-1], 6),
            "leaves_part_mm": {k: round(v, 4) for k, v in line.leave_mm.items()},
            "passes_point_mm": {k: round(v, 4) for k, v in line.passes_mm.items()},
            "line_length_mm": round(line.length_mm, 4),
        })
    d1, d2 = np.array(d1), np.array(d2)
    corr = ArmCorrection(*_table(ps.theta1, d1), *_table(ps.theta2, d2))
    cfg = CostConfig.from_model(design.model)
    p2 = params[None, :]
    s_model = float(np.sqrt(np.sum(cost_terms(p2, lengths, cfg) ** 2)))
    s_built = float(np.sqrt(np.sum(cost_terms(p2, lengths, cfg, arm_correction=corr) ** 2)))
    open_n = design.behaviour.open_force_n
    b_model = behaviour_margins(p2, lengths, cfg, open_n).as_dict()
    b_built = behaviour_margins(p2, lengths, cfg, open_n, arm_correction=corr).as_dict()
    return {
        "flexor_plane_z_mm": geo.lay.z_flexor,
        "line_ends": [[round(float(c), 9) for c in p] for p in (sections.start, sections.end, sections.via_palm,
                                                                 sections.via_proximal)],
        "poses": poses,
        "max_error_mm": {"J1": round(float(np.max(np.abs(d1))), 6), "J2": round(float(np.max(np.abs(d2))), 6)},
        "limit_mm": design.fabrication.max_arm_error_mm,
        "S": {"model": round(s_model, 6), "as_built": round(s_built, 6)},
        "behaviour_margins": {k: {"model": round(b_model[k], 6), "as_built": round(b_built[k], 6)} for k in b_model},
    }


def check_arms(design: Design, doc: dict) -> None:
    """The gate: every as-built arm within fabrication.max_arm_error_mm of the model's; otherwise one
    line naming the routing point (the end of the joint's free span where the line leaves its part
    farther from the point) and the error."""
    limit = design.fabrication.max_arm_error_mm
    worst = None
    for pose in doc["poses"]:
        for joint, key in (("J1", "1"), ("J2", "2")):
            err = pose[f"error{key}_mm"]
            if abs(err) > limit and (worst is None or abs(err) > abs(worst[2])):
                worst = (joint, pose, err)
    if worst is None:
        return
    joint, pose, err = worst
    a, b = SPANS[joint]
    leave, miss = pose["leaves_part_mm"], pose["passes_point_mm"]
    point = a if miss[a] >= miss[b] else b
    key = "1" if joint == "J1" else "2"
    raise StageError("build", f"flexor exit at routing point {point}: the as-built moment arm at {joint} is"
                              f" {pose[f'arm{key}_mm']:.3f} mm against the model's {pose[f'model_arm{key}_mm']:.3f}"
                              f" mm (error {err:+.3f} mm > fabrication.max_arm_error_mm = {limit:g}) at theta1 ="
                              f" {pose['theta1_deg']:.1f} deg, theta2 = {pose['theta2_deg']:.1f} deg; the line"
                              f" passes {miss[point]:.2f} mm from {point} and leaves its part"
                              f" {leave[point]:.2f} mm from it")
