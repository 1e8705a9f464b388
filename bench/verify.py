"""Wall and CPU time of the MuJoCo check (`cadgen verify`) and its targets (issue target: a small
design <= 60 s), of the pipeline's verify stage (the check and its MuJoCo pictures, from a
gripper.xml written first) and of the simulate stage's quasi-static closings (free, 60 and 70 mm
circles, and the set's two closings at the force margin; serial, plots left out: they are drawn
beside them).

CPU is this process's and its finished workers' (the runs are spread over both cores); the
machine may be shared, so compare CPU, and alternate runs of two checkouts.

Usage: python bench/verify.py [--template templates/default.toml] [--repeats 1]
The template may be a pipeline's design.toml (e.g. out/gripper/design.toml: the design the
pipeline's verify stage checks). The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

from cadgen.design import load_design
from cadgen.dimensions.objectset import design_object_set
from cadgen.simexport.files import write_sim_files
from cadgen.simexport.stage import verify_stage
from cadgen.simexport.verify import run_verify
from cadgen.simulate.quasistatic import simulate
from cadgen.stages import SIM_OBJECTS, _set_coverage, _set_simulations

ROOT = Path(__file__).resolve().parents[1]


def cpu_s() -> float:
    """User + system CPU seconds of this process and its waited-for children."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed(fn):
    t0, c0 = time.perf_counter(), cpu_s()
    out = fn()
    return out, round(time.perf_counter() - t0, 3), round(cpu_s() - c0, 3)


def simulate_stage_runs(design) -> None:
    """The simulate stage's closings (cadgen.stages.SimulateStage), without their plots."""
    for obj in (None, *SIM_OBJECTS):
        simulate(design, obj)
    object_set = design_object_set(design)
    coverage = _set_coverage(design, object_set, hold=True).to_json()
    _set_simulations(design, object_set, coverage)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default=str(ROOT / "templates" / "default.toml"))
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    design = load_design(args.template)
    rows = []
    for k in range(args.repeats):
        result, wall, cpu = timed(lambda: run_verify(design))
        with tempfile.TemporaryDirectory() as tmp:
            write_sim_files(design, Path(tmp))
            (data, _files), stage_wall, stage_cpu = timed(lambda: verify_stage(design, Path(tmp), log=lambda _l: None))
        _none, sim_wall, sim_cpu = timed(lambda: simulate_stage_runs(design))
        rows.append({"verify_wall_s": wall, "verify_cpu_s": cpu, "stage_wall_s": stage_wall,
                     "stage_cpu_s": stage_cpu, "simulate_runs_cpu_s": sim_cpu})
        print(f"run {k}: run_verify {wall:.2f} s wall {cpu:.2f} s CPU; verify stage with pictures"
              f" {stage_wall:.2f} s wall {stage_cpu:.2f} s CPU ({data['renderer']}); simulate stage's"
              f" closings {sim_wall:.2f} s wall {sim_cpu:.2f} s CPU")
    best = {key: min(r[key] for r in rows) for key in rows[0]}
    print(json.dumps({"template": args.template, "repeats": args.repeats, **best,
                      "targets": {k: v["ok"] for k, v in result.targets.items()}, "passes": result.passes}))


if __name__ == "__main__":
    main()
