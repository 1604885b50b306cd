"""Fig. 6.13: a hyper-redundant 12-DoF chain, recursive decomposition into three 4-DoF chains vs
one 12-D network, PSOM on a lattice (thesis l. 2829-2832)."""
from suite import claims
from suite.protocol import Claim, Protocol

from .fig_6_11 import network_scale
from .thesis import IDENTITY
from .figures import labelled_curves

SINGLE = "psom:fit_mode=grid"
TRIPLE = "decomposition:inner=psom:fit_mode=grid"
LABELS = {SINGLE: "single network (12-D PSOM)", TRIPLE: "triple decomposition (three 4-D PSOMs)"}
N_SINGLE = 1_000_000   # the single network's sample count in the thesis's statement
THESIS_TRIPLE = 110


def scales(single_k, triple_k, reps, n_test):
    return network_scale(SINGLE, TRIPLE, single_k, triple_k, reps, n_test)


def figure(table, protocol, artifacts):
    fig = labelled_curves(table, labels=LABELS, errorbars=True,
                          title="Fig. 6.13: dh12, Θ_intra(45°), PSOM on a lattice (labels: "
                                "neurons per dimension; bars: std of the error)")
    ax = fig.axes[0]
    ax.axvline(N_SINGLE, color="0.4", ls=":", lw=1)
    ax.annotate("10^6", (N_SINGLE, 0.97), xycoords=("data", "axes fraction"), fontsize=7)
    return fig


PROTOCOL = Protocol(
    id="fig-6.13",
    title="12 DoF: three 4-DoF PSOMs reach with ~10^2 samples what one network needs 10^6 for",
    thesis_ref="Fig. 6.13, section 6.3.1 (l. 2829-2832)",
    description=(
        "dh12 (Eq. 6.1), no noise, interpolation only; PSOMs on a regular lattice of k nodes "
        "per joint over [-45°, 45°] as in Fig. 6.11: one 12-D network of the positions from "
        "the k^12 lattice points against the recursive decomposition (Alg. 13) into three 4-DoF "
        "chains of the poses, each from its own k^4 lattice with the other joints at the "
        "reference (the central lattice node), 3·k^4 samples. Mean position error on 2,000 "
        "test configurations uniform in Θ_intra(45°); the bars are the std of the error over "
        "the test points. The single network is measured at k = 2 and 3 (4,096 and 531,441 "
        "samples): k = 4 would take 16.8 million lattice points (1.6 GB of joint angles alone), "
        "beyond this benchmark's 4 GB budget, so its error at 10^6 samples is extrapolated "
        "along the log-log line through its two measured points and the output says so. The "
        "samples the triple decomposition needs for that error are read off its curve "
        "log-log between its measured points."),
    data="protocols.decomposition.data:lattice",
    targets="poses",
    validate="protocols.decomposition.data:check_params",
    learners=(SINGLE, TRIPLE),
    fixed={"robot": "dh12", "delta_deg": 45.0, "parts": 3, "n_test": 2000,
           "splits": ("intra",)},
    scales={
        "full": scales((2, 3), (2, 3, 4, 5, 6, 7, 8), 2, 2000),
        "quick": scales((2, 3), (2, 3, 4, 5), 1, 1000),
        "smoke": scales((2, 3), (2, 3, 4), 1, 100),
    },
    claims=(
        Claim("triple-at-110", "The same precision obtained by a single network after learning "
              "1·10^6 samples is reached with the triple decomposition already after 110 "
              "examples", "the single network's mean error at 10^6 samples (extrapolated from "
              "its largest two measured lattices where 10^6 lies beyond them) is reached by the "
              "triple decomposition with 55-220 samples (within a factor of 2 of 110)",
              claims.samples_to_match(SINGLE, TRIPLE, N_SINGLE, lo=55, hi=220), scope="run",
              note="The section's own rule n_s = q^12, n_d = 3·q^4 gives n_d = 300 for "
                   "n_s = 10^6 (q = 3.16); 110 samples would match n_s ≈ 49,000 by that rule. "
                   "Here the same k gives the same error for both models (the lattice "
                   "interpolant of a product is the product of the parts' interpolants), so "
                   "the rule holds exactly and the measured ~295 is what it predicts; the "
                   "thesis's single network mixed node counts per joint, which "
                   "learners/psom.py cannot."),
        Claim("triple-far-fewer", "proving the efficiency of the approach", "that precision "
              "needs fewer than 1 % of the single network's 10^6 samples",
              claims.samples_to_match(SINGLE, TRIPLE, N_SINGLE, lo=1, hi=N_SINGLE / 100),
              scope="run", by_identity=IDENTITY + ": the triple needs 3·(10^6)^(1/3) = 300 "
              "samples for the single network's error at 10^6"),
        Claim("triple-more-precise", "renders learning affordable", "at every sample count of "
              "the triple decomposition inside the single network's measured range its mean "
              "error is below the single network's",
              claims.lower_at_equal_samples(TRIPLE, SINGLE), scope="run"),
        Claim("log-ratio-3", "(section 6.3.1: n_s = q^d_in, n_d = m·q^(d_in/m); here m = 3)",
              "at 8 log-spaced precision levels inside both measured curves, "
              "ln(n_s) / ln(n_d / 3) lies in [2.5, 3.5]",
              claims.log_samples_ratio(SINGLE, TRIPLE, "overlap", parts=3, lo=2.5, hi=3.5),
              scope="run", by_identity=IDENTITY),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
    thesis_values={"single network, 10^6 samples": "the precision the triple decomposition "
                   "reaches after 110"},
)
