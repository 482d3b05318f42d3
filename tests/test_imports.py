"""Layering by imports: matplotlib is imported only under ``nasch/figures``.

The simulation core, the theories, the sweeps, the report and the command line must run (and
import) without a plotting library's global state; they draw through :mod:`nasch.figures`.
Imports under ``if TYPE_CHECKING:`` (type names only) are allowed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import nasch

PACKAGE = Path(nasch.__file__).parent
FIGURES = PACKAGE / "figures"


def _runtime_imports(tree: ast.Module) -> set[str]:
    """Top names of the modules a file imports, ``if TYPE_CHECKING:`` blocks left out.

    Imports inside functions count (a lazy import still loads the module when called).
    """
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
            if name == "TYPE_CHECKING":
                for child in node.orelse:
                    visit(child)
                return
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "attr", getattr(node.func, "id", None))
            in ("import_module", "__import__")
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            names.add(node.args[0].value.split(".")[0])
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return names


@pytest.mark.parametrize(
    ("source", "found"),
    [
        ("import matplotlib.pyplot as plt", True),
        ("def f():\n    from matplotlib.figure import Figure", True),
        ("import importlib\nimportlib.import_module('matplotlib.colors')", True),
        ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import matplotlib", False),
        ("import typing\nif typing.TYPE_CHECKING:\n    from matplotlib.axes import Axes", False),
        ("from ..figures import spacetime_figure", False),
    ],
)
def test_the_import_scan_sees_runtime_imports_only(source, found):
    assert ("matplotlib" in _runtime_imports(ast.parse(source))) is found


def test_matplotlib_is_imported_only_under_nasch_figures():
    outside = [p for p in sorted(PACKAGE.rglob("*.py")) if FIGURES not in p.parents]
    assert len(outside) > 40  # the whole package is scanned, not an empty glob
    offenders = [
        str(p.relative_to(PACKAGE))
        for p in outside
        if "matplotlib" in _runtime_imports(ast.parse(p.read_text()))
    ]
    assert offenders == []
