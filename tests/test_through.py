"""fill_holes(through=[...]): points and curves inside a hole the fill passes through.

Measured here, not read from the package's report: the constraint's points projected
onto the fill by OCCT (tests/test_dropin.py's ``project``), the hole's edges by this
suite's own boundary figures (tests/test_fill.py), the filled shape's validity and
volume.
"""
import math

import numpy as np
import pytest
from test_dropin import GAP, edge_points, project

from test_fill import assert_g1, boundary_figures, check_closed_valid_solid

cq = pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
import cq_biharmonic as cqb  # noqa: E402
from cq_biharmonic.app import samples  # noqa: E402


@pytest.fixture(scope="module")
def pentagon():
    s = samples.sphere_pentagon()
    return s, cqb.fill_holes(s.shell, s.holes)


def test_a_point_pulls_the_fill_up_and_lies_on_it(pentagon):
    s, free = pentagon
    top = free.faces[0].Center()
    p = (top.x, top.y, top.z + 0.8)
    res = cqb.fill_holes(s.shell, s.holes, through=[p])
    assert project(free.faces[0], [p])[0][0] > 0.3            # the free fill passes about 0.5 below it
    assert project(res.faces[0], [p])[0][0] <= GAP
    assert_g1(boundary_figures(s.shell, res), "sphere_pentagon through a point")
    check_closed_valid_solid(res, s.volume, rtol=0.05)
    # the report names it and measures it the same way
    (t,) = res.report.through
    assert t.ok and t.gap <= GAP and "through point 0" in t.label and res.report.ok
    assert "through" in str(res.report) and res.report.to_dict()["through"][0]["gap"] == t.gap


def test_a_curve_lies_on_the_fill_at_100_points(pentagon):
    s, _ = pentagon
    z = 9.68
    arc = cq.Edge.makeThreePointArc(cq.Vector(-2, 0, z - 0.1), cq.Vector(0, 0.3, z + 0.5),
                                    cq.Vector(2, 0.2, z - 0.05))
    res = cqb.fill_holes(s.shell, s.holes, through=[arc])
    d, _ = project(res.faces[0], edge_points(arc, 100))
    assert d.max() <= GAP, d.max()
    assert_g1(boundary_figures(s.shell, res), "sphere_pentagon through an arc")


def test_a_point_with_a_normal(pentagon):
    s, free = pentagon
    top = free.faces[0].Center()
    p, n = (top.x + 1.0, top.y, top.z + 0.2), (0.3, 0.1, 1.0)
    res = cqb.fill_holes(s.shell, s.holes, through=[(p, n)])
    d, normals = project(res.faces[0], [p])
    want = np.array(n) / np.linalg.norm(n)
    assert d[0] <= GAP and math.degrees(math.acos(min(1.0, abs(normals[0] @ want)))) <= 0.01


def test_constraints_per_hole():
    s = samples.sphere_two_holes()
    free = cqb.fill_holes(s.shell, s.holes)
    c0, c1 = (f.Center() for f in free.faces)
    p0 = (c0.x * 1.02, c0.y * 1.02, c0.z * 1.02)              # a little outside the sphere, over hole 0
    p1 = (c1.x * 1.02, c1.y * 1.02, c1.z * 1.02)
    for through in ([[p0], [p1]], {0: [p0], 1: [p1]}):
        res = cqb.fill_holes(s.shell, s.holes, through=through)
        assert project(res.faces[0], [p0])[0][0] <= GAP and project(res.faces[1], [p1])[0][0] <= GAP
        assert [t.hole for t in res.report.through] == [0, 1]
    with pytest.raises(cqb.FillError, match="one list of points and curves per hole"):
        cqb.fill_holes(s.shell, s.holes, through=[p0])
    with pytest.raises(cqb.FillError, match="hole index 5"):
        cqb.fill_holes(s.shell, s.holes, through={5: [p0]})


def test_constraints_outside_the_hole_are_refused_by_name(pentagon):
    s, _ = pentagon
    with pytest.raises(cqb.FillError, match=r"through point 0 at \(9, 0, 0\) lies outside the hole"):
        cqb.fill_holes(s.shell, s.holes, through=[(9, 0, 0)])
    # a curve that runs out of the hole across its edge
    long = cq.Edge.makeLine(cq.Vector(0, 0, 9.9), cq.Vector(9, 0, 4.4))
    with pytest.raises(cqb.FillError, match="through curve 0 .* lies outside the hole"):
        cqb.fill_holes(s.shell, s.holes, through=[long])


@pytest.mark.parametrize("bad, message", [
    ("abc", "through must be a list"),
    ([(1, 2)], "through item 0: expected a point"),
    ([(float("nan"), 0, 0)], "non-finite"),
    ([((0, 0, 10), (0, 0, 0))], "is not a direction"),
    ([None], "through item 0"),
])
def test_bad_constraints_are_refused_before_any_fill(pentagon, bad, message, monkeypatch):
    from cq_biharmonic.occt import hole
    s, _ = pentagon

    def no_fill(*a, **k):
        raise AssertionError("the fill started before the constraints were checked")
    monkeypatch.setattr(hole, "_fill", no_fill)
    with pytest.raises(cqb.FillError, match=message):
        cqb.fill_holes(s.shell, s.holes, through=bad)
