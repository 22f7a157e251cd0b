"""Constrained Delaunay triangulation on top of scipy's Delaunay (Qhull).

Qhull triangulates the convex hull of the points without constraints.  A
segment that is not an edge of that triangulation is recovered by edge flips
(Sloan's algorithm: flip the edges it crosses, in a convex quadrilateral, until
none does), and the edges that the flips made are flipped back towards
Delaunay (Lawson) wherever no segment is in the way, so the result is the
constrained Delaunay triangulation.  No point is ever added.  The triangles
inside the domain are those reached from the left side of a loop segment
without crossing one (outer loop counter-clockwise, holes clockwise).

numpy and scipy only (the package's permissively licensed mesher; see
:mod:`cq_biharmonic.core.refine`).
"""

from __future__ import annotations

from collections import deque

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay

from ..errors import FillError

_CROSS = ("the loops cross or touch each other (a segment of the domain crosses another "
          "segment or passes through a vertex)")


def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the signed area of triangles (a, b, c): positive when counter-clockwise.

    Args:
        a, b, c: (..., 2) points.

    Returns:
        (...,) the cross products (b - a) x (c - a).
    """
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def edge_codes(E: np.ndarray, n: int) -> np.ndarray:
    """(#E,) int64 codes of undirected edges E (#E by 2 vertex indices) among n vertices."""
    E = np.sort(np.asarray(E, dtype=np.int64), axis=1)
    return E[:, 0] * n + E[:, 1]


class _Triangulation:
    """A triangulation being flipped: triangles T (#T by 3, counter-clockwise), neighbours N
    (#T by 3, N[t, i] the triangle across the edge opposite T[t, i], -1 on the hull), one
    triangle per vertex (vt, (#V,)), and the constrained edges' codes."""

    def __init__(self, V: np.ndarray, T: np.ndarray, N: np.ndarray, fixed: set[int]) -> None:
        self.V, self.T, self.N, self.fixed = V, T, N, fixed
        self.n = len(V)
        self.vt = np.full(self.n, -1, np.intp)
        self.vt[T.ravel()] = np.repeat(np.arange(len(T)), 3)
        self.alive = np.ones(len(T), bool)

    def code(self, u: int, v: int) -> int:
        return min(u, v) * self.n + max(u, v)

    def orient(self, a: int, b: int, c: int) -> float:
        return float(orient(self.V[a], self.V[b], self.V[c]))

    def around(self, u: int) -> list[int]:
        """The triangles around vertex u, counter-clockwise where the fan is open at the hull."""
        T, N = self.T, self.N
        t0 = int(self.vt[u])
        out = [t0]
        t = t0
        while True:                       # counter-clockwise: across the edge (u, T[t, i+2])
            t = int(N[t, (list(T[t]).index(u) + 1) % 3])
            if t < 0 or t == t0:
                break
            out.append(t)
        if t < 0:                         # open fan: the clockwise side too
            t = t0
            while True:
                t = int(N[t, (list(T[t]).index(u) + 2) % 3])
                if t < 0:
                    break
                out.insert(0, t)
        return out

    def find_edge(self, u: int, v: int) -> tuple[int, int]:
        """(t, i): a triangle t with edge (u, v), opposite its vertex T[t, i]; (-1, -1) if none."""
        for t in self.around(u):
            row = list(self.T[t])
            if v in row:
                return t, 3 - row.index(u) - row.index(v)
        return -1, -1

    def flip(self, t: int, i: int) -> tuple[int, int]:
        """Flip the edge opposite T[t, i]; return the new edge's end points (w1, w2)."""
        T, N = self.T, self.N
        w1, p, q = int(T[t, i]), int(T[t, (i + 1) % 3]), int(T[t, (i + 2) % 3])
        s = int(N[t, i])
        j = list(N[s]).index(t)
        w2 = int(T[s, j])                 # s = (w2, q, p)
        A, B = int(N[t, (i + 2) % 3]), int(N[t, (i + 1) % 3])      # across (w1, p), (q, w1)
        C, D = int(N[s, (j + 2) % 3]), int(N[s, (j + 1) % 3])      # across (w2, q), (p, w2)
        T[t] = (w1, p, w2)
        N[t] = (D, s, A)
        T[s] = (w2, q, w1)
        N[s] = (B, t, C)
        if D >= 0:
            N[D, list(N[D]).index(s)] = t
        if B >= 0:
            N[B, list(N[B]).index(t)] = s
        self.vt[[w1, p, w2]] = t
        self.vt[q] = s
        return w1, w2

    def convex(self, t: int, i: int) -> bool:
        """Whether the quadrilateral of the two triangles at the edge opposite T[t, i] is
        strictly convex (so that the edge can be flipped)."""
        T = self.T
        s = int(self.N[t, i])
        if s < 0:
            return False
        w1, p, q = int(T[t, i]), int(T[t, (i + 1) % 3]), int(T[t, (i + 2) % 3])
        w2 = int(T[s, list(self.N[s]).index(t)])
        return self.orient(w1, p, w2) > 0 and self.orient(w2, q, w1) > 0

    def flat(self, t: int) -> int:
        """For a triangle t of zero area, the local index of its middle vertex (the one
        between the other two); -1 for a proper triangle."""
        P = self.V[self.T[t]]
        L2 = float(np.max(np.sum((P[[1, 2, 0]] - P) ** 2, axis=1)))
        if abs(float(orient(P[0], P[1], P[2]))) > 1e-13 * L2:
            return -1
        dots = [float(np.dot(P[(k + 1) % 3] - P[k], P[(k + 2) % 3] - P[k])) for k in range(3)]
        return int(np.argmin(dots))

    def remove(self, t: int) -> None:
        """Remove triangle t from the hull (a flat triangle whose long edge is a hull edge)."""
        for i in range(3):
            s = int(self.N[t, i])
            if s >= 0:
                self.N[s, list(self.N[s]).index(t)] = -1
                for v in self.T[s]:
                    self.vt[v] = s
        self.alive[t] = False
        if np.any(self.vt[self.T[t]] == t):
            raise FillError("the points are degenerate: all of them lie on one line")

    def unflatten(self, flats: np.ndarray) -> list[tuple[int, int]]:
        """Remove Qhull's zero-area triangles (along collinear hull points): flip the long
        edge where a proper triangle lies across it, drop the triangle where it is a hull
        edge.  Returns the edges the flips made."""
        queue = deque(int(t) for t in flats)
        made: list[tuple[int, int]] = []
        stall = 0
        while queue and stall <= len(queue):
            t = queue.popleft()
            i = self.flat(t) if self.alive[t] else -1
            if i < 0:
                continue
            s = int(self.N[t, i])
            if s < 0:
                self.remove(t)
            elif self.convex(t, i):
                made.append(self.flip(t, i))
                queue.extend((t, s))
            else:
                queue.append(t)
                stall += 1
                continue
            stall = 0
        if queue:
            raise FillError("the points are degenerate: Qhull's triangulation has zero-area triangles left")
        return made

    def compact(self) -> tuple[np.ndarray, np.ndarray]:
        """(T, N) of the live triangles, renumbered."""
        new = np.cumsum(self.alive) - 1
        new = np.append(new, -1)           # index -1 stays -1
        N = self.N[self.alive]
        return self.T[self.alive], np.where(N >= 0, new[N], -1)

    def incircle(self, t: int, i: int) -> bool:
        """Whether the vertex across the edge opposite T[t, i] lies strictly inside the
        circumcircle of t (the edge is then not locally Delaunay)."""
        s = int(self.N[t, i])
        if s < 0:
            return False
        w2 = int(self.T[s, list(self.N[s]).index(t)])
        P = self.V[self.T[t]] - self.V[w2]
        d = P[:, 0] ** 2 + P[:, 1] ** 2
        det = (P[0, 0] * (P[1, 1] * d[2] - d[1] * P[2, 1]) - P[0, 1] * (P[1, 0] * d[2] - d[1] * P[2, 0])
               + d[0] * (P[1, 0] * P[2, 1] - P[1, 1] * P[2, 0]))
        scale = float(np.max(d))
        return bool(det > 1e-12 * scale * scale)

    def crossed_edges(self, a: int, b: int) -> list[tuple[int, int]]:
        """The edges that the open segment a-b crosses, from a to b (empty when a-b is an edge).

        Raises:
            FillError: a vertex lies on the segment, or the segment crosses a constrained edge.
        """
        T = self.T
        for t in self.around(a):
            i = list(T[t]).index(a)
            u, v = int(T[t, (i + 1) % 3]), int(T[t, (i + 2) % 3])
            if b in (u, v):
                return []
            ou, ov = self.orient(a, b, u), self.orient(a, b, v)
            if ou == 0 and self._between(a, u, b) or ov == 0 and self._between(a, v, b):
                raise FillError(_CROSS)
            if ou < 0 < ov:
                break
        else:
            raise FillError(_CROSS)
        crossed = []
        while True:                       # t has the crossed edge (u, v) opposite vertex i
            if self.code(u, v) in self.fixed:
                raise FillError(_CROSS)
            crossed.append((u, v))
            s = int(self.N[t, i])
            if s < 0:
                raise FillError(_CROSS)
            j = list(self.N[s]).index(t)
            w = int(T[s, j])
            if w == b:
                return crossed
            ow = self.orient(a, b, w)
            if ow == 0:
                raise FillError(_CROSS)
            t = s
            if ow > 0:                    # leaves s through (u, w)
                v, i = w, list(T[s]).index(v)
            else:                         # through (w, v)
                u, i = w, list(T[s]).index(u)

    def _between(self, a: int, p: int, b: int) -> bool:
        """Whether p (collinear with a, b) lies strictly between a and b."""
        d = self.V[b] - self.V[a]
        x = float(np.dot(self.V[p] - self.V[a], d))
        return 0.0 < x < float(np.dot(d, d))

    def recover(self, a: int, b: int) -> list[tuple[int, int]]:
        """Make a-b an edge by flips (Sloan); return the edges the flips made, other than a-b."""
        queue = deque(self.crossed_edges(a, b))
        made: list[tuple[int, int]] = []
        budget = 20 * (len(queue) + 2) ** 2
        while queue:
            budget -= 1
            if budget < 0:
                raise FillError(_CROSS)
            u, v = queue.popleft()
            t, i = self.find_edge(u, v)
            if t < 0 or not self.convex(t, i):
                queue.append((u, v))
                continue
            w1, w2 = self.flip(t, i)
            if a in (w1, w2) or b in (w1, w2):
                made.append((w1, w2))
                continue
            o1, o2 = self.orient(a, b, w1), self.orient(a, b, w2)
            if o1 * o2 < 0:
                queue.append((w1, w2))
            else:
                made.append((w1, w2))
        return made

    def lawson(self, edges: list[tuple[int, int]]) -> None:
        """Flip the given edges and those around them until every unconstrained edge among
        them is locally Delaunay."""
        stack = list(edges)
        budget = 50 * len(self.T) + 100
        while stack:
            u, v = stack.pop()
            if self.code(u, v) in self.fixed:
                continue
            t, i = self.find_edge(u, v)
            if t < 0 or not self.incircle(t, i) or not self.convex(t, i):
                continue
            budget -= 1
            if budget < 0:
                raise FillError("the constrained Delaunay triangulation did not settle (degenerate input)")
            w1, w2 = self.flip(t, i)      # now t = (w1, p, w2), s = N[t, 1] = (w2, q, w1)
            p, q = int(self.T[t, 1]), int(self.T[int(self.N[t, 1]), 1])
            stack += [(w1, p), (p, w2), (w2, q), (q, w1)]


def constrained_delaunay(V: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Constrained Delaunay triangulation of points V with the given segments as edges.

    Args:
        V: #V by 2 points, distinct.
        segments: #S by 2 vertex indices of the edges the triangulation must have; they
            may not cross one another nor pass through a vertex.

    Returns:
        (T, N): #T by 3 counter-clockwise triangles covering the convex hull of V, and
        their neighbours (N[t, i] across the edge opposite T[t, i], -1 on the hull).

    Raises:
        FillError: duplicate points, or segments that cross or pass through a vertex.
    """
    T, N, flats = _qhull(V)
    n = len(V)
    codes = edge_codes(segments, n)
    tr = _Triangulation(V, T, N, set(codes.tolist()))
    made = tr.unflatten(flats) if flats.size else []
    if flats.size:
        T, N = tr.compact()
        tr = _Triangulation(V, T, N, tr.fixed)
    have = edge_codes(_edges_among(T, segments, n), n)
    for k in np.flatnonzero(~np.isin(codes, have)):
        made += tr.recover(int(segments[k, 0]), int(segments[k, 1]))
    tr.lawson(made)
    return T, N


def _edges_among(T: np.ndarray, segments: np.ndarray, n: int) -> np.ndarray:
    """The edges of triangles T (#T by 3) whose both ends are ends of segments (#S by 2), as
    #E by 2 vertex pairs (each interior edge twice): the only edges that can be segments."""
    mark = np.zeros(n, bool)
    mark[segments.ravel()] = True
    E = np.vstack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    return E[mark[E[:, 0]] & mark[E[:, 1]]]


def _qhull(V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Qhull's Delaunay triangulation of V (#V by 2): triangles (#T by 3, counter-clockwise),
    neighbours (#T by 3) and the indices of its zero-area triangles."""
    try:
        tri = Delaunay(V)
    except Exception as exc:  # QhullError and friends
        raise FillError(f"the points could not be triangulated ({exc})") from exc
    if len(tri.coplanar):
        raise FillError("two mesh points coincide: a point lies on the boundary or repeats another")
    T = tri.simplices.astype(np.intp)
    N = tri.neighbors.astype(np.intp)
    P = V[T]
    o = orient(P[:, 0], P[:, 1], P[:, 2])
    cw = o < 0
    T[cw] = T[cw][:, [0, 2, 1]]
    N[cw] = N[cw][:, [0, 2, 1]]
    L2 = np.max(np.sum((P[:, [1, 2, 0]] - P) ** 2, axis=2), axis=1)
    return T, N, np.flatnonzero(np.abs(o) <= 1e-13 * L2)


def inside(T: np.ndarray, N: np.ndarray, loop_segments: np.ndarray, n: int) -> np.ndarray:
    """Which triangles lie inside the domain bounded by the loops.

    The domain lies to the left of every loop segment (outer loop counter-clockwise,
    holes clockwise); a triangle is inside when it is reached from such a left side
    without crossing a loop segment.

    Args:
        T, N: #T by 3 triangles (counter-clockwise) and neighbours, as from
            :func:`constrained_delaunay` with the loop segments among its segments.
        loop_segments: #S by 2 directed loop segments (a, b), the domain on their left.
        n: number of vertices.

    Returns:
        (#T,) bool.

    Raises:
        FillError: a region lies both left and right of loop segments (loops that cross
            or touch, or an inner loop outside the outer one).
    """
    nt = len(T)
    directed = np.concatenate([T[:, 0] * n + T[:, 1], T[:, 1] * n + T[:, 2], T[:, 2] * n + T[:, 0]])
    owner = np.tile(np.arange(nt), 3)
    order = np.argsort(directed)
    directed, owner = directed[order], owner[order]
    a, b = loop_segments[:, 0].astype(np.int64), loop_segments[:, 1].astype(np.int64)

    def triangles_with(codes: np.ndarray) -> np.ndarray:
        k = np.clip(np.searchsorted(directed, codes), 0, len(directed) - 1)
        return owner[k[directed[k] == codes]]

    left, right = triangles_with(a * n + b), triangles_with(b * n + a)
    # adjacency across every edge that is not a loop segment
    t = np.repeat(np.arange(nt), 3)
    s = N.ravel()
    e = np.column_stack([T[:, [1, 2, 0]].ravel(), T[:, [2, 0, 1]].ravel()])
    mark = np.zeros(n, bool)
    mark[loop_segments.ravel()] = True
    keep = s >= 0
    maybe = np.flatnonzero(keep & mark[e[:, 0]] & mark[e[:, 1]])
    keep[maybe] = ~np.isin(edge_codes(e[maybe], n), edge_codes(loop_segments, n))
    graph = sp.coo_matrix((np.ones(int(keep.sum())), (t[keep], s[keep])), shape=(nt, nt))
    _, label = connected_components(graph, directed=False)
    good = np.zeros(label.max() + 1, bool)
    good[label[left]] = True
    if good[label[right]].any():
        raise FillError(
            "the mesh boundary differs from the given loops: loops cross or touch each "
            "other, or an inner loop lies outside the outer loop"
        )
    return good[label]
