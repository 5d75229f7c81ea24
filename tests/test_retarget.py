"""Motion capture retargeted onto the figures: the written file, played back by the tests' own
forward kinematics (tests/support/mocap_check.py), against the clip's own forward kinematics.

At 60 instants each thigh, shin, upper arm and forearm and the trunk (mid-hips to skull base)
points where the clip's does after one best turn about the up axis (median within 5 degrees,
95th percentile within 15); the root travels as far in leg lengths as the clip's (within 15 %);
no point sinks more than 3 % of the height below the ground; the cycle lasts as long as the clip
(within 2 %). Where the clip stands on a heel or a toe, the figure's does not slide (2.5 % of a
leg, and 1.5 % more than the clip's own) and the figure does not float (1 % of the height).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from lxml import etree

from cli_run import invoke
from conftest import SAMPLES, require_shared, shared_models
from converter.formats import obj
from converter.map_parts import map_parts, part_map
from converter.pipeline import Options, convert
from converter.validate import load_schema, validate
from support.bvh_clips import Y_UP_TO_Z_UP, ClipSpec, bvh_text, measured_names
from support.mocap_check import Measures, hand_errors, measure, play, read_bvh, stances
from support.variants import POSTURES, unwelded

CLIPS = ("131_01", "131_02")
MEDIAN, PERCENTILE_95 = 5.0, 15.0  # degrees
TRAVEL, SINK, CYCLE = 0.15, 0.03, 0.02  # travel ratio off 1, fraction of the height below ground, of the duration
# leg lengths a planted point moves at most, and at most further than the clip's own (unplanted, the
# figures' move up to 0.042 and 0.029 further); the fraction of the height the figure stands above ground
SLIDE, EXCESS, FLOAT = 0.025, 0.015, 0.01
HAND = 10.0  # degrees: the hands' median error, which the rest of a T-pose decides (their landmarks differ)
POSED = ("KoreanCharacter06Ga", "makehuman")  # posed in every posture of support/variants.py


def check(m: Measures) -> None:
    errors = m.all_errors
    assert np.median(errors) <= MEDIAN, {k: np.median(v).round(2) for k, v in m.errors.items()}
    assert np.percentile(errors, 95) <= PERCENTILE_95, {k: np.percentile(v, 95).round(2) for k, v in m.errors.items()}
    assert abs(m.travel[0] / m.travel[1] - 1) <= TRAVEL, m.travel
    assert m.lowest.min() >= -SINK, m.lowest.min()
    assert abs(m.cycle[0] / m.cycle[1] - 1) <= CYCLE, m.cycle


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("mocap")


def figure_path(name: str, folder) -> tuple[str, str]:
    """A shared figure, or one of its variants (FIGURE-unwelded, FIGURE-POSTURE), and the rest pose it converts with."""
    figure, _, variant = name.partition("-")
    source = require_shared("models", figure, f"{figure}.obj")
    if not variant:
        return str(source), "as-is"
    target = folder / f"{name}.obj"
    posture, _, rest_pose = variant.partition("-")
    if not target.exists():
        if posture == "unwelded":
            obj.write_mesh(unwelded(map_parts(obj.read(source), "1.0", part_map("1.0"))), target)
        else:
            angles = {j: {"axis_angle": [x, y, z, float(np.radians(d))]} for j, (x, y, z, d) in POSTURES[posture].items()}
            (folder / f"{name}.json").write_text(json.dumps(angles))
            done = subprocess.run([sys.executable, "-m", "converter", "pose", str(source), str(target), "--angles",
                                   str(folder / f"{name}.json")], capture_output=True, text=True)
            assert done.returncode == 0, done.stderr
    return str(target), rest_pose or "as-is"


def converted(folder, name: str, clip: str, **options):
    source, rest_pose = figure_path(name, folder)
    target = folder / f"{name}.{clip}.{'-'.join(map(str, options.values())) or 'default'}.x3d"
    result = convert(source, target, Options(animation=str(require_shared("motions", f"{clip}.bvh")),
                                            rest_pose=options.pop("rest_pose", rest_pose), **options))
    return result, play(target), read_bvh(require_shared("motions", f"{clip}.bvh"))


@pytest.mark.parametrize("clip", CLIPS)
@pytest.mark.parametrize("name", shared_models())
def test_every_shared_figure_walks_as_the_clip(folder, name, clip):
    _, played, source = converted(folder, name, clip)
    check(measure(played, source))
    standing = stances(played, source)
    assert max(max(v) for v in standing.slides.values()) <= SLIDE, {k: max(v) for k, v in standing.slides.items()}
    assert standing.excess() <= EXCESS
    assert standing.lowest.max() <= FLOAT and standing.lowest.min() >= -SINK


VARIANTS = (["makehuman-unwelded"] + [f"{figure}-{posture}" for figure in POSED for posture in sorted(POSTURES)]
            + [f"{figure}-{posture}-hanim" for figure in POSED for posture in sorted(POSTURES)])


@pytest.mark.parametrize("name", VARIANTS)
def test_unwelded_and_posed_figures_walk_as_the_clip(folder, name):
    """Posed figures kept as modelled (their rest pose is the posture: seated, arms raised) or stood
    up into H-Anim's; either way each bone points where the clip's does."""
    _, played, source = converted(folder, name, CLIPS[0])
    check(measure(played, source))


@pytest.mark.parametrize("name, options", [
    ("KoreanCharacter06Ga", {"skin": "skinned"}), ("makehuman", {"skin": "skinned", "rest_pose": "tpose"}),
    ("makehuman", {"x3d_version": "4.0"}), ("KoreanCharacter10Mi", {"rest_pose": "hanim"}),
])
def test_skinned_and_other_editions_walk_as_the_clip(folder, name, options):
    _, played, source = converted(folder, name, CLIPS[1], **options)
    check(measure(played, source))


SYNTHETIC = [
    ClipSpec(),
    ClipSpec(skeleton="mixamo", arms="tpose", unit=100, up="z", fps=30),
    ClipSpec(skeleton="cmu-motionbuilder", arms="tpose", unit=39.37, fps=60, crlf=True),
    ClipSpec(skeleton="mixamo", arms="hanging", unit=1, fps=90, turn=2.5),
]
SYNTHETIC_IDS = ["cmu-max-m-y-120", "mixamo-tpose-cm-z-30", "motionbuilder-tpose-in-y-60", "mixamo-m-y-90-turning"]


@pytest.mark.parametrize("spec", [pytest.param(s, marks=[pytest.mark.slow] if i else []) for i, s in enumerate(SYNTHETIC)],
                         ids=SYNTHETIC_IDS)
def test_synthetic_clips_of_every_skeleton_unit_and_axis(tmp_path, spec):
    """Clips made by forward kinematics of the tests' own: the skeleton is told from its names and
    parents, a T-pose rest is not the figure's, centimetres, inches and Z up are the clip's business."""
    clip = tmp_path / "walk.bvh"
    clip.write_text(bvh_text(spec), newline="")
    target = tmp_path / "walk.x3d"
    done = invoke(SAMPLES / "welded.obj", target, "--animation", clip, "-v")
    assert done.returncode == 0, done.stderr
    title = {"cmu-max": "CMU 3ds Max-friendly release", "mixamo": "Mixamo / MotionBuilder",
             "cmu-motionbuilder": "CMU MotionBuilder-friendly release"}[spec.skeleton]
    assert f"{title} (" in done.stderr
    played, source, axes = play(target), read_bvh(clip), Y_UP_TO_Z_UP.T if spec.up == "z" else np.eye(3)
    m = measure(played, source, measured_names(spec), axes)
    check(m)
    assert np.median(hand_errors(played, source, measured_names(spec), axes, m.turn)) <= HAND


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A short CMU-named clip (the quick tests' own, no ../shared needed)."""
    path = tmp_path_factory.mktemp("walk") / "walk.bvh"
    path.write_text(bvh_text(ClipSpec(seconds=2.0, fps=60)))
    return path


def test_keys_are_reduced_within_the_tolerance(tmp_path, walk):
    """Every frame of the reduced file lies within 0.5 degrees (and 0.5 % of the height) of the file
    that keeps every frame; -v says how many keys were kept."""
    reduced, full = tmp_path / "reduced.x3d", tmp_path / "full.x3d"
    done = invoke(SAMPLES / "simple.obj", reduced, "--animation", walk, "-v")
    assert invoke(SAMPLES / "simple.obj", full, "--animation", walk, "--key-tolerance", "0").returncode == 0
    assert done.returncode == 0 and "poser2hanim: keys: " in done.stderr
    small, every = play(reduced), play(full)
    frames = len(read_bvh(walk).frames)
    assert all(len(t.key) == frames for t in every.rotations.values())
    kept = sum(len(t.key) for t in small.rotations.values())
    assert kept < 0.5 * frames * len(small.rotations)
    assert f"keys: {kept} rotation keys on {len(small.rotations)} joints" in done.stderr
    height = np.ptp(np.concatenate(list(small.points.values()))[:, 1])
    for f in np.arange(frames) / (frames - 1):
        for joint, track in every.rotations.items():
            turn = small.rotations[joint].at(f).T @ track.at(f)
            assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))) <= 0.5 + 1e-3
        root = small.names[0]
        assert np.linalg.norm(small.translations[root].at(f) - every.translations[root].at(f)) <= 0.005 * height + 1e-6


def test_every_encoding_routes_the_root_translation(tmp_path, walk):
    """A PositionInterpolator moves the root in every encoding; the VRML97 Joint PROTO has the field it sets."""
    for encoding in ("x3d", "x3dv", "wrl", "x3dj", "html"):
        target = tmp_path / f"walk.{encoding}"
        assert invoke(SAMPLES / "simple.obj", target, "--animation", walk).returncode == 0
        text = target.read_text()
        assert text.count("PositionInterpolator") >= 1 and "set_translation" in text, encoding
        assert text.count("OrientationInterpolator") >= 10, encoding
    wrl = (tmp_path / "walk.wrl").read_text()
    assert "ROUTE hanim_HumanoidRoot.set_translation" not in wrl  # routes go from interpolators to the joint
    assert "TO hanim_HumanoidRoot.set_translation" in wrl
    joint = wrl[wrl.index("PROTO Joint"):wrl.index("\n]\n", wrl.index("PROTO Joint"))]
    assert "exposedField SFVec3f    translation" in joint
    root = etree.parse(str(tmp_path / "walk.x3d")).getroot()
    clock = root.find(".//TimeSensor")
    assert clock.get("loop") == "true"
    assert float(clock.get("cycleInterval")) == pytest.approx(read_bvh(walk).duration, rel=CYCLE)


def test_x3d_4_writes_interpolators_or_one_hanim_motion(tmp_path, walk, schema_dir):
    schema = load_schema(schema_dir / "x3d-4.0.xsd")
    plain, motion = tmp_path / "plain.x3d", tmp_path / "motion.x3d"
    assert invoke(SAMPLES / "welded.obj", plain, "--animation", walk, "--x3d-version", "4.0").returncode == 0
    done = invoke(SAMPLES / "welded.obj", motion, "--animation", walk, "--x3d-version", "4.0",
                  "--motion-node", "hanim-motion", "--schema", schema_dir)
    assert done.returncode == 0, done.stderr
    for path in (plain, motion):
        assert validate(etree.parse(str(path)), schema).problems == []
    root = etree.parse(str(motion)).getroot()
    node = root.find(".//HAnimHumanoid/HAnimMotion")
    assert root.find(".//OrientationInterpolator") is None and node is not None
    assert root.find("head/component").get("level") == "2"
    channels = [int(n) for n in node.get("channels").split() if n.isdigit()]
    values = node.get("values").split()
    frames = len(read_bvh(walk).frames)
    assert len(values) == frames * sum(channels) and len(channels) == len(node.get("joints").split())
    assert float(node.get("frameDuration")) * (frames - 1) == pytest.approx(read_bvh(walk).duration, rel=1e-4)
    assert play(plain).rotations and node.get("joints").split()[0] == "humanoid_root"


@pytest.mark.parametrize("args, words", [
    (("--motion-node", "hanim-motion"), "needs --x3d-version 4.0"),
    (("--motion-map", "map.toml"), "--motion-map needs --animation CLIP.bvh"),
    (("--key-tolerance", "1"), "--key-tolerance needs --animation CLIP.bvh"),
    (("--key-tolerance", "-1", "--animation", "walk.bvh"), "not in the range x>=0"),
])
def test_motion_options_are_usage_errors_alone(tmp_path, args, words):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", *args)
    assert done.returncode == 2 and words in done.stderr


def test_verbose_says_the_skeleton_the_scale_the_plantings_and_the_keys(tmp_path, walk):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "out.x3d", "--animation", walk, "-v")
    lines = [line for line in done.stderr.splitlines() if line.startswith(("poser2hanim: motion", "poser2hanim: retargeted",
                                                                          "poser2hanim: keys"))]
    assert len(lines) == 3, done.stderr
    assert "121 frames at 60 fps" in lines[0] and "CMU 3ds Max-friendly release (25 of 25 joints" in lines[0]
    assert "feet planted" in lines[1] and "within 0.5 degrees" in lines[2]
    assert "warning: the figure lacks l_sternoclavicular, r_sternoclavicular" in done.stderr  # simple.obj has no collars
