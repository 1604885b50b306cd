"""A recording handed in with `--data`: keyed by its contents (an overwritten file is a new
experiment), read as untrusted input (hostile and broken files refused before any cell, exit 2,
nothing written, never unpickled), and checked for units that do not fit the robot it is checked
with (degrees, millimetres, milliseconds, unknown columns)."""
import ast
import dataclasses
import hashlib
import json
import os
import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import protocols
import robots
from protocols.armar import data, recording, simulation
from protocols.armar.recording import Recording, RecordingError, check_recording, write_recording
from suite import cache, io, runner
from suite.app import cli

REPO = Path(__file__).resolve().parent.parent


def synthetic(robot=None, n: int = 500, noise_m: float = 0.01, seed: int = 0,
              rate_hz: float = 30.0) -> Recording:
    """Three trials of n samples of `robot` (default the chapter's ARMAR-IIIb) at random angles
    in its joint ranges: the ground truth its FK, vision with Gaussian noise of noise_m per
    coordinate, the inbuilt FK off by (50, 10, -20) mm."""
    robot = robot or recording.checking_robot()
    lim = robot.joint_ranges
    rng = np.random.default_rng(seed)
    Q = rng.uniform(lim[:, 0], lim[:, 1], (3 * n, robot.n_dof))
    P = robot.fk(Q)
    return Recording(np.repeat([1, 2, 3], n), np.tile(np.arange(n) / rate_hz, 3), Q,
                     P + rng.normal(0.0, noise_m, P.shape), P, P + [0.05, 0.01, -0.02])


def _run(pid, out, *extra):
    return cli.main(["run", pid, "--scale", "smoke", "--quiet", "--out", str(out), *extra])


def _manifest(out, pid):
    return json.loads((Path(out) / pid / "manifest.json").read_text())


def _tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


# ---------------------------------------------------------------------------- content keys

def test_an_overwritten_recording_is_a_new_experiment(tmp_path):
    # Table 7.1 reads every sample (more than n_learn = 5,000 per trial)
    path = tmp_path / "arm.csv"
    write_recording(synthetic(n=5100, noise_m=0.01, seed=1), path)
    stamp = os.stat(path)
    out = tmp_path / "out"
    assert _run("table-7.1", out, "--data", str(path)) == 0
    assert _manifest(out, "table-7.1")["cached_cells"] == 0
    first = pd.read_csv(out / "table-7.1" / "results.csv")

    # the same path, the same time stamps, other contents (three times the vision noise)
    new = synthetic(n=5100, noise_m=0.03, seed=2)
    write_recording(new, path)
    os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
    assert os.stat(path).st_mtime_ns == stamp.st_mtime_ns
    assert _run("table-7.1", out, "--data", str(path)) == 0
    manifest = _manifest(out, "table-7.1")
    assert manifest["cached_cells"] == 0 and manifest["cells"] > 0
    second = pd.read_csv(out / "table-7.1" / "results.csv")
    vision = (second["learner"].str.endswith("channel=vision")) & (second["split"] == "all")
    cap = protocols.get("table-7.1").params_at("smoke").get("max_eval")  # smoke: a thinned split
    idx = data.split_index(new, "all", None, cap=cap)
    expected = np.linalg.norm(new.vision[idx] - new.mocap[idx], axis=1).mean() * 1000.0
    assert second.loc[vision, "mean"].item() == pytest.approx(expected, rel=1e-9)
    old = first.loc[(first["learner"].str.endswith("channel=vision")) & (first["split"] == "all"),
                    "mean"].item()
    assert abs(second.loc[vision, "mean"].item() - old) > 10.0  # ~16 mm before, ~48 mm now

    # unchanged contents: every cell from the cache (so the zero above is the key's doing)
    assert _run("table-7.1", out, "--data", str(path)) == 0
    assert _manifest(out, "table-7.1")["cached_cells"] == manifest["cells"]


def test_a_file_is_hashed_once_per_run_into_every_cell_that_reads_it(tmp_path, monkeypatch):
    path = tmp_path / "arm.npz"
    write_recording(synthetic(), path)
    calls = []
    digest = io.file_digest
    monkeypatch.setattr(io, "file_digest", lambda *a, **k: calls.append(a) or digest(*a, **k))
    plan = runner.prepare(protocols.get("table-7.2"), "smoke", tmp_path / "out",
                          overrides={"data_path": str(path)})
    assert len(plan.cells) > 1 and len(calls) == 1
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    assert {c.files for c in plan.cells} == {(("data_path", sha),)}
    assert {c.file_digest("data_path") for c in plan.cells} == {sha}
    # the key follows the digest; a cell without files keeps the recipe it had before
    cell = plan.cells[0]
    other = dataclasses.replace(cell, files=(("data_path", "0" * 64),))
    assert cache.cell_key(cell) != cache.cell_key(other)
    bare = dataclasses.replace(cell, files=())
    modules = tuple(sorted({bare.data.partition(":")[0], *cache._learner_modules(bare.learner)}))
    parts = [cache.FORMAT, bare.stream or bare.protocol, bare.data, bare.schedule, bare.learner,
             repr(bare.params), bare.repetition, bare.seed, bare.record,
             cache.code_fingerprint(modules)]
    assert cache.cell_key(bare) == hashlib.sha256(repr(parts).encode()).hexdigest()
    # a protocol whose data function reads no file: no digest, its cells as before
    assert all(c.files == () for c in runner.prepare(protocols.get("fig-6.3a"), "smoke",
                                                     tmp_path / "out").cells)


def test_the_memo_reads_the_contents_not_the_time_stamp(tmp_path):
    path = tmp_path / "arm.csv"
    write_recording(synthetic(seed=1), path)
    stamp = os.stat(path)
    a = check_recording(path, 100)
    write_recording(synthetic(seed=2), path)
    os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
    b = check_recording(path, 100)
    assert not np.array_equal(a.Q, b.Q) and a.key != b.key
    assert np.array_equal(b.Q, synthetic(seed=2).Q)
    # a cell keyed by the old contents refuses the new ones instead of computing on them
    with pytest.raises(RecordingError, match="changed since the run was prepared"):
        check_recording(path, 100, digest=hashlib.sha256(b"old").hexdigest())


# ---------------------------------------------------------------------------- hostile files

class _Trap:
    """Unpickling it creates the file `marker`: proof that a file was unpickled."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return open, (str(self.marker), "w")


def _header():
    return ",".join(["trial", "time", *(f"q{j}" for j in range(1, 8)),
                     *(f"{c}_{a}" for c in ("vision", "mocap") for a in "xyz")])


def _row(k, t):
    return ",".join([str(k), str(t), *["0.1"] * 7, *["0.3"] * 6])


def _make(kind, path: Path, marker: Path) -> Path:
    if kind == "garbage.npz":
        path.write_bytes(bytes(range(7, 250)) * 4)
    elif kind == "truncated.npz":
        write_recording(synthetic(n=50), path)
        path.write_bytes(path.read_bytes()[:400])
    elif kind == "object-array.npz":
        with open(path, "wb") as fh:
            np.savez(fh, trial=np.array([_Trap(marker)], dtype=object))
    elif kind == "pickle.npz":
        path.write_bytes(pickle.dumps({"trial": _Trap(marker)}))
    elif kind == "folder":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "dangling-link":
        path.symlink_to(path.parent / "gone.csv")
    elif kind in ("empty.csv", "empty.npz"):
        path.write_bytes(b"")
    elif kind == "ragged.csv":
        path.write_text(f"{_header()}\n{_row(1, 0)}\n{_row(1, 1)},7\n")
    elif kind == "short-row.csv":
        path.write_text(f"{_header()}\n{_row(1, 0)}\n{_row(1, 1).rsplit(',', 2)[0]}\n")
    elif kind == "non-numeric.csv":
        path.write_text(f"{_header()}\n{_row(1, 0)}\n{_row(1, 1).replace(',0.1,', ',zero,', 1)}\n")
    elif kind == "binary.csv":
        path.write_bytes(bytes(range(128, 256)) * 8)
    return path


HOSTILE = [
    ("garbage.npz", "not a NumPy .npz archive"),
    ("truncated.npz", "not a NumPy .npz archive"),
    ("object-array.npz", "array 'trial' holds Python objects (pickled data is never loaded)"),
    ("pickle.npz", "it is a Python pickle, which is never loaded"),
    ("folder", "is a folder, not a file"),
    ("fifo", "is a FIFO (named pipe), not a regular file"),
    ("dangling-link", "a broken symbolic link"),
    ("empty.csv", "the file is empty"),
    ("empty.npz", "the file is empty"),
    ("ragged.csv", "cannot read it as CSV: Expected 15 fields in line 3, saw 16"),
    ("short-row.csv", "1 rows with NaN or inf values or missing fields (data rows 2)"),
    ("non-numeric.csv", "column q1: data row 2 reads 'zero', not a number"),
    ("binary.csv", "not a text CSV file"),
]


@pytest.mark.parametrize("kind, message", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_and_broken_files_exit_2_before_any_cell(kind, message, tmp_path, capsys):
    marker = tmp_path / "unpickled"
    path = _make(kind, tmp_path / kind.replace("-", "_"), marker)
    out = tmp_path / "out"
    assert _run("table-7.1", out, "--data", str(path)) == 2
    err = capsys.readouterr().err
    assert message in err and path.name in err, err
    assert "Traceback" not in err
    assert not out.exists()
    assert not marker.exists()  # nothing was unpickled
    with pytest.raises(RecordingError, match="recording .*" + path.name):
        check_recording(path)
    assert not marker.exists()


def test_a_broken_file_leaves_an_earlier_run_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "table-7.1").mkdir(parents=True)
    (out / "table-7.1" / "results.csv").write_text("earlier results\n")
    before = _tree(out)
    path = _make("ragged.csv", tmp_path / "ragged.csv", tmp_path / "unpickled")
    assert _run("table-7.1", out, "--data", str(path)) == 2
    assert "Expected 15 fields" in capsys.readouterr().err
    assert _tree(out) == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads a file whatever its permissions")
def test_an_unreadable_file_is_named(tmp_path, capsys):
    path = tmp_path / "locked.csv"
    write_recording(synthetic(n=50), path)
    path.chmod(0)
    assert _run("table-7.1", tmp_path / "out", "--data", str(path)) == 2
    assert "locked.csv: cannot be opened: Permission denied" in capsys.readouterr().err


def test_the_cli_names_a_broken_link_given_as_data(tmp_path, capsys):
    link = tmp_path / "rec.csv"
    link.symlink_to(tmp_path / "elsewhere.csv")
    assert _run("table-7.1", tmp_path / "out", "--data", str(link)) == 2
    err = capsys.readouterr().err
    assert "rec.csv: a broken symbolic link (to" in err and "elsewhere.csv" in err


def test_numpy_loads_nothing_with_pickle_anywhere():
    # every np.load of the project's code says allow_pickle=False (numpy's default may change;
    # a user's file or a copied cache entry must never be unpickled)
    calls = []
    for pkg in ("suite", "protocols", "learners", "robots"):
        for path in (REPO / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                        and node.func.attr == "load" and getattr(node.func.value, "id", "")
                        in ("np", "numpy")):
                    kw = {k.arg: k.value for k in node.keywords}
                    safe = isinstance(kw.get("allow_pickle"), ast.Constant) and \
                        kw["allow_pickle"].value is False
                    calls.append((f"{path.relative_to(REPO)}:{node.lineno}", safe))
    assert calls, "no np.load found: the scan is broken"
    assert [c for c, safe in calls if not safe] == []


# ---------------------------------------------------------------------------- units

def _written(tmp_path, rec, name="rec.csv", **extra_columns) -> Path:
    path = write_recording(rec, tmp_path / name)
    if extra_columns:
        df = pd.read_csv(path)
        pd.concat([df, pd.DataFrame(extra_columns)], axis=1).to_csv(path, index=False)
    return path


def test_the_surrogates_own_recording_passes_every_check():
    rec = simulation.simulated(0)
    robot = recording.checking_robot()
    assert recording.plausibility(dataclasses.replace(rec, fk_recorded=True), robot) == []
    # and it is not far from the limits it would fail: positions within the reach's margin,
    # time steps between 1/30 s and 1/4 s
    base, reach = recording.reach(robot)
    assert np.linalg.norm(rec.vision - base, axis=1).max() < reach * recording.REACH_FACTOR


def test_angles_in_degrees_are_refused(tmp_path):
    rec = synthetic()
    path = _written(tmp_path, dataclasses.replace(rec, Q=np.degrees(rec.Q)))
    with pytest.raises(RecordingError) as err:
        check_recording(path, 100)
    text = str(err.value)
    assert "7 problems" in text and text.count("looks like degrees; give the angles in "
                                                "radians") == 7
    assert "q4 (joint elbow of armar3_left_arm, range [-2.15, 0.96] rad)" in text
    # within the margin an encoder may read beyond the model's limits (an offset): accepted
    lim = recording.checking_robot().joint_ranges
    near = np.clip(rec.Q, lim[:, 0], lim[:, 1]) + 0.9 * recording.ANGLE_MARGIN_RAD
    check_recording(_written(tmp_path, dataclasses.replace(rec, Q=near), "near.csv"), 100)


def test_positions_in_millimetres_are_refused(tmp_path):
    rec = synthetic()
    mm = dataclasses.replace(rec, vision=rec.vision * 1000, mocap=rec.mocap * 1000,
                             fk=rec.fk * 1000)
    with pytest.raises(RecordingError) as err:
        check_recording(_written(tmp_path, mm), 100)
    text = str(err.value)
    for channel in ("vision", "mocap", "fk"):
        assert f"{channel}_x/y/z: 1,500 of 1,500 positions farther than 1.02 m from the base " \
               "of armar3_left_arm (its first joint; the arm reaches 0.616 m)" in text
    assert text.count("looks like millimetres; give positions in metres") == 3
    # a frame that is not the robot's (the motion capture's room, 2.4 m away)
    room = dataclasses.replace(rec, mocap=rec.mocap + [2.1, -0.4, 1.05])
    with pytest.raises(RecordingError, match=r"mocap_x/y/z: .* in metres, in the robot's base "
                                             "frame"):
        check_recording(_written(tmp_path, room, "room.csv"), 100)
    # a few vision outliers out of reach are measurements, not a unit
    wild = rec.vision.copy()
    wild[::200] += 3.0
    check_recording(_written(tmp_path, dataclasses.replace(rec, vision=wild), "wild.csv"), 100)


def test_time_in_milliseconds_is_refused(tmp_path):
    rec = synthetic()
    with pytest.raises(RecordingError) as err:
        check_recording(_written(tmp_path, dataclasses.replace(rec, time=rec.time * 1000)), 100)
    assert str(err.value).count("median step 33.33 > 1 s (slower than one sample a second): "
                                "looks like milliseconds; give time in seconds") == 3
    with pytest.raises(RecordingError, match="trial 1: median step 0.0005556 < 0.001 s"):
        check_recording(_written(tmp_path, dataclasses.replace(rec, time=rec.time / 60),
                                 "minutes.csv"), 100)
    # the surrogate's slowest trial samples at 4 Hz
    check_recording(_written(tmp_path, synthetic(rate_hz=4.0), "slow.csv"), 100)


def test_unknown_columns_are_refused_unless_allowed(tmp_path):
    path = _written(tmp_path, synthetic(), temperature=np.zeros(1500),
                    **{"Unnamed: 0": np.arange(1500)})
    with pytest.raises(RecordingError, match=r"unknown columns: temperature, Unnamed: 0 .*"
                                             "--set allow_extra_columns=true"):
        check_recording(path, 100)
    rec = check_recording(path, 100, allow_extra=True)
    assert rec.extra_columns == ("temperature", "Unnamed: 0")
    assert recording.allow_extra_columns({"allow_extra_columns": True}) is True
    assert recording.allow_extra_columns({}) is False
    with pytest.raises(recording.UsageError, match="allow_extra_columns must be true or false, "
                                                   "got 'yes'"):
        recording.allow_extra_columns({"allow_extra_columns": "yes"})


def test_the_checks_are_those_of_the_robot_given(tmp_path):
    # a Panda's recording fits the Panda and not ARMAR-IIIb (its joints reach farther)
    panda = robots.load("panda")
    path = _written(tmp_path, synthetic(panda))
    check_recording(path, 100, robot=panda)
    with pytest.raises(RecordingError, match=r"q1 \(joint .* of armar3_left_arm"):
        check_recording(path, 100)
    # another joint count than the robot's is named with the robot's own
    with pytest.raises(RecordingError, match="wrong joint count: 7 joint columns .* has 6"):
        check_recording(path, 100, robot=robots.load("ur5e"))


def test_units_and_extra_columns_through_the_cli(tmp_path, capsys):
    rec = synthetic(n=5100)
    bad = _written(tmp_path, dataclasses.replace(rec, Q=np.degrees(rec.Q), time=rec.time * 1000),
                   "bad.csv", temperature=np.zeros(len(rec.trial)))
    out = tmp_path / "out"
    assert _run("table-7.1", out, "--data", str(bad)) == 2
    err = capsys.readouterr().err
    assert "bad.csv: 11 problems:" in err and "looks like degrees" in err
    assert "looks like milliseconds" in err and "unknown columns: temperature" in err
    assert not out.exists()
    extra = _written(tmp_path, rec, "extra.csv", temperature=np.zeros(len(rec.trial)))
    assert _run("table-7.1", out, "--data", str(extra)) == 2
    assert "--set allow_extra_columns=true" in capsys.readouterr().err
    assert _run("table-7.1", out, "--data", str(extra), "--set", "allow_extra_columns=yes") == 2
    assert "allow_extra_columns must be true or false, got 'yes'" in capsys.readouterr().err
    assert not out.exists()
    assert _run("table-7.1", out, "--data", str(extra), "--set", "allow_extra_columns=true") == 0
    table = pd.read_csv(out / "table-7.1" / "results.csv")
    assert (table["status"] == "ok").all() and len(table)
