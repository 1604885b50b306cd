"""Runs a protocol's cells (in worker processes) and writes its outputs.

The cells of `Protocol.cells` go to isolated worker processes (suite.pool) or to a Dask cluster
(suite.cluster), where `suite.worker.run_cell` turns each into rows of the tidy table
(suite.table) and, for recorded cells, arrays for the recording and figure.

`run` does one protocol: `prepare` (bad input refused, cells expanded), its cells (`run_plan`),
`finish` (the outputs). `run_many` (`bodyschema run all`) takes every protocol prepared first,
streams the cells of all of them through one pool run and finishes each protocol as soon as its
cells are in.

`results/<id>/`: results.csv, figure.png, figure.pdf, claims.json, summary.md, manifest.json,
recording.rrd and (when the figure needs arrays) artifacts.npz, each written atomically. A cell
that raises becomes rows with status "error" and its message (suite.worker); the run goes on.
"""
from __future__ import annotations

import contextlib
import dataclasses
import difflib
import functools
import os
import platform
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from threadpoolctl import threadpool_limits

from . import data, io, locks, outputs, params, schedules
from .data import file_params_of
from .loading import load_callable
from .protocol import Cell, Protocol, UsageError
from .table import tidy
from .version import __version__

REPO = Path(__file__).resolve().parent.parent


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
    warnings: int = 0       # warnings the cells (and the outputs' code) raised, in warnings.log
    cached_cells: int = 0
    cells: int = 0

    @property
    def ok(self) -> bool:
        return self.failed_cells == 0 and not self.output_errors


# Limits that protect a 2-core, 8 GB laptop; a protocol may set its own (cell_timeout_s,
# cell_memory_gb) and the command line overrides both (--cell-timeout, --cell-memory).
CELL_TIMEOUT_S = 3600.0
CELL_MEMORY_GB = 6.0
# below this a worker cannot even import its learner (an ImportError, not an out-of-memory)
MIN_CELL_MEMORY_GB = 1.0


def _finite_positive(value) -> bool:
    import math

    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value) and value > 0


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the finished cells are in the cache."""

    def __init__(self, kept: int, total: int):
        super().__init__(f"interrupted: {kept} of {total} cells finished and kept in the cache; "
                         "run the same command again to compute only the rest")
        self.kept, self.total = kept, total


@contextlib.contextmanager
def _progress(bar, total: int, desc: str, progress: bool):
    """`bar` if given (the caller's, e.g. the CLI's overall bar), else a bar of our own."""
    if bar is not None:
        yield bar
        return
    from tqdm import tqdm
    with tqdm(total=total, desc=desc, unit="cell", disable=not progress, dynamic_ncols=True,
              file=sys.stderr, bar_format=BAR_FORMAT) as own:
        yield own


# tqdm's own estimate counts cells, which differ in cost by orders of magnitude: the bar shows
# the estimate from each cell's expected cost instead (`_CostEta`, in its postfix)
BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]"
RESULTS = Path(__file__).resolve().parents[1] / "results"   # the committed full-scale runs
SIZE_PARAMS = ("n_train", "n_learn", "n_samples", "m")


@functools.lru_cache(maxsize=None)
def _committed(protocol_id: str) -> dict:
    """A protocol's committed full-scale manifest ({} when there is none: a user's protocol, an
    installed package without results/)."""
    try:
        m = io.read_json(RESULTS / protocol_id / "manifest.json")
    except (OSError, ValueError):
        return {}
    return m if isinstance(m, dict) else {}


def _mean_cell_s(protocol_id: str) -> float | None:
    """A protocol's mean cost per cell in its committed full-scale run: the CPU its cells took
    where the manifest has it (`cost_summary`), else its cells' window of wall time per cell;
    None without a committed run."""
    m = _committed(protocol_id)
    try:
        t = m.get("timings_s", {})
        if t.get("timed_cells") and t.get("cells_cpu"):
            n, total = int(t["timed_cells"]), float(t["cells_cpu"])
        else:
            n, total = int(m["cells"]), float(t["cells"])
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    return total / n if n > 0 and total > 0 else None


def _learner_cost(protocol_id: str, learner: str) -> tuple[float, float | None] | None:
    """(mean CPU seconds per cell, mean sample count) of `learner`'s cells in the protocol's
    committed run, None when the manifest does not have them."""
    entry = _committed(protocol_id).get("timings_s", {}).get("by_learner", {}).get(learner)
    try:
        n, cpu = int(entry["cells"]), float(entry["cpu_s"])
        size = entry.get("mean_size")
        return (cpu / n, float(size) if size else None) if n > 0 and cpu > 0 else None
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def expected_costs(cells) -> dict[int, float]:
    """Each cell's expected cost in seconds (by `id`): its learner's mean CPU per cell in the
    protocol's committed full-scale run, times the cell's sample count against that learner's
    mean there (`SIZE_PARAMS`, where both have one); without that, its protocol's mean cell
    cost there (`_mean_cell_s`; the median over the stream's protocols where there is none),
    times the cell's sample count against its protocol's mean in this run."""
    cells = list(cells)
    means = {c.protocol: _mean_cell_s(c.protocol) for c in cells}
    known = sorted(v for v in means.values() if v)
    fallback = known[len(known) // 2] if known else 1.0
    sizes: dict[str, list[float]] = {}
    size_of = {}
    for c in cells:
        n = _size(c)
        size_of[id(c)] = n
        if n is not None:
            sizes.setdefault(c.protocol, []).append(n)
    out = {}
    for c in cells:
        n, here = size_of[id(c)], sizes.get(c.protocol)
        by_learner = _learner_cost(c.protocol, c.learner)
        if by_learner is not None:
            mean, mean_size = by_learner
            out[id(c)] = mean * (n / mean_size if n is not None and mean_size else 1.0)
            continue
        share = n / (sum(here) / len(here)) if n is not None and here else 1.0
        out[id(c)] = (means[c.protocol] or fallback) * share
    return out


# A protocol whose cells are expected to cost less than this in all (CPU seconds) runs first in
# `stream_order`: its outputs are then written while the long cells of the others run, not at
# the end of the stream with a core idle
SMALL_PROTOCOL_S = 60.0


def stream_order(cells, costs: dict[int, float]) -> list:
    """The order in which to hand `cells` out to the workers, so that the run does not end on
    one long cell with the other core idle: first the cells of the small protocols (expected to
    cost less than SMALL_PROTOCOL_S in all, in their protocols' order: their outputs are written
    while the long cells run), then the other protocols, the one with the longest expected cell
    first, each one's cells the longest expected first. A protocol's cells stay together, so
    that few protocols are in flight at once (the main process holds each one's arrays until
    its last cell is in). Ties keep the given order."""
    totals: dict[str, float] = {}
    longest: dict[str, float] = {}
    for c in cells:
        cost = costs.get(id(c), 0.0)
        totals[c.protocol] = totals.get(c.protocol, 0.0) + cost
        longest[c.protocol] = max(longest.get(c.protocol, 0.0), cost)
    rank = {pid: i for i, pid in enumerate(dict.fromkeys(c.protocol for c in cells))}
    first = [c for c in cells if totals[c.protocol] < SMALL_PROTOCOL_S]
    rest = [c for c in cells if totals[c.protocol] >= SMALL_PROTOCOL_S]
    return first + sorted(rest, key=lambda c: (-longest[c.protocol], rank[c.protocol],
                                               -costs.get(id(c), 0.0)))


class _CostEta:
    """The time left, from the expected cost of the cells still to come (`expected_costs`) and
    the time the finished ones took per unit of expected cost; shown in the bar's postfix, at
    each result and on the bar's clock (`_ticking`)."""

    def __init__(self, bar, costs: dict[int, float], cached: int):
        self.bar, self.costs, self.cached = bar, costs, cached
        self.total, self.done, self.per_unit = sum(costs.values()), 0.0, None
        self.start = time.time()

    def finished(self, cell) -> None:
        self.done += self.costs.get(id(cell), 0.0)
        if self.done > 0:
            self.per_unit = (time.time() - self.start) / self.done
        self.show()

    def left_s(self) -> float | None:
        if self.per_unit is None:
            return None
        return max(0.0, self.per_unit * self.total - (time.time() - self.start))

    def show(self) -> None:
        parts = [f"{self.cached} cached"] if self.cached else []
        left = self.left_s()
        if left is not None:
            parts.append(f"ETA {int(left) // 60}:{int(left) % 60:02d} by cost")
        if hasattr(self.bar, "set_postfix_str"):
            self.bar.set_postfix_str(", ".join(parts))


@contextlib.contextmanager
def _ticking(bar, every_s: float = 1.0):
    """Redraw `bar` on a clock (elapsed time and ETA move between cells too)."""
    stop = threading.Event()

    def tick():
        while not stop.wait(every_s):
            with contextlib.suppress(Exception):
                eta = getattr(bar, "cost_eta", None)
                if eta is not None:
                    eta.show()      # the estimate counts down between results
                bar.refresh()
    thread = threading.Thread(target=tick, daemon=True, name="progress-clock")
    if hasattr(bar, "refresh") and not getattr(bar, "disable", False):
        thread.start()
    try:
        yield bar
    finally:
        stop.set()
        if thread.is_alive():
            thread.join(2 * every_s)


def _stream(cells, jobs: int, on_cell, cache, scheduler, bar, limits, on_start=None) -> int:
    """Hand every cell's (rows, artifacts) to `on_cell(cell, rows, artifacts, cached)`: the
    cells found in `cache` first (they are not run), every other as it finishes, after storing
    it in the cache, so an interrupted sweep loses nothing it finished. Those run in
    `stream_order` (small protocols first, then the longest expected cells first) on isolated
    workers (suite.pool; `limits(cell)` is the cell's (timeout_s, memory_gb)) or on a
    Dask cluster (`scheduler`: an address, "local", or a distributed.Client); `on_start(cell)`
    as each is handed out. A cell that is another's under a different protocol's name (the same
    experiment read by several protocols, `Protocol.cells_of`) with the same limits runs once:
    its rows are handed to each, under each one's name. Returns how many came from the cache; Ctrl-C raises
    Interrupted."""
    todo, kinds, copies = [], {}, {}  # copies: id of the cell that runs -> the cells it serves
    for cell in cells:
        hit = cache.get(cell) if cache is not None else None
        if hit is not None:
            on_cell(cell, *hit[1:], True)
        elif (key := _identity(cell, limits)) in kinds:
            kinds[key].append(cell)  # runs with the first of its kind
        else:
            kinds[key] = copies[id(cell)] = [cell]
            todo.append(cell)
    cached = kept = len(cells) - sum(len(same) for same in kinds.values())
    bar.update(cached)
    costs = expected_costs(todo)
    todo = stream_order(todo, costs)
    eta = _CostEta(bar, costs, cached)
    with contextlib.suppress(AttributeError, TypeError):
        bar.cost_eta = eta
    eta.show()

    def on_result(cell, result):
        nonlocal kept
        if cache is not None:
            cache.put(cell, result)
        _, rows, artifacts = result
        eta.finished(cell)
        for copy in copies[id(cell)]:
            kept += 1
            bar.update()
            on_cell(copy, copy.own_rows(rows), artifacts, False)

    def started(cell):
        for copy in copies[id(cell)]:
            on_start(copy)

    try:
        if not todo:
            pass    # all cached: neither the pool nor the cluster (nor their imports) needed
        elif scheduler is not None:
            from . import cluster

            cluster.run(todo, scheduler, on_result, jobs, on_start and started, limits)
        else:
            from . import pool
            pool.run(todo, jobs, on_result, limits, on_start and started)
    except KeyboardInterrupt:
        raise Interrupted(kept, len(cells)) from None
    return cached


def _identity(cell: Cell, limits) -> tuple:
    """What a cell computes, whichever protocol's name it runs under, and under which limits."""
    return repr(dataclasses.replace(cell, protocol=cell.stream or cell.protocol, stream="",
                                    index=0)), limits(cell)


def execute(cells: list[Cell], jobs: int = 1, progress: bool = True, desc: str = "",
            cache=None, timeout_s: float | None = CELL_TIMEOUT_S,
            memory_gb: float | None = CELL_MEMORY_GB, scheduler=None, bar=None):
    """(rows, artifacts) of every cell, in cell order. Cells found in `cache` are not run;
    every other cell runs isolated (suite.pool) or on a Dask cluster (`scheduler`: an address,
    "local", or a distributed.Client), and is stored in the cache as it finishes, so an
    interrupted sweep loses nothing it finished."""
    with _progress(bar, len(cells), desc, progress) as bar:
        return _in_order(cells, jobs, cache, scheduler, bar, lambda cell: (timeout_s, memory_gb))[0]


def _in_order(cells, jobs: int, cache, scheduler, bar, limits) -> tuple[list, int]:
    """(the (rows, artifacts) of every cell in cell order, how many came from the cache)."""
    results: dict[int, tuple] = {}

    def on_cell(cell, rows, artifacts, cached):
        results[cell.index] = (rows, artifacts)

    cached = _stream(cells, jobs, on_cell, cache, scheduler, bar, limits)
    return [results[c.index] for c in cells], cached


def check_output(out_dir: Path) -> None:
    """The output folder must be (or become) a writable folder: checked before any cell runs."""
    out_dir = Path(out_dir)
    probe = out_dir
    while not probe.exists():
        if probe.is_symlink():
            raise UsageError(f"output folder {out_dir}: {probe} is a broken symbolic link (to "
                             f"{os.readlink(probe)}, which does not exist)")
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


def _live_owner(name: str) -> bool:
    """Whether the staging folder or old set `name` belongs to a process that still runs (its
    pid is in its name: `.staging-<id>-p<pid>-...`, `.old-<id>-<pid>`)."""
    import re

    m = re.search(r"-p(\d+)-[^-]*$", name) if name.startswith(".staging-") else \
        re.search(r"-(\d+)$", name)
    return bool(m) and locks.alive(int(m.group(1)))


def clean_stale(out_dir: Path, pid: str) -> None:
    """Leftovers of killed runs: staging folders, old sets and half-written temporary files
    (never those of a run that is still alive)."""
    if not out_dir.is_dir():
        return
    for stale in [*out_dir.glob(f".staging-{pid}-*"), *out_dir.glob(f".old-{pid}-*")]:
        if _live_owner(stale.name):
            continue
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
        # the outputs are not the code: a run that writes results/ (make figures) leaves the
        # tree clean for the manifests of the protocols written after the first
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                ".", ":(exclude)results"], cwd=REPO,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + ("+dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions() -> dict[str, str]:
    """The versions of Python and the libraries that shape the outputs: a library's own
    `__version__` when it is imported, else its installed distribution's (importing
    scikit-learn only to read its version cost a fully cached rerun 3 s)."""
    from importlib import metadata

    def of(module: str, dist: str) -> str:
        if module in sys.modules and hasattr(sys.modules[module], "__version__"):
            return sys.modules[module].__version__
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return getattr(__import__(module), "__version__", "unknown")

    return {"python": platform.python_version(), "numpy": of("numpy", "numpy"),
            "mujoco": of("mujoco", "mujoco"), "scikit-learn": of("sklearn", "scikit-learn"),
            "pandas": pd.__version__, "matplotlib": of("matplotlib", "matplotlib"),
            "rerun-sdk": of("rerun", "rerun-sdk"), "bodyschema-suite": __version__}


def figure_artifacts(protocol: Protocol, cells, artifacts) -> dict:
    """The arrays the figure draws: `protocol.figure_artifacts` keys of the first recorded cell
    that has them (saved as artifacts.npz, so `bodyschema plot` redraws without running)."""
    for cell in cells:
        art = artifacts.get(cell.index, {})
        if protocol.figure_artifacts and all(k in art for k in protocol.figure_artifacts):
            return {k: art[k] for k in protocol.figure_artifacts}
    return {}


@dataclass
class Plan:
    """One protocol's run, checked and expanded into its cells before any cell runs
    (`prepare`); `finish` writes its outputs from the cells' results."""
    protocol: Protocol
    scale: str
    out_dir: Path
    jobs: int
    seed: int
    learners: list | None
    overrides: dict | None
    command: str
    record: bool
    cells: list[Cell]
    timeout_s: float      # each cell's limits (suite.pool)
    memory_gb: float
    add_learners: tuple = ()   # run beside the protocol's (or `learners`), `--add-learner`


def prepare(protocol: Protocol, scale: str = "full", out_dir: str | Path = "results",
            jobs: int = 1, seed: int = 0, learners=None, command: str = "", record: bool = True,
            overrides: dict | None = None, cell_timeout_s: float | None = None,
            cell_memory_gb: float | None = None, cache=None, add_learners=None) -> Plan:
    """The run of `protocol` at `scale` into `out_dir/<id>/`, its cells expanded. Bad input
    (scale, learners, seed, jobs, limits, output folder, `overrides` the protocol does not have
    at that scale (`settable`) or its `validate` refuses) raises UsageError here, the one place these are checked, so a caller that prepares
    every protocol first refuses it before any cell runs; the messages name the command line's
    options. Limits: the command line's, else the protocol's, else the harness's defaults.
    With the run's `cache`, a learner whose every cell is in it is not checked again (it was
    when they were computed, by the same code: their keys say so), so a fully cached rerun
    imports no learner. `add_learners` run beside the protocol's learners (or `learners`),
    `--add-learner`."""
    if scale in protocol.scales:   # else `cells` names the scales it has
        check_overrides(protocol, scale, overrides)
    add_learners = tuple(map(str, add_learners or ()))
    cells = protocol.cells(scale, seed, learners, overrides, add_learners)
    check_added(protocol, scale, learners, add_learners)
    specs = list(dict.fromkeys(map(str, [*(learners or protocol.own_learners(scale)),
                                         *add_learners])))
    for spec in specs if cache is None else ():
        schedules.check_learner(protocol, spec)
    if not isinstance(jobs, int) or jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {jobs!r}")
    if not isinstance(seed, int) or seed < 0:
        raise UsageError(f"--seed must be a non-negative integer, got {seed!r}")
    if cell_timeout_s is not None and not _finite_positive(cell_timeout_s):
        raise UsageError(f"--cell-timeout must be a finite number of seconds > 0, got "
                         f"{cell_timeout_s}")
    if cell_memory_gb is not None and not _finite_positive(cell_memory_gb):
        raise UsageError(f"--cell-memory must be a finite number of GB > 0, got {cell_memory_gb}")
    if cell_memory_gb is not None and cell_memory_gb < MIN_CELL_MEMORY_GB:
        raise UsageError(f"--cell-memory {cell_memory_gb:g} GB is less than a worker needs to "
                         f"import the suite ({MIN_CELL_MEMORY_GB:g} GB at least)")
    out_dir = Path(out_dir)
    check_output(out_dir)
    cells = _with_file_digests(cells, file_params_of(load_callable(protocol.data)))
    for spec in specs if cache is not None else ():
        mine = [c for c in cells if c.learner == spec]
        if not mine or not all(cache.has(c) for c in mine):
            schedules.check_learner(protocol, spec)
    if protocol.validate:
        check = load_callable(protocol.validate)
        for params in dict.fromkeys(c.params for c in cells):
            try:
                check(dict(params))
            except ValueError as exc:
                raise UsageError(f"protocol {protocol.id!r}: {exc}") from None
    return Plan(protocol, scale, out_dir, jobs, seed, learners, overrides, command, record, cells,
                cell_timeout_s or protocol.cell_timeout_s or CELL_TIMEOUT_S,
                cell_memory_gb or protocol.cell_memory_gb or CELL_MEMORY_GB, add_learners)


def check_added(protocol: Protocol, scale: str, learners, add_learners) -> None:
    """`--add-learner` specs must be new: not one of the learners that run anyway (the
    protocol's own at `scale`, or `--learner`'s), nor given twice."""
    runs = list(map(str, learners or protocol.own_learners(scale)))
    seen: set = set()
    for spec in add_learners:
        if spec in runs:
            whose = "--learner's" if learners else f"the protocol's own at scale {scale!r}"
            raise UsageError(f"--add-learner {spec}: already one of {whose} learners "
                             f"({', '.join(dict.fromkeys(runs))}); add another learner, or "
                             "another spec of it (e.g. other parameters)")
        if spec in seen:
            raise UsageError(f"--add-learner {spec}: given twice")
        seen.add(spec)


def settable(protocol: Protocol, scale: str) -> list[str]:
    """The parameters that `--set` (`overrides`) may give `protocol` at `scale`: the keys of its
    grid, fixed parameters and variants there, the options of its schedule
    (`schedules.OPTIONS`) and the optional parameters its data function reads (`data.reads`;
    `data.DATA_PATH` among them when it reads a recording file, `--data`)."""
    sc = protocol.scales[scale]
    keys = {*sc.grid, *protocol.params_at(scale), *(k for v in sc.variants for k in v),
            *schedules.OPTIONS.get(protocol.schedule, ()),
            *data.parameters_of(load_callable(protocol.data))}
    return sorted(keys - {"learner"})   # a variant's learner is a learner, not a parameter


def reads_recording(protocol: Protocol) -> bool:
    """Whether the protocol's data function reads a recording file (`--data`)."""
    return data.DATA_PATH in data.parameters_of(load_callable(protocol.data))


def check_overrides(protocol: Protocol, scale: str, overrides: dict | None) -> None:
    """Refuse (UsageError) a parameter the protocol does not have at `scale` (`settable`): it
    would be carried by every cell and read by nothing, a silent no-op; and a value of the
    wrong type or range (`suite.params.check`)."""
    valid = settable(protocol, scale)
    unknown = [k for k in overrides or {} if k not in valid]
    if not unknown:
        params.check(protocol, overrides)   # types and ranges (suite.params)
        return
    if data.DATA_PATH in unknown:
        raise UsageError(f"--data: protocol {protocol.id!r} reads no recording file (its data "
                         f"function {protocol.data} takes no {data.DATA_PATH})")
    near = {k: difflib.get_close_matches(k, valid, 1) for k in unknown}
    hints = "".join(f" ({k}: did you mean {m[0]!r}?)" for k, m in near.items() if m)
    raise UsageError(f"--set {', '.join(unknown)}: protocol {protocol.id!r} has no parameter"
                     f"{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} at "
                     f"scale {scale!r}{hints}; it has: {', '.join(valid)}")


def shares(protocols: list[Protocol], scale: str, overrides: dict | None) -> list[dict]:
    """For a run of several protocols (`bodyschema run all --set ...`): each protocol's share of
    `overrides`, the parameters it has at `scale` (all of them for a protocol without that
    scale, which `prepare` refuses); a parameter that none of them has is refused here
    (UsageError naming the parameters they have)."""
    if not overrides:
        return [overrides] * len(protocols)
    if data.DATA_PATH in overrides:   # a recording for some of them only: a mixed run
        for p in protocols:
            if scale in p.scales:
                check_overrides(p, scale, {data.DATA_PATH: overrides[data.DATA_PATH]})
    have = {p.id: set(settable(p, scale)) for p in protocols if scale in p.scales}
    unknown = [k for k in overrides if not any(k in keys for keys in have.values())]
    if unknown:
        valid = sorted(set().union(*have.values()))
        raise UsageError(f"--set {', '.join(unknown)}: no protocol of the run has "
                         f"{'these parameters' if len(unknown) > 1 else 'this parameter'} at "
                         f"scale {scale!r}; they have: {', '.join(valid)}")
    return [{k: v for k, v in overrides.items() if p.id not in have or k in have[p.id]}
            for p in protocols]


ROBOT_PARAM = "robot"   # a cell parameter naming a robot: a catalogue name or an MJCF file


def _with_file_digests(cells: list[Cell], params: tuple[str, ...]) -> list[Cell]:
    """`cells`, each with the SHA-256 of the contents of the files its parameters `params` name
    and of an MJCF or URDF file its ROBOT_PARAM names (`Cell.files`, which the cache key
    includes), every file read once; a missing, unreadable or empty one raises UsageError."""
    digests: dict[str, str] = {}
    out = []
    for cell in cells:
        p, files = cell.p, []
        for name in (*params, ROBOT_PARAM):
            path = p.get(name)
            if path is None or path == "" or (name == ROBOT_PARAM and name not in params and not (
                    isinstance(path, str) and path.lower().endswith((".xml", ".urdf")))):
                continue    # a robot by its name: the catalogue's file is part of the code
            if str(path) not in digests:
                digests[str(path)] = io.file_digest(path, name)
            files.append((name, digests[str(path)]))
        out.append(dataclasses.replace(cell, files=tuple(files)) if files else cell)
    return out


def run(protocol: Protocol, scale: str = "full", out_dir: str | Path = "results", jobs: int = 1,
        seed: int = 0, learners=None, progress: bool = True, command: str = "",
        record: bool = True, overrides: dict | None = None, cache=None,
        cell_timeout_s: float | None = None, cell_memory_gb: float | None = None,
        scheduler=None, bar=None, add_learners=None) -> RunResult:
    """Run every cell of `protocol` at `scale` and write its complete output set to
    `out_dir/<id>/`: `prepare` (bad input refused before any cell), then `run_plan`."""
    plan = prepare(protocol, scale, out_dir, jobs, seed, learners, command, record, overrides,
                   cell_timeout_s, cell_memory_gb, add_learners=add_learners)
    return run_plan(plan, progress, cache, scheduler, bar)


def run_plan(plan: Plan, progress: bool = True, cache=None, scheduler=None,
             bar=None) -> RunResult:
    """Run the cells of a prepared plan on `plan.jobs` workers (or on a Dask cluster,
    `scheduler`) and write its outputs (`finish`)."""
    with locks.output_lock(plan.out_dir):   # one writer per output folder (reentrant)
        start = time.time()
        with _progress(bar, len(plan.cells), f"{plan.protocol.id} ({plan.scale})",
                       progress) as bar:
            done, cached = _in_order(plan.cells, plan.jobs, cache, scheduler, bar,
                                     lambda cell: (plan.timeout_s, plan.memory_gb))
        return finish(plan, done, cached, start, time.time() - start)


FAILED = {"error", "invalid", "timeout", "out-of-memory", "crashed"}


def _tally(cells, done) -> tuple[int, int, list[str]]:
    """(failed, skipped, failures): how many cells failed (a row of theirs has a FAILED status)
    and were skipped, and a line per failed cell (`failure`). Any mix of statuses in a cell is
    counted by its rows' statuses, whichever row comes first."""
    statuses = [{r.get("status") for r in rows} for rows, _ in done]
    failed = sum(1 for s in statuses if s & FAILED)
    skipped = sum(1 for s in statuses if "skipped" in s)
    failures = [line for c, (rows, _) in zip(cells, done) if (line := failure(c, rows))]
    return failed, skipped, failures


def failure(cell: Cell, rows: list[dict]) -> str:
    """What a failed cell was, the splits that failed, their status and the first line of the
    first failed row's message; "" when no row failed (a cell's other rows may be ok)."""
    bad = [r for r in rows if r.get("status") in FAILED]
    if not bad:
        return ""
    first = bad[0]
    message = first.get("error")
    lines = message.strip().splitlines() if isinstance(message, str) else []
    splits = dict.fromkeys(str(r["split"]) for r in bad if r.get("split") not in (None, ""))
    where = f" (split {', '.join(splits)})" if splits and len(bad) < len(rows) else ""
    return f"{cell.describe()}: {first['status']}{where}" + (f": {lines[0]}" if lines else "")


def finish(plan: Plan, done: list, cached: int, start: float, cell_s: float) -> RunResult:
    """Write `plan`'s complete output set to `out_dir/<id>/` from `done`, the (rows, artifacts)
    of its cells in cell order: into a staging folder, swapped in at once. For the manifest:
    `cached`, how many cells the cache gave; `start` (epoch seconds) and `cell_s`, when the
    protocol's cells started and how long they took; its total adds the time spent writing."""
    writing, writing_cpu = time.time(), time.thread_time()
    protocol, out_dir = plan.protocol, plan.out_dir
    rows = [r for rows, _ in done for r in rows]
    from .protocol import TIMING, WARNINGS
    cell_warnings = [(c, art[WARNINGS]) for c, (_, art) in zip(plan.cells, done)
                     if art and art.get(WARNINGS)]
    costs = cost_summary(plan.cells, [(art or {}).get(TIMING) for _, art in done])
    artifacts = {c.index: kept for c, (_, art) in zip(plan.cells, done)
                 if art and (kept := {k: v for k, v in art.items()
                                      if k not in (WARNINGS, TIMING)})}
    table = tidy(rows)
    failed, skipped, failures = _tally(plan.cells, done)

    out_dir.mkdir(parents=True, exist_ok=True)
    clean_stale(out_dir, protocol.id)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{protocol.id}-p{os.getpid()}-",
                                    dir=out_dir))
    os.chmod(staging, 0o755)
    try:
        # warnings of the outputs' own code (figure, recording) go to warnings.log as the
        # cells' do, not through the progress display
        with warnings.catch_warnings(record=True) as own:
            warnings.simplefilter("default")
            errors = _write_outputs(plan, done, artifacts, table, failed, skipped, cached, start,
                                    cell_s, (writing, writing_cpu), staging, costs)
        own = list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in own))
        if cell_warnings or own:  # the cells' warnings, kept out of the progress display
            io.write_text(staging / "warnings.log", "".join(
                f"{c.learner} {dict(c.params)} rep {c.repetition}: {w}\n"
                for c, ws in cell_warnings for w in ws) + "".join(
                f"writing the outputs: {w}\n" for w in own))
        publish(staging, out_dir / protocol.id)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    wall = cell_s + time.time() - writing
    out = out_dir / protocol.id
    claims = io.read_json(out / "claims.json")["claims"]
    return RunResult(protocol, table, claims, failed, out, errors, wall, failures,
                     sum(len(ws) for _, ws in cell_warnings) + len(own), cached, len(plan.cells))


@dataclass
class _Pending:
    """A plan of `run_many` whose cells are arriving."""
    plan: Plan
    done: list            # (rows, artifacts) by cell position; None until it arrives
    missing: int
    cached: int = 0
    start: float | None = None  # when its first cell was handed to a worker


class _Writer:
    """Writes the outputs of plans whose cells are all in (`finish`), one at a time in the
    order they complete, in a thread of its own: meanwhile the main thread goes on handing the
    next protocols' cells to the workers. With one BLAS thread, like a cell: the workers hold
    the cores, and idle BLAS threads of this process would spin against them (16 s of the
    CPU of a smoke `run all`, the same outputs). An exception writing one protocol's outputs
    becomes that protocol's output error; the others are written."""

    def __init__(self, on_done):
        self.on_done = on_done
        self.results: dict[int, RunResult] = {}
        self.error: BaseException | None = None
        self._queue: queue.Queue = queue.Queue()
        self._abandon = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="bodyschema-outputs", daemon=True)
        self._thread.start()

    def put(self, plan: Plan, done: list, cached: int, start: float, cell_s: float) -> None:
        self._queue.put((plan, done, cached, start, cell_s))

    def _loop(self) -> None:
        while (job := self._queue.get()) is not None and not self._abandon.is_set():
            plan, done, cached, start, cell_s = job
            try:
                with threadpool_limits(limits=1):
                    result = finish(plan, done, cached, start, cell_s)
            except Exception as exc:  # noqa: BLE001 - this protocol's outputs, not the others'
                failed, _, failures = _tally(plan.cells, done)
                result = RunResult(plan.protocol, pd.DataFrame(), [], failed,
                                   plan.out_dir / plan.protocol.id,
                                   [f"outputs not written: {type(exc).__name__}: {exc}"],
                                   cell_s, failures)
            del job, done   # the cells' arrays: kept no longer than needed
            self.results[id(plan)] = result
            if self.on_done is not None:
                try:
                    self.on_done(result)
                except BaseException as exc:  # noqa: BLE001 - raised in the caller's thread
                    self.error = exc
                    return

    def close(self) -> None:
        """Wait until every queued plan is written."""
        self._queue.put(None)
        self._thread.join()
        if self.error is not None:
            raise self.error

    def abandon(self) -> None:
        """Finish the plan being written, drop the queued ones (their cells are in the cache)."""
        self._abandon.set()
        self._queue.put(None)
        self._thread.join()


def run_many(plans: list[Plan], jobs: int = 1, progress: bool = True, cache=None,
             scheduler=None, bar=None, on_done=None, stats: dict | None = None) -> list[RunResult]:
    """Run the cells of every plan in one stream, in plan order, and write each plan's outputs
    as soon as its last cell is in, while the workers go on with the next plans' cells: no
    worker waits for a protocol's outputs or for the last long cell of a protocol (`bodyschema
    run all`). Each plan's outputs are what `run` writes for it alone (`finish`); they are
    written in this process, in a thread of its own, one plan at a time in the order the plans
    complete, and `on_done(result)` is called there with each RunResult. A plan whose outputs
    fail gets the error in its `output_errors`; the others go on. Every cell keeps its plan's
    limits. A plan's cell time runs from its first cell handed to a worker (on Dask: submitted)
    to its last result, 0 when the cache had them all. Ctrl-C stops the workers at once and
    raises Interrupted once the outputs being written are complete. Returns the RunResults in
    plan order; `stats`, if given, gets `stream_s` (from the first cell handed out to the last
    result) and `tail_s` (from the last result to the last output written: the part of the run
    in which no cell runs)."""
    pending = [_Pending(p, [None] * len(p.cells), len(p.cells)) for p in plans]
    where = {id(c): (state, i) for state in pending for i, c in enumerate(state.plan.cells)}
    writer = _Writer(on_done)

    def complete(state: _Pending) -> None:
        now = time.time()
        start = state.start or now
        writer.put(state.plan, state.done, state.cached, start, now - start)
        state.done = None

    def on_start(cell) -> None:
        state = where[id(cell)][0]
        if state.start is None:
            state.start = time.time()
            # the bar names the protocol whose cells are being handed out
            if hasattr(bar, "set_description_str"):
                bar.set_description_str(f"{len(plans)} protocols, now {state.plan.protocol.id}",
                                        refresh=False)

    def on_cell(cell, rows, artifacts, cached) -> None:
        state, i = where[id(cell)]
        state.done[i] = (rows, artifacts)
        state.cached += cached
        state.missing -= 1
        if not state.missing:
            complete(state)

    def limits(cell) -> tuple:
        plan = where[id(cell)][0].plan
        return plan.timeout_s, plan.memory_gb

    cells = [c for p in plans for c in p.cells]
    folders = contextlib.ExitStack()
    try:
        for folder in sorted({str(p.out_dir.resolve()) for p in plans}):
            folders.enter_context(locks.output_lock(folder))   # one writer per output folder
        for state in pending:
            if not state.missing:  # a protocol without cells at this scale: outputs at once
                complete(state)
        with _progress(bar, len(cells), f"{len(plans)} protocols", progress) as bar, \
                _ticking(bar):
            t0 = time.time()
            _stream(cells, jobs, on_cell, cache, scheduler, bar, limits, on_start)
            t1 = time.time()
        writer.close()
        if stats is not None:
            stats.update(stream_s=round(t1 - t0, 3), tail_s=round(time.time() - t1, 3))
    except BaseException:
        writer.abandon()
        raise
    finally:
        folders.close()
    return [writer.results[id(p)] for p in plans]


def _size(cell) -> float | None:
    """The cell's sample count (`SIZE_PARAMS`), None where it has none."""
    p = dict(cell.params)
    return next((float(p[k]) for k in SIZE_PARAMS
                 if isinstance(p.get(k), (int, float)) and not isinstance(p.get(k), bool)
                 and p[k] > 0), None)


def _fit_sum(done, key: str) -> float:
    """The sum over cells of their fit's time `key` (every row of a cell carries it: its first)."""
    return round(sum(float(rows[0].get(key) or 0.0) for rows, _ in done if rows), 3)


def cost_summary(cells, timings) -> dict:
    """What a protocol's cells cost, from each cell's TIMING (measured where it ran; a cached
    cell's as measured when it was computed): the sums of CPU and wall seconds of the cells, of
    their fits and of their workers' start-up, the largest worker's peak memory, and per learner
    the cells, CPU seconds and mean sample count that `expected_costs` reads back."""
    timed = [t for t in timings if t]
    total = lambda key: round(sum(float(t.get(key) or 0.0) for t in timed), 3)  # noqa: E731
    by_learner: dict[str, list] = {}
    for cell, t in zip(cells, timings):
        entry = by_learner.setdefault(cell.learner, [0, 0.0, []])
        if t:
            entry[0] += 1
            entry[1] += float(t.get("cpu_s") or 0.0)
            if (n := _size(cell)) is not None:
                entry[2].append(n)
    peaks = [float(t["worker_peak_mb"]) for t in timed if t.get("worker_peak_mb")]
    return {"cells_cpu": total("cpu_s"), "cells_wall": total("wall_s"),
            "startup_cpu": total("startup_cpu_s"), "startup_wall": total("startup_wall_s"),
            "timed_cells": len(timed), "worker_peak_mb": round(max(peaks), 1) if peaks else None,
            "by_learner": {k: {"cells": n, "cpu_s": round(c, 3),
                               "mean_size": round(sum(z) / len(z), 3) if z else None}
                           for k, (n, c, z) in by_learner.items() if n}}


def _write_outputs(plan: Plan, done, artifacts, table, failed, skipped, cached, start, cell_s,
                   writing, out: Path, costs: dict | None = None) -> list:
    protocol, scale, cells, learners = plan.protocol, plan.scale, plan.cells, plan.learners
    with io.atomic_path(out / "results.csv") as tmp:
        table.to_csv(tmp, index=False)
    protocol = protocol.for_table(table)
    claims = outputs.evaluate_claims(protocol, table, plan.add_learners)
    io.write_json(out / "claims.json", {"protocol": protocol.id, "scale": scale, "claims": claims})

    errors = []
    kept = figure_artifacts(protocol, cells, artifacts)
    # a rerun whose table, claims, arrays and code are those of the run in place keeps its drawn
    # files (outputs.reuse_drawn): drawing them again would give the same files
    lib_versions = versions()
    digest = outputs.outputs_digest(out / "results.csv", claims, cells, artifacts, plan.record,
                                    lib_versions, protocol)
    drawn = ((["artifacts.npz"] if kept else [])
             + (["figure.png", "figure.pdf"] if protocol.figure is not None else [])
             + (["recording.rrd"] if plan.record else []))
    reused = outputs.reuse_drawn(plan.out_dir / protocol.id, out, digest, drawn)
    if kept and not reused:
        io.write_arrays(out / "artifacts.npz", kept)
    if protocol.figure is not None and not reused:
        try:
            outputs.save_figure(outputs.draw_figure(protocol, table, kept, scale), out / "figure")
        except Exception as exc:
            errors.append(f"figure: {type(exc).__name__}: {exc}")
    if plan.record and not reused:
        from . import recording
        try:
            with io.atomic_path(out / "recording.rrd") as tmp:
                recording.record(tmp, protocol, cells, artifacts, table, claims)
        except Exception as exc:
            errors.append(f"recording: {type(exc).__name__}: {exc}")

    manifest = {
        "protocol": protocol.id, "title": protocol.title, "thesis": protocol.thesis_ref,
        "command": plan.command or " ".join(sys.argv), "scale": scale, "seed": plan.seed,
        "jobs": plan.jobs, "learners": [*(learners or protocol.learners), *plan.add_learners],
        "added_learners": list(plan.add_learners),
        "overrides": plan.overrides or {},
        # the robots of the run: end point and how it was chosen, chain, joints held, ranges
        "robots": data.robot_notes(cells),
        "rows": len(table), "columns": list(table.columns),
        "cells": len(cells), "cached_cells": cached,
        "failed_cells": failed, "skipped_cells": skipped, "output_errors": errors,
        "versions": lib_versions, "git_commit": git_commit(),
        "outputs_digest": digest, "outputs_reused": drawn if reused else [],
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(start)),
        # cells: the protocol's window, from its first cell handed out to its last result (in
        # `run all` other protocols' cells share it); cells_cpu/cells_wall: the sums over its
        # cells of what each cost where it ran (CPU: the cell's work; wall: also whatever shared
        # its core); startup_*: its workers' start-up; writing: these outputs (wall, and the CPU
        # of the thread that wrote them); fit_*: the fits alone
        "timings_s": {"cells": round(cell_s, 3),
                      "total": round(cell_s + time.time() - writing[0], 3),
                      "fit_total": _fit_sum(done, "fit_s"),
                      "fit_cpu": _fit_sum(done, "fit_cpu_s"),
                      **{k: v for k, v in (costs or {}).items() if k != "by_learner"},
                      "writing": round(time.time() - writing[0], 3),
                      "writing_cpu": round(time.thread_time() - writing[1], 3),
                      # what `expected_costs` reads back to order the next run's stream
                      "by_learner": (costs or {}).get("by_learner", {})},
    }
    io.write_json(out / "manifest.json", manifest)
    io.write_text(out / "summary.md", outputs.summary_markdown(protocol, table, claims, manifest))
    return errors
