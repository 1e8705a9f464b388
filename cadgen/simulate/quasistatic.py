"""Quasi-static closing simulation: the equilibrium pose traced over a force schedule.

The motor tendon force runs 0 -> f_max -> 0 in equal steps. At each step the finger moves from
its previous pose to the equilibrium the damped flow reaches (:func:`cadgen.simulate.solver.settle`)
under the torques of Eq. 1 and the constraints of :mod:`cadgen.simulate.finger`.

Tendon friction acts against the tendon's sliding (the motor's end decides the direction; the
model of :mod:`cadgen.kinetics.torques` applies the same direction at every routing point):

* closing: the tendon slides in (flexor path shortens), torques with friction +mu;
* opening: the tendon is paid out (flexor path lengthens), torques with friction -mu;
* holding: the tendon is at rest. Each group of direction changes (before J1, between J1 and
  J2) then acts as a play: the tension beyond it stays put until the ratio across it leaves
  its static band [capstan(+mu), capstan(-mu)]. The finger holds while the constraints balance
  the torques of those tensions; only then does it slide (the trend's regime first). This band
  causes hysteresis: a finger closed at f_peak holds until the force falls below about
  f_peak c1^2 (c1 = the closing ratio before J1).

A step whose pose moves more than SNAP_DEG is refined by halving its force increment until the
increment is below SNAP_RESOLUTION_N; a jump that survives the refinement is a snap: the branch
of equilibria ended and the finger flew to a distant one. Its force is then known to within
SNAP_RESOLUTION_N whatever the step size, and the poses between steps follow the same
continuation, so the result does not depend on the step size beyond that.

Objects are fixed in the palm frame (centred at x = 0, centre at ``center_y_mm``). The finger's
contacts are frictionless in its equilibrium (with a fixed object, contact friction would leave
the two-joint finger's contact forces statically indeterminate). The friction coefficient
``contact_mu`` enters the object's holding test: the normal forces of both fingers must not push
the object out of the grasp (away from the palm) by more than friction along the contact
tangents can resist. With contact_mu = 1 a proximal contact alone holds for theta1 >= 45 deg,
the paper's rule (Sec. IV).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import nnls

from ..design import Design
from ..errors import CadgenError
from .finger import CLOSING, CONTACT_RANGE_MM, OPENING, FingerModel, contact_constraint
from .solver import Constraint, Equilibrium, settle
from ..dimensions.contact import link_contacts
from ..dimensions.objects import parse_object
from ..dimensions.shapes import profile_polygon
from .depth import default_center_y_mm

HOLDING = "holding"
SNAP_DEG = 3.0  # a step moving farther than this is refined; surviving refinement = snap
SNAP_RESOLUTION_N = 1e-3  # refinement stops below this force increment
SLIDE_TOL_MM = 1e-7  # tendon travel that counts as sliding
ACTIVE_GAP_TOL = 1e-6  # a constraint within this of its limit counts as active (rad or mm)
HOLD_TOL_NMM = 1e-4  # torque the constraints may leave unbalanced at a held pose, N·mm
REUSE_RAD = 1e-5  # contacts are extrapolated this close to their last exact evaluation
CONTACT_FD_RAD = 1e-5  # central-difference step of the contact Hessians
STILL_RAD = 1e-9  # a flow that moves the finger less than this leaves it where it is
DEFAULT_STEPS = 160  # force increments per ramp
DEFAULT_CONTACT_MU = 1.0
PARALLEL_TOL_DEG = 2.0
PUSH_TOL = 1e-6  # outward push, per newton of contact force, below the solver's resolution
CONTACTS = ("contact_proximal", "contact_distal")
OUTCOMES = ("fingertip", "enveloping", "ejected", "none", "unresolved")
#: Work cap of one simulation, in solver iterations (a typical run needs 500-800). A run that
#: reaches it stops where it is and ends "unresolved", saying at which force: a non-smooth
#: contact (a polygon's vertices rolling over a link) can make the refinement of every step
#: run down to SNAP_RESOLUTION_N.
MAX_SOLVER_ITERATIONS = 5000


@dataclass(frozen=True)
class Step:
    """One force step of the schedule."""

    force_n: float
    theta1_rad: float
    theta2_rad: float
    regime: str  # closing, opening or holding
    active: tuple[str, ...]  # constraints at their limit
    forces: dict[str, float]  # constraint multipliers: N for contacts/fingers, N·mm for joints
    tendon_travel_mm: float  # flexor pulled in since the open pose
    tension_n: tuple[float, float]  # flexor tension acting at J1 and at J2 (N)
    residual_nmm: float  # torque left unbalanced (held by static tendon friction when holding)
    converged: bool
    stable: bool

    @property
    def sum_deg(self) -> float:
        return float(np.degrees(self.theta1_rad + self.theta2_rad))

    @property
    def fingers_meet(self) -> bool:
        """The two fingers press on each other at the symmetry plane (the gripper is shut)."""
        return any(a.startswith("fingers_meet") for a in self.active)

    @property
    def touching(self) -> tuple[str, ...]:
        """Object contacts at this step (link names)."""
        return tuple(c.split("_")[1] for c in CONTACTS if c in self.active)

    def to_json(self) -> dict:
        return {
            "force_n": round(self.force_n, 6),
            "theta1_deg": round(float(np.degrees(self.theta1_rad)), 6),
            "theta2_deg": round(float(np.degrees(self.theta2_rad)), 6),
            "regime": self.regime,
            "active": list(self.active),
            "forces": {k: round(v, 6) for k, v in sorted(self.forces.items())},
            "tendon_travel_mm": round(self.tendon_travel_mm, 6),
            "tension_n": [round(v, 6) for v in self.tension_n],
            "converged": self.converged,
            "stable": self.stable,
        }


@dataclass(frozen=True)
class Event:
    """Something the quasi-static path cannot follow smoothly: a snap or a lost contact."""

    kind: str  # "snap" or "contact_lost"
    force_n: float
    theta_from_deg: tuple[float, float]
    theta_to_deg: tuple[float, float]
    note: str = ""


@dataclass(frozen=True)
class Simulation:
    """The traced schedule and what it means."""

    design_name: str
    object_spec: str | None
    center_y_mm: float | None
    f_max_n: float
    contact_mu: float
    open_theta: tuple[float, float]
    steps: tuple[Step, ...]
    events: tuple[Event, ...]
    outcome: str
    outcome_note: str
    peak_index: int = field(default=0)  # index of the f_max step

    @property
    def grasp(self) -> Step:
        """The step at f_max (the grasp the outcome describes)."""
        return self.steps[self.peak_index]

    @property
    def parallel_error_deg(self) -> float:
        """Largest |theta1 + theta2 - 90 deg| over the parallel stroke: the steps where the finger
        touches neither the object nor the other finger and the distal joint is off its straight
        stop. The stroke ends where theta2 reaches that stop (theta1 = 90 deg): beyond it the
        straight finger can only lean inwards until the fingertips meet (the gripper is shut)."""
        free = [abs(s.sum_deg - 90.0) for s in self.steps if not s.touching and not s.fingers_meet
                and "theta2_straight_stop" not in s.active]
        return float(max(free)) if free else 0.0

    @property
    def returns_open(self) -> bool:
        """After the release the finger is back at its open pose (within 0.1 deg)."""
        last = self.steps[-1]
        err = np.degrees(np.abs(np.array([last.theta1_rad, last.theta2_rad]) - self.open_theta))
        return bool(np.all(err <= 0.1))

    @property
    def open_again_n(self) -> float | None:
        """Largest release force from which on the finger stays at its open pose (within 0.1
        deg), or None if it does not end there."""
        force = None
        for s in reversed(self.steps[self.peak_index:]):
            err = np.degrees(np.abs(np.array([s.theta1_rad, s.theta2_rad]) - self.open_theta))
            if np.any(err > 0.1):
                break
            force = s.force_n
        return force

    def force_window_n(self, tol_deg: float = PARALLEL_TOL_DEG) -> tuple[float, float] | None:
        """Closing forces (loading ramp) at which the finger stands between its proximal stops,
        touching nothing, with the distal links parallel within ``tol_deg``."""
        lo1 = np.degrees(self.open_theta[0])
        forces = [s.force_n for s in self.steps[: self.peak_index + 1]
                  if not s.touching and abs(s.sum_deg - 90.0) <= tol_deg
                  and np.degrees(s.theta1_rad) > lo1 + 1e-3
                  and not s.fingers_meet and "theta1_closed_stop" not in s.active]
        return (min(forces), max(forces)) if forces else None

    def snaps(self) -> list[Event]:
        return [e for e in self.events if e.kind == "snap"]

    def stroke(self, tol_deg: float = PARALLEL_TOL_DEG) -> dict:
        """Where the loading ramp's parallel stroke starts and ends, and what follows it.

        ``parallel_n`` / ``parallel_theta1_deg``: first and last loading force (and theta1) of the
        steps :attr:`parallel_error_deg` is measured over, off the open stop; ``straight_stop_n``:
        first force with the distal joint on its straight stop; ``leaning_n``: first force after
        the stroke at which theta1 + theta2 leaves 90 deg by more than ``tol_deg`` (the straight
        finger leans in); ``fingers_meet_n``: first force at which the fingertips meet;
        ``lean_at_peak_deg``: theta1 + theta2 - 90 deg at f_max (positive = tips lean inwards);
        ``release_parallel_error_deg``: the parallel error over the same kind of steps of the
        release ramp. None where the ramp never gets there."""
        loading = self.steps[: self.peak_index + 1]
        lo1 = self.open_theta[0]

        def first(pred):
            return next((s for s in loading if pred(s)), None)

        stroke = [s for s in loading if not s.touching and not s.fingers_meet
                  and "theta2_straight_stop" not in s.active and s.theta1_rad > lo1 + 1e-5]
        straight = first(lambda s: "theta2_straight_stop" in s.active)
        last = stroke[-1].force_n if stroke else None
        lean = first(lambda s: last is not None and s.force_n > last and abs(s.sum_deg - 90.0) > tol_deg)
        meet = first(lambda s: s.fingers_meet)

        def force(s):
            return None if s is None else round(s.force_n, 6)

        release = [abs(s.sum_deg - 90.0) for s in self.steps[self.peak_index:]
                   if not s.touching and not s.fingers_meet and "theta2_straight_stop" not in s.active
                   and s.theta1_rad > lo1 + 1e-5]
        return {
            "parallel_n": [force(stroke[0]), force(stroke[-1])] if stroke else None,
            "parallel_theta1_deg": ([round(float(np.degrees(stroke[0].theta1_rad)), 4),
                                     round(float(np.degrees(stroke[-1].theta1_rad)), 4)] if stroke else None),
            "straight_stop_n": force(straight),
            "leaning_n": force(lean),
            "fingers_meet_n": force(meet),
            "lean_at_peak_deg": round(self.grasp.sum_deg - 90.0, 4),
            "release_parallel_error_deg": round(max(release), 6) if release else None,
        }

    def to_json(self) -> dict:
        window = self.force_window_n()
        g = self.grasp
        return {
            "design": self.design_name,
            "object": self.object_spec,
            "center_y_mm": self.center_y_mm,
            "f_max_n": self.f_max_n,
            "contact_mu": self.contact_mu,
            "outcome": self.outcome,
            "outcome_note": self.outcome_note,
            "parallel_error_deg": round(self.parallel_error_deg, 6),
            "theta_final_deg": [round(float(np.degrees(g.theta1_rad)), 6),
                                round(float(np.degrees(g.theta2_rad)), 6)],
            "theta_released_deg": [round(float(np.degrees(self.steps[-1].theta1_rad)), 6),
                                   round(float(np.degrees(self.steps[-1].theta2_rad)), 6)],
            "returns_open": self.returns_open,
            "force_window_n": None if window is None else [round(window[0], 6), round(window[1], 6)],
            "stroke": self.stroke(),
            "events": [{"kind": e.kind, "force_n": round(e.force_n, 6),
                        "theta_from_deg": [round(v, 4) for v in e.theta_from_deg],
                        "theta_to_deg": [round(v, 4) for v in e.theta_to_deg], "note": e.note}
                       for e in self.events],
            "steps": [s.to_json() for s in self.steps],
        }


class _WorkCap(Exception):
    """The simulation used MAX_SOLVER_ITERATIONS; carries the force being solved (N)."""

    def __init__(self, force_n: float):
        super().__init__(force_n)
        self.force_n = float(force_n)


@dataclass(frozen=True)
class _Move:
    """How the finger answers one force step: regime, pose, constraint forces and the flexor
    tensions acting at J1 and J2 (N) with which it comes to rest."""

    regime: str
    theta: np.ndarray
    forces: dict[str, float]
    tension_n: tuple[float, float]
    residual_nmm: float
    converged: bool
    stable: bool
    escaped: bool = False  # the flow ran farther than the refinement allows (see advance)


class _Stepper:
    """Advances the finger from one force to the next (regimes, refinement, records)."""

    def __init__(self, finger: FingerModel, profile, center_y_mm: float | None, dimensions):
        self.finger = finger
        self.profile = profile
        self.center_y_mm = center_y_mm
        self.dimensions = dimensions
        self.open_length = finger.flexor_length_mm(np.array(finger.open_theta))
        self.events: list[Event] = []
        self.iterations = 0  # solver iterations so far (the run's work budget counts them)
        self._cache: dict[bytes, list[Constraint]] = {}
        self._last_contacts = None
        if profile is not None:
            self._link_contacts = link_contacts
            verts, rho = profile_polygon(profile)
            # Radius of a disc about the object centre holding the whole profile.
            self._bound_mm = float(np.hypot(verts[:, 0], verts[:, 1]).max() + rho)

    def _near(self, theta) -> bool:
        """Can either link be within CONTACT_RANGE_MM of the object? (cheap bounding-disc test)"""
        c = np.array([0.0, self.center_y_mm])
        j1, j2, tip = self.finger.joints(theta)
        for (a, b), w in zip(((j1, j2), (j2, tip)), self.finger.thickness_mm[1:]):
            ab = b - a
            t = np.clip((c - a) @ ab / (ab @ ab), 0.0, 1.0)
            if np.linalg.norm(a + t * ab - c) - self._bound_mm - 0.5 * w < CONTACT_RANGE_MM:
                return True
        return False

    def constraints(self, theta) -> list[Constraint]:
        """Joint constraints and the object contacts within range, at pose ``theta``."""
        key = np.asarray(theta, dtype=float).tobytes()
        if key in self._cache:
            return self._cache[key]
        cons = self.finger.joint_constraints(theta)
        if self.profile is not None and self._near(theta):
            cons += self._contacts(np.asarray(theta, dtype=float))
        if len(self._cache) > 512:
            self._cache.clear()
        self._cache[key] = cons
        return cons

    def _contact_grads(self, theta) -> dict[str, Constraint]:
        """Exact gaps and gradients of both link contacts at ``theta`` (no range filter)."""
        j1, j2, _ = self.finger.joints(theta)
        prox, dist = self._link_contacts(self.profile, self.center_y_mm, float(theta[0]),
                                         float(theta[1]), self.dimensions)
        return {name: contact_constraint(name, c.gap_mm, c.point_xy, c.normal_xy, pivots)
                for name, c, pivots in (("contact_proximal", prox, {0: j1}),
                                        ("contact_distal", dist, {0: j1, 1: j2}))}

    def _contacts(self, theta) -> list[Constraint]:
        """Object contacts within range, with their Hessians (central differences of the exact
        gradients, CONTACT_FD_RAD apart): a link rolling on the object is a curved constraint.
        Within REUSE_RAD of the last exact evaluation (the last iterations of a converging
        flow) gaps and gradients are extrapolated to second order (error below 1e-12 mm)."""
        ref = self._last_contacts
        if ref is not None and np.max(np.abs(theta - ref[0])) <= REUSE_RAD:
            d = theta - ref[0]
            return [Constraint(c.name, c.gap + float(c.grad @ d) + 0.5 * float(d @ c.hess @ d),
                               c.grad + c.hess @ d, c.hess) for c in ref[1]]
        exact = self._contact_grads(theta)
        near = [name for name, c in exact.items() if c.gap < CONTACT_RANGE_MM]
        out = []
        if near:
            h = CONTACT_FD_RAD
            shifted = [(self._contact_grads(theta + h * e), self._contact_grads(theta - h * e))
                       for e in np.eye(2)]
            for name in near:
                hess = np.array([(plus[name].grad - minus[name].grad) / (2 * h) for plus, minus in shifted]).T
                hess = 0.5 * (hess + hess.T)
                c = exact[name]
                out.append(Constraint(name, c.gap, c.grad, hess))
        self._last_contacts = (theta.copy(), out)
        return out

    def _settle(self, theta, force, regime, max_travel_rad) -> tuple[Equilibrium, float]:
        """Settle in one friction regime: the equilibrium and the flexor length change (mm)."""
        eq = settle(self.finger.torque_field(force, regime), self.constraints, theta,
                    max_travel_rad=max_travel_rad)
        self.iterations += eq.iterations
        if self.iterations > MAX_SOLVER_ITERATIONS:
            raise _WorkCap(force)
        dl = self.finger.flexor_length_mm(eq.theta) - self.finger.flexor_length_mm(theta)
        return eq, dl

    def sliding_tension(self, theta, force, regime) -> tuple[float, float]:
        """Flexor tensions acting at J1 and J2 (N) while the tendon slides in ``regime``."""
        _, c1, cb, _ = self.finger.static_band(theta)
        if regime == OPENING:
            c1, cb = 1.0 / c1, 1.0 / cb
        return force * c1, force * c1 * cb

    def held_tension(self, theta, force, tension) -> tuple[float, float]:
        """Tensions at J1 and J2 (N) after the motor force changes to ``force`` with the tendon at
        rest: each friction group passes a change on only once the ratio across it leaves its
        static band (Coulomb friction at rest is a play: the distal tension stays put while
        it can)."""
        _, c1, cb, _ = self.finger.static_band(theta)
        t1 = float(np.clip(tension[0], force * c1, force / c1))
        t2 = float(np.clip(tension[1], t1 * cb, t1 / cb))
        return t1, t2

    def balance(self, theta, tension) -> tuple[dict[str, float], float]:
        """Non-negative forces of the constraints at their limit that best balance the joint
        torques with the flexor tensions ``tension``, and the torque left over (N·mm)."""
        arms, _, _, passive = self.finger.static_band(theta)
        tau = arms * np.asarray(tension) + passive
        cons = [c for c in self.constraints(theta) if c.gap <= ACTIVE_GAP_TOL]
        if not cons:
            return {}, float(np.linalg.norm(tau))
        G = np.array([c.grad for c in cons])
        lam, res = nnls(G.T, -tau)
        return {c.name: float(v) for c, v in zip(cons, lam) if v > 0.0}, float(res)

    def _move(self, theta, force, tension, trend, other, max_travel_rad) -> _Move:
        """The finger's answer at ``force``, starting at rest at ``theta`` with ``tension``.

        Static friction holds the pose while the tensions it leaves (:meth:`held_tension`) are
        balanced by the constraints. Otherwise the tendon slides: the way the force trend points
        if that regime's flow slides it that way, else the other way. A regime whose flow does
        not move the finger at all holds it with that regime's tensions (the tendon creeps to
        the edge of its static band without moving the finger). A flow that runs farther than
        ``max_travel_rad`` is cut short and marked ``escaped``.
        """
        held = self.held_tension(theta, force, tension)
        forces, residual = self.balance(theta, held)
        if residual <= HOLD_TOL_NMM:
            return _Move(HOLDING, theta, forces, held, residual, True, True)
        sign = {CLOSING: -1.0, OPENING: 1.0}
        for regime in (trend, other):
            eq, dl = self._settle(theta, force, regime, max_travel_rad)
            if eq.escaped and sign[regime] * dl > 0.0:
                return _Move(regime, eq.theta, {}, (0.0, 0.0), np.inf, False, False, escaped=True)
            slid = sign[regime] * dl > SLIDE_TOL_MM
            if slid or np.max(np.abs(eq.theta - theta)) <= STILL_RAD:
                new = eq.theta if slid else theta
                return _Move(regime if slid else HOLDING, new, eq.multipliers,
                             self.sliding_tension(new, force, regime), eq.residual_nmm,
                             eq.converged, eq.stable)
        # Neither holds nor slides consistently: report the trend's flow as unconverged.
        eq, _ = self._settle(theta, force, trend, max_travel_rad)
        return _Move(trend, eq.theta, eq.multipliers, self.sliding_tension(eq.theta, force, trend),
                     eq.residual_nmm, False, eq.stable)

    def advance(self, theta, tension, f_from, f_to) -> _Move:
        """The finger's answer at force ``f_to`` reached from ``theta`` (at rest at ``f_from``
        with flexor tensions ``tension``)."""
        trend, other = (CLOSING, OPENING) if f_to >= f_from else (OPENING, CLOSING)
        refine = abs(f_to - f_from) > SNAP_RESOLUTION_N
        move = self._move(theta, f_to, tension, trend, other,
                          np.radians(SNAP_DEG) if refine else None)
        if move.escaped:
            mid = 0.5 * (f_from + f_to)
            half = self.advance(theta, tension, f_from, mid)
            rest = self.advance(half.theta, half.tension_n, mid, f_to)
            # The step's regime is how the finger moved in it, even if it held at the end.
            return replace(rest, regime=half.regime) if rest.regime == HOLDING else rest
        jump = float(np.degrees(np.max(np.abs(move.theta - theta))))
        if jump > SNAP_DEG:
            self.events.append(Event("snap", f_to, tuple(np.degrees(theta).round(4)),
                                     tuple(np.degrees(move.theta).round(4)),
                                     f"{move.regime} between {f_from:.4g} N and {f_to:.4g} N"))
        return move

    def record(self, force, move: _Move) -> Step:
        theta = move.theta
        active = tuple(c.name for c in self.constraints(theta) if c.gap <= ACTIVE_GAP_TOL
                       or move.forces.get(c.name, 0.0) > 0.0)
        travel = self.open_length - self.finger.flexor_length_mm(theta)
        return Step(float(force), float(theta[0]), float(theta[1]), move.regime, active,
                    dict(move.forces), float(travel),
                    (float(move.tension_n[0]), float(move.tension_n[1])), float(move.residual_nmm),
                    bool(move.converged), bool(move.stable))


def _holding_test(step: Step, stepper: _Stepper, contact_mu: float) -> float:
    """Outward push on the object (N, both fingers) beyond what contact friction can hold;
    > 0 means a free object would be pushed out of the grasp."""
    if stepper.profile is None or not step.touching:
        return 0.0
    theta = np.array([step.theta1_rad, step.theta2_rad])
    prox, dist = stepper._link_contacts(stepper.profile, stepper.center_y_mm, theta[0], theta[1],
                                        stepper.dimensions)
    excess = 0.0
    for name, c in (("contact_proximal", prox), ("contact_distal", dist)):
        lam = step.forces.get(name, 0.0)
        nx, ny = c.normal_xy
        # The link pushes the object along -n; friction can pull it palm-wards by mu |n_x|.
        excess += lam * (-ny - contact_mu * abs(nx))
    return 2.0 * excess


def _classify(steps, peak, stepper, contact_mu) -> tuple[str, str]:
    if stepper.profile is None:
        return "none", "no object"
    grasp = steps[peak]
    touched_proximal = any("proximal" in s.touching for s in steps[: peak + 1])
    push = _holding_test(grasp, stepper, contact_mu)
    squeeze = 2.0 * sum(grasp.forces.get(c, 0.0) for c in CONTACTS)
    if push > PUSH_TOL * squeeze:
        return "ejected", (f"the contacts push the object out of the grasp by {push:.3g} N "
                           f"more than friction (mu = {contact_mu:g}) holds")
    if touched_proximal and "proximal" not in grasp.touching:
        return "ejected", "the proximal link touched the object, then lost contact as the distal joint flexed"
    links = grasp.touching
    if len(links) == 2:
        return "enveloping", "proximal and distal links touch"
    if links == ("distal",):
        return "fingertip", "only the distal links touch"
    shut = " and the fingertips meet over it" if grasp.fingers_meet else ""
    if links == ("proximal",):
        return "none", f"only the proximal links touch (no distal contact){shut}: not a grasp"
    return "none", "the fingers close without touching the object"


def _check_in_front_of_palm(design: Design, center_y_mm: float) -> None:
    """The object's centre must lie in front of the palm's inner face (y = palm thickness / 2);
    an object that reaches into the open fingers is refused by the overlap check after this."""
    face = 0.5 * design.dimensions.palm_thickness_mm
    if not (np.isfinite(center_y_mm) and center_y_mm > face):
        raise CadgenError(f"--center-y = {center_y_mm:g}: the object's centre must lie in front of the palm: "
                          f"more than {face:g} mm (the palm's inner face, half its thickness)")


def simulate(design: Design, obj=None, center_y_mm: float | None = None,
             f_max_n: float | None = None, steps: int = DEFAULT_STEPS,
             contact_mu: float = DEFAULT_CONTACT_MU) -> Simulation:
    """Trace the equilibrium over the force schedule 0 -> f_max -> 0 (``steps`` increments each
    way; f_max defaults to the design's enveloping force). ``obj`` is a
    :class:`cadgen.dimensions.objects.Profile` or a spec like "circle:60"; ``center_y_mm`` the
    depth of its centre in the palm frame (default: see :func:`default_center_y_mm`). The finger
    is the one the fitted mandrels make (:meth:`cadgen.design.Design.as_fitted`)."""
    design = design.as_fitted()
    if not isinstance(steps, int) or steps < 2 or steps > 100000:
        raise CadgenError(f"simulate: steps = {steps!r}: must be an integer between 2 and 100000")
    f_max = design.model.f_envel_n if f_max_n is None else float(f_max_n)
    if not np.isfinite(f_max) or f_max <= 0:
        raise CadgenError(f"simulate: f_max_n = {f_max_n!r}: must be a positive number of newtons")
    if not (np.isfinite(contact_mu) and contact_mu >= 0):
        raise CadgenError(f"simulate: contact_mu = {contact_mu!r}: must be >= 0")
    finger = FingerModel.of(design)
    profile, spec = None, None
    if obj is not None:
        profile = parse_object(obj) if isinstance(obj, str) else obj
        spec = obj if isinstance(obj, str) else f"{profile.shape}:{profile.width_mm:g}x{profile.height_mm:g}"
        if center_y_mm is None:
            center_y_mm = default_center_y_mm(design, profile)
        _check_in_front_of_palm(design, center_y_mm)
    stepper = _Stepper(finger, profile, center_y_mm, design.dimensions)
    theta = np.array(finger.open_theta, dtype=float)
    for c in stepper.constraints(theta):
        if c.name in CONTACTS and c.gap < -ACTIVE_GAP_TOL:
            raise CadgenError(f"simulate: center_y_mm = {center_y_mm:g}: the object overlaps the "
                              f"open finger's {c.name.split('_')[1]} link by {-c.gap:.3g} mm; "
                              "place it farther from the palm")
    up = np.linspace(0.0, f_max, steps + 1)
    schedule = np.concatenate([up, up[-2::-1]])
    records: list[Step] = []
    capped = None
    try:
        # With no tendon force a finger whose springs close it leaves the open pose at once.
        move = stepper.advance(theta, (0.0, 0.0), 0.0, 0.0)
        records.append(stepper.record(0.0, move))
        for k in range(1, schedule.size):
            f_from, f_to = schedule[k - 1], schedule[k]
            before = records[-1]
            move = stepper.advance(move.theta, move.tension_n, f_from, f_to)
            rec = stepper.record(f_to, move)
            lost = set(before.touching) - set(rec.touching)
            for link in sorted(lost):
                stepper.events.append(Event("contact_lost", float(f_to),
                                            (np.degrees(before.theta1_rad), np.degrees(before.theta2_rad)),
                                            (np.degrees(rec.theta1_rad), np.degrees(rec.theta2_rad)),
                                            f"{link} link"))
            records.append(rec)
    except _WorkCap as cap:
        capped = cap
    if capped is not None or not records:
        if not records:
            records.append(stepper.record(0.0, _Move(HOLDING, theta, {}, (0.0, 0.0), np.inf, False, False)))
        ramp = "loading" if len(records) <= steps else "release"
        outcome, note = "unresolved", (
            f"stopped at {capped.force_n:.4g} N on the {ramp} ramp: the solver's work cap of "
            f"{MAX_SOLVER_ITERATIONS} iterations was used (the last step reached is reported)")
        peak = min(steps, len(records) - 1)
    else:
        outcome, note = _classify(records, steps, stepper, contact_mu)
        peak = steps
    return Simulation(design.name, spec, center_y_mm, f_max, contact_mu, finger.open_theta,
                      tuple(records), tuple(stepper.events), outcome, note, peak_index=peak)


@dataclass(frozen=True)
class BehaviourChecks:
    """The behaviour a design promises, checked by simulation (the report shows it)."""

    parallel_error_deg: float  # largest |theta1 + theta2 - 90 deg| over free closing
    force_window_n: tuple[float, float] | None  # loading forces with parallel, partly closed fingers
    close_snap_n: float | None  # first snap of the loading ramp (free closing)
    reopen_n: float | None  # force at which the released finger snaps back open (free closing)
    returns_open: bool  # free closing and the object run both end at the open pose
    open_again_n: float | None  # free closing: release force from which on the finger is open
    open_force_n: float  # the motor's holding force at which the finger must open (behaviour)
    object_spec: str
    object_outcome: str  # outcome for the object (the check uses a 60 mm circle)
    object_note: str
    parallel_tol_deg: float = PARALLEL_TOL_DEG

    @property
    def parallel_ok(self) -> bool:
        return self.parallel_error_deg <= self.parallel_tol_deg

    @property
    def envelops(self) -> bool:
        return self.object_outcome == "enveloping"

    @property
    def passes(self) -> bool:
        return self.parallel_ok and self.envelops and self.returns_open

    @property
    def opens_under_hold(self) -> bool:
        """The released finger is back open while the motor still pulls ``open_force_n``."""
        return self.open_again_n is not None and self.open_again_n >= self.open_force_n - 1e-9

    def to_json(self) -> dict:
        return {
            "parallel_error_deg": round(self.parallel_error_deg, 6),
            "parallel_tol_deg": self.parallel_tol_deg,
            "parallel_ok": self.parallel_ok,
            "force_window_n": None if self.force_window_n is None
            else [round(v, 6) for v in self.force_window_n],
            "close_snap_n": None if self.close_snap_n is None else round(self.close_snap_n, 6),
            "reopen_n": None if self.reopen_n is None else round(self.reopen_n, 6),
            "returns_open": self.returns_open,
            "open_again_n": None if self.open_again_n is None else round(self.open_again_n, 6),
            "open_force_n": self.open_force_n,
            "opens_under_hold": self.opens_under_hold,
            "object": self.object_spec,
            "object_outcome": self.object_outcome,
            "object_note": self.object_note,
            "envelops": self.envelops,
            "passes": self.passes,
        }


def behaviour_checks(design: Design, obj: str = "circle:60", steps: int = DEFAULT_STEPS) -> BehaviourChecks:
    """Free closing (parallel error, force window, snap and reopen forces, return to open) and a
    closing on ``obj`` at its default depth (which must end enveloping)."""
    return checks_from(design, simulate(design, steps=steps), simulate(design, obj, steps=steps), obj)


def checks_from(design: Design, free: Simulation, held: Simulation, obj: str) -> BehaviourChecks:
    """:func:`behaviour_checks` from simulations already run (free closing, closing on ``obj``)."""
    loading = [e for e in free.snaps() if e.note.startswith(CLOSING)]
    release = [e for e in free.snaps() if e.note.startswith(OPENING)]
    return BehaviourChecks(
        parallel_error_deg=free.parallel_error_deg,
        force_window_n=free.force_window_n(),
        close_snap_n=loading[0].force_n if loading else None,
        reopen_n=release[-1].force_n if release else None,
        returns_open=free.returns_open and held.returns_open,
        open_again_n=free.open_again_n,
        open_force_n=design.behaviour.open_force_n,
        object_spec=obj,
        object_outcome=held.outcome,
        object_note=held.outcome_note,
    )
