"""Safe output files: atomic writes, and outputs that never replace an input.

Every file the library and the command line write goes through :func:`atomic_open` (or
its shorthands :func:`atomic_write` and :func:`save_figure`): the data is written to a
temporary file in the destination's folder, flushed to disk, given the permissions a
plain ``open(path, "w")`` would give (``0o666`` minus the umask, or the mode of the file
it replaces), and renamed over the destination only when everything was written. A
failed write (disk full, a file-size limit, an exception while rendering, Ctrl-C) leaves
the previous file untouched and removes the temporary file.

:func:`check_not_input` refuses an output path that resolves to the same file as an
input (the same path, a symlink to it, a hard link), before any work is done.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO, Any, Union

from .errors import SketchError

PathLike = Union[str, "os.PathLike[str]"]

#: Prefix and suffix of the temporary files (hidden, so folder scans skip them).
TEMP_PREFIX = ".tmp-"
TEMP_SUFFIX = ".part"


def current_umask() -> int:
    """The process umask (read from ``/proc/self/status`` on Linux, where that does not
    change it; elsewhere set and restored)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _final_mode(path: str) -> int:
    """Permission bits for a new file at ``path``: those of the file it replaces, else
    ``0o666`` minus the umask (what ``open(path, "w")`` gives)."""
    try:
        st = os.stat(path)
        if stat.S_ISREG(st.st_mode):
            return stat.S_IMODE(st.st_mode)
    except OSError:
        pass
    return 0o666 & ~current_umask()


@contextmanager
def atomic_open(
    path: PathLike, mode: str = "w", *, encoding: str = "utf-8", newline: str | None = None
) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; on a clean exit it replaces
    ``path`` (atomically, ``os.replace``), on an exception it is removed and ``path`` is
    left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        The destination. Its folder must exist.
    mode : {"w", "wb"}
        Text or binary.
    encoding, newline
        For text mode, as in :func:`open`.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open: mode must be 'w' or 'wb', got {mode!r}")
    dest = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(dest))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX)
    try:
        if mode == "wb":
            f: IO[Any] = os.fdopen(fd, "wb")
        else:
            f = os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _final_mode(dest))
        os.replace(tmp, dest)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def atomic_write(path: PathLike, data: str | bytes, *, encoding: str = "utf-8") -> None:
    """Write ``data`` (text or bytes) to ``path`` atomically (see :func:`atomic_open`)."""
    if isinstance(data, bytes):
        with atomic_open(path, "wb") as f:
            f.write(data)
    else:
        with atomic_open(path, "w", encoding=encoding, newline="") as f:
            f.write(data)


def save_figure(fig: Any, path: PathLike, **kwargs: Any) -> None:
    """``fig.savefig`` into an atomically replaced file; the format comes from the
    suffix of ``path`` (``png``, ``svg``, ``pdf``, ...) unless ``format=`` is given."""
    dest = os.fspath(path)
    kwargs.setdefault("format", os.path.splitext(dest)[1].lstrip(".").lower() or "png")
    with atomic_open(dest, "wb") as f:
        fig.savefig(f, **kwargs)


def _same_file(a: str, b: str) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_not_input(output: PathLike, *inputs: PathLike | None) -> None:
    """Raise :class:`SketchError` when ``output`` resolves to the same file as one of
    ``inputs`` (same path, a symlink to it, a hard link to it); ``None`` inputs are
    skipped.

    Raises
    ------
    SketchError
        ``"<output>: the output would overwrite the input <input>"``.
    """
    out = os.fspath(output)
    for inp in inputs:
        if inp is None:
            continue
        name = os.fspath(inp)
        if _same_file(out, name):
            raise SketchError(
                f"{out}: the output would overwrite the input {name}; choose another name"
            )
