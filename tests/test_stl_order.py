"""Canonical STL bytes: each triangle starts at its smallest vertex, found for all at once."""

import numpy as np

from cadgen.geometry.export import _smallest_vertex


def test_stl_triangles_start_at_their_smallest_vertex_as_tuples_compare():
    rng = np.random.default_rng(3)
    tris = rng.integers(0, 3, (5000, 3, 3)).astype(np.float32)  # many ties in x and y
    tris[::9] = -0.0
    expected = [min(range(3), key=lambda i: tuple(t[i])) for t in tris]
    assert _smallest_vertex(tris).tolist() == expected
