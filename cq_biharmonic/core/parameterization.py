"""Harmonic local parameterisations (s_i, h_i) of the domain, one per side.

Each side i of a boundary loop carries a ribbon R_i(s, h); the map
r_i: Omega -> [0,1]^2, x -> (s_i(x), h_i(x)) pulls it back onto the domain.
Both coordinates are discrete harmonic functions (L f = 0 at the free
vertices) with the boundary conditions listed in ``local_parameterizations``.
The biharmonic solve needs only their inward normal derivatives on side i,
d0 = ds_i/dn dR_i/ds + dh_i/dn dR_i/dh.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from ..errors import FillError
from .mesh import Mesh
from .operators import inward_normals


def harmonic(L: sp.spmatrix, fixed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Discrete harmonic function(s) with Dirichlet values at ``fixed``.

    Solves  L[free, :] u = 0,  u[fixed] = values:  Laplace's equation with a
    natural (zero Neumann) condition at every boundary vertex not in
    ``fixed``.  The free block is factorised once and all columns solved
    together.

    Args:
        L: #V by #V cotangent Laplacian (``operators.cotmatrix``).
        fixed: (#fixed,) vertex indices with prescribed values, no repeats.
        values: (#fixed,) or #fixed by k prescribed values.

    Returns:
        (#V,) or #V by k values at every vertex.

    Raises:
        FillError: a connected part of the mesh has no fixed vertex (the
            problem has no unique solution), or the arguments disagree.
    """
    n = L.shape[0]
    fixed = np.asarray(fixed, dtype=np.intp).ravel()
    values = np.asarray(values, dtype=float)
    if values.shape[:1] != fixed.shape:
        raise FillError(f"harmonic: {fixed.size} fixed vertices but {values.shape[0]} values")
    is_fixed = np.zeros(n, dtype=bool)
    is_fixed[fixed] = True
    if np.count_nonzero(is_fixed) != fixed.size:
        raise FillError("harmonic: a fixed vertex index is repeated")
    _, component = csgraph.connected_components(L, directed=False)
    anchored = np.zeros(component.max() + 1, dtype=bool)
    anchored[component[fixed]] = True
    if not anchored.all():
        raise FillError("harmonic: a connected part of the mesh has no fixed vertex")

    free = np.flatnonzero(~is_fixed)
    u = np.empty((n,) + values.shape[1:])
    u[fixed] = values
    if free.size:
        L = sp.csr_matrix(L)
        Lf = L[free]
        lu = spla.splu(
            Lf[:, free].tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        u[free] = lu.solve(-(Lf[:, fixed] @ values))
    return u


def _rings(F: np.ndarray, n: int) -> sp.csr_matrix:
    """#V by #V vertex adjacency including the diagonal (the 1-ring stencil)."""
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    i = np.concatenate([E[:, 0], E[:, 1], np.arange(n)])
    j = np.concatenate([E[:, 1], E[:, 0], np.arange(n)])
    A = sp.csr_matrix((np.ones(i.size), (i, j)), shape=(n, n))
    A.data[:] = 1.0
    return A


def _row(R: sp.csr_matrix, r: int) -> np.ndarray:
    """Column indices of the stored entries of row r of a CSR matrix, as stored."""
    return R.indices[R.indptr[r] : R.indptr[r + 1]]


def _quadratic_terms(d: np.ndarray) -> np.ndarray:
    """Design matrix of the local quadratic fit: ... by k by 2 offsets -> ... by k by 5.

    The columns are x, y, x^2/2, xy, y^2/2 of each (scaled) offset.
    """
    x, y = d[..., 0], d[..., 1]
    return np.stack([x, y, 0.5 * x * x, x * y, 0.5 * y * y], axis=-1)


def _two_ring_sets(R2: sp.csr_matrix, B: np.ndarray) -> list[np.ndarray]:
    """Per boundary vertex B[r], the sorted vertices of its 2-ring other than itself.

    Args:
        R2: #B by #V sparse 2-ring pattern, row r for vertex B[r].
        B: (#B,) boundary vertex indices.
    """
    sets = []
    for r, i in enumerate(B):
        S = _row(R2, r)
        sets.append(np.unique(S[S != i]))
    return sets


def _batched_gradient_weights(
    V: np.ndarray, B: np.ndarray, sets: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic-fit gradient weights on the 2-rings of all boundary vertices at once.

    The rings are zero-padded to a common size smax (padded rows change no
    least-squares solution).

    Args:
        V: #V by 2 vertex positions.
        B: (#B,) boundary vertex indices.
        sets: per boundary vertex, its (k_r,) 2-ring without itself.

    Returns:
        (good, W): good (#B,) bool, whether the 2-ring fit is well posed
        (at least 8 neighbours, not too one-sided); W #B by 2 by smax, with
        W[r, :, :k_r] the weights of sets[r] for d/dx and d/dy.
    """
    sizes = np.array([S.size for S in sets])
    m, smax = B.size, int(sizes.max())
    idx = np.zeros((m, smax), dtype=np.intp)
    valid = np.arange(smax)[None, :] < sizes[:, None]
    for r, S in enumerate(sets):
        idx[r, :S.size] = S
    d = np.where(valid[:, :, None], V[idx] - V[B][:, None, :], 0.0)
    rho = np.abs(d).reshape(m, -1).max(axis=1)
    d = d / rho[:, None, None]
    U, sv, Vt = np.linalg.svd(_quadratic_terms(d), full_matrices=False)
    good = (sizes >= 8) & (sv[:, -1] > 1e-3 * sv[:, 0])
    inv = np.where(sv > 1e-15 * sv[:, :1], 1.0 / np.where(sv > 0, sv, 1.0), 0.0)
    W = np.einsum("mkj,mk,msk->mjs", Vt[:, :, :2], inv, U) / rho[:, None, None]   # (m, 2, smax)
    return good, W


def _ring_gradient_weights(
    V: np.ndarray, i: int, rings: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic-fit gradient weights at vertex i on the first adequate ring.

    Tries each ring in turn (the 2-ring, then the 3-ring) and keeps the first
    with at least 8 neighbours whose fit is not too one-sided, else the last.

    Args:
        V: #V by 2 vertex positions.
        i: the vertex.
        rings: candidate neighbourhoods, each an array of vertex indices
            (repeats and i itself allowed).

    Returns:
        (S, W): S (k,) the neighbours used, W 2 by k their weights for d/dx
        and d/dy (the weight of i is minus their sum).

    Raises:
        FillError: even the last ring cannot determine a gradient.
    """
    for ring in rings:
        S = np.unique(ring)
        S = S[S != i]
        dd = V[S] - V[i]
        rh = np.abs(dd).max()
        dd = dd / rh
        Ur, svr, Vtr = np.linalg.svd(_quadratic_terms(dd), full_matrices=False)
        if S.size >= 8 and svr[-1] > 1e-3 * svr[0]:
            break
    else:
        if svr[-1] <= 1e-10 * svr[0]:
            raise FillError(
                f"the domain's mesh is too coarse near its boundary point {i} to give the fill's slope "
                "across the edge there; try a higher resolution (e.g. resolution=6000)"
            )
    # the first two rows of the pseudo-inverse of X, from the same SVD
    keep = svr > 1e-15 * svr[0]
    return S, (Vtr[keep, :2].T / svr[keep]) @ Ur[:, keep].T / rh


def _stencil_entries(
    r: int, i: int, S: np.ndarray, W: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """COO entries of row r of (Gx, Gy): neighbours S (k,) with weights W (2 by k).

    Returns (rows, cols, wx, wy), each (k + 1,): the neighbours, then the
    centre vertex i with minus the sum of the weights.
    """
    return (
        np.full(S.size + 1, r),
        np.concatenate([S, [i]]),
        np.concatenate([W[0], [-W[0].sum()]]),
        np.concatenate([W[1], [-W[1].sum()]]),
    )


def boundary_gradient(
    V: np.ndarray, F: np.ndarray, loops: Sequence[np.ndarray]
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Linear operators giving the gradient of a vertex function at the boundary.

    At each boundary vertex i a quadratic
    f(x) ~ f_i + g . (x - x_i) + (x - x_i)^T H (x - x_i) / 2
    is fitted in the least-squares sense to the vertices of its 2-ring (its
    3-ring where the 2-ring is too small or too one-sided for a quadratic,
    as at sharp corners); g is the estimate.  It is exact for quadratic f
    and second-order accurate for smooth f.

    Args:
        V: #V by 2 vertex positions.
        F: #F by 3 triangle vertex indices.
        loops: vertex indices of each boundary loop, in loop order.

    Returns:
        (Gx, Gy): #B by #V sparse matrices, Gx @ f = df/dx at the boundary
        vertices in the order of np.concatenate(loops).
    """
    n = V.shape[0]
    B = np.concatenate([np.asarray(loop, dtype=np.intp) for loop in loops])
    A = _rings(F, n)
    R2 = (A[B] @ A).tocsr()
    R3 = (R2 @ A).tocsr()
    # the 2-rings of all boundary vertices at once; the few that are too small
    # or one-sided go on to the 3-ring
    sets = _two_ring_sets(R2, B)
    good, W2 = _batched_gradient_weights(V, B, sets)
    entries = []
    for r, i in enumerate(B):
        if good[r]:
            S, W = sets[r], W2[r, :, : sets[r].size]
        else:
            S, W = _ring_gradient_weights(V, i, (_row(R2, r), _row(R3, r)))
        entries.append(_stencil_entries(r, i, S, W))
    rows, cols, wx, wy = (np.concatenate(e) for e in zip(*entries))
    shape = (B.size, n)
    Gx = sp.csr_matrix((wx, (rows, cols)), shape=shape)
    Gy = sp.csr_matrix((wy, (rows, cols)), shape=shape)
    return Gx, Gy


def normal_derivative_operator(
    V: np.ndarray, F: np.ndarray, loops: Sequence[np.ndarray]
) -> sp.csr_matrix:
    """#B by #V sparse operator D with D @ f = df/dn (inward) at the boundary.

    See ``normal_derivative``.
    """
    Gx, Gy = boundary_gradient(V, F, loops)
    n = inward_normals(V, loops)
    return (sp.diags(n[:, 0]) @ Gx + sp.diags(n[:, 1]) @ Gy).tocsr()


def normal_derivative(
    V: np.ndarray, F: np.ndarray, loops: Sequence[np.ndarray], f: np.ndarray
) -> np.ndarray:
    """Derivative of f along the inward normal at every boundary vertex.

    The gradient comes from a local quadratic least-squares fit
    (``boundary_gradient``) and is dotted with ``operators.inward_normals``
    (at a corner: the normalised mean of the two segment normals).  Exact
    for linear and quadratic f.

    Args:
        V: #V by 2 vertex positions.
        F: #F by 3 triangle vertex indices.
        loops: vertex indices of each boundary loop, in loop order.
        f: (#V,) or #V by k vertex values.

    Returns:
        (#B,) or #B by k inward normal derivatives, in the order of
        np.concatenate(loops).
    """
    return normal_derivative_operator(V, F, loops) @ np.asarray(f, dtype=float)


@dataclass
class Side:
    """One side of a boundary loop: the stretch between two patch corners.

    Attributes:
        loop: index of the loop in ``mesh.loops``.
        idx: positions into ``mesh.loops[loop]``, consecutive (wrapping
            around the end of the loop is allowed), from the start corner to
            the end corner, both included.
    """

    loop: int
    idx: np.ndarray


@dataclass
class LocalParam:
    """Local parameterisation of one side and its normal derivatives.

    Attributes:
        s: (#V,) parameter along the side, 0 at its start corner, 1 at its end.
        h: (#V,) distance-like parameter, 0 on the side.
        ds_dn: (#side vertices,) inward normal derivative of s on the side,
            in side order.
        dh_dn: (#side vertices,) inward normal derivative of h likewise.
    """

    s: np.ndarray
    h: np.ndarray
    ds_dn: np.ndarray
    dh_dn: np.ndarray


def _ramp(V: np.ndarray, loop: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Arc length along loop positions ``idx``, scaled to run 0..1."""
    if idx.size == 1:
        return np.zeros(1)
    step = np.linalg.norm(np.diff(V[loop[idx]], axis=0), axis=1)
    t = np.concatenate([[0.0], np.cumsum(step)])
    return t / t[-1]


def _check_sides(mesh: Mesh, sides: Sequence[Side]) -> list[list[int]]:
    """Validate ``sides``; return, per loop, the indices into ``sides`` of its sides."""
    per_loop: list[list[int]] = [[] for _ in mesh.loops]
    for j, side in enumerate(sides):
        if not 0 <= side.loop < len(mesh.loops):
            raise FillError(
                f"side {j} names loop {side.loop}, but the mesh has {len(mesh.loops)} loops"
            )
        per_loop[side.loop].append(j)
    for k, js in enumerate(per_loop):
        n = len(mesh.loops[k])
        if len(js) < 3:
            raise FillError(
                f"loop {k} has {len(js)} side(s); a ribbon patch needs at least 3 per loop "
                "(add corners to split a side)"
            )
        for a, b in zip(js, js[1:] + js[:1]):
            ia = np.asarray(sides[a].idx)
            if ia.size < 2 or np.any(np.diff(ia) % n != 1) or np.any((ia < 0) | (ia >= n)):
                raise FillError(
                    f"side {a}: positions must be consecutive along loop {k}, at least 2"
                )
            if ia[-1] != sides[b].idx[0]:
                raise FillError(f"sides {a} and {b} of loop {k} do not share a corner")
        if sum(len(sides[j].idx) - 1 for j in js) != n:
            raise FillError(f"the sides of loop {k} do not cover it exactly once")
    return per_loop


def _dirichlet_values(
    mesh: Mesh, sides: Sequence[Side], js: list[int], m: int
) -> tuple[np.ndarray, np.ndarray]:
    """Boundary values of s_i and h_i on their own loop for the m-th side of ``js``.

    Returns (s, h), each (#loop vertices,) in loop order.
    """
    side = sides[js[m]]
    prev, nxt = sides[js[m - 1]], sides[js[(m + 1) % len(js)]]
    loop = np.asarray(mesh.loops[side.loop])
    n = loop.size
    V = mesh.V
    s, h = np.empty(n), np.empty(n)
    # Remaining sides: from the end of the next side to the start of the previous.
    rest = (nxt.idx[-1] + np.arange((prev.idx[0] - nxt.idx[-1]) % n + 1)) % n
    s[rest], h[rest] = 1.0 - _ramp(V, loop, rest), 1.0
    p = np.asarray(prev.idx)
    s[p], h[p] = 0.0, 1.0 - _ramp(V, loop, p)
    q = np.asarray(nxt.idx)
    s[q], h[q] = 1.0, _ramp(V, loop, q)
    i = np.asarray(side.idx)
    s[i], h[i] = _ramp(V, loop, i), 0.0
    if len(js) == 3:
        # The previous side (s = 0) and the next (s = 1) meet at the far
        # corner: s jumps there, and the corner takes the mean.
        s[rest] = 0.5
    return s, h


def _boundary_values(
    mesh: Mesh, sides: Sequence[Side], per_loop: Sequence[list[int]], offset: np.ndarray
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Dirichlet values of every h_j on the whole boundary and every s_j on its loop.

    Args:
        mesh: the domain mesh.
        sides: every side, as for ``local_parameterizations``.
        per_loop: per loop, the indices into ``sides`` of its sides.
        offset: (#loops + 1,) start of each loop in np.concatenate(mesh.loops).

    Returns:
        (h_values, s_values): h_values #B by #sides (1 off the side's own
        loop); s_values[k] #loop k vertices by #sides of loop k.
    """
    h_values = np.ones((int(offset[-1]), len(sides)))
    s_values: list[np.ndarray] = []
    for k, js in enumerate(per_loop):
        sk = np.empty((len(mesh.loops[k]), len(js)))
        for m, j in enumerate(js):
            sk[:, m], h_values[offset[k] : offset[k + 1], j] = _dirichlet_values(mesh, sides, js, m)
        s_values.append(sk)
    return h_values, s_values


def _solve_grouped(
    L: sp.spmatrix, requests: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]]
) -> None:
    """Harmonic solves, one factorisation per distinct Dirichlet set.

    Each request (fixed, values, out, cols) asks for the harmonic functions
    with values (#fixed by k) at the vertices ``fixed`` (#fixed,), written
    to out[:, cols] (out #V by anything, cols k long).  Requests with the
    same ``fixed`` are solved together, columns in request order.
    """
    problems: dict[bytes, tuple[np.ndarray, list]] = {}
    for fixed, values, out, cols in requests:
        problems.setdefault(fixed.tobytes(), (fixed, []))[1].append((values, out, cols))
    for fixed, items in problems.values():
        u = harmonic(L, fixed, np.hstack([values for values, _, _ in items]))
        c = 0
        for values, out, cols in items:
            out[:, cols] = u[:, c : c + values.shape[1]]
            c += values.shape[1]


def local_parameterizations(mesh: Mesh, L: sp.spmatrix, sides: Sequence[Side]) -> list[LocalParam]:
    """Harmonic local parameterisations (s_i, h_i) of every side.

    Boundary conditions for side i (arc length measured in the domain):

    - side i: h = 0, s runs linearly 0 -> 1 from its start to its end corner;
    - previous side: s = 0, h rises linearly 0 -> 1 from the shared corner;
    - next side: s = 1, h rises linearly 0 -> 1 from the shared corner;
    - other sides of the loop: h = 1, s falls linearly 1 -> 0 from the end of
      the next side to the start of the previous side (with exactly 3 sides
      this is the single far corner, where s = 1/2);
    - other loops: h = 1, s free (zero Neumann).

    All h_i share one Dirichlet set (the whole boundary), and the s_i of one
    loop share another (that loop), so there is one factorisation per loop
    plus one (one in all for a single loop).

    Args:
        mesh: the domain mesh.
        L: #V by #V cotangent Laplacian of the mesh.
        sides: every side of every loop, each loop's sides consecutive and
            in loop order; at least 3 sides per loop.

    Returns:
        One LocalParam per side, in the order of ``sides``.

    Raises:
        FillError: the sides do not partition the loops as described.
    """
    per_loop = _check_sides(mesh, sides)
    loops = [np.asarray(loop, dtype=np.intp) for loop in mesh.loops]
    B = np.concatenate(loops)
    offset = np.concatenate([[0], np.cumsum([loop.size for loop in loops])])
    ns = len(sides)

    S = np.empty((mesh.V.shape[0], ns))
    H = np.empty((mesh.V.shape[0], ns))
    h_values, s_values = _boundary_values(mesh, sides, per_loop, offset)
    # Group the solves by Dirichlet set: all of B for h, loop k for s (the
    # same set when there is one loop).
    requests = [(B, h_values, H, list(range(ns)))]
    requests += [(loops[k], s_values[k], S, js) for k, js in enumerate(per_loop)]
    _solve_grouped(L, requests)

    D = normal_derivative_operator(mesh.V, mesh.F, loops)
    dS, dH = D @ S, D @ H
    result = []
    for j, side in enumerate(sides):
        rows = offset[side.loop] + np.asarray(side.idx)
        result.append(
            LocalParam(
                s=np.ascontiguousarray(S[:, j]),
                h=np.ascontiguousarray(H[:, j]),
                ds_dn=dS[rows, j],
                dh_dn=dH[rows, j],
            )
        )
    return result
