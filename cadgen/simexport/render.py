"""Product pictures from MuJoCo's offscreen renderer (real depth buffer, lights and shadows): the
assembly open, closed and grasping a cylinder, and each printed part. Where no OpenGL context can
be made (no EGL/OSMesa), the matplotlib renderer of :mod:`cadgen.geometry.render` draws them
instead and :func:`render_all` says so in one line.

Needs, on Debian: libegl1, libegl-mesa0, libgl1-mesa-dri (EGL, software rasterizer), or
libosmesa6 with MUJOCO_GL=osmesa.
"""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

from .. import figures, memory
from ..design import Design
from ..geometry.assembly import closed_pose, open_pose, placed
from ..parts import assemble
from ..geometry.export import lay_flat
from ..geometry.render import render_assembly, render_part
from .files import MESH_DIR
from .verify import load_model

WIDTH_PX, HEIGHT_PX = 1000, 750
SKY = '<texture type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.75 0.82 0.9" width="256" height="256"/>'
PART_COLOURS = {"palm": (0.35, 0.55, 0.85), "proximal_link": (0.95, 0.6, 0.25), "distal_link": (0.45, 0.75, 0.4)}


def _colour(model: mujoco.MjModel) -> None:
    """Each printed part's mesh in its colour (the same as the matplotlib renders)."""
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.mesh(model.geom_dataid[g]).name
            if mesh in PART_COLOURS:
                model.geom_rgba[g, :3] = PART_COLOURS[mesh]


_GL_HERE: list[bool] = []  # non-empty once this process has made an OpenGL context


def forked_renders_safe() -> bool:
    """May a process forked from this one render? Not once this one has made an OpenGL
    context: the software rasterizer's threads do not survive a fork, and a child that renders
    then waits for them forever. So render in workers only while this process never has."""
    return not _GL_HERE


def _render(model: mujoco.MjModel, data: mujoco.MjData, path: Path, *, lookat, distance: float,
            azimuth: float, elevation: float) -> None:
    _GL_HERE.append(True)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    with mujoco.Renderer(model, HEIGHT_PX, WIDTH_PX) as r:
        r.update_scene(data, camera=cam)
        # The pixels as they are (RGB; plt.imsave made them RGBA), encoded at the figures' zlib
        # level: the same picture at half the encoding time.
        figures.write_png(r.render(), path)
    memory.release()  # the GL context's buffers (~40 MB) before the next picture's


def _pose(model: mujoco.MjModel, data: mujoco.MjData, theta) -> None:
    for side in ("right", "left"):
        data.qpos[model.joint(f"{side}_j1").qposadr[0]] = theta[0]
        data.qpos[model.joint(f"{side}_j2").qposadr[0]] = theta[1]
    mujoco.mj_forward(model, data)


def _assembly_shot(design: Design, xml: Path, out: Path, name: str, obj: str | None, theta) -> str:
    L = design.dimensions
    span = L.palm_length_mm + 2 * (L.proximal_length_mm + L.distal_length_mm)
    model = load_model(xml, obj, design)
    _colour(model)
    # The offscreen buffer of the picture's own size: gripper.xml asks for a larger one (for
    # users' renders), which costs this renderer some 65 MB more and draws the same pixels.
    model.vis.global_.offwidth, model.vis.global_.offheight = WIDTH_PX, HEIGHT_PX
    data = mujoco.MjData(model)
    _pose(model, data, theta)
    palm = data.body("palm")
    centre = palm.xpos + palm.xmat.reshape(3, 3) @ np.array([0.0, 0.35 * L.proximal_length_mm, 0.0]) * 1e-3
    _render(model, data, out / f"{name}.png", lookat=centre, distance=0.95 * span * 1e-3,
            azimuth=65.0, elevation=-18.0)
    return f"{name}.png"


def _part_shot(xml: Path, out: Path, part: str) -> str:
    stl = (xml.parent / MESH_DIR / f"{part}.stl").resolve()
    rgb = " ".join(f"{c:g}" for c in PART_COLOURS[part])
    text = (f'<mujoco><compiler angle="radian"/><visual><global offwidth="{WIDTH_PX}" offheight="{HEIGHT_PX}"/>'
            f'<quality shadowsize="2048"/></visual><asset><mesh name="m" file="{stl}" scale="0.001 0.001 0.001"/>'
            f'{SKY}</asset><worldbody><light pos="0.1 -0.2 0.4" dir="-0.25 0.5 -0.8" diffuse="0.8 0.8 0.8"/>'
            f'<light pos="-0.2 0.1 0.3" dir="0.5 -0.2 -0.6" diffuse="0.3 0.3 0.3" castshadow="false"/>'
            f'<geom type="mesh" mesh="m" rgba="{rgb} 1"/></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    _render(model, data, out / f"{part}.png", lookat=model.geom_pos[0], distance=3.5 * model.geom_rbound[0],
            azimuth=-60.0, elevation=-35.0)
    return f"{part}.png"


def grasp_shot(design: Design, xml: Path, out: Path, grasp: tuple[str, tuple[float, float]]) -> Callable[[], str]:
    """The assembly grasping ``grasp`` = (object spec, pose in rad), as a job."""
    return partial(_assembly_shot, design, xml, out, f"assembly_grasp_{grasp[0].replace(':', '')}", grasp[0],
                   grasp[1])


def mujoco_shots(design: Design, xml: Path, out: Path) -> list[Callable[[], str]]:
    """The pictures that do not depend on a grasp (assembly open and closed, each part), as
    independent jobs; each writes one PNG into ``out`` and returns its name."""
    return [partial(_assembly_shot, design, xml, out, "assembly_open", None, open_pose(design.model)),
            partial(_assembly_shot, design, xml, out, "assembly_closed", None, closed_pose(design)),
            *(partial(_part_shot, xml, out, part) for part in ("palm", "proximal_link", "distal_link"))]


def mujoco_renders(design: Design, xml: Path, out: Path, grasp: tuple[str, tuple[float, float]] | None) -> list[str]:
    """PNGs into ``out`` (render/ of the output folder) with MuJoCo; returns their names."""
    shots = mujoco_shots(design, xml, out)
    if grasp is not None:
        shots.insert(2, grasp_shot(design, xml, out, grasp))
    return [shot() for shot in shots]


NO_GL_ERRORS = (mujoco.FatalError, RuntimeError, AttributeError, ImportError)


def try_shot(shot: Callable[[], str]) -> str | None:
    """Run one render job; None (instead of an exception that may not cross a process boundary)
    where no OpenGL context can be made."""
    try:
        return shot()
    except NO_GL_ERRORS:
        return None


def fallback_renders(design: Design, out: Path, grasp) -> list[str]:
    """Today's matplotlib renders (no GL): the assembly open and closed, and each part."""
    assembly = assemble(design, with_drive=False)
    files = []
    for label, pose in (("open", open_pose(design.model)), ("closed", closed_pose(design))):
        render_assembly(placed(design, assembly, *pose), f"{design.name}: {label} pose (theta1 = "
                        f"{math.degrees(pose[0]):.0f} deg)", out / f"assembly_{label}.png")
        files.append(f"assembly_{label}.png")
    for p in assembly.printed:
        render_part(lay_flat(p.solid), p.name, out / f"{p.name}.png")
        files.append(f"{p.name}.png")
    return files


def render_all(design: Design, xml: Path, out: Path, *, grasp=None, log=print) -> tuple[list[str], str]:
    """Renders into ``out``; returns (file names, "mujoco" or "matplotlib")."""
    out.mkdir(parents=True, exist_ok=True)
    try:
        return mujoco_renders(design, xml, out, grasp), "mujoco"
    except NO_GL_ERRORS as exc:
        log(f"renders: no OpenGL context for MuJoCo ({type(exc).__name__}: {exc}); drawn with matplotlib instead")
        return fallback_renders(design, out, grasp), "matplotlib"
