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
from cadgen.catalog import load
from cadgen.catalog.actuator_select import select_actuator
from cadgen.catalog.actuators import actuator
from cadgen.catalog.idler import idler_tension_factor, select_idler_bearing
from cadgen.cli import cli
from cadgen.design import load_design
from cadgen.errors import CadgenError, StageError
from cadgen.geometry import features as f
from cadgen.geometry.actuator_parts import Drive
from cadgen.geometry.drive import idler_pitch_mm
from cadgen.geometry.drive_check import check_drive
from cadgen.geometry.idler import bearings_solid, pin_solid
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


#: The run-out idler's tension factor by hand: MF63 (3 x 6 mm, the smallest flanged catalog row
#: whose flange rises >= the 0.5 mm line), line radius 3 + 0.25 mm, a 90 deg wrap (the flexor
#: leaves the palm straight down), rolling friction 0.003 at the 3 mm bore:
#: T_drum / T_palm = 1 + 0.003 x 2 sin(45 deg) x 1.5 / 3.25.
IDLER_FACTOR = 1 + 0.003 * 2 * math.sin(math.pi / 4) * 1.5 / 3.25


def test_the_one_requirement_is_the_larger_of_grip_and_enveloping_times_the_runout():
    design = load_design(VELO)
    low = actuator_requirements(design, 0.5)
    high = actuator_requirements(design, 10.0)
    for req in (low, high):
        assert req["runout_factor"] == pytest.approx(IDLER_FACTOR, rel=1e-12)
        assert req["runout"]["bearing"] == "MF63" and req["runout"]["wrap_max_deg"] == pytest.approx(90.0)
        assert req["spool_force_grip_n"] == pytest.approx(2 * req["tendon_force_squeezing_n"] * IDLER_FACTOR)
        assert req["spool_force_enveloping_n"] == pytest.approx(2 * design.model.f_envel_n * IDLER_FACTOR)
        assert req["spool_force_n"] == max(req["spool_force_grip_n"], req["spool_force_enveloping_n"])
        assert req["spool_force_at_palm_n"] * IDLER_FACTOR == pytest.approx(req["spool_force_n"])
    assert low["governs"] == "enveloping" and low["spool_force_n"] == pytest.approx(40.0 * IDLER_FACTOR)
    assert high["governs"] == "grip" and high["spool_force_n"] == pytest.approx(149.26 * IDLER_FACTOR, abs=0.01)
    # the parts record carries that one requirement at the design's grip force
    chosen = chosen_parts(design)
    assert chosen.actuator_requirement == actuator_requirements(design, design.fabrication.grip_force_n)
    assert chosen.actuator.spool_force_max_n == chosen.actuator_requirement["spool_force_n"]


def test_a_motor_just_above_the_runout_inclusive_requirement_passes_and_just_below_fails():
    design = load_design(VELO)
    req = actuator_requirements(design, design.fabrication.grip_force_n)
    xl = actuator("XL430-W250-T")
    r = 4.0  # the XL430's spool: the template's lower radius bound
    need = 1.5 * req["spool_force_n"] * r
    assert need == pytest.approx(1.5 * req["spool_force_at_palm_n"] * IDLER_FACTOR * r)
    for scale, passes in ((1.0005, True), (0.9995, False)):
        row = dataclasses.replace(xl, rated_torque_nmm=need * scale, part_id=f"XL-{scale}")
        args = dict(spool_force_n=req["spool_force_n"], travel_mm=req["travel_max_mm"], spool_radius_min_mm=r,
                    spool_radius_max_mm=15.0, safety_factor=1.5, catalog=(row,))
        if passes:
            assert select_actuator(**args).spool_radius_mm == r
        else:
            # above the palm-side requirement, below the drum-side one: refused
            assert row.rated_torque_used_nmm > 1.5 * req["spool_force_at_palm_n"] * r
            with pytest.raises(CadgenError, match="too weak"):
                select_actuator(**args)


def test_holdable_grip_inverts_the_requirement():
    design = load_design(VELO)
    force = 80.0
    grip = holdable_grip_n(design, force)
    assert actuator_requirements(design, grip)["spool_force_grip_n"] <= force + 1e-9
    assert actuator_requirements(design, grip + 0.01)["spool_force_grip_n"] > force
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
    # the run-out's quarter turn is on an idler: its factor is in the requirement, no fixed bend is left
    assert op["runout_bend_deg"] == pytest.approx(90.0)
    assert op["runout_capstan_factor"] == 1.0
    assert op["runout_factor"] == pytest.approx(IDLER_FACTOR, abs=1e-6)
    assert op["runout_idler"]["bearing"] == "MF63"
    assert op["torque_needed_nmm"] == pytest.approx(1.5 * asm.chosen.actuator_requirement["spool_force_n"] * r, abs=0.006)
    assert not any("bend to the spool" in w for w in doc["warnings"])
    # the idlers' bought parts: two bearings and one pin each
    idler = [ln for ln in doc["lines"] if "flexor idler:" in ln["note"]]
    assert sorted((ln["kind"], ln["part_id"], ln["quantity"]) for ln in idler) == [
        ("bearing", "MF63", 2), ("bearing", "MF63", 2), ("pin", "PIN-ISO8734-3x12", 1), ("pin", "PIN-ISO8734-3x12", 1)]


def test_runouts_reach_their_drums_tangentially_with_one_winding_sense(velo):
    design, asm = velo
    drive = asm.drive
    lay, sp = drive.layout, drive.parts.spool_layout
    foot = palm_flexor_foot(design, geometry(design, asm.hardware))
    right, left = lay.runouts
    assert right.foot == pytest.approx(foot) and left.foot == pytest.approx((-foot[0], foot[1], -foot[2]))
    (l0, l1), (u0, u1) = sp.drum_z_mm
    senses = []
    # the foot farther from the spool's axis winds on the lower drum (its run passes under the
    # other line's idler)
    dist = [math.hypot(r.foot[0], r.foot[2] - lay.axis_z) for r in (right, left)]
    assert (right.drum, left.drum) == (("lower", "upper") if dist[0] >= dist[1] else ("upper", "lower"))
    for run in (right, left):
        z0, z1 = (l0, l1) if run.drum == "lower" else (u0, u1)
        t = np.array(run.tangent)
        radial = np.array([t[0], 0.0, t[2] - lay.axis_z])
        h = np.array(run.direction_out)
        assert np.linalg.norm(radial) == pytest.approx(sp.line_radius_mm, abs=1e-6)
        assert h[1] == 0.0 and abs(h @ radial) < 1e-6  # horizontal and tangent
        assert t[1] == pytest.approx(lay.horn_face_y + (z0 + z1) / 2)  # mid-drum height
        # the quarter turn is on the idler: the MF63's outer ring radius + half the line
        assert run.bend_radius_mm == pytest.approx(3.0 + 0.25)
        assert run.bend_radius_mm >= design.fabrication.min_bend_radius_mm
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
    assert "XL430-W250-T: too weak: needs 897 N·mm (1.5 x 149.6 N x 4.00 mm), has 280 N·mm" in msg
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


def test_each_line_wraps_its_idler_tangent_in_and_out_at_the_line_radius(velo):
    design, asm = velo
    lay = asm.drive.layout
    b = load.bearing("MF63")
    for run, idl in zip(lay.runouts, lay.idlers):
        assert idl.bearing == b
        c, z = np.array(idl.centre), np.array(idl.z_dir)
        u, h = np.array(run.direction_in), np.array(run.direction_out)
        b0, b1 = np.array(run.bend_start), np.array(run.bend_end)
        # straight in from the palm's bore along -flexor_entry, tangent to the idler...
        assert np.linalg.norm(np.cross(b0 - np.array(run.foot), u)) < 1e-9
        assert (b0 - c) @ u == pytest.approx(0.0, abs=1e-9)
        # ...round it at outer ring radius + half the line, in its mid-plane, across the pin...
        for p in run.arc_points():
            v = np.asarray(p) - c
            assert v @ z == pytest.approx(0.0, abs=1e-9)
            assert np.linalg.norm(v) == pytest.approx(b.od_mm / 2 + design.fabrication.tendon_diameter_mm / 2)
        assert u @ z == pytest.approx(0.0, abs=1e-12) and h @ z == pytest.approx(0.0, abs=1e-12)
        # ...and out tangent to the idler, horizontal, to its drum
        assert (b1 - c) @ h == pytest.approx(0.0, abs=1e-9) and h[1] == 0.0
        assert np.linalg.norm(np.array(run.tangent) - b1) > 1.5
        assert idl.line_radius_mm >= design.fabrication.min_bend_radius_mm
        # the flange stands above the line's top
        assert (b.flange_od_mm - b.od_mm) / 2 >= design.fabrication.tendon_diameter_mm


def test_idler_seat_fits_the_catalog_bearing_and_pin(velo):
    design, asm = velo
    fab = design.fabrication
    for idl in asm.drive.layout.idlers:
        b, pin = idl.bearing, idl.pin
        assert pin.diameter_mm == b.bore_mm == 3.0
        # slot: two bearings plus the running clearance each side; cheeks flush with the pin's ends,
        # each holding at least one pin diameter
        assert 2 * idl.gap_half_mm == pytest.approx(2 * b.width_mm + 2 * fab.running_clearance_mm)
        assert 2 * (idl.gap_half_mm + idl.cheek_mm) == pytest.approx(pin.length_mm)
        assert idl.cheek_mm >= pin.diameter_mm
        # measured on the bracket: the pin hole's flats are the press fit; the turning rings clear
        # the cheeks, the spacer bosses bear on the inner ring only
        m = idl.to_palm()
        inside = f.zcyl(0, 0, (pin.diameter_mm + fab.press_clearance_mm) / 2 - 0.01, idl.gap_half_mm + 0.01,
                        idl.gap_half_mm + idl.cheek_mm - 0.01).transform(m)
        assert (inside ^ asm.drive.bracket).volume() < 1e-6
        cheek = f.zcyl(0, 0, pin.diameter_mm / 2 + 0.6, idl.gap_half_mm + 0.01,
                       idl.gap_half_mm + idl.cheek_mm - 0.01).transform(m)
        assert (cheek ^ asm.drive.bracket).volume() > 1.0  # material round the hole
        assert idl.boss_d_mm / 2 < b.od_mm / 2 - (b.od_mm - b.bore_mm) / 4  # inside the inner half of the section
        assert (bearings_solid(idl, turning_only=True) ^ asm.drive.bracket).volume() < 1e-6
        assert (bearings_solid(idl) ^ asm.drive.bracket).volume() < 1e-6
        assert (pin_solid(idl) ^ asm.drive.bracket).volume() < 1e-6


def test_drive_check_covers_the_idlers(velo):
    design, asm = velo
    palm = next(p.solid for p in asm.printed if p.name == "palm")
    out = check_drive(design, asm.drive, palm)
    assert [i["finger"] for i in out["idlers"]] == ["right", "left"]
    for rec in out["idlers"]:
        assert rec["bearing"] == "MF63" and rec["wrap_deg"] == pytest.approx(90.0)
        assert rec["tension_factor"] == pytest.approx(IDLER_FACTOR, abs=1e-6)
        assert rec["turning_overlap_mm3"] < 1e-3 and rec["seat_overlap_mm3"] < 1e-3
    # a burr in the slot against a bearing's outer ring is caught
    idl = asm.drive.layout.idlers[0]
    c, x = np.array(idl.centre), np.array(idl.x_dir)
    burr = f.rod(c - x * 2.5 + np.array(idl.z_dir) * 1.0, c - x * 2.5 + np.array(idl.z_dir) * 2.0, 0.4)
    with pytest.raises(StageError, match="right idler \\(MF63\\)"):
        check_drive(design, _drive_with(asm.drive, burr), palm)


def test_idler_bearing_rule_and_bad_id():
    # smallest flanged row whose flange rises a line diameter: MF63 (0.6 mm lip) for the 0.5 mm line,
    # F684 (0.65 mm) for a 0.62 mm line, nothing for a 0.7 mm line
    assert select_idler_bearing(line_diameter_mm=0.5, min_bend_radius_mm=2.0).part_id == "MF63"
    assert select_idler_bearing(line_diameter_mm=0.62, min_bend_radius_mm=2.0).part_id == "F684"
    assert select_idler_bearing(line_diameter_mm=0.5, min_bend_radius_mm=3.3).part_id == "MF74"
    with pytest.raises(CadgenError, match="no flanged catalog bearing"):
        select_idler_bearing(line_diameter_mm=0.7, min_bend_radius_mm=2.0)
    with pytest.raises(CadgenError, match="idler bearing MR63: no flange"):
        select_idler_bearing(line_diameter_mm=0.5, min_bend_radius_mm=2.0, part="MR63")
    with pytest.raises(CadgenError, match="actuator.idler_bearing = 'MR63'"):
        actuator_requirements(_with(load_design(VELO), "actuator", idler_bearing="MR63"), 2.0)
    assert idler_tension_factor(bore_mm=3.0, line_radius_mm=3.25, wrap_rad=math.pi / 2) == pytest.approx(IDLER_FACTOR)


def test_drive_for_flexor_feet_near_the_palm_centre_passes_its_check():
    # make gripper's design at --budget-s 2 (the golden run): both flexors leave the palm 3 mm
    # apart across it, so each idler stands in the other line's way unless the farther line takes
    # the lower drum, the bars stand behind their idlers and the drums are an idler pitch apart
    design = load_design(ROOT / "tests" / "data" / "drive-centred-feet.toml")
    asm = assemble(design)
    right, left = asm.drive.layout.runouts
    assert abs(right.foot[0] - left.foot[0]) < 4.0
    assert (right.drum, left.drum) == ("upper", "lower")
    (_, l1), (u0, _) = asm.drive.parts.spool_layout.drum_z_mm
    upper, lower = asm.drive.layout.idlers
    assert upper.centre[1] - lower.centre[1] == pytest.approx(idler_pitch_mm(design))
    palm = next(p.solid for p in asm.printed if p.name == "palm")
    out = check_drive(design, asm.drive, palm)
    assert all(i["turning_overlap_mm3"] < 1e-3 for i in out["idlers"])
    assert all(fl["line_overlap_mm3"] < 1e-3 for fl in out["flexors"])
    assert len(asm.drive.bracket.decompose()) == 1
