"""Stage 1: the OBJ reader, on hand-written cases and on the real figures."""

from __future__ import annotations

import gzip

import numpy as np
import pytest
import trimesh

from conftest import require_shared, shared_models
from converter.errors import ConversionError
from converter.formats import obj

TRIANGLE = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def faces_of(mesh):
    return [mesh.corner_vertex[a:b].tolist() for a, b in zip(mesh.face_start[:-1], mesh.face_start[1:])]


def test_vertex_texcoord_normal_forms_and_ngons():
    mesh = obj.parse(
        TRIANGLE + b"v 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
        b"g hip\nf 1 2 3\nf 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf 1/1/1 2/2/1 3/3/1\nf 1 2 4 3 1\n"
    )
    assert faces_of(mesh) == [[0, 1, 2]] * 4 + [[0, 1, 3, 2, 0]]
    assert mesh.corner_texcoord[:12].tolist() == [-1, -1, -1, 0, 1, 2, -1, -1, -1, 0, 1, 2]
    assert mesh.corner_normal[:12].tolist() == [-1] * 6 + [0] * 6
    assert mesh.texcoords.shape == (3, 2) and mesh.normals.shape == (1, 3)


def test_negative_indices_are_relative_to_the_vertices_so_far():
    mesh = obj.parse(TRIANGLE + b"f -3 -2 -1\nv 5 5 5\nf -1 -2 -3\n")
    assert faces_of(mesh) == [[0, 1, 2], [3, 2, 1]]


def test_crlf_comments_continuations_and_material_statements():
    text = (b"# Poser export\r\nmtllib figure.mtl\r\nv 0 0 0  # origin\r\nv 1 0 \\\r\n 0\r\nv 0 1 0\r\n"
            b"\r\ng hip\r\nusemtl skin\r\ns 1\r\nf 1 2 3\r\n")
    mesh = obj.parse(text)
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert faces_of(mesh) == [[0, 1, 2]]


def test_groups_with_several_names_suffixes_and_o_statements():
    text = TRIANGLE + b"g Figure_1 hip:1\nf 1 2 3\no chest\nf 1 2 3\ng hip:1 Figure_1\nf 3 2 1\ng\nf 1 2 3\n"
    mesh = obj.parse(text)
    assert mesh.group_names == [("Figure_1", "hip:1"), ("chest",), ("hip:1", "Figure_1"), ("default",)]
    assert mesh.face_group.tolist() == [0, 1, 2, 3]
    assert mesh.group_lines == [4, 6, 8, 10]


def test_faces_before_any_group_go_to_default():
    mesh = obj.parse(TRIANGLE + b"f 1 2 3\ng hip\nf 1 2 3\n")
    assert mesh.group_names[mesh.face_group[0]] == ("default",)
    assert mesh.group_names[mesh.face_group[1]] == ("hip",)


def test_vertex_with_w_and_with_colour():
    mesh = obj.parse(b"v 1 2 3 1\nv 4 5 6 0.1 0.2 0.3\nv 7 8 9\nf 1 2 3\n")
    assert mesh.vertices.tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]


@pytest.mark.parametrize(
    "text, line, words",
    [
        (b"v 0 0\n", 1, "needs 3"),
        (b"v 0 x 0\n", 1, "not 'x'"),
        (TRIANGLE + b"v 0 nan 0\n", 4, "not finite"),
        (TRIANGLE + b"v inf 0 0\n", 4, "not finite"),
        (TRIANGLE + b"f 1 2\n", 4, "at least 3 corners"),
        (TRIANGLE + b"f 0 1 2\n", 4, "index 0"),
        (TRIANGLE + b"f 1 2 4\n", 4, "out of range"),
        (TRIANGLE + b"f -4 1 2\n", 4, "before the first vertex"),
        (TRIANGLE + b"f 1 2 3.5\n", 4, "whole numbers"),
        (b"f 1 2 3\n" + TRIANGLE, 1, "out of range"),
        (TRIANGLE + b"vt 0 0\nf 1/2 2/1 3/1\n", 5, "texture coordinate index 2"),
        (TRIANGLE + b"f 1/1 2 3\n", 4, "mix the forms"),
        (b"\n\nhello world\n", 3, "not an OBJ statement"),
        (b"v 1 2 3\n\x00\x01\x02", 2, "binary"),
        ("v 1 2 3\n".encode("utf-16"), 1, "UTF-16"),
    ],
)
def test_bad_input_names_its_line(text, line, words):
    with pytest.raises(ConversionError) as caught:
        obj.parse(text, "bad.obj")
    assert caught.value.line == line
    assert words in caught.value.message
    assert str(caught.value).startswith(f"bad.obj:{line}: ")


def test_empty_and_comment_only_files_have_no_faces():
    for text in (b"", b"\n\n  \n", b"# nothing\n"):
        mesh = obj.parse(text)
        assert mesh.face_count == 0 and len(mesh.vertices) == 0


def test_gzip_input(tmp_path):
    path = tmp_path / "t.obj.gz"
    path.write_bytes(gzip.compress(TRIANGLE + b"g hip\nf 1 2 3\n"))
    assert faces_of(obj.read(path)) == [[0, 1, 2]]


def test_missing_and_directory_inputs(tmp_path):
    with pytest.raises(ConversionError, match="no such file"):
        obj.read(tmp_path / "absent.obj")
    with pytest.raises(ConversionError, match="directory"):
        obj.read(tmp_path)


def test_interleaved_lines_are_gathered_like_runs():
    # thousands of alternating v/f lines take the masked path instead of slices
    rows = []
    for i in range(5000):
        rows.append(f"v {i} {i + 0.5} {-i}")
        rows.append(f"v {i} 1 2\nv 3 {i} 4\nf -3 -2 -1" if i else "v 0 1 2\nv 3 0 4\nf -3 -2 -1")
    mesh = obj.parse(("\n".join(rows) + "\n").encode())
    assert len(mesh.vertices) == 15000 and mesh.face_count == 5000
    assert mesh.vertices[3].tolist() == [1, 1.5, -1]
    assert faces_of(mesh)[1] == [3, 4, 5]


@pytest.mark.parametrize("name", shared_models())
def test_real_figures_match_trimesh(name):
    path = require_shared("models", name, f"{name}.obj")
    mesh = obj.read(path)
    reference = trimesh.load(path, process=False, force="mesh", maintain_order=True)
    assert np.array_equal(mesh.vertices, reference.vertices)
    triangles = int((mesh.face_sizes() - 2).sum())
    assert triangles == len(reference.faces)
    assert len(mesh.group_names) == sum(1 for line in path.read_bytes().splitlines() if line.startswith(b"g "))
