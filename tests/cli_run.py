"""Running the installed poser2hanim command in a subprocess, for the command-line tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(sys.executable).parent / "poser2hanim"
COMMAND = [str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "converter"]


def clean_env(**extra: str) -> dict[str, str]:
    """The environment without a schema folder of the developer's own, plus extra."""
    env = {k: v for k, v in os.environ.items() if k not in ("POSER2HANIM_SCHEMA_DIR", "POSER2HANIM_THREADS")}
    env.update(extra)
    return env


def run(*args, env: dict | None = None, text: bool = True, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*COMMAND, *map(str, args)], capture_output=True, text=text,
                          env=env if env is not None else clean_env(), **kwargs)


def error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("poser2hanim: error: ")]
