"""Which KeyRig interpolation each whole F-curve was last planned with, kept on its action, so that
a tool that moves a key (the trail editor) can plan the curve again in the same mode and it stays
exactly that spline.

The record is one string ID property on the action, JSON: {"data_path[index]": {"mode": ...,
"options": {...}}}. Blender evaluates nothing from it, so files play the same without KeyRig. It
is trusted only while the curve still is what its mode plans from its keys (``still_planned``):
a curve edited by hand since keeps the edit.
"""

from __future__ import annotations

import dataclasses
import json

import bpy
import numpy as np

from . import anim_data
from .core import interpolation
from .core.interpolation import batch

PROPERTY = "keyrig_interpolation"
#: The modes a curve can be planned again in from its keys' frames and values alone.
REPLANNED = batch.WHOLE_MODES


def _channel(fcurve: bpy.types.FCurve) -> str:
    return f"{fcurve.data_path}[{fcurve.array_index}]"


def _records(action: bpy.types.ID) -> dict:
    try:
        return json.loads(action.get(PROPERTY, "{}"))
    except (TypeError, ValueError):
        return {}


def remember(fcurves: list[bpy.types.FCurve], mode: str, options: interpolation.Options | None) -> None:
    """Note that ``fcurves`` were planned whole in ``mode`` with ``options``; for a mode that cannot
    be planned again from the keys alone, forget them instead."""
    by_action: dict[bpy.types.ID, list[bpy.types.FCurve]] = {}
    for fcurve in fcurves:
        by_action.setdefault(fcurve.id_data, []).append(fcurve)
    for action, members in by_action.items():
        records = _records(action)
        for fcurve in members:
            if mode in REPLANNED and options is not None:
                records[_channel(fcurve)] = {"mode": mode, "options": dataclasses.asdict(options)}
            else:
                records.pop(_channel(fcurve), None)
        if records:
            action[PROPERTY] = json.dumps(records, sort_keys=True)
        elif PROPERTY in action:
            del action[PROPERTY]


def recalled(fcurve: bpy.types.FCurve) -> tuple[str, interpolation.Options] | None:
    """The mode and options ``fcurve`` was last planned whole with, or None."""
    record = _records(fcurve.id_data).get(_channel(fcurve))
    if not record or record.get("mode") not in REPLANNED:
        return None
    try:
        return record["mode"], interpolation.Options(**record["options"])
    except (KeyError, TypeError, ValueError):
        return None


def planned(fcurve: bpy.types.FCurve, mode: str,
            options: interpolation.Options) -> tuple[interpolation.Keys, interpolation.Keys]:
    """``(keys now, keys as mode plans them from these keys' frames and values)``, every key
    selected."""
    keys = anim_data.read_keys(fcurve)
    whole = keys.copy()
    whole.select[:] = True
    return keys, interpolation.plan(mode, whole, options).keys


def still_planned(fcurve: bpy.types.FCurve) -> tuple[str, interpolation.Options] | None:
    """The recorded mode and options when the curve is still what they plan from its keys (to
    float32 rounding), else None."""
    found = recalled(fcurve)
    if found is None or len(fcurve.keyframe_points) < 2:
        return None
    keys, replanned = planned(fcurve, *found)
    span = max(1.0, float(np.ptp(keys.co[:, 1])), float(np.ptp(keys.co[:, 0])))
    for name in ("handle_left", "handle_right"):
        if not np.allclose(getattr(keys, name), getattr(replanned, name), rtol=0.0, atol=1e-5 * span):
            return None
    return found


def replan(fcurve: bpy.types.FCurve, mode: str, options: interpolation.Options) -> None:
    """Plan the curve again in ``mode`` from its keys as they are, written as native keys; the
    user's key selection is kept."""
    keys, replanned = planned(fcurve, mode, options)
    replanned.select = keys.select
    anim_data.write_keys(fcurve, replanned, keys, selection=False)
