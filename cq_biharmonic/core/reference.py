"""Reference surface: the quadric that best fits a hole's boundary data, as a sheet over
the planar domain.  The patch and its fit work relative to it.

Why.  The biharmonic patch of the paper is linear in its boundary data: each coordinate
is biharmonic over the domain, so it reproduces polynomial graphs up to cubic degree but
not a sphere.  On a pentagonal hole in a sphere of radius 10 the solution lies 3e-3 off
the sphere, and the fit's thin-plate fairness, which penalises the surface's own second
derivatives, pulls it the same way (its minimiser with the boundary rows fixed is again
a biharmonic function).  Both are the same flaw: "fair" is measured against a plane.
Measured against a surface that already has the hole's curvature, the correction is small
and smooth, and a hole cut from a quadric (plane, sphere, cylinder, cone, the vertex
blend of a box) is filled with that quadric.

The quadric.  F(x) = y^T A y + b . y + c with y = (x - o) / s (o the samples' centroid,
s the hole's size), fitted by linear least squares to the boundary samples X_j and their
faces' unit normals N_j:

    F(X_j) = 0,    (I - N_j N_j^T) grad F(X_j) = 0,    mean_j N_j . grad F(X_j) = 1

(the gradient along each sample's normal, its length free: it varies along a cone; the
last row fixes the scale and orientation of F), plus a weak row pulling A towards a
multiple of the identity, RIDGE: a planar loop (a circle) does not determine its quadric
(any multiple of the square of its plane's equation can be added without changing the
zero set or the gradient along it), and the row picks the roundest one, a sphere.

The sheet.  Over the domain's projection plane (origin c, axes e1, e2, normal n, see
:func:`cq_biharmonic.core.domain.project`), R(u, v) = c + u e1 + v e2 + h(u, v) n with h
the root of F(R) = 0 nearest the plane,

    a2 h^2 + a1 h + a0 = 0,    h = -2 a0 / (a1 + sign(a1) sqrt(a1^2 - 4 a2 a0)),

and, with G = grad F(R) and H = 2 A / s^2 (constant),

    R_u = e1 + h_u n,  h_u = -(G . e1) / (G . n)         (R_v alike)
    R_uu = h_uu n,     h_uu = -(R_u^T H R_u) / (G . n)   (R_uv, R_vv alike).

It is a reference only where it is one smooth sheet over the whole domain: the
discriminant positive with margin at every point and a1 of one sign (else the root
nearest the plane jumps between the two sheets), and the sheet not steeper than
MAX_STEEP_DEG to the plane.

How the patch uses it (``Reference.exact``: the quadric meets the boundary data within
EXACT_GAP x size and EXACT_ANGLE_DEG): the biharmonic solve is of the difference D = U - R,
with boundary data u0 - R and d0 - dR/dn, and d0 the cross derivative of the graph
parameterisation (the domain's inward normal lifted into the face's tangent plane along
n, see :meth:`Reference.lift`), so a quadric hole gives D = 0.  Every hole with a
reference, exact or not: the fit's fairness energy is of the second derivatives of S - R
(:attr:`cq_biharmonic.core.fit.FitData.quad_ref`).  Where the quadric only approximates
the data (a torus, a B-spline face) the patch keeps its own d0: the graph's cross
derivatives then made fills deviate more from the removed faces (torus 1.9e-3 against
5e-4).

Pure numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Weight of the row pulling the quadric's A towards a multiple of the identity, relative
#: to the data rows (resolves planar loops; too weak to bend a quadric the data determine).
RIDGE = 1e-6
#: The sheet must be this far from a double root everywhere: discriminant / a1^2.
MIN_DISCRIMINANT = 0.05
#: The sheet's tangent plane at most this steep (degrees) to the projection plane.
MAX_STEEP_DEG = 85.0
#: A reference whose sheet misses the boundary samples by more than this fraction of the
#: hole's size is no reference (its fairness would pull the fill towards another shape).
MAX_MISS = 0.05
#: The quadric is the hole's own surface when it meets every boundary sample within these
#: (fraction of the size; degrees between its normal and the face's): twice the default
#: angle tolerance (normals listed every 10 degrees round a circle and interpolated, which
#: stray 0.09 degrees from their sphere's, are no sphere: its fill missed 0.01 degrees);
#: fillets and vertex blends of STEP parts meet their quadrics within 6e-6 and 0.0044.
EXACT_GAP = 1e-5
EXACT_ANGLE_DEG = 0.02


@dataclass
class Quadric:
    """F(x) = y^T A y + b . y + c, y = (x - origin) / scale.

    Attributes:
        A: (3,3) symmetric; b: (3,); c: float; origin: (3,); scale: model units.
        gap: (#j,) distance estimates |F| / |grad F| of the fitted samples (model units);
        angle_deg: (#j,) angles between grad F and the samples' normals (degrees).
    """
    A: np.ndarray
    b: np.ndarray
    c: float
    origin: np.ndarray
    scale: float
    gap: np.ndarray
    angle_deg: np.ndarray

    def value(self, P: np.ndarray) -> np.ndarray:
        """(#p,) F at points P (#p,3)."""
        Y = (P - self.origin) / self.scale
        return np.einsum("ij,jk,ik->i", Y, self.A, Y) + Y @ self.b + self.c

    def grad(self, P: np.ndarray) -> np.ndarray:
        """(#p,3) grad F at points P (#p,3) (1/model units)."""
        Y = (P - self.origin) / self.scale
        return (2.0 * Y @ self.A + self.b) / self.scale


def fit_quadric(X: np.ndarray, N: np.ndarray) -> Quadric | None:
    """The quadric through the points X (#m,3) with normals N (#m,3) (rows with NaN normals
    are left out), by linear least squares (see the module docstring); None when fewer
    than 10 samples have normals."""
    good = np.isfinite(N).all(1) & np.isfinite(X).all(1)
    X, N = X[good], N[good]
    m = len(X)
    if m < 10:
        return None
    origin = X.mean(0)
    scale = float(np.ptp(X, axis=0).max()) or 1.0
    x, y, z = ((X - origin) / scale).T
    o, i = np.zeros(m), np.ones(m)
    # unknowns: A_xx A_yy A_zz A_xy A_xz A_yz b_x b_y b_z c
    Fr = np.column_stack((x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, x, y, z, i))
    G = np.stack((np.column_stack((2 * x, o, o, 2 * y, 2 * z, o, i, o, o, o)),      # d/dx of F
                  np.column_stack((o, 2 * y, o, 2 * x, o, 2 * z, o, i, o, o)),      # d/dy
                  np.column_stack((o, o, 2 * z, o, 2 * x, 2 * y, o, o, i, o))))     # d/dz: (3, m, 10)
    # the gradient's part in each tangent plane, (I - N N^T) grad F = 0, and its mean normal part 1
    along = np.einsum("jk,kjq->jq", N, G)                       # N . grad F: (m, 10)
    tang = G - N.T[:, :, None] * along[None, :, :]              # (3, m, 10)
    ridge = np.zeros((6, 10))
    ridge[:3, :3] = np.eye(3) - 1.0 / 3.0          # the deviatoric part of A
    ridge[3, 3] = ridge[4, 4] = ridge[5, 5] = np.sqrt(2.0)
    big = 1e3 * np.sqrt(m)
    rows = np.vstack((Fr, tang.reshape(3 * m, 10), big * along.mean(0, keepdims=True),
                      RIDGE * np.sqrt(m) * ridge))
    rhs = np.concatenate((np.zeros(4 * m), [big], np.zeros(6)))
    q = np.linalg.lstsq(rows, rhs, rcond=None)[0]
    A = np.array([[q[0], q[3], q[4]], [q[3], q[1], q[5]], [q[4], q[5], q[2]]])
    quad = Quadric(A, q[6:9], float(q[9]), origin, scale, np.zeros(0), np.zeros(0))
    g = quad.grad(X)
    gn = np.linalg.norm(g, axis=1)
    quad.gap = np.abs(quad.value(X)) / np.maximum(gn, 1e-300)
    quad.angle_deg = np.degrees(np.arccos(np.clip((g * N).sum(1) / np.maximum(gn, 1e-300), -1.0, 1.0)))
    return quad


@dataclass
class Reference:
    """The quadric's sheet over the domain's plane (see the module docstring).

    Attributes:
        quadric: the fitted quadric.
        plane: (4,3) rows origin, e1, e2, n of the domain's plane: a domain point (u, v)
            is origin + u e1 + v e2.
        exact: the quadric meets the boundary data (EXACT_GAP, EXACT_ANGLE_DEG): the patch
            is solved relative to it.
        miss: largest distance between the sheet and the boundary samples (model units).
    """
    quadric: Quadric
    plane: np.ndarray
    exact: bool
    miss: float

    def _height(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(points on the plane (#p,3), h (#p,), discriminant / a1^2 (#p,), a1 (#p,))."""
        o, e1, e2, n = self.plane
        q = self.quadric
        p = o + uv[:, :1] * e1 + uv[:, 1:2] * e2
        Y = (p - q.origin) / q.scale
        nn = n / q.scale
        a2 = float(nn @ q.A @ nn)
        a1 = 2.0 * (Y @ q.A) @ nn + q.b @ nn
        a0 = np.einsum("ij,jk,ik->i", Y, q.A, Y) + Y @ q.b + q.c
        disc = a1 * a1 - 4.0 * a2 * a0
        with np.errstate(divide="ignore", invalid="ignore"):
            h = -2.0 * a0 / (a1 + np.where(a1 >= 0, 1.0, -1.0) * np.sqrt(np.maximum(disc, 0.0)))
            rel = disc / (a1 * a1)
        return p, h, rel, a1

    def at(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(R, R_u, R_v), each (#p,3), at domain points uv (#p,2)."""
        n = self.plane[3]
        p, h, _, _ = self._height(uv)
        R = p + h[:, None] * n
        G = self.quadric.grad(R)
        gn = G @ n
        Ru = self.plane[1] - ((G @ self.plane[1]) / gn)[:, None] * n
        Rv = self.plane[2] - ((G @ self.plane[2]) / gn)[:, None] * n
        return R, Ru, Rv

    def second(self, uv: np.ndarray) -> np.ndarray:
        """(3, #p, 3): R_uu, R_uv, R_vv at domain points uv (#p,2)."""
        n = self.plane[3]
        R, Ru, Rv = self.at(uv)
        q = self.quadric
        H = 2.0 * q.A / q.scale ** 2
        gn = q.grad(R) @ n
        out = np.empty((3, len(uv), 3))
        for k, (a, b) in enumerate(((Ru, Ru), (Ru, Rv), (Rv, Rv))):
            out[k] = (-np.einsum("ij,jk,ik->i", a, H, b) / gn)[:, None] * n
        return out

    def lift(self, nin: np.ndarray, N: np.ndarray) -> np.ndarray:
        """(#b,3) the cross derivatives of the graph parameterisation: the domain directions
        nin (#b,2) (unit, inward) lifted along the plane's normal into the tangent planes
        of normals N (#b,3): d = nin_1 e1 + nin_2 e2 + t n with d . N = 0."""
        _, e1, e2, n = self.plane
        d = nin[:, :1] * e1 + nin[:, 1:2] * e2
        return d - ((d * N).sum(1) / (N @ n))[:, None] * n


def reference(X: np.ndarray, N: np.ndarray, uv_bnd: np.ndarray, uv_all: np.ndarray,
              plane: np.ndarray) -> Reference | None:
    """The reference of a hole, or None where the quadric is not one smooth sheet over the
    domain or misses the boundary (see the module docstring).

    Args:
        X: (#m,3) boundary samples; N: (#m,3) their faces' unit normals (NaN rows: no face).
        uv_bnd: (#m,2) the samples' domain points.
        uv_all: (#p,2) domain points the sheet must cover (mesh vertices, quadrature points).
        plane: (4,3) the domain's plane (origin, e1, e2, n).
    """
    quad = fit_quadric(X, N)
    if quad is None or not np.isfinite(quad.A).all():
        return None
    size = quad.scale
    ref = Reference(quad, np.asarray(plane, float), False, np.inf)
    pts = np.vstack((uv_bnd, uv_all))
    _, h, rel, a1 = ref._height(pts)
    if not (np.isfinite(h).all() and rel.min() > MIN_DISCRIMINANT and (np.all(a1 > 0) or np.all(a1 < 0))):
        return None
    R = ref.plane[0] + pts[:, :1] * ref.plane[1] + pts[:, 1:2] * ref.plane[2] + h[:, None] * ref.plane[3]
    G = quad.grad(R)
    cos = np.abs(G @ ref.plane[3]) / np.linalg.norm(G, axis=1)
    if cos.min() < np.cos(np.radians(MAX_STEEP_DEG)):
        return None
    good = np.isfinite(N).all(1)
    ref.miss = float(np.linalg.norm(R[:len(uv_bnd)] - X, axis=1).max())
    if ref.miss > MAX_MISS * size:
        return None
    ref.exact = bool(good.all() and quad.gap.max() <= EXACT_GAP * size and quad.angle_deg.max() <= EXACT_ANGLE_DEG
                     and ref.miss <= 10 * EXACT_GAP * size)
    return ref
