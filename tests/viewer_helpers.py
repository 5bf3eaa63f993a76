"""Helpers of the viewer tests: an in-process server on a free port, small HTTP calls,
and small synthetic sketches."""

from __future__ import annotations

import base64
import http.client
import json
import threading
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

import numpy as np

import alphacontours as ac
from alphacontours.viewer import SketchSession, ViewerServer

DEMO = Path(ac.__file__).parent / "data" / "demo_sketch.svg"


class RunningServer:
    """A :class:`ViewerServer` serving in a daemon thread (stopped by :meth:`close`)."""

    def __init__(self, paths: list[Path]) -> None:
        self.server = ViewerServer([SketchSession(p, i) for i, p in enumerate(paths)], 0)
        self.port = self.server.server_address[1]
        self.url = self.server.url
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()

    def request(
        self, method: str, path: str, body: Any = None, raw_body: bytes | None = None
    ) -> tuple[int, dict[str, str], bytes]:
        """``(status, headers, body)``; the path is sent exactly as given."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=120)
        data = (
            raw_body
            if raw_body is not None
            else (None if body is None else json.dumps(body).encode())
        )
        conn.request(method, path, body=data, headers={"Content-Type": "application/json"})
        r = conn.getresponse()
        out = r.status, {k.lower(): v for k, v in r.getheaders()}, r.read()
        conn.close()
        return out

    def get(self, path: str, **params: Any) -> tuple[int, Any]:
        """GET ``path?params``; ``(status, decoded JSON or raw bytes)``."""
        full = path + ("?" + urlencode(params) if params else "")
        status, headers, body = self.request("GET", full)
        if headers.get("content-type", "").startswith("application/json"):
            return status, json.loads(body)
        return status, body

    def post(self, path: str, doc: Any) -> tuple[int, Any]:
        status, _, body = self.request("POST", path, body=doc)
        return status, json.loads(body)


_DTYPES = {"f64": "<f8", "f32": "<f4", "i32": "<i4", "u8": "u1"}


def unpack(x: dict) -> np.ndarray:
    """A packed array of the server's answers (``{"dtype", "b64"}``), flat."""
    return np.frombuffer(base64.b64decode(x["b64"]), dtype=_DTYPES[x["dtype"]])


def unpack_ragged(x: dict) -> list[np.ndarray]:
    """A packed list of point arrays (``offsets`` in points) as ``(n_i, 2)`` arrays."""
    pts = unpack(x).reshape(-1, 2)
    o = x["offsets"]
    return [pts[a:b] for a, b in zip(o[:-1], o[1:])]


def write_ring_sketch(path: Path, *, scale: float = 1.0, angle: float = 0.0) -> Path:
    """A small sketch (JSON): an outline drawn as three overlapping arcs with gaps, and an
    inner circle; rotated by ``angle`` and scaled by ``scale`` about the origin."""
    strokes = []
    for a0, a1 in [(0.0, 2.3), (2.1, 4.4), (4.2, 6.3)]:
        t = np.linspace(a0, a1, 60)
        strokes.append(np.c_[100 + 60 * np.cos(t), 100 + 40 * np.sin(t)])
    t = np.linspace(0, 2 * np.pi, 50)[:-1]
    strokes.append(np.c_[80 + 10 * np.cos(t), 95 + 10 * np.sin(t)])
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    strokes = [scale * (p @ R.T) for p in strokes]
    ac.Sketch.from_polylines(strokes).save_json(path)
    return path
