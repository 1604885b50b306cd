"""What a protocol declares: its data (a function of `suite.data`), its schedule (batch or
online), learners, the grid of conditions, repetitions, scales and the thesis's claims. The
runner (suite.runner) does the rest."""
from __future__ import annotations

import itertools
import zlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:  # numpy and pandas are imported where used: `bodyschema list` needs neither
    import numpy as np
    import pandas as pd

SCALES = ("full", "quick", "smoke")
WARNINGS = "warnings"  # the artifacts key of a cell's warnings (the runner writes warnings.log)
# the artifacts key of a cell's cost, measured where it ran (`suite.worker.run_cell`, and its
# worker's start-up, `suite.pool`): CPU and wall seconds, peak memory; the manifest sums them
TIMING = "timing"


class UsageError(ValueError):
    """Bad input from the command line or the API: the message names the thing and the choices."""


def _crc(value: Any) -> int:
    return zlib.crc32(repr(value).encode())


@dataclass(frozen=True)
class Scale:
    """The grid at one scale: every combination of `grid` values, `repetitions` times, with
    `fixed` parameters added to (and overriding) the protocol's own."""

    grid: dict[str, list]
    repetitions: int = 1
    fixed: dict[str, Any] = field(default_factory=dict)
    # Variants run alongside the grid's product, each a dict of parameters; a "learner" key
    # gives the learner(s) of that variant (e.g. Fig. 6.8's mini-batch learner with batch 27).
    variants: tuple[dict[str, Any], ...] = ({},)


@dataclass(frozen=True)
class Cell:
    """One run of a task: a pure function of this object, picklable, so cells run in any order,
    in parallel, or elsewhere. Random streams derive from (seed, protocol, repetition, key):
    data streams leave the learner out of the key, so every learner sees the same data."""

    protocol: str
    data: str                      # "module:function" taking a Cell, returning suite.data.Data
    schedule: str                  # "batch" or "online" (suite.schedules)
    learner: str                   # learner spec
    params: tuple[tuple[str, Any], ...]
    repetition: int
    seed: int
    record: bool = False           # also return the arrays the recording draws
    index: int = 0                 # position in the run, for a stable row order
    # the protocol whose random streams and cache entries these are, when not `protocol` (one
    # experiment read by several protocols, `Protocol.cells_of`): its cells run once for all
    stream: str = ""
    # (parameter, SHA-256 of the contents of the file it names) for each parameter that names a
    # file the data function reads (`suite.data.reads_files`), filled in by `runner.prepare`:
    # the cache keys the cell on what the file holds, not on its name
    files: tuple[tuple[str, str], ...] = ()

    @property
    def p(self) -> dict[str, Any]:
        return dict(self.params)

    def rng(self, *key) -> "np.random.Generator":
        import numpy as np

        entropy = [self.seed, _crc(self.stream or self.protocol), self.repetition,
                   *(_crc(k) for k in key)]
        return np.random.default_rng(np.random.SeedSequence(entropy))

    def file_digest(self, param: str) -> str | None:
        """The SHA-256 of the file that parameter `param` names, as `runner.prepare` read it
        (None when it names none): a data function that reads the file checks it still holds
        these contents."""
        return dict(self.files).get(param)

    def own_rows(self, rows: list[dict]) -> list[dict]:
        """`rows` of this cell's computation under this cell's protocol name: a cell shared by
        several protocols (`stream`) is run, or cached, under one of their names."""
        if rows and rows[0].get("protocol") != self.protocol:
            return [{**r, "protocol": self.protocol} for r in rows]
        return rows

    def describe(self) -> str:
        grid = ", ".join(f"{k}={v}" for k, v in self.params if k not in ("splits",))
        return f"{self.learner} [{grid}] rep {self.repetition}"


@dataclass(frozen=True)
class ClaimResult:
    measured: Any
    holds: bool | None
    detail: str = ""


@dataclass(frozen=True)
class Claim:
    """A statement of the thesis, checked on one learner's rows of the results table.

    `check(rows, protocol)` returns a ClaimResult; `criterion` says how the words became a test;
    `note` explains a known difference between the thesis and this simulation.

    `reading`: "primary" for the setup the thesis states; where the thesis is ambiguous, each
    other plausible reading is a claim of its own with the same `id`, a `reading` label
    ("variant: per-coordinate e_max", ...) and its reason in `note`; the reports show the
    verdicts of one claim's readings side by side.
    """

    id: str
    thesis: str
    criterion: str
    check: Callable[[pd.DataFrame, "Protocol"], ClaimResult]
    note: str = ""
    # "learner": checked on each learner's rows; "run": once on the whole table (comparisons)
    scope: str = "learner"
    reading: str = "primary"
    # the learners the thesis's sentence is about: specs, or families by a prefix ending in "-"
    # ("kbm-"); a per-learner claim is checked on those of them that ran (None: every learner
    # of the run but the protocol's `baselines`); none of them ran: "not evaluable" with that
    # reason
    about: tuple[str, ...] | None = None
    # a claim that follows from an identity of the method (by_identity) or from how the
    # experiment is set up (by_construction) cannot fail: the reason says why, and the reports
    # count it apart from the claims that test the thesis
    by_identity: str = ""
    by_construction: str = ""
    # where the criterion's threshold comes from when it is not a number the thesis states:
    # one of THRESHOLD_SOURCES ("" = not recorded)
    threshold_source: str = ""
    # a reading whose error diverges is "diverged", never "holds": an error read by the check
    # that is non-finite or beyond this multiple of its start (the learner's error at n = 0 where
    # the table has one, else, for an iterative fit, the targets' range); None: no such test
    diverged_beyond: float | None = 10.0

    def __post_init__(self):
        if self.threshold_source not in ("", *THRESHOLD_SOURCES):
            raise ValueError(f"claim {self.id!r}: threshold_source must be one of "
                             f"{', '.join(THRESHOLD_SOURCES)}, got {self.threshold_source!r}")
        if self.scope not in ("learner", "run"):
            raise ValueError(f"claim {self.id!r}: scope must be 'learner' or 'run', "
                             f"got {self.scope!r}")
        if isinstance(self.about, str):
            object.__setattr__(self, "about", (self.about,))

    @property
    def cannot_fail(self) -> str:
        """Why the claim cannot fail ("by identity: ...", "by construction: ..."), or ""."""
        return "; ".join(f"{kind}: {why}" for kind, why in (
            ("by identity", self.by_identity), ("by construction", self.by_construction)) if why)


# where a claim's threshold comes from (Claim.threshold_source)
THRESHOLD_SOURCES = ("thesis", "convention", "chosen-before-running", "chosen-after-probe")


def about_learner(name: str, about) -> bool:
    """Whether learner spec `name` is one of `about` (specs, or family prefixes ending in "-")."""
    return any(name.startswith(a) if a.endswith("-") else name == a for a in about)


@dataclass(frozen=True)
class Protocol:
    """One figure or table: what it learns from (`data`, a function of suite.data), how
    (`schedule`), with which learners, over which grid, and what the thesis claims.

    `figure(table, protocol, artifacts)` draws from the table and the saved artifacts of the
    first recorded cell (`figure_artifacts` names the keys kept in artifacts.npz, so that
    `bodyschema plot` redraws without running anything). `drawers` add per-kind scenes to the
    recording beyond the generic ones (robot, points, control nets, curves)."""

    id: str
    title: str
    thesis_ref: str
    description: str
    data: str
    learners: tuple[str, ...]
    fixed: dict[str, Any]
    scales: dict[str, Scale]
    schedule: str = "batch"
    # what the data gives a learner and asks of it back; a learner class may declare the one it
    # needs (`bodyschema_inputs`, `bodyschema_targets`) and is refused elsewhere before any work
    inputs: str = "joint angles"
    targets: str = "positions"
    claims: tuple[Claim, ...] = ()
    figure: Callable[..., Any] | None = None
    figure_artifacts: tuple[str, ...] = ()
    drawers: tuple[str, ...] = ()
    # (table, protocol) -> Markdown: a section of summary.md beyond the generic error table
    # (e.g. a train-set x test-set matrix beside the thesis's numbers)
    summary: Callable[..., str] | None = None
    # "module:function(params)" raising ValueError for parameters the data cannot work with
    # (e.g. a split outside 1 ... d-1): checked for every cell before any runs
    validate: str | None = None
    # per-cell limits for this protocol's cells (None: the harness's defaults, suite.runner)
    cell_timeout_s: float | None = None
    cell_memory_gb: float | None = None
    # The thesis's reference numbers that the outputs show next to the measured ones.
    thesis_values: dict[str, Any] = field(default_factory=dict)
    # Another protocol's id when this one reads the same experiment (the same data, grid and
    # learners: Figs 6.11, 6.12 and Table 6.1): the cells take that protocol's random streams
    # and cache entries, so `run all` computes them once (suite.runner.execute) and a run of
    # this protocol alone reads them from the cache.
    cells_of: str | None = None
    # learners run beside the thesis's own for comparison, not in the thesis's figure: a
    # per-learner claim is not checked on them unless it names them (Claim.about)
    baselines: tuple[str, ...] = ()

    def for_table(self, table: pd.DataFrame) -> "Protocol":
        """The protocol as its outputs present the results `table` (title, description, claims,
        figure): itself. A protocol whose data can be a user's recording (chapter 7's
        `protocols.armar.tables.TableProtocol`) names that recording's arm and trials instead
        of the thesis's."""
        return self

    def own_learners(self, scale: str) -> list[str]:
        """Every learner spec the protocol runs at `scale`, its variants' included."""
        out = list(self.learners)
        for variant in self.scales[scale].variants if scale in self.scales else ():
            own = variant.get("learner")
            out += [own] if isinstance(own, str) else list(own or ())
        return out

    def params_at(self, scale: str) -> dict[str, Any]:
        return {**self.fixed, **self.scales[scale].fixed}

    def cells(self, scale: str = "full", seed: int = 0, learners=None,
              overrides: dict | None = None, add_learners=()) -> list[Cell]:
        """Every cell of the grid at `scale`; `learners` replace the protocol's (and its
        variants') learners, `add_learners` run beside them at every grid point (`bodyschema run
        --learner`, `--add-learner`); `overrides` replace parameters of every cell (`--set
        key=value`, `--data PATH`). The cells of the protocol's own learners are the same with
        or without `add_learners` (their random streams and cache keys)."""
        if scale not in self.scales:
            raise UsageError(f"protocol {self.id!r} has no scale {scale!r}; choose from "
                             f"{', '.join(self.scales)}")
        sc = self.scales[scale]
        base = self.params_at(scale)
        names = list(sc.grid)
        out, added = [], set()   # an added learner once per condition (variants repeat some)
        for rep in range(sc.repetitions):
            for values in itertools.product(*(sc.grid[k] for k in names)):
                for variant in sc.variants:
                    variant = dict(variant)
                    own = variant.pop("learner", None)
                    chosen = learners or ((own,) if isinstance(own, str) else own) or self.learners
                    for learner in (*chosen, *(add_learners or ())):
                        params = {**base, **dict(zip(names, values)), **variant,
                                  **(overrides or {})}
                        if learner not in chosen:
                            key = (str(learner), tuple(sorted(params.items())), rep)
                            if key in added:
                                continue
                            added.add(key)
                        out.append(Cell(self.id, self.data, self.schedule, str(learner),
                                        tuple(sorted(params.items())), rep, seed,
                                        record=(rep == 0), index=len(out),
                                        stream=self.cells_of or ""))
        return out
