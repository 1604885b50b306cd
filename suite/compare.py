"""Compare the statistics of two sets of result tables, cell by cell:
`python -m suite.compare OLD_DIR NEW_DIR [ID ...]`.

Tables written before the quantity-neutral columns (mean_mm / mean_err, position_noise_mm /
torque_noise_Nm, ...) are read through `LEGACY`, so a table from before the redesign compares
with one from after. Rows are matched on (learner, split, repetition, n_train, and every grid
parameter both tables have); for each statistic the report gives the largest absolute and
relative difference and whether the two columns are bit-identical. Timing columns are ignored.
Exit code 0 when every compared statistic is bit-identical, 1 otherwise.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .metrics import STATS

LEGACY = {**{f"{s}_mm": s for s in STATS}, **{f"{s}_err": s for s in STATS},
          "position_noise_mm": "noise", "torque_noise_Nm": "noise",
          "x_range_mm": "range", "torque_range_norm_Nm": "range"}
COMPARED = (*STATS, "noise")
# learner specs renamed by the redesign: cmp-fk-6dof named LWPR by its class path
LEARNER_RENAMES = {"learners.lwpr:LWPR": "lwpr",
                   # chapter 7 (issue 20): the fill word of the largest coordinate's noise
                   "kbm-pls:e_max=measured-noise": "kbm-pls:e_max=measured-noise-max",
                   # chapter 7 moved into its study folder (issue 20): the recorded channels
                   "suite.data.armar:Observed:channel=vision":
                       "protocols.armar.adapters:Observed:channel=vision",
                   "suite.data.armar:Observed:channel=fk":
                       "protocols.armar.adapters:Observed:channel=fk",
                   "suite.data.armar:Observed:channel=ik":
                       "protocols.armar.adapters:Observed:channel=ik"}
KEYS = ("learner", "split", "repetition", "n_train", "noise_deg", "noise_pct", "delta_deg",
        "batch_size", "robot", "time_s")


def read(path: Path) -> pd.DataFrame:
    table = pd.read_csv(path, keep_default_na=False, na_values=[""])
    # legacy dynamics tables carried empty position columns beside their torque columns
    table = table.drop(columns=[c for c in LEGACY if c in table and table[c].isna().all()])
    rename = {old: new for old, new in LEGACY.items() if old in table and new not in table}
    table = table.rename(columns=rename)
    table["learner"] = table["learner"].replace(LEARNER_RENAMES)
    # legacy tables wrote a skipped cell as status ok with NaN statistics and a `skipped` reason
    if "skipped" in table:
        skipped = table["skipped"].astype(object).where(table["skipped"].notna(), "").astype(str)
        table.loc[skipped != "", "status"] = "skipped"
    return table


def migrate(path: Path) -> pd.DataFrame:
    """A legacy results.csv in today's columns (statistics copied, never recomputed): quantity
    and unit from the legacy column family, noise and range from their legacy names, skipped
    cells with their own status and the reason in `error`; legacy derived columns (the
    relative torque errors, the skip column) dropped."""
    from .table import tidy

    raw = pd.read_csv(path, keep_default_na=False, na_values=[""])
    torque = "mean_err" in raw and raw["mean_err"].notna().any()
    table = read(path)
    if "skipped" in table:
        reason = table["skipped"].astype(object).where(table["skipped"].notna(), "").astype(str)
        table["error"] = table["error"].astype(object)
        table.loc[reason != "", "error"] = reason[reason != ""]
    table["quantity"] = "torque error" if torque else "position error"
    table["unit"] = "N·m" if torque else "mm"
    if "n_dof" not in table and "robot" in table and table["robot"].notna().all():
        import robots
        table["n_dof"] = table["robot"].map(lambda name: robots.load(name).n_dof)
    drop = [c for c in ("skipped", "mean_rel", "median_rel", "max_rel", "torque_noise_rel", "seed")
            if c in table]
    return tidy(table.drop(columns=drop).to_dict("records"))


def compare_tables(old: pd.DataFrame, new: pd.DataFrame) -> dict:
    keys = [k for k in KEYS if k in old and k in new]
    a = old[old["status"] == "ok"].sort_values(keys, kind="stable").reset_index(drop=True)
    b = new[new["status"] == "ok"].sort_values(keys, kind="stable").reset_index(drop=True)
    out = {"rows_old": len(a), "rows_new": len(b), "keys_equal": False, "stats": {}}
    if len(a) != len(b):
        return out
    out["keys_equal"] = bool(all([str(x) for x in a[k]] == [str(y) for y in b[k]] for k in keys))
    for col in COMPARED:
        if col not in a or col not in b:
            continue
        x, y = a[col].to_numpy(float), b[col].to_numpy(float)
        same = np.array_equal(x, y, equal_nan=True)
        diff = np.abs(x - y)
        rel = diff / np.maximum(np.abs(x), 1e-300)
        differ = ~((x == y) | (np.isnan(x) & np.isnan(y)))
        out["stats"][col] = {"identical": bool(same),
                             "learners": sorted(set(a.loc[differ, "learner"])),
                             "max_abs": float(np.nanmax(diff)) if diff.size else 0.0,
                             "max_rel": float(np.nanmax(rel)) if rel.size else 0.0}
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    old_dir, new_dir, *ids = map(Path, argv)
    ids = [str(i) for i in ids] or sorted(p.parent.name for p in old_dir.glob("*/results.csv"))
    status = 0
    for pid in ids:
        fa, fb = old_dir / pid / "results.csv", new_dir / pid / "results.csv"
        if not (fa.is_file() and fb.is_file()):
            print(f"{pid}: missing {fa if not fa.is_file() else fb}")
            status = 1
            continue
        res = compare_tables(read(fa), read(fb))
        if not res["keys_equal"]:
            print(f"{pid}: cells differ (ok rows {res['rows_old']} vs {res['rows_new']})")
            status = 1
            continue
        bad = {c: s for c, s in res["stats"].items() if not s["identical"]}
        if bad:
            status = 1
            worst = ", ".join(f"{c} max rel {s['max_rel']:.2g}" for c, s in bad.items())
            who = sorted({name for s in bad.values() for name in s["learners"]})
            print(f"{pid}: {res['rows_old']} rows, NOT identical in rows of {', '.join(who)}: "
                  f"{worst}")
        else:
            print(f"{pid}: {res['rows_old']} rows, statistics bit-identical "
                  f"({', '.join(res['stats'])})")
    return status


if __name__ == "__main__":
    sys.exit(main())
