"""Where the time of one fill goes: the pipeline's stages, for holes of different sizes.

    python benchmarks/bench_stages.py [--cases a,b,c] [--repeat N] [--resolution R]

Each stage function of the hole filler is wrapped with a timer for the run (nothing in
the package changes): edge sampling (``occt.hole._sample``), the planar domain
(``core.domain.flatten``), the mesh (``core.mesh.triangulate``), operators
(cotangent Laplacian, masses), the local parameterisations, the factorisation
(``BiharmonicSolver`` construction), pcurves and fit rows (``occt.hole._edge_curves``),
boundary data (``Patch.boundary_derivatives``), the solve, the fit, the OCCT face
(``make_face``), the measurements along the edges (``measure_edges``) and, outside the
hole's fill, sewing and the solid check (``occt.face.assemble``).  Nested stages are
timed once (the factorisation inside the patch's construction is its own row, not
counted in the domain or mesh).  The time left over is "other" (argument checks, the
copy of the input, reports).  The first fill in the process is not timed (imports).

Prints one table per case: stage, seconds (median of the runs), share of the total.

With ``--memory`` it also prints the peak memory of one fill (the first case) at the
default resolution and at 64k mesh vertices (``--memory-resolutions``), each in a fresh
subprocess: the growth of the peak resident set (VmHWM, reset after the sample is built
and one small fill has loaded every module) over the resident set before the fill.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

DEFAULT_CASES = ("sphere_circle", "sphere_pentagon", "box_many_faces")

# (label, module, attribute[, class]) of every stage, in pipeline order
STAGES = [
    ("sampling", "cq_biharmonic.occt.hole", "_sample", None),
    ("domain", "cq_biharmonic.core.patch", "flatten", "_domain"),
    ("mesh", "cq_biharmonic.core.patch", "triangulate", None),
    ("operators", "cq_biharmonic.core.patch", "cotmatrix", None),
    ("operators", "cq_biharmonic.core.patch", "massmatrix", None),
    ("operators", "cq_biharmonic.core.patch", "boundary_mass", None),
    ("parameterisations", "cq_biharmonic.core.patch", "local_parameterizations", None),
    ("factorisation", "cq_biharmonic.core.patch", "BiharmonicSolver", None),
    ("pcurves, fit rows", "cq_biharmonic.occt.hole", "_edge_curves", None),
    ("boundary data", "cq_biharmonic.core.patch", "boundary_derivatives", "Patch"),
    ("solve", "cq_biharmonic.core.patch", "solve", "Patch"),
    ("fit", "cq_biharmonic.core.patch", "fit", "Patch"),
    ("face", "cq_biharmonic.occt.hole", "make_face", None),
    ("checks (edges measured)", "cq_biharmonic.occt.hole", "measure_edges", None),
    ("sewing, solid check", "cq_biharmonic.app.api", "assemble", None),
]


@contextmanager
def timed_stages(acc: dict[str, float]):
    """Wrap every stage with a timer adding to ``acc[label]``; outermost calls only."""
    import importlib
    depth = [0]
    saved = []

    def wrap(label, f):
        def g(*a, **k):
            if depth[0]:
                return f(*a, **k)
            depth[0] += 1
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                acc[label] += time.perf_counter() - t0
                depth[0] -= 1
        return g

    def wrap_nested(label, f):
        """For stages called inside another timed stage (the patch's construction calls
        domain, mesh, operators, parameterisations, factorisation): time them anyway and
        take their time out of the enclosing stage's."""
        def g(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                acc[label] += time.perf_counter() - t0
        return g
    for label, mod, attr, cls in STAGES:
        m = importlib.import_module(mod)
        if cls == "_domain":
            target, name = m._domain, attr
        elif cls is not None:
            target, name = getattr(m, cls), attr
        else:
            target, name = m, attr
        orig = getattr(target, name)
        saved.append((target, name, orig))
        nested = mod == "cq_biharmonic.core.patch" and cls != "Patch"
        setattr(target, name, (wrap_nested if nested else wrap)(label, orig))
    try:
        yield
    finally:
        for target, name, orig in reversed(saved):
            setattr(target, name, orig)


def run_case(name: str, repeat: int, resolution: int) -> tuple[list[tuple[str, float]], float, int]:
    """(per stage its median seconds, median total, mesh vertices) of filling sample ``name``."""
    import warnings

    import cq_biharmonic as cqb
    from cq_biharmonic.app import samples
    s = getattr(samples, name)()
    warnings.simplefilter("ignore")
    cqb.fill_holes(s.shell, s.holes, resolution=resolution)            # imports, caches
    runs: list[dict[str, float]] = []
    totals = []
    verts = 0
    for _ in range(repeat):
        acc: dict[str, float] = defaultdict(float)
        with timed_stages(acc):
            t0 = time.perf_counter()
            res = cqb.fill_holes(s.shell, s.holes, resolution=resolution)
            totals.append(time.perf_counter() - t0)
        verts = sum(h.mesh_vertices for h in res.holes)
        runs.append(acc)
    labels = list(dict.fromkeys(label for label, *_ in STAGES))
    med = [(label, statistics.median(r.get(label, 0.0) for r in runs)) for label in labels]
    return med, statistics.median(totals), verts


def _vm(key: str) -> float:
    """A /proc/self/status figure (VmRSS, VmHWM) in MiB."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024
    raise OSError(f"no {key} in /proc/self/status")


def memory_worker(name: str, resolution: int) -> dict:
    """Peak memory of one fill of sample ``name`` at ``resolution`` (run in a fresh process)."""
    import warnings

    import cq_biharmonic as cqb
    from cq_biharmonic.app import samples
    warnings.simplefilter("ignore")
    s = getattr(samples, name)()
    cqb.fill_holes(s.shell, s.holes, resolution=300)        # load every module first
    with open("/proc/self/clear_refs", "w") as fh:           # reset VmHWM to the current RSS
        fh.write("5")
    before = _vm("VmRSS")
    t0 = time.perf_counter()
    res = cqb.fill_holes(s.shell, s.holes, resolution=resolution)
    seconds = time.perf_counter() - t0
    return dict(resolution=resolution, vertices=sum(h.mesh_vertices for h in res.holes), seconds=seconds,
                before=before, peak=_vm("VmHWM"), ok=bool(res.report.ok))


def memory_table(name: str, resolutions: list[int]) -> str:
    rows = ["| resolution | mesh vertices | time [s] | RSS before [MiB] | peak [MiB] | peak growth [MiB] "
            "| within the bars |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in resolutions:
        out = subprocess.run([sys.executable, __file__, "--memory-worker", f"{name}:{r}"], capture_output=True,
                             text=True, timeout=1800, env=dict(os.environ, OMP_NUM_THREADS="1"))
        if out.returncode != 0:
            rows.append(f"| {r} | failed: {out.stderr.strip().splitlines()[-1:]} | | | | | |")
            continue
        m = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(f"| {m['resolution']} | {m['vertices']} | {m['seconds']:.2f} | {m['before']:.0f} | "
                    f"{m['peak']:.0f} | {m['peak'] - m['before']:.0f} | {'yes' if m['ok'] else 'no'} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES),
                    help="comma-separated sample names (default %(default)s: one edge, five edges, many faces)")
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per case (default %(default)s)")
    ap.add_argument("--resolution", type=int, default=1500, help="fill_holes' resolution (default %(default)s)")
    ap.add_argument("--memory", action="store_true", help="also the peak memory of one fill of the first case")
    ap.add_argument("--memory-resolutions", default="1500,64000",
                    help="resolutions for --memory (default %(default)s)")
    ap.add_argument("--memory-worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_worker:
        name, r = args.memory_worker.rsplit(":", 1)
        print(json.dumps(memory_worker(name, int(r))))
        return 0
    for name in args.cases.split(","):
        med, total, verts = run_case(name, args.repeat, args.resolution)
        print(f"\n{name}: {total:.3f} s per fill (median of {args.repeat}), {verts} mesh vertices")
        print("| stage | seconds | share |\n| --- | --- | --- |")
        # the patch's construction times its own stages; report them and the remainder
        for label, sec in med:
            print(f"| {label} | {sec:.4f} | {100 * sec / total:.0f}% |")
        other = total - sum(sec for _, sec in med)
        print(f"| other (checks of the input, copy, reports) | {other:.4f} | {100 * other / total:.0f}% |")
    if args.memory:
        name = args.cases.split(",")[0]
        print(f"\npeak memory of one fill of {name} (fresh process per row):")
        print(memory_table(name, [int(r) for r in args.memory_resolutions.split(",")]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
