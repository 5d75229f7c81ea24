"""samples/Makefile: `make -j` converts every sample, and the outputs are valid."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cli_run import clean_env
from conftest import SAMPLES, sample_names


@pytest.fixture
def make():
    found = shutil.which("make")
    if found is None:
        if os.environ.get("CI") == "true":
            pytest.fail("make is missing, and CI=true")
        pytest.skip("make is not installed")
    return found


@pytest.mark.slow  # make converts every sample in processes of its own
def test_make_j2_converts_every_sample(tmp_path, make, schema_dir):
    from converter.validate import validate_file

    assert "%.x3d: %.obj" in (SAMPLES / "Makefile").read_text()
    for path in [SAMPLES / "Makefile", *SAMPLES.glob("*.obj")]:
        shutil.copy(path, tmp_path)
    env = clean_env(PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    done = subprocess.run([make, "-j2", "-C", str(tmp_path)], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    names = sample_names()
    assert len(names) >= 4
    assert sorted(p.stem for p in tmp_path.glob("*.x3d")) == names
    for name in names:
        report = validate_file(tmp_path / f"{name}.x3d", schema_dir)
        assert report.ok and report.schema.endswith("x3d-3.3.xsd"), report.problems
    assert subprocess.run([make, "-q", "-C", str(tmp_path)], env=env).returncode == 0, "all up to date"
    assert subprocess.run([make, "-s", "clean", "-C", str(tmp_path)], env=env).returncode == 0
    assert list(tmp_path.glob("*.x3d")) == []


def test_readme_shows_samples_makefile_verbatim():
    readme = (SAMPLES.parent / "README.md").read_text()
    blocks = re.findall(r"```make\n(.*?)```", readme, flags=re.S)
    assert blocks == [(SAMPLES / "Makefile").read_text()]
    assert "make -C samples -j" in readme
