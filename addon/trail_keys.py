"""Moving a trail's key point: the location keys of an object or a pose bone at one frame, changed
so that its world position at that frame moves by a world-space offset, through every parent.

The position is affine in the tip's own location, so where the keys alone give the path
(``trails.inexact`` is "") one solve with core.trail's location Jacobian is exact. Elsewhere the
Jacobian is measured through the depsgraph and Newton steps correct the keys until the evaluated
position is within ``TOLERANCE`` of the scene's scale of the goal.

``find`` checks everything first and raises ``Refusal``; ``solve`` computes the change without
writing a key the caller could not take back (``KeyMove.restore`` puts every key back as it was).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import bpy
import numpy as np

from . import anim_data, curve_modes, trails
from .core import trail
from .core.interpolation import KEY_SNAP
from .deform_operators import Refusal, check_editable, object_named

#: The evaluated position must come within this fraction of the scene's scale of the goal.
TOLERANCE = 1e-5
#: Newton steps at most where the depsgraph is stepped.
_STEPS = 12
_KEY_FIELDS = ("co", "handle_left", "handle_right")


@dataclass
class KeyMove:
    """The three location keys at one frame of one object or pose bone."""

    obj: bpy.types.Object
    bone: str
    frame: float
    fcurves: list
    indices: list[int]
    saved: list[dict[str, np.ndarray]]
    #: Per curve, the KeyRig mode and options it is still planned in (curve_modes), or None.
    replans: list = dataclasses.field(default_factory=list)
    scale: float = 1.0
    #: Set by prepare(): the world position at the frame before the move, d(position)/d(location)
    #: there, and why the keys alone do not give the path ("" when they do).
    start: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    how: str = ""

    @property
    def label(self) -> str:
        return f"'{self.obj.name}' bone '{self.bone}'" if self.bone else f"'{self.obj.name}'"

    def shift(self, change: np.ndarray) -> None:
        """Each channel's key value and both its handles' values moved by ``change`` (one per
        channel) from where they were found; ``update()`` then recomputes automatic handles."""
        for fcurve, index, saved, amount in zip(self.fcurves, self.indices, self.saved, change.tolist()):
            points = fcurve.keyframe_points
            for name in _KEY_FIELDS:
                values = saved[name].astype(np.float64)
                values[2 * index + 1] += amount
                points.foreach_set(name, values.astype(np.float32))
            fcurve.update()
        _replanned(self.fcurves, self.replans)
        self.obj.animation_data.action.update_tag()

    def restore(self) -> None:
        """Every key and handle of the curves exactly as found, bit for bit."""
        for fcurve, saved in zip(self.fcurves, self.saved):
            for name in _KEY_FIELDS:
                fcurve.keyframe_points.foreach_set(name, saved[name])
        self.obj.animation_data.action.update_tag()


def _replanned(fcurves: list, replans: list) -> None:
    """Each curve still planned in a KeyRig mode planned again from its keys as they are now, so
    it stays exactly that spline (the others keep their handles, moved with their keys)."""
    for fcurve, replan in zip(fcurves, replans):
        if replan is not None:
            curve_modes.replan(fcurve, *replan)


def read_points(fcurve: bpy.types.FCurve) -> dict[str, np.ndarray]:
    """Every key's co and handles as stored (float32, flat)."""
    out = {}
    for name in _KEY_FIELDS:
        out[name] = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
        fcurve.keyframe_points.foreach_get(name, out[name])
    return out


def _owner(obj: bpy.types.Object, bone: str) -> bpy.types.bpy_struct:
    if not bone:
        return obj
    if obj.type != "ARMATURE":
        raise Refusal(f"'{obj.name}' is not an armature, so it has no bone '{bone}'")
    pose_bone = obj.pose.bones.get(bone)
    if pose_bone is None:
        raise Refusal(f"'{obj.name}' has no bone called '{bone}'")
    if pose_bone.bone.use_connect:
        raise Refusal(f"bone '{bone}' is connected to its parent, so it cannot translate: "
                      "untick Connected in its Relations, or move its parent")
    return pose_bone


@dataclass
class _Keyed:
    """An object or pose bone whose keys a trail edit changes, checked editable."""

    obj: bpy.types.Object
    owner: bpy.types.bpy_struct
    label: str
    prefix: str
    fcurves: list
    clock: tuple[float, float] | None

    def action_frame(self, frame: float) -> float:
        """The action's frame playing at scene frame ``frame``."""
        return frame if self.clock is None else (frame - self.clock[1]) / self.clock[0]


def _keyed(name: str, bone: str, frame: float) -> _Keyed:
    if not np.isfinite(frame):
        raise Refusal(f"The frame must be a number, got {frame}")
    obj = object_named(name)
    check_editable(obj)
    owner = _owner(obj, bone)
    label = f"bone '{bone}' of '{obj.name}'" if bone else f"'{obj.name}'"
    action, fcurves, why = anim_data.assigned_action(obj)
    if action is None or not fcurves:
        raise Refusal(f"{label} has no keys: {why}")
    if action.library is not None or not action.is_editable:
        raise Refusal(f"action '{action.name}' is linked from a library and cannot be changed here")
    prefix = trails.nodes(obj, bone)[-1].prefix if bone else ""
    return _Keyed(obj, owner, label, prefix, fcurves, anim_data.tweak_clock(obj))


def _check_unlocked(fcurve: bpy.types.FCurve) -> None:
    if fcurve.lock or (fcurve.group is not None and fcurve.group.lock):
        raise Refusal(f"{anim_data.curve_label(fcurve)} is locked")


def find(scene: bpy.types.Scene, name: str, bone: str, frame: float) -> KeyMove:
    """The location keys of object ``name`` (its bone ``bone``) at scene frame ``frame``, checked
    movable. Refusal saying why not."""
    keyed = _keyed(name, bone, frame)
    obj, owner, label = keyed.obj, keyed.owner, keyed.label
    locked = [axis for axis, lock in zip("XYZ", owner.lock_location) if lock]
    if locked:
        raise Refusal(f"{label} has its {', '.join(locked)} location locked")
    key_frame = keyed.action_frame(frame)
    fcurves = keyed.fcurves
    path = keyed.prefix + "location"
    channels = {fcurve.array_index: fcurve for fcurve in fcurves if fcurve.data_path == path}
    found, indices, missing = [], [], []
    saved = []
    for axis in range(3):
        fcurve = channels.get(axis)
        points = read_points(fcurve) if fcurve is not None else {"co": np.zeros(0)}
        near = np.flatnonzero(np.abs(points["co"][::2] - key_frame) < KEY_SNAP)
        if not len(near):
            missing.append("XYZ"[axis])
            continue
        _check_unlocked(fcurve)
        found.append(fcurve)
        indices.append(int(near[0]))
        saved.append(points)
    if missing:
        raise Refusal(f"{label} has no key at frame {frame:g} on location {', '.join(missing)}: "
                      "key all three location channels there first")
    return KeyMove(obj, bone, frame, found, indices, saved, [curve_modes.still_planned(fcurve) for fcurve in found])


@dataclass
class KeySlide:
    """The keys of an object's or pose bone's transform channels at one frame, slid together to
    another frame between the keys before and after (the pose at the key moves in time)."""

    obj: bpy.types.Object
    label: str
    frame: float
    fcurves: list
    indices: list[int]
    saved: list[dict[str, np.ndarray]]
    #: The scene frames the key may slide to, exclusive: its neighbouring keys on those channels.
    low: float
    high: float
    clock: tuple[float, float] | None
    #: Per curve, the KeyRig mode and options it is still planned in (curve_modes), or None.
    replans: list

    def slide(self, frame: float) -> float:
        """The keys (and their handles, by the same time) moved to scene frame ``frame``, clamped
        within a frame of the neighbouring keys; the frame they are at."""
        frame = float(np.clip(frame, self.low + 1.0, self.high - 1.0))
        scale = 1.0 if self.clock is None else self.clock[0]
        shift = (frame - self.frame) / scale
        for fcurve, index, saved in zip(self.fcurves, self.indices, self.saved):
            for name in _KEY_FIELDS:
                values = saved[name].astype(np.float64)
                values[2 * index] += shift
                fcurve.keyframe_points.foreach_set(name, values.astype(np.float32))
            fcurve.update()
        _replanned(self.fcurves, self.replans)
        self.obj.animation_data.action.update_tag()
        return frame

    def restore(self) -> None:
        """Every key and handle of the curves exactly as found, bit for bit."""
        for fcurve, saved in zip(self.fcurves, self.saved):
            for name in _KEY_FIELDS:
                fcurve.keyframe_points.foreach_set(name, saved[name])
        self.obj.animation_data.action.update_tag()


#: The transform properties whose keys slide together.
_SLID = ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle", "scale")


def find_slide(name: str, bone: str, frame: float) -> KeySlide:
    """The keys at scene frame ``frame`` of the object's (its bone's) transform channels, checked
    slidable: unlocked, with room for at least one frame either way. Refusal saying why not."""
    keyed = _keyed(name, bone, frame)
    key_frame = keyed.action_frame(frame)
    wanted = {keyed.prefix + prop for prop in _SLID}
    found, indices, saved, low, high = [], [], [], -np.inf, np.inf
    for fcurve in keyed.fcurves:
        if fcurve.data_path not in wanted:
            continue
        points = read_points(fcurve)
        frames = points["co"][::2].astype(np.float64)
        near = np.flatnonzero(np.abs(frames - key_frame) < KEY_SNAP)
        if not len(near):
            continue
        _check_unlocked(fcurve)
        index = int(near[0])
        found.append(fcurve)
        indices.append(index)
        saved.append(points)
        low = max(low, frames[index - 1]) if index > 0 else low
        high = min(high, frames[index + 1]) if index + 1 < len(frames) else high
    if not found:
        raise Refusal(f"{keyed.label} has no transform key at frame {frame:g}")
    if keyed.clock is not None:
        low, high = low * keyed.clock[0] + keyed.clock[1], high * keyed.clock[0] + keyed.clock[1]
    if high - low < 2.0 + 1e-6:
        raise Refusal(f"the key of {keyed.label} at frame {frame:g} has no free frame between its neighbours")
    return KeySlide(keyed.obj, keyed.label, frame, found, indices, saved, low, high, keyed.clock,
                    [curve_modes.still_planned(fcurve) for fcurve in found])


def _evaluated(move: KeyMove, context: bpy.types.Context) -> np.ndarray:
    scene = context.scene
    whole = int(np.floor(move.frame))
    scene.frame_set(whole, subframe=move.frame - whole)
    return trails.world_position(move.obj, move.bone, context.view_layer.depsgraph)


def _exact_jacobian(move: KeyMove) -> np.ndarray | None:
    """core.trail's location Jacobian at the frame, or None when the keys alone do not give the
    path."""
    if move.how:
        return None
    try:
        chain = trails.links(move.obj, move.bone, np.array([move.frame]))
    except ValueError as error:
        move.how = str(error)
        return None
    return trail.location_jacobian(chain, 0)


def _change(move: KeyMove, offset: np.ndarray) -> np.ndarray:
    """The location change the Jacobian gives for ``offset``; Refusal when it is singular."""
    if np.linalg.cond(move.jacobian) > 1e8:
        why = ("its position there does not follow its location keys along some axis (its constraints hold it)"
               if move.how else "its parents scale its location to nothing along some axis")
        raise Refusal(f"{move.label} cannot move there at frame {move.frame:g}: {why}")
    return np.linalg.solve(move.jacobian, offset)


def prepare(move: KeyMove, context: bpy.types.Context) -> None:
    """The position at the frame and how it moves with the location, before any change: from the
    keys when they give the path, else measured through the depsgraph by moving each channel a
    step of the scene's scale. The keys and the scene's frame are as they were after."""
    scene = context.scene
    current, subframe = scene.frame_current, scene.frame_subframe
    try:
        move.start = _evaluated(move, context)
        move.scale = max(1.0, float(np.linalg.norm(move.start)))
        move.how = trails.inexact(move.obj, move.bone)
        move.jacobian = _exact_jacobian(move)
        if move.jacobian is None:
            step = 1e-3 * move.scale
            move.jacobian = np.empty((3, 3))
            for axis in range(3):
                probe = np.zeros(3)
                probe[axis] = step
                move.shift(probe)
                move.jacobian[:, axis] = (_evaluated(move, context) - move.start) / step
            move.restore()
    finally:
        scene.frame_set(current, subframe=subframe)


def preview(move: KeyMove, offset: np.ndarray) -> np.ndarray:
    """The keys moved by the Jacobian's change for ``offset`` (exact where the keys give the path,
    a first step elsewhere, for live dragging): the location change."""
    change = _change(move, offset)
    move.shift(change)
    return change


def solve(move: KeyMove, offset: np.ndarray, context: bpy.types.Context) -> tuple[np.ndarray, str]:
    """Move the keys so the world position at the frame moves by ``offset``: ``(location change,
    how)``; how is "" when the keys alone gave it, else a note that it was solved by stepping.
    The scene's frame is restored. Refusal (every key restored) when it cannot converge."""
    try:
        if move.jacobian is None:
            prepare(move, context)
        move.scale = max(move.scale, float(np.linalg.norm(offset)))
        change = preview(move, offset)
        if not move.how:
            return change, ""
        return _newton(move, offset, change, context), "solved by stepping the depsgraph: " + move.how
    except Refusal:
        move.restore()
        raise


def _newton(move: KeyMove, offset: np.ndarray, change: np.ndarray, context: bpy.types.Context) -> np.ndarray:
    """Newton steps with the measured Jacobian from the first ``change`` (already made) until the
    evaluated position is within TOLERANCE of the goal. The scene's frame is restored."""
    scene = context.scene
    current, subframe = scene.frame_current, scene.frame_subframe
    goal = move.start + offset
    try:
        for _ in range(_STEPS):
            error = goal - _evaluated(move, context)
            if np.linalg.norm(error) <= TOLERANCE * move.scale:
                return change
            change = change + np.linalg.solve(move.jacobian, error)
            move.shift(change)
    finally:
        scene.frame_set(current, subframe=subframe)
    raise Refusal(f"{move.label} did not reach the offset at frame {move.frame:g}: its constraints "
                  f"keep it {np.linalg.norm(error):.3g} away after {_STEPS} corrections")
