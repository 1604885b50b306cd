"""`make bench`: speed of the learners against bare numerical baselines, printed as ratios.

Nothing here is asserted: these machines are shared and noisy. Each timing is the best of a few
repeats. BLAS runs with the threads it has.
"""
from __future__ import annotations


def _benches() -> dict:
    from .. import costs
    from . import baselines, decomposition, kbm, lwpr, new_baselines, reruns, sweeps
    return {"costs": costs.bench, "kbm-llms": kbm.bench_kbm_llms, "kbm-delta": kbm.bench_kbm_delta,
            "kbm-pls": kbm.bench_kbm_pls, "kbm-symmetry": kbm.bench_kbm_symmetry,
            "dbm": kbm.bench_dbm, "baselines": baselines.bench, "lwpr": lwpr.bench,
            "decomposition": decomposition.bench, "sweeps": sweeps.bench,
            "new-baselines": new_baselines.bench, "reruns": reruns.bench,
            "warm-figures": reruns.warm_figures}


def main(argv=None) -> None:
    import argparse

    benches = _benches()
    ap = argparse.ArgumentParser(prog="python -m suite.app.bench", description=__doc__)
    ap.add_argument("only", nargs="*", metavar="BENCH",
                    help=f"benches to run (default all): {', '.join(benches)}")
    names = ap.parse_args(argv).only or list(benches)
    unknown = [n for n in names if n not in benches]
    if unknown:
        ap.error(f"unknown bench {', '.join(unknown)}; choose from {', '.join(benches)}")
    for name in names:
        benches[name]()


