"""A CasADi Function evaluated straight into NumPy arrays.

Calling a Function from Python returns DM matrices, and turning a large DM
into a NumPy array goes element by element through a Python list (measured:
~35 ms for the paper method's per-point least squares of the default model,
more than the evaluation itself).  :class:`Buffered` uses the Function's
buffer interface instead: inputs are read from, and outputs written into,
contiguous NumPy arrays in CasADi's column-major order, without copies.
:class:`BufferedMap` does the same for a point function over many points,
a block of points at a time.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

#: Points per block of :class:`BufferedMap`.  CasADi builds a map in time
#: proportional to its points × the size of its outputs, which on a
#: thousand points costs more than evaluating it (docs/comparisons.md);
#: evaluated in blocks, it costs the same.
BLOCK = 128


class Buffered:
    """``fn`` (dense inputs and outputs) as a callable of NumPy arrays.

    The outputs are views of buffers the next call overwrites: copy what
    must outlive it."""

    def __init__(self, fn: ca.Function):
        for i in range(fn.n_out()):
            if not fn.sparsity_out(i).is_dense():
                raise ValueError(f"{fn.name()}: output {fn.name_out(i)} is not dense")
        for i in range(fn.n_in()):
            if not fn.sparsity_in(i).is_dense():
                raise ValueError(f"{fn.name()}: input {fn.name_in(i)} is not dense")
        self.fn = fn
        self._buffer, self._evaluate = fn.buffer()
        self._out = [np.zeros((fn.size2_out(i), fn.size1_out(i))) for i in range(fn.n_out())]
        for i, o in enumerate(self._out):
            self._buffer.set_res(i, memoryview(o))

    def __call__(self, *args) -> list[np.ndarray]:
        fn = self.fn
        keep = []
        for i, a in enumerate(args):
            a = np.asarray(a, float)
            shape = (fn.size1_in(i), fn.size2_in(i))
            if a.size == 1:
                a = np.full(shape, float(a.ravel()[0]))   # a scalar for every column (a map's repeated input)
            elif a.shape != shape:
                a = a.reshape(shape, order="F")
            keep.append(np.ascontiguousarray(a.T))          # column-major data
        self.into(keep, self._out)
        return [o.T for o in self._out]              # (size1, size2) views

    def into(self, args, results) -> None:
        """Evaluate from and into contiguous arrays holding CasADi's
        column-major data (an input's or output's transpose, C order)."""
        for i, a in enumerate(args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(results):
            self._buffer.set_res(i, memoryview(r))
        self._evaluate()


class BufferedMap:
    """``point`` over ``n`` points as a callable of NumPy arrays, like
    :class:`Buffered` of its map: each input (point size s1 × s2) is given
    for every point (s1 × s2·n, or its transpose's data) or as one scalar
    for all; outputs are (s1 × s2·n) views of buffers the next call
    overwrites.  ``mapped(point, k)`` makes the map of ``k`` points (the
    caller's threads); blocks of ``block`` points share one."""

    def __init__(self, point: ca.Function, n: int, mapped: Callable[[ca.Function, int], ca.Function],
                 block: int = BLOCK):
        self.point, self.n = point, n
        k = max(1, min(block, n))
        self._blocks = [(a, min(a + k, n)) for a in range(0, n, k)]
        sizes = sorted({b - a for a, b in self._blocks})
        self._maps = {m: Buffered(mapped(point, m)) for m in sizes}
        self._out = [np.zeros((point.size2_out(i) * n, point.size1_out(i))) for i in range(point.n_out())]

    def __call__(self, *args) -> list[np.ndarray]:
        fn = self.point
        cols = []
        for i, a in enumerate(args):
            a = np.asarray(a, float)
            s1, s2 = fn.size1_in(i), fn.size2_in(i)
            if a.size == 1:
                a = np.full((s1, s2 * self.n), float(a.ravel()[0]))
            elif a.shape != (s1, s2 * self.n):
                a = a.reshape((s1, s2 * self.n), order="F")
            cols.append((np.ascontiguousarray(a.T), s2))
        for a, b in self._blocks:
            self._maps[b - a].into([col[a * s2:b * s2] for col, s2 in cols],
                                   [o[a * fn.size2_out(i):b * fn.size2_out(i)] for i, o in enumerate(self._out)])
        return [o.T for o in self._out]
