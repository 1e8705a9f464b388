"""Does an enveloping grasp hold once both links touch? The proximal link must stay on the object.

The closing model (:mod:`.closing`) finds where the links touch; it says nothing about forces.
In the grasp the object is fixed, the contacts are frictionless (the simulator's model,
:mod:`cadgen.simulate.quasistatic`) and the proximal joint is held by its tendon torque alone:
nothing locks it. With tau1, tau2 the joint torques of the tendon and the springs at the contact
pose, the distal contact carries lambda_d = tau2 / -m2 and the proximal contact
lambda_p = (tau1 - (m1 / m2) tau2) / -m_p, where m1 / m2 is the distal contact's lever ratio
(:func:`.closing.distal_lever_ratio`). The grasp holds only with lambda_p >= 0:

    tau1 - (m1 / m2) tau2 >= 0,

and with lambda_d >= 0, tau2 >= 0 (the distal joint presses the distal link on the object; the
kinetic search's ``envelops_set`` holds it along the flex path to the set's contact poses).

Otherwise the distal contact's load opens the proximal joint: the proximal link lifts off and
the fingertip slides along the object until the distal joint reaches its stop (the simulator
calls this "ejected": the proximal link touched the object, then lost contact). This happens
where the fingertip's rounded end meets a face almost square to the distal link, just above J2's
height: there |m2| is a few mm against m1's 60-90 mm (ratio 10-17), while a tendon-driven finger's
tau1 / tau2 at the enveloping force is 6-12.

The condition is checked at two tendon forces: the set's margin force
(1 - ``behaviour.envelop_force_margin``) x f_envel and f_envel itself. The torques are affine in
the force and lambda_p is linear in them, so it holds over the whole range between those two
forces exactly when it holds at both; below the margin force, down to where the distal joint
starts flexing (tau2 = 0, lambda_d = 0, lambda_p = tau1 / -m_p > 0 by the kinetic search's
``envelops_set``), it is linear too, and positive at that end.

The margin reported per case is the worse, over both forces, of (tau1 - r tau2) / (|tau1| +
|r tau2|) (the sign of lambda_p) and tau2 / |tau| (the sign of lambda_d), in [-1, 1].

The rule needs the joint torques, so it belongs to a finished design: the dims search and the
dims stage use the geometry alone, the snap stage's coverage of the final design applies it.
"""

from __future__ import annotations

import numpy as np

from ..design import Design
from ..kinetics.cost import CostConfig, design_lengths
from ..kinetics.envelop_set import holding_margin
from ..kinetics.torques import joint_torques


def hold_forces_n(design: Design) -> tuple[float, float]:
    """The two tendon forces the condition is checked at (N): the margin force and f_envel."""
    f = design.model.f_envel_n
    return (1.0 - design.behaviour.envelop_force_margin) * f, f


def hold_margin(design: Design, theta1, theta2, lever_ratio) -> np.ndarray:
    """(n,) the holding margin (see the module docstring) of contact poses theta1, theta2 (rad)
    with their distal contacts' lever ratios; -1 where the ratio is inf (the distal contact
    cannot resist the distal joint's flexion)."""
    t1 = np.asarray(theta1, dtype=float).ravel()
    t2 = np.asarray(theta2, dtype=float).ravel()
    r = np.asarray(lever_ratio, dtype=float).ravel()
    if not t1.size:
        return np.zeros(0)
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    tq = joint_torques(np.asarray(design.kinetic_vector(), dtype=float)[None], design_lengths(design),
                       t1, t2, mu=cfg.mu, entry=cfg.entry, open_theta=(ps.open_theta1, ps.open_theta2))
    finite = np.isfinite(r)
    rr = np.where(finite, r, 0.0)
    worst = np.ones(t1.size)
    for force in hold_forces_n(design):
        a, b = (np.ravel(v) for v in tq.moving(force))
        worst = np.minimum(worst, holding_margin(a, b, rr))
    return np.where(finite, worst, -1.0)


def hold_check(design: Design):
    """The hold condition of ``design`` as the coverage takes it: (theta1, theta2, ratio) -> margin."""
    return lambda theta1, theta2, ratio: hold_margin(design, theta1, theta2, ratio)
