"""Install the KeyRig zip, not enabled, into BLENDER_USER_RESOURCES: test_faults.py runs this once
in a fresh Blender and copies the result into every case's own user folder.

Usage: python install.py KEYRIG_ZIP
"""

from __future__ import annotations

import sys

import bpy

if __name__ == "__main__":
    result = bpy.ops.extensions.package_install_files(filepath=sys.argv[1], repo="user_default",
                                                      enable_on_install=False)
    if result != {"FINISHED"}:
        raise SystemExit(f"installing {sys.argv[1]} returned {result}")
