"""Motion capture: the time to read and retarget 1,000 frames against reading them with numpy's
loadtxt in the same process, the output's size with and without key reduction, and each shared
figure's direction errors, travel and ground against both shared clips (bench/MOTION.md).

    python bench/motion.py [--figures N] [--repeat K]
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POSER2HANIM_SHARED", REPO.parent / "shared"))
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))  # the tests' own player (support/mocap_check.py)

from converter.animate import MocapSettings, motion_from_bvh  # noqa: E402
from converter.formats import bvh  # noqa: E402
from converter.pipeline import Options, build, convert  # noqa: E402
from support.mocap_check import measure, play, read_bvh, stances  # noqa: E402

FRAMES = 1000
CLIPS = ("131_01", "131_02")


def clip_of(frames: int, folder: Path) -> Path:
    """The first frames of 131_02 (1,247 frames at 120 fps) as a clip of their own."""
    lines = (SHARED / "motions" / "131_02.bvh").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Frame Time")) + 1
    lines[start - 2] = f"Frames: {frames}"
    path = folder / f"clip{frames}.bvh"
    path.write_text("\n".join(lines[:start + frames]) + "\n")
    return path


def best_of(repeat: int, job) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        job()
        times.append(time.perf_counter() - start)
    return min(times)


def timing(folder: Path, repeat: int) -> None:
    path = clip_of(FRAMES, folder)
    text = path.read_text()
    start = text.index("Frame Time")
    data = text[text.index("\n", start) + 1:]
    humanoid = build(REPO / "samples" / "welded.obj", Options(animation="none")).humanoid
    baseline = best_of(repeat, lambda: np.loadtxt(io.StringIO(data)))
    read = best_of(repeat, lambda: bvh.read(path))
    retarget = best_of(repeat, lambda: motion_from_bvh(humanoid, path, MocapSettings()))
    print(f"| {FRAMES} frames x 96 channels | loadtxt of the frames {baseline * 1000:.0f} ms | bvh.read "
          f"{read * 1000:.0f} ms ({read / baseline:.2f}x) | read and retarget onto welded.obj {retarget * 1000:.0f} ms "
          f"({retarget / baseline:.2f}x) |")


def sizes(folder: Path) -> None:
    clip = SHARED / "motions" / "131_01.bvh"
    print("\n| figure | encoding | keys kept (rotations / root) | size | every frame | ratio |")
    print("|---|---|---|---|---|---|")
    for figure in (REPO / "samples" / "welded.obj", SHARED / "models" / "makehuman" / "makehuman.obj"):
        for suffix, extra in ((".x3d", {}), (".x3dv", {}), (".x3dj", {}), (".x3d", {"x3d_version": "4.0", "motion_node": "hanim-motion"})):
            reduced, full = folder / f"reduced{suffix}", folder / f"full{suffix}"
            result = convert(figure, reduced, Options(animation=str(clip), **extra))
            convert(figure, full, Options(animation=str(clip), key_tolerance=0.0, **extra))
            kept = sum(len(i.key) for i in result.motion.interpolators)
            root = sum(len(t.key) for t in result.motion.translations)
            name = suffix[1:] + (" HAnimMotion" if extra else "")
            a, b = reduced.stat().st_size, full.stat().st_size
            print(f"| {figure.stem} | {name} | {kept} / {root} | {a / 1e6:.2f} MB | {b / 1e6:.2f} MB | {a / b:.2f} |")


def accuracy(folder: Path, figures: int) -> None:
    models = sorted(d for d in (SHARED / "models").iterdir() if (d / "truth.json").is_file())[:figures]
    print("\n| figure | clip | median / 95th pct direction error (deg) | travel ratio | lowest point (% height) | "
          "planted point's slide (% leg) | lowest when planted (% height) | keys (rotations / root) |")
    print("|---|---|---|---|---|---|---|---|")
    for model in models:
        for clip in CLIPS:
            source = SHARED / "motions" / f"{clip}.bvh"
            target = folder / f"{model.name}.{clip}.x3d"
            result = convert(model / f"{model.name}.obj", target, Options(animation=str(source)))
            played, raw = play(target), read_bvh(source)
            m, s = measure(played, raw), stances(played, raw)
            errors = m.all_errors
            slide = max(max(v) for v in s.slides.values())
            kept = sum(len(i.key) for i in result.motion.interpolators)
            print(f"| {model.name} | {clip} | {np.median(errors):.2f} / {np.percentile(errors, 95):.2f} | "
                  f"{m.travel[0] / m.travel[1]:.3f} | {m.lowest.min() * 100:.2f} | {slide * 100:.2f} | "
                  f"{s.lowest.min() * 100:.2f} to {s.lowest.max() * 100:.2f} | {kept} / {len(result.motion.translations[0].key)} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figures", type=int, default=99, help="how many shared figures the accuracy table takes")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each timing, the best kept")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        timing(Path(folder), args.repeat)
        sizes(Path(folder))
        accuracy(Path(folder), args.figures)


if __name__ == "__main__":
    main()
