"""The numerical core imports no file-format, table, plotting, parallel or CLI library."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).parent.parent / "moorsweep"
CORE = ("model", "kernels", "integrate", "statics", "simulate", "metrics", "viv_rig", "errors")
FORBIDDEN = {"yaml", "pandas", "pyarrow", "matplotlib", "joblib", "typer", "rich", "dask", "pydantic"}


@pytest.mark.parametrize("module", CORE)
def test_core_module_imports(module):
    tree = ast.parse((PKG / f"{module}.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
            if node.module.startswith("moorsweep."):
                assert node.module.split(".")[1] in CORE, f"{module} imports {node.module}"
    assert not names & FORBIDDEN, f"{module} imports {names & FORBIDDEN}"
