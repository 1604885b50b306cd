"""Table 6.1: the samples n_s (single network) and n_d (decomposition) that reach each precision
of Fig. 6.11, and ln(n_s)/ln(n_d/2) (thesis l. 2806-2827)."""
import math

from suite import claims
from suite.protocol import Claim, Protocol
from suite.table import curve

from .fig_6_11 import DECOMP, LATTICE, SINGLE
from .figures import log_ratio_table
from .thesis import IDENTITY, LEVELS, THESIS_TABLE

THESIS_RATIO = {lv: math.log(ns) / math.log(nd / 2) for lv, (ns, nd) in THESIS_TABLE.items()
                if nd > 2 and ns > 1}


def measured_levels(table):
    single, decomp = (curve(table[table["learner"] == lr], "intra") for lr in (SINGLE, DECOMP))
    out = {}
    for level in LEVELS:
        ns, nd = claims.samples_for(single, level), claims.samples_for(decomp, level)
        if math.isfinite(ns) and math.isfinite(nd) and nd > 2:
            out[level] = {"n_s": ns, "n_d": nd, "ratio": math.log(ns) / math.log(nd / 2)}
        else:
            out[level] = None
    return out


def summary(table, protocol):
    lines = ["## Table 6.1, measured beside the thesis", "",
             "n_s and n_d are read off the measured curves of mean error over samples by linear "
             "interpolation of ln(samples) over ln(error) between the two measured points around "
             "each precision level (single network: k^8 samples, decomposition: 2·k^4, k the "
             "neurons per dimension); a level outside a measured curve is left empty rather than "
             "extrapolated.", "",
             "| precision (mm) | n_s | n_d | ln(n_s)/ln(n_d/2) | thesis n_s | thesis n_d | "
             "thesis ratio |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for level, v in measured_levels(table).items():
        ns, nd = THESIS_TABLE[level]
        ratio = f"{THESIS_RATIO[level]:.2f}" if level in THESIS_RATIO else "–"
        got = ("| – | – | – " if v is None else
               f"| {v['n_s']:,.0f} | {v['n_d']:,.0f} | {v['ratio']:.2f} ")
        lines.append(f"| {level:g} {got}| {ns:,} | {nd:,} | {ratio} |")
    return "\n".join(lines) + "\n"


def figure(table, protocol, artifacts):
    levels = {f"{lv:g}": v for lv, v in measured_levels(table).items() if v is not None}
    return log_ratio_table(levels, THESIS_RATIO,
                           title="Table 6.1: ln(n_s) / ln(n_d / 2) per precision, dh8, PSOM on a "
                                 "lattice")


PROTOCOL = Protocol(
    id="table-6.1",
    title="ln(n_s) / ln(n_d / 2) ≈ 2 at every precision",
    thesis_ref="Table 6.1, section 6.3.1 (l. 2806-2827)",
    **LATTICE,
    cells_of="fig-6.11",
    claims=(
        Claim("log-ratio-2", "The high accuracy of this relation is shown in Table. 6.1 directly "
              "on the collected data providing the strong evidence for the correctness of the "
              "hypothesis (log n_s / log n_d/2 ≈ 2)", "every precision level of Table 6.1 inside "
              "both measured curves has ln(n_s) / ln(n_d / 2) in [1.7, 2.3] (the thesis lists "
              "1.72-2.29)", claims.log_samples_ratio(SINGLE, DECOMP, LEVELS, lo=1.7, hi=2.3),
              scope="run", by_identity=IDENTITY),
        Claim("log-ratio-2", "(the thesis's ratios spread over 1.72-2.29: its lattices mixed node "
              "counts per joint, e.g. n_s = 5^5·4^3 = 200,000)", "the thesis's own (n_s, n_d) "
              "pairs of Table 6.1 inside both measured curves reach one precision on them: the "
              "single network's mean error at the thesis's n_s within a factor 1.5 of the "
              "decomposition's at its n_d (then the spread of its ratios is what these models "
              "give at its mixed lattice sizes)",
              claims.errors_at_pairs(SINGLE, DECOMP, list(THESIS_TABLE.values()), 1.5),
              scope="run", reading="variant: the thesis's mixed lattices",
              threshold_source="chosen-before-running",
              note="learners/psom.py gives every joint the same node count, so the mixed lattices "
                   "themselves are not run: this reading places the thesis's sample counts on "
                   "the measured uniform-lattice curves (log-log between measured points)"),
        Claim("log-ratio-median", "(mostly 1.98-2.07 in the table)", "median of those ratios in "
              "[1.95, 2.1]", claims.log_samples_ratio(SINGLE, DECOMP, LEVELS, lo=1.95, hi=2.1,
                                                     on="median"), scope="run",
              by_identity=IDENTITY),
        Claim("absolute-counts", "(Table 6.1: 390,625 samples for the single network and 1,250 "
              "for the decomposition reach 0.3 mm)", "the samples each model needs for 0.3 mm "
              "(read off its measured curve log-log) within 10 % of the thesis's n_s = 390,625 "
              "and n_d = 1,250",
              claims.all_of(claims.samples_against(SINGLE, {0.3: THESIS_TABLE[0.3][0]}, 1.1),
                            claims.samples_against(DECOMP, {0.3: THESIS_TABLE[0.3][1]}, 1.1)),
              scope="run", threshold_source="chosen-after-probe",
              note="the 10 % tolerance was set after the measured 410,834 and 1,282 were known "
                   "(issue 23)"),
        Claim("absolute-counts", "(Table 6.1's n_s and n_d at every precision)", "at every "
              "precision level of Table 6.1 inside the measured curves, n_s and n_d within a "
              "factor 1.5 of the thesis's",
              claims.all_of(
                  claims.samples_against(SINGLE, {lv: ns for lv, (ns, _) in THESIS_TABLE.items()},
                                         1.5),
                  claims.samples_against(DECOMP, {lv: nd for lv, (_, nd) in THESIS_TABLE.items()},
                                         1.5)),
              scope="run", reading="variant: every precision level",
              threshold_source="chosen-after-probe",
              note="the factor was set with the measured table in view (issue 23)"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
    summary=summary,
    thesis_values={f"{lv:g} mm": f"n_s = {ns:,}, n_d = {nd:,}" for lv, (ns, nd) in
                   THESIS_TABLE.items()},
)
