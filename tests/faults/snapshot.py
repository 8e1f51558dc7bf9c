"""Everything KeyRig could touch, read as bytes: F-curves (keys, handles, types, flags, modifiers),
NLA tracks and strips, markers, the scene's ranges and rate, objects, meshes (every attribute),
shape keys, modifiers and their inputs, node groups, and the add-on's scene settings.

Written with plain bpy (never KeyRig's own code), walking both action layouts: ``Action.fcurves``
(4.2) and slots, layers, strips and channelbags (4.4+), chosen by RNA feature detection.
"""

from __future__ import annotations

import bpy
import numpy as np

LAYERED_ACTIONS = "layers" in bpy.types.Action.bl_rna.properties

# Per-key attributes, read with foreach_get: (name, components, dtype).
_KEY_FIELDS = (
    ("co", 2, np.float32), ("handle_left", 2, np.float32), ("handle_right", 2, np.float32),
    ("interpolation", 1, np.int32), ("easing", 1, np.int32), ("handle_left_type", 1, np.int32),
    ("handle_right_type", 1, np.int32), ("type", 1, np.int32), ("back", 1, np.float32),
    ("amplitude", 1, np.float32), ("period", 1, np.float32), ("select_control_point", 1, bool),
    ("select_left_handle", 1, bool), ("select_right_handle", 1, bool),
)
_FCURVE_FLAGS = ("data_path", "array_index", "mute", "lock", "hide", "select", "extrapolation",
                 "color_mode", "auto_smoothing", "is_valid")
_STRIP_FIELDS = ("name", "frame_start", "frame_end", "action_frame_start", "action_frame_end", "scale",
                 "repeat", "blend_type", "blend_in", "blend_out", "extrapolation", "mute", "select",
                 "influence", "use_reverse", "strip_time", "use_sync_length", "use_animated_time")
_TRACK_FIELDS = ("name", "mute", "lock", "is_solo", "select")
_SCENE_FIELDS = ("frame_start", "frame_end", "frame_current", "frame_preview_start", "frame_preview_end",
                 "use_preview_range")

#: Geometry Nodes modifier inputs are RNA structs from Blender 5.2, ID properties before.
INPUTS_AS_RNA = "properties" in bpy.types.NodesModifier.bl_rna.properties

#: Where a float array's non-finite values count (key positions and handles, mesh positions).
FLOAT_SUFFIXES = (".co", ".handle_left", ".handle_right", ".position", ".shape")


def action_fcurves(action: bpy.types.Action) -> list[tuple[str, bpy.types.FCurve]]:
    """Every F-curve of ``action`` with a label naming where it lives (slot, layer, strip)."""
    if not LAYERED_ACTIONS:
        return [(f"{fcurve.data_path}[{fcurve.array_index}]", fcurve) for fcurve in action.fcurves]
    found = []
    for layer in action.layers:
        for strip_index, strip in enumerate(layer.strips):
            for bag in strip.channelbags:
                for fcurve in bag.fcurves:
                    found.append((f"{layer.name}/{strip_index}/{bag.slot.identifier}/"
                                  f"{fcurve.data_path}[{fcurve.array_index}]", fcurve))
    return found


def _text(*values) -> bytes:
    return repr(values).encode()


def _fcurve(out: dict[str, bytes], prefix: str, fcurve: bpy.types.FCurve) -> None:
    points = fcurve.keyframe_points
    count = len(points)
    out[f"{prefix}.count"] = _text(count)
    for name, components, dtype in _KEY_FIELDS:
        buffer = np.empty(count * components, dtype=dtype)
        points.foreach_get(name, buffer)
        out[f"{prefix}.{name}"] = buffer.tobytes()
    out[f"{prefix}.flags"] = _text(*(getattr(fcurve, name) for name in _FCURVE_FLAGS),
                                   fcurve.group.name if fcurve.group else None,
                                   (fcurve.group.lock, fcurve.group.mute) if fcurve.group else None)
    out[f"{prefix}.modifiers"] = _text(*((modifier.type, modifier.mute, modifier.active)
                                         for modifier in fcurve.modifiers))


def _animation(out: dict[str, bytes], prefix: str, owner: bpy.types.ID) -> None:
    animation = getattr(owner, "animation_data", None)
    if animation is None:
        out[f"{prefix}.animation"] = _text(None)
        return
    slot = animation.action_slot.identifier if LAYERED_ACTIONS and animation.action_slot else None
    out[f"{prefix}.animation"] = _text(animation.action.name if animation.action else None, slot,
                                       animation.use_tweak_mode, animation.action_extrapolation,
                                       animation.action_blend_type, animation.action_influence)
    for index, driver in enumerate(animation.drivers):
        _fcurve(out, f"{prefix}.driver{index}", driver)
        out[f"{prefix}.driver{index}.expression"] = _text(driver.driver.expression, driver.driver.type)
    for track_index, track in enumerate(animation.nla_tracks):
        out[f"{prefix}.nla{track_index}"] = _text(*(getattr(track, name) for name in _TRACK_FIELDS))
        for strip_index, strip in enumerate(track.strips):
            out[f"{prefix}.nla{track_index}.{strip_index}"] = _text(
                *(getattr(strip, name) for name in _STRIP_FIELDS), strip.action.name if strip.action else None)


def _mesh(out: dict[str, bytes], prefix: str, mesh: bpy.types.Mesh) -> None:
    out[f"{prefix}.sizes"] = _text(len(mesh.vertices), len(mesh.edges), len(mesh.polygons), len(mesh.loops))
    for attribute in mesh.attributes:
        if attribute.name.startswith("."):
            continue  # internal selection and UV-map helpers Blender adds and drops on its own
        size = {"FLOAT_VECTOR": 3, "FLOAT_COLOR": 4, "BYTE_COLOR": 4, "FLOAT2": 2, "INT32_2D": 2,
                "QUATERNION": 4, "FLOAT4X4": 16}.get(attribute.data_type, 1)
        key = {"FLOAT_VECTOR": "vector", "FLOAT_COLOR": "color", "BYTE_COLOR": "color", "FLOAT2": "vector",
               "INT32_2D": "value", "QUATERNION": "value", "FLOAT4X4": "value"}.get(attribute.data_type, "value")
        dtype = {"BOOLEAN": bool, "INT": np.int32, "INT8": np.int8,
                 "INT32_2D": np.int32}.get(attribute.data_type, np.float32)
        buffer = np.empty(len(attribute.data) * size, dtype=dtype)
        attribute.data.foreach_get(key, buffer)
        name = "position" if attribute.name == "position" else f"attribute[{attribute.name}]"
        out[f"{prefix}.{name}"] = buffer.tobytes()
        out[f"{prefix}.{name}.domain"] = _text(attribute.domain, attribute.data_type)
    keys = mesh.shape_keys
    if keys is not None:
        _animation(out, f"{prefix}.shape_keys", keys)
        for block in keys.key_blocks:
            buffer = np.empty(3 * len(block.data), dtype=np.float32)
            block.data.foreach_get("co", buffer)
            out[f"{prefix}.key[{block.name}].shape"] = buffer.tobytes()
            out[f"{prefix}.key[{block.name}].settings"] = _text(block.value, block.mute,
                                                                block.relative_key.name, block.vertex_group)


def modifier_inputs(modifier: bpy.types.Modifier) -> dict[str, object]:
    """A Geometry Nodes modifier's stored inputs by identifier ("Socket_2"): the value, and where
    an input reads an attribute instead, (type, attribute name) under "<identifier>_attribute"."""
    if not INPUTS_AS_RNA:
        return {key: modifier[key] for key in modifier.keys()}
    found = {}
    if modifier.properties is None:  # no node group: no inputs
        return found
    inputs = modifier.properties.inputs
    for key in inputs.bl_rna.properties.keys():
        struct = getattr(inputs, key)
        if hasattr(struct, "bl_rna") and "value" in struct.bl_rna.properties:
            found[key] = struct.value
            found[f"{key}_attribute"] = (getattr(struct, "type", None), getattr(struct, "attribute_name", None))
    return found


def set_modifier_input(modifier: bpy.types.Modifier, identifier: str, value) -> None:
    if INPUTS_AS_RNA:
        getattr(modifier.properties.inputs, identifier).value = value
    else:
        modifier[identifier] = value


def _id_value(value):
    return f"ID:{value.name}" if isinstance(value, bpy.types.ID) else (
        tuple(value) if hasattr(value, "__len__") and not isinstance(value, str) else value)


def _modifiers(out: dict[str, bytes], prefix: str, obj: bpy.types.Object) -> None:
    for index, modifier in enumerate(obj.modifiers):
        fields = [modifier.name, modifier.type, modifier.show_viewport, modifier.show_render]
        if modifier.type == "NODES":
            fields.append(modifier.node_group.name if modifier.node_group else None)
            fields.extend((key, _id_value(value)) for key, value in modifier_inputs(modifier).items())
        out[f"{prefix}.modifier{index}"] = _text(*fields)


def _settings(out: dict[str, bytes], scene: bpy.types.Scene) -> None:
    for name in dir(scene):
        if name.startswith("keyrig_"):
            group = getattr(scene, name)
            values = []
            for key in group.bl_rna.properties.keys():
                if key == "rna_type":
                    continue
                value = getattr(group, key)
                if isinstance(value, bpy.types.bpy_prop_collection):
                    value = tuple(tuple(_id_value(getattr(item, sub)) for sub in item.bl_rna.properties.keys()
                                        if sub != "rna_type") for item in value)
                values.append((key, _id_value(value)))
            out[f"scene.{name}"] = _text(*values)


def take() -> dict[str, bytes]:
    """The snapshot of the whole file, as {data path: bytes}."""
    out: dict[str, bytes] = {}
    for action in bpy.data.actions:
        prefix = f"action[{action.name}]"
        out[prefix] = _text(action.library is not None, action.users, action.use_fake_user,
                            tuple(slot.identifier for slot in action.slots) if LAYERED_ACTIONS else ())
        for label, fcurve in action_fcurves(action):
            _fcurve(out, f"{prefix}.{label}", fcurve)
    for scene in bpy.data.scenes:
        out[f"scene[{scene.name}]"] = _text(*(getattr(scene, name) for name in _SCENE_FIELDS),
                                            scene.render.fps, scene.render.fps_base)
        out[f"scene[{scene.name}].markers"] = _text(*((marker.name, marker.frame, marker.select)
                                                      for marker in scene.timeline_markers))
        out[f"scene[{scene.name}].objects"] = _text(*sorted(obj.name for obj in scene.objects))
        _settings(out, scene)
    for obj in bpy.data.objects:
        prefix = f"object[{obj.name}]"
        out[prefix] = _text(obj.type, obj.data.name if obj.data else None, obj.parent.name if obj.parent else None,
                            obj.mode, obj.library is not None, obj.override_library is not None,
                            tuple(tuple(row) for row in obj.matrix_world), tuple(obj.location),
                            tuple(obj.rotation_euler), tuple(obj.scale), obj.hide_render,
                            tuple(group.name for group in obj.vertex_groups))
        _animation(out, prefix, obj)
        _modifiers(out, prefix, obj)
        out[f"{prefix}.custom"] = _text(*sorted((key, _id_value(obj[key])) for key in obj.keys()))
    for mesh in bpy.data.meshes:
        _mesh(out, f"mesh[{mesh.name}]", mesh)
    for tree in bpy.data.node_groups:
        out[f"node_group[{tree.name}]"] = _text(tree.bl_idname, len(tree.nodes), len(tree.links), tree.users,
                                                tuple(sorted(node.name for node in tree.nodes)))
    return out


def changes(before: dict[str, bytes], after: dict[str, bytes]) -> list[str]:
    """The data paths that differ, appeared or disappeared."""
    return sorted(key for key in before.keys() | after.keys() if before.get(key) != after.get(key))


def non_finite(snapshot: dict[str, bytes]) -> dict[str, int]:
    """How many non-finite floats each key-position, handle or mesh-position array holds."""
    counts = {}
    for key, data in snapshot.items():
        if key.endswith(FLOAT_SUFFIXES):
            values = np.frombuffer(data, dtype=np.float32)
            counts[key] = int(np.count_nonzero(~np.isfinite(values)))
    return counts


def key_counts(snapshot: dict[str, bytes]) -> dict[str, int]:
    """Keys per F-curve and vertices per mesh, by data path."""
    counts = {}
    for key, data in snapshot.items():
        if key.endswith(".count"):
            counts[key] = int(data.decode().strip("(),"))
        elif key.endswith(".sizes"):
            counts[key] = int(data.decode().strip("()").split(",")[0])
    return counts
