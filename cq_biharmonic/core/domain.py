"""Planar domain: the hole's boundary loops mapped to the plane, point by point.

The methods (``method="auto"`` chooses among them):

``project``
    Orthogonal projection onto the plane whose normal is the length-weighted
    mean of the adjacent faces' normals along the boundary (the principal
    plane of the points when those normals cancel out).  It is exact and
    keeps the domain close to isometric for holes that are graphs over that
    plane.  It is accepted only if every projected loop is simple, the inner
    loops lie inside the outer one and apart, and no adjacent tangent plane
    is steeper than 85 degrees to the projection plane.

``develop``
    The curved-domain construction: each loop is developed into the plane
    keeping its chord lengths and its turning angles measured in the adjacent
    faces' tangent planes (its geodesic curvature).  By Gauss-Bonnet those
    angles do not add up to +-2 pi on a curved surface; the defect is spread
    along the loop in proportion to arc length, and the remaining closing gap
    is distributed linearly along the loop.  Inner loops are placed at the
    inverse-distance-weighted image of their 3D centroid, rotated to face the
    outer loop as they do in 3D, and scaled down if needed to fit inside with
    a margin.  This works for holes that no projection flattens: a cap
    wrapping past a sphere's equator, a band around a tube.

``rectangle``
    For a hole of one loop with four corners (a blend between two faces, a strip
    of a fillet): the four sides laid on a rectangle whose side lengths are the
    means of the opposite sides' lengths, every sample placed along its side in
    proportion to its chord length from the side's start corner.  The map is
    one to one by construction (the rectangle is convex and every side's samples
    advance along it), whatever the hole does in 3D; its sides are parameter
    lines of the fit's tensor grid, so a long thin strip (a fillet piece 50 times
    longer than wide, which a projection or a development turns into a thin
    curved band across a mostly empty grid) gets knot spans along and across it.
    ``auto`` takes it for such loops where the projection is not accepted or
    any adjacent tangent plane is steeper than RECTANGLE_STEEP to its plane.

``polygon``
    For a hole of one loop that neither projects nor develops without crossing itself
    (a group of faces wrapping round a corner): the loop laid round a circle by arc
    length, its corners the vertices of the polygon they span on it and the samples
    between two corners along the side between them, in proportion to their arc
    length (with fewer than three corners, on the circle itself).  A polygon whose
    vertices lie on a circle in order is convex, and every side's samples advance along
    it, so the boundary is simple and the map from the loop one to one whatever the
    hole does in 3D: it cannot cross itself (the mesh and the fit over it then cannot
    fold for the domain's sake; a fit can still fold where the data force it, at
    corners whose faces meet at a large angle).  It keeps lengths only along the loop,
    not across, so ``auto`` takes it last: for the hole filler's loops (corners known)
    where the projection and the development are not simple.

Loops come in fill-traversal order (the hole on the left seen from outside);
the result has the outer loop counter-clockwise and inner loops clockwise,
mirroring the plane when needed (reported as ``mirrored``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FillError
from .mesh import signed_area

#: auto keeps the projection when no adjacent tangent plane is steeper than this (degrees) to
#: its plane: on the test holes it stays closer to the removed faces than the development
#: does, even where the development is also valid.
PROJECT_MAX_STEEP = 85.0
#: auto lays a loop of four corners on a rectangle instead where an adjacent tangent plane
#: is steeper than this (degrees) to the projection plane: there the projected strip is
#: foreshortened and bent (a fillet round a corner), and the fit folded on the corpus'
#: fillets at 76 to 164 degrees.
RECTANGLE_STEEP = 60.0


@dataclass
class Domain:
    """Attributes:
        loops: per loop, (#m,2) domain points of the loop's samples.
        method: "project", "develop", "rectangle" or "polygon".
        mirrored: True when the plane was mirrored to make the outer loop CCW.
        plane: (4,3) for a projected domain, the rows origin, e1, e2, n of its plane (a
            domain point (u, v) lies over origin + u e1 + v e2, mirroring included); None
            for a developed one.
        fine: for a developed domain, per loop (#2m,2) the development at twice the
            samples' density (``loops`` are its even points), or None: the points between
            the samples then come from a spline through them (see :func:`develop_fine`).
    """
    loops: list[np.ndarray]
    method: str
    mirrored: bool
    plane: np.ndarray | None = None
    fine: list[np.ndarray] | None = None


def _segments_cross(P: np.ndarray, Q: np.ndarray, same: bool, block: int = 32) -> bool:
    """Do segments of closed polyline P cross segments of Q (excluding shared ends if same)?

    Segments are tested in blocks of ``block`` consecutive ones, and only block pairs
    whose bounding boxes overlap are compared, so a dense smooth loop costs about
    linear time."""
    a, b = P, np.roll(P, -1, axis=0)
    c, d = Q, np.roll(Q, -1, axis=0)

    def boxes(s, e):
        lo, hi = np.minimum(s, e), np.maximum(s, e)
        nb = -(-len(s) // block)
        pad = nb * block - len(s)
        lo = np.concatenate((lo, np.repeat(lo[-1:], pad, 0))).reshape(nb, block, 2).min(1)
        hi = np.concatenate((hi, np.repeat(hi[-1:], pad, 0))).reshape(nb, block, 2).max(1)
        return lo, hi

    lo1, hi1 = boxes(a, b)
    lo2, hi2 = boxes(c, d)
    over = ((lo1[:, None, :] <= hi2[None, :, :]) & (lo2[None, :, :] <= hi1[:, None, :])).all(-1)

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    n, m = len(P), len(Q)
    for bi, bj in zip(*np.nonzero(over)):
        i = np.arange(bi * block, min(n, (bi + 1) * block))
        j = np.arange(bj * block, min(m, (bj + 1) * block))
        A, B = a[i][:, None, :], b[i][:, None, :]
        C, D = c[j][None, :, :], d[j][None, :, :]
        o1, o2 = orient(A, B, C), orient(A, B, D)
        o3, o4 = orient(C, D, A), orient(C, D, B)
        hit = (o1 * o2 < 0) & (o3 * o4 < 0)
        if same:
            I, J = i[:, None], j[None, :]
            hit &= (I != J) & ((I + 1) % n != J) & ((J + 1) % n != I)
        if hit.any():
            return True
    return False


def inside(P: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test: (#k,) bool for points (#k,2) in polygon P (#m,2)."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x0, y0 = P[:, 0][None, :], P[:, 1][None, :]
    x1, y1 = np.roll(P[:, 0], -1)[None, :], np.roll(P[:, 1], -1)[None, :]
    cond = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (cond & (x < xint)).sum(axis=1) % 2 == 1


def check(loops: Sequence[np.ndarray]) -> str | None:
    """Why these 2D loops are not a valid domain (outer CCW, inner CW inside), or None."""
    if signed_area(loops[0]) <= 0:
        return "the outer loop is not counter-clockwise"
    for k, P in enumerate(loops):
        if _segments_cross(P, P, True):
            return f"loop {k} crosses itself in the plane"
    for k in range(1, len(loops)):
        if signed_area(loops[k]) >= 0:
            return f"inner loop {k} does not run opposite to the outer loop"
        if not inside(loops[0], loops[k]).all():
            return f"inner loop {k} is not inside the outer loop"
        for j in range(k):
            if _segments_cross(loops[j], loops[k], False):
                return f"loops {j} and {k} cross in the plane"
        for j in range(1, k):
            if inside(loops[j], loops[k][:1]).any() or inside(loops[k], loops[j][:1]).any():
                return f"inner loops {j} and {k} are nested"
    return None


def _plane_normal(X: Sequence[np.ndarray], N: Sequence[np.ndarray]) -> np.ndarray:
    acc = np.zeros(3)
    total = 0.0
    for Xk, Nk in zip(X, N):
        seg = np.linalg.norm(np.roll(Xk, -1, axis=0) - Xk, axis=1)
        good = np.isfinite(Nk).all(axis=1)
        acc += (Nk[good] * seg[good, None]).sum(axis=0)
        total += seg.sum()
    if np.linalg.norm(acc) > 0.3 * total:
        return acc / np.linalg.norm(acc)
    pts = np.vstack(X)
    _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    return vt[2]


def project(X: Sequence[np.ndarray], N: Sequence[np.ndarray]
            ) -> tuple[list[np.ndarray], str | None, float, np.ndarray]:
    """Projection onto the mean tangent plane (:func:`plane_of`).

    Returns (loops, the reason it fails or None, the steepest angle in degrees
    between an adjacent tangent plane and the projection plane, the plane (4,3))."""
    plane = plane_of(X, N)
    c, e1, e2, n = plane
    loops = [np.column_stack(((Xk - c) @ e1, (Xk - c) @ e2)) for Xk in X]
    steep = 0.0
    for k, Nk in enumerate(N):
        good = np.isfinite(Nk).all(axis=1)
        if good.any():
            steep = max(steep, float(np.degrees(np.arccos(np.clip((Nk[good] @ n).min(), -1, 1)))))
        if steep > 85.0:
            return loops, f"the faces along loop {k} turn away from every projection plane", steep, plane
    return loops, None, steep, plane


def plane_of(X: Sequence[np.ndarray], N: Sequence[np.ndarray]) -> np.ndarray:
    """(4,3) the projection plane of loops X with normals N: rows origin (the samples'
    centroid), e1, e2, n (n the length-weighted mean normal, see :func:`project`)."""
    n = _plane_normal(X, N)
    a = np.eye(3)[np.argmin(np.abs(n))]
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return np.array([np.vstack(X).mean(axis=0), e1, e2, n])


def _develop_loop(X: np.ndarray, N: np.ndarray, target: float) -> np.ndarray:
    m = len(X)
    e = np.roll(X, -1, axis=0) - X               # segment k: X_k -> X_k+1
    lk = np.linalg.norm(e, axis=1)
    if (lk <= 0).any():
        raise FillError("the hole's boundary has coincident consecutive samples (a zero-length edge?)")
    Nk = N.copy()
    bad = ~np.isfinite(Nk).all(axis=1)
    if bad.any():  # no face: use the loop's own mean normal
        Nk[bad] = _plane_normal([X], [np.full_like(X, np.nan)])
    a = np.roll(e, 1, axis=0)                    # incoming segment at vertex k
    b = e
    a = a - (a * Nk).sum(1, keepdims=True) * Nk
    b = b - (b * Nk).sum(1, keepdims=True) * Nk
    theta = np.arctan2((Nk * np.cross(a, b)).sum(1), (a * b).sum(1))
    w = 0.5 * (np.roll(lk, 1) + lk)
    theta = theta + (target - theta.sum()) * w / w.sum()
    phi = np.cumsum(theta) - theta[0]
    steps = lk[:, None] * np.column_stack((np.cos(phi), np.sin(phi)))
    P = np.vstack((np.zeros((1, 2)), np.cumsum(steps, axis=0)))
    gap = P[-1] - P[0]
    s = np.concatenate(([0.0], np.cumsum(lk))) / lk.sum()
    P = P - s[:, None] * gap
    return P[:m]


def develop(X: Sequence[np.ndarray], N: Sequence[np.ndarray]) -> list[np.ndarray]:
    """The curved-domain development of every loop (see the module docstring)."""
    outer = _develop_loop(X[0], N[0], 2 * np.pi)
    outer -= outer.mean(axis=0)
    loops = [outer]
    size = np.ptp(outer, axis=0).max()
    for k in range(1, len(X)):
        Pk = _develop_loop(X[k], N[k], -2 * np.pi)
        Pk -= Pk.mean(axis=0)
        c3 = X[k].mean(axis=0)
        d2 = ((X[0] - c3) ** 2).sum(1)
        w = 1.0 / np.maximum(d2, 1e-30) ** 1.5
        centre = (w[:, None] * outer).sum(0) / w.sum()
        # rotate so that each inner sample faces the outer sample nearest to it in 3D
        near = np.argmin(((X[k][:, None, :] - X[0][None, :, :]) ** 2).sum(-1), axis=1)
        want = np.arctan2(*(outer[near] - centre).T[::-1])
        have = np.arctan2(*Pk.T[::-1])
        rot = np.angle(np.exp(1j * (want - have)).mean())
        R = np.array([[np.cos(rot), -np.sin(rot)], [np.sin(rot), np.cos(rot)]])
        Pk = Pk @ R.T
        scale = 1.0
        for _ in range(60):
            cand = centre + scale * Pk
            dmin = np.sqrt(((cand[:, None, :] - outer[None, :, :]) ** 2).sum(-1)).min()
            if inside(outer, cand).all() and dmin > 0.05 * size:
                break
            scale *= 0.9
        else:
            raise FillError(f"inner loop {k} cannot be placed inside the outer loop of the hole")
        loops.append(centre + scale * Pk)
    return loops


def develop_fine(X: Sequence[np.ndarray], N: Sequence[np.ndarray]) -> Domain | None:
    """The development of loops sampled twice as densely as a domain's (per loop X (#2m,3)
    and N (#2m,3), the domain's samples at the even rows): a :class:`Domain` whose loops
    are the even points and whose ``fine`` loops all of them, or None where it is not a
    valid domain.

    The points between a domain's samples are where the fit is also asked to meet the
    edge.  A spline through the developed samples places them off the development by up
    to 2e-4 of a unit where the loop bends tightly (radius 5 at spacings of 0.8: the
    mouse's rim ring), and the fit, asked for the edge's point at a domain point where
    no smooth surface has it, missed by that much; developed at their own density, they
    lie where the development puts them, consistent with their chords and turning."""
    try:
        fine = develop(X, N)
    except FillError:
        return None
    loops = [F[0::2] for F in fine]
    if check(loops) is not None:
        return None
    return Domain(loops, "develop", False, fine=fine)


def rectangle(X: np.ndarray, corners: Sequence[int] | np.ndarray) -> np.ndarray:
    """The rectangle domain of one loop (see the module docstring).

    Args:
        X: (#m,3) the loop's samples (closed, sample 0 not repeated).
        corners: the four sample indices of its corners, increasing.

    Returns:
        (#m,2) the samples' domain points, counter-clockwise, the corner corners[0] at
        the origin and the side from it along +u.
    """
    c = sorted({int(k) for k in corners})
    if len(c) != 4:
        raise FillError(f"a rectangle domain needs four corners, not {len(c)}")
    m = len(X)
    seg = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
    if (seg <= 0).any():
        raise FillError("the hole's boundary has coincident consecutive samples (a zero-length edge?)")
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    lengths = [(cum[c[(j + 1) % 4]] - cum[c[j]]) % cum[-1] for j in range(4)]
    W, H = 0.5 * (lengths[0] + lengths[2]), 0.5 * (lengths[1] + lengths[3])
    box = np.array([[0.0, 0.0], [W, 0.0], [W, H], [0.0, H]])
    P = np.empty((m, 2))
    for j in range(4):
        a, b = c[j], c[(j + 1) % 4]
        idx = (a + np.arange((b - a) % m or m)) % m
        run = (cum[idx] - cum[a]) % cum[-1] / lengths[j]
        P[idx] = box[j] + run[:, None] * (box[(j + 1) % 4] - box[j])
    return P


def polygon(X: np.ndarray, corners: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
    """The polygon domain of one loop (see the module docstring): a convex domain for
    any loop, whatever it does in 3D.

    Every sample gets the angle 2 pi s / L on a circle of circumference L (s its arc
    length from sample 0 along the loop, L the loop's length); with three corners or more
    the corners are the vertices of the polygon they span on that circle (convex: its
    vertices lie on a circle, in order) and the samples between two corners lie on the
    side between them in proportion to their arc length; with fewer the samples lie on
    the circle itself.

    Args:
        X: (#m,3) the loop's samples (closed, sample 0 not repeated).
        corners: sample indices of its corners, or None.

    Returns:
        (#m,2) the samples' domain points, counter-clockwise about the origin.
    """
    m = len(X)
    seg = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
    if (seg <= 0).any():
        raise FillError("the hole's boundary has coincident consecutive samples (a zero-length edge?)")
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    L = float(cum[-1])
    R = L / (2.0 * np.pi)
    on_circle = R * np.column_stack((np.cos(2 * np.pi * cum[:m] / L), np.sin(2 * np.pi * cum[:m] / L)))
    c = sorted({int(k) % m for k in (corners if corners is not None else [])})
    if len(c) < 3:
        return on_circle
    P = np.empty((m, 2))
    for j in range(len(c)):
        a, b = c[j], c[(j + 1) % len(c)]
        idx = (a + np.arange((b - a) % m or m)) % m
        run = (cum[idx] - cum[a]) % L / ((cum[b] - cum[a]) % L or L)
        P[idx] = on_circle[a] + run[:, None] * (on_circle[b] - on_circle[a])
    return P


def flatten(X: Sequence[np.ndarray], N: Sequence[np.ndarray], method: str = "auto",
            corners: Sequence[Sequence[int] | np.ndarray] | None = None) -> Domain:
    """Map the hole's loops to a planar domain.

    Args:
        X: per loop, (#m,3) boundary samples in fill-traversal order (outer loop first).
        N: per loop, (#m,3) unit normals of the adjacent faces (NaN rows where none).
        method: "auto", "project", "develop", "rectangle" or "polygon".
        corners: per loop, the sample indices of its corners (increasing), or None:
            the rectangle needs one loop with four; "auto" falls back to the polygon
            only with them.

    Returns:
        A :class:`Domain` with loops (#m,2), outer CCW, inner CW.

    Raises:
        FillError: when no method gives a valid domain.
    """
    if method not in ("auto", "project", "develop", "rectangle", "polygon"):
        raise FillError("domain method must be 'auto', 'project', 'develop', 'rectangle' or 'polygon', "
                        f"not {method!r}")
    quad = list(corners[0]) if corners is not None and len(X) == 1 and len(corners[0]) == 4 else None
    if method == "polygon":
        if len(X) != 1:
            raise FillError("domain='polygon' needs a hole of one loop; use domain='auto', 'project' or 'develop'")
        return Domain([polygon(X[0], None if corners is None else corners[0])], "polygon", False)
    if method == "rectangle":
        if quad is None:
            raise FillError("domain='rectangle' needs a hole of one loop with four corners; "
                            "use domain='auto', 'project' or 'develop'")
        return Domain([rectangle(X[0], quad)], "rectangle", False)
    reasons = []
    candidates = []
    if method in ("auto", "project"):
        loops, why, steep, plane = project(X, N)
        mirrored = False
        if why is None:
            if signed_area(loops[0]) < 0:
                loops = [P * np.array([1.0, -1.0]) for P in loops]
                mirrored = True
            why = check(loops)
        if why is None:
            if mirrored:
                plane[2] = -plane[2]
            if method == "project" or steep <= (PROJECT_MAX_STEEP if quad is None else RECTANGLE_STEEP):
                return Domain(loops, "project", mirrored, plane)
            candidates.append(Domain(loops, "project", mirrored, plane))
        else:
            reasons.append(f"projection: {why}")
    if method == "auto" and quad is not None:
        return Domain([rectangle(X[0], quad)], "rectangle", False)
    if method in ("auto", "develop"):
        try:
            loops = develop(X, N)
            why = check(loops)
        except FillError as e:
            why = str(e)
        if why is None:
            return Domain(loops, "develop", False)
        reasons.append(f"development: {why}")
    if candidates:
        return candidates[0]
    if method == "auto" and len(X) == 1 and corners is not None:
        return Domain([polygon(X[0], corners[0])], "polygon", False)
    raise FillError("the hole cannot be mapped to a planar domain (" + "; ".join(reasons) +
                    "); split it into smaller holes or check that its loops are given outer loop first")
