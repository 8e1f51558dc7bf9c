"""A Geometry Nodes modifier's input values, the same way on every supported Blender.

Up to 5.1 a Nodes modifier keeps each group input's value as an ID property under the socket's
identifier (``modifier["Socket_2"]``, with ``"Socket_2_use_attribute"`` and
``"Socket_2_attribute_name"`` beside it). From 5.2 those are RNA: ``modifier.properties.inputs``
has one struct per identifier with ``value``, ``type`` ('VALUE' or 'ATTRIBUTE') and
``attribute_name``, and the modifier no longer takes ID properties. Detected by RNA, here only.
"""

from __future__ import annotations

import bpy

#: Whether modifier inputs are RNA structs (``modifier.properties.inputs``), Blender 5.2 and on.
INPUTS_AS_RNA = "properties" in bpy.types.NodesModifier.bl_rna.properties


def identifiers(tree: bpy.types.NodeTree) -> dict[str, str]:
    """The group's input names → the identifiers the modifier keeps their values under."""
    return {
        item.name: item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT"
    }


def value(modifier: bpy.types.Modifier, identifier: str) -> object:
    if INPUTS_AS_RNA:
        stored = getattr(modifier.properties.inputs, identifier).value
        return tuple(stored) if hasattr(stored, "__len__") and not isinstance(stored, str) else stored
    stored = modifier[identifier]
    return tuple(stored.to_list()) if hasattr(stored, "to_list") else stored


def set_value(modifier: bpy.types.Modifier, identifier: str, new: object) -> None:
    if INPUTS_AS_RNA:
        getattr(modifier.properties.inputs, identifier).value = new
    else:
        modifier[identifier] = new


def attribute(modifier: bpy.types.Modifier, identifier: str) -> str:
    """The attribute (e.g. a vertex group) an input reads, or "" when it uses its value."""
    if INPUTS_AS_RNA:
        struct = getattr(modifier.properties.inputs, identifier)
        return struct.attribute_name if struct.type == "ATTRIBUTE" else ""
    if not modifier.get(f"{identifier}_use_attribute"):
        return ""
    return modifier.get(f"{identifier}_attribute_name", "")


def use_attribute(modifier: bpy.types.Modifier, identifier: str, name: str) -> None:
    """Make an input read the attribute `name` (a vertex group, say), or its value when ""."""
    if INPUTS_AS_RNA:
        struct = getattr(modifier.properties.inputs, identifier)
        struct.type = "ATTRIBUTE" if name else "VALUE"
        struct.attribute_name = name
    else:
        modifier[f"{identifier}_use_attribute"] = bool(name)
        modifier[f"{identifier}_attribute_name"] = name


def snapshot(modifier: bpy.types.Modifier) -> dict[str, tuple[object, str]]:
    """Every input's (value, attribute) by input name, to restore on another group."""
    return {name: (value(modifier, identifier), attribute(modifier, identifier))
            for name, identifier in identifiers(modifier.node_group).items()
            if name != "Geometry"}


def restore(modifier: bpy.types.Modifier, values: dict[str, tuple[object, str]]) -> None:
    ids = identifiers(modifier.node_group)
    for name, (stored, attribute_name) in values.items():
        if name in ids:
            set_value(modifier, ids[name], stored)
            if attribute_name:
                use_attribute(modifier, ids[name], attribute_name)


def draw(layout: bpy.types.UILayout, modifier: bpy.types.Modifier, identifier: str, **options) -> None:
    """The input's value widget, as the modifier panel shows it."""
    if INPUTS_AS_RNA:
        layout.prop(getattr(modifier.properties.inputs, identifier), "value", **options)
    else:
        layout.prop(modifier, f'["{identifier}"]', **options)

