"""``cadgen verify TEMPLATE [--json] [--out DIR]``: force ramps on gripper.xml in MuJoCo, beside the
quasi-static simulation's figures."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import click

from ..design import load_design
from ..report.blocks import fmt
from ..simexport.files import write_sim_files
from ..simexport.stage import verify_stage
from ..simexport.verify import VerifyResult, run_verify

COLUMNS = (("closing_onset_n", "onset N"), ("parallel_error_deg", "par. err deg"),
           ("max_theta1_jump_deg_per_0.1n", "jump deg/0.1N"), ("reopen_n", "reopen N"),
           ("returns_open", "opens"), ("outcome", "outcome"), ("force_at_sum110_n", "N at 110 deg"))


def _cell(v) -> str:
    """A figure of the terminal table: 3 significant digits, yes/no, - for unknown."""
    return fmt(v, 3, none="-")


@click.command("verify")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False),
              help="Also keep gripper.xml, gripper.urdf, meshes/, verify.json and render/mujoco/ "
                   "(MuJoCo pictures) in this folder.")
@click.option("--no-render", is_flag=True, help="With --out: skip the renders.")
@click.option("--json", "as_json", is_flag=True, help="Print verify.json's object.")
def command(template: str, out_dir: str | None, no_render: bool, as_json: bool) -> None:
    """Load TEMPLATE's gripper.xml in MuJoCo and ramp the tendon force slowly: free closing and
    grasps of 60 and 70 mm cylinders where the simulate stage puts them."""
    design = load_design(template)
    with tempfile.TemporaryDirectory(prefix="cadgen-verify-") as tmp:
        folder = Path(out_dir) if out_dir is not None else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        write_sim_files(design, folder)  # only these files are replaced in an existing folder
        if out_dir is not None and not no_render:
            verify_stage(design, folder, log=lambda m: click.echo(m, err=True))
            result = VerifyResult.from_json(json.loads((folder / "verify.json").read_text()))
        else:
            result = run_verify(design, folder, folder if out_dir is not None else None)
    data = result.to_json()
    if as_json:
        click.echo(json.dumps(data, indent=1, sort_keys=True))
        return
    click.echo(f"{design.name}: MuJoCo {data['mujoco_version']}, tension per flexor 0 -> "
               f"{data['settings']['f_max_n']:g} N -> 0 in {data['settings']['level_n']:g} N levels")
    for label in sorted(data["runs"], key=lambda k: (k != "free", k)):
        runs = data["runs"][label]
        click.echo(f"  {label}:")
        click.echo("    " + f"{'':26}" + "".join(f"{h:>14}" for _, h in COLUMNS))
        for variant, fig in runs.items():
            click.echo("    " + f"{variant:26}" + "".join(f"{_cell(fig[k]):>14}" for k, _ in COLUMNS))
    g = data["gravity_rest_deg"]
    click.echo(f"  unloaded, hanging with the approach pointing down (gravity on): theta1 {g[0]:.2f} deg, "
               f"theta2 {g[1]:.2f} deg")
    for name, t in data["targets"].items():
        click.echo(f"  target {name}: {'met' if t['ok'] else 'NOT met'}")
    if out_dir is not None:
        click.echo(f"  wrote {out_dir}/verify.json")
