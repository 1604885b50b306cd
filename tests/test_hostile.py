"""Hostile files and shared machines (issue 27): a cache that cannot run code, no shadowing of
modules by the working folder, whole output under concurrency, every flag checked before any
cell, limits that hold. One test (or a few) per row of the issue's table."""
import contextlib
import json
import os
import pickle
import struct
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import protocols
from suite import cache as cellcache
from suite.table import TIMING_COLUMNS

REPO = Path(__file__).resolve().parent.parent
SMOKE = ["fig-6.3a", "--scale", "smoke", "--jobs", "1", "--quiet"]


def cli(args, cache: Path, cwd=REPO, timeout=300, **env):
    """`python -m suite ARGS` in a process of its own: (exit code, stdout, stderr)."""
    environ = {**os.environ, "BODYSCHEMA_CACHE": str(cache), "PYTHONPATH": str(REPO), **env}
    p = subprocess.run([sys.executable, "-m", "suite", *args], cwd=cwd, env=environ,
                       capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def stats_of(folder: Path, pid="fig-6.3a") -> pd.DataFrame:
    t = pd.read_csv(folder / pid / "results.csv")
    return t.drop(columns=[c for c in TIMING_COLUMNS if c in t])


def entry_of(cache: Path, cell) -> Path:
    key = cellcache.cell_key(cell)
    return cache / "cells" / key[:2] / f"{key}.cell"


class Payload:
    """A pickle that, unpickled, creates a marker file (as the issue's os.system payload)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


# ---- row 1: code runs from the cache -------------------------------------------------------

def test_a_planted_pickle_entry_never_runs(tmp_path):
    cache, marker = tmp_path / "cache", tmp_path / "PWNED"
    cache.mkdir(mode=0o700)
    payload = pickle.dumps(Payload(marker))
    cells = protocols.get("fig-6.3a").cells("smoke")
    for i, cell in enumerate(cells):  # the key is predictable from the public code
        path = entry_of(cache, cell)
        path.parent.mkdir(parents=True, exist_ok=True)
        # a bare pickle, or one behind this format's magic and a made-up tag
        path.write_bytes(payload if i % 2 else cellcache.MAGIC + b"\0" * 32 + payload)
    # and in the old diskcache index, which this cache never opens
    import diskcache
    with diskcache.Cache(str(cache)) as old:
        for cell in cells:
            old.set(cellcache.cell_key(cell), Payload(marker))
    marker.unlink(missing_ok=True)   # diskcache's set does not run it; be sure
    code, out, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out")], cache)
    assert code == 0, err
    assert not marker.exists(), "the planted payload ran"
    assert "integrity tag does not match" in err and "computed again" in err
    manifest = json.loads((tmp_path / "out" / "fig-6.3a" / "manifest.json").read_text())
    assert manifest["cached_cells"] == 0
    # the planted entries were deleted and replaced by real ones
    code, out, err = cli(["cache", "info"], cache)
    assert code == 0 and f"{len(cells)} cells" in out and "old-format index cache.db" in out
    assert not marker.exists()
    code, out, _ = cli(["cache", "clear"], cache)
    assert code == 0 and not (cache / "cache.db").exists() and not (cache / "cells").exists()


def _edit_mean(path: Path, value: float) -> float:
    """Replace the first row's `mean` in the entry at `path`, keeping its old tag (an attacker
    without the key): the old value."""
    blob = path.read_bytes()
    mac_end = len(cellcache.MAGIC) + 32
    n_tag, n_head = struct.unpack("<QQ", blob[mac_end:mac_end + 16])
    start = mac_end + 16 + n_tag
    head, npz = blob[start:start + n_head], blob[start + n_head:]
    index, rows, artifacts = cellcache.unpack(head, npz)
    old, rows[0]["mean"] = rows[0]["mean"], value
    new_head, new_npz = cellcache.pack((index, rows, artifacts))
    path.write_bytes(blob[:mac_end] + struct.pack("<QQ", n_tag, len(new_head))
                     + blob[mac_end + 16:start] + new_head + new_npz)
    return old


def test_an_edited_number_in_an_entry_never_reaches_results(tmp_path):
    cache = tmp_path / "cache"
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "first")], cache)
    assert code == 0, err
    cells = protocols.get("fig-6.3a").cells("smoke")
    old = _edit_mean(entry_of(cache, cells[0]), 12345.678)
    assert old != 12345.678
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "second")], cache)
    assert code == 0, err
    assert "ignored and deleted" in err and "integrity tag does not match" in err
    text = (tmp_path / "second" / "fig-6.3a" / "results.csv").read_text()
    assert "12345.678" not in text
    pd.testing.assert_frame_equal(stats_of(tmp_path / "second"), stats_of(tmp_path / "first"),
                                  check_exact=True)
    manifest = json.loads((tmp_path / "second" / "fig-6.3a" / "manifest.json").read_text())
    assert manifest["cached_cells"] == len(cells) - 1      # the edited one was recomputed


def test_the_round_trip_of_an_entry_is_exact(tmp_path):
    import numpy as np

    value = (3, [{"mean": 0.1 + 0.2, "n": np.int64(7), "f": np.float32(1.5), "b": True,
                  "nan": float("nan"), "neg0": -0.0, "none": None, "big": 10 ** 30}],
             {"nets": [(40, np.arange(12.0).reshape(3, 4).T)], 5: {"s": np.array(["ab", "c"])}})
    back = cellcache.unpack(*cellcache.pack(value))
    assert back[0] == 3 and type(back[1][0]["n"]) is np.int64 and back[1][0]["n"] == 7
    row = back[1][0]
    assert row["mean"].hex() == (0.1 + 0.2).hex() and type(row["f"]) is np.float32
    assert row["b"] is True and np.isnan(row["nan"]) and str(row["neg0"]) == "-0.0"
    assert row["none"] is None and row["big"] == 10 ** 30
    n, net = back[2]["nets"][0]
    assert type(back[2]["nets"][0]) is tuple and n == 40
    assert net.tobytes() == np.arange(12.0).reshape(3, 4).T.tobytes()
    assert list(back[2][5]["s"]) == ["ab", "c"]
    with pytest.raises(TypeError):
        cellcache.pack({"x": np.array([object()])})      # never an object array
    with pytest.raises(TypeError):
        cellcache.pack({"x": {1, 2}})


def test_a_cache_folder_others_can_write_is_refused(tmp_path):
    cache = tmp_path / "shared"
    cache.mkdir()
    os.chmod(cache, 0o777)
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out")], cache)
    assert code == 2 and "writable by group and others" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
    os.chmod(cache, 0o755)
    (cache / "key").write_bytes(os.urandom(32))
    os.chmod(cache / "key", 0o644)
    code, _, err = cli(["cache", "info"], cache)
    assert code == 2 and "cache key" in err and "only you can read" in err
    code, out, err = cli(["cache", "clear"], cache)      # clearing works, and drops that key
    assert code == 0 and not (cache / "key").exists(), err
    if os.getuid() == 0:   # a folder of another user (root can make one)
        other = tmp_path / "theirs"
        other.mkdir(mode=0o755)
        os.chown(other, 12345, 12345)
        code, _, err = cli(["cache", "info"], other)
        assert code == 2 and "owned by uid 12345" in err


# ---- row 2: the current folder first on the import path ------------------------------------

SHADOWS = ("concurrent", "json", "diskcache", "multiprocessing", "numpy")


def test_modules_of_the_working_folder_shadow_nothing_but_plugins_load(tmp_path):
    folder = tmp_path / "work"
    folder.mkdir()
    for name in SHADOWS:   # each leaves a marker and breaks the import if it is ever imported
        (folder / f"{name}.py").write_text(
            f"open({str(tmp_path / ('IMPORTED-' + name))!r}, 'w').close()\n"
            f"raise SystemExit('shadowing {name}.py was imported')\n")
    (folder / "myplugin.py").write_text(
        "import numpy as np\n"
        "from sklearn.base import BaseEstimator, RegressorMixin\n\n"
        "class Mean(RegressorMixin, BaseEstimator):\n"
        "    def fit(self, X, y):\n"
        "        self.mean_ = np.mean(np.asarray(y, float), axis=0)\n"
        "        return self\n\n"
        "    def predict(self, X):\n"
        "        return np.tile(self.mean_, (len(X), 1))\n")
    code, out, err = cli(["cache", "info"], tmp_path / "cache", cwd=folder)
    assert code == 0, err
    code, out, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--jobs", "2",
                          "--learner", "myplugin:Mean"], tmp_path / "cache", cwd=folder)
    assert code == 0, err
    assert not list(tmp_path.glob("IMPORTED-*")), list(tmp_path.glob("IMPORTED-*"))
    table = pd.read_csv(tmp_path / "out" / "fig-6.3a" / "results.csv")
    assert set(table["learner"]) == {"myplugin:Mean"} and set(table["status"]) == {"ok"}


# ---- row 3: output not whole under concurrency ---------------------------------------------

EXPECTED = {"results.csv", "claims.json", "summary.md", "manifest.json", "figure.png",
            "figure.pdf", "recording.rrd"}


def _start(args, cache: Path, **kw):
    env = {**os.environ, "BODYSCHEMA_CACHE": str(cache), "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-m", "suite", *args], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_two_runs_into_one_folder_each_publish_a_whole_set(tmp_path):
    out = tmp_path / "D"
    runs = [_start(["run", *SMOKE, "--out", str(out)], tmp_path / f"cache{i}") for i in range(2)]
    seen, incomplete = 0, []
    while any(p.poll() is None for p in runs):   # poll the published folder meanwhile
        folder = out / "fig-6.3a"
        try:
            names = {f.name for f in folder.iterdir()}
        except FileNotFoundError:
            names = None
        if names is not None:
            seen += 1
            if not EXPECTED <= names:
                incomplete.append(sorted(names))
        time.sleep(0.01)
    results = [(p.returncode, *p.communicate()) for p in runs]
    assert [r[0] for r in results] == [0, 0], results
    assert not incomplete, incomplete[:3]
    assert "Traceback" not in results[0][2] + results[1][2]
    # the second waited for the first, and said so
    assert any("is being written by pid" in r[2] for r in results), results
    assert EXPECTED <= {f.name for f in (out / "fig-6.3a").iterdir()}
    assert not [f.name for f in out.iterdir() if f.name.startswith(".")]   # no lock, no staging


def test_a_held_folder_is_refused_after_wait_and_a_dead_holder_is_taken_over(tmp_path):
    from suite import locks

    out = tmp_path / "D"
    with locks.output_lock(out):   # held by this (live) process
        code, _, err = cli(["run", *SMOKE, "--out", str(out), "--wait", "1"], tmp_path / "c")
    assert code == 2 and f"pid {os.getpid()}" in err and "gave up after 1 s" in err
    assert not (out / "fig-6.3a").exists()
    # a lock file left by a process that died (its flock went with it) is taken over
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    out.mkdir(exist_ok=True)
    (out / locks.NAME).write_text(f"{dead}\nbodyschema run fig-6.3a\n")
    stale = out / f".staging-fig-6.3a-p{dead}-abc"   # and its staging folder is cleaned up
    stale.mkdir()
    live = out / f".staging-fig-6.3a-p{os.getpid()}-abc"   # a live run's is kept
    live.mkdir()
    code, _, err = cli(["run", *SMOKE, "--out", str(out), "--wait", "5"], tmp_path / "c")
    assert code == 0, err
    assert not stale.exists() and live.exists()
    assert (out / "fig-6.3a" / "results.csv").is_file()


# ---- rows 4-6: every flag and value checked before any cell --------------------------------

def run_inproc(*argv):
    from suite.app import cli as app
    return app.main(["run", *argv, "--scale", "smoke", "--quiet", "--no-cache"])


@pytest.mark.parametrize("flag,match", [
    (["--set", "nosuchkey=3"], "has no parameter 'nosuchkey'"),
    (["--set", "n_test=abc"], 'n_test="abc" must be a positive integer'),
    (["--set", "n_test=-5"], "n_test=-5 must be a positive integer"),
    (["--set", "noise_deg=Infinity"], "noise_deg=Infinity must be a finite number >= 0"),
    (["--set", "noise_deg=-1"], "noise_deg=-1 must be a finite number >= 0"),
    (["--set", "robot=nosuch"], "must be a robot of `bodyschema robots`"),
    (["--set", "robot=3"], "must be a robot"),
    (["--set", "n_train=-100"], "n_train=-100 must be a positive integer"),
    (["--set", "n_train=1.5"], "n_train=1.5 must be a positive integer"),
    (["--set", 'splits=["nosuch"]'], "splits from extra, intra (not 'nosuch')"),
    (["--set", "delta_deg=NaN"], "delta_deg=NaN must be a finite number > 0"),
    (["--cell-timeout", "nan"], "--cell-timeout must be a finite number of seconds > 0"),
    (["--cell-timeout", "inf"], "--cell-timeout must be a finite"),
    (["--cell-memory", "nan"], "--cell-memory must be a finite number of GB > 0"),
    (["--cell-memory", "inf"], "--cell-memory must be a finite"),
    (["--cell-memory", "0.01"], "less than a worker needs"),
    (["--wait", "nan"], "--wait must be a finite number"),
    (["--scheduler", "foo"], "not a scheduler; give 'local'"),
    (["--scheduler", "tcp://host:99999"], "not a scheduler"),
])
def test_bad_flags_and_values_exit_2_before_any_cell(flag, match, tmp_path, capsys,
                                                      monkeypatch):
    from suite import pool
    monkeypatch.setattr(pool, "run", lambda *a, **k: pytest.fail("a cell ran"))
    assert run_inproc("fig-6.3a", "--out", str(tmp_path / "out"), *flag) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()


def test_every_protocols_own_values_pass_the_declared_types():
    from suite import params
    for pid, proto in protocols.available().items():
        for sc in proto.scales.values():
            names = {*proto.fixed, *sc.fixed, *sc.grid, *(k for v in sc.variants for k in v)}
            for name in names - {"learner"}:
                for value in params.declared_values(proto, name):
                    params.check(proto, {name: value})   # raises if a rule is too strict


def test_an_unreachable_scheduler_is_refused_within_10_s(tmp_path):
    pytest.importorskip("distributed")
    t0 = time.monotonic()
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--scheduler",
                        "tcp://127.0.0.1:1"], tmp_path / "cache")
    took = time.monotonic() - t0
    assert code == 2 and "no Dask scheduler answered" in err and "Traceback" not in err, err
    assert took < 10.0, took
    assert not (tmp_path / "out" / "fig-6.3a").exists()


# ---- row 7: the timeout clock starts when the cell starts ----------------------------------

def test_worker_start_up_is_not_charged_to_the_next_cell(tmp_path):
    # the first cell (300 samples) hangs and times out; its replacement worker's start-up
    # (importing numpy, MuJoCo, scikit-learn) must not count against the next cells
    spec = "tests.hostile_plugins:Sleepy:at=300,long_s=60.0,short_s=1.5"
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--no-cache",
                        "--cell-timeout", "2.5", "--learner", spec], tmp_path / "cache")
    table = pd.read_csv(tmp_path / "out" / "fig-6.3a" / "results.csv")
    status = dict(zip(table["n_train"], table["status"]))
    assert status == {300: "timeout", 729: "ok", 2187: "ok"}, (status, err)
    assert code == 1


# ---- row 10: plug-in side effects ----------------------------------------------------------

def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def test_a_timed_out_cells_child_processes_are_killed(tmp_path):
    pidfile = tmp_path / "pids"
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--no-cache",
                        "--cell-timeout", "3", "--learner", "tests.hostile_plugins:Spawner"],
                       tmp_path / "cache", HOSTILE_PIDFILE=str(pidfile))
    pids = [int(p) for p in pidfile.read_text().split()]
    assert len(pids) == 3 and code == 1, err
    time.sleep(0.5)
    assert not [p for p in pids if _alive(p)], "a plug-in's child outlived its cell's timeout"


@pytest.mark.parametrize("spec,shape", [("tests.hostile_plugins:Transposed", "(3, 100)"),
                                        ("tests.hostile_plugins:Flat", "(300,)")])
def test_predictions_of_another_shape_are_an_invalid_cell(spec, shape):
    from suite.worker import run_cell
    cell = protocols.get("fig-6.3a").cells("smoke", learners=[spec])[0]
    _, rows, _ = run_cell(cell)
    assert {r["status"] for r in rows} == {"invalid"}
    assert all(f"predictions of shape {shape}; expected (100, 3)" in r["error"] for r in rows)
    assert all(r["mean"] != r["mean"] for r in rows)       # no statistics of reshaped numbers


# ---- row 8: cache commands that always work ------------------------------------------------

def test_cache_info_reports_damage_and_clear_removes_whatever_is_there(tmp_path):
    cache = tmp_path / "cache"
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out")], cache)
    assert code == 0, err
    entries = sorted((cache / "cells").glob("*/*.cell"))
    entries[0].write_bytes(b"garbage")                       # a damaged entry
    (cache / "cache.db").write_bytes(b"not an sqlite file")  # a damaged old-format index
    (cache / "ab").mkdir()
    (cache / "ab" / "cd.val").write_bytes(b"x" * 1000)      # its orphaned value files
    code, out, err = cli(["cache", "info"], cache)
    assert code == 0 and "Traceback" not in err, err
    assert f"{len(entries) - 1} cells" in out and "damaged: 1 entries" in out
    assert "old-format index cache.db" in out
    code, out, err = cli(["cache", "clear"], cache)
    assert code == 0 and "Traceback" not in err, err
    assert sorted(p.name for p in cache.iterdir()) == ["key"]
    code, out, _ = cli(["cache", "info"], cache)
    assert code == 0 and "0 cells" in out and "damaged" not in out


def test_a_read_only_cache_folder_is_refused_with_the_reason(tmp_path):
    if os.getuid() == 0:
        pytest.skip("root writes into read-only folders")
    cache = tmp_path / "ro"
    cache.mkdir(mode=0o500)
    code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out")], cache)
    assert code == 2 and "is not writable" in err and "Traceback" not in err


# ---- row 9: tracebacks instead of rc 2 -----------------------------------------------------

def test_a_plugin_raising_in_init_exits_2(tmp_path, capsys):
    assert run_inproc("fig-6.3a", "--out", str(tmp_path / "out"),
                      "--learner", "tests.hostile_plugins:RaisesInInit") == 2
    err = capsys.readouterr().err
    assert "cannot be created: RuntimeError: this plug-in cannot be built" in err
    assert not (tmp_path / "out").exists()


def test_a_dangling_symlink_out_exits_2_before_any_cell(tmp_path, capsys, monkeypatch):
    from suite import pool
    monkeypatch.setattr(pool, "run", lambda *a, **k: pytest.fail("a cell ran"))
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere" / "x")
    assert run_inproc("fig-6.3a", "--out", str(link)) == 2
    assert "is a broken symbolic link" in capsys.readouterr().err
    assert run_inproc("fig-6.3a", "--out", str(link / "deeper")) == 2


@pytest.mark.parametrize("text,match", [("[1, 2, 3]", "not an object with a list 'claims'"),
                                        ("{}", "not an object with a list 'claims'"),
                                        ('{"claims": [{"id": "a", "learner": "x", '
                                         '"criterion": "c"}]}', "has no 'reproduced'"),
                                        ('{"claims": [7]}', "claim 0 is not an object")])
def test_a_claims_file_of_the_wrong_shape_exits_2(text, match, tmp_path, capsys):
    from suite.app import cli as app
    (tmp_path / "fig-6.3a").mkdir()
    (tmp_path / "fig-6.3a" / "claims.json").write_text(text)
    assert app.main(["report", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished")
    code, _, err = cli(["run", *SMOKE, "--out", str(out), "--no-cache"], out / "cache")
    assert code == 0, err
    return out


@pytest.mark.parametrize("text,match", [("[1, 2, 3]", "a JSON object was expected"),
                                        ("{}", "missing or of the wrong type"),
                                        ('{"scale": 3}', "scale")])
def test_a_manifest_of_the_wrong_shape_exits_2(text, match, finished, tmp_path, capsys):
    import shutil

    from suite.app import cli as app
    out = tmp_path / "run"
    shutil.copytree(finished / "fig-6.3a", out / "fig-6.3a")
    (out / "fig-6.3a" / "manifest.json").write_text(text)
    assert app.main(["plot", "fig-6.3a", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["fifo", "zero"])
def test_a_fifo_or_a_device_as_data_exits_2(kind, tmp_path, capsys):
    if kind == "fifo":
        path = tmp_path / "pipe"
        os.mkfifo(path)
    else:
        path = Path("/dev/zero")
    assert run_inproc("table-7.2", "--out", str(tmp_path / "out"), "--data", str(path)) == 2
    err = capsys.readouterr().err
    assert ("a FIFO (named pipe)" if kind == "fifo" else "is a device") in err


# ---- row 6: Dask: the cell limits hold on a cluster too ------------------------------------

def test_cell_limits_hold_on_a_dask_cluster(tmp_path):
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    from suite import runner
    proto = protocols.get("fig-6.3a")
    hang = "tests.hostile_plugins:Sleepy:at=300,long_s=600.0,short_s=0.1"
    hungry = "tests.plugins:HungryLearner:gb=3,limit=1000"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        t0 = time.monotonic()
        res = runner.run(proto, scale="smoke", out_dir=tmp_path / "a", progress=False,
                         learners=[hang, hungry], cell_timeout_s=4, cell_memory_gb=2,
                         scheduler=client)
        took = time.monotonic() - t0
        # the one worker is free again: a next run on the cluster does not hang
        again = runner.run(proto, scale="smoke", out_dir=tmp_path / "b", progress=False,
                           learners=["kbm-llms"], scheduler=client)
    status = {(r["learner"], r["n_train"]): r["status"] for r in res.table.to_dict("records")}
    assert status[(hang, 300)] == "timeout" and status[(hang, 729)] == "ok", status
    assert status[(hungry, 2187)] == "out-of-memory" and status[(hungry, 300)] == "ok", status
    assert took < 120 and again.ok


def test_something_else_listening_is_not_taken_for_a_scheduler(tmp_path):
    pytest.importorskip("distributed")
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def garbage():
        with contextlib.suppress(OSError):
            while True:
                conn, _ = server.accept()
                conn.sendall(b"\xff" * 64)
                conn.close()

    threading.Thread(target=garbage, daemon=True).start()
    try:
        code, _, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--scheduler",
                            f"tcp://127.0.0.1:{server.getsockname()[1]}"], tmp_path / "cache")
    finally:
        server.close()
    assert code == 2 and "--scheduler" in err and "Traceback" not in err, err


def test_a_plugin_printing_forever_costs_a_bounded_log(tmp_path):
    code, out, err = cli(["run", *SMOKE, "--out", str(tmp_path / "out"), "--no-cache",
                          "--learner", "tests.hostile_plugins:Chatty:seconds=2.0"],
                         tmp_path / "cache")
    assert code == 0, err[-2000:]
    assert len(out) + len(err) < 3 * (4096 + 500), len(out) + len(err)   # 3 cells, a tail each
    assert err.count("bodyschema: output of tests.hostile_plugins:Chatty") == 3
    assert "last words" in err
    logs = list(Path("/tmp").glob("bodyschema-logs-*/worker-*.log"))
    assert all(p.stat().st_size <= 64 * 2**20 for p in logs)
