"""Stage 8: the validator finds what is wrong with a document, and never expands entities."""

from __future__ import annotations

import copy

import pytest
from lxml import etree

from conftest import require_shared
from converter.errors import ConversionError
from converter.pipeline import convert
from converter.validate import check_hanim, check_schema, document_elements, load_schema, parse_document, validate_file
from converter.scene import ELEMENTS


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    target = tmp_path_factory.mktemp("v") / "good.x3d"
    convert(require_shared("models", "KoreanCharacter12Sun", "KoreanCharacter12Sun.obj"), target)
    return parse_document(target)


def broken(tree, change):
    tree = copy.deepcopy(tree)
    change(tree.getroot())
    return [p.message for p in check_hanim(tree)]


def joint(root, name):
    return root.find(f".//HAnimJoint[@name='{name}']")


def test_the_good_document_passes(good):
    assert check_hanim(good) == []


def test_illegal_joint_name(good):
    problems = broken(good, lambda r: joint(r, "l_knee").set("name", "l_kneee"))
    assert any("l_kneee is not an H-Anim 1.0 name" in p for p in problems)


def test_child_under_a_joint_that_is_not_its_ancestor(good):
    def move(root):
        ankle = joint(root, "l_ankle")
        joint(root, "r_knee").append(ankle)
    problems = broken(good, move)
    assert any("l_ankle is a child of r_knee" in p for p in problems)


def test_wrong_segment(good):
    problems = broken(good, lambda r: joint(r, "l_knee").find("HAnimSegment").set("name", "l_thigh"))
    assert any("moves segment l_thigh, not l_calf" in p for p in problems)


def test_duplicate_def_and_name(good):
    def duplicate(root):
        knee = joint(root, "l_knee")
        knee.set("DEF", "hanim_r_knee")
        knee.set("name", "r_knee")
    problems = broken(good, duplicate)
    assert any("DEF hanim_r_knee is used twice" in p for p in problems)
    assert any("two HAnimJoint nodes are named r_knee" in p for p in problems)


def test_incomplete_use_lists(good):
    def drop(root):
        humanoid = root.find(".//HAnimHumanoid")
        humanoid.remove(humanoid.find("HAnimJoint[@USE='hanim_l_knee']"))
        humanoid.remove(humanoid.find("HAnimSite[@USE='hanim_skull_tip']"))
    problems = broken(good, drop)
    assert "hanim_l_knee is missing from the humanoid's joints list" in problems
    assert "hanim_skull_tip is missing from the humanoid's sites list" in problems


def test_centre_outside_the_figure_or_not_finite(good):
    assert any("lies outside" in p for p in broken(good, lambda r: joint(r, "l_knee").set("center", "0 50 0")))
    assert any("no finite centre" in p for p in broken(good, lambda r: joint(r, "l_knee").set("center", "0 nan 0")))


def test_routes_to_missing_nodes_and_fields(good):
    def add_routes(root):
        scene = root.find("Scene")
        etree.SubElement(scene, "TimeSensor", DEF="Clock")
        etree.SubElement(scene, "ROUTE", fromNode="Clock", fromField="fraction_changed", toNode="hanim_nowhere", toField="set_rotation")
        etree.SubElement(scene, "ROUTE", fromNode="Clock", fromField="fraction_changed", toNode="hanim_l_knee", toField="set_rotaton")
        etree.SubElement(scene, "ROUTE", fromNode="Clock", fromField="fraction_changed", toNode="hanim_l_knee", toField="set_rotation")
    problems = broken(good, add_routes)
    assert any("toNode hanim_nowhere names no node" in p for p in problems)
    assert any("cannot receive set_rotaton" in p for p in problems)
    assert len([p for p in problems if "ROUTE" in p]) == 2


def test_validate_file_uses_the_schema(tmp_path, good, schema_dir):
    path = tmp_path / "good.x3d"
    good.write(str(path))
    report = validate_file(path, schema_dir)
    assert report.ok and report.schema.endswith("x3d-3.3.xsd") and report.joints == 18
    root = copy.deepcopy(good.getroot())
    joint(root, "l_knee").set("center", "0 0")
    etree.ElementTree(root).write(str(path))
    report = validate_file(path, schema_dir)
    assert any("SFVec3f" in p.message or "center" in p.message for p in report.problems)


def xxe_probe(tmp_path, body: str):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    probe = tmp_path / "xxe.x3d"
    probe.write_text(
        f'<?xml version="1.0"?>\n<!DOCTYPE X3D [<!ENTITY xxe SYSTEM "file://{secret}">'
        '<!ENTITY net SYSTEM "http://127.0.0.1:9/x"><!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;">]>\n'
        f'<X3D version="3.3" profile="Immersive"><Scene>{body}</Scene></X3D>\n'
    )
    return probe


def test_entities_in_content_are_kept_unexpanded(tmp_path):
    tree = parse_document(xxe_probe(tmp_path, "<Script>&xxe;&net;&b;</Script>"))
    script = tree.getroot().find(".//Script")
    assert [child.text for child in script] == ["&xxe;", "&net;", "&b;"]
    text = etree.tostring(tree.getroot()).decode()
    assert "TOPSECRET" not in text and "aaaa" not in text


def test_external_entities_in_attributes_are_refused(tmp_path):
    with pytest.raises(ConversionError) as caught:
        parse_document(xxe_probe(tmp_path, '<WorldInfo title="&xxe;"/>'))
    assert caught.value.line == 3 and "external entity" in caught.value.message


def test_not_well_formed(tmp_path):
    path = tmp_path / "bad.x3d"
    path.write_text("<X3D><Scene></X3D>")
    with pytest.raises(ConversionError) as caught:
        parse_document(path)
    assert caught.value.line == 1 and "well-formed" in caught.value.message


def test_validation_never_touches_the_network(tmp_path):
    """An external DTD and external entities that point at a live local server: no request comes."""
    import http.server
    import threading

    from cli_run import invoke

    requests = []

    class Recorder(http.server.BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802 - the standard library's name
            requests.append(self.path)
            self.send_response(200)
            self.end_headers()
            self.wfile.write(b"<!ENTITY leaked 'LEAKED'>")

        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Recorder)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_address[1]}"
    probe = tmp_path / "probe.x3d"
    probe.write_text(
        f'<?xml version="1.0"?>\n<!DOCTYPE X3D SYSTEM "{url}/x3d.dtd" [<!ENTITY remote SYSTEM "{url}/e.xml">]>\n'
        '<X3D version="3.3" profile="Immersive"><Scene><Script>&remote;</Script></Scene></X3D>\n')
    try:
        done = invoke("validate", probe)
        report = validate_file(probe)
    finally:
        server.shutdown()
    assert requests == []
    assert "LEAKED" not in done.stdout + done.stderr
    assert done.returncode == 1 and not report.ok  # no humanoid in it, and the check says so


# The focused schema: only the document's elements compiled in full

def schema_breakages():
    """Documents the XSD must reject, each broken in a different way."""
    def attribute(root):
        joint(root, "l_knee").set("center", "0 0 x")

    def unknown_element(root):
        root.find("Scene").append(etree.Element("Transformer"))

    def foreign_node_in_the_wrong_place(root):
        joint(root, "l_knee").append(etree.Element("Transform", translation="0 1 0"))

    def missing_scene(root):
        root.remove(root.find("Scene"))

    def bad_enumeration(root):
        root.find(".//TimeSensor").set("loop", "maybe")

    def unknown_attribute(root):
        root.find(".//Shape").set("colour", "red")

    return [attribute, unknown_element, foreign_node_in_the_wrong_place, missing_scene, bad_enumeration,
            unknown_attribute]


@pytest.mark.parametrize("change", schema_breakages(), ids=lambda f: f.__name__)
def test_the_focused_schema_gives_the_full_schemas_verdict(good, xsd33, schema_dir, change):
    tree = copy.deepcopy(good)
    change(tree.getroot())
    focused = load_schema(schema_dir / "x3d-3.3.xsd", document_elements(tree.getroot()))
    assert not xsd33.validate(tree)
    full_messages = [(e.message, e.line or None) for e in xsd33.error_log]
    assert [(p.message, p.line) for p in check_schema(tree, focused)] == full_messages


def test_the_writers_element_list_covers_its_output(good, schema_dir):
    assert document_elements(good.getroot()) <= ELEMENTS
    focused = load_schema(schema_dir / "x3d-3.3.xsd", ELEMENTS)
    assert focused.covers(good.getroot()) and check_schema(good, focused) == []


def test_an_uncovered_document_is_checked_against_its_own_elements(good, xsd33, schema_dir):
    """A Transform is valid in the Scene, but the writer's element list has none."""
    tree = copy.deepcopy(good)
    tree.getroot().find("Scene").append(etree.Element("Transform", translation="0 1 0"))
    focused = load_schema(schema_dir / "x3d-3.3.xsd", ELEMENTS)
    assert not focused.covers(tree.getroot())
    assert xsd33.validate(tree) and check_schema(tree, focused) == []
