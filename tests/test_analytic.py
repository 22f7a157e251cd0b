"""The analytic surfaces a hole's boundary data lie on (core.analytic), against the
surfaces the samples were taken from; and holes filled with them, measured with OCCT."""
import math
import warnings

import numpy as np
import pytest

from cq_biharmonic.core.analytic import fit_analytic, signed_area


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _sphere_loop(centre, radius, pole, cap_deg, n=200, outward=True, wobble=0.0):
    """Samples of a closed loop about ``pole`` on a sphere, ``cap_deg`` from it (its
    angular radius varying by ``wobble``): points, normals, inward directions (to the pole)."""
    pole = _unit(np.asarray(pole, float))
    e = np.eye(3)[int(np.argmin(np.abs(pole)))]
    p = _unit(e - (e @ pole) * pole)
    q = np.cross(pole, p)
    s = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a = np.radians(cap_deg) * (1 + wobble * np.sin(3 * s))
    d = np.cos(a)[:, None] * pole + np.sin(a)[:, None] * (np.cos(s)[:, None] * p + np.sin(s)[:, None] * q)
    X = centre + radius * d
    T = _unit(pole - (d @ pole)[:, None] * d)
    return X, (d if outward else -d), T


def test_sphere_recovered_with_its_chart():
    c = np.array([1.0, -2.0, 3.0])
    X, N, T = _sphere_loop(c, 7.0, (1, 2, 2), 40, wobble=0.2)
    a = fit_analytic(X, N, T, 1e-9, 1e-4, 10.0)
    assert a is not None and a.kind == "sphere" and a.direct
    assert abs(a.radius - 7.0) < 1e-12 and np.linalg.norm(a.origin - c) < 1e-12
    assert a.gap.max() < 1e-12 and np.nanmax(a.angle_deg) < 1e-4
    uv = a.uv(X)
    assert np.abs(a.point(uv) - X).max() < 1e-12
    assert np.abs(a.normal(uv) - N).max() < 1e-12
    # the chart: the loop's middle at u = v = 0, away from the poles and the seam
    assert np.abs(a.uv(c + 7.0 * _unit(np.array([1.0, 2, 2])))).max() < 0.05
    assert np.abs(uv[:, 1]).max() < np.radians(60) and np.abs(uv[:, 0]).max() < np.radians(60)
    # the frame is direct (y = z x x) where the normals point outward
    assert np.allclose(np.cross(a.z, a.x), a.y)


def test_concave_sphere_gets_an_indirect_frame():
    X, N, T = _sphere_loop(np.zeros(3), 3.0, (0, 0, 1), 30, outward=False)
    a = fit_analytic(X, N, T, 1e-9, 1e-4, 3.0)
    assert a is not None and a.kind == "sphere" and not a.direct
    assert np.allclose(np.cross(a.z, a.x), -a.y)
    assert np.abs(a.normal(a.uv(X)) - N).max() < 1e-12


def test_cylinder_recovered():
    axis = _unit(np.array([0.0, 1.0, 1.0]))
    o = np.array([2.0, 0.0, -1.0])
    e1 = np.array([1.0, 0, 0])
    e2 = np.cross(axis, e1)
    s = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    u = 0.8 * np.cos(s) + 0.3            # a loop on the cylinder, round u = 0.3, v = 0
    v = 2.0 * np.sin(s)
    ring = np.cos(u)[:, None] * e1 + np.sin(u)[:, None] * e2
    X = o + 4.0 * ring + v[:, None] * axis
    T = np.full_like(X, np.nan)
    a = fit_analytic(X, ring, T, 1e-9, 1e-4, 10.0)
    assert a is not None and a.kind == "cylinder" and a.direct
    assert abs(a.radius - 4.0) < 1e-10 and abs(abs(a.z @ axis) - 1) < 1e-12
    off = a.origin - o                    # the frame's origin lies on the axis
    assert np.linalg.norm(off - (off @ axis) * axis) < 1e-10
    assert np.abs(a.point(a.uv(X)) - X).max() < 1e-10


def test_a_loop_sampled_densely_on_one_side_keeps_the_seam_off_it():
    """A loop on a cylinder round 275 degrees of it (u from -2.4 to 2.4), sampled 15 times
    as densely along one side: the samples' mean direction leans to that side, so a
    chart centred on it would put its seam on the loop; the seam goes in the widest gap
    between the samples' directions instead, and the loop lies in the regular chart."""
    axis, o, r = np.array([0.0, 0.0, 1.0]), np.array([1.0, -2.0, 0.5]), 3.0
    e1, e2 = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])

    def side(u0, u1, v0, v1, n):
        t = np.linspace(0, 1, n, endpoint=False)
        return u0 + (u1 - u0) * t, v0 + (v1 - v0) * t
    parts = [side(-2.4, 2.4, 0, 0, 40), side(2.4, 2.4, 0, 2, 600),
             side(2.4, -2.4, 2, 2, 40), side(-2.4, -2.4, 2, 0, 40)]
    u = np.concatenate([p[0] for p in parts])
    v = np.concatenate([p[1] for p in parts])
    ring = np.cos(u)[:, None] * e1 + np.sin(u)[:, None] * e2
    X = o + r * ring + v[:, None] * axis
    mean = ring.mean(0)
    assert abs(np.arctan2(mean[1], mean[0])) > 1.0        # leans well off the loop's middle (u = 0)
    a = fit_analytic(X, ring, np.full_like(X, np.nan), 1e-9, 1e-4, 10.0)
    assert a is not None and a.kind == "cylinder"
    assert np.abs(a.uv(X)[:, 0]).max() < np.pi - 0.15 and np.abs(a.point(a.uv(X)) - X).max() < 1e-9


def test_plane_and_what_fits_none():
    s = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    X = np.column_stack((3 * np.cos(s), np.sin(s) + 0.2 * np.sin(3 * s), np.full_like(s, 5.0)))
    N = np.tile([0.0, 0, -1], (100, 1))
    a = fit_analytic(X, N, np.full_like(X, np.nan), 1e-9, 1e-4, 6.0)
    assert a is not None and a.kind == "plane" and np.allclose(a.z, [0, 0, -1])
    assert np.abs(a.uv(X) @ np.vstack((a.x, a.y)) + a.origin - X).max() < 1e-12
    # a loop on an ellipsoid (semi-axes 6, 5, 4): none of the four
    th, ph = 0.5 + 0.3 * np.cos(s), 0.4 * np.sin(s)
    d = np.column_stack((np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), np.sin(th)))
    X = d * [6.0, 5.0, 4.0]
    N = _unit(d / [6.0, 5.0, 4.0])
    assert fit_analytic(X, N, np.full_like(X, np.nan), 1e-6, 0.01, 4.0) is None
    # too few samples with normals
    assert fit_analytic(X[:9], N[:9], np.full((9, 3), np.nan), 1.0, 90.0, 4.0) is None


def test_torus_recovered_round_its_inner_side():
    """A loop on a torus (R 5, r 2, axis (1, 1, 1) through (1, 2, 3)) round its inner,
    saddle-shaped side, where the tube's angle v crosses pi: the chart's v runs round it."""
    s = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    axis = _unit(np.array([1.0, 1, 1]))
    o = np.array([1.0, 2, 3])
    e1 = _unit(np.cross(axis, [1.0, 0, 0]))
    e2 = np.cross(axis, e1)
    t = np.radians(180 + 25 * np.sin(s))
    p = 0.4 * np.cos(s)
    C = np.cos(p)[:, None] * e1 + np.sin(p)[:, None] * e2
    d = np.cos(t)[:, None] * C + np.sin(t)[:, None] * axis
    X = o + 5 * C + 2 * d
    a = fit_analytic(X, d, np.full_like(X, np.nan), 1e-9, 1e-4, 4.0)
    assert a is not None and a.kind == "torus" and a.direct
    assert abs(a.major - 5) < 1e-9 and abs(a.radius - 2) < 1e-9 and abs(abs(a.z @ axis) - 1) < 1e-12
    assert np.linalg.norm(a.origin - o) < 1e-9
    uv = a.uv(X)
    assert np.abs(a.point(uv) - X).max() < 1e-9 and np.abs(a.normal(uv) - d).max() < 1e-9
    assert abs(abs(a.v0) - np.pi) < 0.05 and np.ptp(uv[:, 1]) < np.radians(60)     # no jump at v = pi
    # the tube's inside (normals towards its centre circle): an indirect frame
    b = fit_analytic(X, -d, np.full_like(X, np.nan), 1e-9, 1e-4, 4.0)
    assert b is not None and b.kind == "torus" and not b.direct
    assert np.abs(b.normal(b.uv(X)) + d).max() < 1e-9


def test_tolerances_decide():
    X, N, T = _sphere_loop(np.zeros(3), 10.0, (0, 0, 1), 20)
    rng = np.random.default_rng(1)
    Xn = X + 1e-7 * _unit(rng.normal(size=X.shape))
    assert fit_analytic(Xn, N, T, 1e-8, 0.01, 7.0) is None
    a = fit_analytic(Xn, N, T, 1e-6, 0.01, 7.0)
    assert a is not None and a.kind == "sphere" and 1e-8 < a.gap.max() < 2e-7
    Nn = _unit(N + 1e-3 * rng.normal(size=N.shape))     # normals 0.06 degrees off
    assert fit_analytic(X, Nn, T, 1e-3, 0.01, 7.0) is None


def test_loops_outside_the_regular_chart_are_none():
    # a cap beyond a hemisphere reaches the chart's poles (its middle is the chart's
    # u = v = 0, the poles a quarter turn away)
    X, N, T = _sphere_loop(np.zeros(3), 1.0, (0, 0, 1), 100)
    assert fit_analytic(X, N, T, 1e-9, 1e-4, 2.0) is None
    X, N, T = _sphere_loop(np.zeros(3), 1.0, (0, 0, 1), 80)
    assert fit_analytic(X, N, T, 1e-9, 1e-4, 2.0) is not None


def test_signed_area():
    s = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    ccw = np.column_stack((np.cos(s), np.sin(s)))
    assert signed_area(ccw) == pytest.approx(math.pi, rel=1e-4)
    assert signed_area(ccw[::-1]) == pytest.approx(-math.pi, rel=1e-4)


# --- holes filled with them (OCCT) ------------------------------------------------------

cq = pytest.importorskip("cadquery")


def _fill_face(res):
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    (face,) = [f if hasattr(f, "wrapped") else cq.Shape.cast(f) for f in res.faces]
    return face, BRepAdaptor_Surface(face.wrapped).GetType()


def _face_points(face, n=30):
    """Points of a face's tessellation (an independent look at where the fill lies)."""
    vs, _ = face.tessellate(0.01)
    return np.array([v.toTuple() for v in vs])


def _edge_gap(res, sample):
    """Largest distance from points along the hole's edges to the fill (BRepExtrema)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt
    face, _ = _fill_face(res)
    worst = 0.0
    for w in sample.holes[0]:
        for e in w.Edges():
            for t in np.linspace(0, 1, 25):
                p = e.positionAt(t)
                d = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(gp_Pnt(*p.toTuple())).Vertex(), face.wrapped)
                worst = max(worst, d.Value())
    return worst


def _own_edge_gap(res):
    """Largest distance, along the fill's own edges, between each edge's 3D curve and the
    fill's surface at the edge's pcurve (101 parameters per edge, ends included)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
    face, _ = _fill_face(res)
    surf = BRepAdaptor_Surface(face.wrapped)
    worst = 0.0
    for e in face.Edges():
        c3, c2 = BRepAdaptor_Curve(e.wrapped), BRepAdaptor_Curve2d(e.wrapped, face.wrapped)
        for t in np.linspace(c3.FirstParameter(), c3.LastParameter(), 101):
            uv = c2.Value(t)
            worst = max(worst, c3.Value(t).Distance(surf.Value(uv.X(), uv.Y())))
    return worst


def _solid_ok(res, volume):
    from OCP.BRepCheck import BRepCheck_Analyzer
    shape = res.shape if hasattr(res.shape, "wrapped") else cq.Shape.cast(res.shape)
    assert BRepCheck_Analyzer(shape.wrapped).IsValid()
    assert len(shape.Solids()) == 1 and shape.Solids()[0].Volume() == pytest.approx(volume, rel=1e-9)


def test_sphere_hole_filled_with_the_sphere():
    from OCP.GeomAbs import GeomAbs_Sphere

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    s = samples.sphere_pentagon()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Sphere and res.holes[0].domain_method == "analytic"
    r = np.linalg.norm(_face_points(face), axis=1)          # the sample's sphere: radius 10 about 0
    assert np.abs(r - 10.0).max() < 1e-9
    # (the edges' points lie on the face; its own edges' pcurves within PCURVE_GAP x
    # tolerance = 1e-8 of the chart's images)
    assert _edge_gap(res, s) < 1e-9 and res.report.max_gap < 1e-8 and res.report.max_angle_deg < 1e-4
    assert _own_edge_gap(res) < 1e-8
    _solid_ok(res, s.volume)
    assert any("filled with the sphere of radius 10" in n for n in res.report.notes)
    # two loops: the annulus between them on the sphere
    s = samples.sphere_annulus()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Sphere and len(face.Wires()) == 2
    # (the tessellation's points on the edges are the edges' own: these intersection
    # curves lie up to 4.4e-9 off the sphere)
    assert np.abs(np.linalg.norm(_face_points(face), axis=1) - 10.0).max() < 1e-8
    assert _edge_gap(res, s) < 1e-8 and _own_edge_gap(res) < 1e-8
    _solid_ok(res, s.volume)


def test_vertex_blend_filled_with_its_sphere_and_g2_asked_is_not():
    from OCP.GeomAbs import GeomAbs_Sphere

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    s = samples.box_corner()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Sphere
    (truth,) = s.removed
    assert truth.geomType() == "SPHERE"
    centre = truth.wrapped and np.array(
        cq.Shape.cast(truth.wrapped)._geomAdaptor().Sphere().Location().Coord())
    assert np.abs(np.linalg.norm(_face_points(face) - centre, axis=1) - 2.5).max() < 1e-9
    _solid_ok(res, s.volume)
    # G2: the sphere's curvature is not its cylindrical neighbours', so not this way
    res2 = cb.fill_holes(s.shell, s.holes, continuity="G2")
    assert _fill_face(res2)[1] != GeomAbs_Sphere and res2.holes[0].domain_method != "analytic"


def test_concave_sphere_cylinder_and_plane():
    from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane, GeomAbs_Sphere

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    # a spherical pocket in a box: the fill's normal points to the sphere's centre
    pocket = cq.Workplane().box(30, 30, 20).faces(">Z").workplane().sphere(8, combine="cut").val()
    s = samples.cut("pocket", pocket, cq.Solid.makeBox(4, 4, 9, cq.Vector(-2, -2, 0)))
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Sphere and not face._geomAdaptor().Position().Direct()
    assert np.abs(np.linalg.norm(_face_points(face) - [0, 0, 10], axis=1) - 8).max() < 1e-9
    _solid_ok(res, s.volume)
    # a window in a cylinder's side
    cyl = cq.Solid.makeCylinder(5, 20)
    s = samples.cut("window", cyl, cq.Solid.makeBox(6, 3, 6, cq.Vector(2, -1.5, 7)))
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Cylinder
    P = _face_points(face)
    assert np.abs(np.hypot(P[:, 0], P[:, 1]) - 5).max() < 1e-9
    _solid_ok(res, s.volume)
    # a round window in a box's top
    box = cq.Solid.makeBox(10, 10, 10)
    s = samples.cut("top", box, cq.Solid.makeCylinder(2, 4, cq.Vector(5, 5, 8)))
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Plane and np.abs(_face_points(face)[:, 2] - 10).max() < 1e-12
    _solid_ok(res, s.volume)


def test_torus_hole_filled_with_the_torus():
    """The hexagon on a torus' inner side: filled with the torus (the patch came within
    1.3e-5 of the hole's size of it), measured against the removed face's torus."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Torus

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    s = samples.torus_hexagon()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Torus
    (truth,) = s.removed
    tor = BRepAdaptor_Surface(truth.wrapped).Torus()
    ax = tor.Axis()
    o, a = np.array(ax.Location().Coord()), np.array(ax.Direction().Coord())
    # the fill's torus is the removed face's, as near as the edges' data say (the hole's
    # edges, intersection curves, lie up to 5e-8 off that torus)
    got = BRepAdaptor_Surface(face.wrapped).Torus()
    assert abs(got.MajorRadius() - tor.MajorRadius()) < 1e-7 and abs(got.MinorRadius() - tor.MinorRadius()) < 1e-7
    go = np.array(got.Axis().Location().Coord()) - o
    assert np.linalg.norm(go - (go @ a) * a) < 1e-7 and abs(go @ a) < 1e-7
    assert abs(abs(np.dot(got.Axis().Direction().Coord(), a)) - 1) < 1e-12
    assert _edge_gap(res, s) < 1e-7 and _own_edge_gap(res) < 1e-7
    _solid_ok(res, s.volume)


def test_options_that_ask_for_the_patch():
    from OCP.GeomAbs import GeomAbs_BSplineSurface

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    s = samples.sphere_pentagon()
    for opts in ({"reference": "none"}, {"tension": 1.2}, {"domain": "develop"}, {"cross": "perpendicular"},
                 {"through": [(0.0, 0.0, 10.0)]}):
        res = cb.fill_holes(s.shell, s.holes, **opts)
        assert _fill_face(res)[1] == GeomAbs_BSplineSurface and res.holes[0].domain_method != "analytic", opts


def test_loose_tolerances_do_not_make_a_nearly_round_hole_a_sphere():
    """A ball squashed by 1e-4 in x (a B-spline face): with tolerance 1e-2 and 1 degree the
    data round a hole in its top lie within both of a sphere, but not on one
    (ANALYTIC_GAP): the patch follows the edges instead, far closer than the tolerance.
    (Squashed in z, the loop and its normals would be round, and on a sphere.)"""
    from OCP.GeomAbs import GeomAbs_BSplineSurface

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    from cq_biharmonic.core.analytic import fit_analytic as fit
    squashed = cq.Solid.makeSphere(10).transformGeometry(cq.Matrix([[0.9999, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]))
    s = samples.cut("squashed", squashed, cq.Solid.makeCylinder(4, 5, cq.Vector(0, 0, 7)))
    res = cb.fill_holes(s.shell, s.holes, tolerance=1e-2, angle_tolerance=1.0)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_BSplineSurface and res.holes[0].domain_method != "analytic"
    assert _edge_gap(res, s) < 1e-5
    # while a sphere meets the samples within the loose tolerances
    pts = np.array([e.positionAt(t).toTuple() for e in s.holes[0][0].Edges() for t in np.linspace(0, 1, 40)])
    nrm = np.array([s.shell.Faces()[0].normalAt(cq.Vector(*p)).toTuple() for p in pts])
    a = fit(pts, nrm, np.full_like(pts, np.nan), 5e-3, 0.5, 10.0)
    assert a is not None and a.kind in ("sphere", "plane") and a.gap.max() > 5e-7


def test_a_face_brepcheck_refuses_falls_back_to_the_patch(monkeypatch):
    """Where BRepCheck finds the analytic face invalid, the hole gets the patch, and its
    edges keep no pcurve on the unused surface (one pcurve per face using them)."""
    from OCP.GeomAbs import GeomAbs_BSplineSurface
    from OCP.TopAbs import TopAbs_EDGE

    import cq_biharmonic as cb
    import cq_biharmonic.occt.hole as hole
    from cq_biharmonic.app import samples
    from cq_biharmonic.occt.compat import shapes
    monkeypatch.setattr(hole, "valid_shape", lambda shape: False)
    s = samples.sphere_pentagon()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_BSplineSurface and res.holes[0].domain_method != "analytic"
    for e in shapes(face.wrapped, TopAbs_EDGE):
        curves = e.TShape().Curves()
        pcurves = [c for c in curves if c.IsCurveOnSurface()]
        assert len(pcurves) == 2, len(pcurves)          # the neighbour's and the fill's
    assert res.report.ok and res.report.valid and res.report.closed


def test_bands_round_an_axis_are_filled_with_a_seam():
    """Two loops once round a cylinder's or torus' axis: the face between them on that
    surface, one wire with a seam edge of its own (a line along the axis, a meridian
    arc), measured from the shapes: the capped cylinder's band (samples.cylinder_band)
    and the filleted cylinder whose top fillet was removed (the real-parts issue's
    case: two loops on two pieces of the shell, the intact volume back)."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Torus

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    s = samples.cylinder_band()
    res = cb.fill_holes(s.shell, s.holes)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Cylinder and res.holes[0].domain_method == "analytic"
    assert len(face.Wires()) == 1 and sum(BRep_Tool.IsClosed_s(e.wrapped, face.wrapped) for e in face.Edges()) == 1
    P = _face_points(face)
    assert np.abs(np.hypot(P[:, 0], P[:, 1]) - 3).max() < 1e-12
    assert _edge_gap(res, s) < 1e-9 and _own_edge_gap(res) < 1e-9
    _solid_ok(res, s.volume)
    cyl = cq.Workplane().circle(10).extrude(20).edges(">Z").fillet(3).val()
    (tor,) = [f for f in cyl.Faces() if f.geomType() == "TORUS"]
    shell = cq.Shell.makeShell([f for f in cyl.Faces() if not f.isSame(tor)])
    res = cb.fill_holes(shell)
    face, kind = _fill_face(res)
    assert kind == GeomAbs_Torus and res.report.max_gap < 1e-9 and res.report.max_angle_deg < 1e-4
    assert _own_edge_gap(res) < 1e-9
    _solid_ok(res, cyl.Volume())


def test_pcurves_take_as_few_poles_as_their_gap_needs():
    """An analytic fill's pcurve is laid at as few points as keep it within PCURVE_GAP times
    the tolerance of the chart's exact images (not at the mesh's density: 676 poles for
    one circle): the fill's own edge measured by OCCT at 2001 parameters lies within that
    (and a looser tolerance takes fewer poles, still within it)."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    from cq_biharmonic.occt.compat import shapes, static
    from cq_biharmonic.occt.hole import PCURVE_GAP
    s = samples.sphere_circle()
    poles = []
    for tol in (1e-6, 1e-4):
        res = cb.fill_holes(s.shell, s.holes, tolerance=tol)
        face, _ = _fill_face(res)
        assert res.holes[0].domain_method == "analytic"
        (edge,) = shapes(face.wrapped, TopAbs_EDGE)
        poles.append(static(BRep_Tool, "CurveOnSurface")(edge, face.wrapped, 0.0, 0.0).NbPoles())
        from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
        c3, c2 = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face.wrapped)
        surf = BRepAdaptor_Surface(face.wrapped)
        worst = 0.0
        for t in np.linspace(c3.FirstParameter(), c3.LastParameter(), 2001):
            uv = c2.Value(t)
            worst = max(worst, c3.Value(t).Distance(surf.Value(uv.X(), uv.Y())))
        assert worst < PCURVE_GAP * tol, (tol, worst)
        _solid_ok(res, s.volume)
    assert poles[0] < 676 / 2 and poles[1] < poles[0], poles


def test_a_whole_circles_pcurve_is_closed_and_smooth_where_it_meets_itself():
    """An edge once round a circle: its pcurve on the sphere is the degree-7 spline
    continued past both ends (PERIODIC_DEGREE), so it closes with the same point and
    tangent at the edge's vertex and needs fewer poles than a not-a-knot quintic (156 at
    1e-3 of the tolerance, 110 at 1e-2); within its gap (the test above)."""
    from OCP.BRep import BRep_Tool
    from OCP.gp import gp_Pnt2d, gp_Vec2d
    from OCP.TopAbs import TopAbs_EDGE

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    from cq_biharmonic.occt.compat import shapes, static
    from cq_biharmonic.occt.hole import PERIODIC_DEGREE
    s = samples.sphere_circle()
    res = cb.fill_holes(s.shell, s.holes)
    face, _ = _fill_face(res)
    (edge,) = shapes(face.wrapped, TopAbs_EDGE)
    c2 = static(BRep_Tool, "CurveOnSurface")(edge, face.wrapped, 0.0, 0.0)
    assert c2.Degree() == PERIODIC_DEGREE and c2.NbPoles() < 90, c2.NbPoles()
    ends = []
    for t in (c2.FirstParameter(), c2.LastParameter()):
        p, v = gp_Pnt2d(), gp_Vec2d()
        c2.D1(t, p, v)
        ends.append((np.array(p.Coord()), np.array(v.Coord())))
    (p0, v0), (p1, v1) = ends
    assert np.linalg.norm(p1 - p0) < 1e-12 and np.linalg.norm(v1 - v0) < 1e-6 * np.linalg.norm(v0)
    _solid_ok(res, s.volume)


def test_same_surface_tells_a_face_on_the_fills_own_surface():
    """same_surface: a face and an analytic surface of the same kind, position, axis and
    radii (orientation aside) are one; moved, tilted or resized by 1e-5 of their size
    they are not, nor are two kinds."""
    from OCP.Geom import Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    from cq_biharmonic.occt.face import same_surface

    def ax(o=(0, 0, 0), z=(0, 0, 1)):
        return gp_Ax3(gp_Pnt(*o), gp_Dir(*z))

    ball = cq.Workplane().sphere(10.0).faces().val().wrapped
    assert same_surface(ball, Geom_SphericalSurface(ax(), 10.0), 5.0)
    assert same_surface(ball, Geom_SphericalSurface(ax(z=(0, 0, -1)), 10.0), 5.0)     # the other way round
    assert not same_surface(ball, Geom_SphericalSurface(ax(o=(1e-4, 0, 0)), 10.0), 5.0)
    assert not same_surface(ball, Geom_SphericalSurface(ax(), 10.0 + 1e-4), 5.0)
    assert not same_surface(ball, Geom_Plane(ax()), 5.0)
    top = cq.Workplane().box(2, 2, 2).faces(">Z").val().wrapped                    # z = 1
    assert same_surface(top, Geom_Plane(ax(o=(5, 3, 1), z=(0, 0, -1))), 2.0)
    assert not same_surface(top, Geom_Plane(ax(o=(0, 0, 1 + 1e-4))), 2.0)
    assert not same_surface(top, Geom_Plane(ax(o=(0, 0, 1), z=(1e-4, 0, 1))), 2.0)
    wall = cq.Workplane().cylinder(10.0, 3.0).faces("not %PLANE").val().wrapped
    assert same_surface(wall, Geom_CylindricalSurface(ax(o=(0, 0, 7)), 3.0), 6.0)
    assert not same_surface(wall, Geom_CylindricalSurface(ax(o=(1e-4, 0, 0)), 3.0), 6.0)
    assert not same_surface(wall, Geom_CylindricalSurface(ax(), 3.0 - 1e-4), 6.0)
    ring = cq.Solid.makeTorus(8.0, 2.0).wrapped
    (tube,) = [f for f in cq.Shape.cast(ring).Faces()]
    assert same_surface(tube.wrapped, Geom_ToroidalSurface(ax(), 8.0, 2.0), 4.0)
    assert not same_surface(tube.wrapped, Geom_ToroidalSurface(ax(), 8.0, 2.0 + 1e-4), 4.0)
    assert not same_surface(tube.wrapped, Geom_ToroidalSurface(ax(o=(0, 0, 1e-4)), 8.0, 2.0), 4.0)


def test_edges_on_the_fills_own_surface_measure_as_they_do_everywhere():
    """measure_edges with ``on_surface`` (the angle and curvature at ON_SURFACE_POINTS points
    where the edge's face lies on the fill's surface, the gap everywhere) gives the
    figures of the full measurement on the seam-crossing square hole (its six edges' faces
    the fill's sphere): gaps alike, angles within 2e-5 degrees, G2 curvature within 1e-6."""
    from OCP.BRep import BRep_Tool

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    from cq_biharmonic.occt.compat import static
    from cq_biharmonic.occt.face import loops_size, measure_edges, same_surface
    s = samples.sphere_seam()
    res = cb.fill_holes(s.shell, s.holes)
    h = res.holes[0]
    assert h.domain_method == "analytic"
    surface = static(BRep_Tool, "Surface")(h.face)
    edges = [le for lp in h.loops for le in lp.edges]
    assert len(edges) == 6 and all(same_surface(le.face, surface, loops_size(h.loops)) for le in edges)
    cont = {le.index: "G2" for le in edges}
    full = measure_edges(h.face, h.loops, cont)
    few = measure_edges(h.face, h.loops, cont, on_surface={le.index for le in edges})
    for a, b in zip(full, few):
        assert a.gap <= b.gap <= 1.01 * a.gap + 1e-12, (a.gap, b.gap)
        assert abs(a.angle_deg - b.angle_deg) < 2e-5 and a.angle_deg < 1e-4
        assert abs(a.curvature - b.curvature) < 1e-6 and a.curvature < 1e-6


def test_a_checked_face_is_not_checked_again():
    """valid_shape(shape, checked): the shape's topology whole, the geometry of its faces
    but the checked ones: an invalid face (its circle 0.1 off its plane) fails the shape
    unless it is among them; a valid solid stays valid either way."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pln, gp_Pnt
    from OCP.TopoDS import TopoDS_Compound

    from cq_biharmonic.occt.face import valid_shape
    e = BRepBuilderAPI_MakeEdge(gp_Circ(gp_Ax2(gp_Pnt(0, 0, 0.1), gp_Dir(0, 0, 1)), 1.0)).Edge()
    bad = BRepBuilderAPI_MakeFace(gp_Pln(), BRepBuilderAPI_MakeWire(e).Wire()).Face()
    assert not BRepCheck_Analyzer(bad).IsValid()
    box = cq.Workplane().box(1, 1, 1).val()
    b = BRep_Builder()
    both = TopoDS_Compound()
    b.MakeCompound(both)
    b.Add(both, box.wrapped)
    b.Add(both, bad)
    assert not valid_shape(both) and not valid_shape(both, [box.Faces()[0].wrapped])
    assert valid_shape(both, [bad])
    assert valid_shape(box.wrapped) and valid_shape(box.wrapped, [f.wrapped for f in box.Faces()])


def _shell_without(solid, removed):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell
    b = BRep_Builder()
    shell = TopoDS_Shell()
    b.MakeShell(shell)
    for f in solid.Faces():
        if not removed(f):
            b.Add(shell, f.wrapped)
    return shell


def test_creases_are_g0_under_auto_and_sharp_cut_faces_come_back():
    """continuity="auto" leaves G0 the edges whose face lies more than CREASE_DEG off the
    one tangent plane a tangent-continuous fill can have at one of their corners (or that
    leave the plane the hole lies on, which another edge's face is tangent to, by more
    than PLANE_CREASE_DEG all along): a box's top between its vertical sides comes back
    as its plane, a fillet strip between its end faces as its cylinder (G1 along its long
    edges), a top between two fillets and two chamfers as its plane (G1 along the
    fillets), each the intact solid's volume
    and on its edges (BRepExtrema); G1 asked keeps every edge G1; a vertex blend between
    smooth corners has no crease."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane

    import cq_biharmonic as cb
    from cq_biharmonic.app import samples
    box = cq.Workplane().box(4, 3, 2).val()
    strip = cq.Workplane().box(4, 3, 2).edges("|X and >Z and >Y").fillet(0.5).val()
    # a top between two fillets and two chamfers (45 deg): its loop lies on the plane the
    # fillets are tangent to, and the chamfers leave it all along
    mixed = cq.Workplane().box(4, 3, 2).edges(">Z and |X").fillet(0.3).edges(">Z and |Y").chamfer(0.3).val()
    for solid, removed, kind, g1_edges in (
            (box, lambda f: f.Center().z > 0.99, GeomAbs_Plane, 0),
            (strip, lambda f: f.geomType() == "CYLINDER", GeomAbs_Cylinder, 2),
            (mixed, lambda f: f.geomType() == "PLANE" and f.normalAt().z > 0.999, GeomAbs_Plane, 2)):
        shell = _shell_without(solid, removed)
        res = cb.fill_holes(shell)
        face = res.holes[0].face
        assert BRepAdaptor_Surface(face).GetType() == kind and res.report.ok
        conts = [e.continuity for e in res.report.edges]
        assert conts.count("G0") == 4 - g1_edges and conts.count("G1") == g1_edges, conts
        assert any("continuity auto: G0 along" in n for n in res.report.notes)
        out = cq.Shape.cast(res.shape.wrapped if hasattr(res.shape, "wrapped") else res.shape)
        assert out.isValid() and out.Volume() == pytest.approx(solid.Volume(), rel=1e-9)
        for e in solid.Faces()[[removed(f) for f in solid.Faces()].index(True)].Edges():
            for t in np.linspace(0, 1, 11):
                from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
                from OCP.gp import gp_Pnt
                v = BRepBuilderAPI_MakeVertex(gp_Pnt(*e.positionAt(t).toTuple())).Vertex()
                assert BRepExtrema_DistShapeShape(v, face).Value() < 1e-9
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", cb.FillWarning)     # the strip's G1 fill curls at its ends
            g1 = cb.fill_holes(shell, continuity="G1")
        assert all(e.continuity == "G1" for e in g1.report.edges)
        assert not any("continuity auto" in n for n in g1.report.notes)
    s = samples.box_corner()
    assert not any("G0 along" in n for n in cb.fill_holes(s.shell, s.holes).report.notes)
