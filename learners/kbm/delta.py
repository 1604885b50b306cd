"""KBM learned online by the δ-rule / NLMS (thesis section 4.3, Eq. 4.9)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..linear import ALPHA, DELTA_RULE, DeltaRuleMixin
from ..online import nlms_step
from ..tensor import tensor_row
from . import FORM, KBMBase, KBMLeastSquares, basis
from .init import linear_control_net


def exact_control_net(robot_name: str, alpha: float, form: str) -> np.ndarray:
    """The exact KBM of a named robot (or MJCF path): LLMS on noise-free FK of 2 * 3**d samples
    spread over Theta(90 deg), exact over the whole range (tests/test_kbm.py)."""
    import robots

    robot = robots.load(robot_name)
    rng = np.random.default_rng(0)
    Q = rng.uniform(-math.pi / 2, math.pi / 2, (2 * 3**robot.n_dof, robot.n_dof))
    return KBMLeastSquares(alpha=alpha, form=form).fit(Q, robot.fk(Q)).control_points_


@njit  # not cached: it calls the fast-math kernels of learners.online (see there)
def _alpha_step(C, x, y, alpha, rate, F, row):
    """One δ-rule step of the alpha-form KBM, basis row and all, in one compiled call; F (d, 3)
    and row (3**d,) are scratch (allocating them would double the cost of a step)."""
    basis.alpha_factors(x, alpha, F)
    tensor_row(F, row)
    nlms_step(C, row, y, rate)


class KBMDelta(DeltaRuleMixin, KBMBase):
    """KBM learned incrementally by the normalized δ-rule (NLMS, Eq. 4.9), with partial_fit.

    Parameters
    ----------
    alpha : float, default pi/4
        Opening angle (rad), as for kbm-llms.
    form : {"alpha", "spline"}, default "alpha"
    learning_rate : float, default 0.5
        The normalized rate nu~ in (0, 1]; 1 makes the model reproduce each sample right after
        learning it.
    init : str or array, default "zero"
        Starting control net on the first fit/partial_fit: "zero"; "linear" (Alg. 8, a linear
        model of the first batch, vertices at -alpha, 0, +alpha); "robot:<name>" (the exact KBM
        of that robot, e.g. "robot:dh6"); or an array (3**n_dof, n_outputs) of control points,
        e.g. `other_model.control_points_`.
    repeats : int, default 1
        How often each batch given to fit/partial_fit is processed: the thesis's mini-batch
        learning repeats a small batch (27 samples in Fig. 6.8).
    shuffle : bool, default False
        Process each repetition in a random order (seeded by random_state) instead of as given.
    random_state : int, default 0
    """

    _parameter_constraints = {"alpha": ALPHA, "form": FORM, **DELTA_RULE}

    def __init__(self, alpha: float = math.pi / 4, form: str = "alpha", learning_rate: float = 0.5,
                 init="zero", repeats: int = 1, shuffle: bool = False, random_state: int = 0):
        self.alpha = alpha
        self.form = form
        self.learning_rate = learning_rate
        self.init = init
        self.repeats = repeats
        self.shuffle = shuffle
        self.random_state = random_state

    def _check_params(self):
        super()._check_params()
        if isinstance(self.init, str) and not (self.init in ("zero", "linear")
                                               or self.init.startswith("robot:")):
            raise ValueError(f"init must be 'zero', 'linear', 'robot:<name>' or an array of "
                             f"control points, got {self.init!r}")

    def _start_net(self, n_features, n_outputs, X=None, Y=None):
        n_params = 3**n_features
        init = self.init
        if isinstance(init, str):
            if init == "zero":
                if n_outputs is None:
                    raise ValueError("init='zero' does not determine the number of outputs; "
                                     "give n_outputs")
                return np.zeros((n_params, n_outputs))
            if init == "linear":
                if X is None:
                    raise ValueError("init='linear' (Alg. 8) is an affine fit to the first batch: "
                                     "the starting net needs data; give it to partial_fit")
                return linear_control_net(X, Y, self.alpha)
            C = exact_control_net(init.removeprefix("robot:"), self.alpha, self.form)
        else:
            C = np.array(getattr(init, "control_points_", init), dtype=float)
        C = C.reshape(len(C), -1)
        n_out = C.shape[1] if n_outputs is None else n_outputs
        if C.shape != (n_params, n_out):
            raise ValueError(f"init control points must have shape ({n_params}, {n_out}) "
                             f"for {n_features} joints and {n_out} outputs, got {C.shape}")
        return C.copy()

    def _factors(self, X):
        return basis.joint_basis(X, self.alpha, self.form)

    def _step(self, x, y, rate):
        C = self.control_points_
        scratch = self.__dict__.get("_scratch")
        if scratch is None or scratch[1].shape[0] != C.shape[0] or scratch[0].shape[0] != len(x):
            scratch = self._scratch = (np.empty((len(x), 3)), np.empty(C.shape[0]))
        if self.form == "alpha":
            _alpha_step(C, x, y, float(self.alpha), rate, *scratch)
        else:
            tensor_row(basis.joint_basis(x[None, :], self.alpha, self.form)[0], scratch[1])
            nlms_step(C, scratch[1], y, rate)
