"""Pictures: the PNGs of ``FillResult.plot`` (curvature and zebra) and the measurements
behind them.

The shapes are built with OCP alone (the CLI's demo shape, spheres), so the
tests run in both environments; they skip without matplotlib.
"""
from __future__ import annotations

import math
import struct
import sys

import numpy as np
import pytest
from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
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


@pytest.mark.parametrize("kind", ["curvature", "zebra"])
def test_without_matplotlib(result, tmp_path, monkeypatch, kind):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(cqb.FillError, match="matplotlib"):
        result.plot(tmp_path / "x.png", kind=kind)
    assert not (tmp_path / "x.png").exists()


def test_unknown_kind(result, tmp_path):
    with pytest.raises(cqb.FillError, match="kind='contour'"):
        result.plot(tmp_path / "x.png", kind="contour")
    assert not (tmp_path / "x.png").exists()


# --------------------------------------------------------------------------- zebra

def test_zebra_writes_a_png_with_stripes(result, tmp_path):
    """The PNG of the size asked for; inside the hole's edges (drawn red) the fill shows
    both dark and light stripes."""
    from matplotlib.image import imread
    out = result.plot(tmp_path / "zebra.png", kind="zebra", title="box corner", dpi=60)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (round(plot.ZEBRA_SIZE[0] * 60), round(plot.ZEBRA_SIZE[1] * 60))
    img = imread(out)[..., :3]
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    assert red.sum() > 100                           # the hole's edges
    rows, cols = np.nonzero(red)
    box = img[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    box = box[~red[rows.min():rows.max() + 1, cols.min():cols.max() + 1]]
    grey = box.mean(axis=1)
    assert (grey < 0.2).mean() > 0.15                # dark stripes
    assert (grey > 0.75).mean() > 0.15               # light stripes


def test_reflection_formula():
    """r = e - 2 (e.n) n: a unit vector, mirrored about the plane of n (the tangential part
    kept, the normal part turned), and reflecting twice gives e back."""
    rng = np.random.default_rng(1)
    N = rng.normal(size=(50, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    e = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    r = plot.reflect(e, N)
    assert np.allclose(np.linalg.norm(r, axis=1), 1.0)
    assert np.allclose(np.sum(r * N, axis=1), -(N @ e))
    assert np.allclose(np.cross(r - e, N), 0.0)      # r - e along n
    for i in range(3):
        assert np.allclose(plot.reflect(r[i], N[i:i + 1])[0], e)


def test_zebra_phase_of_planes():
    """A plane seen head-on reflects the camera: angle 0, the same stripe everywhere.  A
    plane turned by a about the light lines turns the reflected ray by 2a."""
    cam, axis = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    flat = np.tile(cam, (20, 1))
    assert np.allclose(plot.zebra_phase(flat, cam, axis), 0.0)
    b = plot.stripe(plot.zebra_phase(flat, cam, axis), 17)
    assert np.ptp(b) == 0.0
    for a in (0.1, -0.3, 0.7):
        n = np.array([[0.0, -math.sin(a), math.cos(a)]])     # cam turned by a about the axis
        assert plot.zebra_phase(n, cam, axis)[0] == pytest.approx(2 * a)
    # the stripe: periods light and dark pairs per turn, from 0 to 1
    t = np.linspace(-math.pi, math.pi, 2001)
    b = plot.stripe(t, 5)
    assert b.min() == pytest.approx(0.0, abs=1e-9) and b.max() == pytest.approx(1.0, abs=1e-9)
    assert np.count_nonzero(np.diff(np.sign(b - 0.5))) == 10


def test_zebra_stripes_on_a_cylinder():
    """A cylinder whose axis runs along the light lines, its normals from its own surface:
    the angle is twice the normal's turn from the camera about the axis, the same all
    along each generator (the stripes run along the cylinder)."""
    r = 3.0
    (face,) = [f for f in shapes(BRepPrimAPI_MakeCylinder(r, 10.0).Shape(), TopAbs_FACE)
               if plot.curvature_mesh(f, 0.05) is not None and
               np.ptp(plot.curvature_mesh(f, 0.05).V[:, 2]) > 1.0]
    m = plot.curvature_mesh(face, 0.05, max_edge=0.5)
    axis, cam = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    up = np.cross(axis, cam)
    phase = plot.zebra_phase(m.N, cam, axis)
    turn = np.arctan2(m.N @ up, m.N @ cam)
    front = np.abs(turn) < 0.45 * math.pi            # twice the turn stays inside (-pi, pi)
    assert front.sum() > 50
    assert np.allclose(phase[front], 2 * turn[front], atol=1e-6)
    # the normals are the surface's: radial
    radial = m.V[:, :2] / np.linalg.norm(m.V[:, :2], axis=1, keepdims=True)
    assert np.allclose(m.N[:, :2], radial, atol=1e-6) and np.allclose(m.N[:, 2], 0.0, atol=1e-6)


def test_zebra_axis_keeps_the_poles_off_the_fill():
    """Normals spread left and right of the camera (a half cylinder about the picture's
    vertical) put the horizontal axis' poles on the fill: the axis turns to vertical."""
    cam, right, up = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    t = np.linspace(-1.2, 1.2, 50)
    N = np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], axis=1)
    axis = plot.zebra_axis(N, cam, right, up)
    assert abs(axis @ up) == pytest.approx(1.0)
    r = plot.reflect(-cam, N)
    assert np.abs(r @ axis).max() < 1e-9              # every ray far from the poles
    assert np.allclose(plot.zebra_axis(np.empty((0, 3)), cam, right, up), right)


def test_split_soup_keeps_the_triangles_area():
    """Triangles across which the stripes turn fast are split in four (up to three times):
    the same area, the angle interpolated linearly, the others kept."""
    T = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[5, 5, 0], [6, 5, 0], [5, 6, 0]]], float)
    N = np.tile([0.0, 0.0, 1.0], (2, 3, 1))
    P = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    G = np.zeros((2, 3))
    T2, N2, P2, G2 = plot._split_soup(T, N, P, G, periods=10)
    assert len(T2) == 1 + 4 ** 3
    assert np.array_equal(T2[0], T[1]) and np.array_equal(P2[0], P[1])    # kept, first
    area = 0.5 * np.linalg.norm(np.cross(T2[:, 1] - T2[:, 0], T2[:, 2] - T2[:, 0]), axis=1)
    assert area.sum() == pytest.approx(1.0)
    assert np.allclose(P2[1:], T2[1:, :, 0])          # the angle was x on the first triangle
    assert np.allclose(N2, [0.0, 0.0, 1.0]) and np.allclose(G2, 0.0)
