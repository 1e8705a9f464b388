"""The gate's checks run longest first; their outcomes are read back in the checks' own order."""

from __future__ import annotations

import pytest

from cadgen.errors import StageError
from cadgen.geometry.export import Gate


def _gate() -> Gate:
    gate = object.__new__(Gate)  # summary() needs only the parts it reports
    gate.solids, gate.meshes = {}, {}
    return gate


def test_run_order_is_a_permutation_of_the_checks():
    assert sorted(Gate.RUN_ORDER) == list(range(9))


def test_outcomes_in_run_order_are_summarised_by_check():
    """Outcome k of the checks' own list lands where the summary reads it, whatever the order
    the jobs ran in."""
    by_check = ["exit", "joint", "channel", 0.25, [1.5], 0.125, {"tendon": 1}, {"line": 2}, {"asm": 3}]
    ran = [by_check[i] for i in Gate.RUN_ORDER]
    got = _gate().summary(ran)
    assert got["mandrels_in_pockets_overlap_mm3"] == 0.25 and got["mandrel_key_walls_mm"] == [1.5]
    assert got["max_neighbour_overlap_mm3"] == 0.125
    assert (got["tendon"], got["constraint"], got["assembly_check"]) == ({"tendon": 1}, {"line": 2}, {"asm": 3})


def test_the_first_failing_check_in_its_own_order_is_raised():
    """Two checks fail: the one earlier in the checks' list is raised, although its job ran
    later (the assembly check runs first)."""
    by_check = [None] * 9
    by_check[2] = StageError("build", "channel walls too thin")
    by_check[8] = StageError("build", "assembly check fails")
    with pytest.raises(StageError, match="channel walls"):
        _gate().summary([by_check[i] for i in Gate.RUN_ORDER])
