"""Public interface: :func:`find_holes`, :func:`fill_holes`, :func:`fill_hole`.

The caller's shape is copied before anything else (its edges gain pcurves on
the new faces, and that must not touch the caller's topology), so the input
shape is never modified, whether the fill succeeds or not.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.TopAbs import TopAbs_FACE

from ..errors import FillError
from ..occt.compat import downcast, shapes, static
from ..occt.face import assemble
from ..occt.hole import MAX_RESOLUTION, HoleFill, Options, fill_hole_loops
from ..occt.loops import Loop, Topology, find_loops, loop_wire, loops_of
from ..occt.validate import check_holes, check_topology, faceless_edges, where
from .adapters import unwrap


@dataclass
class EdgeReport:
    """Continuity of the fill along one hole edge, measured on the final face.

    Attributes:
        hole, loop, edge: where the edge is (indices).
        gap: largest distance between the edge and the fill (model units).
        angle_deg: largest angle between the normals of the fill and the
            adjacent face (degrees); NaN for G0 edges without a face.
        continuity: "G0", "G1" or "G2": what the edge got (G0 where it borders no face,
            G1 where G2 was asked but it has no face to take a curvature from; the
            report's notes say so).
        ok: gap, (for G1 and G2) angle and (for G2) curvature within the tolerances, or,
            where the data permit no less, within what they permit (``gap_allowed``).
        curvature: G2 edges: the largest relative curvature jump between the fill and
            the face across the edge, measured on the final face with OCCT's surface
            derivatives on both sides (:class:`~cq_biharmonic.occt.face.EdgeFigures`);
            NaN otherwise.
        permitted: G2 edges: the neighbours' own curvature mismatch at the edge's ends
            (same measure).  Where it is large the fill is G1 only near that vertex (the
            report's notes say where), and ``curvature`` is measured away from it; it
            must be within :data:`CURVATURE_TOLERANCE`, but near a vertex where the edges
            run on smoothly and the faces' own curvatures differ (a seam of one face,
            ``occt.hole.SEAM_REACH``): within that mismatch there.
        gap_allowed, angle_allowed: what the gap and the angle may be where they are
            largest: the tolerances, or more where the hole's data permit no less (an
            edge lying off its face, a corner whose edges' ends are apart or whose faces
            meet at an angle; measured before the fill, :mod:`cq_biharmonic.occt.permits`);
            ``limit`` says which, and the report's notes name it.
        gap_over, angle_over: the largest ratio, point by point along the edge, of the
            gap (angle) to what it may be there: above 1 the edge misses somewhere.
    """
    hole: int
    loop: int
    edge: int
    gap: float
    angle_deg: float
    continuity: str
    ok: bool
    curvature: float = float("nan")
    permitted: float = 0.0
    gap_allowed: float = float("nan")
    angle_allowed: float = float("nan")
    limit: str = ""
    gap_over: float = 0.0
    angle_over: float = 0.0


@dataclass
class ThroughReport:
    """How closely the fill passes through one of the points or curves asked of it
    (``through=``), measured on the final face by OCCT's projection (a curve at 201
    points along it).

    Attributes:
        hole: the hole's index; label: the constraint, e.g. "through point 0 at (1, 2, 3)".
        gap: largest distance from its points to the fill (model units).
        angle_deg: angle between the fill's normal and the one asked (NaN without one).
        ok: gap and (with a normal) angle within the tolerances.
    """
    hole: int
    label: str
    gap: float
    angle_deg: float
    ok: bool


@dataclass
class Report:
    """The continuity report of a fill: one :class:`EdgeReport` per hole edge, one
    :class:`ThroughReport` per point or curve the fill was asked to pass through."""
    edges: list[EdgeReport]
    tolerance: float
    angle_tolerance: float
    closed: bool
    valid: bool
    notes: list[str] = field(default_factory=list)
    through: list[ThroughReport] = field(default_factory=list)

    @property
    def max_gap(self) -> float:
        return max((e.gap for e in self.edges), default=0.0)

    @property
    def max_angle_deg(self) -> float:
        a = [e.angle_deg for e in self.edges if e.continuity != "G0" and not math.isnan(e.angle_deg)]
        return max(a, default=0.0)

    @property
    def ok(self) -> bool:
        return self.valid and all(e.ok for e in self.edges) and all(t.ok for t in self.through)

    def to_dict(self) -> dict:
        return dict(ok=self.ok, closed=self.closed, valid=self.valid, tolerance=self.tolerance,
                    angle_tolerance=self.angle_tolerance, max_gap=self.max_gap,
                    max_angle_deg=self.max_angle_deg, notes=list(self.notes),
                    edges=[e.__dict__.copy() for e in self.edges],
                    through=[t.__dict__.copy() for t in self.through])

    def __str__(self) -> str:
        g2 = any(e.continuity == "G2" for e in self.edges)
        lim = any(e.limit for e in self.edges)
        lines = [f"{'hole':>4} {'loop':>4} {'edge':>4} {'cont':>4} {'gap':>10} {'angle(deg)':>11}"
                 + (f" {'curv.jump':>9} {'permitted':>9}" if g2 else "")
                 + (f" {'gap allowed':>11} {'angle allowed':>13}" if lim else "") + "  ok"]
        for e in self.edges:
            curv = (f" {e.curvature:9.2e} {e.permitted:9.2e}" if e.continuity == "G2" else " " * 20) if g2 else ""
            allowed = (f" {e.gap_allowed:11.2e} {e.angle_allowed:13.5f}" if e.limit else " " * 26) if lim else ""
            lines.append(f"{e.hole:4d} {e.loop:4d} {e.edge:4d} {e.continuity:>4} {e.gap:10.2e} "
                         f"{e.angle_deg:11.5f}{curv}{allowed}  {'yes' if e.ok else 'NO'}")
        lines.append(f"max gap {self.max_gap:.2e} (tolerance {self.tolerance:.1e}), max angle "
                     f"{self.max_angle_deg:.5f} deg (tolerance {self.angle_tolerance:g}); "
                     f"{'closed' if self.closed else 'open'}, {'valid' if self.valid else 'INVALID'}")
        lines += [f"hole {t.hole}: {t.label}: gap {t.gap:.2e}" + ("" if math.isnan(t.angle_deg) else
                  f", normal angle {t.angle_deg:.5f} deg") + ("" if t.ok else "  NO") for t in self.through]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


@dataclass
class FillResult:
    """What :func:`fill_holes` returns.

    Attributes:
        shape: the filled solid (a shell if holes remain open), in the caller's library.
        faces: the new faces, one per hole, in the caller's library.
        report: the :class:`Report`.
        holes: the per-hole pipeline figures (mesh size, fit, domain method).
    """
    shape: Any
    faces: list
    report: Report
    holes: list[HoleFill]

    @property
    def face(self):
        """The new face, when one hole was filled."""
        if len(self.faces) != 1:
            raise FillError(f"this result has {len(self.faces)} faces; use .faces")
        return self.faces[0]

    def plot(self, path, **options):
        """Draw the fill's mean curvature and the normal angle along its edges into a PNG,
        or with ``kind="zebra"`` its reflection lines (zebra stripes).

        Delegates to :func:`cq_biharmonic.app.plot.plot_result` (same options: kind, title,
        dpi, size, cmap, stripes); needs matplotlib.  Returns the path written."""
        from .plot import plot_result
        return plot_result(self, path, **options)


def _options(continuity, tension, tolerance, angle_tolerance, resolution, domain, strict=False,
             cross="auto", reference="quadric") -> Options:
    import numbers

    def number(name, v, lo, hi):
        if isinstance(v, (bool, np_bool())) or not isinstance(v, numbers.Real) or not math.isfinite(v) \
                or not lo < v <= hi:
            raise FillError(f"option {name}={v!r} must be a finite number in ({lo:g}, {hi:g}]")
        return float(v)
    if not isinstance(strict, (bool, np_bool())):
        raise FillError(f"option strict={strict!r} must be True or False")
    if isinstance(resolution, (bool, np_bool())) or not isinstance(resolution, numbers.Real) \
            or not math.isfinite(resolution) or not float(resolution).is_integer():
        raise FillError(f"option resolution={resolution!r} must be a whole number of mesh vertices "
                        f"(100 to {MAX_RESOLUTION})")
    if float(resolution) > MAX_RESOLUTION:
        raise FillError(f"option resolution={resolution!r} exceeds the cap of {MAX_RESOLUTION} mesh vertices "
                        "per hole (time and memory grow with it: about a minute and 2 GB at the cap); "
                        "use a smaller resolution")
    if not isinstance(domain, str) or domain not in ("auto", "project", "develop", "rectangle", "polygon"):
        raise FillError(f"option domain={domain!r} must be 'auto', 'project', 'develop', 'rectangle' or 'polygon'")
    if not isinstance(cross, str) or cross not in ("auto", "perpendicular", "own"):
        raise FillError(f"option cross={cross!r} must be 'auto', 'perpendicular' or 'own'")
    if not isinstance(reference, str) or reference not in ("quadric", "none"):
        raise FillError(f"option reference={reference!r} must be 'quadric' or 'none'")
    per_edge: dict[int, str] = {}
    if isinstance(continuity, str):
        cont = continuity.upper()
    else:
        raise FillError(f"option continuity={continuity!r} must be 'G0', 'G1', 'G2' or 'auto'")
    if cont not in ("G0", "G1", "G2", "AUTO"):
        raise FillError(f"option continuity={continuity!r} must be 'G0' (position), 'G1' (tangent plane), "
                        "'G2' (curvature) or 'auto' (G0 along creases, G2 where the neighbours' curvatures agree, "
                        "else G1)")
    return Options(continuity=cont, per_edge=per_edge,
                   tension=number("tension", tension, 0.0, 100.0),
                   tolerance=number("tolerance", tolerance, 0.0, 1.0),
                   angle_tolerance=number("angle_tolerance", angle_tolerance, 0.0, 90.0),
                   resolution=int(number("resolution", resolution, 99.0, float(MAX_RESOLUTION))),
                   domain=domain, cross=cross, reference=reference)


def np_bool():
    try:
        import numpy as np
        return np.bool_
    except ImportError:  # pragma: no cover
        return bool


def _copy(shape):
    cp = BRepBuilderAPI_Copy(shape, False, False)
    return cp.Shape(), cp


def _topods(x):
    return x.wrapped if hasattr(x, "wrapped") else x


def _kind(x):
    t = _topods(x)
    return t.ShapeType() if hasattr(t, "ShapeType") else None


def _loop_edges(item) -> list:
    """The TopoDS edges of one loop given as a wire, an edge or a list of edges."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_WIRE

    from ..occt.compat import unique
    if isinstance(item, (list, tuple)):
        edges = [_topods(e) for e in item]
    elif _kind(item) == TopAbs_WIRE:
        edges = unique(_topods(item), TopAbs_EDGE)
    elif _kind(item) == TopAbs_EDGE:
        edges = [_topods(item)]
    else:
        raise FillError(f"a hole loop must be a wire or a list of edges, not {type(item).__name__}")
    for e in edges:
        if _kind(e) != TopAbs_EDGE:
            raise FillError(f"a hole loop holds a {type(e).__name__}, not an edge")
    if not edges:
        raise FillError("a hole loop has no edges")
    return edges


def _hole_loops(topo: Topology, original: Topology, holes, copier,
                notes: list[str] | None = None) -> list[list[Loop]]:
    """Resolve the caller's ``holes`` argument into loops of the private copy.  For None,
    one hole per loop, except loops on separate pieces of the shell that only a fill of
    both together can join (:func:`~cq_biharmonic.occt.loops.group_by_pieces`; why is
    added to ``notes``)."""
    from OCP.TopAbs import TopAbs_EDGE

    from ..occt.loops import group_by_pieces
    if holes is None:
        groups, why = group_by_pieces(topo, sorted(_all_loops(topo), key=lambda lp: -lp.length()))
        if notes is not None:
            notes += why
        return groups
    if not isinstance(holes, (list, tuple)):
        holes = [holes]
    out: list[list[Loop]] = []
    for h in holes:
        many = isinstance(h, (list, tuple)) and len(h) > 0 and _kind(h[0]) != TopAbs_EDGE
        group = []
        for item in (h if many else [h]):
            mapped = []
            for e in _loop_edges(item):
                if static(BRep_Tool, "Degenerated")(downcast(e)):
                    continue        # a pole's edge of a face's wire: not part of any boundary
                if original.index(e) == 0:
                    from OCP.BRepAdaptor import BRepAdaptor_Curve
                    c = BRepAdaptor_Curve(e)
                    p = c.Value(0.5 * (c.FirstParameter() + c.LastParameter()))
                    raise FillError(f"an edge of hole {len(out)} (through ({p.X():.6g}, {p.Y():.6g}, "
                                    f"{p.Z():.6g})) is not an edge of the shape; take the wires from "
                                    "find_holes(shape) or from the shape itself")
                mapped.append(copier.ModifiedShape(e))
            group += loops_of(topo, mapped)
        out.append(group)
    return out


def _edge_levels(pairs, topo: Topology, original: Topology, copier, groups, name: str) -> dict:
    """{edge index in the copy: level} for the caller's (edges, level) pairs (``g0_edges``,
    ``edge_continuity``): each edges item an edge or a wire (all its edges) or a list, or
    an edge's number as the package's messages give it (its index among the shape's
    edges, TopExp.MapShapes order, from 1)."""
    on_holes = {le.index for g in groups for lp in g for le in lp.edges}
    n_edges = original.emap.Extent()

    import numbers

    def edges_of(items) -> list:
        if isinstance(items, numbers.Integral) and not isinstance(items, (bool, np_bool())):
            if not 1 <= int(items) <= n_edges:
                raise FillError(f"{name}: edge {int(items)}: the shape's edges are numbered 1 to {n_edges}")
            from ..occt.compat import downcast
            return [downcast(original.emap.FindKey(int(items)))]
        if isinstance(items, (list, tuple)) and any(isinstance(x, numbers.Integral) for x in items):
            return [e for x in items for e in edges_of(x)]
        return _loop_edges(items)
    out = {}
    for items, level in pairs:
        for e in edges_of(items):
            if original.index(e) == 0:
                raise FillError(f"{name}: the edge through {where(e)} is not an edge of the shape")
            i = topo.index(copier.ModifiedShape(e))
            if i not in on_holes:
                raise FillError(f"{name}: the edge through {where(e)} does not bound a hole being filled")
            out[i] = level
    return out


def _continuity_pairs(edge_continuity) -> list[tuple[Any, str]]:
    """The caller's ``edge_continuity`` ({edge or wire: level} or [(edge or wire, level)])
    as checked (item, level) pairs."""
    if edge_continuity is None:
        return []
    if isinstance(edge_continuity, dict):
        pairs = list(edge_continuity.items())
    elif isinstance(edge_continuity, (list, tuple)) and all(
            isinstance(p, (list, tuple)) and len(p) == 2 for p in edge_continuity):
        pairs = [tuple(p) for p in edge_continuity]
    else:
        raise FillError(f"option edge_continuity={edge_continuity!r:.80} must be a dict {{edge: 'G0' | 'G1' | "
                        "'G2'}} or a list of (edge, level) pairs")
    out = []
    for item, level in pairs:
        if not isinstance(level, str) or level.upper() not in ("G0", "G1", "G2"):
            raise FillError(f"edge_continuity: the level {level!r} must be 'G0' (position), 'G1' (tangent "
                            "plane) or 'G2' (curvature)")
        out.append((item, level.upper()))
    return out


def _all_loops(topo: Topology) -> list[Loop]:
    from ..occt.loops import chain
    return chain(topo, topo.free_edges())


def find_holes(shape) -> list[list]:
    """The holes of a shape as :func:`fill_holes` fills them by default, longest first.

    Every open boundary loop is its own hole, except loops that lie on separate pieces
    of the shell and only a fill of both together can join (a band left between two
    pieces, e.g. a cylinder whose top fillet was removed): those are one multiply
    connected hole, its longest loop first.  Any other grouping is the caller's to
    pass to :func:`fill_holes`.

    Args:
        shape: a CadQuery or build123d shape (or Workplane), or a TopoDS_Shape.

    Returns:
        A list of holes, each a list of wires (outer loop first), in the caller's
        library, edges in fill order.

    Raises:
        FillError: if the shape is not a shape, or its free edges do not close up.
    """
    from ..occt.loops import group_by_pieces
    ts, wrap = unwrap(shape)
    groups, _ = group_by_pieces(Topology(ts), find_loops(ts))
    return [[wrap(loop_wire(lp)) for lp in g] for g in groups]


def fill_holes(shape, holes=None, *, continuity: str = "auto", tension: float = 1.0,
               tolerance: float = 1e-6, angle_tolerance: float = 0.01, resolution: int = 1500,
               domain: str = "auto", strict: bool = False, cross: str = "auto", reference: str = "quadric",
               g0_edges=None, edge_continuity=None, through=None, progress=None) -> FillResult:
    """Fill holes of a shell or solid with ribbon-based biharmonic patches.

    Args:
        shape: a CadQuery or build123d shape (or Workplane), or a TopoDS_Shape,
            whose faces leave one or more holes.
        holes: None (the holes of :func:`find_holes`), or one item per hole: a
            wire, or a list of wires (outer loop first) for a multiply connected hole.
        continuity: "auto" (the default: G0 along the hole's creases, edges whose face
            lies more than 45 degrees off the one tangent plane a tangent-continuous fill
            can have at a corner of the edge, or that leave by more than 10 degrees all
            along the plane the hole lies on which another edge's face is tangent to (the
            part's sharp edges: a box's top between its vertical sides, a nut's face
            between its flats and chamfer); elsewhere per hole G2 where the faces'
            curvatures agree at every vertex of its loops and bend gently over it, else
            G1, and G1 where the G2 fill misses a tolerance that the G1 fill meets; the
            report's notes say which and why), "G1" (tangent to the faces around the hole), "G2" (their
            curvature too: curvature continuity; at corners where the faces' own
            curvatures disagree, as near as they permit, the report says how near), or
            "G0".
        tension: scale of the cross-boundary derivatives; 1 makes the patch
            isometric to its domain at the boundary, larger values make it bulge.
        tolerance: largest gap allowed between a hole edge and the fill (model units).
        angle_tolerance: largest normal angle allowed along G1 edges (degrees).
        resolution: about how many vertices the domain mesh of each hole has
            (a whole number, 100 to :data:`MAX_RESOLUTION` = 200000).
        domain: "auto", "project", "develop", "rectangle" or "polygon" (how loops are
            mapped to the plane, :mod:`cq_biharmonic.core.domain`; "rectangle" for one loop
            of four corners, which "auto" takes where the neighbours are steep; "polygon"
            for one loop, convex whatever the hole does, which "auto" takes where neither
            the projection nor the development is simple).
        strict: raise :class:`FillError` when a tolerance is missed, or when G1 is
            asked along a hole edge that borders no face (True or False).
        cross: the ribbons' cross-boundary direction: "auto" (a B-spline face's own
            parameter direction where the edge is one of its parameter lines, the
            perpendicular tangent elsewhere), "perpendicular" or "own" (README, Options).
        reference: "quadric" (default): the patch is measured against the quadric best
            fitting the hole's boundary (positions and normals): its fairness energy is of
            the difference, and a hole whose boundary lies on a quadric (a plane, sphere,
            cylinder, cone, a box's vertex blend) is filled with that quadric: a plane,
            sphere, circular cylinder or torus on which the boundary lies within half the
            tolerances (every edge G1 or G2, the default tension, cross and domain, no
            ``through``) exactly, as OCCT's own analytic surface trimmed by the hole's
            edges, without a mesh or fit (:mod:`cq_biharmonic.core.analytic`; kept where it
            meets the tolerances, and along G2 edges the neighbours' curvature); "none": against
            the domain's plane, the paper's patch (:mod:`cq_biharmonic.core.reference`).
        g0_edges: edges of the shape (a list, or a wire) along which the fill is only G0;
            an edge may be given by the number the package's messages name it by (its
            index among the shape's edges, TopExp.MapShapes order, from 1), here and in
            ``edge_continuity``.
        edge_continuity: per edge its own continuity, mixed on one hole: a dict
            ``{edge or wire: "G0" | "G1" | "G2"}`` or a list of (edge or wire, level)
            pairs; edges not named get ``continuity`` (``g0_edges`` still applies).
        through: points, ``(point, normal)`` pairs and curves (edges, wires) the fill
            passes through; with several holes one list per hole, or a dict {hole: list}.
            One outside the hole is a FillError naming it (README, "Points and curves").
        progress: None, or ``progress(done, total, info)`` called after each hole
            (``info`` a :class:`HoleProgress`); an exception it raises stops the fill.

    A hole edge that borders no face is filled G0 (``report.notes`` names it; with
    ``strict`` and G1 asked, a FillError).  The input is checked before anything is
    filled (:mod:`cq_biharmonic.occt.validate`): non-manifold edges, inconsistently
    oriented faces, repeated edges or loops, zero-length edges, loops not nested as
    given raise FillError naming the edge or loop.  A missed tolerance without
    ``strict`` is a :class:`~cq_biharmonic.errors.FillWarning`.  Where the hole's data
    permit less than the tolerances (edges off their faces, corners whose edges' ends
    are apart or whose faces meet at an angle), the edges are held to what they permit
    there (:mod:`cq_biharmonic.occt.permits`; the report's notes say where).  A fill that
    folds over against a face, a filled shape BRepCheck finds invalid (the input being
    valid), and a fill far beyond what the data permit (WRONG_GAP_FACTOR times
    ``tolerance``, WRONG_ANGLE_FACTOR times ``angle_tolerance``: 1e-4, 0.5 degrees at the
    defaults; filled again first with the other domains and a finer mesh) are a
    FillError whatever ``strict`` says.

    Returns:
        A :class:`FillResult`; ``.shape`` is in the caller's library.

    Raises:
        FillError: bad input, a hole that cannot be filled, or (strict) a missed tolerance.
    """
    opts = _options(continuity, tension, tolerance, angle_tolerance, resolution, domain, strict, cross, reference)
    levels = _continuity_pairs(edge_continuity)
    if progress is not None and not callable(progress):
        raise FillError(f"option progress={progress!r:.60} must be None or a callable progress(done, total, info)")
    ts, wrap = unwrap(shape)
    grouping: list[str] = []
    work, groups = _checked_holes(ts, holes, g0_edges, opts, grouping, levels)
    per_hole = _through(through, len(groups))
    pre_notes = grouping + _faceless_notes(groups, opts, strict)
    fills = _fill_groups(groups, per_hole, opts, progress)
    solid, closed, valid = assemble(work, [h.face for h in fills], [h.face for h in fills if h.checked])
    if not valid:
        pre_notes.append(_refuse_invalid(ts, fills))
    report = _report(fills, opts, closed, valid, pre_notes, strict)
    return FillResult(wrap(solid), [wrap(h.face) for h in fills], report, fills)


def _plain(item: Any) -> Any:
    """A caller's constraint with CadQuery/build123d wrappers taken off (pairs too)."""
    if isinstance(item, tuple) and len(item) == 2:
        return tuple(_plain(x) for x in item)
    w = getattr(item, "wrapped", None)
    return item if w is None else w


def _through(through, n_holes: int) -> list[list]:
    """Per hole its constraints (:class:`~cq_biharmonic.occt.hole.Through`), from ``through``
    (see :func:`fill_holes`), checked before any fill."""
    from ..occt.constraints import through_items
    if through is None:
        return [[] for _ in range(n_holes)]
    if isinstance(through, dict):
        bad = [k for k in through if not (isinstance(k, int) and 0 <= k < n_holes)]
        if bad:
            raise FillError(f"through: hole index {bad[0]!r} is not one of the {n_holes} hole(s) being filled")
        return [through_items([_plain(x) for x in through.get(h, [])]) for h in range(n_holes)]
    items = list(through) if hasattr(through, "__iter__") and not isinstance(through, (str, bytes)) else None
    if items is None:
        raise FillError(f"through must be a list of points and curves, got {type(through).__name__}")
    nested = bool(items) and all(isinstance(x, list) for x in items)
    if nested and len(items) == n_holes and n_holes > 1:
        return [through_items([_plain(x) for x in lst]) for lst in items]
    if n_holes != 1 and items:
        raise FillError(f"through: {n_holes} holes are being filled; give one list of points and curves per hole "
                        "(a list of lists, or a dict {hole index: list})")
    return [through_items([_plain(x) for x in items])] * n_holes


@dataclass(frozen=True)
class HoleProgress:
    """What ``fill_holes(..., progress=...)`` is told after each hole.

    Attributes:
        hole: the hole's index (the order of ``holes``, as in the report's ``hole``).
        loops, edges: its number of boundary loops and of edges.
        max_gap: largest gap between its edges and the fill (model units).
        max_angle_deg: largest normal angle along its G1 edges (degrees; 0 with none).
        ok: every edge (and point or curve of ``through``) within the tolerances.
        seconds: time taken by this hole's fill.
        mesh_vertices: vertices of its domain mesh (0 for an analytic fill).
        domain: how its loops were mapped to the plane ("project", "develop", "rectangle" or
            "polygon"), or "analytic": filled with the plane, sphere, cylinder or torus its
            boundary lies on, without a mesh (:mod:`cq_biharmonic.core.analytic`).
    """
    hole: int
    loops: int
    edges: int
    max_gap: float
    max_angle_deg: float
    ok: bool
    seconds: float
    mesh_vertices: int
    domain: str


def _fill_groups(groups: list[list[Loop]], per_hole: list[list], opts: Options, progress) -> list[HoleFill]:
    """Fill the holes one after the other (each with its ``through`` constraints), telling
    ``progress`` (if given) after each."""
    fills: list[HoleFill] = []
    for g, t in zip(groups, per_hole):
        t0 = time.perf_counter()
        h = _fill_one(len(fills), g, opts, t)
        fills.append(h)
        if progress is not None:
            angles = [f.angle_deg for f in h.figures if f.continuity != "G0" and not math.isnan(f.angle_deg)]
            ok = all(_edge_ok(f, opts) for f in h.figures) and all(_through_ok(c, opts) for c in h.through)
            progress(len(fills), len(groups), HoleProgress(
                hole=len(fills) - 1, loops=len(g), edges=len(h.figures),
                max_gap=max((f.gap for f in h.figures), default=0.0), max_angle_deg=max(angles, default=0.0),
                ok=ok, seconds=time.perf_counter() - t0, mesh_vertices=h.mesh_vertices, domain=h.domain_method))
    return fills


def _fill_one(hi: int, loops: list[Loop], opts: Options, through: list) -> HoleFill:
    """Fill hole ``hi`` (:func:`_checked_fill`), with continuity="auto" again G1 where its
    G2 fill misses (:func:`_auto_fallback`)."""
    return _auto_fallback(hi, loops, _checked_fill(hi, loops, opts, through), opts, through)


def _checked_fill(hi: int, loops: list[Loop], opts: Options, through: list) -> HoleFill:
    """Fill hole ``hi``, filled again where it folds inside or misses by far, refused where
    it folds against a face; a FillError from inside the fill is said with the hole's name
    and where it is (its first edge, in model coordinates), and what to try."""
    try:
        h = _unfolded(hi, loops, opts, through)
    except FillError as e:
        msg = str(e)
        if msg.startswith("hole "):
            raise
        n = sum(len(lp.edges) for lp in loops)
        hint = "" if "resolution" in msg or "domain" in msg else (
            "; try a higher resolution (e.g. resolution=6000), domain='develop', or fill it in smaller holes")
        raise FillError(f"hole {hi} ({len(loops)} loop{'s' if len(loops) > 1 else ''}, {n} edge{'s' if n > 1 else ''}, "
                        f"edge {loops[0].edges[0].index} {where(loops[0].edges[0].edge)}): {msg}{hint}") from e
    _refuse_folds(hi, loops, h)
    return _mend_far_misses(hi, loops, h, opts, through)


def _auto_fallback(hi: int, loops: list[Loop], h: HoleFill, opts: Options, through: list) -> HoleFill:
    """Where ``continuity="auto"`` gave a hole G2 and its fill misses a tolerance (gap,
    angle or curvature), the hole is filled again with those edges G1, and the G1 fill is
    kept, with a note saying so, when its gaps and angles are within the tolerances or
    nearer them than the G2 fill's (position and tangency come first; G2 is what auto
    adds where it can be met).  The rings between a fillet and its neighbours: their G2
    fills came within 2e-6 and 0.015 degrees, their curvature jumps up to 0.09; G1 fills
    within 1e-6 and 0.01.  Otherwise ``h`` is returned as it is."""
    import dataclasses
    auto = opts.continuity == "AUTO" or "AUTO" in opts.per_edge.values()
    if not auto or not any(f.continuity == "G2" for f in h.figures) or all(_edge_ok(f, opts) for f in h.figures):
        return h
    g1 = dataclasses.replace(opts, auto_g2=False)       # still auto: its creases G0, the rest G1
    try:
        h1 = _checked_fill(hi, loops, g1, through)
    except FillError:
        return h

    def score(g: HoleFill) -> float:
        """The largest gap or angle over what it may be (the tolerances, or what the data permit)."""
        return max((max(f.gap_over, 0.0 if f.continuity == "G0" else f.angle_over) for f in g.figures), default=0.0)
    if score(h1) > max(1.0, score(h)):
        return h
    missed = [f for f in h.figures if not _edge_ok(f, opts)]
    w = max(missed, key=lambda f: max(f.gap_over, f.angle_over, f.curvature_over if f.continuity == "G2" else 0.0))
    h1.notes = h1.notes + [
        f"continuity auto: G1: the G2 fill missed the tolerances (edge {loops[w.loop].edges[w.edge].index}: "
        f"gap {w.gap:.2e}, angle {w.angle_deg:.4f} deg, curvature jump {w.curvature:.3g}); the G1 fill is "
        + ("within them" if score(h1) <= 1.0 else "nearer them")]
    return h1


#: Resolutions (factors on the caller's) a hole whose fit folded inside is filled at again.
REFOLD_FACTORS = (2.5, 0.5)
#: A fit whose normals at neighbouring mesh vertices differ by more than this (degrees)
#: has folded over inside the hole (:meth:`~cq_biharmonic.core.patch.Patch.fold`).
INNER_FOLD_DEG = 120.0


def _other_domains(opts: Options, h: HoleFill) -> list[tuple[str, Options]]:
    """(label, options) with each planar domain other than the one ``h`` was filled on;
    none where the caller chose the domain."""
    import dataclasses
    return [(f"domain={m!r}", dataclasses.replace(opts, domain=m))
            for m in ("project", "develop", "rectangle", "polygon") if opts.domain == "auto" and m != h.domain_method]


def _first_fill(loops: list[Loop], through: list, tries: list[tuple[str, Options]],
                fault: Callable[[HoleFill], str]) -> tuple[HoleFill | None, list[tuple[str, str]]]:
    """Fill the hole with each (label, options) of ``tries`` in turn until one has no
    fault (``fault(h)``: "" for none, else what is wrong with it).

    Returns:
        (that fill or None, per try before it its label and what came out: "no fill"
        for a FillError, else its fault)."""
    out = []
    for label, o in tries:
        try:
            h = fill_hole_loops(loops, o, through)
        except FillError:
            out.append((label, "no fill"))
            continue
        why = fault(h)
        if not why:
            return h, out
        out.append((label, why))
    return None, out


def _unfolded(hi: int, loops: list[Loop], opts: Options, through: list) -> HoleFill:
    """Fill hole ``hi``; where the fit folds over inside the hole (its normals at
    neighbouring mesh vertices more than INNER_FOLD_DEG apart,
    :meth:`~cq_biharmonic.core.patch.Patch.fold`: a pleat the edges' checks cannot see),
    fill it again at other resolutions (REFOLD_FACTORS), then (with ``domain="auto"``)
    with the other planar domains, and keep the first that does not fold, saying so in
    its notes.

    Raises:
        FillError: every fill tried folds."""
    import dataclasses
    h = fill_hole_loops(loops, opts, through)
    if h.inner_fold[0] <= INNER_FOLD_DEG:
        return h
    deg, x = h.inner_fold
    tries = [(str(res), dataclasses.replace(opts, resolution=res)) for res in
             (int(min(MAX_RESOLUTION, max(300, round(opts.resolution * f)))) for f in REFOLD_FACTORS)]
    tries += _other_domains(opts, h)
    h2, tried = _first_fill(loops, through, tries, lambda g: "folds" if g.inner_fold[0] > INNER_FOLD_DEG else "")
    if h2 is not None:
        label = tries[len(tried)][0]
        how = f"with {label}" if label.startswith("domain=") else f"at resolution {label}"
        h2.notes.append(f"at resolution {opts.resolution} the fill folded over inside the hole near "
                        f"({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}) (its normal turned {deg:.0f} degrees "
                        f"between neighbouring points); filled {how} instead")
        return h2
    resolutions = [t for t, _ in tried if not t.startswith("domain=")]
    domains = [t for t, _ in tried if t.startswith("domain=")]
    hint = _crease_hint(loops, h, h.figures)
    raise FillError(f"the fill folds over inside the hole near ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}): its normal "
                    f"turns {deg:.0f} degrees between neighbouring points there, at resolution {opts.resolution} "
                    f"and at {', '.join(resolutions)}"
                    + (f"; with {', '.join(domains)} it folds or cannot be filled as well" if domains else "")
                    + f"; no fill is returned.{hint}  {'Or try' if hint else 'Try'} "
                    + ("" if domains else "domain='develop', or ") + "filling the hole in smaller pieces")


#: A fill whose normal turns more than this (degrees) from the neighbour's along an edge
#: has folded over against it: a wrong result, refused whatever ``strict`` says.  Near a
#: corner where the data force the fill's normal away from a face (EdgeFigures.angle_allowed),
#: the turn is counted beyond that.
FOLD_DEG = 90.0


def _crease_hint(loops: list[Loop], h: HoleFill, missed: list) -> str:
    """What to try when edges ``missed`` (EdgeFigures) meet at a corner where their faces
    meet at an angle (no surface is tangent to both there); "" when none does."""
    creases = [c for c in (h.permits.corners if h.permits is not None else [])
               if c.angle_deg > 1.0 and any(g.continuity != "G0" and loops[g.loop].edges[g.edge].index in c.edges
                                            for g in missed)]
    if not creases:
        return ""
    c = max(creases, key=lambda c: c.angle_deg)
    x = c.point
    return (f"  The faces meet at {c.angle_deg:.3g} degrees at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}), where "
            f"edges {c.edges[0]} and {c.edges[1]} meet: no surface is tangent to both there.  Fill those "
            f"edges G0 (edge_continuity={{{c.edges[0]}: 'G0', {c.edges[1]}: 'G0'}}, or their edges), or the "
            "whole hole (continuity='G0') where its faces met the removed ones at sharp edges, or split the "
            "hole at that corner.")


def _refuse_folds(hi: int, loops: list[Loop], h: HoleFill) -> None:
    """Raise FillError when the fill folds over against a face along a G1 edge of hole ``hi``
    (a G0 edge asks nothing of the normal)."""
    folded = [f for f in h.figures if f.continuity != "G0" and not math.isnan(f.angle_deg)
              and f.angle_beyond > FOLD_DEG]
    if folded:
        f = folded[0]
        le = loops[f.loop].edges[f.edge]
        hint = _crease_hint(loops, h, folded) or (
            "  Try domain='develop', a higher resolution, or fill the hole in smaller pieces")
        raise FillError(f"hole {hi}: the fill folds over against the face across edge {le.index} "
                        f"({where(le.edge)}): its normal turns {f.angle_deg:.0f} degrees from the face's there "
                        f"({len(folded)} edge(s) so); no fill is returned.{hint}")


#: A fill that misses what the data permit (EdgeFigures.gap_allowed, angle_allowed) by more
#: than these many times the tolerances (gap, angle; but never less than at the default
#: tolerances, FAR_FLOORS) somewhere along an edge is a wrong result, refused whatever
#: ``strict`` says (at the default tolerances: 1e-4 beyond the gap the data permit, 0.5
#: degrees beyond the angle); a smaller miss is a FillWarning.
WRONG_GAP_FACTOR = 100.0
WRONG_ANGLE_FACTOR = 50.0
FAR_FLOORS = (1e-6, 0.01)


def _far_limits(opts: Options) -> tuple[float, float]:
    """(gap, angle in degrees) beyond what the data permit that make a fill far off."""
    return (WRONG_GAP_FACTOR * max(opts.tolerance, FAR_FLOORS[0]),
            WRONG_ANGLE_FACTOR * max(opts.angle_tolerance, FAR_FLOORS[1]))


def _far_misses(h: HoleFill, opts: Options) -> list:
    """The edges (EdgeFigures) along which the fill of ``h`` misses what the data permit by
    more than :func:`_far_limits`; the worst first
    (by how many times that it misses)."""
    def excess(f) -> float:
        a = 0.0 if f.continuity == "G0" or math.isnan(f.angle_deg) else f.angle_beyond - opts.angle_tolerance
        return max(f.gap_beyond / lim_gap, a / lim_angle)
    lim_gap, lim_angle = _far_limits(opts)
    return sorted((f for f in h.figures if excess(f) > 1.0), key=excess, reverse=True)


def _far_miss_message(hi: int, loops: list[Loop], h: HoleFill, missed: list, opts: Options,
                      tried: list[str]) -> str:
    """The FillError message for hole ``hi`` whose fill misses edges ``missed`` (worst
    first) by far: where, the figures, what the data permit, what was tried (``tried``:
    the other fills and how each came out) and what to try."""
    f = missed[0]
    if f.gap_beyond > _far_limits(opts)[0]:
        what = (f"lies up to {f.gap:.2e} off it, {f.gap_beyond:.2e} beyond the {f.gap_allowed:.2e} the data "
                f"permit there{f' ({f.limit})' if f.limit else ''}")
        accept = f"tolerance={float(f'{f.gap:.1e}'):g}"
    else:
        what = (f"turns up to {f.angle_deg:.3g} degrees from the face's normal there, "
                f"{f.angle_beyond - opts.angle_tolerance:.3g} beyond the {f.angle_allowed:.3g} the data permit"
                f"{f' ({f.limit})' if f.limit else ''}")
        accept = f"angle_tolerance={float(f'{f.angle_deg:.1e}'):g}"
    le = loops[f.loop].edges[f.edge]
    hint = _crease_hint(loops, h, missed)
    return (f"hole {hi}: the fill misses edge {le.index} ({where(le.edge)}): it {what}"
            f"{f' ({len(missed)} edges miss so)' if len(missed) > 1 else ''}; no fill is returned"
            + (f" (also tried {'; '.join(tried)})." if tried else ".")
            + f"{hint}  {'Or try' if hint else 'Try'} "
            + ("" if tried else "another domain (domain='project', 'develop', 'rectangle' or 'polygon'), a higher "
               "resolution, or ")
            + f"filling it in smaller holes; {accept} accepts a fill this far off")


#: The resolution (a factor on the caller's) a hole whose fill misses by far is filled at
#: again, after the other domains.
REMISS_FACTOR = 2.5


def _mend_far_misses(hi: int, loops: list[Loop], h: HoleFill, opts: Options, through: list) -> HoleFill:
    """Fill hole ``hi`` again where its fill ``h`` misses what the data permit by far
    (:func:`_far_misses`): with each other planar domain when the caller left the choice
    to auto, then at REMISS_FACTOR times the resolution; keep the first fill that neither
    folds nor misses by far, saying so in its notes.

    Raises:
        FillError: every fill tried misses by far (the first one's figures, and what was
            tried): a wrong result, refused whatever ``strict`` says."""
    import dataclasses
    missed = _far_misses(h, opts)
    if not missed:
        return h
    tries = _other_domains(opts, h)
    res = int(min(MAX_RESOLUTION, round(opts.resolution * REMISS_FACTOR)))
    if res > opts.resolution:
        tries.append((f"resolution={res}", dataclasses.replace(opts, resolution=res)))

    def fault(g: HoleFill) -> str:
        if g.inner_fold[0] > INNER_FOLD_DEG or any(f.continuity != "G0" and f.angle_beyond > FOLD_DEG
                                                   for f in g.figures):
            return "folds"
        return "misses too" if _far_misses(g, opts) else ""
    h2, tried = _first_fill(loops, through, tries, fault)
    if h2 is not None:
        f = missed[0]
        h2.notes.append(f"with domain {h.domain_method!r} at resolution {opts.resolution} the fill missed edge "
                        f"{loops[f.loop].edges[f.edge].index} by far (gap {f.gap:.2e}, angle "
                        f"{f.angle_deg:.3g} deg); filled with {tries[len(tried)][0]} instead")
        return h2
    raise FillError(_far_miss_message(hi, loops, h, missed, opts, [f"{label}: {why}" for label, why in tried]))


def _refuse_invalid(ts, fills: list[HoleFill]) -> str:
    """Raise FillError for a filled shape BRepCheck finds invalid when the input was valid:
    a wrong result, refused whatever ``strict`` says.  Where the input itself is not
    valid, no result can be; then this returns the report's note that says so."""
    from ..occt.face import valid_shape
    if not valid_shape(ts):
        return ("the input shape is not valid (BRepCheck) either, so the filled one cannot be; "
                "it is returned as it is (ShapeFix_Shape may mend the input)")
    bad = [i for i, h in enumerate(fills) if not valid_shape(h.face)]
    if bad:
        h = fills[bad[0]]
        le = h.loops[0].edges[0]
        raise FillError(f"hole {bad[0]} (edge {le.index}, {where(le.edge)}): its fill face is not valid "
                        f"(BRepCheck){f' ({len(bad)} holes so)' if len(bad) > 1 else ''}; no shape is returned.  "
                        "Try a higher resolution, domain='develop', or fill the hole in smaller pieces")
    raise FillError("the filled shape is not valid (BRepCheck) though the input and every fill face are; no shape "
                    "is returned.  Fill the holes one at a time (holes=[...]) to find the one that breaks it")


#: The relative curvature jump a G2 edge may have (EdgeReport.curvature): the fit's
#: curvature tolerance.
CURVATURE_TOLERANCE = 1e-2


def _edge_ok(f, opts: Options) -> bool:
    """Whether one edge's figures meet the tolerances (the angle along G1 and G2 edges, the
    curvature along G2 edges, up to what the neighbours permit), point by point raised
    where the data permit no less (EdgeFigures.within_gap, within_angle).  An angle or a
    curvature that could not be measured (NaN: the face has no normal or curvature at any
    point measured) is not a success."""
    return (f.within_gap and (f.continuity == "G0" or (not math.isnan(f.angle_deg) and f.within_angle))
            and (f.continuity != "G2" or (not math.isnan(f.curvature_over) and f.curvature_over <= 1.0)))


def _where_missed(e) -> str:
    """One missed edge for a message: where, the gap, the angle (G1, G2), the curvature (G2),
    and how far beyond what it may be they go where the data permit less than the
    tolerances."""
    over = ""
    if e.limit and max(e.gap_over, e.angle_over) > 1.0:
        over = f", up to {max(e.gap_over, e.angle_over):.3g} times what the data permit"
    return (f"hole {e.hole} loop {e.loop} edge {e.edge} (gap {e.gap:.2e}"
            + (f", angle {e.angle_deg:.4f} deg" if e.continuity != "G0" else "")
            + (f", curvature jump {e.curvature:.3g}" if e.continuity == "G2" else "") + over + ")")


def _through_ok(t, opts: Options) -> bool:
    """Whether a point or curve the fill passes through is met (the angle where a normal was given)."""
    return t.gap <= opts.tolerance and (math.isnan(t.angle_deg) or t.angle_deg <= opts.angle_tolerance)


def _checked_holes(ts, holes, g0_edges, opts: Options, notes: list[str] | None = None,
                   levels: list[tuple[Any, str]] | None = None) -> tuple[Any, list[list[Loop]]]:
    """Copy the shape and resolve and check the holes to fill in the copy.

    Adds the caller's ``levels`` ((edges, level) pairs) and then ``g0_edges`` to
    ``opts.per_edge``, and how loops were grouped
    (where the default grouping joined loops) to ``notes``.

    Returns:
        (work, groups): the private copy of the ``TopoDS_Shape`` ``ts``, and per
        hole its loops in the copy (outer loop first).

    Raises:
        FillError: the shape has no faces or no holes, ``holes`` is empty, or a
            topology, hole or ``g0_edges`` check fails.
    """
    if not shapes(ts, TopAbs_FACE):
        raise FillError("the shape has no faces: pass the shell or solid whose faces leave the hole")
    if isinstance(holes, (list, tuple)) and len(holes) == 0:
        raise FillError("holes=[] names no hole: pass None to fill every open loop, or one wire (or list "
                        "of wires, outer loop first) per hole")
    work, copier = _copy(ts)
    topo = Topology(work)
    check_topology(topo)
    groups = _hole_loops(topo, Topology(ts) if holes is not None else topo, holes, copier, notes)
    if not groups:
        raise FillError("the shape has no holes: it has no free edges (every edge borders two faces)")
    check_holes(groups, _all_loops(topo) if any(len(g) == 1 for g in groups) else ())
    if levels:
        opts.per_edge.update(_edge_levels(levels, topo, Topology(ts), copier, groups, "edge_continuity"))
    if g0_edges is not None:
        opts.per_edge.update(_edge_levels([(g0_edges, "G0")], topo, Topology(ts), copier, groups, "g0_edges"))
    return work, groups


def _faceless_notes(groups: list[list[Loop]], opts: Options, strict: bool) -> list[str]:
    """The report's notes on hole edges that border no face (filled G0).

    Raises:
        FillError: with ``strict``, such an edge is to be filled G1.
    """
    pre_notes = []
    for hi, li, le in faceless_edges(groups):
        if strict and opts.per_edge.get(le.index, opts.continuity) != "G0":
            raise FillError(f"edge {le.index} of loop {li} of hole {hi} ({where(le.edge)}) borders no face, "
                            "so G1 cannot be imposed along it (it would be filled G0); pass "
                            "continuity='G0' (or the edge in g0_edges), or strict=False to accept G0 there")
        pre_notes.append(f"hole {hi}: edge {le.index} of loop {li} ({where(le.edge)}) borders no face: "
                         "filled G0 (position only)")
    return pre_notes


def _report(fills: list[HoleFill], opts: Options, closed: bool, valid: bool, pre_notes: list[str],
            strict: bool) -> Report:
    """The continuity report of the fills: one :class:`EdgeReport` per hole edge, the
    notes ``pre_notes`` then each fill's own.

    Without ``strict``, a missed tolerance, or an invalid shape from an invalid input, is a
    :class:`~cq_biharmonic.errors.FillWarning` (the result is still returned; an invalid
    result of a valid input never gets here, :func:`_refuse_invalid`).

    Raises:
        FillError: with ``strict``, an edge misses a tolerance or the shape is not valid.
    """
    edges = []
    for hi, h in enumerate(fills):
        for f in h.figures:
            edges.append(EdgeReport(hi, f.loop, f.edge, f.gap, f.angle_deg, f.continuity, _edge_ok(f, opts),
                                    f.curvature, f.permitted, f.gap_allowed, f.angle_allowed, f.limit,
                                    f.gap_over, f.angle_over))
    notes = pre_notes + [f"hole {i}: {n}" for i, h in enumerate(fills) for n in h.notes]
    through = [ThroughReport(hi, t.label, t.gap, t.angle_deg, _through_ok(t, opts)) for hi, h in enumerate(fills)
               for t in h.through]
    report = Report(edges, opts.tolerance, opts.angle_tolerance, closed, valid, notes, through)
    if not strict and not report.ok:
        _warn_missed(report)
    if strict and not report.ok:
        missed = [t for t in through if not t.ok]
        if missed and all(e.ok for e in edges) and valid:
            t = missed[0]
            raise FillError(f"hole {t.hole}: the fill misses {t.label} by {t.gap:.2e}; raise resolution "
                            "or relax tolerance")
        bad = [e for e in edges if not e.ok]
        worst = ", ".join(_where_missed(e) for e in bad[:5])
        raise FillError(("the filled shape is not valid; " if not valid else "") +
                        f"{len(bad)} edge(s) miss the tolerances: {worst}; raise resolution or relax "
                        "tolerance/angle_tolerance")
    return report


def _warn_missed(report: Report) -> None:
    """A FillWarning naming what misses the tolerances (at most five places)."""
    import warnings

    from ..errors import FillWarning
    bad = [_where_missed(e) for e in report.edges if not e.ok]
    bad += [f"hole {t.hole}: {t.label} (gap {t.gap:.2e})" for t in report.through if not t.ok]
    what = (["the filled shape is not valid"] if not report.valid else []) + (
        [f"{len(bad)} place(s) miss the tolerances (gap {report.tolerance:g}, angle {report.angle_tolerance:g} "
         f"deg): {'; '.join(bad[:5])}"] if bad else [])
    curv = any(not e.ok and e.continuity == "G2" and e.curvature > CURVATURE_TOLERANCE for e in report.edges)
    warnings.warn("; ".join(what) + "; the result is returned as it is (strict=True raises instead); raise "
                  "resolution or relax tolerance/angle_tolerance" +
                  ("; a curvature jump beyond 1e-2: fill those edges G1 (edge_continuity)" if curv else ""),
                  FillWarning, stacklevel=4)


def fill_hole(shape, loops=None, **options) -> FillResult:
    """Fill one hole: ``loops`` is a wire, or a list of wires (outer first); None if the
    shape has exactly one open loop.  Same options as :func:`fill_holes`; ``.face`` is the fill."""
    if loops is None:
        return fill_holes(shape, None, **options)
    return fill_holes(shape, [loops], **options)
