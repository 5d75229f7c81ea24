"""Rest poses from random human postures: every joint of a figure turned at once within the
ranges of motion of schemas/joint-ranges.tsv, rigidly about its authored joints, then re-posed
with --rest-pose hanim and tpose; the rest skeleton must return to the unposed figure's."""

from __future__ import annotations

import functools
import json

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from conftest import SAMPLES, korean_models, require_shared
from converter.extract_joints import extract_joints
from converter.formats import obj
from converter.map_parts import map_parts
from converter.rest_pose import place
from support.robustness import decimated
from support.variants import authored_pivots, posed_by, range_rows, ranged_posture

# The bound, in % of the height, relative to the root. The goal is 1 %, which random postures do
# not yet meet: the joint rules' own errors swing with the limbs. The tests assert the bound their
# derandomized postures reach today (the worst, 6.25 %, a Korean figure's hand under tpose), so
# that a change for the worse fails; bench/rest_postures.py measures every shared figure
# (bench/ACCURACY.md, "Rest pose").
REACHED = 6.5
QUICK_EXAMPLES = 2  # derandomized postures per figure
LOW_POLYGON = 0.1  # MakeHuman decimated to this fraction of its faces: a low-polygon figure


@functools.lru_cache(maxsize=None)
def reference(name: str):
    """(figure, authored skeleton, height, unposed rest skeletons by rest pose) of a named figure:
    a shared one, a sample, or 'makehuman@FRACTION', MakeHuman decimated."""
    base, _, fraction = name.partition("@")
    if (SAMPLES / f"{base}.obj").is_file():
        path, truth = SAMPLES / f"{base}.obj", SAMPLES / f"{base}.truth.json"
    else:
        path = require_shared("models", base, f"{base}.obj")
        truth = path.parent / "truth.json"
    figure = map_parts(obj.read(path))
    if fraction:
        figure = map_parts(decimated(figure, float(fraction)))
    authored = json.loads(truth.read_text())
    about = authored_pivots(figure, authored)
    return figure, about, authored["height"], {pose: rest_skeleton(figure, pose) for pose in ("hanim", "tpose")}


def rest_skeleton(figure, rest_pose: str) -> dict[str, np.ndarray]:
    """Joint centres (by part) of the recovered rest pose, relative to the root joint."""
    placed, skeleton = place(figure, extract_joints(figure), rest_pose)
    root = skeleton.joints[next(iter(placed.parts))].centre
    return {part: joint.centre - root for part, joint in skeleton.joints.items()}


def worst_gaps(name: str, fractions: list[float]) -> dict[str, tuple[str, float]]:
    """Per rest pose, the joint furthest from the unposed figure's rest skeleton (% of the height)
    after posing the figure by the ranges' fractions (0 least, 1 most) and re-posing it."""
    figure, about, height, unposed = reference(name)
    rows = range_rows(figure)
    angles = [r.least + f * (r.most - r.least) for r, f in zip(rows, fractions)]
    posed, _ = posed_by(figure, about, ranged_posture(figure, about, angles))
    worst = {}
    for pose, rest in unposed.items():
        again = rest_skeleton(posed, pose)
        gaps = {part: float(np.linalg.norm(again[part] - rest[part])) / height * 100 for part in rest}
        part = max(gaps, key=gaps.get)
        worst[pose] = (part, gaps[part])
    return worst


def postures(name: str):
    """A posture of the named figure: one fraction of its range per row of joint-ranges.tsv."""
    return st.lists(st.floats(0.0, 1.0), min_size=len(range_rows(reference(name)[0])),
                    max_size=len(range_rows(reference(name)[0])))


def check(name: str, fractions: list[float], bound: float) -> None:
    for pose, (part, gap) in worst_gaps(name, fractions).items():
        assert gap < bound, f"{name} --rest-pose {pose}: {part} {gap:.2f} % of the height"


QUICK = settings(max_examples=QUICK_EXAMPLES, derandomize=True, deadline=None, database=None,
                 phases=(Phase.generate,), suppress_health_check=list(HealthCheck))


def test_random_postures_of_a_sample_come_back_to_rest():
    given(postures("welded"))(QUICK(lambda fractions: check("welded", fractions, REACHED)))()


def test_random_postures_of_a_korean_figure_come_back_to_rest():
    """One coarse, unwelded shared figure in the quick loop."""
    require_shared("models")  # a skip without ../shared, a failure under CI=true
    name = korean_models()[0]
    given(postures(name))(QUICK(lambda fractions: check(name, fractions, REACHED)))()
