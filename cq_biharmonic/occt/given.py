"""Loops from edges and faces given directly: the front end of the drop-in calls.

CadQuery's ``cap``/``fill`` and build123d's ``Face.make_surface_patch`` name the
hole's edges themselves, each with the face the fill must be tangent to (or none),
instead of a shell with a hole.  This module chains those edges into loops of
:class:`~cq_biharmonic.occt.loops.LoopEdge` on the caller's own edges (no copy: the
fill's face is bounded by them and gains its pcurves on them), with each edge's
traversal direction taken from its face (opposite to its orientation there, as for
a hole in a shell).  Edges without a face are filled G0; loops made only of such
edges are oriented so that the outer loop turns counter-clockwise and inner loops
clockwise about the outer loop's best-fit plane.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD

from ..errors import FillError
from .compat import downcast, shapes
from .loops import Loop, LoopEdge, _corners, chain
from .validate import where


class _Given:
    """The caller's edges, numbered from 1, as :func:`~cq_biharmonic.occt.loops.chain` reads them."""

    def __init__(self, edges: list[LoopEdge]) -> None:
        self.edges = {le.index: le for le in edges}

    def loop_edge(self, i: int) -> LoopEdge:
        return self.edges[i]


def _loop_edge(k: int, edge: Any, face: Any | None, normals=None) -> LoopEdge:
    """The k-th (from 1) given edge with its face: traversed against its orientation in
    the face; the face's own (oriented) use of the edge must exist.  Without a face,
    ``normals`` (a function of points (#m,3) giving normals (#m,3)) may give the fill's
    tangent planes along the edge."""
    e = downcast(edge).Oriented(TopAbs_FORWARD)
    if face is None:
        return LoopEdge(downcast(e), None, False, k, normals)
    face = downcast(face)
    for fe in shapes(face, TopAbs_EDGE):
        if fe.IsSame(e):
            return LoopEdge(downcast(e), face, fe.Orientation() == TopAbs_FORWARD, k)
    raise FillError(f"edge {k - 1} ({where(e)}) is not an edge of the face given with it; pass the face's own "
                    "edge (e.g. from face.Edges()), so that the fill can follow the face across it")


def _samples(lp: Loop, n: int = 24) -> np.ndarray:
    """(#,3) points along a loop in traversal order."""
    out = []
    for le in lp.edges:
        c = BRepAdaptor_Curve(le.edge)
        t = np.linspace(c.FirstParameter(), c.LastParameter(), n, endpoint=False)
        if le.reversed:
            t = c.FirstParameter() + c.LastParameter() - t
        out += [(p.X(), p.Y(), p.Z()) for p in map(c.Value, t.tolist())]
    return np.array(out)


def _reverse(lp: Loop) -> Loop:
    """The loop traversed the other way (only for loops without faces)."""
    edges = [LoopEdge(le.edge, le.face, not le.reversed, le.index, le.normals) for le in reversed(lp.edges)]
    return Loop(edges, _corners(edges))


def _orient_bare(loops: list[Loop]) -> list[Loop]:
    """Loops without faces oriented about the outer loop's best-fit plane: outer
    counter-clockwise, inner clockwise (as the mesh wants them); where normals are
    given along some edges, about the side of the plane they point to."""
    X0 = _samples(loops[0])
    c = X0.mean(axis=0)
    axes = np.linalg.svd(X0 - c)[2]
    e1, n = axes[0], axes[2]
    given = [le.normals(_samples(Loop([le], []))) for lp in loops for le in lp.edges if le.normals is not None]
    if given and float(np.vstack(given).sum(axis=0) @ n) < 0:
        n = -n
    e2 = np.cross(n, e1)
    out = []
    for k, lp in enumerate(loops):
        P = (_samples(lp) - c) @ np.column_stack((e1, e2))
        area = 0.5 * float(np.dot(P[:, 0], np.roll(P[:, 1], -1)) - np.dot(np.roll(P[:, 0], -1), P[:, 1]))
        out.append(_reverse(lp) if (area < 0) == (k == 0) else lp)
    return out


def given_loops(wires: Sequence[Sequence[tuple]]) -> list[Loop]:
    """The loops of one hole from the caller's (edge, face or None[, normals]) tuples, in groups
    (e.g. one group per wire given, outer first): each group's edges are chained into
    closed loops, a group's loops longest first.

    Raises:
        FillError: an edge that is not an edge of its face, or edges that do not close
            into loops (the gap named).
    """
    loops, k = [], 1
    for pairs in wires:
        les = [_loop_edge(k + j, *pair) for j, pair in enumerate(pairs)]
        k += len(les)
        got = chain(_Given(les), [le.index for le in les], what="edges")
        loops += sorted(got, key=lambda lp: -lp.length())
    if all(le.face is None for lp in loops for le in lp.edges):   # nothing fixes the direction
        loops = _orient_bare(loops)
    return loops
