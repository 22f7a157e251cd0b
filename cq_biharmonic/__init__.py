"""cq_biharmonic: fill n-sided holes in B-rep solids with ribbon-based biharmonic patches.

    import cq_biharmonic as cqb
    res = cqb.fill_holes(shell)          # CadQuery, build123d or TopoDS shapes
    res.shape, res.faces, res.report

Patches from ribbons given directly (B-spline ribbon files of the curved-domain GBS
library), their blending functions and GBS patches beside them::

    net = cqb.read_ribbons("DoubleVB.gbs")
    patch = cqb.BiharmonicPatch(...)       # see cq_biharmonic.patch

See README.md and the docstrings of each pipeline module.
"""
from .errors import FillError
from .api import EdgeReport, FillResult, Report, fill_hole, fill_holes, find_holes
from .adapters import register_cadquery

__version__ = "0.1.0"
__all__ = ["FillError", "FillResult", "Report", "EdgeReport", "find_holes", "fill_holes", "fill_hole",
           "Ribbon", "BiharmonicPatch", "SideContinuity", "ribbons_from_file", "GBSPatch",
           "read_ribbons", "RibbonFile", "RibbonNet"]

# patches from ribbons given directly (the paper's own system), imported on first use
_LAZY = {"Ribbon": "patch", "BiharmonicPatch": "patch", "SideContinuity": "patch",
         "ribbons_from_file": "patch", "GBSPatch": "gbs", "read_ribbons": "ribbonfiles",
         "RibbonFile": "ribbonfiles", "RibbonNet": "ribbonfiles"}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

register_cadquery()
