"""The drop-in calls: cq_biharmonic.cap / fill / make_surface_patch beside CadQuery's
cap / fill and build123d's Face.make_surface_patch (OCCT's plate filler), on examples
like those of their own docs and tests, rewritten here.

Every figure is measured independently of the package, from the faces alone: points
along each edge projected onto the fill's surface by OCCT (the gap), the normals of
the fill and of the neighbouring face there (GeomLProp, the angle), and the points of
every constraint projected onto the fill.  The originals run on the same input and
their figures are printed beside ours (OCCT's filler misses the 1e-6 / 0.01 degree
bars on most of these, which is why the package exists).
"""
from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GeomLProp import GeomLProp_SLProps
from OCP.gp import gp_Pnt

import cq_biharmonic as cqb
from cq_biharmonic.occt.compat import static

GAP, ANGLE = 1e-6, 0.01
# a fill that misses a tolerance warns (FillWarning): here that is a failure
pytestmark = pytest.mark.filterwarnings("error::cq_biharmonic.errors.FillWarning")
needs_cq = pytest.mark.skipif(importlib.util.find_spec("cadquery") is None,
                              reason="CadQuery is not installed in this environment (build123d 0.13 only)")


def topods(x):
    return getattr(x, "wrapped", x)


def project(face, pts):
    """(distances (#p,), unit normals (#p,3)) of points on the face's surface."""
    S = static(BRep_Tool, "Surface")(topods(face))
    proj, d, n = GeomAPI_ProjectPointOnSurf(), [], []
    for p in pts:
        proj.Init(gp_Pnt(*map(float, p)), S)
        d.append(proj.LowerDistance())
        u, v = proj.LowerDistanceParameters()
        q = GeomLProp_SLProps(S, u, v, 1, 1e-9).Normal()
        n.append((q.X(), q.Y(), q.Z()))
    return np.array(d), np.array(n)


def edge_points(edge, n=61):
    c = BRepAdaptor_Curve(topods(edge))
    return np.array([(p.X(), p.Y(), p.Z()) for p in
                     (c.Value(t) for t in np.linspace(c.FirstParameter(), c.LastParameter(), n))])


def figures(fill, edge, face=None):
    """(gap, angle in degrees or NaN) of the fill along one edge, against ``face``."""
    pts = edge_points(edge)
    d, n1 = project(fill, pts)
    if face is None:
        return float(d.max()), math.nan
    _, n2 = project(face, pts)
    c = np.clip(np.abs((n1 * n2).sum(1)), 0.0, 1.0)
    return float(d.max()), float(np.degrees(np.arccos(c)).max())


def valid(face):
    return bool(BRepCheck_Analyzer(topods(face)).IsValid())


def shares_edges(face, edges):
    """Every given edge is an edge of the face (the same TShape)."""
    from OCP.TopAbs import TopAbs_EDGE

    from cq_biharmonic.occt.compat import shapes
    mine = shapes(topods(face), TopAbs_EDGE)
    return all(any(m.IsSame(topods(e)) for m in mine) for e in edges)


# -- CadQuery's cap ---------------------------------------------------------------------------

@needs_cq
def test_cap_of_an_extruded_circle_through_a_point():
    """cap(s.edges(">Z"), s, [(0, 0, 1.5)]) on the side face of an extruded circle: a dome
    tangent to the cylinder, through the point above it."""
    from cadquery.func import cap, circle, extrude
    side = extrude(circle(1), (0, 0, 1))
    top = side.edges(">Z")
    ours = cqb.cap(top, side, [(0, 0, 1.5)])
    theirs = cap(top, side, [(0, 0, 1.5)])
    g, a = figures(ours, top, side)
    g0, a0 = figures(theirs, top, side)
    print(f"cap dome: ours gap {g:.1e} angle {a:.4f}; OCCT gap {g0:.1e} angle {a0:.4f}")
    assert type(ours) is type(theirs) and valid(ours) and shares_edges(ours, [top])
    assert g <= GAP and a <= ANGLE
    assert project(ours, [(0, 0, 1.5)])[0][0] <= GAP


@needs_cq
def test_cap_closes_a_sphere_into_its_ball():
    import cadquery as cq
    from cadquery.func import cap

    from cq_biharmonic.app.samples import sphere_pentagon
    s = sphere_pentagon()
    wire = s.holes[0][0]
    ours = cqb.cap(wire, s.shell)
    theirs = cap(wire, s.shell)
    worst, worst0 = (0.0, 0.0), (0.0, 0.0)
    for e in wire.Edges():
        f = [x for x in s.shell.Faces() if any(y.isSame(e) for y in x.Edges())][0]
        worst = tuple(map(max, worst, figures(ours, e, f)))
        worst0 = tuple(map(max, worst0, figures(theirs, e, f)))
    print(f"cap pentagon: ours gap {worst[0]:.1e} angle {worst[1]:.4f}; OCCT gap {worst0[0]:.1e} angle "
          f"{worst0[1]:.4f}")
    assert worst[0] <= GAP and worst[1] <= ANGLE
    # the face shares the shell's edges, so shell and face make the ball as they are
    solid = cq.Solid.makeSolid(cq.Shell.makeShell([*s.shell.Faces(), ours]))
    assert solid.isValid() and solid.Volume() == pytest.approx(s.volume, rel=1e-3)


@needs_cq
def test_cap_refuses_edges_not_on_one_face_of_the_context():
    import cadquery as cq
    box = cq.Workplane().box(2, 2, 2).val()
    with pytest.raises(cqb.FillError, match="borders 2 faces of ctx"):
        cqb.cap(box.Edges()[0], box)


# -- CadQuery's fill and bare wires -------------------------------------------------------------

def _spline(points):
    """A TopoDS_Edge: the circular arc through three points (#3,3)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.GC import GC_MakeArcOfCircle
    a, m, b = (gp_Pnt(*map(float, p)) for p in points)
    return BRepBuilderAPI_MakeEdge(GC_MakeArcOfCircle(a, m, b).Value()).Edge()


def _wire(edges):
    """(wire, its own edges): MakeWire may give edges new, shared vertices (new edges)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeWire
    from OCP.TopAbs import TopAbs_EDGE

    from cq_biharmonic.occt.compat import unique
    mk = BRepBuilderAPI_MakeWire()
    for e in edges:
        mk.Add(e)
    w = mk.Wire()
    return w, unique(w, TopAbs_EDGE)


def saddle_wire():
    """A closed 4-edge loop whose corners go up and down (a saddle), curved edges."""
    c = [(0, 0, 0), (10, 0, 3), (10, 10, 0), (0, 10, 3)]
    edges = []
    for i in range(4):
        a, b = np.array(c[i], float), np.array(c[(i + 1) % 4], float)
        edges.append(_spline([a, 0.5 * (a + b) + (0, 0, 1), b]))
    return _wire(edges)


def star_wire(n=6, r_out=5.0, r_in=2.5):
    """A 6-pointed 3D star: straight edges between tips (z = 1) and notches (z = -1)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    pts = []
    for k in range(2 * n):
        r = r_out if k % 2 == 0 else r_in
        t = math.pi * k / n
        pts.append(gp_Pnt(r * math.cos(t), r * math.sin(t), 1.0 if k % 2 == 0 else -1.0))
    edges = [BRepBuilderAPI_MakeEdge(pts[k], pts[(k + 1) % len(pts)]).Edge() for k in range(len(pts))]
    return _wire(edges)


def circle_wire(r, z=0.0, tilt=0.0):
    """A circle of radius r about (0, 0, z), its plane tilted by ``tilt`` radians about x."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.gp import gp_Ax2, gp_Circ, gp_Dir
    ax = gp_Ax2(gp_Pnt(0, 0, z), gp_Dir(0, math.sin(tilt), math.cos(tilt)))
    return _wire([BRepBuilderAPI_MakeEdge(gp_Circ(ax, r)).Edge()])


@pytest.mark.parametrize("make", [saddle_wire, star_wire], ids=["saddle", "star"])
def test_fill_of_a_bare_non_planar_wire(make):
    wire, edges = make()
    ours = cqb.fill(wire)
    assert valid(ours) and shares_edges(ours, edges)
    for e in edges:
        g, _ = figures(ours, e)
        assert g <= GAP, g
    if importlib.util.find_spec("cadquery") is not None:
        import cadquery as cq
        from cadquery.func import fill
        theirs = fill(cq.Wire(make()[0]))
        print(f"fill {make.__name__}: OCCT gap {max(figures(theirs, e)[0] for e in make()[1]):.1e}")


def test_fill_of_two_wires_is_an_annulus():
    outer, oe = circle_wire(5.0)
    inner, ie = circle_wire(2.0, z=1.0, tilt=0.3)
    ours = cqb.fill([outer, inner])
    assert valid(ours) and shares_edges(ours, oe + ie)
    for e in oe + ie:
        assert figures(ours, e)[0] <= GAP
    # an annulus: area between the discs' (the fill is nearly flat over r = 2..5)
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    props = GProp_GProps()
    static(BRepGProp, "SurfaceProperties")(topods(ours), props)
    assert math.pi * (25 - 4) < props.Mass() < 1.2 * math.pi * (25 - 4)


def test_a_point_pulls_the_fill_and_the_fill_holds_it():
    wire, edges = saddle_wire()
    free = cqb.fill(wire)
    p = (5.0, 5.0, 4.0)
    d_free = project(free, [p])[0][0]
    pulled = cqb.fill(wire, [p])
    assert d_free > 1.0                                   # the fill without it passes far away
    assert project(pulled, [p])[0][0] <= GAP              # and with it through the point
    # the two fills differ inside (measured at a grid of points of the free one)
    grid = [(x, y, 0) for x in (3, 5, 7) for y in (3, 5, 7)]
    S = static(BRep_Tool, "Surface")(topods(free))
    pts = []
    proj = GeomAPI_ProjectPointOnSurf()
    for q in grid:
        proj.Init(gp_Pnt(*q), S)
        r = proj.NearestPoint()
        pts.append((r.X(), r.Y(), r.Z()))
    assert project(pulled, pts)[0].max() > 0.5
    for e in edges:
        assert figures(pulled, e)[0] <= GAP


def test_a_point_with_a_normal_and_a_curve_inside():
    wire, edges = saddle_wire()
    arc = _spline([(2.0, 3.0, 2.2), (5.0, 4.0, 3.0), (8.0, 6.0, 2.4)])
    p, n = (5.0, 7.5, 2.0), (0.2, -0.3, 1.0)
    face = cqb.fill(wire, [arc, (p, n)])
    d, normals = project(face, edge_points(arc, 100))
    assert d.max() <= GAP, d.max()                        # the curve at 100 points
    dp, npt = project(face, [p])
    want = np.array(n) / np.linalg.norm(n)
    assert dp[0] <= GAP and math.degrees(math.acos(min(1.0, abs(npt[0] @ want)))) <= ANGLE


def test_a_point_outside_the_hole_is_refused_by_name():
    wire, _ = saddle_wire()
    with pytest.raises(cqb.FillError, match=r"through point 1 at \(20, 5, 1\) lies outside the hole"):
        cqb.fill(wire, [(5, 5, 2), (20, 5, 1)])


# -- build123d's make_surface_patch ---------------------------------------------------------------

bd = pytest.importorskip("build123d", reason="build123d is not installed")


def test_make_surface_patch_of_a_skew_quad_through_a_point():
    """Face.make_surface_patch(edge_constraints=<a skew quad's edges>, point_constraints=[..])."""
    quad = bd.Wire.make_polygon([(0, 0, 0), (4, 0, 1), (4, 4, 0), (0, 4, 1)], close=True)
    ours = cqb.make_surface_patch(edge_constraints=quad.edges(), point_constraints=[(2, 2, 1.5)])
    theirs = bd.Face.make_surface_patch(edge_constraints=quad.edges(), point_constraints=[(2, 2, 1.5)])
    assert isinstance(ours, bd.Face) and valid(ours) and shares_edges(ours, quad.edges())
    for e in quad.edges():
        assert figures(ours, e)[0] <= GAP
    assert project(ours, [(2, 2, 1.5)])[0][0] <= GAP
    print(f"skew quad: OCCT point gap {project(theirs, [(2, 2, 1.5)])[0][0]:.1e}, edge gap "
          f"{max(figures(theirs, e)[0] for e in quad.edges()):.1e}")


def test_make_surface_patch_tangent_to_a_cylinder():
    """The top circle of a cylinder with the cylinder face, ContinuityLevel.C1: a cap that
    leaves the circle tangent to the cylinder."""
    cyl = bd.Solid.make_cylinder(5, 10)
    side = cyl.faces().filter_by(bd.GeomType.CYLINDER)[0]
    top = side.edges().filter_by(bd.GeomType.CIRCLE).sort_by(bd.Axis.Z)[-1]
    ours = cqb.make_surface_patch(edge_face_constraints=[(top, side, bd.ContinuityLevel.C1)])
    g, a = figures(ours, top, side)
    assert isinstance(ours, bd.Face) and valid(ours) and g <= GAP and a <= ANGLE
    try:
        theirs = bd.Face.make_surface_patch(edge_face_constraints=[(top, side, bd.ContinuityLevel.C1)])
        print(f"cylinder cap: ours gap {g:.1e} angle {a:.4f}; OCCT {figures(theirs, top, side)}")
    except Exception as e:                # OCCT's filler may refuse it, or give a face with a singular normal
        print(f"cylinder cap: OCCT failed: {type(e).__name__} {e}")


def _rim_curvatures(face, edge, n: int = 12) -> np.ndarray:
    """(n, 2) principal curvature magnitudes of ``face`` at points just inside the edge:
    the eigenvalues of I^-1 II from the surface's derivatives (OCCT's D2) at the
    projections of points on the edge.  (Not GeomLProp_SLProps: under OCCT 8 its
    MeanCurvature and MaxCurvature read 0 on these surfaces.)"""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt, gp_Vec

    from cq_biharmonic.occt.compat import static
    surf = static(BRep_Tool, "Surface")(face.wrapped)
    c = BRepAdaptor_Curve(edge.wrapped)
    out = []
    for k in range(n):
        p = c.Value(c.FirstParameter() + (c.LastParameter() - c.FirstParameter()) * (k + 0.5) / n)
        u, v = GeomAPI_ProjectPointOnSurf(p, surf).LowerDistanceParameters()
        q, du, dv, duu, dvv, duv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
        surf.D2(u, v, q, du, dv, duu, dvv, duv)
        a, b = np.array([du.X(), du.Y(), du.Z()]), np.array([dv.X(), dv.Y(), dv.Z()])
        nrm = np.cross(a, b)
        nrm /= np.linalg.norm(nrm)
        first = np.array([[a @ a, a @ b], [a @ b, b @ b]])
        second = np.array([[np.dot([duu.X(), duu.Y(), duu.Z()], nrm), np.dot([duv.X(), duv.Y(), duv.Z()], nrm)],
                           [np.dot([duv.X(), duv.Y(), duv.Z()], nrm), np.dot([dvv.X(), dvv.Y(), dvv.Z()], nrm)]])
        out.append(sorted(np.abs(np.linalg.eigvals(np.linalg.solve(first, second)).real)))
    return np.array(out)


def test_make_surface_patch_c2_meets_the_curvature():
    """A cap cut off an ellipsoid (the ball of radius 10 squashed to 7 in z, a B-spline
    face): with ContinuityLevel.C2 the new face's principal curvatures at the rim are the
    ellipsoid's there (within 1e-3, about 1%); with C1 they are not.  Off a ball, both are
    the ball itself (its rim lies on it: core.analytic), curvature 1/10."""
    ball = bd.scale(bd.Solid.make_sphere(10), (1, 1, 0.7))
    low = ball.split(bd.Plane.XY.offset(4), keep=bd.Keep.BOTTOM)
    face = low.faces().filter_by(bd.GeomType.BSPLINE)[0]
    rim = max(face.edges(), key=lambda e: e.center().Z)
    want = _rim_curvatures(face, rim)
    assert want.min() < 0.09 < 0.12 < want.max()          # not a sphere's
    g2 = cqb.make_surface_patch(edge_face_constraints=[(rim, face, bd.ContinuityLevel.C2)])
    g1 = cqb.make_surface_patch(edge_face_constraints=[(rim, face, bd.ContinuityLevel.C1)])
    assert valid(g2) and figures(g2, rim, face)[0] <= GAP and figures(g2, rim, face)[1] <= ANGLE
    assert np.abs(_rim_curvatures(g2, rim) - want).max() <= 1e-3
    assert np.abs(_rim_curvatures(g1, rim) - want).max() > 3e-3
    ball = bd.Solid.make_sphere(10)
    low = ball.split(bd.Plane.XY.offset(6), keep=bd.Keep.BOTTOM)
    face = low.faces().filter_by(bd.GeomType.SPHERE)[0]
    rim = face.edges().filter_by(bd.GeomType.CIRCLE).sort_by(bd.Axis.Z)[-1]
    for level in (bd.ContinuityLevel.C2, bd.ContinuityLevel.C1):
        cap = cqb.make_surface_patch(edge_face_constraints=[(rim, face, level)])
        assert valid(cap) and cap.geom_type == bd.GeomType.SPHERE
        assert np.abs(_rim_curvatures(cap, rim) - 0.1).max() <= 1e-9


def _tilted(p, deg=30.0):
    """The normal tilted by ``deg`` away from +z, outward from the z axis, at p."""
    r = np.array([p[0], p[1], 0.0])
    r /= np.linalg.norm(r)
    return math.sin(math.radians(deg)) * r + math.cos(math.radians(deg)) * np.array([0.0, 0.0, 1.0])


def test_fill_of_a_bare_wire_with_the_normals_given_along_it():
    """fill(circle, normals=f): tangent to the planes the normals give, so a dome (its
    top 1.25 above the circle's plane for 30 degrees at r = 5) where the G0 fill is flat."""
    wire, edges = circle_wire(5.0)
    flat = cqb.fill(wire)
    dome = cqb.fill(wire, normals=_tilted)
    pts = edge_points(edges[0])
    d, n = project(dome, pts)
    want = np.array([_tilted(p) for p in pts])
    assert d.max() <= GAP
    assert np.degrees(np.arccos(np.clip(np.abs((n * want).sum(1)), 0.0, 1.0))).max() <= ANGLE
    assert project(flat, [(0, 0, 0)])[0][0] < 1e-9 and project(dome, [(0, 0, 0)])[0][0] > 0.5
    # the same normals as a list along the edge (every 10 degrees), by edge
    c = BRepAdaptor_Curve(edges[0])
    ts = np.linspace(c.FirstParameter(), c.LastParameter(), 37)
    listed = [_tilted((c.Value(t).X(), c.Value(t).Y(), 0.0)) for t in ts]
    dome2 = cqb.fill(wire, normals={edges[0]: listed})
    d2, n2 = project(dome2, pts)
    assert d2.max() <= GAP
    # the fill follows the listed normals interpolated along the edge (within 0.01 degrees,
    # or the FillWarning would fail this test); those stray from the exact ones by up to
    # 0.09 degrees between list entries 5 degrees apart (measured)
    assert np.degrees(np.arccos(np.clip(np.abs((n2 * want).sum(1)), 0.0, 1.0))).max() <= 0.12


def test_the_drop_in_calls_refill_or_refuse_a_fit_folded_inside(monkeypatch):
    """The drop-in calls take the same guard as fill_holes against a fit that folds over
    inside the hole (core.patch.Patch.fold, replaced here so each case is reached): filled
    again at another resolution when that one does not fold, refused when none does."""
    from cq_biharmonic.core.patch import Patch

    from test_fill import fold_first_fit
    calls = fold_first_fit(monkeypatch)
    wire, edges = saddle_wire()
    ours = cqb.fill(wire)
    assert len(calls) == 2 and calls[1] > 2 * calls[0]
    assert valid(ours) and all(figures(ours, e)[0] <= GAP for e in edges)
    monkeypatch.setattr(Patch, "fold", lambda self, U, surf: (170.0, 0))
    with pytest.raises(cqb.FillError, match="folds over inside the hole near"):
        cqb.fill(wire)
