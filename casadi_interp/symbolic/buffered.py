"""A casadi.Function evaluated through its buffer, for the small repeated numeric calls of the
solvers and the loss."""

from __future__ import annotations

import casadi as ca
import numpy as np


class Buffered:
    """A CasADi Function evaluated through ``Function.buffer()`` into preallocated numpy arrays
    (no DM conversions: ~10x less overhead than a call on small inputs); dense inputs and
    outputs, each numpy array the transposed shape of its column-major matrix."""

    def __init__(self, fn: ca.Function):
        self.fn = fn
        self._in = [np.zeros(fn.size_in(i)[::-1]) for i in range(fn.n_in())]
        self._out = [np.zeros(fn.size_out(i)[::-1]) for i in range(fn.n_out())]
        self._buf, self._eval = fn.buffer()  # the buffer must outlive its evaluator
        # (CasADi's stubs want a size too; its SWIG takes the buffer's own)
        for i, a in enumerate(self._in):
            self._buf.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]
        for i, a in enumerate(self._out):
            self._buf.set_res(i, memoryview(a))  # type: ignore[call-arg, arg-type]

    def __call__(self, *args) -> list[np.ndarray]:
        """The outputs (copies) at ``args``, each (transposed) shaped as its buffer."""
        for a, x in zip(self._in, args):
            a[...] = x
        self._eval()
        return [a.copy() for a in self._out]
