"""Fig. 6.11: PSOM on a regular lattice, one 8-D network vs two 4-D networks of the
decomposition (thesis l. 2762-2800). Fig. 6.12 and Table 6.1 read the same experiment."""
import matplotlib.pyplot as plt

from suite import claims
from suite.protocol import Claim, Protocol, Scale

from .figures import labelled_curves
from .thesis import IDENTITY

SINGLE = "psom:fit_mode=grid"
DECOMP = "decomposition:inner=psom:fit_mode=grid"
LABELS = {SINGLE: "single network (8-D PSOM)", DECOMP: "decomposition (two 4-D PSOMs)"}

DESCRIPTION = (
    "dh8 (Eq. 6.1), no noise, interpolation only. PSOMs whose lattice coordinates are the joint "
    "angles and whose neuron weights are the observed outputs (the robot is moved over a "
    "regular lattice of k nodes per joint over [-45°, 45°], `fit_mode=grid`): one 8-D network "
    "of the positions from the k^8 lattice points (n_s = k^8) against the decomposition into "
    "two 4-D networks of the poses (split 4 | 4, reference θ~ = 0), each from its own k^4 "
    "lattice with the other joints at the reference (Alg. 14/15, n_d = 2·k^4). k is varied; "
    "the sample count of a lattice PSOM is its node count. Mean Euclidean position error on "
    "2,000 noise-free test configurations uniform in Θ_intra(45°) (a new set per repetition). "
    "learners/psom.py gives every joint the same node count, so n_s and n_d take the values "
    "k^8 and 2·k^4 only (the thesis also mixed counts per joint, e.g. n_s = 5^5·4^3 = 200,000). "
    "A precision level is turned into n_s and n_d by linear interpolation of ln(samples) over "
    "ln(mean error) between the two measured points of each curve around the level; levels "
    "outside a measured curve are not extrapolated.")


def network_scale(single, decomp, single_k, decomp_k, reps, n_test):
    """One cell per network and k: learner `single` at each k of `single_k`, `decomp` at each of
    `decomp_k` (the study's data functions fix the samples: n_train follows from k).
    Figs 6.11-6.14 and Table 6.1."""
    return Scale({}, repetitions=reps, fixed={"n_test": n_test},
                 variants=tuple({"learner": single, "network": "single", "nodes_per_dim": k}
                                for k in single_k)
                 + tuple({"learner": decomp, "network": "decomposition", "nodes_per_dim": k}
                         for k in decomp_k))


def scales(single_k, decomp_k, reps, n_test):
    return network_scale(SINGLE, DECOMP, single_k, decomp_k, reps, n_test)


SCALES = {
    # k = 6 takes the single network to 6^8 = 1,679,616 samples (the thesis stopped at 5^8).
    "full": scales((2, 3, 4, 5, 6), (2, 3, 4, 5, 6, 7, 8), 2, 2000),
    "quick": scales((2, 3, 4, 5), (2, 3, 4, 5, 6), 1, 1000),
    "smoke": scales((2, 3, 4), (2, 3, 4, 5), 1, 200),
}
FIXED = {"robot": "dh8", "delta_deg": 45.0, "split": 4, "n_test": 2000,
         "splits": ("intra",)}

# what Figs 6.11, 6.12 and Table 6.1 share: one experiment, three readings of its table
LATTICE = {"description": DESCRIPTION, "data": "protocols.decomposition.data:lattice",
           "targets": "poses", "validate": "protocols.decomposition.data:check_params",
           "learners": (SINGLE, DECOMP), "fixed": FIXED, "scales": SCALES}


def figure(table, protocol, artifacts):
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    labelled_curves(table, labels=LABELS, logx=False, logy=False, ax=axes[0],
                    title="Fig. 6.11a: dh8, Θ_intra(45°), PSOM on a lattice (labels: neurons "
                          "per dimension)")
    axes[0].set_xlim(0, 20000)
    labelled_curves(table, labels=LABELS, ax=axes[1], title="Fig. 6.11b: the same, log-log")
    fig.tight_layout()
    return fig


PROTOCOL = Protocol(
    id="fig-6.11",
    title="PSOM on a lattice: the decomposition's error falls much faster with the samples",
    thesis_ref="Fig. 6.11, section 6.3.1 (l. 2762-2800)",
    **LATTICE,
    claims=(
        Claim("decomposition-more-precise", "the mean prediction error of the estimate using the "
              "decomposition decreases much quicker compared to the estimate of the single "
              "network", "at every sample count of the decomposition inside the single "
              "network's measured range, the decomposition's mean error is below the single "
              "network's (read off its curve log-log)",
              claims.lower_at_equal_samples(DECOMP, SINGLE), scope="run"),
        Claim("same-error-at-same-k", "(beyond the text: why the ratio of Table 6.1 is 2) a "
              "decomposition into valid partial kinematics loses nothing", "at every k of both "
              "networks the mean errors agree within 0.1 %: the tensor-product interpolant of "
              "k(ξ, μ) = k_ξ(ξ)·k_μ(μ) on the lattice is the product of the parts' "
              "interpolants, so n_d = 2·k^4 samples do what n_s = k^8 do",
              claims.compare(DECOMP, SINGLE, by=("nodes_per_dim",), test="within",
                             factor=1e-3), scope="run", by_identity=IDENTITY),
        Claim("error-falls-with-neurons", "(both curves fall as the neurons per dimension grow)",
              "mean error falls at every step of k", claims.falls_from(0, splits=("intra",))),
        Claim("exact-on-the-lattice", "the weights of the neurons are directly assigned to the "
              "respective output of the forward kinematics", "largest k: mean error below 1 mm "
              "for the decomposition (interpolation between exact nodes)",
              claims.only(DECOMP, claims.level("intra", where={"nodes_per_dim": "max"},
                                               below=1.0)), scope="run"),
    ),
    figure=figure,
    drawers=("protocols.decomposition.scene:draw",),
    thesis_values={"0.3 mm at": "n_s = 390,625 (5^8), n_d = 1,250 (2·5^4)",
                   "4.2 mm at": "n_s = 65,536 (4^8), n_d = 512 (2·4^4)"},
)
