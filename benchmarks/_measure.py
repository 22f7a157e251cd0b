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
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    cast = {TopAbs_EDGE: "Edge", TopAbs_FACE: "Face", TopAbs_SHELL: "Shell",
            TopAbs_SOLID: "Solid", TopAbs_WIRE: "Wire", TopAbs_VERTEX: "Vertex"}[kind]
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
    try:
        from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape as DataMap
    except ImportError:  # OCP 8 moved the NCollection instances to OCP.collections
        from OCP import collections
        DataMap = collections.IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher
    amap = DataMap()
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
        u, v = self.wrapped(u, v)
        state = BRepClass_FaceClassifier(self.face, gp_Pnt2d(u, v), tol).State()
        return d, u, v, state != TopAbs_OUT

    def wrapped(self, u: float, v: float) -> tuple[float, float]:
        """(u, v) moved by whole periods of a periodic surface into the face's UV box where
        that brings it there: a face round a cylinder's or torus' axis spans a whole period,
        and a point found just beyond its seam (u = -0.001) is the same surface point as
        the one just inside (2 pi - 0.001), which the classifier would call OUT."""
        import math
        u0, u1, v0, v1 = self.box
        su = self.surface
        for per, lo, hi, get in ((su.IsUPeriodic(), u0, u1, "U"), (su.IsVPeriodic(), v0, v1, "V")):
            if not per:
                continue
            T = su.UPeriod() if get == "U" else su.VPeriod()
            x = u if get == "U" else v
            if x < lo or x > hi:
                y = lo + math.fmod(x - lo, T) + (T if x < lo else 0.0)
                if lo - 1e-12 <= y <= hi + 1e-12:
                    u, v = (y, v) if get == "U" else (u, y)
        return u, v


class _RobustFillFace(_FillFace):
    """A fill face whose projection does not trust one search: Extrema's nearest point
    (GeomAPI_ProjectPointOnSurf) is a local search that can miss the nearest point on
    a large or wavy B-spline surface (seen on real holes: 0.1 reported where the surface
    passes within 5e-4).  Every candidate below is a point of the surface, so each
    distance bounds the true one from above:

    Newton's method on the squared distance (second derivatives of the surface, steps
    kept in the UV box +2%) from each of the 8 nearest points of a 41 x 41 lattice over
    the face's UV box (+2%), and Extrema's point; of the points reached, the nearest
    inside the trimmed face is taken (parameters beyond a periodic surface's seam
    moved by its period into the face's box first).  Where the surface comes nearer
    outside the trimmed face (it may fold beyond the face's boundary, or Newton may stop
    in a local minimum there), the nearest point of the trimmed surface may be on its
    boundary: the surface along the face's pcurves (400 points per edge: the surface's
    own boundary, not the edges' 3D curves) is searched too, and taken when nearer.
    """

    N, SEEDS = 41, 8

    def __init__(self, face):
        super().__init__(face)
        import numpy as np
        u0, u1, v0, v1 = self.box
        du, dv = 0.02 * (u1 - u0), 0.02 * (v1 - v0)
        self.lo, self.hi = (u0 - du, v0 - dv), (u1 + du, v1 + dv)
        us = np.linspace(u0 - du, u1 + du, self.N)
        vs = np.linspace(v0 - dv, v1 + dv, self.N)
        self.uv = np.array([(u, v) for u in us for v in vs])
        pts = []
        for u, v in self.uv:
            q = self.surface.Value(float(u), float(v))
            pts.append((q.X(), q.Y(), q.Z()))
        self.xyz = np.array(pts)

    def newton(self, p, u, v):
        """(distance, u, v) of the surface point Newton's method reaches from (u, v)."""
        from OCP.gp import gp_Pnt, gp_Vec
        P, Su, Sv, Suu, Svv, Suv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
        for _ in range(40):
            self.surface.D2(u, v, P, Su, Sv, Suu, Svv, Suv)
            r = gp_Vec(p, P)
            gu, gv = r.Dot(Su), r.Dot(Sv)
            a, b, c = Su.Dot(Su) + r.Dot(Suu), Su.Dot(Sv) + r.Dot(Suv), Sv.Dot(Sv) + r.Dot(Svv)
            det = a * c - b * b
            if a <= 0 or det <= 1e-300 * (abs(a) + abs(c) + 1):   # not convex here: Gauss-Newton
                a, b, c = Su.Dot(Su), Su.Dot(Sv), Sv.Dot(Sv)
                det = a * c - b * b
                if det <= 0:
                    break
            su, sv = -(c * gu - b * gv) / det, -(a * gv - b * gu) / det
            nu = min(max(u + su, self.lo[0]), self.hi[0])
            nv = min(max(v + sv, self.lo[1]), self.hi[1])
            if abs(nu - u) <= 1e-15 * (1 + abs(u)) and abs(nv - v) <= 1e-15 * (1 + abs(v)):
                break
            u, v = nu, nv
        return p.Distance(self.surface.Value(u, v)), u, v

    def project(self, p):
        import numpy as np
        from OCP.BRepClass import BRepClass_FaceClassifier
        from OCP.gp import gp_Pnt2d
        from OCP.TopAbs import TopAbs_OUT
        cands = []
        d2 = np.sum((self.xyz - (p.X(), p.Y(), p.Z())) ** 2, axis=1)
        for k in np.argsort(d2)[:self.SEEDS]:
            cands.append(self.newton(p, float(self.uv[k, 0]), float(self.uv[k, 1])))
        cands.append(super().project(p)[:3])      # and Extrema's (Newton stalls on a torus' top circle)
        u0, u1, v0, v1 = self.box
        tol = 1e-4 * max(u1 - u0, v1 - v0, 1e-9)
        best = None
        for d, u, v in sorted(cands):
            u, v = self.wrapped(u, v)
            inside = BRepClass_FaceClassifier(self.face, gp_Pnt2d(u, v), tol).State() != TopAbs_OUT
            if best is None or (inside and not best[3]):
                best = (d, u, v, inside)
            if inside:
                break
        rim_uv, rim_xyz = self.rim()
        if len(rim_xyz):
            d2 = np.sum((rim_xyz - (p.X(), p.Y(), p.Z())) ** 2, axis=1).reshape(-1, self.RIM)
            for e, k in enumerate(np.argmin(d2, axis=1)):     # about each edge's nearest sample
                d, u, v = self.along_rim(p, e * self.RIM + int(k))
                if not best[3] or d < best[0]:
                    best = (d, u, v, True)
        return best

    #: Points per edge of the rim (the surface along the face's pcurves), and the rounds
    #: of a finer search about the nearest one (each over its two neighbouring intervals).
    RIM, RIM_ROUNDS = 400, 3

    def along_rim(self, p, k: int) -> tuple[float, float, float]:
        """(distance, u, v) of the point of one edge's rim nearest to p, searched about rim
        sample k (of that edge) in RIM_ROUNDS rounds of 21 points over the two intervals
        beside the best so far: near a corner the nearest rim sample can be the other
        edge's, and the surface can turn within one interval of the rim (a point of the
        bottle's shoulder fillet 4e-2 from every rim sample lay 7e-3 from the rim)."""
        import numpy as np
        c2, t0, t1 = self._rim_edges[k // self.RIM]
        j = k % self.RIM
        step = (t1 - t0) / (self.RIM - 1)
        t = t0 + step * j
        best = None
        for _ in range(self.RIM_ROUNDS):
            for x in np.linspace(max(t0, t - step), min(t1, t + step), 21):
                q = c2.Value(float(x))
                d = p.Distance(self.surface.Value(q.X(), q.Y()))
                if best is None or d < best[0]:
                    best = (d, q.X(), q.Y(), float(x))
            t, step = best[3], step / 10.0
        assert best is not None
        return best[0], best[1], best[2]

    def rim(self):
        """(uv, xyz) of the surface along the face's pcurves, RIM points per edge."""
        if getattr(self, "_rim", None) is None:
            import numpy as np
            from OCP.BRepAdaptor import BRepAdaptor_Curve2d
            from OCP.TopAbs import TopAbs_EDGE
            uvs, xyz, self._rim_edges = [], [], []
            for e in sub_shapes(self.face, TopAbs_EDGE):
                if _degenerated(e):
                    continue
                c2 = BRepAdaptor_Curve2d(e, self.face)
                t0, t1 = c2.FirstParameter(), c2.LastParameter()
                self._rim_edges.append((c2, t0, t1))
                for k in range(self.RIM):
                    q = c2.Value(t0 + (t1 - t0) * k / (self.RIM - 1))
                    x = self.surface.Value(q.X(), q.Y())
                    uvs.append((q.X(), q.Y()))
                    xyz.append((x.X(), x.Y(), x.Z()))
            self._rim = (np.array(uvs), np.array(xyz))
        return self._rim


#: OCCT's filler as a power user would tune it (finer than cap()'s defaults): the
#: arguments of BRepOffsetAPI_MakeFilling, degree 3, 30 points on curves, 6 iterations, ...
OCCT_TUNED = (3, 30, 6, False, 1e-5, 1e-5, 1e-3, 0.1, 10, 30)


class NotApplicable(Exception):
    """The method cannot take this hole (OCCT's filler: several loops)."""


def occt_filling(shell, holes, params=(), order=None) -> list:
    """OCCT's BRepOffsetAPI_MakeFilling face of every hole (each one loop of ``shell``'s
    edges, ``order`` to their faces, GeomAbs_G1 by default), with ``params`` its settings.

    Raises:
        NotApplicable: a hole of several loops; RuntimeError: the filler did not finish."""
    from OCP import GeomAbs
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeFilling
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS
    if any(len(h) > 1 for h in holes):
        raise NotApplicable("MakeFilling takes one boundary loop; this hole has several")
    order = GeomAbs.GeomAbs_G1 if order is None else order
    amap = edge_faces(shell)
    faces = []
    for hole in holes:
        b = BRepOffsetAPI_MakeFilling(*params)
        for e in sub_shapes(hole[0], TopAbs_EDGE):
            if not _degenerated(e):
                b.Add(e, adjacent_face(amap, e), order, True)
        b.Build()
        if not b.IsDone():
            raise RuntimeError("BRepOffsetAPI_MakeFilling: not done")
        faces.append(static(TopoDS, "Face")(b.Shape()))
    return faces


def nearest_fill(ffs, p):
    """(index, distance, u, v, inside) of the fill face (of ``ffs``) nearest to point ``p``,
    projections inside a trimmed face preferred."""
    best = None
    for i, ff in enumerate(ffs):
        d, u, v, inside = ff.project(p)
        key = (not inside, d)
        if best is None or key < best[0]:
            best = (key, i, d, u, v, inside)
    return best[1:]


def boundary_figures(fill_faces, shell, holes, n=50) -> dict:
    """Gap and normal angle along every hole edge, measured against the fill faces.

    At n points per edge (uniform in the edge's parameter, ends excluded) and END_POINTS
    more near each end (:func:`edge_fractions`): the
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
                for frac in edge_fractions(n, ends=False):
                    t = t0 + (t1 - t0) * frac
                    p = c3.Value(t)
                    i, d, u, v, inside = nearest_fill(ffs, p)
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


def _degenerated(edge) -> bool:
    from OCP.BRep import BRep_Tool
    return bool(static(BRep_Tool, "Degenerated")(edge))


#: Besides the uniform points along an edge, this many more near each of its ends, spaced
#: geometrically from 1e-4 of the edge's parameter range to the first uniform point: where
#: two edges' data meet a fill bends most between its own samples, and a miss there can
#: be narrower than the uniform spacing (the mouse's top: 2.4e-6 at 0.09% of an edge's
#: length from its end, 7e-7 at 200 uniform points).
END_POINTS = 8


def edge_fractions(n: int, ends: bool) -> list[float]:
    """Fractions of an edge's parameter range to measure at: n uniform ones (with the
    ends when ``ends``, else at the middles of n equal parts) and END_POINTS near each
    end, increasing."""
    import numpy as np
    uni = [k / (n - 1) for k in range(n)] if ends else [(k + 0.5) / n for k in range(n)]
    first = uni[1] if ends else uni[0]
    near = np.geomspace(1e-4, first, END_POINTS + 1)[:-1] if END_POINTS and first > 1e-4 else np.zeros(0)
    return sorted(set(uni) | {float(x) for x in near} | {float(1.0 - x) for x in near})


def edge_figures(fill_faces, shell, holes, n=50, body=None, permits=None) -> list[dict]:
    """Per hole edge: gap and normal angle against the fill faces, as
    :func:`boundary_figures` measures them (n points per edge, ends excluded, and
    END_POINTS more near each end, :func:`edge_fractions`; each fill
    face's orientation chosen once by the median normal dot product over its points),
    with the edge's own tolerance and, given the intact ``body``, the intact model's own
    angle across the edge (between the removed face and the kept one, at the same points).

    Degenerated edges (a pole's edge) are skipped.  Given ``permits`` (a
    :class:`DataPermits`), every point is also judged against what the data permit there.

    Returns:
        one dict per edge: hole, loop, edge, gap, angle_deg, tolerance, input_angle_deg
        (NaN without ``body``), outside (points whose nearest fill point lies outside every
        trimmed fill face), points; with ``permits`` also within_data (every point's gap
        and angle within max(bar, what the data permit)) and beyond_deg, beyond_gap (the
        largest excess of angle and gap over that).
    """
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS
    ffs = [_RobustFillFace(topods(f)) for f in fill_faces]
    amap = edge_faces(shell)
    bmap = edge_faces(body) if body is not None else None
    rows, dots = [], []   # dots: per point (row index, fill face index, dot)
    for hi, hole in enumerate(holes):
        for li, wire in enumerate(hole):
            for ei, edge in enumerate(sub_shapes(wire, TopAbs_EDGE)):
                if _degenerated(edge):
                    continue
                adj = adjacent_face(amap, edge)
                removed = None
                if bmap is not None and bmap.Contains(edge):
                    others = [static(TopoDS, "Face")(f) for f in bmap.FindFromKey(edge) if not f.IsSame(adj)]
                    removed = others[0] if others else None
                c3 = BRepAdaptor_Curve(edge)
                c2 = BRepAdaptor_Curve2d(edge, adj)
                c2r = BRepAdaptor_Curve2d(edge, removed) if removed is not None else None
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                row = dict(hole=hi, loop=li, edge=ei, gap=0.0, angle_deg=float("nan"),
                           tolerance=static(BRep_Tool, "Tolerance")(edge), input_angle_deg=float("nan"),
                           outside=0, points=0)
                r = len(rows)
                rows.append(row)
                if permits is not None:
                    row.update(within_data=True, beyond_deg=0.0, beyond_gap=0.0)
                for frac in edge_fractions(n, ends=False):
                    t = t0 + (t1 - t0) * frac
                    p = c3.Value(t)
                    row["points"] += 1
                    i, d, u, v, inside = nearest_fill(ffs, p)
                    row["gap"] = max(row["gap"], d)
                    if permits is not None:
                        ga, aa = permits.allow(p.Coord())
                        row["beyond_gap"] = max(row["beyond_gap"], d - ga)
                        row["within_data"] &= d <= ga
                    row["outside"] += not inside
                    uv = c2.Value(t)
                    na = _normal(adj, uv.X(), uv.Y())
                    nf = _normal(ffs[i].face, u, v)
                    if na is not None and nf is not None:
                        dots.append((r, i, na.Dot(nf), permits.allow(p.Coord())[1] if permits is not None else 0.0))
                    if c2r is not None:
                        uvr = c2r.Value(t)
                        nr = _normal(removed, uvr.X(), uvr.Y())
                        if na is not None and nr is not None:
                            a = math.degrees(na.Angle(nr))
                            ia = row["input_angle_deg"]
                            row["input_angle_deg"] = a if math.isnan(ia) else max(ia, a)
    sign = {}
    for i in range(len(ffs)):
        ds = [c for _, j, c, _ in dots if j == i]
        sign[i] = 1.0 if not ds or statistics.median(ds) >= 0 else -1.0
    for r, i, c, aa in dots:
        a = math.degrees(math.acos(max(-1.0, min(1.0, sign[i] * c))))
        rows[r]["angle_deg"] = a if math.isnan(rows[r]["angle_deg"]) else max(rows[r]["angle_deg"], a)
        if permits is not None:
            rows[r]["beyond_deg"] = max(rows[r]["beyond_deg"], a - aa)
            rows[r]["within_data"] &= a <= aa
    return rows


class DataPermits:
    """What the data of a cut shell's holes permit, measured from the shell alone (the
    project's own measure, ``cq_biharmonic.occt.permits``, is not used): per hole edge
    its offset (the largest distance, at n points, between its 3D curve and its face's
    surface at its pcurve), and per corner (consecutive edges of a hole wire, in the
    wire's order) the distance between the two edges' curves at their shared vertex and
    the angle between the two faces' normals there.

    At a corner whose faces meet at an angle, where the loop turns (by more than 5
    degrees), a tangent-continuous fill has one normal: both edges' tangents lie in its
    tangent plane, so it is their cross product, and on each edge of the corner the fill
    must turn from that edge's face by the angle between the two; where the loop runs
    on, the fill may lie anywhere between the two faces, up to their angle from either.

    Per sample of each edge also its tilt: the angle between the edge curve's tangent and
    the face's tangent plane at the pcurve's point.  A fill containing the curve has that
    tangent in its tangent plane, so where the curve leaves the face's tangent plane a
    tangent-continuous fill turns from the face by at least the tilt.

    An edge whose face lies more than ``crease`` degrees (45) off that one tangent plane
    at one of its corners where the loop turns by more than as much is a crease of the
    data: no tangent-continuous fill exists at
    that corner, and one tangent to the face beyond it would have to curl over within the
    corner's reach to meet the face (a platform's top between its vertical sides, a
    blend's end against the face it ran into at a right angle: the part had a sharp edge
    there).  Along such an edge the fill may meet the face at up to the corner's angle on
    that edge's side, all along it (a fill restoring the sharp edge), not more.  So also
    where a hole's edges lie on one plane (within ``plane_gap``) that one of its edges'
    faces is tangent to all along (within the angle bar): an edge whose face leaves that
    plane by more than ``plane_crease`` degrees (10) all along is a crease, and the fill
    may meet its face at up to its largest angle to the plane (a nut's face between its
    flats and its chamfer, whose edges run on into each other at the corners).

    :meth:`allow` gives the gap and angle a fill may have at a point of a hole edge:
    max(gap bar, the edge's offset) and the angle bar plus the nearest sample's tilt,
    raised within ``reach`` times the shorter of a corner's two edges of it (a ball about
    the corner, on those two edges) to the corner's gap and to the bar plus the corner's
    angle on that edge's side, and along a crease to the bar plus its corners' largest
    angle on its side."""

    def __init__(self, shell, holes, gap_bar: float, angle_bar: float, reach: float = 0.2, n: int = 50,
                 crease: float = 45.0, plane_crease: float = 10.0, plane_gap: float = 5e-7):
        from OCP.BRep import BRep_Tool
        from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
        from OCP.GCPnts import GCPnts_AbscissaPoint
        from OCP.gp import gp_Vec
        from OCP.TopAbs import TopAbs_VERTEX
        from OCP.TopoDS import TopoDS
        self.gap_bar, self.angle_bar = gap_bar, angle_bar
        amap = edge_faces(shell)
        self.samples: list = []
        self.offsets: list = []
        self.tilts: list = []
        self.corners: list = []
        turns: list[float] = []            # the loop's turn at each corner (degrees)
        normals: list = []                 # per edge its face's normals at the samples (None: none)
        hole_of: list[int] = []            # per edge its hole
        for hi, hole in enumerate(holes):
            for wire in hole:
                edges = wire_edges(wire)
                lengths, first = [], len(self.samples)
                for e in edges:
                    fa = adjacent_face(amap, e)
                    c3, c2, sf = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, fa), BRepAdaptor_Surface(fa)
                    t0, t1 = c3.FirstParameter(), c3.LastParameter()
                    pts, off, tilts, ns = [], 0.0, [], []
                    for k in range(n + 1):
                        t = t0 + (t1 - t0) * k / n
                        p, uv = c3.Value(t), c2.Value(t)
                        off = max(off, p.Distance(sf.Value(uv.X(), uv.Y())))
                        pts.append(p.Coord())
                        nf = _normal(fa, uv.X(), uv.Y())
                        ns.append(None if nf is None else nf.Coord())
                        tilts.append(0.0 if nf is None
                                     else abs(90.0 - math.degrees(_tangent(e, t).Angle(gp_Vec(nf.XYZ())))))
                    self.samples.append(pts)
                    self.offsets.append(off)
                    normals.append(ns)
                    hole_of.append(hi)
                    self.tilts.append(tilts)
                    lengths.append(static(GCPnts_AbscissaPoint, "Length")(c3))
                for ia in range(len(edges)):
                    ib = (ia + 1) % len(edges)
                    if ib == ia:
                        continue
                    a, b = edges[ia], edges[ib]
                    fa, fb = adjacent_face(amap, a), adjacent_face(amap, b)
                    shared = [v for v in sub_shapes(a, TopAbs_VERTEX)
                              if any(v.IsSame(w) for w in sub_shapes(b, TopAbs_VERTEX))]
                    for v in shared[:1] if len(edges) > 2 else shared[:2]:
                        v = static(TopoDS, "Vertex")(v)
                        ta = static(BRep_Tool, "Parameter")(v, a)
                        tb = static(BRep_Tool, "Parameter")(v, b)
                        pa, pb = BRepAdaptor_Curve(a).Value(ta), BRepAdaptor_Curve(b).Value(tb)
                        ua = BRepAdaptor_Curve2d(a, fa).Value(ta)
                        ub = BRepAdaptor_Curve2d(b, fb).Value(tb)
                        na, nb = _normal(fa, ua.X(), ua.Y()), _normal(fb, ub.X(), ub.Y())
                        ang, sides = 0.0, (0.0, 0.0)
                        turns.append(math.degrees(_tangent(a, ta).Angle(_tangent(b, tb))))
                        if na is not None and nb is not None:
                            ang = math.degrees(na.Angle(nb))
                            nc = _corner_normal(_tangent(a, ta), _tangent(b, tb), na, nb)
                            sides = (ang, ang) if nc is None else (math.degrees(na.Angle(nc)),
                                                                   math.degrees(nb.Angle(nc)))
                        mid = tuple(0.5 * (x + y) for x, y in zip(pa.Coord(), pb.Coord()))
                        self.corners.append((mid, pa.Distance(pb), ang, reach * min(lengths[ia], lengths[ib]),
                                             (first + ia, first + ib), sides))
        #: per crease edge (index into samples) the largest angle on its side at its corners
        self.creases: dict[int, float] = {}
        for (_, _, _, _, pair, sides), turn in zip(self.corners, turns):
            for edge, side in zip(pair, sides):
                if side > crease and turn > crease:
                    self.creases[edge] = max(self.creases.get(edge, 0.0), side)
        # a hole on a plane that one of its faces is tangent to all along: the edges whose
        # faces leave that plane by more than plane_crease all along are creases too
        import numpy as np
        for hi in range(len(holes)):
            mine = [k for k, h in enumerate(hole_of) if h == hi]
            X = np.array([p for k in mine for p in self.samples[k]], float)
            c0 = X.mean(0)
            nrm = np.linalg.svd(X - c0, full_matrices=False)[2][-1]
            if np.abs((X - c0) @ nrm).max() > plane_gap:
                continue
            off = {}
            for k in mine:
                if all(v is not None for v in normals[k]):
                    off[k] = np.degrees(np.arccos(np.clip(np.abs(np.array(normals[k]) @ nrm), 0.0, 1.0)))
            if any(a.max() <= angle_bar for a in off.values()):
                for k, a in off.items():
                    if a.min() > plane_crease:
                        self.creases[k] = max(self.creases.get(k, 0.0), float(a.max()))

    def allow(self, p) -> tuple[float, float]:
        """(gap, angle in degrees) a fill may have at point p (3,) of a hole edge, the edge
        the one whose samples come nearest (at a vertex, where two do, the larger
        allowance; see the class)."""
        near = [min(range(len(pts)), key=lambda k: math.dist(p, pts[k])) for pts in self.samples]
        dist = [math.dist(p, pts[k]) for pts, k in zip(self.samples, near)]
        best = min(dist)
        ga, aa = 0.0, 0.0
        for edge in (k for k, d in enumerate(dist) if d <= best * (1 + 1e-6) + 1e-12):
            g0, a0 = max(self.gap_bar, self.offsets[edge]), self.angle_bar + self.tilts[edge][near[edge]]
            a0 = max(a0, self.angle_bar + self.creases.get(edge, 0.0))
            for c, g, _, r, pair, sides in self.corners:
                if edge in pair and math.dist(p, c) <= r:
                    side = sides[0] if edge == pair[0] else sides[1]
                    g0, a0 = max(g0, g), max(a0, self.angle_bar + side)
            ga, aa = max(ga, g0), max(aa, a0)
        return ga, aa


def _tangent(edge, t):
    """The unit tangent (gp_Dir) of an edge's curve at t, along the edge's orientation."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.TopAbs import TopAbs_REVERSED
    p, v = gp_Pnt(), gp_Vec()
    BRepAdaptor_Curve(edge).D1(t, p, v)
    if edge.Orientation() == TopAbs_REVERSED:
        v.Reverse()
    return v.Normalized()


def _corner_normal(ta, tb, na, nb):
    """The one normal (gp_Dir) a tangent-continuous fill can have at a corner (see
    DataPermits), from the loop's tangents ta (arriving) and tb (leaving) and the faces'
    normals na, nb there (gp_Dir); None where the loop runs on (turns by 5 degrees or
    less): the fill may then lie anywhere between the faces."""
    from OCP.gp import gp_Dir, gp_Vec
    ta, tb = gp_Vec(ta.X(), ta.Y(), ta.Z()), gp_Vec(tb.X(), tb.Y(), tb.Z())
    m = gp_Vec(na.X() + nb.X(), na.Y() + nb.Y(), na.Z() + nb.Z())
    c = ta.Crossed(tb)
    if c.Magnitude() <= math.sin(math.radians(5.0)):
        return None
    c.Normalize()
    return gp_Dir(c if c.Dot(m) >= 0 else c.Reversed())


def wire_edges(wire) -> list:
    """The wire's edges but degenerated ones, in the wire's order and orientation
    (BRepTools_WireExplorer; explorer order where it finds none)."""
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS
    edges = []
    ex = BRepTools_WireExplorer(topods(wire))
    while ex.More():
        if not _degenerated(ex.Current()):
            edges.append(static(TopoDS, "Edge")(ex.Current()))
        ex.Next()
    return edges or [e for e in sub_shapes(wire, TopAbs_EDGE) if not _degenerated(e)]


def own_edge_gap(fill_faces, m=21, points: list | None = None) -> float:
    """Largest distance, over every edge of every fill face at m parameters (ends
    included, and END_POINTS more near each end: :func:`edge_fractions`), between the
    edge's 3D curve and the fill's surface at the edge's pcurve
    on that face: what sewing, meshing and BRepCheck rely on.  Degenerated edges are
    skipped.  Given a list ``points``, (point (3,), distance) pairs are appended to it."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_EDGE
    worst = 0.0
    for f in fill_faces:
        face = topods(f)
        surf = BRepAdaptor_Surface(face)
        for e in sub_shapes(face, TopAbs_EDGE):
            if _degenerated(e):
                continue
            c3, c2 = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, face)
            t0, t1 = c3.FirstParameter(), c3.LastParameter()
            for frac in edge_fractions(m, ends=True):
                t = t0 + (t1 - t0) * frac
                uv = c2.Value(t)
                p = c3.Value(t)
                d = p.Distance(surf.Value(uv.X(), uv.Y()))
                worst = max(worst, d)
                if points is not None:
                    points.append((p.Coord(), d))
    return worst


def corner_kink(shell, holes) -> float:
    """The largest angle (degrees) between the faces around a hole at its corners: at
    every vertex where two consecutive hole edges border different faces, the angle
    between those faces' oriented normals there.  Where it is not small, no surface can
    be tangent to both faces at the corner (a G1 fill must miss the angle near it)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopoDS import TopoDS
    amap = edge_faces(shell)
    worst = 0.0
    for hole in holes:
        for wire in hole:
            edges = wire_edges(wire)
            for a, b in zip(edges, edges[1:] + edges[:1]):
                fa, fb = adjacent_face(amap, a), adjacent_face(amap, b)
                if fa.IsSame(fb):
                    continue
                shared = [v for v in sub_shapes(a, TopAbs_VERTEX)
                          if any(v.IsSame(w) for w in sub_shapes(b, TopAbs_VERTEX))]
                for v in shared[:2]:
                    v = static(TopoDS, "Vertex")(v)
                    ta = static(BRep_Tool, "Parameter")(v, a)
                    tb = static(BRep_Tool, "Parameter")(v, b)
                    ua = BRepAdaptor_Curve2d(a, fa).Value(ta)
                    ub = BRepAdaptor_Curve2d(b, fb).Value(tb)
                    na, nb = _normal(fa, ua.X(), ua.Y()), _normal(fb, ub.X(), ub.Y())
                    if na is not None and nb is not None:
                        worst = max(worst, math.degrees(na.Angle(nb)))
    return worst


def deviation(fill_faces, removed, grid=15) -> float:
    """Largest distance from points of the fill (a grid x grid lattice over each fill face's
    UV box, points inside the trimmed face) to the removed faces (BRepExtrema)."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepClass import BRepClass_FaceClassifier
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.BRepTools import BRepTools
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_IN
    from OCP.TopoDS import TopoDS_Compound
    comp, b = TopoDS_Compound(), BRep_Builder()
    b.MakeCompound(comp)
    for f in removed:
        b.Add(comp, topods(f))
    worst = 0.0
    for f in fill_faces:
        face = topods(f)
        surf = static(BRep_Tool, "Surface")(face)
        u0, u1, v0, v1 = static(BRepTools, "UVBounds")(face)
        for i in range(grid):
            for j in range(grid):
                u = u0 + (u1 - u0) * (i + 0.5) / grid
                v = v0 + (v1 - v0) * (j + 0.5) / grid
                if BRepClass_FaceClassifier(face, gp_Pnt2d(u, v), 1e-9).State() != TopAbs_IN:
                    continue
                dist = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(surf.Value(u, v)).Vertex(), comp)
                if dist.IsDone():
                    worst = max(worst, dist.Value())
    return worst


def sew_fill(shell, fill_faces, tol=1e-4):
    """:func:`sew`, also returning the fill faces as they are in the result (the sewn
    faces; the unsewn ones where sewing did not take them)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL
    from OCP.TopoDS import TopoDS
    faces = sub_shapes(shell, TopAbs_FACE) + [topods(f) for f in fill_faces]
    sewer = BRepBuilderAPI_Sewing(tol)
    for f in faces:
        sewer.Add(f)
    sewer.Perform()
    sewn = sewer.SewedShape()
    fills = []
    for f in fill_faces:
        f = topods(f)
        fills.append(static(TopoDS, "Face")(sewer.Modified(f)) if sewer.IsModified(f) else f)
    shells = sub_shapes(sewn, TopAbs_SHELL)
    if len(shells) != 1 or len(sub_shapes(shells[0], TopAbs_FACE)) != len(faces):
        return sewn, fills
    fb = ShapeAnalysis_FreeBounds(shells[0])
    if any(not w.IsNull() and sub_shapes(w, TopAbs_EDGE) for w in (fb.GetClosedWires(), fb.GetOpenWires())):
        return shells[0], fills   # an open shell (the model was open): no solid
    fix = ShapeFix_Solid(BRepBuilderAPI_MakeSolid(shells[0]).Solid())
    fix.Perform()
    return fix.Solid(), fills


def faces_in(result, faces) -> list:
    """Each of ``faces`` as it is in ``result``: the result's face of the same TShape, or
    else the result's face nearest to it by area centre (sewing may rebuild faces)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE
    rfaces = sub_shapes(topods(result), TopAbs_FACE)

    def centre(f):
        g = GProp_GProps()
        static(BRepGProp, "SurfaceProperties")(f, g)
        c = g.CentreOfMass()
        return (c.X(), c.Y(), c.Z()), g.Mass()
    out = []
    for f in faces:
        f = topods(f)
        same = [r for r in rfaces if r.IsSame(f)]
        if same:
            out.append(same[0])
            continue
        c, a = centre(f)
        best = min(rfaces, key=lambda r: (math.dist(centre(r)[0], c), abs(centre(r)[1] - a)))
        out.append(best)
    return out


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


def surface_sizes(fill_faces) -> list[tuple]:
    """(u degree, v degree, #u poles, #v poles) of each fill face's B-spline surface
    (converted with GeomConvert when the surface is of another kind), or (kind,) for a
    plane, sphere, cylinder or torus (an analytic face has no poles of its own)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import (
        Geom_BSplineSurface,
        Geom_CylindricalSurface,
        Geom_Plane,
        Geom_SphericalSurface,
        Geom_ToroidalSurface,
    )
    from OCP.GeomConvert import GeomConvert
    out: list[tuple] = []
    for f in fill_faces:
        s = static(BRep_Tool, "Surface")(topods(f))
        kind = {Geom_Plane: "plane", Geom_SphericalSurface: "sphere", Geom_CylindricalSurface: "cylinder",
                Geom_ToroidalSurface: "torus"}.get(type(s))
        if kind is not None:
            out.append((kind,))
            continue
        if not isinstance(s, Geom_BSplineSurface):
            s = static(GeomConvert, "SurfaceToBSplineSurface")(s)
        out.append((s.UDegree(), s.VDegree(), s.NbUPoles(), s.NbVPoles()))
    return out


def sew(shell, fill_faces, tol=1e-4):
    """Sew the shell's faces and the fill into a solid, as a plain-OCCT user would
    (:func:`sew_fill`'s shape: BRepBuilderAPI_Sewing, then BRepBuilderAPI_MakeSolid and
    ShapeFix_Solid when the sewing gives one closed shell of all the faces; else the
    sewn shape or the open shell)."""
    return sew_fill(shell, fill_faces, tol)[0]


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


def _curvature_tensor(surf, u, v):
    """(K (3, 3), n (3,)) of a Geom surface at (u, v): the curvature tensor as a 3D form on
    tangent vectors (II(a, b) = a . K b), relative to the surface's own normal n, from its
    first and second derivatives (D2); None where the normal vanishes.  (Not from
    GeomLProp_SLProps: under OCCT 8 its mean and largest curvatures read 0 on some
    B-spline surfaces.)"""
    import numpy as np
    from OCP.gp import gp_Pnt, gp_Vec
    p, du, dv, duu, dvv, duv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
    surf.D2(u, v, p, du, dv, duu, dvv, duv)
    J = np.array([[du.X(), dv.X()], [du.Y(), dv.Y()], [du.Z(), dv.Z()]])
    n = np.cross(J[:, 0], J[:, 1])
    if np.linalg.norm(n) < 1e-300:
        return None
    n /= np.linalg.norm(n)
    L, M, N = (np.dot([w.X(), w.Y(), w.Z()], n) for w in (duu, duv, dvv))
    Ji = J @ np.linalg.inv(J.T @ J)
    return Ji @ np.array([[L, M], [M, N]]) @ Ji.T, n


def hole_size(holes) -> float:
    """The diagonal of the bounding box of points along the holes' edges (model units)."""
    import numpy as np
    P = np.array([q for h in holes for w in h for q in _hole_points(w)])
    return float(np.linalg.norm(P.max(0) - P.min(0))) or 1.0


def fairness_figures(fill_faces, shell, holes, samples: int = 30) -> dict:
    """How fair the fill is inside, from its surface alone (any filler's):

    * ``h_std``: the standard deviation of the mean curvature over a grid of points of
      the trimmed fill (``samples`` x ``samples`` in its parameter box, those inside);
    * ``ripple``: the root mean square of the mean curvature less its local mean (over the
      grid points within an eighth of the parameter box's larger side): the curvature's
      oscillation at scales below an eighth of the fill, such as bumps at the knot
      spacing, with its trend across the fill removed (1/length, like ``h_std``);
    * ``crease``: the largest jump of the curvature tensor across the surface's C1 knot
      lines (B-spline knots of multiplicity degree - 1 or more), at points of the lines
      inside the fill farther than a tenth of the hole's size from its edges, relative
      to the larger principal curvature there plus 1/size (a crease shows in reflection
      lines as a kink across the fill); 0 without such lines.

    size: the diagonal of the bounding box of the hole's edges."""
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.BRepClass import BRepClass_FaceClassifier
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_IN
    P = np.array([q for h in holes for w in h for q in _hole_points(w)])
    size = hole_size(holes)
    hs, crease, wiggle = [], 0.0, []
    for f in fill_faces:
        face = topods(f)
        surf = static(BRep_Tool, "Surface")(face)
        u0, u1, v0, v1 = static(BRepTools, "UVBounds")(face)
        cls = BRepClass_FaceClassifier()

        def inside(u, v, face=face, cls=cls):
            cls.Perform(face, gp_Pnt2d(u, v), 1e-9)
            return cls.State() == TopAbs_IN
        grid, hf = [], []
        for i, u in enumerate(np.linspace(u0, u1, samples + 2)[1:-1]):
            for j, v in enumerate(np.linspace(v0, v1, samples + 2)[1:-1]):
                if inside(u, v):
                    t = _curvature_tensor(surf, u, v)
                    if t is not None:
                        hs.append(0.5 * np.trace(t[0]))
                        grid.append((i, j))
                        hf.append(hs[-1])
        if grid:
            G, Hf = np.array(grid, float), np.array(hf)
            near = ((G[:, None, :] - G[None, :, :]) ** 2).sum(-1) <= (samples / 8.0) ** 2
            wiggle += list(Hf - (near @ Hf) / near.sum(1))
        if not isinstance(surf, Geom_BSplineSurface):
            continue
        for axis in (0, 1):
            deg = surf.UDegree() if axis == 0 else surf.VDegree()
            nk = surf.NbUKnots() if axis == 0 else surf.NbVKnots()
            for i in range(2, nk):
                mult = surf.UMultiplicity(i) if axis == 0 else surf.VMultiplicity(i)
                if mult < deg - 1:
                    continue
                c = surf.UKnot(i) if axis == 0 else surf.VKnot(i)
                span = (u1 - u0) if axis == 0 else (v1 - v0)
                eps = 1e-7 * span
                for t in np.linspace(v0 if axis == 0 else u0, v1 if axis == 0 else u1, samples):
                    uv = (c, t) if axis == 0 else (t, c)
                    if not inside(*uv):
                        continue
                    x = surf.Value(*uv)
                    if np.min(np.linalg.norm(P - [x.X(), x.Y(), x.Z()], axis=1)) < 0.1 * size:
                        continue
                    lo = (c - eps, t) if axis == 0 else (t, c - eps)
                    hi = (c + eps, t) if axis == 0 else (t, c + eps)
                    a, b = _curvature_tensor(surf, *lo), _curvature_tensor(surf, *hi)
                    if a is None or b is None:
                        continue
                    k = max(np.abs(np.linalg.eigvalsh(a[0])).max(), np.abs(np.linalg.eigvalsh(b[0])).max())
                    crease = max(crease, float(np.abs(np.linalg.eigvalsh(a[0] - b[0])).max() / (k + 1.0 / size)))
    return dict(h_std=float(np.std(hs)) if hs else float("nan"), crease=crease,
                ripple=float(np.sqrt(np.mean(np.square(wiggle)))) if wiggle else float("nan"))


def _hole_points(wire, n: int = 24) -> list:
    """Points along the edges of one hole wire."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_EDGE
    out = []
    for e in sub_shapes(topods(wire), TopAbs_EDGE):
        c = BRepAdaptor_Curve(e)
        for k in range(n + 1):
            q = c.Value(c.FirstParameter() + (c.LastParameter() - c.FirstParameter()) * k / n)
            out.append((q.X(), q.Y(), q.Z()))
    return out
