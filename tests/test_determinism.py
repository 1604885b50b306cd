"""A fresh clone's first run gives the bits of every later run.

numba's on-disk cache once made the δ-rule learners differ between a process that compiled
their kernels (an empty cache, as on a fresh clone) and one that loaded them (1e-16..1e-14
relative), so committed results could not be reproduced bit for bit after the first run. Each
learner that streams through the compiled δ-rule is fitted here in two fresh interpreters that
share one empty numba cache folder: the first compiles and fills it, the second may load from it.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

FIT = r"""
import hashlib
import numpy as np
from threadpoolctl import threadpool_limits
import learners

rng = np.random.default_rng(0)
with threadpool_limits(limits=1):
    Q = rng.uniform(-0.7, 0.7, (600, 3))
    Y = np.c_[np.sin(Q).sum(1), np.cos(Q).sum(1), Q.prod(1)]
    out = []
    for spec in ("kbm-delta:init=linear,learning_rate=0.3", "psom:learning_rate=0.5"):
        model = learners.create(spec)
        for k in range(0, len(Q), 7):
            model.partial_fit(Q[k:k + 7], Y[k:k + 7])
        out.append(hashlib.sha256(model.predict(Q).tobytes()).hexdigest())
    S = np.c_[Q, 0.1 * Q, 0.01 * Q]
    T = np.sin(Q) + 0.1 * Q.sum(1, keepdims=True)
    model = learners.create("dbm-delta:learning_rate=0.5").partial_fit(S, T)
    out.append(hashlib.sha256(model.predict(S).tobytes()).hexdigest())
print(" ".join(out))
"""


def _run(cache: Path) -> str:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-c", FIT], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


def test_first_run_of_a_fresh_cache_equals_the_next(tmp_path):
    first = _run(tmp_path)            # compiles every kernel, fills the cache
    assert any(tmp_path.rglob("*.nbi")), "the cached kernels were not written"
    second = _run(tmp_path)           # loads what the first wrote
    assert first == second
