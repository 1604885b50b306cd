"""Fig. 4.4: one δ-rule update after the last link doubles (thesis l. 1922-1932)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import adaptation

LEARNER = "kbm-delta:init=robot:dh2,learning_rate=1.0"
SCALE = Scale({"n_total": [1]})


def figure(table, protocol, artifacts):
    return adaptation(artifacts["adaptation"], artifacts["trace_pred"],
                      title="Fig. 4.4: the exact model of dh2 learns one sample of the arm with "
                            "its last link doubled (ν̃ = 1); blue wire: the new workspace")


PROTOCOL = Protocol(
    id="fig-4.4",
    title="One-sample adaptation after the last link doubles",
    thesis_ref="Fig. 4.4, section 4.3 (l. 1922-1932)",
    description=("The model: the exact KBM of dh2 (α = 45°, batch-learned). The arm changes: its "
                 "last link (200 mm) doubles (dh2 with a 200 mm tool). One noise-free sample at "
                 "θ = (30°, 40°) is learned by one δ-rule step with ν̃ = 1 (Eq. 4.9). Tests: "
                 "'sample' (that configuration), 'grid' (the new arm, 30 × 30 over ±150°), mm, "
                 "before (0 samples) and after (1). Measured: change_at_sample_mm (how far the "
                 "prediction moved at the sample), change_far_pct (mean move over the grid "
                 "points more than 90° (max-norm) from the sample, % of the move at the sample). "
                 "Recording (timeline `samples`, 0 and 1): adaptation/model, "
                 "adaptation/new_workspace, adaptation/old_workspace, adaptation/sample (static), "
                 "world/control_net/<learner>/{vertices,polygons}, world/test/{sample,grid}/..."),
    data="protocols.illustrations.data:one_sample",
    schedule="online",
    learners=(LEARNER,),
    fixed={"robot": "dh2", "tool_mm": 200.0, "start_robot": "dh2", "sample_deg": (30.0, 40.0),
           "grid_deg": 150.0, "n_grid": 30, "far_deg": 90.0, "checkpoints": "every",
           "delta_deg": 45.0, "splits": ("sample", "grid")},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("reproduces-sample", "the manifolds directly interpolates the new data point",
              "after the update the error at the sample is below 1e-6 mm (it was the change of "
              "the arm before)", claims.all_of(
                  claims.level("sample", stat="max", where={"n_train": 1}, below=1e-6),
                  claims.level("sample", stat="max", where={"n_train": 0}, above=1.0))),
        Claim("local-impact", "does not influence the rest of the representation significantly, "
              "especially at the far end of the configuration space", "far from the sample "
              "(> 90°) the model moves on average by less than 10 % of its move at the sample",
              claims.level("grid", stat="change_far_pct", where={"n_train": 1}, below=10.0),
              note="Measured: about 64 %. The update moves every vertex along the sample's basis "
                   "row, and with the α-form (α = 45°) far configurations keep sizeable weights "
                   "on the same vertices (τ grows towards ±150°): the figure's after-panel "
                   "shows the whole surface moving."),
    ),
    figure=figure,
    figure_artifacts=("adaptation", "trace_pred"),
    drawers=("protocols.illustrations.scene:draw_adaptation",),
)
