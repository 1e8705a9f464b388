"""Point-in-solid with the per-mesh grid index: the same answers as testing every triangle."""

import gc

import numpy as np
from manifold3d import Manifold

from cadgen.geometry import features as f
from cadgen.geometry import inside
from cadgen.geometry.validate import to_trimesh


def brute_force(mesh, points) -> np.ndarray:
    """Ray parity against every triangle of the mesh (no index), the reference."""
    tri = np.asarray(mesh.triangles, dtype=float)
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pvec = np.cross(inside.RAY, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > 1e-12
    v0, e1, e2, pvec, inv = v0[ok], e1[ok], e2[ok], pvec[ok], 1.0 / det[ok]
    out = []
    for p in np.atleast_2d(points):
        tvec = p - v0
        u = np.einsum("fj,fj->f", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        v = (qvec @ inside.RAY) * inv
        t = np.einsum("fj,fj->f", e2, qvec) * inv
        out.append(np.count_nonzero((u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)) % 2 == 1)
    return np.array(out)


def part_like_solid() -> Manifold:
    """A block with bores, a slot and a boss: long slivers and fine cylinders, as the parts have."""
    block = f.prism(f.rect(-20, 20, -6, 6), -4.0, 4.0)
    for x in (-12.0, 0.0, 12.0):
        block = block - f.zcyl(x, 0, 1.6, -5.0, 5.0)
    block = block - f.prism(f.rect(-18, 18, -1.0, 1.0), 1.0, 5.0)
    return block + f.zcyl(0, 0, 4.0, 4.0, 9.0) - f.zcyl(0, 0, 1.6, 3.0, 10.0)


def test_a_box_by_hand():
    mesh = to_trimesh(f.prism(f.rect(0, 10, 0, 4), 0.0, 2.0))
    pts = np.array([[5, 2, 1], [0.1, 0.1, 0.1], [9.9, 3.9, 1.9], [-0.1, 2, 1], [5, 4.1, 1], [5, 2, 2.1], [5, 2, -5]])
    assert inside.contains(mesh, pts).tolist() == [True, True, True, False, False, False, False]
    assert inside.contains(mesh, [5.0, 2.0, 1.0]).tolist() == [True]  # one point, (3,)
    assert inside.contains(mesh, np.zeros((0, 3))).shape == (0,)


def test_same_answers_as_every_triangle_on_random_and_surface_points():
    mesh = to_trimesh(part_like_solid())
    rng = np.random.default_rng(7)
    lo, hi = mesh.bounds
    scattered = rng.uniform(lo - 1.0, hi + 1.0, (1500, 3))
    verts = np.asarray(mesh.vertices)
    on_vertices = verts[rng.integers(0, len(verts), 300)]
    near_vertices = verts[rng.integers(0, len(verts), 300)] + rng.normal(0.0, 1e-3, (300, 3))
    along_a_line = np.linspace([-21.0, 0.3, 0.5], [21.0, 0.3, 0.5], 400)  # in order, like the callers
    pts = np.vstack([scattered, on_vertices, near_vertices, along_a_line])
    got = inside.contains(mesh, pts)
    assert np.array_equal(got, brute_force(mesh, pts))
    assert 0 < got.sum() < len(pts)


def test_the_index_belongs_to_its_mesh():
    a = to_trimesh(f.prism(f.rect(0, 10, 0, 4), 0.0, 2.0))
    assert inside.ray_index(a) is inside.ray_index(a)
    assert inside.contains(a, [5.0, 2.0, 1.0])[0]
    del a
    gc.collect()
    b = to_trimesh(f.prism(f.rect(20, 30, 0, 4), 0.0, 2.0))  # may reuse the old mesh's id
    assert not inside.contains(b, [5.0, 2.0, 1.0])[0]
    assert inside.contains(b, [25.0, 2.0, 1.0])[0]

