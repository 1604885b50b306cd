"""What runs in a worker: one cell, from its `Cell` to its rows and arrays (`run_cell`).

The isolated pool (`suite.pool`) and the Dask cluster (`suite.cluster`) call `run_cell` in
their worker processes; the runner (`suite.runner`) hands them the cells. The path of one cell:
the data function (suite.data) -> a new learner (learners.create) -> the schedule
(suite.schedules: batch or online) -> rows of the tidy table (suite.table) and, for recorded
cells, arrays for the recording and figure. A cell that raises becomes rows with status "error"
and its message; a cell that the schedule skips (a time budget, or a learner whose optional
package is not installed) gets status "skipped" with the reason.
"""
from __future__ import annotations

import time
import traceback
import warnings
from pathlib import Path

# threadpool_limits (run_cell) limits only the BLAS libraries already loaded: scipy's own OpenBLAS,
# loaded here, and not lazily by a cell's first scipy.linalg call, so that the first cell of a
# worker also runs on one BLAS thread (its bits then equal every later cell's: measured, a
# Cholesky least-squares fit of 4000 samples otherwise differed in the 15th digit)
import scipy.linalg  # noqa: F401
from threadpoolctl import threadpool_limits

from . import schedules
from .loading import load_callable
from .protocol import TIMING, WARNINGS, Cell  # noqa: F401 - WARNINGS: the runner's too


def _base(cell: Cell) -> dict:
    """The columns every row of a cell carries: protocol, learner, repetition, its parameters."""
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in cell.params if k != "splits"}
    return {"protocol": cell.protocol, "learner": cell.learner, "repetition": cell.repetition,
            **params}


def failed(cell: Cell, status: str, message: str, **extra):
    """The result of a cell that did not finish: a row per test split with `extra` columns,
    `status` and the message."""
    base = _base(cell)
    return cell.index, [{**base, "split": s, **extra, "status": status, "error": message}
                        for s in dict(cell.params).get("splits") or ("",)], {}




def run_cell(cell: Cell):
    """(index, rows, artifacts): rows carry the cell's parameters; an exception becomes rows
    with status 'error' and the message, so a sweep always has a row for every cell. The
    warnings the cell raised are collected (artifacts[WARNINGS], each once), not printed
    through the progress display. Its cost is artifacts[TIMING]: the CPU seconds of this process
    (`time.process_time`; one BLAS thread, so that is the cell's work) and the wall seconds
    (which also count whatever else ran on the core), data, fit and evaluation together."""
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        index, rows, artifacts = _run_cell(cell)
    seen = list(dict.fromkeys(f"{w.category.__name__}: {w.message} ({Path(w.filename).name}:"
                              f"{w.lineno})" for w in caught))
    timing = {"cpu_s": time.process_time() - c0, "wall_s": time.perf_counter() - t0}
    artifacts = {**artifacts, TIMING: timing, **({WARNINGS: seen} if seen else {})}
    return index, rows, artifacts


def _run_cell(cell: Cell):
    # One BLAS thread per cell: results do not depend on --jobs, and workers do not oversubscribe.
    with threadpool_limits(limits=1):
        try:
            schedules.require(cell.learner)  # an optional package missing: skipped, no work
            data = load_callable(cell.data)(cell)
            rows, artifacts = schedules.run(cell, data)
        except schedules.Skipped as exc:  # not a failure: the reason is the message
            extra = exc.args[1] if len(exc.args) > 1 else {}
            return failed(cell, "skipped", exc.args[0],
                          **{"n_train": dict(cell.params).get("n_train"), **extra})
        except MemoryError as exc:
            return failed(cell, "out-of-memory", f"MemoryError: {exc}")
        except ImportError as exc:
            if "failed to map segment" in str(exc) or "Cannot allocate memory" in str(exc):
                # a shared library that did not fit under the memory limit (--cell-memory)
                return failed(cell, "out-of-memory", f"a module did not fit in the cell's "
                              f"memory limit (--cell-memory): {type(exc).__name__}: {exc}")
            return failed(cell, "error", f"{type(exc).__name__}: {exc}",
                          traceback=traceback.format_exc(limit=-3))
        except Exception as exc:  # recorded, not raised: the sweep goes on
            return failed(cell, "error", f"{type(exc).__name__}: {exc}",
                          traceback=traceback.format_exc(limit=-3))
    return cell.index, [{**_base(cell), "status": "ok", "error": "", **row} for row in rows], \
        artifacts
