"""Ribbon-based biharmonic patches from B-spline ribbons: the paper's own system.

A :class:`Ribbon` is an OCCT ``Geom_BSplineSurface`` (or ``Geom_BezierSurface``)
R(s, h): s runs along the side from its start corner, h into the patch, h = 0
on the boundary.  A :class:`BiharmonicPatch` takes loops of ribbons (outer loop
first) and runs the core's patch on them (:class:`cq_biharmonic.core.patch.Patch`, the
same one the hole filler runs):

    ribbons sampled -> BoundaryLoop per loop -> core Patch: domain, mesh, (s_i, h_i), solver
    -> SideRibbon per ribbon (R_s ds/dsigma, R_h) -> core u0, d0 and solve -> core fit -> face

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
from collections.abc import Sequence
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp

from ..core import fit as _fit
from ..core.boundary import BoundaryLoop, SideRibbon
from ..core.fit import FitOptions, interpolate_curve
from ..core.parameterization import LocalParam, boundary_gradient
from ..core.patch import BoundaryRows, Patch
from ..errors import FillError
from .ribbon import Ribbon, ribbons_from_file
from .ribbonfiles import RibbonFile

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
        domain: "auto", "project", "develop" or "rectangle" (see :mod:`cq_biharmonic.core.domain`).
        orient: "auto" (inner loops whose ribbon normals oppose the outer loop's are
            traversed backwards) or a list of booleans, one per loop, True to traverse
            that loop backwards.  Either way the loops are then checked (see
            ``_check_loops``): ribbons that do not chain corner to corner, a ribbon pointing
            out of the patch, an inner loop whose ribbons point into its own hole, or
            loops traversed against each other raise a FillError naming the loop.

    Attributes:
        loops: the ribbons as given.
        mesh: the domain mesh (V #V by 2, F, boundary loops).
        domain: the :class:`~cq_biharmonic.core.domain.Domain` of the loops.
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

    def _sample_loops(self) -> tuple[list[np.ndarray], list[np.ndarray], list[list[tuple]], list[list[tuple]]]:
        """Sample every ribbon's boundary uniformly in 3D arc length, about 3.5
        sqrt(resolution) samples around the patch (at least 4 per ribbon), in traversal
        order (reversed loops run each ribbon from s = 1 to 0).

        Returns per loop: X (#n,3) the samples (each ribbon's last one belongs to the
        next ribbon), N (#n,3) the ribbons' unit normals R_s x R_h there, per side
        (ribbon index, s (#m+1,), points (#m+1,3)), and per side the ends for
        ``_check_loops``."""
        lengths = [[r.arc_length(200)[1][-1] for r in lp] for lp in self.loops]
        total = sum(map(sum, lengths))
        hb = total / max(24, int(3.5 * math.sqrt(self.resolution)))
        X, N, sides_s, ends = [], [], [], []
        for k, (lp, ls) in enumerate(zip(self.loops, lengths)):
            rev = self._reversed[k]
            Xk, Nk, sk, ek = [], [], [], []
            for j in (list(range(len(lp)))[::-1] if rev else list(range(len(lp)))):
                s = self._sample(lp[j], max(4, int(round(ls[j] / hb))))
                if rev:
                    s = s[::-1].copy()
                x, Rs, Rh = lp[j].evaluate(s)
                n = np.cross(-Rs if rev else Rs, Rh)
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
                Xk.append(x[:-1])
                Nk.append(n[:-1])
                sk.append((j, s, x))
                ek.append((j, x[0], n[0], x[-1], n[-1]))
            X.append(np.vstack(Xk))
            N.append(np.vstack(Nk))
            sides_s.append(sk)
            ends.append(ek)
        return X, N, sides_s, ends

    @staticmethod
    def _boundary_loop(X: np.ndarray, N: np.ndarray, sides: list[tuple]) -> BoundaryLoop:
        """The core's description of one loop: every sample a mesh vertex, a corner where
        each ribbon starts, the positions u0 the ribbons' points (the mean of both
        ribbons' corners where they meet)."""
        u0 = np.zeros_like(X)
        corners, a = [], 0
        for _, s, x in sides:
            idx = (a + np.arange(len(s))) % len(X)
            w = np.ones(len(s))
            w[0] = w[-1] = 0.5
            u0[idx] += w[:, None] * x
            corners.append(a)
            a += len(s) - 1
        return BoundaryLoop(X, N, np.arange(len(X)), u0, corners)

    def _build(self, method: str) -> None:
        X, N, sides_s, ends = self._sample_loops()
        self._check_loops(X, N, ends)
        self.core = Patch([self._boundary_loop(x, n, sk) for x, n, sk in zip(X, N, sides_s)],
                          self.resolution, method)
        core = self.core
        self.domain, self.mesh = core.domain, core.mesh
        self._affine = self._domain_map(X, self.domain.loops)
        self._sides: list[_SideData] = []
        for sd, (j, s, _) in zip(core.sides, [t for sk in sides_s for t in sk]):
            r = self.loops[sd.loop][j]
            ncol = r.poles.shape[0] * r.poles.shape[1]
            self._sides.append(_SideData(sd.loop, j, self._reversed[sd.loop], core.side_positions(sd), s,
                                         self._col0[sd.loop][j] + np.arange(ncol)))
        self.sides = core.sides
        self.L, self.M, self.N = core.L, core.M, core.N
        self.params: list[LocalParam] = core.params
        self.solver = core.solver
        self.boundary = core.boundary
        self._assemble()
        self.vertices = core.solve(self._u0, self._d0)
        self._blend = None

    def _chain(self, sd: _SideData) -> np.ndarray:
        """ds/dsigma at the side's vertices (sigma: domain arc length fraction along the side)."""
        Vd = self.mesh.V[self.boundary[sd.pos]]
        step = np.linalg.norm(np.diff(Vd, axis=0), axis=1)
        sig = np.concatenate(([0.0], np.cumsum(step))) / step.sum()
        crv = interpolate_curve(sig, sd.s[:, None], k=3 if len(sig) >= 4 else 1)
        return crv(sig, 1)[:, 0]

    def _side_ribbons(self) -> tuple[list[SideRibbon], list[np.ndarray]]:
        """Per side the ribbon's first-order data for the core: dC/dsigma = R_s ds/dsigma
        (sigma the domain arc length) and R_h as it is; and per side the factor
        ds/dsigma on R_s (#k,), for the control-point maps."""
        ribs, chains = [], []
        for sd in self._sides:
            r = self.loops[sd.loop][sd.rib]
            Vd = self.mesh.V[self.boundary[sd.pos]]
            length = float(np.linalg.norm(np.diff(Vd, axis=0), axis=1).sum())
            chain = self._chain(sd) / length
            _, Rs, Rh = r.evaluate(sd.s)
            ribs.append(SideRibbon(chain[:, None] * Rs, Rh, np.ones(len(sd.s), bool)))
            chains.append(chain)
        return ribs, chains

    def _assemble(self) -> None:
        """Boundary data u0, d0 through the core (the ribbons' derivatives by OCCT
        evaluation), and the same as sparse maps from the control points (U0map, D0map:
        #B by #controls) with the core's corner weights and factors."""
        self._u0 = self.core.u0()
        ribs, chains = self._side_ribbons()
        self._d0 = self.core.boundary_derivatives(ribs, self._u0)
        nB = len(self.boundary)
        nrm = np.zeros((nB, 3))
        v0, vd, vs, vh = [], [], [], []
        for sd, sw, chain in zip(self._sides, self.core.weights, chains):
            r = self.loops[sd.loop][sd.rib]
            _, Rs, Rh = r.evaluate(sd.s)
            n = np.cross(-Rs if sd.reversed else Rs, Rh)
            nrm[sd.pos] += sw.w[:, None] * n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            A0, As, Ah = r.maps(sd.s)
            Ad = sp.diags(sw.a * chain) @ As + sp.diags(sw.b) @ Ah
            sgn = -1.0 if sd.reversed else 1.0
            for A, out in ((sp.diags(sw.w) @ A0, v0), (sp.diags(sw.w) @ Ad, vd),
                           (sp.diags(sgn * sw.w) @ As, vs), (sp.diags(sw.w) @ Ah, vh)):
                A = A.tocoo()
                out.append((sd.pos[A.row], sd.cols[A.col], A.data))
        shape = (nB, self.n_controls)

        def build(parts):
            return sp.csr_matrix((np.concatenate([d for *_, d in parts]),
                                  (np.concatenate([r for r, *_ in parts]),
                                   np.concatenate([c for _, c, _ in parts]))), shape)
        self.U0map, self.D0map = build(v0), build(vd)
        # traversal tangent and cross derivative (corner-averaged), for normals of moved nets
        self._Smap, self._Hmap = build(vs), build(vh)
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
        """The bicubic B-spline fit (:func:`cq_biharmonic.core.fit.fit_surface`) of the patch over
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
                :func:`cq_biharmonic.core.fit.fit_surface`).

        Returns (fit.Surface, FitReport, per-side samples (side, s, pcurve)).
        """
        from ..core.threads import one_blas_thread
        U = self.vertices if vertices is None else vertices
        size = float(np.ptp(U[self.boundary], axis=0).max())
        tol = GAP_TOL_REL * size if tolerance is None else tolerance
        tries = ([_fit.CELLS, *RETRY_CELLS] if cells is None else
                 [cells] if np.isscalar(cells) else list(cells))
        per_side: dict[int, list] = {}

        def rows_for(c: int) -> BoundaryRows:
            rows_c, per_side[c] = self._fit_rows(rows, max_refinements, c)
            return rows_c
        # BLAS single-threaded, as in the hole filler: the banded systems are small, and a
        # threaded BLAS beside another busy process slows them down several times
        with one_blas_thread():
            surf, rep, c = self.core.fit_best(U, rows_for, FitOptions(tol, angle_tolerance,
                                                                     max_refinements=max_refinements,
                                                                     fairness=fairness),
                                              tries, rotate=True)
        return surf, rep, per_side[c]

    def _fit_rows(self, rows: int | None, max_refinements: int, cells: int) -> tuple[BoundaryRows, list]:
        """The fit's boundary rows along every side for ``cells`` starting spans: ``rows``
        per mesh segment (default ROWS_PER_SPAN per knot span after ``max_refinements``
        halvings), check points between them; and per side (side, s, pcurve)."""
        if rows is None:
            V = self.mesh.V
            span = float(np.ptp(V, axis=0).max()) / (cells * 2 ** max_refinements)
            seg = float(np.mean([np.linalg.norm(np.diff(V[self.boundary[sd.pos]], axis=0), axis=1).mean()
                                 for sd in self._sides]))
            rows = max(2, int(math.ceil(ROWS_PER_SPAN * seg / span)))
        b_uv, b_X, b_N, c_uv, c_X, c_N, per_side = [], [], [], [], [], [], []
        for sd in self._sides:
            s, uv, x, n, crv = self._pcurve_samples(sd, 2 * rows)
            b_uv.append(uv[:-1:2]); b_X.append(x[:-1:2]); b_N.append(n[:-1:2])
            c_uv.append(uv[1::2]); c_X.append(x[1::2]); c_N.append(n[1::2])
            per_side.append((sd, s, crv))
        return BoundaryRows(np.vstack(b_uv), np.vstack(b_X), np.vstack(b_N),
                            np.vstack(c_uv), np.vstack(c_X), np.vstack(c_N)), per_side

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
        mesh to fit instead (:meth:`cq_biharmonic.patches.gbs.GBSPatch.to_face` passes its own,
        with a lighter ``fairness`` and finer starting ``cells``, see :meth:`fit`).

        Returns (face, report) where report holds the fit's figures and, per ribbon, the
        gap and normal angle measured on the face (``SideContinuity``)."""
        from OCP.BRep import BRep_Builder
        from OCP.BRepCheck import BRepCheck_Analyzer

        from ..occt.face import bspline_surface, make_face
        surf, rep, per_side = self.fit(vertices, tolerance=tolerance, angle_tolerance=angle_tolerance,
                                       fairness=fairness, cells=cells)
        bld = BRep_Builder()
        loops_out, pcurves, cont = [], {}, []
        for k in range(len(self.loops)):
            mine = [ps for ps in per_side if ps[0].loop == k]
            corners = self._corner_vertices(bld, k, mine)
            edges = []
            for e, (sd, s, crv) in enumerate(mine):
                index = 1000 * k + e
                edge, pcurves[index], c = self._side_edge(bld, sd, s, crv, corners[e - 1], corners[e], surf)
                edges.append(SimpleNamespace(edge=edge, index=index, reversed=sd.reversed))
                cont.append(c)
            loops_out.append(SimpleNamespace(edges=edges))
        face = make_face(bspline_surface(surf), loops_out, pcurves, tol=1e-7)
        if self.domain.mirrored:
            face = face.Reversed()
        valid = bool(BRepCheck_Analyzer(face).IsValid())
        report = SimpleNamespace(fit=rep, sides=sorted(cont, key=lambda c: (c.loop, c.side)), valid=valid,
                                 surface=surf)
        return face, report

    def _corner_vertices(self, bld, k: int, mine: list) -> list:
        """Loop k's corner vertices, one after each side in ``mine`` (traversal order): the
        mean of the two ribbons' corners, its tolerance covering both."""
        from OCP.gp import gp_Pnt
        from OCP.TopoDS import TopoDS_Vertex
        corners = []
        for a, b in zip(mine, mine[1:] + mine[:1]):
            ra, rb = self.loops[k][a[0].rib], self.loops[k][b[0].rib]
            pa = ra.evaluate(a[0].s[-1:])[0][0]
            pb = rb.evaluate(b[0].s[:1])[0][0]
            v = TopoDS_Vertex()
            bld.MakeVertex(v, gp_Pnt(*(0.5 * (pa + pb))), max(1e-7, np.linalg.norm(pa - pb)))
            corners.append(v)
        return corners

    def _side_edge(self, bld, sd: _SideData, s: np.ndarray, crv, va, vb, surf) -> tuple:
        """One side's edge (the ribbon's boundary curve between corner vertices va, vb in
        traversal order), its pcurve, and its gap and normal angle measured on the fitted
        surface at the samples s (``SideContinuity``); the edge's tolerance covers twice
        the gap."""
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge

        from ..occt.face import bspline_curve2d
        r = self.loops[sd.loop][sd.rib]
        if sd.reversed:
            va, vb = vb, va
        mk = BRepBuilderAPI_MakeEdge(r.surface.VIso(r._v[0]), va, vb, r._u[0], r._u[1])
        if not mk.IsDone():
            raise FillError(f"loop {sd.loop}, ribbon {sd.rib}: OCCT cannot make an edge of its boundary")
        # pcurve in the edge's own parameter u (s increasing): for a projected domain the
        # projection of the boundary curve's poles (exact), else a quintic through the
        # domain points at the samples
        if self._affine is not None:
            A, b = self._affine
            pcurve = bspline_curve2d(r.s_knots, r.poles[:, 0] @ A + b, r.s_degree)
        else:
            s_inc = np.sort(s)
            uu = r._uv(s_inc)
            spl = interpolate_curve(uu, crv(s_inc), k=5 if len(uu) >= 6 else 3)
            pcurve = bspline_curve2d(spl.t, spl.c, spl.k)
        uv = crv(s)
        x, Rs, Rh = r.evaluate(s)
        nr = np.cross(-Rs if sd.reversed else Rs, Rh)
        nr /= np.linalg.norm(nr, axis=1, keepdims=True)
        ang = np.degrees(np.arccos(np.clip(np.abs((surf.normals(uv) * nr).sum(1)), 0.0, 1.0)))
        gap = float(np.linalg.norm(surf(uv) - x, axis=1).max())
        bld.UpdateEdge(mk.Edge(), max(1e-7, 2.0 * gap))
        return mk.Edge(), pcurve, SideContinuity(sd.loop, sd.rib, gap, float(ang.max()), float(ang.mean()))
