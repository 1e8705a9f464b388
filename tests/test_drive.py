"""The actuator wired into the gripper: the one requirement, the motor chosen once, the spool and
bracket under the palm, the flexor run-out to the drums, and the drive's assembly check."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cadgen.bom.lines import bom_document
from cadgen.catalog.actuators import actuator
from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.errors import CadgenError, StageError
from cadgen.geometry import features as f
from cadgen.geometry.actuator_parts import Drive
from cadgen.geometry.drive_check import check_drive
from cadgen.geometry.parts import geometry, palm_flexor_foot
from cadgen.kinetics.actuator import actuator_requirements, holdable_grip_n
from cadgen.parts import assemble, chosen_parts

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "templates" / "default.toml"
VELO = ROOT / "templates" / "velo-paper.toml"


@pytest.fixture(scope="module")
def velo():
    design = load_design(VELO)
    return design, assemble(design)


def _with(design, section: str, **changes):
    return dataclasses.replace(design, **{section: dataclasses.replace(getattr(design, section), **changes)})


def test_the_one_requirement_is_the_larger_of_grip_and_enveloping():
    design = load_design(VELO)
    low = actuator_requirements(design, 0.5)
    high = actuator_requirements(design, 10.0)
    for req in (low, high):
        assert req["spool_force_grip_n"] == pytest.approx(2 * req["tendon_force_squeezing_n"])
        assert req["spool_force_enveloping_n"] == pytest.approx(2 * design.model.f_envel_n)
        assert req["spool_force_n"] == max(req["spool_force_grip_n"], req["spool_force_enveloping_n"])
    assert low["governs"] == "enveloping" and low["spool_force_n"] == pytest.approx(40.0)
    assert high["governs"] == "grip" and high["spool_force_n"] == pytest.approx(149.26, abs=0.01)
    # the parts record carries that one requirement at the design's grip force
    chosen = chosen_parts(design)
    assert chosen.actuator_requirement == actuator_requirements(design, design.fabrication.grip_force_n)
    assert chosen.actuator.spool_force_max_n == chosen.actuator_requirement["spool_force_n"]


def test_holdable_grip_inverts_the_requirement():
    design = load_design(VELO)
    force = 80.0
    grip = holdable_grip_n(design, force)
    assert 2 * actuator_requirements(design, grip)["tendon_force_squeezing_n"] <= force + 1e-9
    assert 2 * actuator_requirements(design, grip + 0.01)["tendon_force_squeezing_n"] > force
    assert holdable_grip_n(design, 1.0) == 0.0  # not even the springs' pull


def test_chosen_motor_meets_the_rule_in_the_bom(velo):
    design, asm = velo
    doc = bom_document(design, asm)
    line = next(ln for ln in doc["lines"] if ln["kind"] == "actuator")
    row = line["catalog_row"]
    req, choice = doc["actuator"], doc["actuator_choice"]
    assert line["part_id"] == choice["part_id"] == "XL430-W250-T" and line["quantity"] == 1
    r = choice["spool_radius_mm"]
    assert row["rated_torque_used_nmm"] >= 1.5 * req["spool_force_n"] * r
    assert row["rotation_range_deg"] >= math.degrees(req["travel_max_mm"] / r) * 1.2
    # its screws: horn, case and robot, with the counts of the catalog patterns
    screws = {ln["note"]: ln for ln in doc["lines"] if ln["kind"] == "screw"}
    assert screws["spool to horn"]["quantity"] == row["horn_holes"]
    assert screws["motor to bracket"]["quantity"] == len(row["mount_holes_mm"])
    assert screws["bracket to robot (ISO9409-1-50-4-M6)"]["quantity"] == 4
    assert sum(ln["quantity"] for n, ln in screws.items() if n.startswith("bracket to palm")) == 2
    op = doc["actuator_operating_point"]
    assert op["close_time_s"] == pytest.approx(math.radians(op["rotation_needed_deg"]) / (57 * 2 * math.pi / 60),
                                               rel=1e-3)
    assert 0 < op["grip_at_rated_n"] < op["grip_at_stall_n"]
    # the run-out's quarter bend is a capstan loss the requirement does not hold: said, with numbers
    assert op["runout_bend_deg"] == pytest.approx(90.0)
    assert op["runout_capstan_factor"] == pytest.approx(math.exp(design.model.mu * math.pi / 2), abs=1e-4)
    assert op["torque_needed_with_runout_nmm"] == pytest.approx(op["torque_needed_nmm"] * op["runout_capstan_factor"],
                                                                rel=1e-3)
    assert any("bend to the spool" in w and "not in the requirement" in w for w in doc["warnings"])


def test_runouts_reach_their_drums_tangentially_with_one_winding_sense(velo):
    design, asm = velo
    drive = asm.drive
    lay, sp = drive.layout, drive.parts.spool_layout
    foot = palm_flexor_foot(design, geometry(design, asm.hardware))
    right, left = lay.runouts
    assert right.foot == pytest.approx(foot) and left.foot == pytest.approx((-foot[0], foot[1], -foot[2]))
    (l0, l1), (u0, u1) = sp.drum_z_mm
    senses = []
    for run, (z0, z1) in ((right, (l0, l1)), (left, (u0, u1))):
        t = np.array(run.tangent)
        radial = np.array([t[0], 0.0, t[2] - lay.axis_z])
        h = np.array(run.direction_out)
        assert np.linalg.norm(radial) == pytest.approx(sp.line_radius_mm, abs=1e-6)
        assert h[1] == 0.0 and abs(h @ radial) < 1e-6  # horizontal and tangent
        assert t[1] == pytest.approx(lay.horn_face_y + (z0 + z1) / 2)  # mid-drum height
        assert run.bend_radius_mm == design.fabrication.min_bend_radius_mm
        senses.append(np.sign(np.cross(radial, h)[1]))
    assert senses[0] == senses[1]  # one sense of rotation winds both lines


def test_drive_check_passes_and_reports_the_catalog_pattern(velo):
    design, asm = velo
    palm = next(p.solid for p in asm.printed if p.name == "palm")
    out = check_drive(design, asm.drive, palm)
    act = actuator("XL430-W250-T")
    assert out["case_holes_open_mm"] == [list(p) for p in act.mount_holes_mm]
    assert out["motor_path_overlap_mm3"] < 1e-3 and out["spool_sweep_overlap_mm3"] < 1e-3
    assert all(fl["line_overlap_mm3"] < 1e-3 for fl in out["flexors"])


def _drive_with(drive: Drive, extra) -> Drive:
    return dataclasses.replace(drive, bracket=drive.bracket + extra)


def test_drive_check_catches_a_wall_on_the_line_and_a_blocked_motor_path(velo):
    design, asm = velo
    palm = next(p.solid for p in asm.printed if p.name == "palm")
    run = asm.drive.layout.runouts[0]
    mid = (np.array(run.bend_end) + np.array(run.tangent)) / 2
    burr = f.rod(mid - [0, 1, 0], mid + [0, 1, 0], 0.6)
    with pytest.raises(StageError, match="right flexor run-out: the line crosses a wall"):
        check_drive(design, _drive_with(asm.drive, burr), palm)
    y = asm.drive.layout.case_face_y - 20.0
    block = f.rod((0.0, y, asm.drive.layout.axis_z), (0.0, y - 2, asm.drive.layout.axis_z), 3.0)
    with pytest.raises(StageError, match="case along its insertion path"):
        check_drive(design, _drive_with(asm.drive, block), palm)


def test_bracket_case_holes_have_the_catalog_positions_and_size(velo):
    design, asm = velo
    drive = asm.drive
    mt = drive.parts.mount_layout
    for x, y in actuator("XL430-W250-T").mount_holes_mm:
        inside = drive.in_palm(f.zcyl(x, y, mt.case_hole_d_mm / 2 - 0.05, 0.01, mt.plate_mm - 0.01))
        wider = drive.in_palm(f.zcyl(x, y, mt.case_hole_d_mm / 2 + 0.1, 0.01, mt.plate_mm - 0.01))
        assert (inside ^ drive.bracket).volume() < 1e-6
        assert (wider ^ drive.bracket).volume() > 0.1  # material right outside the hole


def test_a_too_weak_motor_is_refused_in_one_line_exit_2(tmp_path):
    text = VELO.read_text().replace("[fabrication]", "[fabrication]\ngrip_force_n = 10.0", 1)
    text += '\n[actuator]\npart = "XL430-W250-T"\n'
    path = tmp_path / "weak.toml"
    path.write_text(text)
    res = CliRunner().invoke(cli, ["build", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    msg = res.output.strip()
    assert len(msg.splitlines()) == 1
    assert "XL430-W250-T: too weak: needs 896 N·mm (1.5 x 149.3 N x 4.00 mm), has 280 N·mm" in msg
    assert not (tmp_path / "o").exists()


def test_an_unknown_actuator_id_lists_the_valid_ones(tmp_path):
    path = tmp_path / "unknown.toml"
    path.write_text(VELO.read_text() + '\n[actuator]\npart = "XL430-W999"\n')
    res = CliRunner().invoke(cli, ["build", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1
    assert "actuator.part = 'XL430-W999'" in res.output and "nearest valid ids: XL430-W250-T" in res.output
    assert "XM540-W270-T" in res.output  # the valid ones are listed
    with pytest.raises(CadgenError, match="unknown actuator id"):
        chosen_parts(_with(load_design(VELO), "actuator", part="nope"))
