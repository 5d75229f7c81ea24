"""The command line: exit codes, one-line errors, and output that is never partial or damaged.

In this process (cli_run.invoke), but for the installed script and a terminal's progress bar."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cli_run import COMMAND, clean_env, invoke, run
from conftest import require_shared


@pytest.fixture
def figure():
    return require_shared("models", "KoreanCharacter04Young", "KoreanCharacter04Young.obj")


def test_convert_writes_a_file_and_exits_0(tmp_path, figure):
    out = tmp_path / "young.x3d"
    done = invoke(figure, out)
    assert done.returncode == 0, done.stderr
    assert out.read_bytes().startswith(b"<?xml")
    assert done.stdout == "" and done.stderr == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["young.x3d"], "no temporary file left behind"


def test_verbose_reports_detected_units(tmp_path):
    done = invoke(require_shared("models", "makehuman", "makehuman.obj"), tmp_path / "m.x3d", "-v")
    assert done.returncode == 0
    assert "poser2hanim: units: dm (detected), height 16.6589 dm = 1.666 m" in done.stderr.splitlines()
    done = invoke(require_shared("models", "KoreanCharacter01Jin", "KoreanCharacter01Jin.obj"), tmp_path / "j.x3d", "-v")
    assert "poser2hanim: units: m (detected), height 1.592 m" in done.stderr.splitlines()
    # Jin's doubtful joints say how far to trust them and where their centres came from: the hip
    # from the thigh's axis, moved down it to a human thigh's length (limb-proportions.tsv)
    thigh = next(line for line in done.stderr.splitlines() if "joint l_hip (lThigh)" in line)
    assert "confidence 0.35, |S| 58" in thigh and thigh.endswith("patch, centre: axis cut to 1.25 x lShin"), thigh


def test_schema_option_and_environment(tmp_path, figure, schema_dir):
    done = invoke(figure, tmp_path / "a.x3d", "-v", "--schema", schema_dir)
    assert "x3d-3.3.xsd" in done.stderr
    done = invoke(figure, tmp_path / "b.x3d", "-v", env={"POSER2HANIM_SCHEMA_DIR": str(schema_dir)})
    assert "x3d-3.3.xsd" in done.stderr


@pytest.mark.parametrize("content, line, words", [
    (b"", 1, "no faces"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", 3, "binary"),
    (b"this is not a mesh\n", 1, "not an OBJ statement"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng hip\nf 1 2 9\n", 5, "out of range"),
])
def test_bad_input_exits_1_with_one_line_and_no_output(tmp_path, content, line, words):
    source = tmp_path / "bad.obj"
    source.write_bytes(content)
    out = tmp_path / "out.x3d"
    done = invoke(source, out)
    assert done.returncode == 1
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    where = f"{source}:{line}: " if line else f"{source}: "
    assert lines[0].startswith(f"poser2hanim: error: {where}") and words in lines[0]
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.obj"]


def test_an_existing_output_survives_a_failed_run(tmp_path):
    source = tmp_path / "bad.obj"
    source.write_bytes(b"v 0 0 0\nf 1 1 1 x\n")
    out = tmp_path / "keep.x3d"
    out.write_bytes(b"precious")
    assert invoke(source, out).returncode == 1
    assert out.read_bytes() == b"precious"


def test_an_existing_output_is_replaced_on_success(tmp_path, figure):
    out = tmp_path / "keep.x3d"
    out.write_bytes(b"old")
    assert invoke(figure, out).returncode == 0
    assert out.read_bytes().startswith(b"<?xml")


@pytest.mark.parametrize("make_target, words", [
    (lambda d: d / "missing" / "out.x3d", "output folder does not exist"),
    (lambda d: (d / "out.x3d").mkdir() or d / "out.x3d", "output is a directory"),
])
def test_bad_output_paths(tmp_path, figure, make_target, words):
    done = invoke(figure, make_target(tmp_path))
    assert done.returncode == 1 and words in done.stderr and len(done.stderr.splitlines()) == 1


def test_unwritable_output_folder(tmp_path, figure):
    if os.geteuid() == 0:
        folder = Path("/proc")  # even root cannot create files there
    else:
        folder = tmp_path / "ro"
        folder.mkdir(mode=0o555)
    done = invoke(figure, folder / "out.x3d")
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1
    assert "not writable" in done.stderr or "cannot write" in done.stderr
    assert not (folder / "out.x3d").exists()


def test_missing_input_and_directory_input(tmp_path):
    done = invoke(tmp_path / "nothing.obj", tmp_path / "o.x3d")
    assert done.returncode == 1 and "no such file" in done.stderr
    done = invoke(tmp_path, tmp_path / "o.x3d")
    assert done.returncode == 1 and "directory" in done.stderr


def test_usage_errors_exit_2(tmp_path, figure):
    assert invoke().returncode in (0, 2)
    assert invoke(figure).returncode == 2
    assert invoke(figure, tmp_path / "o.x3d", "--units", "furlong").returncode == 2
    assert invoke(figure, tmp_path / "o.x3d", "--no-such-option").returncode == 2


def test_unknown_output_extension_is_a_usage_error(tmp_path, figure):
    done = invoke(figure, tmp_path / "o.xyz")
    assert done.returncode == 2 and "the file name must end in .x3d" in done.stderr


def test_help_and_version():
    done = invoke("--help")
    assert done.returncode == 0 and "Examples:" in done.stdout
    assert "Examples:" in invoke("convert", "--help").stdout
    assert "Examples:" in invoke("validate", "--help").stdout
    from converter import __version__

    assert __version__ in invoke("--version").stdout


def test_validate_command(tmp_path, figure, schema_dir):
    good = tmp_path / "good.x3d"
    assert invoke(figure, good).returncode == 0
    done = invoke("validate", good, "--schema", schema_dir)
    assert done.returncode == 0 and "valid" in done.stdout and "x3d-3.3.xsd" in done.stdout
    bad = tmp_path / "bad.x3d"
    bad.write_text(good.read_text().replace('name="l_knee"', 'name="l_kne"'))
    done = invoke("validate", good, bad, "--schema", schema_dir)
    assert done.returncode == 1
    assert f"{bad}:" in done.stderr and "l_kne is not an H-Anim" in done.stderr
    garbage = tmp_path / "garbage.x3d"
    garbage.write_text("<X3D>")
    done = invoke("validate", garbage)
    assert done.returncode == 1 and done.stderr.startswith("poser2hanim: error: ")


def test_console_script_is_installed():
    script = shutil.which("poser2hanim", path=str(Path(sys.executable).parent)) or shutil.which("poser2hanim")
    assert script, "pip install . puts poser2hanim on the PATH"
    done = subprocess.run([script, "--version"], capture_output=True, text=True)
    assert done.returncode == 0


def run_in_terminal(*args) -> tuple[int, str]:
    """Run the command with a pseudo-terminal as its stdout and stderr: (exit code, output)."""
    import pty

    pid, fd = pty.fork()
    if pid == 0:  # the child
        os.execve(COMMAND[0], [*COMMAND, *map(str, args)], clean_env())
    output = b""
    while True:
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        output += chunk
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), output.decode()


def test_progress_bar_in_a_terminal(tmp_path, figure):
    code, output = run_in_terminal(figure, tmp_path / "a.x3d", "--progress")
    assert code == 0 and (tmp_path / "a.x3d").is_file()
    assert "KoreanCharacter04Young.obj" in output and "100%" in output and "done" in output
    for stage in ("map", "joints", "animate", "write", "validate", "save"):
        assert stage in output


def test_no_progress_bar_for_small_files_or_pipes(tmp_path, figure):
    code, output = run_in_terminal(figure, tmp_path / "a.x3d")
    assert code == 0 and "%" not in output, "small files convert without a bar"
    done = run(figure, tmp_path / "b.x3d", "--progress")
    assert done.returncode == 0 and done.stderr == "", "never into a pipe"


def test_an_error_after_the_progress_bar_has_its_own_line(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("g hip\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    code, output = run_in_terminal(bad, tmp_path / "a.x3d", "--progress")
    assert code == 1
    error = [line for line in output.splitlines() if "error" in line]
    assert len(error) == 1 and error[0].strip().startswith("poser2hanim: error: ") and "bad.obj:5:" in error[0]
