"""The differences between the OCP 7.9 and OCP 8 bindings, in one place.

OCP 7.9 (CadQuery 2.8, build123d 0.12) exposes static C++ methods with a
``_s`` suffix (``TopoDS.Face_s``); OCP 8 (build123d 0.13) drops the suffix for
some classes and keeps it for others.  Everything else in the package calls
static methods through :func:`static`, and downcasts through :func:`downcast`.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable

from OCP.TopAbs import (TopAbs_COMPOUND, TopAbs_COMPSOLID, TopAbs_EDGE, TopAbs_FACE,
                        TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE)
from OCP.TopoDS import TopoDS


@lru_cache(maxsize=None)
def static(cls: type, name: str) -> Callable[..., Any]:
    """The static method ``cls.name`` under either binding's spelling."""
    fn = getattr(cls, name + "_s", None) or getattr(cls, name, None)
    if fn is None:
        raise AttributeError(f"{cls.__name__} has neither {name}_s nor {name}")
    return fn


_CASTS = {TopAbs_VERTEX: "Vertex", TopAbs_EDGE: "Edge", TopAbs_WIRE: "Wire",
          TopAbs_FACE: "Face", TopAbs_SHELL: "Shell", TopAbs_SOLID: "Solid",
          TopAbs_COMPSOLID: "CompSolid", TopAbs_COMPOUND: "Compound"}


def downcast(shape):
    """A ``TopoDS_Shape`` as its concrete class (``TopoDS_Face``, ...)."""
    return static(TopoDS, _CASTS[shape.ShapeType()])(shape)


def shapes(shape, kind) -> list:
    """Sub-shapes of type ``kind`` (a TopAbs enum), in explorer order, downcast."""
    from OCP.TopExp import TopExp_Explorer
    out = []
    ex = TopExp_Explorer(shape, kind)
    while ex.More():
        out.append(downcast(ex.Current()))
        ex.Next()
    return out


def unique(shape, kind) -> list:
    """Distinct sub-shapes of type ``kind`` (TopExp.MapShapes order), downcast."""
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape
    m = TopTools_IndexedMapOfShape()
    static(TopExp, "MapShapes")(shape, kind, m)
    return [downcast(m.FindKey(i)) for i in range(1, m.Size() + 1)]


def ancestors(shape, kind, parent_kind):
    """Indexed map from each sub-shape of ``kind`` to its ancestors of ``parent_kind``."""
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape
    m = TopTools_IndexedDataMapOfShapeListOfShape()
    static(TopExp, "MapShapesAndAncestors")(shape, kind, parent_kind, m)
    return m
