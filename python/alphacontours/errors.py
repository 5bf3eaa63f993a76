"""The exception family of alphacontours.

Every error the library raises on purpose is an :class:`AlphaContoursError`. Bad input
(unreadable files, malformed data, NaN coordinates, arrays of the wrong shape) raises
:class:`SketchError`, which is also a :class:`ValueError`.
"""

from __future__ import annotations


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
        super().__init__(message)
        self.stage = stage
        self.kind = kind


class SketchError(AlphaContoursError, ValueError):
    """The input sketch (file, array, option value) is unusable; the message names the
    file, the stroke and the problem when known."""

    def __init__(
        self, message: str, *, stage: str | None = None, kind: str | None = "input"
    ) -> None:
        super().__init__(message, stage=stage, kind=kind)
