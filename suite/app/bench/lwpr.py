"""LWPR against the reference library (Klanke, Vijayakumar & Schaal, `ipab-slmc/lwpr`), and the
speed of its updates at d = 7.

Prints, asserts nothing: `python -m suite.app.bench lwpr`. The reference's numbers were measured
with its C library on the same data and settings (its defaults otherwise, norm_in = norm_out =
1, prediction cutoff 0.001); they are constants here, the ratios are ours / reference's.
The update cost grows with the number of receptive fields (every sample meets all of them), so
each line reports the RFs reached.
"""
from __future__ import annotations

import math
import time

import numpy as np

# the reference library on the two cases below, and its update rate on the cross case
REF_CROSS_NMSE, REF_CROSS_RFS = 0.0195, 64
REF_DH4_MM, REF_DH4_RFS = 18.0, 1290
REF_UPDATES_PER_S = 190_000
# the library's own 2-D example (example_c/cross.c), with Gaussian noise
CROSS = dict(init_D=50.0, init_alpha=250.0, w_gen=0.2, diag_only=True)
DH4 = dict(init_D=25.0, init_alpha=100.0)


def cross(X):
    """The 2-D cross function of the LWPR papers and the library's example."""
    return np.maximum.reduce([np.exp(-10 * X[:, 0] ** 2), np.exp(-50 * X[:, 1] ** 2),
                              1.25 * np.exp(-5 * (X**2).sum(axis=1))])


def cross_case(seed: int = 0, n: int = 20_000) -> dict:
    """The library's cross example: n fresh samples uniform in [-1, 1]^2 with N(0, 0.1) noise,
    one pass in the order drawn; nMSE on the noise-free 41 x 41 grid. Updates/s: best of 3."""
    from learners.lwpr import LWPR

    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    y = cross(X) + rng.normal(0, 0.1, n)
    grid = np.array(np.meshgrid(*2 * [np.linspace(-1, 1, 41)])).reshape(2, -1).T
    best = math.inf
    for _ in range(3):
        model = LWPR(n_passes=1, shuffle=False, **CROSS)
        t0 = time.perf_counter()
        model.fit(X, y)
        best = min(best, time.perf_counter() - t0)
    f = cross(grid)
    nmse = float(np.mean((model.predict(grid) - f) ** 2) / np.var(f))
    return {"nmse": nmse, "rfs": model.n_receptive_fields_[0], "updates_per_s": n / best}


def dh4_case(seed: int = 0, n: int = 5000, n_passes: int = 3, n_test: int = 2000) -> dict:
    """FK of dh4 (4 joints -> 3 coordinates in m): n samples uniform in +-90 deg, n_passes
    shuffled passes; mean position error (mm) on n_test fresh samples of the same box, a miss
    counting with its prediction 0 as in the library."""
    import robots
    from learners.lwpr import LWPR
    from suite.sampling import sample_intra

    robot = robots.load("dh4")
    rng = np.random.default_rng(seed)
    Q = sample_intra(rng, n, 4, math.radians(90))
    Qt = sample_intra(rng, n_test, 4, math.radians(90))
    model = LWPR(n_passes=n_passes, random_state=seed, **DH4)
    t0 = time.perf_counter()
    model.fit(Q, robot.fk(Q))
    t_fit = time.perf_counter() - t0
    pred, misses = model.predict(Qt, return_misses=True)
    err = 1000 * np.linalg.norm(pred - robot.fk(Qt), axis=1)
    return {"mean_mm": float(err.mean()), "rfs": float(np.mean(model.n_receptive_fields_)),
            "misses": float(misses.any(axis=1).mean()), "updates_per_s": n * n_passes / t_fit}


def bench_reference(seeds=(0, 1, 2)) -> None:
    """Both cases against the reference library, per data seed and as mean ratios."""
    from learners.lwpr import LWPR

    LWPR(n_passes=1).fit(np.zeros((5, 2)), np.zeros(5))   # compile (or load the cache) first
    print("lwpr against the reference library (ratio = ours / reference)")
    print(f"cross, {CROSS}, 20,000 samples, 1 pass: reference nMSE {REF_CROSS_NMSE}, "
          f"{REF_CROSS_RFS} RFs, {REF_UPDATES_PER_S:,} updates/s")
    print(f"{'seed':>4} {'nMSE':>7} {'ratio':>6} {'RFs':>5} {'ratio':>6} {'updates/s':>10} "
          f"{'ratio':>6}")
    rows = [cross_case(s) for s in seeds]
    for s, r in zip(seeds, rows):
        print(f"{s:>4} {r['nmse']:>7.4f} {r['nmse'] / REF_CROSS_NMSE:>6.2f} {r['rfs']:>5d} "
              f"{r['rfs'] / REF_CROSS_RFS:>6.2f} {r['updates_per_s']:>10.0f} "
              f"{r['updates_per_s'] / REF_UPDATES_PER_S:>6.2f}")
    print(f"mean {np.mean([r['nmse'] for r in rows]) / REF_CROSS_NMSE:>14.2f} "
          f"{np.mean([r['rfs'] for r in rows]) / REF_CROSS_RFS:>12.2f} "
          f"{np.mean([r['updates_per_s'] for r in rows]) / REF_UPDATES_PER_S:>17.2f}")
    print(f"dh4 FK, {DH4}, 5,000 samples in +-90 deg, 3 passes: reference {REF_DH4_MM} mm, "
          f"{REF_DH4_RFS} RFs per output")
    print(f"{'seed':>4} {'mean_mm':>7} {'ratio':>6} {'RFs/out':>7} {'ratio':>6} {'misses':>7} "
          f"{'updates/s':>10}")
    rows = [dh4_case(s) for s in seeds]
    for s, r in zip(seeds, rows):
        print(f"{s:>4} {r['mean_mm']:>7.1f} {r['mean_mm'] / REF_DH4_MM:>6.2f} {r['rfs']:>7.0f} "
              f"{r['rfs'] / REF_DH4_RFS:>6.2f} {100 * r['misses']:>6.1f}% "
              f"{r['updates_per_s']:>10.0f}")
    print(f"mean {np.mean([r['mean_mm'] for r in rows]) / REF_DH4_MM:>14.2f} "
          f"{np.mean([r['rfs'] for r in rows]) / REF_DH4_RFS:>14.2f}")


def bench_speed(n_samples: int = 5000, n_passes: int = 3, d: int = 7) -> None:
    """Updates per second of LWPR().fit on n_samples FK samples of dh{d} in Theta_intra(90 deg),
    for a few init_D (wider RFs: fewer of them, more of them active per sample)."""
    import robots
    from learners.lwpr import LWPR
    from suite.sampling import sample_intra

    robot = robots.load(f"dh{d}")
    rng = np.random.default_rng(0)
    Q = sample_intra(rng, n_samples, d, math.radians(90))
    Y = robot.fk(Q)
    Qt = sample_intra(rng, 2000, d, math.radians(90))
    Yt = robot.fk(Qt)
    LWPR(n_passes=1).fit(Q[:50], Y[:50])          # compile (or load the cached kernel) first
    print(f"lwpr fit, d = {d}, 3 outputs, {n_samples} samples x {n_passes} passes")
    print(f"{'init_D':>7} {'updates/s':>10} {'RFs/output':>11} {'misses':>7} {'mean_mm':>8} "
          f"{'predict_s':>9}")
    for init_D in (1.0, 4.0, 25.0):
        model = LWPR(init_D=init_D, n_passes=n_passes, random_state=0)
        t0 = time.perf_counter()
        model.fit(Q, Y)
        t_fit = time.perf_counter() - t0
        t0 = time.perf_counter()
        pred, misses = model.predict(Qt, return_misses=True)
        t_pred = time.perf_counter() - t0
        hit = ~misses.any(axis=1)
        err = 1000 * np.linalg.norm(pred - Yt, axis=1)[hit]
        mean_mm = f"{err.mean():8.1f}" if err.size else f"{'-':>8}"
        print(f"{init_D:>7g} {n_samples * n_passes / t_fit:>10.0f} "
              f"{max(model.n_receptive_fields_):>11d} {100 * (~hit).mean():>6.1f}% {mean_mm} "
              f"{t_pred:>9.3f}")


def bench() -> None:
    bench_reference()
    bench_speed()
