"""Motion trails in Blender: the world path of an object or a pose bone over a range of frames.

``path(scene, obj, bone, frames)`` computes it from the keys alone, by core.trail's forward
kinematics, when that is exact: the chain's transforms come from its own F-curves and property
values and nothing else moves them (see ``inexact``). Otherwise it steps the frames through the
depsgraph (``stepped``), which sees constraints, drivers, NLA and F-curve modifiers.

A chain is the object's parents from the root down, then, for a bone, the armature's bones from
the root bone down. Each becomes a ``core.trail.Link`` whose channels are sampled from the F-curves
of its ID (one ``foreach_get`` per curve and attribute, all curves evaluated in one call) or are
the property's own value where it is not animated.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from . import anim_data
from .core import trail
from .core.interpolation import EVALUATED, INTERPOLATION_SINE

#: Object parent types whose parent matrix is the parent's world matrix.
_OBJECT_PARENTS = {"OBJECT", "ARMATURE"}
_ROTATION_PROPS = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}


def rotation_prop(mode: str) -> str:
    """The property holding the rotation channels of ``mode``."""
    return _ROTATION_PROPS.get(mode, "rotation_euler")


@dataclass
class Node:
    """One link of a chain in Blender: ``owner`` is the object or pose bone, ``animated`` the ID
    whose action keys it, ``prefix`` its data paths' start ("" or 'pose.bones["arm"].')."""

    owner: bpy.types.bpy_struct
    animated: bpy.types.Object
    prefix: str
    before: np.ndarray
    is_object: bool
    use_location: bool = True

    def channels(self) -> list[tuple[str, int]]:
        """(property, width) of every channel the link reads, in Link's field order."""
        mode = self.owner.rotation_mode
        width = trail.rotation_width(mode)
        props = [("location", 3), (rotation_prop(mode), width), ("scale", 3)]
        if self.is_object:
            # Objects have no delta axis-angle: Blender's is the identity.
            props += [("delta_location", 3), ("delta_scale", 3)]
            if mode != "AXIS_ANGLE":
                props.append(("delta_" + rotation_prop(mode), width))
        return props


def _matrix(value) -> np.ndarray:
    return np.array(value, dtype=np.float64)


def object_chain(obj: bpy.types.Object) -> list[bpy.types.Object]:
    """The object and its parents, the root first."""
    chain = [obj]
    while chain[0].parent is not None:
        chain.insert(0, chain[0].parent)
    return chain


def bone_chain(obj: bpy.types.Object, bone: str) -> list[bpy.types.PoseBone]:
    """The pose bone and its parents, the root bone first."""
    chain = [obj.pose.bones[bone]]
    while chain[0].parent is not None:
        chain.insert(0, chain[0].parent)
    return chain


def nodes(obj: bpy.types.Object, bone: str = "") -> list[Node]:
    """The chain of the object (``bone`` "") or of its pose bone ``bone``, as Nodes."""
    found = [Node(owner, owner, "", _matrix(owner.matrix_parent_inverse) if owner.parent else np.eye(4), True)
             for owner in object_chain(obj)]
    if bone:
        for pose_bone in bone_chain(obj, bone):
            rest = _matrix(pose_bone.bone.matrix_local)
            if pose_bone.parent is not None:
                rest = np.linalg.inv(_matrix(pose_bone.parent.bone.matrix_local)) @ rest
            found.append(Node(pose_bone, obj, f'pose.bones["{bpy.utils.escape_identifier(pose_bone.name)}"].',
                              rest, False, not pose_bone.bone.use_connect))
    return found


def _animation_problem(animated: bpy.types.ID) -> str:
    animation = animated.animation_data
    if animation is None:
        return ""
    if animation.use_tweak_mode or any(strip.mute is False for track in animation.nla_tracks
                                       if not track.mute for strip in track.strips):
        return f"'{animated.name}' plays NLA strips"
    if animation.action is not None and (animation.action_influence != 1.0 or animation.action_blend_type != "REPLACE"):
        return f"'{animated.name}' blends its action"
    return ""


class _Curves:
    """The F-curves of each animated ID of a chain, by (data path, index), each ID's read once."""

    def __init__(self) -> None:
        self._by_id: dict[int, dict[tuple[str, int], bpy.types.FCurve]] = {}

    def of(self, node: Node) -> dict[tuple[str, int], bpy.types.FCurve]:
        """The node's transform F-curves."""
        pointer = node.animated.as_pointer()
        if pointer not in self._by_id:
            _, fcurves, _ = anim_data.assigned_action(node.animated)
            self._by_id[pointer] = {(fcurve.data_path, fcurve.array_index): fcurve for fcurve in fcurves}
        every = self._by_id[pointer]
        return {(node.prefix + prop, index): every[node.prefix + prop, index] for prop, width in node.channels()
                for index in range(width) if (node.prefix + prop, index) in every}


def _curve_problem(fcurve: bpy.types.FCurve) -> str:
    if fcurve.mute or (fcurve.group is not None and fcurve.group.mute):
        problem = "is muted"
    elif len(fcurve.modifiers):
        problem = "has F-curve modifiers"
    elif fcurve.extrapolation != "CONSTANT" and len(fcurve.keyframe_points) > 1:
        problem = "extrapolates linearly"
    elif not len(fcurve.keyframe_points):
        problem = "has no keys"
    else:
        return ""
    return f"{anim_data.curve_label(fcurve)} {problem}"


def inexact(obj: bpy.types.Object, bone: str = "", curves: _Curves | None = None) -> str:
    """Why the keys alone do not give the chain's path (its first reason), or "" when they do.
    ``curves``: the chain's F-curves, when the caller reads them anyway."""
    curves = curves or _Curves()
    for owner in object_chain(obj):
        if owner.parent is not None and owner.parent_type not in _OBJECT_PARENTS:
            return f"'{owner.name}' is parented to a {owner.parent_type.lower()}"
        if any(not constraint.mute and constraint.influence > 0 for constraint in owner.constraints):
            return f"'{owner.name}' has constraints"
        if owner.rigid_body is not None:
            return f"'{owner.name}' is a rigid body"
    if bone:
        if obj.data.pose_position != "POSE":
            return f"'{obj.data.name}' is in its rest position"
        for pose_bone in obj.pose.bones:
            if any(not constraint.mute and constraint.influence > 0 for constraint in pose_bone.constraints):
                return f"bone '{pose_bone.name}' of '{obj.name}' has constraints"
        for pose_bone in bone_chain(obj, bone):
            rest = pose_bone.bone
            if not rest.use_inherit_rotation or rest.inherit_scale != "FULL" or not rest.use_local_location:
                return f"bone '{pose_bone.name}' does not inherit its parent's rotation and scale fully"
    for node in nodes(obj, bone):
        problem = _animation_problem(node.animated)
        if problem:
            return problem
        animation = node.animated.animation_data
        drivers = {driver.data_path for driver in animation.drivers} if animation else set()
        if drivers & {node.prefix + prop for prop, _ in node.channels()}:
            return f"'{node.owner.name}' has drivers on its transform"
        for fcurve in curves.of(node).values():
            problem = _curve_problem(fcurve)
            if problem:
                return problem
    return ""


def links(obj: bpy.types.Object, bone: str, frames: np.ndarray, curves: _Curves | None = None) -> list[trail.Link]:
    """The chain's links with every channel sampled at ``frames`` (scene frames), from its
    F-curves where it has them: call only when ``inexact`` says "". ValueError when a key's
    interpolation is one the core does not evaluate."""
    curves = curves or _Curves()
    found = nodes(obj, bone)
    slots: list[tuple[int, str, int]] = []
    fcurves: list[bpy.types.FCurve] = []
    values: list[dict[str, np.ndarray]] = []
    for index, node in enumerate(found):
        channel_curves = curves.of(node)
        channels = {}
        for prop, width in node.channels():
            static = np.array(getattr(node.owner, prop), dtype=np.float64)
            channels[prop] = np.repeat(static[None, :width], len(frames), axis=0)
            for channel in range(width):
                fcurve = channel_curves.get((node.prefix + prop, channel))
                if fcurve is not None:
                    slots.append((index, prop, channel))
                    fcurves.append(fcurve)
        values.append(channels)
    if fcurves:
        # Easing matters only to SINE keys: read when there are some.
        unread = ("handle_left_type", "handle_right_type", "select")
        keys, offsets = anim_data.read_laid_out(fcurves, skip=unread + ("easing",))
        if np.any(keys.interpolation == INTERPOLATION_SINE):
            keys, offsets = anim_data.read_laid_out(fcurves, skip=unread)
        unevaluated = ~np.isin(keys.interpolation, EVALUATED)
        unevaluated[offsets[1:] - 1] = False
        if unevaluated.any():
            curve = int(np.searchsorted(offsets, np.flatnonzero(unevaluated)[0], side="right") - 1)
            raise ValueError(f"{anim_data.curve_label(fcurves[curve])} has an easing KeyRig does not evaluate")
        sampled = trail.sample_channels(keys, offsets, frames)
        for (index, prop, channel), row in zip(slots, sampled):
            values[index][prop][:, channel] = row
    result = []
    for node, channels in zip(found, values):
        mode = node.owner.rotation_mode
        rotation = rotation_prop(mode)
        result.append(trail.Link(
            before=node.before, location=channels["location"], rotation=channels[rotation], mode=mode,
            scale=channels["scale"], delta_location=channels.get("delta_location"),
            delta_rotation=channels.get("delta_" + rotation), delta_scale=channels.get("delta_scale"),
            use_location=node.use_location))
    return result


def world_position(obj: bpy.types.Object, bone: str, depsgraph: bpy.types.Depsgraph) -> np.ndarray:
    """The evaluated world position of the object's origin or the pose bone's head."""
    evaluated = obj.evaluated_get(depsgraph)
    matrix = _matrix(evaluated.matrix_world)
    if not bone:
        return matrix[:3, 3]
    return matrix[:3, :3] @ _matrix(evaluated.pose.bones[bone].head) + matrix[:3, 3]


def stepped(scene: bpy.types.Scene, view_layer: bpy.types.ViewLayer, obj: bpy.types.Object, bone: str,
            frames: np.ndarray) -> np.ndarray:
    """The path (F, 3) by setting each frame in turn through the depsgraph; the scene's frame is
    restored after."""
    current, subframe = scene.frame_current, scene.frame_subframe
    out = np.empty((len(frames), 3))
    try:
        for row, frame in enumerate(frames.tolist()):
            whole = int(np.floor(frame))
            scene.frame_set(whole, subframe=frame - whole)
            out[row] = world_position(obj, bone, view_layer.depsgraph)
    finally:
        scene.frame_set(current, subframe=subframe)
    return out


def path(scene: bpy.types.Scene, view_layer: bpy.types.ViewLayer, obj: bpy.types.Object, bone: str,
         frames: np.ndarray) -> tuple[np.ndarray, str]:
    """``(positions (F, 3), why_stepped)``: from the keys when that is exact (why_stepped ""),
    else by stepping the frames."""
    curves = _Curves()
    reason = inexact(obj, bone, curves)
    if not reason:
        try:
            return trail.positions(links(obj, bone, frames, curves)), ""
        except ValueError as error:
            reason = str(error)
    return stepped(scene, view_layer, obj, bone, frames), reason
