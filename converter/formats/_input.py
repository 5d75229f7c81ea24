"""An input file's bytes, within the --max-input limit: plain files refused unread when too big,
gzip data inflated piece by piece and refused as soon as its text passes the limit."""

from __future__ import annotations

import zlib
from pathlib import Path

from ..errors import ConversionError
from ..options import MAX_INPUT

GZIP_MAGIC = b"\x1f\x8b"  # the first bytes of gzip data
_GZIP_WBITS = 16 + zlib.MAX_WBITS  # zlib's window bits for one gzip member
_INFLATE_PIECE = 1 << 24  # bytes inflated at a time, so that a limit stops a bomb early
_KIB, _MIB, _GIB = 1 << 10, 1 << 20, 1 << 30


def too_big(limit: int, source: str, size: int | None = None) -> ConversionError:
    """The one-line refusal of an input over the --max-input limit (size: the file's, where known)."""
    what = f"{_size_text(size)}: over" if size is not None else "inflates to more than"
    return ConversionError(f"{what} the input limit of {_size_text(limit)} (--max-input SIZE raises it)", source)


def _size_text(size: int) -> str:
    """A size as people read it: 2 GiB, 500 MiB, 2.5 KiB."""
    for unit, name in ((_GIB, "GiB"), (_MIB, "MiB"), (_KIB, "KiB")):
        if size >= unit:
            return f"{size / unit:.3g} {name}"
    return f"{size} bytes"


def inflate(data: bytes, source: str, limit: int = MAX_INPUT) -> bytearray:
    """gzip data (members one after another) inflated piece by piece, refused as soon as its
    text passes limit bytes."""
    text, pending = bytearray(), data
    try:
        while pending[:2] == GZIP_MAGIC:
            pending = _inflate_member(pending, text, source, limit)
    except zlib.error as e:
        raise ConversionError(f"damaged gzip data: {e}", source) from None
    if pending.strip(b"\x00"):
        raise ConversionError("damaged gzip data: not gzip data after its end", source)
    return text


def _inflate_member(data: bytes, text: bytearray, source: str, limit: int) -> bytes:
    """One gzip member of data inflated onto text; what follows it."""
    inflater = zlib.decompressobj(_GZIP_WBITS)
    pending = data
    while not inflater.eof:
        piece = inflater.decompress(pending, _INFLATE_PIECE)
        pending = inflater.unconsumed_tail
        text += piece
        if len(text) > limit:
            raise too_big(limit, source)
        if not piece and not pending:
            raise ConversionError("damaged gzip data: the file ends before the end of its data", source)
    return inflater.unused_data


def refuse_oversized(path: Path, max_input: int | None) -> None:
    """The one-line refusal of a file over max_input bytes (None: no limit), before it is read."""
    if max_input is not None:
        size = path.stat().st_size
        if size > max_input:
            raise too_big(max_input, str(path), size)


def read_bytes(path: Path, kind: str, max_input: int | None = None) -> bytes:
    """A file's bytes, or a one-line error naming it (kind: what the file should be, "an OBJ");
    a file over max_input bytes is refused unread."""
    try:
        refuse_oversized(path, max_input)
        return path.read_bytes()
    except IsADirectoryError:
        raise ConversionError(f"is a directory, not {kind} file", str(path)) from None
    except FileNotFoundError:
        raise ConversionError("no such file", str(path)) from None
    except OSError as e:
        raise ConversionError(f"cannot read: {e.strerror}", str(path)) from None
