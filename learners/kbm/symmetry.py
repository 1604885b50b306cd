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
from numba import njit
from sklearn.utils._param_validation import Interval, StrOptions

from ..linear import ALPHA
from . import KBMBase
from .basis import index_table
from .init import linear_control_net

__all__ = ["KBMSymmetry", "triangles", "isosceles_triangles", "symmetry_residues",
           "symmetry_jacobian", "shift_control_net"]

METHODS = ("gauss-newton", "steepest-descent")
INITS = ("llms", "linear")
SOLVERS = ("auto", "cholesky", "woodbury", "lsmr")
STEP_RULES = ("refuse-uphill", "as-printed")

# Dense normal equations are (3**d n_out)^2: 38 MB and ~0.08 s per Cholesky on one core at d = 6
# with three outputs (Fig. 6.6), 344 MB and ~2 s at d = 7. Above this many parameters the "auto"
# solver switches to LSMR, which never forms them but makes less progress per iteration.
DENSE_MAX_PARAMS = 6561
# The Woodbury solve (see _Woodbury) stops conjugate gradients at this relative residual of the
# normal equations (the dense Cholesky left 1.4e-14 on the bench cell's first step), or at the
# rounding of N x itself, and falls back to the dense solve if neither is reached in
# PCG_MAXITER iterations (it takes 3-16 at d = 6).
PCG_TOL = 1e-14
PCG_MAXITER = 50
EPS = np.finfo(float).eps
# Below this reciprocal condition number of B^T B (LAPACK's 1-norm estimate) the Woodbury
# preconditioner is useless and the fit solves densely. Samples in +-45 deg: dh6 with 1000
# samples 1e-10 and 2187 samples 1e-9, where PCG converges in 3-16 iterations; Panda, iiwa14 and
# dh7 with 2500 samples for 2187 vertices 3e-13 to 5e-13, where PCG diverged.
WOODBURY_MIN_RCOND = 1e-11
# A fit whose Woodbury solve has failed this many steps in a row solves the rest densely.
WOODBURY_MAX_FAILURES = 3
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


@njit(cache=True)
def _capacitance(Ginv, tri, E, diag):
    """K = diag I + sum_k J_k Ginv J_k^T (n_res, n_res), J_k the block of the symmetry Jacobian
    for coordinate k: row i has 3 entries E[i, :, k], at the vertices of triangle i mod n_tri
    (rows are the r_delta of every triangle, then the r_alpha: n_res = 2 n_tri). Returned
    Fortran-ordered with only its lower triangle filled, as LAPACK's Cholesky reads it.

    First TT[k, v] = (J_k Ginv)[:, v], the entries of vertex v in every row (Ginv is symmetric:
    three entries of row v of Ginv per row of J_k); then column j of K sums three rows of TT
    per coordinate. Every inner loop runs over the residues, contiguous. Rows i and i + n_tri
    belong to the same triangle, so both passes share their reads: the three entries of row v
    of Ginv serve all 2 n_out entries of TT[:, v] of a triangle, and columns j and j + n_tri of
    K read the same rows of TT. Each entry of K is the same sum in the same order as summed one
    column and one coordinate at a time, bit for bit (tests/test_symmetry.py), since the fits
    amplify its last bit; the shared reads halve the time (10 -> 5.3 ms at d = 6 with three
    outputs on one core, the steps of a Fig. 6.6c cell, medians of interleaved runs)."""
    n_res, _, n_out = E.shape
    n_vert = Ginv.shape[0]
    if n_res != 2 * tri.shape[0]:
        raise ValueError("E must hold the r_delta rows of every triangle, then the r_alpha rows")
    # n_tri as n_res // 2, not tri.shape[0]: with the latter the column pass below measured 2-4
    # times slower (numba 0.68, same results)
    n_tri = n_res // 2
    idx = np.empty((3, n_tri), np.int64)
    for i in range(n_tri):
        for a in range(3):
            idx[a, i] = tri[i, a]
    Ek = np.empty((n_out, 3, n_res))
    for i in range(n_res):
        for a in range(3):
            for k in range(n_out):
                Ek[k, a, i] = E[i, a, k]
    TT = np.empty((n_out, n_vert, n_res))
    g = np.empty((3, n_tri))  # the entries of row v of Ginv at each triangle's vertices
    for v in range(n_vert):
        row, g0, g1, g2 = Ginv[v], g[0], g[1], g[2]
        for i in range(n_tri):
            g0[i] = row[idx[0, i]]
            g1[i] = row[idx[1, i]]
            g2[i] = row[idx[2, i]]
        for k in range(n_out):
            e0, e1, e2, out = Ek[k, 0], Ek[k, 1], Ek[k, 2], TT[k, v]
            for i in range(n_tri):
                out[i] = e0[i] * g0[i] + e1[i] * g1[i] + e2[i] * g2[i]
            for i in range(n_tri):
                h = i + n_tri
                out[h] = e0[h] * g0[i] + e1[h] * g1[i] + e2[h] * g2[i]
    Kt = np.empty((n_res, n_res))  # row j of Kt is column j of K: K = Kt.T, Fortran-ordered
    for j in range(n_tri):
        h = j + n_tri  # the r_alpha column of triangle j: its rows from h on are summed with j's
        cj, ch = Kt[j], Kt[h]
        if n_out == 3:  # positions: 0 + s_0 + s_1 + s_2 in registers, the order of the loop below
            a0, a1, a2 = TT[0, idx[0, j]], TT[0, idx[1, j]], TT[0, idx[2, j]]
            b0, b1, b2 = TT[1, idx[0, j]], TT[1, idx[1, j]], TT[1, idx[2, j]]
            c0, c1, c2 = TT[2, idx[0, j]], TT[2, idx[1, j]], TT[2, idx[2, j]]
            p0, p1, p2 = Ek[0, 0, j], Ek[0, 1, j], Ek[0, 2, j]
            q0, q1, q2 = Ek[1, 0, j], Ek[1, 1, j], Ek[1, 2, j]
            r0, r1, r2 = Ek[2, 0, j], Ek[2, 1, j], Ek[2, 2, j]
            P0, P1, P2 = Ek[0, 0, h], Ek[0, 1, h], Ek[0, 2, h]
            Q0, Q1, Q2 = Ek[1, 0, h], Ek[1, 1, h], Ek[1, 2, h]
            R0, R1, R2 = Ek[2, 0, h], Ek[2, 1, h], Ek[2, 2, h]
            for i in range(j, h):
                s = 0.0 + (p0 * a0[i] + p1 * a1[i] + p2 * a2[i])
                s = s + (q0 * b0[i] + q1 * b1[i] + q2 * b2[i])
                cj[i] = s + (r0 * c0[i] + r1 * c1[i] + r2 * c2[i])
            for i in range(h, n_res):
                x0, x1, x2 = a0[i], a1[i], a2[i]
                y0, y1, y2 = b0[i], b1[i], b2[i]
                z0, z1, z2 = c0[i], c1[i], c2[i]
                s = 0.0 + (p0 * x0 + p1 * x1 + p2 * x2)
                s = s + (q0 * y0 + q1 * y1 + q2 * y2)
                cj[i] = s + (r0 * z0 + r1 * z1 + r2 * z2)
                s = 0.0 + (P0 * x0 + P1 * x1 + P2 * x2)
                s = s + (Q0 * y0 + Q1 * y1 + Q2 * y2)
                ch[i] = s + (R0 * z0 + R1 * z1 + R2 * z2)
        else:
            cj[j:] = 0.0
            ch[h:] = 0.0
            for k in range(n_out):
                a0, a1, a2 = TT[k, idx[0, j]], TT[k, idx[1, j]], TT[k, idx[2, j]]
                e0, e1, e2 = Ek[k, 0, j], Ek[k, 1, j], Ek[k, 2, j]
                f0, f1, f2 = Ek[k, 0, h], Ek[k, 1, h], Ek[k, 2, h]
                for i in range(j, h):
                    cj[i] += e0 * a0[i] + e1 * a1[i] + e2 * a2[i]
                for i in range(h, n_res):
                    x0, x1, x2 = a0[i], a1[i], a2[i]
                    cj[i] += e0 * x0 + e1 * x1 + e2 * x2
                    ch[i] += f0 * x0 + f1 * x1 + f2 * x2
        cj[j] += diag
        ch[h] += diag
    return Kt.T


class _Woodbury:
    """The Gauss-Newton normal equations N x = b, N = kron(I, G) + w J^T J + eps I, solved
    without factoring N.

    G = w_data B^T B is fixed for the whole fit and J has only 2 (3**d - 2**d) rows (2 * 665
    against 2187 parameters at d = 6), so N is a fixed block-diagonal part plus a low-rank
    change. With D = kron(I, G + eps0 I) factored once per fit, Woodbury's identity
        (D + w J^T J)^-1 = D^-1 - D^-1 J^T K^-1 J D^-1,   K = I / w + J D^-1 J^T,
    needs per step only the capacitance K (assembled from the sparse J in O(n_res^2 + n_res V),
    no matrix product) and its Cholesky factor: n_res^3 / 3 flops against (3**d n_out)^3 / 3 (0.23
    against 3.5 GFLOP at d = 6). Rounding in D^-1 (cond G ~ 1e8) and K (~1e9) and the part of
    the damping eps that differs from eps0 make this an approximate inverse, so it
    preconditions conjugate gradients on the exact N until the residual is as small as the dense
    solve's.
    The solution is the dense solve's to within the conditioning of N; the fit amplifies that
    difference (see `make bench`), so results differ from the dense solver's at that level.
    """

    def __init__(self, G, n_out, tri, w_sym):
        V = len(G)
        self.G, self.n_out, self.tri, self.w_sym = G, n_out, tri, w_sym
        self.eps0 = 1e-12 * np.trace(G) / V
        D = G + self.eps0 * np.eye(V)
        self.norm_G = float(np.abs(D).sum(0).max())  # |D|_1 >= |D|_2, D is symmetric
        factor = scipy.linalg.cho_factor(D, lower=True, check_finite=False)
        rcond, info = scipy.linalg.lapack.dpocon(factor[0], self.norm_G, uplo="L")
        if info != 0 or not rcond >= WOODBURY_MIN_RCOND:
            raise np.linalg.LinAlgError(f"B^T B too ill-conditioned for Woodbury (rcond {rcond:.1e})")
        Ginv = scipy.linalg.cho_solve(factor, np.eye(V), check_finite=False)
        self.Ginv = 0.5 * (Ginv + Ginv.T)

    def solve(self, J, E, b, eps, sym_trace):
        """x with N x = b, or None if the capacitance is not positive definite or conjugate
        gradients do not converge (the caller then solves densely). E: the entries of J by
        residue, vertex and coordinate; sym_trace = w |J|_F^2."""
        n_out, V = self.n_out, len(self.G)
        K = _capacitance(self.Ginv, self.tri, E, 1.0 / self.w_sym)
        try:
            factor = scipy.linalg.cho_factor(K, lower=True, overwrite_a=True, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return None
        JT = J.T.tocsr()

        def d_inverse(r):  # kron(I, Ginv) r
            return (self.Ginv @ r.reshape(n_out, V).T).T.ravel()

        def precondition(r):
            y = d_inverse(r)
            return y - d_inverse(JT @ scipy.linalg.cho_solve(factor, J @ y, check_finite=False))

        def normal(x):
            return (self.G @ x.reshape(n_out, V).T).T.ravel() + self.w_sym * (JT @ (J @ x)) \
                + eps * x

        # Converged: a residual of PCG_TOL |b|, or one at the rounding of N x itself
        # (machine epsilon |N| |x|, |N| bounded by |G|_1 + w |J|_F^2 + eps), which is what
        # the dense solve leaves when N is ill-conditioned.
        norm_N = self.norm_G + sym_trace + eps
        norm_b = np.linalg.norm(b)
        x = precondition(b)
        r = b - normal(x)
        z = precondition(r)
        p, rz = z, r @ z
        for _ in range(PCG_MAXITER):
            res = np.linalg.norm(r)
            if not res > max(PCG_TOL * norm_b, EPS * norm_N * np.linalg.norm(x)):
                return x
            if not res < 1e3 * norm_b:  # the preconditioner is no approximate inverse
                return None
            q = normal(p)
            step = rz / (p @ q)
            x, r = x + step * p, r - step * q
            z = precondition(r)
            rz, rz_old = r @ z, rz
            p = z + (rz / rz_old) * p
        return None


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
        # set up by the first Woodbury step; False: B^T B too ill-conditioned for it, or its
        # solve failed WOODBURY_MAX_FAILURES steps in a row
        self._woodbury = None
        self._woodbury_failures = 0
        self.woodbury_refused = False
        self.n_dense = 0  # Gauss-Newton steps solved by the dense Cholesky
        # (net, B net - Y) of the last loss: the fit linearizes at the trial net it accepted,
        # and B C is a pass over all of B (3 ms at m = 5000, d = 6, one core)
        self._last_residue = None

    def loss(self, C):
        """The loss at net C; C must not change afterwards (its data residue is kept)."""
        r_d, r_a = _triangle_terms(C, self.tri, self.alpha, grad=False)
        R = self.B @ C - self.Y
        self._last_residue = (C, R)
        return float(self.w_sym * (r_d @ r_d + r_a @ r_a) + self.w_data * np.vdot(R, R))

    def _data_residue(self, C):
        last = self._last_residue
        if last is not None and last[0] is C:  # the same array: the same product
            return last[1]
        return self.B @ C - self.Y

    def _linearize(self, C):
        r_d, r_a, g_d, g_a = _triangle_terms(C, self.tri, self.alpha, grad=True)
        J = _sparse_jacobian(g_d, g_a, self.tri, self.n_vertices)
        R = self._data_residue(C)
        # half the loss gradient, coordinate-major like the columns of J
        g = self.w_data * (self.B.T @ R).T.ravel() + self.w_sym * (J.T @ np.concatenate([r_d, r_a]))
        return J, np.concatenate([r_d, r_a]), R, g, np.concatenate([g_d, g_a])

    def steepest_descent(self, C):
        return -self._linearize(C)[3].reshape(C.shape[1], -1).T

    def gauss_newton(self, C, solver):
        J, r, R, g, E = self._linearize(C)
        n_out = C.shape[1]
        if solver == "lsmr":
            step = self._lsmr_step(J, r, R, n_out)
        else:  # "cholesky", and "woodbury" where its solve fails
            step = self._woodbury_step(J, E, g, n_out) if solver == "woodbury" else None
            if step is None:
                step = self._dense_step(J, g, n_out)
        return step.reshape(n_out, -1).T

    def _gram(self):
        if self._data_gram is None:
            self._data_gram = self.w_data * (self.B.T @ self.B)  # fixed: formed once per fit
        return self._data_gram

    def _damping(self, N_trace, size):
        # A whisper of damping keeps N positive definite when samples and constraints leave a
        # direction of the net unobserved (fewer samples than vertices, similarity invariance).
        return 1e-12 * N_trace / size + 1e-300

    def _woodbury_step(self, J, E, g, n_out):
        G = self._gram()
        if self._woodbury is None:
            try:
                self._woodbury = _Woodbury(G, n_out, self.tri, self.w_sym)
            except (np.linalg.LinAlgError, ValueError):  # B^T B ill-conditioned: solve densely
                self._woodbury, self.woodbury_refused = False, True
        if self._woodbury is False:
            return None
        # the same damping as the dense N's: trace(w J^T J) is w |J|_F^2
        sym_trace = self.w_sym * float((E * E).sum())
        eps = self._damping(n_out * np.trace(G) + sym_trace, n_out * len(G))
        step = self._woodbury.solve(J, E, -g, eps, sym_trace)
        self._woodbury_failures = 0 if step is not None else self._woodbury_failures + 1
        if self._woodbury_failures >= WOODBURY_MAX_FAILURES:
            self._woodbury = False
        return step

    def _normal_matrix(self, J, n_out):
        V, G = self.n_vertices, self._gram()
        S = (J.T @ J).tocoo()
        N = np.zeros((V * n_out, V * n_out))
        for k in range(n_out):  # the data block is kron(I, B^T B): one copy per coordinate
            N[k * V:(k + 1) * V, k * V:(k + 1) * V] = G
        N[S.row, S.col] += self.w_sym * S.data
        N[np.diag_indices_from(N)] += self._damping(np.trace(N), len(N))
        return N

    def _dense_step(self, J, g, n_out):
        self.n_dense += 1
        N = self._normal_matrix(J, n_out)
        try:
            # The dominant cost of a dense-solver fit (66-82 % at d = 6, m = 2187, where LAPACK's
            # dpotrf runs at ~0.47 of the BLAS's matrix-product speed: `make bench`), which the
            # Woodbury solver avoids.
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


def _auto_solver(n_samples: int, n_dof: int, n_out: int) -> str:
    n_par = 3 ** int(n_dof) * int(n_out)
    if n_par > DENSE_MAX_PARAMS:
        return "lsmr"
    return "woodbury" if n_samples >= 3 ** int(n_dof) else "cholesky"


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
    solver : {"auto", "cholesky", "woodbury", "lsmr"}, default "auto"
        Linear solve of a Gauss-Newton step: "cholesky" forms the normal equations (dense,
        because B^T B is dense; the symmetry block J^T J is built sparse and added) and factors
        them; "woodbury" factors B^T B once per fit and per step only a matrix the size of the
        symmetry residues, preconditioning conjugate gradients on the same normal equations
        (at d = 6 in `make bench` 0.58 times the time of "cholesky" on a loaded machine, where
        the code before the capacitance kernel shared its reads took 0.74; that code measured
        0.43-0.48 unloaded. It needs n_samples >= 3**d and a well-conditioned B^T B, and a step
        it cannot solve is solved by "cholesky"); "lsmr" runs up to 100 LSMR iterations on the
        stacked Jacobian (the sparse symmetry block and B as an operator) and never forms the
        normal equations; "auto" takes "woodbury" up to 6561 parameters (3**d n_out; d = 7 with
        three outputs) when n_samples >= 3**d, "cholesky" up to 6561 with fewer samples, and
        "lsmr" beyond. The dense and Woodbury solves agree to
        the conditioning of the normal equations (~1e-10 relative at d = 6), which the fit
        amplifies: fits with the two differ by up to ~1 mm at d = 6 with noisy data.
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
    solver_ : the solver the fit used ("auto" resolved; "woodbury" becomes "cholesky" when
        B^T B is too ill-conditioned for it, so that every step was solved densely).
    n_dense_solves_ : Gauss-Newton steps solved by the dense Cholesky (with "woodbury": the
        steps it could not solve).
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
        theta_mean, y_mean, y_scale, Qn, Yn = self._normalized(X, Y)
        B = self._design(Qn)
        if self.init == "linear":
            C = linear_control_net(Qn, Yn, spread=self.alpha)
        else:
            C = _llms(B, Yn)

        obj = _Objective(B, Yn, d, self.alpha, float(self.nu))
        solver = self.solver
        if solver == "auto":
            solver = _auto_solver(len(X), d, Y.shape[1])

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
        self.solver_ = "cholesky" if solver == "woodbury" and obj.woodbury_refused else solver
        self.n_dense_solves_ = obj.n_dense
        if history is not None:
            self.history_ = history
        return self

    def _normalized(self, X, Y):
        """(theta_mean, y_mean, y_scale, Qn, Yn): the data the fit works on (Eq. 4.20/4.21 when
        `normalize`), validated X (n_samples, n_dof) and Y (n_samples, n_outputs)."""
        if self.normalize:
            theta_mean, y_mean = X.mean(0), Y.mean(0)
            Yc = Y - y_mean
            y_scale = float(Yc.max() - Yc.min())  # one range for all coordinates (Eq. 4.20)
            if not y_scale > 0:
                y_scale = 1.0
        else:
            theta_mean, y_mean, y_scale = np.zeros(X.shape[1]), np.zeros(Y.shape[1]), 1.0
        return theta_mean, y_mean, y_scale, X - theta_mean, (Y - y_mean) / y_scale

    def fit_memory(self, n_samples: int, n_features: int, n_outputs: int = 1) -> int:
        """Bytes a fit allocates at least: the design matrix and, with the dense solver, the
        Gauss-Newton normal matrix (3**d n_outputs)^2 and the copy its factorization makes;
        with the Woodbury solver the inverse of B^T B, the rows J_k (B^T B)^-1 and the
        capacitance matrix (n_res = 2 (3**d - 2**d) residues)."""
        d, n_out = int(n_features), int(n_outputs)
        V, n_res = 3 ** d, 2 * (3 ** d - 2 ** d)
        solver = self.solver
        if solver == "auto":
            solver = _auto_solver(n_samples, d, n_out)
        extra = {"cholesky": 2 * (V * n_out) ** 2, "woodbury": n_out * n_res * V + n_res ** 2 + V ** 2}
        return super().fit_memory(n_samples, n_features, n_outputs) + 8 * extra.get(solver, 0)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # check_regressors_train takes `alpha` for a regularization strength and sets it to 0.01;
        # here it is the opening angle, and a 0.01-rad net on 10 standardized features (tau up
        # to ~150, basis entries of 1e4 that cancel) is out of reach of any fit. With the default
        # alpha the same check's data scores R^2 = 0.96 (tests/test_symmetry.py checks > 0.5).
        tags.regressor_tags.poor_score = True
        return tags
