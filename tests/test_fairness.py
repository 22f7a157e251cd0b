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
