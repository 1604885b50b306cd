"""I-SSGP (learners/issgp.py): its recursive least squares is the batch ridge solution."""
from __future__ import annotations

import numpy as np
import pytest

import learners
import robots
from learners.issgp import ISSGP


def _data(n=400, seed=0):
    body = robots.load("dh3")
    Q = np.random.default_rng(seed).uniform(-0.8, 0.8, (n, 3))
    return Q, body.fk(Q)


@pytest.mark.parametrize("batch", [1, 7, 400])
def test_one_pass_equals_batch_ridge_on_the_same_features(batch):
    Q, Y = _data()
    model = ISSGP(n_features=50, length_scale=[0.7, 0.9, 1.1], noise=0.05, random_state=3)
    for lo in range(0, len(Q), batch):
        model.partial_fit(Q[lo:lo + batch], Y[lo:lo + batch])
    Phi = model.features(Q)
    ridge = np.linalg.solve(Phi.T @ Phi + 0.05**2 * np.eye(100), Phi.T @ Y)
    assert np.abs(model.weights_ - ridge).max() < 1e-10
    assert model.n_samples_seen_ == len(Q)
    # the factor is A's Cholesky factor
    assert np.allclose(model.cholesky_.T @ model.cholesky_, Phi.T @ Phi + 0.05**2 * np.eye(100),
                       rtol=0, atol=1e-10)


def test_learns_kinematics_and_is_deterministic():
    Q, Y = _data(2000)
    Qt, Yt = _data(300, seed=1)
    a = learners.create("issgp:n_features=300,noise=0.001").fit(Q, Y)
    b = learners.create("issgp:n_features=300,noise=0.001").fit(Q, Y)
    err_mm = np.linalg.norm(a.predict(Qt) - Yt, axis=1).mean() * 1000
    assert err_mm < 5.0                      # a 3-DoF arm of 600 mm reach
    assert np.array_equal(a.predict(Qt), b.predict(Qt))
    assert a.predict(Qt[:, :]).shape == (300, 3)


def test_bad_length_scale_is_named():
    with pytest.raises(ValueError, match="length_scale must be one positive number or 3"):
        ISSGP(length_scale=[1.0, 2.0]).fit(*_data(10))
