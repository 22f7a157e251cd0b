"""Unit tests of stages that had none: the fit (core.fit), the domain (core.domain), the
loops (occt.loops) and the edge ribbons (occt.ribbons), each against something
independent of the code under test: exact polynomials and surfaces, isometries, OCCT's
own evaluations."""
import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
from OCP.TopAbs import TopAbs_FACE

from cq_biharmonic import FillError
from cq_biharmonic.core import domain
from cq_biharmonic.core import fit as _fit
from cq_biharmonic.core.fit import FitData, FitOptions, Surface, basis, fit_surface, interpolate_curve, knot_vector
from cq_biharmonic.occt.compat import shapes

# -- fit -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("k", [3, 5])
def test_interpolate_curve_reproduces_polynomials_of_its_degree(k):
    x = np.sort(np.random.default_rng(1).uniform(0, 2, 12))
    x[0], x[-1] = 0.0, 2.0
    P = np.column_stack([x ** k - 2 * x ** 2 + 1, np.sin(0 * x) + x])
    c = interpolate_curve(x, P, k=k)
    t = np.linspace(0, 2, 101)
    np.testing.assert_allclose(c(t), np.column_stack([t ** k - 2 * t ** 2 + 1, t]), atol=1e-9)
    np.testing.assert_allclose(c(t, 1)[:, 0], k * t ** (k - 1) - 4 * t, atol=1e-7)


def test_basis_is_a_partition_of_unity_and_knot_breaks_lower_continuity():
    t = knot_vector(np.linspace(0, 1, 6), 3, breaks=np.array([0.4]))
    assert np.count_nonzero(np.isclose(t, 0.4)) == 2             # multiplicity k - 1: C1 there
    x = np.linspace(0, 1, 57)
    np.testing.assert_allclose(np.asarray(basis(x, t, 3).sum(axis=1)).ravel(), 1.0, atol=1e-14)


def _disc_data(f, grad, m: int = 400):
    """FitData of the surface z = f(u, v) over the unit disc: m boundary samples with
    their tangent planes (grad(u, v) -> (f_u, f_v)), check points halfway between them,
    and 800 random interior points; also returns the interior points."""
    a = 2 * np.pi * np.arange(m) / m
    b = np.column_stack([np.cos(a), np.sin(a)])
    c = np.column_stack([np.cos(a + np.pi / m), np.sin(a + np.pi / m)])
    rng = np.random.default_rng(2)
    r, th = np.sqrt(rng.uniform(0, 0.9, 800)), rng.uniform(0, 2 * np.pi, 800)
    inner = np.column_stack([r * np.cos(th), r * np.sin(th)])
    return _graph_data(f, grad, b, c, inner), inner


def _graph_data(f, grad, b: np.ndarray, c: np.ndarray, inner: np.ndarray) -> FitData:
    """FitData of the surface z = f(u, v) (grad(u, v) -> (f_u, f_v)) at boundary samples b,
    check points c (with their tangent planes) and interior points inner, all (#,2)."""
    def pts(uv):
        return np.column_stack([uv, f(uv[:, 0], uv[:, 1])])

    def normals(uv):
        gu, gv = grad(uv[:, 0], uv[:, 1])
        n = np.column_stack([-gu, -gv, np.ones(len(uv))])
        return n / np.linalg.norm(n, axis=1, keepdims=True)
    return FitData(b, pts(b), normals(b), inner, pts(inner), c, pts(c), normals(c))


def test_fit_surface_recovers_a_smooth_surface_with_its_tangent_planes():
    """Boundary positions and tangent planes of z = f(u, v) = 0.3 (u^2 - v^2) + 0.1 u v^2 on
    the unit disc, interior points of the same surface: the fit meets the tolerances at
    its check points and lies on f inside (a bicubic reproduces f up to the knot spacing)."""
    f = lambda u, v: 0.3 * (u * u - v * v) + 0.1 * u * v * v          # noqa: E731
    data, inner = _disc_data(f, lambda u, v: (0.6 * u + 0.1 * v * v, -0.6 * v + 0.2 * u * v))
    S, rep = fit_surface(data, FitOptions(1e-6, 0.01))
    assert rep.gap <= 1e-6 and rep.angle_deg <= 0.01, rep
    # inside, the fitted points lie near the surface: the interior data are held loosely
    # (to 1e-2 of the domain's size, against the fairness energy), so within 1e-4 of the
    # size of 2 (measured 1.7e-4), while the boundary rows hold to 1e-6
    X = S(inner[:200] * 0.95)
    assert np.abs(X[:, 2] - f(X[:, 0], X[:, 1])).max() < 3e-4


def _sparse_disc(m: int, along: bool):
    """:func:`_disc_data` of z = 0.3 (u^2 - v^2) + 0.1 u v^2 from m boundary samples, with
    (if ``along``) the boundary's derivative along it (FitData.bnd_tau and bnd_T); also
    the check points' exact 3D points."""
    def f(u, v):
        return 0.3 * (u * u - v * v) + 0.1 * u * v * v

    def grad(u, v):
        return 0.6 * u + 0.1 * v * v, -0.6 * v + 0.2 * u * v
    data, _ = _disc_data(f, grad, m)
    b = data.bnd_uv
    tau = np.column_stack([-b[:, 1], b[:, 0]])            # the boundary's unit direction, |dp/da| = 1
    gu, gv = grad(b[:, 0], b[:, 1])
    T = np.column_stack([tau, gu * tau[:, 0] + gv * tau[:, 1]])      # d/da of the 3D boundary
    if along:
        data = replace(data, bnd_tau=tau, bnd_T=T)
    return data, data.chk_X.copy()


@pytest.mark.parametrize("m", [60, 100])
def test_the_fit_holds_its_pace_along_the_boundary_between_samples(m):
    """Positions and tangent planes at m samples round the disc pin the fit there, not
    between them, where it slides along the boundary; with the rows along it (the
    boundary's derivative, fit.ALONG) the check points halfway between the samples are
    at least 8 times closer (measured: 5.3e-5 to 4.4e-6 at 60 samples, 3.9e-5 to 5.1e-7
    at 100, on 26 spans).  Where the samples are sparser than the spans (30 on 60 spans)
    the rows are weighed down and do no harm (at full weight they left the check points
    2e-2 off instead of 5e-4)."""
    opts = FitOptions(1e-6, 0.01, cells=26, max_refinements=0)
    gaps = []
    for along in (False, True):
        data, Xc = _sparse_disc(m, along)
        S, rep = fit_surface(data, opts)
        gaps.append(float(np.linalg.norm(S(data.chk_uv) - Xc, axis=1).max()))
        assert abs(gaps[-1] - rep.gap) < 1e-9        # the report's gap is at the same points
    assert gaps[1] < gaps[0] / 8.0, gaps
    sparse = []
    for along in (False, True):
        data, Xc = _sparse_disc(30, along)
        S, _ = fit_surface(data, replace(opts, cells=60))
        sparse.append(float(np.linalg.norm(S(data.chk_uv) - Xc, axis=1).max()))
    assert sparse[1] < 1.5 * sparse[0], sparse


def _strip_data(f, grad, L: float = 60.0, W: float = 6.0, per: int = 8):
    """FitData of z = f(u, v) over the rectangle [0, L] x [0, W], as a rectangle domain
    lays a strip: ``per`` boundary samples per unit length along its four sides with their
    tangent planes, check points halfway between them, 1500 random interior points."""
    sides = []
    for (x0, y0), (x1, y1) in (((0, 0), (L, 0)), ((L, 0), (L, W)), ((L, W), (0, W)), ((0, W), (0, 0))):
        n = int(per * math.hypot(x1 - x0, y1 - y0))
        t = np.arange(n) / n
        sides.append(np.column_stack([x0 + (x1 - x0) * t, y0 + (y1 - y0) * t]))
    b = np.vstack(sides)
    c = 0.5 * (b + np.roll(b, -1, axis=0))
    rng = np.random.default_rng(1)
    inner = np.column_stack([rng.uniform(0.2, L - 0.2, 1500), rng.uniform(0.2, W - 0.2, 1500)])
    return _graph_data(f, grad, b, c, inner)


def test_a_rectangle_domain_is_fitted_on_its_own_box(monkeypatch):
    """z = 2 sin(u / 2) + 0.05 v^2 over a strip 60 x 6 laid as a rectangle domain: its
    sides are the surface's clamped ends (fit.BOX_SIDE_TOL), the misses along them halve
    only the spans along them, and the fit meets the tolerances at the check points
    (measured against f: 8.7e-7) with 10 spans across.  Padded into a larger box as any
    other domain (BOX_SIDE_TOL < 0), refining across too, it misses (2.3e-5)."""
    data = _strip_data(lambda u, v: 2.0 * np.sin(u / 2.0) + 0.05 * v * v,
                       lambda u, v: (np.cos(u / 2.0), 0.1 * v))
    opts = FitOptions(1e-6, 0.01)
    S, rep = fit_surface(data, opts)
    n = S.normals(data.chk_uv)
    assert np.linalg.norm(S(data.chk_uv) - data.chk_X, axis=1).max() <= 1e-6
    assert np.degrees(np.arccos(np.clip((n * data.chk_N).sum(1), -1, 1))).max() <= 0.01
    assert rep.cells[1] <= 12, rep
    monkeypatch.setattr(_fit, "BOX_SIDE_TOL", -1.0)
    S, rep = fit_surface(data, opts)
    assert np.linalg.norm(S(data.chk_uv) - data.chk_X, axis=1).max() > 5e-6, rep


def test_a_fit_converging_fast_takes_the_rounds_it_needs(monkeypatch):
    """The strip of test_a_rectangle_domain_is_fitted_on_its_own_box with one refinement
    allowed: on its own box its first halving cuts its gap from 8e-3 to 3.9e-4, fast
    enough to land in the rounds fit.CONVERGING allows, and it meets the tolerances in one
    more (8.7e-7, measured against f); without them it misses (3.9e-4).  Padded (a domain
    of any other shape) the rounds are not taken."""
    data = _strip_data(lambda u, v: 2.0 * np.sin(u / 2.0) + 0.05 * v * v,
                       lambda u, v: (np.cos(u / 2.0), 0.1 * v))
    opts = FitOptions(1e-6, 0.01, max_refinements=1)
    S, rep = fit_surface(data, opts)
    assert rep.refinements == 2, rep
    n = S.normals(data.chk_uv)
    assert np.linalg.norm(S(data.chk_uv) - data.chk_X, axis=1).max() <= 1e-6
    assert np.degrees(np.arccos(np.clip((n * data.chk_N).sum(1), -1, 1))).max() <= 0.01
    monkeypatch.setattr(_fit, "CONVERGING_ROUNDS", 0)
    S, rep = fit_surface(data, opts)
    assert rep.refinements <= 1 and rep.gap > 1e-4, rep
    monkeypatch.setattr(_fit, "CONVERGING_ROUNDS", 2)
    monkeypatch.setattr(_fit, "BOX_SIDE_TOL", -1.0)
    S, rep = fit_surface(data, opts)
    assert rep.refinements <= 1, rep


def _coarse_disc_mesh():
    """FitData of z = f(u, v) = 0.3 (u^2 - v^2) + 0.1 u v^2 on the unit disc as a patch gives
    it: 400 boundary samples with their tangent planes, check points between them, the
    vertices of a coarse mesh (rings 0.2 apart) as interior data and its triangles as the
    fairness quadrature (FitData.quad_tri); also returns f's second derivatives as a
    function of the domain points (3, #p, 3) and 2000 points inside."""
    from scipy.spatial import Delaunay

    def f(u, v):
        return 0.3 * (u * u - v * v) + 0.1 * u * v * v

    def grad(u, v):
        return 0.6 * u + 0.1 * v * v, -0.6 * v + 0.2 * u * v

    def second(P):
        z = np.zeros(len(P))
        return np.stack([np.column_stack([z, z, 0.6 + z]), np.column_stack([z, z, 0.2 * P[:, 1]]),
                         np.column_stack([z, z, -0.6 + 0.2 * P[:, 0]])])
    m = 400
    a = 2 * np.pi * np.arange(m) / m
    b = np.column_stack([np.cos(a), np.sin(a)])
    c = np.column_stack([np.cos(a + np.pi / m), np.sin(a + np.pi / m)])
    rings = [np.zeros((1, 2))]
    for r in np.arange(0.2, 0.99, 0.2):
        t = 2 * np.pi * np.arange(int(2 * np.pi * r / 0.2)) / int(2 * np.pi * r / 0.2)
        rings.append(np.column_stack([r * np.cos(t), r * np.sin(t)]))
    inner = np.vstack(rings)
    t = 2 * np.pi * np.arange(32) / 32
    V = np.vstack([inner, np.column_stack([np.cos(t), np.sin(t)])])
    T = V[Delaunay(V).simplices]
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    data = replace(_graph_data(f, grad, b, c, inner), quad_uv=T.mean(axis=1), quad_w=area, quad_tri=T)
    rng = np.random.default_rng(0)
    r, th = np.sqrt(rng.uniform(0, 0.8, 2000)), rng.uniform(0, 2 * np.pi, 2000)
    return data, second, np.column_stack([r * np.cos(th), r * np.sin(th)])


def test_the_fairness_quadrature_follows_knot_spans_finer_than_the_mesh(monkeypatch):
    """The fairness energy is integrated at the mesh triangles' centroids; on knot spans
    a quarter of the triangles' size most knot cells hold none, and there the fit is
    free: fitted on 40 spans across the coarse disc mesh (rings 0.2 apart), its curvature
    S_uu is off f's (0.6) by up to 5.5 (ripples) with the centroids alone, and within 0.3
    with the triangles split where the spans are finer (fit.QUAD_PER_SPAN; measured 0.12,
    as on 10 spans, the thin-plate energy's pull towards a plane).  With f's own second
    derivatives as the reference (FitData.quad_ref, quad_ref_at) that pull is gone: within
    0.01 (0.0024; the centroids alone 0.12).  On spans as coarse as the triangles the
    quadrature is the centroids themselves."""
    data, second, q = _coarse_disc_mesh()
    opts = FitOptions(1e-6, 0.01, cells=40, turning=False, max_refinements=0)

    def uu_error(d):
        S, rep = fit_surface(d, opts)
        assert rep.gap <= 1e-6, rep
        return float(np.abs(S(q, 2, 0)[:, 2] - 0.6).max())
    with_ref = replace(data, quad_ref=second(data.quad_uv), quad_ref_at=second)
    split = uu_error(data), uu_error(with_ref)
    assert split[0] < 0.3 and split[1] < 0.01, split
    st = _fit._setup(data, replace(opts, cells=5))
    uv, w, _ = _fit._quadrature(st, *st.t_start)
    assert uv is st.data.quad_uv and w is st.data.quad_w
    st = _fit._setup(with_ref, opts)
    uv, w, ref = _fit._quadrature(st, *st.t_start)
    assert len(uv) > 4 * len(data.quad_uv) and math.isclose(w.sum(), data.quad_w.sum(), rel_tol=1e-12)
    np.testing.assert_allclose(ref, second(uv), atol=1e-15)
    monkeypatch.setattr(_fit, "QUAD_MAX_SPLIT", 0)
    centroids = uu_error(data), uu_error(with_ref)
    assert centroids[0] > 2.0 and centroids[1] > 0.05, centroids


def _spd_on_grid(nu, nv, seed=3):
    """A random symmetric positive definite (3n, 3n) matrix on the fit's interleaved unknowns
    with the fit's sparsity: poles within 3 of each other in u and v coupled, x, y, z too."""
    rng = np.random.default_rng(seed)
    iu, iv = np.divmod(np.arange(nu * nv), nv)
    near = (np.abs(iu[:, None] - iu[None, :]) <= 3) & (np.abs(iv[:, None] - iv[None, :]) <= 3)
    A = np.kron(near * rng.uniform(-1, 1, (nu * nv, nu * nv)), np.ones((3, 3)))
    A = A + A.T
    return sp.csr_matrix(A + np.diag(np.abs(A).sum(1) + 1.0))


@pytest.mark.parametrize("grid", [(9, 4), (4, 9)])
def test_banded_solve_renumbers_a_tall_grid_without_changing_the_solution(grid):
    """The fit's banded Cholesky renumbers the poles along the shorter side of the grid
    (the band then follows it); the solution is the one of a direct sparse solve."""
    K = _spd_on_grid(*grid)
    rhs = np.random.default_rng(4).normal(size=(K.shape[0] // 3, 3))
    x = _fit._factor(K, grid)(rhs)
    np.testing.assert_allclose(x.ravel(), spla.spsolve(K.tocsc(), rhs.ravel()), rtol=1e-10, atol=1e-12)


def test_thin_plate_gram_is_the_quadrature_of_the_energy():
    """P^T T P is the thin-plate energy of the surface over its parameter box: against a
    fine midpoint rule of |S_uu|^2 + 2 |S_uv|^2 + |S_vv|^2 for random poles, on knots with
    a double (break) knot."""
    tu = knot_vector(np.linspace(0, 2, 7), 3)
    tv = knot_vector(np.r_[np.linspace(0, 1, 5), 0.3], 3, breaks=np.array([0.3]))
    nu, nv = len(tu) - 4, len(tv) - 4
    P = np.random.default_rng(5).normal(size=(nu, nv, 3))
    S = Surface(tu, tv, 3, P)
    T = _fit._thin_plate_gram(S)
    energy = sum(float(P[:, :, c].ravel() @ (T @ P[:, :, c].ravel())) for c in range(3))
    m = 400
    u, v = np.meshgrid((np.arange(m) + 0.5) * 2 / m, (np.arange(m) + 0.5) / m, indexing="ij")
    uv = np.column_stack([u.ravel(), v.ravel()])
    dens = (S(uv, 2, 0) ** 2).sum(1) + 2 * (S(uv, 1, 1) ** 2).sum(1) + (S(uv, 0, 2) ** 2).sum(1)
    assert energy == pytest.approx(dens.mean() * 2.0, rel=1e-3)


@pytest.mark.parametrize("k", [3, 5])
def test_cellwise_gram_is_the_sparse_product_of_the_rows(k):
    """Local.gram (per knot cell, in the grid's offset form) gives R^T R of the rows as a
    sparse product of the design matrices does: plain rows (several per point, weighted,
    many points in one cell, a subset of the points) and rows coupled by normals
    (N . S_u on the interleaved unknowns); a canonical CSR matrix."""
    rng = np.random.default_rng(11)
    tu = knot_vector(np.linspace(0, 2, 6), k)
    tv = knot_vector(np.r_[np.linspace(0, 1, 8), 0.31], k, breaks=np.array([0.31]))
    nu, nv = len(tu) - k - 1, len(tv) - k - 1
    S = Surface(tu, tv, k, np.zeros((nu, nv, 3)))
    uv = np.vstack((rng.uniform((0, 0), (2, 1), (300, 2)), rng.uniform((0.1, 0.1), (0.2, 0.15), (90, 2))))
    loc = S.local(uv, [(0, 0), (2, 0), (1, 1)])
    w = rng.uniform(0.5, 2.0, len(uv))
    V = np.stack([w[:, None] * v for v in loc.vals], 1)
    R = sp.vstack([loc.csr(V[:, i]) for i in range(3)])
    G = loc.gram(V).csr()
    assert G.has_canonical_format
    np.testing.assert_allclose(G.toarray(), (R.T @ R).toarray(), rtol=1e-12, atol=1e-12)
    sel = rng.uniform(size=len(uv)) < 0.6
    N = rng.normal(size=(int(sel.sum()), 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    Vs = np.stack((loc.vals[1][sel], loc.vals[2][sel]), 1)
    part = _fit.Local(loc.fu[sel], loc.fv[sel], k, loc.shape, [])
    T = sp.vstack([_fit._normal_rows(part.csr(Vs[:, i]), N) for i in range(2)])
    G3 = loc.gram(Vs, N=N, sel=sel).csr()
    np.testing.assert_allclose(G3.toarray(), (T.T @ T).toarray(), rtol=1e-12, atol=1e-12)
    none = np.zeros(len(uv), bool)           # no rows at all (a G0 hole's tangent rows)
    assert not loc.gram(Vs[:0], N=N[:0], sel=none).csr().toarray().any()
    r = rng.normal(size=(len(uv), 3, 3))
    np.testing.assert_allclose(loc.scatter(V, r), sum(loc.csr(V[:, i]).T @ r[:, i] for i in range(3)), atol=1e-12)


@pytest.mark.parametrize("grid", [(9, 6), (5, 11)])
def test_banded_normal_equations_multiply_and_solve_as_their_sparse_matrix(grid):
    """Banded (offset form, plus far entries): its product with a vector, its CSR matrix
    and _factor's solve agree with a direct sparse solve, in both renumberings."""
    rng = np.random.default_rng(12)
    k = 3
    nu, nv = grid
    tu = knot_vector(np.linspace(0, 1, nu - k + 1), k)
    tv = knot_vector(np.linspace(0, 1, nv - k + 1), k)
    S = Surface(tu, tv, k, np.zeros((nu, nv, 3)))
    uv = rng.uniform(0, 1, (400, 2))
    loc = S.local(uv, [(0, 0), (1, 0)])
    N = rng.normal(size=(len(uv), 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    K = loc.gram(loc.vals[0][:, None, :]).kron3() + loc.gram(loc.vals[1][:, None, :], N=N) * 10.0
    i3 = np.arange(3)
    eye = np.zeros_like(K.O)
    eye[:, :, i3, k, k, i3] = 1e-3
    K = K + _fit.Banded(eye)
    x = rng.normal(size=3 * nu * nv)
    M = K.csr()
    np.testing.assert_allclose(K.matvec(x), M @ x, rtol=1e-12, atol=1e-12)
    rhs = rng.normal(size=(nu * nv, 3))
    np.testing.assert_allclose(_fit._factor(K)(rhs).ravel(), spla.spsolve(M.tocsc(), rhs.ravel()),
                               rtol=1e-8, atol=1e-10)
    far = sp.csr_matrix(([0.5, 0.5], ([0, 3 * nu * nv - 1], [3 * nu * nv - 1, 0])), shape=M.shape)
    K2 = K + _fit.Banded(np.zeros_like(K.O), far)
    M2 = K2.csr()
    np.testing.assert_allclose(K2.matvec(x), M2 @ x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(_fit._factor(K2)(rhs).ravel(), spla.spsolve(M2.tocsc(), rhs.ravel()),
                               rtol=1e-8, atol=1e-10)


def test_nearest_distance_and_its_strip_filter():
    rng = np.random.default_rng(6)
    P, Q = rng.uniform(0, 1, (300, 2)), rng.uniform(0, 1, (700, 2))
    d = _fit._nearest_distance(P, Q)
    np.testing.assert_allclose(d, np.sqrt(((P[:, None] - Q[None]) ** 2).sum(-1)).min(1))
    assert np.isinf(_fit._nearest_distance(P, Q[:0])).all()
    line = np.column_stack([np.full(50, 0.4), np.linspace(0, 1, 50)])
    near = _fit._near_line(Q, 0, 0.4, 0.1)          # the only points that can be within 0.1
    full = _fit._nearest_distance(line, Q)
    part = _fit._nearest_distance(line, near)
    assert np.array_equal(full < 0.1, part < 0.1) and np.allclose(full[full < 0.1], part[full < 0.1])


def _wave(u, v):
    return 0.05 * (u * u + v * v) ** 4 * np.cos(12 * np.arctan2(v, u))


def _wave_disc():
    e = 1e-6
    f = _wave
    data, _ = _disc_data(f, lambda u, v: ((f(u + e, v) - f(u - e, v)) / (2 * e), (f(u, v + e) - f(u, v - e)) / (2 * e)))
    return data


def _boundary_gap(S) -> float:
    """Largest distance from z = _wave on the unit circle (4000 points, ten times the
    samples) to the surface at the same parameters."""
    a = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    uv = np.column_stack([np.cos(a), np.sin(a)])
    X = np.column_stack([uv, _wave(uv[:, 0], uv[:, 1])])
    return float(np.linalg.norm(S(uv) - X, axis=1).max())


def test_a_near_miss_is_fitted_again_at_the_higher_degree(monkeypatch):
    """The boundary of z = 0.05 r^8 cos 12 theta waves faster than bicubic spans follow:
    the bicubic fit refines and still misses the gap (3.0e-6 at its check points); a fit
    within RETRY_BELOW of its tolerances is fitted again at ALT_DEGREE, and the quartic one
    meets them on its starting spans, measured here at ten times the samples against the
    function itself."""
    data = _wave_disc()
    opts = FitOptions(1e-6, 0.01, max_refinements=4)
    monkeypatch.setattr(_fit, "ALT_DEGREE", 3)
    cubic, rep3 = fit_surface(data, opts)
    monkeypatch.undo()
    S, rep = fit_surface(data, opts)
    assert cubic.k == 3 and 1e-6 < rep3.gap <= _fit.RETRY_BELOW * 1e-6
    assert _boundary_gap(cubic) > 2e-6                     # measured 3.0e-6
    assert S.k == _fit.ALT_DEGREE == 4
    assert rep.gap <= 1e-6 and rep.angle_deg <= 0.01, rep
    assert _boundary_gap(S) <= 1e-6                         # measured 7.0e-7
    assert S.P.shape[0] * S.P.shape[1] < cubic.P.shape[0] * cubic.P.shape[1]


def test_refinement_stops_at_the_pole_budget(monkeypatch):
    """No refinement beyond MAX_POLES control points: on a surface whose boundary waves
    (z = 0.05 r^8 cos 12 theta on the unit disc) the starting knots cannot follow, the fit
    refines to 52 x 51 poles unbudgeted; with a budget of 1200 it keeps the 29 x 29 it
    started with and reports the miss (bicubic only: the quartic retry of a near miss,
    ALT_DEGREE, meets the tolerances on its starting spans, see the next test)."""
    monkeypatch.setattr(_fit, "ALT_DEGREE", 3)
    data = _wave_disc()
    opts = FitOptions(1e-6, 0.01, max_refinements=4)
    free, _ = fit_surface(data, opts)
    assert free.P.shape[0] * free.P.shape[1] > 1200
    monkeypatch.setattr(_fit, "MAX_POLES", 1200)
    S, rep = fit_surface(data, opts)
    assert S.P.shape[0] * S.P.shape[1] <= 1200
    assert rep.gap > 1e-6 or rep.angle_deg > 0.01            # the miss is reported, not hidden


def test_a_fit_whose_data_disagree_is_not_refitted_with_tighter_margins(monkeypatch):
    """Normals tilted 20 degrees towards the boundary's own direction (no surface through
    the boundary has such a tangent plane: it must hold the curve's tangent): the fit
    misses by far more than RETRY_BELOW times the tolerance, so the second pair of MARGINS
    (tighter positions, for near misses) is not tried."""
    a = 2 * np.pi * np.arange(200) / 200
    b = np.column_stack([np.cos(a), np.sin(a)])
    X = np.column_stack([b, np.zeros(200)])
    t = np.radians(20.0)
    tangent = np.column_stack([-b[:, 1], b[:, 0]])
    N = np.column_stack([np.sin(t) * tangent, np.full(200, np.cos(t))])
    inner = 0.5 * b[::4]
    data = FitData(b, X, N, inner, np.column_stack([inner, np.zeros(len(inner))]), b, X, N)
    passes = []
    refine = _fit._refine
    monkeypatch.setattr(_fit, "_refine", lambda st, m, *a: passes.append(m) or refine(st, m, *a))
    _, rep = fit_surface(data, FitOptions(1e-6, 0.01))
    assert rep.angle_deg > _fit.RETRY_BELOW * 0.01
    assert passes == [_fit.MARGINS[0]]


def test_between_fits_tied_in_their_worst_figure_the_better_other_one_is_kept(monkeypatch):
    """Where one figure cannot improve (a corner's angle the data force), the refinements
    tie on it; the fit kept is the one with the smaller gap, not the first: here the
    measured figures are scripted per round (angle 2.6 times its tolerance in every
    round, gap 1.2, 0.2 and 0.9 times), and the report is the second round's."""
    f = lambda u, v: 0.1 * u * v          # noqa: E731
    data, _ = _disc_data(f, lambda u, v: (0.1 * v, 0.1 * u))
    rounds = iter([(1.2, 2.6), (0.2, 2.6), (0.9, 2.61)] + [(0.9, 2.61)] * 20)
    real = _fit._measure

    def scripted(st, A, S):
        gaps, angs = real(st, A, S)
        g, a = next(rounds)
        return np.full_like(gaps, g * st.opts.gap_tol), np.full_like(angs, a * st.opts.angle_tol_deg)
    monkeypatch.setattr(_fit, "_measure", scripted)
    monkeypatch.setattr(_fit, "MARGINS", _fit.MARGINS[:1])
    _, rep = fit_surface(data, FitOptions(1e-6, 0.01, max_refinements=2))
    assert rep.gap == pytest.approx(0.2e-6) and rep.refinements == 1


# -- domain --------------------------------------------------------------------------------------


def _ellipse_loop(n=60, z=0.0, tilt=0.0):
    a = 2 * np.pi * np.arange(n) / n
    X = np.column_stack([2 * np.cos(a), np.sin(a), z + tilt * np.cos(a)])
    N = np.tile([0.0, 0.0, 1.0], (n, 1))
    return X, N


def test_a_planar_loop_is_projected_isometrically():
    """A planar loop's domain is the loop itself up to a rigid motion: pairwise distances kept."""
    X, N = _ellipse_loop()
    R = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    d = domain.flatten([X @ R.T + [1, 2, 3]], [N @ R.T], "project")
    P = d.loops[0]
    D3 = np.linalg.norm(X[:, None] - X[None], axis=2)
    D2 = np.linalg.norm(P[:, None] - P[None], axis=2)
    assert d.method == "project" and np.abs(D3 - D2).max() < 1e-9
    assert domain.signed_area(P) > 0                                 # outer loop counter-clockwise


def test_development_keeps_chord_lengths():
    X, N = _ellipse_loop(tilt=0.8)
    d = domain.flatten([X], [N], "develop")
    P = d.loops[0]
    chord3 = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
    chord2 = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    assert d.method == "develop"
    np.testing.assert_allclose(chord2, chord3, rtol=0.05)


def test_domain_check_names_what_is_wrong():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    bow = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [0, 1], [2, 5], [0, 3.0]])   # a loop through its own side
    assert domain.check([sq]) is None
    assert "crosses itself" in domain.check([bow])
    assert "not counter-clockwise" in domain.check([sq[::-1]])
    assert "not inside" in domain.check([sq, (sq[::-1] + 5.0)])
    with pytest.raises(FillError, match="domain method"):
        domain.flatten([np.zeros((3, 3))], [np.zeros((3, 3))], "nope")


def _strip_loop(n_long=80, n_short=8, length=30.0, width=1.0, turn=np.pi / 2):
    """A strip of a cylinder of radius width / turn (its normal turning ``turn`` across it)
    along z, 0 <= z <= length, traversed with the strip on the left seen from outside:
    (#m,3) samples, their normals and the four corner indices."""
    r = width / turn
    def at(phi, z):
        return np.array([r * np.cos(phi), r * np.sin(phi), z]), np.array([np.cos(phi), np.sin(phi), 0.0])
    pts = ([at(0.0, z) for z in np.linspace(0, length, n_long, endpoint=False)]
           + [at(p, length) for p in np.linspace(0, turn, n_short, endpoint=False)]
           + [at(turn, z) for z in np.linspace(length, 0, n_long, endpoint=False)]
           + [at(p, 0.0) for p in np.linspace(turn, 0, n_short, endpoint=False)])
    X, N = (np.array(v) for v in zip(*pts))
    return X, N, [0, n_long, n_long + n_short, 2 * n_long + n_short]


def test_a_four_cornered_loop_is_laid_on_a_rectangle():
    """The rectangle domain: the corners on the corners of a box whose sides are the means
    of the opposite sides' lengths, each side's samples along it in proportion to their
    chord length, counter-clockwise and simple (the map is one to one)."""
    X, N, corners = _strip_loop()
    d = domain.flatten([X], [N], "rectangle", [corners])
    P = d.loops[0]
    seg = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
    sides = [seg[a:b].sum() for a, b in zip(corners, corners[1:] + [len(X)])]
    W, H = 0.5 * (sides[0] + sides[2]), 0.5 * (sides[1] + sides[3])
    np.testing.assert_allclose(P[corners], [[0, 0], [W, 0], [W, H], [0, H]], atol=1e-12)
    run = np.cumsum(np.concatenate(([0.0], seg[:corners[1] - 1])))       # side 0 by chord length
    np.testing.assert_allclose(P[:corners[1], 0], run / sides[0] * W, atol=1e-12)
    assert d.method == "rectangle" and domain.check([P]) is None and domain.signed_area(P) > 0
    assert d.plane is None


def _convex(P: np.ndarray) -> bool:
    """Whether the closed polygon P (#m,2) turns left (or runs straight) at every point."""
    a, b = np.roll(P, -1, axis=0) - P, P - np.roll(P, 1, axis=0)
    return bool(((b[:, 0] * a[:, 1] - b[:, 1] * a[:, 0]) >= -1e-12 * np.abs(P).max() ** 2).all())


def _crossing_loop(n: int = 240):
    """A closed 3D loop that neither projects nor develops without crossing itself: an
    epicycle (the point of a circle of radius 0.5 turning three times as fast round the
    unit circle), lifted by 0.3 sin t, its faces' normals all +z, three corners."""
    t = 2 * np.pi * np.arange(n) / n
    X = np.column_stack([np.cos(t) + 0.5 * np.cos(3 * t), np.sin(t) + 0.5 * np.sin(3 * t), 0.3 * np.sin(t)])
    return X, np.tile([0.0, 0.0, 1.0], (n, 1)), [0, n // 3, 2 * n // 3]


def test_any_loop_is_laid_on_a_convex_polygon():
    """The polygon domain: every sample on a circle of the loop's length by arc length or
    on the side between two corners (the corners on that circle), counter-clockwise, convex
    and so simple, whatever the loop does in 3D; with fewer than three corners the circle
    itself; auto takes it for the hole filler's loops (corners given) where the projection
    and the development cross themselves, and refuses such a loop without corners."""
    X, N, corners = _crossing_loop()
    for method in ("project", "develop"):
        with pytest.raises(FillError, match="cannot be mapped"):
            domain.flatten([X], [N], method)
    with pytest.raises(FillError, match="cannot be mapped"):
        domain.flatten([X], [N], "auto")
    d = domain.flatten([X], [N], "auto", [corners])
    P = d.loops[0]
    assert d.method == "polygon" and d.plane is None and not d.mirrored
    seg = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    L = cum[-1]
    R = L / (2 * np.pi)
    ang = 2 * np.pi * cum[corners] / L
    np.testing.assert_allclose(P[corners], R * np.column_stack([np.cos(ang), np.sin(ang)]), atol=1e-12)
    # side 0's samples along the chord from corner 0 to corner 1, by arc length
    a, b = corners[0], corners[1]
    run = (cum[a:b] - cum[a]) / (cum[b] - cum[a])
    np.testing.assert_allclose(P[a:b], P[a] + run[:, None] * (P[b] - P[a]), atol=1e-12)
    assert domain.check([P]) is None and domain.signed_area(P) > 0 and _convex(P)
    C = domain.flatten([X], [N], "polygon").loops[0]          # no corners: the circle
    np.testing.assert_allclose(np.linalg.norm(C, axis=1), R, rtol=1e-12)
    assert domain.check([C]) is None and domain.signed_area(C) > 0 and _convex(C)
    with pytest.raises(FillError, match="one loop"):
        domain.flatten([X, X[::-1] * 0.5], [N, N[::-1]], "polygon")


def test_auto_lays_a_steep_four_cornered_loop_on_a_rectangle():
    """auto: a strip whose normals turn 150 degrees across (no plane sees it at less than
    75 degrees) goes on the rectangle when its corners are given; without them (ribbon
    patches) it is projected as before; a loop of other than four corners cannot be a
    rectangle."""
    X, N, corners = _strip_loop(turn=np.radians(150))
    assert domain.flatten([X], [N], "auto", [corners]).method == "rectangle"
    assert domain.flatten([X], [N], "auto").method == "project"
    flat = _strip_loop(turn=np.radians(20))                  # nearly flat: projected
    assert domain.flatten([flat[0]], [flat[1]], "auto", [flat[2]]).method == "project"
    with pytest.raises(FillError, match="four corners"):
        domain.flatten([X], [N], "rectangle", [corners[:3]])


def test_starting_spans_follow_how_fast_the_boundary_normals_turn():
    """A strip 1 wide whose normal turns 90 degrees across gets at least one starting span
    per TURN_PER_SPAN of that turn across it (3 without the rule); along its length, where
    the normal does not turn, the usual CELLS; a flat disc keeps the usual grid."""
    X, N, corners = _strip_loop()
    P = domain.flatten([X], [N], "rectangle", [corners]).loops[0]
    e = np.full((0, 2), 0.0)
    data = FitData(P, X, N, e, np.zeros((0, 3)), e, np.zeros((0, 3)), np.zeros((0, 3)))
    st = _fit._setup(data, FitOptions(1e-6, 0.01))
    a = int(np.argmin(np.ptp(P, axis=0)))                 # the axis across the strip
    span = st.ext[a] / st.cells0[a]
    assert span * (np.pi / 2) / np.ptp(P[:, a]) <= _fit.TURN_PER_SPAN * 1.01 and st.cells0[1 - a] == _fit.CELLS
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = np.column_stack((np.cos(t), np.sin(t)))
    data = FitData(disc, np.column_stack((disc, 0 * t)), np.tile([0.0, 0, 1], (200, 1)), e, np.zeros((0, 3)),
                   e, np.zeros((0, 3)), np.zeros((0, 3)))
    assert list(_fit._setup(data, FitOptions(1e-6, 0.01)).cells0) == [_fit.CELLS, _fit.CELLS]


# -- loops -----------------------------------------------------------------------------------------


def _shell_without(shape, drop):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell
    b, sh = BRep_Builder(), TopoDS_Shell()
    b.MakeShell(sh)
    for k, f in enumerate(shapes(shape, TopAbs_FACE)):
        if k not in drop:
            b.Add(sh, f)
    return sh


def test_a_box_without_its_top_has_one_loop_of_four_edges_and_four_corners():
    from cq_biharmonic.occt.loops import find_loops
    shell = _shell_without(BRepPrimAPI_MakeBox(2.0, 3.0, 4.0).Shape(), {5})   # face 5: z = 4
    (lp,) = find_loops(shell)
    assert len(lp.edges) == 4 and lp.corners == [0, 1, 2, 3]
    assert lp.length() == pytest.approx(10.0)
    # head to tail in traversal order
    ends = []
    for le in lp.edges:
        c = BRepAdaptor_Curve(le.edge)
        t0, t1 = (c.LastParameter(), c.FirstParameter()) if le.reversed else (c.FirstParameter(), c.LastParameter())
        ends.append((c.Value(t0), c.Value(t1)))
    for (_, b), (a, _) in zip(ends, ends[1:] + ends[:1]):
        assert a.Distance(b) < 1e-9


def test_a_circle_split_by_a_seam_has_no_corner():
    """A cylinder without its top: one loop, the circle (one edge, no corner); the seam's
    two uses are not a hole."""
    from cq_biharmonic.occt.loops import find_loops
    cyl = BRepPrimAPI_MakeCylinder(1.0, 2.0).Shape()
    top = max(range(3), key=lambda k: _face_z(shapes(cyl, TopAbs_FACE)[k]))
    (lp,) = find_loops(_shell_without(cyl, {top}))
    assert lp.corners == [] and lp.length() == pytest.approx(2 * math.pi)


def _face_z(face):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from cq_biharmonic.occt.compat import static
    p = GProp_GProps()
    static(BRepGProp, "SurfaceProperties")(face, p)
    return p.CentreOfMass().Z()


# -- ribbons ------------------------------------------------------------------------------------


def test_the_ribbon_of_a_cylinders_rim_is_its_surface_frame():
    """Along the top circle of a cylinder without its top: X on the circle, D its derivative
    (checked by finite differences), N the cylinder's outward normal (radial), T the unit
    cross direction into the hole: in the cylinder's tangent plane, perpendicular to the
    edge, pointing up (out of the cylinder's side, into the missing top)."""
    from cq_biharmonic.occt.loops import find_loops
    from cq_biharmonic.occt.ribbons import sample_edge
    cyl = BRepPrimAPI_MakeCylinder(1.0, 2.0).Shape()
    top = max(range(3), key=lambda k: _face_z(shapes(cyl, TopAbs_FACE)[k]))
    (lp,) = find_loops(_shell_without(cyl, {top}))
    le = lp.edges[0]
    c = BRepAdaptor_Curve(le.edge)
    t = np.linspace(c.FirstParameter(), c.LastParameter(), 17)
    r = sample_edge(le, t)
    np.testing.assert_allclose(np.linalg.norm(r.X[:, :2], axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(r.X[:, 2], 2.0, atol=1e-12)
    h = 1e-6
    sign = -1.0 if le.reversed else 1.0
    fd = (sample_edge(le, t + h).X - sample_edge(le, t - h).X) / (2 * h)
    np.testing.assert_allclose(r.D, sign * fd, atol=1e-6)
    radial = np.column_stack([r.X[:, :2], np.zeros(len(t))])
    np.testing.assert_allclose(r.N, radial, atol=1e-9)
    np.testing.assert_allclose(r.T, np.tile([0.0, 0.0, 1.0], (len(t), 1)), atol=1e-9)
    assert r.has_face


def test_an_unmeasured_angle_or_curvature_is_not_a_success():
    """An edge's figures whose angle (G1) or curvature (G2) could not be measured (NaN: no
    normal or curvature of the face at any point) do not pass as within the tolerances;
    along a G0 edge the angle is not asked."""
    from cq_biharmonic.app.api import _edge_ok, _options
    from cq_biharmonic.occt.face import EdgeFigures
    opts = _options("G1", 1.0, 1e-6, 0.01, 1500, "auto")
    assert _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G1"), opts)
    assert not _edge_ok(EdgeFigures(0, 0, 1e-7, float("nan"), "G1"), opts)
    assert _edge_ok(EdgeFigures(0, 0, 1e-7, float("nan"), "G0"), opts)
    assert _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G2", curvature=1e-3, curvature_over=0.1), opts)
    assert not _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G2", curvature=float("nan")), opts)
    # near a seam's vertex the jump may reach the faces' own mismatch (curvature_over <= 1)
    assert _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G2", curvature=0.03, curvature_over=0.3), opts)
    assert not _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G2", curvature=0.03, curvature_over=3.0), opts)
    assert not _edge_ok(EdgeFigures(0, 0, 1e-7, 0.001, "G1", gap_over=1.5), opts)


def test_far_misses_are_counted_beyond_what_the_data_permit_in_tolerances():
    """A fill is far off (refused, or filled again) where it goes beyond what the data
    permit by more than WRONG_GAP_FACTOR times the tolerance (position) or
    WRONG_ANGLE_FACTOR times the angle tolerance (the normal, along G1 and G2 edges only;
    ``angle_beyond`` carries the angle tolerance on top of the excess); worst first, by how
    many times the limit they go; a looser tolerance moves the limit with it, a tighter
    one than the defaults does not (a fill asked for 1e-9 degrees is not wrong at 1e-5)."""
    from types import SimpleNamespace

    from cq_biharmonic.app.api import WRONG_ANGLE_FACTOR, WRONG_GAP_FACTOR, _far_misses, _options
    from cq_biharmonic.occt.face import EdgeFigures
    assert (WRONG_GAP_FACTOR, WRONG_ANGLE_FACTOR) == (100.0, 50.0)
    opts = _options("G1", 1.0, 1e-6, 0.01, 1500, "auto")
    near_gap = EdgeFigures(0, 0, 1e-3, 0.0, "G1", gap_beyond=0.9e-4)
    far_gap = EdgeFigures(0, 1, 1e-3, 0.0, "G1", gap_beyond=1.5e-4)
    near_angle = EdgeFigures(0, 2, 0.0, 0.49, "G1", angle_beyond=0.01 + 0.49)
    far_angle = EdgeFigures(0, 3, 0.0, 1.5, "G1", angle_beyond=0.01 + 1.5)        # 3 times the limit
    g0 = EdgeFigures(0, 4, 0.0, 170.0, "G0", angle_beyond=170.0)                    # G0 asks no angle
    h = SimpleNamespace(figures=[near_gap, far_gap, near_angle, far_angle, g0])
    assert _far_misses(h, opts) == [far_angle, far_gap]
    assert _far_misses(h, _options("G1", 1.0, 1e-5, 0.1, 1500, "auto")) == []
    # tolerances tighter than the defaults do not tighten the limits below the defaults'
    assert _far_misses(h, _options("G1", 1.0, 1e-10, 1e-9, 1500, "auto")) == [far_angle, far_gap]


# -- pcurves ----------------------------------------------------------------------------------------

def _corpus_hole(monkeypatch, name: str):
    """A hole of the modelled parts (benchmarks/parts.py, built with build123d; the test
    skips without it), cut as the real-parts corpus cuts it, and a list that collects
    (loops, samples, domain, rows, the pcurve splines per loop) from every ``_edge_curves``
    call of the fills that follow."""
    pytest.importorskip("build123d", reason="the modelled parts are built with build123d")
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from cq_biharmonic.occt import hole as _hole

    import real_corpus as rc
    seen: list = []
    orig = _hole._edge_curves

    def spy(loops, smp, dom, opts, permits=None):
        out = orig(loops, smp, dom, opts, permits)
        seen.append((loops, smp, dom, out.rows, out.splines))
        return out
    monkeypatch.setattr(_hole, "_edge_curves", spy)
    return rc.cut(rc.by_name(name)), seen


def test_projected_pcurves_are_the_projection_across_curvature_jumps(monkeypatch):
    """The modelled mouse's top face (benchmarks/parts.py) is bounded by B-spline edges of
    degree 12 to 14 whose curvature jumps at their knots (one of them turns 0.39 degrees
    at a C0 knot).  With a projected domain the fit's rows and check points lie where
    the projection puts their 3D points, to round-off (a quintic in arc length through
    the fit samples missed by up to 5.6e-4 of a span there), and so do the pcurves between
    them, within two hundredths of the tolerance (a cubic at four nodes per sample missed by
    up to 7e-6 just before some knots, and the fill's edges by as much).  The fill comes
    within 3e-6 of the edges and its own edges' curves, measured from the shapes and in
    its report: 7e-7 at uniform points, and 2.1e-6 to 2.4e-6 just beside the end of one
    edge (0.09% of its length from it), which the benchmark's measure and the report only
    see since both look near the edges' ends too (``_measure.END_POINTS``,
    ``occt.hole.END_CHECKS``); it was 2e-4 off when the fit could not meet a sample and its
    misplaced domain point both, then 7e-6 with those pcurves and without the fit's rows
    along the edges, fit.ALONG."""
    import cq_biharmonic as cqb
    c, seen = _corpus_hole(monkeypatch, "mouse_top")
    import _measure as ms  # (benchmarks/, on the path from _corpus_hole)
    res = cqb.fill_holes(c.shell, c.holes)
    _, _, dom, rows, splines = seen[-1]
    assert dom.method == "project"
    c0, e1, e2 = dom.plane[0], dom.plane[1], dom.plane[2]
    for uv, X in ((rows.uv, rows.X), (rows.chk_uv, rows.chk_X)):
        proj = np.column_stack(((X - c0) @ e1, (X - c0) @ e2))
        assert np.abs(proj - uv).max() < 1e-9 * np.ptp(uv, axis=0).max()
    loops = seen[-1][0]
    for lp, row in zip(loops, splines):
        for le, spl in zip(lp.edges, row):
            a, b = le.range
            t = np.linspace(a, b, 4001)
            X = np.array([BRepAdaptor_Curve(le.edge).Value(x).Coord() for x in t])
            proj = np.column_stack(((X - c0) @ e1, (X - c0) @ e2))
            assert np.abs(spl(t) - proj).max() < 2e-8, le.index     # checked halfway between nodes: 1e-8 there
    faces = ms.faces_in(res.shape, res.faces)
    assert ms.boundary_figures(faces, c.shell, c.holes)["max_gap"] < 3e-6
    assert ms.own_edge_gap(faces) < 3e-6
    assert res.report.max_gap < 3e-6 and res.report.max_angle_deg < 0.01, str(res.report)


def test_a_shallow_corner_where_the_face_changes_is_a_break(monkeypatch):
    """The modelled mouse's back wall with its two rim blends removed (benchmarks/parts.py,
    ``mouse_back_group``): its loop turns by 6 degrees where the bottom blend's edge meets
    the back wall's, and the neighbours' curvatures differ along nearly the same direction
    there (a blend of radius 8 against a flat wall), which a C2 fit cannot follow within
    the corner's reach.  Such a shallow corner is a break of the fit (a C1 knot line
    through it), a 90-degree corner is not; with it the hole fills within the model's own
    edge tolerance (4.8e-5), measured independently, and without it the fit misses by
    7e-4 and the hole is refused."""
    import warnings

    import cq_biharmonic as cqb
    from cq_biharmonic.occt import hole as _hole
    c, seen = _corpus_hole(monkeypatch, "mouse_back_group")
    import _measure as ms  # (benchmarks/, on the path from _corpus_hole)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # it misses the 1e-6 asked, within the edges' own tolerance
        res = cqb.fill_holes(c.shell, c.holes)
    _, _, dom, rows, _ = seen[0]
    P = dom.loops[0]
    brk = np.asarray(rows.breaks_uv).reshape(-1, 2)
    turns = sorted(_hole._turn_deg(P, i) for i in range(len(P)))
    shallow = [i for i in range(len(P)) if 5.0 < _hole._turn_deg(P, i) < _hole.SHALLOW_CORNER_DEG]
    sharp = [i for i in range(len(P)) if _hole._turn_deg(P, i) > 60.0]
    assert len(shallow) == 2 and len(sharp) == 4, turns[-8:]
    for i in shallow:                           # both shallow corners change face: breaks
        assert np.linalg.norm(brk - P[i], axis=1).min() < 1e-12
    for i in sharp:
        assert np.linalg.norm(brk - P[i], axis=1).min() > 1.0
    assert res.report.closed and res.report.valid
    faces = ms.faces_in(res.shape, res.faces)
    fig = ms.boundary_figures(faces, c.shell, c.holes)
    assert fig["max_gap"] < 4.8e-5 and ms.own_edge_gap(faces) < 4.8e-5, fig
    assert fig["max_angle_deg"] < 0.1, fig
    monkeypatch.setattr(_hole, "SHALLOW_CORNER_DEG", 0.0)
    with pytest.raises(cqb.FillError, match="the fill misses edge"):
        cqb.fill_holes(c.shell, c.holes)


def test_a_break_does_not_curl_the_fill_along_an_edge_its_knot_line_runs_beside(monkeypatch):
    """The mouse's back-wall group (``mouse_back_group``) has a break at a shallow corner
    at one end of its bottom edge, whose knot line runs along that edge 0.1 from it.
    Free of the crease penalty near the whole boundary, the fill creased along it: in the
    plane y = 0, halfway along the edge, its section turned with curvature 108 within 0.5
    of the bottom plane (the removed blend has radius 2).  The crease is free only near
    the break now; measured by OCCT (the fill face's section by a plane, and the section
    curve's curvature), the turn there is at least 5 times wider, and the back of the
    mouse (y = -6 and 6) follows."""
    import warnings

    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
    from OCP.BRepLProp import BRepLProp_CLProps
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    import cq_biharmonic as cqb
    from cq_biharmonic.occt import compat
    c, _ = _corpus_hole(monkeypatch, "mouse_back_group")
    import _measure as ms  # (benchmarks/, on the path from _corpus_hole)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # it misses the 1e-6 asked, within the edges' own tolerance
        res = cqb.fill_holes(c.shell, c.holes)
    (face,) = ms.faces_in(res.shape, res.faces)

    def bottom_curvature(y0: float) -> float:
        """The largest curvature of the fill's section by the plane y = y0 below z = 0.5."""
        sec = BRepAlgoAPI_Section(face, gp_Pln(gp_Pnt(0, y0, 0), gp_Dir(0, 1, 0)), False)
        sec.Approximation(True)
        sec.Build()
        ex, kappa = TopExp_Explorer(sec.Shape(), TopAbs_EDGE), []
        while ex.More():
            a = BRepAdaptor_Curve(compat.downcast(ex.Current()))
            props = BRepLProp_CLProps(a, 2, 1e-9)
            for t in np.linspace(a.FirstParameter(), a.LastParameter(), 2000):
                props.SetParameter(t)
                if props.Value().Z() < 0.5 and props.IsTangentDefined():
                    kappa.append(props.Curvature())
            ex.Next()
        assert kappa, y0
        return max(kappa)
    assert bottom_curvature(0.0) < 20.0
    assert max(bottom_curvature(-6.0), bottom_curvature(6.0)) < 8.0


def test_pcurve_points_keep_a_curvature_jump_near_an_edge_end():
    """Points along two tangent circular arcs (radius 10, then radius 2 for the last two
    samples, 0.2 apart: a curve's C1 knot one sample from its end), placed between the
    samples by ``_piecewise`` (a quintic per piece, the short one a polynomial with the
    long one's slope where they meet), lie on the arcs within 1e-5 (the exact arcs as
    reference); one quintic across the knot misses them by 3e-4."""
    from cq_biharmonic.core.fit import interpolate_curve
    from cq_biharmonic.occt.hole import _piecewise
    r1, r2, h = 10.0, 2.0, 0.2
    a = np.arange(21) * h / r1
    P1 = np.column_stack((r1 * np.sin(a), r1 * (1 - np.cos(a))))
    t = np.array([np.cos(a[-1]), np.sin(a[-1])])           # the tangent at the join
    n = np.array([-t[1], t[0]])                            # towards both centres
    c2 = P1[-1] + r2 * n

    def arc2(d):                                           # the small arc, d past the join
        return c2 - r2 * np.cos(d / r2)[:, None] * n + r2 * np.sin(d / r2)[:, None] * t
    s = np.concatenate((a * r1, a[-1] * r1 + h * np.arange(1, 3)))     # arc length
    P = np.vstack((P1, arc2(s[21:] - s[20])))
    x = 0.5 * (s[:-1] + s[1:])
    exact = np.where((x <= s[20])[:, None], np.column_stack((r1 * np.sin(x / r1), r1 * (1 - np.cos(x / r1)))),
                     arc2(x - s[20]))
    err = np.linalg.norm(_piecewise(s, P, x, [20], {20}) - exact, axis=1).max()
    assert err < 1e-5, err
    across = np.linalg.norm(interpolate_curve(s, P, k=5)(x) - exact, axis=1).max()
    assert across > 2e-4, across


def test_a_developed_ring_places_every_sample_by_the_development(monkeypatch):
    """The modelled mouse's rim ring (benchmarks/parts.py, ``mouse_rim_ring``: the rim
    blends round its top, a developed annulus): the fit's samples between the domain's
    points are the development's own (``Domain.fine``, the domain's points its even
    ones), not a spline's guess through the domain's points, which a tight bend of the
    inner loop put 2e-4 off.  With that and a quintic per piece between the edges' knots
    (one sits a sample from an edge's end) the hole fills, measured independently
    within 2e-4 of its edges (the fits before missed by 4.8e-4 and it was refused, as
    it is with the spline's points).  Measured as the real-parts benchmark measures, at
    200 points per edge (``_measure.boundary_figures``' nearest points on the untrimmed
    surface land outside the face at one of them)."""
    import warnings

    import cq_biharmonic as cqb
    from cq_biharmonic.occt import hole as _hole
    c, seen = _corpus_hole(monkeypatch, "mouse_rim_ring")
    import _measure as ms  # (benchmarks/, on the path from _corpus_hole)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    _, smp, dom, rows, _ = seen[0]
    assert dom.method == "develop" and dom.fine is not None
    n = [sum(len(r.t) - 1 for r in rl) for rl in smp.ribs]
    assert [len(F) for F in dom.fine] == n and [len(P) for P in dom.loops] == [k // 2 for k in n]
    assert all(np.array_equal(P, F[0::2]) for P, F in zip(dom.loops, dom.fine))
    assert np.array_equal(rows.uv, np.vstack(dom.fine))
    assert res.report.closed and res.report.valid
    faces = ms.faces_in(res.shape, res.faces)
    edges = ms.edge_figures(faces, c.shell, c.holes, n=200)        # as the real-parts benchmark measures
    assert max(r["gap"] for r in edges) < 2e-4 and ms.own_edge_gap(faces) < 2e-4, edges
    assert max(r["angle_deg"] for r in edges) < 0.05, edges
    monkeypatch.setattr(_hole, "develop_fine", lambda X, N: None)
    with pytest.raises(cqb.FillError, match="the fill misses edge"):
        cqb.fill_holes(c.shell, c.holes)


def test_designs_at_no_points_are_empty():
    """A hole whose mesh has no interior vertex gives the fit no interior points: the
    designs there are (0, #poles), not an error."""
    from cq_biharmonic.core.fit import Surface, knot_vector
    t = knot_vector(np.linspace(0.0, 1.0, 5), 3)
    S = Surface(t, t, 3, np.zeros((7, 7, 3)))
    for D in S.designs(np.zeros((0, 2)), [(0, 0), (1, 0), (2, 0)]):
        assert D.shape == (0, 49) and D.nnz == 0
