"""The outputs in real X3D browsers: X_ITE in Debian's Chromium, and Castle Game Engine's tools.

A schema-valid file can still render nothing, so each output is loaded, its humanoid looked at in
the browser's own scene graph, its salute watched for motion, and its screenshot checked for a
framed figure. Deliberately broken files must fail the same checks. Screenshots stay in
build/screens/ after the run.

Needs: node with tests/browser/node_modules (npm ci --ignore-scripts), /usr/bin/chromium,
tovrmlx3d, view3dscene and xvfb-run (Debian packages chromium view3dscene xvfb xauth).
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import REPO, SAMPLES, SHARED, require_shared, sample_names, shared_models
from converter.pipeline import Options, convert
from support.variants import POSTURES

HERE = Path(__file__).parent / "browser"
BUILD = REPO / "build"
SCREENS = BUILD / "screens"
# Chromium's own GPU notes about the screenshot's pixel read-back, not messages from X_ITE
CHROMIUM_GL_NOTE = "[.WebGL-"
# Castle writes this notice to every log before it opens any file (see test_castle_notice_is_not_about_the_file)
CASTLE_STARTUP_NOTICE = "Warning: Using ApplicationConfig("
MIN_COVERAGE = 0.02
MIN_MOTION = 0.002  # share of the screenshot's pixels that a salute or a wave changes
MIN_POSTURE_CHANGE = 0.01  # share of the screenshot's pixels that a posture changes from the rest pose
# Castle Game Engine 4.2 predates HAnim 2.0's HAnimHumanoid fields: it warns that it does not know
# them and reads on (see test_castle_gap_is_the_hanim_2_fields_alone)
CASTLE_HANIM_2_GAP = ('Unknown X3D field name (unhandled X3D XML attribute) "loa" in node "HAnimHumanoid"',
                      'Unknown X3D field name (unhandled X3D XML attribute) "skeletalConfiguration" in node "HAnimHumanoid"')


def tools_missing() -> list[str]:
    missing = [tool for tool in ("node", "tovrmlx3d", "view3dscene", "xvfb-run") if not shutil.which(tool)]
    if not Path(os.environ.get("CHROMIUM", "/usr/bin/chromium")).exists():
        missing.append("chromium")
    if not (HERE / "node_modules" / "x_ite").is_dir() or not (HERE / "node_modules" / "playwright-core").is_dir():
        missing.append("tests/browser/node_modules (npm ci --ignore-scripts)")
    return missing


def require_browsers() -> None:
    """Skip when a browser tool is missing; under CI=true that is a failure."""
    missing = tools_missing()
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests need {', '.join(missing)}, and CI=true")
        pytest.skip(f"browser tests need {', '.join(missing)}")


@pytest.fixture(scope="session", autouse=True)
def browsers_present():
    require_browsers()


def animation_file() -> Path:
    path = BUILD / "browser" / "wave.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"name": "wave", "cycleInterval": 2, "joints": {
        "l_shoulder": [[0, [0, 0, 0]], [1, [0, 0, 70]], [2, [0, 0, 0]]],
        "l_elbow": [[0, [0, 0, 0]], [1, [0, 60, 0]], [2, [0, 0, 0]]],
    }}))
    return path


def cases() -> list[tuple[str, Path, Options]]:
    """(name, OBJ, options) for every sample, every shared figure, and each output option."""
    found = [(name, SAMPLES / f"{name}.obj", Options()) for name in sample_names()]
    for name in shared_models():
        if (SHARED / "models" / name).is_dir():
            found.append((name, SHARED / "models" / name / f"{name}.obj", Options()))
    found.append(("simple-still", SAMPLES / "simple.obj", Options(animation="none")))
    found.append(("posed-wave", SAMPLES / "posed.obj", Options(animation=str(animation_file()))))
    # X3D 4.0 with HAnim 2.0, and skinned humanoids: only the skin is drawn, so motion in the
    # pictures is the skin bending
    found.append(("welded-4.0", SAMPLES / "welded.obj", Options(x3d_version="4.0")))
    found.append(("simple-skinned", SAMPLES / "simple.obj", Options(skin="skinned")))
    found.append(("welded-smooth-4.0", SAMPLES / "welded.obj",
                  Options(skin="skinned", smooth_weights=True, x3d_version="4.0")))
    # a figure seated by the project's poser, stood up into H-Anim's default position: the file
    # shows it seated through its joints' initial rotations, and salutes from there
    found.append(("seated-hanim-still", SEATED, Options(rest_pose="hanim", animation="none")))
    found.append(("seated-hanim", SEATED, Options(rest_pose="hanim")))
    found += [(f"{name}-hanim-still", path, Options(rest_pose="hanim", animation="none"))
              for name, _, _, path in posed_shared()]
    return found


CLIP = SHARED / "motions" / "131_01.bvh"
LEG_JOINTS = ("l_hip", "l_knee", "r_hip", "r_knee")
LEGS_TURN = np.radians(5)  # the least each leg joint turns over the looks at a walking clip
ROOT_TRAVEL = 0.05  # metres the walking figure's root moves over the looks, at the least
# The viewpoints of a walking figure frame its whole path, 2.7 m deep for 131_01 beside a 2.4 m
# viewing distance: at the path's far end the figure is about half as tall in the picture
MOCAP_COVERAGE = MIN_COVERAGE / 4


def mocap_cases() -> list[tuple[str, Path, Options]]:
    """Motion capture retargeted onto figures: interpolators on the legs, arms, spine and root."""
    if not CLIP.is_file():
        return []
    return [("welded-bvh", SAMPLES / "welded.obj", Options(animation=str(CLIP))),
            ("simple-bvh-skinned", SAMPLES / "simple.obj", Options(animation=str(CLIP), skin="skinned"))]


SEATED = BUILD / "browser" / "seated.obj"
# an unwelded and a welded shared figure, posed by the project's poser in every posture and stood
# up into H-Anim's default position: each file must still show its posture
POSED_FIGURES = ("KoreanCharacter06Ga", "makehuman")


def posed_shared() -> list[tuple[str, str, Path, Path]]:
    """(name, posture, shared OBJ, posed OBJ) for each of POSED_FIGURES present, in each posture."""
    return [(f"{figure}-{posture}", posture, SHARED / "models" / figure / f"{figure}.obj",
             BUILD / "browser" / f"{figure}-{posture}.obj")
            for figure in POSED_FIGURES if (SHARED / "models" / figure).is_dir() for posture in sorted(POSTURES)]


def posed_by_command(figure: Path, target: Path, posture: str) -> None:
    """The figure posed in one of the test postures with the pose command."""
    angles = {joint: {"axis_angle": [x, y, z, float(np.radians(degrees))]}
              for joint, (x, y, z, degrees) in POSTURES[posture].items()}
    path = target.with_suffix(".json")
    path.write_text(json.dumps(angles))
    done = subprocess.run([sys.executable, "-m", "converter", "pose", str(figure), str(target), "--angles", str(path)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def without_posture(path: Path, target: Path) -> Path:
    """The file with the joints' initial rotations and translations taken out: the rest pose."""
    tree = etree.parse(str(path))
    for joint in tree.getroot().iter("HAnimJoint"):
        joint.attrib.pop("rotation", None)
        joint.attrib.pop("translation", None)
    tree.write(str(target), xml_declaration=True, encoding="UTF-8")
    return target


def broken_files(good: Path) -> dict[str, Path]:
    """The good file with a ROUTE to a node that is not there, and with a node type no one knows."""
    tree = etree.parse(str(good))
    route = tree.getroot().find(".//ROUTE[@toField='set_rotation']")
    route.set("toNode", "hanim_r_nowhere")
    missing_route = BUILD / "browser" / "broken_route.x3d"
    tree.write(str(missing_route), xml_declaration=True, encoding="UTF-8")
    tree = etree.parse(str(good))
    segment = tree.getroot().find(".//HAnimSegment[@name='r_forearm']")
    segment.tag = "HAnimSegmnt"
    unknown_node = BUILD / "browser" / "broken_node.x3d"
    tree.write(str(unknown_node), xml_declaration=True, encoding="UTF-8")
    return {"broken_route": missing_route, "broken_node": unknown_node}


@pytest.fixture(scope="session")
def outputs() -> dict[str, Path]:
    folder = BUILD / "browser"
    folder.mkdir(parents=True, exist_ok=True)
    SCREENS.mkdir(parents=True, exist_ok=True)
    files = {}
    posed_by_command(SAMPLES / "welded.obj", SEATED, "seated")
    for _, posture, source, posed in posed_shared():
        posed_by_command(source, posed, posture)
    for name, source, options in cases():
        files[name] = folder / f"{name}.x3d"
        convert(source, files[name], options)
    files.update(broken_files(files["welded"]))
    for name, source, options in mocap_cases():
        files[name] = folder / f"{name}.x3d"
        convert(source, files[name], options)
    if CLIP.is_file():
        files["welded-hanim-motion"] = folder / "welded-hanim-motion.x3d"
        convert(SAMPLES / "welded.obj", files["welded-hanim-motion"],
                Options(x3d_version="4.0", animation=str(CLIP), motion_node="hanim-motion"))
    files["hanim-motion-probe"] = hanim_motion_probe(folder / "hanim-motion-probe.x3d")
    files["seated-rest-still"] = without_posture(files["seated-hanim-still"], folder / "seated-rest-still.x3d")
    for name, _, _, _ in posed_shared():
        files[f"{name}-rest-still"] = without_posture(files[f"{name}-hanim-still"], folder / f"{name}-rest-still.x3d")
    return files


@pytest.fixture(scope="session")
def xite(outputs) -> dict[str, dict]:
    """X_ITE's report on every output, from one browser session."""
    run = subprocess.run(["node", str(HERE / "xite.mjs"), "--out", str(SCREENS), *map(str, outputs.values())],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    reports = [json.loads(line) for line in run.stdout.splitlines()]
    return {report["name"]: report for report in reports}


PROBE_JOINTS = ("l_shoulder", "r_elbow", "l_hip", "vl1")  # turned by the probe's HAnimMotion, each its own way


def hanim_motion_probe(target: Path) -> Path:
    """An X3D 4.0 file whose HAnimMotion holds known rotations still (written as the converter's Z, Y,
    X Euler channels), and beside it the rotations (axis-angle rows) as JSON."""
    from converter.kinematics import axis_angle, rotations_of
    from converter.model import Interpolator, Motion
    from converter.scene import with_motion, x3d_document
    from converter.formats import x3d

    humanoid = convert(SAMPLES / "simple.obj", None, Options(animation="none", x3d_version="4.0")).humanoid
    rows = axis_angle(rotations_of(np.random.default_rng(3).normal(size=(len(PROBE_JOINTS), 3)),
                                   np.linspace(0.4, 2.6, len(PROBE_JOINTS))))
    motion = Motion("probe", 2.0, True, [Interpolator(j, np.array([0.0, 1.0]), np.array([r, r]))
                                         for j, r in zip(PROBE_JOINTS, rows)], frame_time=1.0)
    target.write_bytes(x3d.encode(with_motion(x3d_document(humanoid, None, "4.0"), motion, "hanim-motion")))
    target.with_suffix(".json").write_text(json.dumps(dict(zip(PROBE_JOINTS, rows.tolist()))))
    return target


def joints_in(path: Path) -> int:
    return len(etree.parse(str(path)).getroot().findall(".//HAnimJoint[@DEF]"))


def xite_problems(report: dict, path: Path) -> list[str]:
    problems = []
    if not report["loaded"]:
        problems.append(f"load failed: {report.get('error')}")
    for message in report["console"]:
        if message["type"] in ("error", "pageerror", "warning") and not message["text"].startswith(CHROMIUM_GL_NOTE):
            problems.append(f"{message['type']}: {message['text'][:200]}")
    if not report["loaded"]:
        return problems
    humanoids = report["scene"]["humanoids"]
    if len(humanoids) != 1:
        problems.append(f"{len(humanoids)} humanoids in the scene graph")
    elif len(humanoids[0]["joints"]) < joints_in(path) or not humanoids[0]["joints"]:
        problems.append(f"the humanoid lists {len(humanoids[0]['joints'])} joints, the file {joints_in(path)}")
    looks = report["rotations"]
    for node in looks[0]:
        if all(np.allclose(looks[0][node], look.get(node, looks[0][node]), atol=1e-6) for look in looks[1:]):
            problems.append(f"{node}'s rotation did not change")
    coverage = report["coverage"]
    left, top, right, bottom = coverage["box"]
    if coverage["share"] < MIN_COVERAGE:
        problems.append(f"the figure covers {coverage['share']:.1%} of the screenshot")
    elif top <= 0 or bottom >= coverage["height"] - 1 or left <= 0 or right >= coverage["width"] - 1:
        problems.append(f"the figure touches the frame's edge {coverage['box']}")
    return problems


def good_names() -> list[str]:
    return [name for name, _, _ in cases()]


@pytest.mark.parametrize("name", good_names())
def test_x_ite_loads_and_plays(xite, outputs, name):
    report = xite[name]
    assert xite_problems(report, outputs[name]) == []
    routes = report["scene"]["routes"]
    animated = "still" not in name
    assert bool(routes) == animated
    if animated:
        assert len(report["rotations"][0]) >= 2
    # the picture at the hold against the one at the start: the figure itself moves (for a
    # skinned humanoid, whose segments have no meshes, that is the skin bending)
    assert (report["changed"] > MIN_MOTION) == animated, report["changed"]


@pytest.mark.parametrize("name", ["welded-bvh", "simple-bvh-skinned"])
def test_x_ite_plays_a_clip_and_the_legs_move(xite, outputs, name):
    """Routed from its interpolators, each hip and knee of the walking figure turns, and its root moves."""
    require_shared("motions", CLIP.name)
    report = xite[name]
    problems = xite_problems(report, outputs[name])
    assert [p for p in problems if not p.startswith("the figure covers")] == []
    assert report["coverage"]["share"] > MOCAP_COVERAGE and report["changed"] > MIN_MOTION
    looks = report["rotations"]
    for joint in LEG_JOINTS:
        angles = [rotation_angle(look[f"hanim_{joint}"], looks[0][f"hanim_{joint}"]) for look in looks[1:]]
        assert max(angles) > LEGS_TURN, (joint, angles)
    start, end = report["jointsAtStart"]["humanoid_root"], report["joints"]["humanoid_root"]
    assert np.linalg.norm(np.subtract(end["translation"], start["translation"])) > ROOT_TRAVEL


@pytest.mark.parametrize("name", ["welded-bvh", "simple-bvh-skinned"])
def test_castle_reads_and_plays_a_clip(outputs, name):
    """tovrmlx3d and view3dscene read the X3D 3.3 file without a warning, and the figure moves."""
    require_shared("motions", CLIP.name)
    problems, images = castle(outputs[name])
    assert problems == []
    assert min(coverage(image) for image in images) >= MOCAP_COVERAGE
    assert not np.array_equal(images[0], images[1])


def test_x_ite_plays_an_hanim_motion(xite, outputs):
    """X3D 4.0's HAnimMotion, with no ROUTE: X_ITE moves the legs and the root by itself."""
    require_shared("motions", CLIP.name)
    report = xite["welded-hanim-motion"]
    assert report["loaded"] and report["scene"]["nodeTypes"].get("HAnimMotion") == 1 and not report["scene"]["routes"]
    assert [m for m in report["console"] if m["type"] in ("error", "pageerror", "warning")
            and not m["text"].startswith(CHROMIUM_GL_NOTE)] == []
    start, end = report["jointsAtStart"], report["joints"]
    for joint in LEG_JOINTS:  # at some look: the walk's steps may bring a leg back to where it started
        angles = [rotation_angle(start[joint]["rotation"], look[joint]["rotation"]) for look in report["jointLooks"]]
        assert max(angles) > LEGS_TURN, (joint, angles)
    assert np.linalg.norm(np.subtract(end["humanoid_root"]["translation"], start["humanoid_root"]["translation"])) > ROOT_TRAVEL
    assert report["changed"] > MIN_MOTION


def test_x_ite_reads_the_hanim_motion_channels_as_written(xite, outputs):
    """The probe's still HAnimMotion: every joint X_ITE shows has the rotation the channels were written from."""
    from converter.kinematics import rotation_of

    report = xite["hanim-motion-probe"]
    assert report["loaded"], report.get("error")
    wanted = json.loads(outputs["hanim-motion-probe"].with_suffix(".json").read_text())
    for joint, row in wanted.items():
        shown = rotation_of(np.array(report["joints"][joint]["rotation"]))
        assert np.abs(shown - rotation_of(np.array(row))).max() < 1e-5, joint


def rotation_angle(a, b) -> float:
    """The angle between two X3D rotations (x, y, z, angle), radians."""
    from converter.kinematics import rotation_of

    turn = rotation_of(np.array(a)).T @ rotation_of(np.array(b))
    return float(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1)))


def test_x_ite_shows_the_modelled_posture(xite):
    """Seated through its initial rotations, the figure stands lower and reaches further forward
    than the same file in its rest pose."""
    seated, rest = xite["seated-hanim-still"]["coverage"], xite["seated-rest-still"]["coverage"]
    height = lambda c: c["box"][3] - c["box"][1]  # noqa: E731
    assert height(seated) < 0.85 * height(rest)
    assert seated["share"] < rest["share"]


@pytest.mark.parametrize("name, posture", [(name, posture) for name, posture, _, _ in posed_shared()])
def test_x_ite_shows_each_posture_of_a_shared_figure(xite, outputs, name, posture):
    """Against the same file with its initial rotations taken out (the rest pose, arms down, framed
    alike), the posed figure looks different: seated it stands lower, with its arms raised it
    reaches higher or wider, and any posture changes a good share of the picture."""
    posed, rest = xite[f"{name}-hanim-still"], xite[f"{name}-rest-still"]
    assert xite_problems(rest, outputs[f"{name}-rest-still"]) == []
    changed = different_pixels(read_png(Path(posed["screenshot"])), read_png(Path(rest["screenshot"])))
    assert changed > MIN_POSTURE_CHANGE, changed
    (left, top, right, bottom), (rest_left, rest_top, rest_right, rest_bottom) = (
        posed["coverage"]["box"], rest["coverage"]["box"])
    taller, wider = (bottom - top) / (rest_bottom - rest_top), (right - left) / (rest_right - rest_left)
    if posture == "seated":
        assert taller < 0.85, taller
    if posture == "arms_raised":
        assert max(taller, wider) > 1.15, (taller, wider)


def read_png(path: Path) -> np.ndarray:
    """A PNG as rows of RGB, 0-255."""
    from matplotlib.image import imread  # a test dependency, as for --preview

    return np.round(imread(str(path))[..., :3] * 255).astype(int)


def different_pixels(a: np.ndarray, b: np.ndarray) -> float:
    """The share of pixels that differ between two pictures of one size (as page.html counts them)."""
    return float((np.abs(a - b).sum(axis=2) > 24).mean())


@pytest.mark.parametrize("name, words", [("broken_route", "hanim_r_nowhere"), ("broken_node", "HAnimSegmnt")])
def test_x_ite_catches_broken_files(xite, outputs, name, words):
    problems = xite_problems(xite[name], outputs[name])
    assert any(words in p for p in problems), problems


def read_bmp(path: Path) -> np.ndarray:
    """A 24-bit uncompressed BMP, as Castle writes its screenshots, as rows of RGB."""
    data = path.read_bytes()
    offset, width, height = struct.unpack_from("<I", data, 10)[0], *struct.unpack_from("<ii", data, 18)
    stride = (3 * width + 3) // 4 * 4
    rows = np.frombuffer(data, np.uint8, stride * abs(height), offset).reshape(abs(height), stride)
    image = rows[:, :3 * width].reshape(abs(height), width, 3)[..., ::-1]
    return image[::-1] if height > 0 else image


def coverage(image: np.ndarray) -> float:
    background = image[0, 0].astype(int)
    return float((np.abs(image.astype(int) - background).sum(axis=2) > 24).mean())


def castle(path: Path, times=(0.0, 1.0), tolerate: tuple[str, ...] = ()) -> tuple[list[str], list[np.ndarray]]:
    """Problems Castle reports (tovrmlx3d, then view3dscene), but for lines holding one of
    ``tolerate``, and a screenshot per time."""
    problems = []
    converted = subprocess.run(["tovrmlx3d", str(path)], capture_output=True, text=True, timeout=120)
    if converted.returncode:
        problems.append(f"tovrmlx3d failed ({converted.returncode})")
    problems += [line for line in converted.stderr.splitlines()
                 if line.strip() and not any(known in line for known in tolerate)]
    images = []
    for t in times:
        shot = SCREENS / f"{path.stem}.castle.t{t:g}.bmp"
        with tempfile.TemporaryDirectory() as config:
            run = subprocess.run(
                ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "view3dscene", str(path), "--geometry", "640x480",
                 "--screenshot", f"{t:g}", str(shot)],
                capture_output=True, text=True, timeout=180, env={**os.environ, "XDG_CONFIG_HOME": config})
            log = Path(config) / "view3dscene" / "view3dscene.log"
            text = (log.read_text(errors="replace") if log.exists() else "") + run.stdout + run.stderr
        problems += sorted({line for line in text.splitlines()
                            if "Warning" in line and not line.startswith(CASTLE_STARTUP_NOTICE)
                            and not any(known in line for known in tolerate)})
        if run.returncode or not shot.exists():
            problems.append(f"view3dscene made no screenshot ({run.returncode})")
            continue
        images.append(read_bmp(shot))
    return problems, images


@pytest.mark.parametrize("name", good_names())
def test_castle_reads_renders_and_plays(outputs, name):
    problems, images = castle(outputs[name], tolerate=CASTLE_HANIM_2_GAP if "4.0" in name else ())
    assert problems == []
    assert min(coverage(image) for image in images) >= MIN_COVERAGE
    moved = not np.array_equal(images[0], images[1])
    assert moved == ("still" not in name), "the salute moves between t=0 and t=1 s"


@pytest.mark.parametrize("name, words", [("broken_route", "hanim_r_nowhere"), ("broken_node", "HAnimSegmnt")])
def test_castle_catches_broken_files(outputs, name, words):
    problems, _ = castle(outputs[name], times=(0.0,))
    assert any(words in p for p in problems), problems


def test_shared_figures_are_among_the_files():
    require_shared("models")
    assert sum(1 for name, _, _ in cases() if name in shared_models()) >= 3


def test_castle_notice_is_not_about_the_file(tmp_path):
    """The one log line the Castle check passes over comes for the plainest scene too."""
    box = tmp_path / "box.x3d"
    box.write_text("<X3D profile='Immersive' version='3.3'><Scene><Shape><Box/></Shape></Scene></X3D>")
    with tempfile.TemporaryDirectory() as config:
        subprocess.run(["xvfb-run", "-a", "view3dscene", str(box), "--screenshot", "0", str(tmp_path / "b.bmp")],
                       capture_output=True, timeout=120, env={**os.environ, "XDG_CONFIG_HOME": config})
        log = (Path(config) / "view3dscene" / "view3dscene.log").read_text(errors="replace")
    warnings = [line for line in log.splitlines() if "Warning" in line]
    assert len(warnings) == 1 and warnings[0].startswith(CASTLE_STARTUP_NOTICE)


def test_castle_gap_is_the_hanim_2_fields_alone(tmp_path, outputs):
    """The only thing Castle warns about in an X3D 4.0 output is the two HAnim 2.0 fields it
    predates: with them taken out, the same file reads without a warning."""
    tree = etree.parse(str(outputs["welded-4.0"]))
    humanoid = tree.getroot().find(".//HAnimHumanoid")
    whole = tmp_path / "whole.x3d"
    tree.write(str(whole), xml_declaration=True, encoding="UTF-8")
    for field in ("loa", "skeletalConfiguration"):
        del humanoid.attrib[field]
    without = tmp_path / "without.x3d"
    tree.write(str(without), xml_declaration=True, encoding="UTF-8")
    warnings = lambda path: [line for line in subprocess.run(  # noqa: E731
        ["tovrmlx3d", str(path)], capture_output=True, text=True, timeout=120).stderr.splitlines() if line.strip()]
    assert len(warnings(whole)) == 2 and all(any(k in w for k in CASTLE_HANIM_2_GAP) for w in warnings(whole))
    assert warnings(without) == []
