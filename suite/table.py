"""The results table: its columns, and the few ways claims, figures and summaries read it.

One row per cell × test split (× checkpoint for online schedules). Statistic columns are the
same for every quantity; `quantity` and `unit` say what they measure (position error in mm,
torque error in N·m, ...). `noise` is the measured sensor noise of the row's training data and
`range` the extent of the true quantity, both in the row's unit.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from .metrics import STATS

LEAD_COLUMNS = ["protocol", "learner", "robot", "n_train", "split", "repetition", "quantity",
                "unit", *STATS, "noise", "range", "fit_s", "predict_s", "status"]
# times: wall (fit_s, predict_s, est_fit_s) and CPU (fit_cpu_s); they differ between runs
TIMING_COLUMNS = ["fit_s", "fit_cpu_s", "predict_s", "est_fit_s"]
STATS_AND_NOISE = (*STATS, "noise", "range")
STATUSES = ("ok", "error", "invalid", "timeout", "out-of-memory", "crashed", "skipped")
# how the reason of a cell skipped for a missing optional package begins (suite.schedules.require)
NOT_INSTALLED = "optional package not installed"
# how the message of an ok row without error statistics begins: every query of its split missed
# (a data that allows misses, suite.schedules.evaluate)
NOTHING_ANSWERED = "no query answered"


def tidy(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    for col in LEAD_COLUMNS + ["error"]:
        if col not in df:
            df[col] = pd.NA
    rest = [c for c in df.columns if c not in LEAD_COLUMNS and c not in ("error", "traceback")]
    tail = ["error"] + (["traceback"] if "traceback" in df else [])
    return df[LEAD_COLUMNS + rest + tail]


def ok_rows(table: pd.DataFrame, split: str | None = None, finite: bool = False,
            **where) -> pd.DataFrame:
    """Rows of successful cells, of one split if given, with a finite mean if `finite`, and
    with the given column values (e.g. learner="kbm-llms", noise_deg=0.0)."""
    sel = table[table["status"] == "ok"]
    if split is not None:
        sel = sel[sel["split"] == split]
    for col, val in where.items():
        sel = sel[sel[col] == val]
    if finite:
        sel = sel[pd.to_numeric(sel["mean"], errors="coerce").map(math.isfinite)]
    return sel


def not_installed(table: pd.DataFrame) -> dict[str, str]:
    """Learners every row of which is `skipped` because an optional package is missing
    (reason beginning with NOT_INSTALLED): learner -> the reason, which names the install
    command."""
    out = {}
    if "error" not in table or "status" not in table:
        return out
    for learner, rows in table.groupby("learner", sort=False):
        reasons = rows["error"].astype(object).where(rows["error"].notna(), "").astype(str)
        if (rows["status"] == "skipped").all() and reasons.str.startswith(NOT_INSTALLED).all():
            out[str(learner)] = reasons.iloc[0]
    return out


def curve(rows: pd.DataFrame, split: str, stat: str = "mean", by: str = "n_train",
          **where) -> pd.Series:
    """The statistic averaged over repetitions, indexed by `by` (sorted)."""
    return ok_rows(rows, split, **where).groupby(by)[stat].mean().sort_index()


def noise_level(rows: pd.DataFrame, by: str | list | None = None):
    """Mean sensor noise over all training samples of the rows (cells weighted by n_train);
    with `by` (e.g. "noise_deg"), a Series of it per value of that column (or columns)."""
    keys = [k for k in ("learner", "repetition", "n_train", "noise_deg", "noise_pct", "delta_deg")
            if k in rows]
    sel = ok_rows(rows).drop_duplicates(keys)
    if sel.empty:
        return math.nan
    w = sel["n_train"].astype(float)
    sel = sel.assign(_w=w, _wv=sel["noise"].astype(float) * w)
    if by is None:
        return float(sel["_wv"].sum() / sel["_w"].sum())
    g = sel.groupby(by)
    return (g["_wv"].sum() / g["_w"].sum()).sort_index()


def unit_of(table: pd.DataFrame) -> str:
    units = table["unit"].dropna().unique() if "unit" in table else []
    return str(units[0]) if len(units) else ""


def quantity_of(table: pd.DataFrame) -> str:
    q = table["quantity"].dropna().unique() if "quantity" in table else []
    return str(q[0]) if len(q) else "error"


def read_run(folder: Path) -> tuple[pd.DataFrame, dict]:
    """(table, manifest) of a run's output folder, checked against each other: the manifest
    exists and is JSON, the table parses, has the lead columns, numeric statistics and
    statuses, and as many rows and the same columns as the manifest recorded. Anything else is
    a UsageError naming the file and the problem, so nothing is redrawn from a damaged table."""
    from .protocol import UsageError

    csv, man = folder / "results.csv", folder / "manifest.json"
    for path in (csv, man):
        if not path.is_file():
            raise UsageError(f"no {path.name} in {folder}")
    try:
        manifest = json.loads(man.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"{man} is not valid JSON: {exc}") from None
    # what the summary reads of it (suite.outputs.summary_markdown), and the checks below
    shape = {"scale": str, "seed": int, "cells": int, "failed_cells": int, "command": str,
             "timings_s": dict, "rows": int, "columns": list}
    if not isinstance(manifest, dict):
        raise UsageError(f"{man} is not a manifest of a run: a JSON object was expected, "
                         f"got {type(manifest).__name__}; rerun the protocol")
    wrong = [k for k, kind in shape.items() if not isinstance(manifest.get(k), kind)
             or isinstance(manifest.get(k), bool)]
    total = manifest.get("timings_s", {}).get("total") if isinstance(
        manifest.get("timings_s"), dict) else None
    if not wrong and (not isinstance(total, (int, float)) or isinstance(total, bool)):
        wrong = ["timings_s.total"]
    added = manifest.get("added_learners", [])   # older runs have none
    if not wrong and not (isinstance(added, list) and all(isinstance(a, str) for a in added)):
        wrong = ["added_learners"]
    if wrong:
        raise UsageError(f"{man} is not a manifest of a run: {', '.join(wrong)} missing or of "
                         "the wrong type; rerun the protocol")
    try:
        table = pd.read_csv(csv, keep_default_na=False, na_values=[""])
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UsageError(f"{csv} cannot be read as a results table: {exc}") from None
    missing = [c for c in LEAD_COLUMNS if c not in table]
    if missing:
        raise UsageError(f"{csv} lacks the columns {', '.join(missing)}")
    if "rows" in manifest and len(table) != manifest["rows"]:
        raise UsageError(f"{csv} has {len(table)} rows, its manifest says {manifest['rows']}: the "
                         "table is truncated or from another run; rerun the protocol")
    if "columns" in manifest and list(table.columns) != manifest["columns"]:
        raise UsageError(f"{csv}: columns differ from those its manifest recorded")
    for col in (*STATS_AND_NOISE, "n_train"):
        bad = pd.to_numeric(table[col], errors="coerce").isna() & table[col].notna()
        if bad.any():
            raise UsageError(f"{csv}: column {col} holds non-numbers, e.g. "
                             f"{table.loc[bad, col].iloc[0]!r} in row {int(bad.idxmax()) + 2}")
    unknown = sorted(set(table["status"].astype(str)) - set(STATUSES))
    if unknown:
        raise UsageError(f"{csv}: unknown status {', '.join(unknown)}; valid: "
                         f"{', '.join(STATUSES)}")
    return table, manifest
