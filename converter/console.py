"""What the command prints on standard error: its messages, its progress bars, and -v's account
of a conversion."""

from __future__ import annotations

import os
import sys

import click

PROG = "poser2hanim"


class ProgressBar:
    """click's progress bar, advanced by each stage's typical share of the time; or nothing."""

    def __init__(self, source: str, active: bool):
        self._bar = None
        if active:
            from .pipeline import STAGES

            self._shares = STAGES
            self._bar = click.progressbar(length=sum(STAGES.values()), label=os.path.basename(source), file=sys.stderr,
                                          item_show_func=lambda stage: stage, show_eta=False)
        self._current = None

    def stage(self, name: str) -> None:
        if self._bar is None:
            return
        done = self._shares[self._current] if self._current else 0
        self._current = name
        self._bar.update(done, name)  # the time so far, and the stage now running

    def close(self) -> None:
        """End the bar's line, full if every stage ran, before anything else is printed."""
        if self._bar is not None:
            if self._current == "save":
                self._bar.update(self._bar.length - self._bar.pos, "done")
            self._bar.render_finish()
            self._bar = None


class FilesBar:
    """A progress bar over a batch's files when active; messages wait for it to finish, so that
    they do not break its line."""

    def __init__(self, files: int, active: bool):
        self._bar = click.progressbar(length=files, label="converting", file=sys.stderr) if active and files else None
        self._held: list[str] = []

    def say(self, messages: list[str]) -> None:
        if self._bar is None:
            for message in messages:
                say(message)
        else:
            self._held += messages

    def advance(self) -> None:
        if self._bar is not None:
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.render_finish()
            self._bar = None
        for message in self._held:
            say(message)
        self._held = []


def count(count: int, noun: str) -> str:
    """'1 problem', '2 problems'."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def error(message: str) -> None:
    click.echo(f"{PROG}: error: {message}", err=True)


def say(message: str) -> None:
    click.echo(f"{PROG}: {message}", err=True)


def describe(result, verbose: int) -> None:
    import numpy as np

    from .units import units_text, up_text

    figure, humanoid = result.figure, result.humanoid
    say(f"up: {up_text(figure.units)}")
    say(f"units: {units_text(figure.units, figure.height)}")
    placement = result.skeleton.placement
    turn = np.degrees(np.arctan2(placement[0, 2], placement[0, 0]))
    say(f"placed: turned {turn:.0f} degrees about +Y to face +Z, origin on the ground between the feet")
    say(f"parts: {len(figure.parts)}, joints: {len(humanoid.joints)}, sites: {len(humanoid.sites)}, "
         f"H-Anim {humanoid.version}, LOA {humanoid.loa}")
    if humanoid.skin is not None:
        counts = np.bincount(np.concatenate([i for i, _ in humanoid.skin.weights.values()]),
                             minlength=len(humanoid.skin.geometry.points))
        say(f"skin: {len(counts)} vertices, {int((counts > 1).sum())} weighed by 2-{counts.max()} joints")
    if result.motion is not None and result.motion.info:
        for line in result.motion.info:
            say(line)
    elif result.motion is not None:
        motion = result.motion
        moving = ", ".join(i.joint for i in motion.interpolators)
        say(f"animation: {motion.name}, {motion.cycle_interval:g} s, {len(motion.interpolators[0].key)} keys on {moving}")
        if motion.name == "salute":
            from .animate import angles_at

            for joint, angles in angles_at(humanoid, motion, 0.5).items():
                alpha, beta, gamma = angles
                say(f"  at the salute {joint}: alpha {alpha:.1f}, beta {beta:.1f}, gamma {gamma:.1f} degrees from rest")
    height = figure.height
    for joint in result.skeleton.joints.values():
        if verbose > 1 or joint.confidence < 0.5:
            say(f"  joint {joint.name} ({joint.part}): confidence {joint.confidence:.2f}, |S| {joint.boundary_size}, "
                 f"r {joint.radius / height:.1%} of the height, {joint.shape}, centre: {joint.method}")
    from .validate import NO_SCHEMA

    schema = os.path.basename(str(result.schema)) if result.schema else NO_SCHEMA
    say(f"checked: H-Anim rules, {schema}")
    if verbose > 1:
        say("seconds: " + ", ".join(f"{stage} {seconds:.2f}" for stage, seconds in result.timings.items()))
