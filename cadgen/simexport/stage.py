"""The verify stage as the pipeline runs it: MuJoCo's check of the built gripper and its
pictures, from the build stage's gripper.xml in the output folder."""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path

from ..design import Design
from ..parallel import run_jobs
from .render import forked_renders_safe, grasp_shot, mujoco_shots, render_all, try_shot
from .verify import verify_jobs, verify_result, write_verify_json

RENDER_DIR = "render/mujoco"
GRASP = ("circle60", "mujoco")  # the run whose peak pose the grasp picture shows
GRASP_OBJECT = "circle:60"


def verify_stage(design: Design, out: Path, *, log=print, workers: int | None = None) -> tuple[dict, list[str]]:
    """Run the check on ``out``/gripper.xml, write ``out``/verify.json and the MuJoCo renders
    (assembly open, closed, grasping the 60 mm cylinder at the MuJoCo run's peak pose, each
    part) into ``out``/render/mujoco/; returns (JSON data, files relative to ``out``).

    The force ramps and the pictures run together on the workers. The pictures are one job, so
    that only one process renders at a time (each renderer holds some 270 MB), and that job runs
    the grasp's own ramp first: its peak pose is the grasp picture's, so every picture is drawn
    while the other runs go on, and no core waits for one picture at the end. Once this process
    has rendered itself, every picture is drawn here (:func:`forked_renders_safe`). Where
    MuJoCo cannot render, :func:`render_all` draws with matplotlib and says so."""
    xml = out / "gripper.xml"
    renders = out / RENDER_DIR
    renders.mkdir(parents=True, exist_ok=True)
    jobs = verify_jobs(design, xml)
    runs = [j.run for j in jobs]
    grasp_at = next((i for i, j in enumerate(jobs) if (j.label, j.variant) == GRASP), None)
    drawn = None
    if forked_renders_safe():
        grasp_run = None if grasp_at is None else runs.pop(grasp_at)
        outputs = run_jobs([partial(_pictures, design, xml, renders, grasp_run), *runs], workers)
        grasp_figures, drawn = outputs.pop(0)
        if grasp_at is not None:
            outputs.insert(grasp_at, grasp_figures)
    else:
        outputs = run_jobs(runs, workers)
    result = verify_result(design, xml, jobs, outputs)
    write_verify_json(result, out)
    if drawn is None or None in drawn:
        names, how = render_all(design, xml, renders, grasp=_grasp_pose(result.runs.get("circle60", {}).get("mujoco")),
                                log=log)
    else:
        names, how = drawn, "mujoco"
    data = {**result.to_json(), "renderer": how}
    return data, ["verify.json", *(f"{RENDER_DIR}/{n}" for n in names)]


def _grasp_pose(figures) -> tuple[str, tuple[float, float]] | None:
    """(object, pose in rad) of the grasp picture from its run's figures (None: no such run)."""
    return None if figures is None else (GRASP_OBJECT, tuple(math.radians(v) for v in figures.peak_pose_deg))


def _pictures(design: Design, xml: Path, renders: Path, grasp_run) -> tuple:
    """The grasp's ramp (``grasp_run``, None for none), then every picture one after the other:
    (the ramp's figures, the pictures' names in render order, None where one could not be
    drawn)."""
    grasp = None if grasp_run is None else grasp_run()
    static = [try_shot(shot) for shot in mujoco_shots(design, xml, renders)]
    pose = _grasp_pose(grasp)
    if pose is None or None in static:  # no grasp run, or no OpenGL here: render_all takes over
        return grasp, static
    return grasp, [*static[:2], try_shot(grasp_shot(design, xml, renders, pose)), *static[2:]]
