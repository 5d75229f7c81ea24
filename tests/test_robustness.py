"""The robustness suite's variants (tests/support/robustness.py) are what they claim: the faces
kept or moved, the shape kept, the noise's size, the reshaped body and its truth."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import sample_figure, shared_figure
from converter.extract_joints import welded_vertices
from converter.formats import obj
from converter.map_parts import map_parts
from support import robustness as rb


def _figure(name: str, shared: bool = False):
    reference = shared_figure(name) if shared else sample_figure(name)
    truth = {p: np.array(c, float) for p, c in reference.truth["joints"].items()}
    return map_parts(obj.read(reference.obj)), truth


@pytest.fixture(scope="module")
def welded():
    return _figure("welded")


@pytest.mark.parametrize("fraction", [0.3, 0.1])
def test_decimation_keeps_about_the_fraction_of_each_parts_faces(welded, fraction):
    """Every part keeps its group and about ``fraction`` of its faces (the figure within half the
    fraction either way, each part of a hundred faces or more within a factor of two); the welded
    seams stay welded."""
    figure, _ = welded
    made = map_parts(rb.decimated(figure, fraction))
    assert list(made.parts) == list(figure.parts)
    kept = {name: len(made.parts[name].faces) / len(part.faces) for name, part in figure.parts.items()}
    total = made.mesh.face_count / figure.mesh.face_count
    assert abs(total - fraction) < fraction / 2, total
    # a part with many seams (the palm, between the fingers) keeps more: its seams cluster apart
    big = {n: k for n, k in kept.items() if len(figure.parts[n].faces) >= 100}
    assert all(fraction / 2 < k < 2 * fraction for k in big.values()), big
    assert len(welded_vertices(made, "lThigh", "hip")) > 0 and len(welded_vertices(made, "lShin", "lThigh")) > 0


def test_subdivision_splits_each_n_gon_into_n_quads_and_keeps_the_shape(welded):
    figure, _ = welded
    made = map_parts(rb.subdivided(figure))
    assert made.mesh.face_count == int(figure.mesh.face_sizes().sum())
    assert np.all(made.mesh.face_sizes() == 4)
    assert np.array_equal(made.mesh.vertices[:len(figure.mesh.vertices)], figure.mesh.vertices)
    assert np.allclose(np.ptp(made.mesh.vertices, axis=0), np.ptp(figure.mesh.vertices, axis=0))
    for name, part in figure.parts.items():
        assert len(made.parts[name].faces) == int(figure.mesh.face_sizes()[part.faces].sum())
    assert len(welded_vertices(made, "lShin", "lThigh")) == 2 * len(welded_vertices(figure, "lShin", "lThigh"))


@pytest.mark.parametrize("toward", ["parent", "child"])
def test_a_recut_moves_the_ring_of_faces_on_each_seam(welded, toward):
    """Toward the child the thigh gives the hip its faces on their seam, and the seam moves to the
    thigh's next ring; toward the parent the hip gives them to the thigh."""
    figure, _ = welded
    made = map_parts(rb.recut(figure, toward))
    assert made.mesh.face_count == figure.mesh.face_count
    giver, taker = ("hip", "lThigh") if toward == "parent" else ("lThigh", "hip")
    seam = rb.seam_vertices(figure, giver, taker)
    touching = np.isin(figure.mesh.corner_vertex, seam)
    faces_touching = np.flatnonzero(np.add.reduceat(touching, figure.mesh.face_start[:-1]) > 0)
    ring = np.intersect1d(faces_touching, figure.parts[giver].faces)
    assert 0 < len(ring) < len(figure.parts[giver].faces)
    before = set(map(tuple, np.sort(figure.mesh.vertices[welded_vertices(figure, "lThigh", "hip")], axis=0)))
    after = set(map(tuple, np.sort(made.mesh.vertices[welded_vertices(made, "lThigh", "hip")], axis=0)))
    assert before.isdisjoint(after), "the seam must move off its old ring"
    assert all(len(made.parts[n].faces) > 0 for n in figure.parts)


def test_gaps_part_every_seam_and_move_only_the_seams(welded):
    figure, _ = welded
    made = map_parts(rb.gapped(figure))
    assert all(len(welded_vertices(made, p.name, p.parent)) == 0 for p in made.parts.values() if p.parent)
    old = figure.mesh.vertices
    thigh_old, thigh_new = old[figure.parts["lThigh"].vertices], made.mesh.vertices[made.parts["lThigh"].vertices]
    # the thigh's vertices off its seams stay where they were, those on them move into the thigh
    stayed = (np.linalg.norm(thigh_new[:, None] - thigh_old[None], axis=2) < 1e-12).any(axis=1)
    seams = len(rb.seam_vertices(figure, "lThigh", "hip")) + len(rb.seam_vertices(figure, "lThigh", "lShin"))
    assert np.sum(~stayed) == seams
    from scipy.spatial import cKDTree
    gap = cKDTree(made.mesh.vertices[made.parts["hip"].vertices]).query(thigh_new)[0].min()
    assert gap > 0.001 * figure.height, gap / figure.height


def test_noise_is_a_thousandth_of_the_height_root_mean_square(welded):
    figure, _ = welded
    made = rb.noisy(figure)
    offsets = np.linalg.norm(made.vertices - figure.mesh.vertices, axis=1)
    assert np.sqrt(np.mean(offsets ** 2)) == pytest.approx(0.001 * figure.height, rel=0.03)
    assert np.array_equal(rb.noisy(figure).vertices, made.vertices), "the same seed gives the same figure"


def _girth(figure, vertices, truth, part: str, child: str) -> float:
    """The median distance of the middle third of the part's vertices from its bone."""
    points = vertices[figure.parts[part].vertices]
    a, b = truth[part], truth[child]
    t = (points - a) @ (b - a) / ((b - a) @ (b - a))
    middle = points[(t > 1 / 3) & (t < 2 / 3)]
    t = t[(t > 1 / 3) & (t < 2 / 3)]
    return float(np.median(np.linalg.norm(middle - a - np.outer(t, b - a), axis=1)))


@pytest.mark.parametrize("shape, thigh", [("heavier", 1.2), ("thinner", 0.85), ("muscular", 1.15), ("child", 1.0)])
def test_a_reshaped_body_scales_its_girth_about_the_bones_and_carries_its_joints(welded, shape, thigh):
    """A thigh's middle grows about its bone by its girth factor (within 5 %: where the thighs
    touch, each follows the other's bone a little); joints move only with the limbs' lengths (the
    child's thigh 0.9 as long, its head 1.3 times as big about the skullbase), and not at all for
    girth alone."""
    figure, truth = welded
    mesh, moved, ratio = rb.reshaped(figure, truth, shape)
    before = _girth(figure, figure.mesh.vertices, truth, "lThigh", "lShin")
    after = _girth(figure, mesh.vertices, moved, "lThigh", "lShin")
    assert after / before == pytest.approx(thigh, rel=0.05)
    length = np.linalg.norm(moved["lThigh"] - moved["lShin"]) / np.linalg.norm(truth["lThigh"] - truth["lShin"])
    if shape == "child":
        assert length == pytest.approx(0.9, abs=0.01) and ratio < 0.99
        reach = [np.linalg.norm(v[figure.parts["head"].vertices] - t["head"], axis=1).max()
                 for v, t in ((figure.mesh.vertices, truth), (mesh.vertices, moved))]
        assert reach[1] / reach[0] == pytest.approx(1.3, rel=0.02)
    else:
        shift = max(np.linalg.norm(moved[p] - truth[p]) for p in truth)
        assert shift < 0.001 * figure.height and ratio == pytest.approx(1.0, abs=0.02)


def test_variants_of_a_shared_figure_keep_its_parts():
    """The Korean figures' unwelded, coarse pieces go through every variant."""
    figure, truth = _figure("KoreanCharacter06Ga", shared=True)
    for mesh in (rb.decimated(figure, 0.1), rb.subdivided(figure), rb.recut(figure, "parent"),
                 rb.recut(figure, "child"), rb.gapped(figure), rb.noisy(figure), rb.reshaped(figure, truth, "child")[0]):
        assert set(map_parts(mesh).parts) == set(figure.parts), mesh.source
