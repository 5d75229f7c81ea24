"""glTF 2.0 output (.glb, .gltf): the joints as nodes where the same conversion's X3D puts the
centres, one skinned mesh with its weights, the motion as an animation, the encodings and their
atomic writing, and bad input; all read back with the tests' own glTF reader
(tests/gltf/independent.py). tests/test_gltf_tools.py loads the files in the Khronos
glTF-Validator, three.js and Blender.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from cli_run import invoke
from conftest import SAMPLES
from converter import __version__
from converter.formats import output_files
from converter.formats.x3d import encode as x3d_encode
from converter.model import Translation
from converter.pipeline import Options, convert
from gltf.independent import accessor, node_worlds, quaternion_matrix, read_gltf, rotation_matrix, x3d_joint_centres, \
    x3d_joint_parents
from hostile_corpus import corpus

JOINT_AGREEMENT = 1e-3  # metres: the glTF joints sit within this of the X3D's centres
UNIT = 1e-5  # float32 normals are unit within this, and weights sum to 1
SHORT, INT = 5123, 5125  # glTF's unsigned short and unsigned int
KEYS = {"name": "wave", "cycleInterval": 2.0, "loop": True, "joints": {
    "r_shoulder": [[0, {"euler": [0, 0, 0]}], [1, {"euler": [0, 0, -80]}], [2, {"euler": [0, 0, 0]}]],
    "r_elbow": [[0, {"axis_angle": [0, 0, 1, 0]}], [0.5, {"axis_angle": [1, 0, 0, 1.2]}],
                [0.5, {"axis_angle": [1, 0, 0, 0.6]}], [2, {"axis_angle": [0, 0, 1, 0]}]],  # a step at 0.5 s
    # across the half turn: the shortest arc from the first key to the second is 0.28 rad, through pi
    "l_elbow": [[0, {"axis_angle": [1, 0, 0, 3.0]}], [1, {"axis_angle": [-1, 0, 0, 3.0]}]]}}


def cases() -> dict[str, tuple[str, dict]]:
    """name -> (sample, options): rigid and skinned, the rest poses, both H-Anim editions, a keyframe file."""
    return {
        "welded": ("welded", {}),
        "welded-skinned": ("welded", {"skin": "skinned", "smooth_weights": True}),
        "posed-hanim": ("posed", {"rest_pose": "hanim"}),
        "simple-4.0-tpose": ("simple", {"x3d_version": "4.0", "rest_pose": "tpose", "skin": "skinned"}),
        "unwelded-keys": ("unwelded", {"animation": "keys"}),
    }


@dataclasses.dataclass
class Converted:
    result: object
    glb: Path
    gltf: Path
    x3d: etree._ElementTree  # the same conversion's X3D document, as written


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gltf")
    (folder / "keys.json").write_text(json.dumps(KEYS))
    done: dict[str, Converted] = {}

    def get(name: str) -> Converted:
        if name not in done:
            sample, settings = cases()[name]
            if settings.get("animation") == "keys":
                settings = {**settings, "animation": folder / "keys.json"}
            result = convert(SAMPLES / f"{sample}.obj", None, Options(**settings))
            for fmt in ("glb", "gltf"):
                for file, data in output_files(fmt, result, f"{name}.{fmt}").items():
                    (folder / file).write_bytes(data)
            x3d = etree.ElementTree(etree.fromstring(x3d_encode(result.tree)))
            done[name] = Converted(result, folder / f"{name}.glb", folder / f"{name}.gltf", x3d)
        return done[name]
    return get


def joint_nodes(document: dict) -> list[dict]:
    skin = document["skins"][0]
    return [document["nodes"][i] for i in skin["joints"]]


@pytest.mark.parametrize("name", list(cases()))
def test_nodes_are_the_joints_nested_as_in_x3d(converted, name):
    case = converted(name)
    document, _ = read_gltf(case.glb)
    names = [n["name"] for n in joint_nodes(document)]
    parents = x3d_joint_parents(case.x3d)
    assert names == list(parents), "one node per joint, in the X3D's order, named with its H-Anim name"
    assert names[0] == "humanoid_root" and document["skins"][0]["skeleton"] == 0
    if "4.0" in name:
        assert "r_radiocarpal" in names and "r_wrist" not in names
    index = {n: k for k, n in enumerate(names)}
    for joint, parent in parents.items():
        if parent is not None:
            assert index[joint] in document["nodes"][index[parent]]["children"], (joint, parent)
    assert document["asset"] == {"generator": f"poser2hanim {__version__}", "version": "2.0"}
    extras = document["scenes"][0]["extras"]["hanim"]
    humanoid = case.x3d.find(".//HAnimHumanoid")
    assert (extras["name"], extras["version"]) == (humanoid.get("name"), humanoid.get("version"))


@pytest.mark.parametrize("name", list(cases()))
def test_joints_sit_on_the_x3d_centres(converted, name):
    """As loaded (the modelled posture on --rest-pose hanim), and in the rest pose the bind matrices
    give: within 1 mm of where the X3D document puts each centre."""
    case = converted(name)
    document, buffers = read_gltf(case.glb)
    centres = x3d_joint_centres(case.x3d)
    worlds = node_worlds(document)
    gaps = [np.linalg.norm(worlds[j][:3, 3] - c) for j, c in centres.items()]
    assert max(gaps) < JOINT_AGREEMENT, f"{name}: the joints {max(gaps) * 1000:.3f} mm from the X3D's"
    inverse_bind = accessor(document, buffers, document["skins"][0]["inverseBindMatrices"]).reshape(-1, 4, 4)
    rest = {j.get("name"): np.array(j.get("center").split(), float) for j in case.x3d.iter("HAnimJoint") if j.get("name")}
    for matrix, node in zip(inverse_bind, joint_nodes(document)):
        bind = np.linalg.inv(matrix.T.astype(float))  # stored column by column
        assert np.allclose(bind[:3, :3], np.eye(3), atol=1e-6), "the bind pose is the rest pose, unturned"
        assert np.linalg.norm(bind[:3, 3] - rest[node["name"]]) < JOINT_AGREEMENT


def mesh_arrays(document: dict, buffers: list[bytes]) -> tuple[dict, list[np.ndarray]]:
    primitives = document["meshes"][0]["primitives"]
    attributes = {k: accessor(document, buffers, v) for k, v in primitives[0]["attributes"].items()}
    assert all(p["attributes"] == primitives[0]["attributes"] for p in primitives), "one vertex list for the mesh"
    return attributes, [accessor(document, buffers, p["indices"]).ravel() for p in primitives]


def x3d_triangles(x3d: etree._ElementTree) -> int:
    """The triangles the X3D's faces make (a polygon of n corners, n - 2), over every shape."""
    count = 0
    for faces in x3d.iter("IndexedFaceSet"):
        index = np.array(faces.get("coordIndex").split(), int)
        sizes = np.diff(np.r_[-1, np.flatnonzero(index < 0)]) - 1
        count += int((sizes - 2).sum())
    return count


@pytest.mark.parametrize("name", list(cases()))
def test_one_skinned_mesh_with_weights(converted, name):
    case = converted(name)
    document, buffers = read_gltf(case.glb)
    (mesh_node,) = [n for n in document["nodes"] if "mesh" in n]
    assert mesh_node["skin"] == 0 and not {"translation", "rotation", "scale", "matrix"} & set(mesh_node)
    attributes, indices = mesh_arrays(document, buffers)
    has_uv = case.result.figure.mesh.texcoords is not None
    assert set(attributes) == {"POSITION", "NORMAL", "JOINTS_0", "WEIGHTS_0"} | ({"TEXCOORD_0"} if has_uv else set())
    assert np.abs(np.linalg.norm(attributes["NORMAL"], axis=1) - 1).max() < UNIT
    weights, joints = attributes["WEIGHTS_0"], attributes["JOINTS_0"]
    assert np.abs(weights.sum(axis=1) - 1).max() < UNIT and weights.shape[1] == 4
    assert joints.max() < len(document["skins"][0]["joints"])
    influences = (weights > 0).sum(axis=1)
    if case.result.humanoid.skin is None:
        assert influences.max() == 1, "rigid segments: each vertex wholly its segment's joint"
    elif "smooth" in str(cases()[name][1]):
        assert influences.max() > 1, "--smooth-weights blends across the seams"
    assert sum(len(i) for i in indices) == 3 * x3d_triangles(case.x3d), "every face, as triangles"
    assert all(i.max() < len(attributes["POSITION"]) for i in indices)
    assert {document["accessors"][p["indices"]]["componentType"] for p in document["meshes"][0]["primitives"]} == {SHORT}
    x3d_points = np.concatenate([np.array(c.get("point").split(), float).reshape(-1, 3)
                                 for c in case.x3d.iter("Coordinate") if c.get("point")])
    assert np.allclose(attributes["POSITION"].min(axis=0), x3d_points.min(axis=0), atol=1e-5)
    assert np.allclose(attributes["POSITION"].max(axis=0), x3d_points.max(axis=0), atol=1e-5)


@pytest.mark.parametrize("name", list(cases()))
def test_animation_is_the_x3d_motion(converted, name):
    """A channel per OrientationInterpolator, key times key x cycleInterval, each key the X3D key's
    rotation (steps kept, one float32 step apart)."""
    case = converted(name)
    document, buffers = read_gltf(case.glb)
    (animation,) = document["animations"]
    cycle = float(case.x3d.find(".//TimeSensor").get("cycleInterval"))
    interpolators = {i.get("DEF"): i for i in case.x3d.iter("OrientationInterpolator")}
    assert len(animation["channels"]) == len(interpolators)
    nodes = document["nodes"]
    for channel in animation["channels"]:
        sampler = animation["samplers"][channel["sampler"]]
        assert sampler["interpolation"] == "LINEAR" and channel["target"]["path"] == "rotation"
        joint = nodes[channel["target"]["node"]]["name"]
        source = interpolators[f"{joint}_{animation['name']}"]
        times = accessor(document, buffers, sampler["input"]).ravel()
        values = accessor(document, buffers, sampler["output"])
        keys = np.array(source.get("key").split(), float) * cycle
        rows = np.array(source.get("keyValue").replace(",", " ").split(), float).reshape(-1, 4)
        assert (np.diff(times) > 0).all(), "glTF's key times rise strictly"
        held = np.r_[keys[0] > 0, np.zeros(len(keys), bool), keys[-1] < cycle]
        assert len(times) == len(keys) + held.sum()
        inner = times[int(held[0]):len(times) - int(held[-1])]
        assert np.abs(inner - keys).max() < 1e-5
        inner_values = values[int(held[0]):len(values) - int(held[-1])]
        for q, row in zip(inner_values, rows):
            assert np.abs(quaternion_matrix(q) - rotation_matrix(row)).max() < 1e-5
        assert (np.einsum("ij,ij->i", values[1:], values[:-1]) >= 0).all(), "each key on the shortest arc"
    assert animation["extras"] == {"loop": True, "cycleInterval": cycle}


def test_root_translations_become_a_translation_channel(converted, tmp_path):
    """Motion.translations (the root's X3D translation at each key) move the root node."""
    case = converted("welded")
    result = case.result
    keys = np.array([0.0, 0.5, 1.0])
    shifts = np.array([[0, 0, 0], [0.1, -0.05, 0.3], [0, 0, 0]])
    motion = dataclasses.replace(result.motion, translations=[Translation("humanoid_root", keys, shifts)])
    files = output_files("glb", dataclasses.replace(result, motion=motion), "moved.glb")
    (tmp_path / "moved.glb").write_bytes(files["moved.glb"])
    document, buffers = read_gltf(tmp_path / "moved.glb")
    (channel,) = [c for c in document["animations"][0]["channels"] if c["target"]["path"] == "translation"]
    assert channel["target"]["node"] == 0
    sampler = document["animations"][0]["samplers"][channel["sampler"]]
    values = accessor(document, buffers, sampler["output"])
    root = result.humanoid.joints[0].centre
    assert np.abs(values - (root + shifts)).max() < 1e-6
    assert np.allclose(accessor(document, buffers, sampler["input"]).ravel(), keys * result.motion.cycle_interval)


def test_still_figure_has_no_animation(tmp_path):
    result = convert(SAMPLES / "simple.obj", None, Options(animation="none"))
    (tmp_path / "still.glb").write_bytes(output_files("glb", result, "still.glb")["still.glb"])
    document, _ = read_gltf(tmp_path / "still.glb")
    assert "animations" not in document and len(document["skins"]) == 1


@pytest.mark.parametrize("name", ["welded", "welded-skinned"])
def test_glb_and_gltf_hold_the_same(converted, name):
    case = converted(name)
    binary, (blob,) = read_gltf(case.glb)
    text, (decoded,) = read_gltf(case.gltf)
    assert decoded == blob
    assert text.pop("buffers")[0]["uri"].startswith("data:application/octet-stream;base64,")
    binary.pop("buffers")
    assert text == binary


def test_external_buffer_beside_the_gltf(tmp_path):
    target = tmp_path / "my figure.gltf"
    done = invoke(SAMPLES / "simple.obj", target, "--gltf-buffer", "external")
    assert done.returncode == 0, done.stderr
    document, (blob,) = read_gltf(target)
    assert document["buffers"][0]["uri"] == "my%20figure.bin"
    assert (tmp_path / "my figure.bin").read_bytes() == blob and len(blob) == document["buffers"][0]["byteLength"]
    embedded = tmp_path / "embedded.gltf"
    assert invoke(SAMPLES / "simple.obj", embedded).returncode == 0
    assert read_gltf(embedded)[1] == [blob]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["embedded.gltf", "my figure.bin", "my figure.gltf"]


def test_standard_output_gets_the_same_bytes(tmp_path):
    target = tmp_path / "a.glb"
    assert invoke(SAMPLES / "simple.obj", target).returncode == 0
    piped = invoke(SAMPLES / "simple.obj", "-", "--format", "glb", text=False)
    assert piped.returncode == 0 and piped.stdout == target.read_bytes()


@pytest.mark.parametrize("args, words", [
    (("out.glb", "--xite-url", "x_ite.js"), "--xite-url is for .html"),
    (("out.gltf", "--xite-url", "x_ite.js"), "--xite-url is for .html"),
    (("out.glb", "--gltf-buffer", "external"), "is for .gltf output, not .glb"),
    (("out.x3d", "--gltf-buffer", "external"), "is for .gltf output, not .x3d"),
    (("-", "--format", "gltf", "--gltf-buffer", "external"), "give OUT a file name, not -"),
    (("out.glb", "--format", "gltf"), "disagrees with OUT's extension .glb"),
])
def test_options_that_mean_nothing_for_gltf(tmp_path, args, words):
    done = invoke(SAMPLES / "simple.obj", *[tmp_path / a if a.startswith("out") else a for a in args])
    assert done.returncode == 2 and words in done.stderr, done.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # two conversions in worker processes
def test_batch_writes_gltf_with_its_buffers(tmp_path):
    done = invoke("batch", SAMPLES / "simple.obj", SAMPLES / "unwelded.obj", "-o", tmp_path, "--format", "gltf",
                  "--gltf-buffer", "external", "-j", "1")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["simple.bin", "simple.gltf", "unwelded.bin", "unwelded.gltf"]


def test_a_failed_write_leaves_neither_file(tmp_path, monkeypatch):
    """The .bin cannot be written (a folder has its name): the run fails before any work. The
    .gltf's rename fails after the .bin's: the .bin goes again, and no temporary file stays."""
    (tmp_path / "f.bin").mkdir()
    done = invoke(SAMPLES / "simple.obj", tmp_path / "f.gltf", "--gltf-buffer", "external")
    assert done.returncode == 1 and "f.bin: the output is a directory" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.bin"]
    import converter.pipeline as pipeline

    real = pipeline.os.replace

    def failing(source, target):
        if str(target).endswith(".gltf"):
            raise OSError(28, "No space left on device")
        real(source, target)

    monkeypatch.setattr(pipeline.os, "replace", failing)
    target = tmp_path / "g.gltf"
    with pytest.raises(Exception, match="No space left on device"):
        convert(SAMPLES / "simple.obj", target, Options(gltf_buffer="external", animation="none"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.bin"]


HOSTILE = [c for c in corpus(None) if c.outcome == "error"]
OUTPUTS = {"glb": ("out.glb", ()), "gltf": ("out.gltf", ()), "external": ("out.gltf", ("--gltf-buffer", "external"))}


@pytest.fixture(scope="module")
def hostile_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("corpus")
    corpus(folder)
    return folder


@pytest.mark.parametrize("encoding", list(OUTPUTS))
@pytest.mark.parametrize("case", HOSTILE, ids=[c.name for c in HOSTILE])
def test_hostile_input_fails_in_one_line_without_a_file(hostile_files, tmp_path, case, encoding):
    name, extra = OUTPUTS[encoding]
    target = tmp_path / name
    target.write_bytes(b"precious")
    (tmp_path / "out.bin").write_bytes(b"precious too")
    if case.animation:  # a motion clip: the figure is good, the clip is not
        done = invoke(SAMPLES / "simple.obj", target, "--animation", hostile_files / case.file, *extra)
    else:
        done = invoke(hostile_files / case.file, target, *extra)
    lines = done.stderr.splitlines()
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    where = f"{hostile_files / case.file}:{case.line}: " if case.line else f"{hostile_files / case.file}:"
    assert lines[0].startswith(f"poser2hanim: error: {where}") and case.words in lines[0], lines[0]
    assert target.read_bytes() == b"precious" and (tmp_path / "out.bin").read_bytes() == b"precious too"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin", name], "no temporary file left"


def usemtl_figure(path: Path) -> list[str]:
    """simple.obj with a material named before each group's faces, three materials in turn; their
    names in the order they first appear."""
    out, names = [], ["cloth", "skin", "hair"]
    groups = 0
    for line in (SAMPLES / "simple.obj").read_text().splitlines():
        out.append(line)
        if line.startswith("g "):
            out.append(f"usemtl {names[groups % 3]}")
            groups += 1
    path.write_text("\n".join(out) + "\n")
    return names


def test_a_material_per_obj_material(tmp_path):
    names = usemtl_figure(tmp_path / "dressed.obj")
    assert invoke(tmp_path / "dressed.obj", tmp_path / "dressed.glb").returncode == 0
    document, buffers = read_gltf(tmp_path / "dressed.glb")
    assert [m["name"] for m in document["materials"]] == names
    assert all(m["pbrMetallicRoughness"]["metallicFactor"] == 0 and m["doubleSided"] for m in document["materials"])
    from converter.formats.obj import read

    mesh = read(tmp_path / "dressed.obj")
    triangles = np.bincount(mesh.face_material, mesh.face_sizes() - 2)
    for primitive in document["meshes"][0]["primitives"]:
        count = document["accessors"][primitive["indices"]]["count"]
        assert count == 3 * triangles[primitive["material"]], names[primitive["material"]]


@pytest.mark.slow  # a conversion of a figure of 200,000 vertices
def test_32_bit_indices_above_65535_vertices(tmp_path):
    from gltf.big_figure import subdivided

    source = subdivided(SAMPLES / "welded.obj", tmp_path / "big.obj", more_than=65535)
    assert invoke(source, tmp_path / "big.glb", "--animation", "none").returncode == 0
    document, buffers = read_gltf(tmp_path / "big.glb")
    attributes, indices = mesh_arrays(document, buffers)
    assert len(attributes["POSITION"]) > 65535
    assert document["accessors"][document["meshes"][0]["primitives"][0]["indices"]]["componentType"] == INT
    assert indices[0].max() == len(attributes["POSITION"]) - 1
