"""The report tells the truth: every quoted figure matches design.json, the HTML is valid, every
link and image resolves, no image appears twice, and (where Chromium is installed) the 3D view
renders and turns in a real headless browser.

The figures are read back from report.md with patterns and compared with design.json (and the
final design.toml) computed here independently of the report code.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import html5lib
import numpy as np
import pytest
from PIL import Image

from cadgen.design import load_design
from cadgen.pipeline import run_pipeline

from .conftest import BUDGET_S, DEFAULT

#: The files sharing the pipeline fixture run on one pytest-xdist worker (it is computed once).
pytestmark = pytest.mark.xdist_group("first_run")


def _doc(out: Path) -> tuple[str, dict]:
    return (out / "report.md").read_text(), json.loads((out / "design.json").read_text())


def _one(pattern: str, text: str) -> tuple[str, ...]:
    found = re.findall(pattern, text)
    assert found, f"the report does not say: {pattern}"
    return found[0] if isinstance(found[0], tuple) else (found[0],)


def _close(printed: str, value: float, decimals: int) -> None:
    assert abs(float(printed) - value) <= 0.5 * 10 ** -decimals + 1e-9, (printed, value)


def _sig(printed: str, value: float) -> None:
    """A value printed with 4 significant digits."""
    assert printed == f"{value:.4g}", (printed, value)


# ---- every figure ---------------------------------------------------------------------------------


def test_verdict_margins_match_design_json(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    b = doc["snap"]["behaviour_after"]
    rows = {r.split("|")[1].strip(): r for r in md.splitlines() if r.startswith("| ") and "margin" in r}
    names = {"Opens": "opens", "Closes parallel": "closes_parallel", "Releases parallel": "releases_parallel",
             "Envelops": "envelops", "No snap-through": "no_snap"}
    checks, runs = doc["simulation"]["checks"], doc["simulation"]["runs"]
    release = runs["free"]["stroke"]["release_parallel_error_deg"]
    free_snaps = [e for e in runs["free"]["events"] if e["kind"] == "snap" and e["note"].startswith("closing")]
    simulated = {"opens": checks["returns_open"] and checks["opens_under_hold"],
                 "closes_parallel": checks["parallel_ok"],
                 "releases_parallel": release is None or release <= checks["parallel_tol_deg"],
                 "envelops": all(r["outcome"] == "enveloping" for r in runs.values() if r["object"]),
                 "no_snap": not free_snaps}
    jumps = any(e["kind"] == "snap" and e["note"].startswith("closing")
                for r in runs.values() if r["object"] for e in r["events"])
    for check, key in names.items():
        (m,) = _one(r"margin ([+-][\d.]+)", rows[check])
        _close(m, b["behaviour"][key]["margin"], 3)
        ok = b["behaviour"][key]["passed"] and simulated[key]
        status = re.search(r"\*\*([A-Z][^*]*)\*\*", rows[check]).group(1)
        expected = ("FAIL" if not ok else "PASS, with a caution" if key == "no_snap" and jumps else "PASS")
        assert status == expected, (check, status)
    set_runs = doc["simulation"]["set_checks"]["runs"]
    set_row = next(r for r in md.splitlines() if r.startswith("| Envelops the set with the force margin"))
    if not set_runs:
        assert "not run" in set_row
    else:
        set_status = re.search(r"\*\*([A-Z][^*]*)\*\*", set_row).group(1)
        assert set_status == ("PASS" if all(r["envelops"] for r in set_runs) else "FAIL")
    for r in set_runs:
        assert f"{r['name']} at {r['depth_mm']:.1f} mm depth: {r['outcome']}" in set_row
    built = json.loads((out / "build.json").read_text())["constraint"]
    constraint_ok = built["max_parallel_error_deg"] is not None and \
        built["max_parallel_error_deg"] <= checks["parallel_tol_deg"]
    row = next(r for r in md.splitlines() if r.startswith("| Constraint tendon as built"))
    assert re.search(r"\*\*([A-Z][^*]*)\*\*", row).group(1) == ("PASS" if constraint_ok else "FAIL")
    works = (all(b["behaviour"][k]["passed"] and simulated[k] for k in names.values())
             and all(r["envelops"] for r in set_runs) and constraint_ok)

    assert md.count("Verdict: the design works.") == int(works)
    assert md.count("does NOT work") == int(not works)
    (onset,) = _one(r"closing starts at ([\d.]+) N", md)
    _close(onset, b["closing_onset_n"], 2)
    (env,) = _one(r"every blocked pose flexes above ([\d.]+) N", md)
    _close(env, b["envelop_onset_n"], 2)


def test_parallel_stretch_and_what_follows_match_the_simulation(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    sim = doc["simulation"]
    free = sim["runs"]["free"]
    st = free["stroke"]
    err, tol, a, z, t0, t1 = _one(r"free closing stays parallel within ([\d.]+)° \(limit ([\d.]+)°\) from "
                                  r"([\d.]+) to ([\d.]+) N \(θ1 (\d+)° → (\d+)°\)", md)
    _close(err, sim["checks"]["parallel_error_deg"], 2)
    assert float(tol) == sim["checks"]["parallel_tol_deg"]
    _close(a, st["parallel_n"][0], 2)
    _close(z, st["parallel_n"][1], 2)
    _close(t0, st["parallel_theta1_deg"][0], 0)
    _close(t1, st["parallel_theta1_deg"][1], 0)
    # The free stretch is where the parallel error is measured: the whole loading ramp past it is
    # reported, not hidden (straight stop, leaning in, fingertips meeting).
    if st["straight_stop_n"] is not None:
        (f,) = _one(r"at ([\d.]+) N the distal joint reaches its straight stop", md)
        _close(f, st["straight_stop_n"], 2)
    if st["leaning_n"] is not None:
        (f,) = _one(r"from ([\d.]+) N the straight fingers lean inwards", md)
        _close(f, st["leaning_n"], 2)
    if st["fingers_meet_n"] is not None:
        f, lean, top, th1, th2 = _one(r"the fingertips meet at ([\d.]+) N and lean in ([\d.-]+)° at ([\d.]+) N "
                                      r"\(θ1 = ([\d.-]+)°, θ2 = ([\d.-]+)°\)", md)
        _close(f, st["fingers_meet_n"], 2)
        _close(lean, st["lean_at_peak_deg"], 1)
        assert float(top) == free["f_max_n"]
        _close(th1, free["theta_final_deg"][0], 1)
        _close(th2, free["theta_final_deg"][1], 1)


def test_jumps_onto_objects_are_reported_with_their_margin(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    jumps = []
    for run in doc["simulation"]["runs"].values():
        for e in run["events"]:
            if run["object"] and e["kind"] == "snap" and e["note"].startswith("closing"):
                jumps.append((run["object"].split(":")[1], e, run["f_max_n"]))
    printed = re.findall(r"onto the (\d+) mm circle θ2 jumps (\d+)° → (\d+)° at ([\d.]+) N, ([\d.]+) N "
                         r"\(([\d.]+) %\) below f_envel = ([\d.]+) N", md)
    assert len(printed) == len(jumps)
    for (size, e, top), (psize, t_from, t_to, f, margin, pct, ptop) in zip(sorted(jumps, key=lambda j: j[0]),
                                                                             sorted(printed)):
        assert psize == size
        _close(t_from, e["theta_from_deg"][1], 0)
        _close(t_to, e["theta_to_deg"][1], 0)
        _close(f, e["force_n"], 2)
        _close(margin, top - e["force_n"], 2)
        _close(pct, 100 * (top - e["force_n"]) / top, 1)
        assert float(ptop) == top
    row = next(r for r in md.splitlines() if r.startswith("| No snap-through |"))
    if jumps and "**FAIL**" not in row:
        assert "**PASS, with a caution**" in row and "Caution: the distal links jump onto" in md
    if not jumps:
        assert "with a caution" not in md


def test_cost_figures_match_design_json(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    design = load_design(out / "design.toml")
    after = doc["snap"]["cost_after"]
    (s,) = _one(r"S = ([\d.]+) with catalog springs \(template", md)
    _sig(s, after["S"])
    start, kin = _one(r"with catalog springs \(template ([\d.]+); ([\d.]+) after the kinetic search", md)
    _sig(start, doc["kinetics"]["S_start"])
    _sig(kin, doc["kinetics"]["cost"]["S"])
    (n_poses,) = _one(r"torques at (\d+) poses", md)
    assert int(n_poses) == design.model.fingertip_poses + design.model.enveloping_poses
    failing = after["failing"]
    if failing:
        n, total = _one(r"(\d+) of (\d+) terms are ≥ 1", md)
        assert (int(n), int(total)) == (len(failing), after["n_terms"])
        # the failing-terms table of the S section (the as-built section has pose rows too)
        cost_section = md.split("## The paper's metric", 1)[1].split("\n## ", 1)[0]
        table = [line for line in cost_section.splitlines()
                 if re.match(r"\| (fingertip|enveloping) \| [\d.-]+ \|", line)]
        assert [line.split("|")[5].strip() for line in table] == [f"{t['value']:.4g}" for t in failing]
        lo, hi = design.model.close_window
        f = design.model.f_close_n
        wlo, whi = _one(r"closing-force window, [\d.]+–[\d.]+ × f_close = ([\d.]+)–([\d.]+) N", md)
        _close(wlo, lo * f, 2)
        _close(whi, hi * f, 2)
        window = doc["snap"]["closing_window_n"]
        if window:
            a, z = _one(r"every closing term is below 1 only from ([\d.]+) to ([\d.]+) N", md)
            _close(a, window[0], 2)
            _close(z, window[1], 2)


def test_summary_coverage_bom_and_actuator_figures(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    cov = doc["snap"]["coverage"]  # the final design's counts, with its own torques
    a, b, c, d = _one(r"envelops (\d+)/(\d+) objects of the paper's object space and (\d+)/(\d+) household", md)
    assert (int(a), int(b)) == (cov["paper"]["enveloped"], cov["paper"]["total"])
    assert (int(c), int(d)) == (cov["household"]["enveloped"], cov["household"]["total"])
    totals = doc["bom"]["totals"]
    (mass,) = _one(r"Printed mass ([\d.]+) g", md)
    assert float(mass) == totals["printed_mass_g"]
    if totals["known_cost_usd"] is None:
        (n,) = _one(r"no prices are known for any of the (\d+) bought lines", md)
        assert int(n) == totals["lines_without_price"]
        assert "$0" not in md and "0.00 USD" not in md
    act = doc["bom"]["actuator"]
    travel, grip, squeeze, hold, envel, spool, palm, factor, governs = _one(
        r"flexor travels ([\d.]+) mm .*?squeezing ([\d.]+) N per finger \(fabrication.grip_force_n\) needs"
        r" ([\d.]+) N per tendon while pulling in \(([\d.]+) N to hold\); enveloping needs ([\d.]+) N per tendon"
        r" \(model.f_envel_n\)\. One spool drives both flexors, so it must pull ([\d.]+) N at its drums"
        r" \(([\d.]+) N at the palm, times the run-out idlers' factor ([\d.]+)\): the (\w+) requirement", md)
    for printed, key in ((travel, "travel_max_mm"), (grip, "grip_force_n"), (squeeze, "tendon_force_squeezing_n"),
                         (hold, "tendon_force_holding_n"), (envel, "enveloping_tendon_force_n"),
                         (spool, "spool_force_n"), (palm, "spool_force_at_palm_n"), (factor, "runout_factor")):
        _sig(printed, float(act[key]))
    assert governs == act["governs"]
    op = doc["bom"]["actuator_operating_point"]
    part, needed, rated = _one(r"Chosen: \*\*([\w-]+)\*\* .*? it needs ([\d.]+) N·mm .*? of its ([\d.]+) N·mm rated", md)
    assert part == op["part_id"]
    _sig(needed, op["torque_needed_nmm"])
    _sig(rated, op["rated_torque_nmm"])
    (t_close,) = _one(r"time to close at the no-load speed \| ([\d.]+) s", md)
    _sig(t_close, op["close_time_s"])
    (g_rated,) = _one(r"grip per finger held at rated torque / safety factor \| ([\d.]+) N", md)
    _sig(g_rated, op["grip_at_rated_n"])


def test_simulation_table_matches_each_run(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    for label, run in doc["simulation"]["runs"].items():
        row = next(r for r in md.splitlines() if r.startswith(f"| {label} |"))
        cells = [c.strip() for c in row.split("|")[1:-1]]
        assert cells[2].startswith(run["outcome"])
        _close(cells[3], run["parallel_error_deg"], 2)
        st = run["stroke"]["parallel_n"]
        assert cells[4] == ("—" if st is None else f"{st[0]:.2f}–{st[1]:.2f}")
        assert cells[6] == ("yes" if run["returns_open"] else "no")


# ---- valid HTML, links, images ----------------------------------------------------------------------


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs: list[tuple[str, str]] = []
        self.ids: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        for key in ("href", "src"):
            if key in a:
                self.refs.append((tag, a[key]))


def test_report_html_is_valid_html5(first_run):
    out, _r, _l = first_run
    parser = html5lib.HTMLParser(strict=True)
    parser.parse((out / "report.html").read_bytes())  # raises on any parse error
    assert not parser.errors


def test_every_link_and_image_resolves_and_no_image_is_shown_twice(first_run):
    out, _r, _l = first_run
    p = _Refs()
    p.feed((out / "report.html").read_text())
    assert len(set(p.ids)) == len(p.ids), "duplicate ids"
    files = [ref for _tag, ref in p.refs if not ref.startswith("#")]
    anchors = [ref[1:] for _tag, ref in p.refs if ref.startswith("#")]
    assert not [r for r in files if re.match(r"[a-z]+:", r)], "the report must not reach the network"
    missing = [r for r in files if not (out / r).is_file()]
    assert not missing, missing
    assert set(anchors) <= set(p.ids)
    imgs = [ref for tag, ref in p.refs if tag == "img"]
    assert len(imgs) == len(set(imgs)), "an image appears twice"
    md = (out / "report.md").read_text()
    md_refs = re.findall(r"\]\(([^)]+)\)", md)
    assert [r for r in md_refs if not (out / r).is_file()] == []
    md_imgs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(md_imgs) == len(set(md_imgs))
    # Every output a user needs is linked.
    for name in ("design.toml", "design.json", "bom.csv", "bom.md", "bom.json", "plate.3mf", "assembly.stl",
                 "assembly_open.glb", "assembly_closed.glb", "report.md", *[f"stl/{s.name}" for s in
                                                                            (out / "stl").glob("*.stl")]):
        assert name in files, name


def test_the_glbs_are_valid_gltf_of_the_posed_assembly(first_run):
    trimesh = pytest.importorskip("trimesh")
    out, _r, _l = first_run
    bounds = {}
    for pose in ("open", "closed"):
        scene = trimesh.load(out / f"assembly_{pose}.glb", file_type="glb", force="scene")
        names = set(scene.geometry)
        assert {"palm", "right_proximal_link", "left_distal_link"} <= names
        bounds[pose] = scene.bounds
    # Closed fingers stand higher (y, metres) and closer together (x) than open ones.
    assert bounds["closed"][1][1] > bounds["open"][1][1]
    assert bounds["closed"][1][0] < bounds["open"][1][0]
    data = (out / "viewer" / "assembly-data.js").read_text()
    assert data.startswith("// cadgen") and "window.CADGEN_ASSEMBLY = " in data


# ---- a real browser -----------------------------------------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run",
                  "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--virtual-time-budget=10000")


def _chromium(tmp_path: Path, url: str, *args: str) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, url],
                          capture_output=True, text=True, timeout=120, check=True)


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian package 'chromium')")
def test_headless_chromium_renders_and_turns_the_3d_view(first_run, tmp_path):
    out, _r, _l = first_run
    url = (out / "report.html").resolve().as_uri()
    dom = _chromium(tmp_path, url, "--window-size=1280,1000", "--dump-dom").stdout
    assert 'data-viewer="ready"' in dom, re.findall(r'data-viewer="[^"]*"', dom)
    painted = int(re.search(r'data-painted="(\d+)"', dom).group(1))
    pixels = int(re.search(r'data-pixels="(\d+)"', dom).group(1))
    assert painted > 0.02 * pixels, (painted, pixels)  # the gripper covers part of the canvas
    # Screenshots from two directions: the page is the same, the canvas is not.
    shots = []
    for yaw in (0, 90):
        path = tmp_path / f"yaw{yaw}.png"
        _chromium(tmp_path, f"{url}#yaw={yaw}&pitch=15", "--window-size=1280,2400", f"--screenshot={path}")
        shots.append(np.asarray(Image.open(path).convert("RGB"), dtype=int))
    differ = np.any(np.abs(shots[0] - shots[1]) > 24, axis=2)
    assert differ.sum() > 0.01 * differ.size
    ys, xs = np.nonzero(differ)
    # Everything that changed lies in one block (the canvas), not scattered over the page.
    box = (ys.max() - ys.min()) * (xs.max() - xs.min())
    assert box < 0.5 * differ.size


def test_a_price_file_reprices_the_bom_and_report_and_reuses_the_rest(first_run, tmp_path):
    out, _r, _l = first_run
    copy = tmp_path / "gripper"
    shutil.copytree(out, copy)
    bom = json.loads((out / "bom.json").read_text())
    bearing = next(ln for ln in bom["lines"] if ln["kind"] == "bearing")
    prices = tmp_path / "my-prices.csv"
    prices.write_text(f"part_id,price_usd,per,source\n{bearing['part_id']},2.00,each,quote\n")
    records = run_pipeline(DEFAULT, copy, budget_s=BUDGET_S, seed=3, log=lambda _m: None, prices=prices)
    assert {r.name for r in records if not r.reused} == {"bom", "report"}
    doc = json.loads((copy / "bom.json").read_text())
    bearings = [ln for ln in doc["lines"] if ln["part_id"] == bearing["part_id"]]
    total = 2.0 * sum(ln["quantity"] for ln in bearings)
    assert doc["totals"]["known_cost_usd"] == pytest.approx(total)
    assert all(ln["price_source"] == "my-prices.csv: quote" for ln in bearings)
    md = (copy / "report.md").read_text()
    assert f"nown cost: {total:.2f} USD for {len(bearings)} priced lines" in md  # "Known cost: ..."


def test_remaining_verdict_coverage_and_design_figures(first_run):
    out, _r, _l = first_run
    md, doc = _doc(out)
    design = load_design(out / "design.toml")
    checks, runs = doc["simulation"]["checks"], doc["simulation"]["runs"]
    (hold,) = _one(r"while the motor still holds ([\d.]+) N", md)
    assert float(hold) == design.behaviour.open_force_n
    if checks["open_again_n"] is not None:
        for again in re.findall(r"open again from ([\d.]+) N down", md):
            _close(again, checks["open_again_n"], 2)
    release = runs["free"]["stroke"]["release_parallel_error_deg"]
    if release is not None:
        (r,) = _one(r"letting go, the free finger stays parallel within ([\d.]+)°", md)
        _close(r, release, 2)
    for run in runs.values():
        if run["object"]:
            size = run["object"].split(":")[1]
            assert f"{size} mm circle: {run['outcome']} ({run['outcome_note']})" in md
    (f_envel,) = _one(r"flexes its distal joint at f_envel = ([\d.]+) N", md)
    assert float(f_envel) == design.model.f_envel_n
    # Coverage: the summary table and the chosen dimensions.
    dim = doc["dimensions"]
    for label, cov in (("start (template)", dim["coverage_start"]), ("optimized", dim["coverage"]),
                       ("final design (its own torques)", doc["snap"]["coverage"])):
        p, h = cov["paper"], cov["household"]
        row = (f"| {label} | {p['circles_1mm'][0]}/{p['circles_1mm'][1]} | {p['circle_sizes_10mm'][0]}/"
               f"{p['circle_sizes_10mm'][1]} | {p['rectangles'][0]}/{p['rectangles'][1]} | "
               f"{p['weighted_failures']:.4g} | {h['enveloped']}/{h['total']} |")
        assert row in md, row
    r = dim["result"]
    nums = _one(r"chose palm ([\d.]+) × ([\d.]+) mm, proximal ([\d.]+) × ([\d.]+) mm, distal ([\d.]+) × ([\d.]+) mm", md)
    for printed, key in zip(nums, ("L0", "w0", "L1", "w1", "L2", "w2")):
        _close(printed, r[key], 1)
    # The design tables are the final design.toml.
    d = design.dimensions
    assert f"| proximal | {d.proximal_length_mm:.4g} | {d.proximal_thickness_mm:.4g} |" in md
    assert f"| t3 (anchor) | distal, at the fingertip | {design.routing.t3_mm[0]:.4g} | {design.routing.t3_mm[1]:.4g} |" in md
    parts = doc["snap"]["parts"]
    assert (f"Springs: proximal joint {parts['proximal_spring']}, distal joint {parts['distal_spring']}, "
            f"extensor {parts['extensor_spring']}; tendon line {parts['tendon_line']}") in md
