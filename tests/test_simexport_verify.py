"""The MuJoCo check: force ramps on gripper.xml close a behaviour-passing design parallel, envelop
the cylinders the simulate stage envelops and reopen; verify.json round-trips; the run is quick."""

from __future__ import annotations

import json
import resource

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.parts import with_buildable_bounds
from cadgen.optimize.engine import minimize
from cadgen.optimize.problems import kinetic_problem
from cadgen.simexport.verify import RunFigures, VerifyResult, figures, run_verify

from .conftest import TEMPLATES


@pytest.fixture(scope="module")
def searched():
    """The default template after a short kinetic search within the buildable bounds (every
    behaviour condition passes)."""
    search = kinetic_problem(with_buildable_bounds(load_design(TEMPLATES / "default.toml")))
    res = minimize(search.problem, method="cmaes", max_evals=15_000, seed=0)
    return search.design_for(res.x)


@pytest.fixture(scope="module")
def verified(searched, tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    t0 = _cpu_s()
    result = run_verify(searched, None, out)
    return result, _cpu_s() - t0, out


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished worker processes (the runs are spread
    over workers)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def test_verify_run_on_a_small_design_takes_at_most_60_s(verified):
    """CPU time of this process and its workers: on idle cores the wall time is less; on the
    shared development machines the wall time also counts the other processes' load."""
    _result, seconds, _out = verified
    assert seconds <= 60.0, seconds


def test_mujoco_closes_parallel_envelops_and_reopens(verified):
    result, _s, _out = verified
    free = result.runs["free"]["mujoco"]
    assert free.closing_onset_n is not None
    assert free.parallel_error_deg <= 1.0
    assert free.returns_open and free.reopen_n is not None
    assert free.rest_pose_deg == pytest.approx(result.runs["free"]["quasistatic"].rest_pose_deg, abs=0.05)
    for label in ("circle60", "circle70"):
        assert result.runs[label]["mujoco"].enveloping == (result.simulate_outcomes[label] == "enveloping")
    assert result.passes, result.targets


def test_frictionless_runs_are_reported_and_close_earlier(verified):
    """Without the capstan losses the same tension closes the finger sooner, in MuJoCo and in the
    quasi-static model alike."""
    result, _s, _out = verified
    free = result.runs["free"]
    assert free["mujoco_frictionless"].closing_onset_n < free["mujoco"].closing_onset_n
    assert free["quasistatic_frictionless"].closing_onset_n < free["quasistatic"].closing_onset_n


def test_verify_json_round_trips(verified):
    result, _s, out = verified
    data = json.loads((out / "verify.json").read_text())
    again = VerifyResult.from_json(data)
    assert again == result
    assert again.to_json() == data
    assert {"closing_onset_within_10pct", "parallel_error_le_1deg", "same_enveloping_verdict"} == set(data["targets"])


def test_figures_read_a_hand_made_ramp():
    """Onset, parallel error, jump, reopening and the 110 deg force from a ramp built by hand."""
    f = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.3, 0.2, 0.1, 0.0])
    t1 = np.radians([20, 20, 25, 60, 70, 70, 40, 20, 20])
    t2 = np.radians([70, 70, 65.5, 30, 45, 45, 50, 70, 70])
    no = np.zeros(9, bool)
    prox = no.copy()
    prox[4:6] = True
    dist = prox.copy()
    fig = figures(f, t1, t2, prox, dist, no, 4, theta2_straight=0.0, has_object=True)
    assert fig.closing_onset_n == pytest.approx(0.2)
    assert fig.parallel_error_deg == pytest.approx(0.5)  # 25 + 65.5; the touching level is left out
    assert fig.max_theta1_jump_deg == pytest.approx(35.0)
    assert fig.reopen_n == pytest.approx(0.1)
    assert fig.force_at_sum110_n == pytest.approx(0.4)
    assert fig.outcome == "enveloping" and fig.returns_open
    assert RunFigures.from_json(fig.to_json()) == RunFigures.from_json(json.loads(json.dumps(fig.to_json())))


def test_shipped_xml_closes_parallel_and_reopens_under_a_plain_ramp(searched, tmp_path):
    """What an independent MuJoCo user would do: load gripper.xml as written (its own time step,
    damping and solver settings), ramp the one actuator up and down, watch both fingers. Gravity
    is switched off: this design's springs open it by a margin of 0.02 only, and hanging with the
    approach down its own weight holds it a few degrees closed (verify reports that pose as
    gravity_rest_deg)."""
    import mujoco

    from cadgen.simexport.files import export_folder

    export_folder(searched, tmp_path / "sim")
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "sim" / "gripper.xml"))
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    assert m.nu == 1
    q = [m.joint(n).qposadr[0] for n in ("right_j1", "right_j2", "left_j1", "left_j2")]
    spool_max = 2.0 * 8.0  # 8 N per flexor: past the parallel stroke, below enveloping forces
    ramp_s = 5.0
    n = int((2 * ramp_s + 0.5) / m.opt.timestep)  # up, down, then half a second at rest
    poses = []
    for k in range(n):
        t = k * m.opt.timestep
        d.ctrl[0] = spool_max * max(t / ramp_s if t < ramp_s else 2.0 - t / ramp_s, 0.0)
        mujoco.mj_step(m, d)
        if k % 500 == 0:
            poses.append(np.degrees(d.qpos[q]))
    poses = np.array(poses)
    right, left = poses[:, :2], poses[:, 2:]
    np.testing.assert_allclose(right, left, atol=0.05)  # both fingers alike
    assert right[:, 0].max() > 80.0  # it closed
    stroke = right[:, 1] > 0.5  # distal joint off its straight stop: the parallel stroke
    assert stroke.sum() > 10
    assert np.abs(right[stroke].sum(axis=1) - 90.0).max() < 1.0
    assert np.abs(right[-1] - right[0]).max() < 0.5  # reopened


def test_the_ramps_step_reaches_the_equilibria_of_gripper_xmls_step(searched, tmp_path, monkeypatch):
    """The check steps at ramp.TIMESTEP_S, twice gripper.xml's step, with its clocks in model
    time: the frictionless free ramp read at gripper.xml's own step (0.1 ms, the chunk and the
    level limit the same in seconds) gives the same onset, reopening force and peak pose, and a
    parallel error and largest jump within a few thousandths of a degree, in twice the steps.
    And the step keeps MuJoCo's rule for the stiffest constraints (time constant >= 2 steps),
    so their stiffness is not changed."""
    import mujoco

    from cadgen.simexport import mjcf, ramp
    from cadgen.simexport.files import export_folder
    from cadgen.simexport.verify import _trace_figures

    assert float(mjcf.SOLREF.split()[0]) >= 2.0 * ramp.TIMESTEP_S
    assert ramp.TIMESTEP_S == pytest.approx(2.0 * mjcf.TIMESTEP_S)
    assert ramp.CHUNK_STEPS * ramp.TIMESTEP_S == pytest.approx(ramp.CHUNK_S)
    assert ramp.MAX_LEVEL_STEPS * ramp.TIMESTEP_S == pytest.approx(ramp.MAX_LEVEL_S)
    export_folder(searched, tmp_path / "sim")
    xml = tmp_path / "sim" / "gripper.xml"
    lo2 = float(mujoco.MjModel.from_xml_path(str(xml)).jnt_range[1][0])
    f_max = searched.model.f_envel_n

    def ramp_figures():
        trace = ramp.run_ramp(mujoco.MjModel.from_xml_path(str(xml)), f_max_n=f_max)
        return trace.steps, _trace_figures(trace, lo2, False)

    steps, coarse = ramp_figures()
    fine_dt = mjcf.TIMESTEP_S
    monkeypatch.setattr(ramp, "TIMESTEP_S", fine_dt)
    monkeypatch.setattr(ramp, "CHUNK_STEPS", round(ramp.CHUNK_S / fine_dt))
    monkeypatch.setattr(ramp, "MAX_LEVEL_STEPS", round(ramp.MAX_LEVEL_S / fine_dt))
    fine_steps, fine = ramp_figures()
    assert 1.8 * steps <= fine_steps <= 2.2 * steps
    assert (coarse.closing_onset_n, coarse.reopen_n, coarse.returns_open) == \
        (fine.closing_onset_n, fine.reopen_n, fine.returns_open)
    assert coarse.peak_pose_deg == pytest.approx(fine.peak_pose_deg, abs=0.01)
    assert coarse.parallel_error_deg == pytest.approx(fine.parallel_error_deg, abs=0.005)
    assert coarse.max_theta1_jump_deg == pytest.approx(fine.max_theta1_jump_deg, abs=0.01)


def test_the_stage_draws_the_grasp_beside_the_runs_and_reports_the_same_figures(searched, verified, tmp_path):
    """The verify stage runs the grasp's ramp in its pictures job, beside the other runs: its
    verify.json has the very figures run_verify gives for the same gripper.xml, in the same
    order, and the grasp picture (at that ramp's peak pose) sits between the assembly's open and
    closed pictures and the parts'."""
    from cadgen.simexport.files import export_folder
    from cadgen.simexport.stage import RENDER_DIR, verify_stage

    result, _cpu, _out = verified
    export_folder(searched, tmp_path)
    data, files = verify_stage(searched, tmp_path, log=lambda _line: None)
    assert data["runs"] == result.to_json()["runs"]
    assert [list(r) for r in data["runs"].values()] == [list(r) for r in result.to_json()["runs"].values()]
    assert data["targets"] == result.to_json()["targets"]
    assert json.loads((tmp_path / "verify.json").read_text()) == result.to_json()
    pictures = [f.removeprefix(RENDER_DIR + "/") for f in files[1:]]
    if data["renderer"] == "mujoco":
        assert pictures == ["assembly_open.png", "assembly_closed.png", "assembly_grasp_circle60.png",
                            "palm.png", "proximal_link.png", "distal_link.png"]
    assert all((tmp_path / f).is_file() for f in files)
