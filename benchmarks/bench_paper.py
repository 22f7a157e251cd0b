"""The paper's comparisons of ribbon-based biharmonic patches with GBS patches.

For DoubleVB.gbs (8-sided vertex blend), threeloops.mlp (multiply connected) and a
CAD vertex blend (box corner with three equal fillets), on the same domain, mesh
and local parameterisations:

* mean curvature spread (interior vertices, discrete mean curvature of the 3D mesh)
  and a fairness energy (discrete Laplacian energy u^T L M^-1 L u over the domain,
  interior rows, per coordinate, relative to the biharmonic patch's);
* responsiveness (a table of its own): for every control point of row 0 (boundary)
  and row 1 (tangent) of every ribbon, the displacement of the patch surface per unit
  displacement of that control point -- |B_c(x)|, the patch being linear in its
  control points -- as its maximum over the patch and its area-weighted RMS (lumped
  domain areas, the same for both patch kinds), summarised by the mean and the maximum
  over the control points of each kind.  Coincident poles of neighbouring ribbons (the
  shared corners, and GBS's shared twist columns) are one control point: their blending
  functions are summed.  A control point that is row 0 of any ribbon counts as a
  boundary point.  The paper's claim is "biharmonic patches are less responsive to
  control point movements than GBS patches"; the table says per model and figure
  whether the biharmonic figure is the smaller;
* blending functions: most negative value, share of the domain where some blending
  function is negative, where the most negative value sits (distance to the boundary
  over the domain size), partition-of-unity error.

* to_face: the trimmed B-spline faces of both patch kinds, their time, their gap
  (over the model size) and normal angle to the ribbons, measured independently by
  OCCT point projection onto the face's surface along every side, and their distance
  from the patch's own mesh points.

    python benchmarks/bench_paper.py [--resolution N] [--no-face] [--figures DIR]

``--figures DIR`` also writes the paper's figures 1-3 into DIR
(``examples/paper_figures.py``), so one command gives the tables and the figures.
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

from cq_biharmonic.patches.gbs import GBSPatch  # noqa: E402
from cq_biharmonic.patches.patch import BiharmonicPatch  # noqa: E402
from cq_biharmonic.patches.ribbonfiles import box_corner_ribbons  # noqa: E402

DATA = ROOT / "tests" / "data"
MODELS = {"DoubleVB.gbs": DATA / "DoubleVB.gbs", "threeloops.mlp": DATA / "threeloops.mlp",
          "box corner (CAD vertex blend)": None}


#: to_face is also measured on patch-1.mgbs, whose corners are not twist compatible
FACE_MODELS = [*MODELS, "patch-1.mgbs (twist-incompatible corners)"]


def source(name):
    if name.startswith("patch-1.mgbs"):
        return DATA / "patch-1.mgbs"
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
    out = {"model": name, "vertices": len(bp.mesh.V), "seconds": t}
    e_b = laplacian_energy(bp, bp.vertices)
    for tag, U, B in (("biharmonic", bp.vertices, Bb), ("GBS", gb.vertices, Bg)):
        H = mean_curvature(U, bp.mesh.F)[inner]
        row = {"H_std": float(H.std()), "H_p5_p95": float(np.percentile(H, 95) - np.percentile(H, 5)),
               "energy_rel": laplacian_energy(bp, U) / e_b}
        row["resp"] = responsiveness(bp, B)
        act = bp.active_controls()
        Ba = B[:, act]
        neg = (Ba < -1e-12).any(1)
        i_min = np.unravel_index(np.argmin(Ba), Ba.shape)[0]
        row.update(min=float(Ba.min()), neg_area=float(area[neg].sum() / area.sum()),
                   min_at=float(dist_b[i_min] / size), pu=float(np.abs(B.sum(1) - 1).max()))
        out[tag] = row
    return out


def control_groups(bp: BiharmonicPatch, rel_tol: float = 1e-6) -> list[tuple[str, np.ndarray]]:
    """The patch's control points as a designer moves them: the active poles (rows 0 and 1)
    of all ribbons, poles within rel_tol of the model size of each other merged into one.

    Returns per control point (kind, columns (#copies,) into the control numbering), kind
    "boundary" if any copy is a row-0 pole, else "tangent"."""
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree
    idx = bp.control_index()
    act = np.array([c for c, (*_, r) in enumerate(idx) if r < 2])
    P = bp.control_points()[act]
    tol = rel_tol * float(np.ptp(P, axis=0).max())
    pairs = np.array(sorted(cKDTree(P).query_pairs(tol)), int).reshape(-1, 2)
    G = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (len(act), len(act)))
    n, lab = connected_components(G, directed=False)
    out = []
    for g in range(n):
        cols = act[lab == g]
        kind = "boundary" if any(idx[c][3] == 0 for c in cols) else "tangent"
        out.append((kind, cols))
    return out


def responsiveness(bp: BiharmonicPatch, B: np.ndarray) -> dict:
    """Per kind of control point ("boundary", "tangent"): the surface displacement per unit
    control point displacement, |sum of the copies' blending functions| at the mesh
    vertices (B: #V by #controls), as (max over the patch, area-weighted RMS) per control
    point, summarised: {kind: {"n", "max_mean", "max_max", "rms_mean", "rms_max"}}."""
    area = bp.M.diagonal()
    per: dict[str, list[tuple[float, float]]] = {"boundary": [], "tangent": []}
    for kind, cols in control_groups(bp):
        d = np.abs(B[:, cols].sum(axis=1))
        per[kind].append((float(d.max()), float(np.sqrt((area * d ** 2).sum() / area.sum()))))
    out = {}
    for kind, v in per.items():
        a = np.array(v)
        out[kind] = dict(n=len(a), max_mean=float(a[:, 0].mean()), max_max=float(a[:, 0].max()),
                         rms_mean=float(a[:, 1].mean()), rms_max=float(a[:, 1].max()))
    return out


def table(results: list[dict]) -> str:
    head = ("| model | patch | H std | H p95-p5 | Laplacian energy (rel.) "
            "| min blend | negative area | min at (dist/size) | PU error |")
    lines = [head, "|" + " --- |" * 9]
    for r in results:
        for tag in ("biharmonic", "GBS"):
            x = r[tag]
            lines.append(
                f"| {r['model']} ({r['vertices']} v) | {tag} | {x['H_std']:.4g} | {x['H_p5_p95']:.4g} | "
                f"{x['energy_rel']:.3f} | {x['min']:.4f} | "
                f"{100 * x['neg_area']:.1f}% | {x['min_at']:.3f} | {x['pu']:.1e} |")
    return "\n".join(lines)


def responsiveness_table(results: list[dict]) -> str:
    """Per model, kind of control point and figure: biharmonic, GBS, their ratio, and
    whether the paper's claim (biharmonic less responsive) holds for that figure."""
    head = ("| model | control points | figure (over the control points) | biharmonic | GBS "
            "| biharmonic / GBS | less responsive? |")
    lines = [head, "|" + " --- |" * 7]
    names = {"max_mean": "max over the patch, mean", "max_max": "max over the patch, max",
             "rms_mean": "area RMS, mean", "rms_max": "area RMS, max"}
    for r in results:
        for kind in ("boundary", "tangent"):
            b, g = r["biharmonic"]["resp"][kind], r["GBS"]["resp"][kind]
            for key, label in names.items():
                ratio = b[key] / g[key]
                verdict = "yes" if ratio < 0.99 else ("no" if ratio > 1.01 else "equal (within 1%)")
                lines.append(f"| {r['model']} | {kind} ({b['n']}) | {label} | {b[key]:.4f} | {g[key]:.4f} "
                             f"| {ratio:.3f} | {verdict} |")
    lines.append("")
    for r in results:
        said = []
        for kind in ("boundary", "tangent"):
            b, g = r["biharmonic"]["resp"][kind], r["GBS"]["resp"][kind]
            less = sum(b[k] < 0.99 * g[k] for k in names)
            more = sum(b[k] > 1.01 * g[k] for k in names)
            said.append(f"{kind} points: less responsive in {less} of {len(names)} figures, "
                        f"more in {more}")
        lines.append(f"- {r['model']}: biharmonic vs GBS, " + "; ".join(said) + ".")
    return "\n".join(lines)


def face_figures(name: str, resolution: int, kind: str = "biharmonic") -> dict:
    """to_face of the biharmonic or the GBS patch: seconds, the gap (over the model size)
    and normal angle (degrees) to the ribbons at 101 points along every side, and the
    median and largest distance (over the model size) from the patch's own points at
    the mesh's interior vertices to the face, all by OCCT projection."""
    from OCP.BRep import BRep_Tool
    from OCP.Extrema import Extrema_ExtAlgo
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.GeomLProp import GeomLProp_SLProps
    from OCP.gp import gp_Pnt

    from cq_biharmonic.occt.compat import static
    bp = BiharmonicPatch(source(name), resolution=resolution)
    patch = bp if kind == "biharmonic" else GBSPatch(bp)
    t = time.perf_counter()
    face, rep = patch.to_face()
    t = time.perf_counter() - t
    surf = static(BRep_Tool, "Surface")(face)
    s = np.linspace(0.0, 1.0, 101)
    X = np.vstack([r.evaluate(s)[0] for lp in bp.loops for r in lp])
    size = float(np.ptp(X, axis=0).max())
    gap = ang = 0.0
    # both extrema algorithms (the gradient one now and then stops short of the foot point),
    # the nearer foot point kept
    projectors = []
    for algo in (Extrema_ExtAlgo.Extrema_ExtAlgo_Grad, Extrema_ExtAlgo.Extrema_ExtAlgo_Tree):
        pr = GeomAPI_ProjectPointOnSurf()
        pr.Init(surf, *surf.Bounds(), algo)
        projectors.append(pr)
    for lp in bp.loops:
        for r in lp:
            Xs, Rs, Rh = r.evaluate(s)
            nr = np.cross(Rs, Rh)
            nr /= np.linalg.norm(nr, axis=1, keepdims=True)
            for x, n in zip(Xs, nr):
                found = []
                for pr in projectors:
                    pr.Perform(gp_Pnt(*x))
                    if pr.NbPoints():
                        found.append((pr.LowerDistance(), pr.LowerDistanceParameters()))
                dist, (u, v) = min(found, key=lambda f: f[0])
                gap = max(gap, dist)
                d = GeomLProp_SLProps(surf, u, v, 1, 1e-9).Normal()
                ang = max(ang, float(np.degrees(np.arccos(min(1.0, abs(n @ [d.X(), d.Y(), d.Z()]))))))
    inner = np.setdiff1d(np.arange(len(bp.mesh.V)), bp.boundary)
    dev = []
    for x in patch.vertices[inner]:
        projectors[1].Perform(gp_Pnt(*x))
        dev.append(projectors[1].LowerDistance() if projectors[1].NbPoints() else np.inf)
    dev = np.array(dev) / size
    return dict(model=name, kind=kind, seconds=t, gap_rel=gap / size, angle=ang, valid=rep.valid,
                cells=rep.fit.cells, dev_median=float(np.median(dev)), dev_max=float(dev.max()))


def face_table(rows: list[dict]) -> str:
    lines = ["| model | patch | to_face (s) | gap / model size | normal angle (deg) | BRepCheck | knot spans "
             "| face from the patch's points / model size: median, max |",
             "|" + " --- |" * 8]
    for r in rows:
        lines.append(f"| {r['model']} | {r['kind']} | {r['seconds']:.2f} | {r['gap_rel']:.1e} | {r['angle']:.4f} | "
                     f"{'valid' if r['valid'] else 'INVALID'} | {r['cells'][0]} x {r['cells'][1]} | "
                     f"{r['dev_median']:.1e}, {r['dev_max']:.1e} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=3000)
    ap.add_argument("--face-resolution", type=int, default=1500,
                    help="mesh resolution of the patches turned into faces (to_face's default use)")
    ap.add_argument("--no-face", action="store_true", help="skip the to_face table")
    ap.add_argument("--figures", metavar="DIR",
                    help="also write the paper's figures 1-3 (examples/paper_figures.py) into DIR")
    args = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        results = [measure(name, args.resolution) for name in MODELS]
    print(table(results))
    print()
    print("Responsiveness: surface displacement per unit control point displacement")
    print()
    print(responsiveness_table(results))
    if not args.no_face:
        print()
        print(f"to_face (resolution {args.face_resolution}; bars: gap 1e-7 of the model size, 0.01 deg)")
        print()
        print(face_table([face_figures(name, args.face_resolution, kind) for name in FACE_MODELS
                          for kind in ("biharmonic", "GBS")]))
    if args.figures:
        import importlib.util
        spec = importlib.util.spec_from_file_location(
            "paper_figures", Path(__file__).resolve().parents[1] / "examples" / "paper_figures.py")
        figures = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(figures)
        print()
        print("Figures:")
        figures.main(["--out-dir", args.figures])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
