"""The pure core imports without Blender: core.basis without bpy, mathutils or numpy, and every core
module without bpy or mathutils. Each check runs in a fresh interpreter, so nothing this test
session has already imported can hide a missing dependency."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

ADDON = Path(__file__).resolve().parents[2] / "addon"

# sys.modules[name] = None makes any `import name` raise ImportError, as if it were not installed.
IMPORT_BASIS_WITHOUT_BLENDER_OR_NUMPY = """
import json, sys
sys.modules["bpy"] = sys.modules["mathutils"] = sys.modules["numpy"] = None
sys.path.insert(0, sys.argv[1])
from core import basis
print(json.dumps([[str(entry) for entry in row] for row in basis.M_BSPLINE]))
"""

IMPORT_ALL_CORE_MODULES_WITHOUT_BLENDER = """
import importlib, json, pkgutil, sys
sys.modules["bpy"] = sys.modules["mathutils"] = None
sys.path.insert(0, sys.argv[1])
import core
names = [module.name for module in pkgutil.walk_packages(core.__path__, "core.")]
for name in names:
    importlib.import_module(name)
print(json.dumps(names))
"""


def run_isolated(code: str) -> str:
    """Run code in a fresh interpreter (-I: no PYTHONPATH, no user site) and return its stdout."""
    result = subprocess.run(
        [sys.executable, "-I", "-c", code, str(ADDON)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_basis_imports_and_derives_without_bpy_mathutils_or_numpy():
    printed = json.loads(run_isolated(IMPORT_BASIS_WITHOUT_BLENDER_OR_NUMPY))
    # The notes' uniform cubic B-spline matrix, (1/6)·[[-1, 3, -3, 1], [3, -6, 3, 0], ...].
    expected = [[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]]
    assert [[Fraction(entry) for entry in row] for row in printed] == [
        [Fraction(entry, 6) for entry in row] for row in expected
    ]


def test_every_core_module_imports_without_bpy_or_mathutils():
    names = json.loads(run_isolated(IMPORT_ALL_CORE_MODULES_WITHOUT_BLENDER))
    assert "core.basis" in names
