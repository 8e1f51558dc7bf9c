"""keyrig.interpolate against Blender's own handle recalculation, on two shapes of animation.

The shapes: one big block (1000 F-curves x 1000 keys) and a character rig's many short curves
(10000 x 100: 1000 bones, 10 channels, 100 keys).  The native figure is
``bpy.ops.graph.handle_type(type='AUTO_CLAMPED')`` on the same selected keys in the same Graph
Editor context: Blender's C code recomputing every handle.  The I/O floor is what any Python tool
must do to write new handles: read ``co``, write both handles, ``update()``.  KeyRig's run includes
everything a user waits for: gathering the curves, bulk reads, the maths, bulk writes.

Each cubic mode is timed twice per sample: its first application, right after the native operator
made every handle AUTO_CLAMPED (so the handle types change), and a re-application (nothing but the
handles changes).  The native operator, the floor and every mode are taken in turn, round after
round, so that the machine's drift over the run falls on all of them alike.  The per-key Python
loop (the way many add-ons write handles) is timed on a tenth of the big block's curves and
scaled.  Last, one redraw of the Graph Editor's Continuity panel on a 10,000-key F-curve.
"""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import median_seconds, medians_in_turn, print_ratio

#: (F-curves, keys per curve): one big block, and a rig's many short curves.
SHAPES = ((1000, 1000), (10000, 100))
CUBIC_MODES = ("CATMULL_ROM", "NATURAL", "MONOTONE", "TCB", "TANGENT")
#: Every cubic mode within this ratio of the native operator.
TARGET = 1.5
REPEAT = 5
PANEL_KEYS = 10_000


def keyed_object(keyrig, curves: int, keys: int) -> bpy.types.Object:
    """An empty with ``curves`` custom properties keyed at ``keys`` uneven frames each, selected."""
    holder = bpy.data.objects.new("Benchmark", None)
    bpy.context.scene.collection.objects.link(holder)
    frames = np.cumsum(np.random.default_rng(1).uniform(0.5, 3.0, keys))
    values = np.random.default_rng(2).normal(size=(curves, keys))
    for index in range(curves):
        holder[f"channel_{index:05d}"] = 0.0
        keyrig.anim_data.insert_keys(holder, f'["channel_{index:05d}"]', -1, frames, values[index])
    holder.select_set(True)
    bpy.context.view_layer.objects.active = holder
    return holder


def shapes(keyrig):
    """For each of SHAPES, a fresh file keyed that way: yields (keys per curve, its F-curves)."""
    for curves, keys in SHAPES:
        bpy.ops.wm.read_homefile(use_empty=True)
        holder = keyed_object(keyrig, curves, keys)
        yield keys, keyrig.anim_data.assigned_action(holder)[1]


def graph_editor_override() -> dict:
    area = bpy.context.window.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    region = next(region for region in area.regions if region.type == "WINDOW")
    return {"window": bpy.context.window, "area": area, "region": region}


def _io_floor(fcurves) -> None:
    """Read co, write both handles, update(): the least any tool writing handles must do."""
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        buffer = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get("co", buffer)
        points.foreach_set("handle_left", buffer)
        points.foreach_set("handle_right", buffer)
        fcurve.update()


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


def _reset() -> None:
    """Every handle back to AUTO_CLAMPED, as the native operator leaves them."""
    bpy.ops.graph.handle_type(type="AUTO_CLAMPED")


def _interpolate(mode: str):
    def interpolate() -> None:
        assert bpy.ops.keyrig.interpolate(mode=mode) == {"FINISHED"}
    return interpolate


class _Layout:
    """Stands in for a panel's UILayout: takes every call, draws nothing."""

    def __getattr__(self, name: str):
        return lambda *args, **kwargs: self


def _panel_redraw(keyrig) -> None:
    bpy.ops.wm.read_homefile(use_empty=True)
    holder = keyed_object(keyrig, 1, PANEL_KEYS)
    _, (fcurve,), _ = keyrig.anim_data.assigned_action(holder)
    panel = SimpleNamespace(layout=_Layout())
    context = SimpleNamespace(active_editable_fcurve=fcurve)
    draw = keyrig.interpolate_ui._ContinuityPanel.draw
    print(f"Graph Editor sidebar, Continuity panel on a {PANEL_KEYS:,}-key F-curve, median of {REPEAT}")
    redraw = median_seconds(lambda: draw(panel, context), repeat=REPEAT)
    print(f"  {'one redraw (the joins cached)':<48} {redraw * 1e3:9.2f} ms")

    def after_an_edit() -> None:
        fcurve.keyframe_points[PANEL_KEYS // 2].co.y += 1e-3
        draw(panel, context)

    print(f"  {'one redraw after a key moved (joins reclassified)':<48} "
          f"{median_seconds(after_an_edit, repeat=REPEAT) * 1e3:9.2f} ms")


def run() -> None:
    keyrig = installed_keyrig()
    for keys, fcurves in shapes(keyrig):
        print(f"interpolate, {len(fcurves)} F-curves x {keys} keys, all selected in the Graph Editor, "
              f"median of {REPEAT}")
        with bpy.context.temp_override(**graph_editor_override()):
            bpy.ops.graph.select_all(action="SELECT")
            # Taken in turn, so that the machine's drift falls on all alike: the native operator,
            # the floor, then each mode's first application (right after the native operator
            # reset every handle to AUTO_CLAMPED, untimed) and its re-application straight after.
            cases = {"native": (lambda: None, _reset), "floor": (lambda: None, lambda: _io_floor(fcurves))}
            for mode in CUBIC_MODES:
                cases[f"{mode}, first"] = (_reset, _interpolate(mode))
                cases[f"{mode}, again"] = (lambda: None, _interpolate(mode))
            seconds = medians_in_turn(cases, rounds=REPEAT)
            native = seconds["native"]
            print_ratio("Blender graph.handle_type(AUTO_CLAMPED)", native, "native", native)
            print_ratio("I/O floor: read co, write handles, update()", seconds["floor"], "native", native)
            for mode in CUBIC_MODES:
                for application in ("first", "again"):
                    print_ratio(f"keyrig.interpolate({mode}), {application}", seconds[f"{mode}, {application}"],
                                "native", native, TARGET)
        if len(fcurves) == SHAPES[0][0]:
            sample = fcurves[: len(fcurves) // 10]
            loop = median_seconds(lambda: _python_loop(sample), repeat=3) * 10
            print_ratio("per-key Python loop (Catmull-Rom, scaled)", loop, "native", native)
    _panel_redraw(keyrig)
