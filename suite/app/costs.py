"""What a reproduction costs, from what the runs measured: the record of one `run all`
(`run.json`, written by `bodyschema run all`), the cost table of REPRODUCTION.md and the
README's statement of how long `make figures` takes (both written by `bodyschema report`, never
typed), and the comparison of a run's costs with the committed ones (`make bench`, `costs`).

Every number comes from the manifests (`timings_s`: each cell's CPU and wall seconds measured
in the worker that ran it, its worker's start-up, the writing of the outputs) and from
`run.json` (the whole run's wall time, its process's CPU and peak memory, the largest worker's
peak memory, the time from the last cell to the last output, and, under `make figures`, the
time from `make`'s start, the virtual environment's bootstrap included).
"""
from __future__ import annotations

import json
import os
import resource
import sys
import time
from pathlib import Path

RUN_RECORD = "run.json"
README_BEGIN = "<!-- cost:begin (written by `bodyschema report` from the manifests) -->"
README_END = "<!-- cost:end -->"
# the targets of the issue on reproduction time (issue 32), against which the report measures
TARGET_WALL_S = 15 * 60
TARGET_CELLS_CPU_S = 1800.0
TARGET_PEAK_MB = 2048.0
# `make`'s start (epoch seconds), exported by the Makefile's figures target, and the file in
# which the Makefile's bootstrap of the virtual environment records how long it took
MAKE_START_ENV = "BODYSCHEMA_MAKE_START"
BOOTSTRAP_FILE = ".bootstrap_s"


def _process_age_s() -> float | None:
    """Seconds since this process started (Linux /proc), None where that cannot be read."""
    try:
        stat = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(stat[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def _bootstrap_s(make_start: float) -> float | None:
    """The seconds the virtual environment's bootstrap took, when it was built by this `make`
    (the Makefile writes them into .venv/BOOTSTRAP_FILE), else None."""
    path = Path(sys.prefix) / BOOTSTRAP_FILE
    try:
        if path.stat().st_mtime + 1 < make_start:
            return None
        return float(path.read_text().strip())
    except (OSError, ValueError):
        return None


def write_run_record(out: Path, results, stats: dict, args, started: float) -> dict:
    """Write `out/run.json`: the record of this `run all` (see the module's docstring)."""
    from .. import io, runner

    now = time.time()
    manifests = {}
    for res in results:
        try:
            manifests[res.protocol.id] = io.read_json(Path(res.out_dir) / "manifest.json")
        except (OSError, ValueError):
            continue
    timings = [m.get("timings_s", {}) for m in manifests.values()]
    total = lambda key: round(sum(float(t.get(key) or 0.0) for t in timings), 3)  # noqa: E731
    peaks = [t["worker_peak_mb"] for t in timings if t.get("worker_peak_mb")]
    own = resource.getrusage(resource.RUSAGE_SELF)
    age = _process_age_s()
    record = {
        "command": "bodyschema " + " ".join(sys.argv[1:]), "scale": args.scale,
        "jobs": args.jobs, "seed": args.seed, "git_commit": runner.git_commit(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        "cores": os.cpu_count(), "protocols": len(results),
        "cells": sum(r.cells for r in results),
        "cached_cells": sum(r.cached_cells for r in results),
        "failed_cells": sum(r.failed_cells for r in results),
        "wall_s": round(age if age is not None else now - started, 3),
        "stream_s": stats.get("stream_s"), "tail_s": stats.get("tail_s"),
        "cells_cpu_s": total("cells_cpu"), "startup_cpu_s": total("startup_cpu"),
        "writing_s": total("writing"), "writing_cpu_s": total("writing_cpu"),
        "main_cpu_s": round(own.ru_utime + own.ru_stime, 3),
        "peak_mb": {"main": round(own.ru_maxrss / 1024, 1),
                    "worker": round(max(peaks), 1) if peaks else None},
    }
    if record["stream_s"]:
        busy = record["cells_cpu_s"] + record["startup_cpu_s"]
        record["workers_busy"] = round(busy / (args.jobs * record["stream_s"]), 3)
    make_start = os.environ.get(MAKE_START_ENV)
    try:
        make_start = float(make_start) if make_start else None
    except ValueError:
        make_start = None
    if make_start is not None and 0 < now - make_start < 7 * 86400:
        record["make_wall_s"] = round(now - make_start, 3)
        record["venv_bootstrap_s"] = _bootstrap_s(make_start)
    io.write_json(Path(out) / RUN_RECORD, record)
    return record


def _read(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def protocol_costs(out_dir) -> list[dict]:
    """Per protocol run in `out_dir` (in the registry's order), what its manifest measured."""
    import protocols

    rows = []
    for pid in protocols.catalogue():
        m = _read(Path(out_dir) / pid / "manifest.json")
        if not m:
            continue
        t = m.get("timings_s", {}) if isinstance(m.get("timings_s"), dict) else {}
        rows.append({"protocol": pid, "scale": m.get("scale"), "cells": m.get("cells"),
                     "cached": m.get("cached_cells"), "commit": m.get("git_commit", ""),
                     "cells_cpu": t.get("cells_cpu"), "fit_cpu": t.get("fit_cpu"),
                     "window": t.get("cells"), "writing": t.get("writing"),
                     "startup_cpu": t.get("startup_cpu"),
                     "worker_peak_mb": t.get("worker_peak_mb")})
    return rows


def _num(x, fmt: str = ".1f") -> str:
    return "–" if x is None else format(float(x), fmt)


def _minutes(s: float) -> str:
    return f"{int(s // 60)} min {int(round(s % 60)):02d} s"


def statement(out_dir) -> str:
    """One paragraph: how long the run of `out_dir` took and what it cost, from its run.json
    and manifests; says which numbers are missing rather than guessing them."""
    run = _read(Path(out_dir) / RUN_RECORD)
    rows = protocol_costs(out_dir)
    measured = [r for r in rows if r["cells_cpu"] is not None]
    if not run:
        if not measured:
            return ("No run of this folder recorded its cost (no run.json, and no manifest with "
                    "`timings_s.cells_cpu`): run `make figures`.")
        cpu = sum(float(r["cells_cpu"]) for r in measured)
        return (f"No `run all` recorded this folder's run (no {RUN_RECORD}); the manifests of "
                f"{len(measured)} protocols sum to {cpu:,.0f} CPU-s of cells.")
    dirty = sorted({r["commit"] for r in rows if str(r["commit"]).endswith("+dirty")})
    wall = run.get("make_wall_s") or run["wall_s"]
    what = ("`make figures`" if run.get("make_wall_s") else f"`{run.get('command', 'run all')}`")
    boot = run.get("venv_bootstrap_s")
    parts = [f"{what} at scale {run.get('scale')} took **{_minutes(wall)}** wall on "
             f"{run.get('cores')} cores with {run.get('jobs')} workers"
             + (f" (the virtual environment's bootstrap, {boot:.0f} s, included)" if boot else
                (" (the virtual environment already built)" if run.get("make_wall_s") else ""))
             + f", commit {str(run.get('git_commit', '?'))[:12]}"
             + (", **from a dirty tree**" if str(run.get("git_commit", "")).endswith("+dirty")
                else "") + "."]
    parts.append(f"Its {run.get('cells'):,} cells ({run.get('cached_cells')} from the cache, "
                 f"{run.get('failed_cells')} failed) took {run['cells_cpu_s']:,.0f} CPU-s, "
                 f"their workers' start-up {run.get('startup_cpu_s', 0):,.0f} CPU-s, and the "
                 f"{run.get('protocols')} protocols' outputs {run.get('writing_s', 0):,.0f} s "
                 f"of writing (in a thread of the main process, beside the workers); the "
                 f"workers were busy {100 * run.get('workers_busy', 0):.0f} % of the "
                 f"{_minutes(run.get('stream_s') or 0)} in which cells ran, and "
                 f"{run.get('tail_s') or 0:.0f} s passed from the last cell to the last output.")
    peak = run.get("peak_mb", {})
    parts.append(f"Peak resident memory: {_num(peak.get('main'), '.0f')} MB in the main process, "
                 f"{_num(peak.get('worker'), '.0f')} MB in the largest worker.")
    targets = [f"wall {wall / TARGET_WALL_S:.2f} of {TARGET_WALL_S // 60} min",
               f"cells' CPU {run['cells_cpu_s'] / TARGET_CELLS_CPU_S:.2f} of "
               f"{TARGET_CELLS_CPU_S:,.0f} CPU-s"]
    worst = max([v for v in (peak.get("main"), peak.get("worker")) if v] or [0])
    if worst:
        targets.append(f"peak memory {worst / TARGET_PEAK_MB:.2f} of {TARGET_PEAK_MB:,.0f} MB")
    parts.append("Against the targets: " + ", ".join(targets) + ".")
    if dirty:
        parts.append(f"{len(dirty)} manifest commit(s) end in +dirty: {', '.join(dirty)}.")
    return " ".join(parts)


def cost_table(out_dir) -> list[str]:
    """Markdown rows: per protocol its cells, CPU of the cells and of their fits, its window of
    wall time in the shared stream, the writing of its outputs and the peak memory its workers
    had reached by its cells (a worker serves every protocol of the run: its peak is over its
    life so far), the costliest first, with the totals."""
    rows = sorted(protocol_costs(out_dir), key=lambda r: -float(r["cells_cpu"] or 0.0))
    out = ["| protocol | cells | cached | CPU of cells (s) | CPU of fits (s) | window (s) | "
           "writing (s) | workers' peak so far (MB) |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['protocol']} | {r['cells']} | {r['cached']} | {_num(r['cells_cpu'])} | "
                   f"{_num(r['fit_cpu'])} | {_num(r['window'])} | {_num(r['writing'])} | "
                   f"{_num(r['worker_peak_mb'], '.0f')} |")
    total = lambda key: sum(float(r[key] or 0.0) for r in rows)  # noqa: E731
    out.append(f"| all | {sum(int(r['cells'] or 0) for r in rows)} | "
               f"{sum(int(r['cached'] or 0) for r in rows)} | {total('cells_cpu'):.1f} | "
               f"{total('fit_cpu'):.1f} | – | {total('writing'):.1f} | – |")
    return out


def cost_section(out_dir) -> list[str]:
    """The cost section of REPRODUCTION.md."""
    return ["## What the reproduction cost", "", statement(out_dir), "",
            "Per protocol, from its manifest (`timings_s`): CPU seconds measured in the worker "
            "that ran each cell (one BLAS thread), its fits' share, the protocol's window in the "
            "stream of all protocols' cells (overlapping the others'), the writing of its "
            "outputs, and the largest resident memory its workers had reached by the end of its "
            "cells (the workers live through the whole run, so this is a peak over their life "
            "so far, not the protocol's own).", "", *cost_table(out_dir), ""]


def sync_readme(readme: Path, out_dir) -> bool:
    """Replace the README's block between README_BEGIN and README_END by the statement of
    `out_dir`'s run; False (nothing written) when the README has no such block."""
    from .. import io

    try:
        text = readme.read_text(encoding="utf-8")
    except OSError:
        return False
    head, sep, rest = text.partition(README_BEGIN)
    if not sep or README_END not in rest:
        return False
    body = readme_block(out_dir)
    new = head + README_BEGIN + "\n" + body + "\n" + README_END + rest.partition(README_END)[2]
    if new != text:
        io.write_text(readme, new)
    return True


def readme_block(out_dir) -> str:
    """The README's block: the statement, wrapped at 96 columns, and where the table is."""
    import textwrap

    rel = Path(out_dir).name
    return (textwrap.fill(statement(out_dir), 96) + "\n" + textwrap.fill(
        f"Per protocol: the table \"What the reproduction cost\" in [{rel}/REPRODUCTION.md]"
        f"({rel}/REPRODUCTION.md#what-the-reproduction-cost).", 96))


def committed_manifest(pid: str, repo: Path, rev: str = "HEAD") -> dict:
    """The manifest of `pid` as committed at `rev` in the repository at `repo` ({} if none)."""
    import subprocess

    try:
        out = subprocess.run(["git", "show", f"{rev}:results/{pid}/manifest.json"], cwd=repo,
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {}
    if out.returncode != 0:
        return {}
    try:
        data = json.loads(out.stdout)
    except ValueError:
        return {}
    return data if isinstance(data, dict) else {}


def compare(run_dir, repo: Path, rev: str = "HEAD") -> list[str]:
    """Lines: per protocol the CPU of its cells in the run of `run_dir` against the committed
    run's (at `rev`), as a ratio, and the totals; where either lacks the CPU (a manifest from
    before cells recorded it) the wall window is compared and the line says so."""
    lines = [f"{'protocol':20s} {'run CPU-s':>10s} {'committed':>10s} {'ratio':>7s}"]
    tot_new = tot_old = 0.0
    for r in sorted(protocol_costs(run_dir), key=lambda r: -float(r["cells_cpu"] or 0.0)):
        old = committed_manifest(r["protocol"], repo, rev).get("timings_s", {})
        new_v, old_v, what = r["cells_cpu"], old.get("cells_cpu"), ""
        if new_v is None or old_v is None:
            new_v, old_v, what = r["window"], old.get("cells"), "  (wall windows: no CPU recorded)"
        if not new_v or not old_v:
            lines.append(f"{r['protocol']:20s} {_num(new_v):>10s} {_num(old_v):>10s} "
                         f"{'–':>7s}")
            continue
        if not what:
            tot_new, tot_old = tot_new + float(new_v), tot_old + float(old_v)
        lines.append(f"{r['protocol']:20s} {float(new_v):10.1f} {float(old_v):10.1f} "
                     f"{float(new_v) / float(old_v):7.2f}{what}")
    if tot_old:
        lines.append(f"{'all (CPU)':20s} {tot_new:10.1f} {tot_old:10.1f} "
                     f"{tot_new / tot_old:7.2f}")
    run = _read(Path(run_dir) / RUN_RECORD)
    if run:
        wall = run.get("make_wall_s") or run.get("wall_s")
        lines.append(f"run: {_minutes(wall)} wall ({wall / TARGET_WALL_S:.2f} of the "
                     f"{TARGET_WALL_S // 60}-minute target), cells {run['cells_cpu_s']:,.0f} "
                     f"CPU-s ({run['cells_cpu_s'] / TARGET_CELLS_CPU_S:.2f} of "
                     f"{TARGET_CELLS_CPU_S:,.0f}), peak memory main "
                     f"{_num(run['peak_mb'].get('main'), '.0f')} MB, worker "
                     f"{_num(run['peak_mb'].get('worker'), '.0f')} MB (target "
                     f"{TARGET_PEAK_MB:,.0f})")
    return lines


def bench(run_dir: str | None = None) -> None:
    """`python -m suite.app.bench costs`: the last full run in results/ (or `run_dir`) against
    the committed one, protocol by protocol."""
    repo = Path(__file__).resolve().parents[2]
    run_dir = Path(run_dir) if run_dir else repo / "results"
    print(f"cost of the run in {run_dir} against the committed run (git HEAD), CPU of cells:")
    for line in compare(run_dir, repo):
        print("  " + line)
