"""How far from its up axis a figure's feet-to-head direction leans, and how far its head is from
its feet, on the samples and the shared figures, standing and in the test postures: the evidence
for units.UP_CONE and units.MIN_REACH (bench/ACCURACY.md, "Up axis, units and parts").

    python bench/up_axis.py
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POSER2HANIM_SHARED", REPO.parent / "shared"))
sys.path[:0] = [str(REPO), str(REPO / "tests")]

from converter.extract_joints import extract_joints  # noqa: E402
from converter.formats import obj  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from converter.units import feet_to_head, standing_axis, to_metres  # noqa: E402
from support.variants import POSTURES, posed_figure  # noqa: E402


def lean_and_reach(figure) -> tuple[float, float]:
    """Degrees from the nearest axis, and the head-to-feet distance over the largest extent."""
    _, angle = standing_axis(feet_to_head(figure))
    vertices = figure.mesh.vertices
    centre = lambda name: vertices[figure.parts[name].vertices].mean(axis=0)  # noqa: E731
    reach = np.linalg.norm(centre("head") - (centre("lFoot") + centre("rFoot")) / 2)
    return float(np.degrees(angle)), float(reach / np.ptp(vertices, axis=0).max())


def main() -> None:
    figures = sorted((REPO / "samples").glob("*.obj")) + sorted(SHARED.glob("models/*/*.obj"))
    print("| figure | " + " | ".join(["standing", *POSTURES]) + " |")
    print("|---" * (len(POSTURES) + 2) + "|")
    for path in figures:
        figure = to_metres(map_parts(obj.read(path)), "auto", "y")
        skeleton = extract_joints(figure)
        cells = [lean_and_reach(figure)] + [lean_and_reach(posed_figure(figure, skeleton, p)[0]) for p in POSTURES.values()]
        print(f"| {path.stem} | " + " | ".join(f"{lean:.1f} deg, {reach:.2f}" for lean, reach in cells) + " |")


if __name__ == "__main__":
    main()
