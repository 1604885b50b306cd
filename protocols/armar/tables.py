"""The train-set x test-set tables of chapter 7: the protocol class of the chapter
(`TableProtocol`, which checks a `--data` file before any cell runs), the scales of a table
(`matrix_variants`, `matrix_scales`) and the Markdown summaries beside the thesis's numbers
(`matrix_markdown`, `sensor_markdown`, `table_summary`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from suite.data import robot_options
from suite.protocol import ClaimResult, Protocol, Scale

import robots
from robots import armar3

from .recording import (N_LEARN, ROBOT, RecordingError, allow_extra_columns, check_recording,
                        n_learn_of, nominal_robot)
from .thesis import FK, JOINTS, LABELS, STATS5, THESIS, TRIAL_SPLITS, VISION


@dataclass(frozen=True)
class TableProtocol(Protocol):
    """A protocol of chapter 7: before any cell runs, a `data_path` (``--data``) is read and
    checked (format and units, `recording.check_recording`, against the nominal model the cell
    parameter `robot` names, `recording.nominal_robot`; `allow_extra_columns` lets columns
    beyond the format through; a file without fk columns needs `--robot` / `--set robot=...`
    named), so a bad file stops the run with its problems listed and nothing written. Cells of
    learners whose predictions can be missing (LWPR) are not recorded as point scenes (their NaN
    rows have no place in the generic scene); the chapter's drawer shows the trials.

    On a recording (`for_table`), the outputs present it, not the thesis's surrogate: the title
    and description `own_title` / `own_description` (templates of {arm}, {trials}, {k}: the
    nominal model and the recording's file, its trial labels and their count), the figure under
    that title, no thesis numbers beside the measured ones, claim notes about the surrogate
    dropped, and a claim that finds no rows of the thesis's trials T1-T3 "not evaluable" saying
    why (`one trial`, or the recording's own trial labels)."""

    own_title: str = ""
    own_description: str = ""
    # claims that hold by construction on the calibrated surrogate (`--set
    # surrogate=calibrated`): {claim id: reason}; on a table of that variant, `for_table` marks
    # them `by_construction`
    calibrated_by_construction: tuple = ()

    def cells(self, scale: str = "full", seed: int = 0, learners=None, overrides=None,
              add_learners=()):
        out = super().cells(scale, seed, learners, overrides, add_learners)
        from .simulation import surrogate_of
        for c in out:        # a surrogate that is not one stops the run before any cell
            surrogate_of(c.p)
        if learners:
            out = _with_references(out, super().cells(scale, seed, None, overrides))
        if add_learners:   # added learners are trained on each trial; the references are not
            out = [dataclasses.replace(c, index=i) for i, c in enumerate(
                c for c in out if c.learner not in add_learners or "train_trial" in c.p)]
        reads = {(c.p["data_path"], n_learn_of(c.p), allow_extra_columns(c.p),
                  c.p.get(ROBOT), tuple(robot_options(c.p).items()))
                 for c in out if c.p.get("data_path")}
        named = ROBOT in (overrides or {})
        for path, n_learn, allow, robot, options in sorted(reads, key=str):
            try:
                rec = check_recording(path, n_learn, robot=nominal_robot(robot, **dict(options)),
                                      allow_extra=allow)
            except RecordingError as exc:
                if named:
                    raise
                raise RecordingError(f"{exc}\n(checked against the default nominal model "
                                     f"{armar3.NAME}: name your arm's with --set "
                                     f"{ROBOT}=NAME|PATH)") from None
            if not rec.fk_recorded and not named:
                raise RecordingError(
                    f"recording {path}: no fk_x, fk_y, fk_z columns and no nominal model named: "
                    f"add the inbuilt FK's predictions as columns fk_x, fk_y, fk_z (m), or name "
                    f"the arm's nominal model with --set {ROBOT}=NAME|PATH (a named robot, "
                    f"{', '.join(robots.available())}, or an MJCF file with hinge joints and a "
                    f"site 'ee'; {armar3.NAME} for the ARMAR-IIIb)")
            out = by_trials(out, path, rec.trials)
        return [dataclasses.replace(c, record=False) if c.learner.startswith("lwpr") else c
                for c in out]


    def for_table(self, table) -> Protocol:
        own = recorded(table)
        if own is None:
            return self._on_variant(table)
        fmt = {"arm": own.arm, "trials": ", ".join(map(str, own.labels)), "k": len(own.labels)}
        title = (self.own_title or self.title.replace("ARMAR-IIIb", "{arm}")).format(**fmt)
        description = (self.own_description or "{arm}, trials {trials}.").format(**fmt)
        claims = tuple(dataclasses.replace(
            c, check=_on_recording(c.check, own.labels),
            note="" if "surrogate" in c.note.lower() else c.note,
            by_construction="") for c in self.claims)   # the surrogate's construction: not here
        figure = None if self.figure is None else _titled(self.figure, f"{self.id}: {title}")
        return dataclasses.replace(self, title=title, description=description, claims=claims,
                                   figure=figure)


    def _on_variant(self, table) -> Protocol:
        """This protocol, the claims that hold by construction on the calibrated surrogate
        marked so when `table` was measured on it."""
        if "surrogate" not in table or not (table["surrogate"] == "calibrated").any():
            return self
        why = dict(self.calibrated_by_construction)
        claims = tuple(dataclasses.replace(c, by_construction=why[c.id]) if c.id in why else c
                       for c in self.claims)
        return dataclasses.replace(self, claims=claims)


def counts_near_thesis(learner: str, thesis: list, factor: float = 2.0):
    """A check: the receptive fields per output (`n_rfs`) of `learner` trained on each trial
    within `factor` of the thesis's counts (its Table 7.3 / 7.6, row '# RFs')."""
    def check(rows, protocol):
        got = {}
        for k, want in zip((1, 2, 3), thesis):
            r = rows[(rows["learner"] == learner) & (rows["status"] == "ok")]
            r = r[label_text(r["train_trial"]) == str(k)] if "train_trial" in r else r.iloc[:0]
            if r.empty or "n_rfs" not in r or r["n_rfs"].isna().all():
                return ClaimResult(None, None, f"no n_rfs of {learner} trained on T_L^{k}")
            got[f"T_L^{k}"] = float(r["n_rfs"].mean())
        ok = all(w / factor <= v <= w * factor for v, w in zip(got.values(), thesis))
        return ClaimResult({"n_rfs": got, "thesis": list(thesis)}, bool(ok))
    return check


def fk_near_thesis(fk: str, thesis: dict, stat: str = "mean", rel: float = 0.25):
    """A check: the inbuilt FK's `stat` on each trial within `rel` of the thesis's (Table 7.4's
    FK column)."""
    def check(rows, protocol):
        r = rows[(rows["learner"] == fk) & (rows["status"] == "ok")]
        got = {}
        for split, want in thesis.items():
            v = r[r["split"] == split][stat]
            if v.empty:
                return ClaimResult(None, None, f"no rows of {fk} on split {split}")
            got[split] = float(v.mean())
        ok = all(abs(got[s] - thesis[s][stat]) <= rel * thesis[s][stat] for s in thesis)
        return ClaimResult({f"fk_{stat}": got, "thesis": {s: thesis[s][stat] for s in thesis}},
                           bool(ok))
    return check


@dataclass(frozen=True)
class OwnRecording:
    """What a results table says of the recording it was measured on: its files, the nominal
    model (`robot` parameter) and the trial labels."""

    sources: tuple[str, ...]
    robot: str
    labels: list

    @property
    def arm(self) -> str:
        files = ", ".join(Path(s).name for s in self.sources)
        arm = Path(self.robot).stem if self.robot.endswith((".xml", ".urdf")) else self.robot
        return f"{arm} (recording {files})"


def recorded(table) -> OwnRecording | None:
    """The recording `table`'s rows were measured on, None for the thesis's surrogate."""
    if "source" not in table:
        return None
    sources = sorted(set(str(s) for s in table["source"].dropna()) - {"simulated"})
    if not sources:
        return None
    robot = ", ".join(sorted(set(str(r) for r in table["robot"].dropna()))) \
        if "robot" in table else armar3.NAME
    labels = trial_labels(table)
    if "train_trial" not in table and "split" in table:   # channel tables: the trial splits
        labels = [s[1:] for s in dict.fromkeys(table["split"].dropna()) if str(s).startswith("T")]
    return OwnRecording(tuple(sources), robot, labels)


def _on_recording(check, labels):
    """`check`, which on a recording calls a claim that finds no rows of the thesis's trials
    "not evaluable: one trial" (one trial) or names the trials it has."""
    def checked(rows, protocol):
        res = check(rows, protocol)
        if res.holds is not None or "no rows" not in res.detail:
            return res
        if len(labels) <= 1:
            why = f"one trial ({', '.join(map(str, labels))}): the claim compares trials"
        else:
            why = (f"the claim is about the thesis's trials T1, T2, T3 of the ARMAR-IIIb; the "
                   f"recording's trials are {', '.join(map(str, labels))}")
        return ClaimResult(res.measured, None, f"not evaluable: {why}")
    return checked


def _titled(figure, title):
    """`figure`, its title replaced by `title`."""
    def draw(table, protocol, artifacts):
        fig = figure(table, protocol, artifacts)
        fig.suptitle(title, fontsize=10)
        return fig
    return draw


def joint_labels(table, n: int) -> list[str]:
    """Names of the n joints of the arm `table` was measured on: the ARMAR-IIIb's (thesis.JOINTS)
    on the surrogate, the nominal model's joint names on a recording (q1 ... qn if unknown)."""
    own = recorded(table)
    if own is None:
        return list(JOINTS[:n]) if n <= len(JOINTS) else [f"q{j + 1}" for j in range(n)]
    try:
        names = list(robots.load(own.robot).joint_names)
    except Exception:  # noqa: BLE001 - several robots or a file gone: neutral names
        names = []
    return names if len(names) == n else [f"q{j + 1}" for j in range(n)]


def _with_references(mine, default) -> list:
    """The cells of a table run with the user's learners (`--learner`): theirs trained on each
    trial (once each, whichever of the table's learners they replace), and the table's reference
    channels (the inbuilt FK, the vision: cells without a training trial) as they are."""
    seen, out = set(), []
    for c in [c for c in mine if "train_trial" in c.p] + \
            [c for c in default if "train_trial" not in c.p]:
        key = (c.learner, c.params, c.repetition)
        if key not in seen:
            seen.add(key)
            out.append(c)
    return [dataclasses.replace(c, index=i) for i, c in enumerate(out)]


def relabel_splits(splits, labels) -> tuple:
    """`splits` with the thesis's trials "T1".."T3" (all three, in place) replaced by the
    trials `labels` of a recording ("T<label>"); other splits ("train", "all", ...) kept."""
    splits = tuple(splits)
    if not set(TRIAL_SPLITS) <= set(splits) or list(labels) == [1, 2, 3]:
        return splits
    at = splits.index(TRIAL_SPLITS[0])
    rest = [x for x in splits if x not in TRIAL_SPLITS]
    return tuple(rest[:at]) + tuple(f"T{k}" for k in labels) + tuple(rest[at:])


def by_trials(cells, path, labels) -> list:
    """The cells of a recording whose trials are `labels` (not the thesis's 1, 2, 3): each
    learner trained on every trial (train_trial) and tested on every trial (splits "T<label>"),
    K x K; cells of other recordings and the surrogate's unchanged."""
    labels = list(labels)
    if labels == [1, 2, 3]:
        return cells
    out = []
    for c in cells:
        p = c.p
        if p.get("data_path") != path:
            out.append(c)
            continue
        if "train_trial" in p and str(p["train_trial"]) != str(TRIAL_SPLITS[0][1:]):
            continue            # the first trial's cell stands for every trial's
        if "splits" in p:
            p["splits"] = relabel_splits(p["splits"], labels)
        for k in labels if "train_trial" in p else (None,):
            q = dict(p, train_trial=k) if k is not None else p
            out.append(dataclasses.replace(c, params=tuple(sorted(q.items()))))
    return [dataclasses.replace(c, index=i) for i, c in enumerate(out)]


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
    ks = trial_labels(table)
    if recorded(table) is not None:   # a recording's own trials: its K x K matrix, no thesis
        thesis = thesis_fk = None
        splits = relabel_splits(splits, ks)
    head = "| test set | statistic | " + " | ".join(f"trained on T_L^{k}" for k in ks)
    head += " | FK |" if fk else " |"
    lines = [f"### {title or LABELS.get(learner, learner)}", "",
             f"`{learner}`; mm; measured (thesis); * = evaluated on T_E^k only.", "", head,
             "|---|---|" + "---:|" * (len(ks) + bool(fk))]

    def value(split, k, stat):
        r = rows[(rows["split"] == split) & (label_text(rows["train_trial"]) == str(k))]
        return float(r[stat].mean()) if len(r) and stat in r else None

    if misses:
        t = (thesis or {}).get("rfs", [None] * 3)
        cells = [_cell(value(splits[0], k, "n_rfs"), t[i], 0) for i, k in enumerate(ks)]
        lines.append("| | # RFs (per output) | " + " | ".join(cells) + (" | |" if fk else " |"))
    for split in splits:
        names = (["misses"] if misses else []) + list(stats)
        for stat in names:
            col = f"miss_pct_{split}" if stat == "misses" else stat
            cells = []
            for i, k in enumerate(ks):
                th = (thesis or {}).get(split, {}).get(stat)
                own = split == f"T{k}"
                text = _cell(value(split, k, col), th[i] if th else None,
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


def label_text(column):
    """A column of trial labels as text: whole numbers without a decimal point (a column that
    also holds NaN, the reference rows', reads 1 as 1.0), text as it is."""
    return column.map(lambda v: str(int(v)) if isinstance(v, (float, np.floating)) and
                      np.isfinite(v) and float(v).is_integer() else str(v))


def trial_labels(table) -> list:
    """The training trials of a table's cells: 1, 2, 3 on the surrogate, a recording's labels
    (in the order its cells ran) otherwise."""
    if "train_trial" not in table:
        return [1, 2, 3]
    seen = table.sort_values("index")["train_trial"] if "index" in table else table["train_trial"]
    out = []
    for k in seen.dropna():
        k = int(k) if isinstance(k, (float, np.floating)) and float(k).is_integer() else k
        if k not in out:
            out.append(k)
    return sorted(out) if all(isinstance(k, int) for k in out) else out


def sensor_markdown(table, protocol=None) -> str:
    """Table 7.1 measured beside the thesis: vision (Euclidean and per coordinate) and the
    inbuilt FK against the ground truth, mm."""
    own = recorded(table)
    th = THESIS["7.1"] if own is None else {k: {s: None for s in STATS5}
                                            for k in ("vision", "x", "y", "z", "fk")}
    lines = ["## Table 7.1: measured" + (" (thesis)" if own is None else "") + ", mm", "",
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
    lines += _dropped_lines(_ok(table, VISION))
    calibrated = "surrogate" in table and (table["surrogate"] == "calibrated").any()
    if own is None and calibrated:
        lines += ["", "Surrogate `calibrated`: these are its calibration targets (its free "
                  "parameters, `protocols.armar.sensors.SURROGATE`, were chosen to match them), "
                  "not claims. Axes are those of the model's torso frame (Simox: x to the "
                  "robot's right, y forward, z up)."]
    elif own is None:
        lines += ["", "Surrogate `physics`: a prediction from the sensors' physics "
                  "(`protocols.armar.physics.PARAMETERS`, each with its source; none fitted to "
                  "Tables 7.1-7.6), beside the thesis's numbers. Axes are those of the model's "
                  "torso frame (Simox: x to the robot's right, y forward, z up)."]
    else:
        lines += ["", f"Measured on the recording {', '.join(own.sources)} (nominal model "
                  f"{own.robot}, trials {', '.join(map(str, own.labels))}). Axes are those of "
                  "the recording's base frame."]
    return "\n".join(lines) + "\n"


def _dropped_lines(rows) -> list[str]:
    """The physics surrogate's frames without a vision sample, per trial (columns
    dropped_pct_T<k>, occluded_pct_T<k>, out_of_view_pct_T<k> of its vision rows)."""
    trials = sorted(c[len("dropped_pct_T"):] for c in rows.columns if c.startswith("dropped_pct_T")
                    and rows[c].notna().any())
    if not trials:
        return []
    parts = [f"T{k} {rows[f'dropped_pct_T{k}'].mean():.1f} % (hidden by the arm "
             f"{rows[f'occluded_pct_T{k}'].mean():.1f} %, out of view "
             f"{rows[f'out_of_view_pct_T{k}'].mean():.1f} %)" for k in trials]
    return ["", "Frames without a vision sample (not part of the recording: a trial's "
            "samples are frames with one): " + "; ".join(parts) + "."]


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
