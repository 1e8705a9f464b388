"""The few-pose torques (the MuJoCo ramp's capstan correction, the quasi-static finger's torque
field) are the batched kinetic model's, bit for bit: on the default template and on perturbed
designs, at poses that wrap and release either mandrel, for both friction signs and none."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from cadgen.design import load_design
from cadgen.kinetics.cost import design_lengths
from cadgen.kinetics.torques import Torques, joint_torques
from cadgen.kinetics.few_poses import FewPoseTorques

from .conftest import TEMPLATES


def _batched(params, lengths, th1, th2, mu, entry, open_theta):
    tq = joint_torques(np.asarray(params, float), np.asarray(lengths, float), np.asarray(th1, float),
                       np.asarray(th2, float), mu=mu, entry=entry, open_theta=open_theta)
    return (tq.fric1[0] - tq.free1[0]).tolist(), (tq.fric2[0] - tq.free2[0]).tolist()


def test_few_pose_torques_equal_joint_torques_bit_for_bit():
    design = load_design(TEMPLATES / "default.toml")
    base = np.asarray(design.kinetic_vector(), float)
    lengths = design_lengths(design)
    rng = np.random.default_rng(7)
    wrapped = set()
    checked = 0
    for trial in range(40):
        params = base if trial == 0 else base * rng.uniform(0.7, 1.3, base.shape)
        entry = design.model.flexor_entry if trial % 2 == 0 else (float(rng.uniform(-0.5, 0.5)), 1.0)
        scalar = FewPoseTorques(params, lengths, entry=entry, open_theta=(0.1, -0.05))
        for _ in range(25):
            th1 = rng.uniform(-0.3, 1.8, 2)
            th2 = rng.uniform(-0.3, 1.8, 2)
            for mu in (design.model.mu, -design.model.mu, 0.3, 0.0):
                got = scalar.extra_per_n(th1, th2, mu)
                want = _batched(params, lengths, th1, th2, mu, entry, (0.1, -0.05))
                assert np.array_equal(np.array(got), np.array(want)), (params, th1, th2, mu)
                for poses in ((th1, th2), (rng.uniform(-0.3, 1.8, 5), rng.uniform(-0.3, 1.8, 5)),
                              (float(th1[0]), float(th2[0]))):
                    fast = scalar.torques(*poses, mu)
                    ref = joint_torques(params, lengths, np.atleast_1d(poses[0]), np.atleast_1d(poses[1]),
                                        mu=mu, entry=entry, open_theta=(0.1, -0.05))
                    for f in fields(Torques):
                        a, b = getattr(fast, f.name), getattr(ref, f.name)
                        assert a.shape == b.shape and a.dtype == b.dtype, f.name
                        assert np.array_equal(a, b), (f.name, a, b)
                checked += 1
        tq = joint_torques(params, lengths, rng.uniform(-0.3, 1.8, 200), rng.uniform(-0.3, 1.8, 200),
                           mu=0.1, entry=entry)
        wrapped |= {(bool(a), bool(b)) for a, b in zip(tq.wrapped1[0], tq.wrapped2[0])}
    assert checked == 40 * 25 * 4
    assert len(wrapped) >= 3  # the poses cover wrapped and straight strings at both mandrels
