"""One conversion as the command line asks for it: from a file or standard input, to a file or
standard output, with the joint report and the preview picture beside it.

Standard output gets the document only once it is whole and valid, so a failed run never
leaves half a document in a pipe.  Everything else a run says goes to standard error.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable, Iterator

from . import formats
from .errors import ConversionError
from .options import Options
from .pipeline import Result, check_writable, convert, output_settings

STDIO = "-"  # as a file name: standard input or standard output
STDIN_NAME = "<stdin>"  # what messages call standard input


@dataclasses.dataclass
class Extras:
    """Files a conversion writes besides its output: the joint report (.json or .csv) and the
    preview picture (.png)."""

    report: str | Path | None = None
    preview: str | Path | None = None

    def paths(self) -> list[str | Path]:
        return [p for p in (self.report, self.preview) if p is not None]


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name one file: the same path once resolved (links, '..', relative), or
    one file under two names (hard links)."""
    if STDIO in (str(a), str(b)):
        return False
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def named_twice(paths: dict[str, str | Path | None]) -> str | None:
    """Why two of the named paths (IN, OUT, --report, ...) may not be one file, or None."""
    given = [(role, path) for role, path in paths.items() if path is not None]
    for i, (first, a) in enumerate(given):
        for second, b in given[i + 1:]:
            if same_file(a, b):
                what = "would overwrite the input" if first == "IN" else "would write one over the other"
                return f"{first} and {second} name the same file ({b}): that {what}; give them different names"
    return None


def run_conversion(source: str, target: str, options: Options, fmt: str = "x3d", extras: Extras | None = None,
                   progress: Callable[[str], None] | None = None) -> Result:
    """Convert source ('-': standard input) into target ('-': standard output, in format fmt),
    then write the extras.  Every output path is checked before any work."""
    extras = extras or Extras()
    if extras.preview is not None:
        from .preview import require_matplotlib

        require_matplotlib()
    for path in extras.paths():
        check_writable(path)
    if source == STDIO and options.name is None and target != STDIO:
        options = dataclasses.replace(options, name=Path(target).name)  # name it after the output, not "stdin"
    with readable(source) as path:
        if target == STDIO:
            result = convert(path, None, options, progress)
            (data,) = formats.output_files(fmt, result, STDIO, **output_settings(options)).values()
        else:
            result = convert(path, target, options, progress)
        _write_extras(result, extras, source, target)
    if target == STDIO:
        write_stdout(data)
    return result


def _write_extras(result: Result, extras: Extras, source: str, target: str) -> None:
    label_in = STDIN_NAME if source == STDIO else Path(source).name  # as the document's source meta names it
    label_out = "<stdout>" if target == STDIO else Path(target).name
    if extras.report is not None:
        from .report import write_report

        write_report(extras.report, result, label_in, label_out)
    if extras.preview is not None:
        from .preview import LOW_CONFIDENCE, write_preview

        joints = result.skeleton.joints.values()
        low = sum(j.confidence < LOW_CONFIDENCE for j in joints)
        note = f", {low} of low confidence (orange)" if low else ""
        write_preview(extras.preview, result, title=f"{Path(label_in).name}: {len(joints)} joint centres{note}")


@contextlib.contextmanager
def readable(source: str) -> Iterator[str]:
    """A path to read source from: the file itself, or standard input saved to a temporary file
    (the readers take a path), with messages that name <stdin> rather than that file."""
    if source != STDIO:
        yield source
        return
    data = sys.stdin.buffer.read()
    with tempfile.TemporaryDirectory(prefix="poser2hanim-") as folder:
        path = os.path.join(folder, "stdin.obj")  # gzip data is told by its first bytes, not the name
        with open(path, "wb") as f:
            f.write(data)
        try:
            yield path
        except ConversionError as e:
            raise type(e)(e.message.replace(path, STDIN_NAME), STDIN_NAME if e.source == path else e.source,
                          e.line) from None


def write_stdout(data: bytes) -> None:
    """All of data to standard output; a reader that went away (`| head`) is not an error."""
    try:
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
    except BrokenPipeError:
        # keep Python from complaining again when it flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def one_line(error: BaseException) -> str:
    """The one-line message for an error that ends a conversion (FILE:LINE: message where known)."""
    if isinstance(error, ConversionError):
        return str(error)
    if isinstance(error, MemoryError):
        return "out of memory"
    if isinstance(error, OSError):
        return f"{error.filename}: {error.strerror}" if error.filename else str(error)
    return f"internal error: {type(error).__name__}: {error} (set POSER2HANIM_DEBUG=1 for details)"
