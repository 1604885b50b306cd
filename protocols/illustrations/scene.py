"""Drawers of the illustrations of chapters 3-4 (Figs. 3.1-4.6), one per scene, from the arrays
of `protocols.illustrations.data` (the first recorded cell that has them). Positions in m; a
surface over a regular grid is a triangle mesh; geometry that does not change is static, a
process (Fig. 4.2, 4.4) is on the `samples` timeline. Each protocol's description states its
scene's entity tree.
"""
from __future__ import annotations

import math

import numpy as np
import rerun as rr

from learners.kbm.basis import joint_polygons
from suite.recording import error_colors, log_control_net, log_robot

from .data import random_chain

GREY, GREEN, RED, BLUE, ORANGE = ([180, 180, 180], [40, 170, 60], [220, 50, 40], [40, 110, 220],
                                  [245, 150, 30])


def _first(cells, artifacts, key):
    for cell in cells:
        art = artifacts.get(cell.index) or {}
        if key in art:
            return cell, art
    return None, None


def grid_triangles(n: int) -> np.ndarray:
    """Triangles of a regular n x n grid of vertices stored row by row: (2 (n-1)^2, 3)."""
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    return np.r_[np.c_[a, a + n, a + 1], np.c_[a + 1, a + n, a + n + 1]]


def log_surface(rec, path, P, color=GREY, alpha=255, colors=None, static=True):
    """A surface given on a regular k x k grid (k² points) as a mesh."""
    P = np.asarray(P, float)
    k = int(round(math.sqrt(len(P))))
    cols = (np.c_[colors, np.full(len(P), alpha)] if colors is not None
            else np.tile([*color, alpha], (len(P), 1)))
    rec.log(path, rr.Mesh3D(vertex_positions=P, triangle_indices=grid_triangles(k),
                            vertex_colors=cols.astype(np.uint8)), static=static)


def _strip(rec, path, P, color, radius=0.002, static=True):
    rec.log(path, rr.LineStrips3D([np.asarray(P, float)], colors=[color], radii=radius),
            static=static)


def draw_psom(rec, protocol, cells, artifacts, table) -> None:
    """psom/torus (true, mesh), psom/surface (the PSOM over the whole configuration space,
    clipped to twice the torus, coloured by error), psom/nodes (the lattice)."""
    _, art = _first(cells, artifacts, "grid")
    if art is None:
        return
    g, nodes = art["grid"], art["nodes"]
    log_surface(rec, "psom/torus", g["truth"], alpha=120)
    lim = 2.0 * np.abs(g["truth"]).max()
    log_surface(rec, "psom/surface", np.clip(g["pred"], -lim, lim),
                colors=error_colors(g["err"], 500.0))
    rec.log("psom/nodes", rr.Points3D(nodes["truth"], radii=0.008, colors=[GREEN]), static=True)


def draw_quartic(rec, protocol, cells, artifacts, table) -> None:
    """quartic/torus, quartic/path (true), quartic/curve (the quartic of the polygon),
    quartic/polygon/{edges,vertices}, quartic/axis_path (one joint moving: a circle)."""
    _, art = _first(cells, artifacts, "quartic")
    if art is None:
        return
    q = art["quartic"]
    log_surface(rec, "quartic/torus", q["surface"], alpha=110)
    _strip(rec, "quartic/path", q["truth"], [20, 20, 20], 0.004)
    _strip(rec, "quartic/curve", q["curve"], ORANGE, 0.002)
    _strip(rec, "quartic/polygon/edges", q["polygon"], RED, 0.0015)
    rec.log("quartic/polygon/vertices", rr.Points3D(q["polygon"], radii=0.008, colors=[RED],
                                                    labels=[f"P{k}" for k in range(5)]), static=True)
    _strip(rec, "quartic/axis_path", q["axis"], BLUE, 0.003)


def draw_nets(rec, protocol, cells, artifacts, table) -> None:
    """nets/dof_<d>/{vertices,polygons} for every chain, nets/dof_2/manifold,
    nets/dof_<d>/robot/... (the random chain at zero)."""
    cell, art = _first(cells, artifacts, "nets_all")
    if art is None:
        return
    for key, net in art["nets_all"].items():
        d = int(key.split("_")[1])
        rec.set_time("samples", sequence=0)
        log_control_net(rec, net["net"], f"nets/{key}")
        if "surface" in net:
            log_surface(rec, f"nets/{key}/manifold", net["surface"], alpha=120)
        log_robot(rec, random_chain(d, int(cell.p.get("chain_seed", 0))), np.zeros(d),
                  f"nets/{key}/robot")
    rec.reset_time()


def draw_subdivision(rec, protocol, cells, artifacts, table) -> None:
    """subdivision/surface, subdivision/net/{vertices,polygons} (green), per sub-net
    subdivision/sub_<k>/{vertices,polygons} (red), sub_<k>/bbox (blue) and sub_<k>/surface."""
    _, art = _first(cells, artifacts, "subdivision")
    if art is None:
        return
    s = art["subdivision"]
    log_surface(rec, "subdivision/surface", s["surface"], alpha=140)
    _net_static(rec, "subdivision/net", s["net"], GREEN, 0.003)
    for k, (S, P) in enumerate(zip(s["subnets"], s["subsurfaces"])):
        _net_static(rec, f"subdivision/sub_{k}", S, RED, 0.0015)
        lo, hi = S.min(axis=0), S.max(axis=0)
        rec.log(f"subdivision/sub_{k}/bbox", rr.Boxes3D(mins=[lo], sizes=[hi - lo], colors=[BLUE],
                                                        radii=0.0008), static=True)
        log_surface(rec, f"subdivision/sub_{k}/surface", P, color=ORANGE, alpha=200)


def _net_static(rec, path, C, color, radius):
    C = np.asarray(C, float)[:, :3]
    d = int(round(math.log(len(C), 3)))
    rec.log(f"{path}/vertices", rr.Points3D(C, radii=2.5 * radius, colors=[color]), static=True)
    rec.log(f"{path}/polygons", rr.LineStrips3D(C[joint_polygons(d)], colors=[color], radii=radius),
            static=True)


def draw_spline(rec, protocol, cells, artifacts, table) -> None:
    """circle/segment_<k> (the learned circle by spline segment), circle/control_points (c_i),
    circle/segment_ends (tangent points), circle/polygons (each segment's control polygon)."""
    _, art = _first(cells, artifacts, "spline")
    if art is None:
        return
    s = art["spline"]
    colors = [BLUE, ORANGE, GREEN]
    order = np.argsort(s["theta"])
    for k in range(3):
        sel = order[s["segment"][order] == k]
        rec.log(f"circle/segment_{k}", rr.Points3D(s["curve"][sel], radii=0.002, colors=[colors[k]]),
                static=True)
    c, t = s["c"], s["tangent_points"]
    rec.log("circle/control_points", rr.Points3D(c, radii=0.008, colors=[[20, 20, 20]],
                                                 labels=["c0", "c1", "c2"]), static=True)
    rec.log("circle/segment_ends", rr.Points3D(t, radii=0.006, colors=[RED]), static=True)
    rec.log("circle/polygons", rr.LineStrips3D([[t[(k - 1) % 3], c[k], t[k]] for k in range(3)],
                                               colors=colors, radii=0.0015), static=True)


def draw_frames(rec, protocol, cells, artifacts, table) -> None:
    """frames/torus, frames/learned/{x,y,z} (axes of the frames from the matrix outputs),
    frames/true/{x,y,z}, frames/derivative/{x,y,z} (from the position outputs' partial
    derivatives, up to the constant C of section 3.2.1)."""
    _, art = _first(cells, artifacts, "frames")
    if art is None:
        return
    f = art["frames"]
    log_surface(rec, "frames/torus", f["surface"], alpha=110)
    axes_colors = ([230, 40, 40], [40, 200, 60], [40, 90, 230])
    for name, R, length in (("learned", f["R"], 0.04), ("true", f["R_true"], 0.03),
                            ("derivative", f["R_deriv"], 0.025)):
        for axis, label in enumerate("xyz"):
            rec.log(f"frames/{name}/{label}", rr.Arrows3D(origins=f["pos"], vectors=R[:, :, axis] * length,
                                                          colors=[axes_colors[axis]],
                                                          radii=0.0015 if name == "learned" else 0.0008),
                    static=True)


def draw_coriolis(rec, protocol, cells, artifacts, table) -> None:
    """coriolis/truth and coriolis/dbm: the surfaces (θ2, θ3, c) in (rad, rad, N·m·s²);
    coriolis/quadratic: the best rational quadratic KBM's surface, coloured by its residual."""
    _, art = _first(cells, artifacts, "coriolis")
    if art is None:
        return
    c = art["coriolis"]
    X = np.asarray(c["X"])
    log_surface(rec, "coriolis/truth", np.c_[X, c["truth"]], alpha=120)
    log_surface(rec, "coriolis/dbm", np.c_[X, c["pred"]], color=ORANGE, alpha=220)
    res = np.abs(np.asarray(c["quadratic"]) - c["truth"])
    log_surface(rec, "coriolis/quadratic", np.c_[X, c["quadratic"]],
                colors=error_colors(res, float(res.max())), alpha=200)


def _trace_frames(art, key):
    marks = np.asarray(art[key]["marks"] if "marks" in art[key] else [0, 1])
    G = len(np.asarray(art[key]["X"]))
    return marks, np.asarray(art["trace_pred"]).reshape(len(marks), G, 3)


def draw_torus(rec, protocol, cells, artifacts, table) -> None:
    """torus/truth (static), torus/learned: the δ-rule's surface after each traced number of
    samples (timeline `samples`)."""
    _, art = _first(cells, artifacts, "torus")
    if art is None or "trace_pred" not in art:
        return
    log_surface(rec, "torus/truth", art["torus"]["truth"], alpha=90)
    marks, pred = _trace_frames(art, "torus")
    for m, P in zip(marks, pred):
        rec.set_time("samples", sequence=int(m))
        log_surface(rec, "torus/learned", P, color=ORANGE, alpha=230, static=False)
    rec.reset_time()


def draw_adaptation(rec, protocol, cells, artifacts, table) -> None:
    """adaptation/new_workspace (the doubled last link, transparent, static),
    adaptation/old_workspace (static), adaptation/sample (the one sample), adaptation/model: the
    model before (samples = 0) and after the update (samples = 1)."""
    _, art = _first(cells, artifacts, "adaptation")
    if art is None or "trace_pred" not in art:
        return
    a = art["adaptation"]
    log_surface(rec, "adaptation/new_workspace", a["new_truth"], color=BLUE, alpha=60)
    log_surface(rec, "adaptation/old_workspace", a["old_truth"], alpha=60)
    rec.log("adaptation/sample", rr.Points3D(a["sample_x"], radii=0.012, colors=[RED]), static=True)
    marks, pred = _trace_frames(art, "adaptation")
    for m, P in zip(marks, pred):
        rec.set_time("samples", sequence=int(m))
        log_surface(rec, "adaptation/model", P, color=ORANGE, alpha=220, static=False)
    rec.reset_time()


def draw_linear_init(rec, protocol, cells, artifacts, table) -> None:
    """linear_init/net/{vertices,polygons} (Alg. 8 from the first d + 1 samples),
    linear_init/exact/{vertices,polygons}, linear_init/first_samples, linear_init/train."""
    _, art = _first(cells, artifacts, "linear_init")
    if art is None:
        return
    li = art["linear_init"]
    _net_static(rec, "linear_init/net", li["net"], ORANGE, 0.0015)
    _net_static(rec, "linear_init/exact", li["exact"], GREY, 0.001)
    rec.log("linear_init/first_samples", rr.Points3D(li["first"], radii=0.01, colors=[RED]),
            static=True)
    rec.log("linear_init/train", rr.Points3D(li["train"], radii=0.003, colors=[[90, 180, 230]]),
            static=True)


def draw_triangles(rec, protocol, cells, artifacts, table) -> None:
    """triangles/isosceles (green, the 3^d - 2^d of Eq. 4.11), triangles/asymmetric (blue),
    triangles/vertices."""
    _, art = _first(cells, artifacts, "triangles")
    if art is None:
        return
    t = art["triangles"]
    C = np.asarray(t["net"])[:, :3]
    iso = np.asarray(t["isosceles"], bool)
    loops = C[np.c_[t["tri"], t["tri"][:, :1]]]
    rec.log("triangles/isosceles", rr.LineStrips3D(loops[iso], colors=[GREEN], radii=0.0015),
            static=True)
    rec.log("triangles/asymmetric", rr.LineStrips3D(loops[~iso], colors=[BLUE], radii=0.002),
            static=True)
    rec.log("triangles/vertices", rr.Points3D(C, radii=0.005, colors=[[20, 20, 20]]), static=True)
