"""--report: each joint's part, centre, r, |S|, shape, confidence, method and why, as JSON or CSV."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from lxml import etree

from cli_run import invoke
from conftest import SAMPLES, require_shared


@pytest.fixture(scope="module")
def young():
    from converter.pipeline import Options, convert

    source = require_shared("models", "KoreanCharacter04Young", "KoreanCharacter04Young.obj")
    return source, convert(source, None, Options())


def test_json_report_is_the_skeleton(tmp_path, young):
    source, result = young
    out, report = tmp_path / "young.x3d", tmp_path / "joints.json"
    done = invoke(source, out, "--report", report)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    document = json.loads(report.read_text())
    assert set(document) == {"source", "output", "frame", "height", "joints"}
    assert document["source"] == source.name and document["output"] == out.name, "by file name, as the X3D's meta"
    assert document["height"] == pytest.approx(result.figure.height, abs=1e-12)
    joints = list(result.skeleton.joints.values())
    assert [row["joint"] for row in document["joints"]] == [j.name for j in joints]
    for row, joint in zip(document["joints"], joints):
        assert set(row) == {"joint", "part", "x", "y", "z", "r", "S", "shape", "confidence", "method", "why"}
        assert row["part"] == joint.part
        assert [row["x"], row["y"], row["z"]] == pytest.approx(joint.centre.tolist(), abs=5e-7)  # micrometres
        assert row["r"] == pytest.approx(joint.radius, abs=5e-7)
        assert (row["S"], row["shape"]) == (joint.boundary_size, joint.shape)
        assert row["confidence"] == pytest.approx(joint.confidence, abs=5e-7)
        assert row["method"] == joint.method and row["why"] == joint.why and row["why"]
    assert any(row["confidence"] < 0.5 for row in document["joints"]), "this figure has doubtful joints"
    # unwelded shoulders and hips lie in the upper arms' and thighs' ends (Young's thighs, reaching
    # into the buttock, cut back to a human's length), knees between the bones' tips, elbows on
    # their seams, wrists where the hand touches the forearm on one side only in the forearms'
    # cross-sections, the toes at the tops of their seams
    methods = {row["part"]: row["method"] for row in document["joints"]}
    why = {row["part"]: row["why"] for row in document["joints"]}
    assert methods["lShldr"] == methods["rShldr"] == "socket", methods
    assert methods["lThigh"] == "axis cut to 1.25 x lShin" and methods["rThigh"] == "axis cut to 1.25 x rShin", methods
    assert methods["lShin"] == "ends" and methods["lForeArm"] == "boundary", methods
    assert methods["lHand"] == "section" and why["lHand"].startswith("seam: the boundary set covers an arc"), why
    assert methods["lToe"] == "dorsal" and why["lToe"] == "the top of the seam", why


def test_centres_are_in_the_outputs_frame(tmp_path, young):
    """The report's centres are the HAnimJoint centers the X3D file holds (metres, facing +Z)."""
    source, _ = young
    out, report = tmp_path / "young.x3d", tmp_path / "joints.csv"
    assert invoke(source, out, "--report", report).returncode == 0
    centres = {j.get("name"): np.array(j.get("center").split(), dtype=float)
               for j in etree.parse(str(out)).getroot().iter("HAnimJoint") if j.get("USE") is None}
    with open(report, newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["joint", "part", "x", "y", "z", "r", "S", "shape", "confidence", "method", "why"]
    assert len(rows) == 17
    for row in rows:
        centre = np.array([float(row["x"]), float(row["y"]), float(row["z"])])
        assert np.allclose(centre, centres[row["joint"]], atol=1e-4), row["joint"]


def test_csv_numbers_are_the_documents_to_the_micrometre(young, tmp_path):
    from converter.report import write_report

    _, result = young
    write_report(tmp_path / "r.csv", result)
    with open(tmp_path / "r.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    joints = list(result.skeleton.joints.values())
    assert [float(r["x"]) for r in rows] == [round(float(j.centre[0]), 6) for j in joints]
    assert [float(r["r"]) for r in rows] == [round(float(j.radius), 6) for j in joints]
    assert [int(r["S"]) for r in rows] == [j.boundary_size for j in joints]
    assert all(len(r["x"].split(".")[1]) == 6 and "e" not in r["x"] for r in rows), "fixed decimals"


def test_a_bad_report_name_is_a_usage_error(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "a.x3d", "--report", tmp_path / "r.txt")
    assert done.returncode == 2 and "must end in .json or .csv" in done.stderr
    assert not (tmp_path / "a.x3d").exists()


def test_an_unwritable_report_fails_before_any_work(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "a.x3d", "--report", tmp_path / "no" / "r.json")
    assert done.returncode == 1 and "output folder does not exist" in done.stderr
    assert len(done.stderr.splitlines()) == 1 and not (tmp_path / "a.x3d").exists()
