"""Plain decimal numbers (digits, one optional point, a leading sign; no exponent) parsed with
array operations, bit for bit as float() parses them (parse_decimals); None for anything else,
which the caller leaves to the general parser."""

from __future__ import annotations

import numpy as np

from ..runtime import blockwise

_MAX_DIGITS = 18  # an int64 holds any 18 decimal digits
_EXACT_MANTISSA = 2**53  # integers below it are exact doubles
_MAX_FRACTION = 22  # 10**22 is the largest power of ten that a double holds exactly
_MAX_WIDTH = 40  # longer tokens are left to the general parser
_TOKENS_PER_BLOCK = 1 << 17  # a block's columns stay in the cache
_ZERO, _POINT, _MINUS, _PLUS = 48, 46, 45, 43
_POWERS = 10.0 ** np.arange(_MAX_FRACTION + 1)
_DECIMAL_BYTE = np.zeros(256, dtype=bool)
_DECIMAL_BYTE[[9, 10, 11, 12, 13, 32, _POINT, _MINUS, _PLUS, *range(_ZERO, _ZERO + 10)]] = True
_IS_DIGIT = np.zeros(256, dtype=bool)
_IS_DIGIT[_ZERO:_ZERO + 10] = True
_NOT_DIGIT = (~_IS_DIGIT).astype(np.int32)
_SCALE = np.where(_IS_DIGIT, 10, 1).astype(np.int64)  # a digit shifts the mantissa left
_VALUE = np.where(_IS_DIGIT, np.arange(256) - _ZERO, 0).astype(np.int64)


def parse_decimals(chunk: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray | None:
    """The tokens chunk[starts[i]:ends[i]] as float64, or None if some token is not a plain
    decimal whose digits fit a double exactly (then m / 10**k is float()'s correctly rounded value)."""
    if not len(starts):
        return np.zeros(0)
    if int((ends - starts).max()) > _MAX_WIDTH or not _DECIMAL_BYTE[chunk].all():
        return None
    blocks = range(0, len(starts), _TOKENS_PER_BLOCK)
    parsed = blockwise(lambda at: _parse_block(chunk, starts[at:at + _TOKENS_PER_BLOCK], ends[at:at + _TOKENS_PER_BLOCK]),
                       blocks, len(blocks) > 1)
    if any(p is None for p in parsed):
        return None
    return np.concatenate(parsed)


def _parse_block(chunk: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray | None:
    """One block of tokens, right-aligned in columns; the bytes before a token read as '0'."""
    length = (ends - starts).astype(np.int32)
    width = int(length.max())
    ends = ends.astype(np.int64)
    mantissa = np.zeros(len(starts), np.int64)
    others = np.zeros(len(starts), np.int32)  # bytes that are not digits: points and signs
    points = np.zeros(len(starts), np.int32)
    point_column = np.zeros(len(starts), np.int32)
    for column in range(width):
        byte = chunk[np.maximum(ends - (width - column), 0)]
        byte[length < width - column] = _ZERO
        point = byte == _POINT
        points += point
        others += _NOT_DIGIT[byte]
        np.copyto(point_column, column, where=point)
        mantissa *= _SCALE[byte]
        mantissa += _VALUE[byte]
    fraction = np.where(points > 0, width - 1 - point_column, 0)
    first = chunk[starts]
    negative = first == _MINUS
    leading_sign = negative | (first == _PLUS)
    digits = length - others
    if ((digits < 1) | (digits > _MAX_DIGITS) | (points > 1) | (others - points != leading_sign)
            | (fraction > _MAX_FRACTION) | (mantissa >= _EXACT_MANTISSA)).any():
        return None
    values = mantissa.astype(np.float64)
    values /= _POWERS[fraction]
    np.negative(values, out=values, where=negative)
    return values
