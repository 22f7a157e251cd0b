"""Files: read and write STEP and BREP, with every failure a :class:`FillError`.

* :func:`read_shape` reads a STEP (``.step``/``.stp``) or BREP (``.brep``/``.brp``)
  file into one ``TopoDS_Shape``.  A missing, empty, truncated or corrupted
  file, a file OCCT cannot translate, or one with no faces raises
  :class:`FillError` naming the file and what is wrong, never a bare OCCT
  status or a null shape.  On Linux the file is read in a forked child
  process, since OCCT's readers crash or loop forever on some damaged files.
* :func:`write_shape` writes STEP or BREP (chosen by the output's extension)
  atomically: into a temporary file beside the target, then ``os.replace``, so
  a failed write never leaves half a file, and it refuses to write over the
  input file.

OCCT's translators print statistics on stdout; both functions silence them.
"""
from __future__ import annotations

import contextlib
import mmap
import os
import re
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import NoReturn, Union

from OCP.TopAbs import TopAbs_FACE

from ..errors import FillError, ReadWarning
from ..occt.compat import shapes, static

PathLike = Union[str, "os.PathLike[str]"]

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")


def file_format(path: PathLike, *, sniff: bool = False) -> str:
    """"step" or "brep" from the file's extension (or, with ``sniff``, its first bytes).

    Raises:
        FillError: for any other extension (and content, when sniffing).
    """
    suffix = Path(path).suffix.lower()
    if suffix in STEP_SUFFIXES:
        return "step"
    if suffix in BREP_SUFFIXES:
        return "brep"
    if sniff:
        try:
            with open(path, "rb") as fh:
                head = fh.read(512)
        except OSError:
            head = b""
        if head.lstrip().startswith(b"ISO-10303-21"):
            return "step"
        if b"CASCADE Topology" in head or b"DBRep_DrawableShape" in head:
            return "brep"
    raise FillError(f"{path}: unknown file type {suffix or '(no extension)'!r}; "
                    f"use {', '.join(STEP_SUFFIXES)} for STEP or {', '.join(BREP_SUFFIXES)} for BREP")


@contextlib.contextmanager
def _quiet():
    """Silence OCCT's translator messages (they go to the C++ stdout, fd 1)."""
    try:
        sys.stdout.flush()
        fd = os.dup(1)
    except (OSError, ValueError):  # no real stdout (embedded interpreters, pytest capture...)
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                os.dup2(fd, 1)
    finally:
        os.close(fd)


def _check_readable(path: Path) -> None:
    if not path.exists():
        raise FillError(f"{path}: no such file")
    if path.is_dir():
        raise FillError(f"{path}: is a directory, not a STEP or BREP file")
    try:
        with open(path, "rb"):
            pass
    except OSError as e:
        raise FillError(f"{path}: cannot be read ({e.strerror or e})") from None
    if path.stat().st_size == 0:
        raise FillError(f"{path}: the file is empty")


def _step_tail_ok(path: Path) -> bool:
    """Whether a STEP file ends with its ``END-ISO-10303-21;`` trailer (a truncated one does not)."""
    with open(path, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        fh.seek(max(0, size - 256))
        tail = fh.read()
    return tail.rstrip().upper().endswith(b"END-ISO-10303-21;")


# ISO 10303-21 text is the basic alphabet (bytes 32-126) with line breaks between
# tokens (tabs are tolerated); bytes above 126 may appear inside strings written by
# other systems.  Any other control byte means a damaged or binary file, and OCCT's
# STEP lexer is not safe on them: seen here, such files crash or hang the reader at
# random (a segmentation fault in a few runs of forty).
_STEP_CONTROL_BYTE = re.compile(rb"[\x00-\x08\x0b-\x0c\x0e-\x1f\x7f]")


def _check_step_text(path: Path) -> None:
    """Refuse a STEP file containing a control byte, naming its line and column."""
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        m = _STEP_CONTROL_BYTE.search(mm)
        if m is None:
            return
        pos = m.start()
        line = mm[:pos].count(b"\n") + 1
        col = pos - (mm.rfind(b"\n", 0, pos) + 1) + 1
        byte = mm[pos]
    raise FillError(f"{path}: the STEP file is damaged: control byte 0x{byte:02x} at line {line}, "
                    f"column {col} (STEP files are plain text); re-export it from its source")


def _read_step(path: Path, notes: list[str] | None = None):
    """The shape of a STEP file.  Entities OCCT fails to load are skipped when the rest
    transfers into a shape with faces (what OCCT itself reads), and said in ``notes``;
    otherwise the file is refused as corrupted."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    with open(path, "rb") as fh:
        if not fh.read(64).lstrip().startswith(b"ISO-10303-21"):
            raise FillError(f"{path}: not a STEP file (it does not begin with 'ISO-10303-21;')")
    if not _step_tail_ok(path):
        raise FillError(f"{path}: the STEP file is truncated (no 'END-ISO-10303-21;' at its end)")
    _check_step_text(path)
    reader = STEPControl_Reader()
    with _quiet():
        status = reader.ReadFile(str(path))
    if status != IFSelect_RetDone:
        raise FillError(f"{path}: OCCT cannot parse this STEP file (status {_status_name(status)}); "
                        "it is corrupted or not STEP AP203/AP214/AP242")
    model = reader.Model()
    if model is None or model.NbEntities() == 0:
        raise FillError(f"{path}: the STEP file holds no entities (an empty DATA section)")
    fails = _load_fails(reader)

    def corrupted() -> FillError:
        assert fails is not None
        n, first = fails
        return FillError(f"{path}: the STEP file is corrupted: {n} entit{'y' if n == 1 else 'ies'} "
                         f"fail{'s' if n == 1 else ''} to load (first: {first})")
    if reader.NbRootsForTransfer() == 0:
        raise corrupted() if fails else FillError(f"{path}: the STEP file holds no shape to transfer")
    with _quiet():
        reader.TransferRoots()
    if reader.NbShapes() == 0:
        raise corrupted() if fails else FillError(f"{path}: OCCT transferred no shape from this STEP file")
    shape = reader.OneShape()
    if fails:
        if shape is None or shape.IsNull() or not shapes(shape, TopAbs_FACE):
            raise corrupted()
        n, first = fails
        if notes is not None:
            notes.append(f"{path}: {n} entit{'y' if n == 1 else 'ies'} of the STEP file failed to load and "
                         f"{'was' if n == 1 else 'were'} skipped (first: {first}); the shape is what OCCT "
                         "transferred from the rest")
    return shape


def _brep_complete(path: Path) -> bool:
    """Whether a BREP file has its ``TShapes`` section and ends with the root shape's line
    (``+N M``).  OCCT's reader loops forever on some truncated files, so this is checked first."""
    import re
    with open(path, "rb") as fh:
        data = fh.read()
    if b"CASCADE Topology" not in data[:512] or b"\nTShapes " not in data:
        return False
    lines = data.rstrip().splitlines()
    # the root shape's line ends the file; OCCT's own tools may add a line of integers
    # after it (a trailing "0")
    tail = [ln.strip() for ln in lines[-3:]]
    while tail and re.fullmatch(rb"\d+", tail[-1]):
        tail.pop()
    return bool(tail) and re.fullmatch(rb"[+\-ie]\d+\s+\d+", tail[-1]) is not None


def _load_fails(reader):
    """(number of entities with load failures, first message), or None when the model loaded cleanly."""
    try:
        checks = reader.WS().ModelCheckList(False)
    except Exception:  # a binding without the check list: rely on the transfer's result
        return None
    n, first = 0, ""
    checks.Start()
    while checks.More():
        ch = checks.Value()
        if ch.NbFails() > 0:
            n += 1
            if not first:
                first = str(ch.CFail(1, True)).strip()
        checks.Next()
    return (n, first or "no message") if n else None


def _read_brep(path: Path):
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape
    if not _brep_complete(path):
        raise FillError(f"{path}: the BREP file is truncated or not a BREP file (no 'TShapes' section "
                        "ending with the root shape)")
    shape = TopoDS_Shape()
    try:
        with _quiet():
            ok = static(BRepTools, "Read")(shape, str(path), BRep_Builder())
    except Exception as e:  # OCCT raises Standard_Failure on malformed files
        raise FillError(f"{path}: OCCT cannot read this BREP file ({type(e).__name__}: {e})") from None
    if not ok:
        raise FillError(f"{path}: OCCT cannot read this BREP file (corrupted or truncated)")
    return shape


def _status_name(status) -> str:
    return getattr(status, "name", str(status))


def read_shape(path: PathLike, *, isolated: bool | None = None, timeout: float | None = None):
    """Read a STEP or BREP file into one ``TopoDS_Shape`` (a compound if the file holds several).

    The format comes from the extension (``.step``, ``.stp``, ``.brep``,
    ``.brp``, any case) or, for other names, from the file's first bytes.

    OCCT's readers are not memory-safe on damaged files: seen here, some files
    with a few changed bytes crash the STEP reader (a segmentation fault) or
    make it loop forever, at random from run to run.  With ``isolated`` the
    file is read in a forked child process, which hands the shape back as a
    binary BREP file, so that a crash or a hang becomes a :class:`FillError`
    rather than taking the caller's process down.

    Args:
        path: the file.
        isolated: read in a child process.  Default: where ``os.fork`` is
            cheap and safe for this (Linux); elsewhere in this process.
        timeout: with isolated reading, seconds before the reader is stopped
            and a :class:`FillError` raised; None waits for it.

    Raises:
        FillError: the file is missing, empty, truncated, corrupted, of an
            unknown type, or holds no faces; or the reader crashed or timed out.
    """
    p = Path(path)
    _check_readable(p)
    fmt = file_format(p, sniff=True)
    if isolated is None:
        isolated = _CAN_FORK
    if timeout is not None and not (timeout > 0):
        raise FillError(f"timeout must be a positive number of seconds or None, not {timeout!r}")
    notes: list[str] = []
    if isolated:
        shape = _read_isolated(p, fmt, timeout, notes)
    else:
        shape = _read_step(p, notes) if fmt == "step" else _read_brep(p)
    if shape is None or shape.IsNull():
        raise FillError(f"{p}: the file holds no shape (OCCT returned a null shape)")
    if not shapes(shape, TopAbs_FACE):
        raise FillError(f"{p}: the shape in the file has no faces (nothing to fill)")
    import warnings
    for note in notes:
        warnings.warn(note, ReadWarning, stacklevel=2)
    return shape


_CAN_FORK = hasattr(os, "fork") and sys.platform.startswith("linux")
_MESSAGE_BYTES = 4000


def _read_isolated(path: Path, fmt: str, timeout: float | None, notes: list[str]):
    """Read in a forked child, which writes the shape as a binary BREP file for this process.
    A null shape comes back null, for :func:`read_shape` to refuse."""
    import warnings

    from OCP.BinTools import BinTools  # noqa: F401  (loaded before the fork, for the child too)
    fd, tmp = tempfile.mkstemp(prefix="cq_biharmonic-read-", suffix=".bin")
    os.close(fd)
    r, w = os.pipe()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        with warnings.catch_warnings():   # the child only reads and writes with OCCT: no locks shared
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:   # the child: never returns into the caller's code
            _child_read(path, fmt, tmp, r, w)
        os.close(w)
        w = -1
        status = _wait(pid, timeout)
        message = b""
        while chunk := os.read(r, 65536):
            message += chunk
        shape = _child_result(path, status, message, timeout, tmp)
        if message and os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
            notes += message.decode("utf-8", "replace").split("\x00")
        return shape
    finally:
        for f in (r, w):
            if f >= 0:
                os.close(f)
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def _child_read(path: Path, fmt: str, tmp: str, r: int, w: int) -> NoReturn:
    """The forked child's work: read the file, write the shape to ``tmp`` as binary BREP
    and exit, never returning into the caller's code.

    Exit status 0: written (what the reader skipped on the pipe end ``w``, notes
    separated by NUL); 3: OCCT read a null shape; 4: the binary write failed; 1: the
    reader failed, with the message (at most ``_MESSAGE_BYTES``) on the pipe (``r`` is
    the parent's end, closed here)."""
    from OCP.BinTools import BinTools
    code = 1
    try:
        os.close(r)
        import faulthandler
        faulthandler.disable()   # a crash here is the parent's to report, in one line
        try:
            notes: list[str] = []
            shape = _read_step(path, notes) if fmt == "step" else _read_brep(path)
            if shape is None or shape.IsNull():
                code = 3
            else:
                code = 0 if static(BinTools, "Write")(shape, tmp) else 4
                if code == 0 and notes:
                    os.write(w, "\x00".join(notes).encode("utf-8", "replace")[:_MESSAGE_BYTES])
        except FillError as e:
            os.write(w, str(e).encode("utf-8", "replace")[:_MESSAGE_BYTES])
        except BaseException as e:  # OCCT's Standard_Failure and the like
            os.write(w, f"{path}: OCCT's reader failed ({type(e).__name__}: {e})"
                     .encode("utf-8", "replace")[:_MESSAGE_BYTES])
    finally:
        os._exit(code)


def _child_result(path: Path, status: int | None, message: bytes, timeout: float | None, tmp: str):
    """The shape the child handed back in ``tmp``, from its wait status (None: timed out)
    and the message it wrote; a null shape when OCCT read a null shape.

    Raises:
        FillError: the child timed out, crashed, failed (its message) or could not write.
    """
    from OCP.BinTools import BinTools
    from OCP.TopoDS import TopoDS_Shape
    if status is None:
        raise FillError(f"{path}: OCCT's reader did not finish within {timeout:g} s and was stopped; "
                        "the file is damaged, or allow more time")
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = str(sig)
        raise FillError(f"{path}: OCCT's reader crashed on this file ({name}); the file is damaged "
                        "or holds entities OCCT cannot read; re-export it from its source")
    code = os.WEXITSTATUS(status)
    if code == 1:
        raise FillError(message.decode("utf-8", "replace") or f"{path}: OCCT's reader failed")
    if code == 3:
        return TopoDS_Shape()
    if code != 0:
        raise FillError(f"{path}: the shape read from the file could not be handed back "
                        f"(binary BREP write failed, exit {code}); is {tempfile.gettempdir()} full?")
    shape = TopoDS_Shape()
    static(BinTools, "Read")(shape, tmp)
    return shape


def _wait(pid: int, timeout: float | None):
    """The child's wait status, or None after killing it when ``timeout`` ran out.

    A signal handler in the caller that raises (a test's alarm) stops the child too."""
    t0 = time.monotonic()
    done = False
    try:
        delay = 0.001
        while True:
            got, status = os.waitpid(pid, os.WNOHANG)
            if got == pid:
                done = True
                return status
            if timeout is not None and time.monotonic() - t0 > timeout:
                return None
            time.sleep(delay)
            delay = min(2 * delay, 0.05)
    finally:
        if not done:
            with contextlib.suppress(OSError):
                os.kill(pid, 9)
                os.waitpid(pid, 0)


def same_file(a: PathLike, b: PathLike) -> bool:
    """Whether two paths name the same file (through links, ``..``, case on case-insensitive systems)."""
    pa, pb = Path(a), Path(b)
    try:
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
    except OSError:
        pass
    return os.path.normcase(os.path.realpath(pa)) == os.path.normcase(os.path.realpath(pb))


def write_shape(shape, path: PathLike, *, input_path: PathLike | None = None) -> Path:
    """Write a shape as STEP or BREP (by the extension of ``path``), atomically.

    Args:
        shape: a ``TopoDS_Shape`` or a CadQuery/build123d shape.
        path: the output file; ``.step``/``.stp`` writes STEP (AP214), ``.brep``/``.brp`` BREP.
        input_path: the file the shape was read from; writing over it is refused.

    Returns:
        The path written.

    Raises:
        FillError: unknown extension, output == input, a missing output
            directory, or a translator/OS failure (the target is then untouched).
    """
    from .adapters import unwrap
    ts, _ = unwrap(shape, "shape to write")
    out = Path(path)
    fmt = file_format(out)
    if input_path is not None and same_file(out, input_path):
        raise FillError(f"{out}: refusing to overwrite the input file; choose another output name")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise FillError(f"{out}: the folder {folder} does not exist")
    if out.is_dir():
        raise FillError(f"{out}: is a directory")
    fd, tmp = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=out.suffix, dir=folder)
    os.close(fd)
    try:
        if fmt == "step":
            _write_step(ts, tmp, out)
        else:
            _write_brep(ts, tmp, out)
        _copy_mode(out, tmp)
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return out


def _copy_mode(out: Path, tmp: str) -> None:
    """Give the temporary file the mode the target would have had (mkstemp makes it 0600)."""
    try:
        if out.exists():
            mode = out.stat().st_mode & 0o7777
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
    except OSError:
        pass


def _write_step(ts, tmp: str, out: Path) -> None:
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
    w = STEPControl_Writer()
    with _quiet():
        st = w.Transfer(ts, STEPControl_AsIs)
    if st != IFSelect_RetDone:
        raise FillError(f"{out}: OCCT cannot translate the shape to STEP (status {_status_name(st)})")
    with _quiet():
        st = w.Write(tmp)
    if st != IFSelect_RetDone or os.path.getsize(tmp) == 0:
        raise FillError(f"{out}: writing the STEP file failed (status {_status_name(st)}; disk full or "
                        "no permission?)")


def _write_brep(ts, tmp: str, out: Path) -> None:
    from OCP.BRepTools import BRepTools
    with _quiet():
        ok = static(BRepTools, "Write")(ts, tmp)
    if not ok or os.path.getsize(tmp) == 0:
        raise FillError(f"{out}: writing the BREP file failed (disk full or no permission?)")
