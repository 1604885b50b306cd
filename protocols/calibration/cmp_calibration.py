"""cmp-calibration: "why not just calibrate the kinematic model?" A known arm whose encoders,
links and tool are off, against parametric calibration, KBM and the suite's other learners
(beyond the thesis)."""
from suite import claims
from suite.protocol import Claim, Protocol, Scale

KBM = "kbm-llms"
CALIB = "calib:robot=cell-robot,params=full"
CALIB_DH = "calib:robot=cell-robot,params=dh"
CALIB_OFFSETS = "calib:robot=cell-robot,params=offsets"
BASE = (KBM, "kbm-pls", "gpr", "lwpr:norm_in=None", "gmr:n_components=10",
        "issgp:n_features=300,noise=0.01", CALIB_OFFSETS, CALIB_DH, CALIB)
# The MLP with its searched defaults (learners/mlp.py) but at most 300 epochs: at the default
# 2,000 a fit often ran to the limit, about 100 s at m = 1,000 on a loaded core, and the full
# grid did not fit in a session; with early stopping a fit at m = 10,000 on Panda stopped after
# 223 epochs (32 s, loaded core), one at m = 1,000 ran 456 epochs without the cap (it now stops
# at 300).
MLP = "mlp:max_iter=300"
LEARNERS = (*BASE, MLP)
# at m = 10,000 only the learners whose fit stays within about a minute on a loaded core
# (measured on Panda, the 7-DoF arm, σ = 2 mm): KBM-PLS took over 4 minutes there (its PLS-1
# components over 2,187 features), LWPR about 10 x its 9.5 s at m = 1,000, and GPR fits at most
# its max_samples = 1,000 samples (subset of data), so at 10,000 it would repeat the m = 1,000
# fit on another subset
LARGE_M = 10000
LARGE_M_LEARNERS = (KBM, "gmr:n_components=10", "issgp:n_features=300,noise=0.01", CALIB_OFFSETS,
                    CALIB_DH, CALIB, MLP)
FULL_SIGMAS, SMALL_M = (0.0, 2.0, 10.0), (10, 30, 100, 1000)
# m = 10,000 at the grid's ends σ = 0 and 10 mm only (the cost: about 65 s a cell of the
# learners above on a loaded core, 24 cells at three σ would take the run past 45 minutes)
LARGE_M_SIGMAS = (0.0, 10.0)
FULL_VARIANTS = tuple({"noise_mm": s, "n_train": m, "learner": LEARNERS}
                      for s in FULL_SIGMAS for m in SMALL_M) + \
    tuple({"noise_mm": s, "n_train": LARGE_M, "learner": LARGE_M_LEARNERS}
          for s in LARGE_M_SIGMAS)
# smoke: a small network and few epochs keep the whole run within seconds
SMOKE_LEARNERS = (*BASE, "mlp:hidden=32-32,max_iter=200")
LABELS = {s: s.split(":")[0] if not s.startswith("calib") else "calib-" + s.rsplit("=", 1)[1]
          for s in (*LEARNERS, *SMOKE_LEARNERS)}
ROBOTS = ["ur5e", "panda", "dh6", "armar3_left_arm"]
FEW = ("<=", 100)


def figure(table, protocol, artifacts):
    """Mean error against m per learner: rows rigid / elastic, columns intra / extra / fit
    time; at the largest noise level that has the largest m, averaged over the arms."""
    import matplotlib.pyplot as plt

    from suite.table import ok_rows

    ok = ok_rows(table)
    sigma = float(ok[ok["n_train"] == ok["n_train"].max()]["noise_mm"].max())
    ok = ok[ok["noise_mm"] == sigma]
    changes = [c for c in ("rigid", "elastic") if c in set(ok["change"])]
    fig, axes = plt.subplots(len(changes), 3, figsize=(15, 3.8 * len(changes)), squeeze=False)
    for r, change in enumerate(changes):
        part = ok[ok["change"] == change]
        for c, (split, col, what) in enumerate((("intra", "mean", "interpolation error (mm)"),
                                                ("extra", "mean", "extrapolation error (mm)"),
                                                ("intra", "fit_cpu_s", "fit CPU time (s)"))):
            ax = axes[r][c]
            for i, (name, rows) in enumerate(part[part["split"] == split].groupby(
                    "learner", sort=False)):
                curve = rows.groupby("n_train")[col].mean()
                ax.loglog(curve.index, curve.values, marker="o", ms=3, color=f"C{i % 10}",
                          ls="-" if i < 10 else "--", label=LABELS.get(name, name))
            ax.set_xlabel("m (training samples)")
            ax.set_ylabel(what)
            ax.set_title(f"{change}, σ = {sigma:g} mm", fontsize=9)
            ax.grid(True, which="both", alpha=0.25)
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.suptitle("cmp-calibration: a miscalibrated arm (offsets, links, tool; elastic sag), "
                 "mean over the arms", fontsize=11)
    fig.tight_layout()
    return fig


PROTOCOL = Protocol(
    id="cmp-calibration",
    title="parametric calibration against KBM and the learners on a miscalibrated arm",
    thesis_ref="beyond the thesis (chapter 7's problem with the field's standard answer)",
    description=("A known arm (UR5e, Panda, the thesis's dh6, ARMAR-IIIb's left arm) whose real "
                 "body differs from its nominal model (protocols/calibration/data.py): encoder "
                 "offsets within ±2°, link pose errors within ±3 mm and ±0.3° per body and a "
                 "100 mm tool ('rigid': all within a full calibration's parameters), or the same "
                 "and an elastic sag of 10 mm at full horizontal reach ('elastic': outside every "
                 "rigid model). Training in Θ_intra(45°) with Gaussian position noise σ ∈ {0, 2, "
                 "10} mm per coordinate, m ∈ {10, 30, 100, 1,000} at every σ and m = 10,000 at σ ∈ "
                 "{0, 10} mm; noise-free tests in Θ_intra and "
                 "Θ_extra (outside the box). Learners: KBM (LLMS, PLS-1), GPR (exact up to "
                 "1,000 samples), LWPR (inputs "
                 "normalized by their range), GMR with 10 Gaussians, I-SSGP (300 frequencies, "
                 "noise 0.01), the MLP (128-128 tanh, early stopping, at most 300 epochs: at "
                 "its default 2,000 a fit at m = 1,000 took about 100 s on a loaded core) and "
                 "the calibration with "
                 "offsets only, offsets and link errors (dh) and all of it with the tool offset "
                 "(full), each from the cell's nominal model (fill word cell-robot). At m = "
                 "10,000 KBM-PLS (over 4 minutes a fit on Panda), LWPR (about 10 x its 9.5 s at "
                 "m = 1,000) and GPR (capped at 1,000 samples, so 10,000 would repeat the "
                 "1,000-sample fit) do not run, and the grid has σ = 2 mm only up to m = 1,000: "
                 "the full run stays within about 45 minutes on one loaded core. Columns "
                 "fit_s, predict_s, n_params. Claims written before the first run."),
    data="protocols.calibration.data:miscalibrated",
    learners=LEARNERS,
    fixed={"delta_deg": 45.0, "n_test": 1000, "splits": ("intra", "extra")},
    scales={
        "full": Scale({"robot": ROBOTS, "change": ["rigid", "elastic"]},
                      variants=FULL_VARIANTS),
        "quick": Scale({"robot": ["ur5e", "dh6"], "change": ["rigid", "elastic"],
                        "noise_mm": [0.0, 2.0, 10.0], "n_train": [10, 100, 1000]},
                       fixed={"n_test": 300}),
        # smoke: the 4-DoF thesis chain keeps every learner within seconds
        "smoke": Scale({"robot": ["dh4"], "change": ["rigid", "elastic"], "noise_mm": [0.0, 2.0],
                        "n_train": [10, 100]}, fixed={"n_test": 100},
                       variants=({"learner": SMOKE_LEARNERS},)),
    },
    claims=(
        Claim("every-learner-measured", "(harness) every learner is benchmarked", "every "
              "learner has finite errors in at least one cell", claims.every_learner_measured(),
              scope="run"),
        Claim("calibration-wins-few-samples", "(parametric calibration identifies ~4N + 6 "
              "numbers where KBM needs 3·3^N per output)", "with a rigid change and m ≤ 100, "
              "the full calibration's mean interpolation error is below KBM's (LLMS) in every "
              "cell (arm, σ, m)",
              claims.compare(CALIB, KBM, "intra", by=("robot", "noise_mm", "n_train"),
                             where={"change": "rigid", "n_train": FEW}), scope="run"),
        Claim("calibration-extrapolates-best", "(a rigid model is right everywhere once its "
              "parameters are)", "with a rigid change, the full calibration has the lowest "
              "mean extrapolation error of all learners (any m)",
              claims.lowest(CALIB, "extra", where={"change": "rigid"}, n_from=0), scope="run"),
        Claim("kbm-wins-outside-the-model", "(KBM's generality: it learns whatever smooth "
              "map the arm is, a calibration only what its parameters say)", "with the elastic "
              "sag, σ = 0 and the largest m, KBM's (LLMS) interpolation error is below the full "
              "calibration's on every arm",
              claims.compare(KBM, CALIB, "intra", by=("robot",),
                             where={"change": "elastic", "noise_mm": 0.0, "n_train": "max"}),
              scope="run"),
        Claim("calibration-floor-outside-the-model", "(what a parametric model cannot express "
              "stays as error however many samples)", "with the elastic sag and σ = 0 the "
              "full calibration's interpolation error stays above 0.5 mm at every m",
              claims.level("intra", where={"learner": CALIB, "change": "elastic",
                                           "noise_mm": 0.0}, agg="min", above=0.5),
              scope="run"),
        Claim("offsets-alone-break-down", "(a calibration is only as good as its parameter "
              "set)", "with the rigid change (links and a tool too), the offsets-only "
              "calibration's interpolation error is above the full one's in every cell",
              claims.compare(CALIB_OFFSETS, CALIB, "intra", by=("robot", "noise_mm", "n_train"),
                             where={"change": "rigid"}, test="above"), scope="run"),
    ),
    figure=figure,
)
