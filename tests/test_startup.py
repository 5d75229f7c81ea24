"""Start-up: --version and --help, the command's and each subcommand's, answer without loading the
array, XML or mesh libraries (issue #30, finding 23); a salute needs none of the motion-capture modules,
and an X3D conversion none of scipy (its package takes a third of a second to load: issue #31)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import SAMPLES

HEAVY = ("numpy", "scipy", "pykdtree", "lxml", "trimesh", "matplotlib", "pygltflib", "converter.pipeline")
MOCAP = ("converter.animate.mocap", "converter.animate.retarget", "converter.animate.feet")
PROBE = """import sys
from converter.cli import main
try:
    main({args!r})
except SystemExit as e:
    code = e.code
print(code)
print(' '.join(sorted(m for m in {watched!r} if m in sys.modules)))
"""


def loaded_by(args: list[str], watched: tuple[str, ...]) -> tuple[int, list[str]]:
    """The exit code of the command line run with args in a fresh interpreter, and which watched modules it loaded."""
    done = subprocess.run([sys.executable, "-c", PROBE.format(args=args, watched=watched)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    code, modules = done.stdout.splitlines()[-2:]
    return int(code), modules.split()


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["convert", "--help"], ["batch", "--help"],
                                  ["inspect", "--help"], ["validate", "--help"], ["pose", "--help"],
                                  ["schema", "fetch", "--help"]])
def test_version_and_help_load_no_heavy_library(args):
    code, loaded = loaded_by(args, HEAVY)
    assert code == 0
    assert loaded == [], f"{' '.join(args)} loaded {loaded}"


def test_a_salute_loads_no_motion_capture_module(tmp_path):
    code, loaded = loaded_by([str(SAMPLES / "simple.obj"), str(tmp_path / "a.x3d"), "-q"], MOCAP + ("numpy",))
    assert code == 0 and (tmp_path / "a.x3d").is_file()
    assert loaded == ["numpy"], "numpy, as the conversion needs it; no motion-capture module"


@pytest.mark.parametrize("figure", ["welded.obj", "unwelded.obj"])
def test_an_x3d_conversion_loads_no_scipy(tmp_path, figure):
    """The welded sample and the unwelded one (whose seams need the nearest points) both convert
    with the salute without loading scipy or trimesh; the KD-tree is pykdtree's."""
    code, loaded = loaded_by([str(SAMPLES / figure), str(tmp_path / "a.x3d"), "-q"],
                             ("scipy", "trimesh", "pygltflib", "pykdtree"))
    assert code == 0 and (tmp_path / "a.x3d").is_file()
    assert loaded == ["pykdtree"], f"loaded {loaded}"
