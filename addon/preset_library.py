"""Presets for KeyRig's tools and panels: the Blender side of ``core.presets``.

A ``Family`` is one tool's kind of preset (``interpolation``, ``retime``): the folder its files
sit in, the scene settings its panel edits, and the properties a preset may set.  Shipped presets
are read from the extension's ``presets/<family>/`` and are read-only; user presets live in
``extension_path_user(__package__, path="presets")/<family>/``, the only folder KeyRig writes.
A preset is validated against the RNA of what it is applied to (property type, array length,
hard limits, enum items), all of it before any value is set, and no preset content is ever run.

Scripts (``bl_ext.user_default.keyrig.preset_library``, in background Blender as well)::

    preset_library.names("interpolation")                       # ["Ease In-Out Cubic", ...]
    preset_library.apply("interpolation", "Snappy", bpy.context.scene.keyrig_interpolation)
    preset_library.save("interpolation", "Bouncy", bpy.context.scene.keyrig_interpolation)
    preset_library.remove("interpolation", "Bouncy")

or the operators ``keyrig.preset_apply/preset_add/preset_remove(family=..., name=...)``, or a
tool's own ``preset`` property: ``bpy.ops.keyrig.interpolate(preset="Snappy")``.

A tool gets presets from ``PresetOperator`` (the ``preset`` property and its tooltip), one
``menu(family)`` class registered with its panels, and ``draw_presets`` in a panel header.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import bpy
from bpy.props import StringProperty

from .core import presets

#: The presets shipped inside the extension (read-only), one folder per family.
SHIPPED = Path(__file__).with_name("presets")

# The preset last applied or saved in each family's panel, shown on its preset menu button.
_active: dict[str, str] = {}


@dataclass(frozen=True)
class Family:
    """One tool's kind of preset."""

    #: The folder under ``presets/`` (shipped and user's alike), e.g. "interpolation".
    id: str
    #: The user's word for it, e.g. "Interpolation".
    label: str
    #: The ``Scene`` attribute holding the panel's settings, e.g. "keyrig_interpolation".
    settings: str
    #: The settings' properties a preset may set (saved presets hold all of them).
    keys: tuple[str, ...]
    #: Keys that presets saved by an earlier KeyRig hold instead, read as today's (see
    #: ``core.presets.Renamed``); saving such a preset again writes today's keys.
    renamed: tuple[presets.Renamed, ...] = ()

    @property
    def menu_idname(self) -> str:
        return f"KEYRIG_MT_{self.id}_presets"


def family(family_id: str | Family) -> Family:
    """The family registered (by its ``menu``) under ``family_id``; ValueError naming ``family``."""
    if isinstance(family_id, Family):
        return family_id
    menu = getattr(bpy.types, f"KEYRIG_MT_{family_id}_presets", None) if str(family_id).isidentifier() else None
    found = getattr(menu, "family", None)
    if not isinstance(found, Family):
        known = ", ".join(each.id for each in families()) or "none"
        raise ValueError(f"family: there is no preset family {family_id!r} (families: {known})")
    return found


def families() -> list[Family]:
    """Every family whose preset menu is registered."""
    menus = (getattr(bpy.types, name) for name in dir(bpy.types)
             if name.startswith("KEYRIG_MT_") and name.endswith("_presets"))
    return [menu.family for menu in menus if isinstance(getattr(menu, "family", None), Family)]


def user_folder(family_id: str | Family) -> Path:
    """Where the user's presets of a family are saved (created by the first save)."""
    return Path(bpy.utils.extension_path_user(__package__, path="presets")) / family(family_id).id


def library(family_id: str | Family) -> presets.Library:
    chosen = family(family_id)
    return presets.Library(SHIPPED / chosen.id, user_folder(chosen))


def names(family_id: str | Family) -> list[str]:
    """The family's preset names: shipped ones, then the user's."""
    return [entry.name for entry in library(family_id).entries()]


def schema(properties, keys, renamed: tuple[presets.Renamed, ...] = ()) -> presets.Schema:
    """The core's schema for ``keys`` of an RNA struct's ``bl_rna.properties``."""
    return presets.Schema(tuple(_field(properties[key]) for key in keys), renamed)


def _field(prop) -> presets.Field:
    kind = prop.type
    if kind not in presets.KINDS or (kind == "ENUM" and prop.is_enum_flag):
        raise TypeError(f"{prop.identifier}: a preset cannot hold a {kind} property")
    length = 0
    if kind in {"BOOLEAN", "INT", "FLOAT"} and prop.is_array:
        if prop.array_dimensions[1]:
            raise TypeError(f"{prop.identifier}: a preset cannot hold a multi-dimensional array")
        length = prop.array_length
    if kind in {"INT", "FLOAT"}:
        return presets.Field(prop.identifier, kind, length, minimum=prop.hard_min, maximum=prop.hard_max)
    if kind == "ENUM":
        return presets.Field(prop.identifier, kind, choices=tuple(item.identifier for item in prop.enum_items))
    if kind == "STRING":
        # RNA counts the terminating NUL in a string's byte length.
        return presets.Field(prop.identifier, kind, max_bytes=max(prop.length_max - 1, 0))
    return presets.Field(prop.identifier, kind, length)


def settings_schema(family_id: str | Family) -> presets.Schema:
    """What a preset of the family may set: its keys, as the scene settings' RNA declares them,
    and the keys earlier presets held in their place."""
    chosen = family(family_id)
    settings_type = bpy.types.Scene.bl_rna.properties[chosen.settings].fixed_type
    return schema(settings_type.properties, chosen.keys, chosen.renamed)


def load(family_id: str | Family, name: str) -> presets.Preset:
    """The family's preset ``name``, read and validated (ValueError naming the file and the key)."""
    return library(family_id).load(name, settings_schema(family_id))


def apply(family_id: str | Family, name: str, target, keep: frozenset[str] = frozenset()) -> presets.Preset:
    """Set the values of preset ``name`` on ``target``: the family's settings, or the properties of
    one of its operators (which take the preset's values they have, and must have one).  Values
    named in ``keep`` are left as they are.  Everything is checked before anything is set, against
    the family and against ``target``'s own RNA: on a ValueError ``target`` is untouched."""
    preset = load(family_id, name)
    properties = target.bl_rna.properties
    taken = [key for key in preset.values if key in properties]
    if not taken:
        raise ValueError(f"{preset.path}: sets none of {target.bl_rna.identifier}'s properties "
                         f"(it sets {', '.join(preset.values)})")
    values = presets.validate({key: preset.values[key] for key in taken}, schema(properties, taken), str(preset.path))
    for key, value in values.items():
        if key not in keep:
            setattr(target, key, value)
    return preset


def save(family_id: str | Family, name: str, settings, description: str = "") -> Path:
    """Save every key of the family from ``settings`` as the user preset ``name``; return its file.
    A shipped preset's name, or an unsafe one (``../x``, separators, empty, reserved), is refused."""
    chosen = family(family_id)
    values = {key: _plain(getattr(settings, key)) for key in chosen.keys}
    return library(chosen).save(name, description, values, settings_schema(chosen))


def remove(family_id: str | Family, name: str) -> Path:
    """Delete the user preset ``name``; shipped presets are refused (read-only)."""
    return library(family_id).remove(name)


def describe(family_id: str | Family, name: str) -> str:
    """The preset's one-line description for its tooltip, or what is wrong with it."""
    try:
        preset = load(family_id, name)
    except ValueError as error:
        return f"Cannot use this preset: {error}"
    return preset.description or ("KeyRig preset" if preset.shipped else "User preset")


def _plain(value):
    """An RNA value as plain Python (arrays as tuples) for the preset writer."""
    return tuple(value) if hasattr(value, "__len__") and not isinstance(value, str) else value


class PresetOperator:
    """Mixin for a tool operator whose class sets ``preset_family``: a ``preset`` property naming a
    preset of that family, and its description as the tooltip.  ``execute`` (and ``invoke``, if
    it reads properties) calls ``apply_preset`` first."""

    preset_family: Family
    preset: StringProperty(
        name="Preset", default="", options={"HIDDEN", "SKIP_SAVE"},
        description="A preset's name: its values are used for every option not given explicitly",
    )

    @classmethod
    def description(cls, context: bpy.types.Context, properties) -> str:
        # An empty string makes Blender show the operator's own description.
        return describe(cls.preset_family, properties.preset) if properties.preset else ""

    def apply_preset(self) -> bool:
        """Set this operator's properties from ``self.preset`` (the caller's explicit arguments
        win), then clear it, so that a re-run from the redo panel uses the values shown there and
        not the preset again.  Reports the error and returns False if the preset is refused."""
        if not self.preset:
            return True
        properties = self.properties
        # Values Blender brings back from the operator's last run in the UI are "ghosts", not set
        # (is_property_set's default): the preset wins over them, as every button promises.
        explicit = frozenset(key for key in properties.bl_rna.properties.keys()
                             if properties.is_property_set(key))
        try:
            apply(self.preset_family, self.preset, properties, keep=explicit)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return False
        self.preset = ""
        return True


def _label(family_id: str) -> str:
    """The family's word for titles and tooltips ("Retime"), or its id if it is unknown."""
    try:
        return family(family_id).label
    except ValueError:
        return family_id


class _FamilyOperator:
    family: StringProperty(name="Family", options={"HIDDEN"}, description="The preset family, e.g. interpolation")
    name: StringProperty(name="Name", description="The preset's name")

    def _settings(self, context: bpy.types.Context):
        return getattr(context.scene, family(self.family).settings)


class KEYRIG_OT_preset_apply(_FamilyOperator, bpy.types.Operator):
    """Set the panel's settings to a preset's values"""

    bl_idname = "keyrig.preset_apply"
    bl_label = "Apply Preset"
    bl_options = {"UNDO", "INTERNAL"}

    @classmethod
    def description(cls, context: bpy.types.Context, properties) -> str:
        return describe(properties.family, properties.name)

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            preset = apply(self.family, self.name, self._settings(context))
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return {"CANCELLED"}
        _active[self.family] = preset.name
        self.report({"INFO"}, f"Applied preset {preset.name!r}")
        return {"FINISHED"}


class KEYRIG_OT_preset_add(_FamilyOperator, bpy.types.Operator):
    """Save the panel's current settings as a user preset"""

    bl_idname = "keyrig.preset_add"
    bl_label = "Save Preset"
    bl_options = {"INTERNAL"}

    tooltip: StringProperty(name="Description", description="One line, shown as the preset's tooltip")

    @classmethod
    def description(cls, context: bpy.types.Context, properties) -> str:
        return f"Save the {_label(properties.family)} settings as a user preset"

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        return context.window_manager.invoke_props_dialog(
            self, title=f"Save {_label(self.family)} Preset", confirm_text="Save")

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            path = save(self.family, self.name, self._settings(context), self.tooltip)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; no preset was saved")
            return {"CANCELLED"}
        name = presets.preset_name(self.name)
        _active[self.family] = name
        self.report({"INFO"}, f"Saved user preset {name!r} as {path}")
        return {"FINISHED"}


class KEYRIG_OT_preset_remove(_FamilyOperator, bpy.types.Operator):
    """Remove a user preset (shipped presets are read-only)"""

    bl_idname = "keyrig.preset_remove"
    bl_label = "Remove Preset"
    bl_options = {"INTERNAL"}

    @classmethod
    def description(cls, context: bpy.types.Context, properties) -> str:
        if not properties.name:
            return cls.__doc__
        return f"Remove the user preset {properties.name!r} ({_label(properties.family)}), deleting its file"

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        return context.window_manager.invoke_confirm(
            self, event, title=f"Remove {_label(self.family)} Preset",
            message=f"Remove the user preset {self.name!r}? Its file is deleted.", confirm_text="Remove",
            icon="WARNING")

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            path = remove(self.family, self.name)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was removed")
            return {"CANCELLED"}
        name = presets.preset_name(path.stem)
        if _active.get(self.family, "").casefold() == name.casefold():
            del _active[self.family]
        self.report({"INFO"}, f"Removed user preset {name!r}")
        return {"FINISHED"}


class _PresetMenu:
    family: Family

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        entries = library(self.family).entries()
        if not entries:
            layout.label(text="No presets")
        for index, entry in enumerate(entries):
            if index and not entry.shipped and entries[index - 1].shipped:
                layout.separator()
            button = layout.operator(KEYRIG_OT_preset_apply.bl_idname, text=entry.name)
            button.family, button.name = self.family.id, entry.name


def menu(chosen: Family) -> type:
    """The family's preset menu (shipped presets, then the user's), to register with its panels;
    registering it makes the family known to the preset operators."""
    return type(chosen.menu_idname, (_PresetMenu, bpy.types.Menu), {
        "bl_idname": chosen.menu_idname, "bl_label": f"{chosen.label} Presets", "family": chosen,
        "__doc__": f"{chosen.label} presets: shipped (read-only) and your own",
    })


def draw_presets(layout: bpy.types.UILayout, chosen: Family) -> None:
    """Blender's preset row, for a panel's ``draw_header_preset``: the preset menu (showing the
    preset last applied or saved), + to save the settings as a user preset, − to remove the
    preset shown (user presets only)."""
    active = _active.get(chosen.id, "")
    row = layout.row(align=True)
    row.menu(chosen.menu_idname, text=active, icon="PRESET")
    add = row.operator(KEYRIG_OT_preset_add.bl_idname, text="", icon="ADD")
    add.family = chosen.id
    removable = row.row(align=True)
    removable.enabled = _is_user_preset(chosen, active)
    remove_button = removable.operator(KEYRIG_OT_preset_remove.bl_idname, text="", icon="REMOVE")
    remove_button.family, remove_button.name = chosen.id, active


def _is_user_preset(chosen: Family, name: str) -> bool:
    try:
        return bool(name) and not library(chosen).find(name).shipped
    except ValueError:
        return False


CLASSES = (KEYRIG_OT_preset_apply, KEYRIG_OT_preset_add, KEYRIG_OT_preset_remove)
_register, _unregister = bpy.utils.register_classes_factory(CLASSES)


def register() -> None:
    _register()


def unregister() -> None:
    _unregister()
    _active.clear()
