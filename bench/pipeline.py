"""The whole pipeline on templates/default.toml with the default budget and no cache.

Prints each stage's wall and CPU time (CPU of this process and of its finished worker
processes; a background stage's own worker CPU; ``background_pictures_cpu_s``: pictures drawn in
the background beside the stages and waited for between them), then one JSON line with ``wall_s``, ``cpu_s``,
``S_final`` (S after snapping), ``coverage`` (paper object space and household set), ``stages``
and the peak memory (``peak_rss_mb``: the largest resident set of this process and of any one
worker; ``peak_pss_total_mb``: the largest sum over this process and all its workers at one
moment, shared pages counted once, sampled every 0.1 s; ``pss_at_peak_mb``: this process's and
the largest worker's share of that sum at that moment).
``idle_core_s`` is the core-seconds the pipeline's processes left unused (cores x wall minus
their CPU, from the same 0.1 s samples), ``idle_core_s_by_stage`` the same within each stage's
window: where one core waits for the other. On a shared machine it also counts what the other
jobs took.

The machine may be shared, so the run also times a fixed CPU reference in the same run, before
and after the pipeline: ``reference_s``, one fixed single-threaded workload (sorting,
element-wise numpy, a Python loop) run on both cores at once (two forked processes, like the
pipeline's busiest stages), and the load average. ``reference_idle_s`` is the same workload
measured on this 2-core machine with nothing else running (a constant, see REFERENCE_IDLE_S);
``slowdown`` = min(reference_s) / reference_idle_s says how much the other jobs slowed this
run, and ``wall_s_load_normalised`` = wall_s / slowdown estimates the wall time on idle cores.
It is an estimate (the reference samples the load only before and after): compare the raw
``wall_s`` and ``cpu_s`` too.

Usage: python bench/pipeline.py [--template templates/default.toml] [--budget-s DEFAULT] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from cadgen import pipeline

ROOT = Path(__file__).resolve().parents[1]


def cpu_s() -> float:
    """User + system CPU seconds of this process and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


#: The workload on this 2-core machine with nothing else running: 0.144-0.146 s for one process
#: at load average 0.3 (2026-12-15, 02:45 UTC). The two-process reference was not measured idle
#: (the machine stayed shared afterwards): the slowdown assumes two idle cores run it as fast as
#: one does.
REFERENCE_IDLE_S = 0.145


def _workload() -> float:
    """Wall time of a fixed single-threaded workload (no BLAS: sorting, element-wise numpy and a
    Python loop, like the pipeline's own mix)."""
    rng = np.random.default_rng(0)
    a = rng.random(1_000_000)
    t0 = time.perf_counter()
    for _ in range(5):
        np.sort(a)
        np.tanh(np.sqrt(a) * 3.0).sum()
        sum(i * 0.5 for i in range(200_000))
    return time.perf_counter() - t0


def _timed(_i: int) -> float:
    return _workload()


def reference_s(cores: int = 2) -> float:
    """The fixed workload on ``cores`` processes at once: the slower one's wall time (s)."""
    with mp.get_context("fork").Pool(cores) as pool:
        return max(pool.map(_timed, range(cores)))


def _tree(pid: int) -> list[int]:
    out = [pid]
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as f:
                for child in f.read().split():
                    out += _tree(int(child))
    except OSError:
        pass
    return out


_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def _cpu_of(pid: int) -> float | None:
    """User + system CPU seconds of one process so far (None if it has ended)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) * _TICK_S
    except (OSError, IndexError, ValueError):
        return None


def _sample_pss(root: int, stop, conn) -> None:
    """Sum the proportional set size (PSS: shared pages split between their users) of ``root``
    and its descendants every 0.1 s until ``stop`` is set; send the peak sum (MB), at that
    instant the PSS of ``root`` and of its largest descendant, and the CPU timeline: (time,
    CPU seconds the tree has used since the first sample) per sample. A process that ended
    between two samples loses the CPU it used since its last sample. Linux only."""
    me, peak = os.getpid(), (0.0, 0.0, 0.0)
    last_cpu: dict[int, float] = {}
    used, timeline = 0.0, []
    while not stop.is_set():
        sizes = {}
        for pid in _tree(root):
            if pid == me:
                continue
            try:
                with open(f"/proc/{pid}/smaps_rollup") as f:
                    sizes[pid] = sum(int(line.split()[1]) for line in f if line.startswith("Pss:")) / 1024
            except OSError:
                pass
            c = _cpu_of(pid)
            if c is not None:
                used += c - last_cpu.get(pid, c if not timeline else 0.0)
                last_cpu[pid] = c
        timeline.append((time.perf_counter(), used))
        total = sum(sizes.values())
        if total > peak[0]:
            peak = (total, sizes.get(root, 0.0), max([v for p, v in sizes.items() if p != root], default=0.0))
        stop.wait(0.1)
    conn.send((*peak, timeline))


def idle_core_s(timeline: list[tuple[float, float]], t0: float, t1: float, cores: int) -> float:
    """Core-seconds the pipeline's processes left unused between ``t0`` and ``t1``: cores x
    wall minus the CPU the process tree used (from the sampler's timeline)."""
    inside = [(t, c) for t, c in timeline if t0 <= t <= t1]
    if len(inside) < 2:
        return 0.0
    (ta, ca), (tb, cb) = inside[0], inside[-1]
    return max(cores * (tb - ta) - (cb - ca), 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default=str(ROOT / "templates" / "default.toml"))
    ap.add_argument("--budget-s", type=float, default=pipeline.DEFAULT_BUDGET_S)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    load_before = os.getloadavg()
    ref_before = reference_s()
    timings: dict[str, dict] = {}
    windows: dict[str, tuple[float, float]] = {}  # stage -> (start, end), perf_counter

    class Timer:
        """The pipeline's stage reporter: wall and CPU time of each stage, start to end."""

        def start(self, _i: int, _n: int, stage: str) -> None:
            self.stage, self.w0, self.c0 = stage, time.perf_counter(), cpu_s()
            windows[stage] = (self.w0, self.w0)

        def end(self, line: str) -> None:
            if line.split()[1] != self.stage:  # a background stage recorded later (see below)
                return
            t = {"wall_s": round(time.perf_counter() - self.w0, 3), "cpu_s": round(cpu_s() - self.c0, 3)}
            timings[self.stage] = t
            windows[self.stage] = (self.w0, time.perf_counter())
            print(f"{self.stage:<10} {t['wall_s']:7.2f} s wall  {t['cpu_s']:7.2f} s CPU", flush=True)

    work = Path(tempfile.mkdtemp(prefix="cadgen-bench-"))
    # A separate process samples the memory of the whole process tree (no thread in this one:
    # the pipeline forks its workers from it).
    fork = mp.get_context("fork")
    stop, (recv, send) = fork.Event(), fork.Pipe(duplex=False)
    sampler = fork.Process(target=_sample_pss, args=(os.getpid(), stop, send), daemon=True)
    sampler.start()
    try:
        w0, c0 = time.perf_counter(), cpu_s()
        records = pipeline.run_pipeline(args.template, work / "out", budget_s=args.budget_s, seed=args.seed,
                                        reporter=Timer())
        wall, cpu = time.perf_counter() - w0, cpu_s() - c0
        load_during = os.getloadavg()
        for r in records:
            if r.background_cpu_s is not None:  # wall from its start to its last job's end
                timings[r.name] = {"wall_s": round(r.seconds, 3), "cpu_s": round(r.background_cpu_s, 3),
                                   "background": True}
                print(f"{r.name:<10} {r.seconds:7.2f} s wall  {r.background_cpu_s:7.2f} s CPU"
                      "  (in the background, beside the stages after it)", flush=True)
        # CPU of no stage: pictures drawn in the background (the build's, the coverage plot),
        # counted when the pipeline waits for them between stages.
        between = cpu - sum(t["cpu_s"] for t in timings.values())
        print(f"{'pictures':<10} {'':>7}        {between:7.2f} s CPU  (drawn in the background, waited for "
              "between stages)", flush=True)
        doc = json.loads((work / "out" / "design.json").read_text())
    finally:
        shutil.rmtree(work, ignore_errors=True)
    stop.set()
    peak_pss, pss_main, pss_worker, timeline = recv.recv()
    cores = len(os.sched_getaffinity(0))
    idle = {name: round(idle_core_s(timeline, a, b, cores), 2) for name, (a, b) in windows.items()
            if name in timings and not timings[name].get("background")}
    idle_total = round(idle_core_s(timeline, w0, w0 + wall, cores), 2)
    print(f"idle       {idle_total:7.2f} core-s of {cores} x {wall:.2f} s left unused by the pipeline's "
          f"processes; per stage {idle}", flush=True)
    peak_pss = peak_pss or None  # 0: no /proc to read
    sampler.join()
    ref_after = reference_s()
    cov = doc["dimensions"]["coverage"]
    ref = min(ref_before, ref_after)
    slowdown = ref / REFERENCE_IDLE_S
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    result = {
        "template": Path(args.template).name, "budget_s": args.budget_s, "seed": args.seed,
        "evaluations": doc["provenance"]["evaluations_budget"],
        "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
        "reference_s": [round(ref_before, 3), round(ref_after, 3)], "reference_idle_s": REFERENCE_IDLE_S,
        "slowdown": round(slowdown, 3), "wall_s_load_normalised": round(wall / max(slowdown, 1.0), 2),
        "load_average_1_5_15": {"before": [round(v, 2) for v in load_before],
                                "at_end": [round(v, 2) for v in load_during]},
        "wall_over_reference": round(wall / ref, 2), "cpu_over_reference": round(cpu / ref, 2),
        "peak_rss_mb": {"main": round(kib[0] / 1024, 1), "largest_worker": round(kib[1] / 1024, 1)},
        "peak_pss_total_mb": None if peak_pss is None else round(peak_pss, 1),
        "pss_at_peak_mb": None if peak_pss is None else {"main": round(pss_main, 1),
                                                         "largest_worker": round(pss_worker, 1)},
        "S_final": doc["snap"]["cost_after"]["S"], "S_kinetics": doc["kinetics"]["cost"]["S"],
        "coverage": {"paper": [cov["paper"]["enveloped"], cov["paper"]["total"]],
                     "household": [cov["household"]["enveloped"], cov["household"]["total"]]},
        "stages": timings, "background_pictures_cpu_s": round(between, 2),
        "idle_core_s": idle_total, "idle_core_s_by_stage": idle,
    }
    print(f"total      {wall:7.2f} s wall  {cpu:7.2f} s CPU; reference {ref:.3f} s (idle {REFERENCE_IDLE_S} s: "
          f"slowdown x{slowdown:.2f}, load-normalised wall {result['wall_s_load_normalised']:.1f} s); "
          f"load {load_before[0]:.1f} -> {load_during[0]:.1f}; peak RSS {result['peak_rss_mb']} MB, "
          f"all processes together (PSS) {result['peak_pss_total_mb']} MB {result['pss_at_peak_mb']}; "
          f"S {result['S_final']:.4g}; coverage {result['coverage']}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
