"""Ctrl-C in the ``alphacontours`` command (:mod:`alphacontours._entry`): at any moment
it ends the command with one line on stderr and exit status 130, never a traceback.

The quiet handler is installed before anything heavy is imported (the command line
imports numpy, the subcommand scipy and matplotlib: most of the first second), and again
once the command has run (the interpreter's exit: atexit handlers, thread joins). While
the command itself runs, SIGINT raises ``KeyboardInterrupt`` as usual, so that the
commands can clean up (``batch`` writes the summary of what was done) and long core
calls are cancelled; :func:`alphacontours.cli.main` turns it into the same line.

After the last atexit handler SIGINT is ignored: the interpreter's finalisation resets a
Python-level handler to the system default, and a Ctrl-C in that last moment would kill the
process without a word; the command's work and status are final by then.

The handler is installed by the package's ``__init__``, first thing, when the process is
the command (:func:`early`). Before that Python itself starts (``site``, the wrapper's
``import re``): a Ctrl-C there ends the process by the signal, or with Python's own
traceback of its start-up, which no code of this package can prevent.
"""

from __future__ import annotations

import atexit
import os
import signal
import sys

#: The line printed on a Ctrl-C (also by :func:`alphacontours.cli.main`).
INTERRUPTED = "alphacontours: interrupted"

#: Exit status after a Ctrl-C (128 + SIGINT, as a shell reports a process killed by it).
EXIT_INTERRUPTED = 130

_installed = False
_at_exit_registered = False


def _quiet_exit(signum: int, frame: object) -> None:
    for stream in (sys.stdout, sys.stderr):  # what was printed before stays printed
        try:
            stream.flush()
        except Exception:
            pass
    try:
        os.write(2, (INTERRUPTED + "\n").encode())
    finally:
        os._exit(EXIT_INTERRUPTED)


def _ignore_from_here() -> None:
    # The last atexit handler (registered first): from here on the interpreter finalises,
    # and resets a Python-level SIGINT handler to the system default on the way, so a
    # Ctrl-C in that last moment would kill the process silently (status -2). Ignored, it
    # leaves the command's own status; the command's work is done by then.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def quiet() -> None:
    """SIGINT ends the process at once, with the line and status 130 (only when the
    process was started as the ``alphacontours`` command)."""
    global _at_exit_registered
    if _installed:
        signal.signal(signal.SIGINT, _quiet_exit)
        if not _at_exit_registered:  # first: atexit runs it after every other handler
            _at_exit_registered = True
            atexit.register(_ignore_from_here)


def install() -> None:
    """Install the quiet handler (the entry point, whatever ``__main__`` is)."""
    global _installed
    _installed = True
    quiet()


def interruptible() -> None:
    """SIGINT raises ``KeyboardInterrupt`` (Python's default), while a command runs."""
    if _installed:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def early() -> None:
    """Install the quiet handler (from the package's ``__init__``) when this process is
    the ``alphacontours`` command: its ``__main__`` is a console-script wrapper that
    imports ``alphacontours._entry`` (other programs that happen to be called
    ``alphacontours`` keep Python's handler)."""
    global _installed
    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    try:
        with open(main_file or "", "rb") as f:
            wrapper = b"alphacontours._entry" in f.read(4096)
    except OSError:
        return
    if wrapper:
        _installed = True
        quiet()
