"""Data of experiments: what one cell learns from and is measured on.

A data function takes a `Cell` and returns a `Data`: training inputs and observed targets (in
the order an online schedule streams them), noise-free test sets by split, and the metric that
turns predictions into one error per test sample in the unit of its quantity. The schedules of
`suite.schedules` (batch, online) do the learning and measuring for every kind of data, so a new
kind of experiment is one data function here plus a protocol.

One module per kind: `kinematics` (positions from noisy joint angles), `dynamics` (torques of a
state box, the figure-eight trajectory).

A data function whose robot is the cell parameter `robot` declares it (`reads_robot`) and reads
it with `robot_of` / `robot(..., **robot_options(p))`: `--set ee=NAME` (its end point, a site or
body) and `--set meshes=skip` (its asset files left out) then reach every robot it builds.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

import robots
from learners import fill


@dataclass
class TestSet:
    X: np.ndarray          # (n, n_in) inputs
    truth: np.ndarray      # (n, n_out) or (n,) noise-free targets


@dataclass
class Data:
    """A cell's data.

    X, Y: training inputs and observed targets (Y with the sensor noise).
    tests: noise-free test sets by split name, in the protocol's split order.
    quantity, unit: what the errors measure ("position error", "mm").
    errors: (pred, truth) -> per-sample errors in `unit`.
    noise: the mean sensor noise of the training targets in `unit` (the thesis's v for
        positions), NaN where there is none to speak of.
    range: the extent of the true quantity in `unit` (norm of the per-coordinate ranges), the
        scale of "relative" errors; NaN where not measured.
    columns: further columns of every row (e.g. the per-coordinate noise, n_dof).
    fills: the fill words (`learners.fill`) this data measures, word -> value: a new model's
        parameters given as one of them (e.g. `e_max=measured-noise`) get the value.
    prepare: model -> model, run on every new model after the fills (e.g. a decomposition's
        layout).
    model_columns: model -> dict of columns measured on the fitted model.
    start: a predictor (X -> predictions) of the body the learner starts from; an online
        schedule measures it at 0 samples learned.
    times: (len(X),) the time at which each training sample has been learned, for online
        curves over time (column time_s).
    trace: (X_trace, learned_before): inputs that an online recording predicts, each by the
        model that had learned learned_before[j] training samples.
    artifacts: what a recording or figure draws beyond the predictions (e.g. a trajectory).
    model_artifacts: model -> dict of arrays of the fitted model that a figure draws.
    allows_misses: a learner may leave queries unanswered (NaN, e.g. LWPR's misses) and the
        metric accounts for them; a split without one answered query is measured too (status
        ok, NaN statistics: a miss rate of 100 %). Otherwise, and for an inf, a non-finite
        prediction makes the row `invalid`.
    """

    X: np.ndarray
    Y: np.ndarray
    tests: dict[str, TestSet]
    quantity: str
    unit: str
    errors: Callable[[np.ndarray, np.ndarray], np.ndarray]
    noise: float = float("nan")
    range: float = float("nan")
    columns: dict[str, Any] = field(default_factory=dict)
    fills: dict[str, Any] = field(default_factory=dict)
    prepare: Callable[[Any], Any] | None = None
    model_columns: Callable[[Any], dict] | None = None
    start: Callable[[np.ndarray], np.ndarray] | None = None
    times: np.ndarray | None = None
    trace: tuple[np.ndarray, np.ndarray] | None = None
    artifacts: dict[str, Any] = field(default_factory=dict)
    model_artifacts: Callable[[Any], dict] | None = None
    allows_misses: bool = False


def measures(*words: str):
    """Declare the fill words (`learners.fill`) a data function measures, the keys of the
    `Data.fills` it returns: a learner spec that asks for another word is refused before any
    cell runs (`suite.schedules.check_learner`). A data function without it measures none."""
    declared = frozenset(fill.words(*words))

    def mark(function):
        function.fill_words = declared
        return function
    return mark


def fill_words_of(function) -> frozenset:
    """The fill words a data function declares it measures (`measures`)."""
    return getattr(function, "fill_words", frozenset())


DATA_PATH = "data_path"  # the parameter of a recording file (`bodyschema run --data PATH`)


def reads(*params: str):
    """Declare the cell parameters a data function reads that its protocols need not give (it
    has defaults for them, e.g. chapter 7's n_learn, or reads them only when given): `--set`
    may give these beside the keys of a protocol's grid, fixed parameters and variants, and
    refuses any other (suite.runner.prepare). DATA_PATH among them, or among its
    `reads_files`, says it reads a recording file (`--data`); a data function without it takes
    none."""
    declared = frozenset(params)

    def mark(function):
        function.parameters = declared
        return function
    return mark


def checks(rules: dict):
    """Declare how `--set` values of some parameters a data function reads are checked
    (suite.params): {name: rule}, a rule taking the value and returning None when it is valid,
    else what it must be ("a number in [0, 50]"). For names whose type and range only the data
    function knows (chapter 7's physics parameters)."""
    declared = dict(rules)

    def mark(function):
        function.param_rules = {**getattr(function, "param_rules", {}), **declared}
        return function
    return mark


def rules_of(function) -> dict:
    """The `--set` checks a data function declares (`checks`)."""
    return getattr(function, "param_rules", {})


def reads_files(*params: str):
    """Declare the cell parameters that name files a data function reads (a recording given
    with `--data`: "data_path"): `runner.prepare` refuses a missing, unreadable or empty one
    before any cell runs and hashes each named file once per run into `Cell.files`, so the cell
    cache keys the cell on the file's contents (suite.cache); the data function can check it
    still reads those contents (`Cell.file_digest`)."""
    declared = tuple(dict.fromkeys(params))

    def mark(function):
        function.file_params = declared
        return function
    return mark


def file_params_of(function) -> tuple[str, ...]:
    """The parameters a data function declares name files it reads (`reads_files`)."""
    return getattr(function, "file_params", ())


def parameters_of(function) -> frozenset:
    """The optional cell parameters a data function declares it reads (`reads`, the files of
    `reads_files`, and ROBOT_OPTIONS when it reads its robot from `robot`, `reads_robot`)."""
    return getattr(function, "parameters", frozenset()) | frozenset(file_params_of(function)) \
        | (frozenset(ROBOT_OPTIONS) if robot_use_of(function) else frozenset())


# How the cell parameter `robot` is read as a model (robots.load): its end point (a site or body,
# `--set ee=NAME`) and its asset files (`--set meshes=skip`: left out, kinematics only). Every data
# function that builds its robot from `robot` declares `reads_robot` and passes them on
# (`robot_options`).
ROBOT_OPTIONS = ("ee", "meshes")
ROBOT_USES = ("kinematics", "dynamics")


def reads_robot(use: str = "kinematics"):
    """Declare that a data function builds its robot from the cell parameter `robot` (with
    `robot_options`): `--set ee=NAME` and `--set meshes=skip` are then settable. `use` is
    "dynamics" where it needs the model's inertias: a model whose moving bodies lack their
    masses (e.g. from meshes left out) is then refused before any cell (suite.params)."""
    if use not in ROBOT_USES:
        raise ValueError(f"use must be one of {', '.join(ROBOT_USES)}, got {use!r}")

    def mark(function):
        function.robot_use = use
        return function
    return mark


def robot_use_of(function) -> str | None:
    """What a data function needs of its robot (`reads_robot`): "kinematics", "dynamics", or
    None when it reads no robot from `robot`."""
    return getattr(function, "robot_use", None)


def robot_options(p: dict, name: str | None = None) -> dict:
    """The ROBOT_OPTIONS of a cell's parameters, as keywords of `robot` and `robots.load`, for
    its `robot`, or for another robot parameter's value `name` (e.g. start_robot): the end point
    `ee` only where that is the same model (another model keeps its own end point)."""
    same = name is None or name == p.get("robot")
    return {"ee": (p.get("ee") or None) if same else None, "meshes": p.get("meshes") or "load"}


@functools.lru_cache(maxsize=32)
def robot(name: str, tool_mm: float = 0.0, joint_offsets_deg: tuple = (),
          tool_mass_kg: float = 0.0, ee: str | None = None, meshes: str = "load") -> robots.Robot:
    """A named robot or model file with the variants a protocol asks for, cached per process: a
    tool of tool_mm (a longer last link, Eq. 6.6; with tool_mass_kg > 0 the heavy tool of
    section 6.2.3, its mass at the tip) and encoder offsets; its end point `ee` and asset files
    `meshes` (`robots.load`)."""
    body = robots.load(name, ee=ee, meshes=meshes)
    if tool_mm and tool_mass_kg:
        body = robots.with_heavy_tool(body, tool_mm / 1000.0, tool_mass_kg)
    elif tool_mm:
        body = robots.with_tool(body, tool_mm / 1000.0)
    if joint_offsets_deg:
        body = robots.with_joint_offsets(body, np.radians(joint_offsets_deg))
    return body


def robot_of(p: dict) -> robots.Robot:
    """The robot a cell's parameters describe (robot, tool_mm, joint_offsets_deg, ee, meshes)."""
    return robot(p["robot"], float(p.get("tool_mm", 0.0)), tuple(p.get("joint_offsets_deg", ())),
                 **robot_options(p))


def distinct_robots(cells) -> list[tuple[str, dict]]:
    """The (robot, `robot_options`) pairs of `cells` that name a robot, each once, in order."""
    out: dict = {}
    for cell in cells:
        name = cell.p.get("robot")
        if isinstance(name, str) and name:
            opts = robot_options(cell.p)
            out.setdefault((name, opts["ee"], opts["meshes"]), (name, opts))
    return list(out.values())


def robot_notes(cells) -> list[dict]:
    """What each robot of `cells` is made of (`robots.Robot.describe`: its end point and how it
    was chosen, its chain, the joints held and where), once per (robot, ee, meshes), for a
    run's manifest; a robot that cannot be loaded gives its error."""
    out = []
    for name, opts in distinct_robots(cells):
        try:
            note = robot(name, **opts).describe()
        except (robots.RobotError, ValueError) as exc:
            note = {"robot": name, "error": str(exc)}
        out.append({**note, "ee_given": opts["ee"], "meshes": opts["meshes"]})
    return out
