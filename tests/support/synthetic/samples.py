"""Writing synthetic figures: a Poser-style OBJ, the truth JSON of its joints, and the bundled
samples (``python -m tests.support.synthetic OUTDIR`` from the repository's root)."""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from .figure import make_figure

DECIMALS = 6  # digits after the point of every written number
OPTION_KEYS = ("height", "units", "welded", "collars", "fingers", "eyes", "arms", "pose",
               "segments", "texcoords", "normals", "quads", "seed", "up")
SAMPLES = {  # name -> make_figure options of the bundled samples
    "welded": dict(welded=True, units="pnu", texcoords=True, normals=True, segments=14),
    "unwelded": dict(welded=False, units="m", segments=14),
    "posed": dict(welded=True, units="cm", pose="sample_posed", segments=20, seed=2),
    "simple": dict(welded=True, units="m", collars=False, fingers=False, eyes=False, arms="T",
                   segments=20, seed=3),
}
COMMAND = "python -m tests.support.synthetic"  # the command that writes the samples


def _rows(arr, prefix, fmt):
    """OBJ lines ``prefix x y ...`` of an array's rows, rounded to DECIMALS."""
    arr = np.round(np.asarray(arr, float), DECIMALS) + 0.0
    row = prefix + " " + " ".join([fmt] * arr.shape[1])
    return "\n".join(row % tuple(r) for r in arr.tolist())


def _corner(has_vt, has_vn):
    """The OBJ face corner for a 1-based index k: v, v/vt, v//vn or v/vt/vn."""
    if has_vt and has_vn:
        return lambda k: f"{k}/{k}/{k}"
    if has_vt:
        return lambda k: f"{k}/{k}"
    if has_vn:
        return lambda k: f"{k}//{k}"
    return str


def write_obj(fig, path):
    """Write a Poser-style OBJ: header, all v (vt, vn) lines, then one ``g`` group per part with
    its ``f`` lines (1-based indices)."""
    lines = ["# poser2hanim synthetic figure (Poser-style segmented OBJ)",
             "# " + _options_text(fig),
             f"# {len(fig.vertices)} vertices, {len(fig.faces)} faces, {len(fig.groups)} parts, "
             f"units {fig.units}, up +{fig.up.upper()}"]
    out = ["\n".join(lines), _rows(fig.vertices, "v", "%.6f")]
    if fig.texcoords is not None:
        out.append(_rows(fig.texcoords, "vt", "%.6f"))
    if fig.normals is not None:
        out.append(_rows(fig.normals, "vn", "%.6f"))
    corner = _corner(fig.texcoords is not None, fig.normals is not None)
    for part, idx in fig.groups:
        group = [f"g {part}"]
        group.extend("f " + " ".join(corner(k) for k in (fig.faces[i] + 1).tolist()) for i in idx)
        out.append("\n".join(group))
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(out) + "\n")


def _options_text(fig):
    """The figure's options as ``key=value, ...``."""
    return ", ".join(f"{k}={fig.options[k]}" for k in OPTION_KEYS if k in fig.options)


def write_truth(fig, path):
    """Write the truth JSON (same layout as shared/models/*/truth.json)."""
    d = {
        "units": fig.units,
        "height": round(float(fig.height), DECIMALS),
        "up": "+" + fig.up.upper(),
        "joints": {p: [round(float(c), DECIMALS) + 0.0 for c in v] for p, v in fig.joints.items()},
        "skip": ["hip"],
        "source": f"poser2hanim synthetic generator ({_options_text(fig)})",
    }
    with open(path, "w", newline="\n") as fh:
        json.dump(d, fh, indent=1)
        fh.write("\n")


def write_samples(outdir):
    """Write each sample's NAME.obj and NAME.truth.json into outdir; returns (name, vertices,
    faces) of each."""
    os.makedirs(outdir, exist_ok=True)
    out = []
    for name, opts in SAMPLES.items():
        fig = make_figure(**opts)
        write_obj(fig, os.path.join(outdir, name + ".obj"))
        write_truth(fig, os.path.join(outdir, name + ".truth.json"))
        out.append((name, len(fig.vertices), len(fig.faces)))
    return out


def main(argv=None):
    """Command line: write the samples into the directory given; returns the exit status."""
    ap = argparse.ArgumentParser(prog=COMMAND,
                                 description="Write the synthetic sample figures (OBJ + truth JSON).")
    ap.add_argument("outdir", help="output directory, e.g. samples/")
    args = ap.parse_args(argv)
    for name, nv, nf in write_samples(args.outdir):
        print(f"{name}: {nv} vertices, {nf} faces")
    return 0
