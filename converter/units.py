"""Bring the figure into H-Anim's frame: Y up, in metres.

Up is the axis the figure stands along from its feet to its head (unless --up says which), so a
Z-up or lying figure is stood up; the unit is the one given or, with ``auto``, the one that
makes its height a person's: an adult's (PERSON_HEIGHT), else a child's (CHILD_HEIGHT).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .errors import ConversionError
from .model import Figure, Units
from .options import UNITS as UNIT_NAMES, UP_AXES

METRES_PER_UNIT = {
    "m": 1.0,
    "dm": 0.1,
    "cm": 0.01,
    "mm": 0.001,
    "in": 0.0254,
    "pnu": 2.62128,  # Poser native unit: 8.6 feet
}
# metres, lowest and highest: an adult's height, and a child's from about its first birthday. Within
# each, no two units' ranges overlap, so at most one unit makes an adult and at most one a child; an
# adult is preferred, so a Poser figure of 0.67 units is 1.75 m tall, not a 0.67 m child in metres,
# while 0.95 is a child in metres rather than a 2.49 m giant in Poser units
PERSON_HEIGHT = (1.2, 2.2)
CHILD_HEIGHT = (0.5, 1.2)
PLAUSIBLE = (CHILD_HEIGHT[0], 2.5)  # any person's height, up to the tallest adults: a given unit outside it is warned about

# Each up axis as the rotation that takes it to +Y (p -> R p), every one right-handed; y and z are the
# ones --up names, the others those a figure may lie along, and which its feet and head reveal
UP_FRAMES = {
    "y": np.eye(3),
    "z": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),  # (x, y, z) -> (x, z, -y)
    "-z": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "x": np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]),
    "-x": np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]),
    "-y": np.diag([1.0, -1, -1]),
}
# The parts at a figure's two ends, by preference: its head, and its feet (or what is left of its legs)
HEAD_END = ("head", "neck", "chest")
FEET_END = (("lFoot", "rFoot"), ("lShin", "rShin"), ("lThigh", "rThigh"))
# A figure stands along an axis when its feet-to-head direction lies within this of it: a seated or
# striding person leans about 20 degrees; 45 is halfway between two axes, where nothing can be told
UP_CONE = np.radians(35)
# A person's head lies far from its feet (0.9 of the height standing, over half of it seated): a
# feet-to-head distance under this share of the mesh's largest extent tells no axis
MIN_REACH = 0.3


def detect_unit(height: float) -> tuple[str, bool]:
    """The unit in which ``height`` is a person's height, and whether one fits at all."""
    name, fits, _ = choose_unit(height)
    return name, fits


def choose_unit(height: float) -> tuple[str, bool, str]:
    """The unit that makes ``height`` an adult's, else a child's; whether one does; and, when no
    adult fits, a note of why this unit and which others came near a person's height."""
    metres = {name: height * scale for name, scale in METRES_PER_UNIT.items()}
    for low, high in (PERSON_HEIGHT, CHILD_HEIGHT):
        fitting = [name for name, m in metres.items() if low <= m <= high]
        if fitting and (low, high) == PERSON_HEIGHT:
            return fitting[0], True, ""
        if fitting:
            name = fitting[0]
            others = [f"{n} would make {m:.3g} m" for n, m in metres.items()
                      if n != name and PLAUSIBLE[0] <= m <= PLAUSIBLE[1]]
            note = (f"no unit makes a {_range(PERSON_HEIGHT)} adult; {name} makes a {metres[name]:.3g} m child"
                    + "".join(f", {o}" for o in others))
            return name, True, note
    low, high = PERSON_HEIGHT
    # nothing fits: take the unit that comes nearest the adult range, by ratio
    return min(metres, key=lambda n: max(low / metres[n], metres[n] / high)), False, ""


def _range(bounds: tuple[float, float]) -> str:
    return f"{bounds[0]:g}-{bounds[1]:g} m"


def height_text(unit: str, height_in_units: float, metres: float) -> str:
    """A height for people to read: in metres, and in the file's unit when that is another."""
    in_metres = f"{metres:.3f} m"
    return in_metres if unit == "m" else f"{height_in_units:g} {unit} = {in_metres}"


def units_text(units: Units, metres: float) -> str:
    """The unit, how it was chosen, and the height: the -v line and inspect's."""
    how = ("detected: " + units.note if units.note else "detected") if units.detected else "given"
    return f"{units.name} ({how}), height {height_text(units.name, units.height_in_units, metres)}"


def axis_label(up: str) -> str:
    """+Y, +Z, -X, ... for an UP_FRAMES key."""
    return ("-" if up.startswith("-") else "+") + up.lstrip("-").upper()


def axis_name(label: str) -> str:
    """The UP_FRAMES key of a label: +Z -> z, -X -> -x."""
    return label.lstrip("+").lower()


def up_text(units: Units) -> str:
    """The up axis and how it was found, for people to read."""
    label = axis_label(units.up)
    return label + {"given": " (given)", "assumed": " (assumed: no head and feet to tell it by)",
                    "detected": f" (detected: the figure stands along {label} from its feet to its head)"}[units.up_how]


def to_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Points with the up axis made +Y, the frame kept right-handed: Z-up (x, y, z) -> (x, z, -y)."""
    return points if up == "y" else points @ UP_FRAMES[up].T


def from_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """The inverse of to_y_up."""
    return points if up == "y" else points @ UP_FRAMES[up]


def feet_to_head(figure: Figure) -> np.ndarray | None:
    """The unit direction from the middle of the figure's feet to its head, in the OBJ's axes;
    None where it lacks one end or the other."""
    vertices = figure.mesh.vertices
    centre = lambda name: vertices[figure.parts[name].vertices].mean(axis=0)  # noqa: E731
    head = next((centre(n) for n in HEAD_END if n in figure.parts), None)
    feet = next(([centre(n) for n in pair if n in figure.parts] for pair in FEET_END
                 if any(n in figure.parts for n in pair)), None)
    if head is None or not feet:
        return None
    direction = head - np.mean(feet, axis=0)
    length = np.linalg.norm(direction)
    extent = np.ptp(vertices, axis=0).max()
    return direction / length if np.isfinite(length) and length > MIN_REACH * extent else None


def standing_axis(direction: np.ndarray) -> tuple[str, float]:
    """The UP_FRAMES axis nearest a unit direction, and the angle between them (radians)."""
    k = int(np.argmax(np.abs(direction)))
    name = ("-" if direction[k] < 0 else "") + "xyz"[k]
    return name, float(np.arccos(np.clip(abs(direction[k]), -1.0, 1.0)))


def resolve_up(figure: Figure, up: str | None, warnings: list[str]) -> tuple[str, str]:
    """The up axis to use and how it was found (Units.up_how): ``up`` when given (with a warning
    when the figure stands along another axis), else the axis the figure stands along, else y."""
    direction = feet_to_head(figure)
    axis, angle = standing_axis(direction) if direction is not None else ("y", 0.0)
    if up is not None:
        if direction is not None and angle <= UP_CONE and axis != up:
            warnings.append(f"the figure stands along {axis_label(axis)} from its feet to its head, but --up {up} "
                            f"takes {axis_label(up)} for up, so it comes out lying down; leave --up out to stand it up")
        return up, "given"
    if direction is None:
        return "y", "assumed"
    if angle > UP_CONE:
        pointing = ", ".join(f"{v:.2f}" for v in direction)
        raise ConversionError(f"cannot tell the up axis: from its feet to its head the figure points ({pointing}), "
                              f"{np.degrees(angle):.0f} degrees from the nearest axis; give --up y or --up z",
                              figure.mesh.source)
    return axis, "detected"


def to_metres(figure: Figure, units: str = "auto", up: str | None = None) -> Figure:
    """The figure with its mesh in metres and Y up; ``up`` None finds the axis it stands along."""
    if units not in UNIT_NAMES:
        raise ValueError(f"unknown unit {units!r}")
    if up is not None and up not in UP_AXES:
        raise ValueError(f"unknown up axis {up!r}")
    mesh = figure.mesh
    warnings = list(figure.warnings)
    up, up_how = resolve_up(figure, up, warnings)
    vertices = to_y_up(mesh.vertices, up)
    normals = None if mesh.normals is None else to_y_up(mesh.normals, up)
    height = float(np.ptp(vertices[:, 1])) if len(vertices) else 0.0
    if not height > 0:
        raise ConversionError("the figure has no height: all vertices lie in one horizontal plane",
                              mesh.source, mesh.line_count)
    name, note = _unit(units, height, warnings)
    scale = METRES_PER_UNIT[name]
    mesh = dataclasses.replace(mesh, vertices=vertices * scale, normals=normals)
    found = Units(name, scale, units == "auto", height, up, up_how, note)
    return dataclasses.replace(figure, mesh=mesh, warnings=warnings, units=found)


def _unit(units: str, height: float, warnings: list[str]) -> tuple[str, str]:
    """The unit to take and the note of how it was chosen, with a warning where it makes no person."""
    if units != "auto":
        metres = height * METRES_PER_UNIT[units]
        if not PLAUSIBLE[0] <= metres <= PLAUSIBLE[1]:
            guess = detect_unit(height)[0]
            warnings.append(f"--units {units} makes the figure {metres:.3g} m tall, no person's height "
                            f"({_range(PLAUSIBLE)}); auto would take {guess} "
                            f"({height * METRES_PER_UNIT[guess]:.3g} m)")
        return units, ""
    name, fits, note = choose_unit(height)
    if not fits:
        metres = height * METRES_PER_UNIT[name]
        warnings.append(
            f"height {height:g} fits no unit for a {_range(PERSON_HEIGHT)} adult or a {_range(CHILD_HEIGHT)} child; "
            f"taking {name} ({metres:.3g} m). Use --units to say which."
        )
    return name, note
