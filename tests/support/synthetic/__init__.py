"""Synthetic, human-looking, Poser-named segmented figures with exactly known joints.

A figure is a skeleton of joint centres in adult proportions, with every part a tube swept along
its bone (asymmetric super-ellipse rings, dome caps at free ends) and a loft at each branch point
(hip, chest, hand). The seam between a part and its parent is a planar, centrally symmetric ring
whose centroid is the true joint centre; welded, both parts share its vertices, unwelded each has
its own copy. Eyes are closed spheres about their joint.

Posing rotates each part about its joint (rotation vectors in radians, world frame of the rest
pose, inherited by descendants); rings near a joint blend towards the half-way rotation, so seams
stay closed. The posed figure stands on the floor. Y is up, the figure faces +Z, its left is +X;
with ``up='z'``, (x, y, z) -> (x, -z, y).

Modules: names (parts, hierarchy, units), rings and builder (mesh pieces), sweeps and junctions
(tubes and branch lofts), skeleton, torso, limbs and rest (the rest mesh), posing, figure
(``make_figure``), samples (OBJ and truth writers, the bundled samples). The samples are written
by ``python -m tests.support.synthetic samples/`` from the repository's root.
"""

from .figure import SyntheticFigure, make_figure
from .names import FINGERS, PART_ORDER, POSER_PARENTS, UNITS, present_parent
from .posing import POSES, preset_pose
from .samples import SAMPLES, main, write_obj, write_samples, write_truth

__all__ = [
    "SyntheticFigure", "make_figure", "write_obj", "write_truth", "main",
    "write_samples", "POSER_PARENTS", "PART_ORDER", "POSES", "UNITS",
    "preset_pose", "present_parent", "FINGERS", "SAMPLES",
]
