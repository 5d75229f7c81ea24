"""The parts a synthetic figure can have: their names, file order, Poser hierarchy and mirror
twins, and the output units."""

from __future__ import annotations

from converter import tables
from converter.units import METRES_PER_UNIT

UNITS = {name: 1.0 / metres for name, metres in METRES_PER_UNIT.items()}  # output units per metre
FINGERS = ("Thumb", "Index", "Mid", "Ring", "Pinky")  # finger names, thumb first
PHALANGES = (1, 2, 3)  # the numbered segments of each finger, from the hand out


def _part_order() -> list[str]:
    """Every part the generator can make, parents before children, in OBJ file order."""
    order = ["hip", "waist", "abdomen", "chest", "neck", "head", "lEye", "rEye"]
    for side in "lr":
        order += [side + "Collar", side + "Shldr", side + "ForeArm", side + "Hand"]
        order += [f"{side}{finger}{k}" for finger in FINGERS for k in PHALANGES]
    for side in "lr":
        order += [side + "Thigh", side + "Shin", side + "Foot", side + "Toe"]
    return order


PART_ORDER = _part_order()


def _poser_parents() -> dict[str, str | None]:
    """The Poser hierarchy of the standard table, restricted to the parts this generator makes."""
    table = tables.poser_parts("1.0")
    parents = {}
    for part in PART_ORDER:
        parent = table[part].parent
        while parent is not None and parent not in PART_ORDER:
            parent = table[parent].parent
        parents[part] = parent
    return parents


POSER_PARENTS = _poser_parents()


def present_parent(part: str, present) -> str | None:
    """Nearest ancestor of ``part`` (Poser hierarchy) that is in ``present``; None for the root."""
    parent = POSER_PARENTS[part]
    while parent is not None and parent not in present:
        parent = POSER_PARENTS[parent]
    return parent


def is_left(name: str) -> bool:
    """Whether ``name`` is a left-side part (``l`` then a capital, as ``lShin``)."""
    return name[0] == "l" and name[1:2].isupper()


def mirror_name(name: str) -> str:
    """The other side's twin of a sided part (``lShin`` <-> ``rShin``); a midline part itself."""
    if name[0] == "l" and name[1:2].isupper():
        return "r" + name[1:]
    if name[0] == "r" and name[1:2].isupper():
        return "l" + name[1:]
    return name


def parts_present(collars: bool, fingers: bool, eyes: bool) -> list[str]:
    """The parts made, in file order, leaving out collars, fingers or eyes when not wanted."""
    out = []
    for part in PART_ORDER:
        if not collars and part[1:] == "Collar":
            continue
        if not fingers and any(part[1:].startswith(finger) for finger in FINGERS):
            continue
        if not eyes and part[1:] == "Eye":
            continue
        out.append(part)
    return out
