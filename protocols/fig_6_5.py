"""Fig. 6.5: PSOM+ with a 3^6 lattice under the conditions of Fig. 6.4a (thesis l. 2582-2612)."""
import math

from suite import claims
from suite.plotting import error_vs_noise
from suite.protocol import Claim, Protocol, Scale

DELTA = 90.0
SPAN = round(math.radians(DELTA), 4)  # the lattice spans the training box [-90°, 90°]: 1.5708
LAMBDAS = (1e-4, 1e-2, 1.0, 100.0)
PSOM_PLUS = tuple(f"psom-plus:lam={lam:g},nodes_per_dim=3,span={SPAN}" for lam in LAMBDAS)
PSOM = f"psom:fit_mode=lstsq,nodes_per_dim=3,span={SPAN}"
KBM = "kbm-llms"
LABELS = {**{s: f"PSOM+ λ = {lam:g}" for s, lam in zip(PSOM_PLUS, LAMBDAS)},
          PSOM: "PSOM (lstsq)", KBM: "KBM (LLMS)"}


def figure(table, protocol, artifacts):
    return error_vs_noise(table, panels="n_train", logy=True, labels=LABELS, title="Fig. 6.5: PSOM+ (3^6 lattice, "
                                 "several λ), classical PSOM and KBM, Θ(90°), mean errors vs σ")


PROTOCOL = Protocol(
    id="fig-6.5",
    title="PSOM+ (3^6 lattice) vs encoder noise, Θ(90°)",
    thesis_ref="Fig. 6.5, section 6.1.2 (l. 2582-2612)",
    description=(f"PSOM+ (Klanke & Ritter 2005) on dh6 with a 3^6 lattice over [-{DELTA:g}°, "
                 f"{DELTA:g}°] per joint (span {SPAN} rad, the training box), smoothing "
                 f"λ ∈ {{{', '.join(f'{x:g}' for x in LAMBDAS)}}} (the thesis: 'different "
                 "smoothing factors', values not given); classical PSOM (same lattice, least "
                 "squares on the scattered samples, Eq. 3.3) and KBM by LLMS as references. "
                 "Conditions of Fig. 6.4a: training in Θ_intra(90°) with σ ∈ {0, 1, …, 5}°, "
                 "noise-free tests in Θ_intra and Θ_extra (1,000 each), m ∈ {2187, 5000}."),
    data="suite.data.kinematics:positions",
    learners=(*PSOM_PLUS, PSOM, KBM),
    fixed={"robot": "dh6", "delta_deg": DELTA, "n_test": 1000, "splits": ("intra", "extra")},
    scales={
        "full": Scale({"noise_deg": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0], "n_train": [2187, 5000]},
                      repetitions=3),
        "quick": Scale({"noise_deg": [0.0, 1.0, 3.0, 5.0], "n_train": [2187]}, repetitions=1,
                       fixed={"n_test": 500}),
        "smoke": Scale({"noise_deg": [0.0, 2.0, 5.0], "n_train": [2187]}, repetitions=1,
                       fixed={"n_test": 200}),
    },
    claims=(
        Claim("no-accurate-model", "Unlike with KBM models, it is not possible to create an "
              "exact or even accurate model under these conditions",
              "for every λ, PSOM+'s mean interpolation error at σ = 0 is above 1 mm at every m, "
              "while KBM's is below 1 mm", claims.all_of(
                  claims.only(PSOM_PLUS, claims.level("intra", where={"noise_deg": 0.0}, by=("n_train",),
                                                      agg="min", above=1.0)),
                  claims.only(KBM, claims.level("intra", where={"noise_deg": 0.0}, by=("n_train",),
                                                agg="min", below=1.0))),
              scope="run"),
        Claim("less-noise-sensitive", "the impact of the noise is less significant on the "
              "prediction error because of the constant global curvature of the interpolation "
              "manifold", "for every λ and every m, the least-squares slope of PSOM+'s mean "
              "interpolation error over σ (mm/deg) is below KBM's",
              claims.slope_below(PSOM_PLUS, KBM, "intra"), scope="run"),
        Claim("less-noise-sensitive-extra", "(same, extrapolation)", "for every λ and every m, "
              "the slope of PSOM+'s mean extrapolation error over σ is below KBM's",
              claims.slope_below(PSOM_PLUS, KBM, "extra"), scope="run"),
        Claim("extra-orders-below-psom", "Compared to the classical PSOM, the extrapolation error "
              "is smaller by several magnitudes", "ratio PSOM / PSOM+ of the mean extrapolation "
              "error ≥ 100 in every cell (σ, m), for at least one λ (the thesis plots several "
              "and does not say which); evaluable only where that would not ask PSOM+ to "
              "extrapolate better than it interpolates: for some λ, PSOM's mean extrapolation "
              "error is ≥ 100 times PSOM+'s mean interpolation error in every cell",
              claims.provided(
                  claims.any_of(*[claims.compare_splits(PSOM, "extra", p, "intra",
                                                        by=("noise_deg", "n_train"),
                                                        test="at_least", factor=100.0)
                                  for p in PSOM_PLUS]),
                  claims.any_of(*[claims.compare(PSOM, p, "extra", by=("noise_deg", "n_train"),
                                                 test="at_least", factor=100.0)
                                  for p in PSOM_PLUS]),
                  "on this robot 'orders of magnitude below' the classical PSOM's extrapolation "
                  "error would put PSOM+'s extrapolation error below a hundredth of it, which "
                  "is below PSOM+'s own interpolation error for every λ (measured: "
                  "precondition); a 'holds' would not be believable"),
              scope="run",
              note="the thesis does not say how its classical PSOM was trained; here it is the "
              "least-squares PSOM (fit_mode lstsq) on the same samples and lattice. On this "
              "1.2 m arm every classical PSOM extrapolates with 1.2-2.2 m mean error, so "
              "'orders of magnitude below' needs PSOM+ below about 12-22 mm in extrapolation "
              "while its interpolation error is 100 mm or more; the measured ratios (1.0-1.8, "
              "full scale) are far from 100 whatever that precondition says, so the claim does "
              "not hold (a precondition withholds only a 'holds', suite.claims.provided)"),
    ),
    figure=figure,
)
