"""Real-parts benchmark: the project against OCCT's tuned plate filler on the corpus of
``benchmarks/real_corpus.py`` (holes cut into real CAD models and into the parts of
``benchmarks/parts.py``).

For every hole of the corpus:

* ``project_g2``, ``project_auto``: the same with ``continuity="G2"`` or ``"auto"`` (only
  with ``--methods``);
* ``project``: ``cq_biharmonic.fill_holes(shell, holes)`` at its default options (fill
  and assembly into the solid); a ``FillError`` is reported with its message;
* ``occt``: ``BRepOffsetAPI_MakeFilling(3, 30, 6, False, 1e-5, 1e-5, 1e-3, 0.1, 10, 30)``
  (bench_fill's "tuned" settings), every hole edge added with its adjacent face, order
  G1, one filler per hole loop; the faces sewn with the shell (BRepBuilderAPI_Sewing at
  max(1e-4, 1e-6 of the model's size)), then BRepBuilderAPI_MakeSolid and
  ShapeFix_Solid.  OCCT's filler takes one boundary loop: holes of several loops are n/a.

Each (hole, method) runs in its own subprocess; a fill that takes longer than --timeout
seconds is stopped (SIGALRM) and reported as "timeout".  The time is that of one fill
plus assembly/sewing, after the model is read and cut (and, for the project, after one
untimed warm-up fill of a small hole in the same process).

Every figure is measured here from the shapes (``_measure``), never taken from the
package's report:

* ok: the result closes the hole: one valid solid with no free edges (for an open
  model: a valid shell whose free edges are only the model's own); "valid" is
  BRepCheck_Analyzer on the result, or, where the intact model itself is not valid, on
  the fill faces (noted);
* gap: the larger of (a) the largest distance from points along every hole edge
  (--points per edge) to the fill (GeomAPI_ProjectPointOnSurf, nearest point inside
  the trimmed fill face preferred) and (b) the largest distance, over every edge of
  the fill faces as they are in the result, between the edge's 3D curve and the
  fill's surface at the edge's pcurve (--points + 1 parameters per edge, ends included;
  200 and 201 by default: at 50 and 21 a narrow miss near one point of a bore's circle,
  9e-5 along the fill's edge, measured 1.5e-6);
* angle: the largest angle between the fill's and the adjacent face's normals at the
  points along the hole edges (each fill face's orientation chosen by the majority, so
  a fold shows as a large angle);
* bars: ok, gap <= 1e-6 and angle <= 0.01 deg (the package's default tolerances);
* within input tolerance: ok, every hole edge's gap at most that edge's own tolerance
  (BRep_Tool.Tolerance, at least 1e-6), the fill edges' gap at most the largest of
  them, and every edge's angle at most the intact model's own angle across that edge
  (between the removed face and the kept one, at the same points; at least 0.01 deg);
* within what the data permit ("data"): ok, and at every point measured the gap at most
  max(1e-6, the offset of the nearest hole edge from its own face, the gap between the
  two edges' ends at a corner within 0.2 times the shorter of its edges) and the angle
  at most 0.01 deg plus the nearest edge's tilt there (the angle between its curve's
  tangent and its face's tangent plane: a fill containing the curve turns from the face
  by at least that), plus, within such a corner's reach where its faces meet at an
  angle, the angle between that edge's face and the one normal a tangent-continuous
  fill can have at the corner, and along a crease (an edge whose face lies more than
  45 deg off that plane at one of its corners where the loop turns by more than 45 deg,
  or whose face leaves by more than 10 deg all along it the plane the hole lies on that
  another of its faces is tangent to: a sharp edge of the part, where a fill
  tangent to the face would have to curl over to meet it) that largest corner angle all
  along the edge (``_measure.DataPermits``, from the cut shell alone);
* wrong: ok (a valid-looking closed result) but beyond what the data permit by more
  than 0.5 deg or 1e-4: folded or off;
* corner: the largest angle between the two faces around a hole corner (where it is not
  small, no G1 fill exists near that corner); input angle: the intact model's largest
  angle across the hole edges; vol err: against the intact solid; dev: largest distance
  from the fill to the removed faces, relative to the hole's size;
* h_std, ripple: the fill's fairness (``_measure.fairness_figures`` at FAIR_SAMPLES x
  FAIR_SAMPLES points of each fill face's parameter box, those inside it): the spread of
  its mean curvature, and the root mean square of the mean curvature less its local mean
  (its oscillation at scales below an eighth of the fill: bumps at the knot spacing);
  both 1/length, for any filler's surface.  Where the project and OCCT both give a
  closed valid result the summary counts the holes on which the project's are no larger.

    python benchmarks/bench_real.py                       # every hole; writes RESULTS_real.md and README
    python benchmarks/bench_real.py ../shared/data/real-models --only ball_fillet_piece --timeout 60
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _measure as ms  # noqa: E402
import real_corpus as rc  # noqa: E402

TUNED = ms.OCCT_TUNED
GAP_BAR, ANGLE_BAR = 1e-6, 0.01
WRONG_ANGLE, WRONG_GAP = 0.5, 1e-4
#: Points per side of the parameter grid the fairness figures are taken at.
FAIR_SAMPLES = 50
METHODS = ("project", "occt", "project_g2", "project_auto")
MARK = "@@bench_real "
RESULTS = Path(__file__).with_name("RESULTS_real.md")
README = Path(__file__).resolve().parents[1] / "README.md"


NotApplicable = ms.NotApplicable


# --- the fillers (run in the worker) --------------------------------------------------------

def _warm_up() -> None:
    """One untimed fill of a small hole (a filleted box's corner), so that imports and
    first-call set-up are not counted in the project's time."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    import cq_biharmonic as cqb
    from cq_biharmonic.occt.compat import unique
    box = BRepPrimAPI_MakeBox(10.0, 10.0, 10.0).Shape()
    mk = BRepFilletAPI_MakeFillet(box)
    for e in unique(box, TopAbs_EDGE):
        mk.Add(2.0, e)
    mk.Build()
    solid = mk.Shape()
    faces = ms.sub_shapes(solid, TopAbs_FACE)
    corner = [f for f in faces if rc.surface_type(f) == "Sphere"][0]
    shell = rc._make_shell([f for f in faces if not f.IsSame(corner)])
    cqb.fill_holes(shell)


def fill_project(c):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(c.shell, c.holes)
    return res.shape, list(res.faces)


def fill_project_g2(c):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(c.shell, c.holes, continuity="G2")
    return res.shape, list(res.faces)


def fill_occt(c):
    faces = ms.occt_filling(c.shell, c.holes, TUNED)
    tol = max(1e-4, 1e-6 * rc.diagonal(c.body))
    shape, fills = ms.sew_fill(c.shell, faces, tol)
    return shape, fills


def fill_project_auto(c):
    import cq_biharmonic as cqb
    res = cqb.fill_holes(c.shell, c.holes, continuity="auto")
    return res.shape, list(res.faces)


FILLERS = {"project": fill_project, "project_g2": fill_project_g2, "project_auto": fill_project_auto,
           "occt": fill_occt}


def input_figures(c) -> dict:
    """What the hole asks, measured on the input: loops, edges, corner angle, edge tolerances."""
    from OCP.TopAbs import TopAbs_EDGE
    edges = [e for h in c.holes for w in h for e in ms.sub_shapes(w, TopAbs_EDGE) if not ms._degenerated(e)]
    from OCP.BRep import BRep_Tool
    permits = ms.DataPermits(c.shell, c.holes, GAP_BAR, ANGLE_BAR)
    return dict(loops=sum(len(h) for h in c.holes), edges=len(edges), size=c.size,
                corner_gap=max((c[1] for c in permits.corners), default=0.0),
                offset=max(permits.offsets, default=0.0),
                corner_deg=ms.corner_kink(c.shell, c.holes),
                max_edge_tol=max(ms.static(BRep_Tool, "Tolerance")(e) for e in edges),
                body_valid=c.body_valid, open_model=c.body_free_edges > 0, read_note=c.read_note)


def result_figures(c, shape, fills, points: int) -> dict:
    """ok, gap, angle and the rest (see the module's docstring), from the shapes."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_SOLID
    fills = ms.faces_in(shape, fills)
    permits = ms.DataPermits(c.shell, c.holes, GAP_BAR, ANGLE_BAR)
    rows = ms.edge_figures(fills, c.shell, c.holes, n=points, body=None if c.hole.kind == "delivered" else c.body,
                           permits=permits)
    own_points: list = []
    own = ms.own_edge_gap(fills, m=points + 1, points=own_points)
    own_beyond = max((d - permits.allow(p)[0] for p, d in own_points), default=0.0)
    free = len(rc.free_edges(shape))
    solids = len(ms.sub_shapes(shape, TopAbs_SOLID))
    # the free edges the result may keep: the intact model's own, but for the holes it was delivered with
    expected = c.body_free_edges - (len(rows) if c.hole.kind == "delivered" else 0)
    closed = free == expected and (solids == 1 if expected == 0 else True)
    if c.body_valid:
        valid, valid_on = bool(BRepCheck_Analyzer(ms.topods(shape)).IsValid()), "result"
    else:
        valid, valid_on = all(BRepCheck_Analyzer(f).IsValid() for f in fills), "fill faces (input invalid)"
    edge_gap = max(r["gap"] for r in rows)
    angles = [r["angle_deg"] for r in rows if not math.isnan(r["angle_deg"])]
    angle = max(angles) if angles else float("nan")
    gap = max(edge_gap, own)
    ok = closed and valid
    bars = ok and gap <= GAP_BAR and angle <= ANGLE_BAR
    max_tol = max(max(r["tolerance"] for r in rows), GAP_BAR)
    in_tol = ok and own <= max_tol and all(
        r["gap"] <= max(GAP_BAR, r["tolerance"]) and (math.isnan(r["angle_deg"]) or r["angle_deg"] <= max(
            ANGLE_BAR, 0.0 if math.isnan(r["input_angle_deg"]) else r["input_angle_deg"])) for r in rows)
    beyond_deg = max(r["beyond_deg"] for r in rows)
    beyond_gap = max(max(r["beyond_gap"] for r in rows), own_beyond)
    in_data = ok and all(r["within_data"] for r in rows) and own_beyond <= 0.0
    wrong = ok and not in_data and (beyond_deg > WRONG_ANGLE or beyond_gap > WRONG_GAP)
    out = dict(ok=ok, closed=closed, valid=valid, valid_on=valid_on, solids=solids, free_edges=free,
               gap=gap, edge_gap=edge_gap, own_gap=own, angle_deg=angle, bars=bars, in_tol=in_tol,
               in_data=in_data, beyond_deg=beyond_deg, beyond_gap=beyond_gap,
               wrong=wrong, outside=sum(r["outside"] for r in rows), points=sum(r["points"] for r in rows),
               input_angle_deg=max((r["input_angle_deg"] for r in rows if not math.isnan(r["input_angle_deg"])),
                                   default=float("nan")))
    if c.volume:
        g = GProp_GProps()
        ms.static(BRepGProp, "VolumeProperties")(ms.topods(shape), g)
        out["vol_err"] = abs(abs(g.Mass()) - c.volume) / c.volume
    if c.removed:
        out["dev_rel"] = ms.deviation(fills, c.removed) / c.size
    try:
        fair = ms.fairness_figures(fills, c.shell, c.holes, samples=FAIR_SAMPLES)
        out.update(h_std=fair["h_std"], ripple=fair["ripple"])
    except Exception as e:  # a surface whose curvature cannot be taken: said, not guessed
        out["fair_note"] = f"fairness not measured: {type(e).__name__}: {e}"[:200]
    return out


def worker(name: str, method: str, folder: str, timeout: float, points: int) -> dict:
    from cq_biharmonic.errors import FillError
    row = dict(hole=name, method=method)
    c = rc.cut(rc.by_name(name), folder)
    if method == "project":
        row["input"] = input_figures(c)
        _warm_up()
    signal.alarm(max(1, math.ceil(timeout)))  # default action: the process ends
    try:
        t0 = time.perf_counter()
        shape, fills = FILLERS[method](c)
        t = time.perf_counter() - t0
        signal.alarm(0)
    except NotApplicable as e:
        signal.alarm(0)
        return dict(row, status="n/a", note=str(e))
    except FillError as e:
        signal.alarm(0)
        return dict(row, status="FillError", note=str(e)[:300])
    except Exception as e:
        signal.alarm(0)
        return dict(row, status="error", note=f"{type(e).__name__}: {e}"[:300])
    try:
        figures = result_figures(c, shape, fills, points)
    except Exception as e:  # a result the measurements cannot take (say, a null face) is reported
        return dict(row, status="error", time_s=t, note=f"measuring the result failed: {type(e).__name__}: {e}"[:300])
    row.update(status="done", time_s=t)
    row.update(figures)
    return row


# --- the driver -----------------------------------------------------------------------------

def run_one(name: str, method: str, args) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), args.folder, "--worker", name, method,
           "--timeout", str(args.timeout), "--points", str(args.points)]
    cap = args.timeout + 600  # reading, cutting, warm-up and measuring on top
    row = dict(hole=name, method=method)
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=cap)
    except subprocess.TimeoutExpired:
        return dict(row, status="timeout", note=f"the worker exceeded {cap:.0f} s", wall_s=time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    for line in p.stdout.splitlines():
        if line.startswith(MARK):
            return dict(json.loads(line[len(MARK):]), wall_s=wall)
    if p.returncode == -signal.SIGALRM:
        return dict(row, status="timeout", note=f"the fill took over {args.timeout:g} s", wall_s=wall)
    tail = (p.stderr.strip().splitlines() or ["no output"])[-1]
    return dict(row, status="crash", note=f"exit code {p.returncode}: {tail}"[:300], wall_s=wall)


def _g(x, fmt="{:.1e}"):
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)


def verdict(r) -> str:
    """One word for a result: bars / tol / wrong / ok / NOT CLOSED / INVALID / FillError / ..."""
    st = r.get("status")
    if st != "done":
        return {"n/a": "n/a", "FillError": "FillError"}.get(st, st)
    if not r["ok"]:
        return "NOT CLOSED" if not r["closed"] else "INVALID"
    if r["bars"]:
        return "bars"
    if r.get("in_data"):
        return "data"
    if r["wrong"]:
        return "WRONG"
    return "tol" if r["in_tol"] else "ok"


def cell(r) -> str:
    """ok/verdict, gap, angle, time for the README table."""
    v = verdict(r)
    if r.get("status") != "done":
        note = r.get("note", "")
        return v + (f": {note[:80]}" if v in ("FillError", "error", "crash") and note else "")
    return f"{v} / {r['gap']:.1e} / {r['angle_deg']:.2g} / {r['time_s']:.3g}"


def summary(rows_by, holes, method) -> tuple[str, dict]:
    rs = [rows_by[(h.name, method)] for h in holes if (h.name, method) in rows_by]
    done = [r for r in rs if r.get("status") == "done"]
    n = dict(total=len(rs), bars=sum(r["bars"] for r in done), in_tol=sum(r["in_tol"] for r in done),
             in_data=sum(r.get("in_data", False) and not r["bars"] for r in done),
             ok=sum(r["ok"] for r in done), wrong=sum(r["wrong"] for r in done),
             folded=sum(r["wrong"] and r["angle_deg"] > 90 for r in done),
             wrong_in_tol=sum(r["wrong"] and r["in_tol"] for r in done),
             not_ok=sum(not r["ok"] for r in done),
             fillerror=sum(r.get("status") == "FillError" for r in rs),
             timeout=sum(r.get("status") == "timeout" for r in rs),
             na=sum(r.get("status") == "n/a" for r in rs),
             other=sum(r.get("status") in ("error", "crash") for r in rs))
    who = {"project": "project", "project_g2": "project G2", "project_auto": "project auto"}.get(method, "OCCT tuned")
    line = (f"**{who}**: {n['total']} holes: **{n['bars']} meet the bars** (valid closed, gap <= 1e-6, angle <= "
            f"0.01 deg); **{n['in_data']} more within what the data permit**; "
            f"{n['in_tol']} within the input's own tolerance (the bars' included); "
            f"{n['ok']} closed and valid in all; **{n['wrong']} wrong** (closed and valid but beyond what the data "
            f"permit by more than 0.5 deg or 1e-4; {n['folded']} of them folded, angle > 90 deg; "
            f"{n['wrong_in_tol']} of them within the input's own tolerance); {n['not_ok']} not closed or invalid")
    line += f"; **{n['fillerror']} refused** (FillError)" if method.startswith("project") else ""
    line += f"; {n['timeout']} timeouts; {n['other']} errors or crashes"
    line += f"; {n['na']} n/a (several loops)" if not method.startswith("project") else ""
    return line, n


def time_ratio(rows_by, holes) -> tuple[float, int]:
    ratios = []
    for h in holes:
        p, o = rows_by.get((h.name, "project")), rows_by.get((h.name, "occt"))
        if p and o and p.get("status") == "done" and o.get("status") == "done" and o["ok"]:
            ratios.append(p["time_s"] / o["time_s"])
    return (statistics.median(ratios) if ratios else float("nan")), len(ratios)


def fairness_compare(rows_by, holes) -> str:
    """The summary's line on fairness: over the holes where the project and OCCT both give
    a closed valid result with fairness figures, on how many the project's ripple and
    h_std are no larger than OCCT's, and the medians of the ratios."""
    pairs = []
    for h in holes:
        p, o = rows_by.get((h.name, "project")), rows_by.get((h.name, "occt"))
        if (p and o and p.get("status") == "done" and o.get("status") == "done" and p["ok"] and o["ok"]
                and all(isinstance(r.get(k), float) and math.isfinite(r[k])
                        for r in (p, o) for k in ("h_std", "ripple"))):
            pairs.append((p, o))
    if not pairs:
        return "fairness: no hole where both the project and OCCT give a closed valid result with figures"

    def ratio(k):
        return statistics.median(p[k] / o[k] if o[k] > 0 else (1.0 if p[k] == 0 else math.inf) for p, o in pairs)
    rip = sum(p["ripple"] <= o["ripple"] for p, o in pairs)
    hs = sum(p["h_std"] <= o["h_std"] for p, o in pairs)
    return (f"fairness over the {len(pairs)} holes where both are closed and valid: the project's ripple no larger "
            f"than OCCT's on {rip}, its h_std on {hs}; median ratios project/OCCT: ripple {ratio('ripple'):.3g}, "
            f"h_std {ratio('h_std'):.3g}")


def full_table(rows_by, holes) -> str:
    hdr = ["hole", "kind", "model", "loops/edges", "size", "corner [deg]", "corner gap", "edge offset",
           "input angle [deg]", "edge tol", "method", "verdict", "time [s]", "gap", "gap/size", "hole-edge gap",
           "fill-edge gap", "angle [deg]", "beyond data: gap / angle [deg]", "vol err", "dev/size", "h_std",
           "ripple", "note"]
    lines = []
    for h in holes:
        p = rows_by.get((h.name, "project"), {})
        inp = p.get("input", {})
        for m in METHODS:
            r = rows_by.get((h.name, m))
            if r is None:
                continue
            notes = []
            if r.get("status") == "done":
                if r["outside"]:
                    notes.append(f"{r['outside']}/{r['points']} points project outside the trimmed fill")
                if not r["closed"]:
                    notes.append(f"{r['solids']} solids, {r['free_edges']} free edges")
                if r["valid_on"] != "result":
                    notes.append("validity judged on the fill faces (the intact model is not valid)")
                if r.get("fair_note"):
                    notes.append(r["fair_note"])
            elif r.get("note"):
                notes.append(r["note"][:160])
            if m == "project" and inp.get("read_note"):
                notes.append(inp["read_note"][:120])
            done = r.get("status") == "done"
            lines.append([h.name, h.kind, h.model.replace(rc.PART, "part "),
                          f"{inp.get('loops', '')}/{inp.get('edges', '')}",
                          _g(inp.get("size"), "{:.3g}"), _g(inp.get("corner_deg"), "{:.2g}"),
                          _g(inp.get("corner_gap")), _g(inp.get("offset")),
                          _g(r.get("input_angle_deg") if done else None, "{:.2g}"), _g(inp.get("max_edge_tol")),
                          m, verdict(r), _g(r.get("time_s"), "{:.3g}"), _g(r.get("gap")),
                          _g(r["gap"] / inp["size"] if done and inp.get("size") else None), _g(r.get("edge_gap")),
                          _g(r.get("own_gap")), _g(r.get("angle_deg"), "{:.2g}"),
                          (f"{max(0.0, r['beyond_gap']):.1e} / {max(0.0, r['beyond_deg']):.2g}"
                           if done and "beyond_gap" in r else ""), _g(r.get("vol_err")),
                          _g(r.get("dev_rel")), _g(r.get("h_std"), "{:.2g}"), _g(r.get("ripple"), "{:.2g}"),
                          "; ".join(notes).replace("|", "/")])
    return ms.markdown_table(hdr, lines)


def readme_table(rows_by, holes) -> str:
    hdr = ["hole", "kind", "model", "size", "corner [deg]", "project: verdict / gap / angle [deg] / time [s]",
           "OCCT tuned: verdict / gap / angle [deg] / time [s]"]
    lines = []
    for h in holes:
        p, o = rows_by.get((h.name, "project")), rows_by.get((h.name, "occt"))
        inp = (p or {}).get("input", {})
        lines.append([h.name, h.kind, h.model.replace(rc.PART, "part "), _g(inp.get("size"), "{:.3g}"),
                      _g(inp.get("corner_deg"), "{:.2g}"), cell(p) if p else "", cell(o) if o else ""])
    return ms.markdown_table(hdr, lines).replace("|  |", "| |")


LEGEND = ("verdict: **bars** = one closed valid solid (for the open models: a valid shell with only "
          "the model's own free edges) with gap <= 1e-6 and angle <= 0.01 deg; **data** = closed and valid, "
          "misses the bars only where the data permit no less: every point's gap within max(1e-6, the nearest "
          "hole edge's offset from its face, a corner's gap between its edges' ends within 0.2 times its shorter "
          "edge) and angle within 0.01 deg plus the nearest edge's tilt off its face's tangent plane there "
          "and, near a corner whose faces meet at an angle, the angle a "
          "tangent-continuous fill must turn from that face there, and along a crease (an edge whose face "
          "lies more than 45 deg off the one tangent plane a tangent-continuous fill can have at one of its "
          "corners where the loop turns by more than 45 deg, or whose face leaves by more than 10 deg all along "
          "it the plane a hole lies on that another of its faces is tangent to: a sharp edge of the part) up to "
          "that angle all along it (`_measure.DataPermits`); "
          "**tol** = closed and valid, "
          "misses the bars but is within the input's own tolerance (every edge's gap within that edge's "
          "tolerance, every angle within the intact model's own angle across the edge); **ok** = closed and "
          "valid, neither; **WRONG** = closed and valid but beyond what the data permit by more than 0.5 deg "
          "or 1e-4 (folded or off); "
          "NOT CLOSED / INVALID; FillError (the package refused, message shown); timeout (stopped after "
          "--timeout s); n/a (OCCT's filler takes one loop). gap: hole edges to the fill and the fill's own "
          "edges (3D curve vs surface at the pcurve), the larger; angle: fill vs adjacent face normals along "
          "the hole edges; corner: the largest angle between the two faces around a hole corner (where it "
          "is large no G1 fill exists near that corner); size: diagonal of the hole's bounding box (model "
          "units).")


def write_outputs(rows_by, holes, started, args, elapsed) -> str:
    present = {m for _, m in rows_by}
    lines = [summary(rows_by, holes, m)[0] for m in METHODS if m in present]
    ratio, nr = time_ratio(rows_by, holes)
    lines.append(f"median time ratio project/OCCT over the {nr} holes where OCCT's result is closed and valid "
                 f"and the project filled: {ratio:.3g}")
    if {"project", "occt"} <= present:
        lines.append(fairness_compare(rows_by, holes))
    summ = "\n".join(f"- {x}" for x in lines)
    kinds = {}
    for h in holes:
        kinds[h.kind] = kinds.get(h.kind, 0) + 1
    comp = ", ".join(f"{k} {v}" for k, v in kinds.items())
    reused = sorted({m for (_, m), r in rows_by.items() if r.get("reused")})
    head = (f"Measured {started} by `{ms.command_line()}` (commit {ms.git_head()}; timeout {args.timeout:g} s per "
            f"fill, {args.points} points per edge; the whole run took {elapsed / 60:.1f} min"
            + (f"; the rows of {', '.join(reused)} taken from {Path(args.reuse).name} (written "
               f"{time.strftime('%Y-%m-%d %H:%M', time.localtime(Path(args.reuse).stat().st_mtime))}), "
               "an earlier run's --json, measured as that run measured them" if reused else "")
            + f"). {len(holes)} holes ({comp}).\n\n")
    body = (head + summ + "\n\n" + LEGEND + "\n\n")
    if not args.no_results:
        RESULTS.write_text("# Real parts: the project vs OCCT's tuned filler\n\nWritten by "
                           "`benchmarks/bench_real.py` (method in its docstring); "
                           f"{ms.machine_note()}.\n\n" + body + full_table(rows_by, holes) + "\n")
        start, end = "<!-- bench_real:start -->", "<!-- bench_real:end -->"
        text = README.read_text()
        if start in text and end in text:
            a, b = text.index(start) + len(start), text.index(end)
            README.write_text(text[:a] + "\n" + body + readme_table(rows_by, holes) + "\n" + text[b:])
    return summ


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", default=str(rc.DEFAULT_FOLDER),
                    help="the real models' folder (default %(default)s)")
    ap.add_argument("--only", help="comma-separated hole names (default: the whole corpus)")
    ap.add_argument("--timeout", type=float, default=120.0,
                    help="seconds one fill may take before it is stopped (default %(default)s)")
    ap.add_argument("--points", type=int, default=200,
                    help="points per hole edge, and one more along each fill edge (default %(default)s)")
    ap.add_argument("--methods", default="project,occt",
                    help=f"comma-separated, among {','.join(METHODS)} (default %(default)s)")
    ap.add_argument("--json", metavar="FILE", help="also write the raw rows as JSON")
    ap.add_argument("--reuse", metavar="FILE",
                    help="take the rows of a --json file of an earlier run for the methods it has and "
                         "run only the others (OCCT's results do not depend on the package's code)")
    ap.add_argument("--no-results", action="store_true",
                    help="do not write benchmarks/RESULTS_real.md and the README table")
    ap.add_argument("--worker", nargs=2, metavar=("HOLE", "METHOD"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.worker:
        row = worker(*args.worker, args.folder, args.timeout, args.points)
        print(MARK + json.dumps(row), flush=True)
        return 0

    holes = list(rc.CORPUS)
    if args.only:
        names = args.only.split(",")
        unknown = [n for n in names if n not in {h.name for h in holes}]
        if unknown:
            ap.error(f"unknown hole: {', '.join(unknown)}")
        holes = [h for h in holes if h.name in names]
    if not rc.models_present(args.folder):
        skipped = [h for h in holes if not h.model.startswith(rc.PART)]
        if skipped:
            print(f"{args.folder}: no such folder; the {len(skipped)} holes in real models are skipped",
                  file=sys.stderr)
        holes = [h for h in holes if h.model.startswith(rc.PART)]
    methods = args.methods.split(",")
    started, t0 = ms.today(), time.perf_counter()
    rows_by = {}
    reused = {}
    if args.reuse:
        reused = {(r["hole"], r["method"]): dict(r, reused=True) for r in json.loads(Path(args.reuse).read_text())}
    for h in holes:
        for m in methods:
            r = reused.get((h.name, m)) or run_one(h.name, m, args)
            rows_by[(h.name, m)] = r
            print(f"{h.name:30s} {m:8s} {cell(r)}  [{r.get('wall_s', 0):.0f} s]", file=sys.stderr, flush=True)
    elapsed = time.perf_counter() - t0
    if args.json:
        Path(args.json).write_text(json.dumps([dict(r, hole=k[0]) for k, r in rows_by.items()], indent=1))
    if args.only:  # a partial run never overwrites the corpus-wide results
        args.no_results = True
    print(write_outputs(rows_by, holes, started, args, elapsed))
    print(readme_table(rows_by, holes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
