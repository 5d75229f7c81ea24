"""The X3D scene graph of a humanoid and its motion, as an lxml tree in the XML encoding
(ISO/IEC 19776-1), which the encoders in formats/ serialise; builders are named after the nodes
they make and grouped by the X3D component that defines them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from lxml import etree

from . import __version__
from .constants import tol
from .errors import ConversionError
from .interpolation import sampled_rotations
from .kinematics import angles_of, axis_angle
from .model import Geometry, Humanoid, HumanoidJoint, Motion, Segment, Site, Skin
from .options import MOTION_NODES
from .x3d_fields import (COORDINATE_DECIMALS, NORMAL_DECIMALS, TEXCOORD_DECIMALS, mf, mf_string, number_bytes,
                         rotation, vec3)


@dataclass(frozen=True)
class X3DVersion:
    """What an X3D edition calls the H-Anim component, which H-Anim it carries, and whether its
    HAnim nodes' DEFs start with the humanoid's name (else with DEF_PREFIX)."""

    x3d: str
    hanim: str
    component: str
    humanoid_version: str
    named_defs: bool = False


# HAnim 2.0 (ISO/IEC 19774-1, the X3D 4.0 edition) names a humanoid's nodes <humanoid name>_<node name>, as
# the Web3D consortium's X3D tools check; X3D 3.3's H-Anim 1.0 humanoids keep the hanim_ prefix they always had
X3D_VERSIONS = {
    "3.3": X3DVersion("3.3", "1.0", "H-Anim", "1.0"),
    "4.0": X3DVersion("4.0", "2.0", "HAnim", "2.0", named_defs=True),
}
DEF_PREFIX = "hanim"
DEF_FALLBACK = "humanoid"  # the prefix of a humanoid whose name has no letter or digit

SKIN_COLOUR = "0.8 0.62 0.5"
SPECULAR_COLOUR = "0.1 0.1 0.1"
SHININESS = "0.1"
SKY_COLOUR = "0.92 0.93 0.95"  # the Background, a light grey-blue
CREASE_ANGLE = "1.2"  # radians: smooth shading across edges flatter than this, where the OBJ has no normals
WEIGHT_DECIMALS = 6
KEY_DECIMALS = 6  # an interpolator's keys and key values
VIEW_MARGIN = 1.15  # a Viewpoint frames the figure's largest extent and this much more
COMPONENT_LEVEL = "1"  # of the H-Anim component, which is all a humanoid needs
SKELETAL_CONFIGURATION = "BASIC"  # HAnim 2.0: the skeleton is the standard's, joint centres and frames as defined there
FIELD_OF_VIEW = 0.785398  # the X3D default, pi / 4
_XSI = "http://www.w3.org/2001/XMLSchema-instance"

# Every element x3d_document makes; validation compiles only these declarations of the XSD in full
ELEMENTS = frozenset({
    "X3D", "head", "component", "meta", "Scene", "WorldInfo", "NavigationInfo", "Background", "Viewpoint",
    "HAnimHumanoid", "HAnimJoint", "HAnimSegment", "HAnimSite", "Shape", "Appearance", "Material",
    "IndexedFaceSet", "Coordinate", "Normal", "TextureCoordinate", "TimeSensor", "OrientationInterpolator",
    "ROUTE", "PositionInterpolator", "HAnimMotion",
})
MOTION_COMPONENT_LEVEL = "2"  # of the HAnim component: what an HAnimMotion node needs
DEFAULT_FRAME_TIME = 1 / 30  # seconds between an HAnimMotion's frames, for motion not sampled from a clip
HANIM_MOTION_VERSION = "4.0"  # the X3D edition that has HAnimMotion


def x3d_document(humanoid: Humanoid, motion: Motion | None = None, x3d_version: str = "3.3",
              title: str | None = None, meta: dict[str, str] | None = None) -> etree._ElementTree:
    """The X3D document of the humanoid, animated by motion when given."""
    version = X3D_VERSIONS[x3d_version]
    root = X3D(version, title or humanoid.name, meta or {})
    scene = etree.SubElement(root, "Scene")
    scene.append(WorldInfo(title or humanoid.name))
    scene.append(NavigationInfo())
    scene.append(Background())
    for viewpoint in viewpoints(humanoid.view_bounds if humanoid.view_bounds is not None else humanoid.bounds):
        scene.append(viewpoint)
    scene.append(HAnimHumanoid(humanoid, version))
    tree = etree.ElementTree(root)
    return with_motion(tree, motion) if motion is not None else tree


def with_motion(tree: etree._ElementTree, motion: Motion, motion_node: str = MOTION_NODES[0],
                view_bounds: np.ndarray | None = None) -> etree._ElementTree:
    """The document with the motion added: its clock, interpolators and routes in the scene, or
    (motion_node hanim-motion, X3D 4.0) one HAnimMotion in the humanoid; when the motion moves the
    root, the viewpoints frame view_bounds (the figure's box) wherever the root takes it."""
    if motion.translations and view_bounds is not None:
        _reframe(tree, motion, view_bounds)
    if motion_node == "hanim-motion":
        return _with_hanim_motion(tree, motion)
    scene = tree.getroot().find("Scene")
    defs = {j.get("name"): j.get("DEF") for j in scene.iter("HAnimJoint") if j.get("DEF")}
    for node in animation_nodes(motion, defs):
        scene.append(node)
    return tree


def _reframe(tree: etree._ElementTree, motion: Motion, bounds: np.ndarray) -> None:
    """The viewpoints made again for the box the figure sweeps as its root moves."""
    moves = np.concatenate([t.key_value for t in motion.translations])
    swept = np.array([bounds[0] + np.minimum(moves.min(axis=0), 0), bounds[1] + np.maximum(moves.max(axis=0), 0)])
    scene = tree.getroot().find("Scene")
    old = scene.findall("Viewpoint")
    at = list(scene).index(old[0])
    for element in old:
        scene.remove(element)
    for k, viewpoint in enumerate(viewpoints(swept, each_its_own=True)):
        scene.insert(at + k, viewpoint)


def _with_hanim_motion(tree: etree._ElementTree, motion: Motion) -> etree._ElementTree:
    root = tree.getroot()
    if root.get("version") != HANIM_MOTION_VERSION:
        raise ConversionError(f"HAnimMotion is an X3D {HANIM_MOTION_VERSION} node: use --x3d-version {HANIM_MOTION_VERSION}")
    root.find("head").find("component").set("level", MOTION_COMPONENT_LEVEL)
    humanoid = root.find("Scene").find("HAnimHumanoid")
    humanoid.append(HAnimMotion(motion))
    return tree


def doctype(x3d_version: str) -> str:
    return (f'<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D {x3d_version}//EN" '
            f'"https://www.web3d.org/specifications/x3d-{x3d_version}.dtd">')


def def_name(name: str, prefix: str = DEF_PREFIX) -> str:
    return f"{prefix}_{name}"


def def_prefix(humanoid_name: str) -> str:
    """A humanoid's name made a legal start of a DEF in XML (an NCName) and in the curly-brace
    encodings alike: letters, digits and underscores, not starting with a digit."""
    token = re.sub(r"\W+", "_", humanoid_name).strip("_") or DEF_FALLBACK
    return "_" + token if token[0].isdigit() else token


# Core component


def X3D(version: X3DVersion, title: str, meta: dict[str, str]) -> etree._Element:
    root = etree.Element("X3D", nsmap={"xsd": _XSI})
    root.set("profile", "Immersive")
    root.set("version", version.x3d)
    root.set(f"{{{_XSI}}}noNamespaceSchemaLocation", f"https://www.web3d.org/specifications/x3d-{version.x3d}.xsd")
    head = etree.SubElement(root, "head")
    etree.SubElement(head, "component", name=version.component, level=COMPONENT_LEVEL)
    etree.SubElement(head, "meta", name="title", content=title)
    for name, content in {"generator": f"poser2hanim {__version__}", **meta}.items():
        etree.SubElement(head, "meta", name=name, content=content)
    return root


def WorldInfo(title: str) -> etree._Element:
    return etree.Element("WorldInfo", title=title)


def ROUTE(from_node: str, from_field: str, to_node: str, to_field: str) -> etree._Element:
    return etree.Element("ROUTE", fromNode=from_node, fromField=from_field, toNode=to_node, toField=to_field)


# Navigation and Environmental effects components


def NavigationInfo() -> etree._Element:
    return etree.Element("NavigationInfo", type='"EXAMINE" "ANY"')


def Background() -> etree._Element:
    return etree.Element("Background", skyColor=SKY_COLOUR)


def viewpoints(bounds: np.ndarray, each_its_own: bool = False) -> list[etree._Element]:
    """A front and a side Viewpoint that frame the whole figure: both at the distance that fits its
    largest extent, or (each_its_own, for a box the figure sweeps as it moves) each at the distance
    that fits the box as it sees it."""
    centre = bounds.mean(axis=0)
    size = bounds[1] - bounds[0]
    # fit the taller of height and width into the field of view, with a margin
    fit = lambda extent: VIEW_MARGIN * extent / 2 / np.tan(FIELD_OF_VIEW / 2)  # noqa: E731
    front_distance = fit(max(size[1], size[0]) if each_its_own else max(size[1], size[0], size[2]))
    side_distance = fit(max(size[1], size[2])) if each_its_own else front_distance
    front = centre + np.array([0.0, 0.0, size[2] / 2 + front_distance])
    side = centre + np.array([size[0] / 2 + side_distance, 0.0, 0.0])
    return [
        Viewpoint("Front", front, np.array([0.0, 0.0, 1.0, 0.0]), centre),
        Viewpoint("Left side", side, np.array([0.0, 1.0, 0.0, np.pi / 2]), centre),
    ]


def Viewpoint(description: str, position: np.ndarray, orientation: np.ndarray, centre: np.ndarray) -> etree._Element:
    return etree.Element(
        "Viewpoint", description=description, position=vec3(position), orientation=rotation(orientation),
        centerOfRotation=vec3(centre), fieldOfView=f"{FIELD_OF_VIEW}",
    )


# H-Anim component


def HAnimHumanoid(humanoid: Humanoid, version: X3DVersion) -> etree._Element:
    node = etree.Element("HAnimHumanoid", DEF=_humanoid_def(humanoid), name=humanoid.name,
                         version=version.humanoid_version)
    if version.hanim == "2.0":  # fields HAnim 2.0 added
        node.set("loa", str(humanoid.loa))
        node.set("skeletalConfiguration", SKELETAL_CONFIGURATION)
    if humanoid.info:
        node.set("info", mf_string(humanoid.info))
    joints = {j.name: j for j in humanoid.joints}
    appearance = _Appearance()
    prefix = def_prefix(humanoid.name) if version.named_defs else DEF_PREFIX
    skeleton = HAnimJoint(joints, humanoid.joints[0].name, appearance, humanoid.skin, prefix)
    skeleton.set("containerField", "skeleton")
    node.append(skeleton)
    if humanoid.skin is not None:
        node.extend(skin_nodes(humanoid.skin, _humanoid_def(humanoid) + "_skin_coord", appearance))
    for joint in humanoid.joints:
        node.append(_use("HAnimJoint", def_name(joint.name, prefix), "joints"))
    for segment in humanoid.segments:
        node.append(_use("HAnimSegment", def_name(segment.name, prefix), "segments"))
    for site in humanoid.sites:
        node.append(_use("HAnimSite", def_name(site.name, prefix), "sites"))
    return node


def HAnimJoint(joints: dict[str, HumanoidJoint], name: str, appearance: "_Appearance",
               skin: Skin | None = None, prefix: str = DEF_PREFIX) -> etree._Element:
    """The joint and its subtree, each node's DEF prefix_name; with a skin, its weights on the skin
    and segments without meshes."""
    joint = joints[name]
    node = etree.Element("HAnimJoint", DEF=def_name(joint.name, prefix), name=joint.name, center=vec3(joint.centre))
    if joint.rotation is not None and not np.allclose(joint.rotation, np.eye(3), atol=tol.identity):
        node.set("rotation", rotation(axis_angle(joint.rotation)))
    if joint.translation is not None:
        node.set("translation", vec3(joint.translation))
    if skin is not None and joint.name in skin.weights:
        indices, weights = skin.weights[joint.name]
        node.set("skinCoordIndex", number_bytes(indices, 0))
        node.set("skinCoordWeight", number_bytes(weights, WEIGHT_DECIMALS))
    if joint.segment is not None:
        node.append(HAnimSegment(joint.segment, appearance, with_geometry=skin is None, prefix=prefix))
    for child in joint.children:
        node.append(HAnimJoint(joints, child, appearance, skin, prefix))
    return node


def HAnimSegment(segment: Segment, appearance: "_Appearance", with_geometry: bool = True,
                 prefix: str = DEF_PREFIX) -> etree._Element:
    node = etree.Element("HAnimSegment", DEF=def_name(segment.name, prefix), name=segment.name)
    if segment.geometry is not None and with_geometry:
        node.append(Shape(segment.geometry, appearance))
    for site in segment.sites:
        node.append(HAnimSite(site, prefix))
    return node


def HAnimSite(site: Site, prefix: str = DEF_PREFIX) -> etree._Element:
    return etree.Element("HAnimSite", DEF=def_name(site.name, prefix), name=site.name, translation=vec3(site.position))


def skin_nodes(skin: Skin, coordinate_def: str, appearance: "_Appearance") -> list[etree._Element]:
    """The skinCoord Coordinate, and the skin Shape whose geometry USEs it: the browser moves
    those points by the joints' weights, and the Shape shows them."""
    coordinate = etree.Element("Coordinate", DEF=coordinate_def, containerField="skinCoord")
    coordinate.set("point", number_bytes(skin.geometry.points, COORDINATE_DECIMALS))
    shape = Shape(skin.geometry, appearance, coordinate=etree.Element("Coordinate", USE=coordinate_def))
    shape.set("containerField", "skin")
    return [coordinate, shape]


def _use(node_type: str, defined: str, container: str) -> etree._Element:
    return etree.Element(node_type, USE=defined, containerField=container)


def _humanoid_def(humanoid: Humanoid) -> str:
    taken = {j.name for j in humanoid.joints} | {s.name for s in humanoid.segments} | {s.name for s in humanoid.sites}
    return def_name(humanoid.name if humanoid.name not in taken else humanoid.name + "_humanoid")


# Shape, Rendering, Geometry3D and Texturing components


class _Appearance:
    """One skin Appearance: DEF where it first appears, USE after."""

    name = "SkinAppearance"

    def __init__(self):
        self.defined = False

    def node(self) -> etree._Element:
        if self.defined:
            return etree.Element("Appearance", USE=self.name)
        self.defined = True
        appearance = etree.Element("Appearance", DEF=self.name)
        etree.SubElement(appearance, "Material", diffuseColor=SKIN_COLOUR, specularColor=SPECULAR_COLOUR,
                         shininess=SHININESS)
        return appearance


def Shape(geometry: Geometry, appearance: _Appearance, coordinate: etree._Element | None = None) -> etree._Element:
    node = etree.Element("Shape")
    node.append(appearance.node())
    node.append(IndexedFaceSet(geometry, coordinate))
    return node


def IndexedFaceSet(geometry: Geometry, coordinate: etree._Element | None = None) -> etree._Element:
    """The faces; their Coordinate node is made from the geometry's points unless given."""
    # Poser meshes are open at the seams and not always wound one way: draw both sides
    node = etree.Element("IndexedFaceSet", solid="false")
    # the arrays go in as ASCII bytes: lxml takes them without a round trip through str
    node.set("coordIndex", number_bytes(geometry.coord_index, 0))
    if geometry.normals is not None:
        node.set("normalIndex", number_bytes(geometry.normal_index, 0))
    else:
        node.set("creaseAngle", CREASE_ANGLE)
    if geometry.texcoords is not None:
        node.set("texCoordIndex", number_bytes(geometry.texcoord_index, 0))
    if coordinate is None:
        coordinate = etree.Element("Coordinate")
        coordinate.set("point", number_bytes(geometry.points, COORDINATE_DECIMALS))
    node.append(coordinate)
    if geometry.normals is not None:
        etree.SubElement(node, "Normal").set("vector", number_bytes(geometry.normals, NORMAL_DECIMALS))
    if geometry.texcoords is not None:
        etree.SubElement(node, "TextureCoordinate").set("point", number_bytes(geometry.texcoords, TEXCOORD_DECIMALS))
    return node


# Time and Interpolation components


def animation_nodes(motion: Motion, defs: dict[str, str] | None = None) -> list[etree._Element]:
    """The clock, an interpolator per joint and their routes; defs: each joint's DEF (default hanim_<joint>)."""
    defs = defs or {}
    clock = f"{motion.name}Clock"
    nodes = [TimeSensor(clock, motion.cycle_interval, motion.loop)]
    tracks = [(i.joint, f"{i.joint}_{motion.name}", OrientationInterpolator, i.key, i.key_value, "set_rotation")
              for i in motion.interpolators]
    tracks += [(t.joint, f"{t.joint}_{motion.name}_translation", PositionInterpolator, t.key, t.key_value,
                "set_translation") for t in motion.translations]
    routes = []
    for joint, name, interpolator, key, key_value, field in tracks:
        nodes.append(interpolator(name, key, key_value))
        routes.append(ROUTE(clock, "fraction_changed", name, "set_fraction"))
        routes.append(ROUTE(name, "value_changed", defs.get(joint, def_name(joint)), field))
    return nodes + routes


def TimeSensor(name: str, cycle_interval: float, loop: bool) -> etree._Element:
    return etree.Element("TimeSensor", DEF=name, cycleInterval=f"{cycle_interval:g}", loop="true" if loop else "false")


def OrientationInterpolator(name: str, key: np.ndarray, key_value: np.ndarray) -> etree._Element:
    return _interpolator("OrientationInterpolator", name, key, key_value)


def PositionInterpolator(name: str, key: np.ndarray, key_value: np.ndarray) -> etree._Element:
    return _interpolator("PositionInterpolator", name, key, key_value)


def _interpolator(tag: str, name: str, key: np.ndarray, key_value: np.ndarray) -> etree._Element:
    return etree.Element(tag, DEF=name, key=mf(key, KEY_DECIMALS), keyValue=mf(key_value, KEY_DECIMALS))


def HAnimMotion(motion: Motion) -> etree._Element:
    """The motion as one HAnimMotion (X3D 4.0, HAnim 2.0 part 2): its keys played back at the clip's
    frames, each joint's rotation as Z, Y, X Euler angles in degrees (R = Rz Ry Rx), the root's
    translation as positions before them."""
    frame_time = motion.frame_time or DEFAULT_FRAME_TIME
    count = max(2, int(round(motion.cycle_interval / frame_time)) + 1)
    fractions = np.linspace(0.0, 1.0, count)
    moved = {t.joint: t for t in motion.translations}
    joints, channels, columns = [], [], []
    for interpolator in motion.interpolators:
        angles = np.degrees(angles_of(sampled_rotations(interpolator.key, interpolator.key_value, fractions)))[:, ::-1]
        joints.append(interpolator.joint)
        if interpolator.joint in moved:
            channels.append(f"6 {' '.join(POSITION_CHANNELS)} {' '.join(ROTATION_CHANNELS)}")
            columns += [_sampled_positions(moved.pop(interpolator.joint), fractions), angles]
        else:
            channels.append(f"3 {' '.join(ROTATION_CHANNELS)}")
            columns.append(angles)
    for joint, translation in moved.items():
        joints.append(joint)
        channels.append(f"3 {' '.join(POSITION_CHANNELS)}")
        columns.append(_sampled_positions(translation, fractions))
    return etree.Element("HAnimMotion", DEF=f"{motion.name}Motion", description=motion.name, enabled="true",
                         loop="true" if motion.loop else "false", frameDuration=f"{motion.cycle_interval / (count - 1):g}",
                         joints=" ".join(joints), channels=" ".join(channels),
                         values=mf(np.hstack(columns), KEY_DECIMALS))


POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Zrotation", "Yrotation", "Xrotation")  # R = Rz Ry Rx, as BVH applies them in the order listed


def _sampled_positions(translation, fractions: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(fractions, translation.key, translation.key_value[:, k]) for k in range(3)], 1)
