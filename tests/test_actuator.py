"""Actuator catalog and selection: datasheet rows, hand-computed torques, rotation, bad input."""

from __future__ import annotations

import csv
import dataclasses
import math
import shutil

import numpy as np
import pytest

from cadgen.catalog import actuators as cat
from cadgen.catalog.actuator_select import ROTATION_MARGIN, select_actuator, spool_radius_limit_mm, spool_rotation_rad
from cadgen.catalog.load import CatalogError
from cadgen.design import design_from_dict, load_design
from cadgen.errors import CadgenError, DesignError
from cadgen.report.actuator import rotation_sentence


def test_rows_carry_the_datasheet_figures_and_a_source():
    rows = {a.part_id: a for a in cat.actuators()}
    assert set(rows) >= {"XL330-M288-T", "XL430-W250-T", "XM430-W350-T", "MG996R"}
    # ROBOTIS e-manual: stall N.m at V, no-load rev/min, mass g (checked by hand against the page)
    for pid, (v, stall, rpm, g) in {"XL330-M288-T": (5.0, 520, 103, 18), "XL430-W250-T": (11.1, 1400, 57, 57.2),
                                    "XM430-W350-T": (12.0, 4100, 46, 82), "XM540-W270-T": (12.0, 10600, 30, 165)}.items():
        a = rows[pid]
        assert (a.voltage_v, a.stall_torque_nmm, a.no_load_speed_rpm, a.mass_g) == (v, stall, rpm, g)
        assert a.multi_turn and a.rotation_range_deg == 360
    # TowerPro: 9.4 kgf.cm at 4.8 V
    assert rows["MG996R"].stall_torque_nmm == pytest.approx(9.4 * 9.80665 * 10, abs=0.05)
    for a in rows.values():
        assert a.source and a.rated_torque_nmm is None  # no row publishes a continuous torque
        assert a.rated_torque_used_nmm == pytest.approx(cat.RATED_FRACTION_OF_STALL * a.stall_torque_nmm)
    assert rows["XL430-W250-T"].buildable and not rows["XM430-W350-T"].buildable


def test_mount_holes_lie_on_the_case_face():
    for a in cat.actuators():
        if a.mount_holes_mm:
            (x0, x1), (y0, y1), _ = a.body_box_mm()
            assert all(x0 < x < x1 and y0 < y < y1 for x, y in a.mount_holes_mm)


def test_unknown_id_names_the_nearest_valid_ids_in_one_line():
    with pytest.raises(CatalogError) as exc:
        cat.actuator("XL430-W250")
    msg = str(exc.value)
    assert "\n" not in msg and "'XL430-W250'" in msg
    assert msg.index("XL430-W250-T") < msg.index("(")  # the nearest id comes first


@pytest.mark.parametrize("column, value, expect", [
    ("stall_torque_nmm", "-3", "stall_torque_nmm = '-3': must be a number > 0"),
    ("kind", "robot", "kind = 'robot': must be one of"),
    ("rated_torque_nmm", "99999", "rated_torque_nmm = 99999: must not exceed stall_torque_nmm"),
    ("mount_holes_mm", "-8:11;90:11", "every hole must lie on the case face"),
    ("mount_holes_mm", "-8;11", "must be hole centres written x:y"),
    ("horn_holes", "2.5", "horn_holes = '2.5': must be a whole number"),
])
def test_malformed_rows_are_named_by_file_line_and_column(tmp_path, column, value, expect):
    shutil.copy(cat.CATALOG_DIR / cat.FILE_NAME, tmp_path / cat.FILE_NAME)
    path = tmp_path / cat.FILE_NAME
    rows = list(csv.reader(path.read_text().splitlines()))
    header = rows[0]
    rows[2][header.index(column)] = value  # the XL430 row, line 3
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    with pytest.raises(CatalogError) as exc:
        cat.actuators(tmp_path)
    assert f"{path}:3:" in str(exc.value) and expect in str(exc.value)


# --------------------------------------------------------------------------------------------
# Selection by hand-computed torques


def _fake(base: cat.Actuator, part_id: str, **changes) -> cat.Actuator:
    return dataclasses.replace(base, part_id=part_id, **changes)


@pytest.fixture()
def xl430():
    return cat.actuator("XL430-W250-T")


def test_just_above_the_safety_factor_passes_and_just_below_fails(xl430):
    # 1.5 x 100 N x 4 mm = 600 N.mm needed
    above = _fake(xl430, "ABOVE", rated_torque_nmm=601.0, stall_torque_nmm=3000.0, mass_g=90.0)
    below = _fake(xl430, "BELOW", rated_torque_nmm=599.0, stall_torque_nmm=3000.0, mass_g=10.0)
    choice = select_actuator(spool_force_n=100.0, travel_mm=10.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5,
                             catalog=(below, above))
    assert choice.actuator.part_id == "ABOVE"  # heavier, but the lighter one is too weak
    assert choice.spool_radius_mm == 4.0
    assert choice.torque_needed_nmm == pytest.approx(600.0)
    assert choice.load_torque_max_nmm == pytest.approx(400.0)
    # 10 mm at 4 mm radius = 2.5 rad; at 57 rev/min (5.969 rad/s) that takes 0.4188 s
    assert choice.close_time_s == pytest.approx(2.5 / (57 * 2 * math.pi / 60))
    assert choice.spool_force_at_rated_n == pytest.approx(601.0 / 4.0)
    assert choice.spool_force_at_stall_n == pytest.approx(3000.0 / 4.0)
    assert choice.to_dict()["close_time_s"] == pytest.approx(0.41882, rel=1e-4)
    (rej,) = choice.rejected
    assert rej.part_id == "BELOW"
    assert "needs 600 N·mm (1.5 x 100.0 N x 4.00 mm), has 599 N·mm" in rej.reason
    with pytest.raises(CadgenError) as exc:
        select_actuator(spool_force_n=100.0, travel_mm=10.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5,
                        part="BELOW", catalog=(below, above))
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("actuator BELOW: too weak: needs 600 N·mm") and "has 599 N·mm" in msg
    assert exc.value.exit_code == 2


def test_derated_stall_torque_is_what_selection_compares(xl430):
    # no published rated torque: 0.20 x stall. 1.5 x 50 N x 4 mm = 300 N.mm
    ok = _fake(xl430, "OK", stall_torque_nmm=1510.0)     # 302 N.mm
    weak = _fake(xl430, "WEAK", stall_torque_nmm=1490.0)  # 298 N.mm
    choice = select_actuator(spool_force_n=50.0, travel_mm=10.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5,
                             catalog=(weak, ok))
    assert choice.actuator.part_id == "OK" and choice.rated_torque_nmm == pytest.approx(302.0)
    assert "has 298 N·mm (0.2 x stall 1490 N·mm)" in choice.rejected[0].reason


def test_the_largest_force_over_the_stroke_sizes_the_motor(xl430):
    stroke = np.array([10.0, 25.0, 40.0, 32.0])
    a = select_actuator(spool_force_n=stroke, travel_mm=12.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5,
                        catalog=(xl430,))
    b = select_actuator(spool_force_n=40.0, travel_mm=12.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5,
                        catalog=(xl430,))
    assert a.torque_needed_nmm == b.torque_needed_nmm == pytest.approx(1.5 * 40.0 * 4.0)


def test_rotation_range_sets_the_smallest_spool_radius(xl430):
    # a 180 deg servo and 20 mm of travel: r >= 20 x 1.2 / pi = 7.639 mm, then 150 deg of rotation
    servo = _fake(xl430, "HALF", multi_turn=False, rotation_range_deg=180.0, horn_pcd_mm=None,
                  horn_holes=None, horn_thread="", rated_torque_nmm=5000.0)
    choice = select_actuator(spool_force_n=10.0, travel_mm=20.0, spool_radius_min_mm=4.0, spool_radius_max_mm=15.0,
                             catalog=(servo,), require_geometry=False)
    assert choice.spool_radius_mm == pytest.approx(20.0 * (1 + ROTATION_MARGIN) / math.pi)
    assert choice.rotation_needed_deg == pytest.approx(180.0 / (1 + ROTATION_MARGIN))
    assert choice.rotation_with_margin_deg == pytest.approx(180.0)
    with pytest.raises(CadgenError) as exc:
        select_actuator(spool_force_n=10.0, travel_mm=20.0, spool_radius_min_mm=4.0, spool_radius_max_mm=7.0,
                        part="HALF", catalog=(servo,), require_geometry=False)
    assert "needs a spool radius >= 7.64 mm" in str(exc.value) and "spool_radius_max_mm = 7" in str(exc.value)


def test_spool_rotation_is_travel_over_radius():
    assert spool_rotation_rad(travel_mm=15.98, spool_radius_mm=4.0) == pytest.approx(15.98 / 4.0)
    assert math.degrees(spool_rotation_rad(travel_mm=2 * math.pi * 5.0, spool_radius_mm=5.0)) == pytest.approx(360.0)


def test_spool_radius_stays_inside_the_horn_screw_heads(xl430):
    # XL430 horn: M2 on PCD 16; ISO 4762 M2 head 3.8: 8 - 1.9 - 0.3 - 1.0 (lip) - 0.25 (half line) = 4.55
    assert spool_radius_limit_mm(xl430, line_diameter_mm=0.5, clearance_mm=0.3) == pytest.approx(4.55)
    with pytest.raises(CadgenError, match="does not fit inside the horn screws"):
        select_actuator(spool_force_n=10.0, travel_mm=10.0, spool_radius_min_mm=5.0, spool_radius_max_mm=8.0,
                        part="XL430-W250-T")


def test_lightest_then_cheapest(xl430):
    a = _fake(xl430, "A", mass_g=50.0, rated_torque_nmm=1000.0)
    b = _fake(xl430, "B", mass_g=40.0, rated_torque_nmm=1000.0)
    kw = dict(spool_force_n=10.0, travel_mm=10.0, spool_radius_min_mm=4.0, spool_radius_max_mm=4.5)
    chosen = select_actuator(catalog=(a, b), **kw)
    assert chosen.actuator.part_id == "B" and chosen.criterion == "mass"
    assert chosen.rejected[0].reason == "passes, but heavier than B"
    priced = select_actuator(catalog=(_fake(a, "A", price_usd=20.0), _fake(b, "B", price_usd=30.0)), **kw)
    assert priced.actuator.part_id == "A" and priced.criterion == "price"


def test_unbuildable_rows_are_rejected_with_the_missing_columns():
    choice = select_actuator(spool_force_n=20.0, travel_mm=16.0, spool_radius_min_mm=4.0, spool_radius_max_mm=15.0)
    reasons = {r.part_id: r.reason for r in choice.rejected}
    assert choice.actuator.part_id == "XL430-W250-T"
    assert "mount_holes_mm" in reasons["XM430-W350-T"] and "horn_pcd_mm" in reasons["MG996R"]
    assert len(reasons) == len(cat.actuators()) - 1


@pytest.mark.parametrize("kwargs, expect", [
    (dict(spool_force_n=-1.0), "spool force"),
    (dict(spool_force_n=[float("nan")]), "spool force"),
    (dict(travel_mm=0.0), "travel = 0 mm"),
    (dict(spool_radius_min_mm=6.0, spool_radius_max_mm=5.0), "spool radius bounds = [6, 5] mm"),
    (dict(safety_factor=0.5), "safety_factor = 0.5"),
    (dict(part="XM430"), "unknown actuator id 'XM430'; nearest valid ids: XM430-W350-T"),
])
def test_bad_selection_input_is_one_line(kwargs, expect):
    args = dict(spool_force_n=20.0, travel_mm=16.0, spool_radius_min_mm=4.0, spool_radius_max_mm=15.0)
    args.update(kwargs)
    with pytest.raises(CadgenError) as exc:
        select_actuator(**args)
    assert expect in str(exc.value) and "\n" not in str(exc.value)


def test_velo_paper_requirement_is_refused_with_torque_needed_against_available():
    # 149 N at the spool (velo-paper at 10 N grip): the XL430 at its smallest spool radius has
    # 280 N.mm against 1.5 x 149 x 4 = 894 N.mm
    with pytest.raises(CadgenError) as exc:
        select_actuator(spool_force_n=149.2, travel_mm=15.98, spool_radius_min_mm=4.0, spool_radius_max_mm=15.0,
                        part="XL430-W250-T")
    assert str(exc.value) == ("actuator XL430-W250-T: too weak: needs 895 N·mm (1.5 x 149.2 N x 4.00 mm),"
                              " has 280 N·mm (0.2 x stall 1400 N·mm) at 11.1 V")


# --------------------------------------------------------------------------------------------
# The [actuator] template section


def test_actuator_section_defaults_and_round_trip(tmp_path):
    d = load_design("templates/default.toml")
    a = d.actuator
    assert (a.part, a.safety_factor, a.spool_radius_min_mm, a.spool_radius_max_mm, a.robot_flange) == \
        ("auto", 1.5, 4.0, 15.0, "ISO9409-1-50-4-M6")
    text = d.to_toml()
    assert '[actuator]\npart = "auto"\nsafety_factor = 1.5\n' in text
    path = tmp_path / "t.toml"
    path.write_text(text.replace('part = "auto"', 'part = "XL430-W250-T"'))
    assert load_design(path).actuator.part == "XL430-W250-T"


@pytest.mark.parametrize("key, value, expect", [
    ("safety_factor", 0.5, "actuator.safety_factor = 0.5: must be between 1 and 10"),
    ("part", " ", "actuator.part = ' ': must be a non-empty string"),
    ("spool_radius_min_mm", 20.0, "actuator.spool_radius_min_mm = 20: must be at most actuator.spool_radius_max_mm = 15"),
    ("robot_flange", "ISO9409-1-63-6-M6", "actuator.robot_flange = 'ISO9409-1-63-6-M6': must be one of"),
    ("torque", 3.0, "actuator.torque = 3: unknown key"),
])
def test_bad_actuator_section_is_one_line(key, value, expect):
    tables = load_design("templates/default.toml").to_dict()
    tables["actuator"][key] = value
    with pytest.raises(DesignError) as exc:
        design_from_dict(tables, "bad.toml")
    assert str(exc.value).startswith("bad.toml: ") and expect in str(exc.value) and "\n" not in str(exc.value)


def test_rotation_sentence_asks_for_the_multi_turn_mode_only_when_one_range_is_too_short():
    base = {"rotation_needed_deg": 331.4, "rotation_range_deg": 360.0, "multi_turn": True}
    # 331.4 deg x 1.2 = 397.7 deg: more than one 360 deg range, and the servo has a multi-turn mode
    long = rotation_sentence({**base, "rotation_with_margin_deg": 397.7})
    assert "set the servo to its multi-turn (extended position) mode" in long
    assert long.startswith("331.4° of spool rotation (397.7° with the margin) of its 360° range")
    # within one range: the mode is mentioned as available, no instruction
    short = rotation_sentence({**base, "rotation_needed_deg": 216.8, "rotation_with_margin_deg": 260.2})
    assert "which a multi-turn mode extends" in short and "set the servo" not in short
    # no multi-turn mode: neither (the selection refuses such a motor for a too-long stroke)
    plain = rotation_sentence({**base, "multi_turn": False, "rotation_with_margin_deg": 260.2})
    assert "multi-turn" not in plain
