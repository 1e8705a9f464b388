"""CPU time of one kinetic-search evaluation (objective + violation) on 2048 designs.

Usage: python bench/kinetic_eval_cost.py DESIGN.toml [--no-poses]

DESIGN is a written design (e.g. a `cadgen gripper` output's design.toml): the violation includes
``envelops_set`` on its ``behaviour.envelop_poses_deg`` (flex-path and holding poses; --no-poses
drops them, to see the condition's share). 2048 designs drawn evenly in the kinetic search's
bounds (seed 0), one core, CPU time (time.process_time: less disturbed by a loaded machine than
wall time), best of 7. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from cadgen.design import load_design  # noqa: E402
from cadgen.kinetics.behaviour import design_set_grid  # noqa: E402
from cadgen.optimize.problems import kinetic_problem  # noqa: E402

DESIGNS = 2048
REPEATS = 7


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design")
    ap.add_argument("--no-poses", action="store_true")
    args = ap.parse_args()
    d = load_design(args.design)
    if args.no_poses:
        d = dataclasses.replace(d, behaviour=dataclasses.replace(d.behaviour, envelop_poses_deg=()))
    search = kinetic_problem(d)
    p = search.problem
    X = p.lower + np.random.default_rng(0).random((DESIGNS, len(search.free))) * (p.upper - p.lower)
    p.objective(X[:64])
    p.violation(X[:64])
    best = {}
    for name, f in (("objective", p.objective), ("violation", p.violation)):
        times = []
        for _ in range(REPEATS):
            t = time.process_time()
            f(X)
            times.append(time.process_time() - t)
        best[name] = min(times)
    grid = design_set_grid(d)
    out = {"designs": DESIGNS, "poses": 0 if grid is None else grid.n_poses,
           "held_poses": 0 if grid is None else grid.n_held, "points": 0 if grid is None else grid.n_points,
           "objective_ms": round(1e3 * best["objective"], 1), "violation_ms": round(1e3 * best["violation"], 1),
           "total_ms": round(1e3 * sum(best.values()), 1)}
    print(f"{out['poses']} contact poses ({out['held_poses']} holding, {out['points']} points): "
          f"{out['total_ms']} ms CPU per {DESIGNS} designs "
          f"(objective {out['objective_ms']}, violation {out['violation_ms']})")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
