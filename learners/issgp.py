"""Incremental sparse spectrum Gaussian process regression (I-SSGP; beyond the thesis), after
Gijsberts & Metta (2013), "Real-time model learning using Incremental Sparse Spectrum Gaussian
Process Regression", Neural Networks 41.

The squared-exponential kernel is approximated by D random Fourier features (Rahimi & Recht;
Lázaro-Gredilla et al.'s sparse spectrum GP): phi(x) = signal / sqrt(D) [cos(W^T x), sin(W^T x)],
with the frequencies W (n_features_in, D) drawn once from N(0, diag(1 / length_scale^2)). The
GP's posterior mean is then ridge regression on the 2D features,
w = (Phi^T Phi + noise^2 I)^-1 Phi^T y,
which I-SSGP learns sample by sample by recursive least squares: the upper Cholesky factor R of
A = noise^2 I + Phi^T Phi is updated by one rank-1 update per sample (O(D^2), compiled) and
b = Phi^T y accumulated; the weights are two triangular solves. One output or several share
the features and R (one weight column each). After one pass the weights are those of the
batch ridge solution on the same features (tests/test_issgp.py). The solution is linear in y,
so the output's unit does not matter; noise / signal sets the regularisation.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numba import njit
from scipy.linalg import solve_triangular
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X, check_X_y

__all__ = ["ISSGP"]


@njit(cache=True)
def _cholesky_rank1(R, Phi):
    """R (m, m) upper, R^T R += phi phi^T for every row phi of Phi, in place (the classic
    rank-1 update by Givens-like rotations, LINPACK dchud)."""
    m = R.shape[0]
    x = np.empty(m)
    for i in range(Phi.shape[0]):
        x[:] = Phi[i]
        for k in range(m):
            rkk = R[k, k]
            r = math.sqrt(rkk * rkk + x[k] * x[k])
            c = r / rkk
            s = x[k] / rkk
            R[k, k] = r
            for j in range(k + 1, m):
                R[k, j] = (R[k, j] + s * x[j]) / c
                x[j] = c * x[j] - s * R[k, j]


# A batch of at least this many samples per row of R (2D) updates R by one factorization of
# R^T R + Phi^T Phi (BLAS: about n m^2 + m^3 / 3 flops, m = 2D) instead of n rank-1 updates
# (n m^2 scalar steps with a division each): the same factor, up to rounding (the upper
# Cholesky factor with a positive diagonal is unique). Measured on one core at D = 300 with
# 10,000 samples: 0.4 s against 4.8 s (`make bench` new-baselines). Online protocols hand
# partial_fit one sample or a small batch at a time, and keep the rank-1 update.
DIRECT_UPDATE_SHARE = 0.5


def _cholesky_direct(R, Phi):
    """The upper factor of R^T R + Phi^T Phi (R (m, m) upper, Phi (n, m)), by one Cholesky."""
    from scipy.linalg import blas, cholesky

    A = blas.dsyrk(1.0, Phi, trans=1, lower=0)        # Phi^T Phi, upper triangle
    A += blas.dsyrk(1.0, R, trans=1, lower=0)         # R^T R, upper triangle
    return cholesky(A, lower=False, overwrite_a=True, check_finite=False)


class ISSGP(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """I-SSGP: random Fourier features by recursive least squares (Gijsberts & Metta 2013).

    Incremental sparse spectrum GP regression; `partial_fit` for online learning.

    Parameters
    ----------
    n_features : int, default 200
        D, the number of random frequencies (2D features).
    length_scale : float or array-like (n_features_in,), default 1.0
        The squared-exponential kernel's length scales, in the inputs' units (rad).
    signal : float, default 1.0
        The kernel's signal standard deviation (scales the features).
    noise : float, default 0.1
        The noise standard deviation: noise^2 is the ridge on the features.
    random_state : int, default 0
        Seeds the frequencies.

    Attributes
    ----------
    frequencies_ : (n_features_in, D); cholesky_ : (2D, 2D) upper factor; weights_ :
    (2D, n_outputs); n_samples_seen_.
    """

    _parameter_constraints: dict = {
        "n_features": [Interval(Integral, 1, None, closed="left")],
        "length_scale": [Interval(Real, 0.0, None, closed="neither"), "array-like"],
        "signal": [Interval(Real, 0.0, None, closed="neither")],
        "noise": [Interval(Real, 0.0, None, closed="neither")],
        "random_state": [Interval(Integral, 0, None, closed="left")],
    }

    def __init__(self, n_features=200, length_scale=1.0, signal=1.0, noise=0.1, random_state=0):
        self.n_features = n_features
        self.length_scale = length_scale
        self.signal = signal
        self.noise = noise
        self.random_state = random_state

    def _scales(self, d: int) -> np.ndarray:
        ell = np.asarray(self.length_scale, float).ravel()
        if ell.size == 1:
            ell = np.full(d, float(ell[0]))
        if ell.shape != (d,) or not (np.isfinite(ell).all() and (ell > 0).all()):
            raise ValueError(f"length_scale must be one positive number or {d} of them (one "
                             f"per input), got {self.length_scale!r}")
        return ell

    def features(self, X) -> np.ndarray:
        """The (n_samples, 2D) random Fourier features of validated X."""
        Z = X @ self.frequencies_
        return self.signal / math.sqrt(self.n_features) * np.hstack([np.cos(Z), np.sin(Z)])

    def _start(self, d: int, n_out: int):
        rng = np.random.default_rng(self.random_state)
        self.frequencies_ = rng.standard_normal((d, int(self.n_features))) / self._scales(d)[:, None]
        m = 2 * int(self.n_features)
        self.cholesky_ = np.eye(m) * float(self.noise)
        self.projections_ = np.zeros((m, n_out))   # b = Phi^T y
        self.n_samples_seen_ = 0

    def fit(self, X, y):
        """One pass of the recursive update over (X, y) from the prior."""
        for attr in ("frequencies_", "cholesky_", "projections_", "weights_"):
            self.__dict__.pop(attr, None)
        return self.partial_fit(X, y)

    def partial_fit(self, X, y):
        """Learn the samples in order: R's rank-1 updates, b += phi y, new weights."""
        first = not hasattr(self, "cholesky_")
        self._validate_params()
        X, y = check_X_y(self, X, y, first, ensure_min_samples=1)
        if first:
            self._y_1d = y.ndim == 1
        Y = y.reshape(len(y), -1)
        if first:
            self._scales(X.shape[1])
            self._start(X.shape[1], Y.shape[1])
        elif Y.shape[1] != self.projections_.shape[1]:
            raise ValueError(f"y must have {self.projections_.shape[1]} outputs as before, got "
                             f"{Y.shape[1]}")
        Phi = self.features(X)
        if len(Phi) >= DIRECT_UPDATE_SHARE * len(self.cholesky_):
            self.cholesky_ = _cholesky_direct(self.cholesky_, Phi)
        else:
            _cholesky_rank1(self.cholesky_, np.ascontiguousarray(Phi))
        self.projections_ += Phi.T @ Y
        R = self.cholesky_
        self.weights_ = solve_triangular(R, solve_triangular(R, self.projections_, trans="T"))
        self.n_samples_seen_ += len(X)
        return self

    def predict(self, X):
        """The posterior mean (n_samples, n_outputs), or (n_samples,) after a 1-D y."""
        check_is_fitted(self, "weights_")
        X = check_X(self, X)
        out = self.features(X) @ self.weights_
        return out[:, 0] if self._y_1d else out

    @property
    def n_params_(self) -> int:
        """Weights, frequencies and the factor's upper triangle the model holds."""
        check_is_fitted(self, "weights_")
        m = self.cholesky_.shape[0]
        return int(self.weights_.size + self.frequencies_.size + m * (m + 1) // 2)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # a fixed kernel (length scale 1) is not tuned to the checks' standardized data
        tags.regressor_tags.poor_score = True
        return tags
