"""Every picture the pipeline draws, and its report, timed one by one (CPU seconds).

Reads a finished pipeline output (``cadgen gripper templates/default.toml --out DIR``): the
designs from its cache records (the dimensions stage's start and result, the final design), the
assembly rebuilt from the final design, the closing simulations re-run (untimed). Then draws,
serially in this process (CADGEN_WORKERS=1), each picture the pipeline draws into a scratch
copy of DIR: the two coverage maps, the closing plots (angles, frames), the build's renders,
the report's figures (torque ratios, finger sketch, actuator operating point), and writes the
report (report_blocks, which draws the actuator's operating point, report.md and report.html).
Prints one line per picture with its CPU seconds and the SHA-256 of the PNG's bytes (the same
code gives the same bytes on a repeat run), and last one JSON object: ``cpu_s`` (all pictures
and the report), ``pictures`` (name -> CPU s) and ``sha256`` (name -> hash).

CPU seconds, not wall: the machine may be shared. Compare two checkouts by alternating runs.

Usage: python bench/pictures.py [DIR] [--repeat N] [--only SUBSTRING] [--keep FOLDER] [--profile FILE]
"""

from __future__ import annotations

import os

os.environ["CADGEN_WORKERS"] = "1"  # everything in this process, so its CPU clock sees it all

import argparse  # noqa: E402
import cProfile  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from cadgen import figures  # noqa: E402
from cadgen.design import load_design  # noqa: E402
from cadgen.dimensions.objectset import design_object_set  # noqa: E402
from cadgen.dimensions.objects import parse_object  # noqa: E402
from cadgen.dimensions.plot import plot_coverage  # noqa: E402
from cadgen.geometry.export import render_jobs  # noqa: E402
from cadgen.parts import assemble, with_buildable_palm  # noqa: E402
from cadgen.pipeline import StageContext, run_pipeline  # noqa: E402
from cadgen.report.actuator import PLOT as ACTUATOR_PLOT  # noqa: E402
from cadgen.report.blocks import render_html, render_markdown  # noqa: E402
from cadgen.report.plots import plot_torque_ratios  # noqa: E402
from cadgen.report.sketch import draw_finger_sketch  # noqa: E402
from cadgen.report.write import report_blocks  # noqa: E402
from cadgen.simulate.plots import plot_angles, plot_frames  # noqa: E402
from cadgen.simulate.quasistatic import simulate  # noqa: E402
from cadgen.stages import SIM_OBJECTS, STAGES, _household  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: The report's text and its one figure drawn while its blocks are made, as the pipeline does.
REPORT = f"report (blocks with {ACTUATOR_PLOT}, md, html)"
DEFAULT_OUT = ROOT / "out" / "gripper"


def context(src: Path, out: Path) -> StageContext:
    """The pipeline's context after its last stage, restored from ``src``'s cache records, with
    ``out`` (a copy of ``src``) as its output folder."""
    doc = json.loads((src / "design.json").read_text())
    template = Path(doc["provenance"]["template"])
    ctx = StageContext(out=out, previous=None, seed=doc["provenance"]["seed"], evals={},
                       template_path=template, template_sha256="")
    ctx.designs["template"] = load_design(template)
    ctx.object_set = design_object_set(ctx.designs["template"], None, None)
    for st in STAGES:
        cached = json.loads((src / "cache" / f"{st.name}.json").read_text())
        result = st.result_type.from_json(cached["data"])
        st.restore(ctx, result)
        ctx.results[st.name] = result
    return ctx


def jobs(ctx: StageContext) -> dict:
    """name -> job drawing one picture (or writing the report), in pipeline order."""
    out, img = ctx.out, ctx.out / "img"
    start, dims, final = with_buildable_palm(ctx.designs["template"]), ctx.designs["dimensions"], ctx.designs["snap"]
    house = _household()
    found = {"img/coverage.png": lambda: plot_coverage(dims, img / "coverage.png", house),
             "img/coverage-start.png": lambda: plot_coverage(start, img / "coverage-start.png", house)}
    for obj in (None, *SIM_OBJECTS):
        label = "free" if obj is None else obj.replace(":", "")
        sim = simulate(final, obj)
        profile = None if obj is None else parse_object(obj)
        found[f"img/closing-{label}-angles.png"] = (lambda s=sim, lb=label: plot_angles(s, img / f"closing-{lb}-angles.png"))
        found[f"img/closing-{label}-frames.png"] = (
            lambda s=sim, lb=label, p=profile: plot_frames(s, final, img / f"closing-{lb}-frames.png", profile=p))
    shutil.rmtree(out / "render")
    assembly = assemble(final)
    found.update(render_jobs(final, assembly, out))
    found["img/torque-fingertip.png"] = lambda: plot_torque_ratios(final, img / "torque-fingertip.png", None)
    found["img/torque-enveloping.png"] = lambda: plot_torque_ratios(final, None, img / "torque-enveloping.png")
    found["img/finger-sketch.png"] = lambda: draw_finger_sketch(final, img / "finger-sketch.png")
    def report():
        blocks = report_blocks(ctx)
        (out / "report.md").write_text(render_markdown(blocks))
        (out / "report.html").write_text(render_html(blocks, f"cadgen report: {final.name}"))

    found[REPORT] = report
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, nargs="?",
                    help="a finished pipeline output folder (default: out/gripper if `make gripper` wrote it, "
                         "else a pipeline run with a 5 s budget into a scratch folder, first)")
    ap.add_argument("--repeat", type=int, default=1, help="draw each picture N times, keep the least CPU")
    ap.add_argument("--only", default="", help="only the pictures whose name contains this")
    ap.add_argument("--keep", type=Path, help="copy the drawn PNGs (img/, render/) into this folder")
    ap.add_argument("--profile", type=Path, help="write a cProfile of the drawing (only) to this file")
    args = ap.parse_args()
    figures.preload()
    with tempfile.TemporaryDirectory(prefix="pictures") as tmp:
        src = args.out or (DEFAULT_OUT if (DEFAULT_OUT / "design.json").is_file() else None)
        if src is None:
            src = Path(tmp) / "pipeline"
            run_pipeline(ROOT / "templates" / "default.toml", src, budget_s=5.0)
        out = Path(tmp) / "o"
        shutil.copytree(src, out)
        ctx = context(src, out)
        todo = {k: v for k, v in jobs(ctx).items() if args.only in k}
        cpu, sha = {}, {}
        prof = cProfile.Profile() if args.profile else None
        for name, job in todo.items():
            best = float("inf")
            for _ in range(max(args.repeat, 1)):
                c0 = time.process_time()
                if prof is not None:
                    prof.runcall(job)
                else:
                    job()
                best = min(best, time.process_time() - c0)
            cpu[name] = round(best, 3)
            for png in [name] if name != REPORT else [ACTUATOR_PLOT]:
                if (out / png).suffix == ".png" and (out / png).is_file():
                    sha[png] = hashlib.sha256((out / png).read_bytes()).hexdigest()
            shown = sha.get(ACTUATOR_PLOT if name == REPORT else name, '')[:16]
            print(f"{name:<34} {best:7.3f} s CPU  {shown}", flush=True)
        if prof is not None:
            prof.dump_stats(args.profile)
        if args.keep is not None:
            for sub in ("img", "render"):
                shutil.copytree(out / sub, args.keep / sub, dirs_exist_ok=True)
    total = round(sum(cpu.values()), 3)
    print(f"{'total':<34} {total:7.3f} s CPU")
    print(json.dumps({"cpu_s": total, "pictures": cpu, "sha256": sha}, sort_keys=True))


if __name__ == "__main__":
    main()
