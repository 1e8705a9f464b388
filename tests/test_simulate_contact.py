"""Link-object contacts for polygon profiles: the prepared polygon answers distance queries
exactly as :func:`polygon_sdf` does, and the closed-form contact of a clear bar is the bar's
nearest approach found by sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cadgen.design import design_from_dict
from cadgen.dimensions.contact import _bars, _Polygon, link_contacts
from cadgen.dimensions.objects import parse_object
from cadgen.dimensions.shapes import polygon_sdf, profile_polygon

from .test_simulate import _finger_dict

SQUARE_WITH_REPEAT = np.array([[10.0, -5.0], [10.0, 5.0], [10.0, 5.0], [-10.0, 5.0], [-10.0, -5.0]])


@pytest.mark.parametrize("verts", [profile_polygon(parse_object("rectangle:50x30"))[0],
                                   profile_polygon(parse_object("ellipse:70x40"))[0],
                                   SQUARE_WITH_REPEAT])
def test_prepared_polygon_distances_are_polygon_sdf_bit_for_bit(verts):
    poly = _Polygon.of(verts + np.array([0.0, 40.0]))
    rng = np.random.default_rng(3)
    px, py = rng.uniform(-60, 60, 500), rng.uniform(-20, 100, 500)
    px[:3], py[:3] = verts[:3, 0], verts[:3, 1] + 40.0  # on the boundary
    for got, want in zip(poly.sdf(px, py), polygon_sdf(poly.verts, px, py)):
        assert np.array_equal(got, want)


def test_clear_bar_contact_is_the_sampled_nearest_approach():
    dims = design_from_dict(_finger_dict()).dimensions
    profile = parse_object("rectangle:50x30")
    verts, _rho = profile_polygon(profile)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(200):
        cy, t1, t2 = rng.uniform(20, 90), rng.uniform(0.0, 1.8), rng.uniform(-0.3, 1.8)
        contacts = link_contacts(profile, cy, t1, t2, dims)
        for c, (start, vec, radius) in zip(contacts, _bars(cy, t1, t2, dims)):
            s = np.linspace(0.0, 1.0, 4001)
            p = np.array(start) + s[:, None] * np.array(vec)
            sdf = polygon_sdf(verts + np.array([0.0, cy]), p[:, 0], p[:, 1])[0]
            if sdf.min() <= 0:
                continue  # the bar's centre line crosses the object: the grid search's case
            checked += 1
            assert c.gap_mm == pytest.approx(sdf.min() - radius, abs=1e-3)
            assert math.hypot(*c.normal_xy) == pytest.approx(1.0)
            if c.gap_mm <= 0:
                continue  # the bar's surface point is inside the object: no longer a distance
            nearest = polygon_sdf(verts + np.array([0.0, cy]), [c.point_xy[0]], [c.point_xy[1]])[0][0]
            assert nearest == pytest.approx(c.gap_mm, abs=1e-9)
    assert checked > 100
