"""Catmull-Rom through keys in space: the path of a location group (its x, y and z channels keyed
on the same frames) as one 3D curve, written back as three exact Bézier channels (numpy, no bpy).

The knots are t_0 = 0 and t_{k+1} = t_k + |P_{k+1} - P_k|^α: α = 0 is the uniform path, ½ the
centripetal one (Yuksel, Schaefer and Keyser 2011: no cusp or self-intersection within a segment)
and 1 the chordal one.  Segment k is the Barry-Goldman curve on [t_k, t_{k+1}], which is the cubic
Hermite curve from P_k to P_{k+1} with the velocities (in t)

    m_k = (P_k - P_{k-1}) / (t_k - t_{k-1}) - (P_{k+1} - P_{k-1}) / (t_{k+1} - t_{k-1})
          + (P_{k+1} - P_k) / (t_{k+1} - t_k),

scaled by 1 - tension as the per-channel spline's are; the end keys take the per-channel ends in
t: REPEAT half the end chord's velocity, REFLECT all of it, ZERO none.  Taking frames as an affine
function of t on each segment keeps every channel an exact cubic in frame time:

- KEEP_FRAMES: the keys keep their frames, each segment maps its own [t_k, t_{k+1}] onto its
  frames, so the velocity in frames jumps at a key where dt/df does (the path is G1 there);
- ROVE: the keys between the ends move to f_0 + (f_last - f_0)·t_k/t_last, one dt/df for the
  whole path, so the motion is C1 in time.
"""

from __future__ import annotations

import numpy as np

from .interpolation.data import HANDLE_FREE, INTERPOLATION_BEZIER, Keys

#: The ``path`` values and their knot exponent α.
PATHS = {"UNIFORM": 0.0, "CENTRIPETAL": 0.5, "CHORDAL": 1.0}
TIMINGS = ("KEEP_FRAMES", "ROVE")
ENDS = ("REPEAT", "REFLECT", "ZERO")


def knots(points: np.ndarray, alpha: float) -> np.ndarray:
    """t_0 = 0, t_{k+1} = t_k + |P_{k+1} - P_k|^α.  ValueError naming ``points`` when two
    consecutive keys sit at one position and α > 0 (their knot interval would be 0)."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if alpha > 0 and (steps == 0).any():
        key = int(np.flatnonzero(steps == 0)[0])
        raise ValueError(f"points: keys {key} and {key + 1} are at the same position, so the path has no length "
                         "between them to measure (use the uniform path, or the per-channel spline)")
    return np.concatenate([[0.0], np.cumsum(steps ** alpha)])


def velocities(points: np.ndarray, t: np.ndarray, end: str, tension: float = 0.0) -> np.ndarray:
    """The path's velocity dP/dt at each key, (n, 3)."""
    chords = np.diff(points, axis=0) / np.diff(t)[:, None]
    result = np.empty_like(points)
    if len(points) > 2:
        spans = (t[2:] - t[:-2])[:, None]
        result[1:-1] = chords[:-1] - (points[2:] - points[:-2]) / spans + chords[1:]
    share = {"REPEAT": 0.5, "REFLECT": 1.0, "ZERO": 0.0}[end]
    result[0], result[-1] = share * chords[0], share * chords[-1]
    return (1.0 - tension) * result


def plan_path(frames: np.ndarray, points: np.ndarray, path: str, timing: str, end: str = "REPEAT",
              tension: float = 0.0) -> tuple[list[Keys], float]:
    """The three channels' new keys for the 3D path through ``points`` (n, 3) keyed at ``frames``
    (n,), and how far the keys moved in frames (0 unless ``timing`` is ROVE).  ValueError naming
    the argument for fewer than 2 keys, frames not increasing, non-finite values, an unknown
    option, or coincident consecutive keys on a non-uniform path."""
    frames = np.asarray(frames, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64)
    if path not in PATHS:
        raise ValueError(f"path: {path!r} is not one of {', '.join(PATHS)}")
    if timing not in TIMINGS:
        raise ValueError(f"timing: {timing!r} is not one of {', '.join(TIMINGS)}")
    if end not in ENDS:
        raise ValueError(f"end: {end!r} is not one of {', '.join(ENDS)}")
    if points.ndim != 2 or points.shape[1] != 3 or frames.shape != (len(points),):
        raise ValueError(f"points: expected (n, 3) positions at n frames, got {points.shape} and {frames.shape}")
    if len(frames) < 2:
        raise ValueError("frames: the path needs at least 2 keys")
    if not (np.isfinite(frames).all() and np.isfinite(points).all()):
        raise ValueError("points: frames and positions must be finite")
    if (np.diff(frames) <= 0).any():
        raise ValueError("frames: must increase from key to key")
    t = knots(points, PATHS[path])
    velocity = velocities(points, t, end, tension)
    if timing == "ROVE":
        new_frames = frames[0] + (frames[-1] - frames[0]) * t / t[-1]
        new_frames[-1] = frames[-1]
    else:
        new_frames = frames
    if (np.diff(new_frames) <= 0).any():
        raise ValueError("frames: roving would put two keys on one frame")
    spans = np.diff(new_frames)
    # A handle a third of its segment away in frames is a third of the segment's knot interval
    # away along the velocity in t, whatever the segment's frames: dP/df · Δf/3 = dP/dt · Δt/3.
    right = velocity[:-1] * (np.diff(t) / 3)[:, None]
    left = velocity[1:] * (np.diff(t) / 3)[:, None]
    channels = []
    count = len(frames)
    for axis in range(3):
        handle_left = np.empty((count, 2))
        handle_right = np.empty((count, 2))
        handle_right[:-1, 0] = new_frames[:-1] + spans / 3
        handle_right[:-1, 1] = points[:-1, axis] + right[:, axis]
        handle_left[1:, 0] = new_frames[1:] - spans / 3
        handle_left[1:, 1] = points[1:, axis] - left[:, axis]
        # The outer handles continue the end segments' tangents.
        handle_left[0] = 2 * np.array([new_frames[0], points[0, axis]]) - handle_right[0]
        handle_right[-1] = 2 * np.array([new_frames[-1], points[-1, axis]]) - handle_left[-1]
        channels.append(Keys(
            co=np.column_stack([new_frames, points[:, axis]]),
            handle_left=handle_left, handle_right=handle_right,
            interpolation=np.full(count, INTERPOLATION_BEZIER), easing=np.zeros(count, dtype=int),
            handle_left_type=np.full(count, HANDLE_FREE), handle_right_type=np.full(count, HANDLE_FREE),
            select=np.ones(count, dtype=bool),
        ))
    return channels, float(np.abs(new_frames - frames).max())
