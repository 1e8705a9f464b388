"""Check the enveloping force margin on the object set of a `cadgen gripper` output.

Usage: python bench/envelop_force_check.py OUT_DIR [--objects PATH] [--units U] [--sims K]

The kinetic search holds the margin on a reduced set of contact poses (one per 5 deg of theta1,
cadgen/dimensions/envelop_poses.py). This check does not use that reduction:

* model: every enveloping sample of every enveloped object's depth band (the coverage's own
  closing model), the distal's flex path from the parallel pose to its contact in 41 steps,
  torques at (1 - behaviour.envelop_force_margin) x f_envel: worst min(tau1, tau2) / |tau| and
  how many poses fail (<= 0);
* simulation: the quasi-static closing simulation (cadgen/simulate) with the tendon force only
  (1 - margin) x f_envel on K enveloped objects spread evenly over the set's widths (the smallest
  and the largest among them), each at the low end, the middle and the high end of its band.

The bands are the output design's own coverage (cadgen/dimensions/coverage.evaluate, with the
hold rule of cadgen/dimensions/hold.py under the design's joint torques, as the snap stage records
it); ``--geometry-only`` drops that rule, to see the closings it refuses.

``--objects`` / ``--units``: the set the output was designed for, when not the template's.
Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cadgen.design import load_design
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.envelop_poses import all_band_poses_deg
from cadgen.dimensions.objectset import design_object_set
from cadgen.dimensions.shapes import profile_below_mm
from cadgen.kinetics.cost import CostConfig, design_lengths
from cadgen.kinetics.torques import joint_torques
from cadgen.simulate.quasistatic import simulate

FLEX_STEPS = 41


def model_check(design, coverage) -> dict:
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    force = (1.0 - design.behaviour.envelop_force_margin) * cfg.f_envel
    poses = np.radians(all_band_poses_deg(coverage))
    t1 = np.repeat(poses[:, 0], FLEX_STEPS)
    start = np.pi / 2 - t1
    t2 = start + np.tile(np.linspace(0.0, 1.0, FLEX_STEPS), len(poses)) * (np.repeat(poses[:, 1], FLEX_STEPS) - start)
    tq = joint_torques(np.array(design.kinetic_vector())[None], design_lengths(design), t1, t2, mu=cfg.mu,
                       entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    a, b = tq.moving(force)
    m = (np.minimum(a, b) / np.maximum(np.hypot(a, b), 1e-12)).reshape(len(poses), FLEX_STEPS).min(axis=1)
    return {"force_n": force, "band_poses": int(len(poses)), "worst_margin": float(m.min()) if len(m) else None,
            "failing_poses": int(np.count_nonzero(m <= 0))}


def sim_check(design, profiles, coverage, k: int) -> dict:
    force = (1.0 - design.behaviour.envelop_force_margin) * design.model.f_envel_n
    ok = sorted((o.profile.width_mm, i) for i, o in enumerate(coverage.objects) if o.enveloped)
    picks = sorted({ok[int(round(j))][1] for j in np.linspace(0, len(ok) - 1, k)}) if ok else []
    runs = []
    for i in picks:
        o = coverage.objects[i]
        profile = profiles[i].turned() if o.approach == "width" else profiles[i]
        lo, hi = o.depth_band_mm
        for depth in (lo, 0.5 * (lo + hi), hi):
            center = design.dimensions.palm_thickness_mm / 2 + profile_below_mm(profile) + depth
            sim = simulate(design, profile, center_y_mm=center, f_max_n=force)
            runs.append({"name": o.profile.name, "depth_mm": round(float(depth), 3), "outcome": sim.outcome})
    return {"force_n": force, "runs": len(runs), "objects": len(picks),
            "failures": [r for r in runs if r["outcome"] != "enveloping"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--objects")
    ap.add_argument("--units")
    ap.add_argument("--sims", type=int, default=10)
    ap.add_argument("--geometry-only", action="store_true", help="bands without the hold rule")
    args = ap.parse_args()
    t0 = time.perf_counter()
    out = Path(args.out_dir)
    design = load_design(out / "design.toml")
    profiles, both, label = design_object_set(design, args.objects, args.units)
    o = design.objects
    coverage = evaluate(design, profiles, both_approaches=both, depth=o.depth, min_band_mm=o.min_depth_band_mm,
                        hold=not args.geometry_only)
    model = model_check(design, coverage)
    sims = sim_check(design, profiles, coverage, args.sims)
    for f in sims["failures"]:
        print(f"FAIL simulation {f}")
    print(f"{label}: model worst margin {model['worst_margin']:+.4f} over {model['band_poses']} band poses "
          f"({model['failing_poses']} fail) at {model['force_n']:g} N; simulation {sims['runs'] - len(sims['failures'])}"
          f"/{sims['runs']} closings envelop ({sims['objects']} objects x 3 depths)")
    print(json.dumps({"source": label, "model": model, "simulation": {**sims, "failures": len(sims["failures"])},
                      "ok": model["failing_poses"] == 0 and not sims["failures"],
                      "wall_s": round(time.perf_counter() - t0, 2)}))


if __name__ == "__main__":
    main()
