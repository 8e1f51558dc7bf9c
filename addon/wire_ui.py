"""The Wire panel of the KeyRig tab (3D Viewport), and the Object menu's KeyRig Wire entries.

The panel shows the active object's KeyRig Wire: each wire's curve, its live Radius, Scale and
Rotation, a warning when it cannot drive, and its own Reset and Remove; then the modifier's
Locality and Strength and the buttons for all its wires. When the active object is a wire's curve,
it lists the objects the curve deforms. Below, the button for a new wire.
"""

from __future__ import annotations

import bpy

from . import ffd_ui, node_inputs, sidebar, wire_nodes, wire_rig
from .wire_operators import (
    DRIVERS,
    KEYRIG_OT_wire_add,
    KEYRIG_OT_wire_apply,
    KEYRIG_OT_wire_bake_shape_key,
    KEYRIG_OT_wire_remove,
    KEYRIG_OT_wire_reset,
)


def _button(layout: bpy.types.UILayout, operator: type, obj: bpy.types.Object, wire: int = 0, **options):
    button = layout.operator(operator.bl_idname, **options)
    button.target = obj.name
    button.wire = wire
    return button


def draw_problem(layout: bpy.types.UILayout, binding: wire_rig.Binding, number: int) -> None:
    """A warning for a wire that cannot drive, from what is cheap to see while drawing (a changed
    point count shows when Apply or Reset is asked for)."""
    if binding.curve is None:
        ffd_ui.warning(layout, f"Wire {number} has lost its curve and moves nothing: remove it.")
    elif binding.curve.type not in DRIVERS:
        ffd_ui.warning(layout, f"Wire {number}'s '{binding.curve.name}' is not a curve and moves nothing.")
    elif binding.rest is None:
        ffd_ui.warning(layout, f"Wire {number} has lost its rest shape and moves nothing: Reset rebinds it.")


def _draw_modifier(layout: bpy.types.UILayout, obj: bpy.types.Object, modifier: bpy.types.Modifier) -> None:
    ids = node_inputs.identifiers(modifier.node_group)
    wires = wire_rig.bindings(modifier)
    box = layout.box()
    box.label(text=f"{obj.name}: {len(wires)} wire{'' if len(wires) == 1 else 's'}", icon="MOD_CURVE")
    for number, binding in enumerate(wires, 1):
        column = box.column(align=True)
        row = column.row(align=True)
        name = binding.curve.name if binding.curve is not None else "(no curve)"
        row.label(text=f"{number}. {name}", icon="CURVE_DATA")
        _button(row, KEYRIG_OT_wire_reset, obj, number, text="", icon="LOOP_BACK", emboss=False)
        _button(row, KEYRIG_OT_wire_remove, obj, number, text="", icon="X", emboss=False)
        draw_problem(column, binding, number)
        settings = column.column(align=True)
        settings.use_property_split = True
        for input_name in ("Radius", "Scale", "Rotation"):
            node_inputs.draw(settings, modifier, ids[wire_nodes.wire_input(input_name, number)], text=input_name)
    column = box.column()
    column.use_property_split = True
    if wire_nodes.LOCALITY in ids:
        node_inputs.draw(column, modifier, ids[wire_nodes.LOCALITY], text="Locality")
    node_inputs.draw(column, modifier, ids[wire_nodes.STRENGTH], text="Strength", slider=True)
    group = wire_rig.vertex_group(modifier)
    split = column.split(factor=0.4)
    name = split.row()
    name.alignment = "RIGHT"
    name.label(text="Vertex Group")
    split.label(text=group or "All Vertices", icon="GROUP_VERTEX")
    row = box.row(align=True)
    _button(row, KEYRIG_OT_wire_reset, obj, text="Reset All" if len(wires) > 1 else "Reset", icon="LOOP_BACK")
    _button(row, KEYRIG_OT_wire_remove, obj, text="Remove All" if len(wires) > 1 else "Remove", icon="X")
    row = box.row(align=True)
    _button(row, KEYRIG_OT_wire_apply, obj, text="Apply", icon="CHECKMARK")
    _button(row, KEYRIG_OT_wire_bake_shape_key, obj, text="Bake Key", icon="SHAPEKEY_DATA")


def _draw_curve(layout: bpy.types.UILayout, curve: bpy.types.Object) -> None:
    driven = wire_rig.wires_of_curve(curve)
    if not driven:
        return
    box = layout.box()
    box.label(text=f"{curve.name} is a wire of", icon="MOD_CURVE")
    column = box.column(align=True)
    for obj, modifier, number in driven:
        column.label(text=f"{obj.name} (wire {number} of {modifier.name})", icon="OBJECT_DATA")


class KEYRIG_PT_view_3d_wire(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "Wire"
    bl_parent_id = sidebar.KEYRIG_PT_view_3d.__name__

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        obj = context.active_object
        if obj is not None:
            if obj.type in DRIVERS:
                _draw_curve(layout, obj)
            for modifier in wire_rig.wire_modifiers(obj):
                _draw_modifier(layout, obj, modifier)
        box = layout.box()
        box.label(text="New Wire", icon="ADD")
        hint = box.column(align=True)
        hint.label(text="Select the objects to deform,")
        hint.label(text="then the curve (it is active)")
        box.operator(KEYRIG_OT_wire_add.bl_idname, icon="MOD_CURVE")


class KEYRIG_MT_object_wire(bpy.types.Menu):
    """KeyRig's wire commands, in the 3D Viewport's Object menu (and so in F3 search)"""

    bl_idname = "KEYRIG_MT_object_wire"
    bl_label = "KeyRig Wire"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.operator(KEYRIG_OT_wire_add.bl_idname, icon="MOD_CURVE")
        layout.separator()
        for operator in (KEYRIG_OT_wire_reset, KEYRIG_OT_wire_apply, KEYRIG_OT_wire_bake_shape_key,
                         KEYRIG_OT_wire_remove):
            layout.operator(operator.bl_idname)


def _draw_object_menu(self, context: bpy.types.Context) -> None:
    self.layout.menu(KEYRIG_MT_object_wire.bl_idname)


CLASSES = (KEYRIG_PT_view_3d_wire, KEYRIG_MT_object_wire)
_register, _unregister = bpy.utils.register_classes_factory(CLASSES)


def register() -> None:
    _register()
    bpy.types.VIEW3D_MT_object.append(_draw_object_menu)


def unregister() -> None:
    bpy.types.VIEW3D_MT_object.remove(_draw_object_menu)
    _unregister()
