"""The geometry the stages share, against independent models: the nearest points
(geometry.NearestTree, pykdtree's KD-tree) against scipy's cKDTree; the edges' connected runs
(geometry.edge_loops, component_labels) against scipy's csgraph, on random graphs and on the rims
of the real figures' parts; and the closed sections of a limb, all planes at once
(geometry.closed_section_centres), against plane_cut, is_closed and outline_centre plane by plane."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from conftest import SAMPLES, require_shared, shared_models
from converter.formats import obj
from converter.geometry import (NearestTree, closed_section_centres, component_labels, edge_loops, is_closed, limb_axis,
                                open_edges, outline_centre, plane_cut)
from converter.map_parts import map_parts
from converter.scene import X3D_VERSIONS


def scipy_loops(edges: np.ndarray) -> list[np.ndarray]:
    vertices, ends = np.unique(edges, return_inverse=True)
    ends = ends.reshape(-1, 2)
    graph = coo_matrix((np.ones(len(ends)), (ends[:, 0], ends[:, 1])), shape=(len(vertices),) * 2)
    count, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    return np.split(vertices[order], np.cumsum(np.bincount(labels, minlength=count))[:-1])


def same_loops(edges: np.ndarray) -> bool:
    ours, theirs = edge_loops(edges), scipy_loops(edges)
    return len(ours) == len(theirs) and all(np.array_equal(a, b) for a, b in zip(ours, theirs))


def random_graphs(rng: np.random.Generator):
    for trial in range(60):
        count = int(rng.integers(2, 2000))
        if trial % 2:
            yield rng.integers(0, count, size=(int(rng.integers(1, 2 * count)), 2))
            continue
        runs = np.split(rng.permutation(count), np.sort(rng.choice(np.arange(1, count), min(9, count - 1), replace=False)))
        yield np.concatenate([np.c_[run, np.roll(run, -1)] for run in runs])  # cycles, each in a random order


def test_edge_loops_are_scipys_connected_components_on_random_graphs():
    rng = np.random.default_rng(31)
    failed = [i for i, edges in enumerate(random_graphs(rng)) if not same_loops(edges)]
    assert failed == []


@pytest.mark.parametrize("edges", [np.c_[np.arange(49_999), np.arange(1, 50_000)][::-1],  # one long path, reversed
                                   np.c_[np.zeros(5000, int), np.arange(1, 5001)]],  # a star
                         ids=["path", "star"])
def test_component_labels_name_each_run_by_its_lowest_node(edges):
    labels = component_labels(edges, int(edges.max()) + 1)
    assert np.all(labels == 0)
    assert same_loops(edges)


FIGURES = ["sample:unwelded", "sample:welded"] + shared_models()


def figure_path(name: str):
    if name.startswith("sample:"):
        return SAMPLES / f"{name.split(':')[1]}.obj"
    return require_shared("models", name, f"{name}.obj")


@pytest.mark.parametrize("name", FIGURES)
def test_the_rims_of_every_part_join_as_scipy_joins_them(name):
    mesh = obj.read(figure_path(name))
    figure = map_parts(mesh, X3D_VERSIONS["3.3"].hanim)
    rims = [open_edges(*mesh.polygons(part.faces), len(mesh.vertices)) for part in figure.parts.values()]
    assert sum(len(r) for r in rims) > 0
    assert [name for name, edges in zip(figure.parts, rims) if len(edges) and not same_loops(edges)] == []


@pytest.mark.parametrize("name", FIGURES)
def test_nearest_points_are_scipys(name):
    """Each vertex of the figure's second half against the first half's tree: the same distances
    to the bit, with and without a bound, and indices of points at those distances (where points
    tie, coincident or mirrored about the midline, not always scipy's); none found is inf and the count."""
    vertices = obj.read(figure_path(name)).vertices
    points, queries = vertices[: len(vertices) // 2], vertices[len(vertices) // 2:]
    ours, theirs = NearestTree(points), cKDTree(points)
    spacing = float(np.median(theirs.query(queries)[0]))
    for bound in (np.inf, spacing):
        distance, index = ours.query(queries, distance_upper_bound=bound)
        expected, expected_index = theirs.query(queries, distance_upper_bound=bound)
        assert index.dtype == np.int64 and np.array_equal(distance, expected)
        found = np.isfinite(expected)
        reached = np.linalg.norm(queries[found] - points[index[found]], axis=1)
        assert np.allclose(reached, expected[found], rtol=0, atol=1e-12 * float(np.ptp(vertices)))
        assert np.all(index[~found] == len(points))
    assert 0 < np.count_nonzero(np.isinf(ours.query(queries, spacing)[0])) < len(queries)


FORK_AFTER_QUERY = """
import multiprocessing, numpy as np
from converter.geometry import NearestTree
points = np.random.default_rng(0).random((20000, 3))
NearestTree(points).query(points[:5000])
def query(_):
    return float(NearestTree(points).query(points[:5000] + 0.001)[0].sum())
with multiprocessing.get_context("fork").Pool(2) as pool:
    print(len(pool.map(query, range(4))))
"""


def test_a_process_that_forks_after_a_query_does_not_hang():
    """Queries in forked children after one in the parent, as a script that converts and then
    forks its workers would make them: they answer (on several OpenMP threads they hang)."""
    environment = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    done = subprocess.run([sys.executable, "-c", FORK_AFTER_QUERY], capture_output=True, text=True, timeout=60,
                          env=environment)
    assert done.returncode == 0 and done.stdout.split() == ["4"], done.stderr[-1000:]


def test_nearest_of_one_point_and_of_no_points():
    tree = NearestTree(np.array([[0.0, 0, 0], [1, 0, 0]]))
    assert tree.query(np.array([0.9, 0, 0])) == (pytest.approx(0.1), 1)
    distance, index = NearestTree(np.empty((0, 3))).query(np.ones((2, 3)))
    assert np.all(np.isinf(distance)) and np.all(index == 0)


def sections_plane_by_plane(vertices, triangles, middle, axis, planes):
    centres = []
    for depth in planes:
        segments, edges = plane_cut(vertices, triangles, middle + depth * axis, axis)
        centre = outline_centre(segments) if is_closed(edges) else None
        if centre is not None:
            centres.append(centre)
    return np.array(centres).reshape(-1, 3)


@pytest.mark.parametrize("name", FIGURES)
def test_closed_sections_all_at_once_are_those_plane_by_plane(name):
    """Every part of the figure, 24 planes along its principal axis from end to end (the ends'
    planes cut nothing, or an open cap): the same sections close, with centres within 1e-12 of
    the height."""
    mesh = obj.read(figure_path(name))
    figure = map_parts(mesh, X3D_VERSIONS["3.3"].hanim)
    size, closed = float(np.ptp(mesh.vertices)), 0
    for part in figure.parts.values():
        points = mesh.vertices[part.vertices]
        if len(points) < 4:
            continue
        middle, axis, along, _ = limb_axis(points, points.mean(axis=0))
        planes = np.linspace(along.min(), along.max(), 24)
        triangles = mesh.triangles(part.faces)
        depths = (mesh.vertices[triangles] - middle) @ axis
        ours = closed_section_centres(mesh.vertices, triangles, depths.min(axis=1), depths.max(axis=1), middle, axis, planes)
        expected = sections_plane_by_plane(mesh.vertices, triangles, middle, axis, planes)
        assert ours.shape == expected.shape, part.name
        assert np.abs(ours - expected).max(initial=0) < 1e-12 * size, part.name
        closed += len(ours)
    assert closed > 0
