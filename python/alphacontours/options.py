"""The options of :func:`alphacontours.alpha_contours`: one frozen :class:`ShapeOptions`
with a group per stage, mirroring the Rust core's ``ShapeOptions``.

The values are plain data: strings and numbers are converted to the core's types and
checked once, by the core's bindings, when the options are used (a bad value is a
:class:`~alphacontours.errors.SketchError` listing the allowed values). The presets
``"paper"`` (the default) and ``"original"`` are defined once, in the core.

Examples
--------
>>> from alphacontours.options import ShapeOptions
>>> ShapeOptions() == ShapeOptions.paper()
True
>>> ShapeOptions.original().gaps.rule
'original'
>>> ShapeOptions().replace(gaps={"targets": "samples"}).gaps.targets
'samples'
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import cache
from typing import Any, Literal

from . import _core
from .errors import SketchError

__all__ = ["BallOptions", "GapOptions", "ManifoldOptions", "PreprocessOptions", "ShapeOptions"]

Preset = Literal["paper", "original"]


@dataclass(frozen=True)
class PreprocessOptions:
    """Preprocessing of the strokes (the paper's Sec. 4: merge, split, resample).

    Attributes
    ----------
    step : float or None
        Absolute resampling step in sketch units; ``None``: ``step_frac`` of the
        bounding-box diagonal. The ``step`` argument of ``alpha_contours`` overrides it.
    step_frac : float
        Step as a fraction of the bounding-box diagonal when ``step`` is None (0.005).
    merge_tol : float
        Strokes whose end points are closer than this (sketch units) are merged.
    split_sharp_angles, split_self_intersections : bool
        Split strokes at turns sharper than 90 degrees / at their self-intersections.
    insert_intersections : bool
        Insert every stroke-stroke intersection as a sample of both strokes.
    respect_closed : bool
        Closed strokes stay closed (the original takes every stroke as open).
    densify : bool
        Cut long edges of curves with sharp vertices before the sharp-angle split.
    min_piece_edges : int or None
        Drop every piece of the sharp-angle split with at most this many edges (the
        original: 2); ``None``: drop only pieces made by a cut that are shorter than
        ``min_piece_length`` steps.
    min_piece_length : float
        See ``min_piece_edges`` (a fraction of the step, 0.5).
    drop_duplicates : bool
        Drop strokes that repeat an earlier one exactly.
    merge_at_junctions : bool
        Merge curves where three or more end points meet (the original does).
    corner_angle : float or None
        Keep the vertices where a curve turns by more than this many degrees as samples
        (25); ``None``: plain uniform resampling (the original).
    """

    step: float | None = None
    step_frac: float = 0.005
    merge_tol: float = 1e-10
    split_sharp_angles: bool = True
    split_self_intersections: bool = True
    insert_intersections: bool = True
    respect_closed: bool = True
    densify: bool = True
    min_piece_edges: int | None = None
    min_piece_length: float = 0.5
    drop_duplicates: bool = True
    merge_at_junctions: bool = False
    corner_angle: float | None = 25.0


@dataclass(frozen=True)
class GapOptions:
    """The gap segments of the Sketch Complex.

    Attributes
    ----------
    rule : {"paper", "original"}
        ``"paper"``: per endpoint, the minimal- and maximal-angle segments of each
        alpha-connected component of candidates; ``"original"``: the minimal and maximal
        ones only.
    targets : {"continuous", "samples"}
        Where gap segments may end: also where strokes leave the alpha-ball
        (``"continuous"``, insensitive to the step) or at sketch samples only.
    connectivity : {"paper", "original"}
        When a candidate is already connected to the endpoint (no gap segment to it):
        ``"paper"``, by any path of the strokes inside the endpoint's alpha-ball;
        ``"original"``, the original code's narrower test (along one curve, or through
        the first listed crossing of the two curves, with its sample numbering; see
        ``docs/original_differences.md``).
    """

    rule: Literal["paper", "original"] = "paper"
    targets: Literal["continuous", "samples"] = "continuous"
    connectivity: Literal["paper", "original"] = "paper"


@dataclass(frozen=True)
class BallOptions:
    """The empty-ball test of every face.

    Attributes
    ----------
    distance : {"segments", "vertices"}
        Distance to the sketch segments (exact) or to its vertices (the original).
    geometry : {"input", "samples"}
        Decide the faces near the threshold on the input strokes (``"input"``, with
        ``distance="segments"`` and preprocessing) or on the resampled ones only.
    """

    distance: Literal["segments", "vertices"] = "segments"
    geometry: Literal["input", "samples"] = "input"


@dataclass(frozen=True)
class ManifoldOptions:
    """The manifold fix of the contours.

    Attributes
    ----------
    eps : float
        Offset as a fraction of the bounding-box diagonal (1e-5; >= 0).
    """

    eps: float = 1e-5


_GROUPS: dict[str, type] = {
    "preprocess": PreprocessOptions,
    "gaps": GapOptions,
    "ball": BallOptions,
    "manifold": ManifoldOptions,
}


@dataclass(frozen=True)
class ShapeOptions:
    """Every option of :func:`alphacontours.alpha_contours` but ``alpha`` and ``step``,
    grouped by stage; frozen and hashable. ``ShapeOptions()`` is the ``"paper"`` preset.
    """

    preprocess: PreprocessOptions = field(default_factory=PreprocessOptions)
    gaps: GapOptions = field(default_factory=GapOptions)
    ball: BallOptions = field(default_factory=BallOptions)
    manifold: ManifoldOptions = field(default_factory=ManifoldOptions)

    @classmethod
    def preset(cls, name: Preset) -> ShapeOptions:
        """The options of preset ``name``: ``"paper"`` or ``"original"`` (every choice of
        the original code, with its 4-unit resampling step)."""
        return _preset(str(name))

    @classmethod
    def paper(cls) -> ShapeOptions:
        """The paper's method made robust (the default)."""
        return _preset("paper")

    @classmethod
    def original(cls) -> ShapeOptions:
        """Every choice of the original code."""
        return _preset("original")

    def replace(self, **groups: dict[str, Any] | Any) -> ShapeOptions:
        """A copy with some fields of some groups changed: ``replace(gaps={"rule":
        "original"})``; a group may also be given whole (``gaps=GapOptions(...)``)."""
        changes: dict[str, Any] = {}
        for name, value in groups.items():
            if name not in _GROUPS:
                raise TypeError(
                    f"ShapeOptions has no group {name!r} (groups: {', '.join(_GROUPS)})"
                )
            changes[name] = (
                replace(getattr(self, name), **value) if isinstance(value, dict) else value
            )
        return replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The options as nested dicts (``ShapeOptions.from_dict`` reads them back)."""
        return {
            g: {f.name: getattr(getattr(self, g), f.name) for f in fields(cls)}
            for g, cls in _GROUPS.items()
        }

    @classmethod
    def from_dict(cls, groups: dict[str, dict[str, Any]]) -> ShapeOptions:
        """Options from nested dicts (missing groups and fields keep their defaults)."""
        unknown = set(groups) - set(_GROUPS)
        if unknown:
            raise TypeError(
                f"ShapeOptions has no group {sorted(unknown)[0]!r} (groups: {', '.join(_GROUPS)})"
            )
        return cls(**{g: _GROUPS[g](**v) for g, v in groups.items()})


#: The allowed values of ``gaps.rule``, ``gaps.connectivity`` and ``ball.distance`` (for
#: early checks of callers that run the core several times, e.g.
#: :func:`alphacontours.clusters.clustered_shape`).
GAP_RULES: tuple[str, ...] = ("paper", "original")
CONNECTIVITIES: tuple[str, ...] = ("paper", "original")
BALL_DISTANCES: tuple[str, ...] = ("segments", "vertices")


@cache
def _preset(name: str) -> ShapeOptions:
    return ShapeOptions.from_dict(_core.shape_options_preset(name))


#: The flat keyword arguments ``alpha_contours`` still accepts, with their place in
#: :class:`ShapeOptions` (group, field).
LEGACY_KEYWORDS: dict[str, tuple[str, str]] = {
    "step_frac": ("preprocess", "step_frac"),
    "merge_tol": ("preprocess", "merge_tol"),
    "split_sharp_angles": ("preprocess", "split_sharp_angles"),
    "split_self_intersections": ("preprocess", "split_self_intersections"),
    "insert_intersections": ("preprocess", "insert_intersections"),
    "corner_angle": ("preprocess", "corner_angle"),
    "gap_rule": ("gaps", "rule"),
    "gap_targets": ("gaps", "targets"),
    "connectivity": ("gaps", "connectivity"),
    "ball_distance": ("ball", "distance"),
    "ball_geometry": ("ball", "geometry"),
    "manifold_eps": ("manifold", "eps"),
}


def resolve_options(
    preset: str = "paper",
    options: ShapeOptions | None = None,
    preprocess: bool | str = True,
    **legacy: Any,
) -> tuple[ShapeOptions, bool]:
    """The options of one call from its arguments, and whether the strokes are
    preprocessed: ``options`` (or the preset's), then ``preprocess`` (``False`` or
    ``"none"``: the strokes are taken as preprocessed curves; ``"paper"`` /
    ``"original"``: that preset's preprocessing) and ``preprocessing`` (a preset name
    for the preprocessing group), then the flat keywords of :data:`LEGACY_KEYWORDS`
    (``corner_angle``: ``None`` keeps the preset's rule, ``False`` turns it off).
    """
    opts = options if options is not None else ShapeOptions.preset(preset)  # type: ignore[arg-type]
    if not isinstance(opts, ShapeOptions):
        raise TypeError(f"options: expected a ShapeOptions, got {type(opts).__name__}")
    run_preprocess = True
    if preprocess is False or preprocess == "none":
        run_preprocess = False
    elif isinstance(preprocess, str):
        opts = replace(opts, preprocess=ShapeOptions.preset(preprocess).preprocess)  # type: ignore[arg-type]
    elif preprocess is not True:
        raise TypeError(
            f"preprocess: expected True, False, 'none', 'paper' or 'original', got {preprocess!r}"
        )
    name = legacy.pop("preprocessing", None)
    if name is not None:
        opts = replace(opts, preprocess=ShapeOptions.preset(name).preprocess)
    changes: dict[str, dict[str, Any]] = {}
    for key, value in legacy.items():
        if key not in LEGACY_KEYWORDS:
            raise TypeError(f"alpha_contours() got an unexpected keyword argument {key!r}")
        group, attr = LEGACY_KEYWORDS[key]
        if key == "corner_angle":
            if value is None:
                continue
            if value is True:
                raise SketchError(
                    "corner_angle: expected None, False or an angle in degrees, got True"
                )
            value = None if value is False else value
        changes.setdefault(group, {})[attr] = value
    return (opts.replace(**changes) if changes else opts), run_preprocess
