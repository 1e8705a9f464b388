"""The kinetic model against hand-derived values and finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cadgen.design import KINETIC_PARAMS, load_design
from cadgen.kinetics.cost import CostConfig, cndist, cost, design_lengths, dist, evaluate_design
from cadgen.kinetics.finger import pose_set
from cadgen.kinetics.tendon import TWO_PI, _sweep, capstan, string_past_disc
from cadgen.kinetics.torques import contact_torque_direction, joint_torques
from cadgen.optimize.problems import default_bounds, kinetic_violation

from .conftest import TEMPLATES

PAPER = load_design(TEMPLATES / "velo-paper.toml")


def rotate(x, y, angle):
    c, s = math.cos(angle), math.sin(angle)
    return x * c - y * s, x * s + y * c


# ---- the string past one disc -------------------------------------------------------------

def test_wrapped_string_has_the_mandrel_radius_as_moment_arm():
    # A and B below the top of a 3 mm disc: the string must go over the top, touching it.
    seg = string_past_disc(-10.0, 1.0, 12.0, 0.5, 0.0, 0.0, 3.0)
    assert bool(seg.wrapped)
    assert float(seg.arm) == pytest.approx(3.0, abs=1e-12)


def test_straight_segment_arm_is_the_perpendicular_distance():
    # Line y = 5 from (-10, 5) to (10, 5) passes 5 mm from O, which lies on its right.
    seg = string_past_disc(-10.0, 5.0, 10.0, 5.0, 0.0, 0.0, 1.0)
    assert not bool(seg.wrapped)
    assert float(seg.arm) == pytest.approx(5.0, abs=1e-12)
    # A slanted line: distance from O to the line through (-8, 2) and (6, 9).
    ax, ay, bx, by = -8.0, 2.0, 6.0, 9.0
    expected = abs((bx - ax) * (0 - ay) - (by - ay) * (0 - ax)) / math.hypot(bx - ax, by - ay)
    seg = string_past_disc(ax, ay, bx, by, 0.0, 0.0, 0.5)
    assert float(seg.arm) == pytest.approx(expected, rel=1e-12)
    assert float(seg.length) == pytest.approx(math.hypot(bx - ax, by - ay), rel=1e-12)


def test_wrapped_length_is_tangents_plus_arc():
    # Symmetric case: A = (-d, 0) rotated, B mirrored; tangents sqrt(d^2 - r^2), arc r * wrap.
    r, d = 2.0, 10.0
    seg = string_past_disc(-d, 0.0, d, 0.0, 0.0, 0.0, r)
    beta = math.acos(r / d)
    wrap = math.pi - 2 * beta
    assert float(seg.wrap) == pytest.approx(wrap, rel=1e-12)
    assert float(seg.length) == pytest.approx(2 * math.sqrt(d * d - r * r) + r * wrap, rel=1e-12)


def test_wrap_and_release_happen_at_the_analytic_angle():
    # A fixed at distance d; B at distance d rotates about O (flexion, counter-clockwise).
    # For equal distances the chord AB is tangent to the disc when d cos(sweep / 2) = r, so the
    # string leaves the mandrel when the clockwise sweep from A to B equals 2 acos(r / d).
    r, h, a = 2.0, 1.0, 10.0
    d = math.hypot(a, h)
    ax, ay = -a, h
    sweep0 = math.pi - 2 * math.atan2(h, a)  # clockwise angle from A to B at theta = 0
    theta_release = sweep0 - 2 * math.acos(r / d)
    for theta, wrapped in ((theta_release - 1e-6, True), (theta_release + 1e-6, False)):
        bx, by = rotate(a, h, theta)
        seg = string_past_disc(ax, ay, bx, by, 0.0, 0.0, r)
        assert bool(seg.wrapped) is wrapped
    # At release the arm is continuous: r on both sides.
    bx, by = rotate(a, h, theta_release + 1e-9)
    assert float(string_past_disc(ax, ay, bx, by, 0.0, 0.0, r).arm) == pytest.approx(r, abs=1e-6)


def test_string_is_forced_to_its_side_of_the_disc():
    # A line passing below O (O on its left) must still go over the top: arm = +r.
    seg = string_past_disc(-10.0, -4.0, 10.0, -4.0, 0.0, 0.0, 1.5)
    assert bool(seg.wrapped)
    assert float(seg.arm) == pytest.approx(1.5)


def test_capstan_loss_for_a_known_angle():
    assert float(capstan(math.pi / 2, 0.3)) == pytest.approx(math.exp(-0.3 * math.pi / 2), rel=1e-15)


# ---- the finger ---------------------------------------------------------------------------

def _straight_finger():
    """A finger straight along +x (theta = 0) whose flexor runs parallel to it at y = 3 mm."""
    L = (40.0, 50.0, 40.0)
    p = np.array(PAPER.kinetic_vector())
    named = dict(zip(KINETIC_PARAMS, p))
    named.update(t0x=-10.0, t0y=3.0, t1x=-40.0, t1y=3.0, t2x=-10.0, t2y=3.0, t3x=-30.0, t3y=3.0,
                 r1=1.0, r2=1.0)
    return np.array([named[n] for n in KINETIC_PARAMS]), np.array(L)


def test_friction_at_t0_is_the_capstan_factor_of_the_turn():
    # The tendon arrives travelling +y and leaves t0 along +x: a 90 degree turn, nothing else
    # changes direction before the proximal joint, so the moving-regime torque at J1 is the
    # frictionless one times exp(-mu pi / 2). Everything is straight, so at J2 too.
    p, L = _straight_finger()
    tq = joint_torques(p, L, [0.0], [0.0], mu=0.3, entry=(0.0, 1.0))
    assert float(tq.free1[0, 0]) == pytest.approx(3.0)
    assert float(tq.free2[0, 0]) == pytest.approx(3.0)
    assert float(tq.fric1[0, 0] / tq.free1[0, 0]) == pytest.approx(math.exp(-0.3 * math.pi / 2))
    assert float(tq.fric2[0, 0] / tq.free2[0, 0]) == pytest.approx(math.exp(-0.3 * math.pi / 2))
    # Frictionless entry along the tendon: no loss at all.
    tq = joint_torques(p, L, [0.0], [0.0], mu=0.3, entry=(1.0, 0.0))
    assert float(tq.fric1[0, 0]) == pytest.approx(3.0)


def test_passive_torques_by_hand():
    p, L = _straight_finger()
    named = dict(zip(KINETIC_PARAMS, p))
    th1, th2 = 0.3, 0.2  # from an open pose at (0, 0)
    tq = joint_torques(p, L, [th1], [th2], mu=0.3, open_theta=(0.0, 0.0))
    stretch = named["dl"] + named["r1"] * th1 + named["r2"] * th2
    f_ext = named["kl"] * stretch
    assert float(tq.extensor_force[0, 0]) == pytest.approx(f_ext)
    assert float(tq.passive1[0, 0]) == pytest.approx(-named["k1"] * (named["pretension1"] + th1) - f_ext * named["r1"])
    assert float(tq.passive2[0, 0]) == pytest.approx(-named["k2"] * (named["pretension2"] + th2) - f_ext * named["r2"])


def test_extensor_never_pushes():
    p, L = _straight_finger()
    named = dict(zip(KINETIC_PARAMS, p))
    named["dl"] = 0.0
    q = np.array([named[n] for n in KINETIC_PARAMS])
    tq = joint_torques(q, L, [-0.5], [0.0], mu=0.3, open_theta=(0.0, 0.0))
    assert float(tq.extensor_force[0, 0]) == 0.0


def _random_designs(rng, n):
    b = default_bounds(PAPER)
    lo = np.array([b[k][0] for k in KINETIC_PARAMS])
    hi = np.array([b[k][1] for k in KINETIC_PARAMS])
    return lo + rng.random((n, len(KINETIC_PARAMS))) * (hi - lo)


def test_flexor_torque_is_minus_dL_dtheta():
    rng = np.random.default_rng(7)
    P = _random_designs(rng, 200)
    L = design_lengths(PAPER)
    th1 = rng.uniform(0.2, 1.8, 200)[:, None]
    th2 = rng.uniform(-0.3, 1.6, 200)[:, None]
    h = 1e-6
    tq = joint_torques(P, L, th1, th2, mu=0.0)

    def length(a, b):
        return joint_torques(P, L, a, b, mu=0.0).flexor_length

    d1 = -(length(th1 + h, th2) - length(th1 - h, th2)) / (2 * h)
    d2 = -(length(th1, th2 + h) - length(th1, th2 - h)) / (2 * h)
    # Skip the measure-zero set of designs sitting right at a wrap/release transition.
    smooth = np.abs(d1 - tq.free1) < 1e-3
    assert smooth.mean() > 0.97
    np.testing.assert_allclose(tq.free1[smooth], d1[smooth], atol=1e-5)
    smooth2 = np.abs(d2 - tq.free2) < 1e-3
    assert smooth2.mean() > 0.97
    np.testing.assert_allclose(tq.free2[smooth2], d2[smooth2], atol=1e-5)


def test_contact_torque_direction_by_hand():
    # Fingertip pose theta2 = 30 deg: distal contact moments L1 cos(30) + L2/2 and L2/2.
    L1, L2 = 65.0, 53.0
    e1, e2 = contact_torque_direction(math.radians(30), L1, L2, proximal_contact=False)
    v = np.array([L1 * math.cos(math.radians(30)) + L2 / 2, L2 / 2])
    np.testing.assert_allclose([float(e1), float(e2)], v / np.linalg.norm(v))
    e1, e2 = contact_torque_direction(math.radians(30), L1, L2, proximal_contact=True)
    v[0] += L1 / 2
    np.testing.assert_allclose([float(e1), float(e2)], v / np.linalg.norm(v))


# ---- metrics and S ------------------------------------------------------------------------

def test_cndist_is_zero_on_the_bisector_and_one_on_an_edge():
    a, b = np.array([0.0, -1.0]), np.array([1.0, -0.5])
    m = a / np.linalg.norm(a) + b / np.linalg.norm(b)
    assert float(cndist(*m, *a, *b)) == pytest.approx(0.0, abs=1e-15)
    assert float(cndist(*(3 * a), *a, *b)) == pytest.approx(1.0, rel=1e-12)
    assert float(cndist(*(0.2 * b), *a, *b)) == pytest.approx(1.0, rel=1e-12)
    assert float(cndist(-1.0, 0.0, *a, *b)) > 1.0  # outside the cone


def test_dist_scales_with_w():
    assert float(dist(1.0, 0.0, 1.0, 0.0, 1e-3)) == 0.0
    theta = 0.01
    expected = ((1 - math.cos(theta)) / 1e-3) ** 2
    assert float(dist(math.cos(theta), math.sin(theta), 1.0, 0.0, 1e-3)) == pytest.approx(expected)


def test_term_count_and_labels_follow_alg1():
    cfg = CostConfig.from_model(PAPER.model)
    assert cfg.n_terms == 4 * 11 + 3 * 7 == 65
    labels = cfg.term_labels()
    assert labels[0][:2] == ("fingertip", pytest.approx(20.0))
    assert labels[0][2] == pytest.approx(70.0)
    assert [lab[3] for lab in labels[:4]] == ["closing", "enveloping", "holding", "opening"]
    assert [lab[3] for lab in labels[-3:]] == ["closing", "holding", "opening"]
    assert labels[-1][1] == pytest.approx(85.0) and labels[-1][2] == pytest.approx(10.0)


def test_pose_sets_follow_the_rules():
    ps = pose_set(PAPER.model)
    ft = ps.kind == 0
    np.testing.assert_allclose(ps.theta1[ft] + ps.theta2[ft], math.pi / 2)
    np.testing.assert_allclose(ps.theta2[~ft], math.pi - 2 * ps.theta1[~ft])
    assert ps.n_fingertip == 11 and ps.n_enveloping == 7


def test_s_is_the_norm_of_the_terms():
    ev = evaluate_design(PAPER)
    values = np.array([t.value for t in ev.terms])
    assert ev.S == pytest.approx(float(np.sqrt(np.sum(values ** 2))))


def test_window_mode_worst_is_at_least_the_nominal_closing_term():
    import dataclasses

    wide = PAPER.replace(model=dataclasses.replace(PAPER.model, close_window=(0.7, 1.4),
                                                   close_window_samples=5))
    nominal = evaluate_design(PAPER)
    windowed = evaluate_design(wide)
    for a, b in zip(nominal.terms, windowed.terms):
        if a.regime == "closing":
            assert b.value >= a.value - 1e-12
        else:
            assert b.value == pytest.approx(a.value)


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=1, max_value=40), st.integers(min_value=0, max_value=2**31 - 1))
def test_batch_equals_one_by_one(n, seed):
    rng = np.random.default_rng(seed)
    P = _random_designs(rng, n)
    cfg = CostConfig.from_model(PAPER.model)
    L = design_lengths(PAPER)
    s_batch, t_batch = cost(P, L, cfg, chunk=7)
    for i in range(n):
        s_one, t_one = cost(P[i], L, cfg)
        np.testing.assert_allclose(t_one[0], t_batch[i], rtol=1e-12, atol=1e-12)
        assert s_one[0] == pytest.approx(s_batch[i], rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=0, max_value=2**31 - 1))
def test_s_is_finite_and_non_negative_for_valid_designs(seed):
    rng = np.random.default_rng(seed)
    P = _random_designs(rng, 64)
    valid = kinetic_violation(P, PAPER) == 0
    s, terms = cost(P[valid], design_lengths(PAPER), CostConfig.from_model(PAPER.model))
    assert np.all(np.isfinite(s)) and np.all(s >= 0)
    assert np.all(np.isfinite(terms)) and np.all(terms >= 0)


def test_closing_force_window_brackets_the_forces_whose_closing_terms_pass():
    import dataclasses

    from cadgen.kinetics.cost import closing_force_window
    from cadgen.optimize.engine import minimize
    from cadgen.optimize.problems import kinetic_problem

    # A design whose closing terms pass somewhere: a search for S alone finds one quickly.
    plain = PAPER.replace(behaviour=dataclasses.replace(PAPER.behaviour, require=False))
    search = kinetic_problem(plain)
    good = search.design_for(minimize(search.problem, method="cmaes", max_evals=8000, seed=0).x)
    window = closing_force_window(good)
    assert window is not None and window[0] <= good.model.f_close_n <= window[1]

    def worst_closing(force):
        d = good.replace(model=dataclasses.replace(good.model, f_close_n=force))
        return max(t.value for t in evaluate_design(d).terms if t.regime == "closing")

    assert worst_closing(window[0]) < 1 and worst_closing(window[1]) < 1
    assert worst_closing(window[0] - 0.02 * good.model.f_close_n) >= 1 or window[0] <= 0.2 * 5.4 + 1e-9
    assert worst_closing(window[1] + 0.02 * good.model.f_close_n) >= 1 or window[1] >= 3 * 5.4 - 1e-9
    assert closing_force_window(PAPER) is None  # Table II's closing terms fail at every force 1-16 N


def test_sweep_is_np_mod_value_for_value():
    """The string's sweep angle replaces np.mod(alpha_a - alpha_b, 2 pi) for differences of
    arctan2 angles: the same float64 values (and signs of zero) on random and special angles."""
    rng = np.random.default_rng(3)
    a = np.arctan2(rng.normal(size=200_000), rng.normal(size=200_000))
    b = np.arctan2(rng.normal(size=200_000), rng.normal(size=200_000))
    special = np.array([np.pi, -np.pi, 0.0, -0.0, np.nextafter(np.pi, 0), -np.nextafter(np.pi, 0),
                        1e-300, -1e-300, np.nan])
    a = np.concatenate([a, np.repeat(special, special.size)])
    b = np.concatenate([b, np.tile(special, special.size)])
    ref, new = np.mod(a - b, TWO_PI), _sweep(a - b)
    assert np.array_equal(ref, new, equal_nan=True)
    assert np.array_equal(np.signbit(ref), np.signbit(new))
