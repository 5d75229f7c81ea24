"""Tests of the synthetic figure generator (tests/support/synthetic/)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from conftest import REPO, SAMPLES
from support import synthetic as syn

trimesh = pytest.importorskip("trimesh")

ALL_PARTS = syn.PART_ORDER
SIMPLE = dict(collars=False, fingers=False, eyes=False, arms="T")


@pytest.fixture(scope="module")
def rest():
    return syn.make_figure()


@pytest.fixture(scope="module")
def rest_unwelded():
    return syn.make_figure(welded=False)


@pytest.fixture(scope="module")
def posed():
    return syn.make_figure(pose="sample_posed")


def part_verts(fig):
    return {p: fig.part_vertices(p) for p in fig.parts}


def welded_pairs(fig):
    """(part, parent) pairs that must share a seam (eyes are loose spheres)."""
    return [(p, q) for p, q in fig.parents.items() if q is not None and not p.endswith("Eye")]


# ----------------------------------------------------------------- structure

def test_all_parts_present_with_faces(rest):
    assert rest.parts == ALL_PARTS
    assert len(ALL_PARTS) == 54
    for part, idx in rest.groups:
        assert len(idx) >= 20, part
    # groups partition the faces, in file order
    allidx = np.concatenate([idx for _, idx in rest.groups])
    assert np.array_equal(allidx, np.arange(len(rest.faces)))
    assert all(len(f) in (3, 4) for f in rest.faces)
    assert rest.vertices.shape[1] == 3 and rest.vertices.dtype == np.float64


def test_simple_figure_parts():
    fig = syn.make_figure(**SIMPLE)
    expect = [p for p in ALL_PARTS
              if not (p.endswith("Collar") or p.endswith("Eye")
                      or any(p[1:].startswith(f) for f in syn.FINGERS))]
    assert fig.parts == expect
    assert fig.parents["lShldr"] == "chest" and fig.parents["rShldr"] == "chest"
    assert fig.parents["lHand"] == "lForeArm"
    assert "lIndex1" not in fig.joints


def test_hierarchy_and_fingers(rest):
    par = rest.parents
    assert par["hip"] is None
    assert par["waist"] == "hip" and par["lThigh"] == "hip" and par["rThigh"] == "hip"
    assert par["neck"] == "chest" and par["lCollar"] == "chest"
    for s in "lr":
        for f in syn.FINGERS:
            assert par[f"{s}{f}1"] == s + "Hand"
            assert par[f"{s}{f}2"] == f"{s}{f}1"
            assert par[f"{s}{f}3"] == f"{s}{f}2"
    assert rest.joints["hip"].tolist() == rest.joints["waist"].tolist()


# ----------------------------------------------------------------- seams

@pytest.mark.parametrize("fig_name", ["rest", "posed"])
def test_welded_parent_child_share_a_centred_seam_ring(fig_name, request):
    fig = request.getfixturevalue(fig_name)
    pv = part_verts(fig)
    pairs = welded_pairs(fig)
    assert len(pairs) == 51
    for p, q in pairs:
        shared = np.intersect1d(pv[p], pv[q])
        assert len(shared) >= 6, (p, q)
        # the truth joint is the centre of the shared seam ring
        c = fig.vertices[shared].mean(axis=0)
        assert np.linalg.norm(c - fig.joints[p]) < 1e-9 * fig.height, (p, q)
        # ... and lies inside the limb, not on the surface
        r = np.linalg.norm(fig.vertices[shared] - fig.joints[p], axis=1)
        assert r.min() > 0.002 * fig.height, (p, q)
    # siblings and non-neighbours share nothing
    assert len(np.intersect1d(pv["lThigh"], pv["rThigh"])) == 0
    assert len(np.intersect1d(pv["lIndex1"], pv["lMid1"])) == 0
    assert len(np.intersect1d(pv["neck"], pv["lCollar"])) == 0
    assert len(np.intersect1d(pv["lEye"], pv["head"])) == 0


def test_unwelded_parts_share_no_vertex_but_have_coincident_duplicates(rest, rest_unwelded):
    fig = rest_unwelded
    pv = part_verts(fig)
    owner = np.full(len(fig.vertices), -1)
    for i, p in enumerate(fig.parts):
        assert np.all(owner[pv[p]] == -1), p  # no vertex used by two parts
        owner[pv[p]] = i
    assert np.all(owner >= 0)
    # same geometry as the welded figure, seams duplicated
    assert np.allclose(np.unique(np.round(fig.vertices, 9), axis=0),
                       np.unique(np.round(rest.vertices, 9), axis=0))
    wpv = part_verts(rest)
    extra = 0
    for p, q in welded_pairs(fig):
        tree = cKDTree(fig.vertices[pv[q]])
        d, _ = tree.query(fig.vertices[pv[p]])
        dup = pv[p][d < 1e-9 * fig.height]
        n_seam = len(np.intersect1d(wpv[p], wpv[q]))
        assert len(dup) == n_seam, (p, q)
        assert np.linalg.norm(fig.vertices[dup].mean(0) - fig.joints[p]) < 1e-9 * fig.height
        extra += n_seam
    assert len(fig.vertices) == len(rest.vertices) + extra
    assert len(fig.faces) == len(rest.faces)


def _components(fig, part):
    faces = fig.part_faces(part)
    a, b = [], []
    for f in faces:
        a.extend(f.tolist())
        b.extend(np.roll(f, -1).tolist())
    n = len(fig.vertices)
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    return len(np.unique(lab[fig.part_vertices(part)]))


@pytest.mark.parametrize("opts", [{}, {"welded": False}, SIMPLE, {"pose": "seated"}])
def test_each_part_is_one_connected_surface(opts):
    fig = syn.make_figure(**opts)
    for p in fig.parts:
        assert _components(fig, p) == 1, p


def test_welded_mesh_is_closed_and_consistently_oriented(rest):
    tris, _ = rest.triangles()
    m = trimesh.Trimesh(rest.vertices, tris, process=False)
    assert m.is_watertight
    assert m.is_winding_consistent
    # outward normals; body volume of an adult (m^3)
    assert 0.05 < m.volume < 0.09


# ----------------------------------------------------------------- size, units

@pytest.mark.parametrize("height,units", [(1.75, "m"), (1.60, "cm"), (1.90, "mm"),
                                          (1.75, "in"), (1.75, "pnu"), (1.80, "dm")])
def test_height_matches_request(height, units):
    fig = syn.make_figure(height=height, units=units, segments=10)
    want = height * syn.UNITS[units]
    ext = np.ptp(fig.vertices[:, 1])
    assert abs(ext - want) < 0.01 * want
    assert abs(fig.height - ext) < 1e-12 * want
    assert abs(fig.vertices[:, 1].min()) < 1e-9 * want       # feet on the floor
    assert abs(fig.joints["hip"][0]) < 1e-12                  # centred on x = 0


def test_units_scale_exactly(rest):
    for u, k in [("cm", 100.0), ("mm", 1000.0), ("dm", 10.0), ("pnu", 1 / 2.62128), ("in", 1 / 0.0254)]:
        fig = syn.make_figure(units=u)
        assert np.allclose(fig.vertices, rest.vertices * k, rtol=1e-12, atol=1e-12 * k)
        for p in rest.joints:
            assert np.allclose(fig.joints[p], rest.joints[p] * k, rtol=1e-12, atol=1e-12 * k)
        assert fig.height == pytest.approx(rest.height * k, rel=1e-12)
    assert syn.UNITS["pnu"] == pytest.approx(1 / 2.62128)


def test_z_up_mapping(rest):
    fz = syn.make_figure(up="z")
    v = rest.vertices
    assert np.allclose(fz.vertices, np.stack([v[:, 0], -v[:, 2], v[:, 1]], 1), atol=1e-12)
    assert np.ptp(fz.vertices[:, 2]) == pytest.approx(1.75, rel=1e-9)
    assert fz.height == pytest.approx(1.75, rel=1e-9)
    j = rest.joints["head"]
    assert np.allclose(fz.joints["head"], [j[0], -j[2], j[1]])


# ----------------------------------------------------------------- joints

@pytest.mark.parametrize("opts", [{}, SIMPLE, {"pose": "sample_posed"}, {"pose": "mid_stride"}])
def test_joints_inside_figure_and_between_adjacent_parts(opts):
    fig = syn.make_figure(**opts)
    lo, hi = fig.vertices.min(0), fig.vertices.max(0)
    eps = 1e-9 * fig.height
    assert set(fig.joints) == set(fig.parts)
    for p, j in fig.joints.items():
        assert np.all(j >= lo - eps) and np.all(j <= hi + eps), p
        q = fig.parents[p]
        ids = fig.part_vertices(p) if q is None else np.union1d(fig.part_vertices(p), fig.part_vertices(q))
        V = fig.vertices[ids]
        assert np.all(j >= V.min(0) - eps) and np.all(j <= V.max(0) + eps), p


def test_eyes_inside_the_head(rest):
    head = rest.vertices[rest.part_vertices("head")]
    for s in "lr":
        e = rest.joints[s + "Eye"]
        ev = rest.vertices[rest.part_vertices(s + "Eye")]
        assert np.allclose(ev.mean(0), e, atol=1e-9)            # sphere centre
        assert np.all(e > head.min(0)) and np.all(e < head.max(0))
        assert e[2] > rest.joints["head"][2]                    # at the front


@pytest.mark.parametrize("arms", ["A", "T"])
def test_rest_pose_mirror_symmetry(arms):
    fig = syn.make_figure(arms=arms)
    for p, j in fig.joints.items():
        q = "r" + p[1:] if p[0] == "l" and p[1].isupper() else ("l" + p[1:] if p[0] == "r" and p[1].isupper() else p)
        m = fig.joints[q] * np.array([-1.0, 1.0, 1.0])
        assert np.linalg.norm(j - m) < 1e-9, p
    # the left side is +X
    assert fig.joints["lShldr"][0] > 0.15 and fig.joints["rShldr"][0] < -0.15
    # vertex cloud is mirror symmetric too
    V = fig.vertices
    d, _ = cKDTree(V).query(V * np.array([-1.0, 1.0, 1.0]))
    assert d.max() < 1e-9


def test_anthropometric_proportions(rest):
    H = rest.height
    J = {p: v / H for p, v in rest.joints.items()}
    assert 0.50 < J["lThigh"][1] < 0.55          # hip joint
    assert 0.26 < J["lShin"][1] < 0.31           # knee
    assert 0.03 < J["lFoot"][1] < 0.06           # ankle
    assert 0.78 < J["lShldr"][1] < 0.83          # shoulder
    assert 0.83 < J["neck"][1] < 0.86
    assert 0.88 < J["head"][1] < 0.93
    upper = np.linalg.norm(J["lForeArm"] - J["lShldr"])
    fore = np.linalg.norm(J["lHand"] - J["lForeArm"])
    thigh = np.linalg.norm(J["lShin"] - J["lThigh"])
    shin = np.linalg.norm(J["lFoot"] - J["lShin"])
    assert 0.17 < upper < 0.20 and 0.13 < fore < 0.16
    assert 0.22 < thigh < 0.26 and 0.22 < shin < 0.26
    # A pose: arms about 45 degrees down
    d = J["lHand"] - J["lShldr"]
    assert np.degrees(np.arctan2(-d[1], d[0])) == pytest.approx(45.0, abs=5.0)
    # the foot points forward, the toe is in front of the ankle
    assert J["lToe"][2] > J["lFoot"][2] + 0.05


def test_hand_has_five_fingers_with_thumb_on_the_side():
    fig = syn.make_figure(arms="T")
    J = fig.joints
    for s, sx in (("l", 1), ("r", -1)):
        for f in syn.FINGERS:
            chain = [J[f"{s}{f}{k}"] for k in (1, 2, 3)]
            # phalanges go outwards along the arm
            assert sx * (chain[1][0] - chain[0][0]) > 0 and sx * (chain[2][0] - chain[1][0]) > 0
        # index, middle, ring, pinky side by side across the palm (z), thumb in front
        zs = [J[f"{s}{f}1"][2] for f in ("Index", "Mid", "Ring", "Pinky")]
        assert zs == sorted(zs, reverse=True)
        assert J[f"{s}Thumb1"][2] > J[f"{s}Index1"][2] - 0.01
        assert abs(J[f"{s}Thumb1"][0]) < abs(J[f"{s}Index1"][0])   # thumb base nearer the wrist
        # fingers are thin tubes: width of Mid2 about 1.5-2.2 cm
        v = fig.vertices[fig.part_vertices(f"{s}Mid2")]
        assert 0.013 < np.ptp(v[:, 2]) < 0.025


def test_limbs_are_tapered_tubes_not_boxes(rest):
    # cross-section radius of the shin varies along its length (calf bulge):
    # group the shin's vertices into rings by their position along the bone
    fig = syn.make_figure(arms="T")
    k, a = fig.joints["lShin"], fig.joints["lFoot"]
    ax = (a - k) / np.linalg.norm(a - k)
    v = fig.vertices[fig.part_vertices("lShin")]
    t = (v - k) @ ax
    radial = np.linalg.norm((v - k) - np.outer(t, ax), axis=1)
    order = np.argsort(t)
    cuts = np.nonzero(np.diff(t[order]) > 0.01)[0] + 1
    radii = [radial[g].mean() for g in np.split(order, cuts) if len(g) >= 8]
    assert len(radii) >= 6
    assert max(radii) > 1.4 * min(radii)
    # the torso widens at chest and hips
    V = fig.vertices
    def width(y):
        sel = np.abs(V[:, 1] - y) < 0.03
        sel &= np.abs(V[:, 0]) < 0.25
        return np.ptp(V[sel, 0])
    assert width(0.74 * 1.75) > width(0.62 * 1.75) * 1.12     # chest vs waist
    assert width(0.51 * 1.75) > width(0.62 * 1.75) * 1.12     # hips vs waist


# ----------------------------------------------------------------- posing

def test_raising_the_arm_forward_kinematics():
    rest = syn.make_figure(arms="T")
    up = syn.make_figure(arms="T", pose={"lShldr": (0.0, 0.0, np.pi / 2)})
    s0, w0 = rest.joints["lShldr"], rest.joints["lHand"]
    s1, w1 = up.joints["lShldr"], up.joints["lHand"]
    L = np.linalg.norm(w0 - s0)
    assert np.allclose(s1, s0, atol=1e-12)                  # the shoulder stays
    d0 = w0 - s0
    assert np.allclose(w1 - s1, [-d0[1], d0[0], d0[2]], atol=1e-9)
    assert w1[1] - s1[1] > 0.99 * L                         # the wrist is straight above it
    # all descendants rotate rigidly about the shoulder
    R = Rotation.from_rotvec([0.0, 0.0, np.pi / 2])
    for p in ("lForeArm", "lHand", "lIndex3", "lThumb2"):
        assert np.allclose(up.joints[p] - s1, R.apply(rest.joints[p] - s0), atol=1e-9), p
    # other limbs do not move
    for p in ("rHand", "lFoot", "head"):
        assert np.allclose(up.joints[p], rest.joints[p], atol=1e-12)
    # the posed mesh follows: the hand's vertices are above the shoulder
    hv = up.vertices[up.part_vertices("lHand")]
    assert hv[:, 1].min() > s1[1] + 0.3


def test_pose_composes_down_the_hierarchy():
    rest = syn.make_figure()
    pose = {"lThigh": (-0.6, 0.0, 0.0), "lShin": (0.9, 0.0, 0.0)}
    fig = syn.make_figure(pose=pose)
    dy = fig.joints["rFoot"][1] - rest.joints["rFoot"][1]   # re-grounding shift (0 here)
    sh = np.array([0.0, dy, 0.0])
    Rt = Rotation.from_rotvec(pose["lThigh"])
    Rs = Rotation.from_rotvec(pose["lShin"])
    h, k, a = rest.joints["lThigh"], rest.joints["lShin"], rest.joints["lFoot"]
    k1 = h + Rt.apply(k - h)
    a1 = k1 + (Rt * Rs).apply(a - k)
    assert np.allclose(fig.joints["lShin"], k1 + sh, atol=1e-9)
    assert np.allclose(fig.joints["lFoot"], a1 + sh, atol=1e-9)
    # the knee bends: the foot is behind the knee and higher than the other foot
    assert fig.joints["lFoot"][2] < fig.joints["lShin"][2]
    assert fig.joints["lFoot"][1] > fig.joints["rFoot"][1] + 0.05


@pytest.mark.parametrize("name", ["rest", "arms_raised", "seated", "mid_stride", "sample_posed"])
def test_presets_keep_seams_welded(name):
    fig = syn.make_figure(pose=name, segments=10)
    pv = part_verts(fig)
    for p, q in welded_pairs(fig):
        shared = np.intersect1d(pv[p], pv[q])
        assert len(shared) >= 6
        assert np.linalg.norm(fig.vertices[shared].mean(0) - fig.joints[p]) < 1e-9
    assert fig.vertices[:, 1].min() == pytest.approx(0.0, abs=1e-12)
    tris, _ = fig.triangles()
    m = trimesh.Trimesh(fig.vertices, tris, process=False)
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0.04


def test_named_postures():
    assert set(syn.POSES) >= {"rest", "arms_raised", "seated", "mid_stride"}
    raised = syn.make_figure(pose="arms_raised")
    for s in "lr":
        assert raised.joints[s + "Hand"][1] > raised.joints["head"][1]
    seated = syn.make_figure(pose="seated")
    for s in "lr":
        th = seated.joints[s + "Shin"] - seated.joints[s + "Thigh"]
        assert abs(th[1]) < 0.3 * np.linalg.norm(th)            # thigh horizontal
        assert th[2] > 0.3                                       # pointing forward
    stride = syn.make_figure(pose="mid_stride")
    assert stride.joints["lFoot"][2] > stride.joints["rFoot"][2] + 0.3
    with pytest.raises(ValueError):
        syn.make_figure(pose="nonsense")


def test_posing_bends_smoothly():
    # a 90-degree elbow bend: the seam ring is tilted half way (45 degrees)
    fig = syn.make_figure(arms="T", pose={"lForeArm": (0.0, np.pi / 2, 0.0)})
    pv = part_verts(fig)
    ring = fig.vertices[np.intersect1d(pv["lForeArm"], pv["lShldr"])]
    c = ring.mean(0)
    _, _, vt = np.linalg.svd(ring - c)
    normal = vt[-1]
    upper = fig.joints["lForeArm"] - fig.joints["lShldr"]
    ang = np.degrees(np.arccos(abs(normal @ upper) / np.linalg.norm(upper)))
    assert ang == pytest.approx(45.0, abs=3.0)


# ----------------------------------------------------------------- options

def test_quads_and_triangles():
    q = syn.make_figure(segments=10)
    t = syn.make_figure(segments=10, quads=False)
    nq = sum(1 for f in q.faces if len(f) == 4)
    assert nq > 0.8 * len(q.faces)
    assert all(len(f) == 3 for f in t.faces)
    assert len(t.faces) == len(q.faces) + nq
    assert np.array_equal(t.vertices, q.vertices)


def test_seed_variation_is_small_and_deterministic():
    a = syn.make_figure(seed=7)
    b = syn.make_figure(seed=7)
    c = syn.make_figure(seed=8)
    base = syn.make_figure()
    assert np.array_equal(a.vertices, b.vertices)
    assert not np.allclose(a.vertices, c.vertices)
    assert a.height == pytest.approx(1.75, rel=1e-9)
    for p in ("lShin", "lHand", "neck"):
        d = np.linalg.norm(a.joints[p] - base.joints[p])
        assert 0 < d < 0.05, p


def test_texcoords_and_normals():
    fig = syn.make_figure(texcoords=True, normals=True, segments=10)
    assert fig.texcoords.shape == (len(fig.vertices), 2)
    assert np.all((fig.texcoords >= 0) & (fig.texcoords <= 1))
    assert np.allclose(np.linalg.norm(fig.normals, axis=1), 1.0)
    # normals point outwards: away from the part's own centre for the shin
    ids = fig.part_vertices("lShin")
    c = fig.vertices[ids].mean(0)
    out = np.einsum("ij,ij->i", fig.vertices[ids] - c, fig.normals[ids])
    assert np.mean(out > 0) > 0.95
    plain = syn.make_figure(segments=10)
    assert plain.texcoords is None and plain.normals is None


def test_determinism_of_arrays_and_files(tmp_path):
    a = syn.make_figure(pose="sample_posed", texcoords=True, normals=True, segments=10)
    b = syn.make_figure(pose="sample_posed", texcoords=True, normals=True, segments=10)
    assert np.array_equal(a.vertices, b.vertices)
    assert all(np.array_equal(x, y) for x, y in zip(a.faces, b.faces))
    for p in a.joints:
        assert np.array_equal(a.joints[p], b.joints[p])
    syn.write_obj(a, tmp_path / "a.obj")
    syn.write_obj(b, tmp_path / "b.obj")
    syn.write_truth(a, tmp_path / "a.json")
    syn.write_truth(b, tmp_path / "b.json")
    assert (tmp_path / "a.obj").read_bytes() == (tmp_path / "b.obj").read_bytes()
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


# ----------------------------------------------------------------- files

def _load(path):
    try:
        m = trimesh.load(path, process=False, force="mesh")
    except ModuleNotFoundError:  # textured OBJ needs PIL for force='mesh'
        m = trimesh.load(path, process=False)
        if isinstance(m, trimesh.Scene):
            m = trimesh.util.concatenate(list(m.geometry.values()))
    return m


@pytest.mark.parametrize("opts", [{}, {"welded": False}, {"texcoords": True, "normals": True},
                                  {"normals": True, "units": "pnu"}, {"quads": False, **SIMPLE}])
def test_obj_roundtrip_with_trimesh(opts, tmp_path):
    fig = syn.make_figure(segments=10, **opts)
    path = tmp_path / "f.obj"
    syn.write_obj(fig, path)
    m = _load(str(path))
    ntri = sum(len(f) - 2 for f in fig.faces)
    assert len(m.vertices) == len(fig.vertices)
    assert len(m.faces) == ntri
    assert np.allclose(m.vertices, fig.vertices, atol=2e-6)


def test_obj_layout(tmp_path):
    fig = syn.make_figure(segments=10, texcoords=True, normals=True, units="pnu")
    path = tmp_path / "f.obj"
    syn.write_obj(fig, path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("#")
    kinds = [ln.split()[0] for ln in lines if ln and not ln.startswith("#")]
    nv = kinds.count("v")
    assert kinds[:nv] == ["v"] * nv                      # all vertices first
    assert kinds.count("vt") == nv and kinds.count("vn") == nv
    first_g = kinds.index("g")
    assert set(kinds[:first_g]) == {"v", "vt", "vn"}
    groups = [ln.split()[1] for ln in lines if ln.startswith("g ")]
    assert groups == fig.parts
    assert sum(k == "f" for k in kinds) == len(fig.faces)
    f0 = next(ln for ln in lines if ln.startswith("f "))
    i = f0.split()[1]
    assert i.count("/") == 2 and len(set(i.split("/"))) == 1
    vline = next(ln for ln in lines if ln.startswith("v "))
    assert all(len(x.split(".")[1]) == 6 for x in vline.split()[1:])
    assert "-0.000000" not in path.read_text()


def test_truth_json_format(posed, tmp_path):
    path = tmp_path / "t.json"
    syn.write_truth(posed, path)
    d = json.loads(path.read_text())
    assert list(d) == ["units", "height", "up", "joints", "skip", "source"]
    assert d["units"] == "m" and d["up"] == "+Y" and d["skip"] == ["hip"]
    assert d["height"] == pytest.approx(posed.height, abs=1e-6)
    assert d["source"].startswith("poser2hanim synthetic generator (")
    assert set(d["joints"]) == set(posed.parts)
    for p, v in d["joints"].items():
        assert len(v) == 3 and np.allclose(v, posed.joints[p], atol=1e-6)
    dz = syn.make_figure(up="z", units="cm", segments=10)
    syn.write_truth(dz, path)
    d = json.loads(path.read_text())
    assert d["up"] == "+Z" and d["units"] == "cm"


def test_main_writes_samples(tmp_path):
    out = tmp_path / "samples"
    assert syn.main([str(out)]) == 0
    for name in ("welded", "unwelded", "posed", "simple"):
        obj, tru = out / f"{name}.obj", out / f"{name}.truth.json"
        assert obj.exists() and tru.exists()
        assert os.path.getsize(obj) < 600_000
        d = json.loads(tru.read_text())
        m = _load(str(obj))
        assert 2000 < len(m.vertices) < 9000
        groups = [ln[2:].strip() for ln in obj.read_text().splitlines() if ln.startswith("g ")]
        assert set(groups) == set(d["joints"])
    w = json.loads((out / "welded.truth.json").read_text())
    assert w["units"] == "pnu" and w["height"] == pytest.approx(1.75 / 2.62128, rel=1e-6)
    assert "vt " in (out / "welded.obj").read_text()[:200000]
    assert json.loads((out / "unwelded.truth.json").read_text())["units"] == "m"
    assert json.loads((out / "posed.truth.json").read_text())["units"] == "cm"
    s = json.loads((out / "simple.truth.json").read_text())
    assert "lCollar" not in s["joints"] and "lIndex1" not in s["joints"] and "lEye" not in s["joints"]


def test_the_documented_command_reproduces_the_samples(tmp_path):
    """``python -m tests.support.synthetic OUTDIR`` from the repository's root writes the
    bundled samples byte for byte."""
    out = tmp_path / "samples"
    subprocess.run([sys.executable, "-m", "tests.support.synthetic", str(out)], cwd=REPO, check=True,
                   capture_output=True)
    names = [f"{name}{ext}" for name in syn.SAMPLES for ext in (".obj", ".truth.json")]
    assert sorted(p.name for p in out.iterdir()) == sorted(names)
    for name in names:
        assert (out / name).read_bytes() == (SAMPLES / name).read_bytes(), name
