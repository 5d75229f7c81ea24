"""Reading BVH clips, and naming their joints: the shared CMU clips and synthetic clips of every
known skeleton, channel order, unit and up axis, against a plain reader of the tests' own."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cli_run import invoke
from conftest import SAMPLES, require_shared
from converter import tables
from converter.animate.skeletons import detect, name_clip
from converter.errors import ConversionError
from converter.formats import bvh, motion_reader_for
from support.bvh_clips import ClipSpec, bvh_text
from support.mocap_check import read_bvh

SHARED_CLIPS = {"131_01": 994, "131_02": 1247}  # frames, as ../shared/motions/README.md gives them


def clip_file(tmp_path, spec: ClipSpec = ClipSpec(), name: str = "clip.bvh"):
    path = tmp_path / name
    path.write_text(bvh_text(spec), newline="")
    return path


@pytest.mark.parametrize("name", sorted(SHARED_CLIPS))
def test_reads_the_shared_clips_as_a_plain_reader_does(name):
    path = require_shared("motions", f"{name}.bvh")
    clip, plain = bvh.read(path), read_bvh(path)
    assert clip.frames.shape == (SHARED_CLIPS[name], 96) == plain.frames.shape
    assert np.array_equal(clip.frames, plain.frames)
    assert clip.names == plain.names and list(clip.parents) == plain.parents
    assert np.allclose(clip.offsets, plain.offsets)
    assert clip.frame_time == pytest.approx(1 / 120, rel=1e-4)
    assert clip.channels[0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
    assert clip.channels[clip.names.index("LeftElbow")] == ("Zrotation", "Xrotation", "Yrotation")
    assert len(clip.site_parents) == len(plain.sites) == 7
    assert clip.duration == pytest.approx((SHARED_CLIPS[name] - 1) / 120, rel=1e-4)


@pytest.mark.parametrize("spec", [ClipSpec(), ClipSpec(crlf=True, fps=30), ClipSpec(skeleton="mixamo", up="z", unit=100)],
                         ids=["lf-120fps", "crlf-30fps", "mixamo-z-cm"])
def test_reads_any_channel_order_and_line_end(tmp_path, spec):
    path = clip_file(tmp_path, spec)
    clip, plain = bvh.read(path), read_bvh(path)
    orders = {"".join(c[0] for c in channels if c.endswith("rotation")) for channels in clip.channels}
    assert orders == set(spec.orders)
    assert np.allclose(clip.frames, plain.frames) and clip.frame_time == pytest.approx(1 / spec.fps, rel=1e-4)
    assert motion_reader_for(path) is bvh.read and motion_reader_for("x.BVH") is bvh.read


def test_names_may_hold_spaces_and_braces_may_share_lines():
    text = ("HIERARCHY\nROOT Bip01 Pelvis {\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
            " JOINT Bip01 L Thigh\n {\n  OFFSET 1 -1 0\n  CHANNELS 1 Xrotation\n  End Site\n  {\n   OFFSET 0 -4 0\n  }\n }\n}\n"
            "MOTION\nFrames: 2\nFrame Time: 0.5\n0 1 2 3\n4 5 6 7\n")
    clip = bvh.parse(text.encode(), "x.bvh")
    assert clip.names == ["Bip01 Pelvis", "Bip01 L Thigh"] and clip.frames.tolist() == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert clip.site_offsets.tolist() == [[0, -4, 0]]


@pytest.mark.parametrize("text, line, words", [
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0\n}\nMOTION\n", 4, "OFFSET needs 3 numbers"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation\n}\n", 5, "says 2 channels and names 1"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\n}\n", 6, "closes nothing"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nMOTION\nFrames: 1\nFrame Time: 1\n\n", 5, "braces are closed"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nFOO\n}\n", 5, "no BVH hierarchy statement"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\nMOTION\nFrame Time: 1\n", 7, "'Frames: N'"),
    (b"HIERARCHY\nROOT A\n{\nOFFSET 0 0 nan\n}\nMOTION\n", 4, "finite"),
    (b"", 1, "no HIERARCHY"),
])
def test_broken_hierarchies_name_the_line(text, line, words):
    with pytest.raises(ConversionError) as caught:
        bvh.parse(text, "x.bvh")
    assert caught.value.line == line and words in caught.value.message


@pytest.mark.parametrize("skeleton, title, collar, shoulder", [
    ("cmu-max", "CMU 3ds Max-friendly release", "LeftCollar", "LeftShoulder"),
    ("cmu-motionbuilder", "CMU MotionBuilder-friendly release", "LeftShoulder", "LeftArm"),
    ("mixamo", "Mixamo / MotionBuilder", "mixamorig:LeftShoulder", "mixamorig:LeftArm"),
])
def test_the_skeleton_is_told_by_names_and_parents(tmp_path, skeleton, title, collar, shoulder):
    """LeftShoulder is the shoulder in one release and the collar in the others."""
    clip = bvh.read(clip_file(tmp_path, ClipSpec(skeleton=skeleton, arms="tpose")))
    names = name_clip(clip)
    assert names.title == title and detect(clip) == (skeleton, len(clip.names))
    hanim = dict(zip(clip.names, names.hanim))
    assert hanim[collar] == "l_sternoclavicular"
    assert hanim[shoulder] == "l_shoulder"


def test_parents_decide_where_the_names_do_not(tmp_path):
    """Every joint name of this clip is in both CMU's MotionBuilder release and Mixamo's skeleton;
    its parents (Spine under Hips, the legs under Hips) are Mixamo's."""
    clip = bvh.read(clip_file(tmp_path, ClipSpec(skeleton="mixamo-plain")))
    known = {skeleton: {n.lower() for n in tables.bvh_skeletons()[skeleton]} for skeleton in ("mixamo", "cmu-motionbuilder")}
    assert all(name.lower() in known["mixamo"] and name.lower() in known["cmu-motionbuilder"] for name in clip.names)
    assert detect(clip)[0] == "mixamo"
    hanim = dict(zip(clip.names, name_clip(clip).hanim))
    assert hanim["Neck"] == "vc4" and hanim["Spine"] == "vl5"  # in CMU's release, Neck stands where Spine1 does


def test_joints_with_no_hanim_joint_fold_into_their_ancestors(tmp_path):
    clip = bvh.read(clip_file(tmp_path))
    hanim = dict(zip(clip.names, name_clip(clip).hanim))
    assert hanim["LHipJoint"] is None and hanim["lowerneck"] is None and hanim["LeftCollar"] == "l_sternoclavicular"
    assert hanim["Hips"] == "humanoid_root" and hanim["lowerback"] == "vl5" and hanim["Head"] == "skullbase"


RENAMED = {"Hips": "Pelvis", "LeftHip": "ThighL", "LeftKnee": "ShinL", "LeftAnkle": "FootL", "RightHip": "ThighR",
           "RightKnee": "ShinR", "RightAnkle": "FootR", "Head": "Skull"}


def renamed_clip(tmp_path):
    text = bvh_text(ClipSpec())
    for old, new in RENAMED.items():
        text = text.replace(f" {old}\n", f" {new}\n")
    path = tmp_path / "renamed.bvh"
    path.write_text(text)
    return path


@pytest.mark.parametrize("form", ["toml", "json"])
def test_a_motion_map_names_other_skeletons(tmp_path, form):
    path = renamed_clip(tmp_path)
    with pytest.raises(ConversionError, match="no legs .* name them with --motion-map"):
        name_clip(bvh.read(path))
    joints = {"Pelvis": "humanoid_root", "ThighL": "l_hip", "ShinL": "l_knee", "FootL": "l_talocrural",
              "ThighR": "r_hip", "ShinR": "r_knee", "FootR": "r_ankle", "Skull": "skullbase", "Chest2": ""}
    mapping = tmp_path / f"map.{form}"
    if form == "json":
        mapping.write_text(json.dumps({"base": "cmu-max", "joints": joints}))
    else:
        mapping.write_text('base = "cmu-max"\n[joints]\n' + "".join(f'"{k}" = "{v}"\n' for k, v in joints.items()))
    names = name_clip(bvh.read(path), mapping)
    hanim = dict(zip(bvh.read(path).names, names.hanim))
    assert hanim["FootL"] == "l_ankle" and hanim["Skull"] == "skullbase" and hanim["Chest2"] is None
    assert hanim["Chest"] == "vl1" and names.title == "CMU 3ds Max-friendly release, with the motion map"
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--animation", path, "--motion-map", mapping, "-v")
    assert done.returncode == 0, done.stderr
    assert "with the motion map" in done.stderr


@pytest.mark.parametrize("content, words", [
    ('[joints]\n"Pelvis" = "tailbone"\n', "'tailbone' is no H-Anim joint"),
    ('base = "biped"\n', "no known skeleton"),
    ('[bones]\n', "unknown entry 'bones'"),
    ('[joints\n', "not a valid motion map"),
])
def test_a_broken_motion_map_is_one_line(tmp_path, content, words):
    mapping = tmp_path / "map.toml"
    mapping.write_text(content)
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--animation", renamed_clip(tmp_path), "--motion-map",
                  mapping)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1
    assert done.stderr.startswith(f"poser2hanim: error: {mapping}") and words in done.stderr


def test_a_map_that_turns_the_hierarchy_upside_down_is_refused(tmp_path):
    mapping = tmp_path / "map.toml"
    mapping.write_text('[joints]\n"LeftKnee" = "l_hip"\n"LeftHip" = "l_knee"\n')
    with pytest.raises(ConversionError, match="not above l_hip"):
        name_clip(bvh.read(clip_file(tmp_path)), mapping)
