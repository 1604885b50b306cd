"""Types and ranges of `--set` values, checked before any cell runs (`check`, called by
`runner.check_overrides`).

Two sources, no per-protocol code:
- KINDS, declared here by parameter name, for the names that mean the same in every protocol:
  robots (a name of the catalogue or an MJCF file), sizes (positive integers), noise levels and
  angles (finite numbers, non-negative or positive), seeds and counts;
- the protocol's own values of a parameter (its fixed parameters, grid and variants at every
  scale) for every other name: a value must have their type (an integer where they are
  integers, a finite number where they are numbers, a bool, a string, a list), and `splits`
  must come from the splits the protocol names.
A parameter the protocol does not give a value (a data function's optional one, a schedule's
option) is checked by KINDS when it is declared there, else by the rule its data function
declares (`suite.data.checks`), else left to the data function."""
from __future__ import annotations

import math
from numbers import Real

from .protocol import UsageError


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool)


def positive_int(v):
    if not _is_int(v) or v <= 0:
        return "a positive integer"


def non_negative_int(v):
    if not _is_int(v) or v < 0:
        return "an integer >= 0"


def finite_non_negative(v):
    if not _is_num(v) or not math.isfinite(v) or v < 0:
        return "a finite number >= 0"


def finite_positive(v):
    if not _is_num(v) or not math.isfinite(v) or v <= 0:
        return "a finite number > 0"


def finite(v):
    if not _is_num(v) or not math.isfinite(v):
        return "a finite number"


def robot(v, ee=None, meshes="load", use=None):
    """A robot `robots.load` reads (with the end point `ee` and asset files `meshes` given with
    it); with use="dynamics", one whose inverse dynamics has the model's inertias."""
    import robots

    if not isinstance(v, str) or not v:
        return (f"a robot: one of {', '.join(robots.available())}, or the path of an MJCF (.xml) "
                "or URDF (.urdf) file")
    problem = robot_problem(v, ee, meshes, use)
    if problem:
        return f"a robot of `bodyschema robots` or an MJCF (.xml) or URDF (.urdf) file ({problem})"


def robot_problem(v: str, ee=None, meshes="load", use=None) -> str | None:
    """Why `robots.load(v, ee=ee, meshes=meshes)` cannot serve (None when it can)."""
    import robots

    try:
        body = robots.load(v, ee=ee, meshes=meshes)
    except robots.RobotError as exc:
        return str(exc)
    if use == "dynamics" and body.dynamics_problem:
        return f"this protocol learns inverse dynamics: {body.dynamics_problem}"
    return None


def robot_or_none(v, **options):
    """A start body, or "" for none (an online learner that starts from nothing)."""
    if v == "":
        return None
    problem = robot(v, **options)
    return problem and f'{problem}, or "" for none'


def end_point(v):
    if not isinstance(v, str) or not v:
        return "the name of a site or body of the robot's model"


def meshes(v):
    from robots import MESHES

    if v not in MESHES:
        return " or ".join(map(repr, MESHES)) + " (skip: its mesh geoms and asset files left out)"


KINDS = {
    "robot": robot, "start_robot": robot_or_none, "ee": end_point, "meshes": meshes,
    **dict.fromkeys(("n_train", "n_test", "n_total", "n_grid", "n_path", "nodes_per_dim",
                     "batch_size", "n_checkpoints", "probe_n", "samples_per_period",
                     "max_gaussians", "samples_per_gaussian", "max_eval", "substeps",
                     "overview_samples", "every", "ik_iter"), positive_int),
    **dict.fromkeys(("noise_deg", "noise_pct", "tool_mm", "tool_mass", "tool_length",
                     "link_mm", "time_budget_s", "start_s"), finite_non_negative),
    **dict.fromkeys(("delta_deg", "extra_delta_deg", "span_deg", "grid_deg", "period_s",
                     "length_s", "radius_mm", "periods"), finite_positive),
    "chain_seed": non_negative_int,
    # a trial of a recording: its label, a whole number or text (Fig. 7.5, --set trial=LABEL;
    # checked against the recording's trials by the protocol before any cell)
    "trial": lambda v: None if isinstance(v, (int, str)) and not isinstance(v, bool)
    else "a trial label (a whole number or text)",
}


def declared_values(protocol, name: str) -> list:
    """Every value the protocol gives parameter `name`, at any scale."""
    out = []
    if name in protocol.fixed:
        out.append(protocol.fixed[name])
    for sc in protocol.scales.values():
        if name in sc.fixed:
            out.append(sc.fixed[name])
        out += list(sc.grid.get(name, ()))
        out += [v[name] for v in sc.variants if name in v]
    return out


def _like(values: list):
    """A check that a value has the type of the protocol's own `values`, or None."""
    values = [v for v in values if v is not None]
    if not values:
        return None
    if all(isinstance(v, bool) for v in values):
        return lambda v: None if isinstance(v, bool) else "true or false"
    if all(_is_int(v) for v in values):
        return lambda v: None if _is_int(v) else "an integer"
    if all(_is_num(v) for v in values):
        return finite
    if all(isinstance(v, str) for v in values):
        return lambda v: None if isinstance(v, str) else "a string"
    if all(isinstance(v, (list, tuple)) for v in values):
        return lambda v: None if isinstance(v, (list, tuple)) else "a list ([...])"
    return None


def _splits(protocol):
    names = sorted({s for v in declared_values(protocol, "splits") if isinstance(v, (list, tuple))
                    for s in v if isinstance(s, str)})
    if not names:
        return None

    def check(v):
        if not isinstance(v, (list, tuple)) or not v or not all(isinstance(s, str) for s in v):
            return f"a non-empty list of splits from {', '.join(names)}"
        bad = [s for s in v if s not in names]
        if bad:
            return f"splits from {', '.join(names)} (not {', '.join(map(repr, bad))})"
    return check


def check(protocol, overrides: dict | None) -> None:
    """Refuse (UsageError naming the parameter, the value and what it must be) an override of
    the wrong type or out of range."""
    problems = []
    overrides = overrides or {}
    options = {k: overrides[k] for k in ("ee", "meshes") if k in overrides}  # data.ROBOT_OPTIONS
    use = _robot_use(protocol) if options or "robot" in overrides or "start_robot" in overrides \
        else None
    robots_of = [overrides["robot"]] if "robot" in overrides else declared_values(protocol, "robot")
    for name, value in overrides.items():
        if value is None and None in declared_values(protocol, name):
            continue
        if name == "splits":
            rule = _splits(protocol)
        else:
            rule = KINDS.get(name) or _data_rules(protocol).get(name) or \
                _like(declared_values(protocol, name))
        if name in ("robot", "start_robot") and rule in (robot, robot_or_none) \
                and not _bad_options(options):
            why = rule(value, **_options_for(options, name, value, robots_of), use=use)
        else:
            why = rule(value) if rule else None
        if why:
            problems.append(f"{name}={_show(value)} must be {why}")
    if options and not _bad_options(options):
        # the protocol's own robots, read as the options say (a robot given is checked above)
        for name in ("robot", "start_robot"):
            if name in overrides:
                continue
            for value in dict.fromkeys(v for v in declared_values(protocol, name)
                                       if isinstance(v, str) and v):
                why = robot_problem(value, **_options_for(options, name, value, robots_of),
                                    use=use)
                if why:
                    given = " ".join(f"{k}={_show(v)}" for k, v in options.items())
                    problems.append(f"{given} does not fit the protocol's {name}="
                                    f"{_show(value)}: {why}")
    if problems:
        raise UsageError(f"--set: protocol {protocol.id!r}: " + "; ".join(problems))


def _bad_options(options: dict) -> bool:
    return any(KINDS[k](v) for k, v in options.items())


def _options_for(options: dict, name: str, value, robots_of: list) -> dict:
    """The options robot parameter `name` (= `value`) is read with: `ee` names a point of the
    cell's robot (one of `robots_of`), and of start_robot only where that is the same model
    (`suite.data.robot_options`)."""
    if name == "robot" or value in robots_of:
        return dict(options)
    return {k: v for k, v in options.items() if k != "ee"}


def _robot_use(protocol) -> str | None:
    """What the protocol's data function needs of its robot (`suite.data.reads_robot`)."""
    from .data import robot_use_of
    from .loading import load_callable

    try:
        return robot_use_of(load_callable(protocol.data))
    except (ImportError, AttributeError, ValueError):   # a broken data path is reported elsewhere
        return None


def _data_rules(protocol) -> dict:
    """The `--set` checks the protocol's data function declares (`suite.data.checks`)."""
    from .data import rules_of
    from .loading import load_callable

    try:
        return rules_of(load_callable(protocol.data))
    except (ImportError, AttributeError, ValueError):   # a broken data path is reported elsewhere
        return {}


def _show(value) -> str:
    import json

    try:
        return json.dumps(list(value) if isinstance(value, tuple) else value)
    except (TypeError, ValueError):
        return repr(value)
