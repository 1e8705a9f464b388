"""Point-in-solid by ray parity on a closed triangle mesh (mm), with an index built once per mesh.

A point is inside when a ray from it crosses the surface an odd number of times (Moller-Trumbore
per triangle). The ray direction is skewed so it does not graze the parts' axis-aligned edges.
Only a triangle whose shadow along the ray contains the point can be hit, so the triangles are
binned once per mesh on the plane normal to the ray, each in the cells its projected bounding box
(widened by a hair) touches, on a grid whose cells are at least that box's size (a few grids of
growing cell size: the parts' long slivers would fill thousands of fine cells). The points are
sorted by cell and tested in small chunks against the triangles under each chunk: the very
arithmetic of testing them against every triangle, on the few that can matter. The gate asks
some hundred thousand points of the same few meshes (the constraint line alone ~200k); the
per-mesh work and a scan over every triangle for each chunk were most of its time.

The meshes are treated as immutable: the index is kept while the mesh object lives.
"""

from __future__ import annotations

import weakref

import numpy as np
import trimesh

#: The ray direction (unit vector after normalising), skewed off the coordinate axes.
RAY = np.array([0.5773, 0.5917, 0.5628]) / np.linalg.norm([0.5773, 0.5917, 0.5628])
#: How far (mm, on the projection plane) a triangle's box is widened before binning.
BOX_PAD_MM = 1e-9
#: The finest grid's cell side is a typical (median) triangle's projected box side, but at
#: least the mesh's extent over MAX_CELLS_PER_AXIS; each coarser grid's is LEVEL_RATIO times
#: the one before.
MAX_CELLS_PER_AXIS = 512
LEVEL_RATIO = 4.0
#: Points tested together (after sorting them by cell) against the triangles near all of them.
CHUNK_POINTS = 32


def _plane_axes() -> tuple[np.ndarray, np.ndarray]:
    a = np.cross(RAY, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    return a, np.cross(RAY, a)


class _Grid:
    """Triangles binned by their projected boxes on a uniform grid of square cells (CSR by cell)."""

    def __init__(self, origin: np.ndarray, cell: float, lo: np.ndarray, hi: np.ndarray, ids: np.ndarray):
        self.origin, self.cell = origin, cell
        i0 = np.floor((lo - origin) / cell).astype(np.int64)
        i1 = np.floor((hi - origin) / cell).astype(np.int64)
        self.shape = (int(i1[:, 0].max()) + 1, int(i1[:, 1].max()) + 1)
        nx, ny = i1[:, 0] - i0[:, 0] + 1, i1[:, 1] - i0[:, 1] + 1
        count = nx * ny
        which = np.repeat(np.arange(len(count)), count)
        k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        cell_of = (i0[which, 0] + k % nx[which]) * self.shape[1] + i0[which, 1] + k // nx[which]
        order = np.argsort(cell_of, kind="stable")
        self.tris = ids[which[order]]
        self.start = np.searchsorted(cell_of[order], np.arange(self.shape[0] * self.shape[1] + 1))

    def near(self, uv_lo: np.ndarray, uv_hi: np.ndarray) -> list[np.ndarray]:
        """The triangles (ids, with repeats) in the cells under the box uv_lo..uv_hi (projected)."""
        i0 = np.maximum(np.floor((uv_lo - self.origin) / self.cell).astype(np.int64), 0)
        i1 = np.minimum(np.floor((uv_hi - self.origin) / self.cell).astype(np.int64),
                        np.array(self.shape) - 1)
        if i0[0] > i1[0] or i0[1] > i1[1]:
            return []
        rows = np.arange(i0[0], i1[0] + 1) * self.shape[1]
        return [self.tris[a:b] for a, b in zip(self.start[rows + i0[1]], self.start[rows + i1[1] + 1]) if b > a]


class RayIndex:
    """The mesh's triangles ready for the parity test, binned on the plane normal to RAY: each
    triangle in the grid whose cells are at least as large as its projected box (cell sides
    grow by LEVEL_RATIO from a typical triangle's box), so it sits in at most four cells."""

    def __init__(self, mesh: trimesh.Trimesh):
        tri = np.asarray(mesh.triangles, dtype=float)
        flat = tri.reshape(-1, 3)
        self.box_lo = flat.min(axis=0) if len(flat) else np.full(3, np.inf)
        self.box_hi = flat.max(axis=0) if len(flat) else np.full(3, -np.inf)
        v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        pvec = np.cross(RAY, e2)
        det = np.einsum("ij,ij->i", e1, pvec)
        ok = np.abs(det) > 1e-12  # triangles seen edge-on cannot be crossed
        self.v0, self.e1, self.e2, self.pvec = v0[ok], e1[ok], e2[ok], pvec[ok]
        self.inv = 1.0 / det[ok]
        self.a, self.b = _plane_axes()
        self.grids: list[_Grid] = []
        proj = np.stack([tri[ok] @ self.a, tri[ok] @ self.b], axis=-1)  # (F, 3 vertices, 2)
        self.lo, self.hi = proj.min(axis=1), proj.max(axis=1)
        if not ok.any():
            return
        lo, hi = self.lo - BOX_PAD_MM, self.hi + BOX_PAD_MM
        origin = lo.min(axis=0)
        side = (hi - lo).max(axis=1)
        extent = float((hi.max(axis=0) - origin).max())
        self.base = max(float(np.median(side)), extent / MAX_CELLS_PER_AXIS, 1e-6)
        self.origin = origin
        level = np.ceil(np.log(np.maximum(side / self.base, 1.0)) / np.log(LEVEL_RATIO) - 1e-9).astype(np.int64)
        for k in np.unique(level):
            ids = np.flatnonzero(level == k)
            self.grids.append(_Grid(origin, self.base * LEVEL_RATIO ** int(k), lo[ids], hi[ids], ids))

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """Which points lie inside. A point beyond the mesh's bounding box is outside a closed
        mesh whatever its ray crosses, so only the points within the box are tested (most of the
        gate's: the constraint line's rings keep clear of most parts' boxes)."""
        out = np.zeros(len(pts), dtype=bool)
        if not self.grids or len(pts) == 0:
            return out
        boxed = np.flatnonzero(np.all((pts >= self.box_lo) & (pts <= self.box_hi), axis=1))
        if len(boxed) < len(pts):
            out[boxed] = self._contains(pts[boxed])
            return out
        return self._contains(pts)

    def _contains(self, pts: np.ndarray) -> np.ndarray:
        out = np.zeros(len(pts), dtype=bool)
        if len(pts) == 0:
            return out
        uv = np.stack([pts @ self.a, pts @ self.b], axis=-1)
        # Neighbouring points together: sorted by their finest-grid cell, in chunks.
        c = np.floor((uv - self.origin) / self.base)
        order = np.lexsort((c[:, 1], c[:, 0]))
        for k in range(0, len(pts), CHUNK_POINTS):
            idx = order[k:k + CHUNK_POINTS]
            out[idx] = self._parity(pts[idx], uv[idx])
        return out

    def _parity(self, chunk: np.ndarray, uv: np.ndarray) -> np.ndarray:
        cmin, cmax = uv.min(axis=0), uv.max(axis=0)
        near = [ids for g in self.grids for ids in g.near(cmin - BOX_PAD_MM, cmax + BOX_PAD_MM)]
        if not near:
            return np.zeros(len(chunk), dtype=bool)
        sel = np.unique(np.concatenate(near))
        sel = sel[np.all(self.hi[sel] >= cmin - 1e-9, axis=1) & np.all(self.lo[sel] <= cmax + 1e-9, axis=1)]
        tvec = chunk[:, None, :] - self.v0[None, sel, :]  # (m, F', 3)
        inv = self.inv[sel]
        u = np.einsum("mfj,fj->mf", tvec, self.pvec[sel]) * inv
        qvec = np.cross(tvec, self.e1[None, sel, :])
        v = (qvec @ RAY) * inv
        t = np.einsum("fj,mfj->mf", self.e2[sel], qvec) * inv
        hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        return np.count_nonzero(hit, axis=1) % 2 == 1


_INDEX: dict[int, tuple[weakref.ref, RayIndex]] = {}


def ray_index(mesh: trimesh.Trimesh) -> RayIndex:
    """The mesh's index, built on first use and kept while the mesh lives."""
    key = id(mesh)
    held = _INDEX.get(key)
    if held is not None and held[0]() is mesh:
        return held[1]
    index = RayIndex(mesh)
    _INDEX[key] = (weakref.ref(mesh, lambda _ref, key=key: _INDEX.pop(key, None)), index)
    return index


def contains(mesh: trimesh.Trimesh, points) -> np.ndarray:
    """Which of ``points`` ((n, 3) or (3,), mm, the mesh's frame) lie inside the closed ``mesh``."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    return ray_index(mesh).contains(pts)
