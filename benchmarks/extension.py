"""KeyRig built from this checkout and installed as a user installs it, once per benchmark run."""

from __future__ import annotations

import atexit
import functools
import os
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent
MODULE = "bl_ext.user_default.keyrig"


@functools.cache
def keyrig() -> ModuleType:
    """The installed, enabled KeyRig package (uninstalled at exit: bpy 4.2 crashes at exit while
    Python classes are registered).  benchmarks/run.py has pointed BLENDER_USER_RESOURCES at a
    temporary folder before anything imported bpy."""
    import bpy

    sys.path.insert(0, str(ROOT / "tools"))
    import build_extension

    archive = build_extension.build(Path(os.environ["BLENDER_USER_RESOURCES"]) / "dist")
    bpy.ops.extensions.package_install_files(filepath=str(archive), repo="user_default", enable_on_install=True)
    repo = next(repo for repo in bpy.context.preferences.extensions.repos if repo.module == "user_default")
    atexit.register(lambda: bpy.ops.extensions.package_uninstall(repo_directory=repo.directory, pkg_id="keyrig"))
    return sys.modules[MODULE]
