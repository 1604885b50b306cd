"""Baseline learners (GMR, GPR, PSOM, PSOM+) against answers known in closed form."""
import math

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from threadpoolctl import threadpool_limits

import learners
import robots
from learners.gmr import GaussianMixtureRegression
from learners.gpr import JITTER, GaussianProcess, _GaussianProcessRegressor
from learners.psom import PSOM, PSOMPlus, lagrange_basis, second_difference_operator

# Noise-free kinematics drives the GP's white noise to its floor; scikit-learn says so each time.
pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
_g = np.random.default_rng(5)
X3, Y3 = _g.uniform(-1, 1, (30, 2)), _g.normal(size=(30, 3))  # small data for the contract tests


@pytest.fixture
def rng():
    # one stream per test: the data do not depend on which tests ran before (xdist)
    return np.random.default_rng(11)


@pytest.fixture(autouse=True, scope="module")
def one_blas_thread():
    # `make test` runs two workers on two cores; BLAS threads on top of them oversubscribe the
    # machine (a 150-sample GPR fit took 23 s instead of 2 s).
    with threadpool_limits(limits=1):
        yield


def grid(k, d, span, rng):
    """All k**d lattice points of [-span, span]^d, shuffled."""
    axes = np.meshgrid(*[np.linspace(-span, span, k)] * d, indexing="ij")
    return rng.permutation(np.stack([a.ravel() for a in axes], axis=1))


def poly(X):
    """Degree 3 in x1 and 2 in x2 (< 4 nodes per joint), not a product of univariate terms."""
    x1, x2 = X[:, 0], X[:, 1]
    return (1 + x1 - 2 * x1**2 + 0.5 * x1**3) * (2 - x2 + 0.3 * x2**2) + x1**3 * x2**2 - x2


# -- Gaussian process ---------------------------------------------------------------------------

def test_gpr_with_fixed_kernel_is_the_closed_form_posterior(rng):
    X, Xs = rng.uniform(-1.5, 1.5, (40, 2)), rng.uniform(-2, 2, (25, 2))
    Y = robots.load("dh2").fk(X)
    c, ls, noise = 2.0, np.array([0.7, 1.3]), 1e-2
    gp = GaussianProcess(length_scale=ls, constant_value=c, noise_level=noise, optimizer=None,
                         normalize_y=False).fit(X, Y)

    def k(A, B):
        return c * np.exp(-0.5 * (((A[:, None, :] - B[None]) / ls) ** 2).sum(-1))

    Kn = k(X, X) + (noise + 1e-10) * np.eye(len(X))  # 1e-10: the learner's training jitter
    mean = k(Xs, X) @ np.linalg.solve(Kn, Y)
    var = c + noise - np.einsum("ij,ji->i", k(Xs, X), np.linalg.solve(Kn, k(X, Xs)))
    pred, std = gp.predict(Xs, return_std=True)
    assert np.abs(pred - mean).max() < 1e-10
    assert std.shape == (25, 3)
    assert np.abs(std - np.sqrt(var)[:, None]).max() < 1e-8


def test_gpr_learns_2dof_kinematics_and_one_joint(rng):
    robot = robots.load("dh2")
    X, Xt = rng.uniform(-1.5, 1.5, (120, 2)), rng.uniform(-1.4, 1.4, (300, 2))
    gp = GaussianProcess().fit(X, robot.fk(X))
    assert 1000 * np.linalg.norm(gp.predict(Xt) - robot.fk(Xt), axis=1).max() < 1.0  # mm
    x = np.linspace(-2, 2, 25)[:, None]
    gp1 = GaussianProcess().fit(x, np.sin(2 * x[:, 0]))
    xt = rng.uniform(-1.9, 1.9, (50, 1))
    pred, std = gp1.predict(xt, return_std=True)
    assert pred.shape == std.shape == (50,)
    assert np.abs(pred - np.sin(2 * xt[:, 0])).max() < 1e-3


def test_one_column_y_keeps_its_axis():
    x, y = X3[:, :1], np.sin(X3[:, :1])
    for est in (GaussianProcess(optimizer=None), GaussianMixtureRegression(n_components=2),
                PSOM(), PSOMPlus()):
        assert est.fit(x, y).predict(x).shape == (30, 1)
    assert GaussianProcess(optimizer=None).fit(x, y).predict(x, return_std=True)[1].shape == (30, 1)


def test_gpr_subset_of_data_above_max_samples(rng):
    X = rng.uniform(-1, 1, (60, 2))
    y = np.sin(X).sum(axis=1)
    small = GaussianProcess(max_samples=25, optimizer=None).fit(X, y)
    again = GaussianProcess(max_samples=25, optimizer=None).fit(X, y)
    assert small.n_fit_samples_ == 25
    assert np.array_equal(small.predict(X), again.predict(X))  # the subset is deterministic
    assert GaussianProcess(optimizer=None).fit(X, y).n_fit_samples_ == 60


def _gpr_pair(X, Y, normalize_y=True, kernel=None):
    """The learner's regressor and plain scikit-learn's with the same settings, kernel fixed."""
    kernel = GaussianProcess()._kernel(np.ones(X.shape[1])) if kernel is None else kernel
    ours = _GaussianProcessRegressor(kernel, alpha=JITTER, optimizer=None,
                                     normalize_y=normalize_y).fit(X, Y)
    plain = GaussianProcessRegressor(**ours.get_params(deep=False)).fit(X, Y)
    return ours, plain


@pytest.mark.parametrize("d, n_out, normalize_y", [(1, 3, True), (2, 1, True), (2, 3, True),
                                                   (6, 1, True), (6, 3, True), (6, 3, False)])
def test_gpr_likelihood_gradient_is_scikit_learns(rng, d, n_out, normalize_y):
    # The oracle is scikit-learn's own generic gradient (the (m, m, n_hyper) tensor), at random
    # theta within the bounds but for two corners where round-off, not the formula, exceeds
    # 1e-9 of the largest component (both measured against a 60-digit reference): a noise below
    # 1e-4, where K's condition number spoils both (sklearn's own error reached 5e-7 there), and
    # length scales below 0.1, where this gradient's expansion z^2 r - z M z cancels like
    # (spread of x / l)^2 (2e-9 at l = 0.016 on [-1, 1], sklearn's 3e-13).
    X = rng.uniform(-1, 1, (50, d))
    Y = np.sin(X @ rng.normal(size=(d, n_out))) + 0.01 * rng.normal(size=(50, n_out))
    ours, plain = _gpr_pair(X, Y[:, 0] if n_out == 1 else Y, normalize_y)  # 1 output: y 1-D
    assert ours.kernel_.theta.shape == (d + 2,)  # log c, log l_1..l_d, log s
    bounds = ours.kernel_.bounds
    for _ in range(6):
        theta = rng.uniform(bounds[:, 0], bounds[:, 1])
        theta[1:-1] = rng.uniform(math.log(0.1), bounds[1, 1], d)
        theta[-1] = rng.uniform(math.log(1e-4), bounds[-1, 1])
        value, grad = ours.log_marginal_likelihood(theta, eval_gradient=True)
        value_ref, grad_ref = plain.log_marginal_likelihood(theta, eval_gradient=True)
        assert abs(value - value_ref) <= 1e-12 * abs(value_ref)
        assert np.abs(grad - grad_ref).max() <= 1e-9 * np.abs(grad_ref).max()
        assert ours.log_marginal_likelihood(theta) == plain.log_marginal_likelihood(theta)
    # scikit-learn's semantics: the kernel is cloned unless clone_kernel=False, which sets it
    theta0 = ours.kernel_.theta.copy()
    ours.log_marginal_likelihood(theta, eval_gradient=True)
    assert np.array_equal(ours.kernel_.theta, theta0)
    ours.log_marginal_likelihood(theta, eval_gradient=True, clone_kernel=False)
    assert np.allclose(ours.kernel_.theta, theta, rtol=0, atol=1e-12)
    assert ours.log_marginal_likelihood() == ours.log_marginal_likelihood_value_
    with pytest.raises(ValueError, match="Gradient can only be evaluated for theta!=None"):
        ours.log_marginal_likelihood(eval_gradient=True)


def test_gpr_other_kernels_keep_scikit_learns_gradient(rng, monkeypatch):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel
    X, Y = rng.uniform(-1, 1, (30, 2)), rng.normal(size=(30, 3))
    kernels = (ConstantKernel() * Matern([1.0, 1.0]) + WhiteKernel(),  # Matern subclasses RBF
               ConstantKernel() * RBF([1.0, 1.0]) + WhiteKernel(noise_level_bounds="fixed"),
               ConstantKernel() * RBF([1.0, 1.0]),
               GaussianProcess()._kernel([1.0, 1.0]))  # the last: the hand-written gradient
    fitted = [_GaussianProcessRegressor(k, optimizer=None).fit(X, Y) for k in kernels]
    called = []
    monkeypatch.setattr(GaussianProcessRegressor, "log_marginal_likelihood",
                        lambda self, *a, **k: called.append(1) or (0.0, np.zeros(3)))
    for gp in fitted:
        gp.log_marginal_likelihood(gp.kernel_.theta, eval_gradient=True)
    assert len(called) == 3


def test_gpr_fit_agrees_with_plain_scikit_learn(rng):
    # Same optimizer, restarts and seed; gradients equal to ~1e-12, so the L-BFGS paths part only
    # at round-off (measured: log-hyper-parameters within 1e-5, predictions within 1.5e-3 mm).
    for name, d in (("dh2", 2), ("dh6", 6)):
        robot = robots.load(name)
        X, Xt = rng.uniform(-1, 1, (80, d)), rng.uniform(-1, 1, (200, d))
        Y = robot.fk(X + rng.normal(0, 0.03, X.shape))
        gp = GaussianProcess().fit(X, Y)
        assert type(gp.gp_) is _GaussianProcessRegressor
        plain = GaussianProcessRegressor(**gp.gp_.get_params(deep=False)).fit(X, Y)
        assert np.abs(gp.gp_.kernel_.theta - plain.kernel_.theta).max() < 1e-3
        assert np.isclose(gp.gp_.log_marginal_likelihood_value_,
                          plain.log_marginal_likelihood_value_, rtol=1e-8, atol=0)
        assert 1000 * np.abs(gp.predict(Xt) - plain.predict(Xt)).max() < 0.05  # mm


def test_gpr_likelihood_of_a_kernel_not_positive_definite(rng):
    X, Y = rng.uniform(-1, 1, (30, 2)), rng.normal(size=(30, 3))
    ours, plain = _gpr_pair(X, Y)
    theta = ours.kernel_.theta.copy()
    theta[0] = math.log(1e-3)          # c Kr + s I - I: indefinite, Cholesky raises LinAlgError
    for gp in (ours, plain):
        gp.alpha = -1.0
    for gp in (ours, plain):
        value, grad = gp.log_marginal_likelihood(theta, eval_gradient=True)
        assert value == -np.inf and np.array_equal(grad, np.zeros(4))
        assert gp.log_marginal_likelihood(theta) == -np.inf


# -- Gaussian mixture regression ----------------------------------------------------------------

def _linear_data(rng, n=300):
    X = rng.uniform(-1, 1, (n, 2))
    Y = X @ np.array([[1.0, -2.0, 0.5], [0.3, 0.7, -1.1]]) + [0.2, -0.1, 0.4]
    return X, Y + rng.normal(0, 0.05, Y.shape) + 0.3 * np.sin(3 * X[:, :1])


def test_gmr_with_one_component_is_linear_regression(rng):
    X, Y = _linear_data(rng)
    gmr = GaussianMixtureRegression(n_components=1, reg_covar=0.0).fit(X, Y)
    A = np.c_[X, np.ones(len(X))]
    coef = np.linalg.lstsq(A, Y, rcond=None)[0]
    Xt = rng.uniform(-2, 2, (50, 2))
    assert np.abs(gmr.predict(Xt) - np.c_[Xt, np.ones(50)] @ coef).max() < 1e-8


def test_gmr_covariance_of_one_component_is_the_conditional_residual_covariance(rng):
    X, Y = _linear_data(rng)
    gmr = GaussianMixtureRegression(n_components=1, reg_covar=0.0).fit(X, Y)
    S = np.cov(np.c_[X, Y].T, bias=True)  # maximum likelihood, as EM
    cond = S[2:, 2:] - S[2:, :2] @ np.linalg.solve(S[:2, :2], S[:2, 2:])
    A = np.c_[X, np.ones(len(X))]
    resid = Y - A @ np.linalg.lstsq(A, Y, rcond=None)[0]
    assert np.abs(cond - resid.T @ resid / len(X)).max() < 1e-12  # the same thing, twice
    Xt = rng.uniform(-1, 1, (7, 2))
    cov = gmr.predict_cov(Xt)
    assert cov.shape == (7, 3, 3) and np.abs(cov - cond).max() < 1e-10
    _, std = gmr.predict(Xt, return_std=True)
    assert np.abs(std - np.sqrt(np.diag(cond))).max() < 1e-10


def test_gmr_mixture_learns_2dof_kinematics_deterministically(rng):
    robot = robots.load("dh2")
    X, Xt = rng.uniform(-1.5, 1.5, (1500, 2)), rng.uniform(-1.4, 1.4, (300, 2))
    err = {}
    for k in (1, 10):
        pred = GaussianMixtureRegression(n_components=k).fit(X, robot.fk(X)).predict(Xt)
        err[k] = np.linalg.norm(pred - robot.fk(Xt), axis=1).mean()
    assert err[10] < err[1] / 4
    a = GaussianMixtureRegression().fit(X, robot.fk(X)).predict(Xt)
    b = GaussianMixtureRegression().fit(X, robot.fk(X)).predict(Xt)
    assert np.array_equal(a, b)
    # a mixture of covariances plus the spread of the means: positive semi-definite
    cov = GaussianMixtureRegression().fit(X, robot.fk(X)).predict_cov(Xt)
    assert np.all(np.linalg.eigvalsh(cov) > -1e-12)


def test_gmr_one_dimensional_problem(rng):
    x = rng.uniform(-2, 2, (400, 1))
    gmr = GaussianMixtureRegression(n_components=6).fit(x, np.sin(2 * x[:, 0]))
    pred, std = gmr.predict(x[:20], return_std=True)
    assert pred.shape == std.shape == (20,)
    err = np.abs(pred - np.sin(2 * x[:20, 0]))
    assert err.mean() < 0.07 and err.max() < 0.25  # six linear pieces for 1.3 periods of a sine
    assert gmr.predict_cov(x[:20]).shape == (20, 1, 1)


# -- PSOM ---------------------------------------------------------------------------------------

def test_lagrange_basis_is_the_textbook_product(rng):
    nodes = np.array([[-1.0, 0.2, 0.5, 2.0]])
    t = rng.uniform(-3, 3, 30)
    L = lagrange_basis(t[:, None], nodes)[:, 0, :]
    a = nodes[0]
    for i in range(4):
        expected = np.prod([(t - a[j]) / (a[i] - a[j]) for j in range(4) if j != i], axis=0)
        assert np.abs(L[:, i] - expected).max() < 1e-12
    assert np.array_equal(lagrange_basis(a[:, None], nodes)[:, 0, :], np.eye(4))


def test_psom_grid_weights_interpolate_the_grid_and_reproduce_polynomials(rng):
    span = 0.9
    G = grid(4, 2, span, rng)
    robot = robots.load("dh2")
    fk = PSOM(nodes_per_dim=4, span=span, fit_mode="grid").fit(G, robot.fk(G))
    assert np.abs(fk.predict(G) - robot.fk(G)).max() < 1e-15
    model = PSOM(nodes_per_dim=4, span=span, fit_mode="grid").fit(G, poly(G))
    Xt = rng.uniform(-2.5, 2.5, (500, 2))  # also far outside the lattice
    assert np.abs(model.predict(Xt) - poly(Xt)).max() < 1e-10 * np.abs(poly(Xt)).max()


def test_psom_lstsq_on_scattered_samples_recovers_the_polynomial(rng):
    span = 0.9
    X = rng.uniform(-1.2, 1.2, (80, 2))
    lst = PSOM(nodes_per_dim=4, span=span).fit(X, poly(X))
    G = grid(4, 2, span, rng)
    ref = PSOM(nodes_per_dim=4, span=span, fit_mode="grid").fit(G, poly(G))
    assert lst.rank_ == 16
    assert np.abs(lst.weights_ - ref.weights_).max() < 1e-10
    Xt = rng.uniform(-2, 2, (200, 2))
    assert np.abs(lst.predict(Xt) - poly(Xt)).max() < 1e-9


def test_psom_one_joint_with_explicit_lattice(rng):
    nodes = [-1.0, -0.1, 0.4, 1.0, 1.7]
    f = lambda x: 1 - x + 2 * x**3 - 0.5 * x**4  # noqa: E731  degree 4 < 5 nodes
    xg = rng.permutation(np.array(nodes))[:, None]
    model = PSOM(lattice=[nodes], fit_mode="grid").fit(xg, f(xg[:, 0]))
    x = np.linspace(-3, 3, 61)[:, None]
    pred = model.predict(x)
    assert pred.shape == (61,) and np.abs(pred - f(x[:, 0])).max() < 1e-9


def test_partial_fit_with_rate_one_reproduces_the_last_sample(rng):
    robot = robots.load("dh2")
    X = rng.uniform(-1, 1, (30, 2))
    model = PSOM()
    for i in range(0, 30, 7):  # the first call starts from zero weights, later ones continue
        model.partial_fit(X[i:i + 7], robot.fk(X[i:i + 7]))
        last = X[min(i + 7, 30) - 1][None]
        assert np.abs(model.predict(last) - robot.fk(last)).max() < 1e-12
    # a rate below 1 shrinks the residual at the sample by exactly (1 - rate)
    half = PSOM(learning_rate=0.5).fit(X, robot.fk(X))
    q = rng.uniform(-1, 1, (1, 2))
    before = robot.fk(q) - half.predict(q)
    half.partial_fit(q, robot.fk(q))
    assert np.abs(robot.fk(q) - half.predict(q) - 0.5 * before).max() < 1e-12


def test_partial_fit_keeps_weights_that_already_fit(rng):
    X = rng.uniform(-1, 1, (60, 2))
    model = PSOM(nodes_per_dim=4).fit(X, poly(X))
    W = model.weights_.copy()
    Xn = rng.uniform(-1, 1, (10, 2))
    model.partial_fit(Xn, poly(Xn))
    assert np.abs(model.weights_ - W).max() < 1e-10


# -- PSOM+ --------------------------------------------------------------------------------------

def test_second_difference_operator_matches_the_lattice_differences(rng):
    k, d = 4, 3
    W = rng.normal(size=(k**d, 2))
    T = W.reshape(k, k, k, 2)  # flat i0 + k i1 + k^2 i2: axes (i2, i1, i0)
    expected = sum(np.sum(np.diff(T, 2, axis=ax) ** 2) for ax in range(3))
    DW = second_difference_operator(d, k) @ W
    assert DW.shape == (d * (k - 2) * k ** (d - 1), 2)
    assert abs(np.sum(DW**2) - expected) < 1e-10 * expected


@pytest.mark.parametrize("m", [200, 20, 4])  # primal normal equations; sample-space form
def test_psom_plus_with_lam_zero_is_psom_least_squares(m, rng):
    X = rng.uniform(-1, 1, (m, 3))
    Y = rng.normal(size=(m, 2))
    a = PSOMPlus(lam=0.0).fit(X, Y)
    b = PSOM().fit(X, Y)
    assert np.abs(a.weights_ - b.weights_).max() < 1e-12


@pytest.mark.parametrize("m", [300, 40, 3])
def test_psom_plus_is_the_penalized_least_squares_minimizer_of_least_norm(m, rng):
    lam, k, d = 0.05, 4, 3
    X = rng.uniform(-1, 1, (m, d))
    Y = rng.normal(size=(m, 2))
    model = PSOMPlus(nodes_per_dim=k, lam=lam).fit(X, Y)
    B = model._design(X)
    D = second_difference_operator(d, k).toarray()
    ref, _, rank, _ = np.linalg.lstsq(np.vstack([B, math.sqrt(lam) * D]),
                                      np.vstack([Y, np.zeros((len(D), 2))]), rcond=None)
    assert model.rank_ == rank
    assert np.abs(model.weights_ - ref).max() < 1e-9 * max(1.0, np.abs(ref).max())


def test_psom_plus_penalty_reduces_curvature_on_noisy_kinematics(rng):
    robot = robots.load("dh2")
    X = rng.uniform(-1, 1, (60, 2))
    Y = robot.fk(X + rng.normal(0, math.radians(2), X.shape))
    rough = PSOMPlus(nodes_per_dim=6, span=1.0, lam=0.0).fit(X, Y)
    smooth = PSOMPlus(nodes_per_dim=6, span=1.0, lam=0.1).fit(X, Y)
    assert smooth.curvature_penalty() < 0.1 * rough.curvature_penalty()
    Xt = rng.uniform(-1, 1, (400, 2))
    err = {name: np.linalg.norm(m.predict(Xt) - robot.fk(Xt), axis=1).mean()
           for name, m in (("rough", rough), ("smooth", smooth))}
    assert err["smooth"] < err["rough"]


# -- parameters, registry, conformance ----------------------------------------------------------

@pytest.mark.parametrize("est, message", [
    (GaussianMixtureRegression(n_components=0),
     "'n_components' parameter of GaussianMixtureRegression must be an int in the range "
     "\\[1, inf\\). Got 0"),
    (GaussianMixtureRegression(n_components=31), "n_components = 31 needs at least"),
    (GaussianMixtureRegression(covariance_type="diag"), "'covariance_type' .* \\{'full'\\}. Got 'diag'"),
    (GaussianMixtureRegression(reg_covar=-1.0), "'reg_covar' .* Got -1.0"),
    (GaussianMixtureRegression(max_iter=0), "'max_iter' .* Got 0"),
    (GaussianProcess(max_samples=0), "'max_samples' .* Got 0"),
    (GaussianProcess(n_restarts_optimizer=-1), "'n_restarts_optimizer' .* Got -1"),
    (GaussianProcess(length_scale=[1.0, 2.0, 3.0]), "length_scale must .* one entry per joint"),
    (GaussianProcess(length_scale=[1.0, -2.0]), "length_scale must be > 0, got \\[1.0, -2.0\\]"),
    (GaussianProcess(noise_level=0.0), "'noise_level' .* Got 0.0"),
    (GaussianProcess(optimizer="adam"), "'optimizer' .* Got 'adam'"),
    (PSOM(nodes_per_dim=1), "'nodes_per_dim' parameter of PSOM must be an int .* Got 1"),
    (PSOM(nodes_per_dim=2.5), "'nodes_per_dim' parameter of PSOM must be an int .* Got 2.5"),
    (PSOM(span=0.0), "'span' parameter of PSOM .* Got 0.0"),
    (PSOM(fit_mode="kohonen"), "'fit_mode' .* Got 'kohonen'"),
    (PSOM(fit_mode="grid"), "fit_mode='grid' needs X to be the 3\\*\\*2 = 9 lattice points"),
    (PSOM(learning_rate=0.0), "'learning_rate' .* \\(0.0, 1.0\\]. Got 0.0"),
    (PSOM(lattice=[[0, 1, 2]]), "lattice must give nodes for each of the 2 joints, got 1"),
    (PSOM(lattice=[[0, 1, 2], [0, 1]]), "same number \\(>= 2\\) of nodes, got \\[3, 2\\]"),
    (PSOM(lattice=[[0, 1, 1], [0, 1, 2]]), "lattice nodes must be distinct"),
    (PSOMPlus(lam=-1), "'lam' parameter of PSOMPlus .* Got -1"),
    (PSOMPlus(learning_rate=1.5), "'learning_rate' parameter of PSOMPlus .* Got 1.5"),
])
def test_bad_parameters_are_refused_by_name(est, message):
    with pytest.raises(ValueError, match=message):
        est.fit(X3, Y3)


def test_partial_fit_refuses_bad_rate_and_grid_fit_refuses_off_grid_data(rng):
    with pytest.raises(ValueError, match="'learning_rate' .* Got 2 "):
        PSOM(learning_rate=2).partial_fit(X3, Y3)
    G = grid(3, 2, math.pi / 4, rng)
    off = G.copy()
    off[4, 1] += 0.01
    with pytest.raises(ValueError, match="needs X on the lattice: sample 4, joint 1"):
        PSOM(fit_mode="grid").fit(off, G)
    twice = G.copy()
    twice[0] = twice[1]
    with pytest.raises(ValueError, match="each lattice point once"):
        PSOM(fit_mode="grid").fit(twice, G)
    model = PSOM().fit(X3, Y3)
    with pytest.raises(ValueError, match="y has 1 outputs, but the model was fitted with 3"):
        model.partial_fit(X3, Y3[:, :1])
    with pytest.raises(ValueError, match="2 features"):
        model.predict(np.zeros((4, 3)))


def test_learners_run_through_module_specs():
    for spec in ("learners.gmr:GaussianMixtureRegression:n_components=3",
                 "learners.gpr:GaussianProcess:n_restarts_optimizer=0",
                 "learners.psom:PSOM:nodes_per_dim=4", "learners.psom:PSOMPlus:lam=0.01"):
        est = learners.create(spec)
        assert est.fit(X3, Y3).predict(X3).shape == (30, 3)
        assert learners.describe(spec.rsplit(":", 1)[0])



def test_n_params_and_gmr_responsibilities(rng):
    X, Y = X3, Y3
    gmr = GaussianMixtureRegression(n_components=3).fit(X, Y)
    m = gmr.mixture_
    assert gmr.n_params_ == m.means_.size + m.covariances_.size + m.weights_.size == 3 * (5 + 25 + 1)
    h = gmr.responsibilities(X)
    assert h.shape == (30, 3) and np.allclose(h.sum(axis=1), 1.0)
    # Eq. 2.8: the prior-weighted input densities, normalized; sklearn's mixture on x alone agrees
    from scipy.stats import multivariate_normal
    dens = np.stack([w * multivariate_normal(mu[:2], S[:2, :2]).pdf(X)
                     for w, mu, S in zip(m.weights_, m.means_, m.covariances_)], axis=1)
    assert np.allclose(h, dens / dens.sum(axis=1, keepdims=True), atol=1e-12)
    gp = GaussianProcess(optimizer=None).fit(X, Y)
    assert gp.n_params_ == 30 * 2 + 30 * 3 + 4   # X, dual weights, log(c, l1, l2, noise)
    assert PSOM().fit(X, Y).n_params_ == 9 * 3 and PSOMPlus().fit(X, Y).n_params_ == 9 * 3
