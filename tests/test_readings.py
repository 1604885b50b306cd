"""The learner parameters and test splits behind the thesis's other readings (issue 12): kbm-pls
with one e_max per output, kbm-symmetry's step rule as Alg. 12 prints it, the fixed-box
extrapolation split of the kinematics data (extra45) and the one-input-out split of the dynamics
data (extra1)."""
import math

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import learners
from learners.fill import fill
import robots
from learners.kbm.pls import KBMPartialLeastSquares
from learners.kbm.symmetry import KBMSymmetry
from suite.data import dynamics, kinematics
from suite.protocol import Cell
from suite.sampling import joint_noise, sample_intra
from suite.protocol import UsageError
from suite.schedules import check_learner, new_model

D45 = math.radians(45)


@pytest.fixture(autouse=True)
def one_blas_thread():
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def noisy(d=3, n=200, sigma_deg=2.0, seed=0):
    rng = np.random.default_rng(seed)
    body = robots.load(f"dh{d}")
    Q = sample_intra(rng, n, d, D45)
    Y_true = body.fk(Q)
    return Q, body.fk(Q + joint_noise(rng, Q.shape, math.radians(sigma_deg))), Y_true


# -- kbm-pls: e_max per output -----------------------------------------------------------------

def test_vector_e_max_is_one_pls_fit_per_output():
    Q, Y, Y_true = noisy()
    e_max = np.abs(Y - Y_true).mean(axis=0)
    assert len(set(np.round(e_max, 6))) == 3   # three different thresholds
    both = KBMPartialLeastSquares(e_max=tuple(e_max)).fit(Q, Y)
    for j in range(3):
        one = KBMPartialLeastSquares(e_max=float(e_max[j])).fit(Q, Y[:, j])
        np.testing.assert_allclose(both.control_points_[:, j], one.control_points_[:, 0],
                                   rtol=1e-12, atol=1e-12)
        assert both.n_projections_[j] == one.n_projections_[0]
    # a float is the same threshold for every output
    pooled = KBMPartialLeastSquares(e_max=float(e_max.mean())).fit(Q, Y)
    same = KBMPartialLeastSquares(e_max=[float(e_max.mean())] * 3).fit(Q, Y)
    np.testing.assert_array_equal(pooled.control_points_, same.control_points_)


def test_vector_e_max_is_checked():
    Q, Y, _ = noisy(n=60)
    with pytest.raises(ValueError, match="one value per output"):
        KBMPartialLeastSquares(e_max=(0.01, 0.02)).fit(Q, Y)
    with pytest.raises(ValueError, match=">= 0"):
        KBMPartialLeastSquares(e_max=(0.01, -0.02, 0.0)).fit(Q, Y)
    with pytest.raises(ValueError, match="filled in"):
        KBMPartialLeastSquares(e_max="measured-noise-per-coordinate").fit(Q, Y)
    with pytest.raises(learners.LearnerError, match="e_max"):
        learners.create("kbm-pls:e_max=lots", validate=True)


def test_measured_noise_fills_pooled_and_per_coordinate():
    import protocols
    protocol = protocols.get("fig-6.7b")
    for spec in protocol.learners:
        check_learner(protocol, spec)      # the fill words pass the up-front check
    values = kinematics.noise_fills(0.02, np.array([0.01, 0.03, 0.02]))
    pooled = fill(learners.create("kbm-pls:e_max=measured-noise"), values)
    largest = fill(learners.create("kbm-pls:e_max=measured-noise-max"), values)
    per = fill(learners.create("kbm-pls:e_max=measured-noise-per-coordinate"), values)
    assert pooled.e_max == 0.02 and largest.e_max == 0.03 and per.e_max == (0.01, 0.03, 0.02)
    with pytest.raises(ValueError, match="does not measure 'inbuilt-fk'.*measures: measured-"):
        fill(learners.create("kbm-delta:init=inbuilt-fk"), values)


def test_positions_fill_each_coordinate_its_own_noise():
    cell = Cell("t", "suite.data.kinematics:positions", "batch",
                "kbm-pls:e_max=measured-noise-per-coordinate",
                tuple(sorted({"robot": "dh3", "delta_deg": 45.0, "noise_deg": 2.0, "n_train": 300,
                              "n_test": 10, "splits": ("intra",)}.items())), 0, 0)
    data = kinematics.positions(cell)
    model = fill(learners.create(cell.learner), data.fills)
    assert len(model.e_max) == 3
    # pooled over the coordinates, the per-coordinate values are the cell's coord_noise_mm
    assert math.isclose(np.mean(model.e_max) * 1000.0, data.columns["coord_noise_mm"],
                        rel_tol=1e-12)


def test_joint_range_fills_the_cells_robot_and_each_data_function_measures_what_it_declares():
    cell = Cell("t", "suite.data.kinematics:positions", "batch",
                "lwpr:norm_in=joint-range",
                tuple(sorted({"robot": "dh3", "delta_deg": 45.0, "noise_deg": 2.0, "n_train": 50,
                              "n_test": 10, "splits": ("intra",)}.items())), 0, 0)
    data = kinematics.positions(cell)
    assert set(data.fills) == kinematics.positions.fill_words
    model = new_model(cell, data)
    lo, hi = robots.load("dh3").joint_ranges.T
    np.testing.assert_array_equal(model.norm_in, hi - lo)
    assert all(word in learners.fill.WORDS for word in kinematics.positions.fill_words)


def test_a_fill_word_the_data_does_not_measure_is_refused_before_any_cell():
    import protocols
    with pytest.raises(UsageError, match="'inbuilt-fk'.*does not measure; it measures: cell-robot, joint-range"):
        check_learner(protocols.get("fig-6.3a"), "kbm-delta:init=inbuilt-fk")
    check_learner(protocols.get("table-7.3"), "kbm-delta:init=inbuilt-fk")  # chapter 7 does
    # a data function that declares no word measures none
    with pytest.raises(UsageError, match="measures: no fill word"):
        check_learner(protocols.get("fig-6.9a"), "dbm-llms:alpha=measured-noise")


# -- kbm-symmetry: the step rule ---------------------------------------------------------------

def test_step_rule_as_printed_takes_uphill_steps():
    Q, Y, _ = noisy(d=3, n=120, sigma_deg=3.0)
    kw = dict(nu=0.5, max_iter=40)
    refuse = KBMSymmetry(**kw).fit(Q, Y)
    printed = KBMSymmetry(step_rule="as-printed", **kw).fit(Q, Y)
    assert (np.diff(refuse.loss_curve_) <= 0).all()
    assert (np.diff(printed.loss_curve_) > 0).any()
    # the two agree step for step until the first step that does not lower the loss
    first = int(np.flatnonzero(np.diff(refuse.loss_curve_) >= 0)[0]) + 1
    np.testing.assert_allclose(printed.loss_curve_[:first], refuse.loss_curve_[:first],
                               rtol=1e-10)
    assert printed.loss_curve_[first] > printed.loss_curve_[first - 1]
    with pytest.raises(learners.LearnerError, match="step_rule"):
        learners.create("kbm-symmetry:step_rule=sometimes", validate=True)


# -- the new test splits ---------------------------------------------------------------------

def kin_cell(delta_deg, splits):
    params = {"robot": "dh3", "delta_deg": delta_deg, "noise_deg": 1.0, "n_train": 30,
              "n_test": 400, "splits": splits}
    return Cell("t", "suite.data.kinematics:positions", "batch", "kbm-llms",
                tuple(sorted(params.items())), 0, 0)


def test_fixed_extra_split_is_the_same_for_every_delta():
    a = kinematics.positions(kin_cell(10.0, ("intra", "extra", "extra45")))
    b = kinematics.positions(kin_cell(90.0, ("intra", "extra", "extra45")))
    np.testing.assert_array_equal(a.tests["extra45"].X, b.tests["extra45"].X)
    Q = np.abs(a.tests["extra45"].X)
    out = Q > D45
    assert (out.sum(axis=1) == 1).all() and (Q <= 3 * D45 + 1e-12).all()
    # adding the split leaves the training data and the other splits as they were
    plain = kinematics.positions(kin_cell(10.0, ("intra", "extra")))
    np.testing.assert_array_equal(plain.X, a.X)
    np.testing.assert_array_equal(plain.Y, a.Y)
    for split in ("intra", "extra"):
        np.testing.assert_array_equal(plain.tests[split].X, a.tests[split].X)


def test_one_input_out_split_of_the_state_box():
    params = {"robot": "puma560_4dof", "delta_deg": 45.0, "qd_max": 0.25, "qdd_max": 1.0,
              "extra_delta_deg": 90.0, "n_train": 50, "n_test": 600, "noise_pct": 1.0}
    cell = lambda splits: Cell("t", "suite.data.dynamics:state_box", "batch", "dbm-llms",
                               tuple(sorted({**params, "splits": splits}.items())), 0, 0)
    with_it = dynamics.state_box(cell(("intra", "extra", "extra1")))
    X = np.abs(with_it.tests["extra1"].X)
    bound = np.repeat([D45, 0.25, 1.0], 4)
    out = X > bound
    assert (out.sum(axis=1) == 1).all() and (X <= 3 * bound + 1e-12).all()
    # every one of the 12 inputs is the one outside the box for some samples
    assert out.any(axis=0).all()
    plain = dynamics.state_box(cell(("intra", "extra")))
    np.testing.assert_array_equal(plain.Y, with_it.Y)
    for split in ("intra", "extra"):
        np.testing.assert_array_equal(plain.tests[split].X, with_it.tests[split].X)
