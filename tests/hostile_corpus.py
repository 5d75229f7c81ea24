"""A corpus of broken and awkward OBJ input, each file with the outcome it must have.

    python tests/hostile_corpus.py OUTDIR

writes the files and OUTDIR/expected.json. An outcome is "ok" (a valid conversion, perhaps
with warnings) or an error: exit 1, one line naming the file and the line.
"""

from __future__ import annotations

import gzip
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
TRIANGLE = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"


@dataclass
class Case:
    name: str
    file: str
    outcome: str  # "ok" or "error"
    line: int | None = None  # the line an error must name
    words: str = ""  # what the message (or a warning) must say
    why: str = ""
    animation: bool = False  # the file is a motion clip, given as --animation to the base figure


def base() -> bytes:
    """A small real figure: the sample without collars and fingers."""
    return (SAMPLES / "simple.obj").read_bytes()


def lines_of(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def first_line(data: bytes, prefix: bytes) -> int:
    return next(i for i, line in enumerate(lines_of(data), 1) if line.startswith(prefix))


class _Cases:
    """The cases as they are added, their files written to folder when there is one."""

    def __init__(self, folder: Path | None):
        self.folder, self.cases = folder, []
        self.figure = base()
        self.rows = lines_of(self.figure)
        self.face = first_line(self.figure, b"f ")
        self.vertex = first_line(self.figure, b"v ")

    def add(self, name: str, data: bytes, outcome: str, line: int | None = None, words: str = "", why: str = "",
            suffix: str = ".obj") -> None:
        if self.folder is not None:
            (self.folder / f"{name}{suffix}").write_bytes(data)
        self.cases.append(Case(name, f"{name}{suffix}", outcome, line, words, why, animation=suffix == ".bvh"))

    def with_line(self, number: int, text: bytes) -> bytes:
        """The figure with line ``number`` (1-based) replaced."""
        changed = list(self.rows)
        changed[number - 1] = text
        return b"\n".join(changed)


def corpus(folder: Path | None) -> list[Case]:
    """The cases; with a folder, their files are written there too."""
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    cases = _Cases(folder)
    for kind in (_nearly_empty, _not_text, _bad_vertices, _bad_faces, _bad_groups, _awkward_but_fine):
        kind(cases)
    _bad_clips(cases)
    _awkward_clips(cases)
    return cases.cases


def _nearly_empty(c: _Cases) -> None:
    """Nearly empty."""
    c.add("empty", b"", "error", 1, "no faces")
    c.add("blank_lines", b"\n\n   \n\t\n", "error", 4, "no faces")
    c.add("comments_only", b"# exported\n# nothing else\n", "error", 2, "no faces")


def _not_text(c: _Cases) -> None:
    """Not text."""
    c.add("binary", bytes(range(256)) * 4, "error", 1, "binary")
    c.add("utf16", "v 0 0 0\nv 1 0 0\n".encode("utf-16"), "error", 1, "UTF-16")
    c.add("nul_byte", c.with_line(c.face + 3, b"f 1 2\x003"), "error", c.face + 3, "binary")


def _bad_vertices(c: _Cases) -> None:
    """Bad vertices."""
    c.add("nan_vertex", c.with_line(c.vertex + 4, b"v 0.1 nan 0.2"), "error", c.vertex + 4, "not finite")
    c.add("inf_vertex", c.with_line(c.vertex + 5, b"v inf 0 0"), "error", c.vertex + 5, "not finite")
    c.add("two_coordinates", c.with_line(c.vertex + 6, b"v 0.1 0.2"), "error", c.vertex + 6, "needs 3")
    c.add("letters_in_vertex", c.with_line(c.vertex + 7, b"v 0.1 abc 0.2"), "error", c.vertex + 7, "'abc'")
    c.add("huge_numbers", c.with_line(c.vertex + 8, b"v 0 1e30 0"), "ok", words="fits no unit",
          why="a finite if absurd coordinate: the size warning names the unit taken")


def _bad_faces(c: _Cases) -> None:
    """Bad faces."""
    c.add("index_zero", c.with_line(c.face, b"f 0 1 2"), "error", c.face, "index 0")
    c.add("index_out_of_range", c.with_line(c.face, b"f 1 2 99999999"), "error", c.face, "out of range")
    c.add("negative_beyond_start", c.with_line(c.face, b"f -1 -2 -9999999"), "error", c.face, "before the first vertex")
    c.add("index_not_integer", c.with_line(c.face, b"f 1 2 3.5"), "error", c.face, "whole numbers")
    c.add("faces_before_vertices", b"g hip\nf 1 2 3\n" + TRIANGLE, "error", 2, "out of range")
    c.add("two_corner_face", c.with_line(c.face, b"f 1 2"), "error", c.face, "at least 3 corners")
    c.add("mixed_corner_forms", c.with_line(c.face, b"f 1/1 2 3"), "error", c.face, "mix the forms")
    c.add("texcoord_missing", TRIANGLE + b"g hip\nf 1/1 2/2 3/3\n", "error", 5, "texture coordinate index 1")
    c.add("enormous_index", c.with_line(c.face, b"f 1 2 123456789012345678901234567890"), "error", c.face, "")


def _bad_groups(c: _Cases) -> None:
    """Bad groups."""
    c.add("no_groups", b"\n".join(r for r in c.rows if not r.startswith(b"g ")), "error", None, "one group per body part")
    c.add("only_vertices", b"\n".join(r for r in c.rows if r.startswith(b"v ")), "error", None, "no faces")
    c.add("only_unknown_groups", c.figure.replace(b"\ng ", b"\ng thing_"), "error", None, "no known body part")
    c.add("one_group", b"\n".join(r for r in c.rows if not r.startswith(b"g ") or r == b"g hip"), "ok",
          words="no salute", why="everything is the hip: a humanoid of one segment, no arm to salute with")


def _awkward_but_fine(c: _Cases) -> None:
    """Awkward but fine."""
    c.add("crlf", c.figure.replace(b"\n", b"\r\n"), "ok")
    c.add("cr_only", c.figure.replace(b"\n", b"\r"), "ok", why="classic Mac line ends")
    c.add("utf8_bom", b"\xef\xbb\xbf" + c.figure, "ok")
    c.add("tabs", c.figure.replace(b" ", b"\t"), "ok")
    c.add("continuations", c.figure.replace(b"\nv ", b"\nv \\\n", 50), "ok")
    c.add("missing_mtllib", b"mtllib nowhere/figure.mtl\nusemtl skin\n" + c.figure, "ok")
    c.add("xml_specials_in_names", c.figure.replace(b"g head", b"g head\ng <&>\"' & </X3D>"), "ok",
          words="unknown group", why="names never reach the XML unescaped")
    c.add("non_ascii_names", c.figure.replace(b"g head", "g head\ng Kopf_über_头".encode()), "ok",
          words="unknown group")
    c.add("long_name", c.figure.replace(b"g head", b"g head\ng " + b"n" * 20000), "ok", words="unknown group")
    c.add("huge_comment", b"# " + b"x" * 5_000_000 + b"\n" + c.figure, "ok")
    some_faces = b"\n".join(r for r in c.rows[c.face - 1:c.face + 20] if r.startswith(b"f "))
    c.add("repeated_groups", c.figure + b"\ng hip\n" + some_faces + b"\n", "ok")
    c.add("two_figures", c.figure.replace(b"g hip", b"g hip:1").replace(b"g chest", b"g chest:2"), "ok",
          words="converting figure 1 only")
    c.add("o_statements", c.figure.replace(b"\ng ", b"\no "), "ok",
          why="objects name the parts when there are no groups")
    c.add("gzip", gzip.compress(c.figure, mtime=0), "ok", suffix=".obj.gz")
    cut = c.figure.index(b"\n", len(c.figure) * 2 // 3)
    end = c.figure.index(b" ", c.figure.index(b" ", cut + 3) + 1)
    truncated = c.figure[:end]  # the file ends in the middle of a face, after its second index
    c.add("truncated", truncated, "error", truncated.count(b"\n") + 1, "at least 3 corners")
    c.add("parts_apart", _apart((SAMPLES / "unwelded.obj").read_bytes()), "ok", words="do not touch",
          why="no boundary within any sensible r")


def _clip() -> list[str]:
    """A small walking clip in the CMU 3ds Max skeleton (tests/support/bvh_clips.py), as its lines."""
    from support.bvh_clips import ClipSpec, bvh_text

    return bvh_text(ClipSpec(seconds=0.3, fps=30)).split("\n")


def _line_of(lines: list[str], start: str) -> int:
    return next(i for i, line in enumerate(lines, 1) if line.strip().startswith(start))


def _bvh(lines: list[str]) -> bytes:
    return "\n".join(lines).encode()


def _changed(lines: list[str], number: int, text: str) -> list[str]:
    return lines[:number - 1] + [text] + lines[number:]


def _bad_clips(c: _Cases) -> None:
    """Motion clips (--animation CLIP.bvh) that cannot be read or retargeted."""
    clip = _clip()
    motion, first = _line_of(clip, "MOTION"), _line_of(clip, "Frame Time") + 1
    hierarchy_end = motion - 1
    c.add("bvh_no_motion", _bvh(clip[:motion - 1]), "error", hierarchy_end, "no MOTION", suffix=".bvh")
    frame = clip[first + 2].split()
    c.add("bvh_short_frame", _bvh(_changed(clip, first + 3, " ".join(frame[:-1]))), "error", first + 3, "values",
          suffix=".bvh")
    c.add("bvh_long_frame", _bvh(_changed(clip, first + 3, " ".join(frame + ["1.0"]))), "error", first + 3, "values",
          suffix=".bvh")
    c.add("bvh_nan", _bvh(_changed(clip, first + 4, " ".join(frame[:5] + ["nan"] + frame[6:]))), "error", first + 4,
          "not finite", suffix=".bvh")
    c.add("bvh_infinite", _bvh(_changed(clip, first + 1, " ".join(["-inf"] + frame[1:]))), "error", first + 1,
          "not finite", suffix=".bvh")
    c.add("bvh_letters", _bvh(_changed(clip, first + 2, " ".join(frame[:3] + ["abc"] + frame[4:]))), "error",
          first + 2, "'abc'", suffix=".bvh")
    channels = _line_of(clip, "CHANNELS 3")
    c.add("bvh_unknown_channel", _bvh(_changed(clip, channels, clip[channels - 1].replace("rotation", "spin", 1))),
          "error", channels, "unknown channel", suffix=".bvh")
    frames = _line_of(clip, "Frames:")
    c.add("bvh_zero_frames", _bvh(clip[:frames - 1] + ["Frames: 0", clip[frames]]), "error", frames, "zero frames",
          suffix=".bvh")
    c.add("bvh_zero_frame_time", _bvh(_changed(clip, frames + 1, "Frame Time: 0")), "error", frames + 1, "positive",
          suffix=".bvh")
    c.add("bvh_negative_frame_time", _bvh(_changed(clip, frames + 1, "Frame Time: -0.033333")), "error", frames + 1,
          "positive", suffix=".bvh")
    last = len(clip) - 1  # the text ends in a newline
    c.add("bvh_frames_missing", _bvh(_changed(clip, frames, "Frames: 20")), "error", last, "ends after 10 of the 20",
          suffix=".bvh")
    c.add("bvh_frames_extra", _bvh(_changed(clip, frames, "Frames: 8")), "error", first + 8, "more frames than the 8",
          suffix=".bvh")
    legless = [line.replace("Hip", "Haunch").replace("Knee", "Bend") for line in clip]
    c.add("bvh_no_legs", _bvh(legless), "error", _line_of(clip, "ROOT"), "no legs", suffix=".bvh")
    spineless = [line.replace("Chest", "Trunk").replace("Neck", "Stalk").replace("Head", "Top").replace("lowerback", "tail")
                 for line in clip]
    c.add("bvh_no_spine", _bvh(spineless), "error", _line_of(clip, "ROOT"), "no spine", suffix=".bvh")


def _awkward_clips(c: _Cases) -> None:
    """Motion clips that are awkward but fine."""
    clip = _clip()
    c.add("bvh_crlf", _bvh(clip).replace(b"\n", b"\r\n"), "ok", why="the CMU clips' line ends", suffix=".bvh")
    c.add("bvh_cr_only", _bvh(clip).replace(b"\n", b"\r"), "ok", why="classic Mac line ends", suffix=".bvh")
    c.add("bvh_no_indentation", _bvh([line.strip() for line in clip]), "ok", suffix=".bvh")
    c.add("bvh_spaces_and_blank_lines", _bvh([line.replace("\t", "    ") for line in clip] + ["", "  "]), "ok",
          suffix=".bvh")
    c.add("bvh_one_frame", _bvh(_changed(clip, _line_of(clip, "Frames:"), "Frames: 1")[:_line_of(clip, "Frame Time") + 1]),
          "ok", why="a still pose: one key", suffix=".bvh")


def _apart(figure: bytes) -> bytes:
    """An unwelded figure with its head lifted far off the neck: no vertices near each other."""
    out, in_head = [], False
    vertices = [line for line in figure.split(b"\n") if line.startswith(b"v ")]
    head_vertices = set()
    for line in figure.split(b"\n"):
        if line.startswith(b"g "):
            in_head = line == b"g head"
        elif in_head and line.startswith(b"f "):
            head_vertices.update(int(token.split(b"/")[0]) for token in line.split()[1:])
    for index, line in enumerate(vertices, 1):
        if index in head_vertices:
            x, y, z = (float(t) for t in line.split()[1:4])
            line = f"v {x:.6f} {y + 0.3:.6f} {z:.6f}".encode()
        out.append(line)
    rest = [line for line in figure.split(b"\n") if not line.startswith(b"v ")]
    return b"\n".join(out + rest)


def main(argv: list[str]) -> int:
    folder = Path(argv[0] if argv else "corpus")
    cases = corpus(folder)
    (folder / "expected.json").write_text(json.dumps([asdict(c) for c in cases], indent=1))
    print(f"{len(cases)} files in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
