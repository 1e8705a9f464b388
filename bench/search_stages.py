"""The two search stages (kinetics, snap) as the pipeline runs them, timed, for one or more seeds.

For each seed: the dimensions, the kinetics and the snap stage with the default budget's
evaluation counts, each stage's wall and CPU time (this process and its finished helpers), its
evaluations, S after the stage and the SHA-256 of the design it hands on (same seed, same code:
the same hash for any number of workers). The dimensions stage's coverage pictures are drawn in
the background as in the pipeline; they are waited for after its timing (their CPU is not the
stage's), and its S is the template torques' S of the design it hands on. ``--workers`` sets
CADGEN_WORKERS for the run. Compare CPU seconds on a shared machine; alternate runs of two
checkouts back to back.

Usage: python bench/search_stages.py [--seeds 0] [--workers N] [--template templates/default.toml]
       [--budget-s 20]
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import tempfile
import time
from pathlib import Path

from cadgen.design import load_design
from cadgen.dimensions.objectset import design_object_set
from cadgen.kinetics.cost import evaluate_design
from cadgen.pipeline import StageContext, stage_evals
from cadgen.stages import DimensionsStage, KineticsStage, SnapStage

ROOT = Path(__file__).resolve().parents[1]


def cpu_s() -> float:
    """User + system CPU seconds of this process and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def run_seed(template: Path, seed: int, budget_s: float) -> dict:
    design = load_design(template)
    with tempfile.TemporaryDirectory(prefix="search_stages") as tmp:
        ctx = StageContext(out=Path(tmp), previous=None, seed=seed, evals=stage_evals(budget_s),
                           template_path=template, template_sha256="")
        ctx.designs["template"] = design
        ctx.object_set = design_object_set(design, None, None)
        out = {"seed": seed, "evaluations": {k: ctx.evals[k] for k in STAGES}}
        for stage in (DimensionsStage(), KineticsStage(), SnapStage()):
            t0, c0 = time.perf_counter(), cpu_s()
            record, _files = stage.run(ctx)
            wall, cpu = time.perf_counter() - t0, cpu_s() - c0
            if stage.name == "dimensions":
                for handle in ctx.drawing:
                    handle.results()
            S = _S_after(stage.name, record.to_json(), ctx.designs[stage.name])
            toml = ctx.designs[stage.name].to_toml()
            out[stage.name] = {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "S": S,
                               "design_sha256": hashlib.sha256(toml.encode()).hexdigest()}
            print(f"seed {seed} {stage.name:<9} {wall:6.2f} s wall {cpu:6.2f} s CPU  S {S:.6f}  "
                  f"design {out[stage.name]['design_sha256'][:12]}", flush=True)
    return out


STAGES = ("dimensions", "kinetics", "snap")


def _S_after(name: str, data: dict, design) -> float:
    if name == "kinetics":
        return data["cost"]["S"]
    if name == "snap":
        return data["cost_after"]["S"]
    return round(float(evaluate_design(design).S), 9)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--template", default=str(ROOT / "templates" / "default.toml"))
    ap.add_argument("--budget-s", type=float, default=20.0)
    args = ap.parse_args()
    if args.workers is not None:
        os.environ["CADGEN_WORKERS"] = str(args.workers)  # read when each search starts
    load = os.getloadavg()
    runs = [run_seed(Path(args.template), s, args.budget_s) for s in seeds(args.seeds)]
    total = {st: {k: round(sum(r[st][k] for r in runs), 3) for k in ("wall_s", "cpu_s")} for st in STAGES}
    total["all"] = {k: round(sum(total[st][k] for st in STAGES), 3) for k in ("wall_s", "cpu_s")}
    print(json.dumps({"template": Path(args.template).name, "budget_s": args.budget_s,
                      "workers": os.environ.get("CADGEN_WORKERS", "default"),
                      "load_average_before": [round(x, 2) for x in load],
                      "load_average_after": [round(x, 2) for x in os.getloadavg()],
                      "total": total, "runs": runs}))


if __name__ == "__main__":
    main()
