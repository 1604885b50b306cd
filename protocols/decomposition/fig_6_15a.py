"""Fig. 6.15a: a decomposition of two PSOMs adapts to a tool by the δ-rule, both networks
learning (ratio 0.5), against one network (thesis l. 2841-2858)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import online_curves

# The thesis gives the learn ratio (0.5) but no δ-rule rate, stream length or repetitions: the
# PSOMs' δ-rule rate is 0.5 for every network, 3 nodes per joint (the quadratic PSOM), 3,000
# samples, 5 repetitions.
RATE = 0.5
SINGLE = f"psom:learning_rate={RATE}"
BOTH = f"decomposition:inner=psom:learning_rate={RATE},nu=0.5,init=robot:dh5"
FIRST = BOTH + ",adapt=first"
SECOND = BOTH + ",adapt=second"
LABELS = {SINGLE: "single network (5-D PSOM)", BOTH: "decomposition, both adapt (ν = 0.5)",
          FIRST: "decomposition, only n_1 (proximal) adapts",
          SECOND: "decomposition, only n_2 (lateral) adapts"}

FIXED = {"robot": "dh5", "start_robot": "dh5", "delta_deg": 45.0, "split": 2,
         "n_total": 3000, "n_checkpoints": 20, "n_test": 500, "splits": ("intra",)}
TOOL = {"tool_mm": 200.0}
SHIFT = {"joint_offsets_deg": 10.0}  # on every joint


def description(deformation: str, learners: str) -> str:
    return (f"True body: dh5 (Eq. 6.1) {deformation}; the learners start from the unmodified "
            "arm: PSOMs with 3 nodes per joint over [-45°, 45°] whose weights are the arm's "
            "observations on that lattice (the decomposition, split 2 | 3, learned "
            "independently, Alg. 14/15, by its init=robot:dh5). Then a stream of noise-free "
            "samples uniform in Θ_intra(45°) from the deformed arm, learned one by one by the "
            f"δ-rule (rate {RATE}) — the decomposition concurrently (Alg. 16). {learners} Mean "
            "position error on 500 test configurations of the deformed arm in Θ_intra(45°) "
            "against the samples learned; the bars are the std of the error over the test "
            "points; the row at 0 samples is the start.")


def scales(*variants, n_total=3000):
    return {
        "full": Scale({}, repetitions=5, variants=variants),
        "quick": Scale({}, repetitions=2, fixed={"n_total": 1000}, variants=variants),
        "smoke": Scale({}, repetitions=1, fixed={"n_total": 150, "n_test": 100,
                                                 "n_checkpoints": 6}, variants=variants),
    }


def variant(learner):
    return {"learner": learner, "network": "single" if learner == SINGLE else "decomposition"}


def figure(table, protocol, artifacts):
    return online_curves(table, labels=LABELS, title=f"{protocol.thesis_ref.split(',')[0]}: "
                         f"{protocol.title}")


after_start = {"n_train": (">", 0)}

PROTOCOL = Protocol(
    id="fig-6.15a",
    title="Tool use: the decomposition's error and its spread drop faster than one network's",
    thesis_ref="Fig. 6.15a, section 6.3.2 (l. 2841-2858)",
    description=description("holding a tool: the last link doubled to 400 mm "
                            "(robots.with_tool(dh5, 0.2))",
                            "Both networks of the decomposition learn with the learn ratio "
                            "ν = 0.5 against one 5-D network."),
    data="protocols.decomposition.data:pose_stream",
    schedule="online",
    targets="poses",
    validate="protocols.decomposition.data:check_params",
    learners=(SINGLE, BOTH),
    fixed={**FIXED, **TOOL},
    scales=scales(variant(SINGLE), variant(BOTH)),
    claims=(
        Claim("error-drops-faster", "The prediction error of the decomposition drops much "
              "quicker", "at every checkpoint after the start the decomposition's mean error "
              "is below the single network's", claims.compare(BOTH, SINGLE, where=after_start),
              scope="run"),
        Claim("spread-drops-faster", "but also does the standard deviation (marked by the error "
              "bars)", "at every checkpoint after the start the std of the decomposition's error "
              "is below the single network's", claims.compare(BOTH, SINGLE, stat="std",
                                                             where=after_start), scope="run"),
        Claim("single-spread-stays", "which nearly does not decrease at all for the single "
              "network", "single network, over the whole stream: the std of the error never "
              "falls below half of its largest value at an earlier checkpoint",
              claims.only(SINGLE, claims.no_drop(0.5, "intra", "std")), scope="run",
              threshold_source="chosen-before-running"),
        Claim("single-spread-stays", "which nearly does not decrease at all for the single "
              "network", "single network: the std of the error at the end of the stream is "
              "above half of its start value",
              claims.only(SINGLE, claims.negate(claims.drops_by(10**9, 0.5, "intra", "std"))),
              scope="run", reading="variant: start against end only",
              threshold_source="chosen-before-running",
              note="the reading the first version checked; it misses a rise and a fall between "
                   "the start and the end"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
)
