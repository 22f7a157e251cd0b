"""Sample shapes with holes: for the demo, the examples, the benchmarks and the tests.

Each builder returns a :class:`Sample`: an open shell (a smooth solid with a
region cut out), its holes (outer loop first), the removed faces and the
intact solid's volume, so a fill can be judged against what was there.
Needs CadQuery.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class Sample:
    """A shell with holes and what was cut away.

    Attributes:
        name: short name.
        shell: the open shell (cadquery.Shell).
        holes: per hole, its wires (outer loop first).
        removed: the faces cut away (cadquery.Face), the 'truth'.
        volume: the intact solid's volume.
        notes: what makes the sample interesting.
    """
    name: str
    shell: object
    holes: list
    removed: list
    volume: float
    notes: str = ""


def _point_in(face):
    """A point well inside a face (the centre of a triangle of its tessellation)."""
    vs, ts = face.tessellate(0.05)
    a, b, c = ts[len(ts) // 2]
    return (vs[a] + vs[b] + vs[c]) * (1 / 3)


def _free_wires(shell):
    import cadquery as cq
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    fb = ShapeAnalysis_FreeBounds(shell.wrapped)
    return sorted(cq.Shape.cast(fb.GetClosedWires()).Wires(), key=lambda w: -w.Length())


def cut(name: str, solid, tool, notes: str = "", one_hole: bool = False) -> Sample:
    """Split the solid's shell by the tool solid's shell and remove the faces inside the tool.

    one_hole: all boundary loops bound one multiply connected hole (else one hole per loop)."""
    import cadquery as cq
    from OCP.BOPAlgo import BOPAlgo_Splitter

    from ..occt.compat import shape_list
    faces = []
    for sh in solid.Shells():
        sp = BOPAlgo_Splitter()
        args, tools = shape_list(), shape_list()
        args.Append(sh.wrapped)
        for tsh in tool.Shells():
            tools.Append(tsh.wrapped)
        sp.SetArguments(args)
        sp.SetTools(tools)
        sp.Perform()
        faces += cq.Shape.cast(sp.Shape()).Faces()
    inside = [tool.isInside(_point_in(f)) for f in faces]
    keep = [f for f, i in zip(faces, inside) if not i]
    shell = cq.Shell.makeShell(keep)
    wires = _free_wires(shell)
    holes = [wires] if one_hole else [[w] for w in wires]
    return Sample(name, shell, holes, [f for f, i in zip(faces, inside) if i], solid.Volume(), notes)


def remove(name: str, solid, pick: Callable, notes: str = "") -> Sample:
    """Remove the faces for which pick(face) is true."""
    import cadquery as cq
    faces = solid.Faces()
    keep = [f for f in faces if not pick(f)]
    shell = cq.Shell.makeShell(keep)
    return Sample(name, shell, [[w] for w in _free_wires(shell)], [f for f in faces if pick(f)],
                  solid.Volume(), notes)


def _polygon(n, r, phase=0.0, centre=(0.0, 0.0)):
    return [(centre[0] + r * math.cos(phase + 2 * math.pi * k / n),
             centre[1] + r * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)]


def _prism(points, plane="XY", depth=30.0, origin=(0, 0, 0)):
    import cadquery as cq
    return cq.Workplane(plane, origin=origin).polyline(points).close().extrude(depth).val()


def _sphere():
    import cadquery as cq
    return cq.Solid.makeSphere(10, angleDegrees1=-90)


def sphere_pentagon() -> Sample:
    """A pentagonal hole on top of a sphere (one adjacent face)."""
    return cut("sphere_pentagon", _sphere(), _prism(_polygon(5, 4)), "pentagon on a sphere")


def sphere_seam() -> Sample:
    """A square hole straddling the sphere's seam (the seam splits two of its edges)."""
    tool = _prism(_polygon(4, 3.5, math.pi / 4), "YZ", 30.0)
    return cut("sphere_seam", _sphere(), tool, "across the sphere's seam")


def sphere_star() -> Sample:
    """A concave five-pointed star on a sphere."""
    pts = []
    for k in range(10):
        r = 4.5 if k % 2 == 0 else 2.2
        a = math.pi / 2 + math.pi * k / 5
        pts.append((r * math.cos(a), r * math.sin(a)))
    return cut("sphere_star", _sphere(), _prism(pts), "concave (star-shaped) hole")


def sphere_circle(radius: float = 5.0, name: str = "sphere_circle") -> Sample:
    """A round hole on top of a sphere: one circular edge."""
    import cadquery as cq
    tool = cq.Workplane("XY").circle(radius).extrude(30).val()
    return cut(name, _sphere(), tool, f"a single circular edge (radius {radius})")


def sphere_near_equator() -> Sample:
    """A round cap cut almost down to the equator (the cap spans 145 degrees)."""
    return sphere_circle(9.5, "sphere_near_equator")


def sphere_slot() -> Sample:
    """A long thin slot (9 x 1) on a sphere."""
    return cut("sphere_slot", _sphere(), _prism([(-4.5, -0.5), (4.5, -0.5), (4.5, 0.5), (-4.5, 0.5)]),
               "long thin slot")


def sphere_lens() -> Sample:
    """A lens bounded by two circular arcs (two edges, two sharp corners)."""
    import cadquery as cq
    a = cq.Workplane("XY").center(-2.5, 0).circle(4).extrude(30).val()
    b = cq.Workplane("XY").center(2.5, 0).circle(4).extrude(30).val()
    return cut("sphere_lens", _sphere(), a.intersect(b), "two-edge lens")


def sphere_two_holes() -> Sample:
    """Two separate holes in one shell."""
    tool = _prism(_polygon(4, 2.5, 0.0, (-4.0, 0.0))).fuse(_prism(_polygon(6, 2.5, 0.0, (4.0, 0.0))))
    return cut("sphere_two_holes", _sphere(), tool, "two separate holes")


def sphere_annulus() -> Sample:
    """An annulus cut out of a sphere: one hole, two loops."""
    import cadquery as cq
    tool = cq.Workplane("XY").circle(6).circle(2.5).extrude(30).val()
    return cut("sphere_annulus", _sphere(), tool, "multiply connected: two loops", one_hole=True)


def box_corner() -> Sample:
    """The vertex blend of a filleted box: three cylindrical neighbours."""
    import cadquery as cq
    box = cq.Workplane("XY").box(10, 10, 10).edges().fillet(2.5).val()
    c = cq.Vector(5, 5, 5)
    return remove("box_corner", box, lambda f: (f.Center() - c).Length < 2.5, "vertex blend, 3 sides")


def box_many_faces() -> Sample:
    """A ball-shaped region cut at a filleted box's corner: the hole borders three
    planes and three cylinders (six faces, two surface types)."""
    import cadquery as cq
    box = cq.Workplane("XY").box(10, 10, 10).edges().fillet(2.5).val()
    ball = cq.Solid.makeSphere(4.5, cq.Vector(4.2, 4.2, 4.2), angleDegrees1=-90)
    return cut("box_many_faces", box, ball, "edges on six faces: planes and cylinders")


def cylinder_band() -> Sample:
    """A band cut out of a capped cylinder: two loops that no plane projection flattens."""
    import cadquery as cq
    cyl = cq.Solid.makeCylinder(3, 12)
    tool = cq.Workplane("XY", origin=(0, 0, 4.5)).circle(10).circle(2).extrude(3).val()
    return cut("cylinder_band", cyl, tool, "band around a tube: two loops, not a graph", one_hole=True)


def torus_hexagon() -> Sample:
    """A hexagonal hole on a torus' inner, negatively curved side."""
    import cadquery as cq
    return cut("torus_hexagon", cq.Solid.makeTorus(10, 4), _prism(_polygon(6, 2.2), "XZ", -8.0),
               "saddle region")


def fillet_strip(span: float = 150.0) -> Sample:
    """A piece of a capped cylinder's rim fillet (radius 10, fillet 3): the torus split by
    two half-planes through the axis ``span`` degrees apart, the piece between them
    removed.  A strip 4.7 wide (across it the normal turns 90 degrees) and, at 150
    degrees, 22 long, whose ends meet the fillet's other pieces tangentially; beyond a
    span of about 95 degrees no plane sees its neighbours at less than 60 degrees (80 at
    150)."""
    import cadquery as cq
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Splitter
    from OCP.TopTools import TopTools_ListOfShape
    solid = cq.Workplane("XY").circle(10).extrude(20).faces(">Z").edges().fillet(3.0).val()
    torus = [f for f in solid.Faces() if f.geomType() == "TORUS"][0]
    split = BRepAlgoAPI_Splitter()
    args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(torus.wrapped)
    for a in (0.0, math.radians(span)):
        tools.Append(cq.Face.makePlane(60, 60, (0, 0, 17), (math.sin(a), -math.cos(a), 0)).wrapped)
    split.SetArguments(args)
    split.SetTools(tools)
    split.Build()
    pieces = cq.Shape.cast(split.Shape()).Faces()

    def inside(f) -> bool:
        c = f.Center()
        return 0.0 < math.degrees(math.atan2(c.y, c.x)) % 360.0 < span
    hole = [f for f in pieces if inside(f)]
    shell = cq.Shell.makeShell([f for f in solid.Faces() if not f.isSame(torus)] +
                               [f for f in pieces if not inside(f)])
    return Sample("fillet_strip", shell, [[w] for w in _free_wires(shell)], hole, solid.Volume(),
                  f"a {span:g}-degree piece of a rim fillet: a steep, curved strip of four corners")


def bspline_patchwork(skew: float = 0.5) -> Sample:
    """The middle piece taken out of a 3 x 3 patchwork of bicubic B-spline faces (the
    pieces of one surface whose parameter lines are sheared by ``skew``), on a box of
    ruled walls and a planar bottom: every hole edge is a parameter line of its
    neighbour, so the neighbours are real B-spline ribbons that leave the edges
    obliquely (``cross="auto"`` follows them)."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    depth = 3.0
    surface = _patchwork_surface(skew)
    surf = surface()
    faces, middle = [], None
    for i in range(3):
        for j in range(3):
            piece = surface()
            piece.Segment(i, i + 1, j, j + 1)
            f = BRepBuilderAPI_MakeFace(piece, 1e-7).Face()
            if (i, j) == (1, 1):
                middle = f
            faces.append(f)
            faces += _patchwork_walls(surf, i, j, depth)
    faces.append(_patchwork_bottom(surf, depth))
    intact = cq.Solid.makeSolid(_sewn(faces))
    shell = _sewn([f for f in faces if not f.IsSame(middle)])
    return Sample("bspline_patchwork", shell, [[w] for w in _free_wires(shell)], [cq.Face(middle)],
                  abs(intact.Volume()), "B-spline neighbours whose parameter lines meet the edges obliquely")


def _patchwork_surface(skew: float) -> Callable[[], object]:
    """A maker of new copies of the patchwork's surface: a bicubic ``Geom_BSplineSurface``
    with 7 x 7 poles over a 9 x 9 square sheared by ``skew``, 4 spans in u and in v over
    the parameters [0, 3] (so piece (i, j) is [i, i + 1] x [j, j + 1])."""
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt

    from ..occt.compat import array1_int, array1_real, array2_pnt
    n, size, k = 7, 9.0, 4
    poles = array2_pnt(1, n, 1, n)
    for i in range(n):
        for j in range(n):
            u, v = size * i / (n - 1), size * j / (n - 1)
            x, y = u + skew * v, v + 0.3 * skew * math.sin(u)
            z = 1.5 * math.sin(0.5 * x) * math.cos(0.4 * y) + 0.05 * x * y
            poles.SetValue(i + 1, j + 1, gp_Pnt(x, y, z))
    knots, mults = array1_real(1, k + 1), array1_int(1, k + 1)
    for a in range(k + 1):
        knots.SetValue(a + 1, 3.0 * a / k)
        mults.SetValue(a + 1, 4 if a in (0, k) else 1)

    def surface():
        return Geom_BSplineSurface(poles, knots, knots, mults, mults, 3, 3)
    return surface


def _patchwork_walls(surf, i: int, j: int, depth: float) -> list:
    """The walls under piece (i, j)'s sides on the patchwork's border: each border edge
    of the sheet ruled down to a straight segment at z = -depth (TopoDS faces)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepFill import BRepFill
    from OCP.gp import gp_Pnt

    from ..occt.compat import static
    walls = []
    for a0, a1, b0, b1 in ((i, i + 1, j, j), (i, i + 1, j + 1, j + 1), (i, i, j, j + 1),
                           (i + 1, i + 1, j, j + 1)):
        if not ((a0 == a1 and a0 in (0, 3)) or (b0 == b1 and b0 in (0, 3))):
            continue
        iso = surf.UIso(float(a0)) if a0 == a1 else surf.VIso(float(b0))
        lo, hi = (b0, b1) if a0 == a1 else (a0, a1)
        top = BRepBuilderAPI_MakeEdge(iso, float(lo), float(hi)).Edge()
        p0, p1 = iso.Value(float(lo)), iso.Value(float(hi))
        bot = BRepBuilderAPI_MakeEdge(gp_Pnt(p0.X(), p0.Y(), -depth),
                                      gp_Pnt(p1.X(), p1.Y(), -depth)).Edge()
        walls.append(static(BRepFill, "Face")(top, bot))
    return walls


def _patchwork_bottom(surf, depth: float):
    """The patchwork's planar bottom at z = -depth: the polygon under the walls' lower edges."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
    from OCP.gp import gp_Pnt
    poly = BRepBuilderAPI_MakePolygon()
    rim = ((0, 0), (3, 0), (3, 3), (0, 3), (0, 0))
    for (u0, v0), (u1, v1) in zip(rim[:-1], rim[1:]):
        for a in range(3):
            q = surf.Value(u0 + (u1 - u0) * a / 3, v0 + (v1 - v0) * a / 3)
            poly.Add(gp_Pnt(q.X(), q.Y(), -depth))
    poly.Close()
    return BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()


def _sewn(fs: list):
    """The faces sewn (tolerance 1e-7) into one shape, as a CadQuery shape."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
    sew = BRepBuilderAPI_Sewing(1e-7)
    for f in fs:
        sew.Add(f)
    sew.Perform()
    return cq.Shape.cast(sew.SewedShape())


#: The samples, in the order the benchmark prints them.
SAMPLES = [sphere_pentagon, sphere_seam, sphere_star, sphere_circle, sphere_near_equator, sphere_slot,
           sphere_lens, sphere_two_holes, sphere_annulus, box_corner, box_many_faces, cylinder_band,
           torus_hexagon, bspline_patchwork, fillet_strip]
