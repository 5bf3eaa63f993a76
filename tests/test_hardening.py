"""Hardening (issue 13): data loss, local file access, hangs, crashes and wrong exit
classes found by using the tool as a hostile user would. Each test is one recipe of the
issue or a sibling of it; see docs/robustness.md."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
import zipfile
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import SketchError
from alphacontours._files import atomic_write, check_not_input
from alphacontours.cli import main

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'
PATH = '<path d="M0 0 L40 0 L40 40 L0 40 Z" stroke="black" fill="none"/>'
SQUARE = f"<svg {NS}>{PATH}</svg>"


class Run:
    """What a command-line run gave: exit status, stdout, stderr."""

    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def cli(*args: object) -> Run:
    """``alphacontours ARGS`` in this process (as test_robustness does): the exit status
    and what it printed."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 1
    return Run(int(code or 0), out.getvalue(), err.getvalue())


def one_line_error(r: Run | subprocess.CompletedProcess, status: int, *needles: str) -> str:
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


@pytest.fixture
def square_svg(tmp_path: Path) -> Path:
    p = tmp_path / "my.svg"
    p.write_text(SQUARE)
    return p


# -- 3. an output never replaces an input ---------------------------------------------------


@pytest.mark.parametrize("how", ["same", "symlink-out", "symlink-in", "hardlink", "dotted"])
def test_shape_refuses_to_write_over_its_input(tmp_path: Path, square_svg: Path, how: str) -> None:
    before = square_svg.read_bytes()
    sketch, out = square_svg, square_svg
    if how == "symlink-out":
        out = tmp_path / "link.svg"
        out.symlink_to(square_svg.name)
    elif how == "symlink-in":
        sketch = tmp_path / "link.svg"
        sketch.symlink_to(square_svg.name)
    elif how == "hardlink":
        out = tmp_path / "hard.svg"
        os.link(square_svg, out)
    elif how == "dotted":
        out = tmp_path / "." / "sub" / ".." / "my.svg"
        (tmp_path / "sub").mkdir()
    r = cli("shape", sketch, "-o", out)
    one_line_error(r, 2, "would overwrite the input")
    assert square_svg.read_bytes() == before


def test_json_sketch_refuses_its_own_json_and_other_commands_too(tmp_path: Path) -> None:
    p = tmp_path / "s.json"
    ac.Sketch([np.array([[0, 0], [40, 0], [40, 40], [0, 40.0]])], closed=True).save_json(p)
    before = p.read_bytes()
    one_line_error(cli("shape", p, "-o", p), 2, "would overwrite the input")
    # the subcommands that read a sketch and write a file of a sketch format
    one_line_error(cli("heat", p, "--source", "0,0", "-o", p), 2, "would overwrite the input")
    one_line_error(cli("harmonic", p, "--value", "0,0,1", "-o", p), 2, "would overwrite")
    handles = tmp_path / "h.json"
    handles.write_text('{"fixed": [[0, 0]], "handles": [{"from": [40, 40], "to": [45, 45]}]}')
    h_before = handles.read_bytes()
    one_line_error(cli("deform", p, "--handles", handles, "-o", p), 2, "would overwrite")
    one_line_error(cli("deform", p, "--handles", handles, "-o", handles), 2, "would overwrite")
    assert p.read_bytes() == before and handles.read_bytes() == h_before


def test_check_not_input_accepts_other_files(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text("[]")
    check_not_input(b, a, None)  # b does not exist: fine
    b.write_text("[]")
    check_not_input(b, a)  # two different files
    with pytest.raises(SketchError, match="would overwrite"):
        check_not_input(tmp_path / "." / "a.json", a)


# -- 4. atomic writes --------------------------------------------------------------------------


def test_failed_write_keeps_the_previous_file(tmp_path: Path) -> None:
    """A write cut short by a file-size limit (as a full disk), for every format of
    ``shape -o``: exit 2 with one line, the previous good file in place, no temporary file
    left."""
    sk = tmp_path / "in.svg"
    sk.write_text(SQUARE)
    suffixes = (".json", ".svg", ".geojson", ".png")
    good = {}
    for suffix in suffixes:
        out = tmp_path / f"out{suffix}"
        assert cli("shape", sk, "-o", out).returncode == 0
        good[suffix] = out.read_bytes()
        assert len(good[suffix]) > 2000  # the limit below cuts the new file short
    code = (
        "import contextlib, io, resource, sys\n"
        "from alphacontours.cli import main\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))\n"
        "for out in sys.argv[2:]:\n"
        "    err = io.StringIO()\n"
        "    with contextlib.redirect_stderr(err):\n"
        "        try:\n"
        "            main(['shape', sys.argv[1], '--step', '0.5', '-o', out])\n"
        "            print(out, 0, err.getvalue().strip())\n"
        "        except SystemExit as e:\n"
        "            print(out, e.code, err.getvalue().strip())\n"
    )
    outs = [str(tmp_path / f"out{s}") for s in suffixes]
    r = subprocess.run(
        [sys.executable, "-c", code, str(sk), *outs], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr[-2000:]
    lines = r.stdout.splitlines()
    assert len(lines) == len(suffixes), r.stdout
    for line, suffix in zip(lines, suffixes):
        assert f"out{suffix} 2 alphacontours: error: " in line and "cannot write" in line, line
        assert (tmp_path / f"out{suffix}").read_bytes() == good[suffix]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "in.svg",
        *sorted(f"out{s}" for s in suffixes),
    ]


def test_library_writers_are_atomic(tmp_path: Path) -> None:
    """Every writer of the library (sketch JSON/NPZ, shape JSON/SVG/GeoJSON/PNG, meshes
    OBJ/PLY/NPZ) under a file-size limit: the old file stays, no temporary file is left."""
    code = r"""
import os, resource, sys
import numpy as np
import alphacontours as ac
d = sys.argv[1]
t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
sk = ac.Sketch([np.c_[50 + 40 * np.cos(t), 50 + 40 * np.sin(t)]], closed=True)
shape = ac.alpha_contours(sk)
mesh = shape.triangulate()
writers = {
    "s.json": sk.save_json, "s.npz": sk.save_npz, "shape.json": shape.to_json,
    "shape.svg": shape.to_svg, "shape.geojson": shape.to_geojson, "shape.png": shape.save_png,
    "m.obj": mesh.save, "m.ply": mesh.save, "m.npz": mesh.save,
}
for name, w in writers.items():
    w(os.path.join(d, name))
resource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))
for name, w in writers.items():
    p = os.path.join(d, name)
    before = open(p, "rb").read()
    assert len(before) > 1000, name
    try:
        w(p)
    except (OSError, ac.SketchError):  # the mesh writer says which file it could not write
        pass
    else:
        raise SystemExit(f"{name}: no error under the file-size limit")
    assert open(p, "rb").read() == before, name
print("ok", sorted(os.listdir(d)))
"""
    r = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok"), r.stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]


def test_atomic_write_gives_the_umask_mode_or_keeps_the_old_one(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        atomic_write(tmp_path / "new.txt", "x")
        assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o640
        p = tmp_path / "kept.txt"
        p.write_text("old")
        p.chmod(0o604)
        atomic_write(p, b"new")
        assert stat.S_IMODE(p.stat().st_mode) == 0o604 and p.read_bytes() == b"new"
    finally:
        os.umask(old)


def test_batch_outputs_honour_the_umask(tmp_path: Path) -> None:
    inp = tmp_path / "in"
    inp.mkdir()
    (inp / "a.svg").write_text(SQUARE)
    old = os.umask(0o022)
    try:
        ac.batch(inp, tmp_path / "out", jobs=1)
    finally:
        os.umask(old)
    for name in ("a.json", "summary.csv"):
        assert stat.S_IMODE((tmp_path / "out" / name).stat().st_mode) == 0o644, name


# -- 5. batch resume verifies its outputs ----------------------------------------------------


def _batch_of_two_squares(tmp_path: Path) -> tuple[Path, Path]:
    """A finished ``batch`` of two square sketches: (input folder, output folder)."""
    inp, out = tmp_path / "in", tmp_path / "out"
    inp.mkdir()
    (inp / "a.svg").write_text(SQUARE)
    (inp / "b.svg").write_text(SQUARE.replace("40", "30"))
    ac.batch(inp, out, jobs=1)
    return inp, out


@pytest.mark.parametrize("damage", ["truncate", "replace", "edit-same-size"])
def test_batch_resume_recomputes_a_damaged_output(tmp_path: Path, damage: str) -> None:
    inp, out = _batch_of_two_squares(tmp_path)
    good = (out / "a.json").read_bytes()
    if damage == "truncate":
        (out / "a.json").write_bytes(good[: len(good) // 2])
    elif damage == "replace":
        (out / "a.json").write_bytes((out / "b.json").read_bytes())
    else:
        i = good.index(b'"alpha": ') + len(b'"alpha": ')
        digit = b"1" if good[i : i + 1] != b"1" else b"2"
        (out / "a.json").write_bytes(good[:i] + digit + good[i + 1 :])
    os.utime(out / "a.json")  # newer than the sketch, as an edit would leave it
    res = ac.batch(inp, out, jobs=1)
    rows = {r["file"]: r for r in res}
    assert rows["a.svg"]["cached"] is False and rows["b.svg"]["cached"] is True
    assert json.loads((out / "a.json").read_bytes())["area"] == json.loads(good)["area"]


@pytest.mark.parametrize(
    "junk",
    [b"\x00\xff not UTF-8\n", bytes(range(256)), b'[1, 2]\n"x"\n5\n', b'{"row": 5}\n',
     b'{"row": {"file": ["a.svg"]}}\n', b'{"row": {"file": "b.svg"}, "options": 7}\n'],
)  # fmt: skip
def test_batch_resume_survives_a_damaged_journal(tmp_path: Path, junk: bytes) -> None:
    # a journal damaged anywhere (disk errors, a kill in the middle of a line, an edit):
    # its bad lines are ignored, never an internal error (it was a UnicodeDecodeError)
    inp, out = _batch_of_two_squares(tmp_path)
    journal = out / ".alphacontours-batch.jsonl"
    good = journal.read_bytes()
    journal.write_bytes(junk + good[: len(good) // 2] + junk)
    r = cli("batch", inp, "-o", out, "-j", "1")
    assert r.returncode == 0 and "2 ok" in r.stdout, r.stderr
    rows = {r["file"]: r for r in ac.batch(inp, out, jobs=1)}
    assert all(row["cached"] and row["status"] == "ok" for row in rows.values()), rows


# -- 7. control bytes in messages --------------------------------------------------------------


def test_control_bytes_in_messages_are_escaped(tmp_path: Path) -> None:
    scap = tmp_path / "x.scap"
    scap.write_bytes(b"#100 80\n@1\n{\n#\x1b[2J\x07evil 0\n@2\n1 1 0\n5 5 1\n}\n")
    name = tmp_path / "bad\x1b]0;title\x07.svg"
    name.write_text("<svg")
    mfile = tmp_path / "c_curves.m"
    mfile.write_bytes(b"nCurves\n1\ncurve\x1b[31m1\n3\n0 0 5 0 5 5\n")
    for p in (scap, name, mfile):
        r = cli("shape", p, "-o", tmp_path / "o.json")
        line = one_line_error(r, 2)
        assert "\x1b" not in r.stderr and "\x07" not in r.stderr, repr(r.stderr)
        assert "\\x1b" in line, line
        with pytest.raises(SketchError) as e:
            ac.load(p)
        assert "\x1b" not in str(e.value) and "\\x1b" in str(e.value)


def test_bidi_override_in_a_file_name_is_escaped(tmp_path: Path) -> None:
    r = cli("shape", tmp_path / "gpj.\u202esvg", "-o", tmp_path / "o.json")
    line = one_line_error(r, 2)
    assert "\u202e" not in line and "\\u202e" in line


def test_control_bytes_in_result_lines_are_escaped(tmp_path: Path) -> None:
    # the errors were escaped, the lines of a success were not: the output name, `info`'s
    # sketch line, batch's error lines (the file name before the message)
    evil = "e\x1b]0;pwn\x07x\u202e.svg"
    (tmp_path / evil).write_text(SQUARE)
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / evil).write_text(SQUARE)
    (folder / "bad\x1b[2J.svg").write_text("<svg")
    runs = [
        cli("shape", tmp_path / evil, "-o", tmp_path / f"{evil}.json"),
        cli("info", tmp_path / evil),
        cli("mesh", tmp_path / evil, "-o", tmp_path / f"{evil}.obj"),
        cli("batch", folder, "-o", tmp_path / "out", "-j", "1"),
    ]
    assert [r.returncode for r in runs] == [0, 0, 0, 3], [r.stderr for r in runs]
    for r in runs:
        for c in ("\x1b", "\x07", "\u202e"):
            assert c not in r.stdout and c not in r.stderr, (repr(r.stdout), repr(r.stderr))
    assert "\\x1b]0;pwn\\x07x\\u202e.svg" in runs[0].stdout
    assert (tmp_path / f"{evil}.json").exists()  # the files keep their names


# -- 9. bad input reported as internal errors ----------------------------------------------


def _npz_with_header(path: Path, key: str, shape: tuple[int, ...], data: bytes) -> None:
    hdr = {"descr": "<f8", "fortran_order": False, "shape": shape}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, hdr)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(f"{key}.npy", buf.getvalue() + data)


@pytest.mark.parametrize(
    ("arrays", "needle"),
    [
        ({"stroke_+0": np.zeros((3, 2))}, "stroke_+0"),
        ({"stroke_0": np.zeros((3, 2)), "stroke_ 1": np.zeros((3, 2))}, "stroke_ 1"),
        ({"stroke_00": np.zeros((3, 2))}, "stroke_00"),
        ({"stroke_0": np.ones((3, 2)), "clusters": np.array([1e300])}, "out of range"),
        ({"stroke_0": np.ones((3, 2)), "clusters": np.array([2**63 + 4], dtype=np.uint64)},
         "out of range"),
    ],
)  # fmt: skip
def test_npz_names_and_cluster_ids_are_input_errors(tmp_path: Path, arrays, needle) -> None:
    p = tmp_path / "x.npz"
    np.savez(p, **arrays)
    r = cli("shape", p, "-o", tmp_path / "o.json")
    one_line_error(r, 2, needle)


def test_cluster_ids_beyond_64_bits_are_input_errors() -> None:
    for bad in (1e300, 2**63 + 4, -(2**63) - 1, float(2**63)):
        with pytest.raises(SketchError, match="out of range"):
            ac.Sketch([[[0, 0], [1, 1]]], clusters=[bad])
    assert ac.Sketch([[[0, 0], [1, 1]]], clusters=[2**63 - 1]).clusters == [2**63 - 1]


def test_npz_headers_are_checked_before_allocating(tmp_path: Path) -> None:
    liar = tmp_path / "liar.npz"  # claims 16 TB, holds 32 bytes
    _npz_with_header(liar, "stroke_0", (10**12, 2), bytes(32))
    one_line_error(cli("shape", liar, "-o", tmp_path / "o.json"), 2, "declares", "limit")
    small_liar = tmp_path / "small.npz"  # within the cap, but the data is not there
    _npz_with_header(small_liar, "stroke_0", (5_000_000, 2), bytes(32))
    with pytest.raises(SketchError, match="holds only 32 bytes"):
        ac.load(small_liar)


def test_npz_zip_bomb_is_refused_without_inflating_it(tmp_path: Path) -> None:
    """176 MB of zeros in a 170 kB archive: refused from the member's header, under a
    memory limit that loading it would exceed."""
    p = tmp_path / "bomb.npz"
    hdr = {"descr": "<f8", "fortran_order": False, "shape": (11_000_000, 2)}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, hdr)
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("stroke_0.npy", "w", force_zip64=True) as f:
            f.write(buf.getvalue())
            chunk = bytes(1 << 22)
            for _ in range(42):
                f.write(chunk)
    assert p.stat().st_size < 1_000_000
    code = (
        "import resource, sys\n"
        "import alphacontours as ac\n"
        "resource.setrlimit(resource.RLIMIT_AS, (1 << 31, 1 << 31))\n"
        "from alphacontours.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code, "shape", str(p), "-o", str(tmp_path / "o.json")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    one_line_error(r, 2, "22000000 values", "limit")


@pytest.mark.parametrize("name", ["a$b.svg", "x$\\frac{$y.svg", "$$.svg"])
def test_dollar_in_the_file_name_does_not_break_the_png(tmp_path: Path, name: str) -> None:
    p = tmp_path / name
    p.write_text(SQUARE)
    r = cli("shape", p, "-o", tmp_path / "o.png")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- 6. SVG images are never opened -------------------------------------------------------------


def test_svg_image_references_open_no_file(tmp_path: Path) -> None:
    """A FIFO as image reference (relative, absolute, file: URL, xlink:href, feImage):
    reading the SVG must neither block on it nor open it. A FIFO is a witness: opening it
    for reading would complete our blocked open for writing."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    hrefs = ["fifo", str(fifo), f"file://{fifo}", "/dev/zero"]
    imgs = "".join(f'<image href="{h}" width="9" height="9"/>' for h in hrefs)
    imgs += f'<image xlink:href="{fifo}" width="9" height="9"/>'
    imgs += f'<filter id="f"><feImage href="{fifo}"/></filter>'
    imgs += '<path d="M0 0 L5 5" stroke="black" filter="url(#f)"/>'
    svg = tmp_path / "img.svg"
    svg.write_text(f"<svg {NS}>{PATH}{imgs}</svg>")

    opened = threading.Event()
    cleanup = threading.Event()

    def writer() -> None:
        with open(fifo, "wb"):  # blocks until someone opens the FIFO for reading
            if not cleanup.is_set():
                opened.set()

    t = threading.Thread(target=writer, daemon=True)
    t.start()
    code = "import sys, alphacontours as ac; print(ac.load(sys.argv[1]).n_strokes)"
    try:
        r = subprocess.run(
            [sys.executable, "-c", code, str(svg)],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=tmp_path,
        )
    finally:
        cleanup.set()
        fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # release the writer
        t.join(10)
        os.close(fd)
    assert not opened.is_set(), "the SVG reader opened the image reference"
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["2"]  # the square and the filtered path; no image


# -- Smaller: invisible strokes, encodings, BOM ------------------------------------------------


@pytest.mark.parametrize(
    "element",
    [
        '<path d="M0 0 L5 5" stroke="black" opacity="0"/>',
        '<path d="M0 0 L5 5" stroke="black" stroke-opacity="0"/>',
        '<path d="M0 0 L5 5" style="stroke:#000;stroke-opacity:0"/>',
        '<path d="M0 0 L5 5" stroke="transparent"/>',
        '<path d="M0 0 L5 5" stroke="rgba(0,0,0,0)"/>',
        '<g opacity="0"><path d="M0 0 L5 5" stroke="black"/><g><line x1="1" y1="1" x2="3" '
        'y2="9" stroke="red"/></g></g>',
        '<g style="opacity:0"><polyline points="0,0 5,5 9,1" stroke="black"/></g>',
    ],
)
def test_invisible_strokes_are_not_strokes(tmp_path: Path, element: str) -> None:
    p = tmp_path / "x.svg"
    p.write_text(f"<svg {NS}>{PATH}{element}</svg>")
    assert ac.load(p).n_strokes == 1


def test_a_drawing_of_invisible_strokes_has_no_strokes(tmp_path: Path) -> None:
    p = tmp_path / "x.svg"
    p.write_text(f'<svg {NS}><path d="M0 0 L5 5" stroke="black" opacity="0"/></svg>')
    with pytest.raises(SketchError, match="opacity 0"):
        ac.load(p)
    p.write_text(f'<svg {NS}><path d="M0 0 L5 5" stroke="black" opacity="0.05"/></svg>')
    assert ac.load(p).n_strokes == 1


@pytest.mark.parametrize(
    ("declaration", "encoding"),
    [
        ('<?xml version="1.0" encoding="ISO-8859-1"?>', "latin-1"),
        ("<?xml version='1.0' encoding='latin1'?>", "latin-1"),
        ('<?xml version="1.0" encoding="windows-1252"?>', "cp1252"),
        ('<?xml version="1.0" encoding="UTF-16"?>', "utf-16"),  # with a byte-order mark
        ('<?xml version="1.0" encoding="UTF-16"?>', "utf-16-le"),  # without
        ('<?xml version="1.0" encoding="UTF-16"?>', "utf-16-be"),
        ('<?xml version="1.0" encoding="UTF-8"?>', "utf-8-sig"),
    ],
)
def test_svg_in_its_declared_encoding(tmp_path: Path, declaration: str, encoding: str) -> None:
    text = f"{declaration}\n<svg {NS}><title>café “€”</title>{PATH}</svg>"
    if encoding == "latin-1":
        text = text.replace("“€”", "")
    p = tmp_path / "x.svg"
    p.write_bytes(text.encode(encoding))
    sk = ac.load(p)
    assert sk.n_strokes == 1 and sk.bbox == (0.0, 0.0, 40.0, 40.0)


def test_undeclared_or_unknown_svg_encodings_are_errors(tmp_path: Path) -> None:
    p = tmp_path / "x.svg"
    p.write_bytes(f"<svg {NS}><title>caf\xe9</title>{PATH}</svg>".encode("latin-1"))
    with pytest.raises(SketchError, match="not UTF-8"):
        ac.load(p)
    p.write_bytes(
        f'<?xml version="1.0" encoding="KOI8-R"?><svg {NS}><title>\xe9</title>{PATH}</svg>'.encode(
            "latin-1"
        )
    )
    with pytest.raises(SketchError, match="koi8-r"):
        ac.load(p)


@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16", "utf-32"])
def test_json_with_a_byte_order_mark(tmp_path: Path, encoding: str) -> None:
    p = tmp_path / "x.json"
    p.write_bytes(json.dumps([[[0, 0], [1, 0], [1, 1]]]).encode(encoding))
    assert ac.load(p).n_samples == 3
    shape = ac.alpha_contours(ac.load(p))
    q = tmp_path / "shape.json"
    q.write_bytes(shape.to_json().encode(encoding))
    assert ac.SketchShape.from_json(q).area == pytest.approx(shape.area)


# -- Smaller: coordinates and option types ---------------------------------------------------


@pytest.mark.parametrize(
    "stroke",
    [
        [["0", "0"], ["1", "0"], ["1", "1"]],
        [[True, False], [False, True], [True, True]],
        [[True, 0.5], [0, 1], [1, 1]],
        [[b"1", b"2"], [b"3", b"4"]],
        [[None, 1], [2, 3]],
        np.array([["1", "2"], ["3", "4"]]),
        np.array([[True, False], [False, True]]),
        np.array(["2020-01-01", "2020-01-02", "2020-01-03", "2020-01-04"], "datetime64[D]").reshape(
            2, 2
        ),
        np.array([1, 2, 3, 4], dtype="timedelta64[s]").reshape(2, 2),
        np.array([[np.datetime64("2020-01-01"), 1], [2, 3]], dtype=object),
    ],
)
def test_non_numbers_are_not_coordinates(stroke) -> None:
    with pytest.raises(SketchError, match="stroke 0: expected real numbers"):
        ac.Sketch([stroke])


def test_numbers_of_every_kind_are_coordinates() -> None:
    from decimal import Decimal
    from fractions import Fraction

    for stroke in (
        [[1, 2], [3, 4]],
        [(1.5, 2), (3, 4)],
        [[Fraction(1, 2), Decimal("2")], [np.float32(3), np.int64(4)]],
        np.array([[1, 2], [3, 4]], dtype=np.uint8),
        np.array([[1, 2], [3, 4]], dtype=np.float16),
    ):
        assert ac.Sketch([stroke]).strokes[0].dtype == np.float64


@pytest.mark.parametrize("value", [True, False, np.True_, "1", b"1", None])
def test_option_values_must_be_numbers(value) -> None:
    sk = [[[0, 0], [10, 0], [10, 10], [0, 10]]]
    for name in ("alpha", "step"):
        if value is None:
            continue  # None means automatic
        with pytest.raises(SketchError, match=f"{name}: expected a positive number"):
            ac.alpha_contours(sk, **{name: value})


@pytest.mark.parametrize("value", [10**400, -(10**400), Fraction(10**400, 3), Decimal("1e400")])
def test_option_values_beyond_the_floats_are_input_errors(value) -> None:
    # 10**400 was an OverflowError (an internal error in the CLI's terms)
    sk = [[[0, 0], [10, 0], [10, 10], [0, 10]]]
    for name in ("alpha", "step"):
        with pytest.raises(SketchError, match=f"{name}: expected a positive number") as e:
            ac.alpha_contours(sk, **{name: value})
        assert len(str(e.value)) < 150
    with pytest.raises(SketchError, match=r"step_frac|step fraction"):
        ac.alpha_contours(sk, step_frac=value)


# -- Smaller: JSON timings ---------------------------------------------------------------------


def test_no_timings_makes_the_json_byte_identical(tmp_path: Path, square_svg: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        assert cli("shape", square_svg, "--no-timings", "-o", out).returncode == 0
    assert a.read_bytes() == b.read_bytes()
    assert json.loads(a.read_text())["timings"] == {"total": 0.0}
    c = tmp_path / "c.json"
    assert cli("shape", square_svg, "-o", c).returncode == 0
    assert json.loads(c.read_text())["timings"]["total"] > 0


def test_batch_no_timings_writes_byte_identical_outputs(tmp_path: Path) -> None:
    inp = tmp_path / "in"
    (inp / "sub").mkdir(parents=True)
    (inp / "a.svg").write_text(SQUARE)
    (inp / "sub" / "b.svg").write_text(SQUARE.replace("L40 40", "L30 50"))
    (inp / "bad.svg").write_text("<svg")  # an error row too
    runs = []
    for name in ("r1", "r2"):
        out = tmp_path / name
        r = cli("batch", inp, "-o", out, "-j", "1", "--no-timings", "--operators", "3")
        assert r.returncode == 3, r.stderr
        files = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
        runs.append({f: (out / f).read_bytes() for f in files})
    assert runs[0].keys() == runs[1].keys()
    assert {"a.json", "sub/b.json", "summary.csv"} <= {str(f) for f in runs[0]}
    for f in runs[0]:
        assert runs[0][f] == runs[1][f], f
    doc = json.loads(runs[0][Path("a.json")])
    assert doc["timings"] == {"total": 0.0}
    assert doc["operators"]["timings"] == {"mesh": 0.0, "eigenpairs": 0.0}
    header, *rows = runs[0][Path("summary.csv")].decode().splitlines()
    cols = header.split(",")
    timed = [i for i, c in enumerate(cols) if c.startswith("t_") or c == "wall_time"]
    assert len(timed) >= 5 and len(rows) == 3
    for row in rows:
        cells = row.split(",")
        assert all(cells[i] == "" for i in timed), row
    # resumed (all cached) and with timings: the same options give the same files again,
    # timed runs do not match untimed outputs (they are recomputed)
    again = cli("batch", inp, "-o", tmp_path / "r1", "-j", "1", "--no-timings", "--operators", "3")
    assert "2 ok (2 cached)" in again.stdout
    timed_run = cli("batch", inp, "-o", tmp_path / "r1", "-j", "1", "--operators", "3")
    assert "2 ok (0 cached)" in timed_run.stdout
    assert json.loads((tmp_path / "r1" / "a.json").read_text())["timings"]["total"] > 0


# -- 10. batch workers die with the batch; Ctrl-C ends with the summary ---------------------


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                st = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            if int(st.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        st = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return st.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.fixture
def slow_folder(tmp_path: Path) -> Path:
    inp = tmp_path / "in"
    inp.mkdir()
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    # 2.0-2.3 s from the batch's start to its end on 2 workers here (6 sketches: 1.4 s): the
    # signals at 0.05 s and 0.65 s land before its end on a machine 3x faster
    for i in range(12):
        ring = np.c_[50 + 40 * np.cos(t), 50 + (40 - i / 2) * np.sin(t)]
        hatch = [np.c_[np.full(50, x), np.linspace(20, 80, 50)] for x in range(20, 80, 4)]
        sk = ac.Sketch([ring, *hatch], closed=[True] + [False] * len(hatch))
        sk.save_json(inp / f"s{i}.json")
    return inp


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_batch_workers_exit_when_the_batch_is_killed(slow_folder: Path, tmp_path: Path) -> None:
    p = subprocess.Popen(
        [sys.executable, "-m", "alphacontours.cli", "batch", str(slow_folder), "-o",
         str(tmp_path / "out"), "-j", "2", "--step", "0.05", "--no-progress"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(workers) < 2:
            kids = _children(p.pid)
            workers = [k for k in kids if b"spawn_main" in Path(f"/proc/{k}/cmdline").read_bytes()]
            time.sleep(0.05)
        assert len(workers) == 2, "the batch did not start its workers"
    finally:
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.05)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, "workers outlived the killed batch"


@pytest.mark.parametrize("delays", [(0.05,), (0.6, 0.05)], ids=["start-up", "twice"])
def test_ctrl_c_ends_with_the_summary(slow_folder: Path, tmp_path: Path, delays) -> None:
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) once the batch runs,
    during the workers' start-up or twice: exit 130, the summary written, one line of
    explanation, no traceback."""
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "alphacontours.cli", "batch", str(slow_folder), "-o", str(out),
         "-j", "2", "--step", "0.05", "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    journal = out / ".alphacontours-batch.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not journal.exists():  # batch() has started
        time.sleep(0.02)
    for d in delays:
        time.sleep(d)
        os.killpg(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, stdout, stderr)
    assert "Traceback" not in stderr and "Error" not in stderr, stderr
    assert "sketches:" in stdout and (out / "summary.csv").exists(), stdout
    assert stderr.strip().splitlines()[-1].startswith("alphacontours: interrupted: ")


# -- 1. a tiny step; 2. many crossing strokes: bounded before allocating ------------------


def test_a_tiny_step_is_an_input_error(tmp_path: Path, square_svg: Path) -> None:
    for cmd in (["shape", square_svg, "--step", "1e-9", "-o", tmp_path / "x.json"],
                ["info", square_svg, "--step", "1e-9"]):  # fmt: skip
        one_line_error(cli(*cmd), 2, "step 1e-9 is too small", "limit of 4000000")
    sk = ac.load(square_svg)
    for kw in ({"step": 1e-9}, {"step_frac": 1e-12}, {"step": 1e-300}):
        with pytest.raises(SketchError, match="too small"):
            ac.alpha_contours(sk, **kw)
    huge = ac.Sketch([np.array([[0, 0], [1e12, 0], [1e12, 1e12], [0, 1e12]])], closed=True)
    with pytest.raises(SketchError, match="too small"):
        huge.preprocess(step=1.0)


def test_a_step_that_does_not_fit_in_memory_is_an_input_error(square_svg: Path) -> None:
    """8e5 samples (about 800 MB) under a 1.5 GB address-space limit: refused before the
    resampling, with exit 2 and one line, where the process used to abort."""
    code = (
        "import resource, sys\n"
        "from alphacontours.cli import main\n"
        "resource.setrlimit(resource.RLIMIT_AS, (3 << 29, 3 << 29))\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code, "shape", str(square_svg), "--step", "2e-4", "-o",
         str(square_svg.with_suffix(".json"))],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    one_line_error(r, 2, "not enough memory", "use a larger step")


def test_many_long_crossing_strokes_are_an_input_error() -> None:
    """10,000 random 2-point strokes in a square of side 316 cross about 8e6 times: an
    input error naming the cause (it used to abort on a 3.3 GB allocation)."""
    rng = np.random.default_rng(0)
    strokes = [rng.uniform(0, 316, (2, 2)) for _ in range(10_000)]
    with pytest.raises(SketchError, match="10000 strokes cross each other more than"):
        ac.alpha_contours(strokes, alpha=3.0, step=4.0)


# -- 8. a large alpha ----------------------------------------------------------------------


def test_beyond_the_diagonal_nothing_changes() -> None:
    t = np.linspace(0, 1.5 * np.pi, 60)
    arc = np.c_[50 + 40 * np.cos(t), 50 + 40 * np.sin(t)]
    strokes = [arc, np.array([[20.0, 30.0], [60.0, 70.0]]), np.array([[70.0, 20.0], [90.0, 5.0]])]
    sk = ac.Sketch(strokes)
    diag = sk.bbox_diagonal
    ref = ac.alpha_contours(sk, alpha=1.01 * diag)
    assert len(ref.gap_segments) > 0
    for alpha in (2 * diag, 1e3 * diag, 1e12):
        s = ac.alpha_contours(sk, alpha=alpha)
        assert np.array_equal(s.gap_segments, ref.gap_segments), alpha
        assert [c.points.tolist() for c in s.contours] == [c.points.tolist() for c in ref.contours]


# -- Ctrl-C while the command starts (imports) ------------------------------------------------

WRAPPER = """#!{python}
# -*- coding: utf-8 -*-
import re
import sys
from alphacontours._entry import main
if __name__ == '__main__':
    sys.argv[0] = re.sub(r'(-script\\.pyw|\\.exe)?$', '', sys.argv[0])
    sys.exit(main())
"""


def _wall_time(cmd: list[str], env: dict[str, str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    return time.perf_counter() - t


def test_ctrl_c_during_start_up_is_one_line_and_status_130(tmp_path: Path) -> None:
    # the console script exactly as pip writes it, run on the package imported here
    script = tmp_path / "bin" / "alphacontours"
    script.parent.mkdir()
    script.write_text(WRAPPER.format(python=sys.executable))
    script.chmod(0o755)
    env = dict(os.environ, PYTHONPATH=str(Path(ac.__file__).parents[1]))
    demo = Path(ac.__file__).with_name("data") / "demo_sketch.svg"
    command = [str(script), "info", str(demo)]
    # Python's own start-up (site, the wrapper's `import re`) comes before any code of the
    # package and can print its own traceback: the signals come after twice its time.
    # The command's own time (the fastest of three runs) sets where the others land, so
    # that a fast machine does not finish before them and a slow one does not move them
    # into Python's start-up.
    start = (
        2 * sorted(_wall_time([sys.executable, "-c", "import re, sys"], env) for _ in range(3))[1]
    )
    whole = min(_wall_time(command, env) for _ in range(3))
    assert whole > start, (whole, start)
    fractions = (0.0, 0.1, 0.2, 0.3, 0.6, 0.9)
    codes = []
    for f in fractions:
        at = start + f * (whole - start)
        t = time.perf_counter()
        p = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True
        )
        time.sleep(max(0.0, at - (time.perf_counter() - t)))
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        assert "Traceback" not in err, (f, err)
        if p.returncode != 0:  # (0: the command was done before the signal)
            assert (p.returncode, err) == (130, "alphacontours: interrupted\n"), (f, err)
        codes.append(p.returncode)
    # the first four land within the first third of the fastest run: before its end
    assert codes[:4] == [130] * 4, (codes, start, whole)
    # without a signal the same script runs the command
    r = subprocess.run(command, capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "alpha" in r.stdout, r.stderr


def test_the_command_line_in_process_keeps_the_callers_sigint_handler(square_svg: Path) -> None:
    before = signal.getsignal(signal.SIGINT)
    assert cli("info", square_svg).returncode == 0
    assert signal.getsignal(signal.SIGINT) is before


# A Ctrl-C that lands while the core fetches numpy's C API (the first array it returns):
# the fetch runs Python code (numpy's version check), where a KeyboardInterrupt became a
# panic with a traceback (seen once in CI, at 0.2 s after start-up). The signal is raised
# exactly there: in numpy's version check, when native code called it from the package.
TRIGGER = """import numpy.lib
_init = numpy.lib.NumpyVersion.__init__
def _at_the_fetch(self, v):
    caller = sys._getframe(1)
    if "alphacontours" in caller.f_code.co_filename:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # the handler runs between these bytecodes
            pass
    _init(self, v)
numpy.lib.NumpyVersion.__init__ = _at_the_fetch
"""


def _info_command_after(prelude: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """``alphacontours info`` on the demo, run as the command (``_entry.main``) in a fresh
    interpreter after the Python code ``prelude`` (which may use ``os``, ``signal``,
    ``sys`` and ``atexit``)."""
    demo = Path(ac.__file__).with_name("data") / "demo_sketch.svg"
    script = tmp_path / "command.py"
    script.write_text(
        "import atexit, os, signal, sys\n"
        + prelude
        + f"sys.argv = ['alphacontours', 'info', {str(demo)!r}]\n"
        + "from alphacontours._entry import main\nsys.exit(main())\n"
    )
    env = dict(os.environ, PYTHONPATH=str(Path(ac.__file__).parents[1]))
    return subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120
    )


def test_ctrl_c_while_the_core_fetches_the_numpy_api_is_one_line(tmp_path: Path) -> None:
    p = _info_command_after(TRIGGER, tmp_path)
    assert "Traceback" not in p.stderr and "panicked" not in p.stderr, p.stderr
    assert p.returncode == 130, (p.returncode, p.stderr)
    assert p.stderr.strip() == "alphacontours: interrupted"


# After the command, the interpreter's finalisation resets a Python-level SIGINT handler to
# the system default: a Ctrl-C then killed the process silently (status -2, seen in CI at
# 0.2 s, as `info` ends). The last atexit handler of the command ignores SIGINT instead;
# an atexit handler registered before the package (so run after it) sees that.
AT_EXIT = """def _last():
    h = signal.getsignal(signal.SIGINT)
    os.write(1, ("sigint at exit: " + ("ignored" if h == signal.SIG_IGN else repr(h))).encode())
atexit.register(_last)
"""


def test_the_command_ignores_ctrl_c_once_its_exit_handlers_have_run(tmp_path: Path) -> None:
    p = _info_command_after(AT_EXIT, tmp_path)
    assert p.returncode == 0, p.stderr
    assert "alpha" in p.stdout and p.stdout.endswith("sigint at exit: ignored"), p.stdout
