"""Pre-clustered input (alphacontours.clusters, paper Fig. 15c): the union of per-cluster
sketch shapes is a valid sketch shape."""

from __future__ import annotations

import numpy as np
import pytest

import alphacontours as ac
from alphacontours.clusters import cluster_groups, clustered_shape, union_of_shapes


def _band(p0, p1, n_lines: int, gap: float, spacing: float = 0.8) -> list[np.ndarray]:
    """``n_lines`` roughly parallel strokes from ``p0`` to ``p1``, ``gap`` apart."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    nrm = np.array([-d[1], d[0]])
    n = int(np.ceil(np.linalg.norm(p1 - p0) / spacing)) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    out = []
    for i in range(n_lines):
        off = (i - (n_lines - 1) / 2) * gap
        wob = 0.3 * gap * np.sin(7 * t + i)
        out.append(p0 + t * (p1 - p0) + (off + wob) * nrm)
    return out


@pytest.fixture
def two_clusters() -> ac.Sketch:
    """Two stroke clusters: a horizontal band and a vertical band whose lower end comes
    close to the horizontal band's left end without touching it (a gap narrower than
    alpha that the direct shape bridges)."""
    a = _band((0, 0), (60, 0), 4, 1.5)
    b = _band((-2.5, 4), (-2.5, 50), 4, 1.5)
    strokes = a + b
    return ac.Sketch(strokes, clusters=[0] * len(a) + [1] * len(b))


def _check_valid(shape: ac.SketchShape) -> None:
    shape.validate()
    for c in shape.contours:
        assert c.kind in ("exterior", "interior")
        assert (c.signed_area > 0) == (c.kind == "exterior")
        assert not np.array_equal(c.points[0], c.points[-1])
    pts = np.concatenate(shape.strokes)
    assert shape.contains(pts).all()


def test_cluster_groups(two_clusters: ac.Sketch) -> None:
    g = cluster_groups(two_clusters)
    assert list(g) == [0, 1]
    assert g[0] == [0, 1, 2, 3] and g[1] == [4, 5, 6, 7]
    unknown = ac.Sketch(two_clusters.strokes)
    assert list(cluster_groups(unknown)) == [-1]


def test_two_clusters(two_clusters: ac.Sketch) -> None:
    direct = ac.alpha_contours(two_clusters)
    alpha = two_clusters.automatic_alpha()
    shape = clustered_shape(two_clusters)
    _check_valid(shape)
    assert shape.alpha == pytest.approx(alpha)
    assert shape.alpha == pytest.approx(direct.alpha)
    assert shape.step == pytest.approx(direct.step)
    # every preprocessed stroke of both clusters is there
    assert sum(len(s) for s in shape.strokes) >= 0.95 * sum(len(s) for s in direct.strokes)
    # two separate pieces: the direct shape joins them across the gap, the union does not
    assert len(direct.exteriors) == 1
    assert len(shape.exteriors) == 2
    assert shape.area < direct.area
    assert set(shape.timings) >= {"clusters", "union", "total"}
    mesh = shape.triangulate()
    assert mesh.n_vertices > 0 and mesh.info["outside_samples"] == 0


def test_overlapping_clusters_merge() -> None:
    """A cross: two bands that overlap in the middle become one region."""
    a = _band((0, 0), (60, 0), 4, 1.5)
    b = _band((30, -30), (30, 30), 4, 1.5)
    sk = ac.Sketch(a + b, clusters=[0] * len(a) + [1] * len(b))
    shape = clustered_shape(sk)
    _check_valid(shape)
    assert len(shape.exteriors) == 1
    # the union is at most the sum of the pieces
    pieces = [ac.alpha_contours(ac.Sketch(s), alpha=shape.alpha, step=shape.step) for s in (a, b)]
    assert shape.area <= sum(p.area for p in pieces) + 1e-6 * shape.area


def test_pieces_touching_at_a_point_are_fixed() -> None:
    """Two squares touching at one corner, and a ring whose hole touches its outer boundary
    at a point after the union: with eps = 0 the union is not a valid sketch shape, with
    the buffer it is, and the area barely changes."""
    from alphacontours.shape import shape_from_polygons

    sq = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    pieces = [
        shape_from_polygons(sq, strokes=[sq]),
        shape_from_polygons(sq + 10.0, strokes=[sq + 10.0]),
        # a U around the square [20, 30] x [0, 10] whose tips touch the first squares
        shape_from_polygons(
            np.array([[10, 0], [40, -10], [40, 20], [20, 20], [20, 10], [30, 10], [30, 0]], float)
        ),
    ]
    raw = union_of_shapes(pieces)
    with pytest.raises(ac.AlphaContoursError):
        raw.validate()
    diag = float(np.hypot(40, 30))
    fixed = union_of_shapes(pieces, eps=1e-7 * diag)
    _check_valid(fixed)
    assert len(fixed.strokes) == 2
    perimeter = sum(
        np.sum(np.hypot(*np.diff(np.vstack([c.points, c.points[:1]]), axis=0).T))
        for c in raw.contours
    )
    assert 0 < fixed.area - raw.area < 2e-7 * diag * perimeter
    fixed.triangulate()


def test_no_cluster_ids_matches_direct(two_clusters: ac.Sketch) -> None:
    sk = ac.Sketch(two_clusters.strokes)  # every stroke -1: one group
    shape = clustered_shape(sk)
    direct = ac.alpha_contours(sk)
    _check_valid(shape)
    assert shape.area == pytest.approx(direct.area, rel=1e-4)
    assert len(shape.contours) == len(direct.contours)


def test_options_and_errors(two_clusters: ac.Sketch) -> None:
    s = clustered_shape(two_clusters, alpha=3.0, step=0.5, gap_rule="original")
    assert s.alpha == 3.0 and s.step == 0.5
    _check_valid(s)
    over = clustered_shape(two_clusters, clusters=[0] * 8)  # one cluster: the direct shape
    assert over.area == pytest.approx(ac.alpha_contours(two_clusters).area, rel=1e-4)
    with pytest.raises(ac.SketchError):
        clustered_shape(two_clusters, alpha=-1)
    with pytest.raises(ac.SketchError):
        clustered_shape(two_clusters, gap_rule="nope")
    with pytest.raises(ac.SketchError):
        clustered_shape(two_clusters, eps=-1)
    with pytest.raises(ac.SketchError):
        clustered_shape(two_clusters, clusters=[0, 1])


@pytest.mark.shared
@pytest.mark.parametrize("name", ["Koala_SA_cluster.scap", "dancer2_SA_cluster.scap"])
def test_corpus_cluster_drawings(shared, name: str) -> None:
    sk = ac.load(shared / "sketches" / "alphacontours-paper" / name)
    assert len(set(sk.clusters)) > 10
    shape = clustered_shape(sk)
    direct = ac.alpha_contours(sk)
    _check_valid(shape)
    assert shape.alpha == pytest.approx(direct.alpha)
    assert 0.5 * direct.area < shape.area < direct.area  # more precise, same order
    shape.triangulate()
