"""Type aliases and structural types shared by the package's modules.

Only the standard library and numpy's type names are imported here, so that every module
can use these names without depending on another alphacontours module.

``ShapeLike`` and ``ContourLike`` describe what the drawing (:mod:`alphacontours.render`)
and meshing (:mod:`alphacontours.mesh`) modules read from a shape: they take a
:class:`~alphacontours.SketchShape`, or anything with the same attributes, without
importing :mod:`alphacontours.shape` (which calls them: ``shape.to_svg()``,
``shape.triangulate()``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Protocol, Union

import numpy as np

#: A file name: ``str`` or any ``os.PathLike`` (``pathlib.Path``).
PathLike = Union[str, "os.PathLike[str]"]


class ContourLike(Protocol):
    """One closed boundary curve: ``kind`` in ``{"exterior", "interior"}``, ``points``
    ``(n, 2)`` in sketch units, first point not repeated."""

    @property
    def kind(self) -> str: ...

    @property
    def points(self) -> np.ndarray: ...


class ShapeLike(Protocol):
    """What drawing and meshing read from a sketch shape (:class:`SketchShape` is one)."""

    @property
    def contours(self) -> Sequence[ContourLike]: ...

    @property
    def strokes(self) -> Sequence[np.ndarray]: ...

    @property
    def gap_segments(self) -> np.ndarray: ...


__all__ = ["ContourLike", "PathLike", "ShapeLike"]
