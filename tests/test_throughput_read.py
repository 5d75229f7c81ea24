"""The OBJ reader's fast number parsers (issue #31): bit for bit what Python's float() and int()
give for each token, and the general parser's answer wherever a token is outside their reach."""

from __future__ import annotations

import numpy as np
import pytest

from converter.formats import obj
from converter.formats._decimal import parse_decimals


def tokens_of(text: bytes):
    """The text as a byte array, with its tokens' starts and ends."""
    chunk = np.frombuffer(text, np.uint8).copy()
    starts, ends = obj._token_bounds(chunk)
    return chunk, starts, ends


def random_decimals(rng, count: int) -> list[str]:
    """Decimals of every plain form: signs, a point first or last, leading zeros, 1-15 digits."""
    digits = rng.integers(1, 16, size=count)  # below 2**53
    out = []
    for n, k in zip(digits.tolist(), rng.integers(0, 18, size=count).tolist()):
        body = "".join(rng.choice(list("0123456789"), size=n))
        point = min(k, n)
        text = body[:point] + "." + body[point:] if k <= n else body
        out.append(rng.choice(["", "-", "+"]) + text)
    return out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_plain_decimals_equal_float_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    words = random_decimals(rng, 20000) + ["-0", "0.", ".5", "-.25", "+7", "9007199254740991", "0.1", "-0.0"]
    chunk, starts, ends = tokens_of((" ".join(words) + "\n").encode())
    parsed = parse_decimals(chunk, starts, ends)
    assert parsed is not None, "the fast path refused plain decimals"
    expected = np.array([float(w) for w in words])
    assert np.array_equal(parsed.view(np.int64), expected.view(np.int64))  # signs of zeros too


@pytest.mark.parametrize("word", ["1e5", "1.5E-3", "nan", "inf", "1.2.3", "1-2", "-", ".", "+-1",
                                  "9007199254740993", "1234567890123456789", "0x10", "1_000", "\x01"])
def test_other_tokens_are_left_to_the_general_parser(word):
    chunk, starts, ends = tokens_of(f"1.5 {word} 2\n".encode())
    assert parse_decimals(chunk, starts, ends) is None


@pytest.mark.parametrize("word", ["1e5", "-2.5E-3", "9007199254740993.5", "0.000000000000000000000001"])
def test_a_file_outside_the_fast_path_reads_as_float_reads_it(word):
    text = f"v 1 2 3\nv {word} 0.5 -0.25\nv 4 5 6\nf 1 2 3\n".encode()
    mesh = obj.parse(text)
    expected = [[1, 2, 3], [float(word), 0.5, -0.25], [4, 5, 6]]
    assert np.array_equal(mesh.vertices, np.array(expected), equal_nan=True)


@pytest.mark.parametrize("word", ["1-2", "1..5", "--1", "1.5x"])
def test_a_bad_number_is_still_reported_on_its_line(word):
    text = f"v 1 2 3\nv 0 0 0\nv {word} 0 0\nf 1 2 3\n".encode()
    with pytest.raises(obj.ConversionError) as caught:
        obj.parse(text, "x.obj")
    assert caught.value.line == 3 and word in str(caught.value)
