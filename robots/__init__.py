"""Robots: MuJoCo models of serial revolute chains and the questions the suite asks of them.

`load(name_or_path)` gives a `Robot`; `available()` lists the named models. Variants (a tool
that lengthens the last link, constant joint-angle offsets) are modified models, made by
`with_tool` and `with_joint_offsets`; the "real" ARMAR-IIIb arm of chapter 7 (encoder offsets,
displaced wrist marker) is `armar3_real_arm`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .arms import ARMS
from . import armar3
from .armar3 import ARMAR_MODELS
from .armar3 import DESCRIPTION as ARMAR_DESCRIPTION
from .dh import ROBOT_DIR, THESIS_CHAINS
from .puma import PUMA_MODELS

__all__ = ["Robot", "RobotError", "load", "available", "with_tool", "with_joint_offsets"]


class RobotError(ValueError):
    """A robot name, file or model the suite cannot use."""


@dataclass(frozen=True)
class RobotInfo:
    name: str
    n_dof: int
    description: str
    path: Path


def _catalogue() -> dict[str, RobotInfo]:
    cat = {}
    for name, n in THESIS_CHAINS.items():
        cat[name] = RobotInfo(name, n, f"thesis Eq. 6.1 chain: {n} hinges, a=200 mm, d=0, alpha=90 deg",
                              ROBOT_DIR / f"{name}.xml")
    for name, n in PUMA_MODELS.items():
        held = "" if n == 6 else f", joints {n + 1}-6 held fixed at 0 (section 6.2)"
        cat[name] = RobotInfo(name, n, f"PUMA-560, Robotics Toolbox dynamics, {n} hinges{held}",
                              ROBOT_DIR / f"{name}.xml")
    for name, n in ARMAR_MODELS.items():
        cat[name] = RobotInfo(name, n, ARMAR_DESCRIPTION, ROBOT_DIR / f"{name}.xml")
    for name, arm in ARMS.items():
        cat[name] = RobotInfo(name, arm.n_dof, arm.description, ROBOT_DIR / f"{name}.xml")
    return cat


def available() -> dict[str, RobotInfo]:
    """The named robots, by name."""
    return _catalogue()


# name -> [DoF, description] of `available()`, committed, so that `bodyschema robots` lists the
# robots without importing MuJoCo; rewritten by `write_listing()` (tests/test_cli_manners.py
# checks it against `available()`)
LISTING = Path(__file__).with_name("catalogue.json")


def write_listing(path: Path = LISTING) -> Path:
    """Write `LISTING` from `available()`."""
    import json
    import os

    text = json.dumps({n: [i.n_dof, i.description] for n, i in available().items()},
                      indent=1, ensure_ascii=False) + "\n"
    tmp = path.with_name(f".{path.name}.{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


class Robot:
    """A MuJoCo model with a chain of hinge joints from the world to a site.

    Joint angles Q are (n_samples, n_dof) in radians, in chain order from the base. Positions are
    in metres in the world frame.
    """

    def __init__(self, spec: mujoco.MjSpec, site: str = "ee", name: str | None = None):
        self.spec = spec
        self.site = site
        self.name = name or spec.modelname or "robot"
        try:
            self.model = spec.compile()
        except Exception as exc:  # MuJoCo's own compile message is the useful part
            raise RobotError(f"robot {self.name!r}: MuJoCo cannot compile the model: {exc}") from None
        self._data = mujoco.MjData(self.model)
        m = self.model
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
        if sid < 0:
            sites = [m.site(i).name for i in range(m.nsite)]
            raise RobotError(f"robot {self.name!r} has no site {site!r}; its sites: {sites or 'none'}")
        self.site_id = sid
        chain = []
        body = int(m.site_bodyid[sid])
        while body > 0:
            for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]):
                if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                    kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
                    raise RobotError(
                        f"robot {self.name!r}: joint {m.joint(j).name or j!r} on the chain to site "
                        f"{site!r} is a {kind} joint; only hinge joints are supported")
                chain.append(j)
            body = int(m.body_parentid[body])
        if not chain:
            raise RobotError(f"robot {self.name!r}: no hinge joint between the world and site {site!r}")
        self.joint_ids = np.array(chain[::-1])
        self.qpos_adr = m.jnt_qposadr[self.joint_ids]
        self.dof_adr = m.jnt_dofadr[self.joint_ids]

    # -- description -------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return len(self.joint_ids)

    @property
    def joint_names(self) -> list[str]:
        return [self.model.joint(j).name for j in self.joint_ids]

    @property
    def joint_ranges(self) -> np.ndarray:
        """(n_dof, 2) limits in rad; an unlimited hinge reports [-pi, pi]."""
        m = self.model
        out = np.tile([-math.pi, math.pi], (self.n_dof, 1))
        limited = m.jnt_limited[self.joint_ids].astype(bool)
        out[limited] = m.jnt_range[self.joint_ids][limited]
        return out

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n_dof={self.n_dof}, site={self.site!r})"

    # -- kinematics --------------------------------------------------------------------------
    def check_q(self, Q, name: str = "Q") -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim == 1:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] != self.n_dof:
            raise ValueError(f"{name} must have shape (n_samples, {self.n_dof}) for robot "
                             f"{self.name!r}, got {Q.shape}")
        if not np.isfinite(Q).all():
            raise ValueError(f"{name} contains NaN or inf")
        return Q

    def _kinematics(self, q: np.ndarray) -> None:
        d = self._data
        d.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, d)

    def fk(self, Q) -> np.ndarray:
        """Site positions (n_samples, 3) in m."""
        Q = self.check_q(Q)
        out = np.empty((len(Q), 3))
        # MuJoCo has no batched kinematics; one mj_kinematics call costs about a microsecond,
        # so the loop body only copies through views of MjData taken once (its memory stays put)
        m, d = self.model, self._data
        qpos, site, adr = d.qpos, d.site_xpos[self.site_id], self.qpos_adr
        kinematics = mujoco.mj_kinematics
        for i, q in enumerate(Q):
            qpos[adr] = q
            kinematics(m, d)
            out[i] = site
        return out

    def fk_pose(self, Q) -> np.ndarray:
        """Site poses (n_samples, 4, 4) as homogeneous matrices."""
        Q = self.check_q(Q)
        out = np.zeros((len(Q), 4, 4))
        out[:, 3, 3] = 1.0
        for i, q in enumerate(Q):
            self._kinematics(q)
            out[i, :3, :3] = self._data.site_xmat[self.site_id].reshape(3, 3)
            out[i, :3, 3] = self._data.site_xpos[self.site_id]
        return out

    def jacobian(self, Q) -> np.ndarray:
        """(n_samples, 6, n_dof) site Jacobians: rows 0-2 translational (m/rad), rows 3-5
        rotational, in the world frame (mj_jacSite). One configuration (n_dof,) gives (1, 6,
        n_dof)."""
        Q = self.check_q(Q)
        m, d = self.model, self._data
        out = np.empty((len(Q), 6, self.n_dof))
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        for i, q in enumerate(Q):
            self._kinematics(q)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, jacp, jacr, self.site_id)
            out[i, :3] = jacp[:, self.dof_adr]
            out[i, 3:] = jacr[:, self.dof_adr]
        return out

    # -- dynamics ----------------------------------------------------------------------------
    def inverse_dynamics(self, Q, Qd, Qdd) -> np.ndarray:
        """Joint torques (n_samples, n_dof) in N m (mj_inverse) that move the chain with joint
        angles Q (rad), velocities Qd (rad/s) and accelerations Qdd (rad/s^2), each
        (n_samples, n_dof). Joints off the chain stand still at 0. These are the rigid-body
        torques: constraints (joint limits, contacts) are switched off, since a limit reached in
        a sample would otherwise add its reaction to the motor torque."""
        Q, Qd, Qdd = self.check_q(Q), self.check_q(Qd, "Qd"), self.check_q(Qdd, "Qdd")
        if not len(Q) == len(Qd) == len(Qdd):
            raise ValueError(f"Q, Qd and Qdd must have the same number of samples, got "
                             f"{len(Q)}, {len(Qd)} and {len(Qdd)}")
        m, d = self.model, self._data
        out = np.empty((len(Q), self.n_dof))
        flags = m.opt.disableflags
        m.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        try:
            d.qpos[:], d.qvel[:], d.qacc[:] = 0.0, 0.0, 0.0
            # One mj_inverse call costs a few microseconds; MuJoCo has no batched version.
            for i in range(len(Q)):
                d.qpos[self.qpos_adr], d.qvel[self.dof_adr] = Q[i], Qd[i]
                d.qacc[self.dof_adr] = Qdd[i]
                mujoco.mj_inverse(m, d)
                out[i] = d.qfrc_inverse[self.dof_adr]
        finally:
            m.opt.disableflags = flags
        return out

    def geom_poses(self, q) -> tuple[np.ndarray, np.ndarray]:
        """World positions (ngeom, 3) and rotation matrices (ngeom, 3, 3) of all geoms at q."""
        q = self.check_q(q, "q")[0]
        self._kinematics(q)
        return self._data.geom_xpos.copy(), self._data.geom_xmat.reshape(-1, 3, 3).copy()


def load(name_or_path: str | Path, site: str = "ee") -> Robot:
    """A named robot (see `available()`) or any MJCF file whose chain to `site` is all hinges."""
    cat = _catalogue()
    key = str(name_or_path)
    if key in cat:
        path, name = cat[key].path, key
    else:
        path = Path(key)
        name = path.stem
        if path.suffix.lower() == ".xml" and not path.is_file():
            raise RobotError(f"robot file {key!r} not found (from {Path.cwd()})")
        if path.suffix.lower() != ".xml" or not path.is_file():
            raise RobotError(f"unknown robot {key!r}: not a named robot ({', '.join(cat)}) "
                             f"nor an MJCF file (.xml)")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        raise RobotError(f"robot {key!r}: cannot read MJCF {path}: {exc}") from None
    return Robot(spec, site=site, name=name)


def _site_spec(robot: Robot):
    spec = robot.spec.copy()
    return spec, spec.site(robot.site)


def with_tool(robot: Robot, length: float, direction=None) -> Robot:
    """A copy whose last link is longer by `length` m: the site moves that far along
    `direction` (in the site's body frame; default: away from the body origin, i.e. along the
    last link). A capsule geom is added for the tool so it is drawn and has mass."""
    spec, site = _site_spec(robot)
    pos = np.array(site.pos, dtype=float)
    if direction is None:
        norm = np.linalg.norm(pos)
        if norm < 1e-12:
            raise RobotError(f"robot {robot.name!r}: site {robot.site!r} sits at its body origin, "
                             "give the tool a direction")
        direction = pos / norm
    direction = np.asarray(direction, float).ravel()
    if direction.shape != (3,) or not np.isfinite(direction).all() \
            or np.linalg.norm(direction) < 1e-12:
        raise RobotError(f"tool direction must be 3 finite numbers, not all zero, got "
                         f"{direction.tolist()}")
    if not np.isfinite(length):
        raise RobotError(f"tool length must be a finite number of metres, got {length!r}")
    direction = direction / np.linalg.norm(direction)
    new = pos + length * direction
    site.pos = new
    body = spec.body(robot.model.body(int(robot.model.site_bodyid[robot.site_id])).name)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*pos, *new], size=[0.015, 0, 0],
                  density=2700.0, rgba=[0.9, 0.75, 0.1, 1.0])
    return Robot(spec, site=robot.site, name=f"{robot.name}+tool{length * 1000:g}mm")


def with_joint_offsets(robot: Robot, offsets) -> Robot:
    """A copy whose joint i reads angle q_i while it truly stands at q_i + offsets[i] (rad)."""
    offsets = np.asarray(offsets, float).ravel()
    if offsets.shape != (robot.n_dof,):
        raise RobotError(f"offsets must have {robot.n_dof} entries, got {offsets.shape[0]}")
    if not np.isfinite(offsets).all():
        raise RobotError(f"joint offsets must be finite numbers (rad), got {offsets.tolist()}")
    spec = robot.spec.copy()
    m = robot.model
    for j, off in zip(robot.joint_ids, offsets):
        if off == 0.0:
            continue
        body = spec.body(m.body(int(m.jnt_bodyid[j])).name)
        axis = np.array(m.jnt_axis[j], float)
        p = np.array(m.jnt_pos[j], float)
        qrot = np.empty(4)
        mujoco.mju_axisAngle2Quat(qrot, axis, off)
        # Rotation about the joint's own axis line (through p): pos += R_b (p - R p).
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, qrot)
        rb = np.empty(9)
        qb = np.array(body.quat, float)
        qb /= np.linalg.norm(qb)
        mujoco.mju_quat2Mat(rb, qb)
        body.pos = np.array(body.pos, float) + rb.reshape(3, 3) @ (p - rot.reshape(3, 3) @ p)
        out = np.empty(4)
        mujoco.mju_mulQuat(out, qb, qrot)
        body.quat = out
    tag = ",".join(f"{math.degrees(o):g}" for o in offsets)
    return Robot(spec, site=robot.site, name=f"{robot.name}+offsets({tag})deg")


TOOL_RGBA = [0.9, 0.75, 0.1, 1.0]


def with_heavy_tool(robot, length: float = 0.2, mass: float = 25.0):
    """A copy of `robot` holding the thesis's heavy tool (section 6.2.3): a body rigidly fixed to
    the site's body (the last active link, or a body welded to it), `length` m long along the
    site's z axis (the approach direction), whose mass `mass` kg is a point at its tip. The site
    `robot.site` moves to the tip.

    Parameters
    ----------
    robot : robots.Robot
    length : float, default 0.2
        Tool length in m (20 cm in the thesis).
    mass : float, default 25.0
        Tool mass in kg (25 kg in the thesis), all of it at the tip.
    """
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be a positive number of metres, got {length!r}")
    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"mass must be a positive number of kg, got {mass!r}")
    spec = robot.spec.copy()
    site = spec.site(robot.site)
    m = robot.model
    parent = spec.body(m.body(int(m.site_bodyid[robot.site_id])).name)
    site_pos = np.array(site.pos, float)
    site_quat = np.array(site.quat, float) / np.linalg.norm(site.quat)
    tool = parent.add_body(name="tool", pos=site_pos, quat=site_quat)
    # A point mass: MuJoCo accepts a body without rotational inertia when it has no joint.
    tool.explicitinertial = True
    tool.mass = float(mass)
    tool.ipos = [0.0, 0.0, float(length)]
    tool.inertia = [0.0, 0.0, 0.0]
    tool.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, float(length)],
                  size=[0.015, 0, 0], contype=0, conaffinity=0, mass=0.0, rgba=TOOL_RGBA)
    tool.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[0, 0, float(length)], size=[0.04, 0, 0],
                  contype=0, conaffinity=0, mass=0.0, rgba=TOOL_RGBA)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, site_quat)
    site.pos = site_pos + rot.reshape(3, 3) @ [0.0, 0.0, float(length)]
    return Robot(spec, site=robot.site, name=f"{robot.name}+tool{length * 1000:g}mm{mass:g}kg")


def with_site_shift(robot: Robot, site: str, shift) -> Robot:
    """A copy whose site `site` sits `shift` m (3,) further along its body's frame axes (a
    marker that is not where the model puts it)."""
    shift = np.asarray(shift, float).ravel()
    if shift.shape != (3,) or not np.isfinite(shift).all():
        raise RobotError(f"shift of site {site!r} must be 3 finite numbers (m), got {shift!r}")
    spec = robot.spec.copy()
    try:
        marker = spec.site(site)
    except Exception:
        marker = None
    if marker is None:
        raise RobotError(f"robot {robot.name!r} has no site {site!r}")
    marker.pos = np.array(marker.pos, float) + shift
    return Robot(spec, site=robot.site,
                 name=f"{robot.name}+{site}({', '.join(f'{v:g}' for v in shift)})m")


def armar3_real_arm(offsets=None, marker_shift=armar3.REAL_MARKER_SHIFT,
                    site: str = "wrist_marker") -> Robot:
    """The "real arm" of the ARMAR-IIIb surrogate: the nominal model whose joint i truly stands
    at q_i + offsets[i] when its encoder reads q_i, and whose wrist marker sits `marker_shift` m
    away from the nominal one (in the frame of the marker's body, the last link). Deterministic.

    offsets : (7,) rad, default radians(armar3.REAL_OFFSETS_DEG); the elbow is index 3.
    marker_shift : (3,) m, default armar3.REAL_MARKER_SHIFT.
    site : the site whose position `fk` returns ("ee" for the TCP).
    """
    offsets = np.radians(armar3.REAL_OFFSETS_DEG) if offsets is None else np.asarray(offsets, float)
    moved = with_site_shift(load(armar3.NAME, site=site), "wrist_marker", marker_shift)
    return with_joint_offsets(moved, offsets)
