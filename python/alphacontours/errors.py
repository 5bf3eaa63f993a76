"""The exception family of alphacontours.

Every error the library raises on purpose is an :class:`AlphaContoursError`. Bad input
(unreadable files, malformed data, NaN coordinates, arrays of the wrong shape) raises
:class:`SketchError`, which is also a :class:`ValueError`.
"""

from __future__ import annotations

import unicodedata

#: Unicode categories escaped in messages: control characters (``Cc``: ESC, BEL, NUL,
#: CR ...), format characters (``Cf``: bidirectional overrides, zero-width ...), line and
#: paragraph separators, surrogates and unassigned code points.
_ESCAPED_CATEGORIES = ("Cc", "Cf", "Zl", "Zp", "Cs", "Cn")


def escape_controls(text: str) -> str:
    """``text`` with every character that could move the cursor, recolour or reorder a
    terminal (or is not printable) written as a Python escape (``\\x1b``, ``\\u202e``);
    spaces and printable characters are kept. Messages quote file names, stroke ids and
    file contents: printed as such they could rewrite the user's terminal."""
    if text.isprintable():
        return text
    out = []
    for c in text:
        if c == " " or unicodedata.category(c) not in _ESCAPED_CATEGORIES:
            out.append(c)
        else:
            out.append(repr(c)[1:-1] if c != "\\" else c)
    return "".join(out)


class AlphaContoursError(Exception):
    """Base class of every alphacontours error.

    Attributes
    ----------
    stage : str or None
        The pipeline stage that failed, when known (one of ``alphacontours._core.STAGES``:
        ``"preprocess"``, ``"gaps"``, ..., ``"manifold"``).
    kind : str or None
        What kind of failure, when known: ``"input"`` (bad input: a :class:`SketchError`),
        ``"precision"`` (valid input whose geometry the floating-point resolution of its
        coordinates cannot resolve) or ``"internal"`` (a bug or a Rust panic: please
        report the sketch).
    """

    def __init__(self, message: str, *, stage: str | None = None, kind: str | None = None) -> None:
        # Control and format characters from the input are escaped (see escape_controls).
        super().__init__(escape_controls(str(message)))
        self.stage = stage
        self.kind = kind


class SketchError(AlphaContoursError, ValueError):
    """The input sketch (file, array, option value) is unusable; the message names the
    file, the stroke and the problem when known."""

    def __init__(
        self, message: str, *, stage: str | None = None, kind: str | None = "input"
    ) -> None:
        super().__init__(message, stage=stage, kind=kind)
