"""What a hole's data permit: the input measured before it is filled (issue 13, item 4).

Imported parts (STEP above all) carry edges that lie off their own faces and loops
whose edges do not quite meet or whose faces meet at an angle where the hole's loop
turns.  No surface can do better there than the data themselves, so the fill is held
to the bars *relative to the data*: gap <= max(``tolerance``, what the data permit),
angle <= max(``angle_tolerance``, what the data permit), measured point by point.

What is measured, from the edges' own samples (:class:`~cq_biharmonic.occt.ribbons.EdgeRibbon`):

* per edge its **offset**: the largest distance between the edge's 3D curve C(t) and
  its face's surface at the edge's pcurve, S(p(t)) (by projection where the edge has
  no pcurve on the face).  The fill interpolates C; the face's tangent planes belong
  to S, so where the two differ by d the data are only known to within d.  Along the
  edge the gap allowance is max(tolerance, d); without a face, 0.
* per edge its **tilt**, point by point: the angle between the edge's tangent and its
  face's tangent plane (asin |C'(t)/|C'(t)| . n|).  An edge that leaves its face's
  tangent plane (it lies off the face by an offset that changes along it) cannot lie in
  the tangent plane of a fill that contains it and has the face's normal: a
  tangent-continuous fill through the edge turns from the face by at least the tilt.
  The angle allowance along the edge is the tilt at the nearest sample plus the angle
  tolerance (noted where the tilt exceeds the angle tolerance).
* per **corner** (the junction of consecutive edges of a loop): the **gap** between the
  first edge's end and the next one's start (vertex tolerances cover up to 1e-2 in
  imported models; the fill's one corner point cannot lie on both ends), and, where
  both edges are to be tangent (G1 or G2) to faces, the **angle** between the two
  faces' normals there.  Where the loop turns at such a corner, both edges' tangents
  lie in a tangent-continuous fill's tangent plane, so its normal there is forced
  (:func:`_corner_normal`), and on each side the fill must turn from that face by the
  angle between the two; where the loop runs on, it may lie between the faces.  The
  normal is forced also where the faces' normals agree but an edge leaves its face's
  tangent plane at the corner (the plane of the two tangents is then off both faces).

Within ``CORNER_REACH`` times the shorter of the corner's two edges (on those two
edges only) the allowance is the corner's gap and its side's angle plus the angle
tolerance; beyond, the edge's own.  :meth:`Permits.allowance` gives it at any points
of an edge, and :func:`~cq_biharmonic.occt.face.measure_edges` judges the final face by
it.  The data the hole is filled to are mended there (:meth:`Permits.points`,
:meth:`Permits.normals`): both ends moved to their middle, the faces' normals turned
to the forced one, fully at the corner and not at all at the reach, so the solve and
the fit see data a surface can meet.  Corners within the tolerances are left alone.
An edge's offset does not stop the fill from following the edge's curve (which it
interpolates), so nothing is mended for it.  The report names what the data permit
and why (the notes of :func:`cq_biharmonic.occt.hole.fill_hole_loops`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.gp import gp_Pnt

from .loops import Loop
from .ribbons import EdgeRibbon, _face_params, _pcurve

#: The reach of a corner's allowance, as a fraction of the shorter of its two edges
#: (the same share as the fill's G1-only zone about corners whose curvatures disagree).
CORNER_REACH = 0.2
#: Corner gaps and offsets up to this (model units: OCCT's confusion distance,
#: Precision::Confusion, within which OCCT itself takes two points as one) and angles
#: below this (degrees) are exact geometry, not data: they add nothing to the allowance,
#: and a tolerance asked below them is taken as asked.
GAP_FLOOR, ANGLE_FLOOR_DEG = 1e-7, 1e-9


@dataclass
class Corner:
    """Where two consecutive edges of a loop meet.

    Attributes:
        point: (3,) the middle of the two edges' ends (model units).
        gap: the distance between the first edge's end and the second's start.
        angle_deg: the angle between the two faces' normals there (degrees; 0 where
            either edge is G0 or has no face).
        edges: the shape indices of the edge before and the edge after.
        reach: the radius about ``point`` within which the allowance is the corner's
            (``CORNER_REACH`` times the shorter edge).
        normal: (3,) the one normal a tangent-continuous fill can have at the corner
            where the loop turns there (see :func:`_corner_normal`); None where it and
            both faces' normals agree (within the angle tolerance), a side is G0, or the
            loop runs on.
        sides: the angles (degrees) between ``normal`` and the face before, and the
            face after: how far the fill must turn from each at the corner itself (where
            the loop runs on, the faces' angle on both sides: the fill lies between).
        faces: the two faces' unit normals (3,) at the corner (before, after).
        ends: the two edges' end points (3,) there (before, after).
    """
    point: np.ndarray
    gap: float
    angle_deg: float
    edges: tuple[int, int]
    reach: float
    normal: np.ndarray | None = None
    sides: tuple[float, float] = (0.0, 0.0)
    faces: tuple[np.ndarray, np.ndarray] | None = None
    ends: tuple[np.ndarray, np.ndarray] | None = None

    def side_deg(self, index: int) -> float:
        """The corner's angle on edge ``index``'s side (0 for an edge not at it)."""
        return self.sides[0] if index == self.edges[0] else self.sides[1] if index == self.edges[1] else 0.0


@dataclass
class Permits:
    """What the data of one hole permit (see the module docstring).

    Attributes:
        offsets: per edge shape index its offset from its face (model units).
        tilts: per edge shape index whose tangent leaves its face's tangent plane by
            more than ANGLE_FLOOR_DEG somewhere, its samples (m, 3) and the tilt there
            (m,) in degrees.
        corners: every corner of every loop.
        tolerance: corner gaps up to this are left to the fit (it meets both ends
            within it); beyond, the ends are mended (:meth:`points`).
    """
    offsets: dict[int, float] = field(default_factory=dict)
    corners: list[Corner] = field(default_factory=list)
    tolerance: float = 0.0
    tilts: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def tilt(self, index: int) -> float:
        """The largest tilt (degrees) of edge ``index`` off its face's tangent plane."""
        t = self.tilts.get(index)
        return 0.0 if t is None else float(t[1].max())

    def allowance(self, index: int, X: np.ndarray, tolerance: float,
                  angle_tolerance: float) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The gap and angle allowed at points X (m, 3) of edge ``index``.

        Returns:
            (gap (m,), angle in degrees (m,), why (m,)): max(tolerance, the edge's
            offset, the gap of a corner whose reach holds the point), the same for the
            angle, and per point what set the gap or angle beyond the tolerances
            ("" where nothing did).
        """
        X = np.asarray(X, float).reshape(-1, 3)
        m = len(X)
        gap = np.full(m, float(tolerance))
        ang = np.full(m, float(angle_tolerance))
        why = [""] * m
        off = self.offsets.get(index, 0.0)
        if off > tolerance:
            gap[:] = off
            why = [f"edge {index} lies {off:.2g} off its face"] * m
        if index in self.tilts:
            from scipy.spatial import cKDTree
            S, tilt = self.tilts[index]
            near = cKDTree(S).query(X)[1] if m else np.zeros(0, int)
            t = tilt[near] + angle_tolerance
            up = t > ang
            ang[up] = t[up]
            text = f"edge {index} leaves its face's tangent plane by {tilt.max():.2g} deg"
            for i in np.flatnonzero(up):
                why[i] = why[i] or text
        for c in self.corners:
            if index not in c.edges:
                continue
            near = np.linalg.norm(X - c.point, axis=1) <= c.reach
            side = c.side_deg(index) + angle_tolerance if c.faces is not None else 0.0
            g = near & (c.gap > gap)
            a = near & (side > ang)
            gap[g] = c.gap
            ang[a] = side
            if g.any() or a.any():
                x = c.point
                text = (f"the corner of edges {c.edges[0]} and {c.edges[1]} at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}): "
                        f"ends {c.gap:.2g} apart, faces at {c.angle_deg:.3g} deg"
                        + (f", a tangent-continuous fill's normal {max(c.sides):.3g} deg from theirs"
                           if c.normal is not None and max(c.sides) > c.angle_deg + angle_tolerance else ""))
                for i in np.flatnonzero(g | a):
                    why[i] = text
        return gap, ang, why

    def normals(self, index: int, X: np.ndarray, N: np.ndarray) -> np.ndarray:
        """The normals (m, 3) the fill is fitted to at points X (m, 3) of edge ``index``,
        whose face's normals are N (m, 3): within a corner's reach, where the faces meet
        at an angle, N turned by the rotation that takes the face's normal at the corner
        to the corner's normal, fully at the corner and not at all at the reach (its
        angle scaled by one minus a smoothstep in the distance), so the fit's rows agree
        with what a tangent-continuous surface can do there; N elsewhere."""
        N = np.array(N, float, copy=True)
        X = np.asarray(X, float).reshape(-1, 3)
        for c in self.corners:
            if index not in c.edges or c.normal is None or c.faces is None:
                continue
            own = c.point if c.ends is None else c.ends[0] if index == c.edges[0] else c.ends[1]
            x = np.linalg.norm(X - own, axis=1) / c.reach
            near = x < 1.0
            f = c.faces[0] if index == c.edges[0] else c.faces[1]
            k = np.cross(f, c.normal)
            sk = float(np.linalg.norm(k))
            if not near.any() or sk < 1e-15:
                continue
            k /= sk
            phi = math.atan2(sk, float(np.dot(f, c.normal))) * (1.0 - x[near] ** 2 * (3.0 - 2.0 * x[near]))
            V = N[near]
            cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
            # Rodrigues: V cos + (k x V) sin + k (k . V)(1 - cos)
            N[near] = V * cos + np.cross(k, V) * sin + k * (V @ k)[:, None] * (1.0 - cos)
        return N

    def points(self, index: int, X: np.ndarray) -> np.ndarray:
        """The points (m, 3) the fill is fitted to at points X (m, 3) of edge ``index``:
        within a corner's reach, where its edges' ends are apart, X moved towards the
        middle of the two ends: the whole way at the edge's own end there and not at all
        at the reach (one minus a smoothstep in the distance from that end); X elsewhere."""
        X = np.asarray(X, float).reshape(-1, 3)
        out = X.copy()
        for c in self.corners:
            if index not in c.edges or c.gap <= self.tolerance or c.ends is None:
                continue
            own = c.ends[0] if index == c.edges[0] else c.ends[1]
            x = np.linalg.norm(X - own, axis=1) / c.reach
            near = x < 1.0
            out[near] += (1.0 - x[near] ** 2 * (3.0 - 2.0 * x[near]))[:, None] * (c.point - own)
        return out

    def moved(self, index: int, X: np.ndarray) -> np.ndarray:
        """(m,) bool: which of the points X (m, 3) of edge ``index`` :meth:`points` moves
        (within the reach of a corner whose edges' ends are apart)."""
        X = np.asarray(X, float).reshape(-1, 3)
        out = np.zeros(len(X), bool)
        for c in self.corners:
            if index not in c.edges or c.gap <= self.tolerance or c.ends is None:
                continue
            own = c.ends[0] if index == c.edges[0] else c.ends[1]
            out |= np.linalg.norm(X - own, axis=1) < c.reach
        return out

    def mends(self) -> bool:
        """Whether any corner's data are mended (its ends apart, or its normal forced)."""
        return any(c.gap > self.tolerance or c.normal is not None for c in self.corners)

    def limited(self, tolerance: float, angle_tolerance: float) -> bool:
        """Whether the data permit less than the tolerances anywhere."""
        return (any(o > tolerance for o in self.offsets.values())
                or any(self.tilt(i) > angle_tolerance for i in self.tilts)
                or any(c.gap > tolerance or c.angle_deg > angle_tolerance for c in self.corners))


def _offset(le, r: EdgeRibbon) -> float:
    """The largest distance between the edge's samples r.X and its face's surface at
    the edge's pcurve (by projection without one)."""
    if le.face is None:
        return 0.0
    UV, _ = _face_params(le, _pcurve(le), r.t, r.X)
    surf = BRepAdaptor_Surface(le.face)
    q = gp_Pnt()
    worst = 0.0
    for k, (u, v) in enumerate(UV.tolist()):
        surf.D0(u, v, q)
        x = r.X[k]
        worst = max(worst, math.dist(q.Coord(), (float(x[0]), float(x[1]), float(x[2]))))
    return worst


def _tilt_deg(r: EdgeRibbon) -> np.ndarray:
    """(m,) the angle (degrees) between the edge's tangent r.D and its face's tangent
    plane (normal r.N) at each sample; 0 where the face has no normal there."""
    D = np.asarray(r.D, float)
    N = np.asarray(r.N, float)
    ok = np.isfinite(N).all(1) & (np.linalg.norm(D, axis=1) > 0)
    out = np.zeros(len(D))
    if ok.any():
        c = np.abs((D[ok] * N[ok]).sum(1)) / (np.linalg.norm(D[ok], axis=1) * np.linalg.norm(N[ok], axis=1))
        out[ok] = np.degrees(np.arcsin(np.clip(c, 0.0, 1.0)))
    return out


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        return 0.0
    c = float(np.dot(a, b) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def measure(loops: list[Loop], ribs: list[list[EdgeRibbon]], tangent, tolerance: float = 0.0,
            angle_tolerance: float = 0.0, offsets: dict[int, float] | None = None) -> Permits:
    """Measure what the data of one hole permit.

    Args:
        loops: the hole's loops (outer first).
        ribs: per loop, per edge, its samples in traversal order (ends included).
        tangent: ``tangent(le)`` says whether the fill must be tangent along an edge
            (only then do the faces' normals at its corners count).
        tolerance, angle_tolerance: what the fill is asked; a corner's gap or angle
            within them is recorded but not mended (the fit meets both sides within
            them), so a hole whose data agree is filled as it always was.
        offsets: the edges' largest distances from their faces at these samples, by shape
            index, where already measured (by an earlier call on the same samples; this
            one adds the rest), or None.

    Returns:
        The hole's :class:`Permits`.
    """
    out = Permits(tolerance=tolerance)
    for lp, rl in zip(loops, ribs):
        lengths = [le.length() for le in lp.edges]
        for le, r in zip(lp.edges, rl):
            if offsets is None:
                d = _offset(le, r)
            elif le.index in offsets:
                d = offsets[le.index]
            else:
                d = offsets[le.index] = _offset(le, r)
            out.offsets[le.index] = d if d > GAP_FLOOR else 0.0
            if tangent(le):
                tilt = _tilt_deg(r)
                if tilt.max() > ANGLE_FLOOR_DEG:
                    out.tilts[le.index] = (np.asarray(r.X, float).copy(), tilt)
        n = len(lp.edges)
        if n < 2:
            continue
        for k in range(n):
            a, b = lp.edges[k - 1], lp.edges[k]
            ra, rb = rl[k - 1], rl[k]
            gap = float(np.linalg.norm(ra.X[-1] - rb.X[0]))
            ang = _angle_deg(ra.N[-1], rb.N[0]) if tangent(a) and tangent(b) else 0.0
            c = Corner(0.5 * (ra.X[-1] + rb.X[0]), gap if gap > GAP_FLOOR else 0.0,
                       ang if ang > ANGLE_FLOOR_DEG else 0.0, (a.index, b.index),
                       CORNER_REACH * min(lengths[k - 1], lengths[k]), ends=(ra.X[-1].copy(), rb.X[0].copy()))
            # where the loop turns the fill's normal is forced (both tangents lie in its
            # tangent plane): off both faces' where they meet at an angle, and where they
            # agree but an edge leaves its face's tangent plane there (its tilt)
            both = (tangent(a) and tangent(b) and bool(np.isfinite(ra.N[-1]).all())
                    and bool(np.isfinite(rb.N[0]).all()))     # not where a face's normal degenerates
            nc = _corner_normal(ra.D[-1], rb.D[0], ra.N[-1], rb.N[0]) if both else None
            sides = (0.0, 0.0) if nc is None else (_angle_deg(nc, ra.N[-1]), _angle_deg(nc, rb.N[0]))
            if c.angle_deg > angle_tolerance or max(sides) > angle_tolerance:
                if nc is None:      # the loop runs on: the fill may lie between the faces
                    c.sides = (c.angle_deg, c.angle_deg)
                else:
                    c.normal = nc
                    c.sides = sides
                c.faces = (ra.N[-1] / np.linalg.norm(ra.N[-1]), rb.N[0] / np.linalg.norm(rb.N[0]))
            out.corners.append(c)
    return out


#: A corner whose edges turn by more than this (degrees) fixes the fill's normal there
#: (both edges' tangents lie in its tangent plane); a smoother one leaves it free about
#: the common tangent.
TURN_DEG = 5.0


def _corner_normal(ta: np.ndarray, tb: np.ndarray, na: np.ndarray, nb: np.ndarray) -> np.ndarray | None:
    """The normal (3,) a tangent-continuous fill has at a corner where the loop arrives
    along ta and leaves along tb (3,) between faces of normals na, nb (3,, unit), or None
    where the loop runs on smoothly.

    Where the loop turns, both tangents lie in the fill's tangent plane, so its normal is
    ta x tb (the sign of na + nb): the faces' normals need not be, and each is that far
    from it.  Where the loop runs on, the fill may turn about the tangent anywhere between
    the two faces' normals, and the fit finds where."""
    ta = ta / np.linalg.norm(ta)
    tb = tb / np.linalg.norm(tb)
    c = np.cross(ta, tb)
    if np.linalg.norm(c) <= math.sin(math.radians(TURN_DEG)):
        return None
    c = c / np.linalg.norm(c)
    return c if float(np.dot(c, na + nb)) >= 0.0 else -c
