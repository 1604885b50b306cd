"""`bodyschema run --add-learner SPEC`: a user's learner beside the protocol's own, and outputs
that name the learners that ran (issue 25)."""
import dataclasses
import json

import pandas as pd
import pytest

import protocols
from suite import outputs
from suite.app import cli

SMOKE = ["run", "fig-6.3a", "--scale", "smoke", "--quiet"]
KNN = "sklearn.neighbors:KNeighborsRegressor"   # the one-line `module:Class` form
TIMES = ["fit_s", "fit_cpu_s", "predict_s"]


def _run(args, cache, monkeypatch) -> int:
    monkeypatch.setenv("BODYSCHEMA_CACHE", str(cache))
    return cli.main(args)


def _legend(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes if ax.get_legend()
            for t in ax.get_legend().get_texts()]


def _titles(fig) -> str:
    return " ".join([ax.get_title() for ax in fig.axes]
                    + [t.get_text() for t in fig.texts]
                    + [fig._suptitle.get_text() if fig._suptitle else ""])


def test_an_added_learner_runs_beside_the_protocols_own_whose_cells_come_from_the_cache(
        tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    assert _run([*SMOKE, "--out", str(tmp_path / "plain")], cache, monkeypatch) == 0
    assert _run([*SMOKE, "--out", str(tmp_path / "add"), "--add-learner", KNN], cache,
                monkeypatch) == 0
    folder = tmp_path / "add" / "fig-6.3a"
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["cells"] == 6 and manifest["cached_cells"] == 3   # only KNN's 3 computed
    assert manifest["learners"] == ["kbm-llms", KNN] and manifest["added_learners"] == [KNN]
    table = pd.read_csv(folder / "results.csv")
    plain = pd.read_csv(tmp_path / "plain" / "fig-6.3a" / "results.csv")
    own = table[table["learner"] == "kbm-llms"].reset_index(drop=True)[plain.columns]
    # the own rows kept (a column KNN leaves empty is read as float beside them)
    pd.testing.assert_frame_equal(own.drop(columns=TIMES), plain.drop(columns=TIMES),
                                  check_dtype=False)
    assert set(table[table["learner"] == KNN]["status"]) == {"ok"}
    # the claims about one learner stay the protocol's: checked on kbm-llms, as in the plain run
    claims = json.loads((folder / "claims.json").read_text())["claims"]
    assert {c["learner"] for c in claims} == {"kbm-llms"}
    head = (folder / "summary.md").read_text().splitlines()[0]
    assert head == f"# fig-6.3a: LLMS overfits most at m = 3^6; with {KNN} beside the " \
                   "protocol's learners"
    proto = protocols.get("fig-6.3a")
    fig = outputs.draw_figure(proto, table, {}, "smoke")
    assert f"{KNN} interpolation (mean)" in _legend(fig)
    assert f"{KNN} beside" in _titles(fig)


def test_a_run_of_other_learners_never_reads_as_the_protocols(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert _run([*SMOKE, "--out", str(out), "--learner", KNN], tmp_path / "cache",
                monkeypatch) == 0
    summary = (out / "fig-6.3a" / "summary.md").read_text()
    assert summary.splitlines()[0] == f"# fig-6.3a, run with {KNN}; the protocol's kbm-llms " \
                                      "did not run"
    table = pd.read_csv(out / "fig-6.3a" / "results.csv")
    fig = outputs.draw_figure(protocols.get("fig-6.3a"), table, {}, "smoke")
    assert f"{KNN} interpolation (mean)" in _legend(fig)    # one learner, named all the same
    assert "kbm-llms did not run" in _titles(fig)
    # `plot` redraws the same from the table
    before = (out / "fig-6.3a" / "summary.md").read_text()
    assert cli.main(["plot", "fig-6.3a", "--out", str(out)]) == 0
    assert (out / "fig-6.3a" / "summary.md").read_text().splitlines()[0] == \
        before.splitlines()[0]


def test_claims_about_learners_that_did_not_run_are_not_evaluable_naming_them(
        tmp_path, monkeypatch):
    out = tmp_path / "out"
    code = _run(["run", "cmp-fk-6dof", "--scale", "smoke", "--quiet", "--out", str(out),
                 "--learner", KNN], tmp_path / "cache", monkeypatch)
    assert code == 0
    claims = {c["id"]: c for c in json.loads(
        (out / "cmp-fk-6dof" / "claims.json").read_text())["claims"]}
    for cid in ("kbm-most-accurate", "kbm-extrapolates-best"):
        assert claims[cid]["verdict"] == "not evaluable"
        assert "no KBM learner ran" in claims[cid]["detail"]
    assert claims["kbm-cheaper-than-gpr"]["verdict"] == "not evaluable"
    assert "kbm-llms" in claims["kbm-cheaper-than-gpr"]["detail"]


def test_added_cells_leave_the_protocols_own_cells_as_they_are():
    # cmp-fk-6dof's smoke scale runs its learners through a variant of its own
    proto = protocols.get("cmp-fk-6dof")
    plain = proto.cells("smoke", 0)
    both = proto.cells("smoke", 0, add_learners=("mine:KNN",))
    own = [c for c in both if c.learner != "mine:KNN"]
    assert [dataclasses.replace(c, index=0) for c in own] == \
        [dataclasses.replace(c, index=0) for c in plain]
    added = [c for c in both if c.learner == "mine:KNN"]
    assert len(added) == len(plain) // len({c.learner for c in plain})
    assert {c.params for c in added} == {c.params for c in plain}
    # with --learner, the added ones run beside those
    mixed = proto.cells("smoke", 0, ["kbm-llms"], add_learners=("mine:KNN",))
    assert [c.learner for c in mixed[:2]] == ["kbm-llms", "mine:KNN"]


@pytest.mark.parametrize("extra,match", [
    (["--add-learner", "kbm-llms"], "--add-learner kbm-llms: already one of the protocol's own"),
    (["--add-learner", KNN, "--add-learner", KNN], "given twice"),
    (["--learner", KNN, "--add-learner", KNN], "already one of --learner's"),
    (["--add-learner", "no-such-learner"], "no-such-learner"),
])
def test_an_added_learner_that_is_already_there_or_unknown_exits_2(extra, match, tmp_path,
                                                                    monkeypatch, capsys):
    code = _run([*SMOKE, "--out", str(tmp_path / "out"), *extra], tmp_path / "cache",
                monkeypatch)
    assert code == 2 and match in capsys.readouterr().err
    assert not (tmp_path / "out" / "fig-6.3a").exists()


def test_every_protocols_own_run_is_presented_as_before():
    """With its own learners, no protocol's title, legend or claims change: the note is empty
    for every protocol at every scale (so the committed outputs are redrawn byte for byte)."""
    for pid, proto in protocols.available().items():
        for scale in proto.scales:
            table = pd.DataFrame({"learner": [c.learner for c in proto.cells(scale)]})
            assert outputs.learners_note(proto, table, scale) == "", (pid, scale)
            assert outputs.learners_of(proto, table, scale)[1:] == ([], []), (pid, scale)


def test_in_chapter_7s_tables_an_added_learner_is_trained_on_each_trial_once():
    # table-7.2 runs two PLS specs per training trial and a reference channel trained on none
    proto = protocols.get("table-7.2")
    plain, both = proto.cells("smoke", 0), proto.cells("smoke", 0, add_learners=("mine:KNN",))
    added = [c for c in both if c.learner == "mine:KNN"]
    assert sorted(c.p["train_trial"] for c in added) == [1, 2, 3]
    assert [dataclasses.replace(c, index=0) for c in both if c.learner != "mine:KNN"] == \
        [dataclasses.replace(c, index=0) for c in plain]
    assert [c.index for c in both] == list(range(len(both)))
