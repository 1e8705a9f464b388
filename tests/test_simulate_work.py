"""The simulation always ends with an outcome: circles of the paper's range at the issue's force,
the closed-form circle contact, and the work cap."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions.contact import link_contacts
from cadgen.dimensions.objects import Profile
from cadgen.dimensions.shapes import polygon_sdf
from cadgen.kinetics.few_poses import FewPoseTorques
from cadgen.simulate import finger as finger_module
from cadgen.simulate import quasistatic
from cadgen.simulate.finger import FingerModel
from cadgen.simulate.quasistatic import simulate

from .conftest import ROOT

# The design `make gripper` produced before the engine's stall fix: the one whose 50 mm circle
# run did not finish in 3.5 CPU-minutes (rolling distal contact at its iteration limit).
PIPELINE_DESIGN = ROOT / "tests" / "data" / "pipeline-default.toml"


@pytest.mark.parametrize("diameter", [40, 50, 90])
def test_circles_at_40_n_end_enveloping_within_the_work_cap(diameter):
    design = load_design(PIPELINE_DESIGN)
    sim = simulate(design, f"circle:{diameter}", f_max_n=40.0)
    assert sim.outcome == "enveloping", sim.outcome_note
    assert len(sim.steps) == 2 * quasistatic.DEFAULT_STEPS + 1
    g = sim.grasp
    assert {"contact_proximal", "contact_distal"} <= set(g.active)
    assert g.converged and g.stable


def test_work_cap_ends_unresolved_with_the_force_reached(monkeypatch):
    monkeypatch.setattr(quasistatic, "MAX_SOLVER_ITERATIONS", 60)
    sim = simulate(load_design(PIPELINE_DESIGN), "circle:50", f_max_n=40.0)
    assert sim.outcome == "unresolved"
    assert "work cap of 60 iterations" in sim.outcome_note and " N on the loading ramp" in sim.outcome_note
    assert 1 <= len(sim.steps) < quasistatic.DEFAULT_STEPS
    assert sim.to_json()["outcome"] == "unresolved"


def test_circle_contact_closed_form_matches_the_sampled_distance():
    design = load_design(PIPELINE_DESIGN)
    d = design.dimensions
    rng = np.random.default_rng(4)
    for _ in range(50):
        t1, t2, cy = rng.uniform(0.3, 1.9), rng.uniform(0.0, 2.0), rng.uniform(10.0, 90.0)
        prox, dist = link_contacts(Profile("c", "circle", 50.0, 50.0), cy, t1, t2, d)
        j1 = np.array([d.palm_length_mm / 2, 0.0])
        j2 = j1 + d.proximal_length_mm * np.array([math.cos(t1), math.sin(t1)])
        tip = j2 + d.distal_length_mm * np.array([math.cos(t1 + t2), math.sin(t1 + t2)])
        s = np.linspace(0.0, 1.0, 200_001)[:, None]
        for c, (a, b), w in ((prox, (j1, j2), d.proximal_thickness_mm), (dist, (j2, tip), d.distal_thickness_mm)):
            pts = a + s * (b - a)
            sampled = polygon_sdf(np.array([[0.0, cy]]), pts[:, 0], pts[:, 1])[0].min() - 25.0 - w / 2
            assert c.gap_mm <= sampled + 1e-12
            assert c.gap_mm == pytest.approx(sampled, abs=1e-6)


def _unmemoized(self, theta1, theta2, mu):
    return self._torques.torques(theta1, theta2, mu)


@pytest.mark.parametrize("obj", [None, "circle:60"])
def test_memoized_torques_give_the_same_simulation_bit_for_bit(obj, monkeypatch):
    """A finger evaluates each set of poses once (FingerModel._eval keeps them); the whole record,
    every step's pose, forces and tensions, is the same as when every call is computed afresh,
    and most calls are repeats."""
    design = load_design(PIPELINE_DESIGN)
    memo = simulate(design, obj, f_max_n=20.0, steps=60).to_json()
    calls = {"n": 0}

    def counted(self, theta1, theta2, mu):
        calls["n"] += 1
        return _unmemoized(self, theta1, theta2, mu)

    monkeypatch.setattr(FingerModel, "_eval", counted)
    fresh = simulate(design, obj, f_max_n=20.0, steps=60).to_json()
    assert json.dumps(memo, sort_keys=True) == json.dumps(fresh, sort_keys=True)
    monkeypatch.undo()
    finger = FingerModel.of(design)
    distinct = {"n": 0}
    real = FewPoseTorques.torques

    def counted_new(self, theta1, theta2, mu):
        distinct["n"] += 1
        return real(self, theta1, theta2, mu)

    monkeypatch.setattr(FewPoseTorques, "torques", counted_new)
    monkeypatch.setattr(quasistatic.FingerModel, "of", classmethod(lambda cls, d: finger))
    simulate(design, obj, f_max_n=20.0, steps=60)
    assert distinct["n"] < 0.5 * calls["n"], (distinct, calls)


def test_memo_is_bounded_and_keyed_on_the_poses_and_friction(monkeypatch):
    monkeypatch.setattr(finger_module, "MEMO_POSES", 3)
    finger = FingerModel.of(load_design(PIPELINE_DESIGN))
    a = finger._eval(0.5, 1.0, 0.1)
    assert finger._eval(0.5, 1.0, 0.1) is a
    assert finger._eval(0.5, 1.0, -0.1) is not a  # another regime
    assert finger._eval(np.array([0.5, 0.6]), np.array([1.0, 1.0]), 0.1).fric1.shape == (1, 2)
    assert len(finger._seen) == 3
    finger._eval(0.7, 1.0, 0.1)  # full: starts over
    assert len(finger._seen) == 1
    assert finger._eval(0.5, 1.0, 0.1).fric1[0, 0] == a.fric1[0, 0]
