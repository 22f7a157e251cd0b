"""Shared helpers of the benchmarks: independent measurements of a fill, and RESULTS.md.

Every figure here is computed from the shapes with plain OCP calls, never from
the project's own report, so the project and OCCT's filler are judged alike.
"""
from __future__ import annotations

import datetime
import math
import os
import platform
import re
import statistics
import subprocess
import sys
from pathlib import Path

RESULTS = Path(__file__).with_name("RESULTS.md")


def static(cls, name):
    """A static OCP method under either binding's spelling (``Face_s`` in OCP 7.9)."""
    fn = getattr(cls, name + "_s", None) or getattr(cls, name, None)
    if fn is None:
        raise AttributeError(f"{cls.__name__} has neither {name}_s nor {name}")
    return fn


def topods(x):
    """The TopoDS_Shape of a CadQuery/build123d object (or the shape itself)."""
    return x.wrapped if hasattr(x, "wrapped") else x


def sub_shapes(shape, kind) -> list:
    """Sub-shapes of ``kind`` (a TopAbs enum), in explorer order, downcast."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID, TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    cast = {TopAbs_EDGE: "Edge", TopAbs_FACE: "Face", TopAbs_SHELL: "Shell",
            TopAbs_SOLID: "Solid", TopAbs_WIRE: "Wire"}[kind]
    down = static(TopoDS, cast)
    out = []
    ex = TopExp_Explorer(topods(shape), kind)
    while ex.More():
        out.append(down(ex.Current()))
        ex.Next()
    return out


def edge_faces(shell):
    """Map from every edge of ``shell`` to its adjacent faces (indexed data map)."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape
    amap = TopTools_IndexedDataMapOfShapeListOfShape()
    static(TopExp, "MapShapesAndAncestors")(topods(shell), TopAbs_EDGE, TopAbs_FACE, amap)
    return amap


def adjacent_face(amap, edge):
    """The (first) face of the shell around a hole edge."""
    from OCP.TopoDS import TopoDS
    return static(TopoDS, "Face")(amap.FindFromKey(topods(edge)).First())


# --- measurements --------------------------------------------------------------------------

def _normal(face, u, v):
    """Unit normal of a face at (u, v), reversed with a REVERSED face; None where undefined."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.TopAbs import TopAbs_REVERSED
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face), u, v, 1, 1e-9)
    if not props.IsNormalDefined():
        return None
    n = props.Normal()
    if face.Orientation() == TopAbs_REVERSED:
        n.Reverse()
    return n


class _FillFace:
    """A fill face ready for point projection: its surface, UV box and classifier."""

    def __init__(self, face):
        from OCP.BRep import BRep_Tool
        from OCP.BRepTools import BRepTools
        self.face = face
        self.surface = static(BRep_Tool, "Surface")(face)  # location applied
        self.box = static(BRepTools, "UVBounds")(face)  # (umin, umax, vmin, vmax)

    def project(self, p):
        """(distance, u, v, inside) of the surface point nearest to p, searched in the
        face's UV box; inside: the (u, v) is IN or ON the trimmed face."""
        from OCP.BRepClass import BRepClass_FaceClassifier
        from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
        from OCP.gp import gp_Pnt2d
        from OCP.ShapeAnalysis import ShapeAnalysis_Surface
        from OCP.TopAbs import TopAbs_OUT
        u0, u1, v0, v1 = self.box
        du, dv = 0.02 * (u1 - u0), 0.02 * (v1 - v0)
        pr = GeomAPI_ProjectPointOnSurf(p, self.surface, u0 - du, u1 + du, v0 - dv, v1 + dv)
        if pr.NbPoints() > 0:
            d = pr.LowerDistance()
            u, v = pr.LowerDistanceParameters()
        else:  # Extrema found nothing (rare): ShapeAnalysis' projection has fallbacks
            sas = ShapeAnalysis_Surface(self.surface)
            uv = sas.ValueOfUV(p, 1e-9)
            u, v = uv.X(), uv.Y()
            d = p.Distance(sas.Value(uv))
        # ON within a tolerance generous enough for a point on the face's own boundary
        tol = 1e-4 * max(u1 - u0, v1 - v0, 1e-9)
        state = BRepClass_FaceClassifier(self.face, gp_Pnt2d(u, v), tol).State()
        return d, u, v, state != TopAbs_OUT


def boundary_figures(fill_faces, shell, holes, n=50) -> dict:
    """Gap and normal angle along every hole edge, measured against the fill faces.

    At n points per edge (uniform in the edge's parameter, ends excluded): the
    gap is the distance from the edge point to the nearest fill surface point
    (GeomAPI_ProjectPointOnSurf on the fill's surface, searched within the
    face's UV box; the nearest point is then classified against the trimmed
    face); the angle is between the fill's normal there and the adjacent
    face's normal at the edge point (through the edge's pcurve on that face),
    each normal taken with its face's orientation.  A fill face made
    elsewhere (OCCT's) has an arbitrary orientation before sewing, so each
    fill face's orientation is decided once, by the sign of the median
    normal dot product over its points; a local fold of the fill then shows
    as an angle near 180 degrees.

    Args:
        fill_faces: the fill's faces (TopoDS or CadQuery).
        shell: the open shell whose holes were filled (its edges and faces).
        holes: per hole its wires (edges of ``shell``).
        n: points per edge.

    Returns:
        dict(max_gap, max_angle_deg, points, outside): outside counts the points
        whose nearest fill point lies outside every trimmed fill face.
    """
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_EDGE
    ffs = [_FillFace(topods(f)) for f in fill_faces]
    amap = edge_faces(shell)
    gaps, outside = [], 0
    dots = {i: [] for i in range(len(ffs))}
    for hole in holes:
        for wire in hole:
            for edge in sub_shapes(wire, TopAbs_EDGE):
                adj = adjacent_face(amap, edge)
                c3 = BRepAdaptor_Curve(edge)
                c2 = BRepAdaptor_Curve2d(edge, adj)
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                for k in range(n):
                    t = t0 + (t1 - t0) * (k + 0.5) / n
                    p = c3.Value(t)
                    best = None
                    for i, ff in enumerate(ffs):
                        d, u, v, inside = ff.project(p)
                        key = (not inside, d)  # prefer projections inside a trimmed face
                        if best is None or key < best[0]:
                            best = (key, i, d, u, v, inside)
                    _, i, d, u, v, inside = best
                    gaps.append(d)
                    outside += not inside
                    uv = c2.Value(t)
                    na = _normal(adj, uv.X(), uv.Y())
                    nf = _normal(ffs[i].face, u, v)
                    if na is not None and nf is not None:
                        dots[i].append(na.Dot(nf))
    angles = []
    for ds in dots.values():
        if not ds:
            continue
        sign = 1.0 if statistics.median(ds) >= 0 else -1.0
        angles += [math.degrees(math.acos(max(-1.0, min(1.0, sign * c)))) for c in ds]
    return dict(max_gap=max(gaps), max_angle_deg=max(angles) if angles else float("nan"),
                points=len(gaps), outside=outside)


def solid_figures(shape, volume) -> dict:
    """Is ``shape`` one closed, valid solid, and how far is its volume from ``volume``?

    Returns:
        dict(solids, closed, valid, vol_err): closed means one solid and no free
        edges (ShapeAnalysis_FreeBounds); valid is BRepCheck_Analyzer's verdict;
        vol_err is |V - volume| / volume.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_SOLID
    s = topods(shape)
    solids = len(sub_shapes(s, TopAbs_SOLID))
    fb = ShapeAnalysis_FreeBounds(s)
    free = sum(len(sub_shapes(w, TopAbs_EDGE)) for w in (fb.GetClosedWires(), fb.GetOpenWires())
               if not w.IsNull())
    props = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(s, props)
    return dict(solids=solids, closed=solids == 1 and free == 0,
                valid=bool(BRepCheck_Analyzer(s).IsValid()),
                vol_err=abs(abs(props.Mass()) - volume) / volume)


def surface_sizes(fill_faces) -> list[tuple[int, int, int, int]]:
    """(u degree, v degree, #u poles, #v poles) of each fill face's B-spline surface
    (converted with GeomConvert when the surface is of another kind)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineSurface
    from OCP.GeomConvert import GeomConvert
    out = []
    for f in fill_faces:
        s = static(BRep_Tool, "Surface")(topods(f))
        if not isinstance(s, Geom_BSplineSurface):
            s = static(GeomConvert, "SurfaceToBSplineSurface")(s)
        out.append((s.UDegree(), s.VDegree(), s.NbUPoles(), s.NbVPoles()))
    return out


def sew(shell, fill_faces, tol=1e-4):
    """Sew the shell's faces and the fill into a solid, as a plain-OCCT user would:
    BRepBuilderAPI_Sewing, then BRepBuilderAPI_MakeSolid and ShapeFix_Solid when the
    sewing gives one shell of all the faces; else the raw sewn shape."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    faces = sub_shapes(shell, TopAbs_FACE) + [topods(f) for f in fill_faces]
    sewer = BRepBuilderAPI_Sewing(tol)
    for f in faces:
        sewer.Add(f)
    sewer.Perform()
    sewn = sewer.SewedShape()
    shells = sub_shapes(sewn, TopAbs_SHELL)
    if len(shells) != 1 or len(sub_shapes(shells[0], TopAbs_FACE)) != len(faces):
        return sewn
    fix = ShapeFix_Solid(BRepBuilderAPI_MakeSolid(shells[0]).Solid())
    fix.Perform()
    return fix.Solid()


# --- reporting -----------------------------------------------------------------------------

def median(xs):
    return statistics.median(xs) if xs else float("nan")


def machine_note() -> str:
    """One line about the machine and the versions."""
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        load = "load average ?"
    vers = []
    for mod in ("numpy", "scipy", "cadquery"):
        try:
            vers.append(f"{mod} {__import__(mod).__version__}")
        except Exception:
            pass
    try:
        from importlib.metadata import version
        vers.append(f"OCP {version('cadquery-ocp-novtk')}")
    except Exception:
        try:
            from importlib.metadata import version
            vers.append(f"OCP {version('cadquery-ocp')}")
        except Exception:
            pass
    return (f"{platform.system()} {platform.machine()}, {cpu}, {os.cpu_count()} logical cores "
            f"(shared with other jobs: timings are noisy, medians reported), {load} at start; "
            f"Python {platform.python_version()}, " + ", ".join(vers))


def git_head() -> str:
    """The short commit, with "+ local changes" when the package's files differ from it."""
    def git(*a):
        return subprocess.run(["git", *a], capture_output=True, text=True,
                              cwd=Path(__file__).parent).stdout.strip()
    try:
        head = git("rev-parse", "--short", "HEAD") or "?"
        return head + (" + local changes" if git("status", "--porcelain", "--", "../cq_biharmonic") else "")
    except OSError:
        return "?"


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def write_section(key: str, title: str, body: str, path: Path = RESULTS) -> None:
    """Put ``body`` under ``title`` in RESULTS.md between markers named ``key``,
    replacing that section if it is there and keeping the others."""
    start, end = f"<!-- {key}:start -->", f"<!-- {key}:end -->"
    block = f"{start}\n## {title}\n\n{body.rstrip()}\n{end}\n"
    text = path.read_text() if path.exists() else (
        "# Benchmark results\n\nWritten by the scripts in this folder; rerun them to refresh "
        "a section.\n\n")
    pat = re.compile(re.escape(start) + r".*?" + re.escape(end) + r"\n?", re.S)
    text = pat.sub(lambda _: block, text) if pat.search(text) else text.rstrip() + "\n\n" + block
    path.write_text(text)


def command_line() -> str:
    return "python " + " ".join([os.path.relpath(sys.argv[0])] + sys.argv[1:])


def today() -> str:
    return datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
