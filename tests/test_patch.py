"""Ribbon, BiharmonicPatch and its blending functions (the paper's own system)."""
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic.errors import FillError
from cq_biharmonic.patch import BiharmonicPatch, Ribbon, ribbons_from_file
from cq_biharmonic.ribbonfiles import box_corner_ribbons, read_ribbons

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
        from cq_biharmonic.fit import basis
        return basis(s, self.net.knots, self.net.s_degree) @ self.net.points[row]


def test_ribbon_from_occt_surfaces_rescales_parameters():
    from OCP.Geom import Geom_BezierSurface, Geom_BSplineSurface
    from OCP.gp import gp_Pnt
    from cq_biharmonic._ocp import array2_pnt, array1_real, array1_int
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
    for a, (x, y) in enumerate(((2.0, 5.0),), 0):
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


def _face_figures(face, ribbon, s, reversed_=False):
    """Independent OCCT measurement: distance from R(s, 0) to the face's surface and the
    angle between the surface normal there and the ribbon's R_s x R_h."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.GeomLProp import GeomLProp_SLProps
    from OCP.gp import gp_Pnt
    from cq_biharmonic._ocp import static
    surf = static(BRep_Tool, "Surface")(face)
    X, Rs, Rh = ribbon.evaluate(s)
    nr = np.cross(Rs, Rh)
    nr /= np.linalg.norm(nr, axis=1, keepdims=True)
    gaps, angs = [], []
    for x, n in zip(X, nr):
        pr = GeomAPI_ProjectPointOnSurf(gp_Pnt(*x), surf)
        gaps.append(pr.LowerDistance())
        u, v = pr.LowerDistanceParameters()
        pl = GeomLProp_SLProps(surf, u, v, 1, 1e-9)
        d = pl.Normal()
        angs.append(np.degrees(np.arccos(min(1.0, abs(n @ [d.X(), d.Y(), d.Z()])))))
    return max(gaps), max(angs)


def test_to_face_vertex_blend(corner):
    from OCP.BRepCheck import BRepCheck_Analyzer
    face, rep = corner.to_face()
    assert BRepCheck_Analyzer(face).IsValid() and rep.valid
    s = np.linspace(0.02, 0.98, 25)
    for c, r in zip(rep.sides, corner.loops[0]):
        gap, ang = _face_figures(face, r, s)
        assert gap < 2e-5 and ang < 0.05
        assert c.gap < 2e-5 and c.angle_deg < 0.05


def test_to_face_multiply_connected(three):
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_WIRE
    from cq_biharmonic._ocp import shapes
    face, rep = three.to_face()
    assert BRepCheck_Analyzer(face).IsValid()
    assert len(shapes(face, TopAbs_WIRE)) == 3
    s = np.linspace(0.05, 0.95, 10)
    for k, loop in enumerate(three.loops):
        for r in loop:
            gap, ang = _face_figures(face, r, s)
            assert gap < 2e-3 and ang < 0.1     # 1e-5 of the model size, 0.05 deg asked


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
    for c, (k, j, i, r) in enumerate(idx):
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
        for c, (k, j, i, r) in enumerate(p.control_index()):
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
