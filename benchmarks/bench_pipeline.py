"""The batch CLI (``blender -c keyrig retime-fps``) over 20 shot files of 2000 keys each.

Throughput: the same run with ``--jobs 2`` against ``--jobs 1`` (one Blender per file either way),
median of 3; on 2 cores the target is 1.7x the throughput.

Per file, Blender's start-up excluded: what each file's Blender spends between starting its job and
finishing it (open, retime, measure, save; the report's ``processing_seconds``), against the floor
of opening and saving the same file in plain bpy, measured here; and Blender's start-up itself (a
fresh Blender enabling KeyRig and doing nothing), which the run pays once per file.
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import bpy
import shot_folder

from installed import keyrig as installed_keyrig
from timing import print_ratio

FILES = 20
KEYS = 2000
TARGET_SPEEDUP = 1.7
REPEAT = 3


def _run(keyrig, root: Path, jobs: int) -> tuple[float, list[dict]]:
    out, report = root / f"out-{jobs}", root / f"report-{jobs}.json"
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    code = keyrig.pipeline.main(["retime-fps", "--from", "24", "--to", "25", "--output-dir", str(out),
                                 "--jobs", str(jobs), "--json", str(report), str(root / "shots" / "**" / "*.blend")])
    seconds = time.perf_counter() - start
    assert code == keyrig.pipeline.EXIT_OK, code
    return seconds, json.loads(report.read_text())["files"]


def _open_and_save(paths: list[Path], scratch: Path) -> float:
    """The median time to open a shot and save it elsewhere in plain bpy."""
    samples = []
    for path in paths:
        start = time.perf_counter()
        bpy.ops.wm.open_mainfile(filepath=str(path), use_scripts=False)
        bpy.ops.wm.save_as_mainfile(filepath=str(scratch / path.name), copy=True, relative_remap=True)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def _start_up(keyrig) -> float:
    """The median time a fresh Blender takes to start and enable KeyRig, doing nothing else."""
    samples = []
    for _ in range(REPEAT):
        start = time.perf_counter()
        subprocess.run(keyrig.pipeline.blender_command("pass"), check=True, capture_output=True)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def run() -> None:
    keyrig = installed_keyrig()
    with tempfile.TemporaryDirectory(prefix="keyrig-bench-pipeline-") as folder:
        root = Path(folder)
        paths = shot_folder.shots(root, count=FILES, keys=KEYS, channels=10, corrupt=False)
        print(f"\nbatch CLI: retime-fps 24 to 25 over {FILES} files x {KEYS} keys, median of {REPEAT} runs")
        one = [_run(keyrig, root, 1) for _ in range(REPEAT)]
        two = [_run(keyrig, root, 2) for _ in range(REPEAT)]
        serial = statistics.median(seconds for seconds, _ in one)
        parallel = statistics.median(seconds for seconds, _ in two)
        print_ratio("--jobs 2, the whole run", parallel, "--jobs 1", serial)
        speedup = serial / parallel
        verdict = "met" if speedup >= TARGET_SPEEDUP else "MISSED"
        print(f"  {'--jobs 2 throughput':<48} {speedup:9.2f}x --jobs 1   target >= {TARGET_SPEEDUP:g}x: {verdict}")
        floor = _open_and_save(paths, root)
        processing = statistics.median(entry["processing_seconds"] for _, files in one for entry in files)
        print_ratio("per file: open, retime, measure, save", processing, "open + save in bpy", floor)
        start_up = _start_up(keyrig)
        print_ratio("per file: Blender start-up + enabling KeyRig", start_up, "open + save in bpy", floor)
        print_ratio("per file, --jobs 1, all in", serial / FILES, "open + save in bpy", floor)
