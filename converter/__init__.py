"""poser2hanim: segmented Poser figures (Wavefront OBJ) to animated H-Anim humanoids in X3D.

The pipeline, one module per stage::

    formats.obj.read -> map_parts -> units.to_metres -> extract_joints
        -> build_humanoid -> write_x3d -> validate -> formats.<encoding>.encode

``convert`` runs it all on files.
"""

__version__ = "0.1.0"

from .errors import ConversionError  # noqa: E402
from .pipeline import Options, Result, convert  # noqa: E402

__all__ = ["ConversionError", "Options", "Result", "convert", "__version__"]
