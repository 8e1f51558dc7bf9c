"""KeyRig built from this checkout and installed the way a user installs it, for scripts that
drive it in background Blender (the benchmarks and the demo).

Call ``use_private_user_resources()`` before anything imports bpy, then ``keyrig()``.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import sys
import tempfile
from pathlib import Path
from types import ModuleType

MODULE = "bl_ext.user_default.keyrig"


def use_private_user_resources() -> Path:
    """Point Blender's user folder at a temporary one (removed at exit), so the user's own Blender
    configuration is never touched; bpy reads this when first imported."""
    user = Path(tempfile.mkdtemp(prefix="keyrig-user-"))
    os.environ["BLENDER_USER_RESOURCES"] = str(user)
    # Registered before keyrig() registers the uninstall, so it runs after it.
    atexit.register(shutil.rmtree, user, True)
    return user


def user_repository():
    """The running Blender's "user_default" extension repository, where user installs go."""
    import bpy

    return next(repo for repo in bpy.context.preferences.extensions.repos if repo.module == "user_default")


@functools.cache
def keyrig() -> ModuleType:
    """The installed, enabled KeyRig package, uninstalled again at exit (bpy 4.2 crashes at exit
    while Python-defined classes are registered)."""
    import bpy

    import build_extension

    archive = build_extension.build(Path(os.environ["BLENDER_USER_RESOURCES"]) / "dist")
    bpy.ops.extensions.package_install_files(filepath=str(archive), repo="user_default", enable_on_install=True)
    directory = user_repository().directory
    atexit.register(lambda: bpy.ops.extensions.package_uninstall(repo_directory=directory, pkg_id="keyrig"))
    return sys.modules[MODULE]
