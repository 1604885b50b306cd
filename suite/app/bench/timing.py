"""The one timing rule of the benches: the best of a few repeats (these machines are shared and
noisy, and the best run is the one least disturbed)."""
from __future__ import annotations

import math
import time


def best_of(fn, repeats: int = 3) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
