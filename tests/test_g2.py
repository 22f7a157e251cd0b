"""Curvature (G2) continuity: continuity="G2", per-edge levels, the report's curvature figures.

The curvature jump is measured here independently of the package: at points along
each edge of the fill face in the result solid, the curvature tensors of the fill
and of the face across the edge are built from OCCT's principal curvatures and
directions (``BRepLProp_SLProps``, not the package's second-derivative formula),
both oriented as in the solid, in one tangent frame; the jump is the largest
|eigenvalue| of their difference, relative to the neighbour's largest principal
curvature plus 1/size of the hole (the referee's measure).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.gp import gp_Dir
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED

from test_fill import (
    ancestor_list,
    ancestors,
    assert_g1,
    boundary_figures,
    check_closed_valid_solid,
    faces_in,
    free_edges,
    is_seam,
    project,
    unique_edges,
)

cq = pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
import cq_biharmonic as cqb  # noqa: E402
from cq_biharmonic.app import samples  # noqa: E402


def curvature_tensor(face, u: float, v: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(K (3, 3), n (3,)): the face's curvature tensor k1 d1 d1^T + k2 d2 d2^T relative to
    its normal n as oriented in its shape (OCCT's principal curvatures and directions)."""
    props = BRepLProp_SLProps(BRepAdaptor_Surface_of(face), u, v, 2, 1e-9)
    if not props.IsNormalDefined() or not props.IsCurvatureDefined():
        return None
    n = props.Normal()
    nv = np.array([n.X(), n.Y(), n.Z()])
    if props.IsUmbilic():
        k = props.MaxCurvature()
        K = k * (np.eye(3) - np.outer(nv, nv))
    else:
        d1, d2 = gp_Dir(), gp_Dir()
        props.CurvatureDirections(d1, d2)
        a, b = np.array([d1.X(), d1.Y(), d1.Z()]), np.array([d2.X(), d2.Y(), d2.Z()])
        K = props.MaxCurvature() * np.outer(a, a) + props.MinCurvature() * np.outer(b, b)
    if face.Orientation() == TopAbs_REVERSED:      # curvatures are relative to the surface's normal
        K, nv = -K, -nv
    return K, nv


def BRepAdaptor_Surface_of(face):
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    return BRepAdaptor_Surface(face)


def hole_size(shell) -> float:
    P = np.array([[q.X(), q.Y(), q.Z()] for e in free_edges(shell) for q in _edge_points(e)])
    return float(np.linalg.norm(P.max(0) - P.min(0)))


def _edge_points(e, n: int = 16):
    c = BRepAdaptor_Curve(e)
    return [c.Value(c.FirstParameter() + (c.LastParameter() - c.FirstParameter()) * k / n) for k in range(n + 1)]


def curvature_jumps(shell, res, n: int = 40, points: list | None = None) -> list[np.ndarray]:
    """Per fill edge (fill face by fill face), the relative curvature jumps at n points
    inside the edge (its ends left out, where two neighbours meet); their (n, 3) points
    appended to ``points`` when given."""
    size = hole_size(shell)
    fills = faces_in(res.shape, res.faces)
    efm = ancestors(res.shape, TopAbs_EDGE, TopAbs_FACE)
    out = []
    for f in fills:
        for e in unique_edges(f):
            others = [a for a in ancestor_list(efm, e) if not a.IsSame(f)]
            if not others and is_seam(e, f):        # the fill's own seam: no neighbour there
                continue
            nb = faces_in(res.shape, others)[0]
            c3, c2n = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, nb)
            t0, t1 = c3.FirstParameter(), c3.LastParameter()
            jumps, where = [], []
            for k in range(n):
                t = t0 + (t1 - t0) * (k + 0.5) / n
                p, uvn = c3.Value(t), c2n.Value(t)
                _, u, v = project(p, f)
                a, b = curvature_tensor(nb, uvn.X(), uvn.Y()), curvature_tensor(f, u, v)
                if a is None or b is None:
                    continue
                (Kn, nn), (Kf, nf) = a, b
                assert nn @ nf > 0.99, "fill and neighbour oriented apart"
                # one tangent frame: the neighbour's
                e1 = np.cross(nn, [1.0, 0.0, 0.0])
                if np.linalg.norm(e1) < 0.3:
                    e1 = np.cross(nn, [0.0, 1.0, 0.0])
                e1 /= np.linalg.norm(e1)
                E = np.column_stack((e1, np.cross(nn, e1)))
                D = E.T @ (Kf - Kn) @ E
                kn = np.abs(np.linalg.eigvalsh(E.T @ Kn @ E)).max()
                jumps.append(np.abs(np.linalg.eigvalsh(D)).max() / (kn + 1.0 / size))
                where.append((p.X(), p.Y(), p.Z()))
            out.append(np.array(jumps))
            if points is not None:
                points.append(np.array(where))
    return out


def max_jump(shell, res) -> float:
    return max(float(j.max()) for j in curvature_jumps(shell, res))


@pytest.fixture(scope="module")
def pentagon():
    return samples.sphere_pentagon()


@pytest.fixture(scope="module")
def pentagon_g1(pentagon):
    return cqb.fill_holes(pentagon.shell, pentagon.holes, continuity="G1")


@pytest.fixture(scope="module")
def pentagon_g2(pentagon):
    return cqb.fill_holes(pentagon.shell, pentagon.holes, continuity="G2")


def test_g1_fill_has_a_curvature_jump_the_measure_sees(pentagon):
    """The measure can fail: the paper's biharmonic G1 fill's curvature jumps across its
    edges (with the default reference the pentagon is filled as its sphere, G1 and G2
    alike, whose curvature only the fit's error keeps from continuing)."""
    res = cqb.fill_holes(pentagon.shell, pentagon.holes, reference="none", continuity="G1")
    assert max_jump(pentagon.shell, res) > 0.03


@pytest.mark.parametrize("name", ["sphere_pentagon", "torus_hexagon", "bspline_patchwork", "sphere_annulus",
                                  "cylinder_band"])
def test_g2_fill_meets_the_curvature_and_the_g1_bars(name):
    s = getattr(samples, name)()
    res = cqb.fill_holes(s.shell, s.holes, continuity="G2")
    assert max_jump(s.shell, res) <= 1e-2, name
    assert_g1(boundary_figures(s.shell, res), name)
    check_closed_valid_solid(res, s.volume, 0.01)
    assert res.report.ok and all(e.continuity == "G2" for e in res.report.edges)


def test_report_curvature_agrees_with_the_independent_measure(pentagon, pentagon_g2, pentagon_g1):
    own = max(e.curvature for e in pentagon_g2.report.edges)
    indep = max_jump(pentagon.shell, pentagon_g2)
    assert own <= 1e-2 and indep <= 1e-2
    assert 0.3 * indep <= own <= 3.0 * indep + 1e-4
    assert all(math.isnan(e.curvature) for e in pentagon_g1.report.edges)     # only G2 edges are measured so


def test_edge_continuity_mixes_levels_on_one_hole(pentagon):
    edges = pentagon.holes[0].Edges() if hasattr(pentagon.holes[0], "Edges") else pentagon.holes[0][0].Edges()
    # the patch (reference="none"): with the default the pentagon's sphere fills it, G2 everywhere
    res = cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={edges[1]: "G2", edges[3]: "g2"},
                         g0_edges=[edges[0]], continuity="G1", reference="none")
    got = {e.edge: e.continuity for e in res.report.edges}
    assert sorted(got.values()) == ["G0", "G1", "G1", "G2", "G2"]
    assert res.report.ok
    jumps = curvature_jumps(pentagon.shell, res)
    # the fill's edges are the loop's edges: match them by the report's G2 figures
    g2 = [e for e in res.report.edges if e.continuity == "G2"]
    assert all(e.curvature <= 1e-2 for e in g2)
    assert min(float(j.max()) for j in jumps) <= 1e-2 < max(float(j.max()) for j in jumps)
    # a list of pairs does the same
    res2 = cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity=[(edges[1], "G2"), (edges[3], "G2")],
                          g0_edges=[edges[0]], continuity="G1", reference="none")
    assert sorted(e.continuity for e in res2.report.edges) == sorted(got.values())


@pytest.mark.parametrize("bad, match", [
    ("G2", "edge_continuity"), ({None: "G2"}, "hole loop"), (42, "edge_continuity")])
def test_edge_continuity_refuses_bad_input(pentagon, bad, match):
    with pytest.raises(cqb.FillError, match=match):
        cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity=bad)


def test_edge_continuity_refuses_a_bad_level_and_a_foreign_edge(pentagon):
    edge = pentagon.shell.Edges()[0]
    with pytest.raises(cqb.FillError, match="'G3'"):
        cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={edge: "G3"})
    inner = [e for e in pentagon.shell.Edges() if not any(e.isSame(f) for f in free_edges_cq(pentagon.shell))]
    if inner:
        with pytest.raises(cqb.FillError, match="does not bound a hole"):
            cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={inner[0]: "G2"})
    other = cq.Workplane().box(1, 1, 1).edges().vals()[0]
    with pytest.raises(cqb.FillError, match="not an edge of the shape"):
        cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={other: "G2"})


def test_edge_continuity_takes_the_edge_numbers_the_messages_give(pentagon):
    """The package's messages name an edge by its number among the shape's edges
    (TopExp.MapShapes order, from 1: "edge 14 (through (...))"); ``edge_continuity`` and
    ``g0_edges`` take those numbers as well as the edges: numbered independently here, the
    same edges get the same levels, the same fill.  A number outside the shape's, or True,
    is a FillError."""
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape
    emap = TopTools_IndexedMapOfShape()
    getattr(TopExp, "MapShapes_s", getattr(TopExp, "MapShapes", None))(pentagon.shell.wrapped, TopAbs_EDGE, emap)
    edges = pentagon.holes[0].Edges() if hasattr(pentagon.holes[0], "Edges") else pentagon.holes[0][0].Edges()
    num = [emap.FindIndex(e.wrapped) for e in edges]
    assert all(n >= 1 for n in num)
    by_edge = cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={edges[1]: "G0"}, g0_edges=[edges[3]],
                             continuity="G1")
    by_number = cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={num[1]: "G0"},
                               g0_edges=[np.int64(num[3])], continuity="G1")
    assert [e.continuity for e in by_number.report.edges] == [e.continuity for e in by_edge.report.edges]
    assert sorted(e.continuity for e in by_number.report.edges) == ["G0", "G0", "G1", "G1", "G1"]
    assert by_number.report.max_gap == pytest.approx(by_edge.report.max_gap, rel=1e-6)
    for bad in (0, emap.Extent() + 1):
        with pytest.raises(cqb.FillError, match=rf"edge_continuity: edge {bad}: the shape's edges are numbered 1 to "):
            cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={bad: "G0"})
    with pytest.raises(cqb.FillError, match="hole loop"):
        cqb.fill_holes(pentagon.shell, pentagon.holes, edge_continuity={True: "G0"})


def free_edges_cq(shell):
    return [cq.Edge(e) for e in free_edges(shell.wrapped)]


def neighbours_mismatch_at(shell, point) -> float:
    """The relative curvature mismatch of the faces meeting at a hole vertex, measured
    here: each face's curvature tensor at the point (projected), in one frame."""
    from OCP.BRep import BRep_Tool
    from OCP.gp import gp_Pnt
    from OCP.ShapeAnalysis import ShapeAnalysis_Surface

    from cq_biharmonic.occt.compat import static
    p = gp_Pnt(*point)
    size = hole_size(shell)
    Ks = []
    for f in shell.Faces():          # the faces with a vertex there
        if min((cq.Vector(*point) - v.Center()).Length for v in f.Vertices()) < 1e-6:
            uv = ShapeAnalysis_Surface(static(BRep_Tool, "Surface")(f.wrapped)).ValueOfUV(p, 1e-9)
            Ks.append(curvature_tensor(f.wrapped, uv.X(), uv.Y()))
    assert len(Ks) >= 2
    (K1, n1), (K2, _) = Ks[0], Ks[1]
    e1 = np.cross(n1, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.3:
        e1 = np.cross(n1, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    E = np.column_stack((e1, np.cross(n1, e1)))
    k = max(np.abs(np.linalg.eigvalsh(E.T @ K @ E)).max() for K in (K1, K2))
    return float(np.abs(np.linalg.eigvalsh(E.T @ (K1 - K2) @ E)).max() / (k + 1.0 / size))


def test_corners_whose_neighbours_disagree_are_reported_and_met_elsewhere():
    """A vertex blend: at each corner two cylinders of crossing axes meet, so no surface
    is G2 to both there.  The report gives their mismatch (checked here) and the radius
    within which the fill is G1 only; beyond it the fill is G2 (measured here), and the G1
    bars hold on every edge."""
    import re
    s = samples.box_corner()
    res = cqb.fill_holes(s.shell, s.holes, continuity="G2")
    assert_g1(boundary_figures(s.shell, res), "box_corner G2")
    vertex_notes = [n for n in res.report.notes if "curvatures differ" in n]
    assert len(vertex_notes) == 3
    zones = []
    for note in vertex_notes:
        m = re.search(r"at \(([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\) .* differ by ([\d.e-]+) .* G1 within ([\d.e-]+) ",
                      note)
        x, y, z, rel, radius = map(float, m.groups())
        assert rel == pytest.approx(neighbours_mismatch_at(s.shell, (x, y, z)), rel=0.05)
        zones.append((np.array([x, y, z]), radius))
    for e in res.report.edges:
        assert e.permitted > 0.3 and e.curvature <= 1e-2
    # independently: the curvature jump along each edge beyond the G1 zones, and near
    # the corners no worse than G1 (the G1 fill's jump there is about 2)
    pts: list = []
    jumps = curvature_jumps(s.shell, res, points=pts)
    for j, P in zip(jumps, pts):
        far = np.array([min(np.linalg.norm(p - q) - r for q, r in zones) > 0 for p in P])
        assert far.sum() >= 20
        assert j[far].max() <= 1.5e-2
        assert j.max() <= 1.5
    assert res.report.ok


def test_auto_continuity_is_g2_where_the_neighbours_agree_and_g1_where_not(pentagon):
    """continuity="auto": the sphere pentagon, whose neighbours are one sphere, is filled
    G2 (the curvature jump measured here within 1e-2, the G1 bars); the box's vertex
    blend, whose cylinders disagree at its corners by 0.63 (measured here), G1; the
    report's note says which and why, naming that corner."""
    import re
    res = cqb.fill_holes(pentagon.shell, pentagon.holes, continuity="auto")
    assert all(e.continuity == "G2" for e in res.report.edges)
    assert any("continuity auto: G2" in n for n in res.report.notes), res.report.notes
    assert max_jump(pentagon.shell, res) <= 1e-2
    assert_g1(boundary_figures(pentagon.shell, res), "pentagon auto")
    s = samples.box_corner()
    res = cqb.fill_holes(s.shell, s.holes, continuity="Auto")
    assert all(e.continuity == "G1" for e in res.report.edges)
    note = [n for n in res.report.notes if "continuity auto: G1" in n]
    m = re.search(r"at \(([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\) the neighbours' curvatures differ by ([\d.e-]+)", note[0])
    x, y, z, rel = map(float, m.groups())
    assert rel == pytest.approx(neighbours_mismatch_at(s.shell, (x, y, z)), rel=0.05) and rel > 0.25
    assert_g1(boundary_figures(s.shell, res), "box_corner auto")
    with pytest.raises(cqb.FillError, match="'auto'"):
        cqb.fill_holes(s.shell, s.holes, continuity="G3")


def test_auto_continuity_is_g1_where_the_neighbours_bend_sharply():
    """A cylinder's top disc between its small rim fillet (radius 0.5; the hole a circle
    of radius 9.5): the fillet's curvature times the hole's size (the diagonal of its
    box) is 2 x 19 sqrt(2) = 53.7, beyond AUTO_G2_BEND, so auto fills G1 (meeting the
    bars) and says why."""
    solid = cq.Workplane("XY").circle(10).extrude(20).faces(">Z").edges().fillet(0.5).val()
    s = samples.remove("disc", solid, lambda f: f.geomType() == "PLANE" and f.Center().z > 19)
    res = cqb.fill_holes(s.shell, s.holes, continuity="auto")
    assert all(e.continuity == "G1" for e in res.report.edges)
    said = "continuity auto: G1 (the neighbours' curvature times the hole's size is 53.7"
    assert any(said in n for n in res.report.notes), res.report.notes
    assert_g1(boundary_figures(s.shell, res), "disc auto")


def test_cli_g2_and_per_edge_levels(tmp_path, pentagon):
    from cq_biharmonic.app import cli, files
    src = tmp_path / "pentagon.brep"
    files.write_shape(pentagon.shell, src)
    rep = tmp_path / "r.json"
    assert cli.main(["fill", str(src), "-o", str(tmp_path / "o.step"), "--continuity", "G2", "--report", str(rep),
                     "-q"]) == 0
    doc = json.loads(rep.read_text())
    edges = doc["report"]["edges"] if "report" in doc else doc["edges"]
    assert all(e["continuity"] == "G2" and e["curvature"] <= 1e-2 for e in edges)
    rep2 = tmp_path / "r2.json"
    assert cli.main(["fill", str(src), "-o", str(tmp_path / "o2.step"), "--edge-continuity", "0.1=G2,0.2=G0",
                     "--continuity", "G1", "--report", str(rep2), "-q"]) == 0
    doc2 = json.loads(rep2.read_text())
    edges2 = doc2["report"]["edges"] if "report" in doc2 else doc2["edges"]
    assert [e["continuity"] for e in edges2].count("G2") == 1
    assert [e["continuity"] for e in edges2].count("G0") == 1
    assert cli.main(["fill", str(src), "-o", str(tmp_path / "o3.step"), "--edge-continuity", "0.9=G2", "-q"]) == 1
    assert cli.main(["fill", str(src), "-o", str(tmp_path / "o4.step"), "--edge-continuity", "x=G2", "-q"]) == 1


def test_shape_tensors_are_the_faces_curvatures(pentagon):
    """ribbons.shape_tensors on a sphere of radius 10 (outward normal, so II = -|a|^2/10) and
    on the cylinders of a vertex blend (radius 2.5: -1/2.5 across the axis, 0 along it)."""
    from cq_biharmonic.occt.loops import Topology, chain
    from cq_biharmonic.occt.ribbons import shape_tensors

    def loop_edges(shell):
        topo = Topology(shell.wrapped)
        return [le for lp in chain(topo, topo.free_edges()) for le in lp.edges]
    for le in loop_edges(pentagon.shell):
        c = BRepAdaptor_Curve(le.edge)
        W = shape_tensors(le, np.linspace(c.FirstParameter(), c.LastParameter(), 7))
        ev = np.linalg.eigvalsh(W)
        assert np.allclose(ev[:, :2], -0.1, atol=1e-9) and np.allclose(ev[:, 2], 0.0, atol=1e-9)
    for le in loop_edges(samples.box_corner().shell):
        c = BRepAdaptor_Curve(le.edge)
        ev = np.linalg.eigvalsh(shape_tensors(le, np.linspace(c.FirstParameter(), c.LastParameter(), 7)))
        assert np.allclose(ev[:, 0], -1 / 2.5, atol=1e-9) and np.allclose(ev[:, 1:], 0.0, atol=1e-9)


def test_auto_keeps_a_blend_the_data_lie_on_g1_without_a_g2_patch():
    """A filleted cylinder's top fillet (a torus) removed: the ring's edges and their faces'
    tangent planes lie on that torus, whose curvature is not its neighbours' (the part is G1
    there).  Under "auto" the hole is filled with the torus, G1, the note saying why, and
    no patch is fitted (the G2 patch missed the tolerances after a full fit before auto's
    G1 retry came back to the torus); its curvature jump, measured here, is the part's
    own.  Asked G2 explicitly, the edges stay G2 (a patch)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Torus
    from OCP.TopoDS import TopoDS_Shell

    from cq_biharmonic.core import patch
    solid = cq.Workplane().circle(10).extrude(20).edges(">Z").fillet(3).val()
    b = BRep_Builder()
    shell = TopoDS_Shell()
    b.MakeShell(shell)
    for f in solid.Faces():
        if BRepAdaptor_Surface(f.wrapped).GetType() != GeomAbs_Torus:
            b.Add(shell, f.wrapped)
    fits = []
    real = patch.Patch.fit

    def spy(self, *a, **k):
        fits.append(1)
        return real(self, *a, **k)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(patch.Patch, "fit", spy)
        res = cqb.fill_holes(shell)
    assert not fits and res.holes[0].domain_method == "analytic" and res.report.ok
    assert all(e.continuity == "G1" for e in res.report.edges)
    assert any("continuity auto: G1 (the hole's boundary and its faces' tangent planes lie on one torus" in n
               for n in res.report.notes), res.report.notes
    wrapped = cq.Shell(shell)
    assert max_jump(wrapped, res) > 0.1            # the torus against the plane and the cylinder
    assert cq.Shape.cast(res.shape.wrapped if hasattr(res.shape, "wrapped") else res.shape).Volume() == \
        pytest.approx(solid.Volume(), rel=1e-9)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # that patch misses (the note above): not what is tested
        res2 = cqb.fill_holes(shell, continuity="G2")
    assert all(e.continuity == "G2" for e in res2.report.edges) and res2.holes[0].domain_method != "analytic"


def test_the_default_is_auto_g2_where_the_neighbours_agree_with_g1_as_fallback(pentagon):
    """The default continuity is "auto": the sphere's pentagon (neighbours of one
    curvature) is filled G2, its curvature jump measured here within 1e-2 where the G1
    fill's exceeds 0.03 (reference none) and its fill nearer the removed sphere; a ring
    between a fillet and its neighbours, whose G2 fill misses the gap and angle, is
    filled G1 instead, the note saying why, within the tolerances."""
    res = cqb.fill_holes(pentagon.shell, pentagon.holes)
    assert all(e.continuity == "G2" for e in res.report.edges) and res.report.ok
    assert max_jump(pentagon.shell, res) <= 1e-2
    assert any("continuity auto: G2" in n for n in res.report.notes), res.report.notes
    from cq_biharmonic.app import api
    calls = []
    real = api.fill_hole_loops

    def spy(loops, opts, through=None):
        h = real(loops, opts, through)
        level = "G2" if any(f.continuity == "G2" for f in h.figures) else "G1"
        calls.append(level)
        if level == "G2":          # as if the G2 fill missed the gap 5 times
            for f in h.figures:
                f.gap, f.gap_over = 5 * opts.tolerance, 5.0
        return h
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(api, "fill_hole_loops", spy)
        res = cqb.fill_holes(pentagon.shell, pentagon.holes)
    assert calls == ["G2", "G1"], calls
    assert all(e.continuity == "G1" for e in res.report.edges) and res.report.ok
    assert any("continuity auto: G1: the G2 fill missed the tolerances" in n and "within them" in n
               for n in res.report.notes), res.report.notes
