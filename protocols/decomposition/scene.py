"""The decomposition study's scene: a drawer of the parts (Protocol.drawers
"protocols.decomposition.scene:draw"), added to the generic scenes of `suite.recording`.

  world/decomposition/part_<j>/joints        the joints part j owns, at the reference (static)
  world/decomposition/part_<j>/chain         the links between them, one colour per part
  world/decomposition/<learner>[/<cond>]/part_<j>/tip
                                             where the product n_1 ... n_j of the learned parts
                                             puts the tip of the first j partial chains, for the
                                             first test configurations (timeline `samples`)
The composed prediction and its error are the generic `world/test/...` entities.
"""
from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

from suite.recording import cond_path, slug, varying

from .data import body_of, network_of

PART_COLORS = [[230, 120, 40], [60, 140, 230], [120, 190, 60], [200, 80, 200]]


def _anchors(robot, q) -> np.ndarray:
    """Joint positions (n_dof, 3) and the site (1, 3) at configuration q."""
    data = mujoco.MjData(robot.model)
    data.qpos[robot.qpos_adr] = q
    mujoco.mj_kinematics(robot.model, data)
    return np.vstack([data.xanchor[robot.joint_ids], data.site_xpos[robot.site_id][None]])


def draw(rec, protocol, cells, artifacts, table) -> None:
    recorded = [c for c in cells if c.index in artifacts]
    split = next((c for c in recorded if c.p.get("network", "decomposition") != "single"), None)
    if split is None:
        return
    try:
        robot = body_of(split.p)
        _, lengths = network_of(split.p, robot.n_dof)
    except Exception:  # a body the drawer cannot build is simply not drawn
        return
    points = _anchors(robot, np.zeros(robot.n_dof))
    lo = 0
    for j, l in enumerate(lengths):
        color = PART_COLORS[j % len(PART_COLORS)]
        rec.log(f"world/decomposition/part_{j + 1}/joints",
                rr.Points3D(points[lo:lo + l], radii=0.03, colors=[color]), static=True)
        rec.log(f"world/decomposition/part_{j + 1}/chain",
                rr.LineStrips3D([points[lo:lo + l + 1]], colors=[color], radii=0.012),
                static=True)
        lo += l
    keys = varying(cells)
    for cell in recorded:
        chains = artifacts[cell.index].get("partial_chains")
        if not chains:
            continue
        rec.set_time("samples", sequence=int(len(artifacts[cell.index]["train"]["X"])))
        base = f"world/decomposition/{slug(cell.learner)}{cond_path(cell.p, keys)}"
        for j, tips in enumerate(chains["tips"]):
            rec.log(f"{base}/part_{j + 1}/tip",
                    rr.Points3D(tips, radii=0.006, colors=[PART_COLORS[j % len(PART_COLORS)]]))
    rec.reset_time()
