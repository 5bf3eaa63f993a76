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

The names below are loaded on first use (PEP 562): ``import alphacontours`` loads only
the compiled core and the exception classes, so a command or a script pays only for the
parts it uses (scipy, matplotlib, shapely and the applications are not imported until
needed). Everything else lives in the submodules (``alphacontours.baselines``,
``alphacontours.fmaps``, ...), which are also reachable as attributes.
"""

from __future__ import annotations

import sys as _sys

if _sys.argv and _sys.argv[0].endswith(("alphacontours", "alphacontours.exe", "-script.py")):
    # started as the ``alphacontours`` command: a Ctrl-C from now on ends it with one
    # line and status 130, also during the imports below (see alphacontours._signals)
    from ._signals import early as _early

    _early()

import importlib
import types
from typing import TYPE_CHECKING, Any

from ._core import __version__
from .errors import AlphaContoursError, SketchError

#: The public names, each with the submodule that defines it (loaded on first access).
#: A new public name goes here, into ``__all__`` and into the ``TYPE_CHECKING`` imports
#: at the end; tests/test_package.py checks that the three agree.
_PUBLIC: dict[str, str] = {
    # input, the shape, its mesh
    "Sketch": "sketch",
    "ShapeOptions": "options",
    "load": "io",
    "alpha_contours": "sketch",
    "SketchShape": "shape",
    "Contour": "shape",
    "shape_from_polygons": "shape",
    "SketchMesh": "mesh",
    "triangulate_shape": "mesh",
    # operators
    "cotan_laplacian": "operators",
    "mass_matrix": "operators",
    "eigenpairs": "operators",
    "fiedler_vector": "operators",
    "restrict_to_strokes": "operators",
    "laplacian": "operators",
    "laplacian_matrix": "operators",
    "select_pieces": "pieces",
    # interoperability and pictures
    "to_meshio": "interop",
    "to_trimesh": "interop",
    "write_mesh": "interop",
    "plot_field": "fields_plot",
    # applications
    "heat": "heat",
    "harmonic_interpolation": "harmonic",
    "deform_sketch": "arap",
    "steklov": "steklov",
    "sketch_steklov": "steklov",
    "steklov_eigenpairs": "steklov",
    "fem_steklov_eigenpairs": "steklov",
    "fmap_sketches": "fmaps",
    "clustered_shape": "clusters",
    "batch": "batch",
}

#: Names exported here before 0.2 that now live only in their submodule; still reachable
#: as ``alphacontours.<name>`` with a DeprecationWarning, until the next release.
_MOVED: dict[str, str] = {
    "Preprocessed": "sketch",
    "LaplacianDomain": "baselines",
    "classical_alpha_shape": "baselines",
    "crust": "baselines",
    "point_cloud_laplacian": "baselines",
    "raster_laplacian": "baselines",
    "arap_precompute": "arap",
    "arap_solve": "arap",
    "FmapResult": "fmaps",
    "functional_map": "fmaps",
    "pointwise_map": "fmaps",
    "zoomout": "fmaps",
    "run_gallery": "gallery",
    "harmonic_extension": "steklov",
    "regularize_shape": "steklov",
}

#: Submodules named like the function they export: ``alphacontours.heat`` stays the
#: function ``heat`` even after the submodule is imported (see ``_Package``).
_FUNCTION_OVER_MODULE = frozenset(n for n, m in _PUBLIC.items() if n == m)

# Kept literal for static tools; tests/test_package.py checks it against _PUBLIC.
__all__ = [
    "AlphaContoursError",
    "Contour",
    "ShapeOptions",
    "Sketch",
    "SketchError",
    "SketchMesh",
    "SketchShape",
    "__version__",
    "alpha_contours",
    "batch",
    "clustered_shape",
    "cotan_laplacian",
    "deform_sketch",
    "eigenpairs",
    "fem_steklov_eigenpairs",
    "fiedler_vector",
    "fmap_sketches",
    "harmonic_interpolation",
    "heat",
    "laplacian",
    "laplacian_matrix",
    "load",
    "mass_matrix",
    "plot_field",
    "restrict_to_strokes",
    "select_pieces",
    "shape_from_polygons",
    "sketch_steklov",
    "steklov",
    "steklov_eigenpairs",
    "to_meshio",
    "to_trimesh",
    "triangulate_shape",
    "write_mesh",
]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
        globals()[name] = value  # the next access is a plain attribute lookup
        return value
    module = _MOVED.get(name)
    if module is not None:
        import warnings

        warnings.warn(
            f"alphacontours.{name} moved to alphacontours.{module}.{name}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(f".{module}", __name__), name)
    if not name.startswith("__"):
        try:  # a submodule: alphacontours.render, alphacontours.baselines, ...
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """The package's module type: importing a submodule binds it as an attribute of the
    package, which would hide the function of the same name (``heat``, ``steklov``,
    ``batch``); for those names the function keeps the attribute."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _FUNCTION_OVER_MODULE and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


import sys as _sys  # noqa: E402

_sys.modules[__name__].__class__ = _Package
del _sys

if TYPE_CHECKING:  # what static checkers and IDEs see; nothing is imported at run time
    from .arap import deform_sketch
    from .batch import batch
    from .clusters import clustered_shape
    from .fields_plot import plot_field
    from .fmaps import fmap_sketches
    from .harmonic import harmonic_interpolation
    from .heat import heat
    from .interop import to_meshio, to_trimesh, write_mesh
    from .io import load
    from .mesh import SketchMesh, triangulate_shape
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
    from .shape import Contour, SketchShape, shape_from_polygons
    from .sketch import Sketch, alpha_contours
    from .steklov import (
        fem_steklov_eigenpairs,
        sketch_steklov,
        steklov,
        steklov_eigenpairs,
    )
