"""The reference surface (core.reference): the quadric best fitting a hole's boundary, the
patch and its fit measured against it.

Unit tests check the quadric and its sheet against exact surfaces (sphere, cylinder,
cone, paraboloid) and finite differences; the fill tests measure the faces from the
shapes alone (OCCT's distances to the removed faces, OCCT's curvatures), side by side
with ``reference="none"``, the paper's patch, which a hole in a sphere cannot reproduce.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic import FillError
from cq_biharmonic.core.reference import Reference, fit_quadric, reference

# -- the quadric and its sheet (numpy only) --------------------------------------------------------


def _sphere_data(m=80, r=10.0, cap=0.5, centre=(1.0, -2.0, 3.0)):
    """Points and outward normals on a wavy loop around the top of a sphere."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    polar = cap * (1 + 0.2 * np.sin(3 * t))
    N = np.column_stack((np.sin(polar) * np.cos(t), np.sin(polar) * np.sin(t), np.cos(polar)))
    return np.asarray(centre) + r * N, N


def _plane(n=(0.0, 0.0, 1.0), o=(0.0, 0.0, 0.0)):
    n = np.asarray(n, float) / np.linalg.norm(n)
    e1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    return np.array([o, e1, np.cross(n, e1), n])


def test_a_sphere_is_recovered_from_points_and_normals():
    X, N = _sphere_data()
    q = fit_quadric(X, N)
    assert q.gap.max() < 1e-10 and q.angle_deg.max() < 1e-5
    # its zero set is the sphere: points off the loop on the same sphere have F = 0
    Y, _ = _sphere_data(cap=0.2)
    assert np.abs(q.value(Y)).max() / np.linalg.norm(q.grad(Y), axis=1).min() < 1e-9


def test_a_circle_gets_its_sphere_not_another_quadric_through_it():
    """A planar loop does not determine its quadric: (z - z0)^2 can be added to F without
    changing it or its gradient along the loop.  The ridge picks the round one."""
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    polar = 0.5
    N = np.column_stack((np.sin(polar) * np.cos(t), np.sin(polar) * np.sin(t), np.full_like(t, np.cos(polar))))
    X = 10.0 * N
    q = fit_quadric(X, N)
    ev = np.linalg.eigvalsh(q.A)
    assert np.ptp(ev) < 1e-6 * np.abs(ev).max()          # A a multiple of the identity: a sphere
    top = np.array([[0.0, 0.0, 10.0]])
    assert abs(q.value(top)[0]) / np.linalg.norm(q.grad(top)) < 1e-6


@pytest.mark.parametrize("kind", ["cylinder", "cone", "paraboloid"])
def test_other_quadrics_are_recovered(kind):
    rng = np.random.default_rng(3)
    a, h = rng.uniform(0, 2 * np.pi, 200), rng.uniform(-1, 1, 200)
    if kind == "cylinder":            # x^2 + z^2 = 25 around y
        X = np.column_stack((5 * np.cos(a), 3 * h, 5 * np.sin(a)))
        N = np.column_stack((np.cos(a), 0 * a, np.sin(a)))
    elif kind == "cone":              # x^2 + y^2 = (z/2)^2, z in 4..6
        z = 5 + h
        X = np.column_stack((z / 2 * np.cos(a), z / 2 * np.sin(a), z))
        N = np.column_stack((np.cos(a), np.sin(a), -0.5 + 0 * a))
    else:                             # z = x^2/4 + y^2/9
        x, y = 3 * np.cos(a) * (1 + h) / 2, 3 * np.sin(a) * (1 + h) / 2
        X = np.column_stack((x, y, x * x / 4 + y * y / 9))
        N = np.column_stack((-x / 2, -2 * y / 9, np.ones_like(x)))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    q = fit_quadric(X, N)
    assert q.gap.max() < 1e-9 * q.scale and q.angle_deg.max() < 1e-5       # arccos: 1e-6 is round-off


def test_the_sheet_lies_on_the_quadric_and_its_derivatives_are_its_own():
    X, N = _sphere_data(centre=(0.0, 0.0, 0.0))
    plane = _plane((0.2, 0.1, 1.0), o=X.mean(0))
    uvb = np.column_stack(((X - plane[0]) @ plane[1], (X - plane[0]) @ plane[2]))
    g = np.linspace(-3, 3, 13)
    uv = np.array([(u, v) for u in g for v in g if u * u + v * v < 9])
    ref = reference(X, N, uvb, uv, plane)
    assert isinstance(ref, Reference) and ref.exact
    R, Ru, Rv = ref.at(uv)
    np.testing.assert_allclose(np.linalg.norm(R, axis=1), 10.0, atol=1e-10)
    e = 1e-5
    np.testing.assert_allclose(Ru, (ref.at(uv + [e, 0])[0] - ref.at(uv - [e, 0])[0]) / (2 * e), atol=1e-7)
    np.testing.assert_allclose(Rv, (ref.at(uv + [0, e])[0] - ref.at(uv - [0, e])[0]) / (2 * e), atol=1e-7)
    D2 = ref.second(uv)
    np.testing.assert_allclose(D2[0], (ref.at(uv + [e, 0])[1] - ref.at(uv - [e, 0])[1]) / (2 * e), atol=1e-6)
    np.testing.assert_allclose(D2[1], (ref.at(uv + [0, e])[1] - ref.at(uv - [0, e])[1]) / (2 * e), atol=1e-6)
    np.testing.assert_allclose(D2[2], (ref.at(uv + [0, e])[2] - ref.at(uv - [0, e])[2]) / (2 * e), atol=1e-6)
    # the lifted cross derivatives lie in the sphere's tangent planes, over the domain direction
    nin = np.column_stack((np.cos(np.arange(len(uv))), np.sin(np.arange(len(uv)))))
    Ns = R / 10.0
    d = ref.lift(nin, Ns)
    np.testing.assert_allclose((d * Ns).sum(1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.column_stack((d @ plane[1], d @ plane[2])), nin, atol=1e-12)


def test_no_reference_where_the_quadric_is_no_sheet_over_the_domain():
    """A loop round a sphere's equator: the vertical line through the middle of the domain
    meets the sphere twice, at the loop's plane both roots meet, so no single sheet."""
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    N = np.column_stack((np.cos(t), np.sin(t), 0.05 * np.sin(2 * t)))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    X = 10.0 * N
    plane = _plane((0, 0, 1.0), o=X.mean(0))
    uvb = np.column_stack((X @ plane[1], X @ plane[2]))
    uv = np.array([[0.0, 0.0], [9.0, 0.0], [0.0, -9.5]])
    assert reference(X, N, uvb, uv, plane) is None


def test_data_off_every_quadric_give_an_inexact_reference_or_none():
    X, N = _sphere_data()
    rng = np.random.default_rng(0)
    N2 = N + 0.05 * rng.standard_normal(N.shape)          # normals 3 degrees off the sphere's
    N2 /= np.linalg.norm(N2, axis=1, keepdims=True)
    plane = _plane(o=X.mean(0))
    uvb = np.column_stack(((X - plane[0]) @ plane[1], (X - plane[0]) @ plane[2]))
    ref = reference(X, N2, uvb, uvb * 0.5, plane)
    assert ref is None or not ref.exact


# -- fills: measured from the shapes -----------------------------------------------------------------

try:
    import cadquery as cq
except ImportError:         # build123d 0.13's environment: the unit tests above still run
    cq = None
needs_cadquery = pytest.mark.skipif(cq is None, reason="the samples are built with CadQuery (not installed here)")
if cq is not None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import cq_biharmonic as cqb
    from cq_biharmonic.app import samples

    import _measure as ms
    from test_fill import assert_g1, boundary_figures, check_closed_valid_solid


def _fill(s, **kw):
    # the reference's effect is looked at on G1 fills: where the default (auto) gives a
    # hole G2, the fit is faired by the triharmonic energy with or without a reference
    kw.setdefault("continuity", "G1")
    res = cqb.fill_holes(s.shell, s.holes, **kw)
    check_closed_valid_solid(res, s.volume, rtol=0.02)
    assert_g1(boundary_figures(s.shell, res), s.name)     # the bars, measured independently
    return res


def _rel_dev(s, res):
    """Largest distance from the fill to the removed faces over the hole edges' diagonal."""
    P = np.array([q for h in s.holes for w in h for q in ms._hole_points(w)])
    return ms.deviation(res.faces, s.removed, grid=12) / float(np.linalg.norm(P.max(0) - P.min(0)))


@needs_cadquery
@pytest.mark.parametrize("name, bound", [("sphere_pentagon", 1e-4), ("sphere_circle", 2e-4),
                                         ("sphere_annulus", 2e-4), ("box_corner", 6e-4)])
def test_a_hole_cut_from_a_sphere_is_filled_with_the_sphere(name, bound):
    """Against the removed faces (OCCT distances, over the hole's size): by default the
    sphere itself (core.analytic: OCCT's spherical face, trimmed), within 1e-9; the patch
    solved relative to the reference (the domain named by the caller, which keeps the
    patch) 2e-5 to 4e-4, where the paper's patch (reference="none") lies 3e-4 to 7e-3 off
    (a biharmonic dome is not a sphere).  The box's vertex blend is a sphere between
    three cylindrical fillets; the patch's fit is least exact at their corners."""
    s = getattr(samples, name)()
    exact = _fill(s)
    assert _rel_dev(s, exact) <= 1e-9 and [h.domain_method for h in exact.holes] == ["analytic"]
    assert any("filled with the sphere" in n for n in exact.report.notes), exact.report.notes
    with_ref, without = _fill(s, domain="project"), _fill(s, reference="none")
    d1, d0 = _rel_dev(s, with_ref), _rel_dev(s, without)
    assert d1 <= bound and d1 < 0.5 * d0, (d1, d0)
    assert any("filled as the quadric" in n for n in with_ref.report.notes), with_ref.report.notes


@needs_cadquery
def test_a_sphere_hole_has_the_sphere_s_curvature():
    """OCCT's mean curvature over the fill (benchmarks' fairness_figures): its spread is
    a quarter of the paper's patch's on the pentagon in a radius-10 sphere."""
    s = samples.sphere_pentagon()
    h1 = ms.fairness_figures(_fill(s).faces, s.shell, s.holes)["h_std"]
    h0 = ms.fairness_figures(_fill(s, reference="none").faces, s.shell, s.holes)["h_std"]
    assert h1 <= 0.3 * h0 and h1 < 5e-4, (h1, h0)


@needs_cadquery
def test_a_steep_fillet_strip_is_filled_on_a_rectangle():
    """The 150-degree piece of a rim fillet (samples.fillet_strip): auto lays it on a
    rectangle and meets the bars, measured from the shapes; projected (what auto did
    before) the fit now meets them too (its own edges 7.7e-7 off; 1.3e-6 before the fit
    held its pace along the edges, fit.ALONG, and 4e-6 and 0.02 degrees before its
    corners were breaks of the fit) but ripples.  The rectangle is closer to the removed
    fillet and fairer than the projection and the development (deviation 3.2e-3 against
    5.6e-3 and 8.9e-3 of the size, mean curvature spread 0.019 against 0.037 and 0.048,
    its ripple 0.006 against 0.027 and 0.040; the projection's spread was 0.090 and its
    deviation 1.2e-2 when the fit laid its rows along the edges only after misses).
    (The patch: cross="perpendicular", what "auto" is along a torus' edges; by default
    the strip is filled with its torus, core.analytic.)"""
    s = samples.fillet_strip()
    exact = _fill(s)
    assert _rel_dev(s, exact) < 1e-9 and [h.domain_method for h in exact.holes] == ["analytic"]
    res = _fill(s, cross="perpendicular")
    assert any("domain by rectangle" in n for n in res.report.notes), res.report.notes
    projected = cqb.fill_holes(s.shell, s.holes, domain="project")
    fig = boundary_figures(s.shell, projected)
    assert max(fig.gap, fig.pcurve_gap) < 1e-6 and fig.angle_deg < 0.01, fig
    developed = _fill(s, domain="develop")
    assert _rel_dev(s, res) < 0.7 * _rel_dev(s, projected)
    assert _rel_dev(s, res) < 0.9 * _rel_dev(s, developed)
    h = [ms.fairness_figures(r.faces, s.shell, s.holes)["h_std"] for r in (res, projected, developed)]
    assert h[0] < 0.6 * h[1] and h[0] < 0.7 * h[2], h


@needs_cadquery
def test_a_long_fillet_filled_as_its_cylinder_meets_the_bars():
    """A box 120 by 20 by 20 with every edge filleted (radius 6), one long fillet removed:
    the hole lies on a cylinder (its ends meet the corner blends tangentially), so by
    default it is filled with that cylinder (core.analytic), and with the domain named
    (the patch) as that quadric (quintic), on a domain 8.5 by 108 whose short axis the
    normals turn 90 degrees across.  The fit starts with the spans that turning needs there (as
    every narrow fit does): within the bars, measured from the shapes (starting on three
    spans across, it was 4.6e-6 off)."""
    from types import SimpleNamespace
    solid = cq.Workplane().box(120, 20, 20).edges().fillet(6).val()
    faces = solid.Faces()
    along = [f for f in faces if f.geomType() == "CYLINDER" and abs(f.normalAt().x) < 1e-9
             and f.BoundingBox().xlen > 100]
    assert len(along) == 4
    shell = cq.Shell.makeShell([f for f in faces if not f.isSame(along[0])])
    s = SimpleNamespace(name="box_fillet", shell=shell, holes=cqb.find_holes(shell), volume=solid.Volume())
    res = _fill(s)
    assert any("filled with the cylinder of radius 6" in n for n in res.report.notes), res.report.notes
    res = _fill(s, domain="project")      # the patch relative to the cylinder: its fit meets the bars too
    assert any("filled as the quadric" in n for n in res.report.notes), res.report.notes


def _cylinder_window():
    """A square window in the side of a cylinder (radius 8): a hole whose boundary lies on
    a cylinder, with one neighbour."""
    cyl = cq.Solid.makeCylinder(8, 20, cq.Vector(0, 0, -10))
    tool = cq.Workplane("YZ").rect(6, 6).extrude(20).val()
    return samples.cut("cylinder_window", cyl, tool, "a square window in a cylinder's side")


@needs_cadquery
def test_a_hole_cut_from_a_cylinder_is_filled_with_the_cylinder():
    s = _cylinder_window()
    with_ref, without = _fill(s), _fill(s, reference="none")
    d1, d0 = _rel_dev(s, with_ref), _rel_dev(s, without)
    assert d1 <= 2e-4 and d1 < 0.5 * d0, (d1, d0)
    f1 = ms.fairness_figures(with_ref.faces, s.shell, s.holes)["h_std"]
    f0 = ms.fairness_figures(without.faces, s.shell, s.holes)["h_std"]
    assert f1 < 0.5 * f0, (f1, f0)


@needs_cadquery
def test_a_torus_hole_is_fairer_against_its_nearest_quadric():
    """A torus is no quadric: the reference is inexact, only the fairness is measured
    against it; the spread of mean curvature is lower than the paper's patch's and the
    bars hold."""
    s = samples.torus_hexagon()
    # the patch (cross="perpendicular" is what "auto" is along a torus' edges; by default
    # the hole is filled with its torus itself, core.analytic)
    with_ref, without = _fill(s, cross="perpendicular"), _fill(s, reference="none")
    f1 = ms.fairness_figures(with_ref.faces, s.shell, s.holes)["h_std"]
    f0 = ms.fairness_figures(without.faces, s.shell, s.holes)["h_std"]
    assert f1 < 0.95 * f0, (f1, f0)
    assert any("quadric nearest its boundary" in n for n in with_ref.report.notes), with_ref.report.notes


@needs_cadquery
def test_the_reference_option_is_checked():
    s = samples.sphere_pentagon()
    with pytest.raises(FillError, match="reference"):
        cqb.fill_holes(s.shell, s.holes, reference="sphere")
