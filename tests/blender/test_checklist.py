"""The bad-input checklist (``shared/reference/bad-input-checklist.md``), the items no other test
covers: one test per gap, named after its item.  The README's "Tests" section maps all 40 items
to their tests, or says why an item does not apply to KeyRig."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import bpy
import numpy as np
import pytest

from recording_layout import RecordingLayout, menu_entry
from test_ffd_modifier import (
    box_size, cage_of, cloud, editing_a_moved_cage, evaluated, mesh_object, original, reference,
)
from test_interpolate import (
    FRAMES, HEIGHTS, SIDEWAYS, blender_samples, curves_of, graph_editor, key_ball, options_for, snapshot,
)

LAYERED = "layers" in bpy.types.Action.bl_rna.properties

PIN_OPTIONS = dict(pins=[{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 20.0, "new": 30.0}])
KEY_TOOLS = {
    "interpolate": dict(mode="CATMULL_ROM"),
    "retime_scale": dict(factor=2.0, pivot=1.0),
    "retime_fps": dict(fps_from=24.0, fps_to=30.0),
    "retime_pins": PIN_OPTIONS,
}
RETIMES = {name: options for name, options in KEY_TOOLS.items() if name.startswith("retime")}
MODES = {
    "CATMULL_ROM": {}, "NATURAL": {}, "BSPLINE": {}, "LINEAR": {}, "STEPPED": {}, "STEPPED_NEXT": dict(step="NEXT"),
    "EASE": {}, "TANGENT": {}, "MONOTONE": {}, "TCB": {},
}


def _mode(name: str) -> dict:
    return dict(mode=name.removesuffix("_NEXT"), **MODES[name])


def _frames(keyrig, animated, path=("location", 2)) -> np.ndarray:
    return keyrig.anim_data.read_keys(curves_of(keyrig, animated)[path]).co[:, 0]


def _key_id(keyrig, owner: bpy.types.ID, data_path: str, frames, values, index: int = -1) -> bpy.types.FCurve:
    """Key a property of any ID (a shape key block, a material, a camera) through KeyRig's own bulk
    inserter, which works on every Blender's action model."""
    return keyrig.anim_data.insert_keys(owner, data_path, index, np.asarray(frames, float), np.asarray(values, float))


def _assigned_curves(keyrig, owner: bpy.types.ID) -> list[bpy.types.FCurve]:
    return keyrig.anim_data.assigned_action(owner)[1]


def _editor(kind: str, region: str = "WINDOW") -> dict:
    """temp_override() arguments for an editor of ``kind`` (VIEW_3D, DOPESHEET_EDITOR, ...)."""
    area = bpy.context.window.screen.areas[0]
    area.type = kind
    return {"area": area, "region": next(each for each in area.regions if each.type == region)}


# --- 1. No active object, or an empty scene -------------------------------------------------


class _Drawn:
    """Stands in for a panel or menu instance: its layout, and its class's attributes."""

    def __init__(self, cls: type, layout: RecordingLayout) -> None:
        self.layout, self._cls = layout, cls

    def __getattr__(self, name: str):
        return getattr(self._cls, name)


def _keyrig_ui_classes(keyrig) -> list[type]:
    return [cls for module in keyrig._MODULES for cls in module.CLASSES
            if issubclass(cls, (bpy.types.Panel, bpy.types.Menu))]


def test_item_1_empty_scene_polls_refuse_with_a_message_and_every_panel_and_menu_draws(keyrig, scene, run) -> None:
    assert not scene.objects and bpy.context.active_object is None
    for name, options in {**KEY_TOOLS, "ffd_add": {}, "ffd_reset": {}, "ffd_apply": {}, "ffd_remove": {},
                          "ffd_bake_shape_key": {}, "ffd_set_resolution": {}}.items():
        operator = getattr(bpy.ops.keyrig, name)
        if operator.poll():
            result, message = run(name, **options)
            assert result == {"CANCELLED"} and message, name
        else:
            # Without poll_message_set() Blender says only "poll() failed, context is incorrect".
            with pytest.raises(RuntimeError) as refusal:
                operator(**options)
            assert "context is incorrect" not in str(refusal.value), name
    # Drawing runs poll() and draw() of every panel and menu, in the editors they belong to too.
    for kind in ("", "GRAPH_EDITOR", "DOPESHEET_EDITOR", "VIEW_3D"):
        with bpy.context.temp_override(**(_editor(kind, "UI") if kind else {})):
            for cls in _keyrig_ui_classes(keyrig):
                if hasattr(cls, "poll") and not cls.poll(bpy.context):
                    continue
                layout = RecordingLayout()
                cls.draw(_Drawn(cls, layout), bpy.context)
                assert any(layout.calls.values()), cls.__name__
            for module in (keyrig.interpolate, keyrig.retime_ui):
                for menu in getattr(module, "MENUS", ()) + getattr(module, "KEY_MENUS", ()):
                    menu_entry(menu, module)(SimpleNamespace(layout=RecordingLayout()), bpy.context)


# --- 2. The wrong editor, F3 search, context.area None --------------------------------------


def test_item_2_wrong_editor_refuses_selected_keys_and_works_from_the_selected_objects(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    with bpy.context.temp_override(**_editor("VIEW_3D")):
        for name, options in KEY_TOOLS.items():
            result, message = run(name, scope="SELECTED_KEYS", **options)
            assert result == {"CANCELLED"} and "no animation editor here" in message, name
        assert snapshot(keyrig, ball) == before
        # Auto in a 3D Viewport (or from F3 there) means the selected objects, as in a script.
        assert run("retime_scale", factor=2.0, pivot=1.0)[0] == {"FINISHED"}
    np.testing.assert_allclose(_frames(keyrig, ball), 1.0 + 2.0 * (FRAMES - 1.0), rtol=1e-6)
    # No code path reads the editor without checking there is one.
    for source in Path(keyrig.__file__).parent.rglob("*.py"):
        text = source.read_text(encoding="utf-8")
        assert "context.area." not in text and ".selected_editable_keyframes" not in text, source.name


# --- 3. No animation data, no action, no slot, a slot without a channelbag ---------------------


def _no_animation_data(keyrig, obj) -> None:
    """The object as bpy.data.objects.new made it: no animation data at all."""


def _no_action(keyrig, obj) -> None:
    obj.animation_data_create()


def _no_slot(keyrig, obj) -> None:
    key_ball(keyrig, "Keyed")
    obj.animation_data_create().action = bpy.data.objects["Keyed"].animation_data.action
    obj.animation_data.action_slot = None


def _slot_without_channelbag(keyrig, obj) -> None:
    action = key_ball(keyrig, "Keyed").animation_data.action
    obj.animation_data_create().action = action
    obj.animation_data.action_slot = action.slots.new(id_type="OBJECT", name="Unkeyed")


NOTHING_TO_DO = {"no_animation_data": _no_animation_data, "no_action": _no_action}
if LAYERED:
    NOTHING_TO_DO |= {"no_slot": _no_slot, "slot_without_channelbag": _slot_without_channelbag}


def _data_shape() -> list:
    """Every action's slots, layers, strips and channelbags (4.2: F-curves), and what each object plays."""
    shape = []
    for action in bpy.data.actions:
        if LAYERED:
            layers = [(layer.name, [len(strip.channelbags) for strip in layer.strips]) for layer in action.layers]
            shape.append((action.name, [slot.identifier for slot in action.slots], layers))
        else:
            shape.append((action.name, len(action.fcurves)))
    for obj in bpy.data.objects:
        animation = obj.animation_data
        shape.append((obj.name, None if animation is None else (
            animation.action and animation.action.name,
            animation.action_slot.identifier if LAYERED and animation.action_slot else None)))
    return shape


@pytest.mark.parametrize("operator, options", KEY_TOOLS.items(), ids=KEY_TOOLS.keys())
@pytest.mark.parametrize("case", NOTHING_TO_DO.values(), ids=NOTHING_TO_DO.keys())
def test_item_3_nothing_to_animate_is_reported_and_creates_no_data(keyrig, scene, run, case, operator, options) -> None:
    obj = bpy.data.objects.new("Static", None)
    scene.collection.objects.link(obj)
    case(keyrig, obj)
    for other in bpy.context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    shape = _data_shape()
    result, message = run(operator, scope="OBJECTS", **options)
    assert result == {"CANCELLED"} and message.startswith("Nothing to ") and '"Static"' in message, message
    assert _data_shape() == shape


# --- 4. Zero, one, or all keys selected --------------------------------------------------------


def test_item_4_retiming_zero_selected_keys_is_reported(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        fcurve.keyframe_points.foreach_set("select_control_point", [False] * len(fcurve.keyframe_points))
    before = snapshot(keyrig, ball)
    with bpy.context.temp_override(**graph_editor()):
        for name, options in RETIMES.items():
            result, message = run(name, **options)
            assert (result, message) == ({"CANCELLED"}, "No keys to retime"), name
    assert snapshot(keyrig, ball) == before


@pytest.mark.parametrize("selected", [0, 2, 5], ids=["first", "interior", "last"])
@pytest.mark.parametrize("mode", MODES.keys())
def test_item_4_one_selected_key_changes_nothing_beyond_its_neighbours(keyrig, scene, run, mode, selected) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    for index, point in enumerate(fcurve.keyframe_points):
        point.select_control_point = index == selected
    outside = np.concatenate([np.linspace(FRAMES[0] - 5, FRAMES[max(selected - 1, 0)], 200),
                              np.linspace(FRAMES[min(selected + 1, len(FRAMES) - 1)], FRAMES[-1] + 5, 200)])
    before = blender_samples(fcurve, outside)
    with bpy.context.temp_override(**graph_editor()):
        result, message = run("interpolate", **_mode(mode))
    assert result == {"FINISHED"} or (result == {"CANCELLED"} and message), message
    # Timing is sacred: the curve away from the selected key's two segments plays as it did.
    np.testing.assert_allclose(blender_samples(fcurve, outside), before, rtol=0, atol=1e-6 * np.ptp(HEIGHTS))


# --- 5. Duplicate frames, neighbours a sub-frame apart -----------------------------------------


@pytest.mark.parametrize("mode", MODES.keys())
def test_item_5_keys_a_hundredth_of_a_frame_apart_interpolate_exactly(keyrig, scene, run, mode) -> None:
    ball = key_ball(keyrig)
    frames = FRAMES.copy()
    frames[2] = frames[1] + 0.01
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    fcurve.keyframe_points.foreach_set("co", np.column_stack((frames, HEIGHTS)).astype(np.float32).ravel())
    fcurve.update()
    keys = keyrig.anim_data.read_keys(fcurve)
    keys.select[:] = True
    case = _mode(mode)
    before = snapshot(keyrig, ball)
    try:
        planned = keyrig.core.interpolation.plan(case["mode"], keys, options_for(keyrig, case)).keys
    except ValueError as error:
        result, message = run("interpolate", scope="OBJECTS", **case)
        assert result == {"CANCELLED"} and str(error) in message and 'location[2] in "' in message
        assert snapshot(keyrig, ball) == before
        return
    assert run("interpolate", scope="OBJECTS", **case)[0] == {"FINISHED"}
    samples = np.linspace(frames[0] - 1, frames[-1] + 1, 2000)
    blender = blender_samples(fcurve, samples)
    assert np.isfinite(blender).all()
    expected = keyrig.core.interpolation.evaluate(planned, samples)
    np.testing.assert_allclose(blender, expected, rtol=0, atol=1e-5 * max(float(np.ptp(expected)), 1.0))


@pytest.mark.parametrize("operator, options", RETIMES.items(), ids=RETIMES.keys())
def test_item_5_retiming_keys_on_one_frame_is_refused_naming_the_curve(keyrig, scene, run, operator, options) -> None:
    ball = key_ball(keyrig)
    frames = FRAMES.copy()
    frames[2] = frames[1]
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    fcurve.keyframe_points.foreach_set("co", np.column_stack((frames, HEIGHTS)).astype(np.float32).ravel())
    before = snapshot(keyrig, ball)
    result, message = run(operator, scope="OBJECTS", **options)
    assert result == {"CANCELLED"} and message.startswith('location[2] in "'), message
    assert message.endswith("nothing was changed")
    assert snapshot(keyrig, ball) == before


# --- 6. Keys that are not Bézier ---------------------------------------------------------------

EASINGS = ["CONSTANT", "LINEAR", "SINE", "BACK", "BOUNCE", "ELASTIC"]


def test_item_6_interpolators_convert_non_bezier_segments_explicitly(keyrig, scene, run) -> None:
    fcurve = curves_of(keyrig, key_ball(keyrig))[("location", 2)]
    for point, interpolation in zip(fcurve.keyframe_points, EASINGS):
        point.interpolation = interpolation
    fcurve.update()
    keys = keyrig.anim_data.read_keys(fcurve)
    keys.select[:] = True
    planned = keyrig.core.interpolation.plan("CATMULL_ROM", keys).keys
    assert run("interpolate", mode="CATMULL_ROM", scope="OBJECTS")[0] == {"FINISHED"}
    assert {point.interpolation for point in fcurve.keyframe_points} == {"BEZIER"}
    samples = np.linspace(FRAMES[0], FRAMES[-1], 1000)
    expected = keyrig.core.interpolation.evaluate(planned, samples)
    np.testing.assert_allclose(blender_samples(fcurve, samples), expected, rtol=0, atol=1e-5 * np.ptp(HEIGHTS))


@pytest.mark.parametrize("easing", EASINGS)
def test_item_6_retiming_keeps_every_easing_type_in_seconds(keyrig, scene, run, easing) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    for point in fcurve.keyframe_points:
        point.interpolation = easing
    fcurve.update()
    old_frames = np.linspace(FRAMES[0], FRAMES[-1], 600)
    before = blender_samples(fcurve, old_frames)
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="OBJECTS")
    assert result == {"FINISHED"}, message
    # Math to illustrate: with f(t) = 1 + 2 (t − 1) the retimed curve at f(t) is the original at t.
    after = blender_samples(fcurve, 1.0 + 2.0 * (old_frames - 1.0))
    np.testing.assert_allclose(after, before, rtol=0, atol=1e-5 * np.ptp(HEIGHTS))


# --- 7. Automatic, vector, free and aligned handles ------------------------------------------


def test_item_7_retiming_mixed_handle_types_keeps_the_motion_and_moves_free_handles(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    types = ["AUTO", "AUTO_CLAMPED", "VECTOR", "FREE", "ALIGNED", "AUTO"]
    for point, kind in zip(fcurve.keyframe_points, types):
        point.handle_left_type = point.handle_right_type = kind
    fcurve.update()
    for index, (left, right) in ((3, ((-1.5, 0.8), (0.6, -0.4))), (4, ((-0.3, -0.2), (2.4, 1.6)))):
        point = fcurve.keyframe_points[index]
        point.handle_left = (point.co.x + left[0], point.co.y + left[1])
        point.handle_right = (point.co.x + right[0], point.co.y + right[1])
    fcurve.update()
    keys = keyrig.anim_data.read_keys(fcurve)
    old_frames = np.linspace(FRAMES[0], FRAMES[-1], 600)
    before = blender_samples(fcurve, old_frames)
    assert run("retime_scale", factor=1.5, pivot=1.0, scope="OBJECTS")[0] == {"FINISHED"}
    after = keyrig.anim_data.read_keys(fcurve)
    np.testing.assert_allclose(blender_samples(fcurve, 1.0 + 1.5 * (old_frames - 1.0)), before,
                               rtol=0, atol=1e-5 * np.ptp(HEIGHTS))
    for index in (3, 4):  # FREE and ALIGNED: each handle keeps its slope, 1.5 times as long in time
        for side in ("handle_left", "handle_right"):
            offset = getattr(keys, side)[index] - keys.co[index]
            np.testing.assert_allclose(getattr(after, side)[index] - after.co[index], offset * [1.5, 1.0],
                                       rtol=0, atol=1e-5)


# --- 8. Locked, hidden and muted F-curves, locked groups ------------------------------------


LIFT = np.array([1.0, 0.0, 2.0, 1.5, -1.0, 0.0])


def _grouped_ball(keyrig):
    """key_ball's keys, its location curves in the group "Transforms", and a float "lift" in no
    group; selected."""
    ball = bpy.data.objects.new("Ball", None)
    bpy.context.scene.collection.objects.link(ball)
    for index, values in ((2, HEIGHTS), (0, SIDEWAYS)):
        # The F-curve is made in the group by its first key; insert_keys adds the others.
        ball.keyframe_insert("location", index=index, frame=FRAMES[0], group="Transforms")
        _key_id(keyrig, ball, "location", FRAMES, values, index)
    ball.select_set(True)
    ball["lift"] = 0.0
    _key_id(keyrig, ball, '["lift"]', FRAMES, LIFT)
    return ball


def test_item_8_interpolators_skip_locked_groups_byte_for_byte(keyrig, scene, run) -> None:
    ball = _grouped_ball(keyrig)
    curves = curves_of(keyrig, ball)
    group = curves[("location", 2)].group
    assert group is not None and curves[("location", 0)].group == group and curves[('["lift"]', 0)].group is None
    group.lock = True
    before = snapshot(keyrig, ball)
    result, message = run("interpolate", mode="LINEAR", scope="OBJECTS")
    assert (result, message) == ({"FINISHED"}, "Linear: 6 keys on 1 F-curve; skipped 2 locked F-curves")
    after = snapshot(keyrig, ball)
    assert after[("location", 2)] == before[("location", 2)] and after[("location", 0)] == before[("location", 0)]
    assert after[('["lift"]', 0)] != before[('["lift"]', 0)]


@pytest.mark.parametrize("scope", ["SELECTED_KEYS", "OBJECTS"])
def test_item_8_interpolators_skip_hidden_curves_byte_for_byte(keyrig, scene, run, scope) -> None:
    ball = key_ball(keyrig)
    curves_of(keyrig, ball)[("location", 2)].hide = True
    before = snapshot(keyrig, ball)
    with bpy.context.temp_override(**graph_editor()):
        result, message = run("interpolate", mode="NATURAL", scope=scope)
    assert result == {"FINISHED"}, message
    after = snapshot(keyrig, ball)
    assert after[("location", 2)] == before[("location", 2)]
    assert after[("location", 0)] != before[("location", 0)]


def test_item_8_retiming_skips_locked_curves_and_groups_and_moves_muted_ones(keyrig, scene, run) -> None:
    ball = _grouped_ball(keyrig)
    curves = curves_of(keyrig, ball)
    curves[('["lift"]', 0)].lock = True
    curves[("location", 0)].mute = True
    before = snapshot(keyrig, ball)
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="OBJECTS")
    assert result == {"FINISHED"} and message.endswith("skipped 1 locked F-curve"), message
    assert snapshot(keyrig, ball)[('["lift"]', 0)] == before[('["lift"]', 0)]
    np.testing.assert_allclose(_frames(keyrig, ball, ("location", 0)), 1.0 + 2.0 * (FRAMES - 1.0), rtol=1e-6)
    curves[("location", 2)].group.lock = True
    before = snapshot(keyrig, ball)
    result, message = run("retime_scale", factor=0.5, pivot=1.0, scope="OBJECTS")
    assert (result, message) == ({"CANCELLED"}, "No keys to retime (skipped 3 locked F-curves)")
    assert snapshot(keyrig, ball) == before


# --- 9. F-curve modifiers ----------------------------------------------------------------------


def test_item_9_retiming_moves_the_keys_and_warns_about_modifiers(keyrig, scene, run) -> None:
    plain = key_ball(keyrig, "Plain")
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    fcurve.modifiers.new("NOISE").strength = 3.0
    fcurve.modifiers.new("CYCLES")
    for obj in (plain, ball):
        obj.select_set(True)
    result, message = run("retime_scale", factor=1.25, pivot=1.0, scope="OBJECTS")
    assert result == {"FINISHED"}, message
    # The keys, not the evaluated (noisy) curve, are what moved: exactly as on the plain ball.
    assert snapshot(keyrig, ball)[("location", 2)] | {"modifiers": []} == \
        snapshot(keyrig, plain)[("location", 2)] | {"modifiers": []}
    assert "modifier" in message, message


# --- 10. Driver F-curves -----------------------------------------------------------------------


def test_item_10_retiming_never_touches_driver_curves(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    driver = ball.driver_add("rotation_euler", 0)
    for modifier in list(driver.modifiers):
        driver.modifiers.remove(modifier)
    for frame, value in ((0.0, 0.0), (5.0, 1.0), (10.0, 0.0)):
        driver.keyframe_points.insert(frame, value).select_control_point = True
    keys = keyrig.anim_data.read_keys(driver)
    for scope in ("OBJECTS", "SCENE"):
        assert run("retime_scale", factor=2.0, pivot=0.0, scope=scope)[0] == {"FINISHED"}, scope
    with bpy.context.temp_override(**graph_editor("DRIVERS")):
        result, message = run("retime_scale", factor=2.0, pivot=0.0)
    assert (result, message) == ({"CANCELLED"}, "No keys to retime (skipped 1 driver F-curve)")
    after = keyrig.anim_data.read_keys(ball.animation_data.drivers[0])
    assert after.co.tobytes() == keys.co.tobytes() and after.handle_right.tobytes() == keys.handle_right.tobytes()


# --- 11. Discrete channels: enums too ----------------------------------------------------------


def test_item_11_enum_channels_stay_stepped_under_every_key_tool(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for frame, shape in ((1, "PLAIN_AXES"), (5, "CUBE"), (12, "SPHERE")):
        ball.empty_display_type = shape
        ball.keyframe_insert("empty_display_type", frame=frame)
    path = ("empty_display_type", 0)
    before = snapshot(keyrig, ball)[path]
    result, message = run("interpolate", mode="NATURAL", scope="OBJECTS")
    assert result == {"FINISHED"} and "skipped 1 discrete (bool/int/enum) F-curve" in message, message
    assert snapshot(keyrig, ball)[path] == before
    assert run("retime_scale", factor=2.0, pivot=1.0, scope="OBJECTS")[0] == {"FINISHED"}
    np.testing.assert_array_equal(_frames(keyrig, ball, path), [1.0, 9.0, 23.0])
    for frame, shape in ((8, "PLAIN_AXES"), (9, "CUBE"), (22, "CUBE"), (23, "SPHERE")):
        scene.frame_set(frame)
        assert ball.empty_display_type == shape, frame


# --- 12. Quaternions and Euler angles ----------------------------------------------------------

QUATERNIONS = np.array([[1.0, 0.0, 0.0, 0.0], [0.8, 0.6, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                        [0.5, 0.5, 0.5, 0.5], [0.6, 0.0, 0.0, 0.8], [0.0, 0.0, 1.0, 0.0]])


def _rotating_ball(keyrig):
    ball = key_ball(keyrig)
    ball.rotation_mode = "QUATERNION"
    for component in range(4):
        _key_id(keyrig, ball, "rotation_quaternion", FRAMES, QUATERNIONS[:, component], component)
    # Euler z across ±180°, unwrapped as the user keyed it: 170° → 190° is a 20° turn.
    _key_id(keyrig, ball, "rotation_euler", FRAMES, np.radians([150.0, 170.0, 190.0, 200.0, 175.0, 185.0]), 2)
    return ball


@pytest.mark.parametrize("mode", [name for name in MODES if name != "BSPLINE"])
def test_item_12_interpolators_keep_quaternion_and_euler_key_values(keyrig, scene, run, mode) -> None:
    ball = _rotating_ball(keyrig)
    rotations = [("rotation_quaternion", index) for index in range(4)] + [("rotation_euler", 2)]
    before = {path: keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path]).co.tobytes() for path in rotations}
    assert run("interpolate", scope="OBJECTS", **_mode(mode))[0] == {"FINISHED"}
    for path in rotations:
        co = keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path]).co
        if mode == "STEPPED_NEXT":  # hold keys are added: the original ones are every other key
            co = co[::2]
        assert co.tobytes() == before[path], path


def test_item_12_bspline_keeps_quaternion_keys_unit_or_refuses(keyrig, scene, run) -> None:
    ball = _rotating_ball(keyrig)
    before = snapshot(keyrig, ball)
    result, message = run("interpolate", mode="BSPLINE", scope="OBJECTS")
    if result == {"CANCELLED"}:
        assert "quaternion" in message and snapshot(keyrig, ball) == before
        return
    curves = curves_of(keyrig, ball)
    components = np.column_stack([keyrig.anim_data.read_keys(curves[("rotation_quaternion", index)]).co[:, 1]
                                  for index in range(4)])
    np.testing.assert_allclose(np.linalg.norm(components, axis=1), 1.0, rtol=0, atol=1e-6)


# --- 13. NLA tweak mode: only the tweaked action --------------------------------------------


def test_item_13_retiming_in_tweak_mode_changes_only_the_tweaked_action_and_no_strip(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    base = ball.animation_data.action
    below = ball.animation_data.nla_tracks.new().strips.new("Base", 1, base)
    below.repeat, below.scale = 2.0, 1.5
    tweaked = key_ball(keyrig, "Donor").animation_data.action
    top = ball.animation_data.nla_tracks.new().strips.new("Tweaked", 30, tweaked)
    top.action_frame_start, top.action_frame_end = 4.0, 20.0
    top.scale, top.repeat = 2.0, 1.5
    ball.animation_data.action = None
    for track in ball.animation_data.nla_tracks:
        for strip in track.strips:
            strip.select = strip == top
    ball.animation_data.nla_tracks.active = ball.animation_data.nla_tracks[1]
    ball.animation_data.use_tweak_mode = True
    assert ball.animation_data.action == tweaked
    for other in bpy.context.selected_objects:
        other.select_set(False)
    ball.select_set(True)
    strips = [(strip.name, strip.frame_start, strip.frame_end, strip.scale, strip.repeat,
               strip.action_frame_start, strip.action_frame_end)
              for track in ball.animation_data.nla_tracks for strip in track.strips]
    base_curves = keyrig.anim_data.action_fcurves(base, base.slots[0] if LAYERED else None)
    base_before = [keyrig.anim_data.read_keys(fcurve).co.tobytes() for fcurve in base_curves]
    shown = [ball.animation_data.nla_tweak_strip_time_to_scene(frame) for frame in _frames(keyrig, ball)]
    assert run("retime_scale", factor=2.0, pivot=30.0, scope="OBJECTS")[0] == {"FINISHED"}
    after = [ball.animation_data.nla_tweak_strip_time_to_scene(frame) for frame in _frames(keyrig, ball)]
    np.testing.assert_allclose(after, 30.0 + 2.0 * (np.array(shown) - 30.0), rtol=0, atol=1e-3)
    assert [keyrig.anim_data.read_keys(fcurve).co.tobytes() for fcurve in base_curves] == base_before
    assert [(strip.name, strip.frame_start, strip.frame_end, strip.scale, strip.repeat,
             strip.action_frame_start, strip.action_frame_end)
            for track in ball.animation_data.nla_tracks for strip in track.strips] == strips


# --- 14. Shape-key, material and camera animation; empties ----------------------------------


def _other_ids(keyrig):
    """A mesh with an animated shape key and material, and a camera with an animated lens."""
    blob = mesh_object("Blob", cloud(count=8))
    blob.shape_key_add(name="Basis")
    blob.shape_key_add(name="Puff")
    key = blob.data.shape_keys
    _key_id(keyrig, key, 'key_blocks["Puff"].value', FRAMES, np.clip(HEIGHTS / 3, 0, 1))
    material = bpy.data.materials.new("Paint")
    blob.data.materials.append(material)
    _key_id(keyrig, material, "roughness", FRAMES, np.clip(HEIGHTS / 3, 0, 1))
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Lens"))
    bpy.context.scene.collection.objects.link(camera)
    _key_id(keyrig, camera.data, "lens", FRAMES, 50 + 10 * HEIGHTS)
    for obj in (blob, camera):
        obj.select_set(True)
    return {"shape key": key, "material": material, "camera": camera.data}


def test_item_14_other_animated_ids_are_interpolated_in_the_editor(keyrig, scene, run) -> None:
    owners = _other_ids(keyrig)
    with bpy.context.temp_override(**graph_editor()):
        result, message = run("interpolate", mode="LINEAR", scope="SELECTED_KEYS")
    assert result == {"FINISHED"}, message
    for name, owner in owners.items():
        (fcurve,) = _assigned_curves(keyrig, owner)
        assert {point.interpolation for point in fcurve.keyframe_points} == {"LINEAR"}, name


def test_item_14_whole_scene_retimes_shape_key_material_and_camera_animation(keyrig, scene, run) -> None:
    owners = _other_ids(keyrig)
    ball = key_ball(keyrig)
    scene.frame_start, scene.frame_end = 1, 20
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="SCENE")
    assert result == {"FINISHED"}, message
    expected = 1.0 + 2.0 * (FRAMES - 1.0)
    np.testing.assert_allclose(_frames(keyrig, ball), expected, rtol=1e-6)
    for name, owner in owners.items():
        (fcurve,) = _assigned_curves(keyrig, owner)
        np.testing.assert_allclose(keyrig.anim_data.read_keys(fcurve).co[:, 0], expected, rtol=1e-6, err_msg=name)


# --- 15. Shared actions and slots ---------------------------------------------------------------


def test_item_15_an_action_shared_by_two_objects_changes_once(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    twin = bpy.data.objects.new("Twin", None)
    scene.collection.objects.link(twin)
    twin.animation_data_create().action = ball.animation_data.action
    if LAYERED:
        twin.animation_data.action_slot = ball.animation_data.action_slot
    twin.select_set(True)
    assert set(bpy.context.selected_objects) == {ball, twin}
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="OBJECTS")
    assert result == {"FINISHED"} and message.startswith("Retimed 12 keys on 2 F-curves"), message
    np.testing.assert_allclose(_frames(keyrig, ball), 1.0 + 2.0 * (FRAMES - 1.0), rtol=1e-6)
    result, message = run("interpolate", mode="LINEAR", scope="OBJECTS")
    assert result == {"FINISHED"} and message.startswith("Linear: 12 keys on 2 F-curves"), message


@pytest.mark.skipif(not LAYERED, reason="action slots came with Blender 4.4")
@pytest.mark.parametrize("operator, options", KEY_TOOLS.items(), ids=KEY_TOOLS.keys())
def test_item_15_only_the_assigned_slot_of_a_shared_action_changes(keyrig, scene, run, operator, options) -> None:
    ball = key_ball(keyrig)
    action = ball.animation_data.action
    other = key_ball(keyrig, "Other")
    other_action = other.animation_data.action
    # Blender's own way to put both objects' animation into one action: one slot each.
    other.animation_data.action = action
    slot = action.slots.new(id_type="OBJECT", name="Other")
    other.animation_data.action_slot = slot
    channelbag = action.layers[0].strips[0].channelbag(slot, ensure=True)
    for fcurve in keyrig.anim_data.action_fcurves(other_action, other_action.slots[0]):
        copy = channelbag.fcurves.new(fcurve.data_path, index=fcurve.array_index)
        copy.keyframe_points.add(len(fcurve.keyframe_points))
        copy.keyframe_points.foreach_set("co", keyrig.anim_data.read_keys(fcurve).co.astype(np.float32).ravel())
        copy.update()
    untouched = snapshot(keyrig, other)
    assert untouched and set(bpy.context.selected_objects) == {other}
    other.select_set(False)
    ball.select_set(True)
    assert run(operator, scope="OBJECTS", **options)[0] == {"FINISHED"}
    assert snapshot(keyrig, other) == untouched


# --- 16. Sub-frames and very large frames ------------------------------------------------------


def test_item_16_keys_at_a_million_frames_round_trip_within_float32_spacing(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    frames = 1_000_000.0 + np.array([0.0, 3.0, 4.5, 10.0, 11.0, 19.0])
    for fcurve in curves_of(keyrig, ball).values():
        fcurve.keyframe_points.foreach_set("co", np.column_stack((frames, HEIGHTS)).astype(np.float32).ravel())
        fcurve.update()
    for factor in (1.25, 0.8):
        assert run("retime_scale", factor=factor, pivot=1_000_000.0, scope="OBJECTS")[0] == {"FINISHED"}
    spacing = float(np.spacing(np.float32(frames[-1] * 1.25)))  # 1/16 frame: float32 below 2^20
    for fcurve in curves_of(keyrig, ball).values():
        back = keyrig.anim_data.read_keys(fcurve).co[:, 0]
        assert len(back) == len(frames) and np.all(np.diff(back) > 0)
        np.testing.assert_allclose(back, frames, rtol=0, atol=spacing)


# --- 18. Keys crossing after a retime -----------------------------------------------------------


def test_item_18_selected_keys_may_not_pass_unselected_ones(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        for index, point in enumerate(fcurve.keyframe_points):
            point.select_control_point = index in (1, 2)
    before = snapshot(keyrig, ball)
    with bpy.context.temp_override(**graph_editor()):
        # Frames 4 and 5.5 scaled by 4 about 1 land on 13 and 19, past the unselected key at 11.
        result, message = run("retime_scale", factor=4.0, pivot=1.0)
    assert result == {"CANCELLED"} and message.startswith("location[") and message.endswith("nothing was changed")
    assert snapshot(keyrig, ball) == before


# --- 19. Preview range and frame rate -----------------------------------------------------------


def test_item_19_whole_scene_scales_the_preview_range_in_frames(keyrig, scene, run) -> None:
    key_ball(keyrig)
    scene.frame_start, scene.frame_end = 1, 100
    scene.use_preview_range = True
    scene.frame_preview_start, scene.frame_preview_end = 20, 60
    scene.render.fps, scene.render.fps_base = 25, 1.0
    assert run("retime_scale", factor=2.0, pivot=1.0, scope="SCENE")[0] == {"FINISHED"}
    # Math to illustrate: frame f goes to 1 + 2 (f − 1); a scale works in frames, the rate stays.
    assert (scene.frame_start, scene.frame_end) == (1, 199)
    assert (scene.frame_preview_start, scene.frame_preview_end) == (39, 119)
    assert (scene.render.fps, scene.render.fps_base) == (25, 1.0)


# --- 20. 100k keys ------------------------------------------------------------------------------


def test_item_20_a_hundred_thousand_keys_within_two_seconds(keyrig, scene, run) -> None:
    ball = bpy.data.objects.new("Busy", None)
    scene.collection.objects.link(ball)
    ball.select_set(True)
    frames = np.arange(25_000, dtype=float)
    rng = np.random.default_rng(20)
    for index in range(4):
        keyrig.anim_data.insert_keys(ball, "scale" if index == 3 else "location", index % 3, frames,
                                     rng.normal(size=len(frames)))
    for operator, options in (("interpolate", dict(mode="NATURAL")), ("retime_scale", dict(factor=1.25, pivot=0.0)),
                              ("retime_pins", dict(PIN_OPTIONS, measure=False))):
        start = time.perf_counter()
        result, message = run(operator, scope="OBJECTS", **options)
        elapsed = time.perf_counter() - start
        assert result == {"FINISHED"} and "100000 keys on 4 F-curves" in message, message
        assert elapsed < 2.0, f"{operator}: {elapsed:.2f} s for 100,000 keys"


# --- 22. Redo of a retime ----------------------------------------------------------------------


@pytest.mark.parametrize("operator, first, second", [
    ("retime_scale", dict(factor=2.0, pivot=1.0), dict(factor=0.75, pivot=5.0)),
    ("retime_pins", PIN_OPTIONS,
     dict(pins=[{"name": "", "old": 1.0, "new": 3.0}, {"name": "", "old": 20.0, "new": 25.0}])),
], ids=["scale", "pins"])
def test_item_22_retime_redo_with_other_options_equals_a_fresh_run(keyrig, scene, run, operator, first, second) -> None:
    key_ball(keyrig)
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before retime")
    assert run(operator, scope="OBJECTS", **first)[0] == {"FINISHED"}
    # The redo panel: undo the last run, execute again with the changed options.
    bpy.ops.ed.undo()
    assert run(operator, scope="OBJECTS", **second)[0] == {"FINISHED"}
    redone = snapshot(keyrig, bpy.data.objects["Ball"])
    bpy.ops.wm.read_homefile(use_empty=True)
    key_ball(keyrig)
    assert run(operator, scope="OBJECTS", **second)[0] == {"FINISHED"}
    assert redone == snapshot(keyrig, bpy.data.objects["Ball"])


# --- 26. File load with the add-on enabled -----------------------------------------------------


def test_item_26_keyrig_stays_enabled_and_works_after_opening_a_file(keyrig, scene, run, tmp_path) -> None:
    key_ball(keyrig)
    scene.keyrig_interpolation.tension = 0.25
    path = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.wm.open_mainfile(filepath=str(path)) == {"FINISHED"}
    assert keyrig.__name__ in bpy.context.preferences.addons
    assert bpy.context.scene.keyrig_interpolation.tension == 0.25
    ball = bpy.data.objects["Ball"]
    ball.select_set(True)
    assert run("interpolate", mode="LINEAR", scope="OBJECTS")[0] == {"FINISHED"}
    assert {point.interpolation for fcurve in curves_of(keyrig, ball).values() for point in fcurve.keyframe_points} \
        == {"LINEAR"}


# --- 29. A read-only install ---------------------------------------------------------------


class _WriteWatch:
    """Records every file-system write Python makes inside ``folder`` while active (an audit hook:
    the tests run as root, for whom a read-only folder is no obstacle)."""

    # Python's audit events for writes (os.unlink raises os.remove, os.replace raises os.rename).
    events = {"open", "os.remove", "os.rename", "os.mkdir", "os.rmdir", "os.chmod", "os.truncate",
              "shutil.copyfile", "shutil.rmtree"}
    installed: "_WriteWatch | None" = None

    def __init__(self) -> None:
        self.folder: Path | None = None
        self.writes: list[tuple[str, str]] = []

    def __call__(self, event: str, arguments: tuple) -> None:
        if self.folder is None or event not in self.events or not arguments:
            return
        if event == "open":
            path, mode = arguments[0], arguments[1] if len(arguments) > 1 else "r"
            if not isinstance(mode, str) or not set(mode) & set("wax+"):
                flags = arguments[2] if len(arguments) > 2 else 0
                if not isinstance(flags, int) or not flags & 0o3:  # O_WRONLY | O_RDWR
                    return
        else:
            path = arguments[0]
        if isinstance(path, (str, bytes, Path)) and Path(str(path)).resolve().is_relative_to(self.folder):
            self.writes.append((event, str(path)))


@pytest.fixture
def writes_into(keyrig):
    if _WriteWatch.installed is None:  # audit hooks cannot be removed: one for the session
        _WriteWatch.installed = _WriteWatch()
        sys.addaudithook(_WriteWatch.installed)
    watch = _WriteWatch.installed
    watch.folder, watch.writes = Path(keyrig.__file__).parent.resolve(), []
    yield watch.writes
    watch.folder = None


def test_item_29_no_tool_writes_into_the_extension_folder(keyrig, scene, run, writes_into) -> None:
    ball = key_ball(keyrig)
    assert run("interpolate", mode="NATURAL", scope="OBJECTS")[0] == {"FINISHED"}
    assert run("retime_fps", fps_from=24, fps_to=30, scope="SCENE")[0] == {"FINISHED"}
    assert run("interpolate", preset="Snappy", scope="OBJECTS")[0] == {"FINISHED"}
    for family in ("interpolation", "retime", "ffd"):
        assert bpy.ops.keyrig.preset_add(family=family, name="Read Only Check") == {"FINISHED"}
        assert bpy.ops.keyrig.preset_apply(family=family, name="Read Only Check") == {"FINISHED"}
        assert bpy.ops.keyrig.preset_remove(family=family, name="Read Only Check") == {"FINISHED"}
    ball.select_set(False)
    mesh_object("Blob", cloud())
    for operator in ("ffd_add", "ffd_set_resolution", "ffd_bake_shape_key"):
        assert run(operator, target="Blob")[0] == {"FINISHED"}, operator
    assert writes_into == []
    # And the watch does see writes there: it would have caught one.
    with open(Path(keyrig.__file__).parent / "write-probe", "w", encoding="utf-8") as probe:
        probe.write("")
    (Path(keyrig.__file__).parent / "write-probe").unlink()
    assert [event for event, _ in writes_into] == ["open", "os.remove"]


# --- 30. Every supported Blender: feature detection -----------------------------------------


def test_item_30_the_action_model_is_chosen_by_feature_detection(keyrig) -> None:
    assert keyrig.anim_data.LAYERED_ACTIONS is ("layers" in bpy.types.Action.bl_rna.properties)
    # No behaviour hangs on the running version's number.  Its file version (bpy.app.version_file)
    # is data: the batch CLI compares a file's with it to refuse files from a newer Blender.
    version_number = re.compile(r"bpy\.app\.version(?!_file\b|_string\b)")
    for source in Path(keyrig.__file__).parent.rglob("*.py"):
        assert not version_number.search(source.read_text(encoding="utf-8")), source.name


# --- 32. Library overrides and the add-on's properties --------------------------------------


def test_item_32_keyrig_properties_live_on_the_scene_and_are_overridable(keyrig) -> None:
    ids = [getattr(bpy.types, name) for name in dir(bpy.types)
           if isinstance(getattr(bpy.types, name), type) and issubclass(getattr(bpy.types, name), bpy.types.ID)]
    owners = {cls.__name__ for cls in ids for name in cls.bl_rna.properties.keys() if name.startswith("keyrig")}
    assert owners == {"Scene"}
    settings = [prop for name, prop in bpy.types.Scene.bl_rna.properties.items() if name.startswith("keyrig")]
    assert {prop.identifier for prop in settings} == {"keyrig_interpolation", "keyrig_retime", "keyrig_ffd", "keyrig_trail"}
    assert all(prop.is_overridable for prop in settings)


# --- 33. Edit Mode for every FFD operator -------------------------------------------------------


@pytest.mark.parametrize("operator", ["ffd_apply", "ffd_bake_shape_key"])
def test_item_33_baking_refuses_an_object_in_edit_mode(keyrig, scene, run, operator) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage_of(keyrig, obj).select_set(False)
    bpy.context.view_layer.objects.active = obj
    before = original(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        result, message = run(operator, target="Blob")
        assert result == {"CANCELLED"} and "'Blob' is in Edit Mode" in message, message
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
    np.testing.assert_array_equal(original(obj), before)
    assert obj.modifiers and obj.data.shape_keys is None and len(cage_of(keyrig, obj).data.vertices) == 27


def test_item_33_a_new_resolution_for_a_cage_in_edit_mode_survives_leaving_it(keyrig, scene, run) -> None:
    with editing_a_moved_cage(keyrig, run, seed=33) as (obj, shown):
        result, message = run("ffd_set_resolution", resolution=(4, 4, 4), target="Blob")
    cage = cage_of(keyrig, bpy.data.objects["Blob"])
    if result == {"CANCELLED"}:
        assert "Edit Mode" in message and len(cage.data.vertices) == 27
    else:
        # Leaving Edit Mode writes the edit mesh back: the elevated cage must be what it wrote.
        assert len(cage.data.vertices) == 64, message
    np.testing.assert_allclose(evaluated(obj), shown, rtol=0, atol=1e-5)


# --- 37. Mirrored (negative) scale --------------------------------------------------------------


def test_item_37_a_rotated_mirrored_object_deforms_as_the_reference_and_by_hand(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    obj.rotation_euler = (0.3, 0.9, -0.4)
    obj.scale = (-1.0, 2.0, 0.5)
    bpy.context.view_layer.update()
    degrees = (2, 1, 3)
    assert run("ffd_add", resolution=[degree + 1 for degree in degrees], orientation="WORLD")[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.rotation_euler = (0.0, 0.0, 0.5)
    cage.scale = (1.0, -1.0, 1.0)
    bpy.context.view_layer.update()
    rest = original(cage)
    offset = np.array([0.2, -0.1, 0.3])
    cage.data.vertices.foreach_set("co", (rest + offset).astype(np.float32).ravel())
    cage.data.update()
    linear = np.array(cage.matrix_local)[:3, :3]
    size = box_size(keyrig, obj, degrees, "BERNSTEIN")
    # By hand: every control point moved by d in the cage's space, which the cage's matrix A (it
    # mirrors and turns) takes to A·d in the object's; partition of unity moves every vertex, in
    # the box or clamped to it, by A·d.
    expected = original(obj) + offset @ linear.T
    np.testing.assert_allclose(evaluated(obj), expected, rtol=0, atol=1e-5 * size)
    moved = rest + np.random.default_rng(37).normal(0, 0.1, rest.shape)
    cage.data.vertices.foreach_set("co", moved.astype(np.float32).ravel())
    cage.data.update()
    error = np.abs(evaluated(obj) - reference(keyrig, obj, degrees, "BERNSTEIN", original(cage))).max()
    assert error <= 1e-5 * size


# --- 40. A one-vertex mesh ----------------------------------------------------------------------


def test_item_40_a_one_vertex_mesh_gets_a_finite_identity_cage(keyrig, scene, run) -> None:
    obj = mesh_object("Dot", np.array([[0.5, -0.25, 2.0]]))
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = original(cage_of(keyrig, obj))
    assert np.isfinite(cage).all() and np.ptp(cage, axis=0).min() > 0
    np.testing.assert_allclose(evaluated(obj), [[0.5, -0.25, 2.0]], rtol=0, atol=1e-6)
    cage_object = cage_of(keyrig, obj)
    cage_object.data.vertices.foreach_set("co", (cage + 0.1).astype(np.float32).ravel())
    cage_object.data.update()
    np.testing.assert_allclose(evaluated(obj), [[0.6, -0.15, 2.1]], rtol=0, atol=1e-5)
    assert run("ffd_apply", target="Dot")[0] == {"FINISHED"}
    assert np.isfinite(original(obj)).all()
