"""KeyRig's default shortcuts: in Blender's add-on key map, free in Blender's own, removed on
unregister, and opening menus whose buttons use the panels' settings."""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import pytest

from recording_layout import RecordingLayout

#: The key maps that are active in the animation editors besides their own.
SHARED_KEYMAPS = ("Window", "Screen", "Frames", "Animation", "Graph Editor Generic", "Dopesheet Generic")


def _ours(keyrig) -> list[tuple[str, str, str]]:
    """(key map, key, menu) of every KeyRig item in the add-on key configuration."""
    found = []
    for keymap in bpy.context.window_manager.keyconfigs.addon.keymaps:
        for item in keymap.keymap_items:
            if item.idname == "wm.call_menu" and item.properties.name.startswith("KEYRIG_"):
                assert item.ctrl and item.shift and not item.alt and item.value == "PRESS"
                found.append((keymap.name, item.type, item.properties.name))
    return sorted(found)


def test_the_animation_editors_get_the_interpolation_and_retime_menus(keyrig, scene) -> None:
    assert _ours(keyrig) == [
        ("Dopesheet", "R", "KEYRIG_MT_retime"), ("Dopesheet", "T", "KEYRIG_MT_interpolate"),
        ("Graph Editor", "R", "KEYRIG_MT_retime"), ("Graph Editor", "T", "KEYRIG_MT_interpolate")]


@pytest.mark.parametrize("editor", ["Graph Editor", "Dopesheet"])
def test_the_shortcuts_take_nothing_from_blenders_own_key_map(keyrig, scene, editor) -> None:
    default = bpy.context.window_manager.keyconfigs.default
    for name in (editor, *SHARED_KEYMAPS):
        keymap = default.keymaps.get(name)
        if keymap is None:
            continue
        for key, _ in keyrig.keymap.SHORTCUTS:
            taken = [item.idname for item in keymap.keymap_items
                     if item.type == key and item.ctrl and item.shift and not item.alt and not item.oskey]
            assert not taken, f"Shift+Ctrl+{key} is {taken} in Blender's {name} key map"


#: The key maps active in the 3D Viewport in Object and Pose Mode besides its own.
VIEW_3D_KEYMAPS = ("3D View", "3D View Generic", "Object Mode", "Pose", "Object Non-modal", "Window", "Screen", "Frames")


def test_the_3d_viewport_gets_the_trail_toggle_and_edit(keyrig, scene) -> None:
    keymap = bpy.context.window_manager.keyconfigs.addon.keymaps["3D View"]
    ours = sorted((item.type, item.idname, item.ctrl, item.shift, item.alt) for item in keymap.keymap_items
                  if item.idname in {"wm.context_toggle", "keyrig.trail_edit"})
    assert ours == [("E", "keyrig.trail_edit", True, True, False), ("T", "wm.context_toggle", True, True, False)]
    toggle = next(item for item in keymap.keymap_items if item.idname == "wm.context_toggle")
    assert toggle.properties.data_path == "scene.keyrig_trail.show"
    default = bpy.context.window_manager.keyconfigs.default
    for name in VIEW_3D_KEYMAPS:
        blender_keymap = default.keymaps.get(name)
        if blender_keymap is None:
            continue
        for key, _, _ in keyrig.keymap.VIEW_3D_SHORTCUTS:
            taken = [item.idname for item in blender_keymap.keymap_items
                     if item.type == key and item.ctrl and item.shift and not item.alt and not item.oskey]
            assert not taken, f"Shift+Ctrl+{key} is {taken} in Blender's {name} key map"


def test_unregister_removes_every_shortcut_and_register_brings_them_back(keyrig, scene) -> None:
    keyrig.keymap.unregister()
    try:
        assert _ours(keyrig) == []
    finally:
        keyrig.keymap.register()
    assert len(_ours(keyrig)) == 4
    assert len(keyrig.keymap._added) == 6


def test_the_interpolation_menu_uses_the_panel_settings(keyrig, scene) -> None:
    scene.keyrig_interpolation.tension = 0.4
    layout = RecordingLayout()
    bpy.types.KEYRIG_MT_interpolate.draw(SimpleNamespace(layout=layout), bpy.context)
    buttons = layout.calls["operator"]
    assert [button.mode for *_, button in buttons] == [mode for mode, *_ in keyrig.interpolate.MODES]
    assert all(idname == "keyrig.interpolate" and button.tension == pytest.approx(0.4) for idname, _, _, button in buttons)
