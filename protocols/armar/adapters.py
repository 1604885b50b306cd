"""Learner adapters of chapter 7: a recorded channel as a learner (`Observed`: vision and the
inbuilt FK in Table 7.1 and the FK column of Tables 7.2-7.6, the IK angles of Fig. 7.5), LWPR
pretrained on the inbuilt FK (`Pretrained`, Table 7.6), and the inbuilt FK as a KBM control net
(`fk_control_net`, `cached_fk_net`: the δ-rule's start in Tables 7.4 and 7.5, fitted over the
nominal model's joint box). `data` puts them in place; a
learner spec names `Observed` as `protocols.armar.adapters:Observed:channel=...`.
"""
from __future__ import annotations

import hashlib

import numpy as np

import learners
from suite.io import atomic_path

from .recording import Recording, cache_dir


class Observed:
    """A recorded channel as a predictor (Table 7.1, the FK column of Tables 7.2-7.6): the data
    gives it the channel's values as test inputs, and it predicts them. `channel` ('vision',
    'fk'; 'ik' for Fig. 7.5's reconstructed angles) tells the data function which channel."""

    def __init__(self, channel: str = "vision"):
        self.channel = channel

    def get_params(self, deep=False):
        return {"channel": self.channel}

    def set_params(self, **params):
        for k, v in params.items():
            setattr(self, k, v)
        return self

    def fit(self, X, y):
        if self.channel not in (*CHANNELS, "ik"):
            raise ValueError(f"channel must be one of {', '.join(CHANNELS)} or ik, got "
                             f"{self.channel!r}")
        self.n_features_in_ = np.asarray(X).shape[1]
        return self

    def predict(self, X):
        return np.asarray(X, float)


CHANNELS = ("vision", "fk")


class Pretrained:
    """LWPR (or any learner with partial_fit) that first learns `init` = (X0, Y0) in one
    shuffled pass (Table 7.6: FK-generated data) and then the training data as its own `fit`
    would (n_passes shuffled passes); without init, its own fit. Queries that miss (LWPR's
    `return_misses`) predict NaN, so that errors count only answered queries."""

    def __init__(self, model, init=None, seed: int = 0):
        self.model, self.init, self.seed = model, init, seed

    def __getattr__(self, name):
        if name in ("model", "init", "seed"):
            raise AttributeError(name)
        return getattr(self.model, name)

    def fit(self, X, y):
        if self.init is None:
            self.model.fit(X, y)
            return self
        rng = np.random.default_rng(self.seed)
        X0, Y0 = self.init
        order = rng.permutation(len(X0))
        self.model.partial_fit(X0[order], Y0[order])
        for _ in range(int(getattr(self.model, "n_passes", 1))):
            order = rng.permutation(len(X))
            self.model.partial_fit(X[order], y[order])
        return self

    def predict(self, X):
        P, miss = self.model.predict(X, return_misses=True)
        P = np.array(P, float)
        P[np.asarray(miss).reshape(len(P), -1).any(axis=1)] = np.nan
        return P

    def misses(self, X) -> float:
        """Share of queries (%) that miss for some output."""
        _, miss = self.model.predict(X, return_misses=True)
        return 100.0 * float(np.asarray(miss).reshape(len(X), -1).any(axis=1).mean())


def fk_control_net(Q: np.ndarray, fk: np.ndarray, alpha=None):
    """The inbuilt FK as a KBM: control points fitted by LLMS to the FK's predictions fk at the
    angles Q (thesis l. 3080); the minimum-norm solution where the angles do not determine
    every control point."""
    model = learners.create("kbm-llms")
    if alpha is not None:
        model.set_params(alpha=alpha)
    return model.fit(Q, fk).control_points_


FK_SAMPLES_PER_COEFFICIENT = 2  # postures over the joint box per KBM coefficient (3^n_dof)


def model_postures(limits: np.ndarray) -> np.ndarray:
    """Postures spread over the whole joint box `limits` (n_dof, 2): uniform, a fixed stream,
    FK_SAMPLES_PER_COEFFICIENT x 3^n_dof of them (they determine every control point)."""
    n_dof = len(limits)
    rng = np.random.default_rng(np.random.SeedSequence([7, n_dof]))
    n = FK_SAMPLES_PER_COEFFICIENT * 3 ** n_dof
    return rng.uniform(limits[:, 0], limits[:, 1], (n, n_dof))


def cached_fk_net(rec: Recording, learn: np.ndarray, alpha=None, model=None) -> np.ndarray:
    """Table 7.4's start, the inbuilt FK as a KBM control net (`fk_control_net`), cached on disk
    beside the trials (Tables 7.4, 7.5 and Fig. 7.1 share it). With `model` = (name, fk,
    limits) -- the nominal model's FK function and joint ranges -- fitted over the model's
    whole joint box (`model_postures`: chapter 7 starts from the inbuilt kinematics, not from
    their values at one trial's training angles only); without it (a recording whose fk columns
    are all the FK there is), fitted to the recorded FK at every recorded posture."""
    if model is not None:
        name, fk, limits = model
        # the model by what it computes (8 fixed postures), not by its name alone: an MJCF
        # file edited in place keeps its name
        probe = model_postures(np.asarray(limits, float))[:8]
        print_ = hashlib.sha1(np.ascontiguousarray(fk(probe), float).tobytes()).hexdigest()
        tag = f"model:{name}:{np.asarray(limits).tobytes().hex()}:{alpha}:{print_}"

        def compute():
            Q = model_postures(np.asarray(limits, float))
            return fk_control_net(Q, np.asarray(fk(Q), float), alpha)
    else:
        tag = f"{rec.key}:all:{alpha}"

        def compute():
            return fk_control_net(rec.Q, rec.fk, alpha)
    if not rec.key and model is None:
        return compute()
    path = cache_dir() / f"fknet-{hashlib.sha1(tag.encode()).hexdigest()[:16]}.npy"
    if path.is_file():
        try:
            return np.load(path, allow_pickle=False)
        except Exception:
            pass
    C = compute()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.save(fh, C)
    return C
