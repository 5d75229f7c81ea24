"""The tables the encoders read (schemas/x3d-fields.tsv, x3d-nodes.tsv): they type every field the
converter writes, and agree with the official X3D XSDs and the H-Anim 1.1 PROTOs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from lxml import etree

from conftest import require_shared
from converter import tables
from converter.scene import ELEMENTS

STATEMENTS = {"X3D", "head", "Scene", "component", "meta", "unit", "ROUTE"}
X3D_4_ONLY = {"HAnimMotion"}  # nodes the converter writes only into X3D 4.0 documents
# fields typed as X_ITE reads them, where the XSD says otherwise (schemas/x3d-fields.tsv says why)
TYPED_AS_BROWSERS_READ = {("HAnimMotion", "joints"): "SFString", ("HAnimMotion", "channels"): "SFString"}


def test_tables_type_every_field_the_converter_writes():
    nodes, fields = tables.x3d_nodes(), tables.x3d_field_types()
    assert set(ELEMENTS) - STATEMENTS <= set(nodes)
    assert {"Group", "Transform"} <= set(nodes)
    wanted = {("HAnimHumanoid", "skin"): "MFNode", ("HAnimHumanoid", "skinCoord"): "SFNode",
              ("HAnimHumanoid", "skinNormal"): "SFNode", ("HAnimHumanoid", "loa"): "SFInt32",
              ("HAnimHumanoid", "skeletalConfiguration"): "SFString", ("HAnimJoint", "skinCoordIndex"): "MFInt32",
              ("HAnimJoint", "skinCoordWeight"): "MFFloat", ("Group", "children"): "MFNode",
              ("Transform", "children"): "MFNode", ("Transform", "rotation"): "SFRotation",
              ("HAnimJoint", "center"): "SFVec3f", ("IndexedFaceSet", "coordIndex"): "MFInt32",
              ("OrientationInterpolator", "keyValue"): "MFRotation", ("component", "level"): "SFInt32"}
    assert {key: fields[key[0]][key[1]].type for key in wanted} == wanted
    assert nodes["IndexedFaceSet"].container == "geometry" and nodes["Coordinate"].container == "coord"
    assert nodes["Appearance"].container == "appearance" and nodes["HAnimJoint"].container == "children"


def test_routing_table_keeps_its_access_types():
    fields = tables.x3d_fields()
    assert fields["TimeSensor"]["fraction_changed"] == "outputOnly"
    assert fields["OrientationInterpolator"]["set_fraction"] == "inputOnly"
    assert fields["HAnimJoint"]["rotation"] == "inputOutput"
    assert fields["Transform"]["bboxSize"] == "initializeOnly"
    assert "ROUTE" not in fields and "component" not in fields  # statements are no ROUTE's ends
    assert all(fields.values())


XS = "{http://www.w3.org/2001/XMLSchema}"


def xsd_attributes(path: Path) -> dict[str, dict[str, tuple[str | None, str | None]]]:
    """Element name -> its attributes (its own and its base types') -> their declared type and default."""
    root = etree.parse(str(path)).getroot()
    types = {t.get("name"): t for t in root.iter(f"{XS}complexType") if t.get("name")}

    def attributes(declaration) -> dict[str, tuple[str | None, str | None]]:
        found = {}
        for extension in declaration.iter(f"{XS}extension"):
            if extension.get("base") in types:
                found.update(attributes(types[extension.get("base")]))
        for attribute in declaration.iter(f"{XS}attribute"):
            if attribute.get("name") and attribute.getparent().tag != f"{XS}appinfo":
                found[attribute.get("name")] = attribute.get("type"), attribute.get("default")
        return found

    return {e.get("name"): attributes(e) for e in root.iterchildren(f"{XS}element")}


@pytest.mark.parametrize("version", ["3.3", "4.0"])
def test_tables_agree_with_the_official_xsd(version):
    xsd = xsd_attributes(require_shared("schemas", "x3d", f"x3d-{version}.xsd"))
    fields = tables.x3d_field_types()
    wrong = []
    for node, definition in tables.x3d_nodes().items():
        if version == "3.3" and node in X3D_4_ONLY:
            assert node not in xsd
            continue
        declared = xsd[node]
        if declared["containerField"][1] != definition.container:
            wrong.append(f"{node} containerField {declared['containerField'][1]} != {definition.container}")
        for name, (kind, _) in declared.items():
            if name in ("DEF", "USE", "class", "containerField", "id", "style"):
                continue
            if name not in fields[node]:
                wrong.append(f"{node}.{name} ({kind}) is missing")
            elif (node, name) in TYPED_AS_BROWSERS_READ:
                assert fields[node][name].type == TYPED_AS_BROWSERS_READ[node, name] and kind == "MFString"
            elif kind and kind[:2] in ("SF", "MF") and fields[node][name].type != kind:
                wrong.append(f"{node}.{name} is {kind}, not {fields[node][name].type}")
    assert wrong == []


PROTO_FIELD = re.compile(r"^\s*(field|exposedField|eventIn|eventOut)\s+(\w+)\s+(\w+)", re.MULTILINE)


def test_hanim_protos_declare_the_tables_vrml97_fields():
    protos = tables.hanim_protos()
    assert list(protos) == ["Humanoid", "Joint", "Segment", "Site", "Displacer"]
    by_vrml = {d.vrml97: name for name, d in tables.x3d_nodes().items() if d.vrml97}
    for proto, text in protos.items():
        interface = text[:text.index("]\n{")]
        declared = {(m.group(3), m.group(2)) for m in PROTO_FIELD.finditer(interface)}
        listed = {(f.vrml97, f.type) for f in tables.x3d_field_types()[by_vrml[proto]].values() if f.vrml97}
        assert declared == listed, proto
    humanoid, joint = protos["Humanoid"], protos["Joint"]
    assert 'exposedField SFString   version          "1.1"' in humanoid
    for skinning in ("MFNode     humanoidBody", "MFNode     skin ", "SFNode     skinCoord ", "SFNode     skinNormal "):
        assert skinning in humanoid
    assert "MFInt32    skinCoordIndex" in joint and "MFFloat    skinCoordWeight" in joint
