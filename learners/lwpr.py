"""Locally Weighted Projection Regression (LWPR), the local baseline of thesis section 2.3.4.

The algorithm of the reference library (Klanke, Vijayakumar & Schaal, "A library for locally
weighted projection regression", JMLR 9, 2008; source `ipab-slmc/lwpr`), reimplemented here: the
same update rules, heuristics and defaults, so that a result of this learner is a result of LWPR
as the field uses it. Vijayakumar, D'Souza & Schaal, Neural Computation 17 (2005) give the
derivation; the library adds safety measures the paper leaves out, and they decide how the
method behaves, so they are all here (listed below).

The model is one set of receptive fields (RFs) per output. RF k has a centre c_k and a kernel
w_k(x) = K(q), q = (x - c_k)^T D_k (x - c_k), D_k = M_k^T M_k (M_k upper triangular, or
diagonal), K Gaussian exp(-q/2) or bisquare (1 - q/4)^2 for q < 4. Each RF holds a local linear
model beta0 + sum_r beta_r s_r on the projections s_r of x - (weighted input mean) onto directions
found by incremental partial least squares. The prediction is the activation-weighted mean of the
local models of the trustworthy RFs activated above `activation_cutoff`.

One training sample (x, y), inputs divided by norm_in, outputs by norm_out, and for each output:
every RF with w > 0.001 updates (in this order)
- its weighted means of x and y, forgetting with the lambda of its first direction;
- its PLS statistics: each direction r regresses the residual of the previous ones (its target)
  on its projection s_r (taken with the directions before this update); the direction statistic
  behind U_r forgets more slowly (0.9 + 0.1 lambda_r) than those behind P_r and beta_r;
- its error sums (sum w e_cv^2 per direction and sum w e^2), once n_data_1 (1 - lambda_1) > 0.1;
  the newest direction counts in the prediction only once it has seen more than 2 n_dof updates;
- its distance metric (if update_D), by one gradient step on M of the leave-one-out cost
  J = 1/W sum w e_cv^2 / (1 - h)^2 + penalty / n_dof sum D_ij^2. The step is scaled by a
  "transient multiplier" min(1, (sum w e^2 / sum w e_cv^2)^4), which holds young RFs, whose
  cross-validated error is still much larger than their fitting error, back; an entry whose step
  would shrink it by more than 0.1 max|M| keeps its value and halves its learning rate. With
  `meta`, the learning rates follow incremental delta-bar-delta (Sutton 1992) on log alpha, the
  change of log alpha clipped to +-0.1 and log alpha to +-10;
- a new PLS direction, when the newest one lowers the cross-validated error of the one before by
  the factor add_threshold and has seen nearly all (99 %) of the RF's data, and enough of it
  (n (1 - lambda) > 0.5); it starts along the next input axis with sum s^2 = init_S2;
- the forgetting factor of each direction, lambda <- tau_lambda lambda + (1 - tau_lambda)
  final_lambda, and its count n_data <- lambda n_data + 1.
Then, if no RF of that output is activated above w_gen, a new RF is centred on x. It starts from
the metric and learning rates of the most activated RF if that one is trustworthy (more than
2 n_dof updates) and activated above w_gen / 10, else from init_D and init_alpha, and its output
mean starts at y (or at the neighbour's). It learns from the next sample on. Else, if two RFs are
activated above w_prune, the one with the smaller trace of D (the wider one) goes, as the library
does it (its documentation says the narrower; its code has a note that the logic was reversed).

Where the library leaves a gap, this implementation chooses:
- with one input (one PLS direction, never a second), an RF whose direction is still too young
  to count takes as its cross-validated error the residual of its output mean (the library
  reads before its error array there);
- RFs activated below min(0.001, w_gen / 10, w_prune) are not computed to the end: such an
  activation decides nothing (no update, no template, no pruning);
- the receptive fields of all outputs share one stack of arrays (each RF knows its output), so
  one sweep over the stack serves every output; removing an RF moves the last one of the stack
  into its place, which changes only the order in which RFs are visited.
Confidence bounds, Jacobians and the per-RF input variances of the library are not offered.

Learning is sequential by nature (each sample changes the RFs the next one meets), so the update
is a compiled loop over samples and RFs (numba), and so is prediction.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ._tags import FiniteMultiOutputMixin

__all__ = ["LWPR"]

_W_UPDATE = 0.001     # an RF learns from a sample that activates it above this (library value)
_GAUSSIAN, _BISQUARE = 0, 1
_KERNELS = {"gaussian": _GAUSSIAN, "bisquare": _BISQUARE}

# Rows of the per-RF arrays (numba sees module-level ints as constants).
# ints (cap, 3)
_OUT, _NREG, _TRUST = 0, 1, 2
# scal (cap, 2)
_BETA0, _SUM_E2 = 0, 1
# met (cap, 3, d, d): learning rates, their logarithms, the IDBD traces
_ALPHA, _LOGA, _TRACE = 0, 1, 2
# dirs (cap, 9, d): per PLS direction
_LAM, _NDATA, _SUMW, _SS2, _SSY, _BETA, _SECV2, _HH, _RR = range(9)
_N_DIRS = 9
# vecs (cap, 4, d, d): per PLS direction, a vector of length d
_U, _P, _SXY, _SSX = 0, 1, 2, 3


class _Fields:
    """The receptive fields of all outputs, stacked along axis 0; the first `n` rows are used.

    c, mean_x, mdiag : (cap, d)  centre, weighted input mean, diagonal of M (fast distances)
    M : (cap, d, d)  metric factor (upper triangular; only its diagonal when diag_only)
    met : (cap, 3, d, d)  alpha, log alpha, IDBD trace per entry of M
    ints : (cap, 3)  output, directions in use, trustworthy
    scal : (cap, 2)  beta0, sum w e^2
    dirs : (cap, 9, d)  per direction: lambda, n_data, sum w, sum w s^2, sum w s res, beta,
                        sum w e_cv^2, H, r (the last two: statistics of the metric gradient)
    vecs : (cap, 4, d, d)  per direction: U (unit), P (loading), and the sums they come from
    """

    NAMES = ("ints", "scal", "c", "mean_x", "mdiag", "M", "met", "dirs", "vecs")

    def __init__(self, d: int, capacity: int = 16):
        self.d, self.n = d, 0
        self.ints = np.zeros((capacity, 3), np.int64)
        self.scal = np.zeros((capacity, 2))
        self.c = np.zeros((capacity, d))
        self.mean_x = np.zeros((capacity, d))
        self.mdiag = np.zeros((capacity, d))
        self.M = np.zeros((capacity, d, d))
        self.met = np.zeros((capacity, 3, d, d))
        self.dirs = np.zeros((capacity, _N_DIRS, d))
        self.vecs = np.zeros((capacity, 4, d, d))

    @property
    def capacity(self) -> int:
        return len(self.ints)

    def arrays(self) -> list[np.ndarray]:
        return [getattr(self, name) for name in self.NAMES]

    def reserve(self, need: int):
        if need <= self.capacity:
            return
        cap = max(need, 2 * self.capacity)
        for name in self.NAMES:
            a = getattr(self, name)
            b = np.zeros((cap,) + a.shape[1:], a.dtype)
            b[: self.n] = a[: self.n]
            setattr(self, name, b)


# ---------------------------------------------------------------------------- compiled kernel

@njit(cache=True)
def _q_limit(kernel, w_min):
    """The largest q at which the kernel still exceeds w_min (inf: every q does)."""
    if w_min <= 0.0:
        return 4.0 if kernel == _BISQUARE else np.inf
    if kernel == _BISQUARE:
        return 4.0 * (1.0 - math.sqrt(w_min))
    return -2.0 * math.log(w_min)


@njit(cache=True)
def _sq_distance(k, x, c, M, mdiag, diag, q_max, dx):
    """q = |M_k (x - c_k)|^2, filling dx = x - c_k; stops early (returning a value > q_max,
    dx incomplete) once q exceeds q_max, since q only grows row by row. The rows go from the
    last, which needs the last entry of dx only, so that dx is filled as far as needed."""
    d = x.shape[0]
    q = 0.0
    for a in range(d - 1, -1, -1):
        dx[a] = x[a] - c[k, a]
        if diag:
            acc = mdiag[k, a] * dx[a]
        else:
            acc = 0.0
            for b in range(a, d):
                acc += M[k, a, b] * dx[b]
        q += acc * acc
        if q > q_max:
            return q
    return q


@njit(cache=True)
def _init_rf(k, o, t, x, y, init_M, init_alpha, init_lambda, init_S2,
             ints, scal, c, mean_x, mdiag, M, met, dirs, vecs):
    """Row k becomes a new RF of output o centred on x; the RF t >= 0 lends its metric,
    learning rates, number of directions and output mean."""
    d = x.shape[0]
    ints[k, _OUT] = o
    ints[k, _NREG] = ints[t, _NREG] if t >= 0 else min(2, d)
    ints[k, _TRUST] = 0
    scal[k, _BETA0] = scal[t, _BETA0] if t >= 0 else y
    scal[k, _SUM_E2] = 0.0
    for i in range(d):
        c[k, i] = x[i]
        mean_x[k, i] = 0.0
        for j in range(d):
            M[k, i, j] = M[t, i, j] if t >= 0 else init_M[i, j]
            a = met[t, _ALPHA, i, j] if t >= 0 else init_alpha[i, j]
            met[k, _ALPHA, i, j] = a
            met[k, _LOGA, i, j] = math.log(a + 1e-10)
            met[k, _TRACE, i, j] = 0.0
    for i in range(d):
        mdiag[k, i] = M[k, i, i]
    for f in range(_N_DIRS):
        for r in range(d):
            dirs[k, f, r] = 0.0
    for f in range(4):
        for r in range(d):
            for j in range(d):
                vecs[k, f, r, j] = 0.0
    for r in range(ints[k, _NREG]):
        dirs[k, _SS2, r] = init_S2
        dirs[k, _SUMW, r] = 1e-10
        dirs[k, _NDATA, r] = 1e-10
        dirs[k, _LAM, r] = init_lambda
        vecs[k, _U, r, r] = 1.0
        vecs[k, _P, r, r] = 1.0


@njit(cache=True)
def _move_rf(src, dst, ints, scal, c, mean_x, mdiag, M, met, dirs, vecs):
    ints[dst] = ints[src]
    scal[dst] = scal[src]
    c[dst] = c[src]
    mean_x[dst] = mean_x[src]
    mdiag[dst] = mdiag[src]
    M[dst] = M[src]
    met[dst] = met[src]
    dirs[dst] = dirs[src]
    vecs[dst] = vecs[src]


@njit(cache=True)
def _update_rf(k, w, dwdq, ddwdqdq, x, dx, y, prm, ws, wm,
               ints, scal, c, mean_x, mdiag, M, met, dirs, vecs):
    """RF k learns (x, y) at activation w (dwdq, ddwdqdq: derivatives of the kernel in q);
    dx = x - c_k. Scratch: ws (6, d) vectors, wm (4, d, d) matrices.

    Indexing only, no array views: a view costs a reference count, and this runs for every
    activated RF of every sample."""
    (penalty, meta, meta_rate, init_lambda, final_lambda, tau_lambda, init_S2,
     add_threshold, update_D, diag) = prm
    d = x.shape[0]
    R = ints[k, _NREG]
    # ws rows: 0 x - mean, 1 projections s, 2 e_cv, 3 regression targets / input residual
    # wm[0]: input residuals xres[r] after r directions

    # weighted means, forgetting at the rate of the first direction
    swl = dirs[k, _SUMW, 0] * dirs[k, _LAM, 0]
    inv = 1.0 / (swl + w)
    for j in range(d):
        mean_x[k, j] = (swl * mean_x[k, j] + w * x[j]) * inv
        ws[0, j] = x[j] - mean_x[k, j]
        wm[0, 0, j] = ws[0, j]
    scal[k, _BETA0] = (swl * scal[k, _BETA0] + w * y) * inv
    ymz = y - scal[k, _BETA0]

    # projections with the directions as they were, and the errors before this sample
    acc = 0.0
    for r in range(R):
        sr = 0.0
        for j in range(d):
            sr += vecs[k, _U, r, j] * wm[0, r, j]
        ws[1, r] = sr
        if r + 1 < R:
            for j in range(d):
                wm[0, r + 1, j] = wm[0, r, j] - vecs[k, _P, r, j] * sr
        acc += dirs[k, _BETA, r] * sr
        ws[2, r] = ymz - acc
    ws[3, 0] = ymz
    for r in range(R):
        dirs[k, _SUMW, r] = dirs[k, _SUMW, r] * dirs[k, _LAM, r] + w
        if r + 1 < R:
            ws[3, r + 1] = ws[2, r]

    # PLS statistics
    for r in range(R):
        lr = dirs[k, _LAM, r]
        slow = 0.9 + 0.1 * lr
        wt = w * ws[3, r]
        sr = ws[1, r]
        wsr = w * sr
        norm2 = 0.0
        for j in range(d):
            v = vecs[k, _SXY, r, j] * slow + wt * wm[0, r, j]
            vecs[k, _SXY, r, j] = v
            norm2 += v * v
        if norm2 > 1e-24:
            inorm = 1.0 / math.sqrt(norm2)
            for j in range(d):
                vecs[k, _U, r, j] = vecs[k, _SXY, r, j] * inorm
        ss2 = lr * dirs[k, _SS2, r] + wsr * sr
        dirs[k, _SS2, r] = ss2
        ssy = lr * dirs[k, _SSY, r] + wsr * ws[3, r]
        dirs[k, _SSY, r] = ssy
        dirs[k, _BETA, r] = ssy / ss2
        inv = 1.0 / ss2
        for j in range(d):
            v = lr * vecs[k, _SSX, r, j] + wsr * wm[0, r, j]
            vecs[k, _SSX, r, j] = v
            vecs[k, _P, r, j] = v * inv

    # projections with the updated directions; the newest counts once it has seen 2 n_dof
    for j in range(d):
        ws[3, j] = ws[0, j]                  # now the running input residual
    for r in range(R):
        sr = 0.0
        for j in range(d):
            sr += vecs[k, _U, r, j] * ws[3, j]
        ws[1, r] = sr
        for j in range(d):
            ws[3, j] -= vecs[k, _P, r, j] * sr
    n_use = R if dirs[k, _NDATA, R - 1] > 2.0 * d else R - 1
    ypred = 0.0
    for r in range(n_use):
        ypred += dirs[k, _BETA, r] * ws[1, r]
    e_cv_R = ws[2, n_use - 1] if n_use >= 1 else ymz
    e = ymz - ypred

    if dirs[k, _NDATA, 0] * (1.0 - dirs[k, _LAM, 0]) > 0.1:
        scal[k, _SUM_E2] = scal[k, _SUM_E2] * dirs[k, _LAM, R - 1] + w * e * e
        for r in range(R):
            dirs[k, _SECV2, r] = dirs[k, _SECV2, r] * dirs[k, _LAM, r] + w * ws[2, r] * ws[2, r]
    if dirs[k, _NDATA, 0] > 2.0 * d:
        ints[k, _TRUST] = 1

    if update_D:
        _update_metric(k, w, dwdq, ddwdqdq, e_cv_R, e, dx, penalty / d, meta, meta_rate,
                       diag, ws, wm, ints, scal, mdiag, M, met, dirs)

    # one more direction, if the newest pays off and has enough data behind it
    if R < d:
        mse_new = dirs[k, _SECV2, R - 1] / dirs[k, _SUMW, R - 1] + 1e-10
        mse_old = dirs[k, _SECV2, R - 2] / dirs[k, _SUMW, R - 2] + 1e-10
        n_new = dirs[k, _NDATA, R - 1]
        if mse_new < add_threshold * mse_old and n_new > 0.99 * dirs[k, _NDATA, 0] \
                and n_new * (1.0 - dirs[k, _LAM, R - 1]) > 0.5:
            for f in range(_N_DIRS):
                dirs[k, f, R] = 0.0
            for f in range(4):
                for j in range(d):
                    vecs[k, f, R, j] = 0.0
            dirs[k, _SS2, R] = init_S2
            dirs[k, _SUMW, R] = 1e-10
            dirs[k, _LAM, R] = init_lambda
            vecs[k, _U, R, R] = 1.0
            vecs[k, _P, R, R] = 1.0
            R += 1
            ints[k, _NREG] = R

    for r in range(R):
        lr = dirs[k, _LAM, r]
        dirs[k, _NDATA, r] = dirs[k, _NDATA, r] * lr + 1.0
        dirs[k, _LAM, r] = tau_lambda * lr + final_lambda * (1.0 - tau_lambda)


@njit(cache=True)
def _update_metric(k, w, dwdq, ddwdqdq, e_cv, e, dx, pen, meta, meta_rate, diag, ws, wm,
                   ints, scal, mdiag, M, met, dirs):
    """One (meta-)gradient step on M_k of the leave-one-out cost; ws[1]: the projections
    after the update, pen = penalty / n_dof. Scratch: ws[4] (d,), wm[1:4] (d, d)."""
    d = dx.shape[0]
    R = ints[k, _NREG]
    lam0 = dirs[k, _LAM, 0]
    if dirs[k, _NDATA, 0] * (1.0 - lam0) <= 0.1:
        return
    h = 0.0
    for r in range(R):
        if dirs[k, _NDATA, r] * (1.0 - lam0) > 0.1:     # this direction's statistics count
            ws[4, r] = ws[1, r] / dirs[k, _SS2, r]
            h += ws[1, r] * ws[4, r]
        else:
            ws[4, r] = 0.0
    h *= w
    W = dirs[k, _SUMW, 0]
    if R == 1:
        E = dirs[k, _SECV2, 0]
    else:
        E = dirs[k, _SECV2, R - 1] if dirs[k, _NDATA, R - 1] > 2.0 * d \
            else dirs[k, _SECV2, R - 2]
    tm = scal[k, _SUM_E2] / (E + 1e-10)       # the transient multiplier
    tm = min(tm * tm * tm * tm, 1.0)
    e_cv2 = e_cv * e_cv
    dJ1dw = e_cv2 - E / W
    sPse = 0.0
    for r in range(R):
        Ps = ws[4, r]
        dJ1dw -= 2.0 * (e * Ps * dirs[k, _HH, r] + Ps * Ps * dirs[k, _RR, r])
        sPse += ws[1, r] * e * Ps
    dJ1dw /= W
    wW = w / W
    ddJ1dww = 0.0
    if meta:
        ddJ1dww = 2.0 * (e * e * h / w - e_cv2 / W) + E / (W * W)
        for r in range(R):
            Ps = ws[4, r]
            ddJ1dww += 4.0 * (e * Ps / W + Ps * sPse) * dirs[k, _HH, r]
        ddJ1dww /= W

    # gradient (wm[1]) and curvature (wm[2]) of every free entry first, all at the same M:
    # q = |M dx|^2, penalty pen * sum D^2 with D = M^T M (wm[3])
    max_m = 0.0
    if diag:
        for i in range(d):
            m = M[k, i, i]
            max_m = max(max_m, abs(m))
            dq = 2.0 * m * dx[i] * dx[i]
            dwdM = dq * dwdq
            wm[1, i, i] = wW * 4.0 * pen * m * m * m + dwdM * dJ1dw
            if meta:
                d2w = ddwdqdq * dq * dq + 2.0 * dwdq * dx[i] * dx[i]
                wm[2, i, i] = wW * 12.0 * pen * m * m + d2w * dJ1dw + dwdM * dwdM * ddJ1dww
    else:
        for a in range(d):
            for j in range(a, d):
                max_m = max(max_m, abs(M[k, a, j]))
                acc = 0.0
                for b in range(a + 1):
                    acc += M[k, b, a] * M[k, b, j]
                wm[3, a, j] = acc
                wm[3, j, a] = acc
        for i in range(d):
            mdx = 0.0
            mm = 0.0
            for a in range(i, d):
                mdx += M[k, i, a] * dx[a]
                mm += M[k, i, a] * M[k, i, a]
            for j in range(i, d):
                dq = 2.0 * mdx * dx[j]
                mD = 0.0
                for a in range(i, d):
                    mD += M[k, i, a] * wm[3, a, j]
                dwdM = dq * dwdq
                wm[1, i, j] = wW * 4.0 * pen * mD + dwdM * dJ1dw
                if meta:
                    d2J2 = 4.0 * pen * (wm[3, j, j] + mm + M[k, i, j] * M[k, i, j])
                    d2w = ddwdqdq * dq * dq + 2.0 * dwdq * dx[j] * dx[j]
                    wm[2, i, j] = wW * d2J2 + d2w * dJ1dw + dwdM * dwdM * ddJ1dww
    for i in range(d):
        for j in range(i, d):
            if diag and j != i:
                continue
            g = wm[1, i, j]
            if meta:
                inc = min(max(meta_rate * tm * g * met[k, _TRACE, i, j], -0.1), 0.1)
                b = min(max(met[k, _LOGA, i, j] - inc, -10.0), 10.0)
                met[k, _LOGA, i, j] = b
                alpha = math.exp(b)
                met[k, _ALPHA, i, j] = alpha
                met[k, _TRACE, i, j] = met[k, _TRACE, i, j] \
                    * max(1.0 - alpha * wm[2, i, j] * tm, 0.0) - alpha * tm * g
            step = met[k, _ALPHA, i, j] * tm * g
            if step > 0.1 * max_m:           # too large a shrink: no step, a slower rate
                met[k, _ALPHA, i, j] *= 0.5
            else:
                M[k, i, j] -= step
    for i in range(d):
        mdiag[k, i] = M[k, i, i]
    for r in range(R):
        if dirs[k, _NDATA, r] * (1.0 - lam0) > 0.1:
            sr = ws[1, r]
            lr = dirs[k, _LAM, r]
            dirs[k, _HH, r] = lr * dirs[k, _HH, r] + (w / (1.0 - h)) * sr * e_cv * tm
            dirs[k, _RR, r] = lr * dirs[k, _RR, r] + (w * w * e_cv2 / (1.0 - h)) * sr * sr * tm


@njit(cache=True)
def _trace_D(M, k, diag):
    t = 0.0
    d = M.shape[1]
    for i in range(d):
        for j in range(i, d):
            if diag and j != i:
                continue
            t += M[k, i, j] * M[k, i, j]
    return t


@njit(cache=True)
def _learn(X, Y, n, n_out, kernel, w_gen, w_prune, init_M, init_alpha, prm,
           ints, scal, c, mean_x, mdiag, M, met, dirs, vecs):
    """Learn the samples of X (n_samples, d), Y (n_samples, n_out) in order, starting with n
    RFs. Stops early when the arrays might not hold the RFs of one more sample; returns
    (samples learned, RFs)."""
    init_lambda, init_S2, diag = prm[3], prm[6], prm[9]
    d = X.shape[1]
    cap = ints.shape[0]
    dx = np.empty(d)
    ws = np.zeros((6, d))
    wm = np.zeros((4, d, d))
    w1 = np.empty(n_out)
    w2 = np.empty(n_out)
    i1 = np.empty(n_out, np.int64)
    i2 = np.empty(n_out, np.int64)
    drop = np.empty(n_out, np.int64)
    # activations below this decide nothing: no update, no template, no pruning
    q_max = _q_limit(kernel, min(_W_UPDATE, 0.1 * w_gen, w_prune))
    for i in range(X.shape[0]):
        if n + n_out > cap:
            return i, n
        x = X[i]
        for o in range(n_out):
            w1[o], w2[o], i1[o], i2[o] = 0.0, 0.0, -1, -1
        for k in range(n):
            q = _sq_distance(k, x, c, M, mdiag, diag, q_max, dx)
            if q > q_max:
                continue
            if kernel == _BISQUARE:
                t = 1.0 - 0.25 * q
                w, dwdq, ddwdqdq = t * t, -0.5 * t, 0.125
            else:
                w = math.exp(-0.5 * q)
                dwdq, ddwdqdq = -0.5 * w, 0.25 * w
            o = ints[k, _OUT]
            if w > w1[o]:
                w2[o], i2[o] = w1[o], i1[o]
                w1[o], i1[o] = w, k
            elif w > w2[o]:
                w2[o], i2[o] = w, k
            if w > _W_UPDATE:
                _update_rf(k, w, dwdq, ddwdqdq, x, dx, Y[i, o], prm, ws, wm,
                           ints, scal, c, mean_x, mdiag, M, met, dirs, vecs)
        nd = 0
        for o in range(n_out):
            if w1[o] <= w_gen:
                t = i1[o] if (w1[o] > 0.1 * w_gen and ints[i1[o], _TRUST] == 1) else -1
                _init_rf(n, o, t, x, Y[i, o], init_M, init_alpha, init_lambda, init_S2,
                         ints, scal, c, mean_x, mdiag, M, met, dirs, vecs)
                n += 1
            elif w2[o] > w_prune:
                # the library keeps the RF with the larger trace of D, the narrower one
                a, b = i1[o], i2[o]
                drop[nd] = a if _trace_D(M, a, diag) < _trace_D(M, b, diag) else b
                nd += 1
        for j in range(nd):
            # from the back, so that no row still to drop is moved
            top = j
            for jj in range(j + 1, nd):
                if drop[jj] > drop[top]:
                    top = jj
            k = drop[top]
            drop[top] = drop[j]
            drop[j] = k
            n -= 1
            if k != n:
                _move_rf(n, k, ints, scal, c, mean_x, mdiag, M, met, dirs, vecs)
    return X.shape[0], n


@njit(cache=True)
def _predict(Xn, n_out, kernel, diag, cutoff, ints, mean_x, c, mdiag, M, scal, dirs, vecs):
    """Predictions and the summed activation of the contributing RFs, both (n, n_out), at
    normalized queries Xn (n, d), over the K RFs given (first K rows). Only trustworthy RFs
    activated above cutoff contribute; where none does, both are 0."""
    n, d = Xn.shape
    K = ints.shape[0]
    q_max = _q_limit(kernel, cutoff)
    Y = np.zeros((n, n_out))
    S = np.zeros((n, n_out))
    dx = np.empty(d)
    z = np.empty(d)
    for i in range(n):
        x = Xn[i]
        for k in range(K):
            if ints[k, _TRUST] == 0:
                continue
            q = _sq_distance(k, x, c, M, mdiag, diag, q_max, dx)
            if q > q_max:
                continue
            w = math.exp(-0.5 * q) if kernel == _GAUSSIAN else (1.0 - 0.25 * q) ** 2
            if w <= cutoff:
                continue
            R = ints[k, _NREG]
            if dirs[k, _NDATA, R - 1] <= 2.0 * d:
                R -= 1
            yk = scal[k, _BETA0]
            for j in range(d):
                z[j] = x[j] - mean_x[k, j]
            for r in range(R):
                sr = 0.0
                for j in range(d):
                    sr += z[j] * vecs[k, _U, r, j]
                yk += dirs[k, _BETA, r] * sr
                for j in range(d):
                    z[j] -= sr * vecs[k, _P, r, j]
            o = ints[k, _OUT]
            Y[i, o] += w * yk
            S[i, o] += w
        for o in range(n_out):
            if S[i, o] > 0.0:
                Y[i, o] /= S[i, o]
    return Y, S


# ---------------------------------------------------------------------------- estimator

def _as_matrix(value, d: int, name: str) -> np.ndarray:
    """A scalar, a length-d diagonal or a (d, d) matrix, as a (d, d) array."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = a * np.eye(d)
    elif a.shape == (d,):
        a = np.diag(a)
    elif a.shape != (d, d):
        raise ValueError(f"{name} must be a scalar, a length-{d} diagonal or a ({d}, {d}) "
                         f"matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a


def _as_scale(value, data: np.ndarray, name: str) -> np.ndarray:
    """Per-column normalization: given, or the data's spread (1 where the data do not vary)."""
    d = data.shape[1]
    if value is None:
        spread = np.ptp(data, axis=0) if name == "norm_in" else np.std(data, axis=0)
        return np.where(spread > 0, spread, 1.0)
    a = np.full(d, float(value)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if a.shape != (d,) or not np.all(np.isfinite(a)) or not np.all(a > 0):
        raise ValueError(f"{name} must be None, a positive scalar or {d} positive values, "
                         f"got {value!r}")
    return a


class LWPR(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """LWPR as in the reference library (Klanke, Vijayakumar & Schaal 2008), with its defaults.

    X : (n_samples, n_dof) inputs (joint angles in rad); y : (n_samples,) or (n_samples, n_out).
    Inputs are divided by `norm_in_` and outputs by `norm_out_` before learning, so `init_D`,
    `init_alpha` and `penalty` are in normalized units. Each output has its own receptive fields.

    A query is a *miss* for an output when no trustworthy RF of that output activates above
    `activation_cutoff` (thesis Table 7.3: "no prediction could be made"). Like the library, the
    model then predicts 0 for that output; `predict(X, return_misses=True)` says where.

    Parameters
    ----------
    init_D : float, (n_dof,) or (n_dof, n_dof) array, default 25.0
        Distance metric of a new RF that has no trustworthy neighbour to copy it from (normalized
        inputs); a scalar means init_D * I, a vector a diagonal. Must be symmetric positive
        definite, and diagonal when `diag_only`.
    init_alpha : float or (n_dof, n_dof) array, default 50.0
        Learning rate of the gradient step on each entry of M (the start value when `meta`).
    penalty : float, default 1e-6
        Weight gamma of the penalty gamma / n_dof * sum_ij D_ij^2 that keeps RFs from shrinking
        without bound.
    meta : bool, default False
        Adapt the learning rates of M by incremental delta-bar-delta (Sutton 1992).
    meta_rate : float, default 250.0
        Learning rate of the log learning rates when `meta`.
    w_gen : float, default 0.1
        A sample that activates no RF of an output above w_gen creates an RF there; in (0, 1).
    w_prune : float, default 1.0
        When a sample activates two RFs of an output above w_prune, the wider one (smaller trace
        of D, as in the library's code) is removed. 1.0 disables pruning.
    init_lambda, final_lambda, tau_lambda : float, defaults 0.999, 0.99999, 0.9999
        Forgetting factor of a new PLS direction, its limit, and the annealing rate:
        lambda <- tau * lambda + (1 - tau) * final_lambda at every update of the direction.
    init_S2 : float, default 1e-10
        Sum of squared projections a new PLS direction starts with (its first slope divides by
        it); > 0.
    add_threshold : float, default 0.5
        An RF adds a PLS direction when its newest one lowers the cross-validated error of the
        one before enough: mse_R / mse_{R-1} < add_threshold (with the data checks in the module
        notes); > 0.
    kernel : {"gaussian", "bisquare"}, default "gaussian"
        exp(-q/2), or (1 - q/4)^2 for q < 4 and 0 beyond, with q = (x - c)^T D (x - c).
    diag_only : bool, default True
        Adapt only the diagonal of M (axis-aligned kernels).
    update_D : bool, default True
        Adapt the distance metrics at all; False keeps every RF at the metric it was born with.
    norm_in : None, float or (n_dof,) array, default 1.0
        Input scales, as the library's (default 1: none). Distances are taken after the
        division, so norm_in and init_D are one tuning parameter; the library's documentation
        advises the expected range of each input. None: the range of each column at the first
        fit or partial_fit (1 where the column is constant). An RF predicts only after more
        than 2 n_dof updates; in many dimensions, RFs narrow in every one of them see too few
        samples for that and every query misses: 12 inputs uniform in +-0.79 (4), +-0.25 (4)
        and +-1 (4), 1,831 samples x 3 passes, init_D 25 missed on 100 % of the queries with
        norm_in = 1 and on 17 % with norm_in = None.
    norm_out : None, float or (n_out,) array, default 1.0
        Output scales, as the library's. They set the balance of the fit term against the
        penalty in the metric's cost. None: the standard deviation of each output at the first
        call (1 where constant).
    activation_cutoff : float, default 0.001
        Only RFs activated above this contribute to a prediction (the library's prediction
        cutoff, 0.001 in its examples); in [0, 1). An RF learns from a sample that activates it
        above 0.001 whatever this value, as in the library.
    n_passes : int, default 3
        Passes over the data in `fit`; the papers present a training set many times.
    shuffle : bool, default True
        Present the samples of each pass of `fit` in a random order; `partial_fit` keeps the
        given order, as the data of a robot arrive.
    random_state : None, int or numpy.random.Generator/RandomState, default None
        Seed of the shuffling; nothing else is random.

    Attributes
    ----------
    n_receptive_fields_ : list of int
        RFs per output dimension.
    n_params_ : int
        Fitted numbers the model holds, over the RFs of all outputs: per RF its centre (n_dof),
        the free entries of M (n_dof, or n_dof (n_dof + 1) / 2 with a full metric), its input
        mean (n_dof) and output mean (1), and per PLS direction in use U, P (n_dof each) and the
        slope beta (1).
    n_features_in_ : int
    n_outputs_ : int
    norm_in_ : (n_dof,) array
    norm_out_ : (n_out,) array
    n_updates_ : int
        Samples learned so far (a sample seen in three passes counts three times).
    fields_ : the receptive fields, stacked arrays (see `_Fields`)
    """

    _parameter_constraints: dict = {
        "init_D": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "init_alpha": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "penalty": [Interval(Real, 0, None, closed="left")],
        "meta": ["boolean"],
        "meta_rate": [Interval(Real, 0, None, closed="neither")],
        "w_gen": [Interval(Real, 0, 1, closed="neither")],
        "w_prune": [Interval(Real, 0, 1, closed="right")],
        "init_lambda": [Interval(Real, 0, 1, closed="right")],
        "final_lambda": [Interval(Real, 0, 1, closed="right")],
        "tau_lambda": [Interval(Real, 0, 1, closed="both")],
        "init_S2": [Interval(Real, 0, None, closed="neither")],
        "add_threshold": [Interval(Real, 0, None, closed="neither")],
        "kernel": [StrOptions(set(_KERNELS))],
        "diag_only": ["boolean"],
        "update_D": ["boolean"],
        "norm_in": [None, Interval(Real, 0, None, closed="neither"), "array-like"],
        "norm_out": [None, Interval(Real, 0, None, closed="neither"), "array-like"],
        "activation_cutoff": [Interval(Real, 0, 1, closed="left")],
        "n_passes": [Interval(Integral, 1, None, closed="left")],
        "shuffle": ["boolean"],
        "random_state": ["random_state"],
    }

    def __init__(self, init_D=25.0, init_alpha=50.0, penalty=1e-6, meta=False, meta_rate=250.0,
                 w_gen=0.1, w_prune=1.0, init_lambda=0.999, final_lambda=0.99999,
                 tau_lambda=0.9999, init_S2=1e-10, add_threshold=0.5, kernel="gaussian",
                 diag_only=True, update_D=True, norm_in=1.0, norm_out=1.0,
                 activation_cutoff=0.001, n_passes=3, shuffle=True, random_state=None):
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.penalty = penalty
        self.meta = meta
        self.meta_rate = meta_rate
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.init_lambda = init_lambda
        self.final_lambda = final_lambda
        self.tau_lambda = tau_lambda
        self.init_S2 = init_S2
        self.add_threshold = add_threshold
        self.kernel = kernel
        self.diag_only = diag_only
        self.update_D = update_D
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.activation_cutoff = activation_cutoff
        self.n_passes = n_passes
        self.shuffle = shuffle
        self.random_state = random_state

    # ------------------------------------------------------------------ parameters

    def _initial_metric(self, d: int):
        """init_D and init_alpha for n_dof = d, checked: the initial M and the learning rates,
        both (d, d)."""
        D = _as_matrix(self.init_D, d, "init_D")
        if not np.allclose(D, D.T):
            raise ValueError(f"init_D must be symmetric, got {self.init_D!r}")
        try:
            M = np.linalg.cholesky(D).T        # upper triangular, D = M^T M
        except np.linalg.LinAlgError:
            raise ValueError(f"init_D must be positive definite, got {self.init_D!r}") from None
        if self.diag_only and np.any(D != np.diag(np.diag(D))):
            raise ValueError(f"init_D must be diagonal when diag_only=True, got {self.init_D!r}")
        alpha = np.asarray(self.init_alpha, dtype=float)
        if alpha.ndim == 0:
            alpha = np.full((d, d), float(alpha))
        if alpha.shape != (d, d) or not np.all(np.isfinite(alpha)) \
                or not np.all(alpha[np.triu_indices(d)] > 0):
            raise ValueError(f"init_alpha must be a positive scalar or a ({d}, {d}) array with a "
                             f"positive upper triangle, got {self.init_alpha!r}")
        return np.ascontiguousarray(M), np.ascontiguousarray(alpha)

    # ------------------------------------------------------------------ learning

    def _start(self, X, Y):
        self._initial_metric(X.shape[1])
        self.norm_in_ = _as_scale(self.norm_in, X, "norm_in")
        self.norm_out_ = _as_scale(self.norm_out, Y, "norm_out")
        self.n_outputs_ = Y.shape[1]
        self.fields_ = _Fields(X.shape[1])
        self.n_updates_ = 0

    def _validate(self, X, y, reset):
        X, y = validate_data(self, X, y, reset=reset, multi_output=True, y_numeric=True,
                             dtype=np.float64)
        Y = y.reshape(len(y), -1)
        if reset:
            self._y_1d = y.ndim == 1
        elif Y.shape[1] != self.n_outputs_:
            raise ValueError(f"y has {Y.shape[1]} outputs, but LWPR was fitted with "
                             f"{self.n_outputs_}")
        return X, Y

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Forget everything, then learn (X, y) in `n_passes` passes; returns self.

        X : (n_samples, n_dof), y : (n_samples,) or (n_samples, n_out)."""
        X, Y = self._validate(X, y, reset=True)
        self._start(X, Y)
        rng = check_random_state(self.random_state)
        for _ in range(self.n_passes):
            order = rng.permutation(len(X)) if self.shuffle else np.arange(len(X))
            self._learn(X[order], Y[order])
        return self

    @_fit_context(prefer_skip_nested_validation=True)
    def partial_fit(self, X, y):
        """Learn (X, y) once, sample by sample in the given order; the first call initializes.

        X : (n_samples, n_dof), y : (n_samples,) or (n_samples, n_out). Returns self."""
        first = not hasattr(self, "fields_")
        X, Y = self._validate(X, y, reset=first)
        if first:
            self._start(X, Y)
        self._learn(X, Y)
        return self

    def _learn(self, X, Y):
        F = self.fields_
        init_M, init_alpha = self._initial_metric(X.shape[1])
        Xn = np.ascontiguousarray(X / self.norm_in_)
        Yn = np.ascontiguousarray(Y / self.norm_out_)
        prm = (float(self.penalty), bool(self.meta), float(self.meta_rate),
               float(self.init_lambda), float(self.final_lambda), float(self.tau_lambda),
               float(self.init_S2), float(self.add_threshold), bool(self.update_D),
               bool(self.diag_only))
        done = 0
        while done < len(Xn):
            F.reserve(F.n + 4 * self.n_outputs_ + F.n // 2)
            k, F.n = _learn(Xn[done:], Yn[done:], F.n, self.n_outputs_, _KERNELS[self.kernel],
                            float(self.w_gen), float(self.w_prune), init_M, init_alpha, prm,
                            *F.arrays())
            done += k
        self.n_updates_ += len(X)
        self.n_params_ = self._count_params()

    def _count_params(self) -> int:
        F, d = self.fields_, self.fields_.d
        metric = d if self.diag_only else d * (d + 1) // 2
        directions = int(F.ints[: F.n, _NREG].sum())
        return F.n * (2 * d + metric + 1) + directions * (2 * d + 1)

    # ------------------------------------------------------------------ prediction

    def _predict_normalized(self, Xn):
        """Normalized predictions and the summed activation of the contributing RFs, both
        (n, n_out)."""
        F, K = self.fields_, self.fields_.n
        return _predict(np.ascontiguousarray(Xn), self.n_outputs_, _KERNELS[self.kernel],
                        bool(self.diag_only), float(self.activation_cutoff), F.ints[:K],
                        F.mean_x[:K], F.c[:K], F.mdiag[:K], F.M[:K], F.scal[:K], F.dirs[:K],
                        F.vecs[:K])

    def predict(self, X, return_misses=False):
        """Predictions (n_samples,) or (n_samples, n_out), shaped like the y of fit.

        X : (n_samples, n_dof). Where no trustworthy RF of an output activates above
        `activation_cutoff` (a miss) that output is 0. With return_misses=True, returns
        (predictions, misses), the boolean miss mask shaped like the predictions;
        `misses.any(axis=1)` marks the queries that miss for some output."""
        check_is_fitted(self, "fields_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        Yn, support = self._predict_normalized(X / self.norm_in_)
        Y = Yn * self.norm_out_
        misses = support <= 0.0
        if self._y_1d:
            Y, misses = Y[:, 0], misses[:, 0]
        return (Y, misses) if return_misses else Y

    @property
    def n_receptive_fields_(self) -> list[int]:
        check_is_fitted(self, "fields_")
        F = self.fields_
        return np.bincount(F.ints[: F.n, _OUT], minlength=self.n_outputs_).tolist()
