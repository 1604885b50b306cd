"""The scikit-learn tags every learner of this project declares, written once (in the manner of
scikit-learn's `MultiOutputMixin`)."""
from __future__ import annotations


class FiniteMultiOutputMixin:
    """Inputs are joint angles (and rates): any finite real is valid, none may be missing; the
    targets are one output (n_samples,) or several (n_samples, n_outputs).

    Put it before `RegressorMixin` in the bases, as scikit-learn puts its mixins before
    `BaseEstimator`; a learner that differs (decomposition: poses only, never one output) sets
    its difference in its own `__sklearn_tags__` on top of these."""

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        tags.target_tags.single_output = True
        tags.target_tags.multi_output = True
        return tags
