"""The viewer's server (``alphacontours view``): its answers match the library, bad
requests get a clear 4xx, only the shipped files and the named sketches are served, and
SIGINT stops it with one line. The page itself is driven in test_viewer_browser.py."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from viewer_helpers import DEMO, RunningServer, unpack, unpack_ragged, write_ring_sketch

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def srv():
    s = RunningServer([DEMO])
    yield s
    s.close()


@pytest.fixture(scope="module")
def demo():
    sk = ac.load(DEMO)
    step = sk.preprocess(None).step
    return sk, step, sk.automatic_alpha(step)


def test_info_describes_the_sketch(srv, demo):
    sk, step, auto = demo
    status, doc = srv.get("/api/info")
    assert status == 200
    (info,) = doc["sketches"]
    assert info["name"] == DEMO.name
    assert info["default_step"] == pytest.approx(step)
    assert info["automatic_alpha"] == pytest.approx(auto)
    shape = ac.alpha_contours(sk)
    assert info["n_samples"] == sum(len(s) for s in shape.strokes)
    strokes = unpack_ragged(info["strokes"])
    assert len(strokes) == len(shape.strokes)
    for a, b in zip(strokes, shape.strokes):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("factor", [0.5, 1.7])
def test_shape_matches_alpha_contours(srv, demo, factor):
    sk, step, auto = demo
    alpha = factor * auto
    status, doc = srv.get("/api/shape", sketch=0, alpha=repr(alpha), step=repr(step))
    assert status == 200
    shape = ac.alpha_contours(sk, alpha=alpha, step=step)
    assert doc["alpha"] == pytest.approx(alpha)
    assert doc["area"] == pytest.approx(shape.area, rel=1e-12)
    assert doc["pieces"] == len(shape.exteriors)
    assert doc["holes"] == len(shape.interiors)
    assert [c["kind"] for c in doc["contours"]] == [c.kind for c in shape.contours]
    for c, ref in zip(doc["contours"], shape.contours):
        np.testing.assert_array_equal(unpack(c["points"]).reshape(-1, 2), ref.points)
    # every contour belongs to a piece, and the pieces are the exteriors
    assert {c["piece"] for c in doc["contours"]} == set(range(len(shape.exteriors)))
    np.testing.assert_array_equal(unpack(doc["gap_segments"]).reshape(-1, 2, 2), shape.gap_segments)


def test_an_older_alpha_is_superseded(srv, demo):
    _, step, auto = demo
    status, _ = srv.get("/api/shape", alpha=auto * 1.1, step=step, seq=1000)
    assert status == 200
    status, doc = srv.get("/api/shape", alpha=auto * 1.2, step=step, seq=999)
    assert status == 409 and "superseded" in doc["error"]
    status, _ = srv.get("/api/shape", alpha=auto * 1.2, step=step, seq=1001)
    assert status == 200


def test_a_slow_request_does_not_block_the_others(demo, tmp_path):
    """While the functional map (seconds) is computed, shapes are still answered."""
    a = write_ring_sketch(tmp_path / "a.json")
    b = write_ring_sketch(tmp_path / "b.json", scale=1.3, angle=0.4)
    s = RunningServer([a, b])
    try:
        _, info = s.get("/api/info")
        aa, ab = (d["automatic_alpha"] for d in info["sketches"])
        done = threading.Event()
        out = {}

        def slow():
            out["fmap"] = s.get("/api/fmap", alpha_a=aa, alpha_b=ab)
            done.set()

        threading.Thread(target=slow, daemon=True).start()
        time.sleep(0.05)
        answered = 0
        for k in range(4):
            status, _ = s.get("/api/shape", sketch=k % 2, alpha=(aa, ab)[k % 2] * (1 + 0.1 * k))
            assert status == 200
            answered += not done.is_set()
        assert done.wait(120)
        assert answered >= 1  # at least one shape came back while the map was running
        status, doc = out["fmap"]
        assert status == 200
        na = sum(map(len, unpack_ragged(doc["strokes"][0])))
        nb = sum(map(len, unpack_ragged(doc["strokes"][1])))
        col_a = unpack(doc["colors"][0]).reshape(-1, 3)
        col_b = unpack(doc["colors"][1]).reshape(-1, 3)
        assert len(col_a) == na and len(col_b) == nb
        # sketch B's colours are sketch A's, carried over by the correspondence
        ca, cb = set(map(tuple, col_a)), set(map(tuple, col_b))
        assert cb <= ca and len(cb) > 10
    finally:
        s.close()


def test_heat_at_a_click(srv, demo):
    sk, step, auto = demo
    shape = ac.alpha_contours(sk, alpha=auto, step=step)
    x, y = shape.strokes[10][0]
    q = dict(sketch=0, alpha=repr(auto), step=repr(step), x=x, y=y, t=500.0)
    status, doc = srv.get("/api/heat", **q)
    assert status == 200
    mesh = shape.triangulate()
    np.testing.assert_array_equal(unpack(doc["vertices"]).reshape(-1, 2), mesh.vertices)
    np.testing.assert_array_equal(unpack(doc["triangles"]).reshape(-1, 3), mesh.triangles)
    ref = ac.heat(mesh, (x, y), t=500.0, steps=20)
    u = unpack(doc["u"]) * doc["umax"]
    np.testing.assert_allclose(u, np.maximum(ref.u, 0), rtol=1e-6, atol=1e-7 * doc["umax"])
    su = unpack(doc["strokes_u"]) * doc["umax"]
    np.testing.assert_allclose(su, np.concatenate(ref.strokes), rtol=1e-6, atol=1e-7 * doc["umax"])
    assert unpack(doc["u"]).max() == 1.0 and doc["source"] == pytest.approx(
        mesh.vertices[ref.source_vertex]
    )
    # the page has the mesh now: not sent again
    status, doc2 = srv.get("/api/heat", **q, mesh_id=doc["mesh_id"])
    assert status == 200 and "vertices" not in doc2 and "triangles" not in doc2


def test_heat_point_cloud_baseline(srv, demo):
    pytest.importorskip("robust_laplacian")  # an optional peer ([peers] extra)
    sk, step, auto = demo
    status, doc = srv.get(
        "/api/heat", alpha=auto, step=step, x=100, y=200, t=500, laplacian="point-cloud"
    )
    assert status == 200 and doc["laplacian"] == "point-cloud"
    assert len(unpack(doc["strokes_u"])) == sum(len(s) for s in ac.alpha_contours(sk).strokes)
    assert unpack(doc["u"]).max() == 1.0


def test_arap_moves_the_strokes_with_the_handle(srv, demo):
    sk, step, auto = demo
    shape = ac.alpha_contours(sk, alpha=auto, step=step)
    grab = shape.strokes[20][5]
    pin = shape.strokes[300][3]
    shift = np.array([25.0, -10.0])
    handles = [[*grab, *(grab + shift)], [*pin, *pin]]
    status, doc = srv.post(
        "/api/arap", {"sketch": 0, "alpha": auto, "step": step, "handles": handles}
    )
    assert status == 200 and doc["first"]
    moved = unpack_ragged(doc["strokes"])[20]
    assert np.linalg.norm(moved[5] - (grab + shift)) < 1e-6 * np.linalg.norm(shift) + 1e-9
    kept = unpack_ragged(doc["strokes"])[300]
    assert np.linalg.norm(kept[3] - pin) < 1e-9
    assert [len(s) for s in unpack_ragged(doc["strokes"])] == [len(s) for s in shape.strokes]
    # a drag step: same handle set, new target; warm start, fewer iterations
    handles[0][2:] = list(grab + 2 * shift)
    status, doc2 = srv.post(
        "/api/arap", {"sketch": 0, "alpha": auto, "step": step, "handles": handles}
    )
    assert status == 200 and not doc2["first"] and doc2["iterations"] < doc["iterations"]
    moved2 = unpack_ragged(doc2["strokes"])[20]
    assert np.linalg.norm(moved2[5] - (grab + 2 * shift)) < 1e-6 * np.linalg.norm(shift) + 1e-9


@pytest.mark.parametrize("fmt", ["svg", "json", "geojson", "obj", "ply"])
def test_downloads(srv, demo, fmt):
    sk, step, auto = demo
    status, headers, body = srv.request(
        "GET", f"/api/download?sketch=0&alpha={auto!r}&step={step!r}&format={fmt}"
    )
    assert status == 200
    assert "attachment" in headers["content-disposition"]
    shape = ac.alpha_contours(sk, alpha=auto, step=step)
    text = body.decode()
    if fmt == "svg":
        assert text.lstrip().startswith("<") and "<svg" in text
    elif fmt == "json":
        assert json.loads(text)["area"] == pytest.approx(shape.area)
    elif fmt == "geojson":
        doc = json.loads(text)
        assert doc["type"] == "FeatureCollection"
        assert len(doc["features"][0]["geometry"]["coordinates"]) == len(shape.exteriors)
    elif fmt == "obj":
        mesh = shape.triangulate()
        assert sum(line.startswith("f ") for line in text.splitlines()) == mesh.n_triangles
    else:
        assert text.startswith("ply")


BAD = [
    ("/api/shape?alpha=abc", 400, "alpha: expected a number"),
    ("/api/shape?alpha=0", 400, "alpha: expected a positive number"),
    ("/api/shape?alpha=-2.5", 400, "alpha: expected a positive number"),
    ("/api/shape?alpha=nan", 400, "finite"),
    ("/api/shape?alpha=inf", 400, "finite"),
    ("/api/shape", 400, "alpha: missing"),
    ("/api/shape?sketch=7&alpha=3", 404, "unknown sketch '7'"),
    ("/api/shape?sketch=../x&alpha=3", 404, "unknown sketch"),
    ("/api/shape?alpha=3&step=1e-9", 400, "step"),
    ("/api/shape?alpha=3&step=abc", 400, "step: expected a number"),
    ("/api/heat?alpha=8&x=1e7&y=100&t=5", 400, "outside the sketch's box"),
    ("/api/heat?alpha=8&x=100&y=200&t=-5", 400, "t: expected a positive number"),
    ("/api/heat?alpha=8&x=100&y=oops&t=5", 400, "y: expected a number"),
    ("/api/heat?alpha=8&x=100&y=200&t=5&laplacian=magic", 400, "laplacian"),
    ("/api/download?alpha=8&format=exe", 400, "format"),
    ("/api/fmap?alpha_a=1&alpha_b=1", 400, "two sketches"),
    ("/api/nothing", 404, "no such file"),
]


@pytest.mark.parametrize(("path", "status", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_requests_answer_a_clear_4xx(srv, path, status, message):
    got, doc = srv.get(path)
    assert got == status
    assert message in doc["error"]
    assert srv.get("/api/info")[0] == 200  # still serving


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (b"{not json", "expected a JSON body"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"alpha": 8}', "at least one handle"),
        (b'{"alpha": "x", "handles": [[1, 2, 3, 4]]}', "alpha: expected a number"),
        (b'{"alpha": 8, "handles": [[1, 2, 3]]}', "handles: expected a list"),
        (b'{"alpha": 8, "handles": [[1e9, 2, 3, 4]]}', "outside the sketch's box"),
        (b'{"alpha": 8, "sketch": 4, "handles": [[100, 200, 3, 4]]}', "unknown sketch"),
    ],
)
def test_bad_arap_requests(srv, body, message):
    status, _, out = srv.request("POST", "/api/arap", raw_body=body)
    assert 400 <= status < 500
    assert message in json.loads(out)["error"]


def test_wrong_methods(srv):
    assert srv.request("PUT", "/api/shape?alpha=3")[0] == 405
    assert srv.request("DELETE", "/")[0] == 405
    assert srv.request("POST", "/api/shape?alpha=3", body={})[0] == 405
    assert srv.request("GET", "/api/arap")[0] == 405


TRAVERSAL = [
    "/static/../session.py",
    "/static/..%2fsession.py",
    "/static/%2e%2e/%2e%2e/cli.py",
    "/static/../../__init__.py",
    "/static//etc/passwd",
    "/static/",
    "/static/static/index.html",
    "/../../../../etc/passwd",
    "/%2e%2e/%2e%2e/etc/passwd",
    "/etc/passwd",
    "/sketch/../../etc/passwd",
    "/sketch/1",
    "/sketch/-1",
    "/sketch/" + str(DEMO),
    "/viewer/server.py",
    "/api/../static/viewer.js",
    "//127.0.0.1/etc/passwd",
]


@pytest.mark.parametrize("path", TRAVERSAL)
def test_only_shipped_files_and_named_sketches_are_served(srv, path):
    status, _, body = srv.request("GET", path)
    assert status == 404
    assert b"root:" not in body and b"import " not in body


def test_the_shipped_files_and_the_sketch_are_served(srv):
    static = Path(ac.__file__).parent / "viewer" / "static"
    for name, ctype in [
        ("index.html", "text/html"),
        ("viewer.js", "text/javascript"),
        ("viewer.css", "text/css"),
    ]:
        path = "/" if name == "index.html" else f"/static/{name}"
        status, headers, body = srv.request("GET", path)
        assert status == 200 and headers["content-type"].startswith(ctype)
        assert body == (static / name).read_bytes()
    status, _, body = srv.request("GET", "/sketch/0")
    assert status == 200 and body == DEMO.read_bytes()


def test_the_page_needs_nothing_from_the_network():
    static = Path(ac.__file__).parent / "viewer" / "static"
    for f in static.iterdir():
        text = f.read_text()
        assert "http://" not in text and "https://" not in text and "//cdn" not in text, f.name


def _env() -> dict[str, str]:
    env = dict(os.environ)
    pkg_parent = str(Path(ac.__file__).resolve().parents[1])  # installed or in the checkout
    env["PYTHONPATH"] = pkg_parent + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_stops_the_server_with_one_line(sig):
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "alphacontours.cli",
            "view",
            str(DEMO),
            "--port",
            "0",
            "--no-browser",
        ],
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    try:
        first = p.stderr.readline()
        assert first.startswith("alphacontours view: http://127.0.0.1:")
        port = int(first.split("http://127.0.0.1:")[1].split("/")[0])
        import http.client

        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        conn.request("GET", "/api/shape?alpha=abc")
        r = conn.getresponse()
        assert r.status == 400
        r.read()
        conn.close()
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0
    assert err.splitlines() == ["alphacontours view: stopped"]
    assert out == ""


def _cli(argv: list[str], capsys) -> tuple[int, str]:
    from alphacontours.cli import main

    with pytest.raises(SystemExit) as e:
        main(argv)
    return e.value.code, capsys.readouterr().err


def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys):
    code, err = _cli(["view", str(tmp_path / "missing.svg"), "--no-browser"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "missing.svg" in err
    code, err = _cli(["view", str(DEMO), "--port", "99999"], capsys)
    assert code == 2 and "port" in err and len(err.strip().splitlines()) == 1


def test_port_in_use_is_an_error(capsys):
    s = RunningServer([DEMO])
    try:
        code, err = _cli(["view", str(DEMO), "--port", str(s.port), "--no-browser"], capsys)
        assert code == 2 and f"port {s.port}" in err
        assert len(err.strip().splitlines()) == 1
    finally:
        s.close()


@pytest.mark.parametrize(
    "raw",
    [
        b"GARBAGE\r\n\r\n",
        b"GET /\xff\xfe HTTP/1.1\r\nHost: x\r\n\r\n",
        b"GET /api/shape?alpha=%ff%fe HTTP/1.1\r\nHost: x\r\n\r\n",
        b"POST /api/arap HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999\r\n\r\n{}",
        b"GET / HTTP/1.1\r\n" + b"X: " + b"a" * 70000 + b"\r\n\r\n",
    ],
    ids=["no-method", "bad-bytes", "bad-percent", "huge-body", "huge-header"],
)
def test_malformed_requests_do_not_stop_the_server(srv, raw):
    import socket

    with socket.create_connection(("127.0.0.1", srv.port), timeout=30) as sock:
        sock.sendall(raw)
        sock.shutdown(socket.SHUT_WR)
        reply = b""
        while chunk := sock.recv(65536):
            reply += chunk
    if reply.startswith(b"HTTP/1."):
        assert int(reply.split()[1]) >= 400
    else:  # a request line without a version gets an HTTP/0.9 answer: the body only
        assert b"Error code: 400" in reply
    assert srv.get("/api/info")[0] == 200


def test_cache_computes_once_evicts_and_retries_after_a_failure():
    from alphacontours.viewer.session import LRU

    lru = LRU(2)
    calls = []

    def slow():
        calls.append(1)
        time.sleep(0.2)
        return "value"

    threads = [threading.Thread(target=lru.get, args=("k", slow)) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and lru.peek("k") == "value"

    def fail():
        calls.append(2)
        raise ValueError("no")

    with pytest.raises(ValueError):
        lru.get("bad", fail)
    with pytest.raises(ValueError):
        lru.get("bad", fail)
    assert calls.count(2) == 2  # a failure is not cached
    lru.get("a", lambda: 1)
    lru.get("b", lambda: 2)
    assert lru.peek("k") is None and lru.peek("a") == 1 and len(lru) == 2


def test_point_cloud_baseline_without_its_package_is_a_clear_501(demo, monkeypatch):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name == "robust_laplacian":
            raise ImportError("no robust_laplacian")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    s = RunningServer([DEMO])  # a fresh server: nothing cached
    try:
        _, step, auto = demo
        status, doc = s.get(
            "/api/heat", alpha=auto, step=step, x=100, y=200, t=500, laplacian="point-cloud"
        )
        assert status == 501 and "pip install" in doc["error"]
        # (the shape's own default Laplacian needs robust-laplacian too: a declared
        # dependency since issue 12, so the shape request is not tried without it)
    finally:
        s.close()
