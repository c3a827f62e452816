"""The package's layering: no import cycles among scarlet modules, no backend in the engine."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

from tests.support.paths import ROOT

#: Installed package name -> its folder in the repository.
PACKAGES = {
    "scarlet": "scarlet",
    "scarlet_spheres": "scarlet_spheres",
    "scarlet_exact": "scarlet_exact",
    "scarlet_validation": "validation",
}
BACKENDS = ("scarlet_spheres", "scarlet_exact")


def _module_name(package: str, path: Path, folder: Path) -> str:
    parts = (package, *path.relative_to(folder).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(tree: ast.AST, modules: set[str], top_level_only: bool) -> set[str]:
    """Internal modules imported by a module (``import a.b``, ``from a.b import c``).

    Type-only imports (under ``if TYPE_CHECKING:``) count as module-level imports: a
    cycle they close is a type in the wrong layer, even though it never runs.
    """
    found: set[str] = set()

    def visit(node: ast.AST, nested: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = nested or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
            counted = not (top_level_only and inner)
            if isinstance(child, ast.Import) and counted:
                found.update(a.name for a in child.names if a.name in modules)
            elif isinstance(child, ast.ImportFrom) and child.module and counted:
                names = {f"{child.module}.{a.name}" for a in child.names}
                found.update(names & modules or {child.module} & modules)
            visit(child, inner)

    visit(tree, False)
    return found


def import_graph(
    top_level_only: bool, root: Path = ROOT, packages: dict[str, str] = PACKAGES
) -> nx.DiGraph:
    """Module → imported internal module, over every module of ``packages`` (installed
    name → folder under ``root``; by default the four packages of the repository).
    """
    files = {
        _module_name(package, path, root / folder): path
        for package, folder in packages.items()
        for path in (root / folder).rglob("*.py")
    }
    graph = nx.DiGraph()
    graph.add_nodes_from(files)
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for target in _imports(tree, set(files), top_level_only):
            if target != name:
                graph.add_edge(name, target)
    return graph


def test_no_import_cycles_among_modules():
    graph = import_graph(top_level_only=True)
    assert (
        "scarlet.config.build_config",
        "scarlet.config.options",
    ) in graph.edges  # the graph sees imports
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, f"import cycles (module level): {cycles[:5]}"
    # Imports inside functions (lazy) must not close a cycle either, except through a
    # package's __init__ (which re-exports its modules).
    lazy = import_graph(top_level_only=False)
    lazy.remove_nodes_from(PACKAGES)
    cycles = list(nx.simple_cycles(lazy))
    assert not cycles, f"import cycles (counting imports inside functions): {cycles[:5]}"


def test_a_cycle_closed_by_a_type_only_import_is_found(tmp_path):
    package = tmp_path / "layers"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "record.py").write_text("from layers.user import use\n\nclass Record: ...\n")
    (package / "user.py").write_text(
        "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n"
        "    from layers.record import Record\n\ndef use(record: Record) -> None: ...\n"
    )
    (package / "lazy.py").write_text("def later():\n    from layers.user import use\n")
    graph = import_graph(True, tmp_path, {"layers": "layers"})
    assert [sorted(c) for c in nx.simple_cycles(graph)] == [["layers.record", "layers.user"]]
    assert ("layers.lazy", "layers.user") not in graph.edges  # inside a function: lazy
    assert ("layers.lazy", "layers.user") in import_graph(
        False, tmp_path, {"layers": "layers"}
    ).edges


def test_no_engine_module_imports_a_backend():
    graph = import_graph(top_level_only=False)
    engine = [n for n in graph if n == "scarlet" or n.startswith("scarlet.")]
    offenders = {
        module: sorted(t for t in graph.successors(module) if t.startswith(BACKENDS))
        for module in engine
    }
    assert not {m: t for m, t in offenders.items() if t}


def test_every_package_is_installed():
    """pyproject.toml lists every package of the repository (a subpackage missing there
    imports from a checkout but is absent from the installed wheel).
    """
    import tomllib

    setup = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]
    listed = set(setup["setuptools"]["packages"])
    found = {
        _module_name(package, init, ROOT / folder)
        for package, folder in PACKAGES.items()
        for init in (ROOT / folder).rglob("__init__.py")
    }
    assert found - listed == set(), "add them to [tool.setuptools] packages"
    mapped = setup["setuptools"]["package-dir"]
    assert {name: folder for name, folder in PACKAGES.items() if name != folder} == {
        k: v for k, v in mapped.items() if k in PACKAGES
    }
