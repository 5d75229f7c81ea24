"""File formats, one module each, and the registry that picks one by file name.

Readers turn a path into a Mesh, motion readers into a Clip; encoders turn the X3D scene tree (the XML
encoding, as scene.x3d_document makes it) into bytes: ``encode(tree, **settings)``,
where settings are the output options some encoders take (``xite_url``), ignored by
the rest.  Adding a format means adding its module and one line here.  The encodings'
names are options.FORMATS.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from . import bvh, html_page, obj, wrl, x3d, x3dj, x3dv

READERS: dict[str, Callable] = {
    ".obj": obj.read,
    ".obj.gz": obj.read,
}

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
}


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


def motion_reader_for(path: str | Path) -> Callable | None:
    """The motion reader for a clip's file name (.bvh), or None."""
    suffix = _suffix(path, MOTION_READERS)
    return MOTION_READERS[suffix] if suffix else None
