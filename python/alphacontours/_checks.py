"""Argument checks shared by the modules: each raises :class:`SketchError` (bad input)
with a message that names the argument and says what was expected."""

from __future__ import annotations

import decimal
import math
import numbers
from typing import Any

import numpy as np

from .errors import SketchError


def is_real_number_type(t: type) -> bool:
    """Whether values of type ``t`` are real numbers: ``int``, ``float``, numpy numbers,
    ``Fraction``, ``Decimal``; not ``bool`` (nor ``str``, ``None``, ...)."""
    if t is float or t is int:
        return True
    if issubclass(t, (bool, np.bool_)):
        return False
    return issubclass(t, (numbers.Real, decimal.Decimal))


def check_positive(name: str, value: object) -> float:
    """``value`` as a finite float > 0, or a :class:`SketchError` naming ``name``
    (``True``, ``"1"`` and ``None`` are not numbers)."""
    if not is_real_number_type(type(value)):
        raise SketchError(f"{name}: expected a positive number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SketchError(f"{name}: expected a positive number, got {value!r}") from None
    except OverflowError:  # an int or Fraction beyond the floats (10**400)
        v = math.inf
    if not (math.isfinite(v) and v > 0):
        shown = repr(value)
        shown = shown if len(shown) <= 40 else f"{shown[:20]}...({len(shown)} characters)"
        beyond = " (beyond the largest float)" if v == math.inf else ""
        raise SketchError(f"{name}: expected a positive number, got {shown}{beyond}")
    return v


def as_points(obj: Any, what: str, min_points: int = 1, check_finite: bool = True) -> np.ndarray:
    """``obj`` as a C-contiguous ``(n, 2)`` float64 array (no copy when it is one) of at
    least ``min_points`` points, finite unless ``check_finite=False``; otherwise a
    :class:`SketchError` that starts with ``what`` and says what is wrong."""
    if not (
        isinstance(obj, np.ndarray)
        and obj.dtype == np.float64
        and obj.ndim == 2
        and obj.shape[1] == 2
        and obj.flags.c_contiguous
    ):
        try:
            obj = np.ascontiguousarray(obj, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise SketchError(f"{what}: expected an (n, 2) array of floats ({exc})") from exc
        if obj.ndim != 2 or obj.shape[1] != 2:
            raise SketchError(f"{what}: expected an (n, 2) array, got shape {obj.shape}")
    if len(obj) < min_points:
        raise SketchError(f"{what}: expected at least {min_points} points, got {len(obj)}")
    if check_finite:
        check_finite_points(obj, what)
    return obj


def check_finite_points(arr: np.ndarray, what: str) -> None:
    """A :class:`SketchError` naming ``what`` and the first point of ``arr`` ``(n, 2)``
    with a NaN or infinite coordinate."""
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise SketchError(f"{what}: point {bad} is NaN or infinite ({arr[bad].tolist()})")


def mesh_arrays(mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """The validated arrays of a triangle mesh.

    Parameters
    ----------
    mesh : SketchMesh or any object with ``.vertices`` and ``.triangles``

    Returns
    -------
    vertices : (V, 2) float64 array
        Finite coordinates, sketch units.
    triangles : (F, 3) int64 array
        Vertex indices in ``[0, V)``.

    Raises
    ------
    SketchError
        No such attributes, wrong shapes, non-integer or out-of-range indices, NaN or
        infinite coordinates (the message names the attribute, the expected and the
        actual value).
    """
    try:
        v = np.asarray(mesh.vertices, dtype=np.float64)
        t = np.asarray(mesh.triangles)
    except AttributeError as exc:
        raise SketchError(
            f"expected a SketchMesh (with .vertices and .triangles), got {type(mesh).__name__}"
        ) from exc
    if v.ndim != 2 or v.shape[1] != 2:
        raise SketchError(f"mesh.vertices: expected shape (V, 2), got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise SketchError(f"mesh.triangles: expected shape (F, 3), got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise SketchError(f"mesh.triangles: expected integer indices, got dtype {t.dtype}")
    if t.size and (t.min() < 0 or t.max() >= len(v)):
        raise SketchError(
            f"mesh.triangles: indices must be in [0, {len(v)}), got [{t.min()}, {t.max()}]"
        )
    if not np.all(np.isfinite(v)):
        raise SketchError("mesh.vertices: contains NaN or infinite coordinates")
    return v, t.astype(np.int64)


__all__ = [
    "as_points",
    "check_finite_points",
    "check_positive",
    "is_real_number_type",
    "mesh_arrays",
]
