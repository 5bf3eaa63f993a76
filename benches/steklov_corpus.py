"""What :func:`alphacontours.steklov.sketch_steklov` does to every corpus sketch: the
regularization radius it ends at (in units of alpha), the builds it took, the area change,
the element count and the smallest of the ``c + 10`` lowest eigenvalues over the largest
(``c`` components; below ``-1e-8``: not positive semi-definite).

    python benches/steklov_corpus.py [--only NAME,...] [--max-elements 3000] [--json F]

About 6 minutes for the 59 ``.svg`` / ``.scap`` sketches on 2 cores. Runs the
``alphacontours`` on ``sys.path`` (``PYTHONPATH=python`` for the checkout).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
import warnings

import numpy as np
from _corpus import SKETCHES, sketch_files


def measure(path, max_elements: int) -> dict:
    import alphacontours as ac

    # (not `alphacontours.steklov`: the package's top level has a function of that name)
    st = importlib.import_module("alphacontours.steklov")
    builds = []
    regularize = st.regularize_shape

    def counted(shape, radius):
        builds.append(radius)
        return regularize(shape, radius)

    st.regularize_shape = counted
    try:
        shape = ac.alpha_contours(ac.load(path))
        t = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            built = st.sketch_steklov(shape, max_elements=max_elements)
            op = built.operator
            c = op.kernel.shape[1]
            w, _ = st.steklov_eigenpairs(op, min(op.n, c + 10))
        seconds = time.perf_counter() - t
    finally:
        st.regularize_shape = regularize
    return {
        "sketch": f"{path.parent.name}/{path.name}",
        "radius_alpha": built.radius / shape.alpha,
        "builds": len(builds),
        "area_change": built.domain.area / shape.area - 1,
        "elements": op.n,
        "components": c,
        "min_eig_ratio": float(w.min() / w.max()),
        "indefinite_warning": any("not positive semi-definite" in str(m.message) for m in caught),
        "seconds": seconds,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", help="comma-separated sketch names or stems")
    ap.add_argument("--max-elements", type=int, default=3000)
    ap.add_argument("--json", help="write the rows to this file")
    a = ap.parse_args()
    if not SKETCHES.is_dir():
        print(f"no corpus at {SKETCHES}", file=sys.stderr)
        return 2
    rows = []
    print("| sketch | radius / alpha | builds | area change | elements | min eig / max | s |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for path in sketch_files(a.only):
        r = measure(path, a.max_elements)
        rows.append(r)
        print(
            f"| {r['sketch']} | {r['radius_alpha']:.3g} | {r['builds']} | "
            f"{100 * r['area_change']:+.2f} % | {r['elements']} | {r['min_eig_ratio']:.2g} | "
            f"{r['seconds']:.1f} |",
            flush=True,
        )
    raised = [r for r in rows if r["radius_alpha"] > 0.05 * (1 + 1e-9)]
    areas = np.abs([r["area_change"] for r in rows])
    print(
        f"\n{len(rows)} sketches; radius raised on {len(raised)} (largest "
        f"{max((r['radius_alpha'] for r in rows), default=0):.3g} alpha); builds up to "
        f"{max((r['builds'] for r in rows), default=0)}; |area change| < 5 % on "
        f"{int((areas < 0.05).sum())}, largest {100 * areas.max():.1f} %; indefinite: "
        f"{sum(r['indefinite_warning'] or r['min_eig_ratio'] < -1e-8 for r in rows)}"
    )
    if a.json:
        from alphacontours._files import atomic_write

        atomic_write(a.json, json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
