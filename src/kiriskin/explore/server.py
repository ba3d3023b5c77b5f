"""The explorer's web server: the standard library's ``ThreadingHTTPServer``.

Why not a web framework: the app is one page and a handful of GET endpoints that
call :mod:`kiriskin.explore.api` and :mod:`kiriskin.explore.motion`; ``http.server`` does
that in one small module with no new dependency, threads per request, and nothing to
configure. Routes:

================  ==========================================================
``/``             the single page (``static/index.html``)
``/static/...``   the page's script, style and the vendored three.js
``/api/show``     :func:`~kiriskin.explore.api.show` (``kiriskin show --json``)
``/api/state``    :func:`~kiriskin.explore.api.state` (verdicts, values, 3D geometry at θ)
``/api/curves``   :func:`~kiriskin.explore.api.curves`
``/api/cut``      :func:`~kiriskin.explore.api.cut` (2D cut pattern)
``/api/download`` :func:`~kiriskin.explore.api.download` (TOML/JSON, SVG/DXF/PDF, GLB/STL/OBJ)
``/api/friction`` :func:`~kiriskin.explore.motion.friction` (up/down drag on foam or in sand)
``/api/crawl``    :func:`~kiriskin.explore.motion.crawl` (``kiriskin crawl --json``)
``/api/catalogue`` the catalogue designs
``/api/maps``, ``/api/map``, ``/api/map/pick``  saved maps under ``maps_dir``
================  ==========================================================

Bad input answers HTTP 400 with ``{"error": "<the CLI's one-line message>"}``; an
unknown path 404; only a bug of kiriskin gives 500. The server binds ``127.0.0.1``
by default.
"""

from __future__ import annotations

import json
import logging
import mimetypes
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from kiriskin.errors import KiriskinError
from kiriskin.explore import api, motion

log = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
_STATIC = resources.files("kiriskin.explore") / "static"
_TYPES = {".js": "text/javascript; charset=utf-8", ".html": "text/html; charset=utf-8",
          ".css": "text/css; charset=utf-8", ".json": "application/json", ".txt": "text/plain; charset=utf-8"}


def _static_file(rel: str) -> tuple[bytes, str] | None:
    parts = [p for p in rel.split("/") if p]
    if not parts or any(p in ("..", ".") or p.startswith(".") for p in parts):
        return None
    f = _STATIC.joinpath(*parts)
    if not f.is_file():
        return None
    suffix = Path(parts[-1]).suffix
    return f.read_bytes(), _TYPES.get(suffix) or mimetypes.guess_type(parts[-1])[0] or "application/octet-stream"


class Handler(BaseHTTPRequestHandler):
    """Routes GET requests to the API; ``server.maps_dir`` is the folder of saved maps."""

    server_version = "kiriskin-explore"
    protocol_version = "HTTP/1.1"

    def log_message(self, fmt, *args):  # noqa: D102 - quiet: to logging, not stderr
        log.info("%s %s", self.address_string(), fmt % args)

    def _send(self, status: int, body: bytes, ctype: str, extra: dict | None = None, *,
              cache: str = "no-store") -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", cache)
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, obj) -> None:
        self._send(status, json.dumps(obj, allow_nan=False).encode("utf-8"), "application/json")

    def do_HEAD(self):  # noqa: N802
        self.do_GET()

    def do_GET(self):  # noqa: N802
        url = urlsplit(self.path)
        query = parse_qs(url.query, keep_blank_values=True)
        path = url.path
        try:
            if path in ("/", "/index.html"):
                self._static("index.html")
            elif path.startswith("/static/"):
                self._static(path[len("/static/"):])
            elif path.startswith("/api/"):
                self._api(path[len("/api/"):], query)
            else:
                self._json(HTTPStatus.NOT_FOUND, {"error": f"no such page: {path}"})
        except KiriskinError as exc:
            self._json(HTTPStatus.BAD_REQUEST, {"error": str(exc).splitlines()[0], "type": type(exc).__name__})
        except (FileNotFoundError, PermissionError) as exc:
            self._json(HTTPStatus.NOT_FOUND, {"error": f"{exc.strerror}: {exc.filename}"})
        except (BrokenPipeError, ConnectionResetError):
            pass
        except Exception as exc:  # a bug of kiriskin, not bad input: say so, keep serving
            log.exception("internal error on %s", self.path)
            self._json(HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"internal error: {type(exc).__name__}: {exc}"})

    def _static(self, rel: str) -> None:
        found = _static_file(rel)
        if found is None:
            self._json(HTTPStatus.NOT_FOUND, {"error": f"no such file: {rel}"})
        else:
            # the vendored library never changes within a version; the page and its script may
            cache = "max-age=86400" if rel.startswith("vendor/") else "no-cache"
            self._send(HTTPStatus.OK, found[0], found[1], cache=cache)

    def _api(self, name: str, query) -> None:
        maps_dir = self.server.maps_dir  # type: ignore[attr-defined]
        routes = {
            "show": lambda: api.show(query),
            "state": lambda: api.state(query),
            "curves": lambda: api.curves(query),
            "cut": lambda: api.cut(query),
            "friction": lambda: motion.friction(query),
            "crawl": lambda: motion.crawl(query),
            "catalogue": lambda: api.catalogue_list(),
            "maps": lambda: api.maps_list(maps_dir),
            "map": lambda: api.map_view(maps_dir, query),
            "map/pick": lambda: api.map_pick(maps_dir, query),
        }
        if name == "download":
            dl = api.download(query)
            self._send(HTTPStatus.OK, dl.data, dl.content_type,
                       {"Content-Disposition": dl.content_disposition})
        elif name in routes:
            self._json(HTTPStatus.OK, routes[name]())
        else:
            self._json(HTTPStatus.NOT_FOUND, {"error": f"no such endpoint: /api/{name}; "
                                                       f"endpoints: {sorted(routes) + ['download']}"})


class ExploreServer(ThreadingHTTPServer):
    """The HTTP server with the folder of saved maps it serves."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, maps_dir: str | Path = "."):
        self.maps_dir = Path(maps_dir)
        super().__init__((host, port), Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"


def start(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, maps_dir: str | Path = ".") -> ExploreServer:
    """Bind and serve in a background thread; ``server.shutdown()`` stops it.

    >>> srv = start(port=0)
    >>> srv.server_address[0]
    '127.0.0.1'
    >>> srv.shutdown(); srv.server_close()
    """
    srv = ExploreServer(host, port, maps_dir=maps_dir)
    threading.Thread(target=srv.serve_forever, name="kiriskin-explore", daemon=True).start()
    return srv
