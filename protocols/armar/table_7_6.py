"""Table 7.6: LWPR initialized with data of the inbuilt FK at the configurations of all trials,
then trained as in Table 7.3 (thesis l. 3066-3080)."""
from suite import claims
from suite.protocol import Claim

from .figures import matrix_bars
from .tables import TableProtocol, counts_near_thesis, matrix_scales, table_summary
from .thesis import FK, LABELS, LWPR, THESIS

SPLITS = ("train", "T1", "T2", "T3")
EVAL = ("T1", "T2", "T3")
INIT_EVERY = 2


def figure(table, protocol, artifacts):
    return matrix_bars(table, [LWPR], labels={LWPR: "LWPR from the inbuilt FK"},
                       thesis={LWPR: "7.6"}, fk=FK,
                       title="Table 7.6: LWPR initialized with FK data, then trained as in "
                             "Table 7.3; ticks: thesis")


PROTOCOL = TableProtocol(
    id="table-7.6",
    title="ARMAR-IIIb: LWPR initialized with the inbuilt FK, then trained as Table 7.3",
    thesis_ref="Table 7.6, section 7.2 (l. 3066-3080)",
    description=("LWPR (as Table 7.3) first learns the inbuilt FK's predictions at the joint "
                 f"configurations of all trials (every {INIT_EVERY}nd sample of the three "
                 "trials, one shuffled pass), then the vision of T_L^k in three shuffled passes; "
                 "evaluated on T_L^k itself ('train') and as Table 7.2. Errors over answered "
                 "queries; columns n_rfs, miss_pct_<split>."),
    own_title='{arm}: LWPR initialized with the nominal FK, then trained as Table 7.3',
    own_description=("LWPR first learns the nominal FK's predictions at the joint configurations "
                     "of all trials, then the vision of T_L^k in shuffled passes, as the thesis's"
                     " Table 7.6; evaluated on T_L^k itself ('train') and as Table 7.2; trials "
                     '{trials}. Errors over answered queries; columns n_rfs, miss_pct_<split>.'),
    data="protocols.armar.data:trials",
    learners=(LWPR,),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": SPLITS, "lwpr_init": "fk-all",
           "lwpr_init_every": INIT_EVERY},
    scales=matrix_scales(LWPR, fk=True, quick={"lwpr_init_every": 8},
                         smoke={"lwpr_init_every": 64}),
    claims=(
        Claim("misses-below-1pct", "Now the miss rate over the evaluation data is below 1%.",
              "misses below 1 % on every evaluation set and on the training data, for every "
              "training set", claims.all_of(*(
                  claims.level(s, stat=f"miss_pct_{s}", where={"learner": LWPR}, agg="max",
                               below=1.0) for s in SPLITS)), scope="run"),
        Claim("train-better-than-eval", "The prediction errors over the training data is of "
              "comparable quality as the prediction errors of the learned KBM models over the "
              "evaluation data of the same trial. [...] The quality of the prediction of the "
              "learned LWPR model over the evaluation data is worse.", "mean error on the "
              "training data below the mean error on the evaluation sets",
              claims.cell_ratio({"split": "train", "where": {"learner": LWPR}},
                                {"split": EVAL, "where": {"learner": LWPR}}), scope="run"),
        Claim("eval-near-fk", "each time the model could not make a prediction without the "
              "initialization, it now predicts a position close to the prediction of the inbuilt "
              "forward kinematics. For that reason, the errors are closer to the values in the "
              "lower row of Table 7.1.", "mean error on the evaluation sets at least half the "
              "inbuilt FK's there", claims.cell_ratio({"split": EVAL, "where": {"learner": LWPR}},
                                                     {"split": EVAL, "where": {"learner": FK}},
                                                     test="above", factor=0.5), scope="run"),
        Claim("rfs-like-thesis", "Table 7.6, row '# RFs': 2,306, 2,239 and 2,143 receptive "
              "fields trained on T_L^1, T_L^2, T_L^3", "LWPR's receptive fields per output "
              "within a factor 2 of the thesis's, for every training trial",
              counts_near_thesis(LWPR, THESIS["7.6"]["rfs"]), scope="run",
              threshold_source="chosen-before-running"),
    ),
    figure=figure,
    summary=table_summary((LWPR, "7.6", {"misses": True, "fk": FK,
                                         "splits": SPLITS})),
    drawers=("protocols.armar.scene:draw",),
)
