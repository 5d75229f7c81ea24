"""Digests of every output the command writes, on the samples and the shared figures.

    python bench/output_digests.py > before.txt    # ... change the code ...
    python bench/output_digests.py > after.txt && diff before.txt after.txt

A restructuring that must not change behaviour shows no difference: one line per output
(document in each encoding and option set, reports, inspect, pose, preview, -v messages).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

from click.testing import CliRunner

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POSER2HANIM_SHARED", REPO.parent / "shared"))
sys.path.insert(0, str(REPO))

from converter.cli import main  # noqa: E402

CONVERSIONS = {
    "x3d": ("out.x3d",),
    "x3dv": ("out.x3dv",),
    "wrl": ("out.wrl",),
    "x3dj": ("out.x3dj",),
    "html": ("out.html",),
    "v40": ("out.x3d", "--x3d-version", "4.0"),
    "skinned": ("out.x3d", "--skin", "skinned", "--smooth-weights"),
    "hanim": ("out.x3d", "--rest-pose", "hanim"),
    "tpose40": ("out.x3dv", "--rest-pose", "tpose", "--x3d-version", "4.0", "--skin", "skinned"),
    "keys": ("out.x3d", "--animation", "keys.json"),
    "reports": ("out.x3d", "--report", "r.json", "--animation", "none"),
    "csv": ("out.x3d", "--report", "r.csv", "--rest-pose", "hanim"),
}
KEYS = {"name": "wave", "cycleInterval": 2.0, "loop": True, "joints": {
    "r_shoulder": [[0, {"euler": [0, 0, 0]}], [1, {"euler": [0, 0, -80]}], [2, {"euler": [0, 0, 0]}]],
    "r_elbow": [[0, {"axis_angle": [0, 0, 1, 0]}], [1, {"axis_angle": [1, 0, 0, 1.2]}], [2, {"axis_angle": [0, 0, 1, 0]}]]}}
ANGLES = {"r_shoulder": [0, 0, -60], "lThigh": [30, 0, 0], "neck": [0, 20, 0]}


def figures() -> list[Path]:
    found = sorted((REPO / "samples").glob("*.obj"))
    models = SHARED / "models"
    if models.is_dir():
        found += sorted(d / f"{d.name}.obj" for d in models.iterdir() if (d / "truth.json").is_file())
    return found


def digest(data: bytes) -> str:
    """A short digest of data, with the checkout's own path taken out (reports name the source)."""
    return hashlib.sha256(data.replace(str(REPO).encode(), b"<repo>")).hexdigest()[:16]


def run(runner: CliRunner, args: list[str]) -> tuple[int, str]:
    result = runner.invoke(main, args, catch_exceptions=False)
    return result.exit_code, result.output


def main_digests() -> None:
    runner = CliRunner()
    schema = SHARED / "schemas" / "x3d"
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        (here / "keys.json").write_text(json.dumps(KEYS))
        (here / "angles.json").write_text(json.dumps(ANGLES))
        os.chdir(here)
        for obj in figures():
            for case, (target, *extra) in CONVERSIONS.items():
                for old in here.glob("out.*"):
                    old.unlink()
                args = [str(obj), target, "-v", *extra] + (["--schema", str(schema)] if schema.is_dir() else [])
                code, text = run(runner, args)
                outputs = [target] + [extra[i + 1] for i, e in enumerate(extra) if e == "--report"]
                files = " ".join(f"{name}={digest((here / name).read_bytes()) if (here / name).exists() else '-'}"
                                 for name in outputs)
                print(f"{obj.stem} {case} exit={code} {files} messages={digest(text.encode())}")
            code, text = run(runner, ["inspect", str(obj), "--json"])
            print(f"{obj.stem} inspect exit={code} json={digest(text.encode())}")
            code, text = run(runner, ["pose", str(obj), "posed.obj", "--angles", "angles.json"])
            posed = digest((here / "posed.obj").read_bytes()) if (here / "posed.obj").exists() else "-"
            print(f"{obj.stem} pose exit={code} obj={posed} messages={digest(text.encode())}")


if __name__ == "__main__":
    main_digests()
