"""Fetch the official X3D XML Schemas into the user's cache, where conversion and `validate`
find them (validate.schema_file).

The schemas include further files (the Web3D extension files, and whatever a later edition
adds), so the set to download is found by reading each file's xs:include and xs:import.  The
cache is replaced only by a complete set that lxml has compiled: the files go to a temporary
folder beside the cache first, and a failure of any kind leaves the old cache as it was.
"""

from __future__ import annotations

import datetime
import json
import os
import shutil
import tempfile
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path, PurePosixPath
from typing import Callable

from lxml import etree

from . import __version__
from .errors import ConversionError
from .options import SCHEMA_URL
from .validate import cache_dir, schema_file

SCHEMAS = ("x3d-3.3.xsd", "x3d-4.0.xsd")
MANIFEST = "fetched.json"
TIMEOUT = 60  # seconds without data before a download fails
MAX_BYTES = 32 << 20  # the 4.0 schema is about 1.5 MB; far more is not a schema
CACHE_MODE = 0o777  # the cache folder's permissions, less the umask: a folder like any other, not mkdtemp's private one
URL_SCHEMES = ("http", "https", "file")  # what --from takes as a URL; anything else is a folder
_XS = "{http://www.w3.org/2001/XMLSchema}"
_REFERENCES = (f"{_XS}include", f"{_XS}import", f"{_XS}redefine", f"{_XS}override")


def fetch_schemas(base_url: str = SCHEMA_URL, destination: str | Path | None = None,
                  say: Callable[[str], None] = lambda message: None) -> list[str]:
    """Download SCHEMAS and every file they reference from base_url (an http(s):// or file:// URL,
    or a folder) into destination (default: the cache), check that lxml compiles each schema,
    then put the set in place.  The file names."""
    base = base_location(base_url)
    destination = Path(destination) if destination else cache_dir()
    try:
        destination.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{destination.name}-", dir=destination.parent))
    except OSError as e:
        raise ConversionError(f"cannot make the schema cache: {e.strerror}", str(destination)) from None
    try:
        names = _download_all(base, staging, say)
        for name in SCHEMAS:
            say(f"checking {name}")
            _check_compiles(staging / name)
        manifest = {"from": base, "files": names, "fetched": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
        (staging / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(CACHE_MODE & ~umask)
        _swap_in(staging, destination)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return names


def base_location(given: str) -> str:
    """The URL of a folder to fetch from, ending in /: a URL as given, a folder path as its file:// URL."""
    scheme = urllib.parse.urlsplit(given).scheme.lower()
    if scheme in URL_SCHEMES:
        return given if given.endswith("/") else given + "/"
    folder = Path(given).expanduser()
    if not folder.is_dir():
        raise ConversionError("no such folder, and no http://, https:// or file:// URL", given)
    return folder.resolve().as_uri() + "/"


def schema_status(destination: str | Path | None = None) -> dict:
    """Where the cache is, which schemas it holds, where they came from, and the XSD each X3D
    version validates against now ($POSER2HANIM_SCHEMA_DIR comes before the cache)."""
    folder = Path(destination) if destination else cache_dir()
    try:
        manifest = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        manifest = {}
    in_use = {}
    for name in SCHEMAS:
        version = name.removeprefix("x3d-").removesuffix(".xsd")
        found = schema_file(version)
        in_use[name] = str(found) if found else None
    return {
        "folder": str(folder),
        "present": {name: (folder / name).is_file() for name in SCHEMAS},
        "from": manifest.get("from"),
        "fetched": manifest.get("fetched"),
        "in_use": in_use,
    }


def _download_all(base: str, staging: Path, say: Callable[[str], None]) -> list[str]:
    """Every file reachable from SCHEMAS by includes and imports, saved under staging."""
    pending, seen = list(SCHEMAS), set(SCHEMAS)
    while pending:
        name = pending.pop(0)
        url = urllib.parse.urljoin(base, name)
        say(f"downloading {url}")
        data = _download(url)
        try:
            document = etree.fromstring(data, etree.XMLParser(no_network=True, resolve_entities=False))
        except etree.XMLSyntaxError as e:
            raise ConversionError(f"not an XML Schema: {e.msg}", url, e.lineno) from None
        target = staging / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        for element in document.iter(*_REFERENCES):
            location = element.get("schemaLocation")
            if location:
                referenced = _local_name(base, urllib.parse.urljoin(url, location), url)
                if referenced not in seen:
                    seen.add(referenced)
                    pending.append(referenced)
    return sorted(seen)


def _local_name(base: str, url: str, referrer: str) -> str:
    """The path of url under base, which is where it goes in the cache: the schemas refer to each
    other by relative names, and lxml resolves them the same way in the cache."""
    if not url.startswith(base):
        raise ConversionError(f"refers to {url}, outside {base}: cannot keep it in the cache", referrer)
    relative = PurePosixPath(urllib.parse.unquote(urllib.parse.urlsplit(url[len(base):]).path))
    if relative.is_absolute() or ".." in relative.parts or not relative.parts:
        raise ConversionError(f"refers to {url}, which is no file under {base}", referrer)
    return str(relative)


def _download(url: str) -> bytes:
    request = urllib.request.Request(url, headers={"User-Agent": f"poser2hanim/{__version__}"})
    try:
        with urllib.request.urlopen(request, timeout=TIMEOUT) as response:
            data = response.read(MAX_BYTES + 1)
    except urllib.error.HTTPError as e:
        raise ConversionError(f"cannot download {url}: HTTP {e.code} {e.reason}") from None
    except urllib.error.URLError as e:
        reason = e.reason.strerror if isinstance(e.reason, OSError) and e.reason.strerror else e.reason
        raise ConversionError(f"cannot download {url}: {reason}") from None
    except (OSError, ValueError) as e:  # a timeout, a connection reset, a malformed URL
        raise ConversionError(f"cannot download {url}: {e}") from None
    if len(data) > MAX_BYTES:
        raise ConversionError(f"cannot download {url}: larger than {MAX_BYTES >> 20} MiB, not a schema")
    return data


def _check_compiles(path: Path) -> None:
    try:
        etree.XMLSchema(etree.parse(str(path), etree.XMLParser(no_network=True)))
    except (etree.XMLSchemaParseError, etree.XMLSyntaxError, OSError) as e:
        raise ConversionError(f"the downloaded schema does not compile: {e}", path.name) from None


def _swap_in(staging: Path, destination: Path) -> None:
    """Put staging where destination is, in two renames; the old set is restored if the second fails."""
    old = None
    try:
        if destination.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{destination.name}-old-", dir=destination.parent))
            os.replace(destination, old / destination.name)
        try:
            os.replace(staging, destination)
        except OSError:
            if old is not None:
                os.replace(old / destination.name, destination)
            raise
    except OSError as e:
        raise ConversionError(f"cannot put the schemas in place: {e.strerror}", str(destination)) from None
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
