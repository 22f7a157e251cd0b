"""The hole filler's front end: one hole's loops of OCCT edges to a trimmed B-spline face.

    loops (occt.loops) -> edge samples and ribbons (occt.ribbons) -> BoundaryLoop per loop
    -> core Patch (domain, mesh, sides, (s_i, h_i), solver) -> SideRibbon per side
    -> u0, d0 and the solve -> pcurves and fit rows -> core fit -> trimmed face (occt.face)

This module only samples the edges, says what the core needs to know of them
(:mod:`cq_biharmonic.core.boundary`) and builds the face; the stages themselves are
the core's.  Every edge is sampled at the fit's density (``fit_density`` samples per
mesh segment, check points between them); every ``fit_density``-th sample is a
boundary vertex of the mesh.  The cross-boundary derivative is the face's cross
direction, scaled so the patch is isometric to its domain at the boundary
(``tension`` times that); G0 edges take the harmonic extension's.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from ..core.analytic import Analytic, fit_analytic, signed_area
from ..core.boundary import BoundaryLoop, Interior, SideRibbon
from ..core.domain import Domain, develop_fine, flatten, inside
from ..core.fit import CURVATURE_TOL, Curve, FitOptions, FitReport, interpolate_curve
from ..core.locate import closest_points, smooth_track
from ..core.operators import triangle_areas
from ..core.patch import BoundaryRows, Patch
from ..core.reference import Reference
from ..errors import FillError
from .face import (
    EdgeFigures,
    ThroughFigures,
    analytic_surface,
    bspline_curve2d,
    bspline_surface,
    drop_pcurves,
    loops_size,
    make_face,
    measure_edges,
    measure_points,
    same_surface,
    settle_tolerances,
    valid_shape,
)
from .loops import Loop
from .permits import Permits
from .permits import measure as measure_permits
from .ribbons import (
    EdgeRibbon,
    arc_lengths,
    curvature_breaks,
    curve_breaks,
    edge_parameters,
    edge_points,
    is_ribbon_edge,
    sample_edge,
    shape_tensors,
    smooth_speed,
)


@dataclass
class Options:
    """What the caller can set (validated by :func:`cq_biharmonic.app.api.fill_holes`).

    Attributes:
        continuity: "G1" or "G0" for every edge, or per edge index overrides in ``per_edge``.
        tension: scale of the cross-boundary derivatives (1 = isometric to the domain).
        tolerance: largest allowed gap between an edge and the fill (model units).
        angle_tolerance: largest allowed normal angle along G1 edges (degrees).
        resolution: about how many vertices the domain mesh has.
        domain: "auto", "project", "develop", "rectangle" or "polygon" (see
            :mod:`cq_biharmonic.core.domain`).
        cross: "auto", "perpendicular" or "own" (see :func:`cq_biharmonic.app.api.fill_holes`).
        max_refinements: knot refinements the fit may take.
        reference: "quadric": the patch and its fit work relative to the quadric best
            fitting the boundary data (see :mod:`cq_biharmonic.core.reference`); "none":
            relative to the domain's plane, as the paper's patch.
        auto_g2: whether continuity "auto" may choose G2 (False: its creases G0 and the
            rest G1; the retry of a G2 fill that missed, ``app.api._auto_fallback``).
    """
    continuity: str = "G1"
    per_edge: dict = field(default_factory=dict)
    tension: float = 1.0
    tolerance: float = 1e-6
    angle_tolerance: float = 0.01
    resolution: int = 1500
    domain: str = "auto"
    cross: str = "auto"
    max_refinements: int = 2
    fit_density: int = 5
    reference: str = "quadric"
    auto_g2: bool = True


@dataclass
class HoleFill:
    """One filled hole: the face and the figures of every stage (``mesh_vertices`` 0,
    ``domain_method`` "analytic" and ``fit`` the face's own gap and angle for a hole
    filled with an analytic surface)."""
    face: object
    loops: list[Loop]
    figures: list[EdgeFigures]
    fit: FitReport
    mesh_vertices: int
    domain_method: str
    notes: list[str]
    through: list[ThroughFigures] = field(default_factory=list)
    permits: Permits | None = None
    inner_fold: tuple[float, np.ndarray] = (0.0, np.zeros(3))
    #: BRepCheck found the face valid on its own, its geometry as it is assembled (an
    #: analytic fill, checked before it was kept): the solid's check skips it.
    checked: bool = False


def _continuity(le, opts: Options) -> str:
    """What edge ``le`` gets: its own entry in ``per_edge`` or ``continuity``; G0 without
    a face or normals (nothing to be tangent to), G1 for G2 without a face (a curvature
    needs the face's surface)."""
    c = opts.per_edge.get(le.index, opts.continuity)
    if le.face is None and le.normals is None:
        return "G0"
    return "G1" if c == "G2" and le.face is None else c


def _tangent(le, opts: Options) -> bool:
    """Whether the fill must meet the neighbour's tangent plane along ``le`` (G1 or G2)."""
    return _continuity(le, opts) != "G0"


#: Sub-intervals per fit-sample interval of the pcurve of a curve whose speed varies.
PCURVE_DENSITY = 4
#: ... halved where the cubic misses the domain map (see :func:`_pcurve_spline`) at most
#: this many times, to within PCURVE_GAP times the tolerance.
PCURVE_HALVINGS = 3


def _pcurve_spline(le, t: np.ndarray, P: np.ndarray, kinks: list[int],
                   uv_of: Callable[[np.ndarray], np.ndarray] | None = None, target: float = 0.0):
    """The pcurve of one edge in its own parameter: a spline p(t) with p(t_j) = P_j
    (increasing t (#m,), domain points P (#m,2)).

    The domain map is smooth along the edge, but a cubic through the fit samples
    is not accurate enough for the gap tolerance on strongly curved edges (a
    circle at 60 samples misses by 3e-6 of its radius), so the samples are
    interpolated by a quintic: in t itself for lines, circles and ellipses; for
    other curves, whose parameter can run at very uneven speed (intersection
    curves) and whose curvature may jump at their knots, a cubic in t with C0
    joins allowed at the curve's C1 knots (``kinks``, sample indices) through
    points PCURVE_DENSITY times denser: the domain map's own values there where
    it has a closed form (``uv_of``: parameters (#d,) to domain points (#d,2), a
    projection), else a quintic through P in arc length, one per piece between the
    kinks (:func:`_piecewise`).  A quintic in arc length across a knot misses
    where the curvature jumps there (5.6e-4 of a span on a lofted mouse's top
    edge; 7e-4 on the mouse's rim, a knot one sample from the edge's end, too
    near for a quintic piece of its own), and the fit then cannot meet both the
    sample and its domain point.

    target: with ``uv_of``, the cubic is checked halfway between its nodes against the
    domain map and its intervals that miss by more than this (domain units, a distance
    of 0 checks nothing) are halved, at most PCURVE_HALVINGS times: near the knots of
    the mouse's top edges (degree-12 curves whose speed changes fast just before a knot)
    the cubic at four nodes per sample missed its domain map by up to 7e-6, and the fill,
    laid on this pcurve, missed its edge by as much along the edge."""
    if len(t) < 6 or smooth_speed(le):
        return interpolate_curve(t, P, k=5, breaks=kinks)
    q = PCURVE_DENSITY
    frac = np.arange(q) / q
    td = np.concatenate(((t[:-1, None] + frac * np.diff(t)[:, None]).ravel(), t[-1:]))
    if uv_of is not None:
        Pd = uv_of(td)
    else:
        sd = arc_lengths(le, td)
        Pd = _piecewise(sd[::q], P, sd, kinks, _c1_kinks(le, t, kinks))
    Pd[::q] = P
    spl = interpolate_curve(td, Pd, k=3, breaks=[q * j for j in kinks])
    if uv_of is None or target <= 0:
        return spl
    tk = t[kinks] if kinks else np.zeros(0)
    for _ in range(PCURVE_HALVINGS):
        mid = 0.5 * (td[:-1] + td[1:])
        Pm = uv_of(mid)
        bad = np.linalg.norm(spl(mid) - Pm, axis=1) > target
        if not bad.any():
            break
        td, Pd = np.concatenate((td, mid[bad])), np.vstack((Pd, Pm[bad]))
        o = np.argsort(td)
        td, Pd = td[o], Pd[o]
        spl = interpolate_curve(td, Pd, k=3, breaks=[int(j) for j in np.searchsorted(td, tk)])
    return spl


def _piecewise(s: np.ndarray, P: np.ndarray, x: np.ndarray, kinks: list[int],
               smooth: set[int] | frozenset[int] = frozenset()) -> np.ndarray:
    """Points P (#n,d) at increasing s (#n,) evaluated at x (#x,) (within s' range): a
    not-a-knot quintic per piece between the samples ``kinks`` (indices: the curve's
    knots where it is C1 or less, its curvature or tangent may jump there).  A piece of
    fewer than 6 samples (a knot near the edge's end) is the polynomial through its
    samples, with the slope of its neighbour's quintic where they meet at a knot in
    ``smooth`` (where the curve is C1; at a C0 knot its tangent may turn)."""
    from scipy.interpolate import BSpline, make_interp_spline
    cuts = [0] + sorted({j for j in kinks if 0 < j < len(s) - 1}) + [len(s) - 1]
    pieces = list(zip(cuts[:-1], cuts[1:]))
    out = np.empty((len(x), P.shape[1]))
    long: dict[int, BSpline] = {}
    for a, b in pieces:
        if b - a + 1 >= 6:
            long[a] = long[b] = spl = make_interp_spline(s[a:b + 1], P[a:b + 1], k=5)
            sel = (x >= s[a]) & (x <= s[b])
            out[sel] = spl(x[sel])
    for a, b in pieces:
        if b - a + 1 >= 6:
            continue
        c, w = s[a], max(s[b] - s[a], 1e-300)       # the piece's own scale
        rows, rhs = [], []
        for j in range(a, b + 1):
            rows.append([((s[j] - c) / w) ** i for i in range(7)])
            rhs.append(P[j])
        for j in (a, b):                             # the neighbour's slope at a shared knot
            if j in long and j in smooth:
                u = (s[j] - c) / w
                rows.append([i * u ** (i - 1) / w if i else 0.0 for i in range(7)])
                rhs.append(long[j](s[j], 1))
        deg = len(rows) - 1
        coef = np.linalg.solve(np.array(rows)[:, :deg + 1], np.array(rhs))
        sel = (x >= s[a]) & (x <= s[b])
        u = (x[sel] - c) / w
        out[sel] = np.vander(u, deg + 1, increasing=True) @ coef
    return out


def _c1_kinks(le, t: np.ndarray, kinks: list[int]) -> set[int]:
    """Those of the samples ``kinks`` (indices into t) at which the edge's B-spline curve
    is C1 (a knot of multiplicity degree - 1), not C0 (multiplicity degree or more)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAbs import GeomAbs_BSplineCurve
    crv = BRepAdaptor_Curve(le.edge)
    if not kinks or crv.GetType() != GeomAbs_BSplineCurve:
        return set(kinks)
    b = crv.BSpline()
    c0 = np.array([b.Knot(i) for i in range(1, b.NbKnots() + 1) if b.Multiplicity(i) >= b.Degree()])
    eps = 1e-9 * max(1.0, float(np.ptp(t)))
    return {j for j in kinks if not len(c0) or np.abs(c0 - t[j]).min() > eps}


def _same_face(a, b) -> bool:
    return a is None and b is None or (a is not None and b is not None and a.IsSame(b))


@dataclass
class Through:
    """A point or a curve inside the hole that the fill must pass through.

    Attributes:
        point: (3,) the point (model units), or None for a curve.
        normal: (3,) the fill's unit normal wanted at the point (its sign is free), or None.
        edges: a curve's edges, head to tail (``TopoDS_Edge``; a REVERSED one runs from
            its last parameter to its first), or None for a point.
        label: how messages name it, e.g. "point 0 at (1, 2, 3)".
    """
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    edges: list | None = None
    label: str = "constraint"


def _curve_samples(edges: list, count: int) -> np.ndarray:
    """(#count,3) points on the chain of ``edges`` at about uniform arc length, each on
    the curve itself (its parameter found on a dense polyline, then evaluated)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_REVERSED
    pieces = []
    for e in edges:
        c = BRepAdaptor_Curve(e)
        t = np.linspace(c.FirstParameter(), c.LastParameter(), 257)
        if e.Orientation() == TopAbs_REVERSED:
            t = t[::-1]
        P = np.array([[q.X(), q.Y(), q.Z()] for q in map(c.Value, t.tolist())])
        pieces.append((c, t, np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))))))
    ends = np.cumsum([0.0] + [p[2][-1] for p in pieces])
    out = []
    for s in np.linspace(0.0, ends[-1], count):
        k = min(int(np.searchsorted(ends, s, side="right")) - 1, len(pieces) - 1)
        c, t, ell = pieces[k]
        q = c.Value(float(np.interp(s - ends[k], ell, t)))
        out.append((q.X(), q.Y(), q.Z()))
    return np.array(out)


def _domain_margin(core: Patch, uv: np.ndarray) -> np.ndarray:
    """(#p,) signed distance of domain points uv (#p,2) from the domain's boundary
    (positive inside), over the mesh's boundary polygons."""
    dom, d = core.domain.loops, np.full(len(uv), np.inf)
    inner = np.ones(len(uv), bool)
    for k, P in enumerate(dom):
        a, b = P, np.roll(P, -1, axis=0)
        ab = b - a
        t = np.clip((((uv[:, None, :] - a) * ab).sum(2)) / np.maximum((ab * ab).sum(1), 1e-300), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(uv[:, None, :] - (a + t[..., None] * ab), axis=2).min(1))
        ins = inside(P, uv)
        inner &= ins if k == 0 else ~ins
    return np.where(inner, d, -d)


def _interior(core: Patch, U: np.ndarray, through: list[Through], hb: float, step: int) -> Interior:
    """Where the constraints lie over the domain (their nearest points on the fill ``U``
    without them), checked to be inside it, at least a mesh spacing from its boundary."""
    mesh = core.mesh
    h = math.sqrt(2.0 * float(triangle_areas(mesh.V, mesh.F).sum()) / len(mesh.V))
    pts, pN, curves = [], [], []
    for c in through:
        X = c.point[None, :] if c.point is not None else _curve_samples(c.edges, step * max(2, round(
            _polyline_length(_curve_samples(c.edges, 64)) / hb)) + 1)
        uv, _, _ = closest_points(mesh.V, mesh.F, U, X)
        margin = _domain_margin(core, uv)
        if margin.min() < 0.5 * h:
            j = int(np.argmin(margin))
            raise FillError(
                f"{c.label} lies outside the hole (or on its edge): its point ({X[j, 0]:.6g}, {X[j, 1]:.6g}, "
                f"{X[j, 2]:.6g}) is nearest to the fill at its boundary; a point or curve the fill passes "
                "through must lie over the inside of the hole, clear of its edges")
        if c.point is not None:
            pts.append((uv[0], X[0]))
            n = np.full(3, np.nan) if c.normal is None else np.asarray(c.normal, float)
            pN.append(n / np.linalg.norm(n) if c.normal is not None else n)
        else:
            # a smooth track over the domain (about one span per four mesh segments)
            curves.append((smooth_track(uv, max(1, (len(X) - 1) // (4 * step))), X))
    held = np.vstack([p[0] for p in pts] + [uv[::step] for uv, _ in curves])
    gaps = np.linalg.norm(held[:, None] - held[None], axis=2)
    np.fill_diagonal(gaps, np.inf)
    if gaps.min() < 0.25 * h:
        raise FillError("two points or curves the fill passes through come closer than the mesh spacing "
                        f"({gaps.min():.3g} in the domain); they must not touch or cross: merge or separate them")
    return Interior(np.array([p[0] for p in pts]).reshape(-1, 2), np.array([p[1] for p in pts]).reshape(-1, 3),
                    np.array(pN).reshape(-1, 3), curves, step)


def _polyline_length(X: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(X, axis=0), axis=1).sum())


@dataclass
class _Samples:
    """Every edge of every loop sampled at the fit's density.

    ribs: per loop, per edge, its EdgeRibbon at 2 * fit_density * m + 1 parameters
    (even ones fit samples, odd ones check points); segs: per loop, per edge, its
    number m of mesh segments; kinks: per loop, per edge, fit-sample indices on the
    curve's C1 breaks; offsets: the edges' largest distances from their faces at these
    samples, by shape index, measured once (:func:`~cq_biharmonic.occt.permits.measure`
    fills it; the samples are not moved before, :func:`_mend_corners` comes after)."""
    ribs: list[list[EdgeRibbon]]
    segs: list[list[int]]
    kinks: list[list[list[int]]]
    offsets: dict[int, float] = field(default_factory=dict)


def _segments(loops: list[Loop], opts: Options) -> list[list[int]]:
    """Per loop, per edge its number of mesh segments: about 3.5 sqrt(resolution) around
    the hole, split among the edges by length (at least 2 per edge, 3 on a lone edge)."""
    lengths = [[le.length() for le in lp.edges] for lp in loops]
    total = sum(map(sum, lengths))
    hb = total / max(24, int(3.5 * math.sqrt(opts.resolution)))
    return [[max(2 if len(lp.edges) > 1 else 3, int(round(L / hb))) for L in ls] for lp, ls in zip(loops, lengths)]


def _sample(loops: list[Loop], opts: Options) -> _Samples:
    """Sample every edge: 2 fit_density samples per mesh segment (:func:`_segments`)."""
    sub = opts.fit_density
    out = _Samples([], [], [])
    for lp, ms in zip(loops, _segments(loops, opts)):
        rl, fl, kl = [], [], []
        for le, m in zip(lp.edges, ms):
            fl.append(m)
            t, on = edge_parameters(le, 2 * sub * m, snap_every=2)
            own = opts.cross == "own" or (opts.cross == "auto" and is_ribbon_edge(le))
            # the face's curvature from the same evaluations where the edge may be G2
            second = opts.per_edge.get(le.index, opts.continuity) in ("G2", "AUTO")
            rl.append(sample_edge(le, t, own=own, second=second))
            kl.append([j // 2 for j in on])
        out.ribs.append(rl)
        out.segs.append(fl)
        out.kinks.append(kl)
    return out


def _boundary_loops(loops: list[Loop], smp: _Samples, opts: Options) -> list[BoundaryLoop]:
    """What the core needs of each loop: the fit samples (each edge's last one belongs
    to the next edge) for the domain, with the neighbours' normals only where the fill
    must meet them (G1); every fit_density-th sample a mesh vertex; the loop's corners."""
    sub = opts.fit_density
    out = []
    for lp, rl, ms in zip(loops, smp.ribs, smp.segs):
        X = np.vstack([r.X[0:-1:2] for r in rl])
        N = np.vstack([r.N[0:-1:2] if _tangent(le, opts) else np.full_like(r.N[0:-1:2], np.nan)
                       for le, r in zip(lp.edges, rl)])
        pos, starts_edge, off = [], [], 0
        for m in ms:
            starts_edge.append(len(pos))
            pos += list(off + sub * np.arange(m))
            off += sub * m
        vertices = np.array(pos)
        out.append(BoundaryLoop(X, N, vertices, X[vertices], [starts_edge[c] for c in lp.corners]))
    return out


@dataclass
class _EdgeCurves:
    """Per edge its pcurve (OCCT, by edge index) and the spline behind it (per loop,
    per edge), the fit's boundary rows and the points the face is measured at."""
    pcurves: dict
    splines: list[list[Curve]]
    rows: BoundaryRows
    check_samples: list
    junctions: list = field(default_factory=list)
    permitted: dict = field(default_factory=dict)
    zones: list = field(default_factory=list)
    seams: list = field(default_factory=list)


#: A domain narrower than this fraction of its boundary's mesh spacing (width 2 area /
#: perimeter) leaves no room for a mesh vertex inside (see :func:`_refuse_sliver`): a
#: twisted loft's rounded corner of radius 0.2 (0.27 wide in its domain, 0.6 of the
#: spacing) failed so at resolution 1500 ("too coarse near its boundary point") and
#: filled at 3000.
SLIVER = 0.75
#: ... and the resolution named is this factor times the spacing's ratio to the width,
#: squared, times the resolution asked (the corner: 6100; the tests' slot 0.1 wide fills
#: within the bars at the 12100 named).
SLIVER_ROOM = 1.2
#: The largest ``resolution`` (domain mesh vertices per hole; the API refuses more, and
#: past it :func:`_refuse_sliver` calls a narrow hole a sliver).  At 200k vertices a fill
#: takes about a minute and 2 GB of memory (the factorised mixed system and the fit);
#: more is refused rather than risk exhausting memory.
MAX_RESOLUTION = 200_000


def _refuse_sliver(loops: list[Loop], smp: _Samples, dom: Domain, opts: Options) -> None:
    """Raise FillError when the domain is too narrow for the mesh: its width (2 area /
    perimeter, a long strip's width) below SLIVER times the spacing of the mesh's
    boundary vertices, so the triangulation has no vertex inside to carry the fill's
    slope across the edges.  The message says how narrow, which edge is the shortest,
    and the resolution that gives the mesh room, or, past the cap, that the face is a
    sliver to merge away (the exhaust's B-spline face 0.2 wide and 519 long would need
    3.1e6 vertices)."""
    P = [np.asarray(Q, float) for Q in dom.loops]
    area = abs(signed_area(P[0])) - sum(abs(signed_area(Q)) for Q in P[1:])
    perimeter = sum(float(np.linalg.norm(np.roll(Q, -1, axis=0) - Q, axis=1).sum()) for Q in P)
    spacing = perimeter / max(1, sum(map(sum, smp.segs)))
    width = 2.0 * area / max(perimeter, 1e-300)
    if width >= SLIVER * spacing:
        return
    short = min((le for lp in loops for le in lp.edges), key=lambda le: le.length())
    X = edge_points(short, np.array([0.5 * sum(short.range)]))[0]
    need = opts.resolution * (SLIVER_ROOM * spacing / max(width, 1e-300)) ** 2
    what = (f"the hole is about {width:.3g} wide and {0.5 * perimeter:.4g} long (its shortest edge, edge "
            f"{short.index} through ({X[0]:.6g}, {X[1]:.6g}, {X[2]:.6g}), is {short.length():.3g} long): "
            f"narrower than the spacing of the fill's mesh along its edges ({spacing:.3g} at "
            f"resolution={opts.resolution}), which leaves no mesh vertex inside it")
    if need <= MAX_RESOLUTION:
        raise FillError(f"{what}; try resolution={100 * math.ceil(need / 100)}")
    raise FillError(
        f"{what}, and no resolution up to {MAX_RESOLUTION} gives it room (it would need about "
        f"{need:.2g} vertices): a sliver.  A face this narrow is usually a modelling leftover: merge it into a "
        "neighbouring face (OCCT's ShapeUpgrade_UnifySameDomain), or remove it together with a neighbour and "
        "fill the larger hole")


def _domain(loops: list[Loop], smp: _Samples, bloops: list[BoundaryLoop], opts: Options) -> Domain:
    """The hole's domain as the core maps it (:func:`cq_biharmonic.core.domain.flatten`
    of the loops' samples); a development at every fit sample where it is developed
    (:func:`cq_biharmonic.core.domain.develop_fine`), so the samples between the domain's
    points lie where the development puts them."""
    corners = [np.asarray(lp.vertices)[list(lp.corners)] for lp in bloops]
    dom = flatten([lp.X for lp in bloops], [lp.N for lp in bloops], opts.domain, corners)
    if dom.method != "develop":
        return dom
    X = [np.vstack([r.X[:-1] for r in rl]) for rl in smp.ribs]
    N = [np.vstack([r.N[:-1] if _tangent(le, opts) else np.full_like(r.N[:-1], np.nan)
                    for le, r in zip(lp.edges, rl)]) for lp, rl in zip(loops, smp.ribs)]
    fine = develop_fine(X, N)
    return dom if fine is None else fine


def _edge_curves(loops: list[Loop], smp: _Samples, dom: Domain, opts: Options,
                 permits: Permits | None = None) -> _EdgeCurves:
    """The pcurves (a spline per edge in its own parameter through its domain points),
    the fit rows at every sample (the odd ones placed by the pcurve), and check points
    between them, at the edges' ends and near them (END_CHECKS), where two edges' data
    meet (the check rows mended at corners as the samples are, by ``permits``)."""
    pcurves, splines, check = {}, [], []
    kinks_uv: list[np.ndarray] = []
    ends: list[_EdgeEnd] = []
    rows: dict[str, list] = {k: [] for k in ("uv", "X", "N", "cuv", "cX", "cN", "W", "tau", "T")}

    def mended(le, X: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if permits is None:
            return X, N
        return permits.points(le.index, X), permits.normals(le.index, X, N)
    for li, (lp, rl) in enumerate(zip(loops, smp.ribs)):
        P = dom.loops[li]
        F = None if dom.fine is None else dom.fine[li]
        off, row = 0, []
        for ei, (le, r, kk) in enumerate(zip(lp.edges, rl, smp.kinks[li])):
            m = (len(r.t) - 1) // 2
            if F is None:       # the spline places the samples between the domain's points
                pts = P[(off + np.arange(m + 1)) % len(P)]
                tt = r.t[0::2]
            else:               # the development has them all
                pts = F[(2 * off + np.arange(2 * m + 1)) % len(F)]
                tt = r.t
                kk = [2 * j for j in kk]
            order = np.argsort(tt)
            kk = [len(tt) - 1 - j for j in kk] if order[0] != 0 else kk     # indices in increasing t
            uv_of = None
            if dom.plane is not None:     # a projection: the domain map has a closed form
                def uv_of(td: np.ndarray, le=le) -> np.ndarray:
                    X = edge_points(le, td)
                    if permits is not None:       # as the samples were mended
                        X = permits.points(le.index, X)
                    return (X - dom.plane[0]) @ dom.plane[1:3].T
            spl = _pcurve_spline(le, tt[order], pts[order], kk, uv_of, PCURVE_GAP * opts.tolerance)
            pcurves[le.index] = bspline_curve2d(spl.t, spl.c, spl.k)
            row.append(spl)
            g1 = _tangent(le, opts)
            uv = spl(r.t[:-1])
            if F is None:
                uv[0::2] = pts[:-1]
            else:
                uv = pts[:-1].copy()
            rows["uv"].append(uv)
            rows["X"].append(r.X[:-1])
            if uv_of is not None:    # a pcurve checked against the domain map (_pcurve_spline)
                tau, T = _along(le, r, spl, tt[order][kk], permits)
            else:
                tau, T = np.full((len(r.t) - 1, 2), np.nan), np.full((len(r.t) - 1, 3), np.nan)
            rows["tau"].append(tau)
            rows["T"].append(T)
            rows["N"].append((r.N if g1 else np.full_like(r.N, np.nan))[:-1])     # turned at corners
            g2 = _continuity(le, opts) == "G2"
            if not g2:
                W = np.full((len(r.t), 3, 3), np.nan)
            else:
                W = r.W if r.W is not None else shape_tensors(le, r.t)
            rows["W"].append(W[:-1])
            ends.append(_EdgeEnd(li, le.index, pts[0], r.X[0], W[0], W[-1], le.length(), ei in lp.corners))
            if g2:     # where the face's own curvature jumps, the fill's may too
                kinks_uv += [spl(np.array([tb]))[0] for tb in curvature_breaks(le, r.t)]
            tm = _check_params(r.t)
            rm = sample_edge(le, tm, second=g2)
            check.append((tm, rm.X, rm.N, rm.W))
            rows["cuv"].append(spl(tm))
            cX, cN = mended(le, rm.X, rm.N)          # as the samples were (the face is measured on rm)
            rows["cX"].append(cX)
            rows["cN"].append(cN if g1 else np.full_like(rm.N, np.nan))
            off += m
        splines.append(row)
    v = {k: np.vstack(x) for k, x in rows.items()}
    junctions = _curvature_junctions(ends, v["X"])
    # where the edges continue smoothly, a knot line through the vertex lets the fill's
    # curvature jump as the neighbours' does; at a corner it would crease the fill's inside
    kinks_uv += [j.uv for j in junctions if j.rel > CURVATURE_TOL and not j.corner]
    zones, seams = [], []
    for j in junctions:     # no curvature rows near vertices whose neighbours disagree: G1 there
        if j.rel > (CURVATURE_TOL if j.corner else JUNCTION_EASE):
            j.released = CORNER_RELEASE * j.reach
            v["W"][np.linalg.norm(v["X"] - j.point, axis=1) < j.released] = np.nan
            zones.append((j.point, j.released))
        elif j.rel > CURVATURE_TOL:     # the fill's curvature jumps there as the faces' does
            seams.append((j.point, SEAM_REACH * j.reach, j.rel))
    br = BoundaryRows(v["uv"], v["X"], v["N"], v["cuv"], v["cX"], v["cN"],
                      np.array(_breaks(loops, smp, dom) + kinks_uv).reshape(-1, 2),
                      W=v["W"] if np.isfinite(v["W"]).any() else None, tau=v["tau"], T=v["T"])
    permitted: dict[int, float] = {}
    for j in junctions:
        for index in j.edges:
            permitted[index] = max(permitted.get(index, 0.0), j.rel)
    return _EdgeCurves(pcurves, splines, br, check, junctions, permitted, zones, seams)


#: Check points in an edge's first and last sample intervals, besides their middles (as
#: fractions of the interval from the edge's end): where two edges' data meet, the fill
#: bends most between its samples.  The fit is judged at them and the final face measured
#: there too: with the middles alone the mouse's top fill was judged 7.3e-7 off its edges
#: and lay 2.4e-6 off one of them at 0.09% of its length from its end (the check at an
#: eighth of the first interval finds 2.3e-6).
END_CHECKS = (0.125, 0.25)


def _check_params(t: np.ndarray) -> np.ndarray:
    """The parameters (increasing with t) of an edge's check points for its samples t
    (#m,): its ends, the middles of its sample intervals and, in the first and last
    intervals, END_CHECKS of the way from the end too."""
    mid = 0.5 * (t[:-1] + t[1:])
    if len(t) < 2 or not END_CHECKS:
        return np.concatenate((t[:1], mid, t[-1:]))
    f = np.asarray(END_CHECKS, float)
    head = t[0] + f * (t[1] - t[0])
    tail = t[-1] - f[::-1] * (t[-1] - t[-2])
    return np.concatenate((t[:1], head, mid, tail, t[-1:]))


def _along(le, r, spl, kinks_t: np.ndarray, permits: Permits | None) -> tuple[np.ndarray, np.ndarray]:
    """The fit's rows along edge ``le`` at its samples but the last (r.t[:-1]): (tau
    (m-1, 2), T (m-1, 3)), the pcurve's unit direction dp/dt / |dp/dt| and the curve's
    derivative over the pcurve's speed, dC/dt / |dp/dt| (so D_tau S = T is the curve's
    own pace along the pcurve p = ``spl``; see FitData.bnd_tau).  NaN at the edge's
    first sample (a vertex, where the loop may turn), at its curve's kinks (``kinks_t``,
    where the pcurve is only C0) and where the samples were moved to mend a corner."""
    t = r.t[:-1]
    d = np.asarray(spl(t, 1), float)
    speed = np.linalg.norm(d, axis=1)
    D = r.D[:-1] * (-1.0 if le.reversed else 1.0)           # dC/dt
    bad = speed <= 1e-300
    bad[0] = True
    if len(kinks_t):
        span = max(float(np.ptp(r.t)), 1e-300)
        bad |= np.abs(t[:, None] - np.asarray(kinks_t, float)[None, :]).min(1) <= 1e-9 * span
    if permits is not None:
        bad |= permits.moved(le.index, r.X[:-1])
    s = np.where(bad, np.nan, 1.0 / np.maximum(speed, 1e-300))[:, None]
    return d * s, D * s


#: Where the neighbours' curvatures at a corner differ (Junction.rel beyond the curvature
#: tolerance), no surface is G2 to both there, and forcing it costs position, tangency and
#: fairness (ripples where the fit's rows from both sides fight, as seen in zebra pictures
#: of weaker or blended rows there): within CORNER_RELEASE times the shorter edge of the
#: vertex the fill is G1 only.
CORNER_RELEASE = 0.2
#: Where edges continue smoothly, a knot line of the fit through the vertex lets the fill's
#: curvature jump as the neighbours' does (a seam of one face); beyond this mismatch (a
#: plane meeting a fillet tangentially) the fill is G1 near it as at corners.
JUNCTION_EASE = 0.25
#: ... and within SEAM_REACH times the shorter edge of such a vertex, where the fill's
#: curvature passes from one face's to the other's, its jump across the edges is allowed
#: up to the faces' own mismatch there (the referee's loft: 0.03 within 1% of an edge of
#: its seam's vertex, where the loft's own curvature jumps by 0.107), not 1e-2.
SEAM_REACH = 0.05


@dataclass
class Junction:
    """Where two G2 edges of a loop meet: the neighbours' own curvature mismatch there.

    Attributes:
        point: (3,) the vertex (model units); uv: (2,) its domain point.
        rel: the largest difference of normal curvature between the two neighbours
            there (over tangent directions), relative to their largest curvature plus
            1/size of the loop: what curvature continuity can reach at that vertex.
        edges: the shape indices of the edge before and the edge after.
        reach: the shorter of the two edges' lengths.
        corner: whether the loop has a corner there (else the edges continue smoothly,
            and a break in the fit lets the fill's curvature jump as the neighbours' does).
        released: the radius (model units) about the vertex within which curvature
            continuity is given up (G1 only), 0 where it is not.
    """
    point: np.ndarray
    uv: np.ndarray
    rel: float
    edges: tuple[int, int]
    reach: float = 0.0
    corner: bool = False
    released: float = 0.0


class _EdgeEnd(NamedTuple):
    """One G2-relevant edge of a loop as the junctions see it: its loop, shape index,
    domain and model start points, the neighbour's tensors W at its start and end
    (NaN when not G2), its length and whether a corner of the loop is at its start."""
    loop: int
    index: int
    uv: np.ndarray
    point: np.ndarray
    w_start: np.ndarray
    w_end: np.ndarray
    length: float
    corner: bool


def _mismatch(w0: np.ndarray, w1: np.ndarray, size: float) -> float:
    """The largest difference of normal curvature between two faces' second fundamental
    forms w0, w1 (3,3) at one point, over tangent directions, relative to their largest
    principal curvature plus 1/size."""
    kappa = max(np.abs(np.linalg.eigvalsh(w0)).max(), np.abs(np.linalg.eigvalsh(w1)).max()) + 1.0 / size
    return float(np.abs(np.linalg.eigvalsh(w0 - w1)).max() / kappa)


def _curvature_junctions(ends: list[_EdgeEnd], X: np.ndarray) -> list[Junction]:
    """The junctions of consecutive G2 edges (``ends``: the loops' edges in order) and the
    neighbours' curvature mismatch at each, relative to their largest curvature plus
    1/size of the samples X (#b, 3)."""
    size = float(np.linalg.norm(np.ptp(X, axis=0))) or 1.0
    out = []
    for j, e in enumerate(ends):
        before = ends[j - 1] if j > 0 and ends[j - 1].loop == e.loop else \
            [f for f in ends if f.loop == e.loop][-1]      # the loop's last edge
        w0, w1 = e.w_start, before.w_end
        if not (np.isfinite(w0).all() and np.isfinite(w1).all()):
            continue
        rel = _mismatch(w0, w1, size)
        out.append(Junction(e.point, e.uv, rel, (before.index, e.index), min(e.length, before.length), e.corner))
    return out


#: continuity="auto" fills a hole G2 where its neighbours' own curvatures agree at every
#: vertex of its loops within this (relative, as Junction.rel), else G1: on the referee's
#: smooth bodies G2 is the fairer fill (the curvature jump across the edges 5e-4 to 2e-2
#: against G1's 2.5e-2 to 0.6, the spread of mean curvature no larger), on its box corner,
#: whose sphere-like blend meets cylindrical fillets (mismatch ~1), G1 is (h_std 0.0025
#: against 0.062).
AUTO_G2_AGREE = 0.25
#: ... and where the neighbours bend gently over the hole: their largest curvature at its
#: vertices times its size at most this.  A flat ring between small fillets (116 on the
#: corpus' valve seat) G2 would have to bend at the fillets' curvature within a narrow
#: band at its edges: its fit missed the gap by 26 times and the curvature by 0.99.
AUTO_G2_BEND = 20.0


def _vertex_mismatch(loops: list[Loop], smp: _Samples) -> tuple[float, np.ndarray | None, float]:
    """(the largest mismatch, where, bend): at every vertex of the loops between two
    edges with faces, the difference of the two faces' second fundamental forms there
    relative to their largest curvature plus 1/size (as :func:`_curvature_junctions`);
    (0, None) without such vertices; bend: the faces' largest curvature at the edges'
    ends times the size (the diagonal of the samples' box)."""
    X = np.vstack([r.X for rl in smp.ribs for r in rl])
    size = float(np.linalg.norm(np.ptp(X, axis=0))) or 1.0
    worst, at, bend = 0.0, None, 0.0
    for lp, rl in zip(loops, smp.ribs):
        # the samples' own tensors where the sampling took them (G2 and auto edges)
        ends = [r.W[[0, -1]] if r.W is not None else shape_tensors(le, np.array([r.t[0], r.t[-1]]))
                for le, r in zip(lp.edges, rl)]
        W = [w for e in ends for w in e if np.isfinite(w).all()]
        if W:
            bend = max(bend, float(np.abs(np.linalg.eigvalsh(np.array(W))).max()) * size)
        for j in range(len(ends) if len(ends) > 1 else 0):
            w0, w1 = ends[j][0], ends[j - 1][1]
            if not (np.isfinite(w0).all() and np.isfinite(w1).all()):
                continue
            rel = _mismatch(w0, w1, size)
            if rel > worst:
                worst, at = rel, rl[j].X[0]
    return worst, at, bend


#: continuity="auto" fills an edge G0 where, at a corner of it where the loop turns by
#: more than this (degrees), its face lies more than this off the one tangent plane a
#: tangent-continuous fill can have: a crease of the part's, along which the removed face
#: met its neighbour at an angle (see :func:`_creases`).
CREASE_DEG = 45.0
#: ... and, where the loops lie on a plane some edge's face is tangent to, an edge whose
#: face makes more than this with that plane all along it (see :func:`_creases`).
PLANE_CREASE_DEG = 10.0


def _creases(loops: list[Loop], smp: _Samples, opts: Options) -> dict[int, float]:
    """The edges continuity="auto" leaves G0, by shape index with the angle at their
    worse end: edges whose face, at a corner of the edge where the loop turns by more
    than CREASE_DEG, lies more than CREASE_DEG off the one tangent plane a
    tangent-continuous fill can have there (the plane of the two edges' tangents,
    :class:`~cq_biharmonic.occt.permits.Corner`; where the loop turns less, that plane
    is no feature of the part's: a round hole across a 20-degree crease turns by 20
    degrees where it crosses it, and stays G1, as asked of it):
    a tangent fill would have to turn by that angle within a short reach of the corner
    and lie along the face beyond it (a platform's top between its vertical sides, a
    blade's side along its sharp trailing edge: a fill curling over to meet them),
    where the part had a sharp edge.

    Also, where the loops lie on one plane (within the analytic fills' margin, as their
    positions say) and some edge's face is tangent to it all along (within the angle
    tolerance: the plane is the data's), the edges whose face makes more than
    PLANE_CREASE_DEG with it all along: a nut's face between its flats (90 degrees) and
    its chamfer (30), whose edges run on into each other at corners that say nothing."""
    permits = measure_permits(loops, smp.ribs, lambda le: True, offsets=smp.offsets)
    turn: dict[tuple[int, int], float] = {}            # the loop's turn at each corner
    for lp, rl in zip(loops, smp.ribs):
        for k in range(len(lp.edges) if len(lp.edges) > 1 else 0):
            a, b = rl[k - 1].D[-1], rl[k].D[0]
            c = float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300))
            turn[(lp.edges[k - 1].index, lp.edges[k].index)] = math.degrees(math.acos(min(1.0, max(-1.0, c))))
    worst: dict[int, float] = {}
    for c in permits.corners:
        if c.normal is None or turn.get(c.edges, 0.0) <= CREASE_DEG:
            continue
        for index in c.edges:
            if c.side_deg(index) > CREASE_DEG:
                worst[index] = max(worst.get(index, 0.0), c.side_deg(index))
    # the plane of the loops, where the data say it is one
    X = np.vstack([r.X for rl in smp.ribs for r in rl])
    c0 = X.mean(0)
    n = np.linalg.svd(X - c0, full_matrices=False)[2][-1]
    if np.abs((X - c0) @ n).max() <= min(ANALYTIC_GAP, ANALYTIC_MARGIN * opts.tolerance):
        off = {le.index: np.degrees(np.arccos(np.clip(np.abs(r.N @ n), 0.0, 1.0)))
               for lp, rl in zip(loops, smp.ribs) for le, r in zip(lp.edges, rl) if r.has_face}
        if any(a.max() <= opts.angle_tolerance for a in off.values()):
            for index, a in off.items():
                if a.min() > PLANE_CREASE_DEG:
                    worst[index] = max(worst.get(index, 0.0), float(a.min()))
    return {le.index: worst[le.index] for lp, rl in zip(loops, smp.ribs) for le, r in zip(lp.edges, rl)
            if opts.per_edge.get(le.index, opts.continuity) == "AUTO" and r.has_face and le.index in worst}


def _auto_continuity(loops: list[Loop], smp: _Samples, opts: Options) -> tuple[Options, list[str]]:
    """The options for one hole with continuity="auto" decided, and the report's notes
    saying which and why: G0 along its creases (:func:`_creases`), then G2 or G1 for the
    rest (see AUTO_G2_AGREE and AUTO_G2_BEND); ``opts`` unchanged where nothing is
    "auto"."""
    if opts.continuity != "AUTO" and "AUTO" not in opts.per_edge.values():
        return opts, []
    creases = _creases(loops, smp, opts)
    crease_notes = []
    if creases:
        opts = replace(opts, per_edge={**opts.per_edge, **{i: "G0" for i in creases}})
        many = len(creases) > 1
        crease_notes = [f"continuity auto: G0 along edge{'s' if many else ''} {', '.join(map(str, creases))}: "
                        f"{'their faces turn' if many else 'its face turns'} "
                        f"{', '.join(f'{a:.3g}' for a in creases.values())} deg from the one tangent plane a "
                        "tangent-continuous fill can have at a corner, or from the plane the hole's other edges "
                        f"are tangent to (crease{'s' if many else ''} of the part's: a fill tangent to "
                        f"{'those faces' if many else 'that face'} would have to curl over to meet it)"]
    if not any(opts.per_edge.get(le.index, opts.continuity) == "AUTO" for lp in loops for le in lp.edges):
        return opts, crease_notes
    opts, notes = _auto_decided(loops, smp, opts)
    return opts, crease_notes + notes


def _auto_decided(loops: list[Loop], smp: _Samples, opts: Options) -> tuple[Options, list[str]]:
    """G2 or G1 for the edges still "auto" (see AUTO_G2_AGREE and AUTO_G2_BEND)."""
    def decided(level: str) -> Options:
        per_edge = {k: (level if v == "AUTO" else v) for k, v in opts.per_edge.items()}
        return replace(opts, continuity=level if opts.continuity == "AUTO" else opts.continuity, per_edge=per_edge)
    if not opts.auto_g2:
        return decided("G1"), []          # the caller says why
    rel, at, bend = _vertex_mismatch(loops, smp)
    if rel <= AUTO_G2_AGREE and bend <= AUTO_G2_BEND:
        why = ("the neighbours' curvatures agree at its vertices" if rel <= CURVATURE_TOL else
               f"the neighbours' curvatures agree at its vertices within {rel:.2g}, relative")
        return decided("G2"), [f"continuity auto: G2 ({why})"]
    if rel <= AUTO_G2_AGREE:
        return decided("G1"), [f"continuity auto: G1 (the neighbours' curvature times the hole's size is "
                               f"{bend:.3g}, above {AUTO_G2_BEND:g}: a G2 fill would have to bend as sharply "
                               "within a narrow band along its edges)"]
    assert at is not None
    return decided("G1"), [
        f"continuity auto: G1 (at ({at[0]:.6g}, {at[1]:.6g}, {at[2]:.6g}) the neighbours' curvatures differ by "
        f"{rel:.2g}, relative: a G2 fill would ripple between them)"]


def _g2_notes(loops: list[Loop], opts: Options, junctions: list[Junction]) -> list[str]:
    """What the report says of G2: edges that got G1 instead (no face to take a
    curvature from), and vertices where the neighbours' own curvatures disagree."""
    out = []
    for lp in loops:
        for le in lp.edges:
            if opts.per_edge.get(le.index, opts.continuity) == "G2" and _continuity(le, opts) == "G1":
                out.append(f"edge {le.index}: G2 asked, filled G1: it borders no face to take a curvature from")
    for j in junctions:
        if j.rel > CURVATURE_TOL:
            x = j.point
            out.append(f"at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}) the faces' own curvatures differ by {j.rel:.3g} "
                       "(relative): " + (f"no surface is G2 to both there: the fill is G1 within {j.released:.3g} of "
                                         "that vertex" if j.released else
                                         "the fill's curvature jumps there as theirs does"))
    return out


def _mend_corners(loops: list[Loop], smp: _Samples, permits: Permits, opts: Options) -> None:
    """Near corners whose edges' ends are apart or whose faces meet at an angle, the
    edges' samples take what a tangent-continuous fill can meet: both ends moved to
    their midpoint, the normals turned to the one the fill can have there, and the cross
    directions with them, fully at the corner and not at all at its reach
    (:meth:`~cq_biharmonic.occt.permits.Permits.points`, ``normals``).  So the solve and
    the fit see data a surface can meet, instead of rows that fight there; the final
    face is measured against the edges and faces as they are."""
    if not permits.mends():
        return
    for lp, rl in zip(loops, smp.ribs):
        for le, r in zip(lp.edges, rl):
            X = permits.points(le.index, r.X)
            if _tangent(le, opts) and r.has_face:
                N = permits.normals(le.index, r.X, r.N)
                skew = r.R - r.T                                      # along the edge: kept
                tang = r.D / np.maximum(np.linalg.norm(r.D, axis=1, keepdims=True), 1e-300)
                T = np.cross(N, tang)
                T /= np.linalg.norm(T, axis=1, keepdims=True)
                r.N, r.T, r.R = N, T, T + skew
            r.X = X


def _permit_notes(permits: Permits, figs: list[EdgeFigures], opts: Options) -> list[str]:
    """What the report says of where the data permit less than the tolerances (edges
    off their faces, corners whose edges' ends are apart or whose faces meet at an
    angle) and whether the fill met what they permit there."""
    out = []
    missed = {f.limit for f in figs if f.limit and not (f.within_gap and f.within_angle)}
    for index, off in permits.offsets.items():
        if off > opts.tolerance:
            out.append(f"edge {index} lies up to {off:.2g} off its face: the gap along it is held to that")
    for index in permits.tilts:
        if permits.tilt(index) > opts.angle_tolerance:
            out.append(f"edge {index} leaves its face's tangent plane by up to {permits.tilt(index):.2g} deg: a "
                       "tangent-continuous fill through it turns from the face by as much, and the angle along it "
                       "is held to that")
    for c in permits.corners:
        what, does = [], []
        if c.gap > opts.tolerance:
            what.append(f"their ends are {c.gap:.2g} apart")
            does.append("meets them half way")
        if c.normal is not None and c.angle_deg > opts.angle_tolerance:
            what.append(f"their faces meet at {c.angle_deg:.3g} deg")
            does.append(f"turns from the faces by up to {c.sides[0]:.3g} and {c.sides[1]:.3g} deg (the one normal "
                        "a tangent-continuous surface can have there)")
        if what:
            x = c.point
            out.append(f"at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}), where edges {c.edges[0]} and {c.edges[1]} meet, "
                       f"{' and '.join(what)}: no surface meets both there; the fill {' and '.join(does)} at that "
                       f"corner, back to the edges and faces within {c.reach:.3g} of it")
    if missed:
        out.append("the fill misses what the data permit at " + "; ".join(sorted(missed)))
    return out


#: Corners where the loop turns by less than this (degrees) are breaks too where the
#: neighbouring face changes (see :func:`_breaks`).
SHALLOW_CORNER_DEG = 30.0


def _turn_deg(P: np.ndarray, i: int) -> float:
    """How far (degrees) the closed polyline P (#m,2) turns at its point i."""
    a, b = P[i] - P[i - 1], P[(i + 1) % len(P)] - P[i]
    c = float(a @ b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-300)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _breaks(loops: list[Loop], smp: _Samples, dom: Domain) -> list[np.ndarray]:
    """Junctions where the neighbouring face changes, smoothly (a plane meeting a fillet)
    or at a shallow corner (turning by less than SHALLOW_CORNER_DEG): the data's
    curvature jumps there, and the fit must be free to follow (a C1 knot line through
    the point).  At a shallow corner two faces whose curvatures differ along nearly the
    same direction ask for a curvature across the boundary of about that difference over
    the sine of the turn, which a C2 fit cannot give within the corner's reach (the
    mouse's back wall meets its bottom blend at a 6-degree corner of its hole: 7e-4 off
    without the break, 1.3e-5 with it); at a sharp one the two directions are independent."""
    breaks = []
    for li, lp in enumerate(loops):
        P = dom.loops[li]
        off, n = 0, len(lp.edges)
        for e, (le, r) in enumerate(zip(lp.edges, smp.ribs[li])):
            if (n > 1 and not _same_face(lp.edges[e - 1].face, le.face)
                    and (e not in lp.corners or _turn_deg(P, off % len(P)) < SHALLOW_CORNER_DEG)):
                breaks.append(P[off % len(P)])
            off += (len(r.t) - 1) // 2
    return breaks


def _side_ribbons(core: Patch, loops: list[Loop], smp: _Samples, curves: _EdgeCurves,
                  opts: Options) -> list[SideRibbon]:
    """One SideRibbon per side of the core: per mesh vertex, dC/dsigma (the edge's
    derivative over its pcurve's speed), the face's cross direction (isometrically
    scaled by the core) and whether the edge is G1 with a face."""
    sub = opts.fit_density
    nB = len(core.boundary)
    dCds, Tb, g1b = np.zeros((nB, 3)), np.zeros((nB, 3)), np.zeros(nB, bool)
    for li, (lp, rl) in enumerate(zip(loops, smp.ribs)):
        k = core.offsets[li]
        for le, r, m, spl in zip(lp.edges, rl, smp.segs[li], curves.splines[li]):
            j = slice(0, 2 * sub * m, 2 * sub)           # mesh vertex j is sample 2*sub*j
            speed = np.linalg.norm(spl(r.t[j], 1), axis=1)  # |dp/dt| in the domain
            dCds[k:k + m] = r.D[j] / speed[:, None]
            Tb[k:k + m] = r.R[j]
            g1b[k:k + m] = _tangent(le, opts) and r.has_face
            k += m
    out = []
    for sd in core.sides:
        gi = core.side_positions(sd)
        out.append(SideRibbon(dCds[gi], Tb[gi], g1b[gi], tension=opts.tension))
    return out


def fill_hole_loops(loops: list[Loop], opts: Options, through: Sequence[Through] = ()) -> HoleFill:
    """Fill one hole bounded by ``loops`` (outer first), whose edges belong to a private copy,
    passing through the points and curves of ``through``.

    Points and curves are placed over the domain where the fill without them comes
    nearest to them; the fill is then solved again with them held (interior Dirichlet
    data, mesh vertices and segments) and fitted through them.

    Returns the trimmed face (its edges carry their new pcurves) and the figures.
    BLAS runs single-threaded here: the systems are small and banded, and a
    threaded BLAS beside another busy process slows them down tenfold.
    """
    from ..core.threads import one_blas_thread
    with one_blas_thread():
        return _fill(loops, opts, list(through))


def _check_orientation(surf, rows: BoundaryRows) -> None:
    """The fit's normal must agree with the neighbours' (an orientation-preserving domain)."""
    good = np.flatnonzero(np.isfinite(rows.N).all(1))
    if len(good):
        good = good[::max(1, len(good) // 256)]        # a sign: a few hundred samples decide it
        sgn = float(np.median((surf.normals(rows.uv[good]) * rows.N[good]).sum(1)))
        if sgn < 0:
            raise FillError("the fitted patch is oriented against the faces around the hole; "
                            "are the hole's faces consistently oriented?")


def _reference(core: Patch, opts: Options) -> Reference | None:
    """The hole's reference surface (:attr:`Patch.reference`) as the options allow: none
    with ``reference="none"``; solved relative to (``exact``) only with the default
    cross derivatives (tension 1, cross "auto"), which the graph's replace there."""
    if opts.reference == "none":
        return None
    ref = core.reference
    if ref is not None and ref.exact and not (opts.tension == 1.0 and opts.cross == "auto"):
        ref = replace(ref, exact=False)
    return ref


def _solve(core: Patch, loops: list[Loop], smp: _Samples, curves: _EdgeCurves, opts: Options) -> np.ndarray:
    """(#V,3) the biharmonic patch of ``core``'s mesh with the edges' boundary data
    (relative to the hole's reference surface where it is exact)."""
    u0 = core.u0()
    d0 = core.boundary_derivatives(_side_ribbons(core, loops, smp, curves, opts), u0)
    return core.solve(u0, d0, _reference(core, opts))


#: The analytic surface must meet the boundary samples within these fractions of the
#: tolerances (gap, angle) to be tried as the fill (the face is then measured as every
#: fill is, and kept only within the tolerances) ...
ANALYTIC_MARGIN = 0.5
#: ... and within these, whatever the tolerances (model units, degrees): the data must lie
#: on the surface, not near it (with tolerance=1e-2 a B-spline hole 5e-3 off a sphere is
#: no sphere's; the patch follows its edges).
ANALYTIC_GAP, ANALYTIC_ANGLE_DEG = 5e-7, 0.005


#: The analytic surface is found from samples as a mesh of this resolution would have
#: them, at one fit sample per segment (about 70 around the hole: the data decide a plane,
#: sphere, cylinder or torus long before, and the face is then measured at 200 points per edge);
#: the pcurves are laid through the edge's points at the caller's resolution.
ANALYTIC_RESOLUTION = 100


def _analytic_fill(loops: list[Loop], opts: Options) -> HoleFill | None:
    """The hole filled with the plane, sphere, cylinder or torus its boundary data lie on
    (:mod:`cq_biharmonic.core.analytic`): with the default reference, cross derivatives and
    domain, the patch relative to a quadric vanishes and the fill is the surface
    itself (a torus: the surface the data came from, which the patch comes near), here
    exactly, as OCCT's analytic surface trimmed by the hole's edges.  G0 edges (and
    edges without a face) count by their positions only; where every edge is G0 only
    the plane through the positions is tried.  None (nothing changed) where the data lie
    on none of them (ANALYTIC_MARGIN, ANALYTIC_GAP), the loops do not run round
    the chart's regular part as a face's boundary must (outer loop counter-clockwise,
    inner ones clockwise), or the face misses a tolerance or, along G2 edges, the
    neighbours' curvature (measured as every fill is, :func:`measure_edges`), or BRepCheck
    finds the face invalid.  Where continuity="auto" gave G2 and the face misses only the
    neighbours' curvature, it is kept G1 (:func:`_kept`)."""
    if not (opts.reference == "quadric" and opts.tension == 1.0 and opts.cross == "auto" and opts.domain == "auto"):
        return None
    smp = _sample(loops, replace(opts, resolution=ANALYTIC_RESOLUTION, fit_density=1))
    asked = opts
    opts, notes = _auto_continuity(loops, smp, opts)
    # where auto gave G2 and the surface misses the neighbours' curvature: the same face, G1
    g1 = (lambda: _auto_continuity(loops, smp, replace(asked, auto_g2=False))) if _auto_g2(asked, opts, loops) else None
    tangent = [_tangent(le, opts) and r.has_face for lp, rl in zip(loops, smp.ribs) for le, r in zip(lp.edges, rl)]
    X = np.vstack([r.X for rl in smp.ribs for r in rl])
    if any(tangent):
        # a G0 edge's samples count by their positions only
        N = np.vstack([r.N if g else np.full_like(r.N, np.nan)
                       for g, r in zip(tangent, (r for rl in smp.ribs for r in rl))])
    else:
        # nothing to be tangent to (every edge G0: a face cut out along sharp edges): the
        # plane through the positions where they lie on one, facing so that the outer
        # loop runs counter-clockwise (along its vector area)
        X0 = np.vstack([r.X[:-1] for r in smp.ribs[0]])
        c = X0.mean(0)
        A = 0.5 * np.cross(X0 - c, np.roll(X0, -1, axis=0) - c).sum(0)
        if not np.linalg.norm(A) > 0:
            return None
        N = np.tile(A / np.linalg.norm(A), (len(X), 1))
    T = np.vstack([r.T for rl in smp.ribs for r in rl])
    lims = (min(ANALYTIC_GAP, ANALYTIC_MARGIN * opts.tolerance),
            min(ANALYTIC_ANGLE_DEG, ANALYTIC_MARGIN * opts.angle_tolerance), loops_size(loops))
    a = fit_analytic(X, N, T, *lims, plane_only=not any(tangent))
    if a is None:
        if not any(tangent):
            return None
        band = fit_analytic(X, N, T, *lims, chart=False) if len(loops) == 2 else None
        return None if band is None else _band_fill(loops, smp, band, opts, notes, g1)
    for li, rl in enumerate(smp.ribs):
        area = signed_area(np.vstack([a.uv(r.X[:-1]) for r in rl]))
        if (area <= 0) if li == 0 else (area >= 0):
            return None
    permits = measure_permits(loops, smp.ribs, lambda le: _tangent(le, opts), opts.tolerance, opts.angle_tolerance,
                              offsets=smp.offsets)
    pcurves = {le.index: _chart_pcurve(le, m, opts, lambda td, le=le: a.uv(edge_points(le, td)), a.point)
               for lp, ms in zip(loops, _segments(loops, opts)) for le, m in zip(lp.edges, ms)}
    surface = analytic_surface(a)
    face = make_face(surface, loops, pcurves)
    return _kept(face, surface, loops, a, smp, opts, notes, permits, g1)


def _auto_g2(asked: Options, decided: Options, loops: list[Loop]) -> bool:
    """Whether continuity="auto" (``asked``) gave some edge G2 (``decided``)."""
    return any(asked.per_edge.get(le.index, asked.continuity) == "AUTO"
               and decided.per_edge.get(le.index, decided.continuity) == "G2" for lp in loops for le in lp.edges)


#: An analytic fill's pcurves lie within this times ``tolerance`` of the chart's exact
#: images of their edge's points, on the surface (:func:`_chart_pcurve`): 1e-8 at the
#: default tolerance, a hundredth of the gap allowed (1e-3 cost a circle 60% more poles and
#: a two-arc lens 20% more time for gaps of 1e-10 instead of 1e-9).
PCURVE_GAP = 1e-2
#: ... and start from this many intervals per edge (at least two per break of its curve).
PCURVE_START = 16


def _chart_pcurve(le, m: int, opts: Options, uv_of: Callable[[np.ndarray], np.ndarray],
                  point: Callable[[np.ndarray], np.ndarray]):
    """The pcurve of edge ``le`` on an analytic surface: :func:`_pcurve_spline` (an edge
    once round a circle or ellipse: :func:`_periodic_spline`) through the chart images
    ``uv_of`` (edge parameters (#d,) -> (#d,2)) of the edge's points, at as few points as
    keep it within PCURVE_GAP times the tolerance of those images on the surface
    (``point``: chart points (#d,2) -> (#d,3)), checked between the nodes and refined from
    the error's order (h^6 for the quintic, h^8 for the periodic spline, h^4 for the
    cubic) at most twice, and never denser than a mesh of the caller's resolution (``m`` segments)
    samples it.  A pcurve at the mesh's density has hundreds of poles (676 for one
    circle), which BRepCheck and every later evaluation pay for; 20 to 80 keep it within
    1e-8."""
    cap = opts.fit_density * m
    n = min(cap, max(PCURVE_START, 2 * len(curve_breaks(le)) + 4))
    target = PCURVE_GAP * opts.tolerance
    smooth = smooth_speed(le)
    whole = smooth and _whole_period(le)
    order_of_error = PERIODIC_DEGREE + 1 if whole else 6 if smooth else 4
    for _ in range(3):
        t, on = edge_parameters(le, 2 * n, snap_every=2)
        tt, kk = t[0::2], [j // 2 for j in on]
        order = np.argsort(tt)
        kk = [n - j for j in kk] if order[0] != 0 else kk     # indices in increasing t
        ts = tt[order]
        spl = _periodic_spline(ts, uv_of(ts)) if whole else _pcurve_spline(le, ts, uv_of(ts), kk, uv_of)
        if n >= cap:
            break
        # between the nodes (and between the cubic's denser ones, at the quarters)
        tc = np.concatenate([ts[:-1] + f * np.diff(ts) for f in (0.125, 0.5)])
        err = float(np.linalg.norm(point(spl(tc)) - point(uv_of(tc)), axis=1).max())
        if err <= target:
            break
        n = min(cap, int(np.ceil(n * 1.25 * (err / target) ** (1.0 / order_of_error))))
    c2 = bspline_curve2d(spl.t, spl.c, spl.k)
    if whole:
        c2.Segment(float(ts[0]), float(ts[-1]))       # the continued spline cut back to the edge
    return c2


#: A whole-period edge's pcurve (:func:`_periodic_spline`): its degree (the error falls as
#: h^8: a circle's pcurve on a sphere within 1e-8 at 65 nodes, 106 for a quintic, 156 for
#: a not-a-knot quintic; BRepCheck's self-intersection test of the face's wire, most of its
#: check, takes time with the pcurve's spans), and the nodes it is continued by past
#: either end.
PERIODIC_DEGREE = 7
PERIODIC_OVERLAP = 6


def _whole_period(le) -> bool:
    """True if the edge runs exactly once round its periodic 3D curve (a full circle or
    ellipse): its chart image then continues period by period (:func:`_periodic_spline`)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    c = BRepAdaptor_Curve(le.edge)
    if not c.IsPeriodic():
        return False
    period = c.Period()
    return abs((c.LastParameter() - c.FirstParameter()) - period) <= 1e-12 * max(1.0, period)


def _periodic_spline(ts: np.ndarray, P: np.ndarray) -> Curve:
    """The not-a-knot spline of degree PERIODIC_DEGREE through the points P (#m, 2) of a
    closed smooth curve at increasing parameters ts (#m,) over one period, and through
    PERIODIC_OVERLAP more nodes of the next and previous periods on either side (each
    period's points the last one's moved by P[-1] - P[0]: 0 for a loop closed in the
    chart, a turn of 2 pi in u for a loop once round a band's axis): within ts' range it
    is as accurate at the ends as in the middle (a not-a-knot end there misses 8 to 10
    times more: a circle's quintic pcurve on a sphere at 16 intervals, 1.75e-3 of the
    radius against 2.1e-4), so fewer nodes keep the pcurve within its gap.  (m + 2
    PERIODIC_OVERLAP coefficients; cut back to ts' range by the caller.)"""
    p = min(PERIODIC_OVERLAP, len(ts) - 2)
    span = float(ts[-1] - ts[0])
    d = P[-1] - P[0]
    te = np.concatenate((ts[-1 - p:-1] - span, ts, ts[1:1 + p] + span))
    Pe = np.vstack((P[-1 - p:-1] - d, P, P[1:1 + p] + d))
    return interpolate_curve(te, Pe, k=PERIODIC_DEGREE)


def _kept(face, surface, loops: list[Loop], a: Analytic, smp: _Samples, opts: Options, notes: list[str],
          permits: Permits | None = None,
          g1: Callable[[], tuple[Options, list[str]]] | None = None) -> HoleFill | None:
    """The analytic fill ``face`` as a HoleFill where it meets the tolerances (and along G2
    edges the neighbours' curvature) and BRepCheck finds it valid; else None, its
    pcurves taken off the loops' edges.

    g1: where continuity="auto" gave G2, what gives the options (and notes) it gives
    without G2: a face that meets the gaps and angles but not the neighbours' curvature is
    kept with those, G1 (the hole's data lie on one plane, sphere, cylinder or torus, the
    part's own tangent blend, which the fill restores; a G2 patch would leave it, and on
    the corpus's fillet rings, tori, it missed the tolerances after a full fit, 0.7 to 1 s,
    before auto's G1 retry came back to this face)."""
    if permits is None:
        permits = measure_permits(loops, smp.ribs, lambda le: _tangent(le, opts), opts.tolerance,
                                  opts.angle_tolerance, offsets=smp.offsets)
    size = loops_size(loops)
    # edges whose face the fill continues (a hole in a plane or sphere): angle and curvature
    # at a few points there, the gap everywhere
    on = {le.index for lp in loops for le in lp.edges
          if le.face is not None and le.normals is None and same_surface(le.face, surface, size)}

    def measured(o: Options) -> list[EdgeFigures]:
        cont = {le.index: _continuity(le, o) for lp in loops for le in lp.edges}
        return measure_edges(face, loops, cont, permits=permits, tolerances=(o.tolerance, o.angle_tolerance),
                             curvature_tol=CURVATURE_TOL, on_surface=on)

    def within(f: EdgeFigures, curvature: bool = True) -> bool:
        return (f.gap_over <= 1.0 and (f.continuity == "G0" or f.angle_over <= 1.0)
                and (not curvature or f.continuity != "G2" or f.curvature_over <= 1.0))

    figs = measured(opts)
    if not all(within(f) for f in figs) and g1 is not None and all(within(f, curvature=False) for f in figs):
        w = max((f for f in figs if f.continuity == "G2"), key=lambda f: f.curvature_over)
        opts, notes = g1()
        notes = notes + [f"continuity auto: G1 (the hole's boundary and its faces' tangent planes lie on one "
                         f"{a.kind}, which fills it; its curvature differs from edge "
                         f"{loops[w.loop].edges[w.edge].index}'s face's by {w.curvature:.3g}, relative: the part's "
                         "own blend is G1 there)"]
        figs = measured(opts)
    if not all(within(f) for f in figs):
        drop_pcurves(surface, loops)
        return None
    settle_tolerances(loops, figs)
    if not valid_shape(face):        # BRepCheck on the face alone (its wires, their pcurves)
        drop_pcurves(surface, loops)
        return None
    notes = notes + [_analytic_note(a), *_permit_notes(permits, figs, opts)]
    gap = max(f.gap for f in figs)
    ang = max((f.angle_deg for f in figs if f.continuity != "G0" and not math.isnan(f.angle_deg)), default=0.0)
    return HoleFill(face, loops, figs, FitReport(gap, ang, (0, 0), 0), 0, "analytic", notes, [], permits,
                    checked=True)


def _band_fill(loops: list[Loop], smp: _Samples, a: Analytic, opts: Options, notes: list[str],
               g1: Callable[[], tuple[Options, list[str]]] | None = None) -> HoleFill | None:
    """Two loops each once round the axis of the cylinder or torus ``a`` their data lie on
    (a band: a groove, a fillet round a shaft): the face between them, its one wire the
    loop that u rises along, a seam edge at u = 0 (a line along the axis, or the
    meridian arc through the band) from its vertex there to the other loop's, that
    loop, and the seam back; in (u, v) the loops run from 0 to 2 pi and back, the seam
    at 2 pi up and at 0 down (OCCT's way with a periodic face).  None (nothing kept)
    where the loops do not wind so, the rising one is not below the other (the face
    would lie outside the band), no vertex of the other lies on the first's seam, or the
    face misses what :func:`_analytic_fill` asks."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.GC import GC_MakeArcOfCircle
    from OCP.gp import gp_Pnt
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS_Face, TopoDS_Wire

    from ..core.analytic import around_axis, turned
    from .compat import static
    from .loops import vertices

    def traversal_start(le):
        return vertices(le)[0]

    def vertex_point(v) -> np.ndarray:
        return np.array(static(BRep_Tool, "Pnt")(v).Coord())
    sense = around_axis(a, [np.vstack([r.X[:-1] for r in rl]) for rl in smp.ribs])
    if sense is None or sorted(sense) != [-1, 1]:
        return None
    up, down = sense.index(1), sense.index(-1)
    v_up = float(np.mean(a.uv(np.vstack([r.X for r in smp.ribs[up]]))[:, 1]))
    v_down = float(np.mean(a.uv(np.vstack([r.X for r in smp.ribs[down]]))[:, 1]))
    if not v_up < v_down:
        return None
    # the seam through the first vertex of the rising loop, and the falling loop's vertex on it
    start_up = traversal_start(loops[up].edges[0])
    a = turned(a, vertex_point(start_up) - a.origin)
    k_down = None
    for k, le in enumerate(loops[down].edges):
        if abs(a.uv(vertex_point(traversal_start(le))[None])[0, 0]) * max(a.radius, a.major) < 1e-7:
            k_down = k
    if k_down is None:
        return None
    down_edges = loops[down].edges[k_down:] + loops[down].edges[:k_down]
    start_down = traversal_start(down_edges[0])
    pcurves = {}
    ms = {le.index: m for lp, mm in zip(loops, _segments(loops, opts)) for le, m in zip(lp.edges, mm)}
    for edges, u0 in ((loops[up].edges, 0.0), (down_edges, 2 * np.pi)):
        for le in edges:
            def uv_of(td: np.ndarray, le=le, u0=u0) -> np.ndarray:
                uv = a.uv(edge_points(le, td))
                order = np.argsort(td)
                uv[order, 0] = np.unwrap(uv[order, 0])
                at = int(order[-1] if le.reversed else order[0])      # the traversal's start
                uv[:, 0] += 2 * np.pi * round((u0 - uv[at, 0]) / (2 * np.pi))
                return uv
            pcurves[le.index] = _chart_pcurve(le, ms[le.index], opts, uv_of, a.point)
            end = uv_of(np.array([le.range[0] if le.reversed else le.range[1]]))
            u0 = float(end[0, 0])
    # the seam edge, from the rising loop's vertex up to the falling loop's
    p0, p1 = vertex_point(start_up), vertex_point(start_down)
    if a.kind == "cylinder":
        seam = BRepBuilderAPI_MakeEdge(start_up, start_down).Edge()
    else:
        vm = 0.5 * (a.uv(p0[None])[0, 1] + a.uv(p1[None])[0, 1])
        pm = a.point(np.array([[0.0, vm]]))[0]
        arc = GC_MakeArcOfCircle(gp_Pnt(*p0), gp_Pnt(*pm), gp_Pnt(*p1)).Value()
        seam = BRepBuilderAPI_MakeEdge(arc, start_up, start_down).Edge()
    c3 = BRepAdaptor_Curve(seam)
    ts = np.linspace(c3.FirstParameter(), c3.LastParameter(), 33)
    P = np.array([c3.Value(float(t)).Coord() for t in ts])
    V = a.uv(P)[:, 1]
    surface = analytic_surface(a)
    b = BRep_Builder()
    loc = TopLoc_Location()
    tol = 1e-7
    at = {u: bspline_curve2d(*_line_pcurve(ts, u, V)) for u in (0.0, 2 * np.pi)}
    b.UpdateEdge(seam, at[2 * np.pi], at[0.0], surface, loc, tol)
    face = TopoDS_Face()
    b.MakeFace(face, surface, tol)
    wire = TopoDS_Wire()
    b.MakeWire(wire)
    for le in loops[up].edges:
        b.UpdateEdge(le.edge, pcurves[le.index], surface, loc, static(BRep_Tool, "Tolerance")(le.edge))
        b.Add(wire, le.edge.Reversed() if le.reversed else le.edge)
    b.Add(wire, seam)
    for le in down_edges:
        b.UpdateEdge(le.edge, pcurves[le.index], surface, loc, static(BRep_Tool, "Tolerance")(le.edge))
        b.Add(wire, le.edge.Reversed() if le.reversed else le.edge)
    b.Add(wire, seam.Reversed())
    wire.Closed(True)
    b.Add(face, wire)
    return _kept(face, surface, loops, a, smp, opts, notes, g1=g1)


def _line_pcurve(ts: np.ndarray, u: float, V: np.ndarray):
    """(knots, coefficients, degree) of the seam's pcurve: u constant, v through V at ts."""
    spl = interpolate_curve(ts, np.column_stack((np.full(len(ts), u), V)), k=5)
    return spl.t, spl.c, spl.k


def _analytic_note(a: Analytic) -> str:
    """The report's note on an analytic fill."""
    o = ", ".join(f"{c:.6g}" for c in a.origin)
    what = {"plane": f"the plane through ({o}) with normal ({', '.join(f'{c:.6g}' for c in a.z)})",
            "sphere": f"the sphere of radius {a.radius:.6g} about ({o})",
            "cylinder": f"the cylinder of radius {a.radius:.6g} about the axis through ({o}) along "
                        f"({', '.join(f'{c:.6g}' for c in a.z)})",
            "torus": f"the torus of radii {a.major:.6g} and {a.radius:.6g} about ({o}), its axis along "
                     f"({', '.join(f'{c:.6g}' for c in a.z)})"}[a.kind]
    return (f"filled with {what}, on which its boundary lies (within {a.gap.max():.1e} and "
            f"{np.nanmax(a.angle_deg):.1e} deg): exact, no mesh or fit")


def _fill(loops: list[Loop], opts: Options, through: list[Through] | None = None) -> HoleFill:
    if not through:
        exact = _analytic_fill(loops, opts)
        if exact is not None:
            return exact
    smp = _sample(loops, opts)
    opts, auto_notes = _auto_continuity(loops, smp, opts)
    permits = measure_permits(loops, smp.ribs, lambda le: _tangent(le, opts), opts.tolerance, opts.angle_tolerance,
                              offsets=smp.offsets)
    _mend_corners(loops, smp, permits, opts)
    bloops = _boundary_loops(loops, smp, opts)
    dom = _domain(loops, smp, bloops, opts)
    _refuse_sliver(loops, smp, dom, opts)
    core = Patch(bloops, opts.resolution, opts.domain, rectangle=True, domain=dom)
    notes = auto_notes + ([f"domain by {core.domain.method}"] if core.domain.method != "project" else [])
    curves = _edge_curves(loops, smp, core.domain, opts, permits)
    U = _solve(core, loops, smp, curves, opts)
    if through:
        hb = sum(le.length() for lp in loops for le in lp.edges) / max(24, int(3.5 * math.sqrt(opts.resolution)))
        interior = _interior(core, U, through, hb, 2 * opts.fit_density)
        core = Patch(bloops, opts.resolution, interior=interior, domain=core.domain)
        U = _solve(core, loops, smp, curves, opts)
        notes.append(f"passes through {len(interior.points_X)} point(s) and {len(interior.curves)} curve(s)")
    ref = _reference(core, opts)
    fopts = FitOptions(opts.tolerance, opts.angle_tolerance, max_refinements=opts.max_refinements)
    if ref is not None:
        notes.append("filled as the quadric its boundary lies on (reference surface)" if ref.exact else
                     "fairness measured against the quadric nearest its boundary (reference surface)")
    surf, rep = core.fit(U, curves.rows, fopts, ref=ref)
    _check_orientation(surf, curves.rows)
    fold_deg, at = core.fold(U, surf)
    face = make_face(bspline_surface(surf), loops, curves.pcurves)
    cont = {le.index: _continuity(le, opts) for lp in loops for le in lp.edges}
    notes += _g2_notes(loops, opts, curves.junctions)
    figs = measure_edges(face, loops, cont, samples=curves.check_samples, permitted=curves.permitted,
                         g1_zones=curves.zones, permits=permits, tolerances=(opts.tolerance, opts.angle_tolerance),
                         seam_zones=curves.seams, curvature_tol=CURVATURE_TOL)
    notes += _permit_notes(permits, figs, opts)
    settle_tolerances(loops, figs)
    held = [measure_points(face, c.label, c.point if c.point is not None else _curve_samples(c.edges, 201),
                           c.normal) for c in (through or [])]
    return HoleFill(face, loops, figs, rep, len(core.mesh.V), core.domain.method, notes, held, permits,
                    (fold_deg, U[at] if at >= 0 else np.zeros(3)))
