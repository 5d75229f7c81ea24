"""Property tests: random mutations of real figures give only clean outcomes.

The OBJ reader either returns a consistent mesh or raises a ConversionError that names a line
of the file; the whole conversion either gives a document that passes the H-Anim rules or a
ConversionError. Nothing else, ever.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from conftest import SAMPLES
from converter.errors import ConversionError
from converter.formats import obj
from converter.map_parts import map_parts
from converter.pipeline import Options, build
from converter.validate import check_hanim

pytestmark = pytest.mark.slow  # hundreds of random figures

FIGURE = (SAMPLES / "simple.obj").read_bytes()
LINES = FIGURE.split(b"\n")
TOKENS = [b"", b"nan", b"-inf", b"1e309", b"0", b"-1", b"-99999", b"99999999999999999999", b"1.5", b"x", b"//", b"/",
          b"1/2/3", b"1//", b"\\", b"#", b"g", b"f", b"v", b"\xff\xfe", b"\x00", b"\r", b"\t", "ü".encode()]


@st.composite
def mutations(draw) -> bytes:
    lines = list(LINES)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["delete", "duplicate", "swap", "token", "garbage", "byte", "truncate"]))
        at = draw(st.integers(0, len(lines) - 1))
        if kind == "delete":
            del lines[at]
        elif kind == "duplicate":
            lines.insert(draw(st.integers(0, len(lines))), lines[at])
        elif kind == "swap":
            other = draw(st.integers(0, len(lines) - 1))
            lines[at], lines[other] = lines[other], lines[at]
        elif kind == "token":
            words = lines[at].split(b" ")
            words[draw(st.integers(0, len(words) - 1))] = draw(st.sampled_from(TOKENS))
            lines[at] = b" ".join(words)
        elif kind == "garbage":
            lines.insert(at, draw(st.binary(max_size=40)))
        elif kind == "byte":
            line = bytearray(lines[at] or b" ")
            line[draw(st.integers(0, len(line) - 1))] = draw(st.integers(0, 255))
            lines[at] = bytes(line)
        else:
            lines = lines[:at]
            if lines:
                lines[-1] = lines[-1][: draw(st.integers(0, len(lines[-1])))]
        if not lines:
            lines = [b""]
    return b"\n".join(lines)


def clean_read(data: bytes):
    try:
        return obj.parse(data, "mutant.obj")
    except ConversionError as error:
        assert error.source == "mutant.obj"
        assert error.line is not None and 1 <= error.line <= data.count(b"\n") + 1
        assert "\n" not in str(error)
        return None


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutations())
def test_reader_gives_a_consistent_mesh_or_names_a_line(data):
    mesh = clean_read(data)
    event("read" if mesh is not None else "refused")
    if mesh is None:
        return
    assert np.isfinite(mesh.vertices).all()
    assert mesh.face_start[0] == 0 and np.all(np.diff(mesh.face_start) >= 3)
    if len(mesh.corner_vertex):
        assert 0 <= mesh.corner_vertex.min() and mesh.corner_vertex.max() < len(mesh.vertices)
    for corners, values in ((mesh.corner_texcoord, mesh.texcoords), (mesh.corner_normal, mesh.normals)):
        if corners is not None and (corners >= 0).any():
            assert corners.max() < len(values)
    assert len(mesh.face_group) == mesh.face_count and mesh.face_group.max(initial=0) < max(1, len(mesh.group_names))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutations())
def test_conversion_gives_a_valid_humanoid_or_a_clean_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("m") / "mutant.obj"
    path.write_bytes(data)
    try:
        result = build(path, Options(animation="salute"))
    except ConversionError as error:
        assert "\n" not in str(error) and str(error).startswith(str(path))
        event("refused")
        return
    event("converted")
    assert check_hanim(result.tree) == []
    assert len(result.figure.parts) == len(map_parts(obj.read(path)).parts)
