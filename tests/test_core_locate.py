"""Tests of cq_biharmonic.core.locate: closest points on a triangle mesh, against brute force."""
import numpy as np

from cq_biharmonic.core.locate import _closest_on_triangles, closest_points
from cq_biharmonic.core.mesh import triangulate


def _brute(p, a, b, c, n=400):
    """The nearest of a dense barycentric grid of points of triangle abc to p."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
    keep = i + j <= n
    s, t = i[keep] / n, j[keep] / n
    pts = a + s[:, None] * (b - a) + t[:, None] * (c - a)
    return np.linalg.norm(pts - p, axis=1).min()


def test_closest_point_on_a_triangle_matches_brute_force_in_every_region():
    rng = np.random.default_rng(0)
    for _ in range(40):
        a, b, c = rng.normal(size=(3, 3))
        p = rng.normal(scale=2.0, size=3)
        bary = _closest_on_triangles(p, a[None], b[None], c[None])[0]
        assert np.all(bary >= -1e-12) and abs(bary.sum() - 1) < 1e-12
        q = bary @ np.array([a, b, c])
        assert np.linalg.norm(q - p) <= _brute(p, a, b, c) + 1e-12
        # and no grid point is nearer than the exact foot point by more than the grid's step
        assert np.linalg.norm(q - p) >= _brute(p, a, b, c) - 0.02 * np.ptp([a, b, c], axis=0).max()


def test_points_over_a_graph_surface_find_their_domain_position():
    t = 2 * np.pi * np.arange(48) / 48
    m = triangulate([np.column_stack((np.cos(t), np.sin(t)))], max_area=0.005)
    U = np.column_stack((m.V, 0.1 * (m.V ** 2).sum(1)))       # a shallow paraboloid
    uv0 = np.array([[0.2, -0.3], [-0.5, 0.1], [0.0, 0.0]])
    X = np.column_stack((uv0, 0.1 * (uv0 ** 2).sum(1)))
    uv, Y, dist = closest_points(m.V, m.F, U, X)
    assert dist.max() < 1e-3                                   # the facets lie within 1e-3
    np.testing.assert_allclose(uv, uv0, atol=5e-3)
    # lifted by 0.05 along z: the foot point moves little, the distance is about 0.05
    uv2, _, d2 = closest_points(m.V, m.F, U, X + [0, 0, 0.05])
    np.testing.assert_allclose(d2, 0.05, atol=2e-3)
    np.testing.assert_allclose(uv2, uv0, atol=0.02)
