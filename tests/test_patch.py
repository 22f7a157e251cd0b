"""Ribbon, BiharmonicPatch and its blending functions (the paper's own system)."""
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic.errors import FillError
from cq_biharmonic.patches.patch import BiharmonicPatch, Ribbon
from cq_biharmonic.patches.ribbonfiles import box_corner_ribbons, read_ribbons

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def vb():
    return BiharmonicPatch(DATA / "DoubleVB.gbs", resolution=1500)


@pytest.fixture(scope="module")
def three():
    return BiharmonicPatch(DATA / "threeloops.mlp", resolution=1500)


@pytest.fixture(scope="module")
def corner():
    return BiharmonicPatch([box_corner_ribbons(1.0)], resolution=1200)


# -- Ribbon ------------------------------------------------------------------------------

def test_ribbon_from_net_matches_file_rows():
    net = read_ribbons(DATA / "DoubleVB.gbs").loops[0][1]
    r = Ribbon.from_net(net)
    assert (r.s_degree, r.v_degree, r.h_degree) == (3, 1, 3)
    np.testing.assert_allclose(r.poles[:, 0], net.points[0])
    np.testing.assert_allclose(r.poles[:, 1], net.points[1])
    s = np.linspace(0, 1, 37)
    X, Rs, Rh = r.evaluate(s)
    np.testing.assert_allclose(X, net.boundary(s), atol=1e-9)
    # the cross derivative is h-degree x (row 1 - row 0), blended along s
    D = read_ribbons(DATA / "DoubleVB.gbs").loops[0][1]
    rows = RibbonNetRows(D)
    np.testing.assert_allclose(Rh, 3 * (rows(1, s) - rows(0, s)), atol=1e-9)
    # the basis maps agree with OCCT
    A0, As, Ah = r.maps(s)
    P = r.poles.reshape(-1, 3)
    np.testing.assert_allclose(A0 @ P, X, atol=1e-9)
    np.testing.assert_allclose(As @ P, Rs, atol=1e-7)
    np.testing.assert_allclose(Ah @ P, Rh, atol=1e-9)
    # corners: s = 0 and 1 are the ends of row 0
    np.testing.assert_allclose(X[[0, -1]], net.points[0][[0, -1]], atol=1e-12)


class RibbonNetRows:
    def __init__(self, net):
        self.net = net

    def __call__(self, row, s):
        from cq_biharmonic.core.fit import basis
        return basis(s, self.net.knots, self.net.s_degree) @ self.net.points[row]


def test_ribbon_from_occt_surfaces_rescales_parameters():
    from OCP.Geom import Geom_BezierSurface, Geom_BSplineSurface
    from OCP.gp import gp_Pnt

    from cq_biharmonic.occt.compat import array1_int, array1_real, array2_pnt
    poles = array2_pnt(1, 4, 1, 3)
    for i in range(4):
        for j in range(3):
            poles.SetValue(i + 1, j + 1, gp_Pnt(float(i), float(j), float(i * j) * 0.1))
    bez = Ribbon(Geom_BezierSurface(poles))
    assert (bez.s_degree, bez.v_degree, bez.h_degree) == (3, 2, 2)
    X, Rs, Rh = bez.evaluate(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(X[:, :2], [[0, 0], [1.5, 0], [3, 0]], atol=1e-12)
    np.testing.assert_allclose(Rh[1], [0, 2, 0.3], atol=1e-12)           # 2 (row1 - row0) at s = 1/2
    # a B-spline with knots on [2, 5] x [-1, 3]: s and h are rescaled to [0, 1]
    uk, um = array1_real(1, 2), array1_int(1, 2)
    vk, vm = array1_real(1, 2), array1_int(1, 2)
    for _a, (x, y) in enumerate(((2.0, 5.0),), 0):
        uk.SetValue(1, x); uk.SetValue(2, y)
    vk.SetValue(1, -1.0); vk.SetValue(2, 3.0)
    um.SetValue(1, 4); um.SetValue(2, 4); vm.SetValue(1, 3); vm.SetValue(2, 3)
    bs = Ribbon(Geom_BSplineSurface(poles, uk, vk, um, vm, 3, 2), h_degree=4)
    Xb, Rsb, Rhb = bs.evaluate(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(Xb, X, atol=1e-12)
    np.testing.assert_allclose(Rsb, Rs, atol=1e-12)
    np.testing.assert_allclose(Rhb, 2 * Rh, atol=1e-12)                 # h-degree 4 over V-degree 2
    A0, As, Ah = bs.maps(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(Ah @ bs.poles.reshape(-1, 3), Rhb, atol=1e-12)


def test_ribbon_rejects_bad_input():
    with pytest.raises(FillError, match="layers >= 2"):
        Ribbon.from_control_net(np.zeros((1, 4, 3)))
    with pytest.raises(FillError, match="knots"):
        Ribbon.from_control_net(np.zeros((2, 4, 3)), np.zeros(5), 3)
    with pytest.raises(FillError, match="Geom_BSplineSurface"):
        Ribbon(object())
    with pytest.raises(FillError, match="at least 3"):
        BiharmonicPatch([box_corner_ribbons()[:2]])


# -- BiharmonicPatch -----------------------------------------------------------------------

def test_patch_interpolates_the_ribbon_boundaries(vb):
    assert vb.vertices.shape == (len(vb.mesh.V), 3) and vb.triangles.shape[1] == 3
    cont = vb.continuity()
    assert len(cont) == 8 and [c.side for c in cont] == list(range(8))
    # the boundary is the ribbons' (up to the file's corner mismatch of 2e-5)
    assert max(c.gap for c in cont) < 3e-5
    # ribbon 1's boundary is matched at its samples by OCCT evaluation
    sd = [s for s in vb._sides if s.rib == 1][0]
    X = vb.loops[0][1].evaluate(sd.s)[0]
    np.testing.assert_allclose(vb.vertices[vb.boundary[sd.pos[1:-1]]], X[1:-1], atol=1e-9)


def test_patch_g1_on_the_mesh_converges():
    """The normal of the discrete solution (second-order gradient estimate at the
    boundary) approaches the ribbons' along every side as the mesh is refined."""
    means = []
    for res in (800, 3200):
        p = BiharmonicPatch(DATA / "patch-1.mgbs", resolution=res)
        c = p.continuity()
        means.append(np.array([x.angle_mean_deg for x in c]))
    assert np.all(means[1] < 0.7 * means[0])
    assert means[1].max() < 0.3


def test_multiply_connected_orientation(three):
    assert three._reversed == [False, True, True]
    assert three.domain.method == "project"
    assert len(three.mesh.loops) == 3
    assert max(c.gap for c in three.continuity()) < 1e-9
    # between the outer loop (z = 0) and the inner ones (z = 35)
    z = three.vertices[:, 2]
    assert z.min() > -0.5 and z.max() < 35.5       # biharmonic: no maximum principle, a slight undershoot
    same = BiharmonicPatch(DATA / "threeloops.mlp", resolution=1500, orient=[False, True, True])
    np.testing.assert_allclose(same.vertices, three.vertices, atol=1e-9)
    with pytest.raises(FillError, match="one flag per loop"):
        BiharmonicPatch(DATA / "threeloops.mlp", resolution=500, orient=[False, True])


def _flip(net):
    """The ribbon with its cross derivative on the other side (row 1 mirrored through row 0)."""
    from cq_biharmonic.patches.ribbonfiles import RibbonNet
    P = net.points.copy()
    P[1] = 2 * P[0] - P[1]
    return RibbonNet(P, net.knots, net.s_degree, net.h_degree)


def _backwards(net):
    """The same ribbon run from its end corner to its start corner (s -> 1 - s)."""
    from cq_biharmonic.patches.ribbonfiles import RibbonNet
    return RibbonNet(net.points[:, ::-1].copy(), 1.0 - net.knots[::-1], net.s_degree, net.h_degree)


def test_inner_loop_given_either_way_is_oriented():
    """threeloops' inner loops run the outer loop's way with ribbons pointing into the patch;
    given the other way round (sides in reverse order, each run backwards) they are the
    same loops, and orient='auto' makes the same patch of either."""
    lps = [list(lp) for lp in read_ribbons(DATA / "threeloops.mlp").loops]
    a = BiharmonicPatch(lps, resolution=600)
    b = BiharmonicPatch([lps[0], [_backwards(n) for n in lps[1][::-1]], lps[2]], resolution=600)
    assert a._reversed == [False, True, True] and b._reversed == [False, False, True]
    # the loop starts at another corner, so the meshes differ: compare what they discretise
    for p in (a, b):
        assert max(c.gap for c in p.continuity()) < 1e-9
    mean_z = [float(p.M.diagonal() @ p.vertices[:, 2] / p.M.diagonal().sum()) for p in (a, b)]
    assert abs(mean_z[0] - mean_z[1]) < 1e-3 * 35
    ang = [np.array([c.angle_mean_deg for c in p.continuity()]) for p in (a, b)]
    ang[1][4:8] = ang[1][4:8][::-1]                 # b's ribbon j of loop 1 is a's ribbon 3 - j
    assert np.abs(ang[0] - ang[1]).max() < 1.0                   # degrees, at this coarse mesh


@pytest.mark.parametrize("case, words", [
    ("inner into its hole", "inner loop 1 turns counter-clockwise"),
    ("inner reversed into its hole", "inner loop 1 turns counter-clockwise"),
    ("outer pointing out", "loop 0 (the outer loop) turns clockwise"),
    ("every ribbon pointing out", "loop 0 (the outer loop) turns clockwise"),
    ("one inner ribbon pointing out", "loop 1: the tangent planes of ribbons"),
    ("one outer ribbon pointing out", "loop 0: the tangent planes of ribbons 0 and 1"),
    ("one ribbon backwards", "loop 1: ribbon 0 does not start where ribbon 1 ends"),
    ("flags against the outer loop", "inner loop 1 is traversed against the outer loop"),
])
def test_wrongly_oriented_loops_are_refused(case, words):
    """Orientation faults that reversing a loop cannot mend are FillErrors naming the loop
    (unchecked, each made a patch: folded, or 70-180 degrees off its ribbons)."""
    o, i1, i2 = [list(lp) for lp in read_ribbons(DATA / "threeloops.mlp").loops]
    orient = "auto"
    loops = {
        "inner into its hole": [o, [_flip(n) for n in i1], i2],
        "inner reversed into its hole": [o, [_flip(_backwards(n)) for n in i1[::-1]], i2],
        "outer pointing out": [[_flip(n) for n in o], i1, i2],
        "every ribbon pointing out": [[_flip(n) for n in lp] for lp in (o, i1, i2)],
        "one inner ribbon pointing out": [o, [_flip(i1[0])] + i1[1:], i2],
        "one outer ribbon pointing out": [[_flip(o[0])] + o[1:], i1, i2],
        "one ribbon backwards": [o, [_backwards(i1[0])] + i1[1:], i2],
        "flags against the outer loop": [o, i1, i2],
    }[case]
    if case == "flags against the outer loop":
        orient = [False, False, True]
    with pytest.raises(FillError, match=words.replace("(", r"\(").replace(")", r"\)")):
        BiharmonicPatch(loops, resolution=500, orient=orient)


def _face_figures(face, ribbon, s):
    """Independent OCCT measurement along one ribbon at parameters s (#s,): per sample the
    distance from R(s, 0) to the face's surface (GeomAPI_ProjectPointOnSurf) and the angle
    (degrees) between the surface normal at the foot point (GeomLProp_SLProps) and the
    ribbon's R_s x R_h.  Returns (gaps (#s,), angles (#s,))."""
    from OCP.BRep import BRep_Tool
    from OCP.Extrema import Extrema_ExtAlgo
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.GeomLProp import GeomLProp_SLProps
    from OCP.gp import gp_Pnt

    from cq_biharmonic.occt.compat import static
    surf = static(BRep_Tool, "Surface")(face)
    X, Rs, Rh = ribbon.evaluate(s)
    nr = np.cross(Rs, Rh)
    nr /= np.linalg.norm(nr, axis=1, keepdims=True)
    gaps, angs = [], []
    # both of OCCT's extrema algorithms, set up once per surface: the gradient one now and
    # then stops short of the foot point (1e-3 off on a fine fit), the tree one is the
    # check on it; the nearer foot point is the projection
    projectors = []
    for algo in (Extrema_ExtAlgo.Extrema_ExtAlgo_Grad, Extrema_ExtAlgo.Extrema_ExtAlgo_Tree):
        pr = GeomAPI_ProjectPointOnSurf()
        pr.Init(surf, *surf.Bounds(), algo)
        projectors.append(pr)
    for x, n in zip(X, nr):
        found = []
        for pr in projectors:
            pr.Perform(gp_Pnt(*x))
            if pr.NbPoints():
                found.append((pr.LowerDistance(), pr.LowerDistanceParameters()))
        dist, (u, v) = min(found, key=lambda f: f[0])
        gaps.append(dist)
        pl = GeomLProp_SLProps(surf, u, v, 1, 1e-9)
        d = pl.Normal()
        angs.append(np.degrees(np.arccos(min(1.0, abs(n @ [d.X(), d.Y(), d.Z()])))))
    return np.array(gaps), np.array(angs)


def _model_size(loops) -> float:
    """Largest extent of the ribbons' boundaries (OCCT evaluation)."""
    X = np.vstack([r.evaluate(np.linspace(0, 1, 50))[0] for lp in loops for r in lp])
    return float(np.ptp(X, axis=0).max())


def _corner_mismatch(loops):
    """Per corner (ribbon i's end, ribbon i+1's start): (gap, normal angle in degrees,
    |II_i(t_i, t_i+1) - II_i+1(t_i+1, t_i)| times the model size), from the ribbons alone.

    II_i(a, b) = -(dn_i/dl) . b is the normal curvature term a ribbon prescribes along its
    side (n_i = unit R_s x R_h, l arc length; by finite differences).  A C2 surface has one
    symmetric second fundamental form at the corner, so it can match the tangent planes of
    both ribbons to first order there only if the two values agree (twist compatibility)."""
    size = _model_size(loops)
    out = []

    def frame(r, s0, eps=1e-6):
        s = np.clip([s0 - eps, s0, s0 + eps], 0.0, 1.0)
        X, Rs, Rh = r.evaluate(np.array(s))
        n = np.cross(Rs, Rh)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return X[1], n[1], (n[2] - n[0]) / np.linalg.norm(X[2] - X[0]), Rs[1] / np.linalg.norm(Rs[1])

    for lp in loops:
        for a, b in zip(lp, lp[1:] + lp[:1]):
            xa, na, dna, ta = frame(a, 1.0)
            xb, nb, dnb, tb = frame(b, 0.0)
            ang = np.degrees(np.arccos(min(1.0, abs(na @ nb))))
            out.append((float(np.linalg.norm(xa - xb)), float(ang), float(abs(dna @ tb - dnb @ ta) * size)))
    return out


#: The product's bars along every side (DESIGN.md): a gap of 1e-6 on a ~10-unit model
#: (GAP_REL of the model size) and a normal angle of 0.01 degrees.
GAP_REL, ANGLE_DEG = 1e-7, 0.01


def _edge_pcurve_gap(face) -> float:
    """Largest distance, over the face's edges at 50 parameters each, between the edge's 3D
    curve and the face's surface at the edge's pcurve (what sewing and BRepCheck rely on)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_EDGE

    from cq_biharmonic.occt.compat import shapes
    fs = BRepAdaptor_Surface(face)
    worst = 0.0
    for e in shapes(face, TopAbs_EDGE):
        c3, c2 = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, face)
        for t in np.linspace(c3.FirstParameter(), c3.LastParameter(), 50):
            p = c2.Value(float(t))
            worst = max(worst, c3.Value(float(t)).Distance(fs.Value(p.X(), p.Y())))
    return worst


def _assert_bars(face, rep, loops, s=np.linspace(0.0, 1.0, 81)):  # noqa: B008 (read only)
    from OCP.BRepCheck import BRepCheck_Analyzer
    assert BRepCheck_Analyzer(face).IsValid() and rep.valid
    size = _model_size(loops)
    for lp in loops:
        for r in lp:
            gap, ang = _face_figures(face, r, s)
            assert gap.max() <= GAP_REL * size and ang.max() <= ANGLE_DEG
    assert _edge_pcurve_gap(face) <= GAP_REL * size
    # the report's own figures (the pcurve's image, not the nearest point) are within them too
    assert max(c.gap for c in rep.sides) <= GAP_REL * size
    assert max(c.angle_deg for c in rep.sides) <= ANGLE_DEG


def test_to_face_vertex_blend(corner):
    """The box corner's three ribbons share their corners and tangent planes exactly and
    are twist compatible (cylinders meeting along generators), so the face meets the bars
    along every side, corners included."""
    for gap, ang, twist in _corner_mismatch(corner.loops):
        assert gap < 1e-12 and ang < 1e-5 and twist < 1e-6
    face, rep = corner.to_face()
    _assert_bars(face, rep, corner.loops)


def test_to_face_double_vertex_blend(vb):
    """DoubleVB.gbs: one corner is 2e-5 apart (5e-8 of the model size) and 1e-4 degrees off
    between its two ribbons; the data permit the bars, and the face meets them."""
    mism = _corner_mismatch(vb.loops)
    assert max(m[0] for m in mism) < 0.5 * GAP_REL * _model_size(vb.loops)
    assert max(m[1] for m in mism) < 1e-3 and max(m[2] for m in mism) < 1e-4
    face, rep = vb.to_face()
    _assert_bars(face, rep, vb.loops)


def test_to_face_multiply_connected(three):
    from OCP.TopAbs import TopAbs_WIRE

    from cq_biharmonic.occt.compat import shapes
    face, rep = three.to_face()
    assert len(shapes(face, TopAbs_WIRE)) == 3
    _assert_bars(face, rep, three.loops)


def test_to_face_developed_domain():
    """On a developed domain the pcurves are quintics through the domain points (no affine
    map from the ribbons to the domain exists): the bars hold there too."""
    p = BiharmonicPatch([box_corner_ribbons(1.0)], resolution=1200, domain="develop")
    assert p.domain.method == "develop" and p._affine is None
    face, rep = p.to_face()
    _assert_bars(face, rep, p.loops)


@pytest.mark.parametrize("name", ["Pocket.cgb", "Pocket6.gbp"])
def test_to_face_other_files(name):
    """The other ribbon files whose corners are compatible (positions, tangent planes and
    twists agree to 2e-5 of the model size): the bars along every side."""
    p = BiharmonicPatch(DATA / name, resolution=1500)
    assert max(m[2] for m in _corner_mismatch(p.loops)) < 1e-4
    face, rep = p.to_face()
    _assert_bars(face, rep, p.loops)


@pytest.mark.parametrize("resolution", [800, 3000])
def test_to_face_twist_incompatible_corners(resolution):
    """patch-1.mgbs: its ribbons agree in position and tangent plane at every corner but not
    in the twist: at two corners the normal curvature terms the two ribbons prescribe differ
    by 0.5-0.9 over the model size.  No C2 surface (a B-spline face is C2 inside its
    parameter box, and the corners are inside it) is exactly G1 with both ribbons there: its
    normal leaves one ribbon's or the other's linearly with the distance from the corner, up
    to about a knot span.  So the angle near those corners scales with the knot spans: from
    the fit's usual 26 starting spans it stays at 0.013-0.019 degrees, and the data permit
    the bar only with finer spans, which to_face tries when the first fit misses.  The bars
    then hold along every side, corners included."""
    p = BiharmonicPatch(DATA / "patch-1.mgbs", resolution=resolution)
    mism = _corner_mismatch(p.loops)
    assert all(m[0] < 1e-12 and m[1] < 1e-5 for m in mism)      # 1e-5 deg: arccos round-off
    assert sorted(m[2] for m in mism)[-2] > 0.5                   # two corners far from compatible
    face, rep = p.to_face()
    _assert_bars(face, rep, p.loops, np.linspace(0.0, 1.0, 101))


# -- blending functions ---------------------------------------------------------------------

@pytest.mark.parametrize("fx", ["vb", "three"])
def test_blending_reproduces_the_direct_solve(fx, request):
    """sum_c B_c P_c (basis maps, Kronecker deltas) equals the solve of u0, d0 evaluated by
    OCCT, to 1e-10 of the model size."""
    p = request.getfixturevalue(fx)
    B, P = p.blending_functions(), p.control_points()
    assert B.shape == (len(p.mesh.V), p.n_controls)
    size = np.ptp(p.vertices, axis=0).max()
    assert np.abs(B @ P - p.vertices).max() < 1e-10 * size
    assert np.abs(p.evaluate(P) - p.vertices).max() < 1e-10 * size


def test_partition_of_unity_and_negative_values(vb, three):
    for p in (vb, three):
        B = p.blending_functions()
        assert np.abs(B.sum(axis=1) - 1.0).max() < 1e-10
        assert B.min() < -1e-3            # biharmonic blending functions can be negative


def test_affine_invariance(vb):
    B, P = vb.blending_functions(), vb.control_points()
    A = np.array([[1.3, 0.2, -0.4], [0.1, 0.7, 0.3], [-0.2, 0.5, 1.1]])
    b = np.array([10.0, -3.0, 7.5])
    moved = vb.evaluate(P @ A.T + b)
    np.testing.assert_allclose(moved, vb.vertices @ A.T + b, atol=1e-9)
    np.testing.assert_allclose(B @ (P @ A.T + b), moved, atol=1e-9)


def test_only_the_first_two_rows_enter(vb):
    idx = vb.control_index()
    active = set(vb.active_controls().tolist())
    B = vb.blending_functions()
    for c, (_k, _j, _i, r) in enumerate(idx):
        assert (c in active) == (r < 2)
        if r >= 2:                        # the third row of DoubleVB's fourth ribbon
            assert not B[:, c].any()
    assert any(r == 2 for *_, r in idx)


def test_moving_a_control_point_does_not_refactorise(vb):
    lu = vb.solver._lu
    P = vb.control_points()
    c = vb.control_index().index((0, 2, 3, 1))     # a tangent control point of ribbon 2
    delta = np.array([0.0, 5.0, -8.0])
    fast = vb.moved(c, delta)
    P2 = P.copy()
    P2[c] += delta
    np.testing.assert_allclose(fast, vb.evaluate(P2), atol=1e-9)
    assert vb.solver._lu is lu
    # the patch moved where the blending function lives, and the boundary did not
    d = np.linalg.norm(fast - vb.vertices, axis=1)
    assert d[vb.boundary].max() < 1e-12 and d.max() > 0.1


def test_blended_patch_is_g1_with_moved_ribbons():
    """Moving the tangent control points of every ribbon (away from the corners, whose
    tangent planes two ribbons share): the blended patch is G1 with the moved ribbons
    along every side as far as the mesh resolves it (the normal angle falls as the mesh
    is refined), and its boundary is theirs."""
    means = []
    for res in (1500, 6000):
        p = BiharmonicPatch(DATA / "patch-1.mgbs", resolution=res)
        P = p.control_points().copy()
        rng = np.random.default_rng(3)
        for c, (_k, _j, i, r) in enumerate(p.control_index()):
            if i in (1, 2) and r == 1:
                P[c] += 0.2 * rng.standard_normal(3)
        U = p.blending_functions() @ P
        after = p.continuity(U, P)
        assert max(c.gap for c in after) < 1e-12
        means.append(np.array([c.angle_mean_deg for c in after]))
    assert np.all(means[1] < 0.6 * means[0])
    assert means[1].max() < 0.3 and max(c.angle_deg for c in after) < 2.5


def test_hermite_blending_columns(vb):
    H1 = vb.hermite_blending("H1", [0, 5])
    assert H1.shape == (len(vb.mesh.V), 2)
    assert np.abs(H1[vb.boundary]).max() == 0.0
