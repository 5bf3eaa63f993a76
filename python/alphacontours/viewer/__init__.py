"""An interactive viewer in the browser: ``alphacontours view SKETCH [SKETCH_B]``.

A local web server (127.0.0.1 only, standard library) and a page shipped in
``alphacontours/viewer/static`` (no CDN, works offline) that draws the strokes and the
shape, with an alpha slider, heat flow from a clicked point, ARAP handles and, with two
sketches, the functional-map correspondence. See ``docs/viewer.md``.

Example::

    from alphacontours.viewer import serve
    serve(["sketch.svg"], port=8770, open_browser=True)   # until Ctrl-C
"""

from __future__ import annotations

from .server import ViewerServer, serve
from .session import SketchSession

__all__ = ["SketchSession", "ViewerServer", "serve"]
