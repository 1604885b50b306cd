"""The experiment vocabulary on small synthetic tables and arrays: claims families and
combinators, the legacy-table comparison, the recording's control polygons, one stats function."""
import numpy as np
import pandas as pd
import pytest

from learners.kbm.basis import joint_polygons
from suite import claims
from suite.compare import compare_tables, migrate, read
from suite.metrics import error_stats
from suite.recording import net_polygons
from suite.table import NOT_INSTALLED, noise_level, not_installed, tidy


def table(rows):
    base = {"protocol": "p", "robot": "dh2", "repetition": 0, "quantity": "position error",
            "unit": "mm", "status": "ok", "error": "", "range": 100.0}
    return tidy([{**base, **r} for r in rows])


def stats(mean, **kw):
    return {"mean": mean, "median": mean, "std": 0.0, "iqr": 0.0, "q1": mean, "q3": mean,
            "max": mean, **kw}


def curve(learner="a", means=(5.0, 3.0, 1.0), noise=2.0, split="intra", **extra):
    return [{"learner": learner, "split": split, "n_train": m, "noise": noise, **stats(v), **extra}
            for m, v in zip((100, 200, 400), means)]


def test_vs_noise_all_any_eventually_and_above():
    t = table(curve(means=(5.0, 3.0, 1.0)))
    assert claims.vs_noise("intra", n_from=400)(t, None).holds is True
    assert claims.vs_noise("intra")(t, None).holds is False
    r = claims.vs_noise("intra", require="eventually")(t, None)
    assert r.holds is True and r.measured["from_m"] == 400
    assert claims.vs_noise("intra", relation="above", factor=2.0, n_from=100,
                           where={"n_train": 100})(t, None).holds is True
    # no rows: not evaluable rather than False
    assert claims.vs_noise("extra")(t, None).holds is None


def test_vs_noise_per_condition_uses_the_noise_of_that_condition():
    rows = curve(means=(1.0, 1.0, 1.0), noise=2.0, noise_deg=1.0) + \
        curve(means=(3.0, 3.0, 3.0), noise=4.0, noise_deg=2.0)
    t = table(rows)
    v = noise_level(t, by="noise_deg")
    assert v.to_dict() == {1.0: 2.0, 2.0: 4.0}
    r = claims.vs_noise("intra", by=("noise_deg", "n_train"))(t, None)
    assert r.holds is True and r.measured["worst_error_over_noise"] == pytest.approx(0.75)


def test_compare_level_and_combinators():
    t = table(curve("a", (2.0, 2.0, 2.0)) + curve("b", (4.0, 4.0, 4.0)))
    assert claims.compare("a", "b")(t, None).holds is True
    assert claims.compare("a", "b", test="within", factor=0.01)(t, None).holds is False
    assert claims.compare("a", "b", by=(), reduce="last", test="above")(t, None).holds is False
    assert claims.negate(claims.compare("a", "b"))(t, None).holds is False
    lvl = claims.only("b", claims.level("intra", agg="min", above=3.0))
    assert lvl(t, None).holds is True
    assert claims.level("intra", agg="mean", relative=True, below=3.5)(t, None).holds is True
    both = claims.all_of(claims.compare("a", "b"), claims.vs_noise("extra"))
    assert both(t, None).holds is None          # one part not evaluable, none False
    assert claims.any_of(claims.compare("a", "b"), claims.negate(claims.compare("a", "b")))(
        t, None).holds is True


def test_curve_shapes():
    t = table(curve(means=(1.0, 5.0, 2.0)))
    assert claims.peak_at(200)(t, None).holds is True
    assert claims.falls_from(200, splits=("intra",))(t, None).holds is True
    assert claims.falls_from(400, splits=("intra",))(t, None).holds is None  # one point only
    assert claims.no_peak(200)(t, None).holds is False


def test_error_stats_one_set_of_columns():
    err = np.arange(1.0, 101.0)
    s = error_stats(err)
    assert s["median"] == np.median(err) and s["iqr"] == s["q3"] - s["q1"] and s["max"] == 100
    bad = error_stats(np.array([1.0, np.nan]))
    assert np.isnan(bad["mean"]) and bad["max"] == 1.0


def test_net_polygons_match_the_kbm_layout():
    for d in (1, 2, 3, 5):
        assert np.array_equal(net_polygons(d), joint_polygons(d))


def test_a_legacy_table_migrates_with_identical_statistics(tmp_path):
    legacy = pd.DataFrame({
        "protocol": "p", "learner": "kbm-llms", "robot": "dh2", "n_train": [100, 200],
        "noise_deg": 1.0, "split": "intra", "repetition": 0, "mean_mm": [1.5, 0.7],
        "median_mm": [1.2, 0.6], "std_mm": 0.1, "iqr_mm": 0.2, "max_mm": 3.0, "fit_s": 0.1,
        "predict_s": 0.01, "status": "ok", "q1_mm": 1.0, "q3_mm": 1.2,
        "position_noise_mm": 9.0, "skipped": ["", "too slow"], "error": ""})
    path = tmp_path / "results.csv"
    legacy.to_csv(path, index=False)
    new = migrate(path)
    assert list(new["status"]) == ["ok", "skipped"] and new["error"].iloc[1] == "too slow"
    assert (new["unit"] == "mm").all() and (new["n_dof"] == 2).all()
    out = tmp_path / "new.csv"
    new.to_csv(out, index=False)
    res = compare_tables(read(path), read(out))
    assert res["keys_equal"] and all(s["identical"] for s in res["stats"].values())
    new.loc[0, "mean"] += 1e-12
    res = compare_tables(read(path), new)
    assert not res["stats"]["mean"]["identical"]


def test_every_learner_measured_leaves_out_a_learner_whose_package_is_not_installed():
    absent = f"{NOT_INSTALLED}: learner 'b' needs the package 'b'; install it with: pip install b"
    t = table([*curve("a"), {"learner": "b", "split": "intra", "n_train": 100,
                             "status": "skipped", "error": absent}])
    assert not_installed(t) == {"b": absent}
    r = claims.every_learner_measured()(t, None)
    assert r.holds is True and r.measured["learners_not_installed"] == {"b": absent}
    assert r.measured["skipped_cells"] is None and "b" in r.detail
    strict = claims.every_learner_measured(ignore_not_installed=False)(t, None)
    assert strict.holds is False and strict.measured["learners_without_result"] == ["b"]
    # skipped for another reason (a time budget): the learner still counts, and is missing
    t.loc[t["learner"] == "b", "error"] = "too slow: fit 1 s at m=10, predicted 10 s"
    assert not_installed(t) == {}
    assert claims.every_learner_measured()(t, None).holds is False
