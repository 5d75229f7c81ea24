"""Issue 30, findings 1-4: what a new user got wrong with exit 0, and must not any more.

1. a figure that is not Y-up is stood up (its feet-to-head axis), or the run fails naming --up;
2. a figure whose faces mostly belong to no known part fails, saying how many;
3. an explicit unit that makes no person warns; auto says which units were close, and prefers a
   child in metres to a giant in Poser units;
4. OUT, --report and IN naming one file is a usage error.
"""

from __future__ import annotations

import json
import os
import re
import shutil

import numpy as np
import pytest

from cli_run import error_lines, invoke
from conftest import SAMPLES, require_shared, shared_models

# OBJ axes -> the same figure in other axes: each matrix M takes a Y-up point p to M p
TO_Z_UP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # (x, y, z) -> (x, -z, y): Y-up becomes Z-up
TO_X_UP = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], float)  # lying along +X, head first
UPSIDE_DOWN = np.diag([1.0, -1.0, -1.0])  # standing on its head
SAME_SKELETON = 0.05  # % of the height: joints found in a turned figure, stood up again, lie where they did


def turned_obj(source, matrix: np.ndarray, target) -> None:
    """The OBJ with its v and vn lines turned by matrix, every other line as it was."""
    lines = []
    for line in open(source, encoding="utf-8").read().splitlines():
        kind = line.split(" ", 1)[0]
        if kind in ("v", "vn"):
            values = np.array(line.split()[1:4], float)
            line = kind + " " + " ".join(f"{v:.9g}" for v in matrix @ values)
        lines.append(line)
    open(target, "w", encoding="utf-8").write("\n".join(lines) + "\n")


def skeleton(source, **options):
    from converter.options import Options
    from converter.pipeline import build

    result = build(source, Options(animation="none", **options))
    return result, {name: joint.centre for name, joint in result.skeleton.joints.items()}


def gap(a: dict, b: dict, height: float) -> float:
    """The largest distance between the two skeletons' joints, in % of the height."""
    assert a.keys() == b.keys()
    return max(float(np.linalg.norm(a[k] - b[k])) for k in a) / height * 100


# 1. the up axis


@pytest.mark.parametrize("name", ["simple", "welded", "posed"])
@pytest.mark.parametrize("turn", ["z-up", "x-up", "upside-down"])
def test_a_turned_sample_is_stood_up(tmp_path, name, turn):
    matrix = {"z-up": TO_Z_UP, "x-up": TO_X_UP, "upside-down": UPSIDE_DOWN}[turn]
    source = tmp_path / f"{name}.obj"
    turned_obj(SAMPLES / f"{name}.obj", matrix, source)
    upright, expected = skeleton(SAMPLES / f"{name}.obj")
    result, found = skeleton(source)
    assert result.figure.units.name == upright.figure.units.name
    assert result.figure.height == pytest.approx(upright.figure.height, rel=1e-6)
    assert gap(found, expected, upright.figure.height) < SAME_SKELETON
    assert not [w for w in result.warnings if "unit" in w or "face" in w], result.warnings


@pytest.mark.parametrize("name", shared_models())
def test_a_shared_figure_in_z_up_is_stood_up(tmp_path, name):
    folder = require_shared("models", name)
    source = tmp_path / f"{name}.obj"
    turned_obj(folder / f"{name}.obj", TO_Z_UP, source)
    upright, expected = skeleton(folder / f"{name}.obj")
    result, found = skeleton(source)
    assert result.figure.units.up == "z" and result.figure.units.up_detected
    assert gap(found, expected, upright.figure.height) < SAME_SKELETON


def test_verbose_says_the_figure_was_stood_up(tmp_path):
    source = tmp_path / "zup.obj"
    turned_obj(SAMPLES / "welded.obj", TO_Z_UP, source)
    done = invoke(source, tmp_path / "out.x3d", "-v", "--animation", "none")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert "poser2hanim: up: +Z (detected: the figure stands along +Z from its feet to its head)" in lines
    assert "poser2hanim: units: pnu (detected), height 0.667613 pnu = 1.750 m" in lines
    assert not [line for line in lines if "warning" in line], lines
    upright = invoke(SAMPLES / "welded.obj", tmp_path / "y.x3d", "-v", "--animation", "none")
    assert "poser2hanim: up: +Y (detected: the figure stands along +Y from its feet to its head)" in upright.stderr


def test_an_explicit_up_wins_and_is_warned_about(tmp_path):
    source = tmp_path / "zup.obj"
    turned_obj(SAMPLES / "simple.obj", TO_Z_UP, source)
    result, _ = skeleton(source, up="y", units="m")
    assert result.figure.units.up == "y" and not result.figure.units.up_detected
    assert result.figure.height < 0.5, "taken as Y-up, the figure lies on its back: its height is its depth"
    assert any("stands along +Z" in w and "--up" in w for w in result.warnings), result.warnings
    upright, _ = skeleton(SAMPLES / "simple.obj", up="y")
    assert not [w for w in upright.warnings if "--up" in w]


def test_a_figure_between_axes_fails_naming_up(tmp_path):
    half = np.radians(45)
    tilted = np.array([[1, 0, 0], [0, np.cos(half), -np.sin(half)], [0, np.sin(half), np.cos(half)]])
    source = tmp_path / "tilted.obj"
    turned_obj(SAMPLES / "simple.obj", tilted, source)
    done = invoke(source, tmp_path / "out.x3d")
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1, done.stderr
    assert error_lines(done.stderr) and "--up z" in done.stderr and "--up y" in done.stderr
    assert not (tmp_path / "out.x3d").exists()
    assert invoke(source, tmp_path / "out.x3d", "--up", "y").returncode == 0, "an explicit --up is taken as it is"


def test_pose_writes_a_z_up_figure_back_in_its_own_axes(tmp_path):
    source = tmp_path / "zup.obj"
    turned_obj(SAMPLES / "simple.obj", TO_Z_UP, source)
    angles = tmp_path / "a.json"
    angles.write_text(json.dumps({"lThigh": [0, -40, 0]}))
    out = tmp_path / "posed.obj"
    assert invoke("pose", source, out, "--angles", angles).returncode == 0
    before = np.array([line.split()[1:] for line in source.read_text().splitlines() if line.startswith("v ")], float)
    after = np.array([line.split()[1:] for line in out.read_text().splitlines() if line.startswith("v ")], float)
    moved = np.linalg.norm(after - before, axis=1) > 1e-6
    assert 0 < moved.mean() < 0.5, "only the left leg moves"
    assert np.ptp(after[:, 2]) == pytest.approx(np.ptp(before[:, 2]), rel=0.02), "still standing along Z"


# 2. most faces unmapped


def renamed_groups(target, keep: set[str], prefix: str = "X") -> int:
    """simple.obj with every group but keep renamed; the number of faces left in no known part."""
    out, unknown, current = [], 0, None
    for line in (SAMPLES / "simple.obj").read_text().splitlines():
        if line.startswith("g "):
            current = line.split()[1]
            line = line if current in keep else f"g {prefix}{current}"
        elif line.startswith("f ") and current not in keep:
            unknown += 1
        out.append(line)
    target.write_text("\n".join(out) + "\n")
    return unknown


def test_a_figure_of_one_known_part_fails_saying_how_many_faces_are_unmapped(tmp_path):
    source = tmp_path / "hip-only.obj"
    unknown = renamed_groups(source, {"hip"})
    total = sum(line.startswith("f ") for line in source.read_text().splitlines())
    out = tmp_path / "out.x3d"
    done = invoke(source, out)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1, done.stderr
    assert f"{unknown} of {total} faces" in done.stderr and "--map" in done.stderr
    assert not out.exists()


def test_a_few_unknown_groups_still_join_their_neighbours(tmp_path):
    source = tmp_path / "some.obj"
    renamed_groups(source, {"hip", "waist", "abdomen", "chest", "neck", "head", "lShldr", "lForeArm", "rShldr",
                            "rForeArm", "lThigh", "lShin", "rThigh", "rShin"})
    done = invoke(source, tmp_path / "out.x3d", "--animation", "none")
    assert done.returncode == 0 and "unknown group" in done.stderr


# 3. units


def scaled_obj(target, factor: float) -> None:
    turned_obj(SAMPLES / "simple.obj", np.eye(3) * factor, target)


def test_an_explicit_unit_that_makes_no_person_is_warned_about(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--units", "cm", "--animation", "none")
    assert done.returncode == 0
    warning = [line for line in done.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and "0.0175 m" in warning[0] and "0.5-2.5 m" in warning[0], done.stderr
    assert "--units m" in warning[0] or "auto" in warning[0]
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--units", "m", "--animation", "none")
    assert done.returncode == 0 and done.stderr == ""


def test_a_child_in_metres_is_taken_in_metres(tmp_path):
    source = tmp_path / "child.obj"
    scaled_obj(source, 0.95 / 1.75)
    done = invoke("inspect", source, "--json")
    facts = json.loads(done.stdout)
    assert facts["units"]["name"] == "m" and facts["height"] == pytest.approx(0.95, rel=1e-6)
    assert not [w for w in facts["warnings"] if "unit" in w]
    done = invoke(source, tmp_path / "out.x3d", "-v", "--animation", "none")
    units = [line for line in done.stderr.splitlines() if line.startswith("poser2hanim: units:")]
    assert len(units) == 1 and "child" in units[0] and "pnu" in units[0] and "2.49 m" in units[0], units


def test_an_adult_in_poser_units_stays_in_poser_units():
    from converter.units import detect_unit

    assert detect_unit(0.6676)[0] == "pnu", "Poser's own figures are about 0.67 units tall"
    assert detect_unit(1.75)[0] == "m" and detect_unit(17.5)[0] == "dm" and detect_unit(175)[0] == "cm"
    assert detect_unit(0.95)[0] == "m" and detect_unit(95)[0] == "cm", "children, not giants in pnu or inches"


# 4. one file named twice


def test_output_and_report_naming_one_file_is_a_usage_error(tmp_path):
    out = tmp_path / "figure.json"
    done = invoke(SAMPLES / "simple.obj", out, "--report", tmp_path / "." / "figure.json")
    assert done.returncode == 2 and "--report" in done.stderr and "same file" in done.stderr
    assert not out.exists()


def test_input_equal_to_output_is_a_usage_error(tmp_path):
    source = tmp_path / "figure.x3d"  # an OBJ by its contents: the reader is chosen by the name or falls back to OBJ
    shutil.copy(SAMPLES / "simple.obj", source)
    before = source.read_bytes()
    link = tmp_path / "link.x3d"
    os.symlink(source, link)
    for target in (source, link, os.path.relpath(source)):
        done = invoke(source, target)
        assert done.returncode == 2 and "same file" in done.stderr, done.stderr
        assert source.read_bytes() == before
    done = invoke("pose", source, source, "--angles", tmp_path / "a.json")
    assert done.returncode == 2 and source.read_bytes() == before


def test_distinct_outputs_are_fine(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "figure.json", "--report", tmp_path / "joints.json",
                  "--animation", "none")
    assert done.returncode == 0 and json.loads((tmp_path / "joints.json").read_text())["joints"]
    assert re.search(r'"X3D"', (tmp_path / "figure.json").read_text())
