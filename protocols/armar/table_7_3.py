"""Table 7.3: LWPR trained on each trial of the ARMAR-IIIb, evaluated on every trial, with its
receptive fields and misses (thesis l. 3018-3027)."""
from suite import claims
from suite.protocol import Claim

from .figures import matrix_bars
from .tables import TableProtocol, counts_near_thesis, matrix_scales, table_summary
from .thesis import LABELS, LWPR, PLS, THESIS

SPLITS = ("T1", "T2", "T3")


def figure(table, protocol, artifacts):
    return matrix_bars(table, [LWPR, PLS], labels=LABELS, thesis={LWPR: "7.3", PLS: "7.2"},
                       title="Table 7.3: LWPR (errors of the answered queries) and PLS-1 on the "
                             "ARMAR-IIIb; ticks: thesis")


def misses(split, k, **kw):
    return claims.level(split, stat=f"miss_pct_{split}", where={"learner": LWPR, "train_trial": k},
                        agg="max", **kw)


PROTOCOL = TableProtocol(
    id="table-7.3",
    title="ARMAR-IIIb: LWPR trained on one trial, evaluated on all three; misses",
    thesis_ref="Table 7.3, section 7.1.4 (l. 3018-3027)",
    description=("LWPR (the reference library's rules; hyper-parameters as its documentation "
                 "suggests: inputs and outputs normalized by their variation in the training "
                 "data, everything else at the library's defaults) learning the hand position "
                 "(vision) from T_L^k, evaluated against the ground truth as Table 7.2. A "
                 "'miss' is a query that no trustworthy receptive field answers; errors are "
                 "over the answered queries, as in the thesis. PLS-1 of Table 7.2 runs beside "
                 "it for the comparison. Column n_rfs: receptive fields per output; "
                 "miss_pct_<split>: misses in %."),
    own_title='{arm}: LWPR trained on each trial, evaluated on every trial; misses',
    own_description=("LWPR (the reference library's rules, inputs and outputs normalized by their"
                     ' variation in the training data) learning the hand position (vision) from '
                     'T_L^k, evaluated against the ground truth as Table 7.2; trials {trials}. A '
                     "'miss' is a query no trustworthy receptive field answers; errors are over "
                     'the answered queries. PLS-1 runs beside it. Column n_rfs: receptive fields '
                     'per output; miss_pct_<split>: misses in %.'),
    data="protocols.armar.data:trials",
    learners=(LWPR,),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": SPLITS},
    scales=matrix_scales(LWPR, PLS),
    claims=(
        Claim("misses-within-trial", "independently of the training set T_L^i, the number of "
              "misses over the evaluation set of the same trial T_E^i is very high with about "
              "20-25%", "misses on T_E^k between 15 % and 35 % for every k",
              claims.all_of(*(misses(f"T{k}", k, above=15.0, below=35.0) for k in (1, 2, 3))),
              scope="run"),
        Claim("misses-on-t1", "When learning with the data of the second and third trial, it is "
              "nearly impossible to make any predictions for the joint configurations of the "
              "first trial (a miss rate up to 78%)", "trained on T_L^2 and on T_L^3: misses on "
              "trial 1 above 50 %", claims.all_of(misses("T1", 2, above=50.0),
                                                  misses("T1", 3, above=50.0)), scope="run"),
        Claim("rfs-like-thesis", "Table 7.3, row '# RFs': 329, 138 and 44 receptive fields "
              "trained on T_L^1, T_L^2, T_L^3", "LWPR's receptive fields per output within a "
              "factor 2 of the thesis's, for every training trial",
              counts_near_thesis(LWPR, THESIS["7.3"]["rfs"]), scope="run",
              threshold_source="chosen-before-running"),
        Claim("worse-than-pls", "Even when a prediction is possible, the errors are "
              "significantly higher compared to the results of learning with the KBM.",
              "mean error over the nine cells (answered queries) above PLS-1's",
              claims.cell_ratio({"where": {"learner": LWPR}}, {"where": {"learner": PLS}},
                                test="above"), scope="run"),
    ),
    figure=figure,
    summary=table_summary((LWPR, "7.3", {"misses": True}), (PLS, "7.2", {})),
    drawers=("protocols.armar.scene:draw",),
)
