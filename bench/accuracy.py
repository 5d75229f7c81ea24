"""Joint accuracy: the paper's centre method taken literally against the project's method.

    python bench/accuracy.py [--out bench/accuracy.md] [--csv bench/accuracy.csv] [--quick]

Writes, in this order:

1. leave-one-figure-out (bench/loo.py), the headline: each shared figure scored with every rule
   and tuned constant chosen on the other figures, against the literal method;
2. the robustness suite (bench/robustness.py): how far each variant of every shared figure
   (decimated, subdivided, re-cut, gapped, noisy, reshaped) moves each joint class's median;
3. in-sample: every figure in ../shared/models and samples/, and posed and unwelded variants of
   them, with the rules as shipped, each joint's distance to its authored (or generated) centre in
   % of the figure's height, the median and the worst joint per figure, and pooled over every
   joint of the shared figures' cases, for

  (a) the literal method, implemented here as the reference: r0 = 1 % of the height, doubled
      until the boundary set S is not empty, centre = mean of S;
  (b) the project's method, converter.extract_joints.

Shared figures are posed rigidly about their true joints with the project's own poser; the
synthetic ones are generated in the posture, welded and unwelded. --quick leaves out 1, 2 and the postures.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from scoring import REPO, errors, literal_centres, project_centres, shared_figures  # noqa: E402 (puts the repo on the path)

import loo  # noqa: E402
import robustness  # noqa: E402
from converter.formats import obj  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from support import synthetic  # noqa: E402
from support.variants import POSTURES, posed_figure, skeleton_from, unwelded  # noqa: E402


@dataclasses.dataclass
class Case:
    figure: str
    variant: str
    mesh_figure: object
    truth: dict[str, np.ndarray]
    height: float
    shared: bool = False  # one of ../shared/models, or posed or unwelded from one


def shared_cases(postures: list[str]) -> list[Case]:
    cases = []
    for shared in shared_figures():
        figure, scored = shared.figure, shared.scored_truth()
        cases.append(Case(shared.name, "rest", figure, scored, shared.height, shared=True))
        if _is_welded(figure):
            loose = map_parts(unwelded(figure))
            cases.append(Case(shared.name, "unwelded", loose, scored, shared.height, shared=True))
        skeleton = skeleton_from(shared.truth, shared.truth.get("hip", figure.mesh.vertices.mean(axis=0)), figure)
        for name in postures:
            posed, moved = posed_figure(figure, skeleton, POSTURES[name])
            cases.append(Case(shared.name, name, posed, shared.scored_truth(moved), shared.height, shared=True))
    return cases


def sample_cases(postures: list[str]) -> list[Case]:
    cases = []
    for path in sorted((REPO / "samples").glob("*.obj")):
        truth = json.loads(path.with_suffix(".truth.json").read_text())
        figure = map_parts(obj.read(path))
        centres = {p: np.array(c) for p, c in truth["joints"].items() if p not in truth.get("skip", [])}
        cases.append(Case(path.stem, "rest", figure, centres, truth["height"]))
    for name in postures:
        for welded in (True, False):
            made = synthetic.make_figure(pose=name, welded=welded)
            figure = map_parts(_mesh_of(made))
            centres = {p: np.asarray(c) for p, c in made.joints.items() if p != "hip"}
            cases.append(Case("synthetic", f"{name} {'welded' if welded else 'unwelded'}", figure, centres, made.height))
    return cases


def _mesh_of(made) -> object:
    """A generated figure as the OBJ reader would give it."""
    import tempfile

    with tempfile.NamedTemporaryFile(suffix=".obj") as f:
        synthetic.write_obj(made, f.name)
        return obj.read(f.name)


def _is_welded(figure) -> bool:
    counts = np.bincount(np.concatenate([p.vertices for p in figure.parts.values()]))
    return bool((counts > 1).any())


def run(cases: list[Case]) -> tuple[list[dict], dict[str, list[float]]]:
    """One row per case (median and worst joint of each method), and each method's errors over
    every joint of the shared figures' cases, pooled."""
    rows, pooled = [], {"literal": [], "project": []}
    for case in cases:
        found = {"literal": errors(literal_centres(case.mesh_figure), case.truth, case.height),
                 "project": errors(project_centres(case.mesh_figure), case.truth, case.height)}
        rows.append(row_of(case.figure, case.variant, found))
        if case.shared:
            for method in pooled:
                pooled[method] += found[method].values()
    return rows, pooled


def row_of(figure: str, variant: str, found: dict[str, dict[str, float]]) -> dict:
    """A table row: each method's median, worst joint and its name."""
    row = {"figure": figure, "variant": variant}
    for method, errors_here in found.items():
        # rounded, so that left and right, equal but for the last digits, do not swap places between machines
        rounded = {part: round(error, 6) for part, error in errors_here.items()}
        worst = max(rounded, key=rounded.get)
        row[f"{method} median"] = round(float(np.median(list(rounded.values()))), 6)
        row[f"{method} worst"] = rounded[worst]
        row[f"{method} worst joint"] = worst
    return row


def pooled_summary(pooled: dict[str, list[float]]) -> str:
    """The shared figures' joints of every case together."""
    lines = ["| pooled shared-figure joints | count | median | mean | above 2.5 % | worst |", "|---|---|---|---|---|---|"]
    for method, found in pooled.items():
        e = np.array(found)
        lines.append(f"| {method} | {e.size} | {np.median(e):.3f} | {e.mean():.4f} | {np.mean(e > 2.5):.1%} | {e.max():.2f} |")
    return "\n".join(lines) + "\n"


def markdown(rows: list[dict]) -> str:
    lines = ["| figure | variant | literal median | literal worst | project median | project worst | ratio |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["project median"] / r["literal median"] if r["literal median"] else float("nan")
        lines.append(f"| {r['figure']} | {r['variant']} | {r['literal median']:.2f} | {r['literal worst']:.2f} "
                     f"({r['literal worst joint']}) | {r['project median']:.2f} | {r['project worst']:.2f} "
                     f"({r['project worst joint']}) | {ratio:.2f} |")
    return "\n".join(lines) + "\n"


def generalization() -> tuple[str, list[dict]]:
    """The leave-one-out and robustness sections, and the left-out figures' rows."""
    figures = shared_figures()
    if not figures:
        return "", []
    text, folds = loo.report(figures)
    rows = [row_of(f.figure, "left out", {"literal": f.literal, "project": f.found}) for f in folds]
    moved = robustness.markdown(*robustness.run(figures))
    return ("## Leave one figure out\n\n" + text + "\n## Robustness: how far each variant moves each class's "
            "median (points of the height)\n\n" + moved + "\n"), rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "bench" / "accuracy.md"))
    parser.add_argument("--csv", default=str(REPO / "bench" / "accuracy.csv"))
    parser.add_argument("--quick", action="store_true", help="in-sample rest poses only")
    args = parser.parse_args(argv)
    postures = [] if args.quick else list(POSTURES)
    head, left_out = ("", []) if args.quick else generalization()
    rows, pooled = run(shared_cases(postures) + sample_cases(postures))
    table = head + "## In sample, with the rules as shipped\n\n" + markdown(rows) + "\n" + pooled_summary(pooled)
    print(table)
    Path(args.out).write_text("Joint error in % of the figure's height (median, worst joint).\n\n" + table)
    with open(args.csv, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(left_out + rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
