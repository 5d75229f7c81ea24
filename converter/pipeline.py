"""The whole conversion: run the stages in order and write the result atomically.

The stages, in order (STAGES): read (formats.obj), map (map_parts, then units.to_metres),
joints (extract_joints), rest (rest_pose), build (build_humanoid), animate (animate),
write (scene), validate (validate), save (the encoding from formats, written atomically).
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from lxml import etree

from . import formats
from .animate import animate, can_salute
from .build_humanoid import build_humanoid, humanoid_name
from .errors import ConversionError
from .extract_joints import extract_joints
from .map_parts import map_parts, part_map
from .model import Figure, Humanoid, Motion, Skeleton
from .options import Options, is_motion_clip
from .rest_pose import place
from .scene import ELEMENTS, X3D_VERSIONS, with_motion, x3d_document
from .units import to_metres
from .validate import Report, load_schema, schema_file, validate

__all__ = ["Options", "Result", "STAGES", "build", "check_writable", "convert", "output_settings", "write_atomically",
           "write_files_atomically"]

FILE_MODE = 0o666  # an output's permissions, less the umask, as open() gives a new file

# The stages in order, with their rough share of a big conversion's time in percent (bench/perf.py)
STAGES = {"read": 34, "map": 3, "joints": 15, "rest": 2, "build": 6, "animate": 6, "write": 20, "validate": 6, "save": 10}


@dataclass
class Result:
    """What a conversion made; report and schema are None until convert() has validated the tree."""

    figure: Figure
    skeleton: Skeleton
    humanoid: Humanoid
    motion: Motion | None
    tree: etree._ElementTree
    warnings: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)  # stage -> seconds
    report: Report | None = None  # the validation's, set by convert()
    schema: Path | None = None  # the XSD validation used, if any


class _Clock:
    """Times the stages and tells a progress callback as each one starts."""

    def __init__(self, progress: Callable[[str], None] | None):
        self.timings: dict[str, float] = {}
        self._progress = progress
        self._stage, self._start = None, time.perf_counter()

    def start(self, stage: str) -> None:
        self.stop()
        self._stage, self._start = stage, time.perf_counter()
        if self._progress:
            self._progress(stage)

    def stop(self) -> None:
        if self._stage is not None:
            self.timings[self._stage] = time.perf_counter() - self._start
            self._stage = None


def convert(source: str | Path, target: str | Path | None, options: Options | None = None,
            progress: Callable[[str], None] | None = None) -> Result:
    """Convert one OBJ file to an X3D (or glTF) file; with target None, only build and check the document.

    ``progress`` is called with each stage's name (STAGES) as it starts.
    """
    options = options or Options()
    clock = _Clock(progress)
    if target is not None:
        check_writable(target)
    encode = _encoder(target) if target is not None else None
    if encode is not None:
        fmt, name = formats.encoding_of(target), Path(target).name
        for companion in formats.companion_files(fmt, name, **output_settings(options)):  # a .gltf's NAME.bin
            check_writable(Path(target).with_name(companion))
    schema_path = schema_file(options.x3d_version, options.schema)
    schema_loader = _Background(load_schema, schema_path, ELEMENTS) if schema_path else None
    result = build(source, options, clock)
    clock.start("validate")
    schema = schema_loader.result() if schema_loader else None
    report = validate(result.tree, schema, str(target or source), result.humanoid)
    result.report, result.schema, result.timings = report, schema_path, clock.timings
    result.warnings += [warning.message for warning in report.warnings]
    if not report.ok:
        first = report.problems[0]
        more = f" (and {len(report.problems) - 1} more)" if len(report.problems) > 1 else ""
        raise ConversionError(f"the X3D document fails validation: {first}{more}", str(target or source))
    if encode is not None:
        clock.start("save")
        write_files_atomically(target, formats.output_writers(fmt, result, name, **output_settings(options)))
    clock.stop()
    return result


def build(source: str | Path, options: Options, clock: _Clock | None = None) -> Result:
    """Every stage up to the X3D tree, without validating or writing it: a Result without a report."""
    clock = clock or _Clock(None)
    version = X3D_VERSIONS[options.x3d_version]
    read = formats.reader_for(source) or formats.READERS[".obj"]
    clock.start("read")
    mesh = read(source, max_input=options.max_input)
    clock.start("map")
    figure = map_parts(mesh, version.hanim, part_map(version.hanim, options.part_map))
    figure = to_metres(figure, options.units, options.up)
    clock.start("joints")
    skeleton = extract_joints(figure)
    clock.start("rest")
    figure, skeleton = place(figure, skeleton, options.rest_pose)
    clock.start("build")
    units = figure.units
    info = [
        f"height={figure.height:.3f}",
        f"source={Path(source).name}",
        f"sourceUnits={units.name}" + (" (detected)" if units.detected else ""),
    ]
    humanoid = build_humanoid(figure, skeleton, options.name or humanoid_name(str(source)), info,
                              options.skin, options.smooth_weights)
    warnings = list(humanoid.warnings)
    animation = options.animation
    if animation == "salute" and not can_salute(humanoid):
        warnings.append("no salute: the figure lacks a right arm or a head")
        animation = None
    # the document without the motion, written while the motion is solved (bench/RUNTIME.md)
    document = _Background(x3d_document, humanoid, None, options.x3d_version, None, {"source": Path(source).name})
    clock.start("animate")
    try:
        motion = animate(humanoid, animation, _mocap_settings(options))
    except BaseException:
        document.join()  # no writer left running behind the error (batch workers go on to the next file)
        raise
    clock.start("write")
    tree = document.result()
    if motion is not None:
        view = humanoid.view_bounds if humanoid.view_bounds is not None else humanoid.bounds
        tree = with_motion(tree, motion, options.motion_node, view)
        warnings += motion.warnings
    clock.stop()
    return Result(figure, skeleton, humanoid, motion, tree, warnings=warnings, timings=clock.timings)


def _mocap_settings(options: Options):
    """A BVH clip's settings, for a clip only: the motion-capture modules load only for one."""
    if not is_motion_clip(options.animation):
        return None
    from .animate.mocap import MocapSettings

    return MocapSettings(options.motion_map, options.key_tolerance)


def _encoder(target: str | Path):
    encode = formats.encoder_for(target)
    if encode is None:
        known = ", ".join(formats.ENCODERS)
        raise ConversionError(f"unknown output format; the file name must end in {known}", str(target))
    return encode


def check_writable(target: str | Path) -> None:
    """Fail before any work when the output cannot be written."""
    path = Path(target)
    if path.is_dir():
        raise ConversionError("the output is a directory", str(path))
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ConversionError("the output folder does not exist", str(path))
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConversionError("the output folder is not writable", str(path))
    if path.exists() and not os.access(path, os.W_OK):
        raise ConversionError("the output file is not writable", str(path))


def write_atomically(target: str | Path, data: bytes) -> None:
    """Write to a temporary file beside the target, then rename it: never a partial file."""
    write_files_atomically(target, {Path(target).name: data})


def output_settings(options: Options) -> dict:
    """The options the encoders take (formats.output_files)."""
    return {"xite_url": options.xite_url, "gltf_buffer": options.gltf_buffer}


def write_files_atomically(target: str | Path, files: dict[str, bytes | Callable]) -> None:
    """Write the output and the files beside it ({file name: bytes, or a function that writes them
    into an open binary file}, the output's own name among them), each to a temporary file first,
    then renamed, the output last: a failure leaves none."""
    path = Path(target)
    temporaries, renamed = [], []
    try:
        for name, data in files.items():
            temporaries.append((_temporary_copy(path.with_name(name), data), path.with_name(name)))
        for temporary, final in sorted(temporaries, key=lambda pair: pair[1] == path):
            os.replace(temporary, final)
            renamed.append(final)
    except BaseException as e:
        _discard([t for t, _ in temporaries] + [r for r in renamed if r != path])
        if isinstance(e, OSError):
            raise ConversionError(f"cannot write the output: {e.strerror}", str(path)) from None
        raise


def _temporary_copy(path: Path, data: bytes | Callable) -> str:
    """data in a new temporary file beside path, with a new file's permissions; its name."""
    folder = path.parent if str(path.parent) else Path(".")
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise ConversionError(f"cannot write the output: {e.strerror}", str(path)) from None
    try:
        with os.fdopen(handle, "wb") as f:
            data(f) if callable(data) else f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, FILE_MODE & ~umask)
    except BaseException as e:
        _discard([temporary])
        if isinstance(e, OSError):
            raise ConversionError(f"cannot write the output: {e.strerror}", str(path)) from None
        raise
    return temporary


def _discard(paths) -> None:
    for path in paths:
        if os.path.exists(path):
            os.unlink(path)


class _Background:
    """Run function(*args) in a thread; result() waits and hands over its value or its error."""

    def __init__(self, function, *args):
        self._value = self._error = None
        self._thread = threading.Thread(target=self._run, args=(function, args), daemon=True)
        self._thread.start()

    def _run(self, function, args):
        try:
            self._value = function(*args)
        except BaseException as e:  # handed to the caller in result()
            self._error = e

    def join(self) -> None:
        self._thread.join()

    def result(self):
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value
