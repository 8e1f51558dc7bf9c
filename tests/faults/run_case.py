"""Run one fault-injection case in this fresh Blender process and print its findings as JSON.

Usage: python run_case.py CASE_JSON WORK_FOLDER

KeyRig is already installed in BLENDER_USER_RESOURCES (test_faults.py copies one install into
each case's own folder); this only enables it. The scene is built, everything KeyRig could touch
is read as bytes, the operator runs with its output captured, and the data is read again. The
last line of stdout is ``RESULT_MARK`` followed by the JSON test_faults.py asserts on. Exits 0
unless the process itself breaks (a crash is the finding then).
"""

from __future__ import annotations

import ctypes
import json
import os
import sys
import tempfile
import traceback
from contextlib import contextmanager
from pathlib import Path

import bpy
import addon_utils  # only importable once bpy is (it lives in Blender's scripts/modules)
import numpy as np

import checks
import scenes
import snapshot
from cases import Case

MODULE = "bl_ext.user_default.keyrig"
RESULT_MARK = "KEYRIG-FAULT-RESULT "
_LIBC = ctypes.CDLL(None)


@contextmanager
def captured_output():
    """Capture what Blender and Python write to stdout and stderr (file descriptors 1 and 2, C
    stdio flushed) while the block runs, into the dict it yields: {"stdout": ..., "stderr": ...}."""
    text: dict[str, str] = {}
    files, saved = {}, {}
    sys.stdout.flush()
    sys.stderr.flush()
    _LIBC.fflush(None)
    for descriptor in (1, 2):
        files[descriptor] = tempfile.TemporaryFile()
        saved[descriptor] = os.dup(descriptor)
        os.dup2(files[descriptor].fileno(), descriptor)
    try:
        yield text
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        _LIBC.fflush(None)
        for descriptor, name in ((1, "stdout"), (2, "stderr")):
            os.dup2(saved[descriptor], descriptor)
            os.close(saved[descriptor])
            files[descriptor].seek(0)
            text[name] = files[descriptor].read().decode("utf-8", "replace")
            files[descriptor].close()


def build(case: Case, work: Path) -> None:
    bpy.ops.wm.read_homefile(use_empty=True)
    scenes.BASES[case.base](work)
    for feature in case.features:
        scenes.FEATURES[feature](work)


def call(case: Case) -> dict:
    """Run the case's operator: its result set, report lines, and how it ended."""
    options = dict(case.options)
    operator = options.pop("operator") if case.operator == "preset_use" else case.operator
    if "resolution" in options:
        options["resolution"] = tuple(options["resolution"])
    outcome = {"result": None, "raised": None, "kind": "returned"}
    with captured_output() as output:
        try:
            outcome["result"] = sorted(getattr(bpy.ops.keyrig, operator)(**options))
        except RuntimeError as error:
            text = str(error)
            outcome["raised"] = text
            # bpy.ops raises RuntimeError("Error: ...") for an ERROR report, and for an exception
            # inside the operator a RuntimeError whose text is the operator's traceback.
            outcome["kind"] = "traceback" if "Traceback" in text else "error_report" if text.startswith("Error:") \
                else "poll"
            outcome["result"] = ["CANCELLED"]
        except (TypeError, ValueError) as error:
            # Blender refused the arguments themselves (type or range checked by RNA).
            outcome["raised"] = f"{type(error).__name__}: {error}"
            outcome["kind"] = "rna_refused"
            outcome["result"] = ["CANCELLED"]
        except Exception:  # noqa: BLE001 (anything else escaping bpy.ops is a finding, recorded)
            outcome["raised"] = traceback.format_exc()
            outcome["kind"] = "traceback"
            outcome["result"] = ["CANCELLED"]
    outcome["stdout"], outcome["stderr"] = output["stdout"], output["stderr"]
    reports = [line for line in output["stdout"].splitlines() if line.startswith(("Info: ", "Warning: ", "Error: "))]
    if outcome["raised"] and outcome["kind"] != "traceback" and outcome["raised"].strip() not in reports:
        reports.append(outcome["raised"].strip())
    outcome["reports"] = reports
    return outcome


def run(case: Case, work: Path) -> dict:
    try:
        build(case, work)
    except Exception:  # noqa: BLE001 (a scene that cannot be built fails the case, saying so)
        return {"stage": "scene", "error": traceback.format_exc()}
    # Animated values (an object's location, its matrix) as the depsgraph gives them, before and
    # after alike, so that only what the operator did can differ.
    bpy.context.view_layer.update()
    before = snapshot.take()
    plan = checks.plan(case)
    state_before = checks.state(plan)
    outcome = call(case)
    bpy.context.view_layer.update()
    after = snapshot.take()
    state_after = checks.state(plan)
    return {
        "stage": "done",
        **outcome,
        "changed": snapshot.changes(before, after),
        "findings": checks.findings(case, plan, outcome, before, after, state_before, state_after),
    }


def main(case_json: str, work: str) -> None:
    case = Case.from_json(case_json)
    addon_utils.enable(MODULE, default_set=True, handle_error=None)
    if MODULE not in bpy.context.preferences.addons:
        raise SystemExit(f"{MODULE} could not be enabled")
    try:
        result = run(case, Path(work))
    finally:
        if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        # bpy 4.2 segfaults and 4.5 hangs at exit while Python-defined classes are registered.
        addon_utils.disable(MODULE, default_set=True, handle_error=None)
    print(RESULT_MARK + json.dumps(result, default=str))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main(sys.argv[1], sys.argv[2])
