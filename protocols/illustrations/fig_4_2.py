"""Fig. 4.2: the δ-rule learns a torus from samples uniform over the whole configuration space
(thesis l. 1877-1887)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import torus_sequence

LEARNER = "kbm-delta:form=spline,learning_rate=0.5"
FRAMES = (3, 10, 30, 100, 300, 1000, 3000)
SCALE = Scale({"n_total": [3000]})


def figure(table, protocol, artifacts):
    return torus_sequence(artifacts["torus"], artifacts["trace_pred"],
                          title="Fig. 4.2: δ-rule (ν̃ = 0.5, spline form, zero start) on dh2 "
                                "from samples uniform over [-180°, 180°]²")


PROTOCOL = Protocol(
    id="fig-4.2",
    title="The δ-rule learns a torus from uniform samples",
    thesis_ref="Fig. 4.2, section 4.3 (l. 1877-1887)",
    description=("dh2 (the torus). A stream of 3,000 noise-free samples uniform over the whole "
                 "configuration space [-180°, 180°]² ('unlike in the previous experiments'), "
                 "learned one by one by the δ-rule (Eq. 4.9, ν̃ = 0.5) from the zero net, in the "
                 "spline form (the α-form's τ grows without bound at ±180°); test 'grid': "
                 "30 × 30 over the whole space (mm), at log-spaced sample counts (0: the zero "
                 "net). The surface is drawn after 0, 3, 10, 30, 100, 300, 1,000 and 3,000 "
                 "samples. Recording (timeline `samples`): torus/truth (static), torus/learned, "
                 "world/control_net/<learner>/{vertices,polygons}, curves/grid/<learner>/{mean,"
                 "median}, world/test/grid/..., world/train/..."),
    data="protocols.illustrations.data:torus_stream",
    schedule="online",
    learners=(LEARNER,),
    fixed={"robot": "dh2", "delta_deg": 180.0, "n_grid": 30, "n_checkpoints": 15,
           "frames_at": FRAMES, "splits": ("grid",)},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("learns-torus", "the learning the surface of a torus with the δ-rule", "after all "
              "samples the mean grid error is below 1 % of the torus's extent",
              claims.level("grid", relative=True, below=1.0, where={"n_train": "max"})),
    ),
    figure=figure,
    figure_artifacts=("torus", "trace_pred"),
    drawers=("protocols.illustrations.scene:draw_torus",),
)
