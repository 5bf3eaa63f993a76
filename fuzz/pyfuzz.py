#!/usr/bin/env python3
"""A deterministic mutation fuzzer for alphacontours (no coverage feedback, no extra
dependency): the SVG, ``.scap`` and ``.m`` readers (through :func:`alphacontours.load` on
a temporary file, so the byte-level checks run too) and the core entry point
(:func:`alphacontours.alpha_contours` on sketches decoded from bytes, the same encoding
as the cargo-fuzz ``core`` target).

The inputs run in a worker subprocess, so a crash (a signal, an abort, a non-zero exit)
or a hang of the library is seen by this driver instead of killing it; the worker is
restarted and fuzzing goes on. Besides crashes (``crash``), the findings are:

- ``panic``: a Rust panic caught at the bindings (``AlphaContoursError`` "internal error");
- ``exception``: any exception that is not an ``AlphaContoursError``;
- ``unnamed``: a ``SketchError`` from a reader whose message does not name the file;
- ``invalid``: a shape that fails :meth:`SketchShape.validate`, or non-finite values;
- ``hang``: more than ``--timeout`` CPU seconds on one input (the worker is killed);
- ``slow``: more than ``--slow`` CPU seconds: reported, not a failure.

Every finding is written to ``--out`` (default ``fuzz/artifacts/py``) as a file that
``--check FILE`` replays; a finding worth keeping goes to ``tests/fuzz_corpus/`` and is
then run by ``tests/test_fuzz_regressions.py``.

Usage::

    python fuzz/pyfuzz.py                       # ALPHACONTOURS_FUZZ_SECONDS or 20 s
    python fuzz/pyfuzz.py --seconds 300 --seed 7 --targets svg,core
    python fuzz/pyfuzz.py --check tests/fuzz_corpus/svg/x.svg   # replay one input

Exit status: 0 when nothing was found (or only slow inputs), 1 when something was
(listed on stderr), 2 on usage errors. The run is deterministic for a given seed (the
time bound only decides how many inputs are tried).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import random
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "fuzz_corpus"
#: Fuzzed targets; "sketch" (``.sketch.json``, see :func:`check_sketch_json`) is replayed
#: by ``--check`` only.
TARGETS = ("svg", "scap", "m", "curves_m", "core")
ALL_TARGETS = (*TARGETS, "sketch")
SUFFIX = {
    "svg": ".svg",
    "scap": ".scap",
    "m": ".m",
    "curves_m": "_curves.m",
    "core": ".core",
    "sketch": ".sketch.json",
}
MAX_INPUT = 64 * 1024
#: Reported, but the run still passes.
NON_FAILING = ("slow", "known")
#: Substrings of the findings of known, reported bugs (one a line, ``#`` comments): such
#: findings are reported as "known" and do not fail the run. Remove a line with its fix.
KNOWN_FILE = ROOT / "fuzz" / "known_findings.txt"


def known_signatures() -> list[str]:
    if not KNOWN_FILE.is_file():
        return []
    lines = (ln.strip() for ln in KNOWN_FILE.read_text(encoding="utf-8").splitlines())
    return [ln for ln in lines if ln and not ln.startswith("#")]


#: Readers' outputs up to this many samples also go through the pipeline.
PIPELINE_MAX_SAMPLES = 400

# -- seeds ----------------------------------------------------------------------------------

NS = 'xmlns="http://www.w3.org/2000/svg"'
SEEDS: dict[str, list[bytes]] = {
    "svg": [
        s.encode()
        for s in (
            f'<svg {NS}><path d="M0 0 L10 0 L10 10 Z" stroke="black" fill="none"/></svg>',
            f'<svg {NS} viewBox="0 0 100 100" width="50"><g transform="translate(5 5) '
            'rotate(30)" stroke="#000"><path d="M10 10 C20 0 30 20 40 10 S60 0 70 10"/>'
            '<path d="m5 5 q10 10 20 0 t20 0 h10 v10 a5 5 0 1 0 10 0 z"/></g></svg>',
            f"<svg {NS}><style>.a{{stroke:black;fill:none}} .b{{fill:red}}</style>"
            '<polyline class="a" points="0,0 5,5 10,0 15,5"/><rect class="b" width="9" '
            'height="9"/><circle class="a" cx="20" cy="20" r="5"/><ellipse class="a" '
            'cx="5" cy="30" rx="4" ry="2"/><line class="a" x1="0" y1="40" x2="20" '
            'y2="40"/><polygon class="a" points="30 30 40 30 35 38"/></svg>',
            f'<svg {NS} xmlns:xlink="http://www.w3.org/1999/xlink"><defs><path id="p" '
            'd="M0 0 L5 5" stroke="black"/></defs><use href="#p" x="3"/><use '
            'xlink:href="#p" transform="scale(2)"/><svg x="10" y="10" viewBox="0 0 1 1" '
            'width="10" height="10"><path d="M0 0 L1 1" stroke="black"/></svg></svg>',
            '<?xml version="1.0" encoding="utf-8"?><!DOCTYPE svg><svg><path '
            'style="stroke:blue;stroke-width:2" d="M1.5.5l.5.5-1-1e0 .25-.25"/><g '
            'display="none"><path d="M0 0 L1 1" stroke="black"/></g></svg>',
        )
    ],
    "scap": [
        b"#593\t394\n@1\n{\n\t#1\t0\n\t@1\n\t340\t72.5\t0\n\t341.149\t73.8188\t0\n"
        b"\t350\t80\t0.5\n}\n{\n\t#7\t5\n\t1\t2\t0\n\t3\t4\t0.5\n\t1\t9\t0\n}\n"
        b"#154 [0, 18) --> #280\n",
        b"#100 80\r\n{\r\n#3 -1\r\n1 1\r\n2 2\r\n5 1\r\n}\r\n",
    ],
    "m": [
        b"% sketch\nboundaryCurve{1} = [0, 0; 10, 0; 10, 10; ];\n"
        b"boundaryCurve{2} = [0, 5; 5, 5; 5, 20; ];\nopenCurve = [true false];\n",
    ],
    "curves_m": [
        b"nCurves\n2\ncurve1\n3\n0 0 5 0 5 5\ncurve2\n2\n0 1 4 1\n",
    ],
}

#: Tokens spliced into text inputs.
TOKENS = [
    b"<g>",
    b"</g>",
    b"<svg>",
    b"</svg>",
    b"<path d='",
    b"' stroke='black'/>",
    b"<use href='#p'/>",
    b' transform="scale(0)"',
    b' transform="scale(NaN)"',
    b' transform="matrix(0 0 0 0 0 0)"',
    b' transform="scale(1e30)"',
    b' transform="rotate(90)"',
    b' transform="skewX(89.9999)"',
    b' stroke="black"',
    b' fill="none"',
    b' stroke-width="0"',
    b' display="none"',
    b' viewBox="0 0 0 0"',
    b' width="-1"',
    b"<![CDATA[",
    b"]]>",
    b"<!--",
    b"-->",
    b"&amp;",
    b"&#0;",
    b"&#xFFFF;",
    b"\x00",
    b"\xef\xbb\xbf",
    b"\xff\xfe",
    b"\x1f\x8b",
    b"M",
    b"m",
    b"L",
    b"l",
    b"C",
    b"c",
    b"Q",
    b"T",
    b"S",
    b"A",
    b"a",
    b"Z",
    b"z",
    b"H",
    b"V",
    b" 0 ",
    b" -0 ",
    b" 1e308 ",
    b" -1e308 ",
    b" 3.4e38 ",
    b" 1e-320 ",
    b" NaN ",
    b" inf ",
    b" 1e999 ",
    b" .5.5 ",
    b" 9999999999999999999999 ",
    b" 1e-9 ",
    b" 1e9 ",
    b" 2147483648 ",
    b"{",
    b"}",
    b"#",
    b"@",
    b"\n",
    b"\r\n",
    b"\t",
    b";",
    b"[",
    b"]",
    b"=",
    b",",
    b"...",
    b"%",
    b"boundaryCurve{1} = [",
    b"openCurve = [",
    b"nCurves\n",
    b"curve1\n",
    b"true",
    b"false",
]
NUMBERS = [
    b"0",
    b"-0",
    b"1",
    b"-1",
    b"1e308",
    b"-1e308",
    b"1.7976931348623157e308",
    b"3.4e38",
    b"3.5e38",
    b"1e-320",
    b"5e-324",
    b"nan",
    b"NaN",
    b"inf",
    b"-inf",
    b"1e999",
    b"1e9",
    b"1e-9",
    b"123456789012345678901234567890",
    b"0.1",
    b"2147483647",
    b"-2147483649",
    b"4294967296",
    b"1e",
    b"--1",
    b"0x10",
    b"1_0",
]


# -- the core encoding (same as fuzz/fuzz_targets/core.rs) -----------------------------------


def decode_core(data: bytes) -> tuple[list[list[tuple[float, float]]], dict] | None:
    """Bytes to (strokes, options). Byte 0: flags (bit 0 grid mode; bits 1-2: scale 1,
    1e-9, 1e9, or offset 1e6; bit 3 closed strokes); byte 1: alpha (0 automatic, else k/8
    grid units); byte 2: step (0: 2% of the diagonal, else k/16 units); then points, 0xFF starting a
    new stroke: grid mode one byte (b & 15, b >> 4), else two little-endian int16 / 64."""
    if len(data) < 4:
        return None
    flags, a, h = data[0], data[1], data[2]
    grid = bool(flags & 1)
    scale, offset = [(1.0, 0.0), (1e-9, 0.0), (1e9, 0.0), (1.0, 1e6)][(flags >> 1) & 3]
    closed = bool(flags & 8)
    strokes: list[list[tuple[float, float]]] = [[]]
    i = 3
    while i < len(data):
        b = data[i]
        if b == 0xFF:
            strokes.append([])
            i += 1
            continue
        if grid:
            p = (float(b & 15), float(b >> 4))
            i += 1
        else:
            if i + 4 > len(data):
                break
            x, y = struct.unpack_from("<hh", data, i)
            p = (x / 64.0, y / 64.0)
            i += 4
        strokes[-1].append((p[0] * scale + offset, p[1] * scale + offset))
    if sum(len(s) for s in strokes) > 200 or len(strokes) > 64:
        return None
    unit = 1.0 if grid else 16.0
    opts = {
        "alpha": None if a == 0 else a / 8.0 * unit * scale,
        "step": None if h == 0 else h / 16.0 * unit * scale,
        "step_frac": 0.02,
        "closed": closed,
    }
    return strokes, opts


def _core_seeds(rng: random.Random, n: int) -> list[bytes]:
    out = []
    for _ in range(n):
        flags = rng.choice([1, 1, 1, 0, 3, 5, 7, 9, 0, 2, 4])
        head = bytes([flags, rng.choice([0, 0, 8, 16, 24, 40, 1, 255]), rng.choice([0, 0, 4, 8])])
        body = bytearray()
        for _ in range(rng.randint(1, 8)):
            k = rng.randint(1, 8)
            if flags & 1:
                body += bytes(rng.randrange(255) for _ in range(k))
            else:
                for _ in range(k):
                    body += struct.pack("<hh", rng.randint(-2000, 2000), rng.randint(-2000, 2000))
            body.append(0xFF)
        out.append(head + bytes(body))
    return out


# -- mutation ---------------------------------------------------------------------------------


def mutate(data: bytes, rng: random.Random, pool: list[bytes]) -> bytes:
    b = bytearray(data)
    for _ in range(rng.choice([1, 1, 1, 2, 3, 5])):
        op = rng.randrange(10)
        n = len(b)
        if op == 0 and n:  # flip a bit
            i = rng.randrange(n)
            b[i] ^= 1 << rng.randrange(8)
        elif op == 1 and n:  # random byte
            b[rng.randrange(n)] = rng.randrange(256)
        elif op == 2:  # insert a token
            i = rng.randint(0, n)
            b[i:i] = rng.choice(TOKENS)
        elif op == 3 and n:  # delete a range
            i = rng.randrange(n)
            del b[i : i + rng.randint(1, 16)]
        elif op == 4 and n:  # duplicate a range, possibly many times
            i = rng.randrange(n)
            piece = b[i : i + rng.randint(1, 64)]
            b[i:i] = piece * rng.choice([1, 2, 8, 100])
        elif op == 5:  # replace a number
            digits = [i for i, c in enumerate(b) if 48 <= c <= 57]
            if digits:
                i = rng.choice(digits)
                j = i
                while j < n and (48 <= b[j] <= 57 or b[j] in b".eE-+"):
                    j += 1
                b[i:j] = rng.choice(NUMBERS)
        elif op == 6 and n:  # truncate
            del b[rng.randrange(n) :]
        elif op == 7 and pool:  # splice with another input
            o = rng.choice(pool)
            if o:
                i, j = rng.randint(0, n), rng.randrange(len(o))
                b[i:] = o[j:]
        elif op == 8 and n:  # swap two ranges
            i, j = sorted(rng.randrange(n) for _ in range(2))
            k = rng.randint(1, 16)
            b[i : i + k], b[j : j + k] = b[j : j + k], b[i : i + k]
        else:  # insert random bytes
            i = rng.randint(0, n)
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
    return bytes(b[:MAX_INPUT])


# -- the checks (run in the worker) -----------------------------------------------------------


class Finding(Exception):
    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(f"{kind}: {detail}")
        self.kind, self.detail = kind, detail


def _uncovered(shape, sketch) -> list:
    """Points along the input strokes farther than step / 2 from the shape (what the
    preprocessing may drop: hooks at sharp turns); zero-length strokes, and strokes
    shorter than the coordinates' resolution, are dropped as documented and skipped
    here. ``shape.validate()`` only sees the preprocessed strokes, so a stroke lost by
    the preprocessing is found here."""

    import numpy as np

    if not math.isfinite(shape.step):
        return []
    t = np.linspace(0.0, 1.0, 9)[:, None]
    parts = []
    # The pipeline computes relative to the bounding-box centre: a stroke whose extent is
    # below the floating-point resolution there is one point (dropped, with a warning).
    pts = np.concatenate(sketch.strokes)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    resolution = 4.0 * float(np.spacing(float(np.abs(hi - lo).max()) + 1e-300))
    for p, c in zip(sketch.strokes, sketch.closed):
        if len(p) < 2 or not (p != p[0]).any() or np.ptp(p, axis=0).max() <= resolution:
            continue
        q = np.vstack([p, p[:1]]) if c else p
        parts += [p] + [a + t * (b - a) for a, b in zip(q[:-1], q[1:])]
    if not parts:
        return []
    dense = np.concatenate(parts)
    x0, y0, x1, y1 = shape.bbox
    tol = 0.5 * shape.step + 1e-9 * math.hypot(x1 - x0, y1 - y0)
    inside = shape.contains(dense, tol=tol)
    return dense[~inside][:5].tolist()


def _check_shape(shape, what: str, sketch=None) -> None:
    import numpy as np

    from alphacontours import AlphaContoursError

    if not (math.isfinite(shape.alpha) and shape.alpha > 0 and math.isfinite(shape.area)):
        raise Finding("invalid", f"{what}: alpha {shape.alpha}, area {shape.area}")
    for c in shape.contours:
        if not np.isfinite(c.points).all():
            raise Finding("invalid", f"{what}: non-finite contour vertex")
    try:
        shape.validate()
    except AlphaContoursError as e:
        raise Finding("invalid", f"{what}: {e}") from None
    if sketch is not None:
        lost = _uncovered(shape, sketch)
        if lost:
            raise Finding("invalid", f"{what}: input stroke points outside the shape: {lost}")


def _pipeline(run, what: str, sketch=None) -> str:
    """Run ``run()`` (a pipeline call on ``sketch``); returns 'shape', 'input-error' or
    'stage-error'."""
    from alphacontours import AlphaContoursError, SketchError

    try:
        shape = run()
    except SketchError as e:
        # a Sketch has finite coordinates by construction: this is an internal NaN
        if sketch is not None and "non-finite" in str(e):
            raise Finding("invalid", f"{what}: finite input reported as non-finite: {e}") from None
        return "input-error"
    except AlphaContoursError as e:
        if "internal error" in str(e):
            raise Finding("panic", f"{what}: {e}") from None
        return "stage-error"
    _check_shape(shape, what, sketch)
    return "shape"


def _moved(shape, f):
    from alphacontours import Contour, SketchShape

    return SketchShape(
        alpha=shape.alpha, contours=[Contour(c.kind, f(c.points)) for c in shape.contours]
    )


def check_sketch_json(data: bytes) -> str:
    """A regression sketch: ``{"strokes": [[[x, y], ...], ...], "closed": [...],
    "alpha": float|null, "step": float|null, "preprocess": bool, "translate": [dx, dy],
    "quarter_turns": int, "rel": float}`` (all but ``strokes`` optional). The shape must
    be valid; with ``translate`` / ``quarter_turns``, the moved sketch must give the moved
    shape (area to ``rel``, default 1e-9, IoU > 0.999): else an ``invariance`` finding.
    ``"expect": "input-error"`` asks for a clear input error instead of a shape (an input
    beyond a documented limit). Other keys (``bug``, ``xfail``) are notes for the tests."""
    import numpy as np

    import alphacontours as ac
    from alphacontours.metrics import iou

    doc = json.loads(data)
    strokes = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in doc["strokes"]]
    closed = doc.get("closed")
    kw = {"alpha": doc.get("alpha"), "step": doc.get("step")}
    if not doc.get("preprocess", True):
        kw["preprocess"] = False
    run = lambda ps: ac.alpha_contours(ac.Sketch(ps, closed=closed), **kw)  # noqa: E731
    out = _pipeline(lambda: run(strokes), "sketch", ac.Sketch(strokes, closed=closed))
    expect = doc.get("expect", "shape")
    if out != expect:
        why = _last_error(lambda: run(strokes))
        raise Finding("error", f"expected {expect}, got {out}: {why}")
    if expect != "shape":
        return out
    moves = []
    if "translate" in doc:
        d = np.asarray(doc["translate"], dtype=np.float64)
        moves.append((f"translation by {d.tolist()}", lambda p: p + d))
    if "quarter_turns" in doc:
        q = int(doc["quarter_turns"])

        def rot(p, q=q):
            for _ in range(q):
                p = np.stack([-p[:, 1], p[:, 0]], axis=1)
            return p

        moves.append((f"rotation by {90 * q} degrees", rot))
    if moves:
        base = run(strokes)
        for what, f in moves:
            moved = run([f(p) for p in strokes])
            _check_shape(moved, what)
            fa = _moved(base, f)
            rel = abs(moved.area - fa.area) / abs(fa.area)
            j = iou(fa, moved)
            if rel > float(doc.get("rel", 1e-9)) or j <= 0.999:
                raise Finding(
                    "invariance",
                    f"{what}: area {moved.area!r} vs {fa.area!r} (rel {rel:.3g}), IoU {j:.6f}",
                )
    return "shape"


def _last_error(run) -> str:
    try:
        run()
    except Exception as e:
        return str(e)
    return ""


def check_input(target: str, data: bytes, tmpdir: Path) -> str:
    """Run one input; returns an outcome label, raises :class:`Finding`."""
    import numpy as np

    import alphacontours as ac
    from alphacontours import AlphaContoursError, SketchError

    try:
        if target == "sketch":
            return check_sketch_json(data)
        if target == "core":
            dec = decode_core(data)
            if dec is None:
                return "skipped"
            strokes, o = dec
            arrays = [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in strokes]
            if o["step"] is not None:
                length = sum(
                    float(np.linalg.norm(np.diff(a, axis=0), axis=1).sum()) for a in arrays
                )
                if length / o["step"] > 20_000:
                    return "skipped"
            try:
                sk = ac.Sketch(arrays, closed=o["closed"])
            except SketchError:
                return "input-error"
            return _pipeline(
                lambda: ac.alpha_contours(
                    sk, alpha=o["alpha"], step=o["step"], step_frac=o["step_frac"]
                ),
                "core",
                sk,
            )
        path = tmpdir / f"f{SUFFIX[target]}"
        path.write_bytes(data)
        try:
            sk = ac.load(path)
        except SketchError as e:
            if str(path) not in str(e):
                raise Finding("unnamed", f"error does not name the file: {e}") from None
            return "input-error"
        except AlphaContoursError as e:
            kind = "panic" if "internal error" in str(e) else "exception"
            raise Finding(kind, f"reader: {e}") from None
        for s in sk.strokes:
            if not np.isfinite(s).all():
                raise Finding("invalid", "reader returned non-finite coordinates")
        if sk.n_samples > PIPELINE_MAX_SAMPLES:
            return "read"
        return _pipeline(lambda: ac.alpha_contours(sk), f"{target} pipeline", sk)
    except Finding:
        raise
    except Exception as e:  # anything that is not one of ours
        raise Finding("exception", f"{type(e).__name__}: {e}") from None


def target_of(path: Path) -> str:
    name = path.name.lower()
    if name.endswith("_curves.m"):
        return "curves_m"
    if name.endswith(".sketch.json"):
        return "sketch"
    for t, suf in SUFFIX.items():
        if name.endswith(suf):
            return t
    raise SystemExit(f"pyfuzz: {path}: cannot tell the target from the suffix")


def worker() -> int:
    """Read framed inputs on stdin, answer one JSON line each on stdout."""
    inp, out = sys.stdin.buffer, sys.stdout
    with tempfile.TemporaryDirectory(prefix="acfuzz-") as tmp:
        tmpdir = Path(tmp)
        while True:
            head = inp.read(5)
            if len(head) < 5:
                return 0
            t, n = head[0], struct.unpack("<I", head[1:])[0]
            data = inp.read(n)
            try:
                res = {"outcome": check_input(TARGETS[t], data, tmpdir)}
            except Finding as f:
                res = {"finding": f.kind, "detail": f.detail[:2000]}
            out.write(json.dumps(res) + "\n")
            out.flush()


# -- the driver -------------------------------------------------------------------------------


class Worker:
    def __init__(self) -> None:
        self.p = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )

    def cpu_seconds(self) -> float:
        """CPU time of the worker so far (all threads; Linux /proc, else 0)."""
        try:
            fields = Path(f"/proc/{self.p.pid}/stat").read_text().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError, IndexError):
            return 0.0

    def run(self, target: str, data: bytes, timeout: float) -> dict:
        """One input: the worker's answer (with its CPU seconds in "cpu"), or
        {"finding": "crash"|"hang", ...}. A hang is more than ``timeout`` CPU seconds (the
        machine may be loaded: wall time alone would flag slow neighbours), or more than
        ``max(4 timeout, 60)`` wall seconds."""
        import selectors

        assert self.p.stdin and self.p.stdout
        cpu0, t0 = self.cpu_seconds(), time.monotonic()
        try:
            self.p.stdin.write(bytes([TARGETS.index(target)]) + struct.pack("<I", len(data)) + data)
            self.p.stdin.flush()
        except BrokenPipeError:
            return self._dead()
        sel = selectors.DefaultSelector()
        sel.register(self.p.stdout, selectors.EVENT_READ)
        while not sel.select(0.25):
            cpu, wall = self.cpu_seconds() - cpu0, time.monotonic() - t0
            if cpu > timeout or wall > max(4 * timeout, 60.0):
                self.kill()
                return {
                    "finding": "hang",
                    "detail": f"no answer after {cpu:.1f} CPU s ({wall:.1f} s wall)",
                }
        line = self.p.stdout.readline()
        if not line:
            return self._dead()
        res = json.loads(line)
        res["cpu"] = self.cpu_seconds() - cpu0
        return res

    def _dead(self) -> dict:
        try:
            rc = self.p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.kill()
            rc = self.p.returncode
        err = self.p.stderr.read().decode(errors="replace") if self.p.stderr else ""
        return {"finding": "crash", "detail": f"worker exit status {rc}: {err[-1500:]}"}

    def kill(self) -> None:
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()

    def close(self) -> None:
        if self.p.poll() is None and self.p.stdin:
            self.p.stdin.close()
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()


def load_corpus(dirs: list[Path]) -> dict[str, list[bytes]]:
    corpus: dict[str, list[bytes]] = {t: list(SEEDS.get(t, [])) for t in ALL_TARGETS}
    for d in dirs:
        if not d.is_dir():
            continue
        for p in sorted(d.rglob("*")):
            if p.is_file() and p.stat().st_size <= MAX_INPUT:
                try:
                    corpus[target_of(p)].append(p.read_bytes())
                except SystemExit:
                    continue
    return corpus


def fuzz(args: argparse.Namespace) -> int:
    targets = [t.strip() for t in args.targets.split(",") if t.strip()]
    for t in targets:
        if t not in TARGETS:
            print(f"pyfuzz: unknown target {t!r} (expected {', '.join(TARGETS)})", file=sys.stderr)
            return 2
    rng = random.Random(args.seed)
    corpus = load_corpus([CORPUS, *map(Path, args.corpus)])
    corpus["core"] += _core_seeds(rng, 32)
    out = Path(args.out)
    known = known_signatures()
    findings: list[tuple[str, str, Path]] = []
    seen: set[str] = set()
    outcomes: dict[str, int] = {}
    n = 0
    w = Worker()
    t0 = time.monotonic()
    deadline = t0 + args.seconds
    try:
        while time.monotonic() < deadline and (args.max_inputs <= 0 or n < args.max_inputs):
            target = targets[n % len(targets)]
            pool = corpus[target]
            data = rng.choice(pool) if n < len(targets) else mutate(rng.choice(pool), rng, pool)
            n += 1
            res = w.run(target, data, args.timeout)
            if "finding" not in res and res.get("cpu", 0.0) > args.slow:
                res = {"finding": "slow", "detail": f"{res['cpu']:.1f} CPU s ({res['outcome']})"}
            if "finding" in res and any(k in res.get("detail", "") for k in known):
                res = {"finding": "known", "detail": f"{res['finding']}: {res['detail']}"}
            if "finding" in res:
                kind = res["finding"]
                if kind in ("crash", "hang"):
                    w.kill()
                    w = Worker()
                digest = hashlib.sha1(data).hexdigest()[:12]
                # one file per (kind, first line of the message) to keep the output small
                first = (res.get("detail") or "").splitlines()[:1]
                key = f"{kind}:{target}:{first[0][:80] if first else ''}"
                if key not in seen:
                    seen.add(key)
                    out.mkdir(parents=True, exist_ok=True)
                    path = out / f"{kind}-{digest}{SUFFIX[target]}"
                    path.write_bytes(data)
                    findings.append((kind, res.get("detail", ""), path))
                    print(f"pyfuzz: {kind} on {target} input -> {path}", file=sys.stderr)
                outcomes[kind] = outcomes.get(kind, 0) + 1
            else:
                o = f"{target}:{res['outcome']}"
                outcomes[o] = outcomes.get(o, 0) + 1
                # keep inputs that read fine or made shapes: they seed deeper mutations
                if res["outcome"] in ("shape", "read") and len(pool) < 512:
                    pool.append(data)
    finally:
        w.close()
    dt = time.monotonic() - t0
    summary = ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
    print(f"pyfuzz: {n} inputs in {dt:.1f} s (seed {args.seed}): {summary}")
    failing = [f for f in findings if f[0] not in NON_FAILING]
    if findings:
        print(f"pyfuzz: {len(findings)} distinct finding(s):", file=sys.stderr)
        for kind, detail, path in findings:
            line = " ".join(detail.split())[:300]
            print(f"  {kind}: {path}: {line}", file=sys.stderr)
            print(f"    replay: python {Path(__file__).name} --check {path}", file=sys.stderr)
    return 1 if failing else 0


def check_files(paths: list[str]) -> int:
    """Replay inputs in this process: one JSON line per file; exit 1 on a finding."""
    status = 0
    with tempfile.TemporaryDirectory(prefix="acfuzz-") as tmp:
        for name in paths:
            p = Path(name)
            print(json.dumps({"begin": str(p)}), flush=True)
            try:
                res = {
                    "file": str(p),
                    "outcome": check_input(target_of(p), p.read_bytes(), Path(tmp)),
                }
            except Finding as f:
                res = {"file": str(p), "finding": f.kind, "detail": f.detail}
                status = 1
            print(json.dumps(res), flush=True)
    return status


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--seconds", type=float, default=float(os.environ.get("ALPHACONTOURS_FUZZ_SECONDS", "20"))
    )
    ap.add_argument("--seed", type=int, default=int(os.environ.get("ALPHACONTOURS_FUZZ_SEED", "1")))
    ap.add_argument("--targets", default=",".join(TARGETS))
    ap.add_argument("--timeout", type=float, default=20.0, help="CPU seconds per input (hang)")
    ap.add_argument(
        "--slow",
        type=float,
        default=5.0,
        help="CPU seconds above which an input is reported as slow (not a failure)",
    )
    ap.add_argument("--max-inputs", type=int, default=0, help="stop after this many (0: no limit)")
    ap.add_argument("--out", default=str(ROOT / "fuzz" / "artifacts" / "py"))
    ap.add_argument("--corpus", action="append", default=[], help="extra seed folder")
    ap.add_argument("--check", nargs="+", metavar="FILE", help="replay inputs and exit")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker()
    if args.check:
        return check_files(args.check)
    return fuzz(args)


if __name__ == "__main__":
    sys.exit(main())
