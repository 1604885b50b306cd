"""Parametric calibration of a known arm's kinematic model (beyond the thesis): the standard
practice for chapter 7's problem, against which KBM's generality is weighed.

The nominal MuJoCo model of the robot is kept; only a few geometric parameters are identified
from (joint angles, measured positions) by nonlinear least squares
(`scipy.optimize.least_squares`, Levenberg-Marquardt where the samples determine every
parameter, the trust-region reflective method otherwise) with analytic Jacobians from the
MuJoCo frames (joint axes and anchors, body frames of `mj_kinematics`):

- "offsets": one encoder offset per joint (the joint truly stands at q + offset);
- "dh": the offsets and a pose error of each body that carries a chain joint (3 translations
  in its parent's frame, 3 rotations about its own frame's axes): link lengths, offsets along
  the axes, twists and the base's placement;
- "full": "dh" and the offset of the measured point (the marker or tool) in its body's frame.

Six pose numbers per body are more than the positions determine (a rotation of a body about
its joint axis is the joint offset; a translation along a joint axis may slide into the next
link): the identified parameters are the coordinates of the directions the positions
determine, from an SVD of the column-scaled parameter Jacobian of the nominal model over
configurations spread over its joint box (the identifiable combinations, as the calibration
literature's base parameters). `n_params_` counts them. What the parameters cannot express (a
bent tool, an elastic link) stays in the residual, reported as `residual_rms_mm_` and
`residual_max_mm_` after the fit.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import mujoco
import numpy as np
from scipy.optimize import least_squares
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X, check_X_y
from .fill import words

__all__ = ["Calibration", "KinematicParameters", "expected_failed_checks"]

PARAMS = ("offsets", "dh", "full")
# directions whose scaled singular value is below this fraction of the largest are not
# determined by positions (structural redundancies give ~1e-15)
RANK_TOL = 1e-9
N_PROBE = 400  # configurations of the identifiability analysis, from a fixed stream


def _skew(v):
    """(..., 3, 3) cross-product matrices of (..., 3) vectors."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _exp_quat(w):
    """Unit quaternion (w, x, y, z) of the rotation vector w (3,)."""
    theta = float(np.linalg.norm(w))
    if theta < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    half = 0.5 * theta
    return np.concatenate([[math.cos(half)], math.sin(half) / theta * np.asarray(w)])


def _right_jacobian(w):
    """J_r(w): Exp(w + e) = Exp(w) Exp(J_r(w) e) to first order in e."""
    theta = float(np.linalg.norm(w))
    K = _skew(np.asarray(w, float))
    if theta < 1e-8:
        return np.eye(3) - 0.5 * K
    return (np.eye(3) - (1 - math.cos(theta)) / theta**2 * K
            + (theta - math.sin(theta)) / theta**3 * K @ K)


class KinematicParameters:
    """The nominal model of a robot with its geometric parameters exposed.

    The raw parameter vector p (n_raw,) is [joint offsets (n_dof), then per chain body
    (translation (3) in its parent's frame, rotation vector (3) about its own axes) for "dh" and
    "full", then the site offset (3) in its body's frame for "full"]; p = 0 is the nominal
    model. `positions(Q, p)` and `jacobian(Q, p)` evaluate it with MuJoCo; `model_spec(p)` is
    the perturbed model as an MjSpec (for tests and for looking at the result)."""

    def __init__(self, robot, params: str):
        self.robot, self.params = robot, params
        self.model = robot.spec.compile()   # a private model whose body poses are changed
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.n_dof = robot.n_dof
        self.joint_ids = np.asarray(robot.joint_ids)
        self.qpos_adr = np.asarray(robot.qpos_adr)
        self.site_id = int(robot.site_id)
        self.site_body = int(m.site_bodyid[self.site_id])
        self.bodies = list(dict.fromkeys(int(m.jnt_bodyid[j]) for j in self.joint_ids)) \
            if params != "offsets" else []
        self.parents = [int(m.body_parentid[b]) for b in self.bodies]
        self.pos0 = m.body_pos.copy()
        self.quat0 = m.body_quat.copy()
        self.site0 = m.site_pos[self.site_id].copy()
        self.n_raw = self.n_dof + 6 * len(self.bodies) + (3 if params == "full" else 0)

    def split(self, p):
        n, k = self.n_dof, len(self.bodies)
        offsets = p[:n]
        poses = p[n:n + 6 * k].reshape(k, 6)
        site = p[n + 6 * k:] if self.params == "full" else np.zeros(3)
        return offsets, poses, site

    def _set(self, p):
        m = self.model
        _, poses, site = self.split(p)
        for (b, pose) in zip(self.bodies, poses):
            m.body_pos[b] = self.pos0[b] + pose[:3]
            q = np.empty(4)
            mujoco.mju_mulQuat(q, self.quat0[b] / np.linalg.norm(self.quat0[b]), _exp_quat(pose[3:]))
            m.body_quat[b] = q
        m.site_pos[self.site_id] = self.site0 + site

    def _frames(self, Q, p, full: bool):
        """Site positions (n, 3) and, with `full`, the frames the Jacobian needs.

        One mj_kinematics per sample: the loop body only copies in and out of views of the
        MjData arrays taken once (their memory stays put), the offsets added to all samples at
        once: the same floating-point operations as per sample, without the per-sample cost of
        MjData's attribute look-ups and fancy indexing (about half a fit of `offsets`)."""
        self._set(p)
        m, d = self.model, self.data
        offsets = self.split(p)[0]
        n = len(Q)
        P = np.empty((n, 3))
        Qo = Q + offsets
        qpos, site = d.qpos, d.site_xpos[self.site_id]
        adr = self.qpos_adr
        a0 = int(adr[0]) if len(adr) else 0
        span = slice(a0, a0 + len(adr)) if np.array_equal(adr, np.arange(a0, a0 + len(adr))) \
            else adr
        kinematics = mujoco.mj_kinematics
        if not full:
            for i in range(n):
                qpos[span] = Qo[i]
                kinematics(m, d)
                P[i] = site
            return P, None
        xpos, xmat = np.empty((n, m.nbody, 3)), np.empty((n, m.nbody, 9))
        anchor, axis = np.empty((n, self.n_dof, 3)), np.empty((n, self.n_dof, 3))
        d_xpos, d_xmat, d_anchor, d_axis = d.xpos, d.xmat, d.xanchor, d.xaxis
        ids = self.joint_ids
        for i in range(n):
            qpos[span] = Qo[i]
            kinematics(m, d)
            P[i] = site
            xpos[i], xmat[i] = d_xpos, d_xmat
            np.take(d_anchor, ids, axis=0, out=anchor[i])
            np.take(d_axis, ids, axis=0, out=axis[i])
        return P, (xpos, xmat.reshape(n, m.nbody, 3, 3), anchor, axis)

    def positions(self, Q, p):
        """Site positions (n_samples, 3) in m of the model with raw parameters p."""
        return self._frames(np.asarray(Q, float), np.asarray(p, float), False)[0]

    def jacobian(self, Q, p):
        """(positions (n, 3), dP/dp (n, 3, n_raw)) of the model with raw parameters p."""
        p = np.asarray(p, float)
        P, (xpos, xmat, anchor, axis) = self._frames(np.asarray(Q, float), p, True)
        n = len(P)
        J = np.empty((n, 3, self.n_raw))
        # an encoder offset turns everything beyond its joint about the joint's axis line
        J[:, :, :self.n_dof] = np.cross(axis, P[:, None, :] - anchor).transpose(0, 2, 1)
        _, poses, _ = self.split(p)
        col = self.n_dof
        for b, parent, pose in zip(self.bodies, self.parents, poses):
            Rp = xmat[:, parent]
            J[:, :, col:col + 3] = Rp
            # the body's frame before its joints: parent's frame moved by (pos, quat)
            R0 = Rp @ self._quat_mat(self.model.body_quat[b])
            o0 = xpos[:, parent] + np.einsum("nij,j->ni", Rp, self.model.body_pos[b])
            J[:, :, col + 3:col + 6] = -_skew(P - o0) @ R0 @ _right_jacobian(pose[3:])
            col += 6
        if self.params == "full":
            J[:, :, col:col + 3] = xmat[:, self.site_body]
        return P, J

    @staticmethod
    def _quat_mat(q):
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, np.asarray(q, float) / np.linalg.norm(q))
        return R.reshape(3, 3)

    def model_spec(self, p) -> mujoco.MjSpec:
        """The perturbed model as a new MjSpec: body poses and site moved by p; the encoder
        offsets are not part of a model (apply them to the joint angles)."""
        spec = self.robot.spec.copy()
        m = self.robot.model
        _, poses, site = self.split(np.asarray(p, float))
        for b, pose in zip(self.bodies, poses):
            body = spec.body(m.body(b).name)
            body.pos = np.array(body.pos, float) + pose[:3]
            q0 = np.array(body.quat, float)
            q = np.empty(4)
            mujoco.mju_mulQuat(q, q0 / np.linalg.norm(q0), _exp_quat(pose[3:]))
            body.quat = q
        s = spec.site(self.robot.site)
        s.pos = np.array(s.pos, float) + site
        return spec


def identifiable_basis(kin: KinematicParameters, seed: int = 0):
    """(basis (n_raw, r), singular values): the raw-parameter directions the site positions
    determine, from the nominal model's column-scaled Jacobian at N_PROBE configurations drawn
    uniformly from the joint box (limits clipped to ±π)."""
    rng = np.random.default_rng(seed)
    lim = np.clip(kin.robot.joint_ranges, -math.pi, math.pi)
    Q = rng.uniform(lim[:, 0], lim[:, 1], (N_PROBE, kin.n_dof))
    _, J = kin.jacobian(Q, np.zeros(kin.n_raw))
    J = J.reshape(-1, kin.n_raw)
    scale = np.linalg.norm(J, axis=0)
    # a parameter that moves the site by rounding errors only (a turn about an axis through
    # the site) is not scaled up to look determined
    dead = scale <= RANK_TOL * scale.max()
    scale[dead] = 1.0
    J[:, dead] = 0.0
    _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    r = int(np.sum(s > RANK_TOL * s[0]))
    return Vt[:r].T / scale[:, None], s


class Calibration(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Calibration of a known arm's MuJoCo model: joint offsets, link and marker errors by LM.

    The nominal model's parameters are identified by Levenberg-Marquardt (scipy) with analytic
    Jacobians from MuJoCo's frames (module docstring).

    Parameters
    ----------
    robot : str or None, default None
        The nominal model: a name of the robots catalogue or an MJCF path; the fill word
        "cell-robot" stands for the cell's own robot (`learners.fill`). None: the thesis's
        chain (Eq. 6.1) with as many hinges as X has columns ("dh<n>", n = 2..12).
    site : str, default "ee"
        The site whose position the targets measure.
    params : {"offsets", "dh", "full"}, default "full"
        Which parameters are identified (module docstring).
    max_nfev : int, default 100
        At most this many model evaluations of the least-squares solver.
    ridge : float, default 0.0
        Weight of a pull towards the nominal model (residuals sqrt(ridge) * z on the scaled
        identifiable coordinates z): 0 fits the data alone.

    Attributes
    ----------
    raw_params_ : (n_raw,) the identified perturbation of the nominal model
    joint_offsets_ : (n_dof,) rad
    n_params_ : identified parameters (the rank of the identifiable directions)
    residual_rms_mm_, residual_max_mm_ : what the model leaves of the training targets (mm)
    n_iter_ : model evaluations of the solver; status_ : its message
    """

    _parameter_constraints: dict = {
        "robot": [str, None],
        "site": [str],
        "params": [StrOptions(set(PARAMS))],
        "max_nfev": [Interval(Integral, 1, None, closed="left")],
        "ridge": [Interval(Real, 0.0, None, closed="left")],
    }
    FILL_WORDS = words("cell-robot")

    def __init__(self, robot=None, site="ee", params="full", max_nfev=100, ridge=0.0):
        self.robot = robot
        self.site = site
        self.params = params
        self.max_nfev = max_nfev
        self.ridge = ridge

    def _check_params(self):
        if self.robot in self.FILL_WORDS:
            raise ValueError(f"robot={self.robot!r} is a fill word: a protocol's data fills "
                             "it in with the cell's robot; give a robot name or MJCF path "
                             "to fit outside a protocol")

    def _robot_key(self, n_features: int) -> str:
        return f"dh{n_features}" if self.robot is None else self.robot

    def _nominal(self, n_features: int):
        import robots
        name = self.robot
        if name is None:
            name = f"dh{n_features}"
            if name not in robots.available():
                raise ValueError(f"robot=None takes the thesis chain with {n_features} hinges, "
                                 f"which the catalogue lacks (dh2..dh12 with 1 feature(s) per "
                                 f"joint); got n_features = {n_features}; give robot=NAME|PATH")
        try:
            body = robots.load(name, site=self.site)
        except robots.RobotError as exc:
            raise ValueError(f"robot={name!r}: {exc}") from None
        if body.n_dof != n_features:
            raise ValueError(f"robot {name!r} has {body.n_dof} joints but X has {n_features} "
                             "columns")
        return body

    def fit(self, X, y):
        """Identify the parameters from joint angles X (n, n_dof) and positions y (n, 3) in m."""
        self._validate_params()
        self._check_params()
        X, y = check_X_y(self, X, y, reset=True, ensure_min_samples=1)
        Y = y.reshape(len(y), -1)
        if Y.shape[1] != 3:
            raise ValueError(f"calibration fits site positions: y must have 3 columns (x, y, z "
                             f"in m), got {Y.shape[1]}")
        self._y_1d = False
        kin = KinematicParameters(self._nominal(X.shape[1]), self.params)
        basis, _ = identifiable_basis(kin)
        ridge = math.sqrt(float(self.ridge))
        r = basis.shape[1]

        def residual(z):
            res = (kin.positions(X, basis @ z) - Y).ravel()
            return np.concatenate([res, ridge * z]) if ridge else res

        def jac(z):
            _, J = kin.jacobian(X, basis @ z)
            Jz = J.reshape(-1, kin.n_raw) @ basis
            return np.vstack([Jz, ridge * np.eye(r)]) if ridge else Jz

        n_res = Y.size + (r if ridge else 0)
        method = "lm" if n_res >= r else "trf"
        sol = least_squares(residual, np.zeros(r), jac=jac, method=method,
                            max_nfev=int(self.max_nfev), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            x_scale="jac")
        self._kin = kin
        self.basis_ = basis
        self.coefficients_ = sol.x
        self.raw_params_ = basis @ sol.x
        self.joint_offsets_ = self.raw_params_[:kin.n_dof].copy()
        err = np.linalg.norm(kin.positions(X, self.raw_params_) - Y, axis=1) * 1000.0
        self.residual_rms_mm_ = float(np.sqrt(np.mean(err**2)))
        self.residual_max_mm_ = float(err.max())
        self.n_iter_ = int(sol.nfev)
        self.status_ = str(sol.message)
        self.robot_path_ = self._robot_key(X.shape[1])
        return self

    def predict(self, X):
        """Site positions (n_samples, 3) in m of the calibrated model."""
        check_is_fitted(self, "raw_params_")
        X = check_X(self, X)
        return self.kinematics_.positions(X, self.raw_params_)

    @property
    def kinematics_(self) -> KinematicParameters:
        """The nominal model with its parameters (rebuilt after unpickling: MuJoCo models
        are not pickled)."""
        check_is_fitted(self, "raw_params_")
        if getattr(self, "_kin", None) is None:
            import robots
            self._kin = KinematicParameters(robots.load(self.robot_path_, site=self.site),
                                            self.params)
        return self._kin

    def __getstate__(self):
        state = super().__getstate__() if hasattr(super(), "__getstate__") else dict(self.__dict__)
        state = dict(state)
        state.pop("_kin", None)
        return state

    @property
    def n_params_(self) -> int:
        return int(self.basis_.shape[1])

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False
        # a fixed kinematic structure fits a robot's positions, not arbitrary data
        tags.regressor_tags.poor_score = True
        return tags


# scikit-learn's checks that fit one-output targets (or 1 feature): a calibration fits a site's
# positions, (n_samples, 3), of a robot with n_features joints, and refuses other targets by
# name; tests/test_calib.py covers what these would test on valid data
_POSITIONS = "fits targets that are not site positions (n_samples, 3) of an arm with X's joints"
_NOT_APPLICABLE = (
    "check_fit_score_takes_y", "check_estimators_overwrite_params",
    "check_dont_overwrite_parameters", "check_estimators_fit_returns_self",
    "check_readonly_memmap_input", "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit", "check_estimators_dtypes", "check_dtype_object",
    "check_pipeline_consistency", "check_estimators_nan_inf", "check_estimators_pickle",
    "check_estimators_pickle(readonly_memmap=True)", "check_f_contiguous_array_estimator",
    "check_regressor_data_not_an_array", "check_regressors_no_decision_function",
    "check_methods_sample_order_invariance", "check_methods_subset_invariance",
    "check_fit2d_1feature", "check_dict_unchanged", "check_fit_idempotent",
    "check_fit_check_is_fitted", "check_n_features_in", "check_fit2d_predict1d",
    "check_regressors_train", "check_regressor_multioutput", "check_regressors_int",
    "check_fit2d_1sample")


def expected_failed_checks(estimator) -> dict[str, str]:
    """{check name: reason} for tests/test_contract.py (as learners.dbm declares its own)."""
    return dict.fromkeys(_NOT_APPLICABLE, _POSITIONS)
