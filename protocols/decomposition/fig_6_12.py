"""Fig. 6.12: the experiment of Fig. 6.11 with the axes swapped: samples needed for a precision
(thesis l. 2800-2812)."""
from suite import claims
from suite.protocol import Claim, Protocol

from .fig_6_11 import DECOMP, LABELS, LATTICE, SINGLE
from .figures import labelled_curves
from .thesis import IDENTITY, LEVELS, THESIS_TABLE


def figure(table, protocol, artifacts):
    return labelled_curves(table, labels=LABELS, swap=True, logx=True, logy=True,
                           title="Fig. 6.12: samples (log) needed for a precision, dh8, PSOM on "
                                 "a lattice (labels: neurons per dimension)")


PROTOCOL = Protocol(
    id="fig-6.12",
    title="Samples for a precision: the single network's curve is the decomposition's, doubled "
          "on the log axis",
    thesis_ref="Fig. 6.12, section 6.3.1 (l. 2800-2812)",
    **LATTICE,
    cells_of="fig-6.11",
    claims=(
        Claim("log-samples-doubled", "The curve for the single network approximately equals the "
              "curve of the decomposition scaled along the ordinate by the factor of two",
              "at each precision level of Table 6.1 inside both measured curves, "
              "ln(n_s) / ln(n_d / 2) lies in [1.5, 2.5] (n_s, n_d read off log-log)",
              claims.log_samples_ratio(SINGLE, DECOMP, LEVELS, parts=2, lo=1.5, hi=2.5),
              scope="run", by_identity=IDENTITY),
        Claim("curves-as-the-thesis", "(Fig. 6.12 plots the samples of Table 6.1)", "at every "
              "precision level of Table 6.1 inside the measured curves, the samples of the single "
              "network and of the decomposition within a factor 1.5 of the thesis's",
              claims.all_of(
                  claims.samples_against(SINGLE, {lv: ns for lv, (ns, _) in THESIS_TABLE.items()},
                                         1.5),
                  claims.samples_against(DECOMP, {lv: nd for lv, (_, nd) in THESIS_TABLE.items()},
                                         1.5)),
              scope="run", threshold_source="chosen-after-probe",
              note="the factor was set with the measured table in view (issue 23)"),
        Claim("decomposition-needs-fewer", "how many samples are required for learning to reach "
              "a given precision", "at every such level the decomposition needs fewer samples: "
              "ln(n_s) / ln(n_d / 2) > 1 means n_s > n_d / 2, and here n_d < n_s",
              claims.log_samples_ratio(SINGLE, DECOMP, LEVELS, parts=1, lo=1.0, hi=float("inf")),
              scope="run", by_identity=IDENTITY + "; and 2·k^4 < k^8 for every k >= 2"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
)
