"""The ``alphacontours`` command's entry point (``[project.scripts]``): the command line
of :mod:`alphacontours.cli`, with Ctrl-C handled at every moment (see
:mod:`alphacontours._signals`: one line, exit status 130, never a traceback).
"""

from __future__ import annotations

import sys

from . import _signals


def main() -> int:
    """Run ``alphacontours`` with ``sys.argv``; the exit status."""
    _signals.install()  # before numpy & co. are imported
    try:
        from .cli import main as cli_main

        return cli_main()
    except KeyboardInterrupt:  # between the command and the quiet handler
        _signals.quiet()
        print(_signals.INTERRUPTED, file=sys.stderr)
        return _signals.EXIT_INTERRUPTED
    finally:
        _signals.quiet()  # the interpreter's exit
