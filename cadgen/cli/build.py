"""``cadgen build TEMPLATE --out DIR``: printable parts, build plate, assembly and renders."""

from __future__ import annotations

import click

from ..design import load_design
from ..geometry.export import BUILD_CLAIMS, gate, write_build_files
from ..outdir import open_out_dir, out_help
from ..parts import assemble
from ..parts.buildable import require_buildable
from .options import force_option


@click.command("build")
@click.argument("template", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(),
              help=out_help("stl/, plate.3mf, assembly.stl, render/ and build.json"))
@click.option("--no-render", is_flag=True, help="Skip the PNG renders (faster).")
@click.option("--allow-unbuildable", is_flag=True,
              help="Build even when a placed part cannot do its job (a spring that cannot hold the pretension,"
                   " a tendon line under its load); the reasons go into build.json and the BOM's warnings.")
@click.option("--slice", "slice_parts", is_flag=True,
              help="Slice every STL and the plate with prusa-slicer (optional tool) and report the estimates.")
@force_option
def command(template: str, out_dir: str, no_render: bool, allow_unbuildable: bool, slice_parts: bool,
            force: bool) -> None:
    """Build, gate and export the printed parts of TEMPLATE."""
    design = load_design(template)
    with open_out_dir(out_dir, command="build", claims=BUILD_CLAIMS, force=force) as out:
        assembly = assemble(design)
        unbuildable = require_buildable(design, assembly.chosen, allow_unbuildable=allow_unbuildable)
        summary = write_build_files(design, assembly, out.staging, gate(design, assembly),
                                    renders=not no_render, unbuildable=unbuildable, slice_parts=slice_parts)
    for reason in unbuildable:
        click.echo(f"warning: {reason}", err=True)
    for name, part in summary["parts"].items():
        pr = summary["orientation"][name]
        click.echo(f"{name}: {part['volume_mm3'] / 1000:.2f} cm3, {part['triangles']} triangles; on the bed"
                   f" {pr['bed_contact_mm2']:.0f} mm2, overhang > 45 deg {pr['overhang_mm2']:.0f} mm2,"
                   f" supports {'needed' if pr['supports_needed'] else 'not needed'}")
    click.echo(f"largest neighbour overlap over the joint ranges: {summary['max_neighbour_overlap_mm3']:.3g} mm3")
    c = assembly.chosen.actuator
    click.echo(f"actuator {c.actuator.part_id}: needs {c.torque_needed_nmm:.0f} of {c.rated_torque_nmm:.0f} N·mm rated"
               f" ({c.safety_factor:g} x {c.spool_force_max_n:.1f} N x {c.spool_radius_mm:g} mm spool), spool turns"
               f" {c.rotation_needed_deg:.0f} of {c.actuator.rotation_range_deg:g} deg; closes in >= {c.close_time_s:.2f} s")
    t = summary["tendon"]
    click.echo(f"as-built flexor arms vs the model (both pose sets): worst {t['max_error_mm']['J1']:.3f} mm at J1,"
               f" {t['max_error_mm']['J2']:.3f} mm at J2 (limit {t['limit_mm']:g}); S {t['S']['model']:.4g} model,"
               f" {t['S']['as_built']:.4g} as built")
    c = summary["constraint"]
    if c["held_sum_deg"] is None:
        click.echo("warning: the constraint tendon as routed is never taut again after the open pose", err=True)
    else:
        lo, hi = c["held_sum_deg"]
        click.echo(f"{'warning: ' if not c['wraps_everywhere'] else ''}constraint tendon as routed: holds theta1 +"
                   f" theta2 between {lo:.1f} and {hi:.1f} deg over the fingertip range (the model: >= 90 deg"
                   f" exactly), arms {c['arm_range_mm']['J1'][0]:.2f}-{c['arm_range_mm']['J1'][1]:.2f} mm at J1,"
                   f" {c['arm_range_mm']['J2'][0]:.2f}-{c['arm_range_mm']['J2'][1]:.2f} mm at J2 (rc"
                   f" {c['rc_mm']:g} mm)", err=not c["wraps_everywhere"])
    sliced = summary.get("slicing")
    if sliced is not None and not sliced["available"]:
        click.echo(f"slice: {sliced['reason']}")
    elif sliced is not None:
        for name, est in [*sliced["parts"].items(), ("plate", sliced["plate"])]:
            click.echo(f"slice {name}: {est.get('print_time', '?')}, {est.get('filament_mm', float('nan')):.0f} mm"
                       f" of filament{' (with supports)' if est['supports'] else ''}")
    click.echo(f"wrote {len(summary['files']) + 1} files to {out_dir}")
