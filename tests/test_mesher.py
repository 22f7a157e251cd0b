"""The mesher selection (core.mesh.MESHER) and fills with the package's own "scipy" mesher.

test_core_mesh.py runs every mesh test with both meshers; here: the fill of sample holes
with the scipy mesher meets the product's bars, the selection itself, and that the
package works without Triangle (an optional dependency).
"""
import importlib.util
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from cq_biharmonic.core import mesh as mesh_module
from cq_biharmonic.core import refine as refine_module
from cq_biharmonic.core.mesh import triangulate
from cq_biharmonic.errors import FillError

HAVE_TRIANGLE = importlib.util.find_spec("triangle") is not None


def circle(n, r=1.0):
    t = 2 * np.pi * np.arange(n) / n
    return r * np.column_stack([np.cos(t), np.sin(t)])


# holes that take the mesh: one loop on a torus (its patch: cross="perpendicular", what
# "auto" is there), a hole across three kinds of face, and two loops on a sphere with the
# paper's patch (by default a sphere's or torus' hole is filled with that surface, without
# a mesh: core.analytic)
@pytest.mark.parametrize("name, opts", [("torus_hexagon", {"cross": "perpendicular"}), ("box_many_faces", {}),
                                        ("sphere_annulus", {"reference": "none"})])
def test_fill_with_the_scipy_mesher_meets_the_bars(name, opts, monkeypatch):
    pytest.importorskip("cadquery", reason="the samples are built with CadQuery (not installed here)")
    from cq_biharmonic import fill_holes
    from cq_biharmonic.app import samples

    calls = []
    real = refine_module.refine

    def spy(*args, **kwargs):
        calls.append(len(args[0]))
        return real(*args, **kwargs)

    monkeypatch.setattr(mesh_module, "MESHER", "scipy")
    monkeypatch.setattr(refine_module, "refine", spy)
    s = getattr(samples, name)()
    res = fill_holes(s.shell, s.holes, **opts)
    assert calls, "the fill did not use the scipy mesher"
    rep = res.report
    assert rep.max_gap <= 1e-6, rep
    assert rep.max_angle_deg <= 0.01, rep
    assert rep.ok and rep.valid and rep.closed, rep
    # the default resolution (1500 vertices) is met about as closely as with Triangle
    assert all(1300 <= h.mesh_vertices <= 1700 for h in res.holes), [h.mesh_vertices for h in res.holes]


@pytest.mark.skipif(not HAVE_TRIANGLE, reason="triangle not installed")
def test_default_is_triangle_where_installed(monkeypatch):
    monkeypatch.delenv("CQ_BIHARMONIC_MESHER", raising=False)
    code = "import cq_biharmonic.core.mesh as m; print(m.MESHER)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "triangle"
    # and it is Triangle's mesh, bit for bit
    loops = [circle(60)]
    a = triangulate(loops, max_area=0.01, mesher="triangle")
    monkeypatch.setattr(mesh_module, "MESHER", "triangle")
    b = triangulate(loops, max_area=0.01)
    assert np.array_equal(a.V, b.V) and np.array_equal(a.F, b.F)


def test_environment_variable_selects_the_mesher(monkeypatch):
    monkeypatch.setenv("CQ_BIHARMONIC_MESHER", "scipy")
    code = "import cq_biharmonic.core.mesh as m; print(m.MESHER)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "scipy"


def test_without_triangle_the_scipy_mesher_is_the_default():
    """With the package triangle made unimportable, the core meshes with "scipy", and asking
    for "triangle" says what to install."""
    code = textwrap.dedent("""
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name == "triangle" or name.startswith("triangle."):
                    raise ModuleNotFoundError("blocked: " + name)
                return None
        sys.meta_path.insert(0, Block())
        import numpy as np
        import cq_biharmonic.core.mesh as m
        from cq_biharmonic.errors import FillError
        t = 2 * np.pi * np.arange(40) / 40
        mesh = m.triangulate([np.column_stack([np.cos(t), np.sin(t)])], max_area=0.01)
        try:
            m.triangulate([np.column_stack([np.cos(t), np.sin(t)])], mesher="triangle")
        except FillError as e:
            err = str(e)
        print(m.MESHER, len(mesh.V) > 40, "triangle" in sys.modules, "pip install triangle" in err)
    """)
    env_clean = {k: v for k, v in __import__("os").environ.items() if k != "CQ_BIHARMONIC_MESHER"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env_clean)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["scipy", "True", "False", "True"]


def test_unknown_mesher_is_refused(monkeypatch):
    with pytest.raises(FillError, match="unknown mesher 'gmsh'"):
        triangulate([circle(20)], mesher="gmsh")
    monkeypatch.setattr(mesh_module, "MESHER", "nope")
    with pytest.raises(FillError, match="unknown mesher 'nope'"):
        triangulate([circle(20)])


def test_scipy_angle_bound_range():
    m = triangulate([circle(80)], max_area=0.003, min_angle=33.0, mesher="scipy")
    assert len(m.V) > 80
    with pytest.raises(FillError, match=r"min_angle must be in \[0, 33\]"):
        triangulate([circle(80)], min_angle=34.0, mesher="scipy")
