"""Usability of the command line and the Python conveniences (issue 15): the ``mesh``
command and its file frames, ``--preprocess``, ``-q``/``-v``, outputs checked before any
work, lazy subcommands, help on every option, and the SketchMesh/Sketch conveniences."""

from __future__ import annotations

import argparse
import contextlib
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import cli
from alphacontours.demo import DEMO_SVG

PAPER = "alphacontours-paper"


def run(*args: object) -> subprocess.CompletedProcess:
    """The command line, in this process (start-up is tested separately)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as e:
            code = e.code
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="module")
def demo_mesh() -> ac.SketchMesh:
    return ac.alpha_contours(ac.load(DEMO_SVG)).triangulate()


def _signed_areas(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    e1, e2 = v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


# -- mesh command and mesh files ----------------------------------------------------------


def test_mesh_command_every_format(tmp_path: Path, demo_mesh: ac.SketchMesh) -> None:
    import meshio

    v = demo_mesh.vertices
    for suffix in (".obj", ".ply", ".vtk", ".vtu", ".msh", ".off", ".stl", ".npz"):
        out = tmp_path / "sub" / f"demo{suffix}"  # the folder is created
        r = run("mesh", DEMO_SVG, "-o", out)
        assert r.returncode == 0, r.stderr
        assert f"{demo_mesh.n_vertices} vertices, {demo_mesh.n_triangles} triangles" in r.stdout
        if suffix == ".npz":
            back = ac.SketchMesh.load(out)  # sketch coordinates, lossless
            assert np.array_equal(back.vertices, v)
            assert np.array_equal(back.triangles, demo_mesh.triangles)
            continue
        m = meshio.read(out)
        tri = m.cells_dict["triangle"]
        assert len(tri) == demo_mesh.n_triangles
        if suffix == ".stl":
            continue  # STL stores triangles, not shared vertices
        p = m.points
        # upright: x kept, y flipped, z = 0; triangles counter-clockwise seen from +z
        assert np.allclose(p[:, 0], v[:, 0]) and np.allclose(p[:, 1], -v[:, 1])
        assert np.all(p[:, 2] == 0)
        assert np.all(_signed_areas(p[:, :2], tri) > 0)


def test_obj_header_frame_and_stroke_polylines(tmp_path: Path, demo_mesh) -> None:
    out = tmp_path / "m.obj"
    demo_mesh.save(out)
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# alphacontours mesh: upright frame x right, y up")
    vs = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    fs = np.array([[int(x) - 1 for x in ln.split()[1:]] for ln in lines if ln.startswith("f ")])
    ls = [ln for ln in lines if ln.startswith("l ")]
    assert np.array_equal(vs[:, 1], -demo_mesh.vertices[:, 1])
    assert np.all(_signed_areas(vs[:, :2], fs) > 0)
    assert len(ls) == sum(len(s) >= 2 for s in demo_mesh.stroke_vertices)
    # --sketch-frame: the sketch's own coordinates and vertex order
    demo_mesh.save(out, sketch_frame=True)
    lines = out.read_text().splitlines()
    assert "sketch coordinates" in lines[0]
    vs = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    assert np.array_equal(vs[:, :2], demo_mesh.vertices)
    ply = tmp_path / "m.ply"
    demo_mesh.save(ply)
    assert ply.read_text().splitlines()[2].startswith("comment alphacontours mesh: upright")


def test_mesh_command_options(tmp_path: Path, demo_mesh) -> None:
    plain = ac.SketchMesh.load(_mesh(tmp_path / "a.npz"))
    refined = ac.SketchMesh.load(_mesh(tmp_path / "b.npz", "--quality", "25"))
    assert refined.n_vertices > plain.n_vertices
    v, t = refined.vertices, refined.triangles
    ang = []
    for k in range(3):
        a = v[t[:, (k + 1) % 3]] - v[t[:, k]]
        b = v[t[:, (k + 2) % 3]] - v[t[:, k]]
        cos = np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        ang.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    assert np.percentile(np.min(ang, axis=0), 50) > 25.0  # refinement happened
    filled = ac.SketchMesh.load(_mesh(tmp_path / "c.npz", "--fill-holes"))
    assert filled.area >= plain.area and len(filled.boundary_loops) <= len(plain.boundary_loops)
    r = run("mesh", DEMO_SVG, "-o", tmp_path / "x.gltf")
    assert r.returncode == 2 and "unknown mesh format '.gltf'" in r.stderr
    r = run("mesh", DEMO_SVG, "-o", tmp_path / "x.obj", "--quality", "70")
    assert r.returncode == 2 and "--quality" in r.stderr


def _mesh(out: Path, *extra: str) -> Path:
    r = run("mesh", DEMO_SVG, "-o", out, *extra)
    assert r.returncode == 0, r.stderr
    return out


# -- --preprocess ---------------------------------------------------------------------------


@pytest.mark.shared
def test_preprocess_none_takes_curves_as_they_are(shared: Path, tmp_path: Path) -> None:
    src = shared / "sketches" / PAPER / "Letter_A_curves.m"
    want = {
        m: ac.alpha_contours(ac.load(src), **kw)
        for m, kw in (
            ("none", {"preprocess": False}),
            ("paper", {}),
            ("original", {"preprocessing": "original"}),
        )
    }
    got = {}
    for mode in want:
        out = tmp_path / f"{mode}.json"
        r = run("shape", src, "--preprocess", mode, "-o", out)
        assert r.returncode == 0, r.stderr
        got[mode] = ac.SketchShape.from_json(out)
        assert got[mode].area == pytest.approx(want[mode].area, rel=1e-12)
        assert sum(map(len, got[mode].strokes)) == sum(map(len, want[mode].strokes))
    # none keeps the curves' samples: as many samples as the file has
    assert sum(map(len, got["none"].strokes)) != sum(map(len, got["paper"].strokes))


def test_preprocess_on_every_shape_command() -> None:
    parser = cli.build_parser(full=True)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    builds_shape = {"shape", "mesh", "eigs", "steklov", "heat", "harmonic", "deform", "batch"}
    for name in builds_shape:
        opts = {o for a in sub.choices[name]._actions for o in a.option_strings}
        assert "--preprocess" in opts, name


# -- verbosity ------------------------------------------------------------------------------


@pytest.mark.shared
def test_sharp_angle_split_is_information(shared: Path, tmp_path: Path) -> None:
    koala = shared / "sketches" / PAPER / "Koala.svg"
    warnings = ac.alpha_contours(ac.load(koala)).warnings
    assert any(w.startswith("sharp-angle split") for w in warnings)
    normal = run("shape", koala, "-o", tmp_path / "k.json")
    verbose = run("-v", "shape", koala, "-o", tmp_path / "k.json")
    quiet = run("-q", "shape", koala, "-o", tmp_path / "k.json")
    assert normal.returncode == verbose.returncode == quiet.returncode == 0
    assert "sharp-angle" not in normal.stderr
    assert "alphacontours: info: sharp-angle split" in verbose.stderr
    assert quiet.stderr == ""
    assert quiet.stdout.rsplit(",", 1)[0] == normal.stdout.rsplit(",", 1)[0]  # but the time


def test_report_warnings_levels(capsys: pytest.CaptureFixture) -> None:
    from alphacontours._progress import set_verbosity
    from alphacontours.commands._args import report_warnings

    msgs = ["sharp-angle split: 3 piece(s) dropped", *(f"w{i}" for i in range(7))]
    try:
        for level, n_warn, n_info, more in ((0, 0, 0, 0), (1, 5, 0, 1), (2, 7, 1, 0)):
            set_verbosity(level)
            report_warnings(msgs)
            err = capsys.readouterr().err.splitlines()
            assert sum("warning: w" in e for e in err) == n_warn
            assert sum("info: sharp-angle" in e for e in err) == n_info
            assert sum("2 more" in e for e in err) == more
    finally:
        set_verbosity(1)


# -- fail early -----------------------------------------------------------------------------


def _boom(*a, **k):
    raise AssertionError("computed before the outputs were checked")


BAD_OUTPUTS = [
    ("eigs", [], "nothing to write"),
    ("eigs", ["-o", "{tmp}/x.txt"], "unknown picture format"),
    ("eigs", ["--npz", "{tmp}/x.csv"], "--npz"),
    ("steklov", ["-o", "{tmp}/file/x.png"], "not a folder"),
    ("heat", ["--source", "1,1", "-o", "{tmp}/x.gif"], "unknown output format"),
    ("harmonic", ["--value", "1,1,0", "-o", "{tmp}/x.txt"], "unknown output format"),
    ("mesh", ["-o", "{tmp}/x.gltf"], "unknown mesh format"),
    ("mesh", ["-o", "{tmp}/dir.obj"], "is a folder"),
    ("shape", ["-o", "{tmp}/file/x.json"], "not a folder"),
    ("shape", ["-o", "{sketch}"], "overwrite the input"),
]


@pytest.mark.parametrize("command, extra, needle", BAD_OUTPUTS)
def test_outputs_checked_before_computing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys, command, extra, needle
) -> None:
    import alphacontours.sketch

    (tmp_path / "file").write_text("in the way")
    (tmp_path / "dir.obj").mkdir()
    monkeypatch.setattr(alphacontours.sketch, "alpha_contours", _boom)
    sub = {"tmp": tmp_path, "sketch": DEMO_SVG}
    argv = [command, str(DEMO_SVG), *(a.format(**sub) for a in extra)]
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and needle in err[0], err


def test_never_writes_over_the_input(tmp_path: Path) -> None:
    src = tmp_path / "demo.svg"
    src.write_bytes(DEMO_SVG.read_bytes())
    r = run("shape", src, "-o", src)
    assert r.returncode == 2 and "overwrite the input" in r.stderr
    assert src.read_bytes() == DEMO_SVG.read_bytes()


def test_fmap_and_gallery_check_outputs_first(tmp_path: Path, monkeypatch, capsys) -> None:
    import alphacontours.io

    monkeypatch.setattr(alphacontours.io, "load", _boom)
    (tmp_path / "file").write_text("x")
    for argv in (
        ["fmap", str(DEMO_SVG), str(DEMO_SVG)],
        ["fmap", str(DEMO_SVG), str(DEMO_SVG), "-o", str(tmp_path / "m.bmp")],
        ["gallery", str(tmp_path / "file"), str(DEMO_SVG)],
    ):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        assert e.value.code == 2, argv
        assert "computed before" not in capsys.readouterr().err


# -- lazy subcommands, help, flags ----------------------------------------------------------


def test_version_and_help_import_no_subcommand() -> None:
    code = (
        "import sys\n"
        "from alphacontours import cli\n"
        "p = cli.build_parser(['--version'])\n"
        "p.format_help()\n"
        "loaded = [m for m in sys.modules if m.startswith('alphacontours.commands.')]\n"
        "assert loaded == ['alphacontours.commands._args'], loaded\n"
        "cli.build_parser(['eigs', 'x'])\n"
        "loaded = {m for m in sys.modules if m.startswith('alphacontours.commands.')}\n"
        "assert 'alphacontours.commands.eigs' in loaded, loaded\n"
        "assert 'alphacontours.commands.steklov' not in loaded, loaded\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_command_table_matches_the_modules() -> None:
    import pkgutil

    import alphacontours.commands as commands

    names = {m.name for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_")}
    assert names == set(cli.COMMANDS)
    parser = cli.build_parser(full=True)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    for name, text in cli.COMMANDS.items():
        assert helps[name] == text, name


def test_every_option_has_help_and_k_is_short() -> None:
    parser = cli.build_parser(full=True)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings and a.dest != "help":
                assert a.help, f"{name} {a.option_strings} has no help"
            if "--k" in a.option_strings or "-k" in a.option_strings:
                assert "-k" in a.option_strings, f"{name}: -k missing"
    fmap_opts = {o for a in sub.choices["fmap"]._actions for o in a.option_strings}
    assert {"-k", "--k", "--alpha", "--step"} <= fmap_opts


def test_quiet_and_verbose_exclusive() -> None:
    r = run("-q", "-v", "--version")
    assert r.returncode == 2 and "not allowed with" in r.stderr


# -- Python conveniences --------------------------------------------------------------------


def test_mesh_unpacking_repr_and_pictures(demo_mesh: ac.SketchMesh) -> None:
    V, F = demo_mesh
    assert V is demo_mesh.vertices and F is demo_mesh.triangles
    assert demo_mesh.VF[0] is V and demo_mesh.VF[1] is F
    text = repr(demo_mesh)
    assert text.startswith("SketchMesh(n_vertices=") and len(text) < 200 and "array" not in text
    svg = demo_mesh._repr_svg_()
    assert svg.startswith("<svg") and svg.count(" Z") >= demo_mesh.n_triangles
    sk = ac.load(DEMO_SVG)
    svg = sk._repr_svg_()
    assert svg.startswith("<svg") and svg.count("<path ") == sk.n_strokes
    assert "array" not in repr(sk)


def test_laplacian_pair(demo_mesh: ac.SketchMesh) -> None:
    L, M = ac.laplacian(demo_mesh, "cotan")
    assert (L != ac.cotan_laplacian(demo_mesh)).nnz == 0
    assert (M != ac.mass_matrix(demo_mesh)).nnz == 0
    L1, M1 = ac.laplacian(demo_mesh)  # the default: intrinsic, mollified
    assert abs(L1 @ np.ones(L1.shape[0])).max() < 1e-9
    assert (L1 - L1.T).nnz == 0 or abs(L1 - L1.T).max() < 1e-12
    assert M1.shape == L1.shape
    x = demo_mesh.vertices[:, 0]
    assert abs(L @ np.ones(len(x))).max() < 1e-9  # L 1 = 0
    assert x @ (L @ x) == pytest.approx(demo_mesh.area, rel=1e-9)  # |grad x|^2 = 1: PSD sign
    assert M.sum() == pytest.approx(demo_mesh.area, rel=1e-12)


def test_to_meshio_and_trimesh(demo_mesh: ac.SketchMesh) -> None:
    m = demo_mesh.to_meshio()
    assert np.allclose(m.points[:, 1], -demo_mesh.vertices[:, 1])
    on = m.point_data["on_stroke"]
    assert on.sum() == len(np.unique(np.concatenate(demo_mesh.stroke_vertices)))
    t = demo_mesh.to_trimesh()
    assert t.area == pytest.approx(demo_mesh.area, rel=1e-12)
    assert np.all(t.face_normals[:, 2] > 0.999)  # faces towards the viewer (+z)
    t2 = demo_mesh.to_trimesh(sketch_frame=True)
    assert np.array_equal(t2.vertices[:, :2], demo_mesh.vertices)


def test_missing_trimesh_is_a_clear_import_error(demo_mesh, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "trimesh", None)
    with pytest.raises(ImportError, match="pip install trimesh"):
        demo_mesh.to_trimesh()


def test_plot_field(demo_mesh: ac.SketchMesh, tmp_path: Path) -> None:
    f = demo_mesh.vertices[:, 0] - demo_mesh.vertices[:, 0].mean()
    ax = ac.plot_field(demo_mesh, f, title="x")
    art = ax.collections[0]
    assert np.allclose(np.asarray(art.get_array()), f)
    assert ax.get_title() == "x" and ax.yaxis_inverted() and len(ax.figure.axes) == 2
    assert art.norm.vmin == -art.norm.vmax  # signed values: centred at 0
    ax = ac.plot_field(demo_mesh, f, on="strokes", colorbar=False)
    seg_vals = np.asarray(ax.collections[0].get_array())
    n_seg = sum(max(len(s) - 1, 1) for s in demo_mesh.stroke_vertices)
    assert len(seg_vals) == n_seg and len(ax.figure.axes) == 1
    shape = ac.alpha_contours(ac.load(DEMO_SVG))
    vals = np.concatenate([s[:, 1] for s in shape.strokes])
    ax = ac.plot_field(shape, vals)
    assert np.asarray(ax.collections[0].get_array()).min() >= vals.min()
    ax.figure.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000
    with pytest.raises(ac.SketchError, match="one value per mesh vertex"):
        ac.plot_field(demo_mesh, f[:-1])
