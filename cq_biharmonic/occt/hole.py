"""The fill pipeline for one hole, from its loops to a trimmed B-spline face.

loops -> ribbons -> planar domain -> mesh -> local parameterisations ->
biharmonic solve -> fit -> trimmed face.  Each arrow is one module; this one
only samples, wires the stages together and keeps their figures.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core import domain as _domain
from ..core.biharmonic import BiharmonicSolver
from ..errors import FillError
from .face import EdgeFigures, bspline_curve2d, bspline_surface, make_face, measure_edges, settle_tolerances
from ..core.fit import FitReport, fit_surface, interpolate_curve
from .loops import Loop
from ..core.mesh import default_max_area, triangulate
from ..core.operators import boundary_mass, cotmatrix, massmatrix, triangle_areas
from ..core.parameterization import Side, harmonic, local_parameterizations, normal_derivative
from .ribbons import EdgeRibbon, arc_lengths, edge_parameters, is_ribbon_edge, sample_edge, smooth_speed


@dataclass
class Options:
    """What the caller can set (validated by :func:`cq_biharmonic.api.fill_holes`).

    Attributes:
        continuity: "G1" or "G0" for every edge, or per edge index overrides in ``per_edge``.
        tension: scale of the cross-boundary derivatives (1 = isometric to the domain).
        tolerance: largest allowed gap between an edge and the fill (model units).
        angle_tolerance: largest allowed normal angle along G1 edges (degrees).
        resolution: about how many vertices the domain mesh has.
        domain: "auto", "project" or "develop" (see :mod:`cq_biharmonic.domain`).
        cross: "auto", "perpendicular" or "own" (see :func:`cq_biharmonic.api.fill_holes`).
        max_refinements: knot refinements the fit may take.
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


@dataclass
class HoleFill:
    """One filled hole: the face and the figures of every stage."""
    face: object
    loops: list[Loop]
    figures: list[EdgeFigures]
    fit: FitReport
    mesh_vertices: int
    domain_method: str
    notes: list[str]


def _continuity(le, opts: Options) -> str:
    c = opts.per_edge.get(le.index, opts.continuity)
    return "G0" if le.face is None else c


#: Sub-intervals per fit-sample interval of the pcurve of a curve whose speed varies.
PCURVE_DENSITY = 4


def _pcurve_spline(le, t: np.ndarray, P: np.ndarray, kinks: list[int]):
    """The pcurve of one edge in its own parameter: a spline p(t) with p(t_j) = P_j
    (increasing t (#m,), domain points P (#m,2)).

    The domain map is smooth along the edge, but a cubic through the fit samples
    is not accurate enough for the gap tolerance on strongly curved edges (a
    circle at 60 samples misses by 3e-6 of its radius), so the samples are
    interpolated by a quintic: in t itself for lines, circles and ellipses; in
    arc length for other curves, whose parameter can run at very uneven speed
    (intersection curves), and then re-interpolated PCURVE_DENSITY times more
    densely in t by a cubic with C0 joins allowed at the curve's C1 knots
    (``kinks``, sample indices)."""
    if len(t) < 6 or smooth_speed(le):
        return interpolate_curve(t, P, k=5, breaks=kinks)
    q = PCURVE_DENSITY
    frac = np.arange(q) / q
    td = np.concatenate(((t[:-1, None] + frac * np.diff(t)[:, None]).ravel(), t[-1:]))
    sd = arc_lengths(le, td)
    Pd = interpolate_curve(sd[::q], P, k=5)(sd)
    Pd[::q] = P
    return interpolate_curve(td, Pd, k=3, breaks=[q * j for j in kinks])


def _same_face(a, b) -> bool:
    return a is None and b is None or (a is not None and b is not None and a.IsSame(b))


def _side_starts(nb: int, corner_pos: list[int], seglen: np.ndarray) -> list[int]:
    """Sample positions that start the sides of one loop: its corners, plus
    virtual corners (splitting the longest sides in half) until there are at least 3."""
    starts = sorted(set(corner_pos))
    cum = np.concatenate(([0.0], np.cumsum(seglen)))
    total = cum[-1]
    if not starts:
        starts = [0]
    while len(starts) < 3:
        best, cut = -1.0, None
        for j, a in enumerate(starts):
            b = starts[(j + 1) % len(starts)]
            la = (cum[b] - cum[a]) % total if len(starts) > 1 else total
            if la > best:
                target = (cum[a] + 0.5 * la) % total
                pos = int(np.argmin(np.abs((cum[:-1] - target + 0.5 * total) % total - 0.5 * total)))
                if pos not in starts:
                    best, cut = la, pos
        if cut is None:
            raise FillError("a loop of the hole is too short to split into sides; raise the resolution")
        starts = sorted(starts + [cut])
    return starts


def fill_hole_loops(loops: list[Loop], opts: Options) -> HoleFill:
    """Fill one hole bounded by ``loops`` (outer first), whose edges belong to a private copy.

    Returns the trimmed face (its edges carry their new pcurves) and the figures.
    BLAS runs single-threaded here: the systems are small and banded, and a
    threaded BLAS beside another busy process slows them down tenfold.
    """
    from ..core.threads import one_blas_thread
    with one_blas_thread():
        return _fill(loops, opts)


def _fill(loops: list[Loop], opts: Options) -> HoleFill:
    notes: list[str] = []
    lengths = [[le.length() for le in lp.edges] for lp in loops]
    total = sum(map(sum, lengths))
    n_fem = max(24, int(3.5 * math.sqrt(opts.resolution)))
    hb = total / n_fem
    sub = opts.fit_density

    # -- ribbons: sample every edge at the fit density, with check points between
    ribs: list[list[EdgeRibbon]] = []
    fem_segs: list[list[int]] = []
    kinks: list[list[list[int]]] = []     # per edge: fit-sample indices on the curve's breaks
    for lp, ls in zip(loops, lengths):
        rl, fl, kl = [], [], []
        for le, L in zip(lp.edges, ls):
            m = max(2 if len(lp.edges) > 1 else 3, int(round(L / hb)))
            fl.append(m)
            t, on = edge_parameters(le, 2 * sub * m, snap_every=2)
            own = opts.cross == "own" or (opts.cross == "auto" and is_ribbon_edge(le))
            rl.append(sample_edge(le, t, own=own))
            kl.append([j // 2 for j in on])
        ribs.append(rl)
        fem_segs.append(fl)
        kinks.append(kl)

    # fit samples of each loop (even positions; each edge's last one belongs to the next edge)
    X = [np.vstack([r.X[0:-1:2] for r in rl]) for rl in ribs]
    # the domain looks at the tangent planes only where the fill must meet them (G1)
    Nd = [np.vstack([r.N[0:-1:2] if _continuity(le, opts) == "G1" else np.full_like(r.N[0:-1:2], np.nan)
                     for le, r in zip(lp.edges, rl)]) for lp, rl in zip(loops, ribs)]
    dom = _domain.flatten(X, Nd, opts.domain)
    if dom.method != "project":
        notes.append(f"domain by {dom.method}")

    # -- pcurves: per edge, a spline in the edge's own parameter through its domain points
    pcurves, pc_splines = {}, []
    chk_uv, chk_X, chk_N, bnd_uv, bnd_X, bnd_N, chk_t = [], [], [], [], [], [], []
    for li, (lp, rl) in enumerate(zip(loops, ribs)):
        P = dom.loops[li]
        off = 0
        row = []
        for le, r, kk in zip(lp.edges, rl, kinks[li]):
            m = (len(r.t) - 1) // 2
            idx = (off + np.arange(m + 1)) % len(P)
            pts = P[idx]
            tt = r.t[0::2]
            order = np.argsort(tt)
            kk = [m - j for j in kk] if order[0] != 0 else kk     # indices in increasing t
            spl = _pcurve_spline(le, tt[order], pts[order], kk)
            pcurves[le.index] = bspline_curve2d(spl.t, spl.c, spl.k)
            row.append(spl)
            g1 = _continuity(le, opts) == "G1"
            nanN = np.full_like(r.N, np.nan)
            Nuse = r.N if g1 else nanN
            # fit rows at every sample (the odd ones placed by the pcurve), checks between them
            uv = spl(r.t[:-1])
            uv[0::2] = pts[:-1]
            bnd_uv.append(uv); bnd_X.append(r.X[:-1]); bnd_N.append(Nuse[:-1])
            tm = 0.5 * (r.t[:-1] + r.t[1:])
            # and the edge's ends, where two edges' data meet
            tm = np.concatenate((r.t[:1], tm, r.t[-1:]))
            rm = sample_edge(le, tm)
            chk_t.append((tm, rm.X, rm.N))
            chk_uv.append(spl(tm)); chk_X.append(rm.X); chk_N.append(rm.N if g1 else np.full_like(rm.N, np.nan))
            off += m
        pc_splines.append(row)

    # -- breaks: smooth junctions where the neighbouring face changes (a plane meeting a
    # fillet): the data's curvature jumps there, and the fit must be free to follow
    breaks = []
    for li, lp in enumerate(loops):
        P = dom.loops[li]
        off = 0
        n = len(lp.edges)
        for e, (le, r) in enumerate(zip(lp.edges, ribs[li])):
            prev = lp.edges[e - 1]
            if n > 1 and e not in lp.corners and not _same_face(prev.face, le.face):
                breaks.append(P[off % len(P)])
            off += (len(r.t) - 1) // 2

    # -- mesh: the FEM boundary is every sub-th fit sample
    fem_loops, fem_info = [], []
    for li, (lp, rl) in enumerate(zip(loops, ribs)):
        P = dom.loops[li]
        pos, starts_edge = [], []
        off = 0
        for le, r, m in zip(lp.edges, rl, fem_segs[li]):
            starts_edge.append(len(pos))
            pos += list(off + sub * np.arange(m))
            off += sub * m
        fem_loops.append(P[np.array(pos)])
        fem_info.append((np.array(pos), starts_edge))
    max_area = default_max_area(fem_loops, opts.resolution)
    mesh = triangulate(fem_loops, max_area=max_area)
    L = cotmatrix(mesh.V, mesh.F)
    M = massmatrix(mesh.V, mesh.F)
    Nb = boundary_mass(mesh.V, mesh.loops)

    # -- sides and local parameterisations
    sides: list[Side] = []
    side_loop = []
    for li, lp in enumerate(loops):
        pos, starts_edge = fem_info[li]
        nb = len(pos)
        seg = np.linalg.norm(np.roll(fem_loops[li], -1, axis=0) - fem_loops[li], axis=1)
        starts = _side_starts(nb, [starts_edge[c] for c in lp.corners], seg)
        for j, a in enumerate(starts):
            b = starts[(j + 1) % len(starts)]
            cnt = (b - a) % nb or nb
            sides.append(Side(li, (a + np.arange(cnt + 1)) % nb))
            side_loop.append(li)
    params = local_parameterizations(mesh, L, sides)

    # -- boundary data u0, d0 at the FEM boundary vertices
    B = np.concatenate(mesh.loops)
    offsets = np.cumsum([0] + [len(lp) for lp in mesh.loops])
    u0 = np.vstack([X[li][fem_info[li][0]] for li in range(len(loops))])
    # per FEM boundary vertex: 3D derivative dC/dsigma (domain arc length) and T, continuity
    dCds = np.zeros((len(B), 3))
    Tb = np.zeros((len(B), 3))
    g1b = np.zeros(len(B), bool)
    for li, (lp, rl) in enumerate(zip(loops, ribs)):
        k = offsets[li]
        for le, r, m, spl in zip(lp.edges, rl, fem_segs[li], pc_splines[li]):
            j = slice(0, 2 * sub * m, 2 * sub)           # FEM vertex j is sample 2*sub*j
            speed = np.linalg.norm(spl(r.t[j], 1), axis=1)  # |dp/dt| in the domain
            dCds[k:k + m] = r.D[j] / speed[:, None]          # dC/dsigma, traversal direction
            Tb[k:k + m] = r.R[j]
            g1b[k:k + m] = _continuity(le, opts) == "G1" and r.has_face
            k += m
    # fallback cross derivative (G0 sides): the harmonic extension's normal derivative
    d_harm = (normal_derivative(mesh.V, mesh.F, mesh.loops, harmonic(L, B, u0))
              if not g1b.all() else None)
    d0 = np.zeros((len(B), 3))
    hits = np.zeros(len(B))
    for sd, lpar in zip(sides, params):
        gi = offsets[sd.loop] + sd.idx
        Ls = float(np.linalg.norm(np.diff(mesh.V[B[gi]], axis=0), axis=1).sum())
        Rs = dCds[gi] * Ls
        dh = np.where(np.abs(lpar.dh_dn) > 1e-12, lpar.dh_dn, 1e-12)
        w = opts.tension * np.linalg.norm(dCds[gi], axis=1) / dh
        Rh = w[:, None] * Tb[gi]
        d = lpar.ds_dn[:, None] * Rs + lpar.dh_dn[:, None] * Rh
        if d_harm is not None:
            d = np.where(g1b[gi][:, None], d, d_harm[gi])
        d0[gi] += d
        hits[gi] += 1
    d0 /= hits[:, None]
    solver = BiharmonicSolver(mesh, L, M, Nb)
    U = solver.solve(u0, d0)
    interior = np.setdiff1d(np.arange(len(mesh.V)), B)

    # -- fit
    surf, rep = fit_surface(np.vstack(bnd_uv), np.vstack(bnd_X), np.vstack(bnd_N),
                            mesh.V[interior], U[interior],
                            np.vstack(chk_uv), np.vstack(chk_X), np.vstack(chk_N),
                            opts.tolerance, opts.angle_tolerance,
                            max_refinements=opts.max_refinements,
                            quad_uv=mesh.V[mesh.F].mean(axis=1), quad_w=triangle_areas(mesh.V, mesh.F),
                            breaks_uv=np.array(breaks).reshape(-1, 2))
    # the fit's normal must agree with the neighbours' (orientation-preserving domain)
    allN = np.vstack(bnd_N)
    good = np.isfinite(allN).all(1)
    if good.any():
        sgn = float(np.median((surf.normals(np.vstack(bnd_uv)[good]) * allN[good]).sum(1)))
        if sgn < 0:
            raise FillError("the fitted patch is oriented against the faces around the hole; "
                            "are the hole's faces consistently oriented?")
    gs = bspline_surface(surf)
    face = make_face(gs, loops, pcurves)
    cont = {le.index: _continuity(le, opts) for lp in loops for le in lp.edges}
    figs = measure_edges(face, loops, cont, samples=chk_t)
    settle_tolerances(loops, figs)
    return HoleFill(face, loops, figs, rep, len(mesh.V), dom.method, notes)
