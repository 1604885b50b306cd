"""The recording format of chapter 7: what `bodyschema run table-7.x --data PATH` reads (cell
parameter `data_path`), and what the surrogate's trials (`simulation`) are in memory.

A recording is one CSV (or NPZ with the same names as arrays) with one row per sample and the
columns

    trial                     the trial's label: whole numbers or text (one or more trials;
                              the tables' trial-by-trial matrices are K x K)
    time                      s, strictly increasing within each trial
    q1 ... q7                 encoder readings of the seven left-arm joints, rad, in chain
                              order (shoulder 1, shoulder 2, upper arm, elbow, under arm,
                              wrist 1, wrist 2)
    vision_x, vision_y, vision_z   the hand as stereo vision saw it, torso frame, m
    mocap_x, mocap_y, mocap_z      ground truth (motion capture) in the same torso frame, m:
                              register it first, e.g. with `sensors.register(mocap, vision)`
    qik1 ... qik7             optional, read by Fig. 7.5 only: the joint angles the motion
                              capture's IK reconstructed from the link markers, rad
    fk_x, fk_y, fk_z          optional: the inbuilt FK's prediction at q1..q7, m; without them
                              the nominal model's point sensors.SURROGATE["fk_point_m"] is used

Rows are used in file order within a trial; each trial needs more than `n_learn` rows. The
first N_LEARN = 5,000 samples of each trial are for learning (T_L^k), the rest for evaluation
(T_E^k; Eq. 7.2-7.4). `write_recording` writes this format.

The file is untrusted: it is read once (`suite.io.read_input`: a folder, a FIFO, a broken link,
an unreadable or empty file are refused before any byte is parsed), an NPZ never with pickle.
What cannot be used raises `RecordingError` (a `suite.protocol.UsageError`: the command line
exits with 2 before any cell runs and writes nothing) listing every problem: a file that is not
CSV or NPZ, non-numeric values, missing columns, another joint count than the robot's,
non-finite values, unsorted time; and units that do not fit (`plausibility`, checked against the
robot the recording is checked with, `checking_robot()` unless given): angles beyond the joint
ranges (degrees?), hand positions beyond the arm's reach (millimetres?), time steps that are no
camera's (milliseconds?), and columns the format does not have, unless the cell parameter
`allow_extra_columns` is true (`--set allow_extra_columns=true`).

A file is parsed once per process and contents (memoized by its SHA-256, not by its name or time
stamp), and the cells of a run are keyed by that digest (`Cell.files`): a file overwritten in
place is a new experiment.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import robots
from robots import armar3
from suite.data import robot_options
from suite.io import atomic_path, read_input
from suite.protocol import UsageError

from .sensors import SURROGATE, inbuilt_fk

N_DOF = 7
N_LEARN = 5000


class RecordingError(UsageError):
    """A recording file the tables cannot use; the message lists every problem."""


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
    fk_recorded: bool = False         # fk came from the file (else the nominal model's)
    extra_columns: tuple[str, ...] = ()  # the file's columns beyond the format
    # per trial (k, 3) int: frames recorded up to the last kept one, of them out of view, of
    # them hidden by the arm (the physics surrogate's; None for a file or the calibrated one)
    dropped: np.ndarray | None = None

    @property
    def trials(self) -> list:
        """The trial labels: whole numbers in increasing order, strings in recorded order."""
        if self.trial.dtype.kind in "iu":
            return sorted(int(t) for t in np.unique(self.trial))
        labels, first = np.unique(self.trial, return_index=True)
        return [str(labels[i]) for i in np.argsort(first)]

    def label(self, value):
        """The trial label `value` names (a number or its text, as in "T<label>"), else
        UsageError naming the labels."""
        for k in self.trials:
            if str(k) == str(value).strip():
                return k
        raise UsageError(f"trial {value!r} is not in the recording (trials "
                         f"{', '.join(map(str, self.trials))})")

    def of(self, k: int) -> np.ndarray:
        """Indices of trial k, in recorded order."""
        return np.flatnonzero(self.trial == k)

    def learn(self, k: int, n_learn: int | float = N_LEARN) -> np.ndarray:
        """T_L^k: the first n_learn samples of trial k (Eq. 7.2-7.4); a fraction 0 < n_learn < 1
        is that share of the trial's samples (`learn_count`)."""
        idx = self.of(k)
        return idx[:learn_count(n_learn, len(idx))]

    def evaluate(self, k: int, n_learn: int | float = N_LEARN) -> np.ndarray:
        """T_E^k: the rest of trial k."""
        idx = self.of(k)
        return idx[learn_count(n_learn, len(idx)):]

    def arrays(self) -> dict[str, np.ndarray]:
        out = {"trial": self.trial, "time": self.time, "Q": self.Q, "vision": self.vision,
               "mocap": self.mocap, "fk": self.fk}
        if self.dropped is not None:
            out["dropped"] = self.dropped
        return out


def cache_dir() -> Path:
    """Where generated trials (and the δ-rule's FK start) are cached: armar/ in the per-user
    cell cache folder (suite.cache.default_folder: $BODYSCHEMA_CACHE, else
    $XDG_CACHE_HOME/bodyschema, else ~/.cache/bodyschema), which is refused when others could
    write it (suite.cache.check_folder), as the cell cache is."""
    from suite.cache import check_folder, default_folder

    root = default_folder()
    check_folder(root)
    return root / "armar"


def cached_recording(stem: str, compute) -> Recording:
    """The recording cached as cache_dir()/<stem>.npz (read without pickle; a damaged file is
    computed anew), else `compute()` written there atomically; its key is `stem`."""
    path = cache_dir() / f"{stem}.npz"
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as npz:
                return Recording(**{k: npz[k] for k in ("trial", "time", "Q", "vision", "mocap",
                                                        "fk")}, key=stem,
                                 dropped=npz["dropped"] if "dropped" in npz.files else None)
        except Exception:  # a damaged cache entry is regenerated
            pass
    rec = compute()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **rec.arrays())
    return dataclasses.replace(rec, key=stem)


def n_learn_of(p: dict) -> int | float:
    """The cell parameter n_learn (`--set n_learn=...`): a count of samples >= 1 (default
    N_LEARN = 5,000, the thesis's) or a fraction 0 < n_learn < 1 of each trial; else
    UsageError."""
    value = p.get("n_learn", N_LEARN)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) \
            or value <= 0 or (value >= 1 and value != int(value)):
        raise UsageError(f"n_learn must be a whole number of samples >= 1 or a fraction "
                         f"0 < n_learn < 1 of each trial, got {value!r}")
    return float(value) if value < 1 else int(value)


def learn_count(n_learn: int | float, n: int) -> int:
    """The learning samples of a trial of n: n_learn, or round(n_learn * n) for a fraction."""
    return int(round(n_learn * n)) if 0 < n_learn < 1 else int(n_learn)


def _columns(n_dof: int = N_DOF) -> tuple[list[str], list[str]]:
    xyz = ("x", "y", "z")
    need = ["trial", "time", *(f"q{j}" for j in range(1, n_dof + 1)),
            *(f"vision_{c}" for c in xyz), *(f"mocap_{c}" for c in xyz)]
    return need, [f"fk_{c}" for c in xyz]


def write_recording(rec: Recording, path) -> Path:
    """`rec` in the documented format: CSV (17 significant digits, so it reads back exactly) or
    NPZ, by the suffix of `path`; written atomically."""
    cols = {"trial": rec.trial if rec.trial.dtype.kind == "U" else rec.trial.astype(int),
            "time": rec.time}
    cols.update({f"q{j + 1}": rec.Q[:, j] for j in range(rec.Q.shape[1])})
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


def problems_error(path, problems: list[str], tail: str = "") -> RecordingError:
    """One error listing every problem of the file at `path`."""
    if len(problems) == 1:
        text = f"recording {path}: {problems[0]}"
    else:
        text = f"recording {path}: {len(problems)} problems:\n" + \
            "\n".join(f"  - {p}" for p in problems)
    return RecordingError(text + (f"\n{tail}" if tail else ""))


ZIP_MAGIC, NPY_MAGIC, PICKLE_MAGIC = (b"PK\x03\x04", b"PK\x05\x06"), b"\x93NUMPY", b"\x80"


def _read_npz(path: Path, data: bytes) -> dict[str, np.ndarray]:
    # never with pickle: an object array in a user's file is refused, not unpickled
    if data.startswith(NPY_MAGIC):
        raise problems_error(path, ["a single NumPy array (.npy), not an .npz archive of named "
                               "columns; write it with numpy.savez(path, trial=..., time=..., "
                               "...)"])
    if not data.startswith(ZIP_MAGIC):
        what = ("it is a Python pickle, which is never loaded" if data.startswith(PICKLE_MAGIC) else
                f"it starts with {data[:8]!r}")
        raise problems_error(path, [f"not a NumPy .npz archive ({what}); write it with numpy.savez "
                               "(or as CSV)"])
    try:
        npz = np.load(io.BytesIO(data), allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - zipfile, zlib, EOF: a damaged archive
        raise problems_error(path, [f"not a NumPy .npz archive ({type(exc).__name__}: {exc}); "
                               "write it with numpy.savez (or as CSV)"]) from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise problems_error(path, ["not a NumPy .npz archive of named columns"])
    cols, problems = {}, []
    with npz:
        for name in npz.files:
            try:
                arr = npz[name]
            except ValueError as exc:
                problems.append(f"array {name!r} holds Python objects (pickled data is never "
                                "loaded): save numeric arrays" if "pickle" in str(exc)
                                else f"array {name!r} cannot be read: {exc}")
                continue
            except Exception as exc:  # noqa: BLE001 - a damaged member
                problems.append(f"array {name!r} cannot be read ({type(exc).__name__}: {exc})")
                continue
            if not isinstance(arr, np.ndarray):
                problems.append(f"member {name!r} is not a NumPy array")
            elif arr.ndim != 1:
                problems.append(f"array {name!r} has shape {arr.shape}; each column is one "
                                "1-D array with a value per sample")
            elif arr.dtype.kind not in "biuf" and not (name == "trial" and arr.dtype.kind == "U"):
                problems.append(f"array {name!r} is not numeric (dtype {arr.dtype})")
            else:
                cols[name] = arr
    sizes = {name: len(arr) for name, arr in cols.items()}
    if len(set(sizes.values())) > 1:
        problems.append("the arrays differ in length: " +
                        ", ".join(f"{k} {v}" for k, v in sizes.items()))
    if problems:
        raise problems_error(path, problems)
    return cols


def _read_csv(path: Path, data: bytes) -> dict[str, np.ndarray]:
    import pandas as pd

    try:
        df = pd.read_csv(io.BytesIO(data))
    except UnicodeDecodeError:
        raise problems_error(path, ["not a text CSV file (it is not UTF-8 text); a NumPy archive "
                               "must be named .npz"]) from None
    except pd.errors.EmptyDataError:
        raise problems_error(path, ["no header row (the first line names the columns)"]) from None
    except Exception as exc:  # pandas' own message says where the text is wrong
        text = str(exc).strip().removeprefix("Error tokenizing data. C error: ")
        raise problems_error(path, [f"cannot read it as CSV: {text}"]) from None
    df.columns = [str(c).strip() for c in df.columns]
    cols, problems = {}, []
    for name in df.columns:
        raw = df[name]
        values = pd.to_numeric(raw, errors="coerce")
        if name == "trial" and values.isna().to_numpy().any() and raw.notna().all():
            cols[name] = raw.astype(str).str.strip().to_numpy().astype(str)   # text labels
            continue
        bad = np.flatnonzero(values.isna().to_numpy() & raw.notna().to_numpy())
        if len(bad):
            problems.append(f"column {name}: data row {bad[0] + 1} reads "
                            f"{str(raw.iloc[bad[0]])!r}, not a number ({len(bad)} such "
                            f"row{'s' if len(bad) > 1 else ''})")
        cols[name] = values.to_numpy(dtype=float)
    if problems:
        raise problems_error(path, problems)
    return cols


def read_columns(path: Path, data: bytes) -> dict[str, np.ndarray]:
    """The columns of an NPZ (by its name or its first bytes, whatever a link is named) or CSV."""
    if path.suffix.lower() == ".npz" or data.startswith((*ZIP_MAGIC, NPY_MAGIC)):
        return _read_npz(path, data)
    return _read_csv(path, data)


@functools.lru_cache(maxsize=1)
def checking_robot():
    """The robot a recording is checked with when none is given: the nominal ARMAR-IIIb left arm
    (its wrist marker), the chapter's inbuilt model."""
    return robots.load(armar3.NAME, site="wrist_marker")


ROBOT = "robot"  # the cell parameter naming the nominal ("inbuilt") model: --set robot=NAME|PATH


def nominal_robot(name_or_path: str | None = None, ee: str | None = None,
                  meshes: str = "load"):
    """The nominal ("inbuilt") model a cell's parameter `robot` names: the ARMAR-IIIb left arm
    (`checking_robot()`, the default), another named robot (`robots.load`) or a model file
    (MJCF, URDF) whose chain to its end point `ee` (a site or body; `robots.load`'s default) is
    all hinges, its asset files read or left out (`meshes`). It gives a recording's joint count
    and ranges, its FK when the file has no fk columns, and the robot drawn. Unknown:
    UsageError."""
    if name_or_path in (None, "", armar3.NAME) and ee is None:
        return checking_robot()
    key, digest = str(name_or_path or armar3.NAME), ""
    if key.lower().endswith(tuple(robots.files.FORMATS)) and Path(key).is_file():
        digest = hashlib.sha256(read_input(Path(key), "robot", UsageError)).hexdigest()
    return _nominal(key, digest, ee, meshes)


@functools.lru_cache(maxsize=8)
def _nominal(name_or_path: str, digest: str, ee: str | None = None, meshes: str = "load"):
    """The robot `name_or_path` names, a model file by the SHA-256 of its contents (a file
    changed in place is loaded anew)."""
    try:
        return robots.load(name_or_path, ee=ee, meshes=meshes)
    except robots.RobotError as exc:
        raise UsageError(f"--set {ROBOT}={name_or_path}"
                         + "".join(f" --set {k}={v}" for k, v in (("ee", ee), ("meshes", meshes))
                                   if v not in (None, "load")) + f": {exc}") from None


def robot_of(p: dict):
    """`nominal_robot` of a cell's parameters (robot, ee, meshes)."""
    return nominal_robot(p.get(ROBOT), **robot_options(p))


def _fk_of(robot):
    """The FK a recording without fk columns gets: the surrogate's inbuilt FK point on the
    ARMAR-IIIb (sensors.SURROGATE["fk_point_m"], as before), the site of any other model."""
    if robot is checking_robot():
        return inbuilt_fk(tuple(SURROGATE["fk_point_m"])).fk
    return robot.fk


def allow_extra_columns(p: dict) -> bool:
    """The cell parameter ALLOW_EXTRA (`--set allow_extra_columns=true`): columns beyond the
    format are then ignored instead of refused."""
    value = p.get(ALLOW_EXTRA, False)
    if not isinstance(value, bool):
        raise UsageError(f"{ALLOW_EXTRA} must be true or false, got {value!r}")
    return value


def load_recording(path, robot=None, allow_extra: bool = False,
                   digest: str | None = None) -> Recording:
    """Read and check a recording in the documented format (see the module docstring) against
    `robot` (default `checking_robot()`): its joint count, and the plausibility of the units
    (`plausibility`); columns beyond the format are refused unless `allow_extra`. The file is
    read once; `digest`, when given, is the SHA-256 its contents must have (the run's cells are
    keyed by it: a file changed since then is refused)."""
    rec, problems = load_with_problems(path, robot, allow_extra, digest)
    if problems:
        raise problems_error(path, problems)
    return rec


def read_recording_bytes(path, digest: str | None = None) -> tuple[bytes, str]:
    """(contents, SHA-256) of the recording file at `path`, read once as untrusted input; with
    `digest` (`Cell.file_digest`), a file whose contents changed since the run was prepared
    raises RecordingError."""
    data = read_input(Path(path), "recording", RecordingError)
    found = hashlib.sha256(data).hexdigest()
    if digest is not None and found != digest:
        raise RecordingError(f"recording {path}: changed since the run was prepared (its cells "
                             "are keyed by the contents it had then); run the command again")
    return data, found


def load_with_problems(path, robot=None, allow_extra: bool = False,
                       digest: str | None = None) -> tuple[Recording, list[str]]:
    """The recording at `path`, format checked (else RecordingError), and the list of its
    implausibilities on `robot` (`plausibility`; default `checking_robot()`), which
    `load_recording` raises and `bodyschema data check` prints beside what it could read."""
    path = Path(path)
    data, found = read_recording_bytes(path, digest)
    robot = robot or checking_robot()
    rec = _parsed(str(path.resolve()), found, robot, data, path)
    return rec, plausibility(rec, robot, allow_extra)


_PARSED: dict = {}  # (path, SHA-256 of its contents, robot) -> Recording, a few of them


def _parsed(path: str, digest: str, robot, data: bytes, shown: Path) -> Recording:
    """The recording in `data` (the contents of `path`, `shown` in messages as the user named
    it), format checked, memoized by contents: a file overwritten in place, even with its old
    time stamp, is read anew."""
    key = (path, digest, robot)   # the robot itself: another model of the same name is another FK
    if key not in _PARSED:
        rec = _parse(shown, data, robot.n_dof, _fk_of(robot))
        while len(_PARSED) >= 4:
            _PARSED.pop(next(iter(_PARSED)))
        _PARSED[key] = dataclasses.replace(rec, source=path, key=f"file-{digest[:16]}")
    return _PARSED[key]


def _parse(path: Path, data: bytes, n_dof: int, fk_of) -> Recording:
    cols = read_columns(path, data)
    need, fk_cols = _columns(n_dof)
    problems = []
    missing = [c for c in need if c not in cols]
    joints = sorted((c for c in cols if c.startswith("q") and c[1:].isdigit()),
                    key=lambda c: int(c[1:]))
    if len(joints) != n_dof:
        problems.append(f"wrong joint count: {len(joints)} joint columns "
                        f"({', '.join(joints) or 'none'}), the robot it is checked with has "
                        f"{n_dof} (q1 ... q{n_dof})")
        missing = [c for c in missing if not (c.startswith("q") and c[1:].isdigit())]
    if missing:
        problems.append(f"missing columns: {', '.join(missing)}")
    partial_fk = [c for c in fk_cols if c in cols]
    if partial_fk and len(partial_fk) < 3:
        problems.append(f"missing columns: {', '.join(c for c in fk_cols if c not in cols)} "
                        "(fk_x, fk_y, fk_z come together or not at all)")
    if problems:
        raise problems_error(path, problems, f"Expected columns: {', '.join(need)} and optionally "
                                        f"{', '.join(fk_cols)}")
    numeric = need + (fk_cols if partial_fk else [])
    labels = np.asarray(cols["trial"])
    text = labels.dtype.kind == "U"
    if text:
        labels = np.char.strip(labels)
        if (labels == "").any():
            problems.append(f"trial: {int((labels == '').sum())} rows without a label")
    table = np.column_stack([np.zeros(len(labels)) if c == "trial" and text else
                             np.asarray(cols[c], dtype=float) for c in numeric])
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if len(bad):
        shown = ", ".join(str(i + 1) for i in bad[:10]) + (" ..." if len(bad) > 10 else "")
        problems.append(f"{len(bad)} rows with NaN or inf values or missing fields (data rows "
                        f"{shown})")
    trial, time = (labels if text else table[:, 0]), table[:, 1]
    if not len(bad):
        if not text and not np.array_equal(trial, np.round(trial)):
            problems.append("trial must be whole numbers or text labels, found "
                            f"{sorted(set(trial[trial != np.round(trial)]))[:6]}")
        for k in np.unique(trial):
            t = time[trial == k]
            if (np.diff(t) <= 0).any():
                first = int(np.flatnonzero(np.diff(t) <= 0)[0])
                problems.append(f"unsorted time in trial {k}: time does not increase after its "
                                f"row {first + 1} ({t[first]:g} s then {t[first + 1]:g} s)")
    if problems:
        raise problems_error(path, problems)
    fk = table[:, -3:] if partial_fk else None
    Q = table[:, 2:2 + n_dof]
    if fk is None:
        fk = np.asarray(fk_of(Q), float)
    pos = 2 + n_dof
    ik_cols = [f"qik{j}" for j in range(1, n_dof + 1)]  # Fig. 7.5's (data.joint_recording)
    extra = tuple(c for c in cols if c not in need and c not in fk_cols and c not in ik_cols)
    return Recording(trial if text else trial.astype(int), time, Q, table[:, pos:pos + 3],
                     table[:, pos + 3:pos + 6],
                     fk, fk_recorded=bool(partial_fk), extra_columns=extra)


# ---------------------------------------------------------------------------- plausibility

ALLOW_EXTRA = "allow_extra_columns"  # the cell parameter that lets unknown columns through
ANGLE_MARGIN_RAD = 0.2     # encoders may read a little beyond the model's limits (offsets)
REACH_FACTOR, REACH_SLACK_M = 1.5, 0.1  # a hand position farther from the base is out of reach
OUT_OF_REACH_SHARE = 0.01  # ... for more than this share of a channel's samples (outliers pass)
MAX_STEP_S, MIN_STEP_S = 1.0, 1e-3  # the median time step of a vision-rate recording


def reach(robot) -> tuple[np.ndarray, float]:
    """(base (3,), reach in m): the anchor of the robot's first joint and the length of its chain
    from there to its site (the distances between consecutive joint anchors and from the last to
    the site do not change with the angles, so no posture puts the site farther away)."""
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    points = np.vstack([d.xanchor[robot.joint_ids], d.site_xpos[robot.site_id]])
    return points[0].copy(), float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def plausibility(rec: Recording, robot, allow_extra: bool = False) -> list[str]:
    """What in `rec` does not fit its documented units on `robot`, each with what to change:
    joint angles outside the robot's ranges by more than ANGLE_MARGIN_RAD ("looks like
    degrees"), hand positions beyond the arm's reach from its base ("looks like millimetres"),
    a median time step outside [MIN_STEP_S, MAX_STEP_S] ("looks like milliseconds"), and
    columns the format does not have (unless `allow_extra`)."""
    problems = []
    lim = robot.joint_ranges
    lo, hi = lim[:, 0] - ANGLE_MARGIN_RAD, lim[:, 1] + ANGLE_MARGIN_RAD
    for j in range(rec.Q.shape[1]):
        q = rec.Q[:, j]
        out = (q < lo[j]) | (q > hi[j])
        if out.any():
            deg = np.radians(q)
            hint = ("looks like degrees; give the angles in radians" if
                    ((deg >= lo[j]) & (deg <= hi[j])).all() else
                    "are they in radians, the columns in the robot's chain order?")
            problems.append(f"q{j + 1} (joint {robot.joint_names[j]} of {robot.name}, range "
                            f"[{lim[j, 0]:.3g}, {lim[j, 1]:.3g}] rad): {out.sum():,} of "
                            f"{len(q):,} samples beyond it by more than {ANGLE_MARGIN_RAD:g} rad, "
                            f"values {q.min():.4g} ... {q.max():.4g}: {hint}")
    base, length = reach(robot)
    limit = REACH_FACTOR * length + REACH_SLACK_M
    channels = ("vision", "mocap") + (("fk",) if rec.fk_recorded else ())
    for name in channels:
        dist = np.linalg.norm(getattr(rec, name) - base, axis=1)
        far = dist > limit
        if far.mean() > OUT_OF_REACH_SHARE:
            ratio = float(np.median(dist)) / length
            hint = ("looks like millimetres; give positions in metres" if ratio >= 200 else
                    "looks like centimetres; give positions in metres" if ratio >= 20 else
                    "are they in metres, in the robot's base frame (registered onto it)?")
            problems.append(f"{name}_x/y/z: {far.sum():,} of {len(dist):,} positions farther "
                            f"than {limit:.3g} m from the base of {robot.name} (its first joint; "
                            f"the arm reaches {length:.3g} m), median distance "
                            f"{np.median(dist):.4g}: {hint}")
    for k in rec.trials:
        t = rec.time[rec.of(k)]
        if len(t) < 2:
            continue
        step = float(np.median(np.diff(t)))
        if step > MAX_STEP_S:
            hint = ("looks like milliseconds; give time in seconds" if step <= 1000 * MAX_STEP_S
                    else "time must be in seconds")
            problems.append(f"time, trial {k}: median step {step:.4g} > {MAX_STEP_S:g} s "
                            f"(slower than one sample a second): {hint}")
        elif step < MIN_STEP_S:
            problems.append(f"time, trial {k}: median step {step:.4g} < {MIN_STEP_S:g} s "
                            "(faster than 1 kHz, no camera's rate): time must be in seconds")
    if rec.extra_columns and not allow_extra:
        problems.append(f"unknown columns: {', '.join(rec.extra_columns)} (not in the format; "
                        "a pandas index is written unless index=False): remove them, or let "
                        f"them through (ignored) with --set {ALLOW_EXTRA}=true")
    return problems


def check_recording(path, n_learn: int = N_LEARN, robot=None, allow_extra: bool = False,
                    digest: str | None = None) -> Recording:
    """`load_recording`, and every trial longer than n_learn; every problem in one error."""
    rec, problems = load_with_problems(path, robot, allow_extra, digest)
    short = [f"trial {k}: {len(rec.of(k))} rows" for k in rec.trials
             if len(rec.of(k)) <= learn_count(n_learn, len(rec.of(k))) or
             (0 < n_learn < 1 and learn_count(n_learn, len(rec.of(k))) < 1)]
    if short and 0 < n_learn < 1:
        problems.append(f"each trial needs learning and evaluation samples (n_learn = "
                        f"{n_learn:g} of its rows): {', '.join(short)}")
    elif short:
        problems.append(f"each trial needs more than n_learn = {n_learn} rows (learning + "
                        f"evaluation): {', '.join(short)}")
    if problems:
        raise problems_error(path, problems)
    return rec
