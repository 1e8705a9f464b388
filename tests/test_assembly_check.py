"""The assembly check: hand-built negatives are caught, fits and leg angles computed by hand."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cadgen import stages
from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.errors import StageError
from cadgen.geometry import assembly_check as ac
from cadgen.geometry import features as f
from cadgen.geometry import parts as P
from cadgen.parts import assemble
from cadgen.pipeline import StageContext
from cadgen.geometry.fits import hole_radius
from cadgen.geometry.joint import spring_leg_angles
from cadgen.geometry.validate import check_solid

ROOT = Path(__file__).resolve().parents[1]
VELO = ROOT / "templates" / "velo-paper.toml"


@pytest.fixture(scope="module")
def velo(velo_built):
    design, asm, solids, meshes = velo_built
    return design, asm, dict(solids), dict(meshes)


def test_velo_paper_passes_every_assembly_check(velo):
    design, asm, solids, meshes = velo
    paths = ac.insertions(design, asm.hardware, solids)
    kinds = {p.kind for p in paths}
    assert kinds == {"torsion_spring", "bearing", "pin", "nut", "screw", "pad", "printed"}  # printed: mandrels
    assert ac.check_insertions(paths) <= ac.SWEEP_TOLERANCE_MM3
    legs = ac.check_legs(design, asm.hardware, meshes)
    assert len(legs) == 4
    ac.check_shoulders(design, asm.hardware, meshes)
    screws = ac.check_nut_and_heads(design, asm.hardware, meshes)
    # the nut's corners stop at the hexagonal end: centred on the axis within the slip fit
    # (half the slot's extra width across the corners: 0.2 / sqrt(3) = 0.115 mm, measured on a
    # 0.02 mm step)
    assert abs(screws["nut_offset_from_axis_mm"] - 0.2 / math.sqrt(3)) <= 0.021
    assert screws["screw_head_proud_mm"] <= 0.0 + 0.021
    fingers = ac.check_fingers(design, asm)
    assert fingers["poses"] > 500 and fingers["max_overlap_mm3"] <= ac.FINGER_OVERLAP_MM3


def test_fits_by_hand_and_on_the_section(velo):
    design, asm, solids, _ = velo
    fab = design.fabrication
    # a 48-gon's flats lie at r cos(pi / 48): the hole is cut with its vertices further out
    assert hole_radius(3.0, 0.1) == pytest.approx(1.55 / math.cos(math.pi / 48), rel=1e-12)
    assert fab.press_clearance_mm < fab.slip_clearance_mm < fab.running_clearance_mm
    fits = {(x["part"], x["feature"]): x for x in ac.measured_fits(design, asm.hardware, solids)}
    pin = fits[("pin", "blind hole of the proximal joint (palm)")]
    assert pin["hole_mm"] == pytest.approx(3.0 + 0.1, abs=1e-6)  # press fit, measured across the flats
    seat = fits[("bearing", "seat of the distal joint")]
    assert seat["hole_mm"] == pytest.approx(6.0 + 0.1, abs=1e-6)
    coil = fits[("torsion_spring", "pocket of the proximal joint (coil OD)")]
    assert coil["hole_mm"] == pytest.approx(7.0 + 0.3, abs=1e-6)  # room 7 mm + running fit
    # the shoulder: the section just under the seat has a hole smaller than the seat
    lay = P.geometry(design, asm.hardware).lay
    under = ac._measured_diameter(solids["distal_link"], (0.0, 0.0), lay.z_bearing - 0.5)
    assert under == pytest.approx(2 * (3.0 + 6.0) / 4 / 1.0, abs=0.01)  # the middle of the rings, 4.5 mm
    assert under < 6.0 - 0.5


def test_pin_engagement_and_flush_end(velo):
    design, asm, _, _ = velo
    lay = P.geometry(design, asm.hardware).lay
    assert lay.pin_engagement_mm >= 2 * lay.pin_d_mm
    assert lay.z_hole_bottom + lay.pin_length_mm == pytest.approx(lay.z_top)  # flush with the face
    assert lay.press_depth_mm >= lay.pin_d_mm


def test_leg_angles_by_hand():
    # Table II proximal: first leg at pi; second at pi + free (pi) + 4.5 rad - 20 deg (mod 2 pi)
    a_p, a_d = spring_leg_angles(4.5, math.radians(20.0), math.pi)
    assert a_p == pytest.approx(math.pi)
    assert a_d == pytest.approx(4.5 - math.radians(20.0), abs=1e-12)  # 237.83 deg


def test_walled_off_leg_slot_is_caught(velo):
    design, asm, solids, meshes = velo
    lay = P.geometry(design, asm.hardware).lay
    j1 = design.dimensions.palm_length_mm / 2
    # the old layout: a solid ring between the spring seat and the leg's slot
    ring = (f.zcyl(j1, 0.0, lay.pocket_r_mm + 1.0, lay.z_seat_floor - 0.01, lay.z_split)
            - f.zcyl(j1, 0.0, lay.pocket_r_mm, lay.z_seat_floor - 1.0, lay.z_split + 1.0))
    walled = dict(meshes, palm=check_solid("palm", solids["palm"] + ring))
    with pytest.raises(StageError, match=r"^\[build\] palm: spring leg of the proximal joint .* walled off"):
        ac.check_legs(design, asm.hardware, walled)


def test_blocked_bearing_path_is_caught(velo):
    design, asm, solids, _ = velo
    lay = P.geometry(design, asm.hardware).lay
    lid = f.zcyl(0.0, 0.0, lay.knuckle_r_mm, lay.z_top - 0.01, lay.z_top + 1.0)  # a skin over the seat
    blocked = dict(solids, distal_link=solids["distal_link"] + lid)
    with pytest.raises(StageError, match=r"^\[build\] distal_link: the path of the bearing of the distal joint"
                                         r" along -z is blocked"):
        ac.check_insertions(ac.insertions(design, asm.hardware, blocked))


def test_nut_trap_short_of_its_axis_is_caught(velo):
    design, asm, solids, meshes = velo
    geo = P.geometry(design, asm.hardware)
    pa = P.palm_aux_layout(design, geo)
    z = geo.lay.z_aux
    # fill the trap's end: it now stops 2.05 mm short of the axis (the old trap's measured shortfall)
    plug = f.prism(f.rect(pa.x_drop - 3.5, pa.x_drop + 3.5, pa.nut_y - 1.4, pa.nut_y + 1.4),
                   z + P.M3_NUT_AF_MM / math.sqrt(3) - 2.05, z + 5.0)
    short = solids["palm"] + plug
    with pytest.raises(StageError, match=r"^\[build\] palm: the path of the nut of the extensor tensioning screw"):
        ac.check_insertions(ac.insertions(design, asm.hardware, dict(solids, palm=short)))
    with pytest.raises(StageError, match=r"^\[build\] palm: nut trap of the extensor tensioning screw ends 2\.0\d mm"
                                         r" short of the screw axis"):
        ac.check_nut_and_heads(design, asm.hardware, dict(meshes, palm=check_solid("palm", short)))


def test_finger_to_finger_overlap_is_caught(velo):
    design, asm, _, _ = velo
    d = design.dimensions
    L2, h = d.distal_length_mm, d.distal_thickness_mm / 2
    # a lug on the fingertip's inner face, 2 mm proud: at the closed pose (distal links upright,
    # inner faces 2 x 2.71 mm apart) the two lugs cross the symmetry plane
    lug = f.prism(f.rect(L2 - 12.0, L2 - 4.0, h - 0.5, h + 3.0), -3.0, 3.0)
    printed = tuple(dataclasses.replace(p, solid=p.solid + lug) if p.name == "distal_link" else p
                    for p in asm.printed)
    with pytest.raises(StageError, match=r"^\[build\] left and right finger: they overlap by .* at theta1 = "):
        ac.check_fingers(design, dataclasses.replace(asm, printed=printed))


def test_reachable_range_covers_stops_passive_tendon_and_pose_sets():
    design = load_design(VELO)
    poses = np.array(ac.reachable_poses(design))
    assert np.all(poses[:, 0] + poses[:, 1] >= math.pi / 2 - 1e-6)
    assert math.degrees(poses[:, 0].min()) == pytest.approx(20.0)
    # the last theta1: the printed distal knuckles (radius k) meet at the symmetry plane
    k = P.geometry(design, assemble(design).hardware).lay.knuckle_r_mm
    last = math.acos((k - 17.5) / 65.0)
    assert poses[:, 0].max() == pytest.approx(last, abs=1e-5)
    assert math.degrees(poses[:, 1].max()) == pytest.approx(120.0)


def test_cli_refuses_an_unbuildable_spring_unless_allowed(tmp_path):
    template = tmp_path / "weak.toml"
    template.write_text(VELO.read_text() + '\n[parts]\nproximal_spring = "T10190"\n')
    runner = CliRunner()
    bad = runner.invoke(cli, ["build", str(template), "--out", str(tmp_path / "out"), "--no-render"])
    assert bad.exit_code == 2
    assert "[build] proximal_spring T10190: NOT BUILDABLE: pretension 257.8 deg + joint travel 80.0 deg" in bad.output
    assert not (tmp_path / "out").exists()
    ok = runner.invoke(cli, ["build", str(template), "--out", str(tmp_path / "out"), "--no-render",
                             "--allow-unbuildable"])
    assert ok.exit_code == 0, ok.output
    summary = json.loads((tmp_path / "out" / "build.json").read_text())
    assert summary["unbuildable"] and summary["unbuildable"][0].startswith("proximal_spring T10190: NOT BUILDABLE")


def test_blocked_tendon_channel_is_caught(velo):
    design, asm, solids, meshes = velo
    # A 0.3 mm burr in the flexor bore halfway from t1 to t2 (the bore is 0.9 mm, the tendon
    # 0.5 mm). The line leaves t1 over its exit post, so the bore no longer runs at t1 itself;
    # the burr sits on the bore's centre line where it crosses the middle of the link.
    bore = next(c for part, name, c, _ in ac.tendon_paths_in_parts(design, asm.hardware)
                if part == "proximal_link" and name == "flexor channel t1 -> t2")
    mid_x = (2 * design.dimensions.proximal_length_mm + design.routing.t1_mm[0] + design.routing.t2_mm[0]) / 2
    at = bore[int(np.argmin(np.abs(bore[:, 0] - mid_x)))]
    assert abs(at[0] - mid_x) < 1.0  # the bore is sampled finely enough to hit the middle
    burr = f.zcyl(at[0], at[1], 0.15, at[2] - 1.0, at[2] + 1.0)
    blocked = dict(meshes, proximal_link=check_solid("proximal_link", solids["proximal_link"] + burr))
    assert ac.check_tendons(design, asm.hardware, meshes) >= 5
    with pytest.raises(StageError, match=r"^\[build\] proximal_link: the tendon cannot be threaded through the flexor"):
        ac.check_tendons(design, asm.hardware, blocked)


def test_build_stage_refuses_an_unbuildable_design_unless_allowed(tmp_path):
    design = load_design(VELO)
    weak = design.replace(parts=type(design.parts)(proximal_spring="T10190"))

    def ctx(allow: bool, out: Path) -> StageContext:
        out.mkdir()
        c = StageContext(out=out, previous=None, seed=0, evals={}, template_path=VELO,
                         template_sha256=hashlib.sha256(VELO.read_bytes()).hexdigest(), allow_unbuildable=allow)
        c.designs["snap"] = weak
        return c

    with pytest.raises(StageError, match=r"^\[build\] proximal_spring T10190: NOT BUILDABLE.*--allow-unbuildable"):
        stages.BuildStage().run(ctx(False, tmp_path / "refused"))
    record, files = stages.BuildStage().run(ctx(True, tmp_path / "allowed"))
    assert record.unbuildable and "NOT BUILDABLE" in record.unbuildable[0]
