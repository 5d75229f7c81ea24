"""Biovision Hierarchy (BVH) motion capture: read a clip's HIERARCHY and MOTION sections into a Clip.

The hierarchy is read line by line (ROOT, JOINT, End Site, OFFSET, CHANNELS, braces; any
indentation; a joint's name is the rest of its line, spaces and all). The frames are read as
one block by numpy: each line's value count from the positions of its tokens, all the numbers in
one call, and the first bad line is found only when something is wrong. Errors name the line.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConversionError
from ..model import Clip
from .obj import _NEWLINE, _parse_floats, _plain_text, _positions, _token_bounds, _token_counts, read_bytes

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
OFFSET_SIZE = 3  # numbers after OFFSET
SHOWN_TOKEN = 40  # characters of a bad token that a message shows


def read(path: str | Path) -> Clip:
    """Read a BVH file into a Clip, or raise a ConversionError naming the file and the line."""
    path = Path(path)
    return parse(read_bytes(path, "a BVH"), str(path))


def parse(data: bytes, source: str = "<bvh>") -> Clip:
    """Parse the bytes of a BVH file."""
    if b"\x00" in data:
        raise ConversionError("binary data (NUL byte), not a BVH text file", source, data.count(b"\n", 0, data.find(b"\x00")) + 1)
    data = _plain_text(data)
    text = data.decode("utf-8", "replace")
    lines = text.split("\n")
    hierarchy = _Hierarchy(source)
    motion_line = hierarchy.read(lines)
    frame_count, frame_time, first_data = _motion_header(lines, motion_line, source)
    start = _line_offset(data, first_data)
    frames = _frames(np.frombuffer(data, dtype=np.uint8)[start:], first_data + 1, frame_count,
                     sum(len(c) for c in hierarchy.channels), source)
    return Clip(source, hierarchy.names, np.array(hierarchy.parents, dtype=np.int64),
                np.array(hierarchy.offsets, dtype=float).reshape(-1, OFFSET_SIZE), hierarchy.channels, hierarchy.lines,
                np.array(hierarchy.site_parents, dtype=np.int64),
                np.array(hierarchy.site_offsets, dtype=float).reshape(-1, OFFSET_SIZE), frames, frame_time)


@dataclass
class _Hierarchy:
    """The joints as the HIERARCHY section declares them, read into parallel lists."""

    source: str
    names: list[str] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)
    offsets: list[list[float]] = field(default_factory=list)
    channels: list[tuple[str, ...]] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)
    site_parents: list[int] = field(default_factory=list)
    site_offsets: list[list[float]] = field(default_factory=list)

    def read(self, lines: list[str]) -> int:
        """Read the hierarchy; the index of the MOTION line."""
        stack: list[tuple[str, int]] = []  # the open blocks: ("joint", index) or ("site", index)
        pending: tuple[str, int] | None = None  # a block declared, its brace not yet seen
        seen_header, last = False, 1
        for number, raw in enumerate(lines, 1):
            words = raw.split()
            if not words:
                continue
            keyword, last = words[0], number
            if keyword == "MOTION":
                self._check_closed(stack, pending, number)
                return number - 1
            if keyword == "HIERARCHY" and not seen_header and not self.names:
                seen_header = True
            elif keyword in ("ROOT", "JOINT"):
                pending = self._joint(keyword, raw, words, stack, pending, number)
            elif keyword == "End":
                pending = self._site(stack, pending, number)
            elif set(keyword) <= set("{}"):
                pending = self._braces(raw, stack, pending, number)
            elif keyword == "OFFSET":
                self._offset(words, stack, pending, number)
            elif keyword == "CHANNELS":
                self._channels(words, stack, pending, number)
            else:
                raise self._fail(f"'{keyword[:SHOWN_TOKEN]}' is no BVH hierarchy statement", number)
        if not self.names:
            raise self._fail("no HIERARCHY with a ROOT joint: not a BVH file", 1)
        raise self._fail("no MOTION section after the hierarchy", last)

    def _fail(self, message: str, line: int) -> ConversionError:
        return ConversionError(message, self.source, line)

    def _joint(self, keyword, raw, words, stack, pending, number) -> tuple[str, int]:
        name = raw.strip()[len(keyword):].strip().rstrip("{").strip()
        if pending is not None:
            raise self._fail("a joint starts before the last one's '{'", number)
        if keyword == "ROOT" and (self.names or stack):
            raise self._fail("a second ROOT: only one skeleton per file is read", number)
        if keyword == "JOINT" and (not stack or stack[-1][0] != "joint"):
            raise self._fail("a JOINT outside any joint's braces", number)
        if not name:
            raise self._fail(f"{keyword} without a name", number)
        if name in self.names:
            raise self._fail(f"two joints are named {name!r}", number)
        self.names.append(name)
        self.parents.append(stack[-1][1] if stack else -1)
        self.offsets.append([0.0, 0.0, 0.0])
        self.channels.append(())
        self.lines.append(number)
        declared = ("joint", len(self.names) - 1)
        if raw.rstrip().endswith("{"):
            stack.append(declared)
            return None
        return declared

    def _site(self, stack, pending, number) -> tuple[str, int]:
        if pending is not None or not stack or stack[-1][0] != "joint":
            raise self._fail("an End Site outside any joint's braces", number)
        self.site_parents.append(stack[-1][1])
        self.site_offsets.append([0.0, 0.0, 0.0])
        return ("site", len(self.site_parents) - 1)

    def _braces(self, raw, stack, pending, number):
        for brace in raw.split():
            for char in brace:
                if char == "{":
                    if pending is None:
                        raise self._fail("a '{' that opens no joint", number)
                    stack.append(pending)
                    pending = None
                elif not stack:
                    raise self._fail("a '}' that closes nothing", number)
                else:
                    stack.pop()
        return pending

    def _current(self, stack, pending, number, what: str) -> tuple[str, int]:
        if pending is not None:
            raise self._fail(f"{what} before the joint's '{{'", number)
        if not stack:
            raise self._fail(f"{what} outside any joint's braces", number)
        return stack[-1]

    def _offset(self, words, stack, pending, number) -> None:
        kind, index = self._current(stack, pending, number, "OFFSET")
        values = _numbers(words[1:], OFFSET_SIZE, "OFFSET", self.source, number)
        (self.offsets if kind == "joint" else self.site_offsets)[index] = values

    def _channels(self, words, stack, pending, number) -> None:
        kind, index = self._current(stack, pending, number, "CHANNELS")
        if kind != "joint":
            raise self._fail("an End Site has no CHANNELS", number)
        if len(words) < 2 or not words[1].isdigit():
            raise self._fail("CHANNELS needs a count, then that many channel names", number)
        names = tuple(words[2:])
        if int(words[1]) != len(names):
            raise self._fail(f"CHANNELS says {words[1]} channels and names {len(names)}", number)
        for name in names:
            if name not in CHANNEL_NAMES:
                raise self._fail(f"unknown channel {name[:SHOWN_TOKEN]!r}; channels are {', '.join(CHANNEL_NAMES)}", number)
        if len(set(names)) != len(names):
            raise self._fail("a channel is named twice", number)
        self.channels[index] = names

    def _check_closed(self, stack, pending, number) -> None:
        if not self.names:
            raise self._fail("MOTION before any joint: no HIERARCHY", number)
        if stack or pending is not None:
            raise self._fail("MOTION before the hierarchy's braces are closed", number)


def _numbers(words: list[str], count: int, what: str, source: str, line: int) -> list[float]:
    if len(words) != count:
        raise ConversionError(f"{what} needs {count} numbers, this line has {len(words)}", source, line)
    try:
        values = [float(w) for w in words]
    except ValueError:
        bad = next(w for w in words if not _is_number(w))
        raise ConversionError(f"{what} values must be numbers, not '{bad[:SHOWN_TOKEN]}'", source, line) from None
    if not np.isfinite(values).all():
        raise ConversionError(f"{what} values must be finite, not NaN or infinity", source, line)
    return values


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def _motion_header(lines: list[str], motion: int, source: str) -> tuple[int, float, int]:
    """Frames: N and Frame Time: T after MOTION; the index of the line after them."""
    found: dict[str, tuple[str, int]] = {}
    index, last = motion + 1, motion + 1
    while index < len(lines) and len(found) < 2:
        text = lines[index].strip()
        index += 1
        if not text:
            continue
        last = index
        key, colon, value = text.partition(":")
        key = " ".join(key.split()).lower()
        if not colon or key not in ("frames", "frame time"):
            raise ConversionError("MOTION needs 'Frames: N' and 'Frame Time: SECONDS' first", source, index)
        found[key] = (value.strip(), index)
    if len(found) < 2:
        raise ConversionError("MOTION needs 'Frames: N' and 'Frame Time: SECONDS' first", source, last)
    (count_text, count_line), (time_text, time_line) = found["frames"], found["frame time"]
    if not count_text.isdigit():
        raise ConversionError(f"Frames must be a whole number, not {count_text[:SHOWN_TOKEN]!r}", source, count_line)
    if int(count_text) == 0:
        raise ConversionError("the clip has zero frames", source, count_line)
    try:
        frame_time = float(time_text)
    except ValueError:
        raise ConversionError(f"Frame Time must be a number of seconds, not {time_text[:SHOWN_TOKEN]!r}", source, time_line) from None
    if not np.isfinite(frame_time) or frame_time <= 0:
        raise ConversionError(f"Frame Time must be positive seconds, not {time_text[:SHOWN_TOKEN]}", source, time_line)
    return int(count_text), frame_time, index


def _line_offset(data: bytes, line_index: int) -> int:
    """The byte offset where the line of the given 0-based index starts."""
    newlines = _positions(np.frombuffer(data, dtype=np.uint8), _NEWLINE)
    return len(data) if line_index > len(newlines) else (0 if line_index == 0 else int(newlines[line_index - 1]) + 1)


def _frames(chunk: np.ndarray, first_line: int, count: int, width: int, source: str) -> np.ndarray:
    """The frame rows: one line of ``width`` numbers per frame, blank lines passed over."""
    ends = np.r_[_positions(chunk, _NEWLINE), len(chunk)]
    token_starts, token_ends = _token_bounds(chunk)
    values_per_line = _token_counts(token_starts, ends)
    data_lines = np.flatnonzero(values_per_line)
    line_of = lambda i: first_line + int(i)  # noqa: E731
    wrong = np.flatnonzero(values_per_line[data_lines] != width)
    if len(wrong):
        at = data_lines[wrong[0]]
        raise ConversionError(f"frame {wrong[0] + 1} has {values_per_line[at]} values, and the hierarchy has "
                              f"{width} channels", source, line_of(at))
    if len(data_lines) > count:
        raise ConversionError(f"more frames than the {count} that Frames says", source, line_of(data_lines[count]))
    if len(data_lines) < count:
        at = data_lines[-1] if len(data_lines) else 0
        raise ConversionError(f"the file ends after {len(data_lines)} of the {count} frames that Frames says", source,
                              line_of(at) if len(data_lines) else first_line - 1)
    if width == 0:
        return np.zeros((count, 0))
    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=DeprecationWarning)
        numbers = _parse_floats(chunk, token_starts, token_ends)
    if numbers is None or len(numbers) != count * width:
        raise _first_unparsable(chunk, ends, data_lines, first_line, source)
    rows = numbers.reshape(count, width)
    finite = np.isfinite(rows).all(axis=1)
    if not finite.all():
        bad = int(np.argmax(~finite))
        raise ConversionError(f"frame {bad + 1} holds a value that is not finite (NaN or infinity)", source,
                              line_of(data_lines[bad]))
    return rows


def _first_unparsable(chunk, ends, data_lines, first_line, source) -> ConversionError:
    starts = np.r_[0, ends[:-1] + 1]
    for i in data_lines.tolist():
        for word in chunk[starts[i]:ends[i]].tobytes().decode("utf-8", "replace").split():
            if not _is_number(word):
                return ConversionError(f"frame values must be numbers, not '{word[:SHOWN_TOKEN]}'", source, first_line + i)
    return ConversionError("frame values must be numbers", source, first_line)
