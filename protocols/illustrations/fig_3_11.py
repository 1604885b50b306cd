"""Fig. 3.11: the circle in the three rational segments of the Bézier-spline form (thesis
l. 1443-1460, Eq. 3.24-3.26)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import spline_circle

LEARNER = "kbm-llms:form=spline"
SCALE = Scale({"n_train": [9]})


def figure(table, protocol, artifacts):
    return spline_circle(artifacts["spline"], title="Fig. 3.11: the circle in three rational "
                         "segments (Eq. 3.24-3.26), learned from 9 angles")


PROTOCOL = Protocol(
    id="fig-3.11",
    title="The circle in three rational spline segments",
    thesis_ref="Fig. 3.11, section 3.2.1 (l. 1443-1460, Eq. 3.24-3.26)",
    description=("A circle of radius 200 mm, x = r (cos θ, sin θ, 0), learned by the spline-form "
                 "KBM (three segments of π/3 per joint, three independent control points c_i) "
                 "by least squares from 9 angles uniform on [-π, π); test 'circle': 2,001 angles "
                 "over [-π, π] and the segment joints ±π/3 (errors in mm). Measured: "
                 "triangle_side_spread (longest over shortest side of c_0 c_1 c_2, minus 1), "
                 "circumradius_ratio (circumradius / r). Recording: circle/segment_<k> "
                 "(k = 0..2), circle/control_points, circle/segment_ends, circle/polygons, "
                 "world/test/circle/{truth, kbm-llms_form_spline/{pred,error}}, "
                 "world/train/..."),
    data="protocols.illustrations.data:spline_circle",
    learners=(LEARNER,),
    fixed={"radius_mm": 200.0, "n_train": 9, "n_test": 2001, "splits": ("circle",)},
    scales={"full": SCALE, "quick": SCALE, "smoke": SCALE},
    claims=(
        Claim("exact-on-circle", "three Bézier curves that all represent the same circle and "
              "whose convex hulls [...] cover the whole circle", "largest error over the whole "
              "circle, including ±π and the segment joints, below 1e-6 mm",
              claims.level("circle", stat="max", below=1e-6)),
        Claim("equilateral", "the three segments are congruent [...] this restricts the hyper "
              "parameters of the models to π/3", "c_0 c_1 c_2 is equilateral to 1e-9 and its "
              "circumradius is 2 r (the triangle whose sides touch the circle) to 1e-9",
              claims.all_of(claims.level("circle", stat="triangle_side_spread", below=1e-9),
                            claims.level("circle", stat="circumradius_ratio", above=2 - 1e-9,
                                         below=2 + 1e-9))),
    ),
    figure=figure,
    figure_artifacts=("spline",),
    drawers=("protocols.illustrations.scene:draw_spline",),
)
