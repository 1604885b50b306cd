"""Fig. 6.16: a shift of 10° in every joint absorbed by the decomposition with both networks
learning, against one network (thesis l. 2867-2869)."""
from suite import claims
from suite.protocol import Claim, Protocol

from .fig_6_15a import (BOTH, FIRST, FIXED, SECOND, SHIFT, SINGLE, after_start,
                                 description, figure, scales, variant)

PROTOCOL = Protocol(
    id="fig-6.16",
    title="Joint shift: the decomposition with both networks learning absorbs it faster than one "
          "network; one part alone cannot",
    thesis_ref="Fig. 6.16, section 6.3.2 (l. 2867-2869)",
    description=description("with a constant offset of +10° on every joint (incremental "
                            "encoders initialized wrongly, robots.with_joint_offsets)",
                            "Both networks learn (ν = 0.5) against one 5-D network; only n_1 "
                            "and only n_2 adapting are run too, to test that the shift needs "
                            "both."),
    data="protocols.decomposition.data:pose_stream",
    schedule="online",
    targets="poses",
    validate="protocols.decomposition.data:check_params",
    learners=(SINGLE, BOTH, FIRST, SECOND),
    fixed={**FIXED, **SHIFT},
    scales=scales(variant(SINGLE), variant(BOTH), variant(FIRST), variant(SECOND)),
    claims=(
        Claim("faster-than-single", "the decomposition absorbs the error much more quickly than "
              "a single network", "at every checkpoint after the start the decomposition's "
              "(both learning) mean error is below the single network's",
              claims.compare(BOTH, SINGLE, where=after_start), scope="run"),
        Claim("needs-both", "As this deformation affects the complete kinematics, both networks "
              "have to be trained simultaneously", "at the end of the stream the mean error "
              "with both learning is below that with only n_1 and with only n_2 learning",
              claims.all_of(claims.compare(BOTH, FIRST, by=(), reduce="last"),
                            claims.compare(BOTH, SECOND, by=(), reduce="last")), scope="run"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
)
