"""Shared test fixtures: paths to the repository's templates, and one pipeline run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# MuJoCo picks its OpenGL backend on first import; cadgen.simexport sets the headless default
# (EGL) for the CLI, but test modules import mujoco first.
os.environ.setdefault("MUJOCO_GL", "egl")

from cadgen.pipeline import run_pipeline  # noqa: E402  (after MUJOCO_GL)

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = ROOT / "templates"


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
