"""cq_biharmonic: fill n-sided holes in B-rep solids with ribbon-based biharmonic patches.

    import cq_biharmonic as cqb
    res = cqb.fill_holes(shell)          # CadQuery, build123d or TopoDS shapes
    res.shape, res.faces, res.report

Patches from ribbons given directly (B-spline ribbon files of the curved-domain GBS
library), their blending functions and GBS patches beside them::

    patch = cqb.BiharmonicPatch("DoubleVB.gbs")
    face, report = patch.to_face()

The package's layers (see README.md, "The pipeline"):

* :mod:`cq_biharmonic.core` -- the numeric core (numpy, scipy, Triangle; never OCP):
  domain, mesh, operators, local parameterisations, the biharmonic solve, the fit, and
  the patch that runs them from a boundary description;
* :mod:`cq_biharmonic.occt` -- the OCCT layer: loops of a shape, ribbons from the faces
  around a hole, the trimmed face and the solid;
* :mod:`cq_biharmonic.patches` -- the paper's ribbon files, ribbon-based biharmonic
  patches and GBS patches;
* :mod:`cq_biharmonic.app` -- the product: the public API, the command line, files,
  pictures, samples and the CadQuery/build123d adapters.

Importing the package loads none of them: each public name is imported on first use,
so ``import cq_biharmonic.core`` loads no OCP.  ``Workplane.fillHoles`` is added to
CadQuery when CadQuery is imported (at once if it already is).
"""
from __future__ import annotations

import importlib
import sys
from typing import Any

from .errors import FillError, FillWarning, ReadWarning

__version__ = "0.1.0"
__all__ = ["FillError", "FillWarning", "ReadWarning", "FillResult", "Report", "EdgeReport", "HoleProgress",
           "find_holes", "fill_holes", "fill_hole", "cap", "fill", "make_surface_patch", "Ribbon", "BiharmonicPatch",
           "SideContinuity", "ribbons_from_file", "GBSPatch", "read_ribbons", "RibbonFile", "RibbonNet"]

# public name -> the module that holds it, imported on first use
_LAZY = {"FillResult": "app.api", "Report": "app.api", "EdgeReport": "app.api", "HoleProgress": "app.api",
         "find_holes": "app.api", "fill_holes": "app.api", "fill_hole": "app.api",
         "cap": "app.dropin", "fill": "app.dropin", "make_surface_patch": "app.dropin",
         "Ribbon": "patches.patch", "BiharmonicPatch": "patches.patch",
         "SideContinuity": "patches.patch", "ribbons_from_file": "patches.patch",
         "GBSPatch": "patches.gbs", "read_ribbons": "patches.ribbonfiles",
         "RibbonFile": "patches.ribbonfiles", "RibbonNet": "patches.ribbonfiles"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def _install_cadquery_hook() -> None:
    """Register ``Workplane.fillHoles`` now if CadQuery is loaded, else when it is."""
    if "cadquery" in sys.modules:
        from .app.adapters import register_cadquery
        register_cadquery()
        return
    from .app.hook import install
    install()


_install_cadquery_hook()
