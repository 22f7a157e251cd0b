"""The patch: one path from a boundary description to the fitted B-spline surface.

    boundary loops (BoundaryLoop) -> planar domain (domain.flatten) -> mesh (Triangle)
    -> sides and local parameterisations (s_i, h_i) -> operators L, M, N
    -> boundary data u0, d0 (boundary.py) -> biharmonic solve -> B-spline fit

Both front ends run it: the hole filler (:mod:`cq_biharmonic.occt.hole`, the OCCT
faces around a hole) and the ribbon patches (:mod:`cq_biharmonic.patches.patch`,
B-spline ribbons).  What differs between them is only what they describe: how the
boundary is sampled, the ribbons of the sides, and the rows the fit must meet
(positions and tangent planes along the boundary, with check points between them).
numpy and scipy only.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from . import domain as _domain
from .biharmonic import BiharmonicSolver
from .boundary import (
    BoundaryLoop,
    Interior,
    SideRibbon,
    SideWeights,
    corner_weights,
    loop_sides,
    side_derivative,
    side_starts,
)
from .domain import Domain
from .fit import CURVATURE_TOL, FitData, FitOptions, FitReport, Surface, fit_surface
from .mesh import default_max_area, triangulate
from .operators import boundary_mass, cotmatrix, massmatrix, triangle_areas
from .parameterization import LocalParam, Side, harmonic, local_parameterizations, normal_derivative
from .reference import Reference, reference

#: The fit of a hole filled as its quadric (an exact reference): quintic, EXACT_CELLS spans
#: along the longer side, no breaks.  Its data are the quadric's, smooth to every order,
#: and a bicubic of 26 spans can meet a gap of 1e-6 along the edges of a radius-10 sphere
#: only by bending at the knot spacing (the spread of its mean curvature 5e-4 on the
#: referee's pentagon, 2.4e-2 on its box corner); the quintic's error falls as h^6:
#: 4e-4 and 2.5e-3.  Holes whose data are the biharmonic solution keep the bicubic,
#: which follows its discretisation less (a quintic raised the torus saddle's 4.5e-3
#: to 5.9e-3 and folded the loft's curvature at the edges).
EXACT_DEGREE = 5
EXACT_CELLS = 12


@dataclass
class BoundaryRows:
    """What the fit must meet along the boundary, in domain coordinates.

    Attributes:
        uv, X, N: (#b,2) domain points, (#b,3) 3D points and (#b,3) unit normals of the
            samples the fit is fitted to (NaN normals where only the position counts).
        chk_uv, chk_X, chk_N: check points between them, same layout.
        breaks_uv: (#k,2) domain points where the boundary data are only G1 (see
            :class:`~cq_biharmonic.core.fit.FitData`), or None.
        W: (#b,3,3) the neighbours' second fundamental forms at the samples (3D tensors,
            II(a, b) = a . W b, relative to N) where the patch must meet their curvature
            (G2), NaN elsewhere; None: no G2 samples.
        tau, T: (#b,2) unit domain directions of the pcurves at the samples and (#b,3)
            the curve's derivative along them (see FitData.bnd_tau), NaN rows where not
            imposed; None: nowhere.
    """
    uv: np.ndarray
    X: np.ndarray
    N: np.ndarray
    chk_uv: np.ndarray
    chk_X: np.ndarray
    chk_N: np.ndarray
    breaks_uv: np.ndarray | None = None
    W: np.ndarray | None = None
    tau: np.ndarray | None = None
    T: np.ndarray | None = None


class Patch:
    """Domain, mesh, sides, local parameterisations and the factorised solver of one
    patch, from its boundary loops (outer loop first).

    Args:
        loops: one :class:`~cq_biharmonic.core.boundary.BoundaryLoop` per loop.
        resolution: about how many vertices the mesh has.
        method: the domain's method, "auto", "project", "develop", "rectangle" or "polygon"
            (:func:`cq_biharmonic.core.domain.flatten`).
        interior: points and curves inside the domain the patch passes through (their
            mesh vertices are held at the given points), or None.
        domain: a domain already flattened from the same loops (a second patch over
            the same boundary, e.g. with interior constraints), or None to flatten.
        rectangle: whether "auto" may lay a loop of four corners on a rectangle (the hole
            filler's choice for steep strips) and a loop that neither projects nor develops
            on a polygon; the ribbon patches keep projection and development.

    Attributes:
        loops: as given.
        domain: the planar domain (:class:`~cq_biharmonic.core.domain.Domain`).
        mesh: its triangulation, whose boundary vertices are the loops' ``vertices``.
        L, M, N: cotangent Laplacian, lumped mass and boundary mass (#V by #V).
        sides: the sides of every loop (traversal order, loop by loop).
        params: one LocalParam (s_i, h_i and their normal derivatives) per side.
        solver: the factorised biharmonic system.
        boundary: (#B,) mesh indices of the boundary vertices, loop by loop.
        offsets: (#loops+1,) where each loop starts in ``boundary``.
        interior: as given; uf (#inner,3) the values held at ``mesh.inner``.
    """

    def __init__(self, loops: Sequence[BoundaryLoop], resolution: int, method: str = "auto",
                 interior: Interior | None = None, domain: Domain | None = None,
                 rectangle: bool = False) -> None:
        self.loops = list(loops)
        corners = ([np.asarray(lp.vertices)[list(lp.corners)] for lp in self.loops]
                   if rectangle or method in ("rectangle", "polygon") else None)
        self.domain = domain if domain is not None else _domain.flatten(
            [lp.X for lp in self.loops], [lp.N for lp in self.loops], method, corners)
        fem = [P[lp.vertices] for P, lp in zip(self.domain.loops, self.loops)]
        self.interior = interior if interior is not None and len(interior) else None
        self.uf: np.ndarray | None = None
        pts: np.ndarray | None = None
        polys: list[np.ndarray] = []
        if self.interior:
            pts, polys, self.uf = self.interior.held()
        self.mesh = triangulate(fem, max_area=default_max_area(fem, resolution), points=pts, curves=polys)
        mesh = self.mesh
        self.L = cotmatrix(mesh.V, mesh.F)
        self.M = massmatrix(mesh.V, mesh.F)
        self.N = boundary_mass(mesh.V, mesh.loops)
        self.sides: list[Side] = []
        for k, (lp, P) in enumerate(zip(self.loops, fem)):
            seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
            self.sides += loop_sides(k, len(P), side_starts(lp.corners, seg))
        self.params: list[LocalParam] = local_parameterizations(mesh, self.L, self.sides)
        self.solver = BiharmonicSolver(mesh, self.L, self.M, self.N,
                                       fixed=mesh.inner if self.interior else None)
        self.boundary = self.solver.boundary
        self.offsets = np.cumsum([0] + [len(lp) for lp in mesh.loops])
        self.weights: list[SideWeights] = []

    # -- boundary data ---------------------------------------------------------------
    def side_positions(self, side: Side) -> np.ndarray:
        """(#k,) positions of a side's vertices in the solver's boundary ordering."""
        return self.offsets[side.loop] + side.idx

    def side_points(self, side: Side) -> np.ndarray:
        """(#k,2) domain points of a side's vertices, start corner to end corner."""
        return self.mesh.V[self.boundary[self.side_positions(side)]]

    def u0(self) -> np.ndarray:
        """(#B,3) the loops' positions at the boundary vertices."""
        return np.vstack([lp.u0 for lp in self.loops])

    def boundary_derivatives(self, ribbons: Sequence[SideRibbon], u0: np.ndarray) -> np.ndarray:
        """d0 (#B,3), the inward normal derivatives at the boundary vertices, from one
        ribbon per side (see :mod:`cq_biharmonic.core.boundary`): the sides' values
        averaged at corners, the harmonic extension's normal derivative of u0 (#B,3)
        where a ribbon is not G1.  Keeps the weights in ``self.weights``."""
        mesh = self.mesh
        g1_all = all(bool(np.all(r.g1)) for r in ribbons)
        d_harm = (None if g1_all else
                  normal_derivative(mesh.V, mesh.F, mesh.loops, harmonic(self.L, self.boundary, u0)))
        pos = [self.side_positions(sd) for sd in self.sides]
        w = corner_weights(pos, len(self.boundary))
        d0 = np.zeros((len(self.boundary), 3))
        self.weights = []
        for lpar, rib, gi, wi in zip(self.params, ribbons, pos, w):
            length = float(np.linalg.norm(np.diff(mesh.V[self.boundary[gi]], axis=0), axis=1).sum())
            d, a, b = side_derivative(rib, lpar, length)
            if d_harm is not None:
                d = np.where(rib.g1[:, None], d, d_harm[gi])
            d0[gi] += wi[:, None] * d
            self.weights.append(SideWeights(gi, wi, a, b))
        return d0

    def solve(self, u0: np.ndarray, d0: np.ndarray, ref: Reference | None = None) -> np.ndarray:
        """(#V,3) the biharmonic patch at the mesh vertices for boundary data u0, d0 (#B,3)
        (and the interior's points held).

        ref: a reference surface (:attr:`reference`); when it is exact (a quadric hole)
            the patch is R + D with D biharmonic, its data u0 - R and the graph's cross
            derivatives (:meth:`~cq_biharmonic.core.reference.Reference.lift`) less R's,
            so the quadric is reproduced (see :mod:`cq_biharmonic.core.reference`);
            otherwise it is ignored here."""
        if ref is None or not ref.exact:
            return self.solver.solve(u0, d0, self.uf)
        V, b = self.mesh.V, self.boundary
        R, Ru, Rv = ref.at(V)
        nin = self.inward_normals()
        dR = nin[:, :1] * Ru[b] + nin[:, 1:2] * Rv[b]
        Nb = np.vstack([lp.N[lp.vertices] for lp in self.loops])
        d = ref.lift(nin, Nb)
        uf = None if self.uf is None else self.uf - R[self.mesh.inner]
        return R + self.solver.solve(u0 - R[b], d - dR, uf)

    def inward_normals(self) -> np.ndarray:
        """(#B,2) unit inward normals of the domain at the boundary vertices (solver order):
        the loops' central-difference tangents turned to the left (the domain lies left of
        every loop)."""
        out = []
        for lp in self.mesh.loops:
            P = self.mesh.V[lp]
            t = np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0)
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            out.append(np.column_stack((-t[:, 1], t[:, 0])))
        return np.vstack(out)

    @cached_property
    def reference(self) -> Reference | None:
        """The hole's reference surface over a projected domain (the quadric best fitting
        the loops' samples and normals, :func:`cq_biharmonic.core.reference.reference`),
        or None: a developed domain, or no quadric that is one smooth sheet over it."""
        if self.domain.plane is None:
            return None
        V, F = self.mesh.V, self.mesh.F
        return reference(np.vstack([lp.X for lp in self.loops]), np.vstack([lp.N for lp in self.loops]),
                         np.vstack(self.domain.loops), np.vstack((V, V[F].mean(axis=1))), self.domain.plane)

    # -- fit ---------------------------------------------------------------------------
    def fold(self, U: np.ndarray, surf: Surface) -> tuple[float, int]:
        """(angle in degrees, vertex): the largest angle between the fitted surface's normals
        at the two ends of an edge of the domain's mesh, and a vertex of that edge.  Where
        the fit folds over inside the hole (a pleat the boundary rows do not see) its
        normal reverses between neighbouring vertices: 155 to 180 degrees on the folds
        seen, at most 91 elsewhere on the real-parts corpus (beside corners whose faces
        meet at 30 degrees).  The patch's own normals are not the reference: near a
        spike of the domain its triangles turn over where the fit is smooth.  U (#V,3)
        is the patch (only the vertex is taken from it)."""
        V, F = self.mesh.V, self.mesh.F
        n = surf.normals(V)
        E = np.vstack((F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]))
        c = (n[E[:, 0]] * n[E[:, 1]]).sum(1)
        i = int(np.argmin(c))
        return float(np.degrees(np.arccos(np.clip(c[i], -1.0, 1.0)))), int(E[i, 0])

    def fit(self, U: np.ndarray, rows: BoundaryRows, options: FitOptions,
            rotate: bool = False, ref: Reference | None = None) -> tuple[Surface, FitReport]:
        """The B-spline fit (bicubic unless ``options`` say otherwise) of the patch points
        U (#V,3) over the domain, with the boundary ``rows`` imposed
        (:func:`cq_biharmonic.core.fit.fit_surface`), the mesh's interior vertices as data
        and its triangles as the fairness quadrature.

        ref: a reference surface (:attr:`reference`): the fairness energy is then of the
            second derivatives of S - R (``FitData.quad_ref``), not of S's own; an exact
            one is fitted with EXACT_DEGREE on EXACT_CELLS spans and without the rows'
            breaks (the quadric's curvature does not change where the neighbours' does).

        rotate: fit in the coordinates (v, -u) when v is the domain's longer side, so the
            banded solve's bandwidth follows the shorter side (the same surface; the knot
            rules treat both directions alike), and turn the surface back."""
        V, F = self.mesh.V, self.mesh.F
        rot = rotate and bool(np.ptp(V[:, 1]) > np.ptp(V[:, 0]))

        def to_fit(uv: np.ndarray) -> np.ndarray:
            return np.column_stack((uv[:, 1], -uv[:, 0])) if rot else uv
        interior = np.setdiff1d(np.arange(len(V)), np.concatenate((self.boundary, self.mesh.inner)))
        rows = self._with_interior(rows)
        brk = None if rows.breaks_uv is None else to_fit(np.asarray(rows.breaks_uv, float).reshape(-1, 2))
        if ref is not None and ref.exact:
            brk = None
            options = replace(options, degree=EXACT_DEGREE, cells=EXACT_CELLS, turning=True, triharmonic=False)
        quad = V[F].mean(axis=1)
        qref, ref_at = None, None
        if ref is not None:
            def ref_at(uv: np.ndarray, ref: Reference = ref) -> np.ndarray:
                """The reference's second derivatives (3, #p, 3) at fit coordinates uv (#p,2)."""
                if not rot:
                    return ref.second(uv)
                # in (u', v') = (v, -u): S_u'u' = S_vv, S_u'v' = -S_uv, S_v'v' = S_uu
                q = ref.second(np.column_stack((-uv[:, 1], uv[:, 0])))
                return np.stack((q[2], -q[1], q[0]))
            qref = ref_at(to_fit(quad))
        data = FitData(to_fit(rows.uv), rows.X, rows.N, to_fit(V[interior]), U[interior],
                       to_fit(rows.chk_uv), rows.chk_X, rows.chk_N,
                       quad_uv=to_fit(quad), quad_w=triangle_areas(V, F), breaks_uv=brk,
                       bnd_W=rows.W, quad_ref=qref,
                       bnd_tau=None if rows.tau is None else to_fit(rows.tau), bnd_T=rows.T,
                       quad_tri=to_fit(V[F].reshape(-1, 2)).reshape(-1, 3, 2), quad_ref_at=ref_at)
        surf, rep = fit_surface(data, options)
        return unrotate(surf, rep) if rot else (surf, rep)

    def _with_interior(self, rows: BoundaryRows) -> BoundaryRows:
        """The boundary rows plus the interior's points and curves (positions, and the
        points' normals where given) and their check points."""
        if self.interior is None:
            return rows
        uv, X, N, cuv, cX = self.interior.rows()
        cN = np.full((len(cX), 3), np.nan)
        W = None if rows.W is None else np.concatenate((rows.W, np.full((len(uv), 3, 3), np.nan)))
        tau = None if rows.tau is None else np.vstack((rows.tau, np.full((len(uv), 2), np.nan)))
        T = None if rows.T is None else np.vstack((rows.T, np.full((len(uv), 3), np.nan)))
        return BoundaryRows(np.vstack((rows.uv, uv)), np.vstack((rows.X, X)), np.vstack((rows.N, N)),
                            np.vstack((rows.chk_uv, cuv)), np.vstack((rows.chk_X, cX)),
                            np.vstack((rows.chk_N, cN)), rows.breaks_uv, W, tau, T)

    def fit_best(self, U: np.ndarray, rows_for: Callable[[int], BoundaryRows], options: FitOptions,
                 cells: Sequence[int], rotate: bool = False,
                 ref: Reference | None = None) -> tuple[Surface, FitReport, int]:
        """:meth:`fit` from each number of starting knot spans in ``cells`` in turn until a
        fit meets both tolerances; the best fit is kept (near corners whose ribbons are not
        twist compatible the outcome depends on where the knots fall).

        rows_for(c) gives the boundary rows for c starting spans (enough rows per span).
        Returns (surface, report, the starting spans of the fit kept)."""
        best = None
        for c in cells:
            surf, rep = self.fit(U, rows_for(c), replace(options, cells=c), rotate, ref)
            score = max(rep.gap / options.gap_tol, rep.angle_deg / options.angle_tol_deg,
                        rep.curvature / CURVATURE_TOL)
            if best is None or score < best[0]:
                best = (score, surf, rep, c)
            if score <= 1.0:
                break
        if best is None:
            raise ValueError("fit_best: no starting knot spans given")
        return best[1], best[2], best[3]


def unrotate(surf: Surface, rep: FitReport) -> tuple[Surface, FitReport]:
    """S(u, v) = S'(v, -u) for a surface S' fitted in the coordinates (v, -u): the basis
    in -u reflected is a basis in u on the knots -t reversed, its poles in reverse order."""
    S = Surface(-surf.tv[::-1].copy(), surf.tu, surf.k,
                np.ascontiguousarray(surf.P[:, ::-1, :].transpose(1, 0, 2)))
    return S, FitReport(rep.gap, rep.angle_deg, (rep.cells[1], rep.cells[0]), rep.refinements, rep.curvature)
