"""Bring the figure into H-Anim's frame: metres, Y up, in the unit given or, with ``auto``, the
one that makes its height a person's (PERSON_HEIGHT).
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
PERSON_HEIGHT = (1.2, 2.2)  # metres, lowest and highest; no two units' ranges overlap, so at most one fits


def detect_unit(height: float) -> tuple[str, bool]:
    """The unit in which ``height`` is a person's height, and whether one fits at all."""
    low, high = PERSON_HEIGHT
    for name, scale in METRES_PER_UNIT.items():
        if low <= height * scale <= high:
            return name, True
    # nothing fits: take the unit that comes nearest the range, by ratio
    def miss(name: str) -> float:
        metres = height * METRES_PER_UNIT[name]
        return max(low / metres, metres / high)
    return min(METRES_PER_UNIT, key=miss), False


def height_text(unit: str, height_in_units: float, metres: float) -> str:
    """A height for people to read: in metres, and in the file's unit when that is another."""
    in_metres = f"{metres:.3f} m"
    return in_metres if unit == "m" else f"{height_in_units:g} {unit} = {in_metres}"


def to_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Z-up to Y-up keeps the frame right-handed: (x, y, z) -> (x, z, -y)."""
    return points[:, [0, 2, 1]] * np.array([1.0, 1.0, -1.0]) if up == "z" else points


def from_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """The inverse of to_y_up."""
    return points[:, [0, 2, 1]] * np.array([1.0, -1.0, 1.0]) if up == "z" else points


def to_metres(figure: Figure, units: str = "auto", up: str = "y") -> Figure:
    """The figure with its mesh in metres and Y up."""
    if units not in UNIT_NAMES:
        raise ValueError(f"unknown unit {units!r}")
    if up not in UP_AXES:
        raise ValueError(f"unknown up axis {up!r}")
    mesh = figure.mesh
    vertices = to_y_up(mesh.vertices, up)
    normals = None if mesh.normals is None else to_y_up(mesh.normals, up)
    height = float(np.ptp(vertices[:, 1])) if len(vertices) else 0.0
    if not height > 0:
        raise ConversionError("the figure has no height: all vertices lie in one horizontal plane",
                              mesh.source, mesh.line_count)
    warnings = list(figure.warnings)
    detected = units == "auto"
    name = units
    if detected:
        name, fits = detect_unit(height)
        if not fits:
            metres = height * METRES_PER_UNIT[name]
            warnings.append(
                f"height {height:g} fits no unit for a {PERSON_HEIGHT[0]:g}-{PERSON_HEIGHT[1]:g} m person; "
                f"taking {name} ({metres:.3g} m). "
                "Use --units to say which."
            )
    scale = METRES_PER_UNIT[name]
    mesh = dataclasses.replace(mesh, vertices=vertices * scale, normals=normals)
    return dataclasses.replace(
        figure, mesh=mesh, warnings=warnings, units=Units(name, scale, detected, height)
    )
