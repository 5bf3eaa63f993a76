"""The viewer's HTTP server (standard library ``http.server``, one thread per request).

Routes (all ``GET`` except ``/api/arap``; answers are JSON unless said otherwise)::

    /                    the page (static/index.html)
    /static/NAME         the page's script and style sheet (only the files shipped)
    /sketch/I            the sketch file I as named on the command line (raw bytes)
    /api/info            the sketches: names, boxes, default steps, strokes
    /api/strokes         ?sketch=I&step=S          strokes and automatic alpha at a step
    /api/shape           ?sketch=I&alpha=A[&step=S][&seq=N&client=C][&warm_t=T]
    /api/heat            ?sketch=I&alpha=A&x=X&y=Y&t=T[&laplacian=shape|point-cloud]
    /api/arap   (POST)   {"sketch", "alpha", "step", "handles": [[x, y, x', y'], ...],
                          "seq", "client", "final"}
    /api/fmap            ?alpha_a=&alpha_b=[&step_a=&step_b=][&search=1]   (two sketches)
    /api/download        ?sketch=I&alpha=A[&step=S]&format=svg|json|geojson|obj|ply

Bad requests answer 4xx with ``{"error": message}`` (400 bad value, 404 unknown path or
sketch, 405 wrong method, 409 superseded by a newer request of the same kind, 413 body
too large); a failure inside the library answers 500 with its message. No request can
stop the server.

``seq`` numbers the requests of one kind per sketch and page (``client``, a random id of
the page): a request older than the newest seen from its page is answered 409 without
computing, and one that was overtaken while it computed is answered 409 too (its result
stays cached). The page keeps one shape request in flight and sends only the newest
alpha when it returns; each request has its own thread and the core releases the GIL,
so an older computation still running never delays a newer one.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

import numpy as np

from .. import __version__
from ..errors import AlphaContoursError, SketchError
from .session import RequestError, SketchSession, fmap_doc

#: The files the page needs, shipped in ``alphacontours/viewer/static``.
STATIC_FILES = {
    "index.html": "text/html; charset=utf-8",
    "viewer.js": "text/javascript; charset=utf-8",
    "viewer.css": "text/css; charset=utf-8",
}
MAX_BODY = 1 << 20
#: Seconds the page must stay on an alpha before its mesh is built ahead of a click.
WARM_DELAY = 0.3


def load_static() -> dict[str, bytes]:
    """The shipped page files, read once (nothing else is ever served from disk)."""
    root = resources.files("alphacontours.viewer") / "static"
    return {name: (root / name).read_bytes() for name in STATIC_FILES}


def _number(q: dict[str, list[str]], name: str, default: float | None = None) -> float:
    vals = q.get(name)
    if not vals:
        if default is not None:
            return default
        raise RequestError(f"{name}: missing")
    text = vals[-1]
    try:
        v = float(text)
    except ValueError:
        raise RequestError(f"{name}: expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise RequestError(f"{name}: expected a finite number, got {text!r}")
    return v


def _positive(q: dict[str, list[str]], name: str) -> float:
    v = _number(q, name)
    if v <= 0:
        raise RequestError(f"{name}: expected a positive number, got {q[name][-1]!r}")
    return v


def _positive_value(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise RequestError(f"{name}: expected a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise RequestError(f"{name}: expected a positive number, got {value!r}")
    return v


class ViewerServer(ThreadingHTTPServer):
    """A threading HTTP server holding the sessions and the page files."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, sessions: list[SketchSession], port: int = 0, host: str = "127.0.0.1"):
        self.sessions = sessions
        self.static = load_static()
        super().__init__((host, port), ViewerHandler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A request that broke the connection (the page reloaded, a test disconnected):
        nothing to report, and never a traceback."""


class ViewerHandler(BaseHTTPRequestHandler):
    server: ViewerServer
    protocol_version = "HTTP/1.1"
    server_version = f"alphacontours-viewer/{__version__}"

    def log_message(self, format: str, *args: Any) -> None:
        pass

    # -- answers --------------------------------------------------------------------

    def _send(
        self,
        status: int,
        body: bytes,
        ctype: str,
        extra: dict[str, str] | None = None,
    ) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, doc: Any) -> None:
        body = json.dumps(doc, allow_nan=False, separators=(",", ":")).encode()
        self._send(status, body, "application/json")

    def _error(self, status: int, message: str) -> None:
        self._json(status, {"error": " ".join(str(message).split()), "status": status})

    # -- dispatch ---------------------------------------------------------------------

    def do_GET(self) -> None:
        self._dispatch("GET")

    def do_HEAD(self) -> None:
        self._dispatch("GET")

    def do_POST(self) -> None:
        self._dispatch("POST")

    def _not_allowed(self) -> None:
        self._error(405, f"method {self.command} not allowed")

    do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _not_allowed

    def _dispatch(self, method: str) -> None:
        try:
            parts = urlsplit(self.path)
            query = parse_qs(parts.query, keep_blank_values=True)
            self._route(method, parts.path, query)
        except RequestError as e:
            self._error(e.status, str(e))
        except SketchError as e:
            self._error(400, str(e))
        except AlphaContoursError as e:
            self._error(500, f"{e} (stage {getattr(e, 'stage', '?')})")
        except (BrokenPipeError, ConnectionResetError):
            pass
        except Exception as e:  # the server never dies from a request
            try:
                self._error(500, f"internal error: {type(e).__name__}: {e}")
            except OSError:
                pass

    def _session(self, q: dict[str, list[str]], name: str = "sketch") -> SketchSession:
        text = (q.get(name) or ["0"])[-1]
        try:
            i = int(text)
        except ValueError:
            raise RequestError(f"{name}: unknown sketch {text!r}", status=404) from None
        if not 0 <= i < len(self.server.sessions):
            n = len(self.server.sessions)
            raise RequestError(
                f"{name}: unknown sketch {text!r} (this viewer has {n} "
                f"sketch{'es' if n > 1 else ''})",
                status=404,
            )
        return self.server.sessions[i]

    def _step(self, s: SketchSession, q: dict[str, list[str]], name: str = "step") -> float:
        if not q.get(name) or q[name][-1] in ("", "default"):
            return s.default_step
        return s.check_step(_positive(q, name))

    def _seq(self, q: dict[str, list[str]]) -> int | None:
        vals = q.get("seq")
        if not vals:
            return None
        try:
            return int(vals[-1])
        except ValueError:
            raise RequestError(f"seq: expected an integer, got {vals[-1]!r}") from None

    def _route(self, method: str, path: str, q: dict[str, list[str]]) -> None:
        static = self.server.static
        if path in ("/", "/index.html"):
            self._only(method, "GET")
            self._send(200, static["index.html"], STATIC_FILES["index.html"])
            return
        if path.startswith("/static/"):
            self._only(method, "GET")
            name = path[len("/static/") :]
            if name not in static:  # a fixed list: no path is ever joined to a folder
                raise RequestError(f"no such file: {path}", status=404)
            self._send(200, static[name], STATIC_FILES[name])
            return
        if path.startswith("/sketch/"):
            self._only(method, "GET")
            s = self._session({"sketch": [path[len("/sketch/") :]]})
            self._send(
                200,
                s.raw,
                "application/octet-stream",
                {"Content-Disposition": f'attachment; filename="{s.name}"'},
            )
            return
        handler = {
            "/api/info": ("GET", self._api_info),
            "/api/strokes": ("GET", self._api_strokes),
            "/api/shape": ("GET", self._api_shape),
            "/api/heat": ("GET", self._api_heat),
            "/api/arap": ("POST", self._api_arap),
            "/api/fmap": ("GET", self._api_fmap),
            "/api/download": ("GET", self._api_download),
        }.get(path)
        if handler is None:
            raise RequestError(f"no such file: {path}", status=404)
        self._only(method, handler[0])
        handler[1](q)

    def _only(self, method: str, allowed: str) -> None:
        if method != allowed:
            raise RequestError(f"method {self.command} not allowed here", status=405)

    # -- the API ----------------------------------------------------------------------

    def _api_info(self, q: dict[str, list[str]]) -> None:
        self._json(
            200,
            {"version": __version__, "sketches": [s.info_doc() for s in self.server.sessions]},
        )

    def _api_strokes(self, q: dict[str, list[str]]) -> None:
        s = self._session(q)
        self._json(200, s.strokes_doc(self._step(s, q)))

    def _api_shape(self, q: dict[str, list[str]]) -> None:
        s = self._session(q)
        step = self._step(s, q)
        alpha = _positive(q, "alpha")
        seq = self._seq(q)
        client = (q.get("client") or [""])[-1][:64]
        if not s.note_seq("shape", seq, client):
            raise RequestError("superseded by a newer alpha", status=409)
        doc = s.shape_doc(step, alpha)
        if not s.is_current("shape", seq, client):
            raise RequestError("superseded by a newer alpha", status=409)
        doc["seq"] = seq
        if q.get("warm_t"):  # the page settled on this alpha: mesh it for the next click
            warm_t = _positive(q, "warm_t")

            def warm() -> None:
                time.sleep(WARM_DELAY)  # not while the slider is still moving
                if s.is_current("shape", seq, client):
                    s.warm(step, alpha, warm_t)

            threading.Thread(target=warm, daemon=True).start()
        self._json(200, doc)

    def _api_heat(self, q: dict[str, list[str]]) -> None:
        s = self._session(q)
        step = self._step(s, q)
        alpha = _positive(q, "alpha")
        x, y = _number(q, "x"), _number(q, "y")
        t = _positive(q, "t")
        laplacian = (q.get("laplacian") or ["shape"])[-1]
        have = (q.get("mesh_id") or [None])[-1]
        self._json(200, s.heat_doc(step, alpha, x, y, t, laplacian, have))

    def _api_arap(self, q: dict[str, list[str]]) -> None:
        length = int(self.headers.get("Content-Length") or 0)
        if length > MAX_BODY:
            raise RequestError(f"request body too large ({length} bytes)", status=413)
        try:
            body = json.loads(self.rfile.read(length) or b"{}")
        except (ValueError, UnicodeDecodeError):
            raise RequestError("expected a JSON body") from None
        if not isinstance(body, dict):
            raise RequestError("expected a JSON object")
        s = self._session({"sketch": [str(body.get("sketch", 0))]})
        step = (
            s.default_step
            if body.get("step") is None
            else s.check_step(_positive_value(body.get("step"), "step"))
        )
        alpha = _positive_value(body.get("alpha"), "alpha")
        try:
            handles = np.asarray(body.get("handles", []), dtype=np.float64)
        except (TypeError, ValueError):
            raise RequestError("handles: expected a list of [x, y, x', y'] numbers") from None
        if handles.size == 0:
            raise RequestError("handles: at least one handle is needed")
        if handles.ndim != 2 or handles.shape[1] != 4:
            raise RequestError(
                f"handles: expected a list of [x, y, x', y'], got shape {list(handles.shape)}"
            )
        seq = body.get("seq")
        seq = int(seq) if isinstance(seq, (int, float)) and math.isfinite(seq) else None
        client = str(body.get("client", ""))[:64]
        if not s.note_seq("arap", seq, client):
            raise RequestError("superseded by a newer drag step", status=409)
        doc = s.arap_doc(step, alpha, handles, seq, final=bool(body.get("final")), client=client)
        doc["seq"] = seq
        self._json(200, doc)

    def _api_fmap(self, q: dict[str, list[str]]) -> None:
        if len(self.server.sessions) < 2:
            raise RequestError("the correspondence needs two sketches on the command line")
        a, b = self.server.sessions[:2]
        step_a, step_b = self._step(a, q, "step_a"), self._step(b, q, "step_b")
        alpha_a, alpha_b = _positive(q, "alpha_a"), _positive(q, "alpha_b")
        search = (q.get("search") or ["0"])[-1] in ("1", "true")
        self._json(200, fmap_doc(a, b, step_a, alpha_a, step_b, alpha_b, search))

    def _api_download(self, q: dict[str, list[str]]) -> None:
        s = self._session(q)
        step = self._step(s, q)
        alpha = _positive(q, "alpha")
        fmt = (q.get("format") or ["svg"])[-1]
        body, ctype, name = s.download(step, alpha, fmt)
        self._send(200, body, ctype, {"Content-Disposition": f'attachment; filename="{name}"'})


def serve(
    paths: list[str],
    port: int | None = None,
    open_browser: bool = True,
    *,
    ready: threading.Event | None = None,
    preprocess: str = "paper",
) -> int:
    """Serve the viewer on 127.0.0.1 until SIGINT (Ctrl-C) or SIGTERM, which print one
    line; returns the exit status (0).

    Parameters
    ----------
    paths : list of str
        One or two sketch files.
    port : int, optional
        TCP port; default 8770, or any free port when that one is taken. ``0``: any free
        port.
    open_browser : bool
        Open the page in the default browser.
    preprocess : {"paper", "original", "none"}
        The stroke preprocessing of every shape (:class:`SketchSession`).
    """
    sessions = [SketchSession(p, i, preprocess=preprocess) for i, p in enumerate(paths)]
    try:
        server = ViewerServer(sessions, 8770 if port is None else port)
    except OSError as e:
        if port is not None:
            raise SketchError(
                f"port {port}: cannot listen on 127.0.0.1: {e.strerror or e}"
            ) from None
        server = ViewerServer(sessions, 0)
    print(f"alphacontours view: {server.url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    if open_browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(server.url,), daemon=True).start()
    if ready is not None:
        ready.set()

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    main = threading.current_thread() is threading.main_thread()
    old_term = signal.signal(signal.SIGTERM, stop) if main else None
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        print("alphacontours view: stopped", file=sys.stderr, flush=True)
    finally:
        server.server_close()
        if main:
            signal.signal(signal.SIGTERM, old_term)
    return 0
