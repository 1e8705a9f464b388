"""Shared test fixtures: paths to the repository's templates, and one pipeline run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# MuJoCo picks its OpenGL backend on first import; cadgen.simexport sets the headless default
# (EGL) for the CLI, but test modules import mujoco first.
os.environ.setdefault("MUJOCO_GL", "egl")

from cadgen.design import load_design  # noqa: E402  (after MUJOCO_GL)
from cadgen.geometry.export import write_build  # noqa: E402
from cadgen.geometry.validate import check_solid  # noqa: E402
from cadgen.parts import assemble  # noqa: E402
from cadgen.pipeline import run_pipeline  # noqa: E402

from .test_golden import BUDGET_S as GOLDEN_BUDGET_S, SEED as GOLDEN_SEED, run_golden  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = ROOT / "templates"


@pytest.fixture(scope="session")
def velo_built():
    """velo-paper assembled once per worker: (design, assembly, printed solids by name, their
    checked meshes). Modules take copies of the dicts, so no test sees another's changes."""
    design = load_design(TEMPLATES / "velo-paper.toml")
    asm = assemble(design)
    solids = {p.name: p.solid for p in asm.printed}
    return design, asm, solids, {n: check_solid(n, s) for n, s in solids.items()}


@pytest.fixture(scope="session")
def velo_written(velo_built, tmp_path_factory):
    """velo_built's assembly gated and written (no renders) once per worker: (design, assembly,
    folder, build summary). The mandrel tests measure its files; the rebuild test writes a fresh
    assembly beside it and compares byte for byte. Treat the folder as read-only."""
    design, asm, _solids, _meshes = velo_built
    out = tmp_path_factory.mktemp("velo-written") / "build"
    return design, asm, out, write_build(design, asm, out, renders=False)


def pytest_collection_modifyitems(config, items):
    """With pytest-xdist's ``--dist loadgroup`` (make test), keep each test file on one worker (its
    module fixtures are built once) unless the file names a group of its own (``xdist_group``)."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
DEFAULT = TEMPLATES / "default.toml"
BUDGET_S = 2.0


@pytest.fixture(scope="session")
def first_run(tmp_path_factory):
    """The pipeline on the default template (budget 2 s, seed 3): (out, records, log lines).
    Shared by the pipeline and report tests; treat the folder as read-only."""
    out = tmp_path_factory.mktemp("pipe") / "gripper"
    logs: list[str] = []
    records = run_pipeline(DEFAULT, out, budget_s=BUDGET_S, seed=3, log=logs.append)
    return out, records, logs


@pytest.fixture(scope="session")
def golden_out(tmp_path_factory):
    """The golden command (tests/test_golden.py: the CLI in a fresh process, first_run's budget
    and seed) run once, on one worker: its output folder. The golden test hashes it; the pipeline
    tests compare it with first_run (every core) file by file, so the outputs are checked not to
    depend on the number of workers either. Treat it as read-only."""
    assert (float(GOLDEN_BUDGET_S), int(GOLDEN_SEED)) == (BUDGET_S, 3)
    out = tmp_path_factory.mktemp("golden") / "gripper"
    run_golden(out, workers=1)
    return out
