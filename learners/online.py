"""The δ-rule / normalized least mean squares of thesis Eq. 4.9, for any model linear in its
parameters: prediction = basis row @ C, compiled.

The update of one sample depends on the previous one, so the loop over samples is the
algorithm itself; numpy calls per sample cost 10x the arithmetic at d = 6 (729 basis functions),
so the loop runs in numba. Each step, for basis row b and target y:

    C += b (rate / |b|^2) (y - b C)^T           (rows with b = 0 are skipped)

With rate = 1 the model reproduces each sample right after its update.
"""
from __future__ import annotations

from numbers import Real

import numpy as np
from numba import njit
from sklearn.utils._param_validation import Interval

from .tensor import tensor_row

__all__ = ["LEARNING_RATE", "nlms_rows", "nlms_factors", "nlms_step"]

# The normalized rate nu~ of Eq. 4.9: 1 reproduces the sample just learned, above 1 overshoots.
LEARNING_RATE = [Interval(Real, 0.0, 1.0, closed="right")]


# The sums of a step (|b|^2, b C) may be reordered so that they vectorize: they then differ from
# a sequential sum in the last bits (1e-16 relative), not in accuracy.
_FAST = {"reassoc", "nsz", "contract"}
# Not cached on disk, nor is any compiled caller of these kernels (KBMDelta's and DBMDelta's
# steps): numba compiles a fast-math callee into a caller compiled in the same process
# differently from one loaded from its cache, so with cache=True a process's first run (an
# empty cache: a fresh clone) gave results 1e-16..1e-14 relative apart from every later run.
# Compiled in each process, a run gives the same bits whatever the cache holds, those of the
# fresh clone that wrote results/ (tests/test_determinism.py); the cost is about 1 s of
# compilation per process that uses them.


@njit(fastmath=_FAST)
def _outputs3(c, b, y, f):
    # three outputs (positions): constant strides and register accumulators
    a0 = a1 = a2 = 0.0
    for i in range(b.shape[0]):
        a0 += b[i] * c[3 * i]
        a1 += b[i] * c[3 * i + 1]
        a2 += b[i] * c[3 * i + 2]
    g0, g1, g2 = f * (y[0] - a0), f * (y[1] - a1), f * (y[2] - a2)
    for i in range(b.shape[0]):
        c[3 * i] += b[i] * g0
        c[3 * i + 1] += b[i] * g1
        c[3 * i + 2] += b[i] * g2


@njit(fastmath=_FAST)
def _outputs(c, b, y, f):
    # any number of outputs: three at a time (register accumulators), then one at a time
    P, n_out = b.shape[0], y.shape[0]
    o = 0
    while o + 3 <= n_out:
        a0 = a1 = a2 = 0.0
        for i in range(P):
            k = i * n_out + o
            a0 += b[i] * c[k]
            a1 += b[i] * c[k + 1]
            a2 += b[i] * c[k + 2]
        g0, g1, g2 = f * (y[o] - a0), f * (y[o + 1] - a1), f * (y[o + 2] - a2)
        for i in range(P):
            k = i * n_out + o
            c[k] += b[i] * g0
            c[k + 1] += b[i] * g1
            c[k + 2] += b[i] * g2
        o += 3
    for o in range(o, n_out):
        acc = 0.0
        for i in range(P):
            acc += b[i] * c[i * n_out + o]
        g = f * (y[o] - acc)
        for i in range(P):
            c[i * n_out + o] += b[i] * g


@njit(fastmath=_FAST)
def nlms_step(C, b, y, rate):
    """Eq. 4.9 for one basis row b (n_params,) and target y (n_out,), C (n_params, n_out),
    C-contiguous, in place."""
    nn = 0.0
    for i in range(b.shape[0]):
        nn += b[i] * b[i]
    if nn == 0.0:
        return
    c = C.reshape(C.size)
    if C.shape[1] == 3:
        _outputs3(c, b, y, rate / nn)
    else:
        _outputs(c, b, y, rate / nn)


@njit
def nlms_rows(C, B, Y, order, rate):
    """Eq. 4.9 over the rows B[order] (n_params each) with targets Y[order], in that order."""
    for s in order:
        nlms_step(C, B[s], Y[s], rate)


@njit
def nlms_factors(C, F, Y, order, rate):
    """Eq. 4.9 over samples whose rows are tensor products of per-joint factors F (n, d, k),
    built one at a time: the (n, k**d) design matrix is never formed."""
    row = np.empty(C.shape[0])
    for s in order:
        tensor_row(F[s], row)
        nlms_step(C, row, Y[s], rate)
