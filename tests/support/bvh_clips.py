"""Synthetic BVH clips, made by forward kinematics of the tests' own from known bone rotations: a
person walking and turning, in the joint names and hierarchy of a known skeleton, with its arms
hanging or out in a T-pose at rest, in any unit, up axis, channel order and frame rate.

The bones' world rotations are chosen first (a gait: thighs swinging, knees bending, arms
swinging against the legs, the body turning as it goes); each joint's channels are its rotation
from its parent's, as Euler angles in its own channel order (scipy's intrinsic sequences).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

# Where each role's joint stands at rest, metres, up +Y, facing +Z, the person's left +X
REST = {
    "root": (0, 0.95, 0), "vl5": (0, 1.0, -0.01), "vl1": (0, 1.12, -0.02), "vt10": (0, 1.28, -0.02),
    "vc4": (0, 1.50, -0.02), "skullbase": (0, 1.62, 0.0), "skull_end": (0, 1.80, 0.02),
    "hip": (0.09, 0.90, 0.0), "knee": (0.09, 0.50, 0.02), "ankle": (0.09, 0.08, -0.01), "toe": (0.09, 0.015, 0.12),
    "toe_end": (0.09, 0.01, 0.19), "collar": (0.03, 1.44, 0.0), "shoulder": (0.18, 1.44, -0.02),
}
ARMS = {  # the elbow, the wrist and the hand's end at rest
    "hanging": {"elbow": (0.19, 1.16, -0.03), "wrist": (0.20, 0.91, 0.0), "hand_end": (0.21, 0.73, 0.01)},
    "tpose": {"elbow": (0.46, 1.44, -0.03), "wrist": (0.72, 1.44, -0.03), "hand_end": (0.90, 1.44, -0.03)},
}
# The skeletons: (joint, parent, role), a {Side} joint once per side; a role of None stands where its parent does
SKELETONS = {
    "cmu-max": [("Hips", None, "root"), ("{S}HipJoint", "Hips", None), ("{Side}Hip", "{S}HipJoint", "hip"),
                ("{Side}Knee", "{Side}Hip", "knee"), ("{Side}Ankle", "{Side}Knee", "ankle"), ("{Side}Toe", "{Side}Ankle", "toe"),
                ("lowerback", "Hips", None), ("Chest", "lowerback", "vl1"), ("Chest2", "Chest", "vt10"),
                ("lowerneck", "Chest2", None), ("Neck", "lowerneck", "vc4"), ("Head", "Neck", "skullbase"),
                ("{Side}Collar", "Chest2", None), ("{Side}Shoulder", "{Side}Collar", "shoulder"),
                ("{Side}Elbow", "{Side}Shoulder", "elbow"), ("{Side}Wrist", "{Side}Elbow", "wrist")],
    "mixamo": [("mixamorig:Hips", None, "root"), ("mixamorig:{Side}UpLeg", "mixamorig:Hips", "hip"),
               ("mixamorig:{Side}Leg", "mixamorig:{Side}UpLeg", "knee"), ("mixamorig:{Side}Foot", "mixamorig:{Side}Leg", "ankle"),
               ("mixamorig:{Side}ToeBase", "mixamorig:{Side}Foot", "toe"), ("mixamorig:Spine", "mixamorig:Hips", "vl5"),
               ("mixamorig:Spine1", "mixamorig:Spine", "vl1"), ("mixamorig:Spine2", "mixamorig:Spine1", "vt10"),
               ("mixamorig:Neck", "mixamorig:Spine2", "vc4"), ("mixamorig:Head", "mixamorig:Neck", "skullbase"),
               ("mixamorig:{Side}Shoulder", "mixamorig:Spine2", "collar"), ("mixamorig:{Side}Arm", "mixamorig:{Side}Shoulder", "shoulder"),
               ("mixamorig:{Side}ForeArm", "mixamorig:{Side}Arm", "elbow"), ("mixamorig:{Side}Hand", "mixamorig:{Side}ForeArm", "wrist")],
    # Mixamo's names without the namespace and without Spine2: every name is also one of CMU's
    # MotionBuilder release, and only the parents tell the two apart
    "mixamo-plain": [("Hips", None, "root"), ("{Side}UpLeg", "Hips", "hip"), ("{Side}Leg", "{Side}UpLeg", "knee"),
                     ("{Side}Foot", "{Side}Leg", "ankle"), ("{Side}ToeBase", "{Side}Foot", "toe"), ("Spine", "Hips", "vl5"),
                     ("Spine1", "Spine", "vt10"), ("Neck", "Spine1", "vc4"), ("Head", "Neck", "skullbase"),
                     ("{Side}Shoulder", "Spine1", "collar"), ("{Side}Arm", "{Side}Shoulder", "shoulder"),
                     ("{Side}ForeArm", "{Side}Arm", "elbow"), ("{Side}Hand", "{Side}ForeArm", "wrist")],
    "cmu-motionbuilder": [("Hips", None, "root"), ("{S}HipJoint", "Hips", None), ("{Side}UpLeg", "{S}HipJoint", "hip"),
                          ("{Side}Leg", "{Side}UpLeg", "knee"), ("{Side}Foot", "{Side}Leg", "ankle"),
                          ("{Side}ToeBase", "{Side}Foot", "toe"), ("LowerBack", "Hips", None), ("Spine", "LowerBack", "vl1"),
                          ("Spine1", "Spine", "vt10"), ("Neck", "Spine1", None), ("Neck1", "Neck", "vc4"),
                          ("Head", "Neck1", "skullbase"), ("{Side}Shoulder", "Spine1", None), ("{Side}Arm", "{Side}Shoulder", "shoulder"),
                          ("{Side}ForeArm", "{Side}Arm", "elbow"), ("{Side}Hand", "{Side}ForeArm", "wrist")],
}
ENDS = {"skullbase": "skull_end", "toe": "toe_end", "wrist": "hand_end"}  # End Sites
# the clip joints that the tests' bones are measured between, by role (mocap_check.measure's names)
ROLES_MEASURED = {"hip": "hip", "knee": "knee", "ankle": "ankle", "shoulder": "shoulder", "elbow": "elbow", "wrist": "wrist",
                  "root": "root", "head": "skullbase"}
ORDERS = ("ZXY", "XYZ", "YZX", "ZYX", "YXZ", "XZY")  # channel orders, given to the joints in turn
Y_UP_TO_Z_UP = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # facing -Y, up +Z, left +X (Blender's way)


@dataclass(frozen=True)
class ClipSpec:
    """What a synthetic clip looks like on the outside."""

    skeleton: str = "cmu-max"
    arms: str = "hanging"  # or tpose, at rest
    unit: float = 1.0  # file units per metre (100: centimetres, 39.37: inches)
    up: str = "y"  # or z
    fps: float = 120.0
    seconds: float = 3.0
    orders: tuple[str, ...] = ORDERS
    crlf: bool = False
    turn: float = 0.6  # radians the walker turns over the clip


def joints(spec: ClipSpec) -> list[tuple[str, str | None, str | None]]:
    """(name, parent, role) of every joint, sides filled in, parents first."""
    out = []
    for name, parent, role in SKELETONS[spec.skeleton]:
        if "{Side}" in name or "{S}" in name:
            for side, short, prefix in (("Left", "L", "l"), ("Right", "R", "r")):
                fill = lambda s: s and s.replace("{Side}", side).replace("{S}", short)  # noqa: E731
                out.append((fill(name), fill(parent), role and f"{prefix}:{role}"))
        else:
            out.append((name, parent, role))
    return out


def rest_position(role: str, spec: ClipSpec) -> np.ndarray:
    side, _, stem = role.rpartition(":")
    point = np.array(REST.get(stem) or ARMS[spec.arms][stem], float)
    return point * [-1, 1, 1] if side == "r" else point


def measured_names(spec: ClipSpec) -> dict[str, str]:
    """The clip's joint names of the measured roles, as mocap_check.measure takes them ({Side} left in)."""
    out = {}
    for name, _, role in SKELETONS[spec.skeleton]:
        stem = role and role.rpartition(":")[2]
        for key, wanted in ROLES_MEASURED.items():
            if stem == wanted:
                out[key] = name
    return out


def _about(axis: str, angles: np.ndarray) -> Rotation:
    return Rotation.from_euler(axis, np.asarray(angles, float)[:, None])


def gait(spec: ClipSpec, t: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Each role's world rotation from rest per frame (F x 3 x 3), and the root's position (F x 3)."""
    phase = 2 * np.pi * t / 1.1
    heading = spec.turn * t / max(t[-1], 1e-9)
    turn = _about("y", heading)
    rotations = {"root": turn, "vl5": turn, "vl1": turn * _about("y", 0.05 * np.sin(phase)),
                 "vt10": turn * Rotation.from_euler("xy", np.c_[0.05 + 0 * t, 0.12 * np.sin(phase)]), "vc4": turn,
                 "skullbase": turn * _about("x", 0.1 * np.sin(phase / 2))}
    for prefix, shift, sign in (("l", 0.0, 1), ("r", np.pi, -1)):
        swing = np.sin(phase + shift)
        thigh = turn * _about("x", -0.45 * swing)
        shin = thigh * _about("x", 0.7 * np.maximum(0, np.sin(phase + shift + 1.2)) + 0.05)
        down = _about("z", -sign * (1.3 if spec.arms == "tpose" else 0.0) + 0 * t)
        upper = turn * _about("x", 0.35 * swing) * down
        fore = upper * _about("x", -0.25 - 0.2 * np.maximum(0, swing))
        rotations.update({f"{prefix}:hip": thigh, f"{prefix}:knee": shin, f"{prefix}:ankle": shin * _about("x", -0.1 * swing),
                          f"{prefix}:toe": shin, f"{prefix}:collar": turn * _about("z", sign * 0.05 * np.sin(phase)),
                          f"{prefix}:shoulder": upper, f"{prefix}:elbow": fore, f"{prefix}:wrist": fore})
    forward = np.c_[np.sin(heading), 0 * t, np.cos(heading)]
    travelled = np.cumsum(np.r_[0, np.diff(t)])[:, None] * 1.2 * forward
    root = np.array(REST["root"]) + travelled + np.c_[0 * t, 0.015 * np.cos(2 * phase), 0 * t]
    return {k: v.as_matrix() for k, v in rotations.items()}, root


def bvh_text(spec: ClipSpec = ClipSpec()) -> str:
    """The clip as BVH text."""
    listed = joints(spec)
    index = {name: i for i, (name, _, _) in enumerate(listed)}
    t = np.arange(int(round(spec.seconds * spec.fps)) + 1) / spec.fps
    rotations, root = gait(spec, t)
    axes = Y_UP_TO_Z_UP if spec.up == "z" else np.eye(3)
    place = [rest_position(role, spec) if role else None for _, _, role in listed]
    world = []
    for i, (name, parent, role) in enumerate(listed):
        if place[i] is None:
            place[i] = place[index[parent]]
        world.append(rotations[role] if role in rotations else (world[index[parent]] if parent else rotations["root"]))
    lines = ["HIERARCHY"]
    orders = []
    _declare(listed, index, place, axes, spec, lines, orders)
    lines += ["MOTION", f"Frames: {len(t)}", f"Frame Time: {1 / spec.fps:.7f}"]
    columns = []
    for i, (name, parent, _) in enumerate(listed):
        local = world[i] if parent is None else np.swapaxes(world[index[parent]], -1, -2) @ world[i]
        local = axes @ local @ axes.T
        angles = Rotation.from_matrix(local).as_euler(orders[i], degrees=True)
        if parent is None:
            columns.append(root @ axes.T * spec.unit)
        columns.append(angles)
    data = np.hstack(columns)
    lines += [" ".join(f"{v:.6f}" for v in row) for row in data]
    return ("\r\n" if spec.crlf else "\n").join(lines) + "\n"


def _declare(listed, index, place, axes, spec, lines, orders) -> None:
    """The HIERARCHY's lines, each joint's rotation order recorded."""
    children = {i: [k for k, (_, p, _) in enumerate(listed) if p == name] for i, (name, _, _) in enumerate(listed)}

    def write(i: int, depth: int) -> None:
        name, parent, role = listed[i]
        pad = "\t" * depth
        offset = place[i] - (place[index[parent]] if parent else 0) if parent else np.zeros(3)
        order = spec.orders[i % len(spec.orders)]
        orders.append((i, order))
        lines.append(f"{pad}{'JOINT' if parent else 'ROOT'} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {' '.join(f'{v:.6f}' for v in axes @ offset * spec.unit)}")
        rotation = " ".join(f"{axis}rotation" for axis in order)
        lines.append(f"{pad}\tCHANNELS {6 if parent is None else 3} "
                     + ("Xposition Yposition Zposition " if parent is None else "") + rotation)
        for k in children[i]:
            write(k, depth + 1)
        stem = role and role.rpartition(":")[2]
        if stem in ENDS:
            end = rest_position(role.replace(stem, ENDS[stem]), spec) - place[i]
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{",
                          f"{pad}\t\tOFFSET {' '.join(f'{v:.6f}' for v in axes @ end * spec.unit)}", f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    write(0, 0)
    orders[:] = [order for _, order in sorted(orders)]
