"""The test suite inside a Blender binary, run by Blender's own Python:

    BLENDER_USER_RESOURCES=<empty temporary folder> \
    blender -b --factory-startup --python-exit-code 1 --python tools/real_blender/run_pytest.py -- [PYTEST_ARGS...]

pytest must be importable by Blender's Python (root.sh installs the bpy tiers' pinned pytest into
the root's site-packages).  Blender reads its user folder once, at start, and the suite installs
KeyRig there, so it must be a temporary one.  A failing suite exits Blender with pytest's exit code.
"""

from __future__ import annotations

import os
import sys

import pytest

# Blender 4.3's extension installer never closes the pipe of the blender_ext.py process it starts
# (the Popen in bl_pkg/bl_extension_utils.py, command_output_from_json_0, has no `with`; 4.2.23,
# 4.5 and 5.x have one), so each install and uninstall ends in a ResourceWarning there, which
# the suite's `filterwarnings = error` turns into an error of whichever test is running.  Only that
# module's ResourceWarnings are let through: KeyRig's, and every other warning, still fail.
BLENDER_43_PIPE_LEAK = "ignore::ResourceWarning:bl_pkg.bl_extension_utils"


def main() -> None:
    if "BLENDER_USER_RESOURCES" not in os.environ:
        sys.exit("run_pytest.py: start Blender with BLENDER_USER_RESOURCES set to an empty temporary folder")
    code = pytest.main(["-W", BLENDER_43_PIPE_LEAK, *sys.argv[sys.argv.index("--") + 1:]])
    if code != pytest.ExitCode.OK:
        sys.exit(int(code))


main()
