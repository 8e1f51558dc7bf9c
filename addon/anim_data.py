"""Portable animation-data access: the one module that knows how Blender versions differ.

Blender 4.2 keeps an action's F-curves in ``Action.fcurves``; 4.4+ nests them in slots, layers,
strips and channelbags; 5.0 removed ``Action.fcurves``.  Which model applies is detected once, by
RNA feature detection rather than version numbers.  Keys move in and out in bulk through
``foreach_get``/``foreach_set`` as ``core.interpolation.Keys`` arrays, never key by key.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bpy
import numpy as np

from .core import pipeline
from .core.interpolation import HANDLE_AUTO_CLAMPED, INTERPOLATION_BEZIER, Keys
from .core.interpolation.batch import WholeCurves

LAYERED_ACTIONS = "layers" in bpy.types.Action.bl_rna.properties
#: Blender 5.0 moved a bone's selection from the Bone to the PoseBone.
POSE_BONE_SELECT = "select" in bpy.types.PoseBone.bl_rna.properties

_DISCRETE_TYPES = {"BOOLEAN", "INT", "ENUM"}


def action_fcurves(action: bpy.types.Action, slot: bpy.types.bpy_struct | None) -> list[bpy.types.FCurve]:
    """The F-curves ``slot`` animates in ``action`` (every F-curve of a 4.2 action).

    Reading never creates data: no ``ensure=True``, so a slot without a channelbag gives ``[]``.
    """
    if not LAYERED_ACTIONS:
        return list(action.fcurves)
    if slot is None:
        return []
    fcurves: list[bpy.types.FCurve] = []
    for layer in action.layers:
        for strip in layer.strips:
            channelbag = strip.channelbag(slot)
            if channelbag is not None:
                fcurves.extend(channelbag.fcurves)
    return fcurves


def every_fcurve(action: bpy.types.Action) -> list[bpy.types.FCurve]:
    """Every F-curve of ``action``, in every slot (a 4.2 action's own list)."""
    if not LAYERED_ACTIONS:
        return list(action.fcurves)
    return [fcurve for layer in action.layers for strip in layer.strips
            for channelbag in strip.channelbags for fcurve in channelbag.fcurves]


def assigned_action(animated: bpy.types.ID) -> tuple[bpy.types.Action | None, list[bpy.types.FCurve], str]:
    """``(action, fcurves, why_empty)`` for what ``animated`` plays: its action (the tweaked one in
    NLA tweak mode) and the assigned slot's F-curves; ``why_empty`` says why there are none."""
    animation = getattr(animated, "animation_data", None)
    if animation is None or animation.action is None:
        return None, [], f'"{animated.name}" has no action'
    action = animation.action
    slot = animation.action_slot if LAYERED_ACTIONS else None
    if LAYERED_ACTIONS and slot is None:
        return action, [], f'"{animated.name}" has action "{action.name}" but no slot assigned'
    fcurves = action_fcurves(action, slot)
    return action, fcurves, "" if fcurves else f'action "{action.name}" has no F-curves for "{animated.name}"'


def bone_selected(pose_bone: bpy.types.PoseBone) -> bool:
    """Whether the pose bone is selected (in Pose Mode), in every Blender."""
    return pose_bone.select if POSE_BONE_SELECT else pose_bone.bone.select


def curve_label(fcurve: bpy.types.FCurve) -> str:
    """E.g. 'location[2] in "CubeAction"', for messages."""
    return f'{fcurve.data_path}[{fcurve.array_index}] in "{fcurve.id_data.name}"'


def _property_type(animated: bpy.types.ID, data_path: str) -> str | None:
    """The RNA type ('FLOAT', 'INT', ...) of the property at ``data_path``, or None if unresolvable."""
    try:
        value = animated.path_resolve(data_path)
    except ValueError:
        return None
    if data_path.endswith('"]'):
        # Custom properties have no RNA definition: their Python value tells the type.
        return "BOOLEAN" if isinstance(value, bool) else "INT" if isinstance(value, int) else "FLOAT"
    parent_path, _, identifier = data_path.rpartition(".")
    owner = animated.path_resolve(parent_path) if parent_path else animated
    definition = owner.bl_rna.properties.get(identifier)
    return definition.type if definition is not None else None


def is_discrete(fcurve: bpy.types.FCurve, users: list[bpy.types.ID]) -> bool:
    """True if the animated property is a bool, int or enum (keys there must not be tweened)."""
    for animated in users:
        kind = _property_type(animated, fcurve.data_path)
        if kind is not None:
            return kind in _DISCRETE_TYPES
    return False


def action_users(actions: set[bpy.types.Action]) -> dict[bpy.types.Action, list[bpy.types.ID]]:
    """The IDs that use each action (to resolve what its F-curves animate)."""
    return {action: list(users) for action, users in bpy.data.user_map(subset=actions).items()}


@dataclass
class CurveSet:
    """F-curves gathered for an operator, with the ones it must not touch counted by reason.

    ``clocks`` maps an F-curve (by ``as_pointer()``) played through the strip being tweaked in
    NLA tweak mode to ``(scale, offset)``: its key at action frame t shows at scene frame
    scale·t + offset.  Curves not in it play in scene time."""

    fcurves: list[bpy.types.FCurve] = field(default_factory=list)
    skipped: dict[str, int] = field(default_factory=dict)
    skipped_curves: list[tuple[str, str]] = field(default_factory=list)
    """``(curve_label, reason)`` of every F-curve counted in ``skipped``."""
    notes: list[str] = field(default_factory=list)
    clocks: dict[int, tuple[float, float]] = field(default_factory=dict)
    actions: set[bpy.types.Action] = field(default_factory=set)
    """The actions the kept F-curves belong to (what tag_changed must tag once they change)."""

    def skip(self, reason: str, fcurve: bpy.types.FCurve) -> None:
        self.skipped[reason] = self.skipped.get(reason, 0) + 1
        self.skipped_curves.append((curve_label(fcurve), reason))

    def skipped_text(self) -> str:
        """E.g. "skipped 2 locked F-curves, 1 F-curve with modifiers" ("" if none was skipped)."""
        parts = []
        for reason, count in sorted(self.skipped.items()):
            noun = "F-curve" if count == 1 else "F-curves"
            parts.append(f"{count} {noun} {reason}" if reason.startswith("with ") else f"{count} {reason} {noun}")
        return f"skipped {', '.join(parts)}" if parts else ""


#: The scopes of the key tools that change values (interpolate, the rotation fixes).
KEY_SCOPES = (
    ("AUTO", "Auto", "Selected keys in an animation editor; every key of the selected objects elsewhere"),
    ("SELECTED_KEYS", "Selected Keys", "Selected keys on the visible, editable F-curves of the animation editor"),
    ("OBJECTS", "Selected Objects", "Every key of the selected objects' F-curves"),
)


def key_tool_poll(tool: type, context: bpy.types.Context) -> bool:
    """The poll of a key tool working in KEY_SCOPES: keys in an animation editor, or selected
    objects; otherwise it says so (``tool.poll_message_set``)."""
    if getattr(context, "editable_fcurves", None) is not None or context.selected_objects:
        return True
    tool.poll_message_set("Select keys in the Graph Editor or Dope Sheet, or select animated objects")
    return False


def editable_curves(
    candidates: list[bpy.types.FCurve],
    actions_users: dict | None = None,
    retiming: bool = False,
    owners: list[bpy.types.ID] | None = None,
) -> CurveSet:
    """Filter ``candidates`` to the F-curves a key tool may change, counting the rest by reason:
    drivers, linked or library-overridden actions, locked curves or groups, and, unless
    ``retiming``, muted and hidden curves and discrete channels.  A retime changes when keys
    happen, never their values, so discrete (bool/int/enum), muted and hidden channels move with
    everything else.  ``owners``: the candidates' ``id_data``, when the caller has them already."""
    result = CurveSet()
    if owners is None:
        owners = [fcurve.id_data for fcurve in candidates]
    actions = {owner for owner in owners if isinstance(owner, bpy.types.Action)}
    users = actions_users if actions_users is not None else action_users(actions)
    editable = {action: action.library is None and action.is_editable for action in actions}
    # The channels of one vector (location[0..2]) share a data path, and so a type.
    discrete: dict[tuple[bpy.types.Action, str], bool] = {}
    seen: set[int] = set()
    for fcurve, action in zip(candidates, owners):
        # The same F-curve can be reached twice (two objects sharing one action): change it once.
        pointer = fcurve.as_pointer()
        if pointer in seen:
            continue
        seen.add(pointer)
        if action not in editable:
            result.skip("driver", fcurve)
        elif not editable[action]:
            result.skip("linked", fcurve)
        elif fcurve.lock or (fcurve.group is not None and fcurve.group.lock):
            result.skip("locked", fcurve)
        elif retiming:
            result.fcurves.append(fcurve)
            result.actions.add(action)
        elif fcurve.mute:
            result.skip("muted", fcurve)
        elif fcurve.hide:
            result.skip("hidden", fcurve)
        else:
            key = (action, fcurve.data_path)
            if key not in discrete:
                discrete[key] = is_discrete(fcurve, users.get(action, []))
            if discrete[key]:
                result.skip("discrete (bool/int/enum)", fcurve)
            else:
                result.fcurves.append(fcurve)
                result.actions.add(action)
    return result


def tweak_clock(animated: bpy.types.ID) -> tuple[float, float] | None:
    """``(scale, offset)`` taking the tweaked strip's action frames to scene frames while
    ``animated`` is in NLA tweak mode, or None.  Blender's own mapping
    (``nla_tweak_strip_time_to_scene``, what its key editors use) is affine; it is read at two
    frames far apart so float32 rounding in it barely touches the scale."""
    animation = animated.animation_data
    if animation is None or not animation.use_tweak_mode:
        return None
    start, end = (animation.nla_tweak_strip_time_to_scene(frame) for frame in (0.0, _CLOCK_SPAN))
    return (end - start) / _CLOCK_SPAN, start


#: The frames tweak_clock reads Blender's mapping at: 0 and this (a power of two, exact).
_CLOCK_SPAN = 1024.0


def channel_matcher(pattern: str):
    """``matches(data_path, array_index)``: True when ``pattern`` matches the path
    (``pose.bones["arm*"].*``) or the channel (``location[2]``).  Only ``*`` (anything) and ``?``
    (one character) are wildcards: brackets and quotes are a data path's own."""
    matched = pipeline.wildcard(pattern)

    def matches(data_path: str, array_index: int) -> bool:
        return matched(data_path) or matched(f"{data_path}[{array_index}]")

    return matches


#: The vector properties whose channels form a group, and their channels' names by array index.
CHANNEL_NAMES = {"location": "XYZ", "rotation_euler": "XYZ", "rotation_quaternion": "WXYZ",
                 "rotation_axis_angle": "WXYZ", "scale": "XYZ"}


@dataclass
class ChannelGroup:
    """The channels of one vector property of an object or pose bone in one action (``fcurves[i]``
    is channel i, or None when it is not in scope)."""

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
        """The channels not in scope, e.g. "W, Z" ("" when the group is whole)."""
        return ", ".join(CHANNEL_NAMES[self.prop][index] for index, fcurve in enumerate(self.fcurves) if fcurve is None)


def is_channel_of(fcurve: bpy.types.FCurve, prop: str) -> bool:
    """True when ``fcurve`` animates vector property ``prop`` of an object or a pose bone
    (``location``, ``pose.bones["arm"].location``)."""
    return fcurve.data_path == prop or fcurve.data_path.endswith("." + prop)


def channel_groups(fcurves: list[bpy.types.FCurve], prop: str) -> list[ChannelGroup]:
    """The groups of vector property ``prop`` (a key of CHANNEL_NAMES) among ``fcurves``, of objects
    and pose bones alike (``location``, ``pose.bones["arm"].location``), in the order their first
    channel comes."""
    found: dict[tuple[int, str], ChannelGroup] = {}
    width = len(CHANNEL_NAMES[prop])
    for fcurve in fcurves:
        path = fcurve.data_path
        if is_channel_of(fcurve, prop) and 0 <= fcurve.array_index < width:
            key = (fcurve.id_data.as_pointer(), path)
            if key not in found:
                found[key] = ChannelGroup(fcurve.id_data, path, [None] * width)
            found[key].fcurves[fcurve.array_index] = fcurve
    return list(found.values())


@dataclass
class GroupEdit:
    """A group's channels (those in scope) before and after a change, ready to write."""

    group: ChannelGroup
    fcurves: list[bpy.types.FCurve]
    before: list[Keys]
    after: list[Keys]
    keys: int
    """How many keys (of each channel) change."""


def write_edits(edits: list[GroupEdit], undo: bool = False) -> None:
    """Write the edited keys (with ``undo``, put them back as they were)."""
    for edit in edits:
        for fcurve, after, before in zip(edit.fcurves, edit.after, edit.before):
            if undo:
                after, before = before, after
            write_keys(fcurve, after, before, selection=False)
    tag_changed({edit.group.action for edit in edits})


def scene_ids(scene: bpy.types.Scene, exclude: str = "") -> list[bpy.types.ID]:
    """Every ID a scene plays animation from: the scene, its world, each object but those named in
    ``exclude`` (comma-separated), with its data (a camera's lens, a light's power), shape keys and
    materials, and the node trees of worlds and materials; each once, in that order."""
    excluded = {name.strip() for name in exclude.split(",") if name.strip()}
    found: dict[int, bpy.types.ID] = {}

    def add(animated: bpy.types.ID | None) -> None:
        if animated is not None and animated.as_pointer() not in found:
            found[animated.as_pointer()] = animated
            add(getattr(animated, "node_tree", None))

    add(scene)
    add(scene.world)
    for obj in scene.objects:
        if obj.name in excluded:
            continue
        add(obj)
        add(obj.data)
        add(getattr(obj.data, "shape_keys", None))
        for slot in obj.material_slots:
            add(slot.material)
    return list(found.values())


def gather(
    context: bpy.types.Context, scope: str, exclude: str = "", retiming: bool = False, channels: str = ""
) -> tuple[CurveSet | None, bool, str]:
    """The F-curves a key tool works on: ``(curves, whole_curves, problem)``.

    ``scope``: SELECTED_KEYS (the animation editor's visible, editable F-curves; only their selected
    keys count), OBJECTS (every key of the selected objects' animation), SCENE (every object in the
    scene but those named in ``exclude``, comma-separated), or AUTO (SELECTED_KEYS in an animation
    editor, OBJECTS elsewhere, e.g. in background scripts).  ``whole_curves`` says every key
    counts; ``curves`` is None when there is nothing to work on, and ``problem`` says why.
    SCENE takes every ID the scene animates (scene_ids), not only its objects.  ``retiming`` keeps
    discrete and muted channels (see editable_curves).  ``channels``, for OBJECTS and SCENE: only
    the F-curves whose data path (``location``) or channel (``location[2]``) it matches, ``*`` and
    ``?`` its only wildcards (see ``channel_matcher``).  Curves of a strip in NLA tweak mode get
    their clock (CurveSet.clocks).
    """
    editor_curves = getattr(context, "editable_fcurves", None)
    if scope == "AUTO":
        scope = "SELECTED_KEYS" if editor_curves is not None else "OBJECTS"
    if scope == "SELECTED_KEYS":
        if editor_curves is None:
            return None, False, "no animation editor here; use the Selected Objects scope"
        candidates = list(editor_curves)
        owners = [fcurve.id_data for fcurve in candidates]
        users = action_users({owner for owner in owners if isinstance(owner, bpy.types.Action)})
        curves = editable_curves(candidates, users, retiming, owners)
        # An action being tweaked in the NLA plays through its strip's clock.
        clocks = {}
        for action in curves.actions:
            for animated in users.get(action, []):
                animation = getattr(animated, "animation_data", None)
                if animation is not None and animation.use_tweak_mode and animation.action == action:
                    clocks[action] = tweak_clock(animated)
                    break
        if clocks:
            for fcurve in curves.fcurves:
                if fcurve.id_data in clocks:
                    curves.clocks[fcurve.as_pointer()] = clocks[fcurve.id_data]
        return curves, False, ""
    if scope == "OBJECTS":
        objects = list(context.selected_objects)
        if not objects:
            return None, True, "no objects selected"
    else:
        objects = scene_ids(context.scene, exclude)
    candidates: list[bpy.types.FCurve] = []
    reasons = []
    clocks: dict[int, tuple[float, float]] = {}
    for animated in objects:
        _, fcurves, why_empty = assigned_action(animated)
        candidates.extend(fcurves)
        clock = tweak_clock(animated)
        if clock is not None:
            for fcurve in fcurves:
                clocks.setdefault(fcurve.as_pointer(), clock)
        if why_empty:
            reasons.append(why_empty)
    if channels:
        matches = channel_matcher(channels)
        candidates = [fcurve for fcurve in candidates if matches(fcurve.data_path, fcurve.array_index)]
        if not candidates:
            reasons.append(f"no F-curve matches the channels {channels!r}")
    if not candidates and scope == "OBJECTS":
        return None, True, "; ".join(reasons)
    curves = editable_curves(candidates, retiming=retiming)
    curves.notes.extend(reasons)
    kept = {fcurve.as_pointer() for fcurve in curves.fcurves}
    curves.clocks = {pointer: clock for pointer, clock in clocks.items() if pointer in kept}
    return curves, True, ""


_VECTOR_FIELDS = ("co", "handle_left", "handle_right")
_ENUM_FIELDS = ("interpolation", "easing", "handle_left_type", "handle_right_type")


def read_keys(fcurve: bpy.types.FCurve, skip: tuple[str, ...] = ()) -> Keys:
    """Every key of ``fcurve`` as float64/int/bool arrays, in one ``foreach_get`` per attribute.
    The enum and selection attributes named in ``skip`` are not read (each read is a pass over
    every key): they come back zero, for a caller that neither uses nor writes them."""
    points = fcurve.keyframe_points
    return _read_keys([points], [0, len(points)], skip)


def read_shape(fcurve: bpy.types.FCurve) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What the curve's shape depends on, and only that: (co, handle_left, handle_right), each
    (n, 2) float32, and interpolation (n,) int32, one ``foreach_get`` each."""
    points = fcurve.keyframe_points
    count = len(points)
    vectors = []
    for name in _VECTOR_FIELDS:
        buffer = np.empty(2 * count, dtype=np.float32)
        points.foreach_get(name, buffer)
        vectors.append(buffer.reshape(count, 2))
    interpolation = np.empty(count, dtype=np.int32)
    points.foreach_get("interpolation", interpolation)
    return (*vectors, interpolation)


def write_keys(
    fcurve: bpy.types.FCurve, keys: Keys, before: Keys, selection: bool = True, unread: tuple[str, ...] = ()
) -> None:
    """Make ``fcurve``'s keys ``keys``, given that they are ``before`` now (as read_keys gave them).

    Only attributes that differ are written (each costs a pass over every key), never those
    ``unread`` (read_keys' ``skip``: the caller keeps them as they are).  Handle types go in with
    the handles, before ``update()``, so FREE and ALIGNED handles survive it; ``update()``
    (sorting, and recomputing automatic handles against moved neighbours) runs only when keys
    were added or moved.  ``selection=False`` keeps the user's key selection as it is.
    """
    points = fcurve.keyframe_points
    extra = len(keys.co) - len(before.co)
    if extra < 0:
        raise ValueError(f"keys: {len(keys.co)} keys would drop {-extra} of {fcurve.data_path!r}")
    if extra:
        points.add(extra)

    if extra and unread:
        raise ValueError(f"keys: adding keys needs every attribute read, not {', '.join(unread)}")

    def changed(name: str) -> bool:
        return name not in unread and (bool(extra) or not np.array_equal(getattr(keys, name), getattr(before, name)))

    for name in _VECTOR_FIELDS:
        if changed(name):
            points.foreach_set(name, getattr(keys, name).astype(np.float32).ravel())
    for name in _ENUM_FIELDS:
        if changed(name):
            points.foreach_set(name, getattr(keys, name).astype(np.int32))
    if selection and changed("select"):
        points.foreach_set("select_control_point", keys.select)
    if changed("co"):
        fcurve.update()


def _laid_out(fcurves: list[bpy.types.FCurve]) -> tuple[list, np.ndarray, list[int]]:
    """(each curve's keyframe_points, offsets, the offsets as ints) for keys laid end to end:
    curve c at rows ``offsets[c]:offsets[c + 1]``."""
    collections = [fcurve.keyframe_points for fcurve in fcurves]
    offsets = np.zeros(len(collections) + 1, dtype=np.int64)
    np.cumsum([len(points) for points in collections], out=offsets[1:])
    return collections, offsets, offsets.tolist()


def _read_rows(collections: list, bounds: list[int], name: str, buffer: np.ndarray, width: int = 1) -> None:
    """Attribute ``name`` of every curve's keys into ``buffer`` laid end to end (``width`` numbers
    a key), one ``foreach_get`` per curve."""
    for points, start, end in zip(collections, bounds, bounds[1:]):
        points.foreach_get(name, buffer[width * start:width * end])


def read_co(fcurves: list[bpy.types.FCurve]) -> tuple[np.ndarray, np.ndarray]:
    """The keys of ``fcurves`` laid end to end: ``(co, offsets)``, co (N, 2) float64 and curve c
    at rows ``offsets[c]:offsets[c + 1]``; one ``foreach_get`` per curve."""
    collections, offsets, bounds = _laid_out(fcurves)
    buffer = np.empty(2 * bounds[-1], dtype=np.float32)
    _read_rows(collections, bounds, "co", buffer, 2)
    return buffer.reshape(-1, 2).astype(np.float64), offsets


def read_laid_out(fcurves: list[bpy.types.FCurve], skip: tuple[str, ...] = ()) -> tuple[Keys, np.ndarray]:
    """Every key of ``fcurves`` laid end to end, as read_keys reads one curve (``skip`` alike):
    ``(keys, offsets)``, curve c at rows ``offsets[c]:offsets[c + 1]``; one ``foreach_get`` per
    curve and attribute."""
    collections, offsets, bounds = _laid_out(fcurves)
    return _read_keys(collections, bounds, skip), offsets


def _read_keys(collections: list, bounds: list[int], skip: tuple[str, ...]) -> Keys:
    """read_keys of the curves ``collections`` laid end to end at ``bounds``."""
    count = bounds[-1]
    vectors = {}
    for name in _VECTOR_FIELDS:
        buffer = np.empty(2 * count, dtype=np.float32)
        _read_rows(collections, bounds, name, buffer, 2)
        vectors[name] = buffer.reshape(count, 2).astype(np.float64)
    enums = {}
    for name in _ENUM_FIELDS:
        enums[name] = np.zeros(count, dtype=np.int32)
        if name not in skip:
            _read_rows(collections, bounds, name, enums[name])
    select = np.zeros(count, dtype=bool)
    if "select" not in skip:
        _read_rows(collections, bounds, "select_control_point", select)
    return Keys(select=select, **vectors, **enums)


def write_laid_out(fcurves: list[bpy.types.FCurve], keys: Keys, before: Keys, offsets: np.ndarray,
                   unread: tuple[str, ...] = ()) -> None:
    """write_keys of curves laid end to end (as read_laid_out gave them) with as many keys as
    before: every attribute that differs anywhere, on the curves where it differs, never those
    ``unread``; then ``update()`` on the curves whose keys moved."""
    collections, bounds = [fcurve.keyframe_points for fcurve in fcurves], offsets.tolist()
    starts = np.minimum(offsets[:-1], max(len(keys.co) - 1, 0))
    moved = None
    for name in _VECTOR_FIELDS + _ENUM_FIELDS:
        if name in unread:
            continue
        new, old = getattr(keys, name), getattr(before, name)
        differs = new != old if new.ndim == 1 else (new != old).any(axis=1)
        if not differs.any():
            continue
        curves = np.logical_or.reduceat(differs, starts) & (np.diff(offsets) > 0)
        if name == "co":
            moved = curves
        flat = new.astype(np.float32 if new.ndim == 2 else np.int32).ravel()
        width = 2 if new.ndim == 2 else 1
        for curve in np.flatnonzero(curves).tolist():
            collections[curve].foreach_set(name, flat[width * bounds[curve]:width * bounds[curve + 1]])
    if moved is not None:
        for curve in np.flatnonzero(moved).tolist():
            fcurves[curve].update()


def read_selection(fcurves: list[bpy.types.FCurve], offsets: np.ndarray) -> np.ndarray:
    """Every key's ``select_control_point``, laid end to end as read_co lays out the keys."""
    select = np.empty(int(offsets[-1]), dtype=bool)
    _read_rows([fcurve.keyframe_points for fcurve in fcurves], offsets.tolist(), "select_control_point", select)
    return select


def _set_where_changed(collections: list, bounds: list[int], names: tuple[str, ...], planned: np.ndarray) -> None:
    """Make every key's enum attributes ``names`` ``planned`` (laid end to end), writing only the
    curves whose keys differ.  The attributes are read in turn, and a curve found to differ in one
    is written that one and the rest unread: reading an enum costs less than writing it, so this
    is the cheapest way to learn what must be written."""
    current = np.empty(len(planned), dtype=np.int32)
    pending = list(range(len(collections)))
    for position, name in enumerate(names):
        for curve in pending:
            collections[curve].foreach_get(name, current[bounds[curve]:bounds[curve + 1]])
        differs = np.logical_or.reduceat(current != planned, bounds[:-1])
        for curve in pending:
            if differs[curve]:
                for later in names[position:]:
                    collections[curve].foreach_set(later, planned[bounds[curve]:bounds[curve + 1]])
        pending = [curve for curve in pending if not differs[curve]]


def write_whole(fcurves: list[bpy.types.FCurve], whole: WholeCurves) -> None:
    """Write plan_whole's keys: every handle, and the handle types and interpolation of the curves
    whose keys do not have them already; co, easing and the selection stay as they are."""
    collections = [fcurve.keyframe_points for fcurve in fcurves]
    bounds = whole.offsets.tolist()
    for name in ("handle_left", "handle_right"):
        handles = getattr(whole, name).astype(np.float32).ravel()
        for points, start, end in zip(collections, bounds, bounds[1:]):
            points.foreach_set(name, handles[2 * start:2 * end])
    _set_where_changed(collections, bounds, ("interpolation",), whole.interpolation.astype(np.int32))
    types = whole.handle_type.astype(np.int32)
    _set_where_changed(collections, bounds, ("handle_left_type", "handle_right_type"), types)


def tag_changed(actions: set[bpy.types.ID]) -> None:
    """Make Blender re-evaluate and redraw after keys were written through ``foreach_set``, which
    bypasses RNA's own update notifications."""
    for action in actions:
        action.update_tag()
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            area.tag_redraw()


def insert_keys(
    animated: bpy.types.ID, data_path: str, index: int, frames: np.ndarray, values: np.ndarray
) -> bpy.types.FCurve:
    """Key ``animated``'s property at ``frames`` with ``values`` in bulk and return the F-curve.

    The first key goes through ``keyframe_insert``, which creates the action, slot, layer, strip
    and channelbag in whichever shape this Blender uses; the others are added in one batch with
    Blender's defaults for new keys (Bézier, auto-clamped handles).
    """
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    if not animated.keyframe_insert(data_path, index=index, frame=float(frames[0])):
        raise ValueError(f"data_path: cannot key {data_path!r}[{index}] of {animated.name!r}")
    _, fcurves, _ = assigned_action(animated)
    fcurve = next(f for f in fcurves if f.data_path == data_path and f.array_index == max(index, 0))
    points = fcurve.keyframe_points
    points.add(len(frames) - len(points))
    points.foreach_set("co", np.column_stack((frames, values)).astype(np.float32).ravel())
    points.foreach_set("interpolation", np.full(len(frames), INTERPOLATION_BEZIER, dtype=np.int32))
    for side in ("handle_left_type", "handle_right_type"):
        points.foreach_set(side, np.full(len(frames), HANDLE_AUTO_CLAMPED, dtype=np.int32))
    fcurve.update()
    return fcurve
