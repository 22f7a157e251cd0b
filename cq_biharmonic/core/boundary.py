"""The boundary of a patch: what a front end hands the core, and the boundary data
u0, d0 of the biharmonic solve built from it.

Two front ends describe a boundary: the OCCT faces around a hole
(:mod:`cq_biharmonic.occt.hole`) and B-spline ribbons
(:mod:`cq_biharmonic.patches.patch`).  Each gives, per loop, a
:class:`BoundaryLoop`: samples for the planar domain, which of them are mesh
vertices, the positions u0 there and where the patch's corners are.  Once the
core has the domain, the mesh and the sides (:class:`~cq_biharmonic.core.patch.Patch`),
the front end gives per side its first-order ribbon (:class:`SideRibbon`): the
boundary's derivative along the side and the cross-boundary derivative, and the
core turns them into the paper's

    d0 = dR_i/dn = (ds_i/dn) dR_i/ds + (dh_i/dn) dR_i/dh            (the inward normal n)

with s_i, h_i the side's local parameterisation (:mod:`cq_biharmonic.core.parameterization`):
s_i runs from 0 to 1 along side i linearly in domain arc length sigma, so
dR_i/ds = L_i dC/dsigma with L_i the side's length in the domain.  Where two sides
meet (a corner) d0 is the mean of both sides' values; that is the only place the
sides' data are combined, and the weights are kept (:class:`SideWeights`) so a
front end can build the same map from its own control points.

The cross derivative dR_i/dh is either the front end's own (a B-spline ribbon's
h-derivative) or a direction T scaled so that the patch is isometric to its domain
at the boundary: dR_i/dh = tension |dC/dsigma| / (dh_i/dn) T, so that
(dh_i/dn) dR_i/dh = tension |dC/dsigma| T (hole fills; T the face's cross direction
with T . T_perp = 1).  Where the patch only meets the boundary (G0) d0 is the
normal derivative of the harmonic extension of u0 instead (the natural choice: no
tangent plane is imposed, and the harmonic one is the smoothest there is).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import FillError
from .parameterization import LocalParam, Side


@dataclass
class BoundaryLoop:
    """One boundary loop, in traversal order (the patch on the left of it about the
    normals), closed (sample 0 is not repeated at the end).

    Attributes:
        X: (#n,3) samples the planar domain is built from (model units).
        N: (#n,3) unit normals of the neighbouring surface where the patch must meet
            its tangent plane, NaN rows elsewhere (the domain only looks at these).
        vertices: (#nb,) increasing indices into X of the samples that are boundary
            vertices of the mesh.
        u0: (#nb,3) the patch's positions at those vertices (Dirichlet data).
        corners: positions into ``vertices`` where the patch has corners (where sides
            start); the core adds virtual corners until the loop has 3 sides.
    """
    X: np.ndarray
    N: np.ndarray
    vertices: np.ndarray
    u0: np.ndarray
    corners: Sequence[int] = field(default_factory=list)


@dataclass
class SideRibbon:
    """The first-order ribbon of one side at its mesh vertices (#k = len(side.idx)).

    Attributes:
        dC: (#k,3) derivative of the boundary curve by domain arc length sigma, in the
            traversal direction (model units per domain unit).
        T: (#k,3) the cross-boundary derivative into the patch: the ribbon's own
            dR/dh when ``tension`` is None, else a direction scaled as the module
            docstring says.
        g1: (#k,) where the patch must meet the ribbon's tangent plane; elsewhere d0
            is the harmonic extension's normal derivative.
        tension: None for a ribbon's own cross derivative; the scale of an isometric
            one otherwise.
    """
    dC: np.ndarray
    T: np.ndarray
    g1: np.ndarray
    tension: float | None = None


@dataclass
class SideWeights:
    """How one side enters d0 at its vertices: d0[gi] += w * (a dC + b dR/dh).

    Attributes:
        gi: (#k,) positions of the side's vertices in the solver's boundary ordering.
        w: (#k,) corner averaging weights (1 inside a side, 1/2 at a corner shared by two).
        a: (#k,) (ds_i/dn) L_i, the factor on dC/dsigma.
        b: (#k,) dh_i/dn, the factor on dR/dh.
    """
    gi: np.ndarray
    w: np.ndarray
    a: np.ndarray
    b: np.ndarray


def side_starts(corners: Sequence[int], seglen: np.ndarray) -> list[int]:
    """Positions that start the sides of one loop of #nb vertices: its corners, plus
    virtual corners (splitting the longest side in half) until there are at least 3.

    seglen: (#nb,) domain length of the segment from each vertex to the next."""
    starts = sorted(set(corners))
    cum = np.concatenate(([0.0], np.cumsum(seglen)))
    total = cum[-1]
    if not starts:
        starts = [0]
    while len(starts) < 3:
        best, cut = -1.0, None
        for j, a in enumerate(starts):
            b = starts[(j + 1) % len(starts)]
            la = (cum[b] - cum[a]) % total if len(starts) > 1 else total
            if la > best:
                target = (cum[a] + 0.5 * la) % total
                pos = int(np.argmin(np.abs((cum[:-1] - target + 0.5 * total) % total - 0.5 * total)))
                if pos not in starts:
                    best, cut = la, pos
        if cut is None:
            raise FillError("a loop of the hole is too short to split into sides; raise the resolution")
        starts = sorted(starts + [cut])
    return starts


def loop_sides(loop: int, nb: int, starts: Sequence[int]) -> list[Side]:
    """The sides of one loop of #nb mesh vertices starting at ``starts`` (sorted), each
    from its start corner to the next one, both included (wrapping around the loop)."""
    out = []
    for j, a in enumerate(starts):
        b = starts[(j + 1) % len(starts)]
        cnt = (b - a) % nb or nb
        out.append(Side(loop, (a + np.arange(cnt + 1)) % nb))
    return out


def corner_weights(side_positions: Sequence[np.ndarray], n_boundary: int) -> list[np.ndarray]:
    """Per side, (#k,) weights 1 / (number of sides through the vertex): corners shared
    by two sides get 1/2 from each, so the weighted sum is their mean."""
    hits = np.zeros(n_boundary)
    for gi in side_positions:
        hits[gi] += 1
    if not np.all(hits > 0):
        raise FillError("internal: the sides do not cover the boundary")
    return [1.0 / hits[gi] for gi in side_positions]


def side_derivative(rib: SideRibbon, lpar: LocalParam, length: float) -> tuple[np.ndarray, np.ndarray,
                                                                                    np.ndarray]:
    """(d, a, b) for one side: d (#k,3) = a dC + b dR/dh with a = (ds/dn) L, b = dh/dn,
    dR/dh the side's cross derivative (scaled isometrically when the ribbon says so)."""
    a = lpar.ds_dn * length
    b = lpar.dh_dn
    if rib.tension is None:
        Rh = rib.T
    else:
        dh = np.where(np.abs(b) > 1e-12, b, 1e-12)
        Rh = (rib.tension * np.linalg.norm(rib.dC, axis=1) / dh)[:, None] * rib.T
    Rs = rib.dC * length
    return lpar.ds_dn[:, None] * Rs + b[:, None] * Rh, a, b


@dataclass
class Interior:
    """Points and curves inside the domain that the patch must pass through (interior
    Dirichlet data of the solve, position rows of the fit).

    Attributes:
        points_uv: (#p,2) domain positions of the points; points_X (#p,3) the points
            (model units); points_N (#p,3) unit normals the patch must have there, NaN
            rows where none is asked.
        curves: per curve, (uv (#k,2), X (#k,3)), its samples in order, #k = step m + 1:
            every ``step``-th sample becomes a mesh vertex held at X, the even ones are
            the fit's rows and the odd ones its check points between them.
        step: an even number; 2 * fit density as on the boundary.
    """
    points_uv: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    points_X: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    points_N: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    curves: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    step: int = 2

    def held(self) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
        """(points (#p,2), curve polylines (#k//2+1, 2 each), values (#p + sum, 3)): what
        the mesh takes as interior vertices and segments, and the values held there (in
        the order of ``Mesh.inner``)."""
        polys = [uv[::self.step] for uv, _ in self.curves]
        values = np.vstack([self.points_X.reshape(-1, 3)] + [X[::self.step] for _, X in self.curves])
        return self.points_uv.reshape(-1, 2), polys, values

    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(uv, X, N, check uv, check X): the fit rows (points with their normals, the
        curves' even samples without) and the check points (the points and the curves'
        odd samples)."""
        nan = [np.full((len(X[::2]), 3), np.nan) for _, X in self.curves]
        uv = np.vstack([self.points_uv.reshape(-1, 2)] + [c[0][::2] for c in self.curves])
        X = np.vstack([self.points_X.reshape(-1, 3)] + [c[1][::2] for c in self.curves])
        N = np.vstack([self.points_N.reshape(-1, 3)] + nan)
        cuv = np.vstack([self.points_uv.reshape(-1, 2)] + [c[0][1::2] for c in self.curves])
        cX = np.vstack([self.points_X.reshape(-1, 3)] + [c[1][1::2] for c in self.curves])
        return uv, X, N, cuv, cX

    def __len__(self) -> int:
        return len(self.points_X) + len(self.curves)
