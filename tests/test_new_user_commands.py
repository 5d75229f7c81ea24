"""Issue 30, findings 5-10: commands that did not do what they say.

5. pose writes standard output for OUT -; 6. validate reads standard input for -;
7. validate checks the tool's own .x3dv, .wrl and .x3dj (read back into the XML encoding's tree),
   and says which formats it cannot check; 8. schema fetch --from takes a folder;
9. pose --help's examples bend the joints the natural way; 10. pose --angles and --animation
   take the same files.
"""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from lxml import etree

from cli_run import error_lines, invoke
from conftest import SAMPLES, require_shared

ANGLES = {"lThigh": [0, -30, 0]}
README_ANIMATION = {  # the README's --animation example
    "name": "wave", "cycleInterval": 2.0, "loop": True, "joints": {
        "r_shoulder": [[0, {"euler": [0, 0, 0]}], [1, {"euler": [0, 0, -80]}], [2, {"euler": [0, 0, 0]}]],
        "r_elbow": [[0, {"axis_angle": [0, 0, 1, 0]}], [1, {"axis_angle": [1, 0, 0, 1.2]}],
                    [2, {"axis_angle": [0, 0, 1, 0]}]]}}


@pytest.fixture
def angles(tmp_path):
    path = tmp_path / "angles.json"
    path.write_text(json.dumps(ANGLES))
    return path


# 5. pose to standard output


def test_pose_to_standard_output(tmp_path, angles):
    file_out = tmp_path / "posed.obj"
    assert invoke("pose", SAMPLES / "simple.obj", file_out, "--angles", angles).returncode == 0
    done = invoke("pose", SAMPLES / "simple.obj", "-", "--angles", angles, cwd=tmp_path, text=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout == file_out.read_bytes()
    assert not (tmp_path / "-").exists()


def test_pose_from_standard_input(tmp_path, angles):
    out = tmp_path / "posed.obj"
    done = invoke("pose", "-", out, "--angles", angles, input=(SAMPLES / "simple.obj").read_bytes())
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == invoke("pose", SAMPLES / "simple.obj", "-", "--angles", angles, text=False).stdout


# 6. validate from standard input


def test_validate_reads_standard_input(tmp_path):
    out = tmp_path / "simple.x3d"
    assert invoke(SAMPLES / "simple.obj", out, "--animation", "none").returncode == 0
    done = invoke("validate", "-", input=out.read_bytes())
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("<stdin>: valid (H-Anim rules")
    bad = out.read_text().replace('name="l_knee"', 'name="l_kne"')
    line = next(n for n, text in enumerate(bad.splitlines(), 1) if 'name="l_kne"' in text)
    done = invoke("validate", "-", input=bad)
    assert done.returncode == 1 and f"<stdin>:{line}: HAnimJoint name l_kne is not an H-Anim 1.0 name" in done.stderr


# 7. validate every encoding the tool writes


ENCODINGS = {".x3dv": "ClassicVRML", ".wrl": "VRML97", ".x3dj": "JSON", ".json": "JSON"}
CASES = {"simple": ("simple", ()), "welded-4.0": ("welded", ("--x3d-version", "4.0")),
         "skinned": ("simple", ("--skin", "skinned", "--animation", "none"))}


def written(tmp_path, case: str, suffix: str):
    name, options = CASES[case]
    out = tmp_path / f"{case}{suffix}"
    done = invoke(SAMPLES / f"{name}.obj", out, *options)
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize("suffix", list(ENCODINGS))
@pytest.mark.parametrize("case", list(CASES))
def test_validate_checks_the_tools_own_encodings(tmp_path, case, suffix):
    if suffix == ".wrl" and case == "welded-4.0":
        pytest.skip(".wrl is X3D 3.3 only")
    out = written(tmp_path, case, suffix)
    done = invoke("validate", out)
    assert done.returncode == 0, done.stderr
    joints = 55 if case.startswith("welded") else 21
    assert done.stdout == (f"{out}: valid (H-Anim rules, the X3D XML Schema does not apply to "
                           f"{ENCODINGS[suffix]}; {joints} joints)\n")


def normalised(tree) -> list[tuple]:
    """Every element as (tag, attributes), number lists and MF strings with their spaces made one,
    containerFields that only repeat the node's default left out."""
    from converter import tables

    nodes = tables.x3d_nodes()
    out = []
    for element in tree.getroot().iter():
        if not isinstance(element.tag, str):
            continue
        attributes = {k: " ".join(v.split()) for k, v in element.attrib.items() if not k.startswith("{")}
        if element.tag in nodes and attributes.get("containerField") == nodes[element.tag].container:
            del attributes["containerField"]
        out.append((element.tag, attributes))
    return out


@pytest.mark.parametrize("suffix", [".x3dv", ".x3dj"])
@pytest.mark.parametrize("case", list(CASES))
def test_the_readers_give_back_the_xml_tree(tmp_path, case, suffix):
    from converter.formats import scene_reader_for
    from converter.validate import parse_document

    xml = parse_document(written(tmp_path, case, ".x3d"))
    back = scene_reader_for(f"x{suffix}")(written(tmp_path, case, suffix))
    assert normalised(back) == normalised(xml)


def test_the_wrl_reader_gives_back_the_hanim_1_0_skeleton(tmp_path):
    from converter.formats import scene_reader_for
    from converter.validate import parse_document

    xml = parse_document(written(tmp_path, "simple", ".x3d"))
    back = scene_reader_for("x.wrl")(written(tmp_path, "simple", ".wrl"))
    kinds = ("HAnimHumanoid", "HAnimJoint", "HAnimSegment", "HAnimSite", "IndexedFaceSet", "ROUTE")
    facts = lambda tree: [(e.tag, e.get("DEF"), e.get("USE"), e.get("name"), e.get("center"), e.get("coordIndex"),  # noqa: E731
                           e.get("toNode")) for e in tree.getroot().iter(*kinds)]
    assert facts(back) == facts(xml)


def test_a_damaged_classic_file_names_the_problem_and_its_line(tmp_path):
    out = written(tmp_path, "simple", ".x3dv")
    text = out.read_text().replace('name "l_knee"', 'name "l_kne"')
    out.write_text(text)
    line = next(n for n, row in enumerate(text.splitlines(), 1) if 'name "l_kne"' in row) - 1  # the node's own line
    done = invoke("validate", out)
    assert done.returncode == 1
    assert f"{out}:{line}: HAnimJoint name l_kne is not an H-Anim 1.0 name" in done.stderr
    assert done.stdout == f"{out}: 2 problems (H-Anim rules, the X3D XML Schema does not apply to ClassicVRML; 21 joints)\n"


def test_a_broken_classic_file_is_one_error_line(tmp_path):
    out = written(tmp_path, "simple", ".x3dv")
    text = out.read_text()
    out.write_text(text[: len(text) // 2])
    done = invoke("validate", out)
    assert done.returncode == 1 and len(error_lines(done.stderr)) == 1 and "Traceback" not in done.stderr
    json_out = written(tmp_path, "simple", ".x3dj")
    json_out.write_text(json_out.read_text()[:-20])
    done = invoke("validate", json_out)
    assert done.returncode == 1 and error_lines(done.stderr) and "not valid JSON" in done.stderr


def test_an_html_page_cannot_be_checked_and_says_so(tmp_path):
    out = written(tmp_path, "simple", ".html")
    done = invoke("validate", out)
    assert done.returncode == 2
    assert "cannot check" in done.stderr and ".html" in done.stderr and "not well-formed" not in done.stderr


def test_a_gltf_file_cannot_be_checked_and_says_what_it_is(tmp_path):
    out = written(tmp_path, "simple", ".glb")
    done = invoke("validate", out)
    assert done.returncode == 2
    assert "cannot check .glb files: glTF is no X3D document" in done.stderr and "web page" not in done.stderr


# 8. schema fetch from a folder


@pytest.mark.slow  # compiles both schemas, three times
def test_schema_fetch_from_a_folder(tmp_path):
    folder = require_shared("schemas", "x3d")
    for how, source in (("path", str(folder)), ("file", folder.as_uri()), ("relative", "x3d")):
        env = {"XDG_CACHE_HOME": str(tmp_path / how)}
        done = invoke("schema", "fetch", "--from", source, env=env, cwd=folder.parent)
        assert done.returncode == 0, done.stderr
        cache = tmp_path / how / "poser2hanim" / "schemas"
        assert (cache / "x3d-3.3.xsd").read_bytes() == (folder / "x3d-3.3.xsd").read_bytes()
        assert f"from {folder.as_uri()}/" in invoke("schema", "path", env=env).stdout


def test_schema_fetch_from_a_missing_folder(tmp_path):
    done = invoke("schema", "fetch", "--from", tmp_path / "nothing", env={"XDG_CACHE_HOME": str(tmp_path)})
    assert done.returncode == 1 and "internal error" not in done.stderr
    assert error_lines(done.stderr) == done.stderr.splitlines() and "nothing" in done.stderr


# 9. pose --help's examples


def pose_examples() -> list[dict]:
    text = invoke("pose", "--help").stdout
    return [json.loads(found) for found in re.findall(r"'(\{.*\})'", text)]


def group_centres(path) -> dict[str, np.ndarray]:
    from converter.formats import obj

    mesh = obj.read(path)
    centres = {}
    for code, names in enumerate(mesh.group_names):
        corners, _ = mesh.corners(np.flatnonzero(mesh.face_group == code))
        centres[names[0]] = mesh.vertices[np.unique(mesh.corner_vertex[corners])].mean(axis=0)
    return centres


def test_pose_help_documents_the_hinges_signs():
    text = " ".join(invoke("pose", "--help").stdout.split())
    assert "negative beta flexes the elbow" in text and "positive beta flexes the knee" in text


@pytest.mark.parametrize("name", ["simple", "welded"])
def test_pose_help_examples_bend_the_natural_way(tmp_path, name):
    examples = pose_examples()
    assert examples and any("lForeArm" in e for e in examples) and any("rShin" in e for e in examples)
    rest = group_centres(SAMPLES / f"{name}.obj")
    for n, example in enumerate(examples):
        angles, out = tmp_path / f"{n}.json", tmp_path / f"{n}.obj"
        angles.write_text(json.dumps(example))
        assert invoke("pose", SAMPLES / f"{name}.obj", out, "--angles", angles).returncode == 0
        posed = group_centres(out)
        height = np.ptp(np.array(list(rest.values()))[:, 1])
        if "lForeArm" in example:  # the hand toward the shoulder, in front of the body (+Z)
            assert np.linalg.norm(posed["lHand"] - posed["lShldr"]) < 0.8 * np.linalg.norm(rest["lHand"] - rest["lShldr"])
            assert posed["lHand"][2] - rest["lHand"][2] > 0.05 * height
        if "rShin" in example:  # the foot toward the buttock, behind (-Z)
            assert np.linalg.norm(posed["rFoot"] - posed["rThigh"]) < 0.9 * np.linalg.norm(rest["rFoot"] - rest["rThigh"])
            assert rest["rFoot"][2] - posed["rFoot"][2] > 0.05 * height


# 10. one format for pose --angles and --animation


def test_pose_takes_the_readmes_animation_file(tmp_path):
    keys = tmp_path / "wave.json"
    keys.write_text(json.dumps(README_ANIMATION))
    rest = group_centres(SAMPLES / "simple.obj")
    for at, raised in (("0", False), ("1", True), ("0.5", True)):
        out = tmp_path / f"at{at}.obj"
        done = invoke("pose", SAMPLES / "simple.obj", out, "--angles", keys, "--at", at)
        assert done.returncode == 0, done.stderr
        lifted = group_centres(out)["rHand"][1] - rest["rHand"][1]
        assert (lifted > 0.01) == raised, (at, lifted)
    out = tmp_path / "default.obj"
    assert invoke("pose", SAMPLES / "simple.obj", out, "--angles", keys).returncode == 0
    assert out.read_bytes() == (tmp_path / "at0.obj").read_bytes(), "--at defaults to the first key, at 0 s"
    done = invoke("pose", SAMPLES / "simple.obj", out, "--angles", keys, "--at", "3")
    assert done.returncode == 1 and "--at 3 is outside the animation's 0-2 s" in done.stderr


def test_animation_takes_a_flat_object_of_rotations(tmp_path):
    still = tmp_path / "still.json"
    still.write_text(json.dumps({"r_shoulder": [0, 0, -80], "rForeArm": {"euler": [0, -45, 0]}}))
    out = tmp_path / "still.x3d"
    done = invoke(SAMPLES / "simple.obj", out, "--animation", still)
    assert done.returncode == 0, done.stderr
    tree = etree.parse(str(out))
    moved = {e.get("DEF") for e in tree.iter("OrientationInterpolator")}
    assert moved == {"r_shoulder_pose", "r_elbow_pose"}
    routes = {(r.get("fromNode"), r.get("toNode")) for r in tree.iter("ROUTE")}
    assert ("r_elbow_pose", "hanim_r_elbow") in routes


def test_pose_and_animation_read_one_rotation_alike(tmp_path):
    """The flat object posed by pose and played by --animation turn the joints alike."""
    from converter.animate import rotations_at
    from converter.kinematics import Body
    from converter.options import Options
    from converter.pipeline import build

    still = tmp_path / "still.json"
    still.write_text(json.dumps({"r_shoulder": [0, 0, -80]}))
    shutil.copy(SAMPLES / "simple.obj", tmp_path / "simple.obj")
    result = build(tmp_path / "simple.obj", Options(animation=str(still)))
    body = Body.from_humanoid(result.humanoid)
    turn = rotations_at(body, result.motion, 0.5)[body.index["r_shoulder"]]
    keys = tmp_path / "keys.json"
    keys.write_text(json.dumps({"joints": {"r_shoulder": [[0, [0, 0, -80]]]}}))
    posed = [tmp_path / "a.obj", tmp_path / "b.obj"]
    for path, out in ((still, posed[0]), (keys, posed[1])):
        assert invoke("pose", tmp_path / "simple.obj", out, "--angles", path).returncode == 0
    assert posed[0].read_bytes() == posed[1].read_bytes()
    assert np.degrees(np.arccos((np.trace(turn) - 1) / 2)) == pytest.approx(80, abs=1e-6)
