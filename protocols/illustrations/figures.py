"""Figures of the illustrations of chapters 3-4 (thesis Figs. 3.1-4.6), drawn from the arrays
that `protocols.illustrations.data` keeps (artifacts.npz) and the results table. Lengths in mm,
angles in degrees."""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # figures are files, drawn without a display (as in suite.plotting)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from suite.table import ok_rows  # noqa: E402

MM = 1000.0
JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")


def _ax3d(fig, *pos, title=""):
    ax = fig.add_subplot(*pos, projection="3d")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def _equal(ax, P):
    P = np.asarray(P) * MM
    lo, hi = P.min(axis=0), P.max(axis=0)
    c, r = (lo + hi) / 2, (hi - lo).max() / 2
    for set_lim, ci in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), c):
        set_lim(ci - r, ci + r)


def _grid_shape(P):
    k = int(round(math.sqrt(len(P))))
    return [np.asarray(P)[:, i].reshape(k, k) * MM for i in range(3)]


def _wire(ax, P, **kw):
    X, Y, Z = _grid_shape(P)
    ax.plot_wireframe(X, Y, Z, **{"color": "0.6", "lw": 0.4, **kw})


def _net(ax, C, n_dof=None, labels=False, colors=JOINT_COLORS, lw=1.0):
    """Vertices and every joint's control polygons of a KBM net (joint j at stride 3**j)."""
    # imported here: the protocols import this module at discovery (`bodyschema list`), which
    # would otherwise load the learners (scikit-learn, numba) to list ids
    from learners.kbm.basis import index_table, joint_polygons

    C = np.asarray(C)[:, :3] * MM
    d = n_dof or int(round(math.log(len(C), 3)))
    polys = joint_polygons(d)
    per = len(polys) // d
    for k, poly in enumerate(polys):
        ax.plot(*C[poly].T, color=colors[(k // per) % len(colors)], lw=lw)
    ax.scatter(*C.T, color="k", s=8, depthshade=False)
    if labels:
        for i, idx in enumerate(index_table(d)):
            ax.text(*C[i], "".join(map(str, idx)), fontsize=6)


def _suptitle(fig, title):
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


# -- Fig. 3.1 ----------------------------------------------------------------------------------

def psom_extrapolation(grid: dict, nodes: dict, table, *, span_deg: float, title=""):
    """The torus (true, grey wireframe) and the PSOM's surface over the whole configuration
    space clipped to twice the torus's extent, the lattice nodes; beside it the mean error by
    distance from the lattice (rings of the table)."""
    fig = plt.figure(figsize=(12, 5))
    ax = _ax3d(fig, 1, 2, 1, title="PSOM surface (coloured) and the torus (grey)")
    truth, pred = np.asarray(grid["truth"]), np.asarray(grid["pred"])
    _wire(ax, truth)
    lim = np.abs(truth).max() * 2.0
    X, Y, Z = _grid_shape(np.clip(pred, -lim, lim))
    err = np.asarray(grid["err"]).reshape(X.shape)
    ax.plot_surface(X, Y, Z, facecolors=plt.cm.magma_r(np.clip(err / 500.0, 0, 1)), alpha=0.6,
                    lw=0, rstride=1, cstride=1, shade=False)
    ax.scatter(*(np.asarray(nodes["truth"]) * MM).T, color="tab:green", s=12, depthshade=False,
               label="lattice nodes (training)")
    ax.legend(fontsize=8)
    _equal(ax, np.r_[truth, -truth])
    ax2 = fig.add_subplot(1, 2, 2)
    ok = ok_rows(table)
    rings = ok[ok["split"].str.startswith("ring_")].copy()
    rings["deg"] = rings["split"].str.removeprefix("ring_").astype(float)
    inside = ok[ok["split"].isin(["nodes", "intra"])]
    xs = [0.0, span_deg, *rings["deg"]]
    ys = [float(inside[inside["split"] == "nodes"]["mean"].mean()),
          float(inside[inside["split"] == "intra"]["mean"].mean()), *rings["mean"]]
    ax2.semilogy(xs[1:], np.maximum(ys[1:], 1e-12), "o-", color="tab:red", label="mean error")
    ax2.axvline(span_deg, color="0.4", ls=":", lw=1)
    ax2.annotate("lattice border", (span_deg, 0.95), xycoords=("data", "axes fraction"), fontsize=8)
    ax2.set_xlabel("outer bound of the ring max|θ_j| (deg); first point: inside the lattice")
    ax2.set_ylabel("mean position error (mm)")
    ax2.legend(fontsize=8)
    return _suptitle(fig, title)


# -- Fig. 3.8 ----------------------------------------------------------------------------------

def quartic_curve(q: dict, *, title=""):
    """The torus, the true diagonal path, the quartic of the KBM's degree-4 control polygon, the
    polygon itself, and a one-joint path (a circle) for contrast."""
    fig = plt.figure(figsize=(7, 6))
    ax = _ax3d(fig, 1, 1, 1)
    _wire(ax, q["surface"], alpha=0.5)
    ax.plot(*(np.asarray(q["truth"]) * MM).T, color="k", lw=3, label="true path θ = s(1, 1)")
    ax.plot(*(np.asarray(q["curve"]) * MM).T, color="tab:orange", lw=1.2, ls="--",
            label="rational quartic of the control polygon")
    P = np.asarray(q["polygon"]) * MM
    ax.plot(*P.T, "o-", color="tab:red", lw=1, ms=4, label="quartic control polygon (5 vertices)")
    ax.plot(*(np.asarray(q["axis"]) * MM).T, color="tab:blue", lw=1.5, label="θ = s(1, 0): a circle")
    ax.legend(fontsize=7, loc="upper left")
    _equal(ax, q["surface"])
    return _suptitle(fig, title)


# -- Fig. 3.9 ----------------------------------------------------------------------------------

def control_nets(nets: dict, *, title=""):
    """One 3-D panel per net: (a) the 2-DoF net with labels and the manifold, (b) 3 DoF with
    labels, (c) 5 DoF as a point cloud with its net edges."""
    keys = sorted(nets, key=lambda k: int(k.split("_")[1]))
    fig = plt.figure(figsize=(5 * len(keys), 5))
    for n, key in enumerate(keys):
        d = int(key.split("_")[1])
        C = np.asarray(nets[key]["net"])
        ax = _ax3d(fig, 1, len(keys), n + 1, title=f"({'abc'[n]}) {d} DoF, {len(C)} = 3^{d} vertices")
        if "surface" in nets[key]:
            _wire(ax, nets[key]["surface"], alpha=0.4)
        _net(ax, C, d, labels=d <= 3, lw=0.8 if d < 5 else 0.4)
        _equal(ax, C)
    return _suptitle(fig, title)


# -- Fig. 3.10 ---------------------------------------------------------------------------------

def _box_edges(lo, hi):
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
             if bin(a ^ b).count("1") == 1]
    return [corners[[a, b]] for a, b in edges]


def subdivision(s: dict, *, title=""):
    """The original net (green), the sub-nets (red), the bounding boxes (blue) and the surface."""
    fig = plt.figure(figsize=(8, 7))
    ax = _ax3d(fig, 1, 1, 1)
    _wire(ax, s["surface"], alpha=0.6)
    _net(ax, s["net"], 2, colors=("tab:green",), lw=1.5)
    for S in s["subnets"]:
        _net(ax, S, 2, colors=("tab:red",), lw=0.8)
        for e in _box_edges(S.min(axis=0) * MM, S.max(axis=0) * MM):
            ax.plot(*e.T, color="tab:blue", lw=0.5)
    C = np.asarray(s["net"])
    for e in _box_edges(C.min(axis=0) * MM, C.max(axis=0) * MM):
        ax.plot(*e.T, color="tab:blue", lw=0.8, ls="--")
    _equal(ax, C)
    return _suptitle(fig, title)


# -- Fig. 3.11 ---------------------------------------------------------------------------------

def spline_circle(s: dict, *, title=""):
    """The circle coloured by spline segment, the three independent control points c_i (the
    triangle), the tangent points where the segments join, and each segment's control polygon."""
    fig, ax = plt.subplots(figsize=(6, 6))
    c, t = np.asarray(s["c"]) * MM, np.asarray(s["tangent_points"]) * MM
    curve, seg = np.asarray(s["curve"]) * MM, np.asarray(s["segment"])
    colors = ("tab:blue", "tab:orange", "tab:green")
    for k in range(3):
        sel = seg == k
        ax.plot(curve[sel, 0], curve[sel, 1], ".", ms=2, color=colors[k],
                label=f"segment {k} (around c_{k})")
        poly = np.array([t[(k - 1) % 3], c[k], t[k]])
        ax.plot(poly[:, 0], poly[:, 1], "-", color=colors[k], lw=1)
    ax.plot(c[:, 0], c[:, 1], "ks", ms=7, label="c_0, c_1, c_2")
    ax.plot(t[:, 0], t[:, 1], "o", mfc="w", mec="k", ms=6, label="segment ends (c_i + c_i+1)/2")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=10)
    return fig


# -- Fig. 3.14 ---------------------------------------------------------------------------------

def frames(f: dict, *, title="", length_mm=40.0):
    """Frames of the learned manifold (from the matrix outputs; thin black: from the position
    outputs' derivatives, rotated by a constant) on the torus."""
    fig = plt.figure(figsize=(8, 7))
    ax = _ax3d(fig, 1, 1, 1)
    _wire(ax, f["surface"], alpha=0.35)
    pos = np.asarray(f["pos"]) * MM
    R = np.asarray(f["R"])
    for axis, color in enumerate(("tab:red", "tab:green", "tab:blue")):
        ax.quiver(*pos.T, *(R[:, :, axis] * length_mm).T, color=color, lw=0.8)
    _equal(ax, f["surface"])
    return _suptitle(fig, title)


# -- Fig. 3.15 ---------------------------------------------------------------------------------

def coriolis(c: dict, *, title=""):
    """The Coriolis coefficient over (θ2, θ3): true surface, the dynamic KBM's, and the residual
    of the best quadratic KBM."""
    X = np.degrees(np.asarray(c["X"]))
    k = int(round(math.sqrt(len(X))))
    T2, T3 = X[:, 0].reshape(k, k), X[:, 1].reshape(k, k)
    fig = plt.figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(T2, T3, np.asarray(c["pred"]).reshape(k, k), cmap="viridis", alpha=0.8, lw=0)
    ax.plot_wireframe(T2, T3, np.asarray(c["truth"]).reshape(k, k), color="k", lw=0.3)
    ax.set_xlabel("θ2 (deg)")
    ax.set_ylabel("θ3 (deg)")
    ax.set_zlabel("∂²τ1/∂θ̇1∂θ̇2 (N·m·s²)")
    ax.set_title("dynamic KBM (surface) and true (wire)", fontsize=9)
    ax2 = fig.add_subplot(1, 2, 2)
    im = ax2.pcolormesh(T2, T3, (np.asarray(c["quadratic"]) - np.asarray(c["truth"])).reshape(k, k),
                        shading="auto", cmap="coolwarm")
    fig.colorbar(im, ax=ax2, label="quadratic KBM − true (N·m·s²)")
    ax2.set_xlabel("θ2 (deg)")
    ax2.set_ylabel("θ3 (deg)")
    ax2.set_title("residual of the best rational quadratic fit", fontsize=9)
    return _suptitle(fig, title)


# -- Fig. 4.2 ----------------------------------------------------------------------------------

def torus_sequence(torus: dict, trace_pred, *, title=""):
    """The learned surface after each number of samples of the trace, over the true torus."""
    marks = np.asarray(torus["marks"])
    G = len(np.asarray(torus["X"]))
    pred = np.asarray(trace_pred).reshape(len(marks), G, 3)
    cols = min(len(marks), 4)
    rows = int(math.ceil(len(marks) / cols))
    fig = plt.figure(figsize=(4 * cols, 4 * rows))
    for i, m in enumerate(marks):
        ax = _ax3d(fig, rows, cols, i + 1, title=f"{int(m)} samples")
        _wire(ax, torus["truth"], alpha=0.25)
        X, Y, Z = _grid_shape(pred[i])
        ax.plot_surface(X, Y, Z, color="tab:orange", alpha=0.7, lw=0)
        _equal(ax, torus["truth"])
    return _suptitle(fig, title)


# -- Fig. 4.4 ----------------------------------------------------------------------------------

def adaptation(a: dict, trace_pred, *, title=""):
    """Before (left) and after (right) one update with rate 1: the model's surface, the new
    workspace (transparent), the sample."""
    G = len(np.asarray(a["X"]))
    pred = np.asarray(trace_pred).reshape(2, G, 3)
    fig = plt.figure(figsize=(12, 5.5))
    for i, name in enumerate(("before: exact model of the old arm", "after one sample, rate 1")):
        ax = _ax3d(fig, 1, 2, i + 1, title=name)
        _wire(ax, a["new_truth"], alpha=0.2, color="tab:blue")
        X, Y, Z = _grid_shape(pred[i])
        ax.plot_surface(X, Y, Z, color="tab:orange", alpha=0.6, lw=0)
        ax.scatter(*(np.asarray(a["sample_x"]) * MM).T, color="red", s=40, depthshade=False,
                   label="the sample (new arm)")
        ax.legend(fontsize=8)
        _equal(ax, a["new_truth"])
    return _suptitle(fig, title)


# -- Fig. 4.5 ----------------------------------------------------------------------------------

def linear_init(li: dict, table, *, labels: dict, title=""):
    """The Alg. 8 net of the first d + 1 samples (a flat, regular lattice) with those samples and
    the exact net; beside it the δ-rule's error from the linear and the zero start."""
    fig = plt.figure(figsize=(12, 5))
    ax = _ax3d(fig, 1, 2, 1, title="linear initialization (coloured) and exact net (grey)")
    _net(ax, li["exact"], colors=("0.7",), lw=0.5)
    _net(ax, li["net"])
    ax.scatter(*(np.asarray(li["train"]) * MM).T, s=2, color="tab:cyan", alpha=0.3)
    ax.scatter(*(np.asarray(li["first"]) * MM).T, s=40, color="red", depthshade=False,
               label="the d + 1 samples Alg. 8 uses")
    ax.legend(fontsize=8)
    _equal(ax, np.r_[li["exact"][:, :3], li["net"][:, :3]])
    ax2 = fig.add_subplot(1, 2, 2)
    ok = ok_rows(table, "intra")
    for learner, g in ok.groupby("learner"):
        c = g.groupby("n_train")["mean"].mean()
        ax2.loglog(c.index, c.to_numpy(), "o-", label=labels.get(learner, learner))
    ax2.set_xlabel("number of training samples m")
    ax2.set_ylabel("mean position error, intra (mm)")
    ax2.legend(fontsize=8)
    return _suptitle(fig, title)


# -- Fig. 4.6 ----------------------------------------------------------------------------------

def isosceles(t: dict, *, title=""):
    """Every triangle of the net: green the isosceles ones of Eq. 4.11, blue the others."""
    fig = plt.figure(figsize=(8, 7))
    ax = _ax3d(fig, 1, 1, 1)
    C = np.asarray(t["net"])[:, :3] * MM
    for tri, iso in zip(np.asarray(t["tri"]), np.asarray(t["isosceles"])):
        ax.plot(*C[list(tri) + [tri[0]]].T, color="tab:green" if iso else "tab:blue",
                lw=1.2 if iso else 1.6)
    ax.scatter(*C.T, color="k", s=8, depthshade=False)
    n_iso = int(np.asarray(t["isosceles"]).sum())
    ax.plot([], [], color="tab:green", label=f"isosceles, base angle α ({n_iso})")
    ax.plot([], [], color="tab:blue", label=f"asymmetric ({len(t['tri']) - n_iso})")
    ax.legend(fontsize=8)
    _equal(ax, np.asarray(t["net"])[:, :3])
    return _suptitle(fig, title)
