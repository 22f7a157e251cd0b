"""Tests of cq_biharmonic.core.operators against independent formulas."""

import numpy as np
import pytest

from cq_biharmonic.core.mesh import Mesh, signed_area, triangulate
from cq_biharmonic.core.operators import (
    boundary_mass,
    cotmatrix,
    inward_normals,
    massmatrix,
    triangle_areas,
)


def circle(n, r=1.0, cw=False):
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


@pytest.fixture(scope="module")
def annulus():
    loops = [circle(60), circle(24, 0.4, cw=True)]
    return loops, triangulate(loops, max_area=0.004)


@pytest.fixture(scope="module")
def square():
    # [0,2] x [0,1], corners at positions 0, 20, 30, 50.
    loops = [polygon([[0, 0], [2, 0], [2, 1], [0, 1]], 0.1)]
    return loops, triangulate(loops, max_area=0.004)


def p1_stiffness(V, F):
    """Element-by-element P1 stiffness from the barycentric gradients."""
    n = len(V)
    K = np.zeros((n, n))
    for f in F:
        X = np.column_stack([np.ones(3), V[f]])  # rows [1, x, y]
        G = np.linalg.inv(X)[1:]  # 2 by 3 gradients of the hat functions
        area = 0.5 * abs(np.linalg.det(X))
        K[np.ix_(f, f)] += area * G.T @ G
    return K


def test_cotmatrix_equals_p1_stiffness(square):
    _, m = square
    L = cotmatrix(m.V, m.F)
    assert np.abs(L.toarray() - p1_stiffness(m.V, m.F)).max() < 1e-12
    assert abs(L - L.T).max() < 1e-14
    assert np.all(L.diagonal() > 0)


@pytest.mark.parametrize("which", ["annulus", "square"])
def test_cotmatrix_constants_and_linear_functions(which, request):
    loops, m = request.getfixturevalue(which)
    L = cotmatrix(m.V, m.F)
    B = np.concatenate(m.loops)
    I = np.setdiff1d(np.arange(len(m.V)), B)
    assert np.abs(L @ np.ones(len(m.V))).max() < 1e-12
    g = np.array([0.7, -1.3])
    f = m.V @ g + 0.25
    assert np.abs((L @ f)[I]).max() < 1e-12
    # u^T L u = int |grad u|^2 = |g|^2 area for linear u.
    area = sum(signed_area(P) for P in loops)
    assert f @ (L @ f) == pytest.approx(g @ g * area, rel=1e-12)


def test_massmatrix_total_is_area(annulus, square):
    for loops, m in (annulus, square):
        M = massmatrix(m.V, m.F)
        assert abs(M - M.T).max() == 0 and M.nnz == len(m.V)
        assert np.all(M.diagonal() > 0)
        assert M.sum() == pytest.approx(sum(signed_area(P) for P in loops), rel=1e-12)


def test_massmatrix_mixed_voronoi_single_triangles():
    # Equilateral: a third each.
    V = np.array([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]])
    F = np.array([[0, 1, 2]])
    A = np.sqrt(3) / 4
    assert np.allclose(massmatrix(V, F).diagonal(), A / 3)
    # Right isosceles (non-obtuse): the circumcentre is the hypotenuse midpoint,
    # so the right corner owns a 1/2 x 1/2 square and the others 1/8 each.
    V = np.array([[0, 0], [1, 0], [0, 1.0]])
    assert np.allclose(massmatrix(V, F).diagonal(), [0.25, 0.125, 0.125])
    # Obtuse at vertex 2: half the area there, a quarter at the others.
    V = np.array([[0, 0], [2, 0], [1, 0.2]])
    assert np.allclose(massmatrix(V, F).diagonal(), [0.05, 0.05, 0.1])


def test_boundary_mass(annulus):
    loops, m = annulus
    N = boundary_mass(m.V, m.loops)
    n = N.diagonal()
    perimeter = sum(np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1).sum() for P in loops)
    assert n.sum() == pytest.approx(perimeter, rel=1e-12)
    B = np.concatenate(m.loops)
    I = np.setdiff1d(np.arange(len(m.V)), B)
    assert np.all(n[I] == 0)
    # Each boundary vertex gets half of each adjacent segment (chords of the circles).
    assert np.allclose(n[m.loops[0]], 2 * np.sin(np.pi / 60))
    assert np.allclose(n[m.loops[1]], 0.4 * 2 * np.sin(np.pi / 24))
    assert N.nnz == len(B)


def test_inward_normals_disk_annulus_and_corners(annulus, square):
    _, m = annulus
    n = inward_normals(m.V, m.loops)
    X = m.V[np.concatenate(m.loops)]
    r = np.linalg.norm(X, axis=1, keepdims=True)
    expected = np.where(r > 0.7, -X / r, X / r)  # into the annulus on both circles
    assert np.abs(n - expected).max() < 1e-12
    _, m = square
    n = inward_normals(m.V, m.loops)
    assert np.allclose(np.linalg.norm(n, axis=1), 1)
    assert np.allclose(n[0], np.array([1, 1]) / np.sqrt(2))  # corner (0, 0)
    assert np.allclose(n[20], np.array([-1, 1]) / np.sqrt(2))  # corner (2, 0)
    assert np.allclose(n[1:20], [0, 1])  # bottom side
    assert np.allclose(n[21:30], [-1, 0])  # right side


def test_operators_on_hand_mesh():
    # Unit square split along its diagonal: the textbook cotangent weights.
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    F = np.array([[0, 1, 2], [0, 2, 3]])
    L = cotmatrix(V, F).toarray()
    expected = np.array(
        [[1, -0.5, 0, -0.5], [-0.5, 1, -0.5, 0], [0, -0.5, 1, -0.5], [-0.5, 0, -0.5, 1.0]]
    )
    assert np.allclose(L, expected, atol=1e-15)
    assert np.allclose(triangle_areas(V, F), 0.5)
    m = Mesh(V=V, F=F, loops=[np.arange(4)])
    assert np.allclose(boundary_mass(m.V, m.loops).diagonal(), 1.0)
