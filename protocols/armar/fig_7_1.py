"""Fig. 7.1: the mean errors of every experiment of chapter 7 in one diagram (thesis l. 2893):
each table's learner trained on each trial, evaluated on every trial, beside the thesis's."""
from suite import claims
from suite.protocol import Claim, Scale

from .figures import matrix_bars
from .tables import TableProtocol, matrix_variants
from .thesis import DELTA, DELTA_SHUFFLED, FK, LABELS, LWPR, PLS

LWPR_INIT = "LWPR from the inbuilt FK"  # the label of LWPR's rows with lwpr_init (Table 7.6)
INIT_EVERY = 2
SPLITS = ("T1", "T2", "T3")
SERIES = [PLS, LWPR, DELTA, DELTA_SHUFFLED, LWPR_INIT]


def figure(table, protocol, artifacts):
    t = table.copy()
    if "lwpr_init" in t:
        t.loc[t["lwpr_init"] == "fk-all", "learner"] = LWPR_INIT
    return matrix_bars(t, SERIES, labels={**LABELS, PLS: "PLS-1 (Table 7.2)",
                                          LWPR: "LWPR (Table 7.3)",
                                          DELTA: "δ-rule, recorded order (Table 7.4)",
                                          DELTA_SHUFFLED: "δ-rule, shuffled (Table 7.5)",
                                          LWPR_INIT: "LWPR from the FK (Table 7.6)"},
                       thesis={PLS: "7.2", LWPR: "7.3", DELTA: "7.4", DELTA_SHUFFLED: "7.5",
                               LWPR_INIT: "7.6"}, fk=FK,
                       title="Fig. 7.1: mean errors of the experiments on the (simulated) "
                             "ARMAR-IIIb; ticks: thesis; dashed: inbuilt FK")


PROTOCOL = TableProtocol(
    id="fig-7.1",
    title="ARMAR-IIIb: summary of every table's mean errors",
    thesis_ref="Fig. 7.1, chapter 7 (l. 2893, 3133-3140)",
    description=("Every learner of Tables 7.2-7.6 (PLS-1, LWPR, the δ-rule from the inbuilt FK "
                 "in recorded and in shuffled order, LWPR from the inbuilt FK) trained on each "
                 "trial and evaluated on every trial, as in those tables, and the inbuilt FK; "
                 "the figure shows the mean errors beside the thesis's."),
    own_title="{arm}: every table's mean errors",
    own_description=('Every learner of Tables 7.2-7.6 trained on each trial and evaluated on '
                     'every trial, as in those tables, and the nominal FK; trials {trials}.'),
    data="protocols.armar.data:trials",
    learners=(PLS,),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": SPLITS, "lwpr_init_every": INIT_EVERY},
    scales={
        "full": Scale({}, variants=matrix_variants(PLS, LWPR, DELTA, DELTA_SHUFFLED, fk=True)
                      + matrix_variants(LWPR, lwpr_init="fk-all")),
        "quick": Scale({}, variants=matrix_variants(PLS, LWPR, DELTA, DELTA_SHUFFLED, fk=True)
                       + matrix_variants(LWPR, lwpr_init="fk-all"),
                       fixed={"max_eval": 5000, "lwpr_init_every": 8}),
        "smoke": Scale({}, variants=matrix_variants(PLS, LWPR, DELTA, DELTA_SHUFFLED, fk=True)
                       + matrix_variants(LWPR, lwpr_init="fk-all"),
                       fixed={"n_learn": 400, "max_eval": 500, "lwpr_init_every": 64}),
    },
    claims=(
        Claim("initialized-delta-best", "The initialized incremental learning, however, is more "
              "efficient and leads to better results.", "the shuffled δ-rule from the inbuilt "
              "FK has the lowest mean error over the nine cells of all learners",
              claims.all_of(*(claims.cell_ratio({"where": {"learner": DELTA_SHUFFLED}},
                                                {"where": {"learner": other}})
                              for other in (PLS, DELTA))), scope="run"),
        Claim("kbm-beats-lwpr", "They both clearly outperform learning with LWPR under the "
              "evaluated conditions.", "PLS-1 and the shuffled δ-rule: mean error over the nine "
              "cells below LWPR's (answered queries, without initialization)",
              claims.all_of(*(claims.cell_ratio({"where": {"learner": mine}},
                                                {"where": {"learner": LWPR, "lwpr_init": ("!=", "fk-all")}})
                              for mine in (PLS, DELTA_SHUFFLED))), scope="run"),
    ),
    figure=figure,
    drawers=("protocols.armar.scene:draw",),
)
