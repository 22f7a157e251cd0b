"""Bad input fails fast with a FillError that names the culprit; degenerate but legal
geometry fills or gets a clear answer; the input is never changed.

Every bad input is checked for: the exception type (``cq_biharmonic.FillError``, a
``ValueError``), that the message names the edge / loop / option at fault (a regular
expression), that it came fast (the refusal happens before the hole filling
starts: the pipeline's first stage is replaced by one that fails the test), and
that the input shape is unchanged (``fingerprint`` of test_fill: topology,
vertex points, tolerances, edge ranges, curve representations).

The shapes are built here with plain OCP (a sphere, a box, prisms and cylinders,
General Fuse splitting from test_fill), so the whole file runs in both the
CadQuery 2.8 / OCP 7.9 and the build123d 0.13 / OCP 8 environments.
"""
from __future__ import annotations

import contextlib
import math
from unittest import mock

import numpy as np
import pytest
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakePolygon,
    BRepBuilderAPI_MakeVertex,
    BRepBuilderAPI_MakeWire,
)
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakePrism, BRepPrimAPI_MakeSphere
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape, TopoDS_Shell

import cq_biharmonic as cqb
from cq_biharmonic.app.api import MAX_RESOLUTION
from cq_biharmonic.occt import hole as fill_module

from test_fill import (
    assert_g1,
    boundary_figures,
    check_closed_valid_solid,
    cut_region,
    fingerprint,
    free_edges,
    free_wires,
    inside,
    split,
    static,
    sub,
    topods,
)

# --------------------------------------------------------------------------- shapes (plain OCP)

def sphere(r=10.0):
    return BRepPrimAPI_MakeSphere(r).Shape()


def box(size=10.0):
    return BRepPrimAPI_MakeBox(size, size, size).Shape()


def prism(points, z0=0.0, height=30.0):
    """The polygon (x, y) at z0 extruded by height along +z."""
    mk = BRepBuilderAPI_MakePolygon()
    for x, y in points:
        mk.Add(gp_Pnt(x, y, z0))
    mk.Close()
    face = BRepBuilderAPI_MakeFace(mk.Wire(), True).Face()
    return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, height)).Shape()


def cylinder(r, centre=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0), height=30.0):
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*centre), gp_Dir(*axis)), r, height).Shape()


def polygon(n, r, centre=(0.0, 0.0), phase=0.0):
    return [(centre[0] + r * math.cos(phase + 2 * math.pi * k / n),
             centre[1] + r * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)]


def shell_of(faces):
    b, s = BRep_Builder(), TopoDS_Shell()
    b.MakeShell(s)
    for f in faces:
        b.Add(s, f)
    return s


def compound_of(items):
    b, c = BRep_Builder(), TopoDS_Compound()
    b.MakeCompound(c)
    for x in items:
        b.Add(c, x)
    return c


def open_shell(solid, tool):
    keep, _ = cut_region(solid, tool)
    return shell_of(keep)


@pytest.fixture(scope="module")
def pentagon():
    """A sphere with a pentagonal hole on top: one loop of five edges."""
    return open_shell(sphere(), prism(polygon(5, 4)))


@pytest.fixture(scope="module")
def annulus():
    """A sphere with an annulus cut out: one hole, two loops (outer, inner)."""
    ring = BRepAlgoAPI_Cut(cylinder(6), cylinder(2.5)).Shape()
    shell = open_shell(sphere(), ring)
    outer, inner = free_wires(shell)
    return shell, outer, inner


@pytest.fixture(scope="module")
def two_holes():
    tool = compound_of([prism(polygon(4, 2.5, (-4, 0))), prism(polygon(6, 2.5, (4, 0)))])
    shell = open_shell(sphere(), tool)
    a, b = free_wires(shell)
    return shell, a, b


def fails(shape, *args, match, before_fill=True, **kw):
    """Call fill_holes and check: FillError, message matching ``match``, input unchanged, and
    (with ``before_fill``, for bad input) raised before the hole filling starts."""
    before = fingerprint(shape) if isinstance(topods(shape), TopoDS_Shape) and \
        not topods(shape).IsNull() else None

    def no_fill(*a, **k):
        raise AssertionError("the hole filling started before the bad input was refused")
    with mock.patch.object(fill_module, "_fill", no_fill) if before_fill else contextlib.nullcontext(), \
            pytest.raises(cqb.FillError, match=match) as ei:
        cqb.fill_holes(shape, *args, **kw)
    assert isinstance(ei.value, ValueError)
    if before is not None:
        assert fingerprint(shape) == before, "the input shape changed"
    return str(ei.value)


# --------------------------------------------------------------------------- not a shape / no hole

@pytest.mark.parametrize("bad, name", [(42, "int"), (None, "NoneType"), ("part.step", "str"),
                                       (1.5, "float"), ([1, 2], "list"), (object(), "object")])
def test_not_a_shape(bad, name):
    msg = fails(bad, match=f"expected a CadQuery or build123d shape.*got {name}")
    with pytest.raises(cqb.FillError, match=name):
        cqb.find_holes(bad)
    assert "shape" in msg


def test_null_shape():
    fails(TopoDS_Shape(), match="null")


def test_empty_compound():
    fails(compound_of([]), match="no faces")


def test_closed_solid_has_no_hole():
    fails(box(), match="no holes.*no free edges")
    assert cqb.find_holes(box()) == []


def test_holes_empty_list(pentagon):
    fails(pentagon, [], match=r"holes=\[\] names no hole")


@pytest.mark.parametrize("bad", [42, "wire", [[None]]])
def test_hole_item_not_a_wire(pentagon, bad):
    fails(pentagon, [bad], match="a hole loop (must be a wire|holds)")


# --------------------------------------------------------------------------- loops

def test_chain_that_does_not_close_names_the_gap(pentagon):
    es = free_edges(pentagon)
    msg = fails(pentagon, [[es[0], es[2]]], match=r"do not form a closed loop.*edge \d+ ends at \(")
    assert re_float(msg, r"nearest free start ([0-9.e+-]+) away") > 1.0


def re_float(msg, pattern):
    import re
    m = re.search(pattern, msg)
    assert m, msg
    return float(m.group(1))


def test_edge_not_free(pentagon):
    inner = [e for e in sub(pentagon, TopAbs_EDGE) if not any(e.IsSame(f) for f in free_edges(pentagon))
             and not static(BRep_Tool, "Degenerated")(e)]
    fails(pentagon, [[inner[0]]], match=r"edge \d+ of the hole \(through \(.*\)\) is not a free edge.*borders 2")


def test_edge_of_another_shape(pentagon):
    other = free_edges(open_shell(sphere(), prism(polygon(5, 4))))
    fails(pentagon, [other], match=r"edge of hole 0 \(through .*\) is not an edge of the shape")


def test_edge_given_twice_in_a_loop(pentagon):
    es = free_edges(pentagon)
    fails(pentagon, [es + es[:1]], match=r"edge \d+ of the hole .* is given twice in one loop")


def test_loop_given_twice(pentagon):
    w = free_wires(pentagon)[0]
    fails(pentagon, [w, w], match=r"edge \d+ .* is given in loop 0 of hole 0 and loop 0 of hole 1")
    fails(pentagon, [[w, w]], match=r"edge \d+ .* is given in loop 0 of hole 0 and loop 1 of hole 0")


def test_zero_length_edge():
    """A planar face whose hole has an edge of length 1e-10 (below its vertices' tolerance)."""
    from OCP.GC import GC_MakeSegment
    pts = [gp_Pnt(-2, -2, 0), gp_Pnt(2, -2, 0), gp_Pnt(2, 2, 0), gp_Pnt(2 + 1e-10, 2, 0), gp_Pnt(-2, 2, 0)]
    vs = [BRepBuilderAPI_MakeVertex(p).Vertex() for p in pts]
    b = BRep_Builder()          # (vertex 3 is a vertex of its own, 1e-10 from vertex 2)
    mw = BRepBuilderAPI_MakeWire()
    edges = []
    for k in range(5):
        a, c = vs[k], vs[(k + 1) % 5]
        pa, pc = pts[k], pts[(k + 1) % 5]
        if pa.Distance(pc) < 1e-7:        # BRepBuilderAPI_MakeEdge refuses it: build it by hand
            from OCP.TopoDS import TopoDS_Edge
            e = TopoDS_Edge()
            b.MakeEdge(e, GC_MakeSegment(pa, gp_Pnt(pa.X() + 1e-10, pa.Y(), pa.Z())).Value(), 1e-7)
            b.Add(e, a)
            b.Add(e, c.Reversed())
            b.Range(e, 0.0, 1e-10)
        else:
            e = BRepBuilderAPI_MakeEdge(a, c).Edge()
        edges.append(e)
        mw.Add(e)
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace as MF
    outer = BRepBuilderAPI_MakePolygon(gp_Pnt(-5, -5, 0), gp_Pnt(5, -5, 0), gp_Pnt(5, 5, 0), gp_Pnt(-5, 5, 0),
                                       True).Wire()
    mk = MF(outer, True)
    hole = BRep_Builder()
    from OCP.TopoDS import TopoDS_Wire
    w = TopoDS_Wire()
    hole.MakeWire(w)
    for e in edges:
        hole.Add(w, e)
    from OCP.TopoDS import TopoDS
    mk.Add(static(TopoDS, "Wire")(w.Reversed()))
    face = mk.Face()
    fails(shell_of([face]), [edges], match=r"edge \d+ of loop 0 of hole 0 .* has length 1e-10.*zero-length")


# --------------------------------------------------------------------------- nesting

def test_inner_loop_first(annulus):
    shell, outer, inner = annulus
    fails(shell, [[inner, outer]], match=r"loop 0 of hole 0 .* runs the way an inner loop does.*loop 1 .* "
                                         "give it first")


def test_two_outer_loops_as_one_hole(two_holes):
    shell, a, b = two_holes
    fails(shell, [[a, b]], match=r"loops 0 and 1 of hole 0 .* both run the way outer loops do.*two holes")


def test_island_loop_alone_names_its_outer_loop(annulus):
    """holes=None makes every loop a hole; the annulus' inner loop alone is an island's loop."""
    shell, outer, inner = annulus
    fails(shell, match=r"hole 1 is an island's loop.*lies inside the loop through .* outer loop first")
    fails(shell, [inner], match=r"hole 0 is an island's loop")


def test_inner_loop_outside_the_outer_one():
    """The inner loop of one annulus given with the outer loop of another, far away."""
    ring = BRepAlgoAPI_Cut(cylinder(3), cylinder(1.2)).Shape()
    s = sphere()
    # two rings on the sphere's top, side by side
    tool = compound_of([BRepAlgoAPI_Cut(cylinder(3, (-4.5, 0, 0)), cylinder(1.2, (-4.5, 0, 0))).Shape(),
                        BRepAlgoAPI_Cut(cylinder(3, (4.5, 0, 0)), cylinder(1.2, (4.5, 0, 0))).Shape()])
    del ring
    shell = open_shell(s, tool)
    ws = free_wires(shell)
    assert len(ws) == 4
    outers, inners = ws[:2], ws[2:]       # longest first
    # pair the outer loop at x < 0 with the inner loop at x > 0
    ol = min(outers, key=lambda w: _wire_x(w))
    ir = max(inners, key=lambda w: _wire_x(w))
    fails(shell, [[ol, ir]], match=r"inner loop 1 of hole 0 .* does not lie inside the hole's outer loop 0")


def _wire_length(w):
    from test_fill import edge_length
    return sum(edge_length(e) for e in sub(w, TopAbs_EDGE))


def _wire_x(w):
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    xs = []
    for e in sub(w, TopAbs_EDGE):
        c = BRepAdaptor_Curve(e)
        xs.append(c.Value(0.5 * (c.FirstParameter() + c.LastParameter())).X())
    return float(np.mean(xs))


# --------------------------------------------------------------------------- non-manifold, orientation

def box_with_a_fin():
    """A box without its top face and with a fin face on one vertical edge (3 faces there)."""
    b = box()
    faces = sub(b, TopAbs_FACE)
    keep = [f for f in faces if _centre(f)[2] < 9.9]
    vert = next(e for e in sub(b, TopAbs_EDGE) if abs(_centre(e)[2] - 5) < 1e-9)
    from OCP.TopExp import TopExp
    v0, v1 = static(TopExp, "FirstVertex")(vert), static(TopExp, "LastVertex")(vert)
    p0, p1 = static(BRep_Tool, "Pnt")(v0), static(BRep_Tool, "Pnt")(v1)
    w0 = BRepBuilderAPI_MakeVertex(gp_Pnt(p0.X() - 3, p0.Y() - 4, p0.Z())).Vertex()
    w1 = BRepBuilderAPI_MakeVertex(gp_Pnt(p1.X() - 3, p1.Y() - 4, p1.Z())).Vertex()
    mw = BRepBuilderAPI_MakeWire()
    for e in (vert, BRepBuilderAPI_MakeEdge(v1, w1).Edge(), BRepBuilderAPI_MakeEdge(w1, w0).Edge(),
              BRepBuilderAPI_MakeEdge(w0, v0).Edge()):
        mw.Add(e)
    fin = BRepBuilderAPI_MakeFace(mw.Wire(), True).Face()
    return shell_of(keep + [fin])


def _centre(s):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    g = GProp_GProps()
    if s.ShapeType() == TopAbs_FACE:
        static(BRepGProp, "SurfaceProperties")(s, g)
    else:
        static(BRepGProp, "LinearProperties")(s, g)
    p = g.CentreOfMass()
    return p.X(), p.Y(), p.Z()


def test_non_manifold_edge():
    shape = box_with_a_fin()
    fails(shape, match=r"edge \d+ \(through \(0, 0, 5\)\) borders 3 faces: the shape is non-manifold")
    with pytest.raises(cqb.FillError, match="non-manifold"):
        cqb.find_holes(shape)


def test_inconsistently_oriented_faces():
    b = box()
    faces = [f for f in sub(b, TopAbs_FACE) if _centre(f)[2] < 9.9]
    faces[0] = faces[0].Reversed()
    shape = shell_of(faces)
    fails(shape, match=r"the two faces along edge \d+ \(through .*\) are oriented inconsistently")


# --------------------------------------------------------------------------- edges without a face

@pytest.fixture(scope="module")
def split_hole():
    """A sphere with a rectangular region cut out and split in two by a loose edge (in the
    shape, on no face): two holes sharing it."""
    a, b = prism([(-3, -2), (0, -2), (0, 2), (-3, 2)]), prism([(0, -2), (3, -2), (3, 2), (0, 2)])
    faces = sub(split(split(sub(sphere(), TopAbs_SHELL)[0], a), b), TopAbs_FACE)
    ina = [f for f in faces if inside(a, f)]
    inb = [f for f in faces if inside(b, f)]
    keep = [f for f in faces if not any(f.IsSame(g) for g in ina + inb)]
    ha, hb = free_edges(shell_of(ina)), free_edges(shell_of(inb))
    mid = [e for e in ha if any(e.IsSame(x) for x in hb)]
    assert len(mid) >= 1
    return compound_of([shell_of(keep)] + mid), ha, hb, mid


def test_faceless_edge_is_filled_g0_with_a_note(split_hole):
    shape, ha, hb, mid = split_hole
    before = fingerprint(shape)
    res = cqb.fill_holes(shape, [ha, hb])
    assert fingerprint(shape) == before
    notes = [n for n in res.report.notes if "borders no face: filled G0" in n]
    assert len(notes) == 2 * len(mid), res.report.notes
    g0 = [e for e in res.report.edges if e.continuity == "G0"]
    assert len(g0) == 2 * len(mid)
    check_closed_valid_solid(res, 4 / 3 * math.pi * 1000)
    assert res.report.max_gap <= 1e-6


def test_faceless_edge_with_strict_g1_raises(split_hole):
    shape, ha, hb, _ = split_hole
    fails(shape, [ha, hb], strict=True,
          match=r"edge \d+ of loop 0 of hole 0 \(through .*\) borders no face, so G1 cannot be imposed.*"
                "continuity='G0'")
    res = cqb.fill_holes(shape, [ha, hb], strict=True, continuity="G0")
    assert res.report.ok


# --------------------------------------------------------------------------- options

@pytest.mark.parametrize("opts, culprit", [
    (dict(tolerance=float("nan")), "tolerance"), (dict(tolerance=-1e-6), "tolerance"),
    (dict(tolerance=0.0), "tolerance"), (dict(tolerance=float("inf")), "tolerance"),
    (dict(tolerance=1e9), "tolerance"), (dict(tolerance=True), "tolerance"), (dict(tolerance="1e-6"), "tolerance"),
    (dict(tension=float("nan")), "tension"), (dict(tension=-1.0), "tension"), (dict(tension=0.0), "tension"),
    (dict(tension=1e6), "tension"), (dict(tension=True), "tension"),
    (dict(angle_tolerance=float("nan")), "angle_tolerance"), (dict(angle_tolerance=-0.01), "angle_tolerance"),
    (dict(angle_tolerance=180.0), "angle_tolerance"), (dict(angle_tolerance=False), "angle_tolerance"),
    (dict(resolution=float("nan")), "resolution"), (dict(resolution=-5), "resolution"),
    (dict(resolution=10), "resolution"), (dict(resolution=1500.5), "resolution"),
    (dict(resolution=True), "resolution"), (dict(resolution="1500"), "resolution"),
    (dict(resolution=MAX_RESOLUTION + 1), "resolution.*exceeds the cap"),
    (dict(resolution=10 ** 9), "resolution.*exceeds the cap of 200000"),
    (dict(continuity="G3"), "continuity"), (dict(continuity="C1"), "continuity"), (dict(continuity=1), "continuity"),
    (dict(continuity=None), "continuity"),
    (dict(domain="plane"), "domain"), (dict(domain=None), "domain"), (dict(domain=1), "domain"),
    (dict(strict="no"), "strict"), (dict(strict=2), "strict"), (dict(strict=None), "strict"),
    (dict(cross="normal"), "cross"), (dict(cross=None), "cross"), (dict(cross=1), "cross"),
])
def test_bad_option(pentagon, opts, culprit):
    (name, value), = opts.items()
    fails(pentagon, match=f"option {culprit}", **opts)


def test_good_option_spellings(pentagon):
    """numpy numbers, integral floats, lower case continuity and numpy booleans are accepted."""
    res = cqb.fill_holes(pentagon, continuity="g1", tension=np.float64(1.0), resolution=1500.0,
                         tolerance=np.float32(1e-6), strict=np.bool_(False))
    assert res.report.closed


def test_resolution_cap_is_documented():
    import cq_biharmonic.app.api as api
    assert MAX_RESOLUTION == 200_000
    assert "200k" in api.__doc__ or "MAX_RESOLUTION" in open(api.__file__).read()


# --------------------------------------------------------------------------- degenerate but legal

def _fill_ok(shape, holes=None, volume=None, **kw):
    before = fingerprint(shape)
    res = cqb.fill_holes(shape, holes, **kw)
    assert fingerprint(shape) == before
    if volume is not None:
        check_closed_valid_solid(res, volume)
    assert_g1(boundary_figures(shape, res), "case")
    assert res.report.ok, str(res.report)
    return res


def test_seam_and_pole():
    """A square hole straddling the sphere's seam, and one around its pole (a degenerated edge
    inside the removed face)."""
    _fill_ok(open_shell(sphere(), prism(polygon(4, 3, (7, 0), math.pi / 4))), volume=4 / 3 * math.pi * 1000)
    _fill_ok(open_shell(sphere(), prism(polygon(4, 3, (0, 0), 0.3))), volume=4 / 3 * math.pi * 1000)


def test_one_edge_circle():
    shell = open_shell(sphere(), cylinder(4))
    assert len(free_edges(shell)) == 1
    _fill_ok(shell, volume=4 / 3 * math.pi * 1000)


def test_two_edge_lens():
    # away from the sphere's seam (the half plane y = 0, x > 0), which would split an arc
    lens = BRepAlgoAPI_Common(cylinder(4, (-2.5, -5, 0)), cylinder(4, (2.5, -5, 0))).Shape()
    shell = open_shell(sphere(), lens)
    assert len(free_edges(shell)) in (2, 3)      # two arcs (one may be split at the tool's seam)
    _fill_ok(shell, volume=4 / 3 * math.pi * 1000)


def test_short_edge_next_to_long_ones():
    """A pentagon with a 1e-4 edge at one corner (1e-5 of the loop's length)."""
    pts = polygon(5, 4)
    eps = 1e-4
    pts.insert(1, (pts[0][0] - 0.6 * eps, 0.8 * eps))
    shell = open_shell(sphere(), prism(pts))
    from test_fill import edge_length
    lengths = sorted(edge_length(e) for e in free_edges(shell))
    assert lengths[0] < 2e-4 < 1.0 < lengths[1]
    _fill_ok(shell, volume=4 / 3 * math.pi * 1000)


def _slot_in_a_twisted_loft(width: float):
    """A loft from a 40 x 20 rectangle to a 30 x 16 one turned 15 degrees, 30 above it
    (its sides ruled B-spline faces), with a slot 16 long and ``width`` wide cut across
    the middle of its front side: a shell with one narrow hole inside one face."""
    from OCP.BRepOffsetAPI import BRepOffsetAPI_ThruSections

    def rectangle(z: float, turn: float, sx: float, sy: float):
        c, s_ = math.cos(math.radians(turn)), math.sin(math.radians(turn))
        w = BRepBuilderAPI_MakePolygon()
        for x, y in ((-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)):
            w.Add(gp_Pnt(c * x - s_ * y, s_ * x + c * y, z))
        w.Close()
        return w.Wire()
    loft = BRepOffsetAPI_ThruSections(True, True)
    loft.AddWire(rectangle(0.0, 0.0, 40.0, 20.0))
    loft.AddWire(rectangle(30.0, 15.0, 30.0, 16.0))
    loft.Build()
    return open_shell(loft.Shape(), BRepPrimAPI_MakeBox(gp_Pnt(-8, -15, 15 - width / 2), 16, 8, width).Shape())


def test_a_narrow_hole_is_refused_with_the_resolution_that_fills_it():
    """A slot 0.1 wide and 16 long in a B-spline face is narrower than the mesh's spacing
    along its edges at the default resolution (0.24): the mesh would have no vertex
    inside.  The message says so, with the hole's width and its shortest edge, and names
    a resolution; at that resolution the hole fills within the bars."""
    import re
    shell = _slot_in_a_twisted_loft(0.1)
    before = fingerprint(shell)
    with pytest.raises(cqb.FillError, match=r"about 0\.\d+ wide and 16\.\d+ long \(its shortest edge, edge \d+ "
                       r"through \(.*\), is 0\.1 long\).*no mesh vertex inside it; try resolution=\d+$") as e:
        cqb.fill_holes(shell)
    assert fingerprint(shell) == before
    resolution = int(re.search(r"try resolution=(\d+)", str(e.value)).group(1))
    assert 1500 < resolution <= MAX_RESOLUTION
    _fill_ok(shell, resolution=resolution)


def test_a_sliver_no_resolution_can_mesh_is_refused_as_a_sliver(monkeypatch):
    """A slot 0.005 wide and 16 long would need more mesh vertices than the cap: the
    message calls it a sliver and says to merge it away or fill a larger hole, before
    any mesh is built (no retry at another resolution or domain gets that far)."""
    shell = _slot_in_a_twisted_loft(0.005)

    def no_mesh(*args, **kwargs):
        raise AssertionError("a mesh was built for a sliver")
    monkeypatch.setattr(fill_module, "Patch", no_mesh)
    with pytest.raises(cqb.FillError, match=r"about 0\.00\d+ wide .* no resolution up to 200000 gives it room .*"
                       r"a sliver.*ShapeUpgrade_UnifySameDomain.*fill the larger hole"):
        cqb.fill_holes(shell)


@pytest.mark.parametrize("corner", ["near 180", "near 0"])
def test_extreme_corners(corner):
    """Corners turning by 1 degree (almost straight: not a corner of the patch) and a 4-degree spike:
    a fill within the tolerances (both fill; a FillError would be a regression), never a
    wrong solid."""
    if corner == "near 180":
        pts = [(-3, -2), (0, -2 - 3 * math.tan(math.radians(1))), (3, -2), (3, 2), (-3, 2)]
    else:
        h = 7 * math.tan(math.radians(2))       # a 4-degree tip at (-3, 0)
        pts = [(-3, 0), (4, -h), (4, h)]
    shell = open_shell(sphere(), prism(pts))
    before = fingerprint(shell)
    res = cqb.fill_holes(shell, strict=True)
    assert fingerprint(shell) == before
    check_closed_valid_solid(res, 4 / 3 * math.pi * 1000)
    assert_g1(boundary_figures(shell, res), corner)


def test_whole_shell_reversed(pentagon):
    rev = pentagon.Reversed()
    res = _fill_ok(rev)
    check_closed_valid_solid(res, 4 / 3 * math.pi * 1000)


def _plane_deviation(face, z):
    from test_fill import fill_points
    P = fill_points(topods(face))
    return float(np.abs(P[:, 2] - z).max())


def test_planar_neighbours_give_a_planar_fill():
    """A square hole in a box's top face: the fill lies in the top plane."""
    shell = open_shell(box(), prism(polygon(4, 2, (5, 5), math.pi / 4), z0=5.0, height=10.0))
    res = _fill_ok(shell, volume=1000.0)
    assert _plane_deviation(res.faces[0], 10.0) <= 1e-6


def test_planar_ring():
    """Planar neighbours: the fill of a ring in a box face is that plane to 1e-6 (it was
    1.87e-6 off before the fit was centred on the boundary and its system scaled)."""
    ring = BRepAlgoAPI_Cut(cylinder(4, (5, 5, 5), height=10), cylinder(2, (5, 5, 5), height=10)).Shape()
    shell = open_shell(box(), ring)
    outer, inner = free_wires(shell)
    res = _fill_ok(shell, [[outer, inner]], volume=1000.0)
    assert _plane_deviation(res.faces[0], 10.0) <= 1e-6


def crease_shell():
    """A round hole (radius 2) across a vertical edge of an 18-sided prism: the neighbours meet
    there at a 20-degree crease, so no surface is tangent to both at the two points where the
    boundary crosses it."""
    return open_shell(prism(polygon(18, 10), 0, 20), cylinder(2.0, (0, 0, 10), (1, 0, 0), height=20))


def test_g1_across_a_sharp_crease_is_never_a_silent_success():
    """Whatever the fill does with an impossible G1 request, it does not pass it off as a success:
    the fill comes back (position kept within 1e-5, measured independently) with a report
    that is not ok and a warning; strict raises; the input is unchanged."""
    shell = crease_shell()
    before = fingerprint(shell)
    with pytest.warns(cqb.FillWarning, match="miss"):
        res = cqb.fill_holes(shell)
    assert not res.report.ok, str(res.report)
    assert boundary_figures(shell, res).gap <= 1e-5
    assert fingerprint(shell) == before
    fails(shell, strict=True, match=".", before_fill=False)


@pytest.mark.xfail(strict=True, reason="the loop's two corners where it crosses the crease turn by 20 "
                   "degrees about the crease's axis, which lies in both faces' tangent planes, so they vanish "
                   "in the projected domain (and in the development, which measures turning in the tangent "
                   "planes): a C1 fit over a domain smooth there follows the boundary's kink only so far.  "
                   "With its rows mended at the corners (test_permits) it misses the edges by 7e-6 near them "
                   "(3e-3 before); the bars ask 1e-6.  Needs a domain that keeps the loop's 3D corners.")
def test_g1_across_a_sharp_crease_reports_the_edges_that_miss():
    """The report says which edges miss (the ones through the crease), within the gap tolerance
    elsewhere; strict raises and names them."""
    shell = crease_shell()
    res = cqb.fill_holes(shell)
    bad = [e for e in res.report.edges if not e.ok]
    assert bad and all(e.continuity == "G1" and e.gap <= 1e-6 for e in bad), str(res.report)
    assert boundary_figures(shell, res).gap <= 1e-6
    msg = fails(shell, strict=True, match=r"edge\(s\) miss the tolerances: hole 0 loop 0 edge \d+",
                before_fill=False)
    for e in bad[:5]:
        assert f"edge {e.edge} " in msg


def test_touching_loops_figure_eight():
    """Two square holes in a box's top face touching at one vertex: one figure-eight loop.
    It fills (a valid solid within the tolerances; a FillError would be a regression)."""
    tool = compound_of([prism([(2, 2), (5, 2), (5, 5), (2, 5)], 5, 10), prism([(5, 5), (8, 5), (8, 8), (5, 8)], 5, 10)])
    shell = open_shell(box(), tool)
    before = fingerprint(shell)
    res = cqb.fill_holes(shell, strict=True)
    assert fingerprint(shell) == before
    check_closed_valid_solid(res, 1000.0)
    assert boundary_figures(shell, res).gap <= 1e-6


# --------------------------------------------------------------------------- determinism, input kept

def _poles(face):
    from OCP.BRep import BRep_Tool as BT
    s = static(BT, "Surface")(topods(face))
    from OCP.Geom import Geom_BSplineSurface
    bs = s if isinstance(s, Geom_BSplineSurface) else None
    if bs is None:                      # an analytic fill (core.analytic): as a B-spline
        from OCP.GeomConvert import GeomConvert
        bs = static(GeomConvert, "SurfaceToBSplineSurface")(s)
    P = [(bs.Pole(i, j).X(), bs.Pole(i, j).Y(), bs.Pole(i, j).Z())
         for i in range(1, bs.NbUPoles() + 1) for j in range(1, bs.NbVPoles() + 1)]
    ku = [bs.UKnot(i) for i in range(1, bs.NbUKnots() + 1)]
    kv = [bs.VKnot(i) for i in range(1, bs.NbVKnots() + 1)]
    return np.array(P), ku, kv


@pytest.mark.parametrize("reference", ["quadric", "none"])      # the sphere itself, the paper's patch
def test_same_input_same_poles(pentagon, annulus, reference):
    for shape, holes in ((pentagon, None), (annulus[0], [[annulus[1], annulus[2]]])):
        a, b = cqb.fill_holes(shape, holes, reference=reference), cqb.fill_holes(shape, holes, reference=reference)
        pa, pb = _poles(a.faces[0]), _poles(b.faces[0])
        assert pa[1] == pb[1] and pa[2] == pb[2]
        assert pa[0].shape == pb[0].shape and np.array_equal(pa[0], pb[0])


def test_input_unchanged_after_a_failure_deep_in_the_pipeline(pentagon):
    """strict with an unreachable tolerance fails after the fill: the input is still untouched."""
    before = fingerprint(pentagon)
    with pytest.raises(cqb.FillError, match="miss the tolerances"):     # the paper's patch: 1e-8 off
        cqb.fill_holes(pentagon, tolerance=1e-13, strict=True, reference="none")
    assert fingerprint(pentagon) == before
    # and a later fill of the same shape is the same as a first one
    res = cqb.fill_holes(pentagon)
    assert res.report.ok


def test_faceless_edges_named_in_g0_edges_pass_strict(split_hole):
    shape, ha, hb, mid = split_hole
    res = cqb.fill_holes(shape, [ha, hb], strict=True, g0_edges=mid)
    assert res.report.ok
    assert sum("borders no face" in n for n in res.report.notes) == 2 * len(mid)


def test_a_missed_tolerance_is_a_warning_without_strict(pentagon):
    """A tolerance the fill cannot meet: the result comes back with a FillWarning naming
    the edges (a FillError with strict=True), never silently."""
    # the paper's patch, about 1e-8 off the edges (the sphere itself would meet 1e-10)
    with pytest.warns(cqb.FillWarning, match=r"miss the tolerances \(gap 1e-10.*hole 0 loop 0 edge \d+"):
        res = cqb.fill_holes(pentagon, tolerance=1e-10, reference="none")
    assert not res.report.ok and res.report.max_gap > 1e-10
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # within the tolerances: no warning at all
        assert cqb.fill_holes(pentagon).report.ok


def test_a_fold_is_refused_whatever_strict_says():
    """The root fillet of the modelled turbine blade (a torus-like blend between the
    twisted blade and its platform, benchmarks/parts.py): the fit folds over against the
    faces (the normal turns about 180 degrees): a wrong result, so a FillError naming
    the hole and the edge, never a returned shape."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import real_corpus as rc
    c = rc.cut(rc.by_name("blade_root_fillet"))
    before = fingerprint(c.shell)
    for strict in (False, True):
        with pytest.raises(cqb.FillError, match=r"hole 0.*the fill folds over (against the face across edge \d+ "
                                                r"\(through \(|inside the hole near \()"):
            cqb.fill_holes(c.shell, c.holes, strict=strict)
    assert fingerprint(c.shell) == before


def test_a_fold_at_faces_meeting_at_a_right_angle_names_the_corner_and_g0():
    """The modelled blade's platform (benchmarks/parts.py): a plane whose outer edges
    meet its vertical sides at 90 degrees, so no surface is tangent to both there; the G1
    fill folds over (inside, or against a face) at every resolution tried.  Asked G1, the FillError names the
    corner where the faces meet at 90 degrees and says to fill those edges G0; by default
    (auto) those four edges are creases, filled G0 (the report says so), and the hole
    closes (one valid solid, measured independently within 1e-4 of its edges), as it does
    with continuity="G0"."""
    import sys
    import warnings
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import _measure as ms
    import real_corpus as rc
    c = rc.cut(rc.by_name("blade_platform_ring"))
    with pytest.raises(cqb.FillError, match=r"hole 0.*the fill folds over (inside the hole near |against the face "
                                            r"across edge \d+ \(through \().*no fill is "
                                            r"returned\.  The faces meet at 90 degrees at \(.*\), where edges \d+ and "
                                            r"\d+ meet: no surface is tangent to both there\.  Fill those edges G0"):
        cqb.fill_holes(c.shell, c.holes, continuity="G1")
    for continuity in ("auto", "G0"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = cqb.fill_holes(c.shell, c.holes, continuity=continuity)
        assert res.report.closed and res.report.valid
        fig = ms.boundary_figures(ms.faces_in(res.shape, res.faces), c.shell, c.holes, n=50)
        assert fig["max_gap"] < 1e-4, fig
    conts = [e.continuity for e in cqb.fill_holes(c.shell, c.holes).report.edges]
    assert conts.count("G0") == 4 and len(conts) - 4 == conts.count("G1"), conts


def test_an_invalid_result_is_refused_whatever_strict_says(pentagon, monkeypatch):
    """A filled shape BRepCheck calls invalid is a wrong result when the input was valid: a
    FillError naming the fill face when it is the culprit, never a returned shape.  Where
    the input itself is invalid no result can be valid: it is returned with a warning and
    a note that says why.  (BRepCheck's verdict is replaced here, so each case is reached.)"""
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID

    from cq_biharmonic.occt import face
    real = face.valid_shape
    before = fingerprint(pentagon)
    monkeypatch.setattr(face, "valid_shape", lambda s, *_: s.ShapeType() != TopAbs_SOLID and real(s))
    for strict in (False, True):
        with pytest.raises(cqb.FillError, match="the filled shape is not valid .* though the input and every fill "
                                                "face are"):
            cqb.fill_holes(pentagon, strict=strict)
    monkeypatch.setattr(face, "valid_shape", lambda s, *_: s.ShapeType() not in (TopAbs_SOLID, TopAbs_FACE) and real(s))
    with pytest.raises(cqb.FillError, match=r"hole 0 \(edge \d+, through \(.*\)\): its fill face is not valid"):
        cqb.fill_holes(pentagon)
    monkeypatch.setattr(face, "valid_shape", lambda s, *_: False)
    with pytest.warns(cqb.FillWarning, match="the filled shape is not valid"):
        res = cqb.fill_holes(pentagon)
    assert not res.report.valid and any("the input shape is not valid" in n for n in res.report.notes)
    assert fingerprint(pentagon) == before
