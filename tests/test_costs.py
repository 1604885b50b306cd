"""What a run costs is measured where the work is done and stated from the measurements: each
cell's CPU and wall seconds (suite.worker, suite.pool), the manifests' sums (suite.runner), the
order of the stream (longest expected cell first), run.json, and the cost table and README
statement of `bodyschema report` (suite.app.costs), never typed."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

import protocols
from suite import runner
from suite.app import costs
from suite.protocol import Cell

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("costs")
    res = runner.run(protocols.get("fig-6.3b"), "smoke", out, jobs=2, progress=False,
                     record=False)
    return res, json.loads((out / "fig-6.3b" / "manifest.json").read_text())


def test_every_cell_records_its_cpu_and_the_manifest_sums_them(smoke_run):
    res, m = smoke_run
    t = m["timings_s"]
    assert t["timed_cells"] == m["cells"] == res.cells
    fit_cpu = res.table.groupby(["learner", "n_train", "repetition"])["fit_cpu_s"].first()
    assert (fit_cpu >= 0).all()
    # a cell's CPU is its data, fit and evaluation: at least its fit's
    assert t["cells_cpu"] >= t["fit_cpu"] > 0
    # each worker's start-up (the interpreter, numpy, MuJoCo, scikit-learn) is counted once
    assert t["startup_cpu"] > 0.2
    assert t["worker_peak_mb"] > 50
    assert t["writing"] > 0 and t["writing_cpu"] >= 0
    by = m["timings_s"]["by_learner"]
    assert set(by) == set(res.table["learner"])
    assert sum(v["cells"] for v in by.values()) == m["cells"]
    assert abs(sum(v["cpu_s"] for v in by.values()) - t["cells_cpu"]) < 0.01


def _cell(protocol, learner="kbm-llms", **params):
    return Cell(protocol=protocol, data="suite.data.kinematics:positions", schedule="batch",
                learner=learner, params=tuple(sorted(params.items())), repetition=0, seed=0)


def test_the_stream_runs_small_protocols_first_then_the_longest_cells_first():
    small = [_cell("small", n_train=n) for n in (1, 2)]
    big = [_cell("big", n_train=n) for n in (3, 4, 5)]
    other = [_cell("other", n_train=n) for n in (6, 7)]
    cells = [*big[:2], small[0], other[0], big[2], small[1], other[1]]
    cost = {id(big[0]): 30.0, id(big[1]): 100.0, id(big[2]): 5.0, id(small[0]): 20.0,
            id(small[1]): 1.0, id(other[0]): 70.0, id(other[1]): 80.0}
    order = runner.stream_order(cells, cost)
    # small (21 s in all) is under SMALL_PROTOCOL_S: first, in its order; then the protocol
    # with the longest cell (big: 100 s), its cells longest first, then other's
    assert order == [small[0], small[1], big[1], big[0], big[2], other[1], other[0]]
    assert sorted(map(id, order)) == sorted(map(id, cells))


def test_expected_cost_reads_the_learners_cpu_in_the_committed_manifest(tmp_path, monkeypatch):
    folder = tmp_path / "p-1"
    folder.mkdir()
    (folder / "manifest.json").write_text(json.dumps({
        "cells": 4, "timings_s": {
            "cells": 400.0, "cells_cpu": 40.0, "timed_cells": 4,
            "by_learner": {"gpr": {"cells": 2, "cpu_s": 36.0, "mean_size": 100.0},
                           "kbm-llms": {"cells": 2, "cpu_s": 4.0, "mean_size": None}}}}))
    monkeypatch.setattr(runner, "RESULTS", tmp_path)
    runner._committed.cache_clear()
    try:
        a, b = _cell("p-1", "gpr", n_train=200), _cell("p-1", "kbm-llms", n_train=50)
        c = _cell("p-1", "lwpr", n_train=50)
        got = runner.expected_costs([a, b, c])
        assert got[id(a)] == pytest.approx(18.0 * 2)   # 18 s per cell at 100 samples
        assert got[id(b)] == pytest.approx(2.0)
        # a learner the manifest does not list: the protocol's mean CPU per cell (10 s) times
        # the cell's size against the run's mean size (50 of 100)
        assert got[id(c)] == pytest.approx(10.0 * 50 / 100)
        assert runner._mean_cell_s("p-1") == pytest.approx(10.0)
    finally:
        runner._committed.cache_clear()


def _fake_run(folder: Path, commit="abc123", dirty=False):
    for pid, cpu in (("fig-6.3a", 12.5), ("fig-6.3b", 100.0)):
        (folder / pid).mkdir(parents=True)
        (folder / pid / "manifest.json").write_text(json.dumps({
            "scale": "full", "cells": 10, "cached_cells": 0,
            "git_commit": commit + ("+dirty" if dirty and pid == "fig-6.3b" else ""),
            "timings_s": {"cells": 50.0, "cells_cpu": cpu, "fit_cpu": cpu / 2, "writing": 2.0,
                          "startup_cpu": 2.0, "worker_peak_mb": 300.0}}))
    (folder / "run.json").write_text(json.dumps({
        "command": "bodyschema run all", "scale": "full", "jobs": 2, "cores": 2,
        "git_commit": commit, "protocols": 2, "cells": 20, "cached_cells": 0,
        "failed_cells": 0, "wall_s": 70.0, "make_wall_s": 130.0, "venv_bootstrap_s": 55.0,
        "stream_s": 65.0, "tail_s": 3.0, "cells_cpu_s": 112.5, "startup_cpu_s": 4.0,
        "writing_s": 4.0, "writing_cpu_s": 3.0, "main_cpu_s": 10.0, "workers_busy": 0.9,
        "peak_mb": {"main": 900.0, "worker": 300.0}}))


def test_the_statement_and_the_table_come_from_the_manifests(tmp_path):
    _fake_run(tmp_path, dirty=True)
    text = costs.statement(tmp_path)
    assert "`make figures` at scale full took **2 min 10 s** wall on 2 cores" in text
    assert "bootstrap, 55 s, included" in text
    assert "took 112 CPU-s" in text and "busy 90 %" in text
    assert "900 MB in the main process" in text
    assert "wall 0.14 of 15 min" in text and "0.06 of 1,800 CPU-s" in text
    assert "abc123+dirty" in text            # a dirty manifest is named
    table = costs.cost_table(tmp_path)
    assert table[2].startswith("| fig-6.3b | 10 | 0 | 100.0 | 50.0 |")   # the costliest first
    assert table[-1].startswith("| all | 20 | 0 | 112.5 | 56.2 |")


def test_a_folder_without_a_recorded_run_says_so(tmp_path):
    assert "No run of this folder recorded its cost" in costs.statement(tmp_path)


def test_the_readme_block_is_rewritten_between_its_markers(tmp_path):
    _fake_run(tmp_path / "results")
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{costs.README_BEGIN}\nold typed number: 27 min\n"
                      f"{costs.README_END}\noutro\n")
    assert costs.sync_readme(readme, tmp_path / "results")
    text = readme.read_text()
    assert "27 min" not in text and "2 min 10 s" in text
    assert text.startswith("intro\n") and text.endswith(f"{costs.README_END}\noutro\n")
    plain = tmp_path / "PLAIN.md"
    plain.write_text("no block\n")
    assert not costs.sync_readme(plain, tmp_path / "results")
    assert plain.read_text() == "no block\n"


def test_the_committed_readme_states_the_committed_runs_cost():
    """The README's statement is the one `bodyschema report` makes from results/: a run that
    changed results/ without `bodyschema report` (or a typed number) fails here."""
    text = (REPO / "README.md").read_text()
    block = text.partition(costs.README_BEGIN)[2].partition(costs.README_END)[0]
    assert block.strip() == costs.readme_block(REPO / "results").strip()


def test_bench_compares_a_run_with_the_committed_one(tmp_path):
    _fake_run(tmp_path)
    lines = costs.compare(tmp_path, REPO)
    assert lines[0].split() == ["protocol", "run", "CPU-s", "committed", "ratio"]
    assert any(line.startswith("fig-6.3b") for line in lines)
    assert lines[-1].startswith("run: 2 min 10 s wall (0.14 of the 15-minute target)")


def test_make_profile_writes_the_call_tree_and_refuses_an_unknown_protocol(tmp_path):
    pytest.importorskip("pyinstrument")
    cmd = [sys.executable, "-m", "suite.app.profile"]
    done = subprocess.run([*cmd, "fig-3.8", "--scale", "smoke", "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "fig-3.8-smoke.json").read_text())
    assert summary["cells_profiled"] == summary["cells"] > 0
    assert summary["statuses"] == {"ok": summary["cells"]}
    tree = (tmp_path / "fig-3.8-smoke.txt").read_text()
    assert "run_cell" in tree
    assert (tmp_path / "fig-3.8-smoke.html").stat().st_size > 1000
    bad = subprocess.run([*cmd, "fig-9.99", "--out", str(tmp_path)], capture_output=True,
                         text=True, cwd=REPO, timeout=120)
    assert bad.returncode == 2 and "unknown protocol 'fig-9.99'" in bad.stderr
    assert "Traceback" not in bad.stderr
