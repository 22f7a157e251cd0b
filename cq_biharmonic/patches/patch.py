"""Ribbon-based biharmonic patches from B-spline ribbons: the paper's own system.

A :class:`Ribbon` is an OCCT ``Geom_BSplineSurface`` (or ``Geom_BezierSurface``)
R(s, h): s runs along the side from its start corner, h into the patch, h = 0
on the boundary.  A :class:`BiharmonicPatch` takes loops of ribbons (outer loop
first) and runs the hole filler's stages on them, with the same modules:

    ribbon boundaries -> domain.flatten -> mesh.triangulate ->
    parameterization.local_parameterizations (s_i, h_i) ->
    d0 = ds_i/dn dR_i/ds + dh_i/dn dR_i/dh -> BiharmonicSolver -> fit -> face

The boundary samples are uniform in 3D arc length along each ribbon; the local
parameterisation's s_i runs linearly in *domain* arc length sigma along side i,
so the tangential term of d0 carries the chain factor ds/dsigma (a spline
through the samples).  It does not affect continuity (R_s is tangent to the
boundary), only the shape.

Because u0 and d0 are linear in the ribbons' control points, so is the patch:
u = H0 u0 + H1 d0 = (H0 A0 + H1 A1) P with A0, A1 the B-spline basis maps of
the ribbons at the samples (Hermite data -> control points, the paper's
"Hermite to Bernstein" conversion).  The columns of that matrix are the
blending functions, one per ribbon control point; only rows 0 and 1 of each
ribbon enter (deeper rows get zero blending functions).  They are computed
from the kept factorisation, and moving control points re-evaluates the patch
without refactorising.

Loops may come in either direction: the outer loop decides the patch's
orientation, and an inner loop whose ribbons' normals R_s x R_h point against
the outer loop's is traversed backwards (its sides in reverse order, each
ribbon run from s = 1 to s = 0).  What reversing cannot mend is refused with a
FillError naming the loop: a ribbon pointing out of the patch (its normal opposes
its neighbours' at a corner), ribbons that do not chain corner to corner, an
outer loop turning clockwise or an inner loop counter-clockwise about its own
ribbons' normals (ribbons pointing out of the patch, or into an inner loop's hole).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from ..core import domain as _domain
from ..core.biharmonic import BiharmonicSolver
from ..errors import FillError
from ..core.fit import basis, interpolate_curve, tensor
from ..core.mesh import default_max_area, triangulate
from ..core.operators import boundary_mass, cotmatrix, massmatrix, triangle_areas
from ..core.parameterization import LocalParam, Side, boundary_gradient, local_parameterizations
from .ribbonfiles import RibbonFile, RibbonNet, read_ribbons

__all__ = ["Ribbon", "BiharmonicPatch", "SideContinuity", "ribbons_from_file"]

#: The product's bars for the face (DESIGN.md): a gap of 1e-6 on a model of about 10 units,
#: i.e. GAP_TOL_REL of the model size, and a normal angle of ANGLE_TOL_DEG along every side.
GAP_TOL_REL = 1e-7
ANGLE_TOL_DEG = 0.01
#: Consecutive ribbons of a loop must meet within this fraction of the model size.
TOL_CORNER = 1e-4
#: Rounds of local knot refinement of the fit.
FIT_REFINEMENTS = 2
#: Starting knot spans (along the domain's longer side) tried in turn when the fit from the
#: fit module's CELLS misses a tolerance.
RETRY_CELLS = (40, 80)
#: Fit rows per knot span along the boundary after the refinements.
ROWS_PER_SPAN = 5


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
                         s_degree: int | None = None, h_degree: int | None = None) -> "Ribbon":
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
    def from_net(cls, net: RibbonNet) -> "Ribbon":
        """A ribbon from a :class:`~cq_biharmonic.ribbonfiles.RibbonNet` (a file's ribbon)."""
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


@dataclass
class SideContinuity:
    """Continuity of a patch with one of its ribbons.

    Attributes:
        loop, side: the ribbon (loop index, ribbon index in the loop as given).
        gap: largest distance between the patch boundary and R(s, 0) (model units).
        angle_deg: largest angle between the patch normal and R_s x R_h (degrees).
        angle_mean_deg: mean of that angle over the samples.
    """
    loop: int
    side: int
    gap: float
    angle_deg: float
    angle_mean_deg: float


@dataclass
class _SideData:
    loop: int            # loop index
    rib: int             # index of the ribbon in the loop as given
    reversed: bool       # traversed from s = 1 to s = 0
    pos: np.ndarray      # boundary positions (into B) of the side's vertices, start..end corner
    s: np.ndarray        # ribbon parameter at those vertices
    cols: np.ndarray     # columns of the ribbon's control points in the global control vector


class BiharmonicPatch:
    """A ribbon-based biharmonic patch over loops of ribbons (outer loop first).

    Args:
        loops: per loop its ribbons (:class:`Ribbon`, or ``RibbonNet``), consecutive
            ribbons sharing their corners; at least 3 per loop.  Or a ribbon file path.
        resolution: about how many vertices the domain mesh has.
        domain: "auto", "project" or "develop" (see :mod:`cq_biharmonic.domain`).
        orient: "auto" (inner loops whose ribbon normals oppose the outer loop's are
            traversed backwards) or a list of booleans, one per loop, True to traverse
            that loop backwards.  Either way the loops are then checked (see
            ``_check_loops``): ribbons that do not chain corner to corner, a ribbon pointing
            out of the patch, an inner loop whose ribbons point into its own hole, or
            loops traversed against each other raise a FillError naming the loop.

    Attributes:
        loops: the ribbons as given.
        mesh: the domain mesh (V #V by 2, F, boundary loops).
        domain: the :class:`~cq_biharmonic.domain.Domain` of the loops.
        params: one LocalParam per side (in traversal order).
        solver: the factorised BiharmonicSolver.
        vertices: #V by 3 patch points at the mesh vertices (the direct solve).
        triangles: #F by 3 (= mesh.F).

    Raises:
        FillError: bad ribbons, too few per loop, wrongly oriented loops or ribbons, no
            valid domain.
    """

    def __init__(self, loops, resolution: int = 1500, domain: str = "auto", orient="auto"):
        if isinstance(loops, (str, RibbonFile)) or hasattr(loops, "__fspath__"):
            loops = ribbons_from_file(loops)
        loops = [[r if isinstance(r, Ribbon) else Ribbon.from_net(r) for r in lp] for lp in loops]
        if not loops:
            raise FillError("BiharmonicPatch: no loops of ribbons given")
        for k, lp in enumerate(loops):
            if len(lp) < 3:
                raise FillError(f"loop {k} has {len(lp)} ribbon(s); a patch needs at least 3 per loop "
                                "(split a ribbon in two)")
        self.loops = loops
        self.resolution = int(resolution)
        # control point numbering: ribbon by ribbon, loops in order, poles (i, r) -> i * nv + r
        self._col0 = []
        c = 0
        for lp in loops:
            row = []
            for r in lp:
                row.append(c)
                c += r.poles.shape[0] * r.poles.shape[1]
            self._col0.append(row)
        self.n_controls = c
        self._reversed = self._orientation(orient)
        self._build(domain)

    # -- set-up ------------------------------------------------------------------------
    def _orientation(self, orient) -> list[bool]:
        if orient != "auto":
            flags = [bool(x) for x in orient]
            if len(flags) != len(self.loops):
                raise FillError(f"orient needs one flag per loop ({len(self.loops)}), got {len(flags)}")
            return flags
        means = []
        for lp in self.loops:
            acc = np.zeros(3)
            for r in lp:
                s, ell = r.arc_length(64)
                _, Rs, Rh = r.evaluate(s)
                n = np.cross(Rs, Rh)
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
                acc += (0.5 * (n[1:] + n[:-1]) * np.diff(ell)[:, None]).sum(0)
            means.append(acc)
        return [False] + [bool(np.dot(m, means[0]) < 0) for m in means[1:]]

    def _check_loops(self, X: list[np.ndarray], N: list[np.ndarray], ends: list[list[tuple]]) -> None:
        """Refuse loops the patch cannot be oriented over, naming the loop (and ribbon).

        X, N: per loop (#m,3) boundary samples in traversal order and the ribbons' unit
        normals R_s x R_h there (R_s along the traversal); ends: per loop, per side in
        traversal order, (ribbon index, start point, start normal, end point, end normal).

        * Consecutive sides must meet (within TOL_CORNER of the model size) and their
          normals must not oppose at the shared corner: a ribbon whose row 1 lies on the
          wrong side of row 0 (pointing out of the patch) or that runs backwards fails here.
        * The patch lies to the left of every loop about the ribbons' normals, so the
          outer loop turns counter-clockwise about them and an inner loop clockwise.  The
          total turning of each loop in the ribbons' tangent planes (its geodesic
          curvature plus corner angles) is 2 pi minus the Gaussian curvature it encloses
          (Gauss-Bonnet): an inner loop turning by more than +pi, or an outer loop by less
          than -pi, is traversed the wrong way for its ribbons (for an inner loop: run in
          the outer loop's direction with ribbons pointing into its own hole).  Reversing
          the traversal cannot fix that (it flips the normals against the other loops'),
          so it is an error whatever ``orient`` says.
        * An inner loop whose mean unit normal (length-weighted) opposes the outer loop's,
          both means at least 0.5 long (loops that do not wrap around a tube, where the
          normals cancel), is traversed against it; ``orient="auto"`` never does that,
          explicit flags can."""
        size = float(np.ptp(np.vstack(X), axis=0).max())
        means = []
        for Xk, Nk in zip(X, N):
            seg = np.linalg.norm(np.roll(Xk, -1, axis=0) - Xk, axis=1)
            means.append((Nk * seg[:, None]).sum(0) / seg.sum())
        for k in range(1, len(X)):
            if min(np.linalg.norm(means[0]), np.linalg.norm(means[k])) > 0.5 and means[0] @ means[k] < 0:
                raise FillError(f"inner loop {k} is traversed against the outer loop: its ribbons' normals "
                                "R_s x R_h face away from the outer loop's; flip its orient flag (or use "
                                "orient='auto')")
        for k, ek in enumerate(ends):
            for (i, _, _, xe, ne), (j, xs, ns, _, _) in zip(ek, ek[1:] + ek[:1]):
                gap = float(np.linalg.norm(xe - xs))
                if gap > TOL_CORNER * size:
                    raise FillError(f"loop {k}: ribbon {j} does not start where ribbon {i} ends "
                                    f"(they are {gap:.3g} apart); consecutive ribbons must share "
                                    "their corners, each running from its start corner to its end corner")
                if float(ne @ ns) < 0.0:
                    raise FillError(f"loop {k}: the tangent planes of ribbons {i} and {j} face opposite "
                                    "ways at their shared corner (R_s x R_h); one of them points out "
                                    "of the patch (row 1 on the wrong side of row 0)")
        for k, (Xk, Nk) in enumerate(zip(X, N)):
            a = Xk - np.roll(Xk, 1, axis=0)
            b = np.roll(Xk, -1, axis=0) - Xk
            a = a - (a * Nk).sum(1, keepdims=True) * Nk
            b = b - (b * Nk).sum(1, keepdims=True) * Nk
            turning = float(np.arctan2((Nk * np.cross(a, b)).sum(1), (a * b).sum(1)).sum())
            if k == 0 and turning < -np.pi:
                raise FillError(f"loop 0 (the outer loop) turns clockwise about its ribbons' normals "
                                f"(total turning {np.degrees(turning):.0f} deg): its ribbons point out of "
                                "the patch; flip their cross derivatives, or give the loops outer loop first")
            if k > 0 and turning > np.pi:
                raise FillError(f"inner loop {k} turns counter-clockwise about its ribbons' normals "
                                f"(total turning {np.degrees(turning):.0f} deg), as an outer loop does: its "
                                "ribbons point into its own hole instead of into the patch; flip their "
                                "cross derivatives (row 1 to the other side of row 0)")

    def control_points(self) -> np.ndarray:
        """(#controls, 3) every ribbon's poles, in the patch's numbering (see ``control_index``)."""
        return np.vstack([r.poles.reshape(-1, 3) for lp in self.loops for r in lp])

    def control_index(self) -> list[tuple[int, int, int, int]]:
        """Per control point (loop, ribbon, i along s, r along h)."""
        out = []
        for k, lp in enumerate(self.loops):
            for j, r in enumerate(lp):
                nu, nv = r.poles.shape[:2]
                out += [(k, j, i, rr) for i in range(nu) for rr in range(nv)]
        return out

    def _sample(self, r: Ribbon, m: int) -> np.ndarray:
        """m + 1 parameters uniform in 3D arc length from s = 0 to 1."""
        s, ell = r.arc_length(max(200, 8 * m))
        if ell[-1] <= 0:
            raise FillError("a ribbon's boundary curve has zero length")
        t = np.interp(np.linspace(0.0, ell[-1], m + 1), ell, s)
        t[0], t[-1] = 0.0, 1.0
        return t

    def _build(self, method: str) -> None:
        lengths = [[r.arc_length(200)[1][-1] for r in lp] for lp in self.loops]
        total = sum(map(sum, lengths))
        n_b = max(24, int(3.5 * math.sqrt(self.resolution)))
        hb = total / n_b
        X, N, sides_s, ends = [], [], [], []
        for k, (lp, ls) in enumerate(zip(self.loops, lengths)):
            rev = self._reversed[k]
            idx = list(range(len(lp)))[::-1] if rev else list(range(len(lp)))
            Xk, Nk, sk, ek = [], [], [], []
            for j in idx:
                r = lp[j]
                m = max(4, int(round(ls[j] / hb)))
                s = self._sample(r, m)
                if rev:
                    s = s[::-1].copy()
                x, Rs, Rh = r.evaluate(s)
                n = np.cross(-Rs if rev else Rs, Rh)
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
                Xk.append(x[:-1])
                Nk.append(n[:-1])
                sk.append((j, s))
                ek.append((j, x[0], n[0], x[-1], n[-1]))
            X.append(np.vstack(Xk))
            N.append(np.vstack(Nk))
            sides_s.append(sk)
            ends.append(ek)
        self._check_loops(X, N, ends)
        self.domain = _domain.flatten(X, N, method)
        P = self.domain.loops
        self._affine = self._domain_map(X, P)
        self.mesh = triangulate(P, max_area=default_max_area(P, self.resolution))
        mesh = self.mesh
        offsets = np.cumsum([0] + [len(lp) for lp in mesh.loops])
        self._sides: list[_SideData] = []
        sides: list[Side] = []
        for k, sk in enumerate(sides_s):
            nb = len(mesh.loops[k])
            a = 0
            for j, s in sk:
                idx = (a + np.arange(len(s))) % nb
                sides.append(Side(k, idx))
                r = self.loops[k][j]
                ncol = r.poles.shape[0] * r.poles.shape[1]
                self._sides.append(_SideData(k, j, self._reversed[k], offsets[k] + idx, s,
                                             self._col0[k][j] + np.arange(ncol)))
                a += len(s) - 1
        self.sides = sides
        self.L = cotmatrix(mesh.V, mesh.F)
        self.M = massmatrix(mesh.V, mesh.F)
        self.N = boundary_mass(mesh.V, mesh.loops)
        self.params: list[LocalParam] = local_parameterizations(mesh, self.L, sides)
        self.solver = BiharmonicSolver(mesh, self.L, self.M, self.N)
        self.boundary = self.solver.boundary
        self._assemble()
        self.vertices = self.solver.solve(self._u0, self._d0)
        self._blend = None

    def _chain(self, sd: _SideData) -> np.ndarray:
        """ds/dsigma at the side's vertices (sigma: domain arc length fraction along the side)."""
        Vd = self.mesh.V[self.boundary[sd.pos]]
        step = np.linalg.norm(np.diff(Vd, axis=0), axis=1)
        sig = np.concatenate(([0.0], np.cumsum(step))) / step.sum()
        crv = interpolate_curve(sig, sd.s[:, None], k=3 if len(sig) >= 4 else 1)
        return crv(sig, 1)[:, 0]

    def _assemble(self) -> None:
        """Boundary data u0, d0 by OCCT evaluation, and the same as sparse maps from the
        control points (U0map, D0map: #B by #controls), corners averaged between sides."""
        nB = len(self.boundary)
        u0, d0, nrm = np.zeros((nB, 3)), np.zeros((nB, 3)), np.zeros((nB, 3))
        hits = np.zeros(nB)
        v0, vd, vs, vh = [], [], [], []
        for sd, lp in zip(self._sides, self.params):
            r = self.loops[sd.loop][sd.rib]
            w = np.ones(len(sd.s))
            w[0] = w[-1] = 0.5
            chain = self._chain(sd)
            x, Rs, Rh = r.evaluate(sd.s)
            a = lp.ds_dn * chain
            b = lp.dh_dn
            u0[sd.pos] += w[:, None] * x
            d0[sd.pos] += w[:, None] * (a[:, None] * Rs + b[:, None] * Rh)
            n = np.cross(-Rs if sd.reversed else Rs, Rh)
            nrm[sd.pos] += w[:, None] * n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            hits[sd.pos] += w
            A0, As, Ah = r.maps(sd.s)
            Ad = sp.diags(a) @ As + sp.diags(b) @ Ah
            sgn = -1.0 if sd.reversed else 1.0
            for A, out in ((sp.diags(w) @ A0, v0), (sp.diags(w) @ Ad, vd),
                           (sp.diags(sgn * w) @ As, vs), (sp.diags(w) @ Ah, vh)):
                A = A.tocoo()
                out.append((sd.pos[A.row], sd.cols[A.col], A.data))
        if not np.allclose(hits, 1.0):
            raise FillError("internal: the sides do not cover the boundary once")
        shape = (nB, self.n_controls)

        def build(parts):
            return sp.csr_matrix((np.concatenate([d for *_, d in parts]),
                                  (np.concatenate([r for r, *_ in parts]),
                                   np.concatenate([c for _, c, _ in parts]))), shape)
        self.U0map, self.D0map = build(v0), build(vd)
        # traversal tangent and cross derivative (corner-averaged), for normals of moved nets
        self._Smap, self._Hmap = build(vs), build(vh)
        self._u0, self._d0 = u0, d0
        self._nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)

    # -- results -----------------------------------------------------------------------
    @property
    def triangles(self) -> np.ndarray:
        return self.mesh.F

    def evaluate(self, control_points: np.ndarray | None = None) -> np.ndarray:
        """Patch points at the mesh vertices (#V, 3) for the given control points
        ((#controls, 3) in the numbering of ``control_points()``; default the ribbons'
        own), by one back-substitution with the kept factorisation."""
        if control_points is None:
            return self.vertices
        P = np.asarray(control_points, float).reshape(self.n_controls, -1)
        return self.solver.solve(self.U0map @ P, self.D0map @ P)

    def boundary_data(self) -> tuple[np.ndarray, np.ndarray]:
        """(u0, d0): #B by 3 boundary positions and inward normal derivatives, as solved."""
        return self._u0.copy(), self._d0.copy()

    def continuity(self, vertices: np.ndarray | None = None,
                   control_points: np.ndarray | None = None) -> list[SideContinuity]:
        """G0 and G1 of the mesh solution against the ribbons, per ribbon.

        ``vertices`` (default the patch's) are judged against the ribbons with the
        given ``control_points`` (default their own; e.g. after ``moved``).

        The patch normal at a boundary vertex is the cross product of the gradient of
        the solution there (a local quadratic least-squares fit over the vertex's
        2-ring, second-order accurate), compared with R_s x R_h of the side's ribbon
        (averaged at corners); the gap is |u - R(s, 0)| (non-zero only where two
        ribbons' corners disagree)."""
        U = self.vertices if vertices is None else vertices
        if control_points is None:
            nr, X0 = self._nrm, None
        else:
            P = np.asarray(control_points, float).reshape(self.n_controls, 3)
            nr = np.cross(self._Smap @ P, self._Hmap @ P)
            nr /= np.maximum(np.linalg.norm(nr, axis=1, keepdims=True), 1e-300)
            X0 = self.U0map @ P
        Gx, Gy = boundary_gradient(self.mesh.V, self.mesh.F, self.mesh.loops)
        n = np.cross(Gx @ U, Gy @ U)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        sgn = np.sign(np.median((n * nr).sum(1)))
        ang = np.degrees(np.arccos(np.clip(sgn * (n * nr).sum(1), -1.0, 1.0)))
        out = []
        for sd in self._sides:
            r = self.loops[sd.loop][sd.rib]
            x = r.evaluate(sd.s)[0] if X0 is None else X0[sd.pos]
            gap = float(np.linalg.norm(U[self.boundary[sd.pos]] - x, axis=1).max())
            a = ang[sd.pos]
            out.append(SideContinuity(sd.loop, sd.rib, gap, float(a.max()), float(a.mean())))
        return sorted(out, key=lambda c: (c.loop, c.side))

    # -- blending functions ------------------------------------------------------------
    def blending_functions(self) -> np.ndarray:
        """#V by #controls: column c is the patch of the Kronecker delta at control point c
        (H0 A0 + H1 A1 from the kept factorisation, computed once and cached).
        patch = blending_functions() @ control_points()."""
        if self._blend is None:
            self._blend = self.solver.solve(self.U0map.toarray(), self.D0map.toarray())
        return self._blend

    def hermite_blending(self, which: str, boundary_indices: np.ndarray) -> np.ndarray:
        """Columns of H0 or H1 (the generalised Hermite blending functions) at boundary
        positions ``boundary_indices`` (into np.concatenate(mesh.loops))."""
        return self.solver.blending(which, boundary_indices)

    def moved(self, index: int, delta: Sequence[float]) -> np.ndarray:
        """Patch points (#V, 3) after moving control point ``index`` by ``delta``:
        vertices + blending function x delta (no new factorisation or solve)."""
        B = self.blending_functions()
        return self.vertices + np.outer(B[:, index], np.asarray(delta, float))

    def active_controls(self) -> np.ndarray:
        """Indices of the control points that enter the patch (rows 0 and 1 of each ribbon)."""
        return np.flatnonzero(np.asarray(abs(self.U0map).sum(0) + abs(self.D0map).sum(0)).ravel() > 0)

    # -- B-spline face -----------------------------------------------------------------
    @staticmethod
    def _domain_map(X: list[np.ndarray], P: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
        """The affine map x -> x A + b (A (3,2), b (2,)) taking the 3D boundary samples X
        (per loop (#m,3)) to their domain points P (per loop (#m,2)), when the domain is
        one (a projection, mirrored or not; to round-off); None otherwise (a development)."""
        Xs, Ps = np.vstack(X), np.vstack(P)
        c = Xs.mean(axis=0)
        M = np.column_stack((Xs - c, np.ones(len(Xs))))
        sol = np.linalg.lstsq(M, Ps, rcond=None)[0]
        size = float(np.ptp(Ps, axis=0).max())
        if np.abs(M @ sol - Ps).max() > 1e-10 * size:
            return None
        A = sol[:3]
        return A, sol[3] - c @ A

    def _pcurve(self, sd: _SideData):
        """The side's domain curve as a function of the ribbon parameter s: uv(s) (#s,2).

        For a projected domain it is the projection of the ribbon's boundary itself
        (exact); for a developed one, the quintic through the side's domain points at
        their ribbon parameters."""
        r = self.loops[sd.loop][sd.rib]
        if self._affine is not None:
            A, b = self._affine
            return lambda s: r.evaluate(np.asarray(s, float))[0] @ A + b
        Vd = self.mesh.V[self.boundary[sd.pos]]
        k = 5 if len(sd.s) >= 6 else 3
        return (interpolate_curve(sd.s, Vd, k=k) if not sd.reversed else
                interpolate_curve(sd.s[::-1], Vd[::-1], k=k))

    def _pcurve_samples(self, sd: _SideData, sub: int):
        """Fit samples along a side: ribbon parameters s (#m,) (sub per mesh segment), their
        domain points uv (#m,2), 3D points x (#m,3), ribbon unit normals n (#m,3), and the
        side's domain curve uv(s)."""
        Vd = self.mesh.V[self.boundary[sd.pos]]
        crv = self._pcurve(sd)
        f = np.arange(sub) / sub
        s = np.concatenate(((sd.s[:-1, None] + f * np.diff(sd.s)[:, None]).ravel(), sd.s[-1:]))
        r = self.loops[sd.loop][sd.rib]
        x, Rs, Rh = r.evaluate(s)
        n = np.cross(-Rs if sd.reversed else Rs, Rh)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        uv = x @ self._affine[0] + self._affine[1] if self._affine is not None else crv(s)
        uv[::sub] = Vd
        return s, uv, x, n, crv

    def fit(self, vertices: np.ndarray | None = None, tolerance: float | None = None,
            angle_tolerance: float = ANGLE_TOL_DEG, rows: int | None = None,
            max_refinements: int = FIT_REFINEMENTS, cells: int | None = None,
            fairness: float = 1.0):
        """The bicubic B-spline fit (:func:`cq_biharmonic.fit.fit_surface`) of the patch over
        the domain, with the ribbons' boundaries and tangent planes imposed.

        Args:
            vertices: #V by 3 patch points at the mesh vertices (default the patch's).
            tolerance: gap to reach (model units); default GAP_TOL_REL of the boundary's size.
            angle_tolerance: normal angle to reach (degrees).
            rows: fit rows per boundary segment of the mesh (check points between them);
                default enough for ROWS_PER_SPAN rows per knot span after
                ``max_refinements`` halvings (a refined span with fewer rows leaves the
                boundary curve of the surface free between them, and refining makes the
                fit worse instead of better).
            max_refinements: rounds of local knot refinement.
            cells: knot spans along the longer side of the domain at the start (a number,
                or a sequence of them to try in turn as below).  Default:
                the fit's CELLS, then, if that fit misses a tolerance, each of
                RETRY_CELLS in turn until one meets both; the best fit is kept (near
                twist-incompatible corners the refinement's outcome depends on where the
                knots fall).
            fairness: factor on the fit's fairness energy over the domain (see
                :func:`cq_biharmonic.fit.fit_surface`).

        Returns (fit.Surface, FitReport, per-side samples (side, s, pcurve)).
        """
        from ..core.threads import one_blas_thread
        from ..core import fit as _fit
        U = self.vertices if vertices is None else vertices
        size = float(np.ptp(U[self.boundary], axis=0).max())
        tol = GAP_TOL_REL * size if tolerance is None else tolerance
        best = None
        # BLAS single-threaded, as in the hole filler: the banded systems are small, and a
        # threaded BLAS beside another busy process slows them down several times
        with one_blas_thread():
            tries = ([_fit.CELLS, *RETRY_CELLS] if cells is None else
                     [cells] if np.isscalar(cells) else list(cells))
            for c in tries:
                surf, rep, per_side = self._fit_once(U, tol, angle_tolerance, rows, max_refinements, c,
                                                      fairness)
                score = max(rep.gap / tol, rep.angle_deg / angle_tolerance)
                if best is None or score < best[0]:
                    best = (score, surf, rep, per_side)
                if score <= 1.0:
                    break
        return best[1:]

    def _fit_once(self, U: np.ndarray, tol: float, angle_tolerance: float, rows: int | None,
                  max_refinements: int, cells: int, fairness: float = 1.0):
        """One fit from ``cells`` starting spans (see :meth:`fit`)."""
        from ..core import fit as _fit
        if rows is None:
            V = self.mesh.V
            ext = float(np.ptp(V, axis=0).max())
            span = ext / (cells * 2 ** max_refinements)
            seg = float(np.mean([np.linalg.norm(np.diff(V[self.boundary[sd.pos]], axis=0), axis=1).mean()
                                 for sd in self._sides]))
            rows = max(2, int(math.ceil(ROWS_PER_SPAN * seg / span)))
        b_uv, b_X, b_N, c_uv, c_X, c_N, per_side = [], [], [], [], [], [], []
        for sd in self._sides:
            s, uv, x, n, crv = self._pcurve_samples(sd, 2 * rows)
            b_uv.append(uv[:-1:2]); b_X.append(x[:-1:2]); b_N.append(n[:-1:2])
            c_uv.append(uv[1::2]); c_X.append(x[1::2]); c_N.append(n[1::2])
            per_side.append((sd, s, crv))
        B = self.boundary
        interior = np.setdiff1d(np.arange(len(self.mesh.V)), B)
        # the fit's banded solve orders the control points u-major, so its bandwidth grows
        # with the number of poles in v: when v is the longer side, fit in the coordinates
        # (a, b) = (v, -u) (a rotation: the normals keep their sign) and turn the surface
        # back (the same fit: the knot rules treat both directions alike)
        rot = bool(np.ptp(self.mesh.V[:, 1]) > np.ptp(self.mesh.V[:, 0]))

        def to_fit(uv: np.ndarray) -> np.ndarray:
            return np.column_stack((uv[:, 1], -uv[:, 0])) if rot else uv
        surf, rep = _fit.fit_surface(to_fit(np.vstack(b_uv)), np.vstack(b_X), np.vstack(b_N),
                                     to_fit(self.mesh.V[interior]), U[interior],
                                     to_fit(np.vstack(c_uv)), np.vstack(c_X), np.vstack(c_N),
                                     tol, angle_tolerance, max_refinements=max_refinements, cells=cells,
                                     quad_uv=to_fit(self.mesh.V[self.mesh.F].mean(axis=1)),
                                     quad_w=triangle_areas(self.mesh.V, self.mesh.F),
                                     fairness=fairness)
        if rot:
            # S(u, v) = S'(v, -u): the b basis reflected is a basis in u on the knots -t_b
            # reversed, its poles in reverse order
            surf = _fit.Surface(-surf.tv[::-1].copy(), surf.tu, surf.k,
                                np.ascontiguousarray(surf.P[:, ::-1, :].transpose(1, 0, 2)))
            rep = _fit.FitReport(rep.gap, rep.angle_deg, rep.cells[::-1], rep.refinements)
        return surf, rep, per_side

    def to_face(self, tolerance: float | None = None, angle_tolerance: float = ANGLE_TOL_DEG,
                vertices: np.ndarray | None = None, fairness: float = 1.0,
                cells: int | Sequence[int] | None = None):
        """The patch as a trimmed B-spline face (TopoDS_Face), trimmed by edges built from
        the ribbons' boundary curves (shared vertices at the corners).

        The fit imposes the ribbons' boundaries and tangent planes at the product's bars
        by default (a gap of GAP_TOL_REL of the model size, ANGLE_TOL_DEG degrees).  On a
        projected domain the pcurves are the projections of the boundary curves (exact);
        on a developed one, quintics through the domain points.  Where neighbouring
        ribbons are not twist compatible at a corner no C2 surface is exactly G1 with
        both, and the normal angle there grows with the local knot span; when the first
        fit misses a bar, :meth:`fit` starts again from finer spans (RETRY_CELLS).

        ``vertices`` (#V by 3, default the patch's own) are other patch points on the same
        mesh to fit instead (:meth:`cq_biharmonic.gbs.GBSPatch.to_face` passes its own,
        with a lighter ``fairness`` and finer starting ``cells``, see :meth:`fit`).

        Returns (face, report) where report holds the fit's figures and, per ribbon, the
        gap and normal angle measured on the face (``SideContinuity``)."""
        from OCP.BRep import BRep_Builder
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
        from OCP.BRepCheck import BRepCheck_Analyzer
        from OCP.TopoDS import TopoDS_Vertex
        from OCP.gp import gp_Pnt
        from ..occt.face import bspline_curve2d, bspline_surface, make_face
        surf, rep, per_side = self.fit(vertices, tolerance=tolerance, angle_tolerance=angle_tolerance,
                                       fairness=fairness, cells=cells)
        gs = bspline_surface(surf)
        bld = BRep_Builder()
        # corner vertices: the mean of the two ribbons' corners, tolerance covering both
        loops_out, pcurves, cont = [], {}, []
        k_side = 0
        for k in range(len(self.loops)):
            mine = [ps for ps in per_side if ps[0].loop == k]
            corners = []
            for a, b in zip(mine, mine[1:] + mine[:1]):
                ra, rb = self.loops[k][a[0].rib], self.loops[k][b[0].rib]
                pa = ra.evaluate(a[0].s[-1:])[0][0]
                pb = rb.evaluate(b[0].s[:1])[0][0]
                v = TopoDS_Vertex()
                bld.MakeVertex(v, gp_Pnt(*(0.5 * (pa + pb))), max(1e-7, np.linalg.norm(pa - pb)))
                corners.append(v)
            edges = []
            for e, (sd, s, crv) in enumerate(mine):
                r = self.loops[k][sd.rib]
                curve = r.surface.VIso(r._v[0])
                va, vb = corners[e - 1], corners[e]          # traversal start, end
                if sd.reversed:
                    va, vb = vb, va
                mk = BRepBuilderAPI_MakeEdge(curve, va, vb, r._u[0], r._u[1])
                if not mk.IsDone():
                    raise FillError(f"loop {k}, ribbon {sd.rib}: OCCT cannot make an edge of its boundary")
                index = 1000 * k + e
                edges.append(SimpleNamespace(edge=mk.Edge(), index=index, reversed=sd.reversed))
                # pcurve in the edge's own parameter u (s increasing): for a projected
                # domain the projection of the boundary curve's poles (exact), else a
                # quintic through the domain points at the samples
                if self._affine is not None:
                    A, b = self._affine
                    pcurves[index] = bspline_curve2d(r.s_knots, r.poles[:, 0] @ A + b, r.s_degree)
                else:
                    s_inc = np.sort(s)
                    uu = r._uv(s_inc)
                    spl = interpolate_curve(uu, crv(s_inc), k=5 if len(uu) >= 6 else 3)
                    pcurves[index] = bspline_curve2d(spl.t, spl.c, spl.k)
                # measure on the fitted surface at the samples (gap and angle)
                uv = crv(s)
                x, Rs, Rh = r.evaluate(s)
                nr = np.cross(-Rs if sd.reversed else Rs, Rh)
                nr /= np.linalg.norm(nr, axis=1, keepdims=True)
                nf = surf.normals(uv)
                ang = np.degrees(np.arccos(np.clip(np.abs((nf * nr).sum(1)), 0.0, 1.0)))
                gap = float(np.linalg.norm(surf(uv) - x, axis=1).max())
                cont.append(SideContinuity(k, sd.rib, gap, float(ang.max()), float(ang.mean())))
                tol = max(1e-7, 2.0 * gap)
                bld.UpdateEdge(mk.Edge(), tol)
                k_side += 1
            loops_out.append(SimpleNamespace(edges=edges))
        face = make_face(gs, loops_out, pcurves, tol=1e-7)
        if self.domain.mirrored:
            face = face.Reversed()
        valid = bool(BRepCheck_Analyzer(face).IsValid())
        report = SimpleNamespace(fit=rep, sides=sorted(cont, key=lambda c: (c.loop, c.side)), valid=valid,
                                 surface=surf)
        return face, report
