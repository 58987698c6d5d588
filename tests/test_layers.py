"""The package's layers import only downwards: engine (FCM) <- teams, logs <- evaluation
(PFEM) <- ea (EAEM) <- studies <- cli. A module may import its own layer and those below."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "feaso_jax"

LAYERS = ["engine|errors|files|userfiles|shipped|xla_cpu", "teams|logs|config|compile_cache", "evaluation", "ea", "studies", "cli|__main__"]
"""Lowest first; names in one entry share a layer."""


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
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts)
        if module in ("feaso_jax.__init__",):
            continue
        own = _layer(module)
        for imported in _imports(path):
            if _layer(imported) > own:
                upward.append(f"{module} imports {imported}")
    assert not upward, "imports that run up a layer:\n" + "\n".join(upward)
