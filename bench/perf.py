"""Throughput: big figures converted end to end, stage by stage, against trimesh.load.

    python bench/perf.py [--sizes 100k,870k,3.5M] [--rounds 3] [--keep DIR]

The big figures are the MakeHuman figure of ../shared/models with every part subdivided
(trimesh.remesh.subdivide; the seams stay welded), written as Poser-named OBJ. For each size:

- whole process: `poser2hanim BIG.obj OUT.x3d --schema ...` (validation against the official
  XSD included) and `python -c "trimesh.load(BIG.obj, process=False, force='mesh')"`, run
  alternately, each in a fresh process; wall time and peak RSS, and their ratios;
- stage by stage, in this process: wall time and the peak RSS reached by the end of each stage;
  and the glTF encoding of the same humanoid (glb), outside the total.

These machines are noisy: only the ratios within one run mean much.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import trimesh

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from converter import formats, runtime  # noqa: E402
from converter.animate import animate  # noqa: E402
from converter.build_humanoid import build_humanoid  # noqa: E402
from converter.extract_joints import extract_joints  # noqa: E402
from converter.formats import obj  # noqa: E402
from converter.map_parts import map_parts  # noqa: E402
from converter.model import Mesh  # noqa: E402
from converter.rest_pose import place  # noqa: E402
from converter.units import to_metres  # noqa: E402
from converter.validate import load_schema, validate  # noqa: E402
from converter.scene import ELEMENTS, x3d_document as write_x3d  # noqa: E402

SHARED = REPO.parent / "shared"
SCHEMAS = SHARED / "schemas" / "x3d"
# size label -> (subdivisions of every part, parts subdivided once more)
SIZES = {"13k": (0, ()), "100k": (1, ("head",)), "870k": (3, ()), "3.5M": (4, ())}


def big_figure(label: str, folder: Path) -> Path:
    """The MakeHuman figure, triangulated and subdivided part by part, as an OBJ file."""
    path = folder / f"makehuman-{label}.obj"
    if path.exists():
        return path
    mesh = obj.read(SHARED / "models" / "makehuman" / "makehuman.obj")
    vertices, faces, groups = _triangles(mesh)
    levels, more = SIZES[label]
    for _ in range(levels):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
        groups = np.repeat(groups, 4)
    if more:
        chosen = np.isin(groups, [i for i, g in enumerate(mesh.group_names) if g[0] in more])
        vertices, faces = trimesh.remesh.subdivide(vertices, faces, face_index=np.flatnonzero(chosen))
        groups = np.r_[groups[~chosen], np.repeat(groups[chosen], 4)]
    order = np.argsort(groups, kind="stable")
    out = Mesh(str(path), vertices, np.arange(0, 3 * len(faces) + 1, 3), faces[order].ravel().astype(np.int32),
               groups[order].astype(np.int32), mesh.group_names, mesh.group_lines)
    path.write_bytes(obj.mesh_bytes(out))
    return path


def _triangles(mesh: Mesh):
    sizes = mesh.face_sizes()
    fan = np.repeat(np.arange(mesh.face_count), sizes - 2)
    offset = np.arange(int((sizes - 2).sum())) - np.repeat(np.cumsum(sizes - 2) - (sizes - 2), sizes - 2)
    first = mesh.face_start[fan]
    faces = np.stack([mesh.corner_vertex[first], mesh.corner_vertex[first + offset + 1],
                      mesh.corner_vertex[first + offset + 2]], axis=1)
    return mesh.vertices, faces, mesh.face_group[fan]


def _count_lines(path: Path) -> tuple[int, int]:
    vertices = faces = 0
    with open(path, "rb") as f:
        while block := f.read(1 << 24):
            vertices += block.count(b"\nv ")
            faces += block.count(b"\nf ")
    return vertices, faces


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def stages(path: Path, target: Path) -> list[tuple[str, float, float]]:
    """(stage, seconds, peak RSS so far in MiB), run in this process."""
    rows, clock = [], time.perf_counter()

    def mark(name):
        nonlocal clock
        now = time.perf_counter()
        rows.append((name, now - clock, peak_rss_mib()))
        clock = now

    schema = load_schema(SCHEMAS / "x3d-3.3.xsd", ELEMENTS)
    mark("load XSD")
    mesh = obj.read(path)
    mark("read")
    figure = to_metres(map_parts(mesh))
    mark("map")
    skeleton = extract_joints(figure)
    mark("joints")
    figure, skeleton = place(figure, skeleton, "as-is")
    mark("rest")
    humanoid = build_humanoid(figure, skeleton)
    motion = animate(humanoid, "salute")
    mark("build")
    tree = write_x3d(humanoid, motion)
    with open(target, "wb") as file:  # as the command writes it: straight into the file (formats.WRITERS)
        formats.WRITERS[".x3d"](tree, file)
    mark("write")
    report = validate(tree, schema, humanoid=humanoid)
    assert report.ok, report.problems[:3]
    mark("validate")
    result = SimpleNamespace(humanoid=humanoid, motion=motion, figure=figure, tree=tree)
    glb = formats.output_files("glb", result, target.with_suffix(".glb").name)
    target.with_suffix(".glb").write_bytes(glb[target.with_suffix(".glb").name])
    mark("glb")  # instead of write: the same humanoid as glTF (formats/gltf.py, pygltflib)
    return rows


def whole_process(command: list[str]) -> tuple[float, float]:
    """Wall time and peak RSS (MiB) of a command run in a fresh process."""
    probe = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
             "code = subprocess.run(sys.argv[1:]).returncode; "
             "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, code)")
    out = subprocess.run([sys.executable, "-c", probe, *command], capture_output=True, text=True, check=True)
    seconds, rss, code = out.stdout.split()
    if code != "0":
        raise RuntimeError(f"{command[0]} failed: {out.stderr[-500:]}")
    return float(seconds), float(rss)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="13k,100k,870k,3.5M")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--keep", help="folder for the big OBJ files (kept between runs)")
    args = parser.parse_args(argv)
    folder = Path(args.keep or tempfile.mkdtemp(prefix="poser2hanim-perf-"))
    folder.mkdir(parents=True, exist_ok=True)
    cli = str(Path(sys.executable).with_name("poser2hanim"))
    results = {}
    for label in args.sizes.split(","):
        path = folder / f"makehuman-{label}.obj"
        if not path.exists():  # made by a child process, whose memory this one does not inherit
            subprocess.run([sys.executable, __file__, "--make", label, str(folder)], check=True)
        target = folder / f"{path.stem}.x3d"
        # counted, not read: this process must stay small, as its children inherit its peak RSS
        vertices, faces = _count_lines(path)
        print(f"\n== {label}: {vertices:,} vertices, {faces:,} faces, {path.stat().st_size / 2**20:.0f} MiB of OBJ")
        ours, theirs = [], []
        for _ in range(args.rounds):
            ours.append(whole_process([cli, str(path), str(target), "-q", "--schema", str(SCHEMAS)]))
            theirs.append(whole_process([sys.executable, "-c", "import sys, trimesh; "
                                         "trimesh.load(sys.argv[1], process=False, force='mesh')", str(path)]))
        ours_s, ours_m = np.median([o[0] for o in ours]), np.median([o[1] for o in ours])
        theirs_s, theirs_m = np.median([t[0] for t in theirs]), np.median([t[1] for t in theirs])
        results[label] = ours_s
        print(f"whole process: poser2hanim {ours_s:.2f} s, {ours_m:.0f} MiB | trimesh.load {theirs_s:.2f} s, "
              f"{theirs_m:.0f} MiB | ratio time {ours_s / theirs_s:.2f}, memory {ours_m / theirs_m:.2f}")
        print(f"{'stage':10s} {'seconds':>8s} {'share':>6s} {'peak RSS MiB':>13s}")
        rows = subprocess.run([sys.executable, __file__, "--stages", str(path)], capture_output=True, text=True)
        print(rows.stdout.rstrip() or rows.stderr[-800:])
    if "870k" in results and "3.5M" in results:
        print(f"\ngrowth: 3.5M takes {results['3.5M'] / results['870k']:.2f} x the 870k time")
    return 0


def stage_table(path: str) -> int:
    """Stage timings in a fresh process, so that the peak RSS is this figure's alone."""
    runtime.tune_memory()  # as the command does
    rows = stages(Path(path), Path(path).with_suffix(".stages.x3d"))
    total = sum(seconds for name, seconds, _ in rows if name != "glb")
    for name, seconds, rss in rows:
        print(f"{name:10s} {seconds:8.2f} {seconds / total:6.0%} {rss:13.0f}")
    print(f"{'total':10s} {total:8.2f}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--stages":
        sys.exit(stage_table(sys.argv[2]))
    if len(sys.argv) > 3 and sys.argv[1] == "--make":
        big_figure(sys.argv[2], Path(sys.argv[3]))
        sys.exit(0)
    sys.exit(main())
