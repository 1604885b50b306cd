"""The data functions of chapter 7, named by its protocols: `trials` (Tables 7.1-7.6, Figs.
7.1, 7.3, 7.4) and `joint_validation` (Fig. 7.5), with their helpers: the test splits of a
recording, the fill words a cell measures, the arrays of the figures.

Both read the recording `simulation.recording_of` gives a cell: the surrogate's trials, or the
file of `--data` (`recording`). Errors are Euclidean, in mm, against the ground truth (motion
capture registered onto the vision).
"""
from __future__ import annotations

import inspect
import itertools
from pathlib import Path

import mujoco
import numpy as np

import learners
import robots
from robots import armar3
from suite.data import (DATA_PATH, Data, TestSet, checks, measures, reads, reads_files,
                        reads_robot)
from suite.ik import resolved_rate_ik
from suite.metrics import euclidean_errors
from suite.protocol import UsageError

from . import physics
from .adapters import CHANNELS, Pretrained, cached_fk_net
from .recording import (N_DOF, N_LEARN, Recording, RecordingError, problems_error,
                        read_columns, allow_extra_columns, load_recording, n_learn_of,
                        read_recording_bytes, robot_of)
from .sensors import SURROGATE, inbuilt_fk, real_arm
from .simulation import SURROGATE_PARAM, recording_of, simulated, surrogate_of

QUANTITY, UNIT = "position error", "mm"


def errors_mm(pred, truth):
    """Euclidean errors in mm of the predictions that exist: a row of NaN is a query the
    learner could not answer (an LWPR miss) and is left out, as the thesis's Table 7.3 does."""
    pred, truth = np.asarray(pred, float), np.asarray(truth, float)
    if pred.shape != truth.shape:
        raise ValueError(f"prediction shape {pred.shape} differs from truth {truth.shape}")
    hit = np.isfinite(pred).all(axis=1) if pred.ndim == 2 else np.isfinite(pred)
    if not hit.any():
        return np.array([np.nan])
    return euclidean_errors(pred[hit], truth[hit], 1000.0)


def thin(idx: np.ndarray, cap) -> np.ndarray:
    """At most `cap` indices, evenly spread (smoke runs); all when cap is None."""
    if cap is None or len(idx) <= int(cap):
        return idx
    return idx[np.linspace(0, len(idx) - 1, int(cap)).round().astype(int)]


def _fills(rec, learn, coord_noise_m, robot=None, p=None) -> dict:
    """The fill words (`learners.fill`) a chapter-7 cell measures, from its training data and
    the nominal model `robot` (its joint ranges; default the ARMAR-IIIb)."""
    robot = robot or robots.load(armar3.NAME)
    limits = robot.joint_ranges
    model = nominal_fk(rec, robot, p or {})
    return {"measured-noise": float(coord_noise_m.mean()),
            "measured-noise-max": float(coord_noise_m.max()),
            "measured-noise-per-coordinate": coord_noise_m.copy(),
            "inbuilt-fk": lambda params: cached_fk_net(rec, learn, params.get("alpha"), model),
            "joint-range": limits[:, 1] - limits[:, 0],
            "cell-robot": str((p or {}).get("robot") or armar3.NAME)}


def nominal_fk(rec: Recording, robot, p: dict):
    """(name, fk, joint ranges) of the inbuilt FK a cell's δ-rule starts from: the surrogate's
    (the nominal ARMAR-IIIb at its FK point, sensors.SURROGATE["fk_point_m"] or the cell's), the
    nominal model `robot` of a recording without fk columns; None for a recording with fk
    columns (its FK is known only where it was recorded)."""
    if rec.source == "simulated" and surrogate_of(p) == "physics":
        return (f"{armar3.NAME}@physics", physics.nominal_arm().fk, robot.joint_ranges)
    if rec.source == "simulated":
        point = tuple(float(v) for v in p.get("fk_point_m", SURROGATE["fk_point_m"]))
        return (f"{armar3.NAME}@{point}", inbuilt_fk(point).fk, robot.joint_ranges)
    if rec.fk_recorded:
        return None
    return (robot.name, robot.fk, robot.joint_ranges)


def _prepare(p, rec, seed):
    def prepare(model):
        if "return_misses" in inspect.signature(model.predict).parameters:
            init = None
            if p.get("lwpr_init") == "fk-all":
                every = int(p.get("lwpr_init_every", 1))
                init = (rec.Q[::every], rec.fk[::every])
            return Pretrained(model, init, seed)
        return model
    return prepare


# ---------------------------------------------------------------------------- data functions

@measures("measured-noise", "measured-noise-max", "measured-noise-per-coordinate",
          "inbuilt-fk", "joint-range", "cell-robot")
@reads_robot()
@reads("n_learn", "max_eval", "lwpr_init", "lwpr_init_every", "describe", "overview_samples",
       "excerpt", "allow_extra_columns", "robot", "surrogate", *SURROGATE, *physics.SETTABLE)
@checks({k: physics.rule(k) for k in physics.SETTABLE})
@reads_files(DATA_PATH)
def trials(cell) -> Data:
    """The data of Tables 7.1-7.6.

    Learning (a `train_trial` k): X, Y = joint angles and vision of T_L^k; test splits "T<j>":
    T_E^k for j = k, the whole trial j otherwise; "train": T_L^k itself (Table 7.6); the truth is
    the ground truth. Parameters: data_path (a recording file, `recording`: checked before any
    cell, the cell keyed by its contents), allow_extra_columns (false), n_learn (5,000),
    max_eval (at most this many test samples per split, evenly spread; smoke runs),
    lwpr_init="fk-all" (Table 7.6: LWPR first learns the
    inbuilt FK at the configurations of all trials, every lwpr_init_every-th of them). Learner
    parameters given as fill words (`learners.fill`): 'measured-noise-max' becomes the largest
    of the three per-coordinate means |vision - truth| of the training data (PLS-1's e_max, m),
    'measured-noise' their mean, 'measured-noise-per-coordinate' the three means, one per
    output, 'inbuilt-fk' the control net of `adapters.cached_fk_net` (δ-rule init: the
    nominal model's FK fitted over its whole joint box; `nominal_fk`),
    'joint-range' the range of each joint's limits (LWPR's norm_in: "the expected variation" of
    the inputs, as the library's documentation advises), 'cell-robot' the nominal model's name
    or path (parameter robot, default the ARMAR-IIIb left arm: calib's robot).

    A recorded channel (learner `adapters.Observed`): its values as test inputs, the ground
    truth as truth; splits "all" (Euclidean), "x", "y", "z" (absolute coordinate errors) over
    all samples, and "T<j>" (trial j). With `describe`, columns measuring the trials' coverage and
    the arrays of Figs. 7.3/7.4 as artifacts.
    """
    p = cell.p
    rec = recording_of(p, cell.seed, cell.file_digest("data_path"))
    n_learn = n_learn_of(p)
    cap = p.get("max_eval")
    spec = learners.parse_spec(cell.learner)
    if spec.name.endswith(":Observed"):
        return _channel_data(cell, rec, spec.params.get("channel", "vision"), n_learn, cap)
    k = rec.label(p["train_trial"])
    learn = rec.learn(k, n_learn)
    tests = {}
    for split in p["splits"]:
        idx = split_index(rec, split, k, n_learn, cap)
        tests[split] = TestSet(rec.Q[idx], rec.mocap[idx])
    diff = rec.vision[learn] - rec.mocap[learn]
    coord_noise_m = np.abs(diff).mean(axis=0)  # per coordinate; the pooled reading is its max
    data = Data(rec.Q[learn], rec.vision[learn], tests, QUANTITY, UNIT, errors_mm,
                noise=float(np.linalg.norm(diff, axis=1).mean() * 1000.0),
                range=float(np.linalg.norm(np.ptp(rec.mocap[learn], axis=0)) * 1000.0),
                columns={"coord_noise_mm": float(coord_noise_m.max()) * 1000.0, "n_dof": rec.Q.shape[1],
                         "source": rec.source},
                fills=_fills(rec, learn, coord_noise_m, robot_of(p), p),
                prepare=_prepare(p, rec, cell.seed),
                # LWPR leaves queries without a trustworthy receptive field unanswered (NaN):
                # the tables count them as misses (Table 7.3), the metric scores the rest
                allows_misses=True)

    def measured(model) -> dict:
        out = {}
        if hasattr(model, "misses"):
            out["n_rfs"] = float(np.mean(model.n_receptive_fields_))
            out.update({f"miss_pct_{s}": model.misses(t.X) for s, t in tests.items()})
        return out

    data.model_columns = measured
    return data


def split_index(rec: Recording, split: str, train_trial: int | None, n_learn: int = N_LEARN,
                cap=None) -> np.ndarray:
    """Indices of a test split: "train" (T_L^k), "T<j>" (T_E^j when j is the training trial,
    else the whole trial j), "all", "x", "y", "z" (every sample); at most `cap`, evenly spread."""
    if split == "train":
        idx = rec.learn(train_trial, n_learn)
    elif split in ("all", "x", "y", "z"):
        idx = np.arange(len(rec.trial))
    else:
        j = rec.label(split.removeprefix("T"))
        idx = rec.evaluate(j, n_learn) if j == train_trial else rec.of(j)
    return thin(idx, cap)


def _channel_data(cell, rec: Recording, channel: str, n_learn: int, cap) -> Data:
    if channel not in CHANNELS:
        raise ValueError(f"channel must be one of {', '.join(CHANNELS)}, got {channel!r}")
    values = getattr(rec, channel)
    tests = {}
    for split in cell.p["splits"]:
        idx = split_index(rec, split, None, n_learn, cap)
        cols = slice(None) if split == "all" or split.startswith("T") \
            else slice("xyz".index(split), "xyz".index(split) + 1)
        tests[split] = TestSet(values[idx][:, cols], rec.mocap[idx][:, cols])
    diff = rec.vision - rec.mocap
    mine = np.abs(values - rec.mocap).mean(axis=0)
    data = Data(values, rec.mocap, tests, QUANTITY, UNIT, errors_mm,
                noise=float(np.linalg.norm(diff, axis=1).mean() * 1000.0),
                range=float(np.linalg.norm(np.ptp(rec.mocap, axis=0)) * 1000.0),
                columns={"coord_noise_mm": float(np.abs(diff).mean() * 1000.0), "n_dof": rec.Q.shape[1],
                         "x_over_yz": float(mine[0] / max(mine[1], mine[2])),
                         "source": rec.source})
    if rec.source == "simulated" and channel == "fk":
        data.columns.update(_elbow_share(rec, cell.p))
    if rec.source == "simulated" and surrogate_of(cell.p) == "physics" and channel != "fk":
        data.columns.update(physics.dropped_columns(rec))
    if cell.p.get("describe"):
        data.columns.update(coverage(rec, robot_of(cell.p)))
        data.artifacts = {"trials": overview(rec, int(cell.p.get("overview_samples", 8000))),
                          "excerpt": excerpt(rec, **dict(cell.p.get("excerpt", {})))}
    return data


def _elbow_share(rec: Recording, p: dict) -> dict:
    """The inbuilt FK's mean error (mm) against the ground truth with the elbow encoder's offset
    removed (a surrogate knows it: physics.PARAMETERS["elbow_offset_deg"], or the calibrated
    one's sensors.SURROGATE["offsets_deg"], or the cell's), and that error's ratio to the FK's own (thesis l. 2977: the elbow's offset is
    'responsible for the majority of the errors')."""
    elbow = np.zeros(rec.Q.shape[1])
    if surrogate_of(p) == "physics":
        elbow[3] = np.radians(physics.arm_offsets_deg(physics.of_cell(p))[3])
        fixed = physics.nominal_arm().fk(rec.Q + elbow)
    else:   # the calibrated surrogate's offsets and its inbuilt FK point
        prm = {**SURROGATE, **{k: p[k] for k in SURROGATE if k in p}}
        elbow[3] = np.radians(prm["offsets_deg"][3])
        fixed = inbuilt_fk(tuple(prm["fk_point_m"])).fk(rec.Q + elbow)
    own = np.linalg.norm(rec.fk - rec.mocap, axis=1).mean() * 1000.0
    without = np.linalg.norm(fixed - rec.mocap, axis=1).mean() * 1000.0
    return {"fk_no_elbow_mm": float(without), "fk_no_elbow_ratio": float(without / own)}


def coverage(rec: Recording, robot=None) -> dict:
    """How much of the joint box each trial covers (mean over joints of its angle span in % of
    the joint's range) and how much the trials' hand bounding boxes overlap (intersection over
    union of the boxes, %); joint ranges of the nominal model `robot` (default ARMAR-IIIb)."""
    lim = (robot or robots.load(armar3.NAME)).joint_ranges
    out, boxes = {}, {}
    for k in rec.trials:
        idx = rec.of(k)
        out[f"span_pct_T{k}"] = float(100.0 * np.mean(np.ptp(rec.Q[idx], axis=0) /
                                                      (lim[:, 1] - lim[:, 0])))
        boxes[k] = (rec.mocap[idx].min(axis=0), rec.mocap[idx].max(axis=0))
    for a, b in itertools.combinations(rec.trials, 2):
        lo = np.maximum(boxes[a][0], boxes[b][0])
        hi = np.minimum(boxes[a][1], boxes[b][1])
        inter = float(np.prod(np.clip(hi - lo, 0.0, None)))
        vol = [float(np.prod(boxes[k][1] - boxes[k][0])) for k in (a, b)]
        out[f"box_iou_pct_{a}{b}"] = 100.0 * inter / (vol[0] + vol[1] - inter)
    if {1, 2, 3} <= set(rec.trials):
        out["span_ratio_1_23"] = out["span_pct_T1"] / max(out["span_pct_T2"], out["span_pct_T3"])
        out["box_iou_23_over_1x"] = out["box_iou_pct_23"] / max(out["box_iou_pct_12"],
                                                                 out["box_iou_pct_13"], 1e-9)
    return out


def overview(rec: Recording, n: int = 8000) -> dict:
    """Fig. 7.3's arrays: every trial's joint angles and hand positions (ground truth), at most
    n samples in all (evenly spread within each trial)."""
    share = {k: len(rec.of(k)) / len(rec.trial) for k in rec.trials}
    idx = np.concatenate([thin(rec.of(k), max(2, int(n * share[k]))) for k in rec.trials])
    return {"trial": rec.trial[idx], "index": idx, "Q": rec.Q[idx], "mocap": rec.mocap[idx]}


def excerpt(rec: Recording, trial: int = 2, start_s: float = 60.0, length_s: float = 40.0) -> dict:
    """Fig. 7.4's arrays: time, vision, motion capture and FK of one stretch of a trial (of a
    recording without that trial: its second, or only, trial)."""
    labels = [str(k) for k in rec.trials]
    trial = rec.label(trial) if str(trial) in labels else rec.trials[min(1, len(labels) - 1)]
    idx = rec.of(trial)
    t = rec.time[idx] - rec.time[idx][0]
    sel = idx[(t >= start_s) & (t < start_s + length_s)]
    return {"time": rec.time[sel], "vision": rec.vision[sel], "mocap": rec.mocap[sel],
            "fk": rec.fk[sel]}


# ---------------------------------------------------------------------------- Fig. 7.5

MARKER_PLACEMENT_M = 0.006  # std of the real link markers around their places in the model


def link_markers(robot, Q: np.ndarray, names: list[str], displacement=None) -> np.ndarray:
    """Positions (n, len(names) * 3) of the robot's sites `names` at joint angles Q, each moved
    by displacement[i] (m, in its body's frame) when given."""
    m = robot.model
    d = mujoco.MjData(m)
    ids = [m.site(s).id for s in names]
    out = np.empty((len(Q), len(ids), 3))
    for i, q in enumerate(Q):
        d.qpos[robot.qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        out[i] = d.site_xpos[ids]
        if displacement is not None:
            out[i] += np.einsum("kij,kj->ki", d.site_xmat[ids].reshape(-1, 3, 3), displacement)
    return out.reshape(len(Q), -1)


class MarkerModel:
    """The nominal model's motion-capture markers as one predictor of joint angles, with its
    Jacobian, for `suite.ik.resolved_rate_ik` (the tracking software's IK, l. 2975)."""

    def __init__(self, robot, names):
        self.robot, self.names = robot, names
        self._d = mujoco.MjData(robot.model)
        self._ids = [robot.model.site(s).id for s in names]

    def predict(self, Q):
        return link_markers(self.robot, np.atleast_2d(Q), self.names)

    def jacobian(self, Q):
        m, d, r = self.robot.model, self._d, self.robot
        out = np.empty((len(np.atleast_2d(Q)), 3 * len(self._ids), r.n_dof))
        jacp = np.zeros((3, m.nv))
        for i, q in enumerate(np.atleast_2d(Q)):
            d.qpos[r.qpos_adr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            for k, sid in enumerate(self._ids):
                mujoco.mj_jacSite(m, d, jacp, None, sid)
                out[i, 3 * k:3 * k + 3] = jacp[:, r.dof_adr]
        return out


IK_PREFIX = "qik"  # a recording's columns qik1 ... qikN: the joint angles IK found, rad


def ik_columns(n_dof: int = N_DOF) -> list[str]:
    """The columns of a recording that Fig. 7.5 reads beside the format's: qik1 ... qikN."""
    return [f"{IK_PREFIX}{j}" for j in range(1, n_dof + 1)]


def joint_recording(path, allow_extra: bool = False, digest: str | None = None,
                    robot=None) -> tuple[Recording, np.ndarray]:
    """Fig. 7.5's inputs from a recording file: the recording (`recording.load_recording`: format
    and units) and its columns qik1 ... qikN (`ik_columns`), the joint angles (rad, chain order
    as q1 ... qN) that the motion-capture software's IK reconstructed from the markers of the
    arm's links, one row per sample (optional columns of the format, which the tables ignore). A
    file without them or with non-finite values in them raises RecordingError naming them;
    `allow_extra` lets columns beyond the format through; `digest`: the SHA-256 the contents
    must have (`Cell.file_digest`); `robot`: the nominal model the units are checked against
    (`recording.nominal_robot`, default the ARMAR-IIIb)."""
    path = Path(path)
    raw, found = read_recording_bytes(path, digest)
    # the same contents (by digest), so the recording is the one of `raw`
    rec = load_recording(path, robot=robot, allow_extra=allow_extra, digest=found)
    names = ik_columns(rec.Q.shape[1])
    cols = read_columns(path, raw)
    missing = [c for c in names if c not in cols]
    if missing:
        raise problems_error(path, [
            f"missing columns: {', '.join(missing)}; Fig. 7.5 compares the encoders with the "
            "joint angles IK reconstructs from the motion capture's link markers: add them as "
            f"columns {names[0]} ... {names[-1]} (rad, one per joint in the order of q1 ...), or "
            "run it without --data (the surrogate)"])
    Q_ik = np.column_stack([np.asarray(cols[c], dtype=float) for c in names])
    bad = np.flatnonzero(~np.isfinite(Q_ik).all(axis=1))
    if len(bad):
        raise problems_error(path, [f"{len(bad)} rows with NaN or inf values in "
                               f"{names[0]} ... {names[-1]} (data rows "
                               f"{', '.join(str(i + 1) for i in bad[:10])}"
                               f"{' ...' if len(bad) > 10 else ''})"])
    return rec, Q_ik


@reads_robot()
@reads("trial", "start_s", "length_s", "every", "ik_iter", "allow_extra_columns", "robot",
       SURROGATE_PARAM, *SURROGATE, *physics.SETTABLE)
@checks({k: physics.rule(k) for k in physics.SETTABLE})
@reads_files(DATA_PATH)
def joint_validation(cell) -> Data:
    """Fig. 7.5: the encoders' readings against joint angles that IK reconstructs from the
    motion-capture markers of the arm's links (l. 2975-2977), over `length_s` s of `trial` from
    `start_s`, every `every`-th frame. Splits "joint_<j>": |IK - recorded| in degrees; columns
    the signed median shift per joint; artifacts the time series.

    On a recording (`data_path`): its columns qik1 ... qikN are the IK angles
    (`joint_recording`; a file without them is refused naming them). On the surrogate: the real
    arm carries the markers `mocap_<link>_<k>` displaced by MARKER_PLACEMENT_M (seeded) from
    where the nominal model puts them; the motion capture sees them (noise as for the wrist) in
    the torso frame; IK (damped least squares on all markers of the nominal model, warm-started
    from the previous frame) finds the angles."""
    p = cell.p
    trial, window = p.get("trial", 2), (float(p.get("start_s", 0.0)),
                                        float(p.get("length_s", 120.0)), int(p.get("every", 6)))
    if p.get(DATA_PATH):
        rec, Q_ik_all = joint_recording(p[DATA_PATH], allow_extra_columns(p),
                                        cell.file_digest(DATA_PATH), robot_of(p))
        trial = recording_trial(rec, trial)
        sel = excerpt_index(rec, trial, *window)
        if len(sel) == 0:
            raise UsageError(f"trial {trial} of the recording has no samples from "
                             f"{window[0]:g} s for {window[1]:g} s (start_s, length_s)")
        return _joint_data(rec.time[sel], rec.Q[sel], Q_ik_all[sel], rec.source)
    trial = int(trial)
    prm = {**SURROGATE, **{k: p[k] for k in SURROGATE if k in p}}
    if surrogate_of(p) == "physics":   # its arm's offsets and marker; its marker noise
        own = physics.parameters(physics.of_cell(p))
        prm = {**prm, "offsets_deg": tuple(physics.arm_offsets_deg(own)),
               "marker_shift_m": tuple(own["marker_shift_m"]),
               "mocap_noise_m": own["mocap_noise_m"]}
        rec = physics.simulated(cell.seed, **physics.of_cell(p))
    else:
        rec = simulated(cell.seed, **{k: p[k] for k in SURROGATE if k in p})
    sel = excerpt_index(rec, trial, *window)
    Q = rec.Q[sel]
    nominal = robots.load(armar3.NAME, site="wrist_marker")
    names = [f"mocap_{link}_{k}" for link in armar3.LINKS for k in (1, 2, 3)]
    rng = cell.rng("markers")
    shift = rng.normal(0.0, MARKER_PLACEMENT_M, (len(names), 3))
    real = real_arm(tuple(prm["offsets_deg"]), tuple(prm["marker_shift_m"]))
    seen = link_markers(real, Q, names, shift)
    seen += rng.normal(0.0, float(prm["mocap_noise_m"]), seen.shape)
    model = MarkerModel(nominal, names)
    lim = nominal.joint_ranges
    Q_ik = np.empty_like(Q)
    q = Q[0].copy()
    for i, target in enumerate(seen):
        q, _ = resolved_rate_ik(model, target, q, lim, damping=1e-3, max_step=0.2, tol=1e-7,
                                max_iter=int(p.get("ik_iter", 25)))
        Q_ik[i] = q
    data = _joint_data(rec.time[sel], Q, Q_ik, "simulated")
    data.artifacts["joints"]["offsets_deg"] = np.asarray(prm["offsets_deg"], float)
    return data


def recording_trial(rec: Recording, trial, given: bool = True):
    """The trial of a recording Fig. 7.5 shows: `trial` (`--set trial=LABEL`), else UsageError
    naming the trials; when the trial is not `given` (the thesis's 2 by default), a recording
    without it shows its second, or only, trial (as `excerpt`)."""
    labels = [str(k) for k in rec.trials]
    if not given and str(trial) not in labels:
        return rec.trials[min(1, len(labels) - 1)]
    try:
        return rec.label(trial)
    except UsageError as exc:
        raise UsageError(f"{exc}; choose one with --set trial=LABEL") from None


def _joint_data(time, Q, Q_ik, source: str) -> Data:
    """Fig. 7.5's data from the recorded angles Q and the IK angles Q_ik (rad) at `time`."""
    n_dof = Q.shape[1]
    diff = np.degrees(Q_ik - Q)
    tests = {f"joint_{j + 1}": TestSet(np.degrees(Q_ik[:, j:j + 1]), np.degrees(Q[:, j:j + 1]))
             for j in range(n_dof)}
    shift_deg = np.median(diff, axis=0)
    absdiff = np.abs(diff).mean(axis=0)
    columns = {f"shift_deg_{j + 1}": float(shift_deg[j]) for j in range(n_dof)}
    columns.update({"lateral_over_proximal": float(absdiff[4:].mean() / absdiff[:3].mean()),
                    "n_dof": n_dof, "source": source})
    data = Data(np.degrees(Q_ik), np.degrees(Q), tests, "joint angle difference", "deg",
                lambda pred, truth: euclidean_errors(pred, truth), columns=columns)
    data.artifacts = {"joints": {"time": time, "recorded": Q, "ik": Q_ik}}
    return data


def excerpt_index(rec: Recording, trial: int, start_s: float, length_s: float, every: int):
    idx = rec.of(trial)
    t = rec.time[idx] - rec.time[idx][0]
    return idx[(t >= start_s) & (t < start_s + length_s)][::every]

