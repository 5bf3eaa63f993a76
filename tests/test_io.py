"""Reading sketches: every corpus file, JSON / NPZ round trips, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import SketchError, _core
from alphacontours.demo import DEMO_SVG, demo_strokes
from conftest import corpus_params


def _check_sketch(sk: ac.Sketch) -> None:
    assert sk.n_strokes > 0
    assert len(sk.closed) == len(sk.clusters) == sk.n_strokes
    for s in sk.strokes:
        assert s.dtype == np.float64 and s.ndim == 2 and s.shape[1] == 2
        assert np.isfinite(s).all()
    assert sk.n_samples == sum(len(s) for s in sk.strokes)


# -- the corpus ---------------------------------------------------------------------------


@pytest.mark.parametrize("path", corpus_params())
def test_every_corpus_file_loads(path: Path) -> None:
    sk = ac.load(path)
    _check_sketch(sk)
    assert sk.source == str(path)
    x0, y0, x1, y1 = sk.bbox
    assert x1 > x0 and y1 > y0


@pytest.mark.shared
def test_scap_files_carry_cluster_ids(shared: Path) -> None:
    sk = ac.load(shared / "sketches/alphacontours-paper/Koala_SA_cluster.scap")
    assert max(sk.clusters) >= 0


@pytest.mark.shared
def test_svg_and_its_m_export_agree_roughly(shared: Path) -> None:
    svg = ac.load(shared / "sketches/alphacontours-paper/Letter_A.svg")
    m = ac.load(shared / "sketches/alphacontours-paper/Letter_A.m")
    a, b = np.array(svg.bbox), np.array(m.bbox)
    assert np.allclose(a, b, atol=0.02 * svg.bbox_diagonal)


def test_bundled_demo_svg_matches_the_generator() -> None:
    sk = ac.load(DEMO_SVG)
    strokes, closed = demo_strokes()
    assert sk.n_strokes == len(strokes)
    assert sk.closed == closed
    for a, b in zip(sk.strokes, strokes):
        # The reader may drop a repeated closing point; compare what both have.
        n = min(len(a), len(b))
        assert abs(len(a) - len(b)) <= 1
        assert np.abs(a[:n] - b[:n]).max() < 1e-3  # the file keeps 3 decimals


def test_string_readers_name_the_file() -> None:
    strokes, closed, clusters = _core.read_svg_str(
        '<svg xmlns="http://www.w3.org/2000/svg">'
        '<path d="M 0 0 L 10 0 L 10 5" stroke="black" fill="none"/></svg>',
        "x.svg",
    )
    assert len(strokes) == 1 and strokes[0].shape[1] == 2 and closed == [False]
    assert clusters == [-1]
    with pytest.raises(SketchError, match=r"x\.svg"):
        _core.read_svg_str("<svg", "x.svg")
    with pytest.raises(SketchError, match=r"y\.scap"):
        _core.read_scap_str("this is not a scap file {", "y.scap")


# -- JSON -----------------------------------------------------------------------------------

POLYS = [
    np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]),
    np.array([[0.0, 1.0], [2.0, 1.0]]),
    np.array([[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]]),
]


def _same(a: ac.Sketch, b: ac.Sketch) -> None:
    assert a.n_strokes == b.n_strokes
    for x, y in zip(a.strokes, b.strokes):
        np.testing.assert_array_equal(x, y)
    assert a.closed == b.closed and a.clusters == b.clusters


def test_json_round_trip(tmp_path: Path) -> None:
    sk = ac.Sketch.from_polylines(POLYS, closed=[False, False, True], clusters=[0, 0, 1])
    p = tmp_path / "s.json"
    sk.save_json(p)
    back = ac.load(p)
    _same(sk, back)
    assert back.source == str(p)


def test_json_list_of_polylines(tmp_path: Path) -> None:
    p = tmp_path / "list.json"
    p.write_text(json.dumps([s.tolist() for s in POLYS]))
    _same(ac.load(p), ac.Sketch.from_polylines(POLYS))


def test_json_stroke_objects(tmp_path: Path) -> None:
    p = tmp_path / "obj.json"
    p.write_text(
        json.dumps(
            {
                "strokes": [
                    {"points": POLYS[0].tolist(), "closed": True, "cluster": 3},
                    POLYS[1].tolist(),
                ]
            }
        )
    )
    sk = ac.load(p)
    assert sk.closed == [True, False] and sk.clusters == [3, -1]


def test_contract_json_loads_as_its_strokes(tmp_path: Path, square_with_hole) -> None:
    p = tmp_path / "shape.json"
    square_with_hole.to_json(p)
    sk = ac.load(p)
    assert sk.n_strokes == len(square_with_hole.strokes)
    for a, b in zip(sk.strokes, square_with_hole.strokes):
        np.testing.assert_array_equal(a, b)


# -- NPZ ------------------------------------------------------------------------------------


def test_npz_round_trip(tmp_path: Path) -> None:
    sk = ac.Sketch.from_polylines(POLYS, closed=[True, False, False], clusters=[2, -1, 7])
    p = tmp_path / "s.npz"
    sk.save_npz(p)
    with np.load(p) as z:
        assert set(z.files) == {"points", "offsets", "closed", "clusters"}
        assert z["offsets"].tolist() == [0, 3, 5, 8]
    _same(ac.load(p), sk)


def test_npz_stroke_arrays(tmp_path: Path) -> None:
    p = tmp_path / "k.npz"
    np.savez(p, **{f"stroke_{i}": s for i, s in enumerate(POLYS)}, closed=[False, True, False])
    sk = ac.load(p)
    _same(sk, ac.Sketch.from_polylines(POLYS, closed=[False, True, False]))


# -- bad input --------------------------------------------------------------------------------

SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'


def _write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


BAD_FILES = {
    "malformed-xml": ("bad.svg", f"<svg {SVG_NS}><path d='M 0 0 L 1 1'"),
    "svg-no-strokes": ("empty.svg", f"<svg {SVG_NS} width='10' height='10'></svg>"),
    "svg-not-xml": ("text.svg", "hello, I am not an svg"),
    "svg-nan": ("nan.svg", f"<svg {SVG_NS}><path stroke='black' d='M 0 0 L NaN 1 L 2 2'/></svg>"),
    "scap-garbage": ("bad.scap", "#1\n@ not numbers\n{\n  1 2 3\n"),
    "m-garbage": ("bad.m", "this is not the original code's matlab file\n"),
    "json-invalid": ("bad.json", "[[[0, 0], [1, 1]]"),
    "json-nan": ("nan.json", "[[[0, 0], [NaN, 1], [2, 2]]]"),
    "json-wrong-shape": ("shape.json", "[[[0, 0, 0], [1, 1, 1]]]"),
    "json-ragged": ("ragged.json", "[[[0, 0], [1]]]"),
    "json-wrong-type": ("type.json", '{"points": [[0, 0]]}'),
    "json-scalar": ("scalar.json", "3"),
    "json-no-strokes": ("none.json", "[]"),
    "npz-garbage": ("bad.npz", b"PK\x03\x04 definitely not a zip"),
    "unknown-suffix": ("sketch.txt", "0 0 1 1"),
    "no-suffix": ("sketch", "0 0 1 1"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file_raises_sketch_error_naming_it(tmp_path: Path, case: str) -> None:
    name, content = BAD_FILES[case]
    p = _write(tmp_path, name, content)
    with pytest.raises(SketchError) as info:
        ac.load(p)
    assert str(p) in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "name", ["missing.svg", "missing.scap", "missing.json", "missing.npz", "x_curves.m"]
)
def test_missing_file(tmp_path: Path, name: str) -> None:
    p = tmp_path / name
    with pytest.raises(SketchError, match="no such file") as info:
        ac.load(p)
    assert str(p) in str(info.value)


def test_directory_is_not_a_sketch(tmp_path: Path) -> None:
    d = tmp_path / "dir.svg"
    d.mkdir()
    with pytest.raises(SketchError, match=str(d)):
        ac.load(d)


@pytest.mark.parametrize(
    "arrays, problem",
    [
        ({"stroke_0": np.zeros((3, 3))}, r"expected an \(n, 2\) array, got shape \(3, 3\)"),
        ({"stroke_0": np.zeros(4)}, r"got shape \(4,\)"),
        ({"stroke_0": np.array([[0.0, np.nan], [1.0, 1.0]])}, "non-finite"),
        ({"stroke_1": np.zeros((2, 2))}, "numbered stroke_0"),
        ({"points": np.zeros((4, 2))}, "no 'offsets'"),
        ({"points": np.zeros((4, 3)), "offsets": np.array([0, 4])}, r"got shape \(4, 3\)"),
        ({"points": np.zeros((4, 2)), "offsets": np.array([0, 5])}, "offsets"),
        ({"points": np.zeros((4, 2)), "offsets": np.array([0.0, 4.0])}, "integer"),
        ({"stroke_0": np.zeros((2, 2)), "closed": np.array([True, False])}, "closed"),
        ({"other": np.zeros((2, 2))}, "expected arrays"),
    ],
    ids=[
        "3-columns",
        "1-d",
        "nan",
        "bad-numbering",
        "no-offsets",
        "points-3-columns",
        "offsets-past-end",
        "float-offsets",
        "closed-length",
        "no-strokes",
    ],
)
def test_bad_npz(tmp_path: Path, arrays: dict, problem: str) -> None:
    p = tmp_path / "bad.npz"
    np.savez(p, **arrays)
    with pytest.raises(SketchError, match=problem) as info:
        ac.load(p)
    assert str(p) in str(info.value)


def test_npz_never_unpickles(tmp_path: Path) -> None:
    p = tmp_path / "obj.npz"
    np.savez(p, stroke_0=np.array([object()], dtype=object))
    with pytest.raises(SketchError, match=str(p)):
        ac.load(p)


@pytest.mark.parametrize(
    "polylines, problem",
    [
        ([np.zeros((3, 3))], r"stroke 0: expected an \(n, 2\) array, got shape \(3, 3\)"),
        (
            [np.zeros((2, 2)), np.zeros(5)],
            r"stroke 1: expected an \(n, 2\) array, got shape \(5,\)",
        ),
        ([np.zeros((2, 2, 2))], r"got shape \(2, 2, 2\)"),
        ([[[0, 0], [1, "a"]]], "stroke 0"),
        ([np.array([[0.0, 0.0], [np.inf, 1.0]])], "non-finite"),
        ([], "no strokes"),
        (np.zeros((5, 2)), r"one array of shape \(5, 2\)"),
    ],
    ids=["3-columns", "1-d", "3-d", "strings", "inf", "empty", "bare-array"],
)
def test_from_polylines_validates_shapes(polylines, problem: str) -> None:
    with pytest.raises(SketchError, match=problem):
        ac.Sketch.from_polylines(polylines)


def test_from_polylines_flags() -> None:
    sk = ac.Sketch.from_polylines(POLYS, closed=True)
    assert sk.closed == [True] * 3 and sk.clusters == [-1] * 3
    assert (sk.n_strokes, sk.n_samples) == (3, 8)
    assert sk.bbox == (0.0, 0.0, 6.0, 6.0)
    with pytest.raises(SketchError, match="closed: expected 3 values"):
        ac.Sketch.from_polylines(POLYS, closed=[True])
    with pytest.raises(SketchError, match="clusters: expected 3 values"):
        ac.Sketch.from_polylines(POLYS, clusters=[1, 2])
    # The sketch owns copies of the arrays.
    a = np.array([[0.0, 0.0], [1.0, 1.0]])
    sk = ac.Sketch.from_polylines([a])
    a[0, 0] = 99
    assert sk.strokes[0][0, 0] == 0
