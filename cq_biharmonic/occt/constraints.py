"""Points and curves a fill must pass through, from what callers pass.

A constraint is a point (three numbers, a ``gp_Pnt``, a vector-like object with
x, y, z or X, Y, Z, or a ``TopoDS_Vertex``), a point with the fill's normal there
(a pair ``(point, normal)`` of two such triples), or a curve (a ``TopoDS_Edge`` or
a ``TopoDS_Wire``, whose edges are taken head to tail).  CadQuery and build123d
objects are unwrapped to ``TopoDS`` shapes by the product layer before they get
here.  Each becomes a :class:`cq_biharmonic.occt.hole.Through`, labelled for
messages by its position in the caller's list.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import FillError
from .compat import downcast, static
from .hole import Through


def _triple(obj: Any) -> np.ndarray | None:
    """(3,) coordinates of a point-like object, or None when it is not one."""
    for names in (("X", "Y", "Z"), ("x", "y", "z")):
        if all(hasattr(obj, n) for n in names):
            vals = [getattr(obj, n) for n in names]
            vals = [v() if callable(v) else v for v in vals]
            return np.array(vals, float)
    if isinstance(obj, (list, tuple, np.ndarray)) and len(obj) == 3 and all(
            isinstance(v, (int, float, np.integer, np.floating)) for v in obj):
        return np.array(obj, float)
    return None


def _edges_of(shape: Any) -> list | None:
    """The edges of a TopoDS_Edge or TopoDS_Wire, head to tail; None for other objects."""
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX, TopAbs_WIRE
    if not hasattr(shape, "ShapeType") or shape.IsNull():
        return None
    kind = shape.ShapeType()
    if kind == TopAbs_EDGE:
        return [downcast(shape)]
    if kind == TopAbs_WIRE:
        out, ex = [], BRepTools_WireExplorer(downcast(shape))
        while ex.More():
            out.append(ex.Current())
            ex.Next()
        return out
    if kind == TopAbs_VERTEX:
        return []
    return None


def _vertex_point(shape: Any) -> np.ndarray:
    from OCP.BRep import BRep_Tool
    p = static(BRep_Tool, "Pnt")(downcast(shape))
    return np.array([p.X(), p.Y(), p.Z()])


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def _one(k: int, item: Any) -> Through:
    """One caller's item as a Through (see the module docstring)."""
    p = _triple(item)
    if p is not None:
        return _point(k, p, None)
    if isinstance(item, (list, tuple)) and len(item) == 2:
        p, n = _triple(item[0]), _triple(item[1])
        if p is not None and n is not None:
            if not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
                raise FillError(f"through point {k} at {_fmt(p)}: its normal {_fmt(n)} is not a direction")
            return _point(k, p, n / np.linalg.norm(n))
    edges = _edges_of(item)
    if edges == []:
        return _point(k, _vertex_point(item), None)
    if edges:
        return Through(edges=edges, label=f"through curve {k} (from {_fmt(_curve_start(edges[0]))})")
    raise FillError(f"through item {k}: expected a point (x, y, z), a (point, normal) pair, a vertex, an edge or "
                    f"a wire; got {type(item).__name__}: {item!r:.60}")


def _point(k: int, p: np.ndarray, n: np.ndarray | None) -> Through:
    if not np.all(np.isfinite(p)):
        raise FillError(f"through point {k} has non-finite coordinates {_fmt(p)}")
    return Through(point=p, normal=n, label=f"through point {k} at {_fmt(p)}")


def _curve_start(edge: Any) -> np.ndarray:
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    c = BRepAdaptor_Curve(edge)
    q = c.Value(c.FirstParameter())
    return np.array([q.X(), q.Y(), q.Z()])


def through_items(items: Sequence[Any]) -> list[Through]:
    """The caller's points and curves as :class:`~cq_biharmonic.occt.hole.Through`.

    Raises:
        FillError: an item that is none of the kinds above, a non-finite point, a zero normal,
            a curve of zero length.
    """
    if items is None:
        return []
    if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
        raise FillError(f"through must be a list of points and curves, got {type(items).__name__}")
    out = [_one(k, it) for k, it in enumerate(items)]
    for t in out:
        if t.edges is not None:
            from OCP.BRepAdaptor import BRepAdaptor_Curve
            from OCP.GCPnts import GCPnts_AbscissaPoint
            length = sum(static(GCPnts_AbscissaPoint, "Length")(BRepAdaptor_Curve(e)) for e in t.edges)
            if not math.isfinite(length) or length <= 0:
                raise FillError(f"{t.label} has zero length")
    return out
