"""Files a user prints and inspects: canonical binary STLs laid flat, a 3MF build plate, the
assembled gripper at the open pose (STL), the assembly at the open and closed poses as glTF
binaries (``assembly_open.glb``, ``assembly_closed.glb``, for the report's 3D view and any glTF
viewer), and PNG renders. Everything is gated first (:func:`gate`), written to a staging folder
and then moved into place (:mod:`cadgen.outdir`).
"""

from __future__ import annotations

import io
import json
import math
import struct
import zipfile
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np
import trimesh
from manifold3d import Manifold

from .. import atomic, outdir
from ..design import Design
from ..errors import CadgenError, StageError
from ..kinetics.travel import open_pose
from ..parallel import run_jobs
from .asbuilt import as_built, check_arms
from .assembly import Assembly, bodies_with_mandrels, closed_pose, placed
from .assembly_check import (check_fingers, check_insertions, check_legs, check_nut_and_heads, check_shoulders,
                             check_tendons, insertions, measured_fits)
from .drive_check import check_drive
from .channels import check_channel_walls, check_exit_posts, check_palm_flexor_layout
from .constraint_line import check_constraint_line
from .constraint_path import check_constraint, constraint_coupling
from .exploded import render_exploded_finger, render_joint
from .exploded_drive import render_exploded_drive
from .filecheck import check_written, clean
from .gltf import GltfMesh, glb_bytes
from .orient import choose, oriented, placement
from .parts import constraint_channel_ends, constraint_grooves, geometry
from .render import COLOURS, METAL, render_assembly, render_part
from .slicer import slice_build
from .validate import check_interference, check_joint_walls, check_mandrel_keys, check_mandrels_seated, check_solid

#: Build plate (mm) and the gap kept between parts on it.
BED_MM = 200.0
PLATE_GAP_MM = 5.0
_STL_HEADER = b"cadgen binary STL, units mm".ljust(80, b" ")
_ZIP_DATE = (2000, 1, 1, 0, 0, 0)


class Gate:
    """The validity gate: solid checks, walls and interference; a summary of what was measured.

    Building it runs the solids' own checks; the checks after them are independent jobs
    (:attr:`jobs`, for :func:`cadgen.parallel.run_jobs`, each returning its result or the
    user-facing error it raised), the longest first (RUN_ORDER: a free worker takes the next, so
    no worker is left with a long one at the end), and :meth:`summary` of their outcomes raises
    the first failing one in the checks' own order, as if they had run one after the other."""

    #: The checks (by their place in the list below) in the order the jobs run: the assembly
    #: check (~0.85 s CPU on the pipeline's design), as built (0.55), the constraint line (0.45),
    #: interference (0.37), channel walls (0.17), then the small ones.
    RUN_ORDER = (8, 6, 7, 5, 2, 1, 0, 3, 4)

    def __init__(self, design: Design, assembly: Assembly):
        check_palm_flexor_layout(design, assembly.hardware)
        self.solids = {p.name: p.solid for p in assembly.printed}
        self.meshes = meshes = {name: check_solid(name, s) for name, s in self.solids.items()}
        hw = assembly.hardware
        bodies = bodies_with_mandrels(design, assembly)
        checks = [partial(_outcome, check_exit_posts, design, hw, meshes),
                  partial(_outcome, check_joint_walls, design, hw, meshes),
                  partial(_outcome, check_channel_walls, design, hw, meshes),
                  partial(_outcome, check_mandrels_seated, design, self.solids),
                  partial(_outcome, check_mandrel_keys, design, hw),
                  partial(_outcome, check_interference, design, hw, bodies),
                  partial(_outcome, _as_built_checked, design, assembly),
                  partial(_outcome, _constraint_checked, design, hw, meshes),
                  partial(_outcome, assembly_check, design, assembly, self.solids, meshes)]
        self.jobs = [checks[i] for i in self.RUN_ORDER]

    def summary(self, outcomes: list) -> dict:
        """What the checks measured (``outcomes``: the jobs' results, in :attr:`jobs` order)."""
        by_check = [None] * len(outcomes)
        for i, outcome in zip(self.RUN_ORDER, outcomes):
            by_check[i] = outcome
        outcomes = by_check
        for outcome in outcomes:
            if isinstance(outcome, CadgenError):
                raise outcome
        *_walls, fitted, keys, worst, tendon, constraint, checked = outcomes
        return {"constraint": constraint,
                "parts": {n: {"volume_mm3": round(s.volume(), 3), "triangles": len(self.meshes[n].faces)}
                          for n, s in self.solids.items()},
                "max_neighbour_overlap_mm3": round(worst, 6), "mandrels_in_pockets_overlap_mm3": fitted,
                "mandrel_key_walls_mm": keys, "tendon": tendon, "assembly_check": checked}


def gate(design: Design, assembly: Assembly, *, workers: int | None = None) -> dict:
    """The validity gate (:class:`Gate`), its checks on ``workers`` processes; the summary."""
    checks = Gate(design, assembly)
    return checks.summary(run_jobs(checks.jobs, workers))


def _outcome(check, *args):
    """A check's result, or the user-facing error it raised (returned, to be raised in order)."""
    try:
        return check(*args)
    except CadgenError as exc:
        return exc


def _as_built_checked(design: Design, assembly: Assembly) -> dict:
    tendon = as_built(design, assembly)
    check_arms(design, tendon)
    return tendon


def _constraint_checked(design: Design, hw, meshes: dict) -> dict:
    """The routed constraint tendon's coupling (:mod:`cadgen.geometry.constraint_path`), gated on
    fabrication.max_constraint_error_deg, and its line checked against the meshes
    (:mod:`cadgen.geometry.constraint_line`)."""
    geo = geometry(design, hw)
    doc = constraint_coupling(design, constraint_channel_ends(design, geo), constraint_grooves(design, geo))
    check_constraint(design, doc)
    return {**doc, "limit_deg": design.fabrication.max_constraint_error_deg,
            "line_check": check_constraint_line(design, geo, meshes)}


def assembly_check(design: Design, assembly: Assembly, solids: dict, meshes: dict) -> dict:
    """The gate's assembly check (:mod:`cadgen.geometry.assembly_check`): insertion paths, legs
    seated at the assembled angle, shoulders, nut on its axis, head flush, left vs right finger
    over the reachable range; the drive under the palm (motor path, spool on the horn, case holes,
    flexor run-out to the drum); and the fits measured on the meshes."""
    hw = assembly.hardware
    paths = insertions(design, hw, solids)
    sweep = check_insertions(paths)
    legs = check_legs(design, hw, meshes)
    check_shoulders(design, hw, meshes)
    screws = check_nut_and_heads(design, hw, meshes)
    tendons = check_tendons(design, hw, meshes)
    fingers = check_fingers(design, assembly)
    drive = check_drive(design, assembly.drive, solids["palm"])
    return {"drive": drive, "insertions": [p.to_json() for p in paths], "max_insertion_overlap_mm3": round(sweep, 6),
            "legs": legs, **screws, "tendon_channels_threaded": tendons, "fingers": fingers, "fits": measured_fits(design, hw, solids)}


# --------------------------------------------------------------------------------------------
# Meshes


def mesh_arrays(solid: Manifold) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) float64 mm, faces (F, 3) int) of a solid."""
    m = solid.to_mesh()
    return np.asarray(m.vert_properties, dtype=float)[:, :3], np.asarray(m.tri_verts, dtype=np.int64)


def lay_flat(solid: Manifold) -> Manifold:
    """The solid in its print orientation (:func:`cadgen.geometry.orient.choose`: a flat face on
    the bed, support-free where possible), centred on the origin in x and y, float32-clean."""
    return clean(oriented(solid, choose(solid)))


def _before(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Row-wise: does point p come before point q in (x, y, z) order (as tuples compare)?"""
    return (p[:, 0] < q[:, 0]) | ((p[:, 0] == q[:, 0]) & ((p[:, 1] < q[:, 1]) | ((p[:, 1] == q[:, 1]) & (p[:, 2] < q[:, 2]))))


def _smallest_vertex(tris: np.ndarray) -> np.ndarray:
    """Per triangle (F, 3, 3), the index of its smallest vertex in (x, y, z) order, the first of
    equal ones (``min(range(3), key=lambda i: tuple(t[i]))``, for all triangles at once)."""
    best = np.where(_before(tris[:, 1], tris[:, 0]), 1, 0)
    smallest = tris[np.arange(len(tris)), best]
    return np.where(_before(tris[:, 2], smallest), 2, best)


def stl_bytes(meshes) -> bytes:
    """Canonical binary STL of one or more (vertices, faces): float32 coordinates, every
    triangle started at its smallest vertex (winding kept), triangles sorted; so identical
    geometry gives identical bytes whatever order the mesher emitted."""
    tris = np.concatenate([np.asarray(v, float)[np.asarray(fc)] for v, fc in meshes]).astype(np.float32)
    keys = tris.reshape(len(tris), 3, 3)
    first = _smallest_vertex(keys)
    order = (np.arange(3)[None, :] + first[:, None]) % 3
    tris = np.take_along_axis(keys, order[:, :, None], axis=1)
    flat = tris.reshape(len(tris), 9)
    idx = np.lexsort(flat.T[::-1])
    tris = tris[idx]
    t64 = tris.astype(np.float64)
    n = np.cross(t64[:, 1] - t64[:, 0], t64[:, 2] - t64[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(norm > 0, n / np.where(norm > 0, norm, 1.0), 0.0).astype(np.float32)
    rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = n, tris
    return _STL_HEADER + struct.pack("<I", len(tris)) + rec.tobytes()


# --------------------------------------------------------------------------------------------
# Build plate (3MF)


def arrange(footprints: list[tuple[str, float, float]]) -> dict[str, tuple[float, float]]:
    """Shelf packing of (name, size x, size y) on the BED_MM square bed: lower-left corners (mm).

    Parts go left to right in rows, tallest first; a part that does not fit raises StageError."""
    order = sorted(footprints, key=lambda t: (-t[2], -t[1], t[0]))
    pos, x, y, row_h = {}, PLATE_GAP_MM, PLATE_GAP_MM, 0.0
    for name, sx, sy in order:
        if x + sx > BED_MM - PLATE_GAP_MM:
            x, y, row_h = PLATE_GAP_MM, y + row_h + PLATE_GAP_MM, 0.0
        if x + sx > BED_MM - PLATE_GAP_MM or y + sy > BED_MM - PLATE_GAP_MM:
            raise StageError("build", f"plate: {name} ({sx:.1f} x {sy:.1f} mm) does not fit on the"
                                      f" {BED_MM:g} x {BED_MM:g} mm bed with the other parts")
        pos[name] = (x, y)
        x, row_h = x + sx + PLATE_GAP_MM, max(row_h, sy)
    return pos


def plate_objects(flat: dict[str, Manifold], quantities: dict[str, int]) -> list[tuple[str, Manifold]]:
    """Every printed copy laid flat and moved to its place on the bed."""
    copies = []
    for name, solid in flat.items():
        for k in range(quantities[name]):
            copies.append((f"{name}_{k + 1}" if quantities[name] > 1 else name, solid))
    boxes = {n: s.bounding_box() for n, s in copies}
    pos = arrange([(n, b[3] - b[0], b[4] - b[1]) for n, b in boxes.items()])
    return [(n, s.translate((pos[n][0] - boxes[n][0], pos[n][1] - boxes[n][1], 0.0))) for n, s in copies]


def threemf_bytes(objects: list[tuple[str, Manifold]]) -> bytes:
    """A minimal 3MF package (core spec: one mesh object per part, all on the build plate, mm)."""
    parts = []
    for i, (name, solid) in enumerate(objects, start=1):
        v, fc = mesh_arrays(solid)
        v = v.astype(np.float32)  # the values the STLs hold too (the solids are float32-clean)
        verts = "".join(f'<vertex x="{x!r}" y="{y!r}" z="{z!r}"/>' for x, y, z in v.tolist())
        tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in fc)
        parts.append((i, name, f'<object id="{i}" name="{name}" type="model"><mesh><vertices>{verts}'
                               f'</vertices><triangles>{tris}</triangles></mesh></object>'))
    model = ('<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US"'
             ' xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02"><resources>'
             + "".join(p[2] for p in parts) + "</resources><build>"
             + "".join(f'<item objectid="{i}"/>' for i, _, _ in parts) + "</build></model>")
    types = ('<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.openxmlformats.org/'
             'package/2006/content-types"><Default Extension="rels" ContentType="application/'
             'vnd.openxmlformats-package.relationships+xml"/><Default Extension="model" ContentType='
             '"application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>')
    rels = ('<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://schemas.openxmlformats.org/'
            'package/2006/relationships"><Relationship Target="/3D/3dmodel.model" Id="rel0" Type='
            '"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>')
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in (("[Content_Types].xml", types), ("_rels/.rels", rels), ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, text.encode("utf-8"))
    return buf.getvalue()


# --------------------------------------------------------------------------------------------
# The build folder


def assembly_glb(solids: list[tuple[str, Manifold]]) -> bytes:
    """The GLB of placed parts (:func:`placed`), coloured as in the renders (hardware metal)."""
    meshes = []
    for name, solid in solids:
        kind = name.removeprefix("right_").removeprefix("left_")
        vertices, faces = mesh_arrays(solid)
        meshes.append(GltfMesh(name, vertices, faces, COLOURS.get(kind, METAL)))
    return glb_bytes(meshes)


#: The top-level names `cadgen build` writes in its folder (checked before any work).
BUILD_CLAIMS = ("stl", "render", "plate.3mf", "assembly.stl", "assembly_open.glb", "assembly_closed.glb",
                "build.json")


def write_build(design: Design, assembly: Assembly, out_dir: str | Path, *, renders: bool = True,
                slice_parts: bool = False, unbuildable: list[str] | tuple[str, ...] = (),
                force: bool = False) -> dict:
    """Gate ``assembly`` (built for ``design``), then write ``out_dir``: stl/<part>.stl, plate.3mf,
    assembly.stl (open pose), assembly_open.glb and assembly_closed.glb, render/*.png and
    build.json; with ``slice_parts`` the STLs and the plate are sliced
    (:mod:`cadgen.geometry.slicer`) and the estimates go into build.json. Only the files a
    previous build wrote there are replaced (stale ones vanish); see :mod:`cadgen.outdir` for
    what else is refused. ``unbuildable``: the reasons a user chose to build anyway
    (:func:`cadgen.parts.buildable.require_buildable`), kept in build.json."""
    with outdir.open_out_dir(out_dir, command="build", claims=BUILD_CLAIMS, force=force) as out:
        summary = gate(design, assembly)
        return write_build_files(design, assembly, out.staging, summary, renders=renders,
                                 unbuildable=unbuildable, slice_parts=slice_parts)


def render_jobs(design: Design, assembly: Assembly, folder: Path) -> dict[str, Callable[[], None]]:
    """The build's PNGs as independent jobs, by file (relative to ``folder``, whose render/
    sub-folder this creates): each part in its print orientation, the exploded finger, each joint,
    the assembly open and closed."""
    (Path(folder) / "render").mkdir(exist_ok=True)
    out = Path(folder) / "render"
    jobs: dict[str, Callable[[], None]] = {}
    for p in assembly.printed:
        jobs[f"render/{p.name}.png"] = partial(_render_flat_part, p.solid, p.name, out / f"{p.name}.png")
    jobs["render/exploded_finger.png"] = partial(render_exploded_finger, design, assembly, out / "exploded_finger.png")
    if assembly.drive is not None:
        jobs["render/exploded_drive.png"] = partial(render_exploded_drive, design, assembly, out / "exploded_drive.png")
    for joint in ("proximal", "distal"):
        jobs[f"render/joint_{joint}.png"] = partial(render_joint, design, assembly, joint, out / f"joint_{joint}.png")
    for label, pose in (("open", open_pose(design.model)), ("closed", closed_pose(design))):
        title = (f"{design.name}: {label} pose (theta1 = {math.degrees(pose[0]):.0f} deg, "
                 f"theta2 = {math.degrees(pose[1]):.0f} deg)")
        jobs[f"render/assembly_{label}.png"] = partial(_render_placed, design, assembly, pose, title,
                                                       out / f"assembly_{label}.png")
    return jobs


def _render_flat_part(solid: Manifold, name: str, path: Path) -> None:
    render_part(lay_flat(solid), name, path)


def _render_placed(design: Design, assembly: Assembly, pose, title: str, path: Path) -> None:
    render_assembly(placed(design, assembly, *pose, with_drive=True), title, path)


def write_printables(design: Design, assembly: Assembly, folder: Path) -> dict:
    """The printable and viewable files of ``assembly`` in the fresh folder ``folder``: every part
    laid in its print orientation (:mod:`cadgen.geometry.orient`) and cleaned for float32 as
    stl/<part>.stl (and the tuning kit's mandrels), plate.3mf, assembly.stl and the two GLBs;
    every printable file read back and checked as written (:mod:`cadgen.geometry.filecheck`).
    Returns build.json's ``files``, ``files_checked`` and ``orientation``. Needs no gate result:
    the build runs it beside the gate's checks."""
    tmp = Path(folder)
    (tmp / "stl").mkdir()
    orientation = {p.name: choose(p.solid) for p in assembly.printed}
    flat = {p.name: clean(oriented(p.solid, orientation[p.name])) for p in assembly.printed}
    for name, solid in flat.items():
        atomic.write_bytes(tmp / "stl" / f"{name}.stl", stl_bytes([mesh_arrays(solid)]))
    # The tuning kit's mandrels, each in its part's print orientation (they are the same shape).
    kit_files = []
    for entry in assembly.kit:
        if entry.solid is not None:
            (tmp / "stl" / "kit").mkdir(exist_ok=True)
            atomic.write_bytes(tmp / entry.stl, stl_bytes([mesh_arrays(clean(oriented(entry.solid,
                                                                                       orientation[entry.part])))]))
            kit_files.append(entry.stl)
    plate = [(n, clean(s)) for n, s in plate_objects(flat, {p.name: p.quantity for p in assembly.printed})]
    atomic.write_bytes(tmp / "plate.3mf", threemf_bytes(plate))
    th_open, th_closed = open_pose(design.model), closed_pose(design)
    at_open = placed(design, assembly, *th_open, with_drive=True)
    atomic.write_bytes(tmp / "assembly.stl", stl_bytes([mesh_arrays(clean(s)) for _, s in at_open]))
    files = ["stl/" + f"{n}.stl" for n in flat] + kit_files + ["plate.3mf", "assembly.stl"]
    # Read every printable file back: what a user gets must pass, not only the solids.
    checked = check_written(tmp, [f for f in files if f.endswith(".stl")], "plate.3mf",
                            one_body={"assembly.stl": False})
    for label, pose in (("open", th_open), ("closed", th_closed)):
        atomic.write_bytes(tmp / f"assembly_{label}.glb", assembly_glb(placed(design, assembly, *pose, with_drive=True)))
        files.append(f"assembly_{label}.glb")
    solids = {p.name: p.solid for p in assembly.printed}
    print_info = {n: {**o.to_json(), "stl": f"stl/{n}.stl",
                      "translation_mm": [round(float(v), 9) for v in placement(solids[n], o)]}
                  for n, o in orientation.items()}
    return {"files": files, "files_checked": checked, "orientation": print_info}


def write_build_files(design: Design, assembly: Assembly, folder: Path, summary: dict, *,
                      renders: bool | list[str] = True, unbuildable: list[str] | tuple[str, ...] = (),
                      slice_parts: bool = False, printables: dict | None = None) -> dict:
    """Write the build files of a gated ``assembly`` (``summary`` from :func:`gate`) into the
    fresh folder ``folder``; return build.json's content. ``printables``: what
    :func:`write_printables` returned when it already ran (else it runs here). ``renders``: True
    to draw the PNGs (:func:`render_jobs`), False for none, or the files of renders already drawn."""
    summary = {**summary, "unbuildable": list(unbuildable)}
    tmp = Path(folder)
    printed = printables if printables is not None else write_printables(design, assembly, tmp)
    files = list(printed["files"])
    if renders is True:
        jobs = render_jobs(design, assembly, tmp)
        run_jobs(list(jobs.values()))
        renders = list(jobs)
    files += list(renders or [])
    print_info = printed["orientation"]
    sliced = slice_build(tmp, print_info) if slice_parts else None
    summary = {"design": design.name, **summary, "files": files, "files_checked": printed["files_checked"],
               "orientation": print_info, **({"slicing": sliced} if sliced is not None else {}),
               "mandrel_kit": [e.to_json() for e in assembly.kit],
               "vitamins": [[v.kind, v.part_id, v.quantity, v.length_mm, v.note] for v in assembly.vitamins]}
    atomic.write_text(tmp / "build.json", json.dumps(summary, indent=1, sort_keys=True) + "\n")
    return summary
