"""Fig. 3.8: the quartic curve that a linear joint path traces on the torus (thesis
l. 1229, 1330)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import quartic_curve

LEARNER = "kbm-llms"
SCALE = Scale({"n_train": [18]})


def figure(table, protocol, artifacts):
    return quartic_curve(artifacts["quartic"], title="Fig. 3.8: θ = s(1, 1) on dh2's torus: a "
                         "rational quartic with a 5-vertex control polygon (s ∈ [-α, α] ↦ τ ∈ [0, 1])")


PROTOCOL = Protocol(
    id="fig-3.8",
    title="A linear joint path traces a quartic on the torus",
    thesis_ref="Fig. 3.8, section 3.2.1 (l. 1229, 1330)",
    description=("dh2 (the torus); an exact KBM (least squares, α = 45°, 18 noise-free samples of "
                 "Θ(90°)). Along the diagonal joint path θ = s (1, 1), s ∈ [-170°, 170°], τ1 = τ2, "
                 "so the tensor product becomes one rational curve of degree 4 whose control "
                 "polygon follows from the net (B_i B_j = C(2,i) C(2,j)/C(4,i+j) B_{i+j}); the "
                 "path with one joint moving, θ = s (1, 0), is a circle. Tests: 'path', 'axis' "
                 "(200 points each, mm). Measured: quartic_dev_mm (quartic vs true path), "
                 "planarity_path_mm / planarity_axis_mm (a conic is planar). Recording: "
                 "quartic/torus, quartic/path, quartic/curve, quartic/polygon/{edges,vertices}, "
                 "quartic/axis_path, world/control_net/kbm-llms/{vertices,polygons}, "
                 "world/test/{path,axis}/..."),
    data="protocols.illustrations.data:quartic_path",
    learners=(LEARNER,),
    fixed={"robot": "dh2", "delta_deg": 90.0, "n_train": 18, "n_path": 200, "path_deg": 170.0,
           "n_grid": 40, "splits": ("path", "axis")},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("quartic-exact", "In general, the TCP moves on a quartic curve", "the rational "
              "quartic of the 5-vertex polygon from the learned net deviates from the true path "
              "by less than 1e-6 mm everywhere on it",
              claims.level("path", stat="quartic_dev_mm", below=1e-6)),
        Claim("not-quadratic", "any linear movement [...] results only then in a quadratic "
              "movement [...] if and only if it is parallel to one of the unity vectors",
              "the diagonal path leaves every plane by more than 1 mm (a rational quadratic is "
              "planar), the one-joint path lies in a plane to 1e-6 mm",
              claims.all_of(claims.level("path", stat="planarity_path_mm", above=1.0),
                            claims.level("path", stat="planarity_axis_mm", below=1e-6))),
        Claim("model-exact", "only the tensor product form can describe this kind of manifold",
              "the tensor-product KBM's largest error along both paths below 1e-6 mm",
              claims.level(None, stat="max", below=1e-6)),
    ),
    figure=figure,
    figure_artifacts=("quartic",),
    drawers=("protocols.illustrations.scene:draw_quartic",),
)
