"""Wall time of the whole gripper's build, gate and export (target: <= 10 s), and the gate's CPU
time on one process (``gate_cpu_s``: what it costs whatever the number of workers).

Usage: python bench/build.py [--template templates/velo-paper.toml] [--repeats 3]
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from cadgen.design import load_design
from cadgen.geometry import parts as P
from cadgen.geometry.export import gate, write_build
from cadgen.parts import assemble

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default=str(ROOT / "templates" / "velo-paper.toml"))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    design = load_design(args.template)
    build_s, gate_s, gate_cpu_s, total_s, total_cpu_s = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            P.geometry.cache_clear()  # each repeat builds from scratch (the cache is per design)
            t0 = time.perf_counter()
            asm = assemble(design)  # choose the parts, then build_assembly(design, chosen)
            t1 = time.perf_counter()
            gate(design, asm)
            t2 = time.perf_counter()
            c1 = time.process_time()
            gate(design, asm, workers=1)
            gate_cpu_s.append(time.process_time() - c1)
            P.geometry.cache_clear()
            c2 = time.process_time()
            write_build(design, assemble(design), Path(tmp) / f"run{k}")
            t3 = time.perf_counter()
            total_cpu_s.append(time.process_time() - c2)
            build_s.append(t1 - t0)
            gate_s.append(t2 - t1)
            total_s.append(t3 - t2)
            print(f"run {k}: build {t1 - t0:.2f} s, gate {t2 - t1:.2f} s, build+gate+export+renders {t3 - t2:.2f} s"
                  f" ({total_cpu_s[-1]:.2f} s of CPU)")
    print(json.dumps({"template": Path(args.template).name, "repeats": args.repeats,
                      "build_s": round(min(build_s), 3), "gate_s": round(min(gate_s), 3),
                      "gate_cpu_s": round(min(gate_cpu_s), 3),
                      "build_gate_export_s": round(min(total_s), 3),
                      # CPU time of this (single-threaded) process: what the wall time is on an idle
                      # core, whatever else the machine runs
                      "build_gate_export_cpu_s": round(min(total_cpu_s), 3), "target_s": 10.0,
                      "meets_target": max(total_s) <= 10.0}))


if __name__ == "__main__":
    main()
