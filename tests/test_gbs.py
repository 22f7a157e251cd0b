"""GBS patches on the biharmonic patch's domain: convex partition of unity, G1 along the sides."""
from pathlib import Path

import numpy as np
import pytest

from cq_biharmonic.gbs import GBSPatch
from cq_biharmonic.patch import BiharmonicPatch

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
