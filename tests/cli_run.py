"""Running poser2hanim for the command-line tests: invoke() runs its main in this process through
click's CliRunner; run() runs the installed command in a subprocess, for the few tests that need
a process of its own (the script, pipes, terminals, signals, worker processes, make)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

SCRIPT = Path(sys.executable).parent / "poser2hanim"
COMMAND = [str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "converter"]
UNSET = ("POSER2HANIM_SCHEMA_DIR", "POSER2HANIM_THREADS")  # a developer's own settings, which tests leave out
# what a fresh interpreter prints of the warnings raised in it (its default filters)
SILENT_WARNINGS = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def clean_env(**extra: str) -> dict[str, str]:
    """The environment without a schema folder or thread count of the developer's own, plus extra."""
    env = {k: v for k, v in os.environ.items() if k not in UNSET}
    env.update(extra)
    return env


def run(*args, env: dict | None = None, text: bool = True, **kwargs) -> subprocess.CompletedProcess:
    """The installed command in a subprocess, in clean_env() unless env is given."""
    return subprocess.run([*COMMAND, *map(str, args)], capture_output=True, text=text,
                          env=env if env is not None else clean_env(), **kwargs)


@dataclass
class Done:
    """What an in-process run left, as subprocess.CompletedProcess names it."""

    returncode: int
    stdout: str | bytes
    stderr: str | bytes


def invoke(*args, env: dict[str, str] | None = None, input: str | bytes | None = None, text: bool = True,
           cwd: str | Path | None = None) -> Done:
    """poser2hanim's main in this process, as run() runs the command: env adds to clean_env(), and
    the warnings a subprocess would print go to stderr; an uncaught exception fails the test."""
    from click.testing import CliRunner

    from converter.cli import PROG, main

    environment = {**dict.fromkeys(UNSET), **(env or {})}
    with contextlib.chdir(cwd or os.getcwd()), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for category in SILENT_WARNINGS:
            warnings.simplefilter("ignore", category)
        result = CliRunner().invoke(main, [str(a) for a in args], input=input, env=environment,
                                    catch_exceptions=False, prog_name=PROG)
    printed = "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line) for w in caught)
    if text:
        return Done(result.exit_code, result.stdout, result.stderr + printed)
    return Done(result.exit_code, result.stdout_bytes, result.stderr_bytes + printed.encode())


def error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("poser2hanim: error: ")]
