"""`bodyschema data check REC [--robot R]`: what the loader finds in a recording and its
problems, without running a cell (exit 0 usable, 2 otherwise); and fig-7.5 on a recording that
carries the IK's joint angles (qik1 ... qikN), refused naming them when it does not."""
import json
import re

import pandas as pd

import numpy as np
import pytest

import robots
from protocols.armar import recording
from protocols.armar.recording import Recording, write_recording
from protocols.armar.simulation import channel_stats
from suite.app import cli


def synthetic(robot=None, sizes=(700, 600, 800), noise_m=0.01, seed=0) -> Recording:
    """Trials of the given sizes at 30, 15 and 60 Hz at random angles of `robot` (default the
    chapter's ARMAR-IIIb); truth its FK, vision with noise, the FK off by (50, 10, -20) mm."""
    robot = robot or recording.checking_robot()
    lim = robot.joint_ranges
    rng = np.random.default_rng(seed)
    n = sum(sizes)
    Q = rng.uniform(lim[:, 0], lim[:, 1], (n, robot.n_dof))
    P = robot.fk(Q)
    trial = np.repeat([1, 2, 3], sizes)
    time = np.concatenate([np.arange(m) / hz for m, hz in zip(sizes, (30.0, 15.0, 60.0))])
    return Recording(trial, time, Q, P + rng.normal(0.0, noise_m, P.shape), P,
                     P + [0.05, 0.01, -0.02])


def numbers(line: str) -> list[float]:
    return [float(x.replace(",", "")) for x in re.findall(r"-?[\d,]*\.?\d+(?:e-?\d+)?", line)]


def test_a_usable_recording_prints_trials_rates_and_table_7_1s_statistics(tmp_path, capsys):
    rec = synthetic()
    path = write_recording(rec, tmp_path / "rec.csv")
    assert cli.main(["data", "check", str(path), "--n-learn", "500"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "2,100 samples, 3 trials, 7 DoF" in out
    rows = {int(numbers(l)[0]): numbers(l) for l in out.splitlines()
            if re.match(r"\s+[123]\s+\d", l)}
    for k, (m, hz) in {1: (700, 30), 2: (600, 15), 3: (800, 60)}.items():
        assert rows[k][1] == m and rows[k][-1] == pytest.approx(hz, rel=1e-3)
        assert rows[k][3] == pytest.approx((m - 1) / hz, abs=1e-3)
    loaded = recording.load_recording(path)
    for label, channel in (("vision", "vision"), ("FK", "fk")):
        line = next(l for l in out.splitlines() if l.startswith(label + " "))
        s = channel_stats(loaded, channel)
        want = [s["all"]["mean"], s["all"]["median"], s["all"]["max"],
                s["x"]["mean"], s["y"]["mean"], s["z"]["mean"]]
        assert numbers(line) == pytest.approx(want, abs=5e-4)
    # the FK's injected offset shows in its per-coordinate means (mm)
    fk = numbers(next(l for l in out.splitlines() if l.startswith("FK ")))
    assert fk[3:] == pytest.approx([50.0, 10.0, 20.0], abs=0.01)
    assert "fk columns of the file" in out and "usable" in out
    assert "fig-7.5: missing columns: qik1, qik2, qik3, qik4, qik5, qik6, qik7 (" in out


def test_a_broken_recording_exits_2_with_its_problems_and_what_was_found(tmp_path, capsys):
    rec = synthetic()
    path = write_recording(Recording(rec.trial, rec.time * 1000.0, np.degrees(rec.Q), rec.vision,
                                     rec.mocap, rec.fk), tmp_path / "bad.npz")
    assert cli.main(["data", "check", str(path), "--n-learn", "650"]) == 2
    out, err = capsys.readouterr()
    assert "looks like degrees" in err and "looks like milliseconds" in err
    assert "each trial needs more than n_learn = 650 rows" in err and "trial 2: 600 rows" in err
    assert "2,100 samples, 3 trials, 7 DoF" in out and "usable" not in out


def test_a_missing_or_garbage_file_exits_2_without_a_traceback(tmp_path, capsys):
    assert cli.main(["data", "check", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"\x80\x04garbage" * 10)
    assert cli.main(["data", "check", str(junk)]) == 2
    out, err = capsys.readouterr()
    assert "pickle, which is never loaded" in err and "Traceback" not in err
    assert "samples" not in out


def test_robot_by_name_or_mjcf_path_checks_against_that_robot(tmp_path, capsys):
    panda = robots.load("panda")
    path = write_recording(synthetic(panda), tmp_path / "panda.csv")
    # the default robot (ARMAR-IIIb) finds the Panda's angles outside its ranges
    assert cli.main(["data", "check", str(path), "--n-learn", "500"]) == 2
    assert "armar3_left_arm" in capsys.readouterr().err
    mjcf = robots.available()["panda"].path
    for robot in ("panda", str(mjcf)):
        assert cli.main(["data", "check", str(path), "--n-learn", "500", "--robot", robot]) == 0
        assert "usable" in capsys.readouterr().out
    assert cli.main(["data", "check", str(path), "--robot", "no-such-arm"]) == 2
    assert "unknown robot 'no-such-arm'" in capsys.readouterr().err


def with_ik(rec: Recording, path, shift_deg, noise_deg=0.2, drop=(), seed=1):
    """`rec` as NPZ with columns qik1 ... qik7 = q + shift_deg + Gaussian noise (deg), but those
    in `drop`."""
    write_recording(rec, path)
    with np.load(path) as npz:
        cols = dict(npz)
    rng = np.random.default_rng(seed)
    ik = rec.Q + np.radians(np.asarray(shift_deg, float) + rng.normal(0, noise_deg, rec.Q.shape))
    cols.update({f"qik{j + 1}": ik[:, j] for j in range(rec.Q.shape[1])
                 if f"qik{j + 1}" not in drop})
    np.savez(path, **cols)
    return path


def run_fig_7_5(path, out, *extra):
    return cli.main(["run", "fig-7.5", "--scale", "smoke", "--jobs", "1", "--out", str(out),
                     "--quiet", "--no-cache", "--data", str(path), *extra])


def test_fig_7_5_on_a_recording_reports_the_injected_joint_shift(tmp_path, capsys):
    shift = [0.0, 0.0, 0.0, 4.0, -2.5, 0.0, 0.0]
    path = with_ik(synthetic(), tmp_path / "rec.npz", shift)
    # the IK columns are optional columns of the format: the tables' check accepts them
    assert recording.check_recording(path, 500).extra_columns == ()
    # data check sees the columns and the shift
    assert cli.main(["data", "check", str(path), "--n-learn", "500"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.startswith("fig-7.5"))
    assert "qik1 ... qik7 present" in line
    assert numbers(line.partition("deg:")[2]) == pytest.approx(shift, abs=0.1)
    assert run_fig_7_5(path, tmp_path / "out") == 0
    table = pd.read_csv(tmp_path / "out" / "fig-7.5" / "results.csv")
    row = table.iloc[0]
    got = [row[f"shift_deg_{j}"] for j in range(1, 8)]
    assert got == pytest.approx(shift, abs=0.15)   # 30 frames of 0.2° noise: median within 0.15°
    assert (table["source"] == str(path.resolve())).all()
    # |IK - recorded| per joint: joint 4's mean is its shift
    j4 = table.set_index("split").loc["joint_4", "mean"]
    assert j4 == pytest.approx(4.0, abs=0.15)
    claims = (tmp_path / "out" / "fig-7.5" / "claims.json").read_text()
    assert '"elbow-shift-7deg"' in claims
    # the elbow shift of 4° is not the thesis's 7°: the claim is measured on the file, not the
    # surrogate (whose run reproduces it)
    verdicts = {c["id"]: c["reproduced"] for c in json.loads(claims)["claims"]}
    assert verdicts["elbow-shift-7deg"] is False


@pytest.mark.parametrize("drop", [tuple(f"qik{j}" for j in range(1, 8)), ("qik4", "qik7")])
def test_fig_7_5_on_a_recording_without_the_ik_columns_exits_2_naming_them(drop, tmp_path,
                                                                            capsys):
    path = with_ik(synthetic(), tmp_path / "rec.npz", [0.0] * 7, drop=drop)
    assert run_fig_7_5(path, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert f"missing columns: {', '.join(drop)};" in err and "qik1 ... qik7" in err
    assert not (tmp_path / "out").exists()


def test_fig_7_5_refuses_other_unknown_columns_unless_allowed(tmp_path, capsys):
    path = with_ik(synthetic(), tmp_path / "rec.npz", [0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0])
    with np.load(path) as npz:
        cols = dict(npz)
    np.savez(path, **cols, comment=np.zeros(len(cols["trial"])))
    assert run_fig_7_5(path, tmp_path / "out") == 2
    assert "unknown columns: comment" in capsys.readouterr().err
    assert run_fig_7_5(path, tmp_path / "out2", "--set", "allow_extra_columns=true") == 0
    table = pd.read_csv(tmp_path / "out2" / "fig-7.5" / "results.csv")
    assert table.iloc[0]["shift_deg_4"] == pytest.approx(3.0, abs=0.15)


def test_fig_7_5_on_an_overwritten_recording_is_a_new_experiment(tmp_path, capsys):
    path, out = tmp_path / "rec.npz", tmp_path / "out"
    args = ["run", "fig-7.5", "--scale", "smoke", "--jobs", "1", "--out", str(out), "--quiet",
            "--data", str(path)]

    def run():
        assert cli.main(args) == 0
        manifest = json.loads((out / "fig-7.5" / "manifest.json").read_text())
        shift = pd.read_csv(out / "fig-7.5" / "results.csv").iloc[0]["shift_deg_4"]
        return manifest["cached_cells"], shift

    with_ik(synthetic(), path, [0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0])
    cached, shift = run()
    assert cached == 0 and shift == pytest.approx(4.0, abs=0.15)
    with_ik(synthetic(), path, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])   # the same path
    cached, shift = run()
    assert cached == 0 and shift == pytest.approx(1.0, abs=0.15)
    assert run() == (1, shift)                                          # unchanged: cached
