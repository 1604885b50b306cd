"""Plug-ins that misbehave, for tests/test_hostile.py (`tests.hostile_plugins:Name`)."""
import os
import subprocess
import time

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin


class _Mean(RegressorMixin, BaseEstimator):
    def fit(self, X, y):
        self.mean_ = np.mean(np.asarray(y, float), axis=0)
        return self

    def predict(self, X):
        return np.tile(self.mean_, (len(X), 1))


class Transposed(_Mean):
    """Predicts (n_outputs, n_samples): must not be reshaped into place and scored."""

    def predict(self, X):
        return super().predict(X).T


class Flat(_Mean):
    """Predicts a flat (n_samples * n_outputs,) array."""

    def predict(self, X):
        return super().predict(X).ravel()


class RaisesInInit(_Mean):
    def __init__(self):
        raise RuntimeError("this plug-in cannot be built")


class Sleepy(_Mean):
    """Sleeps `long_s` when fitting exactly `at` samples, else `short_s`."""

    def __init__(self, at=300, long_s=60.0, short_s=0.1):
        self.at, self.long_s, self.short_s = at, long_s, short_s

    def fit(self, X, y):
        time.sleep(self.long_s if len(X) == self.at else self.short_s)
        return super().fit(X, y)


class Spawner(_Mean):
    """Starts a child process (its pid appended to $HOSTILE_PIDFILE), then hangs."""

    def fit(self, X, y):
        child = subprocess.Popen(["sleep", "300"])
        with open(os.environ["HOSTILE_PIDFILE"], "a") as fh:
            fh.write(f"{child.pid}\n")
        time.sleep(300)
        return super().fit(X, y)


class Chatty(_Mean):
    """Prints as fast as it can for `seconds` while fitting (Python and a child process)."""

    def __init__(self, seconds=2.0):
        self.seconds = seconds

    def fit(self, X, y):
        child = subprocess.Popen(["yes", "child output"])
        end = time.monotonic() + self.seconds
        while time.monotonic() < end:
            print("x" * 1000)
        child.kill()
        child.wait()
        print("last words")
        return super().fit(X, y)
