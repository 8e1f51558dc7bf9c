"""The Retime panel: real names for frame-rate presets, the pin list, and the duration read-out."""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import numpy as np
import pytest

from recording_layout import RecordingLayout, menu_entry


def _draw(keyrig, space: str) -> RecordingLayout:
    (panel,) = [cls for cls in keyrig.retime_ui.CLASSES if getattr(cls, "bl_space_type", None) == space]
    layout = RecordingLayout()
    panel.draw(SimpleNamespace(layout=layout), bpy.context)
    return layout


def _rna_properties(idname: str):
    module, name = idname.split(".")
    return getattr(getattr(bpy.ops, module), name).get_rna_type().properties


@pytest.mark.parametrize("space", ["GRAPH_EDITOR", "DOPESHEET_EDITOR"])
def test_every_button_passes_real_operator_properties(keyrig, scene, space) -> None:
    settings = scene.keyrig_retime
    for old, new in ((1.0, 1.0), (12.0, 18.0)):
        pin = settings.pins.add()
        pin.old, pin.new = old, new
    layout = _draw(keyrig, space)
    buttons = layout.calls["operator"]
    for idname, text, icon, button in buttons:
        properties = _rna_properties(idname)
        assert set(vars(button)) <= set(properties.keys()), (idname, vars(button))
    # One button per shipped frame-rate preset, named and applied by the preset.
    presets = [(text, button.preset) for idname, text, _, button in buttons
               if idname == "keyrig.retime_fps" and "preset" in vars(button)]
    assert [text for text, _ in presets] == keyrig.retime_ui.fps_presets()
    assert all(text == preset for text, preset in presets) and "Film 24 to NTSC 29.97" in dict(presets)
    (pins_button,) = [button for idname, _, _, button in buttons if idname == "keyrig.retime_pins"]
    assert [(pin.old, pin.new) for pin in pins_button.pins] == [(1.0, 1.0), (12.0, 18.0)]
    assert layout.calls["template_list"] == [("KEYRIG_UL_retime_pins", settings, "pins", settings, "active_pin")]
    for data, name in layout.calls["prop"]:
        assert name in data.bl_rna.properties and data.bl_rna.properties[name].description, name


def test_duration_read_out_follows_the_settings(keyrig, scene) -> None:
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = 1, 240
    settings = scene.keyrig_retime
    settings.factor, settings.pivot = 1.5, 1.0
    settings.fps_from, settings.fps_to = 24.0, 30.0
    labels = _draw(keyrig, "GRAPH_EDITOR").calls["label"]
    # Before and after on two lines, each short enough for the default sidebar width.
    scale = labels.index("→ 1–360: 360 frames, 15.00 s")
    assert labels[scale - 1] == "1–240: 240 frames, 10.00 s"
    # Frame 1 at 24 fps is 1.25 at 30 fps, which rounds back to frame 1.
    fps = labels.index("→ 1–300: 300 frames, 10.00 s")
    assert labels[fps - 1] == "1–240: 240 frames, 10.00 s"
    assert labels[-1] == "Pin each frame to move with +"
    for old, new in ((1.0, 1.0), (240.0, 300.0)):
        pin = settings.pins.add()
        pin.old, pin.new = old, new
    assert _draw(keyrig, "GRAPH_EDITOR").calls["label"][-2:] == ["1–240: 240 frames, 10.00 s",
                                                                 "→ 1–300: 300 frames, 12.50 s"]


def test_from_follows_the_scene_rate_until_a_rate_is_typed(keyrig, scene) -> None:
    settings = scene.keyrig_retime
    scene.render.fps, scene.render.fps_base = 30, 1.0
    assert settings.fps_from_scene and settings.fps_from == 30.0
    # NTSC: 30000/1001.
    scene.render.fps_base = 1.001
    assert settings.fps_from == pytest.approx(29.97003, abs=1e-5)
    settings.fps_from = 24.0
    assert not settings.fps_from_scene
    scene.render.fps, scene.render.fps_base = 60, 1.0
    assert settings.fps_from == 24.0
    settings.fps_from_scene = True
    assert settings.fps_from == 60.0
    # The panel's Convert button and its read-out use the rate shown.
    scene.frame_start, scene.frame_end = 1, 120
    layout = _draw(keyrig, "DOPESHEET_EDITOR")
    (convert,) = [button for _, text, _, button in layout.calls["operator"] if text == "Convert"]
    assert convert.fps_from == 60.0
    assert "1–120: 120 frames, 2.00 s" in layout.calls["label"]
    assert (settings, "fps_from_scene") in layout.calls["prop"]


def test_after_a_whole_scene_conversion_from_shows_the_new_rate(keyrig, scene) -> None:
    scene.render.fps, scene.render.fps_base = 24, 1.0
    cube = bpy.data.objects.new("Cube", None)
    scene.collection.objects.link(cube)
    for frame in (1, 25, 49):
        cube.keyframe_insert("location", index=0, frame=frame)
    assert bpy.ops.keyrig.retime_fps(fps_from=scene.keyrig_retime.fps_from, fps_to=25.0, scope="SCENE") == {"FINISHED"}
    assert (scene.render.fps, scene.keyrig_retime.fps_from) == (25, 25.0)


def test_pins_are_added_and_removed_with_undo(keyrig, scene) -> None:
    scene.frame_current = 17
    assert bpy.ops.keyrig.retime_pin_add() == {"FINISHED"}
    settings = bpy.context.scene.keyrig_retime
    assert [(pin.old, pin.new) for pin in settings.pins] == [(17.0, 17.0)]
    assert bpy.ops.keyrig.retime_pin_remove() == {"FINISHED"}
    assert len(settings.pins) == 0
    assert not bpy.ops.keyrig.retime_pin_remove.poll()


def test_a_new_pin_keeps_the_timing_and_the_frame_order_and_is_never_a_repeat(keyrig, scene) -> None:
    settings = scene.keyrig_retime
    pins = lambda: [(pin.old, pin.new) for pin in settings.pins]  # noqa: E731
    for frame in (1, 50):
        scene.frame_current = frame
        assert bpy.ops.keyrig.retime_pin_add() == {"FINISHED"}
    settings.pins[1].new = 60.0
    timing_before = keyrig.core.timing.PinMap(pins())
    scene.frame_current = 20
    assert bpy.ops.keyrig.retime_pin_add() == {"FINISHED"}
    # Between the pins, in order and active, where the timing already took frame 20.
    assert [old for old, _ in pins()] == [1.0, 20.0, 50.0] and settings.active_pin == 1
    assert settings.pins[1].new == pytest.approx(float(timing_before(np.array([20.0]))[0]), abs=1e-5)
    assert settings.pins[1].new > 20.0
    # + on a frame that has a pin already: refused, nothing added, that pin made active.
    scene.frame_current = 50
    assert bpy.ops.keyrig.retime_pin_add() == {"CANCELLED"}
    assert [old for old, _ in pins()] == [1.0, 20.0, 50.0] and settings.active_pin == 2
    keyrig.core.timing.PinMap(pins())  # still a valid list


def test_pins_that_cannot_be_used_draw_no_error_text(keyrig, scene) -> None:
    settings = scene.keyrig_retime
    for old, new in ((1.0, 1.0), (1.0, 1.0)):
        pin = settings.pins.add()
        pin.old, pin.new = old, new
    labels = _draw(keyrig, "GRAPH_EDITOR").calls["label"]
    assert not any("pins" in label for label in labels), labels
    scene.frame_current = 1
    with pytest.raises(RuntimeError, match="pins must be strictly increasing"):
        bpy.ops.keyrig.retime_pins(pins=[dict(name="", old=1, new=1), dict(name="", old=1, new=1)])


def test_key_menus_offer_the_retime_commands(keyrig, scene) -> None:
    for menu in keyrig.retime_ui.KEY_MENUS:
        entry = menu_entry(menu, keyrig.retime_ui)
        layout = RecordingLayout()
        entry(SimpleNamespace(layout=layout), bpy.context)
        assert layout.calls["menu"] == ["KEYRIG_MT_retime"] and hasattr(bpy.types, "KEYRIG_MT_retime")
    layout = RecordingLayout()
    bpy.types.KEYRIG_MT_retime.draw(SimpleNamespace(layout=layout), bpy.context)
    buttons = layout.calls["operator"]
    assert [text for _, text, _, _ in buttons][0] == "Scale Timing"
    assert [text for _, text, _, _ in buttons[1:]] == keyrig.retime_ui.fps_presets()
    for idname, text, _, button in buttons[1:]:
        assert idname == "keyrig.retime_fps" and vars(button) == {"preset": text}


def _redo_panel(operator_type: type, **values) -> RecordingLayout:
    """What the redo panel of a retime operator draws for these property values."""
    operator = SimpleNamespace(layout=RecordingLayout(), **{"scope": "AUTO", **values})
    operator.draw_own = lambda layout: operator_type.draw_own(operator, layout)
    operator_type.draw(operator, bpy.context)
    return operator.layout


@pytest.mark.parametrize("scope", ["AUTO", "SCENE"])
def test_retime_redo_panels_show_exclude_only_for_the_whole_scene(keyrig, scene, scope) -> None:
    retime = keyrig.retime
    layouts = {
        retime.KEYRIG_OT_retime_scale: ["factor", "pivot"],
        retime.KEYRIG_OT_retime_fps: ["fps_from", "fps_to", "pivot_from"],
        retime.KEYRIG_OT_retime_pins: ["ease", "measure"],
    }
    for operator_type, own in layouts.items():
        layout = _redo_panel(operator_type, scope=scope, pins=[], pivot_from="START")
        names = [name for _, name in layout.calls["prop"]]
        assert names == own + ["scope", "subframes"] + (["exclude"] if scope == "SCENE" else []), operator_type
        properties = _rna_properties(operator_type.bl_idname)
        assert all(name in properties for name in names)


def test_the_frame_rate_redo_panel_shows_the_pivot_frame_only_when_it_is_used(keyrig, scene) -> None:
    fps = keyrig.retime.KEYRIG_OT_retime_fps
    for pivot_from, shown in (("START", False), ("FRAME", True)):
        names = [name for _, name in _redo_panel(fps, pivot_from=pivot_from).calls["prop"]]
        assert ("pivot" in names) == shown, pivot_from


def test_the_pins_redo_panel_lets_each_pin_be_edited(keyrig, scene) -> None:
    pins = [SimpleNamespace(old=1.0, new=1.0), SimpleNamespace(old=13.0, new=19.0)]
    layout = _redo_panel(keyrig.retime.KEYRIG_OT_retime_pins, pins=pins)
    edited = [(data, name) for data, name in layout.calls["prop"] if data in pins]
    assert edited == [(pins[0], "old"), (pins[0], "new"), (pins[1], "old"), (pins[1], "new")]
    assert set(keyrig.retime.KEYRIG_PG_retime_pin.bl_rna.properties.keys()) >= {"old", "new"}
