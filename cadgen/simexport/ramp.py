"""Slow force ramps on gripper.xml in MuJoCo: the tendon force goes 0 -> f_max -> 0 in levels, and
at each level the model is stepped until it comes to rest (or a time limit), so the record is a
sequence of equilibria like the quasi-static simulation's, reached by MuJoCo's own dynamics.

Settings of the check, not of gripper.xml: gravity off (the quasi-static model has none), a
joint armature added (inertia does not change an equilibrium; it only lets the model settle in
fewer steps) and a time step of TIMESTEP_S, twice gripper.xml's. An equilibrium does not depend
on the integrator's step either, and the ramp's clocks are model time (a rest check and capstan
update every CHUNK_S, at most MAX_LEVEL_S per level), so a level that does not come to rest (the
slow parallel stroke) is the same motion read at the same moment. The step stays within MuJoCo's
rule for its stiffest constraints (solref time constant 0.5 ms >= 2 steps), so stops, cables and
contacts keep their stiffness. Against 0.1 ms steps on the pipeline's design: every onset,
reopening force, peak pose, outcome and 110-degree force the same, the parallel error 0.0975 ->
0.0973 deg, the largest theta1 jump within 0.002 deg; half the steps.

Capstan losses: MuJoCo has no friction where a tendon passes a site or wraps a cylinder, so the
MJCF's flexors are frictionless. With a ``capstan`` the ramp adds, every CHUNK_STEPS steps, the
difference between the kinetic model's torque with capstan friction and the frictionless torque
at the current pose (:func:`cadgen.kinetics.torques.joint_torques`) as applied joint forces:
friction against the tendon's sliding, +mu while the force rises (tendon drawn in), -mu while it
falls (paid out). The static friction band of the quasi-static model (a tendon at rest holds any
ratio inside it, the cause of its hysteresis) is not represented: the regime follows the ramp.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..kinetics.few_poses import FewPoseTorques

#: Tendon force step between levels (N); the "largest jump in theta1 per 0.1 N" is read from it.
LEVEL_N = 0.1
TIMESTEP_S = 2e-4
CHUNK_S = 4e-3  # model time between rest checks (and capstan updates)
MAX_LEVEL_S = 0.4  # time limit per level
CHUNK_STEPS = round(CHUNK_S / TIMESTEP_S)  # 20
MAX_LEVEL_STEPS = round(MAX_LEVEL_S / TIMESTEP_S)  # 2000
REST_RAD_PER_S = 2e-3  # joint speed below which the model is at rest
ARMATURE_KGM2 = 2e-6
SIDES = ("right", "left")


@dataclass(frozen=True)
class RampTrace:
    """The equilibria of one ramp; arrays over levels, right finger unless named ``left``."""

    force_n: np.ndarray  # tension per flexor (half the spool force)
    theta1_rad: np.ndarray
    theta2_rad: np.ndarray
    left_theta1_rad: np.ndarray
    left_theta2_rad: np.ndarray
    touch_proximal: np.ndarray  # bool: right proximal link touches the object
    touch_distal: np.ndarray
    fingers_meet: np.ndarray  # bool: left and right fingers touch each other
    settled: np.ndarray  # bool: came to rest within the level's time limit
    peak_index: int
    steps: int  # MuJoCo steps taken


def tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """dL/dq of every tendon, dense (ntendon, nv), after mj_forward: MuJoCo 4 stores ten_J
    sparse (row counts, row starts, column indices), MuJoCo 3 dense."""
    if hasattr(model, "ten_J_rownnz"):
        dense = np.zeros((model.ntendon, model.nv))
        mujoco.mju_sparse2dense(dense, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr,
                                model.ten_J_colind)
        return dense
    return np.array(data.ten_J).reshape(model.ntendon, model.nv)


class _Model:
    """Indices into a compiled gripper model."""

    def __init__(self, model: mujoco.MjModel):
        self.m = model
        self.qpos = {f"{s}_j{k}": model.joint(f"{s}_j{k}").qposadr[0] for s in SIDES for k in (1, 2)}
        self.dof = {n: model.joint(n).dofadr[0] for n in self.qpos}
        self.finger_dofs = np.array(sorted(self.dof.values()))
        self.actuator = model.actuator("spool").id
        geom = {s: {k: model.geom(f"{s}_{k}_collision").id for k in ("proximal", "distal")} for s in SIDES}
        self.geom = geom
        self.object = model.geom("object").id if _has_geom(model, "object") else -1
        self.right = set(geom["right"].values())
        self.left = set(geom["left"].values())


def _has_geom(model, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0


def _contacts(ix: _Model, data: mujoco.MjData) -> tuple[bool, bool, bool]:
    prox = dist = meet = False
    n = data.ncon
    for g1, g2 in zip(data.contact.geom1[:n].tolist(), data.contact.geom2[:n].tolist()):
        pair = {g1, g2}
        if ix.object in pair:
            prox |= ix.geom["right"]["proximal"] in pair
            dist |= ix.geom["right"]["distal"] in pair
        elif pair & ix.right and pair & ix.left:
            meet = True
    return prox, dist, meet


class Capstan:
    """Applied joint forces that turn the frictionless MJCF flexors into the kinetic model's
    capstan flexors (see the module docstring); the kinetic model's torques are evaluated by
    :class:`cadgen.kinetics.few_poses.FewPoseTorques` (the same values, cheaply)."""

    def __init__(self, params, lengths, mu, entry, open_theta):
        self.scalar = FewPoseTorques(params, lengths, entry=entry, open_theta=open_theta)
        self.mu, self.entry, self.open_theta = mu, entry, open_theta

    def forces_nm(self, theta1, theta2, force_n, closing: bool) -> tuple[list, list]:
        """([J1 force per finger], [J2 force per finger]) in N·m."""
        d1, d2 = self.scalar.extra_per_n(theta1, theta2, self.mu if closing else -self.mu)
        return [force_n * v * 1e-3 for v in d1], [force_n * v * 1e-3 for v in d2]  # N·mm -> N·m

    def torques_nm(self, theta1, theta2, force_n, closing: bool) -> np.ndarray:
        """:meth:`forces_nm` as an array of shape (2, n_fingers)."""
        return np.array(self.forces_nm(theta1, theta2, force_n, closing))


def rest_under_gravity(model: mujoco.MjModel, *, seconds: float = 1.0) -> tuple[float, float]:
    """(theta1, theta2) of the right finger (rad) after ``seconds`` at zero tendon force with the
    model's own gravity (gripper.xml: approach direction pointing down), as written otherwise."""
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(round(seconds / model.opt.timestep)))
    return (float(data.qpos[model.joint("right_j1").qposadr[0]]),
            float(data.qpos[model.joint("right_j2").qposadr[0]]))


def run_ramp(model: mujoco.MjModel, *, f_max_n: float, capstan: Capstan | None = None) -> RampTrace:
    """Ramp the per-flexor tension 0 -> f_max -> 0 in LEVEL_N levels, resting at each."""
    model.opt.gravity[:] = 0.0
    model.opt.timestep = TIMESTEP_S
    ix = _Model(model)
    model.dof_armature[ix.finger_dofs] += ARMATURE_KGM2
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    n_up = int(round(f_max_n / LEVEL_N))
    up = np.linspace(0.0, n_up * LEVEL_N, n_up + 1)
    levels = np.concatenate([up, up[-2::-1]])
    q = ix.qpos
    qr1, ql1, qr2, ql2 = q["right_j1"], q["left_j1"], q["right_j2"], q["left_j2"]
    dr1, dl1, dr2, dl2 = (ix.dof[n] for n in ("right_j1", "left_j1", "right_j2", "left_j2"))
    finger_dofs = ix.finger_dofs.tolist()
    rec = {k: [] for k in ("t1", "t2", "l1", "l2", "prox", "dist", "meet", "settled")}
    steps = 0
    for i, f in enumerate(levels):
        closing = i <= n_up
        data.ctrl[ix.actuator] = 2.0 * f  # the spool pulls both flexors
        settled = False
        for _ in range(MAX_LEVEL_STEPS // CHUNK_STEPS):
            if capstan is not None:
                qpos = data.qpos
                f1, f2 = capstan.forces_nm((qpos[qr1], qpos[ql1]), (qpos[qr2], qpos[ql2]), f, closing)
                applied = data.qfrc_applied
                applied[dr1], applied[dl1], applied[dr2], applied[dl2] = f1[0], f1[1], f2[0], f2[1]
            mujoco.mj_step(model, data, nstep=CHUNK_STEPS)
            steps += CHUNK_STEPS
            qvel = data.qvel.tolist()
            if all(abs(qvel[k]) < REST_RAD_PER_S for k in finger_dofs):
                settled = True
                break
        prox, dist, meet = _contacts(ix, data)
        rec["t1"].append(data.qpos[q["right_j1"]])
        rec["t2"].append(data.qpos[q["right_j2"]])
        rec["l1"].append(data.qpos[q["left_j1"]])
        rec["l2"].append(data.qpos[q["left_j2"]])
        rec["prox"].append(prox)
        rec["dist"].append(dist)
        rec["meet"].append(meet)
        rec["settled"].append(settled)
    return RampTrace(
        force_n=levels, theta1_rad=np.array(rec["t1"]), theta2_rad=np.array(rec["t2"]),
        left_theta1_rad=np.array(rec["l1"]), left_theta2_rad=np.array(rec["l2"]),
        touch_proximal=np.array(rec["prox"]), touch_distal=np.array(rec["dist"]),
        fingers_meet=np.array(rec["meet"]), settled=np.array(rec["settled"]), peak_index=n_up,
        steps=steps)
