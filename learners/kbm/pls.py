"""KBM fitted by one-dimensional partial least squares (thesis section 4.2, Alg. 6 and 7)."""
from __future__ import annotations

import math

from numbers import Integral, Real

import numpy as np
from numba import njit
from sklearn.utils._param_validation import Interval, StrOptions

from ..fill import words
from ..linear import ALPHA
from . import FORM, KBMBase


# Reductions (dot products) may be reordered so that they vectorize: the sums then differ from
# numpy's in the last bits, not in their accuracy.
_FAST = {"reassoc", "nsz", "contract"}


@njit(cache=True, fastmath=_FAST)
def _scores(W, x, u, b):
    """u = W x and b = W^T u in one pass over W (P, n): b accumulates row by row."""
    b[:] = 0.0
    for i in range(W.shape[0]):
        w = W[i]
        acc = 0.0
        for j in range(w.shape[0]):
            acc += w[j] * x[j]
        u[i] = acc
        for j in range(w.shape[0]):
            b[j] += acc * w[j]


@njit(cache=True, fastmath=_FAST)
def _deflate_and_score(W, b, bb, x, p, u, b_next):
    """p = W b / bb, W -= p b^T, then u = W x and b_next = W^T u, all in one pass over W."""
    b_next[:] = 0.0
    for i in range(W.shape[0]):
        w = W[i]
        acc = 0.0
        for j in range(w.shape[0]):
            acc += w[j] * b[j]
        pi = acc / bb
        p[i] = pi
        acc = 0.0
        for j in range(w.shape[0]):
            w[j] -= pi * b[j]
            acc += w[j] * x[j]
        u[i] = acc
        for j in range(w.shape[0]):
            b_next[j] += acc * w[j]


def pls1(W: np.ndarray, x: np.ndarray, e_max: float, k_max: int):
    """Alg. 6 on one output: W (n_params, n_samples) basis, x (n_samples,). Returns the
    projections u (k, n_params), p (k, n_params), regression factors q (k,) and the mean
    absolute residual after each step. Stops when it falls to e_max or after k_max steps.
    Inputs are not centred: the algorithm does that implicitly (thesis, after Eq. 4.7).

    Each step is u = W x, b = W^T u, q = x.b / b.b, x -= q b, p = W b / b.b, W -= p b^T. The
    deflation of W and the products with W are what it costs (P n per pass over W); they run
    as one compiled pass per step (the scores of the next step computed from each deflated
    row while it is in cache) instead of six numpy passes and a P x n temporary."""
    W = np.array(W, dtype=float, order="C")
    x = x.astype(float).copy()
    P, n = W.shape
    us, ps, qs, errors = [], [], [], []
    scale = np.abs(x).max() or 1.0
    # e_max = 0 asks for the least-squares solution: stop once the residual is round-off
    floor = max(e_max, 1e-13 * float(np.abs(x).mean()))
    u, b = np.empty(P), np.empty(n)
    _scores(W, x, u, b)
    for _ in range(k_max):
        if np.abs(x).mean() <= floor:
            break
        bb = b @ b
        # a vanishing score means the remaining residual is orthogonal to the basis left
        if bb <= (1e-13 * scale) ** 2 * len(x):
            break
        q = (x @ b) / bb
        x -= q * b
        p, u_next, b_next = np.empty(P), np.empty(P), np.empty(n)
        _deflate_and_score(W, b, bb, x, p, u_next, b_next)
        us.append(u)
        ps.append(p)
        qs.append(q)
        errors.append(float(np.abs(x).mean()))
        u, b = u_next, b_next
    return np.array(us), np.array(ps), np.array(qs), errors


def reconstruct(us: np.ndarray, ps: np.ndarray, qs: np.ndarray, n_params: int) -> np.ndarray:
    """Alg. 7: the control-net coordinates (n_params,) that the projections amount to.

    W_k = I - sum_{j<k} p_j b_j^T is kept in this factored form, never as an n_params^2 matrix:
    W_k^T u = u - sum_j b_j (p_j . u)."""
    k = len(qs)
    bs = np.zeros((k, n_params))
    c = np.zeros(n_params)
    for i in range(k):
        b = us[i] - bs[:i].T @ (ps[:i] @ us[i])
        bs[i] = b
        c += qs[i] * b
    return c


# Fill words (learners.fill) a harness replaces by the measured noise before fitting; accepted
# as parameter values, refused by fit.
FILLED_IN = words("measured-noise", "measured-noise-max", "measured-noise-per-coordinate")


class KBMPartialLeastSquares(KBMBase):
    """KBM fitted by PLS-1 per output dimension with control-net reconstruction (Alg. 6, 7).

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle of the control net (rad), as for kbm-llms; cos(alpha) must not vanish.
    form : {"alpha", "spline"}, default "alpha"
        Basis form, as for kbm-llms.
    e_max : float or array-like of shape (n_outputs,), default 0.0
        Stop projecting an output dimension once the mean absolute training residual falls to
        this value (in the output's unit, m for positions); an array gives each output its own
        threshold (Fig. 6.7b's "mean prediction error for each coordinate" read as one e_max
        per coordinate), a float one for all. 0 runs to k_max: the least-squares solution when
        n_samples >= 3**n_dof. The thesis sets it to the per-coordinate error the sensor noise
        causes (38 mm for sigma = 3 deg, Fig. 6.7a). The fill words "measured-noise",
        "measured-noise-max" and "measured-noise-per-coordinate" (learners.fill) stand for that
        number (pooled, the largest coordinate's, or one per coordinate) until the harness
        fills it in; fit refuses them.
    k_max : int or None, default None
        Most projections per output dimension; None means 3**n_dof.
    """

    _parameter_constraints = {
        "alpha": ALPHA, "form": FORM,
        "e_max": [Interval(Real, 0.0, math.inf, closed="left"), "array-like",
                  StrOptions(FILLED_IN)],
        "k_max": [Interval(Integral, 1, None, closed="left"), None],
    }

    def __init__(self, alpha: float = math.pi / 4, form: str = "alpha", e_max: float = 0.0,
                 k_max: int | None = None):
        self.alpha = alpha
        self.form = form
        self.e_max = e_max
        self.k_max = k_max

    def _thresholds(self, n_out: int) -> np.ndarray:
        """e_max per output (n_out,): a float broadcast, an array checked for its length."""
        if isinstance(self.e_max, str):
            raise ValueError(f"e_max={self.e_max!r} must be filled in with a number before fit "
                             "(the measured noise of the training data)")
        e = np.asarray(self.e_max, dtype=float)
        if e.ndim == 0:
            e = np.full(n_out, float(e))
        if e.shape != (n_out,):
            raise ValueError(f"e_max must be a float or have one value per output ({n_out}), "
                             f"got shape {e.shape}")
        if not (np.isfinite(e) & (e >= 0)).all():
            raise ValueError(f"e_max must be finite and >= 0, got {self.e_max!r}")
        return e

    def fit(self, X, y):
        X, Y = self._validate_fit(X, y)
        e_max = self._thresholds(Y.shape[1])
        W = self._design(X).T
        n_params = W.shape[0]
        k_max = n_params if self.k_max is None else min(int(self.k_max), n_params)
        C = np.empty((n_params, Y.shape[1]))
        self.n_projections_, self.training_error_ = [], []
        for j in range(Y.shape[1]):
            us, ps, qs, errors = pls1(W, Y[:, j], float(e_max[j]), k_max)
            C[:, j] = reconstruct(us, ps, qs, n_params)
            self.n_projections_.append(len(qs))
            self.training_error_.append(errors[-1] if errors else float(np.abs(Y[:, j]).mean()))
        self.control_points_ = C
        return self

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # a capped number of projections is a deliberate under-fit, not a failure to fit
        e_max = self.e_max if isinstance(self.e_max, str) else np.asarray(self.e_max, float)
        tags.regressor_tags.poor_score = self.k_max is not None or bool(
            isinstance(e_max, str) or (e_max > 0).any())
        return tags
