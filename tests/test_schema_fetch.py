"""poser2hanim schema fetch / path, against a local HTTP server: never the internet."""

from __future__ import annotations

import functools
import http.server
import socket
import threading
from pathlib import Path

import pytest

from cli_run import error_lines, invoke
from conftest import SAMPLES, require_shared

NAMES = ["x3d-3.3-Web3dExtensionsPrivate.xsd", "x3d-3.3-Web3dExtensionsPublic.xsd", "x3d-3.3.xsd",
         "x3d-4.0-Web3dExtensionsPrivate.xsd", "x3d-4.0-Web3dExtensionsPublic.xsd", "x3d-4.0.xsd"]


class _Quiet(http.server.SimpleHTTPRequestHandler):
    broken: dict[str, bytes | None] = {}  # path -> what to serve instead (None: 404)

    def log_message(self, *args):
        pass

    def do_GET(self):
        name = self.path.rsplit("/", 1)[-1]
        if name in self.broken:
            body = self.broken[name]
            if body is None:
                self.send_error(404)
                return
            self.send_response(200)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        super().do_GET()


@pytest.fixture
def server():
    """http://127.0.0.1:PORT/ serving the official schemas from ../shared; set .broken to spoil files."""
    folder = require_shared("schemas", "x3d")
    handler = type("Handler", (_Quiet,), {"broken": {}})
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(handler, directory=str(folder)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    httpd.url = f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.broken = handler.broken
    yield httpd
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture
def cache(tmp_path):
    """XDG_CACHE_HOME in a temporary folder: returns (the environment it adds, the schema cache folder)."""
    home = tmp_path / "xdg"
    return {"XDG_CACHE_HOME": str(home)}, home / "poser2hanim" / "schemas"


def left_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*")) if folder.exists() else []


@pytest.mark.slow  # fetches and compiles both schemas
def test_fetch_then_conversion_and_validate_use_the_cache(tmp_path, server, cache):
    env, folder = cache
    done = invoke("schema", "path", env=env)
    assert done.returncode == 0 and done.stdout.splitlines()[:3] == [
        str(folder), "x3d-3.3.xsd: missing; validation uses no X3D schema",
        "x3d-4.0.xsd: missing; validation uses no X3D schema"]
    done = invoke("schema", "fetch", "--from", server.url, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr == f"poser2hanim: 6 files in {folder}\n"
    assert sorted(p.name for p in folder.iterdir()) == sorted(NAMES + ["fetched.json"])
    for name in NAMES:
        assert (folder / name).read_bytes() == (require_shared("schemas", "x3d") / name).read_bytes()
    assert left_in(folder.parent) == sorted(NAMES + ["fetched.json", "schemas"]), "no temporary folder left"
    done = invoke("schema", "path", env=env)
    assert done.stdout.splitlines()[1] == f"x3d-3.3.xsd: present; validation uses {folder / 'x3d-3.3.xsd'}"
    assert f"from {server.url}" in done.stdout
    out = tmp_path / "simple.x3d"
    done = invoke(SAMPLES / "simple.obj", out, "-v", env=env)
    assert done.returncode == 0 and "checked: H-Anim rules, x3d-3.3.xsd" in done.stderr
    done = invoke("validate", out, env=env)
    assert done.returncode == 0 and "X3D schema x3d-3.3.xsd" in done.stdout
    done = invoke(SAMPLES / "simple.obj", tmp_path / "four.x3d", "--x3d-version", "4.0", "-v", env=env)
    assert done.returncode == 0 and "checked: H-Anim rules, x3d-4.0.xsd" in done.stderr


def test_a_404_is_one_line_and_leaves_no_cache(server, cache):
    env, folder = cache
    done = invoke("schema", "fetch", "--from", server.url + "nothing/here/", env=env)
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"poser2hanim: error: cannot download {server.url}nothing/here/x3d-3.3.xsd: HTTP 404 File not found"]
    assert left_in(folder.parent) == []


def test_a_missing_include_leaves_no_partial_cache(server, cache):
    env, folder = cache
    server.broken["x3d-4.0-Web3dExtensionsPrivate.xsd"] = None
    done = invoke("schema", "fetch", "--from", server.url, "-v", env=env)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert error_lines(done.stderr) == [
        f"poser2hanim: error: cannot download {server.url}x3d-4.0-Web3dExtensionsPrivate.xsd: HTTP 404 Not Found"]
    assert "downloading" in done.stderr, "-v names the files"
    assert left_in(folder.parent) == []


def test_a_schema_that_does_not_compile_is_not_installed(server, cache):
    env, folder = cache
    server.broken["x3d-3.3-Web3dExtensionsPublic.xsd"] = (
        b'<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema"><xs:element name="X3D" type="Nope"/></xs:schema>')
    done = invoke("schema", "fetch", "--from", server.url, env=env)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1
    assert "x3d-3.3.xsd: the downloaded schema does not compile" in done.stderr
    assert left_in(folder.parent) == []


def test_a_server_that_is_down(cache):
    env, folder = cache
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    done = invoke("schema", "fetch", "--from", f"http://127.0.0.1:{port}/", env=env)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1
    assert done.stderr.startswith(f"poser2hanim: error: cannot download http://127.0.0.1:{port}/x3d-3.3.xsd: ")
    assert "refused" in done.stderr
    assert left_in(folder.parent) == []


@pytest.mark.slow  # fetches and compiles both schemas
def test_a_failed_fetch_keeps_the_old_cache(server, cache, tmp_path):
    from converter.errors import ConversionError
    from converter.fetch_schemas import fetch_schemas

    _, folder = cache
    assert fetch_schemas(server.url, folder) == sorted(NAMES)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    server.broken["x3d-4.0.xsd"] = None
    with pytest.raises(ConversionError, match="HTTP 404"):
        fetch_schemas(server.url, folder)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert sorted(p.name for p in folder.parent.iterdir()) == ["schemas"]


def test_references_outside_the_base_are_refused():
    from converter.errors import ConversionError
    from converter.fetch_schemas import _local_name

    base = "https://example.org/specs/"
    assert _local_name(base, base + "sub/x.xsd", base + "a.xsd") == "sub/x.xsd"
    for url in ("https://elsewhere.org/x.xsd", base + "../x.xsd", "https://example.org/specs2/x.xsd"):
        with pytest.raises(ConversionError):
            _local_name(base, url, base + "a.xsd")
