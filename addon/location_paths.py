"""Spatial Catmull-Rom for ``keyrig.interpolate``: each location group (x, y and z of one object or
pose bone, in one action) written as the 3D path through its keys (``core.spatial``), exact
Bézier keys on its three channels.

A group takes the path only whole: its three channels in scope, every key selected (or a
whole-curve scope), no F-modifiers and two keys or more.  A group keyed on different frames per
channel is refused, naming the channels and the frames; the groups left out, and every other
channel, get the per-channel spline.  The keys move in and out as the per-channel spline's do:
``co`` (and the selection) read for every group at once, handles written whole, handle types and
interpolation only where they differ (``anim_data.write_whole``).
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from . import anim_data
from .core import rotation, spatial
from .core.interpolation import HANDLE_FREE, INTERPOLATION_BEZIER
from .core.interpolation.batch import WholeCurves


@dataclass
class Paths:
    """The location groups planned along their paths, laid end to end for writing."""

    fcurves: list[bpy.types.FCurve]
    keys: WholeCurves
    before: np.ndarray
    """The keys' co as they were, laid out as ``keys.co``."""
    groups: int
    moved: float
    """The most a key moved in frames (roving)."""
    left: list[str]
    """Why each group left to the per-channel spline was left."""

    def summary(self, path: str, timing: str) -> str:
        """E.g. "2 location groups along the centripetal path, keys moved up to 1.5 frames"."""
        parts = []
        if self.groups:
            text = f"{self.groups} location group{'s' if self.groups != 1 else ''} along the {path.lower()} path"
            if timing == "ROVE":
                text += f", keys moved up to {self.moved:.3g} frames"
            parts.append(text)
        if self.left:
            parts.append("per channel: " + "; ".join(self.left))
        return ", ".join(parts)


def plan(curves: anim_data.CurveSet, whole_curves: bool, path: str, timing: str, end: str, tension: float) -> Paths:
    """The location groups' new keys, planned before anything is written.  ValueError naming the
    group when its channels are keyed on different frames or its path is undefined."""
    left = []
    candidates = []
    for group in anim_data.channel_groups(curves.fcurves, "location"):
        why = _unfit(group)
        if why:
            left.append(f"{group.label} {why}")
        else:
            candidates.append(group)
    fcurves = [fcurve for group in candidates for fcurve in group.fcurves]
    co, offsets = anim_data.read_co(fcurves)
    if not whole_curves and candidates:
        select = anim_data.read_selection(fcurves, offsets)
        whole = np.logical_and.reduceat(select, offsets[:-1]) if len(select) else np.zeros(0, dtype=bool)
    else:
        whole = np.ones(len(fcurves), dtype=bool)
    chosen, rows = [], []
    bounds = offsets.tolist()
    for number, group in enumerate(candidates):
        channels = [slice(bounds[3 * number + axis], bounds[3 * number + axis + 1]) for axis in range(3)]
        if not whole[3 * number:3 * number + 3].all():
            left.append(f"{group.label} with keys not selected (a path takes whole groups)")
            continue
        rotation.check_keyed_together(list(anim_data.CHANNEL_NAMES["location"]),
                                      [co[channel, 0] for channel in channels], group.label)
        chosen.append(group)
        rows.append(channels)
    if not rows:
        empty = np.zeros((0, 2))
        nothing = WholeCurves(co=empty, offsets=np.zeros(1, dtype=int), handle_left=empty, handle_right=empty,
                              handle_type=np.zeros(0, dtype=int), interpolation=np.zeros(0, dtype=int), shortened=0)
        return Paths([], nothing, empty, 0, 0.0, left)
    # Every path at once: its x channel's frames, and the three channels' values side by side.
    frames = np.concatenate([co[channels[0], 0] for channels in rows])
    points = np.concatenate([np.column_stack([co[channel, 1] for channel in channels]) for channels in rows])
    path_offsets = np.concatenate([[0], np.cumsum([channels[0].stop - channels[0].start for channels in rows])])
    try:
        planned = spatial.plan_paths(frames, points, path_offsets, path, timing, end, tension)
    except spatial.PathError as error:
        raise ValueError(f"{chosen[error.path].label}: {error.reason}") from None
    before = np.concatenate([np.arange(channel.start, channel.stop) for channels in rows for channel in channels])
    return Paths([fcurve for group in chosen for fcurve in group.fcurves], _laid_out(planned, path_offsets, points),
                 co[before], len(chosen), planned.moved, left)


def _laid_out(planned: spatial.LaidOutPaths, offsets: np.ndarray, points: np.ndarray) -> WholeCurves:
    """The paths' keys as write_whole takes them: each path's x, y and z channels in turn."""
    rows = [np.arange(start, stop) for start, stop in zip(offsets[:-1], offsets[1:]) for _ in range(3)]
    order = np.concatenate(rows)
    axis = np.concatenate([np.full(len(row), number % 3) for number, row in enumerate(rows)])
    count = len(order)
    return WholeCurves(co=np.column_stack([planned.frames[order], points[order, axis]]),
                       offsets=np.concatenate([[0], np.cumsum([len(row) for row in rows])]).astype(int),
                       handle_left=np.column_stack([planned.left_frames[order], planned.left_values[order, axis]]),
                       handle_right=np.column_stack([planned.right_frames[order], planned.right_values[order, axis]]),
                       handle_type=np.full(count, HANDLE_FREE), interpolation=np.full(count, INTERPOLATION_BEZIER),
                       shortened=0)


def _unfit(group: anim_data.ChannelGroup) -> str:
    """Why the group cannot take a path, before its keys are read ("" when it may)."""
    if group.missing():
        return f"without channel {group.missing()} (not keyed, or not editable)"
    if any(len(fcurve.modifiers) for fcurve in group.fcurves):
        return "with F-modifiers"
    if any(len(fcurve.keyframe_points) < 2 for fcurve in group.fcurves):
        return "with fewer than 2 keys"
    return ""


def write(paths: Paths) -> None:
    """Write the planned paths: the frames first where roving moved them, then every handle, and
    the handle types and interpolation where they differ."""
    if not paths.fcurves:
        return
    if not np.array_equal(paths.keys.co[:, 0], paths.before[:, 0]):
        bounds = paths.keys.offsets.tolist()
        co = paths.keys.co.astype(np.float32)
        for fcurve, start, stop in zip(paths.fcurves, bounds, bounds[1:]):
            fcurve.keyframe_points.foreach_set("co", co[start:stop].ravel())
    anim_data.write_whole(paths.fcurves, paths.keys)
    anim_data.tag_changed({fcurve.id_data for fcurve in paths.fcurves})
