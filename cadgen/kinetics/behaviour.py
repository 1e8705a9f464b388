"""Behaviour conditions: does the finger open, close parallel and envelop?

S of Alg. 1 scores torque *directions* at 18 poses. A low S is not enough: while the passive
tendon is taut (theta1 + theta2 = 90 deg) the finger is a four-bar linkage whose single degree of
freedom is driven by the generalized torque Q = tau1 - tau2 (virtual motion dtheta1 = -dtheta2),
so a finger with tau2 < tau1 < 0 at zero force *closes*, although Alg. 1's opening cone accepts
that direction. The conditions below are stated on that mechanism, batched over designs, and
checked densely along the stroke. Each has a margin: a dimensionless number (torques divided
by |tau|), positive when the condition holds, that says how far it is from failing.

* ``opens``: with the motor holding anything from 0 to ``behaviour.open_force_n`` (default 1 N;
  the tendon is pulled back out, so friction now raises the tension towards the anchor), along the
  whole parallel path (``PATH_POSES`` poses from the top of the stroke down to the open stop)
  Q < 0 (the four-bar opens) and tau2 < 0 (the passive tendon stays taut); at every enveloping
  pose tau2 < 0 (the distal joint returns to the parallel path). A finger that the springs can
  only just open would be closed by the slightest motor drag, hence the force.
* ``closes_parallel``: for every closing force of the window (``model.close_window``), along the
  parallel path tau2 <= 0 (the distal joint stays on the constraint) and Q > 0 (the finger
  closes). Friction acts as the tendon slides towards the motor.
* ``releases_parallel``: while the motor lets the finger open again, the distal joint stays on
  the constraint: at each pose of the path, at the force at which the four-bar passes it on the
  way back (tendon paid out, friction reversed; at most the top of the closing window),
  tau2 <= 0. Reversed friction raises the tension towards the anchor, so a finger that closes
  parallel can still flex its distal joint on the way back. There Q = 0, so tau1 = tau2 and
  -tau2 / |tau| could only be +-1/sqrt(2): a sign with no margin, which a rounding of the design
  flips where the passive tendon carries nearly nothing. The margin is therefore -tau2 over the
  sizes of the two torques that meet there, |f tau_flexor| + |tau_passive| (never below |tau|,
  the same sign): the passive tendon's share of them, continuous through zero.
* ``envelops``: with the proximal link blocked at theta1 >= 45 deg, anywhere between the parallel
  pose and the enveloping pose of that theta1, the enveloping force flexes the distal joint
  (tau2 > 0).
* ``envelops_set`` (when the design lists contact poses of its object set,
  ``behaviour.envelop_poses_deg``): along each object's flex path, from the parallel pose to its
  distal contact, the enveloping force flexes the distal joint and keeps the proximal link on the
  object, and at each contact that carries its lever ratio the grasp holds (tau1 >= ratio x tau2,
  tau2 >= 0) at that force and at f_envel (:mod:`.envelop_set`). Not one of ``CONDITIONS`` (a
  design without an object set has no such margin); enforced with them.
* ``no_snap`` (only enforced when ``behaviour.no_snap_through``): the force that holds a parallel
  pose, f*(theta1) with Q(f*) = 0, rises with theta1 over the whole stroke, so a force-controlled
  motor can hold any opening.

Figures (per design): ``closing_onset_n`` = f* at the open stop (the force to start closing);
``envelop_onset_n`` = the largest force over the blocked poses at which tau2 reaches 0 (above it
every blocked finger flexes); ``rest_pose_deg`` = where a finger released from the top of the
stroke stops with no force; ``snap_through`` = whether the finger jumps when it starts closing,
and how far.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import Design
from .cost import CostConfig, design_lengths
from .envelop_set import FlexGrid, GridTorques, flex_grid, grid_torques, set_margin, set_onset_n
from .torques import FlexorPath, flexor_path, joint_torques, torques_at

PATH_POSES = 61
BLOCKED_THETA1 = 9
BLOCKED_THETA2 = 6
CONDITIONS = ("opens", "closes_parallel", "releases_parallel", "envelops", "no_snap")


@dataclass(frozen=True)
class BehaviourPoses:
    """Dense poses of the checks (rad)."""

    path_theta1: np.ndarray  # parallel path, open stop to the top of the stroke
    path_theta2: np.ndarray
    env_theta1: np.ndarray  # the enveloping poses of Alg. 1
    env_theta2: np.ndarray
    blocked_theta1: np.ndarray  # flattened grid: blocked proximal link, distal between parallel
    blocked_theta2: np.ndarray  # and enveloping poses


def behaviour_poses(cfg: CostConfig) -> BehaviourPoses:
    ps = cfg.poses
    ft = ps.kind == 0
    lo, hi = float(ps.theta1[ft].min()), float(ps.theta1[ft].max())
    path1 = np.linspace(lo, hi, PATH_POSES)
    env1, env2 = ps.theta1[~ft], ps.theta2[~ft]
    b1 = np.linspace(max(np.radians(45.0), float(env1.min())), float(env1.max()), BLOCKED_THETA1)
    frac = np.linspace(0.0, 1.0, BLOCKED_THETA2)
    g1 = np.repeat(b1, BLOCKED_THETA2)
    par = np.pi / 2 - g1
    env = np.pi - 2 * g1
    g2 = par + np.tile(frac, BLOCKED_THETA1) * (env - par)
    return BehaviourPoses(path1, np.pi / 2 - path1, env1, env2, g1, g2)


def behaviour_pose_angles(bp: BehaviourPoses) -> tuple[np.ndarray, np.ndarray]:
    """(theta1, theta2) of every pose the conditions check, in the order behaviour_margins reads
    them: the parallel path, the enveloping poses, the blocked grid."""
    return (np.concatenate([bp.path_theta1, bp.env_theta1, bp.blocked_theta1]),
            np.concatenate([bp.path_theta2, bp.env_theta2, bp.blocked_theta2]))


def _unit_margin(numerator, t1, t2):
    return numerator / _norm(t1, t2)


def _norm(t1, t2):
    """|tau|, kept away from 0: the denominator of every margin."""
    return np.maximum(np.hypot(t1, t2), 1e-12)


@dataclass(frozen=True)
class BehaviourMargins:
    """Worst margin of each condition, shape (N,) each; positive = satisfied."""

    opens: np.ndarray
    closes_parallel: np.ndarray
    releases_parallel: np.ndarray
    envelops: np.ndarray
    no_snap: np.ndarray
    envelops_set: np.ndarray  # nan when the design lists no contact poses

    def as_dict(self, i: int = 0) -> dict[str, float]:
        return {name: float(getattr(self, name)[i]) for name in CONDITIONS}


def behaviour_margins(params, lengths, cfg: CostConfig, open_force_n: float = 0.0,
                      envelop_force_margin: float = 0.0, *, arm_correction=None,
                      set_grid: FlexGrid | None = None, poses: BehaviourPoses | None = None,
                      flexor: FlexorPath | None = None, set_torques: GridTorques | None = None) -> BehaviourMargins:
    """Margins of the conditions for N designs (see the module docstring). ``envelops`` and
    ``envelops_set`` (on ``set_grid``, the object set's flex paths) are checked at
    (1 - envelop_force_margin) x f_envel, so the finger envelops with that much of the enveloping
    force to spare; ``arm_correction`` evaluates a built finger's flexor arms instead of the
    model's. ``poses``: :func:`behaviour_poses` of ``cfg``, when the caller keeps it (a search
    evaluates thousands of batches on the same poses); ``flexor``: the designs' flexor path at
    :func:`behaviour_pose_angles`, when the caller has it; ``set_torques``: their
    :func:`~cadgen.kinetics.envelop_set.grid_torques` on ``set_grid``, when the caller has them."""
    bp = behaviour_poses(cfg) if poses is None else poses
    ps = cfg.poses
    th1, th2 = behaviour_pose_angles(bp)
    # One flexor path for both friction regimes (closing +mu, releasing -mu).
    if flexor is None:
        flexor = flexor_path(params, lengths, th1, th2, entry=cfg.entry,
                             open_theta=(ps.open_theta1, ps.open_theta2), length=False)
    tq = torques_at(flexor, mu=cfg.mu, arm_correction=arm_correction, holding=False)
    n_path, n_env = bp.path_theta1.size, bp.env_theta1.size
    path = slice(0, n_path)
    env = slice(n_path, n_path + n_env)
    blocked = slice(n_path + n_env, None)

    # Opening: Q < 0 and tau2 < 0 on the path, tau2 < 0 at enveloping poses, for every motor
    # force from 0 to open_force_n while the tendon is paid out (friction reversed: mu -> -mu).
    # The torques are linear in the force, so the two ends of that range cover it.
    def open_margin(o1, o2):
        a1, a2 = o1[:, path], o2[:, path]
        n = _norm(a1, a2)
        on_path = np.min(np.minimum((a2 - a1) / n, -a2 / n), axis=1)
        return np.minimum(on_path, np.min(_unit_margin(-o2[:, env], o1[:, env], o2[:, env]), axis=1))

    back = torques_at(flexor.columns(slice(0, n_path + n_env)), mu=-cfg.mu, arm_correction=arm_correction,
                      holding=False)
    opens = open_margin(tq.passive1, tq.passive2)
    if open_force_n > 0:  # (open_margin reads the path and enveloping poses only)
        opens = np.minimum(opens, open_margin(open_force_n * back.fric1 + tq.passive1[:, :n_path + n_env],
                                              open_force_n * back.fric2 + tq.passive2[:, :n_path + n_env]))

    # Release: letting go, the four-bar passes a pose at the force where the reversed-friction
    # Q vanishes, f_rel = -Q_passive / Q_per_newton (clipped to 0 ... top of the closing window;
    # where the flexor does not close the four-bar at all, the top of the window is used). The
    # distal joint must stay on the constraint there: tau2 <= 0.
    f_top = max(cfg.f_close)
    a_back = back.fric1[:, path] - back.fric2[:, path]
    q_pass = tq.passive1[:, path] - tq.passive2[:, path]
    closing = a_back > 1e-12
    f_rel = np.where(closing, -q_pass / np.where(closing, a_back, 1.0), f_top)
    f_rel = np.clip(f_rel, 0.0, f_top)
    t1, t2 = f_rel * back.fric1[:, path], f_rel * back.fric2[:, path]
    p1, p2 = tq.passive1[:, path], tq.passive2[:, path]
    size = np.maximum(np.hypot(t1, t2) + np.hypot(p1, p2), 1e-12)
    releases = np.min(-(t2 + p2) / size, axis=1)

    # Parallel closing over the force window (the moving torques on the path's poses only), all
    # forces at once along a leading axis (the worst over forces and poses: a minimum, exact).
    fric1, fric2 = tq.fric1[:, path], tq.fric2[:, path]
    f = np.array(cfg.f_close, dtype=float)[:, None, None]
    c1, c2 = f * fric1 + p1, f * fric2 + p2
    n = _norm(c1, c2)
    closes = np.min(np.minimum((c1 - c2) / n, -c2 / n), axis=(0, 2))

    # Enveloping once the proximal link is blocked.
    f_env = (1.0 - envelop_force_margin) * cfg.f_envel
    e1 = f_env * tq.fric1[:, blocked] + tq.passive1[:, blocked]
    e2 = f_env * tq.fric2[:, blocked] + tq.passive2[:, blocked]
    envelops = np.min(_unit_margin(e2, e1, e2), axis=1)
    if set_grid is None:
        envelops_set = np.full(envelops.shape, np.nan)
    else:
        if set_torques is None:
            set_torques = grid_torques(params, lengths, set_grid, mu=cfg.mu, entry=cfg.entry,
                                       open_theta=(ps.open_theta1, ps.open_theta2), arm_correction=arm_correction)
        envelops_set = set_margin(set_torques, f_env, set_grid, cfg.f_envel)

    # Snap-through: slope of the holding force along the path.
    fstar = holding_force(tq, path)
    finite = np.all(np.isfinite(fstar), axis=1)
    fs = np.where(finite[:, None], fstar, 1.0)
    slope = np.diff(fs, axis=1) / np.maximum(np.abs(fs[:, :-1]), 1e-9)
    # Worst relative rise per step, scaled to the whole stroke; -1 where no holding force exists.
    no_snap = np.where(finite, np.min(slope, axis=1) * (PATH_POSES - 1), -1.0)
    return BehaviourMargins(opens, closes, releases, envelops, no_snap, envelops_set)


def holding_force(tq, sel) -> np.ndarray:
    """f*(theta) with Q = tau1 - tau2 = 0 on the parallel path while closing (N, poses); inf where
    the flexor cannot drive the four-bar (its Q per newton is not positive)."""
    a = tq.fric1[:, sel] - tq.fric2[:, sel]
    p = tq.passive1[:, sel] - tq.passive2[:, sel]
    return np.where(a > 1e-12, -p / np.where(a > 1e-12, a, 1.0), np.inf)


def behaviour_violation(params, lengths, cfg: CostConfig, *, min_margin: float,
                        no_snap_through: bool, open_force_n: float = 0.0,
                        envelop_force_margin: float = 0.0, set_grid: FlexGrid | None = None,
                        poses: BehaviourPoses | None = None, flexor: FlexorPath | None = None,
                        set_torques: GridTorques | None = None) -> np.ndarray:
    """How far (N,) designs are from meeting every required condition with ``min_margin``
    (``envelops_set`` too when ``set_grid`` holds the object set's flex paths; ``poses`` as in
    :func:`behaviour_margins`, and ``flexor``, ``set_torques``)."""
    m = behaviour_margins(params, lengths, cfg, open_force_n, envelop_force_margin, set_grid=set_grid,
                          poses=poses, flexor=flexor, set_torques=set_torques)
    v = (np.maximum(min_margin - m.opens, 0.0) + np.maximum(min_margin - m.closes_parallel, 0.0)
         + np.maximum(min_margin - m.releases_parallel, 0.0) + np.maximum(min_margin - m.envelops, 0.0))
    if no_snap_through:
        v = v + np.maximum(min_margin - m.no_snap, 0.0)
    if set_grid is not None:
        v = v + np.maximum(min_margin - m.envelops_set, 0.0)
    return v


def design_set_grid(design: Design) -> FlexGrid | None:
    """The flex paths of the design's object-set contact poses (None: it lists none)."""
    return flex_grid(design.behaviour.envelop_poses_deg)


@dataclass(frozen=True)
class BehaviourReport:
    """The behaviour figures of one design: margins, onsets, rest pose, snap-through."""

    margins: dict[str, float]
    passed: dict[str, bool]
    closing_onset_n: float | None
    envelop_onset_n: float | None
    rest_pose_deg: tuple[float, float]
    snap_through: dict
    envelops_set: dict | None = None  # the object set's flex paths (None: no contact poses)

    def to_json(self) -> dict:
        return {
            "behaviour": {name: {"margin": self.margins[name], "passed": self.passed[name]}
                          for name in CONDITIONS},
            "closing_onset_n": self.closing_onset_n,
            "envelop_onset_n": self.envelop_onset_n,
            "rest_pose_deg": list(self.rest_pose_deg),
            "snap_through": self.snap_through,
            "envelops_set": self.envelops_set,
        }


def behaviour_report(design: Design, params=None) -> BehaviourReport:
    """Margins and figures for one design (``params`` overrides its kinetic vector)."""
    cfg = CostConfig.from_model(design.model)
    p = np.array(design.kinetic_vector() if params is None else params, dtype=float)[None, :]
    lengths = design_lengths(design)
    grid = design_set_grid(design)
    m = behaviour_margins(p, lengths, cfg, design.behaviour.open_force_n,
                          design.behaviour.envelop_force_margin, set_grid=grid)
    margins = m.as_dict()
    passed = {k: v > 0 for k, v in margins.items()}

    bp = behaviour_poses(cfg)
    ps = cfg.poses
    kw = dict(mu=cfg.mu, entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    path = joint_torques(p, lengths, bp.path_theta1, bp.path_theta2, **kw)
    fstar = holding_force(path, slice(None))[0]
    onset = float(fstar[0]) if np.isfinite(fstar[0]) else None

    # Rest pose: released from the top of the stroke with no force, the four-bar opens while
    # Q < 0 and stops at the first pose (going down) where Q >= 0.
    q0 = path.passive1[0] - path.passive2[0]
    rest = 0
    for i in range(len(q0) - 1, -1, -1):
        if q0[i] >= 0:
            rest = i
            break
    rest_pose = (float(np.degrees(bp.path_theta1[rest])), float(np.degrees(bp.path_theta2[rest])))

    # Snap-through at the onset: after starting to close at f*(open), the finger runs on to the
    # first pose whose holding force exceeds the onset force.
    snap = {"snaps": False, "jump_deg": 0.0, "at_force_n": onset}
    if onset is not None:
        beyond = np.nonzero(fstar[1:] > onset + 1e-9)[0]
        stop = int(beyond[0]) + 1 if beyond.size else len(fstar) - 1
        jump = float(np.degrees(bp.path_theta1[stop] - bp.path_theta1[0]))
        step = float(np.degrees(bp.path_theta1[1] - bp.path_theta1[0]))
        snap = {"snaps": jump > 1.5 * step, "jump_deg": jump if jump > 1.5 * step else 0.0,
                "at_force_n": onset}

    blocked = joint_torques(p, lengths, bp.blocked_theta1, bp.blocked_theta2, **kw)
    a2, p2 = blocked.fric2[0], blocked.passive2[0]
    f_env = np.where(a2 > 1e-12, np.maximum(-p2, 0.0) / np.where(a2 > 1e-12, a2, 1.0), np.inf)
    envelop_onset = float(np.max(f_env)) if np.all(np.isfinite(f_env)) else None
    set_json = None
    if grid is not None:
        tq = grid_torques(p, lengths, grid, **kw)
        set_onset = float(set_onset_n(tq)[0])
        set_json = {"margin": float(m.envelops_set[0]), "passed": bool(m.envelops_set[0] > 0),
                    "force_n": (1.0 - design.behaviour.envelop_force_margin) * cfg.f_envel,
                    "onset_n": set_onset if np.isfinite(set_onset) else None,
                    "poses": grid.n_poses, "points": grid.n_points, "held_poses": grid.n_held}
    return BehaviourReport(margins, passed, onset, envelop_onset, rest_pose, snap, set_json)
