"""The scripts in examples/: each runs as a user would run it (a subprocess, in an
empty folder) and its STEP output re-imports as one valid, closed solid whose
volume is the intact solid's within 1%.  Scripts whose library is missing skip
(CadQuery is absent in the build123d 0.13 environment).
"""
from __future__ import annotations

import importlib.util
import math
import runpy
import subprocess
import sys
from pathlib import Path

import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_EDGE, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer

from cq_biharmonic.occt.compat import static

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
VOLUME_RTOL = 0.01
BALL = 4.0 / 3.0 * math.pi * 10.0 ** 3
ROUNDED_BOX = 5.0 ** 3 + 6 * 5.0 ** 2 * 2.5 + 3 * 5.0 * math.pi * 2.5 ** 2 + 4.0 / 3.0 * math.pi * 2.5 ** 3


def _needs(module: str):
    return pytest.mark.skipif(importlib.util.find_spec(module) is None,
                              reason=f"{module} is not installed in this environment")


def _count(shape, kind) -> int:
    ex, n = TopExp_Explorer(shape, kind), 0
    while ex.More():
        n += 1
        ex.Next()
    return n


def _check_solid(path: Path, volume: float, rtol: float = VOLUME_RTOL):
    r = STEPControl_Reader()
    assert r.ReadFile(str(path)) == IFSelect_RetDone, f"{path} does not read back"
    r.TransferRoots()
    shape = r.OneShape()
    assert _count(shape, TopAbs_SOLID) == 1
    assert BRepCheck_Analyzer(shape).IsValid()
    fb = ShapeAnalysis_FreeBounds(shape)
    assert all(w.IsNull() or _count(w, TopAbs_EDGE) == 0 for w in (fb.GetClosedWires(), fb.GetOpenWires()))
    props = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(shape, props)
    assert props.Mass() == pytest.approx(volume, rel=rtol)


def _run(script: str, cwd: Path, *args) -> str:
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "closed, valid" in p.stdout
    return p.stdout


@_needs("cadquery")
def test_cadquery_box_corner(tmp_path):
    _run("cadquery_box_corner.py", tmp_path)
    _check_solid(tmp_path / "box_corner_filled.step", ROUNDED_BOX)
    if importlib.util.find_spec("matplotlib"):
        assert (tmp_path / "box_corner_filled.png").read_bytes()[:4] == b"\x89PNG"


@_needs("build123d")
def test_build123d_loft(tmp_path):
    out = tmp_path / "out"                          # the OUT_DIR argument, created by the script
    _run("build123d_loft.py", tmp_path, out)
    intact = runpy.run_path(str(EXAMPLES / "build123d_loft.py"))["lofted_body"]().volume
    _check_solid(out / "loft_filled.step", intact)


@_needs("build123d")
def test_sphere_annulus(tmp_path):
    stdout = _run("sphere_annulus.py", tmp_path)
    assert "   0    1    0" in stdout                 # hole 0 has a second loop
    _check_solid(tmp_path / "sphere_annulus_filled.step", BALL)


def test_step_in_out(tmp_path):
    stdout = _run("step_in_out.py", tmp_path)
    assert "2 hole(s) filled" in stdout
    _check_solid(tmp_path / "sphere_two_holes_filled.step", BALL)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["sphere_two_holes_filled.step"] + (["sphere_two_holes_filled.png"]
                                            if importlib.util.find_spec("matplotlib") else []))


@_needs("build123d")
def test_curvature_g2(tmp_path):
    stdout = _run("curvature_g2.py", tmp_path, tmp_path / "out")
    assert "curv.jump" in stdout and "   0    0    0   G2" in stdout
    # the cap's circle lies on the ball: the fill is the ball's sphere (core.reference)
    _check_solid(tmp_path / "out" / "cap_g2.step", BALL, rtol=0.002)
