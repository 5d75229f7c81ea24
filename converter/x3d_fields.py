"""X3D field values as text (ISO/IEC 19775-1, 5 Field type reference).

Numbers are formatted by numpy as digit arrays, not one by one.  Each number is written with
a fixed number of decimals, then trailing zeros, a bare point and the sign of zero are dropped,
so equal inputs always give equal bytes.
"""

from __future__ import annotations

import numpy as np

from .runtime import blockwise

_DIGITS = np.frombuffer(b"0123456789", dtype=np.uint8)
_SPACE, _MINUS, _POINT, _NEWLINE = 32, 45, 46, 10

COORDINATE_DECIMALS = 6  # micrometres
NORMAL_DECIMALS = 4
TEXCOORD_DECIMALS = 6
ANGLE_DECIMALS = 6


def _four_digit_table() -> np.ndarray:
    """The digits of 0000 .. 9999, each as four bytes read as one uint32."""
    n = np.arange(10_000)
    digits = _DIGITS[np.stack([n // 1000, n // 100 % 10, n // 10 % 10, n % 10], axis=1)]
    return np.ascontiguousarray(digits).view(np.uint32).ravel()


def _trailing_zero_table(decimals: int) -> np.ndarray:
    """For each fraction 0 .. 10^decimals - 1, how many of its decimals are trailing zeros."""
    n = np.arange(10 ** decimals)
    zeros = np.zeros(len(n), dtype=np.int8)
    for k in range(1, decimals + 1):
        zeros += n % 10 ** k == 0
    return zeros


_FOUR_DIGITS = _four_digit_table()
_TRAILING_ZEROS: dict[int, np.ndarray] = {}
_BLOCK = 3 * 4 * 4096  # numbers formatted at a time: small enough to stay in cache
_PARALLEL_BLOCKS = 8  # from this many blocks on, they are formatted by a pool of threads


def number_bytes(values: np.ndarray, decimals: int, separators: np.ndarray | None = None) -> bytes:
    """Numbers as text, each followed by its separator byte (a space by default), the last one's dropped.

    Floats get ``decimals`` decimals (fewer where they end in zeros); integers none.
    """
    values = np.asarray(values).ravel()
    if values.dtype.kind == "f" and not np.isfinite(values).all():
        raise ValueError("cannot write NaN or infinity as an X3D number")
    if values.dtype.kind != "f":
        decimals = 0
    if decimals and decimals not in _TRAILING_ZEROS:
        _TRAILING_ZEROS[decimals] = _trailing_zero_table(decimals)
    if separators is None:
        separators = np.full(len(values), _SPACE, dtype=np.uint8)
    starts = range(0, len(values), _BLOCK)
    work = lambda i: _format_block(values[i:i + _BLOCK], decimals, separators[i:i + _BLOCK])  # noqa: E731
    return b"".join(blockwise(work, starts, len(starts) >= _PARALLEL_BLOCKS))[:-1]


def row_separators(count: int, row_length: int, row_end: int = _NEWLINE) -> np.ndarray:
    """Spaces between numbers, row_end after every row_length of them."""
    separators = np.full(count, _SPACE, dtype=np.uint8)
    separators[row_length - 1::row_length] = row_end
    return separators


def _format_block(values: np.ndarray, decimals: int, separators: np.ndarray) -> bytes:
    if len(values) and np.abs(values).max() * 10.0 ** decimals >= 2.0 ** 62:
        return _format_huge(values, separators)
    count = len(values)
    scaled = np.rint(values * 10.0 ** decimals).astype(np.int64) if decimals else values.astype(np.int64)
    magnitude = np.abs(scaled)
    digits = _digits(magnitude, -(-max(decimals + 1, len(str(int(magnitude.max())))) // 4))
    whole = digits.shape[1] - decimals
    point = 1 + whole
    columns = 1 + whole + (1 + decimals if decimals else 0) + 1
    chars = np.empty((count, columns), dtype=np.uint8)
    keep = np.empty((count, columns), dtype=bool)
    chars[:, 0] = _MINUS
    keep[:, 0] = scaled < 0
    chars[:, 1:point] = digits[:, :whole]
    # the whole part keeps its digits from the first that is not 0, and its last one in any case
    np.not_equal(digits[:, :whole], _DIGITS[0], out=keep[:, 1:point])
    np.logical_or.accumulate(keep[:, 1:point], axis=1, out=keep[:, 1:point])
    keep[:, whole] = True
    if decimals:
        used = decimals - _TRAILING_ZEROS[decimals][magnitude % 10 ** decimals]
        chars[:, point] = _POINT
        keep[:, point] = used > 0
        chars[:, point + 1:point + 1 + decimals] = digits[:, whole:]
        np.less(np.arange(decimals), used[:, None], out=keep[:, point + 1:point + 1 + decimals])
    chars[:, -1] = separators
    keep[:, -1] = True
    return chars[keep].tobytes()


def _digits(numbers: np.ndarray, groups: int) -> np.ndarray:
    """The decimal digits of non-negative integers, zero-padded to 4 * groups, as ASCII bytes."""
    out = np.empty((len(numbers), groups), dtype=np.uint32)
    rest = numbers
    for g in range(groups - 1, 0, -1):
        rest, out[:, g] = _divide(rest, 10_000)
        out[:, g] = _FOUR_DIGITS[out[:, g]]
    out[:, 0] = _FOUR_DIGITS[rest]
    return out.view(np.uint8).reshape(len(numbers), 4 * groups)


def _format_huge(values: np.ndarray, separators: np.ndarray) -> bytes:
    """Numbers beyond fixed point's reach, in exponent notation, one at a time (they are rare)."""
    return b"".join(f"{float(v):.9g}".encode() + bytes([s]) for v, s in zip(values.tolist(), separators.tolist()))


def _divide(numbers: np.ndarray, divisor: int) -> tuple[np.ndarray, np.ndarray]:
    """Quotient and remainder of non-negative integers: float division, corrected, beats int64's."""
    quotient = np.floor(numbers / float(divisor)).astype(np.int64)
    remainder = numbers - quotient * divisor
    under, over = remainder < 0, remainder >= divisor
    quotient += over.astype(np.int64) - under
    remainder += divisor * (under.astype(np.int64) - over)
    return quotient, remainder


def mf(values: np.ndarray, decimals: int = 0) -> str:
    """An MF or SF numeric field: MFVec3f, MFInt32, SFRotation and the like."""
    return number_bytes(values, decimals).decode("ascii")


def vec3(value: np.ndarray) -> str:
    return mf(value, COORDINATE_DECIMALS)


def rotation(value: np.ndarray) -> str:
    """An SFRotation (axis x y z, angle)."""
    return mf(value, ANGLE_DECIMALS)


def mf_string(values: list[str]) -> str:
    """An MFString in XML attribute form: each string quoted, quotes and backslashes escaped."""
    return " ".join('"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"' for s in values)


def table_bytes(rows: np.ndarray, decimals: int, prefix: bytes) -> bytes:
    """Rows of numbers as lines of text, each line starting with prefix (as OBJ's 'v ')."""
    rows = np.asarray(rows)
    if not len(rows):
        return b""
    text = number_bytes(rows, decimals, row_separators(rows.size, rows.shape[1])) + b"\n"
    return prefix + text.replace(b"\n", b"\n" + prefix)[: -len(prefix)]
