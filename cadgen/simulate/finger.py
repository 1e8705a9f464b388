"""The finger as the simulator sees it: torque field of Eq. 1 per friction regime, and constraints.

Torques come from :func:`cadgen.kinetics.torques.joint_torques` (one model for the whole
project), evaluated at a pose and its finite-difference neighbours in one call by
:class:`cadgen.kinetics.few_poses.FewPoseTorques` (the same values, without the fixed cost of
the batched code on a handful of poses). Constraints (all unilateral, g >= 0):

* joint stops: theta1 in [open pose, THETA1_MAX_DEG], theta2 in [THETA2_MIN_DEG, THETA2_MAX_DEG]
  (the distal joint cannot hyperextend; the paper's hardware stops it);
* the passive constraint tendon: theta1 + theta2 >= 90 deg (it can only pull);
* the two fingers meet at the symmetry plane x = 0: the distal joint (the larger of the printed
  knuckle, :mod:`cadgen.geometry.joint`, and a round bar end of half the link thickness) and the
  fingertip (a round bar end of half the link thickness) stay at x >= 0 (the mirror finger does
  the same, so the fingertips touch instead of passing through each other);
* object contacts, from :func:`cadgen.dimensions.contact.link_contacts` (mm gaps), frictionless
  in the finger's equilibrium (see :mod:`cadgen.simulate.quasistatic`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..catalog import load
from ..design import Design
from ..geometry.joint import joint_layout
from ..kinetics.finger import pose_set
from ..kinetics.few_poses import FewPoseTorques
from ..kinetics.travel import THETA1_MAX_DEG, THETA2_MAX_DEG, THETA2_MIN_DEG  # noqa: F401  (the stops)
from .solver import Constraint

FD_STEP_RAD = 1e-6  # central differences of the torque field
CONTACT_RANGE_MM = 7.0  # contacts farther than this cannot close within one flow step (3 deg x 118 mm = 6.2 mm)

CLOSING, OPENING = "closing", "opening"
MEMO_POSES = 4096  # torque evaluations a finger keeps (a ramp needs ~2000 distinct ones)


@dataclass(frozen=True)
class FingerModel:
    """The numbers of one design that the simulation needs (right-hand finger)."""

    params: np.ndarray  # (16,) kinetic parameters in KINETIC_PARAMS order
    lengths_mm: np.ndarray  # (3,) palm (joint to joint), proximal, distal
    thickness_mm: np.ndarray  # (3,) palm, proximal, distal
    open_theta: tuple[float, float]  # rad, the first fingertip pose
    mu: float
    entry: tuple[float, float]
    j2_radius_mm: float = 0.0  # the printed distal-joint knuckle's radius (the fingers meet there)

    @classmethod
    def of(cls, design: Design) -> "FingerModel":
        poses = pose_set(design.model)
        v = design.dimension_vector()
        return cls(
            params=np.asarray(design.kinetic_vector(), dtype=float),
            lengths_mm=np.array([v[0], v[2], v[4]]),
            thickness_mm=np.array([v[1], v[3], v[5]]),
            open_theta=(poses.open_theta1, poses.open_theta2),
            mu=design.model.mu,
            entry=design.model.flexor_entry,
            j2_radius_mm=joint_layout(design, load.bearing(design.fabrication.bearing)).knuckle_r_mm,
        )

    @property
    def theta1_limits(self) -> tuple[float, float]:
        return self.open_theta[0], np.radians(THETA1_MAX_DEG)

    @cached_property
    def _torques(self) -> FewPoseTorques:
        return FewPoseTorques(self.params, self.lengths_mm, entry=self.entry, open_theta=self.open_theta)

    @cached_property
    def _seen(self) -> dict:
        """The torques already evaluated, by (theta1 values, theta2 values, mu)."""
        return {}

    def _eval(self, theta1, theta2, mu):
        """The torques at the poses, each set of poses evaluated once: a simulation asks again and
        again for the same ones (the static band, the flexor length and the torque field at the
        pose a step rests at: three in four calls repeat one). The values are a pure function of
        the poses, and callers only read them, so a repeat gets the very same object."""
        key = (tuple(np.atleast_1d(theta1).tolist()), tuple(np.atleast_1d(theta2).tolist()), float(mu))
        seen = self._seen
        tq = seen.get(key)
        if tq is None:
            if len(seen) >= MEMO_POSES:
                seen.clear()
            tq = seen[key] = self._torques.torques(theta1, theta2, mu)
        return tq

    def torque_field(self, force_n: float, regime: str):
        """tau(theta) -> (tau (2,), J (2, 2)) with the motor pulling ``force_n`` while the tendon
        slides in (closing: friction mu) or is paid out (opening: friction -mu)."""
        mu = self.mu if regime == CLOSING else -self.mu
        h = FD_STEP_RAD

        def field(theta):
            t1 = theta[0] + np.array([0.0, h, -h, 0.0, 0.0])
            t2 = theta[1] + np.array([0.0, 0.0, 0.0, h, -h])
            a, b = self._eval(t1, t2, mu).moving(force_n)
            a, b = a[0], b[0]
            tau = np.array([a[0], b[0]])
            J = np.array([[(a[1] - a[2]) / (2 * h), (a[3] - a[4]) / (2 * h)],
                          [(b[1] - b[2]) / (2 * h), (b[3] - b[4]) / (2 * h)]])
            return tau, J

        return field

    def static_band(self, theta):
        """What static tendon friction allows at a pose (the tendon at rest).

        Returns (arms (2,) mm, c1, cb, passive (2,) N·mm): the flexor's moment arms, the passive
        torques, and the capstan ratios of the closing regime, c1 from the motor to the tension
        acting at J1 and cb from there to the tension acting at J2. At rest each group of direction
        changes holds any ratio between its closing and opening value (capstan(angle, -mu) =
        1 / capstan(angle, mu)), so the tension at J1 per newton lies in [c1, 1 / c1] and the one
        at J2 within [cb, 1 / cb] of it.
        """
        tq = self._eval(theta[0], theta[1], self.mu)
        arms = np.array([tq.free1[0, 0], tq.free2[0, 0]])
        fric = np.array([tq.fric1[0, 0], tq.fric2[0, 0]])
        # A zero arm makes its ratio irrelevant to the torque: fold it into the other group.
        cut = np.where(np.abs(arms) > 1e-9, fric / np.where(np.abs(arms) > 1e-9, arms, 1.0), np.nan)
        c1 = cut[0] if np.isfinite(cut[0]) else 1.0
        cb = cut[1] / c1 if np.isfinite(cut[1]) else 1.0
        return arms, float(c1), float(min(cb, 1.0)), np.array([tq.passive1[0, 0], tq.passive2[0, 0]])

    def flexor_length_mm(self, theta) -> float:
        """Flexor path length t0 -> t3 (mm) at a pose."""
        return float(self._eval(theta[0], theta[1], 0.0).flexor_length[0, 0])

    def joints(self, theta):
        """Palm-frame positions of J1, J2 and the fingertip (each (2,) mm)."""
        L0, L1, L2 = self.lengths_mm
        j1 = np.array([0.5 * L0, 0.0])
        j2 = j1 + L1 * np.array([np.cos(theta[0]), np.sin(theta[0])])
        phi = theta[0] + theta[1]
        tip = j2 + L2 * np.array([np.cos(phi), np.sin(phi)])
        return j1, j2, tip

    def joint_constraints(self, theta) -> list[Constraint]:
        """Stops, passive tendon and the symmetry plane at pose ``theta``."""
        lo1, hi1 = self.theta1_limits
        lo2, hi2 = np.radians(THETA2_MIN_DEG), np.radians(THETA2_MAX_DEG)
        L1, L2 = self.lengths_mm[1], self.lengths_mm[2]
        _, j2, tip = self.joints(theta)
        s1, s12 = np.sin(theta[0]), np.sin(theta[0] + theta[1])
        c1, c12 = np.cos(theta[0]), np.cos(theta[0] + theta[1])
        half_j2 = max(0.5 * max(self.thickness_mm[1], self.thickness_mm[2]), self.j2_radius_mm)
        half_tip = 0.5 * self.thickness_mm[2]
        return [
            Constraint("theta1_open_stop", theta[0] - lo1, np.array([1.0, 0.0])),
            Constraint("theta1_closed_stop", hi1 - theta[0], np.array([-1.0, 0.0])),
            Constraint("theta2_straight_stop", theta[1] - lo2, np.array([0.0, 1.0])),
            Constraint("theta2_closed_stop", hi2 - theta[1], np.array([0.0, -1.0])),
            Constraint("passive_tendon", theta[0] + theta[1] - 0.5 * np.pi, np.array([1.0, 1.0])),
            Constraint("fingers_meet_distal_joint", j2[0] - half_j2, np.array([-L1 * s1, 0.0]),
                       np.array([[-L1 * c1, 0.0], [0.0, 0.0]])),
            Constraint("fingers_meet_fingertip", tip[0] - half_tip,
                       np.array([-L1 * s1 - L2 * s12, -L2 * s12]),
                       np.array([[-L1 * c1 - L2 * c12, -L2 * c12], [-L2 * c12, -L2 * c12]])),
        ]


def contact_constraint(name: str, gap_mm: float, point_xy, normal_xy, pivots) -> Constraint:
    """A link-object contact as a constraint: d gap / d theta_k = n . (e_z x (p - J_k)) for each
    joint k proximal to the link (``pivots`` maps joint index -> joint position)."""
    p = np.asarray(point_xy, dtype=float)
    n = np.asarray(normal_xy, dtype=float)
    grad = np.zeros(2)
    for k, j in pivots.items():
        r = p - j
        grad[k] = n[0] * (-r[1]) + n[1] * r[0]
    return Constraint(name, float(gap_mm), grad)
