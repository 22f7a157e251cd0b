"""The triharmonic fairness of G2 fits (cq_biharmonic.core.fit, TRI_SHARE) against an
analytic triharmonic function.

f = (1 - r^2)^2 (1 + x) is triharmonic (r^4 h and r^2 h with h harmonic are), and on the
unit circle f = 0, grad f = 0 and its Hessian is known: the graph S = (u, v, f) is a G2
hole whose boundary data are flat (every normal (0, 0, 1)) but whose curvature is not.
Its biharmonic interpolant (what the pipeline gives the fit as interior data) is z = 0,
1.1 off f inside.  A fit with the same position, tangent-plane and curvature rows that
is faired by the thin-plate energy meets the rows at the boundary and stays near z = 0
inside (the "thin band" at the edge); the triharmonic fairness carries the curvature
into the hole.  This is not a convergence test: the fit's curvature rows are weighted
by their tolerance, not constraints (see the README's limits).
"""

import numpy as np

from cq_biharmonic.core import fit as F
from cq_biharmonic.core.mesh import triangulate
from cq_biharmonic.core.operators import triangle_areas


def f(uv):
    x, y = uv[:, 0], uv[:, 1]
    return (1 - x * x - y * y) ** 2 * (1 + x)


def hessian(uv):
    x, y = uv[:, 0], uv[:, 1]
    a = 1 - x * x - y * y
    fxx = (8 * x * x - 4 * a) * (1 + x) - 8 * a * x
    fxy = 8 * x * y * (1 + x) - 4 * a * y
    fyy = (8 * y * y - 4 * a) * (1 + x)
    return fxx, fxy, fyy


def rows(p):
    X = np.column_stack((p, f(p)))
    N = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    fxx, fxy, fyy = hessian(p)
    W = np.zeros((len(p), 3, 3))
    W[:, 0, 0], W[:, 0, 1], W[:, 1, 0], W[:, 1, 1] = fxx, fxy, fxy, fyy
    return X, N, W


def test_the_hessian_is_f_s():
    """The test's own second derivatives, against central differences."""
    p = np.array([[0.3, -0.2], [-0.5, 0.4]])
    h = 1e-4
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    fxx, fxy, fyy = hessian(p)
    assert np.allclose(fxx, (f(p + ex) - 2 * f(p) + f(p - ex)) / h ** 2, atol=1e-5)
    assert np.allclose(fyy, (f(p + ey) - 2 * f(p) + f(p - ey)) / h ** 2, atol=1e-5)
    assert np.allclose(fxy, (f(p + ex + ey) - f(p + ex - ey) - f(p - ex + ey) + f(p - ex - ey)) / (4 * h * h),
                       atol=1e-5)


def fill(triharmonic: bool) -> float:
    """Largest |z - f(x, y)| of the fit over points inside radius 0.9."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    uv = np.column_stack((np.cos(t), np.sin(t)))
    tc = t + np.pi / 400
    cuv = np.column_stack((np.cos(tc), np.sin(tc)))
    m = triangulate([uv[::4]], max_area=0.002)
    B = np.concatenate(m.loops)
    inner = np.setdiff1d(np.arange(len(m.V)), B)
    X, N, W = rows(uv)
    cX, cN, _ = rows(cuv)
    U = np.column_stack((m.V[inner], np.zeros(len(inner))))       # the biharmonic interpolant: z = 0
    data = F.FitData(uv, X, N, m.V[inner], U, cuv, cX, cN, quad_uv=m.V[m.F].mean(1),
                     quad_w=triangle_areas(m.V, m.F), bnd_W=W)
    S, rep = F.fit_surface(data, F.FitOptions(1e-6, 0.01, triharmonic=triharmonic))
    assert rep.gap <= 1e-6 and rep.angle_deg <= 0.01 and rep.curvature <= F.CURVATURE_TOL
    g = np.random.default_rng(0).uniform(-1, 1, (4000, 2))
    g = g[np.linalg.norm(g, axis=1) < 0.9]
    P = S(g)
    return float(np.abs(P[:, 2] - f(P[:, :2])).max())


def test_a_g2_fit_is_carried_into_the_hole_by_the_triharmonic_energy():
    thin, tri = fill(False), fill(True)
    assert thin > 0.9                    # the thin-plate fit stays near its interior data
    assert tri < 0.35 * thin, (tri, thin)    # measured: 0.32 against 1.11
