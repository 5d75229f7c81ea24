"""The salute's code speaks H-Anim 1.0 joint names: humanoids and motions renamed to and from them."""

from __future__ import annotations

import dataclasses

from .. import tables
from ..model import Humanoid, Motion, Segment

SALUTE_JOINTS = ("r_shoulder", "r_elbow", "r_wrist", "skullbase")  # the joints the salute needs


def can_salute(humanoid: Humanoid) -> bool:
    """Whether the humanoid has every joint the salute needs, under either edition's names."""
    names = {j.name for j in in_hanim_1_names(humanoid).joints}
    return all(n in names for n in SALUTE_JOINTS)


def in_hanim_1_names(humanoid: Humanoid) -> Humanoid:
    """The humanoid with HAnim 2.0 joint and end-site names turned into their H-Anim 1.0
    equivalents (r_radiocarpal is r_wrist, r_carpal_distal_phalanx_2_tip r_index_distal_tip); an
    H-Anim 1.0 humanoid unchanged."""
    if humanoid.version == "1.0":
        return humanoid
    rename = lambda name: tables.hanim_1_equivalents().get(name, name)  # noqa: E731
    joints = [dataclasses.replace(j, name=rename(j.name), parent=j.parent and rename(j.parent),
                                  children=[rename(c) for c in j.children], segment=_with_1_0_sites(j.segment))
              for j in humanoid.joints]
    return dataclasses.replace(humanoid, joints=joints)


def _with_1_0_sites(segment: Segment | None) -> Segment | None:
    if segment is None or not segment.sites:
        return segment
    sites = tables.hanim_1_site_equivalents()
    return dataclasses.replace(segment, sites=[dataclasses.replace(s, name=sites.get(s.name, s.name))
                                               for s in segment.sites])


def in_names_of(humanoid: Humanoid, motion: Motion) -> Motion:
    """A motion on H-Anim 1.0 names, with the joints named as in the humanoid's edition."""
    if humanoid.version == "1.0":
        return motion
    return _renamed(motion, {one: two for two, one in tables.hanim_1_equivalents().items()})


def in_hanim_1_names_of(humanoid: Humanoid, motion: Motion) -> Motion:
    """A motion on the humanoid's joint names, with the joints named as in H-Anim 1.0."""
    if humanoid.version == "1.0":
        return motion
    return _renamed(motion, tables.hanim_1_equivalents())


def _renamed(motion: Motion, names: dict[str, str]) -> Motion:
    return dataclasses.replace(motion, interpolators=[
        dataclasses.replace(i, joint=names.get(i.joint, i.joint)) for i in motion.interpolators])
