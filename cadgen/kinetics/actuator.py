"""What the motor and spool must do: flexor travel from open to closed and tendon force for a grip.

Travel: the flexor path length t0 -> t3 (``joint_torques(...).flexor_length``) at the open pose
minus its length at the closed poses: the last fingertip pose (parallel closing done) and the
pose of the whole set that shortens the flexor most. Both fingers' flexors are wound on the one
spool, so the spool takes up one finger's travel and pulls both fingers' tensions.

Force: a parallel (fingertip) grasp squeezing an object with ``grip_force_n`` on each distal link,
normal to its inner face at mid-link. With the distal links held parallel by the passive
constraint tendon (a one-sided limit theta1 + theta2 >= 90 deg whose reaction acts as (1, 1) on
the joints), equilibrium is  f a + p - F c + lambda (1, 1) = 0  with a the flexor torque per
newton, p the springs and extensor, c = (L1 cos theta2 + L2/2, L2/2) the contact's moment arms
and lambda >= 0 the constraint's reaction: two equations for f and lambda at each fingertip pose.
It is solved with the frictionless flexor (holding, tendon at rest) and with friction (the motor
still pulling in, tendon sliding towards the motor), which needs more.

Enveloping: the kinetic model closes the fingers round an object with the flexor pulled at
``model.f_envel_n`` (its enveloping force level, tendon sliding towards the motor); the motor must
reach that tension in both flexors at any pose of the stroke.

Run-out: these tensions are taken at t0's side (the palm). From the palm's bottom face each line
turns into its drum's plane over an idler of two ball bearings
(:mod:`cadgen.catalog.idler`), whose rolling friction raises the tension by ``runout_factor``
on the way to the drum; the wrap is bounded by the largest a line leaving along
-``model.flexor_entry`` can have to reach a horizontal line (pi/2 + asin |entry_x|; the built
wrap is checked against it in :mod:`cadgen.geometry.drive_check`).

The one requirement at the spool is the larger of the two, times the run-out's factor:
``spool_force_n`` = runout_factor x max(2 x squeezing tendon force at the grip, 2 x f_envel),
and ``governs`` says which one it is. The actuator selection, the spool, the BOM and the report
all read this one record.
"""

from __future__ import annotations

import math

import numpy as np

from ..catalog.idler import (BEARINGS_PER_IDLER, ROLLING_FRICTION_MU, ROLLING_FRICTION_SOURCE,
                             idler_line_radius_mm, idler_tension_factor, select_idler_bearing)
from ..design import Design
from ..errors import CadgenError
from ..kinetics.cost import design_lengths
from ..kinetics.finger import FINGERTIP, pose_set
from ..kinetics.torques import joint_torques


def actuator_requirements(design: Design, grip_force_n: float) -> dict:
    """Flexor travel (mm) and the tendon/spool force (N) for ``grip_force_n`` per finger (see module)."""
    if not grip_force_n > 0:
        raise CadgenError(f"--grip-force = {grip_force_n:g}: must be > 0 N")
    ps = pose_set(design.model)
    params = np.array(design.kinetic_vector(), dtype=float)
    lengths = design_lengths(design)
    theta1 = np.concatenate([[ps.open_theta1], ps.theta1])
    theta2 = np.concatenate([[ps.open_theta2], ps.theta2])
    opening = {}
    for regime, mu in (("holding", 0.0), ("squeezing", design.model.mu)):
        opening[regime] = joint_torques(params, lengths, theta1, theta2, mu=mu,
                                        entry=design.model.flexor_entry,
                                        open_theta=(ps.open_theta1, ps.open_theta2))
    tq = opening["holding"]
    length = tq.flexor_length[0]
    open_len = float(length[0])
    fingertip = np.flatnonzero(ps.kind == FINGERTIP) + 1
    last_tip = int(fingertip[-1])
    shortest = int(np.argmin(length[1:])) + 1

    L1, L2 = design.dimensions.proximal_length_mm, design.dimensions.distal_length_mm
    per_pose = []
    worst = {"holding": 0.0, "squeezing": 0.0}
    for k in fingertip:
        c = np.array([L1 * np.cos(theta2[k]) + 0.5 * L2, 0.5 * L2])
        row = {"theta1_deg": float(np.degrees(theta1[k])), "theta2_deg": float(np.degrees(theta2[k])),
               "travel_mm": open_len - float(length[k])}
        for regime, t in opening.items():
            if regime == "holding":
                a = np.array([t.free1[0, k], t.free2[0, k]])
            else:
                a = np.array([t.fric1[0, k], t.fric2[0, k]])
            p = np.array([t.passive1[0, k], t.passive2[0, k]])
            # [a | (1, 1)] (f, lambda) = F c - p
            m = np.column_stack([a, [1.0, 1.0]])
            if abs(np.linalg.det(m)) < 1e-12:
                row[f"{regime}_tendon_n"] = None
                row[f"{regime}_constraint_nmm"] = None
                continue
            f, lam = np.linalg.solve(m, grip_force_n * c - p)
            ok = f >= 0 and lam >= 0
            row[f"{regime}_tendon_n"] = float(f) if ok else None
            row[f"{regime}_constraint_nmm"] = float(lam)
            if ok:
                worst[regime] = max(worst[regime], float(f))
        per_pose.append(row)
    runout = runout_loss(design)
    k = runout["factor"]
    grip_spool = 2 * worst["squeezing"] * k
    envelop_spool = 2 * design.model.f_envel_n * k
    return {
        "grip_force_n": grip_force_n,
        "open_flexor_length_mm": open_len,
        "travel_to_parallel_closed_mm": open_len - float(length[last_tip]),
        "travel_max_mm": open_len - float(length[shortest]),
        "travel_max_pose_deg": [float(np.degrees(theta1[shortest])), float(np.degrees(theta2[shortest]))],
        "tendon_force_holding_n": worst["holding"],
        "tendon_force_squeezing_n": worst["squeezing"],
        "enveloping_tendon_force_n": design.model.f_envel_n,
        "spool_force_grip_n": grip_spool,
        "spool_force_enveloping_n": envelop_spool,
        "spool_force_n": max(grip_spool, envelop_spool),
        "spool_force_at_palm_n": max(grip_spool, envelop_spool) / k,
        "runout_factor": k,
        "runout": runout,
        "governs": "grip" if grip_spool >= envelop_spool else "enveloping",
        "fingertip_poses": per_pose,
        "notes": ("per finger; both flexors on one spool: spool travel = travel_max_mm, spool force ="
                  " runout_factor x the larger of 2 x tendon_force_squeezing_n (the grip) and 2 x"
                  " enveloping_tendon_force_n (model.f_envel_n), the tensions at t0's side raised by the"
                  " run-out's idler on the way to the drum; poses with no equilibrium (tendon or"
                  " constraint pushing) are null and left out of the maximum"),
    }


def runout_wrap_max_rad(design: Design) -> float:
    """The largest wrap a line leaving the palm along -``model.flexor_entry`` can take on its idler
    to run horizontally to the drum: the angle between that direction and a horizontal one is at
    most pi/2 + asin |entry_x| (rad)."""
    ex, ey = design.model.flexor_entry
    return math.pi / 2 + math.asin(min(1.0, abs(ex) / math.hypot(ex, ey)))


def runout_loss(design: Design) -> dict:
    """The run-out's idler and its tension factor drum / palm (see the module; CadgenError in one
    line when no catalog bearing makes an idler for this line)."""
    fab = design.fabrication
    try:
        b = select_idler_bearing(line_diameter_mm=fab.tendon_diameter_mm, min_bend_radius_mm=fab.min_bend_radius_mm,
                                 part=design.actuator.idler_bearing)
    except CadgenError as exc:
        raise CadgenError(f"{design.source}: actuator.idler_bearing = {design.actuator.idler_bearing!r}: {exc}") from None
    r = idler_line_radius_mm(b, fab.tendon_diameter_mm)
    wrap = runout_wrap_max_rad(design)
    return {"kind": "idler", "bearing": b.part_id, "bearings_per_idler": BEARINGS_PER_IDLER,
            "line_radius_mm": r, "bore_mm": b.bore_mm, "wrap_max_deg": math.degrees(wrap),
            "rolling_friction_mu": ROLLING_FRICTION_MU, "source": ROLLING_FRICTION_SOURCE,
            "factor": idler_tension_factor(bore_mm=b.bore_mm, line_radius_mm=r, wrap_rad=wrap)}


def holdable_grip_n(design: Design, spool_force_n: float, *, tol_n: float = 1e-3) -> float:
    """The largest grip force per finger (N) whose squeezing spool force (2 x tendon force while
    pulling in, times the run-out's factor) stays within ``spool_force_n``; 0 when not even a
    vanishing grip does.

    The squeezing force is affine in the grip at each fingertip pose and the requirement is their
    maximum, so it rises with the grip: bisection on [0, 1000 N] (the grip field's upper limit).
    """
    def needs(grip: float) -> float:
        return actuator_requirements(design, grip)["spool_force_grip_n"]

    lo, hi = 0.0, 1000.0
    if needs(max(tol_n, 1e-6)) > spool_force_n:
        return 0.0
    if needs(hi) <= spool_force_n:
        return hi
    while hi - lo > tol_n:
        mid = 0.5 * (lo + hi)
        if mid > 0 and needs(mid) <= spool_force_n:
            lo = mid
        else:
            hi = mid
    return lo
