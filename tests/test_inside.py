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



def test_only_points_within_the_box_are_ray_tested(monkeypatch):
    """A point beyond the mesh's bounding box is outside a closed mesh: it is not ray-tested, and
    the answers (points just outside each face of the box, on it, and inside) are brute force's."""
    mesh = to_trimesh(part_like_solid())
    index = inside.ray_index(mesh)
    lo, hi = index.box_lo, index.box_hi
    mid = 0.5 * (lo + hi)
    pts = [mid]
    for k in range(3):
        for edge, step in ((lo, -1e-9), (hi, 1e-9), (lo, 0.0), (hi, 0.0)):
            p = mid.copy()
            p[k] = edge[k] + step
            pts.append(p)
    pts = np.vstack([pts, np.random.default_rng(3).uniform(lo - 5.0, hi + 5.0, (400, 3))])
    tested = []
    real = inside.RayIndex._contains
    monkeypatch.setattr(inside.RayIndex, "_contains", lambda self, p: tested.append(len(p)) or real(self, p))
    got = inside.contains(mesh, pts)
    assert np.array_equal(got, brute_force(mesh, pts))
    within = np.all((pts >= lo) & (pts <= hi), axis=1)
    assert tested == [int(within.sum())] and within.sum() < len(pts)


def one_ring(center, axis, radius, n):
    """One ring, one vector at a time (the reference for the batched rings)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center) + radius * (np.outer(np.cos(a), u) + np.outer(np.sin(a), v))


def test_rings_are_each_ring_one_at_a_time_bit_for_bit():
    """The batched rings (and ring_points) are the one-ring values exactly (axes near z take the
    other helper)."""
    from cadgen.geometry.validate import ring_points, rings

    rng = np.random.default_rng(11)
    centres = rng.uniform(-50, 50, (200, 3))
    axes = rng.normal(size=(200, 3))
    axes[::7] = [0.01, -0.02, 1.0]  # |z| >= 0.9 after normalising
    radii = rng.uniform(0.1, 3.0, 200)
    one = np.vstack([one_ring(c, a, 0.7, 12) for c, a in zip(centres, axes)])
    assert np.array_equal(rings(centres, axes, 0.7, 12), one)
    each = np.vstack([one_ring(c, a, r, 16) for c, a, r in zip(centres, axes, radii)])
    assert np.array_equal(rings(centres, axes, radii, 16), each)
    assert np.array_equal(ring_points(centres[3], axes[3], radii[3], 16), each[48:64])
