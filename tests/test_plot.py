"""Pictures: the PNG of ``FillResult.plot`` and the measurements behind its two panels.

The shapes are built with OCP alone (the CLI's demo shape, spheres), so the
tests run in both environments; they skip without matplotlib.
"""
from __future__ import annotations

import math
import struct
import sys

import numpy as np
import pytest
from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
from OCP.TopAbs import TopAbs_FACE

import cq_biharmonic as cqb
from cq_biharmonic.app import cli, plot
from cq_biharmonic.occt.compat import shapes

pytest.importorskip("matplotlib", reason="pictures need matplotlib")


@pytest.fixture(scope="module")
def result():
    shell, _, _ = cli.demo_shape()
    return cqb.fill_holes(shell)


def test_plot_writes_a_png(result, tmp_path):
    out = result.plot(tmp_path / "fill.png", title="box corner", dpi=80)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (round(13.0 * 80), round(5.6 * 80))


def test_plot_leaves_the_result_unmeshed(result, tmp_path):
    """The faces are meshed as copies: the result's faces gain no triangulation."""
    from OCP.BRep import BRep_Tool
    from OCP.TopLoc import TopLoc_Location

    from cq_biharmonic.occt.compat import static
    result.plot(tmp_path / "a.png", dpi=50)
    tri = static(BRep_Tool, "Triangulation")
    for f in shapes(result.shape if not hasattr(result.shape, "wrapped") else result.shape.wrapped, TopAbs_FACE):
        assert tri(f, TopLoc_Location()) is None


def test_angle_profile_agrees_with_the_report(result):
    profiles = plot.angle_profiles(result)
    assert len(profiles) == 3                      # one per hole edge
    rep = result.report
    for p, e in zip(profiles, rep.edges):
        assert (p.hole, p.loop, p.edge) == (e.hole, e.loop, e.edge)
        assert np.isfinite(p.angle_deg).all()
        peak = float(p.angle_deg.max())
        # 120 points here, fewer in the report: the same size of error
        assert 0.5 * e.angle_deg <= peak <= max(2.0 * e.angle_deg, rep.angle_tolerance)
        assert np.all(np.diff(p.s) > 0)
    # the loop's arc length: three quarter circles of radius 2.5
    assert profiles[-1].s[-1] == pytest.approx(3 * 0.5 * math.pi * 2.5, rel=1e-3)
    # consecutive edges meet head to tail
    for a, b in zip(profiles, profiles[1:]):
        assert np.linalg.norm(a.X[-1] - b.X[0]) < 1e-6


@pytest.mark.parametrize("reverse", [False, True])
def test_mean_curvature_of_a_sphere(reverse):
    """H = 1/r on a ball seen from outside, -1/r on a spherical cavity; at every vertex,
    including the ones the splitting adds."""
    r = 4.0
    (face,) = shapes(BRepPrimAPI_MakeSphere(r).Shape(), TopAbs_FACE)
    if reverse:
        face = face.Reversed()
    m = plot.curvature_mesh(face, 0.05, max_edge=0.8)
    ok = np.isfinite(m.H)
    assert ok.mean() > 0.95                         # undefined only at the poles
    assert np.allclose(m.H[ok], (-1.0 if reverse else 1.0) / r, rtol=1e-6)
    # outward normals: along the position vector for the ball, against it for the cavity
    radial = m.V / np.linalg.norm(m.V, axis=1, keepdims=True)
    dots = np.sum(radial * m.N, axis=1)
    assert np.allclose(dots, -1.0 if reverse else 1.0, atol=1e-3)
    # the triangles turn counter-clockwise about the outward normal
    T = m.V[m.F]
    fn = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    assert np.mean(np.sum(fn * T.mean(axis=1), axis=1) * (-1 if reverse else 1) > 0) > 0.99
    # the splitting reached the requested size, points on the sphere
    edges = np.linalg.norm(T - np.roll(T, 1, axis=1), axis=2)
    assert edges.max() <= 0.8 + 1e-9
    assert np.allclose(np.linalg.norm(m.V, axis=1), r, atol=1e-9)


def test_refine_is_conforming():
    """After splitting, every edge borders at most two triangles and the mesh stays one
    disc (Euler characteristic 1): no T-junctions, no cracks."""
    V = np.array([[0, 0, 0], [10, 0, 0], [10, 1, 0], [0, 1, 0]], float)
    UV = V[:, :2].copy()
    F = np.array([[0, 1, 2], [0, 2, 3]])

    def evaluate(uv):
        return np.c_[uv, np.zeros(len(uv))], np.tile([0.0, 0.0, 1.0], (len(uv), 1)), np.zeros(len(uv))
    V2, UV2, N2, H2, F2 = plot._refine(V, UV, np.zeros((4, 3)), np.zeros(4), F, 0.7, evaluate)
    E = np.sort(np.vstack([F2[:, [0, 1]], F2[:, [1, 2]], F2[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(E, axis=0, return_counts=True)
    assert counts.max() <= 2
    used = np.unique(F2)
    assert len(used) - len(uniq) + len(F2) == 1
    area = 0.5 * np.linalg.norm(np.cross(V2[F2[:, 1]] - V2[F2[:, 0]], V2[F2[:, 2]] - V2[F2[:, 0]]), axis=1)
    assert area.sum() == pytest.approx(10.0)
    assert (area > 0).all()
    L = np.linalg.norm(V2[E[:, 0]] - V2[E[:, 1]], axis=1)
    assert L.max() <= 0.7


def test_without_matplotlib(result, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(cqb.FillError, match="matplotlib"):
        result.plot(tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
