"""The solver's complementarity step: the batched screening of active sets gives, bit for bit,
the answer of trying one set at a time in order."""

from itertools import combinations

import numpy as np
import pytest

from cadgen.simulate.solver import GAP_TOL, solve_lcp


def one_set_at_a_time(W, q, max_active):
    """The reference: every active set in order, smallest first, each solved on its own."""
    m = q.size
    if np.all(q >= -GAP_TOL):
        return np.zeros(m)
    for size in range(1, min(max_active, m) + 1):
        for subset in combinations(range(m), size):
            idx = list(subset)
            Wss = W[np.ix_(idx, idx)]
            if abs(np.linalg.det(Wss)) < 1e-14 * max(1.0, np.abs(Wss).max()) ** size:
                continue
            lam_s = np.linalg.solve(Wss, -q[idx])
            if np.any(lam_s < 0.0):
                continue
            lam = np.zeros(m)
            lam[idx] = lam_s
            if np.all(W @ lam + q >= -GAP_TOL * (1.0 + np.abs(q))):
                return lam
    return None


def same(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a.tobytes() == b.tobytes())


def test_by_hand():
    # one active constraint: w1 = 2 lam1 - 4 = 0 -> lam1 = 2, w2 = 1 * 2 + 1 = 3 >= 0
    W, q = np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([-4.0, 1.0])
    assert solve_lcp(W, q, 2).tolist() == [2.0, 0.0]
    assert solve_lcp(W, np.array([1.0, 2.0]), 2).tolist() == [0.0, 0.0]  # nothing to push
    # both active: [[2, 1], [1, 3]] lam = [4, 7] -> lam = [1, 2]
    assert solve_lcp(W, np.array([-4.0, -7.0]), 2) == pytest.approx([1.0, 2.0], abs=1e-12)
    assert solve_lcp(np.zeros((2, 2)), np.array([-1.0, 0.0]), 2) is None  # no set can push


def test_bit_for_bit_as_one_set_at_a_time():
    rng = np.random.default_rng(11)
    for _ in range(1500):
        m = int(rng.integers(1, 10))
        A = rng.standard_normal((m, m))
        W = A @ A.T * rng.uniform(0.0, 2.0) + (rng.standard_normal((m, m)) if rng.random() < 0.3 else 0.0)
        if rng.random() < 0.2:
            W[0], W[:, 0] = 0.0, 0.0  # a singular one-element set
        q = rng.standard_normal(m) * np.exp(rng.uniform(-8, 8))
        for max_active in (1, 2):
            assert same(solve_lcp(W, q, max_active), one_set_at_a_time(W, q, max_active))
