"""The fault-injection suite: every case of cases.py in its own fresh Blender process.

Each case builds a hostile scene, runs one KeyRig operator on it and reports what checks.py
found; a crash, a hang (timeout) or a traceback in the process is a finding too. The bounded set
runs by default; ``KEYRIG_FAULTS=full`` (``make test-all``) runs the full set. Cases run
``KEYRIG_FAULT_WORKERS`` at a time (2 by default), started when the first one is asked for.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import bpy
import pytest

import cases
from blender_process import python_script_command

HERE = Path(__file__).resolve().parent
FULL = os.environ.get("KEYRIG_FAULTS", "") == "full"
LAYERED = "layers" in bpy.types.Action.bl_rna.properties
CASES = cases.full(LAYERED) if FULL else cases.bounded(LAYERED)
WORKERS = int(os.environ.get("KEYRIG_FAULT_WORKERS", "2"))
TIMEOUT = 180  # seconds; the slowest case (100,000 keys) takes about 10
RESULT_MARK = "KEYRIG-FAULT-RESULT "


@dataclass
class Run:
    """How one case's process ended."""

    returncode: int | None
    stdout: str
    stderr: str
    seconds: float

    def result(self) -> dict | None:
        lines = [line for line in self.stdout.splitlines() if line.startswith(RESULT_MARK)]
        return json.loads(lines[-1].removeprefix(RESULT_MARK)) if lines else None


@pytest.fixture(scope="session")
def installed_user_folder(extension_zip: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A user folder with KeyRig installed (not enabled), made once in a fresh Blender."""
    folder = tmp_path_factory.mktemp("faults-install")
    completed = subprocess.run(python_script_command(HERE / "install.py", str(extension_zip)),
                               env=dict(os.environ, BLENDER_USER_RESOURCES=str(folder)),
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert (folder / "extensions" / "user_default" / "keyrig" / "blender_manifest.toml").is_file()
    return folder


class Runner:
    """Starts every collected case's process on first use, WORKERS at a time."""

    def __init__(self, installed: Path, root: Path, wanted: list[cases.Case]) -> None:
        self.installed, self.root = installed, root
        self.pool = ThreadPoolExecutor(max_workers=WORKERS)
        self.futures: dict[str, Future] = {case.id: self.pool.submit(self.run, index, case)
                                           for index, case in enumerate(wanted)}

    def run(self, index: int, case: cases.Case) -> Run:
        folder = self.root / f"case-{index}"
        user, work = folder / "user", folder / "work"
        work.mkdir(parents=True)
        shutil.copytree(self.installed / "extensions", user / "extensions")
        environment = dict(os.environ, BLENDER_USER_RESOURCES=str(user), PYTHONPATH=os.pathsep.join(
            filter(None, [str(HERE), os.environ.get("PYTHONPATH", "")])))
        start = time.monotonic()
        try:
            completed = subprocess.run(python_script_command(HERE / "run_case.py", case.to_json(), str(work)),
                                       env=environment, capture_output=True, text=True, timeout=TIMEOUT)
            run = Run(completed.returncode, completed.stdout, completed.stderr, time.monotonic() - start)
        except subprocess.TimeoutExpired as expired:
            run = Run(None, _text(expired.stdout), _text(expired.stderr), time.monotonic() - start)
        shutil.rmtree(folder, ignore_errors=True)
        return run

    def get(self, case: cases.Case) -> Run:
        return self.futures[case.id].result()


def _text(data) -> str:
    return data.decode("utf-8", "replace") if isinstance(data, bytes) else data or ""


@pytest.fixture(scope="module")
def runner(request: pytest.FixtureRequest, installed_user_folder: Path, tmp_path_factory: pytest.TempPathFactory):
    wanted_ids = {item.callspec.params["case"].id for item in request.session.items
                  if getattr(item, "callspec", None) and isinstance(item.callspec.params.get("case"), cases.Case)}
    wanted = [case for case in CASES if case.id in wanted_ids]
    runner = Runner(installed_user_folder, tmp_path_factory.mktemp("faults"), wanted)
    yield runner
    runner.pool.shutdown(cancel_futures=True)


def test_every_case_names_existing_scene_parts() -> None:
    import scenes

    assert CASES, "no cases generated"
    assert len({case.id for case in CASES}) == len(CASES)
    for case in CASES:
        assert case.base in scenes.BASES, case.id
        assert set(case.features) <= scenes.FEATURES.keys(), case.id


@pytest.mark.parametrize("case", CASES, ids=[case.id for case in CASES])
def test_fault_case(runner: Runner, case: cases.Case, request: pytest.FixtureRequest) -> None:
    run = runner.get(case)
    request.node.user_properties.append(("case_seconds", run.seconds))  # conftest.py sums these up
    tail = "\n".join((run.stdout + run.stderr).strip().splitlines()[-15:])
    assert run.returncode is not None, f"hung: no exit after {TIMEOUT} s\n{tail}"
    assert run.returncode == 0, f"the process ended with code {run.returncode}\n{tail}"
    assert "Traceback" not in run.stderr, f"traceback outside the operator:\n{tail}"
    result = run.result()
    assert result is not None, f"no result printed\n{tail}"
    assert result["stage"] == "done", f"the scene could not be built:\n{result.get('error')}"
    assert not result["findings"], "\n".join(
        result["findings"] + [f"result {result['result']}, reports {result['reports'][-2:]}"])
