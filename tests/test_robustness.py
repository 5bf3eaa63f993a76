"""Robustness: bad files, degenerate geometry, panics and Ctrl-C.

The contract (issue "never crash, hang, or return a silently wrong shape"):

- a bad file raises one :class:`SketchError` naming the file and the problem; the CLI exits
  with status 2 and one line on stderr;
- degenerate geometry gives a valid shape (``shape.validate()`` passes) or a clear error;
- a Rust panic is an :class:`AlphaContoursError` with its stage, the process lives on;
- SIGINT stops a long computation within a few seconds.

``tests/test_io.py`` and ``tests/test_cli.py`` cover the first bad-file cases; this file
extends them (empty and truncated files, fills only, unknown elements, absurd transforms,
binary garbage, huge files, broken .scap / .m / JSON / NPZ structure).
"""

from __future__ import annotations

import gzip
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import AlphaContoursError, SketchError, _core
from alphacontours.cli import main as cli_main

NS = 'xmlns="http://www.w3.org/2000/svg"'
GOOD_SVG = (
    f'<svg {NS}><path d="M0 0 L10 0 L10 10 C 12 14 4 14 0 10" stroke="black" fill="none"/></svg>'
)

#: Bugs found by these tests, not fixed yet (see the robustness report): the tests pass
#: once the fix lands, and then this marker must go (strict).


def _write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content, encoding="utf-8")
    return p


def assert_clear_error(path: Path, *needles: str) -> SketchError:
    """``ac.load(path)`` raises one SketchError whose message names the file (first) and
    contains every needle (case-insensitive)."""
    with pytest.raises(SketchError) as info:
        ac.load(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    assert "\n" not in msg.strip(), msg
    for n in needles:
        assert n.lower() in msg.lower(), (n, msg)
    return info.value


def cli_error(capsys, *args: str) -> str:
    """Run the CLI in-process; expect exit status 2 and one stderr line; return it."""
    with pytest.raises(SystemExit) as info:
        cli_main([*map(str, args)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("alphacontours: error: "), err
    return lines[0]


# =========================================================================================
# Bad files
# =========================================================================================

# name -> (file name, content, words the message must contain)
BAD_FILES: dict[str, tuple[str, str | bytes, tuple[str, ...]]] = {
    # empty and blank files, every format
    "empty-svg": ("e.svg", b"", ("xml",)),
    "blank-svg": ("b.svg", b" \n\t\n", ("xml",)),
    "empty-scap": ("e.scap", b"", ("empty",)),
    "blank-scap": ("b.scap", b"\n\n  \n", ("empty",)),
    "empty-m": ("e.m", b"", ("boundaryCurve",)),
    "empty-curves-m": ("e_curves.m", b"", ("nCurves",)),
    "empty-json": ("e.json", b"", ("json",)),
    "empty-npz": ("e.npz", b"", ("npz",)),
    # truncated or malformed XML
    "truncated-in-tag": ("t1.svg", GOOD_SVG[:9], ("xml",)),
    "truncated-in-attribute": ("t2.svg", GOOD_SVG[:60], ("xml",)),
    "truncated-before-close": ("t3.svg", GOOD_SVG[:-6], ("xml",)),
    "mismatched-tags": (
        "mm.svg",
        f"<svg {NS}><g><path d='M0 0 L1 1' stroke='black'/></svg></g>",
        ("xml",),
    ),
    "two-roots": ("two.svg", f"<svg {NS}></svg><svg {NS}></svg>", ("xml",)),
    "nul-byte": ("nul.svg", GOOD_SVG[:30] + "\0" + GOOD_SVG[30:], ("xml",)),
    "undefined-entity": ("ent.svg", f"<svg {NS}>&nope;</svg>", ("xml",)),
    "entity-loop": (
        "loop.svg",
        '<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "&b;"><!ENTITY b "&a;">]>'
        f"<svg {NS}><desc>&a;</desc></svg>",
        ("xml",),
    ),
    "billion-laughs": (
        "lol.svg",
        '<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa">'
        + "".join(
            f'<!ENTITY a{i + 1} "' + f"&a{'' if i == 0 else i};" * 10 + '">' for i in range(9)
        )
        + f"]><svg {NS}><desc>&a9;</desc></svg>",
        ("xml",),
    ),
    "not-svg-root": ("html.svg", "<html><body><svg/></body></html>", ("<html>",)),
    # nothing to draw
    "only-fills": (
        "fills.svg",
        f'<svg {NS}><path d="M0 0 L10 0 L10 10 Z" fill="red"/><rect width="5" height="5"/>'
        '<circle cx="3" cy="3" r="2" fill="blue" stroke="none"/></svg>',
        ("no strokes", "3 shape element(s) has a stroke paint"),
    ),
    "zero-stroke-width": (
        "w0.svg",
        f'<svg {NS}><path d="M0 0 L10 0" stroke="black" stroke-width="0"/></svg>',
        ("no strokes",),
    ),
    "hidden-only": (
        "hidden.svg",
        f'<svg {NS}><g display="none"><path d="M0 0 L1 1" stroke="black"/></g>'
        '<defs><path id="p" d="M0 0 L1 1" stroke="black"/></defs></svg>',
        ("no strokes",),
    ),
    "unknown-elements-only": (
        "unk.svg",
        f'<svg {NS} xmlns:x="urn:x"><foo a="1"><bar/></foo><x:path d="M0 0 L1 1" '
        'stroke="black"/><text x="1" y="1" stroke="black">hi</text></svg>',
        ("no strokes",),
    ),
    "lone-movetos": (
        "mv.svg",
        f'<svg {NS}><path d="M0 0 M5 5 M 7 7" stroke="black"/></svg>',
        ("no strokes",),
    ),
    # absurd transforms: the only stroke is dropped or explodes
    "transform-scale-0": (
        "s0.svg",
        f'<svg {NS}><path d="M0 0 L5 5" stroke="black" transform="scale(0)"/></svg>',
        ("no strokes", "1 stroked element(s) were all dropped", "scale(0)"),
    ),
    "transform-matrix-0": (
        "m0.svg",
        f'<svg {NS}><path d="M0 0 L5 5" stroke="black" transform="matrix(0 0 0 0 0 0)"/></svg>',
        ("no strokes",),
    ),
    "transform-overflow": (
        "ov.svg",
        f'<svg {NS}><path d="M0 0 C1 1 2 2 3 0" stroke="black" '
        'transform="scale(1e38) scale(1e38)"/></svg>',
        ("svg",),
    ),
    "transform-huge-finite": (
        "huge.svg",
        f'<svg {NS}><path d="M0 0 C1 1 2 2 3 0" stroke="black" transform="scale(1e30)"/></svg>',
        ("too large",),
    ),
    "group-scale-0": (
        "g0.svg",
        f'<svg {NS}><g transform="scale(0)"><path d="M0 0 L5 5" stroke="black"/></g></svg>',
        ("no strokes",),
    ),
    "zero-viewbox": (
        "vb.svg",
        f'<svg {NS} viewBox="0 0 0 0" width="0"><path d="M0 0 L1 1" stroke="black"/></svg>',
        ("svg",),
    ),
    # binary garbage
    "garbage-svg": ("g.svg", bytes(range(256)) * 8, ("utf-8",)),
    "garbage-scap": ("g.scap", bytes(range(256)) * 8, ("utf-8",)),
    "garbage-m": ("g.m", bytes(range(256)) * 8, ("utf-8",)),
    "garbage-curves-m": ("g_curves.m", bytes(range(256)) * 8, ("utf-8",)),
    "garbage-json": ("g.json", bytes(range(256)) * 8, ("utf-8",)),
    "png-as-svg": ("png.svg", b"\x89PNG\r\n\x1a\n" + bytes(64), ("utf-8",)),
    "gzip-as-svg": ("gz.svg", gzip.compress(GOOD_SVG.encode()), ("gzip",)),
    # UTF-16 and declared encodings are accepted (test_hardening.py); undeclared
    # ISO-8859-1 text is not UTF-8
    "latin1-svg": ("l1.svg", GOOD_SVG.replace("<path", "<!-- caf\xe9 --><path").encode("latin-1"),
                   ("utf-8",)),
    "ascii-garbage-svg": ("ag.svg", "%PDF-1.4 1 0 obj << /Type /Catalog >> endobj", ("xml",)),
    # .scap structure
    "scap-missing-open-brace": (
        "no-open.scap",
        "#10 10\n#0 0\n1 1 0\n2 2 0\n}\n",
        ("line 3", "outside"),
    ),
    "scap-missing-close-brace": (
        "no-close.scap",
        "#10 10\n{\n#0 0\n1 1 0\n2 2 0\n",
        ("missing '}'",),
    ),
    "scap-missing-close-between": (
        "between.scap",
        "#10 10\n{\n#0 0\n1 1 0\n{\n#1 0\n1 1 0\n}\n",
        ("line 5", "missing '}'"),
    ),
    "scap-extra-close-brace": (
        "extra.scap",
        "#10 10\n{\n#0 0\n1 1 0\n2 2 0\n}\n}\n",
        ("line 7", "'}'"),
    ),
    "scap-no-header": ("nohead.scap", "{\n#0 0\n1 1 0\n}\n", ("line 1", "header")),
    "scap-no-blocks": ("noblock.scap", "#10 10\n@1\n", ("no strokes",)),
    "scap-non-numeric-x": ("x.scap", "#10 10\n{\n#0 0\n1 1 0\nabc 2 0\n}\n", ("line 5", "abc")),
    "scap-non-numeric-pressure": (
        "p.scap",
        "#10 10\n{\n#0 0\n1 1 0\n2 2 zz\n}\n",
        ("line 5", "zz"),
    ),
    "scap-non-numeric-cluster": ("c.scap", "#10 10\n{\n#0 x\n1 1 0\n2 2 0\n}\n", ("line 3", "'x'")),
    "scap-non-numeric-header": ("h.scap", "#ten 10\n{\n#0 0\n1 1 0\n}\n", ("line 1", "ten")),
    "scap-non-numeric-thickness": ("t.scap", "#10 10\n@thick\n{\n#0 0\n1 1 0\n}\n", ("line 2",)),
    "scap-infinite": ("inf.scap", "#10 10\n{\n#0 0\n1 1 0\n2 1e400 0\n}\n", ("line 5", "finite")),
    "scap-too-many-fields": ("f.scap", "#10 10\n{\n#0 0\n1 1 0 4 5\n}\n", ("line 4", "field")),
    # .m / _curves.m structure
    "m-unbalanced-bracket": (
        "u.m",
        "boundaryCurve{1} = [0, 0; 10, 0; 10, 10; \nopenCurve = [true];\n",
        ("line",),
    ),
    "m-non-numeric": ("n.m", "boundaryCurve{1} = [0, 0; 10, x; 10, 10; ];\n", ("line 1", "'x'")),
    "m-opencurve-count": (
        "oc.m",
        "boundaryCurve{1} = [0, 0; 10, 0; 10, 10; ];\nopenCurve = [true false];\n",
        ("openCurve",),
    ),
    "curves-m-missing-curve": ("mc_curves.m", "nCurves\n2\ncurve1\n3\n0 0 5 0 5 5\n", ("curve2",)),
    "curves-m-short-row": ("sr_curves.m", "nCurves\n1\ncurve1\n3\n0 0 5 0 5\n", ("curve1",)),
    "curves-m-bad-count": ("bc_curves.m", "nCurves\n1\ncurve1\nabc\n0 0 5 0 5 5\n", ("abc",)),
    # JSON / NPZ beyond test_io
    "json-inf": ("inf.json", "[[[0, 0], [1e400, 1]]]", ("non-finite",)),
    # (a JSON file with a UTF-8 byte-order mark is accepted: test_hardening.py)
    "npz-zip-without-arrays": ("z.npz", b"", ("expected arrays",)),  # content made below
}


def _bad_file(tmp_path: Path, case: str) -> tuple[Path, tuple[str, ...]]:
    name, content, needles = BAD_FILES[case]
    if case == "npz-zip-without-arrays":
        p = tmp_path / name
        with zipfile.ZipFile(p, "w") as z:
            z.writestr("readme.txt", "not an array")
        return p, needles
    return _write(tmp_path, name, content), needles


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file_is_one_clear_sketch_error(tmp_path: Path, case: str) -> None:
    p, needles = _bad_file(tmp_path, case)
    e = assert_clear_error(p, *needles)
    assert isinstance(e, ValueError)


# These make the Python readers raise something other than SketchError (found by these
# tests; fixes proposed in the report: io._read_json / io._read_npz / Sketch.__init__).
PY_BAD_FILES = {
    "npy-named-npz": "npz",
    "json-nested-too-deeply": "deep",
    "json-cluster-not-int": "cluster",
    "json-cluster-none": "cluster",
    "json-cluster-infinite": "cluster",
    "json-coordinate-int-overflow": "stroke 0",
    "npz-clusters-strings": "cluster",
    "npz-closed-2d": "closed",
    "npz-complex": "stroke 0",
}


def _py_bad_file(tmp_path: Path, case: str) -> Path:
    if case == "npy-named-npz":
        p = tmp_path / "a.npz"
        with open(p, "wb") as f:
            np.save(f, np.zeros((3, 2)))
        return p
    if case == "json-nested-too-deeply":
        return _write(tmp_path, "deep.json", "[" * 100_000 + "]" * 100_000)
    if case == "json-cluster-not-int":
        doc = {"strokes": [[[0, 0], [1, 1]]], "clusters": ["a"]}
        return _write(tmp_path, "c.json", json.dumps(doc))
    if case == "json-cluster-none":
        doc = {"strokes": [{"points": [[0, 0], [1, 1]], "cluster": None}]}
        return _write(tmp_path, "c.json", json.dumps(doc))
    if case == "json-cluster-infinite":
        return _write(
            tmp_path, "c.json", '{"strokes": [{"points": [[0, 0], [1, 1]], "cluster": 1e400}]}'
        )
    if case == "json-coordinate-int-overflow":
        return _write(tmp_path, "o.json", json.dumps([[[0, 0], [10**400, 1]]]))
    p = tmp_path / "bad.npz"
    if case == "npz-clusters-strings":
        np.savez(p, stroke_0=np.zeros((2, 2)), clusters=np.array(["a"]))
    elif case == "npz-closed-2d":
        np.savez(p, stroke_0=np.zeros((2, 2)), closed=np.zeros((2, 2), bool))
    elif case == "npz-complex":
        np.savez(p, stroke_0=np.array([[0, 0], [1, 1j]]))
    return p


@pytest.mark.parametrize("case", sorted(PY_BAD_FILES))
def test_python_readers_raise_sketch_errors(tmp_path: Path, case: str) -> None:
    assert_clear_error(_py_bad_file(tmp_path, case), PY_BAD_FILES[case])


def test_blank_npz_message_is_not_about_pickles(tmp_path: Path) -> None:
    p = _write(tmp_path, "blank.npz", b" \n")
    e = assert_clear_error(p, "npz")
    assert "pickle" not in str(e), f"misleading message: {e}"


@pytest.mark.parametrize(
    "case",
    [
        "empty-svg",
        "truncated-in-attribute",
        "only-fills",
        "transform-scale-0",
        "garbage-svg",
        "gzip-as-svg",
        "scap-missing-close-brace",
        "scap-non-numeric-x",
        "m-non-numeric",
        "curves-m-short-row",
        "empty-npz",
    ],
)
def test_cli_bad_file_exit_2_one_line(tmp_path: Path, capsys, case: str) -> None:
    p, _ = _bad_file(tmp_path, case)
    line = cli_error(capsys, "info", p)
    assert str(p) in line
    line = cli_error(capsys, "shape", p, "-o", tmp_path / "out.json")
    assert str(p) in line
    assert not (tmp_path / "out.json").exists()


@pytest.mark.parametrize(
    "case", ["npy-named-npz", "json-cluster-not-int", "json-nested-too-deeply"]
)
def test_cli_python_reader_bugs_exit_2(tmp_path: Path, capsys, case: str) -> None:
    p = _py_bad_file(tmp_path, case)
    with pytest.raises(SystemExit) as info:
        cli_main(["info", str(p)])
    capsys.readouterr()
    assert info.value.code == 2


def test_cli_garbage_in_a_subprocess(tmp_path: Path) -> None:
    """Binary garbage through the real command: exit 2, one line, no traceback."""
    p = _write(tmp_path, "noise.svg", bytes((i * 7919) % 251 for i in range(20_000)))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "alphacontours.cli",
            "shape",
            str(p),
            "-o",
            str(tmp_path / "o.json"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.splitlines()) == 1 and str(p) in r.stderr, r.stderr


# -- files that are odd but fine ------------------------------------------------------------


def test_unknown_elements_are_ignored(tmp_path: Path) -> None:
    p = _write(
        tmp_path,
        "unk.svg",
        f'<svg {NS} xmlns:x="urn:x"><foo a="1"><bar/></foo><x:thing/><text x="1" y="1" '
        'stroke="black">hi</text><image href="x.png" width="5" height="5"/>'
        '<metadata><rdf/></metadata><path d="M0 0 L1 1" stroke="black"/></svg>',
    )
    sk = ac.load(p)
    assert sk.n_strokes == 1
    np.testing.assert_allclose(sk.strokes[0], [[0, 0], [1, 1]])


@pytest.mark.parametrize(
    "tr", ["scale(NaN)", "rotate(NaN)", "scale(inf)", "translate(nan)", "bogus(1)"]
)
def test_unparsable_transform_is_ignored_as_svg_says(tmp_path: Path, tr: str) -> None:
    p = _write(
        tmp_path, "t.svg", f'<svg {NS}><path d="M0 0 L3 0" stroke="black" transform="{tr}"/></svg>'
    )
    sk = ac.load(p)
    assert np.isfinite(sk.strokes[0]).all()
    np.testing.assert_allclose(sk.strokes[0], [[0, 0], [3, 0]])


def test_degenerate_transform_drops_only_that_element(tmp_path: Path) -> None:
    p = _write(
        tmp_path,
        "t.svg",
        f'<svg {NS}><path d="M0 0 L5 5" stroke="black" transform="scale(0)"/>'
        '<path d="M0 0 L5 0" stroke="black" transform="matrix(0 0 0 0 0 0)"/>'
        '<path d="M1 1 L2 2" stroke="black"/></svg>',
    )
    sk = ac.load(p)
    assert sk.n_strokes == 1
    np.testing.assert_allclose(sk.strokes[0], [[1, 1], [2, 2]])


def test_coordinates_at_the_f32_limit_load_finite(tmp_path: Path) -> None:
    p = _write(
        tmp_path, "big.svg", f'<svg {NS}><path d="M0 0 L1e38 1 L1 1e38" stroke="black"/></svg>'
    )
    sk = ac.load(p)
    assert np.isfinite(sk.strokes[0]).all() and sk.bbox[2] > 1e37


def test_deeply_nested_groups(tmp_path: Path) -> None:
    for depth in (200, 1000, 5000):
        svg = (
            f"<svg {NS}>"
            + "<g>" * depth
            + '<path d="M0 0 L1 1" stroke="black"/>'
            + "</g>" * depth
            + "</svg>"
        )
        p = _write(tmp_path, f"deep{depth}.svg", svg)
        if depth <= 1000:
            sk = ac.load(p)
            assert sk.n_strokes == 1 and sk.strokes[0].tolist() == [[0.0, 0.0], [1.0, 1.0]]
        else:  # beyond the XML parser's nesting limit: one clear error
            assert_clear_error(p, "cannot interpret SVG")


def test_use_explosion_is_bounded(tmp_path: Path) -> None:
    """A `<use>` doubling chain (2^30 copies) fails fast instead of exhausting memory."""
    defs = "".join(
        f'<g id="p{i + 1}"><use href="#p{i}"/><use href="#p{i}"/></g>' for i in range(30)
    )
    p = _write(
        tmp_path,
        "bomb.svg",
        f'<svg {NS}><defs><path id="p0" d="M0 0 L1 1" stroke="black"/>{defs}</defs>'
        '<use href="#p30"/></svg>',
    )
    assert_clear_error(p, "cannot interpret SVG")


def test_self_referencing_use(tmp_path: Path) -> None:
    p = _write(
        tmp_path,
        "cycle.svg",
        f'<svg {NS}><g id="a"><use href="#b"/><path d="M0 0 L1 1" stroke="black"/></g>'
        '<g id="b"><use href="#a"/></g></svg>',
    )
    assert_clear_error(p, "cannot interpret SVG")


def test_huge_scap_file_loads_in_bounded_time(tmp_path: Path) -> None:
    """~6 MB, 300 000 samples."""
    rows = "\n".join(f"{i * 0.01:.3f}\t{(i % 997) * 0.1:.3f}\t0.5" for i in range(3000))
    blocks = "".join(f"{{\n#{k} {k % 5}\n{rows}\n}}\n" for k in range(100))
    p = _write(tmp_path, "huge.scap", f"#1000 1000\n@1\n{blocks}")
    assert p.stat().st_size > 5_000_000
    sk = ac.load(p)
    assert sk.n_strokes == 100 and sk.n_samples == 300_000
    assert sk.bbox == pytest.approx((0.0, 0.0, 29.99, 99.6))


def test_huge_svg_file_loads_in_bounded_time(tmp_path: Path) -> None:
    """~5 MB of path data in one element."""
    d = "M0 0 " + " ".join(f"L{i * 0.01:.2f} {(i * 37) % 1000 * 0.1:.1f}" for i in range(400_000))
    p = _write(tmp_path, "huge.svg", f'<svg {NS}><path d="{d}" stroke="black" fill="none"/></svg>')
    assert p.stat().st_size > 5_000_000
    sk = ac.load(p)
    assert sk.n_strokes == 1 and sk.n_samples == 400_000


def test_string_readers_never_crash_on_odd_text() -> None:
    for text in [
        "",
        "\0",
        "\ufeff",
        "<",
        "<svg",
        "<?xml?>",
        "{",
        "}",
        "#",
        "#1 1\n{\n#0\n",
        "\ud7ff" * 10,
    ]:
        for read in (_core.read_svg_str, _core.read_scap_str):
            with pytest.raises(SketchError, match=r"^odd: "):
                read(text, "odd")


# =========================================================================================
# Degenerate geometry
# =========================================================================================


def shape_of(strokes, **kw) -> ac.SketchShape:
    """The shape (must be valid) of a list of polylines."""
    s = ac.alpha_contours([np.asarray(p, dtype=float) for p in strokes], **kw)
    s.validate()
    assert math.isfinite(s.area) and s.area > 0 and s.contours
    assert all(c.kind in ("exterior", "interior") for c in s.contours)
    return s


def line(a, b, n=10) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return (1 - t) * np.asarray(a, float) + t * np.asarray(b, float)


def circle(c=(0.0, 0.0), r=10.0, n=120, closed=True) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=not closed)
    p = np.stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)], axis=1)
    return np.vstack([p, p[:1]]) if closed else p


SQUARE = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], float)


def kinds(s: ac.SketchShape) -> tuple[int, int]:
    return len(s.exteriors), len(s.interiors)


def test_unusable_geometry_is_a_sketch_error() -> None:
    for strokes in ([[[1, 1]]], [[[1, 1], [1, 1], [1, 1]]], [[[2, 2]], [[3, 3], [3, 3]]]):
        with pytest.raises(SketchError):
            ac.alpha_contours(strokes)
    with pytest.raises(SketchError):
        ac.alpha_contours([])
    with pytest.raises(SketchError, match="non-finite"):
        ac.alpha_contours([[[0, 0], [np.nan, 1]]])


@pytest.mark.parametrize(
    "kw",
    [
        {"alpha": 0},
        {"alpha": -1},
        {"alpha": np.nan},
        {"alpha": np.inf},
        {"alpha": "big"},
        {"step": 0},
        {"step": -2},
        {"step": np.nan},
        {"step_frac": 0},
        {"manifold_eps": -1},
        {"manifold_eps": np.nan},
        {"gap_rule": "x"},
        {"ball_distance": "x"},
        {"gap_targets": "x"},
        {"merge_tol": np.nan},
    ],
    ids=lambda kw: "-".join(f"{k}={v}" for k, v in kw.items()),
)
def test_bad_options_are_sketch_errors(kw) -> None:
    with pytest.raises(SketchError):
        ac.alpha_contours([SQUARE], **kw)


@pytest.mark.parametrize(
    "kw",
    [
        {"step_frac": 1e300},
        {"manifold_eps": 1e300},
        {"manifold_eps": 0.0},
        {"merge_tol": 1e300},
        {"merge_tol": -1},
    ],
    ids=lambda kw: "-".join(f"{k}={v}" for k, v in kw.items()),
)
def test_extreme_options_give_a_valid_shape(kw) -> None:
    s = shape_of([SQUARE, line([2, 2], [8, 8])], alpha=3.0, **kw)
    assert kinds(s) == (1, 0)
    if "step_frac" in kw:  # a step beyond the sketch: the square's corners only
        assert 0 < s.area <= 100.0 * (1 + 1e-9)
    else:  # the square is filled (its sides are samples, the gaps < alpha)
        assert s.area == pytest.approx(100.0, rel=1e-6)


def test_duplicate_and_coincident_strokes() -> None:
    one = shape_of([SQUARE], alpha=3.0, step=0.5)
    two = shape_of([SQUARE, SQUARE.copy()], alpha=3.0, step=0.5)
    three = shape_of([SQUARE, SQUARE[::-1].copy(), SQUARE.copy()], alpha=3.0, step=0.5)
    assert kinds(one) == kinds(two) == kinds(three)
    assert two.area == pytest.approx(one.area, rel=1e-6)
    assert three.area == pytest.approx(one.area, rel=1e-6)
    shape_of([line([0, 0], [10, 5])] * 4, alpha=2.0)
    shape_of([circle(), circle()], alpha=2.0)
    shape_of([SQUARE, SQUARE.copy()])  # automatic alpha


def test_stroke_retraced_back_and_forth() -> None:
    """A stroke drawn back and forth over the same segment 30 times (overdrawn lines are
    common in sketches): every sharp-angle piece coincides with all the others."""
    zigzag = np.array([[11.0, 1.0], [9.0, 12.0]] * 15)
    s = shape_of([zigzag], alpha=3.0)
    assert any("exact repeats" in w for w in s.warnings), s.warnings
    assert len(s.strokes) < 29 // 2  # the 29 passes collapse (one per direction and end)
    assert kinds(s) == (1, 0)
    assert s.area < 0.01  # a sliver around the segment: a line has no area
    assert s.contains([10.0, 6.5])


def test_zero_length_strokes_are_dropped_with_a_warning() -> None:
    s = shape_of([[[3, 3], [3, 3]], line([0, 0], [10, 0]), [[7, 7]]], alpha=2.0, step=0.5)
    assert s.warnings
    shape_of([[[0, 0], [0, 0], [5, 0], [5, 0], [5, 5]]], alpha=2.0, step=0.5)


@pytest.mark.parametrize("alpha", [None, 0.5, 3.0, 100.0])
def test_all_strokes_collinear(alpha) -> None:
    s = shape_of(
        [line([0, 0], [10, 0]), line([12, 0], [20, 0]), line([25, 0], [30, 0])], alpha=alpha
    )
    assert s.area < 1.0  # slivers only: a straight sketch has no area
    shape_of([line([0, 0], [7, 7]), line([9, 9], [20, 20])], alpha=alpha)


def test_overlapping_collinear_segments() -> None:
    for strokes in (
        [[[0, 0], [10, 0]], [[5, 0], [15, 0]]],  # partial overlap
        [line([0, 0], [10, 0]), line([2, 0], [8, 0], 3)],  # containment
        [[[0, 0], [10, 0]], [[10, 0], [20, 0]]],  # end to end
        [[[10, 0], [0, 0]], [[3, 0], [13, 0]]],  # opposite directions
        [SQUARE, [[-5, 0], [15, 0]]],  # a square's side overlapped
        [SQUARE, [[0, 2], [0, 8]], [[10, -1], [10, 11]]],
    ):
        shape_of(strokes, alpha=2.0, step=0.5)


def test_t_junctions_and_endpoints_exactly_on_strokes() -> None:
    for strokes in (
        [[[-10, 0], [10, 0]], [[0.3, 0], [0.3, 10]]],  # on a segment, between samples
        [line([-10, 0], [10, 0], 20), line([0, 0], [0, 10])],  # on a sample
        [
            SQUARE,
            [[5, 0], [5, 5]],
            [[10, 5], [15, 5]],
            [[0, 2.5], [5, 2.5]],
            [[2.5, 10], [2.5, 14]],
        ],
        [[[0, 0], [10, 0]], [[0, 0], [0, 10]]],  # L
        [[[0, 0], [5, 5]], [[10, 0], [5, 5]], [[0, 10], [5, 5]], [[10, 10], [5, 5]]],  # X of 4
        [[[0, 0], [10, 0]], [[10, 0], [5, 0], [5, 5]]],  # continues backwards
    ):
        shape_of(strokes, alpha=1.5, step=0.5)


@pytest.mark.parametrize("n", [8, 40])
def test_many_strokes_through_one_point(n: int) -> None:
    t = np.pi * np.arange(n) / n
    asterisk = [[[10 * np.cos(a), 10 * np.sin(a)], [-10 * np.cos(a), -10 * np.sin(a)]] for a in t]
    s = shape_of(asterisk)
    assert kinds(s) == (1, 0) and s.contains([0.0, 0.0])
    gap = 2 * np.pi * 10 / (2 * n)  # between the ends of neighbouring strokes
    if gap < 2 * s.alpha:  # closed: the 2n-gon of the ends
        assert s.area >= 0.99 * 0.5 * 2 * n * 100 * np.sin(np.pi / n)
    else:  # open: slivers around the strokes only
        assert s.area < 1.0


@pytest.mark.parametrize("n", [8, 24])
def test_many_strokes_from_one_point(n: int) -> None:
    t = 2 * np.pi * np.arange(n) / n
    spokes = [[[0, 0], [10 * np.cos(a), 10 * np.sin(a)]] for a in t]
    s = shape_of(spokes)
    assert 2 * np.pi * 10 / n > 2 * s.alpha  # the ends are farther apart than 2 alpha
    assert kinds(s) == (1, 0) and s.contains([0.0, 0.0])
    assert s.area < 1.0  # slivers around the spokes, joined at the centre


def scene(scale: float = 1.0, offset=(0.0, 0.0)) -> list[np.ndarray]:
    """A ring cut by a cross (filled at alpha 6) and a stroke beside it."""
    parts = [
        circle(),
        line([-3, -3], [3, 3], 12),
        line([-3, 3], [2.8, -2.8], 12),
        line([15, -5], [15, 5]),
    ]
    return [p * scale + np.asarray(offset) for p in parts]


@pytest.mark.parametrize("scale", [1e-9, 1e-6, 1e6, 1e9])
def test_tiny_and_huge_coordinates(scale: float) -> None:
    base = shape_of(scene(), alpha=6.0, step=0.5)
    for off in ((0.0, 0.0), (3 * scale, -7 * scale)):
        s = shape_of(scene(scale, off), alpha=6.0 * scale, step=0.5 * scale)
        assert kinds(s) == kinds(base)
        assert s.area / scale**2 == pytest.approx(base.area, rel=1e-6)


def test_far_from_the_origin() -> None:
    s = shape_of(scene(1.0, (1e9, -1e9)), alpha=6.0, step=0.5)
    assert s.area == pytest.approx(shape_of(scene(), alpha=6.0, step=0.5).area, rel=1e-6)
    # below the resolution of the coordinates (one unit in the last place at 1e9 is
    # 1.2e-7): a clear error that says so, no panic
    for scale in (1e-4, 1e-6):
        with pytest.raises(AlphaContoursError, match="below the floating-point resolution") as e:
            shape_of(scene(scale, (1e9, 1e9)))
        assert e.value.stage == "manifold" and not isinstance(e.value, SketchError)
    with pytest.raises(SketchError, match="no stroke with at least 2 distinct points"):
        shape_of(scene(1e-9, (1e9, 1e9)))  # every stroke rounds to one point


@pytest.mark.parametrize("alpha", [0.4, 1e-3, 1e-9, 1e-300])
def test_alpha_smaller_than_the_sample_spacing_warns(alpha: float) -> None:
    s = shape_of(scene(), alpha=alpha, step=0.5)
    assert any("sample spacing" in w for w in s.warnings), s.warnings


def test_no_spacing_warning_for_a_normal_alpha() -> None:
    s = shape_of(scene(), alpha=6.0, step=0.5)
    assert not any("sample spacing" in w for w in s.warnings), s.warnings


@pytest.mark.parametrize("alpha", [50.0, 1e6, 1e300])
def test_alpha_larger_than_the_sketch(alpha: float) -> None:
    s = shape_of(scene(), alpha=alpha, step=0.5)
    assert kinds(s) == (1, 0)
    assert s.area >= 0.99 * np.pi * 100
    s = shape_of([line([0, 0], [10, 0]), line([0, 5], [10, 5])], alpha=alpha, step=0.5)
    assert s.area == pytest.approx(50.0, rel=1e-6)


def test_preprocess_false_with_degenerate_curves() -> None:
    for curves in (
        [[[0, 0], [0, 0], [1, 0], [1, 0], [2, 1]]],
        [[[0, 0], [5, 0], [0, 0], [0, 5]]],  # spike back onto itself
        [[[0, 0], [5, 5], [5, 0], [0, 5]]],  # self-crossing
        [line([0, 0], [5, 0], 5), line([0, 0], [5, 0], 7)],
    ):
        assert kinds(shape_of(curves, alpha=1.5, preprocess=False)) == (1, 0)


def test_shape_json_is_deterministic_on_degenerate_input() -> None:
    strokes = [SQUARE, SQUARE.copy(), [[5, 0], [5, 5]], [[0, 0], [10, 10]], [[0, 10], [10, 0]]]
    a, b = (json.loads(shape_of(strokes, alpha=3.0).to_json()) for _ in range(2))
    a.pop("timings"), b.pop("timings")
    assert a == b


# =========================================================================================
# Panics and Ctrl-C
# =========================================================================================


def test_panic_becomes_alpha_contours_error(capfd) -> None:
    assert hasattr(_core, "_panic_for_tests")
    with pytest.raises(AlphaContoursError) as info:
        _core._panic_for_tests("boom at the test stage")
    e = info.value
    assert not isinstance(e, SketchError)
    assert e.stage == "test"
    assert "internal error in stage 'test'" in str(e) and "boom at the test stage" in str(e)
    assert "python.rs" in str(e)  # the location of the panic
    # the hook stays silent, and the process and the library go on working
    assert "panicked" not in capfd.readouterr().err
    for _ in range(3):
        with pytest.raises(AlphaContoursError):
            _core._panic_for_tests("again")
    assert shape_of([SQUARE], alpha=20.0).area > 99


@pytest.mark.parametrize("stage", ["snap", "gaps", "arrangement", "ball", "contours"])
@pytest.mark.parametrize("helper", [False, True])
def test_panic_names_the_pipeline_stage_it_happened_in(capfd, stage: str, helper: bool) -> None:
    """A panic inside a stage of the pipeline is reported with that stage, not with the
    entry point's name (on the calling thread and on a stage's helper thread)."""
    with pytest.raises(AlphaContoursError) as info:
        _core._panic_for_tests(f"boom in {stage}", helper=helper, in_stage=stage)
    assert info.value.stage == stage
    assert f"internal error in stage '{stage}'" in str(info.value)
    # the next call starts afresh: no stale stage
    with pytest.raises(AlphaContoursError) as info:
        _core._panic_for_tests("boom")
    assert info.value.stage == "test"
    with pytest.raises(ValueError, match="in_stage"):
        _core._panic_for_tests("boom", in_stage="nowhere")
    assert "panicked" not in capfd.readouterr().err


def test_panic_on_a_helper_thread_of_the_core(capfd) -> None:
    """The stages run some loops on two threads (std::thread::scope): a panic there
    reaches the caller as "a scoped thread panicked"; the bindings report the original
    message and location, silently."""
    with pytest.raises(AlphaContoursError) as info:
        _core._panic_for_tests("boom on a helper", helper=True)
    e = info.value
    assert e.stage == "test" and not isinstance(e, SketchError)
    assert "boom on a helper" in str(e) and "python.rs" in str(e), str(e)
    assert "panicked" not in capfd.readouterr().err


def test_panic_in_another_python_thread() -> None:
    import threading

    errors = []

    def work() -> None:
        try:
            _core._panic_for_tests("in a thread")
        except AlphaContoursError as e:
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert len(errors) == 4 and all(e.stage == "test" for e in errors)


def test_cli_reports_a_panic_as_an_internal_error(tmp_path: Path) -> None:
    code = textwrap.dedent(
        """
        import sys
        import alphacontours.cli as cli
        import alphacontours.io
        from alphacontours import _core
        # the CLI imports its readers when the command runs
        alphacontours.io.load = lambda path: _core._panic_for_tests("boom")
        sys.exit(cli.main(["info", "x.svg"]))
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("alphacontours: internal error: "), r.stderr
    assert "boom" in lines[0] and "Traceback" not in r.stderr


#: Writes a ~2M-sample sketch and runs the pipeline on it (about 10 s on this 2-core
#: machine: the signal lands mid-run on a loaded machine too).
LONG_RUN = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    import alphacontours as ac
    x = np.arange(1000.0)
    strokes = [np.stack([x, 3.0 * i + 0.5 * np.sin(x / 7.0 + i)], axis=1) for i in range(2000)]
    print("start", flush=True)
    t = time.perf_counter()
    try:
        ac.alpha_contours(strokes, alpha=4.0, step=1.0)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(130)
    print("finished", time.perf_counter() - t, flush=True)
    """
)


def _default_sigint() -> None:
    # A child of a non-interactive shell's background job inherits SIGINT ignored, and
    # Python then installs no KeyboardInterrupt handler: start from the default, as a
    # terminal does.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(cmd: list[str], delay: float = 1.5) -> tuple[subprocess.CompletedProcess, float]:
    p = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint if os.name == "posix" else None,
    )
    try:
        assert p.stdout is not None
        first = p.stdout.readline()
        assert first.strip() in ("start", ""), first
        time.sleep(delay)
        t = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
        return subprocess.CompletedProcess(
            cmd, p.returncode, first + out, err
        ), time.perf_counter() - t
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_sigint_stops_a_long_alpha_contours_call() -> None:
    r, dt = _interrupt([sys.executable, "-c", LONG_RUN])
    assert "finished" not in r.stdout, "the computation ended before the signal: make it longer"
    assert r.returncode == 130 and "interrupted" in r.stdout, (r.returncode, r.stdout, r.stderr)
    assert dt < 3.0, f"SIGINT took {dt:.1f} s to take effect"


def test_sigint_stops_the_cli(tmp_path: Path) -> None:
    x = np.arange(1000.0)
    sk = ac.Sketch(
        [np.stack([x, 3.0 * i + 0.5 * np.sin(x / 7.0 + i)], axis=1) for i in range(2000)]
    )
    src = tmp_path / "big.npz"
    sk.save_npz(src)
    # "start" is printed by a wrapper once the CLI is about to run
    code = (
        "import sys; from alphacontours.cli import main; print('start', flush=True); "
        f"sys.exit(main(['shape', {str(src)!r}, '--alpha', '4', '--step', '1', '-o', "
        f"{str(tmp_path / 'o.json')!r}]))"
    )
    r, dt = _interrupt([sys.executable, "-c", code], delay=3.0)
    assert not (tmp_path / "o.json").exists(), "the computation ended before the signal"
    assert r.returncode == 130, (r.returncode, r.stderr)
    assert r.stderr.strip().splitlines()[-1] == "alphacontours: interrupted", r.stderr
    assert dt < 3.0, f"SIGINT took {dt:.1f} s to take effect"


def test_calls_after_an_interrupt_still_work() -> None:
    """The interrupted computation goes on in the background; new calls are not blocked."""
    code = LONG_RUN.replace(
        'print("interrupted", flush=True)',
        'print("interrupted", flush=True); '
        "s = ac.alpha_contours([[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]], alpha=20.0); "
        'print("after", s.area, flush=True)',
    )
    r, dt = _interrupt([sys.executable, "-c", code])
    assert "after 99" in r.stdout or "after 100" in r.stdout, (r.stdout, r.stderr)
    assert dt < 10.0


@pytest.mark.skipif(os.name != "posix", reason="signals")
def test_signal_handler_exceptions_propagate() -> None:
    """Any exception raised by a Python signal handler interrupts the call (SIGALRM)."""
    code = LONG_RUN.replace(
        'print("start", flush=True)',
        "import signal\n"
        "class Alarm(Exception): pass\n"
        "def on_alarm(*a): raise Alarm()\n"
        "signal.signal(signal.SIGALRM, on_alarm); signal.alarm(1)\n"
        'print("start", flush=True)',
    ).replace("except KeyboardInterrupt:", "except Alarm:")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 130 and "interrupted" in r.stdout, (r.stdout, r.stderr)
    assert "finished" not in r.stdout
