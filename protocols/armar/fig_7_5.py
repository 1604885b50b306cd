"""Fig. 7.5: the left arm's encoders against joint angles reconstructed by IK from the
motion-capture markers (thesis l. 2971-2978), on the surrogate or on a recording with the IK's
angles as columns qik1 ... qikN (`--data PATH`, `data.joint_recording`)."""
import dataclasses

from suite import claims
from suite.data import robot_options
from suite.protocol import Claim, Protocol, Scale

from .data import joint_recording, recording_trial
from .figures import joint_validation
from .recording import ROBOT, allow_extra_columns, nominal_robot
from .tables import TableProtocol, joint_labels

OBSERVED_IK = "protocols.armar.adapters:Observed:channel=ik"  # the IK angles are its test inputs


def figure(table, protocol, artifacts):
    joints = artifacts["joints"]
    return joint_validation(joints, title="Fig. 7.5: encoders (solid) and IK from motion "
                            "capture (dotted), trial 2, 120 s",
                            names=joint_labels(table, joints["recorded"].shape[1]))


class JointProtocol(TableProtocol):
    """Fig. 7.5's protocol: a `data_path` is checked before any cell runs for what Fig. 7.5
    reads (`data.joint_recording`: the format, its units and the columns qik1 ... qikN, but not
    the tables' n_learn rows per trial: Fig. 7.5 does not split a trial); a file without the
    columns stops the run naming them."""

    def cells(self, scale: str = "full", seed: int = 0, learners=None, overrides=None,
              add_learners=()):
        out = Protocol.cells(self, scale, seed, learners, overrides, add_learners)
        given = "trial" in (overrides or {})
        for path, allow, robot, options in sorted(
                {(c.p["data_path"], allow_extra_columns(c.p), c.p.get(ROBOT),
                  tuple(robot_options(c.p).items())) for c in out if c.p.get("data_path")},
                key=str):
            rec, _ = joint_recording(path, allow, robot=nominal_robot(robot, **dict(options)))
            out = [dataclasses.replace(c, params=tuple(sorted(
                       {**c.p, "trial": recording_trial(rec, c.p["trial"], given)}.items())))
                   if c.p.get("data_path") == path else c for c in out]
        return out


PROTOCOL = JointProtocol(
    id="fig-7.5",
    title="ARMAR-IIIb: recorded joint angles against IK from motion capture",
    thesis_ref="Fig. 7.5, section 7.1.3 (l. 2971-2978)",
    description=("The motion-capture markers of every link of the real arm (placed with 6 mm "
                 "error against the model's marker positions, seen with the motion capture's "
                 "noise) are fitted by the nominal model's markers with damped least-squares IK "
                 "(`suite.ik.resolved_rate_ik`, warm start from the previous frame); 120 s of "
                 "trial 2, every 6th frame. Rows joint_<j>: |IK - recorded| in degrees; columns "
                 "shift_deg_<j>: the signed median shift; lateral_over_proximal: mean "
                 "|IK - recorded| of the under arm and wrist joints over that of the shoulder and "
                 "upper-arm joints. On a recording (--data): its columns qik1 ... qikN (rad) are the "
                 "IK's angles, compared with q1 ... qN over the same window."),
    own_title='{arm}: recorded joint angles against IK from motion capture',
    own_description=("The recording's joint angles q1 ... qN against the angles its "
                     'motion-capture IK reconstructed (columns qik1 ... qikN), over the window of'
                     ' one trial; rows joint_<j>: |IK - recorded| in degrees; columns '
                     'shift_deg_<j>: the signed median shift.'),
    data="protocols.armar.data:joint_validation",
    learners=(OBSERVED_IK,),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics",
           "splits": tuple(f"joint_{j}" for j in range(1, 8)), "trial": 2, "start_s": 0.0, "length_s": 120.0, "every": 6},
    scales={"full": Scale({}), "quick": Scale({}, fixed={"every": 12}),
            "smoke": Scale({}, fixed={"length_s": 20.0, "every": 20, "ik_iter": 10})},
    claims=(
        Claim("elbow-shift-7deg", "the values of the elbow joint are shifted by a constant "
              "offset of approximately seven degrees", "median of IK - recorded for the elbow "
              "between 5° and 9°", claims.level("joint_4", stat="shift_deg_4", above=5.0,
                                                below=9.0), scope="run",
              note="the surrogate's real arm has its elbow encoder off by 7° by construction; "
                   "the claim checks that IK from motion capture finds it",
              by_construction="both surrogates' real arms have the elbow encoder off by 7° "
                              "(l. 2977); IK from the markers can only miss it (on a recording, "
                              "--data, the claim is evidence)"),
        Claim("lateral-worse", "It can be seen that the more lateral the joint axis is, the "
              "higher the difference there is between the curves.", "mean |IK - recorded| of "
              "joints 5-7 above that of joints 1-3", claims.level(
                  "joint_1", stat="lateral_over_proximal", above=1.0), scope="run"),
    ),
    figure=figure,
    figure_artifacts=("joints",),
)
