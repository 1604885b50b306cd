"""Inverse dynamics (thesis section 6.2): X = (θ, θ̇, θ̈) in, joint torques out, errors in N·m.

Per test sample, the error is the Euclidean norm of the torque error vector over the joints.
The `range` of a cell is the norm of the torque-range vector ||r||, r_j = max - min of joint j's
torque on a large noise-free sample of the training box (`torque_range`), so a relative error of
1 % is an error vector as long as a hundredth of the diagonal of the box the torques span. The
`noise` of a cell (the "sensor" line of the figures) is the mean norm of the noise vectors added
to its training torques, the analogue of the position noise v of section 6.1.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from robots.puma import load_params

from ..ik import resolved_rate_ik
from ..metrics import euclidean_errors
from ..sampling import sample_box
from . import Data, TestSet, reads, reads_robot, robot, robot_options

QUANTITY, UNIT = "torque error", "N·m"

# The large noise-free sample that measures each joint's expected torque range (fixed seed, so
# the noise level of a cell does not depend on its own data).
RANGE_SAMPLES = 20000
RANGE_SEED = 20140602


def errors_Nm(pred, truth):
    return euclidean_errors(pred, truth)


def _box(p):
    return math.radians(float(p.get("delta_deg", 45.0))), float(p.get("qd_max", 0.25)), \
        float(p.get("qdd_max", 1.0))


@functools.lru_cache(maxsize=16)
def torque_range(name: str, delta_deg: float, qd_max: float, qdd_max: float,
                 ee: str | None = None, meshes: str = "load") -> np.ndarray:
    """Each joint's expected torque range max - min (N m) over RANGE_SAMPLES noise-free samples
    of the training box, drawn with a fixed seed (robot `name` read with `ee`, `meshes`)."""
    body = robot(name, ee=ee, meshes=meshes)
    rng = np.random.default_rng(RANGE_SEED)
    Q, Qd, Qdd = sample_box(rng, RANGE_SAMPLES, body.n_dof, math.radians(delta_deg), qd_max,
                            qdd_max)
    T = body.inverse_dynamics(Q, Qd, Qdd)
    out = T.max(axis=0) - T.min(axis=0)
    out.setflags(write=False)
    return out


def sample_box_one_out(rng: np.random.Generator, n: int, d: int, delta: float, qd_max: float,
                       qdd_max: float):
    """(theta, thetad, thetadd), each (n, d): the most lenient extrapolation set of the state
    box (split "extra1"): all 3 d inputs within the training box except one, which lies in
    b < |x_i| <= 3 b (b its bound: delta, qd_max or qdd_max), as Eq. 6.5 over the whole state.

    The 6 d boxes (coordinate, sign) have equal volume (2 b_i times the others' 2 b_j), so a
    uniform draw over their union picks a box uniformly, then a point in it."""
    bound = np.repeat([delta, qd_max, qdd_max], d)
    X = rng.uniform(-bound, bound, size=(int(n), 3 * d))
    box = rng.integers(0, 6 * d, size=int(n))
    coord, sign = box // 2, np.where(box % 2 == 0, 1.0, -1.0)
    magnitude = 3.0 * bound[coord] - rng.uniform(0.0, 2.0, size=int(n)) * bound[coord]
    X[np.arange(int(n)), coord] = sign * magnitude
    return X[:, :d], X[:, d:2 * d], X[:, 2 * d:]


STATE_BOX = ("delta_deg", "qd_max", "qdd_max")  # `_box`'s parameters, with defaults


@reads_robot("dynamics")
@reads(*STATE_BOX, "noise_pct", "extra_delta_deg")
def state_box(cell) -> Data:
    """Batch learning of the inverse dynamics (Figs. 6.9a, 6.9b): m samples X = (θ, θ̇, θ̈) of the
    training box with noisy torques τ = f(X) + N(0, noise_pct % of each joint's torque range);
    noise-free tests of each split (`sample_box`).

    Parameters: robot, delta_deg, qd_max, qdd_max, noise_pct, n_train, n_test, splits (intra,
    extra: `sample_box`; extra1: one of the 3 d inputs outside the training box,
    `sample_box_one_out`), extra_delta_deg. Inputs and the standard-normal noise draws depend on (robot, box, n_train,
    repetition) only, so the noise levels of a sweep scale one and the same draw; test sets on
    (robot, box, split, n_test, repetition)."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    d = body.n_dof
    delta, qd_max, qdd_max = _box(p)
    extra_delta = math.radians(float(p.get("extra_delta_deg", 90.0)))
    n_train = int(p["n_train"])
    noise_pct = float(p.get("noise_pct", 0.0))
    box_key = (p["robot"], p.get("delta_deg", 45.0), qd_max, qdd_max)

    rng = cell.rng("train-dyn", *box_key, n_train)
    Q, Qd, Qdd = sample_box(rng, n_train, d, delta, qd_max, qdd_max)
    T_true = body.inverse_dynamics(Q, Qd, Qdd)
    rng_range = torque_range(p["robot"], float(p.get("delta_deg", 45.0)), qd_max, qdd_max,
                             **robot_options(p))
    sigma = noise_pct / 100.0 * rng_range
    E = cell.rng("noise-dyn", *box_key, n_train).standard_normal(T_true.shape) * sigma
    tests = {}
    for split in p["splits"]:
        trng = cell.rng("test-dyn", *box_key, split, p.get("extra_delta_deg", 90.0), p["n_test"])
        if split == "extra1":
            Qt, Qdt, Qddt = sample_box_one_out(trng, int(p["n_test"]), d, delta, qd_max, qdd_max)
        else:
            Qt, Qdt, Qddt = sample_box(trng, int(p["n_test"]), d, delta, qd_max, qdd_max, split,
                                       extra_delta)
        tests[split] = TestSet(np.c_[Qt, Qdt, Qddt], body.inverse_dynamics(Qt, Qdt, Qddt))
    return Data(np.c_[Q, Qd, Qdd], T_true + E, tests, QUANTITY, UNIT, errors_Nm,
                noise=float(np.linalg.norm(E, axis=1).mean()),
                range=float(np.linalg.norm(rng_range)), columns={"n_dof": d},
                artifacts={"torque_range": np.asarray(rng_range)})


# -- Fig. 6.10: the figure eight -------------------------------------------------------------

class _SiteModel:
    """predict/jacobian of a robot's site, the interface of suite.ik.resolved_rate_ik."""

    def __init__(self, body):
        self.body = body

    def predict(self, Q):
        return self.body.fk(Q)

    def jacobian(self, Q):
        return self.body.jacobian(Q)[:, :3, :]


def figure_eight(alpha: np.ndarray, base_height: float) -> np.ndarray:
    """g(alpha) = (0.4 sin alpha, -0.5, 0.4 cos(alpha / 2) + 0.2) m (section 6.2.3), in the
    world frame of our model: the thesis's toolbox PUMA has its base frame at the shoulder
    (d1 = 0), ours includes the pedestal (d1 = 0.67183 m), so the figure is lifted by
    `base_height`."""
    alpha = np.asarray(alpha, float)
    return np.stack([0.4 * np.sin(alpha), np.full_like(alpha, -0.5),
                     0.4 * np.cos(alpha / 2.0) + 0.2 + base_height], axis=-1)


# A start whose tool tip lies within 5 cm of g(-2 pi), found by sampling the joint ranges; from
# it the warm-started solves stay inside the joint limits along the whole figure (joint 1 in
# 0.66..2.01, joint 2 in 1.27..2.12, joint 3 in -0.08..0.67 rad). From other starts (e.g. with
# joint 1 near -1.2 and the elbow up) the path runs into the limits of joints 2 and 3.
Q_START = np.array([1.35, 2.08, 0.67, 0.0])
TRACKING_ROBOT = "puma560_4dof"


def tool_robot(p):
    return robot(TRACKING_ROBOT, float(p.get("tool_length", 0.2)) * 1000.0, (),
                 float(p.get("tool_mass", 25.0)))


@functools.lru_cache(maxsize=4)
def figure_eight_trajectory(period_s: float = 10.0, samples_per_period: int = 42,
                            periods: int = 3, substeps: int = 20, tool_length: float = 0.2,
                            tool_mass: float = 25.0):
    """The joint trajectory that moves the heavy tool's tip along the figure eight.

    alpha runs from -2 pi to 2 pi in `period_s`, `periods` times. Inverse kinematics (damped
    least squares, `suite.ik.resolved_rate_ik`, with the MuJoCo model's site Jacobian) is solved
    on a grid `substeps` times finer than the recorded samples, each solve warm-started from the
    last, to 1e-9 m. The site is the tool tip of `with_heavy_tool(puma560_4dof)`. Joint 4 (the
    forearm roll) moves neither the wrist centre nor the tip of a tool along the forearm, so its
    Jacobian column vanishes and it stays at 0: the solution is unique along the path and
    smooth. Velocities and accelerations are central finite differences (np.gradient, second
    order) of the fine joint trajectory; the samples are every `substeps`-th fine point.

    Returns a dict: t (n,), Q, Qd, Qdd (n, 4), target (n, 3), reached (n, 3), ik_error_m (n,).
    """
    body = tool_robot({"tool_length": tool_length, "tool_mass": tool_mass})
    site = _SiteModel(body)
    base = load_params().base_height
    n = samples_per_period * periods
    n_fine = n * substeps
    dt = period_s / samples_per_period / substeps
    # one extra fine point on each side so the differences are central at every sample
    t_fine = (np.arange(-2, n_fine + 2)) * dt
    alpha = -2.0 * math.pi + 4.0 * math.pi * ((t_fine / period_s) % 1.0)
    # alpha wraps from 2 pi to -2 pi: g is continuous there (sin and cos(alpha/2) agree)
    targets = figure_eight(alpha, base)
    q, _ = resolved_rate_ik(site, targets[0], Q_START, body.joint_ranges, tol=1e-10,
                            max_iter=2000)
    Qf = np.empty((len(t_fine), body.n_dof))
    for i, x in enumerate(targets):
        q, _ = resolved_rate_ik(site, x, q, body.joint_ranges, damping=1e-4, tol=1e-10,
                                max_iter=200)
        Qf[i] = q
    Qdf = np.gradient(Qf, dt, axis=0)
    Qddf = np.gradient(Qdf, dt, axis=0)
    idx = 2 + np.arange(n) * substeps
    reached = body.fk(Qf[idx])
    return {"t": t_fine[idx], "Q": Qf[idx], "Qd": Qdf[idx], "Qdd": Qddf[idx],
            "target": targets[idx], "reached": reached,
            "ik_error_m": np.linalg.norm(reached - targets[idx], axis=1)}


@reads(*STATE_BOX, "period_s", "samples_per_period", "periods", "substeps", "tool_length",
       "tool_mass", "splits")
def figure_eight_stream(cell) -> Data:
    """Fig. 6.10: the true body is `puma560_4dof` holding the heavy tool; the recorded samples
    in time order, 42 a period for `periods` periods, alternately train (even, the stream) and
    test (odd, split `test`), no noise. A train sample recorded at t[i] is learned before the
    next one, at t[i] + dt (`times`). The torque range (for relative errors) is that of the
    tool-free training box of Fig. 6.9 (delta_deg, qd_max, qdd_max).

    Parameters: period_s, samples_per_period, periods, substeps, tool_length, tool_mass, splits
    (("test",))."""
    p = cell.p
    traj = figure_eight_trajectory(float(p.get("period_s", 10.0)),
                                   int(p.get("samples_per_period", 42)), int(p.get("periods", 3)),
                                   int(p.get("substeps", 20)), float(p.get("tool_length", 0.2)),
                                   float(p.get("tool_mass", 25.0)))
    X = np.c_[traj["Q"], traj["Qd"], traj["Qdd"]]
    T = tool_robot(p).inverse_dynamics(traj["Q"], traj["Qd"], traj["Qdd"])
    delta, qd_max, qdd_max = _box(p)
    range_norm = float(np.linalg.norm(torque_range(TRACKING_ROBOT,
                                                   float(p.get("delta_deg", 45.0)), qd_max, qdd_max)))
    dt = float(p.get("period_s", 10.0)) / int(p.get("samples_per_period", 42))
    train, test = np.arange(0, len(X), 2), np.arange(1, len(X), 2)
    split = tuple(p.get("splits", ("test",)))[0]
    # each recorded sample is predicted by the model of its time: an even sample 2k before the
    # k-th train sample is learned (k learned), an odd one 2k+1 after it (k + 1 learned)
    learned_before = (np.arange(len(X)) + 1) // 2
    return Data(X[train], T[train], {split: TestSet(X[test], T[test])}, QUANTITY, UNIT,
                errors_Nm, noise=0.0, range=range_norm,
                columns={"ik_max_error_mm": float(traj["ik_error_m"].max() * 1000.0)},
                times=traj["t"][train] + dt, trace=(X, learned_before),
                artifacts={**traj, "measured": T})
