"""``blender -c keyrig retime-fps`` as a pipeline runs it, in the real Blender binary (``make
test-blender``): a folder of 20 shots, each output matching the operator run on its input in this
session key by key, and a run interrupted with SIGINT that leaves no half-written file and finishes
when run again.  The bpy module has no ``-c``: there, test_pipeline.py drives the same command
through its registered callback."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import bpy
import pytest
import shot_folder
from blender_process import inside_blender_binary

pytestmark = pytest.mark.skipif(not inside_blender_binary(), reason="`blender -c` needs a Blender binary "
                                "(make test-blender runs this in Debian's); test_pipeline.py covers the bpy module")

CORRUPT = "sh0200.blend"
_TIMEOUT = 600


@pytest.fixture(scope="module")
def folder(keyrig, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """20 shots: nested folders, a linked library and a texture by relative path, NLA, an FFD, the
    last one corrupt.  The preferences are saved with KeyRig enabled, as a user's are, so that the
    Blenders started here have the command."""
    root = tmp_path_factory.mktemp("farm")
    shot_folder.shots(root, count=20)
    bpy.ops.wm.save_userpref()
    return root


@pytest.fixture(scope="module")
def expected(folder: Path) -> dict[str, dict]:
    """Each good shot's animation after the operator's Whole Scene retime, by path in the tree."""
    found = {}
    for path in sorted((folder / "shots").rglob("*.blend")):
        if path.name == CORRUPT:
            continue
        bpy.ops.wm.open_mainfile(filepath=str(path), use_scripts=False)
        assert bpy.ops.keyrig.retime_fps(scope="SCENE", fps_from=24, fps_to=25) == {"FINISHED"}
        found[str(path.relative_to(folder / "shots"))] = shot_folder.animation()
    return found


def command(folder: Path, out: Path, *more: str) -> list[str]:
    return [bpy.app.binary_path, "-c", "keyrig", "retime-fps", "--from", "24", "--to", "25",
            "--output-dir", str(out), str(folder / "shots" / "**" / "*.blend"), *more]


def check_outputs(out: Path, expected: dict[str, dict]) -> list[str]:
    """The outputs written (by path in the tree), each checked against the operator's result."""
    written = sorted(str(path.relative_to(out)) for path in out.rglob("*") if path.is_file())
    for name in written:
        assert name in expected, f"{name}: not a finished output"
        assert shot_folder.same(expected[name], shot_folder.animation(out / name)) == [], name
    return written


def test_a_folder_of_shots_is_retimed_as_the_operator_retimes_each(folder: Path, expected: dict, tmp_path: Path) -> None:
    out, report = tmp_path / "delivered", tmp_path / "report.json"
    done = subprocess.run(command(folder, out, "--jobs", "2", "--json", str(report)), capture_output=True, text=True,
                          timeout=_TIMEOUT)
    assert done.returncode == 1, done.stdout + done.stderr  # the corrupt shot
    lines = [line for line in done.stdout.splitlines() if line.startswith("[")]
    assert len(lines) == 20 and sum(" written " in line for line in lines) == 19
    assert "keyrig retime-fps: 19 of 20 files written" in done.stdout
    files = json.loads(report.read_text())["files"]
    failed = [entry for entry in files if entry["status"] != "written"]
    assert [Path(entry["input"]).name for entry in failed] == [CORRUPT]
    assert "cannot be read" in failed[0]["reason"]
    assert check_outputs(out, expected) == sorted(expected)


def test_an_interrupted_run_leaves_only_whole_files_and_a_second_run_finishes(
        folder: Path, expected: dict, tmp_path: Path) -> None:
    out = tmp_path / "delivered"
    run = subprocess.Popen(command(folder, out), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + _TIMEOUT
    while len(list(out.rglob("*.blend"))) < 3 and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    run.send_signal(signal.SIGINT)
    output, _ = run.communicate(timeout=_TIMEOUT)
    assert run.returncode == 130, output
    assert "interrupted" in output
    # Only finished files, each whole, under final names; no temporary file is left.
    assert [path for path in out.rglob("*") if path.name.startswith(".") or path.name.endswith("@")] == []
    finished = check_outputs(out, expected)
    assert 3 <= len(finished) < 19
    done = subprocess.run(command(folder, out), capture_output=True, text=True, timeout=_TIMEOUT)
    assert done.returncode == 1, done.stdout + done.stderr
    assert check_outputs(out, expected) == sorted(expected)
