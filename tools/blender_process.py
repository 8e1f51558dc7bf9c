"""A fresh Blender process for a script, whether this Python is the bpy module's or a Blender
binary's (``make test-blender`` runs the suite inside Debian's Blender).

With the bpy module, ``sys.executable`` is a Python that imports bpy.  Inside a Blender binary it
is the system's Python, which cannot, so the binary itself is started instead, in the background.
"""

from __future__ import annotations

import sys
from pathlib import Path

# Runs the script the way `python script args` does: as __main__, with its arguments in sys.argv
# and its folder first on sys.path (Blender's own --python does neither).
_RUN_AS_MAIN = ("import runpy, sys; sys.argv = {argv!r}; sys.path.insert(0, {folder!r}); "
                "runpy.run_path(sys.argv[0], run_name='__main__')")


def inside_blender_binary() -> bool:
    """True inside a Blender executable, False for the bpy module, imported or not.

    A binary's Python has bpy loaded from the start; the module's ``bpy.app.binary_path`` is empty
    in every version (``bpy.app.module`` only exists from 4.5).  Never imports bpy itself: the first
    import reads BLENDER_USER_RESOURCES, which the caller may still have to set."""
    bpy = sys.modules.get("bpy")
    return bpy is not None and bool(bpy.app.binary_path)


def python_script_command(script: Path, *args: str) -> list[str]:
    """The command that runs ``script`` with ``args`` in a fresh Blender: this interpreter for the bpy
    module; inside a binary, ``blender -b --factory-startup`` honouring the environment
    (PYTHONPATH) and exiting with 1 on an uncaught exception, as Python does."""
    if not inside_blender_binary():
        return [sys.executable, str(script), *args]
    import bpy

    expression = _RUN_AS_MAIN.format(argv=[str(script), *args], folder=str(Path(script).parent))
    return [bpy.app.binary_path, "-b", "--factory-startup", "--python-use-system-env",
            "--python-exit-code", "1", "--python-expr", expression]
