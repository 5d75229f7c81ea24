"""README.md as a user reads it: short, the two commands first, every option and encoding named,
the install lines those of .ci/run, and every command it shows accepted by the tool."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import click
import pytest

from converter.cli import main
from converter.options import FORMATS

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
LINES = README.splitlines()
MAX_LINES, COMMANDS_WITHIN = 250, 60
SECTIONS = ("## Two commands", "## Looking at the result", "## Commands and options", "## Troubleshooting",
            "## Converting many files", "## Accuracy", "## Speed", "## How it works")


def test_readme_is_short_with_the_two_commands_first():
    assert len(LINES) <= MAX_LINES, len(LINES)
    head = "\n".join(LINES[:COMMANDS_WITHIN])
    assert "pip install . && poser2hanim samples/welded.obj figure.x3d" in head
    assert "pip install '.[test]' && pytest" in head


def test_readme_sections_come_in_a_users_order():
    places = [README.find(title) for title in SECTIONS]
    assert -1 not in places, [t for t, p in zip(SECTIONS, places) if p < 0]
    assert places == sorted(places)


def test_readme_names_every_conversion_option_and_encoding():
    convert = main.commands["convert"]
    flags = [p.opts[0] for p in convert.params if isinstance(p, click.Option) and p.opts[0].startswith("--")
             and p.opts[0] not in ("--help",)]
    missing = [flag for flag in flags if f"`{flag}" not in README and f"{flag}`" not in README]
    assert missing == []
    assert [f for f in FORMATS if f"`.{f}`" not in README] == []


def test_readme_installs_what_ci_installs():
    ci = (REPO / ".ci" / "run").read_text()
    apt = re.search(r"apt-get install -y -qq --no-install-recommends (.*)", ci).group(1).split()
    shown = re.search(r"apt-get install -y --no-install-recommends (.*)", README).group(1).split()
    assert shown == apt
    for folder in re.findall(r"\(cd (tests/\w+) && npm ci", ci):
        assert f"(cd {folder} && " in README, folder
    assert re.search(r"pip install '\.\[test\]' && pytest$", ci, flags=re.M)


@pytest.mark.parametrize("line", [line for line in re.findall(r"`(poser2hanim [^`]+)`", README)
                                  if " IN" not in line and "|" not in line and "..." not in line])
def test_readme_commands_name_real_commands_and_options(line):
    """Each command the README shows in running text names a command and options the tool has."""
    args = shlex.split(line)[1:]
    command = main
    while isinstance(command, click.Group):
        command, args = (command.commands[args[0]], args[1:]) if args and args[0] in command.commands \
            else (command.commands["convert"], args)
    known = {opt for p in command.params for opt in p.opts + p.secondary_opts} | {"--help", "-h"}
    assert [a for a in args if a.startswith("-") and a != "-" and a not in known] == []
