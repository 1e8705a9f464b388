"""The printed layout's rules in the searches agree with the build gate (cadgen.geometry.link_room,
the kinetic post-gap rule): hand-chosen cases on both sides of each boundary are built and gated,
and a sample of dimensions the dims search accepts builds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cadgen.design import KINETIC_PARAMS, load_design
from cadgen.dimensions.problem import apply_dimensions, dimension_bounds, dimension_violation
from cadgen.errors import StageError
from cadgen.geometry.assembly import bodies_with_mandrels, routing_bounds
from cadgen.geometry.channels import check_channel_walls, check_exit_posts, check_palm_flexor_layout
from cadgen.geometry.exits import FLANGE_MM, exits
from cadgen.geometry.link_room import base_clearance_mm, max_r1_for_pocket_mm, pocket_clearance_mm
from cadgen.geometry.mandrel import radius_limits
from cadgen.geometry.parts import geometry, palm
from cadgen.geometry.validate import check_interference, check_joint_walls, check_solid, to_trimesh
from cadgen.kinetics.cost import design_lengths
from cadgen.kinetics.spans import joint_samples, post_gap_violation
from cadgen.kinetics.travel import open_pose
from cadgen.optimize.problems import EXIT_SAMPLE_MARGIN_RAD, EXIT_SAMPLE_STEP_RAD, default_bounds
from cadgen.parts import assemble, hardware_for, layout_room, with_buildable_bounds, with_buildable_palm

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = load_design(ROOT / "templates" / "default.toml")


def _with(design, *, dims=None, **kinetic):
    """``design`` with new dimensions (routing scaled as the dims stage does) and kinetic values."""
    d = design if dims is None else apply_dimensions(design, dims)
    v = d.kinetic_vector()
    for name, value in kinetic.items():
        v[KINETIC_PARAMS.index(name)] = value
    return d.with_kinetic_vector(v)


def _dims(**changes):
    names = {"L0": 0, "w0": 1, "L1": 2, "w1": 3, "L2": 4, "w2": 5}
    x = DEFAULT.dimension_vector()
    for name, value in changes.items():
        x[names[name]] = value
    return x


# The pipeline's default-budget design of before these rules: a 5.53 mm palm with r1 = 2.74 mm.
@pytest.mark.parametrize("w0, r1, ok", [(5.53, 2.74, False), (7.0, 2.74, True), (5.53, 2.1, True)],
                         ids=["thin-palm-large-r1", "thicker-palm", "smaller-r1"])
def test_pocket_rule_agrees_with_the_gate(w0, r1, ok):
    design = _with(DEFAULT, dims=_dims(w0=w0), r1=r1)
    room = layout_room(design)
    clearance = float(pocket_clearance_mm(room, np.array([w0]), r1)[0])
    assert (clearance >= 0) == ok
    assert (r1 <= max_r1_for_pocket_mm(room, w0)) == ok
    hw = hardware_for(design)
    mesh = to_trimesh(palm(design, hw))
    if ok:
        check_channel_walls(design, hw, {"palm": mesh}, parts=("palm",))
    else:
        with pytest.raises(StageError, match="wall around the extensor spring pocket"):
            check_channel_walls(design, hw, {"palm": mesh}, parts=("palm",))


def test_kinetic_search_keeps_r1_to_what_the_pocket_allows():
    thin = apply_dimensions(DEFAULT, _dims(w0=5.53))
    room = layout_room(thin)
    hi = routing_bounds(thin, hardware_for(thin))["r1"][1]
    assert hi == pytest.approx(max_r1_for_pocket_mm(room, 5.53))
    assert 2.0 < hi < 2.74
    # A thick palm leaves r1 to what the printed J1 mandrel and the slot can carry.
    thick_hw = hardware_for(DEFAULT)
    carried = min(layout_room(DEFAULT).r1_layout_max_mm, radius_limits(DEFAULT, geometry(DEFAULT, thick_hw))["r1"][1])
    assert routing_bounds(DEFAULT, thick_hw)["r1"][1] == pytest.approx(carried)


@pytest.mark.parametrize("w1, ok", [(8.0, True), (13.0, False)])
def test_base_rule_agrees_with_the_gate(w1, ok):
    design = _with(DEFAULT, dims=_dims(w1=w1, L1=79.0))
    room = layout_room(design)
    d = design.dimensions
    clearance = float(base_clearance_mm(room, np.array([d.palm_thickness_mm]), np.array([w1]),
                                        np.array([d.proximal_length_mm]))[0])
    assert (clearance >= 0) == ok
    assembly = assemble(design)
    solids = {p.name: p.solid for p in assembly.printed}
    stop = [open_pose(design.model)]  # the open stop, where the link's corner is lowest
    if ok:
        assert check_interference(design, assembly.hardware, solids, poses=stop) < 1.0
    else:
        with pytest.raises(StageError, match="palm and proximal_link: the parts intersect"):
            check_interference(design, assembly.hardware, solids, poses=stop)


def test_dims_problem_refuses_what_the_rules_refuse():
    room = layout_room(DEFAULT)
    rows = np.array([_dims(), _dims(w0=5.0), _dims(w1=11.0, L0=45.0)])
    v = dimension_violation(DEFAULT, rows, room=room)
    assert v[0] == 0.0 and v[1] > 0.0 and v[2] > 0.0
    assert np.all(dimension_violation(DEFAULT, rows) == 0.0)  # the bar model alone lets them through


def test_sample_of_accepted_dimensions_builds():
    """Dimensions the dims search accepts (random rows of its box, feasible under its rules),
    with the template's kinetic values clipped into the kinetic search's box: every structural
    check of the gate passes (solids, exit posts, walls, interference over the joint ranges)."""
    start = with_buildable_palm(DEFAULT)
    room = layout_room(start)
    lo, hi = dimension_bounds(start)
    rng = np.random.default_rng(7)
    X = lo + rng.random((400, 6)) * (hi - lo)
    X = X[dimension_violation(start, X, room=room) <= 0.0][:3]
    assert len(X) == 3
    for x in X:
        d = with_buildable_bounds(apply_dimensions(start, x))
        box = default_bounds(d)
        v = [min(max(val, box[n][0]), box[n][1]) for n, val in zip(KINETIC_PARAMS, d.kinetic_vector())]
        d = d.with_kinetic_vector(v)
        assembly = assemble(d, with_drive=False)  # the fingers; which motor can pull them is not a layout rule
        hw = assembly.hardware
        check_palm_flexor_layout(d, hw)
        solids = {p.name: p.solid for p in assembly.printed}
        meshes = {n: check_solid(n, s) for n, s in solids.items()}
        check_exit_posts(d, hw, meshes)
        check_joint_walls(d, hw, meshes)
        check_channel_walls(d, hw, meshes)
        assert check_interference(d, hw, bodies_with_mandrels(d, assembly)) < 1.0


# The fixture run's kinetic result before the post rule: t2's and t3's posts met at theta2 = 90 deg.
COLLIDING = dict(zip(KINETIC_PARAMS, [-48.703, 6.188, -43.815, 4.966, -7.58, 2.207, -33.418, 3.565, 23.42, 1.48534,
                                      16.72, 1.80625, 1.332, 2.476, 3.201, 2.401]))
COLLIDING_DIMS = [80.943, 7.9, 75.034, 6.467, 42.136, 6.418]


def _post_gap(design) -> float:
    fab = design.fabrication
    th1, th2 = joint_samples(design.model, step_rad=EXIT_SAMPLE_STEP_RAD, margin_rad=EXIT_SAMPLE_MARGIN_RAD)
    return float(post_gap_violation(np.array([design.kinetic_vector()]), design_lengths(design), th1, th2,
                                    entry=design.model.flexor_entry,
                                    radius_mm=fab.min_bend_radius_mm + fab.tendon_diameter_mm / 2,
                                    tendon_d_mm=fab.tendon_diameter_mm, clearance_mm=fab.running_clearance_mm)[0])


def test_post_gap_rule_and_the_fitted_posts():
    assert _post_gap(DEFAULT) == 0.0
    design = _with(DEFAULT, dims=COLLIDING_DIMS, **COLLIDING)
    assert _post_gap(design) > 0.5  # the kinetic search refuses it
    # The printed posts are fitted apart (the gate then finds the arm it costs, or builds it).
    fab = design.fabrication
    ex = exits(design)
    apart = 2 * (ex["t2"].radius_mm + fab.tendon_diameter_mm / 2 + FLANGE_MM) + fab.running_clearance_mm
    L1 = design.dimensions.proximal_length_mm
    c2 = np.asarray(ex["t2"].centre) - [L1, 0.0]
    c3 = np.asarray(ex["t3"].centre)
    for th in np.radians(np.linspace(-10.0, 90.0, 51)):
        c, s = math.cos(th), math.sin(th)
        assert math.hypot(c3[0] * c - c3[1] * s - c2[0], c3[0] * s + c3[1] * c - c2[1]) >= apart - 1e-3
