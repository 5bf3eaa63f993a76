"""Responsiveness of the viewer (``alphacontours view``) on a ~5,000-sample sketch.

Run (from the repository root)::

    PYTHONPATH=python python benches/viewer_bench.py [SKETCH] [--repeats N] [--no-browser]

Default sketch: the corpus' Penguin.svg (5,825 samples at the default step; from
``../shared`` or ``$ALPHACONTOURS_SHARED``), else the bundled demo sketch (8,594).

Measures, with an in-process server on a free port:

* **alpha change** (target 100 ms): a request for a new (never cached) alpha, as the
  slider sends it, and -- in headless Chromium, when installed -- the page's whole round
  trip from the slider's ``change`` event to the end of the redraw; reference: the plain
  library call :func:`alphacontours.alpha_contours` at the same alphas, in the same run;
* **heat click** (target 300 ms): a click at a new point after the page settled on an
  alpha (the mesh is built while the user moves the mouse: ``warm_t``), and a cold click
  (mesh, Laplacian and factorisation included); in the page: click to redraw;
* **ARAP drag step** (target 100 ms after the first): the first request of a handle set
  (factorisation) and the following drag steps; in the page, drag steps while a handle
  is dragged (request to redraw).

Prints times (median and max over the repeats) and their ratios to the targets and to
the reference. Times are wall-clock on this machine, shared with other work: the
ratios to the reference measured in the same run are the comparable figures.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlencode

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

import http.client  # noqa: E402
import json  # noqa: E402

import numpy as np  # noqa: E402

import alphacontours as ac  # noqa: E402
from alphacontours.viewer import SketchSession, ViewerServer  # noqa: E402

SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
PENGUIN = SHARED / "sketches" / "alphacontours-paper" / "Penguin.svg"
DEMO = ROOT / "python" / "alphacontours" / "data" / "demo_sketch.svg"
TARGETS = {"alpha": 100.0, "heat": 300.0, "arap": 100.0}


class Client:
    def __init__(self, port: int) -> None:
        self.conn = http.client.HTTPConnection("127.0.0.1", port, timeout=300)

    def call(self, method: str, path: str, body: object = None) -> tuple[float, int, dict]:
        data = None if body is None else json.dumps(body).encode()
        t0 = time.perf_counter()
        self.conn.request(method, path, body=data)
        r = self.conn.getresponse()
        raw = r.read()
        dt = 1000 * (time.perf_counter() - t0)
        return dt, r.status, json.loads(raw)

    def get(self, path: str, **q: object) -> tuple[float, int, dict]:
        return self.call("GET", path + "?" + urlencode(q))


def summary(name: str, times: list[float], target: float | None, ref: list[float] | None = None):
    med, mx = statistics.median(times), max(times)
    cols = [name, f"{med:8.1f}", f"{mx:8.1f}", f"{len(times):3d}"]
    cols.append(f"{target:6.0f}" if target else "     -")
    cols.append(f"{med / target:5.2f}" if target else "    -")
    cols.append(f"{med / statistics.median(ref):5.2f}" if ref else "    -")
    print(" | ".join(cols))


def http_bench(srv_port: int, session: SketchSession, repeats: int) -> None:
    c = Client(srv_port)
    step = session.default_step
    auto = session.automatic_alpha(step)
    strokes = session.strokes(step)
    pts = np.concatenate(strokes)
    rng = np.random.default_rng(1)
    factors = np.exp(rng.uniform(np.log(0.25), np.log(4.0), repeats))
    print(
        f"\nHTTP (server only): {session.name}, {len(pts)} samples, step {step:.4g}, "
        f"automatic alpha {auto:.4g}"
    )
    print("what | median ms | max ms | n | target ms | median/target | median/reference")
    print("---|---|---|---|---|---|---")
    # reference: the library call at the same alphas (fresh, not through the server)
    ref = []
    for f in factors:
        t0 = time.perf_counter()
        ac.alpha_contours(session.sketch, alpha=float(f * auto * 1.0001), step=step)
        ref.append(1000 * (time.perf_counter() - t0))
    summary("reference: alpha_contours()", ref, None)
    times = []
    for k, f in enumerate(factors):
        dt, status, _ = c.get(
            "/api/shape",
            sketch=0,
            alpha=repr(float(f * auto)),
            step=repr(step),
            seq=k,
            client="bench",
        )
        assert status == 200
        times.append(dt)
    summary("alpha change: /api/shape (new alpha)", times, TARGETS["alpha"], ref)
    # heat: cold (a new alpha: mesh + Laplacian + factorisation) and after warm-up
    cold, warm = [], []
    t_heat = (0.1 * session.diagonal) ** 2 / 4
    for k in range(max(2, repeats // 3)):
        alpha = float(auto * (1.02 + 0.01 * k))
        x, y = pts[rng.integers(len(pts))]
        c.get("/api/shape", sketch=0, alpha=repr(alpha), step=repr(step))
        dt, status, _ = c.get(
            "/api/heat", sketch=0, alpha=repr(alpha), step=repr(step), x=x, y=y, t=t_heat
        )
        assert status == 200
        cold.append(dt)
    alpha = float(auto * 0.97)
    c.get("/api/shape", sketch=0, alpha=repr(alpha), step=repr(step), warm_t=t_heat)
    session.warm(step, alpha, t_heat)  # returns when the background warm-up is done
    mesh_id = None
    for _ in range(repeats):
        x, y = pts[rng.integers(len(pts))]
        dt, status, doc = c.get(
            "/api/heat",
            sketch=0,
            alpha=repr(alpha),
            step=repr(step),
            x=x,
            y=y,
            t=t_heat,
            mesh_id=mesh_id or "",
        )
        assert status == 200
        mesh_id = doc["mesh_id"]
        warm.append(dt)
    summary("heat click, cold (mesh + factorisation)", cold, TARGETS["heat"])
    summary("heat click, mesh cached", warm, TARGETS["heat"])
    # ARAP: first request of a handle set, then drag steps
    grab, pin = pts[len(pts) // 3], pts[2 * len(pts) // 3]
    first, steps = [], []
    for k in range(max(2, repeats // 5)):
        g = grab + 0.01 * k * session.diagonal
        handles = [[*g, *g], [*pin, *pin]]
        for j in range(repeats + 1):
            handles[0][2] = g[0] + 0.004 * j * session.diagonal
            dt, status, doc = c.call(
                "POST", "/api/arap", {"sketch": 0, "alpha": alpha, "step": step, "handles": handles}
            )
            assert status == 200, doc
            (first if j == 0 else steps).append(dt)
    summary("ARAP first request (factorisation)", first, None)
    summary("ARAP drag step", steps, TARGETS["arap"])


def browser_bench(url: str, repeats: int) -> None:
    browser = shutil.which("chromium") or shutil.which("google-chrome")
    driver_path = shutil.which("chromedriver")
    if not (browser and driver_path):
        print("\n(browser round trips skipped: chromium / chromedriver not installed)")
        return
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    o = Options()
    o.binary_location = browser
    for a in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--window-size=1400,900",
        "--force-device-scale-factor=1",
    ):
        o.add_argument(a)
    d = webdriver.Chrome(service=Service(driver_path), options=o)
    d.set_script_timeout(120)
    try:
        d.get(url)
        t0 = time.time()
        while not d.execute_script(
            "return window.acViewer && window.acViewer.sketches[0] && "
            "window.acViewer.sketches[0].shape"
        ):
            if time.time() - t0 > 60:
                raise RuntimeError("the page did not load")
            time.sleep(0.05)
        d.execute_script("window.acViewer.syncDraw = true")
        run = """
          const [kind, arg, done] = [arguments[0], arguments[1], arguments[arguments.length - 1]];
          const S = window.acViewer, sk = S.sketches[0];
          const waitUntil = (test, then) => {
            const f = () => test() ? then() : setTimeout(f, 2); f(); };
          const poll = (test, out) => waitUntil(test, () => done(out()));
          if (kind === 'alpha') {
            const s = document.getElementById('alpha-0'); s.value = arg;
            s.dispatchEvent(new Event('change'));
            poll(() => !sk.inflight && sk.lastRoundTrip && sk.lastRoundTrip.alpha === sk.alpha,
                 () => sk.lastRoundTrip);
          } else if (kind === 'heat') {
            const before = sk.lastHeat;
            const p = S.panels[0], v = sk.view, c = p.canvas.getBoundingClientRect();
            const opts = {clientX: c.left + arg[0] * v.scale + v.tx,
                          clientY: c.top + arg[1] * v.scale + v.ty, bubbles: true, pointerId: 1};
            p.canvas.dispatchEvent(new PointerEvent('pointerdown', opts));
            p.canvas.dispatchEvent(new PointerEvent('pointerup', opts));
            poll(() => sk.lastHeat && sk.lastHeat !== before, () => sk.lastHeat);
          } else if (kind === 'arap') {
            // two handles (arg: [grab, pin] in sketch units), then drag the first by steps
            document.getElementById('mode-deform').click();
            const p = S.panels[0], v = sk.view, c = p.canvas.getBoundingClientRect();
            const at = (x, y) => ({clientX: c.left + x * v.scale + v.tx,
                                   clientY: c.top + y * v.scale + v.ty, bubbles: true,
                                   pointerId: 1});
            const [g, q] = arg, times = [];
            for (const h of [g, q]) {
              p.canvas.dispatchEvent(new PointerEvent('pointerdown', at(h[0], h[1])));
              p.canvas.dispatchEvent(new PointerEvent('pointerup', at(h[0], h[1])));
            }
            p.canvas.dispatchEvent(new PointerEvent('pointerdown', at(g[0], g[1])));
            let k = 0;
            const stepOnce = () => {
              if (k === arg[2]) {
                p.canvas.dispatchEvent(new PointerEvent('pointerup', at(g[0], g[1])));
                done(times); return;
              }
              k += 1;
              const before = sk.lastArap;
              const x = g[0] + k * 3 / v.scale, y = g[1] - k * 2 / v.scale;
              p.canvas.dispatchEvent(new PointerEvent('pointermove', at(x, y)));
              waitUntil(() => sk.lastArap !== before && !sk.arapInflight, () => {
                times.push(sk.lastArap); stepOnce(); });
            };
            stepOnce();
          }
        """
        alpha_rt, alpha_draw, heat_rt, heat_draw = [], [], [], []
        rng = np.random.default_rng(2)
        vals = rng.integers(0, 1001, repeats)
        for v in vals:
            r = d.execute_async_script(run, "alpha", int(v))
            alpha_rt.append(r["total"])
            alpha_draw.append(r["draw"])
        time.sleep(2)  # the page settled: its mesh was built in the background (warm_t)
        strokes = d.execute_script(
            "return window.acViewer.sketches[0].strokes.map(s => [s[0], s[1]])"
        )
        for _ in range(repeats):
            p = strokes[rng.integers(len(strokes))]
            r = d.execute_async_script(run, "heat", p)
            heat_rt.append(r["total"])
            heat_draw.append(r["draw"])
        pts = [p for p in strokes if p is not None]
        grab, pin = pts[len(pts) // 3], pts[2 * len(pts) // 3]
        arap = d.execute_async_script(run, "arap", [grab, pin, repeats + 1])
        arap_first, arap_rest = arap[0], arap[1:]
        print("\nIn the page (headless Chromium, software rendering; request to end of redraw)")
        print("what | median ms | max ms | n | target ms | median/target | median/reference")
        print("---|---|---|---|---|---|---")
        summary("alpha change: slider release to redrawn", alpha_rt, TARGETS["alpha"])
        summary("  of which redraw", alpha_draw, None)
        summary("heat click to redrawn", heat_rt, TARGETS["heat"])
        summary("  of which redraw", heat_draw, None)
        summary("ARAP first drag step (factorisation)", [arap_first["total"]], None)
        summary("ARAP drag step to redrawn", [a["total"] for a in arap_rest], TARGETS["arap"])
        summary("  of which redraw", [a["draw"] for a in arap_rest], None)
    finally:
        d.quit()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sketch", nargs="?", default=None)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--no-browser", action="store_true")
    args = ap.parse_args()
    path = Path(args.sketch) if args.sketch else (PENGUIN if PENGUIN.is_file() else DEMO)
    print(
        f"viewer bench: {path.name}; {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cpus, load average {os.getloadavg()[0]:.1f}"
    )
    session = SketchSession(path, 0)
    server = ViewerServer([session], 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        http_bench(server.server_address[1], session, args.repeats)
        if not args.no_browser:
            browser_bench(server.url, args.repeats)
    finally:
        server.shutdown()
        server.server_close()


if __name__ == "__main__":
    main()
