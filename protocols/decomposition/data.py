"""End-effector poses for the decomposition without intermediate markers (thesis chapter 5,
section 6.3): noise-free exploration data of a chain, for one network of all joints or for a
decomposition into partial chains, and streams from a deformed arm for concurrent learning.

Parameters read from a cell:
- robot (a named robot; with link_mm, the thesis chain of that name with links of link_mm
  instead of 200 mm, built here), tool_mm, joint_offsets_deg (the true body, as in
  `suite.data.kinematics`), delta_deg (Θ_intra(δ) of training and tests, Eq. 6.2), n_test;
- network: "single" (one network of every joint learns positions) or "decomposition" (the
  constrained sets of independent learning, Alg. 14/15, targets the 12 entries of the observed
  homogeneous matrices), with split (joints of the first part) or parts (Alg. 13) giving the
  layout, checked by `learners.decomposition.part_lengths`;
- nodes_per_dim (k): `lattice` moves the robot over a regular lattice of k nodes per joint over
  [-δ, δ] (the PSOM's sampling: n_s = k^d for one network, n_d = m·k^(d/m) for m parts);
  `random_poses` draws the same numbers of samples uniformly;
- `pose_stream`: n_total, start_robot (the unmodified arm the learner starts from), eq515
  (measure the decomposition's distance from the form of Eq. 5.15, `eq515_form`).

Every learner fits the X, Y of the batch schedule unchanged: a `Decomposition` learns the
concatenated constrained sets by its `fit`. `prepare` fills what the data decides: the lattice
(nodes_per_dim, span) of PSOM learners, the number of Gaussians of GMR learners (`gaussians`),
for a single network and for every part of a decomposition.

Errors are Euclidean position errors in mm on noise-free tests uniform in Θ_intra(δ); the test
points depend on (robot, link_mm, δ, n_test) and the repetition only, so both networks and every
k are measured on the same points.
"""
from __future__ import annotations

import copy
import functools
import math

import numpy as np

import learners
import robots
from learners.decomposition import Decomposition, independent_exploration, part_lengths
from learners.kbm.pose import pose_targets
from robots.dh import THESIS_CHAINS, build_dh_spec, thesis_chain

from suite.data import Data, TestSet, reads, reads_robot, robot_options
from suite.data.kinematics import errors_mm
from suite.sampling import sample_intra

QUANTITY, UNIT = "position error", "mm"
NETWORKS = ("single", "decomposition")


# -- the body -----------------------------------------------------------------------------------

@functools.lru_cache(maxsize=16)
def _chain(name: str, link_mm: float | None, ee: str | None = None,
           meshes: str = "load") -> robots.Robot:
    if link_mm is None:
        return robots.load(name, ee=ee, meshes=meshes)
    if name not in THESIS_CHAINS:
        raise robots.RobotError(f"link_mm={link_mm:g} rebuilds a thesis chain (Eq. 6.1) with other "
                                f"link lengths; robot must be one of {', '.join(THESIS_CHAINS)}, "
                                f"got {name!r}")
    links = thesis_chain(THESIS_CHAINS[name], a=float(link_mm) / 1000.0)
    return robots.Robot(build_dh_spec(links, f"{name}_a{link_mm:g}mm"), ee=ee)


@functools.lru_cache(maxsize=16)
def body(name: str, link_mm: float | None = None, tool_mm: float = 0.0,
         joint_offsets_deg: tuple = (), ee: str | None = None,
         meshes: str = "load") -> robots.Robot:
    """The robot a cell describes: a named robot (or the thesis chain with links of link_mm),
    with a tool of tool_mm (Eq. 6.6) and encoder offsets; its end point `ee` and asset files
    `meshes` (`robots.load`)."""
    out = _chain(name, link_mm, ee, meshes)
    if tool_mm:
        out = robots.with_tool(out, tool_mm / 1000.0)
    if joint_offsets_deg:
        offsets = np.broadcast_to(np.radians(np.asarray(joint_offsets_deg, float)), (out.n_dof,))
        out = robots.with_joint_offsets(out, offsets)
    return out


def body_of(p: dict, true: bool = True) -> robots.Robot:
    """The true body of a cell's parameters (true=False: the start body, start_robot, with the
    same link lengths and no deformation)."""
    link = p.get("link_mm")
    link = None if link is None else float(link)
    if not true:
        return body(p["start_robot"], link, **robot_options(p, p["start_robot"]))
    offsets = p.get("joint_offsets_deg") or ()
    offsets = tuple(offsets) if isinstance(offsets, (tuple, list)) else (float(offsets),)
    return body(p["robot"], link, float(p.get("tool_mm") or 0.0), offsets, **robot_options(p))


# -- layout and tests ---------------------------------------------------------------------------

def network_of(p: dict, n_dof: int):
    """(network, part lengths or None); a bad layout raises DecompositionError naming it."""
    network = p.get("network", "decomposition")
    if network not in NETWORKS:
        raise ValueError(f"network must be one of {', '.join(NETWORKS)}, got {network!r}")
    if network == "single":
        return network, None
    return network, part_lengths(n_dof, p.get("split"), p.get("parts"))


def check_params(p: dict) -> None:
    """The layout must fit the robot (split in 1 ... d-1, parts dividing the chain): a named
    error before any cell runs (Protocol.validate)."""
    part_lengths(body_of(p).n_dof, p.get("split"), p.get("parts"))


def _tests(cell, truth_body) -> dict[str, TestSet]:
    p = cell.p
    rng = cell.rng("test", p["robot"], p.get("link_mm"), p["delta_deg"], p["n_test"])
    Qt = sample_intra(rng, int(p["n_test"]), truth_body.n_dof, math.radians(p["delta_deg"]))
    return {"intra": TestSet(Qt, truth_body.fk(Qt))}


def _range_mm(tests) -> float:
    truth = next(iter(tests.values())).truth
    return float(np.linalg.norm(truth.max(axis=0) - truth.min(axis=0)) * 1000.0)


def _columns(p, n_dof, lengths) -> dict:
    return {"n_dof": n_dof, "n_parts": 1 if lengths is None else len(lengths),
            "lengths": "-".join(map(str, lengths or (n_dof,)))}


# -- what the data decides of a learner -----------------------------------------------------------

def gaussians(n_samples: int, p: dict) -> int:
    """Number of Gaussians for n_samples: proportional to the samples (thesis section 6.3.1),
    one per `samples_per_gaussian`, between 1 and `max_gaussians`."""
    k = round(n_samples / float(p["samples_per_gaussian"]))
    return int(min(max(k, 1), int(p.get("max_gaussians", 10**9)), n_samples))


def _fill(model, values: dict):
    """Set the parameters in `values` that the model has (others are left alone)."""
    if not hasattr(model, "get_params"):
        return model
    own = model.get_params(deep=False)
    fill = {k: v for k, v in values.items() if k in own}
    return model.set_params(**fill) if fill else model


def _layout(model, lengths, learner: str):
    """A decomposition learns the protocol's layout: filled in when the learner leaves split and
    parts unset, else it must agree."""
    if lengths is None:
        raise ValueError(f"learner {learner!r} is a decomposition, but network='single' gives "
                         f"one network's data (positions); use network='decomposition'")
    if model.split is None and model.parts is None:
        return model.set_params(parts=tuple(lengths))
    own = part_lengths(sum(lengths), model.split, model.parts)
    if tuple(own) != tuple(lengths):
        raise ValueError(f"learner {learner!r} splits the chain into {own}, the protocol's data "
                         f"into {tuple(lengths)} (its split/parts)")
    return model


def _preparer(lengths, per_part, learner: str):
    """prepare(model): the layout of a decomposition, and `per_part(j)` -> parameters of part j
    (j = None: a single network) filled into the learner or into every inner learner."""
    def prepare(model):
        if not isinstance(model, Decomposition):
            return _fill(model, per_part(None))
        _layout(model, lengths, learner)
        inner = model.inner if isinstance(model.inner, (tuple, list)) else [model.inner] * len(lengths)
        if len(inner) != len(lengths):
            return model  # the decomposition names the mismatch when it fits
        parts = [learners.create(s) if isinstance(s, str) else copy.deepcopy(s) for s in inner]
        return model.set_params(inner=tuple(_fill(part, per_part(j))
                                            for j, part in enumerate(parts)))
    return prepare


def partial_chains(tests, n_show: int = 200):
    """model -> {"partial_chains": {"tips": (m, n_show, 3)}}: where the products n_1 ... n_j of a
    decomposition's learned parts put the tip of the first j partial chains (m, n_show, 3 in m),
    at the first n_show test configurations; nothing for one network."""
    Q = next(iter(tests.values())).X[:n_show]

    def measure(model) -> dict:
        if not hasattr(model, "predict_parts"):
            return {}
        T = np.broadcast_to(np.eye(4), (len(Q), 4, 4)).copy()
        tips = []
        for A in model.predict_parts(Q):
            T = T @ A
            tips.append(T[:, :3, 3].copy())
        return {"partial_chains": {"tips": np.stack(tips)}}
    return measure


def eq515_form(tests, truth, lengths, start=lambda: None, n_show: int = 300):
    """model -> columns measuring how far a two-part decomposition is from the form Eq. 5.15
    says concurrent learning converges to, n_1(ξ) = k_1(ξ) C^-1 and n_2(μ) = C k_2(μ) with one
    constant C (thesis l. 2365-2405): on the first n_show test configurations, ε_1(ξ) =
    k(ξ, 0)^-1 n_1(ξ) and ε_2(μ) = n_2(μ) k(0, μ)^-1 (Eq. 5.16/5.17; the true body's k(ξ, 0)
    and k(0, μ) are its partial kinematics up to constant factors, which leave constancy as it
    is) are constant under that form. Columns: eps1_dev_mm, eps2_dev_mm (mean distance of ε's
    translation from its mean over the configurations), eps1_rot_dev, eps2_rot_dev (the same
    of the 3x3 blocks, Frobenius), eq515_pos_err_mm (the product's mean position error there)
    and eq515_ratio, the larger translation deviation over that error. Before the first
    sample the model is `start()` (the learner's starting decomposition). Nothing for one
    network or other layouts."""
    test = next(iter(tests.values()))
    Q, truth_pos = test.X[:n_show], test.truth[:n_show]
    if lengths is None or len(lengths) != 2:
        return lambda model: {}
    l1 = lengths[0]
    Q_xi, Q_mu = Q.copy(), Q.copy()
    Q_xi[:, l1:] = 0.0
    Q_mu[:, :l1] = 0.0
    K_xi_inv = np.linalg.inv(truth.fk_pose(Q_xi))
    K_mu_inv = np.linalg.inv(truth.fk_pose(Q_mu))

    def dev(E):
        t, R = E[:, :3, 3], E[:, :3, :3]
        return (float(np.linalg.norm(t - t.mean(axis=0), axis=1).mean() * 1000.0),
                float(np.linalg.norm(R - R.mean(axis=0), axis=(1, 2)).mean()))

    def measure(model) -> dict:
        if not hasattr(model, "parts_"):
            model = start()
        if not hasattr(model, "predict_parts"):
            return {}
        n1, n2 = model.predict_parts(Q)
        (d1, r1), (d2, r2) = dev(K_xi_inv @ n1), dev(n2 @ K_mu_inv)
        err = float(np.linalg.norm(model.predict(Q) - truth_pos, axis=1).mean() * 1000.0)
        return {"eps1_dev_mm": d1, "eps2_dev_mm": d2, "eps1_rot_dev": r1, "eps2_rot_dev": r2,
                "eq515_pos_err_mm": err, "eq515_ratio": max(d1, d2) / err if err else math.inf}
    return measure


# -- data functions -----------------------------------------------------------------------------

def _lattice(k: int, delta: float, n_dof: int) -> np.ndarray:
    g = np.linspace(-delta, delta, k)
    idx = np.indices((k,) * n_dof, dtype=np.int8).reshape(n_dof, -1)[::-1].T
    return g[idx]


# the optional parameters of `body_of` and `network_of`
LAYOUT = ("link_mm", "joint_offsets_deg", "tool_mm", "network", "split", "parts")


@reads_robot()
@reads(*LAYOUT)
def lattice(cell) -> Data:
    """Fig. 6.11-6.13, Table 6.1: the robot moved over a regular lattice of k nodes per joint
    over [-δ, δ]: one network observes the k^d lattice points (positions); a decomposition the
    k^l lattice of each part with the other joints at the reference (poses), m·k^l samples.
    The reference θ~ is the central lattice node (0 for odd k, the node above 0 for even k), so
    it is observed in every set, as Alg. 14 and 15 visit it."""
    p = cell.p
    truth = body_of(p)
    k, delta = int(p["nodes_per_dim"]), math.radians(p["delta_deg"])
    network, lengths = network_of(p, truth.n_dof)
    if network == "single":
        X = _lattice(k, delta, truth.n_dof)
        Y = truth.fk(X)
    else:
        # The reference θ~ is the lattice node at (or just above) the centre: Alg. 15 observes
        # k(θ~) (its line 1), and on a lattice that observation is a node of every set.
        ref = np.full(truth.n_dof, np.linspace(-delta, delta, k)[k // 2])
        sets = independent_exploration(truth, None, None, None, delta, ref, parts=lengths, grid=k)
        X, Y = np.vstack(sets.X_sets), pose_targets(np.vstack(sets.Y_sets))
    tests = _tests(cell, truth)
    prepare = _preparer(lengths, lambda j: {"nodes_per_dim": k, "span": delta}, cell.learner)
    return Data(X, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=_range_mm(tests),
                columns=_columns(p, truth.n_dof, lengths), prepare=prepare,
                model_artifacts=partial_chains(tests))


@reads_robot()
@reads(*LAYOUT, "max_gaussians")
def random_poses(cell) -> Data:
    """Fig. 6.14: as `lattice`, but the same numbers of samples drawn uniformly from Θ_intra(δ)
    (k^d for one network; k^l per part with the other joints at the reference θ~ = 0, plus the
    observation of k(θ~) of Alg. 15, line 1: m·k^l + 1); GMR learners get `gaussians(n)`
    components for the n samples each network learns from."""
    p = cell.p
    truth = body_of(p)
    k, delta = int(p["nodes_per_dim"]), math.radians(p["delta_deg"])
    network, lengths = network_of(p, truth.n_dof)
    rng = cell.rng("train", p["robot"], p.get("link_mm"), p["delta_deg"], network, k)
    if network == "single":
        X = sample_intra(rng, k**truth.n_dof, truth.n_dof, delta)
        Y = truth.fk(X)
        counts = [len(X)]
    else:
        sets, lo = [np.zeros((1, truth.n_dof))], 0  # k(θ~) observed once (Alg. 15, line 1)
        for l in lengths:  # part j's joints move, the others stand at the reference 0
            Q = np.zeros((k**l, truth.n_dof))
            Q[:, lo:lo + l] = sample_intra(rng, k**l, l, delta)
            sets.append(Q)
            lo += l
        X = np.vstack(sets)
        Y = pose_targets(truth.fk_pose(X))
        counts = [len(s) + 1 for s in sets[1:]]  # each set learns the reference too
    tests = _tests(cell, truth)
    prepare = _preparer(lengths, lambda j: {"n_components": gaussians(counts[j or 0], p)},
                         cell.learner)
    cols = _columns(p, truth.n_dof, lengths)
    cols["n_gaussians"] = "-".join(str(gaussians(c, p)) for c in counts)
    return Data(X, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=_range_mm(tests),
                columns=cols, prepare=prepare, model_artifacts=partial_chains(tests))


@reads_robot()
@reads(*LAYOUT, "eq515")
def pose_stream(cell) -> Data:
    """Fig. 6.15-6.17: a stream of n_total noise-free samples of Θ_intra(δ) from the deformed
    arm (tool_mm, joint_offsets_deg), poses for a decomposition, positions for one network; the
    tests measure the deformed arm. The learner starts from the unmodified arm (start_robot): a
    `Decomposition` from its own `init` (its `initial_estimator`); a lattice learner (PSOM) is
    fitted here on the start arm's lattice of its own nodes; the row at 0 samples is that start.
    """
    p = cell.p
    truth, start_body = body_of(p), body_of(p, true=False)
    if start_body.n_dof != truth.n_dof:
        raise ValueError(f"start_robot {p['start_robot']!r} has {start_body.n_dof} joints, robot "
                         f"{p['robot']!r} {truth.n_dof}")
    network, lengths = network_of(p, truth.n_dof)
    n_total, delta = int(p["n_total"]), math.radians(p["delta_deg"])
    rng = cell.rng("stream", p["robot"], p.get("tool_mm"), str(p.get("joint_offsets_deg")),
                   p["delta_deg"], n_total)
    X = sample_intra(rng, n_total, truth.n_dof, delta)
    Y = truth.fk(X) if network == "single" else pose_targets(truth.fk_pose(X))
    tests = _tests(cell, truth)
    started = {}

    def prepare(model):
        if isinstance(model, Decomposition):
            if model.init is None:
                raise ValueError(f"learner {cell.learner!r}: a decomposition learning from a "
                                 f"stream needs init='robot:{p['start_robot']}' (the arm before "
                                 f"the deformation)")
            if model.init != f"robot:{p['start_robot']}" or p.get("link_mm") is not None:
                raise ValueError(f"learner {cell.learner!r} starts from init={model.init!r}, the "
                                 f"protocol's arm before the deformation is start_robot="
                                 f"{p['start_robot']!r}{' with other links' if p.get('link_mm') else ''}")
            _layout(model, lengths, cell.learner)
            started["model"] = model.initial_estimator(truth.n_dof)
        elif hasattr(model, "get_params") and "nodes_per_dim" in model.get_params(deep=False):
            k, span = int(model.nodes_per_dim), float(model.span)
            Q0 = _lattice(k, span, truth.n_dof)
            model.fit(Q0, start_body.fk(Q0))
            started["model"] = copy.deepcopy(model)
        return model

    def start(Q):
        if "model" in started:
            return started["model"].predict(Q)
        return start_body.fk(Q)  # any other learner: measured against the unmodified arm

    cols = _columns(p, truth.n_dof, lengths)
    # eq515: the decomposition's distance from the form of Eq. 5.15 at every checkpoint
    measure = (eq515_form(tests, truth, lengths, lambda: started.get("model"))
               if p.get("eq515") else None)
    return Data(X, Y, tests, QUANTITY, UNIT, errors_mm, noise=0.0, range=_range_mm(tests),
                columns=cols, prepare=prepare, start=start, model_columns=measure)
