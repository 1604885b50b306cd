"""Your own arm (issue 21): recordings of other arms of the repository's robots (Franka Panda,
7 joints; UR5e, 6 joints) with known encoder offsets and vision noise, run through the CLI with
`--data` and the nominal model `--set robot=NAME`: Table 7.1 reports the injected statistics, the
learned models beat the nominal FK on held-out data, and a file without fk columns needs a
nominal model named."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import robots
from protocols.armar import recording
from protocols.armar.recording import Recording, write_recording
from suite.app import cli

RATE_HZ = 20.0


def _postures(rng, lim, n):
    """n random postures in the inner half of the joint box (a sweep of the workspace)."""
    lo, hi = lim[:, 0], lim[:, 1]
    centre, half = (lo + hi) / 2, (hi - lo) / 4
    return rng.uniform(centre - half, centre + half, (n, len(lo)))


def own_arm(name, offsets_deg, noise_m, n=700, labels=(1, 2, 3), seed=0, with_fk=True):
    """A recording of robot `name` (or a Robot) whose encoders read the true angles minus `offsets_deg`:
    mocap the exact FK of the true angles, vision that plus Gaussian noise (std noise_m per
    coordinate), fk the nominal FK at the readings. Returns (Recording, injected noise norms)."""
    robot = robots.load(name) if isinstance(name, str) else name
    rng = np.random.default_rng(seed)
    Q = np.vstack([_postures(rng, robot.joint_ranges, n) for _ in labels])
    true = Q + np.radians(offsets_deg)
    mocap = robot.fk(true)
    noise = rng.normal(0.0, noise_m, mocap.shape)
    rec = Recording(np.repeat(labels, n), np.tile(np.arange(n) / RATE_HZ, len(labels)), Q,
                    mocap + noise, mocap, robot.fk(Q))
    return rec, np.linalg.norm(noise, axis=1)


def _write(rec, path, with_fk=True):
    write_recording(rec, path)
    if not with_fk:
        df = pd.read_csv(path)
        df.drop(columns=["fk_x", "fk_y", "fk_z"]).to_csv(path, index=False, float_format="%.17g")
    return path


def _run(pid, out, *extra):
    return cli.main(["run", pid, "--scale", "smoke", "--quiet", "--jobs", "1", "--out", str(out),
                     *extra])


def _rows(out, pid):
    return pd.read_csv(Path(out) / pid / "results.csv")


PANDA_OFFSETS = (0.0, 7.0, 0.0, -3.0, 0.0, 0.0, 0.0)
UR5E_OFFSETS = (2.0, -4.0, 3.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("name,offsets,with_fk", [("panda", PANDA_OFFSETS, True),
                                                  ("ur5e", UR5E_OFFSETS, False)])
def test_table_7_1_reports_the_injected_statistics(name, offsets, with_fk, tmp_path):
    rec, norms = own_arm(name, offsets, 0.01, seed=1)
    path = _write(rec, tmp_path / f"{name}.csv", with_fk)
    assert _run("table-7.1", tmp_path / "out", "--data", str(path), "--set",
                f"robot={name}", "--set", "n_learn=0.5") == 0
    t = _rows(tmp_path / "out", "table-7.1")
    assert set(t["status"]) == {"ok"}
    assert set(t["robot"]) == {name}
    assert set(t["n_dof"]) == {robots.load(name).n_dof}
    vision = t[(t["learner"].str.contains("vision")) & (t["split"] == "all")].iloc[0]
    # max_eval thins to 2,000 of the 2,100 samples: the injected mean within sampling error
    se = norms.std() / np.sqrt(2000) * 1000.0
    assert abs(vision["mean"] - norms.mean() * 1000.0) < 4 * se + 0.2
    fk = t[(t["learner"].str.contains("fk")) & (t["split"] == "all")].iloc[0]
    truth = np.linalg.norm(rec.fk - rec.mocap, axis=1).mean() * 1000.0
    assert abs(fk["mean"] - truth) < 0.1 * truth      # the offsets' effect, read from the file
    assert fk["mean"] > 2 * vision["mean"]


def test_without_fk_columns_a_nominal_model_must_be_named(tmp_path, capsys):
    # a file that would pass the default (ARMAR-IIIb) checks, but has no fk columns
    rec, _ = own_arm(recording.checking_robot(), (0.0,) * 7, 0.01)
    path = _write(rec, tmp_path / "armar.csv", with_fk=False)
    assert _run("table-7.1", tmp_path / "out", "--data", str(path), "--set", "n_learn=0.5") == 2
    err = capsys.readouterr().err
    assert "no fk_x, fk_y, fk_z columns and no nominal model named" in err
    assert "--set robot=NAME|PATH" in err
    assert not (tmp_path / "out").exists()
    # naming it (here the default itself) is enough
    assert _run("table-7.1", tmp_path / "out", "--data", str(path), "--set", "n_learn=0.5",
                "--set", "robot=armar3_left_arm") == 0


def test_another_arms_file_checked_against_the_default_says_to_name_it(tmp_path, capsys):
    rec, _ = own_arm("ur5e", UR5E_OFFSETS, 0.01)
    path = _write(rec, tmp_path / "ur5e.csv", with_fk=False)
    assert _run("table-7.1", tmp_path / "out", "--data", str(path)) == 2
    err = capsys.readouterr().err
    assert "wrong joint count" in err and "--set robot=NAME|PATH" in err
    assert not (tmp_path / "out").exists()


def test_an_unknown_robot_is_refused(tmp_path, capsys):
    rec, _ = own_arm("panda", PANDA_OFFSETS, 0.01)
    path = _write(rec, tmp_path / "panda.csv")
    code = _run("table-7.1", tmp_path / "out", "--data", str(path), "--set", "robot=no_such_arm")
    assert code == 2
    assert "no_such_arm" in capsys.readouterr().err


def test_the_joint_count_is_the_nominal_models(tmp_path, capsys):
    rec, _ = own_arm("ur5e", UR5E_OFFSETS, 0.01)
    path = _write(rec, tmp_path / "ur5e.csv")
    # checked against the 7-joint Panda
    code = _run("table-7.1", tmp_path / "out", "--data", str(path), "--set", "robot=panda")
    assert code == 2
    assert "wrong joint count" in capsys.readouterr().err


def test_pls_on_a_six_joint_arm_beats_its_nominal_fk(tmp_path):
    # large offsets, little noise: the FK is off by centimetres, the vision by millimetres
    # (a KBM of 6 joints has 3^6 = 729 coefficients per output: 1,000 samples determine them)
    rec, _ = own_arm("ur5e", (6.0, -5.0, 4.0, 0.0, 0.0, 0.0), 0.003, n=1300, seed=2)
    path = _write(rec, tmp_path / "ur5e.csv", with_fk=False)
    assert _run("table-7.2", tmp_path / "out", "--data", str(path), "--set", "robot=ur5e",
                "--set", "n_learn=1000") == 0
    t = _rows(tmp_path / "out", "table-7.2")
    assert set(t["status"]) == {"ok"}
    fk = t[t["learner"].str.contains("fk")]
    pls = t[t["learner"].str.startswith("kbm-pls")]
    assert len(pls) == 18 and len(fk) == 3 and set(pls["n_train"]) == {1000}
    for k in (1, 2, 3):   # each model on its own trial's held-out part, T_E^k
        own = pls[(pls["train_trial"] == k) & (pls["split"] == f"T{k}")]["mean"]
        base = fk[fk["split"] == f"T{k}"]["mean"].iloc[0]
        assert (own < 0.5 * base).all(), (k, own.tolist(), base)


def test_two_text_labelled_trials_give_a_two_by_two_matrix(tmp_path):
    rec, _ = own_arm("ur5e", (6.0, -5.0, 4.0, 0.0, 0.0, 0.0), 0.003, n=1300, seed=3,
                     labels=("monday", "tuesday"))
    path = _write(rec, tmp_path / "ur5e.csv", with_fk=False)
    out = tmp_path / "out"
    assert _run("table-7.2", out, "--data", str(path), "--set", "robot=ur5e",
                "--set", "n_learn=1000") == 0
    t = _rows(out, "table-7.2")
    assert set(t["status"]) == {"ok"}
    pls = t[t["learner"].str.startswith("kbm-pls")]
    fk = t[t["learner"].str.contains("fk")]
    assert sorted(set(pls["train_trial"])) == ["monday", "tuesday"]
    assert sorted(set(t["split"])) == ["Tmonday", "Ttuesday"]
    assert len(pls) == 2 * 2 * 2 and len(fk) == 2
    for k in ("monday", "tuesday"):   # own held-out part and the other day's whole trial
        for split in ("Tmonday", "Ttuesday"):
            mine = pls[(pls["train_trial"] == k) & (pls["split"] == split)]["mean"]
            assert (mine < 0.5 * fk[fk["split"] == split]["mean"].iloc[0]).all()
    summary = (out / "table-7.2" / "summary.md").read_text()
    assert "trained on T_L^monday | trained on T_L^tuesday | FK |" in summary
    assert "(" not in summary.split("| Tmonday | mean |")[1].split("\n")[0]  # no thesis numbers


@pytest.mark.parametrize("name", ["armar3_left_arm", "ur5e"])
def test_the_delta_rules_start_is_the_nominal_fk_over_the_whole_joint_box(name, tmp_path,
                                                                          monkeypatch):
    # issue 21: fitted at one trial's training angles only, the start was exact there and
    # hundreds of mm off elsewhere; fitted over the model's joint box it is the FK everywhere
    import learners
    from protocols.armar import adapters, data
    from protocols.armar.sensors import SURROGATE, inbuilt_fk

    monkeypatch.setenv("BODYSCHEMA_CACHE", str(tmp_path / "cache"))
    robot = robots.load(name)
    rec, _ = own_arm(name, UR5E_OFFSETS if name == "ur5e" else (0.0,) * 7, 0.01)
    if name == "armar3_left_arm":   # the surrogate's: its inbuilt FK point on the nominal arm
        fk = inbuilt_fk(tuple(SURROGATE["fk_point_m"])).fk(rec.Q)
        rec = Recording(rec.trial, rec.time, rec.Q, rec.vision, rec.mocap, fk, key="k")
    else:                           # a file without fk columns, read with --set robot=ur5e
        rec = Recording(rec.trial, rec.time, rec.Q, rec.vision, rec.mocap, rec.fk,
                        source="file.csv", key="k")
    model = data.nominal_fk(rec, robot, {})
    learn = rec.learn(1, 400)
    net = learners.create("kbm-llms").fit(rec.Q[:800], rec.fk[:800])
    net.control_points_ = adapters.cached_fk_net(rec, learn, None, model)
    lim = robot.joint_ranges
    Q = np.random.default_rng(5).uniform(lim[:, 0], lim[:, 1], (300, robot.n_dof))
    assert np.abs(net.predict(Q) - model[1](Q)).max() < 1e-6
    assert np.abs(net.predict(rec.Q) - rec.fk).max() < 1e-6   # and at every recorded posture
