"""The dims closing keeps to the joints' stops (kinetics/travel): hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions.closing import ENVELOPED, NO_DISTAL, OUTCOMES, Polys, close
from cadgen.dimensions.coverage import open_theta1, prepare, simulate_entries
from cadgen.dimensions.objects import paper_object_space
from cadgen.kinetics.travel import THETA2_MAX_DEG
from tests.test_dims import TABLE_I

# Palm joint to joint 40 mm, proximal 80 mm, distal 40 mm, every bar 10 mm thick; a 60 mm
# circle (R = 30): grown by a bar's half thickness it has radius 35 mm.
DIMS = [40.0, 10.0, 80.0, 10.0, 40.0, 10.0]
R_MM = 30.0
OPEN_RAD = math.radians(20.0)


def _hand_closing(cy: float) -> tuple[float, float]:
    """(theta1, theta2) deg of the contacts, by hand: the proximal bar from J1 = (20, 0) is
    tangent to the grown circle (radius 35 about (0, cy)) at theta1 = atan2(cy, -20) -
    asin(35 / |C - J1|); the distal bar's tangent point lies beyond its 40 mm length (checked),
    so the distal first touches with its tip: |J2 + 40 u - C| = 35, u . (J2 - C) =
    (35^2 - 40^2 - |J2 - C|^2) / 80, the first such direction counter-clockwise from upright."""
    a, rho, L1, L2 = 20.0, 35.0, 80.0, 40.0
    t1 = math.atan2(cy, -a) - math.asin(rho / math.hypot(a, cy))
    assert math.sqrt(a * a + cy * cy - rho * rho) <= L1  # the tangent point is on the link
    jx, jy = a + L1 * math.cos(t1), L1 * math.sin(t1)
    d = math.hypot(jx, jy - cy)
    assert math.sqrt(d * d - rho * rho) > L2  # the distal's tangent point is beyond its tip
    psi = math.acos((rho * rho - L2 * L2 - d * d) / (2 * L2 * d))
    phi = math.atan2(jy - cy, jx) + psi  # of the two tip-on-circle directions, the first from 90 deg
    assert jx - L2 > DIMS[5] / 2  # the tip never reaches the symmetry plane on the way
    return math.degrees(t1), math.degrees(phi - t1)


def _close(cy: float):
    poly = Polys.make([[0.0]], [[0.0]], [R_MM])
    swept = Polys.make([[0.0, 0.0]], [[0.0, -DIMS[4]]], [R_MM])
    return close(DIMS, OPEN_RAD, poly, swept, np.array([[cy]]))


def test_envelope_needing_theta2_beyond_the_stop_is_refused():
    # Pressed against the palm (centre 5 + 30 mm up): the grown circle touches the palm line, so
    # the proximal tangent is 20 mm from J1, theta1 = 180 - 2 atan(35 / 20) = 59.49 deg; the
    # distal would reach the circle only at theta2 = 129.09 deg, beyond the 120 deg stop.
    t1, t2 = _hand_closing(35.0)
    assert t1 == pytest.approx(180.0 - 2 * math.degrees(math.atan(35.0 / 20.0)), abs=1e-9)
    assert t1 == pytest.approx(59.49, abs=0.01) and t2 == pytest.approx(129.09, abs=0.01)
    assert t2 > THETA2_MAX_DEG
    res = _close(35.0)
    assert OUTCOMES[int(res.outcome[0, 0])] == OUTCOMES[NO_DISTAL]
    assert res.proximal_contact[0, 0] and not res.distal_contact[0, 0]
    assert math.degrees(res.theta1[0, 0]) == pytest.approx(t1, abs=1e-9)
    assert math.degrees(res.theta2[0, 0]) == pytest.approx(THETA2_MAX_DEG, abs=1e-9)
    assert res.score[0, 0] < 0


def test_envelope_within_the_stop_is_accepted():
    # 10 mm higher (centre 45 mm up): theta1 = 68.67 deg, theta2 = 105.29 deg <= 120 deg.
    t1, t2 = _hand_closing(45.0)
    assert t1 == pytest.approx(68.67, abs=0.01) and t2 == pytest.approx(105.29, abs=0.01)
    res = _close(45.0)
    assert int(res.outcome[0, 0]) == ENVELOPED and res.distal_contact[0, 0]
    assert math.degrees(res.theta1[0, 0]) == pytest.approx(t1, abs=1e-9)
    assert math.degrees(res.theta2[0, 0]) == pytest.approx(t2, abs=1e-7)
    assert res.score[0, 0] > 0


def test_every_enveloping_sample_is_within_the_joint_range():
    # Over the paper's object space every sampled grasp the coverage calls enveloping has its
    # proximal contact by the parallel closing's end (theta2 = 0 at theta1 = 90 deg) and its
    # distal contact by the distal stop.
    design = load_design(TABLE_I)
    sim = simulate_entries(design.dimension_vector(), open_theta1(design),
                           prepare(paper_object_space()), dense_all=True)
    ok = sim.outcome == ENVELOPED
    assert np.count_nonzero(ok) > 100
    assert np.degrees(sim.theta1[ok]).max() <= 90.0 + 1e-9
    assert np.degrees(sim.theta2[ok]).max() <= THETA2_MAX_DEG + 1e-9
