"""The ``cq-biharmonic`` command line: holes, fill, demo, and its failures.

Most tests call ``cli.main(argv)`` in-process; a few run the real entry point
in a subprocess (``python -m cq_biharmonic.app.cli`` and the installed console
script) to check exit statuses and that no Python traceback reaches the user.
Results are checked with OCCT calls of their own (STEPControl_Reader,
BRepCheck, ShapeAnalysis_FreeBounds, BRepGProp), not with the package's reader.

The input is the demo's shape: a 10 mm box with 2.5 mm fillets, its corner
blend removed (CadQuery's sample where CadQuery is installed, the same shape
built with OCP elsewhere), so every test runs in both environments.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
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

from cq_biharmonic import files
from cq_biharmonic.app import cli
from cq_biharmonic.occt.compat import static

VOLUME_RTOL = 0.01


# --------------------------------------------------------------------------- helpers

def _count(shape, kind) -> int:
    ex, n = TopExp_Explorer(shape, kind), 0
    while ex.More():
        n += 1
        ex.Next()
    return n


def _read_step(path):
    r = STEPControl_Reader()
    assert r.ReadFile(str(path)) == IFSelect_RetDone
    r.TransferRoots()
    return r.OneShape()


def _volume(shape) -> float:
    props = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(shape, props)
    return props.Mass()


def _free_edges(shape) -> int:
    fb = ShapeAnalysis_FreeBounds(shape)
    return sum(_count(w, TopAbs_EDGE) for w in (fb.GetClosedWires(), fb.GetOpenWires()) if not w.IsNull())


def _png_size(path) -> tuple[int, int]:
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert lines, "no message on stderr"
    assert "Traceback" not in err
    assert lines[-1].startswith("cq-biharmonic: error: "), lines[-1]
    return lines[-1]


@pytest.fixture(scope="module")
def open_step(tmp_path_factory):
    """(STEP file of the open shell, intact solid's volume)."""
    shell, volume, _ = cli.demo_shape()
    path = tmp_path_factory.mktemp("in") / "box corner.step"   # a space in the name, on purpose
    files.write_shape(shell, path)
    return path, volume


@pytest.fixture(scope="module")
def filled(open_step, tmp_path_factory):
    """One fill through the CLI with every output: (rc, stdout, stderr, out dir, intact volume)."""
    src, volume = open_step
    out = tmp_path_factory.mktemp("out")
    capture = _Capture()
    with capture:
        rc = cli.main(["fill", str(src), "-o", str(out / "filled.step"), "--report", str(out / "r.json"),
                       "--png", str(out / "fill.png")])
    return rc, capture.out, capture.err, out, volume


class _Capture:
    """Capture sys.stdout/sys.stderr of an in-process main() (module-scoped fixtures cannot use capsys)."""

    def __enter__(self):
        import io
        self._o, self._e = sys.stdout, sys.stderr
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()
        return self

    def __exit__(self, *exc):
        self.out, self.err = sys.stdout.getvalue(), sys.stderr.getvalue()
        sys.stdout, sys.stderr = self._o, self._e


# --------------------------------------------------------------------------- holes

def test_holes_lists_the_corner_hole(open_step, capsys):
    src, _ = open_step
    assert cli.main(["holes", str(src)]) == 0
    out = capsys.readouterr().out
    assert "1 hole" in out
    row = [ln for ln in out.splitlines() if ln.split()[:1] == ["0"]]
    assert len(row) == 1
    cols = row[0].split()
    assert cols[1] == "3" and cols[2] == "3"          # three edges, three corners
    assert "cylinder x3" in row[0]


def test_holes_json(open_step, capsys):
    src, _ = open_step
    assert cli.main(["holes", str(src), "--json", "-q"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["faces"] > 3
    (hole,) = doc["holes"]
    assert hole["edges"] == 3 and hole["adjacent"] == {"cylinder": 3}
    # the corner blend's boundary: three quarter circles of radius 2.5
    assert hole["length"] == pytest.approx(3 * 0.5 * 3.141592653589793 * 2.5, rel=1e-6)
    assert max(hole["size"]) == pytest.approx(2.5, rel=1e-6)
    # each edge, by its position along the loop (what --edge-continuity LOOP.EDGE takes)
    assert [e["edge"] for e in hole["edge_list"]] == [0, 1, 2]
    assert all(e["adjacent"] == "cylinder" and e["length"] == pytest.approx(0.5 * 3.141592653589793 * 2.5)
               for e in hole["edge_list"])


def test_holes_of_a_closed_solid(tmp_path, capsys):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    path = tmp_path / "box.brep"
    files.write_shape(BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape(), path)
    assert cli.main(["holes", str(path)]) == 0
    assert "no holes" in capsys.readouterr().out


# --------------------------------------------------------------------------- fill

def test_fill_writes_one_valid_closed_solid_with_the_intact_volume(filled):
    rc, out, err, folder, volume = filled
    assert rc == 0, err
    shape = _read_step(folder / "filled.step")
    assert _count(shape, TopAbs_SOLID) == 1
    assert BRepCheck_Analyzer(shape).IsValid()
    assert _free_edges(shape) == 0
    assert _volume(shape) == pytest.approx(volume, rel=VOLUME_RTOL)
    assert "hole 0" in out and "yes" in out and "wrote" in out


def test_fill_progress_goes_to_stderr(filled):
    rc, out, err, _, _ = filled
    assert "[1/1] hole 0" in err and "done in" in err
    assert "[1/1]" not in out


def test_fill_report_json(filled):
    rc, _, _, folder, volume = filled
    doc = json.loads((folder / "r.json").read_text())
    assert doc["ok"] is True and doc["closed"] is True and doc["valid"] is True
    assert doc["output"].endswith("filled.step")
    assert doc["options"]["continuity"] == "AUTO" and doc["options"]["tolerance"] == 1e-6
    assert doc["options"]["cross"] == "auto"
    assert len(doc["edges"]) == 3
    for e in doc["edges"]:
        assert e["continuity"] == "G1" and e["ok"] is True
        assert 0 <= e["gap"] <= doc["tolerance"]
        assert 0 <= e["angle_deg"] <= doc["angle_tolerance"]
    (hole,) = doc["holes"]
    # the vertex blend lies on a sphere: filled with it, no mesh (core.analytic)
    assert hole["loops"] == [0] and hole["edges"] == 3 and hole["mesh_vertices"] == 0
    assert hole["domain"] == "analytic"
    assert doc["max_gap"] == max(e["gap"] for e in doc["edges"])
    assert doc["volume"] == pytest.approx(volume, rel=VOLUME_RTOL)


def test_fill_png(filled):
    _, _, _, folder, _ = filled
    w, h = _png_size(folder / "fill.png")
    assert w >= 800 and h >= 400
    assert (folder / "fill.png").stat().st_size < 1_000_000


def test_fill_zebra(open_step, tmp_path, capsys):
    """--zebra writes the reflection-line picture (beside --png's, a different file)."""
    pytest.importorskip("matplotlib")
    src, _ = open_step
    rc = cli.main(["fill", str(src), "-o", str(tmp_path / "f.step"), "--zebra", str(tmp_path / "z.png"),
                   "--resolution", "600"])
    assert rc == 0
    assert "wrote " + str(tmp_path / "z.png") in capsys.readouterr().err
    w, h = _png_size(tmp_path / "z.png")
    assert w >= 600 and h >= 600
    assert (tmp_path / "z.png").stat().st_size < 1_000_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.step", "z.png"]
    msg = _fails(["fill", str(src), "-o", str(tmp_path / "g.step"), "--png", str(tmp_path / "p.png"),
                  "--zebra", str(tmp_path / "p.png")], capsys)
    assert "--zebra" in msg and "the same file as --png" in msg
    assert "overwrite" in _fails(["fill", str(src), "-o", str(tmp_path / "g.step"), "--zebra", str(src)], capsys)
    assert not (tmp_path / "g.step").exists()


def test_fill_leaves_no_temporary_files(filled):
    _, _, _, folder, _ = filled
    assert sorted(p.name for p in folder.iterdir()) == ["fill.png", "filled.step", "r.json"]


def test_fill_to_brep_with_options(open_step, tmp_path, capsys):
    src, volume = open_step
    out = tmp_path / "filled.brep"
    rc = cli.main(["fill", str(src), "-o", str(out), "--hole", "0", "--continuity", "g0",
                   "--resolution", "800", "--tension", "1.2", "--cross", "perpendicular", "-q"])
    assert rc == 0
    shape = files.read_shape(out)
    assert _count(shape, TopAbs_SOLID) == 1 and BRepCheck_Analyzer(shape).IsValid()
    # valid is not close (edge tolerances grow to cover gaps): the fill's own edges, measured
    assert _fill_edge_gap(shape) <= 1e-6
    assert "G0" not in capsys.readouterr().err  # quiet


def test_fill_strict_miss_fails_and_writes_nothing(open_step, tmp_path, capsys):
    src, _ = open_step
    out = tmp_path / "x.step"
    rc = cli.main(["fill", str(src), "-o", str(out), "--angle-tolerance", "1e-9", "--strict", "-q"])
    assert rc == 1
    assert "miss the tolerances" in _error_line(capsys.readouterr().err)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_fill_miss_without_strict_warns(open_step, tmp_path, capsys):
    src, _ = open_step
    rc = cli.main(["fill", str(src), "-o", str(tmp_path / "x.step"), "--angle-tolerance", "1e-9", "-q"])
    assert rc == 0
    assert "warning" in capsys.readouterr().err
    assert (tmp_path / "x.step").exists()


# --------------------------------------------------------------------------- failures

def _fails(argv, capsys) -> str:
    rc = cli.main(argv)
    assert rc == 1
    return _error_line(capsys.readouterr().err)


def test_missing_file(tmp_path, capsys):
    msg = _fails(["fill", str(tmp_path / "nope.step"), "-o", str(tmp_path / "o.step")], capsys)
    assert "no such file" in msg
    assert "no such file" in _fails(["holes", str(tmp_path / "nope.step")], capsys)


@pytest.mark.parametrize("damage", ["truncated", "corrupted", "garbage", "empty", "no data"])
def test_damaged_step(open_step, tmp_path, capsys, damage):
    src, _ = open_step
    data = src.read_bytes()
    bad = {"truncated": data[: len(data) // 2],
           "corrupted": data[: len(data) // 3] + b"#77 = FACE_BOUND('',#999999,.T.);\n#78 = (((;\n"
                        + data[len(data) // 3:],
           "garbage": b"\x00\x01 not a step file",
           "empty": b"",
           "no data": b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\nENDSEC;\nEND-ISO-10303-21;\n"}[damage]
    path = tmp_path / "bad.step"
    path.write_bytes(bad)
    out = tmp_path / "o.step"
    msg = _fails(["fill", str(path), "-o", str(out)], capsys)
    assert "bad.step" in msg
    assert not out.exists()


def test_truncated_brep(tmp_path, capsys):
    """OCCT's BREP reader loops forever on some truncated files: they are refused first."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
    path = tmp_path / "s.brep"
    files.write_shape(BRepPrimAPI_MakeSphere(3.0).Shape(), path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert "truncated" in _fails(["holes", str(path)], capsys)


def test_refuses_to_overwrite_the_input(open_step, tmp_path, capsys):
    src, _ = open_step
    before = _sha(src)
    assert "refusing to overwrite" in _fails(["fill", str(src), "-o", str(src)], capsys)
    alias = tmp_path / "alias.step"
    os.symlink(src, alias)
    assert "refusing to overwrite" in _fails(["fill", str(src), "-o", str(alias)], capsys)
    dotted = src.parent / "x" / ".." / src.name
    assert "refusing to overwrite" in _fails(["fill", str(src), "-o", str(dotted)], capsys)
    assert "overwrite" in _fails(["fill", str(src), "-o", str(tmp_path / "o.step"), "--png", str(src)],
                                 capsys)
    assert _sha(src) == before


def test_bad_output_and_options(open_step, tmp_path, capsys):
    src, _ = open_step
    assert "unknown file type" in _fails(["fill", str(src), "-o", str(tmp_path / "o.obj")], capsys)
    assert "does not exist" in _fails(["fill", str(src), "-o", str(tmp_path / "no" / "o.step")], capsys)
    assert "has 1 hole" in _fails(["fill", str(src), "-o", str(tmp_path / "o.step"), "--hole", "4"], capsys)
    assert "--hole" in _fails(["fill", str(src), "-o", str(tmp_path / "o.step"), "--hole", "x"], capsys)
    assert "tension" in _fails(["fill", str(src), "-o", str(tmp_path / "o.step"), "--tension", "nan"], capsys)
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["fill", "x.step"])            # no -o
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        cli.main(["fill", "x.step", "-o", "y.step", "--continuity", "G3"])
    assert e.value.code == 2
    assert cli.main([]) == 2


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["fill", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--output", "--hole", "--continuity", "--tension", "--tolerance", "--angle-tolerance",
                "--resolution", "--domain", "--cross", "--report", "--png", "--zebra", "--strict", "--quiet",
                "--debug"):
        assert opt in text, opt
    for cmd in ("holes", "demo"):
        with pytest.raises(SystemExit):
            cli.main([cmd, "--help"])
        assert "usage: cq-biharmonic " + cmd in capsys.readouterr().out


# --------------------------------------------------------------------------- demo

def test_demo(tmp_path, capsys):
    out = tmp_path / "new" / "dir"
    assert cli.main(["demo", "--out-dir", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max gap" in text and "closed, valid" in text and "intact" in text
    shape = _read_step(out / "demo.step")
    assert _count(shape, TopAbs_SOLID) == 1 and BRepCheck_Analyzer(shape).IsValid()
    _png_size(out / "demo.png")


def test_demo_shape_without_cadquery_matches_the_sample():
    """The OCP-only demo shape (used where CadQuery is absent) is the CadQuery sample's twin."""
    shell, volume, _ = cli._demo_shape_ocp()
    from cq_biharmonic.occt.loops import find_loops
    (loop,) = find_loops(shell)
    assert len(loop.edges) == 3
    assert volume == pytest.approx(859.9742, rel=1e-5)   # rounded box: (a-2r)^3 + ... with a=10, r=2.5


# --------------------------------------------------------------------------- the real entry point

def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cq_biharmonic.app.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def test_subprocess_fill_and_failure(open_step, tmp_path):
    src, volume = open_step
    p = _run("fill", src, "-o", tmp_path / "o.stp")
    assert p.returncode == 0, p.stderr
    assert _volume(_read_step(tmp_path / "o.stp")) == pytest.approx(volume, rel=VOLUME_RTOL)
    bad = tmp_path / "bad.step"
    bad.write_bytes(src.read_bytes()[:5000])
    p = _run("fill", bad, "-o", tmp_path / "o2.step")
    assert p.returncode == 1
    assert _error_line(p.stderr).count("\n") == 0
    assert "truncated" in p.stderr and p.stdout == ""


def test_console_script():
    exe = shutil.which("cq-biharmonic", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("the cq-biharmonic console script is not installed next to this Python")
    p = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "cq-biharmonic" in p.stdout


def test_fill_options_reach_the_fill(open_step, tmp_path, capsys):
    """The command line's options change the fill as they say: --continuity G0 gives G0
    edges whose normals are no longer held to the faces' (the fill's angle there is
    measured on the written shape, against the input's faces), --resolution the mesh's
    size, --tolerance the tolerance the report judges by."""
    import json

    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_FACE

    from cq_biharmonic.occt.compat import shapes as sub
    src, _ = open_step
    docs, angles = {}, {}
    # the paper's patch (--reference none): with the quadric reference the blend is
    # filled with its sphere, without a mesh
    for name, extra in (("g1", ["--reference", "none"]),
                        ("g0", ["--reference", "none", "--continuity", "G0", "--resolution", "600",
                                "--tolerance", "1e-5"])):
        out, rep = tmp_path / f"{name}.brep", tmp_path / f"{name}.json"
        assert cli.main(["fill", str(src), "-o", str(out), "--report", str(rep), "-q", *extra]) == 0
        docs[name] = json.loads(rep.read_text())
        shape = files.read_shape(out)
        fill = [f for f in sub(shape, TopAbs_FACE) if _is_bspline_fill(f)]
        angles[name] = max(_edge_angles(shape, f, BRepAdaptor_Curve, BRepAdaptor_Curve2d) for f in fill)
    capsys.readouterr()
    g1, g0 = docs["g1"], docs["g0"]
    assert {e["continuity"] for e in g1["edges"]} == {"G1"} and {e["continuity"] for e in g0["edges"]} == {"G0"}
    assert angles["g1"] < 0.02 < 0.1 < angles["g0"], angles
    n1, n0 = g1["holes"][0]["mesh_vertices"], g0["holes"][0]["mesh_vertices"]
    assert 0.25 < n0 / 600 < 2.0 and n1 > 1.8 * n0, (n1, n0)
    assert g1["tolerance"] == 1e-6 and g0["tolerance"] == 1e-5


def _is_bspline_fill(face) -> bool:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_BSplineSurface
    return BRepAdaptor_Surface(face).GetType() == GeomAbs_BSplineSurface


def _edge_angles(shape, fill, Curve, Curve2d) -> float:
    """The largest angle (degrees) between the fill's normal and its neighbour's along the
    fill's edges in ``shape`` (through each face's pcurve, at 21 points per edge)."""
    import math

    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED

    from cq_biharmonic.occt.compat import ancestors, downcast
    from cq_biharmonic.occt.compat import shapes as sub
    amap = ancestors(shape, TopAbs_EDGE, TopAbs_FACE)

    def normal(face, e, t):
        uv = Curve2d(e, face).Value(t)
        n = BRepLProp_SLProps(BRepAdaptor_Surface(face), uv.X(), uv.Y(), 1, 1e-9).Normal()
        return n.Reversed() if face.Orientation() == TopAbs_REVERSED else n
    worst = 0.0
    for e in sub(fill, TopAbs_EDGE):
        other = [downcast(f) for f in amap.FindFromKey(e) if not f.IsSame(fill)]
        if not other:
            continue
        c = Curve(e)
        for k in range(21):
            t = c.FirstParameter() + (c.LastParameter() - c.FirstParameter()) * (k + 0.5) / 21
            worst = max(worst, math.degrees(normal(fill, e, t).Angle(normal(other[0], e, t))))
    return worst


def _fill_edge_gap(shape) -> float:
    """The largest distance, over the B-spline fill faces' edges at 21 parameters each (ends
    included), between the edge's 3D curve and the face's surface at the edge's pcurve."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from cq_biharmonic.occt.compat import shapes as sub
    worst = 0.0
    for f in (f for f in sub(shape, TopAbs_FACE) if _is_bspline_fill(f)):
        s = BRepAdaptor_Surface(f)
        for e in sub(f, TopAbs_EDGE):
            c3, c2 = BRepAdaptor_Curve(e), BRepAdaptor_Curve2d(e, f)
            for k in range(21):
                t = c3.FirstParameter() + (c3.LastParameter() - c3.FirstParameter()) * k / 20
                uv = c2.Value(t)
                worst = max(worst, c3.Value(t).Distance(s.Value(uv.X(), uv.Y())))
    return worst
