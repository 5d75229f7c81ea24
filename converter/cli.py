"""The poser2hanim command: parses arguments and calls the public API."""

from __future__ import annotations

import os
import sys

import click

from . import __version__
from .errors import ConversionError
from .units import UNIT_NAMES, UP_AXES

PROG = "poser2hanim"
PROGRESS_FROM = 8 << 20  # bytes of input: smaller files convert in about a second


def _known_output(ctx, param, value):
    from .formats import ENCODERS, encoder_for

    if encoder_for(value) is None:
        raise click.BadParameter(f"the file name must end in {', '.join(ENCODERS)}")
    return value


class _ConvertByDefault(click.Group):
    """`poser2hanim IN OUT` means `poser2hanim convert IN OUT`."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h", "--version"):
            args = ["convert", *args]
        return super().parse_args(ctx, args)

    def format_usage(self, ctx, formatter):
        formatter.write_usage(PROG, "IN.obj OUT.x3d [OPTIONS]  |  COMMAND [ARGS]...")


@click.group(cls=_ConvertByDefault, context_settings={"help_option_names": ["-h", "--help"]},
             epilog="""\b
Examples:
  poser2hanim figure.obj figure.x3d
  poser2hanim figure.obj figure.x3d --units cm -v
  poser2hanim validate figure.x3d --schema ../schemas/x3d
""")
@click.version_option(__version__, prog_name=PROG)
@click.pass_context
def main(context):
    """Convert a Poser figure (Wavefront OBJ, body parts as groups) into an H-Anim humanoid in X3D.

    Run `poser2hanim COMMAND --help` for each command.
    """
    from .runtime import small_pages

    small_pages()


@main.command(epilog="""\b
Examples:
  poser2hanim convert figure.obj figure.x3d
  poser2hanim figure.obj figure.x3d --units in --up z
  poser2hanim figure.obj figure.x3d --map custom-parts.toml -v
""")
@click.argument("source", metavar="IN.obj")
@click.argument("target", metavar="OUT.x3d", callback=_known_output)
@click.option("--units", type=click.Choice(UNIT_NAMES), default="auto", show_default=True,
              help="Unit of the OBJ's numbers; auto takes the one that makes a 1.2-2.2 m person.")
@click.option("--up", type=click.Choice(UP_AXES), default="y", show_default=True, help="The OBJ's up axis.")
@click.option("--map", "part_map", type=click.Path(dir_okay=False),
              help="TOML or JSON file that extends the Poser part table.")
@click.option("--schema", type=click.Path(), envvar="POSER2HANIM_SCHEMA_DIR",
              help="X3D XSD file or folder to validate against [env: POSER2HANIM_SCHEMA_DIR].")
@click.option("--name", help="The humanoid's name (default: from the file name).")
@click.option("--animation", default="salute", show_default=True, metavar="salute|none|FILE.json",
              help="The motion: the fitted salute, none, or keyframes from a JSON file (see README).")
@click.option("-v", "--verbose", count=True, help="Say what was detected and found; twice: every joint and stage time.")
@click.option("-q", "--quiet", is_flag=True, help="Print errors only.")
@click.option("--progress/--no-progress", default=None,
              help="A progress bar when stderr is a terminal [default: for files over 8 MiB].")
def convert(source, target, units, up, part_map, schema, name, animation, verbose, quiet, progress):
    """Convert IN.obj into the H-Anim humanoid OUT.x3d, checked before it is written."""
    from .pipeline import Options, convert as run

    options = Options(units=units, up=up, part_map=part_map, schema=schema, name=name, animation=animation)
    if progress is None:
        progress = not quiet and _size(source) >= PROGRESS_FROM
    progress = progress and sys.stderr.isatty()  # never into logs and pipes
    bar = _ProgressBar(source, progress)
    result = _run(lambda: run(source, target, options, bar.stage), before_error=bar.close)
    bar.close()
    if not quiet:
        for warning in result.warnings:
            _say(f"warning: {warning}")
    if verbose:
        _describe(result, verbose)


@main.command(epilog="""\b
Examples:
  poser2hanim validate figure.x3d
  poser2hanim validate out/*.x3d --schema /path/to/x3d-schemas
""")
@click.argument("files", nargs=-1, required=True, metavar="FILE...")
@click.option("--schema", type=click.Path(), envvar="POSER2HANIM_SCHEMA_DIR",
              help="X3D XSD file or folder [env: POSER2HANIM_SCHEMA_DIR].")
@click.option("-q", "--quiet", is_flag=True, help="Print problems only.")
def validate(files, schema, quiet):
    """Check X3D files: the H-Anim rules, and the official X3D XML Schema when one is available."""
    from .validate import validate_file

    failed = 0
    for path in files:
        report = _run(lambda: validate_file(path, schema), exit_on_error=False)
        if report is None or not report.ok:
            failed += 1
        if report is None:
            continue
        for problem in report.problems:
            click.echo(f"{path}:{problem.line or 0}: {problem.message}", err=True)
        if not quiet:
            checked = f"X3D schema {os.path.basename(report.schema)}" if report.schema else "no X3D schema found"
            verdict = "valid" if report.ok else f"{len(report.problems)} problems"
            click.echo(f"{path}: {verdict} (H-Anim rules, {checked}; {report.joints} joints)")
    sys.exit(1 if failed else 0)


@main.command(epilog="""\b
Examples:
  poser2hanim pose figure.obj raised.obj --angles raise-arm.json
  echo '{"r_shoulder": [0, 0, -90], "lForeArm": {"euler": [0, 40, 0]}}' > a.json

Angles: joint (H-Anim or Poser part name) -> [alpha, beta, gamma] degrees about the joint's own
axes, R = Rot(z,gamma) Rot(y,beta) Rot(x,alpha); or {"axis_angle": [x, y, z, radians]}.
""")
@click.argument("source", metavar="IN.obj")
@click.argument("target", metavar="OUT.obj")
@click.option("--angles", "angles", required=True, type=click.Path(dir_okay=False), help="JSON file of joint rotations.")
@click.option("--up", type=click.Choice(UP_AXES), default="y", show_default=True, help="The OBJ's up axis.")
@click.option("--map", "part_map", type=click.Path(dir_okay=False), help="TOML or JSON file that extends the part table.")
def pose(source, target, angles, up, part_map):
    """Pose IN.obj by joint angles with the rigid skin and write OUT.obj, in the same units and axes."""
    from .pose import pose_file

    _run(lambda: pose_file(source, target, angles, up, part_map))


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


class _ProgressBar:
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


def _run(action, exit_on_error: bool = True, before_error=lambda: None):
    try:
        return action()
    except ConversionError as e:
        message = str(e)
    except MemoryError:
        message = "out of memory"
    except OSError as e:
        message = f"{e.filename or ''}: {e.strerror}" if e.filename else str(e)
    except Exception as e:  # a bug: still one line, with the traceback on request
        if os.environ.get("POSER2HANIM_DEBUG"):
            raise
        message = f"internal error: {type(e).__name__}: {e} (set POSER2HANIM_DEBUG=1 for details)"
    before_error()
    _error(message)
    if exit_on_error:
        sys.exit(1)
    return None


def _error(message: str) -> None:
    click.echo(f"{PROG}: error: {message}", err=True)


def _say(message: str) -> None:
    click.echo(f"{PROG}: {message}", err=True)


def _describe(result, verbose: int) -> None:
    figure, humanoid = result.figure, result.humanoid
    units = figure.units
    how = "detected" if units.detected else "given"
    _say(f"units: {units.name} ({how}), height {units.height_in_units:g} {units.name} = {figure.height:.3f} m")
    _say(f"parts: {len(figure.parts)}, joints: {len(humanoid.joints)}, sites: {len(humanoid.sites)}")
    if result.motion is not None:
        motion = result.motion
        moving = ", ".join(i.joint for i in motion.interpolators)
        _say(f"animation: {motion.name}, {motion.cycle_interval:g} s, {len(motion.interpolators[0].key)} keys on {moving}")
        if motion.name == "salute":
            from .animate import angles_at

            for joint, angles in angles_at(humanoid, motion, 0.5).items():
                alpha, beta, gamma = angles
                _say(f"  at the salute {joint}: alpha {alpha:.1f}, beta {beta:.1f}, gamma {gamma:.1f} degrees from rest")
    height = figure.height
    for joint in result.skeleton.joints.values():
        if verbose > 1 or joint.confidence < 0.5:
            _say(f"  joint {joint.name} ({joint.part}): confidence {joint.confidence:.2f}, |S| {joint.boundary_size}, "
                 f"r {joint.radius / height:.1%} of the height, {joint.shape}")
    schema = os.path.basename(str(result.schema)) if result.schema else "no X3D schema found"
    _say(f"checked: H-Anim rules, {schema}")
    if verbose > 1:
        _say("seconds: " + ", ".join(f"{stage} {seconds:.2f}" for stage, seconds in result.timings.items()))
