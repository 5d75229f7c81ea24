"""`-` for standard input and output: the document goes out whole or not at all, alone on stdout.

In this process (cli_run.invoke), but for the pipes and the terminal of a real process."""

from __future__ import annotations

import gzip

from lxml import etree

from cli_run import error_lines, invoke, run
from conftest import SAMPLES

SIMPLE = SAMPLES / "simple.obj"


def test_standard_input_to_a_file(tmp_path, xsd33):
    out = tmp_path / "dancer.x3d"
    done = invoke("-", out, input=SIMPLE.read_bytes(), text=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout == b"" and done.stderr == b""
    tree = etree.parse(str(out))
    xsd33.assertValid(tree)
    assert next(tree.getroot().iter("HAnimHumanoid")).get("name") == "dancer", "named after the output"


def test_gzip_on_standard_input(tmp_path):
    out = tmp_path / "a.x3d"
    done = invoke("-", out, input=gzip.compress(SIMPLE.read_bytes()), text=False)
    assert done.returncode == 0 and out.is_file()


def test_standard_output_is_the_same_document_as_a_file(tmp_path):
    """Through a real pipe: the installed command's stdout is the file's bytes."""
    out = tmp_path / "simple.x3d"
    assert invoke(SIMPLE, out).returncode == 0
    done = run(SIMPLE, "-", text=False)
    assert done.returncode == 0 and done.stderr == b""
    assert done.stdout == out.read_bytes()


def test_standard_output_in_another_format():
    done = invoke(SIMPLE, "-", "--format", "x3dv", text=False)
    assert done.returncode == 0 and done.stdout.startswith(b"#X3D V3.3 utf8\n")
    done = invoke(SIMPLE, "-", "--format", "x3dj", text=False)
    assert done.returncode == 0 and done.stdout.lstrip().startswith(b"{")


def test_messages_go_to_stderr(tmp_path):
    done = invoke(SIMPLE, "-", "-vv", text=False)
    assert done.returncode == 0
    assert b"units: m (detected)" in done.stderr and b"seconds:" in done.stderr
    etree.fromstring(done.stdout)  # nothing but the document
    assert b"poser2hanim" not in done.stdout.split(b"\n", 1)[0]


def test_nothing_on_stdout_when_it_fails():
    """Through real pipes: standard input in, nothing out."""
    bad = b"g hip\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 x\n"
    done = run("-", "-", input=bad, text=False)
    assert done.returncode == 1 and done.stdout == b""
    stderr = done.stderr.decode()
    assert error_lines(stderr) == stderr.splitlines() and len(stderr.splitlines()) == 1
    assert stderr.startswith("poser2hanim: error: <stdin>:6: ") and "Traceback" not in stderr


def test_stdin_file_names_no_temporary_file(tmp_path):
    done = invoke("-", tmp_path / "o.x3d", input=b"v 0 0 0\n", text=False)
    assert done.returncode == 1 and b"/tmp/poser2hanim-" not in done.stderr and b"<stdin>" in done.stderr


def test_format_must_agree_with_a_file_name(tmp_path):
    done = invoke(SIMPLE, tmp_path / "a.x3d", "--format", "x3dv")
    assert done.returncode == 2 and "--format x3dv disagrees with OUT's extension .x3d" in done.stderr
    assert not (tmp_path / "a.x3d").exists()
    assert invoke(SIMPLE, tmp_path / "a.x3dv", "--format", "x3dv").returncode == 0


def test_a_terminal_on_stdin_is_a_usage_error(tmp_path):
    import os
    import pty
    import subprocess

    from cli_run import COMMAND, clean_env

    leader, follower = pty.openpty()
    try:
        done = subprocess.run([*COMMAND, "-", str(tmp_path / "a.x3d")], stdin=follower, capture_output=True,
                              text=True, env=clean_env(), timeout=60)
    finally:
        os.close(leader)
        os.close(follower)
    assert done.returncode == 2 and "standard input is a terminal" in done.stderr
