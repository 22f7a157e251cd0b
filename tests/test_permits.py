"""What a hole's data permit (``cq_biharmonic.occt.permits``), and the fill held to it.

The package measures, before it fills, where the data themselves permit less than the
tolerances: corners where the hole's faces meet at an angle (no surface is tangent to
both there), corners whose edges' ends are apart, edges lying off their faces.  These
are checked against independent measures: the prism's own turn at a crease, and the
benchmark's measure of the data (``benchmarks/_measure.DataPermits``, which reads the
edges' curves at their shared vertices and takes nothing from the package).  Then the
report: within a corner's reach an edge is held to the corner's angle, beyond it to the
tolerances, and ``report.ok`` says so for exactly the edges that meet that, as an
independent measurement of the result on the same terms confirms.
"""
from __future__ import annotations

import math
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import cq_biharmonic as cqb
from cq_biharmonic.app.api import _options
from cq_biharmonic.occt import hole as fill_module
from cq_biharmonic.occt import permits
from cq_biharmonic.occt.loops import Topology, loops_of

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from test_errors import crease_shell  # noqa: E402

import _measure as ms  # noqa: E402
import real_corpus as rc  # noqa: E402
from test_fill import boundary_figures, fingerprint, fold_first_fit  # noqa: E402

needs_models = pytest.mark.skipif(not rc.models_present(),
                                  reason=f"the real models' folder {rc.DEFAULT_FOLDER} is absent (it is not "
                                         "part of the repository)")


def _measured(shell, wires):
    """The package's Permits of the hole bounded by ``wires`` of ``shell`` (G1 everywhere)."""
    topo = Topology(shell)
    loops = [lp for w in wires for lp in loops_of(topo, w)]
    smp = fill_module._sample(loops, _options("G1", 1.0, 1e-6, 0.01, 1500, "auto"))
    return permits.measure(loops, smp.ribs, lambda le: True)


def test_an_edges_offset_is_measured_once_per_sampling(monkeypatch):
    """permits.measure with ``offsets`` (the sampling's own dict) measures each edge's
    offset from its face once: a second call on the same samples (auto's crease test, then
    the fill's permits) takes them from there, with the same figures as without it."""
    shell = crease_shell()                 # built with OCP alone: both environments
    topo = Topology(shell)
    loops = [lp for h in cqb.find_holes(shell) for w in h for lp in loops_of(topo, w)]
    smp = fill_module._sample(loops, _options("G1", 1.0, 1e-6, 0.01, 1500, "auto"))
    plain = permits.measure(loops, smp.ribs, lambda le: True)
    calls = []
    real = permits._offset

    def counted(le, r):
        calls.append(le.index)
        return real(le, r)
    monkeypatch.setattr(permits, "_offset", counted)
    first = permits.measure(loops, smp.ribs, lambda le: True, offsets=smp.offsets)
    second = permits.measure(loops, smp.ribs, lambda le: True, 1e-6, 0.01, offsets=smp.offsets)
    edges = [le.index for lp in loops for le in lp.edges]
    assert sorted(calls) == sorted(edges) and len(edges) == 2
    assert first.offsets == second.offsets == plain.offsets and set(smp.offsets) == set(edges)


def test_a_crease_corner_is_the_prism_s_turn():
    """A round hole across an edge of an 18-sided prism: the loop's two corners are where it
    crosses the prism's edge, and the faces there meet at the prism's turn, 360/18 = 20
    degrees; the edges meet (no gap) and lie on their faces."""
    shell = crease_shell()
    wires = [w for h in cqb.find_holes(shell) for w in h]
    p = _measured(shell, wires)
    assert len(p.corners) == 2
    for c in p.corners:
        assert abs(c.angle_deg - 20.0) < 1e-6, c
        assert c.gap == 0.0
    assert all(o == 0.0 for o in p.offsets.values()), p.offsets
    assert p.limited(1e-6, 0.01) and not p.limited(1e-6, 25.0)


def _bottle(name):
    return rc.cut(rc.by_name(name))


@pytest.mark.parametrize("name", ["bottle_shoulder", "bottle_shoulder_fillet"])
def test_corner_gaps_agree_with_an_independent_measure(name):
    """The bottle's shoulder (a loft, filleted) has hole corners whose edges' ends lie up to
    1.5e-2 apart (inside their vertices' tolerance): the package's corner gaps are the
    benchmark's, read at the shared vertices' parameters, and the corner angles agree."""
    c = _bottle(name)
    ours = _measured(c.shell, [w for h in c.holes for w in h])
    theirs = ms.DataPermits(c.shell, c.holes, 0.0, 0.0)
    got = sorted(x.gap for x in ours.corners)
    want = sorted(c[1] if c[1] > permits.GAP_FLOOR else 0.0 for c in theirs.corners)
    assert len(got) == len(want) == 4
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    assert max(got) > 1e-3                      # the data really are apart somewhere
    np.testing.assert_allclose(sorted(x.angle_deg for x in ours.corners),
                               sorted(c[2] for c in theirs.corners), atol=1e-6)
    # and the angle each edge's face must turn by at the corner, from the edges' tangents
    np.testing.assert_allclose(sorted(a for x in ours.corners for a in x.sides),
                               sorted(a for c in theirs.corners for a in c[5]), atol=1e-6)


def test_edges_are_held_to_what_the_data_permit():
    """The bottle's neck fillet meets its neighbours at corners whose faces are 0.6 to 0.7
    degrees apart: no fill is within 0.01 degrees there.  The report holds those edges to
    the corners' angle near them (naming the corner) and to the tolerances elsewhere; it
    is ok, and an independent measurement on the same terms agrees point by point."""
    c = _bottle("bottle_neck_fillet")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                   # within what the data permit: no warning
        res = cqb.fill_holes(c.shell, c.holes, strict=True)
    rep = res.report
    assert rep.ok and rep.max_angle_deg > 0.1, str(rep)
    # the edges along the fillet's short sides reach their corners' angle, and say so
    worst = [e for e in rep.edges if e.angle_deg > 0.1]
    assert worst and all(e.limit.startswith("the corner of edges") and e.angle_deg <= e.angle_allowed
                         for e in worst), str(rep)
    assert any("their faces meet at 0.6" in n for n in rep.notes), rep.notes
    data = ms.DataPermits(c.shell, c.holes, rep.tolerance, rep.angle_tolerance)
    rows = ms.edge_figures(ms.faces_in(res.shape, res.faces), c.shell, c.holes, n=50, permits=data)
    assert all(r["within_data"] for r in rows), rows
    assert max(r["angle_deg"] for r in rows) > 0.1       # the bars alone would fail it
    own = []
    ms.own_edge_gap(ms.faces_in(res.shape, res.faces), points=own)
    assert all(d <= data.allow(p)[0] for p, d in own)


def test_across_a_crease_position_is_kept_and_the_normal_is_what_the_data_force():
    """Across the prism's crease the loop kinks at its two corners: a tangent-continuous
    fill must hold both edges' tangents in its tangent plane there, so its normal is
    their cross product, 90 degrees from both faces (the package and the independent
    measure agree on that).  The fill keeps its position (measured independently: within
    1e-5, where it missed by 3e-3 when the rows fought at the corners), turns its normal
    as forced at the corners and back within their reach, and says so; the bars' 1e-6 it
    misses by a few times near the corners, with a warning."""
    shell = crease_shell()
    wires = [w for h in cqb.find_holes(shell) for w in h]
    p = _measured(shell, wires)
    for c in p.corners:
        assert c.sides == pytest.approx((90.0, 90.0), abs=1e-6), c
    theirs = ms.DataPermits(shell, [wires], 1e-6, 0.01)
    assert all(s == pytest.approx(90.0, abs=1e-6) for c in theirs.corners for s in c[5])
    with pytest.warns(cqb.FillWarning):
        res = cqb.fill_holes(shell)
    fig = boundary_figures(shell, res)
    assert fig.gap <= 1e-5 and fig.pcurve_gap <= 1e-5, fig
    assert any("their faces meet at 20 deg" in n and "turns from the faces by up to 90 and 90 deg" in n
               for n in res.report.notes), res.report.notes
    rows = ms.edge_figures(ms.faces_in(res.shape, res.faces), shell, [wires], n=50, permits=theirs)
    assert max(r["beyond_deg"] for r in rows) < 0.5, rows       # the angle is what the data force


def test_mended_data_meet_at_the_corner_and_are_the_edges_beyond_its_reach():
    """Permits.points and normals on a corner of two edges whose ends are 0.02 apart and
    whose faces meet at 10 degrees: at the corner both edges' points are the middle of the
    ends and their normals the corner's normal; from the reach on they are the edges' own;
    in between they move monotonically (a smoothstep) and stay unit."""
    a_end, b_start = np.array([0.0, 0.0, 0.0]), np.array([0.02, 0.0, 0.0])
    na = np.array([0.0, 0.0, 1.0])
    th = math.radians(10.0)
    nb = np.array([0.0, math.sin(th), math.cos(th)])
    nc = np.array([0.0, math.sin(th / 2), math.cos(th / 2)])
    c = permits.Corner(0.5 * (a_end + b_start), 0.02, 10.0, (1, 2), 1.0, nc, (5.0, 5.0), (na, nb), (a_end, b_start))
    p = permits.Permits({1: 0.0, 2: 0.0}, [c])
    s = np.linspace(0.0, 1.5, 16)
    XA = a_end - np.column_stack((s, 0 * s, 0 * s))                 # edge 1 arrives along +x
    XB = b_start + np.column_stack((s, 0 * s, 0 * s))               # edge 2 leaves along +x
    MA, MB = p.points(1, XA), p.points(2, XB)
    np.testing.assert_allclose(MA[0], c.point, atol=1e-15)
    np.testing.assert_allclose(MB[0], c.point, atol=1e-15)
    far = np.linalg.norm(XA - c.point, axis=1) >= 1.0
    np.testing.assert_array_equal(MA[far], XA[far])
    shift = np.linalg.norm(MA - XA, axis=1)
    assert np.all(np.diff(shift) <= 1e-15)
    NA = p.normals(1, XA, np.tile(na, (len(s), 1)))
    np.testing.assert_allclose(NA[0], nc, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(NA, axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(NA[far], np.tile(na, (int(far.sum()), 1)))
    turn = np.degrees(np.arccos(np.clip(NA @ na, -1, 1)))
    assert turn[0] == pytest.approx(5.0, abs=1e-6) and np.all(np.diff(turn) <= 1e-9)
    # the allowance: the corner's gap and its side's angle (plus the tolerance) near it
    g, ang, why = p.allowance(1, XA, 1e-6, 0.01)
    assert g[0] == 0.02 and ang[0] == pytest.approx(5.01) and why[0].startswith("the corner of edges 1 and 2")
    assert g[-1] == 1e-6 and ang[-1] == 0.01 and why[-1] == ""
    # which points are moved (the fit's rows along the edges leave those out)
    np.testing.assert_array_equal(p.moved(1, XA), np.linalg.norm(MA - XA, axis=1) > 0)
    assert p.moved(1, XA)[0] and not p.moved(1, XA)[far].any() and not p.moved(3, XA).any()


def test_the_corner_normal_is_forced_only_where_the_loop_turns():
    """Where the loop turns, both edges' tangents lie in the fill's tangent plane: its normal
    is their cross product (on the faces' side); where it runs on (turns by 5 degrees or
    less), no normal is forced and the fill may lie between the faces."""
    na, nb = np.array([0.0, 0.0, 1.0]), np.array([0.0, math.sin(0.2), math.cos(0.2)])
    ta, tb = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.3])
    n = permits._corner_normal(ta, tb, na, nb)
    want = np.cross(ta, tb) / np.linalg.norm(np.cross(ta, tb))
    np.testing.assert_allclose(n, want if want @ (na + nb) > 0 else -want, atol=1e-12)
    tb = np.array([1.0, math.tan(math.radians(4.0)), 0.0])
    assert permits._corner_normal(ta, tb, na, nb) is None


@needs_models
def test_where_an_edge_leaves_its_face_s_plane_at_a_turning_corner_the_normal_is_forced():
    """The hammer's B-spline face: at its corners the faces' normals agree, but the edges
    (0.13 off their faces) leave the faces' tangent planes there, so the plane of the two
    edges' tangents, which a tangent-continuous fill has at the corner, is 0.16 to 0.2
    degrees off both faces.  The package forces that normal and allows that angle beside
    the corner; the benchmark's independent measure (OCCT's tangents and normals at the
    vertices) finds the same angles."""
    c = rc.cut(rc.by_name("hammer_bspline"))
    p = _measured(c.shell, c.holes[0])
    forced = [k for k in p.corners if k.normal is not None]
    assert len(forced) == 4 and all(k.angle_deg < 0.01 < min(k.sides) for k in forced), p.corners
    data = ms.DataPermits(c.shell, c.holes, 1e-6, 0.01)
    theirs = sorted(max(k[5]) for k in data.corners)
    ours = sorted(max(k.sides) for k in forced)
    np.testing.assert_allclose(ours, theirs, rtol=0.05)


@needs_models
def test_no_corner_normal_is_forced_where_a_face_s_normal_degenerates():
    """The valve body's vertex blend meets one of its neighbours where that face's normal
    degenerates (NaN at the vertex): no normal is forced there (a NaN normal once made it
    180 degrees off that face, and continuity "auto" left the edge G0, the fill 37
    degrees off the face)."""
    c = rc.cut(rc.by_name("valve_body_corner"))
    p = _measured(c.shell, c.holes[0])
    assert all(k.normal is None for k in p.corners), p.corners
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    assert all(e.continuity == "G1" for e in res.report.edges), str(res.report)


def _face_pleat_deg(face, n: int = 60) -> float:
    """The largest angle (degrees) between the normals of neighbouring points of a grid of
    n x n over the face's parameter box, both points inside the trimmed face (OCCT's own
    classifier and derivatives): near 180 where the surface folds over."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepClass import BRepClass_FaceClassifier
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.BRepTools import BRepTools
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_IN

    from cq_biharmonic.occt.compat import static
    u0, u1, v0, v1 = static(BRepTools, "UVBounds")(face)
    us, vs = np.linspace(u0, u1, n), np.linspace(v0, v1, n)
    s = BRepAdaptor_Surface(face)
    N = np.full((n, n, 3), np.nan)
    for i, u in enumerate(us):
        for j, v in enumerate(vs):
            p = BRepLProp_SLProps(s, u, v, 1, 1e-9)
            if p.IsNormalDefined():
                d = p.Normal()
                N[i, j] = (d.X(), d.Y(), d.Z())
    inside: dict = {}

    def ins(i, j):
        if (i, j) not in inside:
            inside[i, j] = BRepClass_FaceClassifier(face, gp_Pnt2d(us[i], vs[j]), 1e-9).State() == TopAbs_IN
        return inside[i, j]
    angles = []
    for di, dj in ((1, 0), (0, 1)):
        c = (N[di:, dj:] * N[:n - di, :n - dj]).sum(-1)
        for i, j in zip(*np.nonzero(np.isfinite(c))):
            angles.append((float(np.degrees(np.arccos(np.clip(c[i, j], -1, 1)))), i, j, di, dj))
    # the largest angles first: the first pair with both points inside the face decides
    for a, i, j, di, dj in sorted(angles, reverse=True):
        if ins(i + di, j + dj) and ins(i, j):
            return a
    return 0.0


def test_a_fit_folded_inside_is_filled_again_or_refused(monkeypatch):
    """The mouse's back group: the fill may not fold over inside the hole, where the edges'
    checks cannot see it (measured on the final face: neighbouring normals over a 120 x 120
    grid of its trimmed parameter box stay within 90 degrees; the fill at the default
    resolution folded there: 173 degrees, returned without an error before).  A fit that
    folds inside is filled again at another resolution (the notes say so), then with the
    other planar domains, and refused when every one folds."""
    from cq_biharmonic.app import api
    from cq_biharmonic.core.patch import Patch
    c = _bottle("mouse_back_group")
    # its fill lies 6e-4 off two edges, which is refused (the test below); that guard is
    # set aside here, where the pleat inside is what is looked at
    monkeypatch.setattr(api, "WRONG_GAP_FACTOR", math.inf)
    monkeypatch.setattr(api, "WRONG_ANGLE_FACTOR", math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    assert _face_pleat_deg(ms.topods(res.faces[0]), 120) < 90.0
    calls = fold_first_fit(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(crease_shell(), continuity="G1")
    assert len(calls) == 2 and calls[1] > 2 * calls[0]
    assert any("the fill folded over inside the hole" in n and "filled at resolution 3750" in n
               for n in res.report.notes), res.report.notes
    monkeypatch.setattr(Patch, "fold", lambda self, U, surf: (170.0, 0))
    with pytest.raises(cqb.FillError, match=r"hole 0 .*folds over inside the hole near \(.*at resolution 1500 and "
                                            r"at 3750, 750; with domain='project', domain='rectangle', "
                                            r"domain='polygon' it folds or cannot be filled as well; no fill is "
                                            r"returned"):
        cqb.fill_holes(crease_shell(), continuity="G1")


def _independent_beyond(res, c) -> tuple[float, float]:
    """(gap, angle in degrees) by which the fill of ``res`` goes beyond what the data permit
    at worst, measured by the benchmark's code from the shapes alone."""
    data = ms.DataPermits(c.shell, c.holes, res.report.tolerance, res.report.angle_tolerance)
    rows = ms.edge_figures(ms.faces_in(res.shape, res.faces), c.shell, c.holes, n=200, permits=data)
    return max(r["beyond_gap"] for r in rows), max(r["beyond_deg"] for r in rows)


def test_a_fill_far_beyond_what_the_data_permit_is_refused(monkeypatch):
    """The bottle's shoulder group (a loft and its fillets; benchmarks/parts.py) with its
    shallow corners not breaks of the fit and its fairness energy at the mesh triangles'
    centroids alone (as before both were: SHALLOW_CORNER_DEG = 0, QUAD_MAX_SPLIT = 0;
    with either cure it fills): every fill
    tried (the auto domain, the other domains, 2.5 times the resolution) lies about 1.2e-4
    off two of its edges where the data permit the tolerance: more than WRONG_GAP_FACTOR
    (100) times the tolerance beyond what the data permit, a wrong result.  It is refused
    whatever ``strict`` says, naming the hole, the edge (a point on it), the figures, what
    was tried and what to do; the input is not modified.  The refused fill really is that
    far off: let through, the benchmark's own measure (200 points per edge) finds it more
    than 50 times the tolerance beyond what the data permit, within a factor 2 of the
    package's figure; and the tolerance the message names accepts it (with a warning)."""
    from cq_biharmonic.app import api
    from cq_biharmonic.core import fit
    from cq_biharmonic.occt import hole
    monkeypatch.setattr(hole, "SHALLOW_CORNER_DEG", 0.0)
    monkeypatch.setattr(fit, "QUAD_MAX_SPLIT", 0)
    factor = api.WRONG_GAP_FACTOR
    c = _bottle("bottle_shoulder_group")
    before = fingerprint(c.shell)
    for strict in (False, True):
        with pytest.raises(cqb.FillError, match=r"hole 0: the fill misses edge \d+ \(through \(.*\)\): it lies up "
                                                r"to 1\.\d+e-04 off it, .* beyond the 1\.00e-06 the data permit there "
                                                r".*no fill is returned \(also tried domain='develop': \w[\w ]*; "
                                                r"domain='rectangle': \w[\w ]*; domain='polygon': \w[\w ]*; "
                                                r"resolution=3750: misses too\)\.  Try "
                                                r"filling it in smaller holes; "
                                                r"tolerance=0\.0001\d accepts") as err:
            cqb.fill_holes(c.shell, c.holes, strict=strict)
    assert fingerprint(c.shell) == before
    monkeypatch.setattr(api, "WRONG_GAP_FACTOR", math.inf)
    with pytest.warns(cqb.FillWarning):
        res = cqb.fill_holes(c.shell, c.holes)
    gap_beyond, _ = _independent_beyond(res, c)
    # 200 points per edge along the hole's edges (the package also measures along the fill's own)
    assert gap_beyond > 50 * res.report.tolerance, (gap_beyond, str(res.report))
    said = float(re.search(r"off it, ([0-9.e+-]+) beyond the", str(err.value)).group(1))
    assert said == pytest.approx(gap_beyond, rel=0.5), (said, gap_beyond)
    monkeypatch.setattr(api, "WRONG_GAP_FACTOR", factor)
    accept = float(re.search(r"tolerance=([0-9.e-]+) accepts", str(err.value)).group(1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes, tolerance=accept)
    assert res.report.closed and res.report.valid
    assert _independent_beyond(res, c)[0] < 2 * accept


def test_a_fill_far_off_is_filled_again_and_kept_when_the_next_one_is_not(monkeypatch):
    """The bracket's corner group (four faces round a corner; benchmarks/parts.py): at the
    default resolution the fill lies 1.0e-4 off one edge, just beyond the far-miss limit
    (100 times the 1e-6 the data permit there); filled again (the other domain, then 2.5
    times the resolution) it lies within 8e-5 (a miss, returned with a warning, not a far
    one), and that fill is returned with a note saying so.  The independent measure agrees
    that it is not far off.  (That was before the fit held its pace along the edges,
    fit.ALONG, which brings the first fill within 7e-5; the rows are left out here, so
    that the first fill misses by far as it did.)"""
    from cq_biharmonic.core import fit
    c = _bottle("bracket_corner_group")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    assert not [n for n in res.report.notes if "by far" in n] and res.report.max_gap < 1e-4, str(res.report)
    monkeypatch.setattr(fit, "ALONG", 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    notes = [n for n in res.report.notes if "by far" in n]
    assert len(notes) == 1 and re.search(r"with domain '\w+' at resolution 1500 the fill missed edge \d+ by far "
                                         r"\(gap 1\.\d+e-04, .*filled with (domain='\w+'|resolution=3750) instead",
                                         notes[0]), res.report.notes
    assert res.report.closed and res.report.valid and res.report.max_gap < 1e-4, str(res.report)
    gap_beyond, deg_beyond = _independent_beyond(res, c)
    assert gap_beyond < 1e-4 and deg_beyond < 0.5


def test_an_edge_tilted_off_its_face_permits_its_tilt():
    """An edge whose tangent leaves its face's tangent plane by an angle b (here the
    samples climb at b = 2 degrees over a face of normal z) cannot lie in the tangent
    plane of a fill that has the face's normal: the tilt is b (to 1e-9), and the angle
    allowed along the edge is b plus the angle tolerance at the nearest sample; an edge
    on its face (tilt 0) adds nothing, nor does a G0 edge (the normal is not asked)."""
    from cq_biharmonic.occt.ribbons import EdgeRibbon
    b = math.radians(2.0)
    s = np.linspace(0.0, 1.0, 11)
    up = np.minimum(s, 0.5)                                  # climbs on the first half, then runs flat
    X = np.column_stack((s, 0 * s, up * math.tan(b)))
    D = np.column_stack((np.ones_like(s), 0 * s, np.where(s < 0.5, math.tan(b), 0.0)))
    N = np.tile([0.0, 0.0, 1.0], (len(s), 1))
    r = EdgeRibbon(s, X, D, N, np.tile([0.0, 1.0, 0.0], (len(s), 1)))
    tilt = permits._tilt_deg(r)
    np.testing.assert_allclose(tilt, np.where(s < 0.5, 2.0, 0.0), atol=1e-9)
    p = permits.Permits(tilts={7: (X, tilt)})
    gap, ang, why = p.allowance(7, X[[1, 8]] + 1e-4, 1e-6, 0.01)
    np.testing.assert_allclose(ang, [2.01, 0.01], atol=1e-9)
    assert why[0] == "edge 7 leaves its face's tangent plane by 2 deg" and why[1] == ""
    np.testing.assert_allclose(gap, 1e-6)
    assert p.limited(1e-6, 0.01) and not p.limited(1e-6, 5.0)
    assert p.allowance(8, X[[1]], 1e-6, 0.01)[1] == pytest.approx([0.01])   # another edge: nothing


@needs_models
def test_the_tilt_agrees_with_an_independent_measure_and_holds_the_fill():
    """The B-spline face of trj6 (an EUCLID part): one of its short edges lies up to
    0.022 off the neighbouring face and climbs off its tangent plane by 0.86 degrees
    (the intact model turns 0.86 degrees across it).  The package's tilt agrees with the
    benchmark's (read from the edge's curve and the face's normal at its pcurve, to 0.01
    degrees); the fill turns from that face by what the tilt forces (its largest angle
    along that edge within the tilt there; the notes say why), so it is no longer
    refused as 0.85 degrees beyond what the data permit.  Along the rest of that edge it
    turns more than the local tilt (a miss, warned), but the independent measure, tilt
    included, finds it nowhere 0.5 degrees beyond what the data permit."""
    c = rc.cut(rc.by_name("trj6_bspline"))
    ours = _measured(c.shell, [w for h in c.holes for w in h])
    theirs = ms.DataPermits(c.shell, c.holes, 0.0, 0.0)
    tilted = [i for i in ours.tilts if ours.tilt(i) > 0.5]
    assert len(tilted) == 1
    assert ours.tilt(tilted[0]) == pytest.approx(max(max(t) for t in theirs.tilts), abs=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    e = [e for e in res.report.edges if e.angle_deg > 0.5]
    assert len(e) == 1 and e[0].angle_deg <= e[0].angle_allowed, str(res.report)
    assert any("leaves its face's tangent plane by up to 0.86 deg" in n for n in res.report.notes)
    assert _independent_beyond(res, c)[1] < 0.5


@needs_models
def test_a_fill_folded_inside_at_every_resolution_is_filled_with_another_domain():
    """The valve body's group of B-spline faces (bug33398.step): a strip 18 long that
    wraps half round a 1.6-wide tube.  Projected, its fill folds over inside the hole at
    every resolution tried; developed it does not, so that fill is returned, with a note
    saying so.  Its edges lie up to 2.7e-3 off their faces and climb off their tangent
    planes by up to 0.76 degrees; the independent measure finds the fill nowhere 1e-4 or
    0.5 degrees beyond what the data permit (it was refused before)."""
    c = rc.cut(rc.by_name("valve_body_bsplines"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = cqb.fill_holes(c.shell, c.holes)
    assert any("the fill folded over inside the hole" in n and "filled with domain='develop' instead" in n
               for n in res.report.notes), res.report.notes
    assert res.report.closed and res.report.valid
    gap_beyond, deg_beyond = _independent_beyond(res, c)
    assert gap_beyond < 1e-4 and deg_beyond < 0.5, (gap_beyond, deg_beyond)
