"""Sweeps that never lose work: the cell cache and resume after SIGKILL or Ctrl-C, isolated cells
(crash, timeout, memory), a consistent output set, and the Dask backend."""
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from suite import runner
from suite.app import cli
from suite.table import TIMING_COLUMNS

REPO = Path(__file__).resolve().parent.parent
QUICK = ["fig-6.3a", "--scale", "quick", "--set", "n_test=50", "--quiet"]


def stats_of(folder: Path, pid="fig-6.3a") -> pd.DataFrame:
    t = pd.read_csv(folder / pid / "results.csv")
    return t.drop(columns=[c for c in TIMING_COLUMNS if c in t])


def cli_process(args, cache: Path, **kw):
    env = {**os.environ, "BODYSCHEMA_CACHE": str(cache), "PYTHONPATH": str(REPO)}
    # Ctrl-C as a terminal sends it: a process started in the background may inherit SIGINT
    # ignored, so the child restores the default before Python starts
    return subprocess.Popen([sys.executable, "-m", "suite", "run", *args], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    assert cli.main(["run", *QUICK, "--out", str(out), "--no-cache"]) == 0
    return out


def test_a_rerun_reads_every_cell_from_the_cache(reference, tmp_path):
    cache = tmp_path / "cache"
    for _ in range(2):
        p = cli_process([*QUICK, "--out", str(tmp_path / "out")], cache)
        assert p.wait(timeout=600) == 0, p.stderr.read()
    manifest = json.loads((tmp_path / "out" / "fig-6.3a" / "manifest.json").read_text())
    assert manifest["cached_cells"] == manifest["cells"] == 24
    pd.testing.assert_frame_equal(stats_of(tmp_path / "out"), stats_of(reference),
                                  check_exact=True)


def test_sigkill_at_random_points_then_resume_gives_the_same_table(reference, tmp_path):
    cache, out = tmp_path / "cache", tmp_path / "out"
    rng = random.Random(20141214)
    for _ in range(5):
        p = cli_process([*QUICK, "--out", str(out)], cache)
        time.sleep(rng.uniform(1.0, 6.0))
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
    p = cli_process([*QUICK, "--out", str(out)], cache)
    assert p.wait(timeout=600) == 0, p.stderr.read()
    pd.testing.assert_frame_equal(stats_of(out), stats_of(reference), check_exact=True)
    leftovers = [f.name for f in out.iterdir() if f.name.startswith(".")]
    assert not leftovers, leftovers                       # stale staging folders cleaned up
    assert not [f for f in (out / "fig-6.3a").iterdir() if f.name.startswith(".")]


def interrupt_after_first_cell(p, cache: Path):
    """Ctrl-C to the run `p` once its first cell is in `cache`: (exit code, seconds it took to
    stop, stderr)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:          # until the first cell has finished
        time.sleep(0.3)
        if any((cache / "cells").glob("*/*.cell")):
            break
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    code = p.wait(timeout=30)
    return code, time.monotonic() - t0, p.stderr.read()


def test_ctrl_c_stops_at_once_and_keeps_finished_cells(tmp_path):
    p = cli_process([*QUICK, "--out", str(tmp_path / "out"), "--set", "n_test=2000"],
                    tmp_path / "cache")
    code, stopped_s, err = interrupt_after_first_cell(p, tmp_path / "cache")
    assert code == 130 and "cells finished and kept in the cache" in err, err
    assert stopped_s < 3.0            # within a second on an idle machine; these are shared
    assert not (tmp_path / "out" / "fig-6.3a").exists()   # no half-written output set


def test_a_crashing_plugin_costs_only_its_cells(tmp_path, capsys):
    code = cli.main(["run", "fig-6.3a", "--scale", "smoke", "--quiet", "--out", str(tmp_path),
                     "--jobs", "1", "--learner", "tests.plugins:ExitLearner:limit=1000"])
    assert code == 1
    t = pd.read_csv(tmp_path / "fig-6.3a" / "results.csv")
    assert set(t[t["n_train"] == 2187]["status"]) == {"crashed"}
    assert t[t["n_train"] == 2187]["error"].str.contains("exit code 3").all()
    assert (t[t["n_train"] < 1000]["status"] == "ok").all()
    assert "crashed" in capsys.readouterr().err


def test_a_cell_past_its_time_limit_is_a_timeout(tmp_path):
    code = cli.main(["run", "fig-6.3a", "--scale", "smoke", "--quiet", "--out", str(tmp_path),
                     "--cell-timeout", "3", "--learner", "tests.plugins:SleepyLearner:limit=1000"])
    assert code == 1
    t = pd.read_csv(tmp_path / "fig-6.3a" / "results.csv")
    slow = t[t["n_train"] == 2187]
    assert set(slow["status"]) == {"timeout"} and slow["error"].str.contains("3 s").all()


def test_a_cell_past_its_memory_limit_is_out_of_memory(tmp_path):
    code = cli.main(["run", "fig-6.3a", "--scale", "smoke", "--quiet", "--out", str(tmp_path),
                     "--cell-memory", "2", "--learner", "tests.plugins:HungryLearner:gb=3,limit=1000"])
    assert code == 1
    t = pd.read_csv(tmp_path / "fig-6.3a" / "results.csv")
    big = t[t["n_train"] == 2187]
    assert set(big["status"]) == {"out-of-memory"}
    assert (t[t["n_train"] < 1000]["status"] == "ok").all()


def test_an_output_path_that_is_a_file_is_refused_before_any_cell(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("not a folder")
    assert cli.main(["run", "fig-6.3a", "--scale", "smoke", "--quiet", "--out",
                     str(target / "sub")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_publish_swaps_a_complete_set_and_manifests_are_strict_json(tmp_path):
    out = tmp_path / "fig-x"
    out.mkdir()
    (out / "old.txt").write_text("old")
    staging = tmp_path / ".staging-fig-x-1"
    staging.mkdir()
    (staging / "new.txt").write_text("new")
    runner.publish(staging, out)
    assert [f.name for f in out.iterdir()] == ["new.txt"] and not staging.exists()
    (tmp_path / ".staging-fig-x-2").mkdir()
    (out / ".results.csv.abc.csv").write_text("half")
    runner.clean_stale(tmp_path, "fig-x")
    assert not (tmp_path / ".staging-fig-x-2").exists()
    assert not (out / ".results.csv.abc.csv").exists()
    from suite import io
    io.write_json(tmp_path / "m.json", {"v": float("nan"), "w": [1.0, float("inf")]})
    assert json.loads((tmp_path / "m.json").read_text(), parse_constant=lambda c: 1 / 0) == \
        {"v": None, "w": [1.0, None]}


def test_cache_info_and_clear(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("BODYSCHEMA_CACHE", str(tmp_path / "cache"))
    assert cli.main(["run", "fig-6.4b", "--scale", "smoke", "--quiet", "--out", str(tmp_path)]) == 0
    assert cli.main(["cache", "info"]) == 0
    assert "fig-6.4b" in capsys.readouterr().out
    assert cli.main(["cache", "clear", "fig-6.4b"]) == 0
    assert "removed 6 cached cells of fig-6.4b" in capsys.readouterr().out


def test_dask_local_cluster_gives_the_same_table_and_survives_a_worker_death(tmp_path):
    distributed = pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    import protocols
    proto = protocols.get("fig-6.4b")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        plain = runner.run(proto, scale="smoke", out_dir=tmp_path / "a", progress=False)
        on_dask = runner.run(proto, scale="smoke", out_dir=tmp_path / "b", progress=False,
                             scheduler=client)
        # a worker that dies mid-run: its tasks are rescheduled on the other
        victim = list(client.scheduler_info()["workers"])[0]
        killer = client.submit(_die_after, 1.5, workers=[victim], allow_other_workers=False,
                               pure=False)
        survived = runner.run(proto, scale="smoke", out_dir=tmp_path / "c", progress=False,
                              scheduler=client)
        # several protocols in one stream of tasks (`bodyschema run all --scheduler`)
        streamed = runner.run_many([runner.prepare(protocols.get(pid), scale="smoke",
                                                   out_dir=tmp_path / "d")
                                    for pid in ("fig-6.4b", "fig-6.3a")],
                                   progress=False, scheduler=client)
    drop = [c for c in TIMING_COLUMNS if c in plain.table]
    for res in (on_dask, survived, streamed[0]):
        pd.testing.assert_frame_equal(res.table.drop(columns=drop), plain.table.drop(columns=drop),
                                      check_exact=True)
    assert streamed[1].ok and (tmp_path / "d" / "fig-6.3a" / "results.csv").is_file()
    assert distributed and killer is not None


def _die_after(seconds):
    time.sleep(seconds)
    os._exit(1)


def test_an_impossible_design_matrix_is_refused_before_it_is_allocated(tmp_path):
    # LLMS on the 12 inputs of the inverse dynamics: 3^12 basis functions x 2,747 samples
    # is tens of GB; the learner's own estimate refuses it inside the limit, at once
    t0 = time.monotonic()
    code = cli.main(["run", "fig-6.9a", "--scale", "smoke", "--quiet", "--out", str(tmp_path),
                     "--learner", "kbm-llms", "--cell-memory", "4", "--set", "n_test=50"])
    assert code == 1 and time.monotonic() - t0 < 120
    t = pd.read_csv(tmp_path / "fig-6.9a" / "results.csv")
    assert set(t["status"]) == {"out-of-memory"}
    assert t["error"].str.contains("would allocate at least").all()


def test_cache_finds_project_sources_like_importlib_without_importing_them():
    # the cache key hashes the files the cell's code imports; the project's are located in the
    # repository (the same paths importlib's find_spec gives), without importing their packages
    code = (
        "import importlib.util, sys\n"
        "from pathlib import Path\n"
        "from suite import cache\n"
        "names = ['suite.plotting', 'protocols.illustrations.figures', 'suite.data.kinematics',\n"
        "         'learners.kbm.symmetry', 'robots', 'suite.plotting.no_such_module']\n"
        "mine = [cache._origin(n) for n in names]\n"
        "assert 'suite.plotting' not in sys.modules, 'located by importing'\n"
        "ref = []\n"
        "for n in names:\n"
        "    s = importlib.util.find_spec(n)\n"
        "    ref.append(Path(s.origin) if s and s.origin and s.origin.endswith('.py') else None)\n"
        "assert mine == ref, (mine, ref)\n"
        "assert mine[-1] is None and all(p is not None for p in mine[:-1])\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).parent.parent)


def test_a_workers_first_cell_gives_the_bits_of_any_later_one():
    """Every cell runs on one BLAS thread, the first of a fresh process too (scipy's OpenBLAS
    is loaded lazily; a limit set before it loads would not bind it)."""
    import subprocess
    import sys
    code = ("import sys, protocols; from suite.worker import run_cell; "
            "cells = protocols.get('fig-6.3a').cells('quick', overrides={'n_test': 50}, "
            "learners=['kbm-llms:solver=cholesky']); "
            "[run_cell(cells[i]) for i in map(int, sys.argv[1:-1])]; "
            "print(repr([r['mean'] for r in run_cell(cells[int(sys.argv[-1])])[1]]))")
    out = [subprocess.run([sys.executable, "-c", code, *order], capture_output=True, text=True,
                          check=True, cwd=Path(__file__).parent.parent).stdout
           for order in (["23"], ["5", "23"])]
    assert out[0] == out[1] and out[0].startswith("[")
