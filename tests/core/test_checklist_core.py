"""The bad-input checklist's pure items no other test covers (tests/blender/test_checklist.py has
the rest, the README's "Tests" section all 40).  Not test_checklist.py: pytest imports test files
by their base name, and two of one name collide."""

from __future__ import annotations

import ast
from pathlib import Path

ADDON = Path(__file__).resolve().parents[2] / "addon"


def _code_strings(tree: ast.Module) -> list[ast.Constant]:
    """Every string literal in the module but its docstrings (which may name the module for users)."""
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
        and node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)
    }
    return [node for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings]


def _callee(node: ast.Call) -> str:
    function = node.func
    return function.attr if isinstance(function, ast.Attribute) else getattr(function, "id", "")


def test_item_28_the_package_never_names_itself_by_a_literal_module_string() -> None:
    sources = sorted(ADDON.rglob("*.py"))
    assert len(sources) > 10
    for source in sources:
        tree = ast.parse(source.read_text(encoding="utf-8"), filename=str(source))
        for node in _code_strings(tree):
            assert "bl_ext" not in node.value, f"{source.name}:{node.lineno}: {node.value!r}"
        for node in ast.walk(tree):
            # Preferences, modules and user folders are found through __package__, never by name.
            if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute) \
                    and node.value.attr in {"addons", "modules"}:
                assert not isinstance(node.slice, ast.Constant), f"{source.name}:{node.lineno}"
            if isinstance(node, ast.Call) and _callee(node) in {"import_module", "extension_path_user"}:
                first = node.args[0] if node.args else None
                assert isinstance(first, ast.Name) and first.id == "__package__", f"{source.name}:{node.lineno}"
