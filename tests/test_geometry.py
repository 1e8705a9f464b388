"""Printed parts: hand-checked feature volumes, validity, routing-point bores, determinism."""

import math
from pathlib import Path

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.geometry import features as f
from cadgen.geometry import parts as P
from cadgen.geometry.channels import check_exit_posts
from cadgen.geometry.validate import check_solid, contains, ring_points, routing_points

TEMPLATES = sorted(Path(__file__).resolve().parents[1].glob("templates/*.toml"))


class MR63:  # contract dimensions (3 x 6 x 2.5 mm), used only for these hand calculations
    part_id, bore_mm, od_mm, width_mm = "MR63", 3.0, 6.0, 2.5


SPRING = P.Spring(wire_mm=0.4, od_mm=5.0, body_length_mm=3.0, free_leg_angle_rad=math.pi, leg_length_mm=8.0,
                  wound_length_mm=3.2)
HW = P.Hardware(MR63(), 20.0, SPRING, SPRING, 6.0)


def polygon_area(n, r):
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


def test_cylinder_volume_matches_its_polygon_prism():
    # a 48-gon prism of radius 1.5 and height 4: V = A(48-gon) * h
    v = f.zcyl(0, 0, 1.5, 0.0, 4.0).volume()
    assert v == pytest.approx(polygon_area(f.SEGMENTS, 1.5) * 4.0, rel=1e-9)


def test_bore_removes_its_prism_from_a_block():
    block = f.prism(f.rect(-5, 5, -5, 5), 0.0, 3.0)
    bored = block - f.zcyl(0, 0, 1.6, -1.0, 4.0)
    assert bored.volume() == pytest.approx(300.0 - polygon_area(f.SEGMENTS, 1.6) * 3.0, rel=1e-9)
    assert bored.genus() == 1


@pytest.mark.parametrize("template", TEMPLATES, ids=[t.stem for t in TEMPLATES])
def test_every_template_builds_valid_parts_with_walled_flexor_exits(template):
    design = load_design(template)
    meshes = {name: check_solid(name, fn(design, HW))
              for name, fn in (("palm", P.palm), ("proximal_link", P.proximal_link),
                               ("distal_link", P.distal_link))}
    check_exit_posts(design, HW, meshes)


def test_routing_points_empty_and_walled_in_link_frames():
    design = load_design(TEMPLATES[0])
    geo = P.geometry(design, HW)
    mesh = check_solid("proximal_link", P.proximal_link(design, HW))
    _, p1, u = routing_points(design)["t1"]
    # t1 = (-45, 3.6) at J2 of a 65 mm link: (20, 3.6) from J1, by hand.
    assert np.allclose(p1, [20.0, 3.6])
    centre = np.array([20.0, 3.6, geo.lay.z_flexor])
    assert not contains(mesh, centre[None])[0]
    assert contains(mesh, ring_points(centre, [u[0], u[1], 0], geo.channel_r + 1.15)).all()


def test_rebuild_is_identical():
    design = load_design(TEMPLATES[0])
    a = P.proximal_link(design, HW).to_mesh()
    b = P.proximal_link(design, HW).to_mesh()
    assert np.array_equal(np.asarray(a.vert_properties), np.asarray(b.vert_properties))
    assert np.array_equal(np.asarray(a.tri_verts), np.asarray(b.tri_verts))
