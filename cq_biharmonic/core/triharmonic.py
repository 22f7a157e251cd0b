"""The mixed triharmonic system: curvature (G2) continuity across chosen boundary vertices.

Continuous problem (the paper's conclusions; Jacobson et al. 2010 for k-harmonic
mixed elements): minimise int_Omega |grad Delta u|^2 subject to u = u0 and
du/dn = d0 on the boundary (n the INWARD normal, as in :mod:`.biharmonic`), and
at chosen boundary points a linear condition on the Laplacian there,

    a_j . (Delta u)(p_j) = g_j.

Elsewhere on the boundary Delta u is free (its natural condition,
d(Delta u)/dn = 0).  The minimiser is triharmonic, Delta^3 u = 0.

Why this gives G2.  For a patch u: Omega -> R^3 meeting a neighbour with unit
normal N along a boundary curve, with (tau, n) the domain's unit tangent and
inward normal there,

    Delta u = u_tau,tau + u_nn - kappa_b u_n         (kappa_b the domain boundary's curvature),

so with G1 (N . u_n = 0, N . u_tau = 0):

    N . Delta u = N . u_tau,tau + N . u_nn = II(u_tau, u_tau) + II(u_n, u_n) on the patch.

The first term is the boundary curve's normal curvature, the same on both sides;
the second is the patch's normal curvature across the edge.  Setting
N . Delta u = II_nb(u_tau, u_tau) + II_nb(d0, d0), with II_nb the neighbour's second
fundamental form, therefore matches the normal curvature in the cross direction d0;
with the tangent plane shared, II(tau, .) already agrees (dN/dtau is the same on both
sides), so the whole second fundamental form agrees: curvature continuity.  The
tangential part of Delta u is a choice of parameterisation and is left free.
The condition is a_j = N_j, g_j = trace of II_nb in the domain metric,
tr(J^T W J) with J = [u_tau, d0] (:func:`laplacian_targets`).

Discretisation (P1, mixed, lumped M; L the stiffness matrix).  As in
:mod:`.biharmonic`, the auxiliary v = Delta u at every vertex is

    v = M^{-1} (-L u - N d0) = A u_I + b,    A = -M^{-1} L_{:,I},  b = -M^{-1}(L_{:,B} u0 + N_{:,B} d0),

and the energy is v^T L v (int |grad v|^2 of the P1 interpolant of v).  Minimising it
over the interior values u_I:

    K u_I = f,    K = A^T L A,   f = -A^T L b,

K symmetric positive definite (A u_I constant forces u_I = 0) with a three-ring
stencil, one sparse factorisation for every coordinate.  The conditions
a_j . v_j = g_j (v_j = rows of A at the chosen boundary vertices, C = A_{P,:}) are
added with Lagrange multipliers lambda:

    u_I = K^{-1}(f - C^T (lambda a)),    [(a a^T) o S] lambda = sum_c a_c o (C K^{-1} f_c) - (g - a . b_P),

with S = C K^{-1} C^T (#P by #P, dense, from #P solves with the factorised K, once
per set of chosen vertices) and o the elementwise product.  A scalar problem
(d = 1, a_j = 1) is the triharmonic Dirichlet problem with u, du/dn and Delta u
given at the chosen vertices, which the tests check against analytic
triharmonic functions.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import FillError
from .mesh import Mesh


class TriharmonicSolver:
    """Triharmonic interpolation of boundary values and inward normal derivatives, with
    conditions on the Laplacian at chosen boundary vertices (see the module docstring).

    Boundary vertices B are np.concatenate(mesh.loops) in that order (as in
    :class:`~cq_biharmonic.core.biharmonic.BiharmonicSolver`); values returned cover
    all vertices in mesh order.

    Args:
        mesh: the domain mesh.
        L, M, N: #V by #V stiffness (``operators.cotmatrix``), lumped mass and boundary
            mass matrices, as for the biharmonic solver.
        chosen: (#P,) positions into B of the vertices with a condition on the Laplacian
            (none: the triharmonic problem with Delta u free on the whole boundary).

    Raises:
        FillError: a vertex has no mass, or the chosen positions are not distinct
            positions into B.
    """

    def __init__(self, mesh: Mesh, L: sp.spmatrix, M: sp.spmatrix, N: sp.spmatrix,
                 chosen: np.ndarray | None = None) -> None:
        n = mesh.V.shape[0]
        self.mesh = mesh
        self.boundary = np.concatenate([np.asarray(loop, dtype=np.intp) for loop in mesh.loops])
        nb = self.boundary.size
        self.chosen = np.zeros(0, np.intp) if chosen is None else np.asarray(chosen, dtype=np.intp).ravel()
        if np.any((self.chosen < 0) | (self.chosen >= nb)) or len(np.unique(self.chosen)) != len(self.chosen):
            raise FillError(f"chosen vertices must be distinct positions into the {nb} boundary vertices")
        interior = np.ones(n, dtype=bool)
        interior[self.boundary] = False
        self.interior = np.flatnonzero(interior)
        m = np.asarray(M.diagonal(), dtype=float)
        if np.any(m <= 0):
            raise FillError(f"mesh vertex {int(np.argmin(m))} has no area: remove unused vertices")
        L = sp.csr_matrix(L)
        B, I = self.boundary, self.interior
        Minv = sp.diags(1.0 / m)
        self._L = L
        self._m = m
        self._A = (-(Minv @ L[:, I])).tocsr()                           # #V by #I
        self._b0 = (-(Minv @ L[:, B])).tocsr()                          # b = b0 u0 + b1 d0
        self._b1 = (-(Minv @ sp.csr_matrix(N)[:, B])).tocsr()
        self._pos = np.empty(n, dtype=np.intp)
        self._pos[np.concatenate([B, I])] = np.arange(n)
        self._lu = None
        self._W = np.zeros((I.size, 0))
        self._S = np.zeros((0, 0))
        if I.size:
            AtL = (self._A.T @ L).tocsr()
            self._AtL = AtL
            K = (AtL @ self._A).tocsc()
            self._lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options={"SymmetricMode": True})
            if self.chosen.size:
                C = self._A[B[self.chosen]]                              # #P by #I
                self._C = C
                self._W = self._lu.solve(np.asarray(C.T.todense()))      # K^{-1} C^T, #I by #P
                self._S = np.asarray(C @ self._W)                        # C K^{-1} C^T

    def laplacian(self, u: np.ndarray, d0: np.ndarray) -> np.ndarray:
        """(#V,) or #V by d: the discrete Laplacian v = M^{-1}(-L u - N d0) of vertex values
        u (#V,) or #V by d (mesh order) with inward normal derivatives d0 (#B rows)."""
        u = np.asarray(u, float)
        m = self._m if u.ndim == 1 else self._m[:, None]
        return -(self._L @ u) / m + self._b1 @ np.asarray(d0, float)

    def solve(self, u0: np.ndarray, d0: np.ndarray, a: np.ndarray | None = None,
              g: np.ndarray | None = None) -> np.ndarray:
        """The triharmonic interpolant.

        Args:
            u0: (#B,) or #B by d boundary values, rows in the order of B.
            d0: same shape, inward normal derivatives at the same vertices.
            a: (#P, d) coefficients of the conditions a_j . (Delta u)_j = g_j at the
                chosen vertices (d = 1 or None for a scalar problem: a_j = 1).
            g: (#P,) their right-hand sides; None (with a None) when the solver has no
                chosen vertices.

        Returns:
            (#V,) or #V by d values at all vertices, u[B] = u0 exactly.
        """
        u0 = np.asarray(u0, float)
        d0 = np.asarray(d0, float)
        if u0.shape != d0.shape or u0.shape[0] != self.boundary.size:
            raise FillError(f"u0 and d0 must both be (#B,) or (#B, d) with #B = {self.boundary.size}, "
                            f"got {u0.shape} and {d0.shape}")
        scalar = u0.ndim == 1
        U0, D0 = (u0[:, None], d0[:, None]) if scalar else (u0, d0)
        dim = U0.shape[1]
        P = self.chosen.size
        if P and g is None:
            raise FillError(f"the solver has {P} chosen vertices: give the conditions' right-hand sides g")
        if self._lu is None:
            out = U0
        else:
            b = self._b0 @ U0 + self._b1 @ D0                        # #V by d
            f = -(self._AtL @ b)                                       # #I by d
            x = self._lu.solve(f)
            if P:
                aa = np.ones((P, dim)) if a is None else np.asarray(a, float).reshape(P, dim)
                gg = np.asarray(g, float).reshape(P)
                bP = b[self.boundary[self.chosen]]                     # #P by d
                Cx = self._C @ x                                       # C K^{-1} f
                rhs = (aa * Cx).sum(1) - (gg - (aa * bP).sum(1))
                SN = (aa @ aa.T) * self._S
                lam = np.linalg.solve(SN, rhs)
                x = x - self._W @ (lam[:, None] * aa)
            out = np.vstack([U0, x])
        res = out.take(self._pos, axis=0)
        return res[:, 0] if scalar else res
