"""Time to evaluate one design's coverage (depth search included) over the paper's object space
and over the household set; the paper reports 0.25 s per evaluation. The fast path the optimizer
calls (coverage.score) is timed next to the reference that records every case
(simulate_entries, same cases and results), for Table I and the unoptimized design.
Then the band requirement: the band search the dims optimizer runs (coverage.band_score, every
object's dense pass at BAND_SEARCH_TOL_MM) and the coverage (evaluate, 0.5 mm) of the paper space
and the household set with a 10 mm minimum depth band, free and pressed against the palm.
Last line: one JSON object."""

from __future__ import annotations

import json
import time
from pathlib import Path

from cadgen.design import load_design
from cadgen.dimensions.coverage import (DEPTH_TOL_MM, band_score, best_approach, evaluate, open_theta1,
                                        prepare, score, simulate_entries)
from cadgen.dimensions.problem import BAND_SEARCH_TOL_MM
from cadgen.dimensions.objects import paper_object_space
from cadgen.dimensions.objectset import load_objects

ROOT = Path(__file__).resolve().parents[1]


def per_eval_ms(fn, repeats: int) -> float:
    """Best-of-5 mean wall time (ms) of one call of fn."""
    fn()  # warm up
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeats * 1e3)
    return best


def main() -> None:
    sets = {"paper": (prepare(paper_object_space()), 20),
            "household": (prepare(load_objects(ROOT / "templates" / "objects" / "household.csv"),
                                  both_approaches=True), 5)}
    out = {}
    for key, template in (("table_i", "default.toml"), ("unoptimized", "unoptimized-50mm.toml")):
        design = load_design(ROOT / "templates" / template)
        x, theta = design.dimension_vector(), open_theta1(design)
        for name, (prepared, repeats) in sets.items():
            fast = per_eval_ms(lambda: score(x, theta, prepared), repeats)
            ref = per_eval_ms(lambda: best_approach(simulate_entries(x, theta, prepared),
                                                    len(prepared.profiles), prepared.both_approaches),
                              repeats)
            out[f"{key}_{name}_ms"] = round(fast, 3)
            out[f"{key}_{name}_reference_ms"] = round(ref, 3)
            print(f"{template} {name} ({len(prepared.profiles)} objects, depth tolerance "
                  f"{DEPTH_TOL_MM:g} mm): {fast:.2f} ms per design (recording every case: {ref:.2f} ms)")
        for name, (prepared, repeats) in sets.items():
            band = per_eval_ms(lambda: band_score(x, theta, prepared, depth="free", min_band_mm=10.0,
                                                  tol_mm=BAND_SEARCH_TOL_MM), max(repeats // 4, 1))
            out[f"{key}_{name}_band_search_ms"] = round(band, 3)
            print(f"{template} {name}: band search (10 mm, every {BAND_SEARCH_TOL_MM:g} mm) {band:.2f} ms per design")
            for depth in ("free", "palm"):
                for need in (0.0, 10.0):
                    cov = evaluate(design, prepared.profiles, prepared=prepared, depth=depth, min_band_mm=need)
                    out[f"{key}_{name}_{depth}_band{need:g}"] = [cov.enveloped, cov.total, cov.weighted_failures]
                    print(f"  {name}, depth {depth}, band >= {need:g} mm: enveloped {cov.enveloped}/{cov.total}, "
                          f"weighted failures {cov.weighted_failures:g}")
    print("paper: 250 ms per design; target <= 5 ms over the paper's object space")
    out.update(paper_space_ms=out["table_i_paper_ms"], household_ms=out["table_i_household_ms"],
               target_ms=5.0)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
