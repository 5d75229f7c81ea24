"""Keyframes from a JSON file: each joint's keys as Euler angles or axis-angles, turned into a Motion."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ConversionError
from ..kinematics import Body, axis_angle, euler_zyx, rotation_of
from ..model import Humanoid, Interpolator, Motion

DEFAULT_CYCLE = 1.0  # seconds, when the file gives neither a cycle nor a key after 0
EULER_SIZE, AXIS_ANGLE_SIZE = 3, 4  # numbers in an Euler rotation, and in an axis-angle one


def motion_from_file(humanoid: Humanoid, path: Path) -> Motion:
    """Keys from JSON: {"joints": {JOINT: [[seconds, ROTATION], ...]}}, each ROTATION as
    rotation_from_spec reads it; a ConversionError naming the file when they do not fit."""
    data = load_json_object(path, "animation")
    body = Body.from_humanoid(humanoid)
    tracks = data.get("joints")
    if not isinstance(tracks, dict) or not tracks:
        raise ConversionError("an animation file needs a 'joints' table of keyframe lists", str(path))
    cycle = float(data.get("cycleInterval") or max(float(k[0]) for keys in tracks.values() for k in keys)
                  or DEFAULT_CYCLE)
    interpolators = []
    for joint, keys in tracks.items():
        if joint not in body.index:
            raise ConversionError(f"joint {joint!r} is not in this humanoid", str(path))
        times = np.array([float(k[0]) for k in keys])
        if (np.diff(times) < 0).any() or times.min() < 0 or times.max() > cycle:
            raise ConversionError(f"joint {joint}: key times must rise from 0 to the cycle of {cycle:g} s", str(path))
        values = axis_angle(np.array([rotation_from_spec(body, joint, k[1], str(path)) for k in keys]))
        interpolators.append(Interpolator(joint, times / cycle, values))
    return Motion(str(data.get("name", "motion")), cycle, bool(data.get("loop", True)), interpolators)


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
