"""Chapter 7 on a simulated ARMAR-IIIb: the sensor surrogate, the three trials, and the data of
Tables 7.1-7.6 and Figs. 7.1-7.5 (thesis l. 2877-3154).

The real recordings are not public, so the chapter runs on a surrogate of them:

- the *real arm* is `robots.armar3_real_arm(offsets, marker_shift)`: the nominal model whose
  encoders read q while the joints stand at q + offsets (the elbow's ~7 deg of l. 2977), with
  the wrist marker displaced;
- the *inbuilt FK* is the nominal model `armar3_left_arm`, predicting the point `fk_point` of
  the hand (in the frame of the hand body `wrist2`): the robot's kinematic model knows neither
  the offsets nor where the coloured marker really sits (l. 2909);
- *stereo vision* projects the real marker into `cam_left`/`cam_right` (pinhole, IMAGE_W x
  IMAGE_H pixels, the model's vertical field of view; cameras verging on the real wrist, placed
  by `robots.armar3.camera_poses`), adds Gaussian pixel noise `pixel_noise_px` to each image
  coordinate and, with probability `outlier_rate`, a gross detection error of `outlier_px`
  pixels in one camera; it triangulates (midpoint of the two rays: the error is largest along
  the depth axis, l. 2957); the head's static model gives the camera poses in the torso frame
  (the head has no joints here, so its calibration error would be one rigid transform, which
  the registration below removes);
- *motion capture* sees the real wrist marker and three torso markers (`mocap_torso_1..3`) in
  its own room frame with `mocap_noise_m` noise, expresses the wrist in the frame the three torso
  markers define, and is registered onto the vision globally over all data by the rigid
  least-squares fit of Besl and McKay (1992) (`register`, SciPy's `Rotation.align_vectors`),
  as l. 2911 describes. The registered motion capture is the ground truth.

The free parameters of the surrogate (SURROGATE) are calibrated so that Table 7.1 comes out
close to the thesis (see `calibration` and tests/test_armar_protocols.py); they are calibration
targets, not claims.

Trials (TRIALS): three recordings of smooth random joint trajectories (clamped cubic splines
through random waypoints, clipped to the joint limits) of 9,907 / 31,684 / 22,353 samples
(Eq. 7.2-7.4). Trial 1 roams most of the joint box at a low sampling rate (4 Hz); trials 2 and 3
stay in a smaller region (nearly the same for both; trial 3 narrower, slower and at 12 Hz
instead of 30 Hz). Waypoints are drawn where the head can see the hand (the two lines of sight
at least MIN_VERGENCE_DEG apart), and each trial's region drifts slowly (TrialSpec.drift), so
that a trial's evaluation part also visits places its learning part did not. The first
N_LEARN = 5,000 samples of each trial are for learning, the rest for evaluation.
Everything is a function of the run's seed; generated trials are cached under
`.cache/armar/` (git-ignored; BODYSCHEMA_CACHE overrides the folder), keyed by the surrogate's
parameters and the seed, written atomically.

Recorded data (`bodyschema run table-7.x --data PATH`, cell parameter `data_path`): one CSV
(or NPZ with the same names as arrays) with one row per sample and the columns

    trial                     1, 2 or 3 (all three present)
    time                      s, strictly increasing within each trial
    q1 ... q7                 encoder readings of the seven left-arm joints, rad, in chain
                              order (shoulder 1, shoulder 2, upper arm, elbow, under arm,
                              wrist 1, wrist 2)
    vision_x, vision_y, vision_z   the hand as stereo vision saw it, torso frame, m
    mocap_x, mocap_y, mocap_z      ground truth (motion capture) in the same torso frame, m:
                              register it first, e.g. with `register(mocap, vision)`
    fk_x, fk_y, fk_z          optional: the inbuilt FK's prediction at q1..q7, m; without them
                              the nominal model's point SURROGATE["fk_point"] is used

Rows are used in file order within a trial; each trial needs more than `n_learn` rows. A file
with missing columns, another joint count, non-finite values or unsorted time raises
`RecordingError` (a `suite.protocol.UsageError`: the command line exits with 2 before anything
is written) listing every problem. `write_recording` writes this format.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import robots
from robots import armar3

from suite.data import Data, TestSet
from suite.io import atomic_path
from suite.metrics import euclidean_errors
from suite.protocol import Protocol, Scale, UsageError

QUANTITY, UNIT = "position error", "mm"
N_DOF = 7
N_LEARN = 5000
IMAGE_W, IMAGE_H = 640, 480
CACHE_VERSION = 1

# The surrogate's free parameters, calibrated against Table 7.1 (values in `calibration`).
SURROGATE = {
    "pixel_noise_px": 1.8,          # std of each image coordinate, both cameras
    "outlier_rate": 0.002,          # share of frames with a gross detection error
    "outlier_px": (3.0, 20.0),        # its size in one camera's image (uniform, random sign)
    "offsets_deg": armar3.REAL_OFFSETS_DEG,   # encoder offsets of the real arm
    "marker_shift_m": armar3.REAL_MARKER_SHIFT,  # real marker vs nominal, wrist2 frame
    "fk_point_m": (-0.112, -0.064, -0.078),  # the point the inbuilt FK predicts, wrist2 frame
    "head_jitter_deg": 0.5,          # per-frame error of the head's pose (see head_jitter)
    "head_offset_m": (0.024, 0.002, 0.054),  # error of the head's static model (translation)
    "head_tilt_deg": 0.0,            # ... and its tilt about the neck's x axis
    "mocap_noise_m": 0.0003,        # std per coordinate of a motion-capture marker
}
# Where the motion-capture room frame sees the torso: a rotation about z and a translation.
MOCAP_YAW_DEG, MOCAP_ORIGIN = 117.0, (2.10, -0.40, 1.05)


@dataclass(frozen=True)
class TrialSpec:
    n: int                 # samples
    rate_hz: float         # sampling rate
    segment_s: tuple       # duration range of one spline segment between waypoints
    centre: tuple          # centre of the waypoint box, per joint, as a fraction of its limits
    half: tuple            # half-width of the box, per joint, as a fraction of the joint range
    drift: tuple = (0.0,) * 7  # the box's centre moves by this (fraction of the range) over
    #                            the trial, linearly: later samples visit places earlier did not


_WIDE = (0.5,) * 7
TRIALS = (
    TrialSpec(9907, 4.0, (1.5, 3.0), _WIDE, (0.30,) * 7,
              (0.24, -0.24, 0.24, 0.24, -0.24, 0.24, -0.24)),
    TrialSpec(31684, 30.0, (1.0, 2.5), (0.40, 0.70, 0.62, 0.68, 0.45, 0.55, 0.45),
              (0.18, 0.14, 0.18, 0.14, 0.20, 0.28, 0.28),
              (0.20, 0.16, -0.20, 0.16, 0.20, 0.10, -0.10)),
    TrialSpec(22353, 12.0, (5.0, 9.0), (0.44, 0.72, 0.58, 0.70, 0.48, 0.52, 0.48),
              (0.13, 0.11, 0.14, 0.11, 0.14, 0.22, 0.22),
              (-0.16, 0.12, 0.20, -0.12, 0.16, -0.10, 0.10)),
)


class RecordingError(UsageError):
    """A recording file the tables cannot use; the message lists every problem."""


# ---------------------------------------------------------------------------- the recording

@dataclass(frozen=True)
class Recording:
    """All samples of all trials, in order. trial (n,) int, time (n,) s, Q (n, 7) rad, vision,
    mocap (ground truth), fk (n, 3) m, all in the torso frame; source: 'simulated' or a path."""

    trial: np.ndarray
    time: np.ndarray
    Q: np.ndarray
    vision: np.ndarray
    mocap: np.ndarray
    fk: np.ndarray
    source: str = "simulated"
    key: str = ""          # identifies the data (cache key of derived results)

    @property
    def trials(self) -> list[int]:
        return sorted(int(t) for t in np.unique(self.trial))

    def of(self, k: int) -> np.ndarray:
        """Indices of trial k, in recorded order."""
        return np.flatnonzero(self.trial == k)

    def learn(self, k: int, n_learn: int = N_LEARN) -> np.ndarray:
        """T_L^k: the first n_learn samples of trial k (Eq. 7.2-7.4)."""
        return self.of(k)[:n_learn]

    def evaluate(self, k: int, n_learn: int = N_LEARN) -> np.ndarray:
        """T_E^k: the rest of trial k."""
        return self.of(k)[n_learn:]

    def arrays(self) -> dict[str, np.ndarray]:
        return {"trial": self.trial, "time": self.time, "Q": self.Q, "vision": self.vision,
                "mocap": self.mocap, "fk": self.fk}


def _columns() -> tuple[list[str], list[str]]:
    xyz = ("x", "y", "z")
    need = ["trial", "time", *(f"q{j}" for j in range(1, N_DOF + 1)),
            *(f"vision_{c}" for c in xyz), *(f"mocap_{c}" for c in xyz)]
    return need, [f"fk_{c}" for c in xyz]


def write_recording(rec: Recording, path) -> Path:
    """`rec` in the documented format: CSV (17 significant digits, so it reads back exactly) or
    NPZ, by the suffix of `path`; written atomically."""
    need, fk_cols = _columns()
    cols = {"trial": rec.trial.astype(int), "time": rec.time}
    cols.update({f"q{j + 1}": rec.Q[:, j] for j in range(N_DOF)})
    for name, arr in (("vision", rec.vision), ("mocap", rec.mocap), ("fk", rec.fk)):
        cols.update({f"{name}_{c}": arr[:, i] for i, c in enumerate("xyz")})
    path = Path(path)
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".npz":
            with open(tmp, "wb") as fh:
                np.savez(fh, **cols)
        else:
            import pandas as pd
            pd.DataFrame(cols).to_csv(tmp, index=False, float_format="%.17g")
    return path


def _read_columns(path: Path) -> dict[str, np.ndarray]:
    if path.suffix.lower() == ".npz":
        with np.load(path) as npz:
            return {k: np.asarray(npz[k]) for k in npz.files}
    import pandas as pd
    try:
        df = pd.read_csv(path)
    except Exception as exc:  # pandas' own message says what is wrong with the text
        raise RecordingError(f"recording {path}: cannot read it as CSV: {exc}") from None
    df.columns = [str(c).strip() for c in df.columns]
    return {c: df[c].to_numpy() for c in df.columns}


def load_recording(path) -> Recording:
    """Read and check a recording in the documented format (see the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"recording {path}: no such file")
    return _load_recording(str(path.resolve()), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=4)
def _load_recording(path: str, mtime_ns: int) -> Recording:
    cols = _read_columns(Path(path))
    need, fk_cols = _columns()
    problems = []
    missing = [c for c in need if c not in cols]
    joints = sorted((c for c in cols if c.startswith("q") and c[1:].isdigit()),
                    key=lambda c: int(c[1:]))
    if len(joints) != N_DOF:
        problems.append(f"wrong joint count: {len(joints)} joint columns "
                        f"({', '.join(joints) or 'none'}), ARMAR-IIIb's left arm has {N_DOF} "
                        f"(q1 ... q{N_DOF})")
        missing = [c for c in missing if not (c.startswith("q") and c[1:].isdigit())]
    if missing:
        problems.append(f"missing columns: {', '.join(missing)}")
    partial_fk = [c for c in fk_cols if c in cols]
    if partial_fk and len(partial_fk) < 3:
        problems.append(f"missing columns: {', '.join(c for c in fk_cols if c not in cols)} "
                        "(fk_x, fk_y, fk_z come together or not at all)")
    if problems:
        raise RecordingError(f"recording {path}: " + "; ".join(problems) +
                             f". Expected columns: {', '.join(need)} and optionally "
                             f"{', '.join(fk_cols)}")
    numeric = need + (fk_cols if partial_fk else [])
    try:
        table = np.column_stack([np.asarray(cols[c], dtype=float) for c in numeric])
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"recording {path}: a column is not numeric: {exc}") from None
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if len(bad):
        shown = ", ".join(str(i + 1) for i in bad[:10]) + (" ..." if len(bad) > 10 else "")
        problems.append(f"{len(bad)} rows with NaN or inf values (data rows {shown})")
    trial, time = table[:, 0], table[:, 1]
    if not len(bad):
        if not np.array_equal(trial, np.round(trial)) or not set(np.unique(trial)) <= {1, 2, 3}:
            problems.append(f"trial must be 1, 2 or 3, found {sorted(set(np.unique(trial)))[:6]}")
        for k in (1, 2, 3):
            t = time[trial == k]
            if len(t) == 0:
                problems.append(f"trial {k} has no rows")
            elif (np.diff(t) <= 0).any():
                first = int(np.flatnonzero(np.diff(t) <= 0)[0])
                problems.append(f"unsorted time in trial {k}: time does not increase after its "
                                f"row {first + 1} ({t[first]:g} s then {t[first + 1]:g} s)")
    if problems:
        raise RecordingError(f"recording {path}: " + "; ".join(problems))
    fk = table[:, -3:] if partial_fk else None
    Q = table[:, 2:2 + N_DOF]
    if fk is None:
        fk = inbuilt_fk(tuple(SURROGATE["fk_point_m"])).fk(Q)
    key = hashlib.sha1(f"{path}:{mtime_ns}".encode()).hexdigest()[:16]
    return Recording(trial.astype(int), time, Q, table[:, 9:12], table[:, 12:15], fk,
                     source=path, key=f"file-{key}")


def check_recording(path, n_learn: int = N_LEARN) -> Recording:
    """`load_recording`, and every trial longer than n_learn."""
    rec = load_recording(path)
    short = [f"trial {k}: {len(rec.of(k))} rows" for k in rec.trials if len(rec.of(k)) <= n_learn]
    if short:
        raise RecordingError(f"recording {path}: each trial needs more than n_learn = {n_learn} "
                             f"rows (learning + evaluation): {', '.join(short)}")
    return rec


# ---------------------------------------------------------------------------- the surrogate

@functools.lru_cache(maxsize=4)
def real_arm(offsets_deg: tuple, marker_shift_m: tuple, site: str = "wrist_marker"):
    return robots.armar3_real_arm(np.radians(offsets_deg), np.asarray(marker_shift_m), site=site)


@functools.lru_cache(maxsize=4)
def inbuilt_fk(fk_point_m: tuple):
    """The nominal model whose site is the point the inbuilt FK predicts (wrist2 frame)."""
    nominal = robots.load(armar3.NAME, site="wrist_marker")
    current = np.array(nominal.spec.site("wrist_marker").pos, float)
    return robots.with_site_shift(nominal, "wrist_marker", np.asarray(fk_point_m) - current)


def smooth_trajectory(rng, spec: TrialSpec, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(time (n,), Q (n, 7)): a clamped cubic spline through random waypoints of the trial's box,
    sampled at its rate and clipped to the joint limits."""
    from scipy.interpolate import PchipInterpolator

    lo, hi = limits[:, 0], limits[:, 1]
    span = hi - lo
    centre = lo + np.asarray(spec.centre) * span
    half = np.asarray(spec.half) * span
    duration = spec.n / spec.rate_hz
    steps = rng.uniform(*spec.segment_s, int(duration / spec.segment_s[0]) + 2)
    knots = np.concatenate([[0.0], np.cumsum(steps)])
    knots = knots[: int(np.searchsorted(knots, duration)) + 2]
    drift = np.asarray(spec.drift) * span

    def box(time):
        c = centre + (min(time, duration) / duration - 0.5) * drift
        return np.maximum(lo, c - half), np.minimum(hi, c + half)

    def waypoint(time):
        for _ in range(1000):
            cand = rng.uniform(*box(time), (8, N_DOF))
            ok = cand[in_view(cand)]
            if len(ok):
                return ok[0]
        raise RuntimeError("no waypoint in view")

    way = np.array([waypoint(tk) for tk in knots])
    t = np.arange(spec.n) / spec.rate_hz
    # Between two waypoints in view the hand may still swing out of it: move the waypoint
    # after such a stretch until the whole trajectory stays in view.
    for _ in range(200):
        Q = np.clip(PchipInterpolator(knots, way)(t), lo, hi)
        out = ~in_view(Q, MIN_VERGENCE_DEG - 2.0)
        if not out.any():
            break
        for seg in np.unique(np.searchsorted(knots, t[out])):
            seg = min(seg, len(way) - 1)
            way[seg] = waypoint(knots[seg])
    return t, Q


MIN_VERGENCE_DEG = 8.0


def in_view(Q: np.ndarray, min_deg: float = MIN_VERGENCE_DEG) -> np.ndarray:
    """Waypoints the head can look at: the nominal wrist marker is seen from the two cameras
    under at least MIN_VERGENCE_DEG (the cameras sit fixed on the head; far to the side the
    two rays become parallel and stereo breaks down)."""
    P = robots.load(armar3.NAME, site="wrist_marker").fk(Q)
    eyes = np.asarray(armar3.EYES_IN_HEAD) + robots.load(armar3.NAME).spec.body("head").pos
    half = np.array([armar3.STEREO_BASELINE / 2, 0.0, 0.0])
    a, b = P - (eyes - half), P - (eyes + half)
    cos = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))) >= min_deg


def project(P: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Pixel coordinates (n, 2) of points P (n, 3) in cameras of poses (n, 4, 4) (MuJoCo: the
    camera looks along -z, +x right, +y up); pinhole with FOCAL_PX, principal point at the
    image centre."""
    rel = np.einsum("nji,nj->ni", pose[:, :3, :3], P - pose[:, :3, 3])
    depth = -rel[:, 2]
    return np.column_stack([IMAGE_W / 2 + FOCAL_PX * rel[:, 0] / depth,
                            IMAGE_H / 2 - FOCAL_PX * rel[:, 1] / depth])


def triangulate(uv_left, uv_right, pose_left, pose_right) -> np.ndarray:
    """Midpoints (n, 3) of the closest points of the two viewing rays."""
    def ray(uv, pose):
        d = np.column_stack([(uv[:, 0] - IMAGE_W / 2) / FOCAL_PX,
                             -(uv[:, 1] - IMAGE_H / 2) / FOCAL_PX, -np.ones(len(uv))])
        return pose[:, :3, 3], np.einsum("nij,nj->ni", pose[:, :3, :3], d)

    o1, d1 = ray(uv_left, pose_left)
    o2, d2 = ray(uv_right, pose_right)
    w = o1 - o2
    a, b, c = (d1 * d1).sum(1), (d1 * d2).sum(1), (d2 * d2).sum(1)
    d, e = (d1 * w).sum(1), (d2 * w).sum(1)
    den = a * c - b * b
    s, t = (b * e - c * d) / den, (a * e - b * d) / den
    return 0.5 * (o1 + s[:, None] * d1 + o2 + t[:, None] * d2)


FOCAL_PX = (IMAGE_H / 2) / math.tan(math.radians(armar3.CAMERA_FOVY) / 2)


def register(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of the rigid transform minimizing sum ||target - (R source + t)||^2 over
    corresponding points (n, 3) (Besl and McKay 1992 with known correspondences), by SciPy's
    `Rotation.align_vectors` on the centred sets."""
    from scipy.spatial.transform import Rotation

    ms, mt = source.mean(axis=0), target.mean(axis=0)
    rot, _ = Rotation.align_vectors(target - mt, source - ms)
    R = rot.as_matrix()
    return R, mt - R @ ms


def _frame_of(m1, m2, m3) -> np.ndarray:
    """(n, 3, 3) orthonormal frames (columns) defined by three markers: x towards m2, z normal
    to the plane of the three."""
    e1 = m2 - m1
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e3 = np.cross(e1, m3 - m1)
    e3 /= np.linalg.norm(e3, axis=1, keepdims=True)
    return np.stack([e1, np.cross(e3, e1), e3], axis=2)


def _mocap_room():
    c, s = math.cos(math.radians(MOCAP_YAW_DEG)), math.sin(math.radians(MOCAP_YAW_DEG))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.asarray(MOCAP_ORIGIN)


def motion_capture(rng, P_true: np.ndarray, noise_m: float) -> np.ndarray:
    """The wrist marker as the motion-capture software reports it: in the frame of the three
    torso markers, seen with noise in the room frame (not yet registered)."""
    G, g = _mocap_room()
    n = len(P_true)
    torso = [np.asarray(p) @ G.T + g + rng.normal(0.0, noise_m, (n, 3))
             for p in armar3.TORSO_MARKERS[:3]]
    wrist = P_true @ G.T + g + rng.normal(0.0, noise_m, (n, 3))
    F = _frame_of(*torso)
    return np.einsum("nji,nj->ni", F, wrist - torso[0])


def simulate(seed: int = 0, **surrogate) -> Recording:
    """The three trials of the surrogate (module docstring), deterministic in seed and the
    surrogate's parameters."""
    prm = {**SURROGATE, **surrogate}
    nominal = robots.load(armar3.NAME, site="wrist_marker")
    limits = nominal.joint_ranges
    real = real_arm(tuple(prm["offsets_deg"]), tuple(prm["marker_shift_m"]))
    fk = inbuilt_fk(tuple(prm["fk_point_m"]))
    root = np.random.SeedSequence([int(seed), 7, 2877])
    traj_ss, vis_ss, mocap_ss = root.spawn(3)
    parts = []
    for k, (spec, ss) in enumerate(zip(TRIALS, traj_ss.spawn(len(TRIALS))), start=1):
        t, Q = smooth_trajectory(np.random.default_rng(ss), spec, limits)
        parts.append((np.full(len(Q), k), t, Q))
    trial = np.concatenate([p[0] for p in parts])
    time = np.concatenate([p[1] for p in parts])
    Q = np.concatenate([p[2] for p in parts])
    P = real.fk(Q)
    vision = stereo_vision(np.random.default_rng(vis_ss), real, Q, P, prm)
    raw = motion_capture(np.random.default_rng(mocap_ss), P, float(prm["mocap_noise_m"]))
    vision = head_model(prm) (vision)
    R, tr = register(raw, vision)
    return Recording(trial, time, Q, vision, raw @ R.T + tr, fk.fk(Q))


def head_model(prm: dict):
    """The head's static model as a map of torso points: the believed camera rig is the real one
    tilted by head_tilt_deg about the neck base's x axis and moved by head_offset_m, so a point
    triangulated at p is reported at R (p - neck) + neck + offset. The vision (and the ground
    truth registered onto it) live in this believed torso frame, the inbuilt FK in the model's."""
    neck = np.array(robots.load(armar3.NAME).spec.body("head").pos, float)
    a = math.radians(float(prm["head_tilt_deg"]))
    R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)],
                  [0.0, math.sin(a), math.cos(a)]])
    off = np.asarray(prm["head_offset_m"], float)
    return lambda P: (P - neck) @ R.T + neck + off


def stereo_vision(rng, real, Q, P, prm) -> np.ndarray:
    """Triangulated marker positions (n, 3) from noisy pixel coordinates in both cameras."""
    poses = armar3.camera_poses(real, Q)
    uv = [project(P, poses[c]) for c in armar3.CAMERAS]
    n = len(P)
    for img in uv:
        img += rng.normal(0.0, float(prm["pixel_noise_px"]), img.shape)
    gross = np.flatnonzero(rng.random(n) < float(prm["outlier_rate"]))
    lo, hi = prm["outlier_px"]
    size = rng.uniform(lo, hi, len(gross)) * rng.choice([-1.0, 1.0], len(gross))
    cam, coord = rng.integers(0, 2, len(gross)), rng.integers(0, 2, len(gross))
    for c in (0, 1):
        sel = cam == c
        uv[c][gross[sel], coord[sel]] += size[sel]
    P_seen = triangulate(uv[0], uv[1], *(poses[c] for c in armar3.CAMERAS))
    return head_jitter(rng, P_seen, float(prm["head_jitter_deg"]))


def head_jitter(rng, P: np.ndarray, sigma_deg: float) -> np.ndarray:
    """The head moves to look at the hand, but its model is static: each frame the believed
    camera rig is off by a small random rotation about the neck base (rotation vector with
    sigma_deg per axis), which moves the reported point sideways to the line of sight."""
    from scipy.spatial.transform import Rotation

    neck = np.array(robots.load(armar3.NAME).spec.body("head").pos, float)
    rot = Rotation.from_rotvec(rng.normal(0.0, math.radians(sigma_deg), (len(P), 3)))
    return rot.apply(P - neck) + neck


def _cache_dir() -> Path:
    env = os.environ.get("BODYSCHEMA_CACHE")
    root = Path(env) if env else Path(__file__).resolve().parents[2] / ".cache"
    return root / "armar"


def _key(seed: int, prm: dict) -> str:
    text = json.dumps({"v": CACHE_VERSION, "seed": int(seed),
                       "surrogate": {k: list(v) if isinstance(v, tuple) else v
                                     for k, v in sorted(prm.items())},
                       "trials": [vars(t) for t in TRIALS],
                       "mocap": [MOCAP_YAW_DEG, MOCAP_ORIGIN]}, sort_keys=True, default=list)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


@functools.lru_cache(maxsize=4)
def _simulated(seed: int, items: tuple) -> Recording:
    prm = {**SURROGATE, **dict(items)}
    path = _cache_dir() / f"trials-{_key(seed, prm)}.npz"
    if path.is_file():
        try:
            with np.load(path) as npz:
                return Recording(**{k: npz[k] for k in ("trial", "time", "Q", "vision", "mocap",
                                                        "fk")}, key=path.stem)
        except Exception:  # a damaged cache entry is regenerated
            pass
    rec = simulate(seed, **dict(items))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **rec.arrays())
    return dataclasses.replace(rec, key=path.stem)


def simulated(seed: int = 0, **surrogate) -> Recording:
    """`simulate`, cached on disk and per process."""
    items = tuple(sorted((k, tuple(v) if isinstance(v, (list, tuple)) else v)
                         for k, v in surrogate.items()))
    return _simulated(int(seed), items)


def recording_of(p: dict, seed: int = 0) -> Recording:
    """The recording a cell's parameters name: `data_path`, else the surrogate (its parameters
    may be overridden by cell parameters of the same names)."""
    if p.get("data_path"):
        return check_recording(p["data_path"], int(p.get("n_learn", N_LEARN)))
    return simulated(seed, **{k: p[k] for k in SURROGATE if k in p})


# ---------------------------------------------------------------------------- statistics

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


def channel_stats(rec: Recording, channel: str = "vision", idx=None) -> dict:
    """Table 7.1's statistics (mm) of a channel against the ground truth: the Euclidean error
    and each coordinate's absolute error."""
    from suite.metrics import error_stats

    idx = slice(None) if idx is None else idx
    diff = (getattr(rec, channel)[idx] - rec.mocap[idx]) * 1000.0
    out = {"all": error_stats(np.linalg.norm(diff, axis=1))}
    for j, c in enumerate("xyz"):
        out[c] = error_stats(np.abs(diff[:, j]))
    return out


def calibration(rec: Recording | None = None) -> dict:
    """The surrogate's Table 7.1 next to the thesis's (THESIS['7.1'])."""
    rec = rec or simulated()
    return {"vision": channel_stats(rec, "vision"), "fk": channel_stats(rec, "fk")["all"],
            "thesis": THESIS["7.1"]}


def _thin(idx: np.ndarray, cap) -> np.ndarray:
    """At most `cap` indices, evenly spread (smoke runs); all when cap is None."""
    if cap is None or len(idx) <= int(cap):
        return idx
    return idx[np.linspace(0, len(idx) - 1, int(cap)).round().astype(int)]


# ---------------------------------------------------------------------------- learners' helpers

class Observed:
    """A recorded channel as a predictor (Table 7.1, the FK column of Tables 7.2-7.6): the data
    gives it the channel's values as test inputs, and it predicts them. `channel` ('vision',
    'fk'; 'ik' for Fig. 7.5's reconstructed angles) tells the data function which channel."""

    def __init__(self, channel: str = "vision"):
        self.channel = channel

    def get_params(self, deep=False):
        return {"channel": self.channel}

    def set_params(self, **params):
        for k, v in params.items():
            setattr(self, k, v)
        return self

    def fit(self, X, y):
        if self.channel not in (*CHANNELS, "ik"):
            raise ValueError(f"channel must be one of {', '.join(CHANNELS)} or ik, got "
                             f"{self.channel!r}")
        self.n_features_in_ = np.asarray(X).shape[1]
        return self

    def predict(self, X):
        return np.asarray(X, float)


CHANNELS = ("vision", "fk")


class Pretrained:
    """LWPR (or any learner with partial_fit) that first learns `init` = (X0, Y0) in one
    shuffled pass (Table 7.6: FK-generated data) and then the training data as its own `fit`
    would (n_passes shuffled passes); without init, its own fit. Queries that miss (LWPR's
    `return_misses`) predict NaN, so that errors count only answered queries."""

    def __init__(self, model, init=None, seed: int = 0):
        self.model, self.init, self.seed = model, init, seed

    def __getattr__(self, name):
        if name in ("model", "init", "seed"):
            raise AttributeError(name)
        return getattr(self.model, name)

    def fit(self, X, y):
        if self.init is None:
            self.model.fit(X, y)
            return self
        rng = np.random.default_rng(self.seed)
        X0, Y0 = self.init
        order = rng.permutation(len(X0))
        self.model.partial_fit(X0[order], Y0[order])
        for _ in range(int(getattr(self.model, "n_passes", 1))):
            order = rng.permutation(len(X))
            self.model.partial_fit(X[order], y[order])
        return self

    def predict(self, X):
        P, miss = self.model.predict(X, return_misses=True)
        P = np.array(P, float)
        P[np.asarray(miss).reshape(len(P), -1).any(axis=1)] = np.nan
        return P

    def misses(self, X) -> float:
        """Share of queries (%) that miss for some output."""
        _, miss = self.model.predict(X, return_misses=True)
        return 100.0 * float(np.asarray(miss).reshape(len(X), -1).any(axis=1).mean())


def fk_control_net(Q: np.ndarray, fk: np.ndarray, alpha=None):
    """Table 7.4's start: the inbuilt FK as a KBM, fitted by LLMS to its predictions at the
    training angles (thesis l. 3080); the minimum-norm solution where the angles do not
    determine every control point (trials 2 and 3 here)."""
    import learners

    model = learners.create("kbm-llms")
    if alpha is not None:
        model.set_params(alpha=alpha)
    return model.fit(Q, fk).control_points_


def cached_fk_net(rec: Recording, learn: np.ndarray, alpha=None) -> np.ndarray:
    """`fk_control_net` at the angles rec.Q[learn], cached on disk beside the trials (an SVD of
    5,000 x 3^7 takes about a minute; Tables 7.4, 7.5 and Fig. 7.1 share it)."""
    if not rec.key:
        return fk_control_net(rec.Q[learn], rec.fk[learn], alpha)
    tag = hashlib.sha1(f"{rec.key}:{learn[0]}:{learn[-1]}:{len(learn)}:{alpha}".encode())
    path = _cache_dir() / f"fknet-{tag.hexdigest()[:16]}.npy"
    if path.is_file():
        try:
            return np.load(path)
        except Exception:
            pass
    C = fk_control_net(rec.Q[learn], rec.fk[learn], alpha)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.save(fh, C)
    return C


def _fills(rec, learn, coord_noise_m) -> dict:
    """The fill words (`learners.fill`) a chapter-7 cell measures, from its training data."""
    limits = robots.load(armar3.NAME).joint_ranges
    return {"measured-noise": float(coord_noise_m.mean()),
            "measured-noise-max": float(coord_noise_m.max()),
            "measured-noise-per-coordinate": coord_noise_m.copy(),
            "inbuilt-fk": lambda params: cached_fk_net(rec, learn, params.get("alpha")),
            "joint-range": limits[:, 1] - limits[:, 0]}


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

def trials(cell) -> Data:
    """The data of Tables 7.1-7.6.

    Learning (a `train_trial` k): X, Y = joint angles and vision of T_L^k; test splits "T<j>":
    T_E^k for j = k, the whole trial j otherwise; "train": T_L^k itself (Table 7.6); the truth is
    the ground truth. Parameters: n_learn (5,000), max_eval (at most this many test samples per
    split, evenly spread; smoke runs), lwpr_init="fk-all" (Table 7.6: LWPR first learns the
    inbuilt FK at the configurations of all trials, every lwpr_init_every-th of them). Learner
    parameters given as fill words (`learners.fill`): 'measured-noise-max' becomes the largest
    of the three per-coordinate means |vision - truth| of the training data (PLS-1's e_max, m),
    'measured-noise' their mean, 'measured-noise-per-coordinate' the three means, one per
    output, 'inbuilt-fk' the control net of `fk_control_net` (δ-rule init), 'joint-range' the
    range of each joint's limits (LWPR's norm_in: "the expected variation" of the inputs, as
    the library's documentation advises).

    A recorded channel (learner `Observed`): its values as test inputs, the ground truth as
    truth; splits "all" (Euclidean), "x", "y", "z" (absolute coordinate errors) over all
    samples, and "T<j>" (trial j). With `describe`, columns measuring the trials' coverage and
    the arrays of Figs. 7.3/7.4 as artifacts.
    """
    import learners

    p = cell.p
    rec = recording_of(p, cell.seed)
    n_learn = int(p.get("n_learn", N_LEARN))
    cap = p.get("max_eval")
    spec = learners.parse_spec(cell.learner)
    if spec.name.endswith(":Observed"):
        return _channel_data(cell, rec, spec.params.get("channel", "vision"), n_learn, cap)
    k = int(p["train_trial"])
    if k not in rec.trials:
        raise UsageError(f"train_trial {k} is not in the recording (trials {rec.trials})")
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
                columns={"coord_noise_mm": float(coord_noise_m.max()) * 1000.0, "n_dof": N_DOF,
                         "source": rec.source},
                fills=_fills(rec, learn, coord_noise_m),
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
        j = int(split.removeprefix("T"))
        idx = rec.evaluate(j, n_learn) if j == train_trial else rec.of(j)
    return _thin(idx, cap)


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
                columns={"coord_noise_mm": float(np.abs(diff).mean() * 1000.0), "n_dof": N_DOF,
                         "x_over_yz": float(mine[0] / max(mine[1], mine[2])),
                         "source": rec.source})
    if cell.p.get("describe"):
        data.columns.update(coverage(rec))
        data.artifacts = {"trials": overview(rec, int(cell.p.get("overview_samples", 8000))),
                          "excerpt": excerpt(rec, **dict(cell.p.get("excerpt", {})))}
    return data


def coverage(rec: Recording) -> dict:
    """How much of the joint box each trial covers (mean over joints of its angle span in % of
    the joint's range) and how much the trials' hand bounding boxes overlap (intersection over
    union of the boxes, %)."""
    lim = robots.load(armar3.NAME).joint_ranges
    out, boxes = {}, {}
    for k in rec.trials:
        idx = rec.of(k)
        out[f"span_pct_T{k}"] = float(100.0 * np.mean(np.ptp(rec.Q[idx], axis=0) /
                                                      (lim[:, 1] - lim[:, 0])))
        boxes[k] = (rec.mocap[idx].min(axis=0), rec.mocap[idx].max(axis=0))
    for a, b in ((1, 2), (1, 3), (2, 3)):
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
    idx = np.concatenate([_thin(rec.of(k), max(2, int(n * share[k]))) for k in rec.trials])
    return {"trial": rec.trial[idx], "index": idx, "Q": rec.Q[idx], "mocap": rec.mocap[idx]}


def excerpt(rec: Recording, trial: int = 2, start_s: float = 60.0, length_s: float = 40.0) -> dict:
    """Fig. 7.4's arrays: time, vision, motion capture and FK of one stretch of a trial."""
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
    import mujoco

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
        import mujoco

        self.robot, self.names = robot, names
        self._d = mujoco.MjData(robot.model)
        self._ids = [robot.model.site(s).id for s in names]

    def predict(self, Q):
        return link_markers(self.robot, np.atleast_2d(Q), self.names)

    def jacobian(self, Q):
        import mujoco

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


def joint_validation(cell) -> Data:
    """Fig. 7.5: the encoders' readings against joint angles that IK reconstructs from the
    motion-capture markers of the arm's links (l. 2975-2977). The real arm carries the markers
    `mocap_<link>_<k>` displaced by MARKER_PLACEMENT_M (seeded) from where the nominal model
    puts them; the motion capture sees them (noise as for the wrist) in the torso frame; IK
    (damped least squares on all markers of the nominal model, warm-started from the previous
    frame) finds the angles. Splits "joint_<j>": |IK - recorded| in degrees; columns the
    signed median shift per joint; artifacts the time series."""
    from suite.ik import resolved_rate_ik

    p = cell.p
    prm = {**SURROGATE, **{k: p[k] for k in SURROGATE if k in p}}
    rec = simulated(cell.seed, **{k: p[k] for k in SURROGATE if k in p})
    sel = excerpt_index(rec, int(p.get("trial", 2)), float(p.get("start_s", 0.0)),
                        float(p.get("length_s", 120.0)), int(p.get("every", 6)))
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
    diff = np.degrees(Q_ik - Q)
    tests = {f"joint_{j + 1}": TestSet(np.degrees(Q_ik[:, j:j + 1]), np.degrees(Q[:, j:j + 1]))
             for j in range(N_DOF)}
    shift_deg = np.median(diff, axis=0)
    absdiff = np.abs(diff).mean(axis=0)
    columns = {f"shift_deg_{j + 1}": float(shift_deg[j]) for j in range(N_DOF)}
    columns.update({"lateral_over_proximal": float(absdiff[4:].mean() / absdiff[:3].mean()),
                    "n_dof": N_DOF, "source": "simulated"})
    data = Data(np.degrees(Q_ik), np.degrees(Q), tests, "joint angle difference", "deg",
                lambda pred, truth: euclidean_errors(pred, truth), columns=columns)
    data.artifacts = {"joints": {"time": rec.time[sel], "recorded": Q, "ik": Q_ik,
                                 "offsets_deg": np.asarray(prm["offsets_deg"], float)}}
    return data


def excerpt_index(rec: Recording, trial: int, start_s: float, length_s: float, every: int):
    idx = rec.of(trial)
    t = rec.time[idx] - rec.time[idx][0]
    return idx[(t >= start_s) & (t < start_s + length_s)][::every]


# ---------------------------------------------------------------------------- protocols

class TableProtocol(Protocol):
    """A protocol of chapter 7: before any cell runs, a `data_path` (``--data``) is read and
    checked, so a bad file stops the run with its problems listed and nothing written. Cells of
    learners whose predictions can be missing (LWPR) are not recorded as point scenes (their
    NaN rows have no place in the generic scene); the chapter's drawer shows the trials."""

    def cells(self, scale: str = "full", seed: int = 0, learners=None, overrides=None):
        out = super().cells(scale, seed, learners, overrides)
        paths = {c.p.get("data_path") for c in out} - {None}
        for path in paths:
            check_recording(path, int(self.params_at(scale).get("n_learn", N_LEARN)))
        return [dataclasses.replace(c, record=False) if c.learner.startswith("lwpr") else c
                for c in out]


# ---------------------------------------------------------------------------- thesis numbers

STATS5 = ("mean", "median", "iqr", "std", "max")
# The thesis's tables, mm: per test trial {statistic: [trained on T_L^1, T_L^2, T_L^3]}; Table
# 7.3/7.6 also "misses" (%) and "rfs" (receptive fields), Table 7.4 the FK column "fk".

THESIS = {
    "7.1": {"vision": {"mean": 14.7, "median": 12.1, "std": 9.8, "iqr": 10.3, "max": 163.5},
            "x": {"mean": 9.9, "median": 7.7, "std": 8.3, "iqr": 10.3, "max": 141.8},
            "y": {"mean": 5.8, "median": 4.3, "std": 5.4, "iqr": 5.7, "max": 136.0},
            "z": {"mean": 6.1, "median": 4.6, "std": 6.7, "iqr": 5.9, "max": 160.4},
            "fk": {"mean": 190.7, "median": 191.1, "std": 32.7, "iqr": 51.4, "max": 270.4}},
    "7.2": {
        "T1": {"mean": [41.1, 129.1, 158.7], "median": [28.9, 129.1, 154.2],
               "iqr": [27.3, 131.3, 142.6], "std": [43.8, 82.3, 95.7],
               "max": [342.0, 394.1, 439.7]},
        "T2": {"mean": [49.5, 37.6, 61.6], "median": [35.1, 24.9, 47.3],
               "iqr": [43.2, 30.5, 55.8], "std": [44.3, 36.1, 48.6], "max": [378.0, 238.6, 290.8]},
        "T3": {"mean": [37.2, 28.7, 42.6], "median": [33.1, 25.5, 36.5],
               "iqr": [25.2, 21.2, 30.8], "std": [20.4, 16.7, 29.3], "max": [127.6, 149.0, 167.5]},
    },
    "7.3": {
        "rfs": [329, 138, 44],
        "T1": {"misses": [26.40, 68.63, 78.1], "mean": [89.7, 90.6, 82.9],
               "std": [77.1, 78.1, 63.6], "iqr": [81.7, 91.8, 76.9], "median": [61.7, 61.7, 54.8],
               "max": [359.9, 322.2, 270.4]},
        "T2": {"misses": [27.80, 23.23, 36.6], "mean": [64.9, 60.4, 74.2],
               "std": [55.0, 52.4, 63.5], "iqr": [52.2, 55.5, 62.8], "median": [42.2, 40.2, 46.0],
               "max": [281.3, 231.5, 258.8]},
        "T3": {"misses": [19.01, 13.94, 21.1], "mean": [60.0, 62.5, 61.0],
               "std": [53.1, 56.1, 57.3], "iqr": [40.6, 46.4, 40.1], "median": [34.8, 34.2, 29.7],
               "max": [237.4, 198.9, 200.8]},
    },
    "7.4": {
        "T1": {"mean": [44.1, 94.9, 83.3], "median": [33.7, 89.4, 77.1],
               "iqr": [38.1, 77.9, 58.5], "std": [36.3, 54.1, 43.5], "max": [216.2, 380.5, 219.5]},
        "T2": {"mean": [26.6, 46.8, 65.1], "median": [22.0, 39.6, 53.1],
               "iqr": [16.0, 35.8, 53.0], "std": [20.8, 29.6, 41.9], "max": [178.1, 202.9, 203.3]},
        "T3": {"mean": [20.0, 47.0, 55.5], "median": [17.9, 40.0, 46.7],
               "iqr": [14.2, 32.9, 47.9], "std": [10.6, 29.6, 36.7], "max": [74.0, 220.6, 180.2]},
        "fk": {"T1": {"mean": 179.6, "median": 178.1, "iqr": 55.7, "std": 37.6, "max": 280.5},
               "T2": {"mean": 191.5, "median": 190.2, "iqr": 47.3, "std": 31.2, "max": 265.8},
               "T3": {"mean": 200.4, "median": 201.6, "iqr": 57.3, "std": 33.9, "max": 269.5}},
    },
    "7.5": {
        "T1": {"mean": [21.0, 62.5, 67.7], "median": [15.9, 51.5, 58.0],
               "iqr": [15.5, 66.6, 70.9], "std": [20.8, 46.9, 52.0], "max": [162.4, 245.7, 267.2]},
        "T2": {"mean": [21.6, 17.1, 20.2], "median": [16.0, 12.0, 15.1],
               "iqr": [14.0, 14.1, 15.9], "std": [20.5, 15.6, 17.5], "max": [191.3, 184.4, 162.7]},
        "T3": {"mean": [14.5, 14.9, 13.7], "median": [12.0, 12.9, 11.9],
               "iqr": [10.4, 11.3, 9.8], "std": [9.5, 9.3, 8.4], "max": [62.8, 64.2, 58.1]},
    },
    "7.6": {
        "rfs": [2306, 2239, 2143],
        "train": {"misses": [0.3, 0.7, 0.3], "mean": [33.9, 15.2, 23.7], "std": [22.4, 10.0, 15.6],
                  "iqr": [39.2, 12.7, 19.7], "median": [30.7, 16.8, 26.0],
                  "max": [169.9, 131.6, 190.8]},
        "T1": {"misses": [0.1, 0.1, 0.1], "mean": [147.0, 168.7, 168.5],
               "std": [149.9, 170.0, 168.0], "iqr": [68.0, 65.6, 64.7],
               "median": [54.7, 55.2, 53.6], "max": [307.9, 373.0, 373.0]},
        "T2": {"misses": [0.4, 0.2, 0.3], "mean": [148.3, 147.7, 150.7],
               "std": [152.9, 153.9, 159.1], "iqr": [75.5, 80.9, 78.4],
               "median": [56.5, 58.3, 56.9], "max": [381.4, 309.6, 325.0]},
        "T3": {"misses": [0.3, 0.1, 0.2], "mean": [145.4, 140.5, 139.1],
               "std": [147.4, 144.2, 142.5], "iqr": [85.6, 85.5, 103.4],
               "median": [62.3, 62.3, 64.6], "max": [379.0, 382.5, 329.3]},
    },
}


# ---------------------------------------------------------------------------- the chapter's learners

# Fill words (learners.fill: 'measured-noise-max', 'inbuilt-fk', 'joint-range', ...) are filled per cell by `trials`.
VISION = "protocols.armar.data:Observed:channel=vision"
FK = "protocols.armar.data:Observed:channel=fk"
PLS = "kbm-pls:e_max=measured-noise-max"
# the variant reading of Table 7.2's e_max: each coordinate's own mean |vision - truth|
PLS_PER_COORDINATE = "kbm-pls:e_max=measured-noise-per-coordinate"
# LWPR as the reference library's documentation advises: inputs and outputs normalized by their
# expected variation (the range of each joint and the standard deviation of each coordinate in
# the training data), every other hyper-parameter at the library's default (init_D 25, w_gen
# 0.1, activation cutoff 0.001, 3 shuffled passes).
LWPR = "lwpr:norm_in=None,norm_out=None,random_state=0"
# The δ-rule from the inbuilt FK: rate ν~ = 0.2; the 5,000 training samples presented 20 times
# (thesis: "repeatedly"), in recorded order (Table 7.4) or shuffled anew each time (Table 7.5).
DELTA_REPEATS = 20
DELTA = f"kbm-delta:init=inbuilt-fk,learning_rate=0.2,repeats={DELTA_REPEATS}"
DELTA_SHUFFLED = f"{DELTA},shuffle=True"
LABELS = {VISION: "vision", FK: "FK", PLS: "PLS-1",
          PLS_PER_COORDINATE: "PLS-1 (e_max per coordinate)", LWPR: "LWPR",
          DELTA: "δ-rule (recorded order)",
          DELTA_SHUFFLED: "δ-rule (shuffled)"}
TRIAL_SPLITS = ("T1", "T2", "T3")


def matrix_variants(*learners, fk: bool = False, **params) -> tuple[dict, ...]:
    """Scale variants of a train-set x test-set table: every learner trained on each trial (with
    `params`), and the inbuilt FK itself once (fk=True), evaluated on every trial."""
    out = tuple({"learner": spec, "train_trial": k, **params} for spec in learners
                for k in (1, 2, 3))
    return out + (({"learner": FK, "splits": TRIAL_SPLITS},) if fk else ())


def matrix_scales(*learners, fk: bool = False, quick=None, smoke=None) -> dict:
    """The scales of a train-set x test-set table over `learners` (see `matrix_variants`):
    full, quick (at most 5,000 test samples per split) and smoke (400 training samples, 500 test
    samples per split); `quick` and `smoke` add fixed parameters of a protocol's own."""
    variants = matrix_variants(*learners, fk=fk)
    return {"full": Scale({}, variants=variants),
            "quick": Scale({}, variants=variants, fixed={"max_eval": 5000, **(quick or {})}),
            "smoke": Scale({}, variants=variants,
                           fixed={"n_learn": 400, "max_eval": 500, **(smoke or {})})}


# ---------------------------------------------------------------------------- summaries

def _num(v, digits=1) -> str:
    return "–" if v is None or not np.isfinite(v) else f"{v:.{digits}f}"


def _cell(measured, thesis, digits=1) -> str:
    m = _num(measured, digits)
    return m if thesis is None else f"{m} ({_num(thesis, digits)})"


def _ok(table, learner):
    sel = table[(table["learner"] == learner) & (table["status"] == "ok")]
    return sel


def matrix_markdown(table, learner: str, thesis: dict | None = None, *, fk: str | None = None,
                    thesis_fk: dict | None = None, splits=TRIAL_SPLITS, stats=STATS5,
                    misses: bool = False, title: str = "") -> str:
    """A train-set x test-set matrix of `learner` in the thesis's layout: rows test set x
    statistic, columns the training trial (and the FK column), "measured (thesis)"; * marks a
    model evaluated on its own trial's evaluation part. With `misses`, the LWPR rows: receptive
    fields and the share of queries no receptive field answers."""
    rows = _ok(table, learner)
    if rows.empty:
        return f"_no successful cells of {learner}_\n"
    fkrows = _ok(table, fk) if fk else None
    head = "| test set | statistic | " + " | ".join(f"trained on T_L^{k}" for k in (1, 2, 3))
    head += " | FK |" if fk else " |"
    lines = [f"### {title or LABELS.get(learner, learner)}", "",
             f"`{learner}`; mm; measured (thesis); * = evaluated on T_E^k only.", "", head,
             "|---|---|" + "---:|" * (3 + bool(fk))]

    def value(split, k, stat):
        r = rows[(rows["split"] == split) & (rows["train_trial"] == k)]
        return float(r[stat].mean()) if len(r) and stat in r else None

    if misses:
        t = (thesis or {}).get("rfs", [None] * 3)
        cells = [_cell(value(splits[0], k, "n_rfs"), t[k - 1], 0) for k in (1, 2, 3)]
        lines.append("| | # RFs (per output) | " + " | ".join(cells) + (" | |" if fk else " |"))
    for split in splits:
        names = (["misses"] if misses else []) + list(stats)
        for stat in names:
            col = f"miss_pct_{split}" if stat == "misses" else stat
            cells = []
            for k in (1, 2, 3):
                th = (thesis or {}).get(split, {}).get(stat)
                own = split == f"T{k}"
                text = _cell(value(split, k, col), th[k - 1] if th else None,
                             2 if stat == "misses" else 1)
                cells.append(text + ("%" if stat == "misses" else "") + (" *" if own else ""))
            line = f"| {split} | {stat} | " + " | ".join(cells)
            if fk:
                r = fkrows[fkrows["split"] == split] if fkrows is not None else []
                th = (thesis_fk or {}).get(split, {}).get(stat)
                line += " | " + (_cell(float(r[stat].mean()), th) if len(r) and stat != "misses"
                                 else "")
            lines.append(line + " |")
    return "\n".join(lines) + "\n"


def sensor_markdown(table, protocol=None) -> str:
    """Table 7.1 measured beside the thesis: vision (Euclidean and per coordinate) and the
    inbuilt FK against the ground truth, mm."""
    th = THESIS["7.1"]
    lines = ["## Table 7.1: measured (thesis), mm", "",
             "| data source | " + " | ".join(STATS5) + " |", "|---|" + "---:|" * 5]
    for learner, split, label, key in ((VISION, "all", "Vision", "vision"),
                                       (VISION, "x", "x-coordinate", "x"),
                                       (VISION, "y", "y-coordinate", "y"),
                                       (VISION, "z", "z-coordinate", "z"),
                                       (FK, "all", "Kinematic model", "fk")):
        r = _ok(table, learner)
        r = r[r["split"] == split]
        if r.empty:
            continue
        lines.append(f"| {label} | " + " | ".join(_cell(float(r[s].mean()), th[key][s])
                                                   for s in STATS5) + " |")
    lines += ["", "These are the surrogate's calibration targets (its free parameters, "
              "`protocols.armar.data.SURROGATE`, were chosen to match them), not claims. Axes are "
              "those of the model's torso frame (Simox: x to the robot's right, y forward, "
              "z up)."]
    return "\n".join(lines) + "\n"


def table_summary(*parts) -> callable:
    """A Protocol.summary: the matrices `parts` = (learner, thesis key or None, options)."""
    def summary(table, protocol) -> str:
        out = [f"## {protocol.thesis_ref.split(',')[0]}: train set x test set", ""]
        for learner, key, opts in parts:
            th = THESIS.get(key) if key else None
            opts = dict(opts)
            if "thesis_fk" in opts and isinstance(opts["thesis_fk"], str):
                opts["thesis_fk"] = THESIS[opts["thesis_fk"]]["fk"]
            out.append(matrix_markdown(table, learner, th, **opts))
        return "\n".join(out)
    return summary
