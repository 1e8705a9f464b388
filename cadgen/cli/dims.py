"""``cadgen dims ...``: which objects a template envelops, optimize the link dimensions, plot."""

from __future__ import annotations

import json
import math

import click

from ..design import DIMENSION_PARAMS, load_design, manufacturing_rounded, write_design
from ..dimensions.coverage import evaluate
from ..dimensions.bands import describe_depth
from ..dimensions.limits import check_limits_reachable
from ..dimensions.meshes import UNITS_MM
from ..dimensions.objectset import design_object_set, load_object_set
from ..dimensions.plot import plot_coverage
from ..dimensions.problem import apply_dimensions, dimension_problem
from ..optimize.engine import minimize
from ..outdir import check_out_file
from ..parts import layout_room, with_buildable_palm
from ..resources import data_path
from .options import Finite
from ._summary import SummaryGroup

OBJECTS_HELP = ("Object set: a CSV (name, shape, width_mm, height_mm, weight, source[, height_axis, mesh]), "
                "a mesh (.stl/.obj/.ply) or a folder of them; each object is tried along its height and "
                "its width. Default: the template's [objects] path, else the paper's object space.")
UNITS_HELP = "Length unit of the meshes (default: the template's [objects] units, mm)."
DEPTH_HELP = 'Approach depth: "free", "palm" or mm above the palm (default: the template\'s [objects] depth).'
BAND_HELP = "Minimum depth band in mm (default: the template's [objects] min_depth_band_mm)."


def _depth_option(text: str | None, design):
    """The depth choice: --depth if given, else the template's."""
    if text is None:
        return design.objects.depth
    if text in ("free", "palm"):
        return text
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 <= value <= 1000:
        raise click.BadParameter(f"{text!r}: must be \"free\", \"palm\" or a depth in mm between 0 and 1000",
                                 param_hint="--depth")
    return value


def _objects_options(fn):
    fn = click.option("--min-band-mm", type=click.FloatRange(min=0.0, max=200.0), default=None, help=BAND_HELP)(fn)
    fn = click.option("--depth", "depth_text", default=None, help=DEPTH_HELP)(fn)
    fn = click.option("--units", type=click.Choice(tuple(UNITS_MM)), default=None, help=UNITS_HELP)(fn)
    return click.option("--objects", "objects_path", type=click.Path(), default=None, help=OBJECTS_HELP)(fn)


@click.group("dims", cls=SummaryGroup)
def command() -> None:
    """Dimensional model (Sec. IV): which objects the gripper envelops."""


@command.command("eval")
@click.argument("template", type=click.Path(dir_okay=False))
@_objects_options
@click.option("--hold", is_flag=True,
              help="Count a depth only where the grasp also holds with TEMPLATE's own joint torques (the "
                   "proximal link stays on the object under the distal contact's load; docs/dimensions.md).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
def eval_cmd(template: str, objects_path: str | None, units: str | None, depth_text: str | None,
             min_band_mm: float | None, hold: bool, as_json: bool) -> None:
    """Enveloped count, weighted failures and every object's outcome and depth band for TEMPLATE.

    An object counts as enveloped when it envelops over a band of approach depths at least
    --min-band-mm wide at the stated --depth (the closing geometry; with --hold also the grasp's
    statics under TEMPLATE's torques, as the pipeline reports a finished design)."""
    design = load_design(template)
    profiles, both, label = design_object_set(design, objects_path, units)
    depth = _depth_option(depth_text, design)
    band = design.objects.min_depth_band_mm if min_band_mm is None else min_band_mm
    cov = evaluate(design, profiles, both_approaches=both, depth=depth, min_band_mm=band, hold=hold)
    if as_json:
        click.echo(json.dumps({"template": template, "objects_from": label, **cov.to_json()}, indent=2))
        return
    click.echo(f"{design.name} on {label}: enveloped {cov.enveloped}/{cov.total} objects over a depth band "
               f">= {band:g} mm, depth {describe_depth(depth)} (weight {cov.enveloped_weight:g}/"
               f"{cov.total_weight:g}); weighted failures {cov.weighted_failures:g}, margin term {cov.margin_term:.4g}")
    click.echo(f"{'object':<28}{'W x H (mm)':>14}  {'outcome':<27}{'theta1':>8}{'theta2':>8}  depth band (mm)")
    for o in cov.objects:
        rng = "-" if o.depth_band_mm is None else f"{o.depth_band_mm[0]:.1f} .. {o.depth_band_mm[1]:.1f}"
        turned = " (turned)" if o.approach == "width" else ""
        size = f"{o.profile.width_mm:.1f} x {o.profile.height_mm:.1f}"
        click.echo(f"{o.profile.name[:27]:<28}{size:>14}  {(o.outcome + turned)[:26]:<27}"
                   f"{math.degrees(o.theta1_rad):8.1f}{math.degrees(o.theta2_rad):8.1f}  {rng}")


@command.command("optimize")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--budget-s", type=Finite(min=0.1, max=86400.0, unit="s"), default=60.0, show_default=True,
              help="Wall-clock budget in seconds.")
@click.option("--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
              help="Random seed.")
@click.option("--max-evals", type=click.IntRange(min=1), default=None,
              help="Evaluation budget (reproducible across machines; overrides nothing else).")
@click.option("--method", type=click.Choice(["default", "paper", "cmaes", "lbfgs"]), default="default",
              show_default=True, help="Search method of the shared engine; 'default' is CMA-ES.")
@_objects_options
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default=None,
              help="Write the optimized template here (kinetic parameters kept, routing x scaled).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def optimize_cmd(template, budget_s, seed, max_evals, method, objects_path, units, depth_text, min_band_mm,
                 out_path, as_json) -> None:
    """Optimize TEMPLATE's six link dimensions for enveloping coverage with the shared engine
    (objects over a depth band at least --min-band-mm wide; the template's [robot] limits kept;
    the palm no shorter than its layout needs for the flexor's routing point)."""
    design = with_buildable_palm(load_design(template))
    profiles, both, _label = design_object_set(design, objects_path, units)
    depth = _depth_option(depth_text, design)
    band = design.objects.min_depth_band_mm if min_band_mm is None else min_band_mm
    if out_path:
        check_out_file(out_path, not_same_as=[template])  # before the search, not after it
    problem = dimension_problem(design, profiles, both_approaches=both, depth=depth, min_band_mm=band,
                                room=layout_room(design))
    check_limits_reachable(design, problem.lower)
    res = minimize(problem, method=method, budget_s=budget_s, seed=seed, max_evals=max_evals)
    new = manufacturing_rounded(apply_dimensions(design, res.x))  # what is written and evaluated
    before = evaluate(design, profiles, both_approaches=both, depth=depth, min_band_mm=band)
    after = evaluate(new, profiles, both_approaches=both, depth=depth, min_band_mm=band)
    if out_path:
        write_design(new, out_path)
    summary = {
        "template": template, "method": res.method, "seed": seed, "evaluations": res.nfev,
        "wall_s": round(res.wall_s, 3), "message": res.message, "status": res.status_name,
        "params": {n: float(v) for n, v in zip(DIMENSION_PARAMS, res.x)},
        "objective": res.fun,
        "before": {"enveloped": before.enveloped, "total": before.total,
                   "weighted_failures": before.weighted_failures},
        "after": {"enveloped": after.enveloped, "total": after.total,
                  "weighted_failures": after.weighted_failures},
        "out": out_path,
    }
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    click.echo(f"{design.name}: weighted failures {before.weighted_failures:g} -> "
               f"{after.weighted_failures:g}, enveloped {before.enveloped} -> {after.enveloped}"
               f"/{after.total} ({res.method}, seed {seed}, {res.nfev} evaluations, {res.wall_s:.1f} s)")
    click.echo("  " + ", ".join(f"{n} = {v:.2f} mm" for n, v in zip(DIMENSION_PARAMS, res.x)))
    if out_path:
        click.echo(f"  wrote {out_path}")


@command.command("plot")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--out", "out_png", type=click.Path(dir_okay=False), required=True, help="PNG to write.")
@click.option("--objects", "objects_csv", type=click.Path(dir_okay=False), default=None,
              help="Object CSV drawn as points (default: the packaged household set, templates/objects/household.csv).")
@click.option("--step-mm", type=Finite(min=0.5, max=20.0, unit="mm"), default=2.5, show_default=True,
              help="Grid step of the map.")
def plot_cmd(template: str, out_png: str, objects_csv: str | None, step_mm: float) -> None:
    """Write the coverage map of Fig. 9 for TEMPLATE (ellipse and rectangle panels)."""
    design = load_design(template)
    household = load_object_set(data_path("objects", "household.csv") if objects_csv is None else objects_csv)
    check_out_file(out_png)
    plot_coverage(design, out_png, household, step_mm=step_mm)
    click.echo(f"wrote {out_png}")
