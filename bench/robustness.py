"""The robustness suite: every shared figure cut, sampled and shaped otherwise, and how far each
variant moves each joint class's median error (in points of the height) from the figure as it is.

    python bench/robustness.py [--out FILE]

The variants are tests/support/robustness.py's; a reshaped figure's authored joints move with it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

import numpy as np

from scoring import SharedFigure, by_class, emit, errors, project_centres, shared_figures  # noqa: E402 (puts the repo on the path)

from converter.extract_joints import DEFAULT_RULES  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from support import robustness as rb  # noqa: E402

GOAL = 0.3  # no variant may move a class's median by more than this many points of the height
Variant = Callable[[SharedFigure], tuple[object, dict, float]]  # -> figure, truth, height


def _same_truth(make) -> Variant:
    return lambda shared: (map_parts(make(shared.figure)), shared.truth, shared.height)


def _reshape(name: str) -> Variant:
    def make(shared: SharedFigure):
        mesh, truth, ratio = rb.reshaped(shared.figure, shared.truth, name)
        return map_parts(mesh), truth, shared.height * ratio
    return make


VARIANTS: dict[str, Variant] = {
    "decimated 30 %": _same_truth(lambda f: rb.decimated(f, 0.3)),
    "decimated 10 %": _same_truth(lambda f: rb.decimated(f, 0.1)),
    "subdivided": _same_truth(rb.subdivided),
    "re-cut toward parent": _same_truth(lambda f: rb.recut(f, "parent")),
    "re-cut toward child": _same_truth(lambda f: rb.recut(f, "child")),
    "gaps": _same_truth(rb.gapped),
    "noise 0.1 %": _same_truth(rb.noisy),
    **{shape: _reshape(shape) for shape in rb.SHAPES},
}


def class_errors(figures: list[SharedFigure], variant: Variant | None, rules=DEFAULT_RULES) -> dict[str, list[float]]:
    """Every scored joint's error, by class, pooled over the figures (as they are when variant is None)."""
    pooled: dict[str, list[float]] = {}
    for shared in figures:
        figure, truth, height = (shared.figure, shared.truth, shared.height) if variant is None else variant(shared)
        scored = {p: truth[p] for p in shared.scored if p in figure.parts}
        for cls, found in by_class(errors(project_centres(figure, rules), scored, height)).items():
            pooled.setdefault(cls, []).extend(found)
    return pooled


def run(figures: list[SharedFigure], rules=DEFAULT_RULES, names=None) -> tuple[dict, dict[str, dict]]:
    """The figures' class errors as they are, and each variant's."""
    base = class_errors(figures, None, rules)
    return base, {name: class_errors(figures, VARIANTS[name], rules) for name in names or VARIANTS}


def markdown(base: dict, moved: dict[str, dict]) -> str:
    """One row per variant: each class's median move, the largest move, and the worst joint against the base's."""
    classes = sorted(base, key=lambda c: -len(base[c]))
    head = "| variant | " + " | ".join(classes) + " | largest move | worst joint |"
    lines = [head, "|" + "---|" * (len(classes) + 3)]
    lines.append("| as they are (median %) | " + " | ".join(f"{np.median(base[c]):.2f}" for c in classes)
                 + f" | | {max(max(v) for v in base.values()):.2f} |")
    for name, found in moved.items():
        shifts = [np.median(found[c]) - np.median(base[c]) if c in found else np.nan for c in classes]
        largest = np.nanmax(np.abs(shifts))
        cells = [f"**{s:+.2f}**" if abs(s) > GOAL else f"{s:+.2f}" for s in shifts]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {largest:.2f} | {max(max(v) for v in found.values()):.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out")
    parser.add_argument("--variant", action="append", choices=list(VARIANTS))
    args = parser.parse_args(argv)
    table = markdown(*run(shared_figures(), names=args.variant))
    emit(table, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
