"""What each pipeline stage hands on: frozen records with ``to_json`` / ``from_json``.

The field names are the JSON keys of ``cache/<stage>.json`` and ``design.json`` (a contract), so
``to_json`` is the fields as a dict and ``from_json`` reads exactly those keys back. Nested
documents (cost terms, coverage, simulation runs, the BOM) stay the JSON-able dicts their own
modules produce; the report reads the stages through these fields, so a renamed field fails
loudly instead of silently printing nothing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar


class JsonRecord:
    """Mixin for frozen dataclasses whose fields are their JSON keys."""

    #: Fields left out of design.json (they are in design.toml or not a measurement).
    NOT_IN_DESIGN_JSON: ClassVar[tuple[str, ...]] = ()

    def to_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_json(cls, data: dict[str, Any]):
        names = [f.name for f in dataclasses.fields(cls)]
        optional = {f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}
        missing = [n for n in names if n not in data and n not in optional]
        if missing:
            raise KeyError(f"{cls.__name__}: missing keys {', '.join(missing)}")
        return cls(**{n: data[n] for n in names if n in data})

    def design_json(self) -> dict[str, Any]:
        """The record as design.json shows it."""
        return {k: v for k, v in self.to_json().items() if k not in self.NOT_IN_DESIGN_JSON}


@dataclass(frozen=True)
class DimensionsResult(JsonRecord):
    NOT_IN_DESIGN_JSON = ("design_toml",)
    start: dict
    result: dict
    objective: float
    evaluations: int
    method: str
    coverage_start: dict
    coverage: dict
    objects: dict  # the set searched for: where from, the depth requirement, coverage before/after
    limits: dict  # the robot limits and the bar-model sizes of the result
    design_toml: str


@dataclass(frozen=True)
class KineticsResult(JsonRecord):
    NOT_IN_DESIGN_JSON = ("design_toml",)
    evaluations: int
    method: str
    S_start: float
    cost: dict
    behaviour: dict
    closing_window_n: list | None
    design_toml: str


@dataclass(frozen=True)
class SpringChange:
    """One spring of the snap report: optimized target against the catalog part (typed view)."""

    role: str
    part_id: str
    rate_target: float
    rate_chosen: float
    rate_unit: str
    pretension_before: float
    pretension_after: float
    pretension_unit: str
    torque_kept_pct: float | None = None  # pretension torque after / before snapping (joint springs)
    torque_admitted_pct: float | None = None  # the most the part admits in its joint, / before

    @classmethod
    def from_json(cls, row: dict) -> "SpringChange":
        unit = "mm" if "pretension_after_mm" in row else "rad"
        return cls(role=row["role"], part_id=row["part_id"], rate_target=row["rate_target"],
                   rate_chosen=row["rate_chosen"], rate_unit=row["unit"],
                   pretension_before=row[f"pretension_before_{unit}"],
                   pretension_after=row[f"pretension_after_{unit}"], pretension_unit=unit,
                   torque_kept_pct=row.get("pretension_torque_kept_pct"),
                   torque_admitted_pct=row.get("pretension_torque_admitted_pct"))


@dataclass(frozen=True)
class SnapStageResult(JsonRecord):
    NOT_IN_DESIGN_JSON = ("design_toml",)
    cost_before: dict
    cost_after: dict
    behaviour_after: dict
    closing_window_n: list | None  # closing forces with every closing term < 1 (catalog springs)
    parts: dict
    report: dict
    design_toml: str
    #: The object set's coverage and the paper / household counts of the final design, with its
    #: own joint torques (a grasp must hold: cadgen/dimensions/hold.py); the dimensions stage's
    #: are the closing geometry's alone (what the dims search optimizes).
    objects: dict | None = None
    coverage: dict | None = None

    def springs(self) -> list[SpringChange]:
        return [SpringChange.from_json(row) for row in self.report["springs"]]


@dataclass(frozen=True)
class SimulateResult(JsonRecord):
    checks: dict
    runs: dict
    set_checks: dict  # objects of the set closed on at (1 - margin) x f_envel, mid-band


@dataclass(frozen=True)
class BuildResult(JsonRecord):
    design: str
    parts: dict
    max_neighbour_overlap_mm3: float
    assembly_check: dict  # insertion paths, legs, nut and head, fingers, measured fits
    unbuildable: list  # reasons the user chose to build anyway (--allow-unbuildable)
    vitamins: list
    files: list
    renders: dict
    tendon: dict  # as-built flexor arms against the model (cadgen.geometry.asbuilt)
    constraint: dict  # the coupling the routed constraint tendon holds (cadgen.geometry.constraint_path)
    orientation: dict  # print orientation per part (cadgen.geometry.orient)
    files_checked: dict  # the printable files as read back (cadgen.geometry.filecheck)
    slicing: dict | None  # the slicer's estimates, when the build sliced (cadgen.geometry.slicer)
    limits: dict  # the robot limits and the sizes measured on the built parts
    mandrel_kit: list = ()  # the mandrel tuning kit (cadgen.geometry.mandrel_kit), left-out entries with reasons


@dataclass(frozen=True)
class BomResult(JsonRecord):
    document: dict

    def design_json(self) -> dict[str, Any]:
        """design.json shows the BOM's totals, warnings and checks; the lines are in bom.*."""
        return {k: v for k, v in self.document.items() if k != "lines"}


@dataclass(frozen=True)
class VerifyStageResult(JsonRecord):
    """MuJoCo's check of the built gripper: verify.json's document and the renderer used."""

    document: dict

    def design_json(self) -> dict[str, Any]:
        """design.json shows the targets and, per run, MuJoCo's figures beside the quasi-static ones."""
        d = self.document
        return {"passes": d["passes"], "targets": d["targets"], "mujoco_version": d["mujoco_version"],
                "gravity_rest_deg": d["gravity_rest_deg"], "renderer": d.get("renderer"),
                "runs": {label: {v: run[v] for v in ("mujoco", "quasistatic") if v in run}
                         for label, run in d["runs"].items()}}


@dataclass(frozen=True)
class ReportResult(JsonRecord):
    files: list


def final_set_coverage(results) -> dict:
    """The object set's coverage JSON of the final design (the snap stage's, with the final joint
    torques), or the dimensions stage's when the snap record predates it."""
    snap = results.get("snap")
    if snap is not None and snap.objects is not None:
        return snap.objects
    return results["dimensions"].objects["result"]


def final_coverage_summary(results) -> dict:
    """The paper / household counts of the final design (see :func:`final_set_coverage`)."""
    snap = results.get("snap")
    if snap is not None and snap.coverage is not None:
        return snap.coverage
    return results["dimensions"].coverage
