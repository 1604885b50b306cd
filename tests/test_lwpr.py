import copy

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import check_estimator

from learners.lwpr import LWPR
from suite.app.bench.lwpr import CROSS, DH4, cross, cross_case, dh4_case

GRID = np.array(np.meshgrid(*2 * [np.linspace(-1, 1, 41)])).reshape(2, -1).T


def cross_data(seed, n=2000):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    return X, cross(X) + rng.normal(0, 0.1, n)


def nmse(model, X=GRID, f=cross):
    return np.mean((model.predict(X) - f(X)) ** 2) / np.var(f(X))


@pytest.fixture(scope="module")
def cross_model():
    X, y = cross_data(0, 20_000)
    return LWPR(n_passes=1, shuffle=False, **CROSS).fit(X, y)


def test_cross_example_of_the_library_as_the_library():
    """The library's example (init_D 50, init_alpha 250, w_gen 0.2; 20,000 samples, one pass):
    the reference reaches nMSE 0.0195 with 64 RFs. This implementation, data seed 0: 0.0202,
    60 RFs (0.020-0.025 and 53-60 RFs over seeds 0-2). Pinned: our side of seed 0, and the
    issue's band around the reference (nMSE within 1.25x, RFs within 0.5-2x)."""
    r = cross_case(0)
    assert 0.018 < r["nmse"] < 0.0225 and r["nmse"] < 1.25 * 0.0195
    assert 55 <= r["rfs"] <= 65 and 32 <= r["rfs"] <= 128


def test_dh4_forward_kinematics_as_the_library():
    """dh4 FK, 5,000 samples in +-90 deg, 3 passes, init_D 25, init_alpha 100: the reference
    has 18 mm mean error with about 1,290 RFs per output; this implementation, seed 0: 17.5 mm,
    1,251 RFs per output, no misses (about 3 s)."""
    r = dh4_case(0)
    assert 16.0 < r["mean_mm"] < 19.0 and r["mean_mm"] < 1.25 * 18.0
    assert 1150 < r["rfs"] < 1350
    assert r["misses"] == 0.0


def test_misses_far_from_the_data_and_none_on_it(cross_model):
    pred, misses = cross_model.predict(np.array([[10.0, 10.0], [0.3, -0.2], [-3.0, 0.0]]),
                                       return_misses=True)
    assert misses.tolist() == [True, False, True]
    assert pred[0] == 0.0 and pred[2] == 0.0      # no support: 0, as in the library
    _, misses = cross_model.predict(GRID, return_misses=True)
    assert not misses.any()


def test_prediction_cutoff_only_drops_weak_support(cross_model):
    far = np.array([[1.5, 1.5]])                     # activations of about 1e-5 at most
    assert cross_model.predict(far, return_misses=True)[1].all()
    no_cutoff = copy.deepcopy(cross_model).set_params(activation_cutoff=0.0)
    pred, misses = no_cutoff.predict(far, return_misses=True)
    assert not misses.any() and pred[0] != 0.0
    assert np.array_equal(no_cutoff.fields_.c, cross_model.fields_.c)   # prediction only


def test_partial_fit_continues_learning():
    X, y = cross_data(2, 20_000)
    model = LWPR(**CROSS).partial_fit(X[:1000], y[:1000])
    errors = [nmse(model)]
    for i in range(1000, 20_000, 1000):
        model.partial_fit(X[i:i + 1000], y[i:i + 1000])
        errors.append(nmse(model))
    assert errors[-1] < errors[4] < errors[0]
    assert errors[-1] < 0.03
    assert model.n_updates_ == 20_000


def test_receptive_fields_grow_from_nothing():
    X, y = cross_data(3, 400)
    model = LWPR(**CROSS).partial_fit(X[:1], y[:1])
    assert model.n_receptive_fields_ == [1]          # the first sample creates the first RF
    counts = [1]
    for i in range(1, 400, 40):
        model.partial_fit(X[i:i + 40], y[i:i + 40])
        counts.append(model.n_receptive_fields_[0])
    assert counts == sorted(counts) and counts[-1] > 20


def test_sine_in_one_dimension():
    """One input: a single PLS direction, never a second."""
    rng = np.random.default_rng(4)
    X = rng.uniform(0, 1, (2000, 1))
    f = lambda X: np.sin(2 * np.pi * X[:, 0])  # noqa: E731
    model = LWPR(n_passes=5, random_state=0).fit(X, f(X) + rng.normal(0, 0.1, 2000))
    T = np.linspace(0.05, 0.95, 181)[:, None]
    assert nmse(model, T, f) < 0.01                   # 0.0035 with 12 RFs
    assert model.predict(T).shape == (181,)
    assert set(model.fields_.ints[: model.fields_.n, 1]) == {1}


def test_multi_output_learns_each_output_independently():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (3000, 2))
    Y = np.c_[cross(X), np.sin(3 * X[:, 0]), X @ [0.5, -1.0]] + rng.normal(0, 0.05, (3000, 3))
    model = LWPR(n_passes=3, random_state=0, **CROSS).fit(X, Y)
    pred, misses = model.predict(GRID, return_misses=True)
    assert pred.shape == misses.shape == (len(GRID), 3)
    truth = np.c_[cross(GRID), np.sin(3 * GRID[:, 0]), GRID @ [0.5, -1.0]]
    assert np.all(np.mean((pred - truth) ** 2, axis=0) / np.var(truth, axis=0) < 0.05)
    assert len(model.n_receptive_fields_) == 3
    # each output has its own model: the first one alone learns the same thing
    alone = LWPR(n_passes=3, random_state=0, **CROSS).fit(X, Y[:, 0])
    assert np.allclose(alone.predict(GRID), pred[:, 0], atol=1e-12)


def test_same_random_state_same_model():
    X, y = cross_data(6, 1000)
    a = LWPR(n_passes=3, random_state=7, **CROSS).fit(X, y)
    b = LWPR(n_passes=3, random_state=7, **CROSS).fit(X, y)
    c = LWPR(n_passes=3, random_state=8, **CROSS).fit(X, y)
    assert np.array_equal(a.predict(GRID), b.predict(GRID))
    assert a.n_receptive_fields_ == b.n_receptive_fields_
    assert not np.array_equal(a.predict(GRID), c.predict(GRID))   # the order of the passes


@pytest.mark.parametrize("options, bound", [
    (dict(diag_only=False), 0.025),            # 0.0202
    (dict(meta=True), 0.02),                   # 0.0152
    (dict(diag_only=False, meta=True), 0.02),  # 0.0153
    (dict(kernel="bisquare"), 0.02),           # 0.0123
])
def test_options_full_metric_meta_and_bisquare(options, bound):
    X, y = cross_data(0, 20_000)
    model = LWPR(n_passes=1, shuffle=False, **{**CROSS, **options}).fit(X, y)
    assert nmse(model) < bound


def test_full_metric_learns_off_diagonal_entries_and_fixed_metric_keeps_init_D():
    X, y = cross_data(7, 2000)
    full = LWPR(**{**CROSS, "diag_only": False}).fit(X, y)
    F = full.fields_
    assert np.abs(F.M[: F.n, 0, 1]).max() > 0.0 and np.all(F.M[: F.n, 1, 0] == 0.0)
    fixed = LWPR(update_D=False, **CROSS).fit(X, y)
    F = fixed.fields_
    assert np.array_equal(F.M[: F.n], np.broadcast_to(np.sqrt(50.0) * np.eye(2), (F.n, 2, 2)))


def test_bisquare_kernel_has_compact_support(cross_model):
    X, y = cross_data(8, 5000)
    model = LWPR(kernel="bisquare", activation_cutoff=0.0, **CROSS).fit(X, y)
    _, misses = model.predict(np.array([[3.0, 3.0]]), return_misses=True)
    assert misses.all()                      # zero activation beyond q = 4, even at cutoff 0


def test_pruning_removes_overlapping_fields():
    rng = np.random.default_rng(8)
    X = rng.uniform(-1, 1, (3000, 2))
    y = X @ [1.0, -2.0] + rng.normal(0, 0.05, 3000)
    kept = LWPR(random_state=0, w_gen=0.4).fit(X, y)
    pruned = LWPR(random_state=0, w_gen=0.4, w_prune=0.5).fit(X, y)
    assert pruned.n_receptive_fields_[0] < kept.n_receptive_fields_[0]
    T = rng.uniform(-0.9, 0.9, (200, 2))
    rms = np.sqrt(np.mean((pruned.predict(T) - T @ [1.0, -2.0]) ** 2))
    assert rms < 0.05


def test_n_params_counts_centres_metrics_and_local_models():
    X = np.random.default_rng(9).uniform(-1, 1, (500, 3))
    y = np.c_[np.sin(X.sum(axis=1)), X[:, 0]]
    for diag_only, metric in ((True, 3), (False, 6)):
        model = LWPR(diag_only=diag_only, init_D=4.0).fit(X, y)
        F = model.fields_
        per_rf = 3 + metric + 3 + 1                   # centre, metric, input mean, beta0
        per_direction = 3 + 3 + 1                     # U, P, beta
        assert model.n_params_ == F.n * per_rf + F.ints[: F.n, 1].sum() * per_direction
        assert isinstance(model.n_params_, int) and model.n_params_ > 0


@pytest.mark.parametrize("params, message", [
    (dict(w_gen=1.5), r"'w_gen' parameter of LWPR must be a float in the range \(0.0, 1.0\)"
                      r"\. Got 1.5"),
    (dict(init_lambda=1.2), r"'init_lambda' parameter of LWPR .* Got 1.2"),
    (dict(add_threshold=0), r"'add_threshold' parameter of LWPR .* Got 0"),
    (dict(penalty=-1e-6), r"'penalty' parameter of LWPR .* Got -1e-06"),
    (dict(kernel="cauchy"), r"'kernel' parameter of LWPR must be a str among .*Got 'cauchy'"),
    (dict(n_passes=0), r"'n_passes' parameter of LWPR .* Got 0"),
    (dict(meta="yes"), r"'meta' parameter of LWPR must be an instance of 'bool'"),
    (dict(init_D=-1.0), r"'init_D' parameter of LWPR .* Got -1.0"),
    (dict(init_D=[-1.0, 1.0]), r"init_D must be positive definite, got \[-1.0, 1.0\]"),
    (dict(init_D=[[2.0, 1.0], [1.0, 2.0]]), r"init_D must be diagonal when diag_only=True"),
    (dict(init_D=[1.0, 2.0, 3.0]), r"init_D must be a scalar, a length-2 diagonal"),
    (dict(init_alpha=[[1.0, 1.0], [1.0, 0.0]]), r"init_alpha must be a positive scalar"),
    (dict(norm_in=[1.0, 2.0, 3.0]), r"norm_in must be None, a positive scalar or 2 positive"),
])
def test_bad_parameters_are_refused_by_name(params, message):
    with pytest.raises(ValueError, match=message):
        LWPR(**params).fit(np.zeros((3, 2)), np.zeros(3))


def test_bad_input_is_refused():
    X, y = cross_data(9, 50)
    model = LWPR().fit(X, y)
    with pytest.raises(ValueError, match="2 features"):
        model.predict(X[:, :1])
    with pytest.raises(ValueError, match="2 features"):
        model.partial_fit(np.c_[X, X], y)
    with pytest.raises(ValueError, match="y has 2 outputs, but LWPR was fitted with 1"):
        model.partial_fit(X, np.c_[y, y])
    with pytest.raises(NotFittedError):
        LWPR().predict(X)


def test_scikit_learn_conformance():
    """check_estimator's regression data are 200 samples of 10 standardized features. At the
    library's init_D = 25 nearly every one of them gets an RF of its own that never becomes
    trustworthy, so the default instance predicts 0 and fails the one check that asks for a
    training score > 0.5; every other check passes. At an init_D for such data all do."""
    results = check_estimator(LWPR(init_D=1.0), on_fail=None)
    failed = [(r["check_name"], str(r["exception"])) for r in results if r["status"] == "failed"]
    assert not failed
    results = check_estimator(LWPR(), on_fail=None, expected_failed_checks={
        "check_regressors_train": "init_D = 25 is too narrow for 10-D standardized data"})
    failed = [(r["check_name"], str(r["exception"])) for r in results if r["status"] == "failed"]
    assert not failed
