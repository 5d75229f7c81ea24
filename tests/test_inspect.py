"""poser2hanim inspect: parts, joints, unknown groups, units, height, LOA, welds, warnings."""

from __future__ import annotations

import json

import pytest

from cli_run import error_lines, invoke
from conftest import SAMPLES, require_shared

KEYS = {"source", "up", "units", "height", "hanim_version", "loa", "joints", "parts", "groups", "unknown_groups",
        "map_sketch", "seams", "welded", "warnings"}
PART_KEYS = {"part", "joint", "parent", "groups", "line", "faces", "vertices", "seam"}
SEAM_KEYS = {"parent", "shared_vertices", "coincident_vertices", "welded"}


def inspect_json(*args, **kwargs) -> dict:
    done = invoke("inspect", *args, "--json", **kwargs)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    return json.loads(done.stdout)


def converted(source, **options):
    from converter.pipeline import Options, convert

    return convert(source, None, Options(**options))


def test_makehuman_is_welded_and_in_decimetres():
    source = require_shared("models", "makehuman", "makehuman.obj")
    facts = inspect_json(source)
    assert set(facts) == KEYS
    result = converted(source)
    assert facts["units"] == {"name": "dm", "detected": True, "metres_per_unit": 0.1,
                              "height_in_units": pytest.approx(16.6589, abs=1e-4), "note": ""}
    assert facts["up"] == {"axis": "+Y", "how": "detected"}
    assert abs(facts["height"] - result.figure.height) < 1e-3
    assert len(facts["parts"]) == 52 == len(result.figure.parts)
    assert facts["joints"] == len(result.humanoid.joints) == 53
    assert facts["loa"] == result.humanoid.loa
    assert facts["welded"] is True and facts["seams"] == {"count": 51, "welded": 51, "coincident": 0, "apart": 0}
    assert facts["unknown_groups"] == [] and facts["warnings"] == []
    parts = {p["part"]: p for p in facts["parts"]}
    assert all(set(p) == PART_KEYS for p in parts.values())
    assert parts["hip"]["seam"] is None and parts["hip"]["parent"] is None
    assert parts["lForeArm"]["joint"] == "l_elbow" and parts["lForeArm"]["parent"] == "lShldr"
    assert set(parts["lForeArm"]["seam"]) == SEAM_KEYS and parts["lForeArm"]["seam"]["shared_vertices"] > 10


def test_a_korean_figure_is_not_welded():
    source = require_shared("models", "KoreanCharacter04Young", "KoreanCharacter04Young.obj")
    facts = inspect_json(source)
    result = converted(source)
    assert facts["units"]["name"] == "m" and facts["units"]["detected"] is True
    assert abs(facts["height"] - result.figure.height) < 1e-3
    assert len(facts["parts"]) == 17 and facts["joints"] == 18 and facts["loa"] == result.humanoid.loa
    assert facts["welded"] is False and facts["seams"] == {"count": 16, "welded": 0, "coincident": 0, "apart": 16}
    parts = {p["part"]: p for p in facts["parts"]}
    assert parts["lShldr"]["parent"] == "chest", "no collar: the shoulder hangs on the chest"


def test_coincident_duplicates_are_closed_but_not_welded():
    facts = inspect_json(SAMPLES / "unwelded.obj")
    assert facts["welded"] is False and facts["seams"]["welded"] == 0
    assert facts["seams"]["coincident"] == facts["seams"]["count"] - 2, "all but the eyes meet their parent"
    welded = inspect_json(SAMPLES / "welded.obj")
    assert welded["seams"]["welded"] == welded["seams"]["count"] - 2


def test_unknown_groups_and_warnings(tmp_path):
    text = (SAMPLES / "simple.obj").read_text().replace("g lToe\n", "g lToeRing\n")
    source = tmp_path / "ring.obj"
    source.write_text(text)
    line = text.splitlines().index("g lToeRing") + 1
    facts = inspect_json(source)
    assert len(facts["unknown_groups"]) == 1
    group = facts["unknown_groups"][0]
    assert group["group"] == "lToeRing" and group["line"] == line and group["joined"] == "lFoot"
    assert group["faces"] > 0
    parts = {p["part"]: p for p in facts["parts"]}
    assert "lToe" not in parts and parts["lFoot"]["groups"] == ["lFoot", "lToeRing"]
    assert any("unknown group 'lToeRing'" in w for w in facts["warnings"])
    text_output = invoke("inspect", source).stdout
    assert f"'lToeRing' (line {line}, {group['faces']} faces) joins lFoot" in text_output


def test_human_readable_output():
    done = invoke("inspect", require_shared("models", "makehuman", "makehuman.obj"))
    assert done.returncode == 0 and done.stderr == ""
    lines = done.stdout.splitlines()
    assert lines[0].endswith(": 52 parts, 53 joints, H-Anim 1.0, LOA 1")
    assert "units: dm (detected), height 16.6589 dm = 1.666 m" in lines
    assert "seams: 51 of 51 welded, 0 closed by coincident vertices, 0 apart (welded)" in lines
    assert any(line.split() == ["lForeArm", "->", "l_elbow", "welded", "to", "lShldr", "(28", "shared", "vertices)"]
               for line in lines)


def test_height_in_metres_is_said_once():
    done = invoke("inspect", require_shared("models", "KoreanCharacter01Jin", "KoreanCharacter01Jin.obj"))
    assert "units: m (detected), height 1.592 m" in done.stdout.splitlines()


def test_options_change_the_facts():
    facts = inspect_json(SAMPLES / "simple.obj", "--units", "cm", "--x3d-version", "4.0")
    assert facts["units"]["name"] == "cm" and facts["units"]["detected"] is False
    assert facts["hanim_version"] == "2.0" and facts["height"] == pytest.approx(0.0175)


def test_standard_input():
    facts = inspect_json("-", input=(SAMPLES / "simple.obj").read_text())
    assert facts["source"] == "<stdin>" and len(facts["parts"]) == 20


def test_bad_input_is_one_line_and_exit_1(tmp_path):
    source = tmp_path / "bad.obj"
    source.write_text("v 0 0 0\nv 1 0 0\ng hip\nf 1 2 3\n")
    done = invoke("inspect", source, "--json")
    assert done.returncode == 1 and done.stdout == "" and "Traceback" not in done.stderr
    assert error_lines(done.stderr) == done.stderr.splitlines()
    assert done.stderr.startswith(f"poser2hanim: error: {source}:4: ")
