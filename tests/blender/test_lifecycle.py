"""Tier (c): enable, disable, enable, disable and reload in a fresh interpreter, then a clean exit."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from blender_process import python_script_command

HERE = Path(__file__).resolve().parent


def test_enable_disable_reload_and_clean_exit(extension_zip: Path, tmp_path: Path) -> None:
    environment = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path))
    # The timeout catches bpy 4.5's hang at exit; the exit code catches bpy 4.2's segfault (139).
    completed = subprocess.run(
        python_script_command(HERE / "lifecycle_check.py", str(extension_zip)),
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )
    output = completed.stdout + completed.stderr
    assert completed.returncode == 0, output
    assert "lifecycle: ok" in completed.stdout
    for symptom in ("Traceback", "already registered", "missing bl_rna", "Error"):
        assert symptom not in output, output
