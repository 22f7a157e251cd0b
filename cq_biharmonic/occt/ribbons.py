"""Ribbons: boundary positions and cross-boundary derivatives from the faces around a hole.

For every edge of a loop, at sampled parameters t of the edge's 3D curve:

* ``X``: the boundary point C(t);
* ``D``: dC/dt in the fill's traversal direction;
* ``N``: the unit normal of the adjacent face at the edge's pcurve point
  (outward, i.e. with the face's orientation applied), NaN where the edge has
  no face or the face has no normal there;
* ``T``: the unit cross-boundary direction, in the adjacent face's tangent plane,
  perpendicular to C'(t), pointing into the hole: ``T = N x C'/|C'|``.

The ribbon of a side is R(s, h) = C(s) + h w(s) T(s): its position row is the
boundary and its first cross derivative is w T.  The scale w only shapes the
patch (continuity is fixed by the direction of T); :mod:`cq_biharmonic.occt.hole`
chooses it so that the patch is isometric to the domain at the boundary, times
the user's ``tension``.  Every OCCT surface type is handled the same way,
through the edge's own pcurve on the adjacent face and the face's surface
derivatives (``BRepAdaptor_Surface``): plane, cylinder, cone, sphere, torus,
B-spline, Bézier, offset, revolution, extrusion.  Where the pcurve is missing
(an edge not on its face), the surface point is found by projection instead.

Where the adjacent face is a real B-spline ribbon -- a B-spline or Bezier face
whose edge along the hole is one of its own parameter lines (u or v constant
along the pcurve, as on the boundary rows of a control net) -- the paper's
ribbon is the surface itself: its cross derivative is the face's other
parameter direction, which can leave the edge obliquely.  ``R`` carries that
direction (scaled so that R . T = 1: the same normal component as T, plus the
tangential skew of the face's parameter lines).  :func:`is_ribbon_edge` says
which edges qualify; ``cross="auto"`` uses R there and T elsewhere.  On edges
trimmed across a face's parameter lines the face's parameterisation has nothing
to do with the hole, and T is used.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec, gp_Vec2d
from OCP.TopAbs import TopAbs_REVERSED

from .loops import LoopEdge


@dataclass
class EdgeRibbon:
    """Samples of one loop edge, in traversal order, both end points included.

    Attributes:
        t: (m,) parameters of the edge's 3D curve.
        X: (m,3) points C(t).
        D: (m,3) derivatives dC/dt, signed along the traversal.
        N: (m,3) unit outward normals of the adjacent face (NaN without a face).
        T: (m,3) unit inward cross-boundary directions (NaN without a face).
        R: (m,3) the cross direction of the face's own parameterisation, scaled so
            that R . T = 1: for B-spline and Bezier faces the image of the pcurve's
            inward normal in the face's parameter plane (the direction the face's
            own parameter lines leave the edge), so R = T + a tangential skew;
            R = T for other faces (and where the image degenerates).
        W: (m,3,3) the face's second fundamental form there (see :func:`shape_tensors`),
            when sampled with ``second``; else None.
    """
    t: np.ndarray
    X: np.ndarray
    D: np.ndarray
    N: np.ndarray
    T: np.ndarray
    R: np.ndarray | None = None
    W: np.ndarray | None = None

    def __post_init__(self):
        if self.R is None:
            self.R = self.T.copy()

    @property
    def has_face(self) -> bool:
        return bool(np.isfinite(self.N).all())


def _pcurve(le: LoopEdge):
    try:
        return BRepAdaptor_Curve2d(le.edge, le.face)
    except Exception:  # no pcurve of this edge on that face
        return None


def sample_edge(le: LoopEdge, t: np.ndarray, own: bool = False, second: bool = False) -> EdgeRibbon:
    """Sample the ribbon of one edge at the parameters ``t`` (any order).

    own: also compute ``R`` from a B-spline or Bezier face's own parameterisation
    (else R = T).  second: also the face's second fundamental form ``W`` (as
    :func:`shape_tensors`, from the same surface evaluations)."""
    t = np.asarray(t, dtype=float)
    m = len(t)
    X, D = _curve_samples(le, t)
    N = np.full((m, 3), np.nan)
    W = np.full((m, 3, 3), np.nan) if second else None
    own_dir: list[tuple[float, float, float]] = []
    if le.face is not None:
        N, own_dir, W2 = _face_samples(le, t, X, own, second)
        if second:
            W = W2
    elif le.normals is not None:
        N = np.asarray(le.normals(X), float).reshape(m, 3)
        N = N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)
    tang = D / np.maximum(np.linalg.norm(D, axis=1, keepdims=True), 1e-300)
    T = np.cross(N, tang)
    T /= np.linalg.norm(T, axis=1, keepdims=True)
    return EdgeRibbon(t, X, D, N, T, _own_cross(T, own_dir), W)


def edge_points(le: LoopEdge, t: np.ndarray) -> np.ndarray:
    """The edge's 3D curve points C(t) (#t,3) at the parameters t (#t,), model units."""
    return _curve_samples(le, np.asarray(t, float))[0]


def _curve_samples(le: LoopEdge, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X, D): the edge's points C(t) and derivatives dC/dt (signed along the traversal),
    each (m, 3), at the (m,) parameters ``t``."""
    m = len(t)
    crv = BRepAdaptor_Curve(le.edge)
    p, v = gp_Pnt(), gp_Vec()
    xs, ds = [], []
    for tk in t.tolist():
        crv.D1(tk, p, v)
        xs.append(p.Coord())
        ds.append(v.Coord())
    X = np.array(xs, float).reshape(m, 3)
    D = np.array(ds, float).reshape(m, 3)
    if le.reversed:
        D = -D
    return X, D


def _face_samples(le: LoopEdge, t: np.ndarray, X: np.ndarray, own: bool,
                  second: bool = False) -> tuple[np.ndarray, list[tuple[float, float, float]], np.ndarray | None]:
    """The adjacent face along the edge at the (m,) parameters ``t`` (points X (m, 3)).

    The face's point is found through the edge's pcurve, or by projecting X where
    the edge has none.

    Returns:
        (N, own_dir, W): N (m, 3) the face's unit outward normals (NaN where it has
        none); own_dir, with ``own`` on a B-spline or Bezier face with a pcurve,
        the m images of the pcurve's normal under the surface's Jacobian (the
        direction the face's own parameter lines leave the edge), else empty; with
        ``second`` W (m, 3, 3) its second fundamental form (see :func:`shape_tensors`),
        else None.
    """
    m = len(t)
    N = np.full((m, 3), np.nan)
    surf = BRepAdaptor_Surface(le.face)
    c2d = _pcurve(le)
    flip = -1.0 if le.face.Orientation() == TopAbs_REVERSED else 1.0
    own = own and c2d is not None and _own_parameterisation(surf)
    UV, dUV = _face_params(le, c2d, t, X, own)
    q, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    duu, dvv, duv = gp_Vec(), gp_Vec(), gp_Vec()
    ns, own_dir, rows = [], [], []
    for k, (u, w) in enumerate(UV.tolist()):
        if second:
            surf.D2(u, w, q, du, dv, duu, dvv, duv)
            rows += (du.Coord(), dv.Coord(), duu.Coord(), duv.Coord(), dvv.Coord())
        else:
            surf.D1(u, w, q, du, dv)
        ns.append(du.Crossed(dv).Coord())
        if own:
            # the pcurve's normal in (u, v), mapped by the surface's Jacobian
            a, b = -dUV[k, 1], dUV[k, 0]
            own_dir.append((a * du.X() + b * dv.X(), a * du.Y() + b * dv.Y(), a * du.Z() + b * dv.Z()))
    Nr = np.array(ns, float).reshape(m, 3)
    mag = np.linalg.norm(Nr, axis=1, keepdims=True)
    ok = mag[:, 0] > 1e-300
    N[ok] = flip * Nr[ok] / mag[ok]
    W = None
    if second:
        D = np.array(rows, float).reshape(m, 5, 3)
        W = flip * shape_tensor(*(D[:, i] for i in range(5)))
    return N, own_dir, W


def _face_params(le: LoopEdge, c2d, t: np.ndarray, X: np.ndarray | None,
                 derivative: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """(UV (m, 2), dUV): the adjacent face's surface parameters at the (m,) edge
    parameters ``t``, through the edge's pcurve ``c2d`` or, where it has none, by
    projecting the edge's points X (m, 3) (the edge's own when X is None); with
    ``derivative`` (a pcurve only) also dUV (m, 2), the pcurve's derivative."""
    m = len(t)
    UV = np.empty((m, 2))
    dUV = np.empty((m, 2)) if derivative else None
    if c2d is not None:
        uv, duv = gp_Pnt2d(), gp_Vec2d()
        for k, tk in enumerate(np.asarray(t, float).tolist()):
            if dUV is not None:
                c2d.D1(tk, uv, duv)
                dUV[k] = duv.Coord()
            else:
                c2d.D0(tk, uv)
            UV[k] = uv.Coord()
        return UV, dUV
    if X is None:
        X = _curve_samples(le, np.asarray(t, float))[0]
    proj = _surface_projector(le.face)
    for k in range(m):
        uvp = proj.ValueOfUV(gp_Pnt(*X[k]), 1e-9)
        UV[k] = uvp.X(), uvp.Y()
    return UV, dUV


def shape_tensors(le: LoopEdge, t: np.ndarray) -> np.ndarray:
    """The adjacent face's second fundamental form along the edge, as 3D tensors.

    At the (m,) edge parameters ``t`` (through the edge's pcurve, or by projection),
    W (m, 3, 3) is symmetric with II(a, b) = a . W b for tangent vectors a, b of the
    face, relative to its outward normal (the face's orientation applied: a ball's
    faces have II(a, a) = -|a|^2 / r, curving away from their outward normal).  See
    :func:`shape_tensor`.  NaN where the edge has no face or the surface no normal.
    (The same evaluations as :func:`sample_edge` with ``second``.)
    """
    t = np.asarray(t, dtype=float)
    if le.face is None:
        return np.full((len(t), 3, 3), np.nan)
    _, _, W = _face_samples(le, t, _curve_samples(le, t)[0], False, True)
    assert W is not None
    return W


def shape_tensor(Su: np.ndarray, Sv: np.ndarray, Suu: np.ndarray, Suv: np.ndarray, Svv: np.ndarray) -> np.ndarray:
    """(m, 3, 3) the second fundamental form of a surface at m points from its
    derivatives there (each (m, 3)) as 3D tensors, relative to the normal S_u x S_v:
    with J = [S_u S_v] and I, II the fundamental forms in (u, v),
    W = J I^-1 II I^-1 J^T, so II(a, b) = a . W b for tangent vectors a, b.
    NaN where the normal vanishes."""
    J = np.stack((Su, Sv), axis=2)                               # (m, 3, 2)
    n = np.cross(Su, Sv)
    mag = np.linalg.norm(n, axis=1)
    ok = mag > 1e-300
    n = n / np.where(ok, mag, 1.0)[:, None]
    L, M, N = ((Suu * n).sum(1), (Suv * n).sum(1), (Svv * n).sum(1))
    II = np.stack((np.stack((L, M), -1), np.stack((M, N), -1)), -2)   # (m, 2, 2)
    G = np.einsum("mki,mkj->mij", J, J)
    G[~ok] = np.eye(2)
    Ji = J @ np.linalg.inv(G)                                    # (m, 3, 2)
    W = Ji @ II @ np.transpose(Ji, (0, 2, 1))
    W[~ok] = np.nan
    return W


def curvature_breaks(le: LoopEdge, t: np.ndarray) -> np.ndarray:
    """Edge parameters where the adjacent face's curvature jumps along the edge: where its
    pcurve crosses a parameter line on which the surface is less than C2 (a B-spline
    face's knot of multiplicity degree - 1 or more).  ``t`` (m,) increasing or decreasing
    samples of the edge (the crossings are found between them by bisection).

    Returns (#k,) parameters, empty without a face or a pcurve, or on a C2 surface."""
    from OCP.GeomAbs import GeomAbs_C2

    from .compat import array1_real
    if le.face is None:
        return np.zeros(0)
    c2d = _pcurve(le)
    if c2d is None:
        return np.zeros(0)
    surf = BRepAdaptor_Surface(le.face)
    lines = []
    for k, (nb, get) in enumerate(((surf.NbUIntervals, surf.UIntervals), (surf.NbVIntervals, surf.VIntervals))):
        n = nb(GeomAbs_C2)
        if n > 1:
            arr = array1_real(1, n + 1)
            get(arr, GeomAbs_C2)
            lines += [(k, arr.Value(i)) for i in range(2, n + 1)]
    if not lines:
        return np.zeros(0)
    t = np.sort(np.asarray(t, float))

    def coord(tk: float, k: int) -> float:
        p = c2d.Value(tk)
        return p.X() if k == 0 else p.Y()
    out = []
    for k, c in lines:
        f = np.array([coord(tk, k) - c for tk in t.tolist()])
        for j in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
            a, b = t[j], t[j + 1]
            fa = f[j]
            for _ in range(40):
                mid = 0.5 * (a + b)
                fm = coord(mid, k) - c
                if np.sign(fm) == np.sign(fa):
                    a, fa = mid, fm
                else:
                    b = mid
            out.append(0.5 * (a + b))
    return np.array(sorted(out))


def _surface_projector(face):
    """A ``ShapeAnalysis_Surface`` of the face's surface, to find (u, v) of a 3D point."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeAnalysis import ShapeAnalysis_Surface

    from .compat import static
    return ShapeAnalysis_Surface(static(BRep_Tool, "Surface")(face))


def _own_cross(T: np.ndarray, own_dir: list[tuple[float, float, float]]) -> np.ndarray:
    """R (m, 3): the face's own cross directions ``own_dir`` scaled so that R . T = 1, where
    they are not nearly tangential; T (m, 3) elsewhere and when ``own_dir`` is empty."""
    R = T.copy()
    if own_dir:
        Q = np.array(own_dir, float).reshape(len(T), 3)
        c = (Q * T).sum(1)
        # the sign follows T (into the hole); nearly tangential images are not used
        good = np.abs(c) > 0.2 * np.linalg.norm(Q, axis=1)
        R[good] = Q[good] / c[good, None]
    return R


#: A pcurve counts as a parameter line when its u (or v) varies by less than this
#: fraction of its (u, v) extent along the edge.
ISOLINE_TOLERANCE = 1e-7


def is_ribbon_edge(le: LoopEdge, samples: int = 9) -> bool:
    """True if the edge's face is a real B-spline ribbon along it: a B-spline or Bezier
    face on which the edge's pcurve is a parameter line (u or v constant along it)."""
    if le.face is None:
        return False
    c2d = _pcurve(le)
    if c2d is None or not _own_parameterisation(BRepAdaptor_Surface(le.face)):
        return False
    ts = np.linspace(c2d.FirstParameter(), c2d.LastParameter(), samples)
    uv = np.array([(lambda q: (q.X(), q.Y()))(c2d.Value(float(t))) for t in ts])
    span = np.ptp(uv, axis=0)
    return bool(span.max() > 0 and span.min() <= ISOLINE_TOLERANCE * span.max())


def _own_parameterisation(surf) -> bool:
    """Faces whose own parameterisation gives the cross derivative: B-spline and Bezier."""
    from OCP.GeomAbs import GeomAbs_BezierSurface, GeomAbs_BSplineSurface
    return surf.GetType() in (GeomAbs_BSplineSurface, GeomAbs_BezierSurface)


def arc_lengths(le: LoopEdge, t: np.ndarray) -> np.ndarray:
    """Arc length of the edge's 3D curve from t[0] to each of the increasing parameters t: (#t,)."""
    from OCP.GCPnts import GCPnts_AbscissaPoint

    from .compat import static
    length = static(GCPnts_AbscissaPoint, "Length")
    crv = BRepAdaptor_Curve(le.edge)
    d = [length(crv, float(a), float(b)) for a, b in zip(t[:-1], t[1:])]
    return np.concatenate(([0.0], np.cumsum(d)))


def smooth_speed(le: LoopEdge) -> bool:
    """True if the curve's parameter is a fixed multiple of arc length or close to one
    (lines, circles, ellipses): a spline in t is as good as one in arc length."""
    from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Ellipse, GeomAbs_Line
    return BRepAdaptor_Curve(le.edge).GetType() in (GeomAbs_Line, GeomAbs_Circle, GeomAbs_Ellipse)


def curve_breaks(le: LoopEdge) -> np.ndarray:
    """Parameters inside the edge's range where its 3D curve is only C1 or less (B-spline
    knots of multiplicity >= degree - 1): the curve's speed and the pcurve's second
    derivative may jump there.  (#b,) increasing; empty for analytic curves."""
    from OCP.GeomAbs import GeomAbs_BSplineCurve
    crv = BRepAdaptor_Curve(le.edge)
    if crv.GetType() != GeomAbs_BSplineCurve:
        return np.zeros(0)
    b = crv.BSpline()
    t0, t1 = crv.FirstParameter(), crv.LastParameter()
    eps = 1e-9 * max(1.0, abs(t1 - t0))
    out = [b.Knot(i) for i in range(1, b.NbKnots() + 1)
           if b.Multiplicity(i) >= b.Degree() - 1 and t0 + eps < b.Knot(i) < t1 - eps]
    return np.array(out, float)


#: Arc-length table of :func:`_uniform_abscissa`: this many intervals at least, plus
#: four per knot span of a B-spline curve.
ARC_TABLE_INTERVALS = 64


#: Arc-length table nodes closer than this fraction of the edge's length are one node
#: (:func:`_uniform_abscissa`).
ARC_NODE_GAP = 1e-9


def _uniform_abscissa(le: LoopEdge, crv, m: int) -> np.ndarray:
    """m+1 increasing parameters of the edge's 3D curve, uniform in arc length.

    Lines and circles: uniform in t.  Other curves: the arc length s(t) is tabulated
    with OCCT's integrator on a grid through the curve's knots and breaks, and t(s)
    interpolated by a cubic spline (the samples are uniform to about 1e-8 of the
    edge's parameter range; GCPnts_UniformAbscissa gives the same to 1e-8 but costs
    ten times as much, one integration per sample)."""
    from OCP.GeomAbs import GeomAbs_BSplineCurve, GeomAbs_Circle, GeomAbs_Line

    from ..core.fit import interpolate_curve
    t0, t1 = crv.FirstParameter(), crv.LastParameter()
    kind = crv.GetType()
    if kind in (GeomAbs_Line, GeomAbs_Circle):
        return np.linspace(t0, t1, m + 1)
    nodes = [np.linspace(t0, t1, ARC_TABLE_INTERVALS + 1)]
    if kind == GeomAbs_BSplineCurve:
        b = crv.BSpline()
        knots = np.array([b.Knot(i) for i in range(1, b.NbKnots() + 1)])
        knots = knots[(knots > t0) & (knots < t1)]
        if len(knots):
            edges = np.concatenate(([t0], knots, [t1]))
            nodes.append((edges[:-1, None] + np.diff(edges)[:, None] * np.linspace(0, 1, 5)[None, :-1]).ravel())
    tk = np.unique(np.concatenate(nodes))
    tk = tk[(tk >= t0) & (tk <= t1)]
    sk = arc_lengths(le, tk)
    if not (np.all(np.diff(sk) > 0) and sk[-1] > 0):
        return np.linspace(t0, t1, m + 1)
    # nodes where the curve barely moves (a parameterisation that stalls at an end: arc
    # lengths 1e-15 apart) make t(s) ill-posed: keep one node per ARC_NODE_GAP of the length
    eps = ARC_NODE_GAP * sk[-1]
    keep = [0]
    for j in range(1, len(sk)):
        if sk[j] - sk[keep[-1]] > eps:
            keep.append(j)
    if keep[-1] != len(sk) - 1:
        keep[-1 if len(keep) > 1 else len(keep):] = [len(sk) - 1]
    sk, tk = sk[keep], tk[keep]
    t = interpolate_curve(sk, tk[:, None], k=3)(np.linspace(0.0, sk[-1], m + 1))[:, 0]
    t[0], t[-1] = t0, t1
    return np.maximum.accumulate(np.clip(t, t0, t1))


def edge_parameters(le: LoopEdge, m: int, snap_every: int = 2) -> tuple[np.ndarray, list[int]]:
    """m+1 parameters from the traversal start to its end, uniform in arc length, with
    the curve's breaks (:func:`curve_breaks`) moved onto samples whose index is a
    multiple of ``snap_every`` (the samples between are re-centred).

    Returns (t (m+1,), the indices of the samples that sit on breaks, increasing)."""
    t = _uniform_abscissa(le, BRepAdaptor_Curve(le.edge), m)
    snapped = []
    step = max(1, snap_every)
    for b in curve_breaks(le):
        cand = np.arange(step, m - step + 1, step)      # never the end points
        if not len(cand):
            break
        j = int(cand[np.argmin(np.abs(t[cand] - b))])
        if j in snapped or not (t[j - step] < b < t[j + step]):
            continue
        t[j] = b
        snapped.append(j)
        for a, c in ((j - step, j), (j, j + step)):    # re-centre the samples between
            t[a + 1:c] = np.linspace(t[a], t[c], c - a + 1)[1:-1]
    snapped.sort()
    if le.reversed:
        return t[::-1].copy(), sorted(m - j for j in snapped)
    return t, snapped
