"""keyrig.interpolate on 1000 F-curves × 1000 keys, against Blender's own handle recalculation.

The floor is ``bpy.ops.graph.handle_type(type='AUTO_CLAMPED')`` on the same selected keys in the
same Graph Editor context: Blender's C code recomputing every handle.  KeyRig's run includes
everything a user waits for: gathering the curves, bulk reads, the maths, bulk writes, update().
The per-key Python loop (the way many add-ons write handles) is timed on a tenth of the curves
and scaled, to keep the benchmark short.
"""

from __future__ import annotations

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import median_seconds, print_ratio

CURVES = 1000
KEYS = 1000
LOOP_CURVES = CURVES // 10


def keyed_object(keyrig) -> bpy.types.Object:
    """An empty with CURVES custom properties keyed at KEYS uneven frames each, selected."""
    holder = bpy.data.objects.new("Benchmark", None)
    bpy.context.scene.collection.objects.link(holder)
    frames = np.cumsum(np.random.default_rng(1).uniform(0.5, 3.0, KEYS))
    values = np.random.default_rng(2).normal(size=(CURVES, KEYS))
    for index in range(CURVES):
        holder[f"channel_{index:04d}"] = 0.0
        keyrig.anim_data.insert_keys(holder, f'["channel_{index:04d}"]', -1, frames, values[index])
    holder.select_set(True)
    bpy.context.view_layer.objects.active = holder
    return holder


def _graph_editor_override() -> dict:
    area = bpy.context.window.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    region = next(region for region in area.regions if region.type == "WINDOW")
    return {"window": bpy.context.window, "area": area, "region": region}


def _python_loop(fcurves) -> None:
    """Catmull-Rom handles written key by key through the Python API."""
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        for index in range(1, len(points) - 1):
            before, point, after = points[index - 1].co, points[index], points[index + 1].co
            slope = (after.y - before.y) / (after.x - before.x)
            point.handle_left_type = point.handle_right_type = "ALIGNED"
            left = (point.co.x - before.x) / 3
            right = (after.x - point.co.x) / 3
            point.handle_left = (point.co.x - left, point.co.y - slope * left)
            point.handle_right = (point.co.x + right, point.co.y + slope * right)
        fcurve.update()


def run() -> None:
    keyrig = installed_keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    holder = keyed_object(keyrig)
    override = _graph_editor_override()
    _, fcurves, _ = keyrig.anim_data.assigned_action(holder)
    print(f"interpolate, {len(fcurves)} F-curves x {KEYS} keys, median of 5")
    with bpy.context.temp_override(**override):
        bpy.ops.graph.select_all(action="SELECT")
        native = median_seconds(lambda: bpy.ops.graph.handle_type(type="AUTO_CLAMPED"), repeat=5)
        print_ratio("Blender graph.handle_type(AUTO_CLAMPED)", native, "native", native)
        for mode in ("CATMULL_ROM", "NATURAL"):
            seconds = median_seconds(lambda: bpy.ops.keyrig.interpolate(mode=mode), repeat=5)
            print_ratio(f"keyrig.interpolate({mode})", seconds, "native", native)
    loop = median_seconds(lambda: _python_loop(fcurves[:LOOP_CURVES]), repeat=3) * CURVES / LOOP_CURVES
    print_ratio("per-key Python loop (Catmull-Rom, scaled)", loop, "native", native)
