"""The sketch-level functional map (paper Sec. 7): :func:`fmap_sketches` runs the alpha
line search of Eq. 1 over shapes, meshes, kept pieces, spectral bases and maps
(:mod:`.fmaps`, :mod:`.fmap_prior`), and returns a :class:`FmapResult`."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import AlphaContoursError, SketchError
from .fmap_prior import (
    DEFAULT_MIN_PIECE_SHARE,
    align_frames,
    frame_features,
    interior_points,
    main_pieces,
    map_quality,
    parse_landmarks,
)
from .fmaps import (
    DEFAULT_K,
    DEFAULT_MIN_HIT_SHARE,
    DEFAULT_N_ALPHAS,
    DEFAULT_PRIOR_WEIGHT,
    FunctionalMap,
    functional_map,
    spectral_basis,
)
from .pieces import resolve_min_area, select_pieces

if TYPE_CHECKING:
    from .sketch import Sketch

__all__ = ["FmapResult", "automatic_alpha", "fmap_sketches"]


def automatic_alpha(
    sketch: Sketch, step: float | None = None, preprocess: bool | str = True
) -> float:
    """The automatic alpha of ``sketch`` with the preprocessing ``preprocess`` (as for
    :func:`~alphacontours.alpha_contours`): that of the curves the shape is built on.

    Parameters
    ----------
    sketch : Sketch
    step : float, optional
        Resampling step in sketch units (ignored with ``preprocess="none"``).
    preprocess : bool or {"paper", "original", "none"}

    Returns
    -------
    float
        Sketch units.
    """
    from . import _core
    from .sketch import alpha_contours

    if preprocess is True or preprocess == "paper":
        return float(sketch.automatic_alpha(step))
    if preprocess == "original":
        pre = sketch.preprocess(step, preprocessing="original", insert_intersections=False)
        return float(_core.automatic_alpha(pre.curves))
    if preprocess is False or preprocess == "none":  # the core's own choice on the curves
        return float(alpha_contours(sketch, preprocess=False).alpha)
    raise SketchError(
        f"preprocess: expected True, False, 'paper', 'original' or 'none', got {preprocess!r}"
    )


@dataclass
class FmapResult:
    """Result of :func:`fmap_sketches`.

    Attributes
    ----------
    alpha : (float, float)
        The chosen alphas of sketch 1 and sketch 2 (sketch units).
    factor : float or None
        The chosen alpha as a multiple of the automatic alphas (None when absolute alphas
        were given).
    alphas : list of (float, float)
        Every alpha pair of the line search.
    energy : (n_alphas,) float64
        Eq. 1's commutativity energy per alpha pair (unit-area eigenvalues; NaN where the
        shapes could not be built).
    relative_energy : (n_alphas,) float64
        :func:`relative_commutativity_energy` per alpha pair: what ranks the alphas.
    hit_share : (n_alphas,) float64
        Per alpha pair, the share of sketch 2's stroke samples that are the image of some
        sample of sketch 1 (see :func:`~alphacontours.fmap_prior.map_quality`); NaN for
        the alphas ranked after the chosen one (their correspondence is not computed).
    chosen : int
        Index of the chosen alpha pair.
    C : (k, k) float64
        Functional map from sketch 1 to sketch 2 at the chosen alpha.
    correspondence : (N1,) int64
        For each stroke sample of sketch 1 (``points1``), the index of a stroke sample of
        sketch 2 (into ``points2``).
    correspondence21 : (N2,) int64
        For each stroke sample of sketch 2, the index of a stroke sample of sketch 1.
    points1, points2 : (N_i, 2) float64
        The (preprocessed) stroke samples, flattened in stroke order.
    stroke_offsets1, stroke_offsets2 : (n_i + 1,) int64
        Stroke ``s`` of sketch ``i`` is ``points_i[offsets[s]:offsets[s + 1]]``.
    shape1, shape2 : SketchShape
    fmap : FunctionalMap
        The map at the chosen alpha (bases, candidates).
    automatic_alpha : (float, float)
    k : int
    quality : dict
        :func:`~alphacontours.fmap_prior.map_quality` of ``correspondence``
        (``"hit_share"``, ``"median_deviation"``, ``"p90_deviation"``).
    pieces : list of dict
        Per alpha pair and sketch, ``{"pieces", "kept", "dropped_area_share", "holes",
        "area"}``: the mesh's pieces, those kept for the basis, the share of the area
        left out, the shape's holes (after ``fill_holes``), the kept mesh's area (sketch
        units squared).
    landmarks : (m, 2, 2) float64 or None
    timings : dict of str to float
        Seconds: ``"shapes"``, ``"meshes"``, ``"bases"``, ``"maps"``, ``"correspondence"``,
        ``"total"``.
    warnings : list of str
    """

    alpha: tuple[float, float]
    factor: float | None
    alphas: list[tuple[float, float]]
    energy: np.ndarray
    C: np.ndarray
    correspondence: np.ndarray
    correspondence21: np.ndarray
    points1: np.ndarray
    points2: np.ndarray
    stroke_offsets1: np.ndarray
    stroke_offsets2: np.ndarray
    shape1: Any
    shape2: Any
    fmap: FunctionalMap
    automatic_alpha: tuple[float, float]
    k: int
    relative_energy: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hit_share: np.ndarray = field(default_factory=lambda: np.zeros(0))
    chosen: int = 0
    quality: dict[str, float] = field(default_factory=dict)
    pieces: list[list[dict[str, Any]]] = field(default_factory=list)
    landmarks: np.ndarray | None = None
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def best_index(self) -> int:
        """Index of the chosen alpha in :attr:`alphas` (same as :attr:`chosen`)."""
        return int(self.chosen)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (see :func:`save_correspondence`)."""

        def num(v: float) -> float | None:
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "alpha": [float(a) for a in self.alpha],
            "factor": None if self.factor is None else float(self.factor),
            "automatic_alpha": [float(a) for a in self.automatic_alpha],
            "k": int(self.k),
            "alphas": [[float(a), float(b)] for a, b in self.alphas],
            "energies": [num(e) for e in self.energy],
            "relative_energies": [num(e) for e in self.relative_energy],
            "hit_shares": [num(e) for e in self.hit_share],
            "pieces": [[dict(d) for d in row] for row in self.pieces],
            "energy": num(self.energy[self.best_index]),
            "quality": {k: num(v) for k, v in self.quality.items()},
            "landmarks": None if self.landmarks is None else self.landmarks.tolist(),
            "points1": self.points1.tolist(),
            "points2": self.points2.tolist(),
            "stroke_offsets1": self.stroke_offsets1.tolist(),
            "stroke_offsets2": self.stroke_offsets2.tolist(),
            "correspondence": self.correspondence.tolist(),
            "correspondence21": self.correspondence21.tolist(),
            "C": self.C.tolist(),
            "timings": {k: float(v) for k, v in self.timings.items()},
            "warnings": list(self.warnings),
        }


def _flatten(strokes: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    sizes = [len(s) for s in strokes]
    pts = (
        np.concatenate([np.asarray(s, dtype=np.float64) for s in strokes])
        if strokes
        else (np.zeros((0, 2)))
    )
    return pts, np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)


def _alpha_pairs(
    alphas: int | Sequence[float] | Sequence[Sequence[float]] | None,
    n_alphas: int,
    auto: tuple[float, float],
) -> tuple[list[tuple[float, float]], list[float] | None]:
    if alphas is None or isinstance(alphas, (int, np.integer)):
        n = int(n_alphas if alphas is None else alphas)
        if n < 1:
            raise SketchError(f"n_alphas must be >= 1, got {n}")
        factors = [1.0] if n == 1 else np.linspace(1.0, 2.0, n).tolist()
        return [(f * auto[0], f * auto[1]) for f in factors], factors
    pairs = []
    for a in alphas:
        if np.ndim(a) == 0:
            pair = (float(a), float(a))
        else:
            vals = [float(x) for x in a]
            if len(vals) != 2:
                raise SketchError(f"alphas: expected numbers or pairs, got {a!r}")
            pair = (vals[0], vals[1])
        if not all(math.isfinite(x) and x > 0 for x in pair):
            raise SketchError(f"alphas: expected positive numbers, got {a!r}")
        pairs.append(pair)
    if not pairs:
        raise SketchError("alphas: empty list")
    return pairs, None


def fmap_sketches(
    sketch1: Sketch | Sequence[object],
    sketch2: Sketch | Sequence[object],
    alphas: int | Sequence[float] | Sequence[Sequence[float]] | None = None,
    *,
    n_alphas: int = DEFAULT_N_ALPHAS,
    k: int = DEFAULT_K,
    k0: int | None = None,
    k_screen: int = 10,
    n_keep: int = 2,
    step: int = 1,
    n_samples: int | None = 600,
    bijective: bool = True,
    signs: str = "auto",
    init: str = "frame",
    landmarks: Any = None,
    prior_weight: float = DEFAULT_PRIOR_WEIGHT,
    min_piece_share: float = DEFAULT_MIN_PIECE_SHARE,
    min_hit_share: float = DEFAULT_MIN_HIT_SHARE,
    sketch_step: float | tuple[float | None, float | None] | None = None,
    preprocess: bool | str = True,
    fill_holes: bool = False,
    keep: str = "all",
    min_area: float | str = 0.0,
    verbose: bool = False,
) -> FmapResult:
    """Functional map and stroke-sample correspondence between two sketches, with the
    paper's alpha line search (Sec. 7, Eq. 1).

    For every alpha pair: both shapes (with the pieces chosen by ``fill_holes``,
    ``keep`` and ``min_area``, :func:`~alphacontours.pieces.select_pieces`, as the other
    applications), their meshes, the pieces kept for the basis
    (:func:`~alphacontours.fmap_prior.main_pieces`: pieces under ``min_piece_share`` of
    the area are dropped, their samples follow the nearest kept vertex), the spectral
    bases and the map (:func:`functional_map`). The alphas are ranked by
    :func:`relative_commutativity_energy` (Eq. 1 relative to the spectra, comparable
    across alphas and shapes), among the maps that hit at least ``min_hit_share`` of
    sketch 2's samples when there are any; a warning says when the chosen map is below
    it (a collapsed map). The stroke correspondence (a nearest-neighbour search over
    every stroke sample, the costly step) is computed only for the alphas this ranking
    reaches: in increasing relative energy until one hits enough samples.

    Parameters
    ----------
    sketch1, sketch2 : Sketch or sequences of (n_i, 2) arrays
    alphas : None, int, sequence of floats, or sequence of (alpha1, alpha2) pairs
        ``None`` / an int ``n``: ``n_alphas`` / ``n`` factors evenly spaced in ``[1, 2]``
        times each sketch's own automatic alpha (the paper's ``[alpha', 2 alpha']``;
        per-sketch, so the search does not depend on the sketches' units). A sequence of
        floats: those absolute alphas, used for both sketches; of pairs: one alpha per
        sketch.
    n_alphas : int
        Number of alphas when ``alphas`` is None (5).
    k : int
        Size of the functional map (30).
    k0 : int, optional
        Size of the initial map (default 10 with the frame prior, 4 with sign search).
    k_screen, n_keep, step, n_samples, bijective, signs
        See :func:`functional_map` and :func:`zoomout`.
    init : {"frame", "signs"}
        ``"frame"`` (default): start from the sketches' common frame
        (:func:`~alphacontours.fmap_prior.frame_features`: bounding boxes of the stroke
        samples onto each other, or the transform fitted to ``landmarks``), and keep it as
        a weak prior (``prior_weight``) in the pointwise maps. ``"signs"``: the purely
        intrinsic search over sign patterns of the first eigenfunctions (blind to the
        shapes' symmetries; it swaps head and tail of the paper's fox).
    landmarks : (m, 4) or (m, 2, 2) array, optional
        Pairs ``(x1, y1, x2, y2)``: a point of sketch 1 (its file's coordinates) and its
        image on sketch 2. They set the common frame (1 pair: translation with the boxes'
        scaling, 2: similarity, 3+: affine) and imply ``init="frame"``.
    prior_weight : float
        Weight of the frame positions (units of the box) against the eigenfunctions (unit
        RMS) in every pointwise map (1.0; 0: the frame only starts the refinement).
    min_piece_share : float
        Pieces of a mesh with less than this share of its area are left out of the
        spectral basis (0.01; 0 keeps all).
    min_hit_share : float
        A map hitting a smaller share of sketch 2's samples is degenerate (0.2): avoided
        by the line search when possible, else warned about.
    sketch_step : float or pair, optional
        Resampling step(s) of the sketches in sketch units (default: 0.5 % of each
        bounding-box diagonal).
    preprocess : bool or {"paper", "original", "none"}
        Stroke preprocessing, as for :func:`~alphacontours.alpha_contours` (``True``: the
        paper's; ``"none"`` / ``False``: the strokes are already preprocessed curves).
        The automatic alphas are those of the preprocessed curves.
    fill_holes : bool
        Fill every hole of both shapes before meshing (default False).
    keep : {"all", "largest"}
        Keep every piece of each shape (default) or only its largest one.
    min_area : float or str
        Drop the pieces of each shape smaller than this (sketch units squared of that
        sketch; ``"P%"``: P percent of the shape's area). Default 0. The strokes of
        dropped pieces are dropped with them (:func:`~alphacontours.pieces.select_pieces`).
    verbose : bool
        Print one line per alpha.

    Returns
    -------
    FmapResult
        ``.alpha`` (the chosen pair), ``.C``, ``.correspondence`` (for each stroke sample
        of sketch 1 the index of a stroke sample of sketch 2), ``.energy`` /
        ``.relative_energy`` / ``.hit_share`` (per alpha; ``hit_share`` is NaN for the
        alphas ranked after the chosen one, whose correspondence was not needed),
        ``.quality``.

    Raises
    ------
    SketchError
        Bad input.
    AlphaContoursError
        No alpha of the search gave two usable shapes.
    """
    from ._progress import progress
    from .sketch import _as_sketch, alpha_contours

    t_start = time.perf_counter()
    sk1, sk2 = _as_sketch(sketch1), _as_sketch(sketch2)
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise SketchError(f"k must be a positive integer, got {k!r}")
    if init not in ("frame", "signs"):
        raise SketchError(f"init must be 'frame' or 'signs', got {init!r}")
    lms = None if landmarks is None else parse_landmarks(landmarks)
    use_prior = init == "frame" or lms is not None
    if k0 is None:
        k0 = 10 if use_prior else 4
    if not (0.0 <= float(min_hit_share) <= 1.0):
        raise SketchError(f"min_hit_share must be in [0, 1], got {min_hit_share}")
    if keep not in ("all", "largest"):
        raise SketchError(f"keep must be 'all' or 'largest', got {keep!r}")
    resolve_min_area(min_area, 1.0)  # bad values fail before any work
    pieces_kw = {"fill_holes": bool(fill_holes), "keep": keep, "min_area": min_area}
    steps = sketch_step if isinstance(sketch_step, tuple) else (sketch_step, sketch_step)
    auto = (
        automatic_alpha(sk1, steps[0], preprocess),
        automatic_alpha(sk2, steps[1], preprocess),
    )
    pairs, factors = _alpha_pairs(alphas, n_alphas, auto)
    timings = dict.fromkeys(("shapes", "meshes", "bases", "maps", "correspondence"), 0.0)
    warnings: list[str] = []
    n = len(pairs)
    energies, rel, hits = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    runs: dict[int, dict[str, Any]] = {}
    alignment: np.ndarray | None = None  # sketch 1 onto 2, from the first alpha's shapes
    align_info: dict[str, float] = {}
    pieces_info: list[list[dict[str, Any]]] = []
    for i, (a1, a2) in enumerate(progress(pairs, desc="fmap: alphas", total=n)):
        pieces_info.append([])
        try:
            t0 = time.perf_counter()
            shapes = [
                select_pieces(
                    alpha_contours(sk, alpha=a, step=st, preprocess=preprocess), **pieces_kw
                )
                for sk, a, st in ((sk1, a1, steps[0]), (sk2, a2, steps[1]))
            ]
            t1 = time.perf_counter()
            meshes = [s.triangulate(outside="nearest") for s in shapes]
            kept = [main_pieces(m, min_piece_share) for m in meshes]
            t2 = time.perf_counter()
            bases = [spectral_basis(pc.mesh, k) for pc in kept]
            t3 = time.perf_counter()
            sv = [np.concatenate(pc.mesh.stroke_vertices).astype(np.int64) for pc in kept]
            prior = None
            if use_prior:
                if lms is None and alignment is None:
                    alignment, align_info = align_frames(*map(interior_points, shapes))
                prior = frame_features(
                    kept[0].mesh.vertices,
                    kept[1].mesh.vertices,
                    np.concatenate(shapes[0].strokes),
                    np.concatenate(shapes[1].strokes),
                    lms,
                    alignment,
                )
            fm = functional_map(
                bases[0],
                bases[1],
                k,
                k0=k0,
                k_screen=k_screen,
                n_keep=n_keep,
                step=step,
                n_samples=n_samples,
                bijective=bijective,
                signs=signs,
                prior=prior,
                prior_weight=prior_weight,
            )
            t4 = time.perf_counter()
        except AlphaContoursError as e:
            warnings.append(f"alpha ({a1:.6g}, {a2:.6g}): skipped ({e})")
            continue
        timings["shapes"] += t1 - t0
        timings["meshes"] += t2 - t1
        timings["bases"] += t3 - t2
        timings["maps"] += t4 - t3
        for j, (m, pc, sh) in enumerate(zip(meshes, kept, shapes)):
            n_out = m.info.get("outside_samples", 0)
            if n_out:
                warnings.append(
                    f"alpha ({a1:.6g}, {a2:.6g}): {n_out} stroke sample(s) of sketch {j + 1} "
                    "outside the meshed shape, snapped to the nearest vertex"
                )
            pieces_info[-1].append(
                {
                    "pieces": pc.n_pieces,
                    "kept": pc.n_kept,
                    "dropped_area_share": pc.dropped_area_share,
                    "holes": len(sh.interiors),
                    "area": float(pc.mesh.area),
                }
            )
        energies[i] = fm.energy
        rel[i] = fm.relative_energy
        if verbose:
            f = "" if factors is None else f" (x{factors[i]:.3g})"
            pc = " / ".join(f"{p.n_kept} of {p.n_pieces}" for p in kept)
            print(
                f"alpha {a1:.6g} / {a2:.6g}{f}: relative energy {rel[i]:.4g} (Eq. 1 "
                f"{fm.energy:.4g}), pieces {pc}, {t4 - t0:.2f} s"
            )
        runs[i] = {"shapes": shapes, "kept": kept, "fmap": fm, "sv": sv}
    if not runs:
        raise AlphaContoursError(
            "fmap_sketches: no alpha gave two usable shapes: " + "; ".join(warnings),
            stage="fmap",
        )
    # the stroke correspondence of the alphas in increasing relative energy, until one
    # hits enough of sketch 2's samples: the same choice as the smallest energy among
    # the non-degenerate maps (else among all), without the correspondence of the rest
    ranked = sorted(runs, key=lambda i: (rel[i] if math.isfinite(rel[i]) else math.inf, i))
    chosen = ranked[0]
    t0 = time.perf_counter()
    for i in ranked:
        fm_i, sv_i = runs[i]["fmap"], runs[i]["sv"]
        runs[i]["corr12"], runs[i]["corr21"] = fm_i.pointwise_both(sv_i[0], sv_i[1])
        hits[i] = len(np.unique(runs[i]["corr12"])) / max(len(sv_i[1]), 1)
        if verbose:
            a1, a2 = pairs[i]
            print(f"alpha {a1:.6g} / {a2:.6g}: hits {100 * hits[i]:.0f} % of the samples")
        if hits[i] >= min_hit_share:
            chosen = i
            break
    run = runs[chosen]
    fm = run["fmap"]
    shape1, shape2 = run["shapes"]
    p1, off1 = _flatten(shape1.strokes)
    p2, off2 = _flatten(shape2.strokes)
    corr12, corr21 = run["corr12"], run["corr21"]
    timings["correspondence"] += time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start
    quality = map_quality(p1, p2, corr12)
    for j, sh in enumerate((shape1, shape2)):
        warnings += [f"sketch {j + 1}: {w}" for w in sh.warnings if w.startswith("pieces:")]
    if align_info.get("rotation_deg", 0.0) != 0.0:
        warnings.append(
            f"the sketches' frames differ: sketch 1 is laid onto sketch 2 rotated by "
            f"{align_info['rotation_deg']:.1f} degrees (give landmarks to set it)"
        )
    if hits[chosen] < min_hit_share:
        warnings.append(
            f"degenerate map: the correspondence hits only {100 * hits[chosen]:.1f} % of "
            f"sketch 2's {len(p2)} samples (below {100 * min_hit_share:g} % at every alpha "
            "tried); try landmarks (--landmark X1,Y1,X2,Y2), other alphas or a larger k"
        )
    return FmapResult(
        alpha=pairs[chosen],
        factor=None if factors is None else float(factors[chosen]),
        alphas=pairs,
        energy=energies,
        C=fm.C,
        correspondence=corr12,
        correspondence21=corr21,
        points1=p1,
        points2=p2,
        stroke_offsets1=off1,
        stroke_offsets2=off2,
        shape1=shape1,
        shape2=shape2,
        fmap=fm,
        automatic_alpha=(float(auto[0]), float(auto[1])),
        k=int(fm.C.shape[0]),
        relative_energy=rel,
        hit_share=hits,
        chosen=int(chosen),
        quality=quality,
        pieces=pieces_info,
        landmarks=lms,
        timings=timings,
        warnings=warnings,
    )
