"""The fill on the package's own sample holes (cq_biharmonic.app.samples), beyond the
referee's cases: across a seam, concave, near the equator, a slot, one circular
edge, a two-edge lens, two holes, an annulus, a vertex blend, six neighbours of
two surface types, a band around a tube, a saddle.

Every figure is measured here with OCCT calls of this test suite's own
(tests/test_fill.py: boundary_figures, check_closed_valid_solid), not read from
the package's report.
"""
import pytest

from test_fill import TopAbs_FACE, assert_g1, boundary_figures, check_closed_valid_solid, fingerprint, sub, topods

cq = pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
from cq_biharmonic import fill_holes  # noqa: E402
from cq_biharmonic.app import samples

#: Volume of the filled solid against the intact one.  The patch is not the removed
#: face unless that is a quadric (core.reference: the sphere's holes are refilled with
#: the sphere, sphere_near_equator's 145-degree cap too, which the paper's patch alone
#: made 9% flatter); where a hole removes a region of several faces it is flatter than
#: what was there.  Measured on OCP 7.9 at the defaults: box_many_faces 2.2% (a
#: ball-shaped bite out of a box corner), the rest below 0.2%.  The bounds leave room
#: above those figures.
VOLUME_RTOL = {"box_many_faces": 0.04}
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


@pytest.mark.parametrize("name", [b.__name__ for b in samples.SAMPLES])
def test_find_holes_returns_closed_wires_of_every_free_edge(name):
    from cq_biharmonic import find_holes

    from test_fill import free_edges
    s = getattr(samples, name)()
    holes = find_holes(s.shell)
    wires = [w for h in holes for w in h]
    assert all(isinstance(w, cq.Wire) and w.IsClosed() for w in wires)
    got = sorted(round(e.Length(), 9) for w in wires for e in w.Edges())
    want = sorted(round(cq.Edge(e).Length(), 9) for e in free_edges(s.shell.wrapped))
    assert got == want
    # the sample's own hole count: one loop per hole, except the multiply connected ones
    assert len(wires) == sum(len(h) for h in s.holes)


def test_a_tolerance_tighter_than_reachable_does_not_spoil_the_fill():
    """Asking for 1e-12 cannot be met by the fit (on the torus hexagon, whose edges lie 5e-8
    off their torus, neither by the torus itself); it must still give a fill as good as
    the default's (the weights stop following the tolerance), and say it missed."""
    s = samples.torus_hexagon()
    res = fill_holes(s.shell, s.holes, tolerance=1e-12)
    fig = boundary_figures(s.shell, res)
    assert fig.gap <= 1e-6 and fig.angle_deg <= 0.01, fig
    check_closed_valid_solid(res, s.volume, 1e-3)
    assert not res.report.ok and res.report.max_gap > 1e-12
