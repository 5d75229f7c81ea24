"""Keyframes from a JSON file: each joint's keys as Euler angles or axis-angles, turned into a Motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ConversionError
from ..joint_names import figure_joint
from ..kinematics import Body, axis_angle, euler_zyx, rotation_of
from ..model import Humanoid, Interpolator, Motion

DEFAULT_CYCLE = 1.0  # seconds, when the file gives neither a cycle nor a key after 0
STILL_NAME = "pose"  # the motion of a flat object of rotations: a pose held
EULER_SIZE, AXIS_ANGLE_SIZE = 3, 4  # numbers in an Euler rotation, and in an axis-angle one


def motion_from_file(humanoid: Humanoid, path: Path) -> Motion:
    """The motion of a JSON file (motion_from_data); a ConversionError naming the file when it does not fit."""
    return motion_from_data(humanoid, load_json_object(path, "animation"), str(path))


def motion_from_data(humanoid: Humanoid, data: dict, source: str = "") -> Motion:
    """Keys from {"joints": {JOINT: [[seconds, ROTATION], ...]}}, or a still pose from a flat
    {JOINT: ROTATION} object (held for DEFAULT_CYCLE); each ROTATION as rotation_from_spec reads
    it, JOINT an H-Anim joint or a Poser part of the humanoid, a track of one key held."""
    body = Body.from_humanoid(humanoid)
    tracks = data.get("joints") if "joints" in data else {joint: [[0, value]] for joint, value in data.items()}
    if not isinstance(tracks, dict) or not tracks or not all(isinstance(k, list) and k for k in tracks.values()):
        raise ConversionError("an animation file needs a 'joints' table of keyframe lists, or is one "
                              "object of joint rotations", source)
    times = {joint: _times(joint, keys, source) for joint, keys in tracks.items()}
    cycle = float(data.get("cycleInterval") or max(t.max() for t in times.values()) or DEFAULT_CYCLE)
    interpolators = []
    for key, keys in tracks.items():
        joint = named_joint(humanoid, key, source)
        when = times[key]
        if (np.diff(when) < 0).any() or when.min() < 0 or when.max() > cycle:
            raise ConversionError(f"joint {joint}: key times must rise from 0 to the cycle of {cycle:g} s", source)
        values = axis_angle(np.array([rotation_from_spec(body, joint, k[1], source) for k in keys]))
        if len(keys) == 1:  # its only key, held
            when, values = np.array([0.0, cycle]), np.repeat(values, 2, axis=0)
        interpolators.append(Interpolator(joint, when / cycle, values))
    name = str(data.get("name", "motion")) if "joints" in data else STILL_NAME
    return Motion(name, cycle, bool(data.get("loop", True)), interpolators)


def _times(joint: str, keys: list, source: str) -> np.ndarray:
    try:
        return np.array([float(k[0]) for k in keys])
    except (TypeError, ValueError, IndexError):
        raise ConversionError(f"joint {joint}: each key is [seconds, rotation]", source) from None


def named_joint(humanoid: Humanoid, key: str, source: str = "") -> str:
    """The humanoid's joint a key names, as an H-Anim joint or a Poser part; or a ConversionError
    that says why it names none (joint_names.figure_joint)."""
    parts = {j.segment.part: j.name for j in humanoid.joints if j.segment is not None}
    joint, why = figure_joint(key, humanoid.version, [j.name for j in humanoid.joints], parts)
    if joint is None:
        raise ConversionError(why, source)
    return joint


def load_json_object(path: str | Path, what: str) -> dict:
    """A JSON file that holds one object, or a one-line error naming the file."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        raise ConversionError(f"cannot read the {what}: {e.strerror}", str(path)) from None
    except (ValueError, UnicodeDecodeError) as e:
        raise ConversionError(f"not valid JSON: {e}", str(path), getattr(e, "lineno", None)) from None
    if not isinstance(data, dict):
        raise ConversionError(f"the {what} file holds one JSON object", str(path))
    return data


def rotation_from_spec(body: Body, joint: str, value, source: str = "") -> np.ndarray:
    """A joint's X3D rotation from [a, b, g] or {"euler": [a, b, g]} degrees about the joint's own
    axes (R = Rot(z, g) Rot(y, b) Rot(x, a)), or {"axis_angle": [x, y, z, radians]} in the
    humanoid's frame."""
    if isinstance(value, dict) and "axis_angle" in value and len(value["axis_angle"]) == AXIS_ANGLE_SIZE:
        return rotation_of(np.asarray(value["axis_angle"], float))
    euler = value.get("euler") if isinstance(value, dict) else value
    try:
        angles = np.radians(np.asarray(euler, float).reshape(EULER_SIZE))
    except (TypeError, ValueError):
        raise ConversionError(
            f"joint {joint}: a rotation is [a, b, g] or {{\"euler\": [a, b, g]}} degrees, or {{\"axis_angle\": [x, y, z, angle]}}",
            source) from None
    frame = body.frame[body.index[joint]]
    return frame @ euler_zyx(angles) @ frame.T
