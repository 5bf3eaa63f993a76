"""Convergence and timing of the meshing, Laplacian and Steklov operators.

Run (from the repository root)::

    PYTHONPATH=python python benches/operators_bench.py [--quick] [--only sketch,bem]

Prints markdown tables: eigenvalue errors against closed-form / Bessel references per
mesh size with the observed convergence rate, BEM Steklov errors and rates, the timing
of a 5,000-element BEM build and solve, BEM vs FEM Steklov, the sliver shape, and the
meshing of the shared reference shapes and the full pipeline (shape, mesh, Laplacian,
mass, 50 eigenpairs) of a corpus sketch (when ``../shared`` is present). The reference
spectra are the ones the tests use (imported from ``tests/``).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "tests"))

from alphacontours.mesh import triangulate_shape  # noqa: E402
from alphacontours.operators import cotan_laplacian, eigenpairs  # noqa: E402
from alphacontours.shape import shape_from_polygons  # noqa: E402
from alphacontours.steklov import (  # noqa: E402
    fem_steklov_eigenpairs,
    harmonic_extension,
    steklov,
    steklov_eigenpairs,
)
from test_mesh import REFERENCE, circle, load_reference, sliver_shape, square  # noqa: E402
from test_operators import (  # noqa: E402
    dirichlet_disk,
    mesh_of,
    neumann_annulus,
    neumann_disk,
    neumann_square,
    rectangle,
)
from test_steklov import annulus_steklov, disk_steklov  # noqa: E402


def rates(errs: list[float], hs: list[float]) -> list[str]:
    out = ["-"]
    for i in range(1, len(errs)):
        out.append(f"{np.log(errs[i - 1] / errs[i]) / np.log(hs[i - 1] / hs[i]):.2f}")
    return out


def laplacian_table(hs: list[float]) -> None:
    print("\n## Laplacian eigenvalues (first 10 non-zero, lumped mass; quality 30 deg)\n")
    print("| domain | h | V | max rel. error | rate | mesh s | eigs s |")
    print("|---|---|---|---|---|---|---|")
    cases = [
        (
            "unit square, Neumann",
            lambda h: shape_from_polygons(rectangle(1.0, 1.0, h)),
            neumann_square(10),
            "neumann",
        ),
        (
            "unit disk, Neumann",
            lambda h: shape_from_polygons(circle(round(2 * np.pi / h))),
            neumann_disk(10),
            "neumann",
        ),
        (
            "unit disk, Dirichlet",
            lambda h: shape_from_polygons(circle(round(2 * np.pi / h))),
            dirichlet_disk(10),
            "dirichlet",
        ),
        (
            "annulus 0.5<r<1, Neumann",
            lambda h: shape_from_polygons(
                circle(round(2 * np.pi / h)), holes=[circle(round(np.pi / h), 0.5)]
            ),
            neumann_annulus(0.5, 1.0, 10),
            "neumann",
        ),
    ]
    for name, make, ref, bc in cases:
        errs, rows = [], []
        for h in hs:
            t0 = time.perf_counter()
            mesh = mesh_of(make(h), h)
            t1 = time.perf_counter()
            k = len(ref) + (1 if bc == "neumann" else 0)
            w, _ = eigenpairs(mesh, k, boundary=bc)
            t2 = time.perf_counter()
            got = w[1:] if bc == "neumann" else w
            err = float(np.max(np.abs(got / ref - 1)))
            errs.append(err)
            rows.append((h, mesh.n_vertices, err, t1 - t0, t2 - t1))
        for (h, nv, err, tm, te), r in zip(rows, rates(errs, hs)):
            print(f"| {name} | {h:g} | {nv} | {err:.2e} | {r} | {tm:.2f} | {te:.2f} |")


def steklov_table(ns: list[int]) -> None:
    print("\n## BEM Steklov eigenvalues (first 10 non-zero)\n")
    print("| domain | N elements | max rel. error | rate | asymmetry | build+solve s | eigs s |")
    print("|---|---|---|---|---|---|---|")
    cases = [
        ("unit circle", lambda n: shape_from_polygons(circle(n)), disk_steklov(11)[1:]),
        ("circle r=3", lambda n: shape_from_polygons(circle(n, 3.0)), disk_steklov(11, 3.0)[1:]),
        (
            "annulus 0.5<r<1.5",
            lambda n: shape_from_polygons(circle(n, 1.5), holes=[circle(n // 3, 0.5)]),
            annulus_steklov(0.5, 1.5, 11)[1:],
        ),
    ]
    for name, make, ref in cases:
        errs, rows = [], []
        for n in ns:
            shape = make(n)
            t0 = time.perf_counter()
            op = steklov(shape)
            t1 = time.perf_counter()
            w, _ = steklov_eigenpairs(op, 11)
            t2 = time.perf_counter()
            err = float(np.max(np.abs(w[1:] / ref - 1)))
            errs.append(err)
            rows.append((op.n, err, op.asymmetry, t1 - t0, t2 - t1))
        hs = [1.0 / r[0] for r in rows]
        for (n, err, asym, tb, te), r in zip(rows, rates(errs, hs)):
            print(f"| {name} | {n} | {err:.2e} | {r} | {asym:.1e} | {tb:.2f} | {te:.2f} |")


def bem_timing(n: int, repeats: int = 3) -> None:
    """``steklov()`` and ``steklov_eigenpairs(k=20)`` on a circle of ``n`` elements, best
    of ``repeats`` (wall and process CPU seconds, with the load average), then a harmonic
    extension."""
    print(f"\n## BEM at N = {n} elements (unit circle), best of {repeats}\n")
    print(
        f"command: `python benches/operators_bench.py --only bem{' --quick' if n < 5000 else ''}`\n"
    )
    shape = shape_from_polygons(circle(n))
    runs = []
    for _ in range(repeats):
        load = os.getloadavg()[0]
        w0, c0 = time.perf_counter(), time.process_time()
        op = steklov(shape)
        w1 = time.perf_counter()
        w, _ = steklov_eigenpairs(op, 20)
        w2, c2 = time.perf_counter(), time.process_time()
        runs.append((w2 - w0, c2 - c0, w1 - w0, w2 - w1, op.seconds, load))
    best = min(runs, key=lambda r: r[0])
    total, cpu, t_op, t_eig, sec, load = best
    print("| step | seconds (best run) |")
    print("|---|---|")
    print(f"| elements + V, K (exact integrals, Rust) | {sec['build']:.2f} |")
    print(f"| S = V^-1 (I/2 + K) (LAPACK LU, in place) | {sec['solve']:.2f} |")
    print(f"| steklov() total | {t_op:.2f} |")
    print(f"| steklov_eigenpairs(k=20) | {t_eig:.2f} |")
    verdict = "ok" if total < 10.0 else "over"
    print(
        f"| **steklov() + 20 eigenpairs (target < 10 s: {verdict})** | **{total:.2f}** "
        f"(CPU {cpu:.2f} s, load average {load:.2f}) |"
    )
    print("\nall runs (wall s / load): " + ", ".join(f"{r[0]:.2f} / {r[5]:.2f}" for r in runs))
    t2 = time.perf_counter()
    pts = np.random.default_rng(0).uniform(-0.6, 0.6, (10_000, 2))
    ext = harmonic_extension(op, lambda p: p[:, 0] ** 2 - p[:, 1] ** 2, pts)
    t3 = time.perf_counter()
    err = np.abs(ext - (pts[:, 0] ** 2 - pts[:, 1] ** 2)).max()
    print(f"\nharmonic_extension at 10,000 points: {t3 - t2:.2f} s")
    print(
        f"max |lambda_k - k| / k over k = 1..9: "
        f"{np.max(np.abs(w[1:19] / disk_steklov(19)[1:] - 1)):.2e}; "
        f"extension error of x^2 - y^2 at 10,000 points: {err:.2e}"
    )


def bem_vs_fem() -> None:
    print("\n## Square [-1,1]^2 with a square hole [-0.4,0.4]^2: BEM vs FEM Steklov\n")
    print("| n per side | N (BEM) | FEM V | lambda_1..5 BEM | lambda_1..5 FEM | max rel. diff |")
    print("|---|---|---|---|---|---|")
    for n in (20, 40, 80):
        shape = shape_from_polygons(
            [square(n, -1.0, 1.0)], holes=[square(max(4, 2 * n // 5), -0.4, 0.4)]
        )
        wb, _ = steklov_eigenpairs(steklov(shape), 6)
        mesh = triangulate_shape(shape, quality=30, max_area=0.5 * (2.0 / n) ** 2)
        wf, _, _ = fem_steklov_eigenpairs(mesh, 6)
        d = np.max(np.abs(wb[1:] / wf[1:] - 1))
        print(
            f"| {n} | {4 * n + 4 * max(4, 2 * n // 5)} | {mesh.n_vertices} | "
            f"{np.round(wb[1:], 4).tolist()} | {np.round(wf[1:], 4).tolist()} | {d:.2e} |"
        )


def sliver_table() -> None:
    print("\n## Disk + 2e-5 bbox sliver around an isolated stroke\n")
    shape = sliver_shape()
    print("| mesh | V | min off-diag weight sign | lambda_0 | lambda_1..4 | min lambda / max |")
    print("|---|---|---|---|---|---|")
    for name, kw in [
        ("plain CDT (conforming=False)", {"conforming": False}),
        ("CDT + boundary projections (default)", {}),
        ("Triangle quality 20 deg", {"quality": 20}),
    ]:
        mesh = triangulate_shape(shape, **kw)
        L = cotan_laplacian(mesh).tocoo()
        off = L.data[L.row != L.col]
        w, _ = eigenpairs(mesh, 8)
        print(
            f"| {name} | {mesh.n_vertices} | max L_ij = {off.max():.3g} | {w[0]:.1e} | "
            f"{np.round(w[1:5], 4).tolist()} | {w.min() / w.max():.1e} |"
        )
    wf, _, _ = fem_steklov_eigenpairs(triangulate_shape(shape), 5)
    print(f"\nSteklov on the sliver shape, FEM (plain mesh): {np.round(wf[1:], 6).tolist()}")
    for kw in ({"refine": None}, {"max_elements": 1500}, {"max_elements": 4000}):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            op = steklov(shape, **kw)
            w, _ = steklov_eigenpairs(op, 5)
            dt = time.perf_counter() - t0
        notes = "; ".join(str(c.message).split(":")[0] for c in caught) or "-"
        print(
            f"- BEM {kw}: N = {op.n}, lambda = {np.round(w, 6).tolist()}, {dt:.1f} s "
            f"(warnings: {notes})"
        )


def reference_meshes() -> None:
    if not REFERENCE.is_dir():
        return
    print("\n## Meshing the original C++ contours (shared/reference, pre-manifold-fix)\n")
    print(
        "| sketch | samples | V | F | area rel. diff | merged | dropped segs | "
        "projections | samples off-shape | mesh s | 10 eigs s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for f in sorted(REFERENCE.glob("*.json")):
        if f.name.startswith("verification") or f.name.endswith("check.json"):
            continue
        try:
            shape, d = load_reference(f.name)
        except (KeyError, TypeError):
            continue
        if d.get("status") != "ok" or d["n_samples"] > 20000:
            continue
        t0 = time.perf_counter()
        mesh = triangulate_shape(shape, outside="nearest")
        t1 = time.perf_counter()
        eigenpairs(mesh, 10)
        t2 = time.perf_counter()
        i = mesh.info
        print(
            f"| {f.stem} | {d['n_samples']} | {mesh.n_vertices} | {mesh.n_triangles} | "
            f"{mesh.area / d['area'] - 1:.1e} | {i['merged_points']} | "
            f"{i['dropped_segments']} | {i['conforming_points']} | {i['outside_samples']} | "
            f"{t1 - t0:.2f} | {t2 - t1:.2f} |"
        )


SHARED_SKETCH = ROOT.parent / "shared" / "sketches" / "alphacontours-paper"
PIPELINE_SKETCH = "Art_freeform_DR_05_norm_full.svg"


def sketch_pipeline(name: str = PIPELINE_SKETCH, k: int = 50, target: float = 5.0) -> None:
    """Shape, mesh, Laplacian, mass matrix and ``k`` eigenpairs of a real sketch, each step
    timed (skipped without ``../shared``)."""
    path = SHARED_SKETCH / name
    if not path.is_file():
        print(f"\n## Sketch pipeline: skipped ({path} not found)")
        return
    import alphacontours as ac
    from alphacontours.operators import mass_matrix

    print(f"\n## Sketch pipeline: {name}, {k} eigenpairs (lumped mass)\n")
    t = [time.perf_counter()]
    sketch = ac.load(path)
    t.append(time.perf_counter())
    shape = ac.alpha_contours(sketch)
    t.append(time.perf_counter())
    mesh = shape.triangulate()
    t.append(time.perf_counter())
    L = cotan_laplacian(mesh)
    t.append(time.perf_counter())
    M = mass_matrix(mesh)
    t.append(time.perf_counter())
    w, x = eigenpairs(mesh, k)
    t.append(time.perf_counter())
    steps = [
        f"load ({sketch.n_strokes} strokes, {sketch.n_samples} samples)",
        f"alpha contours ({len(shape.contours)} contours, "
        f"{sum(len(s) for s in shape.strokes)} stroke samples)",
        f"triangulate ({mesh.n_vertices} vertices, {mesh.n_triangles} triangles, "
        f"{mesh.info['conforming_rounds']} conforming rounds)",
        f"cotan Laplacian ({L.nnz} non-zeros)",
        "mass matrix",
        f"eigenpairs(k={k}) ({int(np.sum(w == 0))} components; lambda_max {w.max():.3g})",
    ]
    print("| step | seconds |")
    print("|---|---|")
    for s, a, b in zip(steps, t[:-1], t[1:]):
        print(f"| {s} | {b - a:.2f} |")
    total = t[-1] - t[0]
    verdict = "ok" if total < target else "over"
    print(f"| **total** (target < {target:g} s: {verdict}) | **{total:.2f}** |")
    import scipy.sparse as sp

    c = sp.triu(L, k=1).tocoo()
    d = x[c.row] - x[c.col]
    energy = np.einsum("e,ej,ej->j", -c.data, d, d)  # x^T L x edge by edge
    resid = np.abs(energy - w).max() / max(w.max(), 1e-300)
    orth = np.abs(x.T @ (M @ x) - np.eye(k)).max()
    print(
        f"\nmin eigenvalue {w.min():.3g}; max |x^T L x - lambda| / lambda_max = {resid:.1e}; "
        f"max |X^T M X - I| = {orth:.1e}"
    )


SECTIONS = ("laplacian", "steklov", "bem", "fem", "sliver", "reference", "sketch")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sweeps")
    ap.add_argument(
        "--only",
        default=",".join(SECTIONS),
        metavar="S1,S2",
        help=f"sections to run, among {', '.join(SECTIONS)} (default: all)",
    )
    args = ap.parse_args()
    only = {s.strip() for s in args.only.split(",") if s.strip()}
    if only - set(SECTIONS):
        ap.error(f"unknown sections: {', '.join(sorted(only - set(SECTIONS)))}")
    print("# alphacontours operators bench\n")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    hs = [0.1, 0.05, 0.025] if args.quick else [0.1, 0.05, 0.025, 0.0125]
    ns = [64, 128, 256] if args.quick else [64, 128, 256, 512, 1024]
    if "laplacian" in only:
        laplacian_table(hs)
    if "steklov" in only:
        steklov_table(ns)
    if "bem" in only:
        bem_timing(2000 if args.quick else 5000)
    if "fem" in only:
        bem_vs_fem()
    if "sliver" in only:
        sliver_table()
    if "reference" in only:
        reference_meshes()
    if "sketch" in only:
        sketch_pipeline()


if __name__ == "__main__":
    main()
