"""``keyrig.quaternion_continuity`` and ``keyrig.euler_continuity``: rotation keys that take the
short way between keys, every key's rotation unchanged (the maths is ``core.rotation``).

Both work on channel groups: the four channels of a ``rotation_quaternion`` (the three of a
``rotation_euler``) of one object or pose bone, in one action.  A key is rewritten as a whole,
value and both handles, by the same sign change and offset on each channel, so its tangents turn
with it.  ``keyrig.interpolate`` runs both first on the groups in its scope (its
``quaternion_continuity`` and ``euler_continuity`` options).
"""

from __future__ import annotations

import bpy
import numpy as np
from bpy.props import EnumProperty

from . import anim_data
from .core import rotation
from .core.interpolation import Keys

#: The properties whose channels are fixed.
QUATERNION, EULER = "rotation_quaternion", "rotation_euler"


def euler_order(group: anim_data.ChannelGroup, users: list[bpy.types.ID]) -> str | None:
    """The Euler order the group's keys play in (the object's or pose bone's rotation mode), or
    None when its owner is not found or does not rotate by Euler angles."""
    owner_path = group.data_path.rpartition(".")[0]
    for user in users:
        try:
            owner = user.path_resolve(owner_path) if owner_path else user
        except ValueError:
            continue
        mode = getattr(owner, "rotation_mode", None)
        return mode if mode in rotation.EULER_ORDERS else None
    return None


def _rewritten(keys: Keys, changed: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> Keys:
    """``keys`` with the ``changed`` keys' values and handle values mapped by v -> scale·v + offset."""
    result = keys.copy()
    for name in ("co", "handle_left", "handle_right"):
        values = getattr(result, name)
        values[changed, 1] = scale[changed] * values[changed, 1] + offset[changed]
    return result


def plan(group: anim_data.ChannelGroup, whole_curves: bool, users: list[bpy.types.ID]) -> anim_data.GroupEdit | None:
    """The group's keys rewritten the short way, or None when none needs it.  An Euler group with
    channels out of scope has whole turns taken out of each channel it has (right for every
    order); a quaternion group must be whole.  ValueError naming the group when its channels are
    keyed on different frames."""
    present = [index for index, fcurve in enumerate(group.fcurves) if fcurve is not None]
    before = [anim_data.read_keys(group.fcurves[index]) for index in present]
    names = [anim_data.CHANNEL_NAMES[group.prop][index] for index in present]
    rotation.check_keyed_together(names, [keys.co[:, 0] for keys in before], group.label)
    movable = np.ones(len(before[0].co), dtype=bool) if whole_curves else np.any([keys.select for keys in before], axis=0)
    values = np.column_stack([keys.co[:, 1] for keys in before]).astype(np.float64)
    ones = np.ones(len(values))
    if group.prop == QUATERNION:
        flips = rotation.quaternion_flips(values, movable)
        scales = [np.where(flips, -1.0, 1.0)] * 4
        fixed = values * scales[0][:, None]
    elif len(present) < 3:
        scales = [ones] * len(present)
        fixed = np.column_stack([rotation.wrap_angles(values[:, column], movable) for column in range(len(present))])
    else:
        order = euler_order(group, users)
        fixed, flipped = rotation.euler_continuity(values, order, movable)
        middle = "XYZ".index(order[1]) if order else -1
        scales = [np.where(flipped, -1.0, 1.0) if channel == middle else ones for channel in range(3)]
    changed = np.any(fixed != values, axis=1)
    if not changed.any():
        return None
    offsets = [fixed[:, column] - scales[column] * values[:, column] for column in range(len(present))]
    after = [_rewritten(keys, changed, scale, offset) for keys, scale, offset in zip(before, scales, offsets)]
    return anim_data.GroupEdit(group, [group.fcurves[index] for index in present], before, after, int(changed.sum()))


class _RotationOperator:
    bl_options = {"REGISTER", "UNDO"}
    prop = ""

    scope: EnumProperty(name="Scope", items=anim_data.KEY_SCOPES, default="AUTO", description="Which keys to change")

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return anim_data.key_tool_poll(cls, context)

    def execute(self, context: bpy.types.Context) -> set[str]:
        curves, whole_curves, problem = anim_data.gather(context, self.scope)
        if curves is None:
            self.report({"ERROR"}, f"Nothing to change: {problem}")
            return {"CANCELLED"}
        try:
            rewrites, skipped, count = fix(curves, whole_curves, self.prop)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return {"CANCELLED"}
        if not count:
            self.report({"ERROR"}, f"No whole {self.prop} group to change" + (f" ({skipped})" if skipped else ""))
            return {"CANCELLED"}
        anim_data.write_edits(rewrites)
        keys = sum(rewrite.keys for rewrite in rewrites)
        message = (f"{self.bl_label}: {keys} key{'s' if keys != 1 else ''} rewritten in {len(rewrites)} of "
                   f"{count} {self.prop} group{'s' if count != 1 else ''}")
        self.report({"INFO"}, message + (f"; {skipped}" if skipped else ""))
        return {"FINISHED"}


def fix(curves: anim_data.CurveSet, whole_curves: bool, prop: str) -> tuple[list[anim_data.GroupEdit], str, int]:
    """``(rewrites, skipped, groups)`` for the ``prop`` groups among ``curves``: every rewrite
    planned before any is written (ValueError naming a group keyed on different frames), the
    groups left alone and why, and how many whole groups there were."""
    found = anim_data.channel_groups(curves.fcurves, prop)
    users = anim_data.action_users({group.action for group in found if isinstance(group.action, bpy.types.Action)})
    rewrites, incomplete = [], []
    for group in found:
        if group.missing() and group.prop == QUATERNION:
            incomplete.append(f"{group.label} without channel {group.missing()} (not keyed, or not editable)")
            continue
        rewrite = plan(group, whole_curves, users.get(group.action, []))
        if rewrite is not None:
            rewrites.append(rewrite)
    skipped = f"skipped {'; '.join(incomplete)}" if incomplete else ""
    return rewrites, skipped, len(found) - len(incomplete)


def summary(rewrites: list[anim_data.GroupEdit]) -> str:
    """E.g. "2 quaternion keys flipped, 1 Euler key unwound" ("" for none)."""
    counts = {QUATERNION: 0, EULER: 0}
    for rewrite in rewrites:
        counts[rewrite.group.prop] += rewrite.keys
    parts = [f"{count} {noun} key{'s' if count != 1 else ''} {verb}" for (noun, verb), count in
             ((("quaternion", "flipped"), counts[QUATERNION]), (("Euler", "unwound"), counts[EULER])) if count]
    return ", ".join(parts)


class KEYRIG_OT_quaternion_continuity(_RotationOperator, bpy.types.Operator):
    """Flip the sign of whole quaternion keys so that each turns the short way from the key before
    (every key's rotation stays as it is)"""

    bl_idname = "keyrig.quaternion_continuity"
    bl_label = "Quaternion Continuity"
    prop = QUATERNION


class KEYRIG_OT_euler_continuity(_RotationOperator, bpy.types.Operator):
    """Take out whole turns and flipped solutions between Euler keys so that each turns the short
    way from the key before (every key's rotation stays as it is)"""

    bl_idname = "keyrig.euler_continuity"
    bl_label = "Euler Continuity"
    prop = EULER


CLASSES = (KEYRIG_OT_quaternion_continuity, KEYRIG_OT_euler_continuity)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
