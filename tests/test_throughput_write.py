"""The X3D output written straight into its temporary file (issue #31): the same bytes as the
encoder's, and a failure part-way leaves no file and never damages an existing one."""

from __future__ import annotations

import pytest

from conftest import SAMPLES
from converter import formats, pipeline
from converter.errors import ConversionError
from converter.formats import x3d


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    target = tmp_path_factory.mktemp("write") / "simple.x3d"
    return target, pipeline.convert(SAMPLES / "simple.obj", target)


def test_the_written_file_has_the_encoders_bytes(converted):
    target, result = converted
    assert target.read_bytes() == x3d.encode(result.tree)


def test_x3d_is_written_by_a_function_and_other_encodings_as_bytes(converted):
    _, result = converted
    (writer,) = formats.output_writers("x3d", result, "a.x3d").values()
    (data,) = formats.output_writers("x3dv", result, "a.x3dv").values()
    assert callable(writer) and isinstance(data, bytes)


def test_a_writer_that_fails_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.x3d"
    target.write_bytes(b"the old document")

    def half_then_fail(file):
        file.write(b"<X3D half")
        raise OSError(28, "No space left on device")

    with pytest.raises(ConversionError, match="No space left on device"):
        pipeline.write_files_atomically(target, {target.name: half_then_fail})
    assert target.read_bytes() == b"the old document"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.x3d"]
