"""The viewer's page in a real headless Chromium (Debian's ``chromium`` and
``chromium-driver``, driven by selenium): moving the alpha slider redraws the shape of
``alpha_contours`` at that alpha, a click shows heat colours, dragging a handle moves the
strokes, errors from the server are shown on the page. Screenshots go to ``tmp_path``.

Skipped only when no Chromium and chromedriver are installed (``.ci/run`` installs them).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from viewer_helpers import DEMO, RunningServer, write_ring_sketch

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
DRIVERS = ("chromedriver", "/usr/lib/chromium/chromedriver")


def _find(names: tuple[str, ...]) -> str | None:
    for n in names:
        p = shutil.which(n) or (n if Path(n).is_file() else None)
        if p:
            return p
    return None


BROWSER, DRIVER = _find(BROWSERS), _find(DRIVERS)
pytestmark = pytest.mark.skipif(
    BROWSER is None or DRIVER is None,
    reason="Chromium and chromedriver are not installed (apt-get install chromium chromium-driver)",
)


@pytest.fixture(scope="module")
def driver():
    from selenium import webdriver  # a test dependency ([test] extra): must be there
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = BROWSER
    for a in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1300,850",
        "--force-device-scale-factor=1",
    ):
        opts.add_argument(a)
    d = webdriver.Chrome(service=Service(DRIVER), options=opts)
    d.set_script_timeout(60)
    yield d
    d.quit()


@pytest.fixture(scope="module")
def srv():
    s = RunningServer([DEMO])
    yield s
    s.close()


def wait_for(driver, script: str, timeout: float = 60.0):
    """Poll a JavaScript expression until it is truthy; returns its value."""
    t0 = time.monotonic()
    while True:
        v = driver.execute_script("return " + script)
        if v:
            return v
        if time.monotonic() - t0 > timeout:
            err = driver.execute_script("return document.getElementById('error').textContent")
            raise AssertionError(f"timed out waiting for {script!r} (page error: {err!r})")
        time.sleep(0.05)


def open_page(driver, srv):
    driver.get(srv.url)
    wait_for(
        driver,
        "window.acViewer && window.acViewer.ready && window.acViewer.sketches[0].shape"
        " && window.acViewer.panels[0].stats.contours > 0",
    )


def stats(driver, k: int = 0) -> dict:
    return driver.execute_script(f"return window.acViewer.panels[{k}].stats")


def page_shape(driver, i: int = 0) -> dict:
    return driver.execute_script(
        f"const sk = window.acViewer.sketches[{i}]; "
        "return {alpha: sk.shape.alpha, step: sk.step, area: +document.getElementById("
        f"'stat-area-{i}').dataset.value, pieces: +document.getElementById('stat-pieces-{i}')"
        f".textContent, holes: +document.getElementById('stat-holes-{i}').textContent, "
        "slider: sk.alpha}"
    )


def world_to_client(driver, x: float, y: float, i: int = 0) -> tuple[float, float]:
    """Offset from the centre of panel ``i``'s canvas, in CSS pixels, of sketch point
    ``(x, y)`` (what ActionChains.move_to_element_with_offset takes)."""
    return tuple(
        driver.execute_script(
            f"const p = window.acViewer.panels[{i}], v = p.sketch.view;"
            f"return [{x} * v.scale + v.tx - p.w / 2, {y} * v.scale + v.ty - p.h / 2];"
        )
    )


def canvas_pixels(driver, k: int = 0) -> np.ndarray:
    """The RGBA pixels of panel ``k``'s canvas, (H, W, 4) uint8."""
    import base64

    data = driver.execute_script(
        f"const c = window.acViewer.panels[{k}].canvas;"
        "return c.toDataURL('image/png').split(',')[1];"
    )
    import io

    from matplotlib.image import imread

    img = imread(io.BytesIO(base64.b64decode(data)), format="png")
    return (np.asarray(img) * 255).round().astype(np.uint8)


def hot_pixels(px: np.ndarray) -> int:
    """Pixels in the warm half of the heat colour ramp (orange to dark red)."""
    r, g, b = (px[..., i].astype(int) for i in range(3))
    return int(np.sum((r > 110) & (r - g > 60) & (r - b > 60)))


def test_slider_redraws_the_shape_of_alpha_contours(driver, srv, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    sk = ac.load(DEMO)
    before = page_shape(driver)
    ref = ac.alpha_contours(sk, alpha=before["alpha"], step=before["step"])
    assert before["area"] == pytest.approx(ref.area, rel=1e-9)
    assert (before["pieces"], before["holes"]) == (len(ref.exteriors), len(ref.interiors))
    s0 = stats(driver)
    assert s0["contours"] == len(ref.contours)
    assert s0["contourPoints"] == sum(len(c.points) for c in ref.contours)
    # drag the slider's thumb to the right with the mouse (a real drag: input events,
    # then change on release)
    slider = driver.find_element(By.ID, "alpha-0")
    ActionChains(driver).click_and_hold(slider).move_by_offset(40, 0).pause(0.2).move_by_offset(
        40, 0
    ).release().perform()
    wait_for(
        driver,
        "(() => { const sk = window.acViewer.sketches[0]; return !sk.inflight && sk.shape && "
        "Math.abs(sk.shape.alpha - sk.alpha) < 1e-9 * sk.alpha; })()",
    )
    after = page_shape(driver)
    assert after["alpha"] > 1.5 * before["alpha"]  # moved right: larger alpha (log scale)
    ref = ac.alpha_contours(sk, alpha=after["alpha"], step=after["step"])
    assert after["area"] == pytest.approx(ref.area, rel=1e-9)
    assert after["area"] != pytest.approx(before["area"], rel=1e-3)
    assert (after["pieces"], after["holes"]) == (len(ref.exteriors), len(ref.interiors))
    s1 = stats(driver)
    assert s1["contours"] == len(ref.contours)
    assert s1["contourPoints"] == sum(len(c.points) for c in ref.contours)
    assert s1["gaps"] == len(ref.gap_segments)
    # the displayed value is the alpha that was drawn
    text = driver.find_element(By.ID, "alpha-value-0").text
    assert float(text.split()[0]) == pytest.approx(after["alpha"], rel=1e-3)
    # toggles: holes filled draws only the exteriors; pieces colours one fill per piece
    driver.find_element(By.ID, "opt-holes").click()
    assert stats(driver)["contours"] == len(ref.exteriors)
    driver.find_element(By.ID, "opt-holes").click()
    driver.find_element(By.ID, "opt-pieces").click()
    assert stats(driver)["pieces"] == len(ref.exteriors)
    driver.find_element(By.ID, "opt-pieces").click()
    driver.save_screenshot(str(tmp_path / "viewer_slider.png"))
    assert (tmp_path / "viewer_slider.png").stat().st_size > 10_000


def test_click_shows_heat_colours(driver, srv, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    driver.find_element(By.ID, "opt-gaps").click()  # the gap segments are orange too
    assert hot_pixels(canvas_pixels(driver)) == 0
    x, y = ac.alpha_contours(ac.load(DEMO)).strokes[40][0]
    dx, dy = world_to_client(driver, x, y)
    canvas = driver.find_element(By.ID, "canvas-0-shape")
    ActionChains(driver).move_to_element_with_offset(canvas, dx, dy).click().perform()
    wait_for(driver, "window.acViewer.panels[0].stats.heatTriangles > 0")
    src = driver.execute_script("return window.acViewer.sketches[0].heat.shape.source")
    assert np.hypot(src[0] - x, src[1] - y) < 0.05 * ac.load(DEMO).bbox_diagonal
    hot = hot_pixels(canvas_pixels(driver))
    assert hot > 200
    assert driver.execute_script("return !document.querySelector('.panel .legend').hidden")
    driver.save_screenshot(str(tmp_path / "viewer_heat.png"))
    # a longer time spreads the heat further: more warm pixels
    counts = []
    for value in (0, 1000):
        driver.execute_script(
            f"const s = document.getElementById('heat-time'); s.value = {value};"
            "s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change'));"
        )
        wait_for(
            driver,
            "(() => { const S = window.acViewer, sk = S.sketches[0], "
            "d = S.heatFrac * sk.info.diagonal, h = sk.heat.shape; "
            "return h && Math.abs(h.t - d * d / 4) < 1e-9 * h.t; })()",
        )
        counts.append(hot_pixels(canvas_pixels(driver)))
    assert 0 < counts[0] < hot < counts[1]


def test_point_cloud_baseline_beside_it(driver, srv, tmp_path):
    pytest.importorskip("robust_laplacian")
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    driver.find_element(By.ID, "opt-baseline").click()
    wait_for(driver, "window.acViewer.panels.length == 2")
    canvas = driver.find_element(By.ID, "canvas-0-shape")
    x, y = ac.alpha_contours(ac.load(DEMO)).strokes[40][0]
    dx, dy = world_to_client(driver, x, y)
    ActionChains(driver).move_to_element_with_offset(canvas, dx, dy).click().perform()
    wait_for(driver, "window.acViewer.panels[1].stats.heatNodes > 0")
    assert hot_pixels(canvas_pixels(driver, 1)) > 50
    driver.save_screenshot(str(tmp_path / "viewer_baseline.png"))


def test_dragging_a_handle_moves_the_strokes(driver, srv, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    driver.find_element(By.CSS_SELECTOR, "label:has(#mode-deform) span").click()
    strokes = ac.alpha_contours(ac.load(DEMO)).strokes
    grab, pin = strokes[20][5], strokes[300][3]
    canvas = driver.find_element(By.ID, "canvas-0-shape")
    c0 = stats(driver)["strokeCentroid"]
    for p in (grab, pin):
        dx, dy = world_to_client(driver, *p)
        ActionChains(driver).move_to_element_with_offset(canvas, dx, dy).click().perform()
    assert stats(driver)["handles"] == 2
    dx, dy = world_to_client(driver, *grab)
    chain = ActionChains(driver).move_to_element_with_offset(canvas, dx, dy).click_and_hold()
    for _ in range(6):
        chain = chain.move_by_offset(8, -5).pause(0.05)
    chain.release().perform()
    wait_for(
        driver,
        "(() => { const sk = window.acViewer.sketches[0]; return sk.deformed && "
        "!sk.arapInflight && !sk.arapPending && !sk.arapFinal; })()",
    )
    s = stats(driver)
    rest, target = np.asarray(
        driver.execute_script(
            "const h = window.acViewer.sketches[0].handles[0]; return [[h.x, h.y], [h.tx, h.ty]];"
        )
    )
    scale = driver.execute_script("return window.acViewer.sketches[0].view.scale")
    moved = np.asarray(
        driver.execute_script("return Array.from(window.acViewer.sketches[0].deformed.strokes[20])")
    ).reshape(-1, 2)
    kept = np.asarray(
        driver.execute_script(
            "return Array.from(window.acViewer.sketches[0].deformed.strokes[300])"
        )
    ).reshape(-1, 2)
    # the grabbed sample follows the mouse (48 px right, 30 px up: the handle's region
    # is translated with it), the pinned one stays
    np.testing.assert_allclose(moved[5] - grab, target - rest, atol=1e-6)
    assert np.hypot(*(moved[5] - grab)) * scale > 40
    np.testing.assert_allclose(kept[3], pin, atol=1e-6)
    assert s["strokeCentroid"] != pytest.approx(c0)
    driver.save_screenshot(str(tmp_path / "viewer_arap.png"))


def test_server_errors_are_shown_on_the_page(driver, srv):
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    assert not driver.find_element(By.ID, "error").is_displayed()
    step = driver.find_element(By.ID, "step-0")
    step.clear()
    step.send_keys("1e9\n")
    wait_for(driver, "!document.getElementById('error').hidden")
    msg = driver.find_element(By.ID, "error").text
    assert "step" in msg and "outside the allowed range" in msg and "HTTP 400" in msg
    # a click outside the sketch's box (the panel's corner after zooming out)
    driver.execute_script(
        "const sk = window.acViewer.sketches[0]; sk.view.scale /= 20; "
        "sk.view.tx = 0; sk.view.ty = 0;"
    )
    from selenium.webdriver.common.action_chains import ActionChains

    canvas = driver.find_element(By.ID, "canvas-0-shape")
    w = driver.execute_script("return window.acViewer.panels[0].w")
    h = driver.execute_script("return window.acViewer.panels[0].h")
    ActionChains(driver).move_to_element_with_offset(canvas, w / 2 - 5, h / 2 - 5).click().perform()
    wait_for(driver, "document.getElementById('error').textContent.includes('outside')")
    assert "HTTP 400" in driver.find_element(By.ID, "error").text


def test_two_sketches_show_the_correspondence(driver, tmp_path):
    from selenium.webdriver.common.by import By

    a = write_ring_sketch(tmp_path / "a.json")
    b = write_ring_sketch(tmp_path / "b.json", scale=1.2, angle=0.5)
    s = RunningServer([a, b])
    try:
        driver.get(s.url)
        wait_for(
            driver,
            "window.acViewer && window.acViewer.ready && "
            "window.acViewer.sketches.every(sk => sk.shape)",
        )
        assert len(driver.find_elements(By.CSS_SELECTOR, ".panel")) == 2
        before = canvas_pixels(driver, 1)
        driver.find_element(By.ID, "btn-fmap").click()
        wait_for(driver, "window.acViewer.fmap", timeout=120)
        after = canvas_pixels(driver, 1)

        # many distinct saturated colours on sketch B where it was black and blue before
        def colours(px):
            rgb = px[..., :3].reshape(-1, 3).astype(int)
            sat = rgb.max(1) - rgb.min(1) > 80
            return len({tuple(c // 16) for c in rgb[sat]})

        assert colours(after) > colours(before) + 10
        driver.save_screenshot(str(tmp_path / "viewer_fmap.png"))
    finally:
        s.close()


def test_download_buttons_save_the_shape_and_the_mesh(driver, srv, tmp_path):
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    driver.execute_cdp_cmd(
        "Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(tmp_path)}
    )
    sk = ac.load(DEMO)
    alpha = page_shape(driver)["alpha"]
    shape = ac.alpha_contours(sk, alpha=alpha)
    for fmt in ("geojson", "obj"):
        driver.find_element(By.CSS_SELECTOR, f"#sketch-0 button[data-format={fmt}]").click()
    t0 = time.monotonic()
    while len([p for p in tmp_path.iterdir() if p.suffix in (".geojson", ".obj")]) < 2:
        assert time.monotonic() - t0 < 60, list(tmp_path.iterdir())
        time.sleep(0.1)
    time.sleep(0.3)
    (geo,) = tmp_path.glob("*.geojson")
    (obj,) = tmp_path.glob("*.obj")
    import json

    doc = json.loads(geo.read_text())
    assert doc["features"][0]["properties"]["area"] == pytest.approx(shape.area)
    faces = sum(line.startswith("f ") for line in obj.read_text().splitlines())
    assert faces == shape.triangulate().n_triangles


def test_wheel_zooms_and_drag_pans(driver, srv):
    from selenium.webdriver.common.action_chains import ActionChains, ScrollOrigin
    from selenium.webdriver.common.by import By

    open_page(driver, srv)
    canvas = driver.find_element(By.ID, "canvas-0-shape")
    view = lambda: driver.execute_script(  # noqa: E731
        "return Object.assign({}, window.acViewer.sketches[0].view)"
    )
    v0 = view()
    ActionChains(driver).scroll_from_origin(ScrollOrigin.from_element(canvas), 0, -300).perform()
    wait_for(driver, f"window.acViewer.sketches[0].view.scale > {v0['scale'] * 1.2}")
    v1 = view()
    ActionChains(driver).move_to_element(canvas).click_and_hold().move_by_offset(
        60, 0
    ).move_by_offset(60, 30).release().perform()
    v2 = view()
    assert v2["scale"] == v1["scale"]
    assert v2["tx"] - v1["tx"] == pytest.approx(120, abs=2)
    assert v2["ty"] - v1["ty"] == pytest.approx(30, abs=2)
    # a drag is not a click: no heat source was placed
    assert driver.execute_script("return window.acViewer.sketches[0].heatSource") is None
