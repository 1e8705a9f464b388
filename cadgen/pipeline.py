"""The whole pipeline: template in, printable, buildable gripper with its evidence out.

Stages, in order: dimensions -> kinetics -> snap -> simulate -> build -> verify -> bom -> report.
A stage marked ``background`` (simulate: only the report reads it) runs on a worker beside the
stages after it and is recorded when the first stage that ``reads`` it starts. Pictures a stage
leaves to be drawn in the background (``ctx.drawing``) are waited for before a stage that reads
everything (the report) or is marked ``after_drawing`` (verify: its renderer is large). Each
stage's result is stored in ``DIR/cache/<stage>.json`` with the key (hash) of its inputs: the
upstream design, the seed, its evaluation budget and the hash of cadgen's own source code. A
re-run whose key matches reuses the stage (and its files) from the previous output and says so.

Safety: ``DIR`` is checked before any work (:mod:`cadgen.outdir`: a folder holding files cadgen
did not write is refused unless ``force``, and those files are never touched); everything is
written to a hidden staging folder and moved into place at the end, so an interrupted run leaves
the previous complete output (SIGINT and SIGTERM remove the staging folder; after a SIGKILL the
next run removes it).

Reproducibility: ``budget_s`` is turned into fixed evaluation counts at nominal rates measured
on the reference 2-core machine (:data:`NOMINAL_EVALS_PER_S`), so the same template and seed
give byte-identical files on any machine (a slower one just takes longer). Only the timings in
``design.json`` differ between runs.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from . import atomic, figures, memory, outdir, stages
from .catalog.prices import PriceList, load_prices
from .design import Design, load_design
from .dimensions.objectset import design_object_set
from .geometry.assembly import Assembly
from .resources import resolve_template
from .results import JsonRecord
from .errors import CadgenError, StageError

STAGES = tuple(s.name for s in stages.STAGES)
DEFAULT_BUDGET_S = 20.0
# Share of the optimization budget per stage, and evaluations per second on the reference machine
# (one core). With the CMA-ES stop rules working, 300 / 72,000 / 48,000 evaluations (the default
# budget) reach the coverage and S that 1,080 / 360,000 / 216,000 reached before.
BUDGET_SHARE = {"dimensions": 0.25, "kinetics": 0.45, "snap": 0.3}
NOMINAL_EVALS_PER_S = {"dimensions": 60.0, "kinetics": 8000.0, "snap": 8000.0}


def source_hash() -> str:
    """SHA-256 over cadgen's own source files (Python, and the report viewer's JavaScript): any
    code change invalidates every cached stage."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted([*root.rglob("*.py"), *root.rglob("*.js")]):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def stage_evals(budget_s: float) -> dict[str, int]:
    """Evaluation budgets of the optimizing stages for a total budget in (nominal) seconds."""
    return {s: max(int(budget_s * share * NOMINAL_EVALS_PER_S[s]), 50) for s, share in BUDGET_SHARE.items()}


@dataclass
class StageContext:
    """What a stage may use: its staging folder, the previous output, and the results so far."""

    out: Path  # staging folder (becomes DIR)
    previous: Path | None  # the previous complete DIR, if any
    seed: int
    evals: dict[str, int]
    template_path: Path
    template_sha256: str
    code_sha256: str = ""  # source_hash(), computed once per run
    allow_unbuildable: bool = False  # hand out a design whose placed parts cannot do their job
    results: dict[str, JsonRecord] = field(default_factory=dict)  # stage -> its record
    designs: dict[str, Design] = field(default_factory=dict)  # stage -> its design
    assembly: Assembly | None = None  # built once by the build stage, handed to the bom stage
    #: files a stage left to be written in the background (cadgen.parallel.Background), joined
    #: before a stage that reads everything (the report) and before the output is committed
    drawing: list = field(default_factory=list)
    prices: PriceList | None = None  # the user's price file (--prices), for the bom stage
    #: stage -> a string of its inputs besides the upstream design (e.g. the price file's hash)
    extra_inputs: dict[str, str] = field(default_factory=dict)
    object_set: tuple = ()  # (profiles, both_approaches, label) the dimensions stage designs for


@dataclass(frozen=True)
class StageRecord:
    name: str
    key: str
    reused: bool
    seconds: float  # wall time; for a background stage from its start to the end of its last job
    summary: str
    background_cpu_s: float | None = None  # CPU of a background stage's workers


class _Interrupted(Exception):
    pass


def _key(*parts: str) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p.encode())
        h.update(b"\0")
    return h.hexdigest()


def _load_cache(previous: Path | None, stage: str, key: str) -> dict | None:
    if previous is None:
        return None
    path = previous / "cache" / f"{stage}.json"
    try:
        cached = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if cached.get("key") != key:
        return None
    if not all((previous / f).is_file() for f in cached.get("files", [])):
        return None
    return cached


#: The top-level names the pipeline writes in its output folder (checked before any work).
OUTPUT_CLAIMS = ("cache", "img", "stl", "render", "plate.3mf", "assembly.stl", "build.json", "bom.json",
                 "bom.csv", "bom.md", "report.md", "report.html", "design.toml", "design.json", "simulation",
                 "meshes", "gripper.xml", "gripper.urdf", "verify.json", "assembly_open.glb", "assembly_closed.glb",
                 "viewer")


def run_pipeline(template: str | Path, out_dir: str | Path, *, budget_s: float = DEFAULT_BUDGET_S,
                 seed: int = 0, log: Callable[[str], None] | None = None,
                 reporter=None, allow_unbuildable: bool = False, force: bool = False,
                 prices: str | Path | None = None, objects: str | Path | None = None,
                 units: str | None = None) -> list[StageRecord]:
    """Run every stage for ``template`` into ``out_dir`` (see the module docstring).

    ``log`` receives one summary line per stage; a ``reporter``
    (:class:`cadgen.progress.StageReporter`) instead shows each stage while it runs and prints
    those lines itself. ``prices`` is a user's price file for the BOM (:mod:`cadgen.catalog.prices`);
    ``objects`` (a CSV, mesh or folder) replaces the template's object set; ``units`` is its
    meshes' unit."""
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    if reporter is not None:
        log = reporter.end
    template = Path(template)
    given_out, out_dir = out_dir, Path(out_dir)
    if not (budget_s > 0 and math.isfinite(budget_s)):
        raise CadgenError(f"--budget-s = {budget_s:g}: must be a finite number of seconds > 0")
    try:
        design = load_design(template)
        template = resolve_template(template)
    except CadgenError as exc:
        raise StageError("template", str(exc)) from None
    try:
        object_set = design_object_set(design, objects, units)
    except CadgenError as exc:
        raise StageError("objects", str(exc)) from None
    price_list = None if prices is None else load_prices(prices)
    template_sha256 = hashlib.sha256(template.read_bytes()).hexdigest()
    target = outdir.OutDir(given_out, command="gripper", claims=OUTPUT_CLAIMS, force=force)
    staging = target.staging
    owned = set(target.manifest)
    previous = out_dir if (out_dir / "cache").is_dir() and any(f.startswith("cache/") for f in owned) else None

    def on_signal(signum, _frame):
        raise _Interrupted(signum)

    old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    ctx = StageContext(out=staging, previous=previous, seed=seed, evals=stage_evals(budget_s),
                       template_path=template, allow_unbuildable=allow_unbuildable,
                       template_sha256=template_sha256)
    ctx.designs["template"] = design
    if price_list is not None:
        ctx.prices = price_list
        ctx.extra_inputs["bom"] = "prices " + price_list.sha256
    ctx.object_set = object_set
    records: list[StageRecord] = []
    pending: dict[str, tuple] = {}  # background stage -> (index, key, handle, files)

    def finish(stage: str) -> None:
        """Wait for a background stage, then record it like any other."""
        i, key, handle = pending.pop(stage)
        st = stages.BY_NAME[stage]
        try:
            result, files = st.finish(ctx, handle)
        except CadgenError as exc:
            if isinstance(exc, StageError):
                raise
            raise StageError(stage, str(exc)) from None
        close(stage, i, key, result, files, handle.wall_s, False,
              f"({handle.wall_s:.1f} s, beside the stages after it)", handle.cpu_s)

    def join_drawing() -> None:
        while ctx.drawing:
            ctx.drawing.pop(0).results()

    def close(stage, i, key, result, files, seconds, reused, timing, background_cpu_s=None) -> None:
        ctx.results[stage] = result
        st = stages.BY_NAME[stage]
        (staging / "cache").mkdir(exist_ok=True)
        atomic.write_text(staging / "cache" / f"{stage}.json",
                          json.dumps({"key": key, "files": sorted(files), "data": result.to_json()}, indent=1, sort_keys=True))
        records.append(StageRecord(stage, key, reused, seconds, st.summary(result), background_cpu_s))
        how = "reused (inputs unchanged)" if reused else st.summary(result)
        log(f"[{i}/{len(STAGES)}] {stage:<10} {how}  {timing}")

    try:
        figures.preload()  # before the first worker is forked: the drawing workers inherit it
        code = ctx.code_sha256 = source_hash()
        # Each key chains the previous stage's key, so any upstream change invalidates downstream.
        upstream = _key("template", design.to_toml(), stages.object_set_digest(object_set))
        for i, st in enumerate(stages.STAGES, start=1):
            stage = st.name
            # A stage that reads a background stage's result waits for it first; one that reads
            # everything, or needs the memory, waits for the pictures being drawn.
            for name in [n for n in pending if n in getattr(st, "reads", STAGES)]:
                finish(name)
            if not hasattr(st, "reads") or getattr(st, "after_drawing", False):
                join_drawing()
            memory.release()  # what the stages before left behind, before this one's workers fork
            if reporter is not None:
                reporter.start(i, len(STAGES), stage)
            t0 = time.perf_counter()
            inputs = [str(seed), str(ctx.evals.get(stage, 0))]
            if stage in ctx.extra_inputs:
                inputs.append(ctx.extra_inputs[stage])
            if allow_unbuildable and stage == "build":
                inputs.append("allow-unbuildable")
            key = _key(stage, code, upstream, *inputs)
            upstream = key
            cached = _load_cache(previous, stage, key)
            try:
                if cached is not None:
                    for rel in cached["files"]:
                        dst = staging / rel
                        dst.parent.mkdir(parents=True, exist_ok=True)
                        shutil.copy2(previous / rel, dst)
                    result, files = st.result_type.from_json(cached["data"]), cached["files"]
                    st.restore(ctx, result)
                elif getattr(st, "background", False):
                    pending[stage] = (i, key, st.start(ctx))
                    if reporter is not None:  # its summary line follows when it is recorded
                        reporter.end(f"[{i}/{len(STAGES)}] {stage:<10} running in the background")
                    continue
                else:
                    result, files = st.run(ctx)
            except CadgenError as exc:
                if isinstance(exc, StageError):
                    raise
                raise StageError(stage, str(exc)) from None
            close(stage, i, key, result, files, time.perf_counter() - t0, cached is not None,
                  f"({time.perf_counter() - t0:.1f} s)")
        for name in list(pending):
            finish(name)
        join_drawing()
        records.sort(key=lambda r: STAGES.index(r.name))  # a background stage ends out of order
        stages.write_design_files(ctx, records)
        target.commit()
        return records
    except _Interrupted as exc:
        target.rollback()
        log("interrupted: no output written (the previous output, if any, is unchanged)")
        raise SystemExit(128 + int(exc.args[0])) from None
    except BaseException:
        target.rollback()
        raise
    finally:
        for handle in [h for *_where, h in pending.values()] + ctx.drawing:
            handle.close()
        for s, h in old_handlers.items():
            signal.signal(s, h)
