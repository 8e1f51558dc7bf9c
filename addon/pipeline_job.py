"""One file of a batch run (``pipeline``), in a Blender of its own: open it, run KeyRig's operator
on its scene, measure what changed, and save it under a temporary name renamed into place.

``job(spec_path)`` is what the run starts each Blender with; the spec (JSON, written by
``pipeline.execute``) names the file, the operator and its properties, and where the result goes.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import bpy
import numpy as np

from . import anim_data, ffd_rig, outcome, retime, retime_scene
from .core import pipeline, timing


def newer(job: pipeline.Job, saved: tuple[int, int]) -> dict:
    """The result of a file saved by a newer Blender (``saved``: its version): refused."""
    running = "%d.%d" % tuple(bpy.app.version_file[:2])
    return result(job, "refused", f"saved by Blender {saved[0]}.{saved[1]}, newer than this Blender {running}: "
                   "writing it here would lose what the newer one saved")


def result(job: pipeline.Job, status: str, reason: str = "", **values) -> dict:
    """One file's entry in the run's report (see pipeline.SUCCEEDED for the statuses)."""
    return {"input": str(job.source), "output": str(job.output) if job.output else None, "status": status,
            "reason": reason, **values}


def _all_fcurves() -> list[bpy.types.FCurve]:
    """Every F-curve of every local action, in every slot."""
    return [fcurve for action in bpy.data.actions if action.library is None
            for fcurve in anim_data.every_fcurve(action)]


def _snapshot() -> dict[int, np.ndarray]:
    """Each F-curve's keys as rows of (frame, value, both handles), by F-curve."""
    return {fcurve.as_pointer(): np.hstack(anim_data.read_shape(fcurve)[:3]) for fcurve in _all_fcurves()}


def _strips(scene: bpy.types.Scene) -> dict[int, tuple[float, float]]:
    """Where each NLA strip of what the scene animates starts and ends, by strip."""
    return {strip.as_pointer(): (strip.frame_start, strip.frame_end) for animated in anim_data.scene_ids(scene)
            if getattr(animated, "animation_data", None) is not None
            for track in animated.animation_data.nla_tracks for strip in track.strips}


def _changes(before: dict[int, np.ndarray], after: dict[int, np.ndarray]) -> tuple[int, int]:
    """(keys whose frame changed, keys changed at all); a curve whose key count changed counts whole."""
    moved = changed = 0
    for pointer, rows in after.items():
        old = before.get(pointer)
        if old is None or len(old) != len(rows):
            moved += len(rows)
            changed += len(rows)
            continue
        moved += int((old[:, 0] != rows[:, 0]).sum())
        changed += int((old != rows).any(axis=1).sum())
    return moved, changed


def scene_facts(scene: bpy.types.Scene) -> dict:
    """What ``report`` lists for a scene, and what KeyRig would refuse or leave alone in it."""
    fcurves = _all_fcurves()
    strips = sum(len(track.strips) for animated in anim_data.scene_ids(scene)
                 if getattr(animated, "animation_data", None) is not None
                 for track in animated.animation_data.nla_tracks)
    refusals = []
    tweaking = retime_scene.tweaking(scene, "")
    if tweaking:
        refusals.append(f"retiming refused: {tweaking}")
    for retiming, tool in ((True, "retiming"), (False, "interpolation")):
        curves, _, problem = anim_data.gather(bpy.context, "SCENE", retiming=retiming)
        skipped = curves.skipped_text() if curves is not None else problem
        if skipped:
            refusals.append(f"{tool} {skipped}")
    others = [other.name for other in bpy.data.scenes if other != scene]
    if others:
        refusals.append(f"other scenes left alone: {', '.join(others)}")
    return {
        "name": scene.name, "fps": retime.scene_rate(scene), "range": [scene.frame_start, scene.frame_end],
        "actions": sum(action.library is None for action in bpy.data.actions), "fcurves": len(fcurves),
        "keys": sum(len(fcurve.keyframe_points) for fcurve in fcurves), "nla_strips": strips,
        "ffds": sum(len(ffd_rig.ffd_modifiers(obj)) for obj in scene.objects), "refusals": refusals,
    }


def _process(spec: dict, job: pipeline.Job) -> dict:
    source = str(job.source)
    try:
        bpy.ops.wm.open_mainfile(filepath=source, use_scripts=False)
    except RuntimeError as error:
        message = str(error).removeprefix("Error: ").strip().replace(source, job.source.name)
        return result(job, "failed", f"cannot be read: {message}")
    saved = tuple(bpy.data.version[:2])
    if saved > tuple(bpy.app.version_file[:2]):
        return newer(job, saved)
    scene = bpy.context.scene
    if spec["command"] == "report":
        return result(job, "checked", scene=scene_facts(scene))
    properties = dict(spec["properties"])
    if spec["command"] == "retime-fps":
        rate = retime.scene_rate(scene)
        if "fps_from" not in properties:
            properties["fps_from"] = rate
        elif abs(float(timing.frame_rate(properties["fps_from"]) / timing.frame_rate(rate)) - 1) > 1e-6:
            return result(job, "skipped", f"its scene runs at {rate:g} fps, not --from {properties['fps_from']:g} "
                           "(converted already?)")
    elif spec["command"] == "retime-scale":
        properties.setdefault("pivot", float(scene.frame_start))
    override = {"scene": scene}
    if spec["command"] == "interpolate":
        matches = pipeline.wildcard(spec["objects"])
        override["selected_objects"] = [obj for obj in scene.objects if matches(obj.name)]
        if not override["selected_objects"]:
            return result(job, "failed", f"no object matches --objects {spec['objects']!r}")
    before, strips = _snapshot(), _strips(scene)
    outcome.clear()
    try:
        with bpy.context.temp_override(**override):
            getattr(bpy.ops.keyrig, spec["operator"])(**properties)
    except RuntimeError as error:
        return result(job, "failed", str(error).removeprefix("Error: ").strip())
    moved, changed = _changes(before, _snapshot())
    strips_moved = sum(strips.get(pointer) != frames for pointer, frames in _strips(scene).items())
    did = outcome.last() or outcome.Outcome(spec["operator"], "")
    retiming = spec["command"].startswith("retime")
    values = {"keys_moved" if retiming else "keys_changed": moved if retiming else changed,
              "strips_moved": strips_moved, "max_deviation": did.deviation, "message": did.message,
              "skipped_channels": [{"channel": label, "reason": reason} for label, reason in did.skipped]}
    if job.output is None:
        return result(job, "checked", **values)
    _save(job)
    return result(job, "written", **values)


def _save(job: pipeline.Job) -> None:
    """Save the open file as ``job.output``: under a temporary name next to it, renamed into place
    once saved, with the input's compression and its relative paths remapped to the new folder."""
    job.output.parent.mkdir(parents=True, exist_ok=True)
    partial = pipeline.temporary_path(job.output, os.getpid())
    compress = pipeline.read_header(job.source)[1]
    try:
        bpy.ops.wm.save_as_mainfile(filepath=str(partial), copy=True, relative_remap=True, compress=compress,
                                    check_existing=False)
        os.replace(partial, job.output)
    finally:
        partial.unlink(missing_ok=True)


def job(spec_path: str) -> None:
    """Process one file as ``spec_path`` (written by ``execute``) says, in this Blender; the result
    goes to the file the spec names, whatever happens."""
    spec = json.loads(Path(spec_path).read_text())
    started = time.monotonic()
    job_ = pipeline.Job(Path(spec["source"]), Path(spec["output"]) if spec["output"] else None)
    try:
        done = _process(spec, job_)
    except Exception as error:  # whatever happens, the run's report says it
        done = result(job_, "failed", f"{type(error).__name__}: {error}")
    done["seconds"] = round(time.monotonic() - started, 3)
    Path(spec["result"]).write_text(json.dumps(done))
