"""A standalone web page that shows the scene in the X_ITE X3D browser: one .html file.

The page loads X_ITE (from its public CDN unless the xite_url setting names another copy) and holds
the scene inline, as the X3D XML encoding (ISO/IEC 19776-1) inside an <x3d-canvas> element, which
X_ITE reads. An HTML5 parser is not an XML parser: every element gets an explicit end tag (a
self-closed <Shape/> would swallow its siblings) except meta, which HTML knows as void; the XML
declaration, DOCTYPE and namespace attributes, which HTML has no use for, are left out. HTML moves
the head statements out of the X3D head element, and X_ITE reads them where they land.
"""

from __future__ import annotations

import html

from lxml import etree

from . import _typed as typed

XITE_URL = "https://cdn.jsdelivr.net/npm/x_ite@15.0.1/dist/x_ite.min.js"
# X3D elements that HTML knows as void elements: HTML reads them without an end tag, and an end tag is an error
VOID = frozenset({"meta"})
STYLE = """html, body { margin: 0; height: 100%; background: #000; }
x3d-canvas { display: block; width: 100vw; height: 100vh; }"""


def encode(tree: etree._ElementTree, xite_url: str | None = None, **settings) -> bytes:
    root = tree.getroot()
    parts = [
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n",
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n",
        # an empty icon: a page opened from disk asks for none that is not there
        "<link rel=\"icon\" href=\"data:,\">\n",
        f"<title>{html.escape(title(root))}</title>\n",
        f"<script src=\"{html.escape(xite_url or XITE_URL)}\"></script>\n",
        f"<style>\n{STYLE}\n</style>\n</head>\n<body>\n<x3d-canvas>\n",
        *element_html(root),
        "</x3d-canvas>\n</body>\n</html>\n",
    ]
    return "".join(parts).encode("utf-8")


def title(root: etree._Element) -> str:
    meta = root.find("head/meta[@name='title']")
    if meta is not None and meta.get("content"):
        return meta.get("content")
    info = root.find("Scene/WorldInfo[@title]")
    return info.get("title") if info is not None else "X3D scene"


def element_html(element: etree._Element, depth: int = 0) -> list[str]:
    """The element and its descendants as HTML text: attributes escaped, every element closed."""
    pad = " " * depth
    attributes = "".join(f' {key}="{html.escape(value)}"' for key, value in element.attrib.items()
                         if not key.startswith("{"))
    children = typed.elements(element)
    if not children:
        end = "" if element.tag in VOID else f"</{element.tag}>"
        return [f"{pad}<{element.tag}{attributes}>{end}\n"]
    out = [f"{pad}<{element.tag}{attributes}>\n"]
    for child in children:
        out += element_html(child, depth + 1)
    return out + [f"{pad}</{element.tag}>\n"]
