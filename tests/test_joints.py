"""Units, up axis, and the joint centres against authored and generated truth."""

from __future__ import annotations

import dataclasses
import gc
import re
import warnings
import weakref

import numpy as np
import pytest

from conftest import (joint_errors, korean_models, require_shared, sample_figure, sample_names, shared_figure,
                      shared_models)
from converter import geometry, tables
from converter.errors import ConversionError
from converter import extract_joints as extract_joints_module
from converter.extract_joints import (DEFAULT_RULES, dorsal_centre, extract_joints, hinge_centre, limb_end_centre,
                                     socket_centre, within_proportions)
from converter.formats import obj
from converter.geometry import checked_section, off_axis
from converter.kinematics import rotation_of
from converter.map_parts import map_parts
from converter.model import Joint
from converter.units import METRES_PER_UNIT, detect_unit, to_metres
from support.variants import POSTURES, posed_figure, skeleton_from


def paper_method_table() -> dict[str, tuple[float, float]]:
    """The literal paper method's median and worst error per figure, from ../shared/models/README.md."""
    text = require_shared("models", "README.md").read_text()
    rows = re.findall(r"^\|\s*(\w+)\s*\|\s*([\d.]+)\s*\|\s*([\d.]+)\s*\|\s*$", text, re.M)
    table = {}
    for short, median, worst in rows:
        folder = next((m for m in shared_models() if m.endswith(short)), None)
        if folder:
            table[folder] = (float(median), float(worst))
    return table


AXIS_DEPTH, SOCKET_SIDE = DEFAULT_RULES.axis_depth, DEFAULT_RULES.socket_side


def skeleton_of(path, rules=DEFAULT_RULES):
    figure = map_parts(obj.read(path))
    return figure, extract_joints(figure, rules=rules)


def centre_line(vertices, triangles, points):
    """geometry.fitted_centre_line's line, with the joints' rules."""
    rules = DEFAULT_RULES
    return geometry.fitted_centre_line(vertices, triangles, points, rules.cap_depth, rules.centre_line_sections)[0]


def _xfail(name: str, reasons: dict[str, str]):
    """The figure's test parameter, marked as a known, strict failure where reasons name it."""
    for key, reason in reasons.items():
        if name.endswith(key):
            return pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=reason))
    return name


WORST_JOINTS = {
    "makehuman": ("MakeHuman's collars (4.50 %): the authored sternoclavicular joints lie 2.3 % of the height "
                  "from the nearest collar vertex and 1.6 % inside the chest; its head (3.42) and abdomen "
                  "(2.75) follow conventions the Korean figures do not (bench/ACCURACY.md)"),
    "Hyun": ("Hyun's hips (2.54 %): its thighs' ends are cut a whole radius above the joints, where "
             "leave-one-out puts the hips 0.7 radii in (bench/ACCURACY.md)")}


@pytest.mark.parametrize("name", shared_models())
def test_shared_figures_joint_error(name):
    """In sample, each figure's median joint error is at most 0.8 times the literal paper
    method's (bench/accuracy.py has the whole table; the issue's goal is on leave-one-out,
    tests/test_generalization.py)."""
    figure = shared_figure(name)
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    paper_median, _ = paper_method_table()[name]
    median = float(np.median(list(errors.values())))
    assert set(errors) <= set(skeleton.joints), "no joint may be missing"
    assert median <= 0.8 * paper_median, f"median {median:.2f} % vs the paper method's {paper_median:.2f} %"


@pytest.mark.parametrize("name", [_xfail(name, WORST_JOINTS) for name in shared_models()])
def test_shared_figures_worst_joint(name):
    """The issue's other goal: no joint more than 2.5 % of the height from the authored one."""
    figure = shared_figure(name)
    errors = joint_errors(figure, skeleton_of(figure.obj)[1])
    worst = max(errors, key=errors.get)
    assert errors[worst] <= 2.5, f"{worst} {errors[worst]:.2f} %"


@pytest.mark.parametrize("name", shared_models())
def test_posed_figures_score_as_they_do_standing(name):
    """Posed rigidly about its authored joints (arms raised, seated, mid-stride), each figure's
    median joint error stays within 0.2 points of its standing one: the joints follow the parts."""
    reference = shared_figure(name)
    figure, skeleton = skeleton_of(reference.obj)
    standing = float(np.median(list(joint_errors(reference, skeleton).values())))
    authored = {part: np.array(centre) for part, centre in reference.truth["joints"].items()}
    about = skeleton_from(authored, authored.get("hip", figure.mesh.vertices.mean(axis=0)), figure)
    scored = reference.scored_joints()
    for posture in sorted(POSTURES):
        posed, moved = posed_figure(figure, about, POSTURES[posture])
        found = extract_joints(posed).joints
        errors = [np.linalg.norm(found[part].centre - moved[part]) / reference.height * 100 for part in scored]
        assert abs(float(np.median(errors)) - standing) <= 0.2, (posture, float(np.median(errors)), standing)


@pytest.mark.parametrize("name", sample_names())
def test_samples_joint_error(name):
    figure = sample_figure(name)
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    assert set(figure.scored_joints()) <= set(skeleton.joints)
    assert np.median(list(errors.values())) < 1.0, errors
    assert max(errors.values()) < 3.0, max(errors, key=errors.get)


def test_welded_and_unwelded_samples_agree():
    welded, unwelded = sample_figure("welded"), sample_figure("unwelded")
    scale = METRES_PER_UNIT[welded.truth["units"]] / METRES_PER_UNIT[unwelded.truth["units"]]
    _, a = skeleton_of(welded.obj)
    _, b = skeleton_of(unwelded.obj)
    gaps = [np.linalg.norm(a.joints[p].centre * scale - b.joints[p].centre) / unwelded.height * 100 for p in b.joints]
    assert max(gaps) < 0.5


def test_a_far_loop_of_open_edges_is_no_seam():
    """Ga's forearm is open only at the wrist, and its closed top sinks into the upper arm: the
    wrist's loop, a tenth of the height from the elbow, must not stand in for the elbow's seam."""
    figure = shared_figure("KoreanCharacter06Ga")
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    assert errors["lForeArm"] < 0.5 and errors["rForeArm"] < 0.5, (errors["lForeArm"], errors["rForeArm"])


def test_welded_ball_joints_cut_beside_the_joint_come_from_the_limb():
    """MakeHuman's shoulder and hip seams, welded, are cut over the deltoid and along the buttock:
    their middles lie 0.27-0.87 of the limb's radius off its centre line, and 2.5-2.7 % of the height from
    the authored joints.  Taken from the limbs' shapes, as on the unwelded figures, the joints come
    within 2.2 % (the shoulders 1.03, the hips 2.12-2.14)."""
    figure = shared_figure("makehuman")
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    on_seam = joint_errors(figure, skeleton_of(figure.obj, dataclasses.replace(DEFAULT_RULES, off_axis=np.inf))[1])
    for part, how in (("Shldr", "socket"), ("Thigh", "axis")):
        for side in "lr":
            name = side + part
            assert skeleton.joints[name].method == how and errors[name] < 2.2, (name, errors[name])
            assert on_seam[name] > 2.4, "the test must see the seams' own middles"


@pytest.mark.parametrize("name", ["welded", "posed"])
def test_welded_ball_joints_cut_through_the_joint_keep_the_seam(name):
    """The generated figures' seams go round their limbs, their middles on the limbs' axes: a
    shoulder or hip there is the seam's middle, exactly where the generator put it."""
    figure = sample_figure(name)
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    for part in ("lShldr", "rShldr", "lThigh", "rThigh"):
        assert skeleton.joints[part].method == "welded" and errors[part] < 0.01, (part, errors[part])


@pytest.mark.parametrize("name", [_xfail(name, {"Hyun": (
    "Hyun's toes (1.80 %): the top of the seam is taken toward the ankle, and Hyun's ankle, on its "
    "seam, lies 0.94 % from the authored one; the dorsal rule still beats the seam on 7 of 9 figures")})
    for name in korean_models()])
def test_toes_turn_near_the_top_of_the_foot(name):
    """The authored toe joints lie 0.4-0.6 % of the height under the top of the toe (Mi's 1.2),
    where the middle of the whole seam lies 1.2-3.2 % away: the top band of the seam comes within
    0.75 %."""
    figure = shared_figure(name)
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    for toe in ("lToe", "rToe"):
        whole = np.linalg.norm(skeleton.joints[toe].boundary.mean(axis=0) - figure.truth["joints"][toe])
        assert skeleton.joints[toe].method == "dorsal" and errors[toe] < 0.75, (toe, errors[toe])
        assert whole / figure.height * 100 > 1.2, "the test must see the whole seam's middle"


def test_a_dorsal_centre_is_the_top_of_the_seam_toward_the_ankle():
    """A toe along +Z whose seam is a ring of radius 1 round the origin, with the ankle above and
    behind it: the top 0.3 of the ring's depth (y from 0.4 to 1) has its middle straight up, at
    y = 0.79 (the mean of cos over |angle| < 0.37 pi); the centre moves rigidly with the foot."""
    angles = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    seam = np.c_[np.sin(angles), np.cos(angles), np.zeros_like(angles)]
    toe = np.r_[seam, seam + [0, 0, 4]]
    ankle = np.array([0.0, 5.0, -6.0])
    centre = dorsal_centre(seam, toe, ankle)
    band = angles[np.cos(angles) >= 1 - 2 * DEFAULT_RULES.dorsal_band]
    assert np.allclose(centre, [0, np.cos(band).mean(), 0], atol=1e-9) and centre[1] == pytest.approx(0.79, abs=0.01)
    q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))
    shift = np.array([1.0, 2.0, 3.0])
    assert np.allclose(dorsal_centre(seam @ q.T + shift, toe @ q.T + shift, q @ ankle + shift), q @ centre + shift)
    for flat in (0.0, 0.5):  # 0 and 4.8 degrees off the toe's axis
        assert dorsal_centre(seam, toe, np.array([0.0, flat, -6.0])) is None, "an ankle along the toe shows no top"
    assert dorsal_centre(seam, toe, np.array([0.0, 1.5, -6.0])) is not None  # 14 degrees


def test_off_axis_is_measured_in_the_limbs_radii():
    points = _tube(0.0, 10.0, radius=2.0)
    near = np.array([0.0, 20.0, 0.0])
    assert off_axis(points, near, np.array([0.0, 3.0, 0.0])) == pytest.approx(0.0, abs=1e-9)
    assert off_axis(points, near, np.array([1.0, 9.0, 0.0])) == pytest.approx(0.5, rel=1e-6)


def _capsule(rng, radius=1.0, length=6.0):
    """Points on a cylinder along +Y closed at its top by a hemisphere centred at (0, length, 0)."""
    directions = rng.normal(size=(4000, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    dome = directions[directions[:, 1] > 0] * radius + [0, length, 0]
    along, around = rng.uniform(0, length, 3000), rng.uniform(0, 2 * np.pi, 3000)
    return np.r_[dome, np.c_[radius * np.cos(around), along, radius * np.sin(around)]]


# the dome of radius 1 is centred at y = 6 and tops out at y = 7
@pytest.mark.parametrize("how, expected", [("sphere", (0, 6, 0)), ("axis", (0, 7 - AXIS_DEPTH, 0))])
def test_a_limb_end_centre_lies_in_the_near_end_and_moves_with_the_limb(how, expected):
    rng = np.random.default_rng(7)
    points = _capsule(rng)
    top = np.array([0.0, 9.0, 0.0])
    centre = limb_end_centre(points, top, how)
    assert np.linalg.norm(centre - expected) < 0.2, centre  # within a fifth of the radius
    other_end = limb_end_centre(points, -top, how)
    assert other_end is None or other_end[1] < 3, other_end  # the end away from `near` is the other one
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shift = np.array([3.0, -2.0, 5.0])
    moved = limb_end_centre(points @ q.T + shift, q @ top + shift, how)
    assert np.allclose(moved, q @ centre + shift, atol=1e-9), "the centre must move rigidly with the points"


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_a_shoulder_lies_toward_its_socket_and_turns_with_the_arm(side):
    """A hanging arm's shoulder lies SOCKET_SIDE radii off its axis, at the depth of its end's
    sphere, toward the body: -x with the body on the -x side, +x with it on the +x side.  Raised
    sideways about that centre, level or overhead, the arm keeps it; swung forward it moves by at
    most 2 sin(10 deg) SOCKET_SIDE radii for 20 degrees, as the turn from level is not the swing."""
    rng = np.random.default_rng(7)
    arm = _capsule(rng)  # the dome of radius 1 at the top, centred at y = 6
    top, midline = np.array([0.0, 9.0, 0.0]), np.array([5.0 * side, 6.0, 0.0])
    centre = socket_centre(arm, top, None, midline)
    assert np.allclose(centre, [side * SOCKET_SIDE, limb_end_centre(arm, top, "sphere")[1], 0], atol=0.02), centre

    def turned(axis, degrees):
        turn = rotation_of(np.r_[axis, np.radians(degrees)])
        return socket_centre((arm - centre) @ turn.T + centre, turn @ (top - centre) + centre, None, midline)

    # within a hundredth of the radius: the sampled capsule's axis, and so its plane of raising, tilts a little
    for degrees in (90, 140, 180):  # raised sideways, away from the body
        assert np.linalg.norm(turned([0, 0, -side], degrees) - centre) < 0.01, degrees
    assert np.linalg.norm(turned([1, 0, 0], 20) - centre) < 2 * np.sin(np.radians(10)) * SOCKET_SIDE + 0.01
    # straight above the midline there is no side to go by: the centre stays on the given line,
    # not at the sphere's centre half a radius off it
    line = (np.array([0.5, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    ball = limb_end_centre(arm, top, "sphere", line)
    assert np.allclose(socket_centre(arm, top, line, ball), [0.5, ball[1], 0.0], atol=1e-9)


def _tube(bottom: float, top: float, radius: float = 1.0, rings: int = 12, around: int = 16) -> np.ndarray:
    """Points on rings of a cylinder along Y, capped by a point on the axis at each end."""
    angles = np.linspace(0, 2 * np.pi, around, endpoint=False)
    heights = np.linspace(bottom, top, rings)
    ring = np.c_[radius * np.cos(angles), np.zeros(around), radius * np.sin(angles)]
    return np.r_[np.concatenate([ring + [0, y, 0] for y in heights]), [[0, bottom, 0], [0, top, 0]]]


@pytest.mark.parametrize("knee_degrees", [0, 45, 90, 120])
def test_a_hinge_is_the_middle_of_the_bones_tips_straight_or_bent(knee_degrees):
    """A thigh reaching down to y = -1.5 and a shin up to 0.5: straight, the hinge is the middle
    of their tips, y = -0.5.  Bent about it by any angle, hinge_centre still finds it there,
    where the middle of the bent tips moves away."""
    middle = np.array([0.0, -0.5, 0.0])
    thigh, shin = _tube(-1.5, 10.0), _tube(-9.0, 0.5)
    angle = np.radians(knee_degrees)
    bend = np.array([[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]])
    bent = (shin - middle) @ bend.T + middle
    above = (np.array([0.0, 5.0, 0.0]) - middle) @ bend.T + middle  # toward the shin's near end
    assert np.allclose(hinge_centre(thigh, bent, above), middle, atol=1e-9)
    if knee_degrees >= 90:
        naive = (np.array([0, -1.5, 0]) + (np.array([0, 0.5, 0]) - middle) @ bend.T + middle) / 2
        assert np.linalg.norm(naive - middle) > 0.7, "the test must tell the hinge from the tips' middle"


def test_a_section_centre_is_the_middle_of_the_cut_not_of_its_vertices():
    """A tube whose one side has ten times the vertices of the other: the mean of its vertices at
    the seam leans to the dense side by half the radius; the middle of its cross-section does not."""
    angles = np.r_[np.linspace(0, np.pi, 60, endpoint=False), np.linspace(np.pi, 2 * np.pi, 6, endpoint=False)]
    heights = np.linspace(0.0, 4.0, 5)
    vertices = np.concatenate([np.c_[np.cos(angles), np.full(len(angles), y), np.sin(angles)] for y in heights])
    n = len(angles)
    quads = [(k * n + i, k * n + (i + 1) % n, (k + 1) * n + (i + 1) % n, (k + 1) * n + i)
             for k in range(len(heights) - 1) for i in range(n)]
    triangles = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    seam = vertices[2 * n:3 * n]
    assert np.linalg.norm(seam.mean(axis=0) - [0, 2, 0]) > 0.5
    centre, why = checked_section(vertices, triangles, seam.mean(axis=0), np.array([0.0, 1.0, 0.3]))
    assert why == "", why
    assert abs((centre - seam.mean(axis=0)) @ [0, 1, 0.3]) < 1e-9, "the centre lies in the plane"
    assert np.linalg.norm(centre[[0, 2]] - [0, 0]) < 0.08, centre
    assert checked_section(vertices, triangles, np.array([0.0, 9.0, 0.0]), np.array([0.0, 1.0, 0.0]))[0] is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning may reach the user's terminal
        assert checked_section(vertices, triangles, seam.mean(axis=0), np.zeros(3))[0] is None


def test_finding_the_joints_keeps_nothing_of_the_figure_alive(monkeypatch):
    """A batch worker converts many figures in one process: the parts' clouds, KD-trees, grown
    grid cells, loops and centre lines of one figure must go with its conversion, not pile up in a cache."""
    made, clouds, cells = [], [], []
    start = extract_joints_module._Clouds.__init__
    cloud_of, grown = geometry.PointCloud.of.__func__, geometry.PointCloud.grown

    def recording(self, *args, **kwargs):
        start(self, *args, **kwargs)
        made.append(weakref.ref(self))

    def recording_cloud(cls, *args):
        cloud = cloud_of(cls, *args)
        clouds.append(weakref.ref(cloud))
        return cloud

    def recording_cells(self, reach):
        keys = grown(self, reach)
        cells.append(weakref.ref(keys))
        return keys

    monkeypatch.setattr(extract_joints_module._Clouds, "__init__", recording)
    monkeypatch.setattr(geometry.PointCloud, "of", classmethod(recording_cloud))
    monkeypatch.setattr(geometry.PointCloud, "grown", recording_cells)
    figure = sample_figure("unwelded")
    for _ in range(3):
        extract_joints(map_parts(obj.read(figure.obj)))
    gc.collect()
    assert len(made) == 3 and all(ref() is None for ref in made)
    assert len(clouds) > 3 and len(cells) > 3, "the test must see the clouds and their grown cells"
    assert all(ref() is None for ref in clouds) and all(ref() is None for ref in cells)


def test_the_rules_can_be_swept_without_patching_the_module():
    """A shoulder SOCKET_SIDE radii off the arm's axis moves, with a tenth more, by a tenth of the
    arm's radius (a few millimetres) toward the socket; the knees, from the bones' tips, stay; and
    r0_fraction given alone is the rules' own."""
    figure = map_parts(obj.read(shared_figure("KoreanCharacter06Ga").obj))
    default = extract_joints(figure)
    wider = extract_joints(figure, rules=dataclasses.replace(DEFAULT_RULES, socket_side=SOCKET_SIDE + 0.1))
    for side in "lr":
        moved = np.linalg.norm(wider.joints[side + "Shldr"].centre - default.joints[side + "Shldr"].centre)
        assert 0.001 * figure.height < moved < 0.02 * figure.height, moved / figure.height
        assert np.array_equal(wider.joints[side + "Shin"].centre, default.joints[side + "Shin"].centre)
    same = extract_joints(figure, r0_fraction=DEFAULT_RULES.r0_fraction)
    assert all(np.array_equal(same.joints[p].centre, default.joints[p].centre) for p in default.joints)


def _crowded_cylinder(crowd: float, rings: int = 21, around: int = 24, length: float = 10.0):
    """A closed cylinder of radius 1 along Y, 0 to ``length``, whose ring vertices bunch up on one
    side the more the higher the ring: their angles are warped by crowd * (y / length) * sin."""
    heights = np.linspace(0.0, length, rings)[:, None]
    even = np.linspace(0, 2 * np.pi, around, endpoint=False)[None, :]
    angles = even + crowd * (heights / length) * np.sin(even)
    ring = np.stack([np.cos(angles), np.broadcast_to(heights, angles.shape), np.sin(angles)], axis=-1)
    vertices = np.vstack([ring.reshape(-1, 3), [[0, 0, 0], [0, length, 0]]])
    row, column = np.meshgrid(np.arange(rings - 1) * around, np.arange(around), indexing="ij")
    a, b = row + column, row + (column + 1) % around
    lower, upper = np.stack([a, b, b + around], -1), np.stack([a, b + around, a + around], -1)
    sides = np.r_[lower.reshape(-1, 3), upper.reshape(-1, 3)]
    step = np.arange(around)
    top = (rings - 1) * around
    caps = np.r_[np.c_[np.full(around, rings * around), (step + 1) % around, step],
                 np.c_[np.full(around, rings * around + 1), top + step, top + (step + 1) % around]]
    return vertices, np.r_[sides, caps]


def test_a_limbs_centre_line_runs_through_its_sections_however_its_vertices_crowd():
    """The crowding tilts the vertices' principal axis by 2.2 degrees and moves their mean 0.19
    off the axis; the line through the sections' centres stays on it."""
    vertices, triangles = _crowded_cylinder(crowd=0.8)
    middle, direction = centre_line(vertices, triangles, vertices)
    tilt = np.degrees(np.arccos(abs(direction[1])))
    principal = np.linalg.svd(vertices - vertices.mean(axis=0), full_matrices=False)[2][0]
    assert np.degrees(np.arccos(abs(principal[1]))) > 2, "the test must crowd the vertices enough to tilt the axis"
    assert tilt < 0.1, tilt
    assert np.linalg.norm(middle[[0, 2]]) < 0.01, middle
    q, _ = np.linalg.qr(np.random.default_rng(5).normal(size=(3, 3)))
    shift = np.array([2.0, -1.0, 4.0])
    moved_middle, moved_direction = centre_line(vertices @ q.T + shift, triangles, vertices @ q.T + shift)
    assert np.allclose(moved_middle, q @ middle + shift, atol=1e-9)
    assert abs(moved_direction @ (q @ direction)) == pytest.approx(1.0, abs=1e-12)


def test_a_centre_line_leaves_out_the_sections_an_open_edge_cuts():
    """A slit down the top half of the tube opens its sections there: a C-shaped cut's centre is not
    the limb's, so only the bottom half's closed sections draw the line, and its middle lies below
    the tube's."""
    vertices, triangles = _crowded_cylinder(crowd=0.0)
    rings, around = 21, 24
    face_row, face_column = np.divmod(np.arange((rings - 1) * around), around)
    slit = np.tile((face_column == 0) & (face_row >= (rings - 1) // 2), 2)
    opened = np.r_[triangles[:len(slit)][~slit], triangles[len(slit):]]
    middle, direction = centre_line(vertices, opened, vertices)
    assert middle[1] < 5 - 1, middle
    assert np.degrees(np.arccos(abs(direction[1]))) < 1e-6 and np.linalg.norm(middle[[0, 2]]) < 1e-9
    no_faces = np.empty((0, 3), dtype=int)  # no section closes: the principal axis, through the points' mean
    assert np.allclose(centre_line(vertices, no_faces, vertices)[0], vertices.mean(axis=0))


def test_a_section_centre_is_the_centre_of_the_area_not_of_the_outline():
    """A unit square with a spike 1 long and 0.02 wide: the spike adds a third of the outline's
    length, which puts the outline's middle at x = 0.337, but only 0.02 of the area, whose centre
    lies at x = 0.02 / 1.02."""
    outline = np.array([(-0.5, -0.5), (0.5, -0.5), (0.5, -0.01), (1.5, -0.01), (1.5, 0.01), (0.5, 0.01),
                        (0.5, 0.5), (-0.5, 0.5)])
    n = len(outline)
    vertices = np.concatenate([np.c_[outline[:, 0], np.full(n, y), outline[:, 1]] for y in (0.0, 2.0)])
    triangles = np.array([t for i in range(n) for t in ((i, (i + 1) % n, n + (i + 1) % n), (i, n + (i + 1) % n, n + i))])
    centre, why = checked_section(vertices, triangles, np.array([0.0, 1.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    assert why == "" and np.allclose(centre, [0.02 / 1.02, 1.0, 0.0], atol=1e-9), (centre, why)


def _joint(part: str, name: str, y: float, method: str) -> Joint:
    return Joint(part=part, name=name, centre=np.array([0.0, y, 0.0]), radius=1.0, boundary_size=10, method=method)


@pytest.mark.parametrize("method, hip_y, ankle_y, expected_y",
                         [("axis", 11.0, 1.0, 10.0), ("axis", 9.5, 1.0, 9.5), ("welded", 11.0, 1.0, 11.0),
                          ("axis", 11.0, 5.0, 11.0)])
def test_a_thigh_longer_than_a_humans_is_cut_back_along_itself(method, hip_y, ankle_y, expected_y):
    """Knee at y = 5, ankle at 1: a shin of 4, so a thigh of at most 5 (limb-proportions.tsv:
    1.25 shins).  A hip 6 above the knee slides down to 5; one 4.5 above stays, as does a hip on a
    welded seam, which is where the mesh has it, and one over a shin of no length, which
    measures nothing."""
    joints = {"lThigh": _joint("lThigh", "l_hip", hip_y, method), "lShin": _joint("lShin", "l_knee", 5.0, "ends"),
              "lFoot": _joint("lFoot", "l_ankle", ankle_y, "section")}
    bounded = within_proportions(joints)
    assert np.allclose(bounded["lThigh"].centre, [0, expected_y, 0], atol=1e-12)
    assert bounded["lShin"] is joints["lShin"] and bounded["lFoot"] is joints["lFoot"]
    cut = expected_y != hip_y
    assert bounded["lThigh"].method == (f"{method} cut to 1.25 x lShin" if cut else method)


@pytest.mark.parametrize("name", korean_models())
def test_shared_hips_lie_within_a_human_thigh_of_the_knee(name, monkeypatch):
    """Jin's and Young's thighs reach up into the buttock, and the hip found in them lies 3.5 to 4.8 %
    of the height above the authored one; cut back to 1.25 shins, every hip of the eight figures is
    within 2.6 % (Hyun's 2.54; the figures' own thighs are 0.99-1.23 shins)."""
    figure = shared_figure(name)
    _, skeleton = skeleton_of(figure.obj)
    errors = joint_errors(figure, skeleton)
    for side in "lr":
        joints = {n: skeleton.joints[side + n].centre for n in ("Thigh", "Shin", "Foot")}
        ratio = np.linalg.norm(joints["Thigh"] - joints["Shin"]) / np.linalg.norm(joints["Shin"] - joints["Foot"])
        assert ratio <= 1.25 + 1e-9 and errors[side + "Thigh"] < 2.6, (side, ratio, errors[side + "Thigh"])
    if name.endswith(("Jin", "Young")):
        monkeypatch.setattr(tables, "limb_proportions", lambda: ())
        uncut = joint_errors(figure, skeleton_of(figure.obj)[1])
        assert min(uncut["lThigh"], uncut["rThigh"]) > 3.0, "the test must see the deep thighs"


def test_boundary_sets_are_recorded():
    _, skeleton = skeleton_of(require_shared("models", "makehuman", "makehuman.obj"))
    for joint in skeleton.joints.values():
        assert joint.boundary_size > 0 and joint.radius > 0
    assert skeleton.joints["lForeArm"].name == "l_elbow"


def test_end_sites_are_the_farthest_vertices():
    figure, skeleton = skeleton_of(require_shared("models", "makehuman", "makehuman.obj"))
    sites = {s.name: s for s in skeleton.sites}
    assert set(sites) >= {"skull_tip", "l_index_distal_tip", "r_forefoot_tip", "l_thumb_distal_tip"}
    tip = sites["l_index_distal_tip"].position
    points = figure.mesh.vertices[figure.parts["lIndex3"].vertices]
    centre = skeleton.joints["lIndex3"].centre
    assert np.isclose(np.linalg.norm(tip - centre), np.linalg.norm(points - centre, axis=1).max())
    assert sites["skull_tip"].position[1] > skeleton.joints["head"].centre[1]


@pytest.mark.parametrize("unit", list(METRES_PER_UNIT))
def test_units_are_detected_from_the_height(unit):
    for metres in (1.25, 1.6, 1.75, 2.1):
        assert detect_unit(metres / METRES_PER_UNIT[unit]) == (unit, True)


def test_makehuman_is_decimetres_and_comes_out_in_metres():
    figure = to_metres(map_parts(obj.read(require_shared("models", "makehuman", "makehuman.obj"))))
    assert figure.units.name == "dm" and figure.units.detected
    assert figure.height == pytest.approx(1.66589, rel=1e-6)


def test_given_units_and_z_up():
    mesh = obj.read(require_shared("models", "KoreanCharacter01Jin", "KoreanCharacter01Jin.obj"))
    figure = map_parts(mesh)
    in_cm = to_metres(figure, "cm")
    assert in_cm.height == pytest.approx(figure.height / 100)
    z_up = dataclasses.replace(figure, mesh=dataclasses.replace(mesh, vertices=mesh.vertices[:, [0, 2, 1]] * [1, -1, 1]))
    back = to_metres(z_up, "auto", "z")
    assert np.allclose(back.mesh.vertices, to_metres(figure).mesh.vertices)


def test_a_flat_figure_is_an_error():
    mesh = obj.read(require_shared("models", "KoreanCharacter01Jin", "KoreanCharacter01Jin.obj"))
    flat = dataclasses.replace(mesh, vertices=mesh.vertices * [1, 0, 1])
    with pytest.raises(ConversionError, match="no height"):
        to_metres(map_parts(flat))


def test_posture_does_not_matter():
    """Joint centres follow the parts when the whole figure is turned and moved."""
    path = require_shared("models", "KoreanCharacter03Hyun", "KoreanCharacter03Hyun.obj")
    mesh = obj.read(path)
    angle = 0.7
    turn = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    moved = dataclasses.replace(mesh, vertices=mesh.vertices @ turn.T + [3, 0, -2])
    _, a = skeleton_of(path)
    b = extract_joints(map_parts(moved))
    for part in a.joints:
        assert np.allclose(a.joints[part].centre @ turn.T + [3, 0, -2], b.joints[part].centre, atol=1e-9)





def _slit_tube(slit_rows: int):
    """_crowded_cylinder with a slit down its faces' first column in the top slit_rows rows."""
    vertices, triangles = _crowded_cylinder(crowd=0.0)
    rings, around = 21, 24
    face_row, face_column = np.divmod(np.arange((rings - 1) * around), around)
    slit = np.tile((face_column == 0) & (face_row >= rings - 1 - slit_rows), 2)
    return vertices, np.r_[triangles[:len(slit)][~slit], triangles[len(slit):]]


def test_a_section_checks_that_its_outline_closes():
    """A plane through a tube's slit meets two open edges: one opening, as a mesh's small hole
    gives, still passes; two slits do not; nor does an outline all on one side of its centre."""
    up, origin = np.array([0.0, 1.0, 0.0]), np.array([0.0, 8.0, 0.0])
    vertices, closed = _crowded_cylinder(crowd=0.0)
    centre, why = geometry.checked_section(vertices, closed, origin, up)
    assert why == "" and np.linalg.norm(centre - origin) < 1e-9
    vertices, slit = _slit_tube(10)
    centre, why = geometry.checked_section(vertices, slit, origin, up)
    assert why == "" and np.linalg.norm(centre - origin) < 0.1, "one opening is a hole, not an open cut"
    rings, around = 21, 24
    face_row, face_column = np.divmod(np.arange((rings - 1) * around), around)
    two = np.tile((face_column % 12 == 0) & (face_row >= 10), 2)
    opened = np.r_[closed[:len(two)][~two], closed[len(two):]]
    assert geometry.checked_section(vertices, opened, origin, up) == (None, "outline not closed")
    half = np.tile((face_column < 12) | (face_row < 10), 2)
    assert geometry.checked_section(vertices, closed[:len(half)][half], origin, up)[1] == (
        "outline not closed: its opening is wider than a hole")
    assert geometry.checked_section(vertices, closed, np.array([0.0, 20.0, 0.0]), up) == (None, "the plane misses the parent")


def test_a_shape_rule_whose_check_fails_falls_back_to_the_seam():
    """Sun's hip, whose surface folds over itself, crosses the plane through its seam with the
    chest along 24 open edges: a 'section' chest falls back to the seam, and says so; where the
    rule's check passes (Hyun's chest) the section's centre serves."""
    for name, serves in (("KoreanCharacter12Sun", False), ("KoreanCharacter03Hyun", True)):
        figure = map_parts(obj.read(shared_figure(name).obj))
        parts = {n: dataclasses.replace(p, centre_from="section" if n == "chest" else p.centre_from)
                 for n, p in figure.parts.items()}
        chest = extract_joints(dataclasses.replace(figure, parts=parts)).joints["chest"]
        if serves:
            assert chest.method == "section" and chest.why == "the parent's closed section through the seam"
        else:
            assert chest.method == "boundary" and chest.why == "section: fallback, outline not closed", chest.why
            assert np.array_equal(chest.centre, chest.boundary.mean(axis=0))


def test_limb_rules_fall_back_when_the_limb_is_too_coarse_to_check():
    """Ga decimated to a tenth of its faces: its right shin keeps too few closed sections for a
    bone's axis, and its upper arms' ends too few points for a sphere; each joint falls back to
    its seam's centre and says why."""
    from support.robustness import decimated

    figure = map_parts(obj.read(shared_figure("KoreanCharacter06Ga").obj))
    joints = extract_joints(map_parts(decimated(figure, 0.1))).joints
    assert joints["rShin"].why == "ends: fallback, a bone's axis is not fitted: too few closed sections"
    assert joints["lShldr"].why == "socket: fallback, fewer than 6 points at the limb's end"
    for name in ("rShin", "lShldr"):
        assert joints[name].method == "boundary" and np.array_equal(joints[name].centre, joints[name].boundary.mean(axis=0))


def test_a_seam_touching_on_one_side_takes_the_parents_section():
    """No's chest meets its hip round the front only: the boundary set leaves 183 degrees of the
    seam's ring empty, and its mean lies 3.4 % of the height from the authored joint; the hip's
    cross-section through the seam comes within 0.9 %."""
    figure = shared_figure("KoreanCharacter07No")
    _, skeleton = skeleton_of(figure.obj)
    chest = skeleton.joints["chest"]
    errors = joint_errors(figure, skeleton)
    on_seam = np.linalg.norm(chest.boundary.mean(axis=0) - figure.truth["joints"]["chest"]) / figure.height * 100
    assert chest.method == "section" and chest.why.startswith("seam: the boundary set covers an arc only")
    assert errors["chest"] < 0.9 and on_seam > 3.0, (errors["chest"], on_seam)
    unchecked = extract_joints(map_parts(obj.read(figure.obj)), rules=dataclasses.replace(DEFAULT_RULES, arc_gap=np.inf))
    assert np.array_equal(unchecked.joints["chest"].centre, chest.boundary.mean(axis=0))
