"""Whole Scene retiming beyond the keys: markers, the frame and preview ranges, NLA strips (with
their own F-curves, meta strips and transitions) and the frame rate, planned and checked against
Blender's limits before anything is written.

Strips play their action in their own time: a strip whose action's keys the retime moves keeps
its scale and plays the moved range; any other strip starts where its start goes and its scale
stretches with the time, so an affine retime (scale, frame rate) keeps every NLA motion in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bpy
import numpy as np

from . import anim_data
from .core import timing
from .core.interpolation import Keys


@dataclass
class StripPlan:
    """One NLA strip's new frames: ``scale`` (None for transitions and meta strips, which have
    none) fits its played action range, moved with the keys when ``action_range`` is given,
    between its new ``start`` and ``end``; a meta strip's ``children`` are planned the same way."""

    strip: bpy.types.NlaStrip
    start: float
    end: float
    scale: float | None
    action_range: tuple[float, float] | None
    blend: tuple[float, float]
    children: list[StripPlan] = field(default_factory=list)


@dataclass
class ScenePlan:
    """The Whole Scene's markers, ranges, NLA strips (in a safe write order, per track) and rate."""

    markers: list[tuple[bpy.types.TimelineMarker, int]] = field(default_factory=list)
    frame_range: tuple[int, int] = (1, 1)
    preview_range: tuple[int, int] | None = None
    tracks: list[list[StripPlan]] = field(default_factory=list)
    rate: tuple[int, float] | None = None
    curves: list[tuple[bpy.types.FCurve, Keys, Keys]] = field(default_factory=list)
    """The strips' own F-curves (influence, strip time): (F-curve, keys now, keys to write)."""

    def strip_count(self) -> int:
        def count(plans: list[StripPlan]) -> int:
            return sum(1 + count(plan.children) for plan in plans)

        return sum(count(track) for track in self.tracks)


def tweaking(scene: bpy.types.Scene, exclude: str) -> str:
    """Names what the Whole Scene animates in NLA tweak mode ("" if nothing is)."""
    names = [f'"{animated.name}"' for animated in anim_data.scene_ids(scene, exclude)
             if getattr(animated, "animation_data", None) is not None and animated.animation_data.use_tweak_mode]
    return f"{', '.join(names)} {'is' if len(names) == 1 else 'are'} in NLA tweak mode" if names else ""


def _whole_frame(frame: float, owner: bpy.types.bpy_struct, name: str, label: str) -> int:
    """``frame`` rounded for an integer frame property, or ValueError if Blender cannot hold it
    there (it would clamp it silently)."""
    definition = owner.bl_rna.properties[name]
    if not definition.hard_min <= frame <= definition.hard_max:
        raise ValueError(f"{label} would move to frame {frame:.10g}, outside the frames Blender allows there "
                         f"({definition.hard_min} to {definition.hard_max})")
    return round(frame)


def _in_range(value: float, owner: bpy.types.bpy_struct, name: str, label: str) -> float:
    definition = owner.bl_rna.properties[name]
    if not definition.hard_min <= value <= definition.hard_max:
        raise ValueError(f"{label} would be {value:.6g}, outside what Blender allows "
                         f"({definition.hard_min:.6g} to {definition.hard_max:.6g})")
    return value


def plan(scene: bpy.types.Scene, time_map: timing.TimeMap, rate, exclude: str, retimed: set[int]) -> ScenePlan:
    """Markers, frame and preview ranges and NLA strips through ``time_map``, every one checked
    against what Blender can hold (ValueError naming the first that does not fit). ``retimed``
    holds the F-curves (``as_pointer()``) whose keys the retime moves: strips playing them keep
    their scale and play the moved range."""
    scene_plan = ScenePlan(rate=rate)
    if rate is not None:
        _in_range(rate[1], scene.render, "fps_base", f"The scene's frame rate base (for {rate[0]}/base fps)")
    for marker in scene.timeline_markers:
        new = float(time_map(float(marker.frame)))
        scene_plan.markers.append((marker, _whole_frame(new, marker, "frame", f'Marker "{marker.name}"')))
    start, end = timing.retimed_range(scene.frame_start, scene.frame_end, time_map)
    scene_plan.frame_range = (_whole_frame(start, scene, "frame_start", "The scene's start"),
                        _whole_frame(end, scene, "frame_end", "The scene's end"))
    if scene.use_preview_range:
        start, end = timing.retimed_range(scene.frame_preview_start, scene.frame_preview_end, time_map)
        scene_plan.preview_range = (_whole_frame(start, scene, "frame_preview_start", "The preview range's start"),
                              _whole_frame(end, scene, "frame_preview_end", "The preview range's end"))
    for animated in anim_data.scene_ids(scene, exclude):
        animation = getattr(animated, "animation_data", None)
        if animation is None or not len(animation.nla_tracks):
            continue
        if animated.library is not None or not animated.is_editable:
            raise ValueError(f'"{animated.name}" is linked, so its NLA strips cannot be retimed; '
                             "exclude its object (Exclude) or make it local")
        for track in animation.nla_tracks:
            scene_plan.tracks.append(_plan_strips(animated, track.strips, time_map, retimed, scene_plan))
    return scene_plan


def _plan_strips(animated: bpy.types.ID, strips, time_map: timing.TimeMap, retimed: set[int],
                 scene_plan: ScenePlan) -> list[StripPlan]:
    """A track's (or a meta strip's) strips in a write order that never pushes one into a
    neighbour that has not moved yet: strips moving later last-first, then strips moving earlier
    first-first."""
    plans = []
    for strip in strips:
        label = f'NLA strip "{strip.name}" of "{animated.name}"'
        if strip.type not in {"CLIP", "TRANSITION", "META"}:
            raise ValueError(f"{label} is a {strip.type.lower()} strip, which Whole Scene cannot retime")
        start, end = (float(frame) for frame in time_map(np.array([strip.frame_start, strip.frame_end])))
        for frame in (start, end):
            if abs(frame) > timing.MAX_FRAME:
                raise ValueError(f"{label} would move to frame {frame:.10g}, beyond ±{timing.MAX_FRAME}")
        length = strip.frame_end - strip.frame_start
        stretch = (end - start) / length if length > 0 else 1.0
        scale, action_range = None, None
        if strip.type == "CLIP":
            first, last = strip.action_frame_start, strip.action_frame_end
            strip_curves = anim_data.action_fcurves(strip.action, getattr(strip, "action_slot", None)) \
                if strip.action is not None else []
            if any(fcurve.as_pointer() in retimed for fcurve in strip_curves):
                # Its keys move with the retime, so the range of them it plays moves too.
                first, last = (float(frame) for frame in time_map(np.array([first, last])))
                action_range = (first, last)
            played = (last - first) * strip.repeat
            scale = strip.scale if played <= 0 else _in_range(
                (end - start) / played, strip, "scale", f"The scale of {label}")
        for fcurve in strip.fcurves:
            before = anim_data.read_keys(fcurve)
            if not len(before.co):
                continue
            try:
                after = timing.retime_keys(before, time_map)
            except ValueError as error:
                raise ValueError(f'{fcurve.data_path} of {label}: {error}') from None
            if fcurve.data_path == "strip_time" and action_range is not None:
                # Animated strip time is an action frame: it follows the action's moved keys.
                after = _mapped_values(after, time_map)
            scene_plan.curves.append((fcurve, before, after))
        children = _plan_strips(animated, strip.strips, time_map, retimed, scene_plan) if strip.type == "META" else []
        plans.append(StripPlan(strip, start, end, scale, action_range,
                                (strip.blend_in * stretch, strip.blend_out * stretch), children))
    later = sorted((plan for plan in plans if plan.start > plan.strip.frame_start), key=lambda plan: -plan.strip.frame_start)
    earlier = sorted((plan for plan in plans if plan.start <= plan.strip.frame_start), key=lambda plan: plan.strip.frame_start)
    return later + earlier


def _mapped_values(keys: Keys, time_map: timing.TimeMap) -> Keys:
    """``keys`` with every value v (frames, here) sent through the map, handle offsets in value
    scaled by f′(v): exact for an affine map, as the keys' own retime is."""
    out = keys.copy()
    values = out.co[:, 1].copy()
    out.co[:, 1] = time_map(values)
    for handles, side in ((out.handle_left, "LEFT"), (out.handle_right, "RIGHT")):
        handles[:, 1] = out.co[:, 1] + time_map.derivative(values, side) * (handles[:, 1] - values)
    return out


def write(scene: bpy.types.Scene, plan: ScenePlan) -> None:
    """Write a checked ScenePlan."""
    for marker, frame in plan.markers:
        marker.frame = frame
    start, end = plan.frame_range
    scene.frame_end = max(end, start)
    scene.frame_start = start
    if plan.preview_range is not None:
        start, end = plan.preview_range
        scene.frame_preview_end = max(end, start)
        scene.frame_preview_start = start
    for track in plan.tracks:
        for strip_plan in track:
            _write_strip(strip_plan)
    if plan.rate is not None:
        scene.render.fps, scene.render.fps_base = plan.rate


def _write_strip(plan: StripPlan) -> None:
    """The raw setters: ``frame_start`` moves the start alone, then ``scale`` puts the end where
    the played action range at that scale and the repeats end (Blender recomputes it).  Strips
    without a scale get both ends, the far one first so the strip never turns inside out; a meta
    strip's children go first, and its ends then follow them."""
    strip = plan.strip
    for child in plan.children:
        _write_strip(child)
    if plan.action_range is not None:
        strip.action_frame_start, strip.action_frame_end = plan.action_range
    if plan.scale is not None:
        strip.frame_start = plan.start
        strip.scale = plan.scale
    elif plan.start > strip.frame_end:
        strip.frame_end = plan.end
        strip.frame_start = plan.start
    else:
        strip.frame_start = plan.start
        strip.frame_end = plan.end
    strip.blend_in, strip.blend_out = plan.blend
