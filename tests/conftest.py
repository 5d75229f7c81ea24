"""Shared fixtures: the reference material in ../shared, and the official X3D schemas; and the
markers browser and shared, gltf (with browser) for the tests in glTF's tools, and slow for the
tests run on every shared figure (pyproject.toml).

Tests that need ../shared skip when it is absent (a user's fresh clone), all with one reason
summed up in one line, and fail instead under CI=true, so CI can never skip them silently.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POSER2HANIM_SHARED", REPO.parent / "shared"))
SAMPLES = REPO / "samples"
SHARED_ABSENT = f"{SHARED} is absent: the shared reference material (real figures, X3D schemas) sits beside the checkout"

PLACEHOLDER = "<no shared models>"  # shared_models() without ../shared: its tests skip
BROWSER_FIXTURES = {"browsers", "browsers_present"}  # test_browser.py's: Castle Game Engine, X_ITE in Chromium
GLTF_FIXTURES = {"tools", "gltf_tools"}  # test_gltf_tools.py's: the glTF-Validator, three.js and Blender
SHARED_FIXTURES = {"xsd33", "schema_dir"}
USES_SHARED = re.compile(r"require_shared|shared_figure|shared_models|korean_models|\bSHARED\b|[\"']shared[\"']")


def require_shared(*parts: str) -> Path:
    """The path in ../shared; a skip when ../shared is absent, a failure under CI=true."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        if os.environ.get("CI") == "true":
            pytest.fail(f"{path} is missing, and CI=true: the shared reference material must be present")
        pytest.skip(SHARED_ABSENT if not SHARED.exists() else f"{path} is absent from the shared reference material")
    return path


def shared_models() -> list[str]:
    models = SHARED / "models"
    if not models.is_dir():
        return [PLACEHOLDER]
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


def pytest_collection_modifyitems(config, items):
    """Mark browser tests (by their fixtures), tests of ../shared (fixtures, parameters, source), and
    as slow a test parametrized over the shared figures, run on each one (a parameter that is a
    figure's name, or starts with it and a dash); other slow tests mark themselves."""
    for item in items:
        names = set(item.fixturenames)
        if names & BROWSER_FIXTURES:
            item.add_marker(pytest.mark.browser)
        if names & GLTF_FIXTURES:  # external tools, like the browsers: out of the quick loop with them
            item.add_marker(pytest.mark.gltf)
            item.add_marker(pytest.mark.browser)
        over_shared_figures = any(value.split("-", 1)[0] in _shared_names() for value in _parameters(item))
        if over_shared_figures or names & SHARED_FIXTURES or _mentions_shared(item):
            item.add_marker(pytest.mark.shared)
        if over_shared_figures:
            item.add_marker(pytest.mark.slow)


def _parameters(item) -> set[str]:
    """The test's string parameters."""
    callspec = getattr(item, "callspec", None)
    return {value for value in callspec.params.values() if isinstance(value, str)} if callspec else set()


def _mentions_shared(item) -> bool:
    if "shared" in _parameters(item):
        return True
    functions = [getattr(item, "function", None)]
    functions += [d.func for defs in item._fixtureinfo.name2fixturedefs.values() for d in defs]
    return any(USES_SHARED.search(_source(f)) for f in functions if f is not None)


@functools.lru_cache(maxsize=1)
def _shared_names() -> frozenset[str]:
    return frozenset(shared_models()) | {PLACEHOLDER}


@functools.lru_cache(maxsize=None)
def _source(function) -> str:
    try:
        return inspect.getsource(function)
    except (OSError, TypeError):
        return ""


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_terminal_summary(terminalreporter):
    """-ra's skips for an absent ../shared as one line: how many, and why."""
    skipped = terminalreporter.stats.get("skipped", [])
    absent = [r for r in skipped if isinstance(r.longrepr, tuple) and r.longrepr[2].endswith(SHARED_ABSENT)]
    terminalreporter.stats["skipped"] = [r for r in skipped if r not in absent]
    try:
        return (yield)
    finally:
        terminalreporter.stats["skipped"] = skipped
        if absent:
            terminalreporter.write_line(f"SKIPPED {len(absent)} tests: {SHARED_ABSENT} "
                                        "(set POSER2HANIM_SHARED to its folder; CI=true fails instead)")
