"""The constraint tendon's coupling from its channel ends, against hand-computed cases."""

import math

import numpy as np
import pytest

from cadgen.geometry.constraint_path import span, taut_set

RC = 3.0
OPEN = (math.radians(20.0), math.radians(70.0))
THETA1 = np.radians(np.arange(20.0, 100.0 + 1e-9, 10.0))


def _rim(deg: float) -> tuple[float, float]:
    return RC * math.cos(math.radians(deg)), RC * math.sin(math.radians(deg))


def test_a_line_tied_on_both_cams_holds_the_sum_at_90_deg():
    # Tied on J1's cam at 200 deg and on J2's (distal) cam at -60 deg, the line wraps both cams
    # from its tie to the inner tangent of the proximal link's channel: its length is
    # c - rc (theta1 + theta2), the exact constraint of the model.
    ends = {"palm": _rim(200.0), "proximal_j1": (6.0, RC), "proximal_j2": (-5.0, RC), "distal": _rim(-60.0)}
    out = taut_set(ends, RC, THETA1, OPEN)
    assert out["unresolved_poses"] == 0 and out["wraps_everywhere"]
    assert out["max_parallel_error_deg"] == pytest.approx(0.0, abs=1e-6)
    assert out["arm_range_mm"] == {"J1": [RC, RC], "J2": [RC, RC]}
    # The wrapped length by hand at the open pose: J1 arc 200 - (90 + 20) deg, run 6 to the
    # channel; J2 run 5 from the channel, arc 90 - (-60 + 70) deg.
    by_hand = RC * math.radians(200.0 - 110.0) + 6.0 + 5.0 + RC * math.radians(90.0 - 10.0)
    assert out["cut_length_span_mm"] == pytest.approx(by_hand, abs=1e-6)


def test_a_free_span_at_j1_moves_the_sum_by_its_chord():
    # J1's span runs straight between channel ends (-4, rc) and (6, rc) on the link: it lifts off
    # the cam as theta1 grows, so its length is the chord |A - R(theta1) B|; J2 is tied on its cam
    # (length c - rc theta2). Taut again where chord(theta1) - chord(open) = rc (theta2 - theta2_open).
    a, b = (-4.0, RC), (6.0, RC)
    ends = {"palm": a, "proximal_j1": b, "proximal_j2": (-5.0, RC), "distal": _rim(-60.0)}
    out = taut_set(ends, RC, THETA1, OPEN)

    def chord(t):
        bx, by = b[0] * math.cos(t) - b[1] * math.sin(t), b[0] * math.sin(t) + b[1] * math.cos(t)
        return math.hypot(bx - a[0], by - a[1])

    for row, t1 in zip(out["poses"], THETA1):
        t2 = OPEN[1] + (chord(t1) - chord(OPEN[0])) / RC
        assert row["sum_deg"] == pytest.approx(math.degrees(t1 + t2), abs=1e-6)
        assert row["wraps_j1"] is False and row["wraps_j2"] is True
    assert not out["wraps_everywhere"]
    assert out["max_parallel_error_deg"] > 1.0  # the chord's arm is not rc: the sum drifts


def test_span_wraps_only_when_the_straight_line_would_pass_inside_the_cam():
    # From (-5, rc) to (5, rc) turned by theta: at theta < 0 the straight line would pass inside
    # the cam, so the line wraps it (arm rc); at theta > 0 it runs straight, farther than rc.
    length, arm, wrapped = span((-5.0, RC), (5.0, RC), math.radians(-20.0), RC)
    assert wrapped and arm == pytest.approx(RC)
    length, arm, wrapped = span((-5.0, RC), (5.0, RC), math.radians(20.0), RC)
    assert not wrapped and arm > RC
    bx, by = 5.0 * math.cos(math.radians(20)) - RC * math.sin(math.radians(20)), \
        5.0 * math.sin(math.radians(20)) + RC * math.cos(math.radians(20))
    assert length == pytest.approx(math.hypot(bx + 5.0, by - RC))
