"""cq_biharmonic: fill n-sided holes in B-rep solids with ribbon-based biharmonic patches.

    import cq_biharmonic as cqb
    res = cqb.fill_holes(shell)          # CadQuery, build123d or TopoDS shapes
    res.shape, res.faces, res.report

See README.md and ``../DESIGN`` notes in the docstrings of each pipeline module.
"""
from .errors import FillError
from .api import EdgeReport, FillResult, Report, fill_hole, fill_holes, find_holes
from .adapters import register_cadquery

__version__ = "0.1.0"
__all__ = ["FillError", "FillResult", "Report", "EdgeReport", "find_holes", "fill_holes", "fill_hole"]

register_cadquery()
