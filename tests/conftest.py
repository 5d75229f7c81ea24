"""Shared fixtures: the reference material in ../shared, and the official X3D schemas.

Tests that need ../shared skip when it is absent (a user's fresh clone), and
fail instead under CI=true, so CI can never skip them silently.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POSER2HANIM_SHARED", REPO.parent / "shared"))
SAMPLES = REPO / "samples"


def require_shared(*parts: str) -> Path:
    path = SHARED.joinpath(*parts)
    if not path.exists():
        if os.environ.get("CI") == "true":
            pytest.fail(f"{path} is missing, and CI=true: the shared reference material must be present")
        pytest.skip(f"{path} is absent (the shared reference material sits beside the checkout)")
    return path


def shared_models() -> list[str]:
    models = SHARED / "models"
    if not models.is_dir():
        return ["<no shared models>"]
    return sorted(d.name for d in models.iterdir() if (d / "truth.json").is_file())


def korean_models() -> list[str]:
    """The shared figures made of coarse, unwelded pieces (or the placeholder that makes their tests skip)."""
    return [m for m in shared_models() if "Korean" in m or m.startswith("<")]


def sample_names() -> list[str]:
    return sorted(p.stem for p in SAMPLES.glob("*.obj"))


@pytest.fixture(scope="session")
def xsd33():
    from lxml import etree

    path = require_shared("schemas", "x3d", "x3d-3.3.xsd")
    return etree.XMLSchema(etree.parse(str(path)))


@pytest.fixture(scope="session")
def schema_dir() -> Path:
    return require_shared("schemas", "x3d")


class Figure:
    """A reference figure: its OBJ and its authored joint centres."""

    def __init__(self, obj: Path, truth: Path):
        self.obj = obj
        self.truth = json.loads(truth.read_text())
        self.name = obj.stem

    @property
    def height(self) -> float:
        return self.truth["height"]

    def scored_joints(self) -> dict[str, np.ndarray]:
        skip = set(self.truth.get("skip", []))
        return {p: np.array(c) for p, c in self.truth["joints"].items() if p not in skip}


def shared_figure(name: str) -> Figure:
    folder = require_shared("models", name)
    return Figure(folder / f"{name}.obj", folder / "truth.json")


def sample_figure(name: str) -> Figure:
    return Figure(SAMPLES / f"{name}.obj", SAMPLES / f"{name}.truth.json")


def joint_errors(figure: Figure, skeleton) -> dict[str, float]:
    """Each scored joint's distance to the truth, in % of the figure's height, in the OBJ's units."""
    return {
        part: float(np.linalg.norm(skeleton.joints[part].centre - centre) / figure.height * 100)
        for part, centre in figure.scored_joints().items()
    }
