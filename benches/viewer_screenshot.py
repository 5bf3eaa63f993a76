"""The viewer's screenshot in the docs (docs/viewer.png): Penguin at 2.5x the automatic
alpha, a heat click on the left flipper, the point-cloud baseline beside it.

Run (from the repository root; needs chromium and chromedriver, and the corpus)::

    PYTHONPATH=python python benches/viewer_screenshot.py [-o docs/viewer.png]
        [--sketch PATH] [--factor 2.5] [--point 40,300] [--size 1500x860] [--no-baseline]
        [--fmap SKETCH_B [--search]]

With ``--fmap SKETCH_B``: the two sketches side by side, coloured by their functional-map
correspondence at the automatic alphas, or with ``--search`` at the alphas of the paper's
line search (docs/viewer_fmap.png: Fox_07.svg and Fox_072.svg, ``--search --size
1500x620``).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from alphacontours.viewer import SketchSession, ViewerServer  # noqa: E402

SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
PENGUIN = SHARED / "sketches" / "alphacontours-paper" / "Penguin.svg"


def wait(driver, script: str, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not driver.execute_script("return " + script):
        if time.monotonic() - t0 > timeout:
            raise RuntimeError(f"timed out waiting for {script}")
        time.sleep(0.05)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "viewer.png"))
    ap.add_argument("--sketch", default=str(PENGUIN))
    ap.add_argument("--factor", type=float, default=2.5, help="alpha / automatic alpha")
    ap.add_argument("--point", default="40,300", help="heat source x,y (sketch units)")
    ap.add_argument("--size", default="1500x860")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--fmap", metavar="SKETCH_B", default=None)
    ap.add_argument("--search", action="store_true", help="with --fmap: the alpha line search")
    args = ap.parse_args()
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    paths = [args.sketch] + ([args.fmap] if args.fmap else [])
    server = ViewerServer([SketchSession(p, i) for i, p in enumerate(paths)], 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    o = Options()
    o.binary_location = shutil.which("chromium") or shutil.which("google-chrome")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"):
        o.add_argument(a)
    d = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=o)
    w, h = (int(v) for v in args.size.split("x"))
    d.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": w, "height": h, "deviceScaleFactor": 1, "mobile": False},
    )
    try:
        d.get(server.url)
        wait(
            d,
            "window.acViewer && window.acViewer.ready && "
            "window.acViewer.sketches.every(sk => sk.shape)",
        )
        if args.fmap:
            button = "btn-fmap-search" if args.search else "btn-fmap"
            d.execute_script(f"document.getElementById('{button}').click()")
            wait(d, "window.acViewer.fmap", timeout=600)
            wait(
                d,
                "window.acViewer.sketches.every(sk => !sk.inflight && "
                "Math.abs(sk.shape.alpha - sk.alpha) < 1e-9 * sk.alpha)",
            )
            time.sleep(0.5)
            d.save_screenshot(args.output)
            print(f"wrote {args.output}")
            return
        v = round(500 + 500 * math.log(args.factor) / math.log(4))
        d.execute_script(
            f"const s = document.getElementById('alpha-0'); s.value = {v};"
            "s.dispatchEvent(new Event('change'));"
        )
        wait(
            d,
            "(() => { const sk = window.acViewer.sketches[0]; return !sk.inflight && "
            "Math.abs(sk.shape.alpha - sk.alpha) < 1e-9 * sk.alpha; })()",
        )
        if not args.no_baseline:
            d.execute_script("document.getElementById('opt-baseline').click()")
        x, y = (float(c) for c in args.point.split(","))
        d.execute_script(
            "const S = window.acViewer, sk = S.sketches[0], p = S.panels[0], v = sk.view,"
            " c = p.canvas.getBoundingClientRect();"
            f"const o = {{clientX: c.left + {x} * v.scale + v.tx,"
            f" clientY: c.top + {y} * v.scale + v.ty, bubbles: true, pointerId: 1}};"
            "p.canvas.dispatchEvent(new PointerEvent('pointerdown', o));"
            "p.canvas.dispatchEvent(new PointerEvent('pointerup', o));"
        )
        want = "['shape']" if args.no_baseline else "['shape', 'point-cloud']"
        wait(d, f"{want}.every(k => window.acViewer.sketches[0].heat[k])")
        time.sleep(0.5)
        d.save_screenshot(args.output)
        print(f"wrote {args.output}")
    finally:
        d.quit()
        server.shutdown()
        server.server_close()


if __name__ == "__main__":
    main()
