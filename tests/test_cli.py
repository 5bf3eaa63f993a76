"""The command line, run as a user would (a subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac

CONTRACT_KEYS = {"alpha", "step", "strokes", "contours", "gap_segments", "area", "timings"}


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "alphacontours.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def assert_one_line_error(r: subprocess.CompletedProcess, status: int, *needles: str) -> None:
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert lines[0].startswith("alphacontours: ")
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.fixture
def sketch_json(tmp_path: Path) -> Path:
    """A small sketch: a closed circle with hatching inside, as JSON."""
    t = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    circle = np.stack([50 + 40 * np.cos(t), 50 + 40 * np.sin(t)], axis=1)
    y = np.linspace(20.0, 80.0, 31)  # densely sampled: 2-point strokes are dropped
    hatch = [np.stack([np.full_like(y, x), y], axis=1) for x in np.arange(25.0, 80.0, 6.0)]
    sk = ac.Sketch.from_polylines([circle, *hatch], closed=[True] + [False] * len(hatch))
    p = tmp_path / "circle.json"
    sk.save_json(p)
    return p


def test_version() -> None:
    r = run("--version")
    assert r.returncode == 0
    assert r.stdout.strip() == f"alphacontours {ac.__version__}"


def test_help_lists_the_commands() -> None:
    r = run("--help")
    assert r.returncode == 0
    for cmd in ("info", "shape", "demo"):
        assert cmd in r.stdout


def test_info(sketch_json: Path) -> None:
    r = run("info", sketch_json)
    assert r.returncode == 0, r.stderr
    for word in ("strokes:", "bounding box:", "preprocessed:", "automatic alpha:", "time:"):
        assert word in r.stdout


def test_info_json(sketch_json: Path) -> None:
    r = run("info", sketch_json, "--json", "--step", "2")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["strokes"] == 11 and info["closed_strokes"] == 1
    assert info["raw_samples"] == 120 + 31 * 10
    assert info["samples"] >= info["curves"] > 0
    assert info["step"] == 2.0
    assert len(info["bbox"]) == 4 and info["time"] >= 0


@pytest.mark.shared
def test_info_on_a_corpus_svg(shared: Path) -> None:
    r = run("info", shared / "sketches/alphacontours-paper/Letter_A.svg", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["strokes"] > 0


def test_shape_json_has_the_contract_keys(sketch_json: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.json"
    r = run("shape", sketch_json, "--alpha", "8", "-o", out)
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert set(d) == CONTRACT_KEYS
    assert d["alpha"] == 8.0 and d["step"] > 0
    assert "total" in d["timings"]
    assert d["contours"] and all(c["kind"] in ("exterior", "interior") for c in d["contours"])
    assert all(len(p) == 2 for c in d["contours"] for p in c["points"])
    assert all(np.shape(g) == (2, 2) for g in d["gap_segments"])
    assert d["area"] > 0
    assert str(out) in r.stdout


@pytest.mark.parametrize("suffix", [".svg", ".png", ".geojson"])
def test_shape_other_formats(sketch_json: Path, tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"x{suffix}"
    r = run("shape", sketch_json, "--alpha", "auto", "--step", "2", "-o", out)
    assert r.returncode == 0, r.stderr
    data = out.read_bytes()
    if suffix == ".png":
        assert data.startswith(b"\x89PNG\r\n\x1a\n")
    elif suffix == ".svg":
        assert b"<svg" in data and b'fill-rule="evenodd"' in data
    else:
        assert json.loads(data)["features"][0]["geometry"]["type"] == "MultiPolygon"


@pytest.mark.shared
def test_shape_on_a_corpus_file(shared: Path, tmp_path: Path) -> None:
    out = tmp_path / "letter.json"
    r = run(
        "shape", shared / "sketches/alphacontours-paper/Letter_A_curves.m", "--step", "4", "-o", out
    )
    assert r.returncode == 0, r.stderr
    assert set(json.loads(out.read_text())) == CONTRACT_KEYS


def test_shape_options_reach_the_pipeline(tmp_path: Path) -> None:
    """--corner-angle and --ball-geometry give what the library gives with those options."""
    sq = [[0.0, 0.0], [60.0, 0.0], [60.0, 60.0], [0.0, 60.0], [0.0, 0.0]]
    # a square drawn as one polyline with rounded corners (the corner rule keeps them)
    pts = []
    for (x0, y0), (x1, y1) in zip(sq[:-1], sq[1:]):
        pts += [[x0 + (x1 - x0) * t, y0 + (y1 - y0) * t] for t in np.linspace(0.05, 0.95, 10)]
    sk = ac.Sketch.from_polylines([np.array(pts + pts[:1])])
    src = tmp_path / "square.json"
    sk.save_json(src)
    for flags, kw in (
        ([], {}),
        (
            ["--corner-angle", "off", "--ball-geometry", "samples"],
            {"corner_angle": False, "ball_geometry": "samples"},
        ),
        (["--corner-angle", "40"], {"corner_angle": 40.0}),
    ):
        out = tmp_path / "o.json"
        r = run("shape", src, *flags, "-o", out)
        assert r.returncode == 0, r.stderr
        assert json.loads(out.read_text())["area"] == pytest.approx(
            ac.alpha_contours(sk, **kw).area, rel=1e-12
        ), flags
    off = json.loads(out.read_text())["area"]
    r = run("shape", src, "--corner-angle", "off", "-o", out)
    assert json.loads(out.read_text())["area"] != off  # the option changes the shape here
    r = run("shape", src, "--corner-angle", "200", "-o", out)
    assert r.returncode == 2 and "corner-angle" in r.stderr


def test_demo(tmp_path: Path) -> None:
    r = run("demo", "-o", tmp_path / "demo")
    assert r.returncode == 0, r.stderr
    png, svg = tmp_path / "demo/demo_shape.png", tmp_path / "demo/demo_shape.svg"
    assert png.read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in svg.read_bytes()
    assert b'<path id="shape"' in svg.read_bytes()  # the filled shape, not only the strokes
    assert str(png) in r.stdout and str(svg) in r.stdout


# -- bad input: exit 2, one line on stderr, no traceback ---------------------------------------


def test_missing_sketch(tmp_path: Path) -> None:
    p = tmp_path / "nope.svg"
    assert_one_line_error(run("shape", p, "-o", tmp_path / "x.json"), 2, str(p), "no such file")


def test_malformed_svg(tmp_path: Path) -> None:
    p = tmp_path / "bad.svg"
    p.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 1 1"')
    assert_one_line_error(run("shape", p, "-o", tmp_path / "x.json"), 2, str(p))
    assert_one_line_error(run("info", p), 2, str(p))


def test_nan_coordinates(tmp_path: Path) -> None:
    p = tmp_path / "nan.json"
    p.write_text("[[[0, 0], [NaN, 1], [2, 2]]]")
    assert_one_line_error(run("info", p), 2, str(p), "non-finite")


def test_unknown_sketch_suffix(tmp_path: Path) -> None:
    p = tmp_path / "sketch.txt"
    p.write_text("0 0 1 1")
    assert_one_line_error(run("info", p), 2, str(p), "unknown sketch format")


def test_unknown_output_suffix(sketch_json: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.txt"
    assert_one_line_error(
        run("shape", sketch_json, "-o", out), 2, str(out), "unknown output format"
    )


def test_unwritable_output(sketch_json: Path, tmp_path: Path) -> None:
    # missing output folders are created (every command does so)
    out = tmp_path / "no/such/dir/x.json"
    r = run("shape", sketch_json, "--alpha", "8", "-o", out)
    assert r.returncode == 0, r.stderr
    assert out.is_file()
    # a folder that cannot be made (a file is in the way) is refused
    (tmp_path / "file").write_text("x")
    r = run("shape", sketch_json, "--alpha", "8", "-o", tmp_path / "file/x.json")
    assert_one_line_error(r, 2, "file")


@pytest.mark.parametrize("alpha", ["-3", "zero", "nan", "inf", "0"])
def test_bad_alpha(sketch_json: Path, tmp_path: Path, alpha: str) -> None:
    r = run("shape", sketch_json, "--alpha", alpha, "-o", tmp_path / "x.json")
    assert_one_line_error(r, 2, "--alpha", alpha)


def test_bad_step(sketch_json: Path, tmp_path: Path) -> None:
    assert_one_line_error(run("info", sketch_json, "--step", "-1"), 2, "--step")


@pytest.mark.parametrize(
    "args",
    [[], ["shape"], ["shape", "x.svg"], ["frobnicate"], ["info", "a.svg", "--bogus"]],
    ids=["nothing", "no-sketch", "no-output", "unknown-command", "unknown-option"],
)
def test_usage_errors(args: list[str]) -> None:
    assert_one_line_error(run(*args), 2, "alphacontours: error:")
