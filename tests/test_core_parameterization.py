"""Tests of cq_biharmonic.core.parameterization: harmonic solves, normal derivatives, (s_i, h_i)."""

import numpy as np
import pytest

import cq_biharmonic.core.parameterization as par
from cq_biharmonic.core.mesh import triangulate
from cq_biharmonic.core.operators import cotmatrix, inward_normals
from cq_biharmonic.core.parameterization import (
    Side,
    harmonic,
    local_parameterizations,
    normal_derivative,
)
from cq_biharmonic.errors import FillError


def circle(h, r=1.0, cw=False):
    n = int(round(2 * np.pi * r / h))
    t = 2 * np.pi * np.arange(n) / n
    P = r * np.column_stack([np.cos(t), np.sin(t)])
    return P[::-1].copy() if cw else P


def polygon(corners, h):
    """Edges sampled every ~h; returns the points and the corners' positions."""
    corners = np.asarray(corners, dtype=float)
    pts, at = [], []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        n = max(1, int(round(np.linalg.norm(b - a) / h)))
        at.append(sum(len(p) for p in pts))
        pts.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(pts), at


def mesh_of(loops, h):
    return triangulate(loops, max_area=np.sqrt(3) / 4 * h * h)


def sides_at(loop_index, n, corners):
    """Sides of a loop of n vertices between consecutive corner positions."""
    c = list(corners)
    return [
        Side(loop_index, (c[k] + np.arange((c[(k + 1) % len(c)] - c[k]) % n + 1)) % n)
        for k in range(len(c))
    ]


def ramp(V, path):
    """Arc length along the vertex path, scaled 0..1 (independent re-implementation)."""
    P = V[path]
    t = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
    return t / t[-1]


PENTAGON = np.array([[np.cos(a), np.sin(a)] for a in np.pi / 2 + 2 * np.pi * np.arange(5) / 5])


# -- harmonic ----------------------------------------------------------------


def test_harmonic_reproduces_linear_functions():
    m = mesh_of([circle(0.1), circle(0.1, 0.4, cw=True)], 0.1)
    L = cotmatrix(m.V, m.F)
    B = np.concatenate(m.loops)
    F = np.column_stack([m.V @ [1.5, -0.5] + 2.0, m.V @ [0.0, 1.0]])
    u = harmonic(L, B, F[B])
    assert u.shape == F.shape
    assert np.abs(u - F).max() < 1e-12
    u1 = harmonic(L, B, F[B, 0])
    assert u1.shape == (len(m.V),) and np.abs(u1 - F[:, 0]).max() < 1e-12


def test_harmonic_natural_condition_and_convergence():
    # log r is harmonic with d/dr log r = 1/r.  On the annulus 0.4 < r < 1 the
    # Dirichlet problem converges to it.  Fixing only the inner circle
    # (value log 0.4) leaves a zero Neumann condition outside: the solution
    # is then the constant log 0.4.
    errs, hs = [], (0.2, 0.1, 0.05, 0.025)
    for h in hs:
        m = mesh_of([circle(h), circle(h, 0.4, cw=True)], h)
        L = cotmatrix(m.V, m.F)
        B = np.concatenate(m.loops)
        exact = np.log(np.linalg.norm(m.V, axis=1))
        errs.append(np.abs(harmonic(L, B, exact[B]) - exact).max())
        inner = m.loops[1]
        const = harmonic(L, inner, np.full(len(inner), np.log(0.4)))
        assert np.abs(const - np.log(0.4)).max() < 1e-12
    # Measured: 1.0e-2, 2.7e-3, 9.3e-4, 2.7e-4 (rates 1.9, 1.6, 1.8; fitted 1.75).
    assert np.all(np.diff(errs) < 0)
    assert np.polyfit(np.log(hs), np.log(errs), 1)[0] > 1.5


def test_harmonic_needs_a_fixed_vertex_per_component():
    m = mesh_of([circle(0.2)], 0.2)
    L = cotmatrix(m.V, m.F)
    with pytest.raises(FillError, match="no fixed vertex"):
        harmonic(L, np.array([], dtype=int), np.zeros(0))
    with pytest.raises(FillError, match="values"):
        harmonic(L, np.array([0, 1]), np.zeros(3))


# -- normal derivative --------------------------------------------------------


def test_normal_derivative_exact_for_linear_and_quadratic():
    P, corners = polygon(PENTAGON, 0.1)
    for m in (mesh_of([circle(0.1), circle(0.1, 0.4, cw=True)], 0.1), mesh_of([P], 0.1)):
        n = inward_normals(m.V, m.loops)
        X = m.V[np.concatenate(m.loops)]
        g = np.array([0.3, -2.0])
        f = np.column_stack([m.V @ g + 1.0, m.V[:, 0] ** 2 - 3 * m.V[:, 0] * m.V[:, 1]])
        d = normal_derivative(m.V, m.F, m.loops, f)
        assert d.shape == (len(X), 2)
        assert np.abs(d[:, 0] - n @ g).max() < 1e-10  # corners included
        grad2 = np.column_stack([2 * X[:, 0] - 3 * X[:, 1], -3 * X[:, 0]])
        assert np.abs(d[:, 1] - np.sum(grad2 * n, axis=1)).max() < 1e-10


def test_normal_derivative_converges_on_disk():
    errs = []
    for h in (0.2, 0.1, 0.05, 0.025):
        m = mesh_of([circle(h)], h)
        x, y = m.V.T
        f = np.exp(x) * np.sin(y)
        X = m.V[m.loops[0]]
        grad = np.exp(X[:, [0]]) * np.column_stack([np.sin(X[:, 1]), np.cos(X[:, 1])])
        exact = np.sum(grad * -X, axis=1)  # inward normal of the unit circle is -x
        errs.append(np.abs(normal_derivative(m.V, m.F, m.loops, f) - exact).max())
    errs = np.array(errs)
    # Measured: 5.3e-2, 2.0e-2, 5.9e-3, 1.8e-3 (rates 1.4, 1.8, 1.7).
    assert np.all(np.diff(errs) < 0)
    assert np.polyfit(np.log([0.2, 0.1, 0.05, 0.025]), np.log(errs), 1)[0] > 1.4
    assert errs[-1] < 3e-3


# -- local parameterisations ----------------------------------------------------


def test_rectangle_parameterization_is_bilinear():
    # On [0,2]x[0,1] with the bottom as side 0: s = x/2, h = y exactly.
    P, corners = polygon([[0, 0], [2, 0], [2, 1], [0, 1]], 0.1)
    m = mesh_of([P], 0.1)
    sides = sides_at(0, len(P), corners)
    lp = local_parameterizations(m, cotmatrix(m.V, m.F), sides)
    x, y = m.V.T
    exact = [(x / 2, y), (y, 1 - x / 2), (1 - x / 2, 1 - y), (1 - y, x / 2)]
    for p, (s, h) in zip(lp, exact):
        assert np.abs(p.s - s).max() < 1e-12 and np.abs(p.h - h).max() < 1e-12
    n = inward_normals(m.V, m.loops)[sides[0].idx]
    assert np.allclose(lp[0].ds_dn, n @ [0.5, 0.0], atol=1e-10)
    assert np.allclose(lp[0].dh_dn, n @ [0.0, 1.0], atol=1e-10)
    assert np.allclose(lp[0].dh_dn[1:-1], 1.0) and np.allclose(lp[0].ds_dn[1:-1], 0.0, atol=1e-10)
    n = inward_normals(m.V, m.loops)[sides[1].idx]
    assert np.allclose(lp[1].dh_dn, n @ [-0.5, 0.0], atol=1e-10)


def check_boundary_conditions(m, sides, lp):
    per_loop = {}
    for j, side in enumerate(sides):
        per_loop.setdefault(side.loop, []).append(j)
    for j, (side, p) in enumerate(zip(sides, lp)):
        js = per_loop[side.loop]
        k = js.index(j)
        loop = m.loops[side.loop]
        prev, nxt = sides[js[k - 1]], sides[js[(k + 1) % len(js)]]
        on = loop[side.idx]
        assert np.abs(p.h[on]).max() < 1e-14
        assert np.abs(p.s[on] - ramp(m.V, on)).max() < 1e-14
        far = slice(1, None) if len(js) == 3 else slice(None)  # far corner excluded
        on = loop[prev.idx]
        assert np.abs(p.s[on[far]]).max() < 1e-14
        assert np.abs(p.h[on] - (1 - ramp(m.V, on))).max() < 1e-14
        on = loop[nxt.idx][::-1]
        assert np.abs(p.s[on[far]] - 1).max() < 1e-14
        assert np.abs(p.h[on] - (1 - ramp(m.V, on))).max() < 1e-14
        n = len(loop)
        rest = loop[(nxt.idx[-1] + np.arange((prev.idx[0] - nxt.idx[-1]) % n + 1)) % n]
        assert np.abs(p.h[rest] - 1).max() < 1e-14
        if len(rest) > 1:
            assert np.abs(p.s[rest] - (1 - ramp(m.V, rest))).max() < 1e-14
        else:
            assert p.s[rest[0]] == 0.5  # three sides: s jumps 0 | 1 at the far corner
        for other, oloop in enumerate(m.loops):
            if other != side.loop:
                assert np.abs(p.h[oloop] - 1).max() < 1e-14
        # Maximum principle (Delaunay mesh: non-negative interior weights).
        assert p.s.min() >= -1e-12 and p.s.max() <= 1 + 1e-12
        assert p.h.min() >= -1e-12 and p.h.max() <= 1 + 1e-12
        assert p.ds_dn.shape == p.dh_dn.shape == (len(side.idx),)
        # h grows into the domain along the side.
        assert np.all(p.dh_dn[1:-1] > 0)


def count_splu(monkeypatch):
    calls = []
    real = par.spla.splu

    def spy(*args, **kwargs):
        calls.append(args[0].shape)
        return real(*args, **kwargs)

    monkeypatch.setattr(par.spla, "splu", spy)
    return calls


def test_pentagon_and_triangle_boundary_conditions(monkeypatch):
    for corners in (PENTAGON, PENTAGON[[0, 2, 3]]):
        P, at = polygon(corners, 0.05)
        m = mesh_of([P], 0.05)
        sides = sides_at(0, len(P), at)
        calls = count_splu(monkeypatch)
        lp = local_parameterizations(m, cotmatrix(m.V, m.F), sides)
        assert len(calls) == 1  # one Dirichlet set: the whole boundary
        check_boundary_conditions(m, sides, lp)


def test_pentagon_normal_derivatives_symmetric():
    # Regular pentagon, sides equal under rotation: the derivatives are too.
    P, at = polygon(PENTAGON, 0.05)
    m = mesh_of([P], 0.05)
    lp = local_parameterizations(m, cotmatrix(m.V, m.F), sides_at(0, len(P), at))
    ref = lp[0].dh_dn
    for p in lp[1:]:
        assert np.abs(p.dh_dn - ref).max() < 0.05 * ref.max()
    # Mirror symmetry of each side: dh/dn even, ds/dn odd about the midpoint.
    assert np.abs(ref - ref[::-1]).max() < 0.05 * ref.max()
    assert np.abs(lp[0].ds_dn + lp[0].ds_dn[::-1]).max() < 0.05


def test_annulus_two_loops(monkeypatch):
    h = 0.05
    outer, inner = circle(h), circle(h, 0.4, cw=True)
    m = mesh_of([outer, inner], h)
    n0, n1 = len(outer), len(inner)
    sides = sides_at(0, n0, [0, n0 // 4, n0 // 2, 3 * n0 // 4])
    sides += sides_at(1, n1, [3, n1 // 3 + 3, 2 * n1 // 3 + 3])
    calls = count_splu(monkeypatch)
    lp = local_parameterizations(m, cotmatrix(m.V, m.F), sides)
    assert len(calls) == 3  # h: whole boundary; s: outer loop; s: inner loop
    assert len(lp) == 7
    check_boundary_conditions(m, sides, lp)
    # s is free (not constant) on the other loop.
    assert np.ptp(lp[0].s[m.loops[1]]) > 0.1


def test_sides_must_partition_loops():
    P, at = polygon(PENTAGON, 0.1)
    m = mesh_of([P], 0.1)
    L = cotmatrix(m.V, m.F)
    n = len(P)
    with pytest.raises(FillError, match="at least 3"):
        local_parameterizations(m, L, sides_at(0, n, [at[0], at[2]]))
    bad = sides_at(0, n, at)
    bad[1] = Side(0, bad[1].idx[1:])
    with pytest.raises(FillError, match="share a corner"):
        local_parameterizations(m, L, bad)
    with pytest.raises(FillError, match="loop 3"):
        local_parameterizations(m, L, sides_at(3, n, at))
