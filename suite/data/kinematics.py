"""Forward kinematics from noisy encoders (thesis section 6.1): joint angles in, end-effector
positions out, errors in mm.

Parameters read from a cell: robot (with tool_mm / joint_offsets_deg: the true body; ee and
meshes: how its model is read, its end point and its asset files, `suite.data.reads_robot`),
delta_deg (the training box Θ_intra(δ), Eq. 6.2), noise_deg (σ of the encoder noise, Eq. 6.4), n_train
(batch) or n_total (a stream), n_test and splits (intra, extra of Eq. 6.5, grid: a regular
n_grid^d grid over the box; "extra45" and the like: Θ_extra(45°), a box fixed whatever δ, so that
one test set serves every δ of a sweep), and optionally coordinate (learn one coordinate only, 0 = x) and
start_robot (the body an online learner starts from).

Random streams: the training set depends on (robot, δ, σ, m), the stream on (robot, tool, δ, σ,
n_total), each test set on (robot, δ, split, n_test) and the repetition (a fixed-box split on (robot, its
box, split, n_test): the same points for every δ): every learner, and every m and σ of a
repetition, is measured on the same test points.
"""
from __future__ import annotations

import math
import re

import numpy as np

from ..metrics import euclidean_errors
from ..sampling import SAMPLERS, grid, joint_noise, sample_intra
from . import Data, TestSet, measures, reads, reads_robot, robot, robot_of, robot_options

QUANTITY, UNIT = "position error", "mm"


def errors_mm(pred, truth):
    """Per-sample Euclidean position error in mm of predictions in m."""
    return euclidean_errors(pred, truth, 1000.0)


# the fill words of `noise_fills`
FILL_WORDS = ("measured-noise", "measured-noise-max", "measured-noise-per-coordinate",
              "joint-range", "cell-robot")


def noise_fills(coord_noise_m: float, per_coordinate_m=None, body=None, nominal=None) -> dict:
    """The fill words (`learners.fill`) a kinematics cell measures: 'measured-noise' is the mean
    per-coordinate error that the joint noise causes in this cell's training data, in m, pooled
    over the coordinates (what an experimenter measures in simulation; Fig. 6.7b's e_max),
    'measured-noise-max' the largest coordinate's, 'measured-noise-per-coordinate' each
    coordinate's on its own, a tuple (n_outputs,) (`per_coordinate_m`; the pooled value if not
    given), 'joint-range' the range of each joint of the cell's robot `body` (rad), 'cell-robot'
    the cell's robot parameter `nominal` (a name or MJCF path: the arm without its tool and
    offsets, the model a calibration starts from)."""
    per = tuple(float(x) for x in np.atleast_1d(
        coord_noise_m if per_coordinate_m is None else per_coordinate_m))
    out = {"measured-noise": coord_noise_m, "measured-noise-max": max(per),
           "measured-noise-per-coordinate": per}
    if body is not None:
        out["joint-range"] = body.joint_ranges[:, 1] - body.joint_ranges[:, 0]
    if nominal is not None:
        out["cell-robot"] = str(nominal)
    return out


# the optional parameters of a true body (robot_of) and of the test sets (`_tests`)
BODY = ("tool_mm", "joint_offsets_deg")
FIXED_EXTRA = re.compile(r"extra(\d+(?:\.\d+)?)$")


def _tests(cell, body, coordinate):
    p = cell.p
    delta = math.radians(p["delta_deg"])
    tests = {}
    for split in p["splits"]:
        fixed = FIXED_EXTRA.match(split)
        if split == "grid":
            Qt = grid(int(p["n_grid"]), body.n_dof, delta)
        elif fixed:
            box = float(fixed.group(1))
            trng = cell.rng("test-fixed", p["robot"], box, split, p["n_test"])
            Qt = SAMPLERS["extra"](trng, int(p["n_test"]), body.n_dof, math.radians(box))
        else:
            trng = cell.rng("test", p["robot"], p["delta_deg"], split, p["n_test"])
            Qt = SAMPLERS[split](trng, int(p["n_test"]), body.n_dof, delta)
        Yt = body.fk(Qt)
        tests[split] = TestSet(Qt, Yt if coordinate is None else Yt[:, coordinate])
    return tests


def _range_mm(truth: np.ndarray) -> float:
    span = truth.max(axis=0) - truth.min(axis=0)
    return float(abs(span) * 1000.0) if np.ndim(span) == 0 else float(np.linalg.norm(span) * 1000.0)


def _observed(rng, body, Q, sigma, coordinate):
    Y_true = body.fk(Q)
    Y = body.fk(Q + joint_noise(rng, Q.shape, sigma))
    if coordinate is not None:
        Y_true, Y = Y_true[:, coordinate], Y[:, coordinate]
    diff = Y - Y_true
    v_mm = float(np.mean(np.abs(diff) if diff.ndim == 1 else np.linalg.norm(diff, axis=1)) * 1000.0)
    return Y, v_mm, float(np.mean(np.abs(diff))), np.abs(diff).reshape(len(diff), -1).mean(axis=0)


def _data(cell, Q, Y, v_mm, coord_noise_m, per_coord_m, body, coordinate, **extra) -> Data:
    tests = _tests(cell, body, coordinate)
    return Data(Q, Y, tests, QUANTITY, UNIT, errors_mm, noise=v_mm,
                range=_range_mm(next(iter(tests.values())).truth),
                columns={"coord_noise_mm": coord_noise_m * 1000.0, "n_dof": body.n_dof},
                fills=noise_fills(coord_noise_m, per_coord_m, body, cell.p["robot"]), **extra)


@reads_robot()
@measures(*FILL_WORDS)
@reads(*BODY, "coordinate", "n_grid")
def positions(cell) -> Data:
    """A batch of n_train noisy samples of Θ_intra(δ): Q uniform, Y = f(Q + e) (one coordinate
    of it with `coordinate`); noise-free tests of each split."""
    p = cell.p
    body = robot_of(p)
    coordinate = p.get("coordinate")
    n_train = int(p["n_train"])
    rng = cell.rng("train", p["robot"], p["delta_deg"], p["noise_deg"], n_train)
    Q = sample_intra(rng, n_train, body.n_dof, math.radians(p["delta_deg"]))
    Y, *noise = _observed(rng, body, Q, math.radians(p["noise_deg"]), coordinate)
    return _data(cell, Q, Y, *noise, body, coordinate)


@reads_robot()
@measures(*FILL_WORDS)
@reads(*BODY, "n_grid", "start_robot")
def position_stream(cell) -> Data:
    """A stream of n_total noisy samples of Θ_intra(δ) from the true body (Fig. 6.8); the start
    predictor is the forward kinematics of `start_robot` (the body the learner's init models)."""
    p = cell.p
    body = robot_of(p)
    n_total = int(p["n_total"])
    rng = cell.rng("stream", p["robot"], p.get("tool_mm"), p["delta_deg"], p["noise_deg"], n_total)
    Q = sample_intra(rng, n_total, body.n_dof, math.radians(p["delta_deg"]))
    Y, *noise = _observed(rng, body, Q, math.radians(p["noise_deg"]), None)
    start = robot(p["start_robot"], **robot_options(p, p["start_robot"])).fk \
        if p.get("start_robot") else None
    return _data(cell, Q, Y, *noise, body, None, start=start)


DOMINANCE = (0.5, 0.6, 0.7, 0.8, 0.9)  # posterior-weight thresholds of `mixture_surface`


@reads_robot()
@measures(*FILL_WORDS)
@reads(*BODY, "coordinate", "n_grid")
def mixture_surface(cell) -> Data:
    """Fig. 2.16: `positions` of one coordinate of a 2-DoF robot, with the measurements a
    Gaussian mixture is judged by: frac_dominated, the share of the grid where one component's
    posterior weight exceeds 0.9 (there the prediction is that component's linear model), the
    same share for the thresholds 0.5 ... 0.9 (frac_dominated_50 ... frac_dominated_90: the
    thesis names none), and the mixture's means, covariances and weights for the figure."""
    data = positions(cell)
    if data.columns["n_dof"] != 2:
        raise ValueError(f"mixture_surface needs a 2-DoF robot, got {cell.p['robot']!r} with "
                         f"{data.columns['n_dof']}")
    Qg = data.tests["grid"].X

    def measure(model) -> dict:
        if not hasattr(model, "responsibilities"):
            return {"frac_dominated": math.nan,
                    **{f"frac_dominated_{round(100 * t)}": math.nan for t in DOMINANCE}}
        top = np.asarray(model.responsibilities(Qg)).max(axis=1)
        return {"frac_dominated": float((top > 0.9).mean()),
                **{f"frac_dominated_{round(100 * t)}": float((top > t).mean()) for t in DOMINANCE}}

    def centres(model) -> dict:
        mix = getattr(model, "mixture_", None)
        if mix is None:
            return {}
        return {"centres": {"means": mix.means_.copy(), "covariances": mix.covariances_.copy(),
                            "weights": mix.weights_.copy()}}

    data.model_columns = measure
    data.model_artifacts = centres
    return data
