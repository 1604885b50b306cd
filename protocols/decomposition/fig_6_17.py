"""Fig. 6.17: incremental learning of a decomposition into two KBMs on dh8, tool use and joint
shift (thesis l. 2871-2876)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import online_curves

# Parts start as the exact KBMs of the unmodified arm's partial kinematics (kbm-llms on the
# independent exploration, 2·3^4 samples per part), then learn by the δ-rule at rate 1 without
# mini-batches (the thesis's settings); the learn ratio is 0.5 (chapter 5's default).
KBM = "decomposition:inner=kbm-delta:learning_rate=1.0,init_inner=kbm-llms,init=robot:dh8,nu=0.5"
LABELS = {KBM: "decomposition, two 4-DoF KBMs (δ-rule, rate 1)"}
VARIANTS = ({"deformation": "tool", "tool_mm": 200.0},
            {"deformation": "shift", "joint_offsets_deg": 10.0})


def figure(table, protocol, artifacts):
    return online_curves(table, panel="deformation", labels=LABELS, title="Fig. 6.17: dh8")


def start_and_end(deformation: str, end_below: float):
    return claims.all_of(
        claims.level("intra", where={"deformation": deformation, "n_train": 0}, agg="min",
                     above=50.0),
        claims.level("intra", where={"deformation": deformation, "n_train": "max"},
                     below=end_below))


PROTOCOL = Protocol(
    id="fig-6.17",
    title="Two KBM parts learn a tool and a joint shift incrementally",
    thesis_ref="Fig. 6.17, section 6.3.2 (l. 2871-2876)",
    description=(
        "True body: dh8 (Eq. 6.1) with a tool (last link doubled to 400 mm) or with +10° on "
        "every joint. The decomposition (split 4 | 4) starts from the exact KBMs of the "
        "unmodified arm's partial kinematics (independent learning with kbm-llms, 162 samples "
        "per part; 'the models perfectly represent the kinematics before the deformation') and "
        "learns a stream of noise-free samples uniform in Θ_intra(45°) from the deformed arm "
        "one by one (Alg. 16, ν = 0.5), each KBM by the δ-rule at rate 1, no mini-batches. "
        "Mean position error on 500 test configurations of the deformed arm; bars: std over "
        "the test points; the row at 0 samples is the start."),
    data="protocols.decomposition.data:pose_stream",
    schedule="online",
    targets="poses",
    validate="protocols.decomposition.data:check_params",
    learners=(KBM,),
    fixed={"robot": "dh8", "start_robot": "dh8", "delta_deg": 45.0, "split": 4,
           "network": "decomposition", "n_total": 2000, "n_checkpoints": 20, "n_test": 500,
           "splits": ("intra",)},
    scales={
        "full": Scale({}, repetitions=5, variants=VARIANTS),
        "quick": Scale({}, repetitions=2, fixed={"n_total": 1000}, variants=VARIANTS),
        "smoke": Scale({}, repetitions=1, fixed={"n_total": 200, "n_test": 100,
                                                 "n_checkpoints": 6}, variants=VARIANTS),
    },
    claims=(
        Claim("tool-learned", "the incremental learning of the KBM can equally be applied in a "
              "decomposition for both scenarios of tool use", "tool: the start's mean error is "
              "above 50 mm and the mean error at the end of the stream below 10 mm",
              start_and_end("tool", 10.0), threshold_source="chosen-after-probe"),
        Claim("shift-learned", "and shift in the joint angles", "shift: the start's mean error "
              "is above 50 mm and the mean error at the end of the stream below 10 mm",
              start_and_end("shift", 10.0), threshold_source="chosen-after-probe"),
        Claim("fewer-samples-than-psom", "Learning KBM models significantly requires less "
              "training samples compared to the incremental PSOM learning", "tool: within the "
              "first 500 samples the mean error falls below 10 mm (the PSOM decomposition of "
              "Fig. 6.15a, on the shorter dh5, never gets below its lattice's own error of "
              "about 26 mm)", claims.level("intra", where={"deformation": "tool",
                                                           "n_train": ("<=", 500)},
                                           agg="min", below=10.0),
              threshold_source="chosen-after-probe",
              note="The thesis compares with Figs. 6.15/6.16 on the shorter dh5; a criterion "
                   "on this run alone needs a level: 10 mm, which the audit of issue 23 found "
                   "set after a probe of the stream. For "
                   "comparison, the PSOM decomposition of Fig. 6.15a stays above its "
                   "lattice's own error (about 22 mm on dh5) however long it learns, while the "
                   "KBM parts keep falling (end of the stream in the tool-learned claim)."),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
)
