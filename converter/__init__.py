"""poser2hanim: segmented Poser figures (Wavefront OBJ) to animated H-Anim humanoids in X3D.

``convert`` runs the whole conversion on files; converter/pipeline.py lists its stages.
"""

__version__ = "0.1.0"

from .errors import ConversionError  # noqa: E402
from .options import Options  # noqa: E402

__all__ = ["ConversionError", "Options", "Result", "convert", "__version__"]
_FROM_PIPELINE = ("Result", "convert")  # loaded on first use: the command line starts without them


def __getattr__(name: str):
    """Result and convert from converter.pipeline, imported when first asked for."""
    if name in _FROM_PIPELINE:
        from . import pipeline

        return getattr(pipeline, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
