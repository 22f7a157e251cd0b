"""Quality triangulation of a planar domain bounded by closed polylines.

The domain is given by its boundary loops: loop 0 is the outer boundary,
counter-clockwise; every other loop bounds a hole and runs clockwise.  The
boundary samples become the boundary vertices of the mesh, unchanged and in
the given order, so values sampled on the loops (positions, cross-boundary
derivatives) attach to vertices one to one.  Points and open polylines inside
the domain (where the patch must pass through given points and curves) become
vertices and segments of the mesh too, right after the boundary vertices.

Two meshers meet that contract (:data:`MESHER` selects one): Shewchuk's Triangle
through the ``triangle`` package (the default where it is installed; its licence
allows research and non-commercial use only), and ``"scipy"``, this package's own
constrained Delaunay refinement on scipy's Qhull (:mod:`cq_biharmonic.core.refine`),
for users who cannot accept Triangle's terms.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import FillError

#: The meshers :func:`triangulate` knows.
MESHERS = ("triangle", "scipy")


def have_triangle() -> bool:
    """Whether the package triangle (Shewchuk's Triangle) can be imported."""
    try:
        return importlib.util.find_spec("triangle") is not None
    except (ImportError, ValueError):
        return False


#: The mesher :func:`triangulate` uses when none is named, and so the one every fill
#: uses: "triangle" where the package triangle is installed, else "scipy".  Set it
#: (``cq_biharmonic.core.mesh.MESHER = "scipy"``) or the environment variable
#: CQ_BIHARMONIC_MESHER (read at import) to choose.
MESHER: str = os.environ.get("CQ_BIHARMONIC_MESHER", "").strip() or (
    "triangle" if have_triangle() else "scipy")

# Triangle is known to terminate for angle bounds up to about 34 degrees.
_MAX_MIN_ANGLE = 34.0
# The largest angle bound the scipy mesher accepts (see core.refine).
_MAX_MIN_ANGLE_SCIPY = 33.0
# Fraction of ``max_area`` that Triangle's quality triangles average; found by
# meshing disks and squares (see ``default_max_area``).
_AREA_FILL = 0.62


@dataclass
class Mesh:
    """A triangle mesh of a planar domain.

    Attributes:
        V: #V by 2 vertex positions.
        F: #F by 3 vertex indices of the triangles, counter-clockwise.
        loops: one index array per boundary loop, the vertex indices of loop k
            in loop order (outer loop first, counter-clockwise; inner loops
            clockwise).
        inner: (#P,) vertex indices of the interior points and polyline points
            given to :func:`triangulate`, in the order given (empty without).
    """

    V: np.ndarray
    F: np.ndarray
    loops: list[np.ndarray]
    inner: np.ndarray = field(default_factory=lambda: np.zeros(0, np.intp))


def signed_area(P: np.ndarray) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise).

    Args:
        P: #P by 2 polygon corners, the first one not repeated at the end.
    """
    x, y = P[:, 0], P[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def interior_point(P: np.ndarray) -> np.ndarray:
    """A point strictly inside a simple closed polygon, concave or not.

    A horizontal line that passes through no corner crosses the polygon an
    even number of times; the midpoint of the widest inside interval is well
    inside.  The line is put halfway between the two distinct corner
    heights that bracket the median height.

    Args:
        P: #P by 2 polygon corners, the first one not repeated.

    Returns:
        (2,) point inside the polygon.
    """
    ys = np.unique(P[:, 1])
    if ys.size < 2:
        raise FillError("a boundary loop has zero height: its points are collinear")
    k = max(1, ys.size // 2)
    y = 0.5 * (ys[k - 1] + ys[k])
    a, b = P, np.roll(P, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    a, b = a[crosses], b[crosses]
    x = np.sort(a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1]))
    left, right = x[0::2], x[1::2]
    w = int(np.argmax(right - left))
    return np.array([0.5 * (left[w] + right[w]), y])


def _check_loops(loops: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Validate the boundary loops and return them as float arrays."""
    if len(loops) == 0:
        raise FillError("no boundary loop given: the domain needs an outer loop")
    P = []
    for k, loop in enumerate(loops):
        Q = np.asarray(loop, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != 2:
            raise FillError(f"boundary loop {k} must be a #B by 2 array, got shape {Q.shape}")
        if Q.shape[0] < 3:
            raise FillError(f"boundary loop {k} has {Q.shape[0]} points; a loop needs at least 3")
        if not np.all(np.isfinite(Q)):
            raise FillError(f"boundary loop {k} has non-finite coordinates")
        P.append(Q)
    allP = np.vstack(P)
    scale = float(np.linalg.norm(allP.max(axis=0) - allP.min(axis=0)))
    for k, Q in enumerate(P):
        gaps = np.linalg.norm(np.roll(Q, -1, axis=0) - Q, axis=1)
        bad = np.flatnonzero(gaps <= 1e-12 * max(scale, 1e-300))
        if bad.size:
            i = int(bad[0])
            raise FillError(
                f"boundary loop {k} repeats a point: points {i} and {(i + 1) % len(Q)} "
                "coincide (do not repeat the first point at the end)"
            )
        A = signed_area(Q)
        if abs(A) <= 1e-12 * scale**2:
            raise FillError(f"boundary loop {k} has zero area: its points are collinear")
        if k == 0 and A < 0:
            raise FillError("boundary loop 0 (outer) must run counter-clockwise; reverse it")
        if k > 0 and A > 0:
            raise FillError(f"boundary loop {k} (inner) must run clockwise; reverse it")
    return P


def _boundary_edges(F: np.ndarray) -> np.ndarray:
    """#E by 2 sorted vertex pairs of the edges used by exactly one triangle (in
    lexicographic order)."""
    E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    key, count = np.unique(_pair_keys(E), return_counts=True)
    return _pairs(key[count == 1])


#: Vertex pairs as one integer, first * _KEY_BASE + second (meshes of fewer than 2^31
#: vertices): np.unique over them is much faster than over rows, in the same order.
_KEY_BASE = 2 ** 31


def _pair_keys(E: np.ndarray) -> np.ndarray:
    """The keys (#E,) of vertex pairs E (#E by 2)."""
    return E[:, 0].astype(np.int64) * _KEY_BASE + E[:, 1]


def _pairs(key: np.ndarray) -> np.ndarray:
    """The vertex pairs (#E by 2) of keys from :func:`_pair_keys`."""
    return np.column_stack(np.divmod(key, _KEY_BASE)).astype(np.intp)


def triangulate(
    loops: Sequence[np.ndarray],
    max_area: float | None = None,
    min_angle: float = 28.0,
    points: np.ndarray | None = None,
    curves: Sequence[np.ndarray] = (),
    mesher: str | None = None,
) -> Mesh:
    """Quality triangulation of the domain bounded by ``loops``.

    The boundary is not refined: vertices 0..B-1 are the input points in the
    given order (loop 0 first, then loop 1, ...), and they are the only
    boundary vertices.  Near sharp boundary corners the mesher may then miss
    the angle bound, and triangles touching a boundary sampled more coarsely
    than ``max_area`` asks may exceed it: sample the loops at about the
    spacing wanted inside.

    Args:
        loops: closed polylines, loop k a #Bk by 2 array, first point not
            repeated.  Loop 0 is the outer boundary (counter-clockwise), the
            others bound holes (clockwise).
        max_area: largest triangle area, or None for no area bound (the mesh
            is then as coarse as the boundary sampling and angle bound allow).
        min_angle: smallest triangle angle in degrees asked of the mesher
            (0 for none, at most 34 for Triangle and 30 for "scipy").
        points: (#p,2) points strictly inside the domain that must be mesh
            vertices (None: none).
        curves: open polylines strictly inside the domain, each (#k,2), whose
            points must be mesh vertices and whose segments mesh edges (Triangle
            may split a segment further; the split points are ordinary vertices).
        mesher: "triangle" (Shewchuk's Triangle) or "scipy" (this package's own
            constrained Delaunay refinement, :mod:`cq_biharmonic.core.refine`);
            None for :data:`MESHER`.

    Returns:
        The mesh; ``mesh.loops[k]`` is the index range of loop k, ``mesh.inner``
        the vertices of ``points`` and then of every curve, in order.

    Raises:
        FillError: a loop is degenerate or wrongly oriented, loops cross or
            touch, an option is out of range, or the mesher fails.
    """
    mesher = _check_mesher(MESHER if mesher is None else mesher)
    P = _check_loops(loops)
    _check_options(max_area, min_angle, _MAX_MIN_ANGLE if mesher == "triangle" else _MAX_MIN_ANGLE_SCIPY)
    pslg, index_loops = _pslg(P)
    loop_segments = pslg["segments"]
    inner = _add_inner(pslg, points, curves)
    if mesher == "triangle":
        V, F = _run_triangle(pslg, _triangle_options(max_area, min_angle))
    else:
        from .refine import refine  # scipy.spatial: imported only when this mesher runs

        V, F = refine(pslg["vertices"], loop_segments, pslg["segments"][len(loop_segments):],
                      max_area, min_angle)
    _check_boundary_kept(V, F, pslg, loop_segments)
    _orient_counter_clockwise(V, F)
    return Mesh(V=V, F=F, loops=index_loops, inner=inner)


def _add_inner(pslg: dict[str, np.ndarray], points: np.ndarray | None,
               curves: Sequence[np.ndarray]) -> np.ndarray:
    """Append interior points and polylines (#k,2 each) to ``pslg`` as vertices (and the
    polylines' segments); return their (#P,) vertex indices."""
    extra = [] if points is None else [np.asarray(points, float).reshape(-1, 2)]
    segs = []
    start = len(pslg["vertices"]) + (len(extra[0]) if extra else 0)
    for k, c in enumerate(curves):
        c = np.asarray(c, float).reshape(-1, 2)
        if len(c) < 2:
            raise FillError(f"interior curve {k} has {len(c)} point(s); a curve needs at least 2")
        idx = start + np.arange(len(c))
        segs.append(np.column_stack([idx[:-1], idx[1:]]))
        extra.append(c)
        start += len(c)
    if not extra:
        return np.zeros(0, np.intp)
    X = np.vstack(extra)
    if not np.all(np.isfinite(X)):
        raise FillError("interior points must have finite coordinates")
    first = len(pslg["vertices"])
    pslg["vertices"] = np.vstack([pslg["vertices"], X])
    if segs:
        pslg["segments"] = np.vstack([pslg["segments"], *segs])
    return np.arange(first, first + len(X))


def _check_mesher(mesher: str) -> str:
    """The mesher's name, checked: known, and for "triangle" the package installed."""
    if mesher not in MESHERS:
        raise FillError(f"unknown mesher {mesher!r}: use one of {', '.join(map(repr, MESHERS))}")
    if mesher == "triangle" and not have_triangle():
        raise FillError("the mesher 'triangle' needs the package triangle (pip install triangle), "
                        "or set cq_biharmonic.core.mesh.MESHER = 'scipy'")
    return mesher


def _check_options(max_area: float | None, min_angle: float, largest_angle: float) -> None:
    """Raise FillError unless ``triangulate``'s options are in range (min_angle at most
    ``largest_angle`` degrees)."""
    if not 0.0 <= min_angle <= largest_angle:
        raise FillError(f"min_angle must be in [0, {largest_angle:g}] degrees, got {min_angle}")
    if max_area is not None and not (np.isfinite(max_area) and max_area > 0):
        raise FillError(f"max_area must be a positive number, got {max_area}")


def _pslg(P: Sequence[np.ndarray]) -> tuple[dict[str, np.ndarray], list[np.ndarray]]:
    """Triangle's planar straight-line graph of the loops, and each loop's vertex indices.

    Args:
        P: checked loops, loop k a #Bk by 2 float array.

    Returns:
        (pslg, index_loops): pslg holds "vertices" (#B by 2, the loops
        stacked), "segments" (#B by 2, each loop closed) and, with more than
        one loop, "holes" (one interior point per inner loop);
        index_loops[k] is the (#Bk,) index range of loop k.
    """
    sizes = [len(Q) for Q in P]
    starts = np.concatenate([[0], np.cumsum(sizes)])
    index_loops = [np.arange(starts[k], starts[k + 1]) for k in range(len(P))]
    segments = np.vstack([np.column_stack([ix, np.roll(ix, -1)]) for ix in index_loops])
    pslg = {"vertices": np.vstack(P), "segments": segments}
    if len(P) > 1:
        pslg["holes"] = np.array([interior_point(Q) for Q in P[1:]])
    return pslg, index_loops


def _triangle_options(max_area: float | None, min_angle: float) -> str:
    """Triangle's switches: keep the boundary as given, plus the quality bounds."""
    opts = "pY"
    if min_angle > 0:
        opts += "q" + np.format_float_positional(min_angle, trim="-")
    if max_area is not None:
        opts += "a" + np.format_float_positional(max_area, trim="-")
    return opts


def _run_triangle(pslg: dict[str, np.ndarray], opts: str) -> tuple[np.ndarray, np.ndarray]:
    """Mesh ``pslg`` with Triangle; return V (#V by 2 float) and F (#F by 3 intp).

    Raises:
        FillError: Triangle fails or produces no triangles.
    """
    import triangle as tr  # optional: only this mesher needs it

    try:
        out = tr.triangulate(pslg, opts)
    except Exception as exc:  # Triangle reports failures as assorted errors
        raise FillError(f"Triangle failed to mesh the domain ({exc})") from exc

    V = np.asarray(out.get("vertices", np.zeros((0, 2))), dtype=float)
    F = np.asarray(out.get("triangles", np.zeros((0, 3))), dtype=np.intp).reshape(-1, 3)
    if F.shape[0] == 0:
        raise FillError("Triangle produced no triangles: check that the loops enclose a region")
    return V, F


def _check_boundary_kept(V: np.ndarray, F: np.ndarray, pslg: dict[str, np.ndarray],
                         loop_segments: np.ndarray) -> None:
    """Raise FillError unless the mesh (V #V by 2, F #F by 3) is bounded by exactly the loops.

    The first vertices must be the input points unchanged, each used by a triangle, and
    the edges used by one triangle only must be the loops' segments (#B by 2).
    """
    B = pslg["vertices"].shape[0]
    if V.shape[0] < B or not np.array_equal(V[:B], pslg["vertices"]):
        raise FillError("the mesher did not keep the boundary points: loops may overlap")
    expected = _pairs(np.unique(_pair_keys(np.sort(loop_segments, axis=1))))
    if not np.array_equal(_boundary_edges(F), expected):
        raise FillError(
            "the mesh boundary differs from the given loops: loops cross or touch each "
            "other, or an inner loop lies outside the outer loop"
        )
    used = np.zeros(len(V), bool)
    used[F.ravel()] = True
    nb = len(loop_segments)
    if not used[nb:B].all():
        raise FillError(f"interior point {int(np.argmin(used[nb:B]))} lies outside the domain")


def _orient_counter_clockwise(V: np.ndarray, F: np.ndarray) -> None:
    """Reorder, in place, the rows of F (#F by 3) whose triangle in V runs clockwise."""
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    F[cw] = F[cw][:, [0, 2, 1]]


def default_max_area(loops: Sequence[np.ndarray], target_vertices: int) -> float:
    """A ``max_area`` for which ``triangulate`` gives about ``target_vertices``.

    A mesh of nearly equilateral triangles has about two triangles per
    vertex, and Triangle's quality triangles average a fixed fraction of the
    area bound, so the bound is that fraction's inverse times half the mean
    area per vertex.  The "scipy" mesher sizes its lattice so that the same
    bound gives about the same count (:data:`cq_biharmonic.core.refine.AREA_FILL`).
    The boundary sampling should be about as fine as the interior for the
    count to be met.

    Args:
        loops: boundary loops as for ``triangulate``.
        target_vertices: wanted number of mesh vertices (> 0).

    Returns:
        The area bound.
    """
    if target_vertices <= 0:
        raise FillError(f"target_vertices must be positive, got {target_vertices}")
    area = sum(signed_area(np.asarray(Q, dtype=float)) for Q in loops)
    if area <= 0:
        raise FillError("the loops enclose no area: check their orientation")
    return area / (2.0 * _AREA_FILL * target_vertices)
