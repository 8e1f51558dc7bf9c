"""Spatial Catmull-Rom for ``keyrig.interpolate``: each location group (x, y and z of one object or
pose bone, in one action) written as the 3D path through its keys (``core.spatial``), exact
Bézier keys on its three channels.

A group takes the path only whole: its three channels in scope, every key selected (or a
whole-curve scope), no F-modifiers and two keys or more.  A group keyed on different frames per
channel is refused, naming the channels and the frames; the groups left out, and every other
channel, get the per-channel spline.
"""

from __future__ import annotations

import numpy as np

from . import anim_data
from .core import rotation, spatial


def plan(curves: anim_data.CurveSet, whole_curves: bool, path: str, timing: str, end: str,
         tension: float) -> tuple[list[anim_data.GroupEdit], float, list[str]]:
    """``(edits, moved, left)``: the location groups' new keys, the most any key moved in frames
    (roving), and why each group left to the per-channel spline was left.  ValueError naming the
    group when its channels are keyed on different frames or its path is undefined."""
    edits, moved, left = [], 0.0, []
    for group in anim_data.channel_groups(curves.fcurves, "location"):
        why = _unfit(group)
        before = [] if why else [anim_data.read_keys(fcurve) for fcurve in group.fcurves]
        if not why and not whole_curves and not all(keys.select.all() for keys in before):
            why = "with keys not selected (a path takes whole groups)"
        if why:
            left.append(f"{group.label} {why}")
            continue
        frames = [keys.co[:, 0] for keys in before]
        rotation.check_keyed_together(list(anim_data.CHANNEL_NAMES["location"]), frames, group.label)
        points = np.column_stack([keys.co[:, 1] for keys in before]).astype(np.float64)
        try:
            after, shift = spatial.plan_path(frames[0], points, path, timing, end, tension)
        except ValueError as error:
            raise ValueError(f"{group.label}: {error}") from None
        edits.append(anim_data.GroupEdit(group, list(group.fcurves), before, after, len(points)))
        moved = max(moved, shift)
    return edits, moved, left


def _unfit(group: anim_data.ChannelGroup) -> str:
    """Why the group cannot take a path, before its keys are read ("" when it may)."""
    if group.missing():
        return f"without channel {group.missing()} (not keyed, or not editable)"
    if any(len(fcurve.modifiers) for fcurve in group.fcurves):
        return "with F-modifiers"
    if any(len(fcurve.keyframe_points) < 2 for fcurve in group.fcurves):
        return "with fewer than 2 keys"
    return ""


def summary(edits: list[anim_data.GroupEdit], path: str, timing: str, moved: float, left: list[str]) -> str:
    """E.g. "2 location groups along their centripetal path, keys moved up to 1.5 frames"."""
    parts = []
    if edits:
        count = len(edits)
        text = f"{count} location group{'s' if count != 1 else ''} along the {path.lower()} path"
        if timing == "ROVE":
            text += f", keys moved up to {moved:.3g} frames"
        parts.append(text)
    if left:
        parts.append("per channel: " + "; ".join(left))
    return ", ".join(parts)
