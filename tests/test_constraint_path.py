"""The constraint tendon's coupling from its channel ends, against hand-computed cases."""

import math

import numpy as np
import pytest

from cadgen.design import design_from_dict, load_design
from cadgen.errors import DesignError, StageError
from cadgen.geometry.constraint_path import Groove, check_constraint, span, taut_set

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


# --------------------------------------------------------------------------------------------
# Grooves (the cams' sectors, on the body carrying them) and the gate


def _tied_both() -> dict:
    return {"palm": _rim(200.0), "proximal_j1": (6.0, RC), "proximal_j2": (-5.0, RC), "distal": _rim(-60.0)}


def _design(limit_deg: float = 2.0):
    tables = load_design("templates/default.toml").to_dict()
    tables["fabrication"]["max_constraint_error_deg"] = limit_deg
    tables["mandrels"]["constraint_r_mm"] = RC
    return design_from_dict(tables, "t.toml")


def test_grooves_covering_every_contact_arc_keep_the_line_wrapped():
    # J1's cam on the palm, groove 100..210 deg (the arcs run from 90 + theta1 to the tie at 200);
    # J2's on the distal link, groove -70..100 deg in its frame (90 - theta2 down to the tie at -60).
    grooves = {"J1": Groove("proximal", math.radians(100.0), math.radians(210.0)),
               "J2": Groove("distal", math.radians(-70.0), math.radians(100.0))}
    out = taut_set(_tied_both(), RC, THETA1, OPEN, grooves)
    assert out["wraps_everywhere"] and out["max_parallel_error_deg"] == pytest.approx(0.0, abs=1e-6)
    assert out["cams"] == {"J1": {"body": "palm", "groove_deg": [100.0, 210.0]},
                           "J2": {"body": "distal link", "groove_deg": [-70.0, 100.0]}}
    assert not any(r["off_groove_j1"] or r["off_groove_j2"] for r in out["poses"])
    check_constraint(_design(), out)  # passes: no exception


def test_a_groove_on_the_wrong_body_is_left_by_the_line():
    # J1's sector 105..205 deg covers every contact arc on the palm (90 + theta1 up to the tie at
    # 200 deg). Carried by the proximal link instead, the arc in that link's frame starts at
    # 90 deg at every pose (the line leaves along the link at y = rc): it lies off the groove
    # everywhere, and the gate names J1 although the full-disc sum would read 90 deg.
    for body, off in (("proximal", False), ("distal", True)):
        grooves = {"J1": Groove(body, math.radians(105.0), math.radians(205.0))}
        out = taut_set(_tied_both(), RC, THETA1, OPEN, grooves)
        assert [r["off_groove_j1"] for r in out["poses"]] == [off] * len(THETA1)
        assert out["max_parallel_error_deg"] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(StageError) as exc:
        check_constraint(_design(), out)
    msg = str(exc.value)
    assert "constraint tendon at J1" in msg and "runs off its cam's groove" in msg and "\n" not in msg


def test_the_gate_refuses_a_line_that_runs_free_past_a_joint():
    # Straight channel ends at J1 (as routed before the cams carried the line): the chord's arm is
    # not rc, the held sum drifts by more than 2 deg and the gate names J1 and the field.
    ends = {"palm": (-4.0, RC), "proximal_j1": (6.0, RC), "proximal_j2": (-5.0, RC), "distal": _rim(-60.0)}
    out = taut_set(ends, RC, THETA1, OPEN)
    with pytest.raises(StageError) as exc:
        check_constraint(_design(), out)
    msg = str(exc.value)
    assert "constraint tendon at J1" in msg and "does not wrap its cam" in msg
    assert "fabrication.max_constraint_error_deg = 2" in msg and "\n" not in msg
    # The tolerance is the design's: a limit above the worst error lets the same line through.
    check_constraint(_design(out["max_parallel_error_deg"] + 0.01), out)


def test_max_constraint_error_deg_is_validated_in_one_line():
    tables = load_design("templates/default.toml").to_dict()
    assert load_design("templates/default.toml").fabrication.max_constraint_error_deg == 2.0
    tables["fabrication"]["max_constraint_error_deg"] = -1.0
    with pytest.raises(DesignError) as exc:
        design_from_dict(tables, "bad.toml")
    msg = str(exc.value)
    assert "fabrication.max_constraint_error_deg = -1: must be between 0 and 45" in msg and "\n" not in msg
