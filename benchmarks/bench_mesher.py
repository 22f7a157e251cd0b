"""The two meshers side by side: Triangle and the package's own "scipy" mesher.

* samples: every sample hole of ``cq_biharmonic.app.samples`` filled at the defaults
  with each mesher (``core.mesh.MESHER``): mesh vertices, smallest mesh angle, mesh
  time, and the fill report's largest gap and normal angle (needs CadQuery);
* sizes: the unit disc with a hole, boundary sampled at the interior spacing, at
  growing ``default_max_area`` targets: vertices, time and smallest angle;
* occt: OCCT's own mesher (BRepMesh_IncrementalMesh) on the planar face of a disc
  with a hole, built from the same polylines, at several settings: it keeps the
  boundary points but adds no interior point on a plane, so it cannot serve.

    python benchmarks/bench_mesher.py                   # all three
    python benchmarks/bench_mesher.py sizes --sizes 1500,20000,200000
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from cq_biharmonic.core import mesh


def circle(n: int, r: float = 1.0, c=(0.0, 0.0), cw: bool = False) -> np.ndarray:
    """(n, 2) points on a circle, counter-clockwise unless cw."""
    t = 2 * np.pi * np.arange(n) / n
    P = np.asarray(c) + r * np.column_stack([np.cos(t), np.sin(t)])
    return P[::-1].copy() if cw else P


def min_angle(V: np.ndarray, F: np.ndarray) -> float:
    """Smallest angle (degrees) of the triangles F (#F, 3) over V (#V, 2)."""
    out = []
    for c in range(3):
        a, b = V[F[:, (c + 1) % 3]] - V[F[:, c]], V[F[:, (c + 2) % 3]] - V[F[:, c]]
        cos = np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return float(np.min(out))


def samples() -> None:
    """Fill every sample hole with each mesher and print the figures."""
    from cq_biharmonic import fill_holes
    from cq_biharmonic.app import samples as smp
    from cq_biharmonic.core import patch

    real, seen = patch.triangulate, []

    def spy(loops, **kw):
        t0 = time.perf_counter()
        m = real(loops, **kw)
        seen.append((len(m.V), min_angle(m.V, m.F), time.perf_counter() - t0))
        return m

    patch.triangulate = spy
    print("| case | mesher | vertices | min angle [deg] | mesh [s] | gap | angle [deg] | ok |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for build in smp.SAMPLES:
        s = build()
        for name in mesh.MESHERS:
            mesh.MESHER, seen[:] = name, []
            r = fill_holes(s.shell, s.holes).report
            v = " + ".join(str(x[0]) for x in seen)
            a = min(x[1] for x in seen)
            t = sum(x[2] for x in seen)
            print(f"| {s.name} | {name} | {v} | {a:.1f} | {t:.3f} | {r.max_gap:.1e} | "
                  f"{r.max_angle_deg:.5f} | {'yes' if r.ok else 'no'} |")
    patch.triangulate = real


def sizes(targets: list[int]) -> None:
    """Mesh a disc with a hole at growing vertex targets with each mesher."""
    for target in targets:
        nb = int(np.sqrt(4 * np.pi * target))
        loops = [circle(nb), circle(nb // 4, 0.25, (0.3, 0.1), cw=True)]
        a = mesh.default_max_area(loops, target)
        for name in mesh.MESHERS:
            t0 = time.perf_counter()
            m = mesh.triangulate(loops, max_area=a, mesher=name)
            print(f"target {target:7d} {name:8s}: {len(m.V):7d} vertices in "
                  f"{time.perf_counter() - t0:6.2f} s, smallest angle {min_angle(m.V, m.F):.1f} deg")


def occt() -> None:
    """BRepMesh on the planar face of a disc with a hole, at several settings."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.BRepTools import BRepTools
    from OCP.gp import gp_Pnt
    from OCP.IMeshTools import IMeshTools_MeshAlgoType, IMeshTools_Parameters
    from OCP.TopLoc import TopLoc_Location

    loops = [circle(64), circle(16, 0.2, (0.4, 0.0), cw=True)]
    wires = []
    for P in loops:
        mp = BRepBuilderAPI_MakePolygon()
        for x, y in P:
            mp.Add(gp_Pnt(float(x), float(y), 0.0))
        mp.Close()
        wires.append(mp.Wire())
    mf = BRepBuilderAPI_MakeFace(wires[0], True)
    mf.Add(wires[1])
    face = mf.Face()
    for algo in ("Watson", "Delabella"):
        for defl in (1e-2, 1e-4):
            p = IMeshTools_Parameters()
            p.Deflection = p.DeflectionInterior = defl
            p.Angle = p.AngleInterior = 0.1
            p.InternalVerticesMode = p.ControlSurfaceDeflection = True
            p.EnableControlSurfaceDeflectionAllSurfaces = True
            p.MeshAlgo = getattr(IMeshTools_MeshAlgoType, f"IMeshTools_MeshAlgoType_{algo}")
            BRepTools.Clean_s(face)
            BRepMesh_IncrementalMesh(face, p)
            T = BRep_Tool.Triangulation_s(face, TopLoc_Location())
            V = np.array([[T.Node(i).X(), T.Node(i).Y()] for i in range(1, T.NbNodes() + 1)])
            F = np.array([[T.Triangle(i).Value(j) - 1 for j in (1, 2, 3)] for i in range(1, T.NbTriangles() + 1)])
            kept = all(np.min(np.linalg.norm(V - b, axis=1)) < 1e-12 for b in np.vstack(loops))
            print(f"BRepMesh {algo} deflection {defl:g}: {len(V)} nodes for {len(np.vstack(loops))} boundary "
                  f"points (all kept: {kept}), {len(F)} triangles, smallest angle {min_angle(V, F):.1f} deg")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="*", help="samples, sizes and/or occt (default: all three)")
    ap.add_argument("--sizes", default="1500,20000,100000")
    args = ap.parse_args()
    args.what = args.what or ["samples", "sizes", "occt"]
    if "samples" in args.what:
        samples()
    if "sizes" in args.what:
        sizes([int(x) for x in args.sizes.split(",")])
    if "occt" in args.what:
        occt()


if __name__ == "__main__":
    main()
