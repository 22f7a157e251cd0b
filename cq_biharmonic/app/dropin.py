"""The calls CadQuery and build123d users make today, on this package's fill.

==========================================================  ==========================================
OCCT's filler, as called today                              this package, the same call
==========================================================  ==========================================
``cadquery.occ_impl.shapes.cap(s, ctx, constraints)``       ``cq_biharmonic.cap(s, ctx, constraints)``
``cadquery.occ_impl.shapes.fill(s, constraints)``           ``cq_biharmonic.fill(s, constraints)``
``build123d.Face.make_surface_patch(edge_face_constraints,  ``cq_biharmonic.make_surface_patch(...)``
edge_constraints, point_constraints)``                      (same keywords)
==========================================================  ==========================================

Each returns the new face alone, in the caller's library (CadQuery in, CadQuery out;
build123d in, build123d out; ``TopoDS`` in, ``TopoDS_Face`` out), bounded by the
caller's own edges (they gain the face's pcurves, and their tolerances may be raised
to cover the fill's gap), so the face sews to the caller's faces as it is.  The fill
is the ribbon-based biharmonic patch: tangent (G1) to the given faces, only meeting
the edges that have none (G0, where the cross-boundary derivative is the normal
derivative of the harmonic extension of the boundary: the natural one, no tangent
plane imposed).  Points and curves in ``constraints`` are passed through (as
``through=`` of :func:`~cq_biharmonic.fill_holes`).  Every option of
:func:`~cq_biharmonic.fill_holes` (tolerance, resolution, ...) may be given as a
keyword.  A tolerance missed is a :class:`~cq_biharmonic.errors.FillWarning`
(a :class:`~cq_biharmonic.FillError` with ``strict=True``).
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from ..errors import FillError
from .adapters import unwrap

_LEVELS = {"C0": "G0", "G0": "G0", "C1": "G1", "G1": "G1", "C2": "G2", "G2": "G2"}


def _edges(ts: Any) -> list:
    from OCP.TopAbs import TopAbs_EDGE

    from ..occt.compat import unique
    return unique(ts, TopAbs_EDGE)


def _level(k: int, c: Any) -> str:
    """A build123d ``ContinuityLevel`` (or "C0"/"C1"/"C2"/"G0"/"G1"/"G2") as this package's continuity."""
    name = getattr(c, "name", c)
    level = _LEVELS.get(str(name).upper()) if isinstance(name, str) else None
    if level is None:
        raise FillError(f"edge_face_constraints[{k}]: continuity {c!r} must be a ContinuityLevel "
                        "(C0, C1, C2) or 'G0'/'G1'/'G2'")
    return level


def _patch(groups: list[list[tuple[Any, Any]]], wrap, constraints: Iterable[Any], per_edge: dict[int, str],
           options: dict[str, Any]) -> Any:
    """Fill one hole from (TopoDS edge, face or None) pairs in groups, and wrap its face."""
    from ..occt.constraints import through_items
    from ..occt.given import given_loops
    from ..occt.validate import check_holes
    from .api import _options, _plain, _refuse_folds, _report, _unfolded
    strict = bool(options.get("strict", False))
    opts = _options(options.pop("continuity", "G1"), options.pop("tension", 1.0), options.pop("tolerance", 1e-6),
                    options.pop("angle_tolerance", 0.01), options.pop("resolution", 1500),
                    options.pop("domain", "auto"), options.pop("strict", False), options.pop("cross", "auto"),
                    options.pop("reference", "quadric"))
    if options:
        raise FillError(f"unknown option(s) {', '.join(sorted(options))}; see cq_biharmonic.fill_holes")
    through = through_items([_plain(c) for c in (constraints or ())])
    loops = given_loops(groups)
    check_holes([loops])
    opts.per_edge = {le.index: per_edge.get(le.index, opts.continuity if le.face is not None or
                                            le.normals is not None else "G0")
                     for lp in loops for le in lp.edges}
    hf = _unfolded(0, loops, opts, through)           # refilled, or refused, where the fit folds inside
    _refuse_folds(0, loops, hf)
    _refuse_invalid(hf)
    _report([hf], opts, True, True, [], strict)     # warns (or with strict raises) on a missed tolerance
    return wrap(hf.face)


def _refuse_invalid(hf) -> None:
    """Raise FillError when OCCT's BRepCheck finds the new face invalid (as build123d's
    make_surface_patch raises on an invalid face): a face alone has no solid to check."""
    from ..occt.face import valid_shape
    if not valid_shape(hf.face):
        raise FillError("the fill's face is not valid (OCCT's BRepCheck); try a higher resolution or "
                        "domain='develop'")


def cap(s: Any, ctx: Any, constraints: Sequence[Any] = (), **options: Any) -> Any:
    """Fill the hole bounded by the edges of ``s``, tangent (G1) to their faces in ``ctx``.

    The same call as CadQuery's ``cap(s, ctx, constraints)`` (``cadquery.occ_impl.shapes``),
    which runs OCCT's plate filler.

    Args:
        s: the hole's edges: an edge, a wire, or a shape or Workplane holding them
            (several loops: an annular hole, its longest loop the outer one).
        ctx: the shape whose faces border the hole: each edge of ``s`` must border
            exactly one face of it.
        constraints: points ((x, y, z), Vectors, vertices) and curves (edges, wires) the
            fill must pass through; ``(point, normal)`` pairs also fix the normal there.
        **options: options of :func:`cq_biharmonic.fill_holes` (continuity, tolerance,
            angle_tolerance, resolution, tension, domain, cross, reference, strict).

    Returns:
        The new face (``cq.Face`` for CadQuery input), bounded by the edges of ``s``.

    Raises:
        FillError: an edge with no face or two faces in ``ctx``, edges that do not close,
            a constraint outside the hole, or (strict) a missed tolerance.
    """
    from ..occt.loops import Topology
    from ..occt.validate import where
    ts, wrap = unwrap(s, "edges to cap")
    tctx, _ = unwrap(ctx, "context shape")
    topo = Topology(tctx)
    pairs = []
    for k, e in enumerate(_edges(ts)):
        i = topo.index(e)
        uses = topo.orient.get(i, []) if i else []
        if len(uses) != 1:
            raise FillError(f"edge {k} of s ({where(e)}) borders {len(uses)} faces of ctx; cap needs each edge to "
                            "border exactly one (the face the fill is tangent to): pass the hole's free edges")
        pairs.append((e, uses[0][0]))
    if not pairs:
        raise FillError("cap: s holds no edges")
    return _patch([pairs], wrap, constraints, {}, options)


def fill(s: Any, constraints: Sequence[Any] = (), normals: Any = None, **options: Any) -> Any:
    """Fill a closed wire (or edges, or several wires) that borders no face.

    The same call as CadQuery's ``fill(s, constraints)`` (``cadquery.occ_impl.shapes``).
    Without ``normals`` the fill meets the edges (G0); across them it is the biharmonic
    surface with natural cross-boundary derivatives (those of the harmonic extension
    of the boundary).  With ``normals`` it is also tangent to the planes they give
    (G1), its cross-boundary direction the normal crossed with the edge's tangent.

    Args:
        s: a closed wire, a shape or Workplane holding the edges of one closed loop, or
            a list of wires, outer loop first, for a face with holes.
        constraints: points and curves the fill passes through, as for :func:`cap`.
        normals: the fill's normals along the edges: a function of a point (x, y, z)
            giving the normal there (for every edge), or a dict {edge: function or list
            of normals} (a list gives normals at equal steps of the edge's parameter,
            first to last, interpolated between); edges left out are G0.  The normals
            also say which side of the wire the fill faces.
        **options: options of :func:`cq_biharmonic.fill_holes`.

    Returns:
        The new face, in the caller's library, bounded by the caller's edges.
    """
    items = list(s) if isinstance(s, (list, tuple)) else [s]
    groups, wrap = [], None
    for k, item in enumerate(items):
        ts, w = unwrap(item, f"wire {k}")
        wrap = wrap or w
        groups.append([(e, None, _normals_for(e, normals)) for e in _edges(ts)])
        if not groups[-1]:
            raise FillError(f"fill: wire {k} holds no edges")
    if not groups:
        raise FillError("fill: no wire given")
    return _patch(groups, wrap, constraints, {}, options)


def _normals_for(edge: Any, spec: Any):
    """The normals function of one edge from ``fill``'s ``normals`` (see there), or None."""
    if spec is None:
        return None
    if isinstance(spec, dict):
        for key, val in spec.items():
            ke, _ = unwrap(key, "edge of normals")
            if ke.IsSame(edge):
                return _as_normals(edge, val)
        return None
    return _as_normals(edge, spec)


def _as_normals(edge: Any, val: Any):
    """A function of points (#m,3) on ``edge`` giving unit normals (#m,3), from a function
    of one point or a list of normals at equal parameter steps along the edge."""
    import numpy as np
    if callable(val):
        def f(X):
            N = np.array([np.asarray(val(tuple(map(float, p))), float).reshape(3) for p in X])
            if not np.all(np.isfinite(N)) or np.any(np.linalg.norm(N, axis=1) < 1e-12):
                raise FillError("normals: the function gave a zero or non-finite normal along an edge")
            return N
        return f
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    L = np.asarray(val, float)
    if L.ndim != 2 or L.shape[1] != 3 or len(L) < 2 or not np.all(np.isfinite(L)):
        raise FillError(f"normals: a list of normals must be (#k >= 2, 3) finite values, got shape {L.shape}")
    c = BRepAdaptor_Curve(edge)
    t = np.linspace(c.FirstParameter(), c.LastParameter(), 401)
    dense = np.array([(p.X(), p.Y(), p.Z()) for p in map(c.Value, t.tolist())])
    def g(X):
        # each point's position along the edge: its foot on the dense polyline, as a
        # fraction of the parameter range
        j = np.argmin(np.linalg.norm(X[:, None, :] - dense[None], axis=2), axis=1)
        a = np.clip(j - 1, 0, 399)
        seg = dense[a + 1] - dense[a]
        u = np.clip(((X - dense[a]) * seg).sum(1) / np.maximum((seg * seg).sum(1), 1e-300), 0.0, 1.0)
        b = np.clip(j, 0, 399)
        seg2 = dense[b + 1] - dense[b]
        u2 = np.clip(((X - dense[b]) * seg2).sum(1) / np.maximum((seg2 * seg2).sum(1), 1e-300), 0.0, 1.0)
        d1 = np.linalg.norm(dense[a] + u[:, None] * seg - X, axis=1)
        d2 = np.linalg.norm(dense[b] + u2[:, None] * seg2 - X, axis=1)
        pos = np.where(d1 <= d2, a + u, b + u2)
        s = pos / 400.0 * (len(L) - 1)
        i = np.minimum(s.astype(int), len(L) - 2)
        w = (s - i)[:, None]
        return (1 - w) * L[i] + w * L[i + 1]
    return g


def make_surface_patch(edge_face_constraints: Iterable[tuple[Any, Any, Any]] | None = None,
                       edge_constraints: Iterable[Any] | None = None,
                       point_constraints: Iterable[Any] | None = None, **options: Any) -> Any:
    """A face bounded by the given edges, tangent to their faces where asked.

    The same call as build123d's ``Face.make_surface_patch(edge_face_constraints,
    edge_constraints, point_constraints)``.

    Args:
        edge_face_constraints: (edge, face, ContinuityLevel) triples: the fill meets the
            edge (C0), is also tangent to the face across it (C1), or also meets its
            curvature (C2, the package's G2).
        edge_constraints: edges without a face (filled C0).
        point_constraints: points the fill passes through.
        **options: options of :func:`cq_biharmonic.fill_holes`.

    Returns:
        The new face (a build123d ``Face`` for build123d input).
    """
    pairs, per_edge, wrap = [], {}, None
    for k, triple in enumerate(edge_face_constraints or ()):
        try:
            edge, face, level = triple
        except (TypeError, ValueError):
            raise FillError(f"edge_face_constraints[{k}] must be an (edge, face, ContinuityLevel) triple") from None
        te, w = unwrap(edge, f"edge of edge_face_constraints[{k}]")
        tf, _ = unwrap(face, f"face of edge_face_constraints[{k}]")
        wrap = wrap or w
        per_edge[len(pairs) + 1] = _level(k, level)
        pairs.append((te, tf))
    for k, edge in enumerate(edge_constraints or ()):
        te, w = unwrap(edge, f"edge_constraints[{k}]")
        wrap = wrap or w
        pairs.append((te, None))
    if not pairs:
        raise FillError("make_surface_patch: no edges given (edge_face_constraints or edge_constraints)")
    return _patch([pairs], wrap, list(point_constraints or ()), per_edge, options)
