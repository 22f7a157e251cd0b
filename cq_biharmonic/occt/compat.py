"""The differences between the OCP 7.9 and OCP 8 bindings, in one place.

OCP 8 also moved the NCollection instances (TColgp/TColStd arrays, TopTools maps
and lists) to ``OCP.collections``; the constructors below pick whichever exists.

OCP 7.9 (CadQuery 2.8, build123d 0.12) exposes static C++ methods with a
``_s`` suffix (``TopoDS.Face_s``); OCP 8 (build123d 0.13) drops the suffix for
some classes and keeps it for others.  Everything else in the package calls
static methods through :func:`static`, and downcasts through :func:`downcast`.
"""
from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

from OCP.TopAbs import (
    TopAbs_COMPOUND,
    TopAbs_COMPSOLID,
    TopAbs_EDGE,
    TopAbs_FACE,
    TopAbs_SHELL,
    TopAbs_SOLID,
    TopAbs_VERTEX,
    TopAbs_WIRE,
)
from OCP.TopoDS import TopoDS


@cache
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
    m = indexed_shape_map()
    static(TopExp, "MapShapes")(shape, kind, m)
    return [downcast(m.FindKey(i)) for i in range(1, m.Size() + 1)]


def ancestors(shape, kind, parent_kind):
    """Indexed map from each sub-shape of ``kind`` to its ancestors of ``parent_kind``."""
    from OCP.TopExp import TopExp
    m = shape_ancestor_map()
    static(TopExp, "MapShapesAndAncestors")(shape, kind, parent_kind, m)
    return m


@cache
def _array_class(old_module: str, old_name: str, new_name: str):
    """OCP 7.9 names NCollection arrays per module (``TColgp_Array1OfPnt2d``); OCP 8 has
    them in ``OCP.collections`` by element type (``Array1_gp_Pnt2d``)."""
    import importlib
    try:
        return getattr(importlib.import_module(f"OCP.{old_module}"), old_name)
    except (ImportError, AttributeError):
        return getattr(importlib.import_module("OCP.collections"), new_name)


def array1_real(lower: int, upper: int):
    """TColStd_Array1OfReal(lower, upper)."""
    return _array_class("TColStd", "TColStd_Array1OfReal", "Array1_double")(lower, upper)


def array1_int(lower: int, upper: int):
    """TColStd_Array1OfInteger(lower, upper)."""
    return _array_class("TColStd", "TColStd_Array1OfInteger", "Array1_int")(lower, upper)


def array1_pnt2d(lower: int, upper: int):
    """TColgp_Array1OfPnt2d(lower, upper)."""
    return _array_class("TColgp", "TColgp_Array1OfPnt2d", "Array1_gp_Pnt2d")(lower, upper)


def array2_pnt(row_lower: int, row_upper: int, col_lower: int, col_upper: int):
    """TColgp_Array2OfPnt(row_lower, row_upper, col_lower, col_upper)."""
    return _array_class("TColgp", "TColgp_Array2OfPnt", "Array2_gp_Pnt")(row_lower, row_upper,
                                                                         col_lower, col_upper)


def indexed_shape_map():
    """An empty TopTools_IndexedMapOfShape."""
    return _array_class("TopTools", "TopTools_IndexedMapOfShape",
                        "IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher")()


def shape_list():
    """An empty TopTools_ListOfShape."""
    return _array_class("TopTools", "TopTools_ListOfShape", "List_TopoDS_Shape")()


def shape_ancestor_map():
    """An empty TopTools_IndexedDataMapOfShapeListOfShape."""
    return _array_class("TopTools", "TopTools_IndexedDataMapOfShapeListOfShape",
                        "IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher")()
