"""Face and solid: the fitted surface as a trimmed OCCT face, sewn into the shape, checked.

* :func:`bspline_surface` / :func:`bspline_curve2d` turn the numeric core's
  B-splines into ``Geom_BSplineSurface`` / ``Geom2d_BSplineCurve``;
  :func:`analytic_surface` its planes, spheres, cylinders and tori
  (:mod:`cq_biharmonic.core.analytic`) into OCCT's own.
* :func:`make_face` trims the surface by the hole's *own* edges: every edge gets
  a pcurve on the new surface (the domain boundary, in the edge's own
  parameter), so the fill shares its edges with the faces around the hole and
  the solid closes without a sewing tolerance.
* :func:`measure_edges` measures, on the final face, the gap between each edge
  and the fill and the angle between the fill's and the adjacent face's
  normals.
* :func:`assemble` puts the shape's faces and the fills into one shell and, if
  it is closed, one solid, oriented outward, and checks it with BRepCheck.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Geom import Geom_BSplineSurface
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Face, TopoDS_Shell, TopoDS_Solid, TopoDS_Wire

from ..core.analytic import Analytic
from ..core.fit import Surface
from .compat import array1_int, array1_pnt2d, array1_real, array2_pnt, shapes, static
from .loops import Loop


def _knots(t: np.ndarray):
    """Full knot vector -> (distinct knots, multiplicities) as OCCT arrays (a knot within
    1e-14, relative, of the one before it repeats it)."""
    t = np.asarray(t, float)
    new = np.ones(len(t), bool)
    new[1:] = np.abs(np.diff(t)) > 1e-14 * np.maximum(1.0, np.abs(t[1:]))
    starts = np.flatnonzero(new)
    vals, mults = t[starts].tolist(), np.diff(np.append(starts, len(t))).tolist()
    K = array1_real(1, len(vals))
    M = array1_int(1, len(vals))
    for i, (v, m) in enumerate(zip(vals, mults), 1):
        K.SetValue(i, v)
        M.SetValue(i, m)
    return K, M


def bspline_surface(S: Surface) -> Geom_BSplineSurface:
    """The OCCT surface of a fitted :class:`~cq_biharmonic.core.fit.Surface` (same knots and poles)."""
    nu, nv, _ = S.P.shape
    poles = array2_pnt(1, nu, 1, nv)
    for i, row in enumerate(np.asarray(S.P, float).tolist(), 1):
        for j, (x, y, z) in enumerate(row, 1):
            poles.SetValue(i, j, gp_Pnt(x, y, z))
    uk, um = _knots(S.tu)
    vk, vm = _knots(S.tv)
    return Geom_BSplineSurface(poles, uk, vk, um, vm, S.k, S.k)


def analytic_surface(a: Analytic):
    """The ``Geom_Plane``, ``Geom_SphericalSurface``, ``Geom_CylindricalSurface`` or
    ``Geom_ToroidalSurface`` of
    ``a`` in its own frame (an indirect one where ``a.direct`` is False), so that its
    parameters are ``a``'s chart coordinates."""
    from OCP.Geom import Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface
    from OCP.gp import gp_Ax3, gp_Dir
    ax = gp_Ax3(gp_Pnt(*map(float, a.origin)), gp_Dir(*map(float, a.z)), gp_Dir(*map(float, a.x)))
    if not a.direct:
        ax.YReverse()
    if a.kind == "plane":
        return Geom_Plane(ax)
    if a.kind == "sphere":
        return Geom_SphericalSurface(ax, float(a.radius))
    if a.kind == "torus":
        return Geom_ToroidalSurface(ax, float(a.major), float(a.radius))
    return Geom_CylindricalSurface(ax, float(a.radius))


def bspline_curve2d(t: np.ndarray, c: np.ndarray, k: int) -> Geom2d_BSplineCurve:
    """A ``Geom2d_BSplineCurve`` from a full knot vector t, coefficients c (#n,2), degree k."""
    poles = array1_pnt2d(1, len(c))
    for i, (x, y) in enumerate(np.asarray(c, float).tolist(), 1):
        poles.SetValue(i, gp_Pnt2d(x, y))
    K, M = _knots(t)
    return Geom2d_BSplineCurve(poles, K, M, k)


@dataclass
class EdgeFigures:
    """Measured on the final face along one hole edge.

    Attributes:
        loop, edge: position of the edge in the hole (loop index, edge index in the loop).
        gap: largest distance between the edge's 3D curve and the fill (model units).
        angle_deg: largest angle between the fill's normal and the adjacent face's.
        continuity: "G0", "G1" or "G2" (what was asked and imposed on this edge).
        curvature: G2 edges: the largest difference of normal curvature (over tangent
            directions) between the fill and the adjacent face at the points measured
            (but near vertices where the fill is G1 only), relative to the face's largest
            principal curvature there plus 1/size of the hole (its edges' bounding box
            diagonal); NaN otherwise.
        permitted: G2 edges: the largest curvature mismatch of the neighbours themselves
            at the edge's ends (where it meets another face, or a seam or knot line of
            its own), same measure: what curvature continuity can reach near there.
        gap_allowed, angle_allowed: what the gap and the angle may be where they are
            largest: the tolerances, or more where the data permit no less
            (:mod:`cq_biharmonic.occt.permits`); NaN when not measured against them.
        gap_over, angle_over: the largest ratio, over the points measured, of the gap
            (angle) to what it may be there (> 1: a miss somewhere; the angle along G1
            and G2 edges only, 0 along G0 edges).
        limit: what set the allowance beyond the tolerances there ("" for nothing).
        angle_beyond: the largest excess (degrees) of the angle over what it may be, point
            by point, plus the angle tolerance (a fold: the normal turned over beyond what
            the data force).
        gap_beyond: the largest excess (model units) of the gap over what it may be, point
            by point (0 where it is within everywhere).
    """
    loop: int
    edge: int
    gap: float
    angle_deg: float
    continuity: str
    curvature: float = float("nan")
    permitted: float = 0.0
    gap_allowed: float = float("nan")
    angle_allowed: float = float("nan")
    gap_over: float = 0.0
    angle_over: float = 0.0
    limit: str = ""
    angle_beyond: float = 0.0
    gap_beyond: float = 0.0
    curvature_over: float = float("nan")

    @property
    def within_gap(self) -> bool:
        return self.gap_over <= 1.0

    @property
    def within_angle(self) -> bool:
        return self.angle_over <= 1.0


@dataclass
class ThroughFigures:
    """Measured on the final face at a point or along a curve it must pass through.

    Attributes:
        label: the constraint, as messages name it.
        gap: largest distance from the constraint's points to the fill's surface.
        angle_deg: angle between the fill's normal and the one asked (points with a
            normal), NaN otherwise.
    """
    label: str
    gap: float
    angle_deg: float


def measure_points(face: TopoDS_Face, label: str, X: np.ndarray, normal: np.ndarray | None = None) -> ThroughFigures:
    """Distances of the points X (#k,3) from the face's surface (OCCT's projection), and
    at a single point the angle between the surface normal and ``normal`` (3,)."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.GeomLProp import GeomLProp_SLProps
    S = static(BRep_Tool, "Surface")(face)
    proj = GeomAPI_ProjectPointOnSurf()
    gap, ang = 0.0, float("nan")
    for x in np.asarray(X, float).reshape(-1, 3):
        proj.Init(gp_Pnt(*map(float, x)), S)
        if proj.NbPoints() == 0:
            return ThroughFigures(label, float("inf"), ang)
        gap = max(gap, float(proj.LowerDistance()))
        if normal is not None:
            u, v = proj.LowerDistanceParameters()
            n = GeomLProp_SLProps(S, u, v, 1, 1e-9).Normal()
            c = abs(float(np.dot([n.X(), n.Y(), n.Z()], normal)) / float(np.linalg.norm(normal)))
            ang = float(np.degrees(np.arccos(min(1.0, c))))
    return ThroughFigures(label, gap, ang)


def make_face(surface, loops: list[Loop], pcurves: dict[int, Geom2d_BSplineCurve],
              tol: float = 1e-7) -> TopoDS_Face:
    """The surface (a ``Geom_Surface``) trimmed by the loops' own edges (outer wire first).

    ``pcurves`` maps each edge's shape index to its domain curve, in the edge's
    own parameter.  The edges are changed in place (a pcurve is added), so they
    must belong to the caller's private copy of the shape.
    """
    b = BRep_Builder()
    face = TopoDS_Face()
    b.MakeFace(face, surface, tol)
    loc = TopLoc_Location()
    for loop in loops:
        wire = TopoDS_Wire()
        b.MakeWire(wire)
        for le in loop.edges:
            b.UpdateEdge(le.edge, pcurves[le.index], surface, loc, static(BRep_Tool, "Tolerance")(le.edge))
            b.Add(wire, le.edge.Reversed() if le.reversed else le.edge)
        wire.Closed(True)
        b.Add(face, wire)
    return face


def drop_pcurves(surface, loops: list[Loop]) -> None:
    """Take the pcurves on ``surface`` off the loops' edges again (a face built by
    :func:`make_face` and then not used)."""
    b = BRep_Builder()
    loc = TopLoc_Location()
    for loop in loops:
        for le in loop.edges:
            b.UpdateEdge(le.edge, None, surface, loc, static(BRep_Tool, "Tolerance")(le.edge))


def measure_edges(face: TopoDS_Face, loops: list[Loop], continuity: dict[int, str],
                  samples: list | None = None, n: int = 200,
                  permitted: dict[int, float] | None = None,
                  g1_zones: list | None = None, permits=None,
                  tolerances: tuple[float, float] | None = None,
                  seam_zones: list | None = None, curvature_tol: float = 1e-2,
                  on_surface: set[int] | frozenset[int] = frozenset()) -> list[EdgeFigures]:
    """Gap and normal angle along every hole edge, on the final face (see :class:`EdgeFigures`).

    For the k-th edge (loop by loop) the points are ``samples[k] = (t, X, N, W)``: edge
    parameters (#m,), the edge's points there (#m,3), the adjacent face's unit
    normals (#m,3, NaN without a face) and its second fundamental forms (#m,3,3, or
    None: evaluated here where needed), as the fill sampled them between its fit
    samples, where the fit is least constrained, and for the gap also n points uniform
    in the edge's parameter (200: with 24, a fill 1.07e-6 off an edge between them was
    reported within 1e-6); without samples, those n points and the edge's ends.
    The gap is |C(t) - S(p(t))| with p the edge's pcurve on the fill, the angle is
    between S's normal there and N (signed: a fold shows as ~180 degrees).  Along G2
    edges also the curvature jump (EdgeFigures.curvature) at the same points but the
    edge's ends and points within ``g1_zones`` ((point (3,), radius) pairs: about
    vertices where the fill is G1 only); ``permitted`` gives per G2 edge index its
    EdgeFigures.permitted; ``seam_zones`` ((point (3,), radius, mismatch) triples: about
    vertices where the edges run on smoothly and the neighbours' own curvatures differ by
    the mismatch) raise the curvature allowed there from ``curvature_tol`` to that mismatch
    (EdgeFigures.curvature_over).  With ``tolerances`` (gap, angle in degrees) every point is
    judged against its allowance: those, raised where ``permits`` (a
    :class:`~cq_biharmonic.occt.permits.Permits`) say the data permit no less
    (EdgeFigures.gap_allowed and the rest).  ``on_surface``: indices of edges (without
    ``samples``) whose adjacent face lies on the fill's own surface (:func:`same_surface`):
    their normals and curvatures then agree along the whole edge wherever they agree at
    one point (one surface, each face's orientation fixed along a connected edge), so the
    angle and the curvature jump are measured at ON_SURFACE_POINTS points (the ends
    among them) and the gap, which the pcurve decides, at all n and the ends."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface

    from .ribbons import sample_edge
    fs = BRepAdaptor_Surface(face)
    size = loops_size(loops)
    out = []
    q = gp_Pnt()
    uv = gp_Pnt2d()
    for li, loop in enumerate(loops):
        for ei, le in enumerate(loop.edges):
            cont = continuity.get(le.index, "G1")
            Wn = None
            gaps_apart = samples is not None or le.index in on_surface
            if samples is not None:
                ts, X, N, Wn = samples[len(out)]
            else:
                c3 = BRepAdaptor_Curve(le.edge)
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                if le.index in on_surface:
                    ts = t0 + (t1 - t0) * np.linspace(0.0, 1.0, ON_SURFACE_POINTS)
                else:
                    ts = np.concatenate(([t0], t0 + (t1 - t0) * (np.arange(n) + 0.5) / n, [t1]))
                rib = sample_edge(le, ts, second=cont == "G2")    # the face's curvature from the same evaluations
                X, N, Wn = rib.X, rib.N, rib.W
            c2 = BRepAdaptor_Curve2d(le.edge, face)
            # the fill's points and first derivatives, and its second ones along G2 edges
            D = _surface_derivatives(fs, c2, np.asarray(ts, float), 2 if cont == "G2" else 1)
            S, Su, Sv = D[:, 0], D[:, 1], D[:, 2]
            gaps = np.linalg.norm(S - X, axis=1)
            GX = np.asarray(X, float)
            if gaps_apart:
                # and the gap alone at n points uniform in t (where BRepCheck looks)
                c3 = BRepAdaptor_Curve(le.edge)
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                p = gp_Pnt()
                more, PX = [], []
                for t in (t0 + (t1 - t0) * (np.arange(n) + 0.5) / n).tolist():
                    c3.D0(t, p)
                    c2.D0(t, uv)
                    fs.D0(*uv.Coord(), q)
                    more.append(p.Distance(q))
                    PX.append(p.Coord())
                gaps = np.concatenate((gaps, more))
                GX = np.vstack((GX, np.array(PX, float).reshape(-1, 3)))
            gap = float(gaps.max())
            # the angle where the face has a normal (not at a pole or apex of its surface)
            fin = np.isfinite(np.asarray(N, float)).all(1)
            has = (le.face is not None or le.normals is not None) and bool(fin.any())
            ang = float("nan")
            angs = np.zeros(0)
            if has:
                nf = np.cross(Su[fin], Sv[fin])
                # signed: a fold shows as ~180 degrees
                c = (nf * np.asarray(N, float)[fin]).sum(1) / np.maximum(np.linalg.norm(nf, axis=1), 1e-300)
                angs = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
                ang = float(angs.max())
            judged = _judge(le.index, GX, gaps, np.asarray(X, float)[fin], angs, cont, permits, tolerances)
            curv = over = float("nan")
            if cont == "G2":
                keep = np.ones(len(ts), bool)
                keep[[0, -1]] = False
                for p, rad in g1_zones or []:
                    keep &= np.linalg.norm(np.asarray(X) - p, axis=1) >= rad
                jumps = _curvature_jumps(D[keep], le, np.asarray(ts, float)[keep], size,
                                         None if Wn is None else np.asarray(Wn)[keep])
                allow = np.full(len(jumps), curvature_tol)
                Xk = np.asarray(X, float)[keep]
                for p, rad, rel in seam_zones or []:
                    allow[np.linalg.norm(Xk - p, axis=1) < rad] = max(curvature_tol, rel)
                got = np.isfinite(jumps)
                if not len(jumps):
                    curv = over = 0.0
                elif got.any():
                    curv, over = float(jumps[got].max()), float((jumps[got] / allow[got]).max())
            out.append(EdgeFigures(li, ei, gap, ang, cont, curv, (permitted or {}).get(le.index, 0.0), *judged,
                                   curvature_over=over))
    return out


#: Points (the ends among them, uniform in the edge's parameter) at which the angle and
#: the curvature jump are measured along an edge whose face lies on the fill's surface.
ON_SURFACE_POINTS = 9
#: Two analytic surfaces are one (:func:`same_surface`) where their axes' directions agree
#: within this (radians) and their centres, axes and radii within this times the smallest
#: of the hole's size and the radii: their normals then within about 3e-7 rad (2e-5
#: degrees, 1/500 of the default angle tolerance) of each other near the hole and their
#: curvatures within 3e-7 relative.  (A sphere fitted to a cut's intersection edges lies
#: 4e-10 of its radius off the face they were cut from.)
SAME_SURFACE_REL = 1e-7


def same_surface(face: TopoDS_Face, surface, size: float) -> bool:
    """True if the face lies on the analytic ``surface`` (a Geom_Plane,
    Geom_SphericalSurface, Geom_CylindricalSurface or Geom_ToroidalSurface, in model
    coordinates): the same kind, with the same position, axis and radii within
    SAME_SURFACE_REL (of the least of ``size``, the hole's, and the radii); orientation
    aside."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane, GeomAbs_Sphere, GeomAbs_Torus
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.gp import gp_Lin
    a, b = BRepAdaptor_Surface(face), GeomAdaptor_Surface(surface)
    kind = a.GetType()
    if kind != b.GetType() or kind not in (GeomAbs_Plane, GeomAbs_Sphere, GeomAbs_Cylinder, GeomAbs_Torus):
        return False

    def parallel(d1, d2) -> bool:
        return bool(d1.IsParallel(d2, SAME_SURFACE_REL))

    def close(d: float, *radii: float) -> bool:
        return d <= SAME_SURFACE_REL * min((size, *radii))

    if kind == GeomAbs_Plane:
        p, q = a.Plane(), b.Plane()
        return parallel(p.Axis().Direction(), q.Axis().Direction()) and close(p.Distance(q.Location()))
    if kind == GeomAbs_Sphere:
        p, q = a.Sphere(), b.Sphere()
        r = (p.Radius(), q.Radius())
        return close(p.Location().Distance(q.Location()), *r) and close(abs(r[0] - r[1]), *r)
    if kind == GeomAbs_Cylinder:
        p, q = a.Cylinder(), b.Cylinder()
        r = (p.Radius(), q.Radius())
        return (parallel(p.Axis().Direction(), q.Axis().Direction())
                and close(gp_Lin(p.Axis()).Distance(q.Location()), *r) and close(abs(r[0] - r[1]), *r))
    p, q = a.Torus(), b.Torus()
    r = (p.MajorRadius(), q.MajorRadius(), p.MinorRadius(), q.MinorRadius())
    return (parallel(p.Axis().Direction(), q.Axis().Direction()) and close(p.Location().Distance(q.Location()), *r)
            and close(abs(r[0] - r[1]), *r) and close(abs(r[2] - r[3]), *r))


def _judge(index: int, GX: np.ndarray, gaps: np.ndarray, AX: np.ndarray, angs: np.ndarray, cont: str,
           permits, tolerances: tuple[float, float] | None) -> tuple[float, float, float, float, str, float, float]:
    """(gap_allowed, angle_allowed, gap_over, angle_over, limit, angle_beyond, gap_beyond) of one edge (see
    EdgeFigures): the gaps (m,) at points GX (m, 3) and the angles (k,) at points AX
    (k, 3) against their allowances."""
    if tolerances is None:
        return float("nan"), float("nan"), 0.0, 0.0, "", float(angs.max()) if len(angs) else 0.0, 0.0
    tol, atol = tolerances
    if permits is None:
        ga, aa = np.full(len(gaps), tol), np.full(len(angs), atol)
        gw, aw = [""] * len(gaps), [""] * len(angs)
    else:
        ga, _, gw = permits.allowance(index, GX, tol, atol)
        _, aa, aw = permits.allowance(index, AX, tol, atol) if len(angs) else (None, np.zeros(0), [])
    i = int(np.argmax(gaps))
    gap_allowed, gap_over, why = float(ga[i]), float((gaps / ga).max()), gw[i]
    angle_allowed, angle_over, beyond = float("nan"), 0.0, 0.0
    if cont != "G0" and len(angs):
        j = int(np.argmax(angs))
        angle_allowed, angle_over = float(aa[j]), float((angs / aa).max())
        beyond = float((angs - aa).max()) + atol
        why = why or aw[j]
    return gap_allowed, angle_allowed, gap_over, angle_over, why, beyond, max(0.0, float((gaps - ga).max()))


def loops_size(loops: list[Loop]) -> float:
    """The diagonal of the bounding box of the loops' edges (1 when it is zero)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    box = Bnd_Box()
    for lp in loops:
        for le in lp.edges:
            static(BRepBndLib, "Add")(le.edge, box)
    if box.IsVoid():
        return 1.0
    lo, hi = box.CornerMin(), box.CornerMax()      # (Bnd_Box.Get has no binding in OCP 8)
    return float(lo.Distance(hi)) or 1.0


def _surface_derivatives(fs, c2, ts: np.ndarray, order: int) -> np.ndarray:
    """(#m, 3 or 6, 3) the surface ``fs`` through the pcurve ``c2`` at the edge parameters
    ts (#m,): S, S_u, S_v and with order 2 also S_uu, S_uv, S_vv."""
    q, du, dv, duu, dvv, duv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
    uv = gp_Pnt2d()
    rows = []
    for t in ts.tolist():
        c2.D0(t, uv)
        if order >= 2:
            fs.D2(*uv.Coord(), q, du, dv, duu, dvv, duv)
            rows += (q.Coord(), du.Coord(), dv.Coord(), duu.Coord(), duv.Coord(), dvv.Coord())
        else:
            fs.D1(*uv.Coord(), q, du, dv)
            rows += (q.Coord(), du.Coord(), dv.Coord())
    return np.array(rows, float).reshape(len(ts), 6 if order >= 2 else 3, 3)


def _curvature_jumps(D: np.ndarray, le, ts: np.ndarray, size: float, Wn: np.ndarray | None = None) -> np.ndarray:
    """(#m,) the relative curvature jumps (EdgeFigures.curvature) between the fill, its
    derivatives D (#m, 6, 3) (:func:`_surface_derivatives`) at the edge parameters ts
    (#m,), and the edge's face there (its second fundamental forms Wn (#m,3,3), or None:
    evaluated here); NaN where either has no curvature."""
    from .ribbons import shape_tensor, shape_tensors
    if Wn is None:
        Wn = shape_tensors(le, ts)
    # the fill's normal S_u x S_v and the face's outward normal agree (the fill is
    # oriented with its neighbours), so the two tensors are relative to the same normal
    Wf = shape_tensor(D[:, 1], D[:, 2], D[:, 3], D[:, 4], D[:, 5])
    ok = np.isfinite(Wn).all((1, 2)) & np.isfinite(Wf).all((1, 2))
    out = np.full(len(ts), np.nan)
    if ok.any():
        kn = np.abs(np.linalg.eigvalsh(Wn[ok])).max(1)
        out[ok] = np.abs(np.linalg.eigvalsh(Wf[ok] - Wn[ok])).max(1) / (kn + 1.0 / size)
    return out


def settle_tolerances(loops: list[Loop], figures: list[EdgeFigures]) -> None:
    """Raise each edge's (and its vertices') tolerance to cover the measured gap."""
    b = BRep_Builder()
    tol_of = static(BRep_Tool, "Tolerance")
    k = 0
    for loop in loops:
        for le in loop.edges:
            g = figures[k].gap
            k += 1
            need = 2.0 * g
            if need > tol_of(le.edge):
                b.UpdateEdge(le.edge, need)
            for v in shapes(le.edge, TopAbs_VERTEX):
                if need > tol_of(v):
                    b.UpdateVertex(v, need)


def _close(faces: list, checked: list) -> tuple[object, bool, bool]:
    """(shape, closed, valid) of one connected set of faces: a solid if their shell closes."""
    from OCP.BRepLib import BRepLib
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    b = BRep_Builder()
    shell = TopoDS_Shell()
    b.MakeShell(shell)
    for f in faces:
        b.Add(shell, f)
    fb = ShapeAnalysis_FreeBounds(shell)
    closed = not any(not w.IsNull() and shapes(w, TopAbs_EDGE)
                     for w in (fb.GetClosedWires(), fb.GetOpenWires()))
    shell.Closed(closed)
    if not closed:
        return shell, False, valid_shape(shell, checked)
    solid = TopoDS_Solid()
    b.MakeSolid(solid)
    b.Add(solid, shell)
    static(BRepLib, "OrientClosedSolid")(solid)
    return solid, True, valid_shape(solid, checked)


def valid_shape(shape, checked: list | tuple = ()) -> bool:
    """BRepCheck's verdict on a shape, its faces checked in parallel (OCCT's own
    threads: a 250-face part in 0.07 s instead of 0.10-0.15 s on two cores; the same
    verdict).

    checked: faces of the shape BRepCheck already found valid on their own, with
        nothing changed since (an analytic fill, checked before it was kept): the
        shape's topology is then checked whole (wires, shells, their closure and
        orientation) and the geometry of its other faces only (each face's check
        covers its wires', edges' and vertices' geometry, in that face; the same
        verdict, without checking the fill's pcurves twice: half the check of a
        one-edge fill on a sphere)."""
    if not checked:
        return bool(BRepCheck_Analyzer(shape, True, True).IsValid())
    if not BRepCheck_Analyzer(shape, False, True).IsValid():
        return False
    from OCP.TopoDS import TopoDS_Compound
    b = BRep_Builder()
    rest = TopoDS_Compound()
    b.MakeCompound(rest)
    n = 0
    for f in shapes(shape, TopAbs_FACE):
        if not any(f.IsSame(c) for c in checked):
            b.Add(rest, f)
            n += 1
    return n == 0 or bool(BRepCheck_Analyzer(rest, True, True).IsValid())


def assemble(context, fills: list[TopoDS_Face], checked: list | tuple = ()):
    """One shell of the context's faces and the fills; a solid if it closes.  Faces that
    fall into several connected pieces (separate parts) make one solid (or shell) per
    piece, in a compound: one shell of disconnected pieces is not a valid solid.

    checked: fills BRepCheck already found valid on their own (:func:`valid_shape`).

    Returns:
        (shape, closed, valid): the solid (or shell, or compound of them), whether every
        piece is closed, and BRepCheck's verdict on every piece.
    """
    from OCP.TopoDS import TopoDS_Compound

    from .loops import face_pieces
    faces = shapes(context, TopAbs_FACE) + list(fills)
    b = BRep_Builder()
    both = TopoDS_Compound()
    b.MakeCompound(both)
    for f in faces:
        b.Add(both, f)
    piece_of, fmap = face_pieces(both)
    groups: dict[int, list] = {}
    for f in faces:
        groups.setdefault(piece_of[fmap.FindIndex(f)], []).append(f)
    if len(groups) == 1:
        return _close(faces, list(checked))
    parts = [_close(g, list(checked)) for g in groups.values()]
    out = TopoDS_Compound()
    b.MakeCompound(out)
    for shape, _, _ in parts:
        b.Add(out, shape)
    return out, all(c for _, c, _ in parts), all(v for _, _, v in parts)
