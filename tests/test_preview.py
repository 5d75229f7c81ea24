"""--preview: the silhouette from the front and the side with the skeleton over it; matplotlib
is optional, and its absence is one clear line."""

from __future__ import annotations

import struct
import subprocess
import sys

import numpy as np
import pytest

from cli_run import clean_env, invoke
from conftest import SAMPLES, require_shared

# Run the command with matplotlib made impossible to import, as on a machine without it
WITHOUT_MATPLOTLIB = """
import sys

class NoMatplotlib:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "matplotlib":
            raise ModuleNotFoundError(f"No module named {name!r}")
        return None

sys.meta_path.insert(0, NoMatplotlib())
from converter.cli import main
sys.argv[0] = "poser2hanim"
main()
"""


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_preview_shows_both_views(tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread

    from converter.preview import PREVIEW_SIZE

    source = require_shared("models", "KoreanCharacter04Young", "KoreanCharacter04Young.obj")
    picture = tmp_path / "young.png"
    done = invoke(source, tmp_path / "young.x3d", "--preview", picture)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert (tmp_path / "young.x3d").is_file()
    assert png_size(picture) == PREVIEW_SIZE == (1200, 900)
    pixels = imread(str(picture))[:, :, :3]
    assert pixels.shape == (900, 1200, 3)
    grey = np.all(np.abs(pixels - 0.78) < 0.02, axis=2)  # the silhouette
    red = (pixels[:, :, 0] > 0.7) & (pixels[:, :, 1] < 0.3) & (pixels[:, :, 2] < 0.3)  # the joints
    blue = (pixels[:, :, 2] > 0.5) & (pixels[:, :, 0] < 0.3)  # the bones
    for half in (slice(0, 600), slice(600, 1200)):
        assert grey[:, half].sum() > 20_000, "a filled silhouette in each view"
        assert red[:, half].sum() > 100 and blue[:, half].sum() > 100, "the skeleton over it"


def test_faces_fan_into_triangles():
    from converter.model import Mesh

    # a triangle, a quad and a pentagon: 1 + 2 + 3 triangles, fanned from each face's first corner
    mesh = Mesh("t", np.zeros((12, 3)), np.array([0, 3, 7, 12]), np.arange(12), np.zeros(3, dtype=int), [("hip",)], [1])
    assert mesh.triangles(np.arange(3)).tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]
    assert mesh.triangles(np.array([2])).tolist() == [[7, 8, 9], [7, 9, 10], [7, 10, 11]]


def without_matplotlib(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WITHOUT_MATPLOTLIB, *map(str, args)], capture_output=True,
                          text=True, env=clean_env(), cwd=kwargs.pop("cwd", None), **kwargs)


@pytest.mark.slow  # fresh interpreters, without matplotlib
def test_without_matplotlib_one_line_and_exit_1(tmp_path):
    out = tmp_path / "a.x3d"
    done = without_matplotlib(SAMPLES / "simple.obj", out, "--preview", tmp_path / "a.png", cwd=tmp_path)
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        "poser2hanim: error: --preview needs matplotlib, an optional extra: pip install 'poser2hanim[preview]'"]
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert not out.exists() and not (tmp_path / "a.png").exists(), "it fails before any work"
    batch = without_matplotlib("batch", SAMPLES / "simple.obj", "-o", tmp_path / "out", "--preview", cwd=tmp_path)
    assert batch.returncode == 1 and len(batch.stderr.splitlines()) == 1 and "poser2hanim[preview]" in batch.stderr


@pytest.mark.slow  # fresh interpreters, without matplotlib
def test_without_matplotlib_everything_else_works(tmp_path):
    out = tmp_path / "a.x3d"
    done = without_matplotlib(SAMPLES / "simple.obj", out, "--report", tmp_path / "r.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert out.is_file() and (tmp_path / "r.csv").is_file()


def test_batch_previews_beside_the_outputs(tmp_path):
    pytest.importorskip("matplotlib")
    done = invoke("batch", SAMPLES / "posed.obj", "-o", tmp_path, "--preview", "--report", "csv")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["posed.joints.csv", "posed.png", "posed.x3d"]
    assert png_size(tmp_path / "posed.png") == (1200, 900)


def test_a_preview_must_be_a_png(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "a.x3d", "--preview", tmp_path / "a.jpg")
    assert done.returncode == 2 and "must end in .png" in done.stderr
