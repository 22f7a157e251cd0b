"""Tests of the whole fill pipeline through the public API (``cq_biharmonic.fill_holes``).

Every figure is recomputed here with OCCT calls of its own, never read from the
package's report: the gap is the distance from points of the hole's edges to
the fill's surface (GeomAPI_ProjectPointOnSurf), and along each fill edge through
its pcurve on the fill; the angle is between the
normals (BRepLProp_SLProps) of the fill and of the face across the edge, as
oriented in the result solid, and the deviation from the removed face is an
exact distance to the analytic surface that was cut (sphere, torus).

The cases are built here: a sphere with a pentagonal region cut out, a torus
with a hexagonal hole on its negatively curved inner side, a filleted box with
its corner blend removed, a sphere with an annular hole.  Tests that need
CadQuery skip where it is not installed (the build123d 0.13 / OCP 8
environment); ``test_build123d_only_*`` run with build123d alone there.
"""
from __future__ import annotations

import hashlib
import math
import struct
from typing import NamedTuple

import numpy as np
import pytest
from OCP.BOPAlgo import BOPAlgo_Splitter
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepGProp import BRepGProp
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GProp import GProp_GProps
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.TopAbs import (
    TopAbs_EDGE,
    TopAbs_FACE,
    TopAbs_IN,
    TopAbs_REVERSED,
    TopAbs_SHELL,
    TopAbs_SOLID,
    TopAbs_VERTEX,
    TopAbs_WIRE,
)
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Shape

try:
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape as ShapeListMap
    from OCP.TopTools import TopTools_ListOfShape as ShapeList
except ImportError:  # OCP 8 moved the NCollection instances to OCP.collections
    from OCP.collections import IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher as ShapeListMap
    from OCP.collections import List_TopoDS_Shape as ShapeList
from OCP.gp import gp_Pnt

import cq_biharmonic as cqb

GAP_TOL = 1e-6          # model units: the package's default tolerance
ANGLE_TOL_DEG = 0.01    # degrees: the package's default angle tolerance
VOLUME_RTOL = 0.01      # the filled solid's volume against the intact solid's
N_SAMPLES = 40          # points per hole edge for the gap and angle


# --------------------------------------------------------------------------- OCP helpers

def static(cls, name):
    """``cls.name`` as OCP 7.9 (``name_s``) or OCP 8 (``name``, for some classes) spells it."""
    fn = getattr(cls, name + "_s", None) or getattr(cls, name, None)
    if fn is None:
        raise AttributeError(f"{cls.__name__} has neither {name}_s nor {name}")
    return fn


_CAST = {TopAbs_VERTEX: "Vertex", TopAbs_EDGE: "Edge", TopAbs_WIRE: "Wire", TopAbs_FACE: "Face",
         TopAbs_SHELL: "Shell", TopAbs_SOLID: "Solid"}


def topods(x):
    return x.wrapped if hasattr(x, "wrapped") else x


def sub(shape, kind):
    """Sub-shapes of ``kind`` in explorer order (with their orientation in ``shape``), downcast."""
    out = []
    ex = TopExp_Explorer(topods(shape), kind)
    while ex.More():
        out.append(static(TopoDS, _CAST[kind])(ex.Current()))
        ex.Next()
    return out


def ancestors(shape, kind, parent):
    m = ShapeListMap()
    static(TopExp, "MapShapesAndUniqueAncestors")(topods(shape), kind, parent, m)
    return m


def ancestor_list(m, s) -> list:
    """The faces that ``m`` (an edge -> faces map) lists for ``s``."""
    return [static(TopoDS, "Face")(a) for a in m.FindFromKey(s)]


def pnt(p):
    return np.array([p.X(), p.Y(), p.Z()])


def volume(shape) -> float:
    g = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(topods(shape), g)
    return g.Mass()


def is_valid(shape) -> bool:
    return bool(BRepCheck_Analyzer(topods(shape)).IsValid())


def free_wires(shell) -> list:
    """The shell's open boundary loops (OCCT's own analysis), longest first."""
    fb = ShapeAnalysis_FreeBounds(topods(shell))
    ws = sub(fb.GetClosedWires(), TopAbs_WIRE)
    assert sub(fb.GetOpenWires(), TopAbs_EDGE) == [], "the test case has a boundary that does not close"
    return sorted(ws, key=lambda w: -sum(edge_length(e) for e in sub(w, TopAbs_EDGE)))


def edge_length(e) -> float:
    g = GProp_GProps()
    static(BRepGProp, "LinearProperties")(e, g)
    return g.Mass()


def free_edges(shape) -> list:
    """Edges of ``shape`` with exactly one adjacent face and not a seam of it."""
    m = ancestors(shape, TopAbs_EDGE, TopAbs_FACE)
    out = []
    for i in range(1, m.Size() + 1):
        e = static(TopoDS, "Edge")(m.FindKey(i))
        fs = ancestor_list(m, e)
        if len(fs) == 1 and not static(BRep_Tool, "IsClosed")(e, fs[0]) and not static(BRep_Tool, "Degenerated")(e):
            out.append(e)
    return out


def edge_points(e, n=N_SAMPLES) -> list:
    c = BRepAdaptor_Curve(e)
    t0, t1 = c.FirstParameter(), c.LastParameter()
    return [c.Value(t0 + (t1 - t0) * (k + 0.5) / n) for k in range(n)] + [c.Value(t0), c.Value(t1)]


def oriented_normal(face, u, v):
    """The unit normal of ``face`` at (u, v), pointing as the face's orientation says."""
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face), u, v, 1, 1e-9)
    assert props.IsNormalDefined(), "normal not defined"
    n = props.Normal()
    if face.Orientation() == TopAbs_REVERSED:
        n.Reverse()
    return np.array([n.X(), n.Y(), n.Z()])


def project(p, face):
    """(distance, u, v) of the closest point of ``face``'s surface to ``p``."""
    surf = static(BRep_Tool, "Surface")(face)
    pr = GeomAPI_ProjectPointOnSurf(p, surf)
    assert pr.NbPoints() > 0, "projection onto the fill's surface found no point"
    u, v = pr.LowerDistanceParameters()
    return pr.LowerDistance(), u, v


def faces_in(shape, wanted) -> list:
    """The faces of ``shape`` that are ``wanted`` faces, with the orientation they have in ``shape``."""
    ws = [topods(w) for w in wanted]
    return [f for f in sub(shape, TopAbs_FACE) if any(f.IsSame(w) for w in ws)]


class Figures(NamedTuple):
    gap: float          # largest distance from the input's hole edges to the fill's surface
    pcurve_gap: float   # largest distance between a fill edge and the fill's surface through its pcurve
    angle_deg: float    # largest angle between the fill's and the neighbour's oriented normals
    hole_edges: int     # free edges of the input
    fill_edges: int     # edges of the fill faces in the result


def unique_edges(face) -> list:
    out = []
    for e in sub(face, TopAbs_EDGE):
        if not any(e.IsSame(x) for x in out):
            out.append(e)
    return out


def is_seam(edge, face) -> bool:
    """Whether ``edge`` is a seam of ``face`` (closed on it: two pcurves)."""
    return bool(static(BRep_Tool, "IsClosed")(edge, face))


def boundary_figures(shell, res) -> Figures:
    """Gap and normal angle along every hole edge, measured independently.

    gap: the input shell's free edges, sampled, projected onto the fill's surface.
    pcurve_gap: each fill edge's 3D curve against the fill's surface at the edge's pcurve
    on the fill (what the B-rep itself says the edge is on the face).
    angle: along each edge of the fill face in the result solid, the angle between the
    fill's normal (at the projected point) and the neighbour's normal (through the
    edge's pcurve on the neighbour), both oriented as in the solid, so that a flipped
    fill counts as 180 degrees.
    """
    fills = faces_in(res.shape, res.faces)
    assert len(fills) == len(res.faces), "a fill face is not in the result solid"
    gap = 0.0
    holes = free_edges(shell)
    for e in holes:
        for p in edge_points(e):
            gap = max(gap, min(project(p, f)[0] for f in fills))
    efm = ancestors(res.shape, TopAbs_EDGE, TopAbs_FACE)
    angle, pc_gap, n_fill_edges = 0.0, 0.0, 0
    for f in fills:
        fs = BRepAdaptor_Surface(f)
        for e in unique_edges(f):
            others = [a for a in ancestor_list(efm, e) if not a.IsSame(f)]
            if not others and is_seam(e, f):
                # the fill's own seam (a band on a cylinder or torus): no neighbour there;
                # both its pcurves against its 3D curve
                c3 = BRepAdaptor_Curve(e)
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                for side in (e, static(TopoDS, "Edge")(e.Reversed())):
                    c2 = BRepAdaptor_Curve2d(side, f)
                    for k in range(N_SAMPLES + 1):
                        t = t0 + (t1 - t0) * k / N_SAMPLES
                        uv = c2.Value(t)
                        pc_gap = max(pc_gap, c3.Value(t).Distance(fs.Value(uv.X(), uv.Y())))
                continue
            assert len(others) == 1, "a fill edge does not border exactly one other face"
            nb = faces_in(res.shape, others)[0]       # the neighbour with its orientation in the solid
            c3, c2n, c2f = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, nb), BRepAdaptor_Curve2d(e, f)
            t0, t1 = c3.FirstParameter(), c3.LastParameter()
            n_fill_edges += 1
            for k in range(N_SAMPLES + 1):
                t = t0 + (t1 - t0) * k / N_SAMPLES
                p, uvn, uvf = c3.Value(t), c2n.Value(t), c2f.Value(t)
                pc_gap = max(pc_gap, p.Distance(fs.Value(uvf.X(), uvf.Y())))
                _, u, v = project(p, f)
                na = oriented_normal(nb, uvn.X(), uvn.Y())
                nf = oriented_normal(f, u, v)
                angle = max(angle, math.degrees(math.acos(float(np.clip(na @ nf, -1.0, 1.0)))))
    return Figures(gap, pc_gap, angle, len(holes), n_fill_edges)


def assert_g1(fig: Figures, name: str):
    assert fig.hole_edges > 0 and fig.fill_edges == fig.hole_edges, fig
    assert fig.gap <= GAP_TOL, f"{name}: largest gap {fig.gap:.3e} > {GAP_TOL:g}"
    assert fig.pcurve_gap <= GAP_TOL, f"{name}: largest gap through the pcurves {fig.pcurve_gap:.3e} > {GAP_TOL:g}"
    assert fig.angle_deg <= ANGLE_TOL_DEG, \
        f"{name}: largest normal angle {fig.angle_deg:.5f} deg > {ANGLE_TOL_DEG} deg"


def fill_points(face, deflection=0.005) -> np.ndarray:
    """Nodes of a fine triangulation of the (trimmed) fill face."""
    BRepMesh_IncrementalMesh(face, deflection, False, 0.1, False)
    loc = TopLoc_Location()
    tri = static(BRep_Tool, "Triangulation")(face, loc)
    assert tri is not None, "the fill face could not be triangulated"
    trsf = loc.Transformation()
    return np.array([pnt(tri.Node(i).Transformed(trsf)) for i in range(1, tri.NbNodes() + 1)])


def hole_diameter(shell) -> float:
    P = np.array([pnt(p) for e in free_edges(shell) for p in edge_points(e, 16)])
    return float(np.max(np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2)))


def fingerprint(shape):
    """Counts and a hash of vertex points, vertex and edge tolerances, edge ranges and
    the number of curve representations (3D curve, pcurves) each edge carries."""
    h = hashlib.sha256()
    vs, es, fs = sub(shape, TopAbs_VERTEX), sub(shape, TopAbs_EDGE), sub(shape, TopAbs_FACE)
    tol = static(BRep_Tool, "Tolerance")
    for v in vs:
        p = static(BRep_Tool, "Pnt")(v)
        h.update(struct.pack("<4d", p.X(), p.Y(), p.Z(), tol(v)))
    for e in es:
        c = BRepAdaptor_Curve(e)
        reps = e.TShape().Curves().Size() if hasattr(e.TShape(), "Curves") else -1
        h.update(struct.pack("<3di", tol(e), c.FirstParameter(), c.LastParameter(), reps))
    return len(fs), len(es), len(vs), h.hexdigest()


def check_closed_valid_solid(res, intact_volume, rtol=VOLUME_RTOL):
    s = topods(res.shape)
    assert s.ShapeType() == TopAbs_SOLID, f"the result is a {s.ShapeType()}, not a solid"
    assert len(sub(s, TopAbs_SOLID)) == 1
    assert len(sub(s, TopAbs_SHELL)) == 1
    fb = ShapeAnalysis_FreeBounds(s)
    assert sub(fb.GetClosedWires(), TopAbs_EDGE) == [] and sub(fb.GetOpenWires(), TopAbs_EDGE) == [], \
        "the result has free edges"
    assert is_valid(s), "BRepCheck_Analyzer says the result is not valid"
    vol = volume(s)
    assert vol > 0, "the solid is inside out"
    assert abs(vol - intact_volume) <= rtol * intact_volume, (vol, intact_volume)


# --------------------------------------------------------------------------- cases (CadQuery)

def polygon(n, r, center=(0.0, 0.0)):
    return [(center[0] + r * math.cos(2 * math.pi * k / n), center[1] + r * math.sin(2 * math.pi * k / n))
            for k in range(n)]


def split(shape, tool):
    """``shape``'s faces cut along ``tool``'s (General Fuse splitter)."""
    sp = BOPAlgo_Splitter()
    a, t = ShapeList(), ShapeList()
    a.Append(topods(shape))
    t.Append(topods(tool))
    sp.SetArguments(a)
    sp.SetTools(t)
    sp.Perform()
    assert not sp.HasErrors()
    return sp.Shape()


def inside(solid, face) -> bool:
    """Whether a point of ``face`` away from its boundary lies inside ``solid``.

    The point is the centroid of the largest triangle of a coarse triangulation,
    projected back onto the surface (a face's centre of mass can lie over another
    face, as an annulus' does)."""
    BRepMesh_IncrementalMesh(face, 0.1, False, 0.5, False)
    loc = TopLoc_Location()
    tri = static(BRep_Tool, "Triangulation")(face, loc)
    trsf = loc.Transformation()
    V = np.array([pnt(tri.Node(i).Transformed(trsf)) for i in range(1, tri.NbNodes() + 1)])
    T = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)]) - 1
    A, B, C = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    k = int(np.argmax(np.linalg.norm(np.cross(B - A, C - A), axis=1)))
    _, u, v = project(gp_Pnt(*((A[k] + B[k] + C[k]) / 3)), face)
    cl = BRepClass3d_SolidClassifier(topods(solid), BRepAdaptor_Surface(face).Value(u, v), 1e-7)
    return cl.State() == TopAbs_IN


def cut_region(solid, tool):
    """(kept faces, removed faces): ``solid``'s faces split by ``tool``, those inside it removed."""
    faces = sub(split(sub(solid, TopAbs_SHELL)[0], tool), TopAbs_FACE)
    ins = [inside(tool, f) for f in faces]
    keep = [f for f, i in zip(faces, ins) if not i]
    removed = [f for f, i in zip(faces, ins) if i]
    assert removed and keep
    return keep, removed


class Case:
    def __init__(self, name, shell, removed, intact_volume, distance):
        self.name, self.shell, self.removed, self.volume = name, shell, removed, intact_volume
        self.distance = distance      # exact distance from a point (array) to the removed surface


def cq_shell(cq, faces):
    return cq.Shell.makeShell([cq.Face(f) for f in faces])


def sphere_distance(c, r):
    return lambda P: np.abs(np.linalg.norm(P - np.asarray(c), axis=1) - r)


def case_sphere5(cq):
    s = cq.Solid.makeSphere(10, angleDegrees1=-90)
    tool = cq.Workplane("XY").polyline(polygon(5, 4)).close().extrude(20).val()
    keep, removed = cut_region(s, tool)
    return Case("sphere5", cq_shell(cq, keep), removed, s.Volume(), sphere_distance((0, 0, 0), 10))


def case_torus6(cq):
    R, r = 10.0, 4.0
    t = cq.Solid.makeTorus(R, r)
    # a hexagonal prism along +Y through the inner (saddle) side, away from the seams at y = 0
    tool = cq.Workplane("XZ").polyline(polygon(6, 2.2)).close().extrude(-8).val()
    keep, removed = cut_region(t, tool)

    def dist(P):
        return np.abs(np.hypot(np.hypot(P[:, 0], P[:, 1]) - R, P[:, 2]) - r)
    return Case("torus6", cq_shell(cq, keep), removed, t.Volume(), dist)


def case_box_corner(cq):
    box = cq.Workplane("XY").box(10, 10, 10).edges().fillet(2.5).val()
    corner = cq.Vector(5, 5, 5)
    pick = [f.geomType() == "SPHERE" and (f.Center() - corner).Length < 2.5 for f in box.Faces()]
    assert sum(pick) == 1
    keep = [f for f, p in zip(box.Faces(), pick) if not p]
    removed = [f.wrapped for f, p in zip(box.Faces(), pick) if p]
    return Case("box_corner", cq.Shell.makeShell(keep), removed, box.Volume(),
                sphere_distance((2.5, 2.5, 2.5), 2.5))


def surface_distance(faces, n_max=400):
    """Distance to the removed faces' own (untrimmed) surfaces by OCCT point projection,
    at most n_max points (the fill's mesh nodes, evenly thinned)."""
    surfs = [static(BRep_Tool, "Surface")(f) for f in faces]

    def dist(P):
        P = P[:: max(1, len(P) // n_max)]
        out = []
        for p in P:
            d = [GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), s) for s in surfs]
            out.append(min(x.LowerDistance() for x in d if x.NbPoints() > 0))
        return np.array(out)
    return dist


def case_loft(cq):
    """A hexagonal hole in a lofted (B-spline) body, away from its seam."""
    w = [cq.Workplane("XY", origin=(0, 0, z)).spline(pts, periodic=True).val() for z, pts in
         ((0, [(7, 0), (0, 5), (-6, 0), (0, -4.5)]), (5, [(9, 1), (1, 7), (-8, 0), (0, -6)]),
          (10, [(5, 0), (0, 4.5), (-5, 1), (1, -3.5)]))]
    body = cq.Solid.makeLoft([cq.Wire.assembleEdges([e]) for e in w], ruled=False)
    tool = cq.Workplane("XZ").polyline(polygon(6, 2.5, (0, 5))).close().extrude(-12).val()
    keep, removed = cut_region(body, tool)
    return Case("loft", cq_shell(cq, keep), removed, body.Volume(), surface_distance(removed))


CASES = {"sphere5": case_sphere5, "torus6": case_torus6, "box_corner": case_box_corner, "loft": case_loft}

# Largest distance from the fill to the removed original surface, over the hole's
# diameter.  Measured at the defaults (resolution 1500, tension 1) on OCP 7.9:
# sphere5 0.039%, torus6 0.129%, box_corner 0.64%.  The biharmonic patch minimises
# the Laplacian energy; it does not reproduce a sphere or a torus, so some deviation
# is the method's, not an error.  The bounds are about three to five times the
# measured figures: room for legitimate changes of the mesh, the fit or the default
# resolution, and for other platforms' solvers, while still far below what a wrong
# cross-boundary derivative gives (tension 1.5 on sphere5 already deviates 3.3%,
# tension 2 6.6%: see test_tension_changes_the_patch).
# The loft (a B-spline body; distance to the removed face's own surface by OCCT
# projection) measured 0.105%.
MAX_REL_DEVIATION = {"sphere5": 0.002, "torus6": 0.004, "box_corner": 0.02, "loft": 0.005}


@pytest.fixture(scope="module")
def cq():
    return pytest.importorskip("cadquery", reason="CadQuery is not installed (build123d-only environment)")


@pytest.fixture(scope="module", params=sorted(CASES))
def filled(request, cq):
    """(case, result, input fingerprint before, after, boundary figures): one fill per case."""
    case = CASES[request.param](cq)
    before = fingerprint(case.shell)
    res = cqb.fill_holes(case.shell)
    after = fingerprint(case.shell)
    return case, res, before, after, boundary_figures(case.shell, res)


# --------------------------------------------------------------------------- pipeline tests

def test_result_is_one_closed_valid_solid_of_the_right_volume(filled, cq):
    case, res, *_ = filled
    assert isinstance(res.shape, cq.Solid)
    check_closed_valid_solid(res, case.volume)
    assert len(res.faces) == 1
    # the solid is the input's faces and the fill: nothing dropped, nothing added
    assert len(sub(res.shape, TopAbs_FACE)) == len(sub(case.shell, TopAbs_FACE)) + 1


def test_gap_and_normal_angle_along_every_hole_edge(filled):
    case, res, _, _, fig = filled
    assert_g1(fig, case.name)


def test_fill_stays_close_to_the_removed_face(filled):
    case, res, *_ = filled
    P = fill_points(topods(res.faces[0]))
    dev = float(np.max(case.distance(P)))
    diam = hole_diameter(case.shell)
    bound = MAX_REL_DEVIATION[case.name] * diam
    assert dev <= bound, \
        f"{case.name}: fill is {dev:.4f} from the removed face (bound {bound:.4f}, diameter {diam:.3f})"


def test_input_shape_is_unchanged(filled):
    _, _, before, after, _ = filled
    assert after == before


def test_report_agrees_with_the_independent_figures(filled):
    """The package's own report covers every hole edge and passes exactly when the figures
    measured here pass."""
    case, res, _, _, fig = filled
    assert len(res.report.edges) == fig.hole_edges
    assert res.report.closed and res.report.valid
    assert res.report.ok == (max(fig.gap, fig.pcurve_gap) <= GAP_TOL and fig.angle_deg <= ANGLE_TOL_DEG)


def test_tension_changes_the_patch(cq):
    """A larger tension makes the patch bulge out of the sphere, far past the deviation bound
    (so that bound can tell a wrong cross-boundary derivative from a right one)."""
    case = case_sphere5(cq)
    diam = hole_diameter(case.shell)

    def rel_dev(**opts):
        res = cqb.fill_holes(case.shell, continuity="G1", **opts)
        return float(np.max(case.distance(fill_points(topods(res.faces[0]))))) / diam
    # (tension 1 passes the bound: test_fill_stays_close_to_the_removed_face)
    tense = rel_dev(tension=2.0)
    assert tense > 10 * MAX_REL_DEVIATION["sphere5"], tense


def test_annular_hole_two_loops_one_patch(cq):
    s = cq.Solid.makeSphere(10, angleDegrees1=-90)
    tool = cq.Workplane("XY").circle(6).circle(2.5).extrude(20).val()
    keep, _ = cut_region(s, tool)
    shell = cq_shell(cq, keep)
    outer, inner = free_wires(shell)
    res = cqb.fill_holes(shell, [[cq.Wire(outer), cq.Wire(inner)]])
    assert len(res.faces) == 1
    f = topods(res.faces[0])
    assert len(sub(f, TopAbs_WIRE)) == 2, "the annular fill must have an outer and an inner wire"
    check_closed_valid_solid(res, s.Volume())
    fig = boundary_figures(shell, res)
    assert fig.hole_edges >= 2
    assert_g1(fig, "annulus")
    # measured 0.49% of the outer diameter (12); three times that, as for MAX_REL_DEVIATION
    dev = float(np.max(sphere_distance((0, 0, 0), 10)(fill_points(f))))
    assert dev <= 0.015 * hole_diameter(shell), dev


# measured: sphere5 0.013% of the hole's diameter, box_corner 2.7% (its default, projected
# with the quadric reference, 0.64%): the polygon keeps lengths along the loop only, and a
# domain that is no projection has no reference quadric, so it is the last resort of auto
POLYGON_REL_DEVIATION = {"sphere5": 0.002, "box_corner": 0.05}


@pytest.mark.parametrize("name", ["sphere5", "box_corner"])
def test_the_polygon_domain_fills_within_the_bars(cq, name):
    """domain='polygon' (one loop laid round a circle, its corners on it: convex whatever
    the hole does) fills the sphere's pentagon and the box's vertex blend within the bars,
    measured independently, one closed valid solid near the removed face; a hole of two
    loops is refused with what to use instead."""
    case = CASES[name](cq)
    res = cqb.fill_holes(case.shell, domain="polygon")
    assert any("domain by polygon" in n for n in res.report.notes), res.report.notes
    check_closed_valid_solid(res, case.volume)
    assert_g1(boundary_figures(case.shell, res), name)
    dev = float(np.max(case.distance(fill_points(topods(res.faces[0])))))
    assert dev <= POLYGON_REL_DEVIATION[name] * hole_diameter(case.shell), dev
    if name == "sphere5":
        s = cq.Solid.makeSphere(10, angleDegrees1=-90)
        keep, _ = cut_region(s, cq.Workplane("XY").circle(6).circle(2.5).extrude(20).val())
        shell = cq_shell(cq, keep)
        outer, inner = free_wires(shell)
        with pytest.raises(cqb.FillError, match=r"domain='polygon' needs a hole of one loop"):
            cqb.fill_holes(shell, [[cq.Wire(outer), cq.Wire(inner)]], domain="polygon")


# --------------------------------------------------------------------------- errors

@pytest.fixture(scope="module")
def sphere5_shell(cq):
    return case_sphere5(cq).shell


def square_hole_shell(bd):
    """A build123d sphere with a square region around its north pole cut out (no CadQuery)."""
    sphere = bd.Solid.make_sphere(10)
    square = bd.Face(bd.Wire.make_polygon([(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)]))
    keep, _ = cut_region(sphere, bd.Solid.extrude(square, (0, 0, 20)))
    return bd.Shell([bd.Face(f) for f in keep])


@pytest.fixture(scope="module")
def bd():
    return pytest.importorskip("build123d", reason="build123d is not installed")


@pytest.fixture(scope="module")
def bd_shell(bd):
    return square_hole_shell(bd)


@pytest.mark.parametrize("bad", [None, 42, "shell.step", 1.5, [1, 2], TopoDS_Shape()])
def test_not_a_shape_raises_fill_error(bad):
    with pytest.raises(cqb.FillError):
        cqb.fill_holes(bad)


def test_closed_solid_without_holes_raises_fill_error(bd):
    with pytest.raises(cqb.FillError, match="hole"):
        cqb.fill_holes(bd.Solid.make_box(1, 2, 3))


def test_fill_error_is_a_value_error():
    assert issubclass(cqb.FillError, ValueError)


@pytest.mark.parametrize("opts", [dict(tolerance=float("nan")), dict(tolerance=float("inf")),
                                  dict(tolerance=-1e-6), dict(tolerance=0.0),
                                  dict(angle_tolerance=float("nan")), dict(tension=float("nan")),
                                  dict(continuity="G3"), dict(continuity="C1"), dict(continuity=1),
                                  dict(resolution=float("nan"))])
def test_bad_options_raise_fill_error(bd_shell, opts):
    with pytest.raises(cqb.FillError):
        cqb.fill_holes(bd_shell, **opts)


def test_edge_of_another_shape_raises_fill_error(bd, bd_shell):
    other = bd.Wire.make_polygon([(-3, -3, 0), (3, -3, 0), (3, 3, 0), (-3, 3, 0)])
    with pytest.raises(cqb.FillError, match="not an edge of the shape"):
        cqb.fill_holes(bd_shell, [other])


# --------------------------------------------------------------------------- libraries in and out

def test_workplane_method(cq, sphere5_shell):
    wp = cq.Workplane().add(sphere5_shell).fillHoles()
    assert isinstance(wp, cq.Workplane)
    vals = wp.vals()
    assert len(vals) == 1 and isinstance(vals[0], cq.Solid)
    assert vals[0].isValid()
    assert abs(vals[0].Volume() - 4 / 3 * math.pi * 1000) <= VOLUME_RTOL * 4 / 3 * math.pi * 1000


def test_topods_in_topods_out(bd_shell):
    res = cqb.fill_holes(bd_shell.wrapped)
    assert isinstance(res.shape, TopoDS_Shape)
    assert res.shape.ShapeType() == TopAbs_SOLID
    assert all(isinstance(f, TopoDS_Shape) and f.ShapeType() == TopAbs_FACE for f in res.faces)
    assert is_valid(res.shape)


def test_build123d_in_build123d_out(bd, sphere5_shell):
    shell = bd.Shape.cast(sphere5_shell.wrapped)
    res = cqb.fill_holes(shell)
    assert isinstance(res.shape, bd.Solid)
    assert all(isinstance(f, bd.Face) for f in res.faces)
    assert res.shape.is_valid
    assert abs(res.shape.volume - 4 / 3 * math.pi * 1000) <= VOLUME_RTOL * 4 / 3 * math.pi * 1000


def test_find_holes_then_fill_hole(cq, sphere5_shell):
    holes = cqb.find_holes(sphere5_shell)
    assert len(holes) == 1 and len(holes[0]) == 1
    assert isinstance(holes[0][0], cq.Wire)
    res = cqb.fill_hole(sphere5_shell, holes[0])
    assert isinstance(res.face, cq.Face)
    assert res.shape.isValid()


# --------------------------------------------------------------------------- build123d only (OCP 8 too)

def test_build123d_only_sphere_with_a_square_hole(bd, bd_shell):
    """build123d and OCP alone, no CadQuery: the path the build123d 0.13 / OCP 8 env takes."""
    shell = bd_shell
    before = fingerprint(shell)
    res = cqb.fill_holes(shell)
    assert fingerprint(shell) == before
    assert isinstance(res.shape, bd.Solid)
    assert isinstance(res.faces[0], bd.Face)
    check_closed_valid_solid(res, 4 / 3 * math.pi * 1000)
    fig = boundary_figures(shell, res)
    # four sides, one of them split in two where it crosses the sphere's seam
    assert fig.hole_edges == 5
    assert_g1(fig, "build123d square hole")
    dev = float(np.max(sphere_distance((0, 0, 0), 10)(fill_points(topods(res.faces[0])))))
    # measured 0.099% of the hole's 8.5-unit diagonal, the same on OCP 7.9 and 8; the
    # bound is four times that, as for MAX_REL_DEVIATION
    assert dev <= 0.004 * hole_diameter(shell), dev


def test_cross_own_uses_the_b_spline_face_parameterisation(cq):
    """cross="own" takes a B-spline face's own parameter direction across every edge:
    still G1 within the tolerances, a different (worse) patch on the loft, whose hole is
    trimmed across the face's parameter lines, and the same patch as "perpendicular"
    where the faces are analytic (sphere).  The default ("auto") uses it only on the
    hexagon's two horizontal edges, which lie on the loft's sections z = const (its
    parameter lines v = const), and is no worse there than "perpendicular" (measured
    0.090% vs 0.097% of the hole's diameter from the removed face; "own" 0.28%)."""
    from cq_biharmonic.occt.loops import find_loops
    from cq_biharmonic.occt.ribbons import is_ribbon_edge
    loft = case_loft(cq)
    own = cqb.fill_holes(loft.shell, cross="own", continuity="G1")
    assert_g1(boundary_figures(loft.shell, own), "loft, cross=own")
    perp = cqb.fill_holes(loft.shell, cross="perpendicular", continuity="G1")
    a = fill_points(topods(own.faces[0]))
    b = fill_points(topods(perp.faces[0]))
    assert np.max(loft.distance(a)) > 1.5 * np.max(loft.distance(b))
    edges = [le for lp in find_loops(loft.shell.wrapped) for le in lp.edges]
    flat = [np.ptp(np.array([pnt(p) for p in edge_points(le.edge, 8)])[:, 2]) < 1e-9 for le in edges]
    assert sum(flat) == 2 and [is_ribbon_edge(le) for le in edges] == flat
    auto = fill_points(topods(cqb.fill_holes(loft.shell, continuity="G1").faces[0]))
    assert np.max(loft.distance(auto)) <= 1.1 * np.max(loft.distance(b))
    s5 = case_sphere5(cq)
    f1 = static(BRep_Tool, "Surface")(topods(cqb.fill_holes(s5.shell, cross="own").faces[0]))
    f2 = static(BRep_Tool, "Surface")(topods(cqb.fill_holes(s5.shell, cross="perpendicular").faces[0]))
    assert f1.NbUPoles() == f2.NbUPoles() and f1.Pole(3, 4).Distance(f2.Pole(3, 4)) == 0.0


def test_cross_auto_follows_real_b_spline_ribbons(cq):
    """A hole whose neighbours are real B-spline ribbons (the middle piece of a 3 x 3
    patchwork of one bicubic surface, parameter lines sheared 0.5 : 1): every hole edge
    is a parameter line of its face, so "auto" takes the faces' own cross direction, as
    the paper's ribbons do -- the same patch as "own" -- and the patch follows the
    removed piece far better than with perpendicular cross directions.  Measured on OCP
    7.9: largest distance to the removed piece 0.09% of the hole's diameter with "auto",
    0.39% with "perpendicular"; the bounds leave room (0.2%, and at least twice better)."""
    from cq_biharmonic.app import samples
    from cq_biharmonic.occt.loops import find_loops
    from cq_biharmonic.occt.ribbons import is_ribbon_edge
    s = samples.bspline_patchwork()
    hole = [le for lp in find_loops(s.shell.wrapped) for le in lp.edges]
    assert len(hole) == 4 and all(is_ribbon_edge(le) for le in hole)
    dist = surface_distance([f.wrapped for f in s.removed])
    d = hole_diameter(s.shell)
    auto = cqb.fill_holes(s.shell, s.holes, continuity="G1")
    assert_g1(boundary_figures(s.shell, auto), "patchwork, cross=auto")
    check_closed_valid_solid(auto, s.volume, 1e-3)
    own = static(BRep_Tool, "Surface")(topods(cqb.fill_holes(s.shell, s.holes, cross="own", continuity="G1").faces[0]))
    g = static(BRep_Tool, "Surface")(topods(auto.faces[0]))
    assert g.NbUPoles() == own.NbUPoles() and g.Pole(3, 4).Distance(own.Pole(3, 4)) == 0.0
    perp = cqb.fill_holes(s.shell, s.holes, cross="perpendicular", continuity="G1")
    assert_g1(boundary_figures(s.shell, perp), "patchwork, cross=perpendicular")
    dev_auto = np.max(dist(fill_points(topods(auto.faces[0]))))
    dev_perp = np.max(dist(fill_points(topods(perp.faces[0]))))
    assert dev_auto <= 0.002 * d, dev_auto / d
    assert dev_auto * 2 <= dev_perp, (dev_auto, dev_perp)


def test_g0_edges_drop_the_tangent_condition_there_only(cq):
    """g0_edges: the named edge is G0 in the report and measured off tangent (the patch
    meets it at an angle), the others stay G1; an edge not on the hole is refused.  With
    the default reference the G0 edge's points lie on the sphere the others' data lie
    on, so the fill is that sphere, tangent there too."""
    case = case_sphere5(cq)
    wire = free_wires(case.shell)[0]
    e0 = sub(wire, TopAbs_EDGE)[0]
    exact = cqb.fill_holes(case.shell, g0_edges=[cq.Edge(e0)], continuity="G1")
    assert exact.holes[0].domain_method == "analytic" and boundary_figures(case.shell, exact).angle_deg < 1e-4
    res = cqb.fill_holes(case.shell, g0_edges=[cq.Edge(e0)], continuity="G1", reference="none")
    conts = [e.continuity for e in res.report.edges]
    assert conts.count("G0") == 1 and conts.count("G1") == len(conts) - 1
    assert res.report.max_gap <= GAP_TOL
    assert all(e.ok for e in res.report.edges)
    # independently: the fill leaves the G0 edge at a visible angle, meets the others G1
    fig = boundary_figures(case.shell, res)
    assert fig.angle_deg > 0.1 and fig.gap <= GAP_TOL
    g1_only = cqb.fill_holes(case.shell, continuity="G1")
    assert boundary_figures(case.shell, g1_only).angle_deg <= ANGLE_TOL_DEG
    free = free_edges(case.shell)
    inner = [e for e in sub(case.shell, TopAbs_EDGE) if not any(e.IsSame(f) for f in free)][0]
    with pytest.raises(cqb.FillError, match="g0_edges"):
        cqb.fill_holes(case.shell, g0_edges=[inner])


def test_g0_lid_on_a_box_is_the_plane(cq):
    """A box without its top, filled G0: the neighbours are perpendicular to the hole,
    which must not stop the projection (their tangent planes are not asked for); the
    fill is the missing face to 1e-9 and the solid has the box's volume."""
    box = cq.Solid.makeBox(10, 10, 10)
    shell = cq.Shell.makeShell([f for f in box.Faces() if f.Center().z < 9.99])
    res = cqb.fill_holes(shell, continuity="G0")
    check_closed_valid_solid(res, 1000.0, 1e-5)   # (GProp integrates the B-spline face approximately)
    P = fill_points(topods(res.faces[0]))
    assert np.abs(P[:, 2] - 10.0).max() <= 1e-9


def fold_first_fit(monkeypatch) -> list:
    """Make the first fit of the next fills report a fold inside the hole (170 degrees at
    vertex 0, through ``core.patch.Patch.fold``) and every later one its real figure, so
    the refill path is reached; returns the list the mesh size of every fit checked is
    appended to."""
    from cq_biharmonic.core.patch import Patch
    real = Patch.fold
    calls: list = []

    def first_folds(self, U, surf):
        calls.append(len(self.mesh.V))
        return (170.0, 0) if len(calls) == 1 else real(self, U, surf)
    monkeypatch.setattr(Patch, "fold", first_folds)
    return calls
