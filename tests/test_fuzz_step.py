"""The command line's STEP reader on damaged files, and its promise never to lose the input.

Truncations at many offsets, random byte flips, garbage: ``cq-biharmonic holes``
and ``fill`` must answer with exit status 1 and one line ``cq-biharmonic: error:
...`` naming the file (or, for a flip that leaves a readable STEP file, succeed
and write a readable file), never a Python traceback, never an "unexpected"
exception, never a hang (each call has a time limit), and never write the output
when they fail.  Most calls run ``cli.main(argv)`` in-process; one runs the real
entry point in a subprocess.

Then the files' promises: ``fill`` never writes over its input, a failed fill
leaves an existing output file as it was, and a write that fails half-way leaves
neither half a file nor a temporary file behind (the output is written beside
the target and renamed into place).

The input is the demo's open shell (CadQuery's sample, or the same shape built with
OCP alone), so the file runs in both environments.
"""
from __future__ import annotations

import hashlib
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cq_biharmonic import files
from cq_biharmonic.app import cli

CALL_TIME_LIMIT_S = 120


@pytest.fixture(scope="module")
def step(tmp_path_factory):
    shell, _, _ = cli.demo_shape()
    path = tmp_path_factory.mktemp("src") / "part.step"
    files.write_shape(shell, path)
    return path.read_bytes()


def _alarm(signum, frame):
    raise TimeoutError(f"a call took longer than {CALL_TIME_LIMIT_S} s (a hang?)")


def run(argv, capsys):
    """(exit status, stdout, stderr) of an in-process cli.main(argv), under a time limit."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CALL_TIME_LIMIT_S)
    try:
        rc = cli.main([str(a) for a in argv])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    out, err = capsys.readouterr()
    return rc, out, err


def assert_clean_failure(rc, err, name):
    """Exit 1 with a one-line error naming the file -- or, where OCCT read the file but
    skipped damaged entities (said in a warning naming the file), an error about what
    was left."""
    assert rc == 1, (rc, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert lines and lines[-1].startswith("cq-biharmonic: error: "), err
    assert "unexpected" not in lines[-1], lines[-1]
    skipped = any(name in ln and "failed to load and" in ln for ln in lines[:-1])
    assert name in lines[-1] or skipped, lines


def sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# --------------------------------------------------------------------------- truncation

def _offsets(size):
    """Offsets all over the file: the first bytes, the header, evenly through the data, the trailer."""
    fixed = [0, 1, 5, 12, 13, 20, 50, 100, 200, 400]
    even = [size * k // 40 for k in range(1, 40)]
    tail = [size - k for k in (2, 5, 10, 20, 30)]
    return sorted({o for o in fixed + even + tail if 0 <= o < size})


def test_truncated_at_many_offsets(step, tmp_path, capsys):
    out = tmp_path / "o.step"
    size = len(step.rstrip())       # cutting only the final newline leaves a complete file
    for off in _offsets(size):
        bad = tmp_path / f"cut{off}.step"
        bad.write_bytes(step[:off])
        rc, _, err = run(["holes", bad, "-q"], capsys)
        assert_clean_failure(rc, err, bad.name)
    # and the fill command on a few of them writes nothing
    for off in _offsets(size)[::8]:
        bad = tmp_path / f"cut{off}.step"
        rc, _, err = run(["fill", bad, "-o", out, "-q"], capsys)
        assert_clean_failure(rc, err, bad.name)
        assert not out.exists()


def test_truncated_but_with_a_trailer(step, tmp_path, capsys):
    """Cut in the middle of the data, then given back its END-ISO trailer: the entity
    references dangle."""
    for frac in (0.2, 0.5, 0.8, 0.95):
        body = step[: int(len(step) * frac)]
        body = body[: body.rfind(b"\n") + 1]
        bad = tmp_path / f"trail{int(frac * 100)}.step"
        bad.write_bytes(body + b"ENDSEC;\nEND-ISO-10303-21;\n")
        rc, _, err = run(["fill", bad, "-o", tmp_path / "o.step", "-q"], capsys)
        if rc == 0:      # what is left may still be a complete shape: then it must be a good file
            assert files.read_shape(tmp_path / "o.step") is not None
            os.unlink(tmp_path / "o.step")
        else:
            assert_clean_failure(rc, err, bad.name)


# --------------------------------------------------------------------------- corruption

@pytest.mark.parametrize("seed", range(24))
def test_random_byte_flips(step, tmp_path, capsys, seed):
    rng = random.Random(seed)
    data = bytearray(step)
    flips = rng.choice([1, 3, 10, 50, 200])
    for _ in range(flips):
        i = rng.randrange(len(data))
        data[i] = rng.randrange(256) if seed % 2 else data[i] ^ (1 << rng.randrange(8))
    bad = tmp_path / f"flip{seed}.step"
    bad.write_bytes(bytes(data))
    out = tmp_path / "o.step"
    rc, _, err = run(["fill", bad, "-o", out, "-q"], capsys)
    assert "Traceback" not in err
    if rc == 0:
        # the flips left a readable file (a changed digit, a comment): the output must then
        # be a readable STEP file too
        assert out.exists() and files.read_shape(out) is not None
    else:
        assert_clean_failure(rc, err, bad.name)
        assert not out.exists()


@pytest.mark.parametrize("byte", [0x00, 0x01, 0x0c, 0x1e, 0x7f])
def test_control_bytes_are_refused_with_their_line_and_column(step, tmp_path, capsys, byte):
    """A control byte is never STEP text, and OCCT's lexer crashes or hangs on some at
    random, so the reader refuses the file before OCCT sees it, naming where the byte is."""
    lines = step.split(b"\n")
    row = next(i for i, ln in enumerate(lines) if ln.startswith(b"#7 ="))   # a data line
    col = len(lines[row]) // 2
    lines[row] = lines[row][:col] + bytes([byte]) + lines[row][col + 1:]
    bad = tmp_path / "ctl.step"
    bad.write_bytes(b"\n".join(lines))
    out = tmp_path / "o.step"
    for argv in (["holes", bad, "-q"], ["fill", bad, "-o", out, "-q"]):
        rc, _, err = run(argv, capsys)
        assert_clean_failure(rc, err, bad.name)
        assert f"control byte 0x{byte:02x} at line {row + 1}, column {col + 1}" in err, err
    assert not out.exists()


def test_tabs_and_crlf_line_ends_are_still_step_text(step, tmp_path, capsys):
    """What the text check lets through: Windows line ends and tabs between tokens."""
    src = tmp_path / "crlf.step"
    src.write_bytes(step.replace(b"\n", b"\r\n").replace(b"#7 = ", b"#7 =\t"))
    rc, out, err = run(["holes", src], capsys)
    assert rc == 0, err
    assert "1 hole" in out, out


@pytest.mark.parametrize("kind", ["random bytes", "random text", "header then garbage", "nul bytes",
                                  "unbalanced parentheses", "binary after data", "huge line",
                                  "entity loop", "wrong types"])
def test_garbage(step, tmp_path, capsys, kind):
    rng = random.Random(kind)
    header = step[: step.find(b"DATA;") + 5]
    bad_bytes = {
        "random bytes": bytes(rng.randrange(256) for _ in range(5000)),
        "random text": "".join(rng.choice("#=(),;'.ABCDEF0123456789 \n") for _ in range(5000)).encode(),
        "header then garbage": header + b"\n" + bytes(rng.randrange(256) for _ in range(3000))
                               + b"\nENDSEC;\nEND-ISO-10303-21;\n",
        "nul bytes": b"\0" * 4096,
        "unbalanced parentheses": header + b"\n#1 = CARTESIAN_POINT('',((((0.,0.,0.);\n#2 = (((;\n"
                                  b"ENDSEC;\nEND-ISO-10303-21;\n",
        "binary after data": step[: len(step) // 2] + bytes(rng.randrange(256) for _ in range(2000))
                             + b"\nENDSEC;\nEND-ISO-10303-21;\n",
        "huge line": header + b"\n#1 = CARTESIAN_POINT(''," + b"(" * 20000 + b"0." + b")" * 20000
                     + b");\nENDSEC;\nEND-ISO-10303-21;\n",
        "entity loop": header + b"\n#1 = ADVANCED_FACE('',(#2),#1,.T.);\n#2 = FACE_BOUND('',#1,.T.);\n"
                       b"#3 = CLOSED_SHELL('',(#1));\n#4 = MANIFOLD_SOLID_BREP('',#3);\n"
                       b"ENDSEC;\nEND-ISO-10303-21;\n",
        "wrong types": header + b"\n#1 = CARTESIAN_POINT('','x','y');\n#2 = VERTEX_POINT('',#1);\n"
                       b"#3 = MANIFOLD_SOLID_BREP('',#2);\nENDSEC;\nEND-ISO-10303-21;\n",
    }[kind]
    bad = tmp_path / "garbage.step"
    bad.write_bytes(bad_bytes)
    out = tmp_path / "o.step"
    for argv in (["holes", bad, "-q"], ["fill", bad, "-o", out, "-q"]):
        rc, _, err = run(argv, capsys)
        assert_clean_failure(rc, err, bad.name)
    assert not out.exists()


def test_not_a_step_file_by_extension(tmp_path, capsys):
    for name, data in (("a.stp", b"solid ascii stl\n"), ("b.STEP", b"\x89PNG\r\n\x1a\n"), ("c.step", b"   \n\n")):
        bad = tmp_path / name
        bad.write_bytes(data)
        rc, _, err = run(["holes", bad], capsys)
        assert_clean_failure(rc, err, name)


def test_subprocess_corrupted_step_exits_1_without_traceback(step, tmp_path):
    """A garbage line in the data: refused in one line naming the file -- or, where OCCT
    still transfers the shape from the rest (OCP 8 skips just the entity the line broke),
    filled with a warning naming the file and what was skipped, the output a valid solid."""
    bad = tmp_path / "bad.step"
    bad.write_bytes(step[: len(step) // 3] + b"#9999 = (((;\n" + step[len(step) // 3:])
    out = tmp_path / "o.step"
    p = subprocess.run([sys.executable, "-m", "cq_biharmonic", "fill", str(bad), "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert "Traceback" not in p.stderr
    if p.returncode == 0:
        assert "cq-biharmonic: warning: " in p.stderr and "bad.step" in p.stderr and "skipped" in p.stderr
        from OCP.BRepCheck import BRepCheck_Analyzer
        assert BRepCheck_Analyzer(files.read_shape(out)).IsValid()
        return
    assert p.returncode == 1, p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("cq-biharmonic: error: ")
    assert "bad.step" in p.stderr
    assert not out.exists()


# --------------------------------------------------------------------------- an unsafe reader

def test_a_crash_of_occts_reader_is_a_clean_failure(step, tmp_path, capsys, monkeypatch):
    """On Linux the file is read in a forked child: when OCCT's reader dies (here made to,
    since the damaged files that crash it do so only in a few runs of forty), the CLI
    answers exit 1 with one line, and this process lives on."""
    if not files._CAN_FORK:
        pytest.skip("the isolated read needs os.fork (Linux)")
    src = tmp_path / "part.step"
    src.write_bytes(step)
    monkeypatch.setattr(files, "_read_step", lambda path, notes=None: os.kill(os.getpid(), signal.SIGSEGV))
    out = tmp_path / "o.step"
    rc, _, err = run(["fill", src, "-o", out, "-q"], capsys)
    assert_clean_failure(rc, err, src.name)
    assert "OCCT's reader crashed on this file (SIGSEGV)" in err, err
    assert not out.exists()


def test_a_hang_of_occts_reader_is_stopped(step, tmp_path, capsys, monkeypatch):
    if not files._CAN_FORK:
        pytest.skip("the isolated read needs os.fork (Linux)")
    src = tmp_path / "part.step"
    src.write_bytes(step)
    monkeypatch.setattr(files, "_read_step", lambda path, notes=None: time.sleep(600))
    rc, _, err = run(["holes", src, "-q", "--read-timeout", "0.5"], capsys)
    assert_clean_failure(rc, err, src.name)
    assert "did not finish within 0.5 s" in err, err


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "soon"])
def test_read_timeout_must_be_positive_seconds(step, tmp_path, capsys, bad):
    src = tmp_path / "part.step"
    src.write_bytes(step)
    with pytest.raises(SystemExit) as ei:
        cli.main(["holes", str(src), "--read-timeout", bad])
    assert ei.value.code == 2
    assert "--read-timeout" in capsys.readouterr().err


def test_isolated_and_in_process_reads_give_the_same_shape(step, tmp_path):
    """The child hands the shape back as a binary BREP file: nothing of it is lost."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from cq_biharmonic.occt.compat import shapes, static

    src = tmp_path / "part.step"
    src.write_bytes(step)
    a = files.read_shape(src, isolated=False)
    b = files.read_shape(src, isolated=True) if files._CAN_FORK else a

    def figures(s):
        g = GProp_GProps()
        static(BRepGProp, "SurfaceProperties")(s, g)
        return len(shapes(s, TopAbs_FACE)), len(shapes(s, TopAbs_EDGE)), g.Mass()
    na, ea, aa = figures(a)
    nb, eb, ab = figures(b)
    assert (na, ea) == (nb, eb)
    assert ab == pytest.approx(aa, rel=1e-12)
    with pytest.raises(files.FillError, match="timeout must be a positive"):
        files.read_shape(src, timeout=float("nan"))


# --------------------------------------------------------------------------- nothing lost

def test_fill_never_overwrites_its_input(step, tmp_path, capsys):
    src = tmp_path / "part.step"
    src.write_bytes(step)
    before = sha(src)
    for target in (src, tmp_path / "." / "part.step", tmp_path / "sub" / ".." / "part.step"):
        (tmp_path / "sub").mkdir(exist_ok=True)
        rc, _, err = run(["fill", src, "-o", target, "-q"], capsys)
        assert_clean_failure(rc, err, "part.step")
        assert "refusing to overwrite the input" in err
    assert sha(src) == before
    with pytest.raises(files.FillError, match="refusing to overwrite"):
        files.write_shape(files.read_shape(src), src, input_path=src)
    assert sha(src) == before


def test_failed_fill_leaves_an_existing_output_alone(step, tmp_path, capsys):
    out = tmp_path / "o.step"
    out.write_bytes(b"precious")
    bad = tmp_path / "bad.step"
    bad.write_bytes(step[: len(step) // 2])
    rc, _, err = run(["fill", bad, "-o", out, "-q"], capsys)
    assert_clean_failure(rc, err, "bad.step")
    assert out.read_bytes() == b"precious"
    # strict and an unreachable tolerance: the fill runs and fails; the old output stays
    good = tmp_path / "good.step"
    good.write_bytes(step)
    rc, _, err = run(["fill", good, "-o", out, "-q", "--strict", "--tolerance", "1e-13"], capsys)
    assert_clean_failure(rc, err, "")
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.step", "good.step", "o.step"]


def test_write_failing_half_way_leaves_no_half_file(step, tmp_path, monkeypatch):
    """The translator dies after writing part of the file: the target keeps its old content
    and the temporary file is gone."""
    shape = files.read_shape(_write(tmp_path / "in.step", step))
    out = tmp_path / "o.step"
    out.write_bytes(b"old")

    def broken(ts, tmp, target):
        Path(tmp).write_bytes(b"ISO-10303-21;\nHALF")
        raise files.FillError(f"{target}: writing the STEP file failed (simulated)")
    monkeypatch.setattr(files, "_write_step", broken)
    with pytest.raises(files.FillError, match="simulated"):
        files.write_shape(shape, out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.step", "o.step"]

    def interrupted(ts, tmp, target):
        Path(tmp).write_bytes(b"ISO-10303-21;\nHALF")
        raise KeyboardInterrupt
    monkeypatch.setattr(files, "_write_step", interrupted)
    with pytest.raises(KeyboardInterrupt):
        files.write_shape(shape, out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.step", "o.step"]


def test_write_goes_through_a_rename_beside_the_target(step, tmp_path, monkeypatch):
    shape = files.read_shape(_write(tmp_path / "in.step", step))
    out = tmp_path / "o.step"
    calls = []
    real = os.replace

    def spy(a, b):
        calls.append((Path(a), Path(b)))
        assert Path(a).parent == Path(b).parent, "the temporary file is not beside the target"
        assert Path(a).stat().st_size > 0
        return real(a, b)
    monkeypatch.setattr(os, "replace", spy)
    files.write_shape(shape, out)
    assert len(calls) == 1 and calls[0][1] == out
    assert files.read_shape(out) is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.step", "o.step"]


def _write(path, data):
    path.write_bytes(data)
    return path
