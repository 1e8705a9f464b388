"""CPU time of one kinetic-search evaluation (objective + violation) on 2048 designs.

Usage: python bench/kinetic_eval_cost.py DESIGN.toml [--no-poses]

DESIGN is a written design (e.g. a `cadgen gripper` output's design.toml): the violation includes
``envelops_set`` on its ``behaviour.envelop_poses_deg`` (flex-path and holding poses; --no-poses
drops them, to see the condition's share). 2048 designs drawn evenly in the kinetic search's
bounds (seed 0), one core, CPU time (time.process_time: less disturbed by a loaded machine than
wall time), best of 7. Also the search's own shared evaluation (objective and violation in one
call, ``Problem.evaluate``) as the row pool runs it, in chunks of ``--chunk`` rows (default 32,
what a 64-row generation is split into): ``evaluate_ms`` for the 2048 designs and
``per_chunk_ms``. Last line: one JSON object.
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
    ap.add_argument("--chunk", type=int, default=32)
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
    chunks = [X[a:a + args.chunk] for a in range(0, DESIGNS, args.chunk)]
    shared = None
    if p.evaluate is not None:
        times = []
        for _ in range(REPEATS):
            t = time.process_time()
            for c in chunks:
                p.evaluate(c)
            times.append(time.process_time() - t)
        shared = min(times)
    grid = design_set_grid(d)
    out = {"designs": DESIGNS, "poses": 0 if grid is None else grid.n_poses,
           "held_poses": 0 if grid is None else grid.n_held, "points": 0 if grid is None else grid.n_points,
           "objective_ms": round(1e3 * best["objective"], 1), "violation_ms": round(1e3 * best["violation"], 1),
           "total_ms": round(1e3 * sum(best.values()), 1), "chunk_rows": args.chunk,
           "evaluate_ms": None if shared is None else round(1e3 * shared, 1),
           "per_chunk_ms": None if shared is None else round(1e3 * shared / len(chunks), 3)}
    print(f"{out['poses']} contact poses ({out['held_poses']} holding, {out['points']} points): "
          f"{out['total_ms']} ms CPU per {DESIGNS} designs "
          f"(objective {out['objective_ms']}, violation {out['violation_ms']}); shared evaluation in "
          f"{args.chunk}-row chunks {out['evaluate_ms']} ms ({out['per_chunk_ms']} ms per chunk)")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
