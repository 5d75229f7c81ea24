"""The encodings besides XML: ClassicVRML (.x3dv), VRML97 with H-Anim 1.1 (.wrl), JSON (.x3dj, .json) and the
standalone X_ITE page (.html).

Each is read back and compared with the XML tree it came from (DEFs, ROUTEs, joint centres, face lists,
keyframes), and its files are loaded in Castle Game Engine (tovrmlx3d, view3dscene) and in X_ITE inside
Chromium, in one browser session; tests/test_encoding_tables.py checks the tables the encoders read.
"""

from __future__ import annotations

import copy
import json
import re
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import REPO, SAMPLES, SHARED, require_shared, sample_names
from converter import tables
from converter.errors import ConversionError
from converter.formats import ENCODERS, html_page, wrl, x3dj, x3dv
from converter.pipeline import Options, convert
from converter.x3d_fields import number_bytes
from test_browser import HERE, MIN_COVERAGE, SCREENS, castle, coverage, require_browsers, xite_problems

BUILD = REPO / "build" / "encodings"
SHARED_FIGURE = "makehuman"  # the biggest shared figure: 52 parts, welded
LOCAL_XITE = "/x_ite/x_ite.min.js"  # where tests/browser/xite.mjs serves the installed X_ITE
SLOW_CASES = {"welded-4.0"}  # its salute, in HAnim 2.0's joints, takes seconds to solve


# The cases: every sample with its salute and still, a shared figure, a skinned humanoid, X3D 4.0


def cases() -> dict[str, tuple[Path, Options]]:
    found = {}
    for name in sample_names():
        found[name] = (SAMPLES / f"{name}.obj", Options())
        found[f"{name}-still"] = (SAMPLES / f"{name}.obj", Options(animation="none"))
    if (SHARED / "models" / SHARED_FIGURE).is_dir():
        found[SHARED_FIGURE] = (SHARED / "models" / SHARED_FIGURE / f"{SHARED_FIGURE}.obj", Options())
        found[f"{SHARED_FIGURE}-still"] = (SHARED / "models" / SHARED_FIGURE / f"{SHARED_FIGURE}.obj",
                                           Options(animation="none"))
    found["simple-skinned"] = (SAMPLES / "simple.obj", Options(skin="skinned"))
    found["welded-4.0"] = (SAMPLES / "welded.obj", Options(x3d_version="4.0"))
    return found


def case_params() -> list:
    """Every case as a test parameter, SLOW_CASES marked slow."""
    return [pytest.param(name, marks=pytest.mark.slow) if name in SLOW_CASES else name for name in cases()]


def x3d33_cases() -> list[str]:
    return [name for name, (_, options) in cases().items() if options.x3d_version == "3.3"]


class Trees(dict):
    """Each case's validated XML tree, built when first asked for."""

    def __missing__(self, name: str) -> etree._ElementTree:
        source, options = cases()[name]
        self[name] = convert(source, None, options).tree
        return self[name]


@pytest.fixture(scope="session")
def trees() -> Trees:
    return Trees()


def encoded(tree: etree._ElementTree, suffix: str, **settings) -> bytes:
    return ENCODERS[suffix](tree, **settings)


# Reading the classic syntax back: tokens, nodes by the tables' types, ROUTEs

TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|#[^\n]*|[\[\]{}]|[^\s\[\]{}"#,]+')
SF_SIZES = {"SFVec2f": 2, "SFVec3f": 3, "SFColor": 3, "SFRotation": 4, "SFColorRGBA": 4}


@dataclass
class Node:
    type: str | None
    def_: str | None = None
    use: str | None = None
    fields: dict = field(default_factory=dict)


class ClassicFile:
    """A .x3dv or .wrl file parsed by the X3D types of its fields (VRML97 names mapped back when vrml97)."""

    def __init__(self, text: str, vrml97: bool):
        self.tokens = [t for t in TOKEN.findall(text) if not t.startswith("#")]
        self.at = 0
        self.vrml97 = vrml97
        self.x3d_types = {d.vrml97: n for n, d in tables.x3d_nodes().items()} if vrml97 else None
        self.statements, self.protos, self.routes, self.nodes = [], [], [], []
        while self.at < len(self.tokens):
            self.statement()

    def next(self) -> str:
        self.at += 1
        return self.tokens[self.at - 1]

    def statement(self) -> None:
        word = self.next()
        if word in ("PROFILE", "COMPONENT"):
            self.statements.append((word, self.next()))
        elif word == "META":
            self.statements.append((word, json.loads(self.next()), json.loads(self.next())))
        elif word == "PROTO":
            self.protos.append(self.next())
            self.skip("[", "]")
            self.skip("{", "}")
        elif word == "ROUTE":
            source, to, target = self.next(), self.next(), self.next()
            assert to == "TO"
            self.routes.append((*source.split("."), *target.split(".")))
        else:
            self.at -= 1
            self.nodes.append(self.node())

    def skip(self, opening: str, closing: str) -> None:
        assert self.next() == opening
        depth = 1
        while depth:
            token = self.next()
            depth += (token == opening) - (token == closing)

    def node(self) -> Node:
        word = self.next()
        if word == "USE":
            return Node(None, use=self.next())
        def_ = None
        if word == "DEF":
            def_, word = self.next(), self.next()
        kind = self.x3d_types[word] if self.vrml97 else word
        assert kind in tables.x3d_nodes(), word
        assert self.next() == "{"
        node = Node(kind, def_)
        fields = tables.x3d_field_types()[kind]
        by_name = {f.vrml97: f for f in fields.values() if f.vrml97} if self.vrml97 else fields
        while self.tokens[self.at] != "}":
            definition = by_name[self.next()]
            node.fields[definition.name] = self.value(definition.type)
        self.next()
        return node

    def value(self, kind: str):
        if kind == "SFNode":
            return None if self.tokens[self.at] == "NULL" and self.next() else self.node()
        if kind == "MFNode":
            if self.tokens[self.at] != "[":
                return [self.node()]
            self.next()
            nodes = []
            while self.tokens[self.at] != "]":
                nodes.append(self.node())
            self.next()
            return nodes
        if kind.startswith("MF") and self.tokens[self.at] == "[":
            end = self.tokens.index("]", self.at)
            values, self.at = self.tokens[self.at + 1:end], end + 1
            return values
        return [self.next() for _ in range(SF_SIZES.get(kind, 1))]

    def walk(self, nodes: list[Node] | None = None):
        """Every node, in file order."""
        for node in self.nodes if nodes is None else nodes:
            yield node
            for value in node.fields.values():
                if isinstance(value, Node):
                    yield from self.walk([value])
                elif isinstance(value, list) and value and isinstance(value[0], Node):
                    yield from self.walk(value)


def xml_nodes(tree: etree._ElementTree):
    return [e for e in tree.getroot().iter() if isinstance(e.tag, str) and e.tag in tables.x3d_nodes()]


def xml_numbers(text: str) -> np.ndarray:
    return np.array(text.split(), dtype=float)


def expected_renames(tree: etree._ElementTree) -> dict[str, str]:
    """The DEF names the .wrl gives: hanim_ + the H-Anim 1.1 name of the joint or site."""
    names = tables.standard("1.0").vrml97_names
    return {e.get("DEF"): "hanim_" + names[e.get("name")] for e in tree.getroot().iter("HAnimJoint", "HAnimSite")
            if e.get("DEF") and e.get("name") in names and names[e.get("name")] != e.get("name")}


def xml_facts(tree: etree._ElementTree, renames: dict[str, str] | None = None) -> dict:
    rename = (lambda n: renames.get(n, n)) if renames else (lambda n: n)
    nodes = xml_nodes(tree)
    root = tree.getroot()
    return {
        "defs": sorted(rename(e.get("DEF")) for e in nodes if e.get("DEF")),
        "uses": sorted(rename(e.get("USE")) for e in nodes if e.get("USE")),
        "routes": [(rename(r.get("fromNode")), r.get("fromField"), rename(r.get("toNode")), r.get("toField"))
                   for r in root.iter("ROUTE")],
        "centres": {rename(j.get("DEF")): xml_numbers(j.get("center")).tolist() for j in root.iter("HAnimJoint")
                    if j.get("DEF")},
        "faces": [len(f.get("coordIndex").split()) for f in root.iter("IndexedFaceSet")],
        "points": [len(c.get("point").split()) for c in root.iter("Coordinate") if c.get("point")],
        "keys": {i.get("DEF"): xml_numbers(i.get("keyValue")).tolist() for i in root.iter("OrientationInterpolator")},
    }


def classic_facts(parsed: ClassicFile) -> dict:
    nodes = list(parsed.walk())
    return {
        "defs": sorted(n.def_ for n in nodes if n.def_),
        "uses": sorted(n.use for n in nodes if n.use),
        "routes": parsed.routes,
        "centres": {n.def_: [float(v) for v in n.fields["center"]] for n in nodes if n.type == "HAnimJoint"},
        "faces": [len(n.fields["coordIndex"]) for n in nodes if n.type == "IndexedFaceSet"],
        "points": [len(n.fields["point"]) for n in nodes if n.type == "Coordinate" and "point" in n.fields],
        "keys": {n.def_: [float(v) for v in n.fields["keyValue"]] for n in nodes
                 if n.type == "OrientationInterpolator"},
    }


@pytest.mark.parametrize("name", case_params())
def test_classic_vrml_reads_back_as_the_tree(trees, name):
    tree = trees[name]
    text = encoded(tree, ".x3dv").decode()
    version = tree.getroot().get("version")
    component = "H-Anim" if version == "3.3" else "HAnim"
    assert text.startswith(f"#X3D V{version} utf8\nPROFILE Immersive\nCOMPONENT {component}:1\n")
    parsed = ClassicFile(text, vrml97=False)
    metas = [("META", m.get("name"), m.get("content")) for m in tree.getroot().iter("meta")]
    assert [s for s in parsed.statements if s[0] == "META"] == metas
    facts = xml_facts(tree)
    assert classic_facts(parsed) == facts
    assert len(facts["centres"]) >= 18 and sum(facts["faces"]) > 100
    assert bool(facts["routes"]) == ("still" not in name)


@pytest.mark.parametrize("name", x3d33_cases())
def test_vrml97_reads_back_as_the_tree_in_hanim_1_1_form(trees, name):
    tree = trees[name]
    text = encoded(tree, ".wrl").decode()
    assert text.startswith("#VRML V2.0 utf8\n")
    parsed = ClassicFile(text, vrml97=True)
    renames = expected_renames(tree)
    assert renames["hanim_humanoid_root"] == "hanim_HumanoidRoot"
    assert classic_facts(parsed) == xml_facts(tree, renames)
    assert parsed.protos == ["Humanoid", "Joint", "Segment", "Site"]  # no Displacer: none is used
    nodes = list(parsed.walk())
    humanoid = next(n for n in nodes if n.type == "HAnimHumanoid")
    assert humanoid.fields["version"] == ['"1.1"']
    assert len(humanoid.fields["skeleton"]) == 1 and humanoid.fields["skeleton"][0].fields["name"] == ['"HumanoidRoot"']
    assert len(humanoid.fields["joints"]) == len(tree.getroot().findall(".//HAnimJoint[@DEF]"))
    sites = {json.loads(n.fields["name"][0]) for n in nodes if n.type == "HAnimSite"}
    assert sites and sites <= tables.standard("1.0").vrml97_sites
    for word in ("HAnim", "skeleton", "centerOfRotation", "COMPONENT", "META"):
        assert word not in text.split("\n\n", 1)[1], word  # below the comment lines
    world = next(n for n in nodes if n.type == "WorldInfo")
    assert '"generator: poser2hanim 0.1.0"' in world.fields["info"]


def test_vrml97_lists_what_it_leaves_out(trees):
    text = encoded(trees["simple"], ".wrl").decode()
    assert "# X3D fields VRML97 has no form for, left out: Viewpoint centerOfRotation\n" in text
    assert "(profile Immersive, component H-Anim level 1)" in text


def test_vrml97_declares_displacer_only_when_used(trees):
    tree = copy.deepcopy(trees["simple"])
    segment = tree.getroot().find(".//HAnimSegment[@name='skull']")
    etree.SubElement(segment, "HAnimDisplacer", name="skull_bulge", coordIndex="0 1 2",
                     displacements="0 0.01 0 0 0.01 0 0 0.01 0", weight="0.5")
    text = encoded(tree, ".wrl").decode()
    parsed = ClassicFile(text, vrml97=True)
    assert parsed.protos == ["Humanoid", "Joint", "Segment", "Site", "Displacer"]
    displacer = next(n for n in parsed.walk() if n.type == "HAnimDisplacer")
    assert displacer.fields["coordIndex"] == ["0", "1", "2"] and displacer.fields["weight"] == ["0.5"]
    assert "displacers [\n" in text


@pytest.mark.slow  # the welded-4.0 case
def test_vrml97_of_an_x3d_4_tree_is_refused(trees):
    with pytest.raises(ConversionError, match=r"\.wrl carries H-Anim 1\.1.*--x3d-version 3\.3"):
        wrl.encode(trees["welded-4.0"])


# Reading the JSON back


def json_nodes(value):
    """(node type, body) of every node object in a JSON X3D document, ROUTEs included."""
    if isinstance(value, list):
        for item in value:
            yield from json_nodes(item)
    elif isinstance(value, dict):
        for key, item in value.items():
            if (key in tables.x3d_nodes() or key == "ROUTE") and isinstance(item, dict):
                yield key, item
            yield from json_nodes(item)


def json_facts(document: dict) -> dict:
    nodes = list(json_nodes(document))
    return {
        "defs": sorted(b["@DEF"] for t, b in nodes if "@DEF" in b),
        "uses": sorted(b["@USE"] for t, b in nodes if "@USE" in b),
        "routes": [(b["@fromNode"], b["@fromField"], b["@toNode"], b["@toField"]) for t, b in nodes if t == "ROUTE"],
        "centres": {b["@DEF"]: b["@center"] for t, b in nodes if t == "HAnimJoint" and "@DEF" in b},
        "faces": [len(b["@coordIndex"]) for t, b in nodes if t == "IndexedFaceSet"],
        "points": [len(b["@point"]) for t, b in nodes if t == "Coordinate" and "@point" in b],
        "keys": {b["@DEF"]: b["@keyValue"] for t, b in nodes if t == "OrientationInterpolator"},
    }


@pytest.mark.parametrize("name", case_params())
def test_json_reads_back_as_the_tree(trees, name):
    tree = trees[name]
    document = json.loads(encoded(tree, ".x3dj"))
    x3d = document["X3D"]
    version = tree.getroot().get("version")
    assert x3d["encoding"] == "UTF-8" and x3d["@profile"] == "Immersive" and x3d["@version"] == version
    assert x3d["@xsd:noNamespaceSchemaLocation"] == f"https://www.web3d.org/specifications/x3d-{version}.xsd"
    assert x3d["JSON schema"] == f"https://www.web3d.org/specifications/x3d-{version}-JSONSchema.json"
    assert x3d["head"]["component"] == [{"@name": "H-Anim" if version == "3.3" else "HAnim", "@level": 1}]
    assert x3d["head"]["meta"][0] == {"@name": "title", "@content": tree.getroot().find("head/meta").get("content")}
    assert json_facts(document) == xml_facts(tree)
    humanoid = next(b for t, b in json_nodes(document) if t == "HAnimHumanoid")
    assert isinstance(humanoid["-skeleton"], list) and len(humanoid["-skeleton"]) == 1
    assert all(list(j) == ["HAnimJoint"] and list(j["HAnimJoint"]) == ["@USE"] for j in humanoid["-joints"])
    assert humanoid["@info"][0].startswith("height=")
    shapes = [b for t, b in json_nodes(document) if t == "Shape"]
    assert all(isinstance(s["-geometry"], dict) and list(s["-geometry"]) == ["IndexedFaceSet"] for s in shapes)
    clocks = [b for t, b in json_nodes(document) if t == "TimeSensor"]
    assert all(c["@loop"] is True and isinstance(c["@cycleInterval"], (int, float)) for c in clocks)
    if version == "4.0":
        assert isinstance(humanoid["@loa"], int) and humanoid["@skeletalConfiguration"] == "BASIC"


def test_skinned_humanoid_keeps_its_skin_in_every_encoding(trees):
    tree = trees["simple-skinned"]
    humanoid = tree.getroot().find(".//HAnimHumanoid")
    skin_coord = humanoid.find("Coordinate[@containerField='skinCoord']")
    weighted = [j for j in humanoid.iter("HAnimJoint") if j.get("skinCoordIndex")]
    assert skin_coord is not None and weighted
    document = json.loads(encoded(tree, ".x3dj"))
    body = next(b for t, b in json_nodes(document) if t == "HAnimHumanoid")
    assert body["-skinCoord"]["Coordinate"]["@DEF"] == skin_coord.get("DEF")
    assert body["-skinCoord"]["Coordinate"]["@point"] == xml_numbers(skin_coord.get("point")).tolist()
    skin = body["-skin"][0]["Shape"]["-geometry"]["IndexedFaceSet"]["-coord"]
    assert skin == {"Coordinate": {"@USE": skin_coord.get("DEF")}}
    for suffix, vrml97 in ((".x3dv", False), (".wrl", True)):
        parsed = ClassicFile(encoded(tree, suffix).decode(), vrml97)
        joints = {n.def_: n for n in parsed.walk() if n.type == "HAnimJoint"}
        renames = expected_renames(tree) if vrml97 else {}
        for joint in weighted:
            node = joints[renames.get(joint.get("DEF"), joint.get("DEF"))]
            assert node.fields["skinCoordIndex"] == joint.get("skinCoordIndex").split()
            assert node.fields["skinCoordWeight"] == joint.get("skinCoordWeight").split()
        humanoid_node = next(n for n in parsed.walk() if n.type == "HAnimHumanoid")
        assert humanoid_node.fields["skinCoord"].def_ == skin_coord.get("DEF")
        assert humanoid_node.fields["skin"][0].fields["geometry"].fields["coord"].use == skin_coord.get("DEF")


# Numbers, strings, errors


def synthetic_tree(point: str, coord_index: str) -> etree._ElementTree:
    root = etree.fromstring(
        "<X3D profile='Immersive' version='3.3'><head><meta name='title' content='a \"quoted\" \\ title'/></head>"
        "<Scene><WorldInfo title='t' info='\"one \\\"q\\\"\" \"two\"'/>"
        "<Shape><IndexedFaceSet solid='false'><Coordinate/></IndexedFaceSet></Shape></Scene></X3D>")
    faces = root.find(".//IndexedFaceSet")
    faces.set("coordIndex", coord_index)
    faces.find("Coordinate").set("point", point)
    return etree.ElementTree(root)


def test_big_arrays_are_copied_not_parsed():
    rng = np.random.default_rng(1)
    points = rng.normal(size=(200_000, 3))
    index = np.c_[rng.integers(0, len(points), size=(200_000, 3)), -np.ones(200_000, int)]
    tree = synthetic_tree(number_bytes(points, 6).decode(), number_bytes(index, 0).decode())
    start = time.perf_counter()
    classic = x3dv.encode(tree)
    document = json.loads(x3dj.encode(tree))
    elapsed = time.perf_counter() - start
    faces = tree.getroot().find(".//IndexedFaceSet")
    assert f"coordIndex [ {faces.get('coordIndex')} ]".encode() in classic
    assert f"point [ {faces.find('Coordinate').get('point')} ]".encode() in classic
    shape = next(b for t, b in json_nodes(document) if t == "IndexedFaceSet")
    assert np.array_equal(shape["@coordIndex"], index.ravel())
    assert np.array_equal(shape["-coord"]["Coordinate"]["@point"], np.round(points, 6).ravel())
    assert elapsed < 10, f"{elapsed:.1f} s for 1.4 million numbers"


def test_json_writes_c_number_forms_as_json_numbers():
    tree = synthetic_tree("+1 .5 1. , 007 -.25e+2 1E-3", "0 1 2 -1")
    document = json.loads(x3dj.encode(tree))
    point = next(b for t, b in json_nodes(document) if t == "Coordinate")["@point"]
    assert point == [1, 0.5, 1, 7, -25, 0.001]


def test_strings_are_quoted_and_escaped():
    tree = synthetic_tree("0 0 0", "0 0 0 -1")
    classic = x3dv.encode(tree).decode()
    assert 'META "title" "a \\"quoted\\" \\\\ title"\n' in classic
    assert 'info [ "one \\"q\\"" "two" ]' in classic and "solid FALSE" in classic
    document = json.loads(x3dj.encode(tree))
    assert document["X3D"]["head"]["meta"][0]["@content"] == 'a "quoted" \\ title'
    world = next(b for t, b in json_nodes(document) if t == "WorldInfo")
    assert world["@info"] == ['one "q"', "two"]
    assert next(b for t, b in json_nodes(document) if t == "IndexedFaceSet")["@solid"] is False


TYPED = [".x3dv", ".wrl", ".x3dj"]


def unknown_field(tree):
    tree.getroot().find(".//HAnimJoint[@name='l_elbow']").set("elbowGrease", "1")


def unknown_node(tree):
    tree.getroot().find(".//HAnimSegment[@name='skull']").append(etree.Element("Sphere", radius="0.1"))


def unknown_statement_attribute(tree):
    tree.getroot().find(".//ROUTE").set("priority", "high")


@pytest.mark.parametrize("suffix", TYPED)
@pytest.mark.parametrize("damage, message", [
    (unknown_field, "HAnimJoint field elbowGrease: no X3D type is known"),
    (unknown_node, "no X3D node type Sphere is known"),
    (unknown_statement_attribute, "ROUTE field priority: no X3D type is known"),
])
def test_what_the_tables_do_not_know_is_an_error(trees, suffix, damage, message):
    tree = copy.deepcopy(trees["simple"])
    damage(tree)
    with pytest.raises(ConversionError, match=message):
        encoded(tree, suffix)


def test_json_refuses_a_number_field_that_holds_no_numbers():
    tree = synthetic_tree("0 0 zero", "0 1 2 -1")
    with pytest.raises(ConversionError, match="Coordinate field point is an MFVec3f, but its value is not a list"):
        x3dj.encode(tree)


# The standalone page


def test_html_page_loads_x_ite_from_its_cdn_and_holds_the_scene(trees):
    tree = trees["simple"]
    page = html_page.encode(tree).decode()
    assert html_page.XITE_URL == "https://cdn.jsdelivr.net/npm/x_ite@15.0.1/dist/x_ite.min.js"
    assert f'<script src="{html_page.XITE_URL}"></script>' in page
    assert json.loads((HERE / "package.json").read_text())["dependencies"]["x_ite"] == "15.0.1"
    assert page.startswith("<!DOCTYPE html>\n") and "<title>simple</title>" in page
    assert "/>" not in page and "<?xml" not in page
    inline = page[page.index("<X3D "):page.index("</X3D>") + len("</X3D>")]
    scene = etree.fromstring(re.sub(r"(<meta [^>]*)>", r"\1/>", inline))
    original = [(e.tag, {k: v for k, v in e.attrib.items() if not k.startswith("{")}) for e in tree.getroot().iter()]
    assert [(e.tag, dict(e.attrib)) for e in scene.iter()] == original
    local = html_page.encode(tree, xite_url=LOCAL_XITE).decode()
    assert f'<script src="{LOCAL_XITE}"></script>' in local and html_page.XITE_URL not in local


# Through the pipeline: the encoder comes from the target's extension


@pytest.mark.parametrize("suffix", [".x3dv", ".wrl", ".x3dj", ".json", ".html"])
def test_convert_writes_each_encoding(tmp_path, suffix):
    target = tmp_path / f"simple{suffix}"
    convert(SAMPLES / "simple.obj", target, Options(xite_url=LOCAL_XITE))
    data = target.read_bytes()
    starts = {".x3dv": b"#X3D V3.3 utf8\n", ".wrl": b"#VRML V2.0 utf8\n", ".x3dj": b'{\n "X3D": {',
              ".json": b'{\n "X3D": {', ".html": b"<!DOCTYPE html>\n"}
    assert data.startswith(starts[suffix])
    if suffix in (".x3dj", ".json"):
        assert json.loads(data)["X3D"]["@version"] == "3.3"
    if suffix == ".html":
        assert f'src="{LOCAL_XITE}"'.encode() in data


def test_shared_figure_is_among_the_cases():
    require_shared("models", SHARED_FIGURE)
    assert SHARED_FIGURE in cases() and f"{SHARED_FIGURE}-still" in cases()


# In Castle Game Engine and X_ITE


@pytest.fixture(scope="session")
def browsers():
    require_browsers()


@pytest.fixture(scope="session")
def files(trees) -> dict[tuple[str, str], Path]:
    """Every case in every encoding, and its XML, under build/encodings/; stems name case and encoding,
    so screenshots never overwrite each other. Pages load the X_ITE the test server serves."""
    BUILD.mkdir(parents=True, exist_ok=True)
    SCREENS.mkdir(parents=True, exist_ok=True)
    out = {}
    for name in cases():
        tree = trees[name]
        for suffix in (".x3d", ".x3dv", ".x3dj", ".wrl", ".html"):
            if suffix == ".wrl" and tree.getroot().get("version") != "3.3":
                continue
            path = BUILD / f"{name}-{suffix[1:]}{suffix}"
            path.write_bytes(encoded(tree, suffix, xite_url=LOCAL_XITE))
            out[name, suffix] = path
    return out


@pytest.mark.parametrize("name", x3d33_cases())
@pytest.mark.parametrize("suffix", [".x3dv", ".wrl"])
def test_castle_reads_without_a_warning(browsers, files, name, suffix):
    run = subprocess.run(["tovrmlx3d", str(files[name, suffix])], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0
    assert run.stderr.strip() == ""
    assert len(run.stdout) > 1000


CASTLE_RENDERED = ["simple", "simple-still", SHARED_FIGURE]


@pytest.mark.parametrize("name", CASTLE_RENDERED)
@pytest.mark.parametrize("suffix", [".x3dv", ".wrl"])
def test_castle_renders_and_plays(browsers, files, name, suffix):
    if name == SHARED_FIGURE:
        require_shared("models", SHARED_FIGURE)
    problems, images = castle(files[name, suffix])
    assert problems == []
    assert len(images) == 2 and min(coverage(image) for image in images) >= MIN_COVERAGE
    moved = not np.array_equal(images[0], images[1])
    assert moved == ("still" not in name), "the salute moves between t=0 and t=1 s"


# X_ITE looks at these, every one in a single browser session. A skinned .wrl is valid VRML97 and its
# joints turn, but its skin stays in the bind pose: H-Anim 1.1 leaves bending the skin to the application,
# and no VRML97 browser does it for a PROTO
XITE_LOADED = [(n, s) for n in ("simple", "simple-still", SHARED_FIGURE, "simple-skinned")
               for s in (".x3dv", ".x3dj", ".wrl")]
XITE_LOADED += [("welded-4.0", ".x3dv"), ("welded-4.0", ".x3dj"), ("simple", ".html"), ("simple-still", ".html")]


@pytest.fixture(scope="session")
def xite_reports(browsers, files) -> dict[Path, dict]:
    paths = [files[key] for key in XITE_LOADED if key in files]
    run = subprocess.run(["node", str(HERE / "xite.mjs"), "--out", str(SCREENS), *map(str, paths)],
                         capture_output=True, text=True, timeout=1200)
    assert run.returncode == 0, run.stderr
    reports = [json.loads(line) for line in run.stdout.splitlines()]
    return {Path(report["file"]): report for report in reports}


@pytest.mark.parametrize("name, suffix", XITE_LOADED)
def test_x_ite_loads_and_plays(xite_reports, files, name, suffix):
    if name.startswith(SHARED_FIGURE):
        require_shared("models", SHARED_FIGURE)
    report = xite_reports[files[name, suffix]]
    assert xite_problems(report, files[name, ".x3d"]) == []  # all joints, rotations change, figure framed
    humanoid = report["scene"]["humanoids"][0]
    joints = etree.parse(str(files[name, ".x3d"])).getroot().findall(".//HAnimJoint[@DEF]")
    assert len(humanoid["joints"]) == len(joints)
    if suffix == ".wrl":
        assert humanoid["type"] == "Humanoid" and humanoid["version"] == "1.1"
        assert humanoid["skeleton"] == ["HumanoidRoot"] and "HumanoidRoot" in humanoid["joints"]
    else:
        assert humanoid["type"] == "HAnimHumanoid" and humanoid["skeleton"] == ["humanoid_root"]
    animated = "still" not in name
    assert bool(report["scene"]["routes"]) == animated
    if animated:
        assert len(report["rotations"][0]) >= 2
