"""The sketch layouts alphacontours defines itself, ``.json`` and ``.npz``: readers that
return plain data ``(strokes, closed, clusters)`` and writers that take it, so that both
:mod:`alphacontours.io` (``load``) and :class:`~alphacontours.Sketch` (``save_json``,
``save_npz``) use them without importing each other. The layouts are described in
:mod:`alphacontours.io`. Every problem raises :class:`SketchError` naming the file.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ._typing import PathLike
from .errors import SketchError

#: What a reader returns: the strokes (each ``(n_i, 2)``-like), and the per-stroke
#: ``closed`` flags and ``clusters`` ids (None when the file has none). They are checked
#: and converted, naming the stroke, by :class:`~alphacontours.Sketch`.
StrokeData = tuple[
    list, "Sequence[object] | np.ndarray | None", "Sequence[object] | np.ndarray | None"
]

__all__ = ["read_json", "read_npz", "write_json", "write_npz"]


# -- JSON ---------------------------------------------------------------------------------


def read_json(p: Path, name: str) -> StrokeData:
    try:
        with open(p, encoding="utf-8") as f:
            data = json.load(f)
    except UnicodeDecodeError as e:
        raise SketchError(f"{name}: not a UTF-8 text file ({e.reason})") from None
    except json.JSONDecodeError as e:
        raise SketchError(f"{name}: invalid JSON: {e}") from None
    except RecursionError:
        raise SketchError(f"{name}: invalid JSON: nested too deeply") from None
    except OSError as e:
        raise SketchError(f"{name}: cannot read: {e.strerror or e}") from None

    closed: list[bool] | None = None
    clusters: list[int] | None = None
    if isinstance(data, dict):
        if "strokes" not in data:
            raise SketchError(
                f"{name}: expected a list of polylines or an object with a 'strokes' list, "
                f"got an object with keys {sorted(data)[:8]}"
            )
        items = data["strokes"]
        closed, clusters = data.get("closed"), data.get("clusters")
    else:
        items = data
    if not isinstance(items, list):
        raise SketchError(
            f"{name}: expected a list of polylines [[[x, y], ...], ...], got {type(items).__name__}"
        )

    strokes = []
    per_closed: list[object] = []
    per_cluster: list[object] = []
    for i, item in enumerate(items):
        if isinstance(item, dict):
            if "points" not in item:
                raise SketchError(f"{name}: stroke {i}: object without 'points'")
            strokes.append(item["points"])
            per_closed.append(item.get("closed", False))
            per_cluster.append(item.get("cluster", -1))
        else:
            strokes.append(item)
            per_closed.append(False)
            per_cluster.append(-1)
    for key, values in (("closed", closed), ("clusters", clusters)):
        if values is not None and not isinstance(values, list):
            raise SketchError(f"{name}: '{key}' must be a list with one value per stroke")
    return (
        strokes,
        closed if closed is not None else per_closed,
        (clusters if clusters is not None else per_cluster),
    )


def write_json(
    path: PathLike,
    strokes: Sequence[np.ndarray],
    closed: Sequence[bool],
    clusters: Sequence[int],
) -> None:
    """Write ``{"strokes": [[[x, y], ...], ...], "closed": [...], "clusters": [...]}``."""
    data = {
        "strokes": [np.asarray(s).tolist() for s in strokes],
        "closed": [bool(c) for c in closed],
        "clusters": [int(c) for c in clusters],
    }
    with open(path, "w", encoding="utf-8") as f:
        json.dump(data, f)


# -- NPZ ----------------------------------------------------------------------------------


def read_npz(p: Path, name: str) -> StrokeData:
    if not zipfile.is_zipfile(p):
        raise SketchError(
            f"{name}: not a .npz archive (expected a zip file written by numpy.savez)"
        )
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, EOFError) as e:
        raise SketchError(f"{name}: not a valid .npz file ({e})") from None
    except ValueError as e:  # pickled object arrays, bad headers
        raise SketchError(f"{name}: cannot read .npz: {e}") from None
    except OSError as e:
        raise SketchError(f"{name}: cannot read: {e.strerror or e}") from None

    if "points" in arrays:
        if "offsets" not in arrays:
            raise SketchError(f"{name}: has 'points' but no 'offsets' array")
        points, offsets = arrays["points"], arrays["offsets"]
        if points.ndim != 2 or points.shape[1] != 2:
            raise SketchError(
                f"{name}: 'points': expected an (N, 2) array, got shape {points.shape}"
            )
        if offsets.ndim != 1 or not np.issubdtype(offsets.dtype, np.integer):
            raise SketchError(
                f"{name}: 'offsets': expected a 1-D integer array, got shape "
                f"{offsets.shape} of {offsets.dtype}"
            )
        if (
            len(offsets) < 2
            or offsets[0] != 0
            or offsets[-1] != len(points)
            or np.any(np.diff(offsets) < 0)
        ):
            raise SketchError(
                f"{name}: 'offsets' must be non-decreasing, start at 0 and end at "
                f"len(points) = {len(points)} (n_strokes + 1 values)"
            )
        strokes = [points[a:b] for a, b in zip(offsets[:-1], offsets[1:])]
    else:
        keys = [k for k in arrays if k.startswith("stroke_")]
        if not keys:
            raise SketchError(
                f"{name}: expected arrays 'stroke_0', 'stroke_1', ... or 'points' + "
                f"'offsets', found {sorted(arrays)[:8]}"
            )
        try:
            index = sorted(int(k[len("stroke_") :]) for k in keys)
        except ValueError:
            raise SketchError(f"{name}: stroke arrays must be named stroke_<int>") from None
        if index != list(range(len(index))):
            raise SketchError(f"{name}: stroke arrays must be numbered stroke_0 ... stroke_<n-1>")
        strokes = [arrays[f"stroke_{i}"] for i in index]
    closed = arrays.get("closed")
    clusters = arrays.get("clusters")
    # Converted (and checked, naming the stroke) by Sketch.
    return (
        strokes,
        None if closed is None else np.atleast_1d(closed),
        None if clusters is None else np.atleast_1d(clusters),
    )


def write_npz(
    path: PathLike,
    strokes: Sequence[np.ndarray],
    closed: Sequence[bool],
    clusters: Sequence[int],
) -> None:
    """Write ``.npz`` with ``points`` (N, 2), ``offsets`` (n + 1,), ``closed`` (n,) bool
    and ``clusters`` (n,) int64 (compressed). ``path`` is used as given (numpy does not
    append ``.npz`` to an open file)."""
    lengths = [len(s) for s in strokes]
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    with open(path, "wb") as f:
        np.savez_compressed(
            f,
            points=np.concatenate(strokes).reshape(-1, 2),
            offsets=offsets,
            closed=np.asarray(closed, dtype=bool),
            clusters=np.asarray(clusters, dtype=np.int64),
        )
