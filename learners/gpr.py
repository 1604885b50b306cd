"""Gaussian process regression (thesis section 2.3.5, Eq. 2.14) with scikit-learn's solver."""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numba import njit
from scipy.linalg import cho_solve, lapack
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Product, Sum, WhiteKernel
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ._tags import FiniteMultiOutputMixin

__all__ = ["GaussianProcess"]

# Hyper-parameter bounds. Length scales are in rad: below 1e-2 rad the kernel forgets its
# neighbours at any sampling density the protocols use, above 1e3 rad a joint is constant. The
# noise is in (normalized) output variance: noise-free kinematics needs the floor far below
# scikit-learn's default of 1e-5, which would blur a fit of millimetre accuracy.
CONSTANT_BOUNDS = (1e-3, 1e3)
LENGTH_SCALE_BOUNDS = (1e-2, 1e3)
NOISE_BOUNDS = (1e-10, 1e1)
# Added to the kernel's diagonal in training only, as scikit-learn's `alpha`: a jitter that keeps
# the Cholesky factorization alive when the white noise runs to its floor.
JITTER = 1e-10


def _scaled_rbf_plus_white(kernel):
    """(constant, RBF, white) parts of kernel if it is exactly ConstantKernel * RBF + WhiteKernel
    with every hyper-parameter free (theta = [log c, log l_1..l_d, log s]), else None."""
    if not (type(kernel) is Sum and type(kernel.k1) is Product and type(kernel.k2) is WhiteKernel
            and type(kernel.k1.k1) is ConstantKernel and type(kernel.k1.k2) is RBF):
        return None  # type(...) is, not isinstance: Matern is a subclass of RBF
    if any(h.fixed for h in kernel.hyperparameters):
        return None
    return kernel.k1.k1, kernel.k1.k2, kernel.k2


@njit(cache=True)
def _neg_half_sq_dists(ZT):
    """-0.5 ||z_i - z_j||^2 for every pair i > j of the columns of ZT (d, m), column by column
    of the lower triangle (j = 0, i = 1..m-1; j = 1, i = 2..m-1; ...). Each pair sums over the
    inputs k = 0..d-1 in turn, as scipy's pdist, so that np.exp of it is bit for bit
    scikit-learn's RBF entry; the loops run over i, contiguous."""
    d, m = ZT.shape
    out = np.empty(m * (m - 1) // 2)
    p = 0
    for j in range(m - 1):
        n = m - 1 - j
        seg = out[p:p + n]
        row = ZT[0, j + 1:]
        zj = ZT[0, j]
        for i in range(n):
            t = row[i] - zj
            seg[i] = t * t
        for k in range(1, d):
            row = ZT[k, j + 1:]
            zj = ZT[k, j]
            for i in range(n):
                t = row[i] - zj
                seg[i] += t * t
        for i in range(n):
            seg[i] *= -0.5
        p += n
    return out


@njit(cache=True)
def _fill_lower(KT, Kr, constant, diagonal):
    """The lower triangle of K from the RBF entries Kr (as from _neg_half_sq_dists): constant *
    Kr off the diagonal, diagonal (m,) on it. KT is K's transpose (C-ordered: K is
    Fortran-ordered), row j of KT column j of K; the strictly upper triangle of K is left as it
    is, unread by LAPACK's lower-triangle routines."""
    m = KT.shape[0]
    p = 0
    for j in range(m):
        KT[j, j] = diagonal[j]
        n = m - 1 - j
        col = KT[j, j + 1:]
        seg = Kr[p:p + n]
        for i in range(n):
            col[i] = constant * seg[i]
        p += n


@njit(cache=True)
def _weight_matrix(M, K_inv, Kr, constant, n_out):
    """M = W * c Kr in place, W = A A^T - n_out K^-1, from M = A A^T on entry, K^-1 in the
    lower triangle of K_inv (Fortran-ordered, as dpotri leaves it) and the RBF entries Kr (as
    from _neg_half_sq_dists; Kr_ii = 1); returns the diagonal of W.

    Bit for bit the matrix numpy made in place before (n_out K^-1 stored as its lower triangle
    T, zero above: M -= T; M -= T.T; M[diagonal] += diag(T); trace; M *= c Kr): one subtraction
    off the diagonal, ((M_ii - t_ii) - t_ii) + t_ii on it, so that the gradient sums (numpy's
    and BLAS's, of the same M) and so the optimizer's path and the fit are unchanged. One pass
    down the columns of the lower triangle, each entry of K^-1 and Kr read once for both M_ij
    and M_ji."""
    m = M.shape[0]
    w_diagonal = np.empty(m)
    p = 0
    for j in range(m):
        t = K_inv[j, j] * n_out
        w = ((M[j, j] - t) - t) + t
        w_diagonal[j] = w
        M[j, j] = w * constant
        row = M[j]
        for i in range(j + 1, m):
            t = K_inv[i, j] * n_out
            ckr = constant * Kr[p]
            p += 1
            M[i, j] = (M[i, j] - t) * ckr
            row[i] = (row[i] - t) * ckr
    return w_diagonal


class _GaussianProcessRegressor(GaussianProcessRegressor):
    """scikit-learn's GaussianProcessRegressor with a hand-written likelihood gradient for
    ConstantKernel * RBF + WhiteKernel; everything else (the optimizer and its restarts,
    prediction, the likelihood without gradient, any other kernel) is scikit-learn's.

    Why hand-written: scikit-learn's generic gradient builds the kernel's gradient as an
    (m, m, n_hyper) tensor (np.dstack through the kernel tree), K^-1 by cho_solve against the
    identity and contracts both with an (m, m, n_outputs) tensor by einsum; at m = 1000, d = 6,
    3 outputs a fit took ~48 s, nearly all of it there. For this kernel the same gradient needs
    only m x m matrices and one (m, m) @ (m, d) product: per evaluation a Cholesky
    factorization, an inversion from it (dpotri) and O(m^2 d) more, some 6x faster a fit.

    How, and what it costs: K's lower triangle alone is built by numba loops
    (_neg_half_sq_dists, numpy's exp, _fill_lower) in one Fortran-ordered array, which LAPACK's
    dpotrf and then dpotri overwrite in place (no copies, no cleaning of the other triangle);
    W * c Kr is made in place from A A^T in one pass over that triangle (_weight_matrix). Each
    floating-point operation is the one scikit-learn's kernel and the numpy version of this
    gradient (m x m temporaries: kernel products, copies, strided transposes) made, so the
    likelihood, the gradient and with them the optimizer's path and the fit are bit for bit
    unchanged (tests/test_gpr_gradient.py). Measured on one BLAS thread at m = 1000 (d = 6-7,
    3 outputs) on the hyper-parameters a fit visits: 33-37 ms CPU an evaluation, against 40-52
    ms for the numpy version; 27 ms of it are dpotrf (9 ms) and dpotri (18 ms), which bound it
    (the rest: 1.6 ms for K, 1 ms for A = K^-1 Y, 3 ms for the gradient).
    """

    def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
        """scikit-learn's log marginal likelihood of theta (summed over the outputs of the
        normalized y_train_) and, with eval_gradient, its gradient w.r.t. theta.

        With K = c Kr + s I + alpha I, A = K^-1 Y (m x n_out) and W = A A^T - n_out K^-1, the
        gradient is 0.5 tr(W dK/dtheta_j): 0.5 sum(W * c Kr) for log c, 0.5 s tr(W) for log s
        and, with M = W * c Kr (elementwise, symmetric), r = M 1 and z_k = x_k / l_k,
        sum_i z_ik^2 r_i - z_k^T M z_k for log l_k (the sum over k for an isotropic RBF).
        K is bit for bit scikit-learn's (the same squared distances, numpy's exp, the same
        products and diagonal sums), and so is the likelihood.
        """
        if theta is None or not eval_gradient or _scaled_rbf_plus_white(self.kernel_) is None:
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        if clone_kernel:
            kernel = self.kernel_.clone_with_theta(theta)
        else:
            kernel = self.kernel_
            kernel.theta = theta
        constant, rbf, white = _scaled_rbf_plus_white(kernel)
        X = self.X_train_
        length_scale = np.asarray(rbf.length_scale, dtype=float)
        if (X.ndim != 2 or X.dtype != np.float64 or length_scale.ndim > 1
                or length_scale.size not in (1, X.shape[1])):
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)

        # K as scikit-learn builds it: exp(-0.5 * pdist(X / l, "sqeuclidean")) times c off the
        # diagonal, (c * 1 + s) + alpha on it. Only its lower triangle is filled, in a
        # Fortran-ordered array that LAPACK factorizes and then inverts in place (the routines
        # for the lower triangle never read the upper one); the RBF entries stay in Kr.
        ZT = np.ascontiguousarray((X / length_scale).T)
        Kr = _neg_half_sq_dists(ZT)
        np.exp(Kr, out=Kr)
        c = float(constant.constant_value)
        m = X.shape[0]
        K = np.empty((m, m), order="F")
        _fill_lower(K.T, Kr, c, np.full(m, c + white.noise_level) + self.alpha)
        L, info = lapack.dpotrf(K, lower=1, clean=0, overwrite_a=1)
        if info != 0:  # not positive definite, where scikit-learn's cholesky raises
            return -np.inf, np.zeros_like(theta)

        y_train = self.y_train_
        if y_train.ndim == 1:
            y_train = y_train[:, np.newaxis]
        alpha = cho_solve((L, True), y_train, check_finite=False)
        # the value as scikit-learn computes it
        log_likelihood_dims = -0.5 * np.einsum("ik,ik->k", y_train, alpha)
        log_likelihood_dims -= np.log(np.diag(L)).sum()
        log_likelihood_dims -= K.shape[0] / 2 * np.log(2 * np.pi)
        log_likelihood = log_likelihood_dims.sum(axis=-1)

        # K^-1 from the Cholesky factor by LAPACK's dpotri, half the time of cho_solve against
        # the identity: it overwrites the lower triangle of L with that of K^-1
        K_inv, info = lapack.dpotri(L, lower=1, overwrite_c=1)
        if info != 0:  # a zero on L's diagonal, which a successful factorization never leaves
            return -np.inf, np.zeros_like(theta)
        M = alpha @ alpha.T  # numpy's product as before (BLAS's rounding), then W * c Kr in place
        trace_W = _weight_matrix(M, K_inv, Kr, c, float(y_train.shape[1])).sum()  # = np.trace(W)
        r = M.sum(axis=1)
        # 0.5 sum_ij M_ij (z_ik - z_jk)^2 expanded; the expansion cancels to round-off times
        # (spread of z_k)^2, so z is centred (the differences do not change)
        Z = (X - X.mean(axis=0)) / length_scale
        grad_length_scale = (Z**2 * r[:, np.newaxis]).sum(axis=0) - (Z * (M @ Z)).sum(axis=0)
        if length_scale.size == 1:
            grad_length_scale = grad_length_scale.sum(keepdims=True)
        gradient = np.concatenate([[0.5 * r.sum()], grad_length_scale,
                                   [0.5 * white.noise_level * trace_W]])
        return log_likelihood, gradient


class GaussianProcess(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Gaussian process regression, ARD squared-exponential kernel + white noise (Eq. 2.14).

    X are joint angles in rad, (n_samples, n_dof); y are outputs in SI units, (n_samples,) or
    (n_samples, n_outputs); all outputs share one kernel. The kernel is
    constant * RBF(one length scale per joint) + white noise; its hyper-parameters maximize the
    log marginal likelihood (L-BFGS-B from the initial values, then `n_restarts_optimizer`
    restarts from random points within the bounds).

    Limit for large m: exact GPR costs O(m^3) time and O(m^2) memory. When n_samples exceeds
    `max_samples`, the model is fitted on a random subset of that size drawn with
    `random_state` (the subset-of-data approximation); `n_fit_samples_` records how many samples
    the model holds.

    Parameters
    ----------
    length_scale : float or array of shape (n_dof,), default 1.0
        Initial RBF length scales in rad (a float starts every joint at that value).
    constant_value : float, default 1.0
        Initial signal variance (in normalized units when normalize_y).
    noise_level : float, default 1e-5
        Initial white-noise variance (in normalized units when normalize_y).
    optimizer : "fmin_l_bfgs_b" or None, default "fmin_l_bfgs_b"
        None keeps the kernel at its initial values (no marginal-likelihood optimization).
    n_restarts_optimizer : int, default 2
        Extra optimizer runs from random hyper-parameters; the best likelihood is kept.
    normalize_y : bool, default True
        Fit the GP to outputs standardized per column, so that the kernel's variance and noise
        are in units of each output's spread.
    max_samples : int, default 1000
        Largest number of samples fitted exactly; above it, the subset-of-data approximation.
        Marginal-likelihood fits with restarts take some 100-300 likelihood evaluations of
        cost O(m^3): measured here on one BLAS thread, 4-11 s at m = 1,000 (3 outputs) and
        75 s at m = 2,000 (4 outputs; 284 evaluations), where scikit-learn's own gradient took
        46 s at 1,000 and some 15 minutes at 2,000; sweeps default to 1,000.
    random_state : int, RandomState or None, default 0
        Seed of the optimizer restarts and of the subset; the default keeps fits deterministic.

    Attributes
    ----------
    gp_ : GaussianProcessRegressor
        The fitted process (a subclass whose only change is a faster likelihood gradient for
        this kernel); `gp_.kernel_` holds the optimized kernel.
    n_fit_samples_ : int
        Number of samples the process was fitted on (<= max_samples).
    """

    def __init__(self, length_scale=1.0, constant_value: float = 1.0, noise_level: float = 1e-5,
                 optimizer="fmin_l_bfgs_b", n_restarts_optimizer: int = 2,
                 normalize_y: bool = True, max_samples: int = 1000, random_state=0):
        self.length_scale = length_scale
        self.constant_value = constant_value
        self.noise_level = noise_level
        self.optimizer = optimizer
        self.n_restarts_optimizer = n_restarts_optimizer
        self.normalize_y = normalize_y
        self.max_samples = max_samples
        self.random_state = random_state

    _parameter_constraints = {
        # one value per joint is checked at fit, when n_dof is known
        "length_scale": [Interval(Real, 0.0, math.inf, closed="neither"), "array-like"],
        "constant_value": [Interval(Real, 0.0, math.inf, closed="neither")],
        "noise_level": [Interval(Real, 0.0, math.inf, closed="neither")],
        "optimizer": [StrOptions({"fmin_l_bfgs_b"}), None],
        "n_restarts_optimizer": [Interval(Integral, 0, None, closed="left")],
        "normalize_y": ["boolean"],
        "max_samples": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def _length_scales(self, n_dof: int) -> np.ndarray:
        """Initial length scales (n_dof,) from `length_scale`, a float or one entry per joint."""
        ls = np.asarray(self.length_scale, dtype=float)
        if ls.ndim > 1 or (ls.ndim == 1 and len(ls) != n_dof):
            raise ValueError(f"length_scale must be a float or have one entry per joint "
                             f"({n_dof}), got {self.length_scale!r}")
        if not np.all(np.isfinite(ls) & (ls > 0)):
            raise ValueError(f"length_scale must be > 0, got {self.length_scale!r}")
        return np.broadcast_to(ls, (n_dof,)).copy()

    def _kernel(self, length_scale):
        return (ConstantKernel(self.constant_value, CONSTANT_BOUNDS)
                * RBF(length_scale, LENGTH_SCALE_BOUNDS)
                + WhiteKernel(self.noise_level, NOISE_BOUNDS))

    def fit(self, X, y):
        """Fit hyper-parameters and process; X (n_samples, n_dof), y (n_samples[, n_outputs])."""
        self._validate_params()
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        length_scale = self._length_scales(X.shape[1])
        self._y_1d = y.ndim == 1
        if len(X) > self.max_samples:
            rng = check_random_state(self.random_state)
            keep = np.sort(rng.choice(len(X), self.max_samples, replace=False))
            X, y = X[keep], y[keep]
        self.gp_ = _GaussianProcessRegressor(
            kernel=self._kernel(length_scale), alpha=JITTER, optimizer=self.optimizer,
            n_restarts_optimizer=self.n_restarts_optimizer, normalize_y=self.normalize_y,
            random_state=self.random_state,
        ).fit(X, y)
        self.n_fit_samples_ = len(X)
        return self

    def fit_cost(self, n_samples: int) -> float:
        """Relative cost of fitting n_samples (for time budgets): exact GP regression is cubic in
        the samples it holds, at most max_samples of them."""
        return float(min(int(n_samples), int(self.max_samples))) ** 3

    def predict(self, X, return_std: bool = False):
        """Posterior mean (n_samples,) or (n_samples, n_outputs), shaped like the fitted y.

        X : (n_samples, n_dof). With return_std also the posterior standard deviation of the
        latent function plus the fitted white noise, of the same shape.
        """
        check_is_fitted(self, "gp_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        if not return_std:
            return self._shape(self.gp_.predict(X))
        mean, std = self.gp_.predict(X, return_std=True)
        return self._shape(mean), self._shape(std)

    @property
    def n_params_(self) -> int:
        """Fitted numbers the model holds: training inputs, dual weights and the kernel's
        hyper-parameters."""
        check_is_fitted(self, "gp_")
        gp = self.gp_
        return int(gp.X_train_.size + np.asarray(gp.alpha_).size + len(gp.kernel_.theta))

    def _shape(self, a):
        # scikit-learn drops the output axis of a one-column y; the fitted y's shape is kept here
        return a if self._y_1d else a.reshape(len(a), -1)
