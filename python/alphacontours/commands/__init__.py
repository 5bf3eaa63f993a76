"""Subcommands of the ``alphacontours`` command line beyond ``info``, ``shape`` and
``demo``.

Each module here defines ``register(subparsers)``, which adds one subcommand with
``set_defaults(func=run)``; ``run(args) -> int`` returns the exit status and raises
:class:`~alphacontours.SketchError` on bad input (the CLI turns it into exit status 2 and
one line on stderr). Modules are discovered automatically, in alphabetical order.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any


def register_all(subparsers: Any) -> None:
    """Add every subcommand module's parser to ``subparsers``."""
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        mod.register(subparsers)
