"""Pieces and holes as choices (alphacontours.pieces, the --fill-holes / --keep /
--min-area options of the commands)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from alphacontours import SketchError
from alphacontours.cli import main
from alphacontours.mesh import shape_from_polygons
from alphacontours.pieces import describe_pieces, pieces, select_pieces
from test_mesh import circle, square


def three_pieces():
    """A 10 x 10 square with a 4 x 4 hole holding a disk island (r = 1), and a small
    square (1 x 1) beside it; one stroke in each piece."""
    big = square(10, 0.0, 10.0)
    hole = square(4, 3.0, 7.0)[::-1]
    island = circle(40, 1.0, (5.0, 5.0))
    small = square(4, 12.0, 13.0)
    strokes = [
        np.c_[np.linspace(1, 9, 9), np.full(9, 1.0)],
        np.c_[np.linspace(4.5, 5.5, 3), np.full(3, 5.0)],
        np.array([[12.3, 12.5], [12.7, 12.5]]),
    ]
    return shape_from_polygons([big, island, small], holes=[hole], strokes=strokes, alpha=0.5)


def test_pieces_and_areas():
    s = three_pieces()
    ps = pieces(s)
    assert len(ps) == 3 and ps[2].area == pytest.approx(1.0)
    assert ps[0].area == pytest.approx(84.0) and len(ps[0].holes) == 1
    assert ps[1].area == pytest.approx(np.pi, rel=0.01)
    filled = pieces(s, fill_holes=True)
    assert len(filled) == 2  # the island is absorbed by the filled square
    assert filled[0].area == pytest.approx(100.0) and filled[0].holes == []
    assert describe_pieces(s).startswith("3 pieces, 1 hole;")


def test_select_pieces():
    s = three_pieces()
    assert select_pieces(s) is s
    largest = select_pieces(s, keep="largest")
    assert len(largest.exteriors) == 1 and len(largest.interiors) == 1
    assert largest.area == pytest.approx(84.0)
    assert len(largest.strokes) == 1  # the island's and the small square's strokes dropped
    assert "kept 1 of 3 pieces" in largest.warnings[-1]
    big_enough = select_pieces(s, min_area=2.0)  # drops the unit square, keeps the island
    assert len(big_enough.exteriors) == 2 and len(big_enough.strokes) == 2
    filled = select_pieces(s, fill_holes=True)
    assert filled.interiors == [] and filled.area == pytest.approx(101.0)
    assert len(filled.strokes) == 3
    # every kept stroke sample is in the shape and the mesh is built
    for t in (largest, big_enough, filled):
        mesh = t.triangulate()
        assert len(mesh.stroke_vertices) == len(t.strokes)
        assert mesh.area == pytest.approx(t.area, rel=1e-9)
    # the largest piece is always kept
    assert len(select_pieces(s, min_area=1e9).exteriors) == 1
    with pytest.raises(SketchError, match="keep"):
        select_pieces(s, keep="biggest")
    with pytest.raises(SketchError, match="min_area"):
        select_pieces(s, min_area=-1.0)


@pytest.mark.shared
def test_cli_piece_options(shared, tmp_path, capsys):
    sk = shared / "sketches/alphacontours-paper/Penguin.svg"
    out = tmp_path / "p.json"
    main(["shape", str(sk), "--keep", "largest", "-o", str(out)])
    assert json.loads(out.read_text())["contours"]
    d = json.loads(out.read_text())
    assert sum(c["kind"] == "exterior" for c in d["contours"]) == 1
    err = capsys.readouterr().err
    assert "pieces: kept 1 of" in err
    main(["shape", str(sk), "--fill-holes", "--min-area", "1%", "-o", str(out)])
    d = json.loads(out.read_text())
    assert all(c["kind"] == "exterior" for c in d["contours"])
    with pytest.raises(SystemExit) as e:
        main(["shape", str(sk), "--min-area", "x%", "-o", str(out)])
    assert e.value.code == 2
