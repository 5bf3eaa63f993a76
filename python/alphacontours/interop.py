"""Meshes for other tools: mesh files, meshio and trimesh objects, and the ``(L, M)`` pair
of robust_laplacian / libigl.

Frames
------
A :class:`~alphacontours.SketchMesh` lives in the sketch's own coordinates: for SVG files
(and every sketch format read by :func:`alphacontours.load`) **y points down**, as on the
screen. Mesh viewers (MeshLab, ParaView, Blender, trimesh) put y up, so a mesh written in
sketch coordinates opens upside down. The mesh files and objects made here are therefore
**upright** by default: a vertex ``(x, y)`` of the sketch becomes ``(x, -y, 0)``, and the
triangles are re-ordered so that they stay counter-clockwise seen from ``+z`` (normals
``+z``, towards the viewer). ``sketch_frame=True`` keeps the sketch's coordinates
``(x, y, 0)`` and its vertex order instead (the triangles are then clockwise seen from
``+z`` for a y-down sketch). The ``.npz`` format is the SketchMesh's own lossless data
(sketch coordinates, read back by :meth:`SketchMesh.load`) and is never flipped.

Formats
-------
``.obj`` is written here (meshio's OBJ writer takes no polylines and no header): a header
comment stating the frame, ``v x y 0``, ``f`` (1-based) and one ``l`` polyline per stroke.
``.ply``, ``.vtk``, ``.vtu``, ``.msh`` (Gmsh 4.1), ``.off`` and ``.stl`` go through
`meshio <https://github.com/nschloe/meshio>`_. ``.ply`` and ``.off`` carry the frame in a
header comment; ``.vtk`` and ``.vtu`` carry, per vertex, ``on_stroke`` (1 at stroke
samples) and ``boundary`` (1 on the boundary).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._files import _final_mode as final_mode
from ._files import atomic_open, atomic_write
from .errors import SketchError

if TYPE_CHECKING:

    from ._typing import MeshLike

__all__ = ["MESH_SUFFIXES", "to_meshio", "to_trimesh", "write_mesh"]

#: Suffixes :func:`write_mesh` writes.
MESH_SUFFIXES = (".obj", ".ply", ".vtk", ".vtu", ".msh", ".off", ".stl", ".npz")

_MESHIO_FORMAT = {
    ".ply": "ply",
    ".vtk": "vtk",
    ".vtu": "vtu",
    ".msh": "gmsh",
    ".off": "off",
    ".stl": "stl",
}


def frame_note(sketch_frame: bool) -> str:
    """The one-line statement of the frame written into mesh file headers."""
    if sketch_frame:
        return (
            "alphacontours mesh: sketch coordinates (x right, y down for SVG sketches), z = 0"
        )
    return (
        "alphacontours mesh: upright frame x right, y up (file y = -sketch y, SVG's y-down "
        "flipped), z = 0; faces counter-clockwise seen from +z"
    )


def exported_arrays(
    mesh: MeshLike, *, sketch_frame: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(V, 3)`` and triangles ``(F, 3)`` in the export frame (see the module
    docstring): upright ``(x, -y, 0)`` with the vertex order of each triangle reversed,
    or the sketch's ``(x, y, 0)`` with ``sketch_frame=True``."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    pts = np.zeros((len(v), 3))
    pts[:, 0] = v[:, 0]
    if sketch_frame:
        pts[:, 1] = v[:, 1]
        return pts, t.copy()
    pts[:, 1] = -v[:, 1]
    return pts, t[:, ::-1].copy()


def to_meshio(mesh: MeshLike, *, sketch_frame: bool = False) -> Any:
    """The mesh as a :class:`meshio.Mesh` (triangles; point data ``on_stroke`` and
    ``boundary``), upright unless ``sketch_frame`` (see the module docstring).

    Raises
    ------
    ImportError
        meshio is not installed (``pip install meshio``).
    """
    try:
        import meshio
    except ImportError:
        raise ImportError(
            "to_meshio needs meshio: pip install meshio"
        ) from None
    pts, tri = exported_arrays(mesh, sketch_frame=sketch_frame)
    n = len(pts)
    on_stroke = np.zeros(n, dtype=np.int32)
    if mesh.stroke_vertices:
        on_stroke[np.concatenate([np.asarray(s, dtype=np.int64) for s in mesh.stroke_vertices])] = 1
    boundary = np.zeros(n, dtype=np.int32)
    boundary[np.asarray(mesh.boundary_vertices, dtype=np.int64)] = 1
    return meshio.Mesh(
        pts,
        [("triangle", tri.astype(np.int32))],
        point_data={"on_stroke": on_stroke, "boundary": boundary},
    )


def to_trimesh(mesh: MeshLike, *, sketch_frame: bool = False) -> Any:
    """The mesh as a :class:`trimesh.Trimesh` (``process=False``: vertices and faces as
    they are), upright unless ``sketch_frame`` (see the module docstring).

    Raises
    ------
    ImportError
        trimesh is not installed (``pip install trimesh``).
    """
    try:
        import trimesh
    except ImportError:
        raise ImportError(
            "to_trimesh needs trimesh: pip install trimesh (or alphacontours[mesh])"
        ) from None
    pts, tri = exported_arrays(mesh, sketch_frame=sketch_frame)
    return trimesh.Trimesh(vertices=pts, faces=tri, process=False)


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path in the folder of ``path`` with the same suffix; renamed to
    ``path`` when the block ends without an error, removed otherwise."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.stem}.", suffix=path.suffix, dir=str(path.parent or Path("."))
    )
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, final_mode(str(path)))  # the umask's mode, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        with _suppress():
            os.unlink(tmp)
        raise


@contextmanager
def _suppress() -> Iterator[None]:
    try:
        yield
    except OSError:
        pass


def write_mesh(
    mesh: MeshLike, path: str | os.PathLike[str], *, sketch_frame: bool = False
) -> None:
    """Write the mesh; the suffix of ``path`` picks the format (:data:`MESH_SUFFIXES`).

    The file is written atomically (a temporary file in the same folder, then renamed).
    Frames and formats: see the module docstring.

    Raises
    ------
    SketchError
        Unknown suffix, or the file cannot be written.
    ImportError
        meshio is missing for a format it writes.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise SketchError(
            f"{path}: unknown mesh format {suffix or '(no suffix)'!r} "
            f"(expected {', '.join(MESH_SUFFIXES)})"
        )
    try:
        with atomic_path(path) as tmp:
            if suffix == ".npz":
                _write_npz(mesh, tmp)
            elif suffix == ".obj":
                _write_obj(mesh, tmp, sketch_frame)
            else:
                _write_meshio(mesh, tmp, suffix, sketch_frame)
    except OSError as e:
        raise SketchError(f"{path}: cannot write: {e.strerror or e}") from None


def _write_obj(mesh: MeshLike, path: Path, sketch_frame: bool) -> None:
    pts, tri = exported_arrays(mesh, sketch_frame=sketch_frame)
    lines = [f"# {frame_note(sketch_frame)}", "# l records: the strokes, as mesh vertex polylines"]
    lines += [f"v {x:.17g} {y:.17g} 0" for x, y, _ in pts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in tri]
    for sv in mesh.stroke_vertices:
        if len(sv) >= 2:
            lines.append("l " + " ".join(str(int(i) + 1) for i in sv))
    atomic_write(path, "\n".join(lines) + "\n", encoding="ascii")


def _write_meshio(mesh: MeshLike, path: Path, suffix: str, sketch_frame: bool) -> None:
    import warnings

    m = to_meshio(mesh, sketch_frame=sketch_frame)
    kw: dict[str, Any] = {}
    if suffix in (".ply", ".off", ".stl", ".msh"):
        m.point_data = {}  # these formats hold geometry only (meshio would warn)
    if suffix == ".ply":
        kw["binary"] = False
    if suffix == ".stl":
        kw["binary"] = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # meshio's notes on unused data
        m.write(str(path), file_format=_MESHIO_FORMAT[suffix], **kw)
    if suffix in (".ply", ".off"):
        _insert_comment(path, suffix, sketch_frame)


def _insert_comment(path: Path, suffix: str, sketch_frame: bool) -> None:
    """Put the frame note into the header of an ASCII .ply (after the format line) or
    .off file (after the OFF line)."""
    text = path.read_text(encoding="ascii")
    note = frame_note(sketch_frame)
    first, _, rest = text.partition("\n")
    if suffix == ".ply":
        fmt, _, body = rest.partition("\n")
        text = f"{first}\n{fmt}\ncomment {note}\n{body}"
    else:
        text = f"{first}\n# {note}\n{rest}"
    atomic_write(path, text, encoding="ascii")


def _write_npz(mesh: MeshLike, path: Path) -> None:
    def ragged(arrs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        sizes = [len(a) for a in arrs]
        flat = np.concatenate(arrs) if arrs else np.zeros(0, dtype=np.int64)
        return flat.astype(np.int64), np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)

    sv, sv_off = ragged(mesh.stroke_vertices)
    bl, bl_off = ragged(mesh.boundary_loops)
    with atomic_open(path, "wb") as f:
        np.savez_compressed(
            f,
            vertices=mesh.vertices,
            triangles=mesh.triangles,
            stroke_vertices=sv,
            stroke_offsets=sv_off,
            boundary_loops=bl,
            boundary_offsets=bl_off,
        )
