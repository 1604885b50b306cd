"""Runs a protocol's cells (serially or in worker processes) and writes its outputs.

The path of one cell: `Protocol.cells` -> `run_cell` -> the data function (suite.data) -> a new
learner (learners.create) -> the schedule (suite.schedules: batch or online) -> rows of the
tidy table (suite.table) and, for recorded cells, arrays for the recording and figure.

`results/<id>/`: results.csv, figure.png, figure.pdf, claims.json, summary.md, manifest.json,
recording.rrd and (when the figure needs arrays) artifacts.npz, each written atomically. A cell
that raises becomes rows with status "error" and its message; the run goes on. A cell that the
schedule skips (a time budget, or a learner whose optional package is not installed) gets
status "skipped" with the reason.
"""
from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from threadpoolctl import threadpool_limits

from . import __version__, io, report, schedules
from .loading import load_callable
from .protocol import Cell, Protocol, UsageError
from .table import tidy

REPO = Path(__file__).resolve().parent.parent


def run_cell(cell: Cell):
    """(index, rows, artifacts): rows carry the cell's parameters; an exception becomes rows
    with status 'error' and the message, so a sweep always has a row for every cell."""
    params = {k: v for k, v in cell.params if k != "splits"}
    base = {"protocol": cell.protocol, "learner": cell.learner, "repetition": cell.repetition,
            **{k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items()}}
    splits = dict(cell.params).get("splits") or ("",)
    # One BLAS thread per cell: results do not depend on --jobs, and workers do not oversubscribe.
    with threadpool_limits(limits=1):
        try:
            schedules.require(cell.learner)  # an optional package missing: skipped, no work
            data = load_callable(cell.data)(cell)
            rows, artifacts = schedules.run(cell, data)
        except schedules.Skipped as exc:  # not a failure: the reason is the message
            extra = exc.args[1] if len(exc.args) > 1 else {}
            return cell.index, [{**base, "split": s, "n_train": params.get("n_train"),
                                 **extra, "status": "skipped", "error": exc.args[0]}
                                for s in splits], {}
        except MemoryError as exc:
            return cell.index, [{**base, "split": s, "status": "out-of-memory",
                                 "error": f"MemoryError: {exc}"} for s in splits], {}
        except Exception as exc:  # recorded, not raised: the sweep goes on
            msg = f"{type(exc).__name__}: {exc}"
            tb = traceback.format_exc(limit=-3)
            return cell.index, [{**base, "split": s, "status": "error", "error": msg,
                                 "traceback": tb} for s in splits], {}
    return cell.index, [{**base, "status": "ok", "error": "", **row} for row in rows], artifacts


@dataclass
class RunResult:
    protocol: Protocol
    table: pd.DataFrame
    claims: list[dict]
    failed_cells: int
    out_dir: Path
    output_errors: list[str]
    wall_s: float
    failures: list[str] = None

    @property
    def ok(self) -> bool:
        return self.failed_cells == 0 and not self.output_errors


# Limits that protect a 2-core, 8 GB laptop; a protocol may set its own (cell_timeout_s,
# cell_memory_gb) and the command line overrides both (--cell-timeout, --cell-memory).
CELL_TIMEOUT_S = 3600.0
CELL_MEMORY_GB = 6.0


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the finished cells are in the cache."""

    def __init__(self, kept: int, total: int):
        super().__init__(f"interrupted: {kept} of {total} cells finished and kept in the cache; "
                         "run the same command again to compute only the rest")
        self.kept, self.total = kept, total


def execute(cells: list[Cell], jobs: int = 1, progress: bool = True, desc: str = "",
            cache=None, timeout_s: float | None = CELL_TIMEOUT_S,
            memory_gb: float | None = CELL_MEMORY_GB, scheduler=None, bar=None):
    """(rows, artifacts) of every cell, in cell order. Cells found in `cache` are not run;
    every other cell runs isolated (suite.pool) or on a Dask cluster (`scheduler`: an address,
    "local", or a distributed.Client), and is stored in the cache as it finishes, so an
    interrupted sweep loses nothing it finished."""
    from tqdm import tqdm

    results: dict[int, tuple] = {}
    todo = []
    stats = {"cached": 0}
    for cell in cells:
        hit = cache.get(cell) if cache is not None else None
        if hit is not None:
            results[cell.index] = hit[1:]
        else:
            todo.append(cell)
    by_index = {c.index: c for c in todo}
    stats["cached"] = len(cells) - len(todo)
    own_bar = bar is None
    if own_bar:
        bar = tqdm(total=len(cells), desc=desc, unit="cell", disable=not progress,
                   dynamic_ncols=True, file=sys.stderr)
    bar.update(len(cells) - len(todo))
    if cache is not None and len(todo) < len(cells):
        bar.set_postfix_str(f"{len(cells) - len(todo)} cached")

    def on_result(result):
        idx, rows, art = result
        results[idx] = (rows, art)
        if cache is not None:
            cache.put(by_index[idx], result)
        bar.update()

    try:
        if not todo:
            pass
        elif scheduler is not None:
            from . import cluster
            cluster.run(todo, scheduler, on_result, jobs)
        else:
            from . import pool
            pool.run(todo, jobs, on_result, timeout_s, memory_gb)
    except KeyboardInterrupt:
        raise Interrupted(len(results), len(cells)) from None
    finally:
        if own_bar:
            bar.close()
    execute.last_cached = stats["cached"]
    return [results[c.index] for c in cells]


def check_output(out_dir: Path) -> None:
    """The output folder must be (or become) a writable folder: checked before any cell runs."""
    out_dir = Path(out_dir)
    probe = out_dir
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise UsageError(f"output folder {out_dir}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"output folder {out_dir}: {probe} is not writable")


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one step (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, exchange = -100, 2
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), exchange) == 0


def publish(staging: Path, out: Path) -> None:
    """Put the complete output set `staging` in place of `out`: a kill leaves either the whole
    old set or the whole new one."""
    if not out.exists():
        os.rename(staging, out)
    elif _exchange(staging, out):
        shutil.rmtree(staging, ignore_errors=True)   # staging now holds the old set
    else:  # no atomic exchange: two renames, the old set kept until the new one is in place
        old = out.with_name(f".old-{out.name}-{os.getpid()}")
        os.rename(out, old)
        os.rename(staging, out)
        shutil.rmtree(old, ignore_errors=True)


def clean_stale(out_dir: Path, pid: str) -> None:
    """Leftovers of killed runs: staging folders, old sets and half-written temporary files."""
    if not out_dir.is_dir():
        return
    for stale in [*out_dir.glob(f".staging-{pid}-*"), *out_dir.glob(f".old-{pid}-*")]:
        if not (out_dir / pid).exists() and stale.name.startswith(".old-"):
            os.rename(stale, out_dir / pid)     # a run killed between its two renames
            continue
        shutil.rmtree(stale, ignore_errors=True)
    folder = out_dir / pid
    if folder.is_dir():
        for tmp in folder.glob(".*.*"):
            if tmp.is_file():
                tmp.unlink(missing_ok=True)


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True,
                             timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + ("+dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions() -> dict[str, str]:
    import matplotlib
    import mujoco
    import numpy
    import rerun
    import sklearn
    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "mujoco": mujoco.__version__, "scikit-learn": sklearn.__version__,
            "pandas": pd.__version__, "matplotlib": matplotlib.__version__,
            "rerun-sdk": rerun.__version__, "bodyschema-suite": __version__}


def figure_artifacts(protocol: Protocol, cells, artifacts) -> dict:
    """The arrays the figure draws: `protocol.figure_artifacts` keys of the first recorded cell
    that has them (saved as artifacts.npz, so `bodyschema plot` redraws without running)."""
    for cell in cells:
        art = artifacts.get(cell.index, {})
        if protocol.figure_artifacts and all(k in art for k in protocol.figure_artifacts):
            return {k: art[k] for k in protocol.figure_artifacts}
    return {}


def run(protocol: Protocol, scale: str = "full", out_dir: str | Path = "results", jobs: int = 1,
        seed: int = 0, learners=None, progress: bool = True, command: str = "",
        record: bool = True, overrides: dict | None = None, cache=None,
        cell_timeout_s: float | None = None, cell_memory_gb: float | None = None,
        scheduler=None, bar=None) -> RunResult:
    """Run every cell of `protocol` at `scale` and write its complete output set to
    `out_dir/<id>/`. Bad input (seed, learners, output folder) is refused before any cell."""
    start = time.time()
    if not isinstance(seed, int) or seed < 0:
        raise UsageError(f"seed must be a non-negative integer, got {seed!r}")
    for spec in dict.fromkeys(map(str, learners or protocol.own_learners(scale))):
        schedules.check_learner(protocol, spec)
    out_dir = Path(out_dir)
    check_output(out_dir)
    cells = protocol.cells(scale, seed, learners, overrides)
    if protocol.validate:
        check = load_callable(protocol.validate)
        for params in dict.fromkeys(c.params for c in cells):
            try:
                check(dict(params))
            except ValueError as exc:
                raise UsageError(f"protocol {protocol.id!r}: {exc}") from None
    timeout = cell_timeout_s or protocol.cell_timeout_s or CELL_TIMEOUT_S
    memory = cell_memory_gb or protocol.cell_memory_gb or CELL_MEMORY_GB
    done = execute(cells, jobs=jobs, progress=progress, desc=f"{protocol.id} ({scale})",
                   cache=cache, timeout_s=timeout, memory_gb=memory, scheduler=scheduler, bar=bar)
    rows = [r for rows, _ in done for r in rows]
    artifacts = {c.index: art for c, (_, art) in zip(cells, done) if art}
    table = tidy(rows)
    statuses = [{r["status"] for r in rows} for rows, _ in done]
    failed = sum(1 for s in statuses if s & FAILED)
    skipped = sum(1 for s in statuses if "skipped" in s)
    failures = [f"{c.describe()}: {rows[0]['status']}: {str(rows[0].get('error', '')).splitlines()[0]}"
                for c, (rows, _) in zip(cells, done)
                if rows and {r["status"] for r in rows} & FAILED]
    cell_s = time.time() - start

    out_dir.mkdir(parents=True, exist_ok=True)
    clean_stale(out_dir, protocol.id)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{protocol.id}-", dir=out_dir))
    os.chmod(staging, 0o755)
    try:
        errors = _write_outputs(protocol, scale, seed, jobs, learners, overrides, command, record,
                                cells, done, artifacts, table, failed, skipped, start, cell_s,
                                staging)
        publish(staging, out_dir / protocol.id)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    wall = time.time() - start
    out = out_dir / protocol.id
    claims = io.read_json(out / "claims.json")["claims"]
    return RunResult(protocol, table, claims, failed, out, errors, wall, failures)


FAILED = {"error", "invalid", "timeout", "out-of-memory", "crashed"}


def _write_outputs(protocol, scale, seed, jobs, learners, overrides, command, record, cells,
                   done, artifacts, table, failed, skipped, start, cell_s, out: Path) -> list:
    with io.atomic_path(out / "results.csv") as tmp:
        table.to_csv(tmp, index=False)
    claims = report.evaluate_claims(protocol, table)
    io.write_json(out / "claims.json", {"protocol": protocol.id, "scale": scale, "claims": claims})

    errors = []
    kept = figure_artifacts(protocol, cells, artifacts)
    if kept:
        io.write_arrays(out / "artifacts.npz", kept)
    if protocol.figure is not None:
        try:
            report.save_figure(protocol.figure(table, protocol, kept), out / "figure")
        except Exception as exc:
            errors.append(f"figure: {type(exc).__name__}: {exc}")
    if record:
        from . import recording
        try:
            with io.atomic_path(out / "recording.rrd") as tmp:
                recording.record(tmp, protocol, cells, artifacts, table)
        except Exception as exc:
            errors.append(f"recording: {type(exc).__name__}: {exc}")

    wall = time.time() - start
    manifest = {
        "protocol": protocol.id, "title": protocol.title, "thesis": protocol.thesis_ref,
        "command": command or " ".join(sys.argv), "scale": scale, "seed": seed, "jobs": jobs,
        "learners": list(learners or protocol.learners), "overrides": overrides or {},
        "rows": len(table), "columns": list(table.columns),
        "cells": len(cells), "cached_cells": getattr(execute, "last_cached", 0),
        "failed_cells": failed, "skipped_cells": skipped, "output_errors": errors,
        "versions": versions(), "git_commit": git_commit(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(start)),
        "timings_s": {"cells": round(cell_s, 3), "total": round(wall, 3),
                      "fit_total": round(sum(float(rows[0].get("fit_s") or 0.0)
                                             for rows, _ in done if rows), 3)},
    }
    io.write_json(out / "manifest.json", manifest)
    io.write_text(out / "summary.md", report.summary_markdown(protocol, table, claims, manifest))
    return errors
