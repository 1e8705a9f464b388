"""Snapping: chosen rates are fixed, ids recorded, pretensions kept within what the parts admit."""

from __future__ import annotations

from pathlib import Path

import pytest

from cadgen.catalog import load
from cadgen.design import load_design
from cadgen.errors import CadgenError
from cadgen.kinetics.travel import joint_travel_rad
from cadgen.parts import chosen_parts
from cadgen.parts.snap import snap_bounds, snap_design

VELO = Path(__file__).resolve().parents[1] / "templates" / "velo-paper.toml"


def test_velo_paper_springs_hold_table_ii_pretension_in_the_widened_knuckle():
    # 7 mm coil room (the template) and 11.5 mm body room: the 0.7 mm wire, 12-coil spring holds
    # 4.5 rad + 80 deg of travel at 9.54 N·mm/rad, 96 % of Table II's 9.9 x 4.5 N·mm
    design = load_design(VELO)
    chosen = chosen_parts(design, strict=True)
    assert chosen.proximal_spring.part_id == "CT-W0.70-OD7.0-N12"
    k, pre = chosen.proximal_spring.rate_nmm_per_rad, design.springs.pretension1_rad
    assert k * pre / (9.9 * 4.5) >= 0.90


def test_a_short_spring_room_cannot_hold_the_pretension():
    design = load_design(VELO)
    short = design.replace(fabrication=type(design.fabrication)(spring_od_room_mm=7.0, spring_body_room_mm=3.0))
    with pytest.raises(CadgenError, match="torsion spring: no catalog part fits rate 9.9"):
        chosen_parts(short, strict=True)
    relaxed = chosen_parts(short)
    assert "admits a pretension of at most" in relaxed.selections["proximal_spring"].warning


def test_snap_fixes_rates_records_ids_and_respects_the_parts():
    design = load_design(VELO)
    result = snap_design(design, max_evals=4800, seed=3)  # an evaluation count: the same result on any machine
    after, chosen = result.after, result.chosen
    assert after.springs.k1_nmm_per_rad == chosen.proximal_spring.rate_nmm_per_rad
    assert after.springs.k2_nmm_per_rad == chosen.distal_spring.rate_nmm_per_rad
    assert after.springs.extensor_rate_n_per_mm == chosen.extensor_spring.rate_n_per_mm
    assert after.parts.proximal_spring == chosen.proximal_spring.part_id
    assert load.extension_spring(after.parts.extensor_spring) == chosen.extensor_spring
    bounds = snap_bounds(design, chosen)
    assert bounds["pretension1"][0] <= after.springs.pretension1_rad <= bounds["pretension1"][1]
    assert bounds["pretension2"][0] <= after.springs.pretension2_rad <= bounds["pretension2"][1]
    assert bounds["dl"][0] <= after.springs.extensor_pretension_mm <= bounds["dl"][1]
    assert result.S_after <= result.report["S_snapped"] + 1e-12
    # the snapped design's own ids now select exactly these parts, strictly
    # (the line is chosen again for the snapped design, whose squeezing tension changed)
    again = chosen_parts(after, strict=True)
    assert {k: v for k, v in again.ids().items() if k != "tendon"} == \
        {k: v for k, v in chosen.ids().items() if k != "tendon"}
    assert again.ids()["tendon"] == after.parts.tendon_line
    assert all(v is None for v in again.selections.values())  # taken from design.parts, not selected
    travel1, _ = joint_travel_rad(after)
    assert after.springs.pretension1_rad + travel1 <= chosen.proximal_spring.max_deflection_rad
