"""Decomposition without intermediate markers (thesis chapter 5, Ulbrich et al. 2012b).

The forward kinematics of a serial chain is a product of rigid transformations, so it can be
learned as the product of shorter kinematics, n(xi, mu) = n_1(xi) . n_2(mu) (Eq. 5.6), each
learned by any regressor on 12 outputs (the upper 3x4 block of a homogeneous matrix), from
observations of the end-effector's 6-D pose alone. With the reference configuration
theta~ = (xi~, mu~):

    k_1(xi) = k(xi, mu~)                       (Eq. 5.3; mu held at mu~ while xi varies)
    k_2(mu) = k(xi~, mu~)^-1 . k(xi~, mu)      (Eq. 5.5; xi held at xi~ while mu varies)

and recursively (Alg. 13) for more parts: part j >= 2 learns k(theta~)^-1 . k(theta~ with the
joints of part j replaced), so the product over the parts telescopes to k(theta).

Pose layout: a pose is a 4x4 homogeneous matrix; its 12 learned entries are the upper 3x4 block
in row-major order (R00 R01 R02 p0 R10 ... p2), as in `learners.kbm.pose.pose_targets`.
Units follow the data: joint angles in rad, positions in the unit of the poses (m for
`robots`).
"""
from __future__ import annotations

import copy
import math
import numbers
from typing import NamedTuple

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X
from . import LearnerError, create
from .kbm.pose import orthonormalize, pose_targets

# what the studies and scripts may use; expected_failed_checks is the module hook that the
# contract test (tests/test_contract.py) reads
__all__ = ["Decomposition", "DecompositionError", "Exploration", "expected_failed_checks",
           "fit_independent", "independent_exploration", "part_lengths", "rigid_error"]

# Largest deviation of an observed pose from a rigid transform (max |R^T R - I|, |det R - 1|,
# |last row - (0 0 0 1)|) that is taken for round-off: MuJoCo's site frames meet it by 1e-12.
POSE_TOL = 1e-6
# Joint angles of a constrained set must equal the reference to this (rad): the sets are built
# by copying the reference, so only round-off of recomputed angles is tolerated.
REFERENCE_TOL = 1e-9
# Step (rad) of the central difference quotient of Eq. 5.10 for parts without a `jacobian`:
# near the cube root of machine epsilon, where truncation and round-off errors balance.
FD_STEP = 6e-6


class DecompositionError(LearnerError):
    """A decomposition that cannot be built or learned as asked (split, parts, poses, data)."""


# -- chains and poses ---------------------------------------------------------------------------

def part_lengths(n_dof: int, split=None, parts=None) -> tuple[int, ...]:
    """Joints per part, in chain order from the base.

    split : int, the joints of the first part of a two-part decomposition (1 ... n_dof - 1).
    parts : int n, the recursive decomposition of Alg. 13 with chains of length l = ceil(n_dof / n)
        (the last one shorter when l does not divide n_dof); or a sequence of part lengths.
    Neither: two parts, split = n_dof // 2 (the split that needs the fewest samples, section 5.3).
    """
    d = int(n_dof)
    if d < 2:
        raise DecompositionError(f"a decomposition needs a chain of at least 2 joints, got "
                                 f"n_features = {d}")
    if split is not None and parts is not None:
        raise DecompositionError(f"give split or parts, not both; got split={split!r}, "
                                 f"parts={parts!r}")
    if parts is None:
        k = d // 2 if split is None else split
        if not isinstance(k, numbers.Integral) or isinstance(k, bool) or not 1 <= k <= d - 1:
            raise DecompositionError(f"split must be an integer in 1 ... {d - 1} (the joints of "
                                     f"the first part of a {d}-joint chain), got {k!r}")
        return (int(k), d - int(k))
    if isinstance(parts, numbers.Integral) and not isinstance(parts, bool):
        n = int(parts)
        if not 2 <= n <= d:
            raise DecompositionError(f"parts must be an integer in 2 ... {d} for a {d}-joint "
                                     f"chain, or a sequence of part lengths, got {parts!r}")
        l = -(-d // n)
        lengths = [l] * (d // l) + ([d % l] if d % l else [])
        if len(lengths) != n:
            raise DecompositionError(
                f"parts={n}: Alg. 13 with chains of length l = ceil({d}/{n}) = {l} gives "
                f"{len(lengths)} parts {tuple(lengths)}, not {n}; give the lengths as a sequence")
        return tuple(lengths)
    try:
        lengths = tuple(int(v) for v in parts)
        ok = all(v == w for v, w in zip(lengths, parts))
    except (TypeError, ValueError):
        ok = False
    if not ok or len(lengths) < 2 or min(lengths) < 1 or sum(lengths) != d:
        raise DecompositionError(f"parts must be 2 or more positive part lengths summing to the "
                                 f"{d} joints, got {parts!r}")
    return lengths


def _slices(lengths) -> list[slice]:
    ends = np.cumsum((0,) + tuple(lengths))
    return [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]


def rigid_error(T: np.ndarray) -> np.ndarray:
    """Per pose (n,), the largest deviation from a rigid transform: |R^T R - I|, |det R - 1| and
    |last row - (0, 0, 0, 1)|, as max-norms."""
    T = np.asarray(T, float)
    R = T[:, :3, :3]
    ortho = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    det = np.abs(np.linalg.det(R) - 1.0)
    last = np.abs(T[:, 3, :] - (0.0, 0.0, 0.0, 1.0)).max(axis=1)
    return np.maximum(np.maximum(ortho, det), last)


def as_poses(Y, name: str = "Y", tol: float = POSE_TOL) -> np.ndarray:
    """Y (n, 4, 4) homogeneous matrices or (n, 12) upper 3x4 blocks (row-major) -> (n, 4, 4),
    refused unless every pose is a rigid transform to `tol`."""
    if Y is None:
        raise DecompositionError(f"Decomposition requires y to be passed, but the target y is "
                                 f"None; {name} must be end-effector poses")
    Y = np.asarray(Y, dtype=float)
    if Y.ndim == 3 and Y.shape[1:] == (4, 4):
        T = Y.copy()
    elif Y.ndim == 2 and Y.shape[1] == 12:
        T = np.zeros((len(Y), 4, 4))
        T[:, :3, :] = Y.reshape(-1, 3, 4)
        T[:, 3, 3] = 1.0
    else:
        raise DecompositionError(f"{name} must be end-effector poses, (n_samples, 4, 4) "
                                 f"homogeneous matrices or (n_samples, 12) upper 3x4 blocks in "
                                 f"row-major order, got shape {Y.shape}")
    if not np.isfinite(T).all():
        raise DecompositionError(f"{name} contains NaN or inf")
    err = rigid_error(T)
    if len(err) and err.max() > tol:
        i = int(err.argmax())
        raise DecompositionError(
            f"{name} must hold rigid transforms (R^T R = I, det R = 1, last row 0 0 0 1, to "
            f"{tol:g}); pose {i} deviates by {err[i]:.3g} ({int((err > tol).sum())} of "
            f"{len(err)} poses do)")
    return T


def _affine(Y12: np.ndarray) -> np.ndarray:
    """(n, 12) predictions -> (n, 4, 4) affine matrices, rotation block as predicted."""
    T = np.zeros((len(Y12), 4, 4))
    T[:, :3, :] = np.asarray(Y12, float).reshape(-1, 3, 4)
    T[:, 3, 3] = 1.0
    return T


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    R, p = T[:, :3, :3], T[:, :3, 3]
    out = np.zeros_like(T)
    out[:, :3, :3] = np.swapaxes(R, 1, 2)
    out[:, :3, 3] = -np.einsum("nji,nj->ni", R, p)
    out[:, 3, 3] = 1.0
    return out


def _count_params(model) -> int:
    """Fitted numbers a part holds, counted like `suite.tasks_compare.count_params`."""
    if hasattr(model, "n_params_"):
        return int(model.n_params_)
    if hasattr(model, "control_points_"):
        return int(np.asarray(model.control_points_).size)
    if isinstance(getattr(model, "weights_", None), np.ndarray):
        return int(model.weights_.size)
    if hasattr(model, "mixture_"):
        m = model.mixture_
        return int(m.means_.size + m.covariances_.size + m.weights_.size)
    return int(sum(v.size for k, v in vars(model).items()
                   if k.endswith("_") and not k.startswith("_") and isinstance(v, np.ndarray)))


def _is_fitted(est) -> bool:
    try:
        check_is_fitted(est)
    except Exception:
        return False
    return True


# -- the composite ------------------------------------------------------------------------------

class Decomposition(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Forward kinematics as a product of learned shorter kinematics (thesis chapter 5).

    X are joint angles in rad, (n_samples, n_dof), in chain order from the base; targets Y are
    end-effector poses, (n_samples, 4, 4) homogeneous matrices or (n_samples, 12) upper 3x4
    blocks in row-major order (R00 R01 R02 p0 R10 R11 R12 p1 R20 R21 R22 p2, as
    `learners.kbm.pose.pose_targets`). Each part j is a regressor from its own joints to those
    12 entries; the model is n(theta) = n_1(theta_1) . ... . n_m(theta_m) (Eq. 5.6), composed
    from the parts' raw predictions.

    Learning:

    - `fit_explored(X_sets, Y_sets, reference, ...)`: independent learning, Alg. 14 and 15
      (and their recursion, Alg. 13), from the constrained sets of `independent_exploration`:
      in set j only the joints of part j move, the others stand at the reference theta~.
      `fit_independent(robot, ...)` (module function) runs the exploration on a robot and fits.
    - `fit(X, Y)`: the same learning from the constrained sets given as one array in any order:
      the reference is the most frequent configuration of each part's joints, and every row
      must belong to a set (all joints but one part's at the reference). Arbitrary (theta, pose)
      data cannot be learned this way and is refused with DecompositionError; it is what
      `partial_fit` is for.
    - `partial_fit(X, Y)`: concurrent learning, Alg. 16, on arbitrary configurations, refining
      initialized parts (every inner learner needs `partial_fit`). It starts from the fitted
      parts of a previous fit, or, on an unfitted composite, from inner estimators that are
      already fitted (passed as objects). The residue of a step is computed before any part
      changes; part j is taught its current output moved by its share of the way to the value
      that would make the product exact with the other parts as they are.

    Parameters
    ----------
    inner : str, estimator, or a sequence of them (one per part), default "kbm-llms"
        The part learners: specs for `learners.create` (e.g. "psom", "kbm-llms:alpha=0.6") or
        constructed estimators with fit/predict (cloned on fit). A single one serves every part.
    split : int or None, default None
        Joints of the first part of a two-part decomposition, 1 ... n_dof - 1. With split and
        parts both None: n_dof // 2.
    parts : int, sequence of int, or None, default None
        Recursive decomposition (Alg. 13): the number of parts n, with chains of length
        l = ceil(n_dof / n) from the base (12 joints, parts=3: three 4-joint chains), or the
        part lengths explicitly, e.g. (4, 4, 4).
    nu : float in (0, 1) or sequence of shares, default 0.5
        Learn ratio of concurrent learning (section 5.4.2): with two parts n_1 absorbs nu of
        the residue and n_2 1 - nu. With more parts a float is applied recursively like Alg. 13
        (shares nu, (1 - nu) nu, ..., (1 - nu)^(m-1)); a sequence gives the m shares (each in
        (0, 1), summing to 1).
    adapt : {"both", "first", "second"} or sequence of part indices, default "both"
        Which parts learn in `partial_fit`: every part, only n_1, only n_2 (section 5.4.2,
        "Deformations learnable with only one function"), or the listed 0-based parts. The
        shares of the learning parts are rescaled to sum to 1 (a single learning part absorbs
        the whole residue).
    batch_size : int, default 1
        Samples per concurrent step of `partial_fit`: the residues of a step are computed before
        either part changes. 1 is Alg. 16; larger batches are faster and learn each part's
        batch by its own partial_fit.
    pose_tol : float, default 1e-6
        Largest deviation from a rigid transform accepted in the poses Y (see `rigid_error`).
    init : None or "robot:<name>", default None
        The model concurrent learning starts from when `partial_fit` meets an unfitted
        composite (an online learner refining a body schema learned before a deformation):
        independent learning (Alg. 14/15) on that robot, a named robot or an MJCF path. The
        exploration is the lattice of the part learners when they have one (`nodes_per_dim`
        nodes over [-span, span] per joint, the PSOM's regular sampling), else 2 * 3**l random
        configurations of Theta(45 deg) per part of l joints (seed 0). `initial_estimator`
        returns this start. None: `partial_fit` needs a fitted composite or fitted inners.
    init_inner : None, str or estimator, default None
        Learners the start of `init` is fitted with, when they differ from `inner`: e.g.
        "kbm-llms" (exact partial kinematics) for inner="kbm-delta:learning_rate=1.0". Each
        inner part is then created with `init` = the fitted start part (inner learners need an
        `init` parameter, as kbm-delta's) and learns the exploration once from it, which leaves
        an exact start unchanged. None: the inner learners fit the exploration themselves.

    Attributes
    ----------
    parts_ : list of estimators
        The fitted part learners, from the base.
    lengths_ : tuple of int
        Joints per part.
    reference_ : (n_dof,) array
        Reference configuration theta~ of independent learning (NaN after concurrent learning
        from given fitted inners, which has none).
    n_features_in_ : int
    n_params_ : int
        Sum of the parts' parameter counts.
    n_samples_seen_ : int
        Samples learned by `partial_fit`.
    """

    _parameter_constraints: dict = {
        "inner": [str, HasMethods(["fit", "predict"]), tuple, list],
        "split": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "parts": [Interval(numbers.Integral, 2, None, closed="left"), tuple, list, None],
        "nu": [Interval(numbers.Real, 0, 1, closed="neither"), tuple, list],
        "adapt": [StrOptions({"both", "first", "second"}), tuple, list],
        "batch_size": [Interval(numbers.Integral, 1, None, closed="left")],
        "pose_tol": [Interval(numbers.Real, 0, None, closed="left")],
        "init": [None, str],
        "init_inner": [None, str, HasMethods(["fit", "predict"])],
    }

    # the harness refuses it on a protocol whose targets are not end-effector poses
    bodyschema_targets = "poses"

    def __init__(self, inner="kbm-llms", split=None, parts=None, nu=0.5, adapt="both",
                 batch_size=1, pose_tol=POSE_TOL, init=None, init_inner=None):
        self.inner = inner
        self.split = split
        self.parts = parts
        self.nu = nu
        self.adapt = adapt
        self.batch_size = batch_size
        self.pose_tol = pose_tol
        self.init = init
        self.init_inner = init_inner

    # -- setup ----------------------------------------------------------------------------------

    def _inner_list(self, n_parts: int) -> list:
        inner = self.inner
        if isinstance(inner, (tuple, list)):
            if len(inner) != n_parts:
                raise DecompositionError(f"inner must give one learner per part ({n_parts}) or "
                                         f"one for all, got {len(inner)}: {inner!r}")
            return list(inner)
        return [inner] * n_parts

    def _new_parts(self, n_parts: int) -> list:
        out = []
        for spec in self._inner_list(n_parts):
            if isinstance(spec, str):
                out.append(create(spec))
            elif hasattr(spec, "fit") and hasattr(spec, "predict"):
                out.append(clone(spec) if hasattr(spec, "get_params") else copy.deepcopy(spec))
            else:
                raise DecompositionError(f"inner must be learner specs or estimators with fit "
                                         f"and predict, got {spec!r}")
        return out

    def _setup(self, X):
        """Validated X and the part layout for a first fit."""
        self._validate_params()
        X = validate_data(self, X, reset=True, dtype=np.float64, ensure_min_samples=1)
        self.lengths_ = part_lengths(X.shape[1], self.split, self.parts)
        self._slices = _slices(self.lengths_)
        self._inner_list(len(self.lengths_))
        return X

    def _poses(self, Y, n: int, name: str = "Y") -> np.ndarray:
        T = as_poses(Y, name, self.pose_tol)
        if len(T) != n:
            raise DecompositionError(f"{name} must have one pose per row of X ({n}), got {len(T)}")
        return T

    # -- independent learning (Alg. 13-15) ------------------------------------------------------

    def fit_explored(self, X_sets, Y_sets, reference, reference_pose=None, via_model=False):
        """Independent learning (Alg. 14, 15, recursively Alg. 13) from constrained sets.

        X_sets : sequence of (n_j, n_dof) arrays, one per part: full configurations in which only
            the joints of part j vary and every other joint stands at the reference (with
            via_model, the joints of parts before j may vary too).
        Y_sets : sequence of the observed poses, (n_j, 4, 4) or (n_j, 12).
        reference : (n_dof,) the reference configuration theta~.
        reference_pose : (4, 4) observed k(theta~), or None: a row of the sets standing at the
            reference, else n_1's prediction there (n_1(xi~) = k(xi~, mu~) by Eq. 5.3).
        via_model : bool
            The variant of Alg. 15 for arbitrary xi_i: part j >= 2 learns
            (n_1(theta_1) ... n_(j-1)(theta_(j-1)))^-1 . X_i from the parts fitted before it,
            instead of k(theta~)^-1 . X_i (Eq. after 5.14; adds n_1's error to the data).

        `independent_exploration` returns these fields in this order: `fit_explored(*data)`.
        """
        X_sets, Y_sets = list(X_sets), list(Y_sets)
        if not X_sets:
            raise DecompositionError("X_sets must hold one training set per part, got none")
        X0 = self._setup(np.vstack([np.asarray(x, float) for x in X_sets]))
        d, m = X0.shape[1], len(self.lengths_)
        if len(X_sets) != m or len(Y_sets) != m:
            raise DecompositionError(f"the {m} parts {self.lengths_} need {m} training sets, got "
                                     f"{len(X_sets)} X_sets and {len(Y_sets)} Y_sets")
        ref = np.asarray(reference, float).ravel()
        if ref.shape != (d,) or not np.isfinite(ref).all():
            raise DecompositionError(f"reference must be {d} finite joint angles, got {reference!r}")
        Xs, Ts = [], []
        for j, (Xj, Yj) in enumerate(zip(X_sets, Y_sets)):
            Xj = validate_data(self, Xj, reset=False, dtype=np.float64)
            Tj = self._poses(Yj, len(Xj), f"Y_sets[{j}]")
            fixed = np.ones(d, bool)
            fixed[self._slices[j]] = False
            if via_model:
                fixed[: self._slices[j].start] = False
            off = np.abs(Xj[:, fixed] - ref[fixed])
            if off.size and off.max() > REFERENCE_TOL:
                joints = np.flatnonzero(fixed)[np.unique(np.nonzero(off > REFERENCE_TOL)[1])] + 1
                raise DecompositionError(
                    f"X_sets[{j}] must keep every joint outside part {j + 1} "
                    f"(joints {self._slices[j].start + 1}-{self._slices[j].stop}) at the reference"
                    f"{' (parts before it may vary with via_model)' if via_model else ''}; joints "
                    f"{joints.tolist()} deviate by up to {off.max():.3g} rad")
            Xs.append(Xj)
            Ts.append(Tj)
        if reference_pose is None:
            reference_pose = self._pose_at(ref, Xs, Ts)
        else:
            reference_pose = as_poses(np.asarray(reference_pose, float)[None], "reference_pose",
                                      self.pose_tol)[0]
        self._fit_sets(Xs, Ts, ref, reference_pose, via_model)
        return self

    @staticmethod
    def _pose_at(ref, Xs, Ts):
        for Xj, Tj in zip(Xs, Ts):
            hit = np.flatnonzero(np.abs(Xj - ref).max(axis=1) <= REFERENCE_TOL)
            if len(hit):
                return Tj[hit[0]]
        return None

    def _fit_sets(self, Xs, Ts, ref, ref_pose, via_model):
        parts = self._new_parts(len(self.lengths_))
        for j, (part, sl) in enumerate(zip(parts, self._slices)):
            if j == 0:
                target = Ts[0]
            elif via_model:
                A = self._chain(parts[:j], Xs[j])
                target = np.linalg.solve(A, Ts[j])
            else:
                if ref_pose is None:  # k(theta~) = n_1(xi~) by construction of k_1 (Eq. 5.3)
                    ref_pose = self._chain(parts[:1], ref[None, self._slices[0]])[0]
                    ref_pose[:3, :3] = orthonormalize(ref_pose[None, :3, :3])[0]
                target = _rigid_inverse(ref_pose[None]) @ Ts[j]
            part.fit(Xs[j][:, sl], pose_targets(target))
        self.parts_ = parts
        self.reference_ = ref
        self.n_samples_seen_ = 0
        return self

    def fit(self, X, Y):
        """Independent learning from the constrained sets of an exploration, in one array.

        X : (n_samples, n_dof); Y : (n_samples, 4, 4) or (n_samples, 12) poses.
        The reference theta~ is taken per part as its most frequent joint values; every row must
        keep all joints outside one part at the reference (the sets of
        `independent_exploration`, concatenated in any order). Otherwise DecompositionError:
        arbitrary data is learned concurrently by `partial_fit` from an initialized model.
        """
        X = self._setup(X)
        T = self._poses(Y, len(X))
        modes = [_mode_row(X[:, sl]) for sl in self._slices]
        lone = [j + 1 for j, (_, count) in enumerate(modes) if count < 2]
        if lone:
            raise DecompositionError(
                f"fit(X, Y) learns independently (Alg. 14/15) and needs X to consist of "
                f"constrained sets, in which the joints outside one part stand at a common "
                f"reference; the joints of part(s) {lone} never take the same values twice in "
                f"the {len(X)} rows, so there is no reference. Use independent_exploration + "
                f"fit_explored, or partial_fit (Alg. 16) on a fitted model for arbitrary "
                f"configurations")
        ref = np.concatenate([row for row, _ in modes])
        at_ref = np.stack([np.abs(X[:, sl] - ref[sl]).max(axis=1) <= REFERENCE_TOL
                           for sl in self._slices], axis=1)
        m = len(self._slices)
        member = np.stack([np.delete(at_ref, j, axis=1).all(axis=1) for j in range(m)], axis=1)
        orphans = int((~member.any(axis=1)).sum())
        if orphans:
            raise DecompositionError(
                f"fit(X, Y) learns independently (Alg. 14/15) and needs X to consist of "
                f"constrained sets: in each row only one part's joints {self.lengths_} may leave "
                f"the reference (found as the most frequent values, {np.round(ref, 4).tolist()}), "
                f"but {orphans} of {len(X)} rows move joints of several parts. Use "
                f"independent_exploration + fit_explored, or partial_fit (Alg. 16) on a fitted "
                f"model for arbitrary configurations")
        for j in range(m):
            moving = member[:, j] & ~at_ref[:, j]
            if moving.sum() < 1:
                raise DecompositionError(f"fit(X, Y): no row moves the joints of part {j + 1} "
                                         f"alone; every part needs its constrained set")
        # The reference itself lies in every constrained set (on a lattice with a node at the
        # reference, Alg. 14 and 15 both visit it): each set learns it once.
        full = at_ref.all(axis=1)
        keep = ~full
        keep[np.flatnonzero(full)[:1]] = True
        Xs = [X[member[:, j] & keep] for j in range(m)]
        Ts = [T[member[:, j] & keep] for j in range(m)]
        return self._fit_sets(Xs, Ts, ref, self._pose_at(ref, Xs, Ts), False)

    # -- concurrent learning (Alg. 16) ----------------------------------------------------------

    def _shares(self, m: int) -> np.ndarray:
        nu = self.nu
        if isinstance(nu, (tuple, list)):
            s = np.asarray(nu, float)
            if s.shape != (m,) or not np.all((s > 0) & (s < 1)) or abs(s.sum() - 1) > 1e-9:
                raise DecompositionError(f"nu as a sequence must give {m} shares in (0, 1) "
                                         f"summing to 1, got {nu!r}")
        else:
            nu = float(nu)
            s = np.array([nu * (1 - nu) ** j for j in range(m - 1)] + [(1 - nu) ** (m - 1)])
        adapt = self.adapt
        if isinstance(adapt, str):
            learn = {"both": range(m), "first": [0], "second": [1]}[adapt]
        else:
            learn = list(adapt)
            if not learn or any(not isinstance(j, numbers.Integral) or not 0 <= j < m
                                for j in learn):
                raise DecompositionError(f"adapt as a sequence must list part indices in "
                                         f"0 ... {m - 1}, got {adapt!r}")
        mask = np.zeros(m, bool)
        mask[list(learn)] = True
        s = np.where(mask, s, 0.0)
        return s / s.sum()

    def partial_fit(self, X, Y):
        """Concurrent learning (Alg. 16) on arbitrary configurations; refines initialized parts.

        X : (n_samples, n_dof); Y : (n_samples, 4, 4) or (n_samples, 12) poses, processed in
        order, `batch_size` samples per step. For each step and learning part j, with L the
        product of the parts before j and R of those after (all predicted before any change):
        the target X_j = L^-1 . Y . R^-1 (Eqs. 5.13, 5.14), and part j learns
        n_j - s_j (n_j - X_j), s_j its share of the residue (`nu`, `adapt`).
        """
        first = not hasattr(self, "parts_")
        if first:
            X = self._setup(X)
            if self.init is not None:
                start = self.initial_estimator(X.shape[1])
                parts, reference = start.parts_, start.reference_
            else:
                given = self._inner_list(len(self.lengths_))
                if not all(not isinstance(p, str) and _is_fitted(p) for p in given):
                    raise DecompositionError(
                        "partial_fit (concurrent learning, Alg. 16) refines initialized parts: "
                        "fit the composite first (fit_explored, fit, fit_independent), pass "
                        "fitted estimators as inner, or give init='robot:<name>'")
                parts = [copy.deepcopy(p) for p in given]
                reference = np.full(X.shape[1], np.nan)
        else:
            self._validate_params()
            X = check_X(self, X)
            parts = self.parts_
        shares = self._shares(len(parts))
        learning = [j for j, s in enumerate(shares) if s > 0]
        bad = [j for j in learning if not hasattr(parts[j], "partial_fit")]
        if bad:
            names = ", ".join(f"part {j + 1} ({type(parts[j]).__name__})" for j in bad)
            raise DecompositionError(f"inner={self.inner!r}: concurrent learning (partial_fit, "
                                     f"adapt={self.adapt!r}) needs inner learners with "
                                     f"partial_fit; {names} has none (e.g. use kbm-delta or psom)")
        T = self._poses(Y, len(X))
        if first:
            self.parts_ = parts
            self.reference_ = reference
            self.n_samples_seen_ = 0
        b = int(self.batch_size)
        for start in range(0, len(X), b):
            Xb, Tb = X[start:start + b], T[start:start + b]
            A = [_affine(p.predict(Xb[:, sl])) for p, sl in zip(parts, self._slices)]
            for j in learning:
                L = _product(A[:j], len(Xb))
                R = _product(A[j + 1:], len(Xb))
                target_j = np.linalg.solve(L, Tb) @ np.linalg.inv(R)
                new = A[j] - shares[j] * (A[j] - target_j)
                parts[j].partial_fit(Xb[:, self._slices[j]], pose_targets(new))
        self.n_samples_seen_ += len(X)
        return self

    # -- the start of concurrent learning (init) ------------------------------------------------

    def _init_robot(self):
        init = self.init
        if not init.startswith("robot:") or not init.removeprefix("robot:"):
            raise DecompositionError(f"init must be None or 'robot:<name>' (a named robot or an "
                                     f"MJCF path), got {init!r}")
        import robots  # only for init: the composite itself needs no robot

        try:
            return robots.load(init.removeprefix("robot:"))
        except (robots.RobotError, OSError, ValueError) as exc:
            raise DecompositionError(f"init={init!r}: {exc}") from None

    @staticmethod
    def _lattice_of(parts):
        """(nodes per joint, span) when every part is a lattice learner with the same lattice."""
        found = set()
        for p in parts:
            params = p.get_params(deep=False) if hasattr(p, "get_params") else {}
            if "nodes_per_dim" not in params or "span" not in params or params.get("lattice") is not None:
                return None
            found.add((int(params["nodes_per_dim"]), float(params["span"])))
        return found.pop() if len(found) == 1 else None

    def initial_estimator(self, n_features=None):
        """The fitted composite that concurrent learning starts from (`init`): a new
        Decomposition learned independently on the init robot. n_features, if given, must be
        that robot's number of joints."""
        if self.init is None:
            raise DecompositionError("initial_estimator needs init='robot:<name>' (the body the "
                                     "parts are learned on before concurrent learning)")
        key = (self.init, repr(self.init_inner), repr(self.inner), self.split, repr(self.parts))
        cached = getattr(self, "_start", None)
        if cached is None or cached[0] != key:
            cached = (key, self._fit_start())
            self._start = cached
        start = cached[1]
        if n_features is not None and int(n_features) != start.n_features_in_:
            raise DecompositionError(f"init={self.init!r} has {start.n_features_in_} joints, but X "
                                     f"has {int(n_features)} features")
        return copy.deepcopy(start)

    def _fit_start(self):
        robot = self._init_robot()
        bare = dict(init=None, init_inner=None)
        lengths = part_lengths(robot.n_dof, self.split, self.parts)
        fitting = self.inner if self.init_inner is None else self.init_inner
        lattice = self._lattice_of(clone(self).set_params(inner=fitting)._new_parts(len(lengths)))
        grid, delta = (lattice if lattice is not None else (None, math.pi / 4))
        data = independent_exploration(robot, self.split, None, 0, delta, parts=self.parts,
                                       grid=grid)
        if self.init_inner is None:
            return clone(self).set_params(**bare).fit_explored(*data)
        starter = clone(self).set_params(inner=self.init_inner, **bare).fit_explored(*data)
        seeded = []
        for part, begun in zip(self._new_parts(len(lengths)), starter.parts_):
            if "init" not in (part.get_params(deep=False) if hasattr(part, "get_params") else {}):
                raise DecompositionError(
                    f"init_inner={self.init_inner!r} seeds inner learners through their init "
                    f"parameter; {type(part).__name__} has none (e.g. use kbm-delta as inner)")
            seeded.append(part.set_params(init=getattr(begun, "control_points_", begun)))
        return clone(self).set_params(inner=tuple(seeded), **bare).fit_explored(*data)

    # -- prediction -----------------------------------------------------------------------------

    def _check_X(self, X):
        check_is_fitted(self, "parts_")
        return check_X(self, X)

    def _chain(self, parts, X):
        """Product of the parts' affine predictions over the leading joints X, (n, 4, 4)."""
        A = [_affine(p.predict(X[:, sl])) for p, sl in zip(parts, self._slices)]
        return _product(A, len(X))

    def predict(self, X):
        """End-effector positions (n_samples, 3): the translation of n_1 . ... . n_m (Eq. 5.6)."""
        X = self._check_X(X)
        v = None
        for part, sl in zip(self.parts_[::-1], self._slices[::-1]):
            M = np.asarray(part.predict(X[:, sl]), float).reshape(-1, 3, 4)
            v = M[:, :, 3].copy() if v is None else np.einsum("nij,nj->ni", M[:, :, :3], v) + M[:, :, 3]
        return v

    def predict_pose(self, X):
        """End-effector poses (n_samples, 4, 4); the rotation of the product is re-orthonormalized
        by SVD as in `KBMBase.predict_pose`."""
        T = self._chain(self.parts_, self._check_X(X))
        T[:, :3, :3] = orthonormalize(T[:, :3, :3])
        return T

    def predict_parts(self, X) -> list[np.ndarray]:
        """Each part's prediction as (n_samples, 4, 4) affine matrices (rotation blocks as
        predicted, not re-orthonormalized)."""
        X = self._check_X(X)
        return [_affine(p.predict(X[:, sl])) for p, sl in zip(self.parts_, self._slices)]

    def jacobian(self, X):
        """d position / d theta, (n_samples, 3, n_dof), by Eq. 5.10: the derivative of part j
        between the products of the parts before and after it. Analytic for parts with a
        `jacobian` of their 12 outputs (KBM), central difference quotients otherwise."""
        X = self._check_X(X)
        n = len(X)
        A = [_affine(p.predict(X[:, sl])) for p, sl in zip(self.parts_, self._slices)]
        out = np.empty((n, 3, X.shape[1]))
        for j, (part, sl) in enumerate(zip(self.parts_, self._slices)):
            L = _product(A[:j], n)[:, :3, :]
            r = _product(A[j + 1:], n)[:, :, 3]
            Xj = X[:, sl]
            if hasattr(part, "jacobian"):
                dY = np.asarray(part.jacobian(Xj), float)                       # (n, 12, l)
            else:
                dY = np.empty((n, 12, Xj.shape[1]))
                for i in range(Xj.shape[1]):
                    e = np.zeros(Xj.shape[1])
                    e[i] = FD_STEP
                    dY[:, :, i] = (np.asarray(part.predict(Xj + e))
                                   - np.asarray(part.predict(Xj - e))) / (2 * FD_STEP)
            dA = np.zeros((n, Xj.shape[1], 4, 4))
            dA[:, :, :3, :] = np.moveaxis(dY, 2, 1).reshape(n, -1, 3, 4)
            out[:, :, sl] = np.einsum("nab,nlbc,nc->nal", L, dA, r)
        return out

    @property
    def n_params_(self) -> int:
        check_is_fitted(self, "parts_")
        return sum(_count_params(p) for p in self.parts_)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = False  # the targets are poses, never one output
        return tags


# scikit-learn's conformance checks that feed arbitrary targets: a decomposition learns rigid
# end-effector poses only and refuses anything else by name (tests/test_decomposition.py covers
# validation, shapes, cloning and pickling on valid poses). Every other check must pass.
_POSES = "feeds targets that are not end-effector poses (rigid transforms), refused by name"
_NOT_APPLICABLE = {name: _POSES for name in (
    "check_fit_score_takes_y", "check_estimators_overwrite_params",
    "check_dont_overwrite_parameters", "check_estimators_fit_returns_self",
    "check_readonly_memmap_input", "check_n_features_in_after_fitting",
    "check_positive_only_tag_during_fit", "check_estimators_dtypes", "check_dtype_object",
    "check_pipeline_consistency", "check_estimators_nan_inf", "check_estimators_pickle",
    "check_f_contiguous_array_estimator", "check_regressors_train",
    "check_regressor_data_not_an_array", "check_regressor_multioutput",
    "check_regressors_no_decision_function", "check_regressors_int",
    "check_methods_sample_order_invariance", "check_methods_subset_invariance",
    "check_fit2d_1sample", "check_dict_unchanged", "check_fit_idempotent",
    "check_fit_check_is_fitted", "check_n_features_in", "check_fit2d_predict1d")}
_NOT_APPLICABLE["check_estimators_partial_fit_n_features"] = (
    "partial_fit (Alg. 16) refines initialized parts and refuses an unfitted composite")


def expected_failed_checks(estimator=None) -> dict[str, str]:
    """{check name: reason} for `sklearn.utils.estimator_checks.check_estimator(...,
    expected_failed_checks=...)` and `parametrize_with_checks`."""
    return dict(_NOT_APPLICABLE)


def _product(A: list, n: int) -> np.ndarray:
    out = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    for M in A:
        out = out @ M
    return out


def _mode_row(B: np.ndarray) -> np.ndarray:
    rows, counts = np.unique(B, axis=0, return_counts=True)
    return rows[counts.argmax()], int(counts.max())


# -- exploration (Alg. 14, 15) ------------------------------------------------------------------

class Exploration(NamedTuple):
    """Constrained training sets of independent learning, in `Decomposition.fit_explored`'s
    argument order."""

    X_sets: tuple          # per part, (n_j, n_dof) configurations
    Y_sets: tuple          # per part, (n_j, 4, 4) observed poses
    reference: np.ndarray  # (n_dof,) theta~
    reference_pose: np.ndarray  # (4, 4) k(theta~), observed once (Alg. 15, line 1)
    via_model: bool


def _lattice(k: int, delta: float, n_dof: int) -> np.ndarray:
    """The k**n_dof points of linspace(-delta, delta, k) per joint, first joint fastest."""
    g = np.linspace(-delta, delta, k)
    idx = np.indices((k,) * n_dof).reshape(n_dof, -1)[::-1].T
    return g[idx]


def independent_exploration(robot, split=None, n_samples=None, rng=None, delta=math.pi / 4,
                            reference=None, *, parts=None, grid=None, via_model=False
                            ) -> Exploration:
    """Training sets for independent learning: in set j the joints of part j move and all other
    joints stand at the reference theta~ (Alg. 14: xi varies at mu~; Alg. 15: mu varies at xi~).

    robot : a `robots.Robot` (its `fk_pose`) or a callable fk_pose(Q) -> (n, 4, 4); for a
        callable give `reference` (its length is the number of joints) or `parts` as lengths.
    split, parts : the layout, as for `Decomposition` (default: two halves).
    n_samples : int, samples per part, drawn uniformly from [-delta, delta] per moving joint
        (Theta_intra(delta), Eq. 6.2). Default 2 * 3**l for a part of l joints (twice the
        control points of its KBM).
    rng : numpy Generator, int seed or None.
    delta : float, rad.
    reference : (n_dof,) theta~, default the zero configuration (the centre of Theta(delta)).
    grid : int k or None: instead of random samples, the k**l lattice points of
        linspace(-delta, delta, k) per moving joint (the PSOM's regular sampling, section 6.3.1).
    via_model : bool: the variant of Alg. 15 in which the joints of the parts before j move
        too (random in [-delta, delta]); `fit_explored` then learns through n_1(xi_i)^-1.

    Returns an `Exploration` (X_sets, Y_sets, reference, reference_pose, via_model).
    """
    if hasattr(robot, "fk_pose"):
        fk_pose, d, name = robot.fk_pose, int(robot.n_dof), f"robot {getattr(robot, 'name', '')!r}"
    elif callable(robot):
        fk_pose, name = robot, "fk_pose"
        if reference is not None:
            d = np.asarray(reference).size
        elif parts is not None and not isinstance(parts, numbers.Integral):
            d = int(sum(parts))
        else:
            raise DecompositionError("robot given as a callable fk_pose: give reference (its "
                                     "length is the number of joints) or parts as lengths")
    else:
        raise DecompositionError(f"robot must be a robots.Robot or a callable fk_pose, got "
                                 f"{robot!r}")
    if isinstance(split, numbers.Integral) and not isinstance(split, bool) and split >= d:
        raise DecompositionError(f"split={split} needs a chain of at least {split + 1} joints "
                                 f"(split must be in 1 ... n_dof - 1); {name} has {d}")
    lengths = part_lengths(d, split, parts)
    rng = np.random.default_rng(rng)
    ref = np.zeros(d) if reference is None else np.asarray(reference, float).ravel()
    if ref.shape != (d,) or not np.isfinite(ref).all():
        raise DecompositionError(f"reference must be {d} finite joint angles, got {reference!r}")
    if grid is not None and n_samples is not None:
        raise DecompositionError(f"give n_samples or grid, not both; got n_samples={n_samples!r}, "
                                 f"grid={grid!r}")
    if grid is not None and (not isinstance(grid, numbers.Integral) or grid < 2):
        raise DecompositionError(f"grid must be an integer >= 2 (lattice nodes per joint), "
                                 f"got {grid!r}")
    if n_samples is not None and (not isinstance(n_samples, numbers.Integral) or n_samples < 1):
        raise DecompositionError(f"n_samples must be a positive integer (samples per part), "
                                 f"got {n_samples!r}")
    Xs, Ys = [], []
    for j, sl in enumerate(_slices(lengths)):
        l = sl.stop - sl.start
        if grid is not None:
            block = _lattice(int(grid), delta, l)
        else:
            block = rng.uniform(-delta, delta, (int(n_samples or 2 * 3**l), l))
        Q = np.tile(ref, (len(block), 1))
        Q[:, sl] = block
        if via_model and j > 0:
            Q[:, : sl.start] = rng.uniform(-delta, delta, (len(block), sl.start))
        Xs.append(Q)
        Ys.append(np.asarray(fk_pose(Q), float))
    ref_pose = np.asarray(fk_pose(ref[None]), float)[0]
    return Exploration(tuple(Xs), tuple(Ys), ref, ref_pose, bool(via_model))


def fit_independent(robot, inner="kbm-llms", split=None, n_samples=None, random_state=0, *,
                    parts=None, delta=math.pi / 4, reference=None, grid=None, via_model=False,
                    **params) -> Decomposition:
    """Explore a robot as independent learning prescribes and return the fitted composite.

    robot : a `robots.Robot` (named, e.g. `robots.load("dh8")`, or a user's MJCF), or a
        callable fk_pose (see `independent_exploration`).
    inner, split, parts, **params : as for `Decomposition` (params: nu, adapt, ...).
    n_samples : samples per part (default 2 * 3**l); random_state seeds the exploration;
    delta, reference, grid, via_model : as for `independent_exploration`.
    """
    data = independent_exploration(robot, split, n_samples, random_state, delta, reference,
                                   parts=parts, grid=grid, via_model=via_model)
    est = Decomposition(inner=inner, split=split, parts=parts, **params)
    return est.fit_explored(*data)
