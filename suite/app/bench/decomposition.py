"""Speed of decomposed prediction (thesis chapter 5) against its parts' own predictions."""
from __future__ import annotations

import math

import numpy as np

from .timing import best_of


def bench(n_samples: int = 100_000, repeats: int = 3) -> None:
    """Print t(composite predict) / sum t(part predict) for a few decompositions; target <= 1.2
    (composing the parts' 3x4 blocks should cost at most a fifth of their evaluation)."""
    import robots
    from learners.decomposition import fit_independent

    cases = [("dh8", "kbm-llms", dict(split=4)),
             ("dh8", "psom:fit_mode=grid,nodes_per_dim=5", dict(split=4, grid=5)),
             ("dh12", "kbm-llms", dict(parts=3))]
    rng = np.random.default_rng(5)
    print(f"decomposition predict of {n_samples:,} samples vs the sum of its parts' predictions; "
          "target ratio <= 1.2")
    print(f"{'robot':>6} {'inner':>36} {'lengths':>10} {'parts_s':>9} {'total_s':>9} {'ratio':>6}"
          f" {'pose_s':>8} {'ratio':>6}")
    for name, inner, kw in cases:
        robot = robots.load(name)
        est = fit_independent(robot, inner, **kw)
        Q = rng.uniform(-math.pi / 4, math.pi / 4, (n_samples, robot.n_dof))
        blocks = [np.ascontiguousarray(Q[:, sl]) for sl in est._slices]
        t_parts = sum(best_of(lambda p=p, B=B: p.predict(B), repeats)
                      for p, B in zip(est.parts_, blocks))
        t_total = best_of(lambda: est.predict(Q), repeats)
        t_pose = best_of(lambda: est.predict_pose(Q), repeats)
        print(f"{name:>6} {inner:>36} {str(est.lengths_):>10} {t_parts:>9.4f} {t_total:>9.4f} "
              f"{t_total / t_parts:>6.2f} {t_pose:>8.4f} {t_pose / t_parts:>6.2f}")
