"""Gaussian mixture regression (thesis section 2.3.5, Eqs. 2.8-2.10).

A Gaussian mixture is fitted by expectation maximization to the joint vectors (x, y) of inputs
and outputs; a prediction conditions every component on the input (Eq. 2.10) and mixes the
conditional means with the posterior weights of the components given x (Eq. 2.8).

Eq. 2.10 as printed has lost an inverse in the covariance: the conditional covariance of a
Gaussian is Sigma_yy - Sigma_yx Sigma_xx^-1 Sigma_xy; that is what is computed here.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from scipy.special import logsumexp
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.mixture import GaussianMixture
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ._tags import FiniteMultiOutputMixin

__all__ = ["GaussianMixtureRegression"]


class GaussianMixtureRegression(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Gaussian mixture regression: EM on joint (x, y), prediction E[y | x] (thesis Eq. 2.10).

    X are joint angles in rad, (n_samples, n_dof); y are outputs in SI units, (n_samples,) or
    (n_samples, n_outputs). EM is scikit-learn's `GaussianMixture` on the stacked vectors
    [x, y] of dimension n_dof + n_outputs.

    Parameters
    ----------
    n_components : int, default 10
        Number of Gaussians; the thesis's Fig. 2.16 uses ten. It must not exceed n_samples.
    covariance_type : {"full"}, default "full"
        Only full covariances carry the input-output coupling that conditioning needs.
    reg_covar : float, default 1e-6
        Added to the diagonal of every covariance by EM (in the squared units of the data) so
        that a component sitting on a lower-dimensional manifold stays invertible; it biases the
        regression slope by about reg_covar / var(x), 0 gives the exact maximum-likelihood fit.
    max_iter : int, default 200
        EM iterations per initialization.
    n_init : int, default 1
        Number of EM initializations; the best likelihood is kept.
    random_state : int, RandomState or None, default 0
        Seed of the k-means initialization of EM; the default keeps fits deterministic.

    Attributes
    ----------
    mixture_ : GaussianMixture
        The fitted mixture on [x, y].
    n_outputs_ : int
        Width of y.
    n_iter_ : int
        EM iterations of the best initialization.
    """

    _parameter_constraints = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        # only full covariances carry the input-output coupling that conditioning needs
        "covariance_type": [StrOptions({"full"})],
        "reg_covar": [Interval(Real, 0.0, math.inf, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "n_init": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(self, n_components: int = 10, covariance_type: str = "full",
                 reg_covar: float = 1e-6, max_iter: int = 200, n_init: int = 1,
                 random_state=0):
        self.n_components = n_components
        self.covariance_type = covariance_type
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.n_init = n_init
        self.random_state = random_state

    def fit(self, X, y):
        """Fit the mixture to [X, y]; X (n_samples, n_dof), y (n_samples,) or (n_samples, n_out)."""
        self._validate_params()
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        self._y_1d = y.ndim == 1
        Y = y.reshape(len(y), -1)
        if len(X) < self.n_components:
            raise ValueError(f"n_components = {self.n_components} needs at least as many samples, "
                             f"got n_samples = {len(X)}")
        self.mixture_ = GaussianMixture(
            n_components=self.n_components, covariance_type="full", reg_covar=self.reg_covar,
            max_iter=self.max_iter, n_init=self.n_init, random_state=self.random_state,
        ).fit(np.hstack([X, Y]))
        self.n_outputs_ = Y.shape[1]
        self.n_iter_ = self.mixture_.n_iter_
        self._condition()
        return self

    def _condition(self):
        """Per-component pieces of Eq. 2.10 that do not depend on x, (K, ...) arrays."""
        d = self.n_features_in_
        mu, S = self.mixture_.means_, self.mixture_.covariances_
        Sxx, Sxy, Syy = S[:, :d, :d], S[:, :d, d:], S[:, d:, d:]
        L = np.linalg.cholesky(Sxx)
        eye = np.broadcast_to(np.eye(d), Sxx.shape)
        self._Linv = np.linalg.solve(L, eye)  # whitening of the input marginal of each component
        # A_k = Syx Sxx^-1 by a solve: an explicit inverse loses digits when Sxx is ill-conditioned
        self._A = np.swapaxes(np.linalg.solve(Sxx, Sxy), 1, 2)
        self._cov_cond = Syy - self._A @ Sxy
        self._mu_x, self._mu_y = mu[:, :d], mu[:, d:]
        # log(pi_k) - log det(L_k) - d/2 log(2 pi): the x-independent part of log pi_k N(x)
        self._log_norm = (np.log(self.mixture_.weights_)
                          - np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
                          - 0.5 * d * np.log(2 * np.pi))

    def _posterior(self, diff):
        """Posterior weights (n, K) of the components given x, from diff = x - mu_x (n, K, d)."""
        z = np.einsum("kij,nkj->nki", self._Linv, diff)
        log_p = self._log_norm[None] - 0.5 * np.einsum("nki,nki->nk", z, z)
        return np.exp(log_p - logsumexp(log_p, axis=1, keepdims=True))

    def _components(self, X):
        """Posterior weights h (n, K) and conditional means M (n, K, n_out) given X (n, d)."""
        diff = X[:, None, :] - self._mu_x[None]
        M = self._mu_y[None] + np.einsum("koi,nki->nko", self._A, diff)
        return self._posterior(diff), M

    def responsibilities(self, X):
        """Posterior weights h_k(x) of the K components given x (Eq. 2.8), (n_samples, K); each
        row sums to 1. X : (n_samples, n_dof)."""
        X = self._check_X(X)
        return self._posterior(X[:, None, :] - self._mu_x[None])

    @property
    def n_params_(self) -> int:
        """Fitted numbers the model holds: the mixture's means, covariances and weights."""
        check_is_fitted(self, "mixture_")
        m = self.mixture_
        return int(m.means_.size + m.covariances_.size + m.weights_.size)

    def _check_X(self, X):
        check_is_fitted(self, "mixture_")
        return validate_data(self, X, reset=False, dtype=np.float64)

    def predict(self, X, return_std: bool = False):
        """E[y | x] of the mixture (Eq. 2.8 with the means of 2.10).

        X : (n_samples, n_dof). Returns (n_samples, n_outputs), or (n_samples,) when fitted on a
        1-D y; with return_std also the predictive standard deviations of the same shape (square
        roots of the diagonal of `predict_cov`).
        """
        X = self._check_X(X)
        h, M = self._components(X)
        mean = np.einsum("nk,nko->no", h, M)
        if return_std:
            std = np.sqrt(np.diagonal(self._mixture_cov(h, M, mean), axis1=1, axis2=2))
            return (mean[:, 0], std[:, 0]) if self._y_1d else (mean, std)
        return mean[:, 0] if self._y_1d else mean

    def predict_cov(self, X):
        """Covariance of y given x under the mixture, (n_samples, n_outputs, n_outputs).

        The mixture of the conditional Gaussians has covariance
        sum_k h_k (Sigma_k^X + (mu_k^X - mu)(mu_k^X - mu)^T): the components' own spread plus
        their disagreement. The shape keeps the output axes also for a 1-D y.
        """
        X = self._check_X(X)
        h, M = self._components(X)
        return self._mixture_cov(h, M, np.einsum("nk,nko->no", h, M))

    def _mixture_cov(self, h, M, mean):
        D = M - mean[:, None, :]
        return (np.einsum("nk,kop->nop", h, self._cov_cond)
                + np.einsum("nk,nko,nkp->nop", h, D, D))
