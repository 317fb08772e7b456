"""The layering of docs/architecture.md, checked on the source: lower layers never import higher ones."""

from __future__ import annotations

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "wrinkle_casadi"

# layer of each module or subpackage; a module may import only its own layer or lower ones
LAYERS = {
    "errors": 0, "model": 1, "case": 2, "discretisation": 3, "solvers": 4, "results": 4,
    "membrane": 5, "path": 6, "parametric": 6, "folds": 6, "codegen": 6, "numpy_model": 1, "plotting": 7, "config": 7, "studies": 7, "sweep": 7, "cli": 8, "__init__": 9,
}


def _layer(module: str) -> int:
    return LAYERS[module.split(".")[0]]


def _internal_imports(path: pathlib.Path, source: str | None = None) -> set[str]:
    tree = ast.parse(path.read_text() if source is None else source)
    package = path.relative_to(PACKAGE).with_suffix("").parts
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(package[:-1])[: len(package) - node.level]
            target = ".".join([*base, node.module] if node.module else base)
            if target:
                found.add(target)
            else:  # "from .. import x": the names are modules or the package itself
                found.update(alias.name for alias in node.names if alias.name in LAYERS)
    return found


def _all_imports(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names


MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_upward_imports(path):
    own = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    if own == "__init__" or path.name == "__init__.py" and path.parent == PACKAGE:
        return
    for target in _internal_imports(path):
        if target.split(".")[0] == "__init__" or target == "":
            continue
        assert _layer(target) <= _layer(own), f"{path.name} ({own}) imports higher layer {target}"


def test_results_and_case_need_no_casadi():
    light = [*PACKAGE.joinpath("results").glob("*.py"), PACKAGE / "case.py", PACKAGE / "errors.py",
             PACKAGE / "plotting.py", PACKAGE / "model" / "thickness.py", PACKAGE / "model" / "material.py",
             PACKAGE / "model" / "names.py", PACKAGE / "model" / "controls.py", PACKAGE / "model" / "supports.py"]
    for path in light:
        assert "casadi" not in _all_imports(path), f"{path.name} imports casadi"


def test_the_check_can_fail():
    """An upward import in a model module is seen by the same functions."""
    found = _internal_imports(PACKAGE / "model" / "material.py", "from ..membrane import Membrane\n")
    assert found == {"membrane"} and _layer("membrane") > _layer("model")
