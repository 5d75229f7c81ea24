"""Hip joint centres from the pelvis's shape, as gait-analysis regressions place them, for
bench/loo.py to measure against the converter's own rules.

The landmarks come from the root part's own surface: the left-right axis is the horizontal
principal axis of its points (signed by the thighs' sides), up is the file's up, forward their
cross product; each anterior superior iliac spine (ASIS) is the front-most point of the upper half
of the part on its side, beyond half the side's reach from the midline; the posterior ones
(PSIS) the hindmost within a quarter of it. PW is the distance between the ASIS, PD from their
middle back to the PSIS' middle; centres are offsets from the ASIS' middle:

- Bell, Pedersen & Brand 1990: 0.19 PW back, 0.30 PW down, 0.36 PW out;
- Harrington et al. 2007: 0.24 PD + 9.9 mm back, 0.30 PW + 10.9 mm down, 0.33 PW + 7.3 mm out.
"""

from __future__ import annotations

import numpy as np

UP = np.array([0.0, 1.0, 0.0])
OUTER = 0.5  # an ASIS lies beyond this fraction of its side's reach from the midline
INNER = 0.25  # the PSIS lie within this fraction of it
MM = 0.001  # metres

# per regression: back = a PW + b PD + c, down = d PW + e, out = f PW + g (lengths in metres)
REGRESSIONS = {
    "bell": dict(back=(0.19, 0.0, 0.0), down=(0.30, 0.0), out=(0.36, 0.0)),
    "harrington": dict(back=(0.0, 0.24, 9.9 * MM), down=(0.30, 10.9 * MM), out=(0.33, 7.3 * MM)),
}


def pelvis_frame(figure) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The root part's left (toward lThigh), up and forward unit axes."""
    points = figure.mesh.vertices[figure.root.vertices]
    level = points - points.mean(axis=0)
    level -= np.outer(level @ UP, UP)
    left = np.linalg.svd(level, full_matrices=False)[2][0]
    left -= (left @ UP) * UP
    left /= np.linalg.norm(left)
    if "lThigh" in figure.parts:
        thigh = figure.mesh.vertices[figure.parts["lThigh"].vertices].mean(axis=0)
        if (thigh - points.mean(axis=0)) @ left < 0:
            left = -left
    return left, UP, np.cross(left, UP)


def landmarks(figure) -> tuple[np.ndarray, float, float, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The ASIS' middle, PW, PD and the frame (left, up, forward)."""
    left, up, forward = frame = pelvis_frame(figure)
    points = figure.mesh.vertices[figure.root.vertices]
    middle = points.mean(axis=0)
    local = (points - middle) @ np.c_[left, up, forward]
    upper = local[:, 1] >= np.median(local[:, 1])
    asis = []
    for side in (1, -1):
        reach = (side * local[:, 0]).max()
        on_side = upper & (side * local[:, 0] >= OUTER * reach)
        asis.append(local[on_side][np.argmax(local[on_side, 2])])
    width = float(np.linalg.norm(asis[0] - asis[1]))
    front = (asis[0] + asis[1]) / 2
    back = upper & (np.abs(local[:, 0]) <= INNER * np.abs(local[:, 0]).max())
    depth = float(front[2] - local[back, 2].min())
    return middle + np.c_[left, up, forward] @ front, width, depth, frame


def regression_centres(figure, name: str, metres_per_unit: float) -> dict[str, np.ndarray]:
    """The thighs' joint centres by the named regression, in the figure's units."""
    origin, width, depth, (left, up, forward) = landmarks(figure)
    unit = 1 / metres_per_unit
    r = REGRESSIONS[name]
    back = r["back"][0] * width + r["back"][1] * depth + r["back"][2] * unit
    down = r["down"][0] * width + r["down"][1] * unit
    out = r["out"][0] * width + r["out"][1] * unit
    return {part: origin - back * forward - down * up + side * out * left
            for part, side in (("lThigh", 1), ("rThigh", -1)) if part in figure.parts}
