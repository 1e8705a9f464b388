"""The search stages' shortcuts give bit for bit what the plain formulas give: the closing's
masked arc functions, the band score without lever ratios, the cost's per-search constants and
the closing-force window's shared flexor path, the palm point computed once per design, and the
joint positions computed once per pose."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from cadgen.design import load_design
from cadgen.dimensions.closing import (TWO_PI, Polys, _capsule_on_axis, _capsules_on_axis, _mod2pi, _relative,
                                      arc_entry)
from cadgen.dimensions.coverage import open_theta1, prepare, simulate_entries
from cadgen.dimensions.objects import paper_object_space
from cadgen.kinetics.cost import CostConfig, _unit, closing_force_window, cone, cost_constants, cost_terms, design_lengths
from cadgen.kinetics.finger import ENVELOPING, FINGERTIP
from cadgen.kinetics.tendon import string_past_disc
from cadgen.kinetics.torques import contact_torque_direction, flexor_path, routing_points

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "templates" / "default.toml"
KINETIC = ROOT / "tests" / "data" / "kinetics-result.toml"


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _arc_entry_plain(rel, radius, theta0, poly):
    """arc_entry as it was written before the masks: every arc cosine and arc tangent computed."""
    dx, dy, dist, alpha = rel
    r = poly.rho
    kappa = (radius * radius + dist * dist - r * r) / (2.0 * radius * dist)
    cos = np.clip(kappa, -1.0, 1.0)
    rot = np.where(cos == kappa, _mod2pi(alpha - np.arccos(cos) - theta0), np.inf)
    best = rot.min(axis=0)
    if len(dist) < 2:
        return best
    ux, uy, length = poly.ux, poly.uy, poly.length
    qx = dx + r * uy
    qy = dy - r * ux
    b = ux * qx + uy * qy
    disc = b * b - (qx * qx + qy * qy - radius * radius)
    root = np.sqrt(np.maximum(disc, 0.0))
    good = disc >= 0
    for s in (-b - root, -b + root):
        rot = np.arctan2(qy + s * uy, qx + s * ux) - theta0
        rot = np.where(good & (s >= 0) & (s <= length), np.where(rot < 0, rot + TWO_PI, rot), np.inf)
        np.minimum(best, rot.min(axis=0), out=best)
    return best


def test_arc_entry_with_masks_equals_the_plain_formula():
    """Circles, rounded polygons up to the maps' 64-gons, pivots per case and shared (offsets
    broadcast along the depths), scalar and per-case radii and start angles, directions given
    or left to arc_entry: some discs and edges crossed, others missed."""
    rng = np.random.default_rng(3)
    K, D = 23, 41
    crossed = total = 0
    for m in (1, 4, 6, 64):
        ang = np.sort(rng.uniform(-np.pi / 2, np.pi / 2, (K, m)), axis=1)
        size = rng.uniform(10, 40, (K, 1))
        poly = Polys.make(size * np.cos(ang), size * np.sin(ang), rng.uniform(0.5, 6, K))
        cy = rng.uniform(0, 60, (K, D))
        for px, py in ((rng.uniform(20, 80, (K, D)), rng.uniform(-30, 30, (K, D))), (37.5, 0.0)):
            rel = _relative(px, py, poly, cy)
            bare = _relative(px, py, poly, cy, directions=False)
            assert bare[3] is None and all(_same(a, b) for a, b in zip(bare[:3], rel[:3]))
            # Radii at random, and tangent to a vertex disc from inside and outside (the
            # gathered path's reach test at its edge).
            tangent = (np.abs(rel[2][0] - poly.rho), rel[2][m // 2] + poly.rho)
            for radius in (15.0, 40.0, rng.uniform(5, 90, (K, D))) + tangent:
                for theta0 in (rng.uniform(-np.pi, np.pi, (K, D)), float(rng.uniform(-np.pi, np.pi))):
                    want = _arc_entry_plain(rel, radius, theta0, poly)
                    assert _same(arc_entry(rel, radius, theta0, poly), want)
                    assert _same(arc_entry(bare, radius, theta0, poly), want)
                    crossed += int(np.isfinite(want).sum())
                    total += want.size
    assert 0 < crossed < total  # some cases cross, some do not


def test_capsules_near_the_axis_equal_every_capsule():
    """Capsules far from x = 0, crossing it, touching it within rounding (end discs and segments
    at exactly their radius, vertical and horizontal segments), zero-length segments."""
    rng = np.random.default_rng(5)
    n = 4000
    radius = rng.uniform(0.5, 8, n)
    ux, uy = rng.uniform(-60, 60, n), rng.uniform(-60, 60, n)
    wx, wy = ux + rng.uniform(-30, 30, n), uy + rng.uniform(-30, 30, n)
    edge = rng.integers(0, 6, n)
    side = rng.choice([-1.0, 1.0], n)
    nudge = rng.choice([-1e-9, 0.0, 1e-9, 1e-4, 2e-3], n)
    ux = np.where(edge == 1, side * (radius + nudge), ux)  # an end disc tangent, within rounding
    wx = np.where(edge == 2, ux, wx)  # vertical
    wy = np.where(edge == 3, uy, wy)  # horizontal
    wx, wy = np.where(edge == 4, ux, wx), np.where(edge == 4, uy, wy)  # zero length
    wx = np.where(edge == 5, side * (radius + nudge), wx)
    ux = np.where(edge == 5, side * (radius + nudge + rng.uniform(0, 20, n)), ux)
    args = tuple(a.reshape(40, 100) for a in (ux, uy, wx, wy, radius))
    got, want = _capsules_on_axis(*args), _capsule_on_axis(*args)
    assert all(_same(g, w) for g, w in zip(got, want))
    reached = np.isfinite(want[0])
    assert 0 < reached.sum() < reached.size


def test_cases_without_lever_ratios_are_the_same_cases():
    design = load_design(DEFAULT)
    prepared = prepare(paper_object_space())
    kw = dict(tol_mm=0.5, dense_all=True)
    full = simulate_entries(design.dimension_vector(), open_theta1(design), prepared, **kw)
    fast = simulate_entries(design.dimension_vector(), open_theta1(design), prepared, lever_ratio=False, **kw)
    for f in dataclasses.fields(full):
        if f.name != "lever_ratio":
            assert _same(getattr(fast, f.name), getattr(full, f.name)), f.name
    assert np.all(np.isnan(fast.lever_ratio)) and np.any(np.isfinite(full.lever_ratio))


def test_cost_constants_equal_the_per_batch_formulas():
    """The constants as cost_terms computed them for every batch: tau_eq broadcast to the
    batch's shape before the cones were formed."""
    design = load_design(KINETIC)
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    lengths = design_lengths(design)
    n = 7
    ft, en = ps.kind == FINGERTIP, ps.kind == ENVELOPING
    eq1, eq2 = contact_torque_direction(ps.theta2[None, :], lengths[1], lengths[2], proximal_contact=en[None, :])
    eq1, eq2 = np.broadcast_to(eq1, (n, ps.theta1.size)), np.broadcast_to(eq2, (n, ps.theta1.size))
    ft_idx, en_idx = np.flatnonzero(ft), np.flatnonzero(en)
    k = cost_constants(cfg, lengths)
    for got, want in zip(k.contact_cone, cone(1.0, 0.0, eq1[:, ft_idx], eq2[:, ft_idx])):
        assert _same(np.broadcast_to(got, np.shape(want)), want)
    for got, want in zip(k.eq_unit, _unit(eq1[:, en_idx], eq2[:, en_idx])):
        assert _same(np.broadcast_to(got, np.shape(want)), want)
    P = np.array(design.kinetic_vector())[None, :] * np.linspace(0.9, 1.1, n)[:, None]
    assert _same(cost_terms(P, lengths, cfg, constants=k), cost_terms(P, lengths, cfg))


def test_closing_force_window_equals_a_path_per_force():
    design = load_design(KINETIC)
    p = np.array(design.kinetic_vector())
    factors = np.arange(0.2, 3.0001, 0.01)
    model = dataclasses.replace(design.model, close_window=(1.0, 1.0), close_window_samples=1)
    base = CostConfig.from_model(model)
    closing = [i for i, lab in enumerate(base.term_labels()) if lab[3] == "closing"]
    worst = np.array([np.max(cost_terms(p[None, :], design_lengths(design),
                                        dataclasses.replace(base, f_close=(float(design.model.f_close_n * f),)))[0][closing])
                      for f in factors])
    ok = worst < 1.0
    i = int(np.argmin(worst))
    lo = hi = i
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    f = design.model.f_close_n
    assert closing_force_window(design) == (float(f * factors[lo]), float(f * factors[hi]))


def test_string_with_a_fixed_end_equals_the_string_with_that_end_at_every_pose():
    rng = np.random.default_rng(8)
    n, p = 9, 37
    ax, ay = rng.uniform(-20, 5, (n, 1)), rng.uniform(-6, 6, (n, 1))
    bx, by = rng.uniform(-10, 40, (n, p)), rng.uniform(-10, 40, (n, p))
    r = rng.uniform(1, 5, (n, 1))
    one = string_past_disc(ax, ay, bx, by, 0.5, -0.25, r)
    every = string_past_disc(np.repeat(ax, p, axis=1), np.repeat(ay, p, axis=1), bx, by, 0.5, -0.25, r)
    assert one.wrapped.any() and not one.wrapped.all()
    for name in ("arm", "wrap", "wrapped", "length", "ua_x", "ua_y", "ub_x", "ub_y"):
        assert _same(getattr(one, name), getattr(every, name)), name


def test_flexor_path_and_routing_points_with_shared_lengths_equal_per_design_lengths():
    """Lengths (3,) give the joints once per pose; (N, 3) lengths (all equal) once per design and
    pose, the former way: the same values. Poses of both signs of theta1 (the palm point is then
    computed at every pose) and of one sign."""
    design = load_design(KINETIC)
    base = np.array(design.kinetic_vector())
    P = base + 0.03 * np.abs(base) * np.random.default_rng(4).standard_normal((6, base.size))
    lengths = design_lengths(design)
    each = np.repeat(lengths[None, :], len(P), axis=0)
    kw = dict(entry=design.model.flexor_entry, open_theta=(0.1, 0.2))
    for th1 in (np.radians([10.0, 30.0, 30.0, 55.0, 80.0]), np.radians([-5.0, 0.0, 30.0, 55.0, 80.0])):
        th2 = np.radians([80.0, 60.0, 75.0, 35.0, 10.0])
        a, b = flexor_path(P, lengths, th1, th2, **kw), flexor_path(P, each, th1, th2, **kw)
        for f in dataclasses.fields(a):
            assert _same(getattr(a, f.name), getattr(b, f.name)), f.name
        (j1a, j2a, pa), (j1b, j2b, pb) = routing_points(P, lengths, th1, th2), routing_points(P, each, th1, th2)
        assert _same(j1a, j1b) and _same(j2a[0], j2b[0]) and _same(j2a[1], j2b[1])
        for u, v in zip(pa, pb):
            assert _same(u[0], v[0]) and _same(u[1], v[1])


def test_palm_point_once_per_design_equals_the_point_at_every_pose():
    from cadgen.kinetics.torques import _palm_point

    rng = np.random.default_rng(6)
    j1x, t0x, t0y = np.array([[21.5]]), rng.uniform(-20, 0, (5, 1)), rng.uniform(-4, 4, (5, 1))
    t0x[0, 0] = -21.5  # j1x + t0x = 0: the sign of 0 * theta1 would show
    for th1 in (np.radians([[10.0, 40.0, 80.0]]), np.radians([[-10.0, -40.0]]), np.radians([[-10.0, 0.0, 40.0]]),
                np.array([[0.0, -0.0, 0.3]])):
        got = _palm_point(j1x, t0x, t0y, th1)
        want = (j1x + t0x + 0.0 * th1, t0y + 0.0 * th1)
        for g, w in zip(got, want):
            assert _same(np.broadcast_to(g, w.shape), w)


def test_span_wrap_equals_np_mod():
    from cadgen.kinetics.spans import _wrap

    rng = np.random.default_rng(9)
    edges = np.array([-2 * np.pi, -np.pi, -0.0, 0.0, np.pi, 2 * np.pi, 3 * np.pi, np.nextafter(3 * np.pi, 0),
                      -3 * np.pi, np.nextafter(-3 * np.pi, 0), np.nextafter(np.pi, 0), np.nextafter(-np.pi, 0)])
    for a in (rng.uniform(-3 * np.pi, 3 * np.pi, (8, 50)), edges[None, :],
              np.concatenate([edges, [7 * np.pi, -5 * np.pi]])[None, :],  # beyond the fast range
              np.concatenate([edges, [np.nan]])[None, :]):
        assert _same(_wrap(a), (a + np.pi) % (2.0 * np.pi) - np.pi)


def test_closing_forces_at_once_equal_the_loop_over_forces():
    """The closing terms (worst and mean over the window) and the closes-parallel margin with the
    window's forces along one axis, against the former loop over the forces."""
    from cadgen.kinetics.behaviour import _norm, behaviour_margins, behaviour_poses
    from cadgen.kinetics.cost import cone_distance
    from cadgen.kinetics.torques import torques_at

    design = load_design(KINETIC)
    base = np.array(design.kinetic_vector())
    P = base + 0.05 * np.abs(base) * np.random.default_rng(12).standard_normal((11, base.size))
    lengths = design_lengths(design)
    for mode in ("worst", "mean"):
        cfg = CostConfig.from_model(dataclasses.replace(design.model, close_window_mode=mode))
        assert len(cfg.f_close) > 1
        ps = cfg.poses
        kw = dict(entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
        tq = torques_at(flexor_path(P, lengths, ps.theta1, ps.theta2, length=False, **kw), mu=cfg.mu)
        k = cost_constants(cfg, lengths)
        closing = None
        for f in cfg.f_close:
            c = cone_distance(*tq.moving(f), k.closing_cone)
            closing = c if closing is None else (np.maximum(closing, c) if mode == "worst" else closing + c)
        if mode == "mean":
            closing = closing / len(cfg.f_close)
        terms = cost_terms(P, lengths, cfg)
        col = [i for i, lab in enumerate(cfg.term_labels()) if lab[3] == "closing"]
        assert _same(terms[:, col], closing)

    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    bp = behaviour_poses(cfg)
    tq = torques_at(flexor_path(P, lengths, bp.path_theta1, bp.path_theta2, length=False, entry=cfg.entry,
                                open_theta=(ps.open_theta1, ps.open_theta2)), mu=cfg.mu)
    closes = None
    for f in cfg.f_close:
        c1, c2 = f * tq.fric1 + tq.passive1, f * tq.fric2 + tq.passive2
        n = _norm(c1, c2)
        m = np.min(np.minimum((c1 - c2) / n, -c2 / n), axis=1)
        closes = m if closes is None else np.minimum(closes, m)
    assert _same(behaviour_margins(P, lengths, cfg).closes_parallel, closes)


def test_string_past_disc_equals_the_plain_formulas():
    """Arm, wrap, length and both travel directions against the module docstring's formulas
    computed at every element (the straight length everywhere, sines and cosines everywhere)."""
    from cadgen.kinetics.tendon import _sweep

    rng = np.random.default_rng(10)
    n, p = 13, 29
    ax, ay = rng.uniform(-20, 5, (n, 1)), rng.uniform(-6, 6, (n, 1))
    bx, by = rng.uniform(-10, 40, (n, p)), rng.uniform(-10, 40, (n, p))
    ox, oy, r = 0.5, -0.25, rng.uniform(1, 5, (n, 1))
    got = string_past_disc(ax, ay, bx, by, ox, oy, r)
    pax, pay, pbx, pby = ax - ox, ay - oy, bx - ox, by - oy
    d_a = np.maximum(np.hypot(pax, pay), r * (1.0 + 1e-12))
    d_b = np.maximum(np.hypot(pbx, pby), r * (1.0 + 1e-12))
    alpha_a, alpha_b = np.arctan2(pay, pax), np.arctan2(pby, pbx)
    beta_a, beta_b = np.arccos(r / d_a), np.arccos(r / d_b)
    wrap = _sweep(alpha_a - alpha_b) - beta_a - beta_b
    wrapped = wrap > 0.0
    sx, sy = bx - ax, by - ay
    s_len = np.hypot(sx, sy)
    s_safe = np.where(s_len > 0.0, s_len, 1.0)
    ux, uy = sx / s_safe, sy / s_safe
    arm = np.where(wrapped, r, pbx * (-uy) - pby * (-ux))
    t_len = np.sqrt(d_a * d_a - r * r) + np.sqrt(d_b * d_b - r * r) + r * np.maximum(wrap, 0.0)
    assert wrapped.any() and not wrapped.all()
    assert _same(got.arm, arm) and _same(got.wrap, np.where(wrapped, wrap, 0.0)) and _same(got.wrapped, wrapped)
    assert _same(got.length, np.where(wrapped, t_len, s_len))
    for phi, gx, gy in ((alpha_a - beta_a, got.ua_x, got.ua_y), (alpha_b + beta_b, got.ub_x, got.ub_y)):
        assert _same(gx, np.where(wrapped, np.sin(phi), ux)) and _same(gy, np.where(wrapped, -np.cos(phi), uy))
