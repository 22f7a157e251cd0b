"""The batch form of ``cq-biharmonic fill``: several files, or folders, into one output folder.

    cq-biharmonic fill parts/*.step -o out/ --jobs 4 --report batch.json
    cq-biharmonic fill parts/ -o out/ --format brep

Each file is read, filled and written by the single-file form's own path
(``cli._read_and_fill``) with the same options, in a worker process: up to
``--jobs`` workers started with multiprocessing's "spawn" context (fresh
interpreters: no OCCT or thread state inherited by a fork), each given one file at
a time by this process (:class:`WorkerPool`).  A worker that dies without an answer
(a crash in OCCT) fails only the file it was filling: the pool names the signal and
starts a fresh worker for the files still to do.

Progress over files and holes goes to stderr (one line redrawn with ``\\r`` on a
terminal, plain lines otherwise; ``-q`` silences it), the table of the files to
stdout, ``--report`` the whole batch as JSON.  Exit status: 0 when every file was
written, 1 when any failed, 2 for a bad command line (refused before any file is
read).
"""
from __future__ import annotations

import dataclasses
import multiprocessing
import os
import shutil
import signal
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

from ..errors import FillError
from .files import BREP_SUFFIXES, STEP_SUFFIXES

#: What a folder given as input contributes: its files with these extensions (any case).
SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES

OK, MISSED, FAILED = "ok", "missed tolerance", "FAILED"


# --------------------------------------------------------------------------- the worker pool

@dataclass
class TaskResult:
    """How one task ended: ``kind`` "done" (``value`` is the function's result),
    "failed" (it raised: ``message`` the one-line reason, ``traceback`` the text) or
    "crashed" (its worker process died: ``message`` says how); ``seconds`` the task's
    time in its worker (for a crash, from handing it out to the worker's end)."""
    kind: str
    value: Any = None
    message: str = ""
    traceback: str = ""
    seconds: float = 0.0


def _worker_main(conn, fn: Callable, context: Any) -> None:
    """A worker process: run ``fn(payload, context, send)`` for each ``(index, payload)``
    received until None, answering ("done", index, seconds, value) or ("failed", index,
    seconds, message, traceback); ``send(event)`` passes ("event", index, event) on while
    a task runs."""
    from .cli import _error_message
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle: it stops the workers
    with open(os.devnull, "w") as null:            # OCCT's messages must not reach the parent's stdout
        os.dup2(null.fileno(), 1)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            break
        if task is None:
            break
        index, payload = task

        def send(event, index=index):
            conn.send(("event", index, event))
        t0 = time.perf_counter()
        try:
            value = fn(payload, context, send)
        except Exception as e:
            conn.send(("failed", index, time.perf_counter() - t0, _error_message(e), traceback.format_exc()))
        else:
            conn.send(("done", index, time.perf_counter() - t0, value))
    conn.close()


def _death(exitcode: int | None) -> str:
    """Why a worker process ended, from its exit code, for the file it was filling."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        if name == "SIGKILL":
            return "the worker process filling this file was killed (SIGKILL; out of memory?)"
        return f"the worker process filling this file crashed ({name}; most likely in OCCT, on this file's shapes)"
    return f"the worker process filling this file exited with status {exitcode} without an answer"


class _Worker:
    def __init__(self, ctx, fn: Callable, context: Any):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, fn, context), daemon=True,
                                name="cq-biharmonic-worker")
        self.proc.start()
        child.close()
        self.index: int | None = None
        self.t0 = 0.0

    def stop(self, wait_s: float = 2.0) -> None:
        try:
            if self.proc.is_alive() and self.index is None:
                self.conn.send(None)
                self.proc.join(wait_s)
        except (OSError, ValueError):
            pass
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


class WorkerPool:
    """Run ``fn(payload, context, send)`` over tasks in up to ``jobs`` worker processes.

    ``fn`` and ``context`` must be picklable (``fn`` a module-level function); the
    workers are started with the "spawn" context (``method``), on demand, and kept for
    the next task.  Each task runs in one worker; a worker that dies fails that task
    alone ("crashed") and is replaced for the tasks left.
    """

    def __init__(self, fn: Callable, context: Any, jobs: int, method: str = "spawn"):
        self.fn, self.context, self.jobs = fn, context, max(1, int(jobs))
        self.ctx = multiprocessing.get_context(method)

    def run(self, tasks: list[tuple[int, Any]],
            on_event: Callable[[int, tuple], None] = lambda i, e: None,
            on_result: Callable[[int, TaskResult], None] = lambda i, r: None) -> dict[int, TaskResult]:
        """Run every ``(index, payload)``; returns {index: TaskResult}.

        ``on_event(index, event)`` gets ("started",) when a task is handed out and each
        event its ``send`` passes on; ``on_result(index, result)`` each task's end."""
        pending = deque(tasks)
        idle: list[_Worker] = []
        busy: dict[Any, _Worker] = {}          # the connection -> its worker
        results: dict[int, TaskResult] = {}

        def finish(w: _Worker, r: TaskResult) -> None:
            assert w.index is not None
            if r.kind == "crashed":
                r.seconds = time.perf_counter() - w.t0
            results[w.index] = r
            index, w.index = w.index, None
            del busy[w.conn]
            on_result(index, r)
        try:
            while pending or busy:
                while pending and len(busy) < self.jobs:
                    index, payload = pending.popleft()
                    w = self._hand_out(idle, index, payload)
                    busy[w.conn] = w
                    on_event(index, ("started",))
                sentinels = {w.proc.sentinel: w for w in busy.values()}
                for obj in wait(list(busy) + list(sentinels)):
                    w = busy.get(obj) or sentinels.get(obj)
                    if w is None or w.index is None:
                        continue                   # its task ended in this round already
                    answer = self._drain(w, on_event)
                    if answer is not None:
                        finish(w, answer)
                        idle.append(w)
                    elif not w.proc.is_alive():
                        w.proc.join()
                        finish(w, TaskResult("crashed", message=_death(w.proc.exitcode)))
                        w.conn.close()
        finally:
            for w in idle + list(busy.values()):
                w.stop()
        return results

    def _hand_out(self, idle: list[_Worker], index: int, payload: Any) -> _Worker:
        """Give a task to an idle worker (a new one if none is idle or the idle one died)."""
        while True:
            w = idle.pop() if idle else _Worker(self.ctx, self.fn, self.context)
            try:
                w.conn.send((index, payload))
            except OSError:                        # it died while idle
                w.stop()
                continue
            w.index, w.t0 = index, time.perf_counter()
            return w

    @staticmethod
    def _drain(w: _Worker, on_event) -> TaskResult | None:
        """Pass on the worker's events; its answer when it has given one."""
        assert w.index is not None
        try:
            while w.conn.poll():
                msg = w.conn.recv()
                if msg[0] == "event":
                    on_event(w.index, msg[2])
                elif msg[0] == "done":
                    return TaskResult("done", value=msg[3], seconds=msg[2])
                else:
                    return TaskResult("failed", message=msg[3], traceback=msg[4], seconds=msg[2])
        except (EOFError, OSError):                # the worker's end closed: it died
            pass
        return None


# --------------------------------------------------------------------------- the command

def batch_form(args) -> bool:
    """Whether ``fill``'s command line is the batch form: several inputs, a folder as
    input, or an existing folder (or a name ending in a separator) as OUT."""
    if len(args.inputs) > 1 or Path(args.inputs[0]).is_dir():
        return True
    return Path(args.output).is_dir() or args.output.endswith(("/", os.sep))


@dataclass
class _Job:
    index: int
    src: Path
    out: Path
    name: str
    png: Path | None = None
    zebra: Path | None = None


@dataclass
class _Row:
    """One file's line of the table and entry of the report."""
    job: _Job
    status: str = FAILED
    seconds: float = 0.0
    reason: str = ""
    doc: dict | None = None
    text: str | None = None
    traceback: str = ""
    picture_error: str | None = None
    zebra_error: str | None = None
    holes: int = 0


def _inputs(items: list[str], log) -> list[Path]:
    """The files to fill: each FILE as given, each folder's STEP and BREP files (sorted by
    name, hidden ones skipped); a file named twice is filled once."""
    out: list[Path] = []
    seen: set[str] = set()
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted((q for q in p.iterdir() if q.suffix.lower() in SUFFIXES and not q.name.startswith(".")
                            and q.is_file()), key=lambda q: q.name)
            if not found:
                log(f"{item}: no {'/'.join(SUFFIXES)} files in this folder")
        else:
            found = [p]            # a missing or unreadable file is that file's failure
        for q in found:
            key = os.path.normcase(os.path.realpath(q))
            if key not in seen:
                seen.add(key)
                out.append(q)
    return out


def _output_name(src: Path, fmt: str | None) -> str:
    """The output's name: the input's, with the extension of ``fmt`` if it changes the format."""
    from .files import file_format
    suffix = src.suffix.lower()
    kind = "step" if suffix in STEP_SUFFIXES else "brep" if suffix in BREP_SUFFIXES else None
    if kind is not None:
        return src.name if fmt in (None, kind) else f"{src.stem}.{fmt}"
    try:
        kind = file_format(src, sniff=True)
    except FillError:           # not readable as STEP or BREP: the read will say so
        return src.name
    return f"{src.name}.{fmt or kind}"


def _file_keys(paths) -> tuple[set[str], set[tuple[int, int]]]:
    """Real paths and (device, inode) of files, to recognise one under another name."""
    names, inodes = set(), set()
    for p in paths:
        names.add(os.path.normcase(os.path.realpath(p)))
        try:
            st = os.stat(p)
            inodes.add((st.st_dev, st.st_ino))
        except OSError:
            pass
    return names, inodes


def _is_one_of(path: Path, keys: tuple[set[str], set[tuple[int, int]]]) -> bool:
    if os.path.normcase(os.path.realpath(path)) in keys[0]:
        return True
    try:
        st = os.stat(path)
    except OSError:
        return False
    return (st.st_dev, st.st_ino) in keys[1]


def _plan(args, log) -> list[_Job]:
    """The jobs of a batch, every check that needs no file read made (a bad command line
    exits 2 through the parser); creates the output (and picture) folder."""
    usage = args.parser.error
    several = len(args.inputs) > 1 or Path(args.inputs[0]).is_dir()
    if args.hole and several:
        usage("--hole picks holes of one file (the numbers of 'holes FILE'); it cannot be used with "
              "several input files or a folder")
    out_dir = Path(args.output)
    png_dir, zebra_dir = (Path(args.png) if args.png else None), (Path(args.zebra) if args.zebra else None)
    for opt, folder, what in (("-o", out_dir, "the output folder"),
                              ("--png", png_dir, "a folder for the pictures"),
                              ("--zebra", zebra_dir, "a folder for the zebra pictures")):
        if folder is None:
            continue
        if folder.exists() and not folder.is_dir():
            usage(f"{opt} {folder}: with several inputs or a folder, {opt} names {what}, and this is a file")
        if not folder.exists() and folder.suffix.lower() in SUFFIXES + (".png",):
            usage(f"{opt} {folder}: with several inputs or a folder, {opt} names {what}, not a file")
    if png_dir is not None and zebra_dir is not None and \
            os.path.normcase(os.path.abspath(png_dir)) == os.path.normcase(os.path.abspath(zebra_dir)):
        usage(f"--png {png_dir} and --zebra {zebra_dir}: with several inputs or a folder, each names a "
              "folder of NAME.png pictures; give them different folders")
    sources = _inputs(args.inputs, log)
    if not sources:
        raise FillError(f"no STEP or BREP files to fill in {', '.join(args.inputs)} "
                        f"(a folder contributes its {', '.join(SUFFIXES)} files)")
    names = [s.name for s in sources]
    if len(set(names)) < len(names):
        names = [str(s) for s in sources]
    jobs = [_Job(i, s, out_dir / _output_name(s, args.format), names[i]) for i, s in enumerate(sources)]
    stems = [j.out.stem for j in jobs]
    unique = len(set(stems)) == len(stems)
    for j in jobs:
        picture = f"{j.out.stem if unique else j.out.name}.png"
        j.png = png_dir / picture if png_dir is not None else None
        j.zebra = zebra_dir / picture if zebra_dir is not None else None
    inputs = _file_keys(sources)
    by_out: dict[str, _Job] = {}
    for j in jobs:
        key = os.path.normcase(os.path.abspath(j.out))
        if key in by_out:
            usage(f"{by_out[key].src} and {j.src} would both be written as {j.out}; "
                  "fill them into different output folders")
        by_out[key] = j
        if _is_one_of(j.out, inputs):
            usage(f"{j.out} would overwrite the input file {j.src}; choose another output folder"
                  + ("" if args.format else " (or --format)"))
    if args.report is not None:
        report = Path(args.report)
        if _is_one_of(report, inputs) or os.path.normcase(os.path.abspath(report)) in by_out:
            usage(f"--report {report}: would overwrite an input or an output file")
        folder = report.parent if str(report.parent) else Path(".")
        to_make = [os.path.abspath(f) for f in (out_dir, png_dir, zebra_dir) if f is not None]
        if not folder.is_dir() and os.path.abspath(folder) not in to_make:
            raise FillError(f"--report {report}: the folder {folder} does not exist")
    if png_dir is not None or zebra_dir is not None:
        from .plot import require_matplotlib
        require_matplotlib()
    for folder in (out_dir, png_dir, zebra_dir):
        if folder is not None:
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise FillError(f"{folder}: cannot create the folder ({e.strerror or e})") from None
    return jobs


def _fill_task(payload: tuple, settings: dict, send: Callable) -> dict:
    """In a worker: fill one file as the single-file form does; its report (no options)
    and, with ``verbose``, the per-edge report's text."""
    from . import cli
    src, out, png, zebra = payload
    f = cli._read_and_fill(src, out, settings["options"], settings["hole"], settings["read_timeout"],
                           cli._Log(True), on_holes=lambda n: send(("holes", n)),
                           progress=lambda done, total, info: send(("hole", done, total, dataclasses.asdict(info))))
    doc = cli._report_doc(src, out, settings["options"], f)
    del doc["options"]
    errors: dict[str, str | None] = dict(curvature=None, zebra=None)
    for picture, kind in ((png, "curvature"), (zebra, "zebra")):
        if picture is not None:
            from .plot import plot_result
            try:
                plot_result(f.res, picture, kind=kind, title=f"{Path(src).name} filled")
            except Exception as e:   # the output is written: the picture's failure is a warning
                errors[kind] = cli._error_message(e)
    return dict(doc=cli._json_safe(doc), text=str(f.res.report) if settings["verbose"] else None,
                picture_error=errors["curvature"], zebra_error=errors["zebra"])


def cmd_batch(args, log) -> int:
    """``fill`` over several files or folders into the folder OUT."""
    from .cli import PROG, _fill_options, _one_line, _write_json
    jobs = _plan(args, log)
    n, workers = len(jobs), min(args.jobs, len(jobs))
    log(f"filling {n} file{'s' if n != 1 else ''} into {args.output} "
        f"({workers} worker process{'es' if workers != 1 else ''})")
    settings = dict(options=_fill_options(args), hole=args.hole, read_timeout=args.read_timeout,
                    verbose=args.verbose)
    rows = [_Row(j) for j in jobs]
    bar = _Progress([j.name for j in jobs], args.quiet)

    def on_result(i: int, r: TaskResult) -> None:
        rows[i] = row = _row(jobs[i], r)
        bar.finished(i, row)
    t0 = time.perf_counter()
    try:
        WorkerPool(_fill_task, settings, workers).run(
            [(j.index, (str(j.src), str(j.out), str(j.png) if j.png else None,
                        str(j.zebra) if j.zebra else None)) for j in jobs],
            on_event=bar.event, on_result=on_result)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    print(_table(rows, wall, workers))
    if args.verbose:
        for row in rows:
            if row.text is not None:
                print(f"\n{row.job.name}:\n{row.text}")
    if args.report is not None:
        _write_json(args.report, _batch_doc(args, jobs, rows, wall, workers), "report")
        log(f"wrote {args.report}")
    for row in rows:
        if row.picture_error:
            print(f"{PROG}: warning: {row.job.name}: no picture: {row.picture_error}", file=sys.stderr)
        if row.zebra_error:
            print(f"{PROG}: warning: {row.job.name}: no zebra picture: {row.zebra_error}", file=sys.stderr)
        if args.debug and row.traceback:
            print(f"{row.job.name}:\n{row.traceback}", file=sys.stderr)
    missed = [r for r in rows if r.status == MISSED]
    failed = [r for r in rows if r.status == FAILED]
    if missed:
        print(f"{PROG}: warning: {len(missed)} of {n} files miss the tolerances or are not valid solids "
              "(see the table; --strict makes this an error)", file=sys.stderr)
    if failed:
        which = ", ".join(r.job.name for r in failed[:5]) + (", ..." if len(failed) > 5 else "")
        print(f"{PROG}: error: {len(failed)} of {n} file{'s' if n != 1 else ''} failed ({_one_line(which)}); "
              "see the table", file=sys.stderr)
        return 1
    return 0


def _row(job: _Job, r: TaskResult) -> _Row:
    """A file's row from its task's result."""
    row = _Row(job, seconds=r.seconds, traceback=r.traceback)
    if r.kind != "done":
        row.reason = r.message or "failed"
        return row
    doc = r.value["doc"]
    row.doc, row.text, row.picture_error = doc, r.value["text"], r.value["picture_error"]
    row.zebra_error = r.value["zebra_error"]
    row.status = OK if doc["ok"] else MISSED
    row.holes = len(doc["holes"])
    return row


def _short_reason(row: _Row) -> str:
    """The reason without the leading input path the messages start with (the table names the file)."""
    msg = row.reason
    for prefix in (f"{row.job.src}: ", f"{row.job.name}: "):
        if msg.startswith(prefix):
            return msg[len(prefix):]
    return msg


def _max_angle(doc: dict) -> float | None:
    angs = [e["angle_deg"] for e in doc["edges"] if e["continuity"] != "G0" and e["angle_deg"] is not None]
    return max(angs) if angs else None


def _table(rows: list[_Row], wall: float, workers: int) -> str:
    """Per file: status, holes filled, max gap, max angle, seconds, the output or the reason."""
    w = max([len("file")] + [len(r.job.name) for r in rows])
    lines = [f"{'file':<{w}}  {'status':<16} {'holes':>5} {'max gap':>10} {'max angle':>10} {'time(s)':>8}  "
             "output / reason"]
    for r in rows:
        if r.doc is None:
            figures = f"{'-':>5} {'-':>10} {'-':>10}"
            what = _short_reason(r)
        else:
            ang = _max_angle(r.doc)
            figures = f"{r.holes:5d} {r.doc['max_gap']:10.2e} " + (f"{ang:10.5f}" if ang is not None else f"{'-':>10}")
            what = r.doc["output"]
        lines.append(f"{r.job.name:<{w}}  {r.status:<16} {figures} {r.seconds:8.2f}  {what}")
    count = {s: sum(r.status == s for r in rows) for s in (OK, MISSED, FAILED)}
    holes = sum(r.holes for r in rows)
    lines.append(f"{len(rows)} file{'s' if len(rows) != 1 else ''}: {count[OK]} ok, {count[MISSED]} missed tolerance, "
                 f"{count[FAILED]} FAILED; {holes} hole{'s' if holes != 1 else ''} filled in {wall:.1f} s "
                 f"({workers} worker process{'es' if workers != 1 else ''})")
    return "\n".join(lines)


def _batch_doc(args, jobs: list[_Job], rows: list[_Row], wall: float, workers: int) -> dict:
    """The JSON report of a batch: options, a summary, and per file (input order) its
    status and, when filled, the single-file report's figures, else its error."""
    from .cli import _fill_options
    files = []
    for r in rows:
        entry: dict[str, Any] = dict(input=str(r.job.src), output=None, status=r.status, error=None,
                                     seconds=r.seconds, holes_filled=r.holes)
        if r.doc is None:
            entry.update(ok=False, error=r.reason)
        else:
            entry.update({k: v for k, v in r.doc.items() if k != "input"})
            if r.job.png is not None:
                entry.update(picture=None if r.picture_error else str(r.job.png), picture_error=r.picture_error)
            if r.job.zebra is not None:
                entry.update(zebra=None if r.zebra_error else str(r.job.zebra), zebra_error=r.zebra_error)
        files.append(entry)
    count = {s: sum(r.status == s for r in rows) for s in (OK, MISSED, FAILED)}
    return dict(inputs=[str(j.src) for j in jobs], output_folder=str(args.output),
                options=dict(_fill_options(args), jobs=args.jobs, format=args.format,
                             read_timeout=args.read_timeout),
                summary=dict(files=len(rows), ok=count[OK], missed_tolerance=count[MISSED], failed=count[FAILED],
                             holes_filled=sum(r.holes for r in rows), seconds=wall, workers=workers),
                files=files)


# --------------------------------------------------------------------------- progress

class _Progress:
    """Progress over the files and their holes on stderr: on a terminal one line redrawn
    with ``\\r`` (a bar, files done, holes filled, failures, the files being filled) and a
    line per failed file; elsewhere a plain line per hole and per file.  Nothing when quiet."""

    BAR = 24

    def __init__(self, names: list[str], quiet: bool, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.names, self.quiet = names, quiet
        try:
            self.tty = not quiet and self.stream.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.done = self.failed = self.holes = 0
        self.running: dict[int, list] = {}    # file -> [holes filled, holes to fill or None]
        self.t0 = time.perf_counter()
        self.drawn = False

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def _line(self, text: str) -> None:
        if self.quiet:
            return
        if self.tty and self.drawn:
            self._write("\r\x1b[K")
            self.drawn = False
        self._write(text + "\n")

    def _draw(self) -> None:
        if not self.tty:
            return
        n = len(self.names)
        part = sum(d / t for d, t in self.running.values() if t)
        filled = int(self.BAR * min(1.0, (self.done + part) / n)) if n else self.BAR
        text = (f"[{'#' * filled}{'.' * (self.BAR - filled)}] {self.done}/{n} files, {self.holes} "
                f"hole{'s' if self.holes != 1 else ''}" + (f", {self.failed} failed" if self.failed else "") +
                f", {time.perf_counter() - self.t0:.0f} s")
        if self.running:
            text += " | " + ", ".join(f"{self.names[i]} " + (f"{d}/{t}" if t else "reading")
                                      for i, (d, t) in sorted(self.running.items()))
        width = shutil.get_terminal_size((80, 24)).columns - 1
        self._write("\r\x1b[K" + text[:max(width, 20)])
        self.drawn = True

    def event(self, i: int, ev: tuple) -> None:
        """A worker's event for file ``i``: ("started",), ("holes", n), ("hole", done, total, info)."""
        if ev[0] == "started":
            self.running[i] = [0, None]
        elif ev[0] == "holes":
            self.running[i] = [0, ev[1]]
        elif ev[0] == "hole":
            _, done, total, info = ev
            self.running[i] = [done, total]
            self.holes += 1
            if not self.tty:
                self._line(f"{self.names[i]}: hole {done}/{total} filled in {info['seconds']:.2f} s "
                           f"(max gap {info['max_gap']:.2e}, max angle {info['max_angle_deg']:.5f} deg)")
        self._draw()

    def finished(self, i: int, row: _Row) -> None:
        """File ``i`` ended with ``row``."""
        self.running.pop(i, None)
        self.done += 1
        n = len(self.names)
        if row.status == FAILED:
            self.failed += 1
            self._line(f"[{self.done}/{n}] {self.names[i]}: FAILED: {_short_reason(row)}")
        elif not self.tty:
            self._line(f"[{self.done}/{n}] {self.names[i]}: {row.status}, {row.holes} "
                       f"hole{'s' if row.holes != 1 else ''} in {row.seconds:.2f} s")
        self._draw()

    def close(self) -> None:
        if self.tty and self.drawn:
            self._write("\n")
            self.drawn = False
