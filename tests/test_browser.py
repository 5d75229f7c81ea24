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
import tempfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import REPO, SAMPLES, SHARED, require_shared, sample_names, shared_models
from converter.pipeline import Options, convert

HERE = Path(__file__).parent / "browser"
BUILD = REPO / "build"
SCREENS = BUILD / "screens"
# Chromium's own GPU notes about the screenshot's pixel read-back, not messages from X_ITE
CHROMIUM_GL_NOTE = "[.WebGL-"
# Castle writes this notice to every log before it opens any file (see test_castle_notice_is_not_about_the_file)
CASTLE_STARTUP_NOTICE = "Warning: Using ApplicationConfig("
MIN_COVERAGE = 0.02


def tools_missing() -> list[str]:
    missing = [tool for tool in ("node", "tovrmlx3d", "view3dscene", "xvfb-run") if not shutil.which(tool)]
    if not Path(os.environ.get("CHROMIUM", "/usr/bin/chromium")).exists():
        missing.append("chromium")
    if not (HERE / "node_modules" / "x_ite").is_dir() or not (HERE / "node_modules" / "playwright-core").is_dir():
        missing.append("tests/browser/node_modules (npm ci --ignore-scripts)")
    return missing


@pytest.fixture(scope="session", autouse=True)
def browsers_present():
    missing = tools_missing()
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests need {', '.join(missing)}, and CI=true")
        pytest.skip(f"browser tests need {', '.join(missing)}")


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
    return found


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
    for name, source, options in cases():
        files[name] = folder / f"{name}.x3d"
        convert(source, files[name], options)
    files.update(broken_files(files["welded"]))
    return files


@pytest.fixture(scope="session")
def xite(outputs) -> dict[str, dict]:
    """X_ITE's report on every output, from one browser session."""
    run = subprocess.run(["node", str(HERE / "xite.mjs"), "--out", str(SCREENS), *map(str, outputs.values())],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    reports = [json.loads(line) for line in run.stdout.splitlines()]
    return {report["name"]: report for report in reports}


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


def castle(path: Path, times=(0.0, 1.0)) -> tuple[list[str], list[np.ndarray]]:
    """Problems Castle reports (tovrmlx3d, then view3dscene), and a screenshot per time."""
    problems = []
    converted = subprocess.run(["tovrmlx3d", str(path)], capture_output=True, text=True, timeout=120)
    if converted.returncode:
        problems.append(f"tovrmlx3d failed ({converted.returncode})")
    problems += [line for line in converted.stderr.splitlines() if line.strip()]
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
                            if "Warning" in line and not line.startswith(CASTLE_STARTUP_NOTICE)})
        if run.returncode or not shot.exists():
            problems.append(f"view3dscene made no screenshot ({run.returncode})")
            continue
        images.append(read_bmp(shot))
    return problems, images


@pytest.mark.parametrize("name", good_names())
def test_castle_reads_renders_and_plays(outputs, name):
    problems, images = castle(outputs[name])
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
