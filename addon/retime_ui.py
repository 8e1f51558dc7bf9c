"""The Retime panel of the KeyRig tab (Dope Sheet and Graph Editor) and its settings: scale, frame
rate conversions with real names (the shipped retime presets), an editable list of retime pins,
the resulting duration, and retime presets in the panel's header."""

from __future__ import annotations

import bpy
import numpy as np
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from . import preset_library, sidebar
from .core import presets, timing
from .retime import (
    PRESETS,
    SCOPES,
    SUBFRAMES,
    KEYRIG_OT_retime_fps,
    KEYRIG_OT_retime_pins,
    KEYRIG_OT_retime_scale,
    KEYRIG_PG_retime_pin,
    scene_rate,
)


def fps_presets() -> list[str]:
    """The names of the shipped retime presets that convert a frame rate: the conversions animators
    ask for (Film 24 to NTSC 29.97, ...), one button each in the panel and the Key menu, ordered
    by the rate converted from, then the rate converted to."""
    schema = preset_library.settings_schema(PRESETS)
    conversions = []
    for entry in preset_library.library(PRESETS).entries():
        if not entry.shipped:
            continue
        try:
            values = presets.read(entry.path, schema, shipped=True).values
        except ValueError:
            # Drawing must never raise; the tests keep every shipped preset valid.
            continue
        if {"fps_from", "fps_to"} <= values.keys():
            conversions.append((values["fps_from"], values["fps_to"], entry.name))
    return [name for _, _, name in sorted(conversions)]


def _get_fps_from(settings: "KEYRIG_PG_retime") -> float:
    return scene_rate(settings.id_data) if settings.fps_from_scene else settings.fps_from_typed


def _set_fps_from(settings: "KEYRIG_PG_retime", value: float) -> None:
    # A rate typed in (or set by a preset) stops following the scene.
    settings.fps_from_typed = value
    settings.fps_from_scene = False


class KEYRIG_PG_retime(bpy.types.PropertyGroup):
    """The Retime panel's settings, passed to the retime operators by its buttons."""

    scope: EnumProperty(name="Scope", items=SCOPES, default="AUTO", description="What to retime")
    subframes: EnumProperty(name="Sub-frames", items=SUBFRAMES, default="KEEP",
                            description="What to do with keys that land between frames")
    exclude: StringProperty(name="Exclude", description="Whole Scene only: objects to leave alone, comma-separated")
    factor: FloatProperty(name="Factor", default=1.25, soft_min=0.1, soft_max=10.0, step=10,
                          description="New duration over old: 1.25 makes the motion 25% longer (slower)")
    pivot: FloatProperty(name="Pivot", default=1.0, description="The frame that stays where it is")
    fps_from: FloatProperty(name="From", soft_min=1.0, soft_max=240.0, get=_get_fps_from, set=_set_fps_from,
                            description="The rate the animation was made at (frames per second): the scene's "
                            "until a rate is typed in")
    fps_from_scene: BoolProperty(name="Scene Rate", default=True,
                                 description="Convert from the scene's frame rate, following it when it changes")
    fps_from_typed: FloatProperty(name="From (Typed)", default=24.0, min=0.0, options={"HIDDEN"},
                                  description="The rate typed into From, used while Scene Rate is off")
    fps_to: FloatProperty(name="To", default=30.0, soft_min=1.0, soft_max=240.0,
                          description="The rate to convert to")
    pins: CollectionProperty(type=KEYRIG_PG_retime_pin, name="Pins")
    active_pin: IntProperty(name="Active Pin", default=0, min=0)
    ease: FloatProperty(name="Ease", default=0.0, min=0.0, max=0.95, subtype="FACTOR",
                        description="Slow in and out of every pin (0: the plain monotone timing curve)")


def _settings(context: bpy.types.Context) -> KEYRIG_PG_retime:
    return context.scene.keyrig_retime


class KEYRIG_UL_retime_pins(bpy.types.UIList):
    """Retime pins: old frame → new frame."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_property, index=0, flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "old", text="", emboss=False)
        row.label(text="→")
        row.prop(item, "new", text="", emboss=False)


class KEYRIG_OT_retime_pin_add(bpy.types.Operator):
    """Pin the current frame where the pins already take it, so the timing stays as it is until
    the pin is moved; the pins stay in frame order"""

    bl_idname = "keyrig.retime_pin_add"
    bl_label = "Add Retime Pin"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        settings = _settings(context)
        frame = float(context.scene.frame_current)
        olds = [pin.old for pin in settings.pins]
        if frame in olds:
            settings.active_pin = olds.index(frame)
            self.report({"WARNING"}, f"Frame {frame:g} already has a pin; move the current frame to pin another")
            return {"CANCELLED"}
        try:
            new = float(timing.PinMap([(pin.old, pin.new) for pin in settings.pins])(np.array([frame]))[0])
        except ValueError:
            # No pins yet, or pins the Retime button would refuse: the new pin holds its frame.
            new = frame
        pin = settings.pins.add()
        pin.old, pin.new = frame, new
        index = sum(old < frame for old in olds)
        settings.pins.move(len(olds), index)
        settings.active_pin = index
        return {"FINISHED"}


class KEYRIG_OT_retime_pin_remove(bpy.types.Operator):
    """Remove the active retime pin"""

    bl_idname = "keyrig.retime_pin_remove"
    bl_label = "Remove Retime Pin"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if context.scene is not None and len(_settings(context).pins):
            return True
        cls.poll_message_set("There are no retime pins")
        return False

    def execute(self, context: bpy.types.Context) -> set[str]:
        settings = _settings(context)
        settings.pins.remove(min(settings.active_pin, len(settings.pins) - 1))
        settings.active_pin = max(0, min(settings.active_pin, len(settings.pins) - 1))
        return {"FINISHED"}


def duration_text(scene: bpy.types.Scene, time_map: timing.TimeMap | None, rate: float | None = None) -> str:
    """E.g. "1–120: 120 frames, 5.00 s" for the scene range, and where ``time_map`` takes it."""
    old_rate = scene_rate(scene)
    start, end = scene.frame_start, scene.frame_end
    text = f"{start}–{end}: {end - start + 1} frames, {(end - start + 1) / old_rate:.2f} s"
    if time_map is None:
        return text
    new_start, new_end = (round(float(frame)) for frame in time_map(np.array([start, end], dtype=float)))
    new_rate = float(rate) if rate is not None else old_rate
    return f"{text} → {new_start}–{new_end}: {new_end - new_start + 1} frames, {(new_end - new_start + 1) / new_rate:.2f} s"


def _copy(button, settings: KEYRIG_PG_retime, *names: str) -> None:
    for name in ("scope", "subframes", "exclude", *names):
        setattr(button, name, getattr(settings, name))


class _RetimePanel:
    bl_region_type = "UI"
    bl_category = sidebar.CATEGORY
    bl_label = "Retime"

    def draw_header_preset(self, context: bpy.types.Context) -> None:
        preset_library.draw_presets(self.layout, PRESETS)

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        settings = _settings(context)
        scene = context.scene
        column = layout.column()
        column.use_property_split = True
        column.use_property_decorate = False
        column.prop(settings, "scope")
        column.prop(settings, "subframes")
        if settings.scope == "SCENE":
            column.prop(settings, "exclude")

        box = layout.box()
        box.label(text="Scale", icon="ARROW_LEFTRIGHT")
        row = box.row(align=True)
        row.prop(settings, "factor")
        row.prop(settings, "pivot")
        _copy(box.operator(KEYRIG_OT_retime_scale.bl_idname, text="Scale Timing"), settings, "factor", "pivot")
        _draw_duration(box, _safe_duration(scene, lambda: timing.AffineMap(settings.factor, settings.pivot)))

        box = layout.box()
        box.label(text="Frame Rate", icon="TIME")
        grid = box.grid_flow(row_major=True, columns=0, even_columns=True, align=True)
        for name in fps_presets():
            button = grid.operator(KEYRIG_OT_retime_fps.bl_idname, text=name)
            _copy(button, settings)
            button.preset = name
        row = box.row(align=True)
        row.prop(settings, "fps_from")
        row.prop(settings, "fps_from_scene", text="", icon="SCENE_DATA")
        row.prop(settings, "fps_to")
        _copy(box.operator(KEYRIG_OT_retime_fps.bl_idname, text="Convert"), settings, "fps_from", "fps_to")
        _draw_duration(box, _safe_duration(scene, lambda: timing.FrameRateMap(
            timing.frame_rate(settings.fps_from), timing.frame_rate(settings.fps_to), scene.frame_start),
            settings.fps_to))

        box = layout.box()
        box.label(text="Retime Pins", icon="PINNED")
        row = box.row()
        row.template_list("KEYRIG_UL_retime_pins", "", settings, "pins", settings, "active_pin", rows=3)
        buttons = row.column(align=True)
        buttons.operator(KEYRIG_OT_retime_pin_add.bl_idname, text="", icon="ADD")
        buttons.operator(KEYRIG_OT_retime_pin_remove.bl_idname, text="", icon="REMOVE")
        box.prop(settings, "ease")
        button = box.operator(KEYRIG_OT_retime_pins.bl_idname, text="Retime by Pins")
        _copy(button, settings, "ease")
        for pin in settings.pins:
            copy = button.pins.add()
            copy.old, copy.new = pin.old, pin.new
        if not settings.pins:
            box.label(text="Pin each frame to move with +", icon="INFO")
            return
        _draw_duration(box, _safe_duration(scene, lambda: timing.PinMap(
            [(pin.old, pin.new) for pin in settings.pins], ease=settings.ease)))


def _draw_duration(layout: bpy.types.UILayout, text: str | None) -> None:
    """The read-out on two lines, before and after ("→ ..."), so it fits Blender's default
    sidebar width (about 290 pixels) instead of being cut short; none for settings that cannot
    be used (the button reports why)."""
    if text is None:
        return
    column = layout.column(align=True)
    before, arrow, after = text.partition(" → ")
    column.label(text=before)
    if arrow:
        column.label(text=f"→ {after}")


def _safe_duration(scene: bpy.types.Scene, make_map, rate: float | None = None) -> str | None:
    """The duration read-out, or None if the settings cannot be used (drawing must never raise;
    errors go in the report of the button pressed, not in the layout)."""
    try:
        return duration_text(scene, make_map(), timing.frame_rate(rate) if rate is not None else None)
    except ValueError:
        return None


class KEYRIG_MT_retime(bpy.types.Menu):
    """KeyRig's retime commands, in the Key menu (and so in F3 search)."""

    bl_idname = "KEYRIG_MT_retime"
    bl_label = "KeyRig Retime"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.operator(KEYRIG_OT_retime_scale.bl_idname, text="Scale Timing")
        layout.separator()
        for name in fps_presets():
            layout.operator(KEYRIG_OT_retime_fps.bl_idname, text=name).preset = name


def _draw_key_menu(self, context: bpy.types.Context) -> None:
    self.layout.menu(KEYRIG_MT_retime.bl_idname)


KEY_MENUS = ("GRAPH_MT_key", "DOPESHEET_MT_key")


def _panel_classes() -> tuple[type, ...]:
    return tuple(
        type(f"KEYRIG_PT_{editor}_retime", (_RetimePanel, bpy.types.Panel),
             {"bl_space_type": root.bl_space_type, "bl_parent_id": root.__name__})
        for editor, root in (("graph", sidebar.KEYRIG_PT_graph_editor), ("dope_sheet", sidebar.KEYRIG_PT_dope_sheet))
    )


CLASSES = (KEYRIG_PG_retime, KEYRIG_UL_retime_pins, KEYRIG_OT_retime_pin_add, KEYRIG_OT_retime_pin_remove,
           KEYRIG_MT_retime, preset_library.menu(PRESETS), *_panel_classes())
_register, _unregister = sidebar.panel_module_registrar(CLASSES, "keyrig_retime", KEYRIG_PG_retime, "KeyRig Retime")


def register() -> None:
    _register()
    for menu in KEY_MENUS:
        getattr(bpy.types, menu).append(_draw_key_menu)


def unregister() -> None:
    for menu in reversed(KEY_MENUS):
        getattr(bpy.types, menu).remove(_draw_key_menu)
    _unregister()
