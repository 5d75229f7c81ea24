"""The joint report: each joint the converter found, with the evidence it rests on, as JSON or CSV.

Rows come from the skeleton after the whole pipeline, so centres are in the output's frame:
metres, Y up, the figure facing +Z with its origin on the ground between the feet.  r and |S|
are the boundary set's radius and size (extract_joints), so a user can see which joints to check;
method is the rule that gave the centre, and why says what it went by, or why a shape rule fell
back to the seam (e.g. "section: fallback, outline not closed").  Numbers keep the X3D document's
precision; the source and output are named as the document names its source, by file name.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from .errors import ConversionError
from .model import Skeleton
from .pipeline import Result, write_atomically
from .x3d_fields import COORDINATE_DECIMALS

REPORT_FORMATS = (".json", ".csv")
COLUMNS = ("joint", "part", "x", "y", "z", "r", "S", "shape", "confidence", "method", "why")
NUMBERS = ("x", "y", "z", "r", "confidence")  # the columns of real numbers, kept to DECIMALS
DECIMALS = COORDINATE_DECIMALS  # as the X3D document writes the joint centres: micrometres
FRAME = "metres, Y up, facing +Z, origin on the ground between the feet"


def joint_rows(skeleton: Skeleton) -> list[dict]:
    """One row per joint, the root first, in the order the pipeline found them."""
    return [
        {
            "joint": joint.name,
            "part": joint.part,
            "x": rounded(joint.centre[0]),
            "y": rounded(joint.centre[1]),
            "z": rounded(joint.centre[2]),
            "r": rounded(joint.radius),
            "S": int(joint.boundary_size),
            "shape": joint.shape,
            "confidence": rounded(joint.confidence),
            "method": joint.method,
            "why": joint.why,
        }
        for joint in skeleton.joints.values()
    ]


def rounded(value: float) -> float:
    """value to DECIMALS places, with no negative zero."""
    return round(float(value), DECIMALS) + 0.0


def report_format(path: str | Path) -> str | None:
    """'.json' or '.csv' by the file name, else None."""
    name = str(path).lower()
    return next((suffix for suffix in REPORT_FORMATS if name.endswith(suffix)), None)


def encode_report(result: Result, fmt: str, source: str = "", output: str = "") -> bytes:
    rows = joint_rows(result.skeleton)
    if fmt == ".csv":
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows({**row, **{k: f"{row[k]:.{DECIMALS}f}" for k in NUMBERS}} for row in rows)
        return text.getvalue().encode("utf-8")
    if fmt == ".json":
        document = {
            "source": source,
            "output": output,
            "frame": FRAME,
            "height": result.figure.height,
            "joints": rows,
        }
        return (json.dumps(document, indent=2) + "\n").encode("utf-8")
    raise ValueError(f"unknown report format {fmt!r}")


def write_report(path: str | Path, result: Result, source: str = "", output: str = "") -> None:
    """Write the joint report, JSON or CSV by the file name, atomically like the X3D output."""
    fmt = report_format(path)
    if fmt is None:
        raise ConversionError("a report file name must end in .json or .csv", str(path))
    write_atomically(path, encode_report(result, fmt, source, output))
