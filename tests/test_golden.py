"""Golden outputs: the pipeline on a small fixed budget hashes exactly as recorded.

The command ``cadgen gripper templates/default.toml --budget-s 2 --seed 3`` is run in a fresh
process (once per test session: ``golden_out`` in conftest.py; it is also the pipeline tests'
same-seed repeat of their in-process run, ``first_run``, which has the same budget and seed) and
the SHA-256 of every STL, the 3MF plate, the three BOM files and design.toml are
compared with ``tests/data/golden.json``. A refactor that must not change any result keeps this
test passing unchanged; a change that is meant to alter the outputs regenerates the file and
says so in its commit:

    .venv/bin/python -m tests.test_golden --update

The budget is turned into fixed evaluation counts by the pipeline, so the hashes do not depend
on the machine's speed.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden.json"
TEMPLATE = "templates/default.toml"
BUDGET_S = "2"
SEED = "3"
HASHED = ("plate.3mf", "bom.csv", "bom.json", "bom.md", "design.toml")

#: The session's golden run is shared with the pipeline tests (one pytest-xdist worker).
pytestmark = pytest.mark.xdist_group("first_run")


def golden_files(out: Path) -> dict[str, str]:
    """SHA-256 of every output file the golden test compares, by path relative to ``out``."""
    paths = sorted(p for p in out.rglob("*.stl") if p.is_file())
    paths += [out / name for name in HASHED]
    return {str(p.relative_to(out)): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


def run_golden(out: Path, workers: int | None = None) -> dict[str, str]:
    """Run the pipeline command into ``out`` (on ``workers`` processes: CADGEN_WORKERS, default
    as the environment says) and hash its outputs. The template is named by its absolute path, as
    the in-process pipeline tests name it, so that their design.json files agree (it records the
    template's path)."""
    cmd = [sys.executable, "-m", "cadgen", "gripper", str(ROOT / TEMPLATE), "--out", str(out),
           "--budget-s", BUDGET_S, "--seed", SEED]
    env = None if workers is None else {**os.environ, "CADGEN_WORKERS": str(workers)}
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True, env=env)
    return golden_files(out)


def golden_record(hashes: dict[str, str]) -> dict:
    return {"command": f"cadgen gripper {TEMPLATE} --budget-s {BUDGET_S} --seed {SEED}",
            "sha256": hashes}


def test_outputs_hash_as_recorded(golden_out):
    expected = json.loads(GOLDEN.read_text())
    assert expected["command"] == golden_record({})["command"]
    hashes = golden_files(golden_out)
    assert set(hashes) == set(expected["sha256"]), "the set of output files changed"
    changed = sorted(name for name, h in hashes.items() if expected["sha256"][name] != h)
    assert not changed, f"outputs differ from tests/data/golden.json: {changed}"


def main(argv: list[str]) -> int:
    if argv != ["--update"]:
        print("usage: python -m tests.test_golden --update", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        hashes = run_golden(Path(tmp) / "gripper")
    GOLDEN.write_text(json.dumps(golden_record(hashes), indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN.relative_to(ROOT)} ({len(hashes)} files)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
