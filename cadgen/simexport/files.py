"""Write the simulator files of a design: gripper.xml, gripper.urdf and the meshes they reference
(meshes/<part>.stl, canonical binary STL in each part's own frame, mm; the XML scales them)."""

from __future__ import annotations

from pathlib import Path

from ..design import Design
from ..geometry.assembly import Assembly
from ..outdir import open_out_dir
from ..parts import assemble
from ..geometry.export import stl_bytes
from .bodies import SimGripper, sim_gripper
from .mjcf import mjcf_text
from .urdf import urdf_text

MESH_DIR = "meshes"
SIM_FILES = ("gripper.xml", "gripper.urdf", *(f"{MESH_DIR}/{p}.stl" for p in ("palm", "proximal_link", "distal_link")))


def write_sim_files(design: Design, folder: Path, *, assembly: Assembly | None = None) -> tuple[SimGripper, list[str]]:
    """Write SIM_FILES into ``folder`` (which must exist); returns the description and the files
    written (relative to ``folder``)."""
    sim = sim_gripper(design, assembly or assemble(design, with_drive=False))
    (folder / MESH_DIR).mkdir(exist_ok=True)
    for part, (v, f) in sim.meshes.items():
        (folder / MESH_DIR / f"{part}.stl").write_bytes(stl_bytes([(v, f)]))
    f_envel = design.model.f_envel_n
    (folder / "gripper.xml").write_text(mjcf_text(sim, f_envel_n=f_envel, mesh_dir=MESH_DIR))
    (folder / "gripper.urdf").write_text(urdf_text(sim, f_envel_n=f_envel, mesh_dir=MESH_DIR))
    return sim, list(SIM_FILES)


#: The top-level names `cadgen export` writes in its folder (checked before any work).
EXPORT_CLAIMS = ("gripper.xml", "gripper.urdf", "meshes")


def export_folder(design: Design, out_dir: str | Path, *, force: bool = False) -> list[str]:
    """``cadgen export``: the simulator files in ``out_dir``, written to a staging folder and moved
    into place at the end (nothing half-written); only the files a previous export wrote there are
    replaced, and a folder holding anything else is refused unless ``force`` (:mod:`cadgen.outdir`)."""
    with open_out_dir(out_dir, command="export", claims=EXPORT_CLAIMS, force=force) as out:
        _sim, files = write_sim_files(design, out.staging)
    return files
