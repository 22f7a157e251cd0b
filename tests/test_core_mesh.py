"""Tests of cq_biharmonic.core.mesh: boundary kept, quality, holes, errors.

Every test runs with each mesher (Triangle where the package triangle is installed, and
the package's own "scipy" mesher), selected as a user does, by core.mesh.MESHER.
"""

import importlib.util

import numpy as np
import pytest
from matplotlib.path import Path

from cq_biharmonic.core import mesh as mesh_module
from cq_biharmonic.core.mesh import default_max_area, interior_point, signed_area, triangulate
from cq_biharmonic.errors import FillError

HAVE_TRIANGLE = importlib.util.find_spec("triangle") is not None


@pytest.fixture(autouse=True, params=[
    pytest.param("triangle", marks=pytest.mark.skipif(not HAVE_TRIANGLE, reason="triangle not installed")),
    "scipy",
])
def mesher(request, monkeypatch):
    monkeypatch.setattr(mesh_module, "MESHER", request.param)
    return request.param


def circle(n, r=1.0, center=(0.0, 0.0), cw=False):
    t = 2 * np.pi * np.arange(n) / n
    P = np.asarray(center) + r * np.column_stack([np.cos(t), np.sin(t)])
    return P[::-1].copy() if cw else P


def polygon(corners, h):
    """Corners sampled every ~h along each edge, corners included, CCW as given."""
    corners = np.asarray(corners, dtype=float)
    pts = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        n = max(1, int(round(np.linalg.norm(b - a) / h)))
        pts.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(pts)


def star(n_tips, r_out, r_in, center=(0.0, 0.0)):
    t = np.pi * np.arange(2 * n_tips) / n_tips
    r = np.where(np.arange(2 * n_tips) % 2 == 0, r_out, r_in)
    return np.asarray(center) + np.column_stack([r * np.cos(t), r * np.sin(t)])


def angles_deg(V, F):
    out = []
    for c in range(3):
        a = V[F[:, (c + 1) % 3]] - V[F[:, c]]
        b = V[F[:, (c + 2) % 3]] - V[F[:, c]]
        cos = np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return np.column_stack(out)


def signed_areas(V, F):
    a, b = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def boundary_edge_set(F):
    E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    E, c = np.unique(E, axis=0, return_counts=True)
    return {tuple(e) for e in E[c == 1]}


def test_boundary_vertices_kept_in_order():
    outer = circle(64)
    inner1 = circle(16, 0.2, (0.4, 0.0), cw=True)
    inner2 = polygon([[-0.6, -0.2], [-0.6, 0.2], [-0.2, 0.2], [-0.2, -0.2]], 0.1)  # clockwise
    loops = [outer, inner1, inner2]
    m = triangulate(loops, max_area=0.005)
    B = sum(len(L) for L in loops)
    assert np.array_equal(m.V[:B], np.vstack(loops))
    assert [list(L) for L in m.loops] == [
        list(range(0, 64)),
        list(range(64, 80)),
        list(range(80, B)),
    ]
    # The boundary of the mesh is exactly the closed polylines through the input points.
    segments = {
        tuple(sorted((int(L[i]), int(L[(i + 1) % len(L)])))) for L in m.loops for i in range(len(L))
    }
    assert boundary_edge_set(m.F) == segments
    assert m.F.dtype.kind == "i" and m.F.shape[1] == 2 + 1
    assert np.all(signed_areas(m.V, m.F) > 0)  # counter-clockwise
    assert np.all(np.bincount(m.F.ravel(), minlength=len(m.V)) > 0)  # no unused vertex


def test_min_angle_on_convex_domain():
    loops = [circle(80)]
    for bound in (20.0, 28.0, 33.0):
        m = triangulate(loops, max_area=0.003, min_angle=bound)
        assert angles_deg(m.V, m.F).min() >= bound - 1e-6
    # The area bound holds away from the boundary; triangles on a boundary
    # sampled more coarsely than the bound asks may exceed it ('Y' switch).
    m = triangulate(loops, max_area=0.001)
    inside = np.all(m.F >= 80, axis=1)
    assert inside.sum() > 0.8 * len(m.F)
    assert signed_areas(m.V, m.F)[inside].max() <= 0.001 * (1 + 1e-12)


def test_holes_are_holes():
    outer = polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]], 0.1)
    # A C-shaped (concave) hole: its centroid lies outside it.
    c_shape = np.array(
        [[-0.5, -0.5], [0.5, -0.5], [0.5, -0.3], [-0.3, -0.3]]
        + [[-0.3, 0.3], [0.5, 0.3], [0.5, 0.5], [-0.5, 0.5]]
    )
    c_shape = polygon(c_shape, 0.1)[::-1].copy()  # clockwise
    assert not Path(c_shape).contains_point(c_shape.mean(axis=0))
    p = interior_point(c_shape)
    assert Path(c_shape).contains_point(p)
    m = triangulate([outer, c_shape], max_area=0.01)
    centroids = m.V[m.F].mean(axis=1)
    assert not Path(c_shape).contains_points(centroids).any()
    area = signed_areas(m.V, m.F).sum()
    assert area == pytest.approx(signed_area(outer) + signed_area(c_shape), rel=1e-12)
    assert area == pytest.approx(4.0 - (1.0 - 0.8 * 0.6), rel=1e-12)


def test_interior_point_of_concave_polygons():
    for P in (star(5, 1.0, 0.3), star(7, 1.0, 0.15)[::-1], circle(5)):
        assert Path(P).contains_point(interior_point(P))


def test_concave_star_domain():
    S = star(5, 1.0, 0.4)
    # Sample the star's edges so the mesh is not just the star's corners.
    loop = polygon(S, 0.05)
    m = triangulate([loop], max_area=0.002)
    assert np.array_equal(m.V[: len(loop)], loop)
    assert signed_areas(m.V, m.F).sum() == pytest.approx(signed_area(S), rel=1e-12)
    assert Path(S).contains_points(m.V[m.F].mean(axis=1)).all()
    # Away from the sharp tips the quality bound holds.
    tips = S[::2]
    far = np.min(np.linalg.norm(m.V[m.F].mean(axis=1)[:, None] - tips[None], axis=2), axis=1) > 0.2
    assert angles_deg(m.V, m.F)[far].min() >= 28.0 - 1e-6
    # A star with a star-shaped hole.
    hole = polygon(star(5, 0.3, 0.15), 0.03)[::-1].copy()
    m = triangulate([loop, hole], max_area=0.002)
    assert not Path(hole).contains_points(m.V[m.F].mean(axis=1)).any()


def test_default_max_area_meets_target():
    for n_boundary, target in ((60, 400), (250, 6000)):
        loops = [circle(n_boundary)]
        # Boundary spacing matching the target resolution.
        m = triangulate(loops, max_area=default_max_area(loops, target))
        assert 0.7 * target <= len(m.V) <= 1.4 * target


@pytest.mark.parametrize(
    "loops, message",
    [
        ([np.array([[0.0, 0.0], [1.0, 0.0]])], "at least 3"),
        ([np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])], "zero area"),
        ([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])], "repeats a point"),
        ([np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])], "repeats a point"),
        ([np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])], "counter-clockwise"),
        ([circle(20), circle(8, 0.2)], "clockwise"),
        ([circle(20), circle(8, 0.5, (1.0, 0.0), cw=True)], "cross or touch"),
        ([], "outer loop"),
        ([np.zeros((4, 3))], "by 2"),
    ],
)
def test_degenerate_loops_raise(loops, message):
    with pytest.raises(FillError, match=message):
        triangulate(loops)


def test_bad_options_raise():
    with pytest.raises(FillError, match="min_angle"):
        triangulate([circle(10)], min_angle=40.0)
    with pytest.raises(FillError, match="max_area"):
        triangulate([circle(10)], max_area=-1.0)
    with pytest.raises(FillError):
        default_max_area([circle(10)], 0)


# -- interior points and curves ------------------------------------------------------------


def _edges(F):
    return {tuple(sorted(e)) for f in F for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}


def test_interior_points_and_curves_become_vertices_and_edges():
    pts = np.array([[0.3, 0.1], [-0.4, -0.2]])
    t = np.linspace(-0.6, 0.6, 13)
    curve = np.column_stack([t, 0.5 + 0.2 * t ** 2])
    m = triangulate([circle(64)], max_area=0.01, points=pts, curves=[curve])
    nb = 64
    assert np.array_equal(m.inner, np.arange(nb, nb + 2 + 13))
    np.testing.assert_array_equal(m.V[m.inner], np.vstack([pts, curve]))
    # every curve segment is a chain of mesh edges along it (Triangle may split it)
    E = _edges(m.F)

    def on(p, a, b):
        d, q = b - a, p - a
        return abs(d[0] * q[1] - d[1] * q[0]) < 1e-12 and -1e-12 <= q @ d <= d @ d + 1e-12
    for j in range(12):
        a, b = m.inner[2 + j], m.inner[3 + j]
        chain = [v for v in range(len(m.V)) if v in (a, b) or on(m.V[v], m.V[a], m.V[b])]
        chain.sort(key=lambda v: np.dot(m.V[v] - m.V[a], m.V[b] - m.V[a]))
        assert all(tuple(sorted(e)) in E for e in zip(chain, chain[1:])), (j, chain)
    # the quality bound holds away from the boundary as before
    assert angles_deg(m.V, m.F).min() > 20.0
    # boundary unchanged
    np.testing.assert_array_equal(m.V[:nb], circle(64))


def test_interior_point_outside_the_domain_is_refused():
    with pytest.raises(FillError, match="interior point 1 lies outside"):
        triangulate([circle(32)], max_area=0.05, points=np.array([[0.0, 0.0], [2.0, 0.0]]))


def test_interior_curve_needs_two_points():
    with pytest.raises(FillError, match="interior curve 0 has 1 point"):
        triangulate([circle(32)], curves=[np.array([[0.0, 0.0]])])
