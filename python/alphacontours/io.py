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

import os
from pathlib import Path

from . import _core
from ._sketch_files import read_json, read_npz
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
        strokes, closed, clusters = read_json(p, name)
    elif suffix == ".npz":
        strokes, closed, clusters = read_npz(p, name)
    else:
        strokes, closed, clusters = _core.read_sketch(name)
    return Sketch(strokes, closed=closed, clusters=clusters, source=name)


def write_json(sketch: Sketch, path: PathLike) -> None:
    """Write ``sketch`` as ``{"strokes": [...], "closed": [...], "clusters": [...]}``
    (:meth:`Sketch.save_json`)."""
    sketch.save_json(path)


def write_npz(sketch: Sketch, path: PathLike) -> None:
    """Write ``sketch`` as ``.npz`` with ``points``, ``offsets``, ``closed``, ``clusters``
    (:meth:`Sketch.save_npz`)."""
    sketch.save_npz(path)
