"""File formats, one module each, and the registry that picks one by file name.

Readers turn a path into a Mesh; encoders turn the X3D scene tree (the XML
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

from . import gltf, html_page, obj, wrl, x3d, x3dj, x3dv

READERS: dict[str, Callable] = {
    ".obj": obj.read,
    ".obj.gz": obj.read,
    ".glb": gltf.read,
    ".gltf": gltf.read,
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
FROM_RESULT = frozenset({".glb", ".gltf"})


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


def reader_for(path: str | Path) -> Callable | None:
    suffix = _suffix(path, READERS)
    return READERS[suffix] if suffix else None


def encoder_for(path: str | Path) -> Callable | None:
    suffix = _suffix(path, ENCODERS)
    return ENCODERS[suffix] if suffix else None


def output_files(fmt: str, result, name: str, **settings) -> dict[str, bytes]:
    """The files of the result in encoding fmt (x3d, glb, ...): {file name: bytes}, the output
    itself named ``name``, and any files that go beside it (a .gltf's NAME.bin)."""
    suffix = f".{fmt}"
    if suffix in FROM_RESULT:
        return ENCODERS[suffix](result, name=name, **settings)
    return {name: ENCODERS[suffix](result.tree, **settings)}


def companion_files(fmt: str, name: str, **settings) -> list[str]:
    """The names of the files an output named ``name`` in encoding fmt writes beside itself."""
    return gltf.companion_files(name, **settings) if f".{fmt}" in FROM_RESULT else []
