"""Realistic parts modelled with build123d (and OCCT's fillet builder for variable radii),
for the holes of ``benchmarks/real_corpus.py`` named ``part:NAME``.

* ``mouse``: a computer-mouse body: a spline footprint extruded and cut by a B-spline
  top surface, the top rim blended with a radius that varies from 9 at the back to 4 at
  the front, the bottom rim with a constant radius 2;
* ``bottle``: a rounded-rectangle bottle: a ruled loft from the body to a round shoulder
  and neck, with fillets at the shoulder (10), at the neck (5) and at the bottom (4);
* ``bracket``: an L bracket with a bolt hole and a bore: a bend fillet, rounded corners,
  fillets on the upright's edges meeting in spherical vertex blends, a filleted bolt hole;
* ``blade``: a turbine-like blade: four twisted, tapering airfoil sections lofted (a
  B-spline suction and pressure side, round leading edge, sharp trailing edge) on a
  platform, with a root fillet.

Each builder returns a ``TopoDS_Solid``; :func:`build` caches them.  Needs build123d
(0.12 on OCP 7.9 or 0.13 on OCP 8); the face selection of the corpus does not rely on
the order in which a kernel lists the faces.
"""
from __future__ import annotations

import functools
import math


def _bd():
    import build123d as bd
    return bd


def _near(a: float, b: float, tol: float = 1e-6) -> bool:
    return abs(a - b) < tol


def _edges(shape, keep) -> list:
    return [e for e in shape.edges() if keep(e)]


# --- mouse --------------------------------------------------------------------------------

def _mouse_outline():
    """The footprint: 116 long (x), 64 wide at the back, 52 at the front; four spline
    edges that meet tangentially (pieces of one periodic spline)."""
    bd = _bd()
    pts = []
    for k in range(16):
        a = 2 * math.pi * k / 16
        x = 58 * math.cos(a)
        w = 32 if x < 0 else 32 - 6 * (x / 58) ** 2
        pts.append((x, w * math.sin(a), 0))
    whole = bd.Edge.make_spline(pts, periodic=True)
    edges = []
    for i in range(4):
        u0, u1 = (i + 0.5) / 4, (i + 1.5) / 4
        us = [u0 + (u1 - u0) * j / 6 for j in range(7)]
        points = [whole.position_at(u % 1.0) for u in us]
        tangents = [whole.tangent_at(us[0] % 1.0), whole.tangent_at(us[-1] % 1.0)]
        edges.append(bd.Edge.make_spline(points, tangents=tangents))
    return bd.Wire(edges)


def mouse():
    bd = _bd()
    from OCP.BRep import BRep_Tool
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.TopExp import TopExp

    from cq_biharmonic.occt.compat import static
    prism = bd.extrude(bd.Face(_mouse_outline()), amount=50)
    grid = []
    for i in range(9):
        x = -75 + 150 * i / 8
        grid.append([bd.Vector(x, -45 + 90 * j / 6,
                               24 + 12 * math.exp(-((x + 12) / 48) ** 2) - 0.0035 * (-45 + 90 * j / 6) ** 2)
                     for j in range(7)])
    top = bd.Face.make_surface_from_array_of_points(grid)
    body = (prism & bd.extrude(top, amount=80, dir=(0, 0, -1))).solids()[0]
    # the top rim: a radius from 9 at the back (x = -58) to 4 at the front (x = 58)
    rim = max(body.faces(), key=lambda f: f.center().Z).edges()
    mk = BRepFilletAPI_MakeFillet(body.wrapped)
    mk.Add(6.0, rim[0].wrapped)
    for k in range(1, mk.NbEdges(1) + 1):
        e = mk.Edge(1, k)
        p0 = static(BRep_Tool, "Pnt")(static(TopExp, "FirstVertex")(e))
        p1 = static(BRep_Tool, "Pnt")(static(TopExp, "LastVertex")(e))
        mk.SetRadius(6.5 - 2.5 * p0.X() / 58, 6.5 - 2.5 * p1.X() / 58, 1, k)
    mk.Build()
    if not mk.IsDone():
        raise RuntimeError("mouse: the variable rim fillet failed")
    body = bd.Solid(mk.Shape())
    bottom = min(body.faces(), key=lambda f: f.center().Z)
    return body.fillet(2.0, bottom.edges()).wrapped


# --- bottle -------------------------------------------------------------------------------

_W, _D, _R = 64.0, 44.0, 12.0   # the body's rounded rectangle


def _rounded_rectangle(z: float):
    """The body's section at height z: 8 edges, from the middle of the +x side, counter-clockwise."""
    bd = _bd()
    hw, hd, r = _W / 2, _D / 2, _R

    def P(x, y):
        return bd.Vector(x, y, z)
    return bd.Wire([
        bd.Edge.make_line(P(hw, -hd + r), P(hw, hd - r)),
        bd.Edge.make_circle(r, bd.Plane((hw - r, hd - r, z)), 0, 90),
        bd.Edge.make_line(P(hw - r, hd), P(-hw + r, hd)),
        bd.Edge.make_circle(r, bd.Plane((-hw + r, hd - r, z)), 90, 180),
        bd.Edge.make_line(P(-hw, hd - r), P(-hw, -hd + r)),
        bd.Edge.make_circle(r, bd.Plane((-hw + r, -hd + r, z)), 180, 270),
        bd.Edge.make_line(P(-hw + r, -hd), P(hw - r, -hd)),
        bd.Edge.make_circle(r, bd.Plane((hw - r, -hd + r, z)), 270, 360)])


def _round_section(z: float, radius: float):
    """A circle as 8 arcs whose ends lie at the angles of the rounded rectangle's vertices."""
    bd = _bd()
    hw, hd, r = _W / 2, _D / 2, _R
    corners = [(hw, -hd + r), (hw, hd - r), (hw - r, hd), (-hw + r, hd), (-hw, hd - r), (-hw, -hd + r),
               (-hw + r, -hd), (hw - r, -hd)]
    angles = [math.degrees(math.atan2(y, x)) % 360 for x, y in corners]
    angles[0] -= 360
    angles.append(angles[0] + 360)
    return bd.Wire([bd.Edge.make_circle(radius, bd.Plane((0, 0, z)), angles[k], angles[k + 1])
                    for k in range(8)])


def bottle():
    bd = _bd()
    body = bd.Solid.make_loft([_rounded_rectangle(0), _rounded_rectangle(110), _round_section(140, 14),
                               _round_section(165, 14)], ruled=True)

    def at(s, z):
        return _edges(s, lambda e: _near(e.start_point().Z, z) and _near(e.end_point().Z, z)
                      and _near(e.center().Z, z))
    body = body.fillet(10.0, at(body, 110))   # shoulder
    body = body.fillet(5.0, at(body, 140))    # neck
    body = body.fillet(4.0, at(body, 0))      # bottom
    return body.wrapped


# --- bracket ------------------------------------------------------------------------------

def bracket():
    bd = _bd()
    base = bd.Box(90, 60, 10, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
    upright = bd.Pos(-40, 0, 0) * bd.Box(10, 60, 70, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
    part = (base + upright) - bd.Pos(25, 0, 0) * bd.Cylinder(8, 40) \
        - bd.Pos(-40, 0, 45) * bd.Rot(0, 90, 0) * bd.Cylinder(9, 40)
    part = part.fillet(6.0, _edges(part, lambda e: _near(e.center().X, -35) and _near(e.center().Z, 10)))
    part = part.fillet(12.0, _edges(part, lambda e: _near(e.center().X, 45) and _near(abs(e.center().Y), 30)))
    # the upright's vertical and top edges and the base's top edges at the free end in one
    # fillet (the chains run through the bend fillet): spheres at the upright's top corners
    up = _edges(part, lambda e: e.center().Z > 20 and e.geom_type == bd.GeomType.LINE
                and (_near(abs(e.center().Y), 30) or _near(e.center().Z, 70)))
    top = _edges(part, lambda e: _near(e.center().Z, 10) and e.center().X > 30)
    part = part.fillet(3.0, up + top)
    hole = _edges(part, lambda e: e.geom_type == bd.GeomType.CIRCLE and _near(e.center().Z, 10)
                  and abs(e.center().X - 25) < 9)
    return part.fillet(2.0, hole).solids()[0].wrapped


# --- blade --------------------------------------------------------------------------------

def _airfoil(z: float, chord: float, twist_deg: float, camber: float = 0.06, thickness: float = 0.12):
    """A cambered NACA-like section at height z, twisted about z: one spline from the
    trailing edge round the leading edge and back, cut at the leading edge into a
    suction and a pressure edge (which so meet tangentially; the trailing edge is sharp)."""
    bd = _bd()

    def yt(x):
        return 5 * thickness * (0.2969 * math.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3
                                - 0.1036 * x ** 4)

    def yc(x):
        return camber * 4 * x * (1 - x)
    xs = [1 - 0.5 * (1 - math.cos(math.pi * k / 10)) for k in range(11)]   # 1 .. 0, cosine spacing
    a = math.radians(twist_deg)

    def P(x, y):
        x, y = (x - 0.35) * chord, y * chord
        return bd.Vector(x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a), z)
    upper = [P(x, yc(x) + yt(x)) for x in xs]
    lower = [P(x, yc(x) - yt(x)) for x in reversed(xs)]
    lower[-1] = upper[0]
    whole = bd.Edge.make_spline(upper + lower[1:])
    u_le = whole.param_at_point(upper[-1])
    return bd.Wire([whole.trim(0.0, u_le), whole.trim(u_le, 1.0)])


def blade():
    bd = _bd()
    sections = [_airfoil(z, 40 - 0.15 * z, 35 - 0.5 * z) for z in (-5.0, 20.0, 45.0, 70.0)]
    part = bd.Box(70, 50, 12, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX)) \
        + bd.Solid.make_loft(sections)
    root = _edges(part, lambda e: _near(e.center().Z, 0) and _near(e.start_point().Z, 0)
                  and abs(e.center().X) < 30 and abs(e.center().Y) < 20)
    return part.fillet(4.0, root).solids()[0].wrapped


BUILDERS = {"mouse": mouse, "bottle": bottle, "bracket": bracket, "blade": blade}


@functools.cache
def build(name: str):
    """The part ``name`` (a TopoDS_Solid), built once per process."""
    if name not in BUILDERS:
        raise KeyError(f"no part named {name!r}; the parts are {', '.join(BUILDERS)}")
    return BUILDERS[name]()


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import real_corpus as rc
    for n in sys.argv[1:] or list(BUILDERS):
        rc.list_faces(rc.PART + n, "solid 0")
