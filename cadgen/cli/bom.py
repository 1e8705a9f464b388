"""``cadgen bom TEMPLATE --out DIR``: the bill of materials of a design, from the parts its build places."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import click

from ..design import load_design
from ..bom.lines import bom_document
from ..bom.write import write_bom
from ..catalog.prices import load_prices
from ..outdir import open_out_dir, out_help
from ..parts import assemble
from .options import Finite, force_option


@click.command("bom")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(),
              help=out_help("bom.json, bom.csv and bom.md"))
@click.option("--grip-force", "grip_force_n", default=None, type=Finite(min=0.1, max=1000.0, unit="N"),
              help="Grip force per finger (N) the actuator requirements are stated for (default: fabrication.grip_force_n).")
@click.option("--prices", "prices_path", default=None, type=click.Path(dir_okay=False),
              help="CSV of your own prices (part_id,price_usd[,per][,source]; per = each or m); "
                   "they override the catalogs' and the BOM sums them.")
@force_option
def command(template: str, out_dir: str, grip_force_n: float, prices_path: str | None, force: bool) -> None:
    """Write the BOM of TEMPLATE: printed parts, springs, bearings, pins, screws, tendons, pads."""
    design = load_design(template)
    prices = load_prices(prices_path) if prices_path else None
    if grip_force_n is not None:
        # the one requirement (and the motor chosen for it) is stated for this grip
        design = dataclasses.replace(design, fabrication=dataclasses.replace(design.fabrication,
                                                                             grip_force_n=grip_force_n))
    with open_out_dir(out_dir, command="bom", claims=("bom.json", "bom.csv", "bom.md"), force=force) as out:
        doc = bom_document(design, assemble(design), prices=prices)
        names = [p.name for p in write_bom(doc, out.staging)]
    for name in names:
        click.echo(str(Path(out_dir) / name))
    for warning in doc["warnings"]:
        click.echo(f"warning: {warning}", err=True)
