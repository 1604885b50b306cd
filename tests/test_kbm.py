import math

import numpy as np
import pytest

import robots
from learners.kbm import KBMLeastSquares, basis
from suite.sampling import sample_intra

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("d", [2, 3, 4, 5, 6])
def test_llms_is_exact_on_the_whole_range(d):
    """Noise-free FK from 2*3^d samples of Theta(90 deg) -> exact over +-170 deg (< 1e-6 mm)."""
    robot = robots.load(f"dh{d}")
    Q = sample_intra(RNG, 2 * 3**d, d, math.radians(90))
    model = KBMLeastSquares().fit(Q, robot.fk(Q))
    Qt = RNG.uniform(-math.radians(170), math.radians(170), (4000, d))
    err_mm = 1000 * np.linalg.norm(model.predict(Qt) - robot.fk(Qt), axis=1)
    assert err_mm.max() < 1e-6


def test_basis_is_eq_3_19_with_weights_3_21():
    """Against the unnormalized tensor product of Eq. 3.19 with gamma_i = cos(a)^count(i)."""
    d, alpha = 3, 0.7
    Q = RNG.uniform(-1.5, 1.5, (50, d))
    t = np.tan(Q / 2) / (2 * np.tan(alpha / 2)) + 0.5
    bern = [lambda t: (1 - t) ** 2, lambda t: 2 * t * (1 - t), lambda t: t**2]
    idx = basis.index_table(d)
    num = np.ones((50, 3**d))
    for col, i in enumerate(idx):  # iota(i) = i1 + 3 i2 + 9 i3
        assert col == sum(int(i[j]) * 3**j for j in range(d))
        gamma = math.cos(alpha) ** int((i == 1).sum())
        num[:, col] = gamma * np.prod([bern[i[j]](t[:, j]) for j in range(d)], axis=0)
    expected = num / num.sum(axis=1, keepdims=True)
    assert np.abs(basis.design_matrix(Q, alpha) - expected).max() < 1e-13


def test_one_joint_traces_a_circle():
    """The univariate rational curve with weights (1, cos a, 1) is a circle in theta (3.15)."""
    alpha = 0.6
    theta = np.linspace(-3, 3, 101)
    B = basis.design_matrix(theta[:, None], alpha)
    # control points of the unit circle: ends at -+alpha, middle at the tangents' crossing
    P = np.array([[math.cos(alpha), -math.sin(alpha)], [1 / math.cos(alpha), 0.0],
                  [math.cos(alpha), math.sin(alpha)]])
    assert np.abs(B @ P - np.c_[np.cos(theta), np.sin(theta)]).max() < 1e-12


def test_minimum_norm_solution_below_3_to_the_d():
    d = 4
    Q = RNG.uniform(-0.8, 0.8, (40, d))
    Y = RNG.normal(size=(40, 3))
    model = KBMLeastSquares().fit(Q, Y)
    B = basis.design_matrix(Q, model.alpha)
    assert np.allclose(model.control_points_, np.linalg.pinv(B) @ Y, atol=1e-10)
    assert np.allclose(model.predict(Q), Y, atol=1e-10)  # interpolates its few samples


def test_cholesky_solver_equals_lstsq():
    robot = robots.load("dh3")
    Q = RNG.uniform(-1, 1, (200, 3))
    Y = robot.fk(Q + RNG.normal(0, 0.02, Q.shape))
    a = KBMLeastSquares(solver="lstsq").fit(Q, Y).control_points_
    b = KBMLeastSquares(solver="cholesky").fit(Q, Y).control_points_
    assert np.abs(a - b).max() < 1e-8


def test_auto_solver_takes_the_normal_equations_only_where_they_match_the_svd(monkeypatch):
    from learners import linear
    robot = robots.load("dh4")
    Q = RNG.uniform(-0.8, 0.8, (400, 4))
    Y = robot.fk(Q + RNG.normal(0, 0.02, Q.shape))
    Qx = RNG.uniform(-1.6, 1.6, (500, 4))  # twice the box: coefficient errors show here
    svd = KBMLeastSquares(solver="lstsq").fit(Q, Y)
    calls = []
    real = np.linalg.lstsq
    monkeypatch.setattr(linear.np.linalg, "lstsq", lambda *a, **k: calls.append(1) or real(*a, **k))
    auto = KBMLeastSquares().fit(Q, Y)
    assert not calls and auto.rank_ == 81  # well-conditioned: no SVD
    ref = svd.predict(Qx)
    assert np.abs(auto.predict(Qx) - ref).max() < 1e-10 * np.abs(ref).max()
    # 90 samples of a tenth of the box for 81 parameters: cond(B^T B) far beyond 1e10
    Qn = RNG.uniform(-0.08, 0.08, (90, 4))
    ill = KBMLeastSquares().fit(Qn, robot.fk(Qn))
    assert calls and np.array_equal(
        ill.control_points_, KBMLeastSquares(solver="lstsq").fit(Qn, robot.fk(Qn)).control_points_)


def test_one_dimensional_target_gives_one_dimensional_prediction():
    Q = RNG.uniform(-1, 1, (30, 2))
    pred = KBMLeastSquares().fit(Q, np.sin(Q[:, 0])).predict(Q)
    assert pred.shape == (30,)


@pytest.mark.parametrize("alpha, match", [
    (math.pi / 2, "alpha must .*cos\\(alpha\\) != 0, got 1.5707963"),
    (0.0, "'alpha' parameter of KBMLeastSquares must be a float in the range \\(0.0, 3.14.*Got 0.0"),
    (-0.3, "'alpha' parameter .* Got -0.3"), (math.pi, "'alpha' parameter .* Got 3.14")])
def test_alpha_that_breaks_the_circle_is_refused(alpha, match):
    with pytest.raises(ValueError, match=match):
        KBMLeastSquares(alpha=alpha).fit(np.zeros((5, 2)), np.zeros((5, 3)))


def test_bad_input_is_refused_by_name():
    Q, Y = RNG.uniform(-1, 1, (30, 3)), RNG.normal(size=(30, 3))
    bad = Q.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        KBMLeastSquares().fit(bad, Y)
    Yinf = Y.copy()
    Yinf[0, 0] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        KBMLeastSquares().fit(Q, Yinf)
    model = KBMLeastSquares().fit(Q, Y)
    with pytest.raises(ValueError, match="3 features"):
        model.predict(Q[:, :2])
    with pytest.raises(ValueError, match="minimum of 2"):
        KBMLeastSquares().fit(Q[:1], Y[:1])
    with pytest.raises(ValueError, match="'solver' parameter of KBMLeastSquares must be .*Got 'qr'"):
        KBMLeastSquares(solver="qr").fit(Q, Y)
    with pytest.raises(ValueError, match="cholesky.*n_samples >= 3\\*\\*n_dof = 27"):
        KBMLeastSquares(solver="cholesky").fit(Q[:20], Y[:20])


def test_unfitted_predict_is_refused():
    from sklearn.exceptions import NotFittedError
    with pytest.raises(NotFittedError):
        KBMLeastSquares().predict(np.zeros((2, 2)))

