"""Speed of the KBM family (kinematic and dynamic) against bare numerical baselines.

Every target prints as a ratio against a baseline timed in the same run (the numpy loop of the
same rule, the design-matrix product, bare lstsq or Cholesky), and against its absolute target
where the issue sets one (issue 11)."""
from __future__ import annotations

import math
import time

import numpy as np
from threadpoolctl import threadpool_limits

from .timing import best_of


def _numpy_delta_step(C, b, y, rate):
    """Eq. 4.9 as numpy calls: the baseline of the compiled δ-rule."""
    nn = b @ b
    if nn > 0.0:
        C += np.outer(b, (rate / nn) * (y - b @ C))


def _per_sample(fn, X, Y, repeats=3):
    return best_of(lambda: [fn(x, y) for x, y in zip(X, Y)], repeats) / len(X)


def bench_kbm_llms() -> None:
    from learners.kbm import KBMLeastSquares, basis

    rng = np.random.default_rng(0)
    print("kbm-llms fit (m = 3 * 3^d samples) vs numpy.linalg.lstsq on a random matrix of the "
          "same shape; target ratio <= 1.5")
    print(f"{'d':>3} {'m':>7} {'fit_s':>9} {'lstsq_s':>9} {'ratio':>6}")
    for d in (4, 5, 6, 7):
        m, n = 3 * 3**d, 3**d
        Q = rng.uniform(-math.pi / 4, math.pi / 4, (m, d))
        Y = rng.normal(size=(m, 3))
        A = rng.normal(size=(m, n))
        t_fit = best_of(lambda: KBMLeastSquares().fit(Q, Y))
        t_ls = best_of(lambda: np.linalg.lstsq(A, Y, rcond=None))
        print(f"{d:>3} {m:>7} {t_fit:>9.4f} {t_ls:>9.4f} {t_fit / t_ls:>6.2f}")
    model = KBMLeastSquares().fit(rng.uniform(-1, 1, (3 * 729, 6)), rng.normal(size=(3 * 729, 3)))
    C = model.control_points_
    Qp = rng.uniform(-1, 1, (100_000, 6))

    def rows_predict(Q):  # the baseline: the (n, 3^d) basis rows in 32 MB chunks, times the net
        out = np.empty((len(Q), C.shape[1]))
        for s in basis.chunks(len(Q), C.shape[0]):
            out[s] = basis.design_matrix(Q[s], model.alpha) @ C
        return out

    def rows_jacobian(Q):
        return np.einsum("jnp,po->noj", basis.design_derivatives(Q, model.alpha), C)

    with threadpool_limits(1):
        t_pred, t_rows = best_of(lambda: model.predict(Qp)), best_of(lambda: rows_predict(Qp))
        Qj = Qp[:10_000]
        t_jac, t_jrows = best_of(lambda: model.jacobian(Qj)), best_of(lambda: rows_jacobian(Qj))
    print("kbm predict / jacobian at d = 6, one thread, vs the basis-rows product "
          "(target <= 0.1 s each)")
    print(f"  predict 100,000: {t_pred:.3f} s, rows {t_rows:.3f} s, ratio {t_pred / t_rows:.2f}; "
          f"ratio to target {t_pred / 0.1:.2f}")
    print(f"  jacobian 10,000: {t_jac:.3f} s, rows {t_jrows:.3f} s, ratio {t_jac / t_jrows:.2f}; "
          f"ratio to target {t_jac / 0.1:.2f}")


def bench_kbm_delta() -> None:
    from learners.kbm import basis
    from learners.kbm.delta import KBMDelta

    rng = np.random.default_rng(1)
    print("kbm-delta per sample vs the numpy loop of the same rule (Eq. 4.9; rows from "
          "design_matrix); targets: update() <= 10 us at d = 6, <= 25 us at d = 7; "
          "partial_fit <= 5 us at d = 6")
    print(f"{'d':>3} {'call':>12} {'us':>8} {'numpy_us':>9} {'ratio':>6} {'target_us':>10} "
          f"{'to_target':>10}")
    for d, target_update, target_batch in ((6, 10.0, 5.0), (7, 25.0, None)):
        Q = rng.uniform(-0.7, 0.7, (2000, d))
        Y = rng.normal(size=(2000, 3))
        model = KBMDelta(learning_rate=0.5).fit(Q[:1], Y[:1])   # compiles (or loads) the kernels
        C = model.control_points_.copy()

        def numpy_update(q, y):
            _numpy_delta_step(C, basis.design_matrix(q[None, :], model.alpha)[0], y, 0.5)

        B = basis.design_matrix(Q, model.alpha)

        def numpy_batch():
            for b, y in zip(B, Y):
                _numpy_delta_step(C, b, y, 0.5)

        t_one = _per_sample(model.update, Q[:500], Y[:500])
        t_one_np = _per_sample(numpy_update, Q[:500], Y[:500])
        t_batch = best_of(lambda: model.partial_fit(Q, Y)) / len(Q)
        t_batch_np = best_of(numpy_batch, 2) / len(Q)
        for call, t, t_np, target in (("update()", t_one, t_one_np, target_update),
                                      ("partial_fit", t_batch, t_batch_np, target_batch)):
            to_target = f"{t * 1e6 / target:>10.2f}" if target else f"{'-':>10}"
            print(f"{d:>3} {call:>12} {t * 1e6:>8.1f} {t_np * 1e6:>9.1f} {t / t_np:>6.2f} "
                  f"{target or '-':>10} {to_target}")


def _pls1_numpy(W, x, k_max):
    """Alg. 6 as numpy operations, as learners.kbm.pls ran it before: the baseline."""
    W, x = W.copy(), x.copy()
    scale, floor = np.abs(x).max(), 1e-13 * np.abs(x).mean()
    for _ in range(k_max):
        if np.abs(x).mean() <= floor:
            break
        u = W @ x
        b = W.T @ u
        bb = b @ b
        if bb <= (1e-13 * scale) ** 2 * len(x):
            break
        x -= ((x @ b) / bb) * b
        W -= np.outer((W @ b) / bb, b)


def bench_kbm_pls() -> None:
    import robots
    from learners.kbm import KBMLeastSquares, basis
    from learners.kbm.pls import KBMPartialLeastSquares, pls1

    rng = np.random.default_rng(2)
    robot = robots.load("dh6")
    Q = rng.uniform(-math.pi / 4, math.pi / 4, (3 * 729, 6))
    Y = robot.fk(Q + rng.normal(0, math.radians(2), Q.shape))
    KBMPartialLeastSquares(k_max=2).fit(Q[:20, :2], Y[:20])              # compile
    t_ls = best_of(lambda: KBMLeastSquares().fit(Q, Y), 2)
    t_pls = best_of(lambda: KBMPartialLeastSquares().fit(Q, Y), 1)
    t_pls38 = best_of(lambda: KBMPartialLeastSquares(e_max=0.038).fit(Q, Y), 2)
    print(f"kbm-pls fit at d = 6, m = 2187: e_max = 0 {t_pls:.2f} s, e_max = 38 mm {t_pls38:.3f} s;"
          f" kbm-llms {t_ls:.3f} s; ratios {t_pls / t_ls:.1f}x and {t_pls38 / t_ls:.2f}x")
    # The dominant cost, Alg. 6's deflated passes over the 729 x 2187 basis, on one output:
    # the compiled pass against the numpy operations it replaces (target ratio <= 0.5).
    W, x = basis.design_matrix(Q).T, Y[:, 0].copy()
    t_pass = best_of(lambda: pls1(W, x, 0.0, W.shape[0]), 1)
    t_numpy = best_of(lambda: _pls1_numpy(W, x, W.shape[0]), 1)
    print(f"  Alg. 6 on one output, e_max = 0: compiled {t_pass:.2f} s, numpy {t_numpy:.2f} s, "
          f"ratio {t_pass / t_numpy:.2f}")


def bench_kbm_symmetry() -> None:
    import scipy.linalg

    import robots
    from learners.kbm import symmetry
    from learners.kbm.symmetry import KBMSymmetry

    rng = np.random.default_rng(3)
    robot = robots.load("dh6")
    Q = rng.uniform(-math.pi / 4, math.pi / 4, (3 * 729, 6))
    Y = robot.fk(Q + rng.normal(0, math.radians(2), Q.shape))
    Qt = rng.uniform(-math.pi / 4, math.pi / 4, (1000, 6))

    def fit(solver):
        t0 = time.perf_counter()
        model = KBMSymmetry(nu=0.5, max_iter=150, solver=solver).fit(Q, Y)
        return time.perf_counter() - t0, model

    KBMSymmetry(max_iter=1).fit(Q[:800], Y[:800])  # compiles the Woodbury kernel
    t_dense, dense = fit("cholesky")
    t_fit, model = fit("auto")
    # A Gauss-Newton direction is solved on the first iteration and after every accepted step.
    n_solves = 1 + int((dense.loss_curve_[1:-1] < dense.loss_curve_[:-2]).sum())
    n = model.control_points_.size
    A = rng.normal(size=(n, n))
    N = A @ A.T + n * np.eye(n)
    t_chol = best_of(lambda: scipy.linalg.cho_factor(N, check_finite=False), 3)
    t_gemm = best_of(lambda: A @ A, 3)
    print(f"kbm-symmetry, one full-scale Fig 6.6 cell (dh6, m = 2187, sigma = 2 deg, nu = 0.5, "
          f"150 iterations): the dense Cholesky solver {t_dense:.1f} s for {n_solves} "
          f"Gauss-Newton solves")
    print(f"  its dominant cost, the Cholesky factor of the {n} x {n} normal matrix: {t_chol:.3f} s "
          f"({n ** 3 / 3 / t_chol / 1e9:.1f} GFLOP/s; the BLAS's matrix product "
          f"{2 * n ** 3 / t_gemm / 1e9:.1f} GFLOP/s, ratio {t_gemm / 6 / t_chol:.2f}); times the "
          f"solves {n_solves * t_chol:.1f} s = {n_solves * t_chol / t_dense:.0%} of the fit")

    # The default solver, Woodbury: per step the capacitance matrix of the residues and its factor.
    Qn, Yn = model._normalized(Q, Y)[3:]
    obj = symmetry._Objective(model._design(Qn), Yn, 6, model.alpha, 0.5)
    J, _, _, g, E = obj._linearize(symmetry._llms(obj.B, obj.Y))
    wood = symmetry._Woodbury(obj._gram(), 3, obj.tri, obj.w_sym)
    t_cap = best_of(lambda: symmetry._capacitance(wood.Ginv, obj.tri, E, 1.0 / obj.w_sym), 3)
    K = symmetry._capacitance(wood.Ginv, obj.tri, E, 1.0 / obj.w_sym)
    t_kchol = best_of(lambda: scipy.linalg.cho_factor(K, lower=True, check_finite=False), 3)
    print(f"  the default solver ({model.solver_}): {t_fit:.1f} s, ratio {t_fit / t_dense:.2f} to the "
          f"dense solver (target <= 0.5), {model.n_dense_solves_} steps solved densely; per step "
          f"the {len(K)} x {len(K)} capacitance matrix {t_cap * 1e3:.1f} ms and its Cholesky "
          f"factor {t_kchol * 1e3:.1f} ms, then preconditioned CG on the normal equations")
    diff = np.abs(model.predict(Qt) - dense.predict(Qt)).max() * 1e3
    print(f"  the two fits end at loss {model.loss_curve_[-1]:.6g} and {dense.loss_curve_[-1]:.6g}, "
          f"predictions differ by up to {diff:.3g} mm (the round-off the fit amplifies, below)")

    # How much the fit amplifies round-off: the same fit with each normal matrix perturbed by
    # one part in 1e15 (a different BLAS, thread count or factorization rounds that much).
    normal = symmetry._Objective._normal_matrix
    noise = np.random.default_rng(0)

    def perturbed(self, J, n_out):
        N = normal(self, J, n_out)
        E = noise.normal(scale=1e-15, size=N.shape)
        return N * (1.0 + (E + E.T) / 2)

    symmetry._Objective._normal_matrix = perturbed
    try:
        _, other = fit("cholesky")
    finally:
        symmetry._Objective._normal_matrix = normal
    diff = np.abs(dense.predict(Qt) - other.predict(Qt)).max() * 1e3
    print(f"  round-off: with each dense normal matrix perturbed by 1e-15 relative the final loss "
          f"is {other.loss_curve_[-1]:.6g} instead of {dense.loss_curve_[-1]:.6g}, predictions "
          f"differ by up to {diff:.3g} mm")


def bench_dbm() -> None:
    import robots
    from learners.dbm import DBMDelta, DBMLeastSquares, design_matrix, n_parameters

    rng = np.random.default_rng(4)
    robot = robots.load("puma560_4dof")
    m = 3 * n_parameters(4)
    Q = rng.uniform(-math.pi / 4, math.pi / 4, (m, 4))
    Qd, Qdd = rng.uniform(-0.25, 0.25, (m, 4)), rng.uniform(-1, 1, (m, 4))
    X, T = np.hstack([Q, Qd, Qdd]), robot.inverse_dynamics(Q, Qd, Qdd)
    t_fit = best_of(lambda: DBMLeastSquares().fit(X, T), 1)
    model = DBMDelta(learning_rate=0.5).fit(X[:1], T[:1])
    C = model.control_points_.copy()

    def numpy_update(x, t):
        _numpy_delta_step(C, design_matrix(x[None, :], model.alpha)[0], t, 0.5)

    t_upd = _per_sample(model.update, X[:300], T[:300], 2)
    t_np = _per_sample(numpy_update, X[:300], T[:300], 2)
    print(f"dbm-llms fit at d = 4, m = 3 x {n_parameters(4)} = {m}: {t_fit:.2f} s")
    print(f"dbm-delta update() at d = 4: {t_upd * 1e6:.1f} us/sample, numpy loop of the same rule "
          f"{t_np * 1e6:.1f} us, ratio {t_upd / t_np:.2f}; ratio to the 50 us target "
          f"{t_upd / 50e-6:.2f}")
