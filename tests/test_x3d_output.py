"""Stages 5-7: the written X3D against the official XSD and the H-Anim rules."""

from __future__ import annotations

import numpy as np
import pytest
from lxml import etree

from conftest import SAMPLES, require_shared, sample_names, shared_models
from converter import tables
from converter.pipeline import Options, convert
from converter.validate import check_hanim, parse_document


def figure_path(kind: str, name: str):
    if kind == "shared":
        return require_shared("models", name, f"{name}.obj")
    return SAMPLES / f"{name}.obj"


CASES = [("shared", n) for n in shared_models()] + [("sample", n) for n in sample_names()]


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    out = tmp_path_factory.mktemp("x3d")
    done = {}

    def get(kind, name):
        if (kind, name) not in done:
            target = out / f"{name}.x3d"
            result = convert(figure_path(kind, name), target)
            done[kind, name] = (target, result)
        return done[kind, name]

    return get


@pytest.mark.parametrize("kind, name", CASES)
def test_output_is_valid_x3d_and_hanim(converted, xsd33, kind, name):
    target, result = converted(kind, name)
    tree = parse_document(target)
    assert xsd33.validate(tree), xsd33.error_log
    assert check_hanim(tree) == []
    joints = tree.getroot().findall(".//HAnimJoint[@name]")
    assert len(joints) == len(result.figure.parts) + 1  # each part's joint and the root


@pytest.mark.parametrize("kind, name", CASES)
def test_structure_follows_the_standard(converted, kind, name):
    target, result = converted(kind, name)
    root = parse_document(target).getroot()
    head = root.find("head")
    assert root.get("profile") == "Immersive" and root.get("version") == "3.3"
    assert head.find("component").attrib == {"name": "H-Anim", "level": "1"}
    humanoid = root.find(".//HAnimHumanoid")
    assert humanoid.get("version") == "1.0"
    assert any(i.startswith('"sourceUnits=') for i in [humanoid.get("info").split(" ")[2]])
    standard = tables.standard("1.0")
    skeleton = [j for j in humanoid if j.tag == "HAnimJoint" and j.get("containerField") == "skeleton"]
    assert len(skeleton) == 1 and skeleton[0].get("name") == "humanoid_root"
    for joint in humanoid.iter("HAnimJoint"):
        if joint.get("USE"):
            continue
        assert joint.get("DEF") == "hanim_" + joint.get("name")
        for segment in joint.findall("HAnimSegment"):
            assert segment.get("name") == standard.joints[joint.get("name")].segment
            assert segment.get("DEF") == "hanim_" + segment.get("name")
    uses = {c: [e.get("USE") for e in humanoid if e.get("containerField") == c] for c in ("joints", "segments", "sites")}
    assert len(uses["joints"]) == len(result.humanoid.joints)
    assert len(uses["segments"]) == len(result.figure.parts)
    assert len(uses["sites"]) == len(result.skeleton.sites) > 0


@pytest.mark.parametrize("kind, name", CASES)
def test_geometry_is_the_whole_mesh_in_metres(converted, kind, name):
    target, result = converted(kind, name)
    root = parse_document(target).getroot()
    points = [np.fromstring(c.get("point"), sep=" ").reshape(-1, 3) for c in root.iter("Coordinate")]
    faces = sum(f.get("coordIndex").split().count("-1") for f in root.iter("IndexedFaceSet"))
    assert faces == result.figure.mesh.face_count
    everything = np.concatenate(points)
    height = np.ptp(everything[:, 1])
    assert 1.2 <= height <= 2.2
    assert height == pytest.approx(result.figure.height, abs=2e-6)


@pytest.mark.parametrize("kind, name", CASES)
def test_front_viewpoint_frames_the_figure(converted, kind, name):
    target, result = converted(kind, name)
    viewpoint = parse_document(target).getroot().find(".//Viewpoint")
    position = np.array(viewpoint.get("position").split(), float)
    fov = float(viewpoint.get("fieldOfView"))
    low, high = result.humanoid.bounds
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
    offset = corners - position
    assert (offset[:, 2] < 0).all(), "the camera is in front of the figure"
    # every corner of the bounding box is within the field of view, and the figure fills over half of it
    slopes = np.abs(offset[:, :2] / -offset[:, 2:3])
    assert slopes.max() <= np.tan(fov / 2)
    assert slopes[:, 1].max() >= 0.5 * np.tan(fov / 2)


def test_normals_and_texture_coordinates_are_carried(tmp_path):
    source = SAMPLES / "welded.obj"
    text = source.read_bytes()
    if b"\nvn " not in text or b"\nvt " not in text:
        pytest.skip("the welded sample has no vt/vn")
    convert(source, tmp_path / "w.x3d")
    root = parse_document(tmp_path / "w.x3d").getroot()
    faces = list(root.iter("IndexedFaceSet"))
    assert all(f.find("Normal") is not None and f.get("normalIndex") for f in faces)
    assert all(f.find("TextureCoordinate") is not None and f.get("texCoordIndex") for f in faces)
    for f in faces:
        assert len(f.get("normalIndex").split()) == len(f.get("coordIndex").split())


def test_output_bytes_are_deterministic(tmp_path):
    source = require_shared("models", "KoreanCharacter06Ga", "KoreanCharacter06Ga.obj")
    convert(source, tmp_path / "a.x3d")
    convert(source, tmp_path / "b.x3d")
    assert (tmp_path / "a.x3d").read_bytes() == (tmp_path / "b.x3d").read_bytes()


def test_schema_validation_runs_inside_convert(tmp_path, schema_dir):
    result = convert(figure_path("shared", "KoreanCharacter09Ru"), tmp_path / "r.x3d", Options(schema=schema_dir))
    assert result.schema is not None and result.schema.name == "x3d-3.3.xsd"
    assert result.report.ok


def test_written_document_is_the_tree_that_was_checked(tmp_path):
    result = convert(figure_path("shared", "KoreanCharacter09Ru"), tmp_path / "r.x3d")
    written = etree.parse(str(tmp_path / "r.x3d"), etree.XMLParser(remove_blank_text=True))
    assert etree.tostring(written.getroot()) == etree.tostring(result.tree.getroot())
