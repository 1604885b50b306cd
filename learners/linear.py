"""What the KBM and the dynamic KBM share: models linear in their parameters, prediction =
basis rows (`_design(X)`) @ `control_points_` (n_parameters, n_outputs), fitted in one batch or
learned online by the δ-rule."""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
import scipy.linalg
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X, check_X_y
from .online import LEARNING_RATE, nlms_factors, nlms_rows, nlms_step
from .tensor import chunks

# Shared entries of `_parameter_constraints`. An opening angle outside (0, pi) folds the control
# net over; cos(alpha) = 0 is refused by `check_alpha` at fit (an interval cannot exclude a point).
ALPHA = [Interval(Real, 0.0, math.pi, closed="neither")]
SOLVER = [StrOptions({"auto", "lstsq", "cholesky"})]
DELTA_RULE = {
    "learning_rate": LEARNING_RATE,
    "repeats": [Interval(Integral, 1, None, closed="left")],
    "shuffle": ["boolean"],
    # np.random.default_rng's seeds: not sklearn's RandomState instances
    "random_state": [Interval(Integral, 0, None, closed="left"), np.random.Generator, None],
    # a string ('zero', 'robot:<name>', ...: checked by the learner at fit), control points, or
    # a fitted model whose control points to copy
    "init": [str, "array-like", HasMethods(["predict"])],
}


def check_alpha(alpha: float) -> float:
    alpha = float(alpha)
    if not (0.0 < alpha < math.pi) or abs(math.cos(alpha)) < 1e-6:
        raise ValueError(f"alpha must lie in (0, pi) and keep cos(alpha) != 0, got {alpha!r}")
    return alpha


def least_squares(B: np.ndarray, Y: np.ndarray, solver: str):
    """(C, rank): argmin ||B C - Y|| for B (n_samples, n_params), Y (n_samples, n_out).
    "lstsq": SVD, the minimum-norm solution when B has fewer rows than columns; "cholesky":
    the normal equations, for B of full column rank; "auto": "cholesky" where B has at least as
    many rows as columns and its scaled normal matrix is well-conditioned (LAPACK's estimate
    rcond >= AUTO_MIN_RCOND), else pivoted QR where B is of full column rank (`_pivoted_qr`),
    "lstsq" otherwise."""
    if solver == "auto":
        if B.shape[0] >= B.shape[1]:
            try:
                return _normal_equations(B, Y, AUTO_MIN_RCOND)
            except np.linalg.LinAlgError:
                pass
            try:   # ill-conditioned but of full rank: Householder QR, not the SVD
                return _pivoted_qr(B, Y)
            except np.linalg.LinAlgError:
                pass
        solver = "lstsq"
    if solver == "lstsq":
        C, _, rank, _ = np.linalg.lstsq(B, Y, rcond=None)
        return C, int(rank)
    try:
        return _normal_equations(B, Y, 0.0)
    except np.linalg.LinAlgError:
        raise ValueError("solver='cholesky' needs basis rows of full column rank; these samples "
                         "do not determine every parameter, use solver='lstsq'") from None


# Above this reciprocal condition number of the column-scaled normal matrix (cond(B) <~ 1e5)
# the corrected semi-normal equations agree with the SVD to ~1e-12 relative; below it "auto"
# takes the SVD. Measured: KBM at d = 6 on Theta(45 deg) with 1000-5000 samples, 1e-7 to 1e-9.
AUTO_MIN_RCOND = 1e-10


# Pivoted QR's diagonal |R_kk| / |R_11| below this leaves the problem to the SVD (numerically
# rank-deficient: the SVD's minimum-norm solution drops singular values below about 1e-12 of
# the largest, and |R_kk| estimates them only to a modest factor, hence the margin).
QR_MIN_DIAG = 1e-9


def _pivoted_qr(B, Y):
    """(C, rank) of full column rank B by Householder QR with column pivoting (LAPACK geqp3),
    backward stable like the SVD and some 3x cheaper on the tall matrices that reach it (the
    normal equations refused as ill-conditioned, e.g. the dynamic KBM's Coriolis columns);
    LinAlgError when |R_kk| says B is numerically rank-deficient."""
    Q, R, piv = scipy.linalg.qr(B, mode="economic", pivoting=True, check_finite=False)
    diag = np.abs(np.diag(R))
    if not diag.size or not diag[-1] > QR_MIN_DIAG * diag[0]:
        raise np.linalg.LinAlgError("numerically rank-deficient")
    C = np.empty((B.shape[1],) + Y.shape[1:])
    C[piv] = scipy.linalg.solve_triangular(R, Q.T @ Y, check_finite=False)
    return C, B.shape[1]


def _normal_equations(B, Y, min_rcond: float):
    # Corrected semi-normal equations: the normal equations square the condition number of B
    # (about 5e5 at d = 4 on the thesis's box), which costs exactness outside the training box
    # (1e-6 of the torque range at twice the box, measured on the dynamic KBM); one refinement
    # step on the residual brings the solution back to the accuracy of an SVD at a quarter to a
    # seventh of its cost. Unit-norm columns keep the Coriolis block (velocities squared) on the
    # scale of the others.
    scale = np.linalg.norm(B, axis=0)
    scale[scale == 0.0] = 1.0
    Bs = B / scale
    gram = Bs.T @ Bs
    factor = scipy.linalg.cho_factor(gram)  # LinAlgError: not positive definite
    if min_rcond > 0:
        rcond, info = scipy.linalg.lapack.dpocon(factor[0], float(np.abs(gram).sum(0).max()),
                                                 uplo="L" if factor[1] else "U")
        if info != 0 or not rcond >= min_rcond:
            raise np.linalg.LinAlgError(f"normal matrix ill-conditioned (rcond {rcond:.1e})")
    C = scipy.linalg.cho_solve(factor, Bs.T @ Y)
    C += scipy.linalg.cho_solve(factor, Bs.T @ (Y - Bs @ C))
    return C / scale[:, None], B.shape[1]


class LinearBasisRegressor(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Base of models B(X) @ C. Subclasses define `_design(X)` and `_parameter_constraints`,
    and `_check_params()` for what the constraints cannot express."""

    _parameter_constraints: dict = {}
    # Batch fits need two samples to be a fit at all; online learners set 1.
    _min_samples = 2

    def _check_params(self):
        """Hook: parameter checks beyond `_parameter_constraints`, a ValueError naming the
        parameter and its value."""

    def _check_inputs(self, X):
        """Hook for a subclass that constrains the input width (first fit only)."""

    def _validate_fit(self, X, y, reset: bool = True):
        """Validated X (n_samples, n_features) and Y (n_samples, n_outputs); with reset=False
        (a later partial_fit) the widths must match the first fit."""
        self._validate_params()
        self._check_params()
        X, y = check_X_y(self, X, y, reset, ensure_min_samples=self._min_samples)
        if reset:
            self._check_inputs(X)
            self._y_1d = y.ndim == 1
        Y = y.reshape(len(y), -1)
        if not reset and Y.shape[1] != self.control_points_.shape[1]:
            raise ValueError(f"y must have {self.control_points_.shape[1]} outputs as before, "
                             f"got {Y.shape[1]}")
        return X, Y

    def predict(self, X):
        """Outputs (n_samples, n_outputs), or (n_samples,) when fitted on a 1-D y."""
        check_is_fitted(self, "control_points_")
        X = check_X(self, X)
        out = self._predict_validated(X)
        return out[:, 0] if self._y_1d else out

    def _predict_validated(self, X):
        """(n_samples, n_outputs) for validated X; a subclass with a cheaper contraction than
        the basis rows overrides it."""
        C = self.control_points_
        out = np.empty((len(X), C.shape[1]))
        for s in chunks(len(X), C.shape[0]):
            out[s] = self._design(X[s]) @ C
        return out

    def n_basis_for(self, n_features: int) -> int:
        """Basis functions per output for inputs of n_features columns (a subclass knows)."""
        raise NotImplementedError

    def fit_memory(self, n_samples: int, n_features: int, n_outputs: int = 1) -> int:
        """Bytes a batch fit allocates at least: the (n_samples, n_basis) design matrix and the
        solver's copy of it, so that a harness can refuse an impossible fit before it starts."""
        return 2 * 8 * int(n_samples) * self.n_basis_for(n_features)

    @property
    def n_parameters_(self) -> int:
        """Basis functions per output: rows of `control_points_`."""
        return self.control_points_.shape[0]

    @property
    def n_params_(self) -> int:
        """Fitted numbers the model holds: every entry of `control_points_`."""
        return int(self.control_points_.size)


class DeltaRuleMixin:
    """fit / partial_fit / update by the δ-rule (Eq. 4.9) for a LinearBasisRegressor with the
    parameters of DELTA_RULE (learning_rate, repeats, shuffle, random_state, init) and a method
    `_start_net(n_features, n_outputs, X, Y)` giving the starting control points (X, Y the
    first batch, None when there is none; n_outputs None when the init is to determine it)."""

    _min_samples = 1

    def fit_memory(self, n_samples: int, n_features: int, n_outputs: int = 1) -> int:
        """The δ-rule holds the net and one basis row at a time, never a design matrix."""
        return 8 * self.n_basis_for(n_features) * (int(n_outputs) + 2)

    def fit(self, X, y):
        """Start from `init` and learn the samples once (times `repeats`)."""
        for attr in ("control_points_", "n_samples_seen_", "n_dof_"):
            self.__dict__.pop(attr, None)
        return self.partial_fit(X, y)

    def _start(self, n_features: int, n_outputs, X=None, Y=None):
        self.control_points_ = self._start_net(n_features, n_outputs, X, Y)
        self.n_samples_seen_ = 0
        self._rng = np.random.default_rng(self.random_state)

    def initial_estimator(self, n_features: int, n_outputs: int | None = None):
        """The model the first `partial_fit` would start from, without learning anything.

        A fitted copy of this learner (same parameters, `n_samples_seen_ = 0`) whose
        `control_points_` come from `init` for inputs of `n_features` columns; `predict` gives
        (n_samples, n_outputs) and `partial_fit` continues from it. `n_outputs` defaults to what
        the init determines (an array's or a robot's outputs; for init="zero", the n_dof torques of
        the dynamic KBM, while the kinematic KBM needs it given). init="linear" (Alg. 8) is fitted
        to the first batch and is refused here: it needs data."""
        if isinstance(n_features, bool) or not isinstance(n_features, Integral) or n_features < 1:
            raise ValueError(f"n_features must be a positive integer, got {n_features!r}")
        if n_outputs is not None and (isinstance(n_outputs, bool)
                                      or not isinstance(n_outputs, Integral) or n_outputs < 1):
            raise ValueError(f"n_outputs must be a positive integer or None, got {n_outputs!r}")
        est = type(self)(**self.get_params(deep=False))
        est._validate_params()
        est._check_params()
        est._check_inputs(np.empty((0, int(n_features))))
        est._start(int(n_features), None if n_outputs is None else int(n_outputs))
        est.n_features_in_ = int(n_features)
        est._y_1d = False
        return est

    def partial_fit(self, X, y):
        """One δ-rule pass (times `repeats`) over the samples in order (or shuffled); the first
        call starts from `init`."""
        first = not hasattr(self, "control_points_")
        X, Y = self._validate_fit(X, y, reset=first)
        if first:
            self._start(X.shape[1], Y.shape[1], X, Y)
        C, rate = self._net(), float(self.learning_rate)
        F = self._factors(X)
        pieces = list(chunks(len(X), C.shape[0]))
        # A batch too large for one basis chunk is re-evaluated per repetition, so that each
        # repetition still runs over the whole batch in order.
        B = self._design(X) if F is None and len(pieces) == 1 else None
        for _ in range(int(self.repeats)):
            order = self._rng.permutation(len(X)) if self.shuffle else np.arange(len(X))
            if F is not None:
                nlms_factors(C, F, Y, order, rate)
            elif B is not None:
                nlms_rows(C, B, Y, order, rate)
            else:
                for s in pieces:
                    rows = order[s]
                    nlms_rows(C, self._design(X[rows]), Y[rows], np.arange(len(rows)), rate)
        self.n_samples_seen_ += len(X) * int(self.repeats)
        return self

    def _net(self):
        """control_points_, made C-contiguous (the compiled rule updates it as a flat array)."""
        if not self.control_points_.flags.c_contiguous:
            self.control_points_ = np.ascontiguousarray(self.control_points_)
        return self.control_points_

    def _factors(self, X):
        """Per-joint factors (n_samples, n_dof, k) whose tensor products are the basis rows, or
        None when the rows are not a plain tensor product (then `_design` gives them)."""
        return None

    def update(self, x, target):
        """One δ-rule step without input validation, for control loops: x (n_features,),
        target (n_outputs,)."""
        self._net()
        self._step(np.asarray(x, dtype=np.float64), np.asarray(target, dtype=np.float64).ravel(),
                   float(self.learning_rate))
        self.n_samples_seen_ += 1
        return self

    def _step(self, x, y, rate):
        """Eq. 4.9 for one sample x (n_features,), y (n_outputs,); a subclass with a compiled
        basis row overrides it."""
        nlms_step(self.control_points_, self._design(x[None, :])[0], y, rate)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # An incremental rule from a zero net is not meant to fit a batch in one pass; sklearn's
        # score checks on 1-pass fits do not describe it. The rate, not the data, sets accuracy.
        tags.regressor_tags.poor_score = True
        return tags
