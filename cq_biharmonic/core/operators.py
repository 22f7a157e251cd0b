"""Discrete operators of the mixed biharmonic system, for P1 elements.

With phi_i the piecewise-linear hat function of vertex i:

    L_ij = int_Omega grad phi_i . grad phi_j       (cotangent Laplacian)
    M_ij = int_Omega phi_i phi_j                   (lumped: mixed Voronoi areas)
    N_ij = int_dOmega phi_i phi_j                  (lumped: half the adjacent lengths)

L is positive semi-definite (positive diagonal, rows summing to zero), so a
discrete Laplacian of f is  -M^{-1} L f  at interior vertices.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp


def _corner_cotangents(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """#F by 3 cotangents of the triangle angles, column c at corner F[:, c]."""
    C = np.empty(F.shape, dtype=float)
    for c in range(3):
        o = V[F[:, c]]
        a = V[F[:, (c + 1) % 3]] - o
        b = V[F[:, (c + 2) % 3]] - o
        C[:, c] = np.einsum("ij,ij->i", a, b) / np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return C


def triangle_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F,) unsigned triangle areas.

    Args:
        V: #V by 2 vertex positions.
        F: #F by 3 triangle vertex indices.
    """
    a = V[F[:, 1]] - V[F[:, 0]]
    b = V[F[:, 2]] - V[F[:, 0]]
    return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def cotmatrix(V: np.ndarray, F: np.ndarray) -> sp.csr_matrix:
    """P1 stiffness matrix L_ij = int grad phi_i . grad phi_j.

    Off-diagonal L_ij = -(cot alpha_ij + cot beta_ij) / 2 over the angles
    opposite edge ij; the diagonal makes every row sum to zero.

    Args:
        V: #V by 2 vertex positions.
        F: #F by 3 triangle vertex indices.

    Returns:
        #V by #V symmetric sparse matrix with positive diagonal.
    """
    n = V.shape[0]
    C = _corner_cotangents(V, F)
    rows, cols, vals = [], [], []
    for c in range(3):
        i, j = F[:, (c + 1) % 3], F[:, (c + 2) % 3]
        w = -0.5 * C[:, c]
        rows += [i, j, i, j]
        cols += [j, i, i, j]
        vals += [w, w, -w, -w]
    L = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    return L.tocsr()


def massmatrix(V: np.ndarray, F: np.ndarray) -> sp.csr_matrix:
    """Lumped mass matrix of mixed Voronoi areas (Meyer et al. 2003).

    In a non-obtuse triangle each corner gets its Voronoi area,
    (|e_ij|^2 cot k + |e_ik|^2 cot j) / 8; in an obtuse triangle the obtuse
    corner gets half the area and the two others a quarter each.  The
    diagonal sums to the area of the mesh.

    Args:
        V: #V by 2 vertex positions.
        F: #F by 3 triangle vertex indices.

    Returns:
        #V by #V diagonal sparse matrix.
    """
    n = V.shape[0]
    C = _corner_cotangents(V, F)
    A = triangle_areas(V, F)
    # Squared length of the edge opposite each corner.
    E2 = np.column_stack(
        [np.sum((V[F[:, (c + 2) % 3]] - V[F[:, (c + 1) % 3]]) ** 2, axis=1) for c in range(3)]
    )
    voronoi = np.column_stack(
        [
            (E2[:, (c + 2) % 3] * C[:, (c + 2) % 3] + E2[:, (c + 1) % 3] * C[:, (c + 1) % 3]) / 8.0
            for c in range(3)
        ]
    )
    obtuse = C < 0  # cot < 0  <=>  angle > 90 degrees
    any_obtuse = np.asarray(obtuse.any(axis=1), dtype=bool)
    share = np.where(obtuse, 0.5, 0.25) * A[:, None]
    W = np.where(any_obtuse[:, None], share, voronoi)
    m = np.bincount(F.ravel(), weights=W.ravel(), minlength=n)
    return sp.diags(m).tocsr()


def _loop_segments(V: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """#Bk by 2 vectors of the segments leaving each loop vertex."""
    return V[np.roll(loop, -1)] - V[loop]


def boundary_mass(V: np.ndarray, loops: Sequence[np.ndarray]) -> sp.csr_matrix:
    """Lumped boundary mass N_ii = int_dOmega phi_i, the half-lengths at vertex i.

    Args:
        V: #V by 2 vertex positions.
        loops: vertex indices of each boundary loop, in loop order.

    Returns:
        #V by #V diagonal sparse matrix, zero at interior vertices; its
        diagonal sums to the length of the boundary.
    """
    n = np.zeros(V.shape[0])
    for loop in loops:
        loop = np.asarray(loop)
        length = np.linalg.norm(_loop_segments(V, loop), axis=1)
        np.add.at(n, loop, 0.5 * (length + np.roll(length, 1)))
    return sp.diags(n).tocsr()


def inward_normals(V: np.ndarray, loops: Sequence[np.ndarray]) -> np.ndarray:
    """Unit inward normals at the boundary vertices.

    The normal at a vertex is the normalised mean of the unit left normals of
    its two segments; the left normal points into the domain because the
    outer loop runs counter-clockwise and the inner loops clockwise.

    Args:
        V: #V by 2 vertex positions.
        loops: vertex indices of each boundary loop, in loop order.

    Returns:
        #B by 2 unit normals, rows in the order of np.concatenate(loops).
    """
    out = []
    for loop in loops:
        t = _loop_segments(V, np.asarray(loop))
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        left = np.column_stack([-t[:, 1], t[:, 0]])
        n = left + np.roll(left, 1, axis=0)
        out.append(n / np.linalg.norm(n, axis=1, keepdims=True))
    return np.vstack(out)
