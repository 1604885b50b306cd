"""The parametric calibration learner `calib` (learners/calib.py): exact recovery of what its
parameters can express, an honest residual for what they cannot."""
from __future__ import annotations

import math

import numpy as np
import pytest

import learners
import robots
from learners.calib import Calibration, KinematicParameters, identifiable_basis


def _perturbed(name: str, params: str, size: float, seed: int = 1):
    """(nominal kinematics, injected raw parameters, true arm as a separate MjSpec model)."""
    kin = KinematicParameters(robots.load(name), params)
    basis, _ = identifiable_basis(kin)
    p = basis @ np.random.default_rng(seed).normal(size=basis.shape[1])
    p *= size / np.abs(p).max()
    return kin, p, robots.Robot(kin.model_spec(p), site="ee", name=f"{name}-true")


@pytest.mark.parametrize("name,params", [("dh6", "offsets"), ("dh6", "full"), ("ur5e", "full"),
                                         ("panda", "dh")])
def test_recovers_injected_parameters_from_noise_free_data(name, params):
    kin, p, true = _perturbed(name, params, 0.01)  # up to 10 mm / 0.57 deg per parameter
    rng = np.random.default_rng(2)
    Q = rng.uniform(-0.8, 0.8, (300, kin.n_dof))
    # the truth: an MjSpec compiled anew (not the learner's edited model), encoders read off
    Y = true.fk(Q + p[:kin.n_dof])
    model = learners.create(f"calib:robot={name},params={params}").fit(Q, Y)
    assert np.abs(model.raw_params_ - p).max() < 1e-8
    Qt = rng.uniform(-1.5, 1.5, (200, kin.n_dof))   # outside the training box too
    err_mm = np.linalg.norm(model.predict(Qt) - true.fk(Qt + p[:kin.n_dof]), axis=1) * 1000
    assert err_mm.max() < 1e-9
    assert model.residual_rms_mm_ < 1e-9 and model.n_params_ == np.linalg.matrix_rank(
        model.basis_)


def test_fewer_identifiable_parameters_than_raw_ones():
    """A turn of the UR5e's last joint does not move its flange point: 5 of 6 offsets are
    determined; the full set has 4 per joint and the point's 3 (27 of 45 on dh6)."""
    assert identifiable_basis(KinematicParameters(robots.load("ur5e"), "offsets"))[0].shape[1] == 5
    assert identifiable_basis(KinematicParameters(robots.load("dh6"), "full"))[0].shape[1] == 27


def test_encoder_offsets_and_a_longer_tool_are_within_full():
    """The arm of the thesis's tool experiments: encoder offsets and a 100 mm tool."""
    nominal = robots.load("dh6")
    true = robots.with_joint_offsets(robots.with_tool(nominal, 0.1), np.radians([2, -1, 3, 0, 1, -2]))
    Q = np.random.default_rng(3).uniform(-0.8, 0.8, (300, 6))
    model = Calibration(robot="dh6", params="full").fit(Q, true.fk(Q))
    assert model.residual_rms_mm_ < 1e-6
    offsets = Calibration(robot="dh6", params="offsets").fit(Q, true.fk(Q))
    assert offsets.residual_rms_mm_ > 1.0   # the tool is outside the offsets


def test_a_change_outside_the_model_is_reported_not_hidden():
    """An elastic last link: the tip sags by 1 mm per 10 cm of horizontal reach squared...
    a deformation depending on the pose that no rigid parameter expresses."""
    nominal = robots.load("dh6")
    Q = np.random.default_rng(4).uniform(-0.8, 0.8, (400, 6))
    Y = nominal.fk(Q)
    reach = np.linalg.norm(Y[:, :2], axis=1)
    Y[:, 2] -= 0.1 * reach**2             # 10 mm at 0.316 m reach
    model = Calibration(robot="dh6", params="full").fit(Q, Y)
    err = np.linalg.norm(model.predict(Q) - Y, axis=1) * 1000
    assert model.residual_rms_mm_ == pytest.approx(math.sqrt(np.mean(err**2)), rel=1e-9)
    assert model.residual_rms_mm_ > 0.5 and model.residual_max_mm_ >= model.residual_rms_mm_


@pytest.mark.parametrize("spec,match", [
    ("calib:robot=nope", "robot='nope'.*unknown robot"),
    ("calib:robot=ur5e", "6 joints but X has 3 columns"),
    ("calib:robot=cell-robot", "fill word"),
])
def test_bad_robot_is_named(spec, match):
    Q = np.zeros((5, 3))
    with pytest.raises(ValueError, match=match):
        learners.create(spec).fit(Q, np.zeros((5, 3)))


def test_targets_must_be_positions():
    with pytest.raises(ValueError, match="3 columns"):
        Calibration().fit(np.zeros((5, 3)), np.zeros(5))


def test_pickled_model_predicts_the_same():
    """MuJoCo models are not pickled: the fitted model rebuilds its nominal robot."""
    import pickle
    Q = np.random.default_rng(5).uniform(-0.5, 0.5, (50, 3))
    true = robots.with_joint_offsets(robots.load("dh3"), [0.01, -0.02, 0.03])
    model = Calibration(params="offsets").fit(Q, true.fk(Q))
    again = pickle.loads(pickle.dumps(model))
    assert np.array_equal(again.predict(Q), model.predict(Q))
    assert np.abs(model.joint_offsets_ - [0.01, -0.02, 0.03]).max() < 1e-8
