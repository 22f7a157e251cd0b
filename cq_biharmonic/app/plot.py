"""Pictures of a fill: mean curvature around the hole, normal angle along its edges, zebra.

:func:`plot_result` draws one PNG with two panels, offscreen (matplotlib's Agg
canvas; no window, no pyplot state):

1. the **mean curvature** of each fill and of the faces around its hole, as a
   shaded 3D surface coloured by H with a colour bar, the hole's edges drawn
   as thick black lines.  The faces are triangulated (``BRepMesh``) and H is
   evaluated at every mesh vertex on the face's own surface
   (``BRepLProp_SLProps``), positive where the surface bulges outward (a
   sphere of radius r, seen from outside, has H = 1/r).
2. the **normal angle** along every hole edge against the angle tolerance:
   at points along each edge, the angle between the normal of the fill and the
   normal of the adjacent face (each through the edge's own pcurve on that
   face), plotted against arc length along the loop.  The continuity report
   has only the maxima; this is the whole profile, measured here again.

With ``kind="zebra"`` it draws :func:`plot_zebra` instead: one view of the same
faces reflecting parallel light lines (black and white stripes from the
normals of each face's own surface), the hole's edges in thin red lines;
stripes break across a G0 edge, kink across a G1 edge and run on across a G2 one.

:meth:`cq_biharmonic.FillResult.plot` and ``cq-biharmonic fill --png`` (``--zebra``)
call :func:`plot_result`.  Needs matplotlib (the ``viz`` extra).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FillError

#: Points per hole edge in the angle profile.
PROFILE_SAMPLES = 120

#: The zebra's defaults: about this many dark stripes across the fill, the picture's size
#: (inches) and the most triangles drawn.
ZEBRA_STRIPES = 14.0
ZEBRA_SIZE = (8.0, 7.4)
ZEBRA_MAX_TRIANGLES = 160000


def require_matplotlib():
    """Import matplotlib (for the Agg canvas) or raise :class:`FillError` saying how to install it."""
    try:
        import matplotlib  # noqa: F401
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
        from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
    except ImportError as e:
        raise FillError(f"pictures need matplotlib ({e}); install it with "
                        "pip install matplotlib (or the package's [viz] extra)") from None
    return matplotlib


# --------------------------------------------------------------------------- measurements

@dataclass
class CurvatureMesh:
    """A triangulated face with the mean curvature at its vertices.

    Attributes:
        V: (#V, 3) vertex positions.
        F: (#F, 3) triangles (vertex indices), ordered counter-clockwise about ``N``.
        H: (#V,) mean curvature, positive where the surface bulges along ``N``; NaN where undefined.
        N: (#V, 3) unit outward normals (the face's orientation applied).
        fill: whether the face is a fill (else a neighbour of the hole).
    """
    V: np.ndarray
    F: np.ndarray
    H: np.ndarray
    N: np.ndarray
    fill: bool


@dataclass
class EdgeProfile:
    """The normal angle along one hole edge, in traversal order.

    Attributes:
        hole, loop, edge: where the edge is (indices as in the report).
        s: (m,) arc length from the start of the loop.
        angle_deg: (m,) angle between the fill's and the adjacent face's normals.
        X: (m, 3) the points of the edge.
    """
    hole: int
    loop: int
    edge: int
    s: np.ndarray
    angle_deg: np.ndarray
    X: np.ndarray


def _topods(x):
    return x.wrapped if hasattr(x, "wrapped") else x


def _oriented_like(face, shape):
    """The face as it sits in ``shape`` (orientation included), or the face itself."""
    from OCP.TopAbs import TopAbs_FACE

    from ..occt.compat import shapes
    for f in shapes(shape, TopAbs_FACE):
        if f.IsSame(face):
            return f
    return face


def curvature_mesh(face, deflection: float, fill: bool = False, angular_deflection: float = 0.2,
                   max_edge: float | None = None,
                   region: tuple[np.ndarray, float] | None = None,
                   passes: int = 10) -> CurvatureMesh | None:
    """Triangulate a face (a copy: the caller's face gains no mesh) and evaluate H per vertex.

    Args:
        face: a ``TopoDS_Face``, oriented as in its solid.
        deflection, angular_deflection: ``BRepMesh`` parameters (model units, radians).
        max_edge: split triangles (in the face's parameter space, new vertices on the
            surface) until no edge is longer; BRepMesh leaves cylinders and planes in long
            strips, too coarse for a colour map.
        region: (centre, radius): only the triangles within ``radius`` of ``centre``.
        passes: at most this many splitting passes (each halves the longest edge of
            every long triangle), so long strips may stay longer than ``max_edge``.

    Returns:
        A :class:`CurvatureMesh`, or None if the face cannot be meshed (or nothing is in the region).
    """
    from OCP.TopAbs import TopAbs_REVERSED
    meshed = _meshed_copy(face, deflection, angular_deflection)
    if meshed is None:
        return None
    cp, tri, loc = meshed
    trsf = loc.Transformation()
    flip = -1.0 if cp.Orientation() == TopAbs_REVERSED else 1.0
    V, F = _triangulation_arrays(tri, trsf, flip)
    if region is not None:
        F = _in_region(V, F, *region, slack=True)
        if len(F) == 0:
            return None
    if not tri.HasUVNodes():  # no parameters: the mesh's own normals, no curvature
        return CurvatureMesh(V, F, np.full(len(V), np.nan), _vertex_normals(V, F), fill)
    UV = np.array([[q.X(), q.Y()] for q in (tri.UVNode(i) for i in range(1, tri.NbNodes() + 1))])
    evaluate = _surface_evaluator(cp, trsf, not loc.IsIdentity(), flip)
    _, N, H = evaluate(UV)
    if max_edge is not None:
        V, UV, N, H, F = _refine(V, UV, N, H, F, max_edge, evaluate, passes)
        if region is not None:
            F = _in_region(V, F, *region, slack=False)
    bad = ~np.isfinite(N).all(axis=1)
    if bad.any():  # vertices without a surface normal (a pole): the triangles' normals
        N[bad] = _vertex_normals(V, F)[bad]
    return CurvatureMesh(V, F, H, N, fill)


def _meshed_copy(face, deflection: float, angular_deflection: float):
    """(copy, triangulation, location) of a ``BRepMesh``-meshed copy of the face, or None
    when the mesher gives no triangles."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.TopLoc import TopLoc_Location

    from ..occt.compat import downcast, static
    cp = downcast(BRepBuilderAPI_Copy(face, True, False).Shape())
    BRepMesh_IncrementalMesh(cp, deflection, False, angular_deflection, True)
    loc = TopLoc_Location()
    tri = static(BRep_Tool, "Triangulation")(cp, loc)
    if tri is None or tri.NbTriangles() == 0:
        return None
    return cp, tri, loc


def _triangulation_arrays(tri, trsf, flip: float) -> tuple[np.ndarray, np.ndarray]:
    """(V, F) of a ``Poly_Triangulation``: V (#V, 3) its nodes moved by ``trsf``, F (#F, 3)
    its triangles as 0-based vertex indices, turned the other way when ``flip`` < 0."""
    nv, nt = tri.NbNodes(), tri.NbTriangles()
    V = np.array([[q.X(), q.Y(), q.Z()] for q in (tri.Node(i).Transformed(trsf) for i in range(1, nv + 1))])
    F = np.array([tri.Triangle(k).Get() for k in range(1, nt + 1)], dtype=int) - 1
    if flip < 0:
        F = F[:, [0, 2, 1]]
    return V, F


def _surface_evaluator(cp, trsf, is_trsf: bool, flip: float):
    """A function uv (#, 2) -> (points (#, 3), outward normals (#, 3), H (#,)) on the face
    ``cp``'s surface, moved by ``trsf`` when ``is_trsf``; NaN where a normal or H is undefined."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    props = BRepLProp_SLProps(BRepAdaptor_Surface(cp), 2, 1e-9)

    def evaluate(uv: np.ndarray):
        """Points, outward normals and H at parameters uv (#, 2)."""
        P = np.empty((len(uv), 3))
        N = np.full((len(uv), 3), np.nan)
        H = np.full(len(uv), np.nan)
        for i, (u, v) in enumerate(uv):
            props.SetParameters(float(u), float(v))
            q = props.Value()
            if is_trsf:
                q = q.Transformed(trsf)
            P[i] = q.X(), q.Y(), q.Z()
            if props.IsNormalDefined():
                n = props.Normal()
                if is_trsf:
                    n = n.Transformed(trsf)
                N[i] = flip * n.X(), flip * n.Y(), flip * n.Z()
            if props.IsCurvatureDefined():
                # OCCT's H is positive where the surface bends towards its normal; the picture's
                # is positive where it bulges along the outward normal (a ball has H = 1/r > 0)
                H[i] = -flip * props.MeanCurvature()
        return P, N, H
    return evaluate


def _vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    acc = np.zeros_like(V)
    for j in range(3):
        np.add.at(acc, F[:, j], fn)
    return acc / np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-300)


def _in_region(V, F, centre, radius, slack: bool):
    """Triangles whose centroid is within radius of centre (plus their size, with slack)."""
    T = V[F]
    d = np.linalg.norm(T.mean(axis=1) - centre, axis=1)
    if slack:
        d = d - np.linalg.norm(T - T.mean(axis=1, keepdims=True), axis=2).max(axis=1)
    return F[d <= radius]


def _refine(V, UV, N, H, F, max_edge: float, evaluate, passes: int = 10):
    """Split triangles until no edge is longer than max_edge (conforming: each pass marks
    the longest edge of every long triangle and splits every triangle along its marked
    edges, in two, three or four).  New vertices are the
    parameter-space midpoints, evaluated on the surface."""
    for _ in range(passes):
        E = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1)       # (#F, 3, 2)
        L = np.linalg.norm(V[E[..., 0]] - V[E[..., 1]], axis=2)                  # (#F, 3)
        long_ = L.max(axis=1) > max_edge
        if not long_.any():
            break
        nv = len(V)
        keys = np.sort(E, axis=2)
        keys = keys[..., 0] * nv + keys[..., 1]                                  # (#F, 3)
        rows = np.nonzero(long_)[0]
        marked = np.unique(keys[rows, L[rows].argmax(axis=1)])
        m = np.isin(keys, marked)
        a, b = marked // nv, marked % nv
        P, Nn, Hn = evaluate(0.5 * (UV[a] + UV[b]))
        V = np.vstack([V, P]); UV = np.vstack([UV, 0.5 * (UV[a] + UV[b])])
        N = np.vstack([N, Nn]); H = np.concatenate([H, Hn])
        mid = np.where(m, nv + np.searchsorted(marked, keys), -1)                # (#F, 3)
        cnt = m.sum(axis=1)
        out = [F[cnt == 0]]
        for e in range(3):
            sel = (cnt == 1) & m[:, e]
            i, j, k = F[sel, e], F[sel, (e + 1) % 3], F[sel, (e + 2) % 3]
            x = mid[sel, e]
            out += [np.stack([i, x, k], axis=1), np.stack([x, j, k], axis=1)]
        for u in range(3):  # two marked edges: the unmarked one is u, split in three
            sel = (cnt == 2) & ~m[:, u]
            a_, b_, c_ = F[sel, (u + 1) % 3], F[sel, (u + 2) % 3], F[sel, u]
            x, y = mid[sel, (u + 1) % 3], mid[sel, (u + 2) % 3]
            out += [np.stack(t, axis=1) for t in ((x, b_, y), (a_, x, y), (a_, y, c_))]
        sel = cnt == 3
        A, B, C = F[sel, 0], F[sel, 1], F[sel, 2]
        ab, bc, ca = mid[sel, 0], mid[sel, 1], mid[sel, 2]
        out += [np.stack(t, axis=1) for t in ((A, ab, ca), (ab, B, bc), (ca, bc, C), (ab, bc, ca))]
        F = np.vstack(out)
    return V, UV, N, H, F


def _normal(surf, uv_curve, t: float) -> np.ndarray | None:
    from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec
    uv = gp_Pnt2d()
    uv_curve.D0(t, uv)
    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    surf.D1(uv.X(), uv.Y(), p, du, dv)
    n = du.Crossed(dv)
    m = n.Magnitude()
    if m < 1e-300:
        return None
    return np.array([n.X(), n.Y(), n.Z()]) / m


def angle_profiles(result, samples: int = PROFILE_SAMPLES) -> list[EdgeProfile]:
    """The normal angle along every G1-capable hole edge of a :class:`~cq_biharmonic.FillResult`.

    Edges without an adjacent face (G0 only) are left out.  The angle is
    unsigned (0..90 degrees), as in the report.
    """
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.GCPnts import GCPnts_AbscissaPoint
    from OCP.gp import gp_Pnt

    from ..occt.compat import static
    length = static(GCPnts_AbscissaPoint, "Length")
    out = []
    for hi, h in enumerate(result.holes):
        fs = BRepAdaptor_Surface(h.face)
        for li, loop in enumerate(h.loops):
            s0 = 0.0
            for ei, le in enumerate(loop.edges):
                c3 = BRepAdaptor_Curve(le.edge)
                t0, t1 = c3.FirstParameter(), c3.LastParameter()
                L = length(c3)
                if le.face is None:
                    s0 += L
                    continue
                try:
                    c_fill = BRepAdaptor_Curve2d(le.edge, h.face)
                    c_adj = BRepAdaptor_Curve2d(le.edge, le.face)
                except Exception:  # an edge without a pcurve on one of its faces
                    s0 += L
                    continue
                asurf = BRepAdaptor_Surface(le.face)
                ts = np.linspace(t0, t1, samples)
                if le.reversed:
                    ts = ts[::-1]
                X = np.empty((samples, 3))
                ang = np.full(samples, np.nan)
                p = gp_Pnt()
                for k, t in enumerate(ts):
                    c3.D0(float(t), p)
                    X[k] = p.X(), p.Y(), p.Z()
                    n1, n2 = _normal(fs, c_fill, float(t)), _normal(asurf, c_adj, float(t))
                    if n1 is not None and n2 is not None:
                        ang[k] = math.degrees(math.acos(min(1.0, abs(float(n1 @ n2)))))
                seg = np.linalg.norm(np.diff(X, axis=0), axis=1)
                s = s0 + np.concatenate(([0.0], np.cumsum(seg)))
                out.append(EdgeProfile(hi, li, ei, s, ang, X))
                s0 += L
    return out


# --------------------------------------------------------------------------- drawing

def _neighbourhood(result, shape):
    """(fill faces, adjacent faces) of the result, oriented as in its shape, without repeats."""
    fills, adj = [], []

    def add(lst, f):
        if f is not None and not any(g.IsSame(f) for g in fills + adj):
            lst.append(_oriented_like(f, shape))
    for h in result.holes:
        add(fills, h.face)
    for h in result.holes:
        for loop in h.loops:
            for le in loop.edges:
                add(adj, le.face)
    return fills, adj


def _edge_points(edge, n: int = 80) -> np.ndarray:
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.gp import gp_Pnt
    c = BRepAdaptor_Curve(edge)
    p = gp_Pnt()
    out = np.empty((n, 3))
    for k, t in enumerate(np.linspace(c.FirstParameter(), c.LastParameter(), n)):
        c.D0(float(t), p)
        out[k] = p.X(), p.Y(), p.Z()
    return out


def _view(meshes: list[CurvatureMesh]) -> tuple[float, float, np.ndarray]:
    """(elevation, azimuth) in degrees of a camera outside the fills, looking at them, and the
    unit direction towards that camera."""
    acc, total, pts = np.zeros(3), 0.0, []
    for m in meshes:
        if not m.fill:
            continue
        a, b, c = m.V[m.F[:, 0]], m.V[m.F[:, 1]], m.V[m.F[:, 2]]
        cr = np.cross(b - a, c - a)
        acc += cr.sum(axis=0)
        total += float(np.linalg.norm(cr, axis=1).sum())
        pts.append(m.V)
    if total > 0 and np.linalg.norm(acc) > 0.3 * total:
        n = acc / np.linalg.norm(acc)
    elif pts:
        # the normals cancel (a band around a tube): look across the smallest extent, from above
        P = np.vstack(pts)
        w, vecs = np.linalg.eigh(np.cov((P - P.mean(axis=0)).T))
        axis = vecs[:, 0] if vecs[2, 0] >= 0 else -vecs[:, 0]
        n = vecs[:, 2] + 0.45 * axis
        n /= np.linalg.norm(n)
    else:
        n = np.array([1.0, -1.0, 1.0]) / math.sqrt(3)
    horiz = math.hypot(n[0], n[1])
    azim = math.degrees(math.atan2(n[1], n[0])) if horiz > 0.15 else -60.0
    elev = math.degrees(math.atan2(n[2], horiz))
    # not straight down the axis: a little from the side shows the shape of the surface
    elev = max(-55.0, min(55.0, elev)) - 8.0
    azim += 22.0
    e, a = math.radians(elev), math.radians(azim)
    cam = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    return elev, azim, cam


def _crop(meshes: list[CurvatureMesh], centre: np.ndarray, radius: float, cam: np.ndarray):
    """Triangles near the holes and facing the camera: (vertices (#T,3,3), H per triangle,
    shade per triangle, fill flag per triangle)."""
    tris, hs, shades, isfill = [], [], [], []
    light = _light(cam)
    for m in meshes:
        T = m.V[m.F]                                   # (#F, 3, 3)
        keep, fn = _kept(m, centre, radius, cam)
        with np.errstate(all="ignore"):
            h = np.nanmean(m.H[m.F[keep]], axis=1)
        tris.append(T[keep])
        hs.append(h)
        shades.append(np.abs(fn[keep] @ light))
        isfill.append(np.full(int(keep.sum()), m.fill))
    if not tris:
        return np.empty((0, 3, 3)), np.empty(0), np.empty(0), np.empty(0, bool)
    return np.concatenate(tris), np.concatenate(hs), np.concatenate(shades), np.concatenate(isfill)


def _light(cam: np.ndarray) -> np.ndarray:
    """The unit direction (3,) towards the light: from the camera, a little above it."""
    light = cam + np.array([0.0, 0.0, 0.6])
    return light / np.linalg.norm(light)


def _kept(m: CurvatureMesh, centre: np.ndarray, radius: float, cam: np.ndarray):
    """(keep (#F,) bool, unit triangle normals (#F, 3)): the triangles of ``m`` whose centroid
    is within ``radius`` of ``centre`` and that face the camera (all of a fill's)."""
    T = m.V[m.F]
    fn = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    near = np.linalg.norm(T.mean(axis=1) - centre, axis=1) <= radius
    return near & ((fn @ cam > -0.05) | m.fill), fn


def _colour_range(h: np.ndarray, isfill: np.ndarray) -> tuple[float, float]:
    """A colour range that shows the fill's variation and includes its neighbours' values,
    robust to the odd spike at a mesh corner."""
    ok = np.isfinite(h)
    if not ok.any():
        return -1.0, 1.0
    lo, hi = np.percentile(h[ok], [1.0, 99.0])
    if (ok & isfill).any():
        flo, fhi = np.percentile(h[ok & isfill], [0.5, 99.5])
        lo, hi = min(lo, flo), max(hi, fhi)
    if hi - lo < 1e-9 * max(1.0, abs(hi)):
        lo, hi = lo - 0.5 * max(abs(lo), 1e-3), hi + 0.5 * max(abs(hi), 1e-3)
    pad = 0.06 * (hi - lo)  # values at the ends of the range keep a colour that shows shading
    return float(lo - pad), float(hi + pad)


def plot_result(result, path, *, kind: str = "curvature", title: str | None = None, dpi: int = 110,
                cmap: str = "RdYlBu_r", size: Sequence[float] | None = None,
                max_triangles: int | None = None, stripes: float = ZEBRA_STRIPES) -> Path:
    """Draw a picture of a fill into a PNG: with ``kind="curvature"`` the mean-curvature map
    and the normal-angle profile, with ``kind="zebra"`` the reflection lines (:func:`plot_zebra`).

    Args:
        result: a :class:`~cq_biharmonic.FillResult`.
        path: the PNG to write.
        kind: "curvature" or "zebra".
        title: the figure's title (default: "biharmonic fill", or "fill: the analytic
            surface the boundary lies on" where every hole was filled so).
        dpi, size: resolution and size in inches of the picture (default size: 13 x 5.6
            for the curvature, 8 x 7.4 for the zebra).
        cmap: matplotlib colour map for the mean curvature (the curvature only).
        max_triangles: coarser meshes above this many triangles (keeps big shapes quick;
            default 60000 for the curvature, 160000 for the zebra).
        stripes: about how many dark stripes cross the fill (the zebra only).

    Returns:
        The path written.

    Raises:
        FillError: an unknown kind, matplotlib is missing, or the file cannot be written.
    """
    if kind == "zebra":
        return plot_zebra(result, path, title=title, dpi=dpi, size=ZEBRA_SIZE if size is None else size,
                          max_triangles=ZEBRA_MAX_TRIANGLES if max_triangles is None else max_triangles,
                          stripes=stripes)
    if kind != "curvature":
        raise FillError(f"option kind={kind!r} must be 'curvature' or 'zebra'")
    size = (13.0, 5.6) if size is None else size
    max_triangles = 60000 if max_triangles is None else max_triangles
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    shape = _topods(result.shape)
    fills, adj = _neighbourhood(result, shape)
    lo_b, hi_b, diag = _hole_bounds(result)
    centre = 0.5 * (lo_b + hi_b)
    radius = 0.5 * diag * 1.8
    meshes = _curvature_meshes(fills, adj, diag, (centre, radius), max_triangles)
    elev, azim, cam = _view(meshes)
    tris, h, shade, isfill = _crop(meshes, centre, radius, cam)
    colours, cm, norm = _triangle_colours(h, shade, isfill, cmap)

    fig = Figure(figsize=tuple(size), dpi=dpi)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(1, 4, width_ratios=[1.0, 0.025, 0.24, 0.95], left=0.0, right=0.975,
                          top=0.86, bottom=0.11, wspace=0.05)
    _draw_curvature_panel(fig.add_subplot(gs[0, 0], projection="3d"), result, tris, colours,
                          (elev, azim), (lo_b, hi_b))
    _draw_colour_bar(fig, gs[0, 1], cm, norm)
    _draw_angle_panel(fig.add_subplot(gs[0, 3]), result)
    fig.suptitle(_figure_title(result.report, title or _head(result)), fontsize=11)
    return _save_png(fig, path, dpi)


def _hole_bounds(result) -> tuple[np.ndarray, np.ndarray, float]:
    """(lo, hi, diag): the (3,) corners of the bounding box of the holes' edges and its
    diagonal (1 when it is zero; the origin's box when there are no edges)."""
    loops_pts = [_edge_points(le.edge) for h in result.holes for lp in h.loops for le in lp.edges]
    P = np.vstack(loops_pts) if loops_pts else np.zeros((1, 3))
    lo_b, hi_b = P.min(axis=0), P.max(axis=0)
    diag = float(np.linalg.norm(hi_b - lo_b)) or 1.0
    return lo_b, hi_b, diag


def _curvature_meshes(fills: list, adj: list, diag: float, region: tuple[np.ndarray, float],
                      max_triangles: int, edge_len: float | None = None,
                      fill_edge_len: float | None = None, passes: int = 10) -> list[CurvatureMesh]:
    """Curvature meshes of the fills and their neighbours within ``region`` (centre (3,),
    radius), the splitting coarsened (up to three times) until at most ``max_triangles``.
    Triangle edges at most ``edge_len`` on the neighbours (default diag / 30) and
    ``fill_edge_len`` on the fills (default half of ``edge_len``), model units, as far as
    ``passes`` splitting passes reach."""
    # BRepMesh gives the boundary; the splitting gives even triangles (finer on the fills)
    edge_len = edge_len or diag / 30.0
    fill_ratio = (fill_edge_len / edge_len) if fill_edge_len else 0.5
    meshes: list[CurvatureMesh] = []
    for _ in range(4):
        meshes = [m for m in (curvature_mesh(f, 3e-3 * diag, True, 0.25, fill_ratio * edge_len, region, passes)
                              for f in fills) if m]
        meshes += [m for m in (curvature_mesh(f, 3e-2 * diag, False, 0.8, edge_len, region, passes)
                               for f in adj) if m]
        if sum(len(m.F) for m in meshes) <= max_triangles:
            break
        edge_len *= 1.5
    return meshes


def _triangle_colours(h: np.ndarray, shade: np.ndarray, isfill: np.ndarray, cmap: str):
    """(colours (#T, 4) RGBA per triangle, the colour map, its Normalize) for the mean
    curvature h (#T,) shaded by ``shade`` (#T,); NaN gets the middle of the range."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    vmin, vmax = _colour_range(h, isfill)
    cm = colormaps[cmap]
    norm = Normalize(vmin, vmax)
    colours = cm(norm(np.where(np.isfinite(h), h, 0.5 * (vmin + vmax))))
    colours[:, :3] *= (0.6 + 0.4 * shade)[:, None]
    return colours, cm, norm


def _draw_curvature_panel(ax, result, tris: np.ndarray, colours: np.ndarray,
                          view: tuple[float, float], bounds: tuple[np.ndarray, np.ndarray]) -> None:
    """Draw the triangles (#T, 3, 3) in their colours (#T, 4) and the hole edges on the 3D
    axes, seen from ``view`` (elevation, azimuth); ``bounds`` (lo, hi) frame an empty plot."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    ax.computed_zorder = False
    # edges in the face colour: no hairline gaps between the triangles
    coll = Poly3DCollection(tris, facecolors=colours, edgecolors=colours, linewidths=0.25, zorder=1)
    ax.add_collection3d(coll)
    for h_ in result.holes:
        for lp in h_.loops:
            for le in lp.edges:
                X = _edge_points(le.edge)
                ax.plot(X[:, 0], X[:, 1], X[:, 2], color="black", lw=2.6, zorder=5, solid_capstyle="round")
    if len(tris):
        V = tris.reshape(-1, 3)
        lo, hi = V.min(axis=0), V.max(axis=0)
    else:
        lo, hi = bounds
    mid, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) or 1.0
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_axis_off()
    ax.set_title("mean curvature of the fill and the faces around the hole\n(hole edges in black)",
                 fontsize=11)


def _draw_colour_bar(fig, cell, cm, norm) -> None:
    """The colour bar of the mean curvature, in the middle of the grid cell ``cell``."""
    from matplotlib.cm import ScalarMappable
    sm = ScalarMappable(norm=norm, cmap=cm)
    cax = fig.add_subplot(cell.subgridspec(3, 1, height_ratios=[0.12, 0.76, 0.12])[1, 0])
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label("mean curvature H (1 / model unit; > 0 convex)", fontsize=9)
    cb.ax.tick_params(labelsize=8)


def _draw_angle_panel(ax2, result) -> None:
    """The normal angle along the hole edges, one colour per loop, against the tolerance."""
    profiles = angle_profiles(result)
    tol = result.report.angle_tolerance
    peak = _plot_profiles(ax2, result, profiles)
    ax2.axhline(tol, color="crimson", ls="--", lw=1.4, label=f"angle tolerance {tol:g}°")
    if peak > 30 * tol:
        ax2.set_yscale("log")
        ax2.set_ylim(max(1e-6, tol * 1e-3), peak * 2.0)
    else:
        ax2.set_ylim(0.0, max(peak, tol) * 1.25)
    ax2.set_xlabel("arc length along the hole's loop (model units; dotted lines: an edge starts)", fontsize=9)
    ax2.set_ylabel("angle between the normals of fill and face (°)", fontsize=9)
    ax2.set_title("normal angle along the hole edges (G1 error)", fontsize=11)
    ax2.grid(True, alpha=0.3)
    ax2.tick_params(labelsize=8)
    if not profiles:
        ax2.text(0.5, 0.5, "no G1 edges (no face across the hole's edges)", ha="center",
                 transform=ax2.transAxes)
    ax2.legend(fontsize=8, loc="upper right", framealpha=0.9)


def _plot_profiles(ax2, result, profiles: list[EdgeProfile]) -> float:
    """Plot the profiles, one colour and one legend entry per (hole, loop), a dotted line
    where each edge starts; returns the largest angle plotted (0 if none)."""
    from matplotlib import colormaps
    keys = sorted({(p.hole, p.loop) for p in profiles})
    palette = colormaps["tab10"]
    peak = 0.0
    for j, key in enumerate(keys):
        colour = palette(j % 10)
        first = True
        for p in (q for q in profiles if (q.hole, q.loop) == key):
            label = None
            if first:
                nedges = sum(1 for q in profiles if (q.hole, q.loop) == key)
                label = (f"hole {key[0]}" + (f" loop {key[1]}" if len(result.holes[key[0]].loops) > 1 else "")
                         + f" ({nedges} edge{'s' if nedges > 1 else ''})")
                first = False
            ax2.plot(p.s, p.angle_deg, color=colour, lw=1.6, label=label)
            ax2.axvline(p.s[0], color=colour, ls=":", lw=1.0, alpha=0.6)
            if np.isfinite(p.angle_deg).any():
                peak = max(peak, float(np.nanmax(p.angle_deg)))
    return peak


# --------------------------------------------------------------------------- zebra

def reflect(view: np.ndarray, N: np.ndarray) -> np.ndarray:
    """The reflected directions r = e - 2 (e . n) n (#V, 3) of the view direction ``view``
    (e, (3,), unit, from the camera towards the surface) at unit normals ``N`` (#V, 3)."""
    e = np.asarray(view, float)
    return e - 2.0 * (N @ e)[:, None] * N


def zebra_phase(N: np.ndarray, cam: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The angle (#V,) in radians, in (-pi, pi], of the reflected view rays about the light lines.

    The light is a set of parallel lines along ``axis`` (3,) at infinity all around the
    shape (a cylindrical environment map): a ray r sees the line at its angle about the
    axis, measured from ``cam`` (3,), the unit direction towards the (orthographic) camera,
    which must be perpendicular to ``axis``.  A face turned towards the camera reflects it
    back (angle 0); turning the normal by a about ``axis`` turns the ray by 2a.

    Args:
        N: (#V, 3) unit normals.
        cam: (3,) unit direction from the surface towards the camera.
        axis: (3,) unit direction of the light lines.
    """
    cam = np.asarray(cam, float)
    axis = np.asarray(axis, float)
    r = reflect(-cam, N)
    up = np.cross(axis, cam)
    return np.arctan2(r @ up, r @ cam)


def zebra_axis(N: np.ndarray, cam: np.ndarray, right: np.ndarray, up: np.ndarray,
               steps: int = 36) -> np.ndarray:
    """The unit direction (3,) of the light lines, perpendicular to the unit direction
    towards the camera ``cam`` (3,): of ``steps`` directions turning from the picture's
    ``right`` (3,) to its ``up`` (3,), the one whose poles (the rays along the lines, where
    the stripes meet) are farthest from the rays reflected at the fill's unit normals
    ``N`` (#V, 3); horizontal if ``N`` is empty."""
    if len(N) == 0:
        return right
    r = reflect(-np.asarray(cam, float), N)
    best, best_score = right, math.inf
    for k in range(steps):
        t = math.pi * k / steps
        axis = math.cos(t) * right + math.sin(t) * up
        score = float(np.abs(r @ axis).max()) + 1e-3 * math.sin(t) ** 2  # ties: horizontal
        if score < best_score:
            best, best_score = axis, score
    return best


def stripe(phase: np.ndarray, periods: int, sharpness: float | np.ndarray = 4.0) -> np.ndarray:
    """Zebra brightness (shape of ``phase``) in [0, 1]: ``periods`` light and dark pairs per
    turn of the angle ``phase`` (radians), 0.5 + 0.5 tanh(s sin(periods phase)) scaled to
    reach 0 and 1; ``sharpness`` s (a number or per value) 0 gives a sine, large a square wave."""
    s = np.maximum(np.asarray(sharpness, float), 1e-6)
    return 0.5 + 0.5 * np.tanh(s * np.sin(periods * np.asarray(phase))) / np.tanh(s)


def _zebra_periods(phase: np.ndarray, stripes: float) -> int:
    """Light and dark pairs per turn so that about ``stripes`` pairs cross the angles
    ``phase`` (#V,) of the fill (at least a sixth of a turn counted as their spread)."""
    if len(phase) == 0:
        return max(1, round(stripes))
    # unwrapped about the mean direction: the spread of a fill seen across the cut at +-pi
    mid = math.atan2(float(np.sin(phase).mean()), float(np.cos(phase).mean()))
    d = np.angle(np.exp(1j * (phase - mid)))
    lo, hi = np.percentile(d, [2.0, 98.0])
    spread = max(float(hi - lo), math.pi / 3)
    return max(1, round(stripes * 2 * math.pi / spread))


def _fade(phase: np.ndarray, periods: int, V: np.ndarray, F: np.ndarray,
          screen: tuple[np.ndarray, np.ndarray, float]) -> np.ndarray:
    """How far (#V,) in [0, 1] to fade the stripes ``periods`` sin(phase) (phase (#V,),
    radians) on the mesh F (#F, 3) into V (#V, 3) to grey: 1 where a period is under about
    three pixels on the screen ``(right (3,), up (3,), pixel size in model units)``
    (grazing views and the poles, where they would alias), smoothed over the mesh."""
    right, up, pixel = screen
    T = np.stack([V @ right, V @ up], axis=1)[F]                         # (#F, 3, 2)
    size = np.linalg.norm(T - np.roll(T, 1, axis=1), axis=2).max(axis=1) / pixel   # pixels
    d = np.angle(np.exp(1j * (phase[F] - phase[F[:, :1]])))             # unwrapped, (#F, 3)
    turns = periods * (d.max(axis=1) - d.min(axis=1)) / (2 * math.pi)   # periods across
    per_pixel = np.zeros(len(V))
    np.maximum.at(per_pixel, F.ravel(), np.repeat(turns / np.maximum(size, 1e-9), 3))
    return _smoothed(np.clip((per_pixel - 1 / 4) / (1 / 3 - 1 / 4), 0.0, 1.0), F)


def _smoothed(x: np.ndarray, F: np.ndarray, passes: int = 3) -> np.ndarray:
    """Per-vertex values x (#V,) averaged ``passes`` times over the triangles F (#F, 3)
    around each vertex (vertices in no triangle keep theirs)."""
    count = np.bincount(F.ravel(), minlength=len(x)).astype(float)
    for _ in range(passes):
        acc = np.bincount(F.ravel(), weights=np.repeat(x[F].mean(axis=1), 3), minlength=len(x))
        x = np.where(count > 0, acc / np.maximum(count, 1.0), x)
    return x


def plot_zebra(result, path, *, title: str | None = None, dpi: int = 110,
               size: Sequence[float] = ZEBRA_SIZE, max_triangles: int = ZEBRA_MAX_TRIANGLES,
               stripes: float = ZEBRA_STRIPES) -> Path:
    """Draw the zebra (reflection lines) of a fill and the faces around its hole into a PNG.

    The surface reflects a set of parallel light lines at infinity towards an orthographic
    camera (the curvature picture's): each face is meshed finely, the reflected ray is
    computed from the normals of the face's own surface at the mesh vertices, and the
    stripe brightness is interpolated over the triangles (Gouraud).  Across a hole edge,
    stripes that break show a gap or a crease (G0), stripes that meet with a kink show
    tangent planes that agree (G1), stripes that run on smoothly show curvature that
    agrees too (G2).  The hole's edges are thin red lines.

    Args:
        result: a :class:`~cq_biharmonic.FillResult`.
        path: the PNG to write.
        title: the figure's title (default: "biharmonic fill", or "fill: the analytic
            surface the boundary lies on" where every hole was filled so).
        dpi, size: resolution and size in inches of the picture.
        max_triangles: coarser meshes above this many triangles.
        stripes: about how many dark stripes cross the fill (each with a light one).

    Returns:
        The path written.

    Raises:
        FillError: matplotlib is missing, or the file cannot be written.
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import TriMesh
    from matplotlib.figure import Figure
    from matplotlib.tri import Triangulation

    shape = _topods(result.shape)
    fills, adj = _neighbourhood(result, shape)
    lo_b, hi_b, diag = _hole_bounds(result)
    centre = 0.5 * (lo_b + hi_b)
    radius = 0.5 * diag * 1.5
    meshes = _curvature_meshes(fills, adj, diag, (centre, radius), max_triangles,
                               edge_len=diag / 90.0, fill_edge_len=diag / 110.0, passes=24)
    _, azim, cam = _view(meshes)
    a = math.radians(azim)
    right = np.array([-math.sin(a), math.cos(a), 0.0])           # the picture's x and y
    up = np.cross(cam, right)
    fill_normals = [m.N[np.unique(m.F[_kept(m, centre, radius, cam)[0]])] for m in meshes if m.fill]
    axis = zebra_axis(np.vstack(fill_normals) if fill_normals else np.empty((0, 3)), cam, right, up)
    box = (0.02, 0.02, 0.96, 0.84)                                # the axes, figure fractions
    V = np.vstack([m.V for m in meshes]) if meshes else np.vstack([lo_b, hi_b])
    lo, hi = np.array([V @ right, V @ up]).min(axis=1), np.array([V @ right, V @ up]).max(axis=1)
    pixel = float(max((hi - lo) / (np.array(box[2:]) * np.array(size) * dpi)))  # model units
    tris, colours = _zebra_triangles(meshes, centre, radius, cam, axis, stripes, (right, up, pixel))

    fig = Figure(figsize=tuple(size), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes(box)
    XY = np.stack([tris @ right, tris @ up], axis=-1).reshape(-1, 2)   # (3 #T, 2)
    if len(XY):
        ax.add_collection(TriMesh(Triangulation(XY[:, 0], XY[:, 1], np.arange(len(XY)).reshape(-1, 3)),
                                  facecolors=colours.reshape(-1, 4), antialiased=False))
        lo, hi = XY.min(axis=0), XY.max(axis=0)
    for h_ in result.holes:
        for lp in h_.loops:
            for le in lp.edges:
                X = _edge_points(le.edge)
                ax.plot(X @ right, X @ up, color="red", lw=1.2, solid_capstyle="round")
    pad = 0.03 * float(np.max(hi - lo)) or 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title("reflection of parallel light lines; hole edges in red\n"
                 "across an edge, stripes that break: G0, kink: G1, run on smoothly: G2", fontsize=9)
    fig.suptitle(_figure_title(result.report, f"{title or _head(result)}: zebra", sep="\n"),
                 fontsize=10.5)
    return _save_png(fig, path, dpi)


def _zebra_triangles(meshes: list[CurvatureMesh], centre: np.ndarray, radius: float,
                     cam: np.ndarray, axis: np.ndarray, stripes: float,
                     screen: tuple[np.ndarray, np.ndarray, float] | None = None):
    """(triangles (#T, 3, 3), RGBA colours of their corners (#T, 3, 4)) of the zebra: the
    triangles :func:`_crop` keeps, back to front, split where a stripe is narrow for them;
    light stripes white (faintly blue on the fills), dark ones near black, lightly shaded.
    With ``screen`` (the picture's right and up (3,) and a pixel's size in model units),
    stripes narrower than about three pixels fade to grey."""
    kept = [(m, _kept(m, centre, radius, cam)[0]) for m in meshes]
    fill_phase = [zebra_phase(m.N[np.unique(m.F[k])], cam, axis) for m, k in kept if m.fill]
    periods = _zebra_periods(np.concatenate(fill_phase) if fill_phase else np.empty(0), stripes)
    light = _light(cam)
    dark = np.array([0.05, 0.05, 0.07])
    tris, colours = [], []
    for m, keep in kept:
        phase = zebra_phase(m.N, cam, axis)
        fade = np.zeros(len(m.V)) if screen is None else _fade(phase, periods, m.V, m.F, screen)
        F = m.F[keep]
        d = np.angle(np.exp(1j * (phase[F] - phase[F[:, :1]])))         # unwrapped per triangle
        T, N, P, G = _split_soup(m.V[F], m.N[F], phase[F][:, :1] + d, fade[F], periods)
        b = stripe(P, periods, 6.0) * (1 - G) + 0.5 * G                     # (#T, 3)
        n = N / np.maximum(np.linalg.norm(N, axis=2, keepdims=True), 1e-300)
        shade = 0.82 + 0.18 * np.abs(n @ light)
        white = np.array([0.90, 0.94, 1.0]) if m.fill else np.array([1.0, 1.0, 1.0])
        rgb = (dark + b[..., None] * (white - dark)) * shade[..., None]
        tris.append(T)
        colours.append(np.concatenate([rgb, np.ones(rgb.shape[:2] + (1,))], axis=2))
    if not tris:
        return np.empty((0, 3, 3)), np.empty((0, 3, 4))
    T, C = np.concatenate(tris), np.concatenate(colours)
    order = np.argsort(T.mean(axis=1) @ cam)                              # far first
    return T[order], C[order]


def _split_soup(T: np.ndarray, N: np.ndarray, P: np.ndarray, G: np.ndarray, periods: int,
                max_turns: float = 0.08, levels: int = 3):
    """Split triangles (corners T (#T, 3, 3), normals N (#T, 3, 3), unwrapped angles P (#T, 3),
    fades G (#T, 3)) in four, up to ``levels`` times, while the stripes ``periods`` sin(P)
    turn by more than ``max_turns`` of a period across one; the midpoints' values are the
    corners' means (normals not renormalised).  Linear interpolation of the angle is
    closer than of the brightness: the stripes stay sharp on triangles the surface
    mesh left too big for them.  Returns the four arrays of the split triangles."""
    for _ in range(levels):
        big = periods * (P.max(axis=1) - P.min(axis=1)) / (2 * math.pi) > max_turns
        if not big.any():
            break
        parts = []
        for X in (T, N, P, G):
            x = X[big]
            a, b, c = x[:, 0], x[:, 1], x[:, 2]
            ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
            sub = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
            parts.append(np.concatenate([X[~big], sub]))
        T, N, P, G = parts
    return T, N, P, G


def _head(result) -> str:
    """The default title: "biharmonic fill", or what the holes were filled with where every
    one was filled with the analytic surface its boundary lies on (core.analytic)."""
    holes = getattr(result, "holes", None) or []
    if holes and all(getattr(h, "domain_method", "") == "analytic" for h in holes):
        return "fill: the analytic surface" + ("s" if len(holes) > 1 else "") + " the boundary lies on"
    return "biharmonic fill"


def _figure_title(rep, title: str | None, sep: str = " — ") -> str:
    """The figure's title: ``title`` (or "biharmonic fill"), ``sep`` and the report's summary."""
    head = title or "biharmonic fill"
    return (f"{head}{sep}max gap {rep.max_gap:.1e} (tolerance {rep.tolerance:.0e}), max normal angle "
            f"{rep.max_angle_deg:.4f}° (tolerance {rep.angle_tolerance:g}°); "
            f"{'closed' if rep.closed else 'open'}, {'valid' if rep.valid else 'INVALID'}")


def _save_png(fig, path, dpi: int) -> Path:
    """Write the figure to ``path`` as PNG; an OSError becomes a :class:`FillError`."""
    out = Path(path)
    try:
        fig.savefig(out, format="png", dpi=dpi)
    except OSError as e:
        raise FillError(f"{out}: cannot write the picture ({e.strerror or e})") from None
    return out
