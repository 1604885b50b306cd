"""Geometry of a KBM's control net (thesis sections 3.2.1 and 4.4), as functions of the net.

A net C is (3**d, k): vertex iota(i) = i_1 + 3 i_2 + 9 i_3 + ... (Eq. 3.17, joint j at stride
3**(j-1), joint 1 fastest), weight gamma_i = cos(alpha)^(number of i_j = 1) (Eq. 3.21), k output
coordinates (the first three are a position in m where a function says so). Angles are in rad.
What the fitted learners use (`basis.design_matrix`, `KBMBase.predict`) evaluates the same forms;
these functions answer questions about a net that the thesis's figures ask: its value by the
design matrix, the quartic of a diagonal joint path (Fig. 3.8), subdivision by the blossom
(Fig. 3.10), frames from partial derivatives (Fig. 3.14), the isosceles triangles of Eq. 4.11
(Fig. 3.9, 4.6).
"""
from __future__ import annotations

import math

import numpy as np

from . import basis
from .symmetry import triangles

__all__ = ["kbm_eval", "quartic_polygon", "quartic_eval", "subdivide", "sub_eval",
           "derivative_frames", "isosceles_residues"]


def kbm_eval(C, Q, alpha=math.pi / 4, form="alpha") -> np.ndarray:
    """b(Q) of a control net C (3**d, k) at joint angles Q (n, d) by the rows of Eq. 3.19 (or
    3.26 for form="spline"): (n, k)."""
    return basis.design_matrix(np.asarray(Q, float), alpha, form) @ C


# -- the quartic of a diagonal joint path (Fig. 3.8) ------------------------------------------

def quartic_polygon(C, alpha=math.pi / 4):
    """The rational quartic that a 2-DoF KBM C (9, k) traces along θ1 = θ2 (τ1 = τ2 = τ):
    products of quadratic Bernstein polynomials are quartic ones,
    B_i B_j = C(2,i) C(2,j) / C(4,i+j) B_{i+j}, so its homogeneous control points are
    H_k = Σ_{i+j=k} that factor · γ_ij (b_ij, 1) (γ of Eq. 3.21).
    Returns points (5, k) and weights (5,)."""
    w = math.cos(alpha)
    binom2, binom4 = [1, 2, 1], [1, 4, 6, 4, 1]
    H = np.zeros((5, C.shape[1] + 1))
    for i in range(3):
        for j in range(3):
            g = w ** ((i == 1) + (j == 1))
            H[i + j] += binom2[i] * binom2[j] / binom4[i + j] * g * np.r_[C[i + 3 * j], 1.0]
    return H[:, :-1] / H[:, -1:], H[:, -1]


def quartic_eval(P, W, s, alpha=math.pi / 4):
    """Points (n, k) of the rational quartic of `quartic_polygon` (points P (5, k), weights W
    (5,)) at path parameters s (n,) (rad, θ1 = θ2 = s, τ of Eq. 3.15)."""
    t = basis.tau(np.asarray(s, float), alpha)
    B = np.stack([math.comb(4, k) * t**k * (1 - t) ** (4 - k) for k in range(5)], axis=1) * W
    return (B @ P) / B.sum(axis=1, keepdims=True)


# -- subdivision (Fig. 3.10) ------------------------------------------------------------------

def _subdivision_matrix(u0: float, u1: float) -> np.ndarray:
    """Blossom rows: the quadratic's control points over [u0, u1] in τ are f(u0,u0), f(u0,u1),
    f(u1,u1) of its polar form f(u,v) = (1-u)(1-v) P0 + ((1-u) v + u (1-v)) P1 + u v P2."""
    def row(u, v):
        return [(1 - u) * (1 - v), (1 - u) * v + u * (1 - v), u * v]
    return np.array([row(u0, u0), row(u0, u1), row(u1, u1)])


def subdivide(C, bounds, alpha=math.pi / 4):
    """The sub-net of a KBM net C (3**d, k) over the box bounds = [(β_l, β_u)] per joint
    (d pairs, rad; section 3.2.1, 'Subdivision'): per joint, the blossom of the homogeneous net
    γ_i (b_i, 1) at the new ends. Returns (S, alphas, centres): S (3**d, k), alphas (d,),
    centres (d,); the sub-KBM is
    s(θ) = Σ γ̃_i s_i B_i(τ_α̃_j(θ_j - c_j)) / Σ ... with α̃_j = (β_u - β_l)/2, c_j the middle
    (cos α̃ is the middle weight a circle arc of opening α̃ needs); `sub_eval` evaluates it."""
    C = np.asarray(C, float)
    d = int(round(math.log(len(C), 3)))
    w = math.cos(alpha)
    idx = basis.index_table(d)
    gamma = w ** (idx == 1).sum(axis=1)
    H = np.c_[C, np.ones(len(C))] * gamma[:, None]
    H = H.reshape((3,) * d + (-1,))          # axis d-1-j is joint j (joint 1 fastest)
    for j, (lo, hi) in enumerate(bounds):
        u0, u1 = basis.tau(np.array([lo, hi]), alpha)
        H = np.moveaxis(np.tensordot(_subdivision_matrix(u0, u1), H, axes=([1], [d - 1 - j])),
                        0, d - 1 - j)
    H = H.reshape(len(C), -1)
    alphas = np.array([(hi - lo) / 2 for lo, hi in bounds])
    centres = np.array([(hi + lo) / 2 for lo, hi in bounds])
    return H[:, :-1] / H[:, -1:], alphas, centres


def sub_eval(S, alphas, centres, Q) -> np.ndarray:
    """Evaluation of a sub-net S (3**d, k) of `subdivide` with a per-joint opening angle
    alphas (d,) and centre centres (d,) at joint angles Q (n, d): (n, k)."""
    Q = np.asarray(Q, float) - centres
    B = np.stack([basis.joint_basis(Q[:, [j]], a)[:, 0] for j, a in enumerate(alphas)], axis=1)
    return basis.tensor_basis(B) @ S


# -- frames from partial derivatives (Fig. 3.14) ----------------------------------------------

def derivative_frames(C, Q, theta_star: float, alpha=math.pi / 4) -> np.ndarray:
    """The frames of section 3.2.1 ('Reconstruction of the orientation') of a position KBM C
    (3**d, 3) at joint angles Q (n, d): v1 = ∂b/∂θ_d (θ), v2 = ∂b/∂θ_d at θ_d + θ*,
    e1 = v1/|v1|, e3 = v1 × v2 normalized, e2 = e3 × e1; (n, 4, 4) homogeneous matrices with
    b(θ) as translation."""
    Q = np.asarray(Q, float)
    d = Q.shape[1]
    Qs = Q.copy()
    Qs[:, -1] += theta_star
    v1 = basis.design_derivatives(Q, alpha)[d - 1] @ C
    v2 = basis.design_derivatives(Qs, alpha)[d - 1] @ C
    e1 = v1 / np.linalg.norm(v1, axis=1, keepdims=True)
    e3 = np.cross(v1, v2)
    e3 /= np.linalg.norm(e3, axis=1, keepdims=True)
    e2 = np.cross(e3, e1)
    T = np.zeros((len(Q), 4, 4))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = e1, e2, e3
    T[:, :3, 3] = kbm_eval(C, Q, alpha)
    T[:, 3, 3] = 1.0
    return T


# -- the isosceles triangles of Eq. 4.11 (Fig. 3.9, 4.6) --------------------------------------

def isosceles_residues(C, alpha=math.pi / 4) -> np.ndarray:
    """Per triangle of the net C (3**d, k >= 3) in `symmetry.triangles` order (all
    d 3**(d-1) of them, not only the 3**d - 2**d that Eq. 4.11 makes isosceles): |r_δ| and
    |r_α| of section 4.4 on the first three coordinates (equal legs, base angle α),
    (n_triangles, 2). Unlike `symmetry.symmetry_residues` a collapsed triangle is not left out."""
    tri, _, _ = triangles(int(round(math.log(len(C), 3))))
    a, b, c = C[tri[:, 0], :3], C[tri[:, 1], :3], C[tri[:, 2], :3]
    r_delta = ((a - b) ** 2).sum(1) / ((c - b) ** 2).sum(1) - 1.0
    x, y = (a - c) / 2, b - (a + c) / 2
    r_alpha = (y**2).sum(1) / (x**2).sum(1) - math.tan(alpha) ** 2
    return np.abs(np.c_[r_delta, r_alpha])
