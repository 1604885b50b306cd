"""Fill words: learner parameter values that stand for a number only a cell's data knows.

A protocol writes `kbm-pls:e_max=measured-noise` where the thesis sets a hyper-parameter from a
measurement (the noise of the training data, the robot's inbuilt kinematics). This module is the
one registry of those words: each has one meaning, and a stand-in value with which a spec is
validated before a run. The harness (`suite.schedules`) replaces every word a new model's
parameters hold by the value the cell's data measured (`Data.fills`, word -> value); a word the
data does not measure is an error naming the words it does.

Learners accept the words they can take among their parameter values (`StrOptions(words(...))`)
and refuse them in `fit`, so a model that was not filled in cannot run by mistake.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["FillWord", "WORDS", "words", "is_fill_word", "stand_ins", "fill"]


@dataclass(frozen=True)
class FillWord:
    word: str
    meaning: str      # what the data puts in its place, with the unit
    stand_in: Any     # a value of the right type, for checking a spec before any data exists


WORDS: dict[str, FillWord] = {w.word: w for w in (
    FillWord("measured-noise",
             "the mean absolute error of the training targets against the truth, per "
             "coordinate, pooled over the coordinates: one number (m for positions)", 1e-3),
    FillWord("measured-noise-max",
             "the largest of the coordinates' mean absolute errors of the training targets "
             "against the truth: one number (m for positions)", 1e-3),
    FillWord("measured-noise-per-coordinate",
             "each coordinate's mean absolute error of the training targets against the "
             "truth: one number per output (m for positions)", 1e-3),
    FillWord("inbuilt-fk",
             "the KBM control net that reproduces the robot's inbuilt (nominal) forward "
             "kinematics at the training configurations (a start for the δ-rule)", "zero"),
    FillWord("joint-range",
             "the range of each joint's limits of the cell's robot, one number per joint "
             "(rad; LWPR's norm_in: the expected variation of the inputs)", 1.0),
    FillWord("cell-robot",
             "the nominal model of the cell's robot: its name in the robots catalogue or its "
             "MJCF path, without the tool or offsets the true arm has (calib's robot)", "dh3"),
)}


def words(*names: str) -> set[str]:
    """The registered words among `names` (all of them if none is named); an unknown name is an
    error, so a learner cannot declare a word that means nothing."""
    unknown = [n for n in names if n not in WORDS]
    if unknown:
        raise KeyError(f"unknown fill word(s) {unknown}; registered: {', '.join(WORDS)}")
    return set(names or WORDS)


def is_fill_word(value) -> bool:
    return isinstance(value, str) and value in WORDS


def stand_ins(params: dict) -> dict:
    """`params` with every fill word replaced by its stand-in value."""
    return {k: (WORDS[v].stand_in if is_fill_word(v) else v) for k, v in params.items()}


def fill(model, values: dict, where: str = "this protocol's data"):
    """Set every parameter of `model` that holds a fill word to `values[word]`, or to
    `values[word](params)` where that is a function of the model's parameters (a value that
    depends on them, e.g. the inbuilt FK's control net on the opening angle; computed only when
    asked for). A word missing from `values` raises ValueError naming the parameter, the word
    and the words `where` measures. Models without get_params are returned as they are."""
    if not hasattr(model, "get_params"):
        return model
    params = model.get_params(deep=False)
    asked = {k: v for k, v in params.items() if is_fill_word(v)}
    missing = {k: v for k, v in asked.items() if v not in values}
    if missing:
        k, v = next(iter(missing.items()))
        offered = ", ".join(sorted(values)) or "none"
        raise ValueError(f"{k}={v!r}: {where} does not measure {v!r} ({WORDS[v].meaning}); "
                         f"it measures: {offered}")
    if asked:
        model.set_params(**{k: (values[v](params) if callable(values[v]) else values[v])
                            for k, v in asked.items()})
    return model
