"""Data functions of the illustrations of chapters 3-4 as reproducible scenes: one per figure
(3.1, 3.8, 3.9, 3.10, 3.11, 3.14, 3.15, 4.2, 4.4, 4.5, 4.6).

Each scene is an ordinary cell: a learner (PSOM, KBM, δ-rule, dynamic KBM) learns noise-free
data of a small robot, and its test rows give the error of what it learned. What the figure
states beyond that (a sub-net reproduces the surface, a frame is orthonormal, a triangle is
isosceles) is measured on the fitted model (`model_columns`, columns of every row, in the row's
unit unless the name says otherwise) or on the data (`columns`), so that the claims are exactness
checks on table columns; the arrays a figure draws come from `model_artifacts` (batch) or the
online `trace` (predictions of the surface after given numbers of samples).

The geometry of the Bézier forms (quartic control polygon of a diagonal joint path, subdivision
by the blossom, frames from partial derivatives, the residues of the isosceles triangles) is
learner maths and lives in `learners.kbm.geometry`; what is here measures and samples.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

import robots
from learners.kbm import KBMLeastSquares, basis
from learners.kbm.geometry import (derivative_frames, isosceles_residues, kbm_eval, quartic_eval,
                                   quartic_polygon, sub_eval, subdivide)
from learners.kbm.init import linear_control_net
from learners.kbm.pose import orthonormalize, pose_targets
from learners.kbm.symmetry import triangles
from suite.data import Data, TestSet, parameters_of, reads, reads_robot, robot, robot_options
from suite.data.dynamics import state_box
from suite.data.kinematics import UNIT, errors_mm
from suite.sampling import grid, sample_extra, sample_intra

QUANTITY = "position error"
ALPHA = math.pi / 4          # the KBM's default opening angle (kbm-llms, kbm-delta)


def _tests(cell, body, splits, delta, n_test):
    out = {}
    for split in splits:
        rng = cell.rng("test", body.name, split, n_test, delta)
        Q = {"intra": sample_intra, "extra": sample_extra}[split](rng, n_test, body.n_dof, delta)
        out[split] = TestSet(Q, body.fk(Q))
    return out


def _range_mm(Y) -> float:
    return float(np.linalg.norm(Y.max(axis=0) - Y.min(axis=0)) * 1000.0)


def _exact_batch(cell, body, delta, **kw) -> Data:
    """2 * 3**d noise-free samples of Θ(δ) for an exact KBM fit, with the given tests."""
    p = cell.p
    n = int(p.get("n_train", 2 * 3**body.n_dof))
    rng = cell.rng("train", body.name, n, delta)
    Q = sample_intra(rng, n, body.n_dof, delta)
    Y = body.fk(Q)
    tests = kw.pop("tests", None) or _tests(cell, body, p["splits"], delta, int(p["n_test"]))
    return Data(Q, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0,
                range=_range_mm(next(iter(tests.values())).truth),
                columns={"n_dof": body.n_dof}, **kw)


def _net(model) -> np.ndarray:
    return np.asarray(model.control_points_, float)


def _grid2(n: int, lo: float, hi: float) -> np.ndarray:
    """A regular n x n grid over [lo, hi]^2, first joint slowest: (n^2, 2) in rad."""
    a = np.linspace(lo, hi, n)
    T1, T2 = np.meshgrid(a, a, indexing="ij")
    return np.column_stack([T1.ravel(), T2.ravel()])


# -- random chains (Fig. 3.9, 4.6) -----------------------------------------------------------

@lru_cache(maxsize=16)
def random_chain(n_dof: int, seed: int) -> robots.Robot:
    """A serial hinge chain with random DH transformations between the axes ('kinematics with
    randomly created transformations between the axis', Fig. 3.9): a in [80, 250] mm,
    d in [0, 150] mm, twist uniform in [-π, π)."""
    from robots.dh import DHLink, build_dh_spec

    rng = np.random.default_rng([seed, n_dof])
    links = [DHLink(a=float(rng.uniform(0.08, 0.25)), d=float(rng.uniform(0.0, 0.15)),
                    alpha=float(rng.uniform(-math.pi, math.pi))) for _ in range(n_dof)]
    return robots.Robot(build_dh_spec(links, f"random{n_dof}_{seed}"), name=f"random{n_dof}_{seed}")


def body_of(p: dict) -> robots.Robot:
    """The robot of a scene: a named one (`robot`, with `tool_mm`) or a random chain
    (`chain_dof`, `chain_seed`)."""
    if "chain_dof" in p:
        return random_chain(int(p["chain_dof"]), int(p.get("chain_seed", 0)))
    return robot(p["robot"], float(p.get("tool_mm", 0.0)), **robot_options(p))


# -- Fig. 3.1: PSOM (Lagrange) fit of a torus segment ----------------------------------------

@reads_robot()
def psom_torus(cell) -> Data:
    """The PSOM's lattice of `nodes`² configurations over ±span_deg of dh2 (the torus of two
    orthogonal axes) as training data (grid fit: the weights are the observations); tests at the
    nodes, inside the lattice ('intra') and on square rings beyond it ('ring_<deg>': points with
    the previous ring's bound < max |θ_j| <= deg), and a grid over the whole configuration space
    for the figure."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    span = math.radians(p["span_deg"])
    k = int(p["nodes"])
    Q = grid(k, 2, span)
    Y = body.fk(Q)
    tests = {"nodes": TestSet(Q, Y)}
    rng = cell.rng("intra", k, span)
    Qi = sample_intra(rng, int(p["n_test"]), 2, span)
    tests["intra"] = TestSet(Qi, body.fk(Qi))
    lo = span
    for deg in p["rings_deg"]:
        hi = math.radians(deg)
        rng = cell.rng("ring", deg, k, span)
        cand = rng.uniform(-hi, hi, (int(p["n_test"]) * 8, 2))
        cand = cand[np.abs(cand).max(axis=1) > lo][: int(p["n_test"])]
        tests[f"ring_{deg:g}"] = TestSet(cand, body.fk(cand))
        lo = hi
    Qg = _grid2(int(p["n_grid"]), -math.pi, math.pi)
    tests["grid"] = TestSet(Qg, body.fk(Qg))
    return Data(Q, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=_range_mm(tests["grid"].truth),
                columns={"n_dof": 2})


# -- Fig. 3.8: the quartic curve of a diagonal joint path ------------------------------------

def planarity_mm(X) -> float:
    """Largest distance (mm) of points (n, 3) from their least-squares plane."""
    Xc = X - X.mean(axis=0)
    normal = np.linalg.svd(Xc, full_matrices=False)[2][-1]
    return float(np.abs(Xc @ normal).max() * 1000.0)


@reads_robot()
@reads("n_train")   # `_exact_batch`'s, with a default
def quartic_path(cell) -> Data:
    """An exact KBM of dh2 and two linear joint paths through 0: the diagonal θ = s (1, 1)
    ('path') and one joint alone θ = s (1, 0) ('axis'), s over ±path_deg. Measured on the model:
    quartic_dev_mm, the largest distance between the quartic of `quartic_polygon` and the true
    path; planarity_path_mm / planarity_axis_mm, the paths' distance from a plane (a rational
    quadratic, i.e. a conic, is planar)."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    s = np.linspace(-1.0, 1.0, int(p["n_path"])) * math.radians(p["path_deg"])
    Qd, Qa = np.c_[s, s], np.c_[s, np.zeros_like(s)]
    tests = {"path": TestSet(Qd, body.fk(Qd)), "axis": TestSet(Qa, body.fk(Qa))}
    data = _exact_batch(cell, body, math.radians(p["delta_deg"]), tests=tests)
    Qs = _grid2(int(p["n_grid"]), -math.pi * 0.95, math.pi * 0.95)
    truth_surface = body.fk(Qs)

    def measure(model):
        P, W = quartic_polygon(_net(model))
        return {"quartic_dev_mm": float(np.linalg.norm(quartic_eval(P, W, s) - tests["path"].truth,
                                                       axis=1).max() * 1000.0),
                "planarity_path_mm": planarity_mm(tests["path"].truth),
                "planarity_axis_mm": planarity_mm(tests["axis"].truth)}

    def arrays(model):
        P, W = quartic_polygon(_net(model))
        return {"quartic": {"polygon": P, "weights": W, "s": s, "curve": quartic_eval(P, W, s),
                            "truth": tests["path"].truth, "axis": tests["axis"].truth,
                            "surface": truth_surface, "net": _net(model)}}

    data.model_columns, data.model_artifacts = measure, arrays
    return data


# -- Fig. 3.9: control nets for 2, 3 and 5 DoF -----------------------------------------------

@reads("n_train", "chain_seed", "tool_mm")   # and `body_of`'s
def control_nets(cell) -> Data:
    """An exact KBM of a random chain of chain_dof joints (2 * 3**d samples of Θ(δ)); measured
    on the model: n_vertices (its control points) and vertices_ratio = n_vertices / 3**d (Eq.
    3.19's index set has 3**d entries), iso_fraction, the share of the 3**d - 2**d triangles
    that Eq. 4.11 makes isosceles which are so to 1e-6, net_vs_figure_mm, the largest distance
    between this net and the one the figure draws (`exact_nets`). A figure keeps the artifacts
    of one cell only, so every cell carries the exact nets of all `chain_dofs`."""
    p = cell.p
    body = body_of(p)
    delta = math.radians(p["delta_deg"])
    data = _exact_batch(cell, body, delta)
    d = body.n_dof

    def measure(model):
        C = _net(model)
        res = isosceles_residues(C)
        tri, _, iso = triangles(d)
        return {"n_vertices": len(C), "vertices_ratio": len(C) / 3**d,
                "iso_fraction": float((res[iso].max(axis=1) < 1e-6).mean()),
                "net_vs_figure_mm": float(np.linalg.norm(
                    C - data.artifacts["nets_all"][f"dof_{d}"]["net"], axis=1).max() * 1000.0)}

    data.model_columns = measure
    data.artifacts = {"nets_all": exact_nets(p["chain_dofs"], int(p.get("chain_seed", 0)), delta,
                                             int(p["n_grid"]))}
    return data


def exact_nets(dofs, seed: int, delta: float, n_grid: int) -> dict:
    """The exact nets of the random chains of every DoF of Fig. 3.9 (least squares on 2 * 3**d
    noise-free samples of Θ(δ), as each cell's learner does for its own chain), for a figure
    that draws them side by side; for 2 DoF also the manifold on an n_grid² grid."""
    out = {}
    for d in dofs:
        body = random_chain(int(d), seed)
        Q = sample_intra(np.random.default_rng([seed, int(d), 39]), 2 * 3**int(d), int(d), delta)
        C = KBMLeastSquares().fit(Q, body.fk(Q)).control_points_
        out[f"dof_{d}"] = {"net": C}
        if int(d) == 2:
            out[f"dof_{d}"]["surface"] = kbm_eval(C, _grid2(n_grid, -math.pi * 0.9, math.pi * 0.9))
    return out


# -- Fig. 3.10: subdivision and bounding boxes -----------------------------------------------

def hull_excess_mm(points, vertices) -> float:
    """Largest distance (mm) by which points lie outside the convex hull of vertices (<= 0 when
    all are inside)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    return float((points @ hull.equations[:, :3].T + hull.equations[:, 3]).max() * 1000.0)


def hull_volume(vertices) -> float:
    from scipy.spatial import ConvexHull
    return float(ConvexHull(vertices).volume)


@reads_robot()
@reads("n_train")
def subdivision(cell) -> Data:
    """An exact KBM of dh2 over Θ(α), its net split into pieces² sub-nets over equal sub-boxes of
    [-α, α]². Measured on the model, over an n_grid² grid in each sub-box: subdiv_dev_mm (largest
    distance between a sub-net's surface and the original model's), hull_excess_mm and
    bbox_excess_mm (largest distance by which a sub-surface point leaves its net's convex hull /
    axis-aligned bounding box; <= 0 inside), hull_volume_ratio (sum of the sub-hulls' volumes
    over the original hull's: the hull shrinks when subdividing)."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    data = _exact_batch(cell, body, ALPHA)
    k, n = int(p["pieces"]), int(p["n_grid"])
    edges = np.linspace(-ALPHA, ALPHA, k + 1)
    boxes = [((edges[a], edges[a + 1]), (edges[b], edges[b + 1])) for a in range(k) for b in range(k)]

    def pieces(model):
        C = _net(model)
        out = []
        for bounds in boxes:
            S, al, ce = subdivide(C, bounds)
            (l1, h1), (l2, h2) = bounds
            a1, a2 = np.meshgrid(np.linspace(l1, h1, n), np.linspace(l2, h2, n), indexing="ij")
            Q = np.c_[a1.ravel(), a2.ravel()]
            out.append((S, al, ce, Q, kbm_eval(C, Q), sub_eval(S, al, ce, Q)))
        return C, out

    def measure(model):
        C, parts = pieces(model)
        dev = max(float(np.linalg.norm(sub - orig, axis=1).max()) for *_, orig, sub in parts)
        hull = max(hull_excess_mm(sub, S) for S, *_, sub in parts)
        bbox = max(float(np.maximum(sub - S.max(axis=0), S.min(axis=0) - sub).max())
                   for S, *_, sub in parts)
        return {"subdiv_dev_mm": dev * 1000.0, "hull_excess_mm": hull, "bbox_excess_mm": bbox * 1000.0,
                "hull_volume_ratio": sum(hull_volume(S) for S, *_ in parts) / hull_volume(C)}

    def arrays(model):
        C, parts = pieces(model)
        Qg = _grid2(int(p["n_grid"]) * 3, -ALPHA, ALPHA)
        return {"subdivision": {"net": C, "surface": kbm_eval(C, Qg),
                                "subnets": np.stack([S for S, *_ in parts]),
                                "subsurfaces": np.stack([sub for *_, sub in parts]),
                                "bounds": np.array(boxes)}}

    data.model_columns, data.model_artifacts = measure, arrays
    return data


# -- Fig. 3.11: the circle in three rational spline segments ---------------------------------

def spline_circle(cell) -> Data:
    """A circle of radius radius_mm about the origin in the x-y plane, x = r (cos θ, sin θ, 0),
    learned by the spline-form KBM (Eq. 3.24-3.26) from n_train angles; tested on n_test angles
    over the whole circle [-π, π] including the segment joints ±π/3 and ±π. Measured on the
    model: triangle_side_spread (max/min side of the triangle c_0 c_1 c_2, minus 1),
    circumradius_ratio (its circumradius over r: 2 for the triangle whose sides touch the
    circle)."""
    p = cell.p
    r = float(p["radius_mm"]) / 1000.0

    def circle(th):
        return r * np.c_[np.cos(th), np.sin(th), np.zeros_like(th)]

    rng = cell.rng("circle", int(p["n_train"]))
    Q = rng.uniform(-math.pi, math.pi, (int(p["n_train"]), 1))
    th = np.r_[np.linspace(-math.pi, math.pi, int(p["n_test"])), [-math.pi / 3, math.pi / 3]]
    tests = {"circle": TestSet(th[:, None], circle(th))}

    def measure(model):
        c = _net(model)
        sides = np.linalg.norm(c - np.roll(c, 1, axis=0), axis=1)
        return {"triangle_side_spread": float(sides.max() / sides.min() - 1.0),
                "circumradius_ratio": float(np.linalg.norm(c, axis=1).mean() / r)}

    def arrays(model):
        c = _net(model)
        mid = (np.rint(np.angle(np.exp(1j * th)) / (2 * math.pi / 3)).astype(int) + 1) % 3
        return {"spline": {"c": c, "tangent_points": 0.5 * (c + np.roll(c, -1, axis=0)),
                           "theta": th, "curve": model.predict(th[:, None]), "segment": mid}}

    return Data(Q, circle(Q[:, 0]), tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=2000.0 * r,
                columns={"n_dof": 1}, model_columns=measure, model_artifacts=arrays)


# -- Fig. 3.14: frames on a learned 2-DoF manifold -------------------------------------------

def _pose_errors_mm(pred, truth):
    return errors_mm(pred[:, [3, 7, 11]], truth[:, [3, 7, 11]])


@reads_robot()
def frames(cell) -> Data:
    """An exact KBM of the 12 entries of the hand's homogeneous matrix of dh2 (Θ(δ), 2 * 3**d
    samples); test: an n_grid² grid over Θ(δ), error = position error of the translation
    entries. Measured on the model over the grid: orth_dev, the largest |R̂ᵀR̂ - I| of the
    predicted rotation block as it comes out of the model (before any re-orthonormalization);
    rot_err_deg, the largest rotation angle between the predicted and the true frames;
    deriv_const_dev, for the frames reconstructed from the position outputs' partial derivatives
    (v1, v2 with θ* = theta_star_deg), the largest deviation of C(θ) = T(θ)⁻¹ k(θ) from its mean
    (the thesis: a constant C exists)."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    delta = math.radians(p["delta_deg"])
    n = 2 * 3**body.n_dof
    Q = sample_intra(cell.rng("train", body.name, n, delta), n, body.n_dof, delta)
    Qg = _grid2(int(p["n_grid"]), -delta, delta)
    Tg = body.fk_pose(Qg)
    tests = {"grid": TestSet(Qg, pose_targets(Tg))}
    theta_star = math.radians(p["theta_star_deg"])

    def analyse(model):
        Y = model.predict(Qg).reshape(-1, 3, 4)
        R_raw = Y[:, :, :3]
        R_hat = orthonormalize(R_raw)
        # |R̂ - R|_F = 2 √2 sin(angle / 2): well conditioned at small angles, unlike arccos of
        # the trace (which turns a round-off of 1e-16 into 1e-8 rad)
        dist = np.linalg.norm(R_hat - Tg[:, :3, :3], axis=(1, 2))
        angle = np.degrees(2.0 * np.arcsin(np.clip(dist / (2.0 * math.sqrt(2.0)), 0.0, 1.0)))
        Cpos = _net(model)[:, [3, 7, 11]]
        Td = derivative_frames(Cpos, Qg, theta_star)
        Cconst = np.linalg.inv(Td) @ Tg
        return R_raw, R_hat, angle, Td, Cconst

    def measure(model):
        R_raw, _, angle, _, Cconst = analyse(model)
        orth = np.abs(np.einsum("nji,njk->nik", R_raw, R_raw) - np.eye(3)).max()
        return {"orth_dev": float(orth), "rot_err_deg": float(angle.max()),
                "deriv_const_dev": float(np.abs(Cconst - Cconst.mean(axis=0)).max())}

    def arrays(model):
        _, R_hat, _, Td, _ = analyse(model)
        Qs = _grid2(int(p["n_grid"]) * 2, -math.pi * 0.9, math.pi * 0.9)
        return {"frames": {"X": Qg, "pos": model.predict(Qg)[:, [3, 7, 11]], "R": R_hat,
                           "R_true": Tg[:, :3, :3], "R_deriv": Td[:, :3, :3],
                           "surface": body.fk(Qs)}}

    return Data(Q, pose_targets(body.fk_pose(Q)), tests, QUANTITY, UNIT, _pose_errors_mm,
                noise=0.0, range=_range_mm(Tg[:, :3, 3]), columns={"n_dof": body.n_dof},
                model_columns=measure, model_artifacts=arrays)


# -- Fig. 3.15: a Coriolis component over two joints -----------------------------------------

def coriolis_component(predict, Q, i: int, j: int, out: int) -> np.ndarray:
    """The coefficient of θ̇_i θ̇_j in torque `out` at configurations Q (θ̈ = 0), from four
    evaluations of an inverse-dynamics predictor X = (θ, θ̇, θ̈) -> τ (n, d):
    τ(e_i + e_j) - τ(e_i) - τ(e_j) + τ(0)."""
    n, d = Q.shape
    zero = np.zeros((n, d))
    ei, ej = zero.copy(), zero.copy()
    ei[:, i], ej[:, j] = 1.0, 1.0
    t = [np.asarray(predict(np.c_[Q, v, zero]))[:, out] for v in (ei + ej, ei, ej, zero)]
    return t[0] - t[1] - t[2] + t[3]


@reads_robot("dynamics")
@reads(*parameters_of(state_box))
def coriolis(cell) -> Data:
    """The dynamic KBM (`dbm-llms`) of the 4-DoF PUMA-560 from noise-free samples of the state
    box (`suite.data.dynamics.state_box`); the figure's surface is the coefficient of θ̇1 θ̇2 in
    the torque of joint 1 (the first component of the Coriolis terms) over (θ2, θ3) on an
    n_grid² grid of ±surface_deg, θ1 = θ4 = 0, velocities otherwise and accelerations zero.
    Measured on the model: coriolis_err_pct, the largest error of that surface in % of its
    range; quadratic_residual_pct, the largest residual of the best rational *quadratic* KBM of
    (θ2, θ3) fitted to the true surface by least squares, in % of the range (the doubled
    frequencies of Eq. 3.35 are outside its span)."""
    data = state_box(cell)
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    lim = math.radians(p["surface_deg"])
    Q23 = _grid2(int(p["n_grid"]), -lim, lim)
    Q = np.zeros((len(Q23), body.n_dof))
    Q[:, 1:3] = Q23
    truth = coriolis_component(lambda X: body.inverse_dynamics(*np.split(X, 3, axis=1)), Q, 0, 1, 0)
    span = float(truth.max() - truth.min())
    quad = KBMLeastSquares().fit(Q23, truth).predict(Q23)

    def measure(model):
        pred = coriolis_component(model.predict, Q, 0, 1, 0)
        return {"coriolis_err_pct": float(np.abs(pred - truth).max() / span * 100.0),
                "quadratic_residual_pct": float(np.abs(quad - truth).max() / span * 100.0),
                "coriolis_range_Nm": span}

    def arrays(model):
        return {"coriolis": {"X": Q23, "truth": truth, "pred": coriolis_component(model.predict, Q, 0, 1, 0),
                             "quadratic": quad}}

    data.model_columns, data.model_artifacts = measure, arrays
    return data


# -- Fig. 4.2: the δ-rule learning a torus from uniform samples ------------------------------

def _trace(Qg, marks):
    """Trace inputs for an online recording: the grid once per sample count in marks."""
    marks = np.asarray(marks, int)
    return np.tile(Qg, (len(marks), 1)), np.repeat(marks, len(Qg))


@reads_robot()
def torus_stream(cell) -> Data:
    """A stream of n_total noise-free samples of dh2 uniform over the whole configuration space
    [-π, π]² (Fig. 4.2: 'uniformly distributed over the whole parameter space'), learned from a
    zero net; tested on an n_grid² grid over it. The start (0 samples) is the zero net's
    prediction, the origin. The trace predicts the grid after each of `frames_at` samples."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    n = int(p["n_total"])
    Q = sample_intra(cell.rng("stream", body.name, n), n, 2, math.pi)
    Qg = _grid2(int(p["n_grid"]), -math.pi, math.pi)
    tests = {"grid": TestSet(Qg, body.fk(Qg))}
    marks = [m for m in p["frames_at"] if m <= n]
    return Data(Q, body.fk(Q), tests, QUANTITY, UNIT, errors_mm, noise=0.0,
                range=_range_mm(tests["grid"].truth), columns={"n_dof": 2},
                start=lambda X: np.zeros((len(X), 3)), trace=_trace(Qg, [0, *marks]),
                artifacts={"torus": {"X": Qg, "truth": tests["grid"].truth,
                                     "marks": np.array([0, *marks])}})


# -- Fig. 4.4: one-sample adaptation after the last link doubles -----------------------------

def _exact_net(body: robots.Robot) -> np.ndarray:
    """The exact alpha-form KBM of `body`, as `learners.kbm.delta.exact_control_net` makes it of a
    robot's name (LLMS on noise-free FK of 2 * 3**d samples over Theta(90 deg)), of the cell's
    robot as read (its end point)."""
    rng = np.random.default_rng(0)
    Q = rng.uniform(-math.pi / 2, math.pi / 2, (2 * 3**body.n_dof, body.n_dof))
    return KBMLeastSquares(alpha=ALPHA, form="alpha").fit(Q, body.fk(Q)).control_points_


@reads_robot()
def one_sample(cell) -> Data:
    """The exact model of dh2 (the learner's init=robot:dh2) meets one sample of the changed
    body (dh2 with a tool of tool_mm: the last link, 200 mm, doubled) at sample_deg; one δ-rule
    update. Tests: the sample itself ('sample'), the changed body on a grid over
    ±grid_deg ('grid'). The start (0 samples) is dh2's forward kinematics; the trace predicts
    the grid before and after the update. Measured on the model: change_far_pct, the mean change
    of the model's prediction over the grid points farther than far_deg (max-norm) from the
    sample, in % of the change at the sample."""
    p = cell.p
    body = robot(p["robot"], float(p["tool_mm"]), **robot_options(p))
    start = robot(p["start_robot"], **robot_options(p, p["start_robot"]))
    q = np.radians(np.asarray(p["sample_deg"], float))[None, :]
    lim = math.radians(p["grid_deg"])
    Qg = _grid2(int(p["n_grid"]), -lim, lim)
    tests = {"sample": TestSet(q, body.fk(q)), "grid": TestSet(Qg, body.fk(Qg))}
    C0 = _exact_net(start)
    far = np.abs(np.angle(np.exp(1j * (Qg - q)))).max(axis=1) > math.radians(p["far_deg"])

    def measure(model):
        if not hasattr(model, "control_points_"):  # the start row (0 samples): nothing moved yet
            return {"change_far_pct": math.nan, "change_at_sample_mm": 0.0}
        C1 = _net(model)
        at = float(np.linalg.norm(kbm_eval(C1 - C0, q)))
        change = np.linalg.norm(kbm_eval(C1 - C0, Qg[far]), axis=1)
        return {"change_far_pct": float(change.mean() / at * 100.0) if at > 0 else math.nan,
                "change_at_sample_mm": at * 1000.0}

    return Data(q, body.fk(q), tests, QUANTITY, UNIT, errors_mm, noise=0.0,
                range=_range_mm(tests["grid"].truth), columns={"n_dof": 2}, start=start.fk,
                model_columns=measure, trace=_trace(Qg, [0, 1]),
                artifacts={"adaptation": {"X": Qg, "old_truth": start.fk(Qg),
                                          "new_truth": tests["grid"].truth, "sample": q,
                                          "sample_x": tests["sample"].truth}})


# -- Fig. 4.5: linear initialization of a 3-DoF net ------------------------------------------

@reads_robot()
def linear_init(cell) -> Data:
    """A stream of n_total noise-free samples of Θ(δ) of a 3-DoF robot, in batches of
    d + 1 (the least Alg. 8 needs): init=linear starts from the affine fit of the first batch,
    init=zero from the zero net. Data columns: lin_init_err_mm, the mean intra error of the
    Alg. 8 net of the first d + 1 samples alone; lin_init_all_err_mm, that of the Alg. 8 net of
all n_total samples, and lin_init_ratio, the first over the second; lin_affine_dev_mm, the largest distance of that
    net's vertices from the affine image L(ρ_i, 1) of the regular grid ρ_i ∈ {-α, 0, α}^d (zero
    by construction: what Fig. 4.5 shows). Artifacts: that net and the exact net."""
    p = cell.p
    body = robot(p["robot"], **robot_options(p))
    d = body.n_dof
    delta = math.radians(p["delta_deg"])
    n = int(p["n_total"])
    Q = sample_intra(cell.rng("stream", body.name, n, delta), n, d, delta)
    Y = body.fk(Q)
    tests = _tests(cell, body, p["splits"], delta, int(p["n_test"]))
    L0 = linear_control_net(Q[: d + 1], Y[: d + 1], ALPHA)
    rho = (basis.index_table(d) - 1.0) * ALPHA
    A = np.c_[rho, np.ones(len(rho))]
    fit = A @ np.linalg.lstsq(A, L0, rcond=None)[0]
    intra = tests["intra"]
    first_err = float(errors_mm(kbm_eval(L0, intra.X), intra.truth).mean())
    all_err = float(errors_mm(kbm_eval(linear_control_net(Q, Y, ALPHA), intra.X),
                              intra.truth).mean())
    return Data(Q, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=_range_mm(intra.truth),
                columns={"n_dof": d,
                         "lin_init_err_mm": first_err,
                         "lin_init_all_err_mm": all_err,
                         "lin_init_ratio": first_err / all_err,
                         "lin_affine_dev_mm": float(np.linalg.norm(fit - L0, axis=1).max() * 1000.0)},
                artifacts={"linear_init": {"net": L0, "exact": _exact_net(body),
                                           "first": Y[: d + 1], "train": Y}})


# -- Fig. 4.6: the isosceles triangles of a 3-DoF net ----------------------------------------

@reads("n_train", "chain_seed", "tool_mm")
def isosceles(cell) -> Data:
    """An exact KBM of a random 3-DoF chain ('an arbitrary kinematics with three degrees of
    freedom'). Measured on the model: n_triangles (d 3^(d-1)), n_isosceles, the triangles whose
    residues r_δ, r_α are both below 1e-6, iso_expected_match (1 when they are exactly the
    3^d - 2^d triangles of Eq. 4.11, 0 otherwise), iso_residue_max (largest residue of those),
    asym_residue_min (smallest larger residue of the others)."""
    p = cell.p
    body = body_of(p)
    data = _exact_batch(cell, body, math.radians(p["delta_deg"]))
    tri, joint, iso = triangles(body.n_dof)

    def measure(model):
        res = isosceles_residues(_net(model)).max(axis=1)
        found = res < 1e-6
        return {"n_triangles": len(tri), "n_isosceles": int(found.sum()),
                "iso_expected_match": int((found == iso).all()),
                "iso_residue_max": float(res[iso].max()),
                "asym_residue_min": float(res[~iso].min()) if (~iso).any() else math.nan}

    def arrays(model):
        return {"triangles": {"net": _net(model), "tri": tri, "joint": joint, "isosceles": iso}}

    data.model_columns, data.model_artifacts = measure, arrays
    return data
