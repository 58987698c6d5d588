"""The package's layers import only downwards: engine (FCM) <- ea (optimizers, no football) <- teams,
logs, config <- evaluation (PFEM) <- evolution (EAEM) <- studies <- api <- cli. A module may import
its own layer and those below."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "feaso_jax"

LAYERS = ["engine|errors|files|userfiles|shipped|xla_cpu", "ea", "teams|logs|config|compile_cache", "evaluation", "evolution", "studies", "api", "cli|__main__"]
"""Lowest first; names in one entry share a layer."""


def _package_files():
    """The package's modules (not the example teams shipped in ``feaso_jax/examples``: user code)."""
    return sorted(p for p in PACKAGE.rglob("*.py") if "examples" not in p.relative_to(PACKAGE).parts)


def _layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else "__init__"
    for i, names in enumerate(LAYERS):
        if top in names.split("|"):
            return i
    raise AssertionError(f"feaso_jax.{top} is in no layer of tests/test_layers.py")


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("feaso_jax"):
            if node.module == "feaso_jax":
                yield from (f"feaso_jax.{a.name}" for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("feaso_jax."))


def test_every_import_runs_down_the_layers():
    upward = []
    for path in _package_files():
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts)
        if module in ("feaso_jax.__init__",):
            continue
        own = _layer(module)
        for imported in _imports(path):
            if _layer(imported) > own:
                upward.append(f"{module} imports {imported}")
    assert not upward, "imports that run up a layer:\n" + "\n".join(upward)


def _module_graph() -> dict[str, set[str]]:
    """Each module of the package -> the package's modules it imports, at the top or inside a
    function (``from feaso_jax.x import y`` counts as importing the module ``x.y`` where there is
    one, else ``x``)."""
    modules = {}
    for path in _package_files():
        name = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        modules[name.removesuffix(".__init__")] = path
    graph = {}
    for name, path in modules.items():
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("feaso_jax"):
                edges |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module for a in node.names}
            elif isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name in modules}
        graph[name] = {m for m in edges if m in modules and m != name}
    return graph


def test_no_module_imports_itself_through_others():
    """No import loop, not even through a function-local import: a loop means two modules that are
    one concept, or a concept in the wrong one."""
    graph, loops = _module_graph(), []
    done: set[str] = set()

    def visit(module, path):
        if module in path:
            loops.append(" -> ".join(path[path.index(module):] + [module]))
            return
        if module in done:
            return
        for imported in sorted(graph[module]):
            visit(imported, path + [module])
        done.add(module)

    for module in sorted(graph):
        visit(module, [])
    assert not loops, "import loops:\n" + "\n".join(loops)


def test_modules_are_small():
    """A module holds one concept: none runs past 400 lines (at ruff's 100 columns)."""
    long = {str(p.relative_to(PACKAGE)): n for p in _package_files() if (n := len(p.read_text().splitlines())) > 400}
    assert not long, long
