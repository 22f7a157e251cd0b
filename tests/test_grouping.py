"""The default grouping of loops into holes (fill_holes(shape) and find_holes(shape)):
loops on separate pieces of a shell that only a fill of both together can join are one
multiply connected hole; separate parts keep one hole per loop.  Measured here: the
solid's validity and volume by OCCT, the band's edges by this suite's boundary figures."""
import pytest

from test_fill import assert_g1, boundary_figures, check_closed_valid_solid

cq = pytest.importorskip("cadquery", reason="the parts are built with CadQuery (not installed here)")
import cq_biharmonic as cqb  # noqa: E402


def filleted_cylinder_without_its_top_fillet(R=5.0, H=10.0, f=1.0):
    solid = cq.Workplane().circle(R).extrude(H).faces(">Z").edges().fillet(f).val()
    torus = [fc for fc in solid.Faces() if fc.geomType() == "TORUS"]
    assert len(torus) == 1
    return solid, cq.Shell.makeShell([fc for fc in solid.Faces() if fc not in torus])


def test_a_band_between_two_pieces_is_one_hole():
    solid, shell = filleted_cylinder_without_its_top_fillet()
    holes = cqb.find_holes(shell)
    assert [len(h) for h in holes] == [2]                     # one hole, two loops
    assert holes[0][0].Length() > holes[0][1].Length()        # the longer loop first
    res = cqb.fill_holes(shell)
    assert len(res.faces) == 1
    check_closed_valid_solid(res, solid.Volume(), rtol=0.02)  # measured: 0.035%
    assert_g1(boundary_figures(shell, res), "filleted cylinder's band")
    assert any("separate pieces of the shell" in n for n in res.report.notes)


def test_separate_parts_keep_one_hole_per_loop():
    a = cq.Workplane().sphere(3.0).val()
    b = cq.Workplane().sphere(3.0).translate((20, 0, 0)).val()
    faces = []
    for s, c in ((a, (0, 0, 3)), (b, (20, 0, 3))):
        cut = s.cut(cq.Workplane().cylinder(4, 1.2).translate(c).val())
        faces += [f for f in cut.Faces() if f.geomType() == "SPHERE"]
    shell = cq.Shell.makeShell(faces)
    holes = cqb.find_holes(shell)
    assert [len(h) for h in holes] == [1, 1]
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # two closed, valid parts: nothing to warn about
        res = cqb.fill_holes(shell)
    assert len(res.faces) == 2 and not any("separate pieces" in n for n in res.report.notes)
    # one solid per part, each closed and valid, each the ball's volume (a flatter cap: within 1%)
    solids = res.shape.Solids()
    assert len(solids) == 2 and res.report.closed and res.report.valid
    for s in solids:
        assert s.isValid() and s.Volume() == pytest.approx(4 / 3 * 3.14159265 * 27, rel=0.01)
