"""KBM fitted under the symmetry constraints of its control net (thesis section 4.4).

A control net that represents a kinematics exactly is built by Eq. 4.11: starting from the most
lateral joint, every step makes three copies of the net so far, two rotated by -+alpha about the
next (more proximal) axis (index 0 and 2 of that joint) and one scaled orthogonally to it (index
1). Each vertex of the net so far and its three images form a new triangle, isosceles with base
angle alpha (two points of a circle about the axis and the crossing of their tangents). Of the
triangles already present, the two rotated copies stay isosceles and the scaled copy in general
does not. The triangle with respect to joint j (the vertices with i_j = 0, 1, 2, all other indices
fixed) is therefore isosceles if and only if no joint more proximal than j has index 1, and their
number follows m_{k+1} = 2 m_k + 3^k, m_1 = 1, i.e. m_d = 3^d - 2^d (Eq. 4.12). Joint 1 is the
most proximal (Q is in chain order from the base). The remaining d 3^(d-1) - (3^d - 2^d) triangles
carry no constraint.

For a triangle a = b_(..0..), b = b_(..1..), c = b_(..2..) the scale-invariant residues are

    r_delta = |a - b|^2 / |c - b|^2 - 1                 (equal legs)
    r_alpha = |y|^2 / |x|^2 - tan^2(alpha),  x = (a - c)/2,  y = b - (a + c)/2   (opening angle)

and the data residue is B C - Y. The loss (Eq. 4.13/4.14) weighs them by Eq. 4.22, with the
symmetry weights multiplied by nu:

    e(C) = nu/(3^d - 2^d) (|r_delta|^2 + |r_alpha|^2) + 1/(n_out n) |B C - Y|_F^2.

Parameter vectors are C flattened coordinate-major: entry k * 3**d + v is coordinate k of vertex v,
so the data block of the Jacobian is kron(I_{n_out}, B).
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg
from sklearn.utils._param_validation import Interval, StrOptions

from ..linear import ALPHA
from . import KBMBase
from .basis import index_table
from .init import linear_control_net

__all__ = ["KBMSymmetry", "triangles", "isosceles_triangles", "symmetry_residues",
           "symmetry_jacobian", "shift_control_net"]

METHODS = ("gauss-newton", "steepest-descent")
INITS = ("llms", "linear")
SOLVERS = ("auto", "cholesky", "lsmr")
STEP_RULES = ("refuse-uphill", "as-printed")

# Dense normal equations are (3**d n_out)^2: 38 MB and ~0.25 s per Cholesky on one core at d = 6
# with three outputs (Fig. 6.6), 344 MB at d = 7. Above this many parameters the "auto" solver
# switches to LSMR, which never forms them but makes less progress per iteration.
DENSE_MAX_PARAMS = 6561
# Inexact Gauss-Newton: a truncated LSMR solve is still a descent direction of the linearized
# loss, and the line search catches the rest. At d = 5 (dh5, 486 noisy samples, 150 iterations)
# stopping at a relative normal-equation residual of 1e-4 ended at the same loss as 1e-10
# (2.23e-4 vs 2.28e-4) in fewer LSMR iterations.
LSMR_MAXITER = 100
LSMR_TOL = 1e-4
# Line search of Alg. 12.
STEP_UP, STEP_DOWN = 2.0, 16.0


def triangles(n_dof: int):
    """Every triangle of the control net w.r.t. every joint (the iota-bar lookup of Alg. 4).

    Returns tri (n_dof 3**(n_dof-1), 3) vertex indices (i_j = 0, 1, 2), joint (n,) the 0-based joint
    each triangle belongs to, and isosceles (n,) bool: whether an exact net makes it isosceles
    with angle alpha (no more proximal joint has index 1), 3**n_dof - 2**n_dof of them."""
    n_dof = int(n_dof)
    if n_dof < 1:
        raise ValueError(f"n_dof must be a positive integer, got {n_dof!r}")
    idx = index_table(n_dof)
    tri, joint, iso = [], [], []
    for j in range(n_dof):  # a loop over joints; the triangles of one joint are one array
        base = np.flatnonzero(idx[:, j] == 0)
        tri.append(base[:, None] + np.arange(3) * 3**j)
        joint.append(np.full(len(base), j))
        iso.append((idx[base, :j] != 1).all(axis=1))
    return np.concatenate(tri), np.concatenate(joint), np.concatenate(iso)


def isosceles_triangles(n_dof: int):
    """The 3**n_dof - 2**n_dof triangles that an exact net makes isosceles with angle alpha.

    Returns tri (n_tri, 3) vertex indices (a, b, c: index 0, 1, 2 of the joint) and joint (n_tri,),
    0-based."""
    tri, joint, iso = triangles(n_dof)
    return tri[iso], joint[iso]


def _triangle_terms(C: np.ndarray, tri: np.ndarray, alpha: float, grad: bool):
    """Residues (r_delta, r_alpha), each (n_tri,), and, if grad, their gradients w.r.t. a, b, c:
    two (n_tri, 3, n_out) arrays."""
    a, b, c = C[tri[:, 0]], C[tri[:, 1]], C[tri[:, 2]]
    u, w = a - b, c - b
    x, y = 0.5 * (a - c), b - 0.5 * (a + c)
    U, W = (u * u).sum(1), (w * w).sum(1)
    X, Y = (x * x).sum(1), (y * y).sum(1)
    # A triangle collapsed to a point (a joint that does not move the output) has no shape to
    # constrain; its residues are 0/0 and are left out (set to zero) instead of poisoning the loss.
    size = ((C - C.mean(0)) ** 2).sum(1).max() if len(C) else 0.0
    ok = (W > 1e-28 * size) & (X > 1e-28 * size) & (size > 0)
    W, X = np.where(ok, W, 1.0), np.where(ok, X, 1.0)
    r_delta = np.where(ok, U / W - 1.0, 0.0)
    r_alpha = np.where(ok, Y / X - math.tan(alpha) ** 2, 0.0)
    if not grad:
        return r_delta, r_alpha
    ok = ok[:, None]
    ga = np.where(ok, 2.0 * u / W[:, None], 0.0)
    gc = np.where(ok, -2.0 * (U / W**2)[:, None] * w, 0.0)
    ha = np.where(ok, -y / X[:, None] - (Y / X**2)[:, None] * x, 0.0)
    hb = np.where(ok, 2.0 * y / X[:, None], 0.0)
    # Both residues are invariant to translating the triangle, so the three gradients sum to 0.
    g_delta = np.stack([ga, -(ga + gc), gc], axis=1)
    g_alpha = np.stack([ha, hb, -(ha + hb)], axis=1)
    return r_delta, r_alpha, g_delta, g_alpha


def symmetry_residues(C, n_dof: int, alpha: float):
    """Scale-invariant residues of the isosceles triangles of control net C (3**n_dof, n_out).

    Returns r_delta, r_alpha, each (3**n_dof - 2**n_dof,), in the order of isosceles_triangles."""
    C = np.asarray(C, float).reshape(3**int(n_dof), -1)
    tri, _ = isosceles_triangles(n_dof)
    return _triangle_terms(C, tri, alpha, grad=False)


def _sparse_jacobian(g_delta, g_alpha, tri, n_vertices):
    n_tri, _, n_out = g_delta.shape
    rows = np.broadcast_to(np.arange(n_tri)[:, None, None], g_delta.shape)
    cols = np.arange(n_out)[None, None, :] * n_vertices + tri[:, :, None]
    shape = (2 * n_tri, n_vertices * n_out)
    return scipy.sparse.csr_matrix(
        (np.concatenate([g_delta.ravel(), g_alpha.ravel()]),
         (np.concatenate([rows.ravel(), rows.ravel() + n_tri]), np.tile(cols.ravel(), 2))),
        shape=shape)


def symmetry_jacobian(C, n_dof: int, alpha: float):
    """Symmetry residues r = (r_delta, r_alpha), (2 n_tri,), and their Jacobian w.r.t. the net as
    a sparse CSR matrix (2 n_tri, 3**n_dof n_out), columns coordinate-major (k 3**n_dof + v);
    each row has 3 n_out entries, the coordinates of its triangle's vertices."""
    C = np.asarray(C, float).reshape(3**int(n_dof), -1)
    tri, _ = isosceles_triangles(n_dof)
    r_d, r_a, g_d, g_a = _triangle_terms(C, tri, alpha, grad=True)
    return np.concatenate([r_d, r_a]), _sparse_jacobian(g_d, g_a, tri, len(C))


def shift_control_net(C, shift, alpha: float) -> np.ndarray:
    """The net C' with B(theta) C' = B(theta - shift) C for every theta: C (3**d, n_out), shift (d,).

    Per joint the normalized basis spans {1, cos theta, sin theta} (it reproduces constants and
    the circle), a space closed under shifting theta, so the shift is a 3 x 3 map per joint and
    their tensor product for the net; the result is exact, not a refit."""
    C = np.asarray(C, float)
    shift = np.asarray(shift, float).ravel()
    d, n_out = len(shift), C.shape[1]
    ca, sa = math.cos(alpha), math.sin(alpha)
    # Rows i_j = 0, 1, 2 of the unit circle's net (ends at -+alpha, apex at the tangents' crossing):
    # B(theta) M = (1, cos theta, sin theta).
    M = np.array([[1.0, ca, -sa], [1.0, 1.0 / ca, 0.0], [1.0, ca, sa]])
    M_inv = np.linalg.inv(M)
    T = C.reshape((3,) * d + (n_out,))
    for j, s in enumerate(shift):
        if s == 0.0:
            continue
        R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(s), -math.sin(s)],
                      [0.0, math.sin(s), math.cos(s)]])
        axis = d - 1 - j  # joint 1 varies fastest, so it is the last tensor axis
        T = np.moveaxis(np.tensordot(M @ R @ M_inv, T, axes=([1], [axis])), 0, axis)
    return T.reshape(3**d, n_out)


def _llms(B, Y):
    """The KBMLeastSquares net: least squares, minimum norm when there are fewer samples than
    vertices."""
    m, V = B.shape
    if m >= V:
        return np.linalg.lstsq(B, Y, rcond=None)[0]
    # Wide B: C = B^T (B B^T)^+ Y is the same minimum-norm solution from an m x m Gram matrix,
    # 25 times faster than the SVD of B at d = 10 with 200 samples; singular values below 1e-8 of the largest are
    # dropped (the SVD would keep those down to 1e-11), which only a degenerate sample set has.
    w, U = np.linalg.eigh(B @ B.T)
    keep = w > 1e-16 * w[-1]
    return B.T @ (U[:, keep] @ ((U[:, keep].T @ Y) / w[keep, None]))


class _Objective:
    """The weighted loss of Eq. 4.13 on normalized data and its Gauss-Newton/gradient steps."""

    def __init__(self, B, Y, n_dof, alpha, nu):
        self.B, self.Y, self.alpha = B, Y, alpha
        self.tri, _ = isosceles_triangles(n_dof)
        self.w_sym = nu / len(self.tri)        # omega_1 = omega_2 of Eq. 4.22, times nu
        self.w_data = 1.0 / Y.size              # omega_3 = 1 / (d_out n)
        self.n_vertices = B.shape[1]
        self._data_gram = None
        self._col_norms = None

    def loss(self, C):
        r_d, r_a = _triangle_terms(C, self.tri, self.alpha, grad=False)
        R = self.B @ C - self.Y
        return float(self.w_sym * (r_d @ r_d + r_a @ r_a) + self.w_data * np.vdot(R, R))

    def _linearize(self, C):
        r_d, r_a, g_d, g_a = _triangle_terms(C, self.tri, self.alpha, grad=True)
        J = _sparse_jacobian(g_d, g_a, self.tri, self.n_vertices)
        R = self.B @ C - self.Y
        # half the loss gradient, coordinate-major like the columns of J
        g = self.w_data * (self.B.T @ R).T.ravel() + self.w_sym * (J.T @ np.concatenate([r_d, r_a]))
        return J, np.concatenate([r_d, r_a]), R, g

    def steepest_descent(self, C):
        return -self._linearize(C)[3].reshape(C.shape[1], -1).T

    def gauss_newton(self, C, solver):
        J, r, R, g = self._linearize(C)
        n_out = C.shape[1]
        if solver == "cholesky":
            step = self._dense_step(J, g, n_out)
        else:
            step = self._lsmr_step(J, r, R, n_out)
        return step.reshape(n_out, -1).T

    def _normal_matrix(self, J, n_out):
        V = self.n_vertices
        if self._data_gram is None:
            self._data_gram = self.w_data * (self.B.T @ self.B)  # fixed: formed once per fit
        S = (J.T @ J).tocoo()
        N = np.zeros((V * n_out, V * n_out))
        for k in range(n_out):  # the data block is kron(I, B^T B): one copy per coordinate
            N[k * V:(k + 1) * V, k * V:(k + 1) * V] = self._data_gram
        N[S.row, S.col] += self.w_sym * S.data
        # A whisper of damping keeps N positive definite when samples and constraints leave a
        # direction of the net unobserved (fewer samples than vertices, similarity invariance).
        N[np.diag_indices_from(N)] += 1e-12 * np.trace(N) / len(N) + 1e-300
        return N

    def _dense_step(self, J, g, n_out):
        N = self._normal_matrix(J, n_out)
        try:
            # The dominant cost of a fit (about 90 % at d = 6, m = 2187 on a quiet core, where
            # LAPACK's dpotrf runs at ~3/4 of the BLAS's matrix-product speed: `make bench`).
            factor = scipy.linalg.cho_factor(N, overwrite_a=True, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):  # N was overwritten: form it again
            return scipy.linalg.lstsq(self._normal_matrix(J, n_out), -g, check_finite=False)[0]
        return scipy.linalg.cho_solve(factor, -g, check_finite=False)

    def _lsmr_step(self, J, r, R, n_out):
        B, V = self.B, self.n_vertices
        sd, ss = math.sqrt(self.w_data), math.sqrt(self.w_sym)
        n_data = R.size
        if self._col_norms is None:
            self._col_norms = np.einsum("ij,ij->j", B, B)
        # Jacobi (column) scaling: the scale-invariant residues of small triangles have huge
        # derivatives, and unscaled LSMR spends its iterations on them.
        diag = self.w_data * np.tile(self._col_norms, n_out) + self.w_sym * np.asarray(
            J.multiply(J).sum(axis=0)).ravel()
        D = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0))

        def matvec(p):
            p = D * p
            P = p.reshape(n_out, V).T
            return np.concatenate([sd * (B @ P).T.ravel(), ss * (J @ p)])

        def rmatvec(q):
            Q = q[:n_data].reshape(n_out, -1).T
            return D * (sd * (B.T @ Q).T.ravel() + ss * (J.T @ q[n_data:]))

        A = scipy.sparse.linalg.LinearOperator((n_data + J.shape[0], V * n_out), matvec=matvec,
                                               rmatvec=rmatvec, dtype=float)
        rhs = -np.concatenate([sd * R.T.ravel(), ss * r])
        z = scipy.sparse.linalg.lsmr(A, rhs, atol=LSMR_TOL, btol=LSMR_TOL, maxiter=LSMR_MAXITER)[0]
        return D * z


class KBMSymmetry(KBMBase):
    """KBM fitted by nonlinear least squares with the symmetry constraints of section 4.4.

    Minimizes Eq. 4.13 over the control net: the data residue B C - Y plus the residues r_delta
    (equal legs) and r_alpha (opening angle alpha) of the 3**d - 2**d isosceles triangles of an
    exact net, by Gauss-Newton or steepest descent with the line search of Alg. 12 (the step
    factor doubles after a step that lowers the loss and is divided by 16 otherwise; by default
    a step that does not lower the loss is not taken, so the loss never rises; `step_rule`
    "as-printed" takes it, as Alg. 12 and Eq. 4.19 print it).

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle of the control net (rad), as in KBMLeastSquares; also the angle r_alpha
        asks of the isosceles triangles. Must keep cos(alpha) != 0.
    nu : float, default 1.0
        Weight of the symmetry residues relative to the data residue: both symmetry weights of
        Eq. 4.22, 1/(3**d - 2**d), are multiplied by nu; the data weight stays 1/(n_out n).
        0 fits the data alone. Fig. 6.6 uses 1.0, 0.5 and 0.1.
    max_iter : int, default 150
        Iterations of Alg. 12, taken or refused steps alike (Fig. 6.6 stops at 150).
    method : {"gauss-newton", "steepest-descent"}, default "gauss-newton"
        Direction of Eq. 4.18 or Eq. 4.17.
    init : {"llms", "linear"}, default "llms"
        Starting net: the linear least-squares KBM (minimum norm if n_samples < 3**d), or the
        affine fit placed on a net of spread alpha (Alg. 8).
    tol : float, default 1e-12
        Desired accuracy epsilon of Alg. 12: stop once the loss (of normalized data) is <= tol.
    step_size : float, default 1.0
        Initial step factor v of Alg. 12.
    normalize : bool, default True
        Fit on normalized data (Eq. 4.20/4.21): outputs centred and divided by one common range
        (an isotropic scale, so the similarity-invariant symmetry residues are unaffected, and
        the data term no longer depends on units); joint angles centred on their mean. The
        fitted `control_points_` are mapped back exactly, so they mean what they mean for every
        KBM.
    solver : {"auto", "cholesky", "lsmr"}, default "auto"
        Linear solve of a Gauss-Newton step: "cholesky" forms the normal equations (dense,
        because B^T B is dense; the symmetry block J^T J is built sparse and added); "lsmr" runs
        up to 100 LSMR iterations on the stacked Jacobian (the sparse symmetry block and B as an
        operator) and never forms the normal equations; "auto" takes "cholesky" up to 6561
        parameters (3**d n_out; d = 7 with three outputs) and "lsmr" beyond.
    keep_history : bool, default False
        Store the control net after every iteration in `history_` (for recordings).
    step_rule : {"refuse-uphill", "as-printed"}, default "refuse-uphill"
        What a step that does not lower the loss does. "refuse-uphill": it is not taken (the net
        stays, v is divided by 16 and the same direction is tried again). "as-printed": Alg. 12
        line 7 updates the net in every iteration and the test of line 8 only scales v for the
        next one, so the net moves uphill too and the fit ends wherever iteration max_iter left
        it. A non-finite trial net is refused under either rule.

    Attributes
    ----------
    control_points_ : (3**n_dof, n_outputs) the fitted net, in the units of X and y.
    n_iter_ : iterations run.
    loss_curve_ : (n_iter_ + 1,) loss of Eq. 4.13 (normalized data) before the first iteration
        and after each one; non-increasing under step_rule "refuse-uphill".
    n_triangles_ : 3**n_dof - 2**n_dof, the constrained triangles.
    theta_mean_, y_mean_ : (n_dof,), (n_outputs,) and y_scale_ : float, the normalization.
    step_size_ : the step factor v at the end.
    history_ : list of n_iter_ + 1 nets (3**n_dof, n_outputs) in the units of y, the first the
        starting net; only when keep_history.
    """

    _parameter_constraints = {
        "alpha": ALPHA,
        "nu": [Interval(Real, 0.0, math.inf, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "method": [StrOptions(set(METHODS))],
        "init": [StrOptions(set(INITS))],
        "tol": [Interval(Real, 0.0, math.inf, closed="left")],
        "step_size": [Interval(Real, 0.0, math.inf, closed="neither")],
        "normalize": ["boolean"],
        "solver": [StrOptions(set(SOLVERS))],
        "keep_history": ["boolean"],
        "step_rule": [StrOptions(set(STEP_RULES))],
    }

    def __init__(self, alpha: float = math.pi / 4, nu: float = 1.0, max_iter: int = 150,
                 method: str = "gauss-newton", init: str = "llms", tol: float = 1e-12,
                 step_size: float = 1.0, normalize: bool = True, solver: str = "auto",
                 keep_history: bool = False, step_rule: str = "refuse-uphill"):
        self.alpha = alpha
        self.nu = nu
        self.max_iter = max_iter
        self.method = method
        self.init = init
        self.tol = tol
        self.step_size = step_size
        self.normalize = normalize
        self.solver = solver
        self.keep_history = keep_history
        self.step_rule = step_rule

    def fit(self, X, y):
        """Fit the net to joint angles X (n_samples, n_dof) rad and outputs y (n_samples,) or
        (n_samples, n_outputs). Returns self."""
        X, Y = self._validate_fit(X, y)
        d = X.shape[1]
        if self.normalize:
            theta_mean, y_mean = X.mean(0), Y.mean(0)
            Yc = Y - y_mean
            y_scale = float(Yc.max() - Yc.min())  # one range for all coordinates (Eq. 4.20)
            if not y_scale > 0:
                y_scale = 1.0
        else:
            theta_mean, y_mean, y_scale = np.zeros(d), np.zeros(Y.shape[1]), 1.0
        Qn, Yn = X - theta_mean, (Y - y_mean) / y_scale
        B = self._design(Qn)
        if self.init == "linear":
            C = linear_control_net(Qn, Yn, spread=self.alpha)
        else:
            C = _llms(B, Yn)

        obj = _Objective(B, Yn, d, self.alpha, float(self.nu))
        solver = self.solver
        if solver == "auto":
            solver = "cholesky" if C.size <= DENSE_MAX_PARAMS else "lsmr"

        def world(net):
            return shift_control_net(net * y_scale + y_mean, theta_mean, self.alpha)

        loss, v, step = obj.loss(C), float(self.step_size), None
        losses, history = [loss], ([world(C)] if self.keep_history else None)
        n_iter = 0
        while n_iter < self.max_iter and loss > self.tol:
            if step is None:  # a refused step keeps the net, so its direction is reused
                step = (obj.gauss_newton(C, solver) if self.method == "gauss-newton"
                        else obj.steepest_descent(C))
            trial = C + v * step
            trial_loss = obj.loss(trial) if np.isfinite(trial).all() else np.inf
            n_iter += 1
            if trial_loss < loss:
                C, loss, step, v = trial, trial_loss, None, v * STEP_UP
            elif self.step_rule == "as-printed" and np.isfinite(trial_loss):
                C, loss, step, v = trial, trial_loss, None, v / STEP_DOWN
            else:
                v /= STEP_DOWN
            losses.append(loss)
            if history is not None:
                history.append(world(C))
            # Once v times the step no longer changes C in floating point, nothing can follow.
            if step is not None and not (np.abs(v * step) > 1e-16 * np.abs(C).max()).any():
                break

        self.control_points_ = world(C)
        self.n_iter_ = n_iter
        self.loss_curve_ = np.asarray(losses)
        self.n_triangles_ = len(obj.tri)
        self.theta_mean_, self.y_mean_, self.y_scale_ = theta_mean, y_mean, y_scale
        self.step_size_ = v
        if history is not None:
            self.history_ = history
        return self

    def fit_memory(self, n_samples: int, n_features: int, n_outputs: int = 1) -> int:
        """Bytes a fit allocates at least: the design matrix and, with the dense solver, the
        Gauss-Newton normal matrix (3**d n_outputs)^2 and the copies its factorization makes."""
        n_par = 3 ** int(n_features) * int(n_outputs)
        dense = self.solver == "cholesky" or (self.solver == "auto" and n_par <= DENSE_MAX_PARAMS)
        return super().fit_memory(n_samples, n_features, n_outputs) + (2 * 8 * n_par ** 2
                                                                       if dense else 0)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # check_regressors_train takes `alpha` for a regularization strength and sets it to 0.01;
        # here it is the opening angle, and a 0.01-rad net on 10 standardized features (tau up
        # to ~150, basis entries of 1e4 that cancel) is out of reach of any fit. With the default
        # alpha the same check's data scores R^2 = 0.96 (tests/test_symmetry.py checks > 0.5).
        tags.regressor_tags.poor_score = True
        return tags
