"""A picture to check a conversion by eye: the figure's silhouette from the front and from its
right side, with the extracted skeleton over it (joints as dots, bones as lines); it needs
matplotlib, an optional extra.

The silhouette is every face of the figure, fan-triangulated with numpy and filled in one
PolyCollection per view, so drawing costs no Python work per vertex or face.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .errors import ConversionError
from .model import Figure, Skeleton
from .pipeline import Result, write_atomically

PREVIEW_SIZE = (1200, 900)  # pixels: two views of a standing figure side by side
INSTALL_HINT = "pip install 'poser2hanim[preview]'"
LOW_CONFIDENCE = 0.5  # joints below this are drawn in another colour, as -v lists them
DPI = 100  # dots per inch of the matplotlib figure: PREVIEW_SIZE / DPI inches
MARGIN = 0.04  # room around the figure in each view, as a share of its height
SILHOUETTE_GREY = "0.78"  # matplotlib's grey level of the filled faces
BONE_COLOUR, BONE_WIDTH = "#1f4e9c", 1.6  # points wide
JOINT_COLOUR, JOINT_SIZE = "#d62728", 22  # a trusted joint's dot; size in points squared
DOUBTFUL_COLOUR, DOUBTFUL_SIZE, DOUBTFUL_EDGE = "#ff9f1c", 30, 0.6  # a joint below LOW_CONFIDENCE, outlined in black

# Each view: (title, the output-frame axis drawn to the right, the axis drawn up).  The front
# view looks at the figure's face (from +Z), so its left (+X) is on the right; the side view
# looks at its right side (from -X), so it faces right.
VIEWS = (("front", 0, 1), ("right side", 2, 1))


def require_matplotlib() -> None:
    """Fail with the one line that says how to get matplotlib, before any work is done."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ConversionError(f"--preview needs matplotlib, an optional extra: {INSTALL_HINT}") from None


def bones(figure: Figure, skeleton: Skeleton) -> np.ndarray:
    """Line segments (B x 2 x 3): each joint to its parent's, and each end site to its joint."""
    joints = skeleton.joints
    pairs = [(joints[p.parent].centre, joints[p.name].centre) for p in figure.parts.values()
             if p.parent is not None and p.name in joints and p.parent in joints]
    pairs += [(joints[s.part].centre, s.position) for s in skeleton.sites if s.part in joints]
    return np.array(pairs, dtype=float).reshape(-1, 2, 3)


def render_preview(result: Result, size: tuple[int, int] = PREVIEW_SIZE, title: str = "") -> bytes:
    """The PNG, ``size`` pixels (width, height)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure as Canvas

    figure, skeleton = result.figure, result.skeleton
    faces = np.concatenate([p.faces for p in figure.parts.values()])
    shell = figure.mesh.vertices[figure.mesh.triangles(faces)]
    lines = bones(figure, skeleton)
    centres = np.array([j.centre for j in skeleton.joints.values()])
    trusted = np.array([j.confidence >= LOW_CONFIDENCE for j in skeleton.joints.values()])
    low, high = figure.mesh.vertices.min(axis=0), figure.mesh.vertices.max(axis=0)
    margin = MARGIN * (high[1] - low[1])

    canvas = Canvas(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI, facecolor="white")
    FigureCanvasAgg(canvas)
    # each view as wide as the figure is along its axis, so that both show it at one scale
    widths = [high[across] - low[across] + 2 * margin for _, across, _ in VIEWS]
    for axes, (name, across, up) in zip(canvas.subplots(1, 2, gridspec_kw={"width_ratios": widths}), VIEWS):
        axis = [across, up]
        axes.add_collection(PolyCollection(shell[:, :, axis], facecolors=SILHOUETTE_GREY, edgecolors="none",
                                           antialiased=False, zorder=1))
        axes.add_collection(LineCollection(lines[:, :, axis], colors=BONE_COLOUR, linewidths=BONE_WIDTH, zorder=2))
        axes.scatter(centres[trusted][:, across], centres[trusted][:, up], s=JOINT_SIZE, c=JOINT_COLOUR, zorder=3)
        axes.scatter(centres[~trusted][:, across], centres[~trusted][:, up], s=DOUBTFUL_SIZE, c=DOUBTFUL_COLOUR,
                     edgecolors="black", linewidths=DOUBTFUL_EDGE, zorder=3)
        axes.set_xlim(low[across] - margin, high[across] + margin)
        axes.set_ylim(low[up] - margin, high[up] + margin)
        axes.set_aspect("equal")
        axes.set_title(name)
        axes.set_axis_off()
    if title:
        canvas.suptitle(title)
    data = io.BytesIO()
    canvas.savefig(data, format="png", dpi=DPI, facecolor="white")
    return data.getvalue()


def write_preview(path: str | Path, result: Result, size: tuple[int, int] = PREVIEW_SIZE, title: str = "") -> None:
    """Write render_preview's PNG to path (a .png name), atomically."""
    if not str(path).lower().endswith(".png"):
        raise ConversionError("a preview file name must end in .png", str(path))
    write_atomically(path, render_preview(result, size, title))
