"""Wavefront OBJ: read a polygon mesh with its groups (read, parse); write one (mesh_bytes, write_mesh).

The reader works on the whole file as one byte array.  Lines are classified
by their keyword with numpy; the number fields of all lines of one kind are
gathered into one buffer and parsed by numpy in one call; each line's field
count is checked from the positions of its tokens.  No Python code runs per
vertex or per face, except to find and report the first bad line.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import ConversionError
from ..model import Mesh
from ..options import MAX_INPUT
from ..runtime import blockwise
from ._decimal import parse_decimals
from ._input import GZIP_MAGIC, inflate, read_bytes

_SPACE, _NEWLINE, _HASH, _SLASH, _BACKSLASH, _CR = 32, 10, 35, 47, 92, 13
_WHITESPACE = np.zeros(256, dtype=bool)
_WHITESPACE[[9, 10, 11, 12, 13, 32]] = True
_BLANK = np.array([_SPACE], np.uint8)

# Statements that a reader of polygon meshes passes over.
_IGNORED = {
    b"usemtl", b"mtllib", b"s", b"l", b"p", b"vp", b"mg", b"maplib", b"usemap",
    b"cstype", b"deg", b"bmat", b"step", b"curv", b"curv2", b"surf", b"parm",
    b"trim", b"hole", b"scrv", b"sp", b"end", b"con", b"bevel", b"c_interp",
    b"d_interp", b"lod", b"shadow_obj", b"trace_obj", b"ctech", b"stech", b"call", b"csh",
}

V, VT, VN, F, G, O, SKIP = range(7)
USEMTL = 7  # passed over by the geometry; names the material of the faces after it
_KEYWORDS = {b"v": V, b"vt": VT, b"vn": VN, b"f": F, b"g": G, b"o": O}
_KEYWORD_LENGTH = {V: 1, VT: 2, VN: 2, F: 1}
_INDEX_NAMES = {V: "vertex", VT: "texture coordinate", VN: "normal"}
# Beyond this many runs of same-kind lines, gather with a byte mask instead of slices.
_MAX_RUNS = 4096
_BLOCK = 1 << 22  # bytes scanned at a time
WRITTEN_DECIMALS = 6  # digits after the point of the numbers mesh_bytes writes
NO_FACES = "no faces: the file holds no polygon mesh"


def read(path: str | Path, max_input: int = MAX_INPUT) -> Mesh:
    """Read an OBJ file, plain or gzip-compressed, into a Mesh; refuse one whose text is over
    max_input bytes."""
    path = Path(path)
    data = read_bytes(path, "an OBJ", max_input)
    if data[:2] == GZIP_MAGIC:
        data = inflate(data, str(path), max_input)
    return parse(data, str(path), faces_required=True)


def parse(data: bytes, source: str = "<obj>", faces_required: bool = False) -> Mesh:
    """Parse the bytes of an OBJ file; with faces_required, refuse one without faces before its
    numbers are parsed (as the conversion would refuse it after)."""
    _reject_non_text(data, source)
    data = _plain_text(data)
    lines = _Lines(data, source)
    line_count = max(1, len(lines.physical_newlines) + (not data.endswith(b"\n")))
    if faces_required and not np.any(lines.kind == F):
        raise ConversionError(NO_FACES, source, line_count)
    # of a bad vertex and a bad face, the earlier line is reported.  The vertices, then the faces:
    # each parses in blocks over the cores, and their temporaries never coexist (bench/RUNTIME.md).
    # The warning filter is the process's, so it is set once here around both.
    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=DeprecationWarning)
        numbers, faces = _earliest_error(lambda: _vertex_data(lines), lambda: _faces(lines, _groups(lines)))
    vertices, texcoords, normals = numbers
    return Mesh(
        source=source,
        vertices=vertices,
        texcoords=texcoords if len(texcoords) else None,
        normals=normals if len(normals) else None,
        line_count=line_count,
        **faces,
    )


def _vertex_data(lines: "_Lines") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    vertices = _number_rows(lines, V, (3, 4, 6, 7), "vertex", 3)  # x y z [w] or x y z r g b
    _check_finite(lines, vertices)
    texcoords = _number_rows(lines, VT, (1, 2, 3), "texture coordinate", 2)
    normals = _number_rows(lines, VN, (3,), "normal", 3)
    return vertices, texcoords, normals


def _earliest_error(first, second):
    """Both jobs' results, one after the other; when some fail, the error with the earliest line."""
    outcomes = []
    for job in (first, second):
        try:
            outcomes.append((job(), None))
        except ConversionError as error:
            outcomes.append((None, error))
    errors = [e for _, e in outcomes if e is not None]
    if errors:
        raise min(errors, key=lambda e: e.line or 0)
    return [result for result, _ in outcomes]


def _plain_text(data: bytes) -> bytes:
    """Without a UTF-8 byte order mark, and with classic Mac line ends (CR alone) made newlines."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = b"   " + data[3:]  # the same length keeps byte offsets
    if b"\n" not in data and b"\r" in data:
        data = data.replace(b"\r", b"\n")
    return data


def _reject_non_text(data: bytes, source: str) -> None:
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ConversionError("UTF-16 text; save the OBJ as ASCII or UTF-8", source, 1)
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise ConversionError("binary data (NUL byte), not an OBJ text file", source, line)


class _Lines:
    """The lines of an OBJ file: byte ranges, keywords and physical line numbers.

    ``ends`` stop before a comment; ``stops`` are the newline positions.
    """

    def __init__(self, data: bytes, source: str):
        self.source = source
        buf = np.frombuffer(data, dtype=np.uint8)
        newlines = _positions(buf, _NEWLINE)
        self.physical_newlines = newlines
        if data.find(b"\\") >= 0:
            buf = buf.copy()
            newlines = _join_continued_lines(buf, newlines)
        self.buf = buf
        self.starts = np.r_[np.zeros(1, newlines.dtype), newlines + 1]
        self.stops = np.r_[newlines, np.array([len(buf)], newlines.dtype)]
        self.ends = self.stops
        if _has_trailing_comments(data, buf, self.starts):
            self.ends = _comment_starts(buf, self.starts, self.stops)
        self.kind = self._classify()

    def line_number(self, index: int) -> int:
        return int(np.searchsorted(self.physical_newlines, self.starts[index])) + 1

    def text(self, index: int) -> str:
        raw = self.buf[self.starts[index]:self.ends[index]].tobytes()
        return raw.decode("utf-8", "replace").strip()

    def fail(self, index: int, message: str) -> ConversionError:
        return ConversionError(message, self.source, self.line_number(index))

    def of_kind(self, kind: int) -> np.ndarray:
        return np.flatnonzero(self.kind == kind)

    def _classify(self) -> np.ndarray:
        length = self.ends - self.starts
        b0, b1, b2 = (self._head_byte(k, length) for k in range(3))  # each line's first 3 bytes
        blank1, blank2 = _WHITESPACE[b1], _WHITESPACE[b2]
        is_v = b0 == ord("v")
        kind = np.full(len(self.starts), -1, dtype=np.int8)
        kind[is_v & blank1] = V
        kind[is_v & (b1 == ord("t")) & blank2] = VT
        kind[is_v & (b1 == ord("n")) & blank2] = VN
        kind[(b0 == ord("f")) & blank1] = F
        kind[(b0 == ord("g")) & blank1] = G
        kind[(b0 == ord("o")) & blank1] = O
        kind[(length == 0) | ((length == 1) & _WHITESPACE[b0]) | (b0 == _HASH)] = SKIP
        for index in np.flatnonzero(kind < 0).tolist():
            kind[index] = self._classify_slowly(index)
        return kind

    def _head_byte(self, k: int, length: np.ndarray) -> np.ndarray:
        """Each line's byte k, a blank where the line is shorter; one column at a time, as the
        starts' own integers, so that no temporary is several times the starts' size."""
        if not len(self.buf):
            return np.full(len(self.starts), _SPACE, np.uint8)
        byte = self.buf[np.minimum(self.starts + k, len(self.buf) - 1)]
        byte[length <= k] = _SPACE
        return byte

    def _classify_slowly(self, index: int) -> int:
        """Lines with leading blanks, blank lines, and statements that are passed over."""
        raw = self.buf[self.starts[index]:self.ends[index]].tobytes()
        stripped = raw.lstrip()
        if not stripped.strip():
            return SKIP
        keyword = stripped.split(None, 1)[0]
        if keyword in _KEYWORDS:
            self.starts[index] += len(raw) - len(stripped)
            return _KEYWORDS[keyword]
        if keyword == b"usemtl":
            return USEMTL
        if keyword in _IGNORED:
            return SKIP
        shown = keyword[:40].decode("utf-8", "replace").encode("unicode_escape").decode("ascii")
        raise self.fail(index, f"not an OBJ statement: '{shown}'")


def _join_continued_lines(buf: np.ndarray, newlines: np.ndarray) -> np.ndarray:
    """Blank backslash-newline pairs in place, keeping byte offsets and so line numbers."""
    before = buf[np.maximum(newlines - 1, 0)]
    backslash_at = np.where((before == _CR) & (newlines > 1), newlines - 2, newlines - 1)
    continued = (backslash_at >= 0) & (buf[np.maximum(backslash_at, 0)] == _BACKSLASH)
    buf[backslash_at[continued]] = _SPACE
    buf[newlines[continued]] = _SPACE
    return newlines[~continued]


def _has_trailing_comments(data: bytes, buf: np.ndarray, starts: np.ndarray) -> bool:
    """Whether some '#' is not the first byte of its line (the usual comment lines)."""
    hashes = data.count(b"#")
    if not hashes:
        return False
    return hashes != np.count_nonzero(buf[np.minimum(starts, len(buf) - 1)] == _HASH)


def _comment_starts(buf: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """Each line's end: its first '#', or its newline."""
    hashes = np.flatnonzero(buf == _HASH)
    if not len(hashes):
        return stops
    first = hashes[np.minimum(np.searchsorted(hashes, starts), len(hashes) - 1)]
    return np.where((first >= starts) & (first < stops), first, stops)


def _gather(lines: _Lines, index: np.ndarray, kind: int) -> tuple[np.ndarray, np.ndarray]:
    """The number fields of the given lines as one byte array, and each line's end in it."""
    if not len(index):
        return np.zeros(0, np.uint8), np.zeros(0, np.int64)
    breaks = np.flatnonzero(np.diff(index) != 1) + 1
    if len(breaks) >= _MAX_RUNS:
        return _gather_masked(lines, index, kind)
    first = index[np.r_[0, breaks]]
    last = index[np.r_[breaks - 1, len(index) - 1]]
    starts, ends = lines.starts, lines.ends
    # a blank after the last line, so that numpy parses the numbers in place (_parse_piece)
    chunk = np.concatenate([*(lines.buf[s:e] for s, e in zip(starts[first].tolist(), ends[last].tolist())), _BLANK])
    run_offset = np.cumsum(ends[last] - starts[first])
    run_offset -= ends[last] - starts[first]
    shift = np.repeat(run_offset - starts[first], np.diff(np.r_[0, breaks, len(index)]))
    line_start, line_end = starts[index] + shift, ends[index] + shift
    for k in range(_KEYWORD_LENGTH[kind]):
        chunk[line_start + k] = _SPACE
    commented = np.flatnonzero(ends[index] < lines.stops[index]) if ends is not lines.stops else ()
    if len(commented):
        stop = np.minimum(lines.stops[index[commented]] + shift[commented], len(chunk))
        chunk[_ranges_mask(len(chunk), line_end[commented], stop)] = _SPACE
    return chunk, line_end


def _gather_masked(lines: _Lines, index: np.ndarray, kind: int) -> tuple[np.ndarray, np.ndarray]:
    # each range starts with the blank after its keyword, so glued ranges stay apart
    starts = lines.starts[index] + _KEYWORD_LENGTH[kind]
    ends = np.maximum(lines.ends[index], starts)
    chunk = lines.buf[_ranges_mask(len(lines.buf), starts, ends)]
    return chunk, np.cumsum(ends - starts)


def _ranges_mask(size: int, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """A mask of the bytes in the disjoint ranges [starts, ends)."""
    marks = np.zeros(size + 1, dtype=np.int8)
    marks[starts] += 1
    marks[ends] -= 1
    np.cumsum(marks, out=marks)
    return marks[:-1].view(bool)


def _token_bounds(chunk: np.ndarray, with_ends: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Where each whitespace-separated token starts and (with_ends) ends, a block at a time."""
    kind = np.int64 if len(chunk) >= 2**31 else np.int32
    if not len(chunk):
        return np.zeros(0, kind), np.zeros(0, kind) if with_ends else None

    def edges(at: int) -> tuple[np.ndarray, np.ndarray | None]:
        # the byte before the block decides whether its first byte starts a token
        piece = chunk[max(at - 1, 0):at + _BLOCK]
        blank = piece <= _SPACE  # the whitespace bytes, and control bytes that fail to parse anyway
        offset = at if at else 1
        starts = (np.flatnonzero(blank[:-1] > blank[1:]) + offset).astype(kind)
        return starts, (np.flatnonzero(blank[:-1] < blank[1:]) + offset).astype(kind) if with_ends else None

    blocks = range(0, len(chunk), _BLOCK)
    found = blockwise(edges, blocks, len(blocks) > 1)
    head = [np.zeros(1, kind)] if chunk[0] > _SPACE else []
    starts = np.concatenate([*head, *(s for s, _ in found)])
    if not with_ends:
        return starts, None
    tail = [np.array([len(chunk)], kind)] if chunk[-1] > _SPACE else []
    return starts, np.concatenate([*(e for _, e in found), *tail])


def _token_counts(token_starts: np.ndarray, line_ends: np.ndarray) -> np.ndarray:
    """How many tokens each line has, from where the tokens start and the lines end."""
    return np.diff(np.searchsorted(token_starts, line_ends), prepend=0)


def _positions(buf: np.ndarray, byte: int) -> np.ndarray:
    """Where a byte occurs, found a block at a time (small temporaries stay in cache), as int32
    where offsets fit."""
    kind = np.int32 if len(buf) < 2**31 else np.int64
    return np.concatenate([(np.flatnonzero(buf[at:at + _BLOCK] == byte) + at).astype(kind)
                           for at in range(0, len(buf), _BLOCK)] or [np.zeros(0, kind)])


def _parse_floats(chunk: np.ndarray, token_starts: np.ndarray, token_ends: np.ndarray) -> np.ndarray | None:
    """The chunk's numbers as float64: plain decimals by parse_decimals (the common case, fast),
    else by numpy's parser; None where some token is no number."""
    numbers = parse_decimals(chunk, token_starts, token_ends)
    return _parse_numbers(chunk, np.float64) if numbers is None else numbers


def _parse_numbers(chunk: np.ndarray, dtype) -> np.ndarray | None:
    """All whitespace-separated numbers in chunk, or None if something else is there; integers
    are parsed in pieces, one per core (bench/RUNTIME.md)."""
    if not len(chunk):
        return np.zeros(0, dtype)
    pieces = 1 if np.dtype(dtype).kind == "f" or len(chunk) < 8 * _BLOCK else os.cpu_count() or 2
    cuts = [0]
    for k in range(1, pieces):
        blank = np.flatnonzero(chunk[len(chunk) * k // pieces:] <= _SPACE)
        cuts.append(len(chunk) * k // pieces + int(blank[0]) if len(blank) else len(chunk))
    cuts.append(len(chunk))
    # each piece with the blank after it, so that numpy parses it in place (_parse_piece)
    parsed = blockwise(lambda k: _parse_piece(chunk[cuts[k]:cuts[k + 1] + 1], dtype), range(pieces), pieces > 1)
    if any(p is None for p in parsed):
        return None
    if np.dtype(dtype).kind == "i" and all(p.dtype == np.int32 for p in parsed):
        return np.concatenate(parsed)
    return np.concatenate([p.astype(dtype) for p in parsed])


def _parse_piece(piece: np.ndarray, dtype) -> np.ndarray | None:
    """The numbers of a piece; numpy's warning that it stopped early counts as a failure. numpy
    reads an array in place but leaves out a last number that nothing follows: such a piece is
    copied to bytes, which end in a NUL."""
    if not len(piece):
        return np.zeros(0, dtype)
    try:
        numbers = np.fromstring(piece if piece[-1] <= _SPACE else piece.tobytes(), dtype=dtype, sep=" ")
    except (ValueError, DeprecationWarning):
        return None
    if numbers.dtype.kind == "i" and len(numbers) and -2**31 < numbers.min() and numbers.max() < 2**31:
        return numbers.astype(np.int32)  # half the memory for the face indices
    return numbers


def _starts(counts: np.ndarray) -> np.ndarray:
    """Where each of consecutive runs of the given lengths starts."""
    return np.cumsum(counts) - counts


def _number_rows(lines: _Lines, kind: int, allowed: tuple[int, ...], what: str, keep: int) -> np.ndarray:
    index = lines.of_kind(kind)
    chunk, line_ends = _gather(lines, index, kind)
    token_starts, token_ends = _token_bounds(chunk)
    counts = _token_counts(token_starts, line_ends)
    bad = ~np.isin(counts, allowed)
    if bad.any():
        first = int(np.argmax(bad))
        wanted = " or ".join(map(str, allowed))
        raise lines.fail(index[first], f"a {what} needs {wanted} numbers, this line has {counts[first]}")
    numbers = _parse_floats(chunk, token_starts, token_ends)
    if numbers is None or len(numbers) != counts.sum():
        raise _first_unparsable(lines, index, float, f"{what} coordinates must be numbers")
    if not len(counts):
        return np.zeros((0, keep))
    if (counts == counts[0]).all():
        rows = numbers.reshape(-1, int(counts[0]))
    else:
        width = int(counts.max())
        rows = np.zeros((len(counts), width))
        rows[np.repeat(np.arange(len(counts)), counts), np.arange(len(numbers)) - np.repeat(_starts(counts), counts)] = numbers
    if rows.shape[1] < keep:
        rows = np.c_[rows, np.zeros((len(rows), keep - rows.shape[1]))]
    return np.ascontiguousarray(rows[:, :keep])


def _first_unparsable(lines: _Lines, index: np.ndarray, convert, message: str) -> ConversionError:
    for i in index.tolist():
        fields = lines.text(i)[_KEYWORD_LENGTH[int(lines.kind[i])]:].replace("/", " ").split()
        for token in fields:
            try:
                convert(token)
            except ValueError:
                return lines.fail(i, f"{message}, not '{token[:40]}'")
    return lines.fail(int(index[0]), message)


def _check_finite(lines: _Lines, vertices: np.ndarray) -> None:
    finite = np.isfinite(vertices).all(axis=1)
    if not finite.all():
        first = int(np.argmax(~finite))
        raise lines.fail(lines.of_kind(V)[first], f"vertex {first + 1} is not finite (NaN or infinity)")


def _groups(lines: _Lines) -> tuple[np.ndarray, np.ndarray, list[tuple[str, ...]], list[int]]:
    """The g and o statements: their line indices, the group each names, group names and first lines."""
    index = np.flatnonzero((lines.kind == G) | (lines.kind == O))
    names: dict[tuple[str, ...], int] = {}
    first_lines: list[int] = []
    statement_group = np.zeros(len(index), dtype=np.int64)
    for n, i in enumerate(index.tolist()):
        tokens = tuple(lines.text(i).split()[1:]) or ("default",)
        if tokens not in names:
            names[tokens] = len(names)
            first_lines.append(lines.line_number(i))
        statement_group[n] = names[tokens]
    return index, statement_group, list(names), first_lines


def _faces(lines: _Lines, groups) -> dict:
    statement_index, statement_group, group_names, group_lines = groups
    index = lines.of_kind(F)
    chunk, line_ends = _gather(lines, index, F)
    corners = _token_counts(_token_bounds(chunk, with_ends=False)[0], line_ends)
    short = corners < 3
    if short.any():
        first = int(np.argmax(short))
        raise lines.fail(index[first], f"a face needs at least 3 corners, this one has {corners[first]}")
    form = _corner_forms(lines, index, chunk, line_ends, corners)
    chunk[chunk == _SLASH] = _SPACE
    numbers = _parse_numbers(chunk, np.int64)
    del chunk
    stride = np.array([1, 2, 2, 3])[form]
    if numbers is None or len(numbers) != (corners * stride).sum():
        raise _first_unparsable(lines, index, int, "face indices must be whole numbers")
    resolved = {}
    for kind, values in zip((V, VT, VN), _corner_columns(numbers, corners, form, stride)):
        if values is not None:
            defined_before = np.cumsum(lines.kind == kind, dtype=np.int32)[index]
            resolved[kind] = _resolve_indices(lines, index, corners, values, defined_before, kind)
    face_group = _face_groups(index, statement_index, statement_group)
    materials = _materials(lines, index)
    if (face_group < 0).any():
        group_names = group_names + [("default",)]
        group_lines = group_lines + [1]
        face_group = np.where(face_group < 0, len(group_names) - 1, face_group)
    return dict(
        face_start=np.r_[0, np.cumsum(corners)].astype(np.int64),
        corner_vertex=resolved[V],
        corner_texcoord=resolved.get(VT),
        corner_normal=resolved.get(VN),
        face_group=face_group.astype(np.int32),
        group_names=group_names,
        group_lines=group_lines,
        **materials,
    )


def _materials(lines: _Lines, face_lines: np.ndarray) -> dict:
    """The usemtl statements' names, and each face's (its index among them, -1 before the first);
    nothing when the file names no material."""
    index = lines.of_kind(USEMTL)
    if not len(index):
        return {}
    names: dict[str, int] = {}
    statement_material = np.array([names.setdefault(" ".join(lines.text(i).split()[1:]), len(names))
                                   for i in index.tolist()], dtype=np.int64)
    face_material = _face_groups(face_lines, index, statement_material)
    return {"face_material": face_material.astype(np.int32), "material_names": list(names)}


def _corner_forms(lines: _Lines, index, chunk, line_ends, corners) -> np.ndarray:
    """Per face line, which of v, v/vt, v//vn, v/vt/vn its corners use (0-3)."""
    slash = np.r_[chunk == _SLASH, False]
    if not slash.any():
        return np.zeros(len(index), dtype=np.int64)
    slashes = np.diff(np.searchsorted(np.flatnonzero(slash), line_ends), prepend=0)
    doubles = np.diff(np.searchsorted(np.flatnonzero(slash[:-1] & slash[1:]), line_ends), prepend=0)
    form = np.full(len(index), -1, dtype=np.int64)
    form[slashes == 0] = 0
    form[(slashes == corners) & (doubles == 0)] = 1
    form[(slashes == 2 * corners) & (doubles == corners)] = 2
    form[(slashes == 2 * corners) & (doubles == 0)] = 3
    bad = form < 0
    if bad.any():
        first = int(np.argmax(bad))
        raise lines.fail(index[first], "face corners mix the forms v, v/vt, v//vn and v/vt/vn")
    return form


def _corner_columns(numbers, corners, form, stride):
    """Vertex, texture coordinate and normal index of each corner; 0 where a corner has none."""
    if (form == form[0]).all() if len(form) else True:
        kind = int(form[0]) if len(form) else 0
        step = int(stride[0]) if len(stride) else 1
        texcoord = numbers[1::step] if kind in (1, 3) else None
        normal = numbers[step - 1::step] if kind in (2, 3) else None
        return numbers[::step], texcoord, normal
    first = np.repeat(_starts(corners * stride), corners)
    first += (np.arange(corners.sum()) - np.repeat(_starts(corners), corners)) * np.repeat(stride, corners)
    corner_form = np.repeat(form, corners)
    padded = np.r_[numbers, 0, 0]
    texcoord = np.where((corner_form == 1) | (corner_form == 3), padded[first + 1], 0)
    normal = np.where(corner_form >= 2, padded[np.where(corner_form == 2, first + 1, first + 2)], 0)
    return numbers[first], texcoord, normal


def _resolve_indices(lines, index, corners, values, defined_before, kind) -> np.ndarray:
    """1-based and negative (relative) OBJ indices to 0-based, checked against what is defined.

    ``defined_before`` counts, per face line, the elements defined above it.
    A texture coordinate or normal index of 0 marks a corner without one (-1).
    """
    if len(values) and values.min() > 0:
        highest = np.maximum.reduceat(values, _starts(corners))
        if (highest <= defined_before).all():
            resolved = values.astype(np.int32)  # a copy: values may be a view of the parsed numbers
            resolved -= 1
            return resolved
    available = np.repeat(defined_before, corners)
    absent = (values == 0) & (kind != V)
    resolved = np.where(values < 0, available + values, values - 1)
    bad = ((resolved < 0) | (resolved >= available)) & ~absent
    if bad.any():
        corner = int(np.argmax(bad))
        value, defined, name = int(values[corner]), int(available[corner]), _INDEX_NAMES[kind]
        if value == 0:
            reason = f"{name} index 0; OBJ indices start at 1"
        elif value < 0:
            reason = f"{name} index {value} reaches before the first {name} ({defined} defined so far)"
        else:
            reason = f"{name} index {value} is out of range: {defined} defined before this line"
        raise lines.fail(int(np.repeat(index, corners)[corner]), reason)
    resolved[absent] = -1
    return resolved.astype(np.int32)


def _face_groups(face_lines: np.ndarray, statement_lines: np.ndarray, statement_group: np.ndarray) -> np.ndarray:
    """The group of each face: the last g or o statement before it, or -1."""
    if not len(statement_lines):
        return np.full(len(face_lines), -1)
    position = np.searchsorted(statement_lines, face_lines) - 1
    return np.where(position < 0, -1, statement_group[np.maximum(position, 0)])


def mesh_bytes(mesh: Mesh) -> bytes:
    """The mesh as OBJ text: vertices, texture coordinates and normals, then each group's faces."""
    from ..x3d_fields import number_bytes, table_bytes

    parts = [b"# written by poser2hanim\n", table_bytes(mesh.vertices, WRITTEN_DECIMALS, b"v ")]
    if mesh.texcoords is not None:
        parts.append(table_bytes(mesh.texcoords, WRITTEN_DECIMALS, b"vt "))
    if mesh.normals is not None:
        parts.append(table_bytes(mesh.normals, WRITTEN_DECIMALS, b"vn "))
    numbers, separators = _corner_tokens(mesh)
    faces = number_bytes(numbers, 0, separators).replace(b"\x01", b"//") + b"\n"
    ends = np.flatnonzero(np.frombuffer(faces, np.uint8) == _NEWLINE) + 1
    starts = np.r_[0, ends[:-1]]
    group_change = np.flatnonzero(np.diff(mesh.face_group)) + 1
    for first, last in zip(np.r_[0, group_change], np.r_[group_change, mesh.face_count]):
        names = " ".join(mesh.group_names[mesh.face_group[first]]).encode("utf-8")
        parts.append(b"g " + names + b"\n")
        parts.append(b"f " + faces[starts[first]:ends[last - 1]].replace(b"\n", b"\nf ")[:-2])
    return b"".join(parts)


def _corner_tokens(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Every corner's 1-based indices, and the byte after each: '/' within a corner, 0x01 for
    '//', a space between corners and a newline after a face."""
    texcoord = mesh.corner_texcoord if mesh.corner_texcoord is not None else np.full(len(mesh.corner_vertex), -1)
    normal = mesh.corner_normal if mesh.corner_normal is not None else np.full(len(mesh.corner_vertex), -1)
    has_t, has_n = texcoord >= 0, normal >= 0
    count = 1 + has_t + has_n
    at = np.cumsum(count) - count
    numbers = np.empty(int(count.sum()), dtype=np.int64)
    separators = np.full(len(numbers), _SPACE, dtype=np.uint8)
    numbers[at] = mesh.corner_vertex + 1
    numbers[at[has_t] + 1] = texcoord[has_t] + 1
    numbers[at[has_n] + 1 + has_t[has_n]] = normal[has_n] + 1
    separators[at[has_t]] = _SLASH
    separators[at[has_t & has_n] + 1] = _SLASH
    separators[at[has_n & ~has_t]] = 1
    last = at + count - 1
    separators[last[mesh.face_start[1:] - 1]] = _NEWLINE
    return numbers, separators


def write_mesh(mesh: Mesh, path: str | Path) -> None:
    """Write the mesh to path as OBJ text (mesh_bytes)."""
    Path(path).write_bytes(mesh_bytes(mesh))
