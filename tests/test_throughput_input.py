"""Input size: a .obj.gz is inflated piece by piece and refused once its text passes --max-input;
a file without faces is refused before its numbers are parsed (issue #30, finding 22)."""

from __future__ import annotations

import gzip
import tracemalloc
import zlib

import numpy as np
import pytest

from cli_run import error_lines, invoke
from conftest import SAMPLES, require_shared
from converter.formats import obj
from converter.options import MAX_INPUT

MIB = 1 << 20
VERTEX_LINES = b"v 0.125 1.5 -0.25\n" * (MIB // 18)  # about a MiB of vertex lines, no face


def gzip_of_repeats(block: bytes, times: int) -> bytes:
    """block repeated times over, gzip-compressed without ever holding the whole text."""
    packer = zlib.compressobj(9, zlib.DEFLATED, 16 + zlib.MAX_WBITS)
    return b"".join([*(packer.compress(block) for _ in range(times)), packer.flush()])


@pytest.fixture(scope="module")
def bomb(tmp_path_factory):
    """A gzip file of a few hundred KiB that inflates to 256 MiB of vertex lines."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.obj.gz"
    path.write_bytes(gzip_of_repeats(VERTEX_LINES, 256))
    return path


def test_a_gzip_bomb_is_refused_with_one_line(bomb, tmp_path):
    out = tmp_path / "out.x3d"
    done = invoke(bomb, out, "--max-input", "16M")
    assert done.returncode == 1
    assert error_lines(done.stderr) == [f"poser2hanim: error: {bomb}: inflates to more than the input limit of "
                                        "16 MiB (--max-input SIZE raises it)"]
    assert "Traceback" not in done.stderr and not out.exists()


def test_inflating_stops_at_the_limit(bomb):
    """The memory taken is the limit's and one piece's, not the 256 MiB the file inflates to."""
    tracemalloc.start()
    try:
        with pytest.raises(obj.ConversionError, match="inflates to more than"):
            obj.read(bomb, max_input=8 * MIB)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert bomb.stat().st_size < MIB
    assert peak < 64 * MIB, f"peak {peak / MIB:.0f} MiB"


def test_a_plain_file_over_the_limit_is_refused_unread(tmp_path):
    out = tmp_path / "out.x3d"
    done = invoke(SAMPLES / "simple.obj", out, "--max-input", "1k")
    size = (SAMPLES / "simple.obj").stat().st_size
    assert done.returncode == 1 and not out.exists()
    assert error_lines(done.stderr) == [f"poser2hanim: error: {SAMPLES / 'simple.obj'}: {size / 1024:.3g} KiB: over "
                                        "the input limit of 1 KiB (--max-input SIZE raises it)"]


def test_the_default_limit_lets_a_figure_through(tmp_path):
    assert MAX_INPUT == 2 << 30
    out = tmp_path / "out.x3d"
    source = tmp_path / "simple.obj.gz"
    source.write_bytes(gzip.compress((SAMPLES / "simple.obj").read_bytes()))
    assert invoke(source, out, "-q").returncode == 0 and out.is_file()
    assert invoke(source, tmp_path / "two.x3d", "-q", "--max-input", "2GiB").returncode == 0


@pytest.mark.parametrize("size", ["abc", "0", "-5M", "2X", "inf"])
def test_a_size_that_is_no_size_is_a_usage_error(size, tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--max-input", size)
    assert done.returncode == 2
    assert "is no size" in done.stderr


def test_no_faces_fails_before_the_numbers_are_read(tmp_path):
    """A bad number on line 2 and no face: the file is refused as faceless (the conversion could not
    use it whatever its numbers), not after its numbers were parsed."""
    source = tmp_path / "points.obj"
    source.write_bytes(b"v 0 0 0\nv 1 nan-ish 0\n" + VERTEX_LINES)
    done = invoke(source, tmp_path / "out.x3d")
    lines = VERTEX_LINES.count(b"\n") + 2
    assert done.returncode == 1
    assert error_lines(done.stderr) == [f"poser2hanim: error: {source}:{lines}: no faces: the file holds no polygon mesh"]


@pytest.mark.parametrize("cut", ["truncated", "trailing junk"])
def test_damaged_gzip_is_one_line(cut, tmp_path):
    data = gzip.compress((SAMPLES / "simple.obj").read_bytes())
    source = tmp_path / "bad.obj.gz"
    source.write_bytes(data[:-9] if cut == "truncated" else data + b"junk")
    done = invoke(source, tmp_path / "out.x3d")
    assert done.returncode == 1
    assert len(error_lines(done.stderr)) == 1 and "damaged gzip data" in done.stderr, done.stderr


def test_a_real_figure_reads_the_same_from_gzip_in_members(tmp_path):
    """The streamed inflation gives the plain file's mesh, also from a file of several gzip members
    (as `cat a.gz b.gz` makes) with zero padding after them."""
    text = require_shared("models", "makehuman", "makehuman.obj").read_bytes()
    cut = text.index(b"\ng ", len(text) // 2) + 1
    source = tmp_path / "makehuman.obj.gz"
    source.write_bytes(gzip.compress(text[:cut]) + gzip.compress(text[cut:]) + bytes(16))
    plain, packed = obj.parse(text, "x"), obj.read(source)
    for name in ("vertices", "texcoords", "normals", "face_start", "corner_vertex", "face_group"):
        a, b = getattr(plain, name), getattr(packed, name)
        assert (a is None and b is None) or np.array_equal(a, b), name
    assert plain.group_names == packed.group_names and plain.line_count == packed.line_count


@pytest.mark.parametrize("runs", ["one run", "interleaved"])
@pytest.mark.parametrize("end", [b"\n", b""])
def test_numbers_parsed_in_place_match_an_independent_parse(runs, end):
    """numpy parses the gathered numbers in place, which needs a blank after the last one: the
    vertices and faces equal Python's own float() and int() of each token, whether the file ends in
    a newline or not, and whether the lines gather in one run or in thousands (a byte mask)."""
    rng = np.random.default_rng(7)
    points = np.round(rng.normal(size=(6000, 3)) * 100, 4)
    v_lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in points.tolist()]
    body = [line for v in v_lines for line in ((v, "vt 0.5 0.5") if runs == "interleaved" else (v,))]
    faces = rng.integers(1, len(points) + 1, size=(3000, 3))
    text = "\n".join(["g hip", *body, *(f"f {a} {b} {c}" for a, b, c in faces.tolist())]).encode() + end
    mesh = obj.parse(text)
    expected = np.array([[float(t) for t in line.split()[1:]] for line in v_lines])
    assert np.array_equal(mesh.vertices, expected)
    assert np.array_equal(mesh.corner_vertex, faces.ravel() - 1)
