"""The search that chose the `mlp` learner's defaults (learners/mlp.py), on training data only:
`python -m suite.app.bench.mlp_search`.

Each data set is what a cell of cmp-fk-6dof / cmp-fk-real-arms trains on (Θ_intra(45°), Y =
f(Q + e), e ~ N(0, σ²) per joint); three quarters of it are fitted, the last quarter scores
(mean Euclidean error, mm). No test set of any protocol is drawn. Stage 1: architecture x
activation at alpha = 1e-4; stage 2: alpha for the best of stage 1. Printed, never asserted.
"""
from __future__ import annotations

import itertools
import math
import time

import numpy as np

ARCHS = ("32-32", "64-64", "128-128", "64-64-64")
ACTIVATIONS = ("tanh", "relu")
ALPHAS = (1e-5, 1e-4, 1e-3)
DATASETS = (("dh6", 1000, 0.0), ("dh6", 1000, 2.0), ("ur5e", 5000, 0.0), ("ur5e", 5000, 2.0))


def _data(robot: str, m: int, sigma_deg: float):
    import robots
    body = robots.load(robot)
    rng = np.random.default_rng(20140101)
    Q = rng.uniform(-math.pi / 4, math.pi / 4, (m, body.n_dof))
    Y = body.fk(Q + rng.normal(0.0, math.radians(sigma_deg), Q.shape))
    cut = 3 * m // 4
    return Q[:cut], Y[:cut], Q[cut:], Y[cut:]


def score(params: dict, data) -> tuple[float, float]:
    from learners.mlp import MLP
    Q, Y, Qv, Yv = data
    t0 = time.perf_counter()
    model = MLP(**params).fit(Q, Y)
    fit_s = time.perf_counter() - t0
    return float(np.linalg.norm(model.predict(Qv) - Yv, axis=1).mean() * 1000.0), fit_s


def main() -> None:
    sets = {d: _data(*d) for d in DATASETS}
    print("stage 1: hidden x activation (alpha 1e-4); held-out mean error mm (fit s) per set")
    results = {}
    for hidden, act in itertools.product(ARCHS, ACTIVATIONS):
        scores = [score({"hidden": hidden, "activation": act}, sets[d]) for d in DATASETS]
        results[(hidden, act)] = scores
        print(f"  {hidden:9s} {act:5s} " + "  ".join(f"{e:7.2f} ({t:4.1f})" for e, t in scores),
              flush=True)
    # rank by the mean over sets of the error relative to the set's best
    best = {d: min(results[k][i][0] for k in results) for i, d in enumerate(DATASETS)}
    rank = sorted(results, key=lambda k: np.mean([results[k][i][0] / best[d]
                                                  for i, d in enumerate(DATASETS)]))
    top = rank[0]
    print(f"best of stage 1: hidden={top[0]}, activation={top[1]}")
    print("stage 2: alpha")
    for alpha in ALPHAS:
        scores = [score({"hidden": top[0], "activation": top[1], "alpha": alpha}, sets[d])
                  for d in DATASETS]
        print(f"  alpha={alpha:g} " + "  ".join(f"{e:7.2f} ({t:4.1f})" for e, t in scores),
              flush=True)


if __name__ == "__main__":
    main()
