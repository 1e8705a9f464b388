"""The optimizer's fast coverage path (coverage.best_scores / score) against the slow reference
(simulate_entries, which records every case): same outcomes, same objective, on many designs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.dimensions.coverage import (best_approach, best_scores, open_theta1, prepare, score,
                                        simulate_entries)
from cadgen.dimensions.objects import paper_object_space
from cadgen.dimensions.objectset import load_objects
from cadgen.dimensions.problem import DEFAULT_BOUNDS

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = [ROOT / "templates" / "default.toml", ROOT / "templates" / "unoptimized-50mm.toml"]


def _designs(count: int, seed: int):
    """The two templates' dimensions, then random ones within the default bounds."""
    rng = np.random.default_rng(seed)
    lo = np.array([DEFAULT_BOUNDS[n][0] for n in ("L0", "w0", "L1", "w1", "L2", "w2")])
    hi = np.array([DEFAULT_BOUNDS[n][1] for n in ("L0", "w0", "L1", "w1", "L2", "w2")])
    fixed = [tuple(load_design(t).dimension_vector()) for t in TEMPLATES]
    return fixed + [tuple(rng.uniform(lo, hi)) for _ in range(count)]


@pytest.mark.parametrize("objects", ["paper", "household"])
def test_fast_path_matches_reference_on_random_designs(objects):
    theta = open_theta1(load_design(TEMPLATES[0]))
    if objects == "paper":
        prepared, designs = prepare(paper_object_space()), _designs(40, seed=11)
    else:
        prepared = prepare(load_objects(ROOT / "templates" / "objects" / "household.csv"),
                           both_approaches=True)
        designs = _designs(12, seed=12)
    n = len(prepared.profiles)
    for x in designs:
        sim = simulate_entries(x, theta, prepared)
        assert not np.isnan(sim.score).any()
        ref = np.full(len(prepared.entries), -np.inf)
        np.maximum.at(ref, sim.entry, sim.score)
        fast = best_scores(x, theta, prepared)
        # Every entry's outcome (enveloped or not) and, for the failures, the best score that
        # the margin term is made of: identical, not merely close.
        np.testing.assert_array_equal(fast >= 0, ref >= 0, err_msg=str(x))
        np.testing.assert_array_equal(fast[ref < 0], ref[ref < 0], err_msg=str(x))
        _, ok, margin = best_approach(sim, n, prepared.both_approaches)
        w = prepared.weights
        assert score(x, theta, prepared) == (
            float(np.sum(w[~ok])), float(np.sum(w * margin) / (2.0 * (w.sum() + 1.0))))


def test_fast_path_has_enveloped_and_failing_entries():
    # The comparison above is not vacuous: the designs it uses mix successes and failures.
    theta = open_theta1(load_design(TEMPLATES[0]))
    prepared = prepare(paper_object_space())
    ok = [best_scores(x, theta, prepared) >= 0 for x in _designs(40, seed=11)]
    assert 0 < np.mean([o.mean() for o in ok]) < 1
    assert sum(o.all() for o in ok) < len(ok) and sum((~o).all() for o in ok) < len(ok)
