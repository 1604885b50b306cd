"""cmp-fk-real-arms: every learner that can learn forward kinematics, on three industrial arms
(beyond the thesis): which learner to pick for your arm."""
from suite import claims
from suite.plotting import compare_learners
from suite.protocol import Claim, Protocol, Scale

from .cmp_fk_6dof import (DELTA, LEARNERS as LEARNERS_6DOF, NEW_NOTE, NEW_RIVALS, RIVALS,
                          WITH_NEW, XCSF, XCSF_SMOKE, among_thesis)

# cmp-fk-6dof's learners; LWPR with inputs normalized by their range (norm_in=None: from the
# data), as the reference library's documentation advises for inputs of different spread
LEARNERS = tuple("lwpr:norm_in=None" if s == "lwpr" else s for s in LEARNERS_6DOF)
SMOKE_LEARNERS = tuple(XCSF_SMOKE if s == XCSF else s for s in LEARNERS)
LABELS = {s: s.split(":")[0] for s in (*LEARNERS, XCSF_SMOKE)}
ROBOTS = ["ur5e", "panda", "iiwa14"]


def _on_each_arm(split):
    return claims.all_of(*(claims.lowest("kbm-", split, where={"noise_deg": 0.0, "robot": r})
                           for r in ROBOTS))


def figure(table, protocol, artifacts):
    """One row per arm: interpolation and extrapolation error (bars per learner, one shade per
    σ; x: skipped) and fit time, at the grid's largest m."""
    import matplotlib.pyplot as plt
    import numpy as np

    from suite.table import ok_rows

    ok = ok_rows(table)
    m = ok["n_train"].max()
    ok = ok[ok["n_train"] == m]
    robots = [r for r in ROBOTS if r in set(table["robot"])]
    names = list(dict.fromkeys(table["learner"]))
    sigmas = sorted(table["noise_deg"].dropna().unique())
    fig, axes = plt.subplots(len(robots), 3, figsize=(16, 3.6 * len(robots)), squeeze=False)
    x = np.arange(len(names))
    w = 0.8 / len(sigmas)
    for r, robot in enumerate(robots):
        part = ok[ok["robot"] == robot]
        for c, (split, what) in enumerate((("intra", "interpolation error (mm)"),
                                           ("extra", "extrapolation error (mm)"),
                                           ("intra", "fit CPU time (s)"))):
            ax = axes[r][c]
            col = "fit_cpu_s" if c == 2 else "mean"
            for si, sigma in enumerate(sigmas):
                rows = part[(part["split"] == split) & (part["noise_deg"] == sigma)]
                vals = [float(rows[rows["learner"] == n][col].mean()) if (rows["learner"] == n).any()
                        else np.nan for n in names]
                ax.bar(x + (si - (len(sigmas) - 1) / 2) * w, vals, w * 0.95,
                       color=f"C{si}", label=f"σ = {sigma:g}°")
                miss = [i for i, v in enumerate(vals) if not np.isfinite(v)]
                ax.plot(x[miss] + (si - (len(sigmas) - 1) / 2) * w, [ax.get_ylim()[0] or 1e-3]
                        * len(miss), "x", color=f"C{si}", ms=8, mew=2)
            ax.set_yscale("log")
            ax.set_xticks(x, [LABELS.get(n, n) for n in names], rotation=35, ha="right",
                          fontsize=7)
            ax.set_ylabel(what)
            ax.set_title(f"{robot}, m = {m}", fontsize=9)
            ax.grid(True, axis="y", which="both", alpha=0.25)
    axes[0][0].legend(fontsize=7)
    fig.suptitle("cmp-fk-real-arms: forward kinematics of UR5e, Panda and iiwa 14, Θ(45°) "
                 "(x: no result)", fontsize=11)
    fig.tight_layout()
    return fig


PROTOCOL = Protocol(
    id="cmp-fk-real-arms",
    title="all FK learners on UR5e, Panda and iiwa 14, Θ(45°): error, time and size",
    thesis_ref="beyond the thesis (its learners of sections 2.3 and 4 on three industrial arms)",
    description=("The learners of cmp-fk-6dof (KBM by LLMS, PLS-1, δ-rule with linear start and "
                 "20 passes, symmetry optimization with at most 50 iterations, PSOM and PSOM+ on "
                 "a 3^d lattice over the training box, GMR with 10 Gaussians, GPR, LWPR with "
                 "inputs normalized by their range; XCSF when its optional package is installed, "
                 "else its cells are skipped with the install command; beyond the thesis, the "
                 "calibration of each arm's own nominal model, here its true body, and the MLP) "
                 "on ur5e (6 DoF), panda and iiwa14 (7 DoF), "
                 "built from their manufacturers' kinematic tables; training in Θ_intra(45°) "
                 "(every joint within ±45° of zero; the data function does not clip to the "
                 "arms' own limits) with σ ∈ {0°, 2°}, noise-free tests in Θ_intra and "
                 "Θ_extra; m = 2,500 (above 3^7 = 2,187). No time budget: every learner is fitted "
                 "on every arm (a budget decided by measured fit times would make the table "
                 "depend on the machine's load)."),
    data="suite.data.kinematics:positions",
    learners=LEARNERS,
    fixed={"delta_deg": DELTA, "n_test": 1000, "splits": ("intra", "extra")},
    scales={
        # one m above 3^7 = 2187 (a KBM of a 7-DoF arm is determined from there)
        "full": Scale({"robot": ROBOTS, "noise_deg": [0.0, 2.0], "n_train": [2500]}),
        "quick": Scale({"robot": ROBOTS, "noise_deg": [2.0], "n_train": [1000]},
                       fixed={"n_test": 300}),
        # smoke: the 6-DoF arm only (a symmetry fit of a 7-DoF net takes minutes)
        "smoke": Scale({"robot": ["ur5e"], "noise_deg": [2.0], "n_train": [100]},
                       fixed={"n_test": 100}, variants=({"learner": SMOKE_LEARNERS},)),
    },
    claims=(
        Claim("every-learner-measured", "(harness) every learner is benchmarked on every arm", "every learner has finite "
              "errors in at least one cell", claims.every_learner_measured(), scope="run"),
        Claim("kbm-most-accurate", "KBM ... can represent the forward kinematics of serial "
              "robots exactly (sections 3.2, 6.1.2)", "a KBM learner (kbm-*) has the lowest mean "
              f"interpolation error of all learners ({RIVALS}) at σ = 0, m ≥ 3^d, on each arm",
              among_thesis(_on_each_arm("intra")), scope="run"),
        Claim("kbm-most-accurate", "(same)", "a KBM learner (kbm-*) has the lowest mean "
              f"interpolation error of all learners ({NEW_RIVALS}) at σ = 0, m ≥ 3^d, on each "
              "arm", _on_each_arm("intra"), scope="run", reading=WITH_NEW, note=NEW_NOTE),
        Claim("kbm-extrapolates-best", "(KBM extrapolates, the local rivals do not)", "a KBM "
              f"learner has the lowest mean extrapolation error of all learners ({RIVALS}) at "
              "σ = 0, m ≥ 3^d, on each arm",
              among_thesis(_on_each_arm("extra")), scope="run"),
        Claim("kbm-extrapolates-best", "(same)", "a KBM learner has the lowest mean "
              f"extrapolation error of all learners ({NEW_RIVALS}) at σ = 0, m ≥ 3^d, on each "
              "arm", _on_each_arm("extra"), scope="run", reading=WITH_NEW, note=NEW_NOTE),
    ),
    figure=figure,
)
