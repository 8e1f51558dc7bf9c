"""The motion trail overlay of the 3D Viewport: the path each selected object and selected pose
bone takes over a range of frames around the current one, drawn with the ``gpu`` module.

Trails are cached per object and bone and recomputed only when the depsgraph reports a change to
an ID of their chain (an object, its action), or the range moves. Chains the keys alone give
(``trails.inexact`` is "") are computed at once by core.trail; the others are stepped through the
depsgraph a few frames at a time in a timer, keeping each frame's position until the chain's data
changes, while the viewport says the trail is computing. The draw handler only draws cached GPU
batches: the line (dimmer before the current frame, or coloured by speed), a tick per frame, the
key points larger, the hovered key larger still.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import bpy
import numpy as np
from bpy.props import BoolProperty, IntProperty

from . import anim_data, trails
from .core import trail

#: Seconds of stepping per timer call, so the window stays responsive.
_STEP_BUDGET = 0.02
#: Key points within this many pixels of the cursor are under it.
PICK_RADIUS = 12.0


def _changed(settings, context: bpy.types.Context) -> None:
    _cache.clear()
    redraw()


def _redraw(settings, context: bpy.types.Context) -> None:
    _batches.clear()
    redraw()


class KEYRIG_PG_trail(bpy.types.PropertyGroup):
    show: BoolProperty(name="Show Trails", default=False, update=_changed,
                       description="Draw the path of the selected objects and pose bones in the 3D Viewport")
    before: IntProperty(name="Before", default=10, min=0, max=100000, soft_max=500, update=_changed,
                        description="How many frames before the current frame the trail shows")
    after: IntProperty(name="After", default=10, min=0, max=100000, soft_max=500, update=_changed,
                       description="How many frames after the current frame the trail shows")
    speed: BoolProperty(name="Speed Colours", default=False, update=_redraw,
                        description="Colour the trail by speed, from slow (blue) to fast (red)")
    ticks: BoolProperty(name="Frame Ticks", default=True, update=_redraw,
                        description="A dot at every frame: their spacing is the speed")


@dataclass
class Trail:
    """One object's or bone's path over ``frames``; ``positions`` rows are NaN until computed."""

    name: str
    bone: str
    frames: np.ndarray
    positions: np.ndarray
    key_frames: np.ndarray
    stepped: str
    #: The IDs (as_pointer) whose changes make the trail stale: its chain's objects and actions,
    #: or None for a stepped trail, which whatever moves its constraints' targets and drivers'
    #: sources changes (any object or action).
    ids: set[int] | None
    pending: list[int] = field(default_factory=list)


#: (object name, bone) → Trail; the GPU batches of the trails shown; stepped positions kept
#: across range moves, (object name, bone) → {frame: position}.
_cache: dict[tuple[str, str], Trail] = {}
_batches: dict[str, dict] = {}
_stepped: dict[tuple[str, str], dict[float, np.ndarray]] = {}
#: The key point the trail editor has under the cursor: (object name, bone, frame), or None.
hover: tuple[str, str, float] | None = None
_state = {"busy": False, "timer": False, "handles": []}


def cached() -> list[Trail]:
    """The trails computed so far, for the panel."""
    return list(_cache.values())


def redraw() -> None:
    _batches.clear()
    for window in getattr(bpy.context.window_manager, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def targets(context: bpy.types.Context) -> list[tuple[bpy.types.Object, str]]:
    """(object, bone) for each selected object, or in Pose Mode each selected pose bone."""
    found = []
    for obj in getattr(context, "selected_objects", None) or ():
        if obj.mode == "POSE" and obj.type == "ARMATURE":
            found += [(obj, pose_bone.name) for pose_bone in obj.pose.bones if anim_data.bone_selected(pose_bone)]
        else:
            found.append((obj, ""))
    return found


def location_key_frames(obj: bpy.types.Object, bone: str) -> np.ndarray:
    """The frames (scene frames) where the object's or bone's location is keyed, on any channel."""
    _, fcurves, _ = anim_data.assigned_action(obj)
    path = (trails.nodes(obj, bone)[-1].prefix if bone else "") + "location"
    frames = [anim_data.read_co([fcurve])[0][:, 0] for fcurve in fcurves if fcurve.data_path == path]
    found = np.unique(np.concatenate(frames)) if frames else np.zeros(0)
    clock = anim_data.tweak_clock(obj)
    return found if clock is None else found * clock[0] + clock[1]


def _chain_ids(obj: bpy.types.Object, bone: str) -> set[int]:
    ids = set()
    for owner in trails.object_chain(obj):
        ids.add(owner.as_pointer())
        animation = owner.animation_data
        if animation is not None and animation.action is not None:
            ids.add(animation.action.as_pointer())
    return ids


def compute(scene: bpy.types.Scene, obj: bpy.types.Object, bone: str) -> Trail:
    """The trail of ``obj`` (its ``bone``) over the scene's trail range, exact at once or with
    its frames pending for the stepping timer."""
    settings = scene.keyrig_trail
    first, last, _ = trail.clamped_range(scene.frame_current, settings.before, settings.after)
    frames = np.arange(first, last + 1, dtype=np.float64)
    keys = location_key_frames(obj, bone)
    keys = keys[(keys >= first) & (keys <= last) & (np.abs(keys - np.round(keys)) < 1e-4)]
    result = Trail(obj.name, bone, frames, np.full((len(frames), 3), np.nan), np.round(keys), "", _chain_ids(obj, bone))
    reason = trails.inexact(obj, bone)
    if not reason:
        try:
            result.positions = trail.positions(trails.links(obj, bone, frames))
            return result
        except ValueError as error:
            reason = str(error)
    result.stepped, result.ids = reason, None
    known = _stepped.setdefault((obj.name, bone), {})
    for row, frame in enumerate(frames.tolist()):
        if frame in known:
            result.positions[row] = known[frame]
        else:
            result.pending.append(row)
    return result


def ensure(context: bpy.types.Context) -> list[Trail]:
    """The trails of the current targets, computed where the cache has none; pruned of others."""
    scene = context.scene
    wanted = targets(context)
    keys = {(obj.name, bone) for obj, bone in wanted}
    for key in [key for key in _cache if key not in keys]:
        del _cache[key]
    for obj, bone in wanted:
        if (obj.name, bone) not in _cache:
            _cache[obj.name, bone] = compute(scene, obj, bone)
    if any(item.pending for item in _cache.values()) and not _state["timer"]:
        _state["timer"] = True
        bpy.app.timers.register(_step, first_interval=0.01)
    return [_cache[key] for key in ((obj.name, bone) for obj, bone in wanted)]


def _step() -> float | None:
    """Step pending frames through the depsgraph for at most _STEP_BUDGET, then redraw."""
    context = bpy.context
    scene = context.scene
    pending = [item for item in _cache.values() if item.pending]
    if not pending or scene is None:
        _state["timer"] = False
        return None
    current, subframe = scene.frame_current, scene.frame_subframe
    started = time.perf_counter()
    _state["busy"] = True
    try:
        for item in pending:
            obj = bpy.data.objects.get(item.name)
            if obj is None or (item.bone and item.bone not in obj.pose.bones):
                item.pending.clear()
                continue
            known = _stepped.setdefault((item.name, item.bone), {})
            while item.pending and time.perf_counter() - started < _STEP_BUDGET:
                row = item.pending.pop(0)
                frame = float(item.frames[row])
                scene.frame_set(int(frame))
                item.positions[row] = known[frame] = trails.world_position(obj, item.bone, context.view_layer.depsgraph)
    finally:
        scene.frame_set(current, subframe=subframe)
        _state["busy"] = False
    redraw()
    return 0.0


def forget(ids: set[int]) -> None:
    """Drop the trails that any of the IDs (by ``as_pointer()``) may change, and redraw."""
    stale = [key for key, item in _cache.items() if ids and (item.ids is None or item.ids & ids)]
    for key in stale:
        del _cache[key]
        _stepped.pop(key, None)
    if stale:
        redraw()


@bpy.app.handlers.persistent
def _on_depsgraph(scene: bpy.types.Scene, depsgraph: bpy.types.Depsgraph) -> None:
    if _state["busy"] or not _cache:
        return
    changed = set()
    for update in depsgraph.updates:
        if isinstance(update.id, (bpy.types.Object, bpy.types.Action)) and (
                update.is_updated_transform or update.is_updated_geometry or isinstance(update.id, bpy.types.Action)):
            changed.add(update.id.original.as_pointer())
    forget(changed)


@bpy.app.handlers.persistent
def _on_frame(scene: bpy.types.Scene, depsgraph: bpy.types.Depsgraph | None = None) -> None:
    if _state["busy"]:
        return
    _cache.clear()
    redraw()


def _stop_stepping() -> None:
    if bpy.app.timers.is_registered(_step):
        bpy.app.timers.unregister(_step)
    _state["timer"] = False


@bpy.app.handlers.persistent
def _before_load(*_args) -> None:
    # Blender frees a file's timers as it loads another; Blender 4.2 then crashes at exit unless
    # the timer was taken off first.
    _stop_stepping()


@bpy.app.handlers.persistent
def _on_load(*_args) -> None:
    _stop_stepping()
    _cache.clear()
    _stepped.clear()
    redraw()


def _theme_colour(theme, *names: str) -> tuple[float, float, float, float]:
    """The first of the theme's colours ``names`` this Blender has (Blender 5 renamed some)."""
    for name in names:
        if hasattr(theme, name):
            return tuple(getattr(theme, name)[:3]) + (1.0,)
    raise AttributeError(f"the 3D Viewport theme has none of {names}")


def _theme_colours(context: bpy.types.Context) -> dict[str, tuple]:
    """The trail's colours from the theme: the motion path's before and after colours where the
    theme has them, the active object's otherwise; keys in black or white, whichever stands out
    from the viewport's background."""
    theme = context.preferences.themes[0].view_3d
    background = np.array(theme.space.gradients.high_gradient[:3])
    light = float(background @ [0.2126, 0.7152, 0.0722]) > 0.5
    contrast = (0.05, 0.05, 0.05, 1.0) if light else (0.95, 0.95, 0.95, 1.0)
    return {"before": _theme_colour(theme, "before_current_frame", "object_active"),
            "after": _theme_colour(theme, "after_current_frame", "object_active"),
            "key": contrast, "hover": _theme_colour(theme, "vertex_select"),
            "current": _theme_colour(theme, "frame_current", "bone_pose_active")}


def _speed_colours(positions: np.ndarray) -> np.ndarray:
    """Blue (slowest) through magenta to red (fastest) per frame, from the distance to the next."""
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    speed = np.concatenate([steps, steps[-1:]]) if len(steps) else np.zeros(len(positions))
    span = speed.max() - speed.min() if len(speed) else 0.0
    t = (speed - speed.min()) / span if span > 0 else np.zeros(len(speed))
    return np.column_stack([0.25 + 0.75 * t, 0.35 - 0.15 * t, 1.0 - 0.85 * t, np.ones(len(t))])


def vertex_data(item: Trail, current: float, colours: dict[str, tuple], speed: bool,
                inside: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """What one trail draws, as float32 arrays: line segments (pairs of points, with colours)
    between consecutive frames both computed and ``inside`` (all by default), tick points, key
    points and the current frame's point."""
    shown = ~np.isnan(item.positions[:, 0])
    if inside is not None:
        shown &= inside
    if speed:
        colour = _speed_colours(np.nan_to_num(item.positions))
    else:
        colour = np.where((item.frames < current)[:, None], np.array(colours["before"], dtype=np.float64),
                          np.array(colours["after"], dtype=np.float64))
        colour[item.frames < current, 3] = 0.6
    starts = np.flatnonzero(shown[:-1] & shown[1:])
    pairs = np.column_stack([starts, starts + 1]).ravel()
    on_key = np.isin(item.frames, item.key_frames)
    return {"segments": item.positions[pairs].astype(np.float32), "colours": colour[pairs].astype(np.float32),
            "ticks": item.positions[shown].astype(np.float32),
            "keys": item.positions[shown & on_key].astype(np.float32),
            "current": item.positions[shown & (item.frames == current)].astype(np.float32)}


def _inside(positions: np.ndarray, region_3d) -> np.ndarray | None:
    """Which rows are inside the viewport's clipping region (Alt+B), or None without one: on the
    side of every clip plane its normal points to (unused planes are zero)."""
    if region_3d is None or not region_3d.use_clip_planes:
        return None
    planes = np.array([tuple(plane) for plane in region_3d.clip_planes])
    return np.all(np.nan_to_num(positions) @ planes[:, :3].T + planes[:, 3] >= 0.0, axis=1)


#: Blender's shaders for the trail's points, the first it has: POINT_UNIFORM_COLOR draws round
#: points at any point size on every GPU backend (Blender 4.5 and later); before it,
#: UNIFORM_COLOR draws them square.
POINT_SHADERS = ("POINT_UNIFORM_COLOR", "UNIFORM_COLOR")


def _shaders() -> dict:
    import gpu

    if "point shader" not in _state:
        # Feature detection: from_builtin names the shaders it has when asked for another.
        for name in POINT_SHADERS:
            try:
                gpu.shader.from_builtin(name)
            except ValueError:
                continue
            _state["point shader"] = name
            break
    return {"line": gpu.shader.from_builtin("POLYLINE_SMOOTH_COLOR"),
            "point": gpu.shader.from_builtin(_state["point shader"])}


def _batch(shader, kind: str, coords: np.ndarray, colours: np.ndarray | None = None):
    """A GPU batch of the points (None for none: Blender refuses an empty one)."""
    from gpu_extras.batch import batch_for_shader

    if not len(coords):
        return None

    content = {"pos": coords}
    if colours is not None:
        content["color"] = colours
    return batch_for_shader(shader, kind, content)


def draw_view() -> None:
    """The POST_VIEW draw handler: every shown trail from its cached batches."""
    context = bpy.context
    scene = context.scene
    if scene is None or not scene.keyrig_trail.show:
        return
    import gpu

    settings = scene.keyrig_trail
    shaders = _shaders()
    colours = _theme_colours(context)
    region_3d = context.region_data
    clipping = region_3d is not None and region_3d.use_clip_planes
    gpu.state.blend_set("ALPHA")
    gpu.state.depth_test_set("NONE")
    viewport = gpu.state.viewport_get()[2:]
    items = ensure(context)
    # One batch of each kind for every trail shown, kept until a trail or the frame changes.
    key = (tuple(id(item) for item in items), scene.frame_current, settings.speed)
    batches = None if clipping else _batches.get("shown")
    if batches is None or batches["key"] != key:
        parts = [vertex_data(item, scene.frame_current, colours, settings.speed, _inside(item.positions, region_3d))
                 for item in items]
        data = {name: np.concatenate([part[name] for part in parts] or [np.zeros((0, width), np.float32)])
                for name, width in (("segments", 3), ("colours", 4), ("ticks", 3), ("keys", 3), ("current", 3))}
        batches = {name: _batch(shaders["point"], "POINTS", data[name]) for name in ("ticks", "keys", "current")}
        batches["line"] = _batch(shaders["line"], "LINES", data["segments"], data["colours"])
        batches["key"] = key
        if not clipping:
            _batches["shown"] = batches
    line = shaders["line"]
    line.bind()
    line.uniform_float("viewportSize", viewport)
    line.uniform_float("lineWidth", 2.0)
    if batches["line"] is not None:
        batches["line"].draw(line)
    point = shaders["point"]
    point.bind()
    for name, size, colour in (("ticks", 4.0, colours["after"]), ("keys", 9.0, colours["key"]),
                               ("current", 10.0, colours["current"])):
        if batches[name] is None or (name == "ticks" and not settings.ticks):
            continue
        gpu.state.point_size_set(size)
        point.uniform_float("color", colour)
        batches[name].draw(point)
    hovered = _cache.get(hover[:2]) if hover is not None else None
    if hovered is not None:
        rows = np.flatnonzero(hovered.frames == hover[2])
        if len(rows) and not np.isnan(hovered.positions[rows[0], 0]):
            gpu.state.point_size_set(14.0)
            point.uniform_float("color", colours["hover"])
            _batch(point, "POINTS", hovered.positions[rows[:1]].astype(np.float32)).draw(point)
    gpu.state.point_size_set(1.0)
    gpu.state.blend_set("NONE")


def draw_text() -> None:
    """The POST_PIXEL draw handler: "Computing trail …" while any shown trail is being stepped."""
    context = bpy.context
    if context.scene is None or not context.scene.keyrig_trail.show:
        return
    computing = [item for item in _cache.values() if item.pending]
    if not computing:
        return
    import blf

    done = sum(len(item.frames) - len(item.pending) for item in computing)
    total = sum(len(item.frames) for item in computing)
    names = ", ".join(f"{item.name}:{item.bone}" if item.bone else item.name for item in computing[:3])
    font = 0
    blf.size(font, 13.0 * context.preferences.system.ui_scale)
    blf.color(font, *_theme_colours(context)["key"])
    blf.position(font, 20.0 * context.preferences.system.ui_scale, 60.0 * context.preferences.system.ui_scale, 0.0)
    blf.draw(font, f"Computing trail of {names} ({computing[0].stepped}): {done}/{total} frames")


CLASSES = (KEYRIG_PG_trail,)


def register() -> None:
    bpy.utils.register_class(KEYRIG_PG_trail)
    bpy.types.Scene.keyrig_trail = bpy.props.PointerProperty(type=KEYRIG_PG_trail, name="KeyRig Trail",
                                                             override={"LIBRARY_OVERRIDABLE"})
    space = bpy.types.SpaceView3D
    _state["handles"] = [space.draw_handler_add(draw_view, (), "WINDOW", "POST_VIEW"),
                         space.draw_handler_add(draw_text, (), "WINDOW", "POST_PIXEL")]
    bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph)
    bpy.app.handlers.frame_change_post.append(_on_frame)
    bpy.app.handlers.load_pre.append(_before_load)
    bpy.app.handlers.load_post.append(_on_load)


def unregister() -> None:
    for handlers, function in ((bpy.app.handlers.load_pre, _before_load), (bpy.app.handlers.load_post, _on_load),
                               (bpy.app.handlers.frame_change_post, _on_frame),
                               (bpy.app.handlers.depsgraph_update_post, _on_depsgraph)):
        if function in handlers:
            handlers.remove(function)
    for handle in _state["handles"]:
        bpy.types.SpaceView3D.draw_handler_remove(handle, "WINDOW")
    _state["handles"] = []
    _stop_stepping()
    _cache.clear()
    _batches.clear()
    _stepped.clear()
    del bpy.types.Scene.keyrig_trail
    bpy.utils.unregister_class(KEYRIG_PG_trail)
