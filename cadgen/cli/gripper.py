"""``cadgen gripper TEMPLATE --out DIR``: the whole pipeline in one command."""

from __future__ import annotations

import time

import click

from ..dimensions.meshes import UNITS_MM
from ..outdir import out_help
from ..pipeline import DEFAULT_BUDGET_S, STAGES, run_pipeline
from ..progress import StageReporter
from .options import Finite, force_option


@click.command("gripper")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(),
              help=out_help("the whole output (design, parts, BOM, report), moved into place at the end"))
@click.option("--budget-s", type=Finite(min=1.0, max=86400.0, unit="s"), default=DEFAULT_BUDGET_S, show_default=True,
              help="Optimization budget in nominal seconds, shared by the three searches; it is turned "
                   "into fixed evaluation counts, so results are reproducible.")
@click.option("--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
              help="Random seed of every search.")
@click.option("--objects", "objects_path", type=click.Path(), default=None,
              help="The object set to design for: a CSV (name, shape, width_mm, height_mm, weight, source"
                   "[, height_axis, mesh]), a mesh (.stl/.obj/.ply) or a folder of them. Default: the "
                   "template's [objects] path, else the paper's object space.")
@click.option("--units", type=click.Choice(tuple(UNITS_MM)), default=None,
              help="Length unit of the meshes (default: the template's [objects] units, mm).")
@click.option("--allow-unbuildable", is_flag=True,
              help="Hand out the design even when a placed part cannot do its job (the reasons go into the BOM).")
@click.option("--prices", "prices_path", default=None, type=click.Path(dir_okay=False),
              help="CSV of your own prices (part_id,price_usd[,per][,source]; per = each or m); "
                   "they override the catalogs' and the BOM sums them.")
@force_option
def command(template: str, out_dir: str, budget_s: float, seed: int, objects_path: str | None,
            units: str | None, allow_unbuildable: bool, prices_path: str | None, force: bool) -> None:
    """Design TEMPLATE end to end: dimensions, kinetics, catalog springs, simulation, parts, BOM, report."""
    start = time.perf_counter()
    records = run_pipeline(template, out_dir, budget_s=budget_s, seed=seed, reporter=StageReporter(),
                           allow_unbuildable=allow_unbuildable, prices=prices_path, force=force,
                           objects=objects_path, units=units)
    # The elapsed time: not the sum of the stages' own, which counts the background stage
    # (it runs beside the others) twice.
    total = time.perf_counter() - start
    reused = [r.name for r in records if r.reused]
    click.echo(f"wrote {out_dir}/ in {total:.1f} s ({len(STAGES)} stages"
               + (f", reused: {', '.join(reused)}" if reused else "") + f"); open {out_dir}/report.html")
