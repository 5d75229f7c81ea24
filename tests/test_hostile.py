"""Hostile and broken input: every outcome is a valid conversion, or exit 1 with one line that
names the file and the line; never a traceback, never a partial or damaged output."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from cli_run import invoke, run
from conftest import SAMPLES
from hostile_corpus import corpus
from converter.validate import check_hanim, parse_document

CASES = corpus(None)
OUTCOMES = ("ok", "error")  # a valid conversion, or exit 1 with one line
# a case that converts runs the whole pipeline: slow; one that fails stops at the first bad line
PARAMS = [pytest.param(case, id=case.name, marks=[pytest.mark.slow] if case.outcome == "ok" else []) for case in CASES]


@pytest.fixture(scope="module")
def corpus_files(tmp_path_factory):
    """The corpus written to a folder, and a folder for the outputs."""
    folder = tmp_path_factory.mktemp("corpus")
    corpus(folder)
    return folder, tmp_path_factory.mktemp("out")


@pytest.mark.parametrize("case", PARAMS)
def test_outcome(corpus_files, case):
    folder, out = corpus_files
    assert case.outcome in OUTCOMES
    target = out / f"{case.name}.x3d"
    target.write_bytes(b"precious")  # an existing output that a failed run must not touch
    done = invoke(SAMPLES / "simple.obj", target, "--animation", folder / case.file) if case.animation else invoke(
        folder / case.file, target)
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
        done = invoke(*args)
        assert done.returncode in (1, 2) and words in done.stderr, (args, done.stderr)
        assert len(done.stderr.splitlines()) == (1 if done.returncode == 1 else done.stderr.count("\n"))
        assert "Traceback" not in done.stderr


@pytest.mark.slow  # four processes
def test_same_bytes_across_runs_and_hash_seeds(tmp_path):
    """In processes of their own, each with its hash seed."""
    from cli_run import clean_env

    outputs = []
    for seed in ("0", "1", "12345", "random"):
        target = tmp_path / f"out-{seed}.x3d"
        assert run(SAMPLES / "welded.obj", target, env=clean_env(PYTHONHASHSEED=seed), timeout=300).returncode == 0
        outputs.append(target.read_bytes())
    assert all(o == outputs[0] for o in outputs[1:])
