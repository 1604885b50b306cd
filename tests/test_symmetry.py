import math
import os
import re
import time

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import robots
from learners.kbm import KBMLeastSquares, basis
from learners.kbm.symmetry import (EPS, PCG_MAXITER, PCG_TOL, KBMSymmetry, isosceles_triangles,
                                   shift_control_net, symmetry_jacobian, symmetry_residues,
                                   triangles)
from suite.sampling import sample_extra, sample_intra

D45 = math.radians(45)
SIGMA = math.radians(2)


@pytest.fixture(autouse=True)
def one_blas_thread():
    """make test runs two workers on two cores; a second BLAS thread per worker only thrashes
    (measured: 2 min instead of 27 s for this file on a busy 2-core machine)."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def exact_net(d, seed=0):
    """LLMS on noise-free FK of dh<d>: the robot's own control net (unique: 2*3^d samples)."""
    rng = np.random.default_rng(seed)
    robot = robots.load(f"dh{d}")
    Q = sample_intra(rng, 2 * 3**d, d, math.radians(90))
    return KBMLeastSquares().fit(Q, robot.fk(Q)).control_points_


def residues_by_hand(C, tri, alpha):
    """The two scale-invariant residues of section 4.4, written out per triangle."""
    out = []
    for ia, ib, ic in tri:
        a, b, c = C[ia], C[ib], C[ic]
        x, y = (a - c) / 2, b - (a + c) / 2
        out.append((np.sum((a - b) ** 2) / np.sum((c - b) ** 2) - 1,
                    np.sum(y**2) / np.sum(x**2) - math.tan(alpha) ** 2))
    return np.array(out)


def noisy_cell(d, m, seed):
    """Fig. 6.6-like data: m samples of Theta(45 deg), 2 deg joint noise before FK; noise-free
    extrapolation test set (one joint in 45 < |theta| <= 135 deg)."""
    rng = np.random.default_rng(seed)
    robot = robots.load(f"dh{d}")
    Q = sample_intra(rng, m, d, D45)
    Y = robot.fk(Q + rng.normal(0.0, SIGMA, Q.shape))
    Qx = sample_extra(rng, 2000, d, D45)
    return Q, Y, Qx, robot.fk(Qx)


def mean_error_mm(model, Q, Y):
    return 1000 * np.linalg.norm(model.predict(Q) - Y, axis=1).mean()


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5])
def test_count_of_isosceles_triangles_is_3d_minus_2d(d):
    tri, joint, iso = triangles(d)
    assert len(tri) == d * 3 ** (d - 1)              # every joint's triangles: the iota-bar lookup
    assert iso.sum() == 3**d - 2**d
    # Eq. 4.12: the joint added next (more proximal) brings 3^k new triangles, all isosceles, and
    # keeps the two rotated copies of each old one, not the scaled copy.
    per_joint = [int(iso[joint == j].sum()) for j in range(d)]
    assert per_joint == [3 ** (d - 1 - j) * 2**j for j in range(d)]
    idx = basis.index_table(d)
    for (a, b, c), j in zip(tri, joint):
        assert (idx[[a, b, c], j] == [0, 1, 2]).all()
        assert (np.delete(idx[[a, b, c]], j, axis=1) == np.delete(idx[a], j)).all()
    assert len(isosceles_triangles(d)[0]) == 3**d - 2**d


def test_the_non_isosceles_triangles_of_two_and_three_joints():
    tri, _, iso = triangles(2)
    assert tri[~iso].tolist() == [[1, 4, 7]]          # b_(1,0) b_(1,1) b_(1,2), thesis p. 4.4.1
    assert (~triangles(3)[2]).sum() == 8              # the eight blue triangles of Fig. 4.6


@pytest.mark.parametrize("d", [2, 3, 4, 5])
def test_exact_net_is_symmetric_on_exactly_the_isosceles_triangles(d):
    C, alpha = exact_net(d), math.pi / 4
    tri, _, iso = triangles(d)
    r = np.abs(residues_by_hand(C, tri, alpha))
    assert r[iso].max() < 1e-9
    assert r[~iso].max(axis=1).min() > 1e-3 if (~iso).any() else True
    assert ((r < 1e-9).all(axis=1)).sum() == 3**d - 2**d
    r_delta, r_alpha = symmetry_residues(C, d, alpha)
    assert r_delta.shape == r_alpha.shape == (3**d - 2**d,)
    assert np.allclose(np.c_[r_delta, r_alpha], residues_by_hand(C, tri[iso], alpha), atol=1e-12)


@pytest.mark.parametrize("n_out", [3, 1])
def test_symmetry_jacobian_matches_finite_differences(n_out):
    rng = np.random.default_rng(1)
    d, alpha = 3, 0.7
    # a perturbed robot net in 3-D; in 1-D a robot net has triangles of zero base, so a random one
    C = exact_net(d) + rng.normal(0, 0.02, (27, 3)) if n_out == 3 else rng.normal(size=(27, 1))
    r, J = symmetry_jacobian(C, d, alpha)
    assert J.shape == (2 * 19, 27 * n_out) and J.format == "csr"
    assert (np.diff(J.indptr) <= 3 * n_out).all()     # a residue touches its triangle only
    p, h = C.T.ravel(), 1e-6
    fd = np.empty(J.shape)
    for k in range(len(p)):
        dp = np.zeros_like(p)
        dp[k] = h
        plus = symmetry_jacobian((p + dp).reshape(n_out, -1).T, d, alpha)[0]
        minus = symmetry_jacobian((p - dp).reshape(n_out, -1).T, d, alpha)[0]
        fd[:, k] = (plus - minus) / (2 * h)
    assert np.abs(J.toarray() - fd).max() < 1e-6 * max(1.0, np.abs(fd).max())
    assert np.allclose(r, np.concatenate(symmetry_residues(C, d, alpha)))


def test_shifting_the_net_is_exact():
    rng = np.random.default_rng(2)
    d, alpha = 3, 0.7
    C, s = rng.normal(size=(27, 2)), np.array([0.3, -0.2, 0.5])
    Q = rng.uniform(-2.5, 2.5, (100, d))
    assert np.abs(basis.design_matrix(Q - s, alpha) @ C
                  - basis.design_matrix(Q, alpha) @ shift_control_net(C, s, alpha)).max() < 1e-12


@pytest.mark.parametrize("d", [3, 4])
@pytest.mark.parametrize("init, nu", [("llms", 0.5), ("linear", 0.1)])
def test_symmetry_improves_extrapolation_from_few_noisy_samples(d, init, nu):
    Q, Y, Qx, Yx = noisy_cell(d, 2 * 3**d, seed=d)
    llms = KBMLeastSquares().fit(Q, Y)
    model = KBMSymmetry(nu=nu, init=init).fit(Q, Y)
    loss = model.loss_curve_
    assert len(loss) == model.n_iter_ + 1 and 1 <= model.n_iter_ <= 150
    assert (np.diff(loss) <= 0).all()                 # refused steps keep the net
    assert (np.diff(loss) == 0).any()                 # ... and the line search did refuse some
    assert loss[-1] < 0.1 * loss[0]
    assert mean_error_mm(model, Qx, Yx) < 0.5 * mean_error_mm(llms, Qx, Yx)


@pytest.mark.parametrize("method", ["gauss-newton", "steepest-descent"])
def test_both_methods_decrease_the_loss(method):
    Q, Y, _, _ = noisy_cell(3, 54, seed=3)
    model = KBMSymmetry(nu=0.5, method=method, max_iter=60).fit(Q, Y)
    assert (np.diff(model.loss_curve_) <= 0).all()
    assert model.loss_curve_[-1] < 0.1 * model.loss_curve_[0]


def test_lsmr_solver_decreases_the_loss_like_cholesky():
    Q, Y, _, _ = noisy_cell(3, 54, seed=3)
    a = KBMSymmetry(nu=0.5, solver="cholesky", max_iter=40).fit(Q, Y).loss_curve_
    b = KBMSymmetry(nu=0.5, solver="lsmr", max_iter=40).fit(Q, Y).loss_curve_
    assert (np.diff(b) <= 0).all() and b[-1] < 0.1 * b[0]
    assert b[-1] < 10 * a[-1]


def test_history_starts_at_the_llms_net_and_ends_at_the_fit():
    Q, Y, _, _ = noisy_cell(3, 54, seed=4)
    model = KBMSymmetry(max_iter=20, keep_history=True).fit(Q, Y)
    assert len(model.history_) == model.n_iter_ + 1
    assert np.array_equal(model.history_[-1], model.control_points_)
    # normalization (Eq. 4.20/4.21) and the way back are exact: the start is plain LLMS
    assert np.abs(model.history_[0] - KBMLeastSquares().fit(Q, Y).control_points_).max() < 1e-7
    assert not hasattr(KBMSymmetry(max_iter=2).fit(Q, Y), "history_")


def test_fit_does_not_depend_on_units_or_offsets():
    Q, Y, Qx, _ = noisy_cell(3, 54, seed=5)
    ref = KBMSymmetry(max_iter=30).fit(Q, Y).predict(Qx)
    mm = KBMSymmetry(max_iter=30).fit(Q, 1000 * Y + 7.0).predict(Qx)
    assert np.abs(mm - (1000 * ref + 7.0)).max() < 1e-6 * 1000
    c = np.array([0.2, -0.1, 0.3])                    # the same robot with encoder offsets c
    shifted = KBMSymmetry(max_iter=30).fit(Q + c, Y).predict(Qx + c)
    assert np.abs(shifted - ref).max() < 1e-8


def test_exact_data_needs_no_iteration():
    robot = robots.load("dh3")
    Q = sample_intra(np.random.default_rng(6), 60, 3, D45)
    model = KBMSymmetry().fit(Q, robot.fk(Q))
    assert model.n_iter_ == 0 and model.n_triangles_ == 19


@pytest.mark.parametrize("param, value", [
    ("nu", -0.5), ("max_iter", 0), ("max_iter", 2.5), ("method", "newton"), ("init", "zeros"),
    ("alpha", math.pi / 2), ("tol", -1.0), ("step_size", 0.0), ("solver", "qr")])
def test_bad_parameters_are_refused_by_name(param, value):
    Q, Y = np.random.default_rng(7).uniform(-0.5, 0.5, (30, 2)), np.zeros((30, 3))
    # a constraint of _parameter_constraints, or (cos(alpha) = 0) a check at fit
    with pytest.raises(ValueError, match=f"({param}|'{param}' parameter of KBMSymmetry) must "
                                         f".*[Gg]ot {re.escape(repr(value))}"):
        KBMSymmetry(**{param: value}).fit(Q, Y)


def test_default_alpha_scores_well_on_check_regressors_train_data():
    """The poor_score tag is there for the alpha = 0.01 that the check imposes, not the fit."""
    from sklearn.preprocessing import scale
    from sklearn.utils.estimator_checks import _regression_dataset
    X, y = _regression_dataset()
    assert KBMSymmetry(max_iter=5).fit(X, scale(y)).score(X, scale(y)) > 0.5



@pytest.mark.skipif(not os.environ.get("BODYSCHEMA_TIMING"), reason="set BODYSCHEMA_TIMING=1")
@pytest.mark.parametrize("per_vertex", [3, 10])
def test_fig_6_6_cell_wall_time(per_vertex):
    """One cell of Fig. 6.6b at full scale: dh6, m = per_vertex * 729, nu = 0.5, 150 iterations."""
    Q, Y, Qx, Yx = noisy_cell(6, per_vertex * 3**6, seed=per_vertex)
    t, cpu = time.perf_counter(), time.process_time()
    model = KBMSymmetry(nu=0.5, max_iter=150).fit(Q, Y)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    llms = KBMLeastSquares().fit(Q, Y)
    print(f"\nFig 6.6 cell dh6 m={len(Q)}: {wall:.1f} s ({cpu:.1f} s CPU, one BLAS thread) for "
          f"{model.n_iter_} iterations; "
          f"extrapolation {mean_error_mm(llms, Qx, Yx):.1f} mm (LLMS) -> "
          f"{mean_error_mm(model, Qx, Yx):.1f} mm")


def normal_equations(d, m, seed, sigma=SIGMA, nu=0.5):
    """The Gauss-Newton system of a noisy dh<d> fit at its LLMS start: the objective, the
    sparse J, the gradients E, the dense N (the oracle) and b = -g."""
    from learners.kbm import symmetry
    Q, Y, _, _ = noisy_cell(d, m, seed=seed)
    est = KBMSymmetry()
    Qn, Yn = est._normalized(Q, Y)[3:]
    B = est._design(Qn)
    obj = symmetry._Objective(B, Yn, d, est.alpha, nu)
    J, _, _, g, E = obj._linearize(symmetry._llms(B, Yn))
    return obj, J, E, obj._normal_matrix(J, 3), -g


def test_capacitance_is_the_dense_woodbury_matrix():
    from learners.kbm import symmetry
    obj, J, E, _, _ = normal_equations(4, 200, seed=11)
    V = obj.n_vertices
    # symmetric, as _Woodbury makes it: the capacitance reads row v of Ginv for its column v, and
    # an inverse from LAPACK is symmetric only to its rounding (4e-13 relative here)
    Ginv = np.linalg.inv(obj._gram())
    Ginv = 0.5 * (Ginv + Ginv.T)
    K = symmetry._capacitance(Ginv, obj.tri, E, 1.0 / obj.w_sym)
    Jd = J.toarray()
    blocks = [Jd[:, k * V:(k + 1) * V] for k in range(3)]
    oracle = np.eye(len(Jd)) / obj.w_sym + sum(Jk @ Ginv @ Jk.T for Jk in blocks)
    assert K.flags.f_contiguous  # LAPACK factors it in place
    # Both sum the same products J_k[i, a] Ginv[a, b] J_k[j, b] in another order: each is within
    # gamma_n |J| |Ginv| |J|^T of the exact sum, entry by entry, n = 2 V + 4 the longest chain of
    # roundings (two products of inner size V, the sum over three coordinates, the diagonal),
    # gamma_n = n EPS / (1 - n EPS), whatever the order and the machine
    n = 2 * V + 4
    gamma = n * EPS / (1 - n * EPS)
    size = np.eye(len(Jd)) / obj.w_sym + sum(np.abs(Jk) @ np.abs(Ginv) @ np.abs(Jk).T
                                             for Jk in blocks)
    low = np.tril_indices(len(K))
    assert (np.abs(K[low] - oracle[low]) <= 2 * gamma * size[low]).all()


def capacitance_by_rows(Ginv, tri, E, diag):
    """The capacitance summed as _capacitance documents it, one column and one coordinate at a
    time, in numpy (each elementwise operation rounded once, as compiled code rounds it)."""
    n_res, _, n_out = E.shape
    t = np.concatenate([tri, tri])  # rows: the r_delta of every triangle, then the r_alpha
    # TT[k][v, i] = (J_k Ginv)[i, v] = E[i, 0, k] Ginv[v, a_i] + E[i, 1, k] Ginv[v, b_i] + ...
    TT = [E[:, 0, k] * Ginv[:, t[:, 0]] + E[:, 1, k] * Ginv[:, t[:, 1]]
          + E[:, 2, k] * Ginv[:, t[:, 2]] for k in range(n_out)]
    K = np.zeros((n_res, n_res))
    for j in range(n_res):
        for k in range(n_out):
            a0, a1, a2 = (TT[k][t[j, c], j:] for c in range(3))
            K[j:, j] += E[j, 0, k] * a0 + E[j, 1, k] * a1 + E[j, 2, k] * a2
        K[j, j] += diag
    return K


@pytest.mark.parametrize("n_out", [3, 2])  # the registers of three coordinates, and the loop
def test_capacitance_sums_in_its_documented_order(n_out):
    """Bit for bit: the fits amplify the last bit of K (see the bench), so the compiled kernel
    must keep the order of its sums whatever its loops share."""
    from learners.kbm import symmetry
    obj, J, E, _, _ = normal_equations(4, 200, seed=11)
    Ginv = np.linalg.inv(obj._gram())
    Ginv = 0.5 * (Ginv + Ginv.T)
    E = np.ascontiguousarray(E[:, :, :n_out])
    E[::7] = -0.0  # sums of -0 products: 0 + (-0) is +0, so the sums must start from 0 too
    K = symmetry._capacitance(Ginv, obj.tri, E, 1.0 / obj.w_sym)
    low = np.tril_indices(len(K))
    oracle = capacitance_by_rows(Ginv, obj.tri, E, 1.0 / obj.w_sym)
    assert np.array_equal(K[low].view(np.int64), oracle[low].view(np.int64))
    with pytest.raises(ValueError, match="r_alpha rows"):
        symmetry._capacitance(Ginv, obj.tri, E[1:], 1.0)


@pytest.mark.parametrize("method, step_rule", [("gauss-newton", "refuse-uphill"),
                                               ("gauss-newton", "as-printed"),
                                               ("steepest-descent", "as-printed")])
def test_reusing_the_data_residue_of_the_accepted_trial_changes_nothing(monkeypatch, method,
                                                                        step_rule):
    from learners.kbm import symmetry
    Q, Y, _, _ = noisy_cell(4, 200, seed=15)
    kw = dict(nu=0.5, max_iter=12, method=method, step_rule=step_rule)
    reuse, hits = symmetry._Objective._data_residue, []

    def counted(self, C):
        hits.append(self._last_residue is not None and self._last_residue[0] is C)
        return reuse(self, C)

    monkeypatch.setattr(symmetry._Objective, "_data_residue", counted)
    reused = KBMSymmetry(**kw).fit(Q, Y)
    assert all(hits) and len(hits) > 1  # every linearization at a net whose loss was taken
    monkeypatch.setattr(symmetry._Objective, "_data_residue",
                        lambda self, C: self.B @ C - self.Y)
    fresh = KBMSymmetry(**kw).fit(Q, Y)
    assert np.array_equal(reused.control_points_, fresh.control_points_)
    assert np.array_equal(reused.loss_curve_, fresh.loss_curve_)


@pytest.mark.parametrize("d, m", [(4, 200), (5, 600)])
def test_woodbury_solve_equals_the_dense_cholesky(d, m):
    from learners.kbm import symmetry
    obj, J, E, N, b = normal_equations(d, m, seed=12)
    eps = N[0, 0] - obj._gram()[0, 0] - obj.w_sym * (J.T @ J)[0, 0]  # the damping on N's diagonal
    sym_trace = obj.w_sym * float((E * E).sum())
    wood = symmetry._Woodbury(obj._gram(), 3, obj.tri, obj.w_sym)
    x = wood.solve(J, E, b, eps, sym_trace)
    dense = np.linalg.solve(N, b)
    # What the solver guarantees, on any machine. Its conjugate gradients return x once their
    # recursively updated residual is <= max(PCG_TOL |b|, EPS nu |x|), nu = |G + eps0 I|_1 +
    # w |J|_F^2 + eps >= |N|_2: the second is the rounding level of N x. The true residual
    # b - N x departs from the updated one by the roundings of the updates, to first order one
    # rounding of a product with N (EPS nu |x_j|, the iterates |x_j| ~ |x|) for r_0 and for each
    # of at most PCG_MAXITER steps; evaluating N x - b here rounds once more. Which of the two
    # ends the loop, and how far below it the residual lands, is the machine's rounding: at
    # d = 5 PCG_TOL |b| = 8.7e-10 is not reached, the loop stops below EPS nu |x| = 3.8e-8, at
    # 1e-9 here and at 2.9e-8 on an AMD EPYC with OpenBLAS 0.3.31 (Haswell kernels).
    rounding = EPS * (wood.norm_G + sym_trace + eps)
    res_x = np.linalg.norm(N @ x - b)
    assert res_x <= max(PCG_TOL * np.linalg.norm(b), rounding * np.linalg.norm(x)) \
        + (PCG_MAXITER + 2) * rounding * np.linalg.norm(x)
    # x - dense = N^-1 ((N x - b) - (N dense - b)) exactly: the two solves agree to |N^-1|_2
    # times their residuals (as evaluated, plus one rounding of each product), i.e. to cond(N)
    # times their backward errors. cond(N) is 2e11 and 3e13 here, so this is loose (2e-4 and
    # 3e-2 relative; they agree to 1e-8 and 2e-6); the SVD gives sigma_min to a few EPS |N|_2.
    sigma = np.linalg.svd(N, compute_uv=False)
    res_d = np.linalg.norm(N @ dense - b)
    agree = (res_x + res_d + rounding * (np.linalg.norm(x) + np.linalg.norm(dense))) \
        / (sigma[-1] - 10 * EPS * sigma[0])
    assert np.linalg.norm(x - dense) <= agree


def test_woodbury_fit_follows_the_cholesky_fit():
    """The same iterations to round-off: equal loss curves while the fit is well-conditioned,
    the same end within the spread the fit's amplification of round-off allows."""
    Q, Y, Qx, _ = noisy_cell(4, 200, seed=13)
    a = KBMSymmetry(nu=0.5, max_iter=30, solver="cholesky").fit(Q, Y)
    b = KBMSymmetry(nu=0.5, max_iter=30, solver="woodbury").fit(Q, Y)
    assert b.solver_ == "woodbury" and b.n_dense_solves_ == 0 and a.n_dense_solves_ > 10
    # Each step solves the normal equations N s = -g by two backward-stable solves, which agree
    # to first order to cond(N) EPS relative, cond(N) = 1.7e12 at the start here (the losses
    # measured agree to 1e-7 on this cell): the first steps pass that on as it is, later ones
    # amplify it (hence the 5 % at the end)
    agree = np.linalg.cond(normal_equations(4, 200, seed=13)[3]) * EPS
    assert (np.abs(b.loss_curve_[:8] - a.loss_curve_[:8]) < agree * a.loss_curve_[:8]).all()
    assert abs(b.loss_curve_[-1] - a.loss_curve_[-1]) < 0.05 * a.loss_curve_[-1]
    assert KBMSymmetry(max_iter=2).fit(Q, Y).solver_ == "woodbury"  # auto, m >= 3**d


def test_auto_solver_is_dense_without_enough_samples_or_conditioning():
    Q, Y, _, _ = noisy_cell(4, 60, seed=14)       # 60 samples, 81 vertices: B^T B singular
    model = KBMSymmetry(max_iter=3).fit(Q, Y)
    assert model.solver_ == "cholesky" and model.n_dense_solves_ > 0
    Q, Y, _, _ = noisy_cell(4, 200, seed=14)
    Q[:, 3] *= 1e-4                                  # joint 4 barely moves: cond(B^T B) ~ 1e16
    model = KBMSymmetry(max_iter=3, solver="woodbury").fit(Q, Y)
    assert model.solver_ == "cholesky" and model.n_dense_solves_ > 0


def test_fit_memory_counts_the_solver_it_will_use():
    est = KBMSymmetry()
    base = KBMLeastSquares().fit_memory(2500, 7, 3)
    dense = est.fit_memory(2000, 7, 3) - KBMLeastSquares().fit_memory(2000, 7, 3)
    assert dense == 2 * 8 * 6561 ** 2                       # fewer samples than 3^7: Cholesky
    n_res = 2 * (3 ** 7 - 2 ** 7)
    assert est.fit_memory(2500, 7, 3) - base == 8 * (3 * n_res * 2187 + n_res ** 2 + 2187 ** 2)
