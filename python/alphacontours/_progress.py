"""Progress bars and verbosity shared by the library and the command line.

One place decides whether a progress bar is shown: :func:`progress` wraps ``tqdm`` and
turns it off when standard error is not a terminal, or when the command line ran with
``-q/--quiet`` (:func:`set_verbosity`). Library code that loops over long work writes::

    from ._progress import progress
    for item in progress(items, desc="eigenpairs", total=len(items)):
        ...

and for work without a loop (a factorisation, one solver call) uses :func:`stage`::

    with stage("factorising L"):
        ...

Verbosity levels: 0 quiet (no bars, no info), 1 normal (bars on a terminal), 2 verbose
(bars and ``info`` messages, e.g. which pieces were kept).
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

T = TypeVar("T")

_VERBOSITY = 1


def set_verbosity(level: int) -> None:
    """Set the verbosity: 0 quiet, 1 normal (the default), 2 verbose."""
    global _VERBOSITY
    _VERBOSITY = int(level)


def verbosity() -> int:
    """The current verbosity level (0 quiet, 1 normal, 2 verbose)."""
    return _VERBOSITY


def bars_enabled() -> bool:
    """True when progress bars are drawn: not quiet, and standard error is a terminal."""
    if _VERBOSITY <= 0:
        return False
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


def progress(
    iterable: Iterable[T], *, desc: str, total: int | None = None, **kwargs: Any
) -> Iterator[T]:
    """Iterate over ``iterable`` with a tqdm bar on standard error when bars are enabled.

    Parameters
    ----------
    iterable
        The work items.
    desc
        A short label for the bar, e.g. ``"Steklov: layer potentials"``.
    total
        The number of items when ``iterable`` has no ``len``.
    **kwargs
        Passed to ``tqdm``.
    """
    if not bars_enabled():
        yield from iterable
        return
    from tqdm.auto import tqdm

    yield from tqdm(iterable, desc=desc, total=total, file=sys.stderr, leave=False, **kwargs)


@contextlib.contextmanager
def stage(desc: str) -> Iterator[None]:
    """Show ``desc`` as a one-step bar while the block runs (no-op when bars are off)."""
    if not bars_enabled():
        yield
        return
    from tqdm.auto import tqdm

    fmt = "{desc} {elapsed}"
    with tqdm(total=1, desc=desc, file=sys.stderr, leave=False, bar_format=fmt) as bar:
        yield
        bar.update(1)


def info(message: str) -> None:
    """Print an information line on standard error at verbosity >= 2 (``-v``)."""
    if _VERBOSITY >= 2:
        print(message, file=sys.stderr)
