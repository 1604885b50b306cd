"""The dynamic KBM of thesis section 3.2.2: inverse dynamics linear in its parameters.

The torques q = M(theta) thetadd + C(theta, thetad) thetad + h(theta) (Eq. 3.30, no friction) are
learned as one linear model whose basis has three blocks:

- inertia: thetadd_i * T(theta) for i = 1..d. The entries of M are sums of products of two
  partial forward kinematics (Eq. 3.34), so per joint they are trigonometric polynomials of
  degree 2 (1, cos, sin, cos 2theta, sin 2theta): a rational Bezier basis of degree 4 with
  weights (1, g, (1 + 2 g^2) / 3, g, 1), g = cos(alpha), spans exactly these. T is its tensor
  product over theta_2..theta_d; the first joint is dropped because the kinetic energy of an arm
  does not change when the whole arm turns about the fixed first axis, so neither M nor C
  depend on theta_1.
- Coriolis and centripetal: thetad_i thetad_j * T(theta) for the d (d + 1) / 2 pairs i <= j
  (Eq. 3.36-3.37); the coefficients are derivatives of entries of M, of the same degree.
- gravity: the kinematic KBM basis (degree 2, Eq. 3.19) over all d joints, since h is linear
  in the partial forward kinematics (Eq. 3.32) and does depend on theta_1 unless its axis is
  vertical.

In all, d (d + 3) / 2 * 5**(d - 1) + 3**d parameters per output (Eq. 3.38, Table 3.1).

Inputs X are (theta, thetad, thetadd) concatenated, (n_samples, 3 d), in rad, rad/s, rad/s^2;
outputs are joint torques, (n_samples, d) in N m (any number of outputs is accepted).
Columns are ordered: inertia blocks for thetadd_1..thetadd_d, then the pairs (1,1), (1,2), ...,
(1,d), (2,2), ..., (d,d), then the gravity block; inside a block, T's joint 2 varies fastest.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from .kbm import basis as kbm_basis
from .linear import (ALPHA, DELTA_RULE, SOLVER, DeltaRuleMixin, LinearBasisRegressor, check_alpha,
                     least_squares)
from .online import nlms_step
from .tensor import tensor_basis, tensor_row

__all__ = ["DBMBase", "DBMLeastSquares", "DBMDelta", "n_parameters", "design_matrix",
           "expected_failed_checks"]

# Data for init="robot:<name>": noise-free inverse dynamics on a box wider than the thesis's
# training set (theta within +-45 deg), so that the starting model is also exact where later
# training data may lie. The model is exact, so the box only affects conditioning.
INIT_BOX = {"theta": math.pi / 2, "thetad": 1.0, "thetadd": 1.0}
INIT_OVERSAMPLING = 3
INIT_SEED = 20140101
# The starting model is fitted on INIT_OVERSAMPLING * p rows of p columns: 80 MB at d = 4, but
# 3.9 GB at d = 5.
INIT_MAX_PARAMETERS = 5000


# scikit-learn's conformance checks that only feed X whose width is not a multiple of 3: they
# cannot apply to inputs (theta, thetad, thetadd), which are refused by name. Every other check
# must pass; tests/test_dynamics.py covers what these would test on valid inputs.
_WIDTH = "feeds X whose width is not 3 * n_dof (theta, thetad, thetadd)"
_NOT_APPLICABLE = (
    "check_estimators_overwrite_params", "check_estimators_fit_returns_self",
    "check_readonly_memmap_input", "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit", "check_estimators_dtypes", "check_dtype_object",
    "check_regressors_train", "check_regressor_data_not_an_array", "check_regressor_multioutput",
    "check_regressors_no_decision_function", "check_regressors_int", "check_fit2d_1sample",
    "check_fit2d_1feature", "check_fit_idempotent", "check_fit_check_is_fitted",
    "check_n_features_in", "check_estimators_partial_fit_n_features")


def expected_failed_checks(estimator) -> dict[str, str]:
    """{check name: reason} for `sklearn.utils.estimator_checks.check_estimator(...,
    expected_failed_checks=...)` and `parametrize_with_checks` (tests/test_contract.py). The
    partial_fit check passes trivially on a learner without partial_fit, so it is not listed."""
    return {name: _WIDTH for name in _NOT_APPLICABLE
            if name != "check_estimators_partial_fit_n_features"
            or hasattr(estimator, "partial_fit")}


def n_parameters(n_dof: int) -> int:
    """Eq. 3.38: d (d + 3) / 2 * 5**(d - 1) + 3**d basis functions for d = n_dof."""
    d = int(n_dof)
    if d < 1:
        raise ValueError(f"n_dof must be a positive integer, got {n_dof!r}")
    return d * (d + 3) // 2 * 5 ** (d - 1) + 3**d


def joint_basis4(Q: np.ndarray, alpha: float) -> np.ndarray:
    """Normalized per-joint rational basis of degree 4, (n_samples, n_joints, 5).

    Its denominator is the square of the degree-2 KBM's: the weights (1, g, (1 + 2 g^2) / 3,
    g, 1) are the Bernstein coefficients of ((1-t)^2 + 2 g t (1-t) + t^2)^2, so the basis spans
    the products of pairs of the degree-2 basis, i.e. {1, cos, sin}^2."""
    t = kbm_basis.tau(Q, alpha)
    s = 1.0 - t
    g = math.cos(alpha)
    B = np.stack([s**4, 4.0 * g * t * s**3, 2.0 * (1.0 + 2.0 * g * g) * (t * s) ** 2,
                  4.0 * g * t**3 * s, t**4], axis=-1)
    return B / B.sum(axis=-1, keepdims=True)


def split_inputs(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(theta, thetad, thetadd), each (n_samples, d), from X (n_samples, 3 d)."""
    d = X.shape[1] // 3
    return X[:, :d], X[:, d:2 * d], X[:, 2 * d:]


def design_matrix(X: np.ndarray, alpha: float) -> np.ndarray:
    """Basis rows (n_samples, n_parameters(d)) for X = (theta, thetad, thetadd),
    (n_samples, 3 d)."""
    theta, thetad, thetadd = split_inputs(X)
    n, d = theta.shape
    if d > 1:
        T = tensor_basis(joint_basis4(theta[:, 1:], alpha))
    else:
        T = np.ones((n, 1))
    i, j = np.triu_indices(d)
    factors = np.concatenate([thetadd, thetad[:, i] * thetad[:, j]], axis=1)
    dynamic = (factors[:, :, None] * T[:, None, :]).reshape(n, -1)
    return np.concatenate([dynamic, kbm_basis.design_matrix(theta, alpha)], axis=1)


@njit(cache=True)
def _design_row(x, alpha, row):
    """design_matrix(x[None], alpha)[0] for one sample x (3 d,), into row (n_parameters(d),),
    compiled for the δ-rule's control-loop update; the same operations in the same order."""
    d = x.shape[0] // 3
    scale = 2.0 * math.tan(alpha / 2.0)
    g = math.cos(alpha)
    n_T = 5 ** (d - 1)
    T = np.ones(n_T)
    if d > 1:
        F = np.empty((d - 1, 5))
        for j in range(1, d):
            t = math.tan(x[j] / 2.0) / scale + 0.5
            s = 1.0 - t
            b0, b1 = s**4, 4.0 * g * t * s**3
            b2, b3, b4 = 2.0 * (1.0 + 2.0 * g * g) * (t * s) ** 2, 4.0 * g * t**3 * s, t**4
            den = b0 + b1 + b2 + b3 + b4
            F[j - 1, 0], F[j - 1, 1], F[j - 1, 2] = b0 / den, b1 / den, b2 / den
            F[j - 1, 3], F[j - 1, 4] = b3 / den, b4 / den
        tensor_row(F, T)
    pos = 0
    for a in range(d):                       # inertia: thetadd_a T
        f = x[2 * d + a]
        for i in range(n_T):
            row[pos + i] = f * T[i]
        pos += n_T
    for a in range(d):                       # Coriolis and centripetal: thetad_a thetad_b T
        for c in range(a, d):
            f = x[d + a] * x[d + c]
            for i in range(n_T):
                row[pos + i] = f * T[i]
            pos += n_T
    G = np.empty((d, 3))                     # gravity: the kinematic KBM basis
    kbm_basis.alpha_factors(x[:d], alpha, G)
    tensor_row(G, row[pos:])


@njit  # not cached: it calls the fast-math kernels of learners.online (see there)
def _step(C, x, y, alpha, rate, row):
    _design_row(x, alpha, row)
    nlms_step(C, row, y, rate)


class DBMBase(LinearBasisRegressor):
    """Shared evaluation of a fitted dynamic KBM: `control_points_` is (n_parameters_,
    n_outputs); X is (n_samples, 3 n_dof) = (theta, thetad, thetadd), y is (n_samples,) or
    (n_samples, n_outputs). Checks that feed other widths than 3 * n_dof: see
    expected_failed_checks."""

    _min_samples = 1
    # the harness refuses a dynamic KBM on a protocol that gives other inputs or targets
    bodyschema_inputs = "dynamics state"
    bodyschema_targets = "torques"

    def n_basis_for(self, n_features: int) -> int:
        return n_parameters(max(1, int(n_features) // 3))

    def _check_params(self):
        check_alpha(self.alpha)

    def _check_inputs(self, X):
        if X.shape[1] % 3:
            raise ValueError(f"X must have 3 * n_dof columns (theta, thetad, thetadd), got "
                             f"{X.shape[1]}")
        self.n_dof_ = X.shape[1] // 3

    def _design(self, X):
        return design_matrix(X, self.alpha)


class DBMLeastSquares(DBMBase):
    """Dynamic KBM (thesis section 3.2.2, Eq. 3.38) fitted by linear least squares (LLMS).

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle of the control net (rad), shared by the degree-4 and the gravity basis;
        cos(alpha) must not vanish. pi/4 matches the thesis's training box of +-45 deg.
    solver : {"auto", "lstsq", "cholesky"}, default "auto"
        "lstsq": SVD-based least squares, the minimum-norm solution below n_parameters samples.
        "cholesky": the normal equations by Cholesky with one step of iterative refinement
        (corrected semi-normal equations): as exact as "lstsq" on full-rank data and several
        times faster (d = 4, 3 * 1831 samples: 7 s against 22 s); needs
        n_samples >= n_parameters. "auto": "cholesky" where it is as exact as the SVD (enough
        samples and a well-conditioned normal matrix, see learners.linear.least_squares),
        "lstsq" otherwise.
    """

    _parameter_constraints = {"alpha": ALPHA, "solver": SOLVER}

    def __init__(self, alpha: float = math.pi / 4, solver: str = "auto"):
        self.alpha = alpha
        self.solver = solver

    def fit(self, X, y):
        """Fit on X (n_samples, 3 n_dof) and torques y (n_samples, n_outputs); returns self."""
        X, Y = self._validate_fit(X, y)
        p = n_parameters(self.n_dof_)
        if self.solver == "cholesky" and len(X) < p:
            raise ValueError(f"solver='cholesky' needs n_samples >= n_parameters = {p} for "
                             f"n_dof = {self.n_dof_}, got {len(X)}; use solver='lstsq'")
        self.control_points_, _ = least_squares(self._design(X), Y, self.solver)
        return self


@functools.lru_cache(maxsize=8)
def _exact_model(robot_name: str, alpha: float) -> np.ndarray:
    """Control points (n_parameters, n_dof) of the named robot's inverse dynamics by LLMS on
    noise-free mj_inverse samples over INIT_BOX."""
    import robots  # the learners do not need MuJoCo unless asked for a robot

    robot = robots.load(robot_name)
    d = robot.n_dof
    n = INIT_OVERSAMPLING * n_parameters(d)
    rng = np.random.default_rng(INIT_SEED)
    Q = rng.uniform(-INIT_BOX["theta"], INIT_BOX["theta"], (n, d))
    Qd = rng.uniform(-INIT_BOX["thetad"], INIT_BOX["thetad"], (n, d))
    Qdd = rng.uniform(-INIT_BOX["thetadd"], INIT_BOX["thetadd"], (n, d))
    C, _ = least_squares(design_matrix(np.c_[Q, Qd, Qdd], alpha), robot.inverse_dynamics(Q, Qd, Qdd),
                       "cholesky")
    C.setflags(write=False)
    return C


class DBMDelta(DeltaRuleMixin, DBMBase):
    """Dynamic KBM (thesis section 3.2.2) learned incrementally by the delta-rule (NLMS, Eq. 4.9).

    `fit` starts from `init` and processes the samples once (times `repeats`); `partial_fit`
    does the same on its first call and continues from the current model afterwards.

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle of the control net (rad); cos(alpha) must not vanish.
    learning_rate : float, default 0.5
        NLMS rate in (0, 1]; 1 makes the model reproduce each sample right after its update.
        Fig. 6.10c compares several rates.
    init : str or array, default "zero"
        Starting model on the first fit/partial_fit. "zero": all control points 0.
        "robot:<name>": the exact model of the named robot (`robots.load`), fitted by least
        squares (solver "cholesky") on 3 * n_parameters noise-free mj_inverse samples over theta
        in +-90 deg, thetad and thetadd in +-1 (cached per robot and alpha; up to 4 joints);
        X must then have 3 * that robot's n_dof columns and y its n_dof torques. An array
        (n_parameters, n_outputs) of control points, or a fitted DBM whose control points to
        copy.
    repeats : int, default 1
        How often each batch given to fit/partial_fit is processed.
    shuffle : bool, default False
        Process each repetition in a random order (seeded by random_state) instead of as given.
    random_state : int, default 0
    """

    _parameter_constraints = {"alpha": ALPHA, **DELTA_RULE}

    def __init__(self, alpha: float = math.pi / 4, learning_rate: float = 0.5, init="zero",
                 repeats: int = 1, shuffle: bool = False, random_state: int = 0):
        self.alpha = alpha
        self.learning_rate = learning_rate
        self.init = init
        self.repeats = repeats
        self.shuffle = shuffle
        self.random_state = random_state

    def _check_params(self):
        super()._check_params()
        init = self.init
        if isinstance(init, str) and not (init == "zero" or init.startswith("robot:")):
            raise ValueError(f"init must be 'zero', 'robot:<name>' or an array of control points, "
                             f"got {self.init!r}")

    def _start_net(self, n_features, n_outputs, X=None, Y=None) -> np.ndarray:
        # n_features is 3 n_dof_ (checked by _check_inputs); X and Y are not needed
        p = n_parameters(self.n_dof_)
        init = self.init
        if isinstance(init, str) and init == "zero":
            return np.zeros((p, self.n_dof_ if n_outputs is None else n_outputs))
        if not isinstance(init, str):
            C = np.array(getattr(init, "control_points_", init), dtype=float)
            C = C.reshape(len(C), -1)
            n_out = C.shape[1] if n_outputs is None else n_outputs
            if C.shape != (p, n_out):
                raise ValueError(f"init control points must have shape ({p}, {n_out}) for "
                                 f"{self.n_dof_} joints and {n_out} outputs, got {C.shape}")
            return C
        import robots
        name = init.removeprefix("robot:")
        try:
            d = robots.load(name).n_dof
        except robots.RobotError as exc:
            raise ValueError(f"init={init!r}: {exc}") from None
        n_out = d if n_outputs is None else n_outputs
        if (d, d) != (self.n_dof_, n_out):
            raise ValueError(f"init={init!r} is a robot with {d} joints: X needs {3 * d} "
                             f"columns and y {d} outputs, got {3 * self.n_dof_} and {n_out}")
        if p > INIT_MAX_PARAMETERS:
            raise ValueError(f"init={init!r}: the exact model of {d} joints has {p} parameters "
                             f"and would need {INIT_OVERSAMPLING * p} x {p} basis rows; at most "
                             f"{INIT_MAX_PARAMETERS} parameters (4 joints) are built")
        return _exact_model(name, float(self.alpha)).copy()

    def _step(self, x, y, rate):
        C = self.control_points_
        row = self.__dict__.get("_row")
        if row is None or row.shape[0] != C.shape[0]:
            row = self._row = np.empty(C.shape[0])   # scratch, reused by every step
        _step(C, x, y, float(self.alpha), rate, row)
