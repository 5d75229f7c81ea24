"""File formats, one module each, and the registry that picks one by file name.

Readers turn a path into a Mesh, motion readers into a Clip; encoders turn the X3D scene tree (the XML
encoding, as scene.x3d_document makes it) into bytes: ``encode(tree, **settings)``,
where settings are the output options some encoders take (``xite_url``), ignored by
the rest.  The encoders in FROM_RESULT take the pipeline's result instead (its
humanoid, motion and figure) and give the output's files, ``{file name: bytes}``;
output_files calls either kind.  Adding a format means adding its module and one line
here.  The encodings' names are options.FORMATS.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..options import GLTF_FORMATS
from . import bvh, gltf, html_page, obj, wrl, x3d, x3dj, x3dv

READERS: dict[str, Callable] = {
    ".obj": obj.read,
    ".obj.gz": obj.read,
    ".glb": gltf.read,
    ".gltf": gltf.read,
}

# Readers of the X3D encodings back into the XML encoding's tree, for validation; and what each is called
SCENE_READERS: dict[str, Callable] = {
    ".x3d": x3d.read,
    ".x3dv": x3dv.read,
    ".wrl": wrl.read,
    ".x3dj": x3dj.read,
    ".json": x3dj.read,
}
SCENE_ENCODINGS = {".x3d": "XML", ".x3dv": "ClassicVRML", ".wrl": "VRML97", ".x3dj": "JSON", ".json": "JSON"}
# the first bytes of a document in each encoding, for one whose name says nothing (standard input)
SCENE_SIGNATURES = ((b"#X3D", ".x3dv"), (b"#VRML", ".wrl"), (b"{", ".x3dj"), (b"<!DOCTYPE html", ".html"),
                    (b"<html", ".html"), (b"<", ".x3d"))

# Motion readers turn a path into a Clip (model.Clip), for --animation
MOTION_READERS: dict[str, Callable] = {
    ".bvh": bvh.read,
}

ENCODERS: dict[str, Callable] = {
    ".x3d": x3d.encode,
    ".x3dv": x3dv.encode,
    ".wrl": wrl.encode,
    ".x3dj": x3dj.encode,
    ".json": x3dj.encode,
    ".html": html_page.encode,
    ".glb": gltf.encode_glb,
    ".gltf": gltf.encode_gltf,
}

# Encoders of the pipeline's result rather than of the X3D tree: glTF carries the humanoid, its
# skin and its motion in its own terms, which the X3D tree no longer holds as arrays
FROM_RESULT = frozenset(f".{f}" for f in GLTF_FORMATS)


def _suffix(path: str | Path, table: dict) -> str | None:
    name = Path(path).name.lower()
    return next((s for s in sorted(table, key=len, reverse=True) if name.endswith(s)), None)


def input_suffix(path: str | Path) -> str | None:
    """The reader's extension a file name ends in (.obj, .obj.gz), or None."""
    return _suffix(path, READERS)


def encodings() -> list[str]:
    """The output encodings by their file extension, without the dot: x3d, x3dv, wrl, ..."""
    return [suffix.lstrip(".") for suffix in ENCODERS]


def encoding_of(path: str | Path) -> str | None:
    """The encoding a file name asks for (x3d, x3dv, ...), or None."""
    suffix = _suffix(path, ENCODERS)
    return suffix.lstrip(".") if suffix else None


def _entry(path: str | Path, registry: dict[str, Callable]) -> Callable | None:
    """The registry's function for the file name's suffix, or None."""
    suffix = _suffix(path, registry)
    return registry[suffix] if suffix else None


def reader_for(path: str | Path) -> Callable | None:
    return _entry(path, READERS)


def encoder_for(path: str | Path) -> Callable | None:
    return _entry(path, ENCODERS)


def output_files(fmt: str, result, name: str, **settings) -> dict[str, bytes]:
    """The files of the result in encoding fmt (x3d, glb, ...): {file name: bytes}, the output
    itself named ``name``, and any files that go beside it (a .gltf's NAME.bin)."""
    suffix = f".{fmt}"
    if suffix in FROM_RESULT:
        return ENCODERS[suffix](result, name=name, **settings)
    return {name: ENCODERS[suffix](result.tree, **settings)}


# Encoders that write the X3D tree straight into an open binary file: the document's bytes are
# never in memory whole (bench/RUNTIME.md)
WRITERS: dict[str, Callable] = {".x3d": x3d.write}


def output_writers(fmt: str, result, name: str, **settings) -> dict[str, bytes | Callable]:
    """output_files, with the output itself as a function that writes it into an open binary file
    where its encoding has one in WRITERS."""
    suffix = f".{fmt}"
    if suffix in WRITERS:
        return {name: lambda file: WRITERS[suffix](result.tree, file, **settings)}
    return output_files(fmt, result, name, **settings)


def companion_files(fmt: str, name: str, **settings) -> list[str]:
    """The names of the files an output named ``name`` in encoding fmt writes beside itself."""
    return gltf.companion_files(name, **settings) if f".{fmt}" in FROM_RESULT else []


def scene_suffix(path: str | Path, head: bytes = b"") -> str | None:
    """The encoding of an X3D document by its name (.x3d, .x3dv, .wrl, .x3dj, .json, .html), else
    by its first bytes; None when neither tells."""
    suffix = _suffix(path, {**SCENE_READERS, **ENCODERS})
    if suffix is not None:
        return suffix
    start = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    return next((s for signature, s in SCENE_SIGNATURES if start[:len(signature)].lower() == signature.lower()), None)


def scene_reader_for(path: str | Path) -> Callable | None:
    """The reader that turns a document of this name into the XML encoding's tree, or None."""
    return _entry(path, SCENE_READERS)


def motion_reader_for(path: str | Path) -> Callable | None:
    """The motion reader for a clip's file name (.bvh), or None."""
    return _entry(path, MOTION_READERS)
