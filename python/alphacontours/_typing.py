"""Type aliases and structural types shared by the package's modules.

Only the standard library and numpy's type names are imported here, so that every module
can use these names without depending on another alphacontours module.

``ShapeLike`` and ``ContourLike`` describe what the drawing (:mod:`alphacontours.render`)
and meshing (:mod:`alphacontours.mesh`) modules read from a shape: they take a
:class:`~alphacontours.SketchShape`, or anything with the same attributes, without
importing :mod:`alphacontours.shape` (which calls them: ``shape.to_svg()``,
``shape.triangulate()``). ``MeshLike`` does the same for modules that a
:class:`~alphacontours.SketchMesh` method calls (exporters, pictures).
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


class MeshLike(Protocol):
    """What exporters and drawing read from a triangle mesh (:class:`SketchMesh` is one):
    ``vertices`` ``(V, 2)`` and counter-clockwise ``triangles`` ``(F, 3)``, and for each
    stroke the mesh vertex of each of its samples."""

    @property
    def vertices(self) -> np.ndarray: ...

    @property
    def triangles(self) -> np.ndarray: ...

    @property
    def stroke_vertices(self) -> Sequence[np.ndarray]: ...


__all__ = ["ContourLike", "MeshLike", "PathLike", "ShapeLike"]
