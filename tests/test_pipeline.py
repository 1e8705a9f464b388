"""The whole pipeline end to end on a small budget.

One session-scoped run (``first_run`` in conftest.py, shared with the report tests) builds every
output; the tests here reuse it (cache), repeat it (determinism) and interrupt it (atomicity).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cadgen.design import load_design
from cadgen.pipeline import STAGES, run_pipeline

from .conftest import BUDGET_S, DEFAULT

#: The files sharing the pipeline fixture run on one pytest-xdist worker (it is computed once).
pytestmark = pytest.mark.xdist_group("first_run")


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_every_output_is_built(first_run):
    out, records, logs = first_run
    assert [r.name for r in records] == list(STAGES)
    assert not any(r.reused for r in records)
    assert len(logs) == len(STAGES) and all(re.match(r"\[\d/\d\] \w+", line) for line in logs)
    for name in ("design.toml", "design.json", "plate.3mf", "assembly.stl", "bom.csv", "bom.md",
                 "bom.json", "report.md", "report.html"):
        assert (out / name).is_file(), name
    stls = sorted((out / "stl").glob("*.stl"))
    assert {p.stem for p in stls} >= {"palm", "proximal_link", "distal_link"}
    final = load_design(out / "design.toml")
    doc = json.loads((out / "design.json").read_text())
    assert doc["provenance"]["design_sha256"] == final.content_hash()
    assert doc["provenance"]["seed"] == 3
    assert doc["snap"]["cost_after"]["S"] >= 0 and "terms" in doc["snap"]["cost_before"]
    assert set(doc["simulation"]["runs"]) == {"free", "circle60", "circle70"}
    assert final.parts.proximal_spring and final.parts.distal_spring and final.parts.extensor_spring
    # Nothing half-written is left beside the output.
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]


def test_report_references_only_files_that_exist(first_run):
    out, _records, _logs = first_run
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md) + re.findall(r'src="([^"]+)"', html)
    assert len(refs) >= 10
    for ref in refs:
        assert (out / ref).is_file(), ref
    for section in ("Does it work?", "The gripper in 3D", "Output files", "The paper's metric",
                    "Which objects it envelops", "Closing simulation", "The design", "Printed parts",
                    "Bill of materials", "Assembly"):
        assert "## " + section in md


def test_a_second_run_reuses_every_stage(first_run, tmp_path):
    out, _records, _logs = first_run
    before = _files(out)
    logs: list[str] = []
    records = run_pipeline(DEFAULT, out, budget_s=BUDGET_S, seed=3, log=logs.append)
    assert all(r.reused for r in records)
    assert all("reused" in line for line in logs)
    after = _files(out)
    assert after.keys() == before.keys()
    changed = [k for k in after if after[k] != before[k]]
    assert changed in ([], ["design.json"])  # only the timings may differ


def test_same_seed_gives_identical_files(first_run, golden_out):
    # The same template, budget and seed once more: the command line in a fresh process, on one
    # worker (first_run uses every core).
    out, _records, _logs = first_run
    a, b = _files(out), _files(golden_out)
    assert a.keys() == b.keys()
    differing = [k for k in a if a[k] != b[k] and not k.startswith("cache/")]
    assert differing in ([], ["design.json"])
    for name in a:
        if name.endswith(".stl"):
            assert a[name] == b[name], name
    ja, jb = (json.loads(x["design.json"]) for x in (a, b))
    ja.pop("timings_s"), jb.pop("timings_s")
    assert ja == jb


def _cmd(out: Path, seed: int) -> list[str]:
    return [sys.executable, "-m", "cadgen", "gripper", str(DEFAULT), "--out", str(out),
            "--budget-s", str(BUDGET_S), "--seed", str(seed)]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_an_interrupted_run_leaves_the_previous_output(first_run, tmp_path, sig):
    out, _records, _logs = first_run
    target = tmp_path / "gripper"
    shutil.copytree(out, target)
    before = _files(target)
    # A different seed invalidates every stage, so the run has real work to be killed in.
    proc = subprocess.Popen(_cmd(target, 11), stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    seen = ""
    while time.time() < deadline:
        line = proc.stderr.readline()
        seen += line
        if "[2/8]" in line:  # killed while the snap stage runs
            break
    os.kill(proc.pid, sig)
    proc.wait(timeout=60)
    assert "[2/8]" in seen
    assert proc.returncode != 0
    assert _files(target) == before  # the previous complete output, untouched
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    if sig == signal.SIGTERM:
        assert leftovers == []
    else:
        # SIGKILL cannot be caught: the hidden staging folder stays until the next run removes it.
        run_pipeline(DEFAULT, target, budget_s=BUDGET_S, seed=3, log=lambda _m: None)
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_bad_input_names_the_stage_and_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT.read_text().replace("r1_mm = 2.4", "r1_mm = -2.4"))
    proc = subprocess.run(_cmd(tmp_path / "o", 0)[:4] + [str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: [template]") and "mandrels.r1_mm = -2.4" in proc.stderr
    assert not (tmp_path / "o").exists()
