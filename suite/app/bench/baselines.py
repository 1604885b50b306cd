"""Speed of the baseline learners, printed (never asserted): `python -m suite.app.bench
baselines` (`--full` adds complete default GPR fits, tens of minutes).

GPR's fit is cubic in the samples it holds, which is why it has `max_samples`; PSOM's prediction
is linear in its k**d weights, which is what makes lattices of many joints slow. BLAS runs with
the threads it has. GPR timings are single runs (each takes seconds); PSOM's is the best of two.
"""
from __future__ import annotations

import math
import time
import warnings

import numpy as np

from .timing import best_of


def bench(full: bool = False) -> None:
    """Print GPR fit costs on 6-DoF kinematics and PSOM prediction throughput on a 5^8 lattice.

    A default GPR fit optimizes 8 hyper-parameters by L-BFGS from 1 + n_restarts_optimizer
    starts; each step is one marginal-likelihood evaluation with gradient, O(m^3) plus
    O(m^2 * 8). At m = 5000 that is some 12 minutes (~100 evaluations of 7 s), so by default
    the two parts are timed apart: the fit with the kernel fixed (optimizer=None) and one
    evaluation with gradient. full=True also times complete default fits (long). Then one
    default fit at m = 1000 against plain scikit-learn (about a minute).
    """
    import robots
    from learners.gpr import GaussianProcess
    from learners.psom import PSOM

    rng = np.random.default_rng(0)
    robot = robots.load("dh6")
    print("gpr on dh6 forward kinematics, Theta(45 deg), every sample fitted (max_samples = m)")
    print(f"{'m':>6} {'fitted':>7} {'fixed_fit_s':>12} {'lml_grad_s':>11}"
          + (f" {'default_fit_s':>14} {'mean_mm':>8}" if full else ""))
    Qt = rng.uniform(-math.pi / 4, math.pi / 4, (2000, 6))
    for m in (2000, 5000):
        Q = rng.uniform(-math.pi / 4, math.pi / 4, (m, 6))
        Y = robot.fk(Q)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # noise at its floor on noise-free data: expected
            t0 = time.perf_counter()
            gp = GaussianProcess(optimizer=None, max_samples=m).fit(Q, Y)
            t_fixed = time.perf_counter() - t0
            t0 = time.perf_counter()
            gp.gp_.log_marginal_likelihood(gp.gp_.kernel_.theta, eval_gradient=True)
            t_lml = time.perf_counter() - t0
            line = f"{m:>6} {gp.n_fit_samples_:>7} {t_fixed:>12.2f} {t_lml:>11.2f}"
            if full:
                t0 = time.perf_counter()
                gp = GaussianProcess(max_samples=m).fit(Q, Y)
                t_full = time.perf_counter() - t0
                err = 1000 * np.linalg.norm(gp.predict(Qt) - robot.fk(Qt), axis=1).mean()
                line += f" {t_full:>14.1f} {err:>8.3f}"
        print(line)
    _bench_gpr_against_sklearn()

    d, k, n = 8, 5, 2000
    X = rng.uniform(-math.pi / 4, math.pi / 4, (n, d))
    model = PSOM(nodes_per_dim=k).partial_fit(X[:1], np.zeros((1, 3)))  # lattice and shapes
    model.weights_ = rng.normal(size=(k**d, 3))
    t_pred = best_of(lambda: model.predict(X), repeats=2)
    print(f"psom predict, {k}^{d} = {k**d} weights, 3 outputs: {n} samples in {t_pred:.2f} s, "
          f"{n / t_pred:,.0f} predictions/s")


def _bench_gpr_against_sklearn() -> None:
    """One default GPR fit (8 hyper-parameters, 2 restarts) against plain scikit-learn with the
    same kernel and settings: the learner differs only in its hand-written likelihood gradient.
    Data as in bench_kbm_symmetry: dh6, Theta(45 deg), joint angles read with 2 deg noise."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    import robots
    from learners.gpr import GaussianProcess

    rng = np.random.default_rng(3)
    robot = robots.load("dh6")
    m = 1000
    Q = rng.uniform(-math.pi / 4, math.pi / 4, (m, 6))
    Y = robot.fk(Q + rng.normal(0, math.radians(2), Q.shape))
    Qt = rng.uniform(-math.pi / 4, math.pi / 4, (1000, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # L-BFGS and bounds warnings: the same for both
        t0 = time.perf_counter()
        gp = GaussianProcess(max_samples=m).fit(Q, Y)
        t_ours = time.perf_counter() - t0
        plain = GaussianProcessRegressor(**gp.gp_.get_params(deep=False))
        t0 = time.perf_counter()
        plain.fit(Q, Y)
        t_plain = time.perf_counter() - t0
    diff = 1000 * np.abs(gp.predict(Qt) - plain.predict(Qt)).max()
    print(f"gpr default fit, m = {m}, dh6 (3 outputs, 2 deg joint noise): {t_ours:.1f} s, plain "
          f"scikit-learn GaussianProcessRegressor with the same kernel {t_plain:.1f} s "
          f"= {t_plain / t_ours:.1f}x; predictions differ by at most {diff:.2g} mm on "
          f"{len(Qt)} test points")
