"""The Interpolate panel of the KeyRig tab (Graph Editor and Dope Sheet) and its settings.

One button per interpolator applies it to the selected keys with the options kept in the
scene's ``keyrig_interpolation`` settings; each family's options sit in a closed sub-panel, and
interpolation presets set them from the panel's header.
The Graph Editor also shows the continuity of the active F-curve's joins.
"""

from __future__ import annotations

import bpy
import numpy as np

from . import anim_data, preset_library, rotation_keys, sidebar
from .core import basis, joins
from .interpolate import (
    MODES, OPTION_NAMES, PRESETS, InterpolationProperties, KEYRIG_OT_interpolate, draw_options, mode_label,
)

# Modes whose options get a sub-panel, in button order.
_OPTION_PANELS = ("CATMULL_ROM", "NATURAL", "STEPPED", "EASE", "TANGENT", "TCB")
_JOINS_LISTED = 8


class KEYRIG_PG_interpolation(InterpolationProperties, bpy.types.PropertyGroup):
    """The Interpolate panel's options, passed to keyrig.interpolate by its buttons."""


def _settings(context: bpy.types.Context) -> KEYRIG_PG_interpolation:
    return context.scene.keyrig_interpolation


class _InterpolatePanel:
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "Interpolate"

    def draw_header_preset(self, context: bpy.types.Context) -> None:
        preset_library.draw_presets(self.layout, PRESETS)

    def draw(self, context: bpy.types.Context) -> None:
        _draw_mode_buttons(self.layout.grid_flow(row_major=True, columns=2, even_columns=True, align=True),
                           _settings(context))
        # Rotation keys that take the short way, every key's rotation unchanged.
        column = self.layout.column(align=True)
        column.operator(rotation_keys.KEYRIG_OT_quaternion_continuity.bl_idname, icon="ORIENTATION_GIMBAL")
        column.operator(rotation_keys.KEYRIG_OT_euler_continuity.bl_idname, icon="DRIVER_ROTATIONAL_DIFFERENCE")


def _draw_mode_buttons(layout: bpy.types.UILayout, settings: KEYRIG_PG_interpolation) -> None:
    """A button per interpolator, with the options of the panel's settings."""
    for identifier, label, description, icon in MODES:
        button = layout.operator(KEYRIG_OT_interpolate.bl_idname, text=label, icon=icon)
        for name in OPTION_NAMES:
            setattr(button, name, getattr(settings, name))
        button.mode = identifier


class KEYRIG_MT_interpolate(bpy.types.Menu):
    """The interpolators with the Interpolate panel's options (Shift+Ctrl+T in the animation editors)"""

    bl_idname = "KEYRIG_MT_interpolate"
    bl_label = "KeyRig Interpolation"

    def draw(self, context: bpy.types.Context) -> None:
        _draw_mode_buttons(self.layout, _settings(context))


class _OptionsPanel:
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_options = {"DEFAULT_CLOSED"}
    mode = ""

    def draw(self, context: bpy.types.Context) -> None:
        draw_options(self.layout, _settings(context), self.mode)


class _ContinuityPanel:
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "Continuity"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        fcurve = context.active_editable_fcurve
        if fcurve is None or len(fcurve.keyframe_points) < 3:
            layout.label(text="Make an F-curve with 3 or more keys active", icon="INFO")
            return
        frames, table = _join_table(fcurve)
        names = ("c0", "c1", "c2", "g1", "g2")
        classes = np.column_stack([table[name] for name in names])
        # Each join's five flags as one number, counted at once.
        codes = classes[table["classified"]] @ (1 << np.arange(len(names)))
        counts: dict[str, int] = {}
        for code in np.flatnonzero(np.bincount(codes, minlength=1 << len(names))).tolist():
            flags = [bool(code >> bit & 1) for bit in range(len(names))]
            text = str(basis.Continuity(*flags))
            counts[text] = counts.get(text, 0) + int(np.count_nonzero(codes == code))
        unclassified = int(np.count_nonzero(~table["classified"]))
        if unclassified:
            counts["not polynomial"] = unclassified
        column = layout.column(align=True)
        column.label(text=f"{fcurve.data_path}[{fcurve.array_index}]: {len(frames)} joins")
        for text, number in sorted(counts.items()):
            column.label(text=f"{text}: {number}")
        rough = np.flatnonzero(~table["c2"])
        if len(rough):
            box = layout.box().column(align=True)
            box.label(text="Joins below C2:")
            for join in rough[:_JOINS_LISTED].tolist():
                text = str(basis.Continuity(*map(bool, classes[join]))) if table["classified"][join] else "not polynomial"
                box.label(text=f"frame {frames[join]:g}: {text}")
            if len(rough) > _JOINS_LISTED:
                box.label(text=f"... and {len(rough) - _JOINS_LISTED} more")
        siblings = getattr(context, "visible_fcurves", None) or []
        path = _path_table(fcurve, siblings)
        if path is not None:
            frames, classes = path
            box = layout.box().column(align=True)
            box.label(text=f"{fcurve.data_path} as a 3D path: {len(classes)} joins")
            for name in ("c1", "g1"):
                count = sum(bool(join and getattr(join, name)) for join in classes)
                meaning = "velocity" if name == "c1" else "direction"
                box.label(text=f"{name.upper()} ({meaning}): {count} of {len(classes)}")
            kinks = [(frame, join) for frame, join in zip(frames, classes) if not (join and join.c1)]
            for frame, join in kinks[:_JOINS_LISTED]:
                box.label(text=f"frame {frame:g}: {join if join else 'not polynomial'}")
            if len(kinks) > _JOINS_LISTED:
                box.label(text=f"... and {len(kinks) - _JOINS_LISTED} more")


def continuity_of(fcurve: bpy.types.FCurve) -> list:
    """``basis.Continuity`` (or None) at each interior key of ``fcurve``: the public read-out."""
    keys = anim_data.read_keys(fcurve)
    return joins.join_continuity(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)


def location_group(fcurve: bpy.types.FCurve, fcurves) -> list[bpy.types.FCurve] | None:
    """The x, y and z F-curves of the location group ``fcurve`` is a channel of, found among
    ``fcurves`` (its action's, or an editor's visible ones), or None when it is not a location
    channel or its group is not whole."""
    groups = anim_data.channel_groups([fcurve], "location")
    if not groups:
        return None
    group = anim_data.channel_groups([each for each in fcurves if each.id_data == fcurve.id_data
                                      and each.data_path == fcurve.data_path], "location")
    return None if not group or group[0].missing() else list(group[0].fcurves)


def path_continuity_of(fcurve: bpy.types.FCurve, fcurves) -> list | None:
    """``basis.Continuity`` (or None) at each interior key of the 3D path ``fcurve``'s location
    group makes (its siblings found among ``fcurves``): C1 where the velocity is continuous, G1
    where the direction is.  None when it has no whole group keyed on shared frames."""
    table = _path_table(fcurve, fcurves)
    return None if table is None else table[1]


_last_path: dict[str, object] = {"signature": b"", "result": None}


def _path_table(fcurve: bpy.types.FCurve, fcurves) -> tuple | None:
    """(the interior keys' frames, path_continuity_of) for the panel, recomputed only when the
    group's keys changed."""
    channels = location_group(fcurve, fcurves)
    if channels is None:
        return None
    shapes = [anim_data.read_shape(channel) for channel in channels]
    signature = b"".join(array.tobytes() for shape in shapes for array in shape)
    if signature != _last_path["signature"]:
        try:
            result = (shapes[0][0][1:-1, 0], joins.path_continuity(shapes))
        except ValueError:
            result = None
        _last_path.update(signature=signature, result=result)
    return _last_path["result"]


# The panel redraws often: keep the last table, keyed on the key data itself (not on Blender
# references, which undo invalidates).
_last_table: dict[str, object] = {"signature": b"", "frames": None, "table": None}


def _join_table(fcurve: bpy.types.FCurve) -> tuple:
    """(the interior keys' frames, joins.join_table) of ``fcurve``, recomputed only when its keys
    changed; reads the four arrays the joins depend on."""
    shape = anim_data.read_shape(fcurve)
    signature = b"".join(array.tobytes() for array in shape)
    if signature != _last_table["signature"]:
        _last_table.update(signature=signature, frames=shape[0][1:-1, 0], table=joins.join_table(*shape))
    return _last_table["frames"], _last_table["table"]


def _panel_classes() -> tuple[type, ...]:
    classes: list[type] = []
    for space, root in (("GRAPH_EDITOR", sidebar.KEYRIG_PT_graph_editor), ("DOPESHEET_EDITOR", sidebar.KEYRIG_PT_dope_sheet)):
        editor = "graph" if space == "GRAPH_EDITOR" else "dope_sheet"
        main = type(f"KEYRIG_PT_{editor}_interpolate", (_InterpolatePanel, bpy.types.Panel),
                    {"bl_space_type": space, "bl_parent_id": root.__name__})
        classes.append(main)
        for mode in _OPTION_PANELS:
            label = mode_label(mode)
            classes.append(type(
                f"KEYRIG_PT_{editor}_{mode.lower()}_options", (_OptionsPanel, bpy.types.Panel),
                {"bl_space_type": space, "bl_parent_id": main.__name__, "bl_label": f"{label} Options", "mode": mode},
            ))
    classes.append(type("KEYRIG_PT_graph_continuity", (_ContinuityPanel, bpy.types.Panel),
                        {"bl_space_type": "GRAPH_EDITOR", "bl_parent_id": sidebar.KEYRIG_PT_graph_editor.__name__}))
    return tuple(classes)


CLASSES = (KEYRIG_PG_interpolation, preset_library.menu(PRESETS), KEYRIG_MT_interpolate, *_panel_classes())


register, unregister = sidebar.panel_module_registrar(CLASSES, "keyrig_interpolation", KEYRIG_PG_interpolation, "KeyRig Interpolation")
