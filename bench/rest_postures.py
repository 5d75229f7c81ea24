"""Rest poses from random human postures: each shared figure (and MakeHuman at a tenth of its
faces, and the unwelded sample) posed with every joint of schemas/joint-ranges.tsv turned at once
within its range, about its authored joints, then re-posed with --rest-pose hanim and tpose; the
worst joint's distance from the unposed figure's rest skeleton, in % of the height, relative to
the root (tests/test_rest_postures.py's measure, derandomized, so every run draws the same postures).

    python bench/rest_postures.py [--postures N] [FIGURE ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests")]

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402

import test_rest_postures as measure  # noqa: E402
from conftest import shared_models  # noqa: E402


def worst_per_posture(name: str, postures: int) -> list[dict]:
    """For each of the figure's derandomized postures: {rest pose: (part, % of the height)}."""
    found = []
    drawn = settings(max_examples=postures, derandomize=True, deadline=None, database=None,
                     phases=(Phase.generate,), suppress_health_check=list(HealthCheck))
    given(measure.postures(name))(drawn(lambda fractions: found.append(measure.worst_gaps(name, fractions))))()
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--postures", type=int, default=3, help="random postures per figure")
    parser.add_argument("figures", nargs="*", help="figures (default: the shared ones, makehuman@0.1, unwelded)")
    args = parser.parse_args()
    names = args.figures or shared_models() + [f"makehuman@{measure.LOW_POLYGON}", "unwelded"]
    print("| figure | posture | hanim: worst joint, % | tpose: worst joint, % |")
    print("|---|---|---|---|")
    for name in names:
        for k, worst in enumerate(worst_per_posture(name, args.postures), 1):
            cells = [f"{worst[pose][0]} {worst[pose][1]:.2f}" for pose in ("hanim", "tpose")]
            print(f"| {name} | {k} | {cells[0]} | {cells[1]} |", flush=True)


if __name__ == "__main__":
    main()
