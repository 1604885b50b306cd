"""How a learner meets a cell's data: `batch` (one fit, then every test split) or `online` (a
stream in batches, measured at checkpoints). Both return the rows of the results table and the
arrays a recording draws, for every kind of data (`suite.data`).

Options every protocol can set through its parameters:
- batch: `time_budget_s` with `probe_n`: fit first on the first probe_n samples; if that time,
  scaled to n_train by the learner's declared cost (`fit_cost(n)`, linear otherwise), exceeds
  the budget, the cell is `skipped` (its own status, with the reason) instead of fitted.
- online: `batch_size` (samples per partial_fit), `checkpoints` ("log": n_checkpoints
  log-spaced sample counts, or "every": after every batch).
- every schedule: a learner that declares the packages it needs (`bodyschema_requires`, import
  name -> install command) and finds one missing is `skipped` before any work, the reason
  naming the install command (`NOT_INSTALLED`); claims can tell such cells from others.
Every row carries the model's size `n_params` (its public `n_params_`), its iteration count
`n_iter` (`n_iter_`) and the samples it fitted `n_fit_samples` (`n_fit_samples_`, else all).
"""
from __future__ import annotations

import importlib
import math
import time

import numpy as np

import learners
from learners import fill

from .data import Data, fill_words_of
from .metrics import error_stats
from .table import NOT_INSTALLED, NOTHING_ANSWERED

SCHEDULES = ("batch", "online")
# the parameters each schedule reads, which every protocol of it may set (`--set`)
OPTIONS = {"batch": ("time_budget_s", "probe_n"),
           "online": ("batch_size", "checkpoints", "n_checkpoints")}


class Skipped(Exception):
    """A cell that is not run, with the reason (status `skipped`, not a failure)."""


def missing_packages(spec: str) -> list[str]:
    """Why the learner of `spec` cannot run here: one line per package it declares
    (`bodyschema_requires` on its class, import name -> install command) that does not import;
    empty when it can run (or declares nothing)."""
    cls = learners.resolve(learners.parse_spec(spec).name)
    out = []
    for module, install in (getattr(cls, "bodyschema_requires", None) or {}).items():
        try:
            importlib.import_module(module)
        except ImportError as exc:
            absent = isinstance(exc, ModuleNotFoundError) and exc.name == module
            why = "" if absent else f" (it does not import: {type(exc).__name__}: {exc})"
            out.append(f"the package {module!r}{why}; install it with: {install}")
    return out


def require(spec: str) -> None:
    """Skip (raise Skipped) a cell whose learner needs a package that is not installed: a
    learner that cannot run says so before any work, as benchopt's solvers do."""
    missing = missing_packages(spec)
    if missing:
        name = learners.parse_spec(spec).name
        raise Skipped(f"{NOT_INSTALLED}: learner {name!r} needs " + "; ".join(missing))


def check_learner(protocol, spec: str) -> None:
    """Refuse, before any cell runs, a learner spec that cannot run on `protocol`: a bad name,
    parameter or value (the learner's own constraints), an online protocol without
    partial_fit, inputs or targets of another kind than the learner declares, a fill word the
    protocol's data does not measure; a plug-in whose import or __init__ raises."""
    from .protocol import UsageError

    try:
        _check_learner(protocol, spec)
    except (UsageError, learners.LearnerError):
        raise
    except Exception as exc:  # noqa: BLE001 - a plug-in's own failure, named
        raise UsageError(f"learner {spec!r} cannot be created: {type(exc).__name__}: {exc} "
                         "(raised by the learner's module or __init__)") from None


def _check_learner(protocol, spec: str) -> None:
    from .loading import load_callable
    from .protocol import UsageError

    parsed = learners.parse_spec(spec)
    offered = fill_words_of(load_callable(protocol.data))
    for key, value in parsed.params.items():
        if fill.is_fill_word(value) and value not in offered:
            raise UsageError(f"learner {spec!r}: {key}={value!r} stands for "
                             f"{fill.WORDS[value].meaning}, which the data of protocol "
                             f"{protocol.id!r} does not measure; it measures: "
                             f"{', '.join(sorted(offered)) or 'no fill word'}")
    # parameters given as fill words (learners.fill) are checked with their stand-in values
    probe = learners.LearnerSpec(parsed.name, fill.stand_ins(parsed.params))
    learners.create(probe, validate=True)
    cls = learners.resolve(parsed.name)
    if protocol.schedule == "online" and not callable(getattr(cls, "partial_fit", None)):
        raise UsageError(f"learner {spec!r} has no partial_fit; protocol {protocol.id!r} learns "
                         "online and needs it (see the plug-in guide in README.md)")
    for what, needed in (("inputs", protocol.inputs), ("targets", protocol.targets)):
        own = getattr(cls, f"bodyschema_{what}", None)
        if own is not None and own != needed:
            raise UsageError(f"learner {spec!r} learns from {what} {own!r}; protocol "
                             f"{protocol.id!r} gives {what} {needed!r}")


def _attr(model, name):
    value = getattr(model, name, None)
    return value if isinstance(value, (int, float, np.integer, np.floating)) else None


def model_columns(model, data: Data, n_seen: int) -> dict:
    out = {"n_params": _attr(model, "n_params_"), "n_iter": _attr(model, "n_iter_"),
           "n_fit_samples": _attr(model, "n_fit_samples_")}
    if out["n_fit_samples"] is None:
        out["n_fit_samples"] = n_seen
    if data.model_columns is not None:
        out.update(data.model_columns(model))
    return out


def evaluate(predict, data: Data, record: bool):
    """(per split: stats, predict_s, verdict) and, when recording, the arrays of each split. The
    verdict: "ok"; "invalid" for non-finite predictions; where the data allows misses (a NaN is
    a query the learner leaves unanswered, `Data.allows_misses`) NaN predictions are ok, and a
    split without one answered query is "missed": measured too (a miss rate of 100 %), without
    error statistics. An inf is never a miss."""
    out, arrays = {}, {}
    for split, test in data.tests.items():
        t0 = time.perf_counter()
        P = np.asarray(predict(test.X), float)
        predict_s = time.perf_counter() - t0
        n = len(test.truth)
        if P.shape != test.truth.shape:
            if P.ndim == 0 or P.shape[0] != n or P.size != test.truth.size:
                # never reshaped into place: a (k, n) or flat (n * k,) array is not (n, k)
                want = (n, *test.truth.shape[1:]) if test.truth.ndim > 1 else (n,)
                out[split] = (error_stats(np.full(n, np.nan)), predict_s, {
                    "status": "invalid", "error": f"predictions of shape {P.shape}; expected "
                    f"{want} (n_samples, n_outputs)" + (" or (n_samples, 1)" if len(want) == 1
                                                        else "")})
                if record:
                    arrays[split] = {"X": test.X, "truth": test.truth,
                                     "pred": np.full(test.truth.shape, np.nan),
                                     "err": np.full(n, np.nan)}
                continue
            P = P.reshape(test.truth.shape)  # the same samples: (n, 1) for one output
        err = data.errors(P, test.truth)
        finite = np.isfinite(P)
        if finite.all():
            verdict = "ok"
        elif not data.allows_misses or np.isinf(P).any():
            verdict = "invalid"
        else:
            answered = finite.reshape(len(P), -1).all(axis=1)
            verdict = "ok" if answered.any() else "missed"
        out[split] = (error_stats(err), predict_s, verdict)
        if record:
            arrays[split] = {"X": test.X, "truth": test.truth, "pred": P, "err": err}
    return out, arrays


VERDICTS = {"ok": {},
            "invalid": {"status": "invalid", "error": "non-finite predictions (NaN or inf)"},
            # status ok: a measurement; the message says why its statistics are NaN
            "missed": {"error": f"{NOTHING_ANSWERED}: every prediction of this split is NaN "
                                "(a miss rate of 100 %), so no error statistics"}}


def _rows(data: Data, evaluated: dict, n_seen: int, fit_s: float, fit_cpu_s: float,
          columns: dict) -> list[dict]:
    return [{"split": split, "n_train": n_seen, "quantity": data.quantity, "unit": data.unit,
             **stats, "noise": data.noise, "range": data.range, "fit_s": fit_s,
             "fit_cpu_s": fit_cpu_s, "predict_s": predict_s, **columns, **data.columns,
             **(VERDICTS[verdict] if isinstance(verdict, str) else verdict)}
            for split, (stats, predict_s, verdict) in evaluated.items()]


def new_model(cell, data: Data):
    """The cell's learner. A learner with an unseeded `random_state` gets one derived from the
    cell (seed, protocol, repetition, learner spec, parameters): runs are deterministic across
    processes and --jobs, and every learner has its own stream."""
    model = learners.create(cell.learner)
    params = model.get_params(deep=False) if hasattr(model, "get_params") else {}
    if "random_state" in params and params["random_state"] is None:
        seed = cell.rng("learner", cell.learner, cell.params).integers(2**31 - 1)
        model.set_params(random_state=int(seed))
    fill.fill(model, data.fills, f"the data of protocol {cell.protocol!r}")
    return data.prepare(model) if data.prepare is not None else model


def _fit_cost(model, n: int) -> float:
    cost = getattr(model, "fit_cost", None)
    return float(cost(n)) if callable(cost) else float(n)


def batch(cell, data: Data):
    p = cell.p
    n_train = len(data.X)
    budget, probe_n = p.get("time_budget_s"), int(p.get("probe_n") or 0)
    est_fit_s = math.nan
    if budget is not None and 0 < probe_n < n_train:
        probe = new_model(cell, data)
        t0 = time.perf_counter()
        probe.fit(data.X[:probe_n], data.Y[:probe_n])
        t_probe = time.perf_counter() - t0
        est_fit_s = t_probe * _fit_cost(probe, n_train) / _fit_cost(probe, probe_n)
        if est_fit_s > float(budget):
            raise Skipped(f"too slow: fit {t_probe:.3g} s at m={probe_n}, predicted "
                          f"{est_fit_s:.3g} s at m={n_train} > budget {float(budget):g} s",
                          {"est_fit_s": est_fit_s})
    model = new_model(cell, data)
    refuse_impossible_fit(model, data)
    if cell.record and "keep_history" in getattr(model, "get_params", dict)():
        model.set_params(keep_history=True)  # iterative learners: the net at every iteration
    # fit_s is wall time, fit_cpu_s the process's CPU time (one BLAS thread in a worker): the
    # wall time of cells that share a core with others counts the others' work too
    t0, c0 = time.perf_counter(), time.process_time()
    model.fit(data.X, data.Y)
    fit_s, fit_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    evaluated, arrays = evaluate(model.predict, data, cell.record)
    extra = {"est_fit_s": est_fit_s} if budget is not None else {}
    rows = _rows(data, evaluated, n_train, fit_s, fit_cpu_s,
                 {**model_columns(model, data, n_train), **extra})
    artifacts = {}
    if cell.record:
        artifacts = {**arrays, "train": {"X": data.X, "observed": data.Y}, **data.artifacts}
        if data.model_artifacts is not None:
            artifacts.update(data.model_artifacts(model))
        if hasattr(model, "history_"):
            artifacts["nets_by_iteration"] = [C.copy() for C in model.history_]
        elif hasattr(model, "control_points_"):
            artifacts["nets"] = [(n_train, model.control_points_.copy())]
    return rows, artifacts


def refuse_impossible_fit(model, data: Data) -> None:
    """A fit that would allocate more than the cell's memory limit (RLIMIT_AS, set by the
    worker) is refused before it starts, by the learner's own estimate (`fit_memory`)."""
    import resource

    estimate = getattr(model, "fit_memory", None)
    limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    if not callable(estimate) or limit == resource.RLIM_INFINITY:
        return
    n_out = data.Y.shape[1] if data.Y.ndim == 2 else 1
    need = estimate(len(data.X), data.X.shape[1], n_out)
    if need > limit:
        raise MemoryError(f"the fit would allocate at least {need / 2**30:.1f} GB "
                          f"({len(data.X)} samples of {data.X.shape[1]} inputs), more than the "
                          f"cell's memory limit of {limit / 2**30:g} GB (--cell-memory)")


def checkpoints(n_total: int, n_points: int) -> np.ndarray:
    pts = np.unique(np.round(np.geomspace(1, n_total, n_points)).astype(int))
    return pts[pts >= 1]


def online(cell, data: Data):
    p = cell.p
    n_total, size = len(data.X), int(p.get("batch_size", 1))
    model = new_model(cell, data)
    every = p.get("checkpoints", "log") == "every"
    marks = set() if every else set(checkpoints(n_total, int(p.get("n_checkpoints", 20))).tolist())
    rows, artifacts, fit_s, fit_cpu_s = [], {}, 0.0, 0.0
    trace = np.full((len(data.trace[0]), data.Y.shape[1]) if data.trace else (0,), np.nan)

    def measure(n_seen, predict, at_time):
        evaluated, arrays = evaluate(predict, data, cell.record)
        extra = {} if at_time is None else {"time_s": at_time}
        rows.extend(_rows(data, evaluated, n_seen, fit_s, fit_cpu_s,
                          {**extra, **model_columns(model, data, n_seen)}))
        if cell.record:
            artifacts.update(arrays)
            if hasattr(model, "control_points_"):
                artifacts.setdefault("nets", []).append((n_seen, model.control_points_.copy()))

    def predict_trace(n_seen, predict):
        if data.trace is not None and cell.record:
            X, learned = data.trace
            sel = learned == n_seen
            if sel.any():
                trace[sel] = np.asarray(predict(X[sel]), float).reshape(int(sel.sum()), -1)

    start = data.start
    if start is None and hasattr(model, "initial_estimator"):
        try:
            n_out = data.Y.shape[1] if data.Y.ndim == 2 else 1
            start = model.initial_estimator(data.X.shape[1], n_out).predict
        except ValueError:  # a start that needs data (Alg. 8's linear init): no row at 0
            start = None
    if start is not None:
        measure(0, start, 0.0 if data.times is not None else None)
        predict_trace(0, start)
    for lo in range(0, n_total, size):
        hi = min(n_total, lo + size)
        t0, c0 = time.perf_counter(), time.process_time()
        model.partial_fit(data.X[lo:hi], data.Y[lo:hi])
        fit_s += time.perf_counter() - t0
        fit_cpu_s += time.process_time() - c0
        predict_trace(hi, model.predict)
        if every or any(lo < c <= hi for c in marks):
            measure(hi, model.predict, None if data.times is None else float(data.times[hi - 1]))
    if cell.record:
        artifacts.update({"train": {"X": data.X, "observed": data.Y}, **data.artifacts})
        if data.trace is not None:
            artifacts["trace_pred"] = trace
    return rows, artifacts


def run(cell, data: Data):
    if cell.schedule == "batch":
        return batch(cell, data)
    if cell.schedule == "online":
        return online(cell, data)
    raise ValueError(f"unknown schedule {cell.schedule!r}; choose from {', '.join(SCHEDULES)}")
