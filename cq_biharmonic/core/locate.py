"""Where 3D points lie over the domain: closest points on a patch's triangle mesh.

A point the patch must pass through is given in model space; the solve needs it as
a point of the planar domain.  Its domain position is taken from the patch without
the constraint: the foot point of the closest point on the triangle mesh whose
vertices are the patch points U over the domain vertices V, in barycentric
coordinates of that triangle (the patch's own parameterisation, so points and
curves close to the unconstrained patch land where it passes).  numpy only.
"""
from __future__ import annotations

import numpy as np


def _closest_on_triangles(p: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (#t,3) of the closest point to p (3,) on each triangle
    (A, B, C: #t by 3 corners), by the regions of Ericson's "Real-Time Collision
    Detection", 5.1.5, vectorised over the triangles."""
    ab, ac, ap = B - A, C - A, p - A
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp, cp = p - B, p - C
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    out = np.empty((len(A), 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        den = va + vb + vc
        v, w = vb / den, vc / den                                # inside the face
        out[:] = np.column_stack((1 - v - w, v, w))
        regions = [
            (vc <= 0) & (d1 >= 0) & (d3 <= 0), lambda: _edge(d1 / (d1 - d3), 0, 1),   # edge AB
            (vb <= 0) & (d2 >= 0) & (d6 <= 0), lambda: _edge(d2 / (d2 - d6), 0, 2),   # edge AC
            (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
            lambda: _edge((d4 - d3) / ((d4 - d3) + (d5 - d6)), 1, 2),                 # edge BC
        ]
        for mask, f in zip(regions[0::2], regions[1::2]):
            if mask.any():
                out[mask] = f()[mask]
        for mask, k in (((d1 <= 0) & (d2 <= 0), 0), ((d3 >= 0) & (d4 <= d3), 1), ((d6 >= 0) & (d5 <= d6), 2)):
            out[mask] = np.eye(3)[k]                             # a corner
    return out


def _edge(t: np.ndarray, i: int, j: int) -> np.ndarray:
    """Barycentric coordinates (#t,3) of the points (1 - t) corner i + t corner j."""
    out = np.zeros((len(t), 3))
    out[:, i], out[:, j] = 1 - t, t
    return out


def closest_points(V: np.ndarray, F: np.ndarray, U: np.ndarray,
                   X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closest points to X on the triangle mesh (F, U) and their domain positions.

    Args:
        V: (#V,2) domain positions of the mesh vertices.
        F: (#F,3) triangles.
        U: (#V,3) patch points at the vertices.
        X: (#p,3) points in model space.

    Returns:
        (uv (#p,2) domain positions of the foot points, Y (#p,3) the foot points,
        dist (#p,) |X - Y|).
    """
    X = np.asarray(X, float).reshape(-1, 3)
    A, B, C = U[F[:, 0]], U[F[:, 1]], U[F[:, 2]]
    # only triangles whose bounding sphere can hold the nearest point are tested
    centre = (A + B + C) / 3.0
    radius = np.sqrt(np.max([((P - centre) ** 2).sum(1) for P in (A, B, C)], axis=0))
    uv, Y, dist = np.empty((len(X), 2)), np.empty((len(X), 3)), np.empty(len(X))
    for k, p in enumerate(X):
        dc = np.linalg.norm(centre - p, axis=1)
        bound = (dc + radius).min()
        cand = np.flatnonzero(dc - radius <= bound)
        bary = _closest_on_triangles(p, A[cand], B[cand], C[cand])
        pts = bary[:, :1] * A[cand] + bary[:, 1:2] * B[cand] + bary[:, 2:] * C[cand]
        d = np.linalg.norm(pts - p, axis=1)
        d = np.where(np.isfinite(d), d, np.inf)       # degenerate triangles lose
        j = int(np.argmin(d))
        tri = F[cand[j]]
        uv[k] = bary[j] @ V[tri]
        Y[k], dist[k] = pts[j], d[j]
    return uv, Y, dist


def smooth_track(uv: np.ndarray, spans: int) -> np.ndarray:
    """The domain track (#k,2) of a curve's foot points, smoothed: a least-squares cubic
    B-spline with ``spans`` uniform spans in the samples' index (the curve's own,
    near-uniform arc length), evaluated at the samples, ends kept.

    Foot points on a triangle mesh move with kinks where the curve crosses triangle
    edges; a surface through the curve's points at such positions would have to
    wrinkle along it, so the track the fit sees must be smooth."""
    from .fit import basis, knot_vector
    k = len(uv)
    s = np.linspace(0.0, 1.0, k)
    spans = int(max(1, min(spans, (k - 1) // 3)))
    t = knot_vector(np.linspace(0.0, 1.0, spans + 1), 3)
    B = basis(s, t, 3).toarray()
    # the ends exactly: eliminate the first and last coefficient (clamped: they are the ends)
    inner = B[:, 1:-1]
    rhs = uv - np.outer(B[:, 0], uv[0]) - np.outer(B[:, -1], uv[-1])
    c = np.linalg.lstsq(inner, rhs, rcond=None)[0]
    return B @ np.vstack([uv[0], c, uv[-1]])
