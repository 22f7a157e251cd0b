"""Ribbon files: readers for the ribbon networks of the curved-domain GBS library.

The formats (all whitespace-separated ASCII) are those of the example inputs of
``VaitkusM/libcdgbs``; see ``tests/data/README.md`` for the files shipped with
the tests.  A *ribbon* is a tensor-product control net R(s, h): row 0 is the
boundary curve, from the side's start corner to its end corner, row 1 the next
row inward, and so on; ``layers`` is the number of rows.

=========  ==============================================================
``.gbs``   4 header numbers, n, a central point; per side
           ``s-degree h-degree layers``, a knot line, then the rows
``.mgbs``  number of loops; per loop the number of ribbons; per ribbon
           ``h-degree s-degree layers 0``, a knot line, the rows
``.mlp``   number of loops; per loop the number of sides; per side m, then
           m lines ``a b  x0 y0 z0  x1 y1 z1`` (a, b ignored): a Bezier ribbon
           of degree m - 1 in s with 2 layers
``.cgb``   header as ``.gbs``; per side ``degree layers`` and the rows of a
           Bezier ribbon
``.gbp``   ``n d``, a central point and the control net of a Generalized
           Bezier patch of degree d (its ribbons are rebuilt from the net)
=========  ==============================================================

Whatever follows the last ribbon (weights, flags, resolutions) is kept as
``RibbonFile.trailer`` and not interpreted.  Nothing here assumes how the loops
are oriented: the inner loops of ``threeloops.mlp`` run the same way as the
outer one, and :class:`cq_biharmonic.patches.patch.BiharmonicPatch` sorts that out.

Every malformed file raises :class:`cq_biharmonic.FillError` naming the file
and the line at fault.  Pure numpy.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import FillError

__all__ = ["RibbonNet", "RibbonFile", "read_ribbons", "read_gbs", "read_mgbs", "read_mlp",
           "read_cgb", "read_gbp", "bezier_knots", "box_corner_ribbons"]


def bezier_knots(degree: int) -> np.ndarray:
    """The knot vector of a Bezier curve of ``degree`` on [0, 1] as a B-spline."""
    return np.concatenate((np.zeros(degree + 1), np.ones(degree + 1)))


@dataclass
class RibbonNet:
    """One ribbon's control net as read from a file.

    Attributes:
        points: (layers, m, 3) control points; row 0 is the boundary curve, row 1 the
            next row inward.
        knots: (m + s_degree + 1,) full knot vector in s (clamped; a Bezier ribbon has
            ``bezier_knots(m - 1)``).
        s_degree: degree along the side.
        h_degree: degree of the Bernstein basis in h that the rows belong to: the
            cross derivative at the boundary is h_degree * (row 1 - row 0).
    """
    points: np.ndarray
    knots: np.ndarray
    s_degree: int
    h_degree: int

    @property
    def layers(self) -> int:
        return int(self.points.shape[0])

    def boundary(self, s: np.ndarray) -> np.ndarray:
        """Points R(s, 0) at parameters s in the knot range, (#s, 3)."""
        from ..core.fit import basis
        return basis(np.asarray(s, float), self.knots, self.s_degree) @ self.points[0]


@dataclass
class RibbonFile:
    """The contents of a ribbon file.

    Attributes:
        path: the file read.
        format: its extension without the dot ("gbs", "mgbs", ...).
        loops: per loop its ribbons, in file order (outer loop first).
        center: the central control point (3,), or None if the format has none.
        header: the format's header numbers by name.
        trailer: the numbers after the last ribbon, uninterpreted (one list per line).
    """
    path: str
    format: str
    loops: list[list[RibbonNet]]
    center: np.ndarray | None = None
    header: dict = field(default_factory=dict)
    trailer: list[list[str]] = field(default_factory=list)


class _Tokens:
    """Whitespace-separated tokens of a file with their line numbers."""

    def __init__(self, path: str):
        self.path = str(path)
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
        except OSError as e:
            raise FillError(f"cannot read ribbon file {path}: {e.strerror or e}") from e
        self.lines = text.splitlines()
        self.items: list[tuple[str, int]] = [(tok, k + 1) for k, line in enumerate(self.lines)
                                             for tok in line.split()]
        self.pos = 0

    def _where(self) -> str:
        if self.pos < len(self.items):
            return f"line {self.items[self.pos][1]}"
        return f"line {len(self.lines) + 1} (end of file)"

    def fail(self, what: str, line: int | None = None):
        where = f"line {line}" if line is not None else self._where()
        raise FillError(f"{self.path}, {where}: {what}")

    def _next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            self.fail(f"the file ends where {what} should be (truncated?)")
        tok = self.items[self.pos]
        self.pos += 1
        return tok

    def int(self, what: str, lo: int = 0, hi: int | None = None) -> int:
        tok, line = self._next(what)
        try:
            v = int(tok)
        except ValueError:
            try:
                f = float(tok)
            except ValueError:
                f = None
            if f is None or f != int(f):
                self.fail(f"expected {what} (an integer), found {tok!r}", line)
            v = int(f)
        if v < lo or (hi is not None and v > hi):
            rng = f">= {lo}" if hi is None else f"in {lo}..{hi}"
            self.fail(f"{what} must be {rng}, found {v}", line)
        return v

    def float(self, what: str) -> float:
        tok, line = self._next(what)
        try:
            v = float(tok)
        except ValueError:
            self.fail(f"expected {what} (a number), found {tok!r}", line)
        if not np.isfinite(v):
            self.fail(f"{what} is not finite ({tok!r})", line)
        return v

    def point(self, what: str) -> np.ndarray:
        return np.array([self.float(f"{what}, coordinate {c}") for c in "xyz"])

    def line_of_next(self) -> int:
        return self.items[self.pos][1] if self.pos < len(self.items) else len(self.lines) + 1

    def rest_of_line(self, line: int) -> list[tuple[str, int]]:
        """The tokens still unread on ``line``."""
        out = []
        while self.pos < len(self.items) and self.items[self.pos][1] == line:
            out.append(self.items[self.pos])
            self.pos += 1
        return out

    def trailer(self) -> list[list[str]]:
        out: dict[int, list[str]] = {}
        for tok, line in self.items[self.pos:]:
            out.setdefault(line, []).append(tok)
        self.pos = len(self.items)
        return [out[k] for k in sorted(out)]


def _knot_line(tk: _Tokens, what: str, s_degree: int) -> np.ndarray:
    """A whole knot vector written on one line."""
    line = tk.line_of_next()
    toks = tk.rest_of_line(line)
    if not toks:
        tk.fail(f"the file ends where the knot vector of {what} should be (truncated?)")
    vals = []
    for tok, ln in toks:
        try:
            vals.append(float(tok))
        except ValueError:
            tk.fail(f"knot vector of {what}: {tok!r} is not a number", ln)
    t = np.array(vals)
    if not np.isfinite(t).all():
        tk.fail(f"knot vector of {what} has non-finite values", line)
    if np.any(np.diff(t) < 0):
        tk.fail(f"knot vector of {what} decreases", line)
    if len(t) < 2 * (s_degree + 1):
        tk.fail(f"knot vector of {what} has {len(t)} knots; degree {s_degree} needs at least "
                f"{2 * (s_degree + 1)}", line)
    if t[-1] <= t[0]:
        tk.fail(f"knot vector of {what} spans no interval", line)
    return t


def _rows(tk: _Tokens, what: str, layers: int, m: int) -> np.ndarray:
    P = np.empty((layers, m, 3))
    for r in range(layers):
        for i in range(m):
            P[r, i] = tk.point(f"{what}, row {r}, control point {i}")
    return P


def _check_loop(tk: _Tokens, ribs: list[RibbonNet], loop: int, line: int) -> None:
    if len(ribs) < 2:
        tk.fail(f"loop {loop} has {len(ribs)} ribbon(s); a loop needs at least 2", line)


def _one_loop_header(tk: _Tokens):
    """The header of the one-loop formats (.gbs, .cgb): four numbers, the number of
    sides and the central control point.  Returns (header, its line, sides, centre)."""
    names = ("weight_type", "domain_type", "dilation", "tolerance")
    header = {k: tk.float(f"header number {j + 1} ({k})") for j, k in enumerate(names)}
    line = tk.line_of_next()
    n = tk.int("the number of sides", 2)
    return header, line, n, tk.point("the central control point")


def read_gbs(path: str) -> RibbonFile:
    """A ``.gbs`` file: one loop of B-spline ribbons (see the module docstring)."""
    tk = _Tokens(path)
    header, line, n, center = _one_loop_header(tk)
    ribs = []
    for i in range(n):
        what = f"side {i}"
        sd = tk.int(f"the s-degree of {what}", 1, 30)
        hd = tk.int(f"the h-degree of {what}", 1, 30)
        layers = tk.int(f"the number of layers of {what}", 2, 30)
        knots = _knot_line(tk, what, sd)
        m = len(knots) - sd - 1
        ribs.append(RibbonNet(_rows(tk, what, layers, m), knots, sd, hd))
    _check_loop(tk, ribs, 0, line)
    return RibbonFile(str(path), "gbs", [ribs], center, header, tk.trailer())


def read_mgbs(path: str) -> RibbonFile:
    """A ``.mgbs`` file: several loops of B-spline ribbons (degrees written h first)."""
    tk = _Tokens(path)
    nl = tk.int("the number of loops", 1)
    loops = []
    for k in range(nl):
        line = tk.line_of_next()
        n = tk.int(f"the number of ribbons of loop {k}", 1)
        ribs = []
        for i in range(n):
            what = f"loop {k}, ribbon {i}"
            hd = tk.int(f"the h-degree of {what}", 1, 30)
            sd = tk.int(f"the s-degree of {what}", 1, 30)
            layers = tk.int(f"the number of layers of {what}", 2, 30)
            tk.int(f"the fourth number of the header of {what} (0)", 0)
            knots = _knot_line(tk, what, sd)
            m = len(knots) - sd - 1
            ribs.append(RibbonNet(_rows(tk, what, layers, m), knots, sd, hd))
        _check_loop(tk, ribs, k, line)
        loops.append(ribs)
    return RibbonFile(str(path), "mgbs", loops, None, {}, tk.trailer())


def read_mlp(path: str) -> RibbonFile:
    """A ``.mlp`` file: loops of Bezier ribbons with 2 layers, one control point pair a line.

    The h-degree is 3 (the cubic Hermite-like blend the library uses for 2 layers)."""
    tk = _Tokens(path)
    nl = tk.int("the number of loops", 1)
    loops = []
    for k in range(nl):
        line = tk.line_of_next()
        n = tk.int(f"the number of sides of loop {k}", 1)
        ribs = []
        for i in range(n):
            what = f"loop {k}, side {i}"
            m = tk.int(f"the number of control points of {what}", 2, 60)
            P = np.empty((2, m, 3))
            for j in range(m):
                ln = tk.line_of_next()
                tk.float(f"{what}, control point {j}: first ignored number")
                tk.float(f"{what}, control point {j}: second ignored number")
                P[0, j] = tk.point(f"{what}, boundary control point {j}")
                P[1, j] = tk.point(f"{what}, inner control point {j}")
                extra = tk.rest_of_line(ln)
                if extra:
                    tk.fail(f"{what}, control point {j}: 8 numbers expected on the line, "
                            f"found {8 + len(extra)}", ln)
            ribs.append(RibbonNet(P, bezier_knots(m - 1), m - 1, 3))
        _check_loop(tk, ribs, k, line)
        loops.append(ribs)
    return RibbonFile(str(path), "mlp", loops, None, {}, tk.trailer())


def read_cgb(path: str) -> RibbonFile:
    """A ``.cgb`` file: one loop of Bezier ribbons; h-degree = the s-degree (GB patch)."""
    tk = _Tokens(path)
    header, line, n, center = _one_loop_header(tk)
    ribs = []
    for i in range(n):
        what = f"side {i}"
        d = tk.int(f"the degree of {what}", 1, 30)
        layers = tk.int(f"the number of layers of {what}", 2, 30)
        ribs.append(RibbonNet(_rows(tk, what, layers, d + 1), bezier_knots(d), d, d))
    _check_loop(tk, ribs, 0, line)
    return RibbonFile(str(path), "cgb", [ribs], center, header, tk.trailer())


def read_gbp(path: str) -> RibbonFile:
    """A ``.gbp`` file: a Generalized Bezier patch of degree d with n sides.

    The net is stored layer by layer, side by side; on layer l side i lists
    columns l .. d-1-l of its ribbon, and a column c >= d + 1 - L (L = (d+1)//2
    layers) is the point that the next ribbon has at column l, layer d - c.  The
    ribbons rebuilt have L layers, degree d in s and h-degree d."""
    tk = _Tokens(path)
    n = tk.int("the number of sides", 3)
    d = tk.int("the degree", 1, 30)
    center = tk.point("the central control point")
    L = (d + 1) // 2
    if L < 2:
        tk.fail(f"degree {d} leaves fewer than 2 layers: no cross derivative", 1)
    own: list[dict] = [dict() for _ in range(n)]
    for layer in range(L):
        for i in range(n):
            for c in range(layer, d - layer):
                p = tk.point(f"layer {layer}, side {i}, column {c}")
                if c < d + 1 - L:
                    own[i][(c, layer)] = p
                else:
                    own[(i + 1) % n][(layer, d - c)] = p
    ribs = []
    for i in range(n):
        P = np.empty((L, d + 1, 3))
        for layer in range(L):
            for c in range(d + 1):
                key, src = ((c, layer), own[i]) if c < d + 1 - L else ((layer, d - c), own[(i + 1) % n])
                if key not in src:
                    tk.fail(f"the net leaves side {i}, layer {layer}, column {c} undefined", 1)
                P[layer, c] = src[key]
        ribs.append(RibbonNet(P, bezier_knots(d), d, d))
    return RibbonFile(str(path), "gbp", [ribs], center, {"degree": d}, tk.trailer())


_READERS = {"gbs": read_gbs, "mgbs": read_mgbs, "mlp": read_mlp, "cgb": read_cgb, "gbp": read_gbp}


def read_ribbons(path: str | os.PathLike) -> RibbonFile:
    """Read a ribbon file, by its extension (.gbs, .mgbs, .mlp, .cgb, .gbp).

    Raises:
        FillError: unknown extension, unreadable or malformed file (the message
            names the line).
    """
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in _READERS:
        raise FillError(f"{path}: unknown ribbon file type {ext!r}; expected one of "
                        + ", ".join("." + e for e in _READERS))
    return _READERS[ext](str(path))


def _quarter_circle(c: np.ndarray, e1: np.ndarray, e2: np.ndarray, r: float, spans: int) -> tuple:
    """A non-rational cubic B-spline through c + r (cos t e1 + sin t e2), t in [0, pi/2]:
    (knots, (m, 3) control points), interpolating 3 * spans + 1 points and the circle's
    tangents at both ends (clamped ends: the end tangents are exactly the circle's, so
    the ribbons of :func:`box_corner_ribbons` share their tangent planes at the corners;
    a not-a-knot end tilts them by some 0.03 degrees)."""
    from scipy.interpolate import make_interp_spline
    t = np.linspace(0.0, 0.5 * np.pi, 3 * spans + 1)
    X = c + r * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    d0, d1 = 0.5 * np.pi * r * e2, -0.5 * np.pi * r * e1      # dX/du at u = t / (pi/2) = 0, 1
    spl = make_interp_spline(t / t[-1], X, k=3, bc_type=([(1, d0)], [(1, d1)]))
    return np.asarray(spl.t, float), np.asarray(spl.c, float)


def box_corner_ribbons(radius: float = 1.0, spans: int = 4, width: float | None = None) -> list[RibbonNet]:
    """The three ribbons of the vertex blend of a box corner whose three edges are
    rounded with the same ``radius``: cylinder strips along the x, y and z edges, each
    ending in a quarter circle; the exact blend is the sphere octant of that radius
    about the origin (x, y, z >= 0).  The circles are non-rational cubic B-splines
    (error about 1e-5 of the radius for 4 spans); ``width`` (default radius) is the
    length of the cross derivative (row 1 = row 0 + width / 3 times the inward axis,
    h-degree 3)."""
    r = float(radius)
    w = r if width is None else float(width)
    E = np.eye(3)
    ribs = []
    # side k lies in the plane x_k = 0, the sphere's great circle from axis a to axis b;
    # the patch is on the side x_k > 0, so the cross derivative points along +e_k
    for k, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):
        knots, row0 = _quarter_circle(np.zeros(3), E[a], E[b], r, spans)
        row1 = row0 + (w / 3.0) * E[k]
        ribs.append(RibbonNet(np.stack((row0, row1)), knots, 3, 3))
    return ribs
