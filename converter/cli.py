"""The poser2hanim command: parses arguments and calls the public API."""

from __future__ import annotations

import json
import os
import sys

import click

from . import __version__
from .console import PROG, FilesBar, ProgressBar, count, describe, error, say
from .errors import ConversionError
from .options import (ANIMATIONS, FORMATS, GLTF_BUFFERS, GLTF_FORMATS, KEY_TOLERANCE, MOTION_FILE_SUFFIX,
                      MOTION_NODES, REST_POSES, SCHEMA_URL, SKINS, UNITS, UP_AXES, X3D_VERSIONS, Options, is_motion_clip)
from .options import MAX_INPUT

PROGRESS_FROM = 8 << 20  # bytes of input: smaller files convert in about a second
COMPLETE_VAR = "_POSER2HANIM_COMPLETE"  # click's: _{PROG}_COMPLETE
SHELLS = ("bash", "zsh", "fish")  # the shells `completion` writes a script for
REPORT_KINDS = ("json", "csv")  # batch's --report: each file's joint report as OUTDIR/<stem>.joints.<kind>
DEFAULTS = Options()
DEFAULT_FORMAT = FORMATS[0]  # where no file name gives the encoding
WRL_X3D_VERSION = "3.3"  # .wrl carries H-Anim 1.1 (VRML97), whose names are --x3d-version 3.3's
INTERRUPTED = 130  # the exit code of a run stopped by Ctrl-C: 128 + SIGINT
SIZE_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}  # --max-input's suffixes, binary


def _known_output(ctx, param, value):
    from .formats import ENCODERS, encoder_for

    if value != "-" and encoder_for(value) is None:
        raise click.BadParameter(f"the file name must end in {', '.join(ENCODERS)}, or be - for standard output")
    return value


def _animation(ctx, param, value):
    """A built-in motion, or a file whose reader decides (a typo is no file, so a usage error)."""
    if value is None or value in ANIMATIONS or os.path.isfile(value):
        return value
    raise click.BadParameter(f"{value!r} is no built-in motion and no file: use {param.metavar}")


def _byte_size(ctx, param, value):
    """A size in bytes from 123, 500M, 2G, 1.5GiB (k, M, G, T: binary multiples)."""
    text = str(value).strip().lower().removesuffix("ib").removesuffix("b")
    unit = text[-1:] if text[-1:] in SIZE_UNITS else ""
    try:
        size = float(text[:len(text) - len(unit)]) * SIZE_UNITS[unit]
    except ValueError:
        size = -1
    if not 0 < size < float("inf"):
        raise click.BadParameter(f"{value!r} is no size: give bytes, or a number with k, M, G or T (2G)")
    return int(size)


def _ending_in(*suffixes: str):
    def check(ctx, param, value):
        if value is not None and not value.lower().endswith(suffixes):
            raise click.BadParameter(f"the file name must end in {' or '.join(suffixes)}")
        return value
    return check


class _ConvertByDefault(click.Group):
    """`poser2hanim IN OUT` means `poser2hanim convert IN OUT`; usage errors are one line and a hint,
    and Ctrl-C exits 130 (128 + SIGINT, as shells report it)."""

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            done = super().main(*args, standalone_mode=False, **kwargs)
        except click.exceptions.NoArgsIsHelpError as e:
            e.show()
            sys.exit(e.exit_code)
        except click.UsageError as e:
            error(e.format_message())
            hint = f"{e.ctx.command_path} --help" if e.ctx is not None else f"{PROG} --help"
            click.echo(f"Try '{hint}' for help.", err=True)
            sys.exit(e.exit_code)
        except click.ClickException as e:
            error(e.format_message())
            sys.exit(e.exit_code)
        except (click.exceptions.Abort, KeyboardInterrupt):
            sys.exit(INTERRUPTED)
        sys.exit(done if isinstance(done, int) else 0)

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h", "--version"):
            args = ["convert", *args]
        return super().parse_args(ctx, args)

    def format_usage(self, ctx, formatter):
        formatter.write_usage(PROG, "IN.obj OUT.x3d [OPTIONS]  |  COMMAND [ARGS]...")


@click.group(cls=_ConvertByDefault, context_settings={"help_option_names": ["-h", "--help"]},
             epilog=f"""\b
Examples:
  poser2hanim figure.obj figure.x3d
  poser2hanim figure.obj figure.x3d --units cm -v --report joints.csv --preview check.png
  poser2hanim - figure.x3d < figure.obj
  poser2hanim figure.obj - --format x3dv | gzip > figure.x3dv.gz
  poser2hanim batch library/*.obj -o out -j 4
  poser2hanim inspect figure.obj --json
  poser2hanim validate figure.x3d --schema ../schemas/x3d
  poser2hanim pose figure.obj raised.obj --angles raise-arm.json
  poser2hanim schema fetch && poser2hanim schema path
\b
Shell completion (bash, zsh or fish), e.g. in ~/.bashrc:
  eval "$(poser2hanim completion bash)"
which is the same as eval "$({COMPLETE_VAR}=bash_source poser2hanim)".
""")
@click.version_option(__version__, prog_name=PROG)
@click.pass_context
def main(context):
    """Convert a Poser figure (Wavefront OBJ, body parts as groups) into an H-Anim humanoid in X3D.

    Run `poser2hanim COMMAND --help` for each command.
    """
    from .runtime import tune_memory

    tune_memory()


# The options of a conversion: convert and batch take the same list

_UNITS = click.option("--units", type=click.Choice(UNITS), default=DEFAULTS.units, show_default=True,
                      help="Unit of the OBJ's numbers; auto takes the one that makes a 1.2-2.2 m adult, else a "
                           "0.5-1.2 m child.")
_UP = click.option("--up", type=click.Choice(UP_AXES), default=DEFAULTS.up,
                   help="The OBJ's up axis [default: the axis the figure stands along, from its feet to its head].")
_MAP = click.option("--map", "part_map", type=click.Path(dir_okay=False),
                    help="TOML or JSON file that extends the Poser part table.")
_X3D_VERSION = click.option("--x3d-version", type=click.Choice(X3D_VERSIONS), default=DEFAULTS.x3d_version,
                            show_default=True,
                            help="3.3: H-Anim 1.0 (ISO/IEC 19774:2006); 4.0: HAnim 2.0 names, loa, skeletalConfiguration.")
CONVERSION_OPTIONS = (
    _UNITS,
    _UP,
    _MAP,
    click.option("--schema", type=click.Path(), envvar="POSER2HANIM_SCHEMA_DIR",
                 help="X3D XSD file or folder to validate against [env: POSER2HANIM_SCHEMA_DIR; "
                      "default: the cache that `schema fetch` fills]."),
    _X3D_VERSION,
    click.option("--skin", type=click.Choice(SKINS), default=DEFAULTS.skin, show_default=True,
                 help="segments: a rigid mesh per segment; skinned: one skin mesh weighted to the joints."),
    click.option("--smooth-weights", is_flag=True, help="With --skin skinned: blend the weights across the seams."),
    click.option("--rest-pose", type=click.Choice(REST_POSES), default=DEFAULTS.rest_pose, show_default=True,
                 help="The default pose: as modelled; H-Anim's (arms down the sides); or arms out level. "
                      "hanim and tpose keep the modelled posture as the joints' initial rotations."),
    click.option("--xite-url", metavar="URL", help="For .html: the X_ITE script to load [default: its public CDN]."),
    click.option("--name", help="The humanoid's name (default: from the file name)."),
    click.option("--animation", default=DEFAULTS.animation, show_default=True, callback=_animation,
                 metavar="|".join((*ANIMATIONS, "FILE.json", f"CLIP{MOTION_FILE_SUFFIX}")),
                 help="The motion: the fitted salute, none, keyframes from a JSON file, or a motion-capture "
                      "clip retargeted onto the figure (see README)."),
    # motion capture (--animation CLIP.bvh)
    click.option("--motion-map", type=click.Path(dir_okay=False), metavar="FILE",
                 help="With a .bvh clip: TOML or JSON file that names the clip's joints as H-Anim joints."),
    click.option("--key-tolerance", type=click.FloatRange(min=0), default=KEY_TOLERANCE, show_default=True,
                 metavar="DEG", help="With a .bvh clip: drop keys that their neighbours reproduce within this many "
                                     "degrees (the root's path: within DEG % of the height); 0 keeps every frame."),
    click.option("--motion-node", type=click.Choice(MOTION_NODES), default=DEFAULTS.motion_node, show_default=True,
                 help="X3D 4.0: the motion as interpolators and ROUTEs, or as one HAnimMotion node."),
    click.option("--gltf-buffer", type=click.Choice(GLTF_BUFFERS), default=DEFAULTS.gltf_buffer, show_default=True,
                 help="For .gltf: its binary data as a data URI inside it, or beside it as NAME.bin."),
    click.option("--format", "output_format", type=click.Choice(FORMATS),
                 help="The encoding where no file name gives one: OUT - (standard output) of convert, "
                      "every output of batch [default: x3d]."),
    click.option("-v", "--verbose", count=True, help="Say what was detected and found; twice: every joint and stage time."),
    click.option("-q", "--quiet", is_flag=True, help="Print errors only."),
    click.option("--progress/--no-progress", default=None,
                 help="A progress bar when stderr is a terminal [default: convert, for files over 8 MiB; batch, always]."),
    # input limits
    click.option("--max-input", default=f"{MAX_INPUT >> 30}G", show_default=True, callback=_byte_size, metavar="SIZE",
                 help="Refuse an OBJ whose text (a .obj.gz's, inflated) is larger: 500M, 2G, 8G."),
)


def conversion_options(command):
    for option in reversed(CONVERSION_OPTIONS):
        command = option(command)
    return command


def _options(fmt: str, units, up, part_map, schema, x3d_version, skin, smooth_weights, rest_pose, xite_url, name,
             animation, motion_map, key_tolerance, motion_node, gltf_buffer=DEFAULTS.gltf_buffer,
             max_input=MAX_INPUT) -> Options:
    """The pipeline's Options from the conversion options, after the checks that need several of them."""
    if smooth_weights and skin != "skinned":
        raise click.UsageError("--smooth-weights needs --skin skinned")
    if fmt == "wrl" and x3d_version != WRL_X3D_VERSION:
        raise click.UsageError(".wrl carries H-Anim 1.1 (VRML97): use --x3d-version 3.3")
    _check_gltf_options(fmt, xite_url, gltf_buffer)
    _check_motion_options(animation, motion_map, key_tolerance, motion_node, x3d_version)
    return Options(units=units, up=up, part_map=part_map, schema=schema, name=name, animation=animation,
                   x3d_version=x3d_version, skin=skin, smooth_weights=smooth_weights, xite_url=xite_url,
                   rest_pose=rest_pose, gltf_buffer=gltf_buffer, motion_map=motion_map, key_tolerance=key_tolerance,
                   motion_node=motion_node, max_input=max_input)


def _check_gltf_options(fmt: str, xite_url, gltf_buffer: str) -> None:
    """The options that mean nothing for the encoding: the X_ITE page's script for glTF, and where a
    .gltf keeps its buffer for any other encoding."""
    if fmt in GLTF_FORMATS and xite_url is not None:
        raise click.UsageError(f"--xite-url is for .html pages; .{fmt} is glTF, which loads no X_ITE")
    if gltf_buffer != DEFAULTS.gltf_buffer and fmt != "gltf":
        raise click.UsageError(f"--gltf-buffer {gltf_buffer} is for .gltf output, not .{fmt}")


def _check_motion_options(animation, motion_map, key_tolerance, motion_node, x3d_version) -> None:
    """The motion-capture options that need a clip, and HAnimMotion that needs X3D 4.0."""
    clip = is_motion_clip(animation)
    if motion_map is not None and not clip:
        raise click.UsageError(f"--motion-map needs --animation CLIP{MOTION_FILE_SUFFIX}")
    if key_tolerance != KEY_TOLERANCE and not clip:
        raise click.UsageError(f"--key-tolerance needs --animation CLIP{MOTION_FILE_SUFFIX}")
    if motion_node != MOTION_NODES[0] and x3d_version != "4.0":
        raise click.UsageError(f"--motion-node {motion_node} needs --x3d-version 4.0: X3D 3.3 has no HAnimMotion")


@main.command(epilog="""\b
Examples:
  poser2hanim convert figure.obj figure.x3d
  poser2hanim figure.obj figure.x3d --units in --up z
  poser2hanim figure.obj figure.x3d --map custom-parts.toml -v
  poser2hanim figure.obj figure.x3d --report joints.json --preview check.png
  poser2hanim - figure.x3d < figure.obj
  poser2hanim figure.obj - --format x3dv > figure.x3dv
""")
@click.argument("source", metavar="IN.obj")
@click.argument("target", metavar="OUT.x3d", callback=_known_output)
@conversion_options
@click.option("--report", type=click.Path(dir_okay=False), callback=_ending_in(".json", ".csv"),
              metavar="FILE.json|FILE.csv",
              help="Also write each joint's part, centre (metres, the output's frame), r, |S|, shape and confidence.")
@click.option("--preview", type=click.Path(dir_okay=False), callback=_ending_in(".png"), metavar="FILE.png",
              help="Also draw the figure from the front and the side with its skeleton (needs matplotlib).")
def convert(source, target, report, preview, verbose, quiet, progress, output_format, **settings):
    """Convert IN.obj into the H-Anim humanoid OUT.x3d, checked before it is written.

    OUT's extension picks the encoding: .x3d XML, .x3dv ClassicVRML, .wrl VRML97 with the
    H-Anim 1.1 PROTOs, .x3dj or .json X3D JSON, .html a page that shows it in X_ITE;
    .glb or .gltf glTF 2.0, a skinned figure for Blender, three.js and game engines.
    IN - reads standard input; OUT - writes standard output (in --format, default x3d), and only
    once the whole document is made and valid.
    """
    from .formats import encoding_of
    from .jobs import Extras, named_twice, run_conversion

    clash = named_twice({"IN": source, "OUT": target, "--report": report, "--preview": preview})
    if clash:
        raise click.UsageError(clash)
    fmt = (output_format or DEFAULT_FORMAT) if target == "-" else encoding_of(target)
    if target != "-" and output_format and output_format != fmt:
        raise click.UsageError(f"--format {output_format} disagrees with OUT's extension .{fmt}")
    if target == "-" and settings.get("gltf_buffer") != DEFAULTS.gltf_buffer:
        raise click.UsageError(f"--gltf-buffer {settings['gltf_buffer']} writes NAME.bin beside OUT: "
                               "give OUT a file name, not -")
    _require_piped_stdin(source)
    options = _options(fmt, **settings)
    if progress is None:
        progress = not quiet and _size(source) >= PROGRESS_FROM
    progress = progress and sys.stderr.isatty()  # never into logs and pipes
    bar = ProgressBar(source, progress)
    result = _run(lambda: run_conversion(source, target, options, fmt, Extras(report, preview), bar.stage),
                  before_error=bar.close)
    bar.close()
    if not quiet:
        for warning in result.warnings:
            say(f"warning: {warning}")
    if verbose:
        describe(result, verbose)


@main.command(epilog="""\b
Examples:
  poser2hanim batch library/*.obj -o out
  poser2hanim batch library/ -o out -j 4 --format x3dv --report csv -v
  poser2hanim batch a.obj b.obj.gz -o out --x3d-version 4.0 --preview
""")
@click.argument("sources", nargs=-1, required=True, metavar="IN...")
@click.option("-o", "--output-dir", "outdir", required=True, type=click.Path(file_okay=False), metavar="OUTDIR",
              help="Where the outputs go, as OUTDIR/<stem>.<format> (made if missing).")
@click.option("-j", "--jobs", type=click.IntRange(1), metavar="N",
              help="Files converted at once, each in its own process [default: one per core].")
@conversion_options
@click.option("--report", type=click.Choice(REPORT_KINDS),
              help="Also write each file's joint report as OUTDIR/<stem>.joints.json or .csv.")
@click.option("--preview", is_flag=True, help="Also draw each file as OUTDIR/<stem>.png (needs matplotlib).")
@click.option("-r", "--recursive", is_flag=True,
              help="Also the OBJ files in a folder's subfolders, each output in the same subfolder of OUTDIR.")
def batch(sources, outdir, jobs, report, preview, recursive, verbose, quiet, progress, output_format, **settings):
    """Convert many OBJ files (a folder: its OBJ files; -r: its subfolders' too) into OUTDIR, in
    parallel, past bad files.

    Ends with a summary: how many were converted and how many failed, each failure as
    FILE:LINE: message. Exits 1 if any failed. Two inputs with one stem (a/body.obj,
    b/body.obj): the first is converted, the later ones fail; nothing is overwritten.
    """
    from .batch import input_files, plan, prepare_output_dir, run_batch

    if "-" in sources:
        raise click.UsageError("batch reads files, not standard input: use `poser2hanim - OUT` for that")
    fmt = output_format or DEFAULT_FORMAT
    options = _options(fmt, **settings)
    if preview:
        from .preview import require_matplotlib

        _run(require_matplotlib)
    inputs, empty = _run(lambda: input_files(sources, recursive))
    if not quiet:
        for note in empty:
            say(f"warning: {note}")
    _run(lambda: prepare_output_dir(outdir))
    tasks = plan(inputs, outdir, fmt, report, preview)
    bar = FilesBar(len(tasks), (not quiet if progress is None else progress) and sys.stderr.isatty())

    def done(outcome):
        if not quiet:
            bar.say([f"warning: {outcome.source}: {warning}" for warning in outcome.warnings])
        if verbose and outcome.ok:
            bar.say([f"{outcome.source} -> {outcome.target} ({outcome.seconds:.1f} s, process {outcome.process}, "
                     f"{count(outcome.threads, 'thread')})"])
        bar.advance()

    summary = _run(lambda: run_batch(tasks, options, jobs, done))
    bar.close()
    for outcome in summary.failed:
        error(outcome.error)
    if not quiet or summary.failed:
        jobs_text = f", {summary.jobs} at a time" if verbose else ""
        say(f"{len(summary.converted)} converted, {len(summary.failed)} failed{jobs_text}")
    sys.exit(1 if summary.failed else 0)


@main.command(epilog="""\b
Examples:
  poser2hanim inspect figure.obj
  poser2hanim inspect figure.obj --json | jq '.parts[] | select(.seam.welded | not) | .part'
  poser2hanim inspect - --units cm < figure.obj
""")
@click.argument("source", metavar="IN.obj")
@_UNITS
@_UP
@_MAP
@_X3D_VERSION
@click.option("--json", "as_json", is_flag=True, help="Print JSON (stable keys) instead of text.")
def inspect(source, units, up, part_map, x3d_version, as_json):
    """Show what a conversion would find: parts and their H-Anim joints, unknown groups, units and
    height, the level of articulation (LOA), which seams are welded, and the warnings."""
    from .inspection import format_text, inspect_figure

    _require_piped_stdin(source)
    options = Options(units=units, up=up, part_map=part_map, x3d_version=x3d_version)
    facts = _run(lambda: inspect_figure(source, options))
    click.echo(json.dumps(facts, indent=2) if as_json else format_text(facts), nl=as_json)


@main.command(epilog="""\b
Examples:
  poser2hanim validate figure.x3d
  poser2hanim validate out/*.x3d out/*.x3dv --schema /path/to/x3d-schemas
  poser2hanim figure.obj - | poser2hanim validate -
""")
@click.argument("files", nargs=-1, required=True, metavar="FILE...")
@click.option("--schema", type=click.Path(), envvar="POSER2HANIM_SCHEMA_DIR",
              help="X3D XSD file or folder [env: POSER2HANIM_SCHEMA_DIR].")
@click.option("-q", "--quiet", is_flag=True, help="Print problems only.")
def validate(files, schema, quiet):
    """Check X3D files (- reads standard input): the H-Anim rules, and the official X3D XML Schema
    when one is available. .x3dv, .wrl, .x3dj and .json are read back and checked by the same
    H-Anim rules (the XSD is the XML encoding's); an .html page cannot be checked."""
    from .validate import Uncheckable, validate_file

    failed = 0
    for path in files:
        try:
            report = _run(lambda: validate_file(path, schema), exit_on_error=False, passed=(Uncheckable,))
        except Uncheckable as e:
            raise click.UsageError(str(e)) from None
        if report is None or not report.ok:
            failed += 1
        if report is None:
            continue
        for problem in report.problems + report.warnings:
            where = f"{report.source}:{problem.line}" if problem.line else report.source
            click.echo(f"{where}: {'warning: ' if problem.warning else ''}{problem.message}", err=True)
        if not quiet:
            verdict = "valid" if report.ok else count(len(report.problems), "problem")
            if report.warnings:
                verdict += ", " + count(len(report.warnings), "warning")
            click.echo(f"{report.source}: {verdict} (H-Anim rules, {report.checked}; {report.joints} joints)")
    sys.exit(1 if failed else 0)


@main.command(epilog="""\b
Examples:
  poser2hanim pose figure.obj raised.obj --angles raise-arm.json
  poser2hanim pose figure.obj - --angles wave.json --at 1 > waving.obj
  echo '{"r_shoulder": [0, 0, -90], "lForeArm": [0, -90, 0]}' > raise-arm.json
  echo '{"rShin": {"euler": [0, 70, 0]}}' > bend-knee.json

Angles: joint (H-Anim or Poser part name) -> [alpha, beta, gamma] degrees about the joint's own
axes, R = Rot(z,gamma) Rot(y,beta) Rot(x,alpha); or {"axis_angle": [x, y, z, radians]}. A
joint's X runs from its parent joint to it, Z is as near the figure's front (+Z) as it can be,
Y = Z x X. So beta swings the bone below the joint forward (negative) or back (positive):
negative beta flexes the elbow (the hand toward the shoulder, in front) and swings the thigh
forward; positive beta flexes the knee (the heel toward the buttock). gamma swings the bone sideways:
r_shoulder [0, 0, -90] and l_shoulder [0, 0, 90] raise the arms out to the sides; alpha twists
a bone about itself. A file of --animation keyframes ("joints") poses as it plays at --at
seconds.
""")
@click.argument("source", metavar="IN.obj")
@click.argument("target", metavar="OUT.obj")
@click.option("--angles", "angles", required=True, type=click.Path(dir_okay=False),
              help="JSON file of joint rotations, or of --animation keyframes.")
@click.option("--at", type=click.FloatRange(0), metavar="SECONDS",
              help="With a keyframe file: the time to pose it at [default: 0, its first keys].")
@_UP
@click.option("--map", "part_map", type=click.Path(dir_okay=False), help="TOML or JSON file that extends the part table.")
def pose(source, target, angles, at, up, part_map):
    """Pose IN.obj by joint angles with the rigid skin and write OUT.obj, in the same units and axes.
    IN - reads standard input, OUT - writes standard output."""
    from .jobs import named_twice
    from .pose import pose_file

    clash = named_twice({"IN": source, "OUT": target, "--angles": angles})
    if clash:
        raise click.UsageError(clash)
    _require_piped_stdin(source)
    _run(lambda: pose_file(source, target, angles, up, part_map, at))


@main.group(epilog="""\b
Examples:
  poser2hanim schema fetch
  poser2hanim schema fetch --from https://mirror.example.org/x3d/
  poser2hanim schema path
""")
def schema():
    """The official X3D XML Schemas: fetch them into the cache, where convert and validate find
    them from then on, or show where they are."""


@schema.command("fetch", epilog="""\b
Examples:
  poser2hanim schema fetch
  poser2hanim schema fetch --from /media/usb/x3d-schemas     # offline: a copy of the files
  poser2hanim schema fetch --from file:///opt/x3d-schemas/
""")
@click.option("--from", "base_url", metavar="URL|DIR", default=SCHEMA_URL, show_default=True,
              help="Where x3d-3.3.xsd and x3d-4.0.xsd are, with the files they include: an https://, "
                   "http:// or file:// URL, or a folder.")
@click.option("-v", "--verbose", is_flag=True, help="Name each file as it is downloaded.")
@click.option("-q", "--quiet", is_flag=True, help="Print errors only.")
def schema_fetch(base_url, verbose, quiet):
    """Download x3d-3.3.xsd, x3d-4.0.xsd and every file they include or import into the cache.

    The cache is replaced only by a whole set that compiles: a failed download leaves it as it was.
    """
    from .fetch_schemas import fetch_schemas
    from .validate import cache_dir

    names = _run(lambda: fetch_schemas(base_url, say=say if verbose else lambda message: None))
    if not quiet:
        say(f"{len(names)} files in {cache_dir()}")


@schema.command("path", epilog="""\b
Examples:
  poser2hanim schema path
  ls "$(poser2hanim schema path | head -1)"
""")
def schema_path():
    """Print the cache folder, then whether each schema is there and which file validation uses."""
    from .fetch_schemas import schema_status

    status = schema_status()
    click.echo(status["folder"])
    for name, present in status["present"].items():
        used = status["in_use"][name]
        click.echo(f"{name}: {'present' if present else 'missing'}; validation uses {used or 'no X3D schema'}")
    if status["from"]:
        click.echo(f"fetched {status['fetched']} from {status['from']}")


@main.command(epilog=f"""\b
Examples:
  eval "$(poser2hanim completion bash)"        # in ~/.bashrc
  eval "$(poser2hanim completion zsh)"         # in ~/.zshrc
  poser2hanim completion fish > ~/.config/fish/completions/poser2hanim.fish
\b
The scripts ask poser2hanim itself, through ${COMPLETE_VAR}:
{COMPLETE_VAR}=bash_source poser2hanim prints the bash script too.
""")
@click.argument("shell", type=click.Choice(SHELLS))
def completion(shell):
    """Print the script that completes poser2hanim's commands, options and file names in SHELL."""
    from click.shell_completion import get_completion_class

    click.echo(get_completion_class(shell)(main, {}, PROG, COMPLETE_VAR).source(), nl=False)


def _require_piped_stdin(source: str) -> None:
    if source == "-" and (sys.stdin is None or sys.stdin.isatty()):
        raise click.UsageError("IN is - but standard input is a terminal: pipe or redirect an OBJ file into it")


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def _run(action, exit_on_error: bool = True, before_error=lambda: None, passed: tuple = ()):
    """action(), or its error as one line and exit 1 (None without exit_on_error); errors of the
    types in passed are raised to the caller instead."""
    from .jobs import one_line

    try:
        return action()
    except passed:
        raise
    except (ConversionError, MemoryError, OSError) as e:
        message = one_line(e)
    except Exception as e:  # a bug: still one line, with the traceback on request
        if os.environ.get("POSER2HANIM_DEBUG"):
            raise
        message = one_line(e)
    before_error()
    error(message)
    if exit_on_error:
        sys.exit(1)
    return None
