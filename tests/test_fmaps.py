"""Functional maps between sketches (alphacontours.fmaps): building blocks, a synthetic
pair with a known correspondence, output files and the ``fmap`` subcommand."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import fmap_prior as FP
from alphacontours import fmaps as F

# --------------------------------------------------------------------------------------
# A synthetic pair: a hatched L-shaped region (no symmetry) and a rotated, scaled and
# smoothly deformed copy drawn with different sampling.
# --------------------------------------------------------------------------------------

L_POLY = np.array([[0, 0], [100, 0], [100, 30], [40, 30], [40, 80], [0, 80]], dtype=float)


def _dense(poly: np.ndarray, spacing: float) -> np.ndarray:
    out = [poly[:1]]
    for a, b in zip(poly[:-1], poly[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / spacing)))
        out.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.concatenate(out)


def l_strokes(spacing: float = 1.0, phase: float = 0.0) -> list[np.ndarray]:
    """Outline in two overlapping open passes, hatching every 5 units inside."""
    ring = np.vstack([L_POLY, L_POLY[:1]])
    outline = _dense(ring, spacing)
    n = len(outline)
    cut = int(n * (0.35 + phase)) % n
    strokes = [outline[: cut + n // 8], np.vstack([outline[cut:], outline[1 : n // 10]])]
    for y in np.arange(2.5 + phase, 80, 5.0):
        x1 = 100.0 if y < 30 else 40.0
        strokes.append(_dense(np.array([[1.0, y], [x1 - 1.0, y]]), spacing))
    return strokes


def make_warp(angle_deg: float = 35.0, scale: float = 1.3, amp: float = 0.03):
    th = np.radians(angle_deg)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    c = np.array([50.0, 40.0])
    diag = float(np.hypot(100, 80))

    def warp(p: np.ndarray) -> np.ndarray:
        q = (np.asarray(p, dtype=float) - c) / diag
        q = q + amp * np.stack([np.sin(3.0 * q[:, 1] + 0.4), np.sin(2.5 * q[:, 0] + 0.2)], axis=1)
        return (q @ R.T) * diag * scale + c + np.array([300.0, -70.0])

    return warp


@pytest.fixture(scope="module")
def synthetic_pair():
    warp = make_warp()
    sk1 = ac.Sketch(l_strokes(1.0))
    # the copy: drawn with another spacing and phase, then warped
    sk2 = ac.Sketch([warp(s) for s in l_strokes(0.7, phase=0.05)][::-1])
    return sk1, sk2, warp


@pytest.fixture(scope="module")
def pair_result(synthetic_pair):
    sk1, sk2, _ = synthetic_pair
    return F.fmap_sketches(sk1, sk2, n_alphas=2, k=15)


# --------------------------------------------------------------------------------------
# Building blocks
# --------------------------------------------------------------------------------------


def test_commutativity_energy() -> None:
    lam = np.array([0.0, 1.0, 4.0])
    assert F.commutativity_energy(np.eye(3), lam, lam) == 0.0
    assert F.commutativity_energy(np.diag([1.0, -1.0, 1.0]), lam, lam) == 0.0
    # ||C L1 - L2 C||^2 by hand
    C = np.array([[1.0, 2.0], [3.0, 4.0]])
    l1, l2 = np.array([1.0, 2.0]), np.array([3.0, 5.0])
    expected = np.sum((C @ np.diag(l1) - np.diag(l2) @ C) ** 2)
    assert F.commutativity_energy(C, l1, l2) == pytest.approx(expected)


def test_pointwise_map_and_back() -> None:
    rng = np.random.default_rng(0)
    phi = rng.normal(size=(200, 5))
    T = F.pointwise_map(np.eye(5), phi, phi)
    assert np.array_equal(T, np.arange(200))
    # a permutation is recovered by the (orthogonal) map of its pointwise map
    perm = rng.permutation(200)
    w = np.full(200, 1.0 / 200)
    q, _ = np.linalg.qr(rng.normal(size=(200, 5)))
    q *= np.sqrt(200)  # orthonormal for the weights w
    C = F.fmap_from_pointwise(perm, q, q[perm], w, 5, 5)
    assert np.allclose(C, np.eye(5), atol=1e-10)
    # with the bijectivity term as well
    T2 = F.pointwise_map(np.eye(5), phi, phi, np.eye(5))
    assert np.array_equal(T2, np.arange(200))


def test_spectral_basis_unit_area(synthetic_pair) -> None:
    sk1, _, _ = synthetic_pair
    mesh = ac.alpha_contours(sk1).triangulate()
    b = F.spectral_basis(mesh, 6)
    assert b.k == 6
    assert b.mass.sum() == pytest.approx(1.0)
    gram = b.evecs.T @ (b.mass[:, None] * b.evecs)
    assert np.allclose(gram, np.eye(6), atol=1e-6)
    assert b.evals[0] == pytest.approx(0.0, abs=1e-8)
    assert np.all(np.diff(b.evals) >= -1e-9)
    # unit area: invariant under scaling the sketch
    big = ac.alpha_contours(ac.Sketch([3.0 * s for s in sk1.strokes])).triangulate()
    assert np.allclose(F.spectral_basis(big, 6).evals, b.evals, rtol=1e-3, atol=1e-6)


def test_zoomout_self_map_is_identity(synthetic_pair) -> None:
    sk1, _, _ = synthetic_pair
    mesh = ac.alpha_contours(sk1).triangulate()
    b = F.spectral_basis(mesh, 12)
    for bij in (True, False):
        C = F.zoomout(b, b, np.eye(4), 12, bijective=bij, n_samples=None)
        assert C.shape == (12, 12)
        assert np.allclose(C, np.eye(12), atol=1e-8)
    fm = F.functional_map(b, b, 12)
    assert fm.energy == pytest.approx(0.0, abs=1e-8)
    assert np.allclose(np.abs(np.diag(fm.C)), 1.0, atol=1e-6)


def test_sign_candidates_pick_the_signs(synthetic_pair) -> None:
    sk1, _, _ = synthetic_pair
    b = F.spectral_basis(ac.alpha_contours(sk1).triangulate(), 6)
    flipped = F.SpectralBasis(
        b.mesh, b.evals, b.evecs * np.array([1, -1, 1, -1, 1, 1.0]), b.mass, b.area
    )
    cands = F.sign_candidates(b, flipped, 4)
    assert any(np.array_equal(c, [1, -1, 1, -1]) for c in cands)
    assert all(len(c) == 4 and c[0] == 1 for c in cands)


# --------------------------------------------------------------------------------------
# The synthetic pair
# --------------------------------------------------------------------------------------


def test_synthetic_pair_correspondence_is_accurate(synthetic_pair, pair_result) -> None:
    _, sk2, warp = synthetic_pair
    r = pair_result
    assert r.correspondence.shape == (len(r.points1),)
    assert r.correspondence21.shape == (len(r.points2),)
    assert r.correspondence.min() >= 0 and r.correspondence.max() < len(r.points2)
    assert r.stroke_offsets1[-1] == len(r.points1)
    assert r.stroke_offsets2[-1] == len(r.points2)
    # the ground truth: the warp of each sample of sketch 1
    diag2 = sk2.bbox_diagonal
    err12 = np.linalg.norm(warp(r.points1) - r.points2[r.correspondence], axis=1) / diag2
    assert err12.mean() < 0.05, err12.mean()
    assert np.median(err12) < 0.03, np.median(err12)
    # the other direction: each sample of 2 maps to a sample of 1 whose warp is close
    err21 = np.linalg.norm(warp(r.points1[r.correspondence21]) - r.points2, axis=1) / diag2
    assert err21.mean() < 0.05, err21.mean()


def test_synthetic_pair_line_search(synthetic_pair, pair_result) -> None:
    sk1, _, _ = synthetic_pair
    r = pair_result
    a1, a2 = r.automatic_alpha
    assert r.automatic_alpha[0] == pytest.approx(sk1.automatic_alpha())
    assert [p for p in r.alphas] == [pytest.approx((a1, a2)), pytest.approx((2 * a1, 2 * a2))]
    assert r.energy.shape == (2,)
    assert np.all(np.isfinite(r.energy))
    ok = r.hit_share >= F.DEFAULT_MIN_HIT_SHARE
    assert ok[r.best_index] or not ok.any()
    pool = np.flatnonzero(ok) if ok.any() else np.arange(len(r.alphas))
    assert r.best_index == pool[np.argmin(r.relative_energy[pool])]
    assert r.alpha == r.alphas[r.best_index]
    assert r.factor in (1.0, 2.0)
    assert r.C.shape == (15, 15) and r.k == 15
    assert r.energy[r.best_index] == pytest.approx(
        F.commutativity_energy(r.C, r.fmap.basis1.evals, r.fmap.basis2.evals)
    )
    assert r.relative_energy[r.best_index] == pytest.approx(
        F.relative_commutativity_energy(r.C, r.fmap.basis1.evals, r.fmap.basis2.evals)
    )
    assert r.shape1.alpha == pytest.approx(r.alpha[0])
    assert set(r.timings) >= {"shapes", "meshes", "bases", "maps", "correspondence", "total"}


def test_explicit_alphas(synthetic_pair) -> None:
    sk1, sk2, _ = synthetic_pair
    a = sk1.automatic_alpha()
    r = F.fmap_sketches(sk1, sk2, alphas=[(a, 1.3 * a)], k=8)
    assert r.factor is None
    assert r.alpha == (pytest.approx(a), pytest.approx(1.3 * a))
    with pytest.raises(ac.SketchError):
        F.fmap_sketches(sk1, sk2, alphas=[-1.0])
    with pytest.raises(ac.SketchError):
        F.fmap_sketches(sk1, sk2, alphas=0)
    with pytest.raises(ac.SketchError):
        F.fmap_sketches(sk1, sk2, k=0)


def test_outputs(tmp_path: Path, pair_result) -> None:
    r = pair_result
    F.save_correspondence(r, tmp_path / "c.json")
    d = json.loads((tmp_path / "c.json").read_text())
    assert d["correspondence"] == r.correspondence.tolist()
    assert np.allclose(d["points1"], r.points1)
    assert d["k"] == r.k and len(d["energies"]) == len(r.alphas)
    F.save_correspondence(r, tmp_path / "c.npz")
    with np.load(tmp_path / "c.npz") as z:
        assert np.array_equal(z["correspondence"], r.correspondence)
        assert np.allclose(z["C"], r.C)
    with pytest.raises(ac.SketchError):
        F.save_correspondence(r, tmp_path / "c.txt")
    fig = F.correspondence_figure(r, titles=("a", "b"))
    fig.savefig(tmp_path / "m.png", dpi=50)
    assert (tmp_path / "m.png").stat().st_size > 1000
    cols = F.correspondence_colors(r.points1)
    assert cols.shape == (len(r.points1), 3) and cols.min() >= 0 and cols.max() <= 1


def test_cli_fmap(tmp_path: Path, synthetic_pair, capsys) -> None:
    sk1, sk2, _ = synthetic_pair
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    sk1.save_json(a)
    sk2.save_json(b)
    out, corr = tmp_path / "map.png", tmp_path / "corr.json"
    cmd = [sys.executable, "-m", "alphacontours.cli", "fmap", str(a), str(b)]
    r = subprocess.run(
        [*cmd, "-o", str(out), "--out-correspondence", str(corr), "--n-alphas", "1", "--k", "8"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000
    d = json.loads(corr.read_text())
    assert len(d["correspondence"]) == len(d["points1"])
    assert max(d["correspondence"]) < len(d["points2"])
    assert d["k"] == 8 and 0 < d["quality"]["hit_share"] <= 1
    assert "hits" in r.stdout and "median deviation" in r.stdout
    # -k, --alpha (one per sketch), --step, landmarks; the alpha is taken as given
    a1 = sk1.automatic_alpha()
    r = subprocess.run(
        [
            *cmd,
            "--out-correspondence",
            str(corr),
            "-k",
            "6",
            "--alpha",
            f"{a1},{1.5 * a1}",
            "--step",
            "0.9",
            "--landmark",
            "0,0,300,-70",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(corr.read_text())
    assert d["k"] == 6 and d["alpha"] == pytest.approx([a1, 1.5 * a1])
    assert d["landmarks"] == [[[0.0, 0.0], [300.0, -70.0]]]
    assert not list(tmp_path.glob(".*tmp*"))  # atomic writes leave no temporary file
    from alphacontours.cli import main

    for bad in (  # in process: each would otherwise pay a Python start-up
        ["-o", str(tmp_path / "x.txt")],
        ["--out-correspondence", str(tmp_path / "x.csv")],
        ["--out-correspondence", str(a)],
        ["-o", str(out), "--landmark", "1,2,3"],
        ["-o", str(out), "--alpha", "1,2,3"],
        [],
    ):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exc:
            main(["fmap", str(a), str(b), *bad])
        assert exc.value.code == 2, bad
        err = capsys.readouterr().err
        assert err.startswith("alphacontours: error: ") and "Traceback" not in err, err


# --------------------------------------------------------------------------------------
# Maps that do not collapse: pieces, relative energy, frame prior, landmarks, warnings
# --------------------------------------------------------------------------------------


def test_relative_energy_is_scale_free_and_bounded() -> None:
    rng = np.random.default_rng(3)
    lam1 = np.sort(rng.uniform(0, 5, 8))
    lam2 = np.sort(rng.uniform(0, 5, 8))
    lam1[0] = lam2[0] = 0.0
    C = rng.normal(size=(8, 8))
    e = F.relative_commutativity_energy(C, lam1, lam2)
    assert 0.0 < e <= 2.0
    # eigenvalues that grow (with alpha, or thin parts) do not change it ...
    assert F.relative_commutativity_energy(C, 7 * lam1, 7 * lam2) == pytest.approx(e)
    # ... while Eq. 1's energy grows with their square
    assert F.commutativity_energy(C, 7 * lam1, 7 * lam2) == pytest.approx(
        49 * F.commutativity_energy(C, lam1, lam2)
    )
    assert F.relative_commutativity_energy(np.eye(8), lam1, lam1) == 0.0


def test_main_pieces_drop_crumbs_and_their_zero_modes(synthetic_pair) -> None:
    sk1, _, _ = synthetic_pair
    crumb = np.array([[150.0, 150.0], [150.6, 150.2], [151.0, 150.0]])  # far away, tiny
    shape = ac.alpha_contours(ac.Sketch([*sk1.strokes, crumb]), alpha=sk1.automatic_alpha())
    mesh = shape.triangulate()
    full = F.spectral_basis(mesh, 4)
    assert full.evals[1] < 1e-8  # the crumb's own zero mode
    pc = FP.main_pieces(mesh, 0.01)
    assert (pc.n_pieces, pc.n_kept) == (2, 1)
    assert 0 < pc.dropped_area_share < 1e-3
    kept = F.spectral_basis(pc.mesh, 4)
    assert kept.evals[0] == pytest.approx(0.0, abs=1e-8) and kept.evals[1] > 1e-3
    # every stroke sample has a vertex of the kept mesh; the crumb's are the nearest
    sv = pc.mesh.stroke_vertices
    assert len(sv) == len(mesh.stroke_vertices)
    last = pc.mesh.vertices[sv[-1]]
    d = np.linalg.norm(pc.mesh.vertices - crumb[1], axis=1).min()
    assert np.allclose(np.linalg.norm(last - crumb[1], axis=1).min(), d)
    assert FP.main_pieces(mesh, 0.0).n_kept == 2


def _unrotated_copy(spacing: float, phase: float) -> tuple[ac.Sketch, object]:
    warp = make_warp(angle_deg=0.0, scale=1.4, amp=0.05)
    return ac.Sketch([warp(s) for s in l_strokes(spacing, phase=phase)][::-1]), warp


def test_default_map_quality_on_a_deformed_copy(synthetic_pair) -> None:
    """The two numbers of the issue (median deviation of the box-normalised positions,
    share of the target's samples hit) on a sketch and its deformed, resampled copy."""
    sk1 = synthetic_pair[0]
    sk2, warp = _unrotated_copy(0.8, 0.03)
    r = F.fmap_sketches(sk1, sk2, n_alphas=3)
    q = FP.map_quality(r.points1, r.points2, r.correspondence)
    assert q == r.quality
    assert q["median_deviation"] <= 0.10, q
    assert q["hit_share"] >= 0.20, q
    err = np.linalg.norm(warp(r.points1) - r.points2[r.correspondence], axis=1)
    assert np.median(err) / sk2.bbox_diagonal < 0.03
    assert not any("degenerate" in w for w in r.warnings)


def test_map_quality_numbers() -> None:
    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    q = FP.map_quality(p, 3 * p + 5, np.arange(4))
    assert q["hit_share"] == 1.0 and q["median_deviation"] == 0.0
    q = FP.map_quality(p, p, np.zeros(4, dtype=int))  # collapsed onto one sample
    assert q["hit_share"] == 0.25 and q["median_deviation"] == pytest.approx(1.0)


def test_landmarks_set_the_frame(synthetic_pair) -> None:
    """A copy turned by 180 degrees: three landmarks give the frame (an affine fit), and
    the map follows the warp."""
    sk1 = synthetic_pair[0]
    warp = make_warp(angle_deg=180.0, scale=1.2, amp=0.03)
    sk2 = ac.Sketch([warp(s) for s in l_strokes(0.8, phase=0.02)])
    marks = np.array([[5.0, 5.0], [95.0, 25.0], [5.0, 75.0]])
    lm = np.stack([marks, warp(marks)], axis=1)
    A = FP.fit_landmark_transform(lm, np.concatenate(sk1.strokes), np.concatenate(sk2.strokes))
    assert np.allclose(marks @ A[:, :2].T + A[:, 2], warp(marks), atol=0.05 * sk2.bbox_diagonal)
    r = F.fmap_sketches(sk1, sk2, n_alphas=2, landmarks=lm.reshape(-1, 4))
    assert r.landmarks is not None and r.landmarks.shape == (3, 2, 2)
    err = np.linalg.norm(warp(r.points1) - r.points2[r.correspondence], axis=1)
    assert np.median(err) / sk2.bbox_diagonal < 0.03
    with pytest.raises(ac.SketchError):
        F.fmap_sketches(sk1, sk2, landmarks=[[1.0, 2.0, 3.0]])
    with pytest.raises(ac.SketchError):
        F.fmap_sketches(sk1, sk2, init="nope")


def test_rotated_copy_is_aligned(synthetic_pair, pair_result) -> None:
    """The 35-degree copy of the fixture: the frame prior finds the rotation (ICP on area
    samples) and says so."""
    r = pair_result
    rot = [w for w in r.warnings if "rotated by" in w]
    assert len(rot) == 1
    angle = float(rot[0].split("rotated by ")[1].split(" ")[0])
    assert abs(angle - 35.0) < 8.0, angle


def test_degenerate_map_is_warned(synthetic_pair) -> None:
    sk1 = synthetic_pair[0]
    sk2, _ = _unrotated_copy(0.8, 0.03)
    r = F.fmap_sketches(sk1, sk2, n_alphas=1, k=8, min_hit_share=1.0)
    assert any(w.startswith("degenerate map") for w in r.warnings)
    assert r.hit_share[0] < 1.0


def test_corpus_pair_does_not_collapse(shared) -> None:
    """Hummingbird_11 -> Hummingbird_112 with the defaults: it sent 5,830 samples onto 378
    (hit share 6 %, median deviation 0.54 of the box) before pieces, relative energy and
    the frame prior."""
    d = shared / "sketches" / "alphacontours-paper"
    r = F.fmap_sketches(ac.load(d / "Hummingbird_11.svg"), ac.load(d / "Hummingbird_112.svg"))
    q = r.quality
    assert q["median_deviation"] <= 0.10, q
    assert q["hit_share"] >= 0.20, q


def test_interior_points_on_a_thin_shape_bound_the_grid(monkeypatch) -> None:
    """An outline-only sketch: the shape is slivers around the strokes (area ~1 in a box of
    ~1e4). The alignment's area samples once asked for 22 million containment tests here
    (the viewer's fmap timed out)."""
    t = np.linspace(0.0, 6.0, 80)
    sk = ac.Sketch([np.c_[100 + 60 * np.cos(t), 100 + 40 * np.sin(t)]])
    shape = ac.alpha_contours(sk)
    x0, y0, x1, y1 = shape.bbox
    assert shape.area < 1e-2 * (x1 - x0) * (y1 - y0)
    asked = []
    real = type(shape).contains

    def counting(self, points, **kw):
        asked.append(len(points))
        return real(self, points, **kw)

    monkeypatch.setattr(type(shape), "contains", counting)
    pts = FP.interior_points(shape, n=2500)
    assert sum(asked) <= 40 * 2500
    assert len(pts) >= len(np.concatenate(shape.strokes))  # the stroke samples were added
