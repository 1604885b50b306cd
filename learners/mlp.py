"""A multilayer perceptron (beyond the thesis): scikit-learn's MLPRegressor between input and
output standardisation, with early stopping, and an online variant by `partial_fit`.

Settings (the defaults) and how they were chosen: a grid over the architecture (32-32, 64-64,
128-128, 64-64-64) and the activation (tanh, relu) at alpha = 1e-4, then the L2 weight alpha
(1e-5, 1e-4, 1e-3) for the best, scored by the mean Euclidean error on a held-out quarter of
*training* data only (dh6 at m = 1000 and ur5e at m = 5000, Θ_intra(45°), σ = 0° and 2°; no
protocol's test set was drawn); Adam with learning rate 1e-3, early stopping on 10 % of the
fitted part after 20 epochs without improvement. Measured (held-out mean error, mm, on the
four sets): tanh beat relu for every architecture (the targets are smooth, sums of products of
sines and cosines); 128-128 tanh was best (13.5, 58.1, 3.4, 38.2) against 64-64-64 (18.7,
60.4, 3.8, 38.3), 64-64 (23.1, 61.2, 4.1, 38.1) and 32-32 (24.9, 63.4, 5.0, 38.9), at 3-9 s a
fit on one loaded core; alpha 1e-5 and 1e-4 gave the same errors to 0.01 mm, 1e-3 was worse on
one set (3.8 against 3.4). So: hidden=128-128, tanh, alpha=1e-4. At σ = 2° the error is the
noise's (the held-out targets are noisy). The search is `python -m suite.app.bench.mlp_search`.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.neural_network import MLPRegressor
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ._tags import FiniteMultiOutputMixin
from ._validation import check_X, check_X_y

__all__ = ["MLP", "parse_hidden"]


def parse_hidden(hidden) -> tuple[int, ...]:
    """Layer widths from "64-64" (or 64, or (64, 64)); a bad value is a ValueError."""
    if isinstance(hidden, (int, np.integer)) and not isinstance(hidden, bool):
        widths = (int(hidden),)
    elif isinstance(hidden, str):
        try:
            widths = tuple(int(w) for w in hidden.split("-"))
        except ValueError:
            widths = ()
    elif isinstance(hidden, (tuple, list)) and all(
            isinstance(w, (int, np.integer)) and not isinstance(w, bool) for w in hidden):
        widths = tuple(int(w) for w in hidden)
    else:
        widths = ()
    if not widths or min(widths) < 1:
        raise ValueError(f"hidden must give the layer widths as positive integers joined by "
                         f"'-' (e.g. hidden=64-64), got {hidden!r}")
    return widths


class MLP(FiniteMultiOutputMixin, RegressorMixin, BaseEstimator):
    """Multilayer perceptron (scikit-learn MLPRegressor), standardised, early stopping.

    tanh, Adam, input and output standardisation; `partial_fit` for online learning.

    Parameters
    ----------
    hidden : str, int or tuple, default "128-128"
        Hidden layer widths, "64-64" for two layers of 64.
    activation : {"tanh", "relu", "logistic"}, default "tanh"
    alpha : float, default 1e-4
        L2 weight of scikit-learn's MLPRegressor.
    learning_rate_init : float, default 1e-3
        Adam's step size.
    max_iter : int, default 2000
        At most this many epochs of a batch fit.
    early_stopping : bool, default True
        Hold out `validation_fraction` of a batch fit and stop after `n_iter_no_change` epochs
        without improvement (batch fits only: scikit-learn's partial_fit does not hold out).
    validation_fraction : float, default 0.1
    n_iter_no_change : int, default 20
    random_state : int, default 0
        Seeds the weights and the held-out part: fits are deterministic.

    The inputs and outputs are standardised by the mean and standard deviation of the fitted
    data (a batch fit) or of the first `partial_fit` batch (online: fixed from then on so that
    the network keeps meaning the same function; a one-sample first batch is centred on its
    sample with scale 1).
    """

    _parameter_constraints: dict = {
        "hidden": [str, Interval(Integral, 1, None, closed="left"), tuple, list],
        "activation": [StrOptions({"tanh", "relu", "logistic"})],
        "alpha": [Interval(Real, 0.0, None, closed="left")],
        "learning_rate_init": [Interval(Real, 0.0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "early_stopping": ["boolean"],
        "validation_fraction": [Interval(Real, 0.0, 1.0, closed="neither")],
        "n_iter_no_change": [Interval(Integral, 1, None, closed="left")],
        "random_state": [Interval(Integral, 0, None, closed="left")],
    }

    def __init__(self, hidden="128-128", activation="tanh", alpha=1e-4, learning_rate_init=1e-3,
                 max_iter=2000, early_stopping=True, validation_fraction=0.1,
                 n_iter_no_change=20, random_state=0):
        self.hidden = hidden
        self.activation = activation
        self.alpha = alpha
        self.learning_rate_init = learning_rate_init
        self.max_iter = max_iter
        self.early_stopping = early_stopping
        self.validation_fraction = validation_fraction
        self.n_iter_no_change = n_iter_no_change
        self.random_state = random_state

    def _check_params(self):
        parse_hidden(self.hidden)

    def _network(self) -> MLPRegressor:
        return MLPRegressor(hidden_layer_sizes=parse_hidden(self.hidden),
                            activation=self.activation, solver="adam", alpha=self.alpha,
                            learning_rate_init=self.learning_rate_init, max_iter=self.max_iter,
                            early_stopping=self.early_stopping,
                            validation_fraction=self.validation_fraction,
                            n_iter_no_change=self.n_iter_no_change, tol=1e-6,
                            random_state=self.random_state)

    def _scalers(self, X, Y):
        self.x_mean_, self.x_scale_ = X.mean(axis=0), X.std(axis=0)
        self.y_mean_, self.y_scale_ = Y.mean(axis=0), Y.std(axis=0)
        for s in (self.x_scale_, self.y_scale_):
            s[~(s > 1e-12)] = 1.0

    def _validated(self, X, y, reset):
        self._validate_params()
        self._check_params()
        X, y = check_X_y(self, X, y, reset, ensure_min_samples=1)
        if reset:
            self._y_1d = y.ndim == 1
        Y = y.reshape(len(y), -1)
        if not reset and Y.shape[1] != len(self.y_mean_):
            raise ValueError(f"y must have {len(self.y_mean_)} outputs as before, got {Y.shape[1]}")
        return X, Y

    def _scaled(self, Y):
        Z = (Y - self.y_mean_) / self.y_scale_
        return Z[:, 0] if Z.shape[1] == 1 else Z   # scikit-learn wants one output flat

    def fit(self, X, y):
        """Standardise, then train the network on (X, y) until early stopping."""
        X, Y = self._validated(X, y, reset=True)
        self._scalers(X, Y)
        net = self._network()
        held_out = math.ceil(float(self.validation_fraction) * len(X))
        if self.early_stopping and (held_out < 2 or len(X) - held_out < 1):
            net.set_params(early_stopping=False)   # too few samples to hold two out
        import warnings
        from sklearn.exceptions import ConvergenceWarning
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)  # max_iter is a stated budget
            net.fit((X - self.x_mean_) / self.x_scale_, self._scaled(Y))
        self.network_ = net
        self.n_iter_ = int(net.n_iter_)
        return self

    def partial_fit(self, X, y):
        """One Adam epoch over (X, y); the first call fixes the standardisation."""
        first = not hasattr(self, "network_")
        X, Y = self._validated(X, y, reset=first)
        if first:
            self._scalers(X, Y)
            self.network_ = self._network()
        # scikit-learn's partial_fit holds nothing out (also after a batch fit that did)
        self.network_.set_params(early_stopping=False)
        if getattr(self.network_, "best_loss_", 0.0) is None:
            self.network_.best_loss_ = np.inf   # early stopping tracked the validation score
        self.network_.partial_fit((X - self.x_mean_) / self.x_scale_, self._scaled(Y))
        self.n_iter_ = (0 if first else self.n_iter_) + 1   # Adam passes: one per call
        return self

    def predict(self, X):
        """Outputs (n_samples, n_outputs), or (n_samples,) when fitted on a 1-D y."""
        check_is_fitted(self, "network_")
        X = check_X(self, X)
        out = self.network_.predict((X - self.x_mean_) / self.x_scale_).reshape(len(X), -1)
        out = out * self.y_scale_ + self.y_mean_
        return out[:, 0] if self._y_1d else out

    @property
    def n_params_(self) -> int:
        """Weights and biases of the network."""
        check_is_fitted(self, "network_")
        return int(sum(w.size for w in self.network_.coefs_)
                   + sum(b.size for b in self.network_.intercepts_))
