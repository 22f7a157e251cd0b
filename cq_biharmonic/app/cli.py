"""The ``cq-biharmonic`` command: list and fill the holes of STEP/BREP files, run a demo.

    cq-biharmonic holes part.step
    cq-biharmonic fill part.step -o filled.step [--hole N ...] [--report r.json] [--png p.png] [--zebra z.png]
    cq-biharmonic fill parts/*.step -o out/ [--jobs N] [--format step|brep] [--report batch.json]
    cq-biharmonic demo [--out-dir DIR]

Progress goes to stderr, results to stdout.  Exit status: 0 success, 1 failure
(a one-line reason on stderr: unreadable file, hole that cannot be filled,
--strict tolerance miss...), 2 bad command line, 130 interrupted.  Python
tracebacks are shown only with ``--debug``.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

PROG = "cq-biharmonic"

EPILOG = """\
exit status: 0 success, 1 failure (one-line reason on stderr), 2 bad command line.
Run '%(prog)s COMMAND --help' for the options of each command."""


# --------------------------------------------------------------------------- helpers

class _Log:
    """Progress lines on stderr (silenced by --quiet)."""

    def __init__(self, quiet: bool):
        self.quiet = quiet

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)


def _one_line(msg: str) -> str:
    return " ".join(str(msg).split())


def _surface_name(face) -> str:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    t = BRepAdaptor_Surface(face).GetType()
    name = getattr(t, "name", str(t)).split(".")[-1]
    return name.replace("GeomAbs_", "").replace("SurfaceOf", "").lower()


def _volume(shape, any_type: bool = False) -> float | None:
    """The volume of a solid (None for a shell, unless any_type)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_SOLID

    from ..occt.compat import static
    if shape.ShapeType() != TopAbs_SOLID and not any_type:
        return None
    props = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(shape, props)
    return props.Mass()


def _bbox(shapes_) -> tuple[float, float, float]:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    from ..occt.compat import static
    box = Bnd_Box()
    for s in shapes_:
        static(BRepBndLib, "Add")(s, box, False)
    lo, hi = box.CornerMin(), box.CornerMax()   # (Bnd_Box.Get() is not bound in OCP 8)
    return hi.X() - lo.X(), hi.Y() - lo.Y(), hi.Z() - lo.Z()


def _json_safe(x):
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def _error_message(e: BaseException) -> str:
    """The one-line reason the command line gives for a failure (after 'cq-biharmonic: error: ')."""
    from ..errors import FillError
    if isinstance(e, FillError):
        return _one_line(e)
    if isinstance(e, OSError):
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        return f"{where}{e.strerror or _one_line(e)}"
    return (f"unexpected {type(e).__name__}: {_one_line(e) or 'no message'} "
            "(rerun with --debug for the traceback and please report it)")


def _hole_rows(loops) -> list[dict]:
    """Per loop (= hole of the listing): edges, corners, length, size, adjacent surface types."""
    rows = []
    for i, lp in enumerate(loops):
        types: dict[str, int] = {}
        for le in lp.edges:
            name = _surface_name(le.face) if le.face is not None else "none"
            types[name] = types.get(name, 0) + 1
        size = _bbox([le.edge for le in lp.edges])
        dx, dy, dz = (v if v > 1e-6 * max(size) else 0.0 for v in size)
        rows.append(dict(hole=i, edges=len(lp.edges), corners=len(lp.corners), length=lp.length(),
                         size=[dx, dy, dz], adjacent=types, edge_list=[_edge_row(k, le) for k, le in
                                                                       enumerate(lp.edges)]))
    return rows


def _edge_row(k: int, le) -> dict:
    """One edge of a hole for the listing: its position along the loop (the EDGE of
    ``--edge-continuity LOOP.EDGE=LEVEL``), length, midpoint and adjacent surface type."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    c = BRepAdaptor_Curve(le.edge)
    m = c.Value(0.5 * (c.FirstParameter() + c.LastParameter()))
    return dict(edge=k, length=le.length(), mid=[m.X(), m.Y(), m.Z()],
                adjacent=_surface_name(le.face) if le.face is not None else "none")


def _adjacent_text(types: dict) -> str:
    return ", ".join(f"{k} x{v}" if v > 1 else k for k, v in sorted(types.items()))


class _HoleLog:
    """The per-hole progress lines of one fill, told by :func:`cq_biharmonic.fill_holes`'
    ``progress`` callback (an instance is that callback); collects each hole's seconds.

    ``sizes`` holds per hole its number of loops and of edges.  :meth:`start` announces
    the first hole; each call announces the end of one hole and the start of the next.
    """

    def __init__(self, log: _Log, labels: list[str], sizes: list[tuple[int, int]]):
        self.log, self.labels, self.sizes = log, labels, sizes
        self.timings: list[float] = []

    def _line(self, i: int, what: str) -> None:
        n = len(self.labels)
        label = self.labels[i] if i < n else f"hole {i}"
        self.log(f"[{i + 1}/{n}] {label}: {what}")

    def _filling(self, i: int) -> None:
        nl, ne = self.sizes[i] if i < len(self.sizes) else (1, 0)
        self._line(i, f"{nl} loop{'s' if nl > 1 else ''}, {ne} edge{'s' if ne > 1 else ''}: filling ...")

    def start(self) -> None:
        if self.labels:
            self._filling(0)

    def __call__(self, done: int, total: int, info) -> None:
        self.timings.append(info.seconds)
        how = ("an analytic surface, no mesh" if info.domain == "analytic" else
               f"{info.mesh_vertices} mesh vertices, domain by {info.domain}")
        self._line(done - 1, f"done in {info.seconds:.2f} s ({how})")
        if done < total:
            self._filling(done)


def _parse_hole_specs(specs: list[str] | None, count: int, src: str) -> list[list[int]] | None:
    """``--hole`` values -> groups of loop indices (``"2"`` or ``"0,1"``: outer loop first)."""
    from ..errors import FillError
    if not specs:
        return None
    groups, seen = [], set()
    for spec in specs:
        try:
            idx = [int(p) for p in spec.split(",") if p.strip() != ""]
        except ValueError:
            raise FillError(f"--hole {spec!r}: expected a hole number, or numbers joined by commas "
                            "(loops of one hole, outer first), e.g. --hole 0 or --hole 0,1") from None
        if not idx:
            raise FillError(f"--hole {spec!r}: no hole number")
        for i in idx:
            if not 0 <= i < count:
                rng = f"0-{count - 1}" if count > 1 else "0"
                raise FillError(f"--hole {i}: {src} has {count} hole{'s' if count != 1 else ''} ({rng}); "
                                f"see '{PROG} holes {src}'")
            if i in seen:
                raise FillError(f"--hole {i} is given twice")
            seen.add(i)
        groups.append(idx)
    return groups


def _summary(res, labels: list[str], timings: list[float]) -> str:
    rep = res.report
    lines = [f"{'hole':<10} {'edges':>5} {'max gap':>10} {'max angle':>10} {'time(s)':>8}  ok"]
    for hi, label in enumerate(labels):
        es = [e for e in rep.edges if e.hole == hi]
        gap = max((e.gap for e in es), default=0.0)
        angs = [e.angle_deg for e in es if e.continuity != "G0" and not math.isnan(e.angle_deg)]
        ang = f"{max(angs):10.5f}" if angs else f"{'-':>10}"
        t = f"{timings[hi]:8.2f}" if hi < len(timings) else f"{'':8}"
        lines.append(f"{label:<10} {len(es):5d} {gap:10.2e} {ang} {t}  "
                     f"{'yes' if all(e.ok for e in es) else 'NO'}")
    lines.append(f"tolerances: gap {rep.tolerance:.1e}, angle {rep.angle_tolerance:g} deg; "
                 f"result {'closed' if rep.closed else 'OPEN'}, {'valid' if rep.valid else 'INVALID'}")
    lines += [f"note: {n}" for n in rep.notes]
    return "\n".join(lines)


# --------------------------------------------------------------------------- commands

def _default_groups(shape, loops) -> list[list[int]]:
    """The holes fill_holes fills by default, as lists of loop numbers (one per loop,
    except loops on separate pieces of the shell that only a fill of both can join)."""
    from ..occt.loops import Topology, group_by_pieces
    groups, _ = group_by_pieces(Topology(shape), loops)
    index = {id(lp): i for i, lp in enumerate(loops)}
    return [[index[id(lp)] for lp in g] for g in groups]


def _read(path, timeout):
    """read_shape, with what OCCT skipped in the file said on stderr (one line each)."""
    import warnings

    from ..errors import ReadWarning
    from .files import read_shape
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ReadWarning)
        shape = read_shape(path, timeout=timeout)
    for w in caught:
        if issubclass(w.category, ReadWarning):
            print(f"cq-biharmonic: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return shape


def cmd_holes(args, log: _Log) -> int:
    from OCP.TopAbs import TopAbs_FACE

    from ..occt.compat import shapes
    from ..occt.loops import find_loops
    log(f"reading {args.file} ...")
    shape = _read(args.file, args.read_timeout)
    loops = find_loops(shape)
    rows = _hole_rows(loops)
    if args.json:
        print(json.dumps(_json_safe(dict(file=str(args.file), faces=len(shapes(shape, TopAbs_FACE)),
                                         holes=rows)), indent=2))
        return 0
    nf = len(shapes(shape, TopAbs_FACE))
    if not rows:
        print(f"{args.file}: {nf} faces, no holes (every edge borders two faces)")
        return 0
    print(f"{args.file}: {nf} faces, {len(rows)} hole{'s' if len(rows) > 1 else ''} "
          f"(one per open loop, longest first)")
    print(f"{'hole':>4} {'edges':>5} {'corners':>7} {'length':>10}  {'size (x y z)':<28} adjacent surfaces")
    for r in rows:
        size = " x ".join(f"{v:.4g}" for v in r["size"])
        print(f"{r['hole']:4d} {r['edges']:5d} {r['corners']:7d} {r['length']:10.4g}  {size:<28} "
              f"{_adjacent_text(r['adjacent'])}")
    print(f"fill them with: {PROG} fill {args.file} -o OUT.step [--hole N ...] "
          "(--hole 0,1 fills loops 0 and 1 as one multiply connected hole, outer first; "
          "--edge-continuity N.K=G2 gives edge K of hole N its own continuity: --json lists the edges)")
    return 0


def _check_output(out: str, inp: str | None) -> None:
    from ..errors import FillError
    from .files import file_format, same_file
    file_format(out)
    if inp is not None and same_file(out, inp):
        raise FillError(f"{out}: refusing to overwrite the input file; choose another output name")
    folder = Path(out).parent
    if str(folder) and not folder.is_dir():
        raise FillError(f"{out}: the folder {folder} does not exist")


def cmd_fill(args, log: _Log) -> int:
    """``fill``: one file into the file OUT (below), or several files or folders into the
    folder OUT (:mod:`cq_biharmonic.app.batch`)."""
    from .batch import batch_form, cmd_batch
    if batch_form(args):
        return cmd_batch(args, log)
    args.file = args.inputs[0]
    return _fill_single(args, log)


def _fill_single(args, log: _Log) -> int:
    from ..errors import FillError
    from .files import file_format, same_file
    _check_output(args.output, args.file)
    if args.format is not None and file_format(args.output) != args.format:
        args.parser.error(f"--format {args.format}: the output {args.output} is "
                          f"{file_format(args.output).upper()} by its extension (--format is for a folder OUT)")
    extras = ((args.report, "--report"), (args.png, "--png"), (args.zebra, "--zebra"))
    for i, (extra, what) in enumerate(extras):
        if extra is not None and (same_file(extra, args.file) or same_file(extra, args.output)):
            raise FillError(f"{what} {extra}: would overwrite the input or the output file")
        for other, other_what in extras[:i]:
            if extra is not None and other is not None and same_file(extra, other):
                raise FillError(f"{what} {extra}: the same file as {other_what}")
    if args.png is not None or args.zebra is not None:
        from .plot import require_matplotlib
        require_matplotlib()
    f = _read_and_fill(args.file, args.output, _fill_options(args), args.hole, args.read_timeout, log)
    res, groups = f.res, f.groups
    if args.report is not None:
        _write_json(args.report, _report_doc(args.file, args.output, _fill_options(args), f), "report")
        log(f"wrote {args.report}")
    for picture, kind in ((args.png, "curvature"), (args.zebra, "zebra")):
        if picture is not None:
            from .plot import plot_result
            log(f"drawing {picture} ...")
            plot_result(res, picture, kind=kind, title=f"{Path(args.file).name} filled")
            log(f"wrote {picture}")
    print(_summary(res, f.labels, f.timings))
    if args.verbose:
        print(res.report)
    vol = f.volume
    kind = "solid" if vol is not None else "shell"
    print(f"wrote {args.output}: one {kind}" + (f", volume {vol:.6g}" if vol is not None else "") +
          f"; {len(groups)} hole{'s' if len(groups) > 1 else ''} filled in {f.seconds:.2f} s")
    if not res.report.ok:
        bad = sum(not e.ok for e in res.report.edges)
        why = "the result is not a valid solid" if not res.report.valid else \
            f"{bad} edge{'s' if bad > 1 else ''} miss the tolerances"
        print(f"{PROG}: warning: {why} (see the table; --strict makes this an error)", file=sys.stderr)
    return 0


def _fill_options(args) -> dict:
    """The keyword options of :func:`cq_biharmonic.fill_holes` given on the command line."""
    out = dict(continuity=args.continuity, tension=args.tension, tolerance=args.tolerance,
               angle_tolerance=args.angle_tolerance, resolution=args.resolution, domain=args.domain,
               strict=args.strict, cross=args.cross, reference=args.reference)
    if getattr(args, "edge_continuity", None):
        out["edge_continuity"] = list(args.edge_continuity)
    return out


def _edge_continuity(specs: list[str], loops: list, src: str) -> list[tuple]:
    """``--edge-continuity`` specs (each "LOOP.EDGE=LEVEL", several comma-separated) as
    (edge, level) pairs for :func:`cq_biharmonic.fill_holes`: LOOP the number of
    'holes FILE', EDGE the edge's position along that loop (0 first)."""
    from ..errors import FillError
    out = []
    for spec in specs:
        for item in spec.split(","):
            where, _, level = item.strip().partition("=")
            loop, _, edge = where.partition(".")
            try:
                li, ei = int(loop), int(edge)
            except ValueError:
                raise FillError(f"--edge-continuity {item!r}: expected LOOP.EDGE=LEVEL, e.g. 0.2=G2 (edge 2 "
                                "of hole 0 of 'holes FILE')") from None
            if not 0 <= li < len(loops):
                raise FillError(f"--edge-continuity {item!r}: {src} has holes 0 to {len(loops) - 1}")
            if not 0 <= ei < len(loops[li].edges):
                raise FillError(f"--edge-continuity {item!r}: hole {li} has edges 0 to {len(loops[li].edges) - 1}")
            out.append((loops[li].edges[ei].edge, level.strip().upper()))
    return out


@dataclass
class _Filled:
    """One file's fill: the result, the holes filled (loop indices per hole) and their
    labels, each hole's seconds, the result's volume (None for a shell) and the fill's
    seconds (from the first hole to the last)."""
    res: Any
    groups: list[list[int]]
    labels: list[str]
    timings: list[float]
    volume: float | None
    seconds: float


def _read_and_fill(src, out, options: dict, hole_specs: list[str] | None, read_timeout: float, log: _Log,
                   on_holes: Callable[[int], None] | None = None, progress: Callable | None = None) -> _Filled:
    """Read ``src``, fill its holes (all, or those of ``--hole`` specs) with ``options``,
    write the result to ``out``; progress lines through ``log``.

    ``on_holes(n)`` is told how many holes will be filled once the file is read, and
    ``progress`` is passed on to :func:`cq_biharmonic.fill_holes` (after the lines).

    Raises:
        FillError: unreadable file, no holes, bad ``--hole``, a fill or write failure.
    """
    from ..errors import FillError
    from ..occt.loops import find_loops
    from .api import fill_holes
    from .files import write_shape
    log(f"reading {src} ...")
    shape = _read(src, read_timeout)
    loops = find_loops(shape)
    if not loops:
        raise FillError(f"{src}: the shape has no holes (every edge borders two faces)")
    options = dict(options)
    if options.get("edge_continuity"):
        options["edge_continuity"] = _edge_continuity(options["edge_continuity"], loops, str(src))
    groups = _parse_hole_specs(hole_specs, len(loops), str(src))
    if groups is None:
        groups = _default_groups(shape, loops)
    labels = [f"hole {'+'.join(map(str, g))}" for g in groups]
    holes = [[[le.edge for le in loops[i].edges] for i in g] for g in groups]
    log(f"{len(loops)} hole{'s' if len(loops) > 1 else ''} in the file; filling {len(groups)}")
    if on_holes is not None:
        on_holes(len(groups))
    lines = _HoleLog(log, labels, [(len(g), sum(len(loops[i].edges) for i in g)) for g in groups])

    def tell(done: int, total: int, info) -> None:
        lines(done, total, info)
        if progress is not None:
            progress(done, total, info)
    t0 = time.perf_counter()
    lines.start()
    import warnings

    from ..errors import FillWarning
    with warnings.catch_warnings():   # a missed tolerance is said by the command line in its own words
        warnings.simplefilter("ignore", FillWarning)
        res = fill_holes(shape, holes, **options, progress=tell)
    seconds = time.perf_counter() - t0
    log(f"writing {out} ...")
    write_shape(res.shape, out, input_path=src)
    return _Filled(res, groups, labels, lines.timings, _volume(res.shape), seconds)


def _report_doc(src, out, options: dict, f: _Filled) -> dict:
    """The JSON report of one file's fill: input, output, options, volume, per-hole
    figures, then the continuity report (:meth:`Report.to_dict`)."""
    res = f.res
    rep = res.report.to_dict()
    holes = []
    for hi, (g, label) in enumerate(zip(f.groups, f.labels)):
        es = [e for e in res.report.edges if e.hole == hi]
        h = res.holes[hi]
        angs = [e.angle_deg for e in es if e.continuity != "G0" and not math.isnan(e.angle_deg)]
        holes.append(dict(hole=hi, label=label, loops=g, edges=len(es),
                          max_gap=max((e.gap for e in es), default=0.0),
                          max_angle_deg=max(angs, default=0.0), ok=all(e.ok for e in es),
                          mesh_vertices=h.mesh_vertices, domain=h.domain_method,
                          seconds=f.timings[hi] if hi < len(f.timings) else None))
    return dict(input=str(src), output=str(out), options=dict(options), volume=f.volume, holes=holes, **rep)


def _write_json(path, doc: dict, what: str) -> None:
    """Write ``doc`` as JSON (non-finite numbers as null) atomically: a temporary file, then renamed."""
    from ..errors import FillError
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(_json_safe(doc), fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise FillError(f"{path}: cannot write the {what} ({e.strerror or e})") from None


def demo_shape():
    """The demo's open shell: a 10 mm box with 2.5 mm fillets on every edge, its corner
    blend at (+x, +y, +z) removed (a 3-sided hole between three cylinders).

    Returns (TopoDS shell, intact solid's volume, description).  Uses
    :func:`cq_biharmonic.app.samples.box_corner` with CadQuery, plain OCP without it.
    """
    try:
        import cadquery  # noqa: F401
    except ImportError:
        return _demo_shape_ocp()
    from .samples import box_corner
    s = box_corner()
    return s.shell.wrapped, s.volume, "samples.box_corner (CadQuery)"


def _demo_shape_ocp():
    from OCP.BRep import BRep_Builder
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopoDS import TopoDS_Shell

    from ..occt.compat import shapes, static, unique
    box = BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, -5), 10.0, 10.0, 10.0).Shape()
    mk = BRepFilletAPI_MakeFillet(box)
    for e in unique(box, TopAbs_EDGE):
        mk.Add(2.5, e)
    mk.Build()
    solid = mk.Shape()
    b = BRep_Builder()
    shell = TopoDS_Shell()
    b.MakeShell(shell)
    corner = gp_Pnt(5, 5, 5)
    for f in shapes(solid, TopAbs_FACE):
        props = GProp_GProps()
        static(BRepGProp, "SurfaceProperties")(f, props)
        if props.CentreOfMass().Distance(corner) >= 2.5:
            b.Add(shell, f)
    return shell, _volume(solid, any_type=True), "filleted box built with OCP"


def cmd_demo(args, log: _Log) -> int:
    from ..errors import FillError
    from ..occt.loops import find_loops
    from .api import fill_holes
    from .files import write_shape
    out_dir = Path(args.out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise FillError(f"{out_dir}: cannot create the output folder ({e.strerror or e})") from None
    step, png = out_dir / "demo.step", out_dir / "demo.png"
    log("demo: a 10 mm box with 2.5 mm fillets, its corner blend removed (a 3-sided hole "
        "between three cylinders)")
    shell, intact, how = demo_shape()
    loops = find_loops(shell)
    log(f"shape: {how}; {len(loops)} hole, {sum(len(lp.edges) for lp in loops)} edges")
    lines = _HoleLog(log, [f"hole {i}" for i in range(len(loops))], [(1, len(lp.edges)) for lp in loops])
    lines.start()
    res = fill_holes(shell, progress=lines)
    write_shape(res.shape, step)
    log(f"wrote {step}")
    try:
        from .plot import plot_result
        plot_result(res, png, title="demo: filleted box corner")
        log(f"wrote {png}")
        wrote_png = True
    except FillError as e:  # matplotlib missing: the demo still fills and writes STEP
        log(f"{PROG}: warning: no picture: {_one_line(e)}")
        wrote_png = False
    print("continuity report (gap in mm, angle between the normals of the fill and its neighbour):")
    print(res.report)
    vol = _volume(res.shape)
    if vol is not None:
        print(f"volume {vol:.4f} mm^3; intact rounded box {intact:.4f} mm^3 "
              f"({100 * (vol - intact) / intact:+.3f}%)")
    print(f"wrote {step}" + (f" and {png}" if wrote_png else ""))
    return 0 if res.report.ok else 1


# --------------------------------------------------------------------------- parser

READ_TIMEOUT_S = 600.0


def _seconds(text: str) -> float:
    """argparse type: a positive number of seconds (inf allowed: no limit)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, not {text!r}")
    return v


def _positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser: the sub-commands holes, fill and demo."""
    from .. import __version__
    p = argparse.ArgumentParser(
        prog=PROG, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Fill holes in B-rep shells (STEP or BREP files) with ribbon-based biharmonic "
                    "patches: one smooth B-spline face per hole, tangent (G1) to the faces around it, "
                    "sewn into a closed solid.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    common = _common_parser()
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    _add_holes_parser(sub, common)
    _add_fill_parser(sub, common)
    _add_demo_parser(sub, common)
    return p


def _common_parser() -> argparse.ArgumentParser:
    """The options every sub-command takes (a parent parser, no help of its own)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", help="no progress messages on stderr")
    common.add_argument("--debug", action="store_true",
                        help="show the Python traceback of a failure (for bug reports)")
    common.add_argument("--read-timeout", type=_seconds, default=READ_TIMEOUT_S, metavar="S",
                        help="stop reading FILE after S seconds (OCCT's readers can loop forever on "
                             f"damaged files; default {READ_TIMEOUT_S:g})")
    return common


def _add_holes_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """The 'holes' sub-command: list the holes of a file."""
    h = sub.add_parser("holes", parents=[common], help="list the holes of a STEP/BREP file",
                       description="List the holes of a STEP or BREP file: one hole per open boundary "
                                   "loop (free edges, bordering one face), longest first, with its number "
                                   "of edges and corners, length, size (bounding box) and the surface "
                                   "types of the faces around it.  The numbers are the ones 'fill --hole' "
                                   "takes.")
    h.add_argument("file", metavar="FILE", help="STEP (.step, .stp) or BREP (.brep, .brp) file")
    h.add_argument("--json", action="store_true", help="print the list as JSON")
    h.set_defaults(func=cmd_holes)


def _add_fill_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """The 'fill' sub-command: fill holes of a file and write the result."""
    f = sub.add_parser(
        "fill", parents=[common], help="fill holes of a STEP/BREP file and write the result",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Fill all holes of FILE (or those given with --hole) and write the result to OUT, "
                    "STEP or BREP by OUT's extension.  OUT is written atomically and never over FILE.  "
                    "With several files or a folder, OUT is a folder: each file is filled on its own "
                    "(--jobs at a time, in worker processes) and written there under its own name; a "
                    "file that fails does not stop the others, and a table of the files is printed.",
        epilog="examples:\n"
               f"  {PROG} fill part.step -o filled.step\n"
               f"  {PROG} fill part.step -o filled.step --hole 1 --png fill.png --report fill.json\n"
               f"  {PROG} fill part.step -o filled.step --zebra zebra.png   # reflection lines of the fill\n"
               f"  {PROG} fill tube.brep -o tube_filled.brep --hole 0,1   # one hole bounded by loops 0 and 1\n"
               f"  {PROG} fill parts/*.step -o out/ --jobs 4 --report batch.json\n"
               f"  {PROG} fill parts/ -o out/ --format brep            # every STEP/BREP file of parts/\n"
               "exit status: 0 written (a missed tolerance is a warning unless --strict), 1 failure "
               "(several inputs: any file failed), 2 bad command line.")
    f.add_argument("inputs", metavar="FILE", nargs="+",
                   help="input STEP (.step, .stp) or BREP (.brep, .brp) file; several files, or a folder "
                        "(its STEP and BREP files, sorted), fill each into the folder OUT")
    f.add_argument("-o", "--output", metavar="OUT", required=True,
                   help="output file: .step/.stp writes STEP, .brep/.brp writes BREP; must differ from FILE.  "
                        "With several inputs or a folder: the output folder (created if missing), each "
                        "output named as its input")
    f.add_argument("--hole", metavar="N", action="append",
                   help="fill hole N (the numbers of 'holes FILE'); repeat for several holes; N,M,... "
                        "fills loops N, M, ... as one multiply connected hole, outer loop first "
                        "(default: every open loop, each its own hole)")
    _add_fill_options(f)
    f.add_argument("--report", metavar="JSON",
                   help="write the continuity report (per edge: gap, normal angle, ok) and per-hole "
                        "figures as JSON (several inputs: the whole batch, per file the same or its error)")
    f.add_argument("--png", metavar="PNG",
                   help="draw the mean curvature of the fill and its neighbouring faces and the normal "
                        "angle along the hole edges into a PNG (needs matplotlib; several inputs: a folder, "
                        "one NAME.png per file)")
    f.add_argument("--zebra", metavar="PNG",
                   help="draw the zebra (reflection lines) of the fill and its neighbouring faces into a "
                        "PNG: stripes break across a G0 edge, kink across G1, run on smoothly across G2 "
                        "(needs matplotlib; several inputs: a folder, one NAME.png per file, not the "
                        "--png folder)")
    f.add_argument("-j", "--jobs", type=_positive_int, default=1, metavar="N",
                   help="several inputs: fill N files at a time, each in a worker process (default: %(default)s)")
    f.add_argument("--format", choices=["step", "brep"], type=str.lower,
                   help="several inputs: write every output as STEP or BREP (default: the input's format)")
    f.add_argument("--strict", action="store_true",
                   help="fail (exit status 1, nothing written) when a tolerance is missed or the result "
                        "is not a valid solid, instead of warning")
    f.add_argument("-v", "--verbose", action="store_true", help="also print the per-edge report")
    f.set_defaults(func=cmd_fill, parser=f)


def _add_fill_options(f: argparse.ArgumentParser) -> None:
    """The fill's tuning options (continuity to cross), as for :func:`cq_biharmonic.fill_holes`."""
    f.add_argument("--continuity", type=str.upper, choices=["G0", "G1", "G2", "AUTO"], default="AUTO",
                   help="G1: tangent to the faces around the hole; G2: their curvature too (curvature "
                        "continuity); G0: position only; auto: G0 along creases (sharp edges of the part), "
                        "G2 where the neighbours' curvatures agree at the hole's vertices, else G1 "
                        "(default: %(default)s)")
    f.add_argument("--edge-continuity", metavar="LOOP.EDGE=LEVEL", action="append",
                   help="one edge's own continuity (G0, G1 or G2), mixed on one hole: EDGE is the "
                        "edge's position along hole LOOP of 'holes FILE' (0 first), e.g. 0.2=G2; "
                        "repeat, or comma-separate, for several edges")
    f.add_argument("--tension", type=float, default=1.0, metavar="T",
                   help="scale of the cross-boundary derivatives: 1 makes the patch isometric to its "
                        "domain at the boundary, larger values make it bulge (default: %(default)s)")
    f.add_argument("--tolerance", type=float, default=1e-6, metavar="TOL",
                   help="largest gap allowed between a hole edge and the fill, model units "
                        "(default: %(default)g)")
    f.add_argument("--angle-tolerance", type=float, default=0.01, metavar="DEG",
                   help="largest angle allowed between the normals of the fill and the adjacent face "
                        "along G1 edges, degrees (default: %(default)g)")
    f.add_argument("--resolution", type=int, default=1500, metavar="N",
                   help="about how many vertices the domain mesh of each hole has; more is slower and "
                        "closer (default: %(default)s)")
    f.add_argument("--domain", choices=["auto", "project", "develop", "rectangle", "polygon"], default="auto",
                   help="how the hole's loops are mapped to the plane: best-fit plane projection, "
                        "development of the loops, a rectangle (one loop of four corners), a convex "
                        "polygon (one loop, its corners on a circle), or chosen per hole (default: "
                        "%(default)s)")
    f.add_argument("--cross", choices=["auto", "perpendicular", "own"], default="auto",
                   help="cross-boundary direction of the ribbons: the B-spline face's own parameter "
                        "direction on edges that are its parameter lines and the perpendicular tangent "
                        "elsewhere, the perpendicular tangent everywhere, or the face's own direction on "
                        "every B-spline edge (default: %(default)s)")
    f.add_argument("--reference", choices=["quadric", "none"], default="quadric",
                   help="what the patch's fairness is measured against: the quadric best fitting the "
                        "hole's boundary (a hole whose boundary lies on a plane, sphere, cylinder or cone is "
                        "filled with it; on a plane, sphere, cylinder or torus exactly, as that analytic "
                        "surface), or the domain's plane, the paper's patch (default: %(default)s)")


def _add_demo_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """The 'demo' sub-command: fill the sample hole, write demo.step and demo.png."""
    d = sub.add_parser("demo", parents=[common], help="fill a sample hole, write demo.step and demo.png",
                       description="Build a 10 mm box with 2.5 mm fillets, remove its corner blend, fill "
                                   "the 3-sided hole, write demo.step and demo.png and print the "
                                   "continuity report.  Exit status 1 if a tolerance is missed.")
    d.add_argument("--out-dir", metavar="DIR", default=".",
                   help="folder for demo.step and demo.png, created if missing (default: the current folder)")
    d.set_defaults(func=cmd_demo)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (the console script exits with it)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    log = _Log(args.quiet)
    try:
        return args.func(args, log)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # FillError, OSError, a bug or an OCCT failure: one line, the traceback on request
        if args.debug:
            raise
        print(f"{PROG}: error: {_error_message(e)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
