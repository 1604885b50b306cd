"""`make profile P=<protocol> [SCALE=quick] [CELLS=N]`: a protocol's cells run in this process
under a sampling profiler (pyinstrument), and the call tree written where it can be read.

Each cell runs as a worker runs it (`suite.worker.run_cell`: one BLAS thread, warnings kept),
but in this process, one after the other, so the profiler sees the learners' own code. Cells
are never read from or written to the cell cache: the profile is of computing them. With
`--cells N` only N cells run, a fixed random sample of the protocol's cells (in their order), so a
full-scale profile of a long protocol costs a share of its run; the CPU per learner printed at
the end is then scaled to the whole protocol as an estimate (and says so).

Writes `<out>/<protocol>-<scale>.txt` (the call tree as text, the hottest paths first),
`<out>/<protocol>-<scale>.html` (pyinstrument's interactive view) and
`<out>/<protocol>-<scale>.json` (CPU and wall seconds per learner, and the cells profiled).
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

EXIT_USAGE = 2


def spread(cells: list, n: int | None) -> list:
    """`n` cells drawn from `cells` (a fixed sample, in their order; all of them when n is None or >= len(cells))."""
    if n is None or n >= len(cells):
        return list(cells)
    import random

    # a fixed random sample, not every k-th cell: a grid's order is periodic, so a stride can
    # meet one learner only
    picked = sorted(random.Random(0).sample(range(len(cells)), n))
    return [cells[i] for i in picked]


def profile(protocol_id: str, scale: str = "quick", n_cells: int | None = None,
            out: str | Path = "profiles", interval_s: float = 0.001) -> dict:
    """Profile the cells of `protocol_id` at `scale` (see the module's docstring); returns the
    summary written to the JSON file."""
    try:
        from pyinstrument import Profiler
    except ImportError:
        raise SystemExit("make profile needs pyinstrument, a dev dependency: "
                         "pip install 'pyinstrument>=4.6' (or pip install -e '.[test]')") from None
    from suite import protocol as protocol_mod
    import protocols
    from suite import runner, worker

    try:
        proto = protocols.get(protocol_id)
        plan = runner.prepare(proto, scale, out, record=False)
    except protocol_mod.UsageError as exc:
        print(f"make profile: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    cells = spread(plan.cells, n_cells)
    per_learner: dict[str, list[float]] = defaultdict(lambda: [0, 0.0, 0.0])
    statuses: dict[str, int] = defaultdict(int)
    profiler = Profiler(interval=interval_s)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    profiler.start()
    for cell in cells:
        t0, c0 = time.perf_counter(), time.process_time()
        _, rows, _ = worker.run_cell(cell)
        entry = per_learner[cell.learner]
        entry[0] += 1
        entry[1] += time.process_time() - c0
        entry[2] += time.perf_counter() - t0
        for status in {r.get("status") for r in rows}:
            statuses[status] += 1
    profiler.stop()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{protocol_id}-{scale}"
    files = {ext: out / f"{stem}.{ext}" for ext in ("txt", "html", "json")}
    from suite import io

    io.write_text(files["txt"],
                  profiler.output_text(unicode=True, color=False, show_all=False))
    io.write_text(files["html"], profiler.output_html())
    share = len(plan.cells) / max(1, len(cells))
    summary = {
        "protocol": protocol_id, "scale": scale, "cells": len(plan.cells),
        "cells_profiled": len(cells), "cpu_s": round(cpu, 3), "wall_s": round(wall, 3),
        "estimated_cpu_s_all_cells": round(cpu * share, 1), "statuses": dict(statuses),
        "learners": {k: {"cells": int(n), "cpu_s": round(c, 3), "wall_s": round(w, 3)}
                     for k, (n, c, w) in sorted(per_learner.items(), key=lambda kv: -kv[1][1])},
    }
    io.write_json(files["json"], summary)
    estimate = "" if share == 1 else (f"; all {len(plan.cells)} cells: about "
                                      f"{summary['estimated_cpu_s_all_cells']:.0f} CPU-s (scaled)")
    print(f"{protocol_id} at {scale}: {len(cells)} of {len(plan.cells)} cells, {cpu:.1f} CPU-s, "
          f"{wall:.1f} s wall{estimate}")
    for name, row in summary["learners"].items():
        print(f"  {row['cpu_s']:9.2f} CPU-s  {row['cells']:5d} cells  {name}")
    print(f"call tree: {files['txt']} (text), {files['html']} (browser)")
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m suite.app.profile", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("protocol", help="a protocol id (bodyschema list)")
    ap.add_argument("--scale", default="quick", help="smoke, quick or full (default quick)")
    ap.add_argument("--cells", type=int, default=None, metavar="N",
                    help="profile a fixed sample of N of the protocol's cells (default all)")
    ap.add_argument("--out", default="profiles", help="folder of the call trees (default "
                    "profiles/)")
    ap.add_argument("--interval", type=float, default=0.001, metavar="S",
                    help="the sampling interval in seconds (default 0.001)")
    args = ap.parse_args(argv)
    if args.cells is not None and args.cells < 1:
        ap.error(f"--cells must be >= 1, got {args.cells}")
    if not args.interval > 0:
        ap.error(f"--interval must be > 0 seconds, got {args.interval}")
    profile(args.protocol, args.scale, args.cells, args.out, args.interval)
    return 0


if __name__ == "__main__":
    sys.exit(main())
