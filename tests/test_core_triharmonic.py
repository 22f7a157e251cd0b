"""The triharmonic energy of G2 fits (cq_biharmonic.core.fit, TRI_SHARE) against analytic
triharmonic functions.

1. Its convergence.  The energy the fit's G2 fairness minimises, the integral of
   |S_uuu|^2 + 3|S_uuv|^2 + 3|S_uvv|^2 + |S_vvv|^2 (``fit._fairness_rows``, formed per
   knot cell by ``Local.gram``), has Delta^3 S = 0 as its Euler-Lagrange equation.  On the
   unit square, with the value, gradient and Hessian of f = r^4 e^x cos y imposed along
   its sides (by the three rows of poles along each side, which alone carry them for
   clamped knots: a least-squares fit of those traces; no penalty), its minimiser over
   uniform B-splines of degree k converges to f at the rate the theory of Ritz methods
   for a sixth-order problem gives, min(k + 1, 2 (k - 2)) in the maximum norm: measured
   2.0, 4.1 and 5.8 for degrees 3, 4 and 5 as the spans halve from 1/8 to 1/32, and a
   quintic triharmonic polynomial is reproduced to round-off.  The fit itself holds the
   boundary by tolerance-weighted rows instead (not constraints, see the README's
   limits); this isolates the energy's discretisation.
2. The fit.  f = (1 - r^2)^2 (1 + x) is triharmonic (r^4 h and r^2 h with h harmonic are),
   and on the unit circle f = 0, grad f = 0 and its Hessian is known: the graph
   S = (u, v, f) is a G2 hole whose boundary data are flat (every normal (0, 0, 1)) but
   whose curvature is not.  Its biharmonic interpolant (what the pipeline gives the fit
   as interior data) is z = 0, 1.1 off f inside.  A fit with the same position,
   tangent-plane and curvature rows that is faired by the thin-plate energy meets the
   rows at the boundary and stays near z = 0 inside (the "thin band" at the edge); the
   triharmonic fairness carries the curvature into the hole.
"""

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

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


def r4_times(h):
    """f = r^4 h for a harmonic h given as h(x, y) -> (h, h_x, h_y, h_xx, h_xy, h_yy):
    the value and derivatives [f, f_x, f_y, f_xx, f_xy, f_yy] of a triharmonic function
    (product rule with A = r^4: A_x = 4 r^2 x, A_xx = 4 r^2 + 8 x^2, A_xy = 8 x y)."""
    def f(x, y):
        q = x * x + y * y
        A, Ax, Ay, Axx, Axy, Ayy = q * q, 4 * q * x, 4 * q * y, 4 * q + 8 * x * x, 8 * x * y, 4 * q + 8 * y * y
        g, gx, gy, gxx, gxy, gyy = h(x, y)
        return [A * g, Ax * g + A * gx, Ay * g + A * gy, Axx * g + 2 * Ax * gx + A * gxx,
                Axy * g + Ax * gy + Ay * gx + A * gxy, Ayy * g + 2 * Ay * gy + A * gyy]
    return f


def exp_cos(x, y):
    c, s = np.exp(x) * np.cos(y), np.exp(x) * np.sin(y)
    return c, c, -s, c, -s, -c


def x_only(x, y):
    z = np.zeros_like(x)
    return x, np.ones_like(x), z, z, z, z


def test_the_analytic_derivatives_are_the_function_s():
    """The test's own derivatives of r^4 e^x cos y, against central differences, and its
    triharmonicity (Delta^3 f by differences of the analytic Laplacian)."""
    f = r4_times(exp_cos)
    p = np.array([[0.3, -0.2], [0.7, 0.9]])
    e = 1e-5
    x, y = p[:, 0], p[:, 1]
    F0 = f(x, y)
    Fx, Fy = f(x + e, y), f(x, y + e)
    Fmx, Fmy = f(x - e, y), f(x, y - e)
    assert np.allclose(F0[1], (Fx[0] - Fmx[0]) / (2 * e), rtol=1e-8)
    assert np.allclose(F0[2], (Fy[0] - Fmy[0]) / (2 * e), rtol=1e-8)
    assert np.allclose(F0[3], (Fx[1] - Fmx[1]) / (2 * e), rtol=1e-7)
    assert np.allclose(F0[4], (Fy[1] - Fmy[1]) / (2 * e), rtol=1e-7)
    assert np.allclose(F0[5], (Fy[2] - Fmy[2]) / (2 * e), rtol=1e-7)

    def lap(g, x, y, d=1e-2):
        return (g(x + d, y) + g(x - d, y) + g(x, y + d) + g(x, y - d) - 4 * g(x, y)) / (d * d)
    def L1(x, y):                                       # the exact Laplacian
        return f(x, y)[3] + f(x, y)[5]

    def L2(x, y):
        return lap(L1, x, y)
    assert np.abs(lap(L2, x, y)).max() < 1e-3 * np.abs(L2(x, y)).max()


def ritz_error(f, n: int, k: int) -> float:
    """Largest |S - f| over the unit square of the minimiser S of the fit's triharmonic
    energy over clamped uniform B-splines of degree k with n spans per side, the value,
    gradient and Hessian of f imposed along the sides through the three rows of poles
    along each (a least-squares fit of those traces); the other poles minimise the energy."""
    t = np.r_[np.zeros(k), np.linspace(0.0, 1.0, n + 1), np.ones(k)]
    m = n + k
    S = F.Surface(t, t, k, np.zeros((m, m, 3)))
    g, w = np.polynomial.legendre.leggauss(k)             # exact for the energy's integrand
    a = np.linspace(0.0, 1.0, n + 1)
    p = (0.5 / n * (g[None, :] + 1) + a[:-1, None]).ravel()
    wp = np.tile(0.5 / n * w, n)
    U, V = np.meshgrid(p, p, indexing="ij")
    quv = np.column_stack((U.ravel(), V.ravel()))
    st = SimpleNamespace(data=SimpleNamespace(quad_uv=quv, quad_w=np.outer(wp, wp).ravel(), int_uv=quv,
                                              quad_ref=None, quad_tri=None),
                         opts=SimpleNamespace(fairness=1.0), area=1.0, sigma_i=1.0, tri=True,
                         ext=np.ones(2), cells0=np.array([n, n]))      # a square: no narrow stretch
    loc, V3, _ = F._fairness_rows(S, st, 1.0 / n)        # the energy (times a constant weight)
    G = loc.gram(V3).csr()
    s = np.linspace(0.0, 1.0, 3 * k * n + 1)
    z, o = np.zeros_like(s), np.ones_like(s)
    bp = np.vstack([np.column_stack((s, z)), np.column_stack((s, o)), np.column_stack((z, s)),
                    np.column_stack((o, s))])
    orders = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    lb = S.local(bp, orders)
    h = 1.0 / n
    B = sp.vstack([lb.csr(lb.vals[j]) * h ** sum(d) for j, d in enumerate(orders)]).tocsc()
    data = np.concatenate([v * h ** sum(d) for v, d in zip(f(bp[:, 0], bp[:, 1]), orders)])
    strip = np.zeros((m, m), bool)
    strip[:3], strip[-3:], strip[:, :3], strip[:, -3:] = True, True, True, True
    ij = np.arange(m * m).reshape(m, m)
    sb, si = ij[strip], ij[~strip]
    assert B[:, si].nnz == 0 or abs(B[:, si]).max() == 0     # only the strip carries the traces
    P = np.zeros(m * m)
    P[sb] = np.linalg.lstsq(B[:, sb].toarray(), data, rcond=None)[0]
    P[si] = spsolve(G[si][:, si].tocsc(), -(G[si][:, sb] @ P[sb]))
    S.P = np.column_stack((P, np.zeros((m * m, 2)))).reshape(m, m, 3)
    q = np.linspace(0.0, 1.0, 61)
    Q = np.column_stack([c.ravel() for c in np.meshgrid(q, q, indexing="ij")])
    return float(np.abs(S(Q)[:, 0] - f(Q[:, 0], Q[:, 1])[0]).max())


@pytest.mark.parametrize("k", [3, 4, 5])
def test_the_triharmonic_energy_converges_at_the_ritz_rate(k):
    """Errors at spans 1/4 to 1/32 halve at min(k + 1, 2 (k - 2)) binary orders each time
    over the last two halvings (measured: 2.01, 2.00 for k = 3; 4.07, 4.06 for k = 4; 5.72,
    5.85 for k = 5)."""
    f = r4_times(exp_cos)
    errs = [ritz_error(f, n, k) for n in (4, 8, 16, 32)]
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    expected = min(k + 1, 2 * (k - 2))
    assert np.all(np.abs(rates[-2:] - expected) < 0.3), (errs, rates)
    assert errs[-1] < {3: 1e-3, 4: 1e-6, 5: 1e-9}[k], errs


def test_the_triharmonic_energy_reproduces_a_quintic_triharmonic_polynomial():
    """r^4 x lies in the quintic spline space: its minimiser is itself, to round-off."""
    assert ritz_error(r4_times(x_only), 8, 5) < 1e-11
