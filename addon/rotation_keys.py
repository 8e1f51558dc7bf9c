"""``keyrig.quaternion_continuity`` and ``keyrig.euler_continuity``: rotation keys that take the
short way between keys, every key's rotation unchanged (the maths is ``core.rotation``).

Both work on channel groups: the four channels of a ``rotation_quaternion`` (the three of a
``rotation_euler``) of one object or pose bone, in one action.  A key is rewritten as a whole,
value and both handles, by the same sign change and offset on each channel, so its tangents turn
with it.  ``keyrig.interpolate`` runs both first on the groups in its scope (its
``quaternion_continuity`` and ``euler_continuity`` options).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import bpy
import numpy as np
from bpy.props import EnumProperty

from . import anim_data
from .core import rotation
from .core.interpolation import Keys

#: The properties whose channels are fixed, and how many channels each has.
QUATERNION, EULER = "rotation_quaternion", "rotation_euler"
_WIDTH = {QUATERNION: 4, EULER: 3}
_CHANNEL_NAMES = {QUATERNION: "WXYZ", EULER: "XYZ"}


@dataclass
class Group:
    """The channels of one rotation property in one action (``fcurves[i]`` is channel i, or None
    when it is not in scope)."""

    action: bpy.types.ID
    data_path: str
    fcurves: list

    @property
    def prop(self) -> str:
        return self.data_path.rpartition(".")[2]

    @property
    def label(self) -> str:
        return f'{self.data_path} in "{self.action.name}"'

    def missing(self) -> str:
        return ", ".join(_CHANNEL_NAMES[self.prop][index] for index, fcurve in enumerate(self.fcurves) if fcurve is None)


def groups(fcurves: list[bpy.types.FCurve], prop: str) -> list[Group]:
    """The ``prop`` groups (``rotation_quaternion`` or ``rotation_euler``) among ``fcurves``, of
    objects and pose bones alike, in the order their first channel comes."""
    found: dict[tuple[int, str], Group] = {}
    width = _WIDTH[prop]
    for fcurve in fcurves:
        path = fcurve.data_path
        if (path == prop or path.endswith("." + prop)) and 0 <= fcurve.array_index < width:
            key = (fcurve.id_data.as_pointer(), path)
            if key not in found:
                found[key] = Group(fcurve.id_data, path, [None] * width)
            found[key].fcurves[fcurve.array_index] = fcurve
    return list(found.values())


def euler_order(group: Group, users: list[bpy.types.ID]) -> str | None:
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


@dataclass
class Rewrite:
    """A group's channels (those in scope) before and after, ready to write."""

    group: Group
    fcurves: list[bpy.types.FCurve]
    before: list[Keys]
    after: list[Keys]
    keys: int


def _rewritten(keys: Keys, changed: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> Keys:
    """``keys`` with the ``changed`` keys' values and handle values mapped by v -> scale·v + offset."""
    result = Keys(**{field.name: getattr(keys, field.name).copy() for field in dataclasses.fields(Keys)})
    for name in ("co", "handle_left", "handle_right"):
        values = getattr(result, name)
        values[changed, 1] = scale[changed] * values[changed, 1] + offset[changed]
    return result


def plan(group: Group, whole_curves: bool, users: list[bpy.types.ID]) -> Rewrite | None:
    """The group's keys rewritten the short way, or None when none needs it.  An Euler group with
    channels out of scope has whole turns taken out of each channel it has (right for every
    order); a quaternion group must be whole.  ValueError naming the group when its channels are
    keyed on different frames."""
    present = [index for index, fcurve in enumerate(group.fcurves) if fcurve is not None]
    before = [anim_data.read_keys(group.fcurves[index]) for index in present]
    names = [_CHANNEL_NAMES[group.prop][index] for index in present]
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
    return Rewrite(group, [group.fcurves[index] for index in present], before, after, int(changed.sum()))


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
        write(rewrites)
        keys = sum(rewrite.keys for rewrite in rewrites)
        message = (f"{self.bl_label}: {keys} key{'s' if keys != 1 else ''} rewritten in {len(rewrites)} of "
                   f"{count} {self.prop} group{'s' if count != 1 else ''}")
        self.report({"INFO"}, message + (f"; {skipped}" if skipped else ""))
        return {"FINISHED"}


def fix(curves: anim_data.CurveSet, whole_curves: bool, prop: str) -> tuple[list[Rewrite], str, int]:
    """``(rewrites, skipped, groups)`` for the ``prop`` groups among ``curves``: every rewrite
    planned before any is written (ValueError naming a group keyed on different frames), the
    groups left alone and why, and how many whole groups there were."""
    found = groups(curves.fcurves, prop)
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


def write(rewrites: list[Rewrite], undo: bool = False) -> None:
    """Write the rewritten keys (with ``undo``, put the keys back as they were)."""
    for rewrite in rewrites:
        for fcurve, after, before in zip(rewrite.fcurves, rewrite.after, rewrite.before):
            if undo:
                after, before = before, after
            anim_data.write_keys(fcurve, after, before, selection=False)
    anim_data.tag_changed({rewrite.group.action for rewrite in rewrites})


def summary(rewrites: list[Rewrite]) -> str:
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
