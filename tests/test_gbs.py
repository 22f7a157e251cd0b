"""GBS patches on the biharmonic patch's domain: convex partition of unity, G1 along the sides."""
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic.patches.gbs import GBSPatch
from cq_biharmonic.patches.patch import BiharmonicPatch

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("name", ["DoubleVB.gbs", "threeloops.mlp", "patch-1.mgbs", "Pocket6.gbp"])
def test_blending_functions_are_a_convex_partition_of_unity(name):
    g = GBSPatch(DATA / name, resolution=1000)
    B = g.blending_functions()
    assert B.min() >= 0.0
    assert np.abs(B.sum(axis=1) - 1.0).max() < 1e-12
    np.testing.assert_allclose(B @ g.base.control_points(), g.vertices, atol=1e-9)
    # it interpolates the ribbons' boundaries (up to the files' own corner mismatch)
    assert max(c.gap for c in g.continuity()) < 3e-5


def test_same_domain_as_the_biharmonic_patch():
    bp = BiharmonicPatch(DATA / "patch-1.mgbs", resolution=800)
    g = GBSPatch(bp)
    assert g.mesh is bp.mesh and g.triangles is bp.mesh.F
    # the biharmonic blending functions go negative, the GBS ones do not
    assert bp.blending_functions().min() < 0 <= g.blending_functions().min()


def test_affine_invariance():
    g = GBSPatch(DATA / "patch-1.mgbs", resolution=800)
    A = np.array([[0.9, 0.3, 0.0], [-0.2, 1.4, 0.1], [0.0, 0.2, 0.8]])
    b = np.array([1.0, 2.0, -3.0])
    np.testing.assert_allclose(g.evaluate(g.base.control_points() @ A.T + b), g.vertices @ A.T + b, atol=1e-12)


@pytest.mark.parametrize("name, bound", [("patch-1.mgbs", 0.15), ("DoubleVB.gbs", 1.2)])
def test_g1_along_every_side(name, bound):
    """The normal angle to the ribbons falls along every side as the mesh is refined."""
    means = []
    for res in (1500, 6000):
        g = GBSPatch(DATA / name, resolution=res)
        means.append(np.array([c.angle_mean_deg for c in g.continuity()]))
    assert np.all(means[1] < 0.7 * means[0])
    assert means[1].max() < bound


BOUND = {"DoubleVB.gbs": 1e-3, "threeloops.mlp": 1e-3, "patch-1.mgbs": 1e-3}


@pytest.mark.parametrize("name", ["DoubleVB.gbs", "threeloops.mlp", "patch-1.mgbs"])
def test_to_face_meets_the_bars_and_follows_the_gbs_points(name):
    """GBSPatch.to_face: the same fit as the biharmonic patch's (ribbons' boundaries and
    tangent planes imposed), to the GBS points: the face meets the product's bars along
    every side, measured by OCCT projection (tests/test_patch.py's independent
    measurement), and it follows the GBS points, not the biharmonic ones.  patch-1.mgbs'
    corners are not twist compatible (tests/test_patch.py): the bars need the finer
    second start there, as for the biharmonic face."""
    from test_patch import _assert_bars, _model_size
    bp = BiharmonicPatch(DATA / name, resolution=1500)
    g = GBSPatch(bp)
    face, rep = g.to_face()
    _assert_bars(face, rep, g.base.loops)
    # the face follows the GBS points in the interior, not the biharmonic ones (distances
    # to the face's surface by OCCT projection, at 150 interior vertices)
    from OCP.BRep import BRep_Tool
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt

    from cq_biharmonic.occt.compat import static
    S = static(BRep_Tool, "Surface")(face)
    inner = np.setdiff1d(np.arange(len(bp.mesh.V)), bp.boundary)[::10][:150]

    def dist(P):
        return np.array([GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), S).LowerDistance() for p in P])
    to_gbs, to_bih = dist(g.vertices[inner]), dist(bp.vertices[inner])
    size = _model_size(bp.loops)
    # measured (OCP 7.9): median 1.3e-4 (DoubleVB) and 1.7e-4 (threeloops) of the model
    # size from the GBS points, 4.7e-3 and 1.2e-2 from the biharmonic ones
    assert np.median(to_gbs) < BOUND[name] * size and np.median(to_gbs) < 0.5 * np.median(to_bih), \
        (np.median(to_gbs) / size, np.median(to_bih) / size)
