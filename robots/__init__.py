"""Robots: MuJoCo models of serial revolute chains and the questions the suite asks of them.

`load(name_or_path)` gives a `Robot`: a named model (`available()`: the catalogue, and the arms
among dm_control's packaged models, `dm_control:NAME`) or a model file as it ships (MJCF, e.g. a
MuJoCo Menagerie folder, or URDF; `robots.files`), with any end point (`ee=`, a site or a body).
Variants (a tool that lengthens the last link, constant joint-angle offsets) are modified models,
made by `with_tool` and `with_joint_offsets`; the "real" ARMAR-IIIb arm of chapter 7 (encoder
offsets, displaced wrist marker) is `armar3_real_arm`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .arms import ARMS
from . import armar3, files
from .armar3 import ARMAR_MODELS
from .armar3 import DESCRIPTION as ARMAR_DESCRIPTION
from .dh import ROBOT_DIR, THESIS_CHAINS
from .errors import RobotError
from .files import DM_CONTROL, DM_CONTROL_ARMS, FORMATS, MESHES
from .puma import PUMA_MODELS

__all__ = ["Robot", "RobotError", "load", "available", "with_tool", "with_joint_offsets",
           "MESHES"]


@dataclass(frozen=True)
class RobotInfo:
    name: str
    n_dof: int
    description: str
    path: Path
    ee: str | None = None      # its end point, where it is not the model's site "ee"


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
    for name, arm in DM_CONTROL_ARMS.items():
        key = DM_CONTROL + name
        try:
            path = files.dm_control_file(key)
        except RobotError:   # dm_control not installed: `load(key)` says so
            continue
        cat[key] = RobotInfo(key, arm.n_dof, arm.description, path, arm.ee)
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


_SITE, _BODY = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_BODY
_HINGE = mujoco.mjtJoint.mjJNT_HINGE
HOME = "home"     # the keyframe whose posture holds the joints off the chain, when the model has it
NAMES_SHOWN = 40  # names listed in a message before "and N more"
# what inverse dynamics switches off: constraints (limits, contacts, equalities) and passive forces
RIGID_BODY = (mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
              | mujoco.mjtDisableBit.mjDSBL_DAMPER)


def _names(m, kind, n: int) -> str:
    first = 1 if kind == _BODY else 0      # not the world body
    names = [repr(mujoco.mj_id2name(m, kind, i) or f"#{i}") for i in range(first, n)]
    if not names:
        return "none"
    more = f" and {len(names) - NAMES_SHOWN} more" if len(names) > NAMES_SHOWN else ""
    return ", ".join(names[:NAMES_SHOWN]) + more


def _joint_kind(m, j: int) -> str:
    return mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()


def _compile(spec: mujoco.MjSpec, name: str) -> tuple[mujoco.MjModel, bool]:
    """The compiled model, and whether it compiled only with a lower bound on its bodies' masses
    (a URDF with massless moving links: its kinematics, no dynamics)."""
    try:
        return spec.compile(), False
    except Exception as exc:  # MuJoCo's own compile message is the useful part
        text = str(exc)
    if "mass and inertia of moving bodies" in text and spec.compiler.boundmass < files.BOUND_MASS:
        spec.compiler.boundmass = files.BOUND_MASS
        spec.compiler.boundinertia = max(spec.compiler.boundinertia, files.BOUND_INERTIA)
        try:
            return spec.compile(), True
        except Exception as exc:
            text = str(exc)
    where = (f" (asset files are looked for beside the model, in {spec.modelfiledir}, and its "
             "meshdir/texturedir; or leave them out with meshes=skip)"
             if "Error opening file" in text and spec.modelfiledir else "")
    raise RobotError(f"robot {name!r}: MuJoCo cannot compile the model: {text}{where}") from None


@dataclass(frozen=True)
class EndPoint:
    kind: str      # "site" or "body"
    name: str
    body: int      # the body that carries it
    site: int      # its site id; -1 for a body (a site is added at its origin)
    why: str       # how it was chosen, for the manifest and the run's first lines
    deepest: bool = False   # chosen as the deepest body (the model has no site "ee")

    @property
    def label(self) -> str:
        return f"{self.kind} {self.name!r}"


def end_point(m: mujoco.MjModel, robot: str, site: str | None = None,
              ee: str | None = None) -> EndPoint:
    """The end point of compiled model `m`: `site` (a site), else `ee` (a site, else a body),
    else the model's site "ee", else the deepest body reached from the world through hinge
    joints and fixed attachments (a slide, ball or free joint ends the chain); a tie is a
    RobotError listing the candidates."""
    if site is not None and ee is not None and site != ee:
        raise RobotError(f"robot {robot!r}: site={site!r} and ee={ee!r} name two end points; "
                         "give one")
    if site is not None:
        sid = mujoco.mj_name2id(m, _SITE, site)
        if sid < 0:
            raise RobotError(f"robot {robot!r} has no site {site!r}; its sites: "
                             f"{_names(m, _SITE, m.nsite)}")
        return EndPoint("site", site, int(m.site_bodyid[sid]), sid, f"site {site!r} (given)")
    if ee is not None:
        if not isinstance(ee, str) or not ee:
            raise RobotError(f"robot {robot!r}: ee must name a site or body, got {ee!r}")
        sid = mujoco.mj_name2id(m, _SITE, ee)
        if sid >= 0:
            return EndPoint("site", ee, int(m.site_bodyid[sid]), sid, f"site {ee!r} (ee={ee})")
        bid = mujoco.mj_name2id(m, _BODY, ee)
        if bid == 0:
            raise RobotError(f"robot {robot!r}: ee={ee!r} is the world body, which no joint "
                             "moves; name a site or body of the arm")
        if bid > 0:
            return EndPoint("body", ee, bid, -1, f"body {ee!r} (ee={ee})")
        raise RobotError(f"robot {robot!r} has no site or body {ee!r} (ee: a site or a body); "
                         f"its sites: {_names(m, _SITE, m.nsite)}; its bodies: "
                         f"{_names(m, _BODY, m.nbody)}")
    sid = mujoco.mj_name2id(m, _SITE, "ee")
    if sid >= 0:
        return EndPoint("site", "ee", int(m.site_bodyid[sid]), sid, "site 'ee' (the model's)")
    return _deepest(m, robot)


def _deepest(m: mujoco.MjModel, robot: str) -> EndPoint:
    reach = np.zeros(m.nbody, bool)
    reach[0] = True
    hinges = np.zeros(m.nbody, int)
    depth = np.zeros(m.nbody, int)
    for b in range(1, m.nbody):          # a parent's id is below its children's
        parent, adr, num = m.body_parentid[b], m.body_jntadr[b], m.body_jntnum[b]
        reach[b] = reach[parent] and all(m.jnt_type[j] == _HINGE for j in range(adr, adr + num))
        hinges[b] = hinges[parent] + num
        depth[b] = depth[parent] + 1
    found = np.flatnonzero(reach & (hinges > 0))
    if not len(found):
        raise RobotError(f"robot {robot!r} has no site 'ee' and no body that hinge joints move "
                         "from the world (a slide, ball or free joint ends a chain): these "
                         "learners model revolute chains; name the end point with ee=NAME (a "
                         f"site or body; its sites: {_names(m, _SITE, m.nsite)})")
    top = depth[found].max()
    best = [int(b) for b in found if depth[b] == top]
    if len(best) > 1:
        tie = ", ".join(repr(mujoco.mj_id2name(m, _BODY, b) or f"#{b}") for b in best)
        raise RobotError(f"robot {robot!r} has no site 'ee', and the deepest bodies reached from "
                         f"the world through hinge joints and fixed attachments tie: {tie} (each "
                         f"{top} bodies from the world); name the end point with ee=NAME (one of "
                         f"them, or another site or body; its sites: {_names(m, _SITE, m.nsite)})")
    b = best[0]
    name = mujoco.mj_id2name(m, _BODY, b)
    if not name:
        raise RobotError(f"robot {robot!r} has no site 'ee', and its deepest body reached "
                         "through hinge joints has no name; name the end point with ee=NAME")
    return EndPoint("body", name, b, -1, f"body {name!r}: the deepest body reached from the "
                    "world through hinge joints and fixed attachments (the model has no site "
                    "'ee')", deepest=True)


class Robot:
    """A MuJoCo model and the chain of hinge joints from the world to its end point.

    The end point is a site or a body (`ee`; `site`, as before, names a site): by default the
    model's site "ee", else the deepest body reached from the world through hinge joints and
    fixed attachments (`end_point`). A body gets a site at its origin (added to `spec`; `site`
    is then its name in the model), so every question is asked of a site.

    The arm is the chain to the end point: its joints are the hinges on the path from the world
    to it, in order (a slide, ball or free joint there is refused: these learners model revolute
    chains). Every other joint (fingers, objects' free joints, a second arm) is held at the
    model's keyframe "home" when it has one, else at qpos0 (`qpos_held`), in every question:
    only the chain's entries of qpos change. Joint ranges are the model's (an unlimited hinge
    reports [-pi, pi]). Tendons, equalities and actuators do not enter the kinematics;
    `inverse_dynamics` gives the rigid-body torques of the model's inertias.

    Joint angles Q are (n_samples, n_dof) in radians, in chain order from the base. Positions are
    in metres in the world frame.
    """

    def __init__(self, spec: mujoco.MjSpec, site: str | None = None, name: str | None = None,
                 *, ee: str | None = None, source: str | None = None, massless=(),
                 skipped=()):
        self.spec = spec
        self.name = name or spec.modelname or "robot"
        self.source = source
        self.skipped = list(skipped)
        model, bounded = _compile(spec, self.name)
        point = end_point(model, self.name, site, ee)
        if point.kind == "body":
            taken = {model.site(i).name for i in range(model.nsite)}
            site_name = next(n for n in ("ee", f"ee_{point.name}", *(f"ee_{point.name}_{i}"
                                                                     for i in range(1, 99)))
                             if n not in taken)
            holder = next(b for b in spec.bodies if b.name == point.name)
            holder.add_site(name=site_name, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                            size=[0.01, 0.01, 0.01], pos=[0, 0, 0], quat=[1, 0, 0, 0],
                            rgba=[0.1, 0.8, 0.2, 1.0], group=5)
            model, again = _compile(spec, self.name)
            bounded = bounded or again
        else:
            site_name = point.name
        self.model = m = model
        self.end = point
        self.site = site_name
        self.site_id = sid = mujoco.mj_name2id(m, _SITE, site_name)
        path = []
        body = int(m.site_bodyid[sid])
        while body > 0:
            path.append(body)
            body = int(m.body_parentid[body])
        chain = []
        for body in reversed(path):          # from the world on; a body's joints in their order
            for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]):
                if m.jnt_type[j] != _HINGE:
                    raise RobotError(
                        f"robot {self.name!r}: joint {m.joint(j).name or j!r} on the chain from "
                        f"the world to {point.label} is a {_joint_kind(m, j)} joint; these "
                        "learners model revolute chains: only hinge joints are supported (name "
                        "an end point before it with ee=NAME)")
                chain.append(j)
        if not chain:
            raise RobotError(f"robot {self.name!r}: no hinge joint between the world and "
                             f"{point.label}")
        self.joint_ids = np.array(chain)
        self.qpos_adr = m.jnt_qposadr[self.joint_ids]
        self.dof_adr = m.jnt_dofadr[self.joint_ids]
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, HOME)
        self.held_at = f"keyframe {HOME!r}" if key >= 0 else "qpos0"
        self.qpos_held = np.array(m.key_qpos[key] if key >= 0 else m.qpos0, float)
        self.qpos_held.setflags(write=False)
        self.massless = list(massless)
        if bounded:    # moving bodies MuJoCo compiled only with the lower bound on their masses
            self.massless += [m.body(b).name or f"#{b}" for b in range(1, m.nbody)
                              if m.body_mass[b] <= files.BOUND_MASS and m.body_jntnum[b]]
        self.dynamics_problem = self._dynamics_problem(bounded)
        self._data = mujoco.MjData(m)
        self._data.qpos[:] = self.qpos_held
        mujoco.mj_kinematics(m, self._data)

    def _dynamics_problem(self, bounded: bool) -> str | None:
        """Why inverse dynamics cannot use this model's inertias (None when it can): bodies that
        move with the chain and lack their masses."""
        m = self.model
        first = int(m.jnt_bodyid[self.joint_ids[0]])
        moving = []
        for name in dict.fromkeys(self.massless):
            b = mujoco.mj_name2id(m, _BODY, name) if not name.startswith("#") else int(name[1:])
            while b > 0 and b != first:
                b = int(m.body_parentid[b])
            if b == first:
                moving.append(repr(name))
        if not moving:
            return None
        if self.skipped:
            return (f"robot {self.name!r}: the masses of bodies {', '.join(moving)} come from mesh "
                    "geoms, left out (meshes=skip): inverse dynamics needs the model's inertias; "
                    "give the model its mesh files (meshes=load)")
        which = (f"bodies {', '.join(moving)} have" if len(moving) > 1
                 else f"body {moving[0]} has")
        return (f"robot {self.name!r}: {which} no mass or inertia in the model (compiled with a "
                "lower bound for its kinematics): inverse dynamics needs the model's inertias")

    # -- description -------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return len(self.joint_ids)

    @property
    def ee(self) -> str:
        """The end point's name (a site or body of the model, `end.kind`)."""
        return self.end.name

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

    @property
    def unlimited_joints(self) -> list[str]:
        """The chain's hinges without limits in the model (their range: [-pi, pi])."""
        limited = self.model.jnt_limited[self.joint_ids].astype(bool)
        return [n for n, lim in zip(self.joint_names, limited) if not lim]

    @property
    def still_joints(self) -> list[str]:
        """The last hinge when the end point lies on its axis: it turns the end point without
        moving it (positions do not depend on it; orientations do)."""
        d, j = self._data, int(self.joint_ids[-1])
        offset = d.site_xpos[self.site_id] - d.xanchor[j]
        return [self.joint_names[-1]] if np.linalg.norm(np.cross(d.xaxis[j], offset)) < 1e-9 \
            else []

    @property
    def held_joints(self) -> dict:
        """The joints off the chain and the posture each is held at (`held_at`): a number, or a
        list for a ball (quaternion) or free joint (position and quaternion)."""
        m, chain, out = self.model, set(self.joint_ids.tolist()), {}
        width = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}
        for j in range(m.njnt):
            if j not in chain:
                adr, n = m.jnt_qposadr[j], width.get(m.jnt_type[j], 1)
                v = [float(x) for x in self.qpos_held[adr:adr + n]]
                out[m.joint(j).name or f"#{j}"] = v[0] if n == 1 else v
        return out

    def describe(self) -> dict:
        """What the suite makes of the model (JSON-ready): the end point and how it was chosen,
        the chain's joints and ranges, the joints held and where, what does not enter."""
        m = self.model
        return {"robot": self.source or self.name, "ee": self.ee, "ee_kind": self.end.kind,
                "ee_chosen": self.end.why, "joints": self.joint_names,
                "joint_ranges_rad": self.joint_ranges.tolist(),
                "unlimited_joints": self.unlimited_joints,
                "unlimited_range_rad": [-math.pi, math.pi],
                "held_at": self.held_at, "held_joints": self.held_joints,
                "joints_not_moving_ee": self.still_joints,
                "not_in_kinematics": {"tendons": int(m.ntendon), "equalities": int(m.neq),
                                      "actuators": int(m.nu)},
                "assets_skipped": len(self.skipped),
                "dynamics": self.dynamics_problem or "the model's inertias"}

    def summary(self) -> list[str]:
        """`describe()` in a few lines, as a run prints them."""
        held = self.held_joints
        lines = [f"robot {self.source or self.name}: end point {self.end.why}",
                 f"  chain: {self.n_dof} hinges ({', '.join(self.joint_names)}), ranges from the "
                 "model" + (f"; without limits, ±π: {', '.join(self.unlimited_joints)}"
                            if self.unlimited_joints else "")]
        if self.still_joints:
            lines.append(f"  {self.still_joints[0]} turns the end point without moving it (it "
                         "lies on that joint's axis): positions do not depend on it")
        if held:
            shown = ", ".join(f"{k}={v:g}" if isinstance(v, float) else k
                              for k, v in list(held.items())[:8])
            more = f" and {len(held) - 8} more" if len(held) > 8 else ""
            lines.append(f"  held at {self.held_at}: {shown}{more}")
        m = self.model
        off = [f"{n} {many if n > 1 else one}" for n, one, many in (
            (m.ntendon, "tendon", "tendons"), (m.neq, "equality", "equalities"),
            (m.nu, "actuator", "actuators")) if n]
        if off:
            lines.append(f"  not in the kinematics: {', '.join(off)}")
        if self.skipped:
            lines.append(f"  meshes=skip: {len(self.skipped)} asset files left out"
                         + ("; no inverse dynamics (masses from the meshes)"
                            if self.dynamics_problem else ""))
        return lines

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n_dof={self.n_dof}, ee={self.end.label})"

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
        (n_samples, n_dof). Joints off the chain stand still at their held posture
        (`qpos_held`). These are the rigid-body torques of the model's inertias (a joint's
        armature, its rotor inertia, included): constraints (joint limits, contacts,
        equalities) and passive forces (joint and tendon springs and dampers) are switched off,
        since a limit reached in a sample would otherwise add its reaction to the motor torque;
        actuators do not enter. A model whose moving bodies lack their masses is refused
        (`dynamics_problem`)."""
        if self.dynamics_problem:
            raise RobotError(self.dynamics_problem)
        Q, Qd, Qdd = self.check_q(Q), self.check_q(Qd, "Qd"), self.check_q(Qdd, "Qdd")
        if not len(Q) == len(Qd) == len(Qdd):
            raise ValueError(f"Q, Qd and Qdd must have the same number of samples, got "
                             f"{len(Q)}, {len(Qd)} and {len(Qdd)}")
        m, d = self.model, self._data
        out = np.empty((len(Q), self.n_dof))
        flags = m.opt.disableflags
        m.opt.disableflags = flags | RIGID_BODY
        try:
            d.qpos[:], d.qvel[:], d.qacc[:] = self.qpos_held, 0.0, 0.0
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


def load(name_or_path: str | Path, site: str | None = None, *, ee: str | None = None,
         meshes: str = "load") -> Robot:
    """A named robot (`available()`: the catalogue, and dm_control's arms `dm_control:NAME` from
    the installed package) or a model file as it ships: MJCF (.xml) or URDF (.urdf, MuJoCo's
    URDF compiler), whose chain from the world to its end point is all hinges.

    ee : the end point, a site or a body of the model (default: a named robot's; else the
        model's site "ee", else the deepest body reached from the world through hinge joints
        and fixed attachments, `end_point`). site : the same, a site only.
    meshes : "load" (a missing asset file is a RobotError naming it and the folder searched) or
        "skip" (mesh geoms and every asset file left out: kinematics only, `robots.files`).
    """
    if meshes not in MESHES:
        raise RobotError(f"meshes must be one of {', '.join(MESHES)}, got {meshes!r}")
    cat = _catalogue()
    key = str(name_or_path)
    if key in cat:
        path, name = cat[key].path, key
        if ee is None and site is None:
            ee = cat[key].ee
    elif key.startswith(DM_CONTROL):
        files.dm_control_file(key)        # unknown, or dm_control not installed: says which
        raise RobotError(f"robot {key!r} not found")   # pragma: no cover (in the catalogue)
    else:
        path = Path(key)
        name = path.stem
        kinds = ", ".join(f"{s} {f}" for s, f in FORMATS.items())
        if path.is_dir():
            found = sorted(p.name for p in path.iterdir() if p.suffix.lower() in FORMATS)
            raise RobotError(f"robot {key!r} is a folder: give one of its model files "
                             f"({', '.join(found) or f'it has none: {kinds}'})")
        if path.suffix.lower() in FORMATS and not path.is_file():
            raise RobotError(f"robot file {key!r} not found (from {Path.cwd()})")
        if path.suffix.lower() not in FORMATS or not path.is_file():
            raise RobotError(f"unknown robot {key!r}: not a named robot ({', '.join(cat)}) "
                             f"nor a model file ({kinds})")
    read = files.read(path, name, meshes)
    return Robot(read.spec, site=site, name=name, ee=ee, source=key, massless=read.massless,
                 skipped=read.skipped)


def _site_spec(robot: Robot):
    spec = robot.spec.copy()
    site = spec.site(robot.site)
    _as_quat(spec, site)
    return spec, site


def _as_quat(spec: mujoco.MjSpec, element) -> np.ndarray:
    """The unit quaternion of a body's or site's orientation, which is set in that form (a
    model may give it as euler angles, an axis-angle, ...: `quat` would then be ignored)."""
    if element.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT:
        element.quat = mujoco.MjSpec.resolve_orientation(spec.compiler.degree,
                                                         spec.compiler.eulerseq, element.alt)
        element.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
    q = np.array(element.quat, float)
    return q / np.linalg.norm(q)


def _variant(robot: Robot, spec: mujoco.MjSpec, name: str) -> Robot:
    """A modified copy of `robot` (its spec changed): the same end point, source and masses."""
    return Robot(spec, site=robot.site, name=name, source=robot.source,
                 massless=robot.massless, skipped=robot.skipped)


def with_tool(robot: Robot, length: float, direction=None) -> Robot:
    """A copy whose last link is longer by `length` m: the site moves that far along
    `direction` (in the site's body frame; default: away from the body origin, i.e. along the
    last link; for a site at its body's origin, an end point given as a body, along the site's
    z axis: the approach direction of the tool frames of URDF and MuJoCo Menagerie models). A
    capsule geom is added for the tool so it is drawn and has mass."""
    spec, site = _site_spec(robot)
    pos = np.array(site.pos, dtype=float)
    if direction is None:
        norm = np.linalg.norm(pos)
        if norm < 1e-12:
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, _as_quat(spec, site))
            direction = rot.reshape(3, 3)[:, 2]
        else:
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
    return _variant(robot, spec, f"{robot.name}+tool{length * 1000:g}mm")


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
        if j != m.body_jntadr[m.jnt_bodyid[j]]:
            # the body's pose turns before its first joint: only that joint's offset is a turn
            # of the body about the joint's axis
            raise RobotError(f"robot {robot.name!r}: joint {m.joint(j).name!r} is not the first "
                             f"of body {m.body(int(m.jnt_bodyid[j])).name!r}'s joints; an "
                             "encoder offset is modelled on the first joint of a body only")
        body = spec.body(m.body(int(m.jnt_bodyid[j])).name)
        axis = np.array(m.jnt_axis[j], float)
        p = np.array(m.jnt_pos[j], float)
        qrot = np.empty(4)
        mujoco.mju_axisAngle2Quat(qrot, axis, off)
        # Rotation about the joint's own axis line (through p): pos += R_b (p - R p).
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, qrot)
        rb = np.empty(9)
        qb = _as_quat(spec, body)
        mujoco.mju_quat2Mat(rb, qb)
        body.pos = np.array(body.pos, float) + rb.reshape(3, 3) @ (p - rot.reshape(3, 3) @ p)
        out = np.empty(4)
        mujoco.mju_mulQuat(out, qb, qrot)
        body.quat = out
    tag = ",".join(f"{math.degrees(o):g}" for o in offsets)
    return _variant(robot, spec, f"{robot.name}+offsets({tag})deg")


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
    site_quat = _as_quat(spec, site)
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
    return _variant(robot, spec, f"{robot.name}+tool{length * 1000:g}mm{mass:g}kg")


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
    return _variant(robot, spec, f"{robot.name}+{site}({', '.join(f'{v:g}' for v in shift)})m")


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
