"""Segmented figures read from glTF (formats/gltf.read): a shared figure's parts written as a
segmented GLB by trimesh, one node per part (some of them moved and turned), convert to the same
joints as the OBJ; the project's own skinned output, one mesh, is refused in one line.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from cli_run import invoke
from conftest import SAMPLES, shared_figure
from converter.formats import obj
from converter.pipeline import Options, convert

SAME_JOINTS = 1e-6  # of the height: the glTF's joints and the OBJ's
FIGURES = ["makehuman", "KoreanCharacter06Ga"]  # welded (shared seam vertices) and apart
METRES_PER_UNIT = {"dm": 0.1, "m": 1.0}  # the figures' units, truth.json's


def node_transform(part: int) -> np.ndarray:
    """Every other part's node turned a quarter about +Y and moved: its mesh is in a frame of its own."""
    if part % 2 == 0:
        return np.eye(4)
    transform = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
    transform[:3, 3] = [0.25, -0.5, 1.0]
    return transform


def segmented_glb(source, target, metres_per_unit: float = 1.0) -> None:
    """The OBJ's groups as a trimesh Scene, a node and a mesh per part, in metres, exported as GLB."""
    mesh = obj.read(source)
    scene = trimesh.Scene()
    for group, names in enumerate(mesh.group_names):
        faces = np.flatnonzero(mesh.face_group == group)
        if not len(faces):
            continue
        used, local = np.unique(mesh.triangles(faces), return_inverse=True)
        transform = node_transform(group)
        points = trimesh.transform_points(mesh.vertices[used] * metres_per_unit, np.linalg.inv(transform))
        scene.add_geometry(trimesh.Trimesh(points, local.reshape(-1, 3), process=False), node_name=names[0],
                           geom_name=f"{names[0]}_mesh", transform=transform)
    scene.export(str(target))


@pytest.mark.parametrize("name", FIGURES)
def test_segmented_glb_gives_the_obj_joints(tmp_path, name):
    figure = shared_figure(name)
    target = tmp_path / f"{name}.glb"
    segmented_glb(figure.obj, target, METRES_PER_UNIT[figure.truth["units"]])
    from_obj = convert(figure.obj, None, Options(animation="none"))
    from_gltf = convert(target, None, Options(animation="none"))
    assert list(from_gltf.figure.parts) == list(from_obj.figure.parts)
    expected = {j.name: j.centre for j in from_obj.humanoid.joints}
    found = {j.name: j.centre for j in from_gltf.humanoid.joints}
    assert set(found) == set(expected)
    worst = max(np.linalg.norm(found[j] - expected[j]) for j in expected) / from_obj.figure.height
    assert worst < SAME_JOINTS, f"{name}: joints {worst:.2e} of the height from the OBJ's"
    methods = {p: j.method for p, j in from_obj.skeleton.joints.items()}
    assert {p: j.method for p, j in from_gltf.skeleton.joints.items()} == methods, "the same seams, welded or not"


def test_segmented_gltf_converts_from_the_command_line(tmp_path):
    segmented_glb(SAMPLES / "simple.obj", tmp_path / "simple.glb", 1.0)
    done = invoke(tmp_path / "simple.glb", tmp_path / "simple.x3d", "-v")
    assert done.returncode == 0, done.stderr
    parts = lambda text: next(line for line in text.splitlines() if "parts:" in line)  # noqa: E731
    assert parts(done.stderr) == parts(invoke(SAMPLES / "simple.obj", tmp_path / "obj.x3d", "-v").stderr)


def test_own_skinned_output_is_not_segmented(tmp_path):
    assert invoke(SAMPLES / "simple.obj", tmp_path / "skin.glb", "--skin", "skinned").returncode == 0
    done = invoke(tmp_path / "skin.glb", tmp_path / "again.x3d")
    assert done.returncode == 1
    assert done.stderr.splitlines() == [f"poser2hanim: error: {tmp_path / 'skin.glb'}: one mesh (simple), not a segmented "
                                        "figure: a glTF input needs a node or mesh per body part (hip, chest, lShldr, ...)"]
    assert not (tmp_path / "again.x3d").exists()


@pytest.mark.parametrize("content, words", [
    (b"", "not a glTF file that can be read"),
    (b"glTF\x02\x00\x00\x00", "not a glTF file that can be read"),
    (b'{"asset": {"version": "2.0"}}', "no mesh, not a segmented figure"),
    (b'{"asset": {"version": "2.0"}, "buffers": [{"uri": "missing.bin", "byteLength": 4}]}', ""),
])
def test_bad_gltf_input_fails_in_one_line(tmp_path, content, words):
    source = tmp_path / ("bad.glb" if content.startswith(b"glTF") or not content else "bad.gltf")
    source.write_bytes(content)
    done = invoke(source, tmp_path / "out.x3d")
    lines = done.stderr.splitlines()
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"poser2hanim: error: {source}: ") and words in lines[0], lines[0]
    assert not (tmp_path / "out.x3d").exists()
