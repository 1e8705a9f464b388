"""Time of ``cadgen simulate`` per object: circles of the paper's range at f_max = 40 N.

Runs the quasi-static closing of a design (default: the pipeline design kept in tests/data) for
each object and prints its wall and CPU time, the outcome and the solver iterations. The
target: every circle from 40 to 90 mm within 5 s, always ending with an outcome.

With ``--cli`` each object is also run as the command the issue names, ``cadgen simulate T
--object circle:D --f-max 40 --json``, in a fresh process (start-up and imports included): its
wall and CPU time (the child's own) and the outcome it printed.

Usage: python bench/simulate_objects.py [--template T] [--objects circle:40,...] [--f-max 40] [--cli]
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

from cadgen.design import load_design
from cadgen.simulate import quasistatic

ROOT = Path(__file__).resolve().parents[1]
CIRCLES = ",".join(f"circle:{d}" for d in range(40, 100, 10))


class _Counting(quasistatic._Stepper):
    """The simulator's stepper, remembered so its solver iterations can be reported."""

    last = None

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        _Counting.last = self


def _command(template: str, obj: str, f_max: float) -> dict:
    """``cadgen simulate`` in its own process: wall, CPU (user + system of the child) and outcome."""
    cmd = [sys.executable, "-m", "cadgen", "simulate", template, "--object", obj, "--f-max", str(f_max), "--json"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    wall = time.perf_counter() - w0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    outcome = json.loads(proc.stdout)["outcome"] if proc.returncode == 0 else f"exit {proc.returncode}"
    return {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "outcome": outcome}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default=str(ROOT / "tests" / "data" / "pipeline-default.toml"))
    ap.add_argument("--objects", default=CIRCLES)
    ap.add_argument("--f-max", type=float, default=40.0)
    ap.add_argument("--cli", action="store_true", help="also time the whole cadgen simulate command per object")
    args = ap.parse_args()
    design = load_design(args.template)
    quasistatic._Stepper = _Counting
    rows = []
    for obj in args.objects.split(","):
        w0, c0 = time.perf_counter(), time.process_time()
        sim = quasistatic.simulate(design, obj, f_max_n=args.f_max)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        rows.append({"object": obj, "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
                     "outcome": sim.outcome, "iterations": _Counting.last.iterations})
        print(f"{obj:>16}: {sim.outcome:<11} {wall:6.2f} s wall, {cpu:6.2f} s CPU, "
              f"{_Counting.last.iterations} solver iterations ({sim.outcome_note})", flush=True)
        if args.cli:
            rows[-1]["command"] = c = _command(args.template, obj, args.f_max)
            print(f"{'':>16}  cadgen simulate: {c['outcome']:<11} {c['wall_s']:6.2f} s wall, "
                  f"{c['cpu_s']:6.2f} s CPU (start-up included)", flush=True)
    summary = {"template": Path(args.template).name, "f_max_n": args.f_max,
               "max_wall_s": max(r["wall_s"] for r in rows), "max_cpu_s": max(r["cpu_s"] for r in rows)}
    if args.cli:
        summary.update(command_max_wall_s=max(r["command"]["wall_s"] for r in rows),
                       command_max_cpu_s=max(r["command"]["cpu_s"] for r in rows),
                       load_average_1_5_15=[round(x, 2) for x in os.getloadavg()])
    print(json.dumps({**summary, "objects": rows}))


if __name__ == "__main__":
    main()
