"""The registries, and everything in them through the harness's real path.

As dm_control's suite_test.py validates every task of ALL_TASKS and benchopt's test_solver_run
runs every solver through its runner, with no exclusion list:

- every registered learner runs one tiny cell of the kind of data it declares through the path
  of a protocol's cells (`runner.prepare`, which checks the spec, expands `Protocol.cells`, then
  `run_cell`): batch, and online when it has `partial_fit` (without it, the harness must refuse
  the online cell with its reason); the rows must have the results table's schema;
- every registered protocol runs at smoke scale, all of them in one `run all` (a module fixture
  kept on one xdist worker: `make test` passes `--dist loadgroup`), and each one's outputs are
  checked: files, row schema, statuses, a claims entry for every declared claim, the manifest.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import time

import numpy as np
import pandas as pd
import pytest

# The harness's entry points this file uses, in one place: the CLI of the application layer,
# the runner's prepare (every spec check) and the worker's run_cell (a cell as a worker runs it).
import learners
import protocols
from learners.kbm import KBMLeastSquares
from suite.app import cli
from suite import outputs
from suite.metrics import STATS
from suite.protocol import Protocol, Scale, UsageError
from suite.recording import read_entities
from suite.runner import prepare
from suite.table import LEAD_COLUMNS, NOT_INSTALLED, STATUSES, not_installed, read_run, tidy
from suite.worker import run_cell


def test_project_learners_come_through_the_entry_point_group():
    reg = learners.available()
    assert reg["kbm-llms"].group == "bodyschema.learners"
    assert reg["kbm-llms"].load() is KBMLeastSquares


def test_spec_with_parameters():
    est = learners.create("kbm-llms:alpha=0.6,solver=cholesky")
    assert isinstance(est, KBMLeastSquares)
    assert est.alpha == 0.6 and est.solver == "cholesky"


def test_module_class_spec_runs_an_unpackaged_learner():
    est = learners.create("tests.plugins:MeanLearner:shrink=0.5")
    assert type(est).__name__ == "MeanLearner" and est.shrink == 0.5


@pytest.mark.parametrize("spec,match", [
    ("nope", "unknown learner 'nope'; registered: .*kbm-llms"),
    ("kbm-llms:beta=1", "no parameter beta; its parameters: alpha, form, solver"),
    ("kbm-llms:alpha", "not key=value"),
    ("tests.plugins:Nothing", "cannot import learner"),
    ("tests.oracle:dh_fk", "not a learner class"),
    ("", "empty"),
])
def test_bad_specs_name_the_problem(spec, match):
    with pytest.raises(learners.LearnerError, match=match):
        learners.create(spec)


def test_parse_spec_roundtrip():
    s = learners.parse_spec("kbm-llms:alpha=0.5")
    assert s.name == "kbm-llms" and s.params == {"alpha": 0.5} and str(s) == "kbm-llms:alpha=0.5"


# -- every registered learner through the path of a protocol's cells ---------------------------

SCHEDULES = ("batch", "online")
PROTOCOLS = protocols.available()
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Protocol)}
DEFAULT_KIND = (_DEFAULTS["inputs"], _DEFAULTS["targets"])


@dataclasses.dataclass(frozen=True)
class Case:
    """One tiny cell: the data function of protocol `source` (so that the cell follows the
    data wherever a study moves it) with tiny parameters, what the rows must say, and how many
    samples the learner meets (the last n_train)."""
    source: str
    params: dict
    quantity: str
    unit: str
    n: int


KIN = {"robot": "dh3", "delta_deg": 45.0, "noise_deg": 1.0, "n_test": 20,
       "splits": ("intra", "extra")}
DYN = {"robot": "puma560_4dof", "delta_deg": 45.0, "qd_max": 0.25, "qdd_max": 1.0,
       "noise_pct": 1.0, "n_test": 20, "splits": ("intra", "extra")}
POSES = {"robot": "dh4", "delta_deg": 45.0, "split": 2, "network": "decomposition", "n_test": 20,
         "splits": ("intra",)}
# what a learner learns from (inputs, targets: a protocol's, or the class's bodyschema_inputs and
# bodyschema_targets) -> the tiny cell of each schedule, on the data function of a protocol of
# that kind and schedule; each takes well under a second for every learner of its kind (measured)
KINDS: dict[tuple[str, str], dict[str, Case]] = {
    DEFAULT_KIND: {
        "batch": Case("fig-6.3a", {**KIN, "n_train": 100}, "position error", "mm", 100),
        # the true arm holds a 100 mm tool, the start body has none: the stream has something
        # to teach
        "online": Case("fig-6.8", {**KIN, "tool_mm": 100.0, "start_robot": "dh3", "n_total": 60,
                                   "n_checkpoints": 3}, "position error", "mm", 60),
    },
    ("dynamics state", "torques"): {
        "batch": Case("fig-6.9a", {**DYN, "n_train": 200}, "torque error", "N·m", 200),
        # one period of the figure eight: 42 samples, every other one learned
        "online": Case("fig-6.10", {"period_s": 10.0, "samples_per_period": 42, "periods": 1,
                                    "substeps": 2, "n_checkpoints": 3, "splits": ("test",)},
                       "torque error", "N·m", 21),
    },
    ("joint angles", "poses"): {
        # two 2-DoF parts, each on its own 3 x 3 lattice
        "batch": Case("fig-6.11", {**POSES, "nodes_per_dim": 3}, "position error", "mm", 18),
        "online": Case("fig-6.15a", {**POSES, "tool_mm": 100.0, "start_robot": "dh4",
                                     "n_total": 40, "n_checkpoints": 3},
                       "position error", "mm", 40),
    },
}

# Learner parameters these cells need, by registered name and schedule, each with its reason
# (as tests/test_contract.py's CHECK_PARAMS). At these sizes no learner needs settings to be
# quick; what is here is what a protocol of that kind would have to set too.
PARAMS: dict[str, dict[str, tuple[dict, str]]] = {
    "decomposition": {
        "online": ({"inner": "psom", "init": "robot:dh4"},
                   "learning concurrently needs inner learners with partial_fit (the default "
                   "kbm-llms has none) and the arm before the deformation as the start "
                   "(pose_stream's start_robot, here dh4), as Figs 6.15-6.17 give them"),
    },
}


def _class(name: str) -> type:
    return learners.available()[name].load()


def kind_of(cls) -> tuple[str, str]:
    return (getattr(cls, "bodyschema_inputs", None) or DEFAULT_KIND[0],
            getattr(cls, "bodyschema_targets", None) or DEFAULT_KIND[1])


def missing_installs(cls) -> list[str]:
    """The install commands of the optional packages (bodyschema_requires) not found here."""
    return [install for module, install in (getattr(cls, "bodyschema_requires", None) or {}).items()
            if importlib.util.find_spec(module) is None]


def spec_of(name: str, schedule: str) -> str:
    params = PARAMS.get(name, {}).get(schedule, ({}, ""))[0]
    return str(learners.LearnerSpec(name, params))


def tiny_protocol(name: str, schedule: str) -> tuple[Protocol, Case]:
    inputs, targets = kind_of(_class(name))
    case = KINDS[(inputs, targets)][schedule]
    proto = Protocol(id=f"registry-{schedule}", title="one tiny cell", thesis_ref="-",
                     description="tests/test_registry.py", data=PROTOCOLS[case.source].data,
                     learners=(spec_of(name, schedule),), fixed=dict(case.params),
                     scales={"smoke": Scale({})}, schedule=schedule, inputs=inputs,
                     targets=targets)
    return proto, case


def run_tiny(name: str, schedule: str, out_dir):
    """(protocol, case, cell, rows) of the learner's one tiny cell, the way `run` takes it:
    `prepare` (spec checked against the protocol, cells expanded), then the worker's run_cell."""
    proto, case = tiny_protocol(name, schedule)
    plan = prepare(proto, "smoke", out_dir)
    assert len(plan.cells) == 1
    cell = plan.cells[0]
    index, rows, _ = run_cell(cell)
    assert index == cell.index
    return proto, case, cell, rows


# every column a row of any cell has (suite.schedules, suite.runner.run_cell); the model's
# size, iterations and samples may be None (a learner without n_params_ ...), the rest not
ROW_KEYS = ("protocol", "learner", "repetition", "split", "n_train", "quantity", "unit", *STATS,
            "noise", "range", "fit_s", "predict_s", "n_params", "n_iter", "n_fit_samples",
            "status", "error")
FINITE = (*STATS, "noise", "range", "fit_s", "predict_s")


def check_rows(rows: list[dict], proto: Protocol, case: Case, cell) -> None:
    splits = list(case.params["splits"])
    for row in rows:
        assert row["status"] == "ok" and row["error"] == "", row.get("error")
        missing = [k for k in ROW_KEYS if k not in row]
        assert not missing, f"row lacks {missing}"
        assert row["protocol"] == proto.id and row["learner"] == cell.learner
        assert row["repetition"] == 0
        assert (row["quantity"], row["unit"]) == (case.quantity, case.unit)
        bad = {k: row[k] for k in FINITE if not math.isfinite(float(row[k]))}
        assert not bad, f"not finite: {bad}"
        assert min(row[k] for k in (*STATS, "fit_s", "predict_s")) >= 0.0
        assert row["q1"] <= row["median"] <= row["q3"] <= row["max"]
        # rows carry the cell's parameters; the row's own columns win over a parameter of the
        # same name (the test splits; the poses' layout `split`, which `lengths` records)
        for key, value in case.params.items():
            if key not in ("splits", *ROW_KEYS):
                assert row[key] == (list(value) if isinstance(value, tuple) else value), key
    # one row per test split (and, online, per checkpoint), in the protocol's split order
    by_n: dict[int, list[str]] = {}
    for row in rows:
        by_n.setdefault(int(row["n_train"]), []).append(row["split"])
    assert all(got == splits for got in by_n.values()), by_n
    counts = list(by_n)
    assert counts == sorted(counts) and counts[-1] == case.n, counts
    if cell.schedule == "batch":
        assert len(counts) == 1
    else:
        assert len(counts) >= 2, f"an online cell is measured along the stream, got {counts}"
    table = tidy(rows)
    assert list(table.columns[:len(LEAD_COLUMNS)]) == LEAD_COLUMNS and len(table) == len(rows)
    assert set(table["status"]) <= set(STATUSES) and not not_installed(table)


def check_not_installed(rows: list[dict], name: str, case: Case, installs: list[str]) -> None:
    """An optional learner whose package is missing: one `skipped` row per split whose reason
    names the learner and the install command, and which the table reads as not installed."""
    assert [r["split"] for r in rows] == list(case.params["splits"])
    for row in rows:
        assert row["status"] == "skipped", row.get("error")
        reason = row["error"]
        assert reason.startswith(f"{NOT_INSTALLED}: learner {name!r}"), reason
        assert all(f"install it with: {install}" in reason for install in installs), reason
    assert not_installed(tidy(rows)) == {rows[0]["learner"]: rows[0]["error"]}


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # GPR on 100 samples
@pytest.mark.parametrize("schedule", SCHEDULES)
@pytest.mark.parametrize("name", list(learners.available()))
def test_every_learner_runs_a_tiny_cell(name, schedule, tmp_path):
    cls = _class(name)
    kind = kind_of(cls)
    assert kind in KINDS, (f"learner {name!r} learns {kind[0]} -> {kind[1]}: no tiny cell of "
                           "that kind here; add one to KINDS (tests/test_registry.py)")
    if schedule == "online" and not callable(getattr(cls, "partial_fit", None)):
        # a batch learner cannot take a stream: the harness says so before any work
        proto, _ = tiny_protocol(name, schedule)
        with pytest.raises(UsageError, match=f"learner '{name}'.* has no partial_fit"):
            prepare(proto, "smoke", tmp_path)
        return
    proto, case, cell, rows = run_tiny(name, schedule, tmp_path)
    installs = missing_installs(cls)
    if installs:
        check_not_installed(rows, name, case, installs)
    else:
        check_rows(rows, proto, case, cell)


def test_the_lists_of_cases_name_registered_learners_and_kinds():
    reg = learners.available()
    assert set(PARAMS) <= set(reg)
    for name, by_schedule in PARAMS.items():
        assert set(by_schedule) <= set(SCHEDULES), name
        assert all(reason for _, reason in by_schedule.values()), name
    for kind, cases in KINDS.items():
        assert set(cases) == set(SCHEDULES), kind
        for schedule, case in cases.items():
            source = PROTOCOLS[case.source]
            assert (source.inputs, source.targets, source.schedule) == (*kind, schedule), case
    # every kind of data here is one that a learner declares (or the default)
    assert set(KINDS) == {kind_of(_class(n)) for n in reg} | {DEFAULT_KIND}


# -- every registered protocol at smoke scale, all in one run ----------------------------------

RUN_ALL = pytest.mark.xdist_group("run-all")   # the fixture runs once, on one worker
CLAIM_KEYS = {"id", "reading", "learner", "thesis", "criterion", "measured", "reproduced", "verdict",
              "detail", "by_identity", "by_construction", "threshold_source"}


@pytest.fixture(scope="module")
def run_all(tmp_path_factory):
    """`run all --scale smoke --jobs 2` into a folder of its own: (folder, exit code, seconds)."""
    out = tmp_path_factory.mktemp("run-all")
    t0 = time.perf_counter()
    code = cli.main(["run", "all", "--scale", "smoke", "--jobs", "2", "--out", str(out),
                     "--quiet"])
    return out, code, time.perf_counter() - t0


def expected_outputs(proto: Protocol) -> set[str]:
    out = {"results.csv", "claims.json", "summary.md", "manifest.json", "recording.rrd"}
    if proto.figure is not None:
        out |= {"figure.png", "figure.pdf"}
    if proto.figure_artifacts:
        out.add("artifacts.npz")
    return out


def not_installed_reason(spec: str) -> list[str] | None:
    """The install commands an optional learner of `spec` lacks here, None if it can run."""
    return missing_installs(learners.resolve(learners.parse_spec(spec).name)) or None


@RUN_ALL
def test_run_all_exits_0(run_all):
    out, code, seconds = run_all
    assert code == 0
    # a folder per protocol, and run.json: the record of the whole run (suite.app.costs)
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} == \
        {*PROTOCOLS, "run.json"}
    record = json.loads((out / "run.json").read_text())
    manifests = [json.loads((out / pid / "manifest.json").read_text()) for pid in PROTOCOLS]
    assert record["protocols"] == len(PROTOCOLS)
    assert record["cells"] == sum(m["cells"] for m in manifests)
    assert record["cells_cpu_s"] == pytest.approx(
        sum(m["timings_s"]["cells_cpu"] for m in manifests), abs=0.01)
    assert record["cells_cpu_s"] > 0 and record["wall_s"] >= record["stream_s"] > 0


@RUN_ALL
@pytest.mark.parametrize("pid", list(PROTOCOLS))
def test_every_protocol_runs_at_smoke_scale(run_all, pid):
    out, _, _ = run_all
    proto, folder = PROTOCOLS[pid], out / pid
    # warnings.log: only where a cell warned (e.g. scikit-learn's ConvergenceWarning)
    assert {p.name for p in folder.iterdir()} - {"warnings.log"} == expected_outputs(proto)
    for path in folder.iterdir():
        assert path.stat().st_size > 0, path.name
    # the lead columns, numbers where numbers belong, known statuses, rows as the manifest says
    table, manifest = read_run(folder)
    assert len(table) and (table["protocol"] == pid).all()
    assert manifest["protocol"] == pid and manifest["scale"] == "smoke"
    assert manifest["failed_cells"] == 0 and manifest["output_errors"] == []
    ok = table["status"] == "ok"
    for spec, rows in table[~ok].groupby("learner"):
        installs = not_installed_reason(spec)
        assert installs, f"{spec}: {set(rows['status'])}: {rows['error'].iloc[0]}"
        assert (rows["status"] == "skipped").all()
        assert rows["error"].map(lambda e: e.startswith(NOT_INSTALLED)
                                 and all(i in e for i in installs)).all()
    good = table[ok]
    assert len(good), "no successful row"
    for col in ("learner", "split", "n_train", "repetition", "quantity", "unit"):
        assert good[col].notna().all(), col
    finite = good[[*STATS, "fit_s", "predict_s"]].astype(float).map(math.isfinite)
    assert finite.all().all(), finite.all()
    # an entry for every declared claim: once for a comparison, once per learner otherwise
    claims = json.loads((folder / "claims.json").read_text())
    assert claims["protocol"] == pid and claims["scale"] == "smoke"
    entries = {(c["id"], c["reading"], c["learner"]) for c in claims["claims"]}
    assert all(CLAIM_KEYS <= c.keys() for c in claims["claims"])
    # once per learner the claim is about (`Claim.about`, else every non-baseline learner)
    declared = {(c.id, c.reading, target[0]) for c in proto.claims
                for target in outputs._targets(c, proto, table)}
    assert entries == declared and len(claims["claims"]) == len(declared)


@RUN_ALL
def test_fig_6_8_records_control_nets_and_starts_200_mm_off(run_all):
    out, _, _ = run_all
    folder = out / "fig-6.8"
    entities = read_entities(folder / "recording.rrd")
    assert any(e.startswith("/world/control_net/") and e.endswith("/polygons") for e in entities)
    # the row at 0 samples is the tool-free model: the tool lengthens the last link by 200 mm,
    # so its error is exactly 200 mm at every configuration
    table = pd.read_csv(folder / "results.csv")
    start = table[table["n_train"] == 0]
    assert len(start) and np.abs(start[["mean", "max"]].to_numpy() - 200.0).max() < 1e-9
