"""Print orientation: the footprint chosen on a solid with a known answer, read from the mesh's
arrays once (no re-hashing of the mesh per candidate face)."""

from __future__ import annotations

import numpy as np
import trimesh
from manifold3d import CrossSection

from cadgen.geometry import features as f
from cadgen.geometry import orient


def l_bracket():
    """An L of two plates: the long foot (60 x 20 mm) is the largest face that can rest on the bed."""
    foot = f.prism(f.rect(0, 60, 0, 20), 0.0, 4.0)
    wall = f.prism(f.rect(0, 4, 0, 20), 4.0, 30.0)
    return foot + wall


def test_the_largest_supporting_face_goes_down_without_supports():
    o = orient.choose(l_bracket())
    assert o.bed_contact_mm2 == np.float64(60 * 20)
    assert not o.supports_needed
    turned = np.asarray(o.rotation) @ np.array([0.0, 0.0, -1.0])
    assert np.allclose(turned, [0.0, 0.0, -1.0])  # the foot's bottom face (normal -z) stays down


def _hashes_of_choose(solid, monkeypatch) -> int:
    hashes = []
    real = trimesh.caching.TrackedArray.__hash__
    monkeypatch.setattr(trimesh.caching.TrackedArray, "__hash__", lambda self: hashes.append(1) or real(self))
    orient.choose(solid)
    monkeypatch.undo()
    return len(hashes)


def test_choose_reads_the_mesh_once(monkeypatch):
    """Every read of a trimesh cached property re-hashes vertices and faces; the candidate faces
    are measured on arrays read once, so the hashing does not grow with the candidates (a
    12-sided prism has 12 candidates, the L two), and measuring gives the same figures as
    measuring the mesh itself."""
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    prism = f.prism(CrossSection([np.column_stack([20 * np.cos(angles), 20 * np.sin(angles)])]), 0.0, 40.0)
    few, many = _hashes_of_choose(l_bracket(), monkeypatch), _hashes_of_choose(prism, monkeypatch)
    assert abs(many - few) <= 4, (few, many)
    o = orient.choose(l_bracket())
    mesh = orient._mesh(l_bracket())
    assert orient.measure(mesh, np.asarray(o.rotation)) == (o.bed_contact_mm2, o.overhang_mm2, o.supports_needed)
