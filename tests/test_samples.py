"""The fill on the package's own sample holes (cq_biharmonic.samples), beyond the
referee's cases: across a seam, concave, near the equator, a slot, one circular
edge, a two-edge lens, two holes, an annulus, a vertex blend, six neighbours of
two surface types, a band around a tube, a saddle.

Every figure is measured here with OCCT calls of this test suite's own
(tests/test_fill.py: boundary_figures, check_closed_valid_solid), not read from
the package's report.
"""
import pytest

from test_fill import (TopAbs_FACE, assert_g1, boundary_figures, check_closed_valid_solid, fingerprint,
                       sub, topods)

cq = pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
from cq_biharmonic import fill_holes, samples  # noqa: E402

#: Volume of the filled solid against the intact one.  The biharmonic patch is not
#: the removed face: where a hole removes a large curved region the patch is
#: flatter than what was there.  Measured on OCP 7.9 at the defaults:
#: sphere_near_equator 9.0% (a 145-degree cap replaced by a fair patch tangent to
#: the rim), box_many_faces 2.2% (a ball-shaped bite out of a box corner), the
#: rest below 0.2%.  The bounds leave room above those figures.
VOLUME_RTOL = {"sphere_near_equator": 0.12, "box_many_faces": 0.04}
DEFAULT_VOLUME_RTOL = 0.01


@pytest.fixture(scope="module", params=[b.__name__ for b in samples.SAMPLES])
def filled(request):
    s = getattr(samples, request.param)()
    before = fingerprint(s.shell)
    res = fill_holes(s.shell, s.holes)
    return s, res, before, fingerprint(s.shell)


def test_one_closed_valid_solid(filled):
    s, res, *_ = filled
    check_closed_valid_solid(res, s.volume, VOLUME_RTOL.get(s.name, DEFAULT_VOLUME_RTOL))
    assert len(res.faces) == len(s.holes)
    assert len(sub(topods(res.shape), TopAbs_FACE)) == len(sub(s.shell.wrapped, TopAbs_FACE)) + len(s.holes)


def test_gap_and_angle_within_tolerance(filled):
    s, res, *_ = filled
    assert_g1(boundary_figures(s.shell, res), s.name)


def test_report_says_ok(filled):
    s, res, *_ = filled
    assert res.report.ok, str(res.report)


def test_input_unchanged(filled):
    _, _, before, after = filled
    assert before == after
