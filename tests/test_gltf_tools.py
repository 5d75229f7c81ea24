"""The glTF outputs in the tools their users open them with: the Khronos glTF-Validator (0 errors,
0 warnings), three.js's GLTFLoader under node (one SkinnedMesh, the H-Anim bones where the X3D puts
the joints, a first clip that moves the right wrist) and Debian's Blender 3.4, headless (one
armature with those bones, a mesh bound to it, an action that moves the right wrist).

Every sample and shared figure, rigid and skinned, in .glb and .gltf, and each animation source.
tests/gltf/check.mjs and tests/gltf/blender_check.py report what the tools find; the judging is here.
Needs `(cd tests/gltf && npm ci)` and `apt-get install blender python3-numpy` (README); marked gltf
and browser, out of the quick loop.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, SAMPLES, SHARED, sample_names, shared_models
from converter.formats import output_files
from converter.pipeline import Options, convert
from gltf.independent import x3d_joint_centres

HERE = REPO / "tests" / "gltf"
JOINT_AGREEMENT = 1e-3  # metres: three.js's bones as loaded and the X3D's joint centres
HAND_TRAVEL = 0.1  # of the height: the first clip's middle moves the right wrist at least this far
WEIGHT_SUM = 1e-6  # three.js's weights of a vertex sum to 1 within this
HANDS = ("r_wrist", "r_radiocarpal")
BLENDER = ["blender", "-b", "--factory-startup", "--python-use-system-env", "--python", str(HERE / "blender_check.py"), "--"]
BLENDER_ENV = {"PYTHONPATH": "/usr/lib/python3/dist-packages"}  # Debian's numpy, not the venv's numpy 2
KEYS = {"name": "wave", "cycleInterval": 2.0, "loop": True, "joints": {
    "r_shoulder": [[0, {"euler": [0, 0, 0]}], [1, {"euler": [0, 0, -80]}], [2, {"euler": [0, 0, 0]}]],
    "r_elbow": [[0, {"axis_angle": [0, 0, 1, 0]}], [1, {"axis_angle": [1, 0, 0, 1.2]}], [2, {"axis_angle": [0, 0, 1, 0]}]]}}


@dataclass
class Case:
    name: str
    source: Path
    options: dict = field(default_factory=dict)
    encodings: tuple[str, ...] = ("glb", "gltf")


def figures() -> list[tuple[str, Path]]:
    found = [(name, SAMPLES / f"{name}.obj") for name in sample_names()]
    return found + [(name, SHARED / "models" / name / f"{name}.obj") for name in shared_models() if not name.startswith("<")]


def bvh_clip() -> Path | None:
    """A motion-capture clip of ../shared/motions, for `--animation x.bvh`."""
    clips = sorted((SHARED / "motions").glob("*.bvh"))
    return clips[0] if clips else None


def cases() -> list[Case]:
    """Each figure rigid and skinned with its salute; then the rest poses, H-Anim 2.0's names, a
    keyframe file, the buffer beside a .gltf, and a BVH clip (skipped until BVH is read)."""
    found = []
    for name, source in figures():
        found.append(Case(f"{name}-rigid", source))
        found.append(Case(f"{name}-skinned", source, {"skin": "skinned", "smooth_weights": True}))
    found += [
        Case("posed-hanim", SAMPLES / "posed.obj", {"rest_pose": "hanim"}),
        Case("simple-4.0-tpose", SAMPLES / "simple.obj", {"x3d_version": "4.0", "rest_pose": "tpose", "skin": "skinned"}),
        Case("unwelded-keys", SAMPLES / "unwelded.obj", {"animation": "keys.json"}),
        Case("welded-external", SAMPLES / "welded.obj", {"gltf_buffer": "external"}, ("gltf",)),
        Case("welded-bvh", SAMPLES / "welded.obj", {"animation": "bvh"}),
        Case("unwelded-skinned-bvh", SAMPLES / "unwelded.obj", {"animation": "bvh", "skin": "skinned"}),
    ]
    return found


def params() -> list[str]:
    return [f"{case.name}.{encoding}" for case in cases() for encoding in case.encodings]


@dataclass
class Reports:
    folder: Path
    node: dict = field(default_factory=dict)  # file name -> what check.mjs found
    blender: dict = field(default_factory=dict)  # file name -> what blender_check.py found
    joints: dict = field(default_factory=dict)  # case name -> (H-Anim joint names, X3D centres)
    skipped: dict = field(default_factory=dict)  # case name -> why it did not convert


@pytest.fixture(scope="session")
def tools() -> None:
    """node with the validator and three.js, and Blender: a skip when absent, a failure under CI=true."""
    problems = []
    if not (HERE / "node_modules" / "gltf-validator").is_dir() or not (HERE / "node_modules" / "three").is_dir():
        problems.append("tests/gltf/node_modules is missing: (cd tests/gltf && npm ci)")
    if shutil.which("node") is None:
        problems.append("node is missing")
    if shutil.which("blender") is None:
        problems.append("blender is missing: apt-get install blender python3-numpy")
    if problems:
        if os.environ.get("CI") == "true":
            pytest.fail("; ".join(problems) + ", and CI=true")
        pytest.skip("; ".join(problems))


def _setting(case: Case, folder: Path) -> dict:
    options = dict(case.options)
    if options.get("animation") == "keys.json":
        options["animation"] = folder / "keys.json"
    elif options.get("animation") == "bvh":
        options["animation"] = bvh_clip()
    return options


def _convert(case: Case, folder: Path, reports: Reports) -> list[Path]:
    """The case's files, written as the pipeline writes them; none when ../shared has no clip."""
    if case.name.endswith("-bvh") and bvh_clip() is None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"no BVH clip in {SHARED / 'motions'}, and CI=true: the shared reference material must be present")
        reports.skipped[case.name] = f"no BVH clip in {SHARED / 'motions'}"
        return []
    result = convert(case.source, None, Options(**_setting(case, folder)))
    reports.joints[case.name] = ([j.name for j in result.humanoid.joints], x3d_joint_centres(result.tree))
    written = []
    for encoding in case.encodings:
        name = f"{case.name}.{encoding}"
        for file, data in output_files(encoding, result, name, gltf_buffer=case.options.get("gltf_buffer")).items():
            (folder / file).write_bytes(data)
        written.append(folder / name)
    return written


def lines(command: list[str], prefix: str = "", env: dict | None = None) -> dict:
    done = subprocess.run(command, capture_output=True, text=True, timeout=1800, cwd=HERE,
                          env={**os.environ, **(env or {})})
    found = [json.loads(line[len(prefix):]) for line in done.stdout.splitlines() if line.startswith(prefix + "{")]
    assert found, f"{command[0]} reported nothing: {done.stderr[-2000:]}"
    return {Path(f["file"]).name: f for f in found}


@pytest.fixture(scope="session")
def gltf_tools(tmp_path_factory, tools) -> Reports:
    """Every case converted, then checked by the validator and three.js, and its .glb (and the
    external .gltf) by Blender, each tool in one process."""
    folder = tmp_path_factory.mktemp("gltf-tools")
    (folder / "keys.json").write_text(json.dumps(KEYS))
    reports = Reports(folder)
    files = [f for case in cases() for f in _convert(case, folder, reports)]
    reports.node = lines(["node", "check.mjs", *map(str, files)])
    in_blender = [f for f in files if f.suffix == ".glb" or f.name == "welded-external.gltf"]
    reports.blender = lines(BLENDER + [str(f) for f in in_blender], "GLTFCHECK ", BLENDER_ENV)
    return reports


def _case_of(reports: Reports, file: str) -> str:
    name = file.rsplit(".", 1)[0]
    if name in reports.skipped:
        pytest.skip(reports.skipped[name])
    return name


@pytest.mark.parametrize("file", params())
def test_validator_finds_nothing_wrong(gltf_tools, file):
    _case_of(gltf_tools, file)
    found = gltf_tools.node[file]
    counts = found["validator"]
    assert (counts["errors"], counts["warnings"]) == (0, 0), counts["messages"]


@pytest.mark.parametrize("file", params())
def test_threejs_loads_a_skinned_humanoid_that_moves(gltf_tools, file):
    case = _case_of(gltf_tools, file)
    found = gltf_tools.node[file]
    assert "error" not in found, found.get("error")
    names, centres = gltf_tools.joints[case]
    assert found["skinnedMeshes"] == 1
    assert sorted(found["boneNames"]) == sorted(names) and found["bones"] == len(names)
    gaps = {j: np.linalg.norm(np.array(found["joints"][j]) - centres[j]) for j in names}
    assert max(gaps.values()) < JOINT_AGREEMENT, max(gaps.items(), key=lambda kv: kv[1])
    assert found["worstWeightSumError"] < WEIGHT_SUM
    assert found["clips"] and found["handTravel"] > HAND_TRAVEL, found["handTravel"]


@pytest.mark.parametrize("file", [f for f in params() if f.endswith(".glb")] + ["welded-external.gltf"])
def test_blender_imports_an_armature_bound_mesh_and_action(gltf_tools, file):
    case = _case_of(gltf_tools, file)
    found = gltf_tools.blender[file]
    assert "error" not in found, found.get("error")
    names, _ = gltf_tools.joints[case]
    assert found["armatures"] == 1 and found["boundMeshes"] == 1 == found["meshes"]
    assert sorted(found["bones"]) == sorted(names)
    assert found["actions"] and found["handTravel"] > HAND_TRAVEL, found


@pytest.mark.slow  # a figure of 220,000 vertices: converted, validated, loaded and imported
def test_big_figure_with_32_bit_indices_in_every_tool(tools, tmp_path):
    from gltf.big_figure import subdivided

    source = subdivided(SAMPLES / "welded.obj", tmp_path / "big.obj", more_than=65535)
    result = convert(source, None, Options())
    (tmp_path / "big.glb").write_bytes(output_files("glb", result, "big.glb")["big.glb"])
    node = lines(["node", "check.mjs", str(tmp_path / "big.glb")])["big.glb"]
    assert (node["validator"]["errors"], node["validator"]["warnings"]) == (0, 0), node["validator"]["messages"]
    assert node["skinnedMeshes"] == 1 and node["handTravel"] > HAND_TRAVEL
    blender = lines(BLENDER + [str(tmp_path / "big.glb")], "GLTFCHECK ", BLENDER_ENV)["big.glb"]
    assert blender["armatures"] == 1 and blender["boundMeshes"] == 1 and blender["handTravel"] > HAND_TRAVEL
