"""Native output: a .blend written with KeyRig evaluates identically with KeyRig uninstalled."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from blender_process import python_script_command

HERE = Path(__file__).resolve().parent


def test_keys_evaluate_identically_without_keyrig(extension_zip: Path, tmp_path: Path) -> None:
    environment = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"),
                       PYTHONPATH=os.pathsep.join([str(HERE), str(HERE.parent), str(HERE.parents[1] / "tools")]))
    completed = subprocess.run(
        python_script_command(HERE / "native_output_check.py", str(extension_zip), str(tmp_path / "shot.blend")),
        env=environment, capture_output=True, text=True, timeout=300,
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert "evaluate identically without KeyRig" in completed.stdout
