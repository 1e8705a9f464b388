"""The cost S of Alg. 1 with every term kept, batched over designs.

Error metrics on torque directions (all vectors are (tau1, tau2)):

* CNDIST(tau, a, b) = ((1 - tau^.m^) / (1 - a^.m^))^2 with m^ the unit bisector of a^ and b^:
  0 on the bisector, 1 on the cone's edges, above 1 outside the cone.
* DIST(tau, tau_eq, w) = ((1 - tau^.tau_eq^) / w)^2.

Terms, in this order for each pose (fingertip poses first, then enveloping poses):

* fingertip:  closing  CNDIST(tau(f_close); (0,-1), (1,-0.5))
              enveloping CNDIST(tau(f_envel); (1,0), tau_eq)
              holding  CNDIST(tau(f_inf); (1,0), tau_eq)
              opening  CNDIST(tau(0); (-1,0), (-0.4,-1))
* enveloping: closing  CNDIST(tau(f_close); (-1,-1), (0.8,-1))
              holding  DIST(tau(f_inf), tau_eq, w)
              opening  CNDIST(tau(0); (-1,0), (0,-1))

S = sqrt(sum of squared terms) (65 terms for 11 + 7 poses; the paper's line 9 lost its square in
the OCR, MODEL.md restores it). With a closing-force window (``model.close_window``) each
closing term is the worst (or mean) CNDIST over the sampled closing forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import Design, Model
from .finger import ENVELOPING, FINGERTIP, PoseSet, pose_set
from .torques import FlexorPath, contact_torque_direction, flexor_path, torques_at

FINGERTIP_REGIMES = ("closing", "enveloping", "holding", "opening")
ENVELOPING_REGIMES = ("closing", "holding", "opening")


def _unit(x, y):
    n = np.hypot(x, y)
    n = np.where(n > 0, n, 1.0)
    return x / n, y / n


def cndist(tx, ty, ax, ay, bx, by):
    """CNDIST of torque (tx, ty) against the cone spanned by a and b (elementwise)."""
    return cone_distance(tx, ty, cone(ax, ay, bx, by))


def cone(ax, ay, bx, by):
    """What CNDIST needs of the cone spanned by a and b: its unit bisector m and 1 - a^.m."""
    ax, ay = _unit(ax, ay)
    bx, by = _unit(bx, by)
    mx, my = _unit(ax + bx, ay + by)
    return mx, my, 1.0 - (ax * mx + ay * my)


def cone_distance(tx, ty, c):
    """CNDIST of torque (tx, ty) against a cone prepared by :func:`cone` (elementwise)."""
    mx, my, den = c
    tx, ty = _unit(tx, ty)
    num = 1.0 - (tx * mx + ty * my)
    return (num / den) ** 2


def dist(tx, ty, ex, ey, w):
    """DIST of torque (tx, ty) from the direction (ex, ey) with width w (elementwise)."""
    return _unit_dist(tx, ty, _unit(ex, ey), w)


def _unit_dist(tx, ty, e, w):
    """DIST of torque (tx, ty) from the unit direction ``e`` = (ex, ey) with width w."""
    ex, ey = e
    tx, ty = _unit(tx, ty)
    return ((1.0 - (tx * ex + ty * ey)) / w) ** 2


@dataclass(frozen=True)
class CostConfig:
    """Everything S needs besides the design parameters, precomputed from ``Model``."""

    poses: PoseSet
    f_close: tuple[float, ...]  # the closing forces sampled over the window (N)
    f_envel: float
    mu: float
    entry: tuple[float, float]
    dist_w: float
    window_mode: str

    @classmethod
    def from_model(cls, model: Model) -> "CostConfig":
        lo, hi = model.close_window
        n = model.close_window_samples
        factors = np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
        return cls(
            poses=pose_set(model),
            f_close=tuple(float(model.f_close_n * f) for f in factors),
            f_envel=model.f_envel_n,
            mu=model.mu,
            entry=tuple(model.flexor_entry),
            dist_w=model.dist_w,
            window_mode=model.close_window_mode,
        )

    @property
    def n_terms(self) -> int:
        return 4 * self.poses.n_fingertip + 3 * self.poses.n_enveloping

    def term_labels(self) -> list[tuple[str, float, float, str]]:
        """(pose_set, theta1_deg, theta2_deg, regime) for every term, in term order."""
        out = []
        for th1, th2, kind in zip(self.poses.theta1, self.poses.theta2, self.poses.kind):
            regimes = FINGERTIP_REGIMES if kind == FINGERTIP else ENVELOPING_REGIMES
            name = "fingertip" if kind == FINGERTIP else "enveloping"
            for regime in regimes:
                out.append((name, float(np.degrees(th1)), float(np.degrees(th2)), regime))
        return out


@dataclass(frozen=True)
class CostConstants:
    """What the terms of Alg. 1 need that depends on the poses and the link lengths only (not on
    the kinetic parameters): computed once per search instead of once per batch."""

    ft_idx: np.ndarray  # the fingertip poses' columns
    en_idx: np.ndarray  # the enveloping poses' columns
    closing_cone: tuple
    contact_cone: tuple  # at the fingertip poses (tau_eq's cone)
    eq_unit: tuple  # unit tau_eq at the enveloping poses (DIST)
    opening_cone: tuple


def cost_constants(cfg: CostConfig, lengths) -> CostConstants:
    """The :class:`CostConstants` of ``cfg``'s poses and ``lengths`` ((3,) or (N, 3))."""
    ps = cfg.poses
    ft = ps.kind == FINGERTIP
    en = ps.kind == ENVELOPING
    lengths = np.asarray(lengths, dtype=float)
    L1 = lengths[..., 1:2] if lengths.ndim == 2 else lengths[1]
    L2 = lengths[..., 2:3] if lengths.ndim == 2 else lengths[2]
    eq1, eq2 = contact_torque_direction(ps.theta2[None, :], L1, L2, proximal_contact=en[None, :])
    ft_idx, en_idx = np.flatnonzero(ft), np.flatnonzero(en)
    # The cones of the closing terms and of the opening terms depend on the pose set.
    cone_a = (np.where(ft, 0.0, -1.0), np.where(ft, -1.0, -1.0))
    cone_b = (np.where(ft, 1.0, 0.8), np.where(ft, -0.5, -1.0))
    return CostConstants(
        ft_idx=ft_idx, en_idx=en_idx,
        closing_cone=cone(cone_a[0], cone_a[1], cone_b[0], cone_b[1]),
        contact_cone=cone(1.0, 0.0, eq1[:, ft_idx], eq2[:, ft_idx]),
        eq_unit=_unit(eq1[:, en_idx], eq2[:, en_idx]),
        # Opening cones: fingertip (-1,0)-(-0.4,-1), enveloping (-1,0)-(0,-1).
        opening_cone=cone(-1.0, 0.0, np.where(ft, -0.4, 0.0), -1.0))


def cost_terms(params, lengths, cfg: CostConfig, *, arm_correction=None, path: FlexorPath | None = None,
               constants: CostConstants | None = None) -> np.ndarray:
    """All terms of Alg. 1 for N designs: array (N, n_terms) in :meth:`CostConfig.term_labels` order
    (``arm_correction``: a built finger's flexor arms, :class:`~cadgen.kinetics.torques.ArmCorrection`;
    ``path``: the designs' :func:`~cadgen.kinetics.torques.flexor_path` at ``cfg``'s poses, when the
    caller has it; ``constants``: :func:`cost_constants` of ``cfg`` and ``lengths``, when the
    caller keeps them)."""
    ps = cfg.poses
    if path is None:
        path = flexor_path(params, lengths, ps.theta1, ps.theta2, entry=cfg.entry,
                           open_theta=(ps.open_theta1, ps.open_theta2), length=False)
    k = cost_constants(cfg, lengths) if constants is None else constants
    tq = torques_at(path, mu=cfg.mu, arm_correction=arm_correction)

    # Closing: over the window of closing forces (the worst of them: all at once along a leading
    # axis, a maximum, exact).
    if cfg.window_mode == "worst":
        f = np.array(cfg.f_close, dtype=float)[:, None, None]
        closing = np.max(cone_distance(f * tq.fric1 + tq.passive1, f * tq.fric2 + tq.passive2, k.closing_cone),
                         axis=0)
    else:  # the mean, summed in force order
        closing = None
        for f in cfg.f_close:
            c = cone_distance(*tq.moving(f), k.closing_cone)
            closing = c if closing is None else closing + c
        if len(cfg.f_close) > 1:
            closing = closing / len(cfg.f_close)

    f1, f2 = tq.holding()
    o1, o2 = tq.opening()
    opening = cone_distance(o1, o2, k.opening_cone)

    n = closing.shape[0]
    ft_idx, en_idx = k.ft_idx, k.en_idx
    ftc, enc = ft_idx.size, en_idx.size
    out = np.empty((n, 4 * ftc + 3 * enc))
    # Fingertip block: 4 terms per pose, interleaved by pose.
    e1, e2 = tq.moving(cfg.f_envel)
    block = out[:, :4 * ftc].reshape(n, ftc, 4)
    block[:, :, 0] = closing[:, ft_idx]
    block[:, :, 1] = cone_distance(e1[:, ft_idx], e2[:, ft_idx], k.contact_cone)
    block[:, :, 2] = cone_distance(f1[:, ft_idx], f2[:, ft_idx], k.contact_cone)
    block[:, :, 3] = opening[:, ft_idx]
    block = out[:, 4 * ftc:].reshape(n, enc, 3)
    block[:, :, 0] = closing[:, en_idx]
    block[:, :, 1] = _unit_dist(f1[:, en_idx], f2[:, en_idx], k.eq_unit, cfg.dist_w)
    block[:, :, 2] = opening[:, en_idx]
    return out


def cost(params, lengths, cfg: CostConfig, *, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """S and its terms for N designs, evaluated in chunks to stay in cache: ((N,), (N, T))."""
    p = np.atleast_2d(np.asarray(params, dtype=float))
    lengths = np.asarray(lengths, dtype=float)
    n = p.shape[0]
    terms = np.empty((n, cfg.n_terms))
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        lens = lengths[start:stop] if lengths.ndim == 2 else lengths
        terms[start:stop] = cost_terms(p[start:stop], lens, cfg)
    return np.sqrt(np.sum(terms * terms, axis=1)), terms


def design_lengths(design: Design) -> np.ndarray:
    """(L0, L1, L2) of a design as the array the batched functions take."""
    d = design.dimensions
    return np.array([d.palm_length_mm, d.proximal_length_mm, d.distal_length_mm])


@dataclass(frozen=True)
class Term:
    pose_set: str
    theta1_deg: float
    theta2_deg: float
    regime: str
    value: float


@dataclass(frozen=True)
class KineticEvaluation:
    """S of one design with every term labelled."""

    S: float
    terms: tuple[Term, ...]

    @property
    def n_terms(self) -> int:
        return len(self.terms)

    def failing(self) -> list[Term]:
        """Terms >= 1: the constraints this design violates."""
        return [t for t in self.terms if t.value >= 1.0]

    def to_json(self) -> dict:
        return {
            "S": self.S,
            "n_terms": self.n_terms,
            "terms": [
                {"pose_set": t.pose_set, "theta1_deg": t.theta1_deg, "theta2_deg": t.theta2_deg,
                 "regime": t.regime, "value": t.value}
                for t in self.terms
            ],
        }


def evaluate_design(design: Design) -> KineticEvaluation:
    """S of Alg. 1 for one design, with every term labelled."""
    cfg = CostConfig.from_model(design.model)
    s, terms = cost(np.array(design.kinetic_vector()), design_lengths(design), cfg)
    labels = cfg.term_labels()
    return KineticEvaluation(
        S=float(s[0]),
        terms=tuple(Term(*lab, float(v)) for lab, v in zip(labels, terms[0])),
    )


def closing_force_window(design: Design, params=None, *, factors=None) -> tuple[float, float] | None:
    """The closing forces (N) around f_close for which every closing term of Alg. 1 stays below 1.

    Scans f_close x ``factors`` (default 0.2 ... 3 in 1 % steps) and returns the contiguous range
    that contains the best-scoring force, or None if no sampled force keeps every closing term < 1.
    """
    import dataclasses

    p = np.array(design.kinetic_vector() if params is None else params, dtype=float)
    factors = np.arange(0.2, 3.0001, 0.01) if factors is None else np.asarray(factors)
    model = dataclasses.replace(design.model, close_window=(1.0, 1.0), close_window_samples=1)
    base = CostConfig.from_model(model)
    # Every pose has one closing term, CNDIST of the torque at that force against the pose's
    # closing cone (cost_terms with a single closing force): the torques and the cones do not
    # depend on the force, so all the forces are scored at once, along a leading axis (the
    # worst term per force: a maximum, exact).
    ps = base.poses
    lengths = design_lengths(design)
    tq = torques_at(flexor_path(p[None, :], lengths, ps.theta1, ps.theta2, entry=base.entry,
                                open_theta=(ps.open_theta1, ps.open_theta2), length=False), mu=base.mu)
    forces = np.array([float(design.model.f_close_n * fac) for fac in factors])[:, None, None]
    closing = cone_distance(forces * tq.fric1 + tq.passive1, forces * tq.fric2 + tq.passive2,
                            cost_constants(base, lengths).closing_cone)
    worst = np.max(closing, axis=(1, 2))
    ok = worst < 1.0
    if not ok.any():
        return None
    i = int(np.argmin(worst))
    lo = hi = i
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    f = design.model.f_close_n
    return float(f * factors[lo]), float(f * factors[hi])
