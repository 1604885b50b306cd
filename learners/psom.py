"""Parameterized self-organizing maps as polynomial regressors (thesis sections 2.3.3, 3.1.1).

The PSOM's manifold is the tensor-product Lagrange interpolant through the weights of the
neurons of a lattice: p(theta) = sum_a w_a prod_j L_j(a_j, theta_j). With the lattice
coordinates taken to be the joint angles themselves (Walter 1996), the map is a supervised
regressor linear in its weights, so the weights can be assigned from observations on the grid,
fitted by least squares from scattered samples (Eq. 3.3), or learned online by the delta rule.
PSOM+ (Klanke & Ritter 2005) adds a penalty on the curvature of the weights over the lattice.

Neurons are indexed like the KBM's control points: a = (i_1, ..., i_d) has the flat index
i_1 + k i_2 + k^2 i_3 + ..., the first joint varies fastest.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
import scipy.linalg
import scipy.sparse
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X, check_X_y
from .online import LEARNING_RATE, nlms_factors
from .tensor import chunks, index_table, tensor_basis

__all__ = ["PSOM", "PSOMPlus", "lagrange_basis", "second_difference_operator"]

FIT_MODES = ("lstsq", "grid")
# A grid observation is matched to its lattice node within this distance (rad): exact in intent,
# it only absorbs the round-off of angles that were computed rather than copied.
GRID_TOL = 1e-9
# A Cholesky pivot this small relative to the largest (condition number ~ 1e12) means the
# penalized normal equations are singular up to round-off and their solution would be noise.
SINGULAR_PIVOT = 1e-6


def lagrange_basis(Q: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Per-joint Lagrange polynomials on the lattice: Q (n, d), nodes (d, k) -> (n, d, k).

    L[s, j, i] = prod_{l != i} (Q[s, j] - nodes[j, l]) / (nodes[j, i] - nodes[j, l]); at a node
    the factors are exact zeros and ones, so the grid is interpolated without round-off.
    """
    k = nodes.shape[1]
    off = ~np.eye(k, dtype=bool)
    denom = nodes[:, :, None] - nodes[:, None, :]                   # (d, k, k): a_i - a_l
    denom[:, ~off] = 1.0
    factors = (Q[:, :, None, None] - nodes[None, :, None, :]) / denom[None]  # (n, d, k, k)
    factors[:, :, ~off] = 1.0
    return factors.prod(axis=-1)


def second_difference_operator(n_dof: int, k: int) -> scipy.sparse.csr_matrix:
    """Stacked second differences of the weights along every lattice dimension.

    Returns a sparse (n_dof * (k - 2) * k**(n_dof - 1), k**n_dof) matrix D, so that
    ||D W||^2 = sum_j sum (w_{..,i_j - 1,..} - 2 w_{..,i_j,..} + w_{..,i_j + 1,..})^2.
    Flat index = sum_j i_j k^j, so joint j's factor sits at position n_dof - 1 - j of the
    Kronecker product (the last factor acts on the fastest index). Empty when k = 2.
    """
    D2 = scipy.sparse.diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(max(k - 2, 0), k))
    eye = scipy.sparse.identity(k, format="csr")
    blocks = []
    for j in range(n_dof):
        op = scipy.sparse.identity(1, format="csr")
        for pos in range(n_dof - 1, -1, -1):
            op = scipy.sparse.kron(op, D2 if pos == j else eye, format="csr")
        blocks.append(op)
    return scipy.sparse.vstack(blocks, format="csr")


class PSOM(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """PSOM: tensor-product Lagrange interpolant on a lattice of joint angles (thesis 3.1.1).

    X are joint angles in rad, (n_samples, n_dof); y are outputs in SI units, (n_samples,) or
    (n_samples, n_outputs). The model has k**n_dof neurons (k = nodes per joint); each output is
    a polynomial of degree k - 1 in each joint.

    Parameters
    ----------
    nodes_per_dim : int, default 3
        Neurons per joint, k >= 2; ignored when `lattice` is given. 3 gives the quadratic model
        of the thesis's experiments (section 6.3.2).
    span : float, default pi/4
        The lattice spans [-span, span] rad per joint with k equally spaced nodes.
    lattice : sequence of n_dof arrays or None, default None
        Explicit node coordinates (rad) per joint, overriding nodes_per_dim and span. Every joint
        must have the same number (>= 2) of distinct nodes: the row-wise tensor product of the
        basis works on a (n_samples, n_dof, k) block.
    fit_mode : {"lstsq", "grid"}, default "lstsq"
        "lstsq": weights minimizing the squared error over scattered samples (Eq. 3.3; SVD, the
        minimum-norm solution when the samples do not determine every weight).
        "grid": weights assigned from observations at the lattice nodes (Walter 1996); X must be
        exactly the k**n_dof lattice points, in any order.
    learning_rate : float, default 1.0
        Rate in (0, 1] of the delta rule of `partial_fit` (thesis Eq. 4.9); 1 reproduces each
        sample right after its update.

    Attributes
    ----------
    nodes_ : (n_dof, k) array
        Lattice coordinates per joint.
    weights_ : (k**n_dof, n_outputs) array
        Neuron weights in the output space.
    rank_ : int
        Rank of the design matrix of the last least-squares fit (fit_mode "lstsq").
    """

    _parameter_constraints = {
        "nodes_per_dim": [Interval(Integral, 2, None, closed="left")],
        "span": [Interval(Real, 0.0, math.inf, closed="neither")],
        # node arrays per joint; their shapes are checked at fit, when n_dof is known
        "lattice": ["array-like", None],
        "fit_mode": [StrOptions(set(FIT_MODES))],
        "learning_rate": LEARNING_RATE,
    }

    def __init__(self, nodes_per_dim: int = 3, span: float = math.pi / 4, lattice=None,
                 fit_mode: str = "lstsq", learning_rate: float = 1.0):
        self.nodes_per_dim = nodes_per_dim
        self.span = span
        self.lattice = lattice
        self.fit_mode = fit_mode
        self.learning_rate = learning_rate

    # -- parameters -------------------------------------------------------------------------

    def _make_nodes(self, n_dof: int) -> np.ndarray:
        if self.lattice is not None:
            try:
                rows = [np.asarray(a, dtype=float).ravel() for a in self.lattice]
            except (TypeError, ValueError):
                raise ValueError(f"lattice must be a sequence of node arrays, "
                                 f"got {self.lattice!r}") from None
            if len(rows) != n_dof:
                raise ValueError(f"lattice must give nodes for each of the {n_dof} joints, "
                                 f"got {len(rows)}")
            sizes = sorted({len(r) for r in rows})
            if len(sizes) != 1 or sizes[0] < 2:
                raise ValueError(f"lattice must give every joint the same number (>= 2) of "
                                 f"nodes, got {[len(r) for r in rows]}")
            nodes = np.stack(rows)
            if not np.all(np.isfinite(nodes)):
                raise ValueError(f"lattice nodes must be finite, got {self.lattice!r}")
            if any(len(np.unique(r)) != len(r) for r in nodes):
                raise ValueError(f"lattice nodes must be distinct per joint, got {self.lattice!r}")
            return nodes
        return np.tile(np.linspace(-self.span, self.span, int(self.nodes_per_dim)), (n_dof, 1))

    # -- basis ------------------------------------------------------------------------------

    def _design(self, X: np.ndarray) -> np.ndarray:
        """Basis rows H(a, x) for each sample: (n_samples, k**n_dof)."""
        return tensor_basis(lagrange_basis(X, self.nodes_))

    @property
    def n_neurons_(self) -> int:
        return self.weights_.shape[0]

    @property
    def n_params_(self) -> int:
        """Fitted numbers the model holds: every entry of `weights_`."""
        return int(self.weights_.size)

    # -- learning ---------------------------------------------------------------------------

    def _validate_fit(self, X, y, reset=True):
        X, y = check_X_y(self, X, y, reset)
        if reset:
            self._y_1d = y.ndim == 1
            self.nodes_ = self._make_nodes(X.shape[1])
        return X, y.reshape(len(y), -1)

    def fit(self, X, y):
        """Fit the weights; X (n_samples, n_dof), y (n_samples,) or (n_samples, n_outputs)."""
        self._validate_params()
        X, Y = self._validate_fit(X, y)
        if self.fit_mode == "grid":
            self.weights_ = self._grid_weights(X, Y)
        else:
            self.weights_, self.rank_ = self._lstsq(X, Y)
        return self

    def _lstsq(self, X, Y):
        W, _, rank, _ = np.linalg.lstsq(self._design(X), Y, rcond=None)
        return W, int(rank)

    def _grid_weights(self, X, Y):
        nodes = self.nodes_
        d, k = nodes.shape
        if len(X) != k**d:
            raise ValueError(f"fit_mode='grid' needs X to be the {k}**{d} = {k**d} lattice points, "
                             f"got {len(X)} samples")
        dist = np.abs(X[:, :, None] - nodes[None])                  # (n, d, k)
        idx = dist.argmin(axis=2)
        off = np.take_along_axis(dist, idx[:, :, None], axis=2)[:, :, 0]
        if off.max() > GRID_TOL:
            s, j = np.unravel_index(off.argmax(), off.shape)
            raise ValueError(f"fit_mode='grid' needs X on the lattice: sample {s}, joint {j} is "
                             f"{X[s, j]!r} rad, {off[s, j]:.3g} rad from the nearest node")
        flat = idx @ (k ** np.arange(d))
        counts = np.bincount(flat, minlength=k**d)
        if counts.max() > 1:
            raise ValueError(f"fit_mode='grid' needs each lattice point once, got "
                             f"{int((counts > 1).sum())} points more than once")
        W = np.empty((k**d, Y.shape[1]))
        W[flat] = Y
        return W

    def partial_fit(self, X, y):
        """Delta-rule update (Eq. 4.9) of the weights with the samples in order.

        X (n_samples, n_dof), y (n_samples,) or (n_samples, n_outputs). The first call on an
        unfitted model starts from zero weights; on a fitted one it continues from its weights.
        """
        self._validate_params()
        first = not hasattr(self, "weights_")
        X, Y = self._validate_fit(X, y, reset=first)
        if first:
            self.weights_ = np.zeros((self.nodes_.shape[1] ** self.nodes_.shape[0], Y.shape[1]))
        elif Y.shape[1] != self.weights_.shape[1]:
            raise ValueError(f"y has {Y.shape[1]} outputs, but the model was fitted with "
                             f"{self.weights_.shape[1]}")
        self.weights_ = np.ascontiguousarray(self.weights_)   # updated in place as a flat array
        nlms_factors(self.weights_, lagrange_basis(X, self.nodes_), Y, np.arange(len(X)),
                     float(self.learning_rate))
        return self

    # -- prediction -------------------------------------------------------------------------

    def predict(self, X):
        """Outputs (n_samples, n_outputs), or (n_samples,) when fitted on a 1-D y."""
        check_is_fitted(self, "weights_")
        X = check_X(self, X)
        W = self.weights_
        out = np.empty((len(X), W.shape[1]))
        for s in chunks(len(X), W.shape[0]):
            out[s] = self._design(X[s]) @ W
        return out[:, 0] if self._y_1d else out

    def curvature_penalty(self) -> float:
        """Sum over joints and outputs of the squared second differences of the weights.

        The smoothness term that PSOM+ weights by lam; 0 when k = 2.
        """
        check_is_fitted(self, "weights_")
        d, k = self.nodes_.shape
        DW = second_difference_operator(d, k) @ self.weights_
        return float(np.sum(DW * DW))


class PSOMPlus(PSOM):
    """PSOM+: PSOM least squares with a curvature penalty over the lattice (Klanke & Ritter 2005).

    X are joint angles in rad, (n_samples, n_dof); y are outputs in SI units, (n_samples,) or
    (n_samples, n_outputs). The weights W (k**n_dof, n_outputs) minimize

        ||B W - Y||^2 + lam * sum_j ||D_j W||^2,

    B the Lagrange design matrix of the samples and D_j the second differences along lattice
    dimension j (`second_difference_operator`). The penalty pulls the weights towards functions
    that are affine in each joint's node index, which tames the oscillation of the Lagrange
    polynomials between and beyond scattered noisy samples.

    Parameters
    ----------
    nodes_per_dim, span, lattice, learning_rate
        As for `PSOM`. With k = 2 nodes per joint there are no second differences and lam has no
        effect. The penalty counts differences over node indices, not divided by node spacing.
    lam : float, default 1e-3
        Weight lam >= 0 of the curvature penalty. The data term sums over the samples, so a lam
        of equal effect grows with n_samples. lam = 0 is `PSOM(fit_mode="lstsq")`, including its
        minimum-norm solution.

    `partial_fit` is the delta rule of `PSOM` on the data term; the penalty is applied by `fit`.

    Attributes
    ----------
    nodes_, weights_
        As for `PSOM`.
    rank_ : int
        Rank of the stacked system [B; sqrt(lam) D]: k**n_dof when the weights are unique.
    """

    _parameter_constraints = {
        **{k: v for k, v in PSOM._parameter_constraints.items() if k != "fit_mode"},
        "lam": [Interval(Real, 0.0, math.inf, closed="left")],
    }

    def __init__(self, nodes_per_dim: int = 3, span: float = math.pi / 4, lattice=None,
                 lam: float = 1e-3, learning_rate: float = 1.0):
        self.nodes_per_dim = nodes_per_dim
        self.span = span
        self.lattice = lattice
        self.lam = lam
        self.learning_rate = learning_rate

    def fit(self, X, y):
        """Fit the weights by penalized least squares; shapes as for `PSOM.fit`.

        With n_samples >= k**n_dof the regularized normal equations
        (B^T B + lam D^T D) W = B^T Y are solved by Cholesky. With fewer samples, or when those
        equations are singular, the same minimizer (the one of least norm) comes from the
        sample-space form of `_dual_solve`, which never builds a k**n_dof square matrix.
        """
        self._validate_params()
        X, Y = self._validate_fit(X, y)
        if self.lam == 0:
            self.weights_, self.rank_ = self._lstsq(X, Y)
            return self
        d, k = self.nodes_.shape
        if len(X) >= k**d:
            B = self._design(X)
            D = second_difference_operator(d, k)
            G = B.T @ B + self.lam * (D.T @ D).toarray()
            try:
                factor = scipy.linalg.cho_factor(G)
                pivots = np.abs(np.diag(factor[0]))
                if pivots.min() >= SINGULAR_PIVOT * pivots.max():
                    self.weights_ = scipy.linalg.cho_solve(factor, B.T @ Y)
                    self.rank_ = k**d
                    return self
            except np.linalg.LinAlgError:
                pass
        self.weights_, self.rank_ = self._dual_solve(X, Y)
        return self

    def _dual_solve(self, X, Y):
        """Least-norm minimizer of ||B W - Y||^2 + lam ||D W||^2 in O(m^2 k^d) time.

        D^T D is a Kronecker sum of one k x k matrix S = D2^T D2 per joint, so with S = V diag(s)
        V^T the orthogonal change of weights W = (V x ... x V) C makes the penalty diagonal,
        lam * sum_a r_a c_a^2 with r_a = sum_j s_(a_j), and turns the design into
        A = B (V x ... x V), the tensor product of the per-joint rows L_j V. The coefficients with r_a = 0 (weights
        affine in every node index, 2**n_dof of them) are free; the others are a ridge problem
        solved in sample space with K = A_P diag(1/r_P) A_P^T (m x m):
        C_F = argmin ||(K + lam I)^(-1/2) (Y - A_F C_F)|| (least norm), and
        C_P = diag(1/r_P) A_P^T (K + lam I)^(-1) (Y - A_F C_F).
        C_P is unique, so the least-norm C_F gives the least-norm C, hence W (V is orthogonal).
        """
        d, k = self.nodes_.shape
        D2 = second_difference_operator(1, k).toarray()   # (k - 2, k); empty when k = 2
        s, V = np.linalg.eigh(D2.T @ D2)
        s[s < 1e-10 * max(s.max(), 1.0)] = 0.0  # the exact null space: affine in the node index
        A = tensor_basis(np.einsum("ndk,kl->ndl", lagrange_basis(X, self.nodes_), V))
        r = s[index_table(d, k)].sum(axis=1)
        free = r == 0.0
        w = np.zeros_like(r)
        w[~free] = 1.0 / np.sqrt(r[~free])
        As = A * w                       # A_P diag(r_P)^(-1/2), zero columns where free
        # K + lam I is positive definite in exact arithmetic, but far from the lattice K's entries
        # grow like the polynomials and swamp lam; its eigenvalues, clipped at lam, stay usable
        # where a Cholesky factorization would break down.
        e, U = np.linalg.eigh(As @ As.T)
        g = 1.0 / (np.clip(e, 0.0, None) + self.lam)         # eigenvalues of (K + lam I)^-1
        whiten = np.sqrt(g)[:, None] * U.T                    # a square root of (K + lam I)^-1
        Af = A[:, free]
        Cf, _, rank, _ = np.linalg.lstsq(whiten @ Af, whiten @ Y, rcond=None)
        alpha = U @ (g[:, None] * (U.T @ (Y - Af @ Cf)))
        C = (As.T @ alpha) * w[:, None]
        C[free] = Cf
        return _kron_apply(V, C, d), int(rank) + int((~free).sum())


def _kron_apply(V: np.ndarray, C: np.ndarray, n_dof: int) -> np.ndarray:
    """(V x ... x V) @ C for C (k**n_dof, n_out), one k x k product per lattice axis."""
    k = V.shape[0]
    T = C.reshape((k,) * n_dof + (-1,))
    for ax in range(n_dof):
        T = np.moveaxis(np.tensordot(V, T, axes=(1, ax)), 0, ax)
    return T.reshape(k**n_dof, -1)
