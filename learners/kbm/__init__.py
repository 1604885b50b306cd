"""Kinematic Bézier Maps (thesis chapter 3.2 and 4) as scikit-learn estimators.

Modules: `basis` (the rational Bézier basis, Eq. 3.15-3.26), `geometry` (questions about a
control net: subdivision, the quartic of a diagonal path, derivative frames, isosceles
residues), `init` (starting nets, Alg. 8), `pose` (orientation outputs), the learners `delta`
(δ-rule), `pls` (PLS-1), `symmetry` (symmetry-constrained fit), and here the least-squares fit.
"""
from __future__ import annotations

import math

import numpy as np
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ..linear import ALPHA, SOLVER, LinearBasisRegressor, check_alpha, least_squares
from ..tensor import contract, contract_jacobian
from . import basis
from .pose import targets_to_pose

FORM = [StrOptions(set(basis.FORMS))]

# What code outside learners/ may import: the two classes here and these modules (imported on
# first use, `from learners.kbm import geometry`; their own __all__, where they have one, says
# which of their names are public).
__all__ = ["KBMBase", "KBMLeastSquares",
           "basis", "delta", "geometry", "init", "pls", "pose", "symmetry"]


class KBMBase(LinearBasisRegressor):
    """Shared evaluation of a fitted KBM: `control_points_` is (3**n_dof, n_outputs).

    X are joint angles in rad, (n_samples, n_dof); y are outputs (positions in m, ...),
    (n_samples,) or (n_samples, n_outputs).
    """

    def n_basis_for(self, n_features: int) -> int:
        return 3 ** int(n_features)

    def _check_params(self):
        if getattr(self, "form", "alpha") == "alpha":  # the spline form has no alpha
            check_alpha(self.alpha)

    def _design(self, X):
        return basis.design_matrix(X, self.alpha, getattr(self, "form", "alpha"))

    def _predict_validated(self, X):
        # The basis is a tensor product of three functions per joint: contracting the net joint
        # group by joint group never forms the (n_samples, 3**n_dof) rows (5x faster at d = 6).
        form = getattr(self, "form", "alpha")
        F = (basis.alpha_factors_many(X, float(self.alpha)) if form == "alpha"
             else basis.joint_basis(X, self.alpha, form))
        return contract(F, self.control_points_)

    def jacobian(self, X):
        """Analytic Jacobian of the fitted model, d output / d theta: (n_samples, n_outputs,
        n_dof). The rational basis is differentiated per joint (section 3.2.1)."""
        check_is_fitted(self, "control_points_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        F, dF = basis.joint_basis(X, self.alpha, getattr(self, "form", "alpha"), derivative=True)
        return contract_jacobian(F, dF, self.control_points_)

    def predict_pose(self, X):
        """Poses (n_samples, 4, 4) of a model fitted on the 12 entries of the upper 3x4 block of
        homogeneous matrices (row-major); the rotation is re-orthonormalized by SVD."""
        return targets_to_pose(self.predict(X))


class KBMLeastSquares(KBMBase):
    """KBM fitted by linear least squares (thesis Eq. 4.4; Eq. 3.19 with weights 3.21).

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle of the control net (rad). It must keep cos(alpha) != 0: at pi/2 the middle
        weights vanish and the basis no longer spans a circle. pi/4 puts the control vertices at
        +-45 deg, the width of most training sets of chapter 6, and gave the best-conditioned
        fits on Theta(90 deg) among 30..85 deg (max error over +-170 deg of 7.5e-9 mm at d = 6).
    form : {"alpha", "spline"}, default "alpha"
        "alpha": Eq. 3.19 with the transform tau_alpha (3.15), which grows without bound as
        theta -> +-pi. "spline": the hyper-parameter-free Bézier-spline form (Eq. 3.24-3.26),
        three segments of pi/3 per joint, sound on the whole circle; alpha is then unused.
    solver : {"auto", "lstsq", "cholesky"}, default "auto"
        "lstsq": SVD-based least squares, the minimum-norm solution when n_samples < 3**n_dof.
        "cholesky": the normal equations of Eq. 4.4 by Cholesky with one step of iterative
        refinement; needs n_samples >= 3**n_dof. "auto": "cholesky" where it is as exact as the
        SVD (n_samples >= 3**n_dof and a well-conditioned normal matrix, see
        learners.linear.least_squares), "lstsq" otherwise; 4-7 times faster than "lstsq" at
        d = 6 with 1000-5000 samples, and equal to it to ~1e-12 relative.
    """

    _parameter_constraints = {"alpha": ALPHA, "form": FORM, "solver": SOLVER}

    def __init__(self, alpha: float = math.pi / 4, form: str = "alpha", solver: str = "auto"):
        self.alpha = alpha
        self.form = form
        self.solver = solver

    def fit(self, X, y):
        X, Y = self._validate_fit(X, y)
        B = self._design(X)
        if self.solver == "cholesky":
            if len(X) < B.shape[1]:
                raise ValueError(f"solver='cholesky' needs n_samples >= 3**n_dof = {B.shape[1]}, "
                                 f"got {len(X)}; use solver='lstsq' for the minimum-norm solution")
        self.control_points_, self.rank_ = least_squares(B, Y, self.solver)
        return self
