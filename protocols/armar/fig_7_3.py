"""Fig. 7.3: the data of the three trials: joint angles one after another, hand trajectories with
their bounding boxes (thesis l. 2919-2925)."""
from suite import claims
from suite.protocol import Claim, Scale

from .figures import trials_overview
from .tables import TableProtocol, joint_labels
from .thesis import VISION


def figure(table, protocol, artifacts):
    trials = artifacts["trials"]
    return trials_overview(trials, title="Fig. 7.3: the trials recorded on the (simulated) "
                           "ARMAR-IIIb", joints=joint_labels(table, trials["Q"].shape[1]))


PROTOCOL = TableProtocol(
    id="fig-7.3",
    title="ARMAR-IIIb: joint angles and hand trajectories of the three trials",
    thesis_ref="Fig. 7.3, section 7.1.2 (l. 2919-2951)",
    description=("The three trials (9,907 / 31,684 / 22,353 samples): (a) the seven recorded "
                 "joint angles, trials one after another; (b) the hand (motion capture) in the "
                 "torso frame with each trial's bounding box. Columns span_pct_T<k>: the trial's "
                 "angle span in % of the joint range (mean over joints); box_iou_pct_<ab>: "
                 "overlap of two trials' hand boxes (intersection over union, %)."),
    own_title='{arm}: joint angles and hand trajectories of the trials',
    own_description=("The recording's {k} trial(s) ({trials}): (a) the joint angles, trials one "
                     "after another; (b) the hand (motion capture) with each trial's bounding "
                     "box. Columns span_pct_T<k>: the trial's angle span in % of the nominal "
                     "model's joint ranges (mean over joints); box_iou_pct_<ab>: overlap of two "
                     "trials' hand boxes (intersection over union, %)."),
    data="protocols.armar.data:trials",
    learners=(VISION,),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": ("T1", "T2", "T3"), "describe": True},
    scales={"full": Scale({}), "quick": Scale({}),
            "smoke": Scale({}, fixed={"max_eval": 2000, "overview_samples": 2000})},
    calibrated_by_construction=tuple((c, "the calibrated surrogate's trials "
                                     "(simulation.TRIALS: boxes and drifts) were shaped so that "
                                     "this holds") for c in ("t1-covers-most", "t2-t3-close")),
    claims=(
        Claim("t1-covers-most", "the trajectories of this trial cover a big part of the "
              "configuration space", "trial 1 spans more than 60 % of each joint's range (mean "
              "over joints), more than 1.3 x what trials 2 and 3 span",
              claims.all_of(claims.level("T1", stat="span_pct_T1", above=60.0),
                            claims.level("T1", stat="span_ratio_1_23", above=1.3)), scope="run"),
        Claim("t2-t3-close", "The 22,353 samples observed during the last trial were recorded "
              "with a lower frame rate in a region close to that of the second trial.", "the hand "
              "boxes of trials 2 and 3 overlap more (IoU) than either overlaps trial 1's",
              claims.level("T1", stat="box_iou_23_over_1x", above=1.0), scope="run"),
    ),
    figure=figure,
    figure_artifacts=("trials",),
    drawers=("protocols.armar.scene:draw",),
)
