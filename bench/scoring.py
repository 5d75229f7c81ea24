"""What the accuracy benches share: the shared figures with their authored joints, the paper's
literal centre method as the reference, and each joint's error in % of the height.

Both methods are scored on the same joints: those the figure authors, but for its `skip` list.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))  # the test-support package: figure generators and variants

from converter.extract_joints import DEFAULT_RULES, extract_joints  # noqa: E402
from converter.formats import obj  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from support.robustness import joint_class  # noqa: E402

SHARED = REPO.parent / "shared"
LITERAL_R0 = 0.01  # the paper's r0, as a fraction of the height
METRES_PER_UNIT = {"m": 1.0, "dm": 0.1, "cm": 0.01, "mm": 0.001}


@dataclasses.dataclass
class SharedFigure:
    """A figure of ../shared/models: its parts, every authored centre, those scored, its height."""

    name: str
    figure: object
    truth: dict[str, np.ndarray]  # every authored centre, the root's too
    scored: tuple[str, ...]  # the parts whose joints are scored
    height: float
    metres_per_unit: float = 1.0

    def scored_truth(self, truth: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        truth = self.truth if truth is None else truth
        return {part: truth[part] for part in self.scored}


def shared_figures() -> list[SharedFigure]:
    """Every figure in ../shared/models with a truth.json, by name; none when ../shared is absent."""
    found = []
    models = SHARED / "models"
    for folder in sorted(models.iterdir()) if models.is_dir() else []:
        truth_file = folder / "truth.json"
        if not truth_file.exists():
            continue
        truth = json.loads(truth_file.read_text())
        figure = map_parts(obj.read(folder / f"{folder.name}.obj"))
        skip = set(truth.get("skip", []))
        centres = {part: np.array(c, float) for part, c in truth["joints"].items()}
        scored = tuple(part for part in centres if part not in skip and part in figure.parts)
        found.append(SharedFigure(folder.name, figure, centres, scored, float(truth["height"]),
                                  METRES_PER_UNIT[truth.get("units", "m")]))
    return found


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
        r = LITERAL_R0 * height
        while True:
            near_child = child[trees[part.parent].query(vertices[child], distance_upper_bound=r)[0] < r]
            near_parent = parent[trees[part.name].query(vertices[parent], distance_upper_bound=r)[0] < r]
            boundary = np.union1d(near_child, near_parent)
            if len(boundary):
                break
            r *= 2
        centres[part.name] = vertices[boundary].mean(axis=0)
    return centres


def project_centres(figure, rules=DEFAULT_RULES) -> dict[str, np.ndarray]:
    """converter.extract_joints's centres, by part."""
    return {name: joint.centre for name, joint in extract_joints(figure, rules=rules).joints.items()}


def errors(centres: dict[str, np.ndarray], truth: dict[str, np.ndarray], height: float) -> dict[str, float]:
    """Each truth joint's distance from its found centre, in % of the height (inf where none was found)."""
    return {part: float(np.linalg.norm(centres[part] - c) / height * 100) if part in centres else float("inf")
            for part, c in truth.items()}


def by_class(found: dict[str, float]) -> dict[str, list[float]]:
    """The errors grouped by joint class (the part's name without its side)."""
    grouped: dict[str, list[float]] = {}
    for part, error in found.items():
        grouped.setdefault(joint_class(part), []).append(error)
    return grouped


def emit(text: str, out: str | None = None) -> None:
    """Print a bench's tables, and write them to out where given."""
    print(text)
    if out:
        Path(out).write_text(text)
