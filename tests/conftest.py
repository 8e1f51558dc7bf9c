"""Shared set-up: a private Blender user folder, import paths, and the installed extension.

Pure-core tests import ``core.*`` straight from ``addon/`` (it never imports bpy).  Blender tests
install the built zip the way a user does and drive the installed ``bl_ext.user_default.keyrig``.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODULE = "bl_ext.user_default.keyrig"

sys.path[:0] = [str(ROOT / "addon"), str(ROOT / "tools")]

from blender_process import inside_blender_binary  # noqa: E402 (needs the path above)

# bpy writes into ~/.config/blender/<version>/ unless this points elsewhere, and it is read when
# bpy is first imported, so it is set before anything can import bpy.  A Blender binary read it
# when it started: make test-blender starts it with a temporary folder of its own.
if inside_blender_binary():
    USER_RESOURCES = Path(os.environ["BLENDER_USER_RESOURCES"])
else:
    USER_RESOURCES = Path(tempfile.mkdtemp(prefix="keyrig-user-"))
    os.environ["BLENDER_USER_RESOURCES"] = str(USER_RESOURCES)


def pytest_report_header() -> str:
    import bpy

    kind = bpy.app.binary_path if inside_blender_binary() else "bpy module"
    return f"blender: {bpy.app.version_string} ({kind}), user resources: {USER_RESOURCES}"


def pytest_unconfigure() -> None:
    if not inside_blender_binary():  # the binary's folder belongs to whoever started it
        shutil.rmtree(USER_RESOURCES, ignore_errors=True)


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The extension zip, built and validated by Blender's own tool from this checkout."""
    import build_extension

    return build_extension.build(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def keyrig(extension_zip: Path):
    """The KeyRig package, installed from the zip and enabled as a user would, for the session."""
    import bpy
    from installed import user_repository

    result = bpy.ops.extensions.package_install_files(
        filepath=str(extension_zip), repo="user_default", enable_on_install=True
    )
    assert result == {"FINISHED"}
    yield sys.modules[MODULE]
    # bpy 4.2 segfaults and 4.5 hangs at exit while Python-defined classes are still registered.
    bpy.ops.extensions.package_uninstall(repo_directory=user_repository().directory, pkg_id="keyrig")


@pytest.fixture
def scene(keyrig):
    """A fresh empty scene with KeyRig still enabled (``read_homefile`` keeps the add-ons;
    ``read_factory_settings`` would disable them)."""
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    assert MODULE in bpy.context.preferences.addons
    return bpy.context.scene


@pytest.fixture
def run(capfd):
    """Call a KeyRig operator; return (result, message).  Background Blender prints the INFO report
    of a finished operator and raises RuntimeError for an ERROR report."""
    import bpy

    def call(operator: str, **options) -> tuple[set[str], str]:
        capfd.readouterr()
        try:
            result = getattr(bpy.ops.keyrig, operator)(**options)
        except RuntimeError as error:
            return {"CANCELLED"}, str(error).removeprefix("Error: ").strip()
        info = [line.removeprefix("Info: ") for line in capfd.readouterr().out.splitlines() if line.startswith("Info: ")]
        return result, info[-1] if info else ""

    return call
