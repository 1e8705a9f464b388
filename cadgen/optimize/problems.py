"""The kinetic search problem: bounds and feasibility rules from the template.

Feasibility rules (each returns a violation >= 0, in mm or rad, 0 when satisfied):

* routing points inside their link's material with ``fabrication.min_wall_mm`` around the tendon
  channel: |y| <= thickness/2 + max_boss_mm - (channel radius + wall), and x within the link
  (a routing point may sit on a boss grown out of the bar, up to ``max_boss_mm``);
* consecutive routing points at least ``MIN_POINT_GAP_MM`` apart, at every sampled pose;
* no routing point inside a mandrel (with its channel): distance from each joint of its link
  >= r + channel radius;
* the behaviour conditions of ``cadgen.kinetics.behaviour`` (opens, closes parallel, envelops,
  envelops the object set's contact poses ``behaviour.envelop_poses_deg`` when it lists any, and
  optionally no snap-through) with ``behaviour.min_margin``, when ``behaviour.require``;
* flexor exits that can be built (:mod:`cadgen.kinetics.spans`): at every routing point the line
  turns one way by at least ``EXIT_MIN_TURN_RAD`` over the joint ranges, and the equal-ripple miss
  of an exit post of the template's bend radius stays within ``fabrication.max_arm_error_mm``
  (the printed parts' posts are fitted better than that, so this is a conservative bound);
* springs within what real springs of their size can do: maximum torsion-spring deflection
  (pretension + joint travel) <= ``MAX_TORSION_DEFLECTION_RAD``; extensor stretch over the stroke
  <= ``MAX_EXTENSOR_STRETCH_MM`` (what the palm's extensor pocket leaves a catalog spring). The snap stage (:mod:`cadgen.parts.snap`) replaces these with real parts.

Default bounds: routing x over the link, y over the printable band; spring rates over the range
of small stock springs; mandrel radii from 1 mm to half the thinner adjacent link. A template's
``[bounds]`` table overrides any of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import limits
from ..design import KINETIC_PARAMS, Design
from ..limits import MAX_PRETENSION_RAD
from ..errors import DesignError
from ..kinetics.behaviour import (BehaviourPoses, behaviour_pose_angles, behaviour_poses, behaviour_violation,
                                  design_set_grid)
from ..kinetics.envelop_set import FlexGrid, GridTorques
from ..kinetics.shared import SharedPoses, shared_flexor
from ..kinetics.cost import CostConfig, cost, cost_constants, cost_terms, design_lengths
from ..kinetics.spans import exit_violation, free_spans, joint_samples, post_gap_violation, turns_of
from ..kinetics.torques import FlexorPath, flexor_path, routing_points
from .engine import Problem

MIN_POINT_GAP_MM = 3.0
#: Smallest turn of the line at a routing point's exit (rad) and the sampling of the joint ranges
#: for the exit rule (rad).
EXIT_MIN_TURN_RAD = np.radians(1.0)
EXIT_SAMPLE_STEP_RAD = np.radians(2.0)
EXIT_SAMPLE_MARGIN_RAD = np.radians(2.0)
# One turn of a torsion spring; the palm's 33.8 mm spring pocket leaves about 20 mm of stretch.
MAX_TORSION_DEFLECTION_RAD = MAX_PRETENSION_RAD
MAX_EXTENSOR_STRETCH_MM = limits.MAX_EXTENSOR_STRETCH_MM
SPRING_RATE_BOUNDS_NMM_PER_RAD = (0.5, 50.0)
EXTENSOR_RATE_BOUNDS_N_PER_MM = (0.02, 2.0)


def channel_margin_mm(design: Design) -> float:
    """Distance a routing point must keep from any free surface: channel radius plus wall."""
    fab = design.fabrication
    return 0.5 * (fab.tendon_diameter_mm + fab.channel_clearance_mm) + fab.min_wall_mm


def default_bounds(design: Design) -> dict[str, tuple[float, float]]:
    """Box bounds of the 16 kinetic parameters for this design's links (see module docstring)."""
    d = design.dimensions
    m = channel_margin_mm(design)
    boss = design.fabrication.max_boss_mm

    def band(thickness):
        h = thickness / 2 + boss - m
        return (-h, h)

    r1_max = min(d.palm_thickness_mm, d.proximal_thickness_mm) / 2
    r2_max = min(d.proximal_thickness_mm, d.distal_thickness_mm) / 2
    b = {
        "t0x": (-d.palm_length_mm, 0.0), "t0y": band(d.palm_thickness_mm),
        "t1x": (-d.proximal_length_mm, 0.0), "t1y": band(d.proximal_thickness_mm),
        "t2x": (-d.proximal_length_mm, 0.0), "t2y": band(d.proximal_thickness_mm),
        "t3x": (-d.distal_length_mm, 0.0), "t3y": band(d.distal_thickness_mm),
        "k1": SPRING_RATE_BOUNDS_NMM_PER_RAD, "pretension1": (0.0, MAX_TORSION_DEFLECTION_RAD),
        "k2": SPRING_RATE_BOUNDS_NMM_PER_RAD, "pretension2": (0.0, MAX_TORSION_DEFLECTION_RAD),
        "kl": EXTENSOR_RATE_BOUNDS_N_PER_MM, "dl": (0.0, MAX_EXTENSOR_STRETCH_MM),
        "r1": (1.0, r1_max), "r2": (1.0, r2_max),
    }
    for name, pair in design.bounds:
        if name in b:
            b[name] = pair
    return b


@dataclass(frozen=True)
class KineticSearch:
    """A kinetic Problem plus the mapping between its free parameters and full designs."""

    design: Design
    problem: Problem
    free: tuple[int, ...]  # indices into KINETIC_PARAMS
    base: np.ndarray  # the full 16-vector the fixed values come from

    def full(self, X: np.ndarray) -> np.ndarray:
        """(N, 16) full parameter rows for (N, n_free) free-parameter rows."""
        X = np.atleast_2d(X)
        out = np.repeat(self.base[None, :], len(X), axis=0)
        out[:, self.free] = X
        return out

    def design_for(self, x: np.ndarray) -> Design:
        """The design with the free parameters set to ``x`` (validated)."""
        return self.design.with_kinetic_vector(self.full(x)[0])


def exit_samples(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """The theta1 and theta2 samples (rad) the exit rules check the free spans at."""
    return joint_samples(design.model, step_rad=EXIT_SAMPLE_STEP_RAD, margin_rad=EXIT_SAMPLE_MARGIN_RAD)


def kinetic_violation(params: np.ndarray, design: Design, cfg: CostConfig | None = None, *,
                      samples: tuple[np.ndarray, np.ndarray] | None = None, points=None) -> np.ndarray:
    """Sum of the feasibility rules' violations for (N, 16) parameter rows (0 = feasible).
    ``samples``: :func:`exit_samples` of the design, when the caller keeps it; ``points``: the
    rows' :func:`~cadgen.kinetics.torques.routing_points` at ``cfg``'s poses, when the caller has
    them."""
    cfg = cfg or CostConfig.from_model(design.model)
    P = np.atleast_2d(params)
    d = design.dimensions
    m = channel_margin_mm(design)
    boss = design.fabrication.max_boss_mm
    v = np.zeros(len(P))

    def over(value, limit):
        return np.maximum(value - limit, 0.0)

    # Routing points inside the material (bar plus boss) with a wall around the channel.
    for ix, thick, length in ((0, d.palm_thickness_mm, d.palm_length_mm),
                              (2, d.proximal_thickness_mm, d.proximal_length_mm),
                              (4, d.proximal_thickness_mm, d.proximal_length_mm),
                              (6, d.distal_thickness_mm, d.distal_length_mm)):
        x, y = P[:, ix], P[:, ix + 1]
        v += over(np.abs(y), thick / 2 + boss - m)
        v += over(x, 0.0) + over(-x, length)

    # Spring deflections and extensor stretch over the stroke.
    ps = cfg.poses
    travel1 = float(np.max(ps.theta1) - ps.open_theta1)
    travel2 = float(np.max(ps.theta2) - ps.open_theta2)
    v += over(P[:, 9] + travel1, MAX_TORSION_DEFLECTION_RAD)
    v += over(P[:, 11] + max(travel2, 0.0), MAX_TORSION_DEFLECTION_RAD)
    stretch = P[:, 13] + P[:, 14] * travel1 + P[:, 15] * max(travel2, 0.0)
    v += over(stretch, MAX_EXTENSOR_STRETCH_MM)

    # Geometry at every sampled pose: point gaps and mandrel clearance.
    lengths = design_lengths(design)
    j1x, (j2x, j2y), pts = routing_points(P, lengths, ps.theta1, ps.theta2) if points is None else points
    ch = 0.5 * (design.fabrication.tendon_diameter_mm + design.fabrication.channel_clearance_mm)
    r1, r2 = P[:, 14:15], P[:, 15:16]
    for a, b in ((0, 1), (1, 2), (2, 3)):
        gap = np.hypot(pts[a][0] - pts[b][0], pts[a][1] - pts[b][1])
        v += np.sum(over(MIN_POINT_GAP_MM, gap), axis=1)
    # Flexor exits that can carry the free spans (see cadgen.kinetics.spans).
    fab = design.fabrication
    th1, th2 = exit_samples(design) if samples is None else samples
    spans = free_spans(P, lengths, th1, th2, entry=design.model.flexor_entry)  # once for both rules
    v += exit_violation(turns_of(spans), radius_mm=fab.min_bend_radius_mm + fab.tendon_diameter_mm / 2,
                        max_miss_mm=fab.max_arm_error_mm, min_turn_rad=EXIT_MIN_TURN_RAD)
    v += post_gap_violation(P, lengths, th1, th2, entry=design.model.flexor_entry,
                            radius_mm=fab.min_bend_radius_mm + fab.tendon_diameter_mm / 2,
                            tendon_d_mm=fab.tendon_diameter_mm, clearance_mm=fab.running_clearance_mm,
                            spans=spans)
    for k, joints in ((0, ((j1x, 0.0, r1),)),
                      (1, ((j1x, 0.0, r1), (j2x, j2y, r2))),
                      (2, ((j1x, 0.0, r1), (j2x, j2y, r2))),
                      (3, ((j2x, j2y, r2),))):
        for jx, jy, r in joints:
            dist = np.hypot(pts[k][0] - jx, pts[k][1] - jy)
            v += np.sum(over(r + ch, dist), axis=1)
    return v


def total_violation(params: np.ndarray, design: Design, cfg: CostConfig,
                    set_grid: FlexGrid | None = None, *, samples=None,
                    poses: BehaviourPoses | None = None, flexor: FlexorPath | None = None,
                    set_torques: GridTorques | None = None, points=None) -> np.ndarray:
    """Fabrication rules plus, when the template requires them, the behaviour conditions
    (``set_grid``: the design's :func:`~cadgen.kinetics.behaviour.design_set_grid`, computed here
    when not given; ``samples``: :func:`exit_samples`, ``poses``:
    :func:`~cadgen.kinetics.behaviour.behaviour_poses`, both computed here when not given;
    ``flexor``: the rows' flexor path at those poses, ``set_torques``: their grid torques on
    ``set_grid``, ``points``: their routing points at ``cfg``'s poses, when the caller has them)."""
    v = kinetic_violation(params, design, cfg, samples=samples, points=points)
    b = design.behaviour
    if b.require:
        grid = design_set_grid(design) if set_grid is None else set_grid
        v = v + behaviour_violation(params, design_lengths(design), cfg, min_margin=b.min_margin,
                                    no_snap_through=b.no_snap_through, open_force_n=b.open_force_n,
                                    envelop_force_margin=b.envelop_force_margin, set_grid=grid,
                                    poses=poses, flexor=flexor, set_torques=set_torques)
    return v


def _shared_flexor_evaluation(design: Design, cfg: CostConfig, full, *, grid, samples, poses):
    """X -> (S, violation) with one flexor geometry for Alg. 1's poses, the behaviour conditions'
    and the object set's grid (:mod:`cadgen.kinetics.shared`: what objective and violation
    compute apart), value for value the same."""
    ps = cfg.poses
    lengths = design_lengths(design)
    n_cost = ps.theta1.size
    th1, th2 = behaviour_pose_angles(poses)
    th1, th2 = np.concatenate([ps.theta1, th1]), np.concatenate([ps.theta2, th2])
    shared = SharedPoses.make(th1, th2, n_cost, grid if design.behaviour.require else None)
    open_theta = (ps.open_theta1, ps.open_theta2)
    constants = cost_constants(cfg, lengths)

    def evaluate(X):
        P = full(X)
        flex = shared_flexor(P, lengths, shared, mu=cfg.mu, entry=cfg.entry, open_theta=open_theta)
        path = flex.path
        terms = cost_terms(P, lengths, cfg, path=path.columns(slice(0, n_cost)), constants=constants)
        s = np.sqrt(np.sum(terms * terms, axis=1))
        return s, total_violation(P, design, cfg, grid, samples=samples, poses=poses,
                                  flexor=path.columns(slice(n_cost, None)), set_torques=flex.grid,
                                  points=flex.cost_points)

    return evaluate


def kinetic_problem(design: Design, fixed: dict[str, float] | None = None,
                    objective=None) -> KineticSearch:
    """The kinetic search over the parameters not in ``fixed`` (name -> value).

    ``objective(full_params (N, 16)) -> (N,)`` defaults to S of Alg. 1 under the design's model.
    """
    fixed = dict(fixed or {})
    for name in fixed:
        if name not in KINETIC_PARAMS:
            raise DesignError(design.source, f"fixed.{name}", fixed[name],
                              "unknown kinetic parameter; allowed: " + ", ".join(KINETIC_PARAMS))
    base = np.array(design.kinetic_vector(), dtype=float)
    for name, value in fixed.items():
        base[KINETIC_PARAMS.index(name)] = float(value)
    free = tuple(i for i, n in enumerate(KINETIC_PARAMS) if n not in fixed)
    bounds = default_bounds(design)
    lower = np.array([bounds[KINETIC_PARAMS[i]][0] for i in free])
    upper = np.array([bounds[KINETIC_PARAMS[i]][1] for i in free])
    cfg = CostConfig.from_model(design.model)
    lengths = design_lengths(design)
    grid = design_set_grid(design)
    samples = exit_samples(design)
    poses = behaviour_poses(cfg)

    def full(X):
        X = np.atleast_2d(X)
        out = np.repeat(base[None, :], len(X), axis=0)
        out[:, free] = X
        return out

    def violation(X):
        return total_violation(full(X), design, cfg, grid, samples=samples, poses=poses)

    evaluate = None
    if objective is None:
        def objective(P):
            return cost(P, lengths, cfg)[0]

        if design.behaviour.require:
            evaluate = _shared_flexor_evaluation(design, cfg, full, grid=grid, samples=samples, poses=poses)

    x0 = base[list(free)]
    x0 = x0 if np.all((x0 >= lower) & (x0 <= upper)) else None
    problem = Problem(
        names=tuple(KINETIC_PARAMS[i] for i in free),
        lower=lower, upper=upper,
        objective=lambda X: objective(full(X)),
        violation=violation,
        x0=x0,
        evaluate=evaluate,
    )
    return KineticSearch(design=design, problem=problem, free=free, base=base)
