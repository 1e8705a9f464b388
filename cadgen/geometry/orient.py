"""Print orientation of a part: which flat face goes on the bed (mm, mm^2).

Candidates are the part's planar faces (trimesh facets) that lie on a supporting plane of the part
(nothing of the part beyond them), so the part can actually rest on them. For each candidate the
part is turned so that face points down, and measured:

* bed contact area: the area of all faces in the bed plane;
* overhang area: faces facing down more than 45 deg from vertical (normal z < -cos 45 deg), off
  the bed;
* supports needed: some connected overhang region is wider than BRIDGE_MM in both directions on
  the bed (narrower ones -- the roofs of bores and slots -- are bridged by the slicer).

Among the footprints with at least VIABLE_FRACTION of the largest contact, the chosen orientation
needs no supports if any of them needs none, and then has the largest bed contact (ties: smaller
overhang, then the candidate order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from manifold3d import Manifold

#: Widest overhang a slicer bridges without support (mm).
BRIDGE_MM = 6.0
#: Down-facing faces steeper than this from vertical are overhangs (deg).
OVERHANG_DEG = 45.0
#: Distance from the bed plane within which a face counts as touching the bed (mm).
BED_TOL_MM = 1e-3
#: A face is a candidate footprint only with at least this fraction of the largest footprint's contact.
VIABLE_FRACTION = 0.5
#: Candidates tried, largest facets first.
MAX_CANDIDATES = 12


@dataclass(frozen=True)
class Orientation:
    """A chosen print orientation and what it gives."""

    rotation: tuple[tuple[float, float, float], ...]  # 3x3, part frame -> bed frame (before centring)
    bed_contact_mm2: float
    overhang_mm2: float
    supports_needed: bool

    def to_json(self) -> dict:
        return {"bed_contact_mm2": round(self.bed_contact_mm2, 3), "overhang_mm2": round(self.overhang_mm2, 3),
                "supports_needed": bool(self.supports_needed),
                "rotation": [[round(v, 9) for v in row] for row in self.rotation]}


def rotation_to(n, target) -> np.ndarray:
    """3x3 rotation taking the unit vector n onto the unit vector target (Rodrigues)."""
    n, t = np.asarray(n, float), np.asarray(target, float)
    v, c = np.cross(n, t), float(np.dot(n, t))
    if c < -1.0 + 1e-12:  # opposite: half a turn about any axis normal to n
        axis = np.cross(n, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(n, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def _mesh(solid: Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(vertices=np.asarray(m.vert_properties, dtype=float)[:, :3],
                           faces=np.asarray(m.tri_verts, dtype=np.int64), process=False)


def measure(mesh: trimesh.Trimesh, rot: np.ndarray) -> tuple[float, float, bool]:
    """(bed contact, overhang area, supports needed) of ``mesh`` turned by ``rot`` onto z = 0."""
    return _Arrays(mesh).measure(rot)


class _Arrays:
    """A mesh's vertices, faces and (when first needed) face adjacency as plain arrays, read once:
    every read of a trimesh property re-hashes the mesh to validate its cache (most of the
    orientation's time, over a part's dozen candidates)."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.mesh = mesh
        self.vertices = np.asarray(mesh.vertices).view(np.ndarray)
        self.faces = np.asarray(mesh.faces).view(np.ndarray)
        self._adjacency = None

    @property
    def adjacency(self) -> np.ndarray:
        if self._adjacency is None:
            self._adjacency = np.asarray(self.mesh.face_adjacency).view(np.ndarray)
        return self._adjacency

    def measure(self, rot: np.ndarray) -> tuple[float, float, bool]:
        v = self.vertices @ rot.T
        z0 = float(v[:, 2].min())
        tri = v[self.faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area2 = np.linalg.norm(n, axis=1)
        nz = np.where(area2 > 0, n[:, 2] / np.where(area2 > 0, area2, 1.0), 0.0)
        area = area2 / 2
        on_bed = (np.abs(tri[:, :, 2] - z0) <= BED_TOL_MM).all(axis=1) & (nz < -0.999999)
        over = (nz < -np.cos(np.radians(OVERHANG_DEG))) & ~on_bed
        needed = False
        if over.any():
            idx = np.nonzero(over)[0]
            adj = self.adjacency
            keep = over[adj[:, 0]] & over[adj[:, 1]]
            groups = trimesh.graph.connected_components(adj[keep], nodes=idx, min_len=1)
            for g in groups:
                pts = tri[np.asarray(g)].reshape(-1, 3)[:, :2]
                if _min_width(pts) > BRIDGE_MM:
                    needed = True
                    break
        return float(area[on_bed].sum()), float(area[over].sum()), needed


def _min_width(pts: np.ndarray) -> float:
    """Smallest width of a 2D point set over 90 directions (its narrowest strip)."""
    a = np.linspace(0.0, np.pi, 90, endpoint=False)
    d = np.stack([np.cos(a), np.sin(a)], axis=1)
    proj = pts @ d.T
    return float(np.min(proj.max(axis=0) - proj.min(axis=0)))


def choose(solid: Manifold) -> Orientation:
    """The print orientation of ``solid`` (see the module docstring)."""
    mesh = _mesh(solid)
    arrays = _Arrays(mesh)
    verts, faces, facets = arrays.vertices, arrays.faces, mesh.facets
    normals, areas = mesh.facets_normal, mesh.facets_area
    order = np.argsort(-np.asarray(areas), kind="stable")
    cands = []
    for k in order:
        nrm = normals[k]
        plane = float(verts[faces[facets[k][0]][0]] @ nrm)
        if plane < float((verts @ nrm).max()) - BED_TOL_MM:
            continue  # something of the part lies beyond this face: it cannot rest on it
        if any(np.dot(nrm, c) > 0.999999 for c in cands):
            continue
        cands.append(nrm)
        if len(cands) >= MAX_CANDIDATES:
            break
    if not cands:  # no planar face on the hull: rest on the largest hull face's direction
        hull = mesh.convex_hull
        cands = [hull.face_normals[int(np.argmax(hull.area_faces))]]
    measured = []
    for i, nrm in enumerate(cands):
        rot = rotation_to(nrm, [0.0, 0.0, -1.0])
        measured.append((rot, *arrays.measure(rot), i))
    largest = max(m[1] for m in measured)
    best = None
    for rot, contact, over, needed, i in measured:
        if contact < VIABLE_FRACTION * largest:
            continue  # too small a footprint to print on
        key = (needed, -round(contact, 6), round(over, 6), i)
        if best is None or key < best[0]:
            best = (key, rot, contact, over, needed)
    _, rot, contact, over, needed = best
    return Orientation(rotation=tuple(tuple(float(x) for x in row) for row in rot), bed_contact_mm2=contact,
                       overhang_mm2=over, supports_needed=needed)


def placement(solid: Manifold, o: Orientation) -> np.ndarray:
    """The translation (mm) that follows ``o``'s rotation: centred in x and y, on z = 0."""
    m = np.zeros((3, 4))
    m[:, :3] = np.asarray(o.rotation)
    box = solid.transform(m).bounding_box()
    lo, hi = np.array(box[:3]), np.array(box[3:])
    return np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])


def oriented(solid: Manifold, o: Orientation) -> Manifold:
    """``solid`` turned by ``o`` onto z = 0, centred on the origin in x and y: the part frame's p
    goes to rotation @ p + :func:`placement`."""
    m = np.zeros((3, 4))
    m[:, :3] = np.asarray(o.rotation)
    m[:, 3] = placement(solid, o)
    return solid.transform(m)
