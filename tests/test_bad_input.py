"""Every bad input is refused before work starts, with exit code 2 and a message naming the
thing and what is allowed; no silent wrong result (one test per case of the issue's table)."""
import json
import math
import re
import shutil

import numpy as np
import pandas as pd
import pytest

import learners
import protocols
import robots
from suite import runner
from suite.app import cli
from suite.protocol import UsageError


def run(*argv):
    return cli.main(["run", *argv, "--scale", "smoke", "--quiet"])


@pytest.mark.parametrize("spec,match", [
    ("kbm-llms:alpha=", "parameter 'alpha' has an empty value"),
    ("kbm-llms:alpha=abc", "alpha"),
    ("kbm-llms:", "ends with ':'"),
    ("kbm-llms:alpha=0.5,alpha=0.6", "'alpha' is given twice"),
    ("kbm-llms:form=nosuch", "form"),
    ("kbm-llms:solver=nosuch", "solver"),
    (f"kbm-llms:alpha={math.pi / 2}", "alpha"),
    ("gmr:n_components=0", "n_components"),
    ("kbm-delta:learning_rate=5", "learning_rate"),
    ("tests.plugins:NeedsArguments", "cannot be created without arguments"),
    ("dbm-llms", "learns from inputs 'dynamics state'; protocol 'fig-6.3a' gives inputs "
                 "'joint angles'"),
])
def test_bad_learner_specs_exit_2_before_any_cell(spec, match, tmp_path, capsys):
    assert run("fig-6.3a", "--out", str(tmp_path), "--learner", spec) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert not (tmp_path / "fig-6.3a").exists()          # nothing ran, nothing was written


def test_online_protocol_refuses_a_learner_without_partial_fit(tmp_path, capsys):
    assert run("fig-6.8", "--out", str(tmp_path), "--learner", "kbm-llms") == 2
    assert "has no partial_fit" in capsys.readouterr().err


def test_negative_seed_is_named(tmp_path, capsys):
    assert run("fig-6.3a", "--out", str(tmp_path), "--seed", "-5") == 2
    assert "--seed must be a non-negative integer, got -5" in capsys.readouterr().err


def test_specs_carry_arrays_and_nested_specs():
    spec = learners.parse_spec('decomposition:inner=["psom", "kbm-llms:alpha=0.6"],split=4')
    assert spec.params == {"inner": ("psom", "kbm-llms:alpha=0.6"), "split": 4}
    net = np.arange(27 * 3, dtype=float).reshape(27, 3).tolist()
    est = learners.create(f"kbm-delta:init={json.dumps(net)},learning_rate=0.5")
    assert np.array_equal(np.asarray(est.init), np.asarray(net))
    assert learners.parse_spec(str(spec)).params == spec.params   # specs print back


def test_nan_predictions_are_invalid_and_fail_the_run(tmp_path):
    assert run("fig-6.3a", "--out", str(tmp_path), "--learner", "tests.plugins:NaNLearner") == 1
    t = pd.read_csv(tmp_path / "fig-6.3a" / "results.csv")
    assert (t["status"] == "invalid").all() and t["error"].str.contains("non-finite").all()
    claims = json.loads((tmp_path / "fig-6.3a" / "claims.json").read_text())["claims"]
    assert all(c["reproduced"] is None for c in claims)


def test_a_failed_cell_makes_its_claims_not_evaluable(tmp_path):
    assert run("fig-6.3a", "--out", str(tmp_path),
               "--learner", "tests.plugins:BrokenLearner:limit=1000") == 1
    claims = json.loads((tmp_path / "fig-6.3a" / "claims.json").read_text())["claims"]
    assert all(c["reproduced"] is None for c in claims)
    assert any("not evaluable: 2 of 6 rows failed" in c["detail"] for c in claims)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plotting")
    assert cli.main(["run", "fig-6.3a", "--scale", "smoke", "--quiet", "--out", str(out)]) == 0
    return out / "fig-6.3a"


def damaged(smoke_run, tmp_path, how):
    folder = tmp_path / "fig-6.3a"
    shutil.copytree(smoke_run, folder)
    csv = folder / "results.csv"
    if how == "truncated":
        csv.write_text("".join(csv.read_text().splitlines(keepends=True)[:-2]))
    elif how == "garbage":
        csv.write_bytes(b"\x00\xff garbage \x01\n\x02")
    elif how == "empty":
        csv.write_text("")
    elif how == "non-numeric":
        t = pd.read_csv(csv)
        t["mean"] = t["mean"].astype(object)
        t.loc[0, "mean"] = "lots"
        t.to_csv(csv, index=False)
    elif how == "missing-column":
        pd.read_csv(csv).drop(columns=["median"]).to_csv(csv, index=False)
    elif how == "no-manifest":
        (folder / "manifest.json").unlink()
    return folder


@pytest.mark.parametrize("how,match", [
    ("truncated", "rows, its manifest says"), ("garbage", "cannot be read|lacks the columns"),
    ("empty", "cannot be read"), ("non-numeric", "column mean holds non-numbers"),
    ("missing-column", "lacks the columns median"), ("no-manifest", "no manifest.json"),
])
def test_plot_refuses_a_damaged_table_and_overwrites_nothing(smoke_run, tmp_path, how, match,
                                                             capsys):
    folder = damaged(smoke_run, tmp_path, how)
    before = (folder / "claims.json").read_bytes()
    assert cli.main(["plot", "fig-6.3a", "--out", str(tmp_path)]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert (folder / "claims.json").read_bytes() == before


def test_plot_and_view_take_scale_and_out(smoke_run, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(smoke_run, tmp_path / "results" / "_smoke" / "fig-6.3a")
    assert cli.main(["plot", "fig-6.3a", "--scale", "smoke"]) == 0
    assert cli.main(["view", "fig-6.3a", "--scale", "smoke", "--print-only"]) == 0
    assert "results/_smoke/fig-6.3a/recording.rrd" in capsys.readouterr().out
    (tmp_path / "results" / "_smoke" / "fig-6.3a" / "recording.rrd").unlink()
    assert cli.main(["view", "fig-6.3a", "--scale", "smoke"]) == 2
    assert "write it with `bodyschema run fig-6.3a --scale smoke`" in capsys.readouterr().err
    assert cli.main(["plot", "fig-6.3a"]) == 2          # nothing at full scale here
    assert "run `bodyschema run fig-6.3a` first" in capsys.readouterr().err


def test_robot_inputs_are_named_errors(tmp_path):
    with pytest.raises(robots.RobotError, match="robot file 'missing.xml' not found"):
        robots.load("missing.xml")
    arm = robots.load("dh3")
    with pytest.raises(robots.RobotError, match="tool direction must be 3 finite numbers"):
        robots.with_tool(arm, 0.1, direction=[0, 0, 0])
    with pytest.raises(robots.RobotError, match="joint offsets must be finite"):
        robots.with_joint_offsets(arm, [0.0, math.nan, 0.0])


def test_report_refuses_a_broken_claims_file(smoke_run, tmp_path, capsys):
    folder = tmp_path / "fig-6.3a"
    shutil.copytree(smoke_run, folder)
    (folder / "claims.json").write_text("{not json")
    assert cli.main(["report", "--out", str(tmp_path)]) == 2
    assert "is not a claims file of a run" in capsys.readouterr().err


def test_a_module_class_spec_is_found_in_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "mylearner_here.py").write_text(
        "from tests.plugins import MeanLearner\n\nclass Mine(MeanLearner):\n    pass\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.path", [p for p in __import__("sys").path if p not in ("", str(tmp_path))])
    assert run("fig-6.3a", "--out", str(tmp_path / "out"), "--learner", "mylearner_here:Mine") == 0


@pytest.mark.parametrize("setting,match", [
    ("split=9", "split must be an integer in 1 ... 7"),
    ("split=0", "split must be an integer in 1 ... 7"),
])
def test_a_decomposition_layout_that_does_not_fit_the_robot_exits_2(setting, match, tmp_path,
                                                                    capsys):
    assert run("fig-6.11", "--out", str(tmp_path), "--set", setting) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "fig-6.11").exists()


def test_decomposition_specs_are_checked_before_any_cell(tmp_path, capsys):
    # nu outside (0, 1), and an inner learner without partial_fit on an online protocol
    assert run("fig-6.16", "--out", str(tmp_path), "--learner", "decomposition:nu=1.5") == 2
    assert "nu" in capsys.readouterr().err


# -- strictness where promised: --data on a protocol that reads no file, unknown --set keys ------

READERS = ("fig-7.1, fig-7.3, fig-7.4, fig-7.5, table-7.1, table-7.2, table-7.3, table-7.4, table-7.5, "
           "table-7.6")


@pytest.mark.parametrize("pid", ["fig-6.3a"])
def test_data_on_a_protocol_that_reads_no_file_exits_2_naming_those_that_do(pid, tmp_path,
                                                                              capsys):
    rec = tmp_path / "rec.csv"
    rec.write_text("trial,time\n")
    assert run(pid, "--out", str(tmp_path / "out"), "--data", str(rec)) == 2
    err = capsys.readouterr().err
    assert f"--data: protocol {pid!r} reads no recording file" in err
    assert f"the protocols that read one (run each on its own): {READERS}" in err
    assert not (tmp_path / "out").exists()


def test_data_on_all_exits_2_naming_the_protocols_that_read_files(tmp_path, capsys):
    rec = tmp_path / "rec.csv"
    rec.write_text("trial,time\n")
    assert run("all", "--out", str(tmp_path / "out"), "--data", str(rec)) == 2
    err = capsys.readouterr().err
    assert "of the protocols of 'all' read no recording file" in err and READERS in err
    assert not (tmp_path / "out").exists()


def test_a_recording_parameter_through_the_api_is_refused_where_no_file_is_read(tmp_path):
    with pytest.raises(UsageError, match="--data: protocol 'fig-6.3a' reads no recording file"):
        runner.prepare(protocols.get("fig-6.3a"), "smoke", tmp_path,
                       overrides={"data_path": str(tmp_path / "rec.csv")})


@pytest.mark.parametrize("settings,match", [
    (["foo=1"], "--set foo: protocol 'fig-6.3a' has no parameter 'foo' at scale 'smoke'; it has: "
                "coordinate, delta_deg, ee, joint_offsets_deg, meshes, n_grid, n_test, n_train, "
                "noise_deg, probe_n, robot, splits, time_budget_s, tool_mm"),
    (["n_tset=5", "bar=2"], "--set n_tset, bar: protocol 'fig-6.3a' has no parameters 'n_tset', "
                            "'bar' at scale 'smoke' (n_tset: did you mean 'n_test'?)"),
    (["n_learn=500"], "has no parameter 'n_learn'"),       # chapter 7's, not this protocol's
])
def test_an_unknown_set_key_exits_2_naming_the_valid_ones(settings, match, tmp_path, capsys):
    args = [a for s in settings for a in ("--set", s)]
    assert run("fig-6.3a", "--out", str(tmp_path), *args) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "fig-6.3a").exists()


def test_set_keys_are_the_grid_fixed_variants_schedule_options_and_data_declared_ones():
    # the δ-rule's table at full scale: max_eval and n_learn only in its smoke scale's fixed
    # parameters, but its data function reads them (and the recording, and the surrogate's)
    keys = runner.settable(protocols.get("table-7.4"), "full")
    for key in ("train_trial", "splits", "robot", "max_eval", "n_learn", "data_path",
                "pixel_noise_px", "time_budget_s", "probe_n"):
        assert key in keys, key
    assert "learner" not in keys and "batch_size" not in keys      # a batch protocol
    online = runner.settable(protocols.get("fig-6.8"), "smoke")
    assert {"batch_size", "checkpoints", "n_checkpoints", "start_robot"} <= set(online)
    assert "data_path" in runner.settable(protocols.get("fig-7.5"), "smoke")   # its qik columns
    assert "data_path" not in runner.settable(protocols.get("fig-6.3a"), "smoke")


def test_run_all_gives_each_protocol_the_set_keys_it_has_and_refuses_one_none_has(
        tmp_path, capsys, monkeypatch):
    chosen = [protocols.get(pid) for pid in ("fig-6.3a", "fig-6.11", "table-7.2")]
    own = runner.shares(chosen, "smoke", {"n_test": 50, "max_eval": 100})
    assert own == [{"n_test": 50}, {"n_test": 50}, {"max_eval": 100}]
    monkeypatch.setattr(protocols, "available", lambda: {p.id: p for p in chosen})
    assert run("all", "--out", str(tmp_path), "--no-cache", "--set", "nosuch=1") == 2
    err = capsys.readouterr().err
    assert "--set nosuch: no protocol of the run has this parameter at scale 'smoke'" in err
    assert not tmp_path.exists() or not list(tmp_path.iterdir())


def test_every_parameter_a_data_function_declares_is_read_by_its_module():
    """A declared parameter (suite.data.reads) that its data's code never names would let
    `--set` accept a no-op: each one is a string in the module of the data function, in
    suite.data (the true body, the state box), or a parameter of chapter 7's surrogates (the
    calibrated one's SURROGATE, the physics one's PARAMETERS read by physics.parameters)."""
    import inspect
    from pathlib import Path

    import suite.data
    from protocols.armar.physics import SETTABLE
    from protocols.armar.sensors import SURROGATE
    from suite.data import dynamics, parameters_of
    from suite.loading import load_callable

    shared = "".join(Path(inspect.getfile(m)).read_text() for m in (suite.data, dynamics))
    seen = 0
    for pid, proto in protocols.available().items():
        function = load_callable(proto.data)
        source = Path(inspect.getfile(function)).read_text() + shared
        for key in parameters_of(function):
            seen += 1
            assert f'"{key}"' in source or key in SURROGATE or key in SETTABLE, (pid, key)
    assert seen > 50
