"""Piece and preprocessing options of the functional maps, the gallery and the viewer
(``fmap --fill-holes --keep --min-area --preprocess``, ``gallery --fill-holes |
--no-fill-holes --keep --min-area --preprocess``, ``view --preprocess``), the lazily evaluated
correspondence of the alpha line search, and the viewer's fmap energy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import fmaps as F
from alphacontours import gallery
from alphacontours.cli import main
from alphacontours.fmap_search import automatic_alpha


def _hatched_ring(cx: float, cy: float, r0: float, r1: float, n: int, pts: int) -> list:
    """Radial hatching between radii ``r0`` and ``r1`` plus both circles: a ring shape
    with one hole at a small alpha."""
    t = np.linspace(0, 2 * np.pi, 8 * n, endpoint=False)
    out = [
        np.c_[cx + r1 * np.cos(t), cy + r1 * np.sin(t)],
        np.c_[cx + r0 * np.cos(t), cy + r0 * np.sin(t)],
    ]
    for a in np.linspace(0, 2 * np.pi, n, endpoint=False):
        r = np.linspace(r0, r1, pts)
        out.append(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)])
    return out


def _blob(cx: float, cy: float, size: float, n: int = 8) -> list:
    """A small hatched square: a piece of its own."""
    ys = np.linspace(cy, cy + size, n)
    return [np.c_[np.linspace(cx, cx + size, 6), np.full(6, y)] for y in ys]


def ring_and_island(scale: float = 1.0, phase: float = 0.0) -> ac.Sketch:
    """A ring (one hole) and, beside it, a small separate blob: two pieces, one hole."""
    strokes = _hatched_ring(100, 100, 22 + phase, 50, 72, 14) + _blob(170, 90, 14)
    return ac.Sketch([scale * s for s in strokes])


@pytest.fixture(scope="module")
def pair() -> tuple[ac.Sketch, ac.Sketch]:
    return ring_and_island(), ring_and_island(1.1, 1.0)


def _run(sk1, sk2, **kw):
    # one alpha pair, a small map: what changes is the mesh the map is computed on
    return F.fmap_sketches(sk1, sk2, alphas=1, k=6, n_samples=200, **kw)


def test_the_pair_has_two_pieces_and_a_hole(pair) -> None:
    for sk in pair:
        shape = ac.alpha_contours(sk)
        assert len(shape.exteriors) == 2 and len(shape.interiors) == 1


def test_fmap_keep_and_min_area_change_the_pieces_of_the_mesh(pair) -> None:
    base = _run(*pair, min_piece_share=0.0)
    assert [d["pieces"] for d in base.pieces[0]] == [2, 2]
    largest = _run(*pair, min_piece_share=0.0, keep="largest")
    assert [d["pieces"] for d in largest.pieces[0]] == [1, 1]
    assert len(largest.shape1.exteriors) == 1 and len(largest.shape2.exteriors) == 1
    # the blob's strokes go with it: fewer samples are mapped
    assert len(largest.points1) < len(base.points1)
    assert largest.fmap.basis1.mesh.area < base.fmap.basis1.mesh.area
    assert any(w.startswith("sketch 1: pieces: kept 1 of 2") for w in largest.warnings)
    share = _run(*pair, min_piece_share=0.0, min_area="20%")
    assert [d["pieces"] for d in share.pieces[0]] == [1, 1]
    absolute = _run(*pair, min_piece_share=0.0, min_area=1.0)  # below the blob: kept
    assert [d["pieces"] for d in absolute.pieces[0]] == [2, 2]
    for bad in ({"keep": "most"}, {"min_area": -1.0}, {"min_area": "x%"}):
        with pytest.raises(ac.SketchError):
            _run(*pair, **bad)


def test_fmap_fill_holes_meshes_the_filled_shapes(pair) -> None:
    base = _run(*pair)
    filled = _run(*pair, fill_holes=True)
    assert [d["holes"] for d in base.pieces[0]] == [1, 1]
    assert [d["holes"] for d in filled.pieces[0]] == [0, 0]
    assert not filled.shape1.interiors
    hole = abs(sum(c.signed_area for c in base.shape1.interiors))
    assert filled.pieces[0][0]["area"] == pytest.approx(base.pieces[0][0]["area"] + hole, rel=1e-3)
    assert len(filled.fmap.basis1.mesh.boundary_loops) < len(base.fmap.basis1.mesh.boundary_loops)


def _lines(n: int = 12, pts: int = 5) -> ac.Sketch:
    """Parallel strokes of few samples that never cross: their raw samples are their
    preprocessed curves with ``preprocess="none"``."""
    xs = np.linspace(0, 60, pts)
    return ac.Sketch([np.c_[xs, np.full(pts, 4.0 * i)] for i in range(n)])


def test_fmap_preprocess_none_takes_the_strokes_as_given() -> None:
    sk1, sk2 = _lines(), _lines(13, 6)
    raw = F.fmap_sketches(sk1, sk2, alphas=1, k=5, n_samples=100, preprocess="none")
    assert len(raw.points1) == sum(len(s) for s in sk1.strokes)
    assert np.allclose(raw.points1, np.concatenate(sk1.strokes))
    assert raw.automatic_alpha[0] == pytest.approx(ac.alpha_contours(sk1, preprocess=False).alpha)
    paper = F.fmap_sketches(sk1, sk2, alphas=1, k=5, n_samples=100)
    assert len(paper.points1) > 3 * len(raw.points1)  # resampled at 0.5 % of the diagonal
    assert automatic_alpha(sk1, None, "original") == pytest.approx(
        ac.alpha_contours(sk1, preprocess="original").alpha
    )
    assert automatic_alpha(sk1) == pytest.approx(sk1.automatic_alpha())
    with pytest.raises(ac.SketchError):
        automatic_alpha(sk1, None, "raw")


def test_cli_fmap_piece_and_preprocess_flags(tmp_path: Path, pair, capsys) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    pair[0].save_json(a)
    pair[1].save_json(b)
    corr = tmp_path / "c.json"
    common = ["fmap", str(a), str(b), "--out-correspondence", str(corr), "-k", "6"]
    common += ["--alpha", "auto", "--min-piece-share", "0"]

    def run(*extra: str) -> dict:
        assert main([*common, *extra]) == 0
        return json.loads(corr.read_text())

    d = run()
    assert [p["pieces"] for p in d["pieces"][0]] == [2, 2]
    assert [p["holes"] for p in d["pieces"][0]] == [1, 1]
    assert d["factor"] == 1.0 and len(d["alphas"]) == 1
    n_base = len(d["points1"])
    d = run("--keep", "largest")
    assert [p["pieces"] for p in d["pieces"][0]] == [1, 1] and len(d["points1"]) < n_base
    d = run("--min-area", "20%")
    assert [p["pieces"] for p in d["pieces"][0]] == [1, 1]
    d = run("--fill-holes")
    assert [p["holes"] for p in d["pieces"][0]] == [0, 0]
    la, lb = tmp_path / "la.json", tmp_path / "lb.json"
    _lines().save_json(la)
    _lines(13, 6).save_json(lb)
    assert main(["fmap", str(la), str(lb), "--out-correspondence", str(corr), "-k", "5",
                 "--alpha", "auto", "--preprocess", "none"]) == 0  # fmt: skip
    assert len(json.loads(corr.read_text())["points1"]) == 12 * 5
    capsys.readouterr()
    for bad in (["--min-area", "-3"], ["--keep", "some"], ["--preprocess", "raw"]):
        with pytest.raises(SystemExit) as exc:
            main([*common, *bad])
        assert exc.value.code == 2, bad


def test_line_search_computes_the_correspondence_only_where_needed(pair) -> None:
    """The alphas are visited in increasing relative energy until a map hits enough
    samples: every alpha ranked before the chosen one was evaluated and is degenerate,
    none after it was evaluated, and the choice is the smallest energy among the
    evaluated non-degenerate maps (else among all)."""
    for min_hit in (0.0, 0.2, 1.0):
        r = F.fmap_sketches(*pair, n_alphas=3, k=6, n_samples=200, min_hit_share=min_hit)
        order = np.argsort(r.relative_energy, kind="stable")
        pos = int(np.flatnonzero(order == r.best_index)[0])
        evaluated = np.isfinite(r.hit_share)
        if min_hit == 1.0 and r.hit_share[r.best_index] < 1.0:  # nothing passes: all seen
            assert evaluated.all() and r.best_index == order[0]
            assert any(w.startswith("degenerate map") for w in r.warnings)
            continue
        assert evaluated[order[: pos + 1]].all() and not evaluated[order[pos + 1 :]].any()
        assert np.all(r.hit_share[order[:pos]] < min_hit)
        assert r.hit_share[r.best_index] >= min_hit
        assert r.hit_share[r.best_index] == pytest.approx(r.quality["hit_share"])


def test_both_way_nearest_rows_match_the_one_way_maps() -> None:
    rng = np.random.default_rng(5)
    for n1, n2, d, chunk in ((700, 500, 10, 2048), (3000, 2300, 30, 512), (400, 300, 4, 64)):
        C, D = rng.normal(size=(d, d)), rng.normal(size=(d, d))
        p1, p2 = rng.normal(size=(n1, d)), rng.normal(size=(n2, d))
        f1, f2 = rng.random((n1, 2)), rng.random((n2, 2))
        t21 = F.pointwise_map(C, p1, p2, D, f1, f2)
        t12 = F.pointwise_map(D, p2, p1, C, f2, f1)
        a, b = F._bijective_embeddings(C, D, p1, p2, f1, f2)
        got12, got21 = F.nearest_both_ways(a, b, chunk=chunk)
        assert np.array_equal(got12, t12) and np.array_equal(got21, t21)


def test_farthest_points_are_the_greedy_sampling() -> None:
    rng = np.random.default_rng(2)
    p = rng.random((3000, 2))
    got = F._farthest_points(p, 50)
    d = np.full(len(p), np.inf)
    ref = [int(np.argmax(np.sum((p - p.mean(axis=0)) ** 2, axis=1)))]
    for _ in range(49):
        d = np.minimum(d, np.sum((p - p[ref[-1]]) ** 2, axis=1))
        ref.append(int(np.argmax(d)))
    assert got.tolist() == ref


# -- gallery ------------------------------------------------------------------------------


def _fig13(tmp_path: Path, sk: ac.Sketch, **kw) -> gallery.GalleryEntry:
    res = gallery.run_gallery(tmp_path, [sk], figures=["13"], dpi=30, verbose=False, **kw)
    assert not res.notes, res.notes
    (entry,) = res.entries
    return entry


def test_gallery_piece_options_change_the_mesh(tmp_path: Path) -> None:
    sk = ring_and_island()
    base = _fig13(tmp_path, sk)  # the paper's setup: the hole filled
    assert base.data["pieces"] == 2 and base.data["holes"] == 0
    assert "filled, as in the paper" in base.caption
    assert _fig13(tmp_path, sk, keep="largest").data["pieces"] == 1
    assert _fig13(tmp_path, sk, min_area="20%").data["pieces"] == 1
    assert _fig13(tmp_path, sk, min_area=1.0).data["pieces"] == 2
    kept = _fig13(tmp_path, sk, fill_holes=False)
    assert kept.data["holes"] == 1 and kept.data["area"] < base.data["area"]
    assert "kept" in kept.caption
    assert not gallery._Item("x", sk, fill_holes=True).shape.interiors  # every figure
    assert gallery._Item("x", sk).shape.interiors  # the default: only Figs. 12, 13
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, [sk], figures=["13"], keep="most", verbose=False)
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, [sk], figures=["13"], fill_holes="yes", verbose=False)


def test_cli_gallery_piece_flags(tmp_path: Path, capsys) -> None:
    f = tmp_path / "ring.json"
    ring_and_island().save_json(f)
    out = tmp_path / "g"
    args = ["gallery", str(out), str(f), "--figures", "13"]
    assert main([*args, "--keep", "largest", "--no-fill-holes"]) == 0
    text = (out / "README.md").read_text()
    assert "1 piece(s)" in text and "kept" in text
    assert main([*args, "--min-area", "20%"]) == 0
    text = (out / "README.md").read_text()
    assert "1 piece(s)" in text and "filled, as in the paper" in text
    assert main([*args, "--fill-holes"]) == 0
    assert "every hole of the shape filled" in (out / "README.md").read_text()
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main([*args, "--fill-holes", "--no-fill-holes"])
    assert exc.value.code == 2


def test_gallery_preprocess_reaches_every_shape(tmp_path: Path, monkeypatch) -> None:
    sk = ring_and_island()
    n_input = sum(len(s) for s in sk.strokes)
    raw = gallery._Item("x", sk, preprocess="none").shape
    paper = gallery._Item("x", sk).shape
    # "none" keeps the input samples (only crossings are inserted); "paper" resamples them
    assert n_input <= sum(len(s) for s in raw.strokes) < sum(len(s) for s in paper.strokes)
    assert raw.alpha == pytest.approx(ac.alpha_contours(sk, preprocess=False).alpha)
    with pytest.raises(ac.SketchError, match="preprocess"):
        gallery.run_gallery(tmp_path, [sk], figures=["13"], preprocess="raw", verbose=False)
    seen: dict = {}

    def fake(out_dir, sketches, **kw):
        seen.update(kw)
        raise ac.SketchError("stop here")

    monkeypatch.setattr(gallery, "run_gallery", fake)
    f = tmp_path / "ring.json"
    sk.save_json(f)
    with pytest.raises(SystemExit) as exc:
        main(["gallery", str(tmp_path / "g"), str(f), "--preprocess", "original"])
    assert exc.value.code == 2
    assert seen["preprocess"] == "original"


# -- viewer -------------------------------------------------------------------------------


def test_viewer_fmap_reports_the_energy_the_search_ranked_by(tmp_path: Path) -> None:
    from alphacontours.viewer.session import SketchSession, fmap_doc

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    ring_and_island().save_json(a)
    ring_and_island(1.1, 1.0).save_json(b)
    sa, sb = SketchSession(a, 0), SketchSession(b, 1)
    st_a, st_b = sa.default_step, sb.default_step
    al_a, al_b = sa.automatic_alpha(st_a), sb.automatic_alpha(st_b)
    doc = fmap_doc(sa, sb, st_a, al_a, st_b, al_b, search=True)
    r = F.fmap_sketches(sa.sketch, sb.sketch, sketch_step=(st_a, st_b))
    assert doc["alpha"] == pytest.approx(list(r.alpha))
    assert doc["energy"] == pytest.approx(r.relative_energy[r.best_index])
    assert doc["eq1_energy"] == pytest.approx(r.energy[r.best_index])
    assert doc["hit_share"] == pytest.approx(r.quality["hit_share"])
    assert doc["energy"] != pytest.approx(np.nanmin(r.energy))  # what it reported before


def test_viewer_preprocess_option(tmp_path: Path, monkeypatch) -> None:
    from alphacontours.viewer.session import SketchSession

    f = tmp_path / "lines.json"
    sk = _lines()
    sk.save_json(f)
    raw = SketchSession(f, 0, preprocess="none")
    step = raw.default_step
    shape = raw.shape(step, raw.automatic_alpha(step))
    assert sum(len(s) for s in shape.strokes) == 12 * 5
    assert raw.automatic_alpha(step) == pytest.approx(ac.alpha_contours(sk, preprocess=False).alpha)
    paper = SketchSession(f, 0)
    assert sum(len(s) for s in paper.shape(step, paper.automatic_alpha(step)).strokes) > 3 * 60
    orig = SketchSession(f, 0, preprocess="original")
    assert orig.automatic_alpha(orig.default_step) == pytest.approx(
        ac.alpha_contours(sk, preprocess="original", step=orig.default_step).alpha
    )
    with pytest.raises(ac.SketchError):
        SketchSession(f, 0, preprocess="raw")
    # the command passes --preprocess to the server
    import alphacontours.viewer as viewer

    seen: dict = {}
    monkeypatch.setattr(viewer, "serve", lambda paths, **kw: seen.update(kw) or 0)
    assert main(["view", str(f), "--no-browser", "--preprocess", "none", "--port", "0"]) == 0
    assert seen["preprocess"] == "none"
