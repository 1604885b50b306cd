"""cmp-fk-6dof: every learner that can learn forward kinematics, on one benchmark (beyond the
thesis, which compares its rivals in prose in chapter 2 and in Fig. 6.5 only)."""
import math

from suite import claims
from suite.plotting import compare_learners
from suite.protocol import Claim, Protocol, Scale
from suite.table import not_installed

DELTA = 45.0
SPAN = round(math.radians(DELTA), 4)  # lattices span the training box
KBM = "kbm-llms"
GPR = "gpr"
BASE = (
    KBM,
    "kbm-pls",
    "kbm-delta:init=linear,repeats=20",
    "kbm-symmetry:max_iter=50",
    f"psom:fit_mode=lstsq,nodes_per_dim=3,span={SPAN}",
    f"psom-plus:lam=0.01,nodes_per_dim=3,span={SPAN}",
    "gmr:n_components=10",
    GPR,
    "lwpr",
)
# beyond the thesis (issue 26): the parametric calibration of the cell's nominal model (here the
# true body itself: what knowing the model gives) and the MLP (its defaults from learners/mlp.py,
# at most 300 epochs as in cmp-calibration); after the thesis's learners in the run's order
NEW_BASELINES = ("calib:robot=cell-robot,params=full", "mlp:max_iter=300")
# XCSF (thesis 2.3.4: hyperellipsoid conditions, local linear models by recursive least squares)
# on the optional `xcsf` package; without it its cells are `skipped` with the install command.
# Population 3,000 and 100,000 trials (20 passes at m = 5000) at e0 = 0.1 standard deviations:
# 25-34 s per fit on one core whatever m (see the description); the smoke scale runs a small one.
XCSF = "xcsf:pop_size=3000,max_trials=100000,e0=0.1"
XCSF_SMOKE = "xcsf:pop_size=500,max_trials=20000,e0=0.1"
LEARNERS = (*BASE, XCSF, *NEW_BASELINES)
SMOKE_LEARNERS = (*BASE, XCSF_SMOKE, *NEW_BASELINES)
LABELS = {s: s.split(":")[0] for s in (*LEARNERS, XCSF_SMOKE)}
# the rivals the KBM claims are checked against, named in their criteria: the primary reading
# against the learners of the thesis (its KBM variants and its rivals), a variant reading with
# the new baselines as well
RIVALS = "PSOM, PSOM+, GMR, GPR, LWPR and XCSF when installed"
NEW_RIVALS = f"{RIVALS}, and beyond the thesis the calibration of the nominal model and the MLP"
WITH_NEW = "variant: with the new baselines (calib, MLP)"
NEW_NOTE = ("the calibration starts from the arm's own model, which here is the true body: its "
            "error is the rounding of MuJoCo's forward kinematics, as KBM's is that of its least "
            "squares; the thesis's learners are compared in the primary reading")


def among_thesis(check):
    """`check` on the rows of the thesis's learners only (the new baselines left out)."""
    def restricted(rows, protocol):
        return check(rows[~rows["learner"].isin(NEW_BASELINES)], protocol)
    return restricted


def figure(table, protocol, artifacts):
    absent = not_installed(table)
    names = ", ".join(LABELS.get(k, k) for k in absent)
    note = f"; not run (optional package not installed): {names}" if absent else ""
    return compare_learners(table, labels=LABELS, title="cmp-fk-6dof: forward kinematics of "
                            f"{table['robot'].iloc[0]}, Θ(45°): errors and fit time against m"
                            + note)


PROTOCOL = Protocol(
    id="cmp-fk-6dof",
    title="all FK learners on dh6, Θ(45°): error, time and size",
    thesis_ref="beyond the thesis (its learners of sections 2.3 and 4 on the set-up of 6.1)",
    description=("Every learner that can learn forward kinematics (KBM by LLMS, PLS-1, δ-rule "
                 "with linear start and 20 passes, symmetry optimization with at most 50 "
                 "iterations; PSOM and PSOM+ λ = 0.01 on a 3^6 lattice over the training box; "
                 "GMR with 10 Gaussians; GPR (exact up to 1,000 samples, subset of data above); "
                 "LWPR; XCSF, when its optional package is installed; beyond the thesis, the "
                 "parametric calibration of dh6's own model, which here is the true body, and "
                 "the MLP, 128-128 tanh with early stopping and at most 300 epochs) on dh6, "
                 "training in "
                 "Θ_intra(45°) with σ ∈ {0°, 2°}, "
                 "noise-free tests in Θ_intra and Θ_extra; m ∈ {500, 2187, 5000} at full scale "
                 "(smoke: dh4, m ∈ {100, 300}). "
                 "XCSF (section 2.3.4: hyperellipsoid conditions, linear predictions by recursive "
                 "least squares, as the thesis describes it) with at most 3,000 classifiers, "
                 "100,000 trials (the package's default count: 20 passes at m = 5000, 200 at "
                 "m = 500) and target error e0 = 0.1 output standard deviations (22-51 mm on dh6); "
                 "its fit costs about the same at every m: measured 25-28 s per cell on one core "
                 "(m = 500 and 5000, repetition 0; 30-34 s while other jobs loaded the machine), "
                 "mean interpolation error 32 mm at σ = 0 and 41 mm at σ = 2° (m = 5000). The "
                 "package's default e0 = 0.01 made the classifiers fit single samples (236 mm "
                 "against 56 mm at e0 = 0.1, m = 500, 2,000 classifiers); at m = 5000, 2,000 "
                 "classifiers took 16 s for 36 mm and 4,000 took 54 s for 29 mm (loaded "
                 "machine), so 3,000 keeps a loaded cell well under a minute. At smoke scale "
                 "XCSF has 500 classifiers and 20,000 trials (under 1 s). Without the package (`pip install "
                 "'xcsf>=1.5'`) its cells are recorded as skipped with that command as the "
                 "reason, and the claims leave it out. "
                 "Columns n_params (model size), fit_s, predict_s. No time budget: a budget decided "
                 "by measured fit times would make the table depend on the machine's load "
                 "(`time_budget_s` and `probe_n` remain available to any protocol, documented in "
                 "suite/schedules.py)."),
    data="suite.data.kinematics:positions",
    learners=LEARNERS,
    fixed={"robot": "dh6", "delta_deg": DELTA, "n_test": 1000, "splits": ("intra", "extra")},
    scales={
        "full": Scale({"noise_deg": [0.0, 2.0], "n_train": [500, 2187, 5000]}, repetitions=3),
        "quick": Scale({"noise_deg": [0.0, 2.0], "n_train": [500, 2187]}, repetitions=1,
                       fixed={"n_test": 300}),
        # smoke: the 4-DoF chain (3^4 = 81 control points) keeps every learner within seconds;
        # its one variant swaps in the small XCSF
        "smoke": Scale({"noise_deg": [0.0, 2.0], "n_train": [100, 300]}, repetitions=1,
                       fixed={"n_test": 100, "robot": "dh4"},
                       variants=({"learner": SMOKE_LEARNERS},)),
    },
    claims=(
        Claim("every-learner-measured", "(harness) every learner is benchmarked; cells over the "
              "time budget are reported, not dropped", "every learner has finite errors in at "
              "least one cell; skipped cells listed with their measured and predicted fit time; "
              "a learner whose optional package is not installed (XCSF without `pip install "
              "'xcsf>=1.5'`) is left out of the test and listed with the install command",
              claims.every_learner_measured(), scope="run"),
        Claim("kbm-most-accurate", "KBM ... can represent the forward kinematics of serial "
              "robots exactly (sections 3.2, 6.1.2: error ~0 without noise from 3^d samples)",
              "a KBM learner (kbm-*) has the lowest mean interpolation error of all learners "
              f"({RIVALS}) at σ = 0, m ≥ 3^d",
              among_thesis(claims.lowest("kbm-", "intra", where={"noise_deg": 0.0})), scope="run"),
        Claim("kbm-most-accurate", "(same)", "a KBM learner (kbm-*) has the lowest mean "
              f"interpolation error of all learners ({NEW_RIVALS}) at σ = 0, m ≥ 3^d",
              claims.lowest("kbm-", "intra", where={"noise_deg": 0.0}), scope="run",
              reading=WITH_NEW, note=NEW_NOTE),
        Claim("kbm-extrapolates-best", "(KBM extrapolates, the local and polynomial rivals do "
              "not: sections 2.3, 6.1.2)", "a KBM learner (kbm-*) has the lowest mean "
              f"extrapolation error of all learners ({RIVALS}) at σ = 0, m ≥ 3^d",
              among_thesis(claims.lowest("kbm-", "extra", where={"noise_deg": 0.0})),
              scope="run"),
        Claim("kbm-extrapolates-best", "(same)", "a KBM learner (kbm-*) has the lowest mean "
              f"extrapolation error of all learners ({NEW_RIVALS}) at σ = 0, m ≥ 3^d",
              claims.lowest("kbm-", "extra", where={"noise_deg": 0.0}), scope="run",
              reading=WITH_NEW, note=NEW_NOTE),
        Claim("kbm-cheaper-than-gpr", "(KBM learning is linear least squares with 3^d "
              "parameters per output)", "kbm-llms fits faster (CPU time) than GPR at every m where both "
              "ran; measured: fit time, predict time and model size per learner",
              claims.compare(KBM, GPR, "intra", stat="fit_cpu_s"), scope="run"),
    ),
    figure=figure,
)
