"""A ribbon: the B-spline surface R(s, h) along one side of a ribbon patch.

s runs along the side from its start corner, h into the patch, h = 0 on the
boundary; both are rescaled to [0, 1].  A ribbon is evaluated through OCCT and,
for blending functions, as sparse linear maps from its control points.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from ..core.fit import basis, tensor
from ..errors import FillError
from .ribbonfiles import RibbonFile, RibbonNet, read_ribbons

__all__ = ["Ribbon", "ribbons_from_file"]


def _full_knots(knots: Sequence[float], mults: Sequence[int]) -> np.ndarray:
    return np.repeat(np.asarray(knots, float), np.asarray(mults, int))


def _occt_knots(t: np.ndarray):
    from ..occt.compat import array1_int, array1_real
    vals, mults = [], []
    for x in np.asarray(t, float):
        if vals and abs(x - vals[-1]) <= 1e-14 * max(1.0, abs(x)):
            mults[-1] += 1
        else:
            vals.append(float(x))
            mults.append(1)
    K, M = array1_real(1, len(vals)), array1_int(1, len(vals))
    for i, (v, m) in enumerate(zip(vals, mults), 1):
        K.SetValue(i, v)
        M.SetValue(i, m)
    return K, M


class Ribbon:
    """A ribbon surface R(s, h) along one side of a patch.

    Args:
        surface: a non-rational, non-periodic OCCT ``Geom_BSplineSurface`` or
            ``Geom_BezierSurface``; its U parameter is s (from the side's start
            corner to its end corner), its V parameter is h (V at its first knot on
            the boundary, increasing into the patch).  Both are rescaled to [0, 1].
        h_degree: the degree of the Bernstein basis in h the rows belong to, which
            fixes the cross derivative: dR/dh(s, 0) = (h_degree / V-degree) times
            the surface's own (rescaled) derivative, i.e. h_degree (row 1 - row 0)
            for a Bezier V direction.  Default: the surface's V degree (the plain
            surface derivative).  The ribbon files store only the first rows of
            a ribbon of higher h-degree (2 rows, h-degree 3), hence the option.

    Attributes:
        surface: the OCCT surface.
        poles: (nu, nv, 3) control points, [i along s, r along h].
        s_knots, v_knots: full knot vectors (OCCT parameters); s_degree, v_degree.
        h_degree: as above.

    Raises:
        FillError: a rational or periodic surface, or an unsupported type.
    """

    def __init__(self, surface, h_degree: int | None = None):
        from OCP.Geom import Geom_BezierSurface, Geom_BSplineSurface
        if isinstance(surface, Geom_BezierSurface):
            if surface.IsURational() or surface.IsVRational():
                raise FillError("Ribbon: rational Bezier ribbons are not supported (the blending "
                                "functions need a linear map from control points)")
            p, q = surface.UDegree(), surface.VDegree()
            tu, tv = np.r_[np.zeros(p + 1), np.ones(p + 1)], np.r_[np.zeros(q + 1), np.ones(q + 1)]
        elif isinstance(surface, Geom_BSplineSurface):
            if surface.IsURational() or surface.IsVRational():
                raise FillError("Ribbon: rational B-spline ribbons are not supported (the blending "
                                "functions need a linear map from control points)")
            if surface.IsUPeriodic() or surface.IsVPeriodic():
                raise FillError("Ribbon: periodic ribbons are not supported; call SetUNotPeriodic / "
                                "SetVNotPeriodic on a copy first")
            p, q = surface.UDegree(), surface.VDegree()
            tu = _full_knots([surface.UKnot(i) for i in range(1, surface.NbUKnots() + 1)],
                             [surface.UMultiplicity(i) for i in range(1, surface.NbUKnots() + 1)])
            tv = _full_knots([surface.VKnot(i) for i in range(1, surface.NbVKnots() + 1)],
                             [surface.VMultiplicity(i) for i in range(1, surface.NbVKnots() + 1)])
        else:
            raise FillError(f"Ribbon: expected a Geom_BSplineSurface or Geom_BezierSurface, "
                            f"got {type(surface).__name__}")
        nu, nv = surface.NbUPoles(), surface.NbVPoles()
        P = np.empty((nu, nv, 3))
        for i in range(nu):
            for j in range(nv):
                g = surface.Pole(i + 1, j + 1)
                P[i, j] = (g.X(), g.Y(), g.Z())
        self.surface = surface
        self.poles = P
        self.s_knots, self.v_knots = tu, tv
        self.s_degree, self.v_degree = int(p), int(q)
        self.h_degree = int(q if h_degree is None else h_degree)
        if self.h_degree < 1:
            raise FillError(f"Ribbon: h_degree must be at least 1, got {h_degree}")
        self._u = (float(tu[p]), float(tu[-p - 1]))
        self._v = (float(tv[q]), float(tv[-q - 1]))

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_control_net(cls, points: np.ndarray, s_knots: np.ndarray | None = None,
                         s_degree: int | None = None, h_degree: int | None = None) -> Ribbon:
        """A ribbon from its control rows.

        Args:
            points: (layers, m, 3) control points, row 0 the boundary (layers >= 2).
            s_knots: full clamped knot vector in s (m + s_degree + 1 values); None for a
                Bezier ribbon of degree m - 1.
            s_degree: degree in s (default m - 1 for Bezier, else from the knot count).
            h_degree: see the class; default layers - 1.
        """
        from OCP.Geom import Geom_BSplineSurface
        from OCP.gp import gp_Pnt

        from ..occt.compat import array2_pnt
        P = np.asarray(points, float)
        if P.ndim != 3 or P.shape[2] != 3 or P.shape[0] < 2 or P.shape[1] < 2:
            raise FillError(f"Ribbon: points must be (layers >= 2, m >= 2, 3), got shape {P.shape}")
        layers, m, _ = P.shape
        if s_knots is None:
            s_degree = m - 1 if s_degree is None else s_degree
            s_knots = np.r_[np.zeros(m), np.ones(m)]
        s_knots = np.asarray(s_knots, float)
        if s_degree is None:
            s_degree = len(s_knots) - m - 1
        if len(s_knots) != m + s_degree + 1:
            raise FillError(f"Ribbon: {m} control points of degree {s_degree} need "
                            f"{m + s_degree + 1} knots, got {len(s_knots)}")
        q = layers - 1
        poles = array2_pnt(1, m, 1, layers)
        for i in range(m):
            for r in range(layers):
                poles.SetValue(i + 1, r + 1, gp_Pnt(*map(float, P[r, i])))
        uk, um = _occt_knots(s_knots)
        vk, vm = _occt_knots(np.r_[np.zeros(q + 1), np.ones(q + 1)])
        try:
            surf = Geom_BSplineSurface(poles, uk, vk, um, vm, int(s_degree), q)
        except Exception as e:  # OCCT rejects bad knot vectors with Standard_ConstructionError
            raise FillError(f"Ribbon: OCCT rejects the control net ({e})") from e
        return cls(surf, q if h_degree is None else h_degree)

    @classmethod
    def from_net(cls, net: RibbonNet) -> Ribbon:
        """A ribbon from a :class:`~cq_biharmonic.patches.ribbonfiles.RibbonNet` (a file's ribbon)."""
        return cls.from_control_net(net.points, net.knots, net.s_degree, net.h_degree)

    # -- evaluation (OCCT) --------------------------------------------------------------
    def _uv(self, s: np.ndarray) -> np.ndarray:
        return self._u[0] + np.clip(np.asarray(s, float), 0.0, 1.0) * (self._u[1] - self._u[0])

    @property
    def cross_scale(self) -> float:
        """dR/dh = cross_scale * dS/dv at h = 0."""
        return self.h_degree / self.v_degree * (self._v[1] - self._v[0])

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """R(s, 0), dR/ds(s, 0), dR/dh(s, 0) at s in [0, 1], each (#s, 3), through OCCT."""
        from OCP.gp import gp_Pnt, gp_Vec
        u = self._uv(s)
        p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
        X, Su, Sv = [], [], []
        v0 = self._v[0]
        for uk in u.tolist():
            self.surface.D1(uk, v0, p, du, dv)
            X.append((p.X(), p.Y(), p.Z()))
            Su.append((du.X(), du.Y(), du.Z()))
            Sv.append((dv.X(), dv.Y(), dv.Z()))
        X = np.array(X, float).reshape(-1, 3)
        Rs = np.array(Su, float).reshape(-1, 3) * (self._u[1] - self._u[0])
        Rh = np.array(Sv, float).reshape(-1, 3) * self.cross_scale
        return X, Rs, Rh

    # -- linear maps from the control points ------------------------------------------
    def maps(self, s: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """Sparse (#s, nu*nv) matrices A with R(s,0) = A0 P, dR/ds = A_s P, dR/dh = A_h P,
        P = poles.reshape(-1, 3) (pole (i, r) is column i * nv + r)."""
        u = self._uv(s)
        v = np.full(len(u), self._v[0])
        B0u, B1u = basis(u, self.s_knots, self.s_degree), basis(u, self.s_knots, self.s_degree, 1)
        B0v, B1v = basis(v, self.v_knots, self.v_degree), basis(v, self.v_knots, self.v_degree, 1)
        A0 = tensor(B0u, B0v)
        As = tensor(B1u, B0v) * (self._u[1] - self._u[0])
        Ah = tensor(B0u, B1v) * self.cross_scale
        return A0, As, Ah

    def arc_length(self, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        """(s (n+1,), cumulative 3D arc length of the boundary at s) by dense sampling."""
        s = np.linspace(0.0, 1.0, n + 1)
        X = self.evaluate(s)[0]
        return s, np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))))


def ribbons_from_file(source: str | RibbonFile) -> list[list[Ribbon]]:
    """The loops of :class:`Ribbon` of a ribbon file (a path or a read RibbonFile)."""
    f = source if isinstance(source, RibbonFile) else read_ribbons(source)
    return [[Ribbon.from_net(n) for n in loop] for loop in f.loops]
