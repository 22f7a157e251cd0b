"""Analytic surfaces a hole's boundary data lie on: a plane, a sphere, a circular cylinder,
a torus.

Why.  With the default reference (:mod:`cq_biharmonic.core.reference`) the patch is solved
relative to the quadric that best fits the hole's boundary positions and normals; where
the data lie on that quadric the biharmonic difference vanishes and the patch is the
quadric itself.  The mesh, the solve and the B-spline fit then only approximate a surface
known in closed form (the fit's polynomial B-spline stays 1e-8 to 1e-5 off a sphere and
spreads its mean curvature by 1e-4 where the sphere's is constant).  A plane, a sphere or
a circular cylinder is one of OCCT's own analytic surfaces: the fill is that surface,
exact, trimmed by the hole's edges, at the cost of the edges' pcurves.  A torus is no
quadric, so there the patch only comes near it (1.3e-5 of the hole's size off the
removed face on the referee's torus, its mean curvature spread a little more than the
torus's own); a hole whose data lie on one is a fillet along a circle cut out, and the
fill is that torus, the surface the data came from.

The fits, by linear least squares on the samples X_j (#m,3) and the neighbours' unit
normals N_j (rows with normals; positions-only rows are measured, not fitted):

    plane     n = the normalised mean of N_j,  n . X_j = d
    sphere    X_j - r N_j = c                  (unknowns c, r: the centre lies one signed
                                                radius along every normal)
    cylinder  a = the right singular vector of [N_j] of least singular value (every
              normal is perpendicular to the axis); in the plane across a the sphere's
              equations for the axis point and r.
    torus     the axis: the line every normal line X_j + s N_j meets (a surface of
              revolution's normals all meet its axis): with the axis in Pluecker
              coordinates (a, m), a . (X_j x N_j) + N_j . m = 0, the least singular
              vector; then in each sample's meridian plane (its distance rho_j from the
              axis and height z_j along it) the circle's equations
              (rho_j, z_j) - r (N_j . e_j, N_j . a) = (R, z0), e_j the radial direction.

A positive r says the normals point away from the centre or axis (a convex fill), a
negative one towards it.  Each fit's figures are the samples' distances to the surface
and the angles between N_j and the surface's normal there; :func:`fit_analytic` returns
the first of plane, sphere, cylinder and torus that meets the limits it is given.

The chart.  Each surface is parameterised as OCCT parameterises it in a frame (origin
O, unit axes x, y, z; y = z x x for a direct frame, its opposite for an indirect one,
which turns the normal D1U x D1V round):

    plane     P(u, v) = O + u x + v y
    sphere    P(u, v) = O + R cos v (cos u x + sin u y) + R sin v z
    cylinder  P(u, v) = O + R (cos u x + sin u y) + v z
    torus     P(u, v) = O + (R + r cos v) (cos u x + sin u y) + r sin v z

The frame puts the hole where the chart is regular: x towards the hole's middle (the
mean of the samples' directions from the centre or axis plus their inward cross-boundary
directions, so that a loop on a great circle still knows its side), the sphere's poles
along the direction across x in which the loop spreads least; u = 0 there, the seam at
u = pi, the poles at v = +-pi/2 away from the loop; on a torus v runs within pi of the
loop's mean angle round the tube (v0), which OCCT's periodic surface takes as it is.  The frame is direct where the
normals point away from the centre (r > 0), so that the chart's normal agrees with the
neighbours' and the outer loop runs counter-clockwise in (u, v).

Pure numpy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Fewest samples with normals for a fit (below it the data do not decide a surface).
MIN_SAMPLES = 10
#: A sphere, cylinder or torus this many times larger than the hole is no chart for it (the
#: plane's test decides such nearly flat data).
MAX_RADIUS_RATIO = 1e4
#: The loop's chart coordinates must stay this far (radians) from the sphere's poles and
#: from the seam at u = +-pi.
CHART_MARGIN = 0.15


@dataclass
class Analytic:
    """A plane, sphere, cylinder or torus in OCCT's parameterisation (see the module docstring).

    Attributes:
        kind: "plane", "sphere", "cylinder" or "torus".
        origin: (3,) the frame's origin (the centre, a point on the axis, the torus'
            centre, or the plane's point nearest the samples' centroid), model units.
        x, y, z: (3,) the frame's unit axes (y = +-(z x x): ``direct`` says which);
            z the plane's normal, the sphere's polar axis, the cylinder's or torus' axis.
        radius: model units (0 for a plane; the torus' minor radius, its tube's).
        direct: whether y = z x x (the normal D1U x D1V points away from the centre,
            axis or tube's centre circle; for a plane it is z).
        gap: (#j,) the samples' distances to the surface (model units).
        angle_deg: (#j,) angles between the samples' normals and the surface's (degrees;
            NaN where the sample has no normal).
        major: the torus' major radius (its centre circle's), else 0.
        v0: the torus chart's middle angle round the tube (radians), else 0.
    """
    kind: str
    origin: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    radius: float
    direct: bool
    gap: np.ndarray
    angle_deg: np.ndarray
    major: float = 0.0
    v0: float = 0.0

    def uv(self, P: np.ndarray) -> np.ndarray:
        """(#p,2) chart coordinates of points P (#p,3) (their nearest points' on the
        surface; u in (-pi, pi] for the sphere and cylinder)."""
        D = np.asarray(P, float) - self.origin
        a, b, c = D @ self.x, D @ self.y, D @ self.z
        if self.kind == "plane":
            return np.column_stack((a, b))
        u = np.arctan2(b, a)
        if self.kind == "cylinder":
            return np.column_stack((u, c))
        if self.kind == "torus":
            v = np.arctan2(c, np.hypot(a, b) - self.major)
            return np.column_stack((u, self.v0 + np.angle(np.exp(1j * (v - self.v0)))))
        return np.column_stack((u, np.arctan2(c, np.hypot(a, b))))

    def point(self, uv: np.ndarray) -> np.ndarray:
        """(#p,3) the surface at chart coordinates uv (#p,2)."""
        u, v = np.asarray(uv, float).T
        if self.kind == "plane":
            return self.origin + u[:, None] * self.x + v[:, None] * self.y
        ring = np.cos(u)[:, None] * self.x + np.sin(u)[:, None] * self.y
        if self.kind == "cylinder":
            return self.origin + self.radius * ring + v[:, None] * self.z
        if self.kind == "torus":
            return self.origin + (self.major + self.radius * np.cos(v))[:, None] * ring \
                + (self.radius * np.sin(v))[:, None] * self.z
        return self.origin + self.radius * (np.cos(v)[:, None] * ring + np.sin(v)[:, None] * self.z)

    def normal(self, uv: np.ndarray) -> np.ndarray:
        """(#p,3) unit normals D1U x D1V / |.| at chart coordinates uv (#p,2)."""
        u, v = np.asarray(uv, float).T
        if self.kind == "plane":
            return np.tile(self.z if self.direct else -self.z, (len(u), 1))
        ring = np.cos(u)[:, None] * self.x + np.sin(u)[:, None] * self.y
        out = ring if self.kind == "cylinder" else np.cos(v)[:, None] * ring + np.sin(v)[:, None] * self.z
        return out if self.direct else -out


def _angles(N: np.ndarray, M: np.ndarray) -> np.ndarray:
    """(#j,) degrees between unit rows of N and M (NaN where N is)."""
    return np.degrees(np.arccos(np.clip((N * M).sum(1), -1.0, 1.0)))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _across(x: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to x along which the unit rows ``dirs`` spread least."""
    Q = dirs - np.outer(dirs @ x, x)
    e = np.eye(3)[int(np.argmin(np.abs(x)))]
    p = _unit(e - (e @ x) * x)
    q = np.cross(x, p)
    B = np.column_stack((Q @ p, Q @ q))
    _, vecs = np.linalg.eigh(B.T @ B)
    w = vecs[:, 0]
    return _unit(w[0] * p + w[1] * q)


def _clear_of_seam(mid: np.ndarray, e: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """``mid`` (3,), the direction u = 0 is to point to about ``axis`` (3,, unit), or,
    where the samples' directions e (#m,3) from the axis would then come within
    CHART_MARGIN of the seam u = +-pi, the direction opposite the middle of the widest
    gap between them (the mean direction leans toward where the samples are dense: the
    ball's torus blend, sampled more densely along its arcs, put the seam on its loop)."""
    x, y, _ = _frame(axis, mid, True)
    ang = np.arctan2(e @ y, e @ x)
    if np.abs(ang).max() <= np.pi - CHART_MARGIN:
        return mid
    a = np.sort(ang)
    gaps = np.diff(np.concatenate((a, a[:1] + 2 * np.pi)))
    i = int(np.argmax(gaps))
    seam = a[i] + 0.5 * gaps[i]
    return -(np.cos(seam) * x + np.sin(seam) * y)


def _frame(z: np.ndarray, x: np.ndarray, direct: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = _unit(x - (x @ z) * z)
    y = np.cross(z, x)
    return x, (y if direct else -y), z


def _plane(X: np.ndarray, N: np.ndarray, has: np.ndarray) -> Analytic | None:
    m = N[has].mean(0)
    if not np.linalg.norm(m) > 1e-9:          # normals that cancel out: no plane's
        return None
    n = _unit(m)
    c = X.mean(0)
    d = float(np.mean(X[has] @ n))
    origin = c - (c @ n - d) * n
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    x, y, z = _frame(n, e, True)
    ang = np.full(len(X), np.nan)
    ang[has] = _angles(N[has], np.tile(n, (int(has.sum()), 1)))
    return Analytic("plane", origin, x, y, z, 0.0, True, np.abs(X @ n - d), ang)


def _round(X: np.ndarray, N: np.ndarray, has: np.ndarray, T: np.ndarray, axis: np.ndarray | None) -> Analytic | None:
    """The sphere (axis None) or the cylinder about ``axis`` through the data."""
    if axis is not None:                      # work in the plane across the axis
        Xp, Np = X - np.outer(X @ axis, axis), N - np.outer(N @ axis, axis)
    else:
        Xp, Np = X, N
    m = int(has.sum())
    # X_j - r N_j - c = 0 for c (3,) and r: rows (I, N_j) (c, r) = X_j
    A = np.zeros((3 * m, 4))
    A[:, :3] = np.tile(np.eye(3), (m, 1))
    A[:, 3] = Np[has].ravel()
    sol, *_ = np.linalg.lstsq(A, Xp[has].ravel(), rcond=None)
    c, r = sol[:3], float(sol[3])
    if axis is not None:
        c = c - (c @ axis) * axis
    D = Xp - c
    dist = np.linalg.norm(D, axis=1)
    if not np.isfinite(r) or abs(r) < 1e-300 or (dist < 1e-300).any():
        return None
    radial = D / dist[:, None]
    sense = 1.0 if r > 0 else -1.0
    ang = np.full(len(X), np.nan)
    ang[has] = _angles(N[has], sense * radial[has])
    gap = np.abs(dist - abs(r))
    inward = np.where(np.isfinite(T).all(1)[:, None], T, 0.0)
    if axis is not None:
        inward = inward - np.outer(inward @ axis, axis)
    mid = radial.mean(0) + inward.mean(0)
    if np.linalg.norm(mid) < 1e-9:
        if axis is None:
            return None
        mid = radial[0]                          # a band round the axis: any side will do
    if axis is None:
        x0 = _unit(mid)
        z = _across(x0, radial)
        kind = "sphere"
    else:
        z = axis
        kind = "cylinder"
    x, y, z = _frame(z, mid if axis is None else _clear_of_seam(mid, radial, axis), r > 0)
    origin = c
    if axis is not None:                      # the axis point nearest the samples' middle
        origin = c + float(np.mean(X @ axis)) * axis
    return Analytic(kind, origin, x, y, z, abs(r), r > 0, gap, ang)


def _torus(X: np.ndarray, N: np.ndarray, has: np.ndarray, T: np.ndarray) -> Analytic | None:
    """The torus through the data (see the module docstring), or None where its axis or
    meridian circle is not determined or it would cross itself (R <= r)."""
    c = X[has].mean(0)
    Xc, Nh = X[has] - c, N[has]
    A = np.hstack((np.cross(Xc, Nh), Nh))          # (a, m): a . (X x N) + N . m = 0
    A /= np.linalg.norm(A, axis=0).max() or 1.0
    _, sv, vt = np.linalg.svd(A, full_matrices=False)
    if sv[-2] <= 1e-6 * sv[0]:                     # a family of axes: a sphere's or a plane's data
        return None
    a, m = vt[-1, :3], vt[-1, 3:]
    na = np.linalg.norm(a)
    if na < 1e-9:
        return None
    a, m = a / na, m / na
    p0 = c + np.cross(a, m)                         # the axis' point nearest the centroid
    D = X - p0
    z = D @ a
    rad = D - np.outer(z, a)
    rho = np.linalg.norm(rad, axis=1)
    if (rho < 1e-300).any():
        return None
    e = rad / rho[:, None]
    nr, nz = (N * e).sum(1), N @ a
    k = int(has.sum())
    M = np.zeros((2 * k, 3))                        # (R, z0, r): (rho, z) - r (nr, nz) = (R, z0)
    M[0::2, 0], M[1::2, 1] = 1.0, 1.0
    M[0::2, 2], M[1::2, 2] = nr[has], nz[has]
    rhs = np.column_stack((rho[has], z[has])).ravel()
    (R, z0, r), *_ = np.linalg.lstsq(M, rhs, rcond=None)
    if not (np.isfinite([R, z0, r]).all() and abs(r) > 1e-300 and R > abs(r)):
        return None
    dr, dz = rho - R, z - z0
    dist = np.hypot(dr, dz)
    if (dist < 1e-300).any():
        return None
    sense = 1.0 if r > 0 else -1.0
    Nm = sense * (dr[:, None] * e + dz[:, None] * a) / dist[:, None]
    ang = np.full(len(X), np.nan)
    ang[has] = _angles(N[has], Nm[has])
    inward = np.where(np.isfinite(T).all(1)[:, None], T, 0.0)
    mid = e.mean(0) + (inward - np.outer(inward @ a, a)).mean(0)
    if np.linalg.norm(mid - (mid @ a) * a) < 1e-9:
        mid = e[0]                               # a band round the axis: any side will do
    x, y, zz = _frame(a, _clear_of_seam(mid, e, a), r > 0)
    v = np.arctan2(dz, dr)
    v0 = float(np.angle(np.exp(1j * v).mean()))
    return Analytic("torus", p0 + z0 * a, x, y, zz, abs(r), r > 0, np.abs(dist - abs(r)), ang, float(R), v0)


def fit_analytic(X: np.ndarray, N: np.ndarray, T: np.ndarray, gap_tol: float, angle_tol_deg: float,
                 size: float, chart: bool = True, plane_only: bool = False) -> Analytic | None:
    """The plane, sphere, cylinder or torus (tried in that order) on which every sample X_j
    (#m,3) lies within ``gap_tol`` (model units) and whose normal is within
    ``angle_tol_deg`` of N_j (#m,3, unit, NaN rows: positions only), with the loop in
    its chart's regular part (see the module docstring); None if none is.  ``T``
    (#m,3) are the samples' unit inward cross-boundary directions (NaN where unknown),
    ``size`` the hole's size (model units).  With ``chart`` False the loop need not lie
    in the chart's regular part (a band round a cylinder's or torus' axis, see
    :func:`around_axis`).  With ``plane_only`` only the plane is tried (normals that
    say which way it faces, not the data's: a loop along sharp edges only)."""
    X, N, T = np.asarray(X, float), np.asarray(N, float), np.asarray(T, float)
    has = np.isfinite(N).all(1)
    if has.sum() < MIN_SAMPLES or not np.isfinite(X).all():
        return None
    if plane_only:
        p = _plane(X, N, has)
        return p if _meets(p, X, gap_tol, angle_tol_deg, size, chart) else None
    cands: list[Analytic | None] = [_plane(X, N, has), _round(X, N, has, T, None)]
    _, s, vt = np.linalg.svd(N[has], full_matrices=False)
    if s[1] > 1e-6 * s[0]:                    # normals not all parallel: a cylinder may fit
        cands.append(_round(X, N, has, T, _unit(vt[-1])))
    for a in cands:
        if _meets(a, X, gap_tol, angle_tol_deg, size, chart):
            return a
    if s[2] > 1e-6 * s[0]:                    # normals spanning space: a torus may fit
        a = _torus(X, N, has, T)
        if _meets(a, X, gap_tol, angle_tol_deg, size, chart):
            return a
    return None


def _meets(a: Analytic | None, X: np.ndarray, gap_tol: float, angle_tol_deg: float, size: float,
           chart: bool = True) -> bool:
    if a is None or a.radius > MAX_RADIUS_RATIO * size or a.major > MAX_RADIUS_RATIO * size:
        return False
    return bool(a.gap.max() <= gap_tol and np.nanmax(a.angle_deg) <= angle_tol_deg and (not chart or in_chart(a, X)))


def around_axis(a: Analytic, loops: list[np.ndarray]) -> list[int] | None:
    """For a band on a cylinder or torus: per loop (its points in traversal order,
    (#m,3) each) +1 or -1 as it runs once round the axis with u rising or falling, where
    every loop does and away from the torus' v seam; else None."""
    if a.kind not in ("cylinder", "torus"):
        return None
    out = []
    for P in loops:
        uv = a.uv(np.vstack((P, P[:1])))
        turn = float(np.sum(np.angle(np.exp(1j * np.diff(uv[:, 0])))))
        if abs(abs(turn) - 2 * np.pi) > 0.1:
            return None
        if a.kind == "torus" and np.abs(uv[:, 1] - a.v0).max() > np.pi - CHART_MARGIN:
            return None
        out.append(1 if turn > 0 else -1)
    return out


def turned(a: Analytic, x: np.ndarray) -> Analytic:
    """``a`` with its frame turned about its axis so that x (3,) points to u = 0."""
    from dataclasses import replace
    xx, yy, zz = _frame(a.z, np.asarray(x, float), a.direct)
    return replace(a, x=xx, y=yy, z=zz)


def in_chart(a: Analytic, X: np.ndarray) -> bool:
    """Whether the points X (#m,3) lie in the chart's regular part: away from the
    sphere's poles and from the seams (u = +-pi; on a torus also v = v0 +- pi) by
    CHART_MARGIN."""
    if a.kind == "plane":
        return True
    uv = a.uv(X)
    if np.abs(uv[:, 0]).max() > np.pi - CHART_MARGIN:
        return False
    if a.kind == "torus":
        return bool(np.abs(uv[:, 1] - a.v0).max() <= np.pi - CHART_MARGIN)
    return a.kind == "cylinder" or bool(np.abs(uv[:, 1]).max() <= 0.5 * np.pi - CHART_MARGIN)


def signed_area(uv: np.ndarray) -> float:
    """The signed area of the closed polygon uv (#m,2) (positive: counter-clockwise)."""
    u, v = np.asarray(uv, float).T
    return 0.5 * float(np.dot(u, np.roll(v, -1)) - np.dot(np.roll(u, -1), v))
