"""The hand-written likelihood gradient of learners.gpr: scikit-learn's own gradient, and bit for
bit the numpy formulation it replaced (so that fits, whose optimizer path follows the gradient's
last bits, are unchanged)."""
import numpy as np
import pytest
from scipy.linalg import cho_solve, cholesky, lapack
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from threadpoolctl import threadpool_limits

from learners.gpr import JITTER, _GaussianProcessRegressor


@pytest.fixture(autouse=True)
def one_blas_thread():
    with threadpool_limits(1):  # fast on a busy machine; each comparison runs within it
        yield


def _fitted(X, y, length_scale):
    """A _GaussianProcessRegressor holding X, y and the kernel, without optimizing it."""
    kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(length_scale, (1e-2, 1e3))
              + WhiteKernel(1e-5, (1e-10, 1e1)))
    return _GaussianProcessRegressor(kernel=kernel, alpha=JITTER, optimizer=None,
                                     normalize_y=True).fit(X, y)


def _numpy_gradient(gp, theta):
    """The gradient as learners.gpr computed it in numpy before its numba kernels, line for
    line: K from scikit-learn's kernel, scipy's cholesky and dpotri, m x m temporaries."""
    kernel = gp.kernel_.clone_with_theta(theta)
    rbf, white = kernel.k1.k2, kernel.k2
    X = gp.X_train_
    length_scale = np.asarray(rbf.length_scale, dtype=float)
    cKr = kernel.k1(X)
    K = cKr.copy()
    K[np.diag_indices_from(K)] += white.noise_level
    K[np.diag_indices_from(K)] += gp.alpha
    L = cholesky(K, lower=True, check_finite=False, overwrite_a=True)
    y_train = gp.y_train_ if gp.y_train_.ndim == 2 else gp.y_train_[:, np.newaxis]
    alpha = cho_solve((L, True), y_train, check_finite=False)
    K_inv_lower, _ = lapack.dpotri(L, lower=1)
    K_inv_lower *= y_train.shape[1]
    M = alpha @ alpha.T
    M -= K_inv_lower
    M -= K_inv_lower.T
    M[np.diag_indices_from(M)] += np.diag(K_inv_lower)
    trace_W = np.trace(M)
    M *= cKr
    r = M.sum(axis=1)
    Z = (X - X.mean(axis=0)) / length_scale
    grad_length_scale = (Z**2 * r[:, np.newaxis]).sum(axis=0) - (Z * (M @ Z)).sum(axis=0)
    if length_scale.size == 1:
        grad_length_scale = grad_length_scale.sum(keepdims=True)
    return np.concatenate([[0.5 * r.sum()], grad_length_scale,
                           [0.5 * white.noise_level * trace_W]])


@pytest.mark.parametrize("ard", [False, True])
@pytest.mark.parametrize("n_out", [1, 3])
def test_gradient_is_scikit_learns(ard, n_out):
    rng = np.random.default_rng(7 + 2 * ard + n_out)
    m, d = 200, 5
    X = rng.uniform(-2, 2, (m, d))
    Y = np.column_stack([np.sin(X @ rng.normal(size=d)) + 0.05 * rng.normal(size=m)
                         for _ in range(n_out)])
    y = Y[:, 0] if n_out == 1 else Y  # a one-column y as scikit-learn keeps it, 1-d
    gp = _fitted(X, y, np.ones(d) if ard else 1.0)
    n_theta = len(gp.kernel_.theta)
    assert n_theta == (d if ard else 1) + 2
    for _ in range(4):
        # log c, log l, log s around the values fits reach, the noise down to its floor
        theta = np.concatenate([[rng.uniform(-1, 2)], rng.uniform(-0.5, 1.5, n_theta - 2),
                                [rng.uniform(-20, -2)]])
        value, gradient = gp.log_marginal_likelihood(theta, eval_gradient=True)
        ref_value, ref_gradient = GaussianProcessRegressor.log_marginal_likelihood(
            gp, theta, eval_gradient=True)
        assert value == ref_value  # the same K, factorized by the same LAPACK call
        np.testing.assert_allclose(gradient, ref_gradient, rtol=1e-8,
                                   atol=1e-8 * np.abs(ref_gradient).max())
        assert np.array_equal(gradient, _numpy_gradient(gp, theta))
        # the same input gives bit for bit the same output, with or without cloning the kernel
        again_value, again_gradient = gp.log_marginal_likelihood(theta.copy(), True, False)
        assert again_value == value and np.array_equal(again_gradient, gradient)

