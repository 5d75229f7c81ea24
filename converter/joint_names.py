"""Joint and part names as people type them, checked against an H-Anim edition's table and the
figure at hand: a wrong one is told the other edition's name for it, or a close spelling.
"""

from __future__ import annotations

import difflib
from typing import Iterable

from . import tables

CLOSE = 0.75  # difflib's similarity from which a known name is offered as "did you mean": a letter or two off
EDITIONS = {"1.0": "H-Anim 1.0 (--x3d-version 3.3)", "2.0": "HAnim 2.0 (--x3d-version 4.0)"}


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """'; did you mean X?' for the known name closest to name, or ''."""
    close = difflib.get_close_matches(str(name), sorted(set(known)), n=1, cutoff=CLOSE)
    return f"; did you mean {close[0]}?" if close else ""


def in_edition(name: str, version: str) -> str | None:
    """The edition's name for a joint that the other edition names ``name``, or None."""
    two_to_one = tables.hanim_1_equivalents()
    if version == "1.0":
        return two_to_one.get(name)
    return {one: two for two, one in two_to_one.items()}.get(name)


def joint_hint(name: str, version: str, known: Iterable[str] = ()) -> str:
    """What to say of a name that is no joint of the edition: its name there, or a close spelling."""
    renamed = in_edition(name, version)
    if renamed is not None:
        return f"; the {EDITIONS[version].split(' (')[0]} name is {renamed}"
    return did_you_mean(name, [*tables.standard(version).joints, *known])


def figure_joint(key: str, version: str, joints: Iterable[str], parts: dict[str, str]) -> tuple[str | None, str]:
    """The joint a key names (an H-Anim joint, or a Poser part of the figure: part -> joint), or
    None and the one-line reason it names none of this figure's."""
    joints = list(joints)
    if key in joints:
        return key, ""
    if key in parts:
        return parts[key], ""
    renamed = in_edition(key, version)
    if renamed is not None:
        return None, (f"{key!r} is not a joint in {EDITIONS[version]}: its name there is {renamed}")
    if key in tables.standard(version).joints:
        return None, f"{key!r} is an H-Anim {version} joint, but this figure has no {key} (no part of it maps to it)"
    return None, f"{key!r} is no joint or part of this figure{did_you_mean(key, [*joints, *parts])}"
