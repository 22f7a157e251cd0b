"""Thin adapters: CadQuery, build123d and bare OCP shapes in; the same library out.

Nothing here knows about holes: it only unwraps the caller's objects into
``TopoDS_Shape`` and wraps results back in the caller's library.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import FillError


def _module_of(obj: Any) -> str:
    return type(obj).__module__.split(".")[0]


def unwrap(obj: Any, what: str = "shape") -> tuple[Any, Callable[[Any], Any]]:
    """(TopoDS_Shape, wrap) for a CadQuery/build123d shape or Workplane, or a TopoDS_Shape.

    ``wrap(topods)`` turns a result back into the caller's library.

    Raises:
        FillError: for anything else (None, numbers, strings, ...).
    """
    lib = _module_of(obj)
    if lib == "cadquery":
        import cadquery as cq
        if isinstance(obj, cq.Workplane):
            vals = [v for v in obj.vals() if isinstance(v, cq.Shape)]
            if not vals:
                raise FillError(f"the Workplane holds no shape to fill ({what})")
            obj = vals[0] if len(vals) == 1 else cq.Compound.makeCompound(vals)
        return obj.wrapped, cq.Shape.cast
    if lib == "build123d":
        import build123d as bd
        if hasattr(obj, "wrapped") and obj.wrapped is not None:
            return obj.wrapped, bd.Shape.cast
        raise FillError(f"the build123d object has no shape ({what})")
    if lib == "OCP" and hasattr(obj, "ShapeType"):
        if obj.IsNull():
            raise FillError(f"the {what} is a null TopoDS_Shape")
        from ..occt.compat import downcast
        return obj, downcast
    raise FillError(f"expected a CadQuery or build123d shape, or an OCP TopoDS_Shape, as the {what}; "
                    f"got {type(obj).__name__}: {obj!r:.60}")


def register_cadquery() -> None:
    """Add ``Workplane.fillHoles`` to CadQuery (the way CadQuery plugins do: a method on the class)."""
    try:
        import cadquery as cq
    except ImportError:
        return

    def fillHoles(self, holes=None, **options):
        """Fill the open holes of the shape on the stack with biharmonic patches.

        Takes the same arguments as :func:`cq_biharmonic.fill_holes` and puts
        the filled solid (or shell) on a new Workplane."""
        from .api import fill_holes
        res = fill_holes(self, holes, **options)
        return self.newObject([res.shape])

    cq.Workplane.fillHoles = fillHoles
