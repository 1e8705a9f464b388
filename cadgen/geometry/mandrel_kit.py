"""The mandrel tuning kit: besides the optimized mandrels, alternatives per joint a maker can fit
after the first print, each with what it does to the finger by the same kinetic model.

Per joint the kit offers r + each of :data:`KIT_STEPS_MM` (the optimized radius itself at 0).
An alternative is left out, with a one-line reason, when its radius lies outside the kinetic
search's bounds for r1 / r2 (:func:`cadgen.optimize.problems.default_bounds` and the template's
``[bounds]``) or when its grooves would break the mandrel's wall rules: the flanges (as large as
the knuckle, so the joint's envelope stays the one the fingers meet at) must stand at least
:data:`cadgen.geometry.mandrel.MANDREL_LIP_MM` beyond the line's outer edge, and the flexor
groove's disc must be at least a minimum wall across.

Effects: the design with that joint's radius replaced (the other joint keeps its own), through
:func:`cadgen.kinetics.behaviour.behaviour_report` (closing onset force, enveloping onset force,
the behaviour margins) and :func:`cadgen.kinetics.cost.cost` (S). The printed bodies stay those of
the optimized radii (their channels and exit posts), so the table is the model's prediction for
the swapped finger, not an as-built measurement.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold

from ..design import Design
from ..kinetics.behaviour import behaviour_report
from ..kinetics.cost import CostConfig, cost, design_lengths
from ..optimize.problems import default_bounds
from .mandrel import JOINTS, MANDREL_LIP_MM, flange_lip_mm, mandrel_layout
from .parts import Hardware, geometry, mandrel_part

#: Radius steps of the kit around the optimized radius (mm).
KIT_STEPS_MM = (-1.0, -0.5, 0.0, 0.5, 1.0)


@dataclass(frozen=True)
class KitEntry:
    """One mandrel of the kit: its joint, radius, file and effect, or why it is left out."""

    joint: str  # "J1" | "J2"
    part: str  # "mandrel_j1" | "mandrel_j2"
    r_mm: float
    step_mm: float
    optimized: bool  # the optimizer's own choice (0 step)
    fitted: bool  # the one design.toml says is fitted
    stl: str | None  # the written file (stl/...), None when left out
    excluded: str | None  # one-line reason it is left out
    effects: dict | None  # S, closing_onset_n, envelop_onset_n, margins
    solid: Manifold | None = None

    def to_json(self) -> dict:
        return {"joint": self.joint, "part": self.part, "r_mm": round(self.r_mm, 3), "step_mm": self.step_mm,
                "optimized": self.optimized, "fitted": self.fitted, "stl": self.stl, "excluded": self.excluded,
                "effects": self.effects}


def kit_file(part: str, r_mm: float) -> str:
    """The kit STL's path in a build folder: the joint and the groove radius in the name."""
    return f"stl/kit/{part}_r{r_mm:.2f}.stl"


def entry_problem(design: Design, hw: Hardware, joint: str, r_mm: float) -> str | None:
    """Why a mandrel of groove radius ``r_mm`` at ``joint`` ("proximal" | "distal") cannot be
    part of the kit, in one line; None when it can."""
    name = "r1" if joint == "proximal" else "r2"
    lo, hi = default_bounds(design)[name]
    if not lo - 1e-9 <= r_mm <= hi + 1e-9:
        return f"{name} = {r_mm:.2f} mm is outside the search bounds {lo:.2f} .. {hi:.2f} mm"
    geo = geometry(design, hw)
    ml = mandrel_layout(design, geo, joint)
    lip = flange_lip_mm(ml, r_mm)
    if lip < MANDREL_LIP_MM - 1e-9:
        return (f"{name} = {r_mm:.2f} mm: the flanges (knuckle radius {ml.flange_flat_r_mm:.2f} mm) would stand"
                f" {lip:.2f} mm beyond the line, less than the {MANDREL_LIP_MM:g} mm lip")
    wall = design.fabrication.min_wall_mm
    if 2 * (r_mm - ml.tendon_d_mm / 2) < wall - 1e-9:
        return (f"{name} = {r_mm:.2f} mm: the flexor groove's disc would be {2 * (r_mm - ml.tendon_d_mm / 2):.2f} mm"
                f" across, less than fabrication.min_wall_mm = {wall:g}")
    return None


def kit_effects(design: Design) -> dict:
    """What the finger of ``design`` does by the kinetic model (JSON-ready)."""
    rep = behaviour_report(design)
    s, _ = cost(np.array(design.kinetic_vector()), design_lengths(design), CostConfig.from_model(design.model))

    def r(v):
        return None if v is None else round(float(v), 4)

    return {"S": r(s[0]), "closing_onset_n": r(rep.closing_onset_n), "envelop_onset_n": r(rep.envelop_onset_n),
            "margins": {k: r(v) for k, v in rep.margins.items()},
            "passes": bool(all(rep.passed[k] for k in rep.passed if k != "no_snap" or design.behaviour.no_snap_through))}


def tuning_kit(design: Design, hw: Hardware) -> tuple[KitEntry, ...]:
    """The kit of both joints, in joint and radius order (the optimized entries included)."""
    m = design.mandrels
    out = []
    for joint, r0, fitted in (("proximal", m.r1_mm, m.fitted_r1), ("distal", m.r2_mm, m.fitted_r2)):
        part = JOINTS[joint][0]
        label = "J1" if joint == "proximal" else "J2"
        for step in KIT_STEPS_MM:
            r = round(r0 + step, 3)
            problem = entry_problem(design, hw, joint, r)
            if problem is not None:
                out.append(KitEntry(label, part, r, step, step == 0.0, abs(r - fitted) < 5e-4, None, problem, None))
                continue
            key = "r1_mm" if joint == "proximal" else "r2_mm"
            variant = dataclasses.replace(design, mandrels=dataclasses.replace(m, **{key: r}))
            out.append(KitEntry(label, part, r, step, step == 0.0, abs(r - fitted) < 5e-4, kit_file(part, r), None,
                                kit_effects(variant), mandrel_part(design, hw, joint, r)))
    return tuple(out)
