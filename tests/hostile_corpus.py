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


def base() -> bytes:
    """A small real figure: the sample without collars and fingers."""
    return (SAMPLES / "simple.obj").read_bytes()


def lines_of(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def first_line(data: bytes, prefix: bytes) -> int:
    return next(i for i, line in enumerate(lines_of(data), 1) if line.startswith(prefix))


def corpus(folder: Path | None) -> list[Case]:
    """The cases; with a folder, their files are written there too."""
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    figure = base()
    cases: list[Case] = []

    def add(name: str, data: bytes, outcome: str, line: int | None = None, words: str = "", why: str = "",
            suffix: str = ".obj") -> None:
        if folder is not None:
            (folder / f"{name}{suffix}").write_bytes(data)
        cases.append(Case(name, f"{name}{suffix}", outcome, line, words, why))

    face = first_line(figure, b"f ")
    vertex = first_line(figure, b"v ")
    rows = lines_of(figure)

    def with_line(number: int, text: bytes) -> bytes:
        """The figure with line ``number`` (1-based) replaced."""
        changed = list(rows)
        changed[number - 1] = text
        return b"\n".join(changed)

    # nearly empty
    add("empty", b"", "error", 1, "no faces")
    add("blank_lines", b"\n\n   \n\t\n", "error", 4, "no faces")
    add("comments_only", b"# exported\n# nothing else\n", "error", 2, "no faces")
    # not text
    add("binary", bytes(range(256)) * 4, "error", 1, "binary")
    add("utf16", "v 0 0 0\nv 1 0 0\n".encode("utf-16"), "error", 1, "UTF-16")
    add("nul_byte", with_line(face + 3, b"f 1 2\x003"), "error", face + 3, "binary")
    # bad vertices
    add("nan_vertex", with_line(vertex + 4, b"v 0.1 nan 0.2"), "error", vertex + 4, "not finite")
    add("inf_vertex", with_line(vertex + 5, b"v inf 0 0"), "error", vertex + 5, "not finite")
    add("two_coordinates", with_line(vertex + 6, b"v 0.1 0.2"), "error", vertex + 6, "needs 3")
    add("letters_in_vertex", with_line(vertex + 7, b"v 0.1 abc 0.2"), "error", vertex + 7, "'abc'")
    add("huge_numbers", with_line(vertex + 8, b"v 0 1e30 0"), "ok", words="fits no unit",
        why="a finite if absurd coordinate: the size warning names the unit taken")
    # bad faces
    add("index_zero", with_line(face, b"f 0 1 2"), "error", face, "index 0")
    add("index_out_of_range", with_line(face, b"f 1 2 99999999"), "error", face, "out of range")
    add("negative_beyond_start", with_line(face, b"f -1 -2 -9999999"), "error", face, "before the first vertex")
    add("index_not_integer", with_line(face, b"f 1 2 3.5"), "error", face, "whole numbers")
    add("faces_before_vertices", b"g hip\nf 1 2 3\n" + TRIANGLE, "error", 2, "out of range")
    add("two_corner_face", with_line(face, b"f 1 2"), "error", face, "at least 3 corners")
    add("mixed_corner_forms", with_line(face, b"f 1/1 2 3"), "error", face, "mix the forms")
    add("texcoord_missing", TRIANGLE + b"g hip\nf 1/1 2/2 3/3\n", "error", 5, "texture coordinate index 1")
    add("enormous_index", with_line(face, b"f 1 2 123456789012345678901234567890"), "error", face, "")
    # bad groups
    add("no_groups", b"\n".join(r for r in rows if not r.startswith(b"g ")), "error", 1, "no known body part")
    add("only_vertices", b"\n".join(r for r in rows if r.startswith(b"v ")), "error", None, "no faces")
    add("only_unknown_groups", figure.replace(b"\ng ", b"\ng thing_"), "error", None, "no known body part")
    add("one_group", b"\n".join(r for r in rows if not r.startswith(b"g ") or r == b"g hip"), "ok",
        words="no salute", why="everything is the hip: a humanoid of one segment, no arm to salute with")
    # awkward but fine
    add("crlf", figure.replace(b"\n", b"\r\n"), "ok")
    add("cr_only", figure.replace(b"\n", b"\r"), "ok", why="classic Mac line ends")
    add("utf8_bom", b"\xef\xbb\xbf" + figure, "ok")
    add("tabs", figure.replace(b" ", b"\t"), "ok")
    add("continuations", figure.replace(b"\nv ", b"\nv \\\n", 50), "ok")
    add("missing_mtllib", b"mtllib nowhere/figure.mtl\nusemtl skin\n" + figure, "ok")
    add("xml_specials_in_names", figure.replace(b"g head", b"g head\ng <&>\"' & </X3D>"), "ok",
        words="unknown group", why="names never reach the XML unescaped")
    add("non_ascii_names", figure.replace(b"g head", "g head\ng Kopf_über_头".encode()), "ok", words="unknown group")
    add("long_name", figure.replace(b"g head", b"g head\ng " + b"n" * 20000), "ok", words="unknown group")
    add("huge_comment", b"# " + b"x" * 5_000_000 + b"\n" + figure, "ok")
    add("repeated_groups", figure + b"\ng hip\n" + b"\n".join(r for r in rows[face - 1:face + 20] if r.startswith(b"f ")) + b"\n", "ok")
    add("two_figures", figure.replace(b"g hip", b"g hip:1").replace(b"g chest", b"g chest:2"), "ok",
        words="converting figure 1 only")
    add("o_statements", figure.replace(b"\ng ", b"\no "), "ok", why="objects name the parts when there are no groups")
    add("gzip", gzip.compress(figure, mtime=0), "ok", suffix=".obj.gz")
    cut = figure.index(b"\n", len(figure) * 2 // 3)
    end = figure.index(b" ", figure.index(b" ", cut + 3) + 1)
    truncated = figure[:end]  # the file ends in the middle of a face, after its second index
    add("truncated", truncated, "error", truncated.count(b"\n") + 1, "at least 3 corners")
    add("parts_apart", _apart((SAMPLES / "unwelded.obj").read_bytes()), "ok", words="do not touch",
        why="no boundary within any sensible r")
    return cases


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
