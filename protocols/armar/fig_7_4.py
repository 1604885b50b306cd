"""Fig. 7.4: an excerpt of the hand's coordinates as vision, motion capture and the inbuilt FK
report them (thesis l. 2953-2960)."""
from suite import claims
from suite.protocol import Claim, Scale

from .figures import channels_excerpt
from .tables import TableProtocol
from .thesis import FK, VISION

EXCERPT = {"trial": 2, "start_s": 60.0, "length_s": 40.0}


def figure(table, protocol, artifacts):
    return channels_excerpt(artifacts["excerpt"], title="Fig. 7.4: vision, motion capture "
                            "('vicon') and the inbuilt FK, trial 2, 40 s")


PROTOCOL = TableProtocol(
    id="fig-7.4",
    title="ARMAR-IIIb: vision, motion capture and FK over time (excerpt)",
    thesis_ref="Fig. 7.4, section 7.1.3 (l. 2953-2960)",
    description=("40 s of trial 2 (from 60 s on): x, y and z of the hand in the torso frame "
                 "from stereo vision, motion capture and the inbuilt FK; rows: each channel's "
                 "errors against motion capture over all data (as Table 7.1)."),
    own_title='{arm}: vision, motion capture and nominal FK over time (excerpt)',
    own_description=('40 s of one trial (its second, or only, one unless --set excerpt names '
                     'another): x, y and z of the hand from the vision channel, motion capture '
                     "and the nominal FK; rows: each channel's errors against motion capture over"
                     ' all data (as Table 7.1).'),
    data="protocols.armar.data:trials",
    learners=(VISION, FK),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": ("all", "x", "y", "z"), "describe": True,
           "excerpt": EXCERPT},
    scales={"full": Scale({}), "quick": Scale({}),
            "smoke": Scale({}, fixed={"max_eval": 2000, "overview_samples": 2000})},
    claims=(
        Claim("fk-inaccurate-vision-close", "The inaccuracy of the prediction of the kinematic "
              "model can be observed directly. However, the differences between the data of the "
              "motion capture data and the internal vision are surprisingly small.",
              "the inbuilt FK's mean error at least 5 x the vision's",
              claims.cell_ratio({"split": "all", "where": {"learner": FK}},
                                {"split": "all", "where": {"learner": VISION}}, test="above",
                                factor=5.0), scope="run",
              note="both levels are calibration targets of the surrogate (Table 7.1)"),
    ),
    figure=figure,
    figure_artifacts=("excerpt",),
    drawers=("protocols.armar.scene:draw",),
)
