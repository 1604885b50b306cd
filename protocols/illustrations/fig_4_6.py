"""Fig. 4.6: the isosceles triangles of a 3-DoF control net (thesis l. 1962-2011, Eq. 4.11,
4.12)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import isosceles

LEARNER = "kbm-llms"
SCALE = Scale({"chain_dof": [3]})


def figure(table, protocol, artifacts):
    return isosceles(artifacts["triangles"], title="Fig. 4.6: the triangles of the exact net of a "
                     "random 3-DoF chain; green: isosceles with base angle α, blue: the others")


PROTOCOL = Protocol(
    id="fig-4.6",
    title="Isosceles triangles of a 3-DoF net: 3^d − 2^d of them",
    thesis_ref="Fig. 4.6, section 4.4 (l. 1962-2011, Eq. 4.11-4.12)",
    description=("A serial chain of 3 hinges with random DH transformations (seed 0, as in "
                 "fig-3.9), learned exactly by least squares (α = 45°) from 54 noise-free "
                 "samples of Θ(45°); tests 'intra', 'extra' (mm). Every triangle of the net "
                 "(vertices with i_j = 0, 1, 2, the others fixed: d · 3^(d−1) = 27) is tested "
                 "for equal legs and base angle α (residues r_δ, r_α of section 4.4 below 1e-6). "
                 "Measured: n_triangles, n_isosceles, iso_expected_match (1 when the isosceles "
                 "ones are exactly those with no more proximal index 1), iso_residue_max, "
                 "asym_residue_min. Recording: triangles/isosceles, triangles/asymmetric, "
                 "triangles/vertices, world/control_net/kbm-llms/{vertices,polygons}, "
                 "world/test/<split>/..."),
    data="protocols.illustrations.data:isosceles",
    learners=(LEARNER,),
    fixed={"chain_seed": 0, "delta_deg": 45.0, "n_test": 300, "splits": ("intra", "extra")},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("count", "3^d − 2^d isosceles triangles (Eq. 4.12); [...] highlights the "
              "non-symmetry (eight triangles) in blue", "19 of the 27 triangles are isosceles "
              "(so 8 are not) and they are exactly the ones Eq. 4.11 predicts",
              claims.all_of(claims.level("intra", stat="n_isosceles", above=18.5, below=19.5),
                            claims.level("intra", stat="iso_expected_match", above=0.5))),
        Claim("exact-model", "Symmetry in an arbitrary kinematics", "the net is an exact model: "
              "largest error intra and extra below 1e-6 mm",
              claims.level(None, stat="max", below=1e-6)),
    ),
    figure=figure,
    figure_artifacts=("triangles",),
    drawers=("protocols.illustrations.scene:draw_triangles",),
)
