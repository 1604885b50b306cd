"""Fig. 3.9: KBM control nets of random kinematics with 2, 3 and 5 DoF (thesis l. 1254,
1360)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import control_nets

LEARNER = "kbm-llms"
SCALE = Scale({"chain_dof": [2, 3, 5]})


def figure(table, protocol, artifacts):
    return control_nets(artifacts["nets_all"], title="Fig. 3.9: control nets of exact KBMs of "
                        "chains with random DH transformations (colours: the joints' polygons)")


PROTOCOL = Protocol(
    id="fig-3.9",
    title="Control nets of exact KBMs for 2, 3 and 5 DoF",
    thesis_ref="Fig. 3.9, section 3.2.1 (l. 1254, 1360)",
    description=("Serial chains of 2, 3 and 5 hinges with random DH transformations (a ∈ [80, "
                 "250] mm, d ∈ [0, 150] mm, twist uniform; seed 0), each learned exactly by "
                 "least squares (α = 45°) from 2 · 3^d noise-free samples of Θ(45°); tests "
                 "'intra', 'extra' (Eq. 6.2, 6.5; 300 each, mm). Measured: n_vertices, "
                 "vertices_ratio = n_vertices / 3^d, iso_fraction (Eq. 4.11's isosceles "
                 "triangles that are so to 1e-6), net_vs_figure_mm (this cell's net against the "
                 "figure's). The figure draws (a) the 2-DoF net with labels and its manifold, "
                 "(b) 3 DoF, (c) 5 DoF as its point cloud with net edges. Recording: "
                 "nets/dof_<d>/{vertices,polygons}, nets/dof_2/manifold, nets/dof_<d>/robot/..., "
                 "world/control_net/kbm-llms/chain_dof_<d>/{vertices,polygons}, "
                 "world/test/<split>/..."),
    data="protocols.illustrations.data:control_nets",
    learners=(LEARNER,),
    fixed={"chain_seed": 0, "chain_dofs": (2, 3, 5), "delta_deg": 45.0, "n_test": 300,
           "n_grid": 30, "splits": ("intra", "extra")},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("vertex-count", "Eq. 3.19: the index set of the control vertices has 3^d entries",
              "every net has exactly 3^d vertices (vertices_ratio = 1 for d = 2, 3, 5)",
              claims.all_of(claims.level("intra", stat="vertices_ratio", agg="min", above=0.999999),
                            claims.level("intra", stat="vertices_ratio", agg="max", below=1.000001))),
        Claim("exact-model", "Control nets of KBM models for kinematics", "largest error of every "
              "net, intra and extra, below 1e-6 mm", claims.level(None, stat="max", below=1e-6)),
        Claim("regular-structure", "the symmetric and regular structure of a well-formed control "
              "net (l. 1962)", "all 3^d - 2^d triangles of Eq. 4.11 isosceles with base angle α "
              "(residues below 1e-6) in every net",
              claims.level("intra", stat="iso_fraction", agg="min", above=0.999999)),
    ),
    figure=figure,
    figure_artifacts=("nets_all",),
    drawers=("protocols.illustrations.scene:draw_nets",),
)
