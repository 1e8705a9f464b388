"""The pipeline's stages, each one object of the :class:`Stage` protocol.

``stage.run(ctx)`` computes a stage and returns ``(record, files)``: its frozen record
(:mod:`cadgen.results`; what ``design.json`` and the report show) and the output files it wrote,
relative to the output folder. ``stage.restore(ctx, record)`` rebuilds what later stages need
from a cached record; ``stage.summary(record)`` is its line in the progress log.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import platform
import tomllib
from functools import partial
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol

from . import atomic
from .bom.lines import bom_document
from .bom.write import write_bom
from .design import Design, design_from_dict, manufacturing_rounded
from .dimensions.coverage import evaluate
from .dimensions.envelop_poses import envelop_poses
from .dimensions.limits import LIMIT_FIELDS, check_limits_reachable, estimated_sizes
from .dimensions.objects import paper_object_space, parse_object
from .dimensions.objectset import load_objects
from .dimensions.plot import plot_coverage
from .dimensions.problem import apply_dimensions, dimension_problem
from .dimensions.shapes import profile_below_mm
from .errors import CadgenError
from .geometry.export import Gate, render_jobs, write_build_files, write_printables
from .geometry.sizes import measured_sizes
from .kinetics.behaviour import behaviour_report
from .kinetics.cost import closing_force_window, evaluate_design
from .optimize.engine import minimize
from .optimize.kinetic import optimize_kinetics
from .parallel import Background, run_jobs
from .parts import assemble, layout_room, with_buildable_bounds, with_buildable_palm
from .parts.buildable import require_buildable
from .parts.snap import snap_design
from .report.write import design_figure_jobs, write_report
from .resources import data_path
from .results import (BomResult, BuildResult, DimensionsResult, JsonRecord, KineticsResult, ReportResult,
                      SimulateResult, SnapStageResult, VerifyStageResult, final_set_coverage)
from .simexport.files import write_sim_files
from .simexport.stage import verify_stage
from .simulate.plots import plot_angles, plot_frames
from .simulate.quasistatic import checks_from, simulate

HOUSEHOLD_CSV = data_path("objects", "household.csv")
#: Niceness of the workers drawing pictures in the background (ctx.drawing): nothing but the
#: report (and, for memory, verify) waits for them, so they run on what the stages leave idle.
DRAWING_NICE = 10
SIM_OBJECTS = ("circle:60", "circle:70")


def _draw_in_background(ctx, jobs) -> None:
    """Start ``jobs`` (pictures) on a worker at niceness DRAWING_NICE; the pipeline waits for
    them (ctx.drawing) before a stage that reads them."""
    ctx.drawing.append(Background(list(jobs), nice=DRAWING_NICE))


def _design_from_toml(text: str, where: str) -> Design:
    return design_from_dict(tomllib.loads(text), where)


def _rounded(values, digits: int = 9) -> list[float]:
    return [round(float(v), digits) for v in values]


def _terms(design: Design) -> dict:
    ev = evaluate_design(design)
    out = ev.to_json()
    out["S"] = round(out["S"], 9)
    for t in out["terms"]:
        t["value"] = round(t["value"], 9)
        t["theta1_deg"] = round(t["theta1_deg"], 6)
        t["theta2_deg"] = round(t["theta2_deg"], 6)
    out["failing"] = [t for t in out["terms"] if t["value"] >= 1.0]
    return out


def _household():
    return load_objects(HOUSEHOLD_CSV)


def _coverage_summary(design: Design, *, hold: bool = False) -> dict:
    """The paper / household counts (any depth); ``hold``: with the grasp-holds rule under the
    design's torques (cadgen/dimensions/hold.py), for the final design."""
    paper = evaluate(design, paper_object_space(), hold=hold)
    house = evaluate(design, _household(), both_approaches=True, hold=hold)
    circles = [o for o in paper.objects if o.profile.shape == "circle"]
    sizes = sorted({round(o.profile.width_mm) for o in circles if round(o.profile.width_mm) % 10 == 0})
    sizes_ok = [s for s in sizes if any(o.enveloped and round(o.profile.width_mm) == s for o in circles)]
    rects = [o for o in paper.objects if o.profile.shape == "rectangle"]
    return {
        "paper": {"enveloped": paper.enveloped, "total": paper.total,
                  "weighted_failures": paper.weighted_failures,
                  "circles_1mm": [sum(o.enveloped for o in circles), len(circles)],
                  "circle_sizes_10mm": [len(sizes_ok), len(sizes)],
                  "rectangles": [sum(o.enveloped for o in rects), len(rects)]},
        "household": {"enveloped": house.enveloped, "total": house.total,
                      "objects": [{"name": o.profile.name, "enveloped": o.enveloped, "outcome": o.outcome}
                                  for o in house.objects]},
    }


def _simulate_one(design: Design, img: Path, obj: str | None):
    """One closing simulation with its two plots (runs in a worker process)."""
    label = "free" if obj is None else obj.replace(":", "")
    sim = simulate(design, obj)
    plot_angles(sim, img / f"closing-{label}-angles.png")
    plot_frames(sim, design, img / f"closing-{label}-frames.png",
                profile=None if obj is None else parse_object(obj))
    return sim


def _limits_record(design: Design) -> dict:
    sizes = estimated_sizes(design, [design.dimension_vector()])
    return {"limits": {f: getattr(design.robot, f) for f in LIMIT_FIELDS.values()},
            "estimated": {k: round(float(v[0]), 3) for k, v in sizes.items()}}


# ---- stages -----------------------------------------------------------------------------------


class Stage(Protocol):
    """One pipeline stage: compute it, or restore it from its cached record, and say what it did.

    Optional: ``reads`` (the stages whose results it uses; default all before it, and every file
    still being drawn in the background, ``ctx.drawing``) and
    ``background`` (then ``start(ctx)`` returns a :class:`cadgen.parallel.Background` and
    ``finish(ctx, handle)`` the record and files, as ``run`` would)."""

    name: str
    result_type: type[JsonRecord]

    def run(self, ctx) -> tuple[JsonRecord, list[str]]:
        """Compute the stage; return its record and the files it wrote (relative to ctx.out)."""

    def restore(self, ctx, result: JsonRecord) -> None:
        """Re-create what later stages need from a cached record."""

    def summary(self, result: JsonRecord) -> str:
        """One line for the progress log."""


class _DesignStage:
    """A stage whose record carries the design it produced (``design_toml``)."""

    name = ""

    def restore(self, ctx, result) -> None:
        ctx.designs[self.name] = _design_from_toml(result.design_toml, f"cache/{self.name}.json")


def object_set_digest(object_set) -> str:
    """SHA-256 of an object set's profiles (part of the dimensions stage's cache key)."""
    profiles, both, _label = object_set
    text = json.dumps([both, [dataclasses.astuple(p) for p in profiles]], default=list)
    return hashlib.sha256(text.encode()).hexdigest()


def _set_coverage(design: Design, object_set, *, hold: bool = False):
    """The design's :class:`~cadgen.dimensions.coverage.Coverage` of the object set (``hold``: see
    :func:`_coverage_summary`)."""
    profiles, both, _label = object_set
    o = design.objects
    return evaluate(design, profiles, both_approaches=both, depth=o.depth, min_band_mm=o.min_depth_band_mm,
                    hold=hold)


def _with_set_poses(design: Design, coverage) -> Design:
    """The design holding the contact poses of the objects it envelops, so that the kinetic search
    (and the snap stage's) keeps the enveloping force margin on them."""
    behaviour = dataclasses.replace(design.behaviour, envelop_poses_deg=envelop_poses(coverage))
    return dataclasses.replace(design, behaviour=behaviour)


class DimensionsStage(_DesignStage):
    name, result_type = "dimensions", DimensionsResult

    def run(self, ctx) -> tuple[DimensionsResult, list[str]]:
        start = with_buildable_palm(ctx.designs["template"])
        profiles, both, label = ctx.object_set
        o = start.objects
        problem = dimension_problem(start, profiles, both_approaches=both, depth=o.depth,
                                    min_band_mm=o.min_depth_band_mm, room=layout_room(start))
        check_limits_reachable(start, problem.lower)
        result = minimize(problem, method="default", max_evals=ctx.evals["dimensions"], seed=ctx.seed)
        covered = _set_coverage(apply_dimensions(start, result.x), ctx.object_set)
        design = _with_set_poses(apply_dimensions(start, result.x), covered)
        ctx.designs["dimensions"] = design
        (ctx.out / "img").mkdir(exist_ok=True)
        house = _household()
        # Only the report shows the coverage maps: they are drawn in the background, beside the
        # summaries and the stages after this one (ctx.drawing, joined before the report).
        _draw_in_background(ctx, [partial(plot_coverage, design, ctx.out / "img" / "coverage.png", house),
                                  partial(plot_coverage, start, ctx.out / "img" / "coverage-start.png", house)])
        coverage_start, coverage = run_jobs([partial(_coverage_summary, start), partial(_coverage_summary, design)])
        names = ("L0", "w0", "L1", "w1", "L2", "w2")
        record = DimensionsResult(
            start=dict(zip(names, start.dimension_vector())),
            result=dict(zip(names, _rounded(design.dimension_vector(), 6))),
            objective=round(result.fun, 9), evaluations=result.nfev, method=result.method,
            coverage_start=coverage_start, coverage=coverage,
            objects={"from": label, "depth": o.depth, "min_depth_band_mm": o.min_depth_band_mm,
                     "both_approaches": both, "start": _set_coverage(start, ctx.object_set).to_json(),
                     "result": covered.to_json()},
            limits=_limits_record(design), design_toml=design.to_toml())
        return record, ["img/coverage.png", "img/coverage-start.png"]

    def summary(self, r: DimensionsResult) -> str:
        c, c0 = r.objects["result"], r.objects["start"]
        return (f"L0 {r.result['L0']:.1f}, L1 {r.result['L1']:.1f}, L2 {r.result['L2']:.1f} mm; "
                f"envelops {c['enveloped']}/{c['total']} objects over >= {c['min_depth_band_mm']:g} mm of depth "
                f"(start: {c0['enveloped']})")


class KineticsStage(_DesignStage):
    name, result_type = "kinetics", KineticsResult
    reads = ("dimensions",)

    def run(self, ctx) -> tuple[KineticsResult, list[str]]:
        start = with_buildable_bounds(ctx.designs["dimensions"])
        run = optimize_kinetics(start, max_evals=ctx.evals["kinetics"], budget_s=None, seed=ctx.seed)
        design = run.design
        ctx.designs["kinetics"] = design
        window = closing_force_window(design)
        record = KineticsResult(
            evaluations=run.result.nfev, method=run.result.method,
            S_start=_terms(start)["S"], cost=_terms(design),
            behaviour=behaviour_report(design).to_json(),
            closing_window_n=None if window is None else _rounded(window, 6),
            design_toml=design.to_toml())
        return record, []

    def summary(self, r: KineticsResult) -> str:
        return f"S {r.S_start:.4g} -> {r.cost['S']:.4g} in {r.evaluations} evaluations"


class SnapStage(_DesignStage):
    name, result_type = "snap", SnapStageResult
    reads = ("kinetics",)

    def run(self, ctx) -> tuple[SnapStageResult, list[str]]:
        before = ctx.designs["kinetics"]
        snap = snap_design(before, max_evals=ctx.evals["snap"], seed=ctx.seed)
        # What is made is the design at manufacturing precision: every later stage, design.toml
        # and the S reported here are for the rounded design.
        design = manufacturing_rounded(snap.after)
        ctx.designs["snap"] = design
        # The report's figures of the design alone need nothing more: drawn in the background
        # beside the rest of this stage and the build, instead of at the end of the pipeline.
        (ctx.out / "img").mkdir(exist_ok=True)
        figures = design_figure_jobs(design, ctx.out)
        _draw_in_background(ctx, figures.values())
        snap_report = {**snap.report, "S_before_rounding": round(float(_terms(snap.after)["S"]), 9)}
        p = design.parts
        window = closing_force_window(design)
        record = SnapStageResult(
            cost_before=_terms(before), cost_after=_terms(design),
            behaviour_after=behaviour_report(design).to_json(),
            closing_window_n=None if window is None else _rounded(window, 6),
            parts={"proximal_spring": p.proximal_spring, "distal_spring": p.distal_spring,
                   "extensor_spring": p.extensor_spring, "tendon_line": p.tendon_line},
            report=json.loads(json.dumps(snap_report, default=float)), design_toml=design.to_toml(),
            objects=_set_coverage(design, ctx.object_set, hold=True).to_json(),
            coverage=_coverage_summary(design, hold=True))
        return record, sorted(figures)

    def summary(self, r: SnapStageResult) -> str:
        return (f"springs {r.parts['proximal_spring']}, {r.parts['distal_spring']}, "
                f"{r.parts['extensor_spring']}; S {r.cost_before['S']:.4g} -> {r.cost_after['S']:.4g}")


class _NothingToRestore:
    def restore(self, ctx, result) -> None:
        """Later stages need nothing from this stage but its record."""


class SimulateStage(_NothingToRestore):
    """Quasi-static closing runs with their plots; nothing after it but the report reads them, so
    the pipeline runs it in the background (:meth:`start`, :meth:`finish`)."""

    name, result_type = "simulate", SimulateResult
    background = True
    reads = ("snap",)

    def start(self, ctx) -> Background:
        design = ctx.designs["snap"]
        (ctx.out / "img").mkdir(exist_ok=True)
        # The runs are independent; each writes its own plots. The closings on the set's objects
        # run there too (last): this process has the build to do meanwhile.
        coverage = final_set_coverage(ctx.results)  # the final design's, with its own torques
        return Background([*(partial(_simulate_one, design, ctx.out / "img", obj) for obj in (None, *SIM_OBJECTS)),
                           partial(_set_simulations, design, ctx.object_set, coverage)])

    def run(self, ctx) -> tuple[SimulateResult, list[str]]:
        with self.start(ctx) as runs:
            return self.finish(ctx, runs)

    def finish(self, ctx, runs: Background) -> tuple[SimulateResult, list[str]]:
        design = ctx.designs["snap"]
        *sims, set_checks = runs.results()
        checks = checks_from(design, sims[0], sims[1], SIM_OBJECTS[0])
        files, runs = [], {}
        for obj, sim in zip((None, *SIM_OBJECTS), sims):
            label = "free" if obj is None else obj.replace(":", "")
            files += [f"img/closing-{label}-angles.png", f"img/closing-{label}-frames.png"]
            runs[label] = {k: v for k, v in sim.to_json().items() if k != "steps"}
        return SimulateResult(checks=checks.to_json(), runs=runs, set_checks=set_checks), files

    def summary(self, r: SimulateResult) -> str:
        c = r.checks
        return (f"parallel error {c['parallel_error_deg']:.2f} deg, {c['object']}: {c['object_outcome']}, "
                f"returns open: {c['returns_open']}")


#: How many enveloped objects of the set the simulation closes on (smallest and largest width).
SET_SIMULATIONS = 2


def _set_simulations(design: Design, object_set, coverage: dict) -> dict:
    """Close on up to SET_SIMULATIONS enveloped objects of the set at the middle of their depth
    band with the tendon force only (1 - behaviour.envelop_force_margin) x f_envel: the kinetic
    search's force margin, checked by the simulation."""
    profiles, _both, _label = object_set
    force = (1.0 - design.behaviour.envelop_force_margin) * design.model.f_envel_n
    ok = sorted((o["width_mm"], i) for i, o in enumerate(coverage["objects"]) if o["enveloped"])
    picks = sorted({ok[0][1], ok[-1][1]}) if ok else []
    runs = []
    for i in picks[:SET_SIMULATIONS]:
        o = coverage["objects"][i]
        profile = profiles[i].turned() if o["approach"] == "width" else profiles[i]
        lo, hi = o["depth_band_mm"]
        depth = 0.5 * (lo + hi)
        center = design.dimensions.palm_thickness_mm / 2 + profile_below_mm(profile) + depth
        sim = simulate(design, profile, center_y_mm=center, f_max_n=force)
        runs.append({"name": o["name"], "approach": o["approach"], "depth_mm": round(depth, 4),
                     "center_y_mm": round(center, 4), "outcome": sim.outcome,
                     "envelops": sim.outcome == "enveloping"})
    return {"f_max_n": round(force, 6), "envelop_force_margin": design.behaviour.envelop_force_margin,
            "runs": runs, "all_envelop": all(r["envelops"] for r in runs)}


def _check_built_limits(design: Design, assembly) -> dict:
    """The robot limits checked on the built parts' meshes; a broken limit is a user error."""
    measured = measured_sizes(design, assembly)
    limits = {f: getattr(design.robot, f) for f in LIMIT_FIELDS.values()}
    for key, field in LIMIT_FIELDS.items():
        if 0 < limits[field] < measured[key]:
            unit = "g" if key == "mass_g" else "mm"
            raise CadgenError(f"robot.{field} = {limits[field]:g}: the built parts measure {measured[key]:.1f} {unit} "
                              f"(the dims search's bar model: {_limits_record(design)['estimated'][key]:.1f} {unit}); "
                              "raise the limit or narrow the dimension [bounds]")
    return {"limits": limits, "measured": measured}


class BuildStage(_NothingToRestore):
    name, result_type = "build", BuildResult
    reads = ("snap",)

    def run(self, ctx) -> tuple[BuildResult, list[str]]:
        design = ctx.designs["snap"]
        assembly = ctx.assembly = assemble(design)
        unbuildable = require_buildable(design, assembly.chosen, allow_unbuildable=ctx.allow_unbuildable)
        limits = _check_built_limits(design, assembly)
        # The pictures need no gate: drawn on a worker while the gate's checks and the printable
        # files (which need no gate result either) are done on the others. The pipeline waits for
        # the pictures (ctx.drawing) only before verify and the report.
        renders = render_jobs(design, assembly, ctx.out)
        _draw_in_background(ctx, renders.values())
        checks = Gate(design, assembly)
        printables, *outcomes = run_jobs([partial(write_printables, design, assembly, ctx.out), *checks.jobs])
        summary = write_build_files(design, assembly, ctx.out, checks.summary(outcomes), renders=list(renders),
                                    unbuildable=unbuildable, printables=printables)
        # The same parts for simulators: gripper.xml, gripper.urdf and meshes/.
        _sim, sim_files = write_sim_files(design, ctx.out, assembly=assembly)
        files = sorted([*summary["files"], "build.json", *sim_files])
        renders = {Path(f).stem: f for f in files if f.startswith("render/") and f.endswith(".png")}
        data = {k: v for k, v in summary.items() if k != "files"}
        data.update(files=files, renders=renders, limits=limits)
        data.setdefault("slicing", None)
        return BuildResult.from_json(json.loads(json.dumps(data))), files

    def summary(self, r: BuildResult) -> str:
        return f"{len(r.files)} files"


class VerifyStage(_NothingToRestore):
    """MuJoCo loads the build's gripper.xml and runs slow force ramps beside the quasi-static model."""

    name, result_type = "verify", VerifyStageResult
    # Not the simulation's result, but its worker must be done, and so must the build's pictures
    # (after_drawing): verify's renderer holds ~270 MB, and all of them at once would take the
    # pipeline over 500 MB.
    reads = ("snap", "build", "simulate")
    after_drawing = True

    def run(self, ctx) -> tuple[VerifyStageResult, list[str]]:
        data, files = verify_stage(ctx.designs["snap"], ctx.out, log=lambda _line: None)
        return VerifyStageResult(document=data), files

    def summary(self, r: VerifyStageResult) -> str:
        d = r.document
        free = d["runs"]["free"]["mujoco"]
        return (f"MuJoCo: onset {free['closing_onset_n']} N, parallel error {free['parallel_error_deg']:.2f} deg; "
                f"targets {'pass' if d['passes'] else 'FAIL'}")


class BomStage(_NothingToRestore):
    name, result_type = "bom", BomResult
    reads = ("snap", "build")

    def run(self, ctx) -> tuple[BomResult, list[str]]:
        design = ctx.designs["snap"]
        # The build stage's assembly when it ran in this process; a reused build is rebuilt.
        assembly = ctx.assembly if ctx.assembly is not None else assemble(design)
        doc = bom_document(design, assembly, prices=ctx.prices)
        paths = write_bom(doc, ctx.out)
        return BomResult(document=doc), sorted(str(Path(p).relative_to(ctx.out)) for p in paths)

    def summary(self, r: BomResult) -> str:
        totals = r.document.get("totals", {})
        return (f"{len(r.document['lines'])} lines, printed mass {totals.get('printed_mass_g', 0):g} g, "
                f"{len(r.document.get('warnings', []))} warnings")


class ReportStage(_NothingToRestore):
    name, result_type = "report", ReportResult

    def run(self, ctx) -> tuple[ReportResult, list[str]]:
        files = write_report(ctx)
        return ReportResult(files=files), files

    def summary(self, r: ReportResult) -> str:
        return f"{len(r.files)} files"


#: The stages in pipeline order.
STAGES: tuple[Stage, ...] = (DimensionsStage(), KineticsStage(), SnapStage(), SimulateStage(), BuildStage(),
                             VerifyStage(), BomStage(), ReportStage())
BY_NAME = {st.name: st for st in STAGES}


def provenance(ctx) -> dict:
    versions = {"python": platform.python_version()}
    for pkg in ("cadgen", "numpy", "scipy", "manifold3d", "trimesh", "matplotlib", "click"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "unknown"
    return versions


def write_design_files(ctx, records) -> None:
    """design.toml (the final design) and design.json (everything measured, with provenance)."""
    final = ctx.designs["snap"]
    atomic.write_text(ctx.out / "design.toml", final.to_toml())
    res = ctx.results
    doc: dict[str, Any] = {
        "design": final.name,
        "provenance": {
            "template": str(ctx.template_path), "template_sha256": ctx.template_sha256,
            "design_sha256": final.content_hash(), "seed": ctx.seed, "evaluations_budget": ctx.evals,
            "cadgen_source_sha256": ctx.code_sha256, "versions": provenance(ctx),
        },
        "dimensions": res["dimensions"].design_json(),
        "kinetics": res["kinetics"].design_json(),
        "snap": res["snap"].design_json(),
        "simulation": res["simulate"].design_json(),
        "build": res["build"].design_json(),
        "verify": res["verify"].design_json(),
        "bom": res["bom"].design_json(),
        "timings_s": {r.name: round(r.seconds, 3) for r in records},
    }
    atomic.write_text(ctx.out / "design.json", json.dumps(doc, indent=1, sort_keys=True) + "\n")
