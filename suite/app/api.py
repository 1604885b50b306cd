"""The Python API for notebooks and scripts: `suite.run(protocol_id, ...) -> Result`.

The same run as `bodyschema run` (the same checks, cells, cache and outputs), with the command
line's options as arguments, and the outputs handed back as Python objects: the results table
(pandas), the claims' verdicts, the figure (matplotlib) and the paths of the files written.

It works in a plain script without an `if __name__ == "__main__":` guard and in a Jupyter
kernel: the cells' worker processes never import the caller's `__main__` (suite.pool).
"""
from __future__ import annotations

import atexit
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..protocol import SCALES, UsageError


@dataclass
class Result:
    """What a run gives back (`run`).

    table: the results table, one row per cell and test split (results.csv).
    claims: the claims' verdicts, one dict per claim and learner (claims.json's entries: id,
        learner, thesis, criterion, measured, verdict, detail, ...).
    outputs: the files written, by name (results.csv, figure.png, figure.pdf, claims.json,
        summary.md, manifest.json, recording.rrd, ...) -> path.
    figure: the protocol's figure of the table (a matplotlib Figure, drawn on first use; None
        for a protocol without one); `outputs["figure.png"]` is the same figure as a file.
    """

    protocol: str
    scale: str
    table: pd.DataFrame
    claims: list[dict]
    outputs: dict[str, Path]
    out_dir: Path
    failed_cells: int = 0
    cached_cells: int = 0
    cells: int = 0
    wall_s: float = 0.0
    output_errors: list[str] = field(default_factory=list)
    _protocol: object = field(default=None, repr=False)
    _figure: object = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """No cell failed and every output was written."""
        return self.failed_cells == 0 and not self.output_errors

    @property
    def summary(self) -> str:
        """summary.md: claims, errors and failed cells, as Markdown."""
        return self.outputs["summary.md"].read_text()

    @property
    def verdicts(self) -> dict[str, int]:
        """How many claim readings hold, do not, are not evaluable, diverged."""
        from ..outputs import VERDICTS, verdict_of

        found = [verdict_of(c) for c in self.claims]
        return {v: found.count(v) for v in VERDICTS}

    @property
    def figure(self):
        if self._figure is None and self._protocol is not None \
                and self._protocol.figure is not None:
            from .. import io, outputs

            arrays = self.out_dir / "artifacts.npz"
            proto = self._protocol.for_table(self.table)
            self._figure = outputs.draw_figure(
                proto, self.table, io.read_arrays(arrays) if arrays.is_file() else {},
                self.scale)
            _shown_in_notebooks()
        return self._figure

    def _repr_markdown_(self) -> str:   # a Result as the last line of a notebook cell
        v = self.verdicts
        return (f"**{self.protocol}** ({self.scale}): {len(self.table)} rows, {self.cells} cells "
                f"({self.cached_cells} cached, {self.failed_cells} failed), claims holding "
                f"{v['holds']}/{len(self.claims)} (not evaluable {v['not evaluable']}); "
                f"outputs in `{self.out_dir}`")


def _shown_in_notebooks() -> None:
    """In an IPython kernel, a matplotlib Figure as a cell's value is shown as a PNG: the
    harness draws on the Agg backend (suite.plotting), which leaves no inline display."""
    import sys

    shell = getattr(sys.modules.get("IPython"), "get_ipython", lambda: None)()
    if shell is None:
        return
    try:
        from IPython.core.pylabtools import select_figure_formats

        select_figure_formats(shell, {"png"})
    except Exception:  # noqa: BLE001 - an IPython without it: the figure's repr instead
        pass


_TEMPORARY: list[str] = []   # output folders of runs with out=None, removed at exit


def _temporary_out() -> Path:
    folder = tempfile.mkdtemp(prefix="bodyschema-run-")
    _TEMPORARY.append(folder)
    if len(_TEMPORARY) == 1:
        atexit.register(lambda: [shutil.rmtree(f, ignore_errors=True) for f in _TEMPORARY])
    return Path(folder)


def _specs(value, name: str) -> list[str] | None:
    """Learner specs given as one string or a list of strings."""
    if value is None:
        return None
    if isinstance(value, str):
        value = [value]
    try:
        specs = list(value)
    except TypeError:
        raise UsageError(f"{name} must be a learner spec or a list of them (e.g. "
                         f"'kbm-llms' or ['mine:KNN']), got {value!r}") from None
    bad = [s for s in specs if not isinstance(s, str) or not s.strip()]
    if bad or not specs:
        raise UsageError(f"{name} must be learner specs as strings ('name[:key=value,...]' or "
                         f"'module:Class[:key=value,...]'; see `bodyschema learners`), got "
                         f"{value!r}")
    return specs


def _integer(value, name: str, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise UsageError(f"{name} must be an integer >= {least}, got {value!r}")
    return value


def run(protocol_id: str, scale: str = "full", *, learners=None, add_learners=None,
        data=None, robot=None, jobs: int = 1, seed: int = 0, overrides: dict | None = None,
        out=None, cache=True, progress: bool = True, cell_timeout_s: float | None = None,
        cell_memory_gb: float | None = None) -> Result:
    """Run protocol `protocol_id` (see `bodyschema list`) at `scale` ("full", "quick" or
    "smoke") and return its Result; as `bodyschema run`:

    learners: learner specs run instead of the protocol's (`--learner`); one string or a list.
    add_learners: learner specs run beside the protocol's own (`--add-learner`).
    data: a recording file for the protocols that read one (`--data`).
    robot: a named robot or an MJCF (.xml) or URDF (.urdf) file (`--robot`); its end point
        `overrides={"ee": NAME}` (a site or body).
    jobs: worker processes; seed: the run's seed (the same seed, the same numbers).
    overrides: {parameter: value} for every cell (`--set`).
    out: the output folder (outputs in out/<protocol_id>/); None: a temporary folder, removed
        when the Python process exits (the Result's table, claims and figure are in memory).
    cache: True: the cell cache (`$BODYSCHEMA_CACHE` or the default folder); False: none; a
        path: that folder.
    cell_timeout_s, cell_memory_gb: the cells' limits (`--cell-timeout`, `--cell-memory`).

    Bad arguments raise ValueError naming the valid choices, before any cell runs."""
    import protocols

    from .. import runner
    from ..cache import CellCache

    if not isinstance(protocol_id, str):
        raise UsageError(f"protocol_id must be a protocol's id (a string), got {protocol_id!r}; "
                         f"available: {', '.join(protocols.available())}")
    proto = protocols.get(protocol_id)
    if scale not in SCALES:
        raise UsageError(f"scale must be one of {', '.join(SCALES)}, got {scale!r}")
    learners, add_learners = _specs(learners, "learners"), _specs(add_learners, "add_learners")
    jobs, seed = _integer(jobs, "jobs", 1), _integer(seed, "seed", 0)
    if overrides is not None and not isinstance(overrides, dict):
        raise UsageError(f"overrides must be a dict {{parameter: value}}, got {overrides!r}")
    given = {k: tuple(v) if isinstance(v, list) else v for k, v in (overrides or {}).items()}
    if data is not None:
        if not runner.reads_recording(proto):
            readers = [p for p, q in protocols.available().items() if runner.reads_recording(q)]
            raise UsageError(f"data: protocol {proto.id!r} reads no recording file; the "
                             f"protocols that read one: {', '.join(readers)}")
        if not Path(data).exists():
            raise UsageError(f"data {data}: no such file or folder")
        given["data_path"] = str(Path(data).resolve())
    if robot is not None:
        if "robot" in given and str(given["robot"]) != str(robot):
            raise UsageError(f"robot={robot!r} and overrides robot={given['robot']!r} name two "
                             "robots; give one")
        given["robot"] = str(robot)
    if isinstance(given.get("robot"), str) and given["robot"].lower().endswith((".xml", ".urdf")):
        given["robot"] = str(Path(given["robot"]).resolve())
    out_dir = _temporary_out() if out is None else Path(out)
    if cache is True:
        store = CellCache()
    elif cache is False or cache is None:
        store = None
    elif isinstance(cache, (str, Path)):
        store = CellCache(cache)
    else:
        raise UsageError(f"cache must be True, False or a folder, got {cache!r}")
    shown = [repr(protocol_id), repr(scale)] + [
        f"{k}={v!r}" for k, v in (("learners", learners), ("add_learners", add_learners),
                                  ("data", data), ("robot", robot), ("overrides", overrides))
        if v is not None] + [f"jobs={jobs}", f"seed={seed}"]
    try:
        plan = runner.prepare(proto, scale=scale, out_dir=out_dir, jobs=jobs, seed=seed,
                              learners=learners, add_learners=add_learners,
                              overrides=given or None, cell_timeout_s=cell_timeout_s,
                              cell_memory_gb=cell_memory_gb,
                              command=f"suite.run({', '.join(shown)})")
        res = runner.run_plan(plan, progress=progress, cache=store)
    finally:
        if store is not None:
            store.close()
    folder = Path(res.out_dir)
    files = {p.name: p for p in sorted(folder.iterdir()) if p.is_file()}
    return Result(proto.id, scale, res.table, res.claims, files, folder, res.failed_cells,
                  res.cached_cells, res.cells, res.wall_s, list(res.output_errors),
                  _protocol=proto)
