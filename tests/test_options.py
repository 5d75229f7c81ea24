"""The options' choices are defined once (converter/options.py): the command line offers exactly
those, the registries and stages that act on them accept exactly those, and --help loads no
pipeline."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import SAMPLES
from converter import options
from converter.cli import batch, convert, inspect, main, pose
from converter.options import Options

CONVERSION_CHOICES = {  # click's parameter name -> the choices options.py gives it
    "units": options.UNITS,
    "up": options.UP_AXES,
    "x3d_version": options.X3D_VERSIONS,
    "skin": options.SKINS,
    "rest_pose": options.REST_POSES,
    "output_format": options.FORMATS,
    "motion_node": options.MOTION_NODES,
}
NOT_A_CHOICE = "no-such-choice"


def param(command, name: str):
    return next(p for p in command.params if p.name == name)


def choices(command, name: str) -> list[str]:
    return list(param(command, name).type.choices)


@pytest.fixture(scope="module")
def figure_and_skeleton():
    from converter.extract_joints import extract_joints
    from converter.formats import obj
    from converter.map_parts import map_parts, part_map
    from converter.units import to_metres

    hanim = "1.0"
    figure = to_metres(map_parts(obj.read(SAMPLES / "simple.obj"), hanim, part_map(hanim)), "auto", "y")
    return figure, extract_joints(figure)


@pytest.mark.parametrize("command", [convert, batch], ids=["convert", "batch"])
@pytest.mark.parametrize("name", CONVERSION_CHOICES)
def test_conversion_choices_are_the_options(command, name):
    assert choices(command, name) == list(CONVERSION_CHOICES[name])


@pytest.mark.parametrize("name", ["units", "up", "x3d_version"])
def test_inspect_choices_are_the_options(name):
    assert choices(inspect, name) == list(CONVERSION_CHOICES[name])


def test_pose_up_axes_are_the_options():
    assert choices(pose, "up") == list(options.UP_AXES)


@pytest.mark.parametrize("name", ["units", "x3d_version", "skin", "rest_pose", "animation", "motion_node"])
def test_defaults_are_the_first_choices(name):
    first = {"animation": options.ANIMATIONS[0], **{k: v[0] for k, v in CONVERSION_CHOICES.items()}}[name]
    assert getattr(Options(), name) == first
    assert param(convert, name).default == first == param(batch, name).default


def test_up_is_found_unless_given():
    """--up has no default: the axis comes from the figure (units.resolve_up) unless it is given."""
    assert Options().up is None
    assert param(convert, "up").default is None is param(batch, "up").default is param(pose, "up").default


def test_animation_metavar_names_the_built_in_motions():
    assert param(convert, "animation").metavar == "salute|none|FILE.json|CLIP.bvh"
    assert options.ANIMATIONS == ("salute", "none") and options.MOTION_FILE_SUFFIX == ".bvh"
    assert Options().key_tolerance == param(convert, "key_tolerance").default == options.KEY_TOLERANCE


def test_formats_are_the_encoders():
    from converter.formats import ENCODERS, encodings

    assert encodings() == list(options.FORMATS)
    assert [f".{name}" for name in options.FORMATS] == list(ENCODERS)


def test_x3d_versions_are_the_scene_editions():
    from converter.scene import X3D_VERSIONS

    assert list(X3D_VERSIONS) == list(options.X3D_VERSIONS)
    assert [edition.x3d for edition in X3D_VERSIONS.values()] == list(options.X3D_VERSIONS)


def test_units_are_the_units_module_scales_and_every_up_axis_converts():
    import numpy as np

    from converter import units

    assert options.UNITS == ("auto", *units.METRES_PER_UNIT)
    point = np.array([[1.0, 2.0, 3.0]])
    for up in options.UP_AXES:
        assert np.allclose(units.from_y_up(units.to_y_up(point, up), up), point)
    with pytest.raises(ValueError):
        units.to_metres(None, "auto", "x")


def test_skins_are_the_ones_build_humanoid_makes(figure_and_skeleton):
    from converter.build_humanoid import build_humanoid

    figure, skeleton = figure_and_skeleton
    made = {skin: build_humanoid(figure, skeleton, skin=skin) for skin in options.SKINS}
    assert made["segments"].skin is None and made["skinned"].skin is not None
    with pytest.raises(ValueError, match="skin must be one of segments, skinned"):
        build_humanoid(figure, skeleton, skin=NOT_A_CHOICE)


def test_rest_poses_are_the_ones_place_takes(figure_and_skeleton):
    from converter.rest_pose import place

    figure, skeleton = figure_and_skeleton
    for rest_pose in options.REST_POSES:
        placed, _ = place(figure, skeleton, rest_pose)
        assert len(placed.parts) == len(figure.parts) == 20
    with pytest.raises(ValueError, match="rest_pose must be one of as-is, hanim, tpose"):
        place(figure, skeleton, NOT_A_CHOICE)


def test_animations_are_the_built_in_motions(figure_and_skeleton, tmp_path):
    from converter.animate import animate
    from converter.build_humanoid import build_humanoid
    from converter.errors import ConversionError
    from converter.rest_pose import place

    humanoid = build_humanoid(*place(*figure_and_skeleton))
    salute, none = (animate(humanoid, name) for name in options.ANIMATIONS)
    assert salute.name == "salute" and len(salute.interpolators) == 3
    assert none is None
    with pytest.raises(ConversionError, match="cannot read the"):
        animate(humanoid, str(tmp_path / NOT_A_CHOICE))  # any other name is a keyframe file


def test_help_loads_no_pipeline():
    """The command line answers --help without numpy, scipy, lxml or the pipeline."""
    program = ("import sys\nfrom converter.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
               "print(sorted(m for m in ('numpy', 'scipy', 'lxml', 'converter.pipeline') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "[]"


def test_the_group_is_the_command_line():
    assert {"convert", "batch", "inspect", "validate", "pose", "schema", "completion"} == set(main.commands)
