"""Convert many figures at once, in parallel processes, and keep going past the bad ones.

Each worker process converts one file at a time with an equal share of the thread budget
(runtime.workers(), $POSER2HANIM_THREADS); bench/RUNTIME.md says why processes.

Outputs are OUTDIR/<stem>.<ext>; with --recursive, a file found in a folder's subfolder keeps its
place under OUTDIR (OUTDIR/<subfolder>/<stem>.<ext>).  Inputs whose outputs would have the same name (a/body.obj and
b/body.obj, or Body.obj and body.obj on a case-insensitive disk) are not converted over one
another: the first in the given order is converted, each later one fails with a message that
names the first.
"""

from __future__ import annotations

import concurrent.futures
import glob
import multiprocessing
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from . import formats
from .errors import ConversionError
from .jobs import Extras, one_line, run_conversion
from .options import Options
from .runtime import workers

READY_TIMEOUT = 120.0  # seconds a worker waits for the others to start before it begins anyway


@dataclass
class Task:
    source: str
    target: str
    extras: Extras = field(default_factory=Extras)
    error: str | None = None  # set when the file cannot be converted at all (a clash of names)


@dataclass
class Outcome:
    source: str
    target: str
    error: str | None = None  # the one-line FILE:LINE: message
    warnings: list[str] = field(default_factory=list)
    seconds: float = 0.0
    process: int = 0  # the id of the process that converted it
    threads: int = 0  # the threads that process had for array work

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass
class Summary:
    outcomes: list[Outcome]
    jobs: int

    @property
    def converted(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.ok]

    @property
    def failed(self) -> list[Outcome]:
        return [o for o in self.outcomes if not o.ok]


def input_files(paths: list[str | Path], recursive: bool = False) -> tuple[list[tuple[str, str]], list[str]]:
    """The files to convert, each with the subfolder of OUTDIR its output goes in: each file given;
    a folder's OBJ files (and, recursively, its subfolders'); a pattern's matches, where the shell
    left one unexpanded.  Also a note for each folder or pattern that gave none; a
    ConversionError when nothing at all matches."""
    found, empty = [], []
    for given in map(str, paths):
        path = Path(given)
        if path.is_dir():
            files = sorted(p for p in path.glob("**/*" if recursive else "*") if p.is_file() and formats.reader_for(p))
            found += [(str(p), str(p.parent.relative_to(path)) if recursive else "") for p in files]
            empty += [] if files else [f"{given}: no OBJ file ({', '.join(formats.READERS)}) in this folder"
                                       + ("" if recursive else "; -r looks in its subfolders too")]
        elif not path.exists() and glob.has_magic(given):
            matches = sorted(glob.glob(given, recursive=recursive))
            found += [(m, "") for m in matches]
            empty += [] if matches else [f"{given}: the pattern matches no file"]
        else:
            found.append((given, ""))
    if not found:
        raise ConversionError("; ".join(empty) if empty else "no input files")
    return found, empty


def stem(path: str | Path) -> str:
    """The file name without its input extension: body.obj.gz -> body."""
    name = Path(path).name
    suffix = formats.input_suffix(name)
    return name[: -len(suffix)] if suffix and len(name) > len(suffix) else Path(name).stem


def plan(sources: list[str | tuple[str, str]], outdir: str | Path, fmt: str = "x3d", report: str | None = None,
         preview: bool = False) -> list[Task]:
    """A task per input, in order: its output path and extras, or why it cannot be converted."""
    tasks, taken = [], {}
    for item in sources:
        source, folder = item if isinstance(item, tuple) else (item, "")
        base = Path(outdir) / folder / stem(source)
        task = Task(source, f"{base}.{fmt}", Extras(report=f"{base}.joints.{report}" if report else None,
                                                     preview=f"{base}.png" if preview else None))
        key = task.target.casefold()  # a case-insensitive disk would write both to one file
        if key in taken:
            task.error = str(ConversionError(f"its output {task.target} is also that of {taken[key]}; "
                                             "rename one or convert it on its own", source))
        else:
            taken[key] = source
        tasks.append(task)
    return tasks


def run_batch(tasks: list[Task], options: Options, jobs: int | None = None,
              done: Callable[[Outcome], None] = lambda outcome: None) -> Summary:
    """Convert every task, jobs at a time (default: one per core), each in a worker process
    (in this process when jobs is 1); ``done`` hears of each file as it finishes."""
    outcomes: dict[int, Outcome] = {}
    runnable = []
    for i, task in enumerate(tasks):
        if task.error is not None:
            outcomes[i] = Outcome(task.source, task.target, task.error)
            done(outcomes[i])
        else:
            runnable.append(i)
    jobs = max(1, min(jobs or workers(), len(runnable) or 1))
    if jobs == 1:
        for i in runnable:
            outcomes[i] = convert_task(tasks[i], options)
            done(outcomes[i])
    else:
        outcomes.update(_in_processes(tasks, runnable, options, jobs, done))
    return Summary([outcomes[i] for i in range(len(tasks))], jobs)


def _in_processes(tasks, runnable, options, jobs, done) -> dict[int, Outcome]:
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: no threads or locks inherited
    ready = context.Barrier(jobs)
    threads = max(1, workers() // jobs)
    outcomes = {}
    with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=context, initializer=_start_worker,
                                                initargs=(threads, ready)) as pool:
        futures = {pool.submit(convert_task, tasks[i], options): i for i in runnable}
        try:
            for future in concurrent.futures.as_completed(futures):
                i = futures[future]
                try:
                    outcomes[i] = future.result()
                except concurrent.futures.process.BrokenProcessPool:
                    outcomes[i] = Outcome(tasks[i].source, tasks[i].target,
                                          f"{tasks[i].source}: the worker process died (out of memory?)")
                done(outcomes[i])
        except KeyboardInterrupt:
            pool.shutdown(wait=True, cancel_futures=True)  # the files in hand finish: no output is left half written
            raise
    return outcomes


def _start_worker(threads: int, ready) -> None:
    os.environ["POSER2HANIM_THREADS"] = str(threads)
    os.environ["OMP_NUM_THREADS"] = "1"  # the KD-tree's queries, as in one conversion (geometry.NearestTree)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    from .runtime import tune_memory

    tune_memory()
    # every worker is up before any takes a file, so that -j N converts N files at once from the start
    try:
        ready.wait(READY_TIMEOUT)
    except threading.BrokenBarrierError:
        pass


def convert_task(task: Task, options: Options) -> Outcome:
    """Convert one file; any failure becomes the outcome's one-line message."""
    start = time.perf_counter()
    outcome = Outcome(task.source, task.target, process=os.getpid(), threads=workers())
    try:
        Path(task.target).parent.mkdir(parents=True, exist_ok=True)  # a subfolder of OUTDIR, with --recursive
        result = run_conversion(task.source, task.target, options, extras=task.extras)
        outcome.warnings = list(result.warnings)
    except Exception as e:  # every file's failure is reported, and the batch goes on
        if os.environ.get("POSER2HANIM_DEBUG") and not isinstance(e, (ConversionError, OSError, MemoryError)):
            raise
        named = (isinstance(e, ConversionError) and e.source) or (isinstance(e, OSError) and e.filename)
        outcome.error = one_line(e) if named else f"{task.source}: {one_line(e)}"
    outcome.seconds = time.perf_counter() - start
    return outcome


def prepare_output_dir(outdir: str | Path) -> None:
    """Make OUTDIR if it is missing; fail before any work if it cannot be written to."""
    path = Path(outdir)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConversionError("is a file, not a folder", str(path)) from None
    except OSError as e:
        raise ConversionError(f"cannot make the output folder: {e.strerror}", str(path)) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConversionError("the output folder is not writable", str(path))
