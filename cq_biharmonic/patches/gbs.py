"""Curved-domain Generalized B-spline (GBS) patches on the biharmonic patch's domain.

The GBS patch of Vaitkus, Salvi and Varady (Multi-sided B-spline surfaces over
curved, multi-connected domains, CAGD 2021) pulls the tensor-product blending
functions of every ribbon back onto the common domain through the local
parameterisation (s_i, h_i) of its side, and normalises:

    S(x) = sum_i sum_{j,k} mu_ij(x) N_j(s_i(x)) B^d_k(h_i(x)) P^i_jk  /  sum of the same weights

with N_j the ribbon's B-spline basis in s, B^d_k the Bernstein polynomials of
degree d in h (k < layers), and mu_ij the corner correction: the control
columns of side i that it shares with the previous side (the first ``layers of
the previous side`` columns) get alpha = h_{i-1}^p / (h_{i-1}^p + h_i^p), those
shared with the next side beta = h_{i+1}^p / (h_{i+1}^p + h_i^p), p the number
of layers of side i; 1/2 where two h vanish.  Every weight is non-negative, so
the normalised blending functions are a convex partition of unity.  Along side
i every other ribbon's weight vanishes to second order (through (1 - h)^2 of
the Bernstein polynomials at h = 1, the clamped B-spline ends at s = 0, 1, and
the mu factors), so the patch interpolates ribbon i's boundary and cross
derivative there: G1.  That needs d >= layers + 1, so d is the ribbon's
h-degree or layers + 1, whichever is larger.

The local parameter s_i (linear in domain arc length along the side) is
mapped to the ribbon's own parameter by the monotone cubic through the
boundary samples, as the biharmonic patch's chain factor ds/dsigma does.

It runs on the domain, mesh and harmonic local parameterisations of a
:class:`cq_biharmonic.patches.patch.BiharmonicPatch` (the same ribbons, the same
``parameterization`` module), evaluated at the mesh vertices.
"""
from __future__ import annotations

import numpy as np
from scipy.special import comb

from ..core.fit import basis
from .patch import ANGLE_TOL_DEG, BiharmonicPatch

__all__ = ["GBSPatch"]

_EPS = 1e-10


#: Fairness over the domain of :meth:`GBSPatch.to_face`'s fit, relative to the biharmonic
#: patch's, and its starting knot spans along the domain's longer side (the second when
#: the first fit misses a bar, as on patch-1.mgbs's twist-incompatible corners).
FIT_FAIRNESS = 0.1
FIT_CELLS = (52, 80)


class GBSPatch:
    """A GBS patch on the domain of a biharmonic patch.

    Args:
        source: a :class:`BiharmonicPatch` (its domain, mesh and local parameterisations
            are reused), or whatever ``BiharmonicPatch`` accepts (loops of ribbons, a
            ribbon file), with ``kwargs`` passed on.

    Attributes:
        base: the BiharmonicPatch whose domain is used.
        vertices: #V by 3 patch points at the mesh vertices.
        triangles: #F by 3.
    """

    def __init__(self, source, **kwargs):
        self.base = source if isinstance(source, BiharmonicPatch) else BiharmonicPatch(source, **kwargs)
        self._W = self._weights()
        tot = self._W.sum(axis=1, keepdims=True)
        self._B = self._W / np.maximum(tot, 1e-300)
        self.vertices = self._B @ self.base.control_points()

    @property
    def mesh(self):
        return self.base.mesh

    @property
    def triangles(self) -> np.ndarray:
        return self.base.mesh.F

    def _weights(self) -> np.ndarray:
        bp = self.base
        nV = len(bp.mesh.V)
        W = np.zeros((nV, bp.n_controls))
        sides = bp._sides
        # sides of each loop in traversal order (as built)
        per_loop: dict[int, list[int]] = {}
        for t, sd in enumerate(sides):
            per_loop.setdefault(sd.loop, []).append(t)
        H = [np.clip(lp.h, 0.0, 1.0) for lp in bp.params]
        for ts in per_loop.values():
            m = len(ts)
            for a, t in enumerate(ts):
                sd, lp = sides[t], bp.params[t]
                r = bp.loops[sd.loop][sd.rib]
                prev_sd, next_sd = sides[ts[a - 1]], sides[ts[(a + 1) % m]]
                rows_prev = bp.loops[prev_sd.loop][prev_sd.rib].poles.shape[1]
                rows_next = bp.loops[next_sd.loop][next_sd.rib].poles.shape[1]
                nu, nv = r.poles.shape[:2]
                s_rib = self._ribbon_parameter(sd, lp.s)
                Ns = basis(r._uv(s_rib), r.s_knots, r.s_degree).toarray()       # (#V, nu)
                h, hm, hp = H[t], H[ts[a - 1]], H[ts[(a + 1) % m]]
                d = max(r.h_degree, nv + 1)
                kk = np.arange(nv)
                Bh = comb(d, kk)[None, :] * h[:, None] ** kk * (1.0 - h[:, None]) ** (d - kk)   # (#V, nv)
                p = nv
                with np.errstate(invalid="ignore", divide="ignore"):
                    alpha = hm ** p / (hm ** p + h ** p)
                    beta = hp ** p / (hp ** p + h ** p)
                both = ((hm < _EPS) & (h < _EPS)) | ((h < _EPS) & (hp < _EPS))
                for i in range(nu):
                    ci = nu - 1 - i if sd.reversed else i        # column in traversal order
                    mu = np.ones(nV)
                    if ci < rows_prev:
                        mu = alpha
                    if ci >= nu - rows_next:
                        mu = beta
                    mu = np.where(both, 0.5, np.nan_to_num(mu, nan=0.5))
                    cols = sd.cols[i * nv + kk]
                    W[:, cols] += (mu * Ns[:, i])[:, None] * Bh
        return W

    def _ribbon_parameter(self, sd, sigma: np.ndarray) -> np.ndarray:
        """The ribbon's own parameter at local parameter values ``sigma`` of its side.

        The local s_i runs linearly in domain arc length along side i, the ribbon's s is
        uniform in 3D arc length at the samples; the monotone cubic through the samples
        (sigma_k, s_k) maps one to the other (reversed sides included), so the patch
        interpolates R(s_k, 0) at the boundary vertices."""
        from scipy.interpolate import PchipInterpolator
        bp = self.base
        Vd = bp.mesh.V[bp.boundary[sd.pos]]
        step = np.linalg.norm(np.diff(Vd, axis=0), axis=1)
        sig = np.concatenate(([0.0], np.cumsum(step))) / step.sum()
        return np.clip(PchipInterpolator(sig, sd.s)(np.clip(sigma, 0.0, 1.0)), 0.0, 1.0)

    def blending_functions(self) -> np.ndarray:
        """#V by #controls normalised GBS blending functions (non-negative, rows sum to 1),
        in the control numbering of the base patch; patch = blending @ control points."""
        return self._B

    def evaluate(self, control_points: np.ndarray | None = None) -> np.ndarray:
        """Patch points (#V, 3) for other control points (the blending functions do not
        depend on them, only on the domain)."""
        if control_points is None:
            return self.vertices
        return self._B @ np.asarray(control_points, float).reshape(self.base.n_controls, 3)

    def continuity(self, vertices: np.ndarray | None = None, control_points=None):
        """G0/G1 against the ribbons, measured as for the biharmonic patch."""
        return self.base.continuity(self.vertices if vertices is None else vertices, control_points)

    def to_face(self, tolerance: float | None = None, angle_tolerance: float = ANGLE_TOL_DEG):
        """The GBS patch as a trimmed B-spline face, fitted as the biharmonic patch's
        :meth:`~cq_biharmonic.patches.patch.BiharmonicPatch.to_face` is (the same domain,
        pcurves, edges and bars, the ribbons' boundaries and tangent planes imposed), to
        this patch's points, with the fairness energy over the domain at FIT_FAIRNESS of
        the biharmonic fit's and FIT_CELLS starting knot spans (the GBS points are exact
        evaluations, not a FEM solution with its noise, and the GBS patch bends more
        sharply around inner loops: with the biharmonic fit's settings the face of
        threeloops.mlp lies 2% of the model size from the GBS points, closer to the
        biharmonic patch than to its own; with these, 0.02% (median)).  Returns (face, report)
        as that method does."""
        return self.base.to_face(tolerance, angle_tolerance, vertices=self.vertices, fairness=FIT_FAIRNESS,
                                 cells=FIT_CELLS)
