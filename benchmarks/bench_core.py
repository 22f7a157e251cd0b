"""Core benchmark: the numeric core alone (no OCCT), on the unit disc, at growing mesh sizes.

Per size (about 1k, 4k, 16k and 64k vertices by default):

* mesh: ``cq_biharmonic.core.mesh.triangulate`` of the unit disc, the boundary sampled
  at about the interior spacing, ``max_area`` from ``mesh.default_max_area``;
* operators: ``operators.cotmatrix``, ``massmatrix`` and ``boundary_mass``;
* factor + solve: ``BiharmonicSolver(mesh, L, M, N)`` (what ``from_mesh`` does after
  the operators: the reduced system and its sparse LU) and a first solve of three
  coordinates at once, boundary data u0, d0 the trace and inward normal derivative
  of three biharmonic functions (x r^2, e^x cos y, y r^2 + x y);
* re-solve: a solve through the kept factorisation with new boundary data (of
  x^4 - y^4, sin x sinh y, r^2 e^x cos y);
* memory: peak RSS growth of the factorisation + first solve (VmHWM, reset just before; each size
  in a fresh process), tracemalloc's peak over the same step (numpy and
  Python allocations; SuperLU's own C allocations may not be traced), and the
  factors' size, SuperLU's own count of stored L + U entries (``SuperLU.nnz``;
  a little above L.nnz + U.nnz of the exported factors) at 12 bytes each, an
  upper bound (an 8-byte value and at most one 4-byte row index per entry);
* error: largest |u - f| at the vertices for both data sets (discretisation error);
* ratio first/re-solve (the issue asks >= 20) and the log-log slope of each
  stage's time, of the factors' size and of the peak RSS growth against the
  vertex count (1 is linear).

Times are medians over --repeat runs; BLAS is limited to one thread, as in the
project's fill.  Each size runs in a subprocess.

    python benchmarks/bench_core.py                 # writes its section of RESULTS.md
    python benchmarks/bench_core.py --sizes 1000,4000 --repeat 5 --no-results
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _measure as ms  # noqa: E402

MARK = "@@bench_core "


# --- boundary data: three biharmonic functions and their gradients, twice ----------------

def data_first(P):
    """#P by 3 values and #P by 3 by 2 gradients of x r^2, e^x cos y, y r^2 + x y."""
    x, y = P[:, 0], P[:, 1]
    ex, c, s = np.exp(x), np.cos(y), np.sin(y)
    f = np.column_stack([x ** 3 + x * y ** 2, ex * c, x ** 2 * y + y ** 3 + x * y])
    g = np.stack([np.column_stack([3 * x ** 2 + y ** 2, 2 * x * y]),
                  np.column_stack([ex * c, -ex * s]),
                  np.column_stack([2 * x * y + y, x ** 2 + 3 * y ** 2 + x])], axis=1)
    return f, g


def data_second(P):
    """The same for x^4 - y^4, sin x sinh y, r^2 e^x cos y."""
    x, y = P[:, 0], P[:, 1]
    r2, h = x ** 2 + y ** 2, np.exp(x) * np.cos(y)
    hx, hy = h, -np.exp(x) * np.sin(y)
    f = np.column_stack([x ** 4 - y ** 4, np.sin(x) * np.sinh(y), r2 * h])
    g = np.stack([np.column_stack([4 * x ** 3, -4 * y ** 3]),
                  np.column_stack([np.cos(x) * np.sinh(y), np.sin(x) * np.cosh(y)]),
                  np.column_stack([2 * x * h + r2 * hx, 2 * y * h + r2 * hy])], axis=1)
    return f, g


def boundary_data(data, P):
    """u0 and d0 (inward normal derivative; on the unit circle the inward normal is -P)."""
    f, g = data(P)
    return f, -np.einsum("bkj,bj->bk", g, P)


def disc(target: int) -> tuple[np.ndarray, float]:
    """Unit circle samples at about the spacing of a mesh of ``target`` vertices, and max_area."""
    from cq_biharmonic.core.mesh import default_max_area
    n0 = 64
    P0 = np.column_stack([np.cos(2 * np.pi * np.arange(n0) / n0), np.sin(2 * np.pi * np.arange(n0) / n0)])
    max_area = default_max_area([P0], target)
    h = math.sqrt(4 * 0.62 * max_area / math.sqrt(3))  # side of the mean (near-equilateral) triangle
    nb = max(16, round(2 * math.pi / h))
    a = 2 * np.pi * np.arange(nb) / nb
    P = np.column_stack([np.cos(a), np.sin(a)])
    return P, default_max_area([P], target)


def _rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def _reset_peak() -> None:
    """Reset this process's peak RSS (Linux: "5" into /proc/self/clear_refs), so the
    factorisation's peak is its own: ru_maxrss starts at the parent's RSS at fork and
    keeps it across exec (a parent that has loaded CadQuery would hide it)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        pass


def _peak_mb() -> float:
    """Peak RSS since the last reset (VmHWM), or ru_maxrss where /proc has none."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return _maxrss_mb()


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux


def worker(target: int, repeat: int) -> dict:
    from threadpoolctl import threadpool_limits

    from cq_biharmonic.core.biharmonic import BiharmonicSolver
    from cq_biharmonic.core.mesh import triangulate
    from cq_biharmonic.core.operators import boundary_mass, cotmatrix, massmatrix
    P, max_area = disc(target)
    t_mesh, t_ops, t_first, t_re = [], [], [], []
    rss_growth = float("nan")
    with threadpool_limits(limits=1, user_api="blas"):
        for r in range(repeat):
            t0 = time.perf_counter()
            mesh = triangulate([P], max_area=max_area)
            t1 = time.perf_counter()
            L, M, N = cotmatrix(mesh.V, mesh.F), massmatrix(mesh.V, mesh.F), boundary_mass(mesh.V, mesh.loops)
            t2 = time.perf_counter()
            B = np.concatenate(mesh.loops)
            u0, d0 = boundary_data(data_first, mesh.V[B])
            u0b, d0b = boundary_data(data_second, mesh.V[B])
            _reset_peak()
            rss0, peak0 = _rss_mb(), _peak_mb()
            t3 = time.perf_counter()
            solver = BiharmonicSolver(mesh, L, M, N)
            U = solver.solve(u0, d0)
            t4 = time.perf_counter()
            if r == 0 and _peak_mb() > peak0:
                rss_growth = _peak_mb() - rss0
            re = []
            for _ in range(max(3, repeat)):  # the re-solve is short: take more samples
                t5 = time.perf_counter()
                U2 = solver.solve(u0b, d0b)
                re.append(time.perf_counter() - t5)
            t_mesh.append(t1 - t0)
            t_ops.append(t2 - t1)
            t_first.append(t4 - t3)
            t_re.append(statistics.median(re))
        err1 = float(np.abs(U - data_first(mesh.V)[0]).max())
        err2 = float(np.abs(U2 - data_second(mesh.V)[0]).max())
        del solver, U, U2
        tracemalloc.start()  # untimed pass: tracemalloc slows allocations down
        solver = BiharmonicSolver(mesh, L, M, N)
        solver.solve(u0, d0)
        traced = tracemalloc.get_traced_memory()[1] / 2 ** 20
        tracemalloc.stop()
        lu = getattr(solver, "_lu", None)  # private: the SuperLU object, for its fill-in
        lu_nnz = int(lu.nnz) if lu is not None and hasattr(lu, "nnz") else None  # stored L + U entries
    return dict(target=target, vertices=int(mesh.V.shape[0]), triangles=int(mesh.F.shape[0]),
                boundary=int(B.size), interior=int(solver.interior.size),
                mesh_s=ms.median(t_mesh), ops_s=ms.median(t_ops), first_s=ms.median(t_first),
                resolve_s=ms.median(t_re), rss_growth_mb=rss_growth, traced_mb=traced,
                err_first=err1, err_second=err2, lu_nnz=lu_nnz)


def slope(xs, ys) -> float:
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0]) if len(xs) > 1 else float("nan")


HEADER = ["vertices", "triangles", "boundary", "mesh [s]", "operators [s]", "factor + 1st solve [s]",
          "re-solve [s]", "1st / re-solve", "(ops + 1st) / re-solve", "LU nnz", "LU [MB]", "peak RSS growth [MB]",
          "tracemalloc peak [MB]", "max error (data 1 / 2)"]


def table_row(r) -> list[str]:
    return [str(r["vertices"]), str(r["triangles"]), str(r["boundary"]), f"{r['mesh_s']:.3g}",
            f"{r['ops_s']:.3g}", f"{r['first_s']:.3g}", f"{r['resolve_s']:.3g}",
            f"{r['first_s'] / r['resolve_s']:.0f}", f"{(r['ops_s'] + r['first_s']) / r['resolve_s']:.0f}",
            f"{r['lu_nnz'] / 1e6:.2f}M" if r.get("lu_nnz") else "?",
            f"{r['lu_nnz'] * 12 / 2 ** 20:.0f}" if r.get("lu_nnz") else "?",
            f"{r['rss_growth_mb']:.0f}", f"{r['traced_mb']:.0f}",
            f"{r['err_first']:.1e} / {r['err_second']:.1e}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="1000,4000,16000,64000",
                    help="comma-separated target vertex counts (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per size, median reported (default %(default)s)")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per size (default %(default)s)")
    ap.add_argument("--json", metavar="FILE", help="also write the raw rows as JSON")
    ap.add_argument("--no-results", action="store_true", help="do not write benchmarks/RESULTS.md")
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(MARK + json.dumps(worker(args.worker, args.repeat)), flush=True)
        return 0

    note, started = ms.machine_note(), ms.today()
    rows = []
    for n in [int(s) for s in args.sizes.split(",")]:
        cmd = [sys.executable, os.path.abspath(__file__), "--worker", str(n), "--repeat", str(args.repeat)]
        try:
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"size {n}: over {args.timeout:g} s, skipped", file=sys.stderr)
            continue
        line = [ln for ln in p.stdout.splitlines() if ln.startswith(MARK)]
        if not line:
            print(f"size {n}: failed (exit {p.returncode}): {p.stderr.strip()[-500:]}", file=sys.stderr)
            continue
        rows.append(json.loads(line[0][len(MARK):]))
        print("  " + " | ".join(table_row(rows[-1])), file=sys.stderr, flush=True)
    if not rows:
        return 1
    table = ms.markdown_table(HEADER, [table_row(r) for r in rows])
    V = [r["vertices"] for r in rows]
    slopes = ", ".join(f"{name} {slope(V, [r[k] for r in rows]):.2f}" for name, k in
                       (("mesh", "mesh_s"), ("operators", "ops_s"), ("factor + 1st solve", "first_s"),
                        ("re-solve", "resolve_s")))
    mem = ", ".join(f"{name} {slope(V, [r[k] for r in rows]):.2f}" for name, k in
                    (("LU nnz", "lu_nnz"), ("peak RSS growth", "rss_growth_mb"))
                    if all(r.get(k) and math.isfinite(r[k]) for r in rows))
    ratio = min(r["first_s"] / r["resolve_s"] for r in rows)
    ratio_ops = min((r["ops_s"] + r["first_s"]) / r["resolve_s"] for r in rows)
    summary = (f"Log-log slope of time against vertices: {slopes}.\n"
               + (f"Log-log slope of memory against vertices: {mem}.\n" if mem else "")
               + f"Smallest ratio of first solve to re-solve: {ratio:.0f} counting the factorisation "
               f"and first solve, {ratio_ops:.0f} counting the operators too (as `from_mesh` does); "
               "the issue asks >= 20.")
    print(table + "\n\n" + summary)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    if not args.no_results:
        body = (f"{started}, commit {ms.git_head()}; {note}.\n\n"
                f"Command: `{ms.command_line()}` (repeat {args.repeat}; BLAS limited to one thread).\n\n"
                "Unit disc; factor + 1st solve is `BiharmonicSolver(mesh, L, M, N)` (the reduced "
                "system K = L_I M^-1 L_I and its SuperLU factorisation) plus one solve of 3 coordinates; "
                "re-solve is one solve of 3 coordinates with new boundary data through the kept "
                "factorisation. Peak RSS growth: the peak RSS (VmHWM, reset just before) after the "
                "factorisation minus RSS before it, "
                "in a fresh process per size; tracemalloc peak: the same step, traced allocations only. "
                "LU nnz: SuperLU's stored L + U entries (the re-solve's cost); LU [MB]: those at "
                "12 bytes each, an upper bound (8-byte value, at most one 4-byte row index). "
                "Max error: against the analytic biharmonic functions whose boundary data were given.\n\n"
                + table + "\n\n" + summary + "\n")
        ms.write_section("bench_core", "Core: mesh, operators, factorisation, re-solve", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
