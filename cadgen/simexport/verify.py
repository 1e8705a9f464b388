"""The verify stage: load gripper.xml in MuJoCo, run slow force ramps (free closing, and grasps of
the simulate stage's cylinders placed where it places them) and set MuJoCo's figures beside the
quasi-static simulation's (:mod:`cadgen.simulate.quasistatic`), read with the same definitions.

Runs: ``mujoco`` (the MJCF plus the capstan losses as applied joint forces, see
:mod:`cadgen.simexport.ramp`), ``mujoco_frictionless`` (the MJCF alone: MuJoCo has no friction at
tendon sites), ``quasistatic`` (the simulate stage's model) and, for free closing,
``quasistatic_frictionless`` (the same with mu = 0: the like-for-like partner of the frictionless
MuJoCo run).

Targets (for the pipeline's design): closing onset within 10 % of the quasi-static one, parallel
error <= 1 deg, the same enveloping verdict for every cylinder.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

from ..design import Design
from ..dimensions.objects import parse_object
from ..errors import CadgenError
from ..kinetics.cost import design_lengths
from ..parallel import run_jobs
from ..simulate.depth import default_center_y_mm
from ..simulate.quasistatic import simulate
from .files import write_sim_files
from .ramp import LEVEL_N, Capstan, RampTrace, rest_under_gravity, run_ramp

OBJECTS = ("circle:60", "circle:70")
ONSET_DEG = 0.5  # theta1 above its rest angle that counts as "closing has started"
OPEN_TOL_DEG = 0.5  # pose within this of the rest pose counts as open
STRAIGHT_TOL_DEG = 0.2  # theta2 within this of its straight stop: the parallel stroke has ended
ONSET_TOL = 0.10
PARALLEL_TOL_DEG = 1.0


@dataclass(frozen=True)
class RunFigures:
    """What one force ramp shows (degrees, newtons of tension per flexor)."""

    rest_pose_deg: tuple[float, float]
    closing_onset_n: float | None  # first loading force with theta1 > rest + ONSET_DEG
    parallel_error_deg: float  # max |theta1 + theta2 - 90| while free, unblocked, off the straight stop
    max_theta1_jump_deg: float  # largest theta1 change between force samples LEVEL_N apart (loading)
    reopen_n: float | None  # release force from which on the finger stays open
    returns_open: bool
    peak_pose_deg: tuple[float, float]
    outcome: str  # enveloping / fingertip / none (object runs), "-" for free closing
    force_at_sum110_n: float | None  # first loading force with theta1 + theta2 >= 110 deg

    @property
    def enveloping(self) -> bool:
        return self.outcome == "enveloping"

    def to_json(self) -> dict:
        return {"rest_pose_deg": list(self.rest_pose_deg), "closing_onset_n": self.closing_onset_n,
                "parallel_error_deg": self.parallel_error_deg,
                "max_theta1_jump_deg_per_0.1n": self.max_theta1_jump_deg, "reopen_n": self.reopen_n,
                "returns_open": self.returns_open, "peak_pose_deg": list(self.peak_pose_deg),
                "outcome": self.outcome, "enveloping": self.enveloping,
                "force_at_sum110_n": self.force_at_sum110_n}

    @classmethod
    def from_json(cls, data: dict) -> "RunFigures":
        return cls(tuple(data["rest_pose_deg"]), data["closing_onset_n"], data["parallel_error_deg"],
                   data["max_theta1_jump_deg_per_0.1n"], data["reopen_n"], data["returns_open"],
                   tuple(data["peak_pose_deg"]), data["outcome"], data["force_at_sum110_n"])


def figures(force, theta1, theta2, touch_proximal, touch_distal, meet, peak: int, *,
            theta2_straight: float, has_object: bool) -> RunFigures:
    """RunFigures from sampled equilibria (rad); the same definitions for MuJoCo and the
    quasi-static model."""
    f = np.asarray(force, float)
    t1, t2 = np.degrees(theta1), np.degrees(theta2)
    touching = np.asarray(touch_proximal) | np.asarray(touch_distal)
    meet = np.asarray(meet)
    rest = (float(t1[0]), float(t2[0]))
    load = slice(0, peak + 1)
    above = np.nonzero(t1[load] > rest[0] + ONSET_DEG)[0]
    onset = float(f[above[0]]) if above.size else None
    free = (~touching[load]) & (~meet[load]) & (t2[load] > math.degrees(theta2_straight) + STRAIGHT_TOL_DEG)
    s = t1[load] + t2[load]
    par = float(np.max(np.abs(s[free] - 90.0))) if free.any() else 0.0
    jump = float(np.max(np.abs(np.diff(t1[load])))) if peak > 0 else 0.0
    is_open = (np.abs(t1 - rest[0]) <= OPEN_TOL_DEG) & (np.abs(t2 - rest[1]) <= OPEN_TOL_DEG)
    reopen = None
    for i in range(len(f) - 1, peak - 1, -1):
        if not is_open[i]:
            break
        reopen = float(f[i])
    hit = np.nonzero(s >= 110.0)[0]
    f110 = float(f[hit[0]]) if hit.size else None
    if not has_object:
        outcome = "-"
    elif touch_proximal[peak] and touch_distal[peak]:
        outcome = "enveloping"
    elif touch_distal[peak]:
        outcome = "fingertip"
    else:
        outcome = "none"
    return RunFigures(
        (_r(rest[0]), _r(rest[1])), _r(onset), _r(par), _r(jump), _r(reopen), bool(is_open[-1]),
        (_r(t1[peak]), _r(t2[peak])), outcome, _r(f110))


def _r(v, digits: int = 4):
    """Figures are kept at the precision verify.json shows, so that it round-trips exactly."""
    return None if v is None else round(float(v), digits)


def _trace_figures(tr: RampTrace, theta2_straight: float, has_object: bool) -> RunFigures:
    return figures(tr.force_n, tr.theta1_rad, tr.theta2_rad, tr.touch_proximal, tr.touch_distal,
                   tr.fingers_meet, tr.peak_index, theta2_straight=theta2_straight, has_object=has_object)


def _quasistatic(design: Design, obj: str | None, f_max: float) -> tuple[RunFigures, str]:
    steps = int(round(f_max / LEVEL_N))
    sim = simulate(design, obj, f_max_n=f_max, steps=steps)
    st = sim.steps
    fig = figures([s.force_n for s in st], [s.theta1_rad for s in st], [s.theta2_rad for s in st],
                  [("proximal" in s.touching) for s in st], [("distal" in s.touching) for s in st],
                  [s.fingers_meet for s in st], sim.peak_index, theta2_straight=0.0, has_object=obj is not None)
    return fig, sim.outcome


def load_model(xml: Path, obj: str | None, design: Design) -> mujoco.MjModel:
    """gripper.xml with, for an object run, a fixed capsule along the joint axes (the cylinder of
    the simulate stage; capsule contacts are analytic, cylinder-box ones can misbehave at zero
    penetration) whose centre sits where the simulate stage puts it."""
    spec = mujoco.MjSpec.from_file(str(xml))
    if obj is not None:
        prof = parse_object(obj)
        if prof.shape != "circle":
            raise CadgenError(f"verify: object {obj!r}: only circles (cylinders) are checked in MuJoCo")
        y = default_center_y_mm(design, prof)
        body = spec.body("palm").add_body(name="object", pos=[0.0, y * 1e-3, 0.0])
        body.add_geom(name="object", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                      size=[prof.width_mm / 2 * 1e-3, design.fabrication.link_width_mm * 1e-3, 0.0],
                      contype=1, conaffinity=1, condim=3, friction=[1.0, 0.005, 0.0001],
                      rgba=[0.8, 0.8, 0.75, 1.0])
    return spec.compile()


@dataclass(frozen=True)
class VerifyResult:
    """verify.json: per run label (free, circle60, circle70) and variant, the figures; the targets."""

    design: str
    mujoco_version: str
    runs: dict  # label -> variant -> RunFigures
    simulate_outcomes: dict  # label -> the quasi-static simulation's own outcome
    targets: dict
    settings: dict
    gravity_rest_deg: tuple[float, float]  # the unloaded finger hanging with the approach pointing down

    @property
    def passes(self) -> bool:
        return all(t["ok"] for t in self.targets.values())

    def to_json(self) -> dict:
        return {"design": self.design, "mujoco_version": self.mujoco_version, "settings": self.settings,
                "runs": {k: {v: fig.to_json() for v, fig in runs.items()} for k, runs in self.runs.items()},
                "simulate_outcomes": self.simulate_outcomes, "targets": self.targets, "passes": self.passes,
                "gravity_rest_deg": list(self.gravity_rest_deg)}

    @classmethod
    def from_json(cls, data: dict) -> "VerifyResult":
        runs = {k: {v: RunFigures.from_json(fig) for v, fig in r.items()} for k, r in data["runs"].items()}
        return cls(data["design"], data["mujoco_version"], runs, data["simulate_outcomes"], data["targets"],
                   data["settings"], tuple(data["gravity_rest_deg"]))


def _targets(runs: dict, sim_outcomes: dict) -> dict:
    free = runs["free"]
    mj, qs = free["mujoco"].closing_onset_n, free["quasistatic"].closing_onset_n
    onset_ok = mj is not None and qs is not None and abs(mj - qs) <= ONSET_TOL * abs(qs)
    env = {k: {"mujoco": runs[k]["mujoco"].enveloping, "simulate": sim_outcomes[k] == "enveloping"}
           for k in runs if k != "free"}
    return {
        "closing_onset_within_10pct": {"mujoco_n": mj, "simulate_n": qs, "ok": bool(onset_ok)},
        "parallel_error_le_1deg": {"mujoco_deg": free["mujoco"].parallel_error_deg,
                                   "ok": bool(free["mujoco"].parallel_error_deg <= PARALLEL_TOL_DEG)},
        "same_enveloping_verdict": {**env, "ok": all(v["mujoco"] == v["simulate"] for v in env.values())},
    }


@dataclass(frozen=True)
class VerifyJob:
    """One independent run of the check: ``run()`` returns its RunFigures (and, for a
    quasi-static run, the simulation's own outcome)."""

    label: str  # free, circle60, ...
    variant: str  # mujoco, mujoco_frictionless, quasistatic, quasistatic_frictionless
    run: Callable[[], object]


def _mujoco_run(xml: Path, obj: str | None, design: Design, f_max: float, lo2: float,
                capstan: Capstan | None) -> RunFigures:
    trace = run_ramp(load_model(xml, obj, design), f_max_n=f_max, capstan=capstan)
    return _trace_figures(trace, lo2, obj is not None)


def _joint_limits(xml: Path) -> tuple[tuple[float, float], float]:
    """(open pose, theta2's lower stop) of the right finger in gripper.xml (rad)."""
    base = mujoco.MjModel.from_xml_path(str(xml))
    open_theta = (float(base.qpos0[base.joint("right_j1").qposadr[0]]),
                  float(base.qpos0[base.joint("right_j2").qposadr[0]]))
    return open_theta, float(base.jnt_range[base.joint("right_j2").id][0])


def verify_jobs(design: Design, xml: Path, objects=OBJECTS) -> list[VerifyJob]:
    """The check's runs on ``xml``, independent of each other (so they can run on several
    workers), the slowest first: MuJoCo with capstan losses, MuJoCo frictionless, quasi-static,
    and last the finger hanging under gravity (GRAVITY_REST, a pose rather than a run)."""
    f_max = design.model.f_envel_n
    frictionless = dataclasses.replace(design, model=dataclasses.replace(design.model, mu=0.0))
    open_theta, lo2 = _joint_limits(xml)
    capstan = Capstan(design.kinetic_vector(), design_lengths(design), design.model.mu,
                      design.model.flexor_entry, open_theta)
    labelled = [("free" if obj is None else obj.replace(":", ""), obj) for obj in (None, *objects)]
    jobs = [VerifyJob(label, "mujoco", partial(_mujoco_run, xml, obj, design, f_max, lo2, capstan))
            for label, obj in labelled]
    jobs += [VerifyJob(label, "mujoco_frictionless", partial(_mujoco_run, xml, obj, design, f_max, lo2, None))
             for label, obj in labelled]
    jobs += [VerifyJob(label, "quasistatic", partial(_quasistatic, design, obj, f_max)) for label, obj in labelled]
    jobs.append(VerifyJob("free", "quasistatic_frictionless", partial(_quasistatic, frictionless, None, f_max)))
    jobs.append(VerifyJob("free", GRAVITY_REST, partial(_gravity_rest, xml)))
    return jobs


GRAVITY_REST = "gravity_rest"  # the job of the unloaded finger hanging under gravity (not a run)


def _gravity_rest(xml: Path) -> tuple[float, float]:
    return rest_under_gravity(mujoco.MjModel.from_xml_path(str(xml)))


def verify_result(design: Design, xml: Path, jobs: list[VerifyJob], outputs: list) -> VerifyResult:
    """verify.json's record from the jobs' outputs (in job order)."""
    runs: dict[str, dict] = {}
    outcomes: dict[str, str] = {}
    hanging = None
    for job, out in zip(jobs, outputs):
        if job.variant == GRAVITY_REST:
            hanging = out
            continue
        if job.variant == "quasistatic":
            out, outcomes[job.label] = out
        elif job.variant == "quasistatic_frictionless":
            out = out[0]
        runs.setdefault(job.label, {})[job.variant] = out
    order = ("mujoco", "mujoco_frictionless", "quasistatic", "quasistatic_frictionless")
    runs = {label: {v: r[v] for v in order if v in r} for label, r in runs.items()}
    f_max = design.model.f_envel_n
    if hanging is None:
        hanging = _gravity_rest(xml)
    return VerifyResult(
        design=design.name, mujoco_version=mujoco.__version__, runs=runs, simulate_outcomes=outcomes,
        targets=_targets(runs, outcomes),
        settings={"level_n": LEVEL_N, "f_max_n": f_max, "gravity": "off", "onset_deg": ONSET_DEG,
                  "force": "tension per flexor (half the spool actuator's force)",
                  "capstan": "mujoco: applied joint forces f (arm_with_friction - arm_frictionless) from the"
                             " kinetic model, +mu loading, -mu unloading; no static band",
                  "objects": "capsules along the joint axes, fixed at the simulate stage's depth"},
        gravity_rest_deg=(_r(math.degrees(hanging[0])), _r(math.degrees(hanging[1]))))


def write_verify_json(result: VerifyResult, out_dir: str | Path) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tmpf = out / ".verify.json.tmp"
    tmpf.write_text(json.dumps(result.to_json(), indent=1, sort_keys=True) + "\n")
    tmpf.replace(out / "verify.json")


def run_verify(design: Design, build_dir: str | Path | None = None, out_dir: str | Path | None = None,
               *, objects=OBJECTS, workers: int | None = None) -> VerifyResult:
    """Verify ``design`` with ``build_dir``/gripper.xml (written to a temporary folder when
    ``build_dir`` is None or has none); writes ``out_dir``/verify.json when given. The runs are
    spread over ``workers`` processes (:func:`cadgen.parallel.run_jobs`); the result does not
    depend on their number."""
    with tempfile.TemporaryDirectory(prefix="cadgen-verify-") as tmp:
        xml = Path(build_dir) / "gripper.xml" if build_dir is not None else None
        if xml is None or not xml.is_file():
            write_sim_files(design, Path(tmp))
            xml = Path(tmp) / "gripper.xml"
        jobs = verify_jobs(design, xml, objects)
        result = verify_result(design, xml, jobs, run_jobs([j.run for j in jobs], workers))
    if out_dir is not None:
        write_verify_json(result, out_dir)
    return result
