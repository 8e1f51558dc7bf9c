"""The Trail panel of the KeyRig tab (3D Viewport): show the motion trails, their range, ticks and
speed colours, and start Edit Trail."""

from __future__ import annotations

import textwrap

import bpy

from . import sidebar, trail_overlay
from .core import trail
from .trail_operators import KEYRIG_OT_trail_edit


class KEYRIG_PT_view_3d_trail(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "Trail"
    bl_parent_id = sidebar.KEYRIG_PT_view_3d.__name__

    def draw_header(self, context: bpy.types.Context) -> None:
        self.layout.prop(context.scene.keyrig_trail, "show", text="")

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        settings = context.scene.keyrig_trail
        column = layout.column(align=True)
        column.use_property_split = True
        column.active = settings.show
        column.prop(settings, "before", text="Frames Before")
        column.prop(settings, "after", text="After")
        _, _, note = trail.clamped_range(context.scene.frame_current, settings.before, settings.after)
        if note:
            lines = layout.column(align=True)
            for index, line in enumerate(textwrap.wrap(note[0].upper() + note[1:] + ".", 34)):
                lines.label(text=line, icon="INFO" if index == 0 else "BLANK1")
        column = layout.column(heading="Show")
        column.use_property_split = True
        column.active = settings.show
        column.prop(settings, "ticks")
        column.prop(settings, "speed")
        if settings.show:
            shown = [item for item in trail_overlay.cached() if item.stepped]
            for item in shown[:3]:
                layout.label(text=f"{item.name}{' ▸ ' + item.bone if item.bone else ''}: stepped, {item.stepped}",
                             icon="INFO")
        layout.operator(KEYRIG_OT_trail_edit.bl_idname, icon="CURVE_PATH")


CLASSES = (KEYRIG_PT_view_3d_trail,)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
