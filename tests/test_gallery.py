"""The gallery (alphacontours.gallery, ``alphacontours gallery``): the paper's figure types
on the demo sketch and on a pair of small sketches."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import gallery

OPTIONAL = {
    "20": ("heat", "heat"),
    "21": ("harmonic", "harmonic_interpolation"),
    "22": ("arap", "deform_sketch"),
}


def _available(module: str, name: str) -> bool:
    if importlib.util.find_spec(f"alphacontours.{module}") is None:
        return False
    return hasattr(importlib.import_module(f"alphacontours.{module}"), name)


def test_gallery_on_the_demo(tmp_path: Path) -> None:
    res = gallery.run_gallery(
        tmp_path, k=3, steklov="bem", steklov_elements=800, dpi=40, verbose=False
    )
    expected = {
        "fig12_demo_laplacian.png",
        "fig12_demo_steklov.png",
        "fig13_demo_fiedler.png",
        "fig14_demo_alpha_shape.png",
        "fig18_demo_robustness.png",
    }
    names = {
        "20": "fig20_demo_heat.png",
        "21": "fig21_demo_harmonic.png",
        "22": "fig22_demo_arap.png",
    }
    for fig_id, (module, fn) in OPTIONAL.items():
        if _available(module, fn):
            expected.add(names[fig_id])
        else:
            assert any(f"Fig. {fig_id}" in n for n in res.notes)
    written = {p.name for p in tmp_path.glob("*.png")}
    assert written == expected, (written, res.notes)
    assert {p.name for p in res.paths} == expected
    for p in res.paths:
        assert p.stat().st_size > 1000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Fig. 19 needs two sketches: a note, no picture
    assert any("Fig. 19" in n for n in res.notes)
    readme = (tmp_path / "README.md").read_text()
    index = (tmp_path / "index.html").read_text()
    for name in expected:
        assert name in readme and name in index
    assert res.readme == tmp_path / "README.md" and res.index_html == tmp_path / "index.html"


def _l_sketch(angle: float) -> ac.Sketch:
    poly = np.array([[0, 0], [60, 0], [60, 20], [25, 20], [25, 50], [0, 50], [0, 0]], float)
    th = np.radians(angle)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    ring = np.concatenate(
        [
            a + np.linspace(0, 1, 30, endpoint=False)[:, None] * (b - a)
            for a, b in zip(poly[:-1], poly[1:])
        ]
    )
    hatch = [
        np.linspace([1.0, y], [(59.0 if y < 20 else 24.0), y], 40) for y in np.arange(2.5, 50, 5.0)
    ]
    return ac.Sketch([ring @ R.T] + [h @ R.T for h in hatch])


def test_gallery_fmap_pair(tmp_path: Path) -> None:
    a, b = tmp_path / "ell.json", tmp_path / "ell_rot.json"
    _l_sketch(0).save_json(a)
    _l_sketch(30).save_json(b)
    res = gallery.run_gallery(
        tmp_path / "out", [a, b], figures=["19", "13"], fmap_k=8, n_alphas=1, dpi=40, verbose=False
    )
    names = sorted(p.name for p in res.paths)
    assert names == [
        "fig13_ell_fiedler.png",
        "fig13_ell_rot_fiedler.png",
        "fig19_ell__ell_rot_fmap.png",
    ]
    assert (tmp_path / "out" / "fig19_ell__ell_rot_fmap.png").stat().st_size > 1000
    assert "fig19_ell__ell_rot_fmap.png" in (tmp_path / "out" / "README.md").read_text()


def test_missing_module_is_skipped_with_a_note(tmp_path: Path, monkeypatch, capsys) -> None:
    real = gallery._optional
    monkeypatch.setattr(
        gallery, "_optional", lambda module, name: None if module == "heat" else real(module, name)
    )
    res = gallery.run_gallery(tmp_path, figures=["20", "14"], dpi=40)
    assert [p.name for p in res.paths] == ["fig14_demo_alpha_shape.png"]
    assert any("Fig. 20" in n and "not available" in n for n in res.notes)
    assert "note: Fig. 20" in capsys.readouterr().out
    # without baselines the alpha-shape comparison falls back to a local filter
    monkeypatch.setattr(gallery, "_optional", lambda module, name: None)
    res = gallery.run_gallery(tmp_path / "b", figures=["14"], dpi=40, verbose=False)
    assert [p.name for p in res.paths] == ["fig14_demo_alpha_shape.png"]
    assert "local Delaunay" in res.entries[0].caption


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, figures=["99"])
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, k=0)
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, [tmp_path / "missing.svg"])


def test_cli_gallery(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "alphacontours.cli", "gallery"]
    r = subprocess.run(
        [*cmd, str(tmp_path), "--figures", "13,14"], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    assert {p.name for p in tmp_path.glob("*.png")} == {
        "fig13_demo_fiedler.png",
        "fig14_demo_alpha_shape.png",
    }
    assert (tmp_path / "index.html").exists()
    r = subprocess.run(
        [*cmd, str(tmp_path / "x"), "--figures", "7"], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2 and r.stderr.startswith("alphacontours: error: ")


def _ring_sketch() -> ac.Sketch:
    """A thick ring drawn with hatching: a shape with one hole."""
    t = np.linspace(0, 2 * np.pi, 240)
    outer = np.stack([50 * np.cos(t), 50 * np.sin(t)], axis=1)
    inner = np.stack([25 * np.cos(t), 25 * np.sin(t)], axis=1)
    hatch = [
        np.stack([np.linspace(26, 49, 24) * np.cos(a), np.linspace(26, 49, 24) * np.sin(a)], 1)
        for a in np.linspace(0, 2 * np.pi, 90, endpoint=False)
    ]
    return ac.Sketch([outer, inner, *hatch])


def _check_fig12_fig13(res: gallery.GalleryResult, name: str) -> None:
    by_name = {e.path.name: e for e in res.entries}
    for stem in ("laplacian", "steklov"):
        e = by_name[f"fig12_{name}_{stem}.png"]
        ev = np.asarray(e.data["eigenvalues"])
        assert len(ev) > 0
        assert np.all(ev > 0), (stem, ev)  # no plotted eigenvalue is negative (or zero)
        assert "filled, as in the paper" in e.caption, e.caption
    assert "positive semi-definite" in by_name[f"fig12_{name}_steklov.png"].caption
    assert "filled, as in the paper" in by_name[f"fig13_{name}_fiedler.png"].caption


def test_fig12_fig13_paper_setup_on_a_shape_with_a_hole(tmp_path: Path) -> None:
    sk = _ring_sketch()
    shape = ac.alpha_contours(sk)
    assert len(shape.interiors) == 1
    item = gallery._Item("ring", sk)  # what Figs. 12 and 13 are drawn on: one boundary loop
    assert not item.filled.interiors and len(item.filled_mesh.boundary_loops) == 1
    outer = sum(c.signed_area for c in shape.exteriors)
    assert item.filled_mesh.area == pytest.approx(outer, rel=1e-6)
    res = gallery.run_gallery(
        tmp_path, [sk], figures=["12", "13"], k=4, steklov_elements=600, dpi=30, verbose=False
    )
    assert not res.notes, res.notes
    _check_fig12_fig13(res, "sketch1")
    with pytest.raises(ac.SketchError):
        gallery.run_gallery(tmp_path, [sk], figures=["12"], steklov="fem", verbose=False)


def test_fig12_on_a_corpus_sketch_with_a_hole(tmp_path: Path, shared: Path) -> None:
    f = shared / "sketches" / "alphacontours-paper" / "Letter_A.svg"
    assert ac.alpha_contours(ac.load(f)).interiors
    res = gallery.run_gallery(
        tmp_path, [f], figures=["12", "13"], k=6, steklov_elements=1500, dpi=30, verbose=False
    )
    assert not res.notes, res.notes
    _check_fig12_fig13(res, "Letter_A")
