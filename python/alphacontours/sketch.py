"""The input sketch and the main entry point, :func:`alpha_contours`.

Conventions
-----------
Coordinates are in the sketch's own units and frame: for SVG files that is the SVG user
space (x to the right, **y down**) with every transform applied; ``.scap`` and ``.m`` files
use their own pixel coordinates. Nothing is rescaled or flipped.
"""

from __future__ import annotations

import decimal
import itertools
import json
import math
import numbers
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from . import _core
from ._checks import check_positive as _check_positive
from ._typing import PathLike
from .errors import SketchError

if TYPE_CHECKING:
    from .options import ShapeOptions
    from .shape import SketchShape

T = TypeVar("T")

#: Default resampling step, as a fraction of the bounding-box diagonal (the paper's 0.5 %).
DEFAULT_STEP_FRACTION = 0.005

def _prefix(source: str | None) -> str:
    return f"{source}: " if source else ""


def _as_flag(value: object) -> bool:
    """A per-stroke boolean (``closed``): a Python or numpy bool or integer 0/1."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and int(value) in (0, 1):
        return bool(value)
    raise ValueError(f"expected true/false, got {value!r}")


def _as_cluster_id(value: object) -> int:
    """A per-stroke cluster id: an integer (or an integral float), ``-1`` for none."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"expected an integer cluster id, got {value!r}")
    if isinstance(value, (int, np.integer)):
        return _in_cluster_range(int(value))
    if isinstance(value, (float, np.floating)) and np.isfinite(value) and float(value).is_integer():
        if not (_CLUSTER_MIN <= value < _CLUSTER_MAX):
            raise ValueError(f"cluster id {value!r} is out of range (a 64-bit integer)")
        return int(value)
    raise ValueError(f"expected an integer cluster id, got {value!r}")


#: Cluster ids are signed 64-bit integers in the core.
_CLUSTER_MIN, _CLUSTER_MAX = -(2**63), 2**63 - 1


def _in_cluster_range(v: int) -> int:
    if not (_CLUSTER_MIN <= v <= _CLUSTER_MAX):
        raise ValueError(f"cluster id {v} is out of range (a 64-bit integer)")
    return v


def _as_per_stroke(
    values: object, name: str, convert: Callable[[object], T], source: str | None
) -> list[T]:
    """``values`` (one per stroke: a list or a 1-D array) converted one by one, or a
    :class:`SketchError` naming the list and the stroke."""
    if isinstance(values, np.ndarray):
        if values.ndim != 1:
            raise SketchError(
                f"{_prefix(source)}{name}: expected a 1-D array (one value per stroke), "
                f"got shape {values.shape}"
            )
        values = values.tolist()
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise SketchError(
            f"{_prefix(source)}{name}: expected a list with one value per stroke, "
            f"got {type(values).__name__}"
        )
    out = []
    for i, v in enumerate(values):
        try:
            out.append(convert(v))
        except (TypeError, ValueError, OverflowError) as e:
            raise SketchError(f"{_prefix(source)}stroke {i}: {name}: {e}") from None
    return out


#: numpy dtype kinds that are coordinates: floats, signed and unsigned integers.
_NUMERIC_KINDS = "fiu"
_DTYPE_KIND_NAMES = {
    "b": "booleans",
    "M": "dates/times (datetime64)",
    "m": "time differences (timedelta64)",
    "U": "strings",
    "S": "byte strings",
    "V": "structured records",
    "c": "complex numbers",
}


def _is_coordinate_type(t: type) -> bool:
    """Python types accepted as one coordinate: real numbers (int, float, numpy numbers,
    Fraction, Decimal), not bool, str, bytes, datetime, None, ..."""
    if t is float or t is int:
        return True
    if issubclass(t, (bool, np.bool_)):
        return False
    return issubclass(t, (numbers.Real, decimal.Decimal))


def _coordinate_type_error(values: object) -> str | None:
    """What is wrong with the element types of ``values`` (a list of rows, or an object
    array), or None when every element is a real number (not a bool)."""
    try:
        if isinstance(values, np.ndarray):
            types = set(map(type, values.ravel()))
        else:
            types = set(map(type, itertools.chain.from_iterable(values)))  # type: ignore[arg-type]
    except TypeError:
        return None  # not a list of rows: the shape check says what is wrong
    bad = sorted((t for t in types if not _is_coordinate_type(t)), key=lambda t: t.__name__)
    if not bad:
        return None
    return "expected real numbers as coordinates, got " + ", ".join(t.__name__ for t in bad)


def _as_stroke_array(data: object, index: int, source: str | None, copy: bool = True) -> np.ndarray:
    """One stroke as a C-contiguous ``(n, 2)`` float64 array (a copy: the Sketch owns
    its arrays; ``copy=False``: the input array itself when it is one already), or a
    :class:`SketchError` that states the expected and the actual shape. Finiteness is
    checked by the caller, over all strokes at once (:func:`_check_finite`).
    """
    # Fast paths: an (n, 2) float64 array, or a list of pairs of real numbers. Strings,
    # booleans, dates and None are not coordinates, even where numpy would convert them.
    if isinstance(data, np.ndarray):
        if data.dtype == np.float64 and data.ndim == 2 and data.shape[1] == 2:
            return np.array(data, order="C") if copy else np.ascontiguousarray(data)
    elif isinstance(data, list):
        where = f"{_prefix(source)}stroke {index}"
        bad = _coordinate_type_error(data)
        if bad is not None:
            raise SketchError(f"{where}: {bad}")
        try:
            a = np.array(data, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            a = None  # the general path below says what is wrong
        if a is not None and a.ndim == 2 and a.shape[1] == 2:
            return a
    where = f"{_prefix(source)}stroke {index}"
    try:
        raw = np.asarray(data)
    except (TypeError, ValueError, OverflowError) as e:
        raise SketchError(f"{where}: expected an (n, 2) array of numbers ({e})") from None
    kind = raw.dtype.kind
    if kind == "c":
        raise SketchError(f"{where}: expected real coordinates, got complex numbers")
    if kind in _DTYPE_KIND_NAMES:
        raise SketchError(
            f"{where}: expected real numbers as coordinates, got an array of "
            f"{_DTYPE_KIND_NAMES[kind]} ({raw.dtype})"
        )
    bad = _coordinate_type_error(raw) if kind == "O" else None
    if bad is not None:
        raise SketchError(f"{where}: {bad}")
    try:
        a = np.array(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise SketchError(f"{where}: expected an (n, 2) array of numbers ({e})") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise SketchError(f"{where}: expected an (n, 2) array, got shape {a.shape}")
    return np.ascontiguousarray(a)


def _check_finite(strokes: list[np.ndarray], source: str | None) -> None:
    """A :class:`SketchError` naming the first stroke and sample with a NaN or infinite
    coordinate (one vectorised check over all strokes, then a search on failure)."""
    if not strokes or np.isfinite(np.concatenate(strokes)).all():
        return
    for i, a in enumerate(strokes):
        ok = np.isfinite(a).all(axis=1)
        if not ok.all():
            bad = int(np.flatnonzero(~ok)[0])
            raise SketchError(
                f"{_prefix(source)}stroke {i}: non-finite coordinate (NaN or infinity) at "
                f"sample {bad}: {a[bad].tolist()}"
            )


def _corner_angle(value: object) -> float | None:
    """``corner_angle`` for the core: None (the preset's rule), -1.0 (off, from False)
    or an angle in degrees in [0, 180)."""
    if value is None:
        return None
    if value is False:
        return -1.0
    if isinstance(value, bool):
        raise SketchError("corner_angle: expected None, False or an angle in degrees, got True")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SketchError(
            f"corner_angle: expected None, False or an angle in degrees, got {value!r}"
        ) from None
    if not (math.isfinite(v) and 0 <= v < 180):
        raise SketchError(f"corner_angle: expected an angle in [0, 180) degrees, got {value!r}")
    return v


@dataclass
class Preprocessed:
    """Result of :meth:`Sketch.preprocess`.

    Attributes
    ----------
    curves : list of (n_i, 2) float64 arrays
        The preprocessed curves; a closed curve repeats its first point at the end.
    step : float
        The absolute resampling step used, in sketch units.
    warnings : list of str
        What was dropped or fixed (one-point strokes, ...).
    """

    curves: list[np.ndarray]
    step: float
    warnings: list[str] = field(default_factory=list)

    @property
    def n_samples(self) -> int:
        """Total number of samples over all curves."""
        return int(sum(len(c) for c in self.curves))


class Sketch:
    """A vector sketch: a list of strokes, each a polyline of ``(x, y)`` samples.

    Use :func:`alphacontours.load` to read a file and :meth:`from_polylines` to wrap arrays.
    The constructor validates its input once: every stroke must be an ``(n, 2)`` array of
    finite numbers.

    Attributes
    ----------
    strokes : list of (n_i, 2) float64 arrays
        The raw samples, in the file's own coordinates (SVG: y down, transforms applied).
    closed : list of bool
        ``closed[i]``: stroke ``i`` is a closed loop (its first point need not be repeated).
    clusters : list of int
        Cluster id of each stroke (``.scap`` files), ``-1`` when unknown.
    source : str or None
        The file the sketch was read from, if any (used in error messages).
    """

    def __init__(
        self,
        strokes: Sequence[object],
        closed: bool | Sequence[bool] | None = None,
        clusters: Sequence[int] | None = None,
        source: PathLike | None = None,
    ) -> None:
        self._init(strokes, closed, clusters, source, copy=True)

    @classmethod
    def _borrowing(cls, strokes: Sequence[object]) -> Sketch:
        """A sketch of ``strokes`` (as :meth:`from_polylines`) that uses the input arrays
        themselves where they are C-contiguous ``(n, 2)`` float64 arrays: for a sketch that
        only lives during one call which copies the samples anyway (:func:`alpha_contours`).
        """
        sk = cls.__new__(cls)
        sk._init(strokes, None, None, None, copy=False)
        return sk

    def _init(
        self,
        strokes: Sequence[object],
        closed: bool | Sequence[bool] | None,
        clusters: Sequence[int] | None,
        source: PathLike | None,
        copy: bool,
    ) -> None:
        self.source: str | None = None if source is None else os.fspath(source)
        if isinstance(strokes, np.ndarray) and strokes.ndim == 2:
            raise SketchError(
                f"{_prefix(self.source)}expected a list of (n, 2) arrays (one per stroke), "
                f"got one array of shape {strokes.shape}; wrap it in a list for a single stroke"
            )
        self.strokes: list[np.ndarray] = [
            _as_stroke_array(s, i, self.source, copy) for i, s in enumerate(strokes)
        ]
        _check_finite(self.strokes, self.source)
        n = len(self.strokes)
        if n == 0:
            raise SketchError(f"{_prefix(self.source)}the sketch has no strokes")
        if closed is None or isinstance(closed, (bool, np.bool_)):
            self.closed: list[bool] = [bool(closed)] * n
        else:
            self.closed = _as_per_stroke(closed, "closed", _as_flag, self.source)
        self.clusters: list[int] = (
            [-1] * n
            if clusters is None
            else _as_per_stroke(clusters, "clusters", _as_cluster_id, self.source)
        )
        for name, values in (("closed", self.closed), ("clusters", self.clusters)):
            if len(values) != n:
                raise SketchError(
                    f"{_prefix(self.source)}{name}: expected {n} values (one per stroke), "
                    f"got {len(values)}"
                )

    # -- construction -------------------------------------------------------------------

    @classmethod
    def from_polylines(
        cls,
        polylines: Sequence[object],
        closed: bool | Sequence[bool] | None = None,
        clusters: Sequence[int] | None = None,
    ) -> Sketch:
        """A sketch from a list of polylines.

        Parameters
        ----------
        polylines : sequence of array_like, each of shape (n_i, 2)
            The samples of each stroke, in any units.
        closed : bool or sequence of bool, optional
            Which strokes are closed loops (default: none; a single bool applies to all).
        clusters : sequence of int, optional
            Cluster ids (default ``-1``).

        Raises
        ------
        SketchError
            If a polyline is not an ``(n, 2)`` array of finite numbers (the message gives
            the expected and the actual shape) or there are no polylines.
        """
        return cls(polylines, closed=closed, clusters=clusters)

    # -- properties ---------------------------------------------------------------------

    @property
    def n_strokes(self) -> int:
        """Number of strokes."""
        return len(self.strokes)

    @property
    def n_samples(self) -> int:
        """Total number of raw samples over all strokes."""
        return int(sum(len(s) for s in self.strokes))

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        """Bounding box ``(xmin, ymin, xmax, ymax)`` of the raw samples, in sketch units."""
        pts = np.concatenate(self.strokes)
        if len(pts) == 0:
            nan = float("nan")
            return (nan, nan, nan, nan)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @property
    def bbox_diagonal(self) -> float:
        """Length of the bounding-box diagonal, in sketch units."""
        x0, y0, x1, y1 = self.bbox
        return float(math.hypot(x1 - x0, y1 - y0))

    def __len__(self) -> int:
        return self.n_strokes

    def __repr__(self) -> str:
        src = f", source={self.source!r}" if self.source else ""
        return f"Sketch(n_strokes={self.n_strokes}, n_samples={self.n_samples}{src})"

    def _repr_svg_(self) -> str:
        from .render import strokes_svg

        return strokes_svg(self.strokes, self.closed, width=480)

    # -- computations -------------------------------------------------------------------

    def preprocess(
        self,
        step: float | None = None,
        *,
        preset: str = "paper",
        options: ShapeOptions | None = None,
        **legacy: Any,
    ) -> Preprocessed:
        """Validate, merge, split and resample the strokes (the paper's Sec. 4 preprocessing).

        Parameters
        ----------
        step : float, optional
            Absolute resampling step in sketch units (``4.0`` is the original code's).
            Default: the options' (``step_frac`` times the bounding-box diagonal).
        preset, options
            The options, as for :func:`alpha_contours` (only ``options.preprocess`` is
            used). ``preset="original"`` reproduces the original MATLAB pipeline exactly:
            with ``step=4.0`` and ``insert_intersections=False`` the output equals the
            original's ``X_curves.m``.
        **legacy
            The flat preprocessing keywords of :func:`alpha_contours` (``step_frac``,
            ``merge_tol``, ``split_sharp_angles``, ``split_self_intersections``,
            ``insert_intersections``, ``corner_angle``, ``preprocessing``).
        """
        from .options import resolve_options

        step_v = None if step is None else _check_positive("step", step)
        opts, _ = resolve_options(preset, options, True, **legacy)
        curves, used_step, warnings = _core.preprocess(
            self.strokes, self.closed, self.clusters, step=step_v, options=opts
        )
        return Preprocessed(list(curves), float(used_step), list(warnings))

    def automatic_alpha(self, step: float | None = None) -> float:
        """The automatic alpha of the original code (paper Sec. 4.3): twice the mean
        distance between strokes along normal rays, at least 1.01 times the largest sample
        spacing. In sketch units; computed on the preprocessed curves before intersection
        points are inserted."""
        pre = self.preprocess(step, insert_intersections=False)
        return float(_core.automatic_alpha(pre.curves))

    # -- saving -------------------------------------------------------------------------

    def save_npz(self, path: PathLike) -> None:
        """Write the sketch as ``.npz``: ``points`` (N, 2) float64, ``offsets`` (n+1,) int64
        (stroke ``i`` is ``points[offsets[i]:offsets[i+1]]``), ``closed`` (n,) bool,
        ``clusters`` (n,) int64. :func:`alphacontours.load` reads it back."""
        lengths = [len(s) for s in self.strokes]
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        from ._files import atomic_open

        with atomic_open(path, "wb") as f:  # numpy does not append .npz to an open file
            np.savez_compressed(
                f,
                points=np.concatenate(self.strokes).reshape(-1, 2),
                offsets=offsets,
                closed=np.asarray(self.closed, dtype=bool),
                clusters=np.asarray(self.clusters, dtype=np.int64),
            )

    def save_json(self, path: PathLike) -> None:
        """Write the sketch as JSON ``{"strokes": [[[x, y], ...], ...], "closed": [...],
        "clusters": [...]}``; :func:`alphacontours.load` reads it back."""
        data = {
            "strokes": [s.tolist() for s in self.strokes],
            "closed": list(self.closed),
            "clusters": list(self.clusters),
        }
        from ._files import atomic_write

        atomic_write(path, json.dumps(data))


def as_sketch(sketch: Sketch | Sequence[object]) -> Sketch:
    """``sketch`` itself if it is a :class:`Sketch`, else :meth:`Sketch.from_polylines` of
    it (a sequence of ``(n_i, 2)`` arrays); what every function that takes a sketch
    accepts."""
    return sketch if isinstance(sketch, Sketch) else Sketch.from_polylines(sketch)


_as_sketch = as_sketch  # the name fmap_search uses


def alpha_contours(
    sketch: Sketch | Sequence[object],
    alpha: float | str | None = None,
    step: float | None = None,
    *,
    preset: str = "paper",
    options: ShapeOptions | None = None,
    preprocess: bool | str = True,
    **legacy: Any,
) -> SketchShape:
    """The sketch shape of ``sketch`` (Alpha Contours, Myronova et al. 2023).

    Parameters
    ----------
    sketch : Sketch or sequence of (n_i, 2) array_like
        The input strokes.
    alpha : float or "auto" or None
        The alpha radius in sketch units. ``None`` or ``"auto"``: the automatic alpha.
    step : float, optional
        Absolute resampling step in sketch units; default: the options' (0.5 % of the
        bounding-box diagonal for ``"paper"``, 4 units for ``"original"``).
    preset : {"paper", "original"}
        The options when ``options`` is not given: the paper's method made robust, or
        every choice of the original code (:meth:`ShapeOptions.original`).
    options : ShapeOptions, optional
        Every other option, grouped by stage (:class:`alphacontours.options.ShapeOptions`).
    preprocess : bool or {"none", "paper", "original"}
        ``False`` or ``"none"``: the strokes are taken as already preprocessed curves (for
        example the original code's ``X_curves.m``): no merging, splitting or
        resampling; the automatic alpha (unless given) and the intersection insertion
        still apply. ``"paper"`` / ``"original"``: that preset's preprocessing.
    **legacy
        The flat keywords of earlier versions, mapped into the options
        (:data:`alphacontours.options.LEGACY_KEYWORDS`: ``gap_rule``, ``gap_targets``,
        ``connectivity``, ``ball_distance``, ``ball_geometry``, ``manifold_eps``,
        ``step_frac``,
        ``merge_tol``, ``split_sharp_angles``, ``split_self_intersections``,
        ``insert_intersections``, ``corner_angle``; ``preprocessing`` a preset name for
        the preprocessing only).

    Returns
    -------
    SketchShape
        Contours (exterior counter-clockwise and holes clockwise in the x-right, y-up
        frame), the preprocessed strokes, gap segments, alpha, step and timings.

    Raises
    ------
    SketchError
        Bad input or option value (the message lists the allowed values).
    AlphaContoursError
        A pipeline stage failed (``.stage`` names it, ``.kind`` says why).

    Examples
    --------
    >>> import numpy as np, alphacontours as ac
    >>> t = np.linspace(0, 2 * np.pi, 60)
    >>> ring = [np.c_[10 * np.cos(t), 10 * np.sin(t)]]
    >>> shape = ac.alpha_contours(ring, alpha=15.0)
    >>> len(shape.contours), round(shape.area / (np.pi * 100), 2)
    (1, 1.0)
    >>> ac.alpha_contours(ring, alpha=15.0, preset="original").alpha
    15.0
    """
    from .options import resolve_options
    from .shape import SketchShape

    # (a sketch of arrays only for this call: the core copies the samples, no copy here)
    sk = sketch if isinstance(sketch, Sketch) else Sketch._borrowing(sketch)
    if alpha is None or (isinstance(alpha, str) and alpha == "auto"):
        alpha_v = None
    else:
        alpha_v = _check_positive("alpha", alpha)
    step_v = None if step is None else _check_positive("step", step)
    opts, run_preprocess = resolve_options(preset, options, preprocess, **legacy)
    out = _core.alpha_contours(
        sk.strokes,
        sk.closed,
        sk.clusters,
        alpha=alpha_v,
        step=step_v,
        options=opts,
        preprocess=run_preprocess,
    )
    return SketchShape.from_core(out)
