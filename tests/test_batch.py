"""The batch form of ``cq-biharmonic fill`` (many files or a folder into an output folder)
and ``fill_holes(progress=...)``, which its progress lines come from.

The inputs are made here: a filleted box with one corner blend removed at each of its
eight corners, with two corners removed (two holes), a sphere with a cap removed
(written as BREP), all built with plain OCP so that every test runs in both
environments; where CadQuery is installed, three of :mod:`cq_biharmonic.app.samples`
too.  Beside them a truncated STEP file and a closed box (no holes), which must fail
alone.  The outputs are checked with OCCT calls of their own (STEPControl_Reader,
BRepTools, BRepCheck_Analyzer, ShapeAnalysis_FreeBounds, BRepExtrema), not with the
package's reader or report: one valid closed solid each, the intact solid's volume,
and the gap between the input's hole edges and the new faces.
"""
from __future__ import annotations

import io
import json
import math
import os
import shutil
import sys
import textwrap
from pathlib import Path

import pytest
from OCP.BRep import BRep_Builder
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.BRepGProp import BRepGProp
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeSphere
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_Plane
from OCP.gp import gp_Pnt
from OCP.GProp import GProp_GProps
from OCP.IFSelect import IFSelect_RetDone
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SOLID
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape, TopoDS_Shell

import cq_biharmonic as cqb
from cq_biharmonic import files
from cq_biharmonic.app import batch, cli
from cq_biharmonic.occt.compat import shapes, static, unique

RESOLUTION = "300"          # small meshes: the batch tests are about files, not fills
VOLUME_RTOL = 0.01


# --------------------------------------------------------------------------- inputs

def _filleted_box():
    box = BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, -5), 10.0, 10.0, 10.0).Shape()
    mk = BRepFilletAPI_MakeFillet(box)
    for e in unique(box, TopAbs_EDGE):
        mk.Add(2.5, e)
    mk.Build()
    return mk.Shape()


def _centre(face) -> gp_Pnt:
    props = GProp_GProps()
    static(BRepGProp, "SurfaceProperties")(face, props)
    return props.CentreOfMass()


def _shell(faces) -> TopoDS_Shell:
    b = BRep_Builder()
    shell = TopoDS_Shell()
    b.MakeShell(shell)
    for f in faces:
        b.Add(shell, f)
    return shell


def _without_corners(solid, corners):
    """The solid's faces but the corner blends at ``corners`` (each a hole of three edges)."""
    pts = [gp_Pnt(*c) for c in corners]
    return _shell([f for f in shapes(solid, TopAbs_FACE) if min(_centre(f).Distance(p) for p in pts) >= 2.5])


def _volume(shape) -> float:
    props = GProp_GProps()
    static(BRepGProp, "VolumeProperties")(shape, props)
    return props.Mass()


def _sphere_cap():
    """A ball of radius 10 with the cap above 45 degrees of latitude removed: a round hole."""
    seg = BRepPrimAPI_MakeSphere(10.0, -math.pi / 2, math.pi / 4).Shape()
    shell = _shell([f for f in shapes(seg, TopAbs_FACE) if BRepAdaptor_Surface(f).GetType() != GeomAbs_Plane])
    return shell, 4 / 3 * math.pi * 1000.0


def _samples():
    """A few of the package's samples (they need CadQuery): name -> (shell, volume)."""
    try:
        import cadquery  # noqa: F401
    except ImportError:
        return {}
    from cq_biharmonic.app import samples
    out = {}
    for build in (samples.sphere_pentagon, samples.sphere_two_holes, samples.torus_hexagon):
        s = build()
        out[f"{s.name}.step"] = (s.shell.wrapped, s.volume, sum(len(h) for h in s.holes))
    return out


@pytest.fixture(scope="module")
def parts(tmp_path_factory):
    """The input folder: {file name: (input shape, intact volume or None, holes)} and its path."""
    folder = tmp_path_factory.mktemp("parts")
    box = _filleted_box()
    box_volume = _volume(box)
    made = {}
    for sx in (1, -1):
        for sy in (1, -1):
            for sz in (1, -1):
                name = f"box_{'p' if sx > 0 else 'm'}{'p' if sy > 0 else 'm'}{'p' if sz > 0 else 'm'}.step"
                made[name] = (_without_corners(box, [(5 * sx, 5 * sy, 5 * sz)]), box_volume, 1)
    made["box_two_corners.step"] = (_without_corners(box, [(5, 5, 5), (-5, -5, -5)]), box_volume, 2)
    cap, ball = _sphere_cap()
    made["sphere_cap.brep"] = (cap, ball, 1)
    made.update(_samples())
    for name, (shape, _, _) in made.items():
        files.write_shape(shape, folder / name)
    good = (folder / "box_ppp.step").read_bytes()
    (folder / "broken.step").write_bytes(good[: len(good) // 2])        # truncated
    files.write_shape(BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape(), folder / "closed.step")   # no holes
    (folder / "notes.txt").write_text("not a part\n")                    # not taken from the folder
    return folder, made


class _Capture:
    """sys.stdout/sys.stderr of an in-process main() (module-scoped fixtures cannot use capsys)."""

    def __enter__(self):
        self._o, self._e = sys.stdout, sys.stderr
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()
        return self

    def __exit__(self, *exc):
        self.out, self.err = sys.stdout.getvalue(), sys.stderr.getvalue()
        sys.stdout, sys.stderr = self._o, self._e


def _main(argv) -> tuple[int, str, str]:
    with _Capture() as c:
        rc = cli.main([str(a) for a in argv])
    return rc, c.out, c.err


@pytest.fixture(scope="module")
def batch_run(parts, tmp_path_factory):
    """``fill FOLDER -o OUT --jobs 2 --report`` over the folder: (rc, stdout, stderr, out, report)."""
    folder, _ = parts
    root = tmp_path_factory.mktemp("batch")
    out, report = root / "out", root / "batch.json"      # out does not exist yet: created
    rc, stdout, stderr = _main(["fill", folder, "-o", out, "--jobs", "2", "--resolution", RESOLUTION,
                                "--report", report])
    return rc, stdout, stderr, out, report


# --------------------------------------------------------------------------- independent checks

def _read(path) -> TopoDS_Shape:
    if Path(path).suffix == ".brep":
        shape = TopoDS_Shape()
        assert static(BRepTools, "Read")(shape, str(path), BRep_Builder())
        return shape
    r = STEPControl_Reader()
    assert r.ReadFile(str(path)) == IFSelect_RetDone
    r.TransferRoots()
    return r.OneShape()


def _free_edges(shape) -> list:
    fb = ShapeAnalysis_FreeBounds(shape)
    return [e for w in (fb.GetClosedWires(), fb.GetOpenWires()) if not w.IsNull() for e in unique(w, TopAbs_EDGE)]


def _gap(hole_edges, faces, n: int = 16) -> float:
    """Largest distance from points along the input's hole edges to the new faces."""
    b = BRep_Builder()
    comp = TopoDS_Compound()
    b.MakeCompound(comp)
    for f in faces:
        b.Add(comp, f)
    worst = 0.0
    for e in hole_edges:
        c = BRepAdaptor_Curve(e)
        t0, t1 = c.FirstParameter(), c.LastParameter()
        for k in range(n + 1):
            v = BRepBuilderAPI_MakeVertex(c.Value(t0 + (t1 - t0) * k / n)).Vertex()
            d = BRepExtrema_DistShapeShape(v, comp)
            assert d.IsDone()
            worst = max(worst, d.Value())
    return worst


# --------------------------------------------------------------------------- the batch over a folder

def _rows(stdout: str) -> dict[str, list[str]]:
    """The table's rows by file name (the name, then the other columns split on spaces)."""
    return {ln.split()[0]: ln.split()[1:] for ln in stdout.splitlines()[1:] if ln and not ln[0].isdigit()}


def test_batch_exit_status_and_failures_on_stderr(batch_run, parts):
    rc, _, err, _, _ = batch_run
    assert rc == 1, err
    assert "Traceback" not in err
    n = len(parts[1]) + 2
    assert f"cq-biharmonic: error: 2 of {n} files failed (broken.step, closed.step)" in err


def test_batch_table(batch_run, parts):
    _, out, _, outdir, _ = batch_run
    made = parts[1]
    rows = _rows(out)
    assert sorted(rows) == sorted([*made, "broken.step", "closed.step"])   # notes.txt not taken
    names = [ln.split()[0] for ln in out.splitlines()[1:-1]]
    assert names == sorted(names)                                          # sorted, as the folder's files
    for name, (_, _, holes) in made.items():
        cols = rows[name]
        assert cols[0] == "ok", (name, cols)
        assert int(cols[1]) == holes
        assert float(cols[2]) <= 1e-6 and float(cols[3]) <= 0.01
        assert cols[-1] == str(outdir / name)
    for name, why in (("broken.step", "truncated"), ("closed.step", "no holes")):
        line = next(ln for ln in out.splitlines() if ln.startswith(name + " "))
        assert rows[name][0] == "FAILED" and why in line
        assert str(parts[0]) not in line            # the reason without the file's path: the row names it
    assert out.splitlines()[-1].startswith(f"{len(made) + 2} files: {len(made)} ok, 0 missed tolerance, 2 FAILED; "
                                           f"{sum(h for _, _, h in made.values())} holes filled")


def _new_faces(shape, shell) -> list:
    """The faces of ``shape`` that are none of ``shell``'s (no face of the shell has its
    centre of mass and area within 1e-4 of theirs: a STEP file's round trip moves
    them by less, and a fill differs from every face of the shell by far more)."""
    import numpy as np

    def key(f):
        g = GProp_GProps()
        static(BRepGProp, "SurfaceProperties")(f, g)
        c = g.CentreOfMass()
        return np.array([c.X(), c.Y(), c.Z(), g.Mass()])
    old = [key(f) for f in shapes(shell, TopAbs_FACE)]
    return [f for f in shapes(shape, TopAbs_FACE) if min(np.abs(key(f) - k).max() for k in old) > 1e-4]


def test_batch_outputs_are_valid_closed_solids(batch_run, parts):
    """Each output re-read by OCCT: one valid closed solid, the intact volume, the hole's edges
    met by the new faces (measured here), in the input's format, nothing else in the folder."""
    _, _, _, outdir, _ = batch_run
    _, made = parts
    assert sorted(p.name for p in outdir.iterdir()) == sorted(made)      # no temporary files, no failed ones
    for name, (shell, volume, holes) in made.items():
        shape = _read(outdir / name)
        if name.endswith(".brep"):
            assert (outdir / name).read_bytes()[:64].lstrip().startswith(b"DBRep_DrawableShape")
        solids = shapes(shape, TopAbs_SOLID)
        assert len(solids) == 1, name
        assert BRepCheck_Analyzer(shape).IsValid(), name
        assert _free_edges(shape) == [], name
        new = _new_faces(shape, shell)
        assert len(new) == holes, name
        assert _gap(_free_edges(shell), new) <= 2e-6, name
        # the ball's cap too: its circle lies on a sphere, which the fill then is (core.reference;
        # the paper's biharmonic dome alone is flatter than the cap)
        assert _volume(solids[0]) == pytest.approx(volume, rel=VOLUME_RTOL), name


def test_batch_report_json(batch_run, parts):
    _, out, _, outdir, report = batch_run
    folder, made = parts
    doc = json.loads(report.read_text())
    assert set(doc) == {"inputs", "output_folder", "options", "summary", "files"}
    assert doc["output_folder"] == str(outdir)
    assert doc["inputs"] == [str(folder / n) for n in sorted([*made, "broken.step", "closed.step"])]
    opts = doc["options"]
    assert opts["resolution"] == int(RESOLUTION) and opts["jobs"] == 2 and opts["format"] is None
    assert opts["continuity"] == "AUTO" and opts["tolerance"] == 1e-6 and opts["strict"] is False
    s = doc["summary"]
    assert (s["files"], s["ok"], s["missed_tolerance"], s["failed"]) == (len(made) + 2, len(made), 0, 2)
    assert s["holes_filled"] == sum(h for _, _, h in made.values()) and s["workers"] == 2
    by_name = {Path(f["input"]).name: f for f in doc["files"]}
    for name, (_, _, holes) in made.items():
        f = by_name[name]
        assert f["status"] == "ok" and f["ok"] is True and f["error"] is None
        assert f["output"] == str(outdir / name) and f["holes_filled"] == holes
        assert f["closed"] is True and f["valid"] is True and f["seconds"] > 0
        assert len(f["holes"]) == holes
        for h in f["holes"]:          # the single-file report's per-hole figures
            assert set(h) >= {"hole", "label", "loops", "edges", "max_gap", "max_angle_deg", "ok",
                              "mesh_vertices", "domain", "seconds"}
            assert h["ok"] is True and (h["mesh_vertices"] > 100) == (h["domain"] != "analytic")
            es = [e for e in f["edges"] if e["hole"] == h["hole"]]
            assert len(es) == h["edges"] and h["max_gap"] == max(e["gap"] for e in es)
        assert f["max_gap"] == max(e["gap"] for e in f["edges"]) <= f["tolerance"]
        assert f["volume"] > 0
        row = _rows(out)[name]
        assert float(row[2]) == pytest.approx(f["max_gap"], rel=0.01)     # the table shows the same figure
    for name, why in (("broken.step", "truncated"), ("closed.step", "no holes")):
        f = by_name[name]
        assert f["status"] == "FAILED" and f["ok"] is False and f["output"] is None
        assert why in f["error"] and f["holes_filled"] == 0


def test_batch_progress_on_stderr(batch_run, parts):
    """Not a terminal here: plain lines, one per hole (from fill_holes' progress) and one per file."""
    _, out, err, _, _ = batch_run
    made = parts[1]
    n = len(made) + 2
    assert err.count(" filled in ") == sum(h for _, _, h in made.values())
    assert "box_two_corners.step: hole 1/2 filled" in err and "box_two_corners.step: hole 2/2 filled" in err
    for k in range(1, n + 1):
        assert f"[{k}/{n}] " in err
    assert "] broken.step: FAILED: the STEP file is truncated" in err
    assert "\r" not in err and "hole 1/1 filled" not in out


# --------------------------------------------------------------------------- other forms

def test_batch_files_listed_with_format_and_quiet(parts, tmp_path):
    """Files named one by one, --format brep, -q: no progress, every output BREP under the input's stem."""
    folder, made = parts
    names = ["box_ppp.step", "box_two_corners.step", "sphere_cap.brep"]
    rc, out, err = _main(["fill", *(folder / n for n in names), "-o", tmp_path / "o", "--format", "brep",
                          "-q", "--resolution", RESOLUTION])
    assert rc == 0, err
    assert err == ""
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["box_ppp.brep", "box_two_corners.brep",
                                                                  "sphere_cap.brep"]
    for n in names:
        shape = _read(tmp_path / "o" / (Path(n).stem + ".brep"))
        assert len(shapes(shape, TopAbs_SOLID)) == 1 and BRepCheck_Analyzer(shape).IsValid()
    assert out.splitlines()[-1].startswith("3 files: 3 ok, 0 missed tolerance, 0 FAILED; 4 holes filled")


def test_batch_one_file_into_a_folder_with_hole(parts, tmp_path):
    """One file and an existing folder as OUT: the batch form, --hole allowed (one file)."""
    folder, _ = parts
    rc, out, err = _main(["fill", folder / "box_two_corners.step", "-o", tmp_path, "--hole", "1", "-q",
                          "--resolution", RESOLUTION])
    assert rc == 0, err
    shape = _read(tmp_path / "box_two_corners.step")
    assert len(_free_edges(shape)) == 3           # one of the two holes filled: the other's three edges stay free
    assert out.splitlines()[-1].startswith("1 file: 1 ok, 0 missed tolerance, 0 FAILED; 1 hole filled")


def test_batch_pictures(parts, tmp_path, capsys):
    """--png and --zebra name folders: one NAME.png of each kind per file, listed in the
    report; one folder for both is refused."""
    pytest.importorskip("matplotlib")
    folder, _ = parts
    a, b = folder / "box_ppp.step", folder / "sphere_cap.brep"
    rc, out, err = _main(["fill", a, b, "-o", tmp_path / "o", "-q", "--resolution", RESOLUTION,
                          "--png", tmp_path / "curv", "--zebra", tmp_path / "zebra", "--report", tmp_path / "r.json"])
    assert rc == 0, err
    for sub in ("curv", "zebra"):
        assert sorted(p.name for p in (tmp_path / sub).iterdir()) == ["box_ppp.png", "sphere_cap.png"]
        for p in (tmp_path / sub).iterdir():
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((tmp_path / "r.json").read_text())
    for entry, name in zip(doc["files"], ("box_ppp", "sphere_cap")):
        assert entry["picture"] == str(tmp_path / "curv" / f"{name}.png") and entry["picture_error"] is None
        assert entry["zebra"] == str(tmp_path / "zebra" / f"{name}.png") and entry["zebra_error"] is None
    msg = _usage_error(["fill", a, b, "-o", tmp_path / "o2", "--png", tmp_path / "p", "--zebra", tmp_path / "p"],
                       capsys)
    assert "--zebra" in msg and "different folders" in msg
    assert "names a folder for the zebra pictures" in _usage_error(
        ["fill", a, b, "-o", tmp_path / "o2", "--zebra", tmp_path / "z.png"], capsys)
    assert not (tmp_path / "o2").exists()


def test_batch_missed_tolerance_and_strict(parts, tmp_path):
    """A missed tolerance is written and counted (exit 0, a warning); with --strict the file fails."""
    folder, _ = parts
    # the paper's patch (gap ~8e-8): the blends' spheres themselves would meet 1e-9
    args = ["fill", folder / "box_ppp.step", folder / "box_mmm.step", "--tolerance", "1e-9", "-q",
            "--resolution", RESOLUTION, "--reference", "none"]
    rc, out, err = _main([*args, "-o", tmp_path / "a"])
    assert rc == 0
    assert "2 files: 0 ok, 2 missed tolerance" in out and "warning: 2 of 2 files miss the tolerances" in err
    assert len(list((tmp_path / "a").iterdir())) == 2
    rc, out, err = _main([*args, "-o", tmp_path / "b", "--strict"])
    assert rc == 1
    assert "error: 2 of 2 files failed" in err and out.count("miss the tolerances") == 2
    assert list((tmp_path / "b").iterdir()) == []


def test_batch_through_the_real_entry_point(parts, tmp_path):
    """``python -m cq_biharmonic fill A B BROKEN -o OUT -v``: the workers start from the real
    entry point; the table and the per-edge reports on stdout, one error line last on stderr."""
    import subprocess
    folder, _ = parts
    p = subprocess.run([sys.executable, "-m", "cq_biharmonic", "fill", folder / "box_ppp.step",
                        folder / "sphere_cap.brep", folder / "broken.step", "-o", tmp_path / "out", "-v",
                        "--jobs", "2", "--resolution", RESOLUTION], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, p.stderr
    assert "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines()[-1] == ("cq-biharmonic: error: 1 of 3 files failed (broken.step); "
                                                 "see the table")
    rows = _rows(p.stdout.split("\n\n")[0])
    assert [rows[n][0] for n in ("box_ppp.step", "broken.step", "sphere_cap.brep")] == ["ok", "FAILED", "ok"]
    assert "\nbox_ppp.step:\nhole loop edge" in p.stdout and "\nsphere_cap.brep:\nhole loop edge" in p.stdout
    assert sorted(q.name for q in (tmp_path / "out").iterdir()) == ["box_ppp.step", "sphere_cap.brep"]


def _usage_error(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        cli.main([str(a) for a in argv])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()[-1]


def test_batch_refuses_hole_with_several_inputs(parts, tmp_path, capsys):
    folder, _ = parts
    msg = _usage_error(["fill", folder / "box_ppp.step", folder / "box_mmm.step", "-o", tmp_path / "o",
                        "--hole", "0"], capsys)
    assert "--hole" in msg and "several input files or a folder" in msg
    msg = _usage_error(["fill", folder, "-o", tmp_path / "o", "--hole", "0"], capsys)
    assert "--hole" in msg
    assert not (tmp_path / "o").exists()


def test_batch_usage_errors(parts, tmp_path, capsys):
    folder, _ = parts
    a, b = folder / "box_ppp.step", folder / "box_mmm.step"
    (tmp_path / "file.step").write_text("x")
    assert "is a file" in _usage_error(["fill", a, b, "-o", tmp_path / "file.step"], capsys)
    assert "names the output folder" in _usage_error(["fill", a, b, "-o", tmp_path / "new.step"], capsys)
    assert "overwrite the input file" in _usage_error(["fill", folder, "-o", folder], capsys)
    twin = tmp_path / "twin"
    twin.mkdir()
    shutil.copy(a, twin / a.name)
    assert "would both be written" in _usage_error(["fill", a, twin / a.name, "-o", tmp_path / "o"], capsys)
    assert "overwrite an input or an output" in _usage_error(["fill", a, b, "-o", tmp_path / "o", "--report", a],
                                                             capsys)
    _usage_error(["fill", a, b, "-o", tmp_path / "o", "--jobs", "0"], capsys)
    _usage_error(["fill", a, b, "-o", tmp_path / "o", "--format", "iges"], capsys)
    # the single-file form: --format must agree with OUT's extension
    assert "--format" in _usage_error(["fill", a, "-o", tmp_path / "x.step", "--format", "brep"], capsys)
    assert not (tmp_path / "o").exists() and not (tmp_path / "x.step").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.step", "twin"]


def test_batch_folder_without_parts(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert cli.main(["fill", str(tmp_path / "empty"), "-o", str(tmp_path / "o")]) == 1
    assert "no STEP or BREP files" in capsys.readouterr().err


# --------------------------------------------------------------------------- a worker that crashes

_CRASHING = '''
import os, signal
from cq_biharmonic.app import batch

def task(payload, context, send):
    """batch's own task, but a segmentation fault on the file named crash.step."""
    if os.path.basename(payload[0]) == "crash.step":
        os.kill(os.getpid(), signal.SIGSEGV)
    return batch._fill_task(payload, context, send)

def echo(payload, context, send):
    send(("seen", payload))
    if payload == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
    if payload == "raise":
        raise ValueError("no good")
    return payload * 2
'''


@pytest.fixture
def crashing(tmp_path, monkeypatch):
    """A module the spawned workers can import (the workers get this process' sys.path)."""
    mod = tmp_path / "mods"
    mod.mkdir()
    (mod / "crashing_task.py").write_text(textwrap.dedent(_CRASHING))
    monkeypatch.syspath_prepend(str(mod))
    import importlib
    return importlib.import_module("crashing_task")


@pytest.mark.skipif(not hasattr(os, "kill") or sys.platform == "win32", reason="needs POSIX signals")
def test_pool_survives_a_crashing_worker(crashing):
    events = []
    res = batch.WorkerPool(crashing.echo, None, 2).run(
        list(enumerate(["a", "segv", "b", "raise", "c"])), on_event=lambda i, e: events.append((i, e)))
    assert {i: r.kind for i, r in res.items()} == {0: "done", 1: "crashed", 2: "done", 3: "failed", 4: "done"}
    assert [res[i].value for i in (0, 2, 4)] == ["aa", "bb", "cc"]
    assert "SIGSEGV" in res[1].message
    assert "ValueError: no good" in res[3].message and "Traceback" in res[3].traceback
    assert sorted(i for i, e in events if e[0] == "seen") == [0, 1, 2, 3, 4]


@pytest.mark.skipif(not hasattr(os, "kill") or sys.platform == "win32", reason="needs POSIX signals")
def test_batch_worker_crash_fails_that_file_only(parts, tmp_path, monkeypatch, crashing):
    """A segmentation fault while filling one file: that file FAILED (named signal), the others written."""
    folder, _ = parts
    src = tmp_path / "in"
    src.mkdir()
    for n in ("box_ppp.step", "box_mmm.step", "box_pmp.step"):
        shutil.copy(folder / n, src / n)
    shutil.copy(folder / "box_ppm.step", src / "crash.step")
    real = batch.WorkerPool
    monkeypatch.setattr(batch, "WorkerPool", lambda fn, context, jobs: real(crashing.task, context, jobs))
    rc, out, err = _main(["fill", src, "-o", tmp_path / "out", "--jobs", "2", "--resolution", RESOLUTION,
                          "--report", tmp_path / "r.json"])
    assert rc == 1
    rows = _rows(out)
    assert rows["crash.step"][0] == "FAILED" and "crashed (SIGSEGV" in out
    assert [rows[n][0] for n in ("box_mmm.step", "box_pmp.step", "box_ppp.step")] == ["ok"] * 3
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["box_mmm.step", "box_pmp.step", "box_ppp.step"]
    doc = json.loads((tmp_path / "r.json").read_text())
    crash = next(f for f in doc["files"] if f["input"].endswith("crash.step"))
    assert "SIGSEGV" in crash["error"] and crash["status"] == "FAILED"
    assert "1 of 4 files failed (crash.step)" in err


# --------------------------------------------------------------------------- the progress line

class _Tty(io.StringIO):
    def isatty(self):
        return True


def _row(job, status, holes=1):
    r = batch._Row(job, status=status, seconds=0.5, holes=holes)
    if status == batch.FAILED:
        r.reason = f"{job.src}: the STEP file is truncated"
    return r


def test_progress_bar_on_a_terminal(monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    jobs = [batch._Job(i, Path(f"/x/{n}"), Path(f"/o/{n}"), n) for i, n in enumerate(["a.step", "b.step"])]
    tty = _Tty()
    p = batch._Progress([j.name for j in jobs], quiet=False, stream=tty)
    p.event(0, ("started",))
    p.event(0, ("holes", 2))
    p.event(0, ("hole", 1, 2, dict(seconds=0.1, max_gap=1e-7, max_angle_deg=0.001)))
    assert tty.getvalue().endswith("0/2 files, 1 hole, 0 s | a.step 1/2")
    assert "[######" in tty.getvalue()                 # a quarter of the bar: half of one file of two
    p.event(1, ("started",))
    p.finished(1, _row(jobs[1], batch.FAILED))
    assert "\r\x1b[K[1/2] b.step: FAILED: the STEP file is truncated\n" in tty.getvalue()
    p.event(0, ("hole", 2, 2, dict(seconds=0.1, max_gap=1e-7, max_angle_deg=0.001)))
    p.finished(0, _row(jobs[0], batch.OK, 2))
    p.close()
    last = tty.getvalue().split("\r\x1b[K")[-1]
    assert last.startswith("[########################] 2/2 files, 2 holes, 1 failed") and last.endswith("\n")
    quiet = _Tty()
    q = batch._Progress(["a.step"], quiet=True, stream=quiet)
    q.event(0, ("started",))
    q.finished(0, _row(jobs[0], batch.FAILED))
    q.close()
    assert quiet.getvalue() == ""


# --------------------------------------------------------------------------- fill_holes(progress=)

@pytest.fixture(scope="module")
def two_holes():
    return _without_corners(_filleted_box(), [(5, 5, 5), (-5, -5, -5)])


def test_progress_called_once_per_hole(two_holes):
    calls = []
    res = cqb.fill_holes(two_holes, resolution=int(RESOLUTION), progress=lambda *a: calls.append(a))
    assert [(d, t) for d, t, _ in calls] == [(1, 2), (2, 2)]
    for k, (_, _, info) in enumerate(calls):
        assert isinstance(info, cqb.HoleProgress)
        es = [e for e in res.report.edges if e.hole == k]
        assert info.hole == k and info.loops == 1 and info.edges == len(es) == 3
        assert info.max_gap == max(e.gap for e in es)
        assert info.max_angle_deg == max(e.angle_deg for e in es)
        assert info.ok is all(e.ok for e in es) is True
        assert info.seconds > 0 and info.mesh_vertices == res.holes[k].mesh_vertices
        assert info.domain == res.holes[k].domain_method


def test_progress_is_checked_before_any_fill(two_holes, monkeypatch):
    from cq_biharmonic.app import api

    def no_fill(*a, **k):
        raise AssertionError("a hole was filled")
    monkeypatch.setattr(api, "fill_hole_loops", no_fill)
    for bad in (3, "bar", [print]):
        with pytest.raises(cqb.FillError, match="progress"):
            cqb.fill_holes(two_holes, progress=bad)


def test_progress_exception_stops_the_fill(two_holes):
    calls = []

    def stop(done, total, info):
        calls.append(done)
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        cqb.fill_holes(two_holes, resolution=int(RESOLUTION), progress=stop)
    assert calls == [1]


def test_cli_progress_uses_the_public_callback():
    """The command line's per-hole lines come from fill_holes(progress=), not a wrapped internal."""
    import inspect
    src = inspect.getsource(cli)
    assert "fill_hole_loops" not in src and "progress=" in src
