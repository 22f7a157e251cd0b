"""Ribbon file readers against values read off the example files by hand."""
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic.errors import FillError
from cq_biharmonic.patches.ribbonfiles import box_corner_ribbons, read_ribbons

DATA = Path(__file__).parent / "data"


def _corners_close(loop, tol):
    return max(np.linalg.norm(a.points[0, -1] - b.points[0, 0]) for a, b in zip(loop, loop[1:] + loop[:1])) < tol


def test_gbs_doublevb():
    f = read_ribbons(DATA / "DoubleVB.gbs")
    assert f.format == "gbs" and len(f.loops) == 1 and len(f.loops[0]) == 8
    assert f.header == {"weight_type": 1, "domain_type": 3, "dilation": 0.0, "tolerance": 0.0}
    np.testing.assert_array_equal(f.center, [0, 0, 0])
    r0, r1, r3 = f.loops[0][0], f.loops[0][1], f.loops[0][3]
    assert (r0.s_degree, r0.h_degree, r0.layers) == (3, 3, 2)
    np.testing.assert_allclose(r0.knots, [0, 0, 0, 0, 0.46556015, 1, 1, 1, 1])
    assert r0.points.shape == (2, 5, 3)
    np.testing.assert_allclose(r0.points[0, 0], [-206.04007450, 81.92966019, 89.64140148])
    np.testing.assert_allclose(r0.points[1, 4], [-108.924, 20.8585, 120.0])
    # second side: two interior knots, 6 points per row
    np.testing.assert_allclose(r1.knots[4:6], [0.43430973, 0.56366658])
    np.testing.assert_allclose(r1.points[0, 2], [-78.74485693, -40.53151755, 120.0])
    # the fourth side has 3 layers
    assert r3.layers == 3 and r3.points.shape == (3, 5, 3)
    assert _corners_close(f.loops[0], 1e-4)
    assert f.trailer[0] == ["#"] and len(f.trailer[1]) == 8


def test_mgbs_patch1():
    f = read_ribbons(DATA / "patch-1.mgbs")
    assert [len(l) for l in f.loops] == [4]
    r = f.loops[0][2]
    assert (r.s_degree, r.h_degree, r.layers) == (3, 3, 2)
    np.testing.assert_allclose(r.points[0, 0], [-0.7666666666666667, 0.7666666666666667, 0.5333333333333333])
    np.testing.assert_allclose(r.points[1, 3], [0.6885, 1.077, 0.22299999999999998])
    assert f.trailer == [["400", "200"]]
    assert _corners_close(f.loops[0], 1e-12)


def test_mlp_threeloops():
    f = read_ribbons(DATA / "threeloops.mlp")
    assert [len(l) for l in f.loops] == [4, 4, 4]
    r = f.loops[0][0]
    assert (r.s_degree, r.layers, r.points.shape) == (4, 2, (2, 5, 3))
    np.testing.assert_allclose(r.knots, [0] * 5 + [1] * 5)
    np.testing.assert_allclose(r.points[0, 0], [-98, 60, 0])     # the ignored pair is skipped
    np.testing.assert_allclose(r.points[1, 0], [-98, 30, 0])
    inner = f.loops[2][1]
    np.testing.assert_allclose(inner.points[1, 2], [87.5, 0, 35])
    for loop in f.loops:
        assert _corners_close(loop, 1e-12)


def test_cgb_pocket():
    f = read_ribbons(DATA / "Pocket.cgb")
    assert len(f.loops[0]) == 8
    np.testing.assert_allclose(f.center, [75.1288, 29.8916, 26.8648])
    r = f.loops[0][0]
    assert (r.s_degree, r.h_degree, r.points.shape) == (5, 5, (2, 6, 3))
    np.testing.assert_allclose(r.points[0, 5], [83.9708, 142.896, 8.24165])
    np.testing.assert_allclose(r.points[1, 0], [129.57222646, 98.81638184, 2.76275265])
    assert _corners_close(f.loops[0], 1e-9)


def test_gbp_pocket6():
    f = read_ribbons(DATA / "Pocket6.gbp")
    ribs = f.loops[0]
    assert len(ribs) == 6 and all(r.points.shape == (2, 4, 3) for r in ribs)
    # the net's first points: side 0, layer 0, columns 0..2
    np.testing.assert_allclose(ribs[0].points[0, :3], [[132.191, 109.775, 3.38065],
                                                     [116.173, 121.551, 17.7811],
                                                     [101.682, 131.09, 18.726]])
    # column 3 of side 0 is side 1's corner; every corner is shared
    np.testing.assert_allclose(ribs[0].points[0, 3], [83.9708, 142.896, 8.24165])
    assert _corners_close(ribs, 1e-12)
    # the twist points are shared too: side 0 (col 3, layer 1) = side 1 (col 1, layer 0)
    for i in range(6):
        a, b = ribs[i], ribs[(i + 1) % 6]
        np.testing.assert_allclose(a.points[1, 3], b.points[0, 1])
        np.testing.assert_allclose(a.points[1, 2], b.points[1, 1])


def test_box_corner():
    ribs = box_corner_ribbons(2.0)
    assert _corners_close(ribs, 1e-12)
    s = np.linspace(0, 1, 101)
    for r in ribs:
        assert np.abs(np.linalg.norm(r.boundary(s), axis=1) - 2.0).max() < 4e-6
    # neighbouring ribbons share their tangent planes at the corners (clamped B-spline ends:
    # the tangent is along the first/last control leg, the cross derivative row 1 - row 0)
    def unit(v):
        return v / np.linalg.norm(v)
    for a, b in zip(ribs, ribs[1:] + ribs[:1]):
        Pa, Pb = a.points, b.points
        na = unit(np.cross(Pa[0, -1] - Pa[0, -2], Pa[1, -1] - Pa[0, -1]))
        nb = unit(np.cross(Pb[0, 1] - Pb[0, 0], Pb[1, 0] - Pb[0, 0]))
        assert np.linalg.norm(np.cross(na, nb)) < 1e-12 and na @ nb > 0


@pytest.mark.parametrize("name, text, line, words", [
    ("bad.gbs", "1\n3\n0\n0\n4\n0 0 0\n3 3 2\n0 0 0 0 1 1 1 x\n", 8, "not a number"),
    ("bad.gbs", "1\n3\n0\n0\n4\n0 0 0\n3 3 2\n0 0 0 0 1 1 1 1\n1 2 3\n", 10, "truncated"),
    ("bad.gbs", "1\n3\n0\n0\nfour\n", 5, "number of sides"),
    ("bad.gbs", "1\n3\n0\n0\n4\n0 0 0\n3 3 2\n0 0 1 0 1 1 1 1\n", 8, "decreases"),
    ("bad.mgbs", "1\n4\n3 3 2 0\n0 0 0 0 1 1 1 1\n1 2 3\n", 6, "truncated"),
    ("bad.mlp", "1\n3\n2\n0 0 1 2 3 4 5 6\n0 0 1 2 3 4 5 6 7\n", 5, "8 numbers"),
    ("bad.mlp", "1\n3\n1\n", 3, "number of control points"),
    ("bad.cgb", "1\n3\n0\n0\n3\n0 0 0\n3 1\n", 7, "layers"),
    ("bad.gbp", "6 3\n0 0 0\n1 2 3\n", 4, "truncated"),
])
def test_malformed_files_name_the_line(tmp_path, name, text, line, words):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(FillError) as e:
        read_ribbons(p)
    msg = str(e.value)
    assert f"line {line}" in msg and words in msg and name in msg


def test_unknown_and_missing(tmp_path):
    with pytest.raises(FillError, match="unknown ribbon file type"):
        read_ribbons(tmp_path / "x.obj")
    with pytest.raises(FillError, match="cannot read"):
        read_ribbons(tmp_path / "missing.gbs")
