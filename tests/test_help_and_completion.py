"""Examples in every command's --help, --version, and shell completion.

In this process (cli_run.invoke), but for the installed script and bash."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from cli_run import SCRIPT, clean_env, invoke

COMMANDS = [(), ("convert",), ("batch",), ("inspect",), ("validate",), ("pose",), ("schema",), ("schema", "fetch"),
            ("schema", "path"), ("completion",)]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "main")
def test_every_command_has_examples(command):
    done = invoke(*command, "--help")
    assert done.returncode == 0 and "Examples:" in done.stdout
    assert f"poser2hanim {' '.join(command)}".strip() in done.stdout.split("Examples:")[1]


def test_version():
    from converter import __version__

    done = invoke("--version")
    assert done.returncode == 0 and done.stdout == f"poser2hanim, version {__version__}\n"


def test_main_help_documents_completion():
    assert "_POSER2HANIM_COMPLETE=bash_source poser2hanim" in invoke("--help").stdout


@pytest.mark.parametrize("shell, marker", [("bash", "complete -o nosort -F _poser2hanim_completion poser2hanim"),
                                           ("zsh", "compdef _poser2hanim_completion poser2hanim"),
                                           ("fish", "complete --no-files --command poser2hanim")])
def test_completion_scripts(shell, marker):
    done = invoke("completion", shell)
    assert done.returncode == 0 and marker in done.stdout and f"_POSER2HANIM_COMPLETE={shell}_complete" in done.stdout


def test_the_environment_variable_gives_the_same_script():
    if not SCRIPT.is_file():
        pytest.skip("poser2hanim is not installed beside this Python")
    done = subprocess.run([str(SCRIPT)], capture_output=True, text=True,
                          env=clean_env(_POSER2HANIM_COMPLETE="bash_source"))
    assert done.returncode == 0 and done.stdout == invoke("completion", "bash").stdout


@pytest.mark.parametrize("words, cword, expected", [
    ("poser2hanim ba", 1, ["batch"]),
    ("poser2hanim schema ", 2, ["fetch", "path"]),
    ("poser2hanim batch --rep", 2, ["--report"]),
    ("poser2hanim convert a.obj b.x3d --x3d-version ", 5, ["3.3", "4.0"]),
])
def test_completion_answers(words, cword, expected):
    done = invoke(env={"_POSER2HANIM_COMPLETE": "bash_complete", "COMP_WORDS": words, "COMP_CWORD": str(cword)})
    assert done.returncode == 0
    assert [line.split(",", 1)[1] for line in done.stdout.splitlines()] == expected


def test_bash_completes_with_the_script():
    bash = shutil.which("bash")
    if bash is None or not SCRIPT.is_file():
        pytest.skip("needs bash and the installed poser2hanim")
    env = clean_env(PATH=f"{SCRIPT.parent}{os.pathsep}{os.environ.get('PATH', '')}")
    program = 'eval "$(poser2hanim completion bash)"; COMP_WORDS=(poser2hanim ins); COMP_CWORD=1; ' \
              '_poser2hanim_completion poser2hanim; echo "${COMPREPLY[@]}"'
    done = subprocess.run([bash, "-c", program], capture_output=True, text=True, env=env)
    assert done.returncode == 0 and done.stdout.split() == ["inspect"], done.stderr


@pytest.mark.parametrize("args", [("inspect",), ("completion", "tcsh"), ("schema", "fetch", "--bogus"),
                                  ("schema", "nothing")])
def test_usage_errors_exit_2(args):
    assert invoke(*args).returncode == 2
