"""Learners that live outside the project, run through `module:Class` specs in the tests."""
import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin


class MeanLearner(RegressorMixin, BaseEstimator):
    """Predicts the mean training output: a deliberately poor but valid plug-in."""

    def __init__(self, shrink=0.0):
        self.shrink = shrink

    def fit(self, X, y):
        self.mean_ = (1.0 - getattr(self, "shrink", 0.0)) * np.mean(np.asarray(y, float), axis=0)
        return self

    def predict(self, X):
        return np.tile(self.mean_, (len(X), 1))


class BrokenLearner(RegressorMixin, BaseEstimator):
    """Fails to fit whenever it sees more than `limit` samples, else predicts the mean."""

    def __init__(self, limit=1000):
        self.limit = limit

    def fit(self, X, y):
        if len(X) > self.limit:
            raise RuntimeError(f"cannot cope with {len(X)} samples")
        self.mean_ = np.mean(np.asarray(y, float), axis=0)
        return self

    def predict(self, X):
        return np.tile(self.mean_, (len(X), 1))


class NaNLearner(MeanLearner):
    """Fits, then predicts NaN: a plug-in whose results must not count as valid."""

    def predict(self, X):
        return np.full((len(X), len(self.mean_)), np.nan)


class NeedsArguments(RegressorMixin, BaseEstimator):
    """A plug-in whose constructor cannot be called without arguments."""

    def __init__(self, width):
        self.width = width

    def fit(self, X, y):
        return self

    def predict(self, X):
        return np.zeros((len(X), 3))


class ExitLearner(MeanLearner):
    """Ends its own process while fitting more than `limit` samples (a crashing plug-in)."""

    def __init__(self, limit=1000):
        self.limit = limit

    def fit(self, X, y):
        if len(X) > self.limit:
            import os
            os._exit(3)
        return super().fit(X, y)


class SleepyLearner(MeanLearner):
    """Sleeps `seconds` in fit when it sees more than `limit` samples (a plug-in that hangs)."""

    def __init__(self, seconds=60.0, limit=1000):
        self.seconds = seconds
        self.limit = limit

    def fit(self, X, y):
        if len(X) > self.limit:
            import time
            time.sleep(self.seconds)
        return super().fit(X, y)


class HungryLearner(MeanLearner):
    """Allocates `gb` GB in fit when it sees more than `limit` samples."""

    def __init__(self, gb=4.0, limit=1000):
        self.gb = gb
        self.limit = limit

    def fit(self, X, y):
        if len(X) > self.limit:
            self.ballast_ = np.ones(int(self.gb * 2**30 / 8))
        return super().fit(X, y)


class Handshake(MeanLearner):
    """Fitting more than `limit` samples, touches the file `touch` (if given), then waits up to
    `timeout` s for the file `wait_for` (if given), raising if it never appears: cells of two
    protocols that can only both finish if they run at the same time."""

    def __init__(self, touch="", wait_for="", limit=0, timeout=60.0):
        self.touch = touch
        self.wait_for = wait_for
        self.limit = limit
        self.timeout = timeout

    def fit(self, X, y):
        if len(X) > self.limit:
            import os
            import time
            if self.touch:
                open(self.touch, "a").close()
            deadline = time.monotonic() + self.timeout
            while self.wait_for and not os.path.exists(self.wait_for):
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{self.wait_for} did not appear within {self.timeout} s")
                time.sleep(0.05)
        return super().fit(X, y)
