"""Learner specs as a person reads them: the learner's name and only the parameters that tell
it from the other specs it is shown with (reports, the recording's series names); the full
spec stays beside it (a tooltip, the entity path)."""
from __future__ import annotations

LONGEST_NAME = 40   # a display name longer than this is cut


def _spec_parts(spec: str):
    from learners import LearnerError, parse_spec
    try:
        parsed = parse_spec(spec)
    except (LearnerError, ValueError):
        return spec, {}
    return parsed.name, {k: str(v) for k, v in parsed.params.items()}


def display_names(specs) -> dict[str, str]:
    """Each learner spec's short name among `specs`: the learner's name, with only the
    parameters that tell it from another spec of the same learner ('kbm-delta (learning_rate=
    0.3)'); cut at LONGEST_NAME characters."""
    specs = list(dict.fromkeys(s for s in specs if s))
    parts = {s: _spec_parts(s) for s in specs}
    by_name: dict[str, list[str]] = {}
    for s, (name, _) in parts.items():
        by_name.setdefault(name, []).append(s)
    out = {}
    for name, group in by_name.items():
        keys = list(dict.fromkeys(k for s in group for k in parts[s][1]))
        differ = [k for k in keys if len({parts[s][1].get(k) for s in group}) > 1]
        for s in group:
            shown = ", ".join(f"{k}={parts[s][1][k]}" for k in differ if k in parts[s][1])
            text = f"{name} ({shown})" if shown else name
            out[s] = text if len(text) <= LONGEST_NAME else text[:LONGEST_NAME - 1] + "…"
    return out
