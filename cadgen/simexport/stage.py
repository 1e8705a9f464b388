"""The verify stage as the pipeline runs it: MuJoCo's check of the built gripper and its
pictures, from the build stage's gripper.xml in the output folder."""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path

from ..design import Design
from ..parallel import Background, run_jobs
from .render import forked_renders_safe, grasp_shot, mujoco_shots, render_all, try_shot
from .verify import verify_jobs, verify_result, write_verify_json

RENDER_DIR = "render/mujoco"


def verify_stage(design: Design, out: Path, *, log=print, workers: int | None = None) -> tuple[dict, list[str]]:
    """Run the check on ``out``/gripper.xml, write ``out``/verify.json and the MuJoCo renders
    (assembly open, closed, grasping the 60 mm cylinder at the MuJoCo run's peak pose, each
    part) into ``out``/render/mujoco/; returns (JSON data, files relative to ``out``).

    The force ramps and the pictures that do not need the grasp pose (one job) run together on
    the workers; the grasp picture follows, in a forked process as well. Once this process has rendered itself, every picture is
    drawn here (:func:`forked_renders_safe`). Where MuJoCo cannot render, :func:`render_all`
    draws with matplotlib and says so."""
    xml = out / "gripper.xml"
    renders = out / RENDER_DIR
    renders.mkdir(parents=True, exist_ok=True)
    jobs = verify_jobs(design, xml)
    shots = partial(_draw_all, mujoco_shots(design, xml, renders))
    in_workers = forked_renders_safe()
    # The pictures are one job (first: it is the longest), so that only one process renders at
    # a time: each renderer holds some 270 MB.
    outputs = run_jobs(([shots] if in_workers else []) + [j.run for j in jobs], workers)
    static = outputs.pop(0) if in_workers else shots()
    result = verify_result(design, xml, jobs, outputs)
    write_verify_json(result, out)
    grasp = result.runs.get("circle60", {}).get("mujoco")
    pose = None if grasp is None else ("circle:60", tuple(math.radians(v) for v in grasp.peak_pose_deg))
    grasp_name = None
    if pose is not None and None not in static:
        # In a forked process too, so that this one stays free of OpenGL (see forked_renders_safe).
        with Background([partial(try_shot, grasp_shot(design, xml, renders, pose))],
                        workers if in_workers else 1) as drawing:
            grasp_name = drawing.results()[0]
    if None in static or (pose is not None and grasp_name is None):
        names, how = render_all(design, xml, renders, grasp=pose, log=log)
    else:
        names, how = [*static[:2], *([grasp_name] if grasp_name else []), *static[2:]], "mujoco"
    data = {**result.to_json(), "renderer": how}
    return data, ["verify.json", *(f"{RENDER_DIR}/{n}" for n in names)]


def _draw_all(shots) -> list:
    """The pictures one after the other: their names, None where one could not be drawn."""
    return [try_shot(shot) for shot in shots]
