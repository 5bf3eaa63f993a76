"""alphacontours: the 2D shape of a rough vector sketch (Alpha Contours, Myronova, Neveu
and Bessmeltsev, ACM TOG 2023) and differential operators on it.

Example::

    import alphacontours as ac

    sk = ac.load("sketch.svg")          # or .scap, .m, _curves.m, .json, .npz
    shape = ac.alpha_contours(sk)       # automatic alpha, default resampling
    inside = shape.contains([[10.0, 20.0]])
    mesh = shape.triangulate()
    L, M = ac.cotan_laplacian(mesh), ac.mass_matrix(mesh)

Coordinates are the sketch's own (SVG: y down). Errors: :class:`SketchError` (bad
input, also a ``ValueError``) and :class:`AlphaContoursError` (everything else).
"""

from __future__ import annotations

from ._core import __version__
from .errors import AlphaContoursError, SketchError
from .io import load
from .mesh import SketchMesh, shape_from_polygons, triangulate_shape
from .operators import cotan_laplacian, eigenpairs, mass_matrix
from .shape import Contour, SketchShape
from .sketch import Preprocessed, Sketch, alpha_contours
from .steklov import steklov

__all__ = [
    "AlphaContoursError",
    "Contour",
    "Preprocessed",
    "Sketch",
    "SketchError",
    "SketchMesh",
    "SketchShape",
    "__version__",
    "alpha_contours",
    "cotan_laplacian",
    "eigenpairs",
    "load",
    "mass_matrix",
    "shape_from_polygons",
    "steklov",
    "triangulate_shape",
]
