"""Functions evaluated straight into NumPy arrays (ocp/numerics/buffered.py):
the values CasADi's own call gives, for one map and block by block."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.numerics.buffered import Buffered, BufferedMap


def _point() -> ca.Function:
    """One point: a 3-vector and a 2 × 2 matrix of its own, a scalar shared
    by all points; a 4-vector and a 3 × 2 matrix out."""
    q = ca.SX.sym("q", 3)
    A = ca.SX.sym("A", 2, 2)
    t = ca.SX.sym("t")
    return ca.Function("pt", [q, A, t], [ca.vertcat(ca.sin(q) * t, ca.det(A)),
                                         ca.horzcat(q * A[0, 1], q ** 2 - A[1, 0])])


def test_buffered_is_the_functions_own_value():
    fn = _point().map(7)
    rng = np.random.default_rng(0)
    args = (rng.normal(size=(3, 7)), rng.normal(size=(2, 14)), 0.7)
    ours = Buffered(fn)(*args)
    theirs = fn(*args)
    for a, b in zip(ours, theirs):
        np.testing.assert_array_equal(a, np.asarray(b))


@pytest.mark.parametrize("n, block", [(1, 4), (7, 7), (23, 5), (23, 128)])
def test_a_map_in_blocks_is_one_map(n, block):
    pt = _point()
    rng = np.random.default_rng(n)
    q, A = rng.normal(size=(3, n)), rng.normal(size=(2, 2 * n))
    whole = [np.asarray(v) for v in pt.map(n)(q, A, 0.3)]
    made = []
    blocks = BufferedMap(pt, n, lambda f, k: made.append(k) or f.map(k), block=block)
    assert sorted(set(made)) == sorted({min(block, n), n % block or min(block, n)})   # at most two maps
    for _ in range(2):                   # buffers reused: the same values again
        for a, b in zip(blocks(q, A, 0.3), whole):
            assert a.shape == b.shape
            np.testing.assert_array_equal(a, b)
