"""Fit: a tensor-product B-spline surface over the domain, fitted to the biharmonic solution.

The surface S(u, v) (u, v the domain coordinates, degree 3 x 3 by default,
uniform clamped knots over the domain's bounding box, padded but for a rectangle
domain, whose sides become the surface's own ends: BOX_SIDE_TOL) is the weighted least
squares solution of

* positions on the boundary:  S(p_j) = X_j          (residuals / (margin x gap tolerance))
* tangent planes (G1 sides):  N_j . S_u(p_j) = 0,  N_j . S_v(p_j) = 0
                                               (residuals / (margin x angle tolerance))
* along the boundary (where the pcurves are a projection's): D_tau S(p_j) = T_j, the
                              curve's derivative along the pcurve, along the curve and
                              across it in the tangent plane (see ALONG)
* the interior:               S(q_k) = U_k, the biharmonic solution at mesh vertices,
                              held loosely near the boundary where the boundary rows
                              decide and the discrete solution is least accurate
* fairness:                   the thin-plate energy of S over the domain (by quadrature
                              on the mesh triangles, split where the knot spans are
                              finer than they are: QUAD_PER_SPAN; the Laplacian energy, which the
                              biharmonic patch itself minimises, would leave harmonic
                              wiggles free) and a weak thin-plate energy over the whole
                              parameter box, which keeps control points off the domain tame;
                              where the curvature is imposed along the boundary (G2), the
                              triharmonic energy of S instead (TRI_SHARE).

* curvature (G2 samples):     N_j . (S_uu + S_vv)(p_j) = II_j(S_u, S_u) + II_j(S_v, S_v)
                              (residuals / (margin x curvature tolerance x |J|^2))

Why the curvature rows give G2.  II_j is the neighbour's second fundamental form
(a 3D tensor W_j, II(a, b) = a . W_j b).  For any unit frame (tau, n) of the domain
(tau along the boundary, n across it), S_uu + S_vv = S_tau,tau + S_nn - kappa_b S_n,
kappa_b the domain boundary's curvature; with the tangent plane shared (N . S_tau =
N . S_n = 0) the normal part is N . S_tau,tau + N . S_nn = II_S(S_tau, S_tau) +
II_S(S_n, S_n), the fill's own second fundamental form.  Its first term is the
boundary curve's normal curvature, the same on both sides, so the row matches the
normal curvature across the edge, II_S(S_n, S_n) = II_j(S_n, S_n); and II(tau, .)
already agrees on both sides (dN/dtau is the same), so the whole second fundamental
form agrees: curvature continuity.  The right-hand side depends on S_u, S_v; it is
taken at the previous solve (solves of one factorisation, the first from the
boundary's stretch, see :func:`_curvature_rows`).  The tangential part of S's second derivatives is left to the
rest of the fit.

The triharmonic patch.  With position, tangent plane and curvature given along the
boundary the fair surface is the triharmonic one (Delta^3 S = 0, the paper's outlook).
On the mesh it does not come out of P1 mixed elements: tried
against r^4 e^x cos y on a disk at spacings 0.2 to 0.025, the Laplacian given on the
boundary (lumped: max errors 0.17, 0.78, 0.17, 0.023; consistent mass, the Laplacian as
Dirichlet data of the auxiliary variable: 0.40, 0.16, 0.33, 0.47), and with region
conditions (a collar of 3 to 6 rings held, (L M^-1)^2 L: 0.09, 0.22, 0.14, 0.026): the
P1 Laplacian's boundary rows (or its pointwise consistency on unstructured meshes) are
off by O(1), which the biharmonic's auxiliary variable absorbs and the triharmonic's
cannot.  The B-spline space is smooth enough for the third derivatives themselves, so
the fit is the Ritz method: its fairness energy becomes the integral of |S_uuu|^2 +
3|S_uuv|^2 + 3|S_uvv|^2 + |S_vvv|^2 over the domain, the biharmonic solution only a
loose pull on the parameterisation (TRI_DATA); see TRI_SHARE for when.

The tangent-plane rows couple x, y and z, so the three coordinates are solved
together: the unknowns are interleaved so that the normal equations are banded,
and one banded Cholesky factorisation (refined once against the residual) solves them;
the band follows the shorter side of the pole grid.  The normal equations are never
a sparse matrix product: the rows' non-zero basis values at each point
(:class:`Local`) are multiplied per knot cell, whose points share their columns, and
added into the pole grid's offset form (:class:`Banded`: each pole's couplings with
the poles at most k away), which goes into LAPACK's band storage by slices.  The knots are refined locally
(the spans around the points that miss the tolerances are halved, degree unchanged)
until the measured gap and normal angle at the samples and at check points between
them meet the tolerances, refining stops helping, the refinement budget is spent (a
fit converging fast takes up to CONVERGING_ROUNDS more) or the next halving would
exceed MAX_POLES.  A near miss is fitted again with tighter
position margins (MARGINS), from the starting knots again (starting at the knots the
first pass ended with saves factorisations, but on a bare star wire it missed the gap
where the fresh pass met it).

Pure numpy/scipy; :mod:`cq_biharmonic.occt.face` turns the result into OCCT geometry.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

#: The interior data are held with weight min(1, d / (TAPER h0))^2 at distance d from the
#: boundary, h0 the starting knot span (kept through the refinements).
TAPER = 2.0
#: Weight of the thin-plate energy over the whole parameter box (tames control points off the domain).
FAIR = 0.1
#: The fairness energy over the domain: "thin" (|S_uu|^2 + 2|S_uv|^2 + |S_vv|^2) or
#: "laplacian" ((S_uu + S_vv)^2, the biharmonic patch's own energy, which lets harmonic
#: wiggles go free: the fits then ripple at the knot spacing near the boundary).
DOMAIN_ENERGY = "thin"
#: Weight of the penalty on creases along the breaks' knot lines away from the breaks
#: (see _crease_penalty), and how far (in starting knot spans) from a break a crease
#: is free.
CREASE = 10.0
CREASE_FREE = 2.0
#: ... and along the boundary up to this many starting knot spans from a break (the
#: referee's loft, whose faces' curvatures jump at two vertices of its hole, lies 1.5e-4
#: of its size off the removed faces so; with the crease free at the breaks alone, 2.5e-4).
CREASE_REACH = 6.0
#: Breaks closer than this fraction of the starting knot span share one knot line.
BREAK_MERGE = 0.05
#: Knot spans along the longer side of the domain at the start.
CELLS = 26
#: ... and more along a side where the boundary's normals turn faster: at most
#: TURN_PER_SPAN (radians) per starting span (a bicubic span that turns 30 degrees misses a
#: circle by 6e-5 of its radius), as long as the starting grid has at most START_POLES
#: poles.  It decides only on narrow, strongly curved domains: across a fillet strip laid
#: on a rectangle (0.43 by 27.7, its normal turning 90 degrees across) 45 spans over the
#: padded box (12 across the strip itself) instead of 3, where refining from 3 took five
#: rounds and then folded.
TURN_PER_SPAN = np.radians(10.0)
START_POLES = 3000
#: Only an axis with fewer starting spans than this fraction of CELLS (a narrow domain's
#: short one) gets more: along a wide one the usual spans already follow the turning
#: (a torus blend 0.8 times as wide as long kept the bars from 21 spans, and from 36 its
#: fit took twice as long).
NARROW = 0.5
#: Steps between boundary samples longer than this many times the median are not along
#: one edge (a jump between loops or edges' ends) and are left out of the turning rate.
CORNER_STEP = 3.0
#: Weight of the fairness energy over the domain (see DOMAIN_ENERGY).
ENERGY = 3.0
#: The energy's weight (2h)^2 flattens what is narrower than a few spans h (their
#: geometric mean); across a narrow domain, whose starting spans across (at least three,
#: more where its normals turn, TURN_PER_SPAN) are shorter than NARROW_SPAN times h, that
#: direction's derivatives are weighed as if the domain were stretched across (see
#: _narrow_scales).  The ball's fillet piece, 0.42 wide and 28 long with spans 0.175
#: times h across, was flattened so: mean curvature about 0.1 in its middle and over 100
#: in curls at both edges, the mesh's solution 0.003 off the fillet and the fit 0.08;
#: stretched, the fit's mean curvature is 1.6 to 2.9 across (the fillet's about 1.9).
#: The valve's fillet and torus blend, spans 0.73 to 0.76 times h across, are as before
#: (weighed by that ratio squared, their curvature spread grew to 2 to 7 times).  The
#: spans across such a strip are also finer than the mesh's triangles: with the
#: quadrature split there (QUAD_PER_SPAN) the thin-plate fit is not flattened either way
#: (the rod's window: a spread of mean curvature 0.28 unstretched, 0.27 stretched, 2.2
#: with neither); the triharmonic energy, which keeps the centroids, needs the stretch.
NARROW_SPAN = 0.5
#: A hole whose boundary rows carry the neighbours' curvature (G2) at TRI_SHARE of its
#: tangent-plane samples or more is faired by the triharmonic energy instead (see
#: ``FitOptions.triharmonic``): over the domain the integral of |S_uuu|^2 + 3|S_uuv|^2 +
#: 3|S_uvv|^2 + |S_vvv|^2 with weight TRI_ENERGY (on ENERGY's scale, a third derivative of
#: 1/size^2 costing like a second of 1/size), and the interior's points (the biharmonic
#: solution, which only steers the parameterisation then) held TRI_DATA times as loosely.
#: With position, tangent plane and curvature given along the boundary, its minimiser is
#: the triharmonic surface (Euler-Lagrange: the sixth-order Delta^3 S = 0 for the energy of
#: all third derivatives), which reproduces quintic polynomials where the biharmonic
#: reproduces cubics: on the referee's torus saddle its fill lies 1.7e-5 of the hole's
#: size off the removed torus, where the biharmonic interior gave 6.5e-4.  The biharmonic
#: solution cannot be replaced by a P1 mixed triharmonic solve on the mesh: that does not
#: converge (see the module docstring); the B-spline space is smooth enough for the
#: third derivatives themselves (a Ritz method).
TRI_SHARE = 0.8
TRI_ENERGY = 9.0
TRI_DATA = 0.01
#: The boundary rows are weighted as if the tolerances were this much tighter (positions,
#: tangent planes), so the fit meets the real ones at the points between its samples.
#: The first pair suits most holes; when its fit misses a tolerance, the next is tried
#: (tighter positions help where the data's curvature jumps) and the best fit kept.
MARGINS = ((0.3, 0.5), (0.1, 0.3))
#: The next pair of MARGINS is tried only when the best fit so far misses by at most this
#: factor: tighter positions rescue near misses (on the real-parts corpus, fits within
#: 2.5 times the tolerances came within them, and misses up to 12 times halved), never a
#: fit that misses by more (its data disagree: a fold, a corner that is not twist
#: compatible), which would only pay for the whole refinement again.
RETRY_BELOW = 20.0
#: A pass whose last allowed refinement still helped and left it within NEAR_MISS times
#: the tolerances refines up to EXTRA_ROUNDS more times while its grid has at most
#: EXTRA_POLES poles: one more halving of a small grid lands such near misses (the
#: bottle's neck fillet, 17 x 37 poles: 1.52 to 0.49 times the tolerance) for a cheap
#: factorisation; on a large grid it cost as much as the next pass and was as often
#: worse (a ring of the pump's nut, 70 x 69: 1.00 to 8.8).
NEAR_MISS = 3.0
EXTRA_ROUNDS = 1
EXTRA_POLES = 2500
#: A fit on a rectangle domain's own box (BOX_SIDE_TOL) whose last allowed refinements
#: cut its score by at least CONVERGING per round (over the last two rounds), at a rate
#: that reaches the tolerances within CONVERGING_ROUNDS more halvings, takes them (while
#: the grid stays within MAX_POLES): refined along its sides only, such fits converge
#: steadily and were only stopped by the count (the mouse's back blend, a strip 63 x 11:
#: 1.4e-4, 1.6e-5 at the last allowed round, then 4.8e-6 and 7e-7; the last round's rate
#: alone, 3.3, would not have reached the tolerance).  Not on a padded box, where the
#: spans halve across the boundary too: there the rounds qualified as often, and the
#: next one blew up (the mouse's side blend 2.6 to 137 times the tolerance, its back
#: group 4.5 to 204), at the cost of the largest factorisation of the fit.  Fits that
#: slow down (data a surface cannot meet) do not qualify.  The back blend's spans along
#: its sides are then a twelfth of the mesh's spacing: the fairness quadrature must
#: follow them (QUAD_PER_SPAN), or the fit ripples (the ripple of its mean curvature
#: 0.041 with the triangles' centroids alone, 0.0027 split).
CONVERGING = 3.0
CONVERGING_ROUNDS = 2
#: The G2 rows' tolerance: a normal curvature off by this fraction of the data's largest
#: curvature plus 1/size (the referee's relative curvature jump), met with margin G2_MARGIN.
CURVATURE_TOL = 1e-2
G2_MARGIN = 0.3
#: Solves with the G2 rows' right-hand side updated from the previous one.
G2_ROUNDS = 2
#: Rows along the boundary (FitData.bnd_T): at each sample the surface's derivative along
#: the pcurve, D_tau S = T, in its components along the curve (its pace) and across it in
#: the tangent plane (its direction); the component along the normal is left to the
#: tangent-plane rows (an edge that climbs off its face's tangent plane would set the
#: two against each other) but where there are none (G0).  Weighed like a position half
#: a sample step away, times ALONG, and less where the knot spans are shorter than the
#: step (see _assemble).  Positions alone pin the surface at the samples, not between
#: them: near the junctions of the mouse's top face, whose knot spans shrink there, a
#: second refinement left the samples within 1e-8 and points between them 4e-5 off,
#: nearly all of it along the edge (the fill's edge then misses its 3D curve at the same
#: parameter), and in the middle of its long edges 3.4e-6 off, across.  With the rows
#: (and its pcurves checked against the projection, see occt.hole._pcurve_spline) the
#: fill meets the bars (7.3e-6 off before).  They are laid from the first pass on.  Until
#: the fairness quadrature followed refined spans (QUAD_PER_SPAN) they were laid only
#: after fits without them (at both MARGINS and at ALT_DEGREE) missed, because the cubic
#: they refined rippled more (the mouse's side blend: ripple 0.029 against 0.013 at degree
#: 4 without them).  With it, laid from the start, over the real-parts corpus they
#: changed the ripple of 4 of 48 fills by more than a tenth (3 more, by at most 16%: the
#: valve bar's vertex blend 0.041 to 0.046, trj6's B-spline face 0.080 to 0.093, the
#: bottle's shoulder group 0.011 to 0.013; the bottle's neck fillet less, 0.052 to 0.020),
#: met the bars on the same holes, and saved the passes without them: the corpus' fills
#: took 13% less time in all (the bottle's shoulder 1.3 to 0.44 s, the bracket's corner
#: group 1.6 to 0.95 s, t4mec's panel 2.4 to 1.45 s).
ALONG = 3.0
#: A domain whose boundary lies on the sides of its bounding box (a rectangle domain, see
#: :mod:`cq_biharmonic.core.domain`) is fitted on that box unpadded, and that fit kept
#: if it meets the tolerances (else the domain is fitted padded as any other): its sides are the
#: surface's clamped ends, along which the surface and its cross derivative are
#: univariate splines in the knots along the side (the first two rows of poles), so a
#: point there that misses halves only the spans along its side (at the box's corners,
#: both).  Halving the spans across as well, as for a boundary inside the box, helps
#: nothing there and leaves ever thinner spans at the side that fold: the mouse's back
#: blend, a strip of 63 x 11, went from 1.0e-3 to 1.8e-6 in three refinements and then
#: folded (180 degrees along a side at 29 poles across); on its box it lands at 9.0e-7 in
#: four, with 21 poles across.  Not where curvature rows are imposed (G2): the surface's
#: second derivative across a clamped side depends on the spans across, and the rod's
#: window, a strip 0.42 wide filled G2, missed by 4.2e-6 and 0.028 deg on its box (2.3e-6
#: and 0.019 deg padded).  On its box the Ball's fillet piece met the bars with a third
#: of the ripple of its padded fit (0.086 against 0.32; spread of mean curvature 0.35
#: against 0.55).  A box fit that misses is not kept: refined along its sides to their
#: corners it can be the less fair (a corner of the trj10 part, on its box 3.8e-5 off
#: with a spot of mean curvature 0.15 where the padded fit, 6.9e-5 off, has 0; ripple
#: 0.026 against 0.012).  Sides are recognised within BOX_SIDE_TOL of the box's size.
BOX_SIDE_TOL = 1e-9
#: The fairness energy is integrated by the centroids of the mesh's triangles; where the
#: knot spans are shorter than QUAD_PER_SPAN times a triangle's extent (in u or in v), the
#: triangle is split into 4, 16, ... (at most 4^QUAD_MAX_SPLIT) for it.  A knot cell that
#: holds no quadrature point has no fairness but the weak one over the parameter box
#: (FAIR): refined to a twelfth of the mesh spacing, the mouse's back blend rippled
#: (ripple of its mean curvature 0.041, split 0.0027).  The triharmonic energy (G2 fits)
#: keeps the centroids: split, the referee's loft, refined in strips across it where its
#: neighbours' curvatures disagree at two vertices, lay 3.2e-4 of its size off the removed
#: faces instead of 1.5e-4 (OCCT's plate 1.8e-4), its ripple 0.0019 instead of 0.0025.
QUAD_PER_SPAN = 1.0
QUAD_MAX_SPLIT = 3
#: Smallest tolerances the weights follow (relative gap, angle in degrees).
WEIGHT_FLOOR_GAP = 1e-7
WEIGHT_FLOOR_ANGLE_DEG = 5e-3
#: A fit whose largest gap and angle at the check points are within this fraction of the
#: tolerances ends the refinement; one within the tolerances ends the search over MARGINS
#: (the final face is measured at the same points).
GOOD_ENOUGH = 0.8
#: The knot spans holding points beyond this fraction of a tolerance are halved.
REFINE_AT = 0.8
#: Two fits whose scores (the larger of gap and angle over their tolerances) are within
#: this fraction are a tie, and the one better in the other figure is kept (the valve
#: bar's vertex blend: its angle 2.6 times the tolerance at a corner in every round, its
#: gap 1.2e-6 in the round kept and 2.2e-7 in the next).
TIE = 0.01
#: A fit still missing its tolerances by at most RETRY_BELOW after MARGINS, the gap by
#: more than the angle (and its curvature within its tolerance), is fitted once more at
#: this degree (from the same starting spans, the first margins) and the better of the
#: two kept.  Where the boundary turns fast over a few spans (a fillet's short arcs, a
#: quarter circle over 3 units of a strip 70 long) halving cubic spans stops helping
#: once they near the samples' spacing (the poles between samples are then held by the fairness alone: the
#: mouse's side blend went from 4.0e-6 at its first refinement to 5e-6 at the second,
#: and to 0.3 at a third when one was allowed), while quartic spans of the same length
#: follow it (4.7e-7, within the tolerance; the Ball's fillet ring from 1.5e-6 and 0.011
#: degrees to 2.1e-7 and 0.004).  Only near misses pay for it.  A fit missing most in
#: the angle is not retried: that is a corner's, the data's, which no degree mends (the
#: valve's vertex blends kept theirs at degree 4, at 1.6 times the time).
ALT_DEGREE = 4
#: No refinement beyond this many control points: every inserted knot adds a whole row
#: of them, the banded factorisation grows with their number times the square of the
#: shorter side, and on the real-parts corpus no fit that needed more met the
#: tolerances (the largest that did had 6100).
MAX_POLES = 8000


#: Basis values below this are zeros (see :func:`ders`).
TINY = 1e-100


def basis(x: np.ndarray, t: np.ndarray, k: int, deriv: int = 0) -> sp.csr_matrix:
    """B-spline basis of degree k on knots t (or its deriv-th derivative) at x:
    (#x, #t-k-1) sparse matrix (from :func:`ders`)."""
    first, D = ders(x, t, k, deriv)
    m = len(first)
    cols = first[:, None] + np.arange(k + 1)[None, :]
    indptr = np.arange(0, m * (k + 1) + 1, k + 1)
    return sp.csr_matrix((D[deriv].ravel(), cols.ravel(), indptr), shape=(m, len(t) - k - 1))


def ders(x: np.ndarray, t: np.ndarray, k: int, nd: int) -> tuple[np.ndarray, np.ndarray]:
    """The non-zero B-spline basis functions of degree k on knots t and their derivatives
    up to order nd at x (The NURBS Book, A2.3, vectorised over x).

    Returns (first (#x,), D (nd+1, #x, k+1)): D[d, j, r] is the d-th derivative of basis
    function first[j] + r at x[j]."""
    x = np.clip(np.asarray(x, float), t[k], t[-k - 1])
    m, n = len(x), len(t) - k - 1
    i = np.clip(np.searchsorted(t, x, side="right") - 1, k, n - 1)
    ndu = np.zeros((m, k + 1, k + 1))
    ndu[:, 0, 0] = 1.0
    left = np.zeros((m, k + 1))
    right = np.zeros((m, k + 1))
    for j in range(1, k + 1):
        left[:, j] = x - t[i + 1 - j]
        right[:, j] = t[i + j] - x
        saved = np.zeros(m)
        for r in range(j):
            ndu[:, j, r] = right[:, r + 1] + left[:, j - r]          # knot differences
            den = ndu[:, j, r]
            temp = np.where(den != 0, ndu[:, r, j - 1] / np.where(den != 0, den, 1.0), 0.0)
            ndu[:, r, j] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        ndu[:, j, j] = saved
    D = np.zeros((nd + 1, m, k + 1))
    D[0] = ndu[:, :, k]
    for r in range(k + 1):
        a = np.zeros((2, m, k + 1))
        a[0, :, 0] = 1.0
        s1, s2 = 0, 1
        for d in range(1, min(nd, k) + 1):
            dd = np.zeros(m)
            rk, pk = r - d, k - d
            if r >= d:
                den = ndu[:, pk + 1, rk]
                a[s2, :, 0] = np.where(den != 0, a[s1, :, 0] / np.where(den != 0, den, 1.0), 0.0)
                dd = a[s2, :, 0] * ndu[:, rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = d - 1 if r - 1 <= pk else k - r
            for j in range(j1, j2 + 1):
                den = ndu[:, pk + 1, rk + j]
                a[s2, :, j] = np.where(den != 0, (a[s1, :, j] - a[s1, :, j - 1]) / np.where(den != 0, den, 1.0), 0.0)
                dd = dd + a[s2, :, j] * ndu[:, rk + j, pk]
            if r <= pk:
                den = ndu[:, pk + 1, r]
                a[s2, :, d] = np.where(den != 0, -a[s1, :, d - 1] / np.where(den != 0, den, 1.0), 0.0)
                dd = dd + a[s2, :, d] * ndu[:, r, pk]
            D[d, :, r] = dd
            s1, s2 = s2, s1
    fac = k
    for d in range(1, nd + 1):
        D[d] *= fac
        fac *= k - d
    # values that are round-off's zeros (a point on a knot: 1e-80 for a quintic) would make
    # subnormal products in the normal equations, which cost a hundred times more
    D[np.abs(D) < TINY] = 0.0
    return i - k, D


@dataclass
class Curve:
    """A B-spline curve: full knot vector t, coefficients c (#n, d), degree k."""
    t: np.ndarray
    c: np.ndarray
    k: int

    def __call__(self, x: np.ndarray, nu: int = 0) -> np.ndarray:
        """The curve's points (or nu-th derivatives) at x (#x,): (#x, d); x clamped to
        the curve's range (as :func:`basis`)."""
        from scipy.interpolate import BSpline
        x = np.clip(np.asarray(x, float), self.t[self.k], self.t[-self.k - 1])
        return BSpline(self.t, self.c, self.k)(x, nu)


def interpolate_curve(x: np.ndarray, P: np.ndarray, k: int = 3, breaks: list[int] | None = None) -> Curve:
    """The not-a-knot spline of odd degree k (3 or 5; 1 when there are too few points)
    through points P (#m, d) at increasing x (#m,).

    breaks: indices of samples where the spline is allowed a kink (C0 there; each
    piece between breaks is its own not-a-knot spline; a break leaving a piece with
    fewer than k + 1 samples is ignored)."""
    x = np.asarray(x, float)
    P = np.asarray(P, float).reshape(len(x), -1)
    if k > 1 and len(x) < k + 1:
        k = 3 if len(x) >= 4 else 1
    if k > 1 and breaks:
        cuts = [0]
        for b in sorted(breaks):
            if b - cuts[-1] >= k and len(x) - 1 - b >= k:
                cuts.append(b)
        cuts.append(len(x) - 1)
        if len(cuts) > 2:
            pieces = [interpolate_curve(x[a:b + 1], P[a:b + 1], k) for a, b in zip(cuts[:-1], cuts[1:])]
            tp = [np.full(k + 1, x[0])]
            cp = [pieces[0].c]
            for pc in pieces:
                tp.append(pc.t[k + 1:-(k + 1)])
                tp.append(np.full(k, pc.t[-1]))
            tp[-1] = np.full(k + 1, x[-1])
            for pc in pieces[1:]:
                cp.append(pc.c[1:])          # the shared end point once
            return Curve(np.concatenate(tp), np.vstack(cp), k)
    # scipy's banded solve of the same collocation system (knots x[h:-h] inside, h =
    # (k + 1) / 2: not-a-knot)
    from scipy.interpolate import make_interp_spline
    b = make_interp_spline(x, P, k=k)
    return Curve(np.asarray(b.t, float), np.asarray(b.c, float).reshape(len(x), -1), k)


def tensor(Bu: sp.spmatrix, Bv: sp.spmatrix) -> sp.csr_matrix:
    """Row-wise tensor product: row j = kron(Bu[j], Bv[j]); column = iu * nv + iv."""
    Bu, Bv = Bu.tocoo(), Bv.tocsr()
    nv = Bv.shape[1]
    cnt = np.diff(Bv.indptr)[Bu.row]
    offs = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    idx = np.repeat(Bv.indptr[Bu.row], cnt) + offs
    col = np.repeat(Bu.col, cnt) * nv + Bv.indices[idx]
    val = np.repeat(Bu.data, cnt) * Bv.data[idx]
    return sp.csr_matrix((val, (np.repeat(Bu.row, cnt), col)), shape=(Bu.shape[0], Bu.shape[1] * nv))


#: At most this many points' rows per batched product in :meth:`Local.gram` (a cell with
#: more is split into several blocks, added up).
GRAM_BLOCK = 64


@dataclass
class Local:
    """Basis values at points in the compact form tensor-product B-splines allow: at each
    point only the (k+1)^2 basis functions of its knot cell are non-zero.

    Attributes:
        fu, fv: (#p,) the first non-zero basis index in u and in v at each point.
        k: degree; shape: (nu, nv) the pole grid.
        vals: one (#p, (k+1)^2) array per derivative order asked for: entry (j, a (k+1) + b)
            is the derivative of basis function (fu[j] + a, fv[j] + b) at point j.
    """
    fu: np.ndarray
    fv: np.ndarray
    k: int
    shape: tuple[int, int]
    vals: list[np.ndarray]

    def cols(self) -> np.ndarray:
        """(#p, (k+1)^2) the pole indices iu * nv + iv of each point's non-zero values."""
        r = np.arange(self.k + 1)
        nv = self.shape[1]
        cols = (self.fu[:, None] + r)[:, :, None] * nv + (self.fv[:, None] + r)[:, None, :]
        return cols.reshape(len(self.fu), len(r) ** 2)

    def csr(self, v: np.ndarray) -> sp.csr_matrix:
        """The design matrix (#p, nu nv) of values v (#p, (k+1)^2) (one of ``vals``, or a
        combination of them)."""
        m, q = v.shape
        return sp.csr_matrix((v.ravel(), self.cols().ravel(), np.arange(0, m * q + 1, q)),
                             shape=(m, self.shape[0] * self.shape[1]))

    def gram(self, V: np.ndarray, N: np.ndarray | None = None, sel: np.ndarray | None = None) -> Banded:
        """R^T R of the rows R that V (#p, #r, (k+1)^2) gives: #r rows at each point (its
        values V[j, i], already weighted), summed over the points (the normal equations'
        pieces of least squares rows).

        N: (#p, 3) unit normals: the rows are then N_j . (row P) on the interleaved
            unknowns (3 * pole + coordinate), and the result is (3 n, 3 n); else (n, n).
        sel: (#all,) bool, the points of this basis that V and N belong to (default all).

        Returns the sum in the pole grid's offset form (:class:`Banded`).  Formed per knot
        cell, not as a sparse matrix product: the points of a cell share
        their columns, so the cell's block is one dense product (batched over the cells,
        at most GRAM_BLOCK points at a time); the blocks are added into the pole grid's
        offset form G[iu, iv, (c,) du, dv, (c')] -- for one local pole (a, b) no two cells
        share a target, so each of the (k+1)^2 additions is one vectorised step."""
        fu, fv = (self.fu, self.fv) if sel is None else (self.fu[sel], self.fv[sel])
        nu, nv = self.shape
        k, kk = self.k, self.k + 1
        c3 = 1 if N is None else 3
        if N is not None:
            V = (V[:, :, :, None] * N[:, None, None, :]).reshape(len(V), V.shape[1], 3 * V.shape[2])
        m, nr, q = V.shape
        w = 2 * k + 1
        if not m:
            return Banded(np.zeros((nu, nv, c3, w, w, c3)))
        cell = fu * nv + fv
        order = np.argsort(cell, kind="stable")
        cs = cell[order]
        start = np.flatnonzero(np.r_[True, cs[1:] != cs[:-1]])
        count = np.diff(np.r_[start, m])
        rank = np.arange(m) - np.repeat(start, count)
        # blocks of at most `cap` points of one cell, in cell order: all of a cell in one
        # unless a few cells hold many more points than the rest (then padding would cost)
        cap = int(count.max())
        if cap > 3 * count.mean():
            cap = int(max(8, np.percentile(count, 90)))
        cap = min(cap, GRAM_BLOCK)          # (fine meshes: the blocks' memory stays that of the rows)
        nb = (count + cap - 1) // cap
        bstart = np.r_[0, np.cumsum(nb)[:-1]]
        blk = np.repeat(bstart, count) + rank // cap
        X = np.zeros((int(nb.sum()), cap * nr, q))
        X[blk[:, None], (rank % cap)[:, None] * nr + np.arange(nr)] = V[order]
        Gc = np.matmul(X.transpose(0, 2, 1), X)
        if len(Gc) > len(start):
            Gc = np.add.reduceat(Gc, bstart, axis=0)
        cu, cv = fu[order][start], fv[order][start]
        # (cell, c, a', b', c') for local pole (a, b): G[cu + a, cv + b, c, a' - a + k, b' - b + k, c']
        Gc = Gc.reshape(len(start), kk, kk, c3, kk, kk, c3)
        G = np.zeros((nu, nv, c3, w, w, c3))
        for a in range(kk):
            for b in range(kk):
                G[cu + a, cv + b, :, k - a:w - a, k - b:w - b, :] += Gc[:, a, b]
        return Banded(G)

    def scatter(self, V: np.ndarray, r: np.ndarray) -> np.ndarray:
        """R^T r (n, 3) for the rows V (#p, #r, (k+1)^2) as in :meth:`gram` and their
        right-hand sides r (#p, #r, 3)."""
        n = self.shape[0] * self.shape[1]
        c = np.einsum("pri,prc->pic", V, r)
        idx = self.cols().ravel()
        return np.stack([np.bincount(idx, c[:, :, j].ravel(), minlength=n) for j in range(3)], axis=1)


def _offset_csr(G: np.ndarray) -> sp.csr_matrix:
    """The matrix (c nu nv, c nu nv) whose entry (c (iu nv + iv) + i, c ((iu + du - k) nv
    + iv + dv - k) + j) is G[iu, iv, i, du, dv, j] (G (nu, nv, c, 2k+1, 2k+1, c), entries
    off the grid dropped): canonical CSR, built without a sort."""
    ok, col, indptr = _offset_pattern(G.shape)
    n = indptr.shape[0] - 1
    return sp.csr_matrix((G.ravel()[ok], col, indptr), shape=(n, n))


@functools.lru_cache(maxsize=16)
def _offset_pattern(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(flat indices of G's entries on the grid, their columns, indptr) for
    :func:`_offset_csr` (the same few grids recur within a fit)."""
    nu, nv, c, w, _, _ = shape
    k = (w - 1) // 2
    off = np.arange(w) - k
    iu = np.arange(nu)[:, None, None, None, None, None] + off[None, None, None, :, None, None]
    iv = np.arange(nv)[None, :, None, None, None, None] + off[None, None, None, None, :, None]
    ok = np.broadcast_to((iu >= 0) & (iu < nu) & (iv >= 0) & (iv < nv), shape)
    col = np.broadcast_to(c * (iu * nv + iv) + np.arange(c)[None, None, None, None, None, :], shape)
    counts = ok.reshape(nu * nv * c, -1).sum(1)
    flat = np.flatnonzero(ok.ravel())
    return flat, col.ravel()[flat], np.r_[0, np.cumsum(counts)]


def _csr_offset(M: sp.spmatrix, grid: tuple[int, int], k: int) -> tuple[np.ndarray, sp.csr_matrix | None]:
    """(O, rest): the offset form (nu, nv, 1, 2k+1, 2k+1, 1) of a matrix M (nu nv, nu nv)
    on a pole grid (see :class:`Banded`), and its entries that couple poles more than k
    apart as a sparse matrix (None if there are none)."""
    nu, nv = grid
    w = 2 * k + 1
    C = M.tocoo()
    iu, iv = np.divmod(C.row, nv)
    ju, jv = np.divmod(C.col, nv)
    du, dv = ju - iu + k, jv - iv + k
    near = (du >= 0) & (du < w) & (dv >= 0) & (dv < w)
    O = np.zeros((nu, nv, 1, w, w, 1))
    np.add.at(O, (iu[near], iv[near], 0, du[near], dv[near], 0), C.data[near])
    if near.all():
        return O, None
    far = ~near
    return O, sp.csr_matrix((C.data[far], (C.row[far], C.col[far])), shape=M.shape)


@dataclass
class Banded:
    """A symmetric matrix on a pole grid's unknowns (c per pole: c = 1, or 3 interleaved
    coordinates, unknown c (iu nv + iv) + i) in offset form: O (nu, nv, c, 2k+1, 2k+1, c),
    entry (c (iu nv + iv) + i, c ((iu + du - k) nv + iv + dv - k) + j) = O[iu, iv, i, du, dv, j]
    -- the pattern of tensor-product B-spline normal equations, whose poles couple with
    those at most k away -- plus ``extra``, a sparse matrix for rows that reach further
    (the crease penalty across a break's knot line) or None.  The form adds and scales
    entry by entry, turns into LAPACK's band storage by slices (:func:`_factor`), and
    multiplies vectors without a sparse matrix."""
    O: np.ndarray
    extra: sp.csr_matrix | None = None

    def __add__(self, other: Banded) -> Banded:
        if other.extra is None:
            extra = self.extra
        else:
            extra = other.extra if self.extra is None else self.extra + other.extra
        return Banded(self.O + other.O, extra)

    def __mul__(self, f: float) -> Banded:
        return Banded(self.O * f, None if self.extra is None else self.extra * f)

    __rmul__ = __mul__

    def kron3(self) -> Banded:
        """I3 x self for a c = 1 matrix: the same entries for x, y and z."""
        nu, nv, _, w, _, _ = self.O.shape
        O3 = np.zeros((nu, nv, 3, w, w, 3))
        for c in range(3):
            O3[:, :, c, :, :, c] = self.O[:, :, 0, :, :, 0]
        return Banded(O3, None if self.extra is None else sp.kron(self.extra, sp.identity(3), format="csr"))

    def csr(self) -> sp.csr_matrix:
        """The matrix as CSR."""
        M = _offset_csr(self.O)
        return M if self.extra is None else (M + self.extra).tocsr()

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """self @ x for x (c nu nv,)."""
        nu, nv, c, w, _, _ = self.O.shape
        k = (w - 1) // 2
        xp = np.zeros((nu + 2 * k, nv + 2 * k, c))
        xp[k:k + nu, k:k + nv] = x.reshape(nu, nv, c)
        win = np.lib.stride_tricks.sliding_window_view(xp, (w, w), axis=(0, 1))    # (nu, nv, c, w, w)
        y = np.einsum("abiuvj,abjuv->abi", self.O, win, optimize=True).ravel()
        return y if self.extra is None else y + self.extra @ x

    def band(self, transpose: bool = False) -> tuple[np.ndarray, int]:
        """(ab, bw): the upper triangle in LAPACK's band storage (ab[bw + i - j, j] =
        K[i, j], i <= j) of the matrix, or with ``transpose`` of the matrix on the
        unknowns renumbered c (iv nu + iu) + i.  Only for a matrix without ``extra``
        (:func:`_factor` takes one with far entries through its CSR form)."""
        if self.extra is not None:
            raise ValueError("Banded.band: the matrix has entries beyond its offset form")
        O = self.O.transpose(1, 0, 2, 4, 3, 5) if transpose else self.O
        n1, n2, c, w, _, _ = O.shape
        k = (w - 1) // 2
        bw = c * (k * n2 + k) + c - 1
        ab = np.zeros((bw + 1, c * n1 * n2))
        abv = ab.reshape(bw + 1, n1, n2, c)
        for d1 in range(w):
            a1, b1 = max(0, k - d1), min(n1, n1 + k - d1)
            if a1 >= b1:
                continue
            for d2 in range(w):
                a2, b2 = max(0, k - d2), min(n2, n2 + k - d2)
                if a2 >= b2:
                    continue
                for i in range(c):
                    for j in range(c):
                        s = c * ((d1 - k) * n2 + d2 - k) + j - i
                        if s < 0:
                            continue
                        abv[bw - s, a1 + d1 - k:b1 + d1 - k, a2 + d2 - k:b2 + d2 - k, j] = O[a1:b1, a2:b2, i, d1, d2, j]
        return ab, bw


@dataclass
class Surface:
    """A B-spline surface over the domain.

    Attributes:
        tu, tv: full (clamped) knot vectors.
        k: degree in u and v.
        P: (nu, nv, 3) control points.
    """
    tu: np.ndarray
    tv: np.ndarray
    k: int
    P: np.ndarray

    def design(self, uv: np.ndarray, du: int = 0, dv: int = 0) -> sp.csr_matrix:
        return self.designs(uv, [(du, dv)])[0]

    def designs(self, uv: np.ndarray, orders: list[tuple[int, int]]) -> list[sp.csr_matrix]:
        """Design matrices (#p, nu*nv) of the partial derivatives d^(a+b)/du^a dv^b at the
        points uv (#p,2), one per (a, b) in orders, from one basis evaluation per direction."""
        loc = self.local(uv, orders)
        return [loc.csr(v) for v in loc.vals]

    def local(self, uv: np.ndarray, orders: list[tuple[int, int]]) -> Local:
        """The non-zero basis values of the partial derivatives in ``orders`` at the points
        uv (#p,2) (see :class:`Local`), from one basis evaluation per direction."""
        k = self.k
        nd = max(max(a for a, _ in orders), max(b for _, b in orders))
        fu, Du = ders(uv[:, 0], self.tu, k, nd)
        fv, Dv = ders(uv[:, 1], self.tv, k, nd)
        m, q = len(uv), (k + 1) ** 2
        vals = [(Du[a][:, :, None] * Dv[b][:, None, :]).reshape(m, q) for a, b in orders]
        return Local(fu, fv, k, (len(self.tu) - k - 1, len(self.tv) - k - 1), vals)

    def __call__(self, uv: np.ndarray, du: int = 0, dv: int = 0) -> np.ndarray:
        """S or its partial derivatives at (#p,2) domain points: (#p,3)."""
        return self.design(uv, du, dv) @ self.P.reshape(-1, 3)

    def normals(self, uv: np.ndarray) -> np.ndarray:
        n = np.cross(self(uv, 1, 0), self(uv, 0, 1))
        return n / np.linalg.norm(n, axis=1, keepdims=True)


@dataclass
class FitReport:
    """Figures of the last fit, at the check points: max gap (length) and angle (degrees);
    at the G2 samples the largest curvature error relative to the data's curvature scale
    (|N . (S_uu + S_vv) - II(S_u, S_u) - II(S_v, S_v)| / ((|S_u|^2 + |S_v|^2) / 2) over the
    data's largest curvature plus 1/size; 0 without G2 samples)."""
    gap: float
    angle_deg: float
    cells: tuple[int, int]
    refinements: int
    curvature: float = 0.0


def knot_vector(values: np.ndarray, k: int, breaks: np.ndarray | None = None) -> np.ndarray:
    """Clamped knot vector of degree k on the sorted distinct values (ends included);
    interior ``breaks`` get multiplicity k - 1 (the surface is only C1 across them)."""
    u = np.unique(values)
    inner = [u[1:-1]]
    if breaks is not None and len(breaks) and k > 1:
        inner += [np.repeat(np.asarray(breaks, float), k - 2)]   # values hold them once already
    return np.concatenate((np.full(k + 1, u[0]), np.sort(np.concatenate(inner)), np.full(k + 1, u[-1])))


def _with_breaks(lo: float, hi: float, cells: int, breaks: np.ndarray) -> np.ndarray:
    """Distinct knot values: ``cells`` uniform spans on [lo, hi], the knot nearest each
    break moved onto it (or the break added when no knot is near), so no span gets tiny."""
    u = np.linspace(lo, hi, cells + 1)
    h = (hi - lo) / cells
    extra = []
    for b in np.unique(breaks):
        j = int(np.argmin(np.abs(u - b)))
        if 0 < j < len(u) - 1 and abs(u[j] - b) < 0.35 * h:
            u[j] = b
        elif lo < b < hi:
            extra.append(b)
    return np.unique(np.concatenate((u, extra)))


def _merge_close(b: np.ndarray, tol: float) -> np.ndarray:
    """Sorted values of b with runs closer than tol replaced by their mean (the same
    knot line for breaks that share a coordinate up to round-off)."""
    b = np.sort(np.asarray(b, float))
    if not len(b):
        return b
    groups = [[b[0]]]
    for x in b[1:]:
        if x - groups[-1][-1] < tol:
            groups[-1].append(x)
        else:
            groups.append([x])
    return np.array([np.mean(g) for g in groups])


def _split_spans(t: np.ndarray, x: np.ndarray, k: int, breaks: np.ndarray | None = None,
                 min_span: float = 0.0) -> np.ndarray:
    """Insert the midpoints of the knot spans containing x (break multiplicities kept),
    except in spans shorter than min_span."""
    u = np.unique(t)
    span = np.clip(np.searchsorted(u, x, side="right") - 1, 0, len(u) - 2)
    hit = np.unique(span)
    hit = hit[np.diff(u)[hit] >= min_span]
    mids = 0.5 * (u[hit] + u[hit + 1])
    return knot_vector(np.concatenate((u, mids)), k, breaks)


def _nearest_distance(P: np.ndarray, Q: np.ndarray, chunk: int = 512) -> np.ndarray:
    """(#P,) distance from each point of P (#P,2) to the nearest point of Q (#Q,2); inf
    where Q is empty.  (Brute force: the sets are a few thousand points, and
    scipy.spatial's tree costs a tenth of a second to import.)"""
    out = np.full(len(P), np.inf)
    if not len(Q):
        return out
    for a in range(0, len(P), chunk):
        d2 = ((P[a:a + chunk, None, :] - Q[None, :, :]) ** 2).sum(-1)
        out[a:a + chunk] = np.sqrt(d2.min(axis=1))
    return out


def _near_line(Q: np.ndarray, axis: int, c: float, width: float) -> np.ndarray:
    """The points of Q (#Q,2) within ``width`` of the line {x[axis] = c}: the only ones
    that can lie within ``width`` of a point on it."""
    return Q[np.abs(Q[:, axis] - c) < width]


def _gauss_points(t: np.ndarray, k: int, n: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights (n per knot span; 2 integrate the
    thin-plate integrand of a bicubic exactly) over the knot vector's range."""
    u = np.unique(t)
    g, w = np.polynomial.legendre.leggauss(n)
    a, b = u[:-1, None], u[1:, None]
    return (0.5 * (a + b) + 0.5 * (b - a) * g).ravel(), (0.5 * (b - a) * w).ravel()


def _grams_1d(t: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gram matrices of the 0th, 1st and 2nd derivatives of the degree-k B-splines on t
    (the integral of B_i^(d) B_j^(d) over the knot range, exact by (k+1)-point Gauss
    quadrature per span), in coordinate form on their common pattern:
    (rows, cols) (#e,) and values (3, #e), duplicates summed."""
    g, w = _gauss_points(t, k, k + 1)
    f, D = ders(g, t, k, 2)
    n = len(t) - k - 1
    r = np.arange(k + 1)
    rows = np.repeat((f[:, None] + r), k + 1, axis=1).ravel()
    cols = np.tile((f[:, None] + r), (1, k + 1)).ravel()
    key, inv = np.unique(rows * n + cols, return_inverse=True)
    vals = np.stack([np.bincount(inv, (w[:, None, None] * D[d][:, :, None] * D[d][:, None, :]).ravel(),
                                 minlength=len(key)) for d in (0, 1, 2)])
    return key // n, key % n, vals


def _thin_plate_offset(S: Surface) -> np.ndarray:
    """The thin-plate energy of S over its whole parameter box as a quadratic form in the
    control points, in the pole grid's offset form (nu, nv, 1, 2k+1, 2k+1, 1) (see
    :class:`Banded`): integral of |S_uu|^2 + 2 |S_uv|^2 + |S_vv|^2 = P^T T P, with
    T = G2u x G0v + 2 G1u x G1v + G0u x G2v from the 1D Gram matrices, each a band of
    2k+1 offsets per pole, so T is their outer products entry by entry."""
    k = S.k

    def bands(t: np.ndarray) -> np.ndarray:
        r, c, vals = _grams_1d(t, k)
        g = np.zeros((3, len(t) - k - 1, 2 * k + 1))
        g[:, r, c - r + k] = vals
        return g
    gu, gv = bands(S.tu), bands(S.tv)
    T = (gu[2][:, None, :, None] * gv[0][None, :, None, :] + 2.0 * gu[1][:, None, :, None] * gv[1][None, :, None, :]
         + gu[0][:, None, :, None] * gv[2][None, :, None, :])
    return T[:, :, None, :, :, None]


def _thin_plate_gram(S: Surface) -> sp.csr_matrix:
    """:func:`_thin_plate_offset` as a sparse matrix (nu nv, nu nv)."""
    return _offset_csr(_thin_plate_offset(S))


def _factor(K: sp.spmatrix | Banded, grid: tuple[int, int] | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """Factorise the normal equations  K P = rhs  by banded Cholesky; returns the solve
    rhs (n, 3) -> P (n, 3).

    K (3n, 3n) symmetric positive definite on the interleaved unknowns (3 * control
    point + coordinate, control point iu * nv + iv): I3 x G for the rows shared by x, y
    and z plus the coupling of the tangent-plane (and curvature) rows, banded for
    tensor-product B-spline columns, so the factorisation is linear in the number of
    unknowns; sparse, or in the grid's offset form (:class:`Banded`, whose grid it
    knows).  Its bandwidth follows the inner index: with grid = (nu, nv) and nv > nu
    the unknowns are renumbered iv * nu + iu first, which makes the band nu / nv as wide
    (a long narrow domain refined along its length costs as much as a short one).  Each
    solve takes one step of iterative refinement."""
    from scipy.linalg import cho_solve_banded, cholesky_banded
    if isinstance(K, Banded):
        grid = (K.O.shape[0], K.O.shape[1])
        if K.extra is not None:          # far entries: through the CSR form
            K = K.csr()
    n = K.O.shape[0] * K.O.shape[1] if isinstance(K, Banded) else K.shape[0] // 3
    perm = None
    if grid is not None and grid[1] > grid[0]:
        cp = np.arange(n).reshape(grid).T.ravel()          # new index iv * nu + iu -> old
        perm = (3 * cp[:, None] + np.arange(3)).ravel()
    if isinstance(K, Banded):
        nu, nv = K.O.shape[:2]
        # the ridge and the diagonal scaling (below) in the offset form, then the band
        k = (K.O.shape[3] - 1) // 2
        i3 = np.arange(3)
        O = K.O.copy()
        diag = O[:, :, i3, k, k, i3] * (1.0 + 1e-12) + 1e-300          # (nu, nv, 3)
        O[:, :, i3, k, k, i3] = diag
        d = 1.0 / np.sqrt(diag)
        dp = np.zeros((nu + 2 * k, nv + 2 * k, 3))
        dp[k:k + nu, k:k + nv] = d
        win = np.lib.stride_tricks.sliding_window_view(dp, (2 * k + 1, 2 * k + 1), axis=(0, 1))
        O *= d[:, :, :, None, None, None] * win.transpose(0, 1, 3, 4, 2)[:, :, None]
        ab, bw = Banded(O).band(transpose=nv > nu)
        d = d.ravel()
        matvec = K.matvec
    else:
        Kp = K if perm is None else K[perm][:, perm]
        U = sp.triu(Kp).tocoo()
        r, c, v = U.row, U.col, U.data
        bw = int((c - r).max())
        ab = np.zeros((bw + 1, 3 * n))
        ab[bw + r - c, c] = v
        matvec = K.__matmul__
        # a whisper of ridge, relative to each diagonal entry (a ridge relative to the
        # largest one pulls the weakly held interior control points towards 0), keeps
        # round-off from breaking definiteness
        ab[bw] += 1e-12 * ab[bw] + 1e-300
        # symmetric diagonal scaling: the boundary rows weigh some 1e12 times the rest
        dd = 1.0 / np.sqrt(ab[bw])
        ab[bw + r - c, c] *= dd[r] * dd[c]
        d = dd if perm is None else _unpermute(dd, perm)
    cb = cholesky_banded(ab, lower=False, check_finite=False)

    def step(f: np.ndarray) -> np.ndarray:
        """K^-1 f in the original numbering (d there too)."""
        if perm is None:
            return d * cho_solve_banded((cb, False), d * f, check_finite=False)
        x = np.empty_like(f)
        x[perm] = cho_solve_banded((cb, False), (d * f)[perm], check_finite=False)
        return d * x

    def solve(rhs: np.ndarray) -> np.ndarray:
        f = np.asarray(rhs, float).ravel()
        x = step(f)
        x += step(f - matvec(x))
        if not np.isfinite(x).all():     # (LAPACK's inputs are not checked: faster)
            raise ValueError("the fit's normal equations are not finite")
        return x.reshape(n, 3)
    return solve


def _unpermute(v: np.ndarray, perm: np.ndarray) -> np.ndarray:
    """w with w[perm] = v."""
    w = np.empty_like(v)
    w[perm] = v
    return w


def _solve(K: sp.spmatrix | Banded, rhs: np.ndarray, grid: tuple[int, int] | None = None) -> np.ndarray:
    """Solve the normal equations  K P = rhs  (see :func:`_factor`); rhs (n, 3), P (n, 3)."""
    return _factor(K, grid)(rhs)


def _normal_rows(D: sp.spmatrix, N: np.ndarray) -> sp.csr_matrix:
    """The rows N_j . (D P)_j of a design D (#g, n) on the interleaved unknowns: (#g, 3 n)."""
    D = D.tocoo()
    return sp.csr_matrix(((D.data[:, None] * N[D.row]).ravel(),
                          (np.repeat(D.row, 3), (3 * D.col[:, None] + np.arange(3)).ravel())),
                         shape=(D.shape[0], 3 * D.shape[1]))


@dataclass
class FitData:
    """What the fit is fitted to, all in domain coordinates (u, v) and model units.

    Attributes:
        bnd_uv: (#b,2) domain points of the boundary samples; bnd_X (#b,3) their 3D
            points; bnd_N (#b,3) the adjacent faces' unit normals, NaN rows where only
            the position is imposed (G0).
        int_uv: (#i,2) interior domain points (mesh vertices); int_X (#i,3) the
            biharmonic solution there.
        chk_uv, chk_X, chk_N: check points between the boundary samples, same layout;
            the fit is judged there and at the samples themselves.
        quad_uv, quad_w: (#q,2) quadrature points and (#q,) weights over the domain for
            its fairness energy (None: no such energy).
        breaks_uv: (#k,2) domain points where the boundary data are only G1 (two
            neighbouring faces of different curvature meet tangentially): the knots
            through them get multiplicity degree - 1, so the surface may change
            curvature there as the data do (None: no breaks).
        bnd_W: (#b,3,3) the neighbours' second fundamental forms at the boundary
            samples (II(a, b) = a . W b for 3D tangent vectors, relative to bnd_N), NaN
            where the curvature is not imposed; None: G2 nowhere.  At G2 samples the fit
            meets N . (S_uu + S_vv) = II(S_u, S_u) + II(S_v, S_v): with the tangent plane
            shared this is the neighbour's normal curvature across the edge (see
            the module docstring).  The right-hand side is taken at the
            previous iterate (G2_ROUNDS solves of one factorisation).
        quad_ref: (3, #q, 3) a reference surface's second derivatives R_uu, R_uv, R_vv at
            the quadrature points (:mod:`cq_biharmonic.core.reference`): the fairness
            energy over the domain is then of S - R (its second derivatives less R's), so
            the fit is not pulled flat where the hole is curved; None: of S itself.
        bnd_tau, bnd_T: (#b,2) unit domain directions along the boundary at the samples
            and (#b,3) the boundary curve's derivative along them (dC/dt over |dp/dt|,
            p the pcurve), NaN rows where not imposed (the edges' ends, corners): the
            fit meets D_tau S = T there (see ALONG), so the surface runs along the
            curve at the pcurve's own pace between the samples; None: nowhere.
        quad_tri: (#q,3,2) the triangles whose centroids and areas quad_uv and quad_w
            are: where the knot spans are shorter than a triangle, it is split for the
            quadrature (see QUAD_PER_SPAN); None: quad_uv as given.
        quad_ref_at: the reference's second derivatives (3, #p, 3) at any domain points
            (#p,2), for the split triangles' points; None: their triangle's quad_ref.
    """
    bnd_uv: np.ndarray
    bnd_X: np.ndarray
    bnd_N: np.ndarray
    int_uv: np.ndarray
    int_X: np.ndarray
    chk_uv: np.ndarray
    chk_X: np.ndarray
    chk_N: np.ndarray
    quad_uv: np.ndarray | None = None
    quad_w: np.ndarray | None = None
    breaks_uv: np.ndarray | None = None
    bnd_W: np.ndarray | None = None
    quad_ref: np.ndarray | None = None
    bnd_tau: np.ndarray | None = None
    bnd_T: np.ndarray | None = None
    quad_tri: np.ndarray | None = None
    quad_ref_at: Callable[[np.ndarray], np.ndarray] | None = None


@dataclass
class FitOptions:
    """How the fit is set up.

    Attributes:
        gap_tol: target gap (model units); angle_tol_deg: target normal angle (degrees).
        degree: degree in u and v.
        cells: knot spans along the longer side of the domain's bounding box at the
            start (None: CELLS).
        turning: whether a narrow domain's short axis starts with more spans where the
            boundary's normals turn fast (:func:`_turning_cells`); None: only when
            ``cells`` is None (a caller's own spans are taken as given).
        max_refinements: rounds of local knot refinement (the spans around the points
            that miss the tolerances are halved) the fit may take (EXTRA_ROUNDS more for a
            near miss, NEAR_MISS; up to CONVERGING_ROUNDS more for a fit converging fast
            enough to land in them, CONVERGING).
        int_sigma: how closely (length) the interior is held to the solution; None:
            1e-2 of the domain size.
        fairness: factor on the fairness energy over the domain (ENERGY; the one over
            the whole parameter box, FAIR, which keeps the control points outside the
            domain tame, is kept).  1 for solutions of the FEM, whose vertex values
            carry the discretisation's noise; less for points that are exact
            evaluations of a smooth patch (a GBS patch), which it would only flatten.
        triharmonic: fair with the triharmonic energy (TRI_ENERGY, TRI_DATA) instead of
            the thin-plate one; None: when the curvature is imposed at TRI_SHARE of the
            tangent-plane samples or more.  The reference's second derivatives
            (``FitData.quad_ref``) are then not used (the energy is of S itself).
    """
    gap_tol: float
    angle_tol_deg: float
    degree: int = 3
    cells: int | None = None
    max_refinements: int = 4
    int_sigma: float | None = None
    fairness: float = 1.0
    turning: bool | None = None
    triharmonic: bool | None = None


@dataclass
class _Setup:
    """The fixed part of one fit: data about the boundary's centroid c0 (a constant
    offset, a lid at z = 10, costs round-off in every coordinate otherwise), the padded
    parameter box (lo, ext), weights' tolerances, breaks, the starting knot vectors, the
    points the fit is judged at (pts, ptX, allN, good) and the interior's distance to
    the boundary."""
    data: FitData
    opts: FitOptions
    c0: np.ndarray
    ext: np.ndarray
    sigma_i: float
    w_gap: float
    w_ang: float
    g1: np.ndarray
    dist: np.ndarray
    area: float
    cells0: np.ndarray
    bu: np.ndarray
    bv: np.ndarray
    t_start: tuple[np.ndarray, np.ndarray]
    pts: np.ndarray
    ptX: np.ndarray
    allN: np.ndarray
    good: np.ndarray
    g2: np.ndarray
    kappa: float
    W2: np.ndarray
    brk: np.ndarray
    tri: bool = False
    stretch: np.ndarray = field(default_factory=lambda: np.zeros(0))
    along: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    step: np.ndarray = field(default_factory=lambda: np.zeros(0))
    box: bool = False


def _setup(data: FitData, opts: FitOptions, box: bool = False) -> _Setup:
    """Centre the data, pad the parameter box (not with ``box`` for a rectangle domain:
    BOX_SIDE_TOL), and place the starting knots; the rows along the boundary
    (FitData.bnd_T, ALONG) where the data have them."""
    c0 = data.bnd_X.mean(axis=0)
    d = FitData(data.bnd_uv, data.bnd_X - c0, data.bnd_N, data.int_uv, data.int_X - c0,
                data.chk_uv, data.chk_X - c0, data.chk_N, data.quad_uv, data.quad_w, data.breaks_uv, data.bnd_W,
                data.quad_ref, data.bnd_tau, data.bnd_T, data.quad_tri, data.quad_ref_at)
    bnd_uv, int_uv = d.bnd_uv, d.int_uv
    lo, hi = _data_box(d)
    size = float(np.max(hi - lo))
    # with ``box``, a boundary on its box's sides (a rectangle domain) makes them the
    # surface's own clamped ends (see BOX_SIDE_TOL); any other is padded into the box
    box = box and bool(_on_box(bnd_uv, lo, hi, size).all())
    pad = 0.0 if box else 0.02 * size
    lo, hi = lo - pad, hi + pad
    ext = hi - lo
    sigma_i = opts.int_sigma if opts.int_sigma is not None else 1e-2 * size
    # the weights stop growing below these tolerances: tighter ones only make the
    # normal equations ill-conditioned (the fit gets worse, not better)
    w_gap = max(opts.gap_tol, WEIGHT_FLOOR_GAP * size)
    w_ang = max(np.radians(opts.angle_tol_deg), np.radians(WEIGHT_FLOOR_ANGLE_DEG))
    # distance of each interior point to the boundary: the solution is held loosely
    # near the boundary, where the boundary rows decide and the discrete solution
    # is least accurate (corners)
    dist = _nearest_distance(int_uv, bnd_uv[::8])   # an eighth of the samples is plenty for a taper
    area = float(d.quad_w.sum()) if d.quad_w is not None else float(np.prod(ext))
    cells = CELLS if opts.cells is None else opts.cells
    cells0 = np.maximum(3, np.ceil(cells * ext / ext.max()).astype(int))
    if opts.turning or (opts.turning is None and opts.cells is None):
        cells0 = _turning_cells(d, ext, cells0, opts.degree)
    brk = np.zeros((0, 2)) if d.breaks_uv is None else np.asarray(d.breaks_uv, float).reshape(-1, 2)
    # breaks closer than a fraction of a span share one knot line (two would make a span
    # too short to fit anything in, and a second derivative there that ruins the conditioning)
    bu = _merge_close(brk[:, 0], BREAK_MERGE * ext[0] / cells0[0])
    bv = _merge_close(brk[:, 1], BREAK_MERGE * ext[1] / cells0[1])
    # a break on a side of an unpadded box (BOX_SIDE_TOL) is the surface's own end there
    side = BOX_SIDE_TOL * size
    bu = bu[(bu > lo[0] + side) & (bu < hi[0] - side)]
    bv = bv[(bv > lo[1] + side) & (bv < hi[1] - side)]
    k = opts.degree
    t_start = (knot_vector(_with_breaks(lo[0], hi[0], int(cells0[0]), bu), k, bu),
               knot_vector(_with_breaks(lo[1], hi[1], int(cells0[1]), bv), k, bv))
    allN = np.vstack((d.chk_N, d.bnd_N))
    g1 = np.isfinite(d.bnd_N).all(1)
    g2 = np.zeros(len(bnd_uv), bool) if d.bnd_W is None else np.isfinite(d.bnd_W).all((1, 2)) & g1
    # the curvature scale the G2 rows are weighed by: the data's largest curvature plus 1/size
    W2 = np.zeros((0, 3, 3)) if d.bnd_W is None else np.asarray(d.bnd_W, float)[g2]
    kappa = (float(np.abs(np.linalg.eigvalsh(W2)).max()) if g2.any() else 0.0) + 1.0 / size
    tri = (bool(g2.sum() >= TRI_SHARE * max(int(g1.sum()), 1) and g2.any())
           if opts.triharmonic is None else bool(opts.triharmonic))
    along = (np.zeros(len(bnd_uv), bool) if d.bnd_T is None or d.bnd_tau is None or ALONG <= 0
             else np.isfinite(d.bnd_T).all(1) & np.isfinite(d.bnd_tau).all(1))
    return _Setup(d, opts, c0, ext, sigma_i, w_gap, w_ang, g1, dist, area,
                  cells0, bu, bv, t_start, np.vstack((d.chk_uv, bnd_uv)), np.vstack((d.chk_X, d.bnd_X)),
                  allN, np.isfinite(allN).all(1), g2, kappa, W2, brk, tri, _stretch(bnd_uv, d.bnd_X)[g2],
                  along, _half_steps(bnd_uv) if along.any() else np.zeros(len(bnd_uv)), box)


def _box_fits(data: FitData) -> bool:
    """Whether a fit on the domain's own box is to be tried (BOX_SIDE_TOL): every
    boundary sample on a side of the box, and no curvature rows."""
    if data.bnd_W is not None and bool(np.isfinite(data.bnd_W).all((1, 2)).any()):
        return False
    lo, hi = _data_box(data)
    return bool(_on_box(data.bnd_uv, lo, hi, float(np.max(hi - lo))).all())


def _data_box(d: FitData) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (2,) the bounding box of the boundary samples and interior points."""
    lo, hi = d.bnd_uv.min(0), d.bnd_uv.max(0)
    if len(d.int_uv):
        lo, hi = np.minimum(lo, d.int_uv.min(0)), np.maximum(hi, d.int_uv.max(0))
    return lo, hi


def _on_box(uv: np.ndarray, lo: np.ndarray, hi: np.ndarray, size: float) -> np.ndarray:
    """(#p,) whether points uv (#p,2) lie on a side of the box [lo, hi] (within BOX_SIDE_TOL
    of the box's size)."""
    tol = BOX_SIDE_TOL * size
    return ((np.abs(uv - lo) <= tol) | (np.abs(uv - hi) <= tol)).any(axis=1)


def _local_span(t: np.ndarray, k: int, x: np.ndarray) -> np.ndarray:
    """(#x,) the length of the knot span of t (degree k) that holds each x."""
    u = np.unique(t[k:len(t) - k])
    i = np.clip(np.searchsorted(u, x, side="right") - 1, 0, len(u) - 2)
    return u[i + 1] - u[i]


def _half_steps(uv: np.ndarray) -> np.ndarray:
    """(#b,) half the mean domain step to the samples before and after each boundary
    sample (uv (#b,2), consecutive along the loops), leaving out steps longer than
    CORNER_STEP times the median (jumps between loops) and empty ones."""
    du = np.linalg.norm(np.diff(uv, axis=0), axis=1)
    med = float(np.median(du)) if len(du) else 0.0
    ok = (du > 0) & (du < CORNER_STEP * med)
    n = len(uv)
    tot, cnt = np.zeros(n), np.zeros(n)
    for side in (slice(0, n - 1), slice(1, n)):
        tot[side] += np.where(ok, du, 0.0)
        cnt[side] += ok
    return 0.5 * np.where(cnt > 0, tot / np.maximum(cnt, 1), med)


def _stretch(uv: np.ndarray, X: np.ndarray) -> np.ndarray:
    """(#b,) the ratio of the boundary samples' spacing in the model to their spacing in
    the domain at each sample (uv (#b,2), X (#b,3), consecutive along the loops): the
    geometric mean of the ratios over the steps before and after it, leaving out steps
    longer than CORNER_STEP times the median (jumps between loops) and empty ones."""
    du = np.linalg.norm(np.diff(uv, axis=0), axis=1)
    dX = np.linalg.norm(np.diff(X, axis=0), axis=1)
    ok = (du > 0) & (du < CORNER_STEP * np.median(du)) if len(du) else du > 0
    lr = np.where(ok, np.log(np.where(ok, dX, 1.0) / np.where(ok, du, 1.0)), 0.0)
    n = len(uv)
    tot, cnt = np.zeros(n), np.zeros(n)
    for side in (slice(0, n - 1), slice(1, n)):       # the step after, the step before
        tot[side] += lr
        cnt[side] += ok
    fallback = float(np.exp(lr[ok].mean())) if ok.any() else 1.0
    return np.where(cnt > 0, np.exp(tot / np.maximum(cnt, 1)), fallback)


def _turning_cells(d: FitData, ext: np.ndarray, cells0: np.ndarray, k: int) -> np.ndarray:
    """(2,) starting spans per axis: ``cells0`` or more along the short axis of a narrow
    domain (one with fewer than NARROW times CELLS spans) where the boundary's normals
    turn faster along it than TURN_PER_SPAN per span (see there).  The turning rate
    along an axis is the normals' angle over each pair of consecutive G1 samples per unit
    of their domain distance, over the steps that run mostly along the axis; steps
    longer than CORNER_STEP times the median (the jumps between loops) are left out,
    and the rate taken is the 90th percentile over the steps (a corner between faces
    at an angle is one step)."""
    uv, N = d.bnd_uv, d.bnd_N
    if len(uv) < 8:
        return cells0
    duv = np.diff(uv, axis=0)
    step = np.linalg.norm(duv, axis=1)
    ok = np.isfinite(N[:-1]).all(1) & np.isfinite(N[1:]).all(1) & (step > 0)
    if ok.sum() < 8:
        return cells0
    c = np.clip((N[:-1][ok] * N[1:][ok]).sum(1), -1.0, 1.0)
    ang, st = np.arccos(c), step[ok]
    med = np.median(st)
    keep = st < CORNER_STEP * med
    if keep.sum() < 8:
        return cells0
    rate = ang[keep] / st[keep]
    share = np.abs(duv[ok][keep]) / st[keep, None]
    out = cells0.copy()
    for a in (0, 1):
        along = share[:, a] > 0.5
        if along.sum() < 4 or cells0[a] >= NARROW * CELLS:
            continue
        need = int(np.ceil(ext[a] * np.percentile(rate[along], 90) / TURN_PER_SPAN))
        out[a] = max(out[a], need)
    budget = min(START_POLES, MAX_POLES)
    if np.prod(out + k) > budget:                # scale the increase back to the budget
        f = np.sqrt(budget / np.prod(out + k))
        out = np.maximum(cells0, np.floor((out + k) * f).astype(int) - k)
    return out


@functools.lru_cache(maxsize=8)
def _split_points(level: int) -> np.ndarray:
    """(4^level, 2) barycentric coordinates (along the triangle's second and third corners
    from its first) of the centroids of the 4^level triangles of its regular split."""
    n = 2 ** level
    up = [((i + 1 / 3) / n, (j + 1 / 3) / n) for i in range(n) for j in range(n - i)]
    down = [((i + 2 / 3) / n, (j + 2 / 3) / n) for i in range(n) for j in range(n - 1 - i)]
    return np.array(up + down)


def _quadrature(st: _Setup, tu: np.ndarray, tv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The fairness energy's quadrature for the knots (tu, tv): (uv (#p,2), weights (#p,),
    the reference's second derivatives there (3, #p, 3) or None).  The data's centroid
    rule (FitData.quad_uv, quad_w), with each triangle (FitData.quad_tri) split into 4^l
    (l <= QUAD_MAX_SPLIT) until its pieces are at most 1 / QUAD_PER_SPAN of the knot
    spans at it in u and in v (the refinement's spans: a break's knot line, which may lie
    close to another, is left out); the centroids alone for the triharmonic energy (see
    QUAD_PER_SPAN)."""
    d = st.data
    assert d.quad_uv is not None and d.quad_w is not None
    if d.quad_tri is None or QUAD_MAX_SPLIT <= 0 or st.tri:
        return d.quad_uv, d.quad_w, d.quad_ref
    k = st.opts.degree
    c, T = d.quad_uv, d.quad_tri
    extent = np.ptp(T, axis=1)                                  # (#t, 2)

    def span(t: np.ndarray, breaks: np.ndarray, x: np.ndarray) -> np.ndarray:
        # the refinement's spans: a break's knot line (which may lie close to a knot) is
        # left out, the triangles across it keep their centroid
        u = np.unique(t)
        u = np.concatenate(([u[0]], u[1:-1][~np.isin(u[1:-1], breaks)], [u[-1]]))
        return _local_span(np.concatenate(([u[0]] * k, u, [u[-1]] * k)), k, x)
    ratio = np.maximum(extent[:, 0] / span(tu, st.bu, c[:, 0]), extent[:, 1] / span(tv, st.bv, c[:, 1]))
    level = np.clip(np.ceil(np.log2(np.maximum(QUAD_PER_SPAN * ratio, 1.0))), 0, QUAD_MAX_SPLIT).astype(int)
    if not level.any():
        return d.quad_uv, d.quad_w, d.quad_ref
    qref = d.quad_ref
    uv, w, ref, split = [c[level == 0]], [d.quad_w[level == 0]], [], []
    if qref is not None:
        ref.append(qref[:, level == 0])
    for lv in range(1, int(level.max()) + 1):
        i = np.flatnonzero(level == lv)
        if not len(i):
            continue
        b = _split_points(lv)
        A, E1, E2 = T[i, 0], T[i, 1] - T[i, 0], T[i, 2] - T[i, 0]
        P = (A[None] + b[:, 0, None, None] * E1[None] + b[:, 1, None, None] * E2[None]).reshape(-1, 2)
        uv.append(P)
        w.append(np.tile(d.quad_w[i] / len(b), len(b)))
        split.append((P, np.tile(i, len(b))))
    if qref is not None:
        for P, ti in split:
            ref.append(d.quad_ref_at(P) if d.quad_ref_at is not None else qref[:, ti])
    return np.vstack(uv), np.concatenate(w), (np.concatenate(ref, axis=1) if qref is not None else None)


def _fairness_rows(S: Surface, st: _Setup, h: float) -> tuple[Local, np.ndarray, np.ndarray | None]:
    """The rows whose squared residuals sum to the fairness energy over the domain (see
    DOMAIN_ENERGY) at knot span h (its weight: a curvature of 1/size over the domain costs
    like the interior's sigma), as (the quadrature points' basis, V (#q, #r, (k+1)^2) the
    rows' values at each point (see :meth:`Local.gram`), r (#q, #r, 3) their right-hand
    sides or None without a reference surface (FitData.quad_ref), whose second
    derivatives they hold).  Across a narrow domain the second (triharmonic: third)
    derivatives are weighed as if it were stretched (:func:`_narrow_scales`), a factor
    a_u or a_v per derivative in u or v."""
    d = st.data
    quv, qw, ref = _quadrature(st, S.tu, S.tv)
    we = st.opts.fairness * ENERGY * np.sqrt(len(d.int_uv) / st.area) * (2 * h) ** 2 / st.sigma_i
    w = np.sqrt(qw) * we
    au, av = _narrow_scales(st)
    if st.tri:      # the triharmonic energy: third derivatives, weighted one span (2h) more
        loc = S.local(quv, [(3, 0), (2, 1), (1, 2), (0, 3)])
        w3 = w * (TRI_ENERGY / ENERGY) * 2 * h
        c3 = np.sqrt(3.0)
        s3 = (w3 * au ** 3, c3 * w3 * au * au * av, c3 * w3 * au * av * av, w3 * av ** 3)   # uuu, uuv, uvv, vvv
        return loc, np.stack([si[:, None] * v for si, v in zip(s3, loc.vals)], 1), None
    loc = S.local(quv, [(2, 0), (1, 1), (0, 2)])
    s = (w * au * au, w * au * av, w * av * av)          # per second derivative uu, uv, vv
    Suu, Suv, Svv = (si[:, None] * v for si, v in zip(s, loc.vals))
    if DOMAIN_ENERGY == "laplacian":
        r = None if ref is None else (s[0][:, None] * ref[0] + s[2][:, None] * ref[2])[:, None, :]
        return loc, (Suu + Svv)[:, None, :], r
    # thin plate: no harmonic wiggle goes free
    c2 = np.sqrt(2.0)
    V = np.stack((Suu, c2 * Suv, Svv), 1)
    if ref is None:
        return loc, V, None
    return loc, V, np.stack((s[0][:, None] * ref[0], c2 * s[1][:, None] * ref[1], s[2][:, None] * ref[2]), 1)


def _narrow_scales(st: _Setup) -> tuple[float, float]:
    """(a_u, a_v): the fairness energy (thin-plate or triharmonic) is taken as if the
    domain were stretched by 1/a along each direction, a = min(1, hs / (NARROW_SPAN h))^2
    with hs that direction's starting span and h their geometric mean: 1 unless the
    starting spans across the domain are far shorter than along it (see NARROW_SPAN)."""
    if NARROW_SPAN <= 0:
        return 1.0, 1.0
    hs = st.ext / np.maximum(st.cells0, 1)
    a = np.minimum(1.0, hs / (NARROW_SPAN * np.sqrt(float(np.prod(hs))))) ** 2
    return float(a[0]), float(a[1])


def _crease_penalty(S: Surface, st: _Setup, h0: float) -> sp.csr_matrix | None:
    """The normal equations' part (n, n) of a penalty on the jump of the second derivative across the knot lines through
    the breaks (multiplicity degree - 1, so the surface may crease along them): the data
    need the crease only at the breaks, where the boundary's curvature jumps, and along
    the boundary beside them, where the fill's curvature turns from one side's to the
    other's; anywhere else a crease is a flaw: inside the domain a kink in reflection
    lines, and along the boundary far from a break a curl where the knot line runs
    beside an edge (the break at a shallow corner of the mouse's back group puts one 0.1
    from its bottom edge; free near the whole boundary, the fill curled along that edge,
    mean curvature 38 against its neighbours' 0 to 0.25).  The jump [S_uu] across
    u = u_b (and [S_vv] across v = v_b) is held at points along the line over the
    domain, with weight min(1, d / (CREASE_FREE h0))^2 at distance d from the nearest
    break or boundary sample within CREASE_REACH h0 of a break, h0 the starting knot
    span; its scale: a jump of 1/h0^2 costs like a point off the interior data by
    CREASE x sigma_i."""
    d = st.data
    pts, which, wts = [], [], []
    size = float(np.max(st.ext))
    lo, hi = _data_box(d)
    spacing = np.sqrt(st.area / max(len(d.int_uv), 1))
    free = d.bnd_uv[::4]         # where a crease may go free: the breaks, and the boundary beside them
    free = np.vstack((st.brk, free[_nearest_distance(free, st.brk) < CREASE_REACH * h0]))
    for axis, lines in ((0, st.bu), (1, st.bv)):
        other = 1 - axis
        for c in lines:
            t = np.arange(lo[other], hi[other], 0.5 * spacing)
            P = np.empty((len(t), 2))
            P[:, axis], P[:, other] = c, t
            if len(d.int_uv):       # over the domain: near its interior mesh vertices
                P = P[_nearest_distance(P, _near_line(d.int_uv, axis, c, 1.5 * spacing)) < 1.5 * spacing]
            if not len(P):
                continue
            # the weight needs the distances only up to CREASE_FREE h0
            dist = _nearest_distance(P, _near_line(free, axis, c, CREASE_FREE * h0))
            pts.append(P)
            which.append(np.full(len(P), axis))
            wts.append(np.minimum(1.0, dist / (CREASE_FREE * h0)) ** 2)
    if not pts:
        return None
    P, ax, w = np.vstack(pts), np.concatenate(which), np.concatenate(wts)
    eps = 1e-9 * size
    rows = []
    for a in (0, 1):
        sel = ax == a
        if not sel.any():
            continue
        shift = np.zeros(2)
        shift[a] = eps
        order = (2, 0) if a == 0 else (0, 2)
        J = (S.design(P[sel] + shift, *order) - S.design(P[sel] - shift, *order)).tocsr()
        # only the k + 1 basis functions through the whole break jump; the others'
        # differences are the shift's round-off, and would widen the normal equations' band
        big = np.maximum.reduceat(np.abs(J.data), J.indptr[:-1]) if J.nnz else np.zeros(0)
        J.data[np.abs(J.data) < 1e-6 * np.repeat(big, np.diff(J.indptr))] = 0.0
        J.eliminate_zeros()
        rows.append(sp.diags(w[sel] * np.sqrt(0.5 * spacing)) @ J)
    Jm = sp.vstack(rows).tocsr()
    scale = CREASE * h0 ** 2 / st.sigma_i / np.sqrt(h0)
    return ((scale ** 2) * (Jm.T @ Jm)).tocsr()


def _assemble(st: _Setup, tu: np.ndarray, tv: np.ndarray, r: int) -> dict:
    """The margin-free pieces of the normal equations for one pair of knot vectors after
    r refinements (the second margin pair reuses them), and the designs of the points
    the fit is judged at.  Every product of rows with themselves is formed per knot
    cell (:meth:`Local.gram`)."""
    d, k = st.data, st.opts.degree
    nu, nv = len(tu) - k - 1, len(tv) - k - 1
    # the weights' length scale: the starting spans' geometric mean (a narrow domain's
    # short ones alone would starve the fairness), halved with every refinement (not the
    # shortest span, which a break may make arbitrarily short)
    h = float(np.sqrt(st.ext[0] / st.cells0[0] * st.ext[1] / st.cells0[1])) / 2 ** r
    S = Surface(tu, tv, k, np.zeros((nu, nv, 3)))
    lb = S.local(d.bnd_uv, [(0, 0), (1, 0), (0, 1)])
    B, Bu, Bv = lb.vals
    wi = np.minimum(1.0, st.dist / (TAPER * h * 2 ** r)) ** 2 / st.sigma_i     # h * 2**r = h0
    if st.tri:
        wi = TRI_DATA * wi
    li = S.local(d.int_uv, [(0, 0)])
    Vi = wi[:, None] * li.vals[0]
    DtD = _thin_plate_offset(S)
    # fairness weight: a curvature of 1/size over the box costs like sigma_i
    ws = FAIR * np.sqrt(len(d.int_uv) / st.area) * (2 * h) ** 2 / st.sigma_i
    rhs_f = li.scatter(Vi[:, None, :], (d.int_X * wi[:, None])[:, None, :])
    Gf = li.gram(Vi[:, None, :]) + Banded(DtD * ws ** 2)
    if d.quad_uv is not None and ENERGY > 0:
        lq, Vq, rq = _fairness_rows(S, st, h)
        Gf = Gf + lq.gram(Vq)
        if rq is not None:
            rhs_f = rhs_f + lq.scatter(Vq, rq)
    if len(st.brk) and CREASE > 0:
        Jc = _crease_penalty(S, st, h * 2 ** r)
        if Jc is not None:
            Oc, rest = _csr_offset(Jc, (nu, nv), k)
            Gf = Gf + Banded(Oc, rest)
    # coupling of the tangent-plane rows N . S_u = 0, N . S_v = 0 (before their weight)
    g1 = st.g1
    C = lb.gram(np.stack((Bu[g1], Bv[g1]), 1), N=d.bnd_N[g1], sel=g1)
    E = S.designs(st.pts, [(0, 0), (1, 0), (0, 1)])
    BtB, BtX = lb.gram(B[:, None, :]), lb.scatter(B[:, None, :], d.bnd_X[:, None, :])
    Ca, Xa = None, None
    if st.along.any():      # the derivative along the boundary (ALONG), weighed as positions half a step away
        a = st.along
        assert d.bnd_T is not None and d.bnd_tau is not None
        T = d.bnd_T[a]
        speed = np.linalg.norm(T, axis=1)
        w = ALONG * st.step[a]
        # where the samples lie farther apart than the knot spans, the surface between
        # them is free whatever its derivatives at them: rows weighed by (span / step)^2
        # there (at full weight, 30 samples round a disc on 60 spans each way left its
        # check points 2e-2 off instead of 5e-4)
        span = np.minimum(_local_span(tu, k, d.bnd_uv[a, 0]), _local_span(tv, k, d.bnd_uv[a, 1]))
        w = w * np.minimum(1.0, span / np.maximum(2.0 * st.step[a], 1e-300)) ** 2
        Vt = (w[:, None] * (d.bnd_tau[a, :1] * Bu[a] + d.bnd_tau[a, 1:] * Bv[a]))[:, None, :]
        la = Local(lb.fu[a], lb.fv[a], lb.k, lb.shape, [Vt[:, 0]])
        t_hat = T / speed[:, None]
        # along the curve (its pace) and across it in the tangent plane (its direction);
        # along the normal only where no tangent plane is imposed
        Nb = d.bnd_N[a]
        has_n = np.isfinite(Nb).all(1)
        ref = np.where(has_n[:, None], np.nan_to_num(Nb), np.eye(3)[np.argmin(np.abs(t_hat), axis=1)])
        b_hat = np.cross(ref, t_hat)
        b_hat /= np.maximum(np.linalg.norm(b_hat, axis=1, keepdims=True), 1e-300)
        Ca = la.gram(Vt, N=t_hat) + la.gram(Vt, N=b_hat)
        if not has_n.all():
            n_hat = np.cross(t_hat, b_hat)
            Ca = Ca + la.gram(Vt * (~has_n)[:, None, None], N=n_hat)
        Xa = la.scatter(Vt, (t_hat * (w * speed)[:, None])[:, None, :])
    out = dict(S=S, h=h, BtB=BtB, BtX=BtX, Ca=Ca, Xa=Xa,
               Gf=Gf, rhs_f=rhs_f, C=C,
               E0=E[0], Eu=E[1][st.good], Ev=E[2][st.good])
    if st.g2.any():
        l2 = S.local(d.bnd_uv[st.g2], [(2, 0), (0, 2), (1, 0), (0, 1)])
        L2 = l2.vals[0] + l2.vals[1]
        out.update(T2=_normal_rows(l2.csr(L2), d.bnd_N[st.g2]), L2=(l2, L2), Bu2=l2.csr(l2.vals[2]),
                   Bv2=l2.csr(l2.vals[3]))
    return out


def _curvature_rows(st: _Setup, A: dict, K: Banded, rhs: np.ndarray,
                    start: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """The solution x (n, 3) of K x = rhs with the G2 rows (see FitData.bnd_W) added:
    solves of one factorisation, the rows' right-hand side II(S_u, S_u) + II(S_v, S_v)
    from the previous solve, the first from ``start`` = (Su, Sv) (#g2, 3) of a surface
    close by (the previous refinement's; G2_ROUNDS solves), or without one from the
    boundary's stretch (G2_ROUNDS + 1 solves): a map that stretches the domain by
    lambda in every direction at a sample (|S_u| = |S_v| = lambda, S_u . S_v = 0) has
    II(S_u, S_u) + II(S_v, S_v) = lambda^2 trace(W), and lambda is the ratio of the
    samples' spacings in the model and in the domain there (st.stretch).  The first
    solve has the surface's first derivatives nearly right whatever its curvature
    rows say (positions and tangent planes hold them), so the next has the rows
    right; a G1 fit to start from cost a factorisation as large.  Each row is scaled
    by 1 / (|S_u|^2 + |S_v|^2) of the start."""
    W = st.W2
    if start is None:
        lam2 = st.stretch ** 2
        scale = 2.0 * lam2
        c = lam2 * np.trace(W, axis1=1, axis2=2)
        rounds = G2_ROUNDS + 1
    else:
        Su, Sv = start
        scale = (Su * Su).sum(1) + (Sv * Sv).sum(1)
        c = np.einsum("ij,ijk,ik->i", Su, W, Su) + np.einsum("ij,ijk,ik->i", Sv, W, Sv)
        rounds = G2_ROUNDS
    w2 = 1.0 / (G2_MARGIN * CURVATURE_TOL * st.kappa * scale) ** 2
    T2 = A["T2"]
    l2, L2 = A["L2"]
    solve = _factor(K + l2.gram(np.sqrt(w2)[:, None, None] * L2[:, None, :], N=st.data.bnd_N[st.g2]))
    x = solve(rhs.ravel() + T2.T @ (w2 * c))
    for _ in range(rounds - 1):
        Su, Sv = A["Bu2"] @ x, A["Bv2"] @ x
        c = np.einsum("ij,ijk,ik->i", Su, W, Su) + np.einsum("ij,ijk,ik->i", Sv, W, Sv)
        x = solve(rhs.ravel() + T2.T @ (w2 * c))
    return x


def _measure(st: _Setup, A: dict, S: Surface) -> tuple[np.ndarray, np.ndarray]:
    """(gaps, angles in degrees) of S at the check points and the fitted samples."""
    P = S.P.reshape(-1, 3)
    gaps = np.linalg.norm(A["E0"] @ P - st.ptX, axis=1)
    angs = np.zeros(len(st.pts))
    if st.good.any():
        nrm = np.cross(A["Eu"] @ P, A["Ev"] @ P)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        c = (nrm * st.allN[st.good]).sum(1)            # signed: a fold is an error
        angs[st.good] = np.degrees(np.arccos(np.clip(c, -1, 1)))
    return gaps, angs


def _curvature_errors(st: _Setup, A: dict, x: np.ndarray) -> np.ndarray:
    """(#g2,) the G2 samples' curvature errors of the fit x (n, 3), as FitReport.curvature."""
    W = st.W2
    Su, Sv = A["Bu2"] @ x, A["Bv2"] @ x
    c = np.einsum("ij,ijk,ik->i", Su, W, Su) + np.einsum("ij,ijk,ik->i", Sv, W, Sv)
    scale = 0.5 * ((Su * Su).sum(1) + (Sv * Sv).sum(1))
    return np.abs(A["T2"] @ x.ravel() - c) / scale / st.kappa


def _refine(st: _Setup, margins: tuple[float, float], cache: dict, best: tuple | None) -> tuple:
    """Fit with one pair of margins, refining the knots locally until the fit is good
    enough or refining stops helping; returns the best (score, surface, report, the other
    figure) so far (see TIE)."""
    k, opts = st.opts.degree, st.opts
    pos_margin, ang_margin = margins
    tu, tv = st.t_start
    prev, prev2 = np.inf, np.inf
    near: Surface | None = None
    for r in range(opts.max_refinements + max(EXTRA_ROUNDS, CONVERGING_ROUNDS) + 1):
        key = (tu.tobytes(), tv.tobytes(), r)
        if key not in cache:
            cache[key] = _assemble(st, tu, tv, r)
        A = cache[key]
        wp, wa = 1.0 / (pos_margin * st.w_gap) ** 2, 1.0 / (ang_margin * st.w_ang) ** 2
        rhs = A["BtX"] * wp + A["rhs_f"]
        K = (A["BtB"] * wp + A["Gf"]).kron3() + A["C"] * wa
        if A["Ca"] is not None:
            K = K + A["Ca"] * wp
            rhs = rhs + A["Xa"] * wp
        if not st.g2.any():
            x = _solve(K, rhs, A["S"].P.shape[:2])
        else:
            start = None          # the boundary's own stretch starts the curvature rows
            if near is not None:  # the previous refinement's surface does
                uv2 = st.data.bnd_uv[st.g2]
                start = near(uv2, 1, 0), near(uv2, 0, 1)
            x = _curvature_rows(st, A, K, rhs, start)
        S = Surface(tu, tv, k, np.asarray(x).reshape(A["S"].P.shape))
        gaps, angs = _measure(st, A, S)
        curv = _curvature_errors(st, A, x) if st.g2.any() else np.zeros(0)
        rep = FitReport(float(gaps.max()), float(angs.max()), (len(np.unique(tu)) - 1, len(np.unique(tv)) - 1), r,
                        float(curv.max()) if len(curv) else 0.0)
        score = max(rep.gap / opts.gap_tol, rep.angle_deg / opts.angle_tol_deg, rep.curvature / CURVATURE_TOL)
        # the other figure decides between fits whose worst one ties (within TIE): a
        # corner's angle that no fit can lower must not keep a fit with the larger gap
        other = min(rep.gap / opts.gap_tol, rep.angle_deg / opts.angle_tol_deg)
        if best is None or score < best[0] * (1.0 - TIE) or (score <= best[0] * (1.0 + TIE) and other < best[3]):
            best = (score, S, rep, other)
        if score <= GOOD_ENOUGH or score >= prev:    # good, or refining stopped helping
            break
        if r >= opts.max_refinements:
            # the rate over the last two rounds where there were two (one round's wavers)
            rate = prev / score if not np.isfinite(prev2) else math.sqrt(prev2 / score)
            left = opts.max_refinements + CONVERGING_ROUNDS - r
            converging = (st.box and bool(np.isfinite(prev)) and rate >= CONVERGING
                          and math.log(max(score, 1.0)) <= left * math.log(rate))
            near_miss = (score <= NEAR_MISS and S.P.shape[0] * S.P.shape[1] <= EXTRA_POLES
                         and r < opts.max_refinements + EXTRA_ROUNDS)
            if not (converging or near_miss):
                break                   # the extra rounds: near misses on small grids, fast converging fits
        prev2, prev, near = prev, score, S
        bad = (gaps > REFINE_AT * opts.gap_tol) | (angs > REFINE_AT * opts.angle_tol_deg)
        where = st.pts[bad]
        if len(curv):
            where = np.vstack((where, st.data.bnd_uv[st.g2][curv > REFINE_AT * CURVATURE_TOL]))
        # local refinement: halve the knot spans that hold bad points; a point on a side
        # of the box halves only the spans along it (BOX_SIDE_TOL)
        tol = BOX_SIDE_TOL * float(st.ext.max())
        on_v = (np.abs(where[:, 1] - tv[0]) <= tol) | (np.abs(where[:, 1] - tv[-1]) <= tol)
        on_u = (np.abs(where[:, 0] - tu[0]) <= tol) | (np.abs(where[:, 0] - tu[-1]) <= tol)
        tu_next = _split_spans(tu, where[~on_u | on_v, 0], k, st.bu, 0.5 * A["h"])
        tv_next = _split_spans(tv, where[~on_v | on_u, 1], k, st.bv, 0.5 * A["h"])
        if (len(tu_next) - k - 1) * (len(tv_next) - k - 1) > MAX_POLES:
            break
        tu, tv = tu_next, tv_next
    assert best is not None
    return best


def fit_surface(data: FitData, opts: FitOptions) -> tuple[Surface, FitReport]:
    """Fit the patch surface (see the module docstring) to ``data`` as ``opts`` say.

    Returns:
        (surface, report) of the best fit found over MARGINS and the refinements, then
        (a near miss) at ALT_DEGREE, with the rows along the boundary (ALONG) throughout:
        for a rectangle domain on its own box (BOX_SIDE_TOL), kept if it meets the
        tolerances, else searched so on the padded box as any other domain.
    """
    if _box_fits(data):
        best, c0 = _search(data, opts, box=True)
        if best[0] <= 1.0:
            return _shifted(best, c0)
    best, c0 = _search(data, opts, box=False)
    return _shifted(best, c0)


def _shifted(best: tuple, c0: np.ndarray) -> tuple[Surface, FitReport]:
    """The surface and report of a search's best fit, its poles shifted back by the
    data's offset c0."""
    S, rep = best[1], best[2]
    S.P = S.P + c0                           # B-splines reproduce constants: shift the poles back
    return S, rep


def _search(data: FitData, opts: FitOptions, box: bool) -> tuple[tuple, np.ndarray]:
    """The best fit (score, surface, report, the other figure) over MARGINS and the
    refinements, then (a near miss) at ALT_DEGREE, all on the padded box or (``box``) the
    domain's own; and the data's offset c0 (the surface is fitted to the data less c0)."""
    st = _setup(data, opts, box)
    cache: dict = {}
    best = None
    for margins in MARGINS:
        if best is not None and not 1.0 < best[0] <= RETRY_BELOW:
            break
        best = _refine(st, margins, cache, best)
    assert best is not None
    rep = best[2]
    if (1.0 < best[0] <= RETRY_BELOW and opts.degree < ALT_DEGREE and rep.curvature <= CURVATURE_TOL
            and rep.gap / opts.gap_tol >= rep.angle_deg / opts.angle_tol_deg):
        # a near miss, worst in the gap: once more at the higher degree, same starting spans
        best = _refine(_setup(data, replace(opts, degree=ALT_DEGREE), box), MARGINS[0], {}, best)
    return best, st.c0
