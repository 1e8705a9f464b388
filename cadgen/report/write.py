"""report.md and report.html: whether the design works, the evidence, and how to build it.

The report is the sections of :data:`SECTIONS` in order, each a list of blocks
(:mod:`cadgen.report.blocks`) rendered to Markdown and to HTML, so the two always say the same
thing. Verdicts come first; a stage that adds report content adds its own section function
(in its own module) to :data:`SECTIONS`, at the place its reader needs it. Every image and link
must resolve in the finished output folder; images are checked here, links by the tests.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Callable

from .. import atomic
from . import sections as s
from .actuator import PLOT as ACTUATOR_PLOT, actuator_section
from .asbuilt import asbuilt_section, printing_section
from .mandrels import mandrel_section
from .assembly_steps import joint_assembly_blocks
from .blocks import Block, images, render_html, render_markdown
from .objects_section import object_set_blocks
from .plots import plot_torque_ratios
from .sketch import draw_finger_sketch
from .viewer import glb_files, write_viewer

#: (name, section function) in reading order.
SECTIONS = (
    ("summary", s.summary_blocks),  # title, verdict sentence, one-paragraph summary
    ("verdicts", s.verdict_blocks),  # the checks table; a dynamic (MuJoCo) check is one of its rows
    ("view3d", s.viewer_blocks),
    ("files", s.file_blocks),
    ("cost", s.cost_blocks),
    ("simulation", s.simulation_blocks),
    # a dynamic simulation's own section (renders, details) belongs here, after the quasi-static one
    ("objects", object_set_blocks),  # the set the dimensions were chosen for, with depth bands
    ("coverage", s.coverage_blocks),
    ("design", s.design_blocks),
    # as-built moment arms against the model belong here, after the design
    ("asbuilt", asbuilt_section),  # the flexor's arms through the built parts, S and margins with them
    ("mandrels", mandrel_section),  # the mandrel tuning kit: each alternative's effect by the model
    ("actuator", actuator_section),  # requirement, chosen motor, operating point plot
    ("parts", s.parts_blocks),  # print orientation and slicer figures extend this section
    ("printing", printing_section),  # print orientation per part, slicer estimates
    ("bom", s.bom_blocks),
    ("joints", lambda ctx: joint_assembly_blocks(ctx, Block)),  # exploded view, per-joint pictures, steps
    ("assembly", s.assembly_blocks),
    ("provenance", s.provenance_blocks),
)


def report_blocks(ctx) -> list[Block]:
    blocks: list[Block] = []
    for _name, section in SECTIONS:
        blocks += section(ctx)
    return blocks


def design_figure_jobs(design, out: Path) -> dict[str, Callable[[], None]]:
    """The report's figures that show the final design alone (torque directions, the finger
    sketch): file (relative to ``out``) -> the job that draws it. Nothing but the design goes
    into them, so the pipeline draws them in the background as soon as the snap stage has
    fixed the design (:class:`cadgen.stages.SnapStage`), not at the end."""
    img = out / "img"
    return {"img/torque-enveloping.png": partial(plot_torque_ratios, design, None, img / "torque-enveloping.png"),
            "img/torque-fingertip.png": partial(plot_torque_ratios, design, img / "torque-fingertip.png", None),
            "img/finger-sketch.png": partial(draw_finger_sketch, design, img / "finger-sketch.png")}


def write_report(ctx) -> list[str]:
    """Write report.md, report.html and the 3D viewer; return the files (relative to the output
    folder), with the figures of :func:`design_figure_jobs`, which the snap stage has drawn (a
    missing one stops the report below, as any missing image does)."""
    design = ctx.designs["snap"]
    (ctx.out / "img").mkdir(exist_ok=True)  # the actuator's plot goes there too
    files = sorted(design_figure_jobs(design, ctx.out))
    glbs = glb_files(ctx.results["build"].files)
    if glbs:
        files += write_viewer(ctx.out, glbs, s.pose_labels(ctx))

    blocks = report_blocks(ctx)
    if (ctx.out / ACTUATOR_PLOT).is_file():
        files.append(ACTUATOR_PLOT)
    missing = [src for src in images(blocks) if not (ctx.out / src).is_file()]
    if missing:
        raise RuntimeError(f"report references missing files: {missing}")
    atomic.write_text(ctx.out / "report.md", render_markdown(blocks))
    atomic.write_text(ctx.out / "report.html", render_html(blocks, f"cadgen report: {design.name}"))
    return files + ["report.md", "report.html"]
