"""Fill benchmark: the project against OCCT's plate filler on the sample holes.

For every sample of ``cq_biharmonic.app.samples.SAMPLES`` the hole(s) are filled by

* ``project``: ``cq_biharmonic.fill_holes(sample.shell, sample.holes)`` (fill and sew), at
  its defaults (``continuity="auto"``: G2 where the neighbours' curvatures agree);
* ``project_g1``, ``project_g2``: the same with ``continuity="G1"`` or ``"G2"``, side by
  side for G2's cost (the summary prints the median ratio of their times);
* ``occt_default``: ``BRepOffsetAPI_MakeFilling()`` with its default parameters, every
  hole edge added with its adjacent face as support, order ``GeomAbs_G1``;
* ``occt_tuned``: the same with ``BRepOffsetAPI_MakeFilling(3, 30, 6, False, 1e-5, 1e-5,
  1e-3, 0.1, 10, 30)`` (degree, points on curves, iterations, anisotropy, Tol2d, Tol3d,
  TolAng, TolCurv, max degree, max segments), the settings a power user would tune;

and OCCT's faces are sewn with the shell into a solid (BRepBuilderAPI_Sewing at 1e-4,
BRepBuilderAPI_MakeSolid, ShapeFix_Solid).  The time is that of the fill plus the
sewing (median over --repeat runs, after one untimed warm-up fill in the same
process, so imports and first-call set-up are not counted).  OCCT's filler takes one
boundary loop, so multiply connected holes are "n/a" for it.

Every figure is measured here, from the shapes, never taken from the project's report:

* gap: largest distance from points along every hole edge (--points per edge) to
  the fill's surface (GeomAPI_ProjectPointOnSurf, the nearest point classified
  against the trimmed face);
* angle: largest angle between the fill's and the adjacent face's normals at
  those points, with face orientations (see ``_measure.boundary_figures``);
* valid: BRepCheck_Analyzer on the result; closed: one solid, no free edges;
  vol err: |V - V_intact| / V_intact against the intact solid the hole was cut from;
* size: degrees (u, v) and poles of the fill's Geom_BSplineSurface;
* h std, ripple, crease: the spread of the fill's mean curvature, its oscillation at
  scales below an eighth of the fill, and the largest curvature jump across its C1 knot
  lines away from the hole's edges (``_measure.fairness_figures``);
* dev: the largest distance from the fill to the removed faces over the diagonal of the
  hole edges' bounding box (``_measure.deviation``, ``_measure.hole_size``);
* success: a fill was made and the result is one closed, valid solid;
  bars: also gap <= 1e-6 and angle <= 0.01 deg (the project's default tolerances).

Each (case, method) runs in a subprocess: a fill that takes longer than --timeout
seconds is killed (SIGALRM; plus an overall cap on the subprocess) and reported
as a timeout, so a hanging filler cannot stall the benchmark.

    python benchmarks/bench_fill.py                     # all cases, writes RESULTS.md
    python benchmarks/bench_fill.py --cases sphere_pentagon,box_corner --repeat 5
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _measure as ms  # noqa: E402

METHODS = ("project", "project_g1", "project_g2", "occt_default", "occt_tuned")
TUNED = ms.OCCT_TUNED
GAP_BAR, ANGLE_BAR = 1e-6, 0.01
MARK = "@@bench_fill "


NotApplicable = ms.NotApplicable


# --- the fillers (run in the worker) ------------------------------------------------------

def fill_project(sample, order):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(sample.shell, sample.holes)
    return res.faces, res.shape, res


def fill_project_g1(sample, order):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(sample.shell, sample.holes, continuity="G1")
    return res.faces, res.shape, res


def fill_project_g2(sample, order):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(sample.shell, sample.holes, continuity="G2")
    return res.faces, res.shape, res


def _fill_occt(sample, params, order):
    faces = ms.occt_filling(sample.shell, sample.holes, params, order)
    return faces, ms.sew(sample.shell, faces), None


def fill_occt_default(sample, order):
    return _fill_occt(sample, (), order)


def fill_occt_tuned(sample, order):
    return _fill_occt(sample, TUNED, order)


FILLERS = {"project": fill_project, "project_g1": fill_project_g1, "project_g2": fill_project_g2,
           "occt_default": fill_occt_default,
           "occt_tuned": fill_occt_tuned}


def worker(case: str, method: str, repeat: int, timeout: float, points: int, order_name: str) -> dict:
    """Fill one case with one method (warm-up + repeat timed runs) and measure the last result."""
    from OCP import GeomAbs

    from cq_biharmonic.app.samples import SAMPLES
    make = {m.__name__: m for m in SAMPLES}[case]
    fill = FILLERS[method]
    order = getattr(GeomAbs, "GeomAbs_" + order_name)
    row = dict(case=case, method=method)
    times = []
    try:
        for r in range(repeat + 1):  # run 0 is the warm-up
            sample = make()  # a fresh sample each run (a filler might touch its edges)
            signal.alarm(max(1, math.ceil(timeout)))  # default action: the process ends
            t0 = time.perf_counter()
            faces, solid, res = fill(sample, order)
            t = time.perf_counter() - t0
            signal.alarm(0)
            if r:
                times.append(t)
    except NotApplicable as e:
        return dict(row, status="n/a", note=str(e))
    except Exception as e:
        signal.alarm(0)
        return dict(row, status="error", note=f"{type(e).__name__}: {e}"[:300])
    row.update(status="done", time_s=ms.median(times), times_s=times)
    row.update(ms.boundary_figures(faces, sample.shell, sample.holes, n=points))
    row.update(ms.solid_figures(solid, sample.volume))
    row["sizes"] = ms.surface_sizes(faces)
    row.update(ms.fairness_figures(faces, sample.shell, sample.holes))
    row["dev"] = ms.deviation(faces, sample.removed, grid=12) / ms.hole_size(sample.holes)
    if res is not None:  # the project's own figures, for the JSON dump only
        row.update(own_max_gap=res.report.max_gap, own_max_angle_deg=res.report.max_angle_deg,
                   own_curvature=max((e.curvature for e in res.report.edges if e.continuity == "G2"),
                                     default=None))
    return row


# --- the driver ---------------------------------------------------------------------------

def run_case(case, method, args) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", case, method,
           "--repeat", str(args.repeat), "--timeout", str(args.timeout),
           "--points", str(args.points), "--occt-order", args.occt_order]
    cap = args.timeout * (args.repeat + 1) + 120  # imports, samples and measuring on top
    row = dict(case=case, method=method)
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=cap)
    except subprocess.TimeoutExpired:
        return dict(row, status="timeout", note=f"subprocess exceeded {cap:.0f} s")
    for line in p.stdout.splitlines():
        if line.startswith(MARK):
            return json.loads(line[len(MARK):])
    if p.returncode == -signal.SIGALRM:
        return dict(row, status="timeout", note=f"a fill took over {args.timeout:g} s")
    tail = (p.stderr.strip().splitlines() or ["no output"])[-1]
    return dict(row, status="crash", note=f"exit code {p.returncode}: {tail}"[:300])


def _size(sizes) -> tuple[str, str]:
    if not sizes:
        return "", ""
    if all(len(x) == 1 for x in sizes):           # analytic faces: their kind, no poles
        return " / ".join(sorted({x[0] for x in sizes})), "-"
    sizes = [x if len(x) == 4 else (0, 0, 0, 0) for x in sizes]
    degs = sorted({f"{a},{b}" for a, b, _, _ in sizes})
    poles = " + ".join(f"{c}x{d}" for _, _, c, d in sizes)
    total = sum(c * d for _, _, c, d in sizes)
    return " / ".join(degs), (f"{poles} = {total}" if len(sizes) > 1 else f"{poles} ({total})")


def table_row(r) -> list[str]:
    if r["status"] != "done":
        what = {"n/a": "n/a"}.get(r["status"], r["status"].upper())
        return [r["case"], r["method"], what] + [""] * 11 + [r.get("note", "")]
    ok = r["closed"] and r["valid"]
    bars = ok and r["max_gap"] <= GAP_BAR and r["max_angle_deg"] <= ANGLE_BAR
    deg, poles = _size(r["sizes"])
    note = []
    if r["outside"]:
        note.append(f"{r['outside']}/{r['points']} points project outside the trimmed fill")
    if r["solids"] != 1:
        note.append(f"{r['solids']} solids")
    return [r["case"], r["method"], "yes" if ok else "NO", "yes" if bars else "no",
            f"{r['time_s']:.3g}", f"{r['max_gap']:.1e}", f"{r['max_angle_deg']:.2g}",
            "yes" if r["valid"] else "NO", "yes" if r["closed"] else "NO", f"{r['vol_err']:.1e}",
            f"{r['h_std']:.2g}", f"{r['ripple']:.2g}", f"{r['crease']:.2g}", f"{r['dev']:.1e}", deg, poles,
            "; ".join(note)]


HEADER = ["case", "method", "success", "bars", "time [s]", "max gap", "max angle [deg]", "valid",
          "closed solid", "vol err", "h std", "ripple", "crease", "dev", "degree (u,v)", "poles"]


def main(argv=None) -> int:
    from cq_biharmonic.app.samples import SAMPLES
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Cases: " + ", ".join(m.__name__ for m in SAMPLES))
    ap.add_argument("--cases", help="comma-separated case names (default: all samples)")
    ap.add_argument("--methods", default=",".join(METHODS),
                    help="comma-separated methods among %(default)s")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case and method; the median "
                    "is reported (default %(default)s)")
    ap.add_argument("--timeout", type=float, default=60.0,
                    help="seconds one fill may take before it is killed (default %(default)s)")
    ap.add_argument("--points", type=int, default=50, help="points per hole edge (default %(default)s)")
    ap.add_argument("--occt-order", default="G1", choices=("G1", "C1"),
                    help="continuity order given to MakeFilling.Add (default G1, as CadQuery's cap(); "
                         "C1 is the integer 2, which the plate filler reads as a G2 constraint)")
    ap.add_argument("--json", metavar="FILE", help="also write the raw rows as JSON")
    ap.add_argument("--no-results", action="store_true", help="do not write benchmarks/RESULTS.md")
    ap.add_argument("--worker", nargs=2, metavar=("CASE", "METHOD"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.worker:
        row = worker(*args.worker, args.repeat, args.timeout, args.points, args.occt_order)
        print(MARK + json.dumps(row), flush=True)
        return 0

    names = [m.__name__ for m in SAMPLES]
    cases = args.cases.split(",") if args.cases else names
    methods = args.methods.split(",")
    bad = [c for c in cases if c not in names] + [m for m in methods if m not in METHODS]
    if bad:
        ap.error(f"unknown case or method: {', '.join(bad)}")
    note, started = ms.machine_note(), ms.today()
    rows = []
    print("| " + " | ".join(HEADER + ["note"]) + " |", file=sys.stderr)
    for case in cases:
        for method in methods:
            r = run_case(case, method, args)
            rows.append(r)
            print("  " + " | ".join(table_row(r)), file=sys.stderr, flush=True)
    table = ms.markdown_table(HEADER + ["note"], [table_row(r) for r in rows]) + _ratios(rows)
    print(table)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    if not args.no_results:
        body = (f"{started}, commit {ms.git_head()}; {note}.\n\n"
                f"Command: `{ms.command_line()}` (repeat {args.repeat}, {args.points} points per edge, "
                f"timeout {args.timeout:g} s per fill, MakeFilling order {args.occt_order}).\n\n"
                "success: one closed, BRepCheck-valid solid; bars: also gap <= 1e-6 and angle <= "
                "0.01 deg. Time: fill + sewing into the solid, median of the repeats, after a warm-up "
                "fill. Gap and angle are measured by the benchmark at the points along every hole "
                "edge, not taken from the project's report; the angle is between oriented normals, "
                "each fill face's orientation chosen once by the majority of its points (so a fold "
                "shows as ~180 deg). Vol err compares with the intact solid the hole was cut from "
                "(the fill is not meant to reproduce it exactly).\n\n" + table + "\n")
        ms.write_section("bench_fill", "Fill: project vs OCCT BRepOffsetAPI_MakeFilling", body)
        write_readme_table(rows, started)
    return 0


def _ratios(rows) -> str:
    """Median time ratios over the cases both methods of a pair filled: G2 / G1, and the
    project at its defaults / OCCT tuned."""
    t = {(r["case"], r["method"]): r.get("time_s") for r in rows
         if r.get("status") == "done" and r.get("closed") and r.get("valid")}
    out = []
    for a, b in (("project_g2", "project_g1"), ("project", "occt_tuned")):
        q = [t[c, a] / t[c, b] for c, m in t if m == a and t.get((c, b))]
        if q:
            out.append(f"median time ratio {a} / {b}: {ms.median(q):.2f} over {len(q)} cases "
                       f"({min(q):.2f} to {max(q):.2f})")
    return ("\n\n" + "; ".join(out) + "\n") if out else ""


def write_readme_table(rows, started) -> None:
    """The README's comparison: one line per case, the three methods side by side."""
    by = {}
    for r in rows:
        c = table_row(r)
        by.setdefault(c[0], {})[c[1]] = dict(zip(HEADER + ["note"], c))

    def cell(d, *keys):
        if d is None or d.get("success") in ("n/a", "", None):
            return "n/a" if len(keys) == 1 else " / ".join(["n/a"] * len(keys))
        return " / ".join(d.get(k, "") for k in keys)
    hdr = ["case", "project (defaults, auto): bars, time [s], gap, angle [deg], poles",
           "project G1: bars, time [s], h std", "project G2: bars, time [s], h std",
           "OCCT default: bars, time [s], gap, angle [deg]", "OCCT tuned: bars, time [s], gap, angle [deg], poles"]
    lines = []
    for case, m in by.items():
        lines.append([case, cell(m.get("project"), "bars", "time [s]", "max gap", "max angle [deg]", "poles"),
                      cell(m.get("project_g1"), "bars", "time [s]", "h std"),
                      cell(m.get("project_g2"), "bars", "time [s]", "h std"),
                      cell(m.get("occt_default"), "bars", "time [s]", "max gap", "max angle [deg]"),
                      cell(m.get("occt_tuned"), "bars", "time [s]", "max gap", "max angle [deg]", "poles")])
    body = (f"Measured {started} by `python benchmarks/bench_fill.py` (all figures measured by the "
            "benchmark itself, full table and method in benchmarks/RESULTS.md; bars: a valid closed "
            "solid with gap <= 1e-6 and angle <= 0.01 deg; degree: 3,3 for the project (5,5 for a quadric "
            "hole; sphere, torus: the analytic surface the boundary lies on, no poles), 8,8 (default) and "
            "10,10 (tuned) for OCCT; n/a: OCCT's filler takes one boundary loop).\n\n"
            + ms.markdown_table(hdr, lines) + _ratios(rows))
    readme = Path(__file__).resolve().parents[1] / "README.md"
    start, end = "<!-- bench_fill:start -->", "<!-- bench_fill:end -->"
    text = readme.read_text()
    if start in text and end in text:
        a, b = text.index(start) + len(start), text.index(end)
        readme.write_text(text[:a] + "\n" + body + "\n" + text[b:])


if __name__ == "__main__":
    sys.exit(main())
