"""Tests of cq_biharmonic.core.biharmonic against analytic biharmonic functions.

Sign convention under test: d0 is the derivative along the INWARD normal, and
b = -L_{:,B} u0 - N d0 with L the positive semi-definite P1 stiffness matrix.
"""

import numpy as np
import pytest

import cq_biharmonic.core.biharmonic as bh
from cq_biharmonic.core.biharmonic import BiharmonicSolver
from cq_biharmonic.core.mesh import triangulate
from cq_biharmonic.core.operators import boundary_mass, cotmatrix, inward_normals, massmatrix
from cq_biharmonic.errors import FillError

# -- domains -----------------------------------------------------------------


def circle(h, r=1.0, cw=False):
    n = int(round(2 * np.pi * r / h))
    t = 2 * np.pi * np.arange(n) / n
    P = r * np.column_stack([np.cos(t), np.sin(t)])
    return P[::-1].copy() if cw else P


def polygon(corners, h):
    corners = np.asarray(corners, dtype=float)
    pts = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        n = max(1, int(round(np.linalg.norm(b - a) / h)))
        pts.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(pts)


PENTAGON = np.array([[np.cos(a), np.sin(a)] for a in np.pi / 2 + 2 * np.pi * np.arange(5) / 5])
SQUARE = 0.8 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1.0]])

DOMAINS = {
    "disk": lambda h: [circle(h)],
    "square": lambda h: [polygon(SQUARE, h)],
    "pentagon": lambda h: [polygon(PENTAGON, h)],
    "annulus": lambda h: [circle(h), circle(h, 0.4, cw=True)],
}
LEVELS = (0.2, 0.1, 0.05, 0.025)  # boundary spacing; finest meshes have 7-9k vertices

_meshes: dict = {}


def mesh_and_solver(domain, h):
    key = (domain, h)
    if key not in _meshes:
        m = triangulate(DOMAINS[domain](h), max_area=np.sqrt(3) / 4 * h * h)
        _meshes[key] = (m, BiharmonicSolver.from_mesh(m))
    return _meshes[key]


def segment_normals(V, loops):
    """Length-weighted mean of the two segments' unit inward normals, not normalised.

    With the lumped boundary mass, N_ii d0_i approximates int phi_i du/dn over
    the two segments at i, each with its own normal: at a corner the right d0
    is grad u . (l1 n1 + l2 n2) / (l1 + l2).  On smooth parts it is the unit
    normal up to O(h^2).
    """
    out = []
    for loop in loops:
        t = V[np.roll(loop, -1)] - V[loop]
        l = np.linalg.norm(t, axis=1)
        n = np.column_stack([-t[:, 1], t[:, 0]]) / l[:, None]
        w = l[:, None] * n + np.roll(l, 1)[:, None] * np.roll(n, 1, axis=0)
        out.append(w / (l + np.roll(l, 1))[:, None])
    return np.vstack(out)


# -- analytic biharmonic functions: value and gradient ---------------------------


def r2_harmonic(X):
    """(x^2 + y^2) e^x cos y: r^2 times a harmonic function."""
    x, y = X[..., 0], X[..., 1]
    r2, e = x * x + y * y, np.exp(x)
    u = r2 * e * np.cos(y)
    g = np.stack([(2 * x + r2) * e * np.cos(y), 2 * y * e * np.cos(y) - r2 * e * np.sin(y)], -1)
    return u, g


def x_harmonic(X):
    """x e^x sin y: x times a harmonic function."""
    x, y = X[..., 0], X[..., 1]
    e = np.exp(x)
    return x * e * np.sin(y), np.stack([(1 + x) * e * np.sin(y), x * e * np.cos(y)], -1)


def quartic(X):
    """x^3 y - x y^3 = Im(z^4) / 4: harmonic, hence biharmonic."""
    x, y = X[..., 0], X[..., 1]
    return x**3 * y - x * y**3, np.stack([3 * x * x * y - y**3, x**3 - 3 * x * y * y], -1)


def not_biharmonic(X):
    x, y = X[..., 0], X[..., 1]
    return x**4 + np.sin(y), np.stack([4 * x**3, np.cos(y)], -1)


FUNCTIONS = {"r2_harmonic": r2_harmonic, "x_harmonic": x_harmonic, "quartic": quartic}


def fd_bilaplacian(f, X, step=1e-2):
    """Delta^2 f by the 5-point Laplacian applied twice (13-point stencil)."""
    E = np.array([[step, 0], [-step, 0], [0, step], [0, -step]])

    def lap(g):
        return lambda P: (sum(g(P + e) for e in E) - 4 * g(P)) / step**2

    return lap(lap(lambda P: f(P)[0]))(X)


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_test_functions_are_biharmonic_with_right_gradients(name):
    f = FUNCTIONS[name]
    X = np.random.default_rng(0).uniform(-1, 1, (50, 2))
    assert np.abs(fd_bilaplacian(f, X)).max() < 2e-2
    eps = 1e-6
    fd_grad = np.column_stack([(f(X + e)[0] - f(X - e)[0]) / (2 * eps) for e in np.eye(2) * eps])
    assert np.abs(fd_grad - f(X)[1]).max() < 1e-7


def test_bilaplacian_check_detects_non_biharmonic():
    X = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    assert np.abs(fd_bilaplacian(not_biharmonic, X) - (24 + np.sin(X[:, 1]))).max() < 2e-2


# -- exactness -------------------------------------------------------------------


@pytest.mark.parametrize("domain", list(DOMAINS))
def test_linear_functions_reproduced_exactly(domain):
    # For linear u, L u + N d0 = 0 exactly when d0 uses the segment normals:
    # v = Delta u = 0 and the energy vanishes.  This checks every sign of b.
    m, S = mesh_and_solver(domain, 0.1)
    B = np.concatenate(m.loops)
    G = np.array([[1.0, -2.0, 0.5], [0.25, 3.0, -1.0]])  # three linear functions
    u = m.V @ G + np.array([1.0, 0.0, -2.0])
    d0 = segment_normals(m.V, m.loops) @ G
    assert np.abs(S.solve(u[B], d0) - u).max() < 1e-11
    # Flipping the sign of d0 (an outward convention) is far off.
    assert np.abs(S.solve(u[B], -d0) - u).max() > 0.1


def test_solve_keeps_boundary_values_and_shapes():
    m, S = mesh_and_solver("annulus", 0.1)
    B = np.concatenate(m.loops)
    rng = np.random.default_rng(2)
    u0, d0 = rng.normal(size=(len(B), 3)), rng.normal(size=(len(B), 3))
    u = S.solve(u0, d0)
    assert u.shape == (len(m.V), 3)
    assert np.array_equal(u[B], u0)
    for k in range(3):
        uk = S.solve(u0[:, k], d0[:, k])
        assert uk.shape == (len(m.V),)
        assert np.allclose(uk, u[:, k], rtol=0, atol=1e-12)
    assert np.allclose(S.apply_H0(u0) + S.apply_H1(d0), u, rtol=0, atol=1e-12)
    assert np.array_equal(S.apply_H1(d0)[B], np.zeros_like(d0))
    with pytest.raises(FillError, match="same shape"):
        S.solve(u0, d0[:, :2])
    with pytest.raises(FillError, match="#B"):
        S.solve(u0[:-1], d0[:-1])


def test_solve_is_the_reduced_system_in_mesh_order():
    # An independent assembly and solve of K u_I = -L_{I,:} M^-1 (L_{:,B} u0 + N_{:,B} d0),
    # scattered into mesh order: the solver's one-gather output must agree with it.
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    m, S = mesh_and_solver("annulus", 0.1)
    L, M, N = cotmatrix(m.V, m.F), massmatrix(m.V, m.F), boundary_mass(m.V, m.loops)
    B = np.concatenate(m.loops)
    I = np.setdiff1d(np.arange(len(m.V)), B)
    W = sp.csr_matrix(L)[I] @ sp.diags(1.0 / M.diagonal())
    rng = np.random.default_rng(5)
    u0, d0 = rng.normal(size=(len(B), 3)), rng.normal(size=(len(B), 3))
    uI = spla.spsolve((W @ L[:, I]).tocsc(), -(W @ (L[:, B] @ u0 + N[:, B] @ d0)))
    u = S.solve(u0, d0)
    assert u.dtype == np.float64 and u.flags.c_contiguous
    assert np.array_equal(u[B], u0)
    assert np.abs(u[I] - uI).max() <= 1e-10 * np.abs(uI).max()
    # Integer input is solved as float, and 1-d data give 1-d results.
    u1 = S.solve(np.arange(len(B)), np.zeros(len(B), dtype=int))
    assert u1.dtype == np.float64 and u1.shape == (len(m.V),)


def test_mesh_without_interior_vertices():
    # Two triangles, every vertex on the boundary: nothing to factorise, u = u0 in mesh order.
    loop = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    m = triangulate([loop], max_area=10.0)
    S = BiharmonicSolver.from_mesh(m)
    assert S.interior.size == 0 and S._lu is None
    B = np.concatenate(m.loops)
    u0 = np.arange(2.0 * len(B)).reshape(-1, 2)
    u = S.solve(u0, np.ones_like(u0))
    assert u.shape == (len(m.V), 2)
    assert np.array_equal(u[B], u0)
    assert np.array_equal(S.solve(u0[:, 1], u0[:, 0])[B], u0[:, 1])


def test_blending_functions():
    m, S = mesh_and_solver("pentagon", 0.2)
    nB = sum(len(loop) for loop in m.loops)
    H0 = S.blending("H0", np.arange(nB))
    H1 = S.blending("H1", np.arange(nB))
    assert H0.shape == H1.shape == (len(m.V), nB)
    # Constants are reproduced: H0 @ 1 = 1 (with d0 = 0), rows of H0 sum to 1.
    assert np.abs(H0.sum(axis=1) - 1).max() < 1e-11
    assert np.abs(S.apply_H0(np.ones(nB)) - 1).max() < 1e-11
    # Columns are Kronecker-delta solutions, and u = H0 u0 + H1 d0.
    B = np.concatenate(m.loops)
    assert np.array_equal(H0[B], np.eye(nB)) and np.array_equal(H1[B], np.zeros((nB, nB)))
    rng = np.random.default_rng(3)
    u0, d0 = rng.normal(size=nB), rng.normal(size=nB)
    assert np.allclose(H0 @ u0 + H1 @ d0, S.solve(u0, d0), rtol=0, atol=1e-11)
    sub = S.blending("H1", [4, 0])
    assert np.array_equal(sub, H1[:, [4, 0]])
    # The paper: biharmonic blending functions can be negative.
    assert H0.min() < -1e-3
    with pytest.raises(FillError):
        S.blending("H2", [0])


def test_factorisation_done_once(monkeypatch):
    calls = []
    real = bh.spla.splu

    def spy(*args, **kwargs):
        calls.append(args[0].shape)
        return real(*args, **kwargs)

    monkeypatch.setattr(bh.spla, "splu", spy)
    loops = DOMAINS["disk"](0.1)
    m = triangulate(loops, max_area=0.004)
    S = BiharmonicSolver(m, cotmatrix(m.V, m.F), massmatrix(m.V, m.F), boundary_mass(m.V, m.loops))
    assert len(calls) == 1
    nI = len(m.V) - len(m.loops[0])
    assert calls[0] == (nI, nI)  # K = L_{I,:} M^{-1} L_{:,I}
    B = m.loops[0]
    n = inward_normals(m.V, m.loops)
    for f in (x_harmonic, quartic):
        u, g = f(m.V)
        S.solve(u[B], np.sum(g[B] * n, axis=1))
    S.apply_H0(np.ones(len(B)))
    S.blending("H1", [0, 1, 2])
    assert len(calls) == 1


# -- convergence to analytic solutions ------------------------------------------------

# Fitted log-log slopes of the L-infinity error over LEVELS, measured with
# d0 = grad u . segment_normals (consistent corners):
#
#   disk     r2_harmonic 1.74   x_harmonic 1.71
#   square   x_harmonic  1.86   r2_harmonic 1.78
#   pentagon r2_harmonic 1.82
#   annulus  quartic     1.73   x_harmonic 1.61
#
# (about second order; single-level rates scatter between 1 and 2.5 on these
# unstructured meshes).  The bounds below are a little lower.
CONVERGENCE = [
    ("disk", "r2_harmonic", 1.6, 5e-4),
    ("disk", "x_harmonic", 1.6, 4e-4),
    ("square", "x_harmonic", 1.7, 2.5e-4),
    ("square", "r2_harmonic", 1.6, 4e-4),
    ("pentagon", "r2_harmonic", 1.7, 4e-4),
    ("annulus", "quartic", 1.6, 2.5e-4),
    ("annulus", "x_harmonic", 1.5, 3e-4),
]


@pytest.mark.parametrize("domain, name, min_rate, max_error", CONVERGENCE)
def test_convergence(domain, name, min_rate, max_error):
    f = FUNCTIONS[name]
    errors = []
    for h in LEVELS:
        m, S = mesh_and_solver(domain, h)
        B = np.concatenate(m.loops)
        u, g = f(m.V)
        d0 = np.sum(g[B] * segment_normals(m.V, m.loops), axis=1)
        errors.append(np.abs(S.solve(u[B], d0) - u).max())
    errors = np.array(errors)
    rate = np.polyfit(np.log(LEVELS), np.log(errors), 1)[0]
    assert np.all(np.diff(errors) < 0), errors
    assert rate >= min_rate, (rate, errors)
    assert errors[-1] <= max_error, errors


def test_exact_unit_normals_on_smooth_boundary():
    # On the disk the exact normal -x works as well as the segment normals.
    errors = []
    for h in LEVELS:
        m, S = mesh_and_solver("disk", h)
        B = m.loops[0]
        u, g = x_harmonic(m.V)
        errors.append(np.abs(S.solve(u[B], np.sum(g[B] * -m.V[B], axis=1)) - u).max())
    assert np.polyfit(np.log(LEVELS), np.log(errors), 1)[0] >= 1.6


# -- interior vertices with given values (points the patch passes through) -----------------


def _interior_picks(m, k=7, seed=3):
    B = np.concatenate(m.loops)
    inner = np.setdiff1d(np.arange(len(m.V)), B)
    return np.random.default_rng(seed).choice(inner, size=k, replace=False)


def test_fixing_interior_vertices_at_the_free_solution_changes_nothing():
    """The discrete solution minimises the energy over every interior value, so holding
    some of them at their optimal values leaves the others where they were."""
    m, S = mesh_and_solver("pentagon", 0.1)
    B = np.concatenate(m.loops)
    u, g = r2_harmonic(m.V)
    d0 = np.sum(g[B] * segment_normals(m.V, m.loops), axis=1)
    free = S.solve(u[B], d0)
    F = _interior_picks(m)
    Sf = BiharmonicSolver(
        m, cotmatrix(m.V, m.F), massmatrix(m.V, m.F), boundary_mass(m.V, m.loops), fixed=F)
    held = Sf.solve(u[B], d0, free[F])
    np.testing.assert_allclose(held, free, atol=1e-11 * np.abs(free).max())


def test_fixed_interior_values_are_met_and_pull_the_solution():
    """Holding the centre of the unit disk at 1 with u = du/dn = 0 on the circle gives the
    clamped plate under a point load, u(r) = 1 - r^2 + 2 r^2 ln r (biharmonic away from
    the centre, u(0) = 1, u(1) = u'(1) = 0)."""
    errors = []
    for h in (0.1, 0.05, 0.025):
        m, _ = mesh_and_solver("disk", h)
        B = np.concatenate(m.loops)
        F = np.array([int(np.argmin(np.linalg.norm(m.V, axis=1)))])
        S = BiharmonicSolver(m, cotmatrix(m.V, m.F), massmatrix(m.V, m.F), boundary_mass(m.V, m.loops), fixed=F)
        zero = np.zeros(len(B))
        u = S.solve(zero, zero, np.array([1.0]))
        assert u[F[0]] == 1.0 and np.all(u[B] == 0.0)
        r = np.linalg.norm(m.V - m.V[F[0]], axis=1)
        exact = 1 - r ** 2 + 2 * r ** 2 * np.log(np.where(r > 0, r, 1.0))
        errors.append(np.abs(u - exact).max())
    # measured 0.028, 0.016, 0.004
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.008, errors
    with pytest.raises(FillError, match="give their values"):
        S.solve(zero, zero)
    with pytest.raises(FillError, match="uf must have shape"):
        S.solve(zero, zero, np.ones(2))


def test_fixed_vertices_must_be_interior():
    m, _ = mesh_and_solver("disk", 0.2)
    with pytest.raises(FillError, match="distinct interior"):
        BiharmonicSolver(m, cotmatrix(m.V, m.F), massmatrix(m.V, m.F), boundary_mass(m.V, m.loops),
                         fixed=[int(m.loops[0][0])])
