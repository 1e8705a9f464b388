"""Printable files as written: clean meshes before writing, and read every file back to check it.

STL stores float32 coordinates (and the 3MF plate is written with float32 values), so a triangle
that is a thin sliver in float64 can collapse to zero area in the file, leaving edges shared by
four or more faces. :func:`clean` moves every vertex to its float32 value and lets manifold
collapse what became degenerate (repeated until nothing is left). The checks read the bytes back:
every edge shared by exactly two faces with opposite directions (closed, consistently wound), one
connected body per part, positive volume and no triangle of zero area.
"""

from __future__ import annotations

import io
import re
import zipfile
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from manifold3d import Error, Manifold, Mesh

from ..errors import StageError

#: Rounds of float32 snapping and collapsing tried by :func:`clean`.
CLEAN_ROUNDS = 5


def _zero_area_f32(vertices: np.ndarray, faces: np.ndarray) -> int:
    v = np.asarray(vertices, dtype=np.float32).astype(np.float64)
    t = v[faces]
    return int(np.count_nonzero(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1) == 0.0))


def _merge_coincident(solid: Manifold) -> Manifold:
    """The solid rebuilt with bit-identical vertices merged and the triangles that collapse to an
    edge dropped (a zero-length edge collapsed); unchanged if that is not a valid manifold."""
    m = solid.to_mesh()
    v = np.asarray(m.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(m.tri_verts, dtype=np.int64)
    uniq, inv = np.unique(v, axis=0, return_inverse=True)
    f = inv.reshape(-1)[f]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    rebuilt = Manifold(Mesh(vert_properties=uniq.astype(np.float32), tri_verts=f[keep].astype(np.uint32)))
    return rebuilt if rebuilt.status() == Error.NoError and not rebuilt.is_empty() else solid


def clean(solid: Manifold) -> Manifold:
    """``solid`` with float32 vertex positions and no triangle of zero area at float32."""
    out = solid
    for k in range(CLEAN_ROUNDS):
        m = out.to_mesh()
        if _zero_area_f32(np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts)) == 0 and \
                np.array_equal(np.asarray(m.vert_properties)[:, :3],
                               np.asarray(m.vert_properties)[:, :3].astype(np.float32).astype(np.float64)):
            return out
        # collapse what float32 made degenerate; widen the tolerance if a sliver survives, and
        # merge vertices that float32 made coincident
        out = out.warp_batch(lambda v: np.asarray(v, dtype=np.float32).astype(np.float64)).simplify(1e-6 * 10 ** k)
        if k >= 1:
            out = _merge_coincident(out)
    return out


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) float64 of the float32 values, faces (F, 3)) of a binary STL, vertices
    merged where bit-identical."""
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    rec = np.frombuffer(data[84:84 + 50 * n], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    tri = rec["v"].reshape(-1, 3)
    verts, inv = np.unique(tri, axis=0, return_inverse=True)
    return verts.astype(np.float64), inv.reshape(-1, 3)


def read_3mf(data: bytes) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, vertices, faces) of every mesh object of a 3MF package."""
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        model = z.read("3D/3dmodel.model").decode("utf-8")
    out = []
    for obj in re.finditer(r'<object id="(\d+)" name="([^"]*)"[^>]*>(.*?)</object>', model, re.S):
        body = obj.group(3)
        v = np.array([[float(a), float(b), float(c)] for a, b, c in
                      re.findall(r'<vertex x="([^"]+)" y="([^"]+)" z="([^"]+)"/>', body)], dtype=np.float64)
        f = np.array([[int(a), int(b), int(c)] for a, b, c in
                      re.findall(r'<triangle v1="(\d+)" v2="(\d+)" v3="(\d+)"/>', body)], dtype=np.int64)
        out.append((obj.group(2), v, f))
    return out


def mesh_problems(vertices: np.ndarray, faces: np.ndarray, *, one_body: bool = True) -> list[str]:
    """What is wrong with a written mesh (empty list: nothing). ``one_body=False`` (the assembled
    gripper: many parts, some touching, merged into one file) checks only for zero-area
    triangles: touching bodies share edges once their vertices are merged by position."""
    problems = []
    zero = _zero_area_f32(vertices, faces)
    if zero:
        problems.append(f"{zero} triangles of zero area at float32")
    if not one_body:
        return problems
    # Directed edges: closed and consistently wound <=> every directed edge once, with its reverse.
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = e[:, 0] * (len(vertices) + 1) + e[:, 1]
    rev = e[:, 1] * (len(vertices) + 1) + e[:, 0]
    uniq, counts = np.unique(key, return_counts=True)
    if (counts > 1).any():
        problems.append(f"{int((counts > 1).sum())} edges used twice in the same direction (inconsistent"
                        f" winding or more than two faces on an edge)")
    missing = ~np.isin(rev, uniq)
    if missing.any():
        problems.append(f"{int(missing.sum())} edges without a neighbouring face (not watertight)")
    if not problems:
        t = vertices[faces]
        vol = float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)
        if vol <= 0:
            problems.append(f"volume {vol:.3g} mm3 is not positive (faces wound inwards)")
        if one_body:
            bodies = _bodies(faces, len(vertices))
            if bodies != 1:
                problems.append(f"{bodies} separate bodies (expected one)")
    return problems


def _bodies(faces: np.ndarray, n_vertices: int) -> int:
    """Connected components of the faces (sharing vertices)."""
    rows = np.repeat(np.arange(len(faces)), 3)
    g = coo_matrix((np.ones(len(rows)), (rows, faces.ravel())), shape=(len(faces), n_vertices)).tocsr()
    adj = g @ g.T
    return int(connected_components(adj, directed=False)[0])


def check_written(folder, stl_files: list[str], plate: str | None, *, one_body: dict[str, bool]) -> dict:
    """Read back every written STL and the 3MF plate; raise on the first problem; a summary."""
    folder = Path(folder)
    summary = {}
    for rel in stl_files:
        v, f = read_stl((folder / rel).read_bytes())
        problems = mesh_problems(v, f, one_body=one_body.get(rel, True))
        if problems:
            raise StageError("build", f"{rel} as written: {'; '.join(problems)}")
        whole = one_body.get(rel, True)
        summary[rel] = {"triangles": int(len(f)), "watertight_one_body_checked": whole}
    if plate is not None:
        objs = read_3mf((folder / plate).read_bytes())
        for name, v, f in objs:
            problems = mesh_problems(v, f)
            if problems:
                raise StageError("build", f"{plate} as written, object {name}: {'; '.join(problems)}")
        summary[plate] = {"objects": len(objs), "watertight": True}
    return summary
