"""Input checks that run before any hole is filled, so that bad input fails fast and clearly.

Every check raises :class:`~cq_biharmonic.errors.FillError` with a message that
names the edge, loop or hole at fault (index and a point on it) and says what
to do.  They only read the shape.

* :func:`check_topology`: no edge on three or more faces (non-manifold), and
  faces that share an edge use it in opposite directions (consistently oriented).
* :func:`check_holes`: no edge or loop given twice, no zero-length edge, and
  the loops of each hole nested as given (outer loop first, inner loops inside
  it, running the other way); a lone loop that is the island of another loop
  is named with that loop.
* :func:`faceless_edges`: hole edges that border no face (only G0 is possible
  along them).

Nesting is judged in the plane perpendicular to the mean normal of the faces
around the loops, and only where that plane sees every loop from one side
(the neighbours' normals within :data:`NESTING_MAX_ANGLE_DEG` of the mean):
a band around a tube has no such plane, and which of its loops is "outer" is
then the caller's choice.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED

from ..core.domain import inside
from ..core.mesh import signed_area
from ..errors import FillError
from .compat import static

#: Nesting is only judged when every neighbour's normal is within this angle of the mean normal.
NESTING_MAX_ANGLE_DEG = 80.0

#: Points per edge used to judge nesting.
_SAMPLES = 12


def _fmt(p) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})"


def edge_point(edge) -> tuple:
    """A point in the middle of an edge (to name it in a message)."""
    from .compat import downcast
    c = BRepAdaptor_Curve(downcast(edge))
    p = c.Value(0.5 * (c.FirstParameter() + c.LastParameter()))
    return p.X(), p.Y(), p.Z()


def where(edge) -> str:
    return "through " + _fmt(edge_point(edge))


# --------------------------------------------------------------------------- topology

def check_topology(topo) -> None:
    """Refuse non-manifold edges and inconsistently oriented neighbouring faces.

    ``topo`` is a :class:`cq_biharmonic.occt.loops.Topology`.

    Raises:
        FillError: an edge borders three or more faces, or two faces use an edge
            in the same direction (one of them is reversed against the other).
    """
    for i, uses in topo.orient.items():
        faces = []
        for f, o in uses:
            if o not in (TopAbs_FORWARD, TopAbs_REVERSED):
                continue        # INTERNAL / EXTERNAL edges do not bound the face
            if not any(f.IsSame(g) for g, _ in faces):
                faces.append((f, o))
        e = topo.emap.FindKey(i)
        if len(faces) > 2:
            raise FillError(f"edge {i} ({where(e)}) borders {len(faces)} faces: the shape is non-manifold "
                            "there, and no closed solid can be made of it; remove the extra faces (or fill "
                            "each shell separately)")
        if len(faces) == 2:
            same = [o for f, o in uses if f.IsSame(faces[0][0])]
            other = [o for f, o in uses if f.IsSame(faces[1][0])]
            # a seam of one face is used both ways by that face: nothing to compare
            if len(same) == 1 and len(other) == 1 and same[0] == other[0]:
                raise FillError(f"the two faces along edge {i} ({where(e)}) are oriented inconsistently "
                                "(both use the edge in the same direction): one face is reversed; fix the "
                                "shell's orientation first (e.g. OCP ShapeFix_Shell, or rebuild the shell "
                                "with BRepBuilderAPI_Sewing)")


# --------------------------------------------------------------------------- loops of the holes

def _vertex_tol(edge) -> float:
    from OCP.TopAbs import TopAbs_VERTEX

    from .compat import shapes
    tol = static(BRep_Tool, "Tolerance")
    return max([tol(v) for v in shapes(edge, TopAbs_VERTEX)] + [tol(edge)])


def check_holes(groups: Sequence[Sequence], others: Sequence = ()) -> None:
    """Check the loops of every hole (``groups[h]`` a list of :class:`~cq_biharmonic.occt.loops.Loop`).

    ``others``: every free loop of the shape, to name the outer loop of an island
    given as a hole of its own.

    Raises:
        FillError: an edge or loop given twice, a zero-length edge, loops of one
            hole not nested as given (outer first, inner loops inside it).
    """
    _check_repeats(groups)
    _check_lengths(groups)
    samples = _loop_sampler()
    for h, g in enumerate(groups):
        _check_nesting(h, g, samples)
    # a lone loop that is the island inside another loop of the shape
    singles = [(h, g[0]) for h, g in enumerate(groups) if len(g) == 1]
    if singles and others:
        _check_islands(singles, others, samples)


def _check_repeats(groups: Sequence[Sequence]) -> None:
    """Refuse an edge given twice (in one loop, or in two loops or holes), except a loose
    edge (no face) shared by two holes, which bounds both fills."""
    seen: dict[int, tuple[int, int]] = {}
    shared: set[int] = set()
    for h, g in enumerate(groups):
        for k, lp in enumerate(g):
            for le in lp.edges:
                if le.index in seen:
                    h0, k0 = seen[le.index]
                    if le.face is None and h0 != h and le.index not in shared:
                        shared.add(le.index)     # a loose edge between two fills
                        continue
                    what = (f"twice in loop {k} of hole {h}" if (h0, k0) == (h, k) else
                            f"in loop {k0} of hole {h0} and loop {k} of hole {h}")
                    raise FillError(f"edge {le.index} ({where(le.edge)}) is given {what}; every hole edge "
                                    "belongs to one loop of one hole (a loop given twice fills the same "
                                    "hole twice)")
                seen[le.index] = (h, k)


def _check_lengths(groups: Sequence[Sequence]) -> None:
    """Refuse a hole edge whose length is not above its (and its vertices') tolerance."""
    for h, g in enumerate(groups):
        for k, lp in enumerate(g):
            for le in lp.edges:
                L = le.length()
                vt = _vertex_tol(le.edge)
                if not math.isfinite(L) or L <= max(vt, 1e-9):
                    raise FillError(f"edge {le.index} of loop {k} of hole {h} ({where(le.edge)}) has length "
                                    f"{L:.3g}, not above its tolerance {vt:.3g}: a zero-length edge; remove "
                                    "it from the shape first (OCP ShapeFix_Wire.FixSmall, or "
                                    "ShapeUpgrade_RemoveInternalWires / rebuilding the face)")


def _loop_sampler() -> Callable[[object], tuple[np.ndarray, np.ndarray]]:
    """:func:`_sample_loop`, remembering each loop's samples (by the loop's identity)."""
    sampled = {}

    def samples(lp):
        key = id(lp)
        if key not in sampled:
            sampled[key] = _sample_loop(lp)
        return sampled[key]
    return samples


def _check_islands(singles: Sequence[tuple[int, object]], others: Sequence,
                   samples: Callable[[object], tuple[np.ndarray, np.ndarray]]) -> None:
    """Refuse a lone loop (``singles``: (hole, loop) pairs) that runs the way an inner loop
    does and lies inside another free loop of the shape (one of ``others``): the two
    bound one multiply connected hole."""
    for h, lp in singles:
        X, N = samples(lp)
        for other in others:
            if other.edges[0].index == lp.edges[0].index or \
                    any(o.index == lp.edges[0].index for o in other.edges):
                continue
            Y, M = samples(other)
            n = _mean_normal([X, Y], [N, M])
            if n is None:
                continue
            P, Q = _project([X, Y], n)
            a, b = signed_area(P), signed_area(Q)
            if a < 0 < b and inside(Q, P).all():
                raise FillError(
                    f"hole {h} is an island's loop: it runs the way an inner loop does and lies inside "
                    f"the loop through {_fmt(Y[0])} (length {other.length():.4g}); the two bound one "
                    "multiply connected hole: give them together, outer loop first "
                    "(fill_holes(shape, [[outer_wire, inner_wire]]); on the command line --hole N,M)")


def _sample_loop(lp):
    """(points (#m,3), adjacent unit normals (#m,3), NaN without a face) along the loop in
    fill-traversal order, the normals oriented as the faces are."""
    X, N = [], []
    for le in lp.edges:
        c = BRepAdaptor_Curve(le.edge)
        t0, t1 = c.FirstParameter(), c.LastParameter()
        ts = t0 + (t1 - t0) * (np.arange(_SAMPLES) + 0.5) / _SAMPLES
        if le.reversed:
            ts = ts[::-1]
        c2 = s = None
        if le.face is not None:
            try:
                c2 = BRepAdaptor_Curve2d(le.edge, le.face)
                s = BRepAdaptor_Surface(le.face)
            except Exception:
                c2 = None
        for t in ts.tolist():
            p = c.Value(t)
            X.append((p.X(), p.Y(), p.Z()))
            nrm = (math.nan,) * 3
            if c2 is not None:
                try:
                    uv = c2.Value(t)
                    pr = BRepLProp_SLProps(s, uv.X(), uv.Y(), 1, 1e-9)
                    if pr.IsNormalDefined():
                        v = pr.Normal()
                        sg = -1.0 if le.face.Orientation() == TopAbs_REVERSED else 1.0
                        nrm = (sg * v.X(), sg * v.Y(), sg * v.Z())
                except Exception:
                    pass
            N.append(nrm)
    return np.array(X), np.array(N)


def _mean_normal(Xs, Ns) -> np.ndarray | None:
    """The mean normal of the loops' neighbours, or None when no plane sees them all from one side."""
    allN = np.vstack(Ns)
    good = np.isfinite(allN).all(axis=1)
    if good.sum() < 3:
        return None
    n = allN[good].sum(axis=0)
    if np.linalg.norm(n) < 1e-9 * good.sum():
        return None
    n /= np.linalg.norm(n)
    if float(np.degrees(np.arccos(np.clip((allN[good] @ n).min(), -1, 1)))) > NESTING_MAX_ANGLE_DEG:
        return None
    return n


def _project(Xs, n):
    a = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return [np.column_stack((X @ e1, X @ e2)) for X in Xs]


def _check_nesting(h: int, loops, samples) -> None:
    if len(loops) < 2:
        return
    XN = [samples(lp) for lp in loops]
    n = _mean_normal([x for x, _ in XN], [m for _, m in XN])
    if n is None:
        return
    P = _project([x for x, _ in XN], n)
    A = [signed_area(p) for p in P]
    if A[0] < 0:
        outer = [k for k in range(1, len(A)) if A[k] > 0]
        hint = (f"loop {outer[0]} runs the way an outer loop does: give it first" if outer else
                "is the hole given with its outer loop?")
        raise FillError(f"loop 0 of hole {h} (through {_fmt(XN[0][0][0])}) runs the way an inner loop does, "
                        f"but a hole's loops must come outer loop first; {hint} "
                        "(fill_holes(shape, [[outer_wire, inner_wire, ...]]))")
    for k in range(1, len(A)):
        if A[k] > 0:
            raise FillError(f"loops 0 and {k} of hole {h} (through {_fmt(XN[0][0][0])} and "
                            f"{_fmt(XN[k][0][0])}) both run the way outer loops do: they bound two separate "
                            "holes, not one; give them as two holes ([[wire_a], [wire_b]]), or give only "
                            "inner loops after the outer one")
        ins = inside(P[0], P[k])
        if not ins.all():
            raise FillError(f"inner loop {k} of hole {h} (through {_fmt(XN[k][0][int(np.argmin(ins))])}) "
                            "does not lie inside the hole's outer loop 0; give the loops that bound one "
                            "hole, outer loop first")
    for j in range(1, len(A)):
        for k in range(1, len(A)):
            if j != k and inside(P[j], P[k]).any():
                raise FillError(f"inner loops {j} and {k} of hole {h} overlap (loop {k} reaches inside loop "
                                f"{j}); an inner loop must lie in the hole, outside the other inner loops")


def faceless_edges(groups) -> list[tuple[int, int, Any]]:
    """(hole, loop, LoopEdge) of every hole edge that borders no face."""
    return [(h, k, le) for h, g in enumerate(groups) for k, lp in enumerate(g)
            for le in lp.edges if le.face is None and le.normals is None]
