"""The package's own quality mesher: constrained Delaunay refinement with numpy and scipy.

An alternative to Shewchuk's Triangle for users who cannot accept Triangle's licence
(research and non-commercial use only), selected by ``cq_biharmonic.core.mesh.MESHER
= "scipy"`` (see :func:`cq_biharmonic.core.mesh.triangulate`).  It meets the same
contract: the given points are the first vertices, unchanged and in order; no point is
added on a boundary loop (Triangle's switch Y); interior polylines are kept as chains
of edges (split where a new point would encroach on them); holes; an area bound.

The interior starts as a triangular lattice whose equilateral triangles have a fixed
fraction of ``max_area`` (so that ``default_max_area`` gives about the vertex count
asked), kept about a spacing (or a segment's length, where the boundary is sampled more
coarsely) away from the constraints.  Then, round by
round, the constrained Delaunay triangulation of all points is built
(:mod:`cq_biharmonic.core.cdt`, on Qhull), and a new point is put into every triangle
that is too large or has an angle below the bound (Ungor's off-centre: the
circumcentre, moved towards the shortest edge where that is enough for the bound),
unless the point is hidden from its triangle by a segment, lies next to an accepted
point of the same round, or the small angle is one between two segments (an input
angle, which no point can improve).  A point that encroaches on an interior polyline
(lies in the diametral circle of one of its segments) splits that segment at its
midpoint instead.  It stops when no triangle is bad, no new point can be placed, or
(after a dozen rounds) a round would add under 0.1% more points.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..errors import FillError
from .cdt import constrained_delaunay, edge_codes, inside, orient

# Fraction of max_area that the lattice's equilateral triangles have, a little above
# Triangle's (mesh._AREA_FILL) for the points the refinement adds near the boundary: with
# it default_max_area(loops, 1500) gives 1488-1523 vertices on the sample holes.
AREA_FILL = 0.645
# Lattice points closer than this many spacings to a segment or interior point are left out.
_CLEARANCE = 0.75
# Candidates closer than this fraction of their size to an accepted one wait a round.
_CONFLICT = 0.75
_MAX_ROUNDS = 60
# From this round on, a round that would add fewer than 0.1% more vertices ends it (a few
# unfixable triangles at small input angles would otherwise cost a Qhull run each).
_LATE = 12
# Off-centres are placed for a bound this many degrees above the one asked, so that the
# triangles they make do not fall just short of it (which starts chains of refinement).
_MARGIN = 2.0


def refine(P: np.ndarray, loop_segments: np.ndarray, curve_segments: np.ndarray,
           max_area: float | None, min_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Quality triangulation of the domain bounded by the loop segments.

    Args:
        P: #P by 2 given points: the loops' points, then interior points and polylines.
        loop_segments: #S by 2 directed loop segments (the domain on their left).
        curve_segments: #C by 2 segments of the interior polylines (may be split).
        max_area: largest triangle area away from the loops, or None.
        min_angle: smallest angle asked, in degrees (0 for none).

    Returns:
        (V, F): #V by 2 vertices (V[:#P] = P), #F by 3 counter-clockwise triangles.

    Raises:
        FillError: loops that cross or touch, duplicate points, or no triangle inside.
    """
    P = np.asarray(P, dtype=float)
    h = None if max_area is None else float(np.sqrt(4.0 * AREA_FILL * max_area / np.sqrt(3.0)))
    V = np.vstack([P, _lattice(P, loop_segments, curve_segments, h)]) if h else P.copy()
    curves = np.asarray(curve_segments, np.intp).reshape(-1, 2)
    for rounds in range(_MAX_ROUNDS):
        segments = np.vstack([loop_segments, curves]).astype(np.intp)
        T, N = constrained_delaunay(V, segments)
        F = T[inside(T, N, loop_segments, len(V))]
        if len(F) == 0:
            raise FillError("no triangle inside the loops: check that they enclose a region")
        bad = _bad(V, F, segments, max_area, min_angle)
        if not bad.any():
            break
        new, curves = _new_points(V, F[bad], segments, len(loop_segments), curves, min_angle, h)
        if len(new) == 0 or rounds >= _LATE and len(new) < 1e-3 * len(V):
            break
        V = np.vstack([V, new])
    return V, F


def _angles(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """#F by 3 angles (radians) of the triangles at their corners F[:, c]."""
    A = np.empty(F.shape)
    for c in range(3):
        a = V[F[:, (c + 1) % 3]] - V[F[:, c]]
        b = V[F[:, (c + 2) % 3]] - V[F[:, c]]
        A[:, c] = np.arctan2(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.einsum("ij,ij->i", a, b))
    return A


def _bad(V: np.ndarray, F: np.ndarray, segments: np.ndarray, max_area: float | None,
         min_angle: float) -> np.ndarray:
    """(#F,) whether each triangle needs a new point: larger than max_area, or an angle
    below min_angle (degrees) that is not an input angle between two segments."""
    bad = np.zeros(len(F), bool)
    if max_area is not None:
        bad |= 0.5 * orient(V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]) > max_area
    if min_angle > 0:
        A = _angles(V, F)
        c = np.argmin(A, axis=1)
        r = np.flatnonzero(A[np.arange(len(F)), c] < np.radians(min_angle) - 1e-9)  # 30-30-120: not bad
        apex, b1, b2 = F[r, c[r]], F[r, (c[r] + 1) % 3], F[r, (c[r] + 2) % 3]
        n = len(V)
        seg = edge_codes(segments, n)
        both = (np.isin(edge_codes(np.column_stack([apex, b1]), n), seg)
                & np.isin(edge_codes(np.column_stack([apex, b2]), n), seg))
        bad[r[~both]] = True
    return bad


def _offcentres(V: np.ndarray, F: np.ndarray, min_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Ungor's off-centres of triangles F (#F by 3) and their sizes.

    The circumcentre, moved along the bisector of the shortest edge to where the triangle
    it makes with that edge has the angle bound, when it is farther than that.

    Returns:
        (C, size): #F by 2 points and (#F,) their distances to the shortest edge's ends.
    """
    A, B, Cc = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    b, c = B - A, Cc - A
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    centre = A + np.column_stack([c[:, 1] * bb - b[:, 1] * cc, b[:, 0] * cc - c[:, 0] * bb]) / d[:, None]
    P = np.stack([A, B, Cc], axis=1)
    L = np.linalg.norm(P[:, [1, 2, 0]] - P, axis=2)          # edge k from corner k to k+1
    k = np.argmin(L, axis=1)
    r = np.arange(len(F))
    p, q = P[r, k], P[r, (k + 1) % 3]
    m, l = 0.5 * (p + q), L[r, k]
    to_c = centre - m
    dist = np.linalg.norm(to_c, axis=1)
    if min_angle > 0:
        cos = np.cos(np.radians(min_angle + _MARGIN))
        reach = 0.475 * np.sqrt((1.0 + cos) / (1.0 - cos)) * l
        far = dist > reach
        centre[far] = m[far] + to_c[far] * (reach[far] / dist[far])[:, None]
    return centre, np.linalg.norm(centre - p, axis=1)


def _new_points(V: np.ndarray, F: np.ndarray, segments: np.ndarray, n_loop: int, curves: np.ndarray,
                min_angle: float, h: float | None) -> tuple[np.ndarray, np.ndarray]:
    """The points to add for the bad triangles F (#F by 3), and the interior polylines'
    segments after the splits.

    Args:
        V: #V by 2 vertices.
        segments: #S by 2 constrained segments, the n_loop loop segments first.
        curves: #C by 2 the interior polylines' segments (segments[n_loop:]).
        h: the lattice spacing (None without an area bound); no point is placed closer
            than 0.3 times the smaller of it and the shortest segment to its triangle's
            corners, which ends the refinement at small input angles.

    Returns:
        (new, curves): #N by 2 points (vertices len(V), ...), and the #C' by 2 segments.
    """
    C, size = _offcentres(V, F, min_angle)
    L = np.linalg.norm(V[segments[:, 1]] - V[segments[:, 0]], axis=1)
    ok = size > 0.3 * min(float(L.min()), h or np.inf)
    loops = segments[:n_loop]
    hit = _squeezed(V, loops, C, ok, min_angle)
    C[hit >= 0], size[hit >= 0] = _apexes(V, loops[hit[hit >= 0]])
    ok &= ~_blocked(V, segments, V[F].mean(axis=1), C, ok)
    ok &= _squeezed(V, loops, C, ok, min_angle) < 0
    split = np.zeros(len(curves), bool)
    if len(curves):
        hit = _encroached(V, curves, C, ok)
        split[hit[hit >= 0]] = True
        ok &= hit < 0
    d, _ = cKDTree(V).query(C)
    ok &= d > 0.3 * size
    idx = np.flatnonzero(ok)
    idx = idx[_independent(C[idx], size[idx])]
    new = [C[idx]]
    if split.any():
        a, b = curves[split, 0], curves[split, 1]
        mids = np.arange(len(V) + len(idx), len(V) + len(idx) + len(a))
        new.append(0.5 * (V[a] + V[b]))
        curves = np.vstack([curves[~split], np.column_stack([a, mids]), np.column_stack([mids, b])])
    return np.vstack(new), curves


def _pairs(V: np.ndarray, segments: np.ndarray, X: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(i, j): the pairs of points X[i] (#X by 2) and segments j (#S by 2 into V) with the
    segment's midpoint within radius[i] plus half the longest segment of X[i]."""
    a, b = V[segments[:, 0]], V[segments[:, 1]]
    half = 0.5 * float(np.linalg.norm(b - a, axis=1).max())
    near = cKDTree(0.5 * (a + b)).query_ball_point(X, radius + half)
    counts = np.array([len(x) for x in near], np.intp)
    i = np.repeat(np.arange(len(X)), counts)
    j = np.concatenate([np.asarray(x, np.intp) for x in near]) if counts.sum() else np.zeros(0, np.intp)
    return i, j


def _blocked(V: np.ndarray, segments: np.ndarray, G: np.ndarray, C: np.ndarray, todo: np.ndarray) -> np.ndarray:
    """(#C,) whether the path from G[k] (inside the domain) to C[k] crosses or touches a
    segment (#S by 2 into V); only the rows where ``todo`` is set are tested."""
    out = np.zeros(len(C), bool)
    k = np.flatnonzero(todo)
    if k.size == 0:
        return out
    i, j = _pairs(V, segments, 0.5 * (G[k] + C[k]), 0.5 * np.linalg.norm(C[k] - G[k], axis=1))
    g, c = G[k[i]], C[k[i]]
    a, b = V[segments[j, 0]], V[segments[j, 1]]
    o1, o2 = orient(a, b, g), orient(a, b, c)
    o3, o4 = orient(g, c, a), orient(g, c, b)
    crossing = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    out[k[i[crossing]]] = True
    return out


def _squeezed(V: np.ndarray, loops: np.ndarray, C: np.ndarray, todo: np.ndarray,
              min_angle: float) -> np.ndarray:
    """(#C,) the index of a loop segment (#S by 2 into V, the domain on its left) that
    C[k] would make a triangle with an angle at the segment's ends below the bound
    (min_angle degrees, at least 10), lying over the segment on the domain's side; or
    -1.  Only rows where ``todo`` is set are tested."""
    out = np.full(len(C), -1, np.intp)
    k = np.flatnonzero(todo)
    if k.size == 0:
        return out
    i, j = _pairs(V, loops, C[k], np.zeros(k.size))
    a, b, c = V[loops[j, 0]], V[loops[j, 1]], C[k[i]]
    ab = b - a
    h = orient(a, b, c)
    t = np.einsum("ij,ij->i", c - a, ab) / np.einsum("ij,ij->i", ab, ab)
    tan = np.tan(np.radians(max(min_angle, 10.0)))
    base = np.linalg.norm(ab, axis=1)
    # height over the segment below tan(bound) times the distance to the nearer end
    low = (h > 0) & (t > 0) & (t < 1) & (h / base < tan * base * np.minimum(t, 1 - t))
    out[k[i[low]]] = j[low]
    return out


def _apexes(V: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The apexes of the equilateral triangles on the left of segments (#S by 2 into V),
    and their sizes (the segments' lengths): (#S by 2, (#S,))."""
    a, b = V[segments[:, 0]], V[segments[:, 1]]
    d = b - a
    return 0.5 * (a + b) + np.sqrt(3.0) / 2.0 * np.column_stack([-d[:, 1], d[:, 0]]), np.linalg.norm(d, axis=1)


def _encroached(V: np.ndarray, curves: np.ndarray, C: np.ndarray, todo: np.ndarray) -> np.ndarray:
    """(#C,) the index of an interior-polyline segment (#K by 2 into V) in whose
    diametral circle C[k] lies, or -1; only rows where ``todo`` is set are tested."""
    out = np.full(len(C), -1, np.intp)
    k = np.flatnonzero(todo)
    if k.size == 0:
        return out
    i, j = _pairs(V, curves, C[k], np.zeros(k.size))
    a, b = V[curves[j, 0]], V[curves[j, 1]]
    inside_circle = np.einsum("ij,ij->i", a - C[k[i]], b - C[k[i]]) < 0
    out[k[i[inside_circle]]] = j[inside_circle]
    return out


def _independent(C: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Indices of candidates C (#C by 2) that keep apart: largest first, each taken unless
    an earlier taken one lies within _CONFLICT times its size."""
    order = np.argsort(-size, kind="stable")
    near = cKDTree(C).query_ball_point(C, _CONFLICT * size)
    taken = np.zeros(len(C), bool)
    for k in order:
        if not any(taken[j] for j in near[k]):
            taken[k] = True
    return np.flatnonzero(taken)


def _lattice(P: np.ndarray, loop_segments: np.ndarray, curve_segments: np.ndarray, h: float) -> np.ndarray:
    """Points of a triangular lattice of spacing h inside the loops, at least _CLEARANCE h
    away from every segment and given point.

    Args:
        P: #P by 2 given points; loop_segments (#S by 2) and curve_segments (#C by 2)
            index them.

    Returns:
        #L by 2 lattice points.
    """
    lo, hi = P.min(axis=0), P.max(axis=0)
    dy = h * np.sqrt(3.0) / 2.0
    rows = np.arange(0.5 * dy + lo[1], hi[1], dy)
    nx = int(np.ceil((hi[0] - lo[0]) / h)) + 1
    if rows.size * nx > 50_000_000:
        raise FillError("max_area is too small for the domain: the mesh would have over 50 million vertices")
    a, b = P[loop_segments[:, 0]], P[loop_segments[:, 1]]
    out = []
    for k, y in enumerate(rows):
        x = lo[0] + h * (np.arange(nx) + 0.5 * (k % 2))
        straddle = (a[:, 1] > y) != (b[:, 1] > y)
        sa, sb = a[straddle], b[straddle]
        xs = np.sort(sa[:, 0] + (y - sa[:, 1]) * (sb[:, 0] - sa[:, 0]) / (sb[:, 1] - sa[:, 1]))
        x = x[np.searchsorted(xs, x) % 2 == 1]
        out.append(np.column_stack([x, np.full(x.size, y)]))
    X = np.vstack(out) if out else np.zeros((0, 2))
    if len(X) == 0:
        return X
    S, L = _samples(P, np.vstack([loop_segments, curve_segments]).astype(np.intp), h)
    reach = _CLEARANCE * max(h, float(L.max()))
    d, j = cKDTree(S).query(X, distance_upper_bound=reach)   # inf beyond the bound
    far = np.isinf(d)
    far[~far] = d[~far] >= _CLEARANCE * np.maximum(h, L[j[~far]])
    return X[far]


def _samples(P: np.ndarray, segments: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The given points P (#P by 2) and points every h/4 or closer along the segments
    (#S by 2), and the local spacing at each: the longest segment at a given point (h
    for a point on none), the segment's length along it.  Returns (#X by 2, (#X,))."""
    a, b = P[segments[:, 0]], P[segments[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    n = np.maximum(1, np.ceil(4.0 * length / h).astype(np.intp))
    t = np.concatenate([np.arange(m) / m for m in n])
    s = np.repeat(np.arange(len(segments)), n)
    at_point = np.full(len(P), h)
    np.maximum.at(at_point, segments.ravel(), np.repeat(length, 2))
    return np.vstack([P, a[s] + t[:, None] * (b[s] - a[s])]), np.concatenate([at_point, length[s]])
