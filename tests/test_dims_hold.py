"""An enveloping grasp must hold: the proximal link stays on the object under the distal contact's
load (cadgen/dimensions/hold.py). A hand-computed fingertip-end contact refused, the same object
1.5 mm higher accepted; and on make gripper's design the simulator agrees at the band bottom."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.dimensions.closing import ENVELOPED, LIFTS_OFF, close
from cadgen.dimensions.coverage import Cases, _setup, evaluate, prepare
from cadgen.dimensions.hold import hold_margin
from cadgen.dimensions.objects import parse_object
from cadgen.dimensions.shapes import profile_below_mm
from cadgen.simulate.quasistatic import simulate

# Palm joint to joint 20 mm (J1 at x = 10), palm 10 mm thick, proximal 60 mm, distal 20 mm,
# both links 6 mm thick (half thickness 3 mm); a 40 x 60 mm rectangle (right face x = 20).
DIMS = [20.0, 10.0, 60.0, 6.0, 20.0, 6.0]
OPEN_RAD = math.radians(20.0)
W_MM, H_MM = 40.0, 60.0
#: tau1 / tau2 of the finger the hand case assumes (the pipeline's designs: 6-12 at 17-20 N).
TORQUE_RATIO = 8.0


def _hand(bottom_y: float) -> tuple[float, float, float]:
    """(theta1 deg, theta2 deg, lever ratio) with the rectangle's lowest face at y = bottom_y.

    The proximal bar from J1 = (10, 0) first touches the bottom right corner (20, y_b) grown by
    3 mm: theta1 = atan2(y_b, 10) - asin(3 / sqrt(10^2 + y_b^2)) (the tangent point lies on the
    link). J2 = J1 + 60 (cos, sin)(theta1) stays right of x = 23 in the parallel closing, so the
    upright distal bar touches nothing there. The distal then turns about J2 until its rounded
    tip (radius 3) meets the face x = 20: 10 + 60 cos theta1 + 20 cos phi = 23, phi in (90, 180)
    deg (the top corner is beyond the link's reach). The contact normal is (1, 0), at height
    h = 20 sin phi above J2; its moments about the joints are m1 = -(J2_y + h), m2 = -h, so the
    lever ratio is m1 / m2 = 1 + J2_y / h.

    y_b = 21 mm: atan2(21, 10) = 64.537 deg, asin(3 / 23.259) = 7.411 deg, theta1 = 57.126 deg;
    J2 = (42.568, 50.392); cos phi = (23 - 42.568) / 20 = -0.9784, phi = 168.064 deg,
    theta2 = 110.938 deg; h = 4.136 mm, ratio = 1 + 50.392 / 4.136 = 13.18 > 8: a finger with
    tau1 = 8 tau2 cannot keep its proximal link on the object (lambda_p < 0).
    y_b = 22.5 mm (1.5 mm higher): 66.038 - asin(3 / 24.622) = 66.038 - 6.998 = 59.039 deg;
    J2 = (40.867, 51.451); cos phi = -0.8934, phi = 153.298 deg, theta2 = 94.259 deg;
    h = 8.987 mm, ratio = 6.725 < 8: it holds.
    """
    t1 = math.atan2(bottom_y, 10.0) - math.asin(3.0 / math.hypot(10.0, bottom_y))
    jx, jy = 10.0 + 60.0 * math.cos(t1), 60.0 * math.sin(t1)
    phi = math.acos((23.0 - jx) / 20.0)
    h = 20.0 * math.sin(phi)
    return math.degrees(t1), math.degrees(phi - t1), 1.0 + jy / h


def _close(bottom_y: float):
    g = prepare([parse_object(f"rectangle:{W_MM:g}x{H_MM:g}")]).groups[0]
    s = _setup(DIMS, OPEN_RAD, g)
    return close(DIMS, OPEN_RAD, g.polys, s.swept, np.array([[bottom_y + H_MM / 2]]))


def _held(res) -> Cases:
    """The closing's cases with the hold rule of a finger whose tau1 = TORQUE_RATIO x tau2:
    tau1 - r tau2 = tau2 (TORQUE_RATIO - r), the margin (TORQUE_RATIO - r) / (TORQUE_RATIO + r)."""
    f = lambda a: np.ravel(a)  # noqa: E731
    cases = Cases(np.zeros(1, dtype=int), np.zeros(1), f(res.outcome), f(res.theta1), f(res.theta2),
                  f(res.proximal_contact), f(res.distal_contact), f(res.score), f(res.lever_ratio))
    return cases.held(lambda t1, t2, r: (TORQUE_RATIO - r) / (TORQUE_RATIO + r))


@pytest.mark.parametrize("bottom_y, ratio, holds", [(21.0, 13.18, False), (22.5, 6.725, True)])
def test_fingertip_end_contact_refused_and_higher_accepted(bottom_y, ratio, holds):
    t1, t2, r = _hand(bottom_y)
    assert r == pytest.approx(ratio, abs=0.01)
    res = _close(bottom_y)
    # The geometry alone calls both enveloping, with the contacts derived by hand.
    assert res.outcome[0, 0] == ENVELOPED and res.distal_contact[0, 0]
    assert math.degrees(res.theta1[0, 0]) == pytest.approx(t1, abs=1e-7)
    assert math.degrees(res.theta2[0, 0]) == pytest.approx(t2, abs=1e-7)
    assert res.lever_ratio[0, 0] == pytest.approx(r, rel=1e-7)
    held = _held(res)
    assert held.outcome[0] == (ENVELOPED if holds else LIFTS_OFF)
    assert (held.score[0] >= 0) == holds


def test_inner_face_contact_has_the_paper_lever_ratio():
    # A contact on the distal's inner face at s from J2, normal to the link: m2 = -s and
    # m1 = -s - L1 cos(theta2) (Eq. 2's tau_eq with the contact at s instead of L2 / 2). A 30 mm
    # circle, centre 14 mm left of the distal link's line: check the ratio against that formula.
    res = None
    g = prepare([parse_object("circle:30")]).groups[0]
    s = _setup(DIMS, OPEN_RAD, g)
    for cy in np.linspace(20.0, 60.0, 81):
        res = close(DIMS, OPEN_RAD, g.polys, s.swept, np.array([[cy]]))
        if res.distal_contact[0, 0]:
            t1, t2 = float(res.theta1[0, 0]), float(res.theta2[0, 0])
            j2 = np.array([10.0 + 60.0 * math.cos(t1), 60.0 * math.sin(t1)])
            u = np.array([math.cos(t1 + t2), math.sin(t1 + t2)])
            along = float((np.array([0.0, cy]) - j2) @ u)
            if 0.0 < along < 20.0:  # the tangent point is on the link: an inner-face contact
                expect = (along + 60.0 * math.cos(t2)) / along
                assert res.lever_ratio[0, 0] == pytest.approx(expect, rel=1e-9)
                return
    pytest.fail("no inner-face contact found")


DESIGN = load_design(Path(__file__).parent / "data" / "band-bottom-slip.toml")


def test_band_bottom_slip_refused_where_the_simulator_ejects():
    # make gripper's design: the geometry alone starts the 90x60 band at 28.46 mm, where the
    # simulator ejects it at 17 N (the tip's end on the side face 5.8 mm above J2: ratio 10.5,
    # tau1 / tau2 = 7.65); the hold rule starts it where the simulator envelops at 17 N and 20 N.
    prof = parse_object("rectangle:90x60")
    geo = evaluate(DESIGN, [prof], depth="free", min_band_mm=10.0).objects[0]
    held = evaluate(DESIGN, [prof], depth="free", min_band_mm=10.0, hold=True).objects[0]
    old, new = geo.depth_band_mm[0], held.depth_band_mm[0]
    assert old == pytest.approx(28.46, abs=0.01) and new == pytest.approx(30.46, abs=0.01)
    assert held.depth_band_mm[1] == pytest.approx(geo.depth_band_mm[1])
    base = DESIGN.dimensions.palm_thickness_mm / 2 + profile_below_mm(prof)
    assert simulate(DESIGN, prof, center_y_mm=base + old, f_max_n=17.0).outcome == "ejected"
    for force in (17.0, 20.0):
        assert simulate(DESIGN, prof, center_y_mm=base + new, f_max_n=force).outcome == "enveloping"


def test_hold_margin_sign_is_the_proximal_contact_force():
    # At the 90x60 band-bottom pose the margin's sign is lambda_p's: ratio 10.46 against
    # tau1 / tau2 = 7.65 at 17 N (refused); a ratio of 6 holds at both forces.
    t1, t2 = math.radians(47.4604), math.radians(116.5337)
    m = hold_margin(DESIGN, [t1, t1], [t2, t2], [10.46, 6.0])
    assert m[0] < 0 < m[1]
    assert hold_margin(DESIGN, [t1], [t2], [np.inf])[0] == -1.0


def test_dims_eval_hold_flag():
    # `cadgen dims eval --hold` applies the rule with the template's own torques; without it the
    # bands are the closing geometry's (what the dims search optimizes).
    path = str(Path(__file__).parent / "data" / "band-bottom-slip.toml")
    bands = {}
    for flags in ([], ["--hold"]):
        result = CliRunner().invoke(cli, ["dims", "eval", path, "--json", *flags])
        assert result.exit_code == 0, result.output
        objs = {o["name"]: o for o in json.loads(result.output)["objects"]}
        bands[bool(flags)] = objs["rectangle 90x60"]["depth_band_mm"][0]
    assert bands[False] == pytest.approx(28.46, abs=0.01) and bands[True] == pytest.approx(30.46, abs=0.01)
