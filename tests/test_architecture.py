"""The layering of docs/architecture.md, checked on the source: lower layers never import higher ones."""

from __future__ import annotations

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "wrinkle_casadi"

# layer of each module or subpackage; a module may import only its own layer or lower ones
LAYERS = {
    "errors": 0, "model": 1, "case": 2, "discretisation": 3, "solvers": 4, "results": 4,
    "membrane": 5, "path": 6, "parametric": 6, "folds": 6, "codegen": 6, "numpy_model": 1, "plotting": 7, "config": 7, "studies": 7, "sweep": 7, "fitting": 7, "progress": 7, "cli": 8, "__init__": 9,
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


# ---------------------------------------------------------------- the public API
ROOT = PACKAGE.parent
PUBLIC_ONLY = sorted([*ROOT.joinpath("scripts").glob("*.py"), *PACKAGE.joinpath("studies").glob("*.py")])

# modules of the package that the files under a path may import besides the package root, and why
ALLOWED = {
    # the studies' own plumbing (arguments, CSV and JSON files, figures, the reference case
    # and the drawings several studies share): no part of the modelling interface, so the
    # package root does not export it
    "wrinkle_casadi/studies/": {"wrinkle_casadi.studies.common"},
    # the benchmark times the internals themselves: the continuation loop alone (trace and
    # the path's start and load direction), one kernel call through BufferedCall, C
    # generation and compilation, and the hand-written NumPy residual as a baseline
    # the studies page lists the studies (their NAMES, each module's section) and writes the
    # page with the package's atomic writer; it is documentation tooling, not modelling
    "scripts/studies_page.py": {"wrinkle_casadi.studies", "wrinkle_casadi.results.files"},
    # the fold-curve page writes itself with the package's atomic writer, as the studies page
    "scripts/folds_page.py": {"wrinkle_casadi.results.files"},
    # the verification page likewise (it imports no modelling code at all)
    "scripts/verification_page.py": {"wrinkle_casadi.results.files"},
    "scripts/benchmark.py": {"wrinkle_casadi.discretisation.buffered", "wrinkle_casadi.discretisation.compiled",
                     "wrinkle_casadi.numpy_model", "wrinkle_casadi.path", "wrinkle_casadi.solvers.continuation"},
    # the maps read the sweeps' datasets: the sweep package's own public names (its load of
    # sweep.nc, docs/sweeps.md section 6), of which the package root exports run_sweep alone
    "scripts/maps.py": {"wrinkle_casadi.sweep"},
}


def _public_names() -> set[str]:
    import wrinkle_casadi

    return {*wrinkle_casadi.__all__, "__version__"}


def _is_module(dotted: str) -> bool:
    where = ROOT.joinpath(*dotted.split("."))
    return where.with_suffix(".py").is_file() or where.joinpath("__init__.py").is_file()


def _absolute(path: pathlib.Path, node: ast.ImportFrom) -> str:
    """The module an ``ImportFrom`` names, with a relative one resolved inside the package."""
    if not node.level:
        return node.module or ""
    package = ["wrinkle_casadi", *path.relative_to(PACKAGE).parts[:-1]]
    base = package[: len(package) - node.level + 1]
    return ".".join([*base, node.module] if node.module else base)


def public_api_violations(path: pathlib.Path, source: str | None = None) -> list[str]:
    """Imports of ``path`` that reach past the package root, and ``w.name`` that is not public."""
    tree = ast.parse(path.read_text() if source is None else source)
    public = _public_names()
    modules: set[str] = set()  # package modules imported
    roots: set[str] = set()  # names bound to the package root
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "wrinkle_casadi":
                    roots.add(alias.asname or alias.name)
                elif alias.name.startswith("wrinkle_casadi."):
                    modules.add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            module = _absolute(path, node)
            if module != "wrinkle_casadi" and not module.startswith("wrinkle_casadi."):
                continue
            for alias in node.names:
                if _is_module(f"{module}.{alias.name}"):
                    modules.add(f"{module}.{alias.name}")
                elif module != "wrinkle_casadi":
                    modules.add(module)
                elif alias.name not in public:
                    found.append(f"from wrinkle_casadi import {alias.name} (not in __all__)")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in roots
                and node.attr not in public):
            found.append(f"{node.value.id}.{node.attr} (not in __all__)")
    where = path.relative_to(ROOT).as_posix()
    own = set().union(*(allowed for prefix, allowed in ALLOWED.items() if where.startswith(prefix)))
    found += [f"imports {m}" for m in sorted(modules - own)]
    return found


@pytest.mark.parametrize("path", PUBLIC_ONLY, ids=lambda p: str(p.relative_to(ROOT)))
def test_scripts_and_studies_use_the_public_api(path):
    assert public_api_violations(path) == []


def test_the_public_api_check_can_fail():
    source = ("import wrinkle_casadi as w\nfrom wrinkle_casadi.path import follow\nfrom wrinkle_casadi import studies\n"
              "from wrinkle_casadi import trace\nfrom . import medium\nw.Membrane, w.point_quantities\n")
    found = public_api_violations(PACKAGE / "studies" / "thickness.py", source)
    assert found == ["from wrinkle_casadi import trace (not in __all__)", "w.point_quantities (not in __all__)",
                     "imports wrinkle_casadi.path", "imports wrinkle_casadi.studies",
                     "imports wrinkle_casadi.studies.medium"]
    assert public_api_violations(PACKAGE / "studies" / "thickness.py", "from . import common\n") == []


def test_all_is_true():
    """``__all__`` names every public name of the package root once, and each one resolves."""
    import inspect

    import wrinkle_casadi as w

    assert len(set(w.__all__)) == len(w.__all__)
    for name in w.__all__:
        assert getattr(w, name) is not None, name
    defined = {name for name, value in vars(w).items()
               if not name.startswith("_") and not inspect.ismodule(value) and name not in ("annotations", "Any")}
    assert defined <= set(w.__all__), defined - set(w.__all__)


def test_importing_the_package_needs_neither_casadi_nor_matplotlib():
    import subprocess
    import sys

    code = ("import sys; sys.modules['casadi'] = None\n"
            "import wrinkle_casadi as w\n"
            "eager = [n for n in w.__all__ if n not in w._LAZY]\n"
            "assert all(getattr(w, n) is not None for n in eager)\n"
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
            "assert 'wrinkle_casadi.sweep' not in sys.modules, 'the sweep package imported'\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
