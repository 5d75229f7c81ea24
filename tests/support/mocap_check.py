"""A model of the tests' own for motion capture: a plain BVH reader and forward kinematics, and an
X3D player (the file's joints, segments, skin, interpolators and ROUTEs, slerp and lerp of its own),
to compare a written file with the clip it came from. Nothing here comes from the converter.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

INSTANTS = 60  # the instants of the clip at which the played file is compared with it
# the bones compared: (figure joint, figure joint) in H-Anim 1.0 names, and the clip's joints per skeleton
BONES = {
    "thigh": ("hip", "knee"), "shin": ("knee", "ankle"), "upper arm": ("shoulder", "elbow"), "forearm": ("elbow", "wrist"),
}
HANIM_2 = {"ankle": "talocrural", "wrist": "radiocarpal", "midtarsal": "metatarsophalangeal_2"}


# The clip


@dataclass
class Bvh:
    names: list[str]
    parents: list[int]
    offsets: np.ndarray
    channels: list[list[str]]
    sites: list[tuple[int, np.ndarray]]
    frames: np.ndarray
    frame_time: float

    @property
    def duration(self) -> float:
        return (len(self.frames) - 1) * self.frame_time


def read_bvh(path: Path) -> Bvh:
    """A BVH file read token by token (no numpy tricks)."""
    tokens = Path(path).read_text().split()
    names, parents, offsets, channels, sites, stack = [], [], [], [], [], []
    i = 0
    while tokens[i] != "MOTION":
        word = tokens[i]
        if word in ("ROOT", "JOINT"):
            names.append(tokens[i + 1])
            parents.append(stack[-1] if stack else -1)
            offsets.append(None)
            channels.append([])
            stack.append(len(names) - 1)
            i += 3  # the name and its brace
        elif word == "End":
            sites.append((stack[-1], None))
            stack.append(-2)
            i += 3
        elif word == "OFFSET":
            value = np.array([float(t) for t in tokens[i + 1:i + 4]])
            if stack[-1] == -2:
                sites[-1] = (sites[-1][0], value)
            else:
                offsets[stack[-1]] = value
            i += 4
        elif word == "CHANNELS":
            n = int(tokens[i + 1])
            channels[stack[-1]] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        elif word == "}":
            stack.pop()
            i += 1
        else:
            i += 1
    count, frame_time = int(tokens[i + 2]), float(tokens[i + 5])
    values = np.array([float(t) for t in tokens[i + 6:]]).reshape(count, -1)
    return Bvh(names, parents, np.array(offsets), channels, sites, values, frame_time)


def _axis_rotation(axis: str, degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def bvh_positions(clip: Bvh, frame: int) -> dict[str, np.ndarray]:
    """Every joint's position at one frame (the clip's units and axes)."""
    values = iter(clip.frames[frame])
    rotation, position = {}, {}
    for j, name in enumerate(clip.names):
        local, offset = np.eye(3), clip.offsets[j].copy()
        for channel in clip.channels[j]:
            value = next(values)
            if channel.endswith("position"):
                offset["XYZ".index(channel[0])] = value
            else:
                local = local @ _axis_rotation(channel[0], value)
        parent = clip.parents[j]
        if parent < 0:
            rotation[name], position[name] = local, offset
        else:
            above = clip.names[parent]
            rotation[name] = rotation[above] @ local
            position[name] = position[above] + rotation[above] @ offset
    for joint, offset in clip.sites:  # End Sites, as JOINT_end
        name = clip.names[joint]
        position[f"{name}_end"] = position[name] + rotation[name] @ offset
    return position


def bvh_rest(clip: Bvh) -> dict[str, np.ndarray]:
    out = {}
    for j, name in enumerate(clip.names):
        out[name] = clip.offsets[j] + (out[clip.names[clip.parents[j]]] if clip.parents[j] >= 0 else 0)
    return out


# The written file


def _numbers(text: str | None) -> np.ndarray:
    return np.array([float(t) for t in re.split(r"[\s,]+", text.strip())]) if text and text.strip() else np.zeros(0)


def _quaternion(row: np.ndarray) -> np.ndarray:
    axis, angle = row[:3], row[3]
    norm = np.linalg.norm(axis)
    axis = axis / norm if norm > 0 else np.array([0.0, 0, 1])
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * axis]


def _matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    if a @ b < 0:
        b = -b
    dot = min(1.0, float(a @ b))
    angle = np.arccos(dot)
    if angle < 1e-9:
        return a
    return (np.sin((1 - s) * angle) * a + np.sin(s * angle) * b) / np.sin(angle)


@dataclass
class Track:
    key: np.ndarray
    values: np.ndarray  # rows: 4 numbers (rotation) or 3 (position)

    def at(self, fraction: float) -> np.ndarray:
        k = int(np.clip(np.searchsorted(self.key, fraction, side="right") - 1, 0, max(len(self.key) - 2, 0)))
        if len(self.key) == 1:
            return self.values[0] if self.values.shape[1] == 3 else _matrix(_quaternion(self.values[0]))
        s = float(np.clip((fraction - self.key[k]) / (self.key[k + 1] - self.key[k]), 0, 1))
        if self.values.shape[1] == 3:
            return self.values[k] + s * (self.values[k + 1] - self.values[k])
        return _matrix(_slerp(_quaternion(self.values[k]), _quaternion(self.values[k + 1]), s))


@dataclass
class Played:
    """A written X3D file as the tests play it."""

    names: list[str]
    parent: dict[str, str | None]
    centre: dict[str, np.ndarray]
    rotation: dict[str, np.ndarray]
    translation: dict[str, np.ndarray]
    rotations: dict[str, Track] = field(default_factory=dict)
    translations: dict[str, Track] = field(default_factory=dict)
    points: dict[str, np.ndarray] = field(default_factory=dict)  # rigid segments' rest points, by joint
    skin: tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]] | None = None
    cycle: float = 0.0

    def transforms(self, fraction: float) -> dict[str, np.ndarray]:
        """Each joint's 4x4 at a fraction of the cycle: T(translation) T(centre) R T(-centre), parent first."""
        out = {}
        for name in self.names:
            r = self.rotations[name].at(fraction) if name in self.rotations else self.rotation[name]
            t = self.translations[name].at(fraction) if name in self.translations else self.translation[name]
            local = np.eye(4)
            local[:3, :3], local[:3, 3] = r, t + self.centre[name] - r @ self.centre[name]
            out[name] = (out[self.parent[name]] if self.parent[name] else np.eye(4)) @ local
        return out

    def joint_positions(self, fraction: float) -> dict[str, np.ndarray]:
        m = self.transforms(fraction)
        return {n: m[n][:3, :3] @ self.centre[n] + m[n][:3, 3] for n in self.names}

    def surface(self, fraction: float) -> np.ndarray:
        m = self.transforms(fraction)
        if self.skin is not None:
            points, weights = self.skin
            out = np.zeros_like(points)
            for name, (index, w) in weights.items():
                out[index] += w[:, None] * (points[index] @ m[name][:3, :3].T + m[name][:3, 3])
            return out
        return np.concatenate([p @ m[n][:3, :3].T + m[n][:3, 3] for n, p in self.points.items()])


def play(path: Path) -> Played:
    """Read a written .x3d: its joint tree, initial rotations, geometry and the interpolators routed to it."""
    root = etree.parse(str(path)).getroot()
    joints = [j for j in root.iter("HAnimJoint") if j.get("USE") is None]
    names = [j.get("name") for j in joints]
    parent = {}
    for j in joints:
        up = j.getparent()
        parent[j.get("name")] = up.get("name") if up.tag == "HAnimJoint" else None
    played = Played(names, parent, {j.get("name"): _numbers(j.get("center")) for j in joints},
                    {j.get("name"): _matrix(_quaternion(_numbers(j.get("rotation")))) if j.get("rotation") else np.eye(3)
                     for j in joints},
                    {j.get("name"): _numbers(j.get("translation")) if j.get("translation") else np.zeros(3) for j in joints})
    for j in joints:
        coords = [c for s in j.findall("HAnimSegment") for c in s.iter("Coordinate") if c.get("point")]
        if coords:
            played.points[j.get("name")] = _numbers(coords[0].get("point")).reshape(-1, 3)
    skin = [c for c in root.iter("Coordinate") if c.get("containerField") == "skinCoord"]
    if skin:
        weights = {j.get("name"): (_numbers(j.get("skinCoordIndex")).astype(int), _numbers(j.get("skinCoordWeight")))
                   for j in joints if j.get("skinCoordIndex")}
        played.skin = (_numbers(skin[0].get("point")).reshape(-1, 3), weights)
    _routed(root, played)
    return played


def _routed(root, played: Played) -> None:
    defs = {e.get("DEF"): e for e in root.iter() if isinstance(e.tag, str) and e.get("DEF")}
    for route in root.iter("ROUTE"):
        source, target = defs[route.get("fromNode")], defs[route.get("toNode")]
        if source.tag == "TimeSensor":
            played.cycle = float(source.get("cycleInterval"))
        if target.tag != "HAnimJoint" or route.get("fromField") != "value_changed":
            continue
        track = Track(_numbers(source.get("key")), _numbers(source.get("keyValue")).reshape(len(_numbers(source.get("key"))), -1))
        if route.get("toField") == "set_rotation":
            played.rotations[target.get("name")] = track
        elif route.get("toField") == "set_translation":
            played.translations[target.get("name")] = track


# The comparison


def named(played: Played, joint: str, side: str = "") -> str:
    """A joint's name in the file's edition, from its H-Anim 1.0 name's stem."""
    one = side + joint
    return one if one in played.centre else side + HANIM_2.get(joint, joint)


def best_turn(a: np.ndarray, b: np.ndarray) -> float:
    """The turn about +Y that brings the directions b nearest a (least squares), radians."""
    num = np.sum(a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2])
    den = np.sum(a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2])
    return float(np.arctan2(num, den))


def turned(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return v @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).T


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


CMU_MAX = {"hip": "{Side}Hip", "knee": "{Side}Knee", "ankle": "{Side}Ankle", "shoulder": "{Side}Shoulder",
           "elbow": "{Side}Elbow", "wrist": "{Side}Wrist", "root": "Hips", "head": "Head"}


def hand_errors(played: Played, clip: Bvh, names: dict[str, str], axes: np.ndarray, turn: float,
                instants: int = INSTANTS) -> np.ndarray:
    """Degrees between each hand's direction (wrist to the middle finger's base) and the clip's
    (wrist to its End Site), after the given turn about +Y: the chain's end, which only turns as
    its clip joint does, so its rest must have been carried over right (a T-pose's hand)."""
    frames = np.round(np.linspace(0, len(clip.frames) - 1, instants)).astype(int)
    out = []
    for f in frames:
        figure, source = played.joint_positions(f / (len(clip.frames) - 1)), bvh_positions(clip, f)
        for side, word in (("l_", "Left"), ("r_", "Right")):
            wrist = names["wrist"].replace("{Side}", word)
            a = figure[side + "middle1"] - figure[named(played, "wrist", side)]
            b = turned(axes @ (source[f"{wrist}_end"] - source[wrist]), turn)
            out.append(np.degrees(np.arccos(np.clip(unit(a) @ unit(b), -1, 1))))
    return np.array(out)


@dataclass
class Measures:
    """A written file against its clip: each bone's direction error per instant (degrees, after the
    best turn about the up axis), the root's horizontal travel in leg lengths (figure / clip), the
    lowest point per instant (fractions of the height, below the ground negative) and the cycle."""

    errors: dict[str, np.ndarray]
    turn: float
    travel: tuple[float, float]
    lowest: np.ndarray
    cycle: tuple[float, float]
    fractions: np.ndarray

    @property
    def all_errors(self) -> np.ndarray:
        return np.concatenate(list(self.errors.values()))


def measure(played: Played, clip: Bvh, names: dict[str, str] = CMU_MAX, axes: np.ndarray = np.eye(3),
            instants: int = INSTANTS) -> Measures:
    """Compare the played file with the clip at evenly spread frames (axes: turns the clip's into Y up)."""
    frames = np.round(np.linspace(0, len(clip.frames) - 1, instants)).astype(int)
    fractions = frames / (len(clip.frames) - 1)
    figure = [played.joint_positions(f) for f in fractions]
    source = [{k: axes @ v for k, v in bvh_positions(clip, f).items()} for f in frames]
    clip_name = lambda stem, side: names[stem].replace("{Side}", {"l_": "Left", "r_": "Right"}[side])  # noqa: E731
    pairs: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for bone, (top, bottom) in BONES.items():
        for side in ("l_", "r_"):
            a = np.array([p[named(played, bottom, side)] - p[named(played, top, side)] for p in figure])
            b = np.array([s[clip_name(bottom, side)] - s[clip_name(top, side)] for s in source])
            pairs[f"{side}{bone}"] = unit(a), unit(b)
    mid = lambda p, f: (p[f("hip", "l_")] + p[f("hip", "r_")]) / 2  # noqa: E731
    a = np.array([p["skullbase"] - mid(p, lambda j, s: named(played, j, s)) for p in figure])
    b = np.array([s[names["head"]] - mid(s, clip_name) for s in source])
    pairs["trunk"] = unit(a), unit(b)
    turn = best_turn(np.concatenate([a for a, _ in pairs.values()]), np.concatenate([b for _, b in pairs.values()]))
    errors = {k: np.degrees(np.arccos(np.clip(np.einsum("ka,ka->k", a, turned(b, turn)), -1, 1)))
              for k, (a, b) in pairs.items()}
    rest = bvh_rest(clip)
    clip_leg = np.mean([np.linalg.norm(rest[clip_name("knee", s)] - rest[clip_name("hip", s)]) +
                        np.linalg.norm(rest[clip_name("ankle", s)] - rest[clip_name("knee", s)]) for s in ("l_", "r_")])
    c = played.centre
    figure_leg = np.mean([np.linalg.norm(c[named(played, "knee", s)] - c[named(played, "hip", s)]) +
                          np.linalg.norm(c[named(played, "ankle", s)] - c[named(played, "knee", s)]) for s in ("l_", "r_")])
    root = played.names[0]
    travel_figure = np.linalg.norm((figure[-1][root] - figure[0][root])[[0, 2]]) / figure_leg
    travel_clip = np.linalg.norm((source[-1][names["root"]] - source[0][names["root"]])[[0, 2]]) / clip_leg
    rest_points = played.skin[0] if played.skin is not None else np.concatenate(list(played.points.values()))
    height = rest_points[:, 1].max() - rest_points[:, 1].min()
    lowest = np.array([played.surface(f)[:, 1].min() for f in fractions]) / height
    return Measures(errors, turn, (travel_figure, travel_clip), lowest, (played.cycle, clip.duration), fractions)


STANCE_SPEED = 0.15  # leg lengths per second: a clip's heel or toe this slow stands (the tests' own threshold)
STANCE_SAMPLES = 6  # samples a stance must last
FEET = {"ankle": "{Side}Ankle", "toe": "{Side}Toe"}  # the clip's heel and toe (CMU 3ds Max names)


@dataclass
class Stances:
    """Where the clip stands on a heel or a toe: how far the figure's same point slides in each
    stance (leg lengths, the most from its mean place), and the figure's lowest point at those
    instants (fractions of the height above the ground)."""

    slides: dict[str, list[float]]
    lowest: np.ndarray
    clip_slides: dict[str, list[float]] = field(default_factory=dict)  # the clip's own point, in its leg lengths

    def excess(self) -> float:
        """How much further than the clip's own point the figure's slides in any stance, in leg lengths."""
        return max(f - c for k in self.slides for f, c in zip(self.slides[k], self.clip_slides[k]))


def ball_of_foot(played: Played, clip: Bvh, side: str, word: str) -> tuple[str, np.ndarray]:
    """The figure's point that stands where the clip's toe joint does: as far along the foot, from
    the ankle to the farthest point of the foot, as the clip's toe joint is along the clip's foot
    (to its End Site); with the joint whose segment holds the rest point nearest it."""
    rest = bvh_rest(clip)
    ankle, toe = rest[f"{word}Ankle"], rest[f"{word}Toe"]
    end = next(toe + offset for joint, offset in clip.sites if clip.names[joint] == f"{word}Toe")
    share = np.linalg.norm(toe - ankle) / (np.linalg.norm(toe - ankle) + np.linalg.norm(end - toe))
    top = named(played, "ankle", side)
    foot = [top] + [n for n in played.names if _below(played, n, top)]
    points = {n: _rest_points(played, n) for n in foot}
    every = np.concatenate([points[n] for n in foot if len(points[n])])
    centre = played.centre[top]
    tip = every[np.argmax(np.linalg.norm(every - centre, axis=1))]
    place = centre + share * (tip - centre)
    holder = min((n for n in foot if len(points[n])), key=lambda n: np.linalg.norm(points[n] - place, axis=1).min())
    return holder, place


def _below(played: Played, name: str, top: str) -> bool:
    parent = played.parent[name]
    while parent is not None and parent != top:
        parent = played.parent[parent]
    return parent == top


def _rest_points(played: Played, joint: str) -> np.ndarray:
    """A joint's segment's rest points, or the skin points it weighs most."""
    if played.skin is None:
        return played.points.get(joint, np.zeros((0, 3)))
    points, weights = played.skin
    best = np.zeros(len(points))
    owner = np.full(len(points), "", dtype=object)
    for name, (index, w) in weights.items():
        heavier = w > best[index]
        best[index[heavier]], owner[index[heavier]] = w[heavier], name
    return points[owner == joint]


def stances(played: Played, clip: Bvh, feet: dict[str, str] = FEET, step: int = 4) -> Stances:
    """The stances of the clip's heels and toes, sampled every ``step`` frames."""
    frames = np.arange(0, len(clip.frames), step)
    fractions = frames / (len(clip.frames) - 1)
    source = [bvh_positions(clip, f) for f in frames]
    moved = [played.transforms(f) for f in fractions]
    rest = bvh_rest(clip)
    leg = np.linalg.norm(rest["LeftKnee"] - rest["LeftHip"]) + np.linalg.norm(rest["LeftAnkle"] - rest["LeftKnee"])
    c = played.centre
    figure_leg = (np.linalg.norm(c[named(played, "knee", "l_")] - c[named(played, "hip", "l_")])
                  + np.linalg.norm(c[named(played, "ankle", "l_")] - c[named(played, "knee", "l_")]))
    slides, clip_slides, standing = {}, {}, np.zeros(len(frames), bool)
    for stem, pattern in feet.items():
        for side, word in (("l_", "Left"), ("r_", "Right")):
            point = np.array([s[pattern.replace("{Side}", word)] for s in source])
            speed = np.linalg.norm(np.gradient(point, step * clip.frame_time, axis=0), axis=1) / leg
            joint, place = ball_of_foot(played, clip, side, word) if stem == "toe" else (
                named(played, "ankle", side), played.centre[named(played, "ankle", side)])
            track = np.array([(m[joint][:3, :3] @ place + m[joint][:3, 3])[[0, 2]] for m in moved])
            edges = np.diff(np.r_[0, (speed < STANCE_SPEED).astype(int), 0])
            for start, end in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
                if end - start >= STANCE_SAMPLES:
                    held, own = track[start:end], point[start:end][:, [0, 2]]
                    slides.setdefault(side + stem, []).append(
                        float(np.linalg.norm(held - held.mean(0), axis=1).max() / figure_leg))
                    clip_slides.setdefault(side + stem, []).append(
                        float(np.linalg.norm(own - own.mean(0), axis=1).max() / leg))
                    standing[start:end] = True
    rest_points = played.skin[0] if played.skin is not None else np.concatenate(list(played.points.values()))
    height = rest_points[:, 1].max() - rest_points[:, 1].min()
    lowest = np.array([played.surface(f)[:, 1].min() for f in fractions[standing]]) / height
    return Stances(slides, lowest, clip_slides)
