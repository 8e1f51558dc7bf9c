"""KeyRig's default shortcuts, in Blender's add-on key map (Preferences ▸ Keymap lists them under
each editor, where they can be changed or turned off); added on register, removed on unregister.

    Graph Editor, Dope Sheet    Shift+Ctrl+T    the KeyRig Interpolation menu
                                Shift+Ctrl+R    the KeyRig Retime menu
    3D Viewport                 Shift+Ctrl+T    show or hide the motion trails
                                Shift+Ctrl+E    Edit Trail (drag a trail's key point)

Neither combination is taken in those editors by Blender's default key map (checked by the tests).
"""

from __future__ import annotations

import bpy

from .interpolate_ui import KEYRIG_MT_interpolate
from .retime_ui import KEYRIG_MT_retime
from .trail_operators import KEYRIG_OT_trail_edit

#: (key map name, its space type): the animation editors the shortcuts work in.
EDITORS = (("Graph Editor", "GRAPH_EDITOR"), ("Dopesheet", "DOPESHEET_EDITOR"))
#: (key, the menu it opens): each pressed with Shift and Ctrl.
SHORTCUTS = (("T", KEYRIG_MT_interpolate.bl_idname), ("R", KEYRIG_MT_retime.bl_idname))
#: The 3D Viewport's: (key, operator, its properties), each pressed with Shift and Ctrl.
VIEW_3D_SHORTCUTS = (("T", "wm.context_toggle", {"data_path": "scene.keyrig_trail.show"}),
                     ("E", KEYRIG_OT_trail_edit.bl_idname, {}))

#: Shortcuts only: no classes of this module's own.
CLASSES: tuple[type, ...] = ()

# What register() added, for unregister() to remove.
_added: list[tuple[bpy.types.KeyMap, bpy.types.KeyMapItem]] = []


def register() -> None:
    keyconfig = bpy.context.window_manager.keyconfigs.addon
    if keyconfig is None:  # Blender without a window manager's key configurations
        return
    for name, space_type in EDITORS:
        keymap = keyconfig.keymaps.new(name=name, space_type=space_type)
        for key, menu in SHORTCUTS:
            item = keymap.keymap_items.new("wm.call_menu", key, "PRESS", ctrl=True, shift=True)
            item.properties.name = menu
            _added.append((keymap, item))
    keymap = keyconfig.keymaps.new(name="3D View", space_type="VIEW_3D")
    for key, operator, properties in VIEW_3D_SHORTCUTS:
        item = keymap.keymap_items.new(operator, key, "PRESS", ctrl=True, shift=True)
        for name, value in properties.items():
            setattr(item.properties, name, value)
        _added.append((keymap, item))


def unregister() -> None:
    for keymap, item in reversed(_added):
        keymap.keymap_items.remove(item)
    _added.clear()
