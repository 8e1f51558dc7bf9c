"""The FFD panel of the KeyRig tab (3D Viewport) and its settings.

The panel shows the active object's KeyRig FFD (or, when a cage is active, the FFD it drives):
its modifier's live inputs, a warning when the cage or the node group cannot drive it, and the reset,
resolution, apply, bake and remove buttons; below, the options and button for a new FFD.  Sizes are
control points per axis, as Blender's Lattice counts them; Set Resolution… asks in a dialog that
starts at the FFD's current size.
"""

from __future__ import annotations

import math
import textwrap

import bpy

from . import ffd_nodes, ffd_rig, node_inputs, preset_library, sidebar
from .ffd_operators import (
    PRESETS,
    KEYRIG_OT_ffd_add,
    KEYRIG_OT_ffd_apply,
    KEYRIG_OT_ffd_bake_shape_key,
    KEYRIG_OT_ffd_remove,
    KEYRIG_OT_ffd_reset,
    KEYRIG_OT_ffd_set_box,
    KEYRIG_OT_ffd_set_resolution,
    KEYRIG_OT_ffd_vertex_group,
    LatticeProperties,
    draw_lattice_options,
    new_targets,
)
from .core import ffd

#: Characters per line of a wrapped warning in the sidebar at its default width.
_WRAP = 38


CAGES = (
    ("SHARED", "Shared", "One cage around all the selected objects"),
    ("EACH", "Separate", "A cage of its own for each selected object"),
)


class KEYRIG_PG_ffd(LatticeProperties, bpy.types.PropertyGroup):
    """The FFD panel's options for new lattices."""

    cage: bpy.props.EnumProperty(name="Cage", items=CAGES, default="SHARED",
                                 description="With several objects selected: one cage for all, or one each")


def active_rig(context: bpy.types.Context) -> ffd_rig.Rig | None:
    """The FFD the panel shows: the active object's own, or the one its cage drives."""
    obj = context.active_object
    if obj is None:
        return None
    pairs = ffd_rig.ffds_of(obj)
    if not pairs:
        return None
    try:
        return ffd_rig.Rig.of(*pairs[0])
    except ValueError:
        return None


class KEYRIG_MT_ffd_vertex_group(bpy.types.Menu):
    """The shown FFD's vertex group: every vertex, or one group's weights (type to search)"""

    bl_idname = "KEYRIG_MT_ffd_vertex_group"
    bl_label = "Vertex Group"
    bl_options = {"SEARCH_ON_KEY_PRESS"}

    def draw(self, context: bpy.types.Context) -> None:
        rig = active_rig(context)
        if rig is None:
            self.layout.label(text="Select an object with a KeyRig FFD, or its cage")
            return
        entries = [("All Vertices", "", "NONE"), *((group.name, group.name, "GROUP_VERTEX")
                                                  for group in rig.obj.vertex_groups)]
        for text, name, icon in entries:
            button = self.layout.operator(KEYRIG_OT_ffd_vertex_group.bl_idname, text=text, icon=icon)
            button.target, button.vertex_group = rig.obj.name, name


def warning(layout: bpy.types.UILayout, text: str) -> None:
    column = layout.column(align=True)
    column.alert = True
    for index, line in enumerate(textwrap.wrap(text, _WRAP)):
        column.label(text=line, icon="ERROR" if index == 0 else "BLANK1")


def _draw_rig(layout: bpy.types.UILayout, rig: ffd_rig.Rig, active: bpy.types.Object) -> None:
    """The shown FFD: a target's own settings and buttons, or, when a cage of several targets is
    active, the cage's: its targets (each with its own Apply and Remove) and buttons for all."""
    targets = ffd_rig.targets_of_cage(rig.cage) if rig.cage is not None else []
    whole = active == rig.cage and len(targets) > 1
    box = layout.box()
    if whole:
        box.label(text=f"{rig.cage.name}: {rig.label}", icon="MOD_LATTICE")
    else:
        box.label(text=f"{rig.obj.name}: {rig.label}", icon="MOD_LATTICE")
        if len(targets) > 1:
            box.label(text=f"Cage shared with {len(targets) - 1} other "
                      f"object{'' if len(targets) == 2 else 's'}", icon="LINKED")
    for owner, modifier in targets if whole else [(rig.obj, rig.modifier)]:
        try:
            _draw_problems(box, ffd_rig.Rig.of(owner, modifier))
        except ValueError as error:  # a frame that is no lattice
            warning(box, f"The FFD of '{owner.name}' cannot be used: {error}.")
    if whole:
        column = box.column(align=True)
        for owner, _ in targets:
            row = column.row(align=True)
            row.label(text=owner.name, icon="OBJECT_DATA")
            _button(row, KEYRIG_OT_ffd_apply, owner, text="", icon="CHECKMARK", emboss=False)
            _button(row, KEYRIG_OT_ffd_remove, owner, text="", icon="X", emboss=False)
    else:
        _draw_inputs(box, rig)
    _draw_box(box, rig)
    owner = rig.cage if whole else rig.obj
    row = box.row(align=True)
    _button(row, KEYRIG_OT_ffd_reset, owner, icon="LOOP_BACK")
    _button(row, KEYRIG_OT_ffd_remove, owner, text="Remove All" if whole else "Remove", icon="X")
    row = box.row(align=True)
    _button(row, KEYRIG_OT_ffd_apply, owner, text="Apply All" if whole else "Apply", icon="CHECKMARK")
    _button(row, KEYRIG_OT_ffd_bake_shape_key, owner, text="Bake Keys" if whole else "Bake Key", icon="SHAPEKEY_DATA")
    # Dialogs, starting at the cage's own size and box; a shared cage changes for all its targets.
    column = box.column(align=True)
    _button(column, KEYRIG_OT_ffd_set_resolution, owner, text="Set Resolution…", icon="MOD_SUBSURF")
    _button(column, KEYRIG_OT_ffd_set_box, owner, text="Set Box…", icon="CUBE")


def _draw_problems(layout: bpy.types.UILayout, rig: ffd_rig.Rig) -> None:
    broken = rig.tree_problem()
    if broken is not None:
        warning(layout, f"The FFD may not deform '{rig.obj.name}': {broken}.")
    problem = rig.cage_problem()
    if problem is not None:
        warning(layout, f"The FFD leaves '{rig.obj.name}' unchanged: {problem}.")
    else:
        for problem in (rig.points_problem(), rig.space_problem()):
            if problem is not None:
                warning(layout, f"The FFD cannot deform '{rig.obj.name}' as shown: {problem}.")


def _draw_inputs(layout: bpy.types.UILayout, rig: ffd_rig.Rig) -> None:
    """One FFD modifier's live inputs."""
    modifier = rig.modifier
    ids = node_inputs.identifiers(modifier.node_group)
    column = layout.column()
    column.use_property_split = True
    node_inputs.draw(column, modifier, ids[ffd_nodes.CAGE], text="Cage")
    node_inputs.draw(column, modifier, ids[ffd_nodes.STRENGTH], text="Strength", slider=True)
    # The Mask input, which Blender's modifier panel shows as a value with an attribute toggle, as
    # the one vertex-group field Add FFD's redo panel has; chosen through an operator, so that
    # Ctrl+Z takes it back.
    row = column.row(align=True)
    split = row.split(factor=0.4, align=True)
    split.alignment = "RIGHT"
    split.label(text="Vertex Group")
    split.menu(KEYRIG_MT_ffd_vertex_group.bl_idname, text=ffd_rig.mask_label(modifier), icon="GROUP_VERTEX")
    decorator = row.row()  # where the other rows have their keyframe decorator
    decorator.ui_units_x = 1.0
    decorator.label(icon="BLANK1")
    limited = ffd_nodes.LIMIT in ids and node_inputs.value(modifier, ids[ffd_nodes.LIMIT])
    if rig.lattice.basis == "BERNSTEIN" and not limited:
        node_inputs.draw(column, modifier, ids[ffd_nodes.EXTRAPOLATE], text="Extrapolate")
    if ffd_nodes.LIMIT in ids:  # groups of older recipes have no Limit to Cage
        node_inputs.draw(column, modifier, ids[ffd_nodes.LIMIT], text="Limit to Cage")
        if limited:
            node_inputs.draw(column, modifier, ids[ffd_nodes.FALLOFF], text="Falloff")


def _draw_box(layout: bpy.types.UILayout, rig: ffd_rig.Rig) -> None:
    """The box in the cage's space, as Set Box takes it (a sheared frame has no such form)."""
    box = ffd.box_of(rig.lattice)
    column = layout.column(align=True)
    if box is None:
        column.label(text="Box: sheared in the cage's space", icon="CUBE")
        return
    origin, size, rotation = box
    column.label(text="Box, in the cage's space", icon="CUBE")
    for label, text in (("Origin", "  ".join(f"{value:.4g}" for value in origin)),
                        ("Size", " × ".join(f"{value:.4g}" for value in size)),
                        # Rounded, + 0.0: a rotation of −0 or 1e-15° reads 0.
                        ("Rotation", "  ".join(f"{round(math.degrees(value), 4) + 0.0:.4g}°" for value in rotation))):
        split = column.split(factor=0.3, align=True)
        split.alignment = "RIGHT"
        split.label(text=label)
        split.label(text=text)


def _button(layout: bpy.types.UILayout, operator: type, obj: bpy.types.Object, **options):
    button = layout.operator(operator.bl_idname, **options)
    button.target = obj.name
    return button


def _draw_new(layout: bpy.types.UILayout, settings: KEYRIG_PG_ffd, context: bpy.types.Context) -> None:
    box = layout.box()
    box.label(text="New FFD", icon="ADD")
    column = box.column()
    column.use_property_split = True
    draw_lattice_options(column, settings)
    several = len(new_targets(context, "")[1]) > 1
    if several:
        column.row().prop(settings, "cage", expand=True)
    button = box.operator(KEYRIG_OT_ffd_add.bl_idname, icon="MOD_LATTICE")
    for name in LatticeProperties.__annotations__:  # every option the settings share with Add FFD
        setattr(button, name, getattr(settings, name))
    button.shared = several and settings.cage == "SHARED"


class KEYRIG_PT_view_3d_ffd(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "FFD"
    bl_parent_id = sidebar.KEYRIG_PT_view_3d.__name__

    def draw_header_preset(self, context: bpy.types.Context) -> None:
        preset_library.draw_presets(self.layout, PRESETS)

    def draw(self, context: bpy.types.Context) -> None:
        settings = context.scene.keyrig_ffd
        rig = active_rig(context)
        if rig is not None:
            _draw_rig(self.layout, rig, context.active_object)
        _draw_new(self.layout, settings, context)


class KEYRIG_MT_object_ffd(bpy.types.Menu):
    """KeyRig's FFD commands, in the 3D Viewport's Object menu (and so in F3 search)"""

    bl_idname = "KEYRIG_MT_object_ffd"
    bl_label = "KeyRig FFD"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.operator(KEYRIG_OT_ffd_add.bl_idname, icon="MOD_LATTICE")
        layout.separator()
        for operator in (KEYRIG_OT_ffd_reset, KEYRIG_OT_ffd_apply, KEYRIG_OT_ffd_bake_shape_key, KEYRIG_OT_ffd_remove):
            layout.operator(operator.bl_idname)


def _draw_object_menu(self, context: bpy.types.Context) -> None:
    self.layout.separator()
    self.layout.menu(KEYRIG_MT_object_ffd.bl_idname)


CLASSES = (KEYRIG_PG_ffd, preset_library.menu(PRESETS), KEYRIG_MT_ffd_vertex_group, KEYRIG_PT_view_3d_ffd,
           KEYRIG_MT_object_ffd)
_register, _unregister = sidebar.panel_module_registrar(CLASSES, "keyrig_ffd", KEYRIG_PG_ffd, "KeyRig FFD")


def register() -> None:
    _register()
    bpy.types.VIEW3D_MT_object.append(_draw_object_menu)


def unregister() -> None:
    bpy.types.VIEW3D_MT_object.remove(_draw_object_menu)
    _unregister()
