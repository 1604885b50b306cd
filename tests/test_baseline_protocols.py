"""Smoke runs of the baseline protocols fig-6.5, cmp-fk-6dof and fig-2.16: exit code, outputs,
and one check on the numbers of each."""
import json

import numpy as np
import pandas as pd
import pytest

from suite.app import cli
from suite.recording import read_entities

OUTPUTS = ["results.csv", "figure.png", "figure.pdf", "claims.json", "summary.md",
           "manifest.json", "recording.rrd"]
PIDS = ("fig-6.5", "cmp-fk-6dof", "fig-2.16")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("baselines")
    codes = {pid: cli.main(["run", pid, "--scale", "smoke", "--out", str(out), "--quiet"])
             for pid in PIDS}
    return out, codes


@pytest.mark.parametrize("pid", PIDS)
def test_smoke_run_writes_every_output(runs, pid):
    out, codes = runs
    assert codes[pid] == 0
    for name in OUTPUTS:
        path = out / pid / name
        assert path.is_file() and path.stat().st_size > 0, name
    manifest = json.loads((out / pid / "manifest.json").read_text())
    assert manifest["failed_cells"] == 0 and manifest["output_errors"] == []
    claims = json.loads((out / pid / "claims.json").read_text())["claims"]
    assert claims and all(c["measured"] is not None for c in claims)


def test_fig_6_5_psom_plus_inaccurate_kbm_exact(runs):
    out, _ = runs
    t = pd.read_csv(out / "fig-6.5" / "results.csv")
    zero = t[(t["noise_deg"] == 0) & (t["split"] == "intra")]
    kbm = zero[zero["learner"] == "kbm-llms"]["mean"]
    plus = zero[zero["learner"].str.startswith("psom-plus")]
    assert plus["learner"].nunique() == 4
    assert kbm.max() < 1e-3 and plus["mean"].min() > 1.0


def _xcsf_installed() -> bool:
    try:
        import xcsf  # noqa: F401
    except ImportError:
        return False
    return True


INSTALL_HINT = "pip install 'xcsf>=1.5'"


def test_cmp_has_every_learner_and_model_size(runs):
    from protocols.cmp_fk_6dof import SMOKE_LEARNERS, XCSF_SMOKE

    out, _ = runs
    t = pd.read_csv(out / "cmp-fk-6dof" / "results.csv")
    assert set(t["learner"]) == set(SMOKE_LEARNERS)
    assert set(t["status"]) <= {"ok", "skipped"}
    for col in ("n_params", "fit_s", "predict_s"):
        assert col in t
    done = t[t["status"] == "ok"]
    assert np.isfinite(done["mean"]).all() and (done["n_params"] > 0).all()
    kbm = done[done["learner"] == "kbm-llms"]["n_params"]
    assert (kbm == 3**4 * 3).all()  # smoke runs dh4: 81 control points in 3-D
    # every learner has a finite result somewhere, XCSF where its optional package is installed;
    # no time budget: nothing else is skipped (the table is the machine's)
    runnable = set(SMOKE_LEARNERS) - (set() if _xcsf_installed() else {XCSF_SMOKE})
    assert set(done["learner"]) == runnable
    skipped = t[t["status"] == "skipped"]
    assert set(skipped["learner"]) <= {XCSF_SMOKE}
    assert skipped["error"].astype(str).str.contains(INSTALL_HINT, regex=False).all()


@pytest.fixture
def without_xcsf(tmp_path, monkeypatch):
    """The package `xcsf` made unimportable, as where it is not installed (CI): a module of that
    name first on the import path, which the spawned workers inherit, raises as a missing one
    would."""
    shadow = tmp_path / "shadow"
    shadow.mkdir()
    (shadow / "xcsf.py").write_text('raise ModuleNotFoundError("No module named \'xcsf\'", '
                                    'name="xcsf")\n')
    monkeypatch.syspath_prepend(str(shadow))
    monkeypatch.delitem(__import__("sys").modules, "xcsf", raising=False)
    return tmp_path / "out"


def test_cmp_without_xcsf_records_skipped_cells_with_the_install_command(without_xcsf):
    from protocols.cmp_fk_6dof import XCSF_SMOKE

    out = without_xcsf
    code = cli.main(["run", "cmp-fk-6dof", "--scale", "smoke", "--out", str(out), "--quiet",
                     "--no-cache", "--learner", "kbm-llms", "--learner", XCSF_SMOKE])
    assert code == 0                                   # skipped is not failed
    t = pd.read_csv(out / "cmp-fk-6dof" / "results.csv")
    x = t[t["learner"] == XCSF_SMOKE]
    # every XCSF cell is there (2 sigma x 2 m x 2 splits), skipped, saying how to install it
    assert len(x) == 8 and (x["status"] == "skipped").all() and x["mean"].isna().all()
    assert x["error"].str.startswith("optional package not installed: learner 'xcsf' needs "
                                     "the package 'xcsf'; install it with: " + INSTALL_HINT).all()
    assert (t[t["learner"] == "kbm-llms"]["status"] == "ok").all()
    manifest = json.loads((out / "cmp-fk-6dof" / "manifest.json").read_text())
    assert manifest["failed_cells"] == 0 and manifest["skipped_cells"] == 4
    claims = json.loads((out / "cmp-fk-6dof" / "claims.json").read_text())["claims"]
    every = next(c for c in claims if c["id"] == "every-learner-measured")
    assert every["reproduced"] is True                 # a missing extra does not falsify it
    assert every["measured"]["learners_without_result"] is None
    assert INSTALL_HINT in every["measured"]["learners_not_installed"][XCSF_SMOKE]
    assert INSTALL_HINT in every["criterion"]
    assert INSTALL_HINT in (out / "cmp-fk-6dof" / "summary.md").read_text()


def test_cmp_with_xcsf_has_finite_xcsf_errors(runs):
    pytest.importorskip("xcsf")
    from protocols.cmp_fk_6dof import XCSF_SMOKE

    out, _ = runs
    t = pd.read_csv(out / "cmp-fk-6dof" / "results.csv")
    x = t[t["learner"] == XCSF_SMOKE]
    assert len(x) == 8 and (x["status"] == "ok").all()
    assert np.isfinite(x["mean"]).all() and (x["n_params"] > 0).all()
    # smoke: dh4, at most 500 classifiers and 20,000 trials: a coarse model, well inside the
    # workspace's spread (measured 22-52 mm mean interpolation error)
    assert (x[x["split"] == "intra"]["mean"] < 150).all()
    claims = json.loads((out / "cmp-fk-6dof" / "claims.json").read_text())["claims"]
    assert all(c["reproduced"] for c in claims)


def test_cmp_is_deterministic_across_runs(runs, tmp_path):
    # every learner with randomness (LWPR's shuffling) gets a random_state derived from the cell
    out, _ = runs
    assert cli.main(["run", "cmp-fk-6dof", "--scale", "smoke", "--out", str(tmp_path), "--quiet",
                     "--jobs", "1"]) == 0
    drop = ["fit_s", "fit_cpu_s", "predict_s", "est_fit_s"]
    a = pd.read_csv(out / "cmp-fk-6dof" / "results.csv").drop(columns=drop, errors="ignore")
    b = pd.read_csv(tmp_path / "cmp-fk-6dof" / "results.csv").drop(columns=drop, errors="ignore")
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_a_time_budget_skips_cells_with_their_own_status(tmp_path):
    code = cli.main(["run", "fig-6.3a", "--scale", "smoke", "--out", str(tmp_path), "--quiet",
                     "--set", "time_budget_s=1e-9", "--set", "probe_n=100"])
    assert code == 0                                   # skipped is not failed
    t = pd.read_csv(tmp_path / "fig-6.3a" / "results.csv")
    skipped = t[t["status"] == "skipped"]
    assert set(skipped["n_train"]) == {300, 729, 2187} and skipped["mean"].isna().all()
    assert skipped["error"].str.startswith("too slow").all() and (skipped["est_fit_s"] > 0).all()
    assert "Skipped cells" in (tmp_path / "fig-6.3a" / "summary.md").read_text()


def test_fig_2_16_gmr_error_far_below_range(runs):
    out, _ = runs
    t = pd.read_csv(out / "fig-2.16" / "results.csv")
    grid = t[t["split"] == "grid"].iloc[0]
    assert grid["unit"] == "mm" and grid["range"] > 700   # x of dh2 spans about ±400 mm
    assert grid["mean"] < 0.1 * grid["range"]
    assert 0.0 <= grid["frac_dominated"] <= 1.0
    assert (out / "fig-2.16" / "artifacts.npz").is_file()   # the figure's arrays, for `plot`
    ents = read_entities(out / "fig-2.16" / "recording.rrd")
    assert "/surface/truth" in ents or "surface/truth" in ents
    assert any(e.endswith("centres") for e in ents)
