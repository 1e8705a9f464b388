"""The coverage map's grid: the sign of the evaluation's best scores, batch by batch."""

from __future__ import annotations

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions import plot
from cadgen.dimensions.coverage import best_scores, open_theta1, prepare
from cadgen.dimensions.objects import Profile
from cadgen.parts import with_buildable_palm

from .conftest import ROOT

#: Two designs whose maps differ: the template's start and equal 50 mm links.
DESIGNS = ("templates/default.toml", "templates/unoptimized-50mm.toml")
SIZES = np.arange(20.0, 140.0 + 1e-9, 10.0)  # 13 x 13 objects per shape: several ellipse batches


def _reference(design, shape, sizes):
    """The map as first written: each batch's best scores, thresholded."""
    profiles = [Profile(f"{shape} {w:g}x{h:g}", shape, float(w), float(h)) for h in sizes for w in sizes]
    chunk = 40 if shape == "ellipse" else 400
    ok = np.concatenate([best_scores(design.dimension_vector(), open_theta1(design), prepare(profiles[i:i + chunk]),
                                     tol_mm=plot.MAP_DEPTH_TOL_MM) >= 0 for i in range(0, len(profiles), chunk)])
    return ok.reshape(len(sizes), len(sizes))


@pytest.fixture(scope="module")
def designs():
    return [with_buildable_palm(load_design(ROOT / t)) for t in DESIGNS]


@pytest.mark.parametrize("shape", ["ellipse", "rectangle"])
def test_grid_matches_the_batchwise_evaluation(designs, shape):
    refs = [_reference(d, shape, SIZES) for d in designs]
    assert not np.array_equal(refs[0], refs[1])  # the designs tell the grids apart
    assert 0 < refs[0].sum() < refs[0].size  # some objects in, some out
    # Both designs, then the first again: the batches prepared for one design serve the next.
    for d, ref in [*zip(designs, refs), (designs[0], refs[0])]:
        assert np.array_equal(plot.coverage_grid(d, shape, SIZES), ref)
