"""The mixed biharmonic system of the paper, factorised once, solved often.

Continuous problem: minimise int_Omega (Delta u)^2 subject to u = u0 and
du/dn = d0 on the boundary, n the INWARD normal.

Discretisation (P1, mixed).  Green's formula with the inward normal reads
int_Omega (Delta u) phi_i = -int_Omega grad u . grad phi_i - int_dOmega phi_i du/dn,
so the auxiliary v = Delta u satisfies, at every vertex,

    M v = -L u - N d0.

Splitting u = (u_I, u0) into interior and boundary vertices, the energy
v^T M v is minimised over u_I by

    L_{I,:} M^{-1} L_{:,I} u_I = L_{I,:} M^{-1} b,    b = -L_{:,B} u0 - N_{:,B} d0,

the reduced (Schur complement) form of the paper's saddle-point system with
its right-hand side b.  Interior vertices whose values are given (points and
curves the patch must pass through) join u0 on the right-hand side:
b = -L_{:,B} u0 - N_{:,B} d0 - L_{:,F} uF, and the unknowns are the other interior
vertices.  With M lumped, K = L_{I,:} M^{-1} L_{:,I} is sparse and
symmetric positive definite; it depends on the mesh only, so one
factorisation serves every coordinate and every set of boundary data:
u = H0 u0 + H1 d0.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import FillError
from .mesh import Mesh
from .operators import boundary_mass, cotmatrix, massmatrix


class BiharmonicSolver:
    """Biharmonic interpolation of boundary values and inward normal derivatives.

    Boundary vertices B are np.concatenate(mesh.loops) in that order; the
    interior I is every other vertex.  Values returned cover all vertices in
    mesh order.

    Args:
        mesh: the domain mesh.
        L: #V by #V cotangent Laplacian (``operators.cotmatrix``).
        M: #V by #V lumped (diagonal) mass matrix (``operators.massmatrix``).
        N: #V by #V boundary mass matrix (``operators.boundary_mass``).
        fixed: (#F,) indices of interior mesh vertices whose values are given at every
            solve (``uf``), e.g. points the patch must pass through; none by default.

    Raises:
        FillError: a vertex has no mass (a mesh vertex used by no triangle).
    """

    def __init__(self, mesh: Mesh, L: sp.spmatrix, M: sp.spmatrix, N: sp.spmatrix,
                 fixed: np.ndarray | None = None) -> None:
        n = mesh.V.shape[0]
        self.mesh = mesh
        self.boundary = np.concatenate([np.asarray(loop, dtype=np.intp) for loop in mesh.loops])
        self.fixed = np.zeros(0, np.intp) if fixed is None else np.asarray(fixed, dtype=np.intp).ravel()
        interior = np.ones(n, dtype=bool)
        interior[self.boundary] = False
        if np.any(~interior[self.fixed]) or len(np.unique(self.fixed)) != len(self.fixed):
            raise FillError("fixed vertices must be distinct interior vertices of the mesh")
        interior[self.fixed] = False
        self.interior = np.flatnonzero(interior)
        m = np.asarray(M.diagonal(), dtype=float)
        if np.any(m <= 0):
            raise FillError(f"mesh vertex {int(np.argmin(m))} has no area: remove unused vertices")
        L = sp.csr_matrix(L)
        B, I = self.boundary, self.interior
        LI_Minv = L[I] @ sp.diags(1.0 / m)  # L_{I,:} M^{-1}, #I by #V
        self._A0 = (LI_Minv @ L[:, B]).tocsr()  # #I by #B, acts on u0
        self._A1 = (LI_Minv @ sp.csr_matrix(N)[:, B]).tocsr()  # #I by #B, acts on d0
        self._Af = (LI_Minv @ L[:, self.fixed]).tocsr()  # #I by #F, acts on uf
        # Row of each mesh vertex in [u0; u_I; uf], the order the solve produces: the
        # interpolant is one gather.
        self._pos = np.empty(n, dtype=np.intp)
        self._pos[np.concatenate([B, self.interior, self.fixed])] = np.arange(n)
        self._lu = None
        if I.size:
            K = (LI_Minv @ L[:, I]).tocsc()
            self._lu = spla.splu(
                K,
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )

    @classmethod
    def from_mesh(cls, mesh: Mesh) -> BiharmonicSolver:
        """Solver with L, M, N computed from the mesh."""
        return cls(
            mesh,
            cotmatrix(mesh.V, mesh.F),
            massmatrix(mesh.V, mesh.F),
            boundary_mass(mesh.V, mesh.loops),
        )

    def _check(self, name: str, a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        if a.ndim not in (1, 2) or a.shape[0] != self.boundary.size:
            raise FillError(
                f"{name} must be (#B,) or (#B, d) with #B = {self.boundary.size}, "
                f"got shape {a.shape}"
            )
        return a

    def solve(self, u0: np.ndarray, d0: np.ndarray, uf: np.ndarray | None = None) -> np.ndarray:
        """Biharmonic interpolant of boundary values and derivatives.

        At a corner, the value of d0 consistent with the lumped N is the
        length-weighted mean of the two segments' one-sided inward normal
        derivatives (what int_dOmega phi_i du/dn / N_ii gives).

        Args:
            u0: (#B,) or #B by d boundary values, rows in the order of B.
            d0: same shape, inward normal derivatives at the same vertices.
            uf: (#F,) or #F by d values at the fixed interior vertices (required when
                the solver has fixed vertices).

        Returns:
            (#V,) or #V by d values at all vertices, with u[B] = u0 and u[fixed] = uf exactly.
        """
        u0, d0 = self._check("u0", u0), self._check("d0", d0)
        if u0.shape != d0.shape:
            raise FillError(f"u0 and d0 must have the same shape, got {u0.shape} and {d0.shape}")
        uf = self._check_fixed(uf, u0)
        if self._lu is None:   # no free interior: every vertex is given
            return np.concatenate([u0, uf]).take(self._pos, axis=0)
        # b_I = -(A0 u0 + A1 d0 + Af uf), negated on the inputs (bit for bit the same)
        b = self._A0 @ -u0
        b += self._A1 @ -d0
        if len(self.fixed):
            b += self._Af @ -uf
        x = self._lu.solve(b)
        return np.concatenate([u0, x, uf]).take(self._pos, axis=0)

    def _check_fixed(self, uf: np.ndarray | None, u0: np.ndarray) -> np.ndarray:
        if uf is None:
            if len(self.fixed):
                raise FillError(f"the solver has {len(self.fixed)} fixed interior vertices: give their values uf")
            return np.zeros((0,) + u0.shape[1:])
        uf = np.asarray(uf, dtype=float)
        if uf.shape != (len(self.fixed),) + u0.shape[1:]:
            raise FillError(f"uf must have shape {(len(self.fixed),) + u0.shape[1:]}, got {uf.shape}")
        return uf

    def apply_H0(self, u0: np.ndarray) -> np.ndarray:
        """H0 @ u0: the interpolant of boundary values u0 with zero normal derivatives."""
        u0 = self._check("u0", u0)
        return self.solve(u0, np.zeros_like(u0), self._zero_fixed(u0))

    def apply_H1(self, d0: np.ndarray) -> np.ndarray:
        """H1 @ d0: the interpolant of normal derivatives d0 with zero boundary values."""
        d0 = self._check("d0", d0)
        return self.solve(np.zeros_like(d0), d0, self._zero_fixed(d0))

    def _zero_fixed(self, a: np.ndarray) -> np.ndarray | None:
        return np.zeros((len(self.fixed),) + a.shape[1:]) if len(self.fixed) else None

    def blending(self, cols: Literal["H0", "H1"], boundary_indices: np.ndarray) -> np.ndarray:
        """Columns of H0 or H1: the generalised cubic Hermite blending functions.

        Column j is the interpolant of a Kronecker delta at boundary vertex
        B[boundary_indices[j]] (as a value for H0, as a normal derivative for
        H1), everything else zero.

        Args:
            cols: "H0" or "H1".
            boundary_indices: (#cols,) positions into B.

        Returns:
            #V by #cols blending functions at all vertices.
        """
        idx = np.asarray(boundary_indices, dtype=np.intp).ravel()
        E = np.zeros((self.boundary.size, idx.size))
        E[idx, np.arange(idx.size)] = 1.0
        if cols == "H0":
            return self.apply_H0(E)
        if cols == "H1":
            return self.apply_H1(E)
        raise FillError(f'blending: cols must be "H0" or "H1", got {cols!r}')
