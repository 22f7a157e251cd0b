"""Figures 1-3 of the paper: GBS vs ribbon-based biharmonic patches.

    python examples/paper_figures.py [--out-dir DIR] [--resolution N]

fig1_vertex_blend.png   DoubleVB.gbs: input ribbons, GBS patch, biharmonic patch (mean curvature)
fig2_multiloop.png      threeloops.mlp: the same for a multiply connected patch
fig3_blending.png       blending functions of a boundary and a tangent control point on the
                        domain, GBS and biharmonic; yellow where negative
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from cq_biharmonic.patches.gbs import GBSPatch  # noqa: E402
from cq_biharmonic.patches.patch import BiharmonicPatch  # noqa: E402

from bench_paper import interior_mask, mean_curvature  # noqa: E402

DATA = ROOT / "tests" / "data"


def _axes_equal(ax, X):
    c = 0.5 * (X.max(0) + X.min(0))
    r = 0.5 * np.ptp(X, axis=0).max()
    ax.set_xlim(c[0] - r, c[0] + r); ax.set_ylim(c[1] - r, c[1] + r); ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_axis_off()


def _ribbons(ax, bp):
    for lp in bp.loops:
        for r in lp:
            s = np.linspace(0, 1, 40)
            X, _, Rh = r.evaluate(s)
            ax.plot(*X.T, color="k", lw=1.2)
            P = r.poles
            for i in range(P.shape[0]):
                ax.plot(*P[i, :2].T, color="tab:blue", lw=0.6)
            for rr in range(min(2, P.shape[1])):
                ax.plot(*P[:, rr].T, color="tab:blue", lw=0.6, marker=".", ms=3)
            # the ribbon strip R(s, h) for h in [0, 0.25] (first-order)
            for h in (0.25,):
                ax.plot(*(X + h * Rh).T, color="tab:orange", lw=0.6)
    _axes_equal(ax, bp.vertices)


def _surface(ax, U, F, H, lim, view):
    tri = U[F]
    Hf = np.clip(H[F].mean(1), -lim, lim)
    cols = plt.cm.coolwarm((Hf + lim) / (2 * lim))
    ax.add_collection3d(Poly3DCollection(tri, facecolors=cols, edgecolors="none"))
    _axes_equal(ax, U)
    ax.view_init(*view)


def comparison(name, path, out, resolution, view):
    bp = BiharmonicPatch(path, resolution=resolution)
    gb = GBSPatch(bp)
    Hb = mean_curvature(bp.vertices, bp.mesh.F)
    Hg = mean_curvature(gb.vertices, bp.mesh.F)
    inner = interior_mask(bp)
    lim = np.percentile(np.abs(np.concatenate((Hb[inner], Hg[inner]))), 95)
    # boundary vertices carry no curvature estimate: give them their neighbours' scale
    Hb[~inner] = np.clip(Hb[~inner], -lim, lim)
    Hg[~inner] = np.clip(Hg[~inner], -lim, lim)
    fig = plt.figure(figsize=(15, 5))
    ax = fig.add_subplot(1, 3, 1, projection="3d"); _ribbons(ax, bp); ax.view_init(*view)
    ax.set_title("(a) input ribbons")
    ax = fig.add_subplot(1, 3, 2, projection="3d"); _surface(ax, gb.vertices, bp.mesh.F, Hg, lim, view)
    ax.set_title(f"(b) GBS patch  (H std {Hg[inner].std():.3g})")
    ax = fig.add_subplot(1, 3, 3, projection="3d"); _surface(ax, bp.vertices, bp.mesh.F, Hb, lim, view)
    ax.set_title(f"(c) biharmonic patch  (H std {Hb[inner].std():.3g})")
    sm = plt.cm.ScalarMappable(cmap="coolwarm", norm=plt.Normalize(-lim, lim))
    fig.colorbar(sm, ax=fig.axes, shrink=0.6, label="mean curvature")
    fig.suptitle(f"{name}: colours indicate mean curvature")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return bp, gb


def blending(bp, gb, out):
    idx = bp.control_index()
    r0 = bp.loops[0][0]
    nu = r0.poles.shape[0]
    cb, ct = idx.index((0, 0, nu // 2, 0)), idx.index((0, 0, nu // 2, 1))
    V, F = bp.mesh.V, bp.mesh.F
    fig, axs = plt.subplots(2, 2, figsize=(11, 10))
    for ax, (title, B) in zip(axs.ravel(), (("(a) GBS (boundary CP)", gb.blending_functions()[:, cb]),
                                          ("(b) GBS (tangent CP)", gb.blending_functions()[:, ct]),
                                          ("(c) Biharmonic (boundary CP)", bp.blending_functions()[:, cb]),
                                          ("(d) Biharmonic (tangent CP)", bp.blending_functions()[:, ct]))):
        top = max(B.max(), 1e-9)
        levels = np.linspace(0, top, 12)
        ax.tricontourf(V[:, 0], V[:, 1], F, B, levels=levels, cmap="Blues")
        ax.tricontour(V[:, 0], V[:, 1], F, B, levels=levels, colors="k", linewidths=0.3)
        if B.min() < 0:
            ax.tricontourf(V[:, 0], V[:, 1], F, B, levels=[B.min() - 1, 0.0],
                           cmap=ListedColormap(["gold"]))
        for lp in bp.mesh.loops:
            P = V[np.r_[lp, lp[:1]]]
            ax.plot(*P.T, "k", lw=1)
        ax.set_aspect("equal"); ax.set_axis_off()
        ax.set_title(f"{title}: min {B.min():.3g}, max {B.max():.3g}")
    fig.suptitle("Blending function level sets on the domain (ribbon 0, middle column); yellow: negative")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default=".")
    ap.add_argument("--resolution", type=int, default=4000)
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    bp, gb = comparison("DoubleVB.gbs (vertex blend)", DATA / "DoubleVB.gbs", out / "fig1_vertex_blend.png",
                        a.resolution, (35, -60))
    comparison("threeloops.mlp (multiply connected)", DATA / "threeloops.mlp", out / "fig2_multiloop.png",
               a.resolution, (40, -70))
    blending(bp, gb, out / "fig3_blending.png")
    for f in ("fig1_vertex_blend.png", "fig2_multiloop.png", "fig3_blending.png"):
        print(out / f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
