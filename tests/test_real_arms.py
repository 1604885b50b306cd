"""Real arms as they ship (issue 34): models shaped as MuJoCo Menagerie ships them (no site, finger
slides coupled by a tendon and an equality, actuators, a keyframe `home`, meshes in assets/),
a URDF of a 3-link arm in a ROS package, and dm_control's packaged arms. Any end point (a site or
a body, `ee=`); the arm is the chain to it, every other joint held at the keyframe; the FK is
MuJoCo's own body position; each refusal is a named error (exit 2, nothing written).

The models are written here, not copied from Menagerie."""
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import protocols
import robots
from robots import files
from suite import data, runner
from suite.app import cli

RNG = np.random.default_rng(34)
TET = "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"

# franka_emika_panda/panda.xml in shape: body poses as Menagerie gives them (Franka's frames),
# a class per part, joint limits from the defaults and per joint (joint 7 without limits here)
PANDA_BODIES = [("link1", "0 0 0.333", None, "-2.8973 2.8973"),
                ("link2", "0 0 0", "1 -1 0 0", "-1.7628 1.7628"),
                ("link3", "0 -0.316 0", "1 1 0 0", None),
                ("link4", "0.0825 0 0", "1 1 0 0", "-3.0718 -0.0698"),
                ("link5", "-0.0825 0.384 0", "1 -1 0 0", None),
                ("link6", "0 0 0", "1 1 0 0", "-0.0175 3.7525"),
                ("link7", "0.088 0 0", "1 1 0 0", "unlimited")]
HOME = (0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853, 0.04, 0.04)


def panda_folder(folder: Path, inertials: bool = True) -> Path:
    """A Menagerie-shaped Panda folder (panda.xml, assets/*.obj); without inertials, the
    bodies' masses come from their mesh geoms."""
    (folder / "assets").mkdir(parents=True)
    meshes = ["link0", *(b[0] for b in PANDA_BODIES), "hand", "finger"]
    for name in meshes:
        (folder / "assets" / f"{name}.obj").write_text(TET)
    def inertial(mass):
        return (f'<inertial mass="{mass}" pos="0 0 0.03" diaginertia="0.01 0.01 0.01"/>'
                if inertials else "")
    body = (f'<body name="link0" childclass="panda">{inertial(0.63)}'
            '<geom mesh="link0" class="visual"/><geom mesh="link0" class="collision"/>')
    for i, (name, pos, quat, rng) in enumerate(PANDA_BODIES, 1):
        limits = {None: "", "unlimited": ' limited="false"'}.get(rng, f' range="{rng}"')
        turn = f' quat="{quat}"' if quat else ""
        body += (f'<body name="{name}" pos="{pos}"{turn}>'
                 f'{inertial(3.0 - 0.3 * i)}<joint name="joint{i}"{limits}/>'
                 f'<geom mesh="{name}" class="visual"/><geom mesh="{name}" class="collision"/>')
    body += ('<body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">'
             f'{inertial(0.73)}<geom mesh="hand" class="visual"/>'
             f'<body name="left_finger" pos="0 0 0.0584">{inertial(0.015)}'
             '<joint name="finger_joint1" class="finger"/><geom mesh="finger" class="visual"/>'
             '</body>'
             f'<body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">{inertial(0.015)}'
             '<joint name="finger_joint2" class="finger"/><geom mesh="finger" class="visual"/>'
             '</body></body>' + "</body>" * (len(PANDA_BODIES) + 1))
    actuators = "".join(f'<general class="panda" name="actuator{i}" joint="joint{i}" '
                        'gainprm="4500" biasprm="0 -4500 -450"/>' for i in range(1, 8))
    path = folder / "panda.xml"
    path.write_text(f"""<mujoco model="panda">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <option integrator="implicitfast"/>
  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1" range="-2.8973 2.8973"/>
      <general dyntype="none" biastype="affine" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
      <default class="finger"><joint axis="0 1 0" type="slide" range="0 0.04"/></default>
      <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
      <default class="collision"><geom type="mesh" group="3"/></default>
    </default>
  </default>
  <asset>{"".join(f'<mesh name="{n}" file="{n}.obj"/>' for n in meshes)}</asset>
  <worldbody><light name="top" pos="0 0 2" mode="trackcom"/>{body}</worldbody>
  <tendon><fixed name="split"><joint joint="finger_joint1" coef="0.5"/>
    <joint joint="finger_joint2" coef="0.5"/></fixed></tendon>
  <equality><joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001"
    solref="0.005 1"/></equality>
  <actuator>{actuators}<general class="panda" name="actuator8" tendon="split"
    forcerange="-100 100" ctrlrange="0 255" gainprm="0.01568627451 0 0" biasprm="0 -100 -10"/>
  </actuator>
  <keyframe><key name="home" qpos="{' '.join(map(str, HOME))}"
    ctrl="0 0 0 -1.57079 0 1.57079 -0.7853 255"/></keyframe>
</mujoco>
""")
    return path


URDF = """<?xml version="1.0"?>
<robot name="arm3">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="package://arm3_description/meshes/base.dae"/>
      </geometry></visual>
    <collision><geometry><mesh filename="package://arm3_description/meshes/base.obj"/>
      </geometry></collision>
  </link>
  <link name="link1">{inertial}</link>
  <link name="link2">{inertial}</link>
  <link name="link3">{inertial}</link>
  <link name="tool0"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="joint3" type="continuous"><parent link="link2"/><child link="link3"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="link3"/><child link="tool0"/>
    <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/></joint>
</robot>
"""
INERTIAL = ('<inertial><origin xyz="0.1 0 0"/><mass value="1"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>')


def urdf_package(root: Path, inertials: bool = True) -> Path:
    """A ROS description package: arm3_description/urdf/arm3.urdf, its collision mesh in
    arm3_description/meshes/ (named package://...; the visual .dae is not there: MuJoCo's URDF
    compiler discards visuals)."""
    pkg = root / "arm3_description"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "base.obj").write_text(TET)
    path = pkg / "urdf" / "arm3.urdf"
    path.write_text(URDF.format(inertial=INERTIAL if inertials else ""))
    return path


def arm3_oracle(Q):
    """The URDF's tool0 position from its joint origins, written out (z-y-x rpy, z axes)."""
    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        R = np.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R
    out = []
    for q1, q2, q3 in Q:
        p = np.array([0.0, 0.0, 0.1])
        R = rot(2, q1)
        p = p + R @ [0.0, 0.0, 0.2]
        R = R @ rot(0, math.pi / 2) @ rot(2, q2)
        p = p + R @ [0.3, 0.0, 0.0]
        R = R @ rot(2, q3)
        out.append(p + R @ [0.2, 0.0, 0.0])
    return np.array(out)


def postures(robot, n=200):
    """n random postures within the model's joint ranges, and the corners of the box."""
    lim = robot.joint_ranges
    return np.vstack([lim[:, 0], lim[:, 1], RNG.uniform(lim[:, 0], lim[:, 1], (n, robot.n_dof))])


def mujocos_own(path, names, Q, point, kind="body", key="home"):
    """`point`'s world position by MuJoCo alone: the model compiled from its file, posed at its
    keyframe, the joints `names` set to Q, mj_kinematics."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    if key is not None and m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, m.key(key).id)
    adr = [m.jnt_qposadr[m.joint(n).id] for n in names]
    out = np.empty((len(Q), 3))
    for i, q in enumerate(Q):
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        out[i] = d.xpos[m.body(point).id] if kind == "body" else d.site_xpos[m.site(point).id]
    return out


def run(pid, out, *extra):
    return cli.main(["run", pid, "--scale", "smoke", "--quiet", "--jobs", "1", "--out", str(out),
                     *extra])


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    return panda_folder(tmp_path_factory.mktemp("menagerie") / "franka_emika_panda")


@pytest.fixture(scope="module")
def arm3(tmp_path_factory):
    return urdf_package(tmp_path_factory.mktemp("ros"))


# ---- the Menagerie-shaped Panda as it ships ---------------------------------------------------

def test_a_menagerie_panda_as_it_ships_is_its_chain_to_the_hand(panda):
    robot = robots.load(panda)
    assert (robot.end.kind, robot.ee) == ("body", "hand")
    assert "deepest body reached from the world through hinge joints" in robot.end.why
    assert robot.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert robot.held_at == "keyframe 'home'"
    assert robot.held_joints == {"finger_joint1": 0.04, "finger_joint2": 0.04}
    # ranges: the class default, a joint's own, and joint 7 unlimited (stated: +-pi)
    assert robot.unlimited_joints == ["joint7"]
    expected = [(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
                (-2.8973, 2.8973), (-0.0175, 3.7525), (-math.pi, math.pi)]
    assert np.abs(robot.joint_ranges - expected).max() < 1e-12
    note = robot.describe()
    assert note["not_in_kinematics"] == {"tendons": 1, "equalities": 1, "actuators": 8}
    assert note["unlimited_joints"] == ["joint7"] and note["held_at"] == "keyframe 'home'"
    assert note["joints_not_moving_ee"] == ["joint7"]      # the hand lies on joint 7's axis
    json.dumps(note)


@pytest.mark.parametrize("ee, chain", [(None, 7), ("hand", 7), ("link4", 4), ("link7", 7)])
def test_fk_is_mujocos_own_body_position_at_postures_within_the_models_ranges(panda, ee, chain):
    robot = robots.load(panda, ee=ee)
    assert robot.n_dof == chain
    Q = postures(robot)
    own = mujocos_own(panda, robot.joint_names, Q, ee or "hand")
    assert np.abs(robot.fk(Q) - own).max() * 1000.0 < 1e-9          # mm
    m = mujoco.MjModel.from_xml_path(str(panda))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    d.qpos[robot.qpos_adr] = Q[7]
    mujoco.mj_kinematics(m, d)
    assert np.abs(robot.fk_pose(Q[7])[0, :3, :3] - d.xmat[m.body(ee or "hand").id].reshape(3, 3)
                  ).max() < 1e-12


def test_the_menagerie_panda_reaches_where_frankas_table_puts_the_flange(panda):
    shipped, table = robots.load(panda), robots.load("panda")
    Q = postures(table)
    assert np.abs(shipped.fk(Q) - table.fk(Q)).max() * 1000.0 < 1e-9


def test_joints_off_the_chain_are_held_at_home_in_every_question(panda):
    robot = robots.load(panda)
    m = mujoco.MjModel.from_xml_path(str(panda))
    d = mujoco.MjData(m)
    home = m.key("home").id
    Q, Qd, Qdd = (RNG.uniform(-1, 1, (5, 7)) for _ in range(3))
    # the fingers drawn open at home
    mujoco.mj_resetDataKeyframe(m, d, home)
    d.qpos[:7] = Q[0]
    mujoco.mj_kinematics(m, d)
    xpos, _ = robot.geom_poses(Q[0])
    finger = m.body("left_finger").id
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == finger]
    assert np.abs(xpos[geoms] - d.geom_xpos[geoms]).max() < 1e-12
    assert abs(d.qpos[7] - 0.04) < 1e-15
    # the Jacobian at that posture
    mujoco.mj_comPos(m, d)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBody(m, d, jacp, jacr, m.body("hand").id)
    J = robot.jacobian(Q[0])[0]
    assert np.abs(J[:3] - jacp[:, :7]).max() < 1e-12 and np.abs(J[3:] - jacr[:, :7]).max() < 1e-12

    # inverse dynamics: the rigid-body torques with the fingers standing still at home
    def torques(start):
        m.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
                               | mujoco.mjtDisableBit.mjDSBL_SPRING
                               | mujoco.mjtDisableBit.mjDSBL_DAMPER)
        out = []
        for q, qd, qdd in zip(Q, Qd, Qdd):
            d.qpos[:], d.qvel[:], d.qacc[:] = start, 0.0, 0.0
            d.qpos[:7], d.qvel[:7], d.qacc[:7] = q, qd, qdd
            mujoco.mj_inverse(m, d)
            out.append(d.qfrc_inverse[:7].copy())
        return np.array(out)

    T = robot.inverse_dynamics(Q, Qd, Qdd)
    assert np.abs(T - torques(m.key_qpos[home])).max() < 1e-9
    assert np.abs(T - torques(m.qpos0)).max() > 1e-6      # the fingers' posture matters
    # and the kinematics after dynamics still stand on the held posture
    assert np.abs(robot.geom_poses(Q[0])[0][geoms] - xpos[geoms]).max() < 1e-12


def test_kbm_llms_is_exact_on_the_menagerie_panda_end_to_end(panda, tmp_path, capsys):
    # the end point named on the command line: link 4, a 4-hinge chain (3^4 coefficients); the
    # other joints held at home; noise-free data: LLMS is exact
    out = tmp_path / "out"
    assert run("fig-6.3a", out, "--robot", str(panda), "--set", "ee=link4",
               "--set", "noise_deg=0") == 0
    printed = capsys.readouterr().out
    assert "end point body 'link4' (ee=link4)" in printed
    assert "held at keyframe 'home': joint5=0, joint6=1.57079, joint7=-0.7853" in printed
    import pandas as pd
    t = pd.read_csv(out / "fig-6.3a" / "results.csv")
    assert set(t["status"]) == {"ok"} and set(t["ee"]) == {"link4"} and set(t["n_dof"]) == {4}
    assert t["max"].max() < 1e-6, t[["n_train", "split", "max"]]      # mm
    manifest = json.loads((out / "fig-6.3a" / "manifest.json").read_text())
    assert manifest["overrides"]["ee"] == "link4"
    if "robots" in manifest:      # the runner writes suite.data.robot_notes (issue 34)
        [note] = manifest["robots"]
        assert note["ee"] == "link4" and note["held_at"] == "keyframe 'home'"
        assert note["joints"] == ["joint1", "joint2", "joint3", "joint4"]


def test_the_default_end_point_is_printed_and_noted(panda, capsys):
    plan = runner.prepare(protocols.get("fig-6.3a"), "smoke", Path("/nonexistent-out"),
                          overrides={"robot": str(panda)})
    [note] = data.robot_notes(plan.cells)
    assert note["ee"] == "hand" and note["ee_kind"] == "body" and note["ee_given"] is None
    assert note["held_joints"] == {"finger_joint1": 0.04, "finger_joint2": 0.04}
    assert note["unlimited_joints"] == ["joint7"] and note["meshes"] == "load"
    cli._say_robots([plan])
    printed = capsys.readouterr().out
    assert "end point body 'hand': the deepest body reached from the world" in printed
    assert "another end point: --set ee=NAME" in printed
    assert "not in the kinematics: 1 tendon, 1 equality, 8 actuators" in printed


UR5E = """<mujoco model="ur5e">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <default><default class="ur5e"><joint axis="0 1 0" range="-6.28319 6.28319" armature="0.1"/>
    <default class="size3_limited"><joint range="-3.1415 3.1415"/></default>
    <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
  </default></default>
  <asset><mesh name="base" file="base.obj"/></asset>
  <worldbody>
    <body name="base" quat="0 0 0 -1" childclass="ur5e">
      <inertial mass="4.0" pos="0 0 0" diaginertia="0.0044 0.0044 0.0072"/>
      <geom mesh="base" class="visual"/>
      <body name="shoulder_link" pos="0 0 0.163">
        <inertial mass="3.7" pos="0 0 0" diaginertia="0.0102 0.0102 0.0067"/>
        <joint name="shoulder_pan_joint" axis="0 0 1"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
          <inertial mass="8.393" pos="0 0 0.2125" diaginertia="0.1338 0.1338 0.0151"/>
          <joint name="shoulder_lift_joint"/>
          <body name="forearm_link" pos="0 -0.131 0.425">
            <inertial mass="2.275" pos="0 0 0.196" diaginertia="0.0312 0.0312 0.004095"/>
            <joint name="elbow_joint" class="size3_limited"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
              <inertial mass="1.219" pos="0 0.127 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
              <joint name="wrist_1_joint"/>
              <body name="wrist_2_link" pos="0 0.127 0">
                <inertial mass="1.219" pos="0 0 0.1" diaginertia="0.0025599 0.0025599 0.0021942"/>
                <joint name="wrist_2_joint" axis="0 0 1"/>
                <body name="wrist_3_link" pos="0 0 0.1">
                  <inertial mass="0.1889" pos="0 0.0771 0" quat="1 0 0 1"
                    diaginertia="0.000132134 9.90863e-05 9.90863e-05"/>
                  <joint name="wrist_3_joint"/>
                  <site name="attachment_site" pos="0 0.1 0" quat="-1 1 0 0"/>
                </body></body></body></body></body></body></body>
  </worldbody>
  <keyframe><key name="home" qpos="-1.5708 -1.5708 1.5708 -1.5708 -1.5708 0"/></keyframe>
</mujoco>
"""


def test_a_menagerie_ur5e_names_its_attachment_site(tmp_path, capsys):
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "base.obj").write_text(TET)
    path = tmp_path / "ur5e.xml"
    path.write_text(UR5E)
    shipped = robots.load(path)       # no site 'ee': the deepest body, on the last joint's axis
    assert shipped.ee == "wrist_3_link" and shipped.still_joints == ["wrist_3_joint"]
    plan = runner.prepare(protocols.get("fig-6.3a"), "smoke", tmp_path / "out",
                          overrides={"robot": str(path)})
    cli._say_robots([plan])
    printed = capsys.readouterr().out
    assert "wrist_3_joint turns the end point without moving it" in printed
    assert "another end point: --set ee=NAME (a site or body of the model; its sites: " \
           "attachment_site)" in printed
    robot = robots.load(path, ee="attachment_site")     # the flange, on the last axis too
    assert robot.n_dof == 6 and robot.end.kind == "site"
    assert robot.still_joints == ["wrist_3_joint"]
    Q = postures(robot)
    own = mujocos_own(path, robot.joint_names, Q, "attachment_site", "site")
    assert np.abs(robot.fk(Q) - own).max() * 1000.0 < 1e-9
    assert robot.unlimited_joints == [] and robot.joint_ranges[2, 1] == 3.1415


def test_a_body_end_point_carries_the_variants(panda):
    robot = robots.load(panda)
    tool = robots.with_tool(robot, 0.1)     # along the hand's z axis, its approach direction
    Q = postures(robot, 20)
    R = robot.fk_pose(Q)
    assert np.abs(tool.fk(Q) - (R[:, :3, 3] + 0.1 * R[:, :3, 2])).max() < 1e-12
    off = RNG.uniform(-0.1, 0.1, 7)
    shifted = robots.with_joint_offsets(robot, off)
    assert np.abs(shifted.fk(Q) - robot.fk(Q + off)).max() < 1e-12


def test_a_body_with_two_hinges_gives_them_in_the_models_order():
    xml = """<mujoco><worldbody><body name="a" euler="0 0 30">
      <joint name="first" axis="0 0 1"/><joint name="second" axis="0 1 0"/><geom size="0.05"/>
      <body name="b" pos="0.3 0 0"><geom size="0.05"/></body></body></worldbody></mujoco>"""
    robot = robots.Robot(mujoco.MjSpec.from_string(xml))
    assert robot.joint_names == ["first", "second"] and robot.ee == "b"
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    Q = RNG.uniform(-2, 2, (50, 2))
    for q, p in zip(Q, robot.fk(Q)):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        assert np.abs(d.xpos[2] - p).max() < 1e-12
    off = np.array([0.2, 0.0])       # a body given by euler angles: an offset still exact
    assert np.abs(robots.with_joint_offsets(robot, off).fk(Q) - robot.fk(Q + off)).max() < 1e-12
    with pytest.raises(robots.RobotError, match="'second' is not the first of body 'a'"):
        robots.with_joint_offsets(robot, [0.0, 0.1])


# ---- URDF --------------------------------------------------------------------------------------

def test_a_urdf_arm_loads_with_its_fixed_tool_link_as_the_end_point(arm3):
    robot = robots.load(arm3)
    assert (robot.end.kind, robot.ee) == ("body", "tool0")
    assert robot.joint_names == ["joint1", "joint2", "joint3"]
    assert robot.unlimited_joints == ["joint3"]                       # continuous: +-pi
    assert np.abs(robot.joint_ranges - [(-3, 3), (-2, 2), (-math.pi, math.pi)]).max() < 1e-12
    assert robot.model.nmesh == 1                                     # package:// found
    Q = postures(robot)
    assert np.abs(robot.fk(Q) - arm3_oracle(Q)).max() * 1000.0 < 1e-9
    assert robot.dynamics_problem is None
    assert robots.load(arm3, ee="link3").n_dof == 3


def test_kbm_llms_is_exact_on_the_urdf_arm_end_to_end(arm3, tmp_path, capsys):
    out = tmp_path / "out"
    assert run("fig-6.3a", out, "--robot", str(arm3), "--set", "noise_deg=0") == 0
    assert "end point body 'tool0'" in capsys.readouterr().out
    import pandas as pd
    t = pd.read_csv(out / "fig-6.3a" / "results.csv")
    assert set(t["status"]) == {"ok"} and set(t["n_dof"]) == {3}
    assert t["max"].max() < 1e-6


def test_a_urdf_without_its_links_masses_serves_kinematics_only(tmp_path):
    robot = robots.load(urdf_package(tmp_path, inertials=False))
    Q = postures(robot, 20)
    assert np.abs(robot.fk(Q) - arm3_oracle(Q)).max() < 1e-12
    with pytest.raises(robots.RobotError, match="no mass or inertia in the model"):
        robot.inverse_dynamics(Q, Q, Q)


# ---- dm_control's arms -------------------------------------------------------------------------

def _hinge_reachable(m):
    """Bodies reached from the world through hinge joints only (at least one)."""
    ok, hinges = [True] + [False] * (m.nbody - 1), [0] * m.nbody
    for b in range(1, m.nbody):
        p, a, n = m.body_parentid[b], m.body_jntadr[b], m.body_jntnum[b]
        ok[b] = ok[p] and all(m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(a, a + n))
        hinges[b] = hinges[p] + n
    return [b for b in range(1, m.nbody) if ok[b] and hinges[b]]


def test_the_dm_control_arms_are_the_packages_serial_hinge_chains(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)     # MuJoCo logs walker.xml's deprecation warning to the cwd
    folder = files.dm_control_file("dm_control:reacher").parent
    for path in sorted(folder.glob("*.xml")):
        m = mujoco.MjModel.from_xml_path(str(path))
        if path.stem in files.DM_CONTROL_ARMS:
            continue
        # no other file has a point that hinges from the world move (pendulum: only its hinge)
        for b in _hinge_reachable(m):
            d = mujoco.MjData(m)
            mujoco.mj_kinematics(m, d)
            j = m.body_jntadr[b] + m.body_jntnum[b] - 1
            points = [d.xpos[b]] + [d.site_xpos[s] for s in range(m.nsite) if m.site_bodyid[s] == b]
            assert all(np.linalg.norm(np.cross(d.xaxis[j], p - d.xanchor[j])) < 1e-9
                       for p in points), (path.stem, m.body(b).name)
    for name, arm in files.DM_CONTROL_ARMS.items():
        robot = robots.load(files.DM_CONTROL + name)
        assert robot.n_dof == arm.n_dof and robot.ee == arm.ee and not robot.still_joints
        kind = "site" if robot.end.kind == "site" else "body"
        Q = postures(robot, 50)
        own = mujocos_own(folder / f"{name}.xml", robot.joint_names, Q, arm.ee, kind, None)
        assert np.abs(robot.fk(Q) - own).max() * 1000.0 < 1e-9, name
    assert "dm_control:reacher" in robots.available()


# ---- refusals, each exit 2 with its message, nothing written -----------------------------------

GRIPPER = """<mujoco model="gripper"><worldbody><body name="base"><joint name="yaw"/>
  <geom size="0.05"/><body name="palm" pos="0 0 0.2"><geom size="0.03"/>
  <body name="left_pad" pos="0.03 0 0.05"><joint name="left" axis="0 1 0"/><geom size="0.01"/>
  </body>
  <body name="right_pad" pos="-0.03 0 0.05"><joint name="right" axis="0 1 0"/><geom size="0.01"/>
  </body></body></body>
  <body name="cube" pos="0.5 0 0"><freejoint name="cube"/>
    <geom size="0.02 0.02 0.02" type="box"/></body>
  </worldbody></mujoco>"""
FLOATING = """<mujoco model="floating"><worldbody><body name="torso"><freejoint name="root"/>
  <geom size="0.1"/><body name="arm" pos="0.2 0 0"><joint name="shoulder"/><geom size="0.05"/>
  </body></body></worldbody></mujoco>"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("case", ["slide", "tie", "unknown", "free", "mesh", "meshes",
                                  "dynamics", "no-robot", "dm_control", "folder"])
def test_each_refusal_exits_2_naming_what_to_do(case, panda, tmp_path, capsys):
    out = tmp_path / "out"
    if case == "slide":
        args, match = ("fig-6.3a", "--robot", str(panda), "--set", "ee=left_finger"), (
            "joint 'finger_joint1' on the chain from the world to body 'left_finger' is a slide "
            "joint; these learners model revolute chains")
    elif case == "tie":
        args, match = ("fig-6.3a", "--robot", _write(tmp_path, "gripper.xml", GRIPPER)), (
            "the deepest bodies reached from the world through hinge joints and fixed "
            "attachments tie: 'left_pad', 'right_pad'")
    elif case == "unknown":
        args, match = ("fig-6.3a", "--robot", str(panda), "--set", "ee=tcp"), (
            "robot 'panda' has no site or body 'tcp' (ee: a site or a body); its sites: none; "
            "its bodies: 'link0', 'link1'")
    elif case == "free":
        args, match = ("fig-6.3a", "--robot", _write(tmp_path, "floating.xml", FLOATING),
                       "--set", "ee=arm"), "joint 'root' on the chain from the world to body " \
                                           "'arm' is a free joint"
    elif case == "mesh":
        broken = panda_folder(tmp_path / "broken")
        (broken.parent / "assets" / "link3.obj").unlink()
        args, match = ("fig-6.3a", "--robot", str(broken)), (
            f"mesh file 'link3.obj' not found in {broken.parent / 'assets'}")
    elif case == "meshes":
        args, match = ("fig-6.3a", "--set", "meshes=none"), (
            "meshes=\"none\" must be 'load' or 'skip'")
    elif case == "dynamics":
        heavy = panda_folder(tmp_path / "no_inertials", inertials=False)
        args, match = ("fig-6.9a", "--robot", str(heavy), "--set", "meshes=skip"), (
            "this protocol learns inverse dynamics: robot 'panda': the masses of bodies 'link1'")
    elif case == "no-robot":
        args, match = ("fig-6.10", "--set", "ee=hand"), "protocol 'fig-6.10' has no parameter 'ee'"
    elif case == "dm_control":
        args, match = ("fig-6.3a", "--robot", "dm_control:cartpole"), (
            "the arms among dm_control's packaged models are dm_control:acrobot")
    else:
        args, match = ("fig-6.3a", "--robot", str(panda.parent)), (
            "is a folder: give one of its model files (panda.xml)")
    assert run(args[0], out, *args[1:]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err, err
    assert not out.exists()


def test_missing_meshes_can_be_left_out_for_kinematics(tmp_path):
    broken = panda_folder(tmp_path / "broken")
    for mesh in (broken.parent / "assets").iterdir():
        mesh.unlink()
    with pytest.raises(robots.RobotError, match="and 7 more not found in"):
        robots.load(broken)
    skipped = robots.load(broken, meshes="skip")
    assert skipped.model.ngeom == 0 and len(skipped.skipped) == 10
    Q = postures(skipped, 20)
    assert np.abs(skipped.fk(Q) - robots.load("panda").fk(Q)).max() < 1e-12
    # explicit inertials: the dynamics do not need the meshes
    assert skipped.dynamics_problem is None
    plan = runner.prepare(protocols.get("fig-6.3a"), "smoke", tmp_path / "out",
                          overrides={"robot": str(broken), "meshes": "skip"})
    assert {c.p["meshes"] for c in plan.cells} == {"skip"}


def test_every_protocol_with_a_robot_takes_an_end_point_and_meshes():
    for pid, proto in protocols.available().items():
        for scale in proto.scales:
            keys = set(runner.settable(proto, scale))
            assert ("robot" in keys) == ("ee" in keys) == ("meshes" in keys), (pid, scale)


def test_data_check_takes_the_end_point(panda, tmp_path, capsys):
    from protocols.armar.recording import Recording, write_recording
    robot = robots.load(panda, ee="link4")
    Q = postures(robot, 600)[:600]
    p = robot.fk(Q)
    path = tmp_path / "rec.csv"
    write_recording(Recording(np.repeat([1, 2], 300), np.tile(np.arange(300) / 20.0, 2), Q, p, p,
                              p), path)
    assert cli.main(["data", "check", str(path), "--robot", str(panda), "--ee", "link4",
                     "--n-learn", "100"]) == 0
    assert "checked with robot panda (4 DoF)" in capsys.readouterr().out
    assert cli.main(["data", "check", str(path), "--robot", str(panda), "--n-learn", "100"]) == 2
    assert "wrong joint count" in capsys.readouterr().err
