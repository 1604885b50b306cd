"""Fig. 6.15b: only one network of the decomposition adapts to the tool (thesis l. 2858-2865)."""
from suite import claims
from suite.protocol import Claim, Protocol

from .fig_6_15a import (BOTH, FIRST, FIXED, SECOND, TOOL, description, figure, scales,
                                 variant)

early = {"n_train": ("between", 1, 300)}

PROTOCOL = Protocol(
    id="fig-6.15b",
    title="Tool use: adapting only the proximal network cannot compensate, only the lateral one "
          "is fastest",
    thesis_ref="Fig. 6.15b, section 6.3.2 (l. 2858-2865)",
    description=description("holding a tool: the last link doubled to 400 mm "
                            "(robots.with_tool(dh5, 0.2))",
                            "Only n_1 (the proximal joints 1-2) adapts, only n_2 (joints 3-5), "
                            "or both (ν = 0.5) for reference; a single learning part absorbs the "
                            "whole residue."),
    data="protocols.decomposition.data:pose_stream",
    schedule="online",
    targets="poses",
    validate="protocols.decomposition.data:check_params",
    learners=(BOTH, FIRST, SECOND),
    fixed={**FIXED, **TOOL},
    scales=scales(variant(BOTH), variant(FIRST), variant(SECOND)),
    claims=(
        Claim("proximal-cannot", "when adapting the network that depends on the proximal joints, "
              "it is expected that the deformation cannot be compensated at all", "only n_1 "
              "adapting: the mean error at the end of the stream is above half of its start",
              claims.only(FIRST, claims.negate(claims.drops_by(10**9, 0.5, "intra"))),
              scope="run"),
        Claim("lateral-faster", "the adaptation should be much faster when adapting the "
              "remaining network only", "at every checkpoint up to 300 samples the mean error "
              "with only n_2 adapting is below that with both adapting",
              claims.compare(SECOND, BOTH, where=early), scope="run"),
        Claim("lateral-compensates", "(Eq. 5.22: a tool is absorbed by n_2 alone)", "only n_2 "
              "adapting: the mean error at the end is below a quarter of its start",
              claims.only(SECOND, claims.drops_by(10**9, 0.25, "intra")), scope="run"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
)
