"""The recording format of chapter 7: what `bodyschema run table-7.x --data PATH` reads (cell
parameter `data_path`), and what the surrogate's trials (`simulation`) are in memory.

A recording is one CSV (or NPZ with the same names as arrays) with one row per sample and the
columns

    trial                     1, 2 or 3 (all three present)
    time                      s, strictly increasing within each trial
    q1 ... q7                 encoder readings of the seven left-arm joints, rad, in chain
                              order (shoulder 1, shoulder 2, upper arm, elbow, under arm,
                              wrist 1, wrist 2)
    vision_x, vision_y, vision_z   the hand as stereo vision saw it, torso frame, m
    mocap_x, mocap_y, mocap_z      ground truth (motion capture) in the same torso frame, m:
                              register it first, e.g. with `sensors.register(mocap, vision)`
    fk_x, fk_y, fk_z          optional: the inbuilt FK's prediction at q1..q7, m; without them
                              the nominal model's point sensors.SURROGATE["fk_point_m"] is used

Rows are used in file order within a trial; each trial needs more than `n_learn` rows. The
first N_LEARN = 5,000 samples of each trial are for learning (T_L^k), the rest for evaluation
(T_E^k; Eq. 7.2-7.4). A file with missing columns, another joint count, non-finite values or
unsorted time raises `RecordingError` (a `suite.protocol.UsageError`: the command line exits
with 2 before anything is written) listing every problem. `write_recording` writes this format.
"""
from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from suite.io import atomic_path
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
