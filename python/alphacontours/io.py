"""Reading and writing sketches.

:func:`load` picks the reader by the file name's suffix:

``.svg``
    SVG paths, lines, polylines and polygons; curves are flattened, every transform is
    applied; coordinates are SVG user units, y down. (Rust reader.)
``.scap``
    StrokeAggregator / StrokeStrip stroke files, with cluster ids. (Rust reader.)
``.m``, ``_curves.m``
    The original code's MATLAB/C++ exchange files. (Rust reader.)
``.json``
    Either a list of polylines ``[[[x, y], ...], ...]``, or an object with a ``"strokes"``
    list (each a polyline, or an object ``{"points": [[x, y], ...], "closed": bool,
    "cluster": int}``) and optional ``"closed"`` / ``"clusters"`` lists. The JSON that
    ``alphacontours shape -o OUT.json`` writes is such an object, so it loads as a sketch
    of its preprocessed strokes.
``.npz``
    Either arrays ``stroke_0``, ``stroke_1``, ... (each ``(n_i, 2)``), or one ``points``
    array ``(N, 2)`` with ``offsets`` ``(n + 1,)`` (stroke ``i`` is
    ``points[offsets[i]:offsets[i + 1]]``, ``offsets[0] == 0``, ``offsets[-1] == N``);
    optional ``closed`` ``(n,)`` bool and ``clusters`` ``(n,)`` int.
    :meth:`Sketch.save_npz` writes the second layout. Pickled objects are never loaded.

Every problem with the input raises :class:`~alphacontours.SketchError` with a message
that starts with the file name.
"""

from __future__ import annotations

import codecs
import json
import math
import os
import re
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import _core
from ._typing import PathLike
from .errors import SketchError
from .sketch import Sketch

#: Suffixes handled by the Rust readers.
RUST_SUFFIXES = (".svg", ".scap", ".m")
#: Every suffix :func:`load` accepts.
SUFFIXES = (*RUST_SUFFIXES, ".json", ".npz")


def load(path: PathLike) -> Sketch:
    """Read a sketch file.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.svg``, ``.scap``, ``.m`` / ``_curves.m``, ``.json`` or ``.npz`` file (see the
        module documentation for the layouts).

    Returns
    -------
    Sketch
        The raw strokes in the file's own coordinates (SVG: y down), ``source`` set.

    Raises
    ------
    SketchError
        Missing or unreadable file, unknown suffix, malformed content, no strokes,
        non-finite coordinates; the message starts with the file name.
    """
    name = os.fspath(path)
    p = Path(name)
    suffix = p.suffix.lower()
    if suffix not in SUFFIXES:
        raise SketchError(
            f"{name}: unknown sketch format {p.suffix or '(no suffix)'!r} "
            f"(expected one of {', '.join(SUFFIXES)})"
        )
    if not p.exists():
        raise SketchError(f"{name}: no such file")
    if p.is_dir():
        raise SketchError(f"{name}: is a directory, not a sketch file")
    if suffix == ".json":
        strokes, closed, clusters = _read_json(p, name)
    elif suffix == ".npz":
        strokes, closed, clusters = _read_npz(p, name)
    else:
        strokes, closed, clusters = _core.read_sketch(name)
    return Sketch(strokes, closed=closed, clusters=clusters, source=name)


# -- JSON ---------------------------------------------------------------------------------


#: Byte-order marks accepted at the start of a JSON file, longest first.
_JSON_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32"),
    (codecs.BOM_UTF32_BE, "utf-32"),
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)


def _json_text(data: bytes) -> str:
    """The text of a JSON file: UTF-8, or UTF-8 / UTF-16 / UTF-32 with a byte-order mark
    (raises UnicodeDecodeError otherwise)."""
    for bom, encoding in _JSON_BOMS:
        if data.startswith(bom):
            return data.decode(encoding)
    return data.decode("utf-8")


def _read_json(p: Path, name: str) -> tuple[list, Sequence[object] | None, Sequence[object] | None]:
    try:
        data = json.loads(_json_text(p.read_bytes()))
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


def write_json(sketch: Sketch, path: PathLike) -> None:
    """Write ``sketch`` as ``{"strokes": [...], "closed": [...], "clusters": [...]}``
    (:meth:`Sketch.save_json`)."""
    sketch.save_json(path)


# -- NPZ ----------------------------------------------------------------------------------


#: Largest number of values (coordinates, flags, ids) of one ``.npz`` member: 2 x 10^7,
#: the coordinates of 10^7 points (160 MB as float64), the SVG reader's point cap.
MAX_NPZ_VALUES = 20_000_000
_STROKE_KEY = re.compile(r"stroke_(0|[1-9][0-9]*)")


def _npz_member_shapes(p: Path, name: str) -> dict[str, tuple[int, ...]]:
    """The shape of every ``.npy`` member of the archive, from its header, after checking
    it against the member's real size (and :data:`MAX_NPZ_VALUES`) before anything is
    allocated: a header claiming ``(10**12, 2)`` or a zip bomb is an input error, not a
    ``MemoryError``."""
    shapes: dict[str, tuple[int, ...]] = {}
    try:
        with zipfile.ZipFile(p) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                key = info.filename[: -len(".npy")]
                with zf.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                    header = f.tell()
                n = math.prod(shape)
                if dtype.hasobject:
                    raise SketchError(
                        f"{name}: member {key!r} holds Python objects (pickled data is never "
                        "loaded); expected numeric arrays"
                    )
                if n > MAX_NPZ_VALUES:
                    raise SketchError(
                        f"{name}: member {key!r} declares {n} values (shape {shape}), more than "
                        f"the limit of {MAX_NPZ_VALUES}"
                    )
                if n * dtype.itemsize > info.file_size - header:
                    raise SketchError(
                        f"{name}: member {key!r} declares shape {shape} of {dtype} "
                        f"({n * dtype.itemsize} bytes) but holds only "
                        f"{max(0, info.file_size - header)} bytes of data"
                    )
                shapes[key] = tuple(shape)
    except SketchError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError) as e:
        raise SketchError(f"{name}: not a valid .npz file ({e})") from None
    except ValueError as e:  # bad magic or header
        raise SketchError(f"{name}: cannot read .npz: {e}") from None
    except (RuntimeError, NotImplementedError) as e:  # encrypted, unknown compression
        raise SketchError(f"{name}: cannot read .npz: {e}") from None
    except OSError as e:
        raise SketchError(f"{name}: cannot read: {e.strerror or e}") from None
    return shapes


def _read_npz(
    p: Path, name: str
) -> tuple[list, Sequence[object] | np.ndarray | None, Sequence[object] | np.ndarray | None]:
    if not zipfile.is_zipfile(p):
        raise SketchError(
            f"{name}: not a .npz archive (expected a zip file written by numpy.savez)"
        )
    members = _npz_member_shapes(p, name)
    if "points" in members:
        wanted = ["points", "offsets"]
    else:
        strokes_keys = [k for k in members if k.startswith("stroke_")]
        for k in strokes_keys:
            if not _STROKE_KEY.fullmatch(k):
                raise SketchError(
                    f"{name}: stroke arrays must be named stroke_<n> (n = 0, 1, 2, ... "
                    f"without sign, spaces or leading zeros), found {k!r}"
                )
        wanted = strokes_keys
    wanted += [k for k in ("closed", "clusters") if k in members]
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in wanted if k in z.files}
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
        index = sorted(int(k[len("stroke_") :]) for k in keys)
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


def write_npz(sketch: Sketch, path: PathLike) -> None:
    """Write ``sketch`` as ``.npz`` with ``points``, ``offsets``, ``closed``, ``clusters``
    (:meth:`Sketch.save_npz`)."""
    sketch.save_npz(path)
