"""``alphacontours view``: the interactive viewer in the browser.

::

    alphacontours view SKETCH [SKETCH_B] [--port N] [--no-browser]
                       [--preprocess paper|original|none]

Serves the page on http://127.0.0.1:PORT/ until Ctrl-C (one line on stderr when it
starts, one when it stops). With two sketches the page also shows their functional-map
correspondence.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._args import add_preprocess_argument


def _port(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = -1
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535, got {text!r}")
    return v


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "view", help="interactive viewer in the browser (alpha slider, heat, ARAP, fmap)"
    )
    p.add_argument("sketch", metavar="SKETCH", help="sketch file (.svg, .scap, .m, .json, .npz)")
    p.add_argument(
        "sketch_b",
        metavar="SKETCH_B",
        nargs="?",
        default=None,
        help="a second sketch: shown beside the first, with their correspondence",
    )
    p.add_argument(
        "--port",
        type=_port,
        default=None,
        metavar="N",
        help="TCP port on 127.0.0.1 (default 8770, or a free one when taken; 0: any free)",
    )
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    add_preprocess_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..viewer import serve

    paths = [args.sketch] + ([args.sketch_b] if args.sketch_b else [])
    return serve(
        paths, port=args.port, open_browser=not args.no_browser, preprocess=args.preprocess
    )
