"""alphacontours: the 2D shape of a rough vector sketch (Alpha Contours, Myronova, Neveu
and Bessmeltsev, ACM TOG 2023) and differential operators on it.

Example::

    import alphacontours as ac

    sk = ac.load("sketch.svg")          # or .scap, .m, _curves.m, .json, .npz
    shape = ac.alpha_contours(sk)       # automatic alpha, default resampling
    inside = shape.contains([[10.0, 20.0]])
    mesh = shape.triangulate()
    V, F = mesh                         # vertices (V, 2) and triangles (F, 3)
    L, M = ac.laplacian(mesh)           # stiffness (PSD, L = -igl.cotmatrix) and mass:
                                        # the default, well-conditioned Laplacian
    L0 = ac.cotan_laplacian(mesh)       # the plain cotangent one
    main = ac.select_pieces(shape, keep="largest", fill_holes=True)

Coordinates are the sketch's own (SVG: y down). Errors: :class:`SketchError` (bad
input, also a ``ValueError``) and :class:`AlphaContoursError` (everything else).
"""

from __future__ import annotations

from ._core import __version__
from .arap import arap_precompute, arap_solve, deform_sketch
from .baselines import (
    LaplacianDomain,
    classical_alpha_shape,
    crust,
    point_cloud_laplacian,
    raster_laplacian,
)
from .batch import batch
from .clusters import clustered_shape
from .errors import AlphaContoursError, SketchError
from .fields_plot import plot_field
from .fmaps import FmapResult, fmap_sketches, functional_map, pointwise_map, zoomout
from .gallery import run_gallery
from .harmonic import harmonic_interpolation
from .heat import heat
from .interop import to_meshio, to_trimesh, write_mesh
from .io import load
from .mesh import SketchMesh, shape_from_polygons, triangulate_shape
from .operators import (
    cotan_laplacian,
    eigenpairs,
    fiedler_vector,
    laplacian,
    laplacian_matrix,
    mass_matrix,
    restrict_to_strokes,
)
from .options import ShapeOptions
from .pieces import select_pieces
from .shape import Contour, SketchShape
from .sketch import Preprocessed, Sketch, alpha_contours
from .steklov import (
    fem_steklov_eigenpairs,
    harmonic_extension,
    regularize_shape,
    sketch_steklov,
    steklov,
    steklov_eigenpairs,
)

__all__ = [
    "AlphaContoursError",
    "Contour",
    "FmapResult",
    "LaplacianDomain",
    "Preprocessed",
    "ShapeOptions",
    "Sketch",
    "SketchError",
    "SketchMesh",
    "SketchShape",
    "__version__",
    "alpha_contours",
    "arap_precompute",
    "arap_solve",
    "batch",
    "classical_alpha_shape",
    "clustered_shape",
    "cotan_laplacian",
    "crust",
    "deform_sketch",
    "eigenpairs",
    "fem_steklov_eigenpairs",
    "fiedler_vector",
    "fmap_sketches",
    "functional_map",
    "harmonic_extension",
    "harmonic_interpolation",
    "heat",
    "laplacian",
    "laplacian_matrix",
    "load",
    "mass_matrix",
    "plot_field",
    "point_cloud_laplacian",
    "pointwise_map",
    "raster_laplacian",
    "regularize_shape",
    "restrict_to_strokes",
    "run_gallery",
    "select_pieces",
    "shape_from_polygons",
    "sketch_steklov",
    "steklov",
    "steklov_eigenpairs",
    "to_meshio",
    "to_trimesh",
    "triangulate_shape",
    "write_mesh",
    "zoomout",
]
