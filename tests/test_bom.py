"""BOM lines from placed parts, the written files, and the actuator requirements."""

from __future__ import annotations

import csv
import json
import math
import re
from collections import namedtuple
from pathlib import Path

import manifold3d
import numpy as np
import pytest
from click.testing import CliRunner

from cadgen.bom.lines import bom_document, bom_lines
from cadgen.bom.write import write_bom
from cadgen.catalog.prices import load_prices
from cadgen.cli import cli
from cadgen.errors import CadgenError
from cadgen.design import load_design
from cadgen.kinetics.actuator import actuator_requirements
from cadgen.kinetics.cost import design_lengths
from cadgen.kinetics.finger import pose_set
from cadgen.kinetics.torques import joint_torques
from cadgen.parts import assemble, chosen_parts

ROOT = Path(__file__).resolve().parents[1]
VELO = ROOT / "templates" / "velo-paper.toml"
EXPECTED = ROOT / "tests" / "data" / "velo-paper.bom.json"

# The shapes of cadgen.geometry.assembly's records, for unit tests of the line logic alone.
Printed = namedtuple("Printed", "name quantity solid note")
Vit = namedtuple("Vit", "kind part_id quantity note length_mm")
Asm = namedtuple("Asm", "printed vitamins chosen")


def _toy_assembly(design):
    cube = manifold3d.Manifold.cube([10.0, 10.0, 10.0])  # 1 cm3
    return Asm(printed=(Printed("palm", 1, cube, "one"), Printed("proximal_link", 2, cube, "two fingers")),
               vitamins=(Vit("bearing", "MR63", 2, "proximal joints", None),
                         Vit("bearing", "MR63", 2, "proximal joints", None),
                         Vit("tendon", "UHMWPE-PE1.5", 1, "flexor", 123.44),
                         Vit("torsion_spring", "T10100", 2, "proximal joint", None)),
               chosen=chosen_parts(design))


def test_lines_come_from_the_placed_parts_and_merge_duplicates():
    design = load_design(VELO)
    lines = bom_lines(design, _toy_assembly(design))
    assert [ln["part_id"] for ln in lines] == ["palm", "proximal_link", "MR63", "T10100", "UHMWPE-PE1.5"]
    palm, prox, bearing, spring, tendon = lines
    # 1 cm3 of PLA at 1.24 g/cm3; two proximal links weigh twice that
    assert palm["volume_cm3"] == pytest.approx(1.0) and palm["mass_g"] == pytest.approx(1.24)
    assert prox["mass_g"] == pytest.approx(2.48)
    assert bearing["quantity"] == 4 and bearing["source"].startswith("catalog bearings.csv row MR63")
    assert bearing["unit_cost_usd"] is None and bearing["total_cost_usd"] is None  # no price known
    assert tendon["length_mm"] == 123.4
    # proximal pretension 4.5 rad = 257.8 deg from free, free legs 90 deg apart: wound further in
    # the winding direction, the second leg lies (90 + 257.8) mod 360 = 347.8 deg past the first
    assert spring["setting"].startswith("proximal joint: legs wound 257.8 deg from free")
    assert f"second leg lies {(90 + math.degrees(4.5)) % 360:.1f} deg past the first" in spring["setting"]
    assert [ln["item"] for ln in lines] == [1, 2, 3, 4, 5]


def test_unknown_vitamin_is_refused():
    design = load_design(VELO)
    bad = Asm(printed=(), vitamins=(Vit("magnet", "X", 1, "", None),), chosen=chosen_parts(design))
    with pytest.raises(ValueError, match="unknown vitamin kind 'magnet'"):
        bom_lines(design, bad)


def test_written_files_agree_and_are_deterministic(tmp_path):
    design = load_design(VELO)
    doc = bom_document(design, _toy_assembly(design))
    write_bom(doc, tmp_path / "a")
    write_bom(bom_document(design, _toy_assembly(design)), tmp_path / "b")
    for name in ("bom.json", "bom.csv", "bom.md"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    rows = list(csv.DictReader((tmp_path / "a" / "bom.csv").open()))
    assert [r["part_id"] for r in rows] == [ln["part_id"] for ln in doc["lines"]]
    assert rows[2]["unit_cost_usd"] == ""  # blank where no price is known
    assert json.loads((tmp_path / "a" / "bom.json").read_text())["totals"]["printed_mass_g"] == pytest.approx(3.72)
    assert "## Actuator requirements" in (tmp_path / "a" / "bom.md").read_text()
    assert not list((tmp_path / "a").glob("*.tmp"))


def test_actuator_travel_is_the_flexor_shortening():
    design = load_design(VELO)
    act = actuator_requirements(design, 10.0)
    ps = pose_set(design.model)
    th1 = np.array([ps.open_theta1, ps.theta1[ps.n_fingertip - 1]])
    th2 = np.array([ps.open_theta2, ps.theta2[ps.n_fingertip - 1]])
    t = joint_torques(np.array(design.kinetic_vector()), design_lengths(design), th1, th2, mu=0.0,
                      entry=design.model.flexor_entry, open_theta=(ps.open_theta1, ps.open_theta2))
    assert act["travel_to_parallel_closed_mm"] == pytest.approx(t.flexor_length[0, 0] - t.flexor_length[0, 1])
    assert act["travel_max_mm"] >= act["travel_to_parallel_closed_mm"] > 0


def test_actuator_force_balances_the_grip():
    design = load_design(VELO)
    a10, a20 = actuator_requirements(design, 10.0), actuator_requirements(design, 20.0)
    ps = pose_set(design.model)
    L1, L2 = design.dimensions.proximal_length_mm, design.dimensions.distal_length_mm
    t = joint_torques(np.array(design.kinetic_vector()), design_lengths(design), ps.theta1, ps.theta2,
                      mu=0.0, entry=design.model.flexor_entry, open_theta=(ps.open_theta1, ps.open_theta2))
    for k, pose in enumerate(a10["fingertip_poses"]):
        f, lam = pose["holding_tendon_n"], pose["holding_constraint_nmm"]
        if f is None:
            continue
        c = np.array([L1 * np.cos(ps.theta2[k]) + L2 / 2, L2 / 2])
        tau = f * np.array([t.free1[0, k], t.free2[0, k]]) + np.array([t.passive1[0, k], t.passive2[0, k]])
        # flexor + springs + constraint reaction balance the contact's extending moments
        assert tau + lam - 10.0 * c == pytest.approx([0.0, 0.0], abs=1e-9)
    # the tendon force is affine in the grip force (springs are a constant offset)
    a5 = actuator_requirements(design, 5.0)
    f5, f10, f20 = (a["fingertip_poses"][0]["holding_tendon_n"] for a in (a5, a10, a20))
    assert f20 - f10 == pytest.approx(2 * (f10 - f5))
    assert f5 < f10 < f20


def test_velo_paper_bom_matches_the_reviewed_file(tmp_path):
    design = load_design(VELO)
    doc = bom_document(design, assemble(design))
    write_bom(doc, tmp_path)
    got = json.loads((tmp_path / "bom.json").read_text())
    assert got == json.loads(EXPECTED.read_text())


# ---- prices --------------------------------------------------------------------------------------


def _prices(tmp_path, text: str) -> Path:
    path = tmp_path / "prices.csv"
    path.write_text(text)
    return path


def test_no_known_price_is_said_and_not_summed_to_zero(tmp_path):
    design = load_design(VELO)
    doc = bom_document(design, _toy_assembly(design))
    t = doc["totals"]
    assert t["known_cost_usd"] is None and t["priced_lines"] == 0 and t["lines_without_price"] == 3
    write_bom(doc, tmp_path)
    md = (tmp_path / "bom.md").read_text()
    assert "no prices are known for any of the 3 bought lines" in md and "0.0 USD" not in md


def test_a_user_price_file_is_summed_per_unit_and_per_metre(tmp_path):
    design = load_design(VELO)
    prices = load_prices(_prices(tmp_path, "part_id,price_usd,per,source\nMR63,1.25,each,shop A\n"
                                           "UHMWPE-PE1.5,0.20,m,100 m spool\n"))
    doc = bom_document(design, _toy_assembly(design), prices=prices)
    by_id = {ln["part_id"]: ln for ln in doc["lines"]}
    assert by_id["MR63"]["unit_cost_usd"] == 1.25 and by_id["MR63"]["total_cost_usd"] == 5.0  # 4 bearings
    assert by_id["MR63"]["price_source"] == "prices.csv: shop A"
    assert by_id["UHMWPE-PE1.5"]["unit_cost_usd"] == pytest.approx(round(0.20 * 0.12344, 2))
    assert by_id["T10100"]["unit_cost_usd"] is None and by_id["T10100"]["price_source"] == ""
    t = doc["totals"]
    assert t["known_cost_usd"] == pytest.approx(5.0 + round(0.20 * 0.12344, 2))
    assert t["priced_lines"] == 2 and t["lines_without_price"] == 1
    assert t["prices_file"]["name"] == "prices.csv" and len(t["prices_file"]["sha256"]) == 64
    write_bom(doc, tmp_path / "out")
    md = (tmp_path / "out" / "bom.md").read_text()
    assert f"known cost: {t['known_cost_usd']:.2f} USD for 2 priced lines; 1 bought lines have no price" in md


@pytest.mark.parametrize("text, message", [
    ("part,price\nMR63,1\n", "needs the columns part_id and price_usd"),
    ("part_id,price_usd\nMR63,cheap\n", "prices.csv line 2: price_usd = 'cheap': must be a number >= 0"),
    ("part_id,price_usd\nMR63,-1\n", "price_usd = '-1'"),
    ("part_id,price_usd,per\nMR63,1,box\n", "per = 'box': must be 'each' or 'm'"),
    ("part_id,price_usd\nMR63,1\nMR63,2\n", "line 3: part_id = 'MR63' appears twice"),
    ("", "empty"),
])
def test_a_bad_price_file_is_one_clear_error(tmp_path, text, message):
    with pytest.raises(CadgenError, match=re.escape(message)):
        load_prices(_prices(tmp_path, text))


def test_a_tendon_priced_per_piece_is_refused(tmp_path):
    design = load_design(VELO)
    prices = load_prices(_prices(tmp_path, "part_id,price_usd\nUHMWPE-PE1.5,3\n"))
    with pytest.raises(CadgenError, match="a tendon needs per = m"):
        bom_document(design, _toy_assembly(design), prices=prices)


def test_cli_bom_takes_a_price_file_and_refuses_a_missing_one(tmp_path):
    runner = CliRunner()
    bad = runner.invoke(cli, ["bom", str(VELO), "--out", str(tmp_path / "b"), "--prices", str(tmp_path / "no.csv")])
    assert bad.exit_code == 2 and "--prices" in bad.output and "cannot read" in bad.output
    assert not (tmp_path / "b").exists()
    path = _prices(tmp_path, "part_id,price_usd\nMR63,1.5\n")
    ok = runner.invoke(cli, ["bom", str(VELO), "--out", str(tmp_path / "b"), "--prices", str(path)])
    assert ok.exit_code == 0, ok.output
    doc = json.loads((tmp_path / "b" / "bom.json").read_text())
    bearings = [ln for ln in doc["lines"] if ln["part_id"] == "MR63"]
    assert bearings and doc["totals"]["priced_lines"] == len(bearings)
    assert doc["totals"]["known_cost_usd"] == pytest.approx(1.5 * sum(ln["quantity"] for ln in bearings))
