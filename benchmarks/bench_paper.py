"""The paper's comparisons of ribbon-based biharmonic patches with GBS patches.

For DoubleVB.gbs (8-sided vertex blend), threeloops.mlp (multiply connected) and a
CAD vertex blend (box corner with three equal fillets), on the same domain, mesh
and local parameterisations:

* mean curvature spread (interior vertices, discrete mean curvature of the 3D mesh)
  and a fairness energy (discrete Laplacian energy u^T L M^-1 L u over the domain,
  interior rows, per coordinate, relative to the biharmonic patch's);
* responsiveness: displacement of the patch per unit displacement of a control point,
  max and area-mean over the domain, for the middle boundary (row 0) and tangent
  (row 1) control point of every ribbon, averaged;
* blending functions: most negative value, share of the domain where some blending
  function is negative, where the most negative value sits (distance to the boundary
  over the domain size), partition-of-unity error.

    python benchmarks/bench_paper.py [--resolution N] [--markdown]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cq_biharmonic.gbs import GBSPatch  # noqa: E402
from cq_biharmonic.patch import BiharmonicPatch  # noqa: E402
from cq_biharmonic.ribbonfiles import box_corner_ribbons  # noqa: E402

DATA = ROOT / "tests" / "data"
MODELS = {"DoubleVB.gbs": DATA / "DoubleVB.gbs", "threeloops.mlp": DATA / "threeloops.mlp",
          "box corner (CAD vertex blend)": None}


def source(name):
    return MODELS[name] if MODELS[name] is not None else [box_corner_ribbons(10.0)]


def mean_curvature(X: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Signed discrete mean curvature at every vertex of a 3D triangle mesh:
    H n = (1/2) A^-1 (cotangent Laplacian of X), A the barycentric vertex areas, the
    sign from the vertex normal (triangle normals summed)."""
    n = len(X)
    rows, cols, vals = [], [], []
    for c in range(3):
        i, j, k = F[:, c], F[:, (c + 1) % 3], F[:, (c + 2) % 3]
        a, b = X[j] - X[i], X[k] - X[i]
        cot = (a * b).sum(1) / np.maximum(np.linalg.norm(np.cross(a, b), axis=1), 1e-300)
        rows += [j, k, j, k]
        cols += [k, j, j, k]
        vals += [0.5 * cot, 0.5 * cot, -0.5 * cot, -0.5 * cot]
    L = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), (n, n))
    fn = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    area = np.bincount(F.ravel(), np.repeat(0.5 * np.linalg.norm(fn, axis=1) / 3, 3), n)
    vn = np.zeros((n, 3))
    for c in range(3):
        np.add.at(vn, F[:, c], fn)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
    Hn = (L @ X) / (2 * area[:, None])
    return (Hn * vn).sum(1)


def interior_mask(bp: BiharmonicPatch, rings: int = 2) -> np.ndarray:
    F = bp.mesh.F
    near = np.zeros(len(bp.mesh.V), bool)
    near[bp.boundary] = True
    for _ in range(rings):
        near[F[near[F].any(1)].ravel()] = True
    return ~near


def laplacian_energy(bp: BiharmonicPatch, U: np.ndarray) -> float:
    I = bp.solver.interior
    m = bp.M.diagonal()
    LU = (bp.L @ U)[I]
    return float((LU ** 2 / m[I, None]).sum())


def measure(name: str, resolution: int) -> dict:
    t = time.perf_counter()
    bp = BiharmonicPatch(source(name), resolution=resolution)
    gb = GBSPatch(bp)
    Bb, Bg = bp.blending_functions(), gb.blending_functions()
    t = time.perf_counter() - t
    inner = interior_mask(bp)
    area = bp.M.diagonal()
    dist_b = np.min(np.linalg.norm(bp.mesh.V[:, None, :] - bp.mesh.V[bp.boundary][None, ::4], axis=2), axis=1)
    size = np.ptp(bp.mesh.V, axis=0).max()
    idx = bp.control_index()
    mids = {"boundary": [], "tangent": []}
    for k, lp in enumerate(bp.loops):
        for j, r in enumerate(lp):
            nu = r.poles.shape[0]
            mids["boundary"].append(idx.index((k, j, nu // 2, 0)))
            mids["tangent"].append(idx.index((k, j, nu // 2, 1)))
    out = {"model": name, "vertices": len(bp.mesh.V), "seconds": t}
    e_b = laplacian_energy(bp, bp.vertices)
    for tag, U, B in (("biharmonic", bp.vertices, Bb), ("GBS", gb.vertices, Bg)):
        H = mean_curvature(U, bp.mesh.F)[inner]
        row = {"H_std": float(H.std()), "H_p5_p95": float(np.percentile(H, 95) - np.percentile(H, 5)),
               "energy_rel": laplacian_energy(bp, U) / e_b}
        for kind, cs in mids.items():
            a = np.abs(B[:, cs])
            row[f"resp_{kind}_max"] = float(a.max(0).mean())
            row[f"resp_{kind}_mean"] = float(((a * area[:, None]).sum(0) / area.sum()).mean())
        act = bp.active_controls()
        Ba = B[:, act]
        neg = (Ba < -1e-12).any(1)
        i_min = np.unravel_index(np.argmin(Ba), Ba.shape)[0]
        row.update(min=float(Ba.min()), neg_area=float(area[neg].sum() / area.sum()),
                   min_at=float(dist_b[i_min] / size), pu=float(np.abs(B.sum(1) - 1).max()))
        out[tag] = row
    return out


def table(results: list[dict]) -> str:
    head = ("| model | patch | H std | H p95-p5 | Laplacian energy (rel.) | boundary CP: max / mean "
            "| tangent CP: max / mean | min blend | negative area | min at (dist/size) | PU error |")
    lines = [head, "|" + " --- |" * 11]
    for r in results:
        for tag in ("biharmonic", "GBS"):
            x = r[tag]
            lines.append(
                f"| {r['model']} ({r['vertices']} v) | {tag} | {x['H_std']:.4g} | {x['H_p5_p95']:.4g} | "
                f"{x['energy_rel']:.3f} | {x['resp_boundary_max']:.3f} / {x['resp_boundary_mean']:.4f} | "
                f"{x['resp_tangent_max']:.3f} / {x['resp_tangent_mean']:.4f} | {x['min']:.4f} | "
                f"{100 * x['neg_area']:.1f}% | {x['min_at']:.3f} | {x['pu']:.1e} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=3000)
    args = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        results = [measure(name, args.resolution) for name in MODELS]
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
