"""Decomposition without intermediate markers (thesis chapter 5, section 6.3)."""
import math
import pickle

import numpy as np
import pytest
from sklearn.utils.estimator_checks import check_estimator

import learners
import robots
from learners.decomposition import (Decomposition, DecompositionError, expected_failed_checks,
                                    fit_independent, independent_exploration, part_lengths)
from learners.kbm import KBMLeastSquares
from learners.kbm.delta import KBMDelta
from learners.kbm.pose import pose_targets

DELTA = math.pi / 4  # Theta_intra(45 deg) of section 6.3


def box(n, d, seed=1, delta=DELTA):
    return np.random.default_rng(seed).uniform(-delta, delta, (n, d))


def pos_err_mm(est, robot, Q):
    return 1000 * np.linalg.norm(est.predict(Q) - robot.fk(Q), axis=1)


def robot_jacobian(robot, Q):
    return robot.jacobian(Q)[:, :3]


@pytest.fixture(scope="module")
def dh8():
    return robots.load("dh8")


# -- exactness (section 6.3.1: KBM parts represent the partial kinematics with zero error) -----

def test_kbm_parts_reproduce_dh8_exactly(dh8):
    est = fit_independent(dh8, "kbm-llms", split=4, random_state=0)
    assert est.lengths_ == (4, 4) and est.n_params_ == 2 * 3**4 * 12
    Q = np.vstack([box(2000, 8), box(500, 8, seed=2, delta=math.pi / 2)])
    assert pos_err_mm(est, dh8, Q).max() < 1e-6          # measured 2e-9 mm (4e-11 mm on 45 deg)
    assert np.abs(est.predict_pose(Q) - dh8.fk_pose(Q)).max() < 1e-9
    # Eq. 5.10 with the KBM's analytic part Jacobians against MuJoCo's mj_jacSite
    assert np.abs(est.jacobian(Q[:20]) - robot_jacobian(dh8, Q[:20])).max() < 1e-9


def test_any_reference_configuration_and_a_callable_fk(dh8):
    ref = box(1, 8, seed=5)[0]
    data = independent_exploration(dh8.fk_pose, 3, None, 0, DELTA, ref)
    assert [len(x) for x in data.X_sets] == [2 * 3**3, 2 * 3**5]       # default 2 * 3**l
    np.testing.assert_array_equal(data.X_sets[0][:, 3:], np.tile(ref[3:], (54, 1)))
    np.testing.assert_array_equal(data.X_sets[1][:, :3], np.tile(ref[:3], (486, 1)))
    est = Decomposition(split=3).fit_explored(*data)
    assert est.lengths_ == (3, 5)
    assert pos_err_mm(est, dh8, box(1000, 8)).max() < 1e-6


def test_fit_on_the_concatenated_sets_and_flat_targets(dh8):
    data = independent_exploration(dh8, 4, 200, 3)
    X, T = np.vstack(data.X_sets), np.vstack(data.Y_sets)
    perm = np.random.default_rng(0).permutation(len(X))
    est = Decomposition(split=4).fit(X[perm], pose_targets(T[perm]))   # (n, 12) targets
    np.testing.assert_array_equal(est.reference_, np.zeros(8))
    assert pos_err_mm(est, dh8, box(1000, 8)).max() < 1e-6


def test_alg15_through_n1_for_arbitrary_medial_angles(dh8):
    data = independent_exploration(dh8, 4, 200, 0, via_model=True)
    assert np.ptp(data.X_sets[1][:, :4], axis=0).min() > 1.0    # xi moves in the second set
    est = Decomposition(split=4).fit_explored(*data)
    assert pos_err_mm(est, dh8, box(1000, 8)).max() < 1e-6


def test_recursive_decomposition_of_dh12_into_three_chains():
    dh12 = robots.load("dh12")
    est = fit_independent(dh12, "kbm-llms", parts=3, random_state=0)
    assert est.lengths_ == (4, 4, 4) and len(est.parts_) == 3
    Q = box(1000, 12)
    assert pos_err_mm(est, dh12, Q).max() < 1e-6         # measured 8e-11 mm
    assert np.abs(est.jacobian(Q[:10]) - robot_jacobian(dh12, Q[:10])).max() < 1e-9
    assert part_lengths(12, parts=(4, 4, 4)) == (4, 4, 4)
    assert part_lengths(10, parts=3) == (4, 4, 2)           # Alg. 13: chains of l = 4, rest last


# -- PSOM parts on a lattice (Fig. 6.11, Table 6.1) --------------------------------------------

def test_psom_parts_interpolate_the_lattice(dh8):
    """Two 4-DoF PSOMs whose neurons are the observed poses on a regular lattice. Thesis
    Table 6.1 (decomposition): n_d = 162 -> 40 mm, 512 -> 4.2 mm, 1250 -> 0.3 mm; measured
    here 48.1, 5.5 and 0.33 mm mean error on Theta(45 deg)."""
    Q = box(2000, 8)
    means = {}
    for k in (3, 4, 5):
        est = fit_independent(dh8, f"psom:fit_mode=grid,nodes_per_dim={k}", split=4, grid=k)
        means[k] = pos_err_mm(est, dh8, Q).mean()
        # on the lattice of the whole chain the interpolation is exact
        nodes = np.linspace(-DELTA, DELTA, k)
        Qn = nodes[np.random.default_rng(k).integers(0, k, (200, 8))]
        assert pos_err_mm(est, dh8, Qn).max() < 1e-9
    assert means[3] < 60 and means[4] < 8 and means[5] < 0.5
    # PSOM has no jacobian: Eq. 5.10 by difference quotients of the parts, consistent with the
    # composite's own derivative
    h, q = 1e-5, Q[:5]
    num = np.stack([(est.predict(q + h * e) - est.predict(q - h * e)) / (2 * h)
                    for e in np.eye(8)], axis=2)
    assert np.abs(est.jacobian(q) - num).max() < 1e-7


def test_other_inner_learners_and_one_per_part():
    dh4 = robots.load("dh4")
    Q = box(300, 4)
    gmr = fit_independent(dh4, "gmr:n_components=8", split=2, n_samples=400)
    assert pos_err_mm(gmr, dh4, Q).mean() < 30            # measured 14 mm
    mixed = fit_independent(dh4, ("psom:fit_mode=grid,nodes_per_dim=5", "kbm-llms"), split=2,
                            grid=5)
    assert type(mixed.parts_[0]).__name__ == "PSOM" and isinstance(mixed.parts_[1], KBMLeastSquares)
    assert pos_err_mm(mixed, dh4, Q).mean() < 1.0
    assert mixed.jacobian(Q[:3]).shape == (3, 3, 4)
    user = fit_independent(dh4, "tests.plugins:MeanLearner", split=2)   # a user's plug-in
    assert user.predict(Q).shape == (300, 3)
    est = learners.create("decomposition:split=2,inner=psom")
    assert isinstance(est, Decomposition) and est.inner == "psom"


# -- concurrent learning (Alg. 16, section 6.3.2) ----------------------------------------------

def _kbm_delta_start(robot, split):
    """Parts that represent `robot` exactly, learning further by the delta rule at rate 1
    (Fig. 6.17: 'the models perfectly represent the kinematics before the deformation')."""
    exact = fit_independent(robot, "kbm-llms", split=split)
    inner = tuple(KBMDelta(learning_rate=1.0, init=p.control_points_) for p in exact.parts_)
    return inner, independent_exploration(robot, split, 5, 0)


def test_concurrent_learning_finds_the_unique_decomposition():
    """Eq. 5.15: after concurrent learning n_2(mu) = C k_2(mu) with C = n_2(mu~), so
    n_2(mu~)^-1 n_2(mu) = k_2(mu), although n_2 itself drifts away from k_2 (C != I)."""
    dh4 = robots.load("dh4")
    start = robots.with_joint_offsets(dh4, np.full(4, math.radians(10)))
    inner, data = _kbm_delta_start(start, 2)
    est = Decomposition(inner=inner, split=2, nu=0.5, batch_size=10).fit_explored(*data)
    Q = box(200, 4, seed=7)
    T = dh4.fk_pose(Q)
    for _ in range(60):
        est.partial_fit(Q, T)
    Qt = box(500, 4, seed=8)
    err = pos_err_mm(est, dh4, Qt)
    n1, n2 = est.predict_parts(Qt)
    C = est.predict_parts(np.zeros((1, 4)))[1][0]
    mu = Qt.copy()
    mu[:, :2] = 0.0
    k2 = np.linalg.solve(dh4.fk_pose(np.zeros((1, 4))), dh4.fk_pose(mu))   # Eq. 5.5, mu~ = 0
    resid = np.abs(np.linalg.solve(C, n2) - k2).max()
    drift = np.abs(n2 - k2).max()
    xi = Qt.copy()
    xi[:, 2:] = 0.0
    resid1 = np.abs(n1 @ C - dh4.fk_pose(xi)).max()           # n_1 = k_1 C^-1
    # measured: mean error 89 mm -> 0.0013 mm; residues 8e-6 and 5e-6 (max over the entries, m
    # and dimensionless); drift of n_2 from k_2 0.048 (|C - I| = 0.041)
    assert err.mean() < 0.01
    assert resid < 1e-4 and resid1 < 1e-4 and drift > 100 * resid


@pytest.mark.parametrize("adapt", ["both", "first", "second"])
def test_kbm_decomposition_adapts_to_a_tool(adapt):
    """Section 5.4.2: a tool (k T) is absorbed by n_2 alone (Eq. 5.22) but not by n_1 alone
    (Eq. 5.21 holds only for T = I). dh6, two 3-DoF KBMs, delta rule at rate 1, 500 samples.
    Measured mean error from 200 mm: both 7.7, first 182, second 3.8 mm."""
    dh6 = robots.load("dh6")
    inner, data = _kbm_delta_start(dh6, 3)
    est = Decomposition(inner=inner, split=3, adapt=adapt).fit_explored(*data)
    tool = robots.with_tool(dh6, 0.2)
    Qt = box(500, 6, seed=3)
    before = pos_err_mm(est, tool, Qt).mean()
    Q = box(500, 6, seed=4)
    est.partial_fit(Q, tool.fk_pose(Q))
    after = pos_err_mm(est, tool, Qt).mean()
    assert before == pytest.approx(200.0, abs=0.1)
    limit = {"both": 15.0, "second": 6.0}.get(adapt)
    if limit is None:
        assert after > 100.0
    else:
        assert after < limit


def test_kbm_decomposition_adapts_to_a_joint_shift():
    """Fig. 6.16/6.17: 10 deg on every joint, both parts learning (nu = 0.5). dh6, 1000 samples:
    mean error 148 -> 2.8 mm (measured); one part alone cannot absorb it (n_1 alone 59 mm,
    n_2 alone 62 mm)."""
    dh6 = robots.load("dh6")
    shifted = robots.with_joint_offsets(dh6, np.full(6, math.radians(10)))
    Q, Qt = box(1000, 6, seed=5), box(500, 6, seed=6)
    out = {}
    for adapt in ("both", "first"):
        inner, data = _kbm_delta_start(dh6, 3)
        est = Decomposition(inner=inner, split=3, adapt=adapt).fit_explored(*data)
        est.partial_fit(Q, shifted.fk_pose(Q))
        out[adapt] = pos_err_mm(est, shifted, Qt).mean()
    assert out["both"] < 5.0 and out["first"] > 40.0
    assert est.n_samples_seen_ == 1000


def test_psom_decomposition_adapts_to_a_tool():
    """Fig. 6.15: dh5, PSOMs on a 3-node lattice, delta rule (rate 0.5), nu = 0.5. The lattice
    PSOM's own error on the unchanged robot is 26.3 mm; after 1000 samples with the tool (from
    215 mm): both 21.5 mm, n_1 alone 154 mm, n_2 alone 32.9 mm (measured)."""
    dh5 = robots.load("dh5")
    tool = robots.with_tool(dh5, 0.2)
    Q, Qt = box(1000, 5, seed=9), box(500, 5, seed=10)
    out = {}
    for adapt in ("both", "first"):
        est = fit_independent(dh5, "psom:fit_mode=grid,learning_rate=0.5", split=2, grid=3,
                              adapt=adapt)
        floor = pos_err_mm(est, dh5, Qt).mean()
        est.partial_fit(Q, tool.fk_pose(Q))
        out[adapt] = pos_err_mm(est, tool, Qt).mean()
    assert 20 < floor < 30
    assert out["both"] < 1.2 * floor and out["first"] > 100.0


# -- bad input ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dh8_sets(dh8):
    data = independent_exploration(dh8, 4, 100, 0)
    return np.vstack(data.X_sets), np.vstack(data.Y_sets)


@pytest.mark.parametrize("split", [0, 8, 9])
def test_split_outside_the_chain_is_refused(dh8_sets, split):
    X, T = dh8_sets
    with pytest.raises(ValueError, match="split"):
        Decomposition(split=split).fit(X, T)


def test_split_message_names_value_and_range(dh8_sets):
    X, T = dh8_sets
    with pytest.raises(DecompositionError, match=r"split must be an integer in 1 \.\.\. 7 .*got 8"):
        Decomposition(split=8).fit(X, T)


def test_robot_with_fewer_joints_than_the_split_is_refused():
    with pytest.raises(DecompositionError, match="split=5 needs a chain of at least 6 joints.*'dh4' has 4"):
        fit_independent(robots.load("dh4"), split=5)


def test_concurrent_learning_needs_partial_fit(dh8_sets):
    X, T = dh8_sets
    est = Decomposition(inner="kbm-llms", split=4).fit(X, T)
    with pytest.raises(DecompositionError, match=r"needs inner learners with partial_fit; part 1 "
                                                 r"\(KBMLeastSquares\)"):
        est.partial_fit(X[:5], T[:5])
    with pytest.raises(DecompositionError, match="refines initialized parts"):
        Decomposition(inner="kbm-delta", split=4).partial_fit(X[:5], T[:5])


@pytest.mark.parametrize("nu", [0.0, 1.0, 1.5, -0.2])
def test_learn_ratio_outside_the_open_interval_is_refused(dh8_sets, nu):
    X, T = dh8_sets
    with pytest.raises(ValueError, match=r"'nu' parameter .* range \(0(\.0)?, 1(\.0)?\).*Got"):
        Decomposition(split=4, nu=nu).fit(X, T)


def test_bad_shares_and_adapt_are_refused(dh8_sets):
    X, T = dh8_sets
    inner = tuple(KBMDelta(learning_rate=1.0) for _ in range(2))
    est = Decomposition(inner=inner, split=4).fit(X, T)
    est.set_params(nu=(0.7, 0.7))
    with pytest.raises(DecompositionError, match="nu as a sequence must give 2 shares"):
        est.partial_fit(X[:2], T[:2])
    est.set_params(nu=0.5, adapt=(2,))
    with pytest.raises(DecompositionError, match="adapt as a sequence must list part indices in 0 ... 1"):
        est.partial_fit(X[:2], T[:2])
    est.set_params(adapt="third")
    with pytest.raises(ValueError, match="'adapt' parameter"):
        est.partial_fit(X[:2], T[:2])


def _spoil(T, how):
    T = T.copy()
    if how == "scaled":
        T[0, :3, :3] *= 1.1
    elif how == "reflected":
        T[0, :3, 0] *= -1.0
    elif how == "last row":
        T[0, 3, 0] = 0.5
    elif how == "sheared":
        T[0, 0, 1] += 0.01
    return T


@pytest.mark.parametrize("how", ["scaled", "reflected", "last row", "sheared"])
def test_poses_that_are_not_rigid_are_refused(dh8_sets, how):
    X, T = dh8_sets
    with pytest.raises(DecompositionError, match="Y must hold rigid transforms.*pose 0 deviates"):
        Decomposition(split=4).fit(X, _spoil(T, how))


def test_targets_of_the_wrong_shape_are_refused(dh8_sets):
    X, T = dh8_sets
    with pytest.raises(DecompositionError, match=r"\(n_samples, 4, 4\) .* or \(n_samples, 12\)"):
        Decomposition(split=4).fit(X, T[:, :3, 3])


def test_arbitrary_data_is_refused_by_fit(dh8, dh8_sets):
    Q = box(300, 8)
    with pytest.raises(DecompositionError, match=r"needs X to consist of constrained sets.*part\(s\) "
                                                 r"\[1, 2\] never take the same values twice"):
        Decomposition(split=4).fit(Q, dh8.fk_pose(Q))
    X, T = dh8_sets
    X, T = np.vstack([X, Q]), np.vstack([T, dh8.fk_pose(Q)])   # the sets plus arbitrary rows
    with pytest.raises(DecompositionError, match="but 300 of 500 rows move joints of several parts"):
        Decomposition(split=4).fit(X, T)


def test_unconstrained_sets_are_refused_by_fit_explored(dh8):
    data = independent_exploration(dh8, 4, 50, 0)
    X1 = data.X_sets[1].copy()
    X1[3, 0] = 0.1
    with pytest.raises(DecompositionError, match=r"X_sets\[1\] must keep every joint outside part 2 "
                                                 r"\(joints 5-8\) at the reference; joints \[1\]"):
        Decomposition(split=4).fit_explored(data.X_sets[:1] + (X1,), *data[1:])


def test_layout_errors():
    with pytest.raises(DecompositionError, match="parts=4: Alg. 13 .* gives 3 parts"):
        part_lengths(5, parts=4)
    with pytest.raises(DecompositionError, match="summing to the 8 joints"):
        part_lengths(8, parts=(4, 3))
    with pytest.raises(DecompositionError, match="split or parts, not both"):
        part_lengths(8, split=4, parts=2)
    with pytest.raises(DecompositionError, match="one learner per part"):
        fit_independent(robots.load("dh4"), inner=("psom", "psom", "psom"), split=2)


# -- the estimator contract --------------------------------------------------------------------

def test_pickle_and_clone_keep_predictions(dh8_sets, dh8):
    X, T = dh8_sets
    est = Decomposition(split=4).fit(X, T)
    again = pickle.loads(pickle.dumps(est))
    Q = box(50, 8)
    np.testing.assert_array_equal(again.predict(Q), est.predict(Q))
    with pytest.raises(ValueError, match="8 features"):
        est.predict(Q[:, :7])


def test_scikit_learn_conformance():
    results = check_estimator(Decomposition(), on_fail=None,
                              expected_failed_checks=expected_failed_checks())
    failed = [(r["check_name"], str(r["exception"])) for r in results if r["status"] == "failed"]
    assert not failed


def test_bench_runs(capsys):
    from suite.app.bench.decomposition import bench
    bench(n_samples=2000, repeats=1)
    assert "ratio" in capsys.readouterr().out
