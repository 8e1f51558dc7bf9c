"""keyrig.interpolate's batched path against the straightforward one, byte for byte.

The operator plans fully selected curves together (core.interpolation.batch) and reads and writes
only what that needs.  The reference here is the plain loop it replaced: for each F-curve, read
every key attribute, plan() it, write_keys() it.  Two objects are keyed identically from one seed
(random curves of mixed lengths, handle types, interpolations, easings and selections); the
operator changes one, the loop the other, and every attribute of every key must match.
"""

from __future__ import annotations

from dataclasses import fields

import bpy
import numpy as np
import pytest

from test_interpolate import CASES, graph_editor, snapshot

#: Key counts: a lone key (skipped), short and long curves, many of one length (stacked).
LENGTHS = [1, 2, 3, 5, 9, 9, 9, 9, 12, 40, 130] + [20] * 18
HANDLE_TYPES = (0, 1, 2, 3, 4)  # FREE, AUTO, VECTOR, ALIGNED, AUTO_CLAMPED
INTERPOLATIONS = (0, 1, 2, 2, 2, 12)  # CONSTANT, LINEAR, BEZIER (most), SINE


def keyed(keyrig, name: str, seed: int, selections: bool) -> bpy.types.Object:
    """An empty with one custom property curve per LENGTHS entry, keyed from ``seed``: uneven
    frames, random values, handle types (each side), interpolations, easings, handles; with
    ``selections`` some curves fully selected, some partly, some not at all."""
    rng = np.random.default_rng(seed)
    holder = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(holder)
    for index, count in enumerate(LENGTHS):
        path = f'["c{index:02d}"]'
        holder[path[2:-2]] = 0.0
        frames = 1.0 + np.cumsum(rng.uniform(0.3, 5.0, count))
        fcurve = keyrig.anim_data.insert_keys(holder, path, -1, frames, rng.normal(0.0, 3.0, count))
        points = fcurve.keyframe_points
        for side in ("handle_left_type", "handle_right_type"):
            points.foreach_set(side, rng.choice(HANDLE_TYPES, count).astype(np.int32))
        points.foreach_set("interpolation", rng.choice(INTERPOLATIONS, count).astype(np.int32))
        points.foreach_set("easing", rng.integers(0, 4, count).astype(np.int32))
        co = np.empty(2 * count, dtype=np.float32)
        points.foreach_get("co", co)
        for side, sign in (("handle_left", -1.0), ("handle_right", 1.0)):
            reach = np.column_stack((sign * rng.uniform(0.05, 0.3, count), rng.normal(0.0, 1.0, count)))
            points.foreach_set(side, (co.reshape(-1, 2) + reach).astype(np.float32).ravel())
        fcurve.update()
        kind = index % 3 if selections else 0
        select = {0: np.ones(count), 1: rng.random(count) < 0.6, 2: np.zeros(count)}[kind].astype(bool)
        points.foreach_set("select_control_point", select)
    return holder


def only(selected: bpy.types.Object) -> None:
    # New objects' bases are made on the view layer's next update; select on those.
    bpy.context.view_layer.update()
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == selected)
    bpy.context.view_layer.objects.active = selected


def stored_options(keyrig, case: dict):
    """The core's Options exactly as the operator holds them for ``case``: Blender stores float
    properties in float32, so tension 0.4, and the weights' default 1/3, are not Python's floats."""
    interpolation = keyrig.core.interpolation
    properties = bpy.ops.keyrig.interpolate.get_rna_type().properties
    values = {}
    for field in fields(interpolation.Options):
        value = case.get(field.name, properties[field.name].default)
        values[field.name] = float(np.float32(value)) if isinstance(value, float) else value
    return interpolation.Options(**values)


def reference(keyrig, holder: bpy.types.Object, case: dict, whole_curves: bool) -> None:
    """The straightforward loop: every curve read in full, planned alone with the options the
    operator ran with, and written back."""
    interpolation = keyrig.core.interpolation
    options = stored_options(keyrig, case)
    _, fcurves, _ = keyrig.anim_data.assigned_action(holder)
    for fcurve in fcurves:
        keys = keyrig.anim_data.read_keys(fcurve)
        if whole_curves:
            keys.select[:] = True
        if len(keys.co) < 2 or not keys.select.any():
            continue
        result = interpolation.plan(case["mode"], keys, options)
        keyrig.anim_data.write_keys(fcurve, result.keys, keys, selection=not whole_curves)


@pytest.mark.parametrize("scope", ["OBJECTS", "SELECTED_KEYS"])
@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_the_batched_operator_writes_what_the_plain_loop_writes(keyrig, scene, case: dict, scope: str,
                                                                monkeypatch) -> None:
    batch = keyrig.core.interpolation.batch
    planned_together = []

    def spy(mode, co, offsets, options=None):
        whole = real(mode, co, offsets, options)
        planned_together.append(len(offsets) - 1)
        return whole

    real = batch.plan_whole
    monkeypatch.setattr(batch, "plan_whole", spy)
    selections = scope == "SELECTED_KEYS"
    mine, theirs = (keyed(keyrig, name, seed=7, selections=selections) for name in ("Mine", "Theirs"))
    assert snapshot(keyrig, mine) == snapshot(keyrig, theirs)
    untouched = snapshot(keyrig, mine)
    selected = [np.frombuffer(keys["select"], dtype=bool) for keys in untouched.values()]
    together = sum(len(select) >= 2 and (select.all() or not selections) for select in selected)
    only(mine)
    if selections:
        with bpy.context.temp_override(**graph_editor()):
            assert bpy.ops.keyrig.interpolate(scope=scope, **case) == {"FINISHED"}
    else:
        assert bpy.ops.keyrig.interpolate(scope=scope, **case) == {"FINISHED"}
    reference(keyrig, theirs, case, whole_curves=not selections)
    written, expected = snapshot(keyrig, mine), snapshot(keyrig, theirs)
    assert written.keys() == expected.keys()
    for path in written:
        for name in expected[path]:
            assert written[path][name] == expected[path][name], (path, name)
    # And the operator did change the keys (a test that passes on no-ops proves nothing), the
    # fully selected curves of a cubic mode all planned together.
    assert written != untouched
    assert planned_together == ([together] if case["mode"] in batch.WHOLE_MODES else [])
