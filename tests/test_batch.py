"""poser2hanim batch: many files in parallel processes, past the bad ones, with a summary.

In this process (cli_run.invoke), but for the installed command with its worker processes."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import pytest
from lxml import etree

from cli_run import COMMAND, clean_env, error_lines, invoke
from conftest import SAMPLES

GOOD = ("simple", "welded", "unwelded")
BAD = b"g hip\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"  # line 5 names vertex 7 of 3


@pytest.fixture
def library(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for name in GOOD:
        shutil.copy(SAMPLES / f"{name}.obj", folder)
    (folder / "broken.obj").write_bytes(BAD)
    return folder


@pytest.mark.slow  # starts worker processes
def test_one_bad_file_among_good_ones(tmp_path, library, xsd33):
    out = tmp_path / "out"
    sources = sorted(library.glob("*.obj"))
    process = subprocess.Popen([*COMMAND, "batch", *map(str, sources), "-o", str(out), "-j", "2", "-v",
                                "--report", "json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=clean_env(POSER2HANIM_THREADS="4"))
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 1, stderr
    assert stdout == ""
    assert sorted(p.name for p in out.glob("*.x3d")) == [f"{n}.x3d" for n in sorted(GOOD)]
    for name in GOOD:
        xsd33.assertValid(etree.parse(str(out / f"{name}.x3d")))
        report = json.loads((out / f"{name}.joints.json").read_text())
        assert report["source"] == f"{name}.obj" and len(report["joints"]) > 10
    assert not (out / "broken.x3d").exists() and not (out / "broken.joints.json").exists()
    assert error_lines(stderr) == [f"poser2hanim: error: {library / 'broken.obj'}:5: "
                                   "vertex index 7 is out of range: 3 defined before this line"]
    assert stderr.splitlines()[-1] == "poser2hanim: 3 converted, 1 failed, 2 at a time"
    assert "Traceback" not in stderr
    # two worker processes did the work, neither of them the command itself, each with half the threads
    done = re.findall(r"^poser2hanim: (\S+) -> (\S+) \([\d.]+ s, process (\d+), (\d+) threads\)$", stderr, re.M)
    assert len(done) == 3
    processes = {int(pid) for _, _, pid, _ in done}
    assert len(processes) == 2 and process.pid not in processes
    assert {threads for *_, threads in done} == {"2"}


def test_all_good_exits_0_and_one_job_runs_in_the_command(tmp_path, library):
    (library / "broken.obj").unlink()
    out = tmp_path / "out"
    done = invoke("batch", library, "-o", out, "-j", "1", "-v", "--format", "x3dv", env={"POSER2HANIM_THREADS": "3"})
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.iterdir()) == [f"{n}.x3dv" for n in sorted(GOOD)]
    assert (out / "simple.x3dv").read_text().startswith("#X3D V3.3")
    assert done.stderr.splitlines()[-1] == "poser2hanim: 3 converted, 0 failed, 1 at a time"
    assert len(re.findall(r", 3 threads\)$", done.stderr, re.M)) == 3, "one job has the whole thread budget"


@pytest.mark.slow  # starts worker processes
def test_quiet_prints_only_the_failures_and_their_count(tmp_path, library):
    done = invoke("batch", *sorted(library.glob("*.obj")), "-o", tmp_path / "out", "-q")
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"poser2hanim: error: {library / 'broken.obj'}:5: vertex index 7 is out of range: 3 defined before this line",
        "poser2hanim: 3 converted, 1 failed",
    ]


def test_two_inputs_with_one_stem_do_not_overwrite_each_other(tmp_path):
    first, second = tmp_path / "a" / "body.obj", tmp_path / "b" / "body.obj"
    for path, sample in ((first, "simple"), (second, "welded")):
        path.parent.mkdir()
        shutil.copy(SAMPLES / f"{sample}.obj", path)
    out = tmp_path / "out"
    done = invoke("batch", first, second, "-o", out)
    assert done.returncode == 1
    assert error_lines(done.stderr) == [
        f"poser2hanim: error: {second}: its output {out / 'body.x3d'} is also that of {first}; "
        "rename one or convert it on its own"]
    assert sorted(p.name for p in out.iterdir()) == ["body.x3d"]
    joints = etree.parse(str(out / "body.x3d")).getroot().iter("HAnimJoint")
    assert sum(1 for j in joints if j.get("USE") is None) == 21, "the first input (simple.obj, 21 joints) was converted"


def test_output_names_drop_the_input_extensions(tmp_path):
    import gzip

    source = tmp_path / "Figure.obj.gz"
    source.write_bytes(gzip.compress((SAMPLES / "simple.obj").read_bytes()))
    done = invoke("batch", source, "-o", tmp_path / "new" / "folder")
    assert done.returncode == 0, done.stderr
    assert [p.name for p in (tmp_path / "new" / "folder").iterdir()] == ["Figure.x3d"]


def test_options_are_shared_with_convert():
    from converter.cli import CONVERSION_OPTIONS, batch, convert

    def names(command):
        return {p.name for p in command.params}

    assert len(CONVERSION_OPTIONS) >= 12
    assert names(convert) - {"source", "target"} <= names(batch)
    assert {"outdir", "jobs", "sources"} <= names(batch)


def test_batch_takes_conversion_options(tmp_path):
    out = tmp_path / "out"
    done = invoke("batch", SAMPLES / "simple.obj", "-o", out, "--x3d-version", "4.0", "--animation", "none")
    assert done.returncode == 0, done.stderr
    root = etree.parse(str(out / "simple.x3d")).getroot()
    assert root.get("version") == "4.0" and next(root.iter("HAnimHumanoid")).get("version") == "2.0"
    assert not list(root.iter("TimeSensor"))


@pytest.mark.parametrize("args", [
    ("batch", "x.obj"),  # no -o
    ("batch", "-", "-o", "out"),
    ("batch", "x.obj", "-o", "out", "-j", "0"),
    ("batch", "x.obj", "-o", "out", "--report", "xml"),
])
def test_usage_errors_exit_2(tmp_path, args):
    done = invoke(*args, cwd=tmp_path)
    assert done.returncode == 2
    assert not (tmp_path / "out").exists()


def test_an_output_folder_that_is_a_file(tmp_path):
    (tmp_path / "out").write_text("")
    done = invoke("batch", SAMPLES / "simple.obj", "-o", tmp_path / "out")
    assert done.returncode == 2 and "is a file" in done.stderr


def test_prepare_output_dir(tmp_path):
    from converter.batch import prepare_output_dir
    from converter.errors import ConversionError

    prepare_output_dir(tmp_path / "a" / "b")
    assert (tmp_path / "a" / "b").is_dir()
    (tmp_path / "f").write_text("")
    with pytest.raises(ConversionError, match="is a file, not a folder"):
        prepare_output_dir(tmp_path / "f")


def test_plan_names_and_clashes():
    from converter.batch import plan, stem

    assert [stem(p) for p in ("a/b.obj", "B.OBJ.GZ", "c.mesh", ".obj")] == ["b", "B", "c", ".obj"]
    tasks = plan(["x/Body.obj", "y/body.obj", "z/arm.obj"], "out", "x3dv", "csv", True)
    assert [t.target for t in tasks] == ["out/Body.x3dv", "out/body.x3dv", "out/arm.x3dv"]
    assert [t.error is None for t in tasks] == [True, False, True], "one name on a case-insensitive disk"
    assert tasks[2].extras.report == "out/arm.joints.csv" and tasks[2].extras.preview == "out/arm.png"
