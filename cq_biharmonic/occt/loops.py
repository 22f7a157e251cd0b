"""Loops: the hole's boundary as closed, ordered chains of free edges.

A *free edge* of a shell is an edge with exactly one adjacent face.  The free
edges of a shape form closed chains; each chain is a :class:`Loop`.  Its edges
are ordered head to tail and every edge carries the direction in which the
*fill* traverses it: opposite to the edge's orientation in its adjacent face, so
that the filled shell is consistently oriented and the hole lies to the left of
the traversal when seen from outside.

Consecutive edges that meet tangentially (a sphere's seam splitting a circle,
a spline split in two) do not make a corner; :attr:`Loop.corners` lists the
edges that start a new side of the patch.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.gp import gp_Pnt, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer

from ..errors import FillError
from .compat import downcast, indexed_shape_map, shapes, static, unique

#: Junctions whose tangents turn by less than this (degrees) are not corners.
CORNER_ANGLE_DEG = 5.0


@dataclass
class LoopEdge:
    """One edge of a loop.

    Attributes:
        edge: the shape's own ``TopoDS_Edge``, oriented FORWARD.
        face: its one adjacent face in the shape (oriented as in the shell), or
            None when the edge has no face (then only G0 is possible, unless
            ``normals`` gives the tangent planes).
        reversed: True when the fill traverses the edge from its last parameter
            to its first.
        index: the edge's index in the shape's edge map (1-based, TopExp order).
        normals: for an edge without a face, the unit normals the fill must have
            along it: a function of points (#m,3) on the edge giving (#m,3) normals
            (the fill lies to the left of the traversal about them); None for none.
    """
    edge: object
    face: object | None
    reversed: bool
    index: int
    normals: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def range(self) -> tuple[float, float]:
        """The edge's parameter range (first, last) of its 3D curve."""
        c = BRepAdaptor_Curve(self.edge)
        return c.FirstParameter(), c.LastParameter()

    def length(self) -> float:
        from OCP.GCPnts import GCPnts_AbscissaPoint
        return static(GCPnts_AbscissaPoint, "Length")(BRepAdaptor_Curve(self.edge))


@dataclass
class Loop:
    """A closed chain of edges in fill-traversal order.

    Attributes:
        edges: the edges, head to tail.
        corners: indices into ``edges`` of the edges that begin a side (the
            junction before them is a corner).  Empty for a smooth loop.
    """
    edges: list[LoopEdge]
    corners: list[int] = field(default_factory=list)

    def length(self) -> float:
        return sum(e.length() for e in self.edges)


def _ends(le: LoopEdge):
    """(start point, start tangent, end point, end tangent) in traversal order."""
    c = BRepAdaptor_Curve(le.edge)
    t0, t1 = c.FirstParameter(), c.LastParameter()
    if le.reversed:
        t0, t1 = t1, t0
    sign = -1.0 if le.reversed else 1.0
    out = []
    for t in (t0, t1):
        p, v = gp_Pnt(), gp_Vec()
        c.D1(t, p, v)
        out += [p, v.Multiplied(sign)]
    return out


def vertices(le: LoopEdge):
    """(start vertex, end vertex) in traversal order."""
    first = static(TopExp, "FirstVertex")(le.edge, True)
    last = static(TopExp, "LastVertex")(le.edge, True)
    return (last, first) if le.reversed else (first, last)


def _turning_deg(a: gp_Vec, b: gp_Vec) -> float:
    if a.Magnitude() < 1e-14 or b.Magnitude() < 1e-14:
        return 180.0
    c = a.Normalized().Dot(b.Normalized())
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _corners(edges: list[LoopEdge]) -> list[int]:
    ends = [_ends(e) for e in edges]
    out = []
    for k in range(len(edges)):
        prev = ends[k - 1]
        if _turning_deg(prev[3], ends[k][1]) > CORNER_ANGLE_DEG:
            out.append(k)
    return out


class Topology:
    """Free edges of a shape, their adjacent faces and traversal directions.

    The edge index map is built at once; the faces' uses of each edge (``orient``) on
    first use (a caller that only maps the user's edges to indices, such as the
    original shape's topology beside its copy's, never pays for them)."""

    def __init__(self, shape):
        self.shape = shape
        self.emap = indexed_shape_map()
        static(TopExp, "MapShapes")(shape, TopAbs_EDGE, self.emap)

    @functools.cached_property
    def orient(self) -> dict[int, list]:
        """Edge index -> [(face, the edge's orientation in that oriented face)] per use."""
        out: dict[int, list] = {}
        faces = TopExp_Explorer(self.shape, TopAbs_FACE)
        while faces.More():
            face = downcast(faces.Current())
            edges = TopExp_Explorer(face, TopAbs_EDGE)
            while edges.More():        # the edge needs no downcast for its index and orientation
                e = edges.Current()
                out.setdefault(self.emap.FindIndex(e), []).append((face, e.Orientation()))
                edges.Next()
            faces.Next()
        return out

    def index(self, edge) -> int:
        return self.emap.FindIndex(edge)

    def is_seam(self, i: int) -> bool:
        uses = self.orient.get(i, [])
        return len(uses) == 2 and uses[0][0].IsSame(uses[1][0])

    def free_edges(self) -> list[int]:
        """Indices of the edges with exactly one adjacent face (seams excluded)."""
        out = []
        for i in range(1, self.emap.Size() + 1):
            if len(self.orient.get(i, [])) != 1:
                continue
            if not static(BRep_Tool, "Degenerated")(downcast(self.emap.FindKey(i))):
                out.append(i)
        return out

    def loop_edge(self, i: int) -> LoopEdge:
        uses = self.orient.get(i, [])
        edge = downcast(self.emap.FindKey(i).Oriented(TopAbs_FORWARD))
        if len(uses) == 1:
            face, o = uses[0]
            return LoopEdge(edge, face, o == TopAbs_FORWARD, i)
        return LoopEdge(edge, None, False, i)


def chain(topo: Topology, idx: Sequence[int], what: str = "edges") -> list[Loop]:
    """Chain edges (indices into ``topo``) head to tail into closed loops.

    Raises:
        FillError: when the edges do not close up (the gap is named).
    """
    pending = [topo.loop_edge(i) for i in idx]
    loops: list[Loop] = []
    while pending:
        # start with an edge that has a face: its direction is fixed, a face-less one's is not
        first = next((k for k, le in enumerate(pending) if le.face is not None), 0)
        cur = [pending.pop(first)]
        start_v, end_v = vertices(cur[0])
        while not end_v.IsSame(start_v):
            nxt = None
            for k, le in enumerate(pending):
                a, b = vertices(le)
                if a.IsSame(end_v):
                    nxt = k
                    break
                if le.face is None and b.IsSame(end_v):
                    le.reversed = not le.reversed
                    nxt = k
                    break
            if nxt is None:
                p = static(BRep_Tool, "Pnt")(end_v)
                q = static(BRep_Tool, "Pnt")(start_v)
                # the nearest unused start, to say how far the chain is from closing
                gap = p.Distance(q)
                for le in pending:
                    gap = min(gap, p.Distance(static(BRep_Tool, "Pnt")(vertices(le)[0])))
                raise FillError(
                    f"the {what} do not form a closed loop: the chain through edge {cur[-1].index} "
                    f"ends at ({p.X():.6g}, {p.Y():.6g}, {p.Z():.6g}) with no edge starting there "
                    f"(nearest free start {gap:.3g} away); pass every edge of the hole's boundary, "
                    f"or sew the shape first so that its edges are shared")
            cur.append(pending.pop(nxt))
            end_v = vertices(cur[-1])[1]
        loops.append(Loop(cur, _corners(cur)))
    return loops


def _as_topods(obj):
    return obj.wrapped if hasattr(obj, "wrapped") else obj


def loops_of(topo: Topology, wire_or_edges) -> list[Loop]:
    """The loops of one user-given wire (or list of edges) in the shape."""
    w = _as_topods(wire_or_edges)
    if isinstance(wire_or_edges, (list, tuple)):
        edges = [_as_topods(e) for e in wire_or_edges]
    elif hasattr(w, "ShapeType") and w.ShapeType() in (TopAbs_WIRE, TopAbs_EDGE):
        edges = unique(w, TopAbs_EDGE)
    else:
        raise FillError(f"a hole loop must be a wire or a list of edges, not {type(wire_or_edges).__name__}")
    idx = []
    for e in edges:
        if not hasattr(e, "ShapeType") or e.ShapeType() != TopAbs_EDGE:
            raise FillError(f"a hole loop holds {type(e).__name__}, not an edge")
        i = topo.index(e)
        if i == 0:
            from OCP.BRepAdaptor import BRepAdaptor_Curve as _C
            c = _C(e)
            p = c.Value(0.5 * (c.FirstParameter() + c.LastParameter()))
            raise FillError(f"an edge of the hole (through ({p.X():.6g}, {p.Y():.6g}, {p.Z():.6g})) "
                            "is not an edge of the shape; take the wires from find_holes(shape) "
                            "or from the shape itself")
        n = len(topo.orient.get(i, []))
        if n > 1:
            from .validate import where
            raise FillError(f"edge {i} of the hole ({where(e)}) is not a free edge of the shape: it "
                            f"borders {n} faces{' (a seam)' if topo.is_seam(i) else ''}; a hole's boundary "
                            "edges border exactly one face (or none: a loose edge of the shape, filled G0)")
        if i in idx:
            from .validate import where
            raise FillError(f"edge {i} of the hole ({where(e)}) is given twice in one loop; give each "
                            "edge of the loop once")
        idx.append(i)
    return chain(topo, idx, "given edges")


def find_loops(shape) -> list[Loop]:
    """Every closed loop of free edges of a ``TopoDS_Shape``, longest first."""
    from .validate import check_topology
    topo = Topology(shape)
    check_topology(topo)
    loops = chain(topo, topo.free_edges())
    return sorted(loops, key=lambda lp: -lp.length())


def loop_wire(loop: Loop):
    """A ``TopoDS_Wire`` of the loop's edges, in traversal order."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeWire
    mk = BRepBuilderAPI_MakeWire()
    for le in loop.edges:
        mk.Add(downcast(le.edge.Reversed()) if le.reversed else le.edge)
    if not mk.IsDone():
        from OCP.BRep import BRep_Builder
        from OCP.TopoDS import TopoDS_Wire
        b, w = BRep_Builder(), TopoDS_Wire()
        b.MakeWire(w)
        for le in loop.edges:
            b.Add(w, le.edge.Reversed() if le.reversed else le.edge)
        return w
    return mk.Wire()


def face_pieces(shape) -> tuple[dict[int, int], object]:
    """The connected piece (an index) of every face of ``shape``, keyed by the face's
    index in the face map that comes with it: faces sharing an edge are in one piece
    (OCCT's connexity blocks, one call however large the model)."""
    from OCP.BOPTools import BOPTools_AlgoTools

    from .compat import shape_list
    fmap = indexed_shape_map()
    for f in shapes(shape, TopAbs_FACE):
        fmap.Add(f)
    blocks = shape_list()
    static(BOPTools_AlgoTools, "MakeConnexityBlocks")(shape, TopAbs_EDGE, TopAbs_FACE, blocks)
    piece = {}
    for k, block in enumerate(blocks):
        for f in shapes(block, TopAbs_FACE):
            piece.setdefault(fmap.FindIndex(f), k)
    return {i: piece.get(i, -i) for i in range(1, fmap.Size() + 1)}, fmap


def _loop_points(lp: Loop, n: int = 16) -> np.ndarray:
    """(#,3) points along a loop (n per edge)."""
    out = []
    for le in lp.edges:
        c = BRepAdaptor_Curve(le.edge)
        for t in np.linspace(c.FirstParameter(), c.LastParameter(), n).tolist():
            p = c.Value(t)
            out.append((p.X(), p.Y(), p.Z()))
    return np.array(out)


def group_by_pieces(topo: Topology, loops: list[Loop]) -> tuple[list[list[Loop]], list[str]]:
    """Holes from loops (longest first), one per loop -- except where the shell falls
    into several connected pieces, which no fill of one loop can join: then the loops of
    different pieces that lie nearest each other are filled together, as one multiply
    connected hole (its longest loop the outer one), until the pieces are joined
    (Kruskal's order over the loop pairs' distances).  Loops further apart than half the
    smaller one's diameter are not joined (separate parts, each closed by its own fills).

    Returns (holes, notes saying which loops were joined and why)."""
    piece_of, fmap = face_pieces(topo.shape)

    def piece(lp: Loop) -> int | None:
        f = next((le.face for le in lp.edges if le.face is not None), None)
        return None if f is None else piece_of[fmap.FindIndex(f)]
    pieces = [piece(lp) for lp in loops]
    if len({p for p in pieces if p is not None}) < 2:
        return [[lp] for lp in loops], []
    pts = [_loop_points(lp) for lp in loops]
    size = [float(np.ptp(p, axis=0).max()) for p in pts]
    pairs = sorted((d, i, j) for i in range(len(loops)) for j in range(i + 1, len(loops))
                   if pieces[i] is not None and pieces[j] is not None and pieces[i] != pieces[j]
                   for d in [float(np.min(np.linalg.norm(pts[i][:, None] - pts[j][None], axis=2)))]
                   if d < 0.5 * min(size[i], size[j]))
    comp = {p: p for p in pieces if p is not None}
    hole_of = list(range(len(loops)))

    def root(p: int) -> int:
        while comp[p] != p:
            p = comp[p]
        return p
    joined = []
    for _, i, j in pairs:
        a, b = root(pieces[i]), root(pieces[j])
        if a != b:
            comp[b] = a
            hi, hj = hole_of[i], hole_of[j]
            hole_of = [hi if h == hj else h for h in hole_of]
            joined.append((i, j))
    groups: dict[int, list[Loop]] = {}
    for k, h in enumerate(hole_of):
        groups.setdefault(h, []).append(loops[k])
    holes = [sorted(g, key=lambda lp: -lp.length()) for g in groups.values()]
    holes.sort(key=lambda g: -g[0].length())
    notes = [f"loops {i} and {j} lie on separate pieces of the shell, which only a fill of both together "
             "can join: they are filled as one hole" for i, j in joined]
    return holes, notes
