"""Necks: two regions joined by one stroke's thin strip (the manifold fix), widened by
the default Laplacian (alphacontours.necks); snapping rules on the command line."""

from __future__ import annotations

import numpy as np
import pytest

from alphacontours import shape_from_polygons, triangulate_shape
from alphacontours.cli import main
from alphacontours.necks import neck_wires, strip_vertices, thin_triangles
from alphacontours.operators import eigenpairs, laplacian, laplacian_matrix
from test_mesh import circle


def dumbbell(gap: float = 1.0):
    """Two unit disks whose centres are 2 + gap apart, joined by a stroke along the
    x axis inside a strip 2e-5 of the bounding box wide (as the manifold fix leaves an
    isolated stroke), the stroke sampled every 0.05."""
    diag = np.hypot(4.0 + gap, 2.0)
    eps = 1e-5 * diag
    th0 = np.arcsin(eps)
    th = np.linspace(th0, 2 * np.pi - th0, 120)
    h = 0.05
    x = np.arange(np.cos(th0) + h, 1 + gap - h / 2, h)
    left = np.c_[np.cos(th), np.sin(th)]  # from just above the axis round to just below
    right = np.c_[2 + gap - np.cos(th), -np.sin(th)]
    ring = np.concatenate(
        [left, np.c_[x, np.full_like(x, -eps)], right, np.c_[x[::-1], np.full_like(x, eps)]]
    )
    stroke = np.c_[
        np.arange(0.5, 1.5 + gap + 1e-9, h), np.zeros(len(np.arange(0.5, 1.5 + gap + 1e-9, h)))
    ]
    disks = [circle(40, 0.5, (0.0, 0.0)), circle(40, 0.5, (2 + gap, 0.0))]
    shape = shape_from_polygons(ring, strokes=[stroke, *disks], alpha=0.2)
    return triangulate_shape(shape), eps, h, gap


def test_strip_is_found_and_widened():
    mesh, eps, _, gap = dumbbell()
    thin = thin_triangles(mesh)
    assert thin.any()
    strip = strip_vertices(mesh, thin)
    # the strip's vertices lie between the disks, within 2 eps of the axis
    v = mesh.vertices[strip]
    assert np.all(np.abs(v[:, 1]) <= 2 * eps) and np.all((v[:, 0] > 0.9) & (v[:, 0] < 2.1 + gap))
    W = neck_wires(mesh)
    assert W.nnz > 0 and abs(W - W.T).max() == 0
    np.testing.assert_allclose(W @ np.ones(mesh.n_vertices), 0.0, atol=1e-12)
    assert (W - np.diag(W.diagonal())).max() <= 0
    # no mass is added: the default lumped mass is the mollified mesh area
    _, M = laplacian(mesh)
    assert M.sum() == pytest.approx(mesh.area, rel=1e-2)


def test_widened_neck_joins_the_two_disks():
    """Kept as it is, the strip's conductance ~2 eps / gap makes lambda_1 ~1e-4 of the
    disks' own modes; widened, the stroke conducts like a band one sampling step wide:
    lambda_1 ~ c (1 / A1 + 1 / A2) with c = h / gap (a resistor chain along the
    stroke), and the Fiedler vector separates the disks smoothly."""
    mesh, _, h, gap = dumbbell()
    area = np.pi  # each disk (the strip's area is ~1e-4)
    w_keep, _ = eigenpairs(mesh, 2, necks="keep")
    w, x = eigenpairs(mesh, 2)
    c = h / gap
    assert w[0] == 0 and w_keep[0] == 0
    assert w_keep[1] < 1e-3 * 3.39  # 3.39: the unit disk's first Neumann eigenvalue
    assert w[1] == pytest.approx(c * 2 / area, rel=0.25)
    f = x[:, 1]
    v = mesh.vertices
    assert np.ptp(np.sign(f[v[:, 0] < -0.5])) == 0 and np.ptp(np.sign(f[v[:, 0] > 2.5 + gap])) == 0
    assert np.sign(f[v[:, 0] < -0.5][0]) != np.sign(f[v[:, 0] > 2.5 + gap][0])
    # the plain cotangent Laplacian is reachable and keeps the mesh as it is
    L0 = laplacian_matrix(mesh, "cotan")
    assert abs(L0 - laplacian_matrix(mesh, "cotan", necks="keep")).max() == 0


@pytest.mark.shared
def test_cli_snapping_rules(shared, tmp_path, capsys):
    sk = shared / "sketches/alphacontours-paper/Penguin.svg"
    out = tmp_path / "h.png"
    with pytest.raises(SystemExit) as e:
        main(["heat", str(sk), "--source", "99999,99999", "-o", str(out)])
    assert e.value.code == 2
    assert "outside the sketch's bounding box" in capsys.readouterr().err
    # a point in the Penguin's largest hole, 11 units (~2 alpha) from the shape
    assert main(["heat", str(sk), "--source", "235,150", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "alphacontours: warning: source (235, 150) is 11.01 units from the shape" in err
    assert (
        main(
            ["harmonic", str(sk), "--value", "235,150,0,0", "--value", "240,560,1", "-o", str(out)]
        )
        == 0
    )
    assert "value 0 (235, 150) is 11.01 units" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------
# The vectorised neck_wires / thin_triangles against the per-stroke version they replaced
# ---------------------------------------------------------------------------------------


def thin_triangles_reference(mesh, neck_width=None):
    """``necks.thin_triangles`` as it was (one stacked array of the edge lengths)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    if len(t) == 0:
        return np.zeros(0, dtype=bool)
    if neck_width is None:
        lo, hi = v.min(axis=0), v.max(axis=0)
        neck_width = 4e-5 * float(np.hypot(*(hi - lo)))
    lengths = np.stack(
        [np.hypot(*(v[t[:, (k + 2) % 3]] - v[t[:, (k + 1) % 3]]).T) for k in range(3)], axis=1
    )
    e1, e2 = v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]
    a2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return a2 / np.maximum(lengths.max(axis=1), 1e-300) < float(neck_width)


def neck_wires_reference(mesh, *, width=None, neck_width=None):
    """``necks.neck_wires`` as it was (one array per stroke, unique rows)."""
    import scipy.sparse as sp

    n = len(mesh.vertices)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    pairs = [
        np.stack([ids[:-1], ids[1:]], axis=1)
        for ids in (np.asarray(s, dtype=np.int64) for s in getattr(mesh, "stroke_vertices", []))
        if len(ids) > 1
    ]
    if not pairs:
        return sp.csr_matrix((n, n))
    e = np.concatenate(pairs)
    e = e[e[:, 0] != e[:, 1]]
    lengths = np.hypot(*(v[e[:, 0]] - v[e[:, 1]]).T)
    if width is None:
        width = float(np.median(lengths)) if len(lengths) else 0.0
    strip = strip_vertices(mesh, thin_triangles_reference(mesh, neck_width))
    keep = strip[e[:, 0]] | strip[e[:, 1]]
    e = np.sort(e[keep], axis=1)
    e, first = np.unique(e, axis=0, return_index=True)
    if len(e) == 0 or not width > 0:
        return sp.csr_matrix((n, n))
    w = float(width) / np.maximum(lengths[keep][first], float(width))
    r = np.r_[e[:, 0], e[:, 1]]
    c = np.r_[e[:, 1], e[:, 0]]
    off = sp.coo_matrix((-np.r_[w, w], (r, c)), shape=(n, n)).tocsr()
    return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()


def assert_identical(a, b):
    a, b = a.tocsr(), b.tocsr()
    a.sort_indices()
    b.sort_indices()
    assert a.shape == b.shape
    assert np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
    assert np.array_equal(a.data, b.data)


def test_neck_wires_identical_to_the_per_stroke_version():
    import dataclasses

    mesh, eps, _, _ = dumbbell()
    assert np.array_equal(thin_triangles(mesh), thin_triangles_reference(mesh))
    W = neck_wires(mesh)
    assert W.nnz > 0
    assert_identical(W, neck_wires_reference(mesh))
    for kw in ({"width": 0.02}, {"neck_width": 10 * eps}, {"width": 0.0}):
        assert_identical(neck_wires(mesh, **kw), neck_wires_reference(mesh, **kw))
    # strokes of 0 and 1 vertices, a stroke drawn twice, both ways, a repeated vertex
    s = [np.asarray(ids) for ids in mesh.stroke_vertices]
    first = s[0]
    odd = [
        first[:0],
        first,
        first[3:4],
        first[::-1],
        np.r_[first[:5], first[4], first[5:9]],
        first[:0],
        *s[1:],
        first[2:3],
    ]
    odd_mesh = dataclasses.replace(mesh, stroke_vertices=odd)
    assert_identical(neck_wires(odd_mesh), neck_wires_reference(odd_mesh))
    for strokes in ([], [first[:1]], [first[:0], first[:1]], [first[:2]]):
        m = dataclasses.replace(mesh, stroke_vertices=strokes)
        assert_identical(neck_wires(m), neck_wires_reference(m))


@pytest.mark.shared
def test_neck_wires_identical_on_a_corpus_sketch(shared):
    import alphacontours as ac

    mesh = ac.alpha_contours(
        ac.load(shared / "sketches/alphacontours-paper/Penguin.svg")
    ).triangulate()
    assert np.array_equal(thin_triangles(mesh), thin_triangles_reference(mesh))
    W = neck_wires(mesh)
    assert W.nnz > 0
    assert_identical(W, neck_wires_reference(mesh))
