"""Rows of every status in one run, and a split the model cannot answer: the tally counts any mix
of row statuses and the outputs are written (issue 21); where the data allows misses (chapter
7's LWPR), a test split whose every prediction is NaN is a measured miss rate of 100 %, reported
in the row, the table and the figure, and claims that need its error are not evaluable."""
import dataclasses
import json
import math
import time

import numpy as np
import pandas as pd
import pytest

import protocols
import robots
from robots import armar3
from suite import claims, outputs, runner, schedules
from suite.app import cli
from suite import data as cell_data
from suite.metrics import STATS
from suite.protocol import Claim
from suite.table import NOTHING_ANSWERED, read_run
from suite.worker import failed


def _row(cell, split, status="ok", error="", mean=10.0):
    p = cell.p
    stats = {s: mean for s in STATS}
    return {"protocol": cell.protocol, "learner": cell.learner, "repetition": cell.repetition,
            **{k: v for k, v in p.items() if k != "splits"}, "split": split,
            "quantity": "position error", "unit": "mm", **stats, "noise": 2.0, "range": 900.0,
            "fit_s": 0.01, "predict_s": 0.001, "n_dof": 6, "coord_noise_mm": 1.0,
            "status": status, "error": error}


def test_the_tally_and_the_outputs_take_any_mix_of_row_statuses(tmp_path):
    """ok, invalid, skipped and failed rows in one cell and across cells, the first row of a
    cell ok or not, messages empty or missing: counted, named, written (figure, claims, summary,
    manifest, recording), never an IndexError."""
    plan = runner.prepare(protocols.get("fig-6.3a"), "smoke", tmp_path, learners=["kbm-llms",
                          "kbm-pls"], record=True)
    c = plan.cells
    assert len(c) == 6
    skipped = failed(c[2], "skipped", "too slow: fit 1 s at m=100")[1]
    timeout = failed(c[4], "timeout", "cell exceeded 1 s")[1]
    done = [
        # one cell: ok first, then invalid, skipped and error rows
        [_row(c[0], "intra"), _row(c[0], "extra", "invalid", "non-finite predictions (NaN or inf)",
                                   math.nan),
         {**skipped[0], "split": "intra"}, _row(c[0], "extra", "error", "", math.nan)],
        [_row(c[1], "intra", "invalid", "non-finite predictions\nsecond line", math.nan),
         _row(c[1], "extra")],                                           # invalid first, then ok
        skipped,                                                         # skipped only
        [_row(c[3], "intra"), _row(c[3], "extra")],                     # ok only
        [{**timeout[0], "error": None}, {**timeout[1], "status": "crashed", "error": math.nan}],
        [_row(c[5], "intra"), {**skipped[1], "split": "extra"}],         # ok and skipped
    ]
    res = runner.finish(plan, [(rows, {}) for rows in done], 0, time.time(), 0.0)

    assert res.failed_cells == 3 and not res.ok and res.output_errors == []
    assert res.failures == [
        f"{c[0].describe()}: invalid (split extra): non-finite predictions (NaN or inf)",
        f"{c[1].describe()}: invalid (split intra): non-finite predictions",
        f"{c[4].describe()}: timeout",
    ]
    out = tmp_path / "fig-6.3a"
    table, manifest = read_run(out)
    assert list(table["status"]) == [r["status"] for rows in done for r in rows]
    assert (manifest["failed_cells"], manifest["skipped_cells"]) == (3, 3)
    for name in ("figure.png", "figure.pdf", "recording.rrd", "claims.json", "summary.md"):
        assert (out / name).is_file(), name
    verdicts = json.loads((out / "claims.json").read_text())["claims"]
    assert verdicts and all(v["reproduced"] is None for v in verdicts)   # rows failed in each
    summary = (out / "summary.md").read_text()
    for heading in ("## Failed cells", "## Invalid cells", "## Timed-out cells", "## Crashed cells",
                    "## Skipped cells"):
        assert heading in summary, heading


def _data(allows_misses):
    truth = np.zeros((4, 3))
    tests = {"a": cell_data.TestSet(np.zeros((4, 2)), truth)}
    return cell_data.Data(np.zeros((4, 2)), truth, tests, "position error", "mm",
                          lambda P, T: np.linalg.norm(P - T, axis=1), allows_misses=allows_misses)


@pytest.mark.parametrize("allows_misses,pred,verdict", [
    (True, np.full((4, 3), np.nan), "missed"),
    (True, np.r_[np.full((3, 3), np.nan), np.ones((1, 3))], "ok"),
    (True, np.r_[np.full((3, 3), np.nan), np.full((1, 3), np.inf)], "invalid"),
    (False, np.full((4, 3), np.nan), "invalid"),
    (False, np.ones((4, 3)), "ok"),
])
def test_a_split_without_one_answered_query_is_measured_where_misses_are_allowed(
        allows_misses, pred, verdict):
    evaluated, _ = schedules.evaluate(lambda X: pred, _data(allows_misses), record=False)
    assert evaluated["a"][2] == verdict
    row = schedules._rows(_data(allows_misses), evaluated, 4, 0.0, 0.0, {})[0]
    assert row.get("status", "ok") == ("invalid" if verdict == "invalid" else "ok")
    assert row.get("error", "").startswith(NOTHING_ANSWERED) == (verdict == "missed")


def test_claims_needing_an_unmeasured_error_are_not_evaluable_and_the_rest_are():
    rows = pd.DataFrame([
        {"learner": "a", "split": "T1", "train_trial": 1, "status": "ok", "mean": 5.0,
         "miss_pct_T1": 20.0, "n_train": 10, "error": ""},
        {"learner": "a", "split": "T2", "train_trial": 1, "status": "ok", "mean": math.nan,
         "miss_pct_T2": 100.0, "n_train": 10, "error": f"{NOTHING_ANSWERED}: every prediction"},
    ])
    proto = protocols.get("table-7.3")
    checks = {"error": claims.level(None, below=100.0),
              "error-of-t1": claims.level("T1", below=100.0),
              "misses": claims.level("T2", stat="miss_pct_T2", above=50.0),
              "ratio": claims.cell_ratio({}, {"split": "T1"}, test="above", factor=0.5)}
    mine = dataclasses.replace(proto, claims=tuple(Claim(k, "", "", check, scope="run")
                                                   for k, check in checks.items()))
    got = {c["id"]: c for c in outputs.evaluate_claims(mine, rows)}
    assert got["error"]["reproduced"] is None
    assert "1 row(s) it needs have no error" in got["error"]["detail"]
    assert "a on T2 (train_trial=1)" in got["error"]["detail"]
    assert NOTHING_ANSWERED in got["error"]["detail"]
    assert got["error-of-t1"]["reproduced"] is True         # does not need the T2 cell
    assert got["misses"]["reproduced"] is True               # the miss rate is measured
    assert got["ratio"]["reproduced"] is None


# ---------------------------------------------------------------- a recording LWPR cannot answer

def far_apart_recording(path, n=600, seed=0):
    """Three trials of the documented format (SI units): trials 1 and 2 each in a small region of
    ARMAR's joint box, far from each other; trial 3 spread wide between them. LWPR normalizes its
    inputs by the training data's span, so trained on trial 1 (or 2) it misses every query of
    the other trials."""
    from protocols.armar.sensors import SURROGATE, inbuilt_fk

    lim = robots.load(armar3.NAME).joint_ranges
    lo, span = lim[:, 0], lim[:, 1] - lim[:, 0]
    rng = np.random.default_rng(seed)
    where = {1: (0.3, 0.02), 2: (0.7, 0.02), 3: (0.5, 0.3)}   # centre, half-width of the range
    fk = inbuilt_fk(tuple(SURROGATE["fk_point_m"]))
    parts = []
    for k, (centre, half) in where.items():
        phase = np.linspace(0, 2 * np.pi, n)[:, None] * (1 + np.arange(7)) / 7
        Q = lo + centre * span + half * span * np.sin(phase + rng.uniform(0, 6, 7))
        P = fk.fk(Q)
        mocap = P + np.array([0.02, -0.01, 0.015])
        vision = mocap + rng.normal(0.0, 0.003, mocap.shape)
        part = {"trial": k, "time": np.arange(n) / 30.0}
        part.update({f"q{j + 1}": Q[:, j] for j in range(7)})
        for name, arr in (("vision", vision), ("mocap", mocap), ("fk", P)):
            part.update({f"{name}_{c}": arr[:, i] for i, c in enumerate("xyz")})
        parts.append(pd.DataFrame(part))
    pd.concat(parts).to_csv(path, index=False, float_format="%.17g")
    return path


def test_lwpr_missing_a_whole_trial_is_a_miss_rate_in_row_table_figure_and_claims(
        tmp_path, monkeypatch):
    rec = far_apart_recording(tmp_path / "far.csv")
    monkeypatch.setenv("BODYSCHEMA_CACHE", str(tmp_path / "cache"))
    argv = ["run", "table-7.3", "--scale", "smoke", "--data", str(rec), "--out",
            str(tmp_path / "out"), "--quiet", "--jobs", "1"]
    assert cli.main(argv) == 0                      # it crashed in runner._tally (exit 1)
    out = tmp_path / "out" / "table-7.3"
    table, manifest = read_run(out)
    assert set(table["status"]) == {"ok"} and manifest["failed_cells"] == 0

    from protocols.armar.thesis import LWPR
    lwpr = table[table["learner"] == LWPR].set_index(["train_trial", "split"])
    miss = lwpr.loc[(1, "T2")]
    assert miss["miss_pct_T2"] == 100.0 and miss["status"] == "ok"
    assert all(math.isnan(miss[s]) for s in STATS)
    assert miss["error"].startswith(NOTHING_ANSWERED)
    own = lwpr.loc[(1, "T1")]
    assert own["miss_pct_T1"] < 100.0 and math.isfinite(own["mean"])
    missed = {k for k in lwpr.index if not math.isfinite(lwpr.loc[k, "mean"])}
    assert missed == {(1, "T2"), (1, "T3"), (2, "T1"), (2, "T3"), (3, "T1"), (3, "T2")}
    assert all(lwpr.loc[k, f"miss_pct_{k[1]}"] == 100.0 for k in missed)

    verdicts = {c["id"]: c for c in json.loads((out / "claims.json").read_text())["claims"]}
    assert verdicts["misses-on-t1"]["reproduced"] is True        # a miss rate, measured
    assert verdicts["misses-on-t1"]["measured"] == [{"max_miss_pct_T1": 100.0}] * 2
    assert verdicts["worse-than-pls"]["reproduced"] is None       # needs those cells' errors
    assert NOTHING_ANSWERED in verdicts["worse-than-pls"]["detail"]

    summary = (out / "summary.md").read_text()
    # a recording: its own numbers, no thesis numbers beside them (issue 21)
    assert "| T2 | misses | 100.00% | " in summary
    assert "| T2 | mean | – | " in summary

    # the figure: a cross with the miss rate where the bar has no height, in each such cell
    proto = protocols.get("table-7.3")
    fig = proto.figure(table, proto, {})
    for ax in fig.axes[:3]:
        trial = ax.get_title().rsplit(" ", 1)[-1]
        texts = sorted(round(t.get_position()[0]) for t in ax.texts
                       if t.get_text() == "100 % missed")
        assert texts == sorted(k - 1 for k, s in missed if s == f"T{trial}"), trial
    assert "every query missed: no error (miss rate)" in [
        t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    assert (out / "figure.png").is_file()

    # the rerun reads the cells from the cache and writes the same outputs
    assert cli.main(argv) == 0
    again, manifest = read_run(out)
    assert manifest["cached_cells"] == len(proto.cells("smoke"))
    drop = ["fit_s", "fit_cpu_s", "predict_s"]
    pd.testing.assert_frame_equal(again.drop(columns=drop), table.drop(columns=drop))
