"""The data of cmp-calibration: a known arm whose real body differs from its nominal model.

change (what the real arm has against the nominal model `robot`):
- "rigid": encoder offsets, link pose errors and a tool of 100 mm: every difference is within
  the parameters of a full calibration (`calib:params=full`);
- "elastic": the same, and an elastic arm that sags under gravity by `sag_mm` at its full
  horizontal reach (the sag grows with the square of the reach): a change no rigid parameter
  expresses.

The errors are deterministic per robot (a fixed stream): encoder offsets within ±2°, link
translations within ±3 mm and rotations within ±0.3° per chain body. Targets carry isotropic
Gaussian position noise of `noise_mm` per coordinate (a tracker's noise); tests are
noise-free, in Θ_intra(δ) and Θ_extra(δ) (outside the training box: joints beyond ±δ).
"""
from __future__ import annotations

import functools
import math

import numpy as np

import robots
from learners.calib import KinematicParameters
from suite.data import Data, TestSet, measures, reads, reads_robot, robot_options
from suite.data.kinematics import errors_mm
from suite.sampling import SAMPLERS, sample_intra

QUANTITY, UNIT = "position error", "mm"
CHANGES = ("rigid", "elastic")
TOOL_M = 0.1
OFFSET_DEG, LINK_MM, LINK_DEG = 2.0, 3.0, 0.3


@functools.lru_cache(maxsize=8)
def real_arm(robot: str, ee: str | None = None, meshes: str = "load"):
    """(the real arm as a Robot, its encoder offsets (n_dof,) rad, its reach in m): the
    nominal model (its end point `ee`, asset files `meshes`: `robots.load`) with a 100 mm tool
    and link pose errors, and the offsets its encoders read off by."""
    nominal = robots.load(robot, ee=ee, meshes=meshes)
    tooled = robots.with_tool(nominal, TOOL_M)
    kin = KinematicParameters(tooled, "dh")
    rng = np.random.default_rng(sum(map(ord, robot)))
    n, k = kin.n_dof, len(kin.bodies)
    p = np.zeros(kin.n_raw)
    p[:n] = np.radians(rng.uniform(-OFFSET_DEG, OFFSET_DEG, n))
    poses = np.hstack([rng.uniform(-LINK_MM, LINK_MM, (k, 3)) / 1000.0,
                       np.radians(rng.uniform(-LINK_DEG, LINK_DEG, (k, 3)))])
    p[n:] = poses.ravel()
    real = robots.Robot(kin.model_spec(p), site=tooled.site, name=f"{robot}-real")
    probe = real.fk(np.random.default_rng(0).uniform(-math.pi, math.pi, (4000, n)))
    reach = float(np.linalg.norm(probe[:, :2], axis=1).max())
    return real, p[:n].copy(), reach


def true_positions(robot: str, change: str, sag_mm: float, Q: np.ndarray,
                   options: dict | None = None) -> np.ndarray:
    real, offsets, reach = real_arm(robot, **(options or {}))
    Y = real.fk(Q + offsets)
    if change == "elastic":
        r = np.linalg.norm(Y[:, :2], axis=1)
        Y[:, 2] -= sag_mm / 1000.0 * (r / reach) ** 2
    return Y


@measures("cell-robot")
@reads_robot()
@reads("sag_mm")
def miscalibrated(cell) -> Data:
    """n_train samples of Θ_intra(δ) of the real arm, positions with noise_mm per coordinate."""
    p = cell.p
    change = p["change"]
    if change not in CHANGES:
        raise ValueError(f"change must be one of {', '.join(CHANGES)}, got {change!r}")
    sag = float(p.get("sag_mm", 10.0))
    robot, n = p["robot"], int(p["n_train"])
    options = robot_options(p)
    n_dof = real_arm(robot, **options)[0].n_dof
    delta = math.radians(p["delta_deg"])
    rng = cell.rng("train", robot, change, p["delta_deg"], p["noise_mm"], n)
    Q = sample_intra(rng, n, n_dof, delta)
    truth = true_positions(robot, change, sag, Q, options)
    noise = rng.normal(0.0, float(p["noise_mm"]) / 1000.0, truth.shape)
    Y = truth + noise
    tests = {}
    for split in p["splits"]:
        trng = cell.rng("test", robot, p["delta_deg"], split, p["n_test"])
        Qt = SAMPLERS[split](trng, int(p["n_test"]), n_dof, delta)
        tests[split] = TestSet(Qt, true_positions(robot, change, sag, Qt, options))
    span = tests["intra"].truth if "intra" in tests else truth
    return Data(Q, Y, tests, QUANTITY, UNIT, errors_mm,
                noise=float(np.linalg.norm(noise, axis=1).mean() * 1000.0),
                range=float(np.linalg.norm(np.ptp(span, axis=0)) * 1000.0),
                columns={"n_dof": n_dof}, fills={"cell-robot": robot})
