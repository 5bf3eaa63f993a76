"""The package's structure: no import cycles between its modules, a lazy top level that
loads only what is used, and the curated public names."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

import alphacontours as ac

PACKAGE = Path(ac.__file__).resolve().parent

#: The names of the outer contract (../shared/docs/contract.md) and of the README tour.
CONTRACT_NAMES = {
    "load",
    "Sketch",
    "alpha_contours",
    "SketchShape",
    "Contour",
    "SketchMesh",
    "cotan_laplacian",
    "mass_matrix",
    "SketchError",
    "AlphaContoursError",
    "__version__",
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path, modules: set[str]) -> set[str]:
    """Every package module ``name`` imports anywhere in its code: at the top, inside
    functions (lazy imports) and under ``if TYPE_CHECKING:``. Imports inside a
    module-level ``__getattr__`` (the package's lazy loader, deprecated re-exports) are
    left out: they are where a module hands out names of other modules on request."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    skip: set[int] = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name == "__getattr__":
            skip |= {id(n) for n in ast.walk(node)}
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in modules}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in modules:
                    out.add(sub)
                elif target in modules:
                    out.add(target)
    out.discard(name)
    return out


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                return [*stack[stack.index(v) :], v]
            if v not in state:
                found = visit(v)
                if found:
                    return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state:
            found = visit(u)
            if found:
                return found
    return None


def test_no_import_cycles_between_modules():
    modules = _modules()
    names = set(modules) | {"alphacontours._core"}  # the compiled core: a leaf
    graph = {m: _imports(m, p, names) for m, p in modules.items()}
    graph["alphacontours._core"] = set()
    assert graph["alphacontours.io"] >= {"alphacontours.sketch"}  # the parser sees imports
    cycle = _find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _find_cycle(graph) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def _python(code: str) -> str:
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        env={"PYTHONPATH": str(PACKAGE.parent), "PATH": ""},
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_import_loads_only_the_core():
    out = _python(
        """
        import sys
        import alphacontours
        print(" ".join(sorted(sys.modules)))
        """
    )
    loaded = set(out.split())
    assert {m for m in loaded if m.startswith("alphacontours")} == {
        "alphacontours",
        "alphacontours._core",
        "alphacontours.errors",
    }
    heavy = {"numpy", "scipy", "matplotlib", "shapely", "triangle", "tqdm"}
    assert not {m.split(".")[0] for m in loaded} & heavy


def test_version_command_loads_no_scipy_or_matplotlib():
    out = _python(
        """
        import contextlib, io, sys
        from alphacontours.cli import main
        with contextlib.redirect_stdout(io.StringIO()) as buf:
            try:
                main(["--version"])
            except SystemExit as e:
                assert e.code == 0, e.code
        assert buf.getvalue().startswith("alphacontours "), buf.getvalue()
        print(" ".join(sorted(sys.modules)))
        """
    )
    roots = {m.split(".")[0] for m in out.split()}
    assert not roots & {"scipy", "matplotlib", "shapely", "triangle"}


def test_public_names():
    from alphacontours import _PUBLIC

    assert set(ac.__all__) == set(_PUBLIC) | {"AlphaContoursError", "SketchError", "__version__"}
    assert set(ac.__all__) >= CONTRACT_NAMES
    assert len(ac.__all__) == len(set(ac.__all__))
    for name in ac.__all__:
        value = getattr(ac, name)
        if name != "__version__":
            assert getattr(value, "__name__", name) == name, name
    assert set(dir(ac)) >= set(ac.__all__)
    # what static checkers see: the TYPE_CHECKING imports at the end of __init__.py
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    block = next(
        n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"
    )
    typed = {
        (node.module, a.name)
        for node in ast.walk(block)
        if isinstance(node, ast.ImportFrom)
        for a in node.names
    }
    assert typed == {(module, name) for name, module in _PUBLIC.items()}


def test_function_named_like_its_module_stays_the_function():
    out = _python(
        """
        import alphacontours as ac
        import alphacontours.harmonic  # imports alphacontours.heat first
        import alphacontours.batch, alphacontours.steklov
        print(ac.heat.__module__, ac.batch.__module__, ac.steklov.__module__)
        from alphacontours.heat import HeatSolver
        print(HeatSolver.__name__)
        """
    )
    assert out.split() == [
        "alphacontours.heat",
        "alphacontours.batch",
        "alphacontours.steklov",
        "HeatSolver",
    ]


def test_submodules_are_attributes():
    assert ac.render.draw is not None
    assert ac.baselines.crust is not None
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        ac.no_such_name  # noqa: B018


@pytest.mark.parametrize(
    "name, module",
    [("zoomout", "fmaps"), ("LaplacianDomain", "baselines"), ("Preprocessed", "sketch")],
)
def test_moved_names_warn_and_resolve(name, module):
    with pytest.warns(DeprecationWarning, match=f"alphacontours.{module}.{name}"):
        value = getattr(ac, name)
    assert value is getattr(getattr(ac, module), name)


def test_shape_from_polygons_old_location_warns():
    import alphacontours.mesh as mesh_module
    from alphacontours.shape import shape_from_polygons

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ac.shape_from_polygons is shape_from_polygons
    with pytest.warns(DeprecationWarning, match="moved to alphacontours.shape"):
        assert mesh_module.shape_from_polygons is shape_from_polygons


def _documented_layers() -> list[set[str]]:
    """The rows of the layer table in docs/architecture.md, top row first: module names
    before a ``#`` comment (``commands/*`` stands for the CLI's subcommand modules)."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "architecture.md").read_text(
        encoding="utf-8"
    )
    block = doc.split("Each row imports only rows below it", 1)[1].split("```")[1]
    rows = [line.split("#")[0].split() for line in block.splitlines()]
    return [{n for n in row if n != "commands/*"} for row in rows if row]


def test_the_layer_table_of_the_architecture_doc_holds():
    modules = _modules()
    names = set(modules) | {"alphacontours._core"}
    rows = _documented_layers()
    level = {f"alphacontours.{n}": i for i, row in enumerate(rows) for n in row}
    undocumented = sorted(
        m
        for m in modules
        if m not in level and m != "alphacontours" and not m.startswith("alphacontours.commands")
    )
    assert not undocumented, f"modules missing from docs/architecture.md's table: {undocumented}"
    wrong = [
        f"{m.split('.', 1)[1]} -> {d.split('.', 1)[1]}"
        for m, p in modules.items()
        if m in level
        for d in sorted(_imports(m, p, names))
        if d in level and level[d] <= level[m]
    ]
    assert not wrong, f"imports of a module in the same or a higher row: {wrong}"
