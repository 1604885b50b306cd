"""Table 7.2: PLS-1 trained on each trial of the ARMAR-IIIb, evaluated on every trial (thesis
l. 2980-3018)."""
from suite import claims
from suite.protocol import Claim

from .figures import matrix_bars
from .tables import TableProtocol, matrix_scales, table_summary
from .thesis import FK, LABELS, PLS, PLS_PER_COORDINATE

SPLITS = ("T1", "T2", "T3")
VARIANT = "variant: e_max per coordinate"
NOTE = ("Table 7.1's statistics are 'calculated for each coordinate individually as these "
        "statistics help to set the hyper parameter of the PLS-1 algorithm' (l. 2963), without "
        "saying how: the primary takes the largest of the three coordinates' mean errors as one "
        "e_max for all outputs, this reading gives each output its own coordinate's mean (as "
        "Fig. 6.7b's variant)")


def figure(table, protocol, artifacts):
    return matrix_bars(table, [PLS, PLS_PER_COORDINATE], labels=LABELS,
                       thesis={PLS: "7.2", PLS_PER_COORDINATE: "7.2"}, fk=FK,
                       title="Table 7.2: PLS-1 on the ARMAR-IIIb (bars: measured mean error; "
                             "ticks: thesis)")


def _claims(learner, reading, note):
    """The claims of the table for one reading of e_max (one learner)."""
    def own(k):
        return {"split": f"T{k}", "where": {"learner": learner, "train_trial": k}}

    def other(k, j):
        return {"split": f"T{j}", "where": {"learner": learner, "train_trial": k}}

    return (
        Claim("t1-even-4-5cm", "When learning from T_L^1, the errors over the evaluation sets are "
              "approximately equal with an acceptable mean precision of 4-5 cm",
              "trained on T_L^1: mean errors on the three test sets within a factor 1.5 of each "
              "other, each below 60 mm",
              claims.all_of(claims.spread(1.5, None, over="split", per="train_trial",
                                          where={"learner": learner, "train_trial": 1}),
                            claims.level(None, where={"learner": learner, "train_trial": 1},
                                         agg="max", below=60.0)), scope="run",
              reading=reading, note=note),
        Claim("t2-weak-on-t1", "The second data set is weaker. The errors over the first trial "
              "are significantly higher.", "trained on T_L^2: mean error on trial 1 more than "
              "twice that on T_E^2", claims.cell_ratio(other(2, 1), own(2), test="above",
                                                      factor=2.0), scope="run",
              reading=reading, note=note),
        Claim("t2-good-on-t3", "the greater similarity of the third set is observable and "
              "manifests in low errors over this data set", "trained on T_L^2: mean error on "
              "trial 3 below half of that on trial 1",
              claims.cell_ratio(other(2, 3), other(2, 1), factor=0.5), scope="run",
              reading=reading, note=note),
        Claim("t3-least-representative", "The least representative data set was recorded in "
              "the third trial T_L^3. The error over the evaluation data of the same trial T_E^3 "
              "is larger compared to previous results and the prediction is inaccurate "
              "especially over the first data set.", "T_L^3's own-trial error above T_L^1's and "
              "T_L^2's own-trial errors, and its error on trial 1 the largest of the table",
              claims.all_of(claims.cell_ratio(own(3), own(1), test="above"),
                            claims.cell_ratio(own(3), own(2), test="above"),
                            claims.cell_ratio(other(3, 1), {"where": {"learner": learner}},
                                              agg="max", stat="mean", test="above",
                                              factor=0.999)), scope="run",
              reading=reading, note=note),
        Claim("not-worse-than-fk", "even under unfortunate conditions, the prediction error is "
              "not significantly worse than the prediction of the inbuilt kinematic model",
              "largest mean error of the nine cells below 1.1 x the inbuilt FK's mean error "
              "(over all trials)", claims.cell_ratio({"where": {"learner": learner}},
                                                     {"where": {"learner": FK}}, agg="max",
                                                     factor=1.1), scope="run",
              reading=reading, note=note),
        Claim("t1-at-least-4cm", "When learning from T_L^1, the errors over the evaluation "
              "sets are approximately equal with an acceptable mean precision of 4-5 cm",
              "trained on T_L^1: the smallest mean error of the three test sets at least 40 mm "
              "(the thesis's 4-5 cm as a lower bound; the upper is t1-even-4-5cm's)",
              claims.level(None, where={"learner": learner, "train_trial": 1}, agg="min",
                           stat="mean", above=40.0), scope="run", reading=reading, note=note,
              threshold_source="thesis"),
    )


PROTOCOL = TableProtocol(
    id="table-7.2",
    title="ARMAR-IIIb: PLS-1 trained on one trial, evaluated on all three",
    thesis_ref="Table 7.2, section 7.1.4 (l. 2980-3018)",
    description=("KBM by PLS-1 (Alg. 6/7) learning the hand position (stereo vision) from the "
                 "seven joint angles of the first 5,000 samples of trial k (T_L^k), evaluated "
                 "against the ground truth on T_E^k and on the whole of the other trials; e_max "
                 "= the mean per-coordinate |vision - ground truth| of the training data (the "
                 "statistic of Table 7.1 the thesis says sets it): the largest of the three "
                 "coordinates' means for every output (primary), and, as the variant reading, "
                 "each coordinate's own mean for its output. The inbuilt FK's errors as a "
                 "reference column."),
    own_title='{arm}: PLS-1 trained on each trial, evaluated on every trial',
    own_description=('KBM by PLS-1 learning the hand position (vision) from the joint angles of '
                     'the first n_learn samples of trial k (T_L^k), evaluated against the ground '
                     'truth on the rest of trial k (T_E^k) and on the whole of every other trial;'
                     " trials {trials}. e_max as in the thesis's Table 7.2: the largest "
                     'per-coordinate mean |vision - ground truth| of the training data (primary) '
                     "or each coordinate's own (variant). The nominal FK's errors as a reference "
                     'column.'),
    data="protocols.armar.data:trials",
    learners=(PLS, PLS_PER_COORDINATE),
    fixed={"robot": "armar3_left_arm", "surrogate": "physics", "splits": SPLITS},
    scales=matrix_scales(PLS, PLS_PER_COORDINATE, fk=True),
    claims=(*_claims(PLS, "primary", ""), *_claims(PLS_PER_COORDINATE, VARIANT, NOTE)),
    figure=figure,
    summary=table_summary((PLS, "7.2", {"fk": FK}), (PLS_PER_COORDINATE, "7.2", {"fk": FK})),
    drawers=("protocols.armar.scene:draw",),
)
