"""Joint accuracy: the paper's centre method taken literally against the project's method.

    python bench/accuracy.py [--out bench/accuracy.md] [--csv bench/accuracy.csv] [--quick]

For every figure in ../shared/models and samples/, and for posed and unwelded variants of them,
each joint's distance to its authored (or generated) centre in % of the figure's height: the
median and the worst joint per figure, and pooled over every joint of the shared figures'
cases, for

  (a) the literal method, implemented here as the reference: r0 = 1 % of the height, doubled
      until the boundary set S is not empty, centre = mean of S;
  (b) the project's method, converter.extract_joints.

Shared figures are posed rigidly about their true joints with the project's own poser; the
synthetic ones are generated in the posture, welded and unwelded.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))  # the test-support package: figure generators

from converter.extract_joints import extract_joints  # noqa: E402
from converter.formats import obj  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from support import synthetic  # noqa: E402
from support.variants import POSTURES, posed_figure, skeleton_from, unwelded  # noqa: E402

SHARED = REPO.parent / "shared"


@dataclasses.dataclass
class Case:
    figure: str
    variant: str
    mesh_figure: object
    truth: dict[str, np.ndarray]
    height: float
    shared: bool = False  # one of ../shared/models, or posed or unwelded from one


def literal_centres(figure) -> dict[str, np.ndarray]:
    """The paper's method to the letter: S = child vertices within r of the parent, and parent
    vertices within r of the child; r = 1 % of the height, doubled until S is not empty."""
    vertices = figure.mesh.vertices
    height = float(np.ptp(vertices[:, 1]))
    trees = {name: cKDTree(vertices[part.vertices]) for name, part in figure.parts.items()}
    centres = {}
    for part in figure.parts.values():
        if part.parent is None:
            continue
        child, parent = figure.parts[part.name].vertices, figure.parts[part.parent].vertices
        r = 0.01 * height
        while True:
            near_child = child[trees[part.parent].query(vertices[child], distance_upper_bound=r)[0] < r]
            near_parent = parent[trees[part.name].query(vertices[parent], distance_upper_bound=r)[0] < r]
            boundary = np.union1d(near_child, near_parent)
            if len(boundary):
                break
            r *= 2
        centres[part.name] = vertices[boundary].mean(axis=0)
    return centres


def project_centres(figure) -> dict[str, np.ndarray]:
    skeleton = extract_joints(figure)
    return {name: joint.centre for name, joint in skeleton.joints.items()}


def errors(centres: dict[str, np.ndarray], case: Case) -> dict[str, float]:
    return {part: float(np.linalg.norm(centres[part] - truth) / case.height * 100) for part, truth in case.truth.items()}


def shared_cases(postures: list[str]) -> list[Case]:
    cases = []
    for folder in sorted((SHARED / "models").iterdir()) if (SHARED / "models").is_dir() else []:
        truth_file = folder / "truth.json"
        if not truth_file.exists():
            continue
        truth = json.loads(truth_file.read_text())
        figure = map_parts(obj.read(folder / f"{folder.name}.obj"))
        skip = set(truth.get("skip", []))
        centres = {p: np.array(c) for p, c in truth["joints"].items()}
        scored = lambda c: {p: v for p, v in c.items() if p not in skip and p in figure.parts}  # noqa: E731
        cases.append(Case(folder.name, "rest", figure, scored(centres), truth["height"], shared=True))
        if _is_welded(figure):
            loose = map_parts(unwelded(figure))
            cases.append(Case(folder.name, "unwelded", loose, scored(centres), truth["height"], shared=True))
        skeleton = skeleton_from(centres, centres.get("hip", figure.mesh.vertices.mean(axis=0)), figure)
        for name in postures:
            posed, moved = posed_figure(figure, skeleton, POSTURES[name])
            cases.append(Case(folder.name, name, posed, scored(moved), truth["height"], shared=True))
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
        row = {"figure": case.figure, "variant": case.variant}
        for method, centres in (("literal", literal_centres(case.mesh_figure)), ("project", project_centres(case.mesh_figure))):
            # rounded, so that left and right, equal but for the last digits, do not swap places between machines
            found = {part: round(error, 6) for part, error in errors(centres, case).items()}
            worst = max(found, key=found.get)
            row[f"{method} median"] = round(float(np.median(list(found.values()))), 6)
            row[f"{method} worst"] = found[worst]
            row[f"{method} worst joint"] = worst
            if case.shared:
                pooled[method] += found.values()
        rows.append(row)
    return rows, pooled


def pooled_summary(pooled: dict[str, list[float]]) -> str:
    """The shared figures' joints of every case together, the figure the method's changes are judged by."""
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "bench" / "accuracy.md"))
    parser.add_argument("--csv", default=str(REPO / "bench" / "accuracy.csv"))
    parser.add_argument("--quick", action="store_true", help="rest poses only")
    args = parser.parse_args(argv)
    postures = [] if args.quick else list(POSTURES)
    rows, pooled = run(shared_cases(postures) + sample_cases(postures))
    table = markdown(rows) + "\n" + pooled_summary(pooled)
    print(table)
    Path(args.out).write_text("Joint error in % of the figure's height (median, worst joint).\n\n" + table)
    with open(args.csv, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
