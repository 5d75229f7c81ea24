"""Hostile and broken input: every outcome is a valid conversion, or exit 1 with one line that
names the file and the line; never a traceback, never a partial or damaged output."""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from conftest import SAMPLES
from hostile_corpus import corpus
from converter.validate import check_hanim, parse_document

CLI = [sys.executable, "-m", "converter"]


def run(*args, env=None) -> subprocess.CompletedProcess:
    environment = {k: v for k, v in os.environ.items() if k != "POSER2HANIM_SCHEMA_DIR"}
    environment.update(env or {})
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, env=environment, timeout=300)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("corpus")
    cases = corpus(folder)
    out = tmp_path_factory.mktemp("out")

    def convert(case):
        target = out / f"{case.name}.x3d"
        target.write_bytes(b"precious")  # an existing output that a failed run must not touch
        return case, target, run(folder / case.file, target)

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(convert, cases))
    return {case.name: (case, target, done) for case, target, done in results}, folder, out


def test_the_corpus_is_large_enough(outcomes):
    results, _, _ = outcomes
    assert len(results) >= 30
    assert {"ok", "error"} == {case.outcome for case, _, _ in results.values()}


@pytest.mark.parametrize("name", [case.name for case in corpus(None)])
def test_outcome(outcomes, name):
    results, folder, out = outcomes
    case, target, done = results[name]
    assert "Traceback" not in done.stderr
    if case.outcome == "error":
        lines = done.stderr.splitlines()
        assert done.returncode == 1, done.stderr
        assert len(lines) == 1, lines
        where = f"{folder / case.file}:{case.line}: " if case.line else f"{folder / case.file}:"
        assert lines[0].startswith(f"poser2hanim: error: {where}"), lines[0]
        assert case.words in lines[0]
        assert target.read_bytes() == b"precious", "a failed run leaves the existing output alone"
    else:
        assert done.returncode == 0, done.stderr
        assert check_hanim(parse_document(target)) == []
        assert all(line.startswith("poser2hanim: warning: ") for line in done.stderr.splitlines())
        assert all(len(line) < 400 for line in done.stderr.splitlines()), "warnings stay readable"
        if case.words:
            assert case.words in done.stderr
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [], "no temporary files left"


def test_bad_paths(tmp_path):
    figure = SAMPLES / "simple.obj"
    cases = [
        ((tmp_path / "missing.obj", tmp_path / "a.x3d"), "no such file"),
        ((tmp_path, tmp_path / "a.x3d"), "directory"),
        ((figure, tmp_path / "nofolder" / "a.x3d"), "output folder does not exist"),
        ((figure, tmp_path), "the file name must end in"),
    ]
    (tmp_path / "out.x3d").mkdir()
    cases.append(((figure, tmp_path / "out.x3d"), "output is a directory"))
    cases.append(((figure, Path("/proc/a.x3d")), "cannot write" if os.geteuid() == 0 else "not writable"))
    for args, words in cases:
        done = run(*args)
        assert done.returncode in (1, 2) and words in done.stderr, (args, done.stderr)
        assert len(done.stderr.splitlines()) == (1 if done.returncode == 1 else done.stderr.count("\n"))
        assert "Traceback" not in done.stderr


def test_same_bytes_across_runs_and_hash_seeds(tmp_path):
    outputs = []
    for seed in ("0", "1", "12345", "random"):
        target = tmp_path / f"out-{seed}.x3d"
        assert run(SAMPLES / "welded.obj", target, env={"PYTHONHASHSEED": seed}).returncode == 0
        outputs.append(target.read_bytes())
    assert all(o == outputs[0] for o in outputs[1:])
