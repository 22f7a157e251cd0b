"""Fairness of the fit: no creases across the fill (the ripple measure).

Where a hole's neighbours change along its boundary (a plane meeting a fillet
tangentially) the fit's knots through that point have multiplicity 2, so the
surface may change curvature there as the data do; before the crease penalty
(``core.fit._add_crease_penalty``) such a knot line creased the whole fill, which
showed as kinked reflection lines across it.  The crease is measured from the face
alone by ``benchmarks/_measure.fairness_figures`` (OCCT's principal curvatures on
both sides of each C1 knot line, away from the hole's edges).
"""
import sys
from pathlib import Path

import pytest
from test_g2 import max_jump

from test_fill import assert_g1, boundary_figures

pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import cq_biharmonic as cqb  # noqa: E402
import cq_biharmonic.core.fit as fit  # noqa: E402
from cq_biharmonic.app import samples  # noqa: E402

import _measure as ms  # noqa: E402


@pytest.fixture(scope="module")
def many_faces():
    return samples.box_many_faces()


def test_the_fill_had_creases_without_the_penalty(many_faces, monkeypatch):
    """The measure can fail: without the penalty the knot lines crease the fill."""
    monkeypatch.setattr(fit, "CREASE", 0.0)
    res = cqb.fill_holes(many_faces.shell, many_faces.holes)
    assert ms.fairness_figures(res.faces, many_faces.shell, many_faces.holes)["crease"] > 0.5


@pytest.mark.parametrize("continuity", ["G1", "G2"])
def test_no_creases_across_the_fill(many_faces, continuity):
    res = cqb.fill_holes(many_faces.shell, many_faces.holes, continuity=continuity)
    f = ms.fairness_figures(res.faces, many_faces.shell, many_faces.holes)
    assert f["crease"] <= 0.1
    assert f["h_std"] <= 0.15
    assert_g1(boundary_figures(many_faces.shell, res), "box_many_faces " + continuity)


def test_smooth_holes_have_no_c1_knot_lines():
    s = samples.sphere_pentagon()
    res = cqb.fill_holes(s.shell, s.holes)
    assert ms.fairness_figures(res.faces, s.shell, s.holes)["crease"] == 0.0


def test_the_ripple_of_a_vertex_blend_falls_with_the_reference():
    """The ripple measure (the mean curvature's oscillation below an eighth of the fill,
    OCCT's curvatures) on a case that rippled: the box's vertex blend, a sphere between
    three fillets, filled as the paper's patch (reference="none", bumps at the knot
    spacing along its edges: 0.031) and as its sphere (0.0017)."""
    s = samples.box_corner()
    rip = {ref: ms.fairness_figures(cqb.fill_holes(s.shell, s.holes, reference=ref).faces, s.shell, s.holes)["ripple"]
           for ref in ("none", "quadric")}
    assert rip["none"] > 0.02 and rip["quadric"] < 0.2 * rip["none"], rip


def _diagonal(faces) -> float:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    box = Bnd_Box()
    for f in faces:
        getattr(BRepBndLib, "Add_s", getattr(BRepBndLib, "Add", None))(ms.topods(f), box)
    x0, y0, z0, x1, y1, z1 = box.Get()
    return ((x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2) ** 0.5


# the torus hexagon's patch: cross="perpendicular" (what "auto" is along a torus' edges)
# keeps it a patch; by default the hole is filled with its torus (core.analytic)
@pytest.mark.parametrize("name, bar, before, opts", [("torus_hexagon", 1e-4, 3e-4, {"cross": "perpendicular"}),
                                                     ("bspline_patchwork", 3e-4, 4e-4, {})])
def test_a_g2_fill_is_triharmonic_and_lies_on_the_removed_face(name, bar, before, opts, monkeypatch):
    """With the neighbours' curvature along every edge the fit is faired by the
    triharmonic energy (``core.fit.TRI_SHARE``), whose minimiser reproduces what the
    biharmonic interior cannot: the torus saddle's G2 fill lies 1.7e-5 of the removed
    face's size off the removed torus (OCCT's distances, BRepExtrema), where the
    thin-plate fit of the biharmonic solution lay 6.5e-4 off (the B-spline patchwork:
    1.1e-4 against 5.8e-4), with the same bars."""
    s = getattr(samples, name)()
    res = cqb.fill_holes(s.shell, s.holes, continuity="G2", **opts)
    dev = ms.deviation(res.faces, s.removed) / _diagonal(s.removed)
    assert dev <= bar, (name, dev)
    assert max_jump(s.shell, res) <= 1e-2, name
    assert_g1(boundary_figures(s.shell, res), name)
    monkeypatch.setattr(fit, "TRI_SHARE", 2.0)        # never: the thin-plate fit as before
    old = cqb.fill_holes(s.shell, s.holes, continuity="G2", **opts)
    assert ms.deviation(old.faces, s.removed) / _diagonal(s.removed) > before, name


def _rod_window():
    """A rod of radius 0.27 and length 30 with a window cut out of a quarter of its side,
    20 long: a strip 0.42 wide whose normals turn 90 degrees across it (a fillet's
    shape; the ball's fillet piece of the real-parts corpus is one such), inside one
    cylinder face."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from test_errors import open_shell
    r = 0.27
    rod = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), r, 30.0).Shape()
    tool = BRepPrimAPI_MakeBox(gp_Pnt(r * 0.5 ** 0.5, -r, 5.0), r, 2 * r, 20.0).Shape()
    shell = open_shell(rod, tool)
    return shell, cqb.find_holes(shell)


def test_a_narrow_strongly_curved_strip_is_not_flattened(monkeypatch):
    """The rod's window (a patch: no quadric reference): the fit's starting spans across
    it are far shorter than their mean and than the mesh's triangles.  Weighed at the mean
    span (core.fit.NARROW_SPAN = 0) and integrated at the triangles' centroids alone
    (core.fit.QUAD_MAX_SPLIT = 0), the fit flattened the strip and turned at its edges
    (the spread of its mean curvature over 1.5, where the cylinder's is 0 and its mean
    curvature 1.85).  Either cure alone keeps the spread below 0.5 (the energy weighed as
    if the strip were stretched across: 0.26; the triangles split where the spans are
    finer: 0.33; both, the default: 0.25), measured from OCCT's curvatures of the face,
    within the bars.  Without either (2.2 with the rows along the boundary, fit.ALONG;
    2.9 without them) the rippled face is not measured against the bars: projected onto
    it, points of the edges land 4e-3 off (its own edges lie within 1e-6 of it)."""
    shell, holes = _rod_window()

    def spread(bars: bool = True, **consts):
        with monkeypatch.context() as m:
            for k, v in consts.items():
                m.setattr(fit, k, v)
            res = cqb.fill_holes(shell, holes, reference="none")
        if bars:
            assert_g1(boundary_figures(shell, res), f"rod window {consts}")
        return ms.fairness_figures(res.faces, shell, holes)["h_std"]
    assert spread() < 0.5
    assert spread(NARROW_SPAN=0.0) < 0.5 and spread(QUAD_MAX_SPLIT=0) < 0.5
    assert spread(False, NARROW_SPAN=0.0, QUAD_MAX_SPLIT=0) > 1.5


def test_a_narrow_strip_filled_g2_is_stretched_across_as_a_g1_fill_is(monkeypatch):
    """The rod's window asked G2: its triharmonic fairness is weighed as if the strip were
    stretched across, as the thin-plate one is (core.fit.NARROW_SPAN).  Unstretched, the
    G2 fill rippled across the strip and missed the cylinder's curvature at the arcs:
    spread of its mean curvature 0.33, curvature jump 0.43, angle 0.038 deg; stretched
    0.06, 0.08 and 0.022 deg, measured from OCCT's curvatures on both sides.  The hole is
    narrower than G2 can be met at its curvature (0.42 wide, normals turning 90
    degrees: ``continuity="auto"`` gives it G1, within the bars), so only the figures'
    improvement is asserted, with the gap still within 3e-6."""
    shell, holes = _rod_window()
    with pytest.warns(cqb.FillWarning):
        res = cqb.fill_holes(shell, holes, reference="none", continuity="G2")
    h = ms.fairness_figures(res.faces, shell, holes)["h_std"]
    jump = max_jump(shell, res)
    fig = boundary_figures(shell, res)
    assert h < 0.15 and jump < 0.15 and fig.angle_deg < 0.03 and max(fig.gap, fig.pcurve_gap) < 3e-6, (h, jump, fig)
    monkeypatch.setattr(fit, "NARROW_SPAN", 0.0)
    with pytest.warns(cqb.FillWarning):
        flat = cqb.fill_holes(shell, holes, reference="none", continuity="G2")
    assert ms.fairness_figures(flat.faces, shell, holes)["h_std"] > 0.25 and max_jump(shell, flat) > 0.3


def test_a_fit_refined_finer_than_the_mesh_does_not_ripple(monkeypatch):
    """The mouse's back blend (``benchmarks/parts.py``: a blend 63 long and 11 wide laid on a
    rectangle) meets the bars only after five refinements on its own box
    (``fit.BOX_SIDE_TOL``), its spans along the sides then a twelfth of the mesh's spacing.
    Its fairness energy must reach those knot cells (``fit.QUAD_PER_SPAN``: the mesh's
    triangles split there): the ripple measure (OCCT's curvatures) is 0.0024 so, 0.048
    with the triangles' centroids alone (the spread of mean curvature 0.0094 and 0.053;
    the removed blend's own 0.008), and the fill meets the bars either way, measured from
    the shapes."""
    pytest.importorskip("build123d", reason="the modelled parts are built with build123d")
    import real_corpus as rc
    c = rc.cut(rc.by_name("mouse_back_blend"))
    figures, default = {}, fit.QUAD_MAX_SPLIT
    for split in (default, 0):
        monkeypatch.setattr(fit, "QUAD_MAX_SPLIT", split)
        res = cqb.fill_holes(c.shell, c.holes)
        assert_g1(boundary_figures(c.shell, res), f"mouse_back_blend, split {split}")
        figures[split] = ms.fairness_figures(res.faces, c.shell, c.holes)
    assert figures[default]["ripple"] <= 0.006 and figures[default]["h_std"] <= 0.015, figures
    assert figures[0]["ripple"] >= 0.02, figures
